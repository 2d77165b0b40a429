//! Fractional-order operators for the controller's sliding surface (paper eqs. 18-20, note C5):
//! a Grünwald–Letnikov operator with the short-memory principle ([`GrunwaldLetnikov`]) and the
//! Oustaloup recursive approximation of `s^α` ([`Oustaloup`]).
//!
//! Both are causal, sample-by-sample filters whose per-step cost is fixed at construction
//! (O(L) for a memory of L samples, O(N) for an Oustaloup filter of order N): it does not grow
//! with the episode length, and [`GrunwaldLetnikov::step`] / [`Oustaloup::step`] never allocate.
//!
//! Conventions: `α > 0` is a derivative of order α, `α < 0` an integral of order `|α|`, and
//! `α = 0` the identity. Time is in seconds, frequencies in rad/s, phases in radians.
use std::borrow::Cow;
use std::f64::consts::PI;
use std::sync::Arc;

use crate::error::{positive, Error};
use crate::Result;
use serde::{Deserialize, Serialize};

/// Largest Grünwald–Letnikov memory, in samples (2²² ≈ 4.2 million: 70 min at 1 ms, ~100 MB).
pub const MAX_MEMORY: usize = 1 << 22;

/// Full-memory length used by [`GlConfig::new`]: 16 384 samples (16.4 s at 1 ms).
pub const DEFAULT_MAX_MEMORY: usize = 1 << 14;

/// Largest Oustaloup order N (2N + 1 sections).
pub const MAX_ORDER: usize = 50;

/// Largest |α| of the Grünwald–Letnikov operator.
pub const GL_MAX_ORDER: f64 = 2.0;

/// How a [`GrunwaldLetnikov`] operator stores its past samples: `f64` (exact), or `f32` for half
/// the memory (each sample rounded to 24 significant bits, a relative error of at most 2⁻²⁴ ≈ 6e-8;
/// the weights and every sum stay `f64`).
pub trait Sample:
    Copy + Default + PartialEq + std::fmt::Debug + Serialize + for<'de> Deserialize<'de> + Send + Sync + 'static
{
    /// `x` as stored.
    fn store(x: f64) -> Self;
    /// The stored value as `f64`.
    fn load(self) -> f64;
}

impl Sample for f64 {
    #[inline(always)]
    fn store(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn load(self) -> f64 {
        self
    }
}

impl Sample for f32 {
    #[inline(always)]
    fn store(x: f64) -> Self {
        x as f32
    }
    #[inline(always)]
    fn load(self) -> f64 {
        f64::from(self)
    }
}

/// Dot product with eight partial sums (independent chains the compiler can vectorise without
/// reassociating floating-point sums). (A copy compiled for AVX2 and chosen at run time measured
/// no faster in gain mode and moved the rest of the crate's code: docs/performance.md.)
#[inline]
fn dot<S: Sample>(a: &[f64], b: &[S]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0; 8];
    let (ac, bc) = (a.chunks_exact(8), b.chunks_exact(8));
    let (ar, br) = (ac.remainder(), bc.remainder());
    for (x, y) in ac.zip(bc) {
        for i in 0..8 {
            acc[i] += x[i] * y[i].load();
        }
    }
    let tail: f64 = ar.iter().zip(br).map(|(x, y)| x * y.load()).sum();
    acc.iter().sum::<f64>() + tail
}

/// The Grünwald–Letnikov weights `w0 = 1, wj = (1 − (α+1)/j) w(j−1)`, i.e. `(−1)^j C(α, j)`, for
/// `j < len`. For α = 0.5 they start 1, −0.5, −0.125, −0.0625, −0.0390625.
pub fn gl_weights(alpha: f64, len: usize) -> Vec<f64> {
    let mut w = Vec::with_capacity(len);
    let mut prev = 1.0;
    for j in 0..len {
        if j > 0 {
            prev *= 1.0 - (alpha + 1.0) / j as f64;
        }
        w.push(prev);
    }
    w
}

/// Settings of a [`GrunwaldLetnikov`] operator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GlConfig {
    /// Order α in `[-2, 2]`: `> 0` derivative, `< 0` integral, `0` identity.
    pub alpha: f64,
    /// Sample period h (s), `> 0`.
    pub dt: f64,
    /// Short-memory length L in samples (`1..=MAX_MEMORY`): the sum runs over the last L samples
    /// (memory of `L·dt` s). `None` keeps the full memory up to `max_memory` samples, after which
    /// the operator continues as a short-memory one with `L = max_memory`.
    pub memory: Option<usize>,
    /// Full-memory length (samples) used when `memory` is `None`, `1..=MAX_MEMORY`.
    pub max_memory: usize,
    /// Caputo form (default `true`): the operator acts on `x − x(0)`, `x(0)` being the first
    /// sample after construction or [`GrunwaldLetnikov::reset`]. Applied to derivatives (α > 0)
    /// only: fractional integrals are the same in the Caputo and Riemann–Liouville senses. For
    /// `1 < α ≤ 2` only `x(0)` is removed, so the result is the Caputo derivative when `x'(0) = 0`.
    pub caputo: bool,
}

impl GlConfig {
    /// Order `alpha`, sample period `dt` (s), full memory up to [`DEFAULT_MAX_MEMORY`] samples,
    /// Caputo form.
    pub fn new(alpha: f64, dt: f64) -> Self {
        GlConfig { alpha, dt, memory: None, max_memory: DEFAULT_MAX_MEMORY, caputo: true }
    }

    /// The same settings with a short memory of `samples` samples.
    pub fn with_memory(self, samples: usize) -> Self {
        GlConfig { memory: Some(samples), ..self }
    }

    /// The same settings with the Caputo form switched on or off.
    pub fn with_caputo(self, caputo: bool) -> Self {
        GlConfig { caputo, ..self }
    }

    /// Check every field; errors name the field and its allowed range.
    pub fn validate(&self) -> Result<()> {
        if !(self.alpha.is_finite() && self.alpha.abs() <= GL_MAX_ORDER) {
            return Err(Error::range("alpha", self.alpha, format!("[-{GL_MAX_ORDER}, {GL_MAX_ORDER}]")));
        }
        positive("dt", self.dt)?;
        if !(self.dt.powf(-self.alpha).is_finite() && self.dt.powf(-self.alpha) > 0.0) {
            return Err(Error::range(
                "dt",
                self.dt,
                format!("> 0 with dt^-alpha finite (alpha = {})", self.alpha),
            ));
        }
        let (field, len) = match self.memory {
            Some(l) => ("memory", l),
            None => ("max_memory", self.max_memory),
        };
        if !(1..=MAX_MEMORY).contains(&len) {
            return Err(Error::range(field, len as f64, format!("an integer in [1, {MAX_MEMORY}] samples")));
        }
        Ok(())
    }

    /// The memory length L (samples) these settings give.
    pub fn memory_len(&self) -> usize {
        self.memory.unwrap_or(self.max_memory)
    }
}

/// Grünwald–Letnikov fractional operator of order α with the short-memory principle:
/// `y_k = h^{-α} Σ_{j<min(k+1, L)} wj x_{k−j}` (on `x − x(0)` in the Caputo form).
///
/// First order in h. The weights are computed once and shared by clones (a clone copies only the
/// ring buffer of past samples, `L` [`Sample`]s: 8·L bytes as `f64`, the default, 4·L as `f32`);
/// one [`step`](Self::step) costs O(L) and never allocates. Truncating the memory to `L·h` seconds
/// adds an error bounded by `sup|x − x(0)| (L h)^{-α} / |Γ(1 − α)|` for `0 < α < 1` (Podlubny).
/// A non-finite sample poisons the output until it has left the memory window.
#[derive(Debug, Clone, PartialEq)]
pub struct GrunwaldLetnikov<S: Sample = f64> {
    alpha: f64,
    dt: f64,
    caputo: bool,
    /// `h^{-α}`.
    scale: f64,
    /// `w_j`, `j < L` (shared by clones).
    weights: Arc<[f64]>,
    /// `Σ_{i≤j} w_i`, `j < L` (for the Caputo correction; shared by clones).
    cumulative: Arc<[f64]>,
    /// Ring buffer of the last L samples, newest at `head`, older ones at increasing indices.
    buffer: Vec<S>,
    head: usize,
    /// Samples in the buffer, `≤ L`.
    filled: usize,
    /// First sample since construction or reset.
    first: f64,
    /// Samples seen since construction or reset.
    steps: u64,
}

/// What a snapshot stores of a [`GrunwaldLetnikov`]: its memory (the weights are rebuilt from
/// its settings).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct GlSnapshot<'a, S: Sample = f64> {
    caputo: bool,
    /// The ring of the last L samples.
    buffer: Cow<'a, [S]>,
    head: usize,
    filled: usize,
    first: f64,
    steps: u64,
}

impl GrunwaldLetnikov {
    /// A validated operator storing its samples as `f64` (allocates its weights and buffer here,
    /// once).
    pub fn new(config: &GlConfig) -> Result<Self> {
        Self::build(config)
    }
}

impl<S: Sample> GrunwaldLetnikov<S> {
    /// A validated operator storing its samples as `S` (e.g. `GrunwaldLetnikov::<f32>::build`).
    pub fn build(config: &GlConfig) -> Result<Self> {
        config.validate()?;
        let len = config.memory_len();
        let weights = gl_weights(config.alpha, len);
        let cumulative = weights
            .iter()
            .scan(0.0, |acc, w| {
                *acc += w;
                Some(*acc)
            })
            .collect();
        Ok(GrunwaldLetnikov {
            alpha: config.alpha,
            dt: config.dt,
            caputo: config.caputo,
            scale: config.dt.powf(-config.alpha),
            weights: weights.into(),
            cumulative,
            buffer: vec![S::default(); len],
            head: 0,
            filled: 0,
            first: 0.0,
            steps: 0,
        })
    }

    /// Order α.
    pub fn alpha(&self) -> f64 {
        self.alpha
    }

    /// Sample period h (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Memory length L (samples).
    pub fn memory(&self) -> usize {
        self.weights.len()
    }

    /// Whether the Caputo form is on.
    pub fn caputo(&self) -> bool {
        self.caputo
    }

    /// Switch the Caputo form on or off; takes effect from the next step (the samples already in
    /// memory and the first sample are kept).
    pub fn set_caputo(&mut self, caputo: bool) {
        self.caputo = caputo;
    }

    /// The weights `w_j`, `j < L`.
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// Samples seen since construction or the last reset.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The operator's memory (samples, position, first sample, Caputo switch) for a snapshot;
    /// the weights come from its settings.
    pub fn snapshot(&self) -> GlSnapshot<'_, S> {
        GlSnapshot {
            caputo: self.caputo,
            buffer: Cow::Borrowed(&self.buffer),
            head: self.head,
            filled: self.filled,
            first: self.first,
            steps: self.steps,
        }
    }

    /// Take back the memory of [`GrunwaldLetnikov::snapshot`] of an operator of the same
    /// settings (the memory length must match, the position lie inside it).
    pub fn restore(&mut self, s: GlSnapshot<'_, S>) -> Result<()> {
        crate::snapshot::check_len("fractional memory", s.buffer.len(), self.buffer.len())?;
        let len = self.buffer.len();
        if s.head >= len || s.filled > len {
            return Err(crate::snapshot::corrupt(format!(
                "a fractional memory position {}/{} of {len}",
                s.head, s.filled
            )));
        }
        self.caputo = s.caputo;
        self.buffer.copy_from_slice(&s.buffer);
        self.head = s.head;
        self.filled = s.filled;
        self.first = s.first;
        self.steps = s.steps;
        Ok(())
    }

    /// Forget all past samples (and the initial value of the Caputo form).
    pub fn reset(&mut self) {
        self.buffer.iter_mut().for_each(|v| *v = S::default());
        self.head = 0;
        self.filled = 0;
        self.first = 0.0;
        self.steps = 0;
    }

    fn caputo_active(&self) -> bool {
        self.caputo && self.alpha > 0.0
    }

    /// `Σ_{i<m} w[i] · x_{k−i}` over the newest `m` samples in memory.
    #[inline]
    fn window_dot(&self, w: &[f64], m: usize) -> f64 {
        let len = self.buffer.len();
        let first = (len - self.head).min(m);
        dot(&w[..first], &self.buffer[self.head..self.head + first])
            + dot(&w[first..m], &self.buffer[..m - first])
    }

    /// Hint the cache to load this operator's ring of past samples (a batch does this for the
    /// cars it steps next).
    #[inline(always)]
    pub fn prefetch(&self) {
        crate::cache::prefetch_slice(&self.buffer);
    }

    /// Feed sample `x_k` and return the operator's output `y_k`. O(L), no allocation.
    #[inline]
    pub fn step(&mut self, x: f64) -> f64 {
        if self.steps == 0 {
            // As stored, so that the Caputo form of a constant is exactly 0 in any storage.
            self.first = S::store(x).load();
        }
        self.steps += 1;
        let len = self.buffer.len();
        self.head = if self.head == 0 { len - 1 } else { self.head - 1 };
        self.buffer[self.head] = S::store(x);
        self.filled = (self.filled + 1).min(len);
        let mut sum = self.window_dot(&self.weights, self.filled);
        if self.caputo_active() {
            sum -= self.first * self.cumulative[self.filled - 1];
        }
        self.scale * sum
    }

    /// `(gain, offset)` such that the next [`step`](Self::step)`(x)` returns `gain·x + offset`,
    /// without changing the state: the split that implicit schemes and controllers need (e.g.
    /// solving `D^α y = f(y)` for the new sample). O(L).
    pub fn affine_next(&self) -> (f64, f64) {
        if self.steps == 0 {
            // The first sample is also the Caputo initial value: the output is 0 whatever it is.
            return if self.caputo_active() { (0.0, 0.0) } else { (self.scale, 0.0) };
        }
        let n = (self.filled + 1).min(self.buffer.len());
        let mut offset = self.window_dot(&self.weights[1..], n - 1);
        if self.caputo_active() {
            offset -= self.first * self.cumulative[n - 1];
        }
        (self.scale * self.weights[0], self.scale * offset)
    }
}

/// How each first-order section of an [`Oustaloup`] filter is turned into a discrete one.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Discretisation {
    /// Matched pole-zero: every pole and zero `−p` maps exactly to `e^{−p h}`, the DC gain of each
    /// section is kept. Sections far above Nyquist become the static gains they are at the
    /// frequencies the filter can represent. (A zero-order-hold of the same sections would give
    /// their sub-sample spike a whole sample and badly overestimate the derivative.) Best
    /// magnitude; its phase lags the continuous filter's by roughly `0.8 α ωh/2` rad (1.2° for
    /// α = 0.5 at ω = 100 rad/s, h = 1 ms).
    #[default]
    Exact,
    /// Bilinear (Tustin) transform `s = (2/h)(1 − z⁻¹)/(1 + z⁻¹)`, no prewarping: the phase of the
    /// continuous filter at the warped frequency `(2/h) tan(ωh/2)` (< 0.01° off at ω h ≤ 0.1).
    /// Poles far above Nyquist land near `z = −1` and ring at Nyquist for a few samples.
    Tustin,
}

impl Discretisation {
    /// `"exact"` (also `"mpz"`, `"matched"`) or `"tustin"` (also `"bilinear"`), case-insensitive.
    pub fn parse(name: &str) -> Result<Self> {
        match name.to_ascii_lowercase().as_str() {
            "exact" | "mpz" | "matched" => Ok(Discretisation::Exact),
            "tustin" | "bilinear" => Ok(Discretisation::Tustin),
            _ => Err(Error::invalid("method", name, "\"exact\" or \"tustin\"")),
        }
    }
}

/// Settings of an [`Oustaloup`] filter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OustaloupConfig {
    /// Order α in `(-1, 1)`: `> 0` derivative, `< 0` integral.
    pub alpha: f64,
    /// Sample period h (s) of the discrete filter, `> 0`.
    pub dt: f64,
    /// N in `1..=MAX_ORDER`: the filter has 2N + 1 first-order sections.
    pub order: usize,
    /// Fitting band `(ωb, ωh)` in rad/s, `0 < ωb < ωh`. The approximation follows `s^α` well only
    /// about a decade inside it, and the discrete filter only well below Nyquist `π/h`; the note
    /// C5 asks for `ωh ≥ 1e4` rad/s (wheel hop sits near 95 rad/s).
    pub band: (f64, f64),
    /// Discretisation of the sections.
    pub method: Discretisation,
}

impl OustaloupConfig {
    /// Order `alpha`, sample period `dt`, N = 5, band `(1e-3, 1e4)` rad/s, exact discretisation.
    pub fn new(alpha: f64, dt: f64) -> Self {
        OustaloupConfig { alpha, dt, order: 5, band: (1e-3, 1e4), method: Discretisation::Exact }
    }

    /// Check every field; errors name the field and its allowed range.
    pub fn validate(&self) -> Result<()> {
        if !(self.alpha.is_finite() && self.alpha > -1.0 && self.alpha < 1.0) {
            return Err(Error::range("alpha", self.alpha, "(-1, 1)"));
        }
        positive("dt", self.dt)?;
        if !(1..=MAX_ORDER).contains(&self.order) {
            return Err(Error::range("order", self.order as f64, format!("an integer in [1, {MAX_ORDER}]")));
        }
        let (lo, hi) = self.band;
        positive("band[0]", lo)?;
        if !(hi.is_finite() && hi > lo && (hi / lo).is_finite()) {
            return Err(Error::range(
                "band[1]",
                hi,
                format!("finite and > band[0] = {lo} rad/s, with a finite ratio band[1]/band[0]"),
            ));
        }
        Ok(())
    }
}

/// One discrete first-order section `y = (b0 + b1 z⁻¹)/(1 + a1 z⁻¹) x`, direct form II transposed.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Section {
    b0: f64,
    b1: f64,
    a1: f64,
    s: f64,
}

impl Section {
    /// Discretise `(s + zero)/(s + pole)`.
    fn new(zero: f64, pole: f64, dt: f64, method: Discretisation) -> Self {
        match method {
            Discretisation::Exact => {
                let (a, b) = ((-zero * dt).exp(), (-pole * dt).exp());
                // DC gain zero/pole kept: g (1 − a)/(1 − b) = zero/pole, with expm1 for tiny p·h.
                let g = (zero / pole) * (-(-pole * dt).exp_m1()) / (-(-zero * dt).exp_m1());
                Section { b0: g, b1: -g * a, a1: -b, s: 0.0 }
            }
            Discretisation::Tustin => {
                let c = 2.0 / dt;
                let d0 = c + pole;
                Section { b0: (c + zero) / d0, b1: (zero - c) / d0, a1: (pole - c) / d0, s: 0.0 }
            }
        }
    }

    #[inline]
    fn step(&mut self, x: f64) -> f64 {
        let y = self.b0 * x + self.s;
        self.s = self.b1 * x - self.a1 * y;
        y
    }

    fn dc_gain(&self) -> f64 {
        (self.b0 + self.b1) / (1.0 + self.a1)
    }

    /// Complex gain at `z = e^{jθ}`, as (re, im).
    fn response(&self, theta: f64) -> (f64, f64) {
        let (c, s) = (theta.cos(), -theta.sin());
        let num = (self.b0 + self.b1 * c, self.b1 * s);
        let den = (1.0 + self.a1 * c, self.a1 * s);
        let m2 = den.0 * den.0 + den.1 * den.1;
        ((num.0 * den.0 + num.1 * den.1) / m2, (num.1 * den.0 - num.0 * den.1) / m2)
    }
}

/// Oustaloup's recursive approximation of `s^α` over `[ωb, ωh]`,
/// `G(s) = K Π_{k=−N..N} (s + ω'k)/(s + ωk)` with zeros `ω'k = ωb (ωh/ωb)^((k+N+(1−α)/2)/(2N+1))`,
/// poles `ωk = ωb (ωh/ωb)^((k+N+(1+α)/2)/(2N+1))` and `K = ωh^α`, run as a cascade of 2N + 1
/// discrete first-order sections. Its DC gain is `ωb^α`; its high-frequency gain `ωh^α`.
///
/// Each [`step`](Self::step) costs O(N) and never allocates.
#[derive(Debug, Clone, PartialEq)]
pub struct Oustaloup {
    config: OustaloupConfig,
    gain: f64,
    zeros: Vec<f64>,
    poles: Vec<f64>,
    sections: Vec<Section>,
}

impl Oustaloup {
    /// A validated filter at rest (zero state).
    pub fn new(config: &OustaloupConfig) -> Result<Self> {
        config.validate()?;
        let OustaloupConfig { alpha, dt, order, band: (wb, wh), method } = *config;
        let n = (2 * order + 1) as f64;
        let ratio = wh / wb;
        let edge = |k: usize, shift: f64| wb * ratio.powf((k as f64 + shift) / n);
        let zeros: Vec<f64> = (0..2 * order + 1).map(|k| edge(k, (1.0 - alpha) / 2.0)).collect();
        let poles: Vec<f64> = (0..2 * order + 1).map(|k| edge(k, (1.0 + alpha) / 2.0)).collect();
        let sections = zeros.iter().zip(&poles).map(|(&z, &p)| Section::new(z, p, dt, method)).collect();
        Ok(Oustaloup { config: *config, gain: wh.powf(alpha), zeros, poles, sections })
    }

    /// The settings the filter was built with.
    pub fn config(&self) -> &OustaloupConfig {
        &self.config
    }

    /// Zeros `ω'k` (rad/s; the filter has zeros at `s = −ω'k`), lowest first.
    pub fn zeros(&self) -> &[f64] {
        &self.zeros
    }

    /// Poles `ωk` (rad/s; at `s = −ωk`), lowest first.
    pub fn poles(&self) -> &[f64] {
        &self.poles
    }

    /// The gain K = ωh^α.
    pub fn gain(&self) -> f64 {
        self.gain
    }

    /// Gain of the discrete filter for a constant input (≈ ωb^α).
    pub fn dc_gain(&self) -> f64 {
        self.gain * self.sections.iter().map(Section::dc_gain).product::<f64>()
    }

    /// Filter one sample. O(N), no allocation.
    #[inline]
    pub fn step(&mut self, x: f64) -> f64 {
        self.gain * self.sections.iter_mut().fold(x, |v, s| s.step(v))
    }

    /// Back to rest (zero state): the input is taken as 0 before the next sample.
    pub fn reset(&mut self) {
        self.sections.iter_mut().for_each(|s| s.s = 0.0);
    }

    /// Set the state to the steady state for a constant input `x0` held since `t = −∞`, so that
    /// starting from `x0` produces no transient (the analogue of the Caputo form: a step from 0
    /// to `x0` would otherwise kick the output by up to `ωh^α x0`).
    pub fn reset_to(&mut self, x0: f64) {
        let mut v = x0;
        for s in &mut self.sections {
            let y = s.dc_gain() * v;
            s.s = y - s.b0 * v;
            v = y;
        }
    }

    /// `(|G(jω)|, arg G(jω))` of the continuous approximation at `omega` rad/s (phase in rad,
    /// summed over the sections, so unwrapped).
    pub fn frequency_response(&self, omega: f64) -> (f64, f64) {
        self.zeros.iter().zip(&self.poles).fold((self.gain, 0.0), |(m, ph), (&z, &p)| {
            (m * z.hypot(omega) / p.hypot(omega), ph + omega.atan2(z) - omega.atan2(p))
        })
    }

    /// `(|H(e^{jωh})|, arg H(e^{jωh}))` of the discrete filter at `omega` rad/s (phase in rad,
    /// summed over the sections). Meaningful for `omega < π/h`.
    pub fn discrete_frequency_response(&self, omega: f64) -> (f64, f64) {
        let theta = omega * self.config.dt;
        self.sections.iter().fold((self.gain, 0.0), |(m, ph), s| {
            let (re, im) = s.response(theta);
            (m * re.hypot(im), ph + im.atan2(re))
        })
    }
}

/// `α π / 2`: the phase of `(jω)^α`, rad.
pub fn ideal_phase(alpha: f64) -> f64 {
    alpha * PI / 2.0
}
