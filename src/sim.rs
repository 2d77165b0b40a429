//! Run one car for a fixed duration under a controller, recording metrics and optionally the
//! full time series.
use crate::metrics::{indicators, Summary};
use crate::model::car::{Car, StepRecord};
use crate::model::plant::State;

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
    /// Time (s) at which the state stopped being finite, if it did; the run ends there.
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
    mut series: Option<Series>,
    mut controller: impl FnMut(&Car) -> Result<[f64; 2], E>,
) -> Result<RunResult, E> {
    let mut command = [0.0; 2];
    let mut diverged_at = None;
    for k in 0..steps {
        if k % control_steps.max(1) == 0 {
            command = controller(car)?;
        }
        let record = *car.step(command);
        if let Some(s) = series.as_mut() {
            s.push(&record, car.state());
        }
        if !car.is_finite() {
            diverged_at = Some(record.t);
            break;
        }
    }
    Ok(RunResult { summary: car.metrics().summary(), series, diverged_at })
}
