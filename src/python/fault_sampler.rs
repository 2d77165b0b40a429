//! `FaultSampler`: random actuator faults per car and episode, for Python.
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

use super::fault::Fault;
use super::to_py;
use crate::rl::fault_sampler::{
    episode_seed, fault_rng, FaultSamplerConfig, SampledActuators, SampledKind, KIND_NAMES,
};

/// Draws per car and episode which actuators fail, the kind (`gain`, `bias`, `stuck`, `dead`,
/// `intermittent`, `drift`), its magnitude and its onset (s). `severity ∈ [0, 1]` scales the
/// failure probability and the magnitudes (0 = healthy). Every setting is a validated attribute;
/// the exact distributions are in docs/faults.md and `src/rl/fault_sampler.rs`.
#[pyclass(module = "halfcar_gym._core", eq)]
#[derive(Clone, PartialEq)]
pub(crate) struct FaultSampler {
    pub(crate) cfg: FaultSamplerConfig,
}

/// A `(low, high)` pair for `field`, else `ValueError` naming it.
pub(crate) fn pair(field: &str, obj: &Bound<'_, PyAny>) -> PyResult<(f64, f64)> {
    obj.extract::<(f64, f64)>().map_err(|_| {
        PyValueError::new_err(format!("{field} = {obj}: expected a pair (low, high) of numbers"))
    })
}

/// A list of names for `field` (a lone string is refused: it would read as letters).
pub(crate) fn names(field: &str, obj: &Bound<'_, PyAny>) -> PyResult<Vec<String>> {
    let err = || PyValueError::new_err(format!("{field} = {obj}: expected a list of names"));
    if obj.is_instance_of::<PyString>() {
        return Err(err());
    }
    obj.extract::<Vec<String>>().map_err(|_| err())
}

fn parse_kinds(obj: &Bound<'_, PyAny>) -> PyResult<Vec<SampledKind>> {
    names("kinds", obj)?.iter().map(|k| SampledKind::parse(k).map_err(to_py)).collect()
}

impl FaultSampler {
    fn update(&mut self, edit: impl FnOnce(&mut FaultSamplerConfig)) -> PyResult<()> {
        let mut next = self.cfg.clone();
        edit(&mut next);
        next.validate().map_err(to_py)?;
        self.cfg = next;
        Ok(())
    }
}

#[pymethods]
impl FaultSampler {
    #[new]
    #[pyo3(signature = (
        severity=1.0, kinds=None, *, failure_probability=0.5, gain_min=0.2, bias_max_n=500.0,
        intermittent_period_s=None, intermittent_duty=None, intermittent_min=0.0,
        drift_rate_per_s=None, drift_floor_min=0.2, onset_s=None, actuators="both"
    ))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        severity: f64,
        kinds: Option<&Bound<'_, PyAny>>,
        failure_probability: f64,
        gain_min: f64,
        bias_max_n: f64,
        intermittent_period_s: Option<&Bound<'_, PyAny>>,
        intermittent_duty: Option<&Bound<'_, PyAny>>,
        intermittent_min: f64,
        drift_rate_per_s: Option<&Bound<'_, PyAny>>,
        drift_floor_min: f64,
        onset_s: Option<&Bound<'_, PyAny>>,
        actuators: &str,
    ) -> PyResult<Self> {
        let d = FaultSamplerConfig::default();
        let opt_pair = |name: &str, obj: Option<&Bound<'_, PyAny>>, default: (f64, f64)| match obj {
            Some(o) => pair(name, o),
            None => Ok(default),
        };
        let cfg = FaultSamplerConfig {
            severity,
            kinds: match kinds {
                Some(k) => parse_kinds(k)?,
                None => d.kinds.clone(),
            },
            failure_probability,
            gain_min,
            bias_max_n,
            intermittent_period_s: opt_pair(
                "intermittent_period_s",
                intermittent_period_s,
                d.intermittent_period_s,
            )?,
            intermittent_duty: opt_pair("intermittent_duty", intermittent_duty, d.intermittent_duty)?,
            intermittent_min,
            drift_rate_per_s: opt_pair("drift_rate_per_s", drift_rate_per_s, d.drift_rate_per_s)?,
            drift_floor_min,
            onset_s: opt_pair("onset_s", onset_s, d.onset_s)?,
            actuators: SampledActuators::parse(actuators).map_err(to_py)?,
        };
        cfg.validate().map_err(to_py)?;
        Ok(FaultSampler { cfg })
    }

    /// The faults of episode `episode` (0 = the seeded reset, then 1, 2, ... for the following
    /// automatic resets) of the car seeded `seed`: what the environment gives that car.
    #[pyo3(signature = (seed, episode=0))]
    fn draw(&self, seed: u64, episode: u64) -> Fault {
        Fault { fault: self.cfg.draw(seed, episode) }
    }

    /// The faults of the episode seeded `episode_seed` (the seed the environment derives).
    fn draw_episode_seed(&self, episode_seed: u64) -> Fault {
        Fault { fault: self.cfg.sample(&mut fault_rng(episode_seed)) }
    }

    /// One draw seeded from a numpy `Generator` (`rng.integers(2**63)`), so a `FaultSampler`
    /// also works wherever a Python sampler with `.sample(rng)` is accepted.
    fn sample(&self, rng: &Bound<'_, PyAny>) -> PyResult<Fault> {
        let seed: u64 = rng.call_method1("integers", (1u64 << 63,))?.extract()?;
        Ok(Fault { fault: self.cfg.sample(&mut fault_rng(episode_seed(seed, 0))) })
    }

    /// Severity in [0, 1]: scales the failure probability and the magnitudes.
    #[getter]
    fn get_severity(&self) -> f64 {
        self.cfg.severity
    }
    #[setter]
    fn set_severity(&mut self, v: f64) -> PyResult<()> {
        self.update(|c| c.severity = v)
    }

    /// Kinds drawn from, uniformly.
    #[getter]
    fn get_kinds(&self) -> Vec<&'static str> {
        self.cfg.kinds.iter().map(|k| k.name()).collect()
    }
    #[setter]
    fn set_kinds(&mut self, v: &Bound<'_, PyAny>) -> PyResult<()> {
        let kinds = parse_kinds(v)?;
        self.update(|c| c.kinds = kinds)
    }

    /// Probability that an actuator fails at severity 1 (times severity in general).
    #[getter]
    fn get_failure_probability(&self) -> f64 {
        self.cfg.failure_probability
    }
    #[setter]
    fn set_failure_probability(&mut self, v: f64) -> PyResult<()> {
        self.update(|c| c.failure_probability = v)
    }

    /// Smallest gain-loss effectiveness at severity 1.
    #[getter]
    fn get_gain_min(&self) -> f64 {
        self.cfg.gain_min
    }
    #[setter]
    fn set_gain_min(&mut self, v: f64) -> PyResult<()> {
        self.update(|c| c.gain_min = v)
    }

    /// Largest bias force at severity 1, N.
    #[getter]
    fn get_bias_max_n(&self) -> f64 {
        self.cfg.bias_max_n
    }
    #[setter]
    fn set_bias_max_n(&mut self, v: f64) -> PyResult<()> {
        self.update(|c| c.bias_max_n = v)
    }

    /// Intermittent period range, s.
    #[getter]
    fn get_intermittent_period_s(&self) -> (f64, f64) {
        self.cfg.intermittent_period_s
    }
    #[setter]
    fn set_intermittent_period_s(&mut self, v: &Bound<'_, PyAny>) -> PyResult<()> {
        let p = pair("intermittent_period_s", v)?;
        self.update(|c| c.intermittent_period_s = p)
    }

    /// Intermittent duty range.
    #[getter]
    fn get_intermittent_duty(&self) -> (f64, f64) {
        self.cfg.intermittent_duty
    }
    #[setter]
    fn set_intermittent_duty(&mut self, v: &Bound<'_, PyAny>) -> PyResult<()> {
        let p = pair("intermittent_duty", v)?;
        self.update(|c| c.intermittent_duty = p)
    }

    /// Smallest effectiveness while an intermittent fault acts, at severity 1.
    #[getter]
    fn get_intermittent_min(&self) -> f64 {
        self.cfg.intermittent_min
    }
    #[setter]
    fn set_intermittent_min(&mut self, v: f64) -> PyResult<()> {
        self.update(|c| c.intermittent_min = v)
    }

    /// Drift rate range, 1/s.
    #[getter]
    fn get_drift_rate_per_s(&self) -> (f64, f64) {
        self.cfg.drift_rate_per_s
    }
    #[setter]
    fn set_drift_rate_per_s(&mut self, v: &Bound<'_, PyAny>) -> PyResult<()> {
        let p = pair("drift_rate_per_s", v)?;
        self.update(|c| c.drift_rate_per_s = p)
    }

    /// Smallest drift floor at severity 1.
    #[getter]
    fn get_drift_floor_min(&self) -> f64 {
        self.cfg.drift_floor_min
    }
    #[setter]
    fn set_drift_floor_min(&mut self, v: f64) -> PyResult<()> {
        self.update(|c| c.drift_floor_min = v)
    }

    /// Onset range within the episode, s.
    #[getter]
    fn get_onset_s(&self) -> (f64, f64) {
        self.cfg.onset_s
    }
    #[setter]
    fn set_onset_s(&mut self, v: &Bound<'_, PyAny>) -> PyResult<()> {
        let p = pair("onset_s", v)?;
        self.update(|c| c.onset_s = p)
    }

    /// Which actuators may fail: `both` (independently), `front`, `rear`, or `one` (either,
    /// drawn per episode).
    #[getter]
    fn get_actuators(&self) -> &'static str {
        self.cfg.actuators.name()
    }
    #[setter]
    fn set_actuators(&mut self, v: &str) -> PyResult<()> {
        let a = SampledActuators::parse(v).map_err(to_py)?;
        self.update(|c| c.actuators = a)
    }

    /// The settings as a dict: `FaultSampler(**d)` rebuilds the sampler.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let c = &self.cfg;
        let d = PyDict::new(py);
        d.set_item("severity", c.severity)?;
        d.set_item("kinds", self.get_kinds())?;
        d.set_item("failure_probability", c.failure_probability)?;
        d.set_item("gain_min", c.gain_min)?;
        d.set_item("bias_max_n", c.bias_max_n)?;
        d.set_item("intermittent_period_s", c.intermittent_period_s)?;
        d.set_item("intermittent_duty", c.intermittent_duty)?;
        d.set_item("intermittent_min", c.intermittent_min)?;
        d.set_item("drift_rate_per_s", c.drift_rate_per_s)?;
        d.set_item("drift_floor_min", c.drift_floor_min)?;
        d.set_item("onset_s", c.onset_s)?;
        d.set_item("actuators", c.actuators.name())?;
        Ok(d)
    }

    fn __getstate__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.to_dict(py)
    }

    /// Pickling: the settings of `to_dict`, validated again.
    fn __setstate__(&mut self, state: &Bound<'_, PyDict>) -> PyResult<()> {
        let built = state.py().get_type::<FaultSampler>().call((), Some(state))?;
        self.cfg = built.cast::<FaultSampler>()?.borrow().cfg.clone();
        Ok(())
    }

    /// A copy (settings are mutable).
    fn copy(&self) -> Self {
        self.clone()
    }

    fn __copy__(&self) -> Self {
        self.clone()
    }

    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> Self {
        self.clone()
    }

    fn __repr__(&self) -> String {
        let c = &self.cfg;
        format!(
            "FaultSampler(severity={:?}, kinds={:?}, failure_probability={:?}, onset_s={:?}, actuators={:?})",
            c.severity,
            self.get_kinds(),
            c.failure_probability,
            c.onset_s,
            c.actuators.name()
        )
    }
}

/// Names of the fault kind codes of the environment's `fault_kind` info: code `i` is
/// `FAULT_KIND_NAMES[i]` (0 = healthy).
pub(crate) fn fault_kind_names() -> Vec<&'static str> {
    std::iter::once("none").chain(KIND_NAMES).collect()
}
