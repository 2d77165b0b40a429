//! Parameters from and to Python dicts.
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::to_py;
use crate::model::params::{DamperLaw, Params, NUMERIC_FIELDS};

/// Defaults overridden by the entries of `overrides` (a dict of field name to value, or None).
/// Unknown names and out-of-range values raise `ValueError` naming the field.
pub(crate) fn params_from(overrides: Option<&Bound<'_, PyDict>>) -> PyResult<Params> {
    let mut p = Params::default();
    let Some(overrides) = overrides else { return Ok(p) };
    for (key, value) in overrides.iter() {
        let name: String = key.extract().map_err(|_| PyTypeError::new_err("params keys must be str"))?;
        if name == "damper_law" {
            let law: String = value.extract().map_err(|_| {
                PyTypeError::new_err("params['damper_law'] must be \"signed\" or \"literal\"")
            })?;
            p.damper_law = DamperLaw::parse(&law).map_err(to_py)?;
            continue;
        }
        let v: f64 = value
            .extract()
            .map_err(|_| PyTypeError::new_err(format!("params[{name:?}] must be a number")))?;
        p.set(&name, v).map_err(to_py)?;
    }
    Ok(p)
}

/// The default parameters (Table 1 of the paper plus actuator and travel limits) as a dict of
/// field name to value in SI units.
#[pyfunction]
pub(crate) fn default_params(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    params_to_dict(py, &Params::default())
}

/// `p` as a dict of field name to value in SI units (the keys of `default_params()`).
pub(crate) fn params_to_dict<'py>(py: Python<'py>, p: &Params) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    for name in NUMERIC_FIELDS {
        out.set_item(*name, p.get(name).map_err(to_py)?)?;
    }
    out.set_item("damper_law", p.damper_law.name())?;
    Ok(out)
}
