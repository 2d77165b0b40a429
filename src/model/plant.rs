//! The nonlinear half car: state, forces, equations of motion, and the fixed-step RK4 integrator.
//!
//! Coordinates (all from static equilibrium, up positive): body heave `zs` (m) and pitch `φ`
//! (rad, nose down positive so that the rear corner rises: `zs1 = zs − aφ`, `zs2 = zs + bφ`,
//! paper-notes P4), wheel heights `zu1`, `zu2` (m), and their rates. The suspension force on the
//! body at corner i is `−(ks dᵢ + ksn dᵢ³) − (cs ḋᵢ + csn q(ḋᵢ)) + uᵢ` with `dᵢ = zsᵢ − zuᵢ`
//! (restoring, paper-notes P1); the wheel feels its reaction plus the tire force
//! `−kt (zuᵢ − zgᵢ) − ct (żuᵢ − żgᵢ)`.
use crate::model::params::{DamperLaw, Params};

/// Number of states.
pub const STATE_DIM: usize = 8;
/// Plant state `[zs, φ, zu1, zu2, żs, φ̇, żu1, żu2]` in m, rad, m, m, m/s, rad/s, m/s, m/s.
pub type State = [f64; STATE_DIM];

/// Index of body heave `zs` (m) in [`State`].
pub const HEAVE: usize = 0;
/// Index of body pitch `φ` (rad).
pub const PITCH: usize = 1;
/// Index of the front wheel height `zu1` (m).
pub const WHEEL_FRONT: usize = 2;
/// Index of the rear wheel height `zu2` (m).
pub const WHEEL_REAR: usize = 3;
/// Index of the body heave rate `żs` (m/s).
pub const HEAVE_RATE: usize = 4;
/// Index of the pitch rate `φ̇` (rad/s).
pub const PITCH_RATE: usize = 5;
/// Index of the front wheel rate `żu1` (m/s).
pub const WHEEL_FRONT_RATE: usize = 6;
/// Index of the rear wheel rate `żu2` (m/s).
pub const WHEEL_REAR_RATE: usize = 7;

/// Road height (m) and its rate (m/s) under the front and rear tire at one instant.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RoadInput {
    /// `[zg1, zg2]`, m.
    pub height: [f64; 2],
    /// `[żg1, żg2]`, m/s.
    pub rate: [f64; 2],
}

/// Suspension deflection `dᵢ = zsᵢ − zuᵢ` (m) and its rate (m/s), front and rear.
#[inline(always)]
pub fn deflection(p: &Params, x: &State) -> ([f64; 2], [f64; 2]) {
    let zs = [x[HEAVE] - p.a * x[PITCH], x[HEAVE] + p.b * x[PITCH]];
    let vs = [x[HEAVE_RATE] - p.a * x[PITCH_RATE], x[HEAVE_RATE] + p.b * x[PITCH_RATE]];
    (
        [zs[0] - x[WHEEL_FRONT], zs[1] - x[WHEEL_REAR]],
        [vs[0] - x[WHEEL_FRONT_RATE], vs[1] - x[WHEEL_REAR_RATE]],
    )
}

/// Passive suspension force on the body at each corner (spring + damper, no actuator), N.
#[inline(always)]
pub fn passive_force(p: &Params, d: [f64; 2], dd: [f64; 2]) -> [f64; 2] {
    let q = |v: f64| match p.damper_law {
        DamperLaw::Signed => v * v.abs(),
        DamperLaw::Literal => v * v,
    };
    [
        -(p.ks_front * d[0] + p.ksn_front * d[0].powi(3)) - (p.cs_front * dd[0] + p.csn_front * q(dd[0])),
        -(p.ks_rear * d[1] + p.ksn_rear * d[1].powi(3)) - (p.cs_rear * dd[1] + p.csn_rear * q(dd[1])),
    ]
}

/// Corner forces `[F1, F2]` (N) that produce body heave force `heave` (N) and pitch moment
/// `moment` (N·m): `G⁻¹ [heave, moment]` with `G = [1 1; −a b]`.
#[inline]
pub fn corner_forces(p: &Params, heave: f64, moment: f64) -> [f64; 2] {
    let l = p.a + p.b;
    [(p.b * heave - moment) / l, (p.a * heave + moment) / l]
}

/// Dynamic tire load (tire force beyond the static load, compression positive), N:
/// `kt (zg − zu) + ct (żg − żu)` per axle.
#[inline(always)]
pub fn tire_load(p: &Params, x: &State, road: &RoadInput) -> [f64; 2] {
    [
        p.kt_front * (road.height[0] - x[WHEEL_FRONT]) + p.ct_front * (road.rate[0] - x[WHEEL_FRONT_RATE]),
        p.kt_rear * (road.height[1] - x[WHEEL_REAR]) + p.ct_rear * (road.rate[1] - x[WHEEL_REAR_RATE]),
    ]
}

/// Time derivative of the state under road input `road` and delivered actuator forces `u` (N,
/// positive pushes the body up and the wheel down).
#[inline(always)]
pub fn derivative(p: &Params, x: &State, road: &RoadInput, u: [f64; 2]) -> State {
    let (d, dd) = deflection(p, x);
    let fp = passive_force(p, d, dd);
    let f = [fp[0] + u[0], fp[1] + u[1]];
    let ft = tire_load(p, x, road);
    [
        x[HEAVE_RATE],
        x[PITCH_RATE],
        x[WHEEL_FRONT_RATE],
        x[WHEEL_REAR_RATE],
        (f[0] + f[1]) / p.body_mass,
        (-p.a * f[0] + p.b * f[1]) / p.pitch_inertia,
        (-f[0] + ft[0]) / p.unsprung_mass_front,
        (-f[1] + ft[1]) / p.unsprung_mass_rear,
    ]
}

#[inline(always)]
fn axpy(x: &State, h: f64, k: &State) -> State {
    std::array::from_fn(|i| x[i] + h * k[i])
}

/// One classical RK4 step of length `dt` (s). The road is linear in time over the step, from
/// `start` to `end` heights (its rate is the constant slope); `u` is held over the step.
#[inline(always)]
pub fn rk4_step(p: &Params, x: &State, start: [f64; 2], end: [f64; 2], u: [f64; 2], dt: f64) -> State {
    let rate = [(end[0] - start[0]) / dt, (end[1] - start[1]) / dt];
    let at = |s: f64| RoadInput {
        height: [start[0] + s * (end[0] - start[0]), start[1] + s * (end[1] - start[1])],
        rate,
    };
    let (r0, rh, r1) = (at(0.0), at(0.5), at(1.0));
    let k1 = derivative(p, x, &r0, u);
    let k2 = derivative(p, &axpy(x, 0.5 * dt, &k1), &rh, u);
    let k3 = derivative(p, &axpy(x, 0.5 * dt, &k2), &rh, u);
    let k4 = derivative(p, &axpy(x, dt, &k3), &r1, u);
    std::array::from_fn(|i| x[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
}

/// The measured outputs of the car at one instant (paper eq. 11, corrected).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Outputs {
    /// Body heave acceleration `z̈s`, m/s².
    pub body_acc: f64,
    /// Body pitch acceleration `φ̈`, rad/s².
    pub pitch_acc: f64,
    /// Suspension deflection `[d1, d2]`, m.
    pub deflection: [f64; 2],
    /// Suspension deflection rate `[ḋ1, ḋ2]`, m/s.
    pub deflection_rate: [f64; 2],
    /// Dynamic tire load `[F1, F2]`, N (compression positive).
    pub tire_load: [f64; 2],
}

/// Outputs at state `x` with road `road` and delivered forces `u`.
#[inline(always)]
pub fn outputs(p: &Params, x: &State, road: &RoadInput, u: [f64; 2]) -> Outputs {
    let dx = derivative(p, x, road, u);
    let (d, dd) = deflection(p, x);
    Outputs {
        body_acc: dx[HEAVE_RATE],
        pitch_acc: dx[PITCH_RATE],
        deflection: d,
        deflection_rate: dd,
        tire_load: tire_load(p, x, road),
    }
}

/// Mechanical energy about static equilibrium, J: kinetic energy of body and wheels, spring
/// energy `½ks d² + ¼ksn d⁴` and tire energy `½kt (zu − zg)²`.
pub fn mechanical_energy(p: &Params, x: &State, road_height: [f64; 2]) -> f64 {
    let (d, _) = deflection(p, x);
    let kinetic = 0.5
        * (p.body_mass * x[HEAVE_RATE].powi(2)
            + p.pitch_inertia * x[PITCH_RATE].powi(2)
            + p.unsprung_mass_front * x[WHEEL_FRONT_RATE].powi(2)
            + p.unsprung_mass_rear * x[WHEEL_REAR_RATE].powi(2));
    let springs = 0.5 * p.ks_front * d[0].powi(2)
        + 0.25 * p.ksn_front * d[0].powi(4)
        + 0.5 * p.ks_rear * d[1].powi(2)
        + 0.25 * p.ksn_rear * d[1].powi(4);
    let tires = 0.5 * p.kt_front * (x[WHEEL_FRONT] - road_height[0]).powi(2)
        + 0.5 * p.kt_rear * (x[WHEEL_REAR] - road_height[1]).powi(2);
    kinetic + springs + tires
}
