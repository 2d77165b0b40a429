//! One car's reinforcement-learning episode: action → command, control period of plant
//! substeps, observation, reward, termination and truncation. No Python in here; the batch of
//! many cars is [`crate::rl::batch`], the Gymnasium front is `halfcar_gym.envs`.
//!
//! # Action ([`EnvConfig::action_dim`] values in [-1, 1], clipped)
//! - force mode (2): commanded forces `a · action_scale · force_limit` (N), front and rear
//!   (`action_scale` 1 by default; a smaller one puts the action range where useful forces lie);
//! - gain mode (2): switching gains `k = (a + 1)/2 · k_max` of the fractional-order sliding-mode
//!   law ([`SlidingModeLaw`], tuned by [`EnvConfig::gain_law`], FOSMC defaults: α = 0.3), heave
//!   (m/s^(2+α)) and pitch (rad/s^(2+α)), run every control period. `k_max` defaults to the
//!   stable band of the sampled law, [`gain_band`]: inside the boundary layer the reaching law is
//!   `Ṡ = −(ε + K/Φ) S`, and held over a control period T it multiplies S by `1 − (ε + K/Φ) T`
//!   per period; the band keeps that loop gain `(ε + K/Φ) T` at or below [`GAIN_LOOP_BOUND`]
//!   (docs/api.md gives the measurement: past it the law chatters and the cost climbs);
//! - gain mode with `gain_schedule = GainsDamper` (4): the two gains, then the equivalent
//!   control's damper weight per corner `c = (a + 1)/2 · damper_cancel_max`, front and rear
//!   ([`SlidingParams::damper_cancel`], scheduled instead of fixed).
//!
//! - residual (force mode with `residual_on = Some(controller)`): the forces of that reference
//!   controller (run inside the env every control period, e.g. `lqr` designed on this env's
//!   reward) plus `a · residual_scale · force_limit`; `a = 0` reproduces the controller exactly.
//!   In gain mode the base is a scheduler of the env's law ([`EnvConfig::check_gain_scheduler`])
//!   and the applied action is its action ([`gain_actions`]) plus `a · residual_scale`, clipped
//!   to [-1, 1].
//!
//! # Observation (f32, each entry divided by its scale, non-finite → 0, clipped to ±[`OBS_CLIP`])
//! | index | quantity | unit | scale |
//! |---|---|---|---|
//! | 0 | body heave velocity `żs` | m/s | 0.2 |
//! | 1 | pitch rate `φ̇` | rad/s | 0.2 |
//! | 2, 3 | suspension deflection front, rear | m | travel limit |
//! | 4, 5 | deflection rate front, rear | m/s | 0.5 |
//! | 6, 7 | wheel velocity front, rear | m/s | 1 |
//! | 8 | body heave acceleration | m/s² | 2 |
//! | 9 | pitch acceleration | rad/s² | 1 |
//! | 10, 11 | last applied action (clipped) | – | 1 |
//! | gain mode: +4 | `S_heave, S_pitch, Ṡ_heave, Ṡ_pitch` of the law's last command (see below) | m/s^(1+α), rad/s^(1+α), m/s^(2+α), rad/s^(2+α) | 0.05, 0.05, 2, 2 |
//! | `gain_schedule = GainsDamper`: +2 | last applied damper-weight actions front, rear (clipped) | – | 1 |
//! | `preview = K`: +K | road height `j·spacing` ahead of the front wheel minus the height under it, j = 1..K | m | 0.05 |
//! | `observe_fault`: +2 | actuator effectiveness front, rear | – | 1 |
//! | `observe_state` (privileged): +3 | tire deflection front, rear `zu − zg`; road height rear minus front `zg2 − zg1` | m | 0.01, 0.01, 0.05 |
//! | `residual_on`: +2 | the base controller's forces of the last control period, front, rear | N | `residual_scale · force_limit` |
//! | `residual_on`, gain mode: +A (the action dimension) instead | the base scheduler's action of the last control period | – | 1 |
//! | `observe_force`: +2 | delivered actuator forces at the end of the period (after faults; a load cell measures them) | N | 0.1 · force_limit |
//! | `observe_diagnosis`: +6 | the reference fault detector's alarm front, rear (0/1), estimated effectiveness front, rear, estimated force offset front, rear ([`crate::diagnosis`]: from the sensors and the commands, not privileged) | –, –, N | 1, 1, 0.1 · force_limit |
//! | `road_history = K` (privileged): +K | front road height `j (a+b)/(v K)` s ago minus the height under the front wheel now, j = 1..K (what the rear wheel is about to drive over) | m | 0.05 |
//! | `history = H`: +H × the above | the observation (all rows above) of the `h`-th previous control period, h = 1..H; after a reset, the reset observation | – | – |
//!
//! With `observe_state` the observation holds the whole plant state up to a common vertical
//! translation (which no cost term sees): the rates, the suspension and tire deflections and the
//! road's slope under the wheelbase give back `[zs, φ, zu1, zu2]` relative to the road, i.e.
//! everything the `lqr` reference knows. It is privileged (no production car measures its tire
//! deflection), for asymmetric actor-critic and for comparison with `lqr`.
//!
//! In gain mode the sliding variables are those the law computed at the start of the control
//! period that just ran (zeros after a reset), with `Ṡ` by finite difference over the period:
//! exactly what the RBF gain scheduler of `rbf_fosmc` learns from before choosing its gains, so a
//! learned gain scheduler and the RBF one see the same information.
//!
//! # Reward
//! `r = −Σ wᵢ cᵢ`, each `cᵢ` the mean over the period's plant steps of a normalised square, each
//! capped at [`COST_CAP`]: `(z̈s / 1 m/s²)²`, `(φ̈ / 1 rad/s²)²`, `Σ (dᵢ / travel_limit)²`,
//! `Σ (Fᵢ / static loadᵢ)²`, `Σ (uᵢ / force_limit)²` (commanded, after saturation). A terminated
//! step adds `−w_termination · (max_episode_steps − steps)`, so that ending early never pays.
//!
//! # Episode end
//! Terminated when a suspension goes beyond its travel limit (if `terminate_on_travel`) or the
//! state diverges (non-finite, `|φ| > 1 rad`, a rate beyond 100 m/s or rad/s, or a wheel more than
//! 1 m from the road); truncated after `max_episode_steps` control periods.
use std::borrow::Cow;
use std::sync::Arc;

use rand::SeedableRng;
use rand_pcg::Pcg64;

use crate::control::sliding::{LawSnapshot, SlidingModeLaw, SlidingParams};
use crate::control::{Controller, ControllerConfig, ControllerKind, ControllerSnapshot};
use crate::diagnosis::{DetectorSnapshot, DiagnosisParams, FaultDetector};
use crate::error::{in_open_closed, non_negative, positive, Error, Result};
use crate::metrics::cost::{RewardWeights, REWARD_WEIGHT_NAMES};
use crate::metrics::indicators;
use crate::model::car::{derive_seed, Car, CarSnapshot, LaneRun, RANDOMISATION_STREAM, ROAD_STREAM};
use crate::model::fault::{Fault, FaultKind};
use crate::model::params::Params;
use crate::model::plant::{self, LaneOutputs, LaneState, Lanes, STATE_DIM, WHEEL_FRONT, WHEEL_REAR};
use crate::model::road::{RoadSnapshot, RoadSpec, RoadState};
use crate::rl::fault_sampler::{fault_rng, kind_code, FaultSamplerConfig};
use crate::rl::randomisation::DomainRandomisation;
use crate::snapshot::{check_len, corrupt};
use serde::{Deserialize, Serialize};

/// Observations are clipped to `±OBS_CLIP` after scaling.
pub const OBS_CLIP: f32 = 10.0;
/// Default [`EnvConfig::damper_cancel_max`]: the weight's whole range. Held constant, weights
/// past 0.5 leave the wheels too little damping, but a scheduler switches the damper off in
/// bursts, as a semi-active damper does (docs/api.md has the measurement).
pub const DEFAULT_DAMPER_CANCEL_MAX: f64 = 1.0;
/// Each normalised squared cost term is capped at this value per plant step.
pub const COST_CAP: f64 = 100.0;
/// Delivered forces are observed in units of this fraction of the force limit (300 N at 3 kN).
pub const FORCE_OBS_SCALE: f64 = 0.1;
/// Largest `preview`.
pub const MAX_PREVIEW: usize = 64;
/// Largest `road_history`.
pub const MAX_ROAD_HISTORY: usize = 64;
/// Largest `history` (observation frames of previous control periods).
pub const MAX_HISTORY: usize = 32;
/// Largest number of plant steps per control period.
pub const MAX_CONTROL_STEPS: usize = 1_000_000;
/// Stream number of the seeds drawn for resets without a seed.
pub const RESET_STREAM: u64 = 0x5245_5345_5400;

/// Number of info values per car, laid out as the `INFO_*` offsets say.
pub const INFO_DIM: usize = 39;
/// Info offset of the six indicators (SI units, order of [`crate::metrics::INDICATORS`]).
pub const INFO_INDICATORS: usize = 0;
/// Info offset of the actuator effectiveness `[front, rear]`.
pub const INFO_EFFECTIVENESS: usize = 6;
/// Info offset of the full plant state (8 values, [`crate::model::plant::State`] order).
pub const INFO_STATE: usize = 8;
/// Info offset of the delivered forces `[front, rear]`, N.
pub const INFO_FORCE: usize = 16;
/// Info offset of the road heights `[front, rear]`, m.
pub const INFO_ROAD: usize = 18;
/// Info offset of the episode time, s.
pub const INFO_TIME: usize = 20;
/// Info offset of the divergence flag (0 or 1).
pub const INFO_DIVERGED: usize = 21;
/// Info offset of the travel-limit flag (0 or 1).
pub const INFO_TRAVEL: usize = 22;
/// Info offset of the fault kind codes `[front, rear]` ([`crate::rl::fault_sampler::kind_code`]).
pub const INFO_FAULT_KIND: usize = 23;
/// Info offset of the fault onset times `[front, rear]`, s (0 when healthy).
pub const INFO_FAULT_ONSET: usize = 25;
/// Info offset of the fault-started flags `[front, rear]` (1 once a fault's onset has passed).
pub const INFO_FAULT_ACTIVE: usize = 27;
/// Info offset of the RMS of the six indicators since the reset (the episode summary on the
/// last step; SI units, order of [`crate::metrics::INDICATORS`]).
pub const INFO_EPISODE_RMS: usize = 29;
/// Info offset of the fault labels' bias `[front, rear]`, N: a bias fault's extra force while it
/// acts, else 0.
pub const INFO_FAULT_BIAS: usize = 35;
/// Info offset of the fault labels' stuck force `[front, rear]`, N: the force a stuck actuator
/// froze at once it has, else 0.
pub const INFO_FAULT_STUCK_FORCE: usize = 37;

/// How actions are read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ActionMode {
    /// Actions are forces scaled by the force limit.
    Force,
    /// Actions are the switching gains of the sliding-mode law.
    Gain,
}

impl ActionMode {
    /// Parse `"force"` or `"gain"`.
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "force" => Ok(ActionMode::Force),
            "gain" => Ok(ActionMode::Gain),
            other => Err(Error::invalid("action_mode", other, "\"force\" or \"gain\"")),
        }
    }
}

/// What gain mode's action schedules.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum GainSchedule {
    /// The two switching gains (heave, pitch).
    Gains,
    /// The two switching gains and the equivalent control's damper weight per corner.
    GainsDamper,
}

/// Names of [`GainSchedule`]'s variants, as [`GainSchedule::parse`] spells them.
pub const GAIN_SCHEDULE_NAMES: [&str; 2] = ["gains", "gains_damper"];

impl GainSchedule {
    /// Parse `"gains"` or `"gains_damper"`.
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "gains" => Ok(GainSchedule::Gains),
            "gains_damper" => Ok(GainSchedule::GainsDamper),
            other => Err(Error::invalid("gain_schedule", other, "\"gains\" or \"gains_damper\"")),
        }
    }

    /// The name [`GainSchedule::parse`] reads.
    pub fn name(self) -> &'static str {
        GAIN_SCHEDULE_NAMES[self as usize]
    }
}

/// Most action values of any mode.
pub const MAX_ACTION_DIM: usize = 4;

/// One car's action, padded with zeros past [`EnvConfig::action_dim`].
pub type Action = [f64; MAX_ACTION_DIM];

/// `a` (at least [`EnvConfig::action_dim`] values are read; more are ignored) as an [`Action`]:
/// missing values are 0.
#[inline]
pub fn action_of(a: &[f64]) -> Action {
    let mut out = [0.0; MAX_ACTION_DIM];
    let n = a.len().min(MAX_ACTION_DIM);
    out[..n].copy_from_slice(&a[..n]);
    out
}

/// Advance the gain scheduler `ctrl` for the coming period of `car` and return its gain-mode
/// action (unclipped; zeros past [`EnvConfig::action_dim`]): its switching gains
/// `2 K / k_max − 1`, and with [`GainSchedule::GainsDamper`] its damper weights
/// `2 c / damper_cancel_max − 1` (the env law's own `damper_cancel` for a scheduler that does not
/// schedule them). `sliding` holds the env law's sliding variables of the previous period: a
/// scheduler that needs no more reads them ([`Controller::schedule_gains`]) instead of running
/// a copy of the law; any other (or with `None`) commands.
pub fn gain_actions(
    ctrl: &mut dyn Controller,
    car: &Car,
    sliding: Option<[f64; 4]>,
    cfg: &EnvConfig,
) -> Action {
    if !sliding.is_some_and(|s| ctrl.schedule_gains(s)) {
        ctrl.command(car);
    }
    let k = ctrl.gains();
    let mut out = [2.0 * k[0] / cfg.k_max[0] - 1.0, 2.0 * k[1] / cfg.k_max[1] - 1.0, 0.0, 0.0];
    if cfg.gain_schedule == GainSchedule::GainsDamper {
        let c = ctrl.damper_weights().unwrap_or([cfg.gain_law.damper_cancel; 2]);
        out[2] = 2.0 * c[0] / cfg.damper_cancel_max - 1.0;
        out[3] = 2.0 * c[1] / cfg.damper_cancel_max - 1.0;
    }
    out
}

/// Largest sampled loop gain `(ε + K/Φ) T` of the gain-mode band [`gain_band`]: the surface
/// shrinks by at least half each control period inside the boundary layer, and never flips sign
/// from the reaching law alone (that happens above 1; above 2 the loop is unstable).
pub const GAIN_LOOP_BOUND: f64 = 0.5;

/// The switching gains `[heave, pitch]` at which the sampled loop gain of `law` at the control
/// period `control_period` (s) reaches [`GAIN_LOOP_BOUND`]: `K = Φ (GAIN_LOOP_BOUND / T − ε)`,
/// in the units of `Ṡ`. An error naming `control_period` when the reaching rate ε alone already
/// exceeds the bound (T ≥ GAIN_LOOP_BOUND / ε).
pub fn gain_band(law: &SlidingParams, control_period: f64) -> Result<[f64; 2]> {
    positive("control_period", control_period)?;
    if GAIN_LOOP_BOUND / control_period <= law.epsilon {
        return Err(Error::range(
            "control_period",
            control_period,
            format!(
                "below {GAIN_LOOP_BOUND} / epsilon = {} s for gain mode's default k_max (or pass k_max)",
                GAIN_LOOP_BOUND / law.epsilon
            ),
        ));
    }
    // Φ (ρ − ε T) / T rather than Φ (ρ / T − ε): the same number, without a last-bit error at
    // round control periods (2.4, not 2.4000000000000004, at 10 ms).
    let headroom = GAIN_LOOP_BOUND - law.epsilon * control_period;
    Ok([law.boundary[0] * headroom / control_period, law.boundary[1] * headroom / control_period])
}

/// Everything shared by the cars of one environment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EnvConfig {
    /// Car parameters.
    pub params: Params,
    /// Default road (each car can have its own).
    pub road: RoadSpec,
    /// Default faults (each car can have its own).
    pub fault: Fault,
    /// Plant step, s.
    pub dt: f64,
    /// Plant steps per control period.
    pub control_steps: usize,
    /// Control periods per episode before truncation.
    pub max_episode_steps: u32,
    /// How actions are read.
    pub action_mode: ActionMode,
    /// Reward weights.
    pub reward: RewardWeights,
    /// Number of preview points (0 = none).
    pub preview: usize,
    /// Spacing of the preview points, m.
    pub preview_spacing_m: f64,
    /// Whether the actuator effectiveness is observed.
    pub observe_fault: bool,
    /// Whether the privileged rest of the state (tire deflections, road slope) is observed.
    pub observe_state: bool,
    /// Whether the delivered actuator forces of the last plant step are observed.
    pub observe_force: bool,
    /// Whether the reference fault detector's diagnosis is observed.
    pub observe_diagnosis: bool,
    /// Whether going beyond the travel limit ends the episode.
    pub terminate_on_travel: bool,
    /// Largest switching gains `[heave (m/s^(2+α)), pitch (rad/s^(2+α))]` of gain mode. The
    /// default is [`gain_band`] of the default law at the default control period (10 ms); after
    /// changing `dt`, `control_steps` or `gain_law`, [`EnvConfig::with_gain_band`] recomputes it
    /// (the Python front does so whenever `k_max` is not given).
    pub k_max: [f64; 2],
    /// What gain mode's action schedules.
    pub gain_schedule: GainSchedule,
    /// Largest scheduled damper weight of [`GainSchedule::GainsDamper`], `(0, 1]`.
    pub damper_cancel_max: f64,
    /// Tuning of the gain-mode sliding-mode law (its `gain` field is unused: the action sets
    /// the gains); default that of `fosmc`.
    pub gain_law: SlidingParams,
    /// Force mode only: the reference controller the action is a residual on (`None`: plain
    /// force actions). An `lqr` base is designed on this env's reward weights.
    pub residual_on: Option<ControllerConfig>,
    /// Residual force per unit action, as a fraction of the force limit, `(0, 1]`.
    pub residual_scale: f64,
    /// Force mode (no residual): commanded force per unit action, as a fraction of the force
    /// limit, `(0, 1]`.
    pub action_scale: f64,
    /// Points of the front road's recent history observed (privileged; 0 = none).
    pub road_history: usize,
    /// Observation frames of previous control periods appended (0 = none).
    pub history: usize,
}

impl Default for EnvConfig {
    fn default() -> Self {
        let gain_law = ControllerConfig::defaults(ControllerKind::Fosmc).sliding;
        let (dt, control_steps) = (1e-3, 10);
        // The default law's ε·T at 10 ms is far inside GAIN_LOOP_BOUND (a unit test checks it).
        let k_max =
            gain_band(&gain_law, control_steps as f64 * dt).expect("the default law has a band at 10 ms");
        EnvConfig {
            params: Params::default(),
            road: RoadSpec::Iso8608 {
                roughness: 64e-6,
                speed_mps: 60.0 / 3.6,
                n0: crate::model::road::ISO_N0,
                n00: crate::model::road::ISO_N00,
                two_sided: false,
            },
            fault: Fault::default(),
            dt,
            control_steps,
            max_episode_steps: 1000,
            action_mode: ActionMode::Force,
            reward: RewardWeights::default(),
            preview: 0,
            preview_spacing_m: 0.5,
            observe_fault: false,
            observe_state: false,
            observe_force: false,
            observe_diagnosis: false,
            terminate_on_travel: true,
            k_max,
            gain_schedule: GainSchedule::Gains,
            damper_cancel_max: DEFAULT_DAMPER_CANCEL_MAX,
            gain_law,
            residual_on: None,
            residual_scale: 0.25,
            action_scale: 1.0,
            road_history: 0,
            history: 0,
        }
    }
}

impl EnvConfig {
    /// This config with `k_max` set to [`gain_band`] of its own `gain_law` at its own control
    /// period (`dt · control_steps`); an error naming `control_period` where the law has no band.
    pub fn with_gain_band(mut self) -> Result<Self> {
        self.k_max = gain_band(&self.gain_law, self.control_period())?;
        Ok(self)
    }

    /// Check every field.
    pub fn validate(&self) -> Result<()> {
        self.params.validate()?;
        self.road.validate()?;
        self.fault.validate()?;
        positive("dt", self.dt)?;
        if !(1..=MAX_CONTROL_STEPS).contains(&self.control_steps) {
            return Err(Error::range(
                "control_steps",
                self.control_steps as f64,
                format!("[1, {MAX_CONTROL_STEPS}] plant steps per control period (control_period / dt)"),
            ));
        }
        if self.max_episode_steps == 0 {
            return Err(Error::range("max_episode_steps", 0.0, ">= 1"));
        }
        for (name, w) in REWARD_WEIGHT_NAMES.iter().zip(self.reward_values()) {
            non_negative(&format!("reward_weights[{name:?}]"), w)?;
        }
        if self.preview > MAX_PREVIEW {
            return Err(Error::range("preview", self.preview as f64, format!("[0, {MAX_PREVIEW}]")));
        }
        positive("preview_spacing", self.preview_spacing_m)?;
        positive("k_max[0]", self.k_max[0])?;
        positive("k_max[1]", self.k_max[1])?;
        in_open_closed("damper_cancel_max", self.damper_cancel_max, 1.0)?;
        if self.gain_schedule != GainSchedule::Gains && self.action_mode != ActionMode::Gain {
            return Err(Error::invalid(
                "gain_schedule",
                self.gain_schedule.name(),
                "\"gains\" in force mode (it picks what gain mode's action schedules)",
            ));
        }
        in_open_closed("residual_scale", self.residual_scale, 1.0)?;
        if !(self.action_scale.is_finite() && self.action_scale > 0.0 && self.action_scale <= 1.0) {
            return Err(Error::range(
                "action_scale",
                self.action_scale,
                "(0, 1]: force per unit action / force limit",
            ));
        }
        if self.action_scale != 1.0 && (self.action_mode != ActionMode::Force || self.residual_on.is_some()) {
            return Err(Error::range(
                "action_scale",
                self.action_scale,
                "1 in gain mode and with residual_on (use residual_scale there)",
            ));
        }
        if self.road_history > MAX_ROAD_HISTORY {
            return Err(Error::range(
                "road_history",
                self.road_history as f64,
                format!("[0, {MAX_ROAD_HISTORY}]"),
            ));
        }
        if self.history > MAX_HISTORY {
            return Err(Error::range("history", self.history as f64, format!("[0, {MAX_HISTORY}]")));
        }
        if let Some(base) = &self.residual_on {
            base.validate()?;
            if self.action_mode == ActionMode::Gain {
                self.check_gain_scheduler("residual_on", base)?;
            }
        }
        self.gain_law.validate()
    }

    /// Whether `config` can schedule this gain-mode env's law: `smc`, `fosmc`, `rbf_fosmc`, or a
    /// damper tracker (`fosmc_lqr_damper`, `fosmc_lqr_fault_aware_damper`, `fosmc_lqg_ftc_damper`) with
    /// [`GainSchedule::GainsDamper`], on the env's sliding law (the
    /// switching gains aside). `field` names the setting in the error.
    pub fn check_gain_scheduler(&self, field: &str, config: &ControllerConfig) -> Result<()> {
        let name = crate::control::CONTROLLER_NAMES[config.kind as usize];
        if config.kind.is_lqr()
            || matches!(config.kind, ControllerKind::Passive | ControllerKind::RbfFosmcFtc)
        {
            return Err(Error::invalid(
                field,
                name,
                "smc, fosmc, rbf_fosmc, fosmc_lqr_damper, fosmc_lqr_fault_aware_damper or \
                 fosmc_lqg_ftc_damper in gain mode \
                 (the action is a pair of switching gains; use action_mode=\"force\" for passive, \
                 rbf_fosmc_ftc and lqr)",
            ));
        }
        if config.kind.tracks_lqr() && self.gain_schedule != GainSchedule::GainsDamper {
            return Err(Error::invalid(
                field,
                name,
                "a gain-mode env with gain_schedule=\"gains_damper\" (it schedules the damper weights)",
            ));
        }
        let law = self.gain_law;
        if (SlidingParams { gain: law.gain, ..config.sliding }) != law {
            return Err(Error::invalid(
                field,
                name,
                "the env's sliding law in gain mode (tune the env's gain_law_params instead)",
            ));
        }
        Ok(())
    }

    /// Observation entries of the residual base: its forces (force mode) or its action (gain).
    fn base_obs_dim(&self) -> usize {
        match self.action_mode {
            ActionMode::Force => 2,
            ActionMode::Gain => self.action_dim(),
        }
    }

    /// `config` as it runs in this env: an `lqr` takes the env's reward weights as its cost
    /// weights, so that it is designed on the env's own reward.
    pub fn on_env_reward(&self, mut config: ControllerConfig) -> ControllerConfig {
        if config.kind.uses_lqr() {
            config.lqr = config.lqr.with_reward(&self.reward);
        }
        config
    }

    /// The residual base controller, built for this env ([`EnvConfig::on_env_reward`]).
    fn build_base(&self) -> Result<Option<Box<dyn Controller>>> {
        let Some(base) = self.residual_on else { return Ok(None) };
        self.on_env_reward(base).build(self.control_period()).map(Some)
    }

    /// Control period, s.
    pub fn control_period(&self) -> f64 {
        self.dt * self.control_steps as f64
    }

    fn reward_values(&self) -> [f64; 6] {
        let r = &self.reward;
        [r.body_acc, r.pitch_acc, r.deflection, r.tire_load, r.effort, r.termination]
    }

    /// Values per action: 4 in gain mode with [`GainSchedule::GainsDamper`], else 2.
    pub fn action_dim(&self) -> usize {
        match (self.action_mode, self.gain_schedule) {
            (ActionMode::Gain, GainSchedule::GainsDamper) => 4,
            _ => 2,
        }
    }

    /// Length of the observation vector: one frame, and `history` frames of previous periods.
    pub fn obs_dim(&self) -> usize {
        self.frame_dim() * (1 + self.history)
    }

    /// Length of one observation frame (the observation without its history).
    pub fn frame_dim(&self) -> usize {
        12 + if self.action_mode == ActionMode::Gain { 4 } else { 0 }
            + (self.action_dim() - 2)
            + self.preview
            + if self.observe_fault { 2 } else { 0 }
            + if self.observe_state { 3 } else { 0 }
            + if self.residual_on.is_some() { self.base_obs_dim() } else { 0 }
            + if self.observe_force { 2 } else { 0 }
            + if self.observe_diagnosis { 6 } else { 0 }
            + self.road_history
    }

    /// Names of the observation entries, in order.
    pub fn obs_names(&self) -> Vec<String> {
        let mut names: Vec<String> = [
            "heave_rate",
            "pitch_rate",
            "defl_front",
            "defl_rear",
            "defl_rate_front",
            "defl_rate_rear",
            "wheel_rate_front",
            "wheel_rate_rear",
            "body_acc",
            "pitch_acc",
            "action_front",
            "action_rear",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        if self.action_mode == ActionMode::Gain {
            names.extend(["s_heave", "s_pitch", "s_dot_heave", "s_dot_pitch"].map(String::from));
        }
        if self.action_dim() == 4 {
            names.extend(["action_damper_front", "action_damper_rear"].map(String::from));
        }
        names.extend((1..=self.preview).map(|j| format!("preview_{j}")));
        if self.observe_fault {
            names.extend(["effectiveness_front", "effectiveness_rear"].map(String::from));
        }
        if self.observe_state {
            names.extend(["tire_defl_front", "tire_defl_rear", "road_slope"].map(String::from));
        }
        if self.residual_on.is_some() {
            let base: &[&str] = match self.action_mode {
                ActionMode::Force => &["base_force_front", "base_force_rear"],
                ActionMode::Gain => &[
                    "base_action_heave_gain",
                    "base_action_pitch_gain",
                    "base_action_damper_front",
                    "base_action_damper_rear",
                ],
            };
            names.extend(base[..self.base_obs_dim()].iter().map(|s| s.to_string()));
        }
        if self.observe_force {
            names.extend(["force_front", "force_rear"].map(String::from));
        }
        if self.observe_diagnosis {
            names.extend(
                [
                    "fdi_alarm_front",
                    "fdi_alarm_rear",
                    "fdi_effectiveness_front",
                    "fdi_effectiveness_rear",
                    "fdi_offset_front",
                    "fdi_offset_rear",
                ]
                .map(String::from),
            );
        }
        names.extend((1..=self.road_history).map(|j| format!("road_history_{j}")));
        let frame = names.clone();
        for h in 1..=self.history {
            names.extend(frame.iter().map(|n| format!("{n}_prev{h}")));
        }
        names
    }
}

/// What a snapshot stores of a [`Preview`] (the offsets are rebuilt from the configuration).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct PreviewSnapshot<'a> {
    ahead: RoadSnapshot<'a>,
    ring: Cow<'a, [f64]>,
    step: usize,
}

/// Look-ahead of the road: a second road state with the same realisation, run ahead of the car,
/// and a ring of its front heights.
#[derive(Debug, Clone)]
struct Preview {
    ahead: RoadState,
    ring: Vec<f64>,
    /// Plant steps since the reset.
    step: usize,
    /// Offsets (in plant steps, fractional) of the preview points.
    offsets: Vec<f64>,
}

impl Preview {
    fn new(cfg: &EnvConfig, road: &RoadSpec, seed: u64) -> Result<Self> {
        let speed = road.speed_mps();
        let offsets: Vec<f64> =
            (1..=cfg.preview).map(|j| j as f64 * cfg.preview_spacing_m / speed / cfg.dt).collect();
        let last = offsets.last().map_or(0.0, |o| o.floor());
        let horizon = crate::memory::check_samples(
            "preview_spacing",
            cfg.preview_spacing_m,
            last + 3.0,
            "the preview ring (preview · spacing / speed / dt)",
        )? - 1;
        let ahead = RoadState::new(road, cfg.params.wheelbase(), cfg.dt, derive_seed(seed, ROAD_STREAM))?;
        let ring = crate::memory::try_filled("preview ring", horizon + 1, 0.0)?;
        let mut p = Preview { ahead, ring, step: 0, offsets };
        p.reset(seed);
        Ok(p)
    }

    fn snapshot(&self) -> PreviewSnapshot<'_> {
        PreviewSnapshot { ahead: self.ahead.snapshot(), ring: Cow::Borrowed(&self.ring), step: self.step }
    }

    /// The preview of `cfg` for a car on the road `ahead` was built from, restored.
    fn restore(cfg: &EnvConfig, s: PreviewSnapshot<'_>) -> Result<Self> {
        let ahead = RoadState::restore(s.ahead)?;
        let mut p = Preview::new(cfg, ahead.spec(), 0).map_err(corrupt)?;
        check_len("preview ring", s.ring.len(), p.ring.len())?;
        p.ahead = ahead;
        p.ring.copy_from_slice(&s.ring);
        p.step = s.step;
        Ok(p)
    }

    fn reset(&mut self, seed: u64) {
        self.ahead.reset(derive_seed(seed, ROAD_STREAM));
        self.step = 0;
        let len = self.ring.len();
        self.ring[0] = self.ahead.heights()[0];
        for k in 1..len {
            self.ring[k] = self.ahead.advance()[0];
        }
    }

    /// Keep up with the car after one plant step.
    #[inline]
    fn advance(&mut self) {
        self.step += 1;
        let len = self.ring.len();
        self.ring[(self.step + len - 1) % len] = self.ahead.advance()[0];
    }

    /// Front height `ago` steps ahead of now.
    #[inline]
    fn at(&self, ahead: usize) -> f64 {
        self.ring[(self.step + ahead) % self.ring.len()]
    }

    fn write(&self, out: &mut [f32]) {
        let now = self.at(0);
        for (o, &off) in out.iter_mut().zip(&self.offsets) {
            let k = off.floor() as usize;
            let frac = off - k as f64;
            let h = self.at(k) + frac * (self.at(k + 1) - self.at(k));
            *o = scaled(h - now, 0.05);
        }
    }
}

#[inline]
fn scaled(v: f64, scale: f64) -> f32 {
    let x = (v / scale) as f32;
    if x.is_finite() {
        x.clamp(-OBS_CLIP, OBS_CLIP)
    } else {
        0.0
    }
}

/// What one control period produced.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepResult {
    /// Reward.
    pub reward: f64,
    /// The episode ended by a terminal state.
    pub terminated: bool,
    /// The episode ended by the time limit.
    pub truncated: bool,
}

/// Why a period ends at a plant step: the state diverged, or a suspension left its travel.
#[derive(Debug, Clone, Copy, Default)]
struct Ends {
    diverged: bool,
    travel: bool,
}

/// What the cost terms of `L` cars' periods read of them, in lanes: travel limits (m), static
/// tire loads `[axle]` (N) and effort terms.
#[derive(Debug, Clone, Copy)]
struct PeriodLanes<const L: usize> {
    travel_limit: Lanes<L>,
    static_load: [Lanes<L>; 2],
    effort: Lanes<L>,
}

impl<const L: usize> PeriodLanes<L> {
    #[inline(always)]
    fn gather(periods: &[Period; L]) -> Self {
        let mut k = PeriodLanes { travel_limit: [0.0; L], static_load: [[0.0; L]; 2], effort: [0.0; L] };
        for (l, p) in periods.iter().enumerate() {
            (k.travel_limit[l], k.effort[l]) = (p.travel_limit, p.effort);
            (k.static_load[0][l], k.static_load[1][l]) = (p.static_load[0], p.static_load[1]);
        }
        k
    }
}

/// One plant step of `L` cars' periods (`k`): each lane's weighted, capped cost terms (outputs
/// `o`, states `x` and road heights `road[axle]` at the end of the step) and why its period ends.
/// Written term by term over the lanes, so that each is one vector operation across them.
#[inline(always)]
fn plant_step_costs<const L: usize>(
    cfg: &EnvConfig,
    k: &PeriodLanes<L>,
    o: &LaneOutputs<L>,
    x: &LaneState<L>,
    road: &[Lanes<L>; 2],
) -> ([f64; L], [Ends; L]) {
    let w = &cfg.reward;
    // Every term is a square or a sum of squares (>= 0, +inf or NaN), where `min` is the cap:
    // it takes +inf to the cap, and NaN too (`f64::min` returns the other operand).
    let cap = |v: f64| v.min(COST_CAP);
    let diverged = crate::sim::diverged_lanes(x, road);
    let mut cost = [0.0; L];
    for l in 0..L {
        let tl = k.travel_limit[l];
        let defl = (o.deflection[0][l] / tl).powi(2) + (o.deflection[1][l] / tl).powi(2);
        let sl = [k.static_load[0][l], k.static_load[1][l]];
        let tire = (o.tire_load[0][l] / sl[0]).powi(2) + (o.tire_load[1][l] / sl[1]).powi(2);
        cost[l] = w.body_acc * cap(o.body_acc[l].powi(2))
            + w.pitch_acc * cap(o.pitch_acc[l].powi(2))
            + w.deflection * cap(defl)
            + w.tire_load * cap(tire)
            + w.effort * k.effort[l];
    }
    let mut ends = [Ends::default(); L];
    for l in 0..L {
        let tl = k.travel_limit[l];
        let beyond = (o.deflection[0][l].abs() > tl) | (o.deflection[1][l].abs() > tl);
        ends[l] = Ends { diverged: diverged[l], travel: cfg.terminate_on_travel & beyond };
    }
    (cost, ends)
}

/// One control period under way: its command and the reward terms so far.
#[derive(Debug, Clone, Copy)]
struct Period {
    /// Commanded forces of the period, N.
    command: [f64; 2],
    /// Normalised effort term of the command, `Σ (uᵢ / force_limit)²`.
    effort: f64,
    /// The car's travel limit (m) and static tire loads (N).
    travel_limit: f64,
    static_load: [f64; 2],
    /// Sum of the weighted cost terms over the plant steps so far, and their count.
    cost: f64,
    substeps: usize,
}

/// What a snapshot stores of an [`EnvCar`]: every piece of its state (its configuration is the
/// batch's; what derives from it is rebuilt).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EnvCarSnapshot<'a> {
    road: RoadSpec,
    fault: Fault,
    car: CarSnapshot<'a>,
    preview: Option<PreviewSnapshot<'a>>,
    /// The gain-mode law's memory (`None` in force mode).
    law: Option<LawSnapshot<'a>>,
    /// The residual base controller's memory.
    base: Option<ControllerSnapshot<'a>>,
    /// The fault detector's memory (`observe_diagnosis`).
    detector: Option<DetectorSnapshot>,
    last_action: Action,
    last_base: Action,
    steps: u32,
    needs_reset: bool,
    diverged: bool,
    travel: bool,
    seed: u64,
    unseeded_resets: u64,
    episodes: u64,
    fault_sampler: Option<FaultSamplerConfig>,
    randomisation: Option<DomainRandomisation>,
    randomised: bool,
    frames: Cow<'a, [f32]>,
    frame_head: usize,
}

/// One car's episode.
pub struct EnvCar {
    cfg: Arc<EnvConfig>,
    road: RoadSpec,
    fault: Fault,
    car: Car,
    preview: Option<Preview>,
    /// The gain-mode law (`None` in force mode: neither it, 688 bytes, nor its fractional
    /// memories, 1.6 kB of `f32` samples at the defaults, are allocated).
    law: Option<Box<SlidingModeLaw>>,
    /// The residual base controller ([`EnvConfig::residual_on`]).
    base: Option<Box<dyn Controller>>,
    /// The reference fault detector ([`EnvConfig::observe_diagnosis`]).
    detector: Option<Box<FaultDetector>>,
    last_action: Action,
    /// The residual base's forces of the last control period (N; force mode), or its action
    /// (gain mode).
    last_base: Action,
    steps: u32,
    needs_reset: bool,
    diverged: bool,
    travel: bool,
    seed: u64,
    unseeded_resets: u64,
    episodes: u64,
    fault_sampler: Option<Arc<FaultSamplerConfig>>,
    randomisation: Option<Arc<DomainRandomisation>>,
    /// The car runs on drawn parameters or road (to restore at the next reset once off).
    randomised: bool,
    /// Test hook: panic at the next step ([`EnvCar::inject_panic`]).
    panic_next_step: bool,
    /// Observation frames of the last `history` control periods, a ring of `history` frames;
    /// frame `h` periods ago at slot `(head + history − h) % history`.
    frames: Vec<f32>,
    frame_head: usize,
}

impl std::fmt::Debug for EnvCar {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("EnvCar")
            .field("road", &self.road)
            .field("fault", &self.fault)
            .field("steps", &self.steps)
            .field("seed", &self.seed)
            .finish_non_exhaustive()
    }
}

impl EnvCar {
    /// A car of environment `cfg` (validated here), reset with `seed`.
    pub fn new(cfg: Arc<EnvConfig>, seed: u64) -> Result<Self> {
        cfg.validate()?;
        let law = match cfg.action_mode {
            ActionMode::Gain => Some(Box::new(SlidingModeLaw::new(cfg.gain_law, cfg.control_period())?)),
            ActionMode::Force => None,
        };
        EnvCar::with_law(cfg, seed, law)
    }

    /// A car of this car's environment, reset with `seed`: what [`EnvCar::new`] gives, but
    /// sharing this car's gain-law weights (the batch's cars hold one copy of them).
    pub fn sibling(&self, seed: u64) -> Result<Self> {
        EnvCar::with_law(self.cfg.clone(), seed, self.law.as_ref().map(|l| Box::new(l.fresh())))
    }

    /// A car of `cfg` (validated) with the gain-mode law `law` (in its fresh state).
    fn with_law(cfg: Arc<EnvConfig>, seed: u64, law: Option<Box<SlidingModeLaw>>) -> Result<Self> {
        let road = cfg.road.clone();
        let fault = cfg.fault;
        let car = Car::new(cfg.params.clone(), &road, fault, cfg.dt, seed)?;
        let preview = if cfg.preview > 0 { Some(Preview::new(&cfg, &road, seed)?) } else { None };
        let base = cfg.build_base()?;
        let detector = if cfg.observe_diagnosis {
            Some(Box::new(FaultDetector::new(DiagnosisParams::default())?))
        } else {
            None
        };
        let mut env = EnvCar {
            cfg,
            road,
            fault,
            car,
            preview,
            law,
            base,
            detector,
            last_action: [0.0; MAX_ACTION_DIM],
            last_base: [0.0; MAX_ACTION_DIM],
            steps: 0,
            needs_reset: false,
            diverged: false,
            travel: false,
            seed,
            unseeded_resets: 0,
            episodes: 0,
            fault_sampler: None,
            randomisation: None,
            randomised: false,
            panic_next_step: false,
            frames: Vec::new(),
            frame_head: 0,
        };
        env.frames =
            crate::memory::try_filled("observation history", env.cfg.history * env.cfg.frame_dim(), 0.0)?;
        env.reset(Some(seed));
        Ok(env)
    }

    /// Test hook: the next [`EnvCar::step`] panics (to test that a panic in a batch worker
    /// reaches the caller as an error). Not for use outside tests.
    #[doc(hidden)]
    pub fn inject_panic(&mut self) {
        self.panic_next_step = true;
    }

    /// The car's whole state for a snapshot (its environment configuration is the caller's:
    /// [`EnvCar::restore`] takes it).
    pub fn snapshot(&self) -> EnvCarSnapshot<'_> {
        EnvCarSnapshot {
            road: self.road.clone(),
            fault: self.fault,
            car: self.car.snapshot(),
            preview: self.preview.as_ref().map(Preview::snapshot),
            law: self.law.as_ref().map(|l| l.snapshot()),
            base: self.base.as_ref().map(|b| b.snapshot()),
            detector: self.detector.as_ref().map(|d| d.snapshot()),
            last_action: self.last_action,
            last_base: self.last_base,
            steps: self.steps,
            needs_reset: self.needs_reset,
            diverged: self.diverged,
            travel: self.travel,
            seed: self.seed,
            unseeded_resets: self.unseeded_resets,
            episodes: self.episodes,
            fault_sampler: self.fault_sampler.as_deref().cloned(),
            randomisation: self.randomisation.as_deref().cloned(),
            randomised: self.randomised,
            frames: Cow::Borrowed(&self.frames),
            frame_head: self.frame_head,
        }
    }

    /// A car of environment `cfg` restored from an [`EnvCar::snapshot`]: what derives from `cfg`
    /// (the gain law, the residual base controller, the preview offsets) is rebuilt, and the
    /// snapshot's settings and lengths are checked against it.
    pub fn restore(cfg: Arc<EnvConfig>, s: EnvCarSnapshot<'_>) -> Result<Self> {
        s.road.validate().map_err(corrupt)?;
        s.fault.validate().map_err(corrupt)?;
        let car = Car::restore(s.car)?;
        if car.dt() != cfg.dt {
            return Err(corrupt("a car whose plant step is not its environment's"));
        }
        if s.preview.is_some() != (cfg.preview > 0) {
            return Err(corrupt("a road preview that does not match the configuration"));
        }
        let preview = s.preview.map(|p| Preview::restore(&cfg, p)).transpose()?;
        if s.law.is_some() != (cfg.action_mode == ActionMode::Gain) {
            return Err(corrupt("a gain-mode law that does not match the configuration's action mode"));
        }
        let law = match s.law {
            Some(state) => {
                let mut law = SlidingModeLaw::new(cfg.gain_law, cfg.control_period()).map_err(corrupt)?;
                law.restore(state)?;
                Some(Box::new(law))
            }
            None => None,
        };
        let mut base = cfg.build_base().map_err(corrupt)?;
        match (base.as_mut(), s.base) {
            (Some(b), Some(state)) => b.restore(state)?,
            (None, None) => {}
            _ => return Err(corrupt("a residual base controller that does not match the configuration")),
        }
        if s.detector.is_some() != cfg.observe_diagnosis {
            return Err(corrupt("a fault detector that does not match the configuration"));
        }
        let detector = match s.detector {
            Some(state) => {
                let mut d = FaultDetector::new(DiagnosisParams::default()).map_err(corrupt)?;
                d.restore(state)?;
                Some(Box::new(d))
            }
            None => None,
        };
        if let Some(f) = &s.fault_sampler {
            f.validate().map_err(corrupt)?;
        }
        if let Some(d) = &s.randomisation {
            d.validate().map_err(corrupt)?;
        }
        check_len("observation history", s.frames.len(), cfg.history * cfg.frame_dim())?;
        if !s.frames.is_empty() && s.frame_head >= cfg.history {
            return Err(corrupt("an observation history position beyond its length"));
        }
        Ok(EnvCar {
            road: s.road,
            fault: s.fault,
            car,
            preview,
            law,
            base,
            detector,
            last_action: s.last_action,
            last_base: s.last_base,
            steps: s.steps,
            needs_reset: s.needs_reset,
            diverged: s.diverged,
            travel: s.travel,
            seed: s.seed,
            unseeded_resets: s.unseeded_resets,
            episodes: s.episodes,
            fault_sampler: s.fault_sampler.map(Arc::new),
            randomisation: s.randomisation.map(Arc::new),
            randomised: s.randomised,
            panic_next_step: false,
            frames: s.frames.into_owned(),
            frame_head: s.frame_head,
            cfg,
        })
    }

    /// Drive on `road` from the next reset on.
    pub fn set_road(&mut self, road: RoadSpec) -> Result<()> {
        road.validate()?;
        let car = Car::new(self.cfg.params.clone(), &road, self.fault, self.cfg.dt, self.seed)?;
        let preview =
            if self.cfg.preview > 0 { Some(Preview::new(&self.cfg, &road, self.seed)?) } else { None };
        self.car = car;
        self.preview = preview;
        self.road = road;
        self.randomised = false;
        self.needs_reset = true;
        Ok(())
    }

    /// Use actuator faults `fault` from the next reset on.
    pub fn set_fault(&mut self, fault: Fault) -> Result<()> {
        self.car.set_fault(fault)?;
        self.fault = fault;
        self.needs_reset = true;
        Ok(())
    }

    /// Draw the faults from `sampler` at every reset from now on (`None`: keep the fixed
    /// faults of [`EnvCar::set_fault`]); the episode under way is not changed.
    pub fn set_fault_sampler(&mut self, sampler: Option<Arc<FaultSamplerConfig>>) -> Result<()> {
        if let Some(s) = &sampler {
            s.validate()?;
        }
        self.fault_sampler = sampler;
        Ok(())
    }

    /// Draw the parameters and road from `randomisation` at every reset from now on (`None`:
    /// back to the environment's parameters and the car's road at the next reset); the episode
    /// under way is not changed.
    pub fn set_randomisation(&mut self, randomisation: Option<Arc<DomainRandomisation>>) -> Result<()> {
        if let Some(r) = &randomisation {
            r.validate()?;
        }
        self.randomisation = randomisation;
        Ok(())
    }

    /// The fault sampler, if any.
    pub fn fault_sampler(&self) -> Option<&FaultSamplerConfig> {
        self.fault_sampler.as_deref()
    }

    /// A new car (and preview) with `params` on `road`.
    fn rebuild(&mut self, params: Params, road: &RoadSpec) -> Result<()> {
        let car = Car::new(params, road, self.fault, self.cfg.dt, self.seed)?;
        let preview =
            if self.cfg.preview > 0 { Some(Preview::new(&self.cfg, road, self.seed)?) } else { None };
        self.car = car;
        self.preview = preview;
        Ok(())
    }

    /// The per-episode draws of episode seed `episode_seed`: parameters and road, then faults.
    /// Each comes from its own stream of the episode seed, so a car's draws depend only on its
    /// seed and episode. Settings are validated when set, so the draws cannot fail; if one ever
    /// did, the car keeps its previous parameters or faults.
    fn draw_episode(&mut self, episode_seed: u64) {
        if let Some(dr) = self.randomisation.clone() {
            let mut rng = Pcg64::seed_from_u64(derive_seed(episode_seed, RANDOMISATION_STREAM));
            if let Ok((params, road)) = dr.sample(&self.cfg.params, &self.road, &mut rng) {
                self.randomised = self.rebuild(params, &road).is_ok();
            }
        } else if self.randomised {
            let road = self.road.clone();
            self.randomised = self.rebuild(self.cfg.params.clone(), &road).is_err();
        }
        if let Some(sampler) = &self.fault_sampler {
            let fault = sampler.sample(&mut fault_rng(episode_seed));
            if self.car.set_fault(fault).is_ok() {
                self.fault = fault;
            }
        }
    }

    /// Start a new episode: with `seed` when given, else with the next seed of the stream of
    /// the last seed given (so a seeded reset followed by unseeded ones is reproducible).
    pub fn reset(&mut self, seed: Option<u64>) {
        let episode_seed = match seed {
            Some(s) => {
                self.seed = s;
                self.unseeded_resets = 0;
                s
            }
            None => {
                self.unseeded_resets += 1;
                derive_seed(self.seed, RESET_STREAM.wrapping_add(self.unseeded_resets))
            }
        };
        self.draw_episode(episode_seed);
        self.car.reset(episode_seed, [0.0; STATE_DIM]);
        if let Some(p) = self.preview.as_mut() {
            p.reset(episode_seed);
        }
        if let Some(law) = self.law.as_mut() {
            law.reset();
        }
        if let Some(b) = self.base.as_mut() {
            b.reset();
        }
        if let Some(d) = self.detector.as_mut() {
            d.reset();
            d.update(&self.car, self.cfg.control_steps);
        }
        self.episodes = self.episodes.wrapping_add(1);
        self.last_action = [0.0; MAX_ACTION_DIM];
        self.last_base = [0.0; MAX_ACTION_DIM];
        self.steps = 0;
        self.needs_reset = false;
        self.diverged = false;
        self.travel = false;
        if self.cfg.history > 0 {
            // Padding: every previous frame is the reset observation (Gymnasium's
            // FrameStackObservation pads the same way).
            let fd = self.cfg.frame_dim();
            let mut frames = std::mem::take(&mut self.frames);
            self.write_frame(&mut frames[..fd]);
            for h in 1..self.cfg.history {
                frames.copy_within(0..fd, h * fd);
            }
            self.frames = frames;
            self.frame_head = 0;
        }
    }

    /// Pieces of [`EnvCar::prefetch`].
    pub const PREFETCH_PIECES: usize = 3 + SlidingModeLaw::PREFETCH_PIECES;

    /// Hint the cache to load piece `piece` (`< PREFETCH_PIECES`) of what this car's next step
    /// reads: 0-1 the car itself (two halves), 2 its road's delay line, then its gain-mode law's
    /// pieces. A batch spreads the pieces of the cars it steps next over the current cars' plant
    /// steps, so that their loads overlap arithmetic without a burst of misses.
    #[inline(always)]
    pub fn prefetch(&self, piece: usize) {
        let bytes = std::mem::size_of::<Self>();
        let this = std::ptr::from_ref(self).cast::<u8>();
        match piece {
            0 => crate::cache::prefetch_bytes(this, bytes / 2),
            1 => crate::cache::prefetch_bytes(this.wrapping_add(bytes / 2), bytes - bytes / 2),
            2 => self.car.prefetch(self.cfg.control_steps),
            _ => {
                if let Some(law) = &self.law {
                    law.prefetch(piece - 3);
                }
            }
        }
    }

    /// Pieces `pieces` of the prefetch of `cars` (piece `k` is piece `k % PREFETCH_PIECES` of
    /// car `k / PREFETCH_PIECES`; past the last car, nothing). Out of line, so that the hint
    /// code stays out of the lock-step kernel it is called from.
    #[inline(never)]
    pub fn prefetch_cars(cars: &[EnvCar], pieces: std::ops::Range<usize>) {
        for piece in pieces {
            if let Some(car) = cars.get(piece / Self::PREFETCH_PIECES) {
                car.prefetch(piece % Self::PREFETCH_PIECES);
            }
        }
    }

    /// Whether the episode has ended (the next [`EnvCar::step_autoreset`] resets).
    pub fn needs_reset(&self) -> bool {
        self.needs_reset
    }

    /// Number of resets so far (explicit or automatic): changes exactly when a new episode
    /// starts, so per-car state kept outside (a reference controller) knows when to reset.
    pub fn episode(&self) -> u64 {
        self.episodes
    }

    /// `[S_heave, S_pitch, Ṡ_heave, Ṡ_pitch]` of the gain-mode law's last command (zeros before
    /// the first of an episode); `None` in force mode.
    pub fn law_sliding(&self) -> Option<[f64; 4]> {
        self.law.as_ref().map(|l| l.last_sliding())
    }

    /// Control periods since the reset.
    pub fn steps(&self) -> u32 {
        self.steps
    }

    /// The simulated car.
    pub fn car(&self) -> &Car {
        &self.car
    }

    /// The road this car drives on.
    pub fn road(&self) -> &RoadSpec {
        &self.road
    }

    /// The configuration.
    pub fn config(&self) -> &EnvConfig {
        &self.cfg
    }

    /// The next-step autoreset step: when the episode ended on the previous step, reset instead
    /// (the action is ignored, reward 0, not terminated, not truncated); else [`EnvCar::step`].
    #[inline]
    pub fn step_autoreset(&mut self, action: &[f64]) -> StepResult {
        if self.needs_reset {
            self.reset(None);
            StepResult::default()
        } else {
            self.step(action)
        }
    }

    /// One control period under `action` ([`EnvConfig::action_dim`] finite values, clipped to
    /// [-1, 1]; missing ones are 0, extra ones ignored).
    #[inline]
    pub fn step(&mut self, action: &[f64]) -> StepResult {
        let mut period = self.begin_period(action_of(action));
        for _ in 0..self.cfg.control_steps {
            self.car.step(period.command);
            if self.after_plant_step(&mut period) {
                break;
            }
        }
        self.end_period(&period)
    }

    /// [`EnvCar::step_autoreset`] of `L` cars of one environment, bit for bit what `L` separate
    /// calls give: while every car's period runs, the cars' plant steps go in lock-step
    /// ([`Car::step_lanes_with`], their parameters gathered once per period); a car whose period
    /// ends early (termination) leaves the group and the others finish one by one. A group with a
    /// car to reset (or the test hook) is stepped one car at a time. The cars `ahead` (those a
    /// batch steps next) are prefetched ([`EnvCar::prefetch`]), piece by piece over the plant
    /// steps.
    ///
    /// On an x86-64 CPU with AVX2 the same code runs compiled for AVX2 (a lane group of 4 f64 is
    /// one 256-bit register instead of two 128-bit ones); Rust never contracts `a·b + c` into
    /// an FMA and AVX2 does not reorder sums, so the values are the same bits.
    #[inline]
    pub fn step_autoreset_lanes<const L: usize>(
        cars: &mut [EnvCar; L],
        actions: [Action; L],
        ahead: &[EnvCar],
    ) -> [StepResult; L] {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2 (checked just above).
            return unsafe { Self::step_lanes_avx2(cars, actions, ahead) };
        }
        Self::step_lanes_body(cars, actions, ahead)
    }

    /// [`EnvCar::step_autoreset_lanes`] compiled for AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn step_lanes_avx2<const L: usize>(
        cars: &mut [EnvCar; L],
        actions: [Action; L],
        ahead: &[EnvCar],
    ) -> [StepResult; L] {
        Self::step_lanes_body(cars, actions, ahead)
    }

    /// The body of [`EnvCar::step_autoreset_lanes`].
    #[inline(always)]
    fn step_lanes_body<const L: usize>(
        cars: &mut [EnvCar; L],
        actions: [Action; L],
        ahead: &[EnvCar],
    ) -> [StepResult; L] {
        let control_steps = cars.first().map_or(0, |c| c.cfg.control_steps);
        let pieces = ahead.len() * Self::PREFETCH_PIECES;
        if cars.iter().any(|c| c.needs_reset || c.panic_next_step || !Arc::ptr_eq(&c.cfg, &cars[0].cfg)) {
            Self::prefetch_cars(ahead, 0..pieces);
            let mut out = [StepResult::default(); L];
            for ((car, a), o) in cars.iter_mut().zip(actions).zip(&mut out) {
                *o = car.step_autoreset(&a);
            }
            return out;
        }
        let mut periods: [Period; L] = std::array::from_fn(|l| cars[l].begin_period(actions[l]));
        let mut done = 0;
        let mut running = [true; L];
        let mut run = LaneRun::start(cars.each_ref().map(|c| &c.car));
        let per_step = pieces.div_ceil(control_steps.max(1));
        let mut piece = 0;
        let cfg = Arc::clone(&cars[0].cfg);
        let consts = PeriodLanes::gather(&periods);
        while done < control_steps && running.iter().all(|&r| r) {
            run.step(&mut cars.each_mut().map(|c| &mut c.car), periods.map(|p| p.command));
            done += 1;
            if piece < pieces {
                Self::prefetch_cars(ahead, piece..piece + per_step);
                piece += per_step;
            }
            let (cost, ends) = plant_step_costs(&cfg, &consts, run.outputs(), run.state(), run.road());
            for l in 0..L {
                running[l] = !cars[l].book_plant_step(&mut periods[l], cost[l], ends[l]);
            }
        }
        run.finish(&mut cars.each_mut().map(|c| &mut c.car));
        for ((car, period), run) in cars.iter_mut().zip(&mut periods).zip(running) {
            if run {
                for _ in done..control_steps {
                    car.car.step(period.command);
                    if car.after_plant_step(period) {
                        break;
                    }
                }
            }
        }
        std::array::from_fn(|l| cars[l].end_period(&periods[l]))
    }

    /// The start of a control period: the action read, the command of the period.
    #[inline(always)]
    fn begin_period(&mut self, action: Action) -> Period {
        if self.panic_next_step {
            self.panic_next_step = false;
            panic!("halfcar test hook: injected panic in a car's step");
        }
        if self.cfg.history > 0 {
            // The observation the agent acted on becomes the newest previous frame.
            let fd = self.cfg.frame_dim();
            let mut frames = std::mem::take(&mut self.frames);
            let slot = self.frame_head * fd;
            self.write_frame(&mut frames[slot..slot + fd]);
            self.frames = frames;
            self.frame_head = (self.frame_head + 1) % self.cfg.history;
        }
        let cfg = &*self.cfg;
        // The car's own parameters: domain randomisation may change them per episode.
        let (force_limit, travel_limit, static_load) = {
            let p = self.car.params();
            (p.force_limit, p.travel_limit, self.car.static_tire_load())
        };
        let dim = cfg.action_dim();
        let mut a = action.map(|v| if v.is_finite() { v.clamp(-1.0, 1.0) } else { 0.0 });
        a[dim..].fill(0.0);
        self.last_action = a;
        // The law is there in gain mode only.
        let command = match self.law.as_mut() {
            None => match self.base.as_mut() {
                None => {
                    let unit = cfg.action_scale * force_limit;
                    [a[0] * unit, a[1] * unit]
                }
                Some(base) => {
                    let u = base.command(&self.car);
                    self.last_base = [u[0], u[1], 0.0, 0.0];
                    let r = cfg.residual_scale * force_limit;
                    [u[0] + a[0] * r, u[1] + a[1] * r].map(|v| if v.is_finite() { v } else { 0.0 })
                }
            },
            Some(law) => {
                // A residual on a scheduler: its action for this period plus the agent's.
                if let Some(base) = self.base.as_mut() {
                    self.last_base = gain_actions(base.as_mut(), &self.car, Some(law.last_sliding()), cfg);
                    for i in 0..dim {
                        a[i] = (self.last_base[i] + cfg.residual_scale * a[i]).clamp(-1.0, 1.0);
                    }
                }
                let gains = [0.5 * (a[0] + 1.0) * cfg.k_max[0], 0.5 * (a[1] + 1.0) * cfg.k_max[1]];
                let u = match cfg.gain_schedule {
                    GainSchedule::Gains => law.demand(&self.car, gains),
                    GainSchedule::GainsDamper => {
                        let c = [a[2], a[3]].map(|v| 0.5 * (v + 1.0) * cfg.damper_cancel_max);
                        law.demand_with(&self.car, gains, c)
                    }
                };
                u.map(|v| if v.is_finite() { v } else { 0.0 })
            }
        };
        let effort = command.map(|u| (u.clamp(-force_limit, force_limit) / force_limit).powi(2));
        Period { command, effort: effort[0] + effort[1], travel_limit, static_load, cost: 0.0, substeps: 0 }
    }

    /// Reward and termination bookkeeping after the period's last plant step (the car's
    /// [`Car::last`] record); `true` when the period ends early (terminated).
    #[inline(always)]
    fn after_plant_step(&mut self, period: &mut Period) -> bool {
        let rec = self.car.last();
        let x = self.car.state().map(|v| [v]);
        let k = PeriodLanes::gather(&[*period]);
        let ([cost], [ends]) =
            plant_step_costs(&self.cfg, &k, &(&rec.outputs).into(), &x, &rec.road.map(|v| [v]));
        self.book_plant_step(period, cost, ends)
    }

    /// Add one plant step's `cost` to `period` with the step's termination flags (`ends`); `true`
    /// when the period ends there.
    #[inline(always)]
    fn book_plant_step(&mut self, period: &mut Period, cost: f64, ends: Ends) -> bool {
        if let Some(pre) = self.preview.as_mut() {
            pre.advance();
        }
        period.substeps += 1;
        period.cost += cost;
        (self.diverged, self.travel) = (ends.diverged, ends.travel);
        ends.diverged || ends.travel
    }

    /// The end of a control period: step count, reward, flags.
    #[inline(always)]
    fn end_period(&mut self, period: &Period) -> StepResult {
        let cfg = &*self.cfg;
        if let Some(d) = self.detector.as_mut() {
            d.update(&self.car, cfg.control_steps);
        }
        self.steps += 1;
        let terminated = self.diverged || self.travel;
        // Both may hold at the last step, as with Gymnasium's TimeLimit.
        let truncated = self.steps >= cfg.max_episode_steps;
        let mut reward = -period.cost / period.substeps.max(1) as f64;
        if terminated {
            reward -= cfg.reward.termination * f64::from(cfg.max_episode_steps.saturating_sub(self.steps));
        }
        self.needs_reset = terminated || truncated;
        StepResult { reward, terminated, truncated }
    }

    /// Write the observation (length [`EnvConfig::obs_dim`]) into `out`.
    #[inline]
    pub fn observe(&self, out: &mut [f32]) {
        let fd = self.cfg.frame_dim();
        self.write_frame(&mut out[..fd]);
        let k = self.cfg.history;
        for h in 1..=k {
            let slot = (self.frame_head + k - h) % k * fd;
            out[h * fd..(h + 1) * fd].copy_from_slice(&self.frames[slot..slot + fd]);
        }
    }

    /// Write the current observation frame (length [`EnvConfig::frame_dim`]) into `out`.
    #[inline]
    fn write_frame(&self, out: &mut [f32]) {
        let cfg = &*self.cfg;
        let x = self.car.state();
        let o = &self.car.last().outputs;
        let tl = self.car.params().travel_limit;
        let base = [
            scaled(x[plant::HEAVE_RATE], 0.2),
            scaled(x[plant::PITCH_RATE], 0.2),
            scaled(o.deflection[0], tl),
            scaled(o.deflection[1], tl),
            scaled(o.deflection_rate[0], 0.5),
            scaled(o.deflection_rate[1], 0.5),
            scaled(x[plant::WHEEL_FRONT_RATE], 1.0),
            scaled(x[plant::WHEEL_REAR_RATE], 1.0),
            scaled(o.body_acc, 2.0),
            scaled(o.pitch_acc, 1.0),
            scaled(self.last_action[0], 1.0),
            scaled(self.last_action[1], 1.0),
        ];
        out[..12].copy_from_slice(&base);
        let mut at = 12;
        if let Some(law) = &self.law {
            let s = law.last_sliding();
            let scales = [0.05, 0.05, 2.0, 2.0];
            for i in 0..4 {
                out[at + i] = scaled(s[i], scales[i]);
            }
            at += 4;
        }
        if cfg.action_dim() == 4 {
            out[at] = scaled(self.last_action[2], 1.0);
            out[at + 1] = scaled(self.last_action[3], 1.0);
            at += 2;
        }
        if let Some(p) = &self.preview {
            p.write(&mut out[at..at + cfg.preview]);
            at += cfg.preview;
        }
        if cfg.observe_fault {
            let e = self.effectiveness();
            out[at] = scaled(e[0], 1.0);
            out[at + 1] = scaled(e[1], 1.0);
            at += 2;
        }
        if cfg.observe_state {
            let road = self.car.last().road;
            out[at] = scaled(x[WHEEL_FRONT] - road[0], 0.01);
            out[at + 1] = scaled(x[WHEEL_REAR] - road[1], 0.01);
            out[at + 2] = scaled(road[1] - road[0], 0.05);
            at += 3;
        }
        if cfg.residual_on.is_some() {
            let d = cfg.base_obs_dim();
            let unit = match cfg.action_mode {
                ActionMode::Force => cfg.residual_scale * self.car.params().force_limit,
                ActionMode::Gain => 1.0,
            };
            for i in 0..d {
                out[at + i] = scaled(self.last_base[i], unit);
            }
            at += d;
        }
        if cfg.observe_force {
            let unit = FORCE_OBS_SCALE * self.car.params().force_limit;
            let f = self.car.last().force;
            out[at] = scaled(f[0], unit);
            out[at + 1] = scaled(f[1], unit);
            at += 2;
        }
        if let Some(d) = &self.detector {
            let unit = FORCE_OBS_SCALE * self.car.params().force_limit;
            let [front, rear] = d.diagnosis();
            let alarm = |a: bool| if a { 1.0 } else { 0.0 };
            out[at..at + 6].copy_from_slice(&[
                alarm(front.alarm),
                alarm(rear.alarm),
                scaled(front.effectiveness, 1.0),
                scaled(rear.effectiveness, 1.0),
                scaled(front.offset_n, unit),
                scaled(rear.offset_n, unit),
            ]);
            at += 6;
        }
        if cfg.road_history > 0 {
            let road = self.car.road_state();
            let (d, frac) = road.rear_delay();
            let span = d as f64 + frac;
            let now = road.front_ago(0);
            for j in 1..=cfg.road_history {
                let ago = span * j as f64 / cfg.road_history as f64;
                let k = (ago.floor() as usize).min(road.history_len() - 1);
                let next = (k + 1).min(road.history_len() - 1);
                let f = ago - k as f64;
                let h = road.front_ago(k) + f * (road.front_ago(next) - road.front_ago(k));
                out[at + j - 1] = scaled(h - now, 0.05);
            }
        }
    }

    /// Actuator effectiveness `[front, rear]` at the current time (1 healthy, 0 dead).
    #[inline]
    pub fn effectiveness(&self) -> [f64; 2] {
        let t = self.car.time();
        self.car.fault().actuators().map(|a| a.effectiveness(t))
    }

    /// Write the info values (length [`INFO_DIM`], layout of the `INFO_*` offsets) into `out`.
    #[inline]
    pub fn info(&self, out: &mut [f64]) {
        let last = self.car.last();
        out[INFO_INDICATORS..INFO_INDICATORS + 6].copy_from_slice(&indicators(&last.outputs));
        out[INFO_EFFECTIVENESS..INFO_EFFECTIVENESS + 2].copy_from_slice(&self.effectiveness());
        out[INFO_STATE..INFO_STATE + STATE_DIM].copy_from_slice(self.car.state());
        out[INFO_FORCE..INFO_FORCE + 2].copy_from_slice(&last.force);
        out[INFO_ROAD..INFO_ROAD + 2].copy_from_slice(&last.road);
        out[INFO_TIME] = self.car.time();
        out[INFO_DIVERGED] = f64::from(u8::from(self.diverged));
        out[INFO_TRAVEL] = f64::from(u8::from(self.travel));
        let t = self.car.time();
        let frozen = self.car.frozen_forces();
        for (i, a) in self.car.fault().actuators().iter().enumerate() {
            let active = a.kind != FaultKind::None && t >= a.onset_s;
            out[INFO_FAULT_KIND + i] = f64::from(kind_code(&a.kind));
            out[INFO_FAULT_ONSET + i] = a.onset_s;
            out[INFO_FAULT_ACTIVE + i] = f64::from(u8::from(active));
            out[INFO_FAULT_BIAS + i] = match a.kind {
                FaultKind::Bias { force_n } if active => force_n,
                _ => 0.0,
            };
            out[INFO_FAULT_STUCK_FORCE + i] = frozen[i].unwrap_or(0.0);
        }
        out[INFO_EPISODE_RMS..INFO_EPISODE_RMS + 6].copy_from_slice(&self.car.metrics().episode_rms());
    }
}
