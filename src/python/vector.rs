//! `VecCore`: the batch of environment cars behind `halfcar_gym.envs.HalfCarVectorEnv` (and,
//! with one car, behind the single `HalfCarEnv`). Validation at the boundary, the GIL released
//! around each batch step, persistent output buffers copied into fresh numpy arrays.
use numpy::ndarray::ArrayView2;
use numpy::{PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods, ToPyArray};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::controller::{config_from, gain_law_from, gain_mode_config_from};
use super::fault::Fault;
use super::fault_sampler::FaultSampler;
use super::params::params_from;
use super::randomisation::DomainRandomisation;
use super::simulate::{control_steps, AnyRoad};
use super::to_py;
use crate::batch::{Batch, StepBuffers};
use crate::control::{ControllerConfig, ControllerKind};
use crate::env::{self, ActionMode, EnvConfig, RewardWeights, INFO_DIM};
use crate::error::{positive, Error};
use crate::metrics::INDICATORS;
use crate::policy::ReferencePolicy;

/// The flat info layout: `(key, start, stop)` column ranges of the info array.
const INFO_LAYOUT: [(&str, usize, usize); 12] = [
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
/// info values N×35 (float64, columns per `info_layout`).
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
        preview=0, preview_spacing=0.5, observe_fault=false, observe_state=false,
        terminate_on_travel=true, k_max=None, gain_law_params=None, residual_on=None,
        residual_scale=0.25, seed=0))]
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
        terminate_on_travel: bool,
        k_max: Option<(f64, f64)>,
        gain_law_params: Option<&Bound<'_, PyDict>>,
        residual_on: Option<&str>,
        residual_scale: f64,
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
        positive("dt", dt).map_err(to_py)?;
        let defaults = EnvConfig::default();
        let cfg = EnvConfig {
            params: params_from(params)?,
            road: road.map(|r| r.spec()).unwrap_or(defaults.road),
            fault: fault.map(|f| f.fault).unwrap_or_default(),
            dt,
            control_steps: control_steps(Some(control_period), dt)?,
            max_episode_steps: max_episode_steps as u32,
            action_mode: ActionMode::parse(action_mode).map_err(to_py)?,
            reward: weights_from(reward_weights)?,
            preview: preview as usize,
            preview_spacing_m: preview_spacing,
            observe_fault,
            observe_state,
            terminate_on_travel,
            k_max: k_max.map_or(defaults.k_max, |(a, b)| [a, b]),
            gain_law: gain_law_from(gain_law_params)?,
            residual_on: match residual_on {
                None => None,
                Some(name) => Some(ControllerConfig::defaults(ControllerKind::parse(name).map_err(to_py)?)),
            },
            residual_scale,
        };
        let n = num_envs as usize;
        let obs_names = cfg.obs_names();
        let batch = Batch::new(cfg, n, num_threads as usize, seed).map_err(to_py)?;
        let d = batch.obs_dim();
        Ok(VecCore {
            batch,
            actions: vec![0.0; 2 * n],
            obs: vec![0.0; n * d],
            reward: vec![0.0; n],
            terminated: vec![false; n],
            truncated: vec![false; n],
            info: vec![0.0; n * INFO_DIM],
            obs_names,
            references: Vec::new(),
            reference_out: vec![0.0; 2 * n],
        })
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
        let i = self.index(index)?;
        self.batch.set_road(i, road.spec()).map_err(to_py)
    }

    /// Car `index` has actuator faults `fault` from its next reset on.
    fn set_fault(&mut self, index: i64, fault: PyRef<'_, Fault>) -> PyResult<()> {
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

    /// Reset the cars where `mask` (bool array of N) is true, all when None; car i with
    /// `seed + i` when a seed is given. Returns `(obs, info)` of every car.
    #[pyo3(signature = (seed=None, mask=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<u64>,
        mask: Option<PyReadonlyArray1<'py, bool>>,
    ) -> PyResult<ResetReturn<'py>> {
        let mask: Option<Vec<bool>> = mask.map(|m| m.as_array().to_vec());
        self.batch.reset(seed, mask.as_deref(), &mut self.obs, &mut self.info).map_err(to_py)?;
        Ok((self.obs_array(py)?, self.info_array(py)?))
    }

    /// One control period for every car under `actions` (float64, shape (N, 2)); next-step
    /// autoreset. Wrong shape or a non-finite value raises ValueError (naming the car) and
    /// changes nothing. Returns `(obs, reward, terminated, truncated, info)`.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<StepReturn<'py>> {
        let n = self.n();
        if actions.shape() != [n, 2] {
            return Err(PyValueError::new_err(format!(
                "actions must have shape ({n}, 2) (one row per car: front, rear), got {:?}",
                actions.shape()
            )));
        }
        for (dst, src) in self.actions.iter_mut().zip(actions.as_array().iter()) {
            *dst = *src;
        }
        drop(actions);
        self.batch.check_actions(&self.actions).map_err(to_py)?;
        let VecCore { batch, actions, obs, reward, terminated, truncated, info, .. } = self;
        py.detach(|| batch.step(actions, StepBuffers { obs, reward, terminated, truncated, info }))
            .map_err(to_py)?;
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

    /// The actions (float32, shape (N, 2)) that reference `id` chooses for the coming control
    /// period, each car's controller against its own car. Call once per step, before `step`
    /// (asking again before stepping returns the same actions); a controller is reset when its
    /// car starts a new episode; a car whose episode ended gets zeros (its action is ignored).
    fn reference_actions<'py>(&mut self, py: Python<'py>, id: usize) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let n = self.n();
        let VecCore { batch, references, reference_out, .. } = self;
        let policy = references.get_mut(id).and_then(Option::as_mut).ok_or_else(|| {
            PyValueError::new_err(format!("reference id {id} is not attached (attach_reference returns ids)"))
        })?;
        py.detach(|| batch.reference_actions(policy, reference_out)).map_err(to_py)?;
        let view = ArrayView2::from_shape((n, 2), &self.reference_out)
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok(view.to_pyarray(py))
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
            "VecCore(num_envs={}, obs_dim={}, threads={})",
            self.n(),
            self.batch.obs_dim(),
            self.threads()
        )
    }
}
