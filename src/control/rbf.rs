//! The RBF network that schedules a switching gain online (paper Section 3.2, eqs. 33-41,
//! corrected per paper-notes C4).
//!
//! Inputs `x = [S/S_scale, Ṡ/Ṡ_scale]` (scaled, else every node sees the same value), three
//! Gaussian nodes `h_j = exp(−‖x − c_j‖²/(2 b_j²))`, output `K = |wᵀh|` kept in `[K_min, K_max]`.
//! The parameters descend `E = S·Ṡ`: with the reaching law `Ṡ = −εS − K sat(S/Φ)`,
//! `∂E/∂K = −S sat(S/Φ)`, so with `g = (S/S_scale)·sat(S/Φ)` and `σ = sign(wᵀh)`
//!
//! * `Δw_j = η g σ h_j`
//! * `Δc_j = η g σ w_j h_j (x − c_j)/b_j²`
//! * `Δb_j = η g σ w_j h_j ‖x − c_j‖²/b_j³`
//!
//! each plus momentum `μ (θ(t−1) − θ(t−2))` (a coefficient of its own, not η), and a leakage
//! `−η ρ (w − w0)` that pulls the weights back to their start when `S` is small (without it `g ≥ 0`
//! only ever raises `K`).
use crate::error::{non_negative, positive, Error, Result};
use serde::{Deserialize, Serialize};

/// Number of hidden nodes.
pub const NODES: usize = 3;

/// Tuning of an [`RbfGain`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RbfParams {
    /// Learning rate η.
    pub eta: f64,
    /// Momentum coefficient μ, `[0, 1)`.
    pub momentum: f64,
    /// Leakage ρ towards the initial weights.
    pub leakage: f64,
    /// Lower bound of the gain (units of `Ṡ`).
    pub k_min: f64,
    /// Upper bound of the gain.
    pub k_max: f64,
    /// Scale of `S` at the input (units of `S`); default: the boundary layer Φ.
    pub s_scale: f64,
    /// Scale of `Ṡ` at the input (units of `Ṡ`).
    pub s_dot_scale: f64,
}

impl RbfParams {
    /// Defaults around the switching gain `k0` and boundary layer `phi` of the surface.
    pub fn around(k0: f64, phi: f64) -> Self {
        RbfParams {
            eta: 0.1,
            momentum: 0.05,
            leakage: 1.0,
            k_min: 0.0,
            k_max: 10.0 * k0.max(1e-6),
            s_scale: phi,
            s_dot_scale: 10.0 * phi,
        }
    }

    /// Check every field.
    pub fn validate(&self) -> Result<()> {
        non_negative("rbf_eta", self.eta)?;
        if !(0.0..1.0).contains(&self.momentum) {
            return Err(Error::range("rbf_momentum", self.momentum, "[0, 1)"));
        }
        non_negative("rbf_leakage", self.leakage)?;
        non_negative("k_min", self.k_min)?;
        if !(self.k_max.is_finite() && self.k_max > self.k_min) {
            return Err(Error::range("k_max", self.k_max, format!("finite and > k_min = {}", self.k_min)));
        }
        positive("rbf_s_scale", self.s_scale)?;
        positive("rbf_s_dot_scale", self.s_dot_scale)?;
        Ok(())
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
struct Nodes {
    w: [f64; NODES],
    c: [[f64; 2]; NODES],
    b: [f64; NODES],
}

/// What a snapshot stores of an [`RbfGain`]: its learnt weights (now and one step ago) and gain.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RbfSnapshot {
    now: Nodes,
    previous: Nodes,
    gain: f64,
}

/// A three-node Gaussian RBF network whose output is a switching gain.
#[derive(Debug, Clone, PartialEq)]
pub struct RbfGain {
    params: RbfParams,
    initial: Nodes,
    now: Nodes,
    previous: Nodes,
    gain: f64,
    /// The output at construction, units of `Ṡ`.
    k0: f64,
}

impl RbfGain {
    /// A network whose output starts at `k0` (units of `Ṡ`).
    pub fn new(params: RbfParams, k0: f64) -> Result<Self> {
        params.validate()?;
        non_negative("k0", k0)?;
        let c: [[f64; 2]; NODES] = [[-1.0, -1.0], [0.0, 0.0], [1.0, 1.0]];
        let b = [1.0f64; NODES];
        // Equal weights that give K = k0 at the origin.
        let h0: f64 =
            c.iter().zip(b).map(|(c, b)| (-(c[0] * c[0] + c[1] * c[1]) / (2.0 * b * b)).exp()).sum();
        let initial = Nodes { w: [k0 / h0; NODES], c, b };
        Ok(RbfGain { params, initial, now: initial, previous: initial, gain: k0, k0 })
    }

    /// A network of the same tuning in the state [`RbfGain::new`] gives.
    pub fn fresh(&self) -> Self {
        RbfGain { now: self.initial, previous: self.initial, gain: self.k0, ..self.clone() }
    }

    /// Back to the initial weights.
    pub fn reset(&mut self) {
        self.now = self.initial;
        self.previous = self.initial;
        self.gain = self.output(&[0.0, 0.0]).0;
    }

    /// The network's weights (now and one step ago) and gain for a snapshot.
    pub fn snapshot(&self) -> RbfSnapshot {
        RbfSnapshot { now: self.now, previous: self.previous, gain: self.gain }
    }

    /// Take back the weights and gain of [`RbfGain::snapshot`] (the tuning is this one's).
    pub fn restore(&mut self, s: RbfSnapshot) {
        self.now = s.now;
        self.previous = s.previous;
        self.gain = s.gain;
    }

    /// The gain of the last [`update`](Self::update).
    pub fn gain(&self) -> f64 {
        self.gain
    }

    fn hidden(&self, x: &[f64; 2]) -> [f64; NODES] {
        std::array::from_fn(|j| {
            let (c, b) = (self.now.c[j], self.now.b[j]);
            let d2 = (x[0] - c[0]).powi(2) + (x[1] - c[1]).powi(2);
            (-d2 / (2.0 * b * b)).exp()
        })
    }

    fn output(&self, x: &[f64; 2]) -> (f64, f64, [f64; NODES]) {
        let h = self.hidden(x);
        let raw: f64 = self.now.w.iter().zip(&h).map(|(w, h)| w * h).sum();
        (raw.abs().clamp(self.params.k_min, self.params.k_max), raw, h)
    }

    /// Take the sliding variable `s`, its rate `s_dot` and the boundary layer `phi`; learn one
    /// step and return the new gain.
    #[inline]
    pub fn update(&mut self, s: f64, s_dot: f64, phi: f64) -> f64 {
        let p = self.params;
        let x = [s / p.s_scale, s_dot / p.s_dot_scale];
        let (_, raw, h) = self.output(&x);
        let sign = if raw >= 0.0 { 1.0 } else { -1.0 };
        let g = p.eta * (s / p.s_scale) * (s / phi).clamp(-1.0, 1.0) * sign;
        let (now, prev) = (self.now, self.previous);
        let mut next = now;
        for j in 0..NODES {
            let dx = [x[0] - now.c[j][0], x[1] - now.c[j][1]];
            let d2 = dx[0] * dx[0] + dx[1] * dx[1];
            let b2 = now.b[j] * now.b[j];
            next.w[j] += g * h[j] - p.eta * p.leakage * (now.w[j] - self.initial.w[j])
                + p.momentum * (now.w[j] - prev.w[j]);
            for k in 0..2 {
                next.c[j][k] += g * now.w[j] * h[j] * dx[k] / b2 + p.momentum * (now.c[j][k] - prev.c[j][k]);
            }
            next.b[j] += g * now.w[j] * h[j] * d2 / (b2 * now.b[j]) + p.momentum * (now.b[j] - prev.b[j]);
            next.b[j] = next.b[j].max(0.05);
        }
        let finite = next.w.iter().chain(&next.b).chain(next.c.iter().flatten()).all(|v| v.is_finite());
        if finite {
            self.previous = now;
            self.now = next;
        }
        self.gain = self.output(&x).0;
        self.gain
    }
}
