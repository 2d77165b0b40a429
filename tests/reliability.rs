//! Reliability of the Rust core (issue 19): steps in interruptible slices give the same cars as
//! one step, a snapshot whose bytes changed anywhere is refused by its checksum, configuration
//! differences are named field by field, and long runs stay inside physical bounds.
use halfcar::control::{ControllerConfig, ControllerKind};
use halfcar::metrics::cost::RewardWeights;
use halfcar::model::car::Car;
use halfcar::model::fault::{ActuatorFault, Fault, FaultKind};
use halfcar::model::params::Params;
use halfcar::model::road::RoadSpec;
use halfcar::rl::batch::Batch;
use halfcar::rl::config_compare::{config_differences, config_fingerprint};
use halfcar::rl::env::EnvConfig;
use halfcar::rl::fault_sampler::FaultSamplerConfig;
use halfcar::sim;

mod common;
use common::{load, save, Out};

fn batch(n: usize, threads: usize) -> (Batch, Out) {
    let cfg = EnvConfig { max_episode_steps: 7, ..EnvConfig::default() };
    let d = cfg.obs_dim();
    let mut b = Batch::new(cfg, n, threads, 5).unwrap();
    b.set_fault_sampler(Some(FaultSamplerConfig::default())).unwrap();
    let mut out = Out::new(n, d);
    b.reset(Some(5), None, &mut out.obs, &mut out.info).unwrap();
    (b, out)
}

fn actions(n: usize, k: usize) -> Vec<f64> {
    (0..2 * n).map(|j| (((j * 7 + k * 13) % 17) as f64 / 8.5) - 1.0).collect()
}

#[test]
fn a_step_in_slices_is_the_step_in_one_piece() {
    for threads in [1, 2] {
        let (mut whole, mut out_whole) = batch(70, threads);
        let (mut sliced, mut out_sliced) = batch(70, threads);
        for k in 0..20 {
            let a = actions(70, k);
            whole.step(&a, out_whole.buffers()).unwrap();
            let mut asked = 0;
            let stopped = sliced
                .step_interruptible(&a, out_sliced.buffers(), 9, || {
                    asked += 1;
                    false
                })
                .unwrap();
            assert_eq!(stopped, None);
            // 70 cars in slices of 8 (9 rounded down to whole lane groups): 8 slices, 8 looks.
            assert_eq!(asked, 8);
            assert_eq!(out_whole.bits(), out_sliced.bits(), "step {k}, {threads} thread(s)");
        }
    }
}

#[test]
fn an_interrupted_step_stops_after_whole_slices() {
    let (mut b, mut out) = batch(40, 1);
    let (mut reference, mut out_ref) = batch(40, 1);
    let a = actions(40, 0);
    let stopped = b.step_interruptible(&a, out.buffers(), 16, || true).unwrap();
    assert_eq!(stopped, Some(16));
    reference.step(&a, out_ref.buffers()).unwrap();
    // The first 16 cars stepped as a whole step steps them; the others did not move.
    let d = b.obs_dim();
    assert_eq!(out.obs[..16 * d], out_ref.obs[..16 * d]);
    assert!(out.obs[16 * d..].iter().zip(&out_ref.obs[16 * d..]).any(|(x, y)| x != y));
    for i in 16..40 {
        assert_eq!(b.cars()[i].car().time(), 0.0, "car {i} moved");
    }
}

#[test]
fn every_single_bit_flip_of_a_snapshot_is_refused() {
    let (mut b, mut out) = batch(2, 1);
    for k in 0..5 {
        b.step(&actions(2, k), out.buffers()).unwrap();
    }
    let good = save(&b);
    assert!(load(&good).is_ok());
    // Every bit of every byte (the snapshot is a few kB).
    for i in 0..good.len() {
        for bit in 0..8 {
            let mut bad = good.clone();
            bad[i] ^= 1 << bit;
            let err = load(&bad).err().unwrap_or_else(|| panic!("byte {i} bit {bit} loaded"));
            let msg = err.to_string();
            assert!(
                msg.contains("checksum") || msg.contains("magic") || msg.contains("version"),
                "byte {i}: {msg}"
            );
        }
    }
}

#[test]
fn configuration_differences_are_named_field_by_field() {
    let a = EnvConfig::default();
    assert!(config_differences(&a, &a.clone()).is_empty());
    assert_eq!(config_fingerprint(&a), config_fingerprint(&a.clone()));
    let mut params = Params::default();
    params.set("body_mass", 700.0).unwrap();
    let b = EnvConfig {
        params,
        reward: RewardWeights { effort: 0.5, ..RewardWeights::default() },
        max_episode_steps: 10,
        control_steps: 20,
        terminate_on_travel: false,
        fault: Fault {
            front: ActuatorFault { kind: FaultKind::Gain { effectiveness: 0.5 }, onset_s: 0.0 },
            ..Fault::default()
        },
        road: RoadSpec::iso8608("C", 20.0).unwrap(),
        residual_on: Some(ControllerConfig::defaults(ControllerKind::Lqr)),
        ..EnvConfig::default()
    };
    assert_ne!(config_fingerprint(&a), config_fingerprint(&b));
    let diffs = config_differences(&a, &b).join("\n");
    for needle in [
        "params['body_mass']:",
        "reward_weights['effort']: 0.01 here, 0.5 in the snapshot",
        "max_episode_steps: 1000 here, 10 in the snapshot",
        "control_period: 0.01 s here, 0.02 s in the snapshot",
        "terminate_on_travel: true here, false in the snapshot",
        "faults:",
        "road:",
        "residual_on: None here, Some(Lqr) in the snapshot",
    ] {
        assert!(diffs.contains(needle), "{needle} not in\n{diffs}");
    }
    assert_eq!(diffs.lines().count(), 8, "{diffs}");
}

#[test]
fn a_run_reports_the_first_state_beyond_physical_bounds() {
    let road = RoadSpec::Flat { speed_mps: 10.0 };
    let mut car = Car::new(Params::default(), &road, Fault::default(), 1e-3, 0).unwrap();
    car.reset(0, [0.0, 0.0, 0.0, 0.0, 150.0, 0.0, 0.0, 0.0]);
    let r = sim::run(&mut car, 1000, 1, false, |_| Ok::<_, ()>([0.0; 2])).unwrap();
    assert_eq!(r.diverged_at, Some(1e-3));
    assert!(sim::diverged(&[0.0, 1.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], [0.0; 2]));
    assert!(!sim::diverged(&[0.0; 8], [0.0; 2]));
}

#[test]
fn a_run_in_pieces_is_the_run_in_one_piece() {
    let road = RoadSpec::iso8608("B", 60.0 / 3.6).unwrap();
    let config = ControllerConfig::defaults(ControllerKind::RbfFosmcFtc);
    let run = |pieces: usize| {
        let mut car = Car::new(Params::default(), &road, Fault::default(), 1e-3, 3).unwrap();
        car.reset(3, [0.0; 8]);
        let mut law = config.build(1e-2).unwrap();
        let mut control = |c: &Car| Ok::<_, ()>(law.command(c));
        let mut r = sim::Run::new(5000, 10, None);
        while !r.done() {
            r.advance(&mut car, pieces, &mut control).unwrap();
        }
        r.finish(&car)
    };
    assert_eq!(run(usize::MAX), run(333));
}
