//! Snapshots of the Rust core (proptest): a batch saved at any step and loaded back continues
//! bit for bit like the original (faults and samplers, randomisation, preview, residual base
//! controllers, reference policies, episode ends), a snapshot of another format version is
//! refused, and no corruption of the bytes can panic the loader.
use halfcar::control::{ControllerConfig, ControllerKind};
use halfcar::model::road::RoadSpec;
use halfcar::rl::batch::Batch;
use std::sync::Arc;

use halfcar::rl::env::{ActionMode, EnvCar, EnvConfig};
use halfcar::rl::fault_sampler::FaultSamplerConfig;
use halfcar::rl::randomisation::DomainRandomisation;
use halfcar::snapshot::{checksum, decode, encode, to_bytes, FORMAT_VERSION, MAGIC};
use proptest::prelude::*;

mod common;
use common::{load, save, Out};

fn config(kind: u8) -> EnvConfig {
    let base = EnvConfig {
        max_episode_steps: 30,
        road: RoadSpec::iso8608("D", 15.0).unwrap(),
        ..EnvConfig::default()
    };
    match kind {
        0 => EnvConfig { preview: 3, observe_fault: true, ..base },
        1 => EnvConfig {
            residual_on: Some(ControllerConfig::defaults(ControllerKind::Lqr)),
            control_steps: 5,
            ..base
        },
        _ => EnvConfig { action_mode: ActionMode::Gain, ..base },
    }
}

fn actions(seed: u64, k: usize, n: usize) -> Vec<f64> {
    (0..2 * n)
        .map(|j| {
            let h = halfcar::model::car::derive_seed(seed ^ (k as u64) << 20, j as u64);
            (h >> 11) as f64 / (1u64 << 53) as f64 * 2.6 - 1.3
        })
        .collect()
}

/// A batch of `kind` with `n` cars, samplers on, stepped `before` times.
fn batch_at(kind: u8, n: usize, threads: usize, before: usize, seed: u64) -> (Batch, Out) {
    let cfg = config(kind);
    let d = cfg.obs_dim();
    let mut batch = Batch::new(cfg, n, threads, seed).unwrap();
    batch
        .set_fault_sampler(Some(FaultSamplerConfig { onset_s: (0.0, 0.2), ..FaultSamplerConfig::default() }))
        .unwrap();
    if kind != 1 {
        let dr = DomainRandomisation { mass: 0.2, damping: 0.3, ..DomainRandomisation::default() };
        batch.set_randomisation(Some(dr)).unwrap();
    }
    let mut out = Out::new(n, d);
    batch.reset(Some(seed), None, &mut out.obs, &mut out.info).unwrap();
    for k in 0..before {
        batch.step(&actions(seed, k, n), out.buffers()).unwrap();
    }
    (batch, out)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn a_loaded_batch_continues_bit_for_bit(
        kind in 0u8..3,
        n in 1usize..6,
        threads in 1usize..3,
        before in 0usize..70,
        seed in any::<u64>(),
    ) {
        let (mut batch, mut out) = batch_at(kind, n, threads, before, seed);
        let mut policy = (kind != 1).then(|| {
            let name = if kind == 2 { ControllerKind::RbfFosmc } else { ControllerKind::RbfFosmcFtc };
            let mut cfg = ControllerConfig::defaults(name);
            if kind == 2 {
                cfg.sliding = batch.cars()[0].config().gain_law;
            }
            batch.reference_policy(&cfg).unwrap()
        });
        let mut pa = vec![0.0f32; 2 * n];
        if let Some(p) = policy.as_mut() {
            batch.reference_actions(p, &mut pa).unwrap();
        }
        let bytes = save(&batch);
        let mut twin = load(&bytes).unwrap();
        prop_assert_eq!(save(&twin), bytes.clone(), "save(load(s)) == s");
        let mut policy_twin = policy.as_ref().map(|p| {
            let b = encode(&p.snapshot()).unwrap();
            let period = batch.cars()[0].config().control_period();
            halfcar::rl::policy::ReferencePolicy::restore(period, decode(&b).unwrap()).unwrap()
        });
        let d = batch.obs_dim();
        let mut out_twin = Out::new(n, d);
        let (mut pb, mut pc) = (vec![0.0f32; 2 * n], vec![0.0f32; 2 * n]);
        for k in before..before + 60 {
            let mut a = actions(seed, k, n);
            if let (Some(p), Some(q)) = (policy.as_mut(), policy_twin.as_mut()) {
                batch.reference_actions(p, &mut pb).unwrap();
                twin.reference_actions(q, &mut pc).unwrap();
                prop_assert_eq!(&pb, &pc);
                for (x, y) in a.iter_mut().zip(&pb) {
                    *x = 0.5 * *x + f64::from(*y);
                }
            }
            batch.step(&a, out.buffers()).unwrap();
            twin.step(&a, out_twin.buffers()).unwrap();
            prop_assert_eq!(out.bits(), out_twin.bits(), "step {}", k);
        }
    }

    #[test]
    fn corrupt_snapshots_are_refused_never_panic(
        flips in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..8),
        cut in any::<prop::sample::Index>(),
    ) {
        let (batch, _) = batch_at(0, 2, 1, 5, 3);
        let good = save(&batch);
        let mut bad = good.clone();
        for (i, v) in &flips {
            let at = 12 + i.index(bad.len() - 12);
            bad[at] = *v;
        }
        if let Ok(mut b) = load(&bad) {
            // Whatever loads is a working batch.
            let d = b.obs_dim();
            let mut out = Out::new(b.len(), d);
            b.reset(Some(0), None, &mut out.obs, &mut out.info).unwrap();
            b.step(&vec![0.0; 2 * b.len()], out.buffers()).unwrap();
        }
        let truncated = &good[..cut.index(good.len())];
        prop_assert!(load(truncated).is_err());
    }
}

#[test]
fn another_format_version_is_refused_with_both_versions_named() {
    let (batch, _) = batch_at(0, 1, 1, 0, 0);
    let mut bytes = save(&batch);
    bytes[8..12].copy_from_slice(&(FORMAT_VERSION + 1).to_le_bytes());
    let err = load(&bytes).unwrap_err().to_string();
    assert!(
        err.contains(&format!("{}", FORMAT_VERSION + 1))
            && err.contains(&format!("format version {FORMAT_VERSION}")),
        "{err}"
    );
    assert!(load(b"HALFCAR").is_err());
    let wrong_kind = to_bytes("Something", &batch.snapshot()).unwrap();
    assert!(load(&wrong_kind).unwrap_err().to_string().contains("Something"));
}

/// Snapshots of format versions 3 and 4 (the hand-written format: after the version, the
/// writer's crate version as a u64-length-prefixed string) are refused, naming their version and
/// writer.
#[test]
fn hand_written_snapshots_are_refused_naming_their_version_and_writer() {
    assert_eq!(FORMAT_VERSION, 8);
    for version in [3u32, 4] {
        let mut old = MAGIC.to_vec();
        old.extend_from_slice(&version.to_le_bytes());
        old.extend_from_slice(&5u64.to_le_bytes());
        old.extend_from_slice(b"0.1.0");
        old.extend_from_slice(&5u64.to_le_bytes());
        old.extend_from_slice(b"Batch");
        old.extend_from_slice(&[0; 64]);
        let sum = checksum(&old);
        old.extend_from_slice(&sum.to_le_bytes());
        let err = load(&old).unwrap_err().to_string();
        assert!(
            err.contains(&format!("{version} (written by halfcar 0.1.0)"))
                && err.contains("format version 8"),
            "{err}"
        );
    }
}

/// Bytes with a valid checksum whose length prefix claims far more elements than follow are an
/// error, not an allocation (postcard reads from the slice; serde preallocates at most 1 MiB).
#[test]
fn a_hostile_length_prefix_is_an_error_not_an_allocation() {
    let cfg = EnvConfig::default();
    let mut bytes = MAGIC.to_vec();
    bytes.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    bytes.extend(encode(&("0.1.0", "Batch")).unwrap());
    bytes.extend(encode(&cfg).unwrap());
    // num_threads, autoreset, then 2⁶² cars and no bytes for them.
    bytes.extend(encode(&(1usize, true, 1u64 << 62)).unwrap());
    let sum = checksum(&bytes);
    bytes.extend_from_slice(&sum.to_le_bytes());
    let err = load(&bytes).unwrap_err().to_string();
    assert!(err.contains("corrupt"), "{err}");
}

/// A car's snapshot restored under another configuration is refused, naming what does not fit:
/// stored lengths and parts are checked against what the configuration rebuilds.
#[test]
fn a_car_snapshot_is_checked_against_the_configuration() {
    let base = EnvConfig { history: 2, preview: 2, ..EnvConfig::default() };
    let car = EnvCar::new(Arc::new(base.clone()), 1).unwrap();
    let snap = decode(&encode(&car.snapshot()).unwrap()).unwrap();
    assert!(EnvCar::restore(Arc::new(base.clone()), snap).is_ok());
    for (other, needle) in [
        (
            EnvConfig { history: 3, ..base.clone() },
            "observation history of 28 values where the configuration gives 42",
        ),
        (EnvConfig { preview: 0, ..base.clone() }, "road preview"),
        (EnvConfig { preview: 3, ..base.clone() }, "preview ring"),
        (EnvConfig { action_mode: ActionMode::Gain, ..base.clone() }, "gain-mode law"),
        (
            EnvConfig { residual_on: Some(ControllerConfig::defaults(ControllerKind::Lqr)), ..base.clone() },
            "residual base controller",
        ),
        (EnvConfig { dt: 5e-4, control_steps: 20, ..base.clone() }, "plant step"),
    ] {
        let snap = decode(&encode(&car.snapshot()).unwrap()).unwrap();
        let err = EnvCar::restore(Arc::new(other), snap).unwrap_err().to_string();
        assert!(err.contains(needle), "{needle} not in {err}");
    }
}

#[test]
fn autoreset_off_refuses_steps_until_the_ended_cars_are_reset() {
    let cfg = EnvConfig { max_episode_steps: 2, ..EnvConfig::default() };
    let d = cfg.obs_dim();
    let mut batch = Batch::new(cfg, 3, 1, 0).unwrap();
    batch.set_autoreset(false);
    let mut out = Out::new(3, d);
    batch.reset(Some(0), None, &mut out.obs, &mut out.info).unwrap();
    let a = vec![0.1; 6];
    batch.step(&a, out.buffers()).unwrap();
    batch.step(&a, out.buffers()).unwrap();
    assert!(out.truncated.iter().all(|&t| t));
    let before = save(&batch);
    let err = batch.step(&a, out.buffers()).unwrap_err().to_string();
    assert!(err.contains("cars [0, 1, 2]") && err.contains("autoreset is off"), "{err}");
    assert_eq!(save(&batch), before, "a refused step changes nothing");
    batch.reset(None, Some(&[true, true, true]), &mut out.obs, &mut out.info).unwrap();
    batch.step(&a, out.buffers()).unwrap();
}

#[test]
fn a_panicking_car_propagates_to_the_caller() {
    let (mut batch, mut out) = batch_at(0, 40, 2, 1, 0);
    batch.inject_panic(33).unwrap();
    let a = vec![0.0; 80];
    let caught = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| batch.step(&a, out.buffers())));
    assert!(caught.is_err());
}
