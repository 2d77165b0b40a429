//! The LQR yardsticks: discrete-time linear-quadratic regulators designed on the env's own reward.
//!
//! * `lqr` ([`Lqr`], [`road_register`]): **the optimum** for the linearised car. Privileged: it
//!   reads the whole plant state and the front road's heights over the last `(a+b)/v` seconds
//!   (the rear wheel will drive over them), which no production car measures.
//! * `lqr_preview`: the same with `preview_s` seconds of the road ahead of the front wheel
//!   (privileged: a look-ahead sensor that sees the road exactly).
//! * `lqr_fault_aware`: the same, redesigned for the actuator effectiveness it is told (the
//!   car's true faults, rounded to 0.05) and with a bias or a stuck actuator's frozen force as a
//!   known force offset (privileged: a perfect fault diagnosis).
//! * `lqr_independent_road` ([`independent_road`]): the earlier design, which models the rear
//!   road as independent of the front; kept to show what the wheelbase delay is worth.
//!
//! Each designs for the car it drives (parameters, plant step, road speed and rear delay) when
//! it first sees it, and redesigns when any of these change; designs are cached per controller
//! and shared between controllers through a process-wide cache (cars of equal parameters share
//! one design).
pub mod independent_road;
pub mod riccati;
pub mod road_register;

pub use independent_road::{design as design_independent_road, LqrDesign, LqrIndependentRoad, LQR_STATES};
pub use riccati::{dare_residual, solve_dare, DARE_MAX_ITERATIONS, DARE_TOLERANCE};
pub use road_register::{RegisterDesign, RegisterSpec};

use crate::control::family::{Controller, ControllerSnapshot};
use crate::error::{non_negative, positive, Error, Result};
use crate::metrics::cost::RewardWeights;
use crate::model::car::Car;
use crate::model::fault::FaultKind;
use crate::model::road::RoadState;
use serde::{Deserialize, Serialize};
use std::sync::{Arc, Mutex, OnceLock};

/// Largest preview, s.
pub const MAX_PREVIEW_S: f64 = 5.0;
/// Effectiveness grid of `lqr_fault_aware`'s designs.
pub const EFFECTIVENESS_STEP: f64 = 0.05;
/// Designs a controller keeps (the last ones used).
pub const DESIGN_CACHE: usize = 8;
/// Designs kept by the process-wide cache the controllers share.
const SHARED_DESIGNS: usize = 16;

/// A design and what it is for; `None` marks a spec whose design failed (passive).
type Entry = (RegisterSpec, Option<Arc<RegisterDesign>>);

/// The design for `spec`, from the process-wide cache: controllers of cars with equal
/// parameters (a batch without domain randomisation) solve the Riccati equation once and hold
/// one copy of the gains. A design is a pure function of its spec, so sharing changes no value.
/// The lock is not held while designing.
pub fn shared_register_design(spec: &RegisterSpec) -> Option<Arc<RegisterDesign>> {
    static CACHE: OnceLock<Mutex<Vec<Entry>>> = OnceLock::new();
    let cache = CACHE.get_or_init(Default::default);
    let find = |entries: &[Entry]| entries.iter().find(|(s, _)| s == spec).map(|(_, d)| d.clone());
    if let Some(d) = find(&cache.lock().unwrap_or_else(|e| e.into_inner())) {
        return d;
    }
    let made = road_register::design(spec).ok().map(Arc::new);
    let mut entries = cache.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(d) = find(&entries) {
        return d;
    }
    if entries.len() >= SHARED_DESIGNS {
        entries.remove(0);
    }
    entries.push((spec.clone(), made.clone()));
    made
}

/// Tuning of the LQR controllers: the cost weights (defaults [`RewardWeights::default`]), the road
/// speed of a design before the controller sees a car, and the preview.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LqrParams {
    /// Road speed (m/s) of [`independent_road::design`] and of the dense model of tests; a
    /// controller designs for its car's own road speed.
    pub speed_mps: f64,
    /// Weight of `z̈s²` (m/s²)².
    pub body_acc: f64,
    /// Weight of `φ̈²` (rad/s²)².
    pub pitch_acc: f64,
    /// Weight of `Σ(dᵢ/travel_limit)²`.
    pub deflection: f64,
    /// Weight of `Σ(Fᵢ/static_loadᵢ)²`.
    pub tire_load: f64,
    /// Weight of `Σ(uᵢ/force_limit)²`; must be > 0.
    pub effort: f64,
    /// Road preview ahead of the front wheel, s (`lqr_preview` only; 0 for the others).
    pub preview_s: f64,
    /// `lqg`'s sensor noise, a fraction of each observation's scale (> 0).
    pub sensor_noise: f64,
    /// Factor (> 0) on `effort` in the design only: above 1 a more cautious controller, which
    /// commands less force than the optimum of its weights. It survives [`Self::with_reward`], so
    /// a controller in an env can be designed for a heavier effort than the env's reward has.
    pub effort_scale: f64,
}

impl Default for LqrParams {
    fn default() -> Self {
        LqrParams::from_reward(&RewardWeights::default())
    }
}

impl LqrParams {
    /// The cost weights of the env reward `w` (speed 60 km/h, no preview).
    pub fn from_reward(w: &RewardWeights) -> Self {
        LqrParams {
            speed_mps: 60.0 / 3.6,
            body_acc: w.body_acc,
            pitch_acc: w.pitch_acc,
            deflection: w.deflection,
            tire_load: w.tire_load,
            effort: w.effort,
            preview_s: 0.0,
            sensor_noise: crate::control::lqg::DEFAULT_SENSOR_NOISE,
            effort_scale: 1.0,
        }
    }

    /// These parameters with the cost weights of the env reward `w` (speed, preview, sensor noise
    /// and effort scale unchanged).
    pub fn with_reward(self, w: &RewardWeights) -> Self {
        LqrParams {
            speed_mps: self.speed_mps,
            preview_s: self.preview_s,
            sensor_noise: self.sensor_noise,
            effort_scale: self.effort_scale,
            ..LqrParams::from_reward(w)
        }
    }

    /// The stage-cost weights of a design, in the order of the cost outputs: body and pitch
    /// acceleration, front and rear deflection, front and rear tire load, front and rear effort
    /// (`effort · effort_scale`).
    pub fn design_weights(&self) -> [f64; 8] {
        let e = self.effort * self.effort_scale;
        let (d, t) = (self.deflection, self.tire_load);
        [self.body_acc, self.pitch_acc, d, d, t, t, e, e]
    }

    /// Check every field: speed > 0, weights ≥ 0, effort > 0 (so that `R` is invertible),
    /// preview in `[0, MAX_PREVIEW_S]`.
    pub fn validate(&self) -> Result<()> {
        positive("lqr_speed_mps", self.speed_mps)?;
        non_negative("lqr_weight_body_acc", self.body_acc)?;
        non_negative("lqr_weight_pitch_acc", self.pitch_acc)?;
        non_negative("lqr_weight_deflection", self.deflection)?;
        non_negative("lqr_weight_tire_load", self.tire_load)?;
        positive("lqr_weight_effort", self.effort)?;
        positive("lqr_effort_scale", self.effort_scale)?;
        positive("lqg_sensor_noise", self.sensor_noise)?;
        if !(self.preview_s.is_finite() && (0.0..=MAX_PREVIEW_S).contains(&self.preview_s)) {
            return Err(Error::range("lqr_preview_s", self.preview_s, format!("[0, {MAX_PREVIEW_S}] s")));
        }
        Ok(())
    }

    /// Pole `ω0 = 2π n00 v` (1/s) of the road model at speed `speed_mps`.
    pub fn omega0(&self) -> f64 {
        2.0 * std::f64::consts::PI * crate::model::road::ISO_N00 * self.speed_mps
    }
}

/// What an [`Lqr`] knows beyond the plant state and the road behind the front wheel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LqrKnows {
    /// Nothing more (`lqr`).
    Delay,
    /// The road `preview_s` ahead (`lqr_preview`).
    Preview,
    /// The actuators' faults (`lqr_fault_aware`).
    Faults,
}

/// The optimum for the linearised car on the road register ([`road_register`]); see the module
/// docs for the three variants. Per control period: a 2×8 product and a dot product over the
/// register (read in place from the car's road ring), no allocation once designed.
#[derive(Debug, Clone)]
pub struct Lqr {
    knows: LqrKnows,
    params: LqrParams,
    period: f64,
    /// Designs (shared with other controllers, [`shared_design`]), the one in use first.
    cache: Vec<Entry>,
    /// The road run ahead of the car by the preview (`lqr_preview`; built at the first command
    /// of an episode).
    ahead: Option<RoadState>,
}

impl Lqr {
    /// A controller called every `period` s; errors name a bad field of `params`. The design is
    /// made for the car at the first command.
    pub fn new(knows: LqrKnows, params: LqrParams, period: f64) -> Result<Self> {
        params.validate()?;
        positive("control_period", period)?;
        if knows != LqrKnows::Preview && params.preview_s != 0.0 {
            return Err(Error::range("lqr_preview_s", params.preview_s, "0 (use lqr_preview for a preview)"));
        }
        Ok(Lqr { knows, params, period, cache: Vec::new(), ahead: None })
    }

    /// The design in use (after the first command).
    pub fn design(&self) -> Option<&RegisterDesign> {
        self.cache.first().and_then(|(_, d)| d.as_deref())
    }

    /// The spec this controller designs for on `car` now, and the known force offsets (N).
    fn spec_for(&self, car: &Car) -> (RegisterSpec, [f64; 2]) {
        let mut spec = RegisterSpec::for_car(car, &self.params, self.period);
        let mut offsets = [0.0; 2];
        if self.knows == LqrKnows::Faults {
            let t = car.time();
            let frozen = car.frozen_forces();
            for (i, f) in car.fault().actuators().iter().enumerate() {
                if !f.is_active(t) {
                    continue;
                }
                let (delta, b) = match f.kind {
                    FaultKind::Bias { force_n } => (1.0, force_n),
                    FaultKind::Stuck => (0.0, frozen[i].unwrap_or(0.0)),
                    _ => (f.effectiveness(t), 0.0),
                };
                spec.effectiveness[i] = (delta / EFFECTIVENESS_STEP).round() * EFFECTIVENESS_STEP;
                offsets[i] = b;
            }
        }
        (spec, offsets)
    }

    /// Bring the design for `spec` to the front of the cache, designing it if new.
    fn use_design(&mut self, spec: RegisterSpec) {
        if let Some(at) = self.cache.iter().position(|(s, _)| *s == spec) {
            if at > 0 {
                let entry = self.cache.remove(at);
                self.cache.insert(0, entry);
            }
            return;
        }
        let design = shared_register_design(&spec);
        self.cache.truncate(DESIGN_CACHE - 1);
        self.cache.insert(0, (spec, design));
    }
}

impl Controller for Lqr {
    fn reset(&mut self) {
        self.ahead = None;
    }

    fn snapshot(&self) -> ControllerSnapshot<'_> {
        ControllerSnapshot::Lqr(self.ahead.as_ref().map(RoadState::snapshot))
    }

    fn restore(&mut self, s: ControllerSnapshot<'_>) -> Result<()> {
        let ControllerSnapshot::Lqr(ahead) = s else { return Err(s.mismatch()) };
        self.ahead = ahead.map(RoadState::restore).transpose()?;
        Ok(())
    }

    fn command(&mut self, car: &Car) -> [f64; 2] {
        let (spec, offsets) = self.spec_for(car);
        if self.cache.first().is_none_or(|(s, _)| *s != spec) {
            self.use_design(spec);
        }
        let Some(design) = self.cache.first().and_then(|(_, d)| d.as_deref()) else { return [0.0; 2] };
        let road = car.road_state();
        let x = car.state();
        let pv = design.spec.preview_steps;
        if pv == 0 {
            return design.command(x, |i| road.front_ago(i), offsets);
        }
        // The look-ahead road, `pv` steps ahead of the car's, with a ring over the whole register.
        let want = road.step_count() + pv;
        let len = design.kr.len();
        let stale = self.ahead.as_ref().is_none_or(|a| a.step_count() > want || a.history_len() < len);
        if stale {
            self.ahead = road.lookahead(pv, len).ok();
        }
        let Some(ahead) = self.ahead.as_mut() else { return [0.0; 2] };
        while ahead.step_count() < want {
            ahead.advance();
        }
        let ahead = &*ahead;
        design.command(x, |i| ahead.front_ago(i), offsets)
    }
}
