//! Reference controllers from a name and a parameter dict.
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::to_py;
use crate::control::rbf::RbfParams;
use crate::control::sliding::ForceSplit;
use crate::control::{ControllerConfig, ControllerKind};
use crate::error::Error;

/// Numeric keys of `controller_params`.
const KEYS: [&str; 22] = [
    "alpha",
    "lambda",
    "epsilon",
    "gain_heave",
    "gain_pitch",
    "boundary_heave",
    "boundary_pitch",
    "memory_s",
    "reference_hz_heave",
    "reference_hz_pitch",
    "reference_damping",
    "damper_cancel",
    "rbf_eta",
    "rbf_momentum",
    "rbf_leakage",
    "k_min",
    "k_max",
    "rbf_s_scale",
    "rbf_s_dot_scale",
    "ftc_memory_s",
    "ftc_min_effectiveness",
    "ftc_excitation_n",
];

fn slot<'a>(c: &'a mut ControllerConfig, key: &str) -> Option<&'a mut f64> {
    let (s, r, f) = (&mut c.sliding, &mut c.rbf, &mut c.ftc);
    Some(match key {
        "alpha" => &mut s.alpha,
        "lambda" => &mut s.lambda,
        "epsilon" => &mut s.epsilon,
        "gain_heave" => &mut s.gain[0],
        "gain_pitch" => &mut s.gain[1],
        "boundary_heave" => &mut s.boundary[0],
        "boundary_pitch" => &mut s.boundary[1],
        "memory_s" => &mut s.memory_s,
        "reference_hz_heave" => &mut s.reference_hz[0],
        "reference_hz_pitch" => &mut s.reference_hz[1],
        "reference_damping" => &mut s.reference_damping,
        "damper_cancel" => &mut s.damper_cancel,
        "rbf_eta" => &mut r.eta,
        "rbf_momentum" => &mut r.momentum,
        "rbf_leakage" => &mut r.leakage,
        "k_min" => &mut r.k_min,
        "k_max" => &mut r.k_max,
        "rbf_s_scale" => &mut r.s_scale,
        "rbf_s_dot_scale" => &mut r.s_dot_scale,
        "ftc_memory_s" => &mut f.memory_s,
        "ftc_min_effectiveness" => &mut f.min_effectiveness,
        "ftc_excitation_n" => &mut f.excitation_n,
        _ => return None,
    })
}

/// The configuration of controller `name` with the overrides in `overrides`; validated.
pub(crate) fn config_from(name: &str, overrides: Option<&Bound<'_, PyDict>>) -> PyResult<ControllerConfig> {
    let mut config = ControllerConfig::defaults(ControllerKind::parse(name).map_err(to_py)?);
    let mut entries: Vec<(String, Bound<'_, PyAny>)> = Vec::new();
    if let Some(d) = overrides {
        for (k, v) in d.iter() {
            let key: String =
                k.extract().map_err(|_| PyTypeError::new_err("controller_params keys must be str"))?;
            entries.push((key, v));
        }
    }
    // Sliding-law fields first: the RBF defaults are derived from its gain and boundary layer.
    let is_rbf = |k: &str| k.starts_with("rbf_") || k == "k_min" || k == "k_max";
    for pass in [false, true] {
        if pass {
            config.rbf = RbfParams::around(config.sliding.gain[0], config.sliding.boundary[0]);
        }
        for (key, value) in entries.iter().filter(|(k, _)| is_rbf(k) == pass) {
            if key == "split" {
                let v: String = value.extract().map_err(|_| PyTypeError::new_err("split must be a str"))?;
                config.sliding.split = ForceSplit::parse(&v).map_err(to_py)?;
                continue;
            }
            let v: f64 = value
                .extract()
                .map_err(|_| PyTypeError::new_err(format!("controller_params[{key:?}] must be a number")))?;
            *slot(&mut config, key).ok_or_else(|| {
                to_py(Error::invalid(
                    "controller_params",
                    key.as_str(),
                    format!("one of split, {}", KEYS.join(", ")),
                ))
            })? = v;
        }
    }
    config.validate().map_err(to_py)?;
    Ok(config)
}

/// The default `controller_params` of controller `name`, as a dict.
#[pyfunction]
pub(crate) fn controller_defaults<'py>(py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyDict>> {
    let mut config = config_from(name, None)?;
    let out = PyDict::new(py);
    for key in KEYS {
        if let Some(v) = slot(&mut config, key) {
            out.set_item(key, *v)?;
        }
    }
    let split = match config.sliding.split {
        ForceSplit::Decoupled => "decoupled",
        ForceSplit::HeaveOnly => "heave_only",
    };
    out.set_item("split", split)?;
    Ok(out)
}
