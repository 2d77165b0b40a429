//! The fractional operators of [`crate::fractional`] applied to whole signals, for Python.
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::to_py;
use crate::error::Error;
use crate::fractional::{
    Discretisation, GlConfig, GrunwaldLetnikov, Oustaloup, OustaloupConfig, DEFAULT_MAX_MEMORY, MAX_MEMORY,
    MAX_ORDER,
};

/// `x` as a contiguous 1-D float64 array of finite values, or a `ValueError` naming `x`.
fn signal<'py>(py: Python<'py>, x: &Bound<'py, PyAny>) -> PyResult<PyReadonlyArray1<'py, f64>> {
    let np = py.import("numpy")?;
    let kwargs = PyDict::new(py);
    kwargs.set_item("dtype", np.getattr("float64")?)?;
    kwargs.set_item("order", "C")?;
    let array = np.call_method("asarray", (x,), Some(&kwargs)).map_err(|e| {
        PyValueError::new_err(format!("x must be a 1-D sequence of finite floats: {}", e.value(py)))
    })?;
    let ndim = array.cast::<PyUntypedArray>().map(|a| a.ndim()).unwrap_or(0);
    if ndim != 1 {
        return Err(PyValueError::new_err(format!(
            "x must be a 1-D sequence of finite floats, got an array of {ndim} dimensions"
        )));
    }
    let array: PyReadonlyArray1<'py, f64> = array.extract()?;
    if let Some((i, &v)) = array.as_slice()?.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(to_py(Error::range(format!("x[{i}]"), v, "a finite number")));
    }
    Ok(array)
}

/// Grünwald–Letnikov fractional derivative (`alpha > 0`) or integral (`alpha < 0`) of the signal
/// `x` sampled every `dt` s, `alpha` in [-2, 2]: `y[k] = dt^-alpha Σ_{j<L} w_j x[k-j]`, first
/// order in `dt`. `memory` is the short-memory length L in samples (default `None`: the full
/// memory, L = len(x)); `caputo=True` applies the derivative to `x - x[0]` (ignored for
/// integrals). Returns an array of the same length as `x`.
#[pyfunction]
#[pyo3(signature = (x, alpha, dt, memory=None, caputo=true))]
pub(crate) fn gl<'py>(
    py: Python<'py>,
    x: &Bound<'py, PyAny>,
    alpha: f64,
    dt: f64,
    memory: Option<i64>,
    caputo: bool,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let x = signal(py, x)?;
    let xs = x.as_slice()?;
    let memory = match memory {
        Some(m) if m < 1 || m > MAX_MEMORY as i64 => {
            return Err(to_py(Error::range(
                "memory",
                m as f64,
                format!("an integer in [1, {MAX_MEMORY}] samples"),
            )))
        }
        Some(m) => Some(m as usize),
        None if xs.len() > MAX_MEMORY => {
            return Err(to_py(Error::range(
                "memory",
                xs.len() as f64,
                format!("at most {MAX_MEMORY} samples for the full memory (memory=None): pass memory"),
            )))
        }
        None => None,
    };
    let config = GlConfig {
        memory,
        max_memory: if xs.is_empty() { DEFAULT_MAX_MEMORY } else { xs.len() },
        caputo,
        ..GlConfig::new(alpha, dt)
    };
    let mut op = GrunwaldLetnikov::new(&config).map_err(to_py)?;
    let y: Vec<f64> = py.detach(|| xs.iter().map(|&v| op.step(v)).collect());
    Ok(y.into_pyarray(py))
}

/// Oustaloup recursive approximation of `s^alpha` (`alpha` in (-1, 1); a derivative for
/// `alpha > 0`, an integral for `alpha < 0`) applied to the signal `x` sampled every `dt` s,
/// starting from rest. `order` N gives 2N + 1 first-order sections fitted over
/// `band = (wb, wh)` rad/s (follows `(jw)^alpha` about a decade inside the band and well below
/// Nyquist `pi/dt`); `method` is `"exact"` (matched pole-zero) or `"tustin"`.
#[pyfunction]
#[pyo3(signature = (x, alpha, dt, order=5, band=(1e-3, 1e4), method="exact"))]
pub(crate) fn oustaloup<'py>(
    py: Python<'py>,
    x: &Bound<'py, PyAny>,
    alpha: f64,
    dt: f64,
    order: i64,
    band: (f64, f64),
    method: &str,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let x = signal(py, x)?;
    let xs = x.as_slice()?;
    let method = Discretisation::parse(method).map_err(to_py)?;
    if order < 1 {
        return Err(to_py(Error::range("order", order as f64, format!("an integer in [1, {MAX_ORDER}]"))));
    }
    let order = usize::try_from(order).unwrap_or(usize::MAX);
    let config = OustaloupConfig { alpha, dt, order, band, method };
    let mut filter = Oustaloup::new(&config).map_err(to_py)?;
    let y: Vec<f64> = py.detach(|| xs.iter().map(|&v| filter.step(v)).collect());
    Ok(y.into_pyarray(py))
}
