//! halfcar: a nonlinear half car (body heave and pitch, two unsprung masses, cubic springs,
//! quadratic dampers, tires) on random ISO 8608 roads, with actuator faults.
//!
//! The numerical core has no Python in it; the bindings live in [`python`] behind the
//! `python` feature.
#![warn(missing_docs)]
// Numeric kernels index several parallel fixed-size arrays by the same axle/node index.
#![allow(clippy::needless_range_loop)]

pub mod actuator;
pub mod batch;
pub mod car;
pub mod control;
pub mod env;
pub mod error;
pub mod fault;
pub mod fault_sampler;
pub mod fractional;
pub mod iso2631;
pub mod linear;
pub mod memory;
pub mod metrics;
pub mod params;
pub mod plant;
pub mod policy;
pub mod randomisation;
pub mod road;
pub mod sim;
pub mod snapshot;

#[cfg(feature = "python")]
pub mod python;

pub use error::{Error, Result};
