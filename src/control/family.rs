//! The reference controllers of the paper as one family behind the [`Controller`] trait:
//! `passive`, `smc`, `fosmc`, `rbf_fosmc` (the paper's FRSMC) and `rbf_fosmc_ftc` (FRFTC), and the
//! LQR yardsticks (privileged: full state and the front road's recent heights; [`super::lqr`]).
use super::ftc::{EffectivenessEstimator, FtcParams, FtcSnapshot};
use super::lqg::LqgSnapshot;
use super::lqg_ftc::{LqgFtc, LqgFtcSnapshot};
use super::lqr::{Lqr, LqrIndependentRoad, LqrKnows, LqrParams};
use super::rbf::{RbfGain, RbfParams, RbfSnapshot};
use super::sliding::{ForceSplit, LawSnapshot, SlidingModeLaw, SlidingParams};
use crate::diagnosis::{ActuatorDiagnosis, DiagnosisParams};
use crate::error::{Error, Result};
use crate::model::car::Car;
use crate::model::road::RoadSnapshot;
use serde::{Deserialize, Serialize};

/// A controller that turns the car's (privileged) state into two commanded forces each control
/// period. State is per car; nothing allocates after construction.
pub trait Controller: Send + Sync {
    /// Forget all internal state (episode reset).
    fn reset(&mut self);

    /// Commanded forces `[front, rear]` (N) for the next control period.
    fn command(&mut self, car: &Car) -> [f64; 2];

    /// A controller of the same configuration in the state [`ControllerConfig::build`] gives,
    /// sharing this one's read-only tables (the fractional operators' weights, 3.2 kB at the
    /// defaults), or `None` where there is nothing to share (build another instead).
    fn sibling(&self) -> Option<Box<dyn Controller>> {
        None
    }

    /// `[S_heave, S_pitch, Ṡ_heave, Ṡ_pitch]` of the last command (zeros for `passive`).
    fn sliding(&self) -> [f64; 4] {
        [0.0; 4]
    }

    /// Switching gains `[K_heave, K_pitch]` used by the last command.
    fn gains(&self) -> [f64; 2] {
        [0.0; 2]
    }

    /// Advance only the gain scheduling, on `sliding`: `[S_heave, S_pitch, Ṡ_heave, Ṡ_pitch]` of
    /// the previous period from the law the gains drive (a law of the same tuning fed the same
    /// car, such as a gain-mode env's), so that [`Controller::gains`] answers for the coming
    /// period without this controller running a law of its own. `false`, with nothing done,
    /// where the gains need the controller's own law or more (then call [`Controller::command`]).
    fn schedule_gains(&mut self, _sliding: [f64; 4]) -> bool {
        false
    }

    /// The equivalent control's damper weights `[front, rear]` (in `[0, 1]`) of the last
    /// command, for a controller that schedules them; `None` (the law's own) for the others.
    fn damper_weights(&self) -> Option<[f64; 2]> {
        None
    }

    /// The fault diagnosis `[front, rear]` behind the last command, for a controller that
    /// diagnoses faults (`lqg_ftc`); `None` for the others.
    fn diagnosis(&self) -> Option<[ActuatorDiagnosis; 2]> {
        None
    }

    /// Hint the cache to load the memory the next [`Controller::command`] reads (a batch does
    /// this for the controllers it asks next); nothing by default.
    fn prefetch(&self) {}

    /// [`Controller::prefetch`] for the next [`Controller::schedule_gains`] instead (where that
    /// reads less than a command).
    fn prefetch_schedule(&self) {
        self.prefetch();
    }

    /// The controller's memory (not its tuning, nor what derives from it) for a snapshot.
    fn snapshot(&self) -> ControllerSnapshot<'_> {
        ControllerSnapshot::Stateless
    }

    /// Take back the memory of [`Controller::snapshot`] into a controller built from the same
    /// configuration; a snapshot of another member of the family is an error.
    fn restore(&mut self, s: ControllerSnapshot<'_>) -> Result<()> {
        match s {
            ControllerSnapshot::Stateless => Ok(()),
            other => Err(other.mismatch()),
        }
    }
}

/// What a snapshot stores of a [`Controller`]: its memory, by kind of controller. Designs and
/// their caches (LQR gains, Kalman filters) are not stored: they are rebuilt from the
/// configuration and the car when next needed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum ControllerSnapshot<'a> {
    /// No memory (`passive`; `lqr_independent_road`, whose gain derives from the car's
    /// parameters and road speed).
    Stateless,
    /// `smc`, `fosmc`: the sliding law's memory.
    Sliding(LawSnapshot<'a>),
    /// `rbf_fosmc`, `rbf_fosmc_ftc`: the law, the two networks and the fault estimator.
    Rbf {
        /// The sliding law's memory.
        law: LawSnapshot<'a>,
        /// The heave and pitch networks (boxed, as the estimator: the variants stay of a size).
        rbf: Box<[RbfSnapshot; 2]>,
        /// The fault estimator (`rbf_fosmc_ftc` only).
        ftc: Option<Box<FtcSnapshot>>,
    },
    /// `lqr`, `lqr_preview`, `lqr_fault_aware`: the look-ahead road of the preview.
    Lqr(Option<RoadSnapshot<'a>>),
    /// `lqg`: the Kalman filter's estimate and the last command.
    Lqg(LqgSnapshot),
    /// `fosmc_lqr_damper`, `fosmc_lqr_fault_aware_damper`, `fosmc_lqg_ftc_damper`: the sliding
    /// law's memory, the last damper weights and the tracked controller's memory.
    DamperTracks {
        /// The sliding law's memory.
        law: LawSnapshot<'a>,
        /// Damper weights of the last command.
        weights: [f64; 2],
        /// The controller whose force the weights track.
        target: Box<ControllerSnapshot<'a>>,
    },
    /// `lqg_ftc`: the filter's, the detector's and the design's memory.
    LqgFtc(Box<LqgFtcSnapshot>),
}

impl ControllerSnapshot<'_> {
    /// The error for a snapshot restored into a controller of another kind.
    pub fn mismatch(&self) -> crate::error::Error {
        let kind = match self {
            ControllerSnapshot::Stateless => "a memoryless controller",
            ControllerSnapshot::Sliding(_) => "smc/fosmc",
            ControllerSnapshot::Rbf { .. } => "rbf_fosmc/rbf_fosmc_ftc",
            ControllerSnapshot::Lqr(_) => "lqr",
            ControllerSnapshot::Lqg(_) => "lqg",
            ControllerSnapshot::DamperTracks { .. } => "a damper tracker",
            ControllerSnapshot::LqgFtc(_) => "lqg_ftc",
        };
        crate::snapshot::corrupt(format!("the state of {kind} for a controller of another kind"))
    }
}

/// Which member of the family.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ControllerKind {
    /// No actuator force.
    Passive,
    /// Integer-order SMC (α = 0), fixed switching gain.
    Smc,
    /// Fractional-order SMC, fixed switching gain.
    Fosmc,
    /// Fractional-order SMC with the RBF-scheduled switching gain (FRSMC).
    RbfFosmc,
    /// RBF-FOSMC with online effectiveness/bias estimation and command rescaling (FRFTC).
    RbfFosmcFtc,
    /// The optimum on the env's reward for the linearised car: discrete-time LQR on the plant
    /// state and the front road's heights over the wheelbase delay (privileged).
    Lqr,
    /// `Lqr` with a preview of the road ahead of the front wheel (privileged).
    LqrPreview,
    /// `Lqr` redesigned for the true actuator faults (privileged: perfect fault diagnosis).
    LqrFaultAware,
    /// The earlier LQR, whose model takes the rear road as independent of the front.
    LqrIndependentRoad,
    /// A Kalman filter on the sensor observation feeding the optimum's gain (not privileged).
    Lqg,
    /// FOSMC with fixed switching gains whose equivalent control's damper weight per corner
    /// tracks the optimum `lqr`'s force (privileged: `lqr`'s information); the clipped-optimal
    /// schedule of gain mode's damper weights.
    FosmcLqrDamper,
    /// The same tracking `lqr_fault_aware` (privileged: also told the true faults).
    FosmcLqrFaultAwareDamper,
    /// `Lqg` with the reference fault detector and reconfiguration for the faults it finds (not
    /// privileged: the sensors and its commands).
    LqgFtc,
    /// FOSMC whose damper weights track `lqg_ftc`'s force (not privileged).
    FosmcLqgFtcDamper,
}

/// Names, in the order of [`ControllerKind`].
pub const CONTROLLER_NAMES: [&str; 14] = [
    "passive",
    "smc",
    "fosmc",
    "rbf_fosmc",
    "rbf_fosmc_ftc",
    "lqr",
    "lqr_preview",
    "lqr_fault_aware",
    "lqr_independent_road",
    "lqg",
    "fosmc_lqr_damper",
    "fosmc_lqr_fault_aware_damper",
    "lqg_ftc",
    "fosmc_lqg_ftc_damper",
];

/// Every kind, in the order of [`CONTROLLER_NAMES`].
pub const CONTROLLER_KINDS: [ControllerKind; 14] = [
    ControllerKind::Passive,
    ControllerKind::Smc,
    ControllerKind::Fosmc,
    ControllerKind::RbfFosmc,
    ControllerKind::RbfFosmcFtc,
    ControllerKind::Lqr,
    ControllerKind::LqrPreview,
    ControllerKind::LqrFaultAware,
    ControllerKind::LqrIndependentRoad,
    ControllerKind::Lqg,
    ControllerKind::FosmcLqrDamper,
    ControllerKind::FosmcLqrFaultAwareDamper,
    ControllerKind::LqgFtc,
    ControllerKind::FosmcLqgFtcDamper,
];

/// Preview of `lqr_preview` by default, s.
pub const DEFAULT_PREVIEW_S: f64 = 0.1;

impl ControllerKind {
    /// Parse a name of [`CONTROLLER_NAMES`].
    pub fn parse(name: &str) -> Result<Self> {
        match CONTROLLER_NAMES.iter().position(|n| *n == name) {
            Some(i) => Ok(CONTROLLER_KINDS[i]),
            None => Err(Error::invalid(
                "controller",
                name,
                format!("one of {} or a callable", CONTROLLER_NAMES.join(", ")),
            )),
        }
    }

    /// The name [`ControllerKind::parse`] takes.
    pub fn name(self) -> &'static str {
        CONTROLLER_NAMES[self as usize]
    }

    /// Whether this is one of the LQR yardsticks (designed on the env's reward, no sliding law).
    pub fn is_lqr(self) -> bool {
        matches!(
            self,
            ControllerKind::Lqr
                | ControllerKind::LqrPreview
                | ControllerKind::LqrFaultAware
                | ControllerKind::LqrIndependentRoad
                | ControllerKind::Lqg
                | ControllerKind::LqgFtc
        )
    }

    /// Whether the controller runs an LQR of the family designed on the env's reward (the
    /// yardsticks, and the damper scheduler that tracks `lqr`).
    pub fn uses_lqr(self) -> bool {
        self.is_lqr() || self.tracks_lqr()
    }

    /// Whether this is a damper-weight scheduler that tracks an LQR's force.
    pub fn tracks_lqr(self) -> bool {
        matches!(
            self,
            ControllerKind::FosmcLqrDamper
                | ControllerKind::FosmcLqrFaultAwareDamper
                | ControllerKind::FosmcLqgFtcDamper
        )
    }

    /// Whether the surface is fractional by default.
    fn default_alpha(self) -> f64 {
        match self {
            ControllerKind::Fosmc
            | ControllerKind::RbfFosmc
            | ControllerKind::RbfFosmcFtc
            | ControllerKind::FosmcLqrDamper
            | ControllerKind::FosmcLqrFaultAwareDamper
            | ControllerKind::FosmcLqgFtcDamper => 0.3,
            _ => 0.0,
        }
    }
}

/// Everything that defines a controller of the family.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ControllerConfig {
    /// Family member.
    pub kind: ControllerKind,
    /// Sliding-mode law.
    pub sliding: SlidingParams,
    /// RBF gain scheduler (used by `rbf_*`).
    pub rbf: RbfParams,
    /// Fault tolerance (used by `rbf_fosmc_ftc`).
    pub ftc: FtcParams,
    /// Cost weights and design speed (used by `lqr`).
    pub lqr: LqrParams,
    /// The fault detector (used by `lqg_ftc`).
    pub fdi: DiagnosisParams,
}

impl ControllerConfig {
    /// The documented defaults of `kind`.
    pub fn defaults(kind: ControllerKind) -> Self {
        let sliding = SlidingParams { alpha: kind.default_alpha(), ..SlidingParams::default() };
        ControllerConfig {
            kind,
            sliding,
            rbf: RbfParams::around(sliding.gain[0], sliding.boundary[0]),
            ftc: FtcParams::default(),
            lqr: LqrParams {
                preview_s: if kind == ControllerKind::LqrPreview { DEFAULT_PREVIEW_S } else { 0.0 },
                ..LqrParams::default()
            },
            fdi: DiagnosisParams::default(),
        }
    }

    /// Check every field; `smc` must keep α = 0.
    pub fn validate(&self) -> Result<()> {
        self.sliding.validate()?;
        self.rbf.validate()?;
        self.ftc.validate()?;
        self.lqr.validate()?;
        self.fdi.validate()?;
        if self.kind != ControllerKind::LqrPreview && self.lqr.preview_s != 0.0 {
            return Err(Error::range("lqr_preview_s", self.lqr.preview_s, "0 (a preview is lqr_preview's)"));
        }
        if self.kind == ControllerKind::Smc && self.sliding.alpha != 0.0 {
            return Err(Error::range("alpha", self.sliding.alpha, "0 for smc (use fosmc for α > 0)"));
        }
        if self.kind.tracks_lqr() && self.sliding.split != ForceSplit::Decoupled {
            return Err(Error::invalid(
                "split",
                "heave_only",
                format!("decoupled for {} (its damper weights act per corner)", self.kind.name()),
            ));
        }
        Ok(())
    }

    /// A controller with this configuration, called every `dt` seconds.
    pub fn build(&self, dt: f64) -> Result<Box<dyn Controller>> {
        self.validate()?;
        let law = || SlidingModeLaw::new(self.sliding, dt);
        let rbf = |i: usize| RbfGain::new(self.rbf, self.sliding.gain[i]);
        Ok(match self.kind {
            ControllerKind::Passive => Box::new(Passive),
            ControllerKind::Lqr => Box::new(Lqr::new(LqrKnows::Delay, self.lqr, dt)?),
            ControllerKind::LqrPreview => Box::new(Lqr::new(LqrKnows::Preview, self.lqr, dt)?),
            ControllerKind::LqrFaultAware => Box::new(Lqr::new(LqrKnows::Faults, self.lqr, dt)?),
            ControllerKind::LqrIndependentRoad => Box::new(LqrIndependentRoad::new(self.lqr, dt)?),
            ControllerKind::Lqg => Box::new(super::lqg::Lqg::new(self.lqr, dt)?),
            ControllerKind::LqgFtc => Box::new(LqgFtc::new(self.lqr, self.fdi, dt)?),
            ControllerKind::Smc | ControllerKind::Fosmc => Box::new(FixedGain { law: law()? }),
            ControllerKind::FosmcLqrDamper
            | ControllerKind::FosmcLqrFaultAwareDamper
            | ControllerKind::FosmcLqgFtcDamper => {
                let target: Box<dyn Controller> = match self.kind {
                    ControllerKind::FosmcLqrDamper => Box::new(Lqr::new(LqrKnows::Delay, self.lqr, dt)?),
                    ControllerKind::FosmcLqrFaultAwareDamper => {
                        Box::new(Lqr::new(LqrKnows::Faults, self.lqr, dt)?)
                    }
                    _ => Box::new(LqgFtc::new(self.lqr, self.fdi, dt)?.filtering_applied_commands()),
                };
                Box::new(DamperTracks { law: law()?, target, weights: [self.sliding.damper_cancel; 2] })
            }
            ControllerKind::RbfFosmc | ControllerKind::RbfFosmcFtc => Box::new(RbfScheduled {
                law: law()?,
                rbf: [rbf(0)?, rbf(1)?],
                ftc: match self.kind {
                    ControllerKind::RbfFosmcFtc => Some(EffectivenessEstimator::new(self.ftc, dt)?),
                    _ => None,
                },
            }),
        })
    }
}

/// No force at all.
struct Passive;

impl Controller for Passive {
    fn reset(&mut self) {}

    fn command(&mut self, _car: &Car) -> [f64; 2] {
        [0.0; 2]
    }
}

/// SMC or FOSMC with the configured switching gains.
struct FixedGain {
    law: SlidingModeLaw,
}

impl Controller for FixedGain {
    fn reset(&mut self) {
        self.law.reset();
    }

    fn sibling(&self) -> Option<Box<dyn Controller>> {
        Some(Box::new(FixedGain { law: self.law.fresh() }))
    }

    fn command(&mut self, car: &Car) -> [f64; 2] {
        let gains = self.law.params().gain;
        self.law.demand(car, gains)
    }

    fn prefetch(&self) {
        (0..SlidingModeLaw::PREFETCH_PIECES).for_each(|k| self.law.prefetch(k));
    }

    fn sliding(&self) -> [f64; 4] {
        self.law.last_sliding()
    }

    fn gains(&self) -> [f64; 2] {
        self.law.params().gain
    }

    fn schedule_gains(&mut self, _sliding: [f64; 4]) -> bool {
        // Constant gains.
        true
    }

    fn prefetch_schedule(&self) {}

    fn snapshot(&self) -> ControllerSnapshot<'_> {
        ControllerSnapshot::Sliding(self.law.snapshot())
    }

    fn restore(&mut self, s: ControllerSnapshot<'_>) -> Result<()> {
        match s {
            ControllerSnapshot::Sliding(law) => self.law.restore(law),
            other => Err(other.mismatch()),
        }
    }
}

/// FOSMC whose switching gains come from one RBF network per surface, optionally with fault
/// compensation.
struct RbfScheduled {
    law: SlidingModeLaw,
    rbf: [RbfGain; 2],
    ftc: Option<EffectivenessEstimator>,
}

impl RbfScheduled {
    /// One learning step of both networks on the sliding variables `s` of the previous period;
    /// the new gains `[K_heave, K_pitch]`.
    #[inline]
    fn learn(&mut self, s: [f64; 4]) -> [f64; 2] {
        let phi = self.law.params().boundary;
        [self.rbf[0].update(s[0], s[2], phi[0]), self.rbf[1].update(s[1], s[3], phi[1])]
    }
}

impl Controller for RbfScheduled {
    fn reset(&mut self) {
        self.law.reset();
        self.rbf.iter_mut().for_each(RbfGain::reset);
        if let Some(ftc) = &mut self.ftc {
            ftc.reset();
        }
    }

    fn sibling(&self) -> Option<Box<dyn Controller>> {
        Some(Box::new(RbfScheduled {
            law: self.law.fresh(),
            rbf: [self.rbf[0].fresh(), self.rbf[1].fresh()],
            ftc: self.ftc.as_ref().map(EffectivenessEstimator::fresh),
        }))
    }

    fn command(&mut self, car: &Car) -> [f64; 2] {
        // The gains learn from the sliding variables of the previous period, then act on this one.
        let gains = self.learn(self.law.last_sliding());
        let desired = self.law.demand(car, gains);
        match &mut self.ftc {
            Some(ftc) => ftc.compensate(car, desired),
            None => desired,
        }
    }

    fn sliding(&self) -> [f64; 4] {
        self.law.last_sliding()
    }

    fn gains(&self) -> [f64; 2] {
        [self.rbf[0].gain(), self.rbf[1].gain()]
    }

    fn schedule_gains(&mut self, sliding: [f64; 4]) -> bool {
        // The compensation needs the law's demand.
        if self.ftc.is_some() {
            return false;
        }
        self.learn(sliding);
        true
    }

    fn prefetch(&self) {
        crate::cache::prefetch_slice(std::slice::from_ref(self));
        (1..SlidingModeLaw::PREFETCH_PIECES).for_each(|k| self.law.prefetch(k));
    }

    fn prefetch_schedule(&self) {
        crate::cache::prefetch_slice(std::slice::from_ref(self));
    }

    fn snapshot(&self) -> ControllerSnapshot<'_> {
        ControllerSnapshot::Rbf {
            law: self.law.snapshot(),
            rbf: Box::new([self.rbf[0].snapshot(), self.rbf[1].snapshot()]),
            ftc: self.ftc.as_ref().map(|f| Box::new(f.snapshot())),
        }
    }

    fn restore(&mut self, s: ControllerSnapshot<'_>) -> Result<()> {
        let ControllerSnapshot::Rbf { law, rbf, ftc } = s else { return Err(s.mismatch()) };
        match (&mut self.ftc, ftc) {
            (Some(mine), Some(ftc)) => mine.restore(*ftc),
            (None, None) => {}
            _ => return Err(crate::snapshot::corrupt(
                "a fault-tolerance estimator that the controller does not have (or none where it has one)",
            )),
        }
        for (n, s) in self.rbf.iter_mut().zip(*rbf) {
            n.restore(s);
        }
        self.law.restore(law)
    }
}

/// FOSMC with the configured switching gains whose damper weight per corner is chosen every
/// period so that the law's force comes as close as it can to a target controller's (`lqr`,
/// `lqr_fault_aware` or `lqg_ftc`): the force is affine in the weight, `F(c) = F(0) − c · D` (D
/// the passive damper's force), so the best `c` is `(F(0) − u_target) / D` clipped to `[0, 1]`,
/// as a clipped-optimal semi-active damper tracks an active optimum. The weights do not enter the law's memory, so a gain-mode env driven by
/// these weights and gains applies exactly these forces.
struct DamperTracks {
    law: SlidingModeLaw,
    target: Box<dyn Controller>,
    weights: [f64; 2],
}

impl Controller for DamperTracks {
    fn reset(&mut self) {
        self.law.reset();
        self.target.reset();
        self.weights = [self.law.params().damper_cancel; 2];
    }

    fn command(&mut self, car: &Car) -> [f64; 2] {
        let gains = self.law.params().gain;
        let (free, damper) = self.law.demand_undamped(car, gains);
        let target = self.target.command(car);
        for i in 0..2 {
            let c = (free[i] - target[i]) / damper[i];
            // No damper force (at rest): the weight cannot move the force; keep the last one.
            if c.is_finite() {
                self.weights[i] = c.clamp(0.0, 1.0);
            }
        }
        [free[0] - self.weights[0] * damper[0], free[1] - self.weights[1] * damper[1]]
    }

    fn prefetch(&self) {
        (0..SlidingModeLaw::PREFETCH_PIECES).for_each(|k| self.law.prefetch(k));
    }

    fn sliding(&self) -> [f64; 4] {
        self.law.last_sliding()
    }

    fn gains(&self) -> [f64; 2] {
        self.law.params().gain
    }

    fn damper_weights(&self) -> Option<[f64; 2]> {
        Some(self.weights)
    }

    fn diagnosis(&self) -> Option<[ActuatorDiagnosis; 2]> {
        self.target.diagnosis()
    }

    fn snapshot(&self) -> ControllerSnapshot<'_> {
        ControllerSnapshot::DamperTracks {
            law: self.law.snapshot(),
            weights: self.weights,
            target: Box::new(self.target.snapshot()),
        }
    }

    fn restore(&mut self, s: ControllerSnapshot<'_>) -> Result<()> {
        let ControllerSnapshot::DamperTracks { law, weights, target } = s else { return Err(s.mismatch()) };
        if !weights.iter().all(|w| (0.0..=1.0).contains(w)) {
            return Err(crate::snapshot::corrupt("damper weights outside [0, 1]"));
        }
        self.target.restore(*target)?;
        self.weights = weights;
        self.law.restore(law)
    }
}
