//! `lqg`: the optimum for what the sensors see. A steady-state Kalman filter on the env's sensor
//! observation (body heave and pitch rates, suspension deflections and their rates, wheel
//! velocities, body heave and pitch accelerations; the default `observe="sensors"`) estimates
//! the plant state and the front road's register over the wheelbase delay, and feeds the
//! optimum's gain ([`super::lqr::road_register`]): certainty equivalence, so for the linear car
//! with Gaussian road and sensor noise this is the optimal output feedback. Not privileged: it
//! reads only the quantities the sensor observation holds and its own commands (so a fault the
//! commands do not show, e.g. a stuck actuator, misleads its model: it assumes healthy actuators).
//!
//! Filter model: the lifted period model of the optimum on an ISO 8608 class B road
//! ([`super::lqr::road_register::lifted`]), sensor noise of standard deviation `sensor_noise`
//! times each observation's scale (the env's: 0.2 m/s, 0.2 rad/s, travel limit, 0.5 m/s, 1 m/s,
//! 2 m/s², 1 rad/s²). The filter's Riccati equation is dense in `8 + M` states (`M` the register
//! length, 146 at 60 km/h), solved once per design and shared by every controller of the
//! process; speeds whose register exceeds [`MAX_LQG_REGISTER`] plant steps get no design (zero
//! force, as a failed design of `lqr`).
use std::sync::{Arc, Mutex, OnceLock};

use nalgebra::DMatrix;

use super::family::{Controller, ControllerSnapshot};
use super::lqr::riccati::solve_dare;
use super::lqr::road_register::{self, RegisterSpec};
use super::lqr::LqrParams;
use crate::error::{positive, Error, Result};
use crate::model::car::Car;
use crate::model::linear::linearize;
use crate::model::plant::{HEAVE_RATE, PITCH_RATE, STATE_DIM, WHEEL_FRONT_RATE, WHEEL_REAR_RATE};
use serde::{Deserialize, Serialize};

/// Number of sensor measurements.
pub const SENSORS: usize = 10;
/// Largest register (plant steps) of an `lqg` design.
pub const MAX_LQG_REGISTER: usize = 600;
/// Road roughness of the filter's road model, m³ (ISO 8608 class B).
pub const FILTER_ROUGHNESS: f64 = 64e-6;
/// Designs kept by the process-wide cache.
const SHARED_DESIGNS: usize = 16;

/// Sensor noise of the default design, as a fraction of each observation's scale.
pub const DEFAULT_SENSOR_NOISE: f64 = 0.03;

/// One filter design: the period model's plant rows, the filter gain and the control gain.
#[derive(Debug)]
pub struct LqgDesign {
    spec: RegisterSpec,
    sensor_noise: f64,
    /// Plant rows of the lifted `A` over `z = [x; ρ]`, row-major 8 × (8+M), and of `B` (8 × 2).
    ax: Vec<f64>,
    bx: DMatrix<f64>,
    /// Measurement `y = C x + D u` (10 × 8, 10 × 2).
    c: DMatrix<f64>,
    d: DMatrix<f64>,
    /// Filter gain, row-major (8+M) × 10.
    l: Vec<f64>,
    /// Control gain, row-major 2 × (8+M).
    k: Vec<f64>,
    decay: f64,
}

/// `Σⱼ row[j] z[j]` over `z = [x; ρ]`, the register `ρ` a ring whose entry `i` is at
/// `(head + i) % len`: the ring read as its two contiguous runs.
#[inline]
fn dot_state(row: &[f64], x: &[f64; STATE_DIM], ring: &[f64], head: usize) -> f64 {
    let (xs, rs) = row.split_at(STATE_DIM);
    let (second, first) = ring.split_at(head);
    let (r1, r2) = rs.split_at(first.len());
    let mut acc = 0.0;
    for (a, b) in xs.iter().zip(x) {
        acc += a * b;
    }
    for (a, b) in r1.iter().zip(first) {
        acc += a * b;
    }
    for (a, b) in r2.iter().zip(second) {
        acc += a * b;
    }
    acc
}

fn scales(tl: f64) -> [f64; SENSORS] {
    [0.2, 0.2, tl, tl, 0.5, 0.5, 1.0, 1.0, 2.0, 1.0]
}

fn design(spec: &RegisterSpec, sensor_noise: f64) -> Result<LqgDesign> {
    let m = spec.register_len();
    if m > MAX_LQG_REGISTER {
        return Err(Error::range(
            "lqr_speed_mps",
            spec.weights.speed_mps,
            format!("a speed whose wheelbase delay fits {MAX_LQG_REGISTER} plant steps (lqg's dense filter)"),
        ));
    }
    let control = road_register::design(spec)?;
    let lifted = road_register::lifted(spec, FILTER_ROUGHNESS, STATE_DIM + MAX_LQG_REGISTER)?;
    let n = STATE_DIM + m;
    let p = &spec.params;
    let lin = linearize(p);
    let mut c = DMatrix::<f64>::zeros(SENSORS, STATE_DIM);
    let mut d = DMatrix::<f64>::zeros(SENSORS, 2);
    c[(0, HEAVE_RATE)] = 1.0;
    c[(1, PITCH_RATE)] = 1.0;
    let arm = [-p.a, p.b];
    for i in 0..2 {
        c[(2 + i, 0)] = 1.0;
        c[(2 + i, 1)] = arm[i];
        c[(2 + i, 2 + i)] = -1.0;
        c[(4 + i, HEAVE_RATE)] = 1.0;
        c[(4 + i, PITCH_RATE)] = arm[i];
        c[(4 + i, WHEEL_FRONT_RATE + i)] = -1.0;
    }
    c[(6, WHEEL_FRONT_RATE)] = 1.0;
    c[(7, WHEEL_REAR_RATE)] = 1.0;
    for (row, state) in [(8, HEAVE_RATE), (9, PITCH_RATE)] {
        for j in 0..STATE_DIM {
            c[(row, j)] = lin.a[(state, j)];
        }
        for j in 0..2 {
            d[(row, j)] = lin.b[(state, j)];
        }
    }
    let mut cz = DMatrix::<f64>::zeros(SENSORS, n);
    cz.view_mut((0, 0), (SENSORS, STATE_DIM)).copy_from(&c);
    let v = DMatrix::from_diagonal(&nalgebra::DVector::from_iterator(
        SENSORS,
        scales(p.travel_limit).iter().map(|s| (sensor_noise * s).powi(2)),
    ));
    let w = &lifted.g * lifted.g.transpose();
    // Filter Riccati equation (the control one's dual): the prior covariance Σ.
    let (sigma, _) = solve_dare(&lifted.a.transpose(), &cz.transpose(), &w, &v, &DMatrix::zeros(n, SENSORS))?;
    let s = &cz * &sigma * cz.transpose() + &v;
    let s_inv = s.try_inverse().ok_or_else(|| Error::numerical("lqg", "singular innovation covariance"))?;
    let l = &sigma * cz.transpose() * s_inv;
    let mut k = DMatrix::<f64>::zeros(2, n);
    for j in 0..STATE_DIM {
        k[(0, j)] = control.kx[(0, j)];
        k[(1, j)] = control.kx[(1, j)];
    }
    for (i, g) in control.kr.iter().enumerate() {
        k[(0, STATE_DIM + i)] = g[0];
        k[(1, STATE_DIM + i)] = g[1];
    }
    if !(l.iter().all(|v| v.is_finite()) && k.iter().all(|v| v.is_finite())) {
        return Err(Error::numerical("lqg", "the filter gain is not finite"));
    }
    let row_major = |m: &DMatrix<f64>| -> Vec<f64> {
        (0..m.nrows()).flat_map(|i| (0..m.ncols()).map(move |j| m[(i, j)])).collect()
    };
    Ok(LqgDesign {
        spec: spec.clone(),
        sensor_noise,
        ax: row_major(&lifted.a.rows(0, STATE_DIM).into_owned()),
        bx: lifted.b.rows(0, STATE_DIM).into_owned(),
        c,
        d,
        l: row_major(&l),
        k: row_major(&k),
        decay: spec.road_decay(),
    })
}

type Shared = Mutex<Vec<(RegisterSpec, f64, Option<Arc<LqgDesign>>)>>;

/// The design for `spec`, from the process-wide cache (designed once per spec).
fn shared_design(spec: &RegisterSpec, sensor_noise: f64) -> Option<Arc<LqgDesign>> {
    static CACHE: OnceLock<Shared> = OnceLock::new();
    let cache = CACHE.get_or_init(|| Mutex::new(Vec::new()));
    let mut entries = cache.lock().unwrap_or_else(|e| e.into_inner());
    if let Some((_, _, d)) = entries.iter().find(|(s, n, _)| s == spec && *n == sensor_noise) {
        return d.clone();
    }
    let made = design(spec, sensor_noise).ok().map(Arc::new);
    if entries.len() >= SHARED_DESIGNS {
        entries.remove(0);
    }
    entries.push((spec.clone(), sensor_noise, made.clone()));
    made
}

/// What a snapshot stores of an [`Lqg`]: the filter's estimates and the last command (the
/// design is rebuilt from the configuration and the car at the next command).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LqgSnapshot {
    started: bool,
    /// Estimate of the plant state.
    x: [f64; STATE_DIM],
    /// Estimate of the register, oldest entry first.
    ring: Vec<f64>,
    /// The last command, N.
    last: [f64; 2],
}

/// The `lqg` controller: a Kalman filter on the sensor measurements and the optimum's gain.
#[derive(Debug, Clone)]
pub struct Lqg {
    params: LqrParams,
    sensor_noise: f64,
    period: f64,
    design: Option<Arc<LqgDesign>>,
    /// Estimate of the plant state.
    x: [f64; STATE_DIM],
    /// Estimate of the register, a ring: entry `i` at `(head + i) % len`.
    ring: Vec<f64>,
    head: usize,
    /// The last command, N, and whether the filter has started this episode.
    last: [f64; 2],
    started: bool,
}

impl Lqg {
    /// A controller called every `period` s with cost weights and sensor noise `params`.
    pub fn new(params: LqrParams, period: f64) -> Result<Self> {
        params.validate()?;
        let sensor_noise = params.sensor_noise;
        positive("control_period", period)?;
        Ok(Lqg {
            params,
            sensor_noise,
            period,
            design: None,
            x: [0.0; STATE_DIM],
            ring: Vec::new(),
            head: 0,
            last: [0.0; 2],
            started: false,
        })
    }

    /// The sensor measurements of `car` now (SI units), as the env's observation holds them.
    fn measure(car: &Car) -> [f64; SENSORS] {
        let (x, o) = (car.state(), &car.last().outputs);
        [
            x[HEAVE_RATE],
            x[PITCH_RATE],
            o.deflection[0],
            o.deflection[1],
            o.deflection_rate[0],
            o.deflection_rate[1],
            x[WHEEL_FRONT_RATE],
            x[WHEEL_REAR_RATE],
            o.body_acc,
            o.pitch_acc,
        ]
    }
}

impl Controller for Lqg {
    fn reset(&mut self) {
        self.started = false;
    }

    fn snapshot(&self) -> ControllerSnapshot<'_> {
        let len = self.ring.len();
        ControllerSnapshot::Lqg(LqgSnapshot {
            started: self.started,
            x: self.x,
            ring: (0..len).map(|i| self.ring[(self.head + i) % len]).collect(),
            last: self.last,
        })
    }

    fn restore(&mut self, s: ControllerSnapshot<'_>) -> Result<()> {
        let ControllerSnapshot::Lqg(s) = s else { return Err(s.mismatch()) };
        if s.ring.len() > MAX_LQG_REGISTER {
            return Err(crate::snapshot::corrupt("an lqg register longer than any design's"));
        }
        self.started = s.started;
        self.x = s.x;
        self.ring = s.ring;
        self.head = 0;
        self.last = s.last;
        Ok(())
    }

    fn command(&mut self, car: &Car) -> [f64; 2] {
        let Some(d) = self.filter(car, None) else { return [0.0; 2] };
        let u = self.optimal_gain(&d);
        self.hold(car, u)
    }
}

impl Lqg {
    /// The design for `car` (from the shared cache when the car changed), `None` where the
    /// speed's register is too long for the dense filter.
    fn design_for(&mut self, car: &Car) -> Option<Arc<LqgDesign>> {
        let spec = RegisterSpec::for_car(car, &LqrParams { preview_s: 0.0, ..self.params }, self.period);
        if self.design.as_ref().is_none_or(|d| d.spec != spec || d.sensor_noise != self.sensor_noise) {
            self.design = shared_design(&spec, self.sensor_noise);
        }
        self.design.clone()
    }

    /// Advance the filter over the control period `car` just drove and update it with the
    /// sensors at its end. `forces` are the delivered forces (N) the model takes over the period
    /// and at its last plant step; `None` takes the last command for both (healthy actuators).
    /// Returns the design in use.
    pub(crate) fn filter(
        &mut self,
        car: &Car,
        forces: Option<([f64; 2], [f64; 2])>,
    ) -> Option<Arc<LqgDesign>> {
        let d = self.design_for(car)?;
        let (period_force, end_force) = forces.unwrap_or((self.last, self.last));
        let m = d.spec.register_len();
        let n = d.spec.period_steps;
        let fresh = !self.started || self.ring.len() != m;
        if fresh {
            // The episode starts at rest at static equilibrium on a level road.
            self.x = [0.0; STATE_DIM];
            self.ring.clear();
            self.ring.resize(m, 0.0);
            self.head = 0;
            self.last = [0.0; 2];
        } else {
            // Predict over the period just driven: the plant from the old register, then the
            // register shifts by N and its new head entries are the road model's prediction.
            let n_z = STATE_DIM + m;
            let mut next = [0.0; STATE_DIM];
            for (i, v) in next.iter_mut().enumerate() {
                let row = &d.ax[i * n_z..(i + 1) * n_z];
                *v = d.bx[(i, 0)] * period_force[0]
                    + d.bx[(i, 1)] * period_force[1]
                    + dot_state(row, &self.x, &self.ring, self.head);
            }
            self.x = next;
            let head_value = self.ring[self.head];
            self.head = (self.head + m - n % m) % m;
            for i in 0..n.min(m) {
                self.ring[(self.head + i) % m] = head_value * d.decay.powi((n - i) as i32);
            }
        }
        let end_force = if fresh { [0.0; 2] } else { end_force };
        self.started = true;
        // Update with the measurements.
        let y = Lqg::measure(car);
        let mut innovation = [0.0; SENSORS];
        for (r, e) in innovation.iter_mut().enumerate() {
            let mut predicted = d.d[(r, 0)] * end_force[0] + d.d[(r, 1)] * end_force[1];
            for j in 0..STATE_DIM {
                predicted += d.c[(r, j)] * self.x[j];
            }
            *e = y[r] - predicted;
        }
        let gain = |i: usize| -> f64 {
            let row = &d.l[i * SENSORS..(i + 1) * SENSORS];
            row.iter().zip(&innovation).map(|(a, b)| a * b).sum()
        };
        for i in 0..STATE_DIM {
            self.x[i] += gain(i);
        }
        let head = self.head;
        for (i, v) in self.ring[head..].iter_mut().enumerate() {
            *v += gain(STATE_DIM + i);
        }
        let wrapped = m - head;
        for (i, v) in self.ring[..head].iter_mut().enumerate() {
            *v += gain(STATE_DIM + wrapped + i);
        }
        Some(d)
    }

    /// The healthy optimum's forces (N) on the filter's estimate.
    pub(crate) fn optimal_gain(&self, d: &LqgDesign) -> [f64; 2] {
        let n_z = STATE_DIM + d.spec.register_len();
        [0, 1].map(|k| -dot_state(&d.k[k * n_z..(k + 1) * n_z], &self.x, &self.ring, self.head))
    }

    /// The estimate of the plant state and the register entry `i` (front road `i` plant steps
    /// ago, m).
    pub(crate) fn estimate(&self) -> (&[f64; STATE_DIM], impl Fn(usize) -> f64 + '_) {
        let len = self.ring.len();
        (&self.x, move |i| self.ring[(self.head + i) % len])
    }

    /// Take `u` (N, clamped to the force limit) as the last command: the force the filter's
    /// model drives with over the coming period when another law applies the commands.
    pub(crate) fn set_last(&mut self, car: &Car, u: [f64; 2]) {
        let limit = car.params().force_limit;
        self.last = u.map(|v| if v.is_finite() { v.clamp(-limit, limit) } else { 0.0 });
    }

    /// `u` (N) with non-finite values as 0, remembered clamped to the force limit as the last
    /// command; returns `u`.
    pub(crate) fn hold(&mut self, car: &Car, u: [f64; 2]) -> [f64; 2] {
        let u = u.map(|v| if v.is_finite() { v } else { 0.0 });
        self.last = u.map(|v| v.clamp(-car.params().force_limit, car.params().force_limit));
        u
    }
}
