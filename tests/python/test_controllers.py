"""The reference controller family through simulate(): sliding condition, fault tolerance, contracts."""

import numpy as np
import pytest

import halfcar_gym as hg

NAMED = ["smc", "fosmc", "rbf_fosmc", "rbf_fosmc_ftc"]
X0 = [0.05, 0.02, 0, 0, 0, 0, 0, 0]  # body lifted 5 cm and pitched 0.02 rad: a reaching transient


def sliding_condition(result, phi=(0.05, 0.05), after=0.005):
    """Fraction of control periods with |S| > Φ (after the first `after` s) where S·Ṡ < 0."""
    c = result.series["control"]
    t, s, s_dot = c[:, 0], c[:, 1:3], c[:, 3:5]
    outside = (np.abs(s) > np.asarray(phi)) & (t[:, None] > after)
    assert outside.sum() > 0, "the test must start outside the boundary layer"
    return ((s * s_dot < 0) & outside).sum() / outside.sum()


@pytest.mark.parametrize("name", NAMED)
@pytest.mark.parametrize("damper_cancel", [0.0, 1.0])
def test_reaching_phase_satisfies_the_sliding_condition(name, damper_cancel):
    """Lyapunov (eqs. 42-43): V = S²/2 decreases, S·Ṡ < 0, whenever |S| > Φ."""
    r = hg.simulate(name, duration=2.0, road=hg.Road.flat(), initial_state=X0,
                    controller_params={"damper_cancel": damper_cancel})  # fmt: skip
    assert sliding_condition(r) == 1.0
    s = r.series["control"][:, 1:3]
    assert np.all(np.abs(s[-200:]) < 0.05)  # inside the boundary layer for good


@pytest.mark.parametrize("name", NAMED)
def test_full_equivalent_control_keeps_sliding_on_a_rough_road(name):
    """With the paper's full equivalent control the model is exact: the condition holds on class B too."""
    r = hg.simulate(name, duration=3.0, initial_state=X0, controller_params={"damper_cancel": 1.0})
    assert sliding_condition(r) == 1.0


def test_ftc_recovers_the_healthy_figures_under_half_effectiveness():
    """FRFTC (rbf_fosmc_ftc) under δ = 0.5 gives what FRSMC gives healthy, and beats SMC under fault."""
    fault = hg.Fault.gain(0.5, 0.5)
    for seed in range(3):
        healthy = hg.simulate("rbf_fosmc", duration=8.0, seed=seed, record=False).metrics
        ftc = hg.simulate("rbf_fosmc_ftc", duration=8.0, seed=seed, fault=fault, record=False).metrics
        smc = hg.simulate("smc", duration=8.0, seed=seed, fault=fault, record=False).metrics
        for key in hg.INDICATORS:
            assert ftc[key] == pytest.approx(healthy[key], rel=0.02), key
        assert ftc["body_acc"] < smc["body_acc"]


def test_active_control_beats_passive_on_body_acceleration():
    for name in NAMED:
        for seed in range(2):
            active = hg.simulate(name, duration=8.0, seed=seed, record=False).metrics
            passive = hg.simulate("passive", duration=8.0, seed=seed, record=False).metrics
            assert active["body_acc"] < passive["body_acc"], (name, seed)


def test_forces_respect_the_actuator_limit():
    r = hg.simulate("smc", duration=2.0, road=hg.Road.iso8608("E"), params={"force_limit": 500.0},
                    controller_params={"damper_cancel": 1.0})  # fmt: skip
    assert np.abs(r.series["force_front"]).max() <= 500.0
    assert np.abs(r.series["force_front"]).max() == pytest.approx(500.0)


def test_heave_only_split_commands_no_pitch_moment(params):
    r = hg.simulate("smc", duration=1.0, controller_params={"split": "heave_only"})
    f, rr = r.series["command_front"], r.series["command_rear"]
    np.testing.assert_allclose(-params["a"] * f + params["b"] * rr, 0.0, atol=1e-9)


def test_rbf_gain_stays_in_its_bounds():
    r = hg.simulate("rbf_fosmc", duration=3.0, road=hg.Road.iso8608("D"), initial_state=X0,
                    controller_params={"k_min": 0.2, "k_max": 2.0, "rbf_eta": 1.0})  # fmt: skip
    k = r.series["control"][:, 5:7]
    assert k.min() >= 0.2 and k.max() <= 2.0
    assert k.max() > 0.5  # it did adapt away from K0 = 0.5


def test_defaults_and_names():
    assert hg.CONTROLLER_NAMES == [
        "passive",
        "smc",
        "fosmc",
        "rbf_fosmc",
        "rbf_fosmc_ftc",
        "lqr",
        "lqr_preview",
        "lqr_fault_aware",
        "lqr_independent_road",
        "lqg",
        "fosmc_lqr_damper",
        "fosmc_lqr_fault_aware_damper",
        "lqg_ftc",
        "fosmc_lqg_ftc_damper",
    ]
    d = hg.controller_defaults("fosmc")
    assert 0 < d["alpha"] < 1 and d["split"] == "decoupled"
    assert hg.controller_defaults("smc")["alpha"] == 0.0


@pytest.mark.parametrize(
    ("name", "params", "field"),
    [
        ("smc", {"alpha": 0.5}, "alpha"),
        ("fosmc", {"alpha": 1.5}, "alpha"),
        ("fosmc", {"lambda": -1.0}, "lambda"),
        ("fosmc", {"boundary_heave": 0.0}, "boundary_heave"),
        ("fosmc", {"split": "sideways"}, "split"),
        ("fosmc", {"gain": 1.0}, "gain"),
        ("rbf_fosmc", {"k_max": -1.0}, "k_max"),
        ("lqg_ftc", {"fdi_force_noise_n": 0.0}, "fdi_force_noise_n"),
        ("lqg_ftc", {"fdi_cusum_threshold": -1.0}, "fdi_cusum_threshold"),
        ("rbf_fosmc", {"rbf_momentum": 1.0}, "rbf_momentum"),
        ("rbf_fosmc_ftc", {"ftc_min_effectiveness": 0.0}, "ftc_min_effectiveness"),
        ("fosmc", {"damper_cancel": 2.0}, "damper_cancel"),
        ("fosmc_lqr_damper", {"split": "heave_only"}, "split"),
        ("fosmc_lqr_damper", {"lqr_weight_effort": -1.0}, "lqr_weight_effort"),
        ("fosmc_lqr_fault_aware_damper", {"split": "heave_only"}, "split"),
    ],
)
def test_bad_controller_params(name, params, field):
    with pytest.raises(ValueError, match=field):
        hg.simulate(name, duration=0.1, controller_params=params)
