//! Run one car for a fixed duration under a controller, recording metrics and optionally the
//! full time series.
use crate::metrics::{indicators, Summary};
use crate::model::car::{Car, StepRecord};
use crate::model::plant::{LaneState, Lanes, State};

/// Time series of a run, one entry per plant step (at the end of each step).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Series {
    /// Time, s.
    pub t: Vec<f64>,
    /// The six indicators, in the order of [`crate::metrics::INDICATORS`].
    pub indicators: [Vec<f64>; 6],
    /// Delivered forces `[front, rear]`, N.
    pub force: [Vec<f64>; 2],
    /// Commanded forces `[front, rear]`, N.
    pub command: [Vec<f64>; 2],
    /// Road heights `[front, rear]`, m.
    pub road: [Vec<f64>; 2],
    /// Full plant state.
    pub state: Vec<State>,
}

/// Bytes one recorded plant step takes in a [`Series`].
pub const SERIES_BYTES_PER_STEP: usize = 8 * (1 + 6 + 6) + std::mem::size_of::<State>();

impl Series {
    fn with_capacity(n: usize) -> Self {
        let v = || Vec::with_capacity(n);
        Series {
            t: v(),
            indicators: std::array::from_fn(|_| v()),
            force: [v(), v()],
            command: [v(), v()],
            road: [v(), v()],
            state: Vec::with_capacity(n),
        }
    }

    /// Room for `n` steps, or an error (naming `duration`) when the allocator refuses: never
    /// an abort. Check the size against the memory first ([`crate::memory::check_budget`]).
    pub fn try_with_capacity(n: usize) -> crate::Result<Self> {
        use crate::memory::try_with_capacity as v;
        let f = "duration (recorded series)";
        Ok(Series {
            t: v(f, n)?,
            indicators: [v(f, n)?, v(f, n)?, v(f, n)?, v(f, n)?, v(f, n)?, v(f, n)?],
            force: [v(f, n)?, v(f, n)?],
            command: [v(f, n)?, v(f, n)?],
            road: [v(f, n)?, v(f, n)?],
            state: v(f, n)?,
        })
    }

    fn push(&mut self, r: &StepRecord, state: &State) {
        self.t.push(r.t);
        for (s, v) in self.indicators.iter_mut().zip(indicators(&r.outputs)) {
            s.push(v);
        }
        for i in 0..2 {
            self.force[i].push(r.force[i]);
            self.command[i].push(r.command[i]);
            self.road[i].push(r.road[i]);
        }
        self.state.push(*state);
    }
}

/// The outcome of [`run`].
#[derive(Debug, Clone, PartialEq)]
pub struct RunResult {
    /// Metrics over the whole run.
    pub summary: Summary,
    /// Time series, when asked for.
    pub series: Option<Series>,
    /// Time (s) at which the state left physical bounds (see [`diverged`]), if it did; the run
    /// ends there.
    pub diverged_at: Option<f64>,
}

/// Number of plant steps of `dt` in `duration` (both s), rounded to the nearest.
pub fn step_count(duration: f64, dt: f64) -> usize {
    (duration / dt).round().max(0.0) as usize
}

/// Drive `car` for `steps` plant steps; `controller` is asked for a command every
/// `control_steps` plant steps and the command is held in between. With `record` the series
/// is allocated here: for step counts a user chooses, use [`run_into`] with
/// [`Series::try_with_capacity`].
pub fn run<E>(
    car: &mut Car,
    steps: usize,
    control_steps: usize,
    record: bool,
    controller: impl FnMut(&Car) -> Result<[f64; 2], E>,
) -> Result<RunResult, E> {
    run_into(car, steps, control_steps, record.then(|| Series::with_capacity(steps)), controller)
}

/// [`run`] recording into `series` (when given; room for `steps` steps avoids any growth).
pub fn run_into<E>(
    car: &mut Car,
    steps: usize,
    control_steps: usize,
    series: Option<Series>,
    mut controller: impl FnMut(&Car) -> Result<[f64; 2], E>,
) -> Result<RunResult, E> {
    let mut run = Run::new(steps, control_steps, series);
    run.advance(car, usize::MAX, &mut controller)?;
    Ok(run.finish(car))
}

/// A run of [`run_into`] that can be advanced in pieces (so that a caller can look up between
/// them, e.g. for Ctrl-C): [`Run::advance`] until [`Run::done`], then [`Run::finish`]. The pieces
/// give exactly the run of one [`run_into`] call.
#[derive(Debug)]
pub struct Run {
    steps: usize,
    control_steps: usize,
    next: usize,
    command: [f64; 2],
    series: Option<Series>,
    diverged_at: Option<f64>,
}

impl Run {
    /// A run of `steps` plant steps with a command every `control_steps`, recording into
    /// `series` when given.
    pub fn new(steps: usize, control_steps: usize, series: Option<Series>) -> Self {
        Run {
            steps,
            control_steps: control_steps.max(1),
            next: 0,
            command: [0.0; 2],
            series,
            diverged_at: None,
        }
    }

    /// Whether every step ran (or the run diverged and stopped).
    pub fn done(&self) -> bool {
        self.next >= self.steps || self.diverged_at.is_some()
    }

    /// Plant steps run so far.
    pub fn steps_done(&self) -> usize {
        self.next
    }

    /// Run up to `max_steps` more plant steps (fewer at the end or when the car diverges).
    pub fn advance<E>(
        &mut self,
        car: &mut Car,
        max_steps: usize,
        controller: &mut impl FnMut(&Car) -> Result<[f64; 2], E>,
    ) -> Result<(), E> {
        let end = self.next.saturating_add(max_steps).min(self.steps);
        while self.next < end && self.diverged_at.is_none() {
            if self.next % self.control_steps == 0 {
                self.command = controller(car)?;
            }
            let record = *car.step(self.command);
            if let Some(s) = self.series.as_mut() {
                s.push(&record, car.state());
            }
            self.next += 1;
            if diverged(car.state(), record.road) {
                self.diverged_at = Some(record.t);
            }
        }
        Ok(())
    }

    /// The result: metrics over the steps run, the series, the divergence time.
    pub fn finish(self, car: &Car) -> RunResult {
        RunResult { summary: car.metrics().summary(), series: self.series, diverged_at: self.diverged_at }
    }
}

/// Whether state `x` with the road at `road` (m) is beyond physical bounds: not finite, pitch
/// beyond 1 rad, a rate beyond 100 (m/s or rad/s), or a wheel more than 1 m from the road (the
/// environment's `diverged` criterion). A run stops there: the state means nothing any more.
#[inline]
pub fn diverged(x: &State, road: [f64; 2]) -> bool {
    let [d] = diverged_lanes(&x.map(|v| [v]), &road.map(|v| [v]));
    d
}

/// [`diverged`] per lane: states `x[i][l]`, road heights `road[axle][l]` (m).
#[inline(always)]
pub fn diverged_lanes<const L: usize>(x: &LaneState<L>, road: &[Lanes<L>; 2]) -> [bool; L] {
    use crate::model::plant::{HEAVE_RATE, PITCH, WHEEL_FRONT, WHEEL_REAR};
    // `|`, not `||`: every test runs, without branches, in each lane.
    let mut out = [false; L];
    for (l, out) in out.iter_mut().enumerate() {
        *out = !x.iter().fold(true, |all, v| all & v[l].is_finite())
            | (x[PITCH][l].abs() > 1.0)
            | x[HEAVE_RATE..].iter().fold(false, |any, v| any | (v[l].abs() > 100.0))
            | ((x[WHEEL_FRONT][l] - road[0][l]).abs() > 1.0)
            | ((x[WHEEL_REAR][l] - road[1][l]).abs() > 1.0);
    }
    out
}
