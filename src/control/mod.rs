//! Controllers that run inside the simulator, one control period at a time: the reference
//! family behind [`Controller`] (with the privileged [`lqr`] yardstick), and the (FO)SMC law [`sliding::SlidingModeLaw`] whose switching
//! gains the Gymnasium environment's gain mode hands to a learned agent.

pub mod family;
pub mod ftc;
pub mod lqg;
pub mod lqg_ftc;
pub mod lqr;
pub mod rbf;
pub mod reference;
pub mod sliding;

pub use family::{
    Controller, ControllerConfig, ControllerKind, ControllerSnapshot, CONTROLLER_KINDS, CONTROLLER_NAMES,
};
