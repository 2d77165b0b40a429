//! Per-piece cost of one env step, to see what is plant arithmetic and what is bookkeeping:
//! `cargo bench --bench step`. Each piece runs on one car (or one batch) in a loop; the plant
//! step is 1 ms and a control period is 10 plant steps. `account/*` runs each piece over N cars
//! (N = 16 and 4096, each car's own state, so the cache sees what a batch does), one control
//! period per iteration: its time per element is the piece's share of one env-step.
#[macro_use]
#[path = "common/clock.rs"]
mod clock;

use criterion::measurement::Measurement;
use criterion::{BenchmarkId, Criterion, Throughput};
use halfcar::control::sliding::SlidingModeLaw;
use halfcar::control::{ControllerConfig, ControllerKind};
use halfcar::metrics::iso2631::WkFilter;
use halfcar::metrics::Metrics;
use halfcar::model::actuator::Actuator;
use halfcar::model::car::{Car, LaneRun};
use halfcar::model::fault::{Fault, FaultState};
use halfcar::model::params::Params;
use halfcar::model::plant;
use halfcar::model::road::{RoadSpec, RoadState};
use halfcar::rl::batch::{Batch, StepBuffers};
use halfcar::rl::env::{ActionMode, EnvCar, EnvConfig, INFO_DIM};
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_pcg::Pcg64;
use std::hint::black_box;
use std::sync::Arc;

const DT: f64 = 1e-3;
/// Plant steps per control period.
const SUBSTEPS: usize = 10;

fn road() -> RoadSpec {
    RoadSpec::iso8608("B", 60.0 / 3.6).expect("valid road")
}

/// One plant step's pieces: RK4 (4 derivatives; alone and four cars in lock-step), the outputs
/// (a 5th), the road, Wk, metrics.
fn pieces<M: Measurement>(c: &mut Criterion<M>) {
    let mut g = c.benchmark_group("plant_step");
    let p = Params::default();
    let mut x: plant::State = [0.01, 0.002, 0.0, 0.0, 0.1, 0.05, 0.0, 0.0];
    g.bench_function("rk4", |b| {
        b.iter(|| {
            x = plant::rk4_step(&p, black_box(&x), [0.0, 0.001], [0.0005, 0.0012], [10.0, -5.0], DT);
            if !x[0].is_finite() {
                x = [0.0; 8];
            }
        })
    });
    // Four cars' RK4 steps in lock-step (what a batch does): one iteration advances all four.
    let lanes = plant::LaneParams::gather([&p; 4]);
    let mut xs: [plant::State; 4] = std::array::from_fn(|l| x.map(|v| v * (1.0 + l as f64)));
    g.bench_function("rk4_lanes4", |b| {
        b.iter(|| {
            xs = plant::rk4_step_lanes(
                &lanes,
                black_box(&xs),
                [[0.0, 0.001]; 4],
                [[0.0005, 0.0012]; 4],
                [[10.0, -5.0]; 4],
                [DT; 4],
            );
            if !xs[0][0].is_finite() {
                xs = [[0.0; 8]; 4];
            }
        })
    });
    let road_in = plant::RoadInput { height: [0.001, 0.0], rate: [0.01, 0.0] };
    g.bench_function("outputs", |b| b.iter(|| plant::outputs(&p, black_box(&x), &road_in, [1.0, 2.0])));
    let mut r = RoadState::new(&road(), p.wheelbase(), DT, 1).expect("road");
    g.bench_function("road_advance", |b| b.iter(|| black_box(r.advance())));
    let mut wk = WkFilter::new(DT);
    let mut v = 0.1;
    g.bench_function("wk_filter", |b| {
        b.iter(|| {
            v = -0.999 * v + 0.001;
            black_box(wk.step(v))
        })
    });
    let mut m = Metrics::new(DT);
    let o = plant::outputs(&p, &x, &road_in, [1.0, 2.0]);
    g.bench_function("metrics_record", |b| {
        b.iter(|| m.record(black_box(&o), [1.0, 2.0], p.travel_limit, p.static_tire_load()))
    });
    let mut car = Car::new(p.clone(), &road(), Fault::default(), DT, 1).expect("car");
    g.bench_function("car_step", |b| b.iter(|| black_box(car.step([10.0, -5.0]).t)));
    g.finish();
}

/// One control period of one env car (10 plant steps, reward, termination), then the
/// observation and the info row.
fn env_period<M: Measurement>(c: &mut Criterion<M>) {
    let mut g = c.benchmark_group("env_period");
    for (name, mode) in [("force", ActionMode::Force), ("gain", ActionMode::Gain)] {
        let cfg = Arc::new(EnvConfig { action_mode: mode, ..EnvConfig::default() });
        let mut car = EnvCar::new(cfg.clone(), 1).expect("car");
        let mut obs = vec![0.0f32; cfg.obs_dim()];
        let mut info = vec![0.0; INFO_DIM];
        g.bench_function(format!("{name}/step"), |b| b.iter(|| black_box(car.step_autoreset(&[0.1, -0.1]))));
        g.bench_function(format!("{name}/observe"), |b| b.iter(|| car.observe(black_box(&mut obs))));
        g.bench_function(format!("{name}/info"), |b| b.iter(|| car.info(black_box(&mut info))));
    }
    g.finish();
}

/// One env step taken apart, N cars, one control period per iteration (throughput in env-steps):
/// - `plant`: RK4 and outputs in lock-step groups of 4 ([`plant::rk4_step_lanes`], [`plant::outputs_lanes`]);
/// - `road`: [`RoadState::advance`] of the ISO road (normal draw, OU update, delay line);
///   `road_flat` the same on a flat road (the delay line alone); `normal_draws` the draws alone;
/// - `actuator_faults`: [`Actuator::step`], [`FaultState::apply`] and the effectiveness, healthy;
/// - `metrics`: [`Metrics::record`] (sums, Wk, travel, lift-off, peak);
/// - `car_step`: [`Car::step_lanes`], all of the above plus the step record; `car_step/run` a
///   [`LaneRun`] of the period's steps (states and metrics in lanes, one record at its end);
/// - `observe`, `info`: one observation and info row per car;
/// - `gain_law`: the gain-mode law's command ([`SlidingModeLaw::demand`]); `ctrl/<name>`: a
///   reference controller's command (`Controller::command`) per car.
///
/// What is left of `batch_step` (reward, termination, period bookkeeping, the batch's loops) is
/// its time minus these.
fn account<M: Measurement>(c: &mut Criterion<M>) {
    let mut g = c.benchmark_group("account");
    let p = Params::default();
    for n in [16usize, 4096] {
        g.throughput(Throughput::Elements(n as u64));
        let lanes = plant::LaneParams::gather([&p; 4]);
        let mut xs: Vec<[plant::State; 4]> = vec![[[0.01, 0.002, 0.0, 0.0, 0.1, 0.05, 0.0, 0.0]; 4]; n / 4];
        let road_in = [plant::RoadInput { height: [0.001, 0.0], rate: [0.01, 0.0] }; 4];
        g.bench_function(BenchmarkId::new("plant", n), |b| {
            b.iter(|| {
                for x in xs.iter_mut() {
                    for _ in 0..SUBSTEPS {
                        let next = plant::rk4_step_lanes(
                            &lanes,
                            x,
                            [[0.0, 0.001]; 4],
                            [[0.0005, 0.0012]; 4],
                            [[10.0, -5.0]; 4],
                            [DT; 4],
                        );
                        black_box(plant::outputs_lanes(&lanes, &next, &road_in, [[10.0, -5.0]; 4]));
                        *x = next;
                    }
                }
            })
        });
        for (name, spec) in [("road", road()), ("road_flat", RoadSpec::Flat { speed_mps: 60.0 / 3.6 })] {
            let mut roads: Vec<RoadState> =
                (0..n as u64).map(|s| RoadState::new(&spec, p.wheelbase(), DT, s).expect("road")).collect();
            g.bench_function(BenchmarkId::new(name, n), |b| {
                b.iter(|| {
                    for r in roads.iter_mut() {
                        for _ in 0..SUBSTEPS {
                            black_box(r.advance());
                        }
                    }
                })
            });
        }
        let mut rngs: Vec<Pcg64> = (0..n as u64).map(Pcg64::seed_from_u64).collect();
        g.bench_function(BenchmarkId::new("normal_draws", n), |b| {
            b.iter(|| {
                for r in rngs.iter_mut() {
                    for _ in 0..SUBSTEPS {
                        let xi: f64 = StandardNormal.sample(r);
                        black_box(xi);
                    }
                }
            })
        });
        let fault = Fault::default();
        let mut acts: Vec<(Actuator, [FaultState; 2])> = vec![Default::default(); n];
        g.bench_function(BenchmarkId::new("actuator_faults", n), |b| {
            b.iter(|| {
                for (k, (a, fs)) in acts.iter_mut().enumerate() {
                    for s in 0..SUBSTEPS {
                        let t = (k * SUBSTEPS + s) as f64 * DT;
                        let before = a.force();
                        let healthy = a.step(&p, black_box([10.0, -5.0]), DT);
                        let faults = fault.actuators();
                        let f = [
                            fs[0].apply(&faults[0], t, healthy[0], before[0], p.force_limit),
                            fs[1].apply(&faults[1], t, healthy[1], before[1], p.force_limit),
                        ];
                        black_box((f, faults[0].effectiveness(t), faults[1].effectiveness(t)));
                    }
                }
            })
        });
        let o = plant::outputs(&p, &xs[0][0], &road_in[0], [1.0, 2.0]);
        let mut ms: Vec<Metrics> = (0..n).map(|_| Metrics::new(DT)).collect();
        g.bench_function(BenchmarkId::new("metrics", n), |b| {
            b.iter(|| {
                for m in ms.iter_mut() {
                    for _ in 0..SUBSTEPS {
                        m.record(black_box(&o), [1.0, 2.0], p.travel_limit, p.static_tire_load());
                    }
                }
            })
        });
        let mut cars: Vec<Car> = (0..n as u64)
            .map(|s| Car::new(p.clone(), &road(), Fault::default(), DT, s).expect("car"))
            .collect();
        g.bench_function(BenchmarkId::new("car_step", n), |b| {
            b.iter(|| {
                for group in cars.chunks_exact_mut(4) {
                    let [a, b2, c2, d] = group else { unreachable!() };
                    for _ in 0..SUBSTEPS {
                        Car::step_lanes(&mut [a, b2, c2, d], [[10.0, -5.0]; 4]);
                    }
                }
            })
        });
        // One lane run per period, as a batch steps its groups.
        g.bench_function(BenchmarkId::new("car_step/run", n), |b| {
            b.iter(|| {
                for group in cars.chunks_exact_mut(4) {
                    let [a, b2, c2, d] = group else { unreachable!() };
                    let mut group = [a, b2, c2, d];
                    let mut run = LaneRun::start(group.each_ref().map(|c| &**c));
                    for _ in 0..SUBSTEPS {
                        run.step(&mut group, [[10.0, -5.0]; 4]);
                    }
                    run.finish(&mut group);
                }
            })
        });
        for (name, mode) in [("force", ActionMode::Force), ("gain", ActionMode::Gain)] {
            let cfg = EnvConfig { action_mode: mode, ..EnvConfig::default() };
            let d = cfg.obs_dim();
            let batch = Batch::new(cfg, n, 1, 0).expect("batch");
            let (mut obs, mut info) = (vec![0.0f32; n * d], vec![0.0; n * INFO_DIM]);
            g.bench_function(BenchmarkId::new(format!("observe/{name}"), n), |b| {
                b.iter(|| {
                    for (car, o) in batch.cars().iter().zip(obs.chunks_mut(d)) {
                        car.observe(o);
                    }
                })
            });
            g.bench_function(BenchmarkId::new(format!("info/{name}"), n), |b| {
                b.iter(|| {
                    for (car, o) in batch.cars().iter().zip(info.chunks_mut(INFO_DIM)) {
                        car.info(o);
                    }
                })
            });
        }
        let law0 = SlidingModeLaw::new(EnvConfig::default().gain_law, 0.01).expect("law");
        let mut laws: Vec<SlidingModeLaw> = (0..n).map(|_| law0.fresh()).collect();
        g.bench_function(BenchmarkId::new("gain_law", n), |b| {
            b.iter(|| {
                for (law, car) in laws.iter_mut().zip(&cars) {
                    black_box(law.demand(car, [1.0, 0.5]));
                }
            })
        });
        for (name, kind) in [
            ("fosmc", ControllerKind::Fosmc),
            ("rbf_fosmc", ControllerKind::RbfFosmc),
            ("rbf_fosmc_ftc", ControllerKind::RbfFosmcFtc),
            ("lqr", ControllerKind::Lqr),
        ] {
            let cfg = ControllerConfig::defaults(kind);
            // As a reference policy holds them: the first built, the others its siblings; and
            // (`/built`) each built on its own, with its own weights.
            let mut shared = vec![cfg.build(0.01).expect("controller")];
            for _ in 1..n {
                let c = shared[0].sibling().unwrap_or_else(|| cfg.build(0.01).expect("controller"));
                shared.push(c);
            }
            let built: Vec<_> = (0..n).map(|_| cfg.build(0.01).expect("controller")).collect();
            for (suffix, mut ctrls) in [("", shared), ("/built", built)] {
                g.bench_function(BenchmarkId::new(format!("ctrl/{name}{suffix}"), n), |b| {
                    b.iter(|| {
                        for (ctrl, car) in ctrls.iter_mut().zip(&cars) {
                            black_box(ctrl.command(car));
                        }
                    })
                });
            }
        }
    }
    g.finish();
}

/// A whole batch step on one thread, force and gain mode: env-steps/s without Python.
fn batch<M: Measurement>(c: &mut Criterion<M>) {
    let mut g = c.benchmark_group("batch_step");
    for (mode, n) in
        [ActionMode::Force, ActionMode::Gain].into_iter().flat_map(|m| [(m, 16), (m, 256), (m, 4096)])
    {
        let cfg = EnvConfig { action_mode: mode, ..EnvConfig::default() };
        let d = cfg.obs_dim();
        let mut batch = Batch::new(cfg, n, 1, 0).expect("batch");
        let actions: Vec<f64> = (0..2 * n).map(|k| ((k % 7) as f64 - 3.0) / 10.0).collect();
        let (mut obs, mut rew) = (vec![0.0f32; n * d], vec![0.0; n]);
        let (mut te, mut tr, mut info) = (vec![false; n], vec![false; n], vec![0.0; n * INFO_DIM]);
        g.throughput(Throughput::Elements(n as u64));
        let name = if mode == ActionMode::Gain { "gain" } else { "force" };
        g.bench_with_input(BenchmarkId::new(name, n), &n, |b, _| {
            b.iter(|| {
                let out = StepBuffers {
                    obs: &mut obs,
                    reward: &mut rew,
                    terminated: &mut te,
                    truncated: &mut tr,
                    info: &mut info,
                };
                batch.step(&actions, out).expect("step")
            })
        });
    }
    g.finish();
}

bench_main!(pieces, env_period, batch, account);
