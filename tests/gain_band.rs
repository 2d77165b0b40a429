//! Gain mode's action band from the Rust side: `EnvConfig::default()` and `with_gain_band` give
//! the same `k_max` the Python front resolves (`gain_band` at the config's own control period).
use halfcar::rl::env::{gain_band, EnvConfig, GAIN_LOOP_BOUND};

#[test]
fn default_k_max_is_the_band_at_the_default_period() {
    let cfg = EnvConfig::default();
    assert_eq!(cfg.control_period(), 0.01);
    let band = gain_band(&cfg.gain_law, 0.01).unwrap();
    assert_eq!(cfg.k_max, band);
    // The sampled loop gain (ε + K/Φ) T is exactly the bound at the band's edge.
    for axis in 0..2 {
        let g = (cfg.gain_law.epsilon + cfg.k_max[axis] / cfg.gain_law.boundary[axis]) * 0.01;
        assert!((g - GAIN_LOOP_BOUND).abs() < 1e-12, "axis {axis}: loop gain {g}");
    }
    cfg.validate().unwrap();
}

#[test]
fn with_gain_band_follows_the_control_period() {
    let at_2ms = EnvConfig { control_steps: 2, ..EnvConfig::default() }.with_gain_band().unwrap();
    assert_eq!(at_2ms.k_max, gain_band(&at_2ms.gain_law, 0.002).unwrap());
    assert!(at_2ms.k_max[0] > 5.0 * EnvConfig::default().k_max[0] - 1e-9);
    // No band where the reaching rate alone exceeds the bound: an error naming control_period.
    let slow = EnvConfig { control_steps: 1000, ..EnvConfig::default() };
    let err = slow.with_gain_band().unwrap_err().to_string();
    assert!(err.contains("control_period"), "{err}");
}
