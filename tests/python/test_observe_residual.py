"""The privileged observation (observe="state"), residual actions on a reference controller, and
the benchmark env's registration."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import halfcar_gym as hg
from halfcar_gym._registration import (
    BENCHMARK_ENV_ID,
    BENCHMARK_GAIN_ENV_ID,
    BENCHMARK_KWARGS,
    ENV_ID,
)
from halfcar_gym.envs import HalfCarVectorEnv

STATE = hg.STATE_NAMES


def _vec(n=3, **kw):
    return gym.make_vec(ENV_ID, num_envs=n, vectorization_mode="vector_entry_point", **kw)


def test_state_observation_is_the_state_relative_to_the_road():
    env = _vec(observe="state", road=hg.Road.iso8608("C", 20.0))
    names = env.unwrapped._engine.obs_names
    assert names[-3:] == ["tire_defl_front", "tire_defl_rear", "road_slope"]
    obs, _ = env.reset(seed=4)
    rng = np.random.default_rng(0)
    for _ in range(30):
        obs, _, _, _, info = env.step(rng.uniform(-0.3, 0.3, size=(3, 2)).astype(np.float32))
    x, road = info["state"], info["road"]
    zf, zr = STATE.index("wheel_front"), STATE.index("wheel_rear")
    np.testing.assert_allclose(obs[:, -3], (x[:, zf] - road[:, 0]) / 0.01, rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(obs[:, -2], (x[:, zr] - road[:, 1]) / 0.01, rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(obs[:, -1], (road[:, 1] - road[:, 0]) / 0.05, rtol=1e-5, atol=1e-5)
    # The sensor part is the same as the default observation's.
    plain = _vec(road=hg.Road.iso8608("C", 20.0))
    o2, _ = plain.reset(seed=4)
    rng = np.random.default_rng(0)
    for _ in range(30):
        o2, *_ = plain.step(rng.uniform(-0.3, 0.3, size=(3, 2)).astype(np.float32))
    np.testing.assert_array_equal(obs[:, :-3], o2)


def test_state_observation_passes_the_checker():
    from gymnasium.utils.env_checker import check_env

    check_env(gym.make(ENV_ID, observe="state", residual_on="lqr").unwrapped, skip_render_check=True)


def test_residual_zero_reproduces_the_base_controller():
    kw = {"terminate_on_travel": False, "max_episode_steps": 300}
    res = _vec(4, residual_on="lqr", **kw)
    ref = _vec(4, **kw)
    o_res, _ = res.reset(seed=9)
    o_ref, _ = ref.reset(seed=9)
    policy = hg.ReferencePolicy(ref, "lqr")
    r_res = r_ref = 0.0
    for _ in range(300):
        o_res, a, *_, i_res = res.step(np.zeros((4, 2), dtype=np.float32))
        r_res += a
        act, _ = policy.predict(o_ref)
        o_ref, b, *_, i_ref = ref.step(act)
        r_ref += b
    # The reference policy's actions pass through float32; the residual base does not.
    np.testing.assert_allclose(i_res["state"], i_ref["state"], rtol=0, atol=1e-7)
    np.testing.assert_allclose(r_res, r_ref, rtol=1e-6)
    names = res.unwrapped._engine.obs_names
    assert names[-2:] == ["base_force_front", "base_force_rear"]
    unit = 0.25 * 3000.0
    np.testing.assert_allclose(o_res[:, -2:] * unit, i_res["force"], rtol=1e-4, atol=1e-2)


def test_residual_adds_scaled_forces_to_the_base():
    env = _vec(2, residual_on="passive", residual_scale=0.5, faults=None)
    env.reset(seed=0)
    *_, info = env.step(np.array([[0.2, -0.4], [0.0, 1.0]], dtype=np.float32))
    np.testing.assert_allclose(info["force"], [[300.0, -600.0], [0.0, 1500.0]], rtol=1e-6)


GAINS_DAMPER = {"action_mode": "gain", "gain_schedule": "gains_damper"}


@pytest.mark.parametrize("base", ["rbf_fosmc", "fosmc_lqr_damper"])
def test_gain_mode_residual_zero_reproduces_the_scheduler(base):
    kw = {**GAINS_DAMPER, "road": hg.Road.iso8608("D"), "max_episode_steps": 300}
    res = _vec(3, residual_on=base, **kw)
    ref = _vec(3, **kw)
    res.reset(seed=2)
    ref.reset(seed=2)
    policy = hg.ReferencePolicy(ref, base)
    for _ in range(250):
        o_res, r_res, *_, i_res = res.step(np.zeros((3, 4), dtype=np.float32))
        act, _ = policy.predict(None)
        _, r_ref, *_, i_ref = ref.step(act)
        # The observed base action is the scheduler's (the policy's passes through float32, and
        # the law's f32 memory rounds the two runs' nearly equal surfaces apart by up to an ulp).
        np.testing.assert_allclose(o_res[:, -4:], act, rtol=0, atol=1e-5)
    np.testing.assert_allclose(i_res["state"], i_ref["state"], rtol=0, atol=1e-7)
    np.testing.assert_allclose(r_res, r_ref, rtol=1e-5)
    assert res.unwrapped._engine.obs_names[-4:] == [
        "base_action_heave_gain",
        "base_action_pitch_gain",
        "base_action_damper_front",
        "base_action_damper_rear",
    ]


def test_gain_mode_residual_adds_scaled_actions_clipped_to_the_band():
    """With fosmc (constant gains, the law's damper weight 0) as the base, a residual of a
    moves each knob by a · residual_scale in action units, clipped at the band's edges."""
    kw = {**GAINS_DAMPER, "road": hg.Road.iso8608("C"), "max_episode_steps": 50}
    scale = 0.5
    res = _vec(2, residual_on="fosmc", residual_scale=scale, **kw)
    ref = _vec(2, **kw)
    res.reset(seed=5)
    ref.reset(seed=5)
    base = hg.ReferencePolicy(ref, "fosmc")
    rng = np.random.default_rng(0)
    for _ in range(40):
        a = rng.uniform(-1, 1, size=(2, 4)).astype(np.float32)
        b, _ = base.predict(None)
        applied = np.clip(b.astype(np.float64) + scale * a, -1, 1)
        *_, i_res = res.step(a)
        *_, i_ref = ref.step(applied.astype(np.float32))
    assert b[0, 2] == -1.0  # the damper weight's edge: a negative residual stays at it
    np.testing.assert_allclose(i_res["state"], i_ref["state"], rtol=0, atol=1e-7)


def test_gain_mode_residual_passes_the_checker_and_snapshots():
    from gymnasium.utils.env_checker import check_env

    env = gym.make(ENV_ID, residual_on="fosmc_lqr_damper", **GAINS_DAMPER)
    check_env(env.unwrapped, skip_render_check=True)
    venv = _vec(2, residual_on="fosmc_lqr_damper", **GAINS_DAMPER)
    venv.reset(seed=3)
    a = np.full((2, 4), 0.1, dtype=np.float32)
    for _ in range(30):
        venv.step(a)
    state = venv.unwrapped.get_state()
    first = [venv.step(a)[0] for _ in range(20)]
    venv.unwrapped.set_state(state)
    for expected in first:
        np.testing.assert_array_equal(venv.step(a)[0], expected)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"residual_on": "lqr", "action_mode": "gain"}, "residual_on"),
        ({"residual_on": "rbf_fosmc_ftc", "action_mode": "gain"}, "residual_on"),
        ({"residual_on": "fosmc_lqr_damper", "action_mode": "gain"}, "gains_damper"),
        ({"residual_on": "wobble"}, "controller"),
        ({"residual_on": 3}, "residual_on"),
        ({"residual_scale": 0.0}, "residual_scale"),
        ({"residual_scale": 1.5}, "residual_scale"),
        ({"observe": "everything"}, "observe"),
    ],
)
def test_bad_residual_and_observe_arguments_name_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        HalfCarVectorEnv(num_envs=1, **kwargs)


def test_benchmark_envs_are_registered_with_their_settings():
    for env_id, mode in ((BENCHMARK_ENV_ID, "force"), (BENCHMARK_GAIN_ENV_ID, "gain")):
        env = gym.make_vec(env_id, num_envs=2, vectorization_mode="vector_entry_point")
        cfg = env.unwrapped._engine.cfg
        assert cfg["action_mode"] == mode
        for k, v in BENCHMARK_KWARGS.items():
            assert cfg[k] == v, k
        single = gym.make(env_id)
        assert single.unwrapped._engine.cfg["control_period"] == BENCHMARK_KWARGS["control_period"]


def test_benchmark_reward_costs_the_passive_car_about_one_per_step():
    env = gym.make_vec(BENCHMARK_ENV_ID, num_envs=8, vectorization_mode="vector_entry_point")
    env.reset(seed=0)
    total = 0.0
    steps = BENCHMARK_KWARGS["max_episode_steps"]
    for _ in range(steps):
        _, r, *_ = env.step(np.zeros((8, 2), dtype=np.float32))
        total += r
    assert 0.8 < float(np.mean(-total / steps)) < 1.2


def test_force_observation_is_the_delivered_force():
    # A biased front actuator: the delivered force is not the commanded one, and it is observed.
    env = _vec(2, observe_force=True, faults=hg.Fault.bias(200.0, 0.0))
    names = env.unwrapped._engine.obs_names
    assert names[-2:] == ["force_front", "force_rear"]
    env.reset(seed=1)
    obs, *_, info = env.step(np.full((2, 2), 0.1, dtype=np.float32))
    np.testing.assert_allclose(info["force"], [[500.0, 300.0]] * 2, rtol=1e-6)
    np.testing.assert_allclose(obs[:, -2:] * 300.0, info["force"], rtol=1e-5, atol=1e-3)
