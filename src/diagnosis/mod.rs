//! Actuator fault diagnosis from the sensors: the reference detector of the fault-diagnosis task
//! and of the fault-tolerant controller `lqg_ftc`.
//!
//! Each control period the detector
//! 1. **reconstructs the delivered forces** ([`force_from_sensors`]): the body's heave and pitch
//!    equations of motion with the measured accelerations give the total corner forces, and the
//!    measured deflections and their rates give the passive spring and damper forces (the car's
//!    nonlinear laws); the actuator forces are the difference (a virtual load cell);
//! 2. runs the **healthy actuator** (saturation, lag, slew limit: the car's actuator model) on the
//!    commands issued, which gives the force a healthy actuator would deliver, `h`;
//! 3. **estimates** each actuator's effectiveness `δ` and force offset `b` in
//!    `f = δ h + b` with a Kalman filter (random walks; the command is known, so the
//!    measurement row `[h, 1]` is time-varying and the filter is linear);
//! 4. **detects** with a two-sided CUSUM on the whitened residual of the healthy hypothesis,
//!    `(f − h) / σ` (`σ` = [`DiagnosisParams::force_noise_n`]): alarm when either sum passes
//!    [`DiagnosisParams::cusum_threshold`]; an alarm latches for the episode (the modelled faults
//!    do not heal) and re-opens the filter's covariance so that it re-learns at once;
//! 5. **classifies** an alarmed actuator from its estimates: dead (`δ ≈ 0`, `|b| < σ`), stuck
//!    (`δ ≈ 0`, `b` the frozen force), bias (`δ ≈ 1`, `b ≠ 0`), intermittent (`δ` recovering
//!    by more than [`RECOVERY`] after the alarm; from then on `δ`'s random walk is
//!    [`INTERMITTENT_WALK`], so that the estimate follows the switching), drift (`δ` still
//!    falling after the estimate settled), else loss of effectiveness (`gain`).
//!
//! It reads only what the sensor observation holds (accelerations, deflections and their rates)
//! and the commands issued, besides the car's nominal parameters; it is told nothing of the
//! faults. Per period: two 2 × 2 filter updates, no allocation.
use crate::error::{positive, Result};
use crate::model::actuator::Actuator;
use crate::model::car::Car;
use crate::model::params::Params;
use crate::model::plant;
use serde::{Deserialize, Serialize};

/// Kind codes of a diagnosis, as the env's `fault_kind` info (`FAULT_KIND_NAMES`).
pub mod kind {
    /// No fault found.
    pub const NONE: u8 = 0;
    /// Loss of effectiveness.
    pub const GAIN: u8 = 1;
    /// Constant extra force.
    pub const BIAS: u8 = 2;
    /// Seized at a force.
    pub const STUCK: u8 = 3;
    /// No force.
    pub const DEAD: u8 = 4;
    /// On/off.
    pub const INTERMITTENT: u8 = 5;
    /// Effectiveness falling with time.
    pub const DRIFT: u8 = 6;
}

/// Tuning of the detector (defaults documented per field).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DiagnosisParams {
    /// Standard deviation assumed for the reconstructed force, N (default 5): the whitening of
    /// the residual and the filter's measurement noise. The env's sensors are exact, so the
    /// reconstruction errs on a healthy car only by rounding (docs/results.md gives the
    /// measured largest error); raise it for noisy sensors.
    pub force_noise_n: f64,
    /// CUSUM drift `ν`, in units of `σ` (default 2.5: tuned to shifts of `5σ` = 25 N).
    pub cusum_drift: f64,
    /// CUSUM alarm threshold, in units of `σ` (default 10).
    pub cusum_threshold: f64,
    /// Random-walk standard deviation of `δ` per control period (default 0.002: a drift of
    /// 0.2 /s at 10 ms; a step change is the alarm's, which re-opens the covariance).
    pub effectiveness_walk: f64,
    /// Random-walk standard deviation of `b` per control period, N (default 1).
    pub offset_walk_n: f64,
}

impl Default for DiagnosisParams {
    fn default() -> Self {
        DiagnosisParams {
            force_noise_n: 5.0,
            cusum_drift: 2.5,
            cusum_threshold: 10.0,
            effectiveness_walk: 0.002,
            offset_walk_n: 1.0,
        }
    }
}

impl DiagnosisParams {
    /// Check every field (all > 0).
    pub fn validate(&self) -> Result<()> {
        positive("fdi_force_noise_n", self.force_noise_n)?;
        positive("fdi_cusum_drift", self.cusum_drift)?;
        positive("fdi_cusum_threshold", self.cusum_threshold)?;
        positive("fdi_effectiveness_walk", self.effectiveness_walk)?;
        positive("fdi_offset_walk_n", self.offset_walk_n)?;
        Ok(())
    }
}

/// Prior standard deviations the filter re-opens to at an alarm: effectiveness, offset (N).
const ALARM_PRIOR: [f64; 2] = [0.5, 1000.0];
/// `δ` below which an actuator counts as delivering nothing of its command.
pub const NO_RESPONSE: f64 = 0.15;
/// `δ` above which an actuator counts as fully responsive.
const FULL_RESPONSE: f64 = 0.85;
/// How long after the alarm the estimates count as settled, s: the reference `δ` of the drift
/// test is taken then.
const SETTLE_S: f64 = 0.3;
/// `δ` falling this far below its settled value marks a drift.
const DRIFT_DROP: f64 = 0.03;
/// `δ` rising this far above its lowest value since the alarm marks an intermittent fault.
pub const RECOVERY: f64 = 0.3;
/// Random-walk standard deviation of `δ` per control period once a fault reads as
/// intermittent: the estimate then follows each on/off switch within a period or two.
pub const INTERMITTENT_WALK: f64 = 0.3;

/// What the detector says of one actuator now.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ActuatorDiagnosis {
    /// Whether a fault has been detected (latched).
    pub alarm: bool,
    /// Kind code ([`kind`]; [`kind::NONE`] without an alarm).
    pub kind: u8,
    /// Estimated effectiveness `δ`.
    pub effectiveness: f64,
    /// Estimated force offset `b`, N (a bias, or a stuck actuator's force).
    pub offset_n: f64,
}

impl Default for ActuatorDiagnosis {
    fn default() -> Self {
        ActuatorDiagnosis { alarm: false, kind: kind::NONE, effectiveness: 1.0, offset_n: 0.0 }
    }
}

/// The actuator forces `[front, rear]` (N) that the sensors of `car` imply at the end of its
/// last plant step: the body's equations of motion with the measured heave and pitch
/// accelerations, less the passive suspension forces of the measured deflections and rates.
pub fn force_from_sensors(car: &Car) -> [f64; 2] {
    let p = car.params();
    let o = &car.last().outputs;
    let total = plant::corner_forces(p, p.body_mass * o.body_acc, p.pitch_inertia * o.pitch_acc);
    let passive = plant::passive_force(p, o.deflection, o.deflection_rate);
    [total[0] - passive[0], total[1] - passive[1]]
}

/// One actuator's estimator and test.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
struct Channel {
    /// Estimates `[δ, b]` and their covariance.
    theta: [f64; 2],
    cov: [[f64; 2]; 2],
    /// CUSUM sums (upward, downward), in units of `σ`.
    cusum: [f64; 2],
    /// Time of the alarm, s (`None`: no alarm).
    alarm_s: Option<f64>,
    /// `δ` once settled after the alarm, and its lowest value since the alarm.
    settled: Option<f64>,
    lowest: f64,
    /// Whether `δ` was seen falling after it settled (a drift), or recovering (intermittent).
    drifting: bool,
    recovering: bool,
}

impl Channel {
    fn healthy(p: &DiagnosisParams) -> Self {
        Channel {
            theta: [1.0, 0.0],
            cov: [[p.effectiveness_walk.powi(2), 0.0], [0.0, p.offset_walk_n.powi(2)]],
            cusum: [0.0; 2],
            alarm_s: None,
            settled: None,
            lowest: 1.0,
            drifting: false,
            recovering: false,
        }
    }

    /// One period: healthy force `h`, reconstructed force `f` (N), at time `t` (s).
    fn update(&mut self, p: &DiagnosisParams, h: f64, f: f64, t: f64) {
        let sigma = p.force_noise_n;
        let z = (f - h) / sigma;
        if z.is_finite() && self.alarm_s.is_none() {
            self.cusum[0] = (self.cusum[0] + z - p.cusum_drift).max(0.0);
            self.cusum[1] = (self.cusum[1] - z - p.cusum_drift).max(0.0);
            if self.cusum[0].max(self.cusum[1]) > p.cusum_threshold {
                self.alarm_s = Some(t);
                self.cov = [[ALARM_PRIOR[0].powi(2), 0.0], [0.0, ALARM_PRIOR[1].powi(2)]];
            }
        }
        // Predict (random walks), then update with y = [h, 1] θ + v.
        let walk = if self.recovering { INTERMITTENT_WALK } else { p.effectiveness_walk };
        self.cov[0][0] += walk.powi(2);
        self.cov[1][1] += p.offset_walk_n.powi(2);
        let row = [h, 1.0];
        let ph = [self.cov[0][0] * row[0] + self.cov[0][1], self.cov[1][0] * row[0] + self.cov[1][1]];
        let s = row[0] * ph[0] + ph[1] + sigma * sigma;
        let innovation = f - (self.theta[0] * h + self.theta[1]);
        if !(s.is_finite() && s > 0.0 && innovation.is_finite()) {
            return;
        }
        let gain = [ph[0] / s, ph[1] / s];
        self.theta[0] += gain[0] * innovation;
        self.theta[1] += gain[1] * innovation;
        // P ← P − g (P hᵀ)ᵀ, kept symmetric and its variances non-negative.
        let mut cov = self.cov;
        for i in 0..2 {
            for j in 0..2 {
                cov[i][j] -= gain[i] * ph[j];
            }
        }
        let off = 0.5 * (cov[0][1] + cov[1][0]);
        self.cov = [[cov[0][0].max(0.0), off], [off, cov[1][1].max(0.0)]];
        self.track_effectiveness(t);
    }

    /// The drift and intermittence tests on `δ` after the alarm (at time `t`, s).
    fn track_effectiveness(&mut self, t: f64) {
        let Some(at) = self.alarm_s else { return };
        let delta = self.theta[0];
        self.lowest = self.lowest.min(delta);
        if delta - self.lowest > RECOVERY {
            self.recovering = true;
        }
        match self.settled {
            None if t - at >= SETTLE_S => self.settled = Some(delta),
            Some(reference) if reference - delta > DRIFT_DROP => self.drifting = true,
            _ => {}
        }
    }

    /// The diagnosis now; an offset above `significant_n` (N) makes a non-responsive actuator
    /// stuck rather than dead, and a responsive one biased.
    fn diagnosis(&self, significant_n: f64) -> ActuatorDiagnosis {
        let [delta, offset] = self.theta;
        let Some(_) = self.alarm_s else {
            return ActuatorDiagnosis {
                alarm: false,
                kind: kind::NONE,
                effectiveness: delta,
                offset_n: offset,
            };
        };
        let kind = if self.recovering {
            kind::INTERMITTENT
        } else if delta < NO_RESPONSE {
            if offset.abs() < significant_n {
                kind::DEAD
            } else {
                kind::STUCK
            }
        } else if self.drifting {
            kind::DRIFT
        } else if delta > FULL_RESPONSE && offset.abs() >= significant_n {
            kind::BIAS
        } else {
            kind::GAIN
        };
        ActuatorDiagnosis { alarm: true, kind, effectiveness: delta, offset_n: offset }
    }
}

/// What a snapshot stores of a [`FaultDetector`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DetectorSnapshot {
    started: bool,
    actuator_force: [f64; 2],
    channels: [Channel; 2],
}

/// The reference detector (see the module docs). One per car.
#[derive(Debug, Clone)]
pub struct FaultDetector {
    params: DiagnosisParams,
    /// The healthy actuator model, driven by the commands issued.
    actuator: Actuator,
    channels: [Channel; 2],
    started: bool,
}

impl FaultDetector {
    /// A detector tuned by `params` (validated).
    pub fn new(params: DiagnosisParams) -> Result<Self> {
        params.validate()?;
        Ok(FaultDetector {
            params,
            actuator: Actuator::default(),
            channels: [Channel::healthy(&params); 2],
            started: false,
        })
    }

    /// Forget the episode.
    pub fn reset(&mut self) {
        self.started = false;
    }

    fn restart(&mut self) {
        self.actuator.reset();
        self.channels = [Channel::healthy(&self.params); 2];
        self.started = true;
    }

    /// Take in the control period that `car` just drove (its commands were `car.last().command`,
    /// held over `steps` plant steps of `dt` s) and the sensors at its end. At an episode's
    /// first call (the car at rest, nothing driven yet) only the memory is set.
    ///
    /// Returns the healthy actuator's forces over the period: their mean and their value at the
    /// last plant step (N).
    pub fn update(&mut self, car: &Car, steps: usize) -> ([f64; 2], [f64; 2]) {
        if !self.started || car.time() == 0.0 {
            self.restart();
            return ([0.0; 2], [0.0; 2]);
        }
        let p: &Params = car.params();
        let command = car.last().command;
        let mut mean = [0.0; 2];
        let mut end = self.actuator.force();
        for _ in 0..steps {
            end = self.actuator.step(p, command, car.dt());
            mean[0] += end[0];
            mean[1] += end[1];
        }
        let k = steps.max(1) as f64;
        mean = [mean[0] / k, mean[1] / k];
        let measured = force_from_sensors(car);
        let t = car.time();
        for i in 0..2 {
            self.channels[i].update(&self.params, end[i], measured[i], t);
        }
        (mean, end)
    }

    /// The diagnosis of `[front, rear]` now.
    pub fn diagnosis(&self) -> [ActuatorDiagnosis; 2] {
        // A force offset below the reconstruction's assumed noise cannot be told from none.
        let significant = self.params.force_noise_n;
        [self.channels[0].diagnosis(significant), self.channels[1].diagnosis(significant)]
    }

    /// The memory, for a snapshot.
    pub fn snapshot(&self) -> DetectorSnapshot {
        DetectorSnapshot {
            started: self.started,
            actuator_force: self.actuator.force(),
            channels: self.channels,
        }
    }

    /// Take back a [`FaultDetector::snapshot`].
    pub fn restore(&mut self, s: DetectorSnapshot) -> Result<()> {
        let finite =
            |c: &Channel| c.theta.iter().chain(c.cov.iter().flatten()).chain(&c.cusum).all(|v| v.is_finite());
        if !s.channels.iter().all(finite) || !s.actuator_force.iter().all(|v| v.is_finite()) {
            return Err(crate::snapshot::corrupt("a fault detector state that is not finite"));
        }
        self.started = s.started;
        self.actuator = Actuator::with_force(s.actuator_force);
        self.channels = s.channels;
        Ok(())
    }
}
