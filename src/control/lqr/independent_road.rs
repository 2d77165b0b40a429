//! `lqr_independent_road`: the earlier `lqr` design, kept under its own name so that docs can
//! show what modelling the wheelbase delay is worth. Privileged (full state and road heights).
//! It models the front and rear road heights as two **independent** first-order processes, while
//! the rear wheel in fact drives over the front's road `(a+b)/v` later: so `[x; zg1; zg2]` is
//! not a Markov state of the real road, and the design is not the optimum ([`super::Lqr`] is).
//!
//! Design (docs/controller.md, "LQR yardstick"):
//! 1. The linear model `ẋ = A x + B u + E [zg; żg]` ([`crate::model::linear::linearize`]) augmented with
//!    the road heights `zg = [zg1, zg2]`, each the ISO 8608 road's first-order model without its
//!    white noise, `żg = −ω0 zg`, `ω0 = 2π n00 v`: `z = [x; zg]` (10 states), the road rate
//!    entering the plant as `E[:, 2..4] (−ω0 zg)` (certainty equivalence).
//! 2. The cost rate is the env's per-plant-step reward terms,
//!    `w_body z̈s² + w_pitch φ̈² + w_defl Σ(dᵢ/travel_limit)² + w_tire Σ(Fᵢ/static_loadᵢ)²
//!    + w_effort Σ(uᵢ/force_limit)²`, written `y = C z + D u`, `[z; u]ᵀ Qc [z; u]` with
//!    `Qc = [C D]ᵀ W [C D]`, integrated over the period (the env samples it at the plant steps)
//!    and divided by the period `T`.
//! 3. Zero-order hold at `T` and the integral cost by Van Loan's method (one exponential of a
//!    24×24 block matrix): `z⁺ = Ad z + Bd u`, stage cost `zᵀQd z + 2 zᵀNd u + uᵀRd u`.
//! 4. The discrete algebraic Riccati equation with cross term ([`super::riccati::solve_dare`]),
//!    `K = (Rd + BdᵀP Bd)⁻¹ (BdᵀP Ad + Ndᵀ)`, `u = −K z`.
//!
//! The controller designs at construction for [`Params::default`] at the speed `speed_mps`, and
//! redesigns (once, then caches) whenever the car's parameters or its road's speed differ from
//! those it was designed for; the per-step path is one 2×10 product, no allocation.
use nalgebra::{DMatrix, SMatrix, SVector};

use super::riccati::{all_finite, solve_dare, symmetrise};
use super::LqrParams;
use crate::control::family::Controller;
use crate::error::{positive, Error, Result};
use crate::model::car::Car;
use crate::model::params::Params;
use crate::model::plant::STATE_DIM;

/// Number of states of the design model: the 8 plant states and the 2 road heights.
pub const LQR_STATES: usize = STATE_DIM + 2;

/// A finished design: the discrete model, cost, Riccati solution and gain.
#[derive(Debug, Clone, PartialEq)]
pub struct LqrDesign {
    /// Control period `T`, s.
    pub control_period: f64,
    /// Road model pole `ω0 = 2π n00 v`, 1/s.
    pub omega0: f64,
    /// `z⁺ = Ad z + Bd u`.
    pub ad: SMatrix<f64, LQR_STATES, LQR_STATES>,
    /// Input matrix of the zero-order hold, per N.
    pub bd: SMatrix<f64, LQR_STATES, 2>,
    /// Stage cost state weight.
    pub qd: SMatrix<f64, LQR_STATES, LQR_STATES>,
    /// Stage cost input weight.
    pub rd: SMatrix<f64, 2, 2>,
    /// Stage cost cross term (`2 zᵀ Nd u`).
    pub nd: SMatrix<f64, LQR_STATES, 2>,
    /// Stabilising solution of the discrete algebraic Riccati equation.
    pub p: SMatrix<f64, LQR_STATES, LQR_STATES>,
    /// Gain, `u = −K z`.
    pub k: SMatrix<f64, 2, LQR_STATES>,
    /// Doubling steps the Riccati solver took.
    pub iterations: usize,
}

/// The continuous design model: `ż = Az z + Bz u` and the cost rate `[z; u]ᵀ Qc [z; u]`.
fn continuous(p: &Params, w: &LqrParams) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    const N: usize = LQR_STATES;
    let lin = crate::model::linear::linearize(p);
    let omega0 = w.omega0();
    let mut az = DMatrix::<f64>::zeros(N, N);
    let mut bz = DMatrix::<f64>::zeros(N, 2);
    for i in 0..STATE_DIM {
        for j in 0..STATE_DIM {
            az[(i, j)] = lin.a[(i, j)];
        }
        for j in 0..2 {
            // Road heights, and the road rates żg = −ω0 zg (the white part is unpredictable).
            az[(i, STATE_DIM + j)] = lin.e[(i, j)] - omega0 * lin.e[(i, 2 + j)];
            bz[(i, j)] = lin.b[(i, j)];
        }
    }
    for j in 0..2 {
        az[(STATE_DIM + j, STATE_DIM + j)] = -omega0;
    }
    // Outputs y = [C D] [z; u], each normalised as in the env's reward (src/env.rs EnvCar::step).
    let (tl, load, fl) = (p.travel_limit, p.static_tire_load(), p.force_limit);
    let kt = [p.kt_front, p.kt_rear];
    let ct = [p.ct_front, p.ct_rear];
    let mut cd = DMatrix::<f64>::zeros(8, N + 2);
    for j in 0..N {
        cd[(0, j)] = az[(crate::model::plant::HEAVE_RATE, j)]; // z̈s
        cd[(1, j)] = az[(crate::model::plant::PITCH_RATE, j)]; // φ̈
    }
    for j in 0..2 {
        cd[(0, N + j)] = bz[(crate::model::plant::HEAVE_RATE, j)];
        cd[(1, N + j)] = bz[(crate::model::plant::PITCH_RATE, j)];
    }
    // Deflection dᵢ = zsᵢ − zuᵢ, zs1 = zs − aφ, zs2 = zs + bφ (plant::deflection).
    let arm = [-p.a, p.b];
    for i in 0..2 {
        cd[(2 + i, crate::model::plant::HEAVE)] = 1.0 / tl;
        cd[(2 + i, crate::model::plant::PITCH)] = arm[i] / tl;
        cd[(2 + i, crate::model::plant::WHEEL_FRONT + i)] = -1.0 / tl;
    }
    // Dynamic tire load kt (zg − zu) + ct (żg − żu), żg = −ω0 zg (plant::tire_load).
    for i in 0..2 {
        cd[(4 + i, crate::model::plant::WHEEL_FRONT + i)] = -kt[i] / load[i];
        cd[(4 + i, crate::model::plant::WHEEL_FRONT_RATE + i)] = -ct[i] / load[i];
        cd[(4 + i, STATE_DIM + i)] = (kt[i] - ct[i] * omega0) / load[i];
    }
    // Effort uᵢ / force_limit.
    for i in 0..2 {
        cd[(6 + i, N + i)] = 1.0 / fl;
    }
    let weights = w.design_weights();
    let wcd = DMatrix::from_fn(8, N + 2, |i, j| weights[i] * cd[(i, j)]);
    let qc = cd.transpose() * wcd;
    (az, bz, qc)
}

/// The discrete model and stage cost of one control period.
struct Discrete {
    ad: DMatrix<f64>,
    bd: DMatrix<f64>,
    qd: DMatrix<f64>,
    rd: DMatrix<f64>,
    nd: DMatrix<f64>,
}

/// The zero-order-hold discretisation of `ż = Az z + Bz u` at period `t` and the mean over the
/// period of the cost rate `[z; u]ᵀ Qc [z; u]` (Van Loan).
fn discretise(az: &DMatrix<f64>, bz: &DMatrix<f64>, qc: &DMatrix<f64>, t: f64) -> Discrete {
    let (n, m) = (az.nrows(), bz.ncols());
    let nm = n + m;
    // F = [Az Bz; 0 0] holds u over the period: [z(s); u] = exp(F s) [z0; u].
    let mut f = DMatrix::<f64>::zeros(nm, nm);
    f.view_mut((0, 0), (n, n)).copy_from(az);
    f.view_mut((0, n), (n, m)).copy_from(bz);
    // ∫₀ᵀ exp(Fᵀs) Qc exp(F s) ds = Φᵀ G with exp([−Fᵀ Qc; 0 F] T) = [· G; 0 Φ]. Qc is scaled to
    // the size of F so that its block does not drive the scaling and squaring of the exponential.
    let scale = {
        let (qmax, fmax) = (qc.amax(), f.amax());
        if qmax > 0.0 && fmax > 0.0 {
            qmax / fmax
        } else {
            1.0
        }
    };
    let mut h = DMatrix::<f64>::zeros(2 * nm, 2 * nm);
    h.view_mut((0, 0), (nm, nm)).copy_from(&(-f.transpose()));
    h.view_mut((0, nm), (nm, nm)).copy_from(&(qc / scale));
    h.view_mut((nm, nm), (nm, nm)).copy_from(&f);
    let e = (h * t).exp();
    let phi = e.view((nm, nm), (nm, nm)).clone_owned();
    let g = e.view((0, nm), (nm, nm)).clone_owned();
    let s = symmetrise(&(phi.transpose() * g)) * (scale / t);
    Discrete {
        ad: phi.view((0, 0), (n, n)).clone_owned(),
        bd: phi.view((0, n), (n, m)).clone_owned(),
        qd: s.view((0, 0), (n, n)).clone_owned(),
        nd: s.view((0, n), (n, m)).clone_owned(),
        rd: s.view((n, n), (m, m)).clone_owned(),
    }
}

fn to_static<const R: usize, const C: usize>(m: &DMatrix<f64>) -> SMatrix<f64, R, C> {
    SMatrix::<f64, R, C>::from_fn(|i, j| m[(i, j)])
}

/// The `lqr` design for car parameters `p`, tuning `w` and control period `t` (s); see the module
/// docs. Errors name the bad field, or (field `"lqr"`) the numerical step that failed, including a
/// closed loop that is not stable.
pub fn design(p: &Params, w: &LqrParams, t: f64) -> Result<LqrDesign> {
    p.validate()?;
    w.validate()?;
    positive("control_period", t)?;
    let (az, bz, qc) = continuous(p, w);
    let Discrete { ad, bd, qd, rd, nd } = discretise(&az, &bz, &qc, t);
    for (name, m) in [("Ad", &ad), ("Bd", &bd), ("Qd", &qd), ("Rd", &rd), ("Nd", &nd)] {
        if !all_finite(m) {
            return Err(Error::numerical("lqr", format!("the discretised {name} is not finite")));
        }
    }
    let (pm, iterations) = solve_dare(&ad, &bd, &qd, &rd, &nd)?;
    let btp = bd.transpose() * &pm;
    let k = (&rd + &btp * &bd)
        .lu()
        .solve(&(&btp * &ad + nd.transpose()))
        .filter(all_finite)
        .ok_or_else(|| Error::numerical("lqr", "R + BᵀPB is singular: no gain"))?;
    let design = LqrDesign {
        control_period: t,
        omega0: w.omega0(),
        ad: to_static(&ad),
        bd: to_static(&bd),
        qd: to_static(&qd),
        rd: to_static(&rd),
        nd: to_static(&nd),
        p: to_static(&pm),
        k: to_static(&k),
        iterations,
    };
    let radius =
        (design.ad - design.bd * design.k).complex_eigenvalues().iter().map(|l| l.norm()).fold(0.0, f64::max);
    if radius.is_nan() || radius >= 1.0 {
        return Err(Error::numerical(
            "lqr",
            format!("the closed loop is not stable (spectral radius {radius})"),
        ));
    }
    Ok(design)
}

/// The `lqr` controller: `u = −K z`, `z = [x; zg]` from the car's state and the road heights of
/// its last step, the gain designed for the car's own parameters and road speed. Its snapshot
/// stores nothing: the gain derives from the car, and a restored controller redesigns it at its
/// first command.
#[derive(Debug, Clone)]
pub struct LqrIndependentRoad {
    params: LqrParams,
    period: f64,
    /// The parameters and road speed the gain was designed for.
    designed_for: (Params, f64),
    k: SMatrix<f64, 2, LQR_STATES>,
}

impl LqrIndependentRoad {
    /// A controller called every `period` s, designed for [`Params::default`] at
    /// `params.speed_mps`; errors when that design fails.
    pub fn new(params: LqrParams, period: f64) -> Result<Self> {
        let car = Params::default();
        let d = design(&car, &params, period)?;
        Ok(LqrIndependentRoad { params, period, designed_for: (car, params.speed_mps), k: d.k })
    }

    /// The gain in use, `u = −K z`.
    pub fn gain(&self) -> &SMatrix<f64, 2, LQR_STATES> {
        &self.k
    }

    /// Redesign when `car`'s parameters or road speed differ from the design's. A design that
    /// fails for the car's parameters (which validation accepted) leaves a zero gain: passive.
    fn ensure_designed(&mut self, car: &Car) {
        let speed = car.road_speed_mps();
        if self.designed_for.0 == *car.params() && self.designed_for.1 == speed {
            return;
        }
        let w = LqrParams { speed_mps: speed, ..self.params };
        self.k = design(car.params(), &w, self.period).map(|d| d.k).unwrap_or_else(|_| SMatrix::zeros());
        self.designed_for = (car.params().clone(), speed);
    }
}

impl Controller for LqrIndependentRoad {
    fn reset(&mut self) {}

    fn command(&mut self, car: &Car) -> [f64; 2] {
        self.ensure_designed(car);
        let x = car.state();
        let road = car.last().road;
        let z = SVector::<f64, LQR_STATES>::from_fn(
            |i, _| if i < STATE_DIM { x[i] } else { road[i - STATE_DIM] },
        );
        let u = -(self.k * z);
        [u[0], u[1]]
    }
}
