//! The nonlinear half car: state, forces, equations of motion, and the fixed-step RK4 integrator.
//!
//! Coordinates (all from static equilibrium, up positive): body heave `zs` (m) and pitch `φ`
//! (rad, nose down positive so that the rear corner rises: `zs1 = zs − aφ`, `zs2 = zs + bφ`,
//! paper-notes P4), wheel heights `zu1`, `zu2` (m), and their rates. The suspension force on the
//! body at corner i is `−(ks dᵢ + ksn dᵢ³) − (cs ḋᵢ + csn q(ḋᵢ)) + uᵢ` with `dᵢ = zsᵢ − zuᵢ`
//! (restoring, paper-notes P1); the wheel feels its reaction plus the tire force
//! `−kt (zuᵢ − zgᵢ) − ct (żuᵢ − żgᵢ)`.
use crate::model::params::{DamperLaw, Params};
use serde::{Deserialize, Serialize};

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

/// One value per lane (car) of a lock-step group.
pub type Lanes<const L: usize> = [f64; L];

/// The parameters the derivative reads, gathered lane by lane from `L` cars' [`Params`].
#[derive(Debug, Clone, Copy)]
pub struct LaneParams<const L: usize> {
    a: Lanes<L>,
    b: Lanes<L>,
    /// `[front, rear]` linear and cubic spring rates (N/m, N/m³), linear and quadratic damping
    /// (N·s/m, N·s²/m²), tire stiffness (N/m) and damping (N·s/m), unsprung masses (kg).
    ks: [Lanes<L>; 2],
    ksn: [Lanes<L>; 2],
    cs: [Lanes<L>; 2],
    csn: [Lanes<L>; 2],
    kt: [Lanes<L>; 2],
    ct: [Lanes<L>; 2],
    unsprung_mass: [Lanes<L>; 2],
    body_mass: Lanes<L>,
    pitch_inertia: Lanes<L>,
    /// The bits of `v` that `q(v) = v · (v & mask)` keeps of its second factor: all but the sign
    /// for [`DamperLaw::Signed`] (`v|v|`), all of them otherwise (`v²`).
    damper_mask: [u64; L],
}

impl<const L: usize> LaneParams<L> {
    /// The parameters of lane `l` from `p[l]`.
    #[inline(always)]
    pub fn gather(p: [&Params; L]) -> Self {
        let (z, z2) = ([0.0; L], [[0.0; L]; 2]);
        let mut q = LaneParams {
            a: z,
            b: z,
            ks: z2,
            ksn: z2,
            cs: z2,
            csn: z2,
            kt: z2,
            ct: z2,
            unsprung_mass: z2,
            body_mass: z,
            pitch_inertia: z,
            damper_mask: [0; L],
        };
        for (l, p) in p.iter().enumerate() {
            (q.a[l], q.b[l], q.body_mass[l], q.pitch_inertia[l]) = (p.a, p.b, p.body_mass, p.pitch_inertia);
            (q.ks[0][l], q.ks[1][l], q.ksn[0][l], q.ksn[1][l]) =
                (p.ks_front, p.ks_rear, p.ksn_front, p.ksn_rear);
            (q.cs[0][l], q.cs[1][l], q.csn[0][l], q.csn[1][l]) =
                (p.cs_front, p.cs_rear, p.csn_front, p.csn_rear);
            (q.kt[0][l], q.kt[1][l], q.ct[0][l], q.ct[1][l]) = (p.kt_front, p.kt_rear, p.ct_front, p.ct_rear);
            (q.unsprung_mass[0][l], q.unsprung_mass[1][l]) = (p.unsprung_mass_front, p.unsprung_mass_rear);
            q.damper_mask[l] = if p.damper_law == DamperLaw::Signed { !(1 << 63) } else { !0 };
        }
        q
    }
}

/// A state per lane, component-major: `x[i][l]` is component `i` of lane `l`.
pub type LaneState<const L: usize> = [Lanes<L>; STATE_DIM];

/// `L` states in lanes.
#[inline(always)]
pub fn to_lanes<const L: usize>(x: &[State; L]) -> LaneState<L> {
    std::array::from_fn(|i| std::array::from_fn(|l| x[l][i]))
}

/// Lane `l` of `xs`.
#[inline(always)]
pub fn lane_state<const L: usize>(xs: &LaneState<L>, l: usize) -> State {
    xs.map(|v| v[l])
}

/// `[axle][lane]` from `[lane][axle]`.
#[inline(always)]
pub fn axles_in_lanes<const L: usize>(v: [[f64; 2]; L]) -> [Lanes<L>; 2] {
    let mut out = [[0.0; L]; 2];
    for (l, v) in v.iter().enumerate() {
        (out[0][l], out[1][l]) = (v[0], v[1]);
    }
    out
}

/// [`RoadInput`] per lane: `height[c][l]`, `rate[c][l]` of axle `c`, lane `l`.
#[derive(Debug, Clone, Copy)]
pub struct LaneRoad<const L: usize> {
    /// `[zg1, zg2]` per lane, m.
    pub height: [Lanes<L>; 2],
    /// `[żg1, żg2]` per lane, m/s.
    pub rate: [Lanes<L>; 2],
}

impl<const L: usize> LaneRoad<L> {
    /// The road at the end of a step of `dt` (s) from heights `start` to `end` (m): the end
    /// heights and the step's constant rate, as [`rk4_step_in_lanes`] sees it.
    #[inline(always)]
    pub fn step_end(start: [Lanes<L>; 2], end: [Lanes<L>; 2], dt: Lanes<L>) -> Self {
        let mut rate = [[0.0; L]; 2];
        for c in 0..2 {
            for l in 0..L {
                rate[c][l] = (end[c][l] - start[c][l]) / dt[l];
            }
        }
        LaneRoad { height: end, rate }
    }
}

// The lane kernels below are loops over the lanes with one car's scalar arithmetic as the body:
// straight-line code the compiler unrolls and may pack into SIMD registers across lanes.

/// Suspension deflection `dᵢ = zsᵢ − zuᵢ` (m) and its rate (m/s), front and rear, per lane.
#[inline(always)]
fn deflection_lanes<const L: usize>(p: &LaneParams<L>, x: &LaneState<L>) -> ([Lanes<L>; 2], [Lanes<L>; 2]) {
    let (mut d, mut dd) = ([[0.0; L]; 2], [[0.0; L]; 2]);
    for l in 0..L {
        let zs = [x[HEAVE][l] - p.a[l] * x[PITCH][l], x[HEAVE][l] + p.b[l] * x[PITCH][l]];
        let vs = [x[HEAVE_RATE][l] - p.a[l] * x[PITCH_RATE][l], x[HEAVE_RATE][l] + p.b[l] * x[PITCH_RATE][l]];
        (d[0][l], d[1][l]) = (zs[0] - x[WHEEL_FRONT][l], zs[1] - x[WHEEL_REAR][l]);
        (dd[0][l], dd[1][l]) = (vs[0] - x[WHEEL_FRONT_RATE][l], vs[1] - x[WHEEL_REAR_RATE][l]);
    }
    (d, dd)
}

/// Passive suspension force (N) per corner and lane. `d³` is `d·d·d` and `q(v)` is `v·|v|` or
/// `v·v`: the same values as `powi(3)` and the damper law's `match`.
#[inline(always)]
fn passive_force_lanes<const L: usize>(
    p: &LaneParams<L>,
    d: [Lanes<L>; 2],
    dd: [Lanes<L>; 2],
) -> [Lanes<L>; 2] {
    let mut f = [[0.0; L]; 2];
    for c in 0..2 {
        for l in 0..L {
            let (d, v) = (d[c][l], dd[c][l]);
            let q = v * f64::from_bits(v.to_bits() & p.damper_mask[l]);
            f[c][l] = -(p.ks[c][l] * d + p.ksn[c][l] * (d * d * d)) - (p.cs[c][l] * v + p.csn[c][l] * q);
        }
    }
    f
}

/// Dynamic tire load (N) per axle and lane, `kt (zg − zu) + ct (żg − żu)`.
#[inline(always)]
fn tire_load_lanes<const L: usize>(p: &LaneParams<L>, x: &LaneState<L>, road: &LaneRoad<L>) -> [Lanes<L>; 2] {
    let (zu, vu) = ([WHEEL_FRONT, WHEEL_REAR], [WHEEL_FRONT_RATE, WHEEL_REAR_RATE]);
    let mut f = [[0.0; L]; 2];
    for c in 0..2 {
        for l in 0..L {
            f[c][l] =
                p.kt[c][l] * (road.height[c][l] - x[zu[c]][l]) + p.ct[c][l] * (road.rate[c][l] - x[vu[c]][l]);
        }
    }
    f
}

/// [`derivative`] per lane.
#[inline(always)]
fn derivative_lanes<const L: usize>(
    p: &LaneParams<L>,
    x: &LaneState<L>,
    road: &LaneRoad<L>,
    u: &[Lanes<L>; 2],
) -> LaneState<L> {
    let (d, dd) = deflection_lanes(p, x);
    let fp = passive_force_lanes(p, d, dd);
    let ft = tire_load_lanes(p, x, road);
    let mut dx = [[0.0; L]; STATE_DIM];
    dx[..4].copy_from_slice(&x[HEAVE_RATE..]);
    for l in 0..L {
        let f = [fp[0][l] + u[0][l], fp[1][l] + u[1][l]];
        dx[HEAVE_RATE][l] = (f[0] + f[1]) / p.body_mass[l];
        dx[PITCH_RATE][l] = (-p.a[l] * f[0] + p.b[l] * f[1]) / p.pitch_inertia[l];
        dx[WHEEL_FRONT_RATE][l] = (-f[0] + ft[0][l]) / p.unsprung_mass[0][l];
        dx[WHEEL_REAR_RATE][l] = (-f[1] + ft[1][l]) / p.unsprung_mass[1][l];
    }
    dx
}

/// One lane's values as a lane group of one.
#[inline(always)]
fn one<const N: usize>(v: [f64; N]) -> [Lanes<1>; N] {
    v.map(|x| [x])
}

/// Suspension deflection `dᵢ = zsᵢ − zuᵢ` (m) and its rate (m/s), front and rear.
#[inline(always)]
pub fn deflection(p: &Params, x: &State) -> ([f64; 2], [f64; 2]) {
    let (d, dd) = deflection_lanes(&LaneParams::gather([p]), &one(*x));
    (d.map(|[v]| v), dd.map(|[v]| v))
}

/// Passive suspension force on the body at each corner (spring + damper, no actuator), N.
#[inline(always)]
pub fn passive_force(p: &Params, d: [f64; 2], dd: [f64; 2]) -> [f64; 2] {
    passive_force_lanes(&LaneParams::gather([p]), one(d), one(dd)).map(|[v]| v)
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
    let road = LaneRoad { height: one(road.height), rate: one(road.rate) };
    tire_load_lanes(&LaneParams::gather([p]), &one(*x), &road).map(|[v]| v)
}

/// Time derivative of the state under road input `road` and delivered actuator forces `u` (N,
/// positive pushes the body up and the wheel down).
#[inline(always)]
pub fn derivative(p: &Params, x: &State, road: &RoadInput, u: [f64; 2]) -> State {
    let road = LaneRoad { height: one(road.height), rate: one(road.rate) };
    derivative_lanes(&LaneParams::gather([p]), &one(*x), &road, &one(u)).map(|[v]| v)
}

/// One classical RK4 step of length `dt` (s). The road is linear in time over the step, from
/// `start` to `end` heights (its rate is the constant slope); `u` is held over the step.
#[inline(always)]
pub fn rk4_step(p: &Params, x: &State, start: [f64; 2], end: [f64; 2], u: [f64; 2], dt: f64) -> State {
    let [next] = rk4_step_lanes(&LaneParams::gather([p]), &[*x], [start], [end], [u], [dt]);
    next
}

/// [`rk4_step`] of `L` independent cars in lock-step: lane `l` is
/// `rk4_step(p[l], &x[l], start[l], end[l], u[l], dt[l])` with the same operations in the same
/// order, so bit for bit the same. One car's RK4 stage is a chain of dependent operations; the
/// lanes' chains are independent, so the CPU overlaps them (and the compiler may pack them into
/// SIMD registers).
#[inline(always)]
pub fn rk4_step_lanes<const L: usize>(
    p: &LaneParams<L>,
    x: &[State; L],
    start: [[f64; 2]; L],
    end: [[f64; 2]; L],
    u: [[f64; 2]; L],
    dt: [f64; L],
) -> [State; L] {
    let (start, end, u) = (axles_in_lanes(start), axles_in_lanes(end), axles_in_lanes(u));
    let mut xs = to_lanes(x);
    rk4_step_in_lanes(p, &mut xs, start, end, u, dt);
    std::array::from_fn(|l| lane_state(&xs, l))
}

/// [`rk4_step_lanes`] with the states (advanced in place), road heights and forces
/// (`[axle][lane]`) in lanes, so that a run of lock-step plant steps keeps its states there.
#[inline(always)]
pub fn rk4_step_in_lanes<const L: usize>(
    p: &LaneParams<L>,
    xs: &mut LaneState<L>,
    start: [Lanes<L>; 2],
    end: [Lanes<L>; 2],
    us: [Lanes<L>; 2],
    dt: Lanes<L>,
) {
    let mut half = [0.0; L];
    let mut r0 = LaneRoad { height: [[0.0; L]; 2], rate: [[0.0; L]; 2] };
    let (mut rh, mut r1) = (r0, r0);
    for l in 0..L {
        half[l] = 0.5 * dt[l];
        for c in 0..2 {
            let rate = (end[c][l] - start[c][l]) / dt[l];
            for (r, s) in [(&mut r0, 0.0), (&mut rh, 0.5), (&mut r1, 1.0)] {
                r.height[c][l] = start[c][l] + s * (end[c][l] - start[c][l]);
                r.rate[c][l] = rate;
            }
        }
    }
    let stage = |h: &Lanes<L>, k: &LaneState<L>| {
        let mut y = *xs;
        for i in 0..STATE_DIM {
            for l in 0..L {
                y[i][l] = xs[i][l] + h[l] * k[i][l];
            }
        }
        y
    };
    let k1 = derivative_lanes(p, xs, &r0, &us);
    let k2 = derivative_lanes(p, &stage(&half, &k1), &rh, &us);
    let k3 = derivative_lanes(p, &stage(&half, &k2), &rh, &us);
    let k4 = derivative_lanes(p, &stage(&dt, &k3), &r1, &us);
    for i in 0..STATE_DIM {
        for l in 0..L {
            xs[i][l] += dt[l] / 6.0 * (k1[i][l] + 2.0 * k2[i][l] + 2.0 * k3[i][l] + k4[i][l]);
        }
    }
}

/// The measured outputs of the car at one instant (paper eq. 11, corrected).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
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
    let [o] = outputs_lanes(&LaneParams::gather([p]), &[*x], &[*road], [u]);
    o
}

/// [`outputs`] of `L` cars, lane `l` bit for bit `outputs(p[l], &x[l], &road[l], u[l])`.
#[inline(always)]
pub fn outputs_lanes<const L: usize>(
    p: &LaneParams<L>,
    x: &[State; L],
    road: &[RoadInput; L],
    u: [[f64; 2]; L],
) -> [Outputs; L] {
    let r = LaneRoad {
        height: axles_in_lanes(road.map(|r| r.height)),
        rate: axles_in_lanes(road.map(|r| r.rate)),
    };
    let out = outputs_in_lanes(p, &to_lanes(x), &r, axles_in_lanes(u));
    std::array::from_fn(|l| out.lane(l))
}

/// [`Outputs`] per lane.
#[derive(Debug, Clone, Copy)]
pub struct LaneOutputs<const L: usize> {
    /// Body heave acceleration, m/s².
    pub body_acc: Lanes<L>,
    /// Body pitch acceleration, rad/s².
    pub pitch_acc: Lanes<L>,
    /// Suspension deflection `[front, rear]`, m.
    pub deflection: [Lanes<L>; 2],
    /// Suspension deflection rate `[front, rear]`, m/s.
    pub deflection_rate: [Lanes<L>; 2],
    /// Dynamic tire load `[front, rear]`, N.
    pub tire_load: [Lanes<L>; 2],
}

impl<const L: usize> LaneOutputs<L> {
    /// The outputs of lane `l`.
    #[inline(always)]
    pub fn lane(&self, l: usize) -> Outputs {
        Outputs {
            body_acc: self.body_acc[l],
            pitch_acc: self.pitch_acc[l],
            deflection: self.deflection.map(|v| v[l]),
            deflection_rate: self.deflection_rate.map(|v| v[l]),
            tire_load: self.tire_load.map(|v| v[l]),
        }
    }

    /// Lane `l` from `o[l]`.
    #[inline(always)]
    pub fn gather(o: [&Outputs; L]) -> Self {
        LaneOutputs {
            body_acc: o.map(|o| o.body_acc),
            pitch_acc: o.map(|o| o.pitch_acc),
            deflection: axles_in_lanes(o.map(|o| o.deflection)),
            deflection_rate: axles_in_lanes(o.map(|o| o.deflection_rate)),
            tire_load: axles_in_lanes(o.map(|o| o.tire_load)),
        }
    }
}

impl From<&Outputs> for LaneOutputs<1> {
    #[inline(always)]
    fn from(o: &Outputs) -> Self {
        LaneOutputs::gather([o])
    }
}

/// [`outputs_lanes`] with everything in lanes (forces `[axle][lane]`).
#[inline(always)]
pub fn outputs_in_lanes<const L: usize>(
    p: &LaneParams<L>,
    xs: &LaneState<L>,
    road: &LaneRoad<L>,
    us: [Lanes<L>; 2],
) -> LaneOutputs<L> {
    let dx = derivative_lanes(p, xs, road, &us);
    let (deflection, deflection_rate) = deflection_lanes(p, xs);
    let tire_load = tire_load_lanes(p, xs, road);
    LaneOutputs {
        body_acc: dx[HEAVE_RATE],
        pitch_acc: dx[PITCH_RATE],
        deflection,
        deflection_rate,
        tire_load,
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
