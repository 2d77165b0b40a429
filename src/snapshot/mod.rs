//! Snapshots: the whole state of a batch of cars as bytes, so that a restored copy continues
//! bit for bit like the original (pickle, `copy.deepcopy`, `get_state`/`set_state` in Python).
//!
//! # Format (version [`FORMAT_VERSION`] = 8)
//! ```text
//! MAGIC (8 bytes) | FORMAT_VERSION (u32, little-endian) | postcard((written_by, kind)) | postcard(body) | CRC-32 (u32, little-endian)
//! ```
//! The header is fixed-width up to the version, so that a snapshot of any other version is
//! named as such. `written_by` is the writing crate's version and `kind` the object (`"VecCore"`,
//! `"Batch"`); the body is the object's snapshot type (e.g. [`crate::rl::batch::BatchSnapshot`])
//! in postcard 1.x's documented wire format (serde derives; integers as varints, floats as their
//! IEEE bits, lengths as varint prefixes). The trailer is the CRC-32 (IEEE, `crc32fast`) of
//! every byte before it: a snapshot changed anywhere (a flipped bit, an overwrite, a cut, an
//! extension) is refused before any of it is parsed.
//!
//! Each component stores what it was *built from* (its configuration, validated again on load)
//! and its *dynamic state* (RNG positions, buffers, counters, memories), in a `…Snapshot` type
//! beside it with `snapshot()` and `restore(…)`. What is derived from the configuration (filter
//! coefficients, fractional weights, LQR designs and their caches, noise gains) is not stored but
//! rebuilt on load by the same constructors, and every stored length and position is checked
//! against the rebuilt object, so that no bytes can load an inconsistent object or panic.
//! Postcard reads from the slice it is given: a length prefix beyond the bytes left is an error,
//! never an allocation.
//!
//! [`FORMAT_VERSION`] changes whenever the layout or the meaning of any component changes; a
//! snapshot of another version is refused with an error that names both versions. Versions 1-4
//! were the hand-written `Reader`/`Writer` format of earlier releases; version 5 was this layout
//! before a residual base could schedule gain mode (its last action is four values now), and
//! version 6 before the LQR designs' effort scale (`lqr_effort_scale`) and the sliding law's
//! `f32` fractional memory, version 7 before the fault detector's tuning in every controller
//! configuration (`lqg_ftc`) and a stuck actuator froze at the force of the onset's command
//! (now at the force delivered just before the onset); none is read.

use serde::de::DeserializeOwned;
use serde::Serialize;

use crate::error::{Error, Result};

/// First bytes of every snapshot.
pub const MAGIC: [u8; 8] = *b"HALFCAR\x01";
/// Version of the snapshot format this release reads and writes.
pub const FORMAT_VERSION: u32 = 8;
/// Bytes of the magic and the version.
const PREFIX_BYTES: usize = MAGIC.len() + 4;
/// Bytes of the checksum trailer.
pub const CHECKSUM_BYTES: usize = 4;

/// The CRC-32 (IEEE) of `bytes`.
pub fn checksum(bytes: &[u8]) -> u32 {
    crc32fast::hash(bytes)
}

/// The error for a snapshot that does not parse or holds an invalid value.
pub fn corrupt(what: impl std::fmt::Display) -> Error {
    Error::invalid(
        "snapshot",
        "(bytes)",
        format!("a snapshot written by get_state()/pickle of this release (it is corrupt: {what})"),
    )
}

/// `value` in postcard bytes, without header or checksum (configuration fingerprints, tests).
pub fn encode<T: Serialize>(value: &T) -> Result<Vec<u8>> {
    postcard::to_allocvec(value)
        .map_err(|e| Error::invalid("snapshot", "(value)", format!("serialisable: {e}")))
}

/// A value read back from all of [`encode`]'s bytes.
pub fn decode<T: DeserializeOwned>(bytes: &[u8]) -> Result<T> {
    let (value, rest) = postcard::take_from_bytes(bytes).map_err(corrupt)?;
    if !rest.is_empty() {
        return Err(corrupt(format!("{} bytes left over", rest.len())));
    }
    Ok(value)
}

/// A whole snapshot of `value`, an object of `kind`: header, body and checksum.
pub fn to_bytes<T: Serialize>(kind: &str, value: &T) -> Result<Vec<u8>> {
    let mut bytes = Vec::from(MAGIC);
    bytes.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    let header = (env!("CARGO_PKG_VERSION"), kind);
    let encode_err = |e: postcard::Error| Error::invalid("snapshot", kind, format!("serialisable: {e}"));
    let mut bytes = postcard::to_extend(&header, bytes).map_err(encode_err)?;
    bytes = postcard::to_extend(value, bytes).map_err(encode_err)?;
    let sum = checksum(&bytes);
    bytes.extend_from_slice(&sum.to_le_bytes());
    Ok(bytes)
}

/// The object of `kind` in the snapshot `bytes` of [`to_bytes`]: checks the magic bytes, the
/// format version, the checksum, the kind and that every byte was read.
pub fn from_bytes<T: DeserializeOwned>(bytes: &[u8], kind: &str) -> Result<T> {
    if bytes.len() < MAGIC.len() || bytes[..MAGIC.len()] != MAGIC {
        return Err(Error::invalid(
            "snapshot",
            "(bytes)",
            "the bytes of a halfcar snapshot (get_state() or pickle); these do not start with its magic bytes",
        ));
    }
    let version = bytes
        .get(MAGIC.len()..PREFIX_BYTES)
        .and_then(|v| v.try_into().ok())
        .map(u32::from_le_bytes)
        .ok_or_else(|| corrupt(format!("{} bytes, too short for a snapshot header", bytes.len())))?;
    if version != FORMAT_VERSION {
        return Err(Error::invalid(
            "snapshot version",
            format!("{version} (written by halfcar {})", written_by(version, &bytes[PREFIX_BYTES..])),
            format!(
                "{FORMAT_VERSION}: this release (halfcar {}) reads only snapshots of format \
                 version {FORMAT_VERSION}; rebuild the environment from its arguments instead",
                env!("CARGO_PKG_VERSION")
            ),
        ));
    }
    // The checksum before anything else is parsed: corrupt bytes are named as such.
    let body = bytes.len().checked_sub(CHECKSUM_BYTES).filter(|&b| b >= PREFIX_BYTES).ok_or_else(|| {
        corrupt(format!("{} bytes, too short for a snapshot with its checksum", bytes.len()))
    })?;
    let mut stored = [0u8; CHECKSUM_BYTES];
    stored.copy_from_slice(&bytes[body..]);
    let (stored, actual) = (u32::from_le_bytes(stored), checksum(&bytes[..body]));
    if stored != actual {
        return Err(corrupt(format!(
            "its checksum does not match its bytes (stored {stored:#010x}, computed \
             {actual:#010x}): they were changed, cut or extended after get_state()/pickle wrote them"
        )));
    }
    let ((_written_by, got), rest): ((String, String), _) =
        postcard::take_from_bytes(&bytes[PREFIX_BYTES..body]).map_err(corrupt)?;
    if got != kind {
        return Err(Error::invalid("snapshot kind", got, format!("a snapshot of a {kind}")));
    }
    decode(rest)
}

/// The writer's crate version in the header of a snapshot of format `version` (`"?"` when it
/// does not parse): versions 1-4 wrote a u64-length-prefixed string after the version.
fn written_by(version: u32, after_version: &[u8]) -> String {
    let parsed = if version < 5 {
        after_version.get(..8).and_then(|n| {
            let n = usize::try_from(u64::from_le_bytes(n.try_into().ok()?)).ok()?;
            String::from_utf8(after_version.get(8..8usize.checked_add(n)?)?.to_vec()).ok()
        })
    } else {
        postcard::take_from_bytes::<String>(after_version).ok().map(|(s, _)| s)
    };
    parsed.filter(|s| s.len() <= 64).unwrap_or_else(|| "?".to_string())
}

/// Serde of a [`rand_pcg::Pcg64`] as its `(state, stream)`, which
/// [`rand_pcg::Pcg64::from_state`] takes back (any pair is a valid generator).
pub mod pcg64 {
    use rand_pcg::Pcg64;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    /// Write `rng` as `(state, stream)`.
    pub fn serialize<S: Serializer>(rng: &Pcg64, s: S) -> Result<S::Ok, S::Error> {
        (rng.state(), rng.stream()).serialize(s)
    }

    /// Read a generator back from `(state, stream)`.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Pcg64, D::Error> {
        let (state, stream) = <(u128, u128)>::deserialize(d)?;
        Ok(Pcg64::from_state(state, stream))
    }
}

/// `what` of `got` values where the rebuilt object has `want`, as an error.
pub fn check_len(what: &str, got: usize, want: usize) -> Result<()> {
    if got == want {
        Ok(())
    } else {
        Err(corrupt(format!("{what} of {got} values where the configuration gives {want}")))
    }
}
