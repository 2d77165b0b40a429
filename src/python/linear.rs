//! The linear model, its modes and the Wk weighting, for Python.
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::params::params_from;

pub(crate) fn to_array<'py, const R: usize, const C: usize>(
    py: Python<'py>,
    m: &nalgebra::SMatrix<f64, R, C>,
) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((R, C), |(i, j)| m[(i, j)]).into_pyarray(py)
}

/// `{"A": 8×8, "B": 8×2, "E": 8×4}` of the model linearised about static equilibrium.
#[pyfunction]
#[pyo3(signature = (params=None))]
pub(crate) fn linearize<'py>(
    py: Python<'py>,
    params: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let model = crate::model::linear::linearize(&params_from(params)?);
    let out = PyDict::new(py);
    out.set_item("A", to_array(py, &model.a))?;
    out.set_item("B", to_array(py, &model.b))?;
    out.set_item("E", to_array(py, &model.e))?;
    Ok(out)
}

/// The four vibration modes as dicts with `name`, `undamped_hz`, `natural_hz`, `damping_ratio`.
#[pyfunction]
#[pyo3(signature = (params=None))]
pub(crate) fn modes<'py>(
    py: Python<'py>,
    params: Option<&Bound<'py, PyDict>>,
) -> PyResult<Vec<Bound<'py, PyDict>>> {
    crate::model::linear::modes(&params_from(params)?)
        .into_iter()
        .map(|m| {
            let d = PyDict::new(py);
            d.set_item("name", m.name)?;
            d.set_item("undamped_hz", m.undamped_hz)?;
            d.set_item("natural_hz", m.natural_hz)?;
            d.set_item("damping_ratio", m.damping_ratio)?;
            Ok(d)
        })
        .collect()
}

/// |Wk| (ISO 2631-1) of the discrete weighting filter used by the metrics, at `freq_hz`.
#[pyfunction]
#[pyo3(signature = (freq_hz, dt=1e-3))]
pub(crate) fn wk_gain(freq_hz: f64, dt: f64) -> PyResult<f64> {
    crate::error::positive("dt", dt).map_err(super::to_py)?;
    Ok(crate::metrics::iso2631::WkFilter::new(dt).gain(freq_hz))
}
