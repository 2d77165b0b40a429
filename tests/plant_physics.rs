//! Physics of the half-car plant: linearised modes, the analytic Jacobian, simulated resonance
//! peaks, energy dissipation, RK4 convergence and determinism.
use std::f64::consts::PI;
use std::sync::Arc;

use approx::assert_relative_eq;
use halfcar::model::car::Car;
use halfcar::model::fault::Fault;
use halfcar::model::linear::{self, Mode};
use halfcar::model::params::{DamperLaw, Params};
use halfcar::model::plant::{self, RoadInput, State, HEAVE, PITCH, STATE_DIM, WHEEL_FRONT};
use halfcar::model::road::RoadSpec;
use halfcar::sim;

const DT: f64 = 1e-3;

fn mode<'a>(modes: &'a [Mode], name: &str) -> &'a Mode {
    modes.iter().find(|m| m.name == name).unwrap_or_else(|| panic!("no mode named {name}: {modes:?}"))
}

/// An asymmetric car (a ≠ b, different corners) so that sign errors cannot hide behind symmetry.
fn asymmetric() -> Params {
    Params {
        a: 1.0,
        b: 1.5,
        unsprung_mass_front: 45.0,
        unsprung_mass_rear: 60.0,
        ks_front: 20_000.0,
        ks_rear: 26_000.0,
        cs_front: 1100.0,
        cs_rear: 1400.0,
        kt_front: 400_000.0,
        kt_rear: 470_000.0,
        ct_front: 150.0,
        ct_rear: 230.0,
        ..Params::default()
    }
}

/// Lightly damped car for the resonance sweeps: cs = 100 N·s/m, no quadratic or tire damping.
fn lightly_damped() -> Params {
    Params {
        cs_front: 100.0,
        cs_rear: 100.0,
        csn_front: 0.0,
        csn_rear: 0.0,
        ct_front: 0.0,
        ct_rear: 0.0,
        ..Params::default()
    }
}

/// The linearised default car has heave ≈ 1.34 Hz, pitch ≈ 0.96 Hz, wheel hop ≈ 15.3 Hz, each
/// mode named after the right coordinate.
#[test]
fn linear_modes_default_frequencies_and_names() {
    let modes = linear::modes(&Params::default());
    println!("modes(default) = {modes:#?}");
    assert_eq!(modes.len(), 4);
    let heave = mode(&modes, "heave");
    let pitch = mode(&modes, "pitch");
    let hop_f = mode(&modes, "wheel_hop_front");
    let hop_r = mode(&modes, "wheel_hop_rear");
    assert_relative_eq!(heave.natural_hz, 1.34, max_relative = 0.03);
    assert_relative_eq!(pitch.natural_hz, 0.96, max_relative = 0.03);
    assert_relative_eq!(hop_f.natural_hz, 15.3, max_relative = 0.03);
    assert_relative_eq!(hop_r.natural_hz, 15.3, max_relative = 0.03);
    // Hand formulas for the symmetric car (body on series spring ks‖kt, wheel on ks + kt).
    let p = Params::default();
    let k_series = p.ks_front * p.kt_front / (p.ks_front + p.kt_front);
    let f_heave = (2.0 * k_series / p.body_mass).sqrt() / (2.0 * PI);
    let f_pitch = (2.0 * k_series * p.a * p.a / p.pitch_inertia).sqrt() / (2.0 * PI);
    let f_hop = ((p.ks_front + p.kt_front) / p.unsprung_mass_front).sqrt() / (2.0 * PI);
    assert_relative_eq!(heave.undamped_hz, f_heave, max_relative = 0.01);
    assert_relative_eq!(pitch.undamped_hz, f_pitch, max_relative = 0.01);
    assert_relative_eq!(hop_f.undamped_hz, f_hop, max_relative = 0.01);
    // Sorted by frequency: pitch < heave < wheel hops; damping ratios of a passenger car.
    assert!(modes.windows(2).all(|w| w[0].undamped_hz <= w[1].undamped_hz));
    assert_eq!(modes[0].name, "pitch");
    assert_eq!(modes[1].name, "heave");
    for m in &modes {
        assert!(m.damping_ratio > 0.05 && m.damping_ratio < 0.6, "{m:?}");
    }
}

/// With a heavier rear wheel the two wheel-hop modes separate and the lower one is named rear.
#[test]
fn linear_modes_names_follow_the_energy_on_an_asymmetric_car() {
    let p = Params { unsprung_mass_rear: 80.0, ..Params::default() };
    let modes = linear::modes(&p);
    println!("modes(m2 = 80 kg) = {modes:#?}");
    let hop_f = mode(&modes, "wheel_hop_front");
    let hop_r = mode(&modes, "wheel_hop_rear");
    let f_front = ((p.ks_front + p.kt_front) / p.unsprung_mass_front).sqrt() / (2.0 * PI);
    let f_rear = ((p.ks_rear + p.kt_rear) / p.unsprung_mass_rear).sqrt() / (2.0 * PI);
    assert_relative_eq!(hop_f.undamped_hz, f_front, max_relative = 0.01);
    assert_relative_eq!(hop_r.undamped_hz, f_rear, max_relative = 0.01);
    assert!(hop_r.natural_hz < hop_f.natural_hz);
    let mut names: Vec<_> = modes.iter().map(|m| m.name).collect();
    names.sort_unstable();
    assert_eq!(names, ["heave", "pitch", "wheel_hop_front", "wheel_hop_rear"]);
}

/// The analytic A, B and E of `linearize` equal central-difference Jacobians of the nonlinear
/// `plant::derivative` at static equilibrium (both for the default and an asymmetric car).
#[test]
fn linearize_matches_numerical_jacobian() {
    for p in [Params::default(), asymmetric()] {
        let lin = linear::linearize(&p);
        let zero_road = RoadInput::default();
        let x0: State = [0.0; STATE_DIM];
        let h = 1e-7;
        let check = |num: f64, ana: f64, scale: f64, what: &str| {
            assert!(
                (num - ana).abs() <= 1e-6 * ana.abs().max(1e-3 * scale),
                "{what}: numerical {num} vs analytic {ana}"
            );
        };
        // A: perturb each state.
        let scale_a = lin.a.amax();
        for j in 0..STATE_DIM {
            let mut xp = x0;
            let mut xm = x0;
            xp[j] += h;
            xm[j] -= h;
            let fp = plant::derivative(&p, &xp, &zero_road, [0.0; 2]);
            let fm = plant::derivative(&p, &xm, &zero_road, [0.0; 2]);
            for i in 0..STATE_DIM {
                check((fp[i] - fm[i]) / (2.0 * h), lin.a[(i, j)], scale_a, &format!("A[{i},{j}]"));
            }
        }
        // B: perturb each actuator force (1 N).
        let scale_b = lin.b.amax();
        for j in 0..2 {
            let mut up = [0.0; 2];
            let mut um = [0.0; 2];
            up[j] = 1.0;
            um[j] = -1.0;
            let fp = plant::derivative(&p, &x0, &zero_road, up);
            let fm = plant::derivative(&p, &x0, &zero_road, um);
            for i in 0..STATE_DIM {
                check((fp[i] - fm[i]) / 2.0, lin.b[(i, j)], scale_b, &format!("B[{i},{j}]"));
            }
        }
        // E: perturb road heights and rates.
        let scale_e = lin.e.amax();
        for j in 0..4 {
            let road = |s: f64| {
                let mut r = RoadInput::default();
                if j < 2 {
                    r.height[j] = s;
                } else {
                    r.rate[j - 2] = s;
                }
                r
            };
            let fp = plant::derivative(&p, &x0, &road(h), [0.0; 2]);
            let fm = plant::derivative(&p, &x0, &road(-h), [0.0; 2]);
            for i in 0..STATE_DIM {
                check((fp[i] - fm[i]) / (2.0 * h), lin.e[(i, j)], scale_e, &format!("E[{i},{j}]"));
            }
        }
    }
}

/// Front/rear sine road shape for the sweeps.
#[derive(Clone, Copy)]
enum Phase {
    InPhase,
    AntiPhase,
}

/// Steady-state amplitude (lock-in at the drive frequency) of `measure(state)` under a sine road
/// of amplitude `amp` at `freq` Hz, after `settle` s, averaged over about `window` s.
fn steady_amplitude(
    p: &Params,
    freq: f64,
    amp: f64,
    phase: Phase,
    settle: f64,
    window: f64,
    measure: fn(&State) -> f64,
) -> f64 {
    let periods = (window * freq).round().max(1.0);
    let n_settle = (settle / DT).round() as usize;
    let n_window = (periods / freq / DT).round() as usize;
    let n = n_settle + n_window + 2;
    let front: Vec<f64> = (0..n).map(|k| amp * (2.0 * PI * freq * k as f64 * DT).sin()).collect();
    let sign = match phase {
        Phase::InPhase => 1.0,
        Phase::AntiPhase => -1.0,
    };
    let rear: Vec<f64> = front.iter().map(|z| sign * z).collect();
    let road =
        RoadSpec::Profile { front: Arc::from(front), rear: Some(Arc::from(rear)), dt: DT, speed_mps: 20.0 };
    let mut car = Car::new(p.clone(), &road, Fault::default(), DT, 0).unwrap();
    for _ in 0..n_settle {
        car.step([0.0; 2]);
    }
    let (mut c, mut s) = (0.0, 0.0);
    for _ in 0..n_window {
        let t = car.step([0.0; 2]).t;
        let y = measure(car.state());
        c += y * (2.0 * PI * freq * t).cos();
        s += y * (2.0 * PI * freq * t).sin();
    }
    2.0 * c.hypot(s) / n_window as f64
}

/// Frequency of the largest response: coarse grid, fine grid around the best, then a parabola
/// through the three best fine points.
fn peak_frequency(lo: f64, hi: f64, coarse: f64, response: impl Fn(f64) -> f64) -> f64 {
    let grid = |a: f64, b: f64, step: f64| -> Vec<(f64, f64)> {
        let n = ((b - a) / step).round() as usize;
        (0..=n).map(|i| a + i as f64 * step).map(|f| (f, response(f))).collect()
    };
    let best = |pts: &[(f64, f64)]| (0..pts.len()).max_by(|&i, &j| pts[i].1.total_cmp(&pts[j].1)).unwrap();
    let c = grid(lo, hi, coarse);
    let ic = best(&c);
    assert!(ic > 0 && ic + 1 < c.len(), "peak at the edge of [{lo}, {hi}]: {c:?}");
    let fine_step = coarse / 10.0;
    let f = grid(c[ic].0 - coarse, c[ic].0 + coarse, fine_step);
    let i = best(&f);
    assert!(i > 0 && i + 1 < f.len(), "fine peak at the edge: {f:?}");
    let (y0, y1, y2) = (f[i - 1].1, f[i].1, f[i + 1].1);
    let shift = 0.5 * (y0 - y2) / (y0 - 2.0 * y1 + y2);
    f[i].0 + shift * fine_step
}

/// In-phase sine road: body heave resonates at the heave mode frequency (within 3%).
#[test]
fn simulated_heave_resonance_matches_heave_mode() {
    let p = lightly_damped();
    let heave = mode(&linear::modes(&p), "heave").natural_hz;
    let peak = peak_frequency(0.9, 1.9, 0.1, |f| {
        steady_amplitude(&p, f, 5e-4, Phase::InPhase, 35.0, 10.0, |x| x[HEAVE])
    });
    println!("heave: simulated peak {peak:.4} Hz, linear mode {heave:.4} Hz");
    assert_relative_eq!(peak, heave, max_relative = 0.03);
}

/// Anti-phase sine road: body pitch resonates at the pitch mode frequency (within 3%), and the
/// symmetric car's heave is not excited.
#[test]
fn simulated_pitch_resonance_matches_pitch_mode() {
    let p = lightly_damped();
    let pitch = mode(&linear::modes(&p), "pitch").natural_hz;
    let peak = peak_frequency(0.6, 1.4, 0.1, |f| {
        steady_amplitude(&p, f, 5e-4, Phase::AntiPhase, 60.0, 12.0, |x| x[PITCH])
    });
    println!("pitch: simulated peak {peak:.4} Hz, linear mode {pitch:.4} Hz");
    assert_relative_eq!(peak, pitch, max_relative = 0.03);
    let heave_amp = steady_amplitude(&p, pitch, 5e-4, Phase::AntiPhase, 20.0, 5.0, |x| x[HEAVE]);
    let pitch_amp = steady_amplitude(&p, pitch, 5e-4, Phase::AntiPhase, 20.0, 5.0, |x| x[PITCH]);
    println!("anti-phase at {pitch:.3} Hz: heave {heave_amp:.3e} m, pitch·a {:.3e} m", pitch_amp * p.a);
    assert!(heave_amp < 1e-3 * pitch_amp * p.a, "heave {heave_amp} pitch {pitch_amp}");
}

/// Sine road near 15 Hz: the front wheel displacement resonates at the wheel-hop frequency.
#[test]
fn simulated_wheel_hop_resonance_matches_wheel_hop_mode() {
    let p = lightly_damped();
    let hop = mode(&linear::modes(&p), "wheel_hop_front").natural_hz;
    let peak = peak_frequency(12.0, 18.0, 0.5, |f| {
        steady_amplitude(&p, f, 5e-4, Phase::InPhase, 6.0, 2.0, |x| x[WHEEL_FRONT])
    });
    println!("wheel hop: simulated peak {peak:.4} Hz, linear mode {hop:.4} Hz");
    assert_relative_eq!(peak, hop, max_relative = 0.03);
}

/// Energy trace of a passive car released from a deflected state on a flat road.
fn energy_trace(p: &Params, seconds: f64) -> Vec<f64> {
    let mut car = Car::new(p.clone(), &RoadSpec::Flat { speed_mps: 20.0 }, Fault::default(), DT, 1).unwrap();
    car.reset(1, [0.05, 0.02, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let mut e = vec![plant::mechanical_energy(p, car.state(), [0.0; 2])];
    for _ in 0..(seconds / DT).round() as usize {
        let r = *car.step([0.0; 2]);
        e.push(plant::mechanical_energy(p, car.state(), r.road));
    }
    e
}

/// Largest relative step-to-step energy increase `(E[k+1] − E[k]) / E[k]`.
fn max_relative_rise(e: &[f64]) -> f64 {
    e.windows(2).map(|w| (w[1] - w[0]) / w[0]).fold(f64::NEG_INFINITY, f64::max)
}

/// Passive default car on a flat road: mechanical energy never increases and loses > 90% in 5 s.
#[test]
fn passive_energy_is_monotone_and_decays() {
    let p = Params::default();
    let e = energy_trace(&p, 5.0);
    let rise = max_relative_rise(&e);
    let left = e.last().unwrap() / e[0];
    println!("signed damper: E0 = {:.3} J, E(5 s)/E0 = {left:.3e}, max relative rise {rise:.3e}", e[0]);
    assert!(rise <= 1e-9, "energy rose by {rise:e} in one step");
    assert!(left < 0.1, "only {:.1}% of the energy dissipated", 100.0 * (1.0 - left));
}

/// With little linear damping the signed `v|v|` damper still dissipates, while the literal `v²`
/// damper injects energy in rebound: its energy is not monotone (so the monotonicity test bites).
#[test]
fn literal_damper_is_not_dissipative() {
    let soft = Params { cs_front: 100.0, cs_rear: 100.0, ..Params::default() };
    let signed = energy_trace(&soft, 3.0);
    let literal = energy_trace(&Params { damper_law: DamperLaw::Literal, ..soft }, 3.0);
    let (rise_s, rise_l) = (max_relative_rise(&signed), max_relative_rise(&literal));
    let rising_steps = literal.windows(2).filter(|w| w[1] > w[0] * (1.0 + 1e-9)).count();
    println!(
        "cs = 100: max relative rise signed {rise_s:.3e}, literal {rise_l:.3e} ({rising_steps} rising steps)"
    );
    assert!(rise_s <= 1e-9, "signed damper rose by {rise_s:e}");
    assert!(rise_l > 1e-6, "literal damper never gained energy: max rise {rise_l:e}");
    assert!(rising_steps > 10);
}

/// Six RMS indicators of a passive run at plant step `dt` on a smooth replayed road.
fn smooth_road_rms(dt: f64) -> [f64; 6] {
    let sample = 2.5e-4;
    let n = (10.5 / sample) as usize;
    let front: Vec<f64> = (0..n)
        .map(|k| {
            let t = k as f64 * sample;
            3e-3 * (2.0 * PI * 0.5 * t).sin()
                + 2e-3 * (2.0 * PI * 2.3 * t + 0.4).sin()
                + 1e-3 * (2.0 * PI * 7.7 * t + 1.1).sin()
        })
        .collect();
    let road = RoadSpec::Profile { front: Arc::from(front), rear: None, dt: sample, speed_mps: 20.0 };
    let mut car = Car::new(Params::default(), &road, Fault::default(), dt, 0).unwrap();
    let out = sim::run(&mut car, sim::step_count(10.0, dt), 1, false, |_| Ok::<_, ()>([0.0; 2])).unwrap();
    assert!(out.diverged_at.is_none());
    out.summary.rms
}

/// RK4 has converged at 1 ms: halving the step changes every RMS indicator by < 0.5%.
#[test]
fn rk4_step_halving_changes_rms_by_less_than_half_a_percent() {
    let coarse = smooth_road_rms(1e-3);
    let fine = smooth_road_rms(5e-4);
    for i in 0..6 {
        let rel = (coarse[i] - fine[i]).abs() / fine[i];
        println!(
            "{:>16}: dt=1ms {:.6e}  dt=0.5ms {:.6e}  rel diff {rel:.2e}",
            halfcar::metrics::INDICATORS[i],
            coarse[i],
            fine[i]
        );
        assert!(fine[i] > 0.0);
        assert!(rel < 5e-3, "indicator {i}: {} vs {}", coarse[i], fine[i]);
    }
}

/// Same seed ⇒ bit-identical run (also after `reset`); a different seed ⇒ a different road.
#[test]
fn same_seed_is_bit_identical_and_seeds_differ() {
    let road = RoadSpec::iso8608("B", 60.0 / 3.6).unwrap();
    let p = Params::default();
    let go = |car: &mut Car| {
        sim::run(car, 3000, 10, true, |c: &Car| Ok::<_, ()>([-800.0 * c.state()[4], 300.0])).unwrap()
    };
    let mut a = Car::new(p.clone(), &road, Fault::default(), DT, 42).unwrap();
    let mut b = Car::new(p.clone(), &road, Fault::default(), DT, 42).unwrap();
    let mut c = Car::new(p, &road, Fault::default(), DT, 43).unwrap();
    let (ra, rb, rc) = (go(&mut a), go(&mut b), go(&mut c));
    assert_eq!(ra, rb);
    let bits = |r: &sim::RunResult| r.summary.rms.map(f64::to_bits);
    assert_eq!(bits(&ra), bits(&rb));
    assert_ne!(ra.series.as_ref().unwrap().road, rc.series.as_ref().unwrap().road);
    assert_ne!(bits(&ra), bits(&rc));
    // Reset to the same seed replays the same episode.
    a.reset(42, [0.0; STATE_DIM]);
    assert_eq!(go(&mut a), ra);
}

/// Passive car on class B at 60 km/h reproduces the reference RMS figures of the notes
/// (body 0.9 m/s², pitch 0.37 rad/s², deflection 9 / 5.5 mm, tire load 1.2 kN) with the
/// two-sided road gain, and the default one-sided ISO road gives about 1/√2 of them.
#[test]
fn passive_class_b_reproduces_reference_figures() {
    let reference = [0.9, 0.37, 9e-3, 5.5e-3, 1200.0, 1200.0];
    let v = 60.0 / 3.6;
    let rms = |two_sided: bool| {
        let road = RoadSpec::Iso8608 { roughness: 64e-6, speed_mps: v, n0: 0.1, n00: 0.011, two_sided };
        let mut car = Car::new(Params::default(), &road, Fault::default(), DT, 2024).unwrap();
        sim::run(&mut car, sim::step_count(150.0, DT), 10, false, |_| Ok::<_, ()>([0.0; 2]))
            .unwrap()
            .summary
            .rms
    };
    let (two, one) = (rms(true), rms(false));
    for i in 0..6 {
        println!(
            "{:>16}: two-sided {:.4e} (reference {:.3e}, ratio {:.3}), one-sided/two-sided {:.4}",
            halfcar::metrics::INDICATORS[i],
            two[i],
            reference[i],
            two[i] / reference[i],
            one[i] / two[i]
        );
        assert_relative_eq!(two[i], reference[i], max_relative = 0.15);
        assert_relative_eq!(one[i] / two[i], std::f64::consts::FRAC_1_SQRT_2, max_relative = 0.03);
    }
}

/// A `LaneRun` of four different cars (asymmetric, literal damper, a lagging slew-limited
/// actuator, faults of several kinds, a rough road) is bit for bit their own `Car::step`s: the
/// run's states and outputs after every step, and after `finish` (twice, and once mid-run) each
/// car's state, metrics, step record and snapshot.
#[test]
fn lane_run_matches_cars_stepped_one_by_one() {
    use halfcar::model::car::LaneRun;
    use halfcar::model::fault::{ActuatorFault, FaultKind};
    let at = |kind, onset_s| ActuatorFault { kind, onset_s };
    let faults = [
        Fault::default(),
        Fault { front: at(FaultKind::Stuck, 0.05), rear: at(FaultKind::Gain { effectiveness: 0.4 }, 0.0) },
        Fault {
            front: at(FaultKind::Drift { rate_per_s: 2.0, floor: 0.2 }, 0.02),
            rear: at(FaultKind::Dead, 0.1),
        },
        Fault {
            front: at(FaultKind::Bias { force_n: 150.0 }, 0.0),
            rear: at(FaultKind::Intermittent { period_s: 0.03, duty: 0.5, effectiveness: 0.0 }, 0.01),
        },
    ];
    let params = [
        Params::default(),
        asymmetric(),
        Params { damper_law: DamperLaw::Literal, travel_limit: 0.03, ..Params::default() },
        // An actuator with a lag and a slew limit.
        Params { actuator_tau: 0.004, actuator_rate_limit: 40_000.0, ..lightly_damped() },
    ];
    let road = RoadSpec::iso8608("D", 72.0 / 3.6).unwrap();
    let make = |i: usize| Car::new(params[i].clone(), &road, faults[i], DT, 70 + i as u64).unwrap();
    let mut group: Vec<Car> = (0..4).map(make).collect();
    let mut lone: Vec<Car> = (0..4).map(make).collect();
    let save = |c: &Car| halfcar::snapshot::encode(&c.snapshot()).unwrap();
    let bits = |x: &State| x.map(f64::to_bits);
    let obits = |o: &plant::Outputs| {
        let v = [o.body_acc, o.pitch_acc, o.deflection[0], o.deflection[1]];
        let w = [o.deflection_rate[0], o.deflection_rate[1], o.tire_load[0], o.tire_load[1]];
        (v.map(f64::to_bits), w.map(f64::to_bits))
    };
    for period in 0..30 {
        let commands: [[f64; 2]; 4] = std::array::from_fn(|l| {
            [400.0 * ((period + l) as f64).sin(), -300.0 * (period as f64 * 0.7).cos()]
        });
        let [a, b, c, d] = &mut group[..] else { unreachable!() };
        let mut cars = [a, b, c, d];
        let mut run = LaneRun::start(cars.each_ref().map(|c| &**c));
        for step in 0..10 {
            if step == 4 {
                // Writing back mid-run changes nothing of what follows.
                run.finish(&mut cars);
            }
            run.step(&mut cars, commands);
            for (l, car) in lone.iter_mut().enumerate() {
                let rec = *car.step(commands[l]);
                let what = format!("car {l} period {period} step {step}");
                assert_eq!(bits(&plant::lane_state(run.state(), l)), bits(car.state()), "{what}");
                assert_eq!(obits(&run.outputs().lane(l)), obits(&rec.outputs), "{what}");
                assert_eq!(run.road().map(|r| r[l].to_bits()), rec.road.map(f64::to_bits), "{what}");
            }
        }
        run.finish(&mut cars);
        run.finish(&mut cars);
        for (l, (g, c)) in group.iter().zip(&lone).enumerate() {
            assert_eq!(bits(g.state()), bits(c.state()), "car {l} period {period}");
            assert_eq!(obits(&g.last().outputs), obits(&c.last().outputs), "car {l} period {period}");
            assert_eq!(
                (g.last().t, g.last().force, g.last().road),
                (c.last().t, c.last().force, c.last().road)
            );
            assert_eq!(
                (g.last().command, g.last().effectiveness),
                (c.last().command, c.last().effectiveness)
            );
            assert_eq!(g.metrics().summary(), c.metrics().summary(), "car {l} period {period}");
            assert_eq!(save(g), save(c), "car {l} period {period}");
        }
    }
    // The run met what it was built for: travel hits, lift-off and a fault at work.
    let s = lone.iter().map(|c| c.metrics().summary()).collect::<Vec<_>>();
    assert!(s.iter().any(|s| s.travel_hits.iter().sum::<u32>() > 0), "{s:?}");
    assert!(s.iter().any(|s| s.liftoff_steps.iter().sum::<u32>() > 0), "{s:?}");
    assert!(lone[1].frozen_forces()[0].is_some());
    assert!(lone.iter().all(|c| c.is_finite()), "no car diverged");
}

/// The divergence test per lane flags only the lanes that diverged, each as `sim::diverged`.
#[test]
fn diverged_lanes_flags_each_lane_as_the_scalar_test() {
    let ok: State = [0.01, 0.002, 0.0, 0.0, 0.1, 0.05, 0.0, 0.0];
    let mut bad = [ok; 5];
    bad[1][PITCH] = 1.5;
    bad[2][4] = f64::NAN;
    bad[3][WHEEL_FRONT] = 1.2;
    bad[4][7] = -150.0;
    let x: [State; 6] = [ok, bad[1], bad[2], bad[3], bad[4], ok];
    let lanes: plant::LaneState<6> = std::array::from_fn(|i| std::array::from_fn(|l| x[l][i]));
    let road = [[0.0; 6], [0.0; 6]];
    let flags = sim::diverged_lanes(&lanes, &road);
    assert_eq!(flags, [false, true, true, true, true, false]);
    for l in 0..6 {
        assert_eq!(flags[l], sim::diverged(&x[l], [0.0, 0.0]), "lane {l}");
    }
}

proptest::proptest! {
    /// The passive force at each corner is `−(ks d + ksn d³) − (cs v + csn q(v))` with
    /// `q(v) = v|v|` for the signed damper and `v²` for the literal one, bit for bit (the lane
    /// kernel takes `|v|` by masking the sign bit), at any deflection and rate, signed zeros too.
    #[test]
    fn passive_force_is_the_damper_law_bit_for_bit(
        d in proptest::array::uniform2(-0.2f64..0.2),
        v in proptest::array::uniform2(proptest::prop_oneof![-3.0f64..3.0, proptest::strategy::Just(-0.0)]),
        literal: bool,
    ) {
        let law = if literal { DamperLaw::Literal } else { DamperLaw::Signed };
        let p = Params { damper_law: law, ..Params::default() };
        let f = plant::passive_force(&p, d, v);
        let ks = [p.ks_front, p.ks_rear];
        let ksn = [p.ksn_front, p.ksn_rear];
        let cs = [p.cs_front, p.cs_rear];
        let csn = [p.csn_front, p.csn_rear];
        for c in 0..2 {
            let q = if literal { v[c] * v[c] } else { v[c] * v[c].abs() };
            let want = -(ks[c] * d[c] + ksn[c] * (d[c] * d[c] * d[c])) - (cs[c] * v[c] + csn[c] * q);
            proptest::prop_assert_eq!(f[c].to_bits(), want.to_bits(), "corner {} ({:?})", c, law);
        }
    }
}
