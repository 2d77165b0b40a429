//! The (fractional-order) sliding-mode law, derived self-consistently (paper-notes C2; the
//! derivation is in docs/controller.md).
//!
//! For each body coordinate `q ∈ {zs, φ}` with error `e = q − r` to the [`SkyhookReference`]:
//!
//! * surface `S = λ e + D^α ė` (eq. 21; `α = 0` is the integer-order surface `λ e + ė`),
//! * reaching law `Ṡ = −ε S − K sat(S/Φ)` (eqs. 26, 29),
//! * hence `D^α ë = −λ ė − ε S − K sat(S/Φ)`, i.e. `q̈* = r̈ + I^α[−λ ė − ε S − K sat(S/Φ)]`,
//! * and the corner forces `u = G⁻¹ M_s q̈* − F_passive` (decoupled heave and pitch, C3), or the
//!   paper's heave-only split `u1 = b/(a+b) U`, `u2 = a/(a+b) U` with `U = m q̈*_z − ΣF_passive`.
//!
//! `D^α` and `I^α` are Grünwald–Letnikov operators with short memory, run at the control period.
use super::reference::SkyhookReference;
use crate::error::{in_range, non_negative, positive, Error, Result};
use crate::fractional::{GlConfig, GlSnapshot, GrunwaldLetnikov};
use crate::model::car::Car;
use crate::model::plant::{self, HEAVE, HEAVE_RATE, PITCH, PITCH_RATE};
use serde::{Deserialize, Serialize};

/// How the heave (and pitch) demand is split over the two actuators.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ForceSplit {
    /// Heave and pitch surfaces, decoupled through `G⁻¹` (default).
    Decoupled,
    /// The paper's eq. 30-31: heave only, split `b/(a+b)`, `a/(a+b)`; pitch left open-loop.
    HeaveOnly,
}

impl ForceSplit {
    /// Parse `"decoupled"` or `"heave_only"`.
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "decoupled" => Ok(ForceSplit::Decoupled),
            "heave_only" => Ok(ForceSplit::HeaveOnly),
            other => Err(Error::invalid("split", other, "\"decoupled\" or \"heave_only\"")),
        }
    }
}

/// Tuning of a [`SlidingModeLaw`]. Index 0 is heave (m, m/s, ...), index 1 pitch (rad, ...).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SlidingParams {
    /// Fractional order α of `D^α ė` in the surface, `[0, 1)`; 0 = integer-order SMC.
    pub alpha: f64,
    /// Surface slope λ, 1/s^(1+α).
    pub lambda: f64,
    /// Linear reaching rate ε, 1/s.
    pub epsilon: f64,
    /// Switching gains `K` when not scheduled from outside, in units of `Ṡ` (m/s^(2+α), rad/s^(2+α)).
    pub gain: [f64; 2],
    /// Boundary-layer widths Φ, in units of `S`.
    pub boundary: [f64; 2],
    /// Memory of the fractional operators, s.
    pub memory_s: f64,
    /// Natural frequencies of the skyhook reference `[heave, pitch]`, Hz.
    pub reference_hz: [f64; 2],
    /// Damping ratio of the skyhook reference.
    pub reference_damping: f64,
    /// Fraction of the passive damper force the equivalent control cancels, `[0, 1]` (the
    /// springs are always cancelled). 1 isolates the body best but leaves the wheels almost
    /// undamped (tire load grows); 0 keeps the dampers working on the wheels.
    pub damper_cancel: f64,
    /// Force split.
    pub split: ForceSplit,
}

impl Default for SlidingParams {
    /// Tuned on ISO class B at 60 km/h for body acceleration with deflection and tire load kept
    /// at their passive level (docs/controller.md, "Tuning"); `damper_cancel = 1` is the paper's
    /// full equivalent control.
    fn default() -> Self {
        SlidingParams {
            alpha: 0.0,
            lambda: 6.0,
            epsilon: 2.0,
            gain: [0.5, 0.5],
            boundary: [0.05, 0.05],
            memory_s: 1.0,
            reference_hz: [1.8, 0.96],
            reference_damping: 0.7,
            damper_cancel: 0.0,
            split: ForceSplit::Decoupled,
        }
    }
}

impl SlidingParams {
    /// Check every field.
    pub fn validate(&self) -> Result<()> {
        in_range("alpha", self.alpha, 0.0, 0.999)?;
        positive("lambda", self.lambda)?;
        non_negative("epsilon", self.epsilon)?;
        non_negative("gain_heave", self.gain[0])?;
        non_negative("gain_pitch", self.gain[1])?;
        positive("boundary_heave", self.boundary[0])?;
        positive("boundary_pitch", self.boundary[1])?;
        positive("memory_s", self.memory_s)?;
        positive("reference_hz_heave", self.reference_hz[0])?;
        positive("reference_hz_pitch", self.reference_hz[1])?;
        positive("reference_damping", self.reference_damping)?;
        in_range("damper_cancel", self.damper_cancel, 0.0, 1.0)?;
        Ok(())
    }
}

/// Fractional operator of order α at the control period, or the identity for α = 0. Its past
/// samples are stored as `f32` (half the memory a batch streams per period; docs/controller.md).
#[derive(Debug, Clone)]
struct Operator(Option<GrunwaldLetnikov<f32>>);

impl Operator {
    fn new(alpha: f64, dt: f64, memory_s: f64) -> Result<Self> {
        if alpha == 0.0 {
            return Ok(Operator(None));
        }
        let samples = ((memory_s / dt).round() as usize).max(1);
        Ok(Operator(Some(GrunwaldLetnikov::build(&GlConfig::new(alpha, dt).with_memory(samples))?)))
    }

    #[inline]
    fn step(&mut self, x: f64) -> f64 {
        match &mut self.0 {
            Some(op) => op.step(x),
            None => x,
        }
    }

    #[inline(always)]
    fn prefetch(&self) {
        if let Some(op) = &self.0 {
            op.prefetch();
        }
    }

    fn reset(&mut self) {
        if let Some(op) = &mut self.0 {
            op.reset();
        }
    }

    fn snapshot(&self) -> Option<GlSnapshot<'_, f32>> {
        self.0.as_ref().map(GrunwaldLetnikov::snapshot)
    }

    fn restore(&mut self, s: Option<GlSnapshot<'_, f32>>) -> Result<()> {
        match (&mut self.0, s) {
            (Some(op), Some(s)) => op.restore(s),
            (None, None) => Ok(()),
            _ => Err(crate::snapshot::corrupt(
                "a fractional operator where the law has none (or none where it has one)",
            )),
        }
    }
}

/// What a snapshot stores of a [`SlidingModeLaw`]: its memory (the fractional weights are
/// rebuilt from its tuning).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LawSnapshot<'a> {
    /// The skyhook reference's `[r_heave, r_pitch, v_heave, v_pitch]`.
    reference: [f64; 4],
    /// The memories of `D^α` and `I^α` per surface (`None` for α = 0).
    derivative: [Option<GlSnapshot<'a, f32>>; 2],
    integral: [Option<GlSnapshot<'a, f32>>; 2],
    sliding: [f64; 4],
    started: bool,
}

/// The sliding-mode law of the module docs, with state per car. A clone shares the fractional
/// operators' weights and copies their sample memories (4 × 8·L bytes for α ≠ 0).
#[derive(Debug, Clone)]
pub struct SlidingModeLaw {
    params: SlidingParams,
    dt: f64,
    reference: SkyhookReference,
    derivative: [Operator; 2],
    integral: [Operator; 2],
    /// `[S_heave, S_pitch, Ṡ_heave, Ṡ_pitch]` at the last call.
    sliding: [f64; 4],
    started: bool,
}

impl SlidingModeLaw {
    /// A law with tuning `params`, called every `dt` seconds.
    pub fn new(params: SlidingParams, dt: f64) -> Result<Self> {
        params.validate()?;
        positive("control_period", dt)?;
        // Heave and pitch share each operator's weights (clones share them).
        let derivative = Operator::new(params.alpha, dt, params.memory_s)?;
        let integral = Operator::new(-params.alpha, dt, params.memory_s)?;
        Ok(SlidingModeLaw {
            params,
            dt,
            reference: SkyhookReference::new(params.reference_hz, params.reference_damping),
            derivative: [derivative.clone(), derivative],
            integral: [integral.clone(), integral],
            sliding: [0.0; 4],
            started: false,
        })
    }

    /// A law of the same tuning in the state [`SlidingModeLaw::new`] gives, sharing this one's
    /// operator weights.
    pub fn fresh(&self) -> Self {
        let mut law = self.clone();
        law.reset();
        law.reference = SkyhookReference::new(self.params.reference_hz, self.params.reference_damping);
        law
    }

    /// Pieces of [`SlidingModeLaw::prefetch`]: the law itself, then each operator's memory.
    pub const PREFETCH_PIECES: usize = 5;

    /// Hint the cache to load piece `piece` (`< PREFETCH_PIECES`) of what the next call reads:
    /// 0 the law itself, 1-4 the fractional operators' memories (a batch spreads the pieces of
    /// the cars it steps next over the current cars' plant steps).
    #[inline(always)]
    pub fn prefetch(&self, piece: usize) {
        match piece {
            0 => crate::cache::prefetch_slice(std::slice::from_ref(self)),
            1..=2 => self.derivative[piece - 1].prefetch(),
            3..=4 => self.integral[piece - 3].prefetch(),
            _ => {}
        }
    }

    /// The tuning.
    pub fn params(&self) -> &SlidingParams {
        &self.params
    }

    /// Control period, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Forget the past; the reference restarts on the car's wheels at the next call.
    pub fn reset(&mut self) {
        self.derivative.iter_mut().chain(self.integral.iter_mut()).for_each(Operator::reset);
        self.sliding = [0.0; 4];
        self.started = false;
    }

    /// The desired corner forces (N, before saturation) for switching gains `gains`, and the
    /// passive corner forces (N) they were computed against.
    #[inline]
    pub fn demand(&mut self, car: &Car, gains: [f64; 2]) -> [f64; 2] {
        let c = self.params.damper_cancel;
        self.demand_with(car, gains, [c, c])
    }

    /// [`SlidingModeLaw::demand`] with the equivalent control's damper weight set per corner
    /// (front, rear; each in `[0, 1]`, see [`SlidingParams::damper_cancel`]) instead of the
    /// tuning's: what a scheduler of the damper weight drives.
    #[inline]
    pub fn demand_with(&mut self, car: &Car, gains: [f64; 2], damper_cancel: [f64; 2]) -> [f64; 2] {
        let (accel, springs, dampers) = self.step(car, gains);
        // The part of the passive forces the equivalent control cancels: the springs, and the
        // given fraction of each corner's damper.
        let c = damper_cancel.map(|v| v.clamp(0.0, 1.0));
        let passive = [springs[0] + c[0] * dampers[0], springs[1] + c[1] * dampers[1]];
        self.corner_demand(car, accel, passive)
    }

    /// One call of the law that leaves the dampers in the plant (damper weight 0), and the
    /// passive dampers' forces `D` per corner (N) at the car's last outputs: with the decoupled
    /// split the demand at weights `c` is `F(0) − c · D` (what [`SlidingModeLaw::demand_with`]
    /// returns; [`ForceSplit::HeaveOnly`] mixes the corners). Advances the law as `demand_with`
    /// does.
    #[inline]
    pub fn demand_undamped(&mut self, car: &Car, gains: [f64; 2]) -> ([f64; 2], [f64; 2]) {
        let (accel, springs, dampers) = self.step(car, gains);
        (self.corner_demand(car, accel, springs), dampers)
    }

    /// Advance the reference and the surfaces one call: the body accelerations (heave, pitch)
    /// the law asks for, and the passive springs' and dampers' forces per corner (N).
    #[inline]
    fn step(&mut self, car: &Car, gains: [f64; 2]) -> ([f64; 2], [f64; 2], [f64; 2]) {
        if !self.started {
            self.reference.reset(car);
        }
        let (x, p, out) = (car.state(), car.params(), &car.last().outputs);
        let reference = self.reference.sample_and_advance(car, self.dt);
        let q = [x[HEAVE], x[PITCH]];
        let rate = [x[HEAVE_RATE], x[PITCH_RATE]];
        let mut accel = [0.0; 2];
        for i in 0..2 {
            let e = q[i] - reference.position[i];
            let de = rate[i] - reference.rate[i];
            let s = self.params.lambda * e + self.derivative[i].step(de);
            let sat = (s / self.params.boundary[i]).clamp(-1.0, 1.0);
            let reach = -self.params.lambda * de - self.params.epsilon * s - gains[i].max(0.0) * sat;
            accel[i] = reference.acceleration[i] + self.integral[i].step(reach);
            let s_dot = if self.started { (s - self.sliding[i]) / self.dt } else { 0.0 };
            self.sliding[i] = s;
            self.sliding[i + 2] = s_dot;
        }
        self.started = true;
        let springs = plant::passive_force(p, out.deflection, [0.0; 2]);
        let full = plant::passive_force(p, out.deflection, out.deflection_rate);
        (accel, springs, [full[0] - springs[0], full[1] - springs[1]])
    }

    /// The corner forces (N) that give the body accelerations `accel` against the passive
    /// forces `passive` the equivalent control cancels, split as the tuning says.
    #[inline]
    fn corner_demand(&self, car: &Car, accel: [f64; 2], passive: [f64; 2]) -> [f64; 2] {
        let p = car.params();
        match self.params.split {
            ForceSplit::Decoupled => {
                let f = plant::corner_forces(p, p.body_mass * accel[0], p.pitch_inertia * accel[1]);
                [f[0] - passive[0], f[1] - passive[1]]
            }
            ForceSplit::HeaveOnly => {
                let l = p.a + p.b;
                let total = p.body_mass * accel[0] - passive[0] - passive[1];
                [p.b / l * total, p.a / l * total]
            }
        }
    }

    /// The law's memory (reference, fractional operators, last sliding variables) for a
    /// snapshot; its tuning is the caller's to keep.
    pub fn snapshot(&self) -> LawSnapshot<'_> {
        LawSnapshot {
            reference: self.reference.memory(),
            derivative: [self.derivative[0].snapshot(), self.derivative[1].snapshot()],
            integral: [self.integral[0].snapshot(), self.integral[1].snapshot()],
            sliding: self.sliding,
            started: self.started,
        }
    }

    /// Take back the memory of [`SlidingModeLaw::snapshot`] into a law of the same tuning.
    pub fn restore(&mut self, s: LawSnapshot<'_>) -> Result<()> {
        let [d0, d1] = s.derivative;
        let [i0, i1] = s.integral;
        for (op, s) in self.derivative.iter_mut().chain(self.integral.iter_mut()).zip([d0, d1, i0, i1]) {
            op.restore(s)?;
        }
        self.reference.set_memory(s.reference);
        self.sliding = s.sliding;
        self.started = s.started;
        Ok(())
    }

    /// `[S_heave, S_pitch, Ṡ_heave, Ṡ_pitch]` at the last call (Ṡ by finite difference).
    pub fn last_sliding(&self) -> [f64; 4] {
        self.sliding
    }
}
