//! Reference controllers from a name and a parameter dict.
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use numpy::ndarray::Array2;
use numpy::IntoPyArray;

use super::linear::to_array;
use super::to_py;
use crate::control::lqr::{road_register, RegisterSpec};
use crate::control::rbf::RbfParams;
use crate::control::sliding::{ForceSplit, SlidingParams};
use crate::control::{ControllerConfig, ControllerKind};
use crate::error::Error;

/// Numeric keys of `controller_params`.
const KEYS: [&str; 36] = [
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
    "lqr_speed_mps",
    "lqr_weight_body_acc",
    "lqr_weight_pitch_acc",
    "lqr_weight_deflection",
    "lqr_weight_tire_load",
    "lqr_weight_effort",
    "lqr_effort_scale",
    "lqr_preview_s",
    "lqg_sensor_noise",
    "fdi_force_noise_n",
    "fdi_cusum_drift",
    "fdi_cusum_threshold",
    "fdi_effectiveness_walk",
    "fdi_offset_walk_n",
];

fn slot<'a>(c: &'a mut ControllerConfig, key: &str) -> Option<&'a mut f64> {
    let (s, r, f, l, d) = (&mut c.sliding, &mut c.rbf, &mut c.ftc, &mut c.lqr, &mut c.fdi);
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
        "lqr_speed_mps" => &mut l.speed_mps,
        "lqr_weight_body_acc" => &mut l.body_acc,
        "lqr_weight_pitch_acc" => &mut l.pitch_acc,
        "lqr_weight_deflection" => &mut l.deflection,
        "lqr_weight_tire_load" => &mut l.tire_load,
        "lqr_weight_effort" => &mut l.effort,
        "lqr_effort_scale" => &mut l.effort_scale,
        "lqr_preview_s" => &mut l.preview_s,
        "lqg_sensor_noise" => &mut l.sensor_noise,
        "fdi_force_noise_n" => &mut d.force_noise_n,
        "fdi_cusum_drift" => &mut d.cusum_drift,
        "fdi_cusum_threshold" => &mut d.cusum_threshold,
        "fdi_effectiveness_walk" => &mut d.effectiveness_walk,
        "fdi_offset_walk_n" => &mut d.offset_walk_n,
        _ => return None,
    })
}

/// Which keys of `controller_params` a caller may set.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Keys {
    /// Every key.
    All,
    /// Only the sliding-law keys (and `split`): the env's `gain_law_params`.
    Sliding,
    /// Only the RBF and FTC keys: a gain-mode reference, whose law is the env's.
    NotSliding,
}

fn is_rbf(key: &str) -> bool {
    key.starts_with("rbf_") || key == "k_min" || key == "k_max"
}

/// A key of the sliding law proper (not its switching gains, not the RBF, FTC or LQR).
fn is_sliding(key: &str) -> bool {
    !(is_rbf(key) || key.starts_with("ftc_") || is_lqr(key) || is_gain(key))
}

fn is_lqr(key: &str) -> bool {
    key.starts_with("lqr_") || key.starts_with("lqg_") || key.starts_with("fdi_")
}

fn is_gain(key: &str) -> bool {
    key == "gain_heave" || key == "gain_pitch"
}

/// `config` with the overrides in `overrides` (a dict named `what` in messages); validated.
fn apply(
    mut config: ControllerConfig,
    overrides: Option<&Bound<'_, PyDict>>,
    what: &str,
    keys: Keys,
) -> PyResult<ControllerConfig> {
    let mut entries: Vec<(String, Bound<'_, PyAny>)> = Vec::new();
    if let Some(d) = overrides {
        for (k, v) in d.iter() {
            let key: String =
                k.extract().map_err(|_| PyTypeError::new_err(format!("{what} keys must be str")))?;
            let refused = match keys {
                Keys::All => None,
                Keys::Sliding => (!is_sliding(&key)).then_some(
                    "only sliding-law keys (not gain_*: the action sets the gains; not rbf_*/k_*/ftc_*/lqr_*)",
                ),
                Keys::NotSliding => is_sliding(&key).then_some(
                    "only gain_*, rbf_*, k_min, k_max and ftc_* keys in gain mode (the sliding law is \
                     the env's: tune it with the env's gain_law_params)",
                ),
            };
            if let Some(allowed) = refused {
                if slot(&mut config, &key).is_some() || key == "split" {
                    return Err(to_py(Error::invalid(what, key.as_str(), allowed)));
                }
            }
            entries.push((key, v));
        }
    }
    // Sliding-law fields first: the RBF defaults are derived from its gain and boundary layer.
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
                .map_err(|_| PyTypeError::new_err(format!("{what}[{key:?}] must be a number")))?;
            *slot(&mut config, key).ok_or_else(|| {
                to_py(Error::invalid(what, key.as_str(), format!("one of split, {}", KEYS.join(", "))))
            })? = v;
        }
    }
    config.validate().map_err(to_py)?;
    Ok(config)
}

/// The configuration of controller `name` with the overrides in `overrides`; validated.
pub(crate) fn config_from(name: &str, overrides: Option<&Bound<'_, PyDict>>) -> PyResult<ControllerConfig> {
    let config = ControllerConfig::defaults(ControllerKind::parse(name).map_err(to_py)?);
    apply(config, overrides, "controller_params", Keys::All)
}

/// The env's gain-mode law: the `fosmc` sliding law with the sliding-law overrides in
/// `overrides` (the keys of `controller_params`; gain, RBF and FTC keys are refused); validated.
pub(crate) fn gain_law_from(overrides: Option<&Bound<'_, PyDict>>) -> PyResult<SlidingParams> {
    let config = ControllerConfig::defaults(ControllerKind::Fosmc);
    Ok(apply(config, overrides, "gain_law_params", Keys::Sliding)?.sliding)
}

/// A reference controller `name` for an env in gain mode: its sliding law is the env's
/// (`law`), only the gain, RBF and FTC keys may be overridden; validated.
pub(crate) fn gain_mode_config_from(
    name: &str,
    law: SlidingParams,
    overrides: Option<&Bound<'_, PyDict>>,
) -> PyResult<ControllerConfig> {
    let mut config = ControllerConfig::defaults(ControllerKind::parse(name).map_err(to_py)?);
    config.sliding = SlidingParams { gain: config.sliding.gain, ..law };
    apply(config, overrides, "params", Keys::NotSliding)
}

/// The default `controller_params` of controller `name`, as a dict: the `lqr_*` keys for the
/// LQR family (`lqr_preview_s` for `lqr_preview` only), the sliding-law keys and `lqr_*`
/// weights for `fosmc_lqr_damper`, the sliding-law, RBF and FTC keys (and `split`) for the others.
#[pyfunction]
pub(crate) fn controller_defaults<'py>(py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyDict>> {
    let mut config = config_from(name, None)?;
    let out = PyDict::new(py);
    let lqr = config.kind.is_lqr();
    let preview = config.kind == ControllerKind::LqrPreview;
    let lqg = matches!(config.kind, ControllerKind::Lqg | ControllerKind::LqgFtc);
    let fdi = config.kind == ControllerKind::LqgFtc;
    // The damper trackers: the sliding law's keys and the LQR's cost weights they track.
    let both = config.kind.tracks_lqr();
    let shown = |k: &str| {
        let family = if both { !(is_rbf(k) || k.starts_with("ftc_")) } else { is_lqr(k) == lqr };
        family
            && (preview || k != "lqr_preview_s")
            && (lqg || k != "lqg_sensor_noise")
            && (fdi || !k.starts_with("fdi_"))
    };
    for key in KEYS.into_iter().filter(|k| shown(k)) {
        if let Some(v) = slot(&mut config, key) {
            out.set_item(key, *v)?;
        }
    }
    if lqr {
        return Ok(out);
    }
    let split = match config.sliding.split {
        ForceSplit::Decoupled => "decoupled",
        ForceSplit::HeaveOnly => "heave_only",
    };
    out.set_item("split", split)?;
    Ok(out)
}

/// A design of the LQR family for `params` (overrides of `default_params()`) and
/// `controller_params` (overrides of `controller_defaults(controller)`) at `control_period` s.
///
/// `lqr_independent_road`: numpy arrays `ad` (10×10), `bd` (10×2), `qd`, `rd`, `nd`, `p`, `k`
/// (2×10) and the floats `omega0` (1/s), `control_period` (s).
///
/// `lqr`, `lqr_preview`, `lqr_fault_aware` (the road register, plant step `dt` s, actuator
/// `effectiveness`): `kx` (2×8), `kr` (M×2, one row per register entry ρᵢ = front road i − P
/// plant steps ago), `kb` (2×2), `pxx` (8×8), ints `delay_steps`, `preview_steps`,
/// `period_steps`, `register_len` (M), `iterations`, floats `delay_frac`, `road_decay`, and with
/// `dense` (M ≤ 3000) the dense lifted model over `z = [x; ρ]` on a road of `roughness` m³:
/// `a`, `b`, `g` (per unit road noise), `q`, `n`, `r`, `q_noise`, float `sigma` (m).
#[pyfunction]
#[pyo3(signature = (control_period, params=None, controller_params=None, *, controller="lqr", dt=1e-3, effectiveness=(1.0, 1.0), roughness=64e-6, dense=false))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn lqr_design<'py>(
    py: Python<'py>,
    control_period: f64,
    params: Option<&Bound<'py, PyDict>>,
    controller_params: Option<&Bound<'py, PyDict>>,
    controller: &str,
    dt: f64,
    effectiveness: (f64, f64),
    roughness: f64,
    dense: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let car = super::params::params_from(params)?;
    let config = config_from(controller, controller_params)?;
    if !config.kind.is_lqr() || matches!(config.kind, ControllerKind::Lqg | ControllerKind::LqgFtc) {
        return Err(to_py(Error::invalid(
            "controller",
            controller,
            "one of lqr, lqr_preview, lqr_fault_aware, lqr_independent_road",
        )));
    }
    let out = PyDict::new(py);
    if config.kind == ControllerKind::LqrIndependentRoad {
        let d = py
            .detach(|| crate::control::lqr::design_independent_road(&car, &config.lqr, control_period))
            .map_err(to_py)?;
        out.set_item("ad", to_array(py, &d.ad))?;
        out.set_item("bd", to_array(py, &d.bd))?;
        out.set_item("qd", to_array(py, &d.qd))?;
        out.set_item("rd", to_array(py, &d.rd))?;
        out.set_item("nd", to_array(py, &d.nd))?;
        out.set_item("p", to_array(py, &d.p))?;
        out.set_item("k", to_array(py, &d.k))?;
        out.set_item("omega0", d.omega0)?;
        out.set_item("control_period", d.control_period)?;
        return Ok(out);
    }
    crate::error::positive("dt", dt).map_err(to_py)?;
    crate::error::positive("control_period", control_period).map_err(to_py)?;
    let steps = (control_period / dt).round();
    if !(1.0..=1e6).contains(&steps) || (steps * dt - control_period).abs() > 1e-9 * control_period.max(1.0) {
        return Err(to_py(Error::range(
            "control_period",
            control_period,
            format!("a whole number (1 to 10⁶) of plant steps of dt = {dt} s"),
        )));
    }
    let mut spec = RegisterSpec::new(&car, &config.lqr, dt, steps as usize);
    spec.effectiveness = [effectiveness.0, effectiveness.1];
    let (d, lifted) = py
        .detach(|| {
            let d = road_register::design(&spec)?;
            let lifted = if dense { Some(road_register::lifted(&spec, roughness, 3008)?) } else { None };
            Ok::<_, Error>((d, lifted))
        })
        .map_err(to_py)?;
    out.set_item("kx", to_array(py, &d.kx))?;
    let kr = Array2::from_shape_fn((d.kr.len(), 2), |(i, j)| d.kr[i][j]);
    out.set_item("kr", kr.into_pyarray(py))?;
    out.set_item("kb", to_array(py, &d.kb))?;
    out.set_item("pxx", to_array(py, &d.pxx))?;
    out.set_item("iterations", d.iterations)?;
    out.set_item("delay_steps", spec.delay.0)?;
    out.set_item("delay_frac", spec.delay.1)?;
    out.set_item("preview_steps", spec.preview_steps)?;
    out.set_item("period_steps", spec.period_steps)?;
    out.set_item("register_len", spec.register_len())?;
    out.set_item("road_decay", spec.road_decay())?;
    if let Some(l) = lifted {
        let dense = |m: &nalgebra::DMatrix<f64>| Array2::from_shape_fn(m.shape(), |(i, j)| m[(i, j)]);
        for (name, m) in [("a", &l.a), ("b", &l.b), ("g", &l.g), ("q", &l.q), ("n", &l.n), ("r", &l.r)] {
            out.set_item(name, dense(m).into_pyarray(py))?;
        }
        out.set_item("q_noise", dense(&l.q_noise).into_pyarray(py))?;
        out.set_item("sigma", l.sigma)?;
    }
    Ok(out)
}
