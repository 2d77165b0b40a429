//! Road inputs: ISO 8608 random roads, the paper's literal form, bumps and potholes, flat, and
//! replayed profiles. The rear wheel sees the front input delayed by `(a+b)/v`, same realisation.
use std::borrow::Cow;
use std::sync::Arc;

use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_pcg::Pcg64;

use crate::error::{finite, positive, Error, Result};
use crate::memory::{check_samples, try_filled};
use crate::snapshot::{check_len, corrupt};
use serde::{Deserialize, Serialize};

/// ISO 8608 reference spatial frequency `n0`, cycles/m.
pub const ISO_N0: f64 = 0.1;
/// Default low cut-off spatial frequency `n00` of the filtered white noise, cycles/m.
pub const ISO_N00: f64 = 0.011;
/// ISO 8608 classes A–H: geometric mean `Gd(n0)` of each class, m³.
pub const ISO_CLASSES: [(char, f64); 8] = [
    ('A', 16e-6),
    ('B', 64e-6),
    ('C', 256e-6),
    ('D', 1024e-6),
    ('E', 4096e-6),
    ('F', 16384e-6),
    ('G', 65536e-6),
    ('H', 262144e-6),
];

/// `Gd(n0)` (m³) of the ISO 8608 class named by one letter A–H (case-insensitive).
pub fn iso_class_roughness(class: &str) -> Result<f64> {
    let upper = class.trim().to_ascii_uppercase();
    ISO_CLASSES
        .iter()
        .find(|(c, _)| upper.len() == 1 && upper.starts_with(*c))
        .map(|(_, g)| *g)
        .ok_or_else(|| Error::invalid("road_class", class, "one of A, B, C, D, E, F, G, H"))
}

/// What road a car drives on. Every kind carries the speed, which sets the rear delay.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum RoadSpec {
    /// Perfectly flat road.
    Flat {
        /// Vehicle speed, m/s.
        speed_mps: f64,
    },
    /// ISO 8608 random road as filtered white noise,
    /// `żg = −2π n00 v zg + 2π n0 √(Gd v / 2) w(t)`, whose one-sided displacement PSD is
    /// `Gd (n0/n)²` above `n00` (paper-notes R1–R3). With `two_sided` the gain is
    /// `2π n0 √(Gd v)`, as much of the suspension literature writes it: the one-sided PSD is then
    /// `2 Gd (n0/n)²` and every RMS figure is √2 larger.
    Iso8608 {
        /// `Gd(n0)`, m³.
        roughness: f64,
        /// Vehicle speed, m/s.
        speed_mps: f64,
        /// Reference spatial frequency `n0`, cycles/m.
        n0: f64,
        /// Low cut-off spatial frequency `n00`, cycles/m.
        n00: f64,
        /// Read `Gd` as a two-sided PSD level (gain `2π n0 √(Gd v)`).
        two_sided: bool,
    },
    /// The paper's literal eq. 1 with its sign corrected: `żg = −2π f0 zg + 2π √(G0 v) w(t)`
    /// (no `n0` factor: about 10× rougher than the ISO class of the same `G0`).
    Literal {
        /// `G0`, m³.
        roughness: f64,
        /// Low cut-off frequency `f0`, Hz.
        f0_hz: f64,
        /// Vehicle speed, m/s.
        speed_mps: f64,
    },
    /// Raised-cosine bump `z = h/2 (1 − cos(2π v (t − t0)/L))` for `0 ≤ v (t − t0) ≤ L`
    /// (negative `h` is a pothole).
    Bump {
        /// Height `h`, m (negative for a pothole).
        height_m: f64,
        /// Length `L` along the road, m.
        length_m: f64,
        /// Time `t0` at which the front wheel reaches it, s.
        start_s: f64,
        /// Vehicle speed, m/s.
        speed_mps: f64,
    },
    /// A replayed profile sampled every `dt` (s), starting at t = 0.
    Profile {
        /// Front heights, m.
        front: Arc<[f64]>,
        /// Rear heights, m; `None` = the front delayed by `(a+b)/v`.
        rear: Option<Arc<[f64]>>,
        /// Sample period, s.
        dt: f64,
        /// Vehicle speed, m/s (sets the rear delay).
        speed_mps: f64,
    },
}

impl RoadSpec {
    /// ISO 8608 road of class `class` (A–H) at `speed_mps`.
    pub fn iso8608(class: &str, speed_mps: f64) -> Result<Self> {
        let spec = RoadSpec::Iso8608 {
            roughness: iso_class_roughness(class)?,
            speed_mps,
            n0: ISO_N0,
            n00: ISO_N00,
            two_sided: false,
        };
        spec.validate()?;
        Ok(spec)
    }

    /// Vehicle speed, m/s.
    pub fn speed_mps(&self) -> f64 {
        match self {
            RoadSpec::Flat { speed_mps }
            | RoadSpec::Iso8608 { speed_mps, .. }
            | RoadSpec::Literal { speed_mps, .. }
            | RoadSpec::Bump { speed_mps, .. }
            | RoadSpec::Profile { speed_mps, .. } => *speed_mps,
        }
    }

    /// Check every field.
    pub fn validate(&self) -> Result<()> {
        positive("speed_mps", self.speed_mps())?;
        match self {
            RoadSpec::Flat { .. } => {}
            RoadSpec::Iso8608 { roughness, n0, n00, .. } => {
                positive("roughness", *roughness)?;
                positive("n0", *n0)?;
                positive("n00", *n00)?;
            }
            RoadSpec::Literal { roughness, f0_hz, .. } => {
                positive("roughness", *roughness)?;
                positive("f0_hz", *f0_hz)?;
            }
            RoadSpec::Bump { height_m, length_m, start_s, .. } => {
                finite("height_m", *height_m)?;
                positive("length_m", *length_m)?;
                finite("start_s", *start_s)?;
            }
            RoadSpec::Profile { front, rear, dt, .. } => {
                positive("dt", *dt)?;
                check_profile("front", front)?;
                if let Some(rear) = rear {
                    check_profile("rear", rear)?;
                    if rear.len() != front.len() {
                        return Err(Error::range(
                            "rear",
                            rear.len() as f64,
                            format!("the same length as front ({} samples)", front.len()),
                        ));
                    }
                }
            }
        }
        Ok(())
    }

    /// The time span the road is defined over, s (`inf` for generated roads).
    pub fn duration(&self) -> f64 {
        match self {
            RoadSpec::Profile { front, dt, .. } => front.len().saturating_sub(1) as f64 * dt,
            _ => f64::INFINITY,
        }
    }

    /// `Ok` when the road covers `duration` seconds of driving.
    pub fn check_covers(&self, duration: f64) -> Result<()> {
        let have = self.duration();
        if have + 1e-9 < duration {
            return Err(Error::range(
                "road profile duration (s)",
                have,
                format!(">= the simulated duration {duration} s"),
            ));
        }
        Ok(())
    }
}

fn check_profile(field: &str, heights: &[f64]) -> Result<()> {
    if heights.len() < 2 {
        return Err(Error::range(field, heights.len() as f64, "at least 2 samples"));
    }
    if let Some((i, v)) = heights.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(Error::range(format!("{field}[{i}]"), *v, "a finite height in m"));
    }
    Ok(())
}

/// The exact sampling of `ż = −a z + √q w(t)` at period `dt` (s), pole `a` (1/s), white-noise
/// intensity `q` (m²/s): `z⁺ = decay z + sigma ξ`, `ξ ~ N(0, 1)`; returns `(decay, sigma)`.
pub fn sampled_first_order(a: f64, q: f64, dt: f64) -> (f64, f64) {
    let decay = (-a * dt).exp();
    (decay, (q * (1.0 - decay * decay) / (2.0 * a)).sqrt())
}

/// The white-noise intensity `q` (m²/s) of the ISO 8608 road of roughness `Gd(n0)` (m³) at
/// `speed_mps`, one-sided (`(2π n0)² Gd v / 2`) or two-sided (`(2π n0)² Gd v`).
pub fn iso8608_intensity(roughness: f64, n0: f64, speed_mps: f64, two_sided: bool) -> f64 {
    let gain = 2.0 * std::f64::consts::PI * n0;
    gain * gain * roughness * speed_mps / if two_sided { 1.0 } else { 2.0 }
}

/// First-order Gauss–Markov (Ornstein–Uhlenbeck) process `ż = −a z + √q w(t)`, sampled exactly.
#[derive(Debug, Clone)]
struct FilteredNoise {
    decay: f64,
    sigma: f64,
    z: f64,
}

impl FilteredNoise {
    /// Pole `a` (1/s), white-noise intensity `q` (m²/s), sample period `dt` (s).
    fn new(a: f64, q: f64, dt: f64) -> Self {
        let (decay, sigma) = sampled_first_order(a, q, dt);
        FilteredNoise { decay, sigma, z: 0.0 }
    }

    fn next(&mut self, rng: &mut Pcg64) -> f64 {
        let xi: f64 = StandardNormal.sample(rng);
        self.z = self.decay * self.z + self.sigma * xi;
        self.z
    }
}

#[derive(Debug, Clone)]
enum Source {
    Flat,
    Noise(FilteredNoise),
    Bump { height: f64, length: f64, start: f64, speed: f64 },
    Samples(Arc<[f64]>),
}

/// What a snapshot stores of a [`RoadState`]: its spec, wheelbase and plant step (the source,
/// its filter gains and resampled profiles are rebuilt from them) and where it is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RoadSnapshot<'a> {
    spec: RoadSpec,
    /// Wheelbase, m.
    wheelbase: f64,
    /// Plant step, s.
    dt: f64,
    #[serde(with = "crate::snapshot::pcg64")]
    rng: Pcg64,
    /// State of the filtered noise, m (0 for other sources).
    z: f64,
    step: usize,
    /// The front heights of the delay line, m.
    history: Cow<'a, [f64]>,
    /// Heights at t = 0 and now, front and rear, m.
    initial: f64,
    front: f64,
    rear: f64,
}

/// One car's road while it drives: front heights sample by sample at the plant step, and the
/// rear heights from a delay line of the front. No allocation per step.
#[derive(Debug, Clone)]
pub struct RoadState {
    /// The spec this road was built from (what a snapshot rebuilds it from).
    spec: RoadSpec,
    source: Source,
    /// Wheelbase the rear delay is for, m.
    wheelbase: f64,
    rear_samples: Option<Arc<[f64]>>,
    rng: Pcg64,
    dt: f64,
    /// Vehicle speed of the spec, m/s.
    speed: f64,
    step: usize,
    /// Front heights of the last `history.len()` steps, a ring indexed by step.
    history: Vec<f64>,
    /// `step % history.len()`, kept as the ring's write position (no division per step).
    slot: usize,
    /// Rear delay in plant steps, split into whole steps and a fraction.
    delay_steps: usize,
    delay_frac: f64,
    /// Front height at t = 0, which the road holds before t = 0.
    initial: f64,
    front: f64,
    rear: f64,
}

/// Resample `heights` (period `from`) onto period `to` by linear interpolation, holding the last
/// value past the end.
pub fn resample(heights: &[f64], from: f64, to: f64) -> Vec<f64> {
    if heights.is_empty() {
        return Vec::new();
    }
    let span = (heights.len() - 1) as f64 * from;
    let n = (span / to + 1e-9).floor() as usize + 1;
    (0..n)
        .map(|k| {
            let pos = k as f64 * to / from;
            let i = (pos.floor() as usize).min(heights.len() - 1);
            let frac = pos - i as f64;
            match heights.get(i + 1) {
                Some(next) => heights[i] + frac * (next - heights[i]),
                None => heights[i],
            }
        })
        .collect()
}

impl RoadState {
    /// A road `spec` for a car of wheelbase `wheelbase` (m), sampled at the plant step `dt` (s),
    /// with random stream `seed`. `spec` must have been validated. Errors when a buffer would be
    /// too large: the rear delay line (`wheelbase / speed / dt` samples, so a speed far too low
    /// for `dt`) or a profile resampled at `dt` (at most [`crate::memory::MAX_BUFFER_SAMPLES`] each).
    pub fn new(spec: &RoadSpec, wheelbase: f64, dt: f64, seed: u64) -> Result<Self> {
        let speed = spec.speed_mps();
        let delay = wheelbase / speed / dt;
        let delay_steps = check_samples("speed_mps", speed, delay.floor() + 2.0, "the rear delay line")? - 2;
        if let RoadSpec::Profile { front, dt: from, .. } = spec {
            let span = front.len().saturating_sub(1) as f64 * from;
            check_samples("dt", *from, span / dt + 1.0, "the profile resampled at the plant step")?;
        }
        let two_pi = 2.0 * std::f64::consts::PI;
        let mut rear_samples = None;
        let source = match spec {
            RoadSpec::Flat { .. } => Source::Flat,
            RoadSpec::Iso8608 { roughness, n0, n00, two_sided, .. } => {
                let intensity = iso8608_intensity(*roughness, *n0, speed, *two_sided);
                Source::Noise(FilteredNoise::new(two_pi * n00 * speed, intensity, dt))
            }
            RoadSpec::Literal { roughness, f0_hz, .. } => {
                Source::Noise(FilteredNoise::new(two_pi * f0_hz, two_pi * two_pi * roughness * speed, dt))
            }
            RoadSpec::Bump { height_m, length_m, start_s, .. } => {
                Source::Bump { height: *height_m, length: *length_m, start: *start_s, speed }
            }
            RoadSpec::Profile { front, rear, dt: from, .. } => {
                rear_samples = rear.as_ref().map(|r| Arc::from(resample(r, *from, dt)));
                Source::Samples(Arc::from(resample(front, *from, dt)))
            }
        };
        let mut road = RoadState {
            spec: spec.clone(),
            source,
            wheelbase,
            rear_samples,
            rng: Pcg64::seed_from_u64(seed),
            dt,
            speed,
            step: 0,
            history: try_filled("road delay line", delay_steps + 2, 0.0)?,
            slot: 0,
            delay_steps,
            delay_frac: delay - delay_steps as f64,
            initial: 0.0,
            front: 0.0,
            rear: 0.0,
        };
        road.reset(seed);
        Ok(road)
    }

    /// The spec this road was built from.
    pub fn spec(&self) -> &RoadSpec {
        &self.spec
    }

    /// What the road was built from and where it is (RNG position, filter state, delay line),
    /// for a snapshot.
    pub fn snapshot(&self) -> RoadSnapshot<'_> {
        RoadSnapshot {
            spec: self.spec.clone(),
            wheelbase: self.wheelbase,
            dt: self.dt,
            rng: self.rng.clone(),
            z: match &self.source {
                Source::Noise(noise) => noise.z,
                _ => 0.0,
            },
            step: self.step,
            history: Cow::Borrowed(&self.history),
            initial: self.initial,
            front: self.front,
            rear: self.rear,
        }
    }

    /// The road of a [`RoadState::snapshot`], rebuilt from its spec (validated) and put where
    /// it was.
    pub fn restore(s: RoadSnapshot<'_>) -> Result<Self> {
        s.spec.validate().map_err(corrupt)?;
        positive("wheelbase", s.wheelbase).and_then(|_| positive("dt", s.dt)).map_err(corrupt)?;
        let mut road = RoadState::new(&s.spec, s.wheelbase, s.dt, 0).map_err(corrupt)?;
        check_len("road delay line", s.history.len(), road.history.len())?;
        road.rng = s.rng;
        if let Source::Noise(noise) = &mut road.source {
            noise.z = s.z;
        }
        road.step = s.step;
        road.slot = s.step % road.history.len();
        road.history.copy_from_slice(&s.history);
        road.initial = s.initial;
        road.front = s.front;
        road.rear = s.rear;
        Ok(road)
    }

    /// Back to t = 0 with a fresh random stream `seed`.
    pub fn reset(&mut self, seed: u64) {
        self.rng = Pcg64::seed_from_u64(seed);
        if let Source::Noise(noise) = &mut self.source {
            noise.z = 0.0;
        }
        self.history.fill(0.0);
        self.step = 0;
        self.slot = 0;
        self.front = self.front_at(0);
        self.initial = self.front;
        self.history[0] = self.front;
        self.rear = self.rear_at(0);
    }

    fn front_at(&mut self, step: usize) -> f64 {
        match &mut self.source {
            Source::Flat => 0.0,
            Source::Noise(noise) => {
                if step == 0 {
                    0.0
                } else {
                    noise.next(&mut self.rng)
                }
            }
            Source::Bump { height, length, start, speed } => {
                let s = *speed * (step as f64 * self.dt - *start);
                if (0.0..=*length).contains(&s) {
                    0.5 * *height * (1.0 - (2.0 * std::f64::consts::PI * s / *length).cos())
                } else {
                    0.0
                }
            }
            Source::Samples(samples) => samples[step.min(samples.len() - 1)],
        }
    }

    /// Front height (m) `ago` plant steps ago, for `ago` up to [`RoadState::history_len`] − 1,
    /// from the ring; before t = 0 the road holds its initial height.
    #[inline]
    pub fn front_ago(&self, ago: usize) -> f64 {
        let len = self.history.len();
        if ago > self.step {
            self.initial
        } else if ago < len {
            // (step − ago) mod len from the write position, without a division.
            self.history[if ago <= self.slot { self.slot - ago } else { self.slot + len - ago }]
        } else {
            self.history[(self.step - ago) % len]
        }
    }

    fn rear_at(&self, step: usize) -> f64 {
        if let Some(rear) = &self.rear_samples {
            return rear[step.min(rear.len() - 1)];
        }
        // Linear interpolation between the front samples that bracket t − (a+b)/v.
        let newer = self.front_ago(self.delay_steps);
        let older = self.front_ago(self.delay_steps + 1);
        newer + self.delay_frac * (older - newer)
    }

    /// Number of front heights the ring keeps (now and the `history_len − 1` steps before).
    #[inline]
    pub fn history_len(&self) -> usize {
        self.history.len()
    }

    /// Plant steps since the reset.
    #[inline]
    pub fn step_count(&self) -> usize {
        self.step
    }

    /// The rear delay `(a+b)/v` in plant steps, as whole steps and a fraction in `[0, 1)`: the rear
    /// height is `(1 − frac) f[k − steps] + frac f[k − steps − 1]` of the front heights `f`.
    #[inline]
    pub fn rear_delay(&self) -> (usize, f64) {
        (self.delay_steps, self.delay_frac)
    }

    /// Whether the rear heights are the front's delayed (every kind but a profile given its own
    /// rear heights).
    pub fn rear_is_delayed_front(&self) -> bool {
        self.rear_samples.is_none()
    }

    /// A copy of this road whose ring keeps at least `history` front heights, run `steps` plant
    /// steps ahead of this one (same realisation): a look-ahead of the road `steps` steps into
    /// the future. Errors when the ring would be too large.
    pub fn lookahead(&self, steps: usize, history: usize) -> Result<RoadState> {
        let mut ahead = self.clone();
        let len = history.max(self.history.len());
        if len > self.history.len() {
            let mut ring = try_filled("road look-ahead ring", len, self.initial)?;
            for ago in 0..=self.step.min(self.history.len() - 1) {
                ring[(self.step - ago) % len] = self.front_ago(ago);
            }
            ahead.history = ring;
            ahead.slot = ahead.step % len;
        }
        for _ in 0..steps {
            ahead.advance();
        }
        Ok(ahead)
    }

    /// Vehicle speed of the road's spec, m/s.
    #[inline]
    pub fn speed_mps(&self) -> f64 {
        self.speed
    }

    /// Heights `[front, rear]` (m) at the current step.
    #[inline]
    pub fn heights(&self) -> [f64; 2] {
        [self.front, self.rear]
    }

    /// Hint the cache to load the part of the delay line the next control period of `steps`
    /// plant steps writes and reads (the ring just past the write position).
    #[inline(always)]
    pub fn prefetch(&self, steps: usize) {
        let len = self.history.len();
        for ahead in (1..=steps + 2).step_by(crate::cache::LINE / 8).chain([steps + 2]) {
            crate::cache::prefetch(&self.history[(self.slot + ahead) % len]);
        }
    }

    /// Advance one plant step and return the new heights `[front, rear]` (m).
    #[inline]
    pub fn advance(&mut self) -> [f64; 2] {
        self.step += 1;
        self.front = self.front_at(self.step);
        self.slot = if self.slot + 1 == self.history.len() { 0 } else { self.slot + 1 };
        self.history[self.slot] = self.front;
        self.rear = self.rear_at(self.step);
        [self.front, self.rear]
    }
}
