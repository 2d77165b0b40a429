//! One simulated car: plant, road, actuator and faults stepped together at the plant step.
use crate::error::{positive, Result};
use crate::metrics::Metrics;
use crate::model::actuator::Actuator;
use crate::model::fault::{Fault, FaultState};
use crate::model::params::Params;
use crate::model::plant::{self, Outputs, RoadInput, State, STATE_DIM};
use crate::model::road::{RoadSpec, RoadState};
use crate::snapshot::{corrupt, Reader, Snap, Writer};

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
#[derive(Debug, Clone, Copy, Default, PartialEq)]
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
        let p = &self.params;
        let t = self.time();
        let healthy = self.actuator.step(p, command, self.dt);
        let faults = self.fault.actuators();
        let force: [f64; 2] =
            std::array::from_fn(|i| self.fault_state[i].apply(&faults[i], t, healthy[i], p.force_limit));
        let start = self.road.heights();
        let end = self.road.advance();
        self.state = plant::rk4_step(p, &self.state, start, end, force, self.dt);
        self.steps += 1;
        let road =
            RoadInput { height: end, rate: [(end[0] - start[0]) / self.dt, (end[1] - start[1]) / self.dt] };
        let outputs = plant::outputs(p, &self.state, &road, force);
        self.metrics.record(&outputs, force, p.travel_limit, self.static_load);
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
        self.steps as f64 * self.dt
    }

    /// Plant step, s.
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// The plant state.
    pub fn state(&self) -> &State {
        &self.state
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

    /// Write the car to a snapshot: parameters, road, faults and every piece of dynamic state.
    pub fn save(&self, w: &mut Writer) {
        self.params.save(w);
        w.f64(self.dt);
        self.road.save(w);
        self.fault.save(w);
        for fs in &self.fault_state {
            fs.frozen().save(w);
        }
        self.actuator.force().save(w);
        self.state.save(w);
        w.u64(self.steps);
        self.metrics.save_state(w);
        self.last.save(w);
    }

    /// A car read back from a snapshot written by [`Car::save`].
    pub fn load(r: &mut Reader<'_>) -> Result<Self> {
        let params: Params = r.get()?;
        let dt = r.f64()?;
        positive("dt", dt).map_err(corrupt)?;
        let road = RoadState::load(r)?;
        let fault: Fault = r.get()?;
        let fault_state = [FaultState::with_frozen(r.get()?), FaultState::with_frozen(r.get()?)];
        let actuator = Actuator::with_force(r.get()?);
        let state = r.get()?;
        let steps = r.u64()?;
        let mut metrics = Metrics::new(dt);
        metrics.load_state(r)?;
        let last = r.get()?;
        let static_load = params.static_tire_load();
        Ok(Car { params, static_load, dt, road, fault, fault_state, actuator, state, steps, metrics, last })
    }

    /// Whether the state is finite.
    pub fn is_finite(&self) -> bool {
        self.state.iter().all(|v| v.is_finite())
    }
}
