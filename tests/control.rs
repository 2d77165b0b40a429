//! The controller family's parts in isolation: skyhook reference, force split, RBF scheduler,
//! effectiveness/bias estimator, and the Controller trait's contracts.
use approx::assert_relative_eq;
use halfcar::control::ftc::{delivered_force, EffectivenessEstimator, FtcParams};
use halfcar::control::rbf::{RbfGain, RbfParams};
use halfcar::control::reference::SkyhookReference;
use halfcar::control::sliding::{ForceSplit, SlidingModeLaw, SlidingParams};
use halfcar::control::{ControllerConfig, ControllerKind};
use halfcar::model::car::Car;
use halfcar::model::fault::{ActuatorFault, Fault, FaultKind};
use halfcar::model::params::Params;
use halfcar::model::plant::{HEAVE, PITCH, WHEEL_FRONT, WHEEL_REAR};
use halfcar::model::road::RoadSpec;

fn flat_car(fault: Fault, state: [f64; 8]) -> Car {
    let mut car = Car::new(Params::default(), &RoadSpec::Flat { speed_mps: 16.7 }, fault, 1e-3, 0).unwrap();
    car.reset(0, state);
    car
}

fn gain_fault(front: f64, rear: f64) -> Fault {
    let side = |d| ActuatorFault { kind: FaultKind::Gain { effectiveness: d }, onset_s: 0.0 };
    Fault { front: side(front), rear: side(rear) }
}

/// The reference settles on the wheels' heave and pitch: a raised, pitched pair of wheels held
/// still is where the reference comes to rest, with the damping ratio's overshoot only.
#[test]
fn skyhook_reference_settles_on_the_wheels() {
    let mut x = [0.0; 8];
    x[WHEEL_FRONT] = 0.01;
    x[WHEEL_REAR] = 0.03;
    let car = flat_car(Fault::default(), x);
    let mut reference = SkyhookReference::new([1.5, 1.0], 0.7);
    reference.reset(&flat_car(Fault::default(), [0.0; 8]));
    let mut last = Default::default();
    let mut peak: f64 = 0.0;
    for _ in 0..20_000 {
        last = reference.sample_and_advance(&car, 1e-3);
        peak = peak.max(last.position[0]);
    }
    assert_relative_eq!(last.position[0], 0.02, max_relative = 1e-6);
    assert_relative_eq!(last.position[1], 0.02 / 2.4, max_relative = 1e-6);
    // ζ = 0.7 overshoots by exp(−πζ/√(1−ζ²)) = 4.6 %.
    assert!((peak / 0.02 - 1.046).abs() < 0.01, "overshoot {}", peak / 0.02);
}

/// The decoupled split turns a pure heave error into heave alone (no pitch acceleration), and the
/// paper's heave-only split shares the force b/(a+b) : a/(a+b) (eq. 31).
#[test]
fn force_splits() {
    let mut x = [0.0; 8];
    x[HEAVE] = 0.02;
    for split in [ForceSplit::Decoupled, ForceSplit::HeaveOnly] {
        let p = Params { a: 1.0, b: 1.4, ..Params::default() };
        let mut car =
            Car::new(p.clone(), &RoadSpec::Flat { speed_mps: 16.7 }, Fault::default(), 1e-3, 0).unwrap();
        car.reset(0, x);
        let params = SlidingParams { split, damper_cancel: 1.0, ..SlidingParams::default() };
        let mut law = SlidingModeLaw::new(params, 1e-3).unwrap();
        let u = law.demand(&car, [0.5, 0.5]);
        let out = car.step(u).outputs;
        assert!(out.body_acc < 0.0, "the raised body is brought down: {out:?}");
        match split {
            // The springs deflect equally (pure heave): no pitch demand, no pitch acceleration.
            ForceSplit::Decoupled => assert!(out.pitch_acc.abs() < 1e-3 * out.body_acc.abs(), "{out:?}"),
            ForceSplit::HeaveOnly => assert_relative_eq!(u[0] / u[1], p.b / p.a, max_relative = 1e-12),
        }
    }
}

/// The RBF gain stays in [K_min, K_max], rises while |S| is large and, with the weights' leakage,
/// falls back towards K0 once S is back at zero.
#[test]
fn rbf_gain_adapts_within_bounds_and_leaks_back() {
    let params = RbfParams { k_min: 0.1, k_max: 3.0, ..RbfParams::around(0.5, 0.05) };
    let mut rbf = RbfGain::new(params, 0.5).unwrap();
    let mut k = 0.0;
    for _ in 0..2000 {
        k = rbf.update(0.2, 0.0, 0.05);
        assert!((0.1..=3.0).contains(&k));
    }
    assert!(k > 1.0, "gain rose to {k}");
    let high = k;
    for _ in 0..20_000 {
        k = rbf.update(0.0, 0.0, 0.05);
    }
    // The weights leak back; the moved centres and widths keep part of what was learnt.
    assert!(k < 0.5 * high && k > 0.1, "gain {k} after {high}");
    rbf.reset();
    assert_relative_eq!(rbf.gain(), 0.5, max_relative = 1e-12);
}

/// The forces inferred from the accelerometers and deflection sensors are the delivered ones.
#[test]
fn delivered_force_is_observable() {
    let mut car = flat_car(gain_fault(0.5, 0.8), [0.01, 0.0, 0.0, 0.0, 0.0, 0.1, 0.0, 0.0]);
    for k in 0..200 {
        let cmd = [1000.0 * (k as f64 * 0.05).sin(), -700.0];
        let record = *car.step(cmd);
        let observed = delivered_force(&car);
        assert_relative_eq!(observed[0], record.force[0], epsilon = 1e-6);
        assert_relative_eq!(observed[1], record.force[1], epsilon = 1e-6);
    }
}

/// Under δ = (0.5, 0.8) the estimator learns δ and rescales the command so that the delivered
/// force is the desired one; under a bias it learns the bias.
#[test]
fn estimator_learns_effectiveness_and_bias() {
    let bias = |b: f64| ActuatorFault { kind: FaultKind::Bias { force_n: b }, onset_s: 0.0 };
    for (fault, expect_delta, expect_bias) in [
        (gain_fault(0.5, 0.8), [0.5, 0.8], [0.0, 0.0]),
        (Fault { front: bias(200.0), rear: bias(-150.0) }, [1.0, 1.0], [200.0, -150.0]),
    ] {
        let mut car = flat_car(fault, [0.0; 8]);
        let mut est = EffectivenessEstimator::new(FtcParams::default(), 1e-3).unwrap();
        let mut desired = [0.0; 2];
        for k in 0..3000 {
            let t = k as f64 * 1e-3;
            desired = [600.0 * (7.0 * t).sin(), 400.0 * (5.0 * t).cos()];
            let cmd = est.compensate(&car, desired);
            car.step(cmd);
        }
        let limit = car.params().force_limit;
        for i in 0..2 {
            assert_relative_eq!(est.effectiveness()[i], expect_delta[i], epsilon = 5e-3);
            assert_relative_eq!(est.bias(limit)[i], expect_bias[i], epsilon = 2.0);
        }
        let delivered = car.last().force;
        let cmd_now = est.compensate(&car, desired);
        let _ = cmd_now;
        for i in 0..2 {
            assert!((delivered[i] - desired[i]).abs() < 0.02 * 600.0, "{delivered:?} vs {desired:?}");
        }
    }
}

/// Every controller of the family is deterministic, resets to the same behaviour, and keeps its
/// commands finite on a rough road.
#[test]
fn controllers_are_deterministic_and_reset_cleanly() {
    for kind in [
        ControllerKind::Smc,
        ControllerKind::Fosmc,
        ControllerKind::RbfFosmc,
        ControllerKind::RbfFosmcFtc,
        ControllerKind::Lqr,
    ] {
        let road = RoadSpec::iso8608("D", 20.0).unwrap();
        let run = |controller: &mut Box<dyn halfcar::control::Controller>| {
            let mut car = Car::new(Params::default(), &road, Fault::default(), 1e-3, 7).unwrap();
            let mut out = Vec::new();
            for _ in 0..2000 {
                let u = controller.command(&car);
                assert!(u.iter().all(|v| v.is_finite()));
                out.push(u);
                car.step(u);
            }
            out
        };
        let mut controller = ControllerConfig::defaults(kind).build(1e-3).unwrap();
        let first = run(&mut controller);
        controller.reset();
        let second = run(&mut controller);
        assert_eq!(first, second, "{kind:?}");
        assert!(first.iter().any(|u| u[0] != 0.0));
        let _ = (HEAVE, PITCH);
    }
}

/// A controller's sibling (what a reference policy gives its cars after the first) commands bit
/// for bit what a freshly built controller does, whether it is taken from a new controller or
/// from one that has already run; `passive` and `lqr` have none to give.
#[test]
fn siblings_command_what_fresh_controllers_do() {
    let road = RoadSpec::iso8608("E", 25.0).unwrap();
    for kind in [ControllerKind::Fosmc, ControllerKind::RbfFosmc, ControllerKind::RbfFosmcFtc] {
        let cfg = ControllerConfig::defaults(kind);
        let mut used = cfg.build(0.01).unwrap();
        let mut warm = Car::new(Params::default(), &road, gain_fault(0.6, 0.9), 1e-3, 3).unwrap();
        for _ in 0..40 {
            let u = used.command(&warm);
            for _ in 0..10 {
                warm.step(u);
            }
        }
        let mut controllers = [cfg.build(0.01).unwrap(), used.sibling().unwrap(), used.sibling().unwrap()];
        controllers[2] = controllers[1].sibling().unwrap();
        let mut cars: Vec<Car> = (0..3)
            .map(|_| Car::new(Params::default(), &road, gain_fault(0.6, 0.9), 1e-3, 7).unwrap())
            .collect();
        for step in 0..200 {
            let u: Vec<[f64; 2]> = controllers.iter_mut().zip(&cars).map(|(c, car)| c.command(car)).collect();
            for (l, car) in cars.iter_mut().enumerate() {
                assert_eq!(u[l].map(f64::to_bits), u[0].map(f64::to_bits), "{kind:?} copy {l}, step {step}");
                for _ in 0..10 {
                    car.step(u[l]);
                }
            }
        }
    }
    for kind in [ControllerKind::Passive, ControllerKind::Lqr] {
        assert!(ControllerConfig::defaults(kind).build(0.01).unwrap().sibling().is_none(), "{kind:?}");
    }
}
