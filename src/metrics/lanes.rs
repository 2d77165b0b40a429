//! The metrics of `L` cars in lock-step, held lane by lane over a run of plant steps.
use crate::metrics::iso2631::WkLanes;
use crate::metrics::{indicator_lanes, Metrics};
use crate::model::plant::{LaneOutputs, Lanes};

/// [`Metrics`] of `L` cars in lanes: loaded once for a run of samples ([`LaneMetrics::load`]),
/// fed by [`LaneMetrics::record`], written back by [`LaneMetrics::store`]. Lane `l` is bit for
/// bit what [`Metrics::record`] of car `l` gives: the same operations on each car's sums in the
/// same order.
#[derive(Debug, Clone, Copy)]
pub struct LaneMetrics<const L: usize> {
    wk: WkLanes<L>,
    sum_sq: [Lanes<L>; 6],
    wk_sum_sq: Lanes<L>,
    samples: [u64; L],
    travel_hits: [[u32; L]; 2],
    beyond_travel: [[bool; L]; 2],
    liftoff_steps: [[u32; L]; 2],
    peak_force: [Lanes<L>; 2],
}

impl<const L: usize> LaneMetrics<L> {
    /// The accumulators of `m`, lane `l` from `m[l]`.
    #[inline(always)]
    pub fn load(m: [&Metrics; L]) -> Self {
        let t = m.map(|m| &m.totals);
        LaneMetrics {
            wk: WkLanes::load(m.map(|m| &m.wk)),
            sum_sq: std::array::from_fn(|i| t.map(|t| t.sum_sq[i])),
            wk_sum_sq: t.map(|t| t.wk_sum_sq),
            samples: t.map(|t| t.samples),
            travel_hits: std::array::from_fn(|c| t.map(|t| t.travel_hits[c])),
            beyond_travel: std::array::from_fn(|c| t.map(|t| t.beyond_travel[c])),
            liftoff_steps: std::array::from_fn(|c| t.map(|t| t.liftoff_steps[c])),
            peak_force: std::array::from_fn(|c| t.map(|t| t.peak_force[c])),
        }
    }

    /// Add one plant step per lane: outputs `o`, delivered forces `force[axle]` (N), the travel
    /// limits (m) and the static tire loads `static_load[axle]` (N).
    #[inline(always)]
    pub fn record(
        &mut self,
        o: &LaneOutputs<L>,
        force: &[Lanes<L>; 2],
        travel_limit: &Lanes<L>,
        static_load: &[Lanes<L>; 2],
    ) {
        for (acc, v) in self.sum_sq.iter_mut().zip(indicator_lanes(o)) {
            for l in 0..L {
                acc[l] += v[l] * v[l];
            }
        }
        let weighted = self.wk.step(o.body_acc);
        for l in 0..L {
            self.wk_sum_sq[l] += weighted[l] * weighted[l];
        }
        for n in &mut self.samples {
            *n += 1;
        }
        for c in 0..2 {
            for l in 0..L {
                let beyond = o.deflection[c][l].abs() > travel_limit[l];
                self.travel_hits[c][l] += u32::from(beyond && !self.beyond_travel[c][l]);
                self.beyond_travel[c][l] = beyond;
                self.liftoff_steps[c][l] += u32::from(o.tire_load[c][l] < -static_load[c][l]);
                self.peak_force[c][l] = self.peak_force[c][l].max(force[c][l].abs());
            }
        }
    }

    /// Write the accumulators into the metrics they were loaded from (all of them: storing twice
    /// stores the same).
    #[inline(always)]
    pub fn store(&self, mut m: [&mut Metrics; L]) {
        self.wk.store(m.each_mut().map(|m| &mut m.wk));
        for (l, m) in m.into_iter().enumerate() {
            let t = &mut m.totals;
            t.sum_sq = self.sum_sq.map(|v| v[l]);
            t.wk_sum_sq = self.wk_sum_sq[l];
            t.samples = self.samples[l];
            t.travel_hits = self.travel_hits.map(|v| v[l]);
            t.beyond_travel = self.beyond_travel.map(|v| v[l]);
            t.liftoff_steps = self.liftoff_steps.map(|v| v[l]);
            t.peak_force = self.peak_force.map(|v| v[l]);
        }
    }
}
