//! Fault tolerance made explicit (paper-notes C6): an online estimate of each actuator's
//! effectiveness δ and bias β, and the command rescaled so that the force that reaches the car is
//! the force the law asked for.
//!
//! The delivered corner forces are observable from the body's accelerometers and the
//! suspension's deflection sensors: `u_delivered = G⁻¹ M_s [z̈s, φ̈] − F_passive`. Each actuator's
//! `u_delivered = δ u + β` is fitted by recursive least squares with exponential forgetting on the
//! (saturated) commands that produced it; the next command is `(u_desired − β̂)/δ̂`.
use crate::error::{in_range, positive, Result};
use crate::model::car::Car;
use crate::model::plant;
use serde::{Deserialize, Serialize};

/// Tuning of an [`EffectivenessEstimator`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FtcParams {
    /// Forgetting time constant of the least squares, s.
    pub memory_s: f64,
    /// Smallest effectiveness the command is rescaled by, `(0, 1]`.
    pub min_effectiveness: f64,
    /// Commands smaller than this (N) carry too little information and are not learnt from.
    pub excitation_n: f64,
}

impl Default for FtcParams {
    fn default() -> Self {
        FtcParams { memory_s: 0.5, min_effectiveness: 0.2, excitation_n: 20.0 }
    }
}

impl FtcParams {
    /// Check every field.
    pub fn validate(&self) -> Result<()> {
        positive("ftc_memory_s", self.memory_s)?;
        in_range("ftc_min_effectiveness", self.min_effectiveness, 1e-3, 1.0)?;
        in_range("ftc_excitation_n", self.excitation_n, 0.0, f64::MAX)?;
        Ok(())
    }
}

/// Per-actuator recursive least squares on `y = δ u + β` in units of the force limit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
struct Rls {
    theta: [f64; 2],
    p: [[f64; 2]; 2],
}

impl Default for Rls {
    fn default() -> Self {
        Rls { theta: [1.0, 0.0], p: [[10.0, 0.0], [0.0, 10.0]] }
    }
}

impl Rls {
    /// One step of least squares with forgetting `forget` on `y = θ·[u, 1]`.
    ///
    /// The covariance is updated in the symmetric form `P ← (P − (Pφ)(Pφ)ᵀ/(λ + φᵀPφ))/λ` from
    /// its upper triangle, so it stays exactly symmetric. (The textbook `P ← (P − k φᵀP)/λ`
    /// loses symmetry to rounding, and `1/λ` amplifies the antisymmetric part at every step:
    /// with a poorly excited `u`, a healthy car's `P` became indefinite after about 2.7·10⁶
    /// updates, the gain blew up and the command went NaN at t = 2748 s of a 1 ms run.) A
    /// covariance that is not positive definite or whose trace passes 10⁴ (poor excitation), and
    /// an update that would leave the estimate non-finite, restart the covariance; the
    /// estimate is kept when it is finite.
    fn update(&mut self, u: f64, y: f64, forget: f64) {
        let phi = [u, 1.0];
        let (p00, p01, p11) = (self.p[0][0], self.p[0][1], self.p[1][1]);
        let p_phi = [p00 * phi[0] + p01 * phi[1], p01 * phi[0] + p11 * phi[1]];
        let denom = forget + phi[0] * p_phi[0] + phi[1] * p_phi[1];
        let err = y - (self.theta[0] * phi[0] + self.theta[1] * phi[1]);
        let theta = [self.theta[0] + p_phi[0] / denom * err, self.theta[1] + p_phi[1] / denom * err];
        let q00 = (p00 - p_phi[0] * p_phi[0] / denom) / forget;
        let q01 = (p01 - p_phi[0] * p_phi[1] / denom) / forget;
        let q11 = (p11 - p_phi[1] * p_phi[1] / denom) / forget;
        let learnt = denom > 0.0 && theta.iter().all(|v| v.is_finite());
        if learnt {
            self.theta = theta;
        }
        let positive = q00 > 0.0 && q11 > 0.0 && q00 * q11 - q01 * q01 > 0.0 && q00 + q11 < 1e4;
        if learnt && positive {
            self.p = [[q00, q01], [q01, q11]];
        } else {
            let theta =
                if self.theta.iter().all(|v| v.is_finite()) { self.theta } else { Rls::default().theta };
            *self = Rls { theta, ..Rls::default() };
        }
    }
}

/// What a snapshot stores of an [`EffectivenessEstimator`]: the estimates, covariances and last
/// command (the forgetting factor is rebuilt from the tuning).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FtcSnapshot {
    rls: [Rls; 2],
    last_command: Option<[f64; 2]>,
}

/// Online estimate of `[δ, β]` for both actuators.
#[derive(Debug, Clone, PartialEq)]
pub struct EffectivenessEstimator {
    params: FtcParams,
    forget: f64,
    rls: [Rls; 2],
    /// The saturated command of the last call, N, and whether there was one.
    last_command: Option<[f64; 2]>,
}

impl EffectivenessEstimator {
    /// An estimator called every `dt` seconds.
    pub fn new(params: FtcParams, dt: f64) -> Result<Self> {
        params.validate()?;
        positive("control_period", dt)?;
        Ok(EffectivenessEstimator {
            params,
            forget: (-dt / params.memory_s).exp(),
            rls: [Rls::default(); 2],
            last_command: None,
        })
    }

    /// Forget everything: healthy again.
    pub fn reset(&mut self) {
        self.rls = [Rls::default(); 2];
        self.last_command = None;
    }

    /// An estimator of the same tuning in the state [`EffectivenessEstimator::new`] gives.
    pub fn fresh(&self) -> Self {
        let mut e = self.clone();
        e.reset();
        e
    }

    /// The estimates, covariances and last command for a snapshot.
    pub fn snapshot(&self) -> FtcSnapshot {
        FtcSnapshot { rls: self.rls, last_command: self.last_command }
    }

    /// Take back the estimates of [`EffectivenessEstimator::snapshot`] (the tuning is this one's).
    pub fn restore(&mut self, s: FtcSnapshot) {
        self.rls = s.rls;
        self.last_command = s.last_command;
    }

    /// Estimated effectiveness `[δ̂1, δ̂2]` (before clamping).
    pub fn effectiveness(&self) -> [f64; 2] {
        [self.rls[0].theta[0], self.rls[1].theta[0]]
    }

    /// Estimated bias `[β̂1, β̂2]`, N.
    pub fn bias(&self, force_limit: f64) -> [f64; 2] {
        [self.rls[0].theta[1] * force_limit, self.rls[1].theta[1] * force_limit]
    }

    /// Learn from what the last command delivered, then turn the desired forces `desired` (N)
    /// into the command to send.
    #[inline]
    pub fn compensate(&mut self, car: &Car, desired: [f64; 2]) -> [f64; 2] {
        let p = car.params();
        let limit = p.force_limit;
        if let Some(sent) = self.last_command {
            let delivered = delivered_force(car);
            for i in 0..2 {
                if sent[i].abs() >= self.params.excitation_n {
                    self.rls[i].update(sent[i] / limit, delivered[i] / limit, self.forget);
                }
            }
        }
        let command: [f64; 2] = std::array::from_fn(|i| {
            let delta = self.rls[i].theta[0].clamp(self.params.min_effectiveness, 1.0);
            ((desired[i] - self.rls[i].theta[1] * limit) / delta).clamp(-limit, limit)
        });
        self.last_command = Some(command);
        command
    }
}

/// Actuator forces (N) that reached the car in the last step, from the measured body
/// accelerations and suspension deflections.
#[inline]
pub fn delivered_force(car: &Car) -> [f64; 2] {
    let (p, out) = (car.params(), &car.last().outputs);
    let passive = plant::passive_force(p, out.deflection, out.deflection_rate);
    let f = plant::corner_forces(p, p.body_mass * out.body_acc, p.pitch_inertia * out.pitch_acc);
    [f[0] - passive[0], f[1] - passive[1]]
}

#[cfg(test)]
mod tests {
    use super::Rls;

    /// The regression behind issue 19 item 12: millions of updates on a poorly excited,
    /// noise-free fit (a healthy actuator: y = u) keep the covariance exactly symmetric and
    /// positive definite, and the estimate at [1, 0]. (The textbook update lost symmetry here
    /// and went indefinite.)
    #[test]
    fn the_covariance_stays_symmetric_positive_definite_over_millions_of_updates() {
        let mut rls = Rls::default();
        let forget = (-1e-3f64 / 0.5).exp();
        for k in 0..3_000_000u64 {
            let t = k as f64 * 1e-3;
            let u = 0.05 * (2.0 * t).sin() + 0.02 * (13.0 * t).sin() + 0.01;
            rls.update(u, u, forget);
            let p = rls.p;
            assert_eq!(p[0][1].to_bits(), p[1][0].to_bits(), "asymmetric at update {k}");
            assert!(p[0][0] > 0.0 && p[1][1] > 0.0 && p[0][0] * p[1][1] > p[0][1] * p[0][1], "{k}: {p:?}");
        }
        assert!((rls.theta[0] - 1.0).abs() < 1e-9 && rls.theta[1].abs() < 1e-9, "{:?}", rls.theta);
    }

    #[test]
    fn a_non_finite_measurement_leaves_the_estimate_finite() {
        let mut rls = Rls::default();
        rls.update(0.5, f64::NAN, 0.98);
        rls.update(f64::INFINITY, 0.5, 0.98);
        assert!(rls.theta.iter().all(|v| v.is_finite()), "{:?}", rls.theta);
        assert!(rls.p.iter().flatten().all(|v| v.is_finite()));
    }
}
