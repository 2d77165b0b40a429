//! `DomainRandomisation`: random road and vehicle parameters per car and episode, for Python.
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::fault_sampler::{names, pair};
use super::params::params_from;
use super::road::Road;
use super::simulate::AnyRoad;
use super::to_py;
use crate::model::params::NUMERIC_FIELDS;
use crate::rl::env::EnvConfig;
use crate::rl::randomisation::DomainRandomisation as Core;

/// Per car and episode: an ISO 8608 road of a class drawn uniformly from `road_classes` at a
/// speed uniform on `speed_mps` (m/s) (`road_classes=None` keeps the env's road), masses,
/// pitch inertia, stiffnesses and damping each scaled by a factor uniform on `[1 − f, 1 + f]`
/// (`mass`, `inertia`, `stiffness`, `damping` are the fractions f ∈ [0, 1)), and the actuator
/// force limit uniform on `force_limit_n = (low, high)` N (None keeps it).
#[pyclass(module = "halfcar_gym._core", eq)]
#[derive(Clone, PartialEq)]
pub(crate) struct DomainRandomisation {
    pub(crate) cfg: Core,
}

impl DomainRandomisation {
    fn update(&mut self, edit: impl FnOnce(&mut Core)) -> PyResult<()> {
        let mut next = self.cfg.clone();
        edit(&mut next);
        next.validate().map_err(to_py)?;
        self.cfg = next;
        Ok(())
    }
}

/// `None` or the value's Debug form (lists and tuples read as Python).
fn py_opt<T: std::fmt::Debug>(v: &Option<T>) -> String {
    v.as_ref().map_or_else(|| "None".to_string(), |x| format!("{x:?}"))
}

fn classes(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Vec<String>>> {
    obj.map(|o| names("road_classes", o)).transpose()
}

#[pymethods]
impl DomainRandomisation {
    #[new]
    #[pyo3(signature = (
        road_classes=Some(vec!["A".to_string(), "B".to_string(), "C".to_string()]), speed_mps=(10.0, 30.0),
        *, mass=0.0, inertia=0.0, stiffness=0.0, damping=0.0, force_limit_n=None
    ))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        road_classes: Option<Vec<String>>,
        speed_mps: (f64, f64),
        mass: f64,
        inertia: f64,
        stiffness: f64,
        damping: f64,
        force_limit_n: Option<(f64, f64)>,
    ) -> PyResult<Self> {
        let cfg = Core { road_classes, speed_mps, mass, inertia, stiffness, damping, force_limit_n };
        cfg.validate().map_err(to_py)?;
        Ok(DomainRandomisation { cfg })
    }

    /// `(params, road)` of episode `episode` of the car seeded `seed`: `params` (a dict of every
    /// numeric parameter) starts from the defaults overridden by `params`, `road` from `road`
    /// (default ISO 8608 class B at 60 km/h) when `road_classes` is None.
    #[pyo3(signature = (seed, episode=0, params=None, road=None))]
    fn draw<'py>(
        &self,
        py: Python<'py>,
        seed: u64,
        episode: u64,
        params: Option<&Bound<'py, PyDict>>,
        road: Option<AnyRoad<'py>>,
    ) -> PyResult<(Bound<'py, PyDict>, Road)> {
        let base = params_from(params)?;
        let base_road = road.map(|r| r.spec()).unwrap_or_else(|| EnvConfig::default().road);
        let (p, spec) = self.cfg.draw(&base, &base_road, seed, episode).map_err(to_py)?;
        let out = PyDict::new(py);
        for name in NUMERIC_FIELDS {
            out.set_item(*name, p.get(name).map_err(to_py)?)?;
        }
        out.set_item("damper_law", p.damper_law.name())?;
        Ok((out, Road { spec }))
    }

    /// ISO 8608 classes drawn from (None = keep the env's road).
    #[getter]
    fn get_road_classes(&self) -> Option<Vec<String>> {
        self.cfg.road_classes.clone()
    }
    #[setter]
    fn set_road_classes(&mut self, v: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let c = classes(v)?;
        self.update(|cfg| cfg.road_classes = c)
    }

    /// Speed range, m/s.
    #[getter]
    fn get_speed_mps(&self) -> (f64, f64) {
        self.cfg.speed_mps
    }
    #[setter]
    fn set_speed_mps(&mut self, v: &Bound<'_, PyAny>) -> PyResult<()> {
        let p = pair("speed_mps", v)?;
        self.update(|c| c.speed_mps = p)
    }

    /// ± fraction of the masses.
    #[getter]
    fn get_mass(&self) -> f64 {
        self.cfg.mass
    }
    #[setter]
    fn set_mass(&mut self, v: f64) -> PyResult<()> {
        self.update(|c| c.mass = v)
    }

    /// ± fraction of the pitch inertia.
    #[getter]
    fn get_inertia(&self) -> f64 {
        self.cfg.inertia
    }
    #[setter]
    fn set_inertia(&mut self, v: f64) -> PyResult<()> {
        self.update(|c| c.inertia = v)
    }

    /// ± fraction of the stiffnesses.
    #[getter]
    fn get_stiffness(&self) -> f64 {
        self.cfg.stiffness
    }
    #[setter]
    fn set_stiffness(&mut self, v: f64) -> PyResult<()> {
        self.update(|c| c.stiffness = v)
    }

    /// ± fraction of the damping coefficients.
    #[getter]
    fn get_damping(&self) -> f64 {
        self.cfg.damping
    }
    #[setter]
    fn set_damping(&mut self, v: f64) -> PyResult<()> {
        self.update(|c| c.damping = v)
    }

    /// Force limit range, N (None = keep).
    #[getter]
    fn get_force_limit_n(&self) -> Option<(f64, f64)> {
        self.cfg.force_limit_n
    }
    #[setter]
    fn set_force_limit_n(&mut self, v: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let p = v.map(|o| pair("force_limit_n", o)).transpose()?;
        self.update(|c| c.force_limit_n = p)
    }

    /// The settings as a dict: `DomainRandomisation(**d)` rebuilds it.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let c = &self.cfg;
        let d = PyDict::new(py);
        d.set_item("road_classes", c.road_classes.clone())?;
        d.set_item("speed_mps", c.speed_mps)?;
        d.set_item("mass", c.mass)?;
        d.set_item("inertia", c.inertia)?;
        d.set_item("stiffness", c.stiffness)?;
        d.set_item("damping", c.damping)?;
        d.set_item("force_limit_n", c.force_limit_n)?;
        Ok(d)
    }

    fn __getstate__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.to_dict(py)
    }

    /// Pickling: the settings of `to_dict`, validated again.
    fn __setstate__(&mut self, state: &Bound<'_, PyDict>) -> PyResult<()> {
        let built = state.py().get_type::<DomainRandomisation>().call((), Some(state))?;
        self.cfg = built.cast::<DomainRandomisation>()?.borrow().cfg.clone();
        Ok(())
    }

    fn __copy__(&self) -> Self {
        self.clone()
    }

    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> Self {
        self.clone()
    }

    /// A copy (settings are mutable).
    fn copy(&self) -> Self {
        self.clone()
    }

    fn __repr__(&self) -> String {
        let c = &self.cfg;
        format!(
            "DomainRandomisation(road_classes={}, speed_mps={:?}, mass={:?}, inertia={:?}, stiffness={:?}, \
             damping={:?}, force_limit_n={})",
            py_opt(&c.road_classes),
            c.speed_mps,
            c.mass,
            c.inertia,
            c.stiffness,
            c.damping,
            py_opt(&c.force_limit_n)
        )
    }
}
