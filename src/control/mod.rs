//! Controllers that run inside the simulator, one control period at a time.
//!
//! The learned agents of the Gymnasium environment's gain mode choose the switching gains of a
//! sliding-mode law each control period; the law itself turns them into actuator forces. Every
//! such law implements [`GainScheduledLaw`], so the integer-order [`smc::Smc`] used today can be
//! replaced by the fractional-order law without touching the environment.
use crate::car::Car;

pub mod family;
pub mod ftc;
pub mod rbf;
pub mod reference;
pub mod sliding;
pub mod smc;

pub use family::{Controller, ControllerConfig, ControllerKind, CONTROLLER_NAMES};

/// A sliding-mode law whose two switching gains are chosen from outside every control period.
pub trait GainScheduledLaw: Send + Sync {
    /// Forget all internal state (episode reset).
    fn reset(&mut self);

    /// Forces `[front, rear]` (N, before saturation) to command for the next control period of
    /// `dt` (s), with switching gains `gains = [k1, k2]` (k1 for the heave surface in m/s², k2 for
    /// the pitch surface in rad/s²), given the car at the start of the period.
    fn force(&mut self, car: &Car, gains: [f64; 2], dt: f64) -> [f64; 2];

    /// The sliding variables `[s1, s2, ṡ1, ṡ2]` at the car's current state: s1 in m/s and ṡ1 in
    /// m/s² (heave), s2 in rad/s and ṡ2 in rad/s² (pitch).
    fn sliding(&self, car: &Car) -> [f64; 4];
}
