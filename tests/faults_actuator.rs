//! Actuator faults (gain, bias, stuck, dead, intermittent) and actuator dynamics (saturation,
//! first-order lag, slew-rate limit), observed through `Car::step` records.
use approx::assert_relative_eq;
use halfcar::model::actuator::Actuator;
use halfcar::model::car::{Car, StepRecord};
use halfcar::model::fault::{ActuatorFault, Fault, FaultKind, FaultState};
use halfcar::model::params::Params;
use halfcar::model::road::RoadSpec;

const DT: f64 = 1e-3;
/// Onset between two plant steps, so that "before" and "after" are unambiguous.
const ONSET: f64 = 0.2505;

/// A varying command well inside the force limit, different front and rear.
fn command(k: usize) -> [f64; 2] {
    let t = k as f64 * DT;
    [1500.0 * (2.0 * std::f64::consts::PI * 3.0 * t).sin() + 200.0, -900.0 * (7.0 * t).cos()]
}

/// Drive a car on a flat road for `n` steps with faults `fault` and commands `cmd(k)`.
fn run(params: Params, fault: Fault, n: usize, cmd: impl Fn(usize) -> [f64; 2]) -> Vec<StepRecord> {
    let mut car = Car::new(params, &RoadSpec::Flat { speed_mps: 20.0 }, fault, DT, 0).unwrap();
    (0..n).map(|k| *car.step(cmd(k))).collect()
}

/// Time at the start of the step that produced `r` (the force acts over the step).
fn step_start(r: &StepRecord) -> f64 {
    r.t - DT
}

fn front(kind: FaultKind) -> Fault {
    Fault { front: ActuatorFault { kind, onset_s: ONSET }, rear: ActuatorFault::default() }
}

/// Gain fault: the delivered force is δ·command after the onset and the command before it; the
/// healthy rear actuator is untouched; the record's effectiveness is δ after the onset, 1 before.
#[test]
fn gain_fault_scales_force_after_onset() {
    let delta = 0.35;
    let recs = run(Params::default(), front(FaultKind::Gain { effectiveness: delta }), 600, command);
    let mut after = 0;
    for r in &recs {
        let faulty = step_start(r) >= ONSET;
        let expected = if faulty { delta * r.command[0] } else { r.command[0] };
        assert_relative_eq!(r.force[0], expected, max_relative = 1e-12, epsilon = 1e-9);
        assert_relative_eq!(r.force[1], r.command[1], max_relative = 1e-12, epsilon = 1e-9);
        assert_eq!(r.effectiveness, [if faulty { delta } else { 1.0 }, 1.0]);
        after += faulty as usize;
    }
    assert_eq!(after, 600 - 251);
}

/// Bias fault adds a constant force after the onset.
#[test]
fn bias_fault_adds_constant() {
    let bias = -420.0;
    let recs = run(Params::default(), front(FaultKind::Bias { force_n: bias }), 600, command);
    for r in &recs {
        let faulty = step_start(r) >= ONSET;
        let expected = r.command[0] + if faulty { bias } else { 0.0 };
        assert_relative_eq!(r.force[0], expected, max_relative = 1e-12, epsilon = 1e-9);
        assert_eq!(r.effectiveness[0], 1.0);
    }
}

/// Stuck fault: from the onset the force stays at the value delivered just before it (the
/// previous step's), whatever is commanded at the onset or later: no command can pick it.
#[test]
fn stuck_fault_freezes_force_delivered_before_onset() {
    let recs = run(Params::default(), front(FaultKind::Stuck), 800, command);
    let first = recs.iter().position(|r| step_start(r) >= ONSET).unwrap();
    assert_eq!(first, 251);
    let frozen = recs[first - 1].force[0];
    assert_eq!(frozen, recs[first - 1].command[0], "the previous step's force");
    assert_ne!(recs[first].command[0], frozen, "the onset's command differs from the frozen force");
    let commands: Vec<f64> = recs[first..].iter().map(|r| r.command[0]).collect();
    let spread = commands.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
        - commands.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!(spread > 1000.0, "the later commands must vary");
    for r in &recs[first..] {
        assert_eq!(r.force[0], frozen);
        assert_eq!(r.effectiveness[0], 0.0);
    }
    for r in &recs[..first] {
        assert_relative_eq!(r.force[0], r.command[0], max_relative = 1e-12, epsilon = 1e-9);
    }
}

/// With a lagging actuator a stuck fault freezes the lagged force of the onset instant, not the
/// command: a step command of 2 kN at the onset leaves the force where the lag had it.
#[test]
fn stuck_fault_freezes_lagged_force_not_the_onset_command() {
    let params = Params { actuator_tau: 0.02, ..Params::default() };
    let cmd = |k: usize| if (k as f64) * DT < ONSET { [300.0, 0.0] } else { [2000.0, 0.0] };
    let recs = run(params.clone(), front(FaultKind::Stuck), 400, cmd);
    let healthy = run(params, Fault::default(), 400, cmd);
    let first = recs.iter().position(|r| step_start(r) >= ONSET).unwrap();
    let before = healthy[first - 1].force[0];
    assert!(before > 250.0 && before < 300.0, "the lag had reached {before} N");
    for r in &recs[first..] {
        assert_eq!(r.force[0], before);
    }
    assert!(healthy[399].force[0] > 1900.0, "healthy, the lag follows the command");
}

/// Dead actuator delivers nothing after the onset and reports effectiveness 0.
#[test]
fn dead_fault_gives_zero_force() {
    let recs = run(Params::default(), front(FaultKind::Dead), 600, command);
    for r in &recs {
        if step_start(r) >= ONSET {
            assert_eq!(r.force[0], 0.0);
            assert_eq!(r.effectiveness[0], 0.0);
        } else {
            assert_relative_eq!(r.force[0], r.command[0], max_relative = 1e-12, epsilon = 1e-9);
            assert_eq!(r.effectiveness[0], 1.0);
        }
    }
}

/// Intermittent fault: in each period after the onset the actuator has effectiveness δ for the
/// first `duty` fraction and is healthy for the rest; fractions over 20 periods match duty.
#[test]
fn intermittent_fault_alternates_with_period_and_duty() {
    let (period, duty, delta) = (0.1, 0.3, 0.2);
    let onset = 0.05;
    let fault = Fault {
        front: ActuatorFault {
            kind: FaultKind::Intermittent { period_s: period, duty, effectiveness: delta },
            onset_s: onset,
        },
        rear: ActuatorFault::default(),
    };
    let n = 50 + 2000; // 20 periods after the onset
    let recs = run(Params::default(), fault, n, |_| [1000.0, 500.0]);
    assert!(recs[..50].iter().all(|r| r.effectiveness[0] == 1.0 && (r.force[0] - 1000.0).abs() < 1e-9));
    let mut faulty_total = 0;
    for p in 0..20 {
        let block = &recs[50 + 100 * p..50 + 100 * (p + 1)];
        let faulty: Vec<bool> = block.iter().map(|r| r.effectiveness[0] == delta).collect();
        for (r, &f) in block.iter().zip(&faulty) {
            assert!(f || r.effectiveness[0] == 1.0, "effectiveness {}", r.effectiveness[0]);
            let expected = if f { delta * 1000.0 } else { 1000.0 };
            assert_relative_eq!(r.force[0], expected, max_relative = 1e-12);
        }
        let count = faulty.iter().filter(|&&f| f).count();
        // One contiguous fault window per period, at its start (± one step of float phase
        // jitter at the period boundary), 30 ± 1 steps long.
        let first = faulty.iter().position(|&f| f).unwrap();
        assert!(first <= 1, "period {p}: window starts at step {first}");
        assert!(faulty[first..first + count].iter().all(|&f| f), "period {p}: {faulty:?}");
        assert!((29..=31).contains(&count), "period {p}: {count} faulty steps");
        faulty_total += count;
    }
    let fraction = faulty_total as f64 / 2000.0;
    println!("intermittent: faulty fraction {fraction:.4} (duty {duty})");
    assert!((fraction - duty).abs() < 0.01);
}

/// Healthy actuators report effectiveness 1 whatever the time.
#[test]
fn healthy_effectiveness_is_one() {
    let recs = run(Params::default(), Fault::default(), 300, command);
    assert!(recs.iter().all(|r| r.effectiveness == [1.0, 1.0]));
}

/// Commands beyond ±force_limit are clipped to the limit, inside it they pass unchanged; a bias
/// cannot push the force beyond the limit either.
#[test]
fn saturation_clips_commands() {
    let cmds = [[5000.0, -7000.0], [2999.0, -2999.0], [3000.0, -3001.0], [1e9, -1e9], [10.0, 0.0]];
    let recs = run(Params::default(), Fault::default(), cmds.len(), |k| cmds[k]);
    for (r, c) in recs.iter().zip(cmds) {
        for (f, u) in r.force.iter().zip(c) {
            assert_relative_eq!(*f, u.clamp(-3000.0, 3000.0), max_relative = 1e-12);
        }
        assert_eq!(r.command, c);
    }
    let lim = Params { force_limit: 1200.0, ..Params::default() };
    let fault = Fault {
        front: ActuatorFault { kind: FaultKind::Bias { force_n: 500.0 }, onset_s: 0.0 },
        ..Fault::default()
    };
    let recs = run(lim, fault, 3, |_| [1000.0, -5000.0]);
    for r in recs {
        assert_eq!(r.force, [1200.0, -1200.0]);
    }
}

/// First-order lag: a step command reaches 1 − e⁻¹ = 63.2% after τ (within one step) and
/// approaches the command monotonically.
#[test]
fn first_order_lag_step_response() {
    let tau = 0.02;
    let p = Params { actuator_tau: tau, ..Params::default() };
    let u = 2000.0;
    let recs = run(p.clone(), Fault::default(), 200, |_| [u, -u]);
    let frac: Vec<f64> = recs.iter().map(|r| r.force[0] / u).collect();
    let k63 = frac.iter().position(|&f| f >= 1.0 - (-1.0f64).exp()).unwrap() + 1; // steps taken
    let tau_steps = (tau / DT).round() as usize;
    println!(
        "lag τ = {tau} s: 63.2% reached after {k63} steps (τ/dt = {tau_steps}); f(τ)/u = {:.5}",
        frac[tau_steps - 1]
    );
    assert!(k63.abs_diff(tau_steps) <= 1);
    assert_relative_eq!(frac[tau_steps - 1], 1.0 - (-1.0f64).exp(), max_relative = 1e-3);
    assert!(frac.windows(2).all(|w| w[1] > w[0] && w[1] <= 1.0));
    assert!(frac[0] > 0.0 && frac[0] < 0.1);
    assert_relative_eq!(frac[199], 1.0, max_relative = 1e-3);
    for r in &recs {
        assert_relative_eq!(r.force[1], -r.force[0], max_relative = 1e-12);
    }
    // The same through the bare actuator.
    let mut act = Actuator::default();
    let mut f = 0.0;
    for _ in 0..tau_steps {
        f = act.step(&p, [u, 0.0], DT)[0];
    }
    assert_relative_eq!(f / u, 1.0 - (-1.0f64).exp(), max_relative = 1e-9);
}

/// Slew-rate limit: the force changes by at most rate·dt per step, and does move at that rate.
#[test]
fn rate_limit_bounds_the_slope() {
    let rate = 1e5; // N/s: 100 N per 1 ms step
    let p = Params { actuator_rate_limit: rate, ..Params::default() };
    let cmd = |k: usize| if k < 40 { [2500.0, -1234.0] } else { [-2500.0, 0.0] };
    let recs = run(p, Fault::default(), 120, cmd);
    let mut prev = [0.0; 2];
    let mut at_limit = 0;
    for r in &recs {
        for (f, before) in r.force.iter().zip(prev) {
            let slope = (f - before).abs();
            assert!(slope <= rate * DT * (1.0 + 1e-12), "slope {slope} N per step");
            if (slope - rate * DT).abs() < 1e-9 {
                at_limit += 1;
            }
        }
        prev = r.force;
    }
    assert_relative_eq!(recs[24].force[0], 2500.0, max_relative = 1e-12);
    assert_relative_eq!(recs[9].force[0], 1000.0, max_relative = 1e-12);
    assert_relative_eq!(recs[39].force[1], -1234.0, max_relative = 1e-12);
    assert_relative_eq!(recs[119].force[0], -2500.0, max_relative = 1e-12);
    assert!(at_limit > 60, "{at_limit} steps at the slew limit");
}

/// `FaultState::apply` and `ActuatorFault::effectiveness` agree on every kind: δ for gain and
/// intermittent (while active), 0 for stuck and dead, 1 for bias, healthy and before onset.
#[test]
fn effectiveness_reports_delta_zero_one() {
    let kinds = [
        (FaultKind::None, 1.0),
        (FaultKind::Gain { effectiveness: 0.7 }, 0.7),
        (FaultKind::Bias { force_n: 50.0 }, 1.0),
        (FaultKind::Stuck, 0.0),
        (FaultKind::Dead, 0.0),
        (FaultKind::Intermittent { period_s: 1.0, duty: 0.5, effectiveness: 0.25 }, 0.25),
    ];
    for (kind, eff) in kinds {
        let f = ActuatorFault { kind, onset_s: 2.0 };
        assert_eq!(f.effectiveness(1.999), 1.0, "{kind:?} before onset");
        assert_eq!(f.effectiveness(2.1), eff, "{kind:?} after onset");
        let mut st = FaultState::default();
        assert_eq!(st.apply(&f, 1.0, 800.0, 700.0, 3000.0), 800.0);
        let out = st.apply(&f, 2.1, 800.0, 700.0, 3000.0);
        let expected = match kind {
            FaultKind::Bias { force_n } => 800.0 + force_n,
            FaultKind::Stuck => 700.0,
            _ => eff * 800.0,
        };
        assert_relative_eq!(out, expected, max_relative = 1e-12);
    }
}

/// Stuck fault with onset 0.1 s, then (via `set_fault`) healthy, then a new stuck fault with
/// onset 0.5 s; commands ramp 1 N per step so every instant has its own value.
fn stuck_twice(reset_between: bool) -> (StepRecord, StepRecord) {
    let stuck = |onset_s| Fault {
        front: ActuatorFault { kind: FaultKind::Stuck, onset_s },
        rear: ActuatorFault::default(),
    };
    let mut car =
        Car::new(Params::default(), &RoadSpec::Flat { speed_mps: 20.0 }, stuck(0.1), DT, 0).unwrap();
    for k in 0..300 {
        car.step([k as f64, 0.0]);
    }
    let first = *car.last();
    if reset_between {
        car.reset(0, [0.0; 8]);
        car.set_fault(stuck(0.5)).unwrap();
        for k in 0..700 {
            car.step([k as f64, 0.0]);
        }
    } else {
        car.set_fault(Fault::default()).unwrap();
        for k in 300..400 {
            car.step([k as f64, 0.0]);
        }
        assert_eq!(car.last().force[0], 399.0, "healthy again after set_fault");
        car.set_fault(stuck(0.5)).unwrap();
        for k in 400..700 {
            car.step([k as f64, 0.0]);
        }
    }
    (first, *car.last())
}

/// After `reset`, a stuck actuator freezes at the force delivered just before the new episode's
/// onset (499 N here, the command of the step before the one starting at 0.5 s).
#[test]
fn stuck_value_is_forgotten_on_reset() {
    let (first, second) = stuck_twice(true);
    assert_eq!(first.force[0], 99.0);
    assert_eq!(second.force[0], 499.0);
}

/// A stuck fault installed by `set_fault` freezes at the force just before its own onset
/// (499 N), not at the value frozen by an earlier, already replaced stuck fault (99 N).
#[test]
fn stuck_fault_installed_by_set_fault_freezes_at_its_own_onset() {
    let (first, second) = stuck_twice(false);
    assert_eq!(first.force[0], 99.0);
    assert_eq!(second.force[0], 499.0, "new stuck fault delivered {} N", second.force[0]);
}

proptest::proptest! {
    /// `actuator::clip` is `f64::clamp(x, −limit, limit)` bit for bit for every limit the
    /// parameters allow (`≥ 0`, inf included) and every `x` (NaN and ±inf included).
    #[test]
    fn clip_is_clamp_bit_for_bit(
        x in proptest::prop_oneof![
            proptest::num::f64::ANY,
            proptest::sample::select(vec![f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 0.0, -0.0]),
        ],
        limit in proptest::prop_oneof![0.0f64..1e4, proptest::sample::select(vec![0.0, f64::INFINITY])],
    ) {
        let (got, want) = (halfcar::model::actuator::clip(x, limit), x.clamp(-limit, limit));
        proptest::prop_assert_eq!(got.to_bits(), want.to_bits(), "x = {}, limit = {}", x, limit);
    }
}
