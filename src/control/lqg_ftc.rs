//! `lqg_ftc`: the fault-tolerant optimum for what the sensors see. [`super::lqg::Lqg`]'s Kalman
//! filter and the register optimum, with the reference fault detector
//! ([`crate::diagnosis::FaultDetector`]) beside them. Until the detector raises an alarm it is
//! `lqg` exactly (bit for bit). From an alarm on, for each alarmed actuator it
//! * feeds the filter the force the detector estimates it delivers, `δ̂ h + b̂` (`h` the healthy
//!   actuator's force for the commands issued), instead of the command;
//! * designs the register optimum for the estimated effectiveness `δ̂` (rounded to
//!   [`EFFECTIVENESS_STEP`], with hysteresis so that an estimate on a boundary does not flip
//!   designs) and the estimated offset `b̂` as a known force ([`RegisterDesign::command`]'s
//!   feed-forward): a dead or stuck actuator (`δ̂ ≈ 0`) is no longer commanded, a stuck one's
//!   force and a bias are compensated by the other actuator and the gains;
//! * keeps **probing** an actuator it designs for as delivering nothing (`δ̂` below
//!   [`NO_RESPONSE`]): it commands [`PROBE_FRACTION`] of what the design for a healthy actuator
//!   there would command. A dead or stuck actuator delivers nothing of it (the probe costs only
//!   its effort); an intermittent one that comes back delivers a useful force at once, and the
//!   detector sees it recover (a design that commanded 0 N would never learn it had).
//!
//! Not privileged: it reads the sensor observation, its own commands and the car's nominal
//! parameters (as `lqg`), nothing of the faults.
use std::sync::Arc;

use super::family::{Controller, ControllerSnapshot};
use super::lqg::{Lqg, LqgSnapshot};
use super::lqr::{shared_register_design, LqrParams, RegisterDesign, RegisterSpec, EFFECTIVENESS_STEP};
use crate::diagnosis::{ActuatorDiagnosis, DetectorSnapshot, DiagnosisParams, FaultDetector, NO_RESPONSE};
use crate::error::Result;
use crate::model::car::Car;
use serde::{Deserialize, Serialize};

/// Share of the healthy design's command that probes a non-responsive actuator.
pub const PROBE_FRACTION: f64 = 1.0;

/// A register design and the spec it was made for.
type CachedDesign = Option<(RegisterSpec, Option<Arc<RegisterDesign>>)>;

/// The cached design for `spec` (made, or taken from the shared cache, when the spec changes).
fn design_for(cache: &mut CachedDesign, spec: RegisterSpec) -> Option<Arc<RegisterDesign>> {
    if cache.as_ref().is_none_or(|(s, _)| *s != spec) {
        let made = shared_register_design(&spec);
        *cache = Some((spec, made));
    }
    cache.as_ref().and_then(|(_, d)| d.clone())
}

/// What a snapshot stores of an [`LqgFtc`]: the filter's, the detector's and the design's
/// memory.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LqgFtcSnapshot {
    lqg: LqgSnapshot,
    detector: DetectorSnapshot,
    /// Effectiveness `[front, rear]` of the design in use.
    designed: [f64; 2],
}

/// The `lqg_ftc` controller (see the module docs).
#[derive(Debug, Clone)]
pub struct LqgFtc {
    lqg: Lqg,
    detector: FaultDetector,
    params: LqrParams,
    period: f64,
    /// Effectiveness of the design in use, per actuator (1 until an alarm).
    designed: [f64; 2],
    /// The register design in use, and the probe's (healthy where the design has nothing).
    design: CachedDesign,
    probe: CachedDesign,
    /// Whether the filter takes the commands the car was given (another law applies them, e.g.
    /// a damper tracker) rather than this controller's own.
    applied: bool,
}

impl LqgFtc {
    /// A controller called every `period` s with cost weights and sensor noise `params` and a
    /// detector tuned by `fdi`.
    pub fn new(params: LqrParams, fdi: DiagnosisParams, period: f64) -> Result<Self> {
        Ok(LqgFtc {
            lqg: Lqg::new(params, period)?,
            detector: FaultDetector::new(fdi)?,
            params,
            period,
            designed: [1.0; 2],
            design: None,
            probe: None,
            applied: false,
        })
    }

    /// The same controller with its filter driven by the commands the car was given (for a law
    /// that tracks this controller's force and applies its own).
    pub fn filtering_applied_commands(mut self) -> Self {
        self.applied = true;
        self
    }

    /// The effectiveness to design for: the estimate on the grid, kept while the estimate stays
    /// within 0.75 grid steps of the design's.
    fn effectiveness_to_design(&mut self, d: &[ActuatorDiagnosis; 2]) -> [f64; 2] {
        for i in 0..2 {
            if !d[i].alarm {
                continue;
            }
            let estimate = d[i].effectiveness.clamp(0.0, 1.0);
            if (estimate - self.designed[i]).abs() > 0.75 * EFFECTIVENESS_STEP {
                self.designed[i] = (estimate / EFFECTIVENESS_STEP).round() * EFFECTIVENESS_STEP;
            }
        }
        self.designed
    }
}

impl Controller for LqgFtc {
    fn reset(&mut self) {
        self.lqg.reset();
        self.detector.reset();
        self.designed = [1.0; 2];
    }

    fn diagnosis(&self) -> Option<[ActuatorDiagnosis; 2]> {
        Some(self.detector.diagnosis())
    }

    fn snapshot(&self) -> ControllerSnapshot<'_> {
        let ControllerSnapshot::Lqg(lqg) = self.lqg.snapshot() else { unreachable!("lqg snapshots as Lqg") };
        ControllerSnapshot::LqgFtc(Box::new(LqgFtcSnapshot {
            lqg,
            detector: self.detector.snapshot(),
            designed: self.designed,
        }))
    }

    fn restore(&mut self, s: ControllerSnapshot<'_>) -> Result<()> {
        let ControllerSnapshot::LqgFtc(s) = s else { return Err(s.mismatch()) };
        let s = *s;
        if !s.designed.iter().all(|d| (0.0..=1.0).contains(d)) {
            return Err(crate::snapshot::corrupt("an lqg_ftc design effectiveness outside [0, 1]"));
        }
        self.lqg.restore(ControllerSnapshot::Lqg(s.lqg))?;
        self.detector.restore(s.detector)?;
        self.designed = s.designed;
        Ok(())
    }

    fn command(&mut self, car: &Car) -> [f64; 2] {
        let steps = ((self.period / car.dt()).round() as usize).max(1);
        if self.applied {
            self.lqg.set_last(car, car.last().command);
        }
        let (mean, end) = self.detector.update(car, steps);
        let diagnosis = self.detector.diagnosis();
        if !diagnosis.iter().any(|d| d.alarm) {
            return self.lqg.command(car);
        }
        let limit = car.params().force_limit;
        let delivered = |h: [f64; 2]| -> [f64; 2] {
            std::array::from_fn(|i| {
                let d = &diagnosis[i];
                if d.alarm {
                    (d.effectiveness * h[i] + d.offset_n).clamp(-limit, limit)
                } else {
                    h[i]
                }
            })
        };
        if self.lqg.filter(car, Some((delivered(mean), delivered(end)))).is_none() {
            return [0.0; 2];
        }
        let effectiveness = self.effectiveness_to_design(&diagnosis);
        let mut spec = RegisterSpec::for_car(car, &LqrParams { preview_s: 0.0, ..self.params }, self.period);
        spec.effectiveness = effectiveness;
        let silent: [bool; 2] = std::array::from_fn(|i| diagnosis[i].alarm && effectiveness[i] < NO_RESPONSE);
        let probe_spec = silent.iter().any(|&s| s).then(|| {
            let mut probe = spec.clone();
            probe.effectiveness = std::array::from_fn(|i| if silent[i] { 1.0 } else { effectiveness[i] });
            probe
        });
        let Some(design) = design_for(&mut self.design, spec) else { return [0.0; 2] };
        let offsets = std::array::from_fn(|i| if diagnosis[i].alarm { diagnosis[i].offset_n } else { 0.0 });
        let probe = probe_spec.and_then(|spec| design_for(&mut self.probe, spec));
        let u = {
            let (x, rho) = self.lqg.estimate();
            let mut u = design.command(x, &rho, offsets);
            if let Some(probe) = probe {
                let healthy = probe.command(x, &rho, offsets);
                for i in 0..2 {
                    if silent[i] {
                        u[i] = PROBE_FRACTION * healthy[i];
                    }
                }
            }
            u
        };
        self.lqg.hold(car, u)
    }
}
