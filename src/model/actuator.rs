//! The actuator between command and force: saturation, optional first-order lag and slew limit.
use crate::model::params::Params;

/// Force (N) each healthy actuator currently delivers.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Actuator {
    force: [f64; 2],
}

impl Actuator {
    /// Back to zero force.
    pub fn reset(&mut self) {
        self.force = [0.0; 2];
    }

    /// Forces `[front, rear]` (N) delivered at the moment.
    pub fn force(&self) -> [f64; 2] {
        self.force
    }

    /// An actuator delivering `force` (N) at the moment (snapshots).
    pub fn with_force(force: [f64; 2]) -> Self {
        Actuator { force }
    }

    /// Take commands `cmd` (N) for one plant step of `dt` (s): clip to `±force_limit`, then follow
    /// the first-order lag `τ ḟ = u − f` exactly over the step (ideal when `τ = 0`), limited in
    /// slew to `actuator_rate_limit`. Returns the delivered forces.
    #[inline(always)]
    pub fn step(&mut self, p: &Params, cmd: [f64; 2], dt: f64) -> [f64; 2] {
        let max_change = p.actuator_rate_limit * dt;
        let blend = if p.actuator_tau > 0.0 { 1.0 - (-dt / p.actuator_tau).exp() } else { 1.0 };
        for (f, u) in self.force.iter_mut().zip(cmd) {
            let target = clip(u, p.force_limit);
            let change = clip(blend * (target - *f), max_change);
            *f += change;
        }
        self.force
    }
}

/// `x` clipped to `±limit` (`limit ≥ 0`, validated with the parameters): `f64::clamp` without
/// its check of the bounds, which it would make at every plant step; NaN stays NaN as there.
#[inline(always)]
pub fn clip(x: f64, limit: f64) -> f64 {
    let mut v = x;
    if v < -limit {
        v = -limit;
    }
    if v > limit {
        v = limit;
    }
    v
}
