//! Controllers that run inside the simulator, one control period at a time.
//!
//! The learned agents of the Gymnasium environment's gain mode choose the switching gains of a
//! sliding-mode law each control period; the law itself ([`sliding::SlidingModeLaw`], the
//! FOSMC law) turns them into actuator forces. Such laws implement [`GainScheduledLaw`].
use crate::car::Car;

pub mod family;
pub mod ftc;
pub mod rbf;
pub mod reference;
pub mod sliding;

pub use family::{Controller, ControllerConfig, ControllerKind, CONTROLLER_NAMES};

/// A sliding-mode law whose two switching gains are chosen from outside every control period.
pub trait GainScheduledLaw: Send + Sync {
    /// Forget all internal state (episode reset).
    fn reset(&mut self);

    /// Forces `[front, rear]` (N, before saturation) to command for the next control period of
    /// `dt` (s), with switching gains `gains = [k1, k2]` (heave and pitch surface, in units of
    /// `Ṡ`), given the car at the start of the period.
    fn force(&mut self, car: &Car, gains: [f64; 2], dt: f64) -> [f64; 2];

    /// The sliding variables `[s1, s2, ṡ1, ṡ2]` of the last command: s1 in m/s^(1+α) and ṡ1 in
    /// m/s^(2+α) (heave), s2 in rad/s^(1+α) and ṡ2 in rad/s^(2+α) (pitch).
    fn sliding(&self, car: &Car) -> [f64; 4];
}
