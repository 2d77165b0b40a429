//! The LQR yardsticks: the Riccati solver on systems with a known solution; the earlier
//! independent-road design (residual, gain, redesign, command); the road-register design of
//! `lqr` (its Riccati equation, gains that read the rear road ahead, preview, faults, redesign).
use approx::assert_relative_eq;
use halfcar::control::lqr::road_register::{self, rear_delay};
use halfcar::control::lqr::{
    dare_residual, design_independent_road as design, solve_dare, Lqr, LqrIndependentRoad, LqrKnows,
    LqrParams, RegisterSpec, LQR_STATES,
};
use halfcar::control::{Controller, ControllerConfig, ControllerKind};
use halfcar::error::Error;
use halfcar::metrics::cost::RewardWeights;
use halfcar::model::car::Car;
use halfcar::model::fault::Fault;
use halfcar::model::params::Params;
use halfcar::model::road::{RoadSpec, ISO_N00};
use nalgebra::{DMatrix, SVector};

fn scalar(v: f64) -> DMatrix<f64> {
    DMatrix::from_element(1, 1, v)
}

/// The positive root of the scalar DARE `P = a²P − (aPb + n)²/(r + b²P) + q`: with the cross term
/// removed (`ā = a − bn/r`, `q̄ = q − n²/r`) it is `b²P² + (r − ā²r − q̄b²)P − q̄r = 0`.
fn scalar_dare(a: f64, b: f64, q: f64, r: f64, n: f64) -> f64 {
    let (a, q) = (a - b * n / r, q - n * n / r);
    let c1 = r - a * a * r - q * b * b;
    (-c1 + (c1 * c1 + 4.0 * b * b * q * r).sqrt()) / (2.0 * b * b)
}

#[test]
fn scalar_dare_matches_the_quadratic_root() {
    for (a, b, q, r, n) in [
        (0.9, 1.0, 1.0, 1.0, 0.0),
        (1.2, 0.5, 2.0, 0.1, 0.0), // open-loop unstable
        (0.99, 0.01, 3.0, 1e-4, 1e-3),
        (1.05, 2.0, 0.5, 1.0, -0.3),
    ] {
        let (p, iterations) = solve_dare(&scalar(a), &scalar(b), &scalar(q), &scalar(r), &scalar(n)).unwrap();
        let exact = scalar_dare(a, b, q, r, n);
        assert_relative_eq!(p[(0, 0)], exact, max_relative = 1e-12);
        assert!(iterations < 40, "{iterations}");
        let residual = dare_residual(&scalar(a), &scalar(b), &scalar(q), &scalar(r), &scalar(n), &p);
        assert!(residual < 1e-12, "{residual}");
    }
}

#[test]
fn dare_without_solution_is_a_clear_error() {
    // a = 2 is unstable and b = 0 cannot stabilise it: P grows without bound.
    let err = solve_dare(&scalar(2.0), &scalar(0.0), &scalar(1.0), &scalar(1.0), &scalar(0.0)).unwrap_err();
    assert!(matches!(&err, Error::Numerical { field, .. } if field == "lqr"), "{err}");
    assert!(err.to_string().contains("Riccati"), "{err}");
    let err = solve_dare(&scalar(0.5), &scalar(1.0), &scalar(1.0), &scalar(0.0), &scalar(0.0)).unwrap_err();
    assert!(err.to_string().contains("positive definite"), "{err}");
}

fn dyn_of<const R: usize, const C: usize>(m: &nalgebra::SMatrix<f64, R, C>) -> DMatrix<f64> {
    DMatrix::from_fn(R, C, |i, j| m[(i, j)])
}

#[test]
fn half_car_design_solves_its_riccati_equation() {
    for period in [1e-3, 2e-3, 5e-3, 1e-2] {
        let d = design(&Params::default(), &LqrParams::default(), period).unwrap();
        let residual = dare_residual(
            &dyn_of(&d.ad),
            &dyn_of(&d.bd),
            &dyn_of(&d.qd),
            &dyn_of(&d.rd),
            &dyn_of(&d.nd),
            &dyn_of(&d.p),
        );
        assert!(residual < 1e-9, "period {period}: residual {residual}");
        // The gain is the Riccati gain, the closed loop stable.
        let k = (d.rd + d.bd.transpose() * d.p * d.bd).try_inverse().unwrap()
            * (d.bd.transpose() * d.p * d.ad + d.nd.transpose());
        assert_relative_eq!(k, d.k, max_relative = 1e-9);
        let radius = (d.ad - d.bd * d.k).complex_eigenvalues().iter().map(|l| l.norm()).fold(0.0, f64::max);
        assert!(radius < 1.0);
        // The slowest closed-loop mode is the uncontrollable road, exp(−ω0 T).
        assert_relative_eq!(radius, (-d.omega0 * period).exp(), max_relative = 1e-9);
        assert_relative_eq!(
            d.omega0,
            2.0 * std::f64::consts::PI * ISO_N00 * 60.0 / 3.6,
            max_relative = 1e-12
        );
    }
}

#[test]
fn defaults_are_the_env_reward_weights_and_are_validated() {
    let w = RewardWeights::default();
    assert_eq!(LqrParams::default(), LqrParams::from_reward(&w));
    assert_eq!(LqrParams::default().effort, w.effort);
    for (bad, field) in [
        (LqrParams { effort: 0.0, ..LqrParams::default() }, "lqr_weight_effort"),
        (LqrParams { tire_load: -1.0, ..LqrParams::default() }, "lqr_weight_tire_load"),
        (LqrParams { speed_mps: f64::NAN, ..LqrParams::default() }, "lqr_speed_mps"),
        (LqrParams { effort_scale: 0.0, ..LqrParams::default() }, "lqr_effort_scale"),
        (LqrParams { effort_scale: f64::INFINITY, ..LqrParams::default() }, "lqr_effort_scale"),
    ] {
        assert!(matches!(bad.validate(), Err(Error::OutOfRange { field: f, .. }) if f == field));
    }
}

/// The effort scale survives the env's reward weights and multiplies only the design's effort.
#[test]
fn effort_scale_survives_the_env_reward_and_scales_the_design_effort() {
    let w = RewardWeights { effort: 0.02, body_acc: 3.0, ..RewardWeights::default() };
    let cautious = LqrParams { effort_scale: 50.0, ..LqrParams::default() }.with_reward(&w);
    assert_eq!((cautious.effort_scale, cautious.effort, cautious.body_acc), (50.0, 0.02, 3.0));
    let d = cautious.design_weights();
    assert_eq!(d, [3.0, w.pitch_acc, w.deflection, w.deflection, w.tire_load, w.tire_load, 1.0, 1.0]);
}

fn car(params: Params, speed: f64, seed: u64) -> Car {
    let road = RoadSpec::iso8608("B", speed).unwrap();
    let mut car = Car::new(params, &road, Fault::default(), 1e-3, seed).unwrap();
    for _ in 0..321 {
        car.step([0.0; 2]);
    }
    car
}

fn expected(car: &Car, k: &nalgebra::SMatrix<f64, 2, LQR_STATES>) -> [f64; 2] {
    let (x, road) = (car.state(), car.last().road);
    let z = SVector::<f64, LQR_STATES>::from_fn(|i, _| if i < 8 { x[i] } else { road[i - 8] });
    let u = -(k * z);
    [u[0], u[1]]
}

#[test]
fn controller_commands_minus_k_z_and_redesigns_for_the_car() {
    let period = 2e-3;
    let mut ctrl = ControllerConfig::defaults(ControllerKind::LqrIndependentRoad).build(period).unwrap();
    let base = design(&Params::default(), &LqrParams::default(), period).unwrap();
    let c = car(Params::default(), 60.0 / 3.6, 0);
    let u = ctrl.command(&c);
    assert_eq!(u, expected(&c, &base.k));
    assert!(u[0].abs() > 1.0);

    // Another car (domain randomisation): heavier and at 20 m/s.
    let heavy = Params { body_mass: 700.0, ..Params::default() };
    let c2 = car(heavy.clone(), 20.0, 1);
    let redesigned = design(&heavy, &LqrParams { speed_mps: 20.0, ..LqrParams::default() }, period).unwrap();
    assert_eq!(ctrl.command(&c2), expected(&c2, &redesigned.k));
    assert_ne!(redesigned.k, base.k);
    // And back.
    assert_eq!(ctrl.command(&c), expected(&c, &base.k));

    let mut direct = LqrIndependentRoad::new(LqrParams::default(), period).unwrap();
    assert_eq!(direct.gain(), &base.k);
    ctrl.reset();
    direct.reset();
    assert_eq!(direct.command(&c), ctrl.command(&c));
}

#[test]
fn bad_design_inputs_name_the_field() {
    let err = design(&Params::default(), &LqrParams::default(), 0.0).unwrap_err();
    assert!(err.to_string().contains("control_period"), "{err}");
    let err = ControllerConfig {
        lqr: LqrParams { effort: -1.0, ..LqrParams::default() },
        ..ControllerConfig::defaults(ControllerKind::Lqr)
    }
    .build(1e-3)
    .err()
    .unwrap();
    assert!(err.to_string().contains("lqr_weight_effort"), "{err}");
}

fn register_spec(speed: f64, period_steps: usize) -> RegisterSpec {
    let w = LqrParams { speed_mps: speed, ..LqrParams::default() };
    RegisterSpec::new(&Params::default(), &w, 1e-3, period_steps)
}

#[test]
fn register_design_follows_the_wheelbase_delay() {
    let spec = register_spec(60.0 / 3.6, 10);
    // (a + b)/v = 2.4 m / 16.67 m/s = 0.144 s = 144 plant steps of 1 ms.
    assert_eq!(spec.delay.0, 144);
    assert_eq!(spec.register_len(), 146);
    let d = road_register::design(&spec).unwrap();
    assert_eq!(d.kr.len(), 146);
    // The plant block solves its own Riccati equation.
    assert!(d.iterations < 40);
    // The rear gains are largest where the rear wheel is about to drive (the tail), the entries
    // far from it matter less, but the front road of 0.1 s ago still does: the wheelbase delay
    // is information.
    let norm = |k: [f64; 2]| k[0].hypot(k[1]);
    let tail = norm(d.kr[144]).max(norm(d.kr[145]));
    assert!(tail > 0.0);
    assert!(norm(d.kr[44]) > 1e-3 * tail, "{:?}", d.kr[44]);
    // At half the speed the delay doubles.
    let slow = register_spec(30.0 / 3.6, 10);
    assert_eq!(slow.delay.0, 288);
    assert_eq!(road_register::design(&slow).unwrap().kr.len(), 290);
    assert_eq!(rear_delay(2.4, 60.0 / 3.6, 1e-3).0, 144);
}

#[test]
fn register_design_is_fast_and_scales_to_low_speeds() {
    // 1 m/s: a register of 2402 entries, still solved in O(M).
    let spec = register_spec(1.0, 10);
    let start = std::time::Instant::now();
    let d = road_register::design(&spec).unwrap();
    assert_eq!(d.kr.len(), 2402);
    assert!(d.kr.iter().all(|k| k[0].is_finite() && k[1].is_finite()));
    // Generous bound (a debug build on a loaded machine): the design must not be cubic in M.
    assert!(start.elapsed().as_secs_f64() < 30.0);
}

#[test]
fn dead_actuator_design_does_not_use_it_and_offsets_are_countered() {
    let mut spec = register_spec(60.0 / 3.6, 10);
    let healthy = road_register::design(&spec).unwrap();
    spec.effectiveness = [1.0, 0.0];
    let dead = road_register::design(&spec).unwrap();
    // A dead rear actuator: the rear command costs effort and does nothing: zero gain.
    assert!(dead.kx.row(1).iter().all(|v| v.abs() < 1e-9), "{}", dead.kx);
    assert!(dead.kx.row(0).amax() > 0.0);
    assert_ne!(dead.kx, healthy.kx);
    // A known front bias of +200 N is pushed back by the front actuator.
    let u = healthy.command(&[0.0; 8], |_| 0.0, [200.0, 0.0]);
    assert!(u[0] < -50.0, "{u:?}");
    for bad in [-0.1, 1.5, f64::NAN] {
        spec.effectiveness = [bad, 1.0];
        assert!(road_register::design(&spec).unwrap_err().to_string().contains("effectiveness"));
    }
}

#[test]
fn lqr_reads_the_road_ring_and_preview_reads_ahead() {
    let period = 1e-2;
    let c = car(Params::default(), 60.0 / 3.6, 3);
    let mut lqr = Lqr::new(LqrKnows::Delay, LqrParams::default(), period).unwrap();
    let u = lqr.command(&c);
    let d = lqr.design().unwrap().clone();
    let road = c.road_state();
    assert_eq!(u, d.command(c.state(), |i| road.front_ago(i), [0.0; 2]));
    assert_eq!(d.spec.delay, road.rear_delay());
    // The preview reads the road ahead: the same realisation the car drives next.
    let mut preview = ControllerConfig::defaults(ControllerKind::LqrPreview).build(period).unwrap();
    let up = preview.command(&c);
    let mut ahead = c.clone();
    for _ in 0..100 {
        ahead.step([0.0; 2]);
    }
    let spec = RegisterSpec::new(c.params(), &LqrParams { preview_s: 0.1, ..LqrParams::default() }, 1e-3, 10);
    let dp = road_register::design(&RegisterSpec { delay: road.rear_delay(), ..spec }).unwrap();
    // ρᵢ = f[k + 100 − i]: the first 100 from the car run ahead, the rest from the car's ring.
    let (ring, now) = (ahead.road_state(), c.road_state());
    let rho = |i: usize| if i < 100 { ring.front_ago(i) } else { now.front_ago(i - 100) };
    let expected = dp.command(c.state(), rho, [0.0; 2]);
    assert_relative_eq!(up[0], expected[0], max_relative = 1e-12);
    assert_relative_eq!(up[1], expected[1], max_relative = 1e-12);
    // A preview on a controller that is not lqr_preview is refused, naming the field.
    let err =
        Lqr::new(LqrKnows::Delay, LqrParams { preview_s: 0.1, ..LqrParams::default() }, period).unwrap_err();
    assert!(err.to_string().contains("lqr_preview_s"), "{err}");
    let err = Lqr::new(LqrKnows::Preview, LqrParams { preview_s: -1.0, ..LqrParams::default() }, period)
        .unwrap_err();
    assert!(err.to_string().contains("lqr_preview_s"), "{err}");
}

/// Controllers of cars with equal parameters share one design (one Riccati solve, one copy of
/// the gains); a car with other parameters gets its own; commands are those of a controller
/// designing alone (a design is a pure function of its spec).
#[test]
fn lqr_controllers_share_designs_of_equal_cars() {
    let period = 1e-2;
    let new = || Lqr::new(LqrKnows::Delay, LqrParams::default(), period).unwrap();
    let (mut a, mut b, mut other) = (new(), new(), new());
    let c = car(Params::default(), 60.0 / 3.6, 0);
    let same = car(Params::default(), 60.0 / 3.6, 5);
    let heavy = car(Params { body_mass: 650.0, ..Params::default() }, 60.0 / 3.6, 1);
    let (ua, ub, uo) = (a.command(&c), b.command(&same), other.command(&heavy));
    let (da, db, dother) = (a.design().unwrap(), b.design().unwrap(), other.design().unwrap());
    assert!(std::ptr::eq(da, db), "equal cars share one design");
    assert!(!std::ptr::eq(da, dother), "another car has its own");
    let spec = da.spec.clone();
    let alone = road_register::design(&spec).unwrap();
    assert_eq!((da.kx, &da.kr, da.kb), (alone.kx, &alone.kr, alone.kb));
    let x = c.state();
    let road = c.road_state();
    assert_eq!(ua, alone.command(x, |i| road.front_ago(i), [0.0; 2]));
    assert_eq!(b.command(&same), ub);
    assert_ne!(ua, uo);
}

/// `fosmc_lqr_damper`: each corner's force is the law's at damper weight 0 minus the weight
/// times the passive damper's force, the weight chosen in [0, 1] to come closest to `lqr`'s
/// force; where the best weight lies inside (0, 1) the force is `lqr`'s exactly.
#[test]
fn damper_tracker_commands_the_nearest_force_to_lqr() {
    use halfcar::control::sliding::SlidingModeLaw;
    let period = 1e-2;
    let config = ControllerConfig::defaults(ControllerKind::FosmcLqrDamper);
    let mut tracker = config.build(period).unwrap();
    let mut lqr = Lqr::new(LqrKnows::Delay, config.lqr, period).unwrap();
    let mut law = SlidingModeLaw::new(config.sliding, period).unwrap();
    let road = RoadSpec::iso8608("D", 60.0 / 3.6).unwrap();
    let mut c = Car::new(Params::default(), &road, Fault::default(), 1e-3, 4).unwrap();
    let (mut inside, mut edges) = (0, 0);
    for _ in 0..400 {
        let u = tracker.command(&c);
        let target = lqr.command(&c);
        let (free, d) = law.demand_undamped(&c, config.sliding.gain);
        let w = tracker.damper_weights().unwrap();
        for i in 0..2 {
            assert!((0.0..=1.0).contains(&w[i]), "{w:?}");
            assert_relative_eq!(u[i], free[i] - w[i] * d[i], max_relative = 1e-12, epsilon = 1e-9);
            if w[i] > 0.0 && w[i] < 1.0 {
                assert_relative_eq!(u[i], target[i], max_relative = 1e-9, epsilon = 1e-9);
                inside += 1;
            } else {
                // At an edge the other edge is no nearer to lqr's force.
                let other = free[i] - (1.0 - w[i]) * d[i];
                assert!((u[i] - target[i]).abs() <= (other - target[i]).abs() + 1e-9);
                edges += 1;
            }
        }
        for _ in 0..10 {
            c.step(u);
        }
    }
    assert!(inside > 50 && edges > 50, "inside {inside}, at an edge {edges}");
    assert_eq!(tracker.gains(), config.sliding.gain);
}
