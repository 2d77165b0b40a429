//! Reference controllers of the family ([`crate::control`]) driving the cars of a
//! [`crate::rl::batch::Batch`] the way a learned agent does: one controller per car, reading the
//! car's privileged state, answering with the env action for the coming control period.
//!
//! * Force mode: `a = u / (action_scale · force_limit)` (the car's own limit), clipped to [-1, 1] (the env's saturation), `u` the
//!   controller's commanded forces (N). Any member of the family. `lqr` is designed on the env's
//!   own reward: its cost weights are the env's reward weights, whatever `config.lqr` says.
//! * Gain mode: `a = 2 K / k_max − 1`, clipped to [-1, 1], `K` the switching gains the controller
//!   used for its command; the env's own sliding law then turns them into forces. The controller's
//!   law must be the env's ([`crate::rl::env::EnvConfig::gain_law`]), so only `smc` (if the env law
//!   has α = 0), `fosmc` (constant gains) and `rbf_fosmc` (the RBF gain scheduler) qualify.
//!   With [`GainSchedule::GainsDamper`] the damper-weight actions are `2 c / damper_cancel_max −
//!   1`: `c` the env law's own `damper_cancel` for the paper's controllers (the RBF update law
//!   adapts a reaching gain from `S·Ṡ`; the damper weight is no reaching gain, so that law has
//!   nothing to say about it), the weights that track `lqr` for `fosmc_lqr_damper` (which only
//!   such an env takes).
//!
//!   A scheduler whose gains need only the law's sliding variables (`smc`, `fosmc`, `rbf_fosmc`)
//!   reads them from the env's law ([`EnvCar::law_sliding`]) instead of running a copy of it:
//!   the same numbers when it drives its car from the episode's start, and the variables of the
//!   law its gains act on when it joins an episode later or skips periods.
//!
//! A controller is reset whenever its car starts a new episode (explicit reset or autoreset,
//! seen through [`EnvCar::episode`]). Asking twice in the same control period returns the same
//! action without advancing the controller; a car whose episode ended (the next step resets it
//! and ignores its action) gets zeros.
use crate::control::{Controller, ControllerConfig, ControllerSnapshot};
use crate::error::Result;
use crate::rl::env::{gain_actions, ActionMode, EnvCar, EnvConfig, MAX_ACTION_DIM};
use serde::{Deserialize, Serialize};

/// Where one car's controller is in its car's episode.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub(crate) struct Slot {
    /// Whether the controller has commanded at least once since it was built.
    started: bool,
    /// `(episode, steps)` of the car at the last command.
    at: (u64, u32),
    /// The action of the last command (zeros past the env's action dimension).
    action: [f32; MAX_ACTION_DIM],
}

/// Values per car of [`ReferencePolicy::diagnosis`].
pub const DIAGNOSIS_DIM: usize = 8;

/// What a snapshot stores of a [`ReferencePolicy`]: its configuration, and per car its
/// controller's memory and slot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PolicySnapshot<'a> {
    config: ControllerConfig,
    mode: ActionMode,
    cars: Vec<(ControllerSnapshot<'a>, Slot)>,
}

/// One reference controller per car of a batch; see the module docs.
pub struct ReferencePolicy {
    config: ControllerConfig,
    mode: ActionMode,
    controllers: Vec<Box<dyn Controller>>,
    slots: Vec<Slot>,
}

impl std::fmt::Debug for ReferencePolicy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ReferencePolicy")
            .field("config", &self.config)
            .field("mode", &self.mode)
            .field("cars", &self.controllers.len())
            .finish()
    }
}

impl ReferencePolicy {
    /// `cars` controllers of `config` for an environment `env` (called every control period).
    /// In gain mode `config` must schedule the env's law ([`EnvConfig::check_gain_scheduler`]).
    /// An `lqr` config takes the env's reward weights as its cost
    /// weights (the env's weights win over `config.lqr`'s).
    pub fn new(config: &ControllerConfig, env: &EnvConfig, cars: usize) -> Result<Self> {
        let config = env.on_env_reward(*config);
        config.validate()?;
        if env.action_mode == ActionMode::Gain {
            env.check_gain_scheduler("controller", &config)?;
        }
        let period = env.control_period();
        let first = config.build(period)?;
        // Memories sized by the tuning (e.g. `memory_s` of the fractional operators), times the
        // cars, checked before building the others.
        let probe = crate::snapshot::encode(&first.snapshot())?.len();
        let each = (3 * probe + std::mem::size_of::<Slot>() + 64) as f64;
        crate::memory::check_budget(
            "controller memory (memory_s)",
            config.sliding.memory_s,
            each * cars as f64,
            "use a shorter memory_s or fewer cars",
        )?;
        let mut controllers = crate::memory::try_with_capacity("reference policy cars", cars)?;
        controllers.push(first);
        // The cars' controllers share the first one's weights.
        for _ in 1..cars {
            let c = match controllers[0].sibling() {
                Some(c) => c,
                None => config.build(period)?,
            };
            controllers.push(c);
        }
        Ok(ReferencePolicy { config, mode: env.action_mode, controllers, slots: vec![Slot::default(); cars] })
    }

    /// The controllers' configuration.
    pub fn config(&self) -> &ControllerConfig {
        &self.config
    }

    /// The action mode the actions are expressed in.
    pub fn mode(&self) -> ActionMode {
        self.mode
    }

    /// Number of cars.
    pub fn len(&self) -> usize {
        self.controllers.len()
    }

    /// Whether there are no cars.
    pub fn is_empty(&self) -> bool {
        self.controllers.is_empty()
    }

    /// The policy (configuration, and per car its controller's memory and slot) for a snapshot.
    pub fn snapshot(&self) -> PolicySnapshot<'_> {
        PolicySnapshot {
            config: self.config,
            mode: self.mode,
            cars: self.controllers.iter().map(|c| c.snapshot()).zip(self.slots.iter().copied()).collect(),
        }
    }

    /// The policy of a [`ReferencePolicy::snapshot`] for an environment of control period
    /// `period` (s): its controllers rebuilt from its configuration (validated), their memories
    /// restored.
    pub fn restore(period: f64, s: PolicySnapshot<'_>) -> Result<Self> {
        let mut controllers: Vec<Box<dyn Controller>> =
            crate::memory::try_with_capacity("reference policy cars", s.cars.len())?;
        let mut slots = crate::memory::try_with_capacity("reference policy cars", s.cars.len())?;
        for (state, slot) in s.cars {
            // Built fresh (the first) or as a sibling of the first (sharing its weights).
            let mut c = match controllers.first().and_then(|c| c.sibling()) {
                Some(c) => c,
                None => s.config.build(period).map_err(crate::snapshot::corrupt)?,
            };
            c.restore(state)?;
            controllers.push(c);
            slots.push(slot);
        }
        Ok(ReferencePolicy { config: s.config, mode: s.mode, controllers, slots })
    }

    /// Values per car of the diagnosis behind each controller's last command, into `out`
    /// (N × [`DIAGNOSIS_DIM`]: alarm front, rear (0 or 1), kind codes front, rear, estimated
    /// effectiveness front, rear, estimated force offsets front, rear in N); `false`, with
    /// nothing written, for controllers that do not diagnose faults.
    pub fn diagnosis(&self, out: &mut [f64]) -> Result<bool> {
        crate::snapshot::check_len("diagnosis buffer", out.len(), DIAGNOSIS_DIM * self.controllers.len())?;
        for (c, row) in self.controllers.iter().zip(out.chunks_exact_mut(DIAGNOSIS_DIM)) {
            let Some(d) = c.diagnosis() else { return Ok(false) };
            for i in 0..2 {
                row[i] = f64::from(u8::from(d[i].alarm));
                row[2 + i] = f64::from(d[i].kind);
                row[4 + i] = d[i].effectiveness;
                row[6 + i] = d[i].offset_n;
            }
        }
        Ok(true)
    }

    /// The controllers and their slots, for the batch to hand out per car.
    pub(crate) fn parts(&mut self) -> (&mut [Box<dyn Controller>], &mut [Slot]) {
        (&mut self.controllers, &mut self.slots)
    }
}

/// The action of `car`'s controller `ctrl` for the coming control period, into `out` (the env's
/// action dimension).
#[inline]
pub(crate) fn act(car: &EnvCar, ctrl: &mut dyn Controller, slot: &mut Slot, out: &mut [f32]) {
    if car.needs_reset() {
        out.fill(0.0);
        return;
    }
    let at = (car.episode(), car.steps());
    if slot.started && slot.at == at {
        out.copy_from_slice(&slot.action[..out.len()]);
        return;
    }
    if !slot.started || slot.at.0 != at.0 {
        ctrl.reset();
    }
    let cfg = car.config();
    let action = match cfg.action_mode {
        // The car's own (possibly randomised) limit, as the env scales actions by it.
        ActionMode::Force => {
            let unit = car.config().action_scale * car.car().params().force_limit;
            let f = ctrl.command(car.car()).map(|u| to_action(u / unit));
            [f[0], f[1], 0.0, 0.0]
        }
        // The env's law is the one the gains drive (its sliding variables, read there).
        ActionMode::Gain => gain_actions(ctrl, car.car(), car.law_sliding(), cfg).map(to_action),
    };
    *slot = Slot { started: true, at, action };
    out.copy_from_slice(&action[..out.len()]);
}

#[inline]
fn to_action(v: f64) -> f32 {
    if v.is_finite() {
        v.clamp(-1.0, 1.0) as f32
    } else {
        0.0
    }
}
