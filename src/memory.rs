//! Allocations whose size a user's argument sets: checked against a bound or the memory the
//! machine has before they are made, and made with `try_reserve`, so that a request that cannot
//! fit is refused with an error naming the argument instead of aborting the process.
use crate::error::{Error, Result};

/// Largest number of samples one per-car buffer (rear delay line, preview ring, resampled road
/// profile) may hold: 2²⁶ (512 MiB of f64; 18.6 h of road at 1 ms).
pub const MAX_BUFFER_SAMPLES: usize = 1 << 26;

/// Memory (bytes) the machine can still give: `MemAvailable` of `/proc/meminfo` where there is
/// one, else 16 GiB.
pub fn available_bytes() -> u64 {
    std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|text| {
            text.lines().find(|l| l.starts_with("MemAvailable:")).and_then(|l| {
                let kib: u64 = l.split_whitespace().nth(1)?.parse().ok()?;
                kib.checked_mul(1024)
            })
        })
        .unwrap_or(16 << 30)
}

fn human(bytes: f64) -> String {
    const UNITS: [&str; 6] = ["B", "KiB", "MiB", "GiB", "TiB", "PiB"];
    let mut v = bytes;
    let mut u = 0;
    while v >= 1024.0 && u + 1 < UNITS.len() {
        v /= 1024.0;
        u += 1;
    }
    format!("{v:.3} {}", UNITS[u])
}

/// `Ok` when `bytes` (an estimate, f64 so that it cannot overflow) fits in the memory available
/// now; else an error naming `field` (the argument that sized it) with its `value`, the
/// estimate and `hint` (how to ask for less).
pub fn check_budget(field: &str, value: f64, bytes: f64, hint: &str) -> Result<()> {
    let have = available_bytes() as f64;
    if bytes.is_finite() && bytes <= have {
        return Ok(());
    }
    Err(Error::range(
        field,
        value,
        format!(
            "a value whose memory fits: it needs about {}, {} are available; {hint}",
            human(bytes),
            human(have)
        ),
    ))
}

/// `Ok(count)` when `count` (a number of samples, f64 before rounding) is at most
/// [`MAX_BUFFER_SAMPLES`]; else an error naming `field` and its `value`, with `what` the buffer.
pub fn check_samples(field: &str, value: f64, count: f64, what: &str) -> Result<usize> {
    if count.is_finite() && count >= 0.0 && count <= MAX_BUFFER_SAMPLES as f64 {
        return Ok(count as usize);
    }
    Err(Error::range(
        field,
        value,
        format!(
            "a value for which {what} holds at most {MAX_BUFFER_SAMPLES} samples (it would hold {count:.3e})"
        ),
    ))
}

/// An empty vector with room for `n` elements, or an error naming `field` when the allocator
/// refuses (never an abort).
pub fn try_with_capacity<T>(field: &str, n: usize) -> Result<Vec<T>> {
    let mut v = Vec::new();
    v.try_reserve_exact(n).map_err(|e| {
        Error::invalid(
            field,
            format!("{n} elements of {} bytes", std::mem::size_of::<T>()),
            format!("an allocation the machine can make ({e})"),
        )
    })?;
    Ok(v)
}

/// `n` copies of `value`, or an error naming `field` when the allocator refuses.
pub fn try_filled<T: Clone>(field: &str, n: usize, value: T) -> Result<Vec<T>> {
    let mut v = try_with_capacity(field, n)?;
    v.resize(n, value);
    Ok(v)
}
