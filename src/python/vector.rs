//! `VecCore`: the batch of environment cars behind `halfcar_gym.envs.HalfCarVectorEnv` (and,
//! with one car, behind the single `HalfCarEnv`). Validation at the boundary, the GIL released
//! around each batch step, persistent output buffers copied into fresh numpy arrays.
use std::borrow::Cow;

use numpy::ndarray::{Array2, ArrayView2};
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyUntypedArrayMethods, ToPyArray,
};
use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};

use super::controller::{config_from, gain_law_from, gain_mode_config_from};
use super::fault::Fault;
use super::fault_sampler::FaultSampler;
use super::params::{params_from, params_to_dict};
use super::randomisation::DomainRandomisation;
use super::simulate::{control_steps, AnyRoad};
use super::to_py;
use crate::control::sliding::SlidingParams;
use crate::control::{ControllerConfig, ControllerKind};
use crate::error::Error;
use crate::memory::try_filled;
use crate::metrics::cost::RewardWeights;
use crate::metrics::INDICATORS;
use crate::rl::batch::{Batch, BatchSnapshot, ResetSeeds, StepBuffers};
use crate::rl::config_compare::{config_differences, config_fingerprint};
use crate::rl::env::{self, ActionMode, EnvConfig, INFO_DIM};
use crate::rl::policy::{PolicySnapshot, ReferencePolicy, DIAGNOSIS_DIM};
use crate::snapshot;
use serde::{Deserialize, Serialize};

/// The flat info layout: `(key, start, stop)` column ranges of the info array.
const INFO_LAYOUT: [(&str, usize, usize); 14] = [
    ("indicators", env::INFO_INDICATORS, env::INFO_INDICATORS + 6),
    ("fault_effectiveness", env::INFO_EFFECTIVENESS, env::INFO_EFFECTIVENESS + 2),
    ("state", env::INFO_STATE, env::INFO_STATE + 8),
    ("force", env::INFO_FORCE, env::INFO_FORCE + 2),
    ("road", env::INFO_ROAD, env::INFO_ROAD + 2),
    ("t", env::INFO_TIME, env::INFO_TIME + 1),
    ("diverged", env::INFO_DIVERGED, env::INFO_DIVERGED + 1),
    ("travel_exceeded", env::INFO_TRAVEL, env::INFO_TRAVEL + 1),
    ("fault_kind", env::INFO_FAULT_KIND, env::INFO_FAULT_KIND + 2),
    ("fault_onset", env::INFO_FAULT_ONSET, env::INFO_FAULT_ONSET + 2),
    ("fault_active", env::INFO_FAULT_ACTIVE, env::INFO_FAULT_ACTIVE + 2),
    ("episode_rms", env::INFO_EPISODE_RMS, env::INFO_EPISODE_RMS + 6),
    ("fault_bias_n", env::INFO_FAULT_BIAS, env::INFO_FAULT_BIAS + 2),
    ("fault_stuck_force_n", env::INFO_FAULT_STUCK_FORCE, env::INFO_FAULT_STUCK_FORCE + 2),
];

type ResetReturn<'py> = (Bound<'py, PyArray2<f32>>, Bound<'py, PyArray2<f64>>);

type StepReturn<'py> = (
    Bound<'py, PyArray2<f32>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray2<f64>>,
);

/// N cars of one environment stepped together in Rust. `reset` and `step` return numpy arrays:
/// observations N×D (float32), rewards N (float64), terminated and truncated N (bool), and the
/// info values N×39 (float64, columns per `info_layout`).
#[pyclass(module = "halfcar_gym._core")]
pub(crate) struct VecCore {
    batch: Batch,
    actions: Vec<f64>,
    obs: Vec<f32>,
    reward: Vec<f64>,
    terminated: Vec<bool>,
    truncated: Vec<bool>,
    info: Vec<f64>,
    obs_names: Vec<String>,
    /// Attached reference policies (`None` once released), indexed by id.
    references: Vec<Option<ReferencePolicy>>,
    reference_out: Vec<f32>,
    /// Set when a step panicked: the cars are half stepped, every later call refuses.
    poisoned: Option<String>,
}

/// Cars per thread stepped between two looks at pending signals (about 0.1 s of work).
const STEP_CHUNK_CARS: usize = 1 << 16;

/// Kind name of a `VecCore` snapshot.
const SNAPSHOT_KIND: &str = "VecCore";

/// What a snapshot stores of a `VecCore`: the batch, the last step's outputs and the attached
/// reference policies (the buffers' sizes and the observation names derive from the batch).
#[derive(Serialize, Deserialize)]
struct CoreSnapshot<'a> {
    batch: BatchSnapshot<'a>,
    obs: Cow<'a, [f32]>,
    reward: Cow<'a, [f64]>,
    terminated: Cow<'a, [bool]>,
    truncated: Cow<'a, [bool]>,
    info: Cow<'a, [f64]>,
    references: Vec<Option<PolicySnapshot<'a>>>,
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".to_string())
}

fn weights_from(d: Option<&Bound<'_, PyDict>>) -> PyResult<RewardWeights> {
    let mut w = RewardWeights::default();
    if let Some(d) = d {
        for (k, v) in d.iter() {
            let name: String =
                k.extract().map_err(|_| PyTypeError::new_err("reward_weights keys must be str"))?;
            let value: f64 = v
                .extract()
                .map_err(|_| PyTypeError::new_err(format!("reward_weights[{name:?}] must be a number")))?;
            w.set(&name, value).map_err(to_py)?;
        }
    }
    Ok(w)
}

impl VecCore {
    fn n(&self) -> usize {
        self.batch.len()
    }

    fn obs_array<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let view = ArrayView2::from_shape((self.n(), self.batch.obs_dim()), &self.obs)
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(view.to_pyarray(py))
    }

    fn info_array<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let view = ArrayView2::from_shape((self.n(), INFO_DIM), &self.info)
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(view.to_pyarray(py))
    }

    /// Error when a step panicked before (the cars are then in an unknown state).
    fn alive(&self) -> PyResult<()> {
        match &self.poisoned {
            None => Ok(()),
            Some(msg) => Err(PyRuntimeError::new_err(format!(
                "this environment is closed: {msg}; make a new environment"
            ))),
        }
    }

    /// Buffers and names around `batch`.
    fn around(batch: Batch) -> Result<Self, Error> {
        let n = batch.len();
        let d = batch.obs_dim();
        let ad = batch.action_dim();
        let obs_names = batch.cars()[0].config().obs_names();
        Ok(VecCore {
            actions: try_filled("num_envs", ad * n, 0.0)?,
            obs: try_filled("num_envs", n * d, 0.0)?,
            reward: try_filled("num_envs", n, 0.0)?,
            terminated: try_filled("num_envs", n, false)?,
            truncated: try_filled("num_envs", n, false)?,
            info: try_filled("num_envs", n * INFO_DIM, 0.0)?,
            obs_names,
            references: Vec::new(),
            reference_out: try_filled("num_envs", ad * n, 0.0)?,
            poisoned: None,
            batch,
        })
    }

    fn snapshot(&self) -> Result<Vec<u8>, Error> {
        let s = CoreSnapshot {
            batch: self.batch.snapshot(),
            obs: Cow::Borrowed(&self.obs),
            reward: Cow::Borrowed(&self.reward),
            terminated: Cow::Borrowed(&self.terminated),
            truncated: Cow::Borrowed(&self.truncated),
            info: Cow::Borrowed(&self.info),
            references: self.references.iter().map(|r| r.as_ref().map(ReferencePolicy::snapshot)).collect(),
        };
        snapshot::to_bytes(SNAPSHOT_KIND, &s)
    }

    fn from_snapshot(bytes: &[u8]) -> Result<Self, Error> {
        let s: CoreSnapshot<'static> = snapshot::from_bytes(bytes, SNAPSHOT_KIND)?;
        let batch = Batch::restore(s.batch)?;
        let period = batch.cars()[0].config().control_period();
        let n = batch.len();
        let mut core = VecCore::around(batch)?;
        for (what, got, want) in [
            ("observations", s.obs.len(), core.obs.len()),
            ("rewards", s.reward.len(), core.reward.len()),
            ("terminated", s.terminated.len(), core.terminated.len()),
            ("truncated", s.truncated.len(), core.truncated.len()),
            ("info", s.info.len(), core.info.len()),
        ] {
            snapshot::check_len(what, got, want)?;
        }
        core.obs.copy_from_slice(&s.obs);
        core.reward.copy_from_slice(&s.reward);
        core.terminated.copy_from_slice(&s.terminated);
        core.truncated.copy_from_slice(&s.truncated);
        core.info.copy_from_slice(&s.info);
        for policy in s.references {
            let policy = policy.map(|p| ReferencePolicy::restore(period, p)).transpose()?;
            if policy.as_ref().is_some_and(|p| p.len() != n) {
                return Err(snapshot::corrupt("a reference policy for another number of cars"));
            }
            core.references.push(policy);
        }
        Ok(core)
    }

    /// The core of snapshot `state`, checked against this one (see `check_state`).
    fn checked_snapshot(&self, state: &[u8]) -> PyResult<VecCore> {
        let new = VecCore::from_snapshot(state).map_err(to_py)?;
        let mut diffs = config_differences(self.batch.cars()[0].config(), new.batch.cars()[0].config());
        if self.batch.autoreset() != new.batch.autoreset() {
            diffs.push(format!(
                "autoreset (next-step): {} here, {} in the snapshot",
                self.batch.autoreset(),
                new.batch.autoreset()
            ));
        }
        if !diffs.is_empty() && new.n() == self.n() {
            return Err(to_py(Error::invalid(
                "state",
                format!("a snapshot of a differently configured environment ({})", diffs.join("; ")),
                "a snapshot of an environment built with the same arguments: restore snapshots into \
                 the environment they were taken from (or unpickle them into a new one)",
            )));
        }
        if new.n() != self.n() || new.obs_names != self.obs_names {
            return Err(PyValueError::new_err(format!(
                "the snapshot is of an environment of {} cars observing {:?}, this one has {} cars \
                 observing {:?}: restore snapshots into the environment they were taken from (or \
                 unpickle them into a new one)",
                new.n(),
                new.obs_names,
                self.n(),
                self.obs_names
            )));
        }
        Ok(new)
    }

    fn index(&self, i: i64) -> PyResult<usize> {
        if i < 0 || i as usize >= self.n() {
            return Err(to_py(Error::range("car index", i as f64, format!("[0, {})", self.n()))));
        }
        Ok(i as usize)
    }
}

#[pymethods]
impl VecCore {
    #[new]
    #[pyo3(signature = (num_envs, *, action_mode="force", road=None, fault=None, params=None,
        control_period=0.01, dt=1e-3, max_episode_steps=1000, reward_weights=None, num_threads=0,
        preview=0, preview_spacing=0.5, observe_fault=false, observe_state=false, observe_force=false,
        observe_diagnosis=false, terminate_on_travel=true, k_max=None, gain_schedule="gains",
        damper_cancel_max=env::DEFAULT_DAMPER_CANCEL_MAX, gain_law_params=None, residual_on=None,
        residual_scale=0.25, action_scale=1.0, road_history=0, history=0, autoreset=true, seed=0))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        num_envs: i64,
        action_mode: &str,
        road: Option<AnyRoad<'_>>,
        fault: Option<PyRef<'_, Fault>>,
        params: Option<&Bound<'_, PyDict>>,
        control_period: f64,
        dt: f64,
        max_episode_steps: i64,
        reward_weights: Option<&Bound<'_, PyDict>>,
        num_threads: i64,
        preview: i64,
        preview_spacing: f64,
        observe_fault: bool,
        observe_state: bool,
        observe_force: bool,
        observe_diagnosis: bool,
        terminate_on_travel: bool,
        k_max: Option<(f64, f64)>,
        gain_schedule: &str,
        damper_cancel_max: f64,
        gain_law_params: Option<&Bound<'_, PyDict>>,
        residual_on: Option<&str>,
        residual_scale: f64,
        action_scale: f64,
        road_history: i64,
        history: i64,
        autoreset: bool,
        seed: u64,
    ) -> PyResult<Self> {
        if !(1..=1 << 24).contains(&num_envs) {
            return Err(to_py(Error::range("num_envs", num_envs as f64, "an integer in [1, 16777216]")));
        }
        if !(1..=u32::MAX as i64).contains(&max_episode_steps) {
            return Err(to_py(Error::range(
                "max_episode_steps",
                max_episode_steps as f64,
                "an integer >= 1",
            )));
        }
        if !(0..=1024).contains(&num_threads) {
            return Err(to_py(Error::range(
                "num_threads",
                num_threads as f64,
                "an integer in [0, 1024] (0 = all cores)",
            )));
        }
        if !(0..=env::MAX_PREVIEW as i64).contains(&preview) {
            return Err(to_py(Error::range("preview", preview as f64, format!("[0, {}]", env::MAX_PREVIEW))));
        }
        if !(0..=env::MAX_ROAD_HISTORY as i64).contains(&road_history) {
            return Err(to_py(Error::range(
                "road_history",
                road_history as f64,
                format!("[0, {}]", env::MAX_ROAD_HISTORY),
            )));
        }
        if !(0..=env::MAX_HISTORY as i64).contains(&history) {
            return Err(to_py(Error::range("history", history as f64, format!("[0, {}]", env::MAX_HISTORY))));
        }
        super::simulate::plant_step(dt)?;
        let defaults = EnvConfig::default();
        let action_mode = ActionMode::parse(action_mode).map_err(to_py)?;
        let control_steps = control_steps(Some(control_period), dt)?;
        let gain_law = gain_law_from(gain_law_params)?;
        let band_k_max = k_max.is_none() && action_mode == ActionMode::Gain;
        let cfg = EnvConfig {
            params: params_from(params)?,
            road: road.map(|r| r.spec()).unwrap_or(defaults.road),
            fault: fault.map(|f| f.fault).unwrap_or_default(),
            dt,
            control_steps,
            max_episode_steps: max_episode_steps as u32,
            action_mode,
            reward: weights_from(reward_weights)?,
            preview: preview as usize,
            preview_spacing_m: preview_spacing,
            observe_fault,
            observe_state,
            observe_force,
            observe_diagnosis,
            terminate_on_travel,
            k_max: k_max.map_or(defaults.k_max, |(a, b)| [a, b]),
            gain_schedule: env::GainSchedule::parse(gain_schedule).map_err(to_py)?,
            damper_cancel_max,
            gain_law,
            residual_on: match residual_on {
                None => None,
                Some(name) => {
                    let base = ControllerConfig::defaults(ControllerKind::parse(name).map_err(to_py)?);
                    // In gain mode the base schedules the env's own law (its gains its own).
                    Some(match action_mode {
                        ActionMode::Force => base,
                        ActionMode::Gain => ControllerConfig {
                            sliding: SlidingParams { gain: base.sliding.gain, ..gain_law },
                            ..base
                        },
                    })
                }
            },
            residual_scale,
            action_scale,
            road_history: road_history as usize,
            history: history as usize,
        };
        // Gain mode's band at this control period and law (force mode never reads k_max).
        let cfg = if band_k_max { cfg.with_gain_band().map_err(to_py)? } else { cfg };
        let n = num_envs as usize;
        let mut batch = Batch::new(cfg, n, num_threads as usize, seed).map_err(to_py)?;
        batch.set_autoreset(autoreset);
        VecCore::around(batch).map_err(to_py)
    }

    /// Whether a step resets the cars whose episode ended on the previous step (next-step
    /// autoreset); when false a step refuses while such cars are not reset.
    #[getter]
    fn autoreset(&self) -> bool {
        self.batch.autoreset()
    }

    /// The whole state as bytes (a versioned snapshot): cars, roads and their random streams,
    /// faults and samplers, controller memories, attached reference policies, metrics, counters
    /// and the last outputs. `set_state` (or `VecCore.from_state`) continues bit for bit.
    fn get_state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        self.alive()?;
        Ok(PyBytes::new(py, &self.snapshot().map_err(to_py)?))
    }

    /// Restore a snapshot of `get_state` taken from this core (same number of cars and
    /// observation layout); a snapshot of another version or layout raises ValueError and
    /// changes nothing. Attached reference policies are those of the snapshot.
    fn set_state(&mut self, state: &[u8]) -> PyResult<()> {
        let new = self.checked_snapshot(state)?;
        *self = new;
        Ok(())
    }

    /// What `set_state(state)` checks (integrity, format, configuration, size and layout),
    /// without restoring anything: raises ValueError naming what is wrong.
    fn check_state(&self, state: &[u8]) -> PyResult<()> {
        self.checked_snapshot(state).map(|_| ())
    }

    /// Fingerprint (CRC-32 of the configuration's bytes) of the arguments this core was built
    /// from: equal for cores built with the same arguments.
    #[getter]
    fn config_fingerprint(&self) -> u32 {
        config_fingerprint(self.batch.cars()[0].config())
    }

    /// A core restored from `get_state` bytes.
    #[staticmethod]
    fn from_state(state: &[u8]) -> PyResult<Self> {
        VecCore::from_snapshot(state).map_err(to_py)
    }

    /// Pickle and `copy.deepcopy`: the state of `get_state`.
    fn __getstate__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        self.get_state(py)
    }

    /// Pickle and `copy.deepcopy`: any snapshot of `get_state` (of any size).
    fn __setstate__(&mut self, state: &[u8]) -> PyResult<()> {
        *self = VecCore::from_snapshot(state).map_err(to_py)?;
        Ok(())
    }

    /// Pickle: the placeholder `VecCore(1)` that `__setstate__` then replaces.
    fn __getnewargs__(&self) -> (i64,) {
        (1,)
    }

    /// Test hook: car `index`'s next step panics. Not for use outside tests.
    fn _inject_panic(&mut self, index: i64) -> PyResult<()> {
        let i = self.index(index)?;
        self.batch.inject_panic(i).map_err(to_py)
    }

    /// Number of cars.
    #[getter]
    fn num_envs(&self) -> usize {
        self.n()
    }

    /// Observation length.
    #[getter]
    fn obs_dim(&self) -> usize {
        self.batch.obs_dim()
    }

    /// Names of the observation entries.
    #[getter]
    fn obs_names(&self) -> Vec<String> {
        self.obs_names.clone()
    }

    /// Threads a large step runs on.
    #[getter]
    fn threads(&self) -> usize {
        self.batch.threads()
    }

    /// `[(key, start, stop)]`: the column ranges of the info array.
    #[staticmethod]
    fn info_layout() -> Vec<(&'static str, usize, usize)> {
        INFO_LAYOUT.to_vec()
    }

    /// Names of the six indicators (the columns of `indicators` in the info layout).
    #[staticmethod]
    fn indicator_names() -> Vec<&'static str> {
        INDICATORS.to_vec()
    }

    /// Car `index` drives on `road` (a `Road` or `RoadProfile`) from its next reset on.
    fn set_road(&mut self, index: i64, road: AnyRoad<'_>) -> PyResult<()> {
        self.alive()?;
        let i = self.index(index)?;
        self.batch.set_road(i, road.spec()).map_err(to_py)
    }

    /// Car `index` has actuator faults `fault` from its next reset on.
    fn set_fault(&mut self, index: i64, fault: PyRef<'_, Fault>) -> PyResult<()> {
        self.alive()?;
        let i = self.index(index)?;
        self.batch.set_fault(i, fault.fault).map_err(to_py)
    }

    /// Every car draws its faults from `sampler` (a `FaultSampler`, copied) at each of its
    /// resets from now on, from its own stream; `None` returns to fixed faults. Episodes under
    /// way are not changed.
    fn set_fault_sampler(&mut self, sampler: Option<PyRef<'_, FaultSampler>>) -> PyResult<()> {
        self.batch.set_fault_sampler(sampler.map(|s| s.cfg.clone())).map_err(to_py)
    }

    /// Every car draws its parameters and road from `randomisation` (a `DomainRandomisation`,
    /// copied) at each of its resets from now on; `None` turns it off.
    fn set_randomisation(&mut self, randomisation: Option<PyRef<'_, DomainRandomisation>>) -> PyResult<()> {
        self.batch.set_randomisation(randomisation.map(|r| r.cfg.clone())).map_err(to_py)
    }

    /// Reset the cars where `mask` (bool array of N) is true, all when None. `seed`: None (each
    /// car its own next seed), an int s (car i with s + i) or a list of N seeds (car i with
    /// `seed[i]`, its own next seed where that is None). Returns `(obs, info)` of every car.
    #[pyo3(signature = (seed=None, mask=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<&Bound<'py, PyAny>>,
        mask: Option<PyReadonlyArray1<'py, bool>>,
    ) -> PyResult<ResetReturn<'py>> {
        self.alive()?;
        let n = self.n();
        let bad_seed = || {
            PyValueError::new_err(format!(
                "seed must be None, an integer in [0, 2**64) or a list of {n} such integers (None for a \
                 car's own next seed)"
            ))
        };
        let (base, per_car): (Option<u64>, Option<Vec<Option<u64>>>) = match seed {
            None => (None, None),
            Some(s) => match s.extract::<u64>() {
                Ok(base) => (Some(base), None),
                Err(_) => (None, Some(s.extract().map_err(|_| bad_seed())?)),
            },
        };
        let seeds = match &per_car {
            Some(list) if list.len() != n => return Err(bad_seed()),
            Some(list) => ResetSeeds::PerCar(list),
            None => base.into(),
        };
        let mask: Option<Vec<bool>> = mask.map(|m| m.as_array().to_vec());
        self.batch.reset(seeds, mask.as_deref(), &mut self.obs, &mut self.info).map_err(to_py)?;
        Ok((self.obs_array(py)?, self.info_array(py)?))
    }

    /// One control period for every car under `actions` (float64 or float32, shape (N, A) with A
    /// = `action_dim`, any
    /// strides); next-step autoreset. Wrong shape or a non-finite value raises ValueError (naming
    /// the car) and changes nothing; another dtype raises TypeError. Validated here only (the
    /// Python wrappers do not check again). Returns `(obs, reward, terminated, truncated, info)`.
    fn step<'py>(&mut self, py: Python<'py>, actions: &Bound<'py, PyAny>) -> PyResult<StepReturn<'py>> {
        self.alive()?;
        let n = self.n();
        let ad = self.batch.action_dim();
        let rows = if ad == 2 {
            "front, rear forces or heave, pitch gains"
        } else {
            "heave gain, pitch gain, front damper weight, rear damper weight"
        };
        let bad_shape = |shape: &[usize]| {
            PyValueError::new_err(format!(
                "actions must have shape ({n}, {ad}) (one row per car: {rows}), got {shape:?}"
            ))
        };
        if let Ok(a) = actions.cast::<PyArray2<f64>>() {
            let a = a.try_readonly()?;
            if a.shape() != [n, ad] {
                return Err(bad_shape(a.shape()));
            }
            match a.as_slice() {
                Ok(src) => self.actions.copy_from_slice(src),
                Err(_) => self.actions.iter_mut().zip(a.as_array().iter()).for_each(|(d, s)| *d = *s),
            }
        } else if let Ok(a) = actions.cast::<PyArray2<f32>>() {
            let a = a.try_readonly()?;
            if a.shape() != [n, ad] {
                return Err(bad_shape(a.shape()));
            }
            self.actions.iter_mut().zip(a.as_array().iter()).for_each(|(d, s)| *d = f64::from(*s));
        } else {
            return Err(PyTypeError::new_err(
                "actions must be a float64 or float32 numpy array of shape (N, action_dim)",
            ));
        }
        self.batch.check_actions(&self.actions).map_err(to_py)?;
        let VecCore { batch, actions, obs, reward, terminated, truncated, info, .. } = self;
        // Large batches step in slices of STEP_CHUNK_CARS per thread; between two slices the
        // GIL is taken back for a look at pending signals (Ctrl-C within about 0.1 s).
        let chunk = STEP_CHUNK_CARS.saturating_mul(batch.threads());
        let mut signal: Option<PyErr> = None;
        let outcome = py.detach(|| {
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                batch.step_interruptible(
                    actions,
                    StepBuffers { obs, reward, terminated, truncated, info },
                    chunk,
                    || {
                        signal = Python::attach(|py| py.check_signals().err());
                        signal.is_some()
                    },
                )
            }))
        });
        match outcome {
            Ok(Ok(None)) => {}
            Ok(Ok(Some(k))) => {
                let n = self.n();
                self.poisoned = Some(format!(
                    "a step was interrupted after {k} of {n} cars, so the cars are at different times; \
                     restore a snapshot (set_state) or make a new environment"
                ));
                return Err(signal.unwrap_or_else(|| self.alive().unwrap_err()));
            }
            Ok(Err(e)) => return Err(to_py(e)),
            Err(payload) => {
                self.poisoned = Some(format!(
                    "a batch worker panicked while stepping ({})",
                    panic_message(payload.as_ref())
                ));
                return Err(self.alive().unwrap_err());
            }
        }
        Ok((
            self.obs_array(py)?,
            PyArray1::from_slice(py, &self.reward),
            PyArray1::from_slice(py, &self.terminated),
            PyArray1::from_slice(py, &self.truncated),
            self.info_array(py)?,
        ))
    }

    /// The action mode, `"force"` or `"gain"`.
    #[getter]
    fn action_mode(&self) -> &'static str {
        match self.batch.cars()[0].config().action_mode {
            ActionMode::Force => "force",
            ActionMode::Gain => "gain",
        }
    }

    /// Values per action: 4 in gain mode with `gain_schedule="gains_damper"`, else 2.
    #[getter]
    fn action_dim(&self) -> usize {
        self.batch.action_dim()
    }

    /// What gain mode's action schedules: `"gains"` or `"gains_damper"`.
    #[getter]
    fn gain_schedule(&self) -> &'static str {
        self.batch.cars()[0].config().gain_schedule.name()
    }

    /// Largest scheduled damper weight of `gain_schedule="gains_damper"`.
    #[getter]
    fn damper_cancel_max(&self) -> f64 {
        self.batch.cars()[0].config().damper_cancel_max
    }

    /// Largest switching gains `(heave, pitch)` of gain mode.
    #[getter]
    fn k_max(&self) -> (f64, f64) {
        let k = self.batch.cars()[0].config().k_max;
        (k[0], k[1])
    }

    /// Control period, s.
    #[getter]
    fn control_period(&self) -> f64 {
        self.batch.cars()[0].config().control_period()
    }

    /// Attach one reference controller `name` (of `CONTROLLER_NAMES`, tuned by `params` with the
    /// keys of `controller_defaults`) per car; returns its id for `reference_actions`. In gain
    /// mode the controller's sliding law is the env's (`gain_law_params`), `params` may only set
    /// gain_*, rbf_*, k_min, k_max and ftc_* keys, and the name must be smc, fosmc or rbf_fosmc.
    #[pyo3(signature = (name, params=None))]
    fn attach_reference(&mut self, name: &str, params: Option<&Bound<'_, PyDict>>) -> PyResult<usize> {
        let env = self.batch.cars()[0].config();
        let config = match env.action_mode {
            ActionMode::Force => config_from(name, params)?,
            ActionMode::Gain => gain_mode_config_from(name, env.gain_law, params)?,
        };
        let policy = self.batch.reference_policy(&config).map_err(to_py)?;
        self.references.push(Some(policy));
        Ok(self.references.len() - 1)
    }

    /// The actions (float32, shape (N, action_dim)) that reference `id` chooses for the coming control
    /// period, each car's controller against its own car. Call once per step, before `step`
    /// (asking again before stepping returns the same actions); a controller is reset when its
    /// car starts a new episode; a car whose episode ended gets zeros (its action is ignored).
    fn reference_actions<'py>(&mut self, py: Python<'py>, id: usize) -> PyResult<Bound<'py, PyArray2<f32>>> {
        self.alive()?;
        let n = self.n();
        let VecCore { batch, references, reference_out, .. } = self;
        let policy = references.get_mut(id).and_then(Option::as_mut).ok_or_else(|| {
            PyValueError::new_err(format!("reference id {id} is not attached (attach_reference returns ids)"))
        })?;
        py.detach(|| batch.reference_actions(policy, reference_out)).map_err(to_py)?;
        let view = ArrayView2::from_shape((n, batch.action_dim()), &self.reference_out)
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(view.to_pyarray(py))
    }

    /// The fault diagnosis behind the last actions of reference `id`, per car: a dict of
    /// `alarm` (N×2 bool), `kind` (N×2 int64 codes of `FAULT_KIND_NAMES`), `effectiveness`
    /// (N×2) and `bias_n` (N×2, the estimated force offset, N), front and rear; `None` for a
    /// controller that does not diagnose faults (only `lqg_ftc` does).
    fn reference_diagnosis<'py>(&self, py: Python<'py>, id: usize) -> PyResult<Option<Bound<'py, PyDict>>> {
        self.alive()?;
        let policy = self.references.get(id).and_then(Option::as_ref).ok_or_else(|| {
            PyValueError::new_err(format!("reference id {id} is not attached (attach_reference returns ids)"))
        })?;
        let n = self.n();
        let mut values = vec![0.0; n * DIAGNOSIS_DIM];
        if !policy.diagnosis(&mut values).map_err(to_py)? {
            return Ok(None);
        }
        let column = |k: usize| -> Array2<f64> {
            Array2::from_shape_fn((n, 2), |(car, i)| values[car * DIAGNOSIS_DIM + 2 * k + i])
        };
        let out = PyDict::new(py);
        out.set_item("alarm", column(0).mapv(|v| v != 0.0).into_pyarray(py))?;
        out.set_item("kind", column(1).mapv(|v| v as i64).into_pyarray(py))?;
        out.set_item("effectiveness", column(2).into_pyarray(py))?;
        out.set_item("bias_n", column(3).into_pyarray(py))?;
        Ok(Some(out))
    }

    /// What a model-based controller with `lqr`'s information reads of car `index` (privileged):
    /// a dict of `state` (the plant state, 8, SI units as in `info["state"]`), `actuator_force`
    /// (N, 2: what the healthy actuators deliver now, before faults), `road` ([front, rear]
    /// heights now, m), `front_history` (the front road's heights now and at each earlier plant
    /// step, newest first, m: the `delay_steps + 2` the rear wheel will drive over), `delay_steps`
    /// and `delay_frac` (the rear delay `(a+b)/v` in plant steps, whole and fraction: the rear
    /// height is `(1 − frac) f[k − steps] + frac f[k − steps − 1]`), `rear_is_delayed_front`,
    /// `speed_mps`, `dt` (plant step, s), `time` (s), `params` (the car's parameters, as
    /// `default_params()`), `episode` (resets so far), `steps` (control periods this episode)
    /// and `needs_reset` (the episode ended; the next step resets).
    fn plant_view<'py>(&self, py: Python<'py>, index: i64) -> PyResult<Bound<'py, PyDict>> {
        self.alive()?;
        let env_car = &self.batch.cars()[self.index(index)?];
        let car = env_car.car();
        let road = car.road_state();
        let (delay_steps, delay_frac) = road.rear_delay();
        let history: Vec<f64> = (0..delay_steps + 2).map(|i| road.front_ago(i)).collect();
        let out = PyDict::new(py);
        out.set_item("state", car.state().to_vec().into_pyarray(py))?;
        out.set_item("actuator_force", car.actuator_force().to_vec().into_pyarray(py))?;
        out.set_item("road", road.heights().to_vec().into_pyarray(py))?;
        out.set_item("front_history", history.into_pyarray(py))?;
        out.set_item("delay_steps", delay_steps)?;
        out.set_item("delay_frac", delay_frac)?;
        out.set_item("rear_is_delayed_front", road.rear_is_delayed_front())?;
        out.set_item("speed_mps", road.speed_mps())?;
        out.set_item("dt", car.dt())?;
        out.set_item("time", car.time())?;
        out.set_item("params", params_to_dict(py, car.params())?)?;
        out.set_item("episode", env_car.episode())?;
        out.set_item("steps", env_car.steps())?;
        out.set_item("needs_reset", env_car.needs_reset())?;
        Ok(out)
    }

    /// Free the controllers of reference `id` (its id is not reused).
    fn release_reference(&mut self, id: usize) -> PyResult<()> {
        match self.references.get_mut(id) {
            Some(slot @ Some(_)) => {
                *slot = None;
                Ok(())
            }
            _ => Err(PyValueError::new_err(format!("reference id {id} is not attached"))),
        }
    }

    fn __repr__(&self) -> String {
        format!(
            "VecCore(num_envs={}, obs_dim={}, threads={}{})",
            self.n(),
            self.batch.obs_dim(),
            self.threads(),
            if self.poisoned.is_some() { ", closed" } else { "" }
        )
    }
}
