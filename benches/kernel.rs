//! The bare plant kernel: what an env step would cost if it were only the physics. N cars, each
//! advanced by one control period (10 plant steps of 1 ms): the RK4 step of the project's plant
//! ([`plant::rk4_step`], [`plant::rk4_step_in_lanes`]) under the ISO 8608 class B road at 60 km/h as
//! the exactly sampled first-order (OU) process of `halfcar::model::road` (coefficients from
//! [`road::sampled_first_order`], update `z⁺ = decay z + sigma ξ`), the rear wheel on a delay ring
//! of the front (linear interpolation, as `RoadState`), the forces held at `U` and handed to the step
//! with `DT` as run-time values, as the env's are. No actuator, faults, metrics, reward,
//! observation. `cargo bench --bench kernel`; throughput is plant steps (car × substep), so
//! criterion's time per element is ns per plant step per car.
//!
//! Variants, each at N = 16 and 4096:
//! - `scalar/car_major`: car by car, each car's 10 steps in a row (the order an env steps a car);
//! - `scalar/step_major`: substep by substep over all cars (consecutive RK4 chains independent);
//! - `lanes4`: groups of 4 cars in lock-step through [`plant::rk4_step_in_lanes`], the states in
//!   lanes for the whole period (the env's order and layout);
//! - `lanes4_avx2`: the same compiled for AVX2 (where the CPU has it, as the env's group step);
//! - `*_predrawn`: the same with the normals read from a block drawn outside the timed loop;
//! - `normal_draws`: the normals alone, one `Pcg64` per car (`StandardNormal`, as the road draws).
#[macro_use]
#[path = "common/clock.rs"]
mod clock;

use criterion::measurement::Measurement;
use criterion::{BenchmarkId, Criterion, Throughput};
use halfcar::model::params::Params;
use halfcar::model::plant::{self, State, STATE_DIM};
use halfcar::model::road::{self, ISO_N0, ISO_N00};
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_pcg::Pcg64;
use std::hint::black_box;

/// Plant step, s.
const DT: f64 = 1e-3;
/// Plant steps per control period.
const SUBSTEPS: usize = 10;
/// Lanes of a lock-step group.
const L: usize = 4;
/// Held actuator forces `[front, rear]`, N.
const U: [f64; 2] = [10.0, -5.0];

/// N cars' plant and road state, car `i`'s delay ring at `ring[i * len..(i + 1) * len]`.
struct Fleet {
    p: Params,
    lanes: plant::LaneParams<L>,
    x: Vec<State>,
    /// OU state (front height), m, and the rear height, m, per car.
    z: Vec<f64>,
    rear: Vec<f64>,
    ring: Vec<f64>,
    len: usize,
    /// Plant steps so far (the ring's write position is `step % len`).
    step: usize,
    decay: f64,
    sigma: f64,
    delay_steps: usize,
    delay_frac: f64,
    rng: Vec<Pcg64>,
    /// Normals for one period of every car, `noise[i * SUBSTEPS + s]`.
    noise: Vec<f64>,
}

impl Fleet {
    fn new(n: usize) -> Self {
        let p = Params::default();
        let speed = 60.0 / 3.6;
        let a = 2.0 * std::f64::consts::PI * ISO_N00 * speed;
        let q = road::iso8608_intensity(road::iso_class_roughness("B").expect("class"), ISO_N0, speed, false);
        let (decay, sigma) = road::sampled_first_order(a, q, DT);
        let delay = p.wheelbase() / speed / DT;
        let delay_steps = delay.floor() as usize;
        let len = delay_steps + 2;
        let mut rng: Vec<Pcg64> = (0..n as u64).map(Pcg64::seed_from_u64).collect();
        let noise = (0..n * SUBSTEPS).map(|k| StandardNormal.sample(&mut rng[k / SUBSTEPS])).collect();
        Fleet {
            lanes: plant::LaneParams::gather([&p; L]),
            p,
            x: vec![[0.0; STATE_DIM]; n],
            z: vec![0.0; n],
            rear: vec![0.0; n],
            ring: vec![0.0; n * len],
            len,
            step: 0,
            decay,
            sigma,
            delay_steps,
            delay_frac: delay - delay_steps as f64,
            rng,
            noise,
        }
    }

    /// Car `i`'s road over plant step `k` (≥ 1) under normal `xi`: `(start, end)` heights
    /// `[front, rear]`, m; the new front goes into the ring.
    #[inline(always)]
    fn road(&mut self, i: usize, k: usize, xi: f64) -> ([f64; 2], [f64; 2]) {
        let start = [self.z[i], self.rear[i]];
        let z = self.decay * self.z[i] + self.sigma * xi;
        let ring = &mut self.ring[i * self.len..(i + 1) * self.len];
        let w = k % self.len;
        ring[w] = z;
        let at = |ago: usize| ring[if ago <= w { w - ago } else { w + self.len - ago }];
        let newer = at(self.delay_steps);
        let rear = newer + self.delay_frac * (at(self.delay_steps + 1) - newer);
        (self.z[i], self.rear[i]) = (z, rear);
        (start, [z, rear])
    }

    #[inline(always)]
    fn xi(&mut self, i: usize, s: usize, drawn: bool) -> f64 {
        if drawn {
            StandardNormal.sample(&mut self.rng[i])
        } else {
            self.noise[i * SUBSTEPS + s]
        }
    }

    /// One control period, car by car (`step_major`: substep by substep over the cars).
    fn period_scalar(&mut self, step_major: bool, drawn: bool) {
        let (n, k0) = (self.x.len(), self.step);
        let one = |f: &mut Fleet, i: usize, s: usize| {
            let xi = f.xi(i, s, drawn);
            let (start, end) = f.road(i, k0 + s + 1, xi);
            f.x[i] = plant::rk4_step(&f.p, &f.x[i], start, end, U, DT);
        };
        if step_major {
            for s in 0..SUBSTEPS {
                for i in 0..n {
                    one(self, i, s);
                }
            }
        } else {
            for i in 0..n {
                for s in 0..SUBSTEPS {
                    one(self, i, s);
                }
            }
        }
        self.step += SUBSTEPS;
    }

    /// One control period in lock-step groups of [`L`] cars.
    fn period_lanes(&mut self, drawn: bool) {
        self.period_lanes_body(drawn)
    }

    /// [`Fleet::period_lanes`] compiled for AVX2, as the env's group step runs where the CPU
    /// has it (call only after `is_x86_feature_detected!("avx2")`).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn period_lanes_avx2(&mut self, drawn: bool) {
        self.period_lanes_body(drawn)
    }

    #[inline(always)]
    fn period_lanes_body(&mut self, drawn: bool) {
        let k0 = self.step;
        // The forces and step as values known at run time, as the env's are (not constants the
        // compiler could fold into the RK4 step).
        let (u, dt) = black_box(([[U[0]; L], [U[1]; L]], [DT; L]));
        for g in 0..self.x.len() / L {
            // The states in lanes for the whole period, as the env's lane run keeps them.
            let mut x = plant::to_lanes(&std::array::from_fn(|l| self.x[g * L + l]));
            for s in 0..SUBSTEPS {
                let (mut start, mut end) = ([[0.0; L]; 2], [[0.0; L]; 2]);
                for l in 0..L {
                    let xi = self.xi(g * L + l, s, drawn);
                    let (a, b) = self.road(g * L + l, k0 + s + 1, xi);
                    for c in 0..2 {
                        (start[c][l], end[c][l]) = (a[c], b[c]);
                    }
                }
                plant::rk4_step_in_lanes(&self.lanes, &mut x, start, end, u, dt);
            }
            for l in 0..L {
                self.x[g * L + l] = plant::lane_state(&x, l);
            }
        }
        self.step += SUBSTEPS;
    }

    /// The period's normals alone.
    fn draws(&mut self) -> f64 {
        let mut acc = 0.0;
        for r in &mut self.rng {
            for _ in 0..SUBSTEPS {
                let xi: f64 = StandardNormal.sample(r);
                acc += xi;
            }
        }
        acc
    }
}

fn kernel<M: Measurement>(c: &mut Criterion<M>) {
    let mut g = c.benchmark_group("kernel");
    for n in [16, 4096] {
        g.throughput(Throughput::Elements((n * SUBSTEPS) as u64));
        for (name, drawn) in [("", true), ("_predrawn", false)] {
            let mut f = Fleet::new(n);
            g.bench_function(BenchmarkId::new(format!("scalar/car_major{name}"), n), |b| {
                b.iter(|| f.period_scalar(false, drawn))
            });
            let mut f = Fleet::new(n);
            g.bench_function(BenchmarkId::new(format!("scalar/step_major{name}"), n), |b| {
                b.iter(|| f.period_scalar(true, drawn))
            });
            let mut f = Fleet::new(n);
            g.bench_function(BenchmarkId::new(format!("lanes4{name}"), n), |b| {
                b.iter(|| f.period_lanes(drawn))
            });
            #[cfg(target_arch = "x86_64")]
            if std::arch::is_x86_feature_detected!("avx2") {
                let mut f = Fleet::new(n);
                g.bench_function(BenchmarkId::new(format!("lanes4_avx2{name}"), n), |b| {
                    // SAFETY: the CPU has AVX2 (checked just above).
                    b.iter(|| unsafe { f.period_lanes_avx2(drawn) })
                });
            }
            black_box(&f.x);
        }
        let mut f = Fleet::new(n);
        g.bench_function(BenchmarkId::new("normal_draws", n), |b| b.iter(|| black_box(f.draws())));
    }
    g.finish();
}

bench_main!(kernel);
