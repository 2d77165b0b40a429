//! A feasible reference for the sliding surfaces (paper-notes C1): an ideal skyhook body.
//!
//! The paper asks the body to hold zero absolute heave, which the road makes infeasible (it
//! wanders by decimetres). Instead each body coordinate follows a virtual body that rides on
//! the *measured* wheels through a spring and a skyhook damper:
//!
//! `r̈ = ω² (w − r) − 2 ζ ω ṙ`,
//!
//! with `w` the wheels' heave `(b zu1 + a zu2)/(a+b)` (m) or pitch `(zu2 − zu1)/(a+b)` (rad).
//! At low frequency `r` follows the road (so the travel stays bounded), above `ω` it is as calm
//! as a body hung from the sky.
use crate::model::car::Car;
use crate::model::plant::{WHEEL_FRONT, WHEEL_REAR};

/// Skyhook reference for `[heave, pitch]`.
#[derive(Debug, Clone, PartialEq)]
pub struct SkyhookReference {
    omega: [f64; 2],
    damping: f64,
    /// Reference positions `[m, rad]` and rates `[m/s, rad/s]`.
    r: [f64; 2],
    v: [f64; 2],
}

/// The reference at one instant: position, rate and acceleration for `[heave, pitch]`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ReferenceSample {
    /// `[m, rad]`.
    pub position: [f64; 2],
    /// `[m/s, rad/s]`.
    pub rate: [f64; 2],
    /// `[m/s², rad/s²]`.
    pub acceleration: [f64; 2],
}

impl SkyhookReference {
    /// Natural frequencies `hz = [heave, pitch]` (Hz) and damping ratio `damping`.
    pub fn new(hz: [f64; 2], damping: f64) -> Self {
        let two_pi = 2.0 * std::f64::consts::PI;
        SkyhookReference { omega: hz.map(|f| two_pi * f), damping, r: [0.0; 2], v: [0.0; 2] }
    }

    /// Positions and rates `[r_heave, r_pitch, v_heave, v_pitch]` (snapshots).
    pub fn memory(&self) -> [f64; 4] {
        [self.r[0], self.r[1], self.v[0], self.v[1]]
    }

    /// Set what [`SkyhookReference::memory`] gives.
    pub fn set_memory(&mut self, m: [f64; 4]) {
        self.r = [m[0], m[1]];
        self.v = [m[2], m[3]];
    }

    /// Start at rest on the car's wheels.
    pub fn reset(&mut self, car: &Car) {
        self.r = wheels(car);
        self.v = [0.0; 2];
    }

    /// The reference now, then advance it by `dt` (s) (semi-implicit Euler).
    #[inline]
    pub fn sample_and_advance(&mut self, car: &Car, dt: f64) -> ReferenceSample {
        let w = wheels(car);
        let acceleration: [f64; 2] = std::array::from_fn(|i| {
            self.omega[i] * self.omega[i] * (w[i] - self.r[i])
                - 2.0 * self.damping * self.omega[i] * self.v[i]
        });
        let now = ReferenceSample { position: self.r, rate: self.v, acceleration };
        for i in 0..2 {
            self.v[i] += dt * acceleration[i];
            self.r[i] += dt * self.v[i];
        }
        now
    }
}

/// The wheels' heave (m) and pitch (rad), the reference's input.
#[inline]
fn wheels(car: &Car) -> [f64; 2] {
    let (x, p) = (car.state(), car.params());
    let l = p.a + p.b;
    [(p.b * x[WHEEL_FRONT] + p.a * x[WHEEL_REAR]) / l, (x[WHEEL_REAR] - x[WHEEL_FRONT]) / l]
}
