//! The cost both the optimal controllers and the env's reward are defined by: the weights of its
//! quadratic terms (body heave and pitch accelerations, suspension deflections, dynamic tire loads,
//! control effort) and of the termination penalty. `control` designs for them, `rl` rewards their
//! negative; neither owns them.
use crate::error::{non_negative, Error, Result};
use serde::{Deserialize, Serialize};

/// Weights of the reward terms (all `>= 0`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RewardWeights {
    /// Body heave acceleration.
    pub body_acc: f64,
    /// Pitch acceleration.
    pub pitch_acc: f64,
    /// Suspension deflections.
    pub deflection: f64,
    /// Dynamic tire loads.
    pub tire_load: f64,
    /// Control effort.
    pub effort: f64,
    /// Per remaining step on termination.
    pub termination: f64,
}

impl Default for RewardWeights {
    fn default() -> Self {
        RewardWeights {
            body_acc: 1.0,
            pitch_acc: 0.5,
            deflection: 1.0,
            tire_load: 0.5,
            effort: 0.01,
            termination: 5.0,
        }
    }
}

/// Names of the reward weights, as `set` spells them.
pub const REWARD_WEIGHT_NAMES: [&str; 6] =
    ["body_acc", "pitch_acc", "deflection", "tire_load", "effort", "termination"];

impl RewardWeights {
    /// Set the weight `name` to `value` (finite, `>= 0`).
    pub fn set(&mut self, name: &str, value: f64) -> Result<()> {
        let field = format!("reward_weights[{name:?}]");
        let v = non_negative(&field, value)?;
        let slot = match name {
            "body_acc" => &mut self.body_acc,
            "pitch_acc" => &mut self.pitch_acc,
            "deflection" => &mut self.deflection,
            "tire_load" => &mut self.tire_load,
            "effort" => &mut self.effort,
            "termination" => &mut self.termination,
            other => {
                return Err(Error::invalid("reward_weights", other, REWARD_WEIGHT_NAMES.join(", ")));
            }
        };
        *slot = v;
        Ok(())
    }
}
