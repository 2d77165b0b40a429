//! The fault sampler and the domain randomisation draw exactly the distributions their module
//! docs state: chi-square tests for the categorical draws, Kolmogorov–Smirnov tests for the
//! continuous ones, over 10⁴ draws each. Run with `--nocapture` to see the statistics.
use halfcar::model::car::{derive_seed, FAULT_STREAM};
use halfcar::model::fault::{ActuatorFault, Fault, FaultKind, FaultState};
use halfcar::model::params::Params;
use halfcar::model::road::{iso_class_roughness, RoadSpec};
use halfcar::rl::batch::{Batch, StepBuffers};
use halfcar::rl::env::{EnvConfig, INFO_DIM, INFO_EPISODE_RMS, INFO_FAULT_KIND, INFO_FAULT_ONSET};
use halfcar::rl::fault_sampler::{episode_seed, fault_rng, kind_code, FaultSamplerConfig, SampledKind};
use halfcar::rl::randomisation::DomainRandomisation;
use statrs::distribution::{ChiSquared, ContinuousCDF};

const N: u64 = 10_000;
/// Significance level of every distribution test (several tests: keep false alarms rare).
const ALPHA: f64 = 1e-3;

// ---- statistics -----------------------------------------------------------------------------

/// Pearson chi-square statistic and p-value of `counts` against probabilities `probs`.
fn chi_square(counts: &[u64], probs: &[f64]) -> (f64, f64) {
    let n: u64 = counts.iter().sum();
    let stat: f64 = counts
        .iter()
        .zip(probs)
        .map(|(&o, &p)| {
            let e = p * n as f64;
            (o as f64 - e).powi(2) / e
        })
        .sum();
    let dof = (counts.len() - 1) as f64;
    (stat, ChiSquared::new(dof).expect("dof > 0").sf(stat))
}

/// One-sample KS statistic `D` and its asymptotic p-value against the uniform on `[lo, hi]`.
fn ks_uniform(mut xs: Vec<f64>, lo: f64, hi: f64) -> (f64, f64) {
    xs.sort_by(f64::total_cmp);
    let n = xs.len() as f64;
    let mut d: f64 = 0.0;
    for (i, &x) in xs.iter().enumerate() {
        let f = ((x - lo) / (hi - lo)).clamp(0.0, 1.0);
        d = d.max((i as f64 + 1.0) / n - f).max(f - i as f64 / n);
    }
    let sn = n.sqrt();
    let lambda = (sn + 0.12 + 0.11 / sn) * d;
    let mut p = 0.0;
    for k in 1..=100 {
        let k = k as f64;
        p += 2.0 * (-1f64).powf(k - 1.0) * (-2.0 * k * k * lambda * lambda).exp();
    }
    (d, p.clamp(0.0, 1.0))
}

fn draws(cfg: &FaultSamplerConfig) -> Vec<Fault> {
    (0..N).map(|seed| cfg.draw(seed, 0)).collect()
}

fn actuators(faults: &[Fault]) -> impl Iterator<Item = ActuatorFault> + '_ {
    faults.iter().flat_map(|f| f.actuators())
}

fn only(kind: SampledKind) -> FaultSamplerConfig {
    FaultSamplerConfig { kinds: vec![kind], failure_probability: 1.0, ..FaultSamplerConfig::default() }
}

fn check_ks(label: &str, xs: Vec<f64>, lo: f64, hi: f64) {
    assert!(xs.len() as u64 >= N, "{label}: only {} samples", xs.len());
    let (d, p) = ks_uniform(xs, lo, hi);
    println!("KS {label}: U[{lo:.4}, {hi:.4}]  D = {d:.5}, p = {p:.3}");
    assert!(p > ALPHA, "{label}: KS D = {d}, p = {p} against U[{lo}, {hi}]");
}

// ---- fault sampler ----------------------------------------------------------------------------

#[test]
fn kinds_are_uniform_over_the_configured_list() {
    let cfg = FaultSamplerConfig { failure_probability: 1.0, ..FaultSamplerConfig::default() };
    let mut counts = [0u64; 6];
    for a in actuators(&draws(&cfg)) {
        let code = kind_code(&a.kind);
        assert!(code >= 1, "severity 1 and probability 1: every actuator fails");
        counts[code as usize - 1] += 1;
    }
    let (stat, p) = chi_square(&counts, &[1.0 / 6.0; 6]);
    println!("chi2 kinds (6 kinds, 2·10^4 actuators): {counts:?}  X² = {stat:.3}, p = {p:.3}");
    assert!(p > ALPHA, "kinds: X² = {stat}, p = {p}");

    // A subset: only those kinds, uniformly.
    let cfg = FaultSamplerConfig {
        kinds: vec![SampledKind::Drift, SampledKind::Stuck, SampledKind::Bias],
        failure_probability: 1.0,
        ..FaultSamplerConfig::default()
    };
    let mut counts = [0u64; 3];
    for a in actuators(&draws(&cfg)) {
        counts[match a.kind {
            FaultKind::Drift { .. } => 0,
            FaultKind::Stuck => 1,
            FaultKind::Bias { .. } => 2,
            other => panic!("kind {other:?} is not configured"),
        }] += 1;
    }
    let (stat, p) = chi_square(&counts, &[1.0 / 3.0; 3]);
    println!("chi2 kinds (drift, stuck, bias): {counts:?}  X² = {stat:.3}, p = {p:.3}");
    assert!(p > ALPHA);
}

#[test]
fn which_actuator_fails_is_independent_with_probability_severity_times_p() {
    let (s, pf) = (0.6, 0.5);
    let cfg = FaultSamplerConfig { severity: s, failure_probability: pf, ..FaultSamplerConfig::default() };
    let q = s * pf;
    let mut counts = [0u64; 4]; // none, front only, rear only, both
    for f in draws(&cfg) {
        let front = f.front.kind != FaultKind::None;
        let rear = f.rear.kind != FaultKind::None;
        counts[usize::from(front) + 2 * usize::from(rear)] += 1;
    }
    let probs = [(1.0 - q) * (1.0 - q), q * (1.0 - q), (1.0 - q) * q, q * q];
    let (stat, p) = chi_square(&counts, &probs);
    println!("chi2 failing actuators (q = {q}): {counts:?}  X² = {stat:.3}, p = {p:.3}");
    assert!(p > ALPHA, "failing actuators: X² = {stat}, p = {p}");
    // The test has power: against a wrong failure probability it rejects.
    let wrong = q + 0.03;
    let probs = [(1.0 - wrong).powi(2), wrong * (1.0 - wrong), (1.0 - wrong) * wrong, wrong * wrong];
    let (stat, p) = chi_square(&counts, &probs);
    println!("chi2 against q + 0.03 (must reject): X² = {stat:.1}, p = {p:.2e}");
    assert!(p < ALPHA);
}

#[test]
fn magnitudes_and_onsets_follow_the_documented_uniforms() {
    let s = 0.7;
    let base = FaultSamplerConfig { severity: s, ..FaultSamplerConfig::default() };

    let cfg = FaultSamplerConfig { severity: s, ..only(SampledKind::Gain) };
    let xs: Vec<f64> = (0..N)
        .flat_map(|seed| cfg.draw(seed, 0).actuators())
        .filter_map(|a| match a.kind {
            FaultKind::Gain { effectiveness } => Some(effectiveness),
            FaultKind::None => None,
            other => panic!("{other:?}"),
        })
        .collect();
    let lo = 1.0 - s * (1.0 - base.gain_min);
    let (d_wrong, p_wrong) = ks_uniform(xs.clone(), lo - 0.05, 1.0);
    check_ks("gain δ", xs, lo, 1.0);
    println!("KS gain δ against U[{:.2}, 1] (must reject): D = {d_wrong:.4}, p = {p_wrong:.2e}", lo - 0.05);
    assert!(p_wrong < ALPHA);

    let cfg = FaultSamplerConfig { severity: s, ..only(SampledKind::Bias) };
    let xs: Vec<f64> = actuators(&draws(&cfg))
        .filter_map(|a| match a.kind {
            FaultKind::Bias { force_n } => Some(force_n),
            _ => None,
        })
        .collect();
    check_ks("bias N", xs, -s * base.bias_max_n, s * base.bias_max_n);

    let cfg = FaultSamplerConfig { severity: s, ..only(SampledKind::Intermittent) };
    let (mut period, mut duty, mut eff) = (vec![], vec![], vec![]);
    for a in actuators(&draws(&cfg)) {
        if let FaultKind::Intermittent { period_s, duty: d, effectiveness } = a.kind {
            period.push(period_s);
            duty.push(d);
            eff.push(effectiveness);
        }
    }
    check_ks("intermittent period s", period, base.intermittent_period_s.0, base.intermittent_period_s.1);
    check_ks("intermittent duty", duty, base.intermittent_duty.0, base.intermittent_duty.1);
    check_ks("intermittent effectiveness", eff, 1.0 - s * (1.0 - base.intermittent_min), 1.0);

    let cfg = FaultSamplerConfig { severity: s, ..only(SampledKind::Drift) };
    let (mut rate, mut floor, mut onset) = (vec![], vec![], vec![]);
    for a in actuators(&draws(&cfg)) {
        if let FaultKind::Drift { rate_per_s, floor: f } = a.kind {
            rate.push(rate_per_s);
            floor.push(f);
            onset.push(a.onset_s);
        }
    }
    check_ks("drift rate 1/s", rate, base.drift_rate_per_s.0, base.drift_rate_per_s.1);
    check_ks("drift floor", floor, 1.0 - s * (1.0 - base.drift_floor_min), 1.0);
    check_ks("onset s", onset, base.onset_s.0, base.onset_s.1);

    let cfg = FaultSamplerConfig { onset_s: (1.5, 2.5), ..only(SampledKind::Dead) };
    let onsets: Vec<f64> = actuators(&draws(&cfg)).map(|a| a.onset_s).collect();
    check_ks("onset s (1.5, 2.5)", onsets, 1.5, 2.5);
}

#[test]
fn severity_zero_gives_only_healthy_cars() {
    let cfg = FaultSamplerConfig { severity: 0.0, failure_probability: 1.0, ..FaultSamplerConfig::default() };
    for seed in 0..N {
        assert_eq!(cfg.draw(seed, seed % 7), Fault::default(), "seed {seed}");
    }
}

#[test]
fn draws_depend_only_on_seed_and_episode() {
    let cfg = FaultSamplerConfig::default();
    let a: Vec<Fault> = (0..200).map(|e| cfg.draw(42, e)).collect();
    let b: Vec<Fault> = (0..200).rev().map(|e| cfg.draw(42, e)).collect();
    assert!(a.iter().eq(b.iter().rev()), "order of draws must not matter");
    for (e, f) in a.iter().enumerate() {
        f.validate().expect("a draw is a valid fault");
        let mut rng = fault_rng(episode_seed(42, e as u64));
        assert_eq!(*f, cfg.sample(&mut rng));
    }
    assert_eq!(episode_seed(42, 0), 42);
    assert_ne!(derive_seed(42, FAULT_STREAM), 42);
    let distinct: std::collections::HashSet<String> = a.iter().map(|f| format!("{f:?}")).collect();
    assert!(distinct.len() > 100, "episodes must differ: {} distinct of 200", distinct.len());
    assert_ne!(cfg.draw(1, 0), cfg.draw(2, 0));
    // Common random numbers: a higher severity with the same seed gives the same kinds and
    // stronger gain losses.
    let lo = FaultSamplerConfig { severity: 0.5, ..only(SampledKind::Gain) };
    let hi = FaultSamplerConfig { severity: 1.0, ..only(SampledKind::Gain) };
    for seed in 0..100 {
        for (l, h) in lo.draw(seed, 0).actuators().iter().zip(hi.draw(seed, 0).actuators()) {
            assert!(l.effectiveness(10.0) >= h.effectiveness(10.0));
        }
    }
}

#[test]
fn bad_settings_are_errors_naming_the_field() {
    let d = FaultSamplerConfig::default;
    let cases: Vec<(FaultSamplerConfig, &str)> = vec![
        (FaultSamplerConfig { severity: 1.5, ..d() }, "severity"),
        (FaultSamplerConfig { severity: f64::NAN, ..d() }, "severity"),
        (FaultSamplerConfig { kinds: vec![], ..d() }, "kinds"),
        (FaultSamplerConfig { kinds: vec![SampledKind::Dead, SampledKind::Dead], ..d() }, "kinds"),
        (FaultSamplerConfig { failure_probability: -0.1, ..d() }, "failure_probability"),
        (FaultSamplerConfig { gain_min: 2.0, ..d() }, "gain_min"),
        (FaultSamplerConfig { bias_max_n: -1.0, ..d() }, "bias_max_n"),
        (FaultSamplerConfig { onset_s: (3.0, 1.0), ..d() }, "onset_s"),
        (FaultSamplerConfig { onset_s: (-1.0, 1.0), ..d() }, "onset_s"),
        (FaultSamplerConfig { intermittent_duty: (0.0, 0.5), ..d() }, "intermittent_duty"),
        (FaultSamplerConfig { intermittent_duty: (0.5, 1.5), ..d() }, "intermittent_duty"),
        (FaultSamplerConfig { intermittent_period_s: (1.0, f64::INFINITY), ..d() }, "intermittent_period_s"),
        (FaultSamplerConfig { drift_rate_per_s: (0.3, 0.1), ..d() }, "drift_rate_per_s"),
        (FaultSamplerConfig { drift_floor_min: -0.5, ..d() }, "drift_floor_min"),
    ];
    for (cfg, field) in cases {
        let err = cfg.validate().expect_err(field).to_string();
        assert!(err.starts_with(field), "{err:?} should name {field}");
    }
    d().validate().unwrap();
    assert_eq!(SampledKind::parse("drift").unwrap(), SampledKind::Drift);
    assert!(SampledKind::parse("melted").unwrap_err().to_string().contains("kinds"));
}

#[test]
fn drift_loses_effectiveness_linearly_down_to_its_floor() {
    let a = ActuatorFault { kind: FaultKind::Drift { rate_per_s: 0.1, floor: 0.6 }, onset_s: 2.0 };
    a.validate("front").unwrap();
    let mut state = FaultState::default();
    for (t, expect) in [(0.0, 1.0), (1.99, 1.0), (2.0, 1.0), (3.0, 0.9), (5.0, 0.7), (6.0, 0.6), (50.0, 0.6)]
    {
        assert!((a.effectiveness(t) - expect).abs() < 1e-12, "t = {t}: {}", a.effectiveness(t));
        let out = state.apply(&a, t, 1000.0, 1000.0, 3000.0);
        assert!((out - 1000.0 * expect).abs() < 1e-9, "t = {t}: apply gives {out}");
    }
    let bad = ActuatorFault { kind: FaultKind::Drift { rate_per_s: -1.0, floor: 0.5 }, onset_s: 0.0 };
    assert!(bad.validate("rear").unwrap_err().to_string().contains("rear.rate_per_s"));
    let bad = ActuatorFault { kind: FaultKind::Drift { rate_per_s: 1.0, floor: 1.5 }, onset_s: 0.0 };
    assert!(bad.validate("rear").unwrap_err().to_string().contains("rear.floor"));
}

// ---- domain randomisation ---------------------------------------------------------------------

#[test]
fn domain_randomisation_draws_the_documented_distributions() {
    let dr = DomainRandomisation {
        road_classes: Some(vec!["A".into(), "C".into(), "D".into(), "B".into()]),
        speed_mps: (12.0, 28.0),
        mass: 0.2,
        inertia: 0.1,
        stiffness: 0.15,
        damping: 0.3,
        force_limit_n: Some((1500.0, 3000.0)),
    };
    dr.validate().unwrap();
    let base = Params::default();
    let flat = RoadSpec::Flat { speed_mps: 10.0 };
    let classes: Vec<f64> = ["A", "C", "D", "B"].iter().map(|c| iso_class_roughness(c).unwrap()).collect();
    let (mut counts, mut speed, mut mass, mut inertia, mut kt, mut csn, mut force) =
        ([0u64; 4], vec![], vec![], vec![], vec![], vec![], vec![]);
    for seed in 0..N {
        let (p, road) = dr.draw(&base, &flat, seed, 0).unwrap();
        p.validate().unwrap();
        let RoadSpec::Iso8608 { roughness, speed_mps, .. } = road else { panic!("{road:?}") };
        counts[classes.iter().position(|&g| g == roughness).unwrap()] += 1;
        speed.push(speed_mps);
        mass.push(p.body_mass / base.body_mass);
        inertia.push(p.pitch_inertia / base.pitch_inertia);
        kt.push(p.kt_rear / base.kt_rear);
        csn.push(p.csn_front / base.csn_front);
        force.push(p.force_limit);
        assert_eq!(p.a, base.a);
    }
    let (stat, p) = chi_square(&counts, &[0.25; 4]);
    println!("chi2 road classes: {counts:?}  X² = {stat:.3}, p = {p:.3}");
    assert!(p > ALPHA);
    check_ks("speed m/s", speed, 12.0, 28.0);
    check_ks("body mass factor", mass, 0.8, 1.2);
    check_ks("pitch inertia factor", inertia, 0.9, 1.1);
    check_ks("kt_rear factor", kt, 0.85, 1.15);
    check_ks("csn_front factor", csn, 0.7, 1.3);
    check_ks("force limit N", force, 1500.0, 3000.0);

    // No road classes: the base road is kept; zero fractions keep the parameters.
    let keep = DomainRandomisation { road_classes: None, ..DomainRandomisation::default() };
    let (p, road) = keep.draw(&base, &flat, 3, 1).unwrap();
    assert_eq!((p, road), (base.clone(), flat.clone()));
    assert_eq!(dr.draw(&base, &flat, 9, 4).unwrap(), dr.draw(&base, &flat, 9, 4).unwrap());
    assert_ne!(dr.draw(&base, &flat, 9, 4).unwrap(), dr.draw(&base, &flat, 9, 5).unwrap());
}

#[test]
fn domain_randomisation_bad_settings_name_the_field() {
    let d = DomainRandomisation::default;
    let cases: Vec<(DomainRandomisation, &str)> = vec![
        (DomainRandomisation { road_classes: Some(vec![]), ..d() }, "road_classes"),
        (DomainRandomisation { road_classes: Some(vec!["Z".into()]), ..d() }, "road_class"),
        (DomainRandomisation { speed_mps: (30.0, 10.0), ..d() }, "speed_mps"),
        (DomainRandomisation { speed_mps: (0.0, 10.0), ..d() }, "speed_mps"),
        (DomainRandomisation { mass: 1.0, ..d() }, "mass"),
        (DomainRandomisation { inertia: -0.1, ..d() }, "inertia"),
        (DomainRandomisation { stiffness: f64::NAN, ..d() }, "stiffness"),
        (DomainRandomisation { damping: 2.0, ..d() }, "damping"),
        (DomainRandomisation { force_limit_n: Some((2000.0, 1000.0)), ..d() }, "force_limit_n"),
    ];
    for (cfg, field) in cases {
        let err = cfg.validate().expect_err(field).to_string();
        assert!(err.starts_with(field), "{err:?} should name {field}");
    }
}

// ---- in the batch ---------------------------------------------------------------------------

/// Info rows of every car at every step of `steps` steps of a batch of `n` cars seeded `seed`
/// on `threads` threads, episodes of 3 steps (so several autoresets), with the sampler and the
/// randomisation drawing at every reset.
fn batch_trace(n: usize, threads: usize, seed: u64, steps: usize) -> Vec<Vec<f64>> {
    let cfg = EnvConfig { max_episode_steps: 3, ..EnvConfig::default() };
    let mut batch = Batch::new(cfg, n, threads, 0).unwrap();
    batch
        .set_fault_sampler(Some(FaultSamplerConfig { failure_probability: 0.9, ..Default::default() }))
        .unwrap();
    batch
        .set_randomisation(Some(DomainRandomisation {
            mass: 0.2,
            force_limit_n: Some((1000.0, 3000.0)),
            ..Default::default()
        }))
        .unwrap();
    let d = batch.obs_dim();
    let (mut obs, mut reward, mut term, mut trunc, mut info) =
        (vec![0.0; n * d], vec![0.0; n], vec![false; n], vec![false; n], vec![0.0; n * INFO_DIM]);
    batch.reset(Some(seed), None, &mut obs, &mut info).unwrap();
    let mut rows = vec![info.clone()];
    let actions = vec![0.7; 2 * n];
    for _ in 0..steps {
        let out = StepBuffers {
            obs: &mut obs,
            reward: &mut reward,
            terminated: &mut term,
            truncated: &mut trunc,
            info: &mut info,
        };
        batch.step(&actions, out).unwrap();
        rows.push(info.clone());
    }
    rows
}

#[test]
fn batch_draws_depend_only_on_the_car_seed_not_on_n_or_threads() {
    let lone = batch_trace(1, 1, 1007, 10);
    let wide = batch_trace(48, 4, 1000, 10);
    let serial = batch_trace(48, 1, 1000, 10);
    assert_eq!(wide, serial, "thread count changes nothing");
    for (step, (a, b)) in lone.iter().zip(&wide).enumerate() {
        assert_eq!(a[..], b[7 * INFO_DIM..8 * INFO_DIM], "car 7 at step {step}");
    }
    // The draws are those of FaultSamplerConfig::draw for car 7's seed and episode.
    let cfg = FaultSamplerConfig { failure_probability: 0.9, ..Default::default() };
    for (episode, row) in [(0u64, 0usize), (1, 4), (2, 8)] {
        let f = cfg.draw(1007, episode);
        let info = &lone[row];
        assert_eq!(info[INFO_FAULT_KIND], f64::from(kind_code(&f.front.kind)), "episode {episode}");
        assert_eq!(info[INFO_FAULT_KIND + 1], f64::from(kind_code(&f.rear.kind)));
        assert_eq!(info[INFO_FAULT_ONSET], f.front.onset_s);
    }
    // episode_rms is finite and non-zero after a step
    assert!(lone[3][INFO_EPISODE_RMS..INFO_EPISODE_RMS + 6].iter().all(|v| v.is_finite() && *v > 0.0));
}
