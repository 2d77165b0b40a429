//! halfcar: a nonlinear half car (body heave and pitch, two unsprung masses, cubic springs,
//! quadratic dampers, tires) on random ISO 8608 roads, with actuator faults.
//!
//! * [`model`]: the car (parameters, plant, actuators, roads, faults, linearisation);
//! * [`metrics`]: the RMS indicators and the ISO 2631 Wk filter;
//! * [`control`]: the reference controllers (sliding-mode family, RBF scheduling, FTC, LQR);
//! * [`diagnosis`]: the reference actuator fault detector (from the sensors);
//! * [`fractional`]: Grünwald–Letnikov and Oustaloup operators;
//! * [`sim`]: one car, one run; [`rl`]: the RL episode, the batch of cars, samplers, policies;
//! * [`snapshot`]: the byte format of saved states; [`memory`]: bounded allocations;
//!   [`cache`]: prefetch hints for batches.
//!
//! The numerical core has no Python in it; the bindings live in `python` behind the
//! `python` feature.
#![warn(missing_docs)]
// Numeric kernels index several parallel fixed-size arrays by the same axle/node index.
#![allow(clippy::needless_range_loop)]

pub mod cache;
pub mod control;
pub mod diagnosis;
pub mod error;
pub mod fractional;
pub mod memory;
pub mod metrics;
pub mod model;
pub mod rl;
pub mod sim;
pub mod snapshot;

#[cfg(feature = "python")]
pub mod python;

pub use error::{Error, Result};
