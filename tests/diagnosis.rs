//! The reference fault detector and `lqg_ftc`: the force the sensors imply, the estimates on
//! analytic faults (constant bias, dead, stuck at a known force), no alarm on healthy cars,
//! `lqg_ftc` = `lqg` until an alarm, and snapshot continuation mid-estimate.
use halfcar::control::{Controller, ControllerConfig, ControllerKind};
use halfcar::diagnosis::{force_from_sensors, kind, DiagnosisParams, FaultDetector};
use halfcar::model::car::Car;
use halfcar::model::fault::{ActuatorFault, Fault, FaultKind};
use halfcar::model::params::Params;
use halfcar::model::road::RoadSpec;
use halfcar::snapshot::{decode, encode};

const DT: f64 = 1e-3;
/// Plant steps per control period (10 ms).
const STEPS: usize = 10;

fn car(road: &RoadSpec, fault: Fault, seed: u64) -> Car {
    Car::new(Params::default(), road, fault, DT, seed).unwrap()
}

fn front(kind: FaultKind, onset_s: f64) -> Fault {
    Fault { front: ActuatorFault { kind, onset_s }, rear: ActuatorFault::default() }
}

fn rear(kind: FaultKind, onset_s: f64) -> Fault {
    Fault { front: ActuatorFault::default(), rear: ActuatorFault { kind, onset_s } }
}

/// A varying command (N) for control period `k`, different front and rear.
fn command(k: usize) -> [f64; 2] {
    let t = k as f64 * 0.01;
    [400.0 * (2.1 * t).sin() + 150.0 * (9.0 * t).cos(), -300.0 * (3.3 * t).cos() + 80.0 * (13.0 * t).sin()]
}

/// Drive `car` for `periods` control periods under `cmd(k)`, the detector taking in each period.
fn detect(car: &mut Car, periods: usize, cmd: impl Fn(usize) -> [f64; 2]) -> FaultDetector {
    let mut d = FaultDetector::new(DiagnosisParams::default()).unwrap();
    for k in 0..periods {
        d.update(car, STEPS);
        for _ in 0..STEPS {
            car.step(cmd(k));
        }
    }
    d.update(car, STEPS);
    d
}

/// The body's equations of motion with the measured accelerations, deflections and rates give
/// the delivered forces (a bias front, a loss of effectiveness rear, commands near the limit) to
/// rounding on a rough road.
#[test]
fn sensors_give_the_delivered_forces() {
    let fault = Fault {
        front: ActuatorFault { kind: FaultKind::Bias { force_n: -700.0 }, onset_s: 0.3 },
        rear: ActuatorFault { kind: FaultKind::Gain { effectiveness: 0.4 }, onset_s: 0.6 },
    };
    let mut c = car(&RoadSpec::iso8608("D", 100.0 / 3.6).unwrap(), fault, 7);
    let mut worst: f64 = 0.0;
    for k in 0..3000 {
        let rec = *c.step(command(k / 10).map(|v| 6.0 * v));
        let f = force_from_sensors(&c);
        for (got, delivered) in f.iter().zip(rec.force) {
            worst = worst.max((got - delivered).abs());
        }
    }
    println!("largest reconstruction error: {worst:.3e} N");
    assert!(worst < 1e-6, "{worst} N");
}

#[test]
fn a_constant_bias_is_found_and_estimated() {
    let mut c =
        car(&RoadSpec::iso8608("B", 60.0 / 3.6).unwrap(), front(FaultKind::Bias { force_n: 300.0 }, 1.0), 1);
    let d = detect(&mut c, 200, command).diagnosis();
    assert!(d[0].alarm && d[0].kind == kind::BIAS, "{:?}", d[0]);
    assert!((d[0].effectiveness - 1.0).abs() < 1e-3 && (d[0].offset_n - 300.0).abs() < 1.0, "{:?}", d[0]);
    assert!(!d[1].alarm && d[1].kind == kind::NONE, "the healthy rear: {:?}", d[1]);
}

#[test]
fn a_dead_actuator_is_found_and_estimated() {
    let mut c = car(&RoadSpec::iso8608("C", 80.0 / 3.6).unwrap(), rear(FaultKind::Dead, 0.5), 2);
    let d = detect(&mut c, 150, command).diagnosis();
    assert!(d[1].alarm && d[1].kind == kind::DEAD, "{:?}", d[1]);
    assert!(d[1].effectiveness.abs() < 1e-3 && d[1].offset_n.abs() < 1.0, "{:?}", d[1]);
    assert!(!d[0].alarm, "{:?}", d[0]);
}

/// A stuck actuator at a known force: 400 N held before the onset, whatever is commanded after.
#[test]
fn a_stuck_actuator_is_found_at_its_force() {
    let mut c = car(&RoadSpec::iso8608("B", 60.0 / 3.6).unwrap(), front(FaultKind::Stuck, 1.0), 3);
    let cmd = |k: usize| if k < 100 { [400.0, command(k)[1]] } else { command(k) };
    let d = detect(&mut c, 250, cmd).diagnosis();
    assert_eq!(c.frozen_forces()[0], Some(400.0));
    assert!(d[0].alarm && d[0].kind == kind::STUCK, "{:?}", d[0]);
    assert!(d[0].effectiveness.abs() < 1e-3 && (d[0].offset_n - 400.0).abs() < 1.0, "{:?}", d[0]);
}

/// A loss of effectiveness and an intermittent fault are told apart (the second recovers).
#[test]
fn gain_and_intermittent_are_told_apart() {
    let road = RoadSpec::iso8608("B", 60.0 / 3.6).unwrap();
    let mut c = car(&road, front(FaultKind::Gain { effectiveness: 0.5 }, 0.5), 4);
    let d = detect(&mut c, 300, command).diagnosis();
    assert!(d[0].kind == kind::GAIN && (d[0].effectiveness - 0.5).abs() < 1e-3, "{:?}", d[0]);
    let flicker = FaultKind::Intermittent { period_s: 1.0, duty: 0.5, effectiveness: 0.0 };
    let mut c = car(&road, front(flicker, 0.5), 4);
    let d = detect(&mut c, 300, command).diagnosis();
    assert_eq!(d[0].kind, kind::INTERMITTENT, "{:?}", d[0]);
}

/// No alarm on healthy cars on rough roads at speed (60 s each).
#[test]
fn healthy_cars_raise_no_alarm() {
    for (class, kmh) in [("B", 40.0), ("D", 120.0)] {
        let mut c = car(&RoadSpec::iso8608(class, kmh / 3.6).unwrap(), Fault::default(), 5);
        let d = detect(&mut c, 6000, command).diagnosis();
        assert!(d.iter().all(|a| !a.alarm && a.kind == kind::NONE), "{class} at {kmh} km/h: {d:?}");
    }
}

/// Run `controller` on `car` for `periods` control periods; the commands.
fn drive(controller: &mut dyn Controller, car: &mut Car, periods: usize) -> Vec<[f64; 2]> {
    (0..periods)
        .map(|_| {
            let u = controller.command(car);
            for _ in 0..STEPS {
                car.step(u);
            }
            u
        })
        .collect()
}

fn build(kind: ControllerKind) -> Box<dyn Controller> {
    ControllerConfig::defaults(kind).build(STEPS as f64 * DT).unwrap()
}

/// Until an alarm `lqg_ftc` commands what `lqg` commands, bit for bit (on a healthy car: for the
/// whole run); after a bias's alarm it commands otherwise, and its diagnosis says why.
#[test]
fn lqg_ftc_is_lqg_until_an_alarm() {
    let road = RoadSpec::iso8608("C", 60.0 / 3.6).unwrap();
    let mut a = car(&road, Fault::default(), 9);
    let mut b = a.clone();
    assert_eq!(
        drive(&mut *build(ControllerKind::LqgFtc), &mut a, 500),
        drive(&mut *build(ControllerKind::Lqg), &mut b, 500)
    );
    let fault = front(FaultKind::Bias { force_n: 400.0 }, 1.0);
    let (mut a, mut b) = (car(&road, fault, 9), car(&road, fault, 9));
    let mut ftc = build(ControllerKind::LqgFtc);
    let (ua, ub) = (drive(&mut *ftc, &mut a, 300), drive(&mut *build(ControllerKind::Lqg), &mut b, 300));
    assert_eq!(ua[..101], ub[..101], "the same until the period after the onset");
    assert_ne!(ua[102..], ub[102..]);
    let d = ftc.diagnosis().unwrap();
    assert!(d[0].alarm && d[0].kind == kind::BIAS && (d[0].offset_n - 400.0).abs() < 1.0, "{d:?}");
}

/// A snapshot of `lqg_ftc` taken after the alarm, while its estimates still settle, restored into
/// a fresh controller, continues bit for bit.
#[test]
fn lqg_ftc_continues_from_a_snapshot_mid_estimate() {
    let road = RoadSpec::iso8608("B", 60.0 / 3.6).unwrap();
    let fault = Fault {
        front: ActuatorFault { kind: FaultKind::Gain { effectiveness: 0.6 }, onset_s: 1.0 },
        rear: ActuatorFault { kind: FaultKind::Stuck, onset_s: 1.2 },
    };
    let mut c = car(&road, fault, 11);
    let mut ftc = build(ControllerKind::LqgFtc);
    drive(&mut *ftc, &mut c, 125);
    assert!(ftc.diagnosis().unwrap()[0].alarm, "the front's alarm is up");
    let bytes = encode(&ftc.snapshot()).unwrap();
    let mut restored = build(ControllerKind::LqgFtc);
    restored.restore(decode(&bytes).unwrap()).unwrap();
    let mut c2 = c.clone();
    assert_eq!(drive(&mut *ftc, &mut c, 200), drive(&mut *restored, &mut c2, 200));
    assert_eq!(ftc.diagnosis(), restored.diagnosis());
    let wrong = encode(&build(ControllerKind::Lqg).snapshot()).unwrap();
    assert!(restored.restore(decode(&wrong).unwrap()).is_err(), "an lqg snapshot is refused");
}

/// On an on/off fault `lqg_ftc` keeps commanding the actuator while it delivers nothing (the
/// probe), so that it sees it come back: after the first cycle its estimate of the front's
/// effectiveness follows each switch within a few control periods (the fault's own phases).
#[test]
fn lqg_ftc_follows_an_intermittent_actuator() {
    let road = RoadSpec::iso8608("B", 60.0 / 3.6).unwrap();
    let flicker = FaultKind::Intermittent { period_s: 1.0, duty: 0.5, effectiveness: 0.0 };
    let fault = front(flicker, 1.0);
    let mut c = car(&road, fault, 3);
    let mut ftc = build(ControllerKind::LqgFtc);
    let (mut off_commands, mut wrong) = (0.0_f64, 0);
    for _ in 0..500 {
        let u = ftc.command(&c);
        let t = c.time();
        if fault.front.effectiveness(t) == 0.0 {
            off_commands = off_commands.max(u[0].abs());
        }
        // From the second cycle on, 5 periods after each switch, the estimate (of the period
        // just driven) matches the phase.
        let since_switch = ((t - 1.0) % 0.5 + 1e-9) % 0.5;
        if t > 2.0 && since_switch > 0.05 {
            let d = ftc.diagnosis().unwrap()[0];
            if (d.effectiveness - fault.front.effectiveness(t - 0.005)).abs() > 0.2 {
                wrong += 1;
            }
        }
        for _ in 0..STEPS {
            c.step(u);
        }
    }
    let d = ftc.diagnosis().unwrap()[0];
    assert_eq!(d.kind, kind::INTERMITTENT, "{d:?}");
    assert!(off_commands > 50.0, "the silent actuator is probed: largest command {off_commands} N");
    assert_eq!(wrong, 0, "periods whose estimate missed the phase");
}
