//! Actuator faults (paper eqs. 14-17 and the kinds it names but leaves out), per actuator, each
//! with an onset time. A fault maps the force the healthy actuator would deliver to the force
//! that reaches the car.
use crate::error::{finite, in_open_closed, in_range, non_negative, positive, Result};
use serde::{Deserialize, Serialize};

/// What goes wrong with one actuator once the fault is active.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum FaultKind {
    /// Healthy: delivers what it is asked.
    None,
    /// Partial loss of effectiveness `uf = δ u` (eq. 14), `δ ∈ [0, 1]`.
    Gain {
        /// Effectiveness `δ`.
        effectiveness: f64,
    },
    /// Constant extra force `uf = u + bias` (constant deviation).
    Bias {
        /// The extra force, N.
        force_n: f64,
    },
    /// Seized: the force stays at what the actuator delivered at the onset instant (just before
    /// it, its lag included), whatever is commanded from then on.
    Stuck,
    /// Dead actuator: `δ = 0`.
    Dead,
    /// On/off fault: during the first `duty` fraction of each `period_s` after onset the
    /// actuator has effectiveness `effectiveness`, healthy for the rest of the period.
    Intermittent {
        /// Period, s.
        period_s: f64,
        /// Fraction of each period during which the fault acts, in (0, 1].
        duty: f64,
        /// Effectiveness while the fault acts, in [0, 1].
        effectiveness: f64,
    },
    /// Slowly drifting gain (wear, a leaking valve): the effectiveness falls linearly from 1 at
    /// onset, `δ(t) = max(floor, 1 − rate_per_s · (t − onset))`, and stays at `floor`.
    Drift {
        /// Loss of effectiveness per second after onset, 1/s (>= 0).
        rate_per_s: f64,
        /// Final effectiveness, in [0, 1].
        floor: f64,
    },
}

/// One actuator's fault: a kind and when it starts.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ActuatorFault {
    /// The fault kind.
    pub kind: FaultKind,
    /// Onset time, s from the start of the episode.
    pub onset_s: f64,
}

impl Default for ActuatorFault {
    fn default() -> Self {
        ActuatorFault { kind: FaultKind::None, onset_s: 0.0 }
    }
}

impl ActuatorFault {
    /// Check the fields; `axle` ("front"/"rear") prefixes the field names in errors.
    pub fn validate(&self, axle: &str) -> Result<()> {
        non_negative(&format!("{axle}.onset"), self.onset_s)?;
        match self.kind {
            FaultKind::None | FaultKind::Stuck | FaultKind::Dead => {}
            FaultKind::Gain { effectiveness } => {
                in_range(&format!("{axle}.effectiveness"), effectiveness, 0.0, 1.0)?;
            }
            FaultKind::Bias { force_n } => {
                finite(&format!("{axle}.bias_n"), force_n)?;
            }
            FaultKind::Intermittent { period_s, duty, effectiveness } => {
                positive(&format!("{axle}.period"), period_s)?;
                in_open_closed(&format!("{axle}.duty"), duty, 1.0)?;
                in_range(&format!("{axle}.effectiveness"), effectiveness, 0.0, 1.0)?;
            }
            FaultKind::Drift { rate_per_s, floor } => {
                non_negative(&format!("{axle}.rate_per_s"), rate_per_s)?;
                in_range(&format!("{axle}.floor"), floor, 0.0, 1.0)?;
            }
        }
        Ok(())
    }

    /// Whether the fault acts at time `t` (s).
    #[inline]
    pub fn is_active(&self, t: f64) -> bool {
        if self.kind == FaultKind::None || t < self.onset_s {
            return false;
        }
        match self.kind {
            FaultKind::Intermittent { period_s, duty, .. } => {
                // The tolerance keeps t = onset + k·period (up to rounding) at phase 0.
                let phase = ((t - self.onset_s) / period_s + 1e-9).fract();
                phase < duty
            }
            _ => true,
        }
    }

    /// Multiplicative effectiveness at time `t` (1 healthy, 0 no response to the command).
    #[inline]
    pub fn effectiveness(&self, t: f64) -> f64 {
        if !self.is_active(t) {
            return 1.0;
        }
        match self.kind {
            FaultKind::None | FaultKind::Bias { .. } => 1.0,
            FaultKind::Gain { effectiveness } | FaultKind::Intermittent { effectiveness, .. } => {
                effectiveness
            }
            FaultKind::Stuck | FaultKind::Dead => 0.0,
            FaultKind::Drift { rate_per_s, floor } => (1.0 - rate_per_s * (t - self.onset_s)).max(floor),
        }
    }
}

/// The faults of both actuators.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Fault {
    /// Front actuator.
    pub front: ActuatorFault,
    /// Rear actuator.
    pub rear: ActuatorFault,
}

impl Fault {
    /// Check both actuators.
    pub fn validate(&self) -> Result<()> {
        self.front.validate("front")?;
        self.rear.validate("rear")
    }

    /// The actuator faults as `[front, rear]`.
    pub fn actuators(&self) -> [ActuatorFault; 2] {
        [self.front, self.rear]
    }
}

/// Runtime state of one actuator's fault: what a stuck actuator froze at.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FaultState {
    frozen: Option<f64>,
}

impl FaultState {
    /// Forget the frozen force (episode reset).
    pub fn reset(&mut self) {
        self.frozen = None;
    }

    /// The force (N) a stuck actuator froze at, if it has.
    pub fn frozen(&self) -> Option<f64> {
        self.frozen
    }

    /// A state whose stuck actuator froze at `frozen` (N) (snapshots).
    pub fn with_frozen(frozen: Option<f64>) -> Self {
        FaultState { frozen }
    }

    /// The force that reaches the car in the plant step starting at time `t` (s) when the healthy
    /// actuator delivers `force` (N) in it and delivered `before` (N) at the step's start; the
    /// result is clipped to `±limit` (N), the actuator's physical range. A stuck actuator
    /// freezes at `before` of its first faulty step: the force of the onset instant, which no
    /// command issued at or after the onset has moved.
    #[inline]
    pub fn apply(&mut self, fault: &ActuatorFault, t: f64, force: f64, before: f64, limit: f64) -> f64 {
        if !fault.is_active(t) {
            return force;
        }
        let out = match fault.kind {
            FaultKind::None => force,
            FaultKind::Gain { .. }
            | FaultKind::Dead
            | FaultKind::Intermittent { .. }
            | FaultKind::Drift { .. } => fault.effectiveness(t) * force,
            FaultKind::Bias { force_n } => force + force_n,
            FaultKind::Stuck => *self.frozen.get_or_insert(before),
        };
        super::actuator::clip(out, limit)
    }
}
