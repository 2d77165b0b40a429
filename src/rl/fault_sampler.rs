//! Random actuator faults: per episode and per car, which actuators fail, the fault kind, its
//! magnitude and its onset, with one `severity ∈ [0, 1]` knob that scales how likely and how
//! strong the faults are (0 = healthy cars).
//!
//! # Distributions (exact; `tests/fault_sampler.rs` checks them)
//! With severity `s`, the front and then the rear actuator are drawn independently, each from
//! six uniforms `u0..u5 ∈ [0, 1)` taken in that order whatever the outcome (so one draw always
//! consumes 12 numbers, and raising `s` with the same seed makes the same faults stronger):
//! - fails when `u0 < s · failure_probability`, else healthy ([`FaultKind::None`], onset 0);
//! - kind `kinds[⌊u1 · K⌋]`, uniform over the `K` configured kinds;
//! - magnitude, by kind:
//!   - `gain`: `δ = 1 − s (1 − gain_min) u2`, uniform on `[1 − s (1 − gain_min), 1]`;
//!   - `bias`: `b = s · bias_max_n · (2 u2 − 1)`, uniform on `[−s B, s B]` N;
//!   - `stuck`, `dead`: none;
//!   - `intermittent`: period uniform on `intermittent_period_s` (`u2`), duty uniform on
//!     `intermittent_duty` (`u3`), effectiveness while acting `1 − s (1 − intermittent_min) u4`;
//!   - `drift`: rate uniform on `drift_rate_per_s` (`u2`), floor `1 − s (1 − drift_floor_min) u3`;
//! - onset uniform on `onset_s` (`u5`).
//!
//! `actuators` says which may fail: `both` (the above), `front` or `rear` (the other's draw is
//! made and discarded: healthy), or `one` (a 13th uniform `u` keeps the front's draw when
//! `u < 0.5`, else the rear's; the other is healthy). With `failure_probability = 1` and
//! severity 1, `front`, `rear` and `one` fail exactly one actuator.
//!
//! # Streams
//! [`FaultSamplerConfig::draw`] takes the car's seed and episode index: the draw comes from a
//! [`Pcg64`] seeded with `derive_seed(episode_seed(seed, episode), FAULT_STREAM)`, where
//! [`episode_seed`] is the seed the environment gives that car's episode. It depends on nothing
//! else: not on the number of cars, the thread count, or draws of other cars.
use rand::{Rng, RngExt, SeedableRng};
use rand_pcg::Pcg64;

use crate::error::{in_range, Error, Result};
use crate::model::car::{derive_seed, FAULT_STREAM};
use crate::model::fault::{ActuatorFault, Fault, FaultKind};
use crate::rl::env::RESET_STREAM;
use serde::{Deserialize, Serialize};

/// The fault kinds a sampler can draw.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum SampledKind {
    /// Partial loss of effectiveness.
    Gain,
    /// Constant extra force.
    Bias,
    /// Seized actuator.
    Stuck,
    /// Dead actuator.
    Dead,
    /// On/off fault.
    Intermittent,
    /// Slowly drifting gain.
    Drift,
}

impl SampledKind {
    /// Every kind, in the order of [`KIND_NAMES`].
    pub const ALL: [SampledKind; 6] = [
        SampledKind::Gain,
        SampledKind::Bias,
        SampledKind::Stuck,
        SampledKind::Dead,
        SampledKind::Intermittent,
        SampledKind::Drift,
    ];

    /// Parse one of [`KIND_NAMES`].
    pub fn parse(name: &str) -> Result<Self> {
        KIND_NAMES
            .iter()
            .position(|k| *k == name)
            .map(|i| SampledKind::ALL[i])
            .ok_or_else(|| Error::invalid("kinds", name, format!("one of {}", KIND_NAMES.join(", "))))
    }

    /// The name `parse` accepts.
    pub fn name(self) -> &'static str {
        KIND_NAMES[self as usize]
    }
}

/// Which actuators a sampler may fail.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum SampledActuators {
    /// Each independently.
    #[default]
    Both,
    /// The front only.
    Front,
    /// The rear only.
    Rear,
    /// One of the two, drawn uniformly per episode.
    One,
}

/// Names of [`SampledActuators`], in its order.
pub const ACTUATOR_CHOICES: [&str; 4] = ["both", "front", "rear", "one"];

impl SampledActuators {
    /// Parse one of [`ACTUATOR_CHOICES`].
    pub fn parse(name: &str) -> Result<Self> {
        const ALL: [SampledActuators; 4] =
            [SampledActuators::Both, SampledActuators::Front, SampledActuators::Rear, SampledActuators::One];
        ACTUATOR_CHOICES.iter().position(|k| *k == name).map(|i| ALL[i]).ok_or_else(|| {
            Error::invalid("actuators", name, format!("one of {}", ACTUATOR_CHOICES.join(", ")))
        })
    }

    /// The name `parse` accepts.
    pub fn name(self) -> &'static str {
        ACTUATOR_CHOICES[self as usize]
    }
}

/// Names of the sampled kinds.
pub const KIND_NAMES: [&str; 6] = ["gain", "bias", "stuck", "dead", "intermittent", "drift"];

/// Integer code of a fault kind (0 none, then 1 + the index in [`KIND_NAMES`]).
pub fn kind_code(kind: &FaultKind) -> u8 {
    match kind {
        FaultKind::None => 0,
        FaultKind::Gain { .. } => 1,
        FaultKind::Bias { .. } => 2,
        FaultKind::Stuck => 3,
        FaultKind::Dead => 4,
        FaultKind::Intermittent { .. } => 5,
        FaultKind::Drift { .. } => 6,
    }
}

/// The seed of episode `episode` of a car seeded `seed` (episode 0 is the seeded reset; the
/// following unseeded resets are numbered 1, 2, ...), as [`crate::rl::env::EnvCar::reset`] derives it.
pub fn episode_seed(seed: u64, episode: u64) -> u64 {
    if episode == 0 {
        seed
    } else {
        derive_seed(seed, RESET_STREAM.wrapping_add(episode))
    }
}

/// The random stream of the fault draw of the episode seeded `episode_seed`.
pub fn fault_rng(episode_seed: u64) -> Pcg64 {
    Pcg64::seed_from_u64(derive_seed(episode_seed, FAULT_STREAM))
}

/// Settings of the fault sampler; see the module docs for the exact distributions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FaultSamplerConfig {
    /// How likely and how strong faults are, in [0, 1] (0 = healthy).
    pub severity: f64,
    /// Kinds drawn from, uniformly; non-empty, no repeats.
    pub kinds: Vec<SampledKind>,
    /// Probability that an actuator fails at severity 1, in [0, 1] (it scales with severity).
    pub failure_probability: f64,
    /// Smallest gain-loss effectiveness at severity 1, in [0, 1].
    pub gain_min: f64,
    /// Largest bias force at severity 1, N (>= 0).
    pub bias_max_n: f64,
    /// Range of the intermittent period, s: `0 < low <= high`.
    pub intermittent_period_s: (f64, f64),
    /// Range of the intermittent duty: `0 < low <= high <= 1`.
    pub intermittent_duty: (f64, f64),
    /// Smallest effectiveness while an intermittent fault acts, at severity 1, in [0, 1].
    pub intermittent_min: f64,
    /// Range of the drift rate, 1/s: `0 <= low <= high`.
    pub drift_rate_per_s: (f64, f64),
    /// Smallest drift floor at severity 1, in [0, 1].
    pub drift_floor_min: f64,
    /// Range of the onset time within the episode, s: `0 <= low <= high`.
    pub onset_s: (f64, f64),
    /// Which actuators may fail.
    pub actuators: SampledActuators,
}

impl Default for FaultSamplerConfig {
    fn default() -> Self {
        FaultSamplerConfig {
            severity: 1.0,
            kinds: SampledKind::ALL.to_vec(),
            failure_probability: 0.5,
            gain_min: 0.2,
            bias_max_n: 500.0,
            intermittent_period_s: (0.2, 2.0),
            intermittent_duty: (0.2, 0.8),
            intermittent_min: 0.0,
            drift_rate_per_s: (0.02, 0.2),
            drift_floor_min: 0.2,
            onset_s: (0.0, 5.0),
            actuators: SampledActuators::Both,
        }
    }
}

/// Check a `(low, high)` range: finite, `low >= min` (`min_open`: strictly), `low <= high`,
/// `high <= max`.
pub(crate) fn check_range(
    field: &str,
    (lo, hi): (f64, f64),
    min: f64,
    min_open: bool,
    max: f64,
) -> Result<()> {
    let lo_ok = if min_open { lo > min } else { lo >= min };
    if lo.is_finite() && hi.is_finite() && lo_ok && lo <= hi && hi <= max {
        return Ok(());
    }
    let lower = if min_open { format!("{min} < low") } else { format!("{min} <= low") };
    let upper = if max.is_finite() { format!("high <= {max}") } else { "high finite".to_string() };
    Err(Error::invalid(field, format!("({lo}, {hi})"), format!("(low, high) with {lower} <= {upper}")))
}

impl FaultSamplerConfig {
    /// Check every field; errors name the field and the allowed range.
    pub fn validate(&self) -> Result<()> {
        in_range("severity", self.severity, 0.0, 1.0)?;
        if self.kinds.is_empty() {
            return Err(Error::invalid(
                "kinds",
                "[]",
                format!("a non-empty list of {}", KIND_NAMES.join(", ")),
            ));
        }
        for (i, k) in self.kinds.iter().enumerate() {
            if self.kinds[..i].contains(k) {
                return Err(Error::invalid("kinds", k.name(), "each kind at most once"));
            }
        }
        in_range("failure_probability", self.failure_probability, 0.0, 1.0)?;
        in_range("gain_min", self.gain_min, 0.0, 1.0)?;
        if !(self.bias_max_n.is_finite() && self.bias_max_n >= 0.0) {
            return Err(Error::range("bias_max_n", self.bias_max_n, "finite and >= 0"));
        }
        check_range("intermittent_period_s", self.intermittent_period_s, 0.0, true, f64::INFINITY)?;
        check_range("intermittent_duty", self.intermittent_duty, 0.0, true, 1.0)?;
        in_range("intermittent_min", self.intermittent_min, 0.0, 1.0)?;
        check_range("drift_rate_per_s", self.drift_rate_per_s, 0.0, false, f64::INFINITY)?;
        in_range("drift_floor_min", self.drift_floor_min, 0.0, 1.0)?;
        check_range("onset_s", self.onset_s, 0.0, false, f64::INFINITY)?;
        Ok(())
    }

    /// One actuator's fault from the next six numbers of `rng`.
    fn sample_actuator<R: Rng + ?Sized>(&self, rng: &mut R) -> ActuatorFault {
        let u: [f64; 6] = std::array::from_fn(|_| rng.random::<f64>());
        let s = self.severity;
        if u[0] >= s * self.failure_probability || self.kinds.is_empty() {
            return ActuatorFault::default();
        }
        let k = ((u[1] * self.kinds.len() as f64) as usize).min(self.kinds.len() - 1);
        let lerp = |(lo, hi): (f64, f64), t: f64| lo + (hi - lo) * t;
        let kind = match self.kinds[k] {
            SampledKind::Gain => FaultKind::Gain { effectiveness: 1.0 - s * (1.0 - self.gain_min) * u[2] },
            SampledKind::Bias => FaultKind::Bias { force_n: s * self.bias_max_n * (2.0 * u[2] - 1.0) },
            SampledKind::Stuck => FaultKind::Stuck,
            SampledKind::Dead => FaultKind::Dead,
            SampledKind::Intermittent => FaultKind::Intermittent {
                period_s: lerp(self.intermittent_period_s, u[2]),
                duty: lerp(self.intermittent_duty, u[3]),
                effectiveness: 1.0 - s * (1.0 - self.intermittent_min) * u[4],
            },
            SampledKind::Drift => FaultKind::Drift {
                rate_per_s: lerp(self.drift_rate_per_s, u[2]),
                floor: 1.0 - s * (1.0 - self.drift_floor_min) * u[3],
            },
        };
        ActuatorFault { kind, onset_s: lerp(self.onset_s, u[5]) }
    }

    /// One car's faults (front, then rear) from `rng`; a validated config gives a valid fault.
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> Fault {
        let front = self.sample_actuator(rng);
        let rear = self.sample_actuator(rng);
        let healthy = ActuatorFault::default();
        match self.actuators {
            SampledActuators::Both => Fault { front, rear },
            SampledActuators::Front => Fault { front, rear: healthy },
            SampledActuators::Rear => Fault { front: healthy, rear },
            SampledActuators::One if rng.random::<f64>() < 0.5 => Fault { front, rear: healthy },
            SampledActuators::One => Fault { front: healthy, rear },
        }
    }

    /// The faults of episode `episode` of the car seeded `seed` (see the module docs).
    pub fn draw(&self, seed: u64, episode: u64) -> Fault {
        self.sample(&mut fault_rng(episode_seed(seed, episode)))
    }
}
