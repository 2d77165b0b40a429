//! `Fault`: the actuator faults of one car, for Python.
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::to_py;
use crate::model::fault::{ActuatorFault, Fault as CoreFault, FaultKind};

/// Actuator faults of both actuators (front, rear), each with an onset time (s).
/// Build with `Fault.gain`, `Fault.bias`, `Fault.stuck`, `Fault.dead`, `Fault.intermittent`,
/// `Fault.drift`, `Fault.none`; mix axles with `Fault.split(front=..., rear=...)`.
#[pyclass(frozen, eq, module = "halfcar_gym._core")]
#[derive(Clone, PartialEq)]
pub(crate) struct Fault {
    pub(crate) fault: CoreFault,
}

fn build(front: Option<FaultKind>, rear: Option<FaultKind>, onset: f64) -> PyResult<Fault> {
    let side = |kind: Option<FaultKind>| match kind {
        Some(kind) => ActuatorFault { kind, onset_s: onset },
        None => ActuatorFault::default(),
    };
    let fault = CoreFault { front: side(front), rear: side(rear) };
    fault.validate().map_err(to_py)?;
    Ok(Fault { fault })
}

fn describe<'py>(py: Python<'py>, a: &ActuatorFault) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let kind = match a.kind {
        FaultKind::None => "none",
        FaultKind::Gain { effectiveness } => {
            d.set_item("effectiveness", effectiveness)?;
            "gain"
        }
        FaultKind::Bias { force_n } => {
            d.set_item("bias_n", force_n)?;
            "bias"
        }
        FaultKind::Stuck => "stuck",
        FaultKind::Dead => "dead",
        FaultKind::Intermittent { period_s, duty, effectiveness } => {
            d.set_item("period", period_s)?;
            d.set_item("duty", duty)?;
            d.set_item("effectiveness", effectiveness)?;
            "intermittent"
        }
        FaultKind::Drift { rate_per_s, floor } => {
            d.set_item("rate_per_s", rate_per_s)?;
            d.set_item("floor", floor)?;
            "drift"
        }
    };
    d.set_item("kind", kind)?;
    d.set_item("onset", a.onset_s)?;
    Ok(d)
}

/// One actuator's fault as plain numbers for pickling: `(kind code, onset, parameters)`.
type Encoded = (u8, f64, [f64; 3]);

fn encode(a: &ActuatorFault) -> Encoded {
    let (code, v) = match a.kind {
        FaultKind::None => (0, [0.0; 3]),
        FaultKind::Gain { effectiveness } => (1, [effectiveness, 0.0, 0.0]),
        FaultKind::Bias { force_n } => (2, [force_n, 0.0, 0.0]),
        FaultKind::Stuck => (3, [0.0; 3]),
        FaultKind::Dead => (4, [0.0; 3]),
        FaultKind::Intermittent { period_s, duty, effectiveness } => (5, [period_s, duty, effectiveness]),
        FaultKind::Drift { rate_per_s, floor } => (6, [rate_per_s, floor, 0.0]),
    };
    (code, a.onset_s, v)
}

fn decode((code, onset_s, v): Encoded) -> PyResult<ActuatorFault> {
    let kind = match code {
        0 => FaultKind::None,
        1 => FaultKind::Gain { effectiveness: v[0] },
        2 => FaultKind::Bias { force_n: v[0] },
        3 => FaultKind::Stuck,
        4 => FaultKind::Dead,
        5 => FaultKind::Intermittent { period_s: v[0], duty: v[1], effectiveness: v[2] },
        6 => FaultKind::Drift { rate_per_s: v[0], floor: v[1] },
        other => {
            return Err(to_py(crate::error::Error::range("kind code", other as f64, "an integer in [0, 6]")))
        }
    };
    Ok(ActuatorFault { kind, onset_s })
}

#[pymethods]
impl Fault {
    /// Pickle support: `(Fault._restore, (front, rear))` as plain numbers.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, (Encoded, Encoded))> {
        let state = (encode(&self.fault.front), encode(&self.fault.rear));
        Ok((py.get_type::<Fault>().getattr("_restore")?, state))
    }

    /// Rebuild a fault from `__reduce__`'s state (validated again).
    #[staticmethod]
    fn _restore(front: Encoded, rear: Encoded) -> PyResult<Fault> {
        let fault = CoreFault { front: decode(front)?, rear: decode(rear)? };
        fault.validate().map_err(to_py)?;
        Ok(Fault { fault })
    }

    /// Healthy actuators.
    #[staticmethod]
    fn none() -> Fault {
        Fault { fault: CoreFault::default() }
    }

    /// Partial loss of effectiveness `uf = δ u` (paper eq. 14): `front`, `rear` are δ in [0, 1].
    #[staticmethod]
    #[pyo3(signature = (front=1.0, rear=1.0, onset=0.0))]
    fn gain(front: f64, rear: f64, onset: f64) -> PyResult<Fault> {
        build(
            Some(FaultKind::Gain { effectiveness: front }),
            Some(FaultKind::Gain { effectiveness: rear }),
            onset,
        )
    }

    /// Constant extra force (N) on each actuator.
    #[staticmethod]
    #[pyo3(signature = (front=0.0, rear=0.0, onset=0.0))]
    fn bias(front: f64, rear: f64, onset: f64) -> PyResult<Fault> {
        build(Some(FaultKind::Bias { force_n: front }), Some(FaultKind::Bias { force_n: rear }), onset)
    }

    /// Seized actuators: the force freezes at its value at the onset.
    #[staticmethod]
    #[pyo3(signature = (front=true, rear=true, onset=0.0))]
    fn stuck(front: bool, rear: bool, onset: f64) -> PyResult<Fault> {
        build(front.then_some(FaultKind::Stuck), rear.then_some(FaultKind::Stuck), onset)
    }

    /// Dead actuators (δ = 0).
    #[staticmethod]
    #[pyo3(signature = (front=true, rear=true, onset=0.0))]
    fn dead(front: bool, rear: bool, onset: f64) -> PyResult<Fault> {
        build(front.then_some(FaultKind::Dead), rear.then_some(FaultKind::Dead), onset)
    }

    /// On/off fault: for the first `duty` of every `period` s after onset the actuator has
    /// `effectiveness` (default 0, dead), healthy for the rest.
    #[staticmethod]
    #[pyo3(signature = (front=true, rear=true, period=1.0, duty=0.5, effectiveness=0.0, onset=0.0))]
    fn intermittent(
        front: bool,
        rear: bool,
        period: f64,
        duty: f64,
        effectiveness: f64,
        onset: f64,
    ) -> PyResult<Fault> {
        let kind = FaultKind::Intermittent { period_s: period, duty, effectiveness };
        build(front.then_some(kind), rear.then_some(kind), onset)
    }

    /// Slowly drifting gain: the effectiveness falls linearly from 1 at `onset` by `rate_per_s`
    /// per second, `δ(t) = max(floor, 1 − rate_per_s (t − onset))`, then stays at `floor`.
    #[staticmethod]
    #[pyo3(signature = (front=true, rear=true, rate_per_s=0.05, floor=0.5, onset=0.0))]
    fn drift(front: bool, rear: bool, rate_per_s: f64, floor: f64, onset: f64) -> PyResult<Fault> {
        let kind = FaultKind::Drift { rate_per_s, floor };
        build(front.then_some(kind), rear.then_some(kind), onset)
    }

    /// The front fault of `front` with the rear fault of `rear`.
    #[staticmethod]
    fn split(front: &Fault, rear: &Fault) -> Fault {
        Fault { fault: CoreFault { front: front.fault.front, rear: rear.fault.rear } }
    }

    /// The front actuator's fault as a dict (`kind`, `onset` and the kind's fields).
    #[getter]
    fn front<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        describe(py, &self.fault.front)
    }

    /// The rear actuator's fault as a dict.
    #[getter]
    fn rear<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        describe(py, &self.fault.rear)
    }

    /// `(front, rear)` effectiveness at time `t` (s): 1 healthy, δ under gain loss, 0 dead or stuck.
    fn effectiveness(&self, t: f64) -> (f64, f64) {
        (self.fault.front.effectiveness(t), self.fault.rear.effectiveness(t))
    }

    fn __repr__(&self) -> String {
        format!("Fault(front={:?}, rear={:?})", self.fault.front, self.fault.rear)
    }
}
