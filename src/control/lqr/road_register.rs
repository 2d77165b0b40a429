//! The optimum's design: the linear half car lifted to one control period, with the road as a
//! register of the front road's heights at the plant step, so that the rear wheel's input is
//! known `(a+b)/v` ahead (it is the front's road, delayed), and the cost exactly the env's reward.
//!
//! # Model (docs/controller.md, "The optimum")
//! * Plant step `h`, control period `N h`, command `u` held over the period. The linear plant
//!   `ẋ = A x + B (δ∘u + b) + E_h w + E_r ẇ` ([`crate::model::linear::linearize`]), `w = [front,
//!   rear]` road heights, linear in time over each plant step (as the env integrates it), is
//!   discretised exactly per plant step: `x⁺ = Φ x + Ψ0 B (δ∘u + b) + G0 w + G1 w⁺`. `δ` is the
//!   actuator effectiveness the design is for (1 healthy), `b` a known delivered force offset
//!   (a bias, or the force a stuck actuator froze at), N.
//! * The register `ρ_i = f[k + P − i]`, `i = 0 .. P + D + 1`, holds the front road `f` from `P`
//!   plant steps ahead (preview, privileged; `P = 0` without) to `D + 1` behind, `D + φ` the rear
//!   delay in plant steps: the rear height is `(1 − φ) f[k − D] + φ f[k − D − 1]`. Beyond the
//!   register's head the front road is the ISO 8608 model `f⁺ = a f + σ ξ`, `a = exp(−2π n00 v h)`.
//! * The stage cost of one period is the env's reward, `(1/N) Σⱼ yⱼᵀ W yⱼ` over the period's plant
//!   steps, `yⱼ` the weighted outputs at the end of plant step `j` (body and pitch acceleration,
//!   deflections over the travel limit, dynamic tire loads over the static loads, effort over the
//!   force limit; the tire load's road rate is the step's slope).
//!
//! # Solution
//! The register does not depend on the plant or the command, so the Riccati solution splits
//! exactly: the plant block `Pxx` solves an 8-state DARE ([`super::riccati::solve_dare`]); the
//! plant-register block solves the Stein equation `Pxρ = Acᵀ Pxρ S + C0` (`Ac` the closed loop,
//! `S` the register's shift by `N`), column by column from the register's tail, in `O(8² M)`;
//! the register block is never needed for the gain. So a design costs microseconds whatever the
//! register length `M` (a long one at low speed), and the command is `u = −Kx x − Σᵢ Kρᵢ ρᵢ − Kb b`.
//! [`lifted`] builds the same model densely (for tests against scipy and the cost prediction).
use nalgebra::{DMatrix, DVector, SMatrix};

use super::riccati::{all_finite, solve_dare};
use super::LqrParams;
use crate::error::{positive, Error, Result};
use crate::model::linear::linearize;
use crate::model::params::Params;
use crate::model::plant::{HEAVE, HEAVE_RATE, PITCH, PITCH_RATE, STATE_DIM, WHEEL_FRONT, WHEEL_FRONT_RATE};
use crate::model::road::{iso8608_intensity, sampled_first_order, ISO_N0, ISO_N00};

/// Largest register (plant steps of front-road history and preview) a design accepts.
pub const MAX_REGISTER: usize = 1 << 22;

/// What a design is for: the car, the cost weights and the timing and road geometry.
#[derive(Debug, Clone, PartialEq)]
pub struct RegisterSpec {
    /// Car parameters.
    pub params: Params,
    /// Cost weights (the env's reward weights); `speed_mps` is the road speed of the design.
    pub weights: LqrParams,
    /// Plant step `h`, s.
    pub dt: f64,
    /// Plant steps per control period `N`.
    pub period_steps: usize,
    /// Rear delay in plant steps: whole steps `D` and fraction `φ` ([`rear_delay`]).
    pub delay: (usize, f64),
    /// Plant steps of front-road preview `P` (0: none).
    pub preview_steps: usize,
    /// Actuator effectiveness `δ` `[front, rear]` the design is for (1 healthy).
    pub effectiveness: [f64; 2],
}

/// The rear delay `(a+b)/v` in plant steps of `dt` (s) at `speed_mps`, as the road's delay line
/// computes it ([`crate::model::road::RoadState::rear_delay`]): whole steps and a fraction.
pub fn rear_delay(wheelbase: f64, speed_mps: f64, dt: f64) -> (usize, f64) {
    let delay = wheelbase / speed_mps / dt;
    let whole = delay.floor();
    (whole as usize, delay - whole)
}

impl RegisterSpec {
    /// The spec of a design for `params` at `weights.speed_mps`, plant step `dt`, control period
    /// `period_steps · dt`, `preview_s` seconds of preview, healthy actuators.
    pub fn new(params: &Params, weights: &LqrParams, dt: f64, period_steps: usize) -> Self {
        let preview_steps = (weights.preview_s / dt).round() as usize;
        RegisterSpec {
            params: params.clone(),
            weights: *weights,
            dt,
            period_steps,
            delay: rear_delay(params.wheelbase(), weights.speed_mps, dt),
            preview_steps,
            effectiveness: [1.0; 2],
        }
    }

    /// The spec of a design for `car` as it drives now (its parameters, plant step, road speed and
    /// rear delay) with cost weights and preview `weights`, called every `period` s; healthy.
    pub fn for_car(car: &crate::model::car::Car, weights: &LqrParams, period: f64) -> Self {
        let road = car.road_state();
        let dt = car.dt();
        let weights = LqrParams { speed_mps: road.speed_mps(), ..*weights };
        let mut spec = RegisterSpec::new(car.params(), &weights, dt, ((period / dt).round() as usize).max(1));
        spec.delay = road.rear_delay();
        spec
    }

    /// Register length `M = P + D + 2`.
    pub fn register_len(&self) -> usize {
        self.preview_steps + self.delay.0 + 2
    }

    /// Per-plant-step decay `a` of the front road model.
    pub fn road_decay(&self) -> f64 {
        (-2.0 * std::f64::consts::PI * ISO_N00 * self.weights.speed_mps * self.dt).exp()
    }

    fn validate(&self) -> Result<()> {
        self.params.validate()?;
        self.weights.validate()?;
        positive("dt", self.dt)?;
        if !(1..=1_000_000).contains(&self.period_steps) {
            return Err(Error::range("control_steps", self.period_steps as f64, "[1, 1000000]"));
        }
        for (i, d) in self.effectiveness.iter().enumerate() {
            if !(0.0..=1.0).contains(d) {
                return Err(Error::range(format!("effectiveness[{i}]"), *d, "[0, 1]"));
            }
        }
        if !(self.delay.1.is_finite() && (0.0..1.0).contains(&self.delay.1)) {
            return Err(Error::range("rear delay fraction", self.delay.1, "[0, 1)"));
        }
        let len = self.preview_steps as f64 + self.delay.0 as f64 + 2.0;
        if len > MAX_REGISTER as f64 {
            return Err(Error::range(
                "lqr_speed_mps",
                self.weights.speed_mps,
                format!(
                    "a speed whose wheelbase delay plus preview fits {MAX_REGISTER} plant steps of \
                     {} s (the road register)",
                    self.dt
                ),
            ));
        }
        Ok(())
    }
}

/// A finished design: `u = −Kx x − Σᵢ Kρᵢ ρᵢ − Kb b`.
#[derive(Debug, Clone, PartialEq)]
pub struct RegisterDesign {
    /// What it was designed for.
    pub spec: RegisterSpec,
    /// Gain on the plant state (N per state unit).
    pub kx: SMatrix<f64, 2, STATE_DIM>,
    /// Gain on the register, one `[front, rear]` pair per entry `ρᵢ` (N/m), `i = 0 .. M`.
    pub kr: Vec<[f64; 2]>,
    /// Gain on the known delivered force offsets `b` (N/N).
    pub kb: SMatrix<f64, 2, 2>,
    /// Riccati solution of the plant block.
    pub pxx: SMatrix<f64, STATE_DIM, STATE_DIM>,
    /// Doubling steps of the plant block's Riccati solver.
    pub iterations: usize,
}

impl RegisterDesign {
    /// The command (N) for plant state `x`, register entry `rho(i)` (m) for `i` in `0..M`, and
    /// known force offsets `b` (N).
    #[inline]
    pub fn command(&self, x: &[f64; STATE_DIM], rho: impl Fn(usize) -> f64, b: [f64; 2]) -> [f64; 2] {
        let mut u = [0.0; 2];
        for j in 0..STATE_DIM {
            u[0] -= self.kx[(0, j)] * x[j];
            u[1] -= self.kx[(1, j)] * x[j];
        }
        for (i, k) in self.kr.iter().enumerate() {
            let r = rho(i);
            u[0] -= k[0] * r;
            u[1] -= k[1] * r;
        }
        for j in 0..2 {
            u[0] -= self.kb[(0, j)] * b[j];
            u[1] -= self.kb[(1, j)] * b[j];
        }
        u
    }
}

/// Exact per-plant-step discretisation: `x⁺ = Φ x + Γ (δ∘u + b) + G0 w + G1 w⁺`.
struct PlantStep {
    phi: DMatrix<f64>,
    gamma: DMatrix<f64>,
    g0: DMatrix<f64>,
    g1: DMatrix<f64>,
}

fn plant_step(p: &Params, h: f64) -> PlantStep {
    let lin = linearize(p);
    // exp([[A, I, 0], [0, 0, I/h], [0, 0, 0]] h) = [[Φ, Ψ0, Ψ1], ..]: Ψ0 = ∫ e^{A(h−s)} ds,
    // Ψ1 = ∫ e^{A(h−s)} s/h ds over the step.
    let mut f = DMatrix::<f64>::zeros(24, 24);
    for i in 0..8 {
        for j in 0..8 {
            f[(i, j)] = lin.a[(i, j)] * h;
        }
        f[(i, 8 + i)] = h;
        f[(8 + i, 16 + i)] = 1.0;
    }
    let e = f.exp();
    let block = |c: usize| SMatrix::<f64, 8, 8>::from_fn(|i, j| e[(i, c + j)]);
    let (phi, psi0, psi1) = (block(0), block(8), block(16));
    let eh = lin.e.fixed_view::<8, 2>(0, 0).into_owned();
    let er = lin.e.fixed_view::<8, 2>(0, 2).into_owned();
    let dynamic = |m: SMatrix<f64, 8, 2>| DMatrix::from_fn(8, 2, |i, j| m[(i, j)]);
    PlantStep {
        phi: DMatrix::from_fn(8, 8, |i, j| phi[(i, j)]),
        gamma: dynamic(psi0 * lin.b),
        g0: dynamic(psi0 * eh - psi1 * eh - psi0 * er / h),
        g1: dynamic(psi1 * eh + psi0 * er / h),
    }
}

/// Columns of the lifted period map: `[x (8) | active register entries | b (2) | u (2) | ξ (N)]`.
struct Basis {
    /// Register index of each active column.
    active: Vec<usize>,
    /// Column of register entry `i`, if active.
    column: Vec<Option<usize>>,
    n: usize,
}

impl Basis {
    fn reg(&self) -> usize {
        STATE_DIM
    }
    fn b(&self) -> usize {
        STATE_DIM + self.active.len()
    }
    fn u(&self) -> usize {
        self.b() + 2
    }
    fn xi(&self) -> usize {
        self.u() + 2
    }
}

/// The period map and stage cost over the basis: `x_N = X z`, cost `zᵀ Q z`.
struct Period {
    basis: Basis,
    x_end: DMatrix<f64>,
    q: DMatrix<f64>,
}

/// The register entries the period's plant steps read: front heights at offsets `0..=N` from now
/// and the rear's two neighbours at each.
fn front_offsets(spec: &RegisterSpec) -> Vec<i64> {
    let (n, d) = (spec.period_steps as i64, spec.delay.0 as i64);
    (0..=n).flat_map(|s| [s, s - d, s - d - 1]).collect()
}

fn lift(spec: &RegisterSpec) -> Period {
    let p = &spec.params;
    let (n, pv, m) = (spec.period_steps, spec.preview_steps as i64, spec.register_len());
    let (a, phi_frac) = (spec.road_decay(), spec.delay.1);
    let sigma = 1.0; // The noise columns are per unit σ; [`lifted`] scales them.
                     // Active register entries: those a front height at an offset s ≤ P reads, and the head.
    let mut column = vec![None; m];
    let mut active = Vec::new();
    let mut mark = |i: usize, active: &mut Vec<usize>| {
        if column[i].is_none() {
            column[i] = Some(STATE_DIM + active.len());
            active.push(i);
        }
    };
    for s in front_offsets(spec) {
        mark(if s <= pv { (pv - s) as usize } else { 0 }, &mut active);
    }
    let basis = Basis { n: STATE_DIM + active.len() + 4 + n, active, column };
    let nb = basis.n;
    let front = |s: i64| -> DVector<f64> {
        let mut v = DVector::zeros(nb);
        if s <= pv {
            v[basis.column[(pv - s) as usize].unwrap_or(0)] = 1.0;
        } else {
            let j = (s - pv) as usize;
            v[basis.column[0].unwrap_or(0)] = a.powi(j as i32);
            for l in 1..=j {
                v[basis.xi() + l - 1] = sigma * a.powi((j - l) as i32);
            }
        }
        v
    };
    let d = spec.delay.0 as i64;
    let road = |s: i64| -> [DVector<f64>; 2] {
        [front(s), front(s - d) * (1.0 - phi_frac) + front(s - d - 1) * phi_frac]
    };
    let step = plant_step(p, spec.dt);
    let lin = linearize(p);
    let mut force = DMatrix::<f64>::zeros(2, nb); // delivered force δ∘u + b
    for i in 0..2 {
        force[(i, basis.u() + i)] = spec.effectiveness[i];
        force[(i, basis.b() + i)] = 1.0;
    }
    let (tl, load, fl, h) = (p.travel_limit, p.static_tire_load(), p.force_limit, spec.dt);
    let w = &spec.weights;
    let weights = w.design_weights();
    let kt = [p.kt_front, p.kt_rear];
    let ct = [p.ct_front, p.ct_rear];
    let arm = [-p.a, p.b];
    let mut x = DMatrix::<f64>::zeros(STATE_DIM, nb);
    for i in 0..STATE_DIM {
        x[(i, i)] = 1.0;
    }
    let mut q = DMatrix::<f64>::zeros(nb, nb);
    let mut w_prev = road(0);
    let mut y = DMatrix::<f64>::zeros(8, nb);
    for j in 1..=n as i64 {
        let w_now = road(j);
        let mut next = &step.phi * &x + &step.gamma * &force;
        for r in 0..2 {
            for i in 0..STATE_DIM {
                let (c0, c1) = (step.g0[(i, r)], step.g1[(i, r)]);
                for c in 0..nb {
                    next[(i, c)] += c0 * w_prev[r][c] + c1 * w_now[r][c];
                }
            }
        }
        x = next;
        // Outputs at the end of the step: accelerations, deflections, tire loads, effort.
        y.fill(0.0);
        for (row, state) in [(0, HEAVE_RATE), (1, PITCH_RATE)] {
            for c in 0..nb {
                let mut v = 0.0;
                for k in 0..STATE_DIM {
                    v += lin.a[(state, k)] * x[(k, c)];
                }
                for r in 0..2 {
                    v += lin.b[(state, r)] * force[(r, c)]
                        + lin.e[(state, r)] * w_now[r][c]
                        + lin.e[(state, 2 + r)] * (w_now[r][c] - w_prev[r][c]) / h;
                }
                y[(row, c)] = v;
            }
        }
        for i in 0..2 {
            for c in 0..nb {
                y[(2 + i, c)] = (x[(HEAVE, c)] + arm[i] * x[(PITCH, c)] - x[(WHEEL_FRONT + i, c)]) / tl;
                y[(4 + i, c)] = (kt[i] * (w_now[i][c] - x[(WHEEL_FRONT + i, c)])
                    + ct[i] * ((w_now[i][c] - w_prev[i][c]) / h - x[(WHEEL_FRONT_RATE + i, c)]))
                    / load[i];
            }
            y[(6 + i, basis.u() + i)] = 1.0 / fl;
        }
        let mut wy = y.clone();
        for r in 0..8 {
            for c in 0..nb {
                wy[(r, c)] *= weights[r] / n as f64;
            }
        }
        q += y.transpose() * wy;
        w_prev = w_now;
    }
    Period { basis, x_end: x, q: (&q + q.transpose()) * 0.5 }
}

fn sub(m: &DMatrix<f64>, rows: std::ops::Range<usize>, cols: std::ops::Range<usize>) -> DMatrix<f64> {
    m.view((rows.start, cols.start), (rows.len(), cols.len())).into_owned()
}

/// The design for `spec`; see the module docs. Errors name the bad field, or (field `"lqr"`) the
/// numerical step that failed.
pub fn design(spec: &RegisterSpec) -> Result<RegisterDesign> {
    spec.validate()?;
    let lifted = lift(spec);
    let bs = &lifted.basis;
    let (xs, us, bcols) = (0..STATE_DIM, bs.u()..bs.u() + 2, bs.b()..bs.b() + 2);
    let (ax, bx, ab) = (
        sub(&lifted.x_end, xs.clone(), xs.clone()),
        sub(&lifted.x_end, xs.clone(), us.clone()),
        sub(&lifted.x_end, xs.clone(), bcols.clone()),
    );
    let q = &lifted.q;
    let (qxx, r, nx) =
        (sub(q, xs.clone(), xs.clone()), sub(q, us.clone(), us.clone()), sub(q, xs.clone(), us.clone()));
    if ![&ax, &bx, &qxx, &r, &nx].iter().all(|m| all_finite(m)) {
        return Err(Error::numerical("lqr", "the lifted period model is not finite"));
    }
    let (pxx, iterations) = solve_dare(&ax, &bx, &qxx, &r, &nx)?;
    let rb = &r + bx.transpose() * &pxx * &bx;
    let rb_inv =
        rb.clone().try_inverse().ok_or_else(|| Error::numerical("lqr", "R + BᵀPB is singular: no gain"))?;
    let kx = &rb_inv * (bx.transpose() * &pxx * &ax + nx.transpose());
    let ac = &ax - &bx * &kx;
    let act = ac.transpose();
    let m = spec.register_len();
    let n = spec.period_steps;
    let a = spec.road_decay();
    // C0 = Acᵀ Pxx Aρ − Kxᵀ Nρᵀ + Qxρ, nonzero on the active columns only; H = Pxx Aρ.
    let mut h = DMatrix::<f64>::zeros(STATE_DIM, m);
    let mut c0 = DMatrix::<f64>::zeros(STATE_DIM, m);
    let mut nr = DMatrix::<f64>::zeros(2, m);
    for (k, &i) in bs.active.iter().enumerate() {
        let col = bs.reg() + k;
        let arho = lifted.x_end.column(col).into_owned();
        let hc = &pxx * &arho;
        let nrho = DVector::from_fn(2, |r, _| q[(col, bs.u() + r)]);
        let c = &act * &hc - kx.transpose() * &nrho + q.view((0, col), (STATE_DIM, 1));
        h.set_column(i, &hc);
        c0.set_column(i, &c);
        nr.set_column(i, &nrho);
    }
    // Pxρ = Acᵀ Pxρ S + C0, S the shift by N: from the tail (columns ≥ 1), then column 0, whose
    // S-image also holds the predicted head a^{N−i} ρ0 of the entries i < N.
    let mut pxr = DMatrix::<f64>::zeros(STATE_DIM, m);
    let shifted = |pxr: &DMatrix<f64>, c: usize| -> DVector<f64> {
        if c + n < m {
            pxr.column(c + n).into_owned()
        } else {
            DVector::zeros(STATE_DIM)
        }
    };
    for c in (1..m).rev() {
        let col = &act * shifted(&pxr, c) + c0.column(c);
        pxr.set_column(c, &col);
    }
    let mut rhs0 = shifted(&pxr, 0);
    for i in 1..n.min(m) {
        rhs0 += pxr.column(i) * a.powi((n - i) as i32);
    }
    let lhs = DMatrix::<f64>::identity(STATE_DIM, STATE_DIM) - &act * a.powi(n as i32);
    let col0 = lhs
        .lu()
        .solve(&(&act * rhs0 + c0.column(0)))
        .ok_or_else(|| Error::numerical("lqr", "singular register head equation"))?;
    pxr.set_column(0, &col0);
    // S-image of Pxρ, column by column, for the register gains.
    let mut kr = Vec::with_capacity(m);
    for c in 0..m {
        let mut ps = shifted(&pxr, c);
        if c == 0 {
            for i in 0..n.min(m) {
                ps += pxr.column(i) * a.powi((n - i) as i32);
            }
        }
        let g = &rb_inv * (bx.transpose() * (h.column(c) + ps) + nr.column(c));
        kr.push([g[0], g[1]]);
    }
    // Known offsets b (constant): (I − Acᵀ) Pxb = Acᵀ Pxx Ab − Kxᵀ Nbᵀ + Qxb.
    let nb = sub(q, bcols.clone(), us.clone()).transpose();
    let hb = &pxx * &ab;
    let cb = &act * &hb - kx.transpose() * &nb + sub(q, xs.clone(), bcols);
    let pxb = (DMatrix::<f64>::identity(STATE_DIM, STATE_DIM) - &act)
        .lu()
        .solve(&cb)
        .ok_or_else(|| Error::numerical("lqr", "singular offset equation"))?;
    let kb = &rb_inv * (bx.transpose() * (hb + pxb) + nb);
    let design = RegisterDesign {
        spec: spec.clone(),
        kx: SMatrix::from_fn(|i, j| kx[(i, j)]),
        kr,
        kb: SMatrix::from_fn(|i, j| kb[(i, j)]),
        pxx: SMatrix::from_fn(|i, j| pxx[(i, j)]),
        iterations,
    };
    let finite = design.kx.iter().chain(design.kb.iter()).all(|v| v.is_finite())
        && design.kr.iter().all(|k| k[0].is_finite() && k[1].is_finite());
    let radius = ac.complex_eigenvalues().iter().map(|l| l.norm()).fold(0.0, f64::max);
    if !finite || radius.is_nan() || radius >= 1.0 {
        return Err(Error::numerical(
            "lqr",
            format!("no stabilising gain (closed-loop spectral radius {radius})"),
        ));
    }
    Ok(design)
}

/// The lifted model of `spec` written out densely over `z = [x; ρ]` (`8 + M` states), for tests
/// and the cost prediction: `z⁺ = A z + B u + G ξ` (`ξ` the period's `N` unit road noises, the
/// road of roughness `roughness` m³, one-sided ISO 8608), stage cost
/// `zᵀQz + 2 zᵀN u + uᵀR u + ξᵀ Qξ ξ` plus terms of `ξ` times `z` or `u` (zero in expectation).
#[derive(Debug, Clone)]
pub struct Lifted {
    /// `A`, `(8+M)²`.
    pub a: DMatrix<f64>,
    /// `B`, `(8+M) × 2`.
    pub b: DMatrix<f64>,
    /// `G`, `(8+M) × N`.
    pub g: DMatrix<f64>,
    /// `Q`, `(8+M)²`.
    pub q: DMatrix<f64>,
    /// `N`, `(8+M) × 2`.
    pub n: DMatrix<f64>,
    /// `R`, `2 × 2`.
    pub r: DMatrix<f64>,
    /// `Qξ`, `N × N`.
    pub q_noise: DMatrix<f64>,
    /// Standard deviation `σ` of the front road's per-plant-step innovation, m.
    pub sigma: f64,
}

/// The dense lifted model of `spec` (healthy offsets `b = 0`) on a road of roughness
/// `roughness` (m³); errors as [`design`], and when the register is longer than `max_states`.
pub fn lifted(spec: &RegisterSpec, roughness: f64, max_states: usize) -> Result<Lifted> {
    spec.validate()?;
    positive("roughness", roughness)?;
    let m = spec.register_len();
    let dim = STATE_DIM + m;
    if dim > max_states {
        return Err(Error::range(
            "register length",
            m as f64,
            format!("<= {} for a dense model", max_states - STATE_DIM),
        ));
    }
    let per = lift(spec);
    let bs = &per.basis;
    let n = spec.period_steps;
    let a_road = spec.road_decay();
    let omega0 = 2.0 * std::f64::consts::PI * ISO_N00 * spec.weights.speed_mps;
    let intensity = iso8608_intensity(roughness, ISO_N0, spec.weights.speed_mps, false);
    let (_, sigma) = sampled_first_order(omega0, intensity, spec.dt);
    // Basis column → dense z column (x and register), or None (b, u, ξ).
    let to_z = |c: usize| -> Option<usize> {
        if c < STATE_DIM {
            Some(c)
        } else if c < bs.b() {
            Some(STATE_DIM + bs.active[c - STATE_DIM])
        } else {
            None
        }
    };
    let mut a = DMatrix::<f64>::zeros(dim, dim);
    let mut b = DMatrix::<f64>::zeros(dim, 2);
    let mut g = DMatrix::<f64>::zeros(dim, n);
    for i in 0..STATE_DIM {
        for c in 0..bs.n {
            let v = per.x_end[(i, c)];
            if let Some(z) = to_z(c) {
                a[(i, z)] += v;
            } else if c >= bs.xi() {
                g[(i, c - bs.xi())] = v * sigma;
            } else if c >= bs.u() {
                b[(i, c - bs.u())] = v;
            }
        }
    }
    // The register shifts by N; its new head entries are the road model's prediction plus noise.
    for i in 0..m {
        if i >= n {
            a[(STATE_DIM + i, STATE_DIM + i - n)] = 1.0;
        } else {
            let j = n - i;
            a[(STATE_DIM + i, STATE_DIM)] = a_road.powi(j as i32);
            for l in 1..=j {
                g[(STATE_DIM + i, l - 1)] = sigma * a_road.powi((j - l) as i32);
            }
        }
    }
    let mut q = DMatrix::<f64>::zeros(dim, dim);
    let mut nmat = DMatrix::<f64>::zeros(dim, 2);
    let mut q_noise = DMatrix::<f64>::zeros(n, n);
    for r in 0..bs.n {
        for c in 0..bs.n {
            let v = per.q[(r, c)];
            match (to_z(r), to_z(c)) {
                (Some(zr), Some(zc)) => q[(zr, zc)] += v,
                (Some(zr), None) if (bs.u()..bs.u() + 2).contains(&c) => nmat[(zr, c - bs.u())] = v,
                (None, None) if r >= bs.xi() && c >= bs.xi() => {
                    q_noise[(r - bs.xi(), c - bs.xi())] = v * sigma * sigma
                }
                _ => {}
            }
        }
    }
    let r = sub(&per.q, bs.u()..bs.u() + 2, bs.u()..bs.u() + 2);
    Ok(Lifted { a, b, g, q, n: nmat, r, q_noise, sigma })
}
