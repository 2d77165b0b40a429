//! The batch of environment cars: bit-identical to lone cars whatever N or thread count,
//! next-step autoreset, untouched state on bad actions, and no panics on extreme actions.
use std::sync::Arc;

use halfcar::control::{ControllerConfig, ControllerKind};
use halfcar::model::road::RoadSpec;
use halfcar::rl::batch::Batch;
use halfcar::rl::env::{action_of, Action, ActionMode, EnvCar, EnvConfig, INFO_DIM, INFO_TRAVEL};

mod common;
use common::Out;

/// Deterministic pseudo-random actions in [-1.2, 1.2] (some beyond the clip range).
fn action(step: usize, car: usize, axle: usize) -> f64 {
    let h = halfcar::model::car::derive_seed((step * 1000 + car) as u64, axle as u64 + 7);
    (h >> 11) as f64 / (1u64 << 53) as f64 * 2.4 - 1.2
}

fn config(mode: ActionMode) -> EnvConfig {
    EnvConfig {
        action_mode: mode,
        max_episode_steps: 25,
        preview: 3,
        observe_fault: true,
        // A rough road so that some episodes terminate on the travel limit.
        road: RoadSpec::iso8608("E", 25.0).unwrap(),
        ..EnvConfig::default()
    }
}

/// One step of one car: observation, reward, terminated, truncated.
type Transition = (Vec<f32>, f64, bool, bool);

/// Lone cars seeded `seed + i`, stepped under the same actions, with a reset after each end.
fn lone_trajectories(cfg: &EnvConfig, n: usize, seed: u64, steps: usize) -> Vec<Vec<Transition>> {
    let cfg = Arc::new(cfg.clone());
    (0..n)
        .map(|i| {
            let mut car = EnvCar::new(cfg.clone(), seed + i as u64).unwrap();
            let mut obs = vec![0.0; cfg.obs_dim()];
            (0..steps)
                .map(|k| {
                    let r = car.step_autoreset(&[action(k, i, 0), action(k, i, 1)]);
                    car.observe(&mut obs);
                    (obs.clone(), r.reward, r.terminated, r.truncated)
                })
                .collect()
        })
        .collect()
}

#[test]
fn batch_cars_match_lone_cars_for_any_size_and_thread_count() {
    for mode in [ActionMode::Force, ActionMode::Gain] {
        let cfg = config(mode);
        let d = cfg.obs_dim();
        let steps = 80;
        for n in [1usize, 4, 33] {
            let lone = lone_trajectories(&cfg, n, 100, steps);
            for threads in [1usize, 2] {
                let mut batch = Batch::new(cfg.clone(), n, threads, 100).unwrap();
                let mut out = Out::new(n, d);
                batch.reset(Some(100), None, &mut out.obs, &mut out.info).unwrap();
                let mut ended = 0;
                for k in 0..steps {
                    let actions: Vec<f64> = (0..n).flat_map(|i| [action(k, i, 0), action(k, i, 1)]).collect();
                    batch.step(&actions, out.buffers()).unwrap();
                    for (i, car) in lone.iter().enumerate() {
                        let (obs, reward, term, trunc) = &car[k];
                        assert_eq!(&out.obs[i * d..(i + 1) * d], &obs[..], "{mode:?} n={n} car {i} step {k}");
                        assert_eq!(
                            out.reward[i].to_bits(),
                            reward.to_bits(),
                            "{mode:?} n={n} car {i} step {k}"
                        );
                        assert_eq!((out.terminated[i], out.truncated[i]), (*term, *trunc));
                        ended += usize::from(*term || *trunc);
                    }
                }
                assert!(ended > 0, "the test must cover episode ends");
            }
        }
    }
}

#[test]
fn next_step_autoreset_ignores_the_action_and_returns_the_reset_observation() {
    let cfg =
        EnvConfig { max_episode_steps: 3, road: RoadSpec::Flat { speed_mps: 10.0 }, ..EnvConfig::default() };
    let d = cfg.obs_dim();
    let mut batch = Batch::new(cfg.clone(), 2, 1, 0).unwrap();
    let mut out = Out::new(2, d);
    batch.reset(Some(0), None, &mut out.obs, &mut out.info).unwrap();
    let reset_obs = out.obs.clone();
    for k in 0..3 {
        batch.step(&[0.5, -0.5, 0.5, -0.5], out.buffers()).unwrap();
        assert_eq!(out.truncated, vec![k == 2; 2]);
        assert!(out.reward.iter().all(|r| *r < 0.0));
    }
    // The step after the end: reset, action ignored, reward 0, flags false.
    batch.step(&[1.0, 1.0, -1.0, -1.0], out.buffers()).unwrap();
    assert_eq!(out.obs, reset_obs);
    assert_eq!(out.reward, vec![0.0; 2]);
    assert_eq!(out.terminated, vec![false; 2]);
    assert_eq!(out.truncated, vec![false; 2]);
    assert!(batch.cars().iter().all(|c| c.steps() == 0));
}

#[test]
fn bad_actions_name_the_car_and_leave_the_state_untouched() {
    let cfg = EnvConfig::default();
    let d = cfg.obs_dim();
    let mut batch = Batch::new(cfg, 3, 1, 5).unwrap();
    let mut out = Out::new(3, d);
    batch.reset(Some(5), None, &mut out.obs, &mut out.info).unwrap();
    batch.step(&[0.1; 6], out.buffers()).unwrap();
    let before: Vec<_> = batch.cars().iter().map(|c| (*c.car().state(), c.steps())).collect();
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut actions = [0.0; 6];
        actions[5] = bad;
        let err = batch.step(&actions, out.buffers()).unwrap_err().to_string();
        assert!(err.contains("car 2"), "{err}");
    }
    let err = batch.step(&[0.0; 4], out.buffers()).unwrap_err().to_string();
    assert!(err.contains("actions"), "{err}");
    let after: Vec<_> = batch.cars().iter().map(|c| (*c.car().state(), c.steps())).collect();
    assert_eq!(before, after);
}

#[test]
fn full_force_bang_bang_never_panics_and_ends_episodes_cleanly() {
    let cfg = EnvConfig { road: RoadSpec::iso8608("H", 30.0).unwrap(), ..EnvConfig::default() };
    let d = cfg.obs_dim();
    let mut batch = Batch::new(cfg, 8, 1, 1).unwrap();
    let mut out = Out::new(8, d);
    batch.reset(Some(1), None, &mut out.obs, &mut out.info).unwrap();
    let mut terminated = 0;
    for k in 0..300 {
        let s = if k % 20 < 10 { 1.0 } else { -1.0 };
        batch.step(&[s, -s, s, s, -s, -s, 1e9, -1e9, s, 0.0, 0.0, s, s, s, -s, s], out.buffers()).unwrap();
        assert!(out.obs.iter().all(|v| v.is_finite() && v.abs() <= 10.0));
        assert!(out.reward.iter().all(|r| r.is_finite()));
        for i in 0..8 {
            if out.terminated[i] {
                terminated += 1;
                assert!(out.info[i * INFO_DIM + INFO_TRAVEL] == 1.0 || out.info[i * INFO_DIM + 21] == 1.0);
            }
        }
    }
    assert!(terminated > 0);
}

#[test]
fn passive_reward_is_of_order_one_on_class_b() {
    let cfg = EnvConfig::default();
    let mut car = EnvCar::new(Arc::new(cfg), 3).unwrap();
    let mut total = 0.0;
    for _ in 0..500 {
        let r = car.step(&[0.0, 0.0]);
        assert!(!r.terminated);
        total += r.reward;
    }
    let mean = total / 500.0;
    assert!((-3.0..-0.1).contains(&mean), "mean passive reward {mean}");
}

/// Reference actions of `name` driving a batch of `n` cars on `threads` threads, `steps` steps
/// (through episode ends), recorded with the resulting observations.
fn reference_run(
    mode: ActionMode,
    name: &str,
    n: usize,
    threads: usize,
    steps: usize,
) -> (Vec<f32>, Vec<f32>) {
    let cfg = EnvConfig { road: RoadSpec::iso8608("D", 20.0).unwrap(), ..config(mode) };
    let d = cfg.obs_dim();
    let mut batch = Batch::new(cfg, n, threads, 7).unwrap();
    let controller = ControllerConfig::defaults(ControllerKind::parse(name).unwrap());
    let mut policy = batch.reference_policy(&controller).unwrap();
    let mut out = Out::new(n, d);
    batch.reset(Some(7), None, &mut out.obs, &mut out.info).unwrap();
    let (mut actions, mut obs) = (Vec::new(), Vec::new());
    let mut a32 = vec![0.0f32; 2 * n];
    for _ in 0..steps {
        batch.reference_actions(&mut policy, &mut a32).unwrap();
        // Asking again in the same period does not advance the controllers.
        let mut again = vec![0.0f32; 2 * n];
        batch.reference_actions(&mut policy, &mut again).unwrap();
        assert_eq!(a32, again);
        assert!(a32.iter().all(|a| (-1.0..=1.0).contains(a)));
        let a64: Vec<f64> = a32.iter().map(|&a| f64::from(a)).collect();
        batch.step(&a64, out.buffers()).unwrap();
        actions.extend_from_slice(&a32);
        obs.extend_from_slice(&out.obs);
    }
    (actions, obs)
}

#[test]
fn reference_actions_are_deterministic_across_sizes_and_thread_counts() {
    for (mode, name) in
        [(ActionMode::Force, "rbf_fosmc_ftc"), (ActionMode::Force, "smc"), (ActionMode::Gain, "rbf_fosmc")]
    {
        let steps = 60; // past the 25-step truncation twice
        let (one, one_obs) = reference_run(mode, name, 40, 1, steps);
        assert!(one.iter().any(|a| a.abs() > 1e-3), "{name}: the controller acts");
        for threads in [2usize, 4] {
            let (many, many_obs) = reference_run(mode, name, 40, threads, steps);
            assert_eq!(one, many, "{mode:?} {name}: {threads} threads");
            assert_eq!(one_obs, many_obs, "{mode:?} {name}: {threads} threads");
        }
        // Car i does not depend on the batch size: the first 5 cars of a batch of 5.
        let (small, _) = reference_run(mode, name, 5, 1, steps);
        for k in 0..steps {
            assert_eq!(&small[k * 10..(k + 1) * 10], &one[k * 80..k * 80 + 10], "{name} step {k}");
        }
    }
}

#[test]
fn gain_mode_rbf_policy_learns_from_the_env_laws_sliding_variables_even_joining_late() {
    use halfcar::control::rbf::RbfGain;
    let cfg = EnvConfig { road: RoadSpec::iso8608("D", 20.0).unwrap(), ..config(ActionMode::Gain) };
    let (n, d) = (3, cfg.obs_dim());
    let k_max = cfg.k_max;
    let mut batch = Batch::new(cfg, n, 1, 11).unwrap();
    let mut out = Out::new(n, d);
    batch.reset(Some(11), None, &mut out.obs, &mut out.info).unwrap();
    // Seven periods under other gains, so that the law's memory is not the policy's start.
    for step in 0..7 {
        let a: Vec<f64> = (0..2 * n).map(|k| action(step, k / 2, k % 2)).collect();
        batch.step(&a, out.buffers()).unwrap();
    }
    let controller = ControllerConfig::defaults(ControllerKind::RbfFosmc);
    let mut policy = batch.reference_policy(&controller).unwrap();
    let phi = controller.sliding.boundary;
    let mut nets: Vec<[RbfGain; 2]> = (0..n)
        .map(|_| [0, 1].map(|i| RbfGain::new(controller.rbf, controller.sliding.gain[i]).unwrap()))
        .collect();
    let mut a32 = vec![0.0f32; 2 * n];
    // Within the 25-step episode: no reset on the way.
    for step in 7..22 {
        batch.reference_actions(&mut policy, &mut a32).unwrap();
        for (i, net) in nets.iter_mut().enumerate() {
            let s = batch.cars()[i].law_sliding().unwrap();
            let k = [net[0].update(s[0], s[2], phi[0]), net[1].update(s[1], s[3], phi[1])];
            let want = [0, 1].map(|j| (2.0 * k[j] / k_max[j] - 1.0).clamp(-1.0, 1.0) as f32);
            assert_eq!(&a32[2 * i..2 * i + 2], &want, "car {i} step {step}");
        }
        let a64: Vec<f64> = a32.iter().map(|&a| f64::from(a)).collect();
        batch.step(&a64, out.buffers()).unwrap();
    }
}

#[test]
fn reference_policy_refuses_mismatched_batches_and_gain_mode_misfits() {
    let batch = Batch::new(config(ActionMode::Gain), 3, 1, 0).unwrap();
    for name in ["passive", "rbf_fosmc_ftc"] {
        let c = ControllerConfig::defaults(ControllerKind::parse(name).unwrap());
        assert!(batch.reference_policy(&c).unwrap_err().to_string().contains("gain mode"), "{name}");
    }
    let mut other_law = ControllerConfig::defaults(ControllerKind::RbfFosmc);
    other_law.sliding.lambda *= 2.0;
    assert!(batch.reference_policy(&other_law).unwrap_err().to_string().contains("gain_law_params"));
    let force = Batch::new(config(ActionMode::Force), 4, 1, 0).unwrap();
    let mut policy = force.reference_policy(&ControllerConfig::defaults(ControllerKind::Smc)).unwrap();
    let mut out = vec![0.0f32; 6];
    assert!(batch.reference_actions(&mut policy, &mut out).is_err(), "4 controllers for 3 cars");
    let mut out = vec![0.0f32; 7];
    assert!(force.reference_actions(&mut policy, &mut out).is_err(), "wrong buffer length");
}

#[test]
fn lock_step_groups_match_cars_stepped_one_by_one() {
    use halfcar::model::params::{DamperLaw, Params};
    use halfcar::rl::fault_sampler::FaultSamplerConfig;
    use halfcar::rl::randomisation::DomainRandomisation;
    // Four cars at different points of their episodes: force and gain mode, one with the literal
    // damper law, random faults and parameters per episode, rough roads (terminations inside a
    // control period) and short horizons of different lengths (resets at different steps).
    let make = |i: usize| {
        let mode = if i % 2 == 0 { ActionMode::Force } else { ActionMode::Gain };
        let mut cfg = EnvConfig { max_episode_steps: 9 + 4 * i as u32, ..config(mode) };
        if i == 3 {
            cfg.params = Params { damper_law: DamperLaw::Literal, ..Params::default() };
        }
        let mut car = EnvCar::new(Arc::new(cfg), 40 + i as u64).unwrap();
        car.set_fault_sampler(Some(Arc::new(FaultSamplerConfig::default()))).unwrap();
        let dr =
            DomainRandomisation { mass: 0.2, stiffness: 0.2, damping: 0.2, ..DomainRandomisation::default() };
        car.set_randomisation(Some(Arc::new(dr))).unwrap();
        car
    };
    let mut group: [EnvCar; 4] = std::array::from_fn(make);
    let mut lone: Vec<EnvCar> = (0..4).map(make).collect();
    let (mut terminated, mut ends) = (0, 0);
    for step in 0..150 {
        let actions: [Action; 4] =
            std::array::from_fn(|i| action_of(&[action(step, i, 0), action(step, i, 1)]));
        let results = EnvCar::step_autoreset_lanes(&mut group, actions, &[]);
        for (i, (g, l)) in group.iter().zip(&mut lone).enumerate() {
            let r = l.step_autoreset(&actions[i]);
            assert_eq!(results[i].reward.to_bits(), r.reward.to_bits(), "car {i} step {step}");
            assert_eq!((results[i].terminated, results[i].truncated), (r.terminated, r.truncated));
            let (mut og, mut ol) = (vec![0.0f32; g.config().obs_dim()], vec![0.0f32; l.config().obs_dim()]);
            let (mut ig, mut il) = ([0.0; INFO_DIM], [0.0; INFO_DIM]);
            g.observe(&mut og);
            l.observe(&mut ol);
            g.info(&mut ig);
            l.info(&mut il);
            let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&og), bits(&ol), "car {i} step {step}");
            assert_eq!(ig.map(f64::to_bits), il.map(f64::to_bits), "car {i} step {step}");
            terminated += usize::from(r.terminated);
            ends += usize::from(r.terminated || r.truncated);
        }
    }
    assert!(terminated > 0 && ends > terminated, "{terminated} terminations, {ends} ends");
}

/// A car built with `EnvCar::sibling` (as `Batch::new` builds cars 1..N, sharing car 0's
/// gain-law weights) steps and saves bit for bit like one built alone, before and after steps,
/// in both modes (force mode builds no law and stores none).
#[test]
fn sibling_cars_step_and_save_like_cars_built_alone() {
    let save = |car: &EnvCar| halfcar::snapshot::encode(&car.snapshot()).unwrap();
    for mode in [ActionMode::Force, ActionMode::Gain] {
        let cfg = Arc::new(config(mode));
        let first = EnvCar::new(cfg.clone(), 3).unwrap();
        let mut alone = EnvCar::new(cfg.clone(), 11).unwrap();
        let mut sibling = first.sibling(11).unwrap();
        assert_eq!(save(&alone), save(&sibling), "{mode:?} fresh");
        for step in 0..120 {
            let a = [action(step, 0, 0), action(step, 0, 1)];
            let (x, y) = (alone.step_autoreset(&a), sibling.step_autoreset(&a));
            assert_eq!(x.reward.to_bits(), y.reward.to_bits(), "{mode:?} step {step}");
            assert_eq!((x.terminated, x.truncated), (y.terminated, y.truncated));
        }
        assert_eq!(save(&alone), save(&sibling), "{mode:?} after 120 steps");
        let bytes = save(&alone);
        let loaded = EnvCar::restore(cfg.clone(), halfcar::snapshot::decode(&bytes).unwrap()).unwrap();
        assert_eq!(save(&loaded), save(&alone), "{mode:?} reloaded");
    }
}
