//! Running RMS of the paper's six indicators (eq. 44), ISO 2631-1 Wk-weighted body acceleration,
//! travel-limit hits, tire lift-off and peak force.

pub mod cost;
pub mod iso2631;
pub mod lanes;
pub mod wk_bank;

use crate::metrics::iso2631::WkFilter;
use crate::metrics::lanes::LaneMetrics;
use crate::model::plant::{LaneOutputs, Lanes, Outputs};
use serde::{Deserialize, Serialize};

/// Names of the six indicators, in the order of [`indicators`].
pub const INDICATORS: [&str; 6] =
    ["body_acc", "pitch_acc", "defl_front", "defl_rear", "tire_load_front", "tire_load_rear"];

/// The six indicators of one instant: body acc (m/s²), pitch acc (rad/s²), front and rear
/// deflection (m), front and rear dynamic tire load (N).
#[inline]
pub fn indicators(o: &Outputs) -> [f64; 6] {
    indicator_lanes(&o.into()).map(|[v]| *v)
}

/// [`indicators`] per lane, in the same order.
#[inline]
pub fn indicator_lanes<const L: usize>(o: &LaneOutputs<L>) -> [&Lanes<L>; 6] {
    [&o.body_acc, &o.pitch_acc, &o.deflection[0], &o.deflection[1], &o.tire_load[0], &o.tire_load[1]]
}

/// Accumulators over one run or episode.
#[derive(Debug, Clone)]
pub struct Metrics {
    wk: WkFilter,
    totals: Totals,
}

/// The sums and counts of [`Metrics`], all zero at a reset.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
struct Totals {
    sum_sq: [f64; 6],
    wk_sum_sq: f64,
    samples: u64,
    travel_hits: [u32; 2],
    beyond_travel: [bool; 2],
    liftoff_steps: [u32; 2],
    peak_force: [f64; 2],
}

/// What a snapshot stores of [`Metrics`]: the Wk filter's memory and the sums (the filter's
/// coefficients are rebuilt from the plant step).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MetricsSnapshot {
    wk: [f64; 8],
    totals: Totals,
}

/// A summary of [`Metrics`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Summary {
    /// RMS of the six indicators, in the order of [`INDICATORS`] (SI units).
    pub rms: [f64; 6],
    /// RMS of Wk-weighted body acceleration, m/s².
    pub body_acc_wk: f64,
    /// Number of times each suspension went beyond its travel limit (rising edges).
    pub travel_hits: [u32; 2],
    /// Plant steps during which each tire carried no load (dynamic load below −static load).
    pub liftoff_steps: [u32; 2],
    /// Largest delivered actuator force magnitude, N.
    pub peak_force: [f64; 2],
    /// Number of samples accumulated.
    pub samples: u64,
}

impl Metrics {
    /// Empty accumulators for samples every `dt` (s).
    pub fn new(dt: f64) -> Self {
        Metrics { wk: WkFilter::new(dt), totals: Totals::default() }
    }

    /// Empty the accumulators (the Wk filter's coefficients are kept, its memory cleared).
    pub fn reset(&mut self) {
        self.wk.reset();
        self.totals = Totals::default();
    }

    /// Add one plant step: outputs `o`, delivered force `force` (N), the travel limit (m) and
    /// the static tire loads (N).
    #[inline(always)]
    pub fn record(&mut self, o: &Outputs, force: [f64; 2], travel_limit: f64, static_load: [f64; 2]) {
        let mut lane = LaneMetrics::load([&*self]);
        lane.record(&o.into(), &force.map(|f| [f]), &[travel_limit], &static_load.map(|s| [s]));
        lane.store([self]);
    }

    /// The accumulators (filter memory and sums) for a snapshot.
    pub fn snapshot(&self) -> MetricsSnapshot {
        MetricsSnapshot { wk: self.wk.memory(), totals: self.totals }
    }

    /// Take back the accumulators of [`Metrics::snapshot`] (the filter coefficients are this one's).
    pub fn restore(&mut self, s: MetricsSnapshot) {
        self.wk.set_memory(s.wk);
        self.totals = s.totals;
    }

    /// Whether suspension `i` is beyond its travel limit at the last sample.
    pub fn beyond_travel(&self) -> [bool; 2] {
        self.totals.beyond_travel
    }

    /// RMS of the six indicators so far (order of [`INDICATORS`]); no allocation.
    #[inline]
    pub fn episode_rms(&self) -> [f64; 6] {
        let n = self.totals.samples.max(1) as f64;
        self.totals.sum_sq.map(|s| (s / n).sqrt())
    }

    /// The figures so far.
    pub fn summary(&self) -> Summary {
        let n = self.totals.samples.max(1) as f64;
        Summary {
            rms: self.episode_rms(),
            body_acc_wk: (self.totals.wk_sum_sq / n).sqrt(),
            travel_hits: self.totals.travel_hits,
            liftoff_steps: self.totals.liftoff_steps,
            peak_force: self.totals.peak_force,
            samples: self.totals.samples,
        }
    }
}
