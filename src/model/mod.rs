//! The car model: parameters, the nonlinear plant and its RK4 step, actuators, roads, actuator
//! faults, one simulated car, and the linearised model.

pub mod actuator;
pub mod car;
pub mod fault;
pub mod linear;
pub mod params;
pub mod plant;
pub mod road;
