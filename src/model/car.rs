//! One simulated car: plant, road, actuator and faults stepped together at the plant step.
use crate::error::{positive, Result};
use crate::metrics::lanes::LaneMetrics;
use crate::metrics::{Metrics, MetricsSnapshot};
use crate::model::actuator::Actuator;
use crate::model::fault::{Fault, FaultState};
use crate::model::params::Params;
use crate::model::plant::{
    self, LaneOutputs, LaneRoad, LaneState, Lanes, Outputs, RoadInput, State, STATE_DIM,
};
use crate::model::road::{RoadSnapshot, RoadSpec, RoadState};
use crate::snapshot::corrupt;
use serde::{Deserialize, Serialize};

/// Independent random stream `stream` derived from the user's `seed` (SplitMix64 finaliser), so
/// that road, faults and other draws of one car never share numbers.
pub fn derive_seed(seed: u64, stream: u64) -> u64 {
    let mut z = seed ^ stream.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Stream number of the road.
pub const ROAD_STREAM: u64 = 1;
/// Stream number of the per-episode random fault draws.
pub const FAULT_STREAM: u64 = 2;
/// Stream number of the per-episode domain-randomisation draws.
pub const RANDOMISATION_STREAM: u64 = 3;

/// What happened in the last plant step.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct StepRecord {
    /// Time at the end of the step, s.
    pub t: f64,
    /// Outputs at the end of the step.
    pub outputs: Outputs,
    /// Commanded forces, N (before saturation).
    pub command: [f64; 2],
    /// Forces that reached the car, N (after saturation, actuator dynamics and faults).
    pub force: [f64; 2],
    /// Road heights under the tires at the end of the step, m.
    pub road: [f64; 2],
    /// Actuator effectiveness during the step (1 healthy).
    pub effectiveness: [f64; 2],
}

/// What [`Car::begin_step`] hands to the integration and [`Car::finish_step`].
#[derive(Debug, Clone, Copy, Default)]
struct PlantStepStart {
    /// Time at the start of the step, s.
    t: f64,
    /// Forces that reach the car during the step, N.
    force: [f64; 2],
    /// Road heights `[front, rear]` at the start and the end of the step, m.
    start: [f64; 2],
    end: [f64; 2],
}

impl PlantStepStart {
    /// The road at the end of the step: its heights and the step's constant rate (m/s), for a
    /// step of `dt` (s).
    #[inline(always)]
    fn road_end(&self, dt: f64) -> RoadInput {
        let (start, end) = (self.start, self.end);
        RoadInput { height: end, rate: [(end[0] - start[0]) / dt, (end[1] - start[1]) / dt] }
    }
}

/// What a snapshot stores of a [`Car`]: everything but what derives from its parameters (the
/// static tire loads, the Wk filter's coefficients) and road spec.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CarSnapshot<'a> {
    params: Params,
    /// Plant step, s.
    dt: f64,
    road: RoadSnapshot<'a>,
    fault: Fault,
    /// The forces (N) each stuck actuator froze at.
    frozen: [Option<f64>; 2],
    /// The forces (N) the actuators deliver.
    actuator_force: [f64; 2],
    state: State,
    steps: u64,
    metrics: MetricsSnapshot,
    last: StepRecord,
}

/// A car driving on a road with possibly faulty actuators.
#[derive(Debug, Clone)]
pub struct Car {
    params: Params,
    /// `params.static_tire_load()`, computed once (the parameters never change).
    static_load: [f64; 2],
    dt: f64,
    road: RoadState,
    fault: Fault,
    fault_state: [FaultState; 2],
    actuator: Actuator,
    state: State,
    steps: u64,
    metrics: Metrics,
    last: StepRecord,
}

impl Car {
    /// Hint the cache to load what the next `steps` plant steps of this car read besides the
    /// car itself: the road's delay line.
    #[inline(always)]
    pub fn prefetch(&self, steps: usize) {
        self.road.prefetch(steps);
    }

    /// A car with parameters `params` on `road`, actuator faults `fault`, plant step `dt` (s),
    /// at rest in static equilibrium, with random stream `seed`.
    pub fn new(params: Params, road: &RoadSpec, fault: Fault, dt: f64, seed: u64) -> Result<Self> {
        params.validate()?;
        road.validate()?;
        fault.validate()?;
        positive("dt", dt)?;
        let road_state = RoadState::new(road, params.wheelbase(), dt, derive_seed(seed, ROAD_STREAM))?;
        let mut car = Car {
            static_load: params.static_tire_load(),
            params,
            dt,
            road: road_state,
            fault,
            fault_state: Default::default(),
            actuator: Actuator::default(),
            state: [0.0; STATE_DIM],
            steps: 0,
            metrics: Metrics::new(dt),
            last: StepRecord::default(),
        };
        car.reset(seed, [0.0; STATE_DIM]);
        Ok(car)
    }

    /// Start again at t = 0 from `state` with random stream `seed`; faults and metrics are cleared.
    pub fn reset(&mut self, seed: u64, state: State) {
        self.road.reset(derive_seed(seed, ROAD_STREAM));
        self.fault_state.iter_mut().for_each(FaultState::reset);
        self.actuator.reset();
        self.state = state;
        self.steps = 0;
        self.metrics.reset();
        let road = RoadInput { height: self.road.heights(), rate: [0.0; 2] };
        self.last = StepRecord {
            outputs: plant::outputs(&self.params, &self.state, &road, [0.0; 2]),
            road: road.height,
            effectiveness: [self.fault.front.effectiveness(0.0), self.fault.rear.effectiveness(0.0)],
            ..StepRecord::default()
        };
    }

    /// Replace the actuator faults (takes effect from the next step; onset times count from t = 0;
    /// a stuck actuator freezes anew at its new onset).
    pub fn set_fault(&mut self, fault: Fault) -> Result<()> {
        fault.validate()?;
        self.fault = fault;
        self.fault_state.iter_mut().for_each(FaultState::reset);
        Ok(())
    }

    /// Advance one plant step with commanded forces `command` (N, must be finite).
    #[inline]
    pub fn step(&mut self, command: [f64; 2]) -> &StepRecord {
        let pre = self.begin_step(command);
        self.state = plant::rk4_step(&self.params, &self.state, pre.start, pre.end, pre.force, self.dt);
        let outputs = plant::outputs(&self.params, &self.state, &pre.road_end(self.dt), pre.force);
        self.finish_step(command, pre, outputs)
    }

    /// [`Car::step`] of `L` cars in lock-step (car `l` under `commands[l]`), bit for bit what
    /// `L` separate steps give: a [`LaneRun`] of one step. Each car's record is then in
    /// [`Car::last`].
    #[inline(always)]
    pub fn step_lanes<const L: usize>(cars: &mut [&mut Car; L], commands: [[f64; 2]; L]) {
        let mut run = LaneRun::start(cars.each_ref().map(|c| &**c));
        run.step(cars, commands);
        run.finish(cars);
    }

    /// The part of a plant step before the integration: actuator, faults, road advance.
    #[inline(always)]
    fn begin_step(&mut self, command: [f64; 2]) -> PlantStepStart {
        let p = &self.params;
        let t = self.time();
        let before = self.actuator.force();
        let healthy = self.actuator.step(p, command, self.dt);
        let faults = self.fault.actuators();
        let [front, rear] = &mut self.fault_state;
        let force = [
            front.apply(&faults[0], t, healthy[0], before[0], p.force_limit),
            rear.apply(&faults[1], t, healthy[1], before[1], p.force_limit),
        ];
        let start = self.road.heights();
        let end = self.road.advance();
        PlantStepStart { t, force, start, end }
    }

    /// The part of a plant step after the integration (the new state is in place, `outputs`
    /// computed from it): time, metrics and the step record.
    #[inline(always)]
    fn finish_step(&mut self, command: [f64; 2], pre: PlantStepStart, outputs: Outputs) -> &StepRecord {
        self.steps += 1;
        self.metrics.record(&outputs, pre.force, self.params.travel_limit, self.static_load);
        self.record_last(command, pre, outputs)
    }

    /// Write the step record of the step `pre` began (the step count already advanced past it).
    #[inline(always)]
    fn record_last(&mut self, command: [f64; 2], pre: PlantStepStart, outputs: Outputs) -> &StepRecord {
        let PlantStepStart { t, force, end, .. } = pre;
        let faults = self.fault.actuators();
        self.last = StepRecord {
            t: self.time(),
            outputs,
            command,
            force,
            road: end,
            effectiveness: [faults[0].effectiveness(t), faults[1].effectiveness(t)],
        };
        &self.last
    }

    /// Time since the start, s.
    #[inline]
    pub fn time(&self) -> f64 {
        // Through i64: one instruction on x86-64, where u64 → f64 takes several without
        // AVX-512; the same value for any count below 2⁶³.
        self.steps as i64 as f64 * self.dt
    }

    /// Plant step, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The plant state.
    pub fn state(&self) -> &State {
        &self.state
    }

    /// Forces `[front, rear]` (N) the healthy actuators deliver at the moment (before faults).
    #[inline]
    pub fn actuator_force(&self) -> [f64; 2] {
        self.actuator.force()
    }

    /// The parameters.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// Static tire loads `[front, rear]` (N) of the parameters ([`Params::static_tire_load`]).
    #[inline]
    pub fn static_tire_load(&self) -> [f64; 2] {
        self.static_load
    }

    /// Vehicle speed of the car's road (the speed of its [`RoadSpec`]), m/s.
    #[inline]
    pub fn road_speed_mps(&self) -> f64 {
        self.road.speed_mps()
    }

    /// The road as it is being driven (heights, the front's recent history, the rear delay).
    #[inline]
    pub fn road_state(&self) -> &RoadState {
        &self.road
    }

    /// Forces `[front, rear]` (N) at which stuck actuators froze (`None`: not stuck, or not yet).
    #[inline]
    pub fn frozen_forces(&self) -> [Option<f64>; 2] {
        [self.fault_state[0].frozen(), self.fault_state[1].frozen()]
    }

    /// The actuator faults.
    pub fn fault(&self) -> &Fault {
        &self.fault
    }

    /// The last step.
    pub fn last(&self) -> &StepRecord {
        &self.last
    }

    /// The accumulated metrics.
    pub fn metrics(&self) -> &Metrics {
        &self.metrics
    }

    /// The car's parameters, road, faults and every piece of dynamic state, for a snapshot.
    pub fn snapshot(&self) -> CarSnapshot<'_> {
        CarSnapshot {
            params: self.params.clone(),
            dt: self.dt,
            road: self.road.snapshot(),
            fault: self.fault,
            frozen: self.frozen_forces(),
            actuator_force: self.actuator.force(),
            state: self.state,
            steps: self.steps,
            metrics: self.metrics.snapshot(),
            last: self.last,
        }
    }

    /// The car of a [`Car::snapshot`]: parameters and faults validated, road and metrics rebuilt.
    pub fn restore(s: CarSnapshot<'_>) -> Result<Self> {
        s.params.validate().map_err(corrupt)?;
        s.fault.validate().map_err(corrupt)?;
        positive("dt", s.dt).map_err(corrupt)?;
        let mut metrics = Metrics::new(s.dt);
        metrics.restore(s.metrics);
        Ok(Car {
            static_load: s.params.static_tire_load(),
            params: s.params,
            dt: s.dt,
            road: RoadState::restore(s.road)?,
            fault: s.fault,
            fault_state: s.frozen.map(FaultState::with_frozen),
            actuator: Actuator::with_force(s.actuator_force),
            state: s.state,
            steps: s.steps,
            metrics,
            last: s.last,
        })
    }

    /// Whether the state is finite.
    pub fn is_finite(&self) -> bool {
        self.state.iter().all(|v| v.is_finite())
    }
}

/// `L` cars stepped in lock-step for a run of plant steps, each bit for bit what its own
/// [`Car::step`]s give. The cars' states and metrics stay in lanes from step to step (moved in
/// by [`LaneRun::start`] and back by [`LaneRun::finish`], not at every step), and the step
/// record is written once, for the last step. Between `start` and `finish` the cars' own
/// [`Car::state`], [`Car::metrics`] and [`Car::last`] are stale: read the run's instead.
#[must_use = "a run's states and metrics reach the cars only through LaneRun::finish"]
#[derive(Debug)]
pub struct LaneRun<const L: usize> {
    params: plant::LaneParams<L>,
    x: LaneState<L>,
    dt: Lanes<L>,
    travel_limit: Lanes<L>,
    static_load: [Lanes<L>; 2],
    metrics: LaneMetrics<L>,
    /// Outputs and road heights `[axle][lane]` (m) at the end of the last step (before the
    /// first: the cars' last records).
    outputs: LaneOutputs<L>,
    road: [Lanes<L>; 2],
    /// Of the last step: its start per car and the commands (none taken yet: `stepped` false).
    pre: [PlantStepStart; L],
    commands: [[f64; 2]; L],
    stepped: bool,
}

impl<const L: usize> LaneRun<L> {
    /// A run of `cars` from their present state.
    #[inline(always)]
    pub fn start(cars: [&Car; L]) -> Self {
        LaneRun {
            params: plant::LaneParams::gather(cars.map(|c| &c.params)),
            x: plant::to_lanes(&cars.map(|c| c.state)),
            dt: cars.map(|c| c.dt),
            travel_limit: cars.map(|c| c.params.travel_limit),
            static_load: plant::axles_in_lanes(cars.map(|c| c.static_load)),
            metrics: LaneMetrics::load(cars.map(|c| &c.metrics)),
            outputs: LaneOutputs::gather(cars.map(|c| &c.last.outputs)),
            road: plant::axles_in_lanes(cars.map(|c| c.last.road)),
            pre: [PlantStepStart::default(); L],
            commands: [[0.0; 2]; L],
            stepped: false,
        }
    }

    /// One plant step of every car (car `l` under `commands[l]`, N); `cars` are the run's.
    #[inline(always)]
    pub fn step(&mut self, cars: &mut [&mut Car; L], commands: [[f64; 2]; L]) {
        let (mut start, mut end, mut force) = ([[0.0; L]; 2], [[0.0; L]; 2], [[0.0; L]; 2]);
        for (l, car) in cars.iter_mut().enumerate() {
            let pre = car.begin_step(commands[l]);
            car.steps += 1;
            for c in 0..2 {
                (start[c][l], end[c][l], force[c][l]) = (pre.start[c], pre.end[c], pre.force[c]);
            }
            self.pre[l] = pre;
        }
        plant::rk4_step_in_lanes(&self.params, &mut self.x, start, end, force, self.dt);
        let road = LaneRoad::step_end(start, end, self.dt);
        self.outputs = plant::outputs_in_lanes(&self.params, &self.x, &road, force);
        self.metrics.record(&self.outputs, &force, &self.travel_limit, &self.static_load);
        (self.road, self.commands, self.stepped) = (end, commands, true);
    }

    /// The states after the last step.
    #[inline(always)]
    pub fn state(&self) -> &LaneState<L> {
        &self.x
    }

    /// The outputs at the end of the last step (before the first: the cars' last records').
    #[inline(always)]
    pub fn outputs(&self) -> &LaneOutputs<L> {
        &self.outputs
    }

    /// The road heights `[axle][lane]` (m) at the end of the last step (before the first: the
    /// cars' last records').
    #[inline(always)]
    pub fn road(&self) -> &[Lanes<L>; 2] {
        &self.road
    }

    /// The states, metrics and last step records into `cars` (the run's): what they would hold
    /// after their own steps. Idempotent, and the run may go on after it.
    #[inline(always)]
    pub fn finish(&self, cars: &mut [&mut Car; L]) {
        self.metrics.store(cars.each_mut().map(|c| &mut c.metrics));
        for (l, car) in cars.iter_mut().enumerate() {
            car.state = plant::lane_state(&self.x, l);
        }
        if self.stepped {
            for (l, car) in cars.iter_mut().enumerate() {
                car.record_last(self.commands[l], self.pre[l], self.outputs.lane(l));
            }
        }
    }
}
