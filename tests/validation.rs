//! Input validation at the crate boundary: parameters, car construction, faults and roads are
//! rejected with an error naming the offending field, never a panic or a silent NaN.
use std::sync::Arc;

use halfcar::error::Error;
use halfcar::model::car::Car;
use halfcar::model::fault::{ActuatorFault, Fault, FaultKind};
use halfcar::model::params::{Params, NUMERIC_FIELDS};
use halfcar::model::plant::STATE_DIM;
use halfcar::model::road::{iso_class_roughness, RoadSpec};
use proptest::prelude::*;

const DT: f64 = 1e-3;

fn field_of(err: &Error) -> &str {
    match err {
        Error::OutOfRange { field, .. } | Error::Invalid { field, .. } | Error::Numerical { field, .. } => {
            field
        }
    }
}

fn flat() -> RoadSpec {
    RoadSpec::Flat { speed_mps: 20.0 }
}

fn profile(front: Vec<f64>, rear: Option<Vec<f64>>) -> RoadSpec {
    RoadSpec::Profile { front: Arc::from(front), rear: rear.map(Arc::from), dt: DT, speed_mps: 10.0 }
}

/// Zero, negative, NaN and infinite masses are rejected by `Params::set`, naming the field, and
/// the parameters stay unchanged.
#[test]
fn params_set_rejects_bad_masses_and_leaves_params_unchanged() {
    for name in ["body_mass", "pitch_inertia", "unsprung_mass_front", "unsprung_mass_rear"] {
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let mut p = Params::default();
            let err = p.set(name, bad).unwrap_err();
            assert_eq!(field_of(&err), name, "{err}");
            assert!(err.to_string().contains(name), "{err}");
            assert_eq!(p, Params::default(), "{name} = {bad} changed the params");
        }
    }
}

/// Every numeric field rejects NaN (even those allowed to be zero), naming itself.
#[test]
fn params_set_rejects_nan_everywhere() {
    for &name in NUMERIC_FIELDS {
        let mut p = Params::default();
        let err = p.set(name, f64::NAN).unwrap_err();
        assert_eq!(field_of(&err), name, "{err}");
        assert_eq!(p, Params::default());
    }
}

/// Non-negative fields accept 0 but reject negatives; strictly positive ones reject 0.
#[test]
fn params_set_ranges() {
    for name in ["ksn_front", "cs_rear", "csn_front", "ct_rear", "actuator_tau", "gravity"] {
        let mut p = Params::default();
        p.set(name, 0.0).unwrap();
        assert_eq!(p.get(name).unwrap(), 0.0);
        let err = p.set(name, -1e-3).unwrap_err();
        assert_eq!(field_of(&err), name);
        assert_eq!(p.get(name).unwrap(), 0.0);
    }
    for name in ["a", "b", "ks_front", "kt_rear", "force_limit", "travel_limit", "actuator_rate_limit"] {
        let mut p = Params::default();
        assert_eq!(field_of(&p.set(name, 0.0).unwrap_err()), name);
        assert_eq!(p, Params::default());
    }
    let mut p = Params::default();
    p.set("actuator_rate_limit", f64::INFINITY).unwrap();
    p.set("body_mass", 750.0).unwrap();
    assert_eq!(p.body_mass, 750.0);
    assert_eq!(p.get("body_mass").unwrap(), 750.0);
}

/// An unknown field name is an error that names it, and nothing changes.
#[test]
fn params_set_unknown_field() {
    let mut p = Params::default();
    let err = p.set("bodymass", 1.0).unwrap_err();
    assert!(err.to_string().contains("bodymass"), "{err}");
    assert!(matches!(err, Error::Invalid { ref value, .. } if value == "bodymass"), "{err:?}");
    assert_eq!(p, Params::default());
    assert!(p.get("nope").is_err());
}

/// `Car::new` rejects a non-positive or non-finite plant step, and invalid parameters.
#[test]
fn car_new_rejects_bad_dt_and_params() {
    for dt in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
        let err = Car::new(Params::default(), &flat(), Fault::default(), dt, 0).unwrap_err();
        assert_eq!(field_of(&err), "dt", "dt = {dt}: {err}");
    }
    let bad = Params { unsprung_mass_rear: -50.0, ..Params::default() };
    let err = Car::new(bad, &flat(), Fault::default(), DT, 0).unwrap_err();
    assert_eq!(field_of(&err), "unsprung_mass_rear");
    assert!(Car::new(Params::default(), &flat(), Fault::default(), DT, 0).is_ok());
}

fn gain(effectiveness: f64, onset_s: f64) -> ActuatorFault {
    ActuatorFault { kind: FaultKind::Gain { effectiveness }, onset_s }
}

/// Faults reject effectiveness outside [0, 1], negative or NaN onset, bad intermittent period
/// and duty, non-finite bias; the error names axle and field; `Car::new` and `set_fault` refuse.
#[test]
fn fault_validation() {
    let ok = Fault { front: gain(0.0, 0.0), rear: gain(1.0, 3.0) };
    ok.validate().unwrap();
    let cases: Vec<(Fault, &str)> = vec![
        (Fault { front: gain(1.5, 0.0), ..Fault::default() }, "front.effectiveness"),
        (Fault { rear: gain(-0.1, 0.0), ..Fault::default() }, "rear.effectiveness"),
        (Fault { front: gain(f64::NAN, 0.0), ..Fault::default() }, "front.effectiveness"),
        (Fault { rear: gain(0.5, -1.0), ..Fault::default() }, "rear.onset"),
        (
            Fault { front: ActuatorFault { kind: FaultKind::Dead, onset_s: f64::NAN }, ..Fault::default() },
            "front.onset",
        ),
        (
            Fault {
                front: ActuatorFault { kind: FaultKind::Bias { force_n: f64::INFINITY }, onset_s: 0.0 },
                ..Fault::default()
            },
            "front.bias_n",
        ),
        (
            Fault {
                rear: ActuatorFault {
                    kind: FaultKind::Intermittent { period_s: 0.0, duty: 0.5, effectiveness: 0.5 },
                    onset_s: 0.0,
                },
                ..Fault::default()
            },
            "rear.period",
        ),
        (
            Fault {
                rear: ActuatorFault {
                    kind: FaultKind::Intermittent { period_s: 1.0, duty: 0.0, effectiveness: 0.5 },
                    onset_s: 0.0,
                },
                ..Fault::default()
            },
            "rear.duty",
        ),
        (
            Fault {
                front: ActuatorFault {
                    kind: FaultKind::Intermittent { period_s: 1.0, duty: 0.5, effectiveness: 2.0 },
                    onset_s: 0.0,
                },
                ..Fault::default()
            },
            "front.effectiveness",
        ),
    ];
    let mut car = Car::new(Params::default(), &flat(), ok, DT, 0).unwrap();
    for (fault, field) in cases {
        let err = fault.validate().unwrap_err();
        assert_eq!(field_of(&err), field, "{fault:?}: {err}");
        assert_eq!(field_of(&Car::new(Params::default(), &flat(), fault, DT, 0).unwrap_err()), field);
        assert!(car.set_fault(fault).is_err());
        assert_eq!(*car.fault(), ok, "a rejected fault replaced the old one");
    }
}

/// Road specs reject non-finite samples (naming the index), too-short profiles, mismatched rear
/// length, unknown ISO class, non-positive speed or roughness.
#[test]
fn road_validation() {
    let err = profile(vec![0.0, 0.1, 0.2, f64::NAN, 0.0], None).validate().unwrap_err();
    assert_eq!(field_of(&err), "front[3]", "{err}");
    let err = profile(vec![0.0; 5], Some(vec![0.0, f64::INFINITY, 0.0, 0.0, 0.0])).validate().unwrap_err();
    assert_eq!(field_of(&err), "rear[1]", "{err}");
    for short in [vec![], vec![0.0]] {
        assert_eq!(field_of(&profile(short, None).validate().unwrap_err()), "front");
    }
    let err = profile(vec![0.0; 5], Some(vec![0.0; 4])).validate().unwrap_err();
    assert_eq!(field_of(&err), "rear", "{err}");
    assert!(profile(vec![0.0; 5], Some(vec![0.0; 5])).validate().is_ok());

    for class in ["Z", "", "BB", "I", "1"] {
        let err = RoadSpec::iso8608(class, 20.0).unwrap_err();
        assert_eq!(field_of(&err), "road_class", "{class:?}: {err}");
        assert!(iso_class_roughness(class).is_err());
    }
    for (class, gd) in [("A", 16e-6), ("b", 64e-6), (" H ", 262144e-6)] {
        assert_eq!(iso_class_roughness(class).unwrap(), gd);
    }
    for v in [0.0, -5.0, f64::NAN] {
        assert_eq!(field_of(&RoadSpec::iso8608("B", v).unwrap_err()), "speed_mps");
        assert_eq!(field_of(&RoadSpec::Flat { speed_mps: v }.validate().unwrap_err()), "speed_mps");
    }
    let iso = RoadSpec::Iso8608 { roughness: -1.0, speed_mps: 10.0, n0: 0.1, n00: 0.011, two_sided: false };
    assert_eq!(field_of(&iso.validate().unwrap_err()), "roughness");
    let bump = RoadSpec::Bump { height_m: 0.1, length_m: 0.0, start_s: 0.0, speed_mps: 10.0 };
    assert_eq!(field_of(&bump.validate().unwrap_err()), "length_m");
    let lit = RoadSpec::Literal { roughness: 64e-6, f0_hz: 0.0, speed_mps: 10.0 };
    assert_eq!(field_of(&lit.validate().unwrap_err()), "f0_hz");
    // Car::new refuses an invalid road too.
    let err = Car::new(Params::default(), &profile(vec![0.0], None), Fault::default(), DT, 0).unwrap_err();
    assert_eq!(field_of(&err), "front");
}

/// `check_covers` accepts a profile at least as long as the run and rejects a shorter one;
/// generated roads cover any duration.
#[test]
fn check_covers_profile_duration() {
    let one_second = profile(vec![0.0; 1001], None);
    assert!((one_second.duration() - 1.0).abs() < 1e-12);
    assert!(one_second.check_covers(1.0).is_ok());
    assert!(one_second.check_covers(0.5).is_ok());
    let err = one_second.check_covers(1.5).unwrap_err();
    assert!(err.to_string().contains("duration"), "{err}");
    assert!(one_second.check_covers(1.0 + 1e-6).is_err());
    assert!(RoadSpec::iso8608("B", 20.0).unwrap().check_covers(1e6).is_ok());
    assert!(flat().check_covers(1e9).is_ok());
}

/// An empty (unvalidated) profile covers nothing: `check_covers` must return an error rather
/// than panic or claim an astronomically long road.
#[test]
fn check_covers_rejects_empty_profile() {
    let empty = profile(vec![], None);
    let result = std::panic::catch_unwind(|| empty.check_covers(1.0));
    assert!(matches!(result, Ok(Err(_))), "check_covers on an empty profile: {result:?}");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, failure_persistence: None, ..ProptestConfig::default() })]

    /// Any finite positive masses and stiffnesses (and non-negative damping) validate, are
    /// accepted field by field by `set`, and keep a car at rest on a flat road exactly at rest,
    /// while a bump leaves the state finite.
    #[test]
    fn positive_parameters_validate_and_stay_finite(
        body_mass in 100.0..3000.0f64,
        pitch_inertia in 100.0..6000.0f64,
        mu_f in 10.0..200.0f64,
        mu_r in 10.0..200.0f64,
        a in 0.5..2.0f64,
        b in 0.5..2.0f64,
        ks_f in 1e3..1e5f64,
        ks_r in 1e3..1e5f64,
        ksn in 0.0..1e6f64,
        cs in 0.0..5000.0f64,
        csn in 0.0..2000.0f64,
        kt in 5e4..1e6f64,
        ct in 0.0..1000.0f64,
    ) {
        let p = Params {
            body_mass, pitch_inertia, unsprung_mass_front: mu_f, unsprung_mass_rear: mu_r, a, b,
            ks_front: ks_f, ks_rear: ks_r, ksn_front: ksn, ksn_rear: ksn, cs_front: cs, cs_rear: cs,
            csn_front: csn, csn_rear: csn, kt_front: kt, kt_rear: kt, ct_front: ct, ct_rear: ct,
            ..Params::default()
        };
        prop_assert!(p.validate().is_ok());
        let mut q = Params::default();
        for &name in NUMERIC_FIELDS {
            prop_assert!(q.set(name, p.get(name).unwrap()).is_ok(), "set {}", name);
        }
        prop_assert_eq!(&q, &p);
        let mut car = Car::new(p.clone(), &flat(), Fault::default(), DT, 1).unwrap();
        for _ in 0..500 {
            car.step([0.0; 2]);
        }
        prop_assert_eq!(*car.state(), [0.0; STATE_DIM]);
        let bump = RoadSpec::Bump { height_m: 0.05, length_m: 2.0, start_s: 0.05, speed_mps: 15.0 };
        let mut car = Car::new(p, &bump, Fault::default(), DT, 1).unwrap();
        for _ in 0..1000 {
            car.step([500.0, -500.0]);
        }
        prop_assert!(car.is_finite(), "state {:?}", car.state());
    }
}
