//! Comparing environment configurations: the fingerprint of one, and the fields by which a
//! snapshot's configuration differs from an environment's, as the user spells them.
use serde::Serialize;

use crate::metrics::cost::{RewardWeights, REWARD_WEIGHT_NAMES};
use crate::model::params::NUMERIC_FIELDS;
use crate::model::road::RoadSpec;
use crate::rl::env::EnvConfig;
use crate::snapshot::{checksum, encode};

/// The snapshot bytes of `v` (empty if it could not be serialised, which no configuration type
/// does: they hold numbers, strings, options and sequences of known length).
fn bytes_of<T: Serialize>(v: &T) -> Vec<u8> {
    encode(v).unwrap_or_default()
}

/// A fingerprint of an environment configuration: the CRC-32 of its snapshot bytes (equal
/// configurations, bit for bit, have equal fingerprints).
pub fn config_fingerprint(cfg: &EnvConfig) -> u32 {
    checksum(&bytes_of(cfg))
}

/// What differs between two environment configurations, one line per field as the user spells
/// it (`"reward_weights['effort']: 0.01 here, 0.5 in the snapshot"`); empty when they are equal
/// bit for bit. `a` is "here", `b` "in the snapshot".
pub fn config_differences(a: &EnvConfig, b: &EnvConfig) -> Vec<String> {
    let mut out = Vec::new();
    let mut field = |name: &str, x: String, y: String, same: bool| {
        if !same {
            out.push(format!("{name}: {x} here, {y} in the snapshot"));
        }
    };
    macro_rules! cmp {
        ($name:expr, $x:expr, $y:expr) => {
            field($name, format!("{:?}", $x), format!("{:?}", $y), bytes_of(&$x) == bytes_of(&$y))
        };
    }
    for name in NUMERIC_FIELDS {
        let (x, y) = (a.params.get(name).unwrap_or(f64::NAN), b.params.get(name).unwrap_or(f64::NAN));
        field(&format!("params['{name}']"), format!("{x}"), format!("{y}"), x.to_bits() == y.to_bits());
    }
    cmp!("params['damper_law']", a.params.damper_law, b.params.damper_law);
    let road = |r: &RoadSpec| match r {
        RoadSpec::Profile { front, dt, speed_mps, .. } => {
            format!("RoadProfile(samples={}, dt={dt}, speed_mps={speed_mps})", front.len())
        }
        other => format!("{other:?}"),
    };
    field("road", road(&a.road), road(&b.road), bytes_of(&a.road) == bytes_of(&b.road));
    cmp!("faults", a.fault, b.fault);
    cmp!("dt", a.dt, b.dt);
    field(
        "control_period",
        format!("{} s", a.control_period()),
        format!("{} s", b.control_period()),
        a.control_steps == b.control_steps,
    );
    cmp!("max_episode_steps", a.max_episode_steps, b.max_episode_steps);
    cmp!("action_mode", a.action_mode, b.action_mode);
    let weights =
        |r: &RewardWeights| [r.body_acc, r.pitch_acc, r.deflection, r.tire_load, r.effort, r.termination];
    for ((name, x), y) in REWARD_WEIGHT_NAMES.iter().zip(weights(&a.reward)).zip(weights(&b.reward)) {
        field(
            &format!("reward_weights['{name}']"),
            format!("{x}"),
            format!("{y}"),
            x.to_bits() == y.to_bits(),
        );
    }
    field("preview", a.preview.to_string(), b.preview.to_string(), a.preview == b.preview);
    cmp!("preview_spacing", a.preview_spacing_m, b.preview_spacing_m);
    cmp!("observe_fault", a.observe_fault, b.observe_fault);
    cmp!("observe (state)", a.observe_state, b.observe_state);
    cmp!("observe_force", a.observe_force, b.observe_force);
    cmp!("terminate_on_travel", a.terminate_on_travel, b.terminate_on_travel);
    cmp!("k_max", a.k_max, b.k_max);
    cmp!("gain_schedule", a.gain_schedule, b.gain_schedule);
    cmp!("damper_cancel_max", a.damper_cancel_max, b.damper_cancel_max);
    cmp!("gain_law_params", a.gain_law, b.gain_law);
    cmp!("residual_on", a.residual_on.map(|c| c.kind), b.residual_on.map(|c| c.kind));
    if a.residual_on.map(|c| c.kind) == b.residual_on.map(|c| c.kind) {
        cmp!("residual_on (controller parameters)", a.residual_on, b.residual_on);
    }
    cmp!("residual_scale", a.residual_scale, b.residual_scale);
    cmp!("action_scale", a.action_scale, b.action_scale);
    field(
        "road_history",
        a.road_history.to_string(),
        b.road_history.to_string(),
        a.road_history == b.road_history,
    );
    field("history", a.history.to_string(), b.history.to_string(), a.history == b.history);
    if out.is_empty() && bytes_of(a) != bytes_of(b) {
        out.push("the configuration (some setting)".to_string());
    }
    out
}
