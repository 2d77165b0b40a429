//! ISO 2631-1 frequency weighting Wk (vertical whole-body vibration), as a cascade of bilinear
//! biquads. |Wk| ≈ 0.482 at 1 Hz, 1.054 at 6.3 Hz, 0.636 at 20 Hz.
use crate::model::plant::Lanes;
use std::f64::consts::PI;

/// One step of a biquad section per lane: coefficients `n[k][l]`, `d[k][l]`, memory `s[k][l]`.
#[inline(always)]
fn biquad_lanes<const L: usize>(
    n: &[Lanes<L>; 3],
    d: &[Lanes<L>; 2],
    s: &mut [Lanes<L>; 2],
    x: Lanes<L>,
) -> Lanes<L> {
    let mut y = [0.0; L];
    for l in 0..L {
        y[l] = n[0][l] * x[l] + s[0][l];
        s[0][l] = n[1][l] * x[l] - d[0][l] * y[l] + s[1][l];
        s[1][l] = n[2][l] * x[l] - d[1][l] * y[l];
    }
    y
}

/// One second-order section `y = (n0 + n1 z⁻¹ + n2 z⁻²)/(1 + d1 z⁻¹ + d2 z⁻²) x`, direct form II
/// transposed.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Biquad {
    n: [f64; 3],
    d: [f64; 2],
    s: [f64; 2],
}

impl Biquad {
    /// `y = x`.
    const IDENTITY: Biquad = Biquad { n: [1.0, 0.0, 0.0], d: [0.0, 0.0], s: [0.0; 2] };

    /// Bilinear transform of `(b0 + b1 s + b2 s²)/(a0 + a1 s + a2 s²)`, prewarped at `warp_rad_s`.
    fn bilinear(b: [f64; 3], a: [f64; 3], warp_rad_s: f64, dt: f64) -> Self {
        let c = warp_rad_s / (warp_rad_s * dt / 2.0).tan();
        let map = |p: [f64; 3]| {
            [p[0] + p[1] * c + p[2] * c * c, 2.0 * p[0] - 2.0 * p[2] * c * c, p[0] - p[1] * c + p[2] * c * c]
        };
        let (n, d) = (map(b), map(a));
        Biquad { n: [n[0] / d[0], n[1] / d[0], n[2] / d[0]], d: [d[1] / d[0], d[2] / d[0]], s: [0.0; 2] }
    }

    #[inline]
    fn step(&mut self, x: f64) -> f64 {
        let (n, d) = (self.n.map(|v| [v]), self.d.map(|v| [v]));
        let mut s = self.s.map(|v| [v]);
        let [y] = biquad_lanes(&n, &d, &mut s, [x]);
        self.s = s.map(|[v]| v);
        y
    }

    /// Complex gain at `omega_t = ω·dt` as (re, im).
    fn response(&self, omega_t: f64) -> (f64, f64) {
        let z1 = (omega_t.cos(), -omega_t.sin());
        let z2 = ((2.0 * omega_t).cos(), -(2.0 * omega_t).sin());
        let num = (self.n[0] + self.n[1] * z1.0 + self.n[2] * z2.0, self.n[1] * z1.1 + self.n[2] * z2.1);
        let den = (1.0 + self.d[0] * z1.0 + self.d[1] * z2.0, self.d[0] * z1.1 + self.d[1] * z2.1);
        let mag2 = den.0 * den.0 + den.1 * den.1;
        ((num.0 * den.0 + num.1 * den.1) / mag2, (num.1 * den.0 - num.0 * den.1) / mag2)
    }
}

/// The Wk weighting filter for signals sampled every `dt` seconds.
#[derive(Debug, Clone, PartialEq)]
pub struct WkFilter {
    sections: [Biquad; 4],
    dt: f64,
}

impl WkFilter {
    /// Wk for sample period `dt` (s). The 100 Hz band-limiting low-pass needs 100 Hz below the
    /// Nyquist frequency `1/(2 dt)`; at `dt >= 5 ms` (e.g. a 10 ms control period) it is left out
    /// (a signal sampled that slowly has nothing above 100 Hz to limit), and the other sections,
    /// all below 13 Hz, are kept.
    pub fn new(dt: f64) -> Self {
        let w = |f: f64| 2.0 * PI * f;
        let q1 = std::f64::consts::FRAC_1_SQRT_2;
        let (w1, w2, w3, w4, w5, w6) = (w(0.4), w(100.0), w(12.5), w(12.5), w(2.37), w(3.35));
        let (q4, q5, q6) = (0.63, 0.91, 0.91);
        let sections = [
            // Band limit: high-pass at 0.4 Hz, low-pass at 100 Hz (Butterworth).
            Biquad::bilinear([0.0, 0.0, 1.0], [w1 * w1, w1 / q1, 1.0], w1, dt),
            if w2 * dt < PI {
                Biquad::bilinear([w2 * w2, 0.0, 0.0], [w2 * w2, w2 / q1, 1.0], w2, dt)
            } else {
                Biquad::IDENTITY
            },
            // Acceleration-velocity transition.
            Biquad::bilinear([1.0, 1.0 / w3, 0.0], [1.0, 1.0 / (q4 * w4), 1.0 / (w4 * w4)], w4, dt),
            // Upward step.
            Biquad::bilinear([w5 * w5, w5 / q5, 1.0], [w6 * w6, w6 / q6, 1.0], w5, dt),
        ];
        WkFilter { sections, dt }
    }

    /// Filter one sample.
    #[inline]
    pub fn step(&mut self, x: f64) -> f64 {
        self.sections.iter_mut().fold(x, |v, s| s.step(v))
    }

    /// The filter memory (two values per section), for snapshots.
    pub fn memory(&self) -> [f64; 8] {
        std::array::from_fn(|i| self.sections[i / 2].s[i % 2])
    }

    /// Set the filter memory from [`WkFilter::memory`].
    pub fn set_memory(&mut self, m: [f64; 8]) {
        for (i, v) in m.into_iter().enumerate() {
            self.sections[i / 2].s[i % 2] = v;
        }
    }

    /// Clear the filter memory.
    pub fn reset(&mut self) {
        for s in &mut self.sections {
            s.s = [0.0; 2];
        }
    }

    /// |Wk| of this discrete filter at `freq_hz`.
    pub fn gain(&self, freq_hz: f64) -> f64 {
        let wt = 2.0 * PI * freq_hz * self.dt;
        let (re, im) = self.sections.iter().fold((1.0, 0.0), |(re, im), s| {
            let (r, i) = s.response(wt);
            (re * r - im * i, re * i + im * r)
        });
        re.hypot(im)
    }
}

/// `L` [`WkFilter`]s stepped lane by lane, each bit for bit its own [`WkFilter::step`]: the
/// coefficients and memory gathered once ([`WkLanes::load`]) for a run of samples, the memory
/// written back by [`WkLanes::store`].
#[derive(Debug, Clone, Copy)]
pub struct WkLanes<const L: usize> {
    n: [[Lanes<L>; 3]; 4],
    d: [[Lanes<L>; 2]; 4],
    s: [[Lanes<L>; 2]; 4],
}

impl<const L: usize> WkLanes<L> {
    /// The filters of `f`, lane `l` from `f[l]`.
    #[inline(always)]
    pub fn load(f: [&WkFilter; L]) -> Self {
        let sec = |k: usize| f.map(|f| &f.sections[k]);
        WkLanes {
            n: std::array::from_fn(|k| std::array::from_fn(|j| sec(k).map(|b| b.n[j]))),
            d: std::array::from_fn(|k| std::array::from_fn(|j| sec(k).map(|b| b.d[j]))),
            s: std::array::from_fn(|k| std::array::from_fn(|j| sec(k).map(|b| b.s[j]))),
        }
    }

    /// Filter one sample per lane.
    #[inline(always)]
    pub fn step(&mut self, x: Lanes<L>) -> Lanes<L> {
        let mut v = x;
        for k in 0..4 {
            v = biquad_lanes(&self.n[k], &self.d[k], &mut self.s[k], v);
        }
        v
    }

    /// Write the memory back into the filters it was loaded from.
    #[inline(always)]
    pub fn store(&self, f: [&mut WkFilter; L]) {
        for (l, f) in f.into_iter().enumerate() {
            for (k, b) in f.sections.iter_mut().enumerate() {
                b.s = [self.s[k][0][l], self.s[k][1][l]];
            }
        }
    }
}
