//! Validation of the fractional operators against closed forms (docs/paper-notes.md, C5):
//! `D^α t^k = Γ(k+1)/Γ(k+1−α) t^(k−α)`, `D^0.5 √t = √π/2`, `I^α 1 = t^α/Γ(1+α)`, the
//! Mittag-Leffler relaxation, first-order convergence of GL, the short-memory bound, and the
//! Oustaloup filter's `ω^α`, `απ/2` response in frequency and in time.
//!
//! Measured numbers are printed (`cargo test --release --test fractional -- --nocapture`).
use statrs::function::gamma::{gamma, ln_gamma};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::f64::consts::PI;

use halfcar::fractional::{
    gl_weights, Discretisation, GlConfig, GrunwaldLetnikov, Oustaloup, OustaloupConfig, MAX_MEMORY,
};
use halfcar::Error;

// ---------------------------------------------------------------------------------------------
// Allocation counter (per thread, so parallel tests do not disturb each other).

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> usize {
    ALLOCATIONS.with(|c| c.get())
}

// ---------------------------------------------------------------------------------------------
// Special functions.

/// `E_α(−z)` for `z ≥ 0` by its power series (fine for moderate z).
fn mittag_leffler_neg(alpha: f64, z: f64) -> f64 {
    if z == 0.0 {
        return 1.0;
    }
    let mut sum = 1.0;
    for k in 1..400 {
        let term = (k as f64 * z.ln() - ln_gamma(alpha * k as f64 + 1.0)).exp();
        sum += if k % 2 == 1 { -term } else { term };
        if term < 1e-17 && k > 10 {
            break;
        }
    }
    sum
}

#[test]
fn special_functions_are_right() {
    assert!((gamma(0.5) - PI.sqrt()).abs() < 1e-13);
    assert!((gamma(5.0) - 24.0).abs() < 1e-11);
    assert!((gamma(1.5) - PI.sqrt() / 2.0).abs() < 1e-13);
    assert!((ln_gamma(50.0) - 144.565_743_946_344_9).abs() < 1e-9);
    // E_1(−t) = e^{−t}, E_{1/2}(−z) = e^{z²} erfc(z): E_{1/2}(−1) = 0.427583576155807.
    assert!((mittag_leffler_neg(1.0, 2.0) - (-2.0f64).exp()).abs() < 1e-12);
    assert!((mittag_leffler_neg(0.5, 1.0) - 0.427_583_576_155_807).abs() < 1e-12);
}

// ---------------------------------------------------------------------------------------------
// Grünwald–Letnikov.

/// GL output at `t_k = k h`, `k = 0..=steps`, for samples of `f`.
fn gl_run(config: &GlConfig, steps: usize, f: impl Fn(f64) -> f64) -> Vec<f64> {
    let mut op = GrunwaldLetnikov::new(config).unwrap();
    (0..=steps).map(|k| op.step(f(k as f64 * config.dt))).collect()
}

/// Full-memory GL config long enough for `steps + 1` samples.
fn full(alpha: f64, h: f64, steps: usize) -> GlConfig {
    GlConfig { max_memory: steps + 1, ..GlConfig::new(alpha, h) }
}

#[test]
fn gl_weights_for_half_order() {
    let expected = [1.0, -0.5, -0.125, -0.0625, -0.0390625];
    let op = GrunwaldLetnikov::new(&GlConfig::new(0.5, 1e-3).with_memory(5)).unwrap();
    for (w, e) in op.weights().iter().zip(expected) {
        assert!((w - e).abs() < 1e-15, "{w} vs {e}");
    }
    assert_eq!(gl_weights(0.5, 5), expected.to_vec());
    // Integer orders: first difference and identity.
    assert_eq!(gl_weights(1.0, 4), vec![1.0, -1.0, 0.0, 0.0]);
    assert_eq!(gl_weights(0.0, 3), vec![1.0, 0.0, 0.0]);
}

#[test]
fn gl_power_law() {
    let (t_end, h) = (1.0, 1e-4);
    let steps = (t_end / h) as usize;
    for alpha in [0.3, 0.5, 0.8] {
        for k in [1, 2] {
            let y = gl_run(&full(alpha, h, steps), steps, |t| t.powi(k));
            let c = gamma(k as f64 + 1.0) / gamma(k as f64 + 1.0 - alpha);
            // Compare on t ∈ [0.1, 1] (the GL error is O(h) at fixed t > 0).
            let err = (steps / 10..=steps)
                .map(|i| {
                    let t = i as f64 * h;
                    ((y[i] - c * t.powf(k as f64 - alpha)) / (c * t.powf(k as f64 - alpha))).abs()
                })
                .fold(0.0, f64::max);
            eprintln!("D^{alpha} t^{k}: h = {h}, max relative error on [0.1, 1] = {err:.3e}");
            assert!(err < 2e-3, "alpha {alpha} k {k}: {err}");
        }
    }
}

#[test]
fn gl_integral_of_one() {
    let (t_end, h) = (2.0, 1e-4);
    let steps = (t_end / h) as usize;
    for order in [0.3, 0.5, 1.0, 1.5] {
        // Caputo is ignored for integrals: the result is the Riemann–Liouville integral of 1.
        let y = gl_run(&full(-order, h, steps), steps, |_| 1.0);
        let err = (steps / 20..=steps)
            .map(|i| {
                let exact = (i as f64 * h).powf(order) / gamma(1.0 + order);
                ((y[i] - exact) / exact).abs()
            })
            .fold(0.0, f64::max);
        eprintln!("I^{order} 1: h = {h}, max relative error on [0.1, 2] = {err:.3e}");
        assert!(err < 2e-3, "order {order}: {err}");
    }
}

#[test]
fn gl_half_derivative_of_sqrt() {
    let (t_end, h) = (1.0, 1e-4);
    let steps = (t_end / h) as usize;
    let y = gl_run(&full(0.5, h, steps), steps, f64::sqrt);
    let exact = PI.sqrt() / 2.0;
    let err = (steps / 10..=steps).map(|i| (y[i] - exact).abs() / exact).fold(0.0, f64::max);
    eprintln!("D^0.5 sqrt(t): h = {h}, max relative error on [0.1, 1] = {err:.3e}");
    assert!(err < 1e-4, "{err}");
}

/// Caputo relaxation `D^α y = −y`, `y(0) = 1`, by the implicit GL scheme through `affine_next`.
fn relaxation(alpha: f64, h: f64, steps: usize, memory: Option<usize>) -> Vec<f64> {
    let config = GlConfig { memory, ..full(alpha, h, steps) };
    let mut op = GrunwaldLetnikov::new(&config).unwrap();
    let mut y = Vec::with_capacity(steps + 1);
    y.push(1.0);
    assert_eq!(op.step(1.0), 0.0);
    for _ in 0..steps {
        let (gain, offset) = op.affine_next();
        let next = -offset / (gain + 1.0);
        let d = op.step(next);
        assert!((d + next).abs() < 1e-9 * (1.0 + next.abs()), "D^α y = {d}, −y = {}", -next);
        y.push(next);
    }
    y
}

/// Max error of the relaxation over `(0, t_end]`, and the error at `t_end`.
fn relaxation_error(alpha: f64, h: f64, t_end: f64) -> (f64, f64) {
    let steps = (t_end / h).round() as usize;
    let y = relaxation(alpha, h, steps, None);
    let err = |i: usize| (y[i] - mittag_leffler_neg(alpha, (i as f64 * h).powf(alpha))).abs();
    ((1..=steps).map(err).fold(0.0, f64::max), err(steps))
}

#[test]
fn gl_mittag_leffler_relaxation() {
    for alpha in [0.5, 0.8] {
        let (err, at_end) = relaxation_error(alpha, 1e-3, 3.0);
        eprintln!(
            "D^{alpha} y = -y: h = 1e-3, max |y - E_a(-t^a)| on (0, 3] = {err:.3e}, at t = 3: {at_end:.3e}"
        );
        assert!(err < 5e-3, "alpha {alpha}: {err}");
    }
}

fn power_law_error(alpha: f64, h: f64) -> f64 {
    let steps = (1.0 / h).round() as usize;
    let y = gl_run(&full(alpha, h, steps), steps, |t| t * t);
    (y[steps] - 2.0 / gamma(3.0 - alpha)).abs()
}

#[test]
fn gl_is_first_order_in_h() {
    let hs = [4e-3, 2e-3, 1e-3, 5e-4];
    for alpha in [0.3, 0.5, 0.8] {
        let errs: Vec<f64> = hs.iter().map(|&h| power_law_error(alpha, h)).collect();
        for (i, pair) in errs.windows(2).enumerate() {
            let ratio = pair[0] / pair[1];
            eprintln!(
                "D^{alpha} t^2 at t = 1: h = {} -> {}: error {:.3e} -> {:.3e}, ratio {ratio:.3}",
                hs[i],
                hs[i + 1],
                pair[0],
                pair[1]
            );
            assert!((1.7..=2.3).contains(&ratio), "alpha {alpha}: ratio {ratio}");
        }
    }
    // The same for the Mittag-Leffler relaxation at t = 2. (The max over (0, 2] sits near
    // t = 0, where the solution behaves like t^α and the error only falls like h^α.)
    for alpha in [0.5, 0.8] {
        let (m1, e1) = relaxation_error(alpha, 2e-3, 2.0);
        let (m2, e2) = relaxation_error(alpha, 1e-3, 2.0);
        let ratio = e1 / e2;
        eprintln!(
            "relaxation alpha {alpha} at t = 2: h 2e-3 -> 1e-3: {e1:.3e} -> {e2:.3e}, ratio {ratio:.3} \
             (max over (0, 2]: {m1:.3e} -> {m2:.3e}, ratio {:.3})",
            m1 / m2
        );
        assert!((1.7..=2.3).contains(&ratio), "alpha {alpha}: ratio {ratio}");
    }
}

#[test]
fn gl_short_memory_error_is_bounded_and_decreases_with_memory() {
    let (alpha, h, t_end) = (0.5, 1e-3, 20.0);
    let steps = (t_end / h) as usize;
    let f = |t: f64| (2.0 * t).sin();
    let reference = gl_run(&full(alpha, h, steps), steps, f);
    let mut last = f64::INFINITY;
    for memory in [250, 1000, 4000, 16000] {
        let y = gl_run(&GlConfig::new(alpha, h).with_memory(memory), steps, f);
        let err = (0..=steps).map(|i| (y[i] - reference[i]).abs()).fold(0.0, f64::max);
        // Podlubny: |E| ≤ M (L h)^{−α} / |Γ(1 − α)| with M = sup|f − f(0)| = 1.
        let bound = (memory as f64 * h).powf(-alpha) / gamma(1.0 - alpha).abs();
        eprintln!(
            "short memory L = {memory} ({} s): max error vs full {err:.3e}, bound {bound:.3e}",
            memory as f64 * h
        );
        assert!(err <= bound, "L {memory}: {err} > {bound}");
        assert!(err < last, "L {memory}: {err} not below {last}");
        last = err;
    }
    // A memory as long as the run is the full memory.
    let y = gl_run(&GlConfig::new(alpha, h).with_memory(steps + 1), steps, f);
    assert!(y.iter().zip(&reference).all(|(a, b)| (a - b).abs() < 1e-12));
}

#[test]
fn gl_affine_next_predicts_step_and_ring_buffer_wraps() {
    for (caputo, memory, alpha) in [(true, 7, 0.5), (false, 7, 0.5), (true, 1, 0.8), (false, 13, -0.7)] {
        let mut op =
            GrunwaldLetnikov::new(&GlConfig::new(alpha, 0.01).with_memory(memory).with_caputo(caputo))
                .unwrap();
        let xs: Vec<f64> = (0..40).map(|k| (0.37 * k as f64).sin() + 0.5).collect();
        for (k, &x) in xs.iter().enumerate() {
            let (g, o) = op.affine_next();
            let y = op.step(x);
            assert!((y - (g * x + o)).abs() < 1e-12, "k {k}: {y} vs {}", g * x + o);
            // Direct sum over the last `memory` samples.
            let n = (k + 1).min(memory);
            let x0 = if caputo && alpha > 0.0 { xs[0] } else { 0.0 };
            let direct: f64 =
                (0..n).map(|j| op.weights()[j] * (xs[k - j] - x0)).sum::<f64>() * 0.01f64.powf(-alpha);
            assert!((y - direct).abs() < 1e-9 * (1.0 + direct.abs()), "k {k}: {y} vs {direct}");
        }
        // Reset gives the same outputs again.
        let first_pass: Vec<f64> = {
            op.reset();
            xs.iter().map(|&x| op.step(x)).collect()
        };
        op.reset();
        assert!(xs.iter().zip(&first_pass).all(|(&x, &y)| op.step(x) == y));
    }
}

#[test]
fn gl_caputo_differs_from_riemann_liouville_by_the_initial_value_term() {
    // D^α of a constant c: Caputo 0, Riemann–Liouville c t^{−α}/Γ(1−α).
    let (alpha, h, steps) = (0.5, 1e-4, 10_000);
    let caputo = gl_run(&full(alpha, h, steps), steps, |_| 3.0);
    let rl = gl_run(&full(alpha, h, steps).with_caputo(false), steps, |_| 3.0);
    assert!(caputo.iter().all(|&v| v.abs() < 1e-9));
    let exact = 3.0 / gamma(1.0 - alpha);
    assert!((rl[steps] - exact).abs() / exact < 1e-3, "{} vs {exact}", rl[steps]);
}

/// `f32` storage of the samples: within its rounding bound of the `f64` operator
/// (`2⁻²⁴ Σ|wⱼ| max|x| h^{−α}`), the Caputo form of a constant still 0 to rounding (its first
/// sample is taken as stored), and a snapshot continues bit for bit.
#[test]
fn gl_f32_storage_stays_within_its_rounding_bound() {
    for (alpha, caputo) in [(0.5, true), (0.5, false), (-0.5, true), (0.8, false)] {
        let config = GlConfig::new(alpha, 0.01).with_memory(100).with_caputo(caputo);
        let (mut exact, mut stored) =
            (GrunwaldLetnikov::new(&config).unwrap(), GrunwaldLetnikov::<f32>::build(&config).unwrap());
        let bound = 2f64.powi(-24)
            * stored.weights().iter().map(|w| w.abs()).sum::<f64>()
            * 2.5
            * 0.01f64.powf(-alpha);
        let mut worst = 0.0f64;
        for k in 0..400 {
            let x = 1.3 * (0.21 * k as f64).sin() + 1.1;
            let (a, b) = (exact.step(x), stored.step(x));
            worst = worst.max((a - b).abs());
            assert!((a - b).abs() <= bound * 1.01, "α {alpha} k {k}: {a} vs {b} (bound {bound})");
        }
        assert!(worst > 0.0, "f32 storage should round somewhere");
        let snap = stored.snapshot().clone();
        let mut copy = GrunwaldLetnikov::<f32>::build(&config).unwrap();
        copy.restore(snap).unwrap();
        assert!((0..50).all(|k| copy.step(k as f64 * 0.1) == stored.step(k as f64 * 0.1)));
    }
    let mut constant = GrunwaldLetnikov::<f32>::build(&GlConfig::new(0.5, 0.01).with_memory(100)).unwrap();
    assert!((0..300).all(|_| constant.step(0.1).abs() < 1e-12));
}

#[test]
fn gl_step_does_not_allocate() {
    let mut op = GrunwaldLetnikov::new(&GlConfig::new(0.5, 1e-3).with_memory(512)).unwrap();
    let mut acc = 0.0;
    let before = allocations();
    for k in 0..5000 {
        acc += op.step((k as f64 * 1e-3).sin());
        acc += op.affine_next().1;
    }
    assert_eq!(allocations(), before, "GL step allocated");
    assert!(acc.is_finite());
}

#[test]
fn gl_rejects_bad_settings() {
    let bad = [
        (GlConfig::new(2.5, 1e-3), "alpha"),
        (GlConfig::new(f64::NAN, 1e-3), "alpha"),
        (GlConfig::new(0.5, 0.0), "dt"),
        (GlConfig::new(0.5, -1e-3), "dt"),
        (GlConfig::new(0.5, f64::INFINITY), "dt"),
        (GlConfig::new(0.5, 1e-3).with_memory(0), "memory"),
        (GlConfig::new(0.5, 1e-3).with_memory(MAX_MEMORY + 1), "memory"),
        (GlConfig { max_memory: 0, ..GlConfig::new(0.5, 1e-3) }, "max_memory"),
        (GlConfig::new(2.0, 1e-200), "dt"),
    ];
    for (config, field) in bad {
        match GrunwaldLetnikov::new(&config) {
            Err(Error::OutOfRange { field: f, .. }) => assert_eq!(f, field),
            other => panic!("{config:?}: expected an error on {field}, got {other:?}"),
        }
    }
    assert!(GrunwaldLetnikov::new(&GlConfig::new(-2.0, 1e-3)).is_ok());
}

// ---------------------------------------------------------------------------------------------
// Oustaloup.

fn oustaloup(alpha: f64, dt: f64, method: Discretisation) -> Oustaloup {
    Oustaloup::new(&OustaloupConfig { method, ..OustaloupConfig::new(alpha, dt) }).unwrap()
}

/// Max magnitude (relative) and phase (degrees) errors of `response` against `(jω)^α` on a
/// log grid over `[lo, hi]`.
fn response_errors(alpha: f64, lo: f64, hi: f64, response: impl Fn(f64) -> (f64, f64)) -> (f64, f64) {
    let n = 400;
    (0..=n).fold((0.0, 0.0), |(em, ep), i| {
        let w = lo * (hi / lo).powf(i as f64 / n as f64);
        let (mag, phase) = response(w);
        let dm = (mag / w.powf(alpha) - 1.0).abs();
        let dp = (phase - alpha * PI / 2.0).abs().to_degrees();
        (f64::max(em, dm), f64::max(ep, dp))
    })
}

#[test]
fn oustaloup_poles_zeros_and_gains() {
    let f = oustaloup(0.5, 1e-3, Discretisation::Exact);
    assert_eq!(f.zeros().len(), 11);
    assert_eq!(f.poles().len(), 11);
    assert!((f.gain() - 100.0).abs() < 1e-12);
    // Zeros below their poles for a derivative, interleaved, inside the band.
    for (i, (&z, &p)) in f.zeros().iter().zip(f.poles()).enumerate() {
        assert!(z < p && z > 1e-3 && p < 1e4);
        if i + 1 < f.zeros().len() {
            assert!(p < f.zeros()[i + 1]);
        }
    }
    // DC gain ωb^α, high-frequency gain ωh^α.
    assert!((f.frequency_response(1e-9).0 / 1e-3f64.powf(0.5) - 1.0).abs() < 1e-6);
    assert!((f.dc_gain() / 1e-3f64.powf(0.5) - 1.0).abs() < 1e-9);
    assert!((f.frequency_response(1e12).0 / 100.0 - 1.0).abs() < 1e-6);
}

#[test]
fn oustaloup_continuous_response_follows_s_alpha() {
    for alpha in [0.3, 0.5, 0.8, -0.5, -0.8] {
        let f = oustaloup(alpha, 1e-3, Discretisation::Exact);
        // One decade inside the band [1e-3, 1e4].
        let (em, ep) = response_errors(alpha, 1e-2, 1e3, |w| f.frequency_response(w));
        // One and a half decades inside.
        let (em15, ep15) =
            response_errors(alpha, 10f64.powf(-1.5), 10f64.powf(2.5), |w| f.frequency_response(w));
        eprintln!(
            "Oustaloup continuous alpha {alpha}: [1e-2, 1e3] mag {:.3} %, phase {ep:.2} deg; \
             [3.2e-2, 3.2e2] mag {:.3} %, phase {ep15:.2} deg",
            100.0 * em,
            100.0 * em15
        );
        assert!(em < 0.05 && em15 < 0.05, "alpha {alpha}: magnitude {em}");
        assert!(ep15 < 3.0, "alpha {alpha}: phase {ep15} deg");
        if alpha.abs() <= 0.5 {
            assert!(ep < 3.0, "alpha {alpha}: phase {ep} deg");
        }
    }
}

#[test]
fn oustaloup_discrete_response_follows_s_alpha_below_nyquist() {
    let dt = 1e-3; // Nyquist 3142 rad/s; check up to 100 rad/s, 1/30 of it.
    for method in [Discretisation::Exact, Discretisation::Tustin] {
        for alpha in [0.3, 0.5, 0.8, -0.5, -0.8] {
            let f = oustaloup(alpha, dt, method);
            let (em, ep) = response_errors(alpha, 1e-2, 1e2, |w| f.discrete_frequency_response(w));
            let (em15, ep15) =
                response_errors(alpha, 10f64.powf(-1.5), 1e2, |w| f.discrete_frequency_response(w));
            // The discrete filter against the continuous approximation it discretises.
            let (dm, dp) = (0..=200).fold((0.0f64, 0.0f64), |(dm, dp), i| {
                let w = 1e-2 * 1e4f64.powf(i as f64 / 200.0);
                let (c, d) = (f.frequency_response(w), f.discrete_frequency_response(w));
                (dm.max((d.0 / c.0 - 1.0).abs()), dp.max((d.1 - c.1).abs().to_degrees()))
            });
            eprintln!(
                "Oustaloup {method:?} dt {dt} alpha {alpha}: [1e-2, 1e2] mag {:.3} %, phase {ep:.2} deg; \
                 [3.2e-2, 1e2] phase {ep15:.2} deg; vs continuous: mag {:.3} %, phase {dp:.3} deg",
                100.0 * em,
                100.0 * dm
            );
            assert!(em < 0.05 && em15 < 0.05, "{method:?} alpha {alpha}: magnitude {em}");
            assert!(ep15 < 3.0, "{method:?} alpha {alpha}: phase {ep15} deg");
            if alpha.abs() <= 0.5 {
                assert!(ep < 3.0, "{method:?} alpha {alpha}: phase {ep} deg");
            }
            assert!(dm < 0.01 && dp < 2.0, "{method:?} alpha {alpha}: {dm}, {dp} deg");
        }
    }
}

/// Amplitude and phase of the `omega` component of `y` over whole periods.
fn fit_sine(y: &[f64], omega: f64, dt: f64, start: usize) -> (f64, f64) {
    let (mut s, mut c) = (0.0, 0.0);
    for (i, v) in y.iter().enumerate().skip(start) {
        let t = i as f64 * dt;
        s += v * (omega * t).sin();
        c += v * (omega * t).cos();
    }
    let n = (y.len() - start) as f64;
    let (a, b) = (2.0 * s / n, 2.0 * c / n);
    (a.hypot(b), b.atan2(a))
}

#[test]
fn oustaloup_on_a_sine_matches_the_analytic_fractional_derivative() {
    let dt = 1e-3;
    let period_samples = 625; // ω = 2π/0.625 s ≈ 10.05 rad/s, in band, whole periods.
    let omega = 2.0 * PI / (period_samples as f64 * dt);
    let steps = 48 * period_samples; // 30 s
    let start = steps - 16 * period_samples; // fit over the last 10 s
    for method in [Discretisation::Exact, Discretisation::Tustin] {
        for alpha in [0.5, 0.8, -0.5] {
            let mut f = oustaloup(alpha, dt, method);
            let y: Vec<f64> = (0..steps).map(|k| f.step((omega * k as f64 * dt).sin())).collect();
            let (amp, phase) = fit_sine(&y, omega, dt, start);
            let (amp_err, phase_err) =
                (amp / omega.powf(alpha) - 1.0, (phase - alpha * PI / 2.0).to_degrees());
            // Against the analytic ω^α sin(ωt + απ/2) sample by sample. A fractional integral of
            // order β = −α started at t = 0 keeps a memory tail t^{β−1}/(ω Γ(β)) (+ O(t^{β−3})),
            // which the filter reproduces (its slowest poles are far below ω).
            let tail =
                |t: f64| if alpha < 0.0 { t.powf(-alpha - 1.0) / (omega * gamma(-alpha)) } else { 0.0 };
            let max_err = (start..steps)
                .map(|k| {
                    let t = k as f64 * dt;
                    (y[k] - omega.powf(alpha) * (omega * t + alpha * PI / 2.0).sin() - tail(t)).abs()
                })
                .fold(0.0, f64::max)
                / omega.powf(alpha);
            let (dmag, dphase) = f.discrete_frequency_response(omega);
            eprintln!(
                "Oustaloup {method:?} alpha {alpha} on sin({omega:.3} t): amplitude error {:.3} %, phase error \
                 {phase_err:.3} deg, max |y - analytic| / amplitude {max_err:.3e}; fit vs filter response: \
                 {:.2e}, {:.2e} deg",
                100.0 * amp_err,
                amp / dmag - 1.0,
                (phase - dphase).to_degrees()
            );
            assert!(amp_err.abs() < 0.02, "{method:?} alpha {alpha}: amplitude {amp_err}");
            assert!(phase_err.abs() < 1.0, "{method:?} alpha {alpha}: phase {phase_err} deg");
            assert!(max_err < 0.03, "{method:?} alpha {alpha}: {max_err}");
            assert!((amp / dmag - 1.0).abs() < 1e-3 && (phase - dphase).abs().to_degrees() < 0.1);
        }
    }
}

#[test]
fn oustaloup_agrees_with_gl_on_a_sine() {
    // Two independent discretisations of D^0.5 sin(ωt) after transients.
    let (alpha, dt, omega) = (0.5, 1e-3, 10.0);
    let steps = 30_000;
    let mut f = oustaloup(alpha, dt, Discretisation::Exact);
    let mut gl = GrunwaldLetnikov::new(&GlConfig::new(alpha, dt).with_memory(steps)).unwrap();
    let mut worst: f64 = 0.0;
    for k in 0..steps {
        let x = (omega * k as f64 * dt).sin();
        let (a, b) = (f.step(x), gl.step(x));
        if k > 20_000 {
            worst = worst.max((a - b).abs());
        }
    }
    let rel = worst / omega.powf(alpha);
    eprintln!(
        "Oustaloup vs GL on sin(10 t), alpha 0.5, t in [20, 30] s: max difference / amplitude {rel:.3e}"
    );
    assert!(rel < 0.03, "{rel}");
}

#[test]
fn oustaloup_reset_to_starts_in_steady_state() {
    let mut f = oustaloup(0.5, 1e-3, Discretisation::Exact);
    f.reset_to(2.0);
    let expected = 2.0 * f.dc_gain();
    for _ in 0..1000 {
        let y = f.step(2.0);
        assert!((y - expected).abs() < 1e-9 * expected, "{y} vs {expected}");
    }
    f.reset();
    let first = f.step(2.0);
    assert!(first > 10.0 * expected, "a step from rest kicks: {first}");
}

#[test]
fn oustaloup_step_does_not_allocate() {
    let mut f = oustaloup(0.5, 1e-3, Discretisation::Tustin);
    let mut acc = 0.0;
    let before = allocations();
    for k in 0..5000 {
        acc += f.step((k as f64 * 1e-3).sin());
    }
    assert_eq!(allocations(), before, "Oustaloup step allocated");
    assert!(acc.is_finite());
}

#[test]
fn oustaloup_rejects_bad_settings() {
    let base = OustaloupConfig::new(0.5, 1e-3);
    let bad = [
        (OustaloupConfig { alpha: 1.0, ..base }, "alpha"),
        (OustaloupConfig { alpha: -1.0, ..base }, "alpha"),
        (OustaloupConfig { alpha: f64::NAN, ..base }, "alpha"),
        (OustaloupConfig { dt: 0.0, ..base }, "dt"),
        (OustaloupConfig { order: 0, ..base }, "order"),
        (OustaloupConfig { order: 51, ..base }, "order"),
        (OustaloupConfig { band: (0.0, 1e4), ..base }, "band[0]"),
        (OustaloupConfig { band: (1e4, 1e-3), ..base }, "band[1]"),
        (OustaloupConfig { band: (1.0, f64::INFINITY), ..base }, "band[1]"),
        (OustaloupConfig { band: (1e-300, 1e300), ..base }, "band[1]"),
    ];
    for (config, field) in bad {
        match Oustaloup::new(&config) {
            Err(Error::OutOfRange { field: f, .. }) => assert_eq!(f, field),
            other => panic!("{config:?}: expected an error on {field}, got {other:?}"),
        }
    }
    assert_eq!(Discretisation::parse("Tustin"), Ok(Discretisation::Tustin));
    assert_eq!(Discretisation::parse("exact"), Ok(Discretisation::Exact));
    assert!(matches!(Discretisation::parse("euler"), Err(Error::Invalid { field, .. }) if field == "method"));
}

#[test]
fn operators_are_clone_and_send() {
    fn assert_traits<T: Clone + Send + 'static>() {}
    assert_traits::<GrunwaldLetnikov>();
    assert_traits::<Oustaloup>();
    // A clone carries its state and runs independently (e.g. on another thread).
    let mut op = GrunwaldLetnikov::new(&GlConfig::new(0.5, 1e-3).with_memory(100)).unwrap();
    for k in 0..50 {
        op.step(k as f64);
    }
    let mut copy = op.clone();
    let y = std::thread::spawn(move || copy.step(50.0)).join().unwrap();
    assert_eq!(y, op.step(50.0));
}

/// Per-step cost (run with `--ignored --nocapture`): constant in the episode length.
#[test]
#[ignore]
fn per_step_cost() {
    use std::time::Instant;
    let time = |label: &str, mut step: Box<dyn FnMut(f64) -> f64>| {
        for (from, to) in [(0usize, 100_000usize), (100_000, 1_100_000)] {
            let start = Instant::now();
            let mut acc = 0.0;
            for k in from..to {
                acc += step((k as f64 * 1e-3).sin());
            }
            let ns = start.elapsed().as_nanos() as f64 / (to - from) as f64;
            eprintln!("{label}: steps {from}..{to}: {ns:.1} ns/step ({acc:.3e})");
        }
    };
    for memory in [100, 1000, 10_000] {
        let mut op = GrunwaldLetnikov::new(&GlConfig::new(0.5, 1e-3).with_memory(memory)).unwrap();
        time(&format!("GL L = {memory}"), Box::new(move |x| op.step(x)));
    }
    for order in [5, 10] {
        let mut f = Oustaloup::new(&OustaloupConfig { order, ..OustaloupConfig::new(0.5, 1e-3) }).unwrap();
        time(&format!("Oustaloup N = {order}"), Box::new(move |x| f.step(x)));
    }
}
