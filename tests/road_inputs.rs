//! Road inputs: ISO 8608 spectra, the rear delay line, bumps, replayed profiles, flat road and
//! the paper's literal (unscaled) roughness.
use std::f64::consts::PI;
use std::sync::Arc;

use approx::assert_relative_eq;
use halfcar::model::road::{resample, RoadSpec, RoadState, ISO_N0, ISO_N00};

const DT: f64 = 1e-3;
const WHEELBASE: f64 = 2.4;

/// `n` front/rear height pairs, starting with the heights at t = 0.
fn drive(spec: &RoadSpec, wheelbase: f64, dt: f64, seed: u64, n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut road = RoadState::new(spec, wheelbase, dt, seed).unwrap();
    let mut front = Vec::with_capacity(n);
    let mut rear = Vec::with_capacity(n);
    let h = road.heights();
    front.push(h[0]);
    rear.push(h[1]);
    for _ in 1..n {
        let h = road.advance();
        front.push(h[0]);
        rear.push(h[1]);
    }
    (front, rear)
}

/// In-place iterative radix-2 FFT of `(re, im)`; the length must be a power of two.
fn fft(re: &mut [f64], im: &mut [f64]) {
    let n = re.len();
    assert!(n.is_power_of_two() && im.len() == n);
    let mut j = 0;
    for i in 1..n {
        let mut bit = n >> 1;
        while j & bit != 0 {
            j ^= bit;
            bit >>= 1;
        }
        j |= bit;
        if i < j {
            re.swap(i, j);
            im.swap(i, j);
        }
    }
    let mut len = 2;
    while len <= n {
        let ang = -2.0 * PI / len as f64;
        for start in (0..n).step_by(len) {
            for k in 0..len / 2 {
                let (s, c) = (ang * k as f64).sin_cos();
                let (a, b) = (start + k, start + k + len / 2);
                let tr = re[b] * c - im[b] * s;
                let ti = re[b] * s + im[b] * c;
                re[b] = re[a] - tr;
                im[b] = im[a] - ti;
                re[a] += tr;
                im[a] += ti;
            }
        }
        len <<= 1;
    }
}

/// Welch estimate of the one-sided PSD (unit²/Hz) of `x` sampled at `fs`: Hann segments of
/// `seg` samples, 50% overlap, mean removed. Returns (frequencies, PSD) for bins 1..seg/2.
fn welch(x: &[f64], fs: f64, seg: usize) -> (Vec<f64>, Vec<f64>) {
    let window: Vec<f64> = (0..seg).map(|i| 0.5 - 0.5 * (2.0 * PI * i as f64 / seg as f64).cos()).collect();
    let w2: f64 = window.iter().map(|w| w * w).sum();
    let mut acc = vec![0.0; seg / 2];
    let mut count = 0;
    let mut start = 0;
    let (mut re, mut im) = (vec![0.0; seg], vec![0.0; seg]);
    while start + seg <= x.len() {
        let chunk = &x[start..start + seg];
        let mean = chunk.iter().sum::<f64>() / seg as f64;
        for i in 0..seg {
            re[i] = (chunk[i] - mean) * window[i];
            im[i] = 0.0;
        }
        fft(&mut re, &mut im);
        for k in 1..seg / 2 {
            acc[k] += re[k] * re[k] + im[k] * im[k];
        }
        count += 1;
        start += seg / 2;
    }
    let freqs = (1..seg / 2).map(|k| k as f64 * fs / seg as f64).collect();
    let psd = (1..seg / 2).map(|k| 2.0 * acc[k] / (count as f64 * fs * w2)).collect();
    (freqs, psd)
}

/// Spatial one-sided PSD (m³) at spatial frequencies (cycles/m) of a front profile at speed `v`.
fn spatial_psd(heights: &[f64], v: f64) -> (Vec<f64>, Vec<f64>) {
    let (f, g) = welch(heights, 1.0 / DT, 1 << 14);
    (f.iter().map(|f| f / v).collect(), g.iter().map(|g| g * v).collect())
}

/// Octave bands covering 0.05–2 cycles/m.
const BANDS: [(f64, f64); 6] = [(0.05, 0.1), (0.1, 0.2), (0.2, 0.4), (0.4, 0.8), (0.8, 1.6), (1.6, 2.0)];

/// Per band, `exp(mean ln(measured / model))` over the bins in the band.
fn band_ratios(n: &[f64], g: &[f64], model: impl Fn(f64) -> f64) -> Vec<f64> {
    BANDS
        .iter()
        .map(|&(lo, hi)| {
            let logs: Vec<f64> = n
                .iter()
                .zip(g)
                .filter(|(n, _)| **n >= lo && **n < hi)
                .map(|(n, g)| (g / model(*n)).ln())
                .collect();
            assert!(logs.len() >= 10, "band {lo}-{hi} has {} bins", logs.len());
            (logs.iter().sum::<f64>() / logs.len() as f64).exp()
        })
        .collect()
}

const V60: f64 = 60.0 / 3.6;
const GD_B: f64 = 64e-6;

/// Band ratios of a front profile of `2^log2n` samples against `scale · Gd n0²/(n² + n00²)`.
fn iso_band_ratios(spec: &RoadSpec, seed: u64, log2n: u32, scale: f64) -> (Vec<f64>, Vec<f64>) {
    let (front, _) = drive(spec, WHEELBASE, DT, seed, 1 << log2n);
    let (n, g) = spatial_psd(&front, V60);
    let exact = band_ratios(&n, &g, |n| scale * GD_B * ISO_N0 * ISO_N0 / (n * n + ISO_N00 * ISO_N00));
    let power_law = band_ratios(&n, &g, |n| scale * GD_B * (ISO_N0 / n).powi(2));
    (exact, power_law)
}

/// A class-B front profile at 60 km/h has the one-sided ISO 8608 spectrum `Gd (n0/n)²`,
/// Gd = 64e-6 m³, within 10% in every octave band of 0.05–2 cycles/m.
#[test]
fn iso8608_class_b_psd_follows_gd_n0_over_n_squared() {
    let spec = RoadSpec::iso8608("B", V60).unwrap();
    let (exact, power_law) = iso_band_ratios(&spec, 11, 21, 1.0);
    for (i, (&(lo, hi), (e, p))) in BANDS.iter().zip(exact.iter().zip(&power_law)).enumerate() {
        println!("class B band {i} [{lo}, {hi}) c/m: measured/(Gd n0²/(n²+n00²)) = {e:.4}, measured/(Gd (n0/n)²) = {p:.4}");
        assert!((e - 1.0).abs() < 0.10, "band {lo}-{hi}: ratio {e}");
        assert!((p - 1.0).abs() < 0.10, "band {lo}-{hi}: ratio to the pure power law {p}");
    }
}

/// `two_sided: true` doubles the PSD (√2 on every sample of the same realisation).
#[test]
fn iso8608_two_sided_doubles_the_psd() {
    let one = RoadSpec::iso8608("B", V60).unwrap();
    let two =
        RoadSpec::Iso8608 { roughness: GD_B, speed_mps: V60, n0: ISO_N0, n00: ISO_N00, two_sided: true };
    two.validate().unwrap();
    // Same realisation: exactly √2 larger.
    let (a, _) = drive(&one, WHEELBASE, DT, 5, 5000);
    let (b, _) = drive(&two, WHEELBASE, DT, 5, 5000);
    for (x, y) in a.iter().zip(&b).skip(1) {
        assert_relative_eq!(*y, std::f64::consts::SQRT_2 * x, max_relative = 1e-12);
    }
    // Independent realisation: spectrum 2 Gd n0²/n².
    let (exact, _) = iso_band_ratios(&two, 12, 20, 2.0);
    println!("two-sided: measured/(2 Gd n0²/(n²+n00²)) per band = {exact:.4?}");
    for r in exact {
        assert!((r - 1.0).abs() < 0.10, "ratio {r}");
    }
}

/// Class C has 4× the PSD of class B (twice the heights of the same realisation).
#[test]
fn iso8608_class_c_is_four_times_class_b() {
    let b = RoadSpec::iso8608("B", V60).unwrap();
    let c = RoadSpec::iso8608("c", V60).unwrap();
    let (hb, _) = drive(&b, WHEELBASE, DT, 9, 5000);
    let (hc, _) = drive(&c, WHEELBASE, DT, 9, 5000);
    for (x, y) in hb.iter().zip(&hc).skip(1) {
        assert_relative_eq!(*y, 2.0 * x, max_relative = 1e-12);
    }
    let (exact, _) = iso_band_ratios(&c, 13, 20, 4.0);
    println!("class C: measured/(4 Gd_B n0²/(n²+n00²)) per band = {exact:.4?}");
    for r in exact {
        assert!((r - 1.0).abs() < 0.10, "ratio {r}");
    }
}

/// At 60 km/h with a = b = 1.2 m and dt = 1 ms the rear is the front delayed by exactly 144
/// steps (bit for bit), and zero before the delay has elapsed.
#[test]
fn rear_is_front_delayed_by_whole_steps() {
    let spec = RoadSpec::iso8608("B", V60).unwrap();
    let (front, rear) = drive(&spec, WHEELBASE, DT, 3, 5000);
    let delay = 144;
    assert!(front[1..delay].iter().any(|&z| z != 0.0));
    assert!(rear[..=delay].iter().all(|&z| z == 0.0), "rear moved before the delay");
    for k in delay..front.len() {
        assert_eq!(rear[k].to_bits(), front[k - delay].to_bits(), "step {k}");
    }
}

/// At 13 m/s the delay is 184.6 steps: the rear is the linear interpolation of the front at
/// t − (a+b)/v, zero before.
#[test]
fn rear_is_front_delayed_by_fractional_steps() {
    let v = 13.0;
    let spec =
        RoadSpec::Iso8608 { roughness: GD_B, speed_mps: v, n0: ISO_N0, n00: ISO_N00, two_sided: false };
    let (front, rear) = drive(&spec, WHEELBASE, DT, 4, 6000);
    let delay = WHEELBASE / v / DT;
    let scale = front.iter().fold(0.0f64, |m, z| m.max(z.abs()));
    for (k, &r) in rear.iter().enumerate() {
        let pos = k as f64 - delay;
        let expected = if pos < 0.0 {
            0.0
        } else {
            let i = pos.floor() as usize;
            front[i] + (pos - i as f64) * (front[i + 1] - front[i])
        };
        assert!((r - expected).abs() <= 1e-12 * scale, "step {k}: rear {r} expected {expected}");
    }
    assert!(rear[..185].iter().all(|&z| z == 0.0));
    assert!(rear[186] != 0.0);
}

/// A raised-cosine bump peaks at `height_m` at s = L/2, is h/2 at L/4, zero outside
/// [t0, t0 + L/v], and reaches the rear (a+b)/v later; a negative height is a pothole.
#[test]
fn bump_and_pothole_shape() {
    for h in [0.1, -0.08] {
        // 45 km/h, L = 5 m, t0 = 0.5 s: the bump spans steps 500..=900, crest at step 700.
        let spec = RoadSpec::Bump { height_m: h, length_m: 5.0, start_s: 0.5, speed_mps: 12.5 };
        spec.validate().unwrap();
        let (front, rear) = drive(&spec, WHEELBASE, DT, 0, 2000);
        assert_relative_eq!(front[700], h, max_relative = 1e-9);
        assert_relative_eq!(front[600], h / 2.0, max_relative = 1e-9);
        assert_relative_eq!(front[800], h / 2.0, max_relative = 1e-9);
        let (imax, _) = front
            .iter()
            .enumerate()
            .max_by(|x, y| (x.1 * h.signum()).total_cmp(&(y.1 * h.signum())))
            .unwrap();
        assert_eq!(imax, 700);
        for (k, z) in front.iter().enumerate() {
            if !(500..=900).contains(&k) {
                assert_eq!(*z, 0.0, "step {k}");
            } else {
                assert!(z * h.signum() >= 0.0 && z.abs() <= h.abs() * (1.0 + 1e-12), "step {k}: {z}");
            }
        }
        // Rear: 2.4 m / 12.5 m/s = 192 steps later.
        assert_relative_eq!(rear[892], h, max_relative = 1e-9);
        assert!(rear[..692].iter().all(|&z| z == 0.0));
    }
}

/// A replayed profile with an explicit rear plays both tracks sample for sample (no delay),
/// holds the last value past its end, and is linearly interpolated onto a finer plant step.
#[test]
fn profile_with_explicit_rear_and_resampling() {
    let front: Vec<f64> = (0..50).map(|k| 0.01 * (k as f64 * 0.3).sin()).collect();
    let rear: Vec<f64> = (0..50).map(|k| -0.02 * (k as f64 * 0.17).cos()).collect();
    let spec = RoadSpec::Profile {
        front: Arc::from(front.clone()),
        rear: Some(Arc::from(rear.clone())),
        dt: DT,
        speed_mps: 10.0,
    };
    spec.validate().unwrap();
    let (f, r) = drive(&spec, WHEELBASE, DT, 0, 60);
    for k in 0..50 {
        assert_relative_eq!(f[k], front[k], max_relative = 1e-12);
        assert_relative_eq!(r[k], rear[k], max_relative = 1e-12);
    }
    for k in 50..60 {
        assert_eq!(f[k], front[49]);
        assert_eq!(r[k], rear[49]);
    }
    // Profile sampled at 4 ms, plant at 1 ms: straight lines between samples.
    let coarse = RoadSpec::Profile {
        front: Arc::from(front.clone()),
        rear: Some(Arc::from(rear.clone())),
        dt: 4e-3,
        speed_mps: 10.0,
    };
    let (f, r) = drive(&coarse, WHEELBASE, DT, 0, 4 * 49 + 1);
    for k in 0..4 * 49 {
        let (i, frac) = (k / 4, (k % 4) as f64 / 4.0);
        assert_relative_eq!(f[k], front[i] + frac * (front[i + 1] - front[i]), epsilon = 1e-15);
        assert_relative_eq!(r[k], rear[i] + frac * (rear[i + 1] - rear[i]), epsilon = 1e-15);
    }
}

/// A profile without rear track feeds the rear with the front delayed by (a+b)/v.
#[test]
fn profile_without_rear_is_delayed() {
    let front: Vec<f64> = (0..1000).map(|k| 1e-3 * (k as f64 * 0.05).sin() + 1e-4 * k as f64).collect();
    let spec = RoadSpec::Profile { front: Arc::from(front.clone()), rear: None, dt: DT, speed_mps: 20.0 };
    let (f, r) = drive(&spec, WHEELBASE, DT, 0, 1000);
    // 2.4 m / 20 m/s = 120 steps.
    assert!(r[..120].iter().all(|&z| z == 0.0));
    for k in 120..1000 {
        assert_relative_eq!(r[k], f[k - 120], max_relative = 1e-12);
    }
}

/// `resample` interpolates linearly, keeps the span, and decimates.
#[test]
fn resample_is_linear_interpolation() {
    let h = [0.0, 1.0, 4.0, 9.0];
    let up = resample(&h, 1.0, 0.5);
    assert_eq!(up.len(), 7);
    for (u, e) in up.iter().zip([0.0, 0.5, 1.0, 2.5, 4.0, 6.5, 9.0]) {
        assert_relative_eq!(*u, e, epsilon = 1e-12);
    }
    let odd = resample(&h, 1.0, 0.4);
    assert_eq!(odd.len(), 8); // 0, 0.4, ..., 2.8
    for (k, u) in odd.iter().enumerate() {
        let pos = k as f64 * 0.4;
        let i = pos.floor() as usize;
        assert_relative_eq!(*u, h[i] + (pos - i as f64) * (h[i + 1] - h[i]), epsilon = 1e-12);
    }
    let down = resample(&h, 1.0, 2.0);
    assert_eq!(down.len(), 2);
    assert_relative_eq!(down[0], 0.0);
    assert_relative_eq!(down[1], 4.0, epsilon = 1e-12);
    let same = resample(&h, 1e-3, 1e-3);
    assert_eq!(same.len(), 4);
    for (u, e) in same.iter().zip(h) {
        assert_relative_eq!(*u, e, epsilon = 1e-12);
    }
}

/// A flat road is zero everywhere, front and rear.
#[test]
fn flat_road_is_zero() {
    let (f, r) = drive(&RoadSpec::Flat { speed_mps: 20.0 }, WHEELBASE, DT, 7, 3000);
    assert!(f.iter().chain(&r).all(|&z| z == 0.0));
}

/// The paper's literal road (no n0 factor) is rougher than ISO class B of the same G0: exactly
/// √2/n0 ≈ 14× in RMS for the same cut-off and noise, and > 5× with the paper's f0 = 0.01 Hz.
#[test]
fn literal_road_is_much_rougher_than_iso() {
    let rms = |x: &[f64]| (x.iter().map(|z| z * z).sum::<f64>() / x.len() as f64).sqrt();
    let iso = RoadSpec::iso8608("B", V60).unwrap();
    let same_pole = RoadSpec::Literal { roughness: GD_B, f0_hz: ISO_N00 * V60, speed_mps: V60 };
    same_pole.validate().unwrap();
    let n = 200_000;
    let (a, _) = drive(&iso, WHEELBASE, DT, 21, n);
    let (b, _) = drive(&same_pole, WHEELBASE, DT, 21, n);
    let ratio = rms(&b) / rms(&a);
    println!("literal/ISO RMS, same f0 and seed: {ratio:.4} (√2/n0 = {:.4})", 2f64.sqrt() / ISO_N0);
    assert_relative_eq!(ratio, 2f64.sqrt() / ISO_N0, max_relative = 1e-9);
    let paper = RoadSpec::Literal { roughness: GD_B, f0_hz: 0.01, speed_mps: V60 };
    let (c, _) = drive(&paper, WHEELBASE, DT, 22, 500_000);
    let (d, _) = drive(&iso, WHEELBASE, DT, 23, 500_000);
    let ratio = rms(&c) / rms(&d);
    println!("literal (f0 = 0.01 Hz)/ISO B RMS over 500 s: {ratio:.2}");
    assert!(ratio > 5.0, "ratio {ratio}");
}

#[test]
fn buffers_a_user_sizes_are_bounded_with_an_error_not_an_abort() {
    let slow = RoadSpec::Flat { speed_mps: 1e-7 };
    let err = RoadState::new(&slow, 2.4, 1e-3, 0).unwrap_err().to_string();
    assert!(err.contains("speed_mps") && err.contains("rear delay line"), "{err}");
    let long = RoadSpec::Profile { front: vec![0.0, 0.1].into(), rear: None, dt: 1e9, speed_mps: 10.0 };
    let err = RoadState::new(&long, 2.4, 1e-3, 0).unwrap_err().to_string();
    assert!(err.contains("dt") && err.contains("resampled"), "{err}");
    assert!(halfcar::memory::try_with_capacity::<f64>("x", usize::MAX / 2).is_err());
    assert!(halfcar::memory::check_budget("duration", 1e9, 1e18, "less").is_err());
}
