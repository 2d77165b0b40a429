"""Gain mode's action band and its richer action set (gain_schedule="gains_damper")."""

import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import halfcar_gym as hg
from halfcar_gym.gain_scheduling import constants as gc
from halfcar_gym.policies import ConstantGainPolicy, RbfGainScheduler

ENV_ID = "halfcar_gym/HalfCarGainBench-v0"


def band(period: float, law: dict | None = None) -> tuple[float, float]:
    """Φ (0.5 − ε T) / T per surface, from the fosmc defaults the env's law starts from."""
    p = {**hg.controller_defaults("fosmc"), **(law or {})}
    return tuple(p[f"boundary_{s}"] * (0.5 - p["epsilon"] * period) / period for s in ("heave", "pitch"))


@pytest.mark.parametrize("period", [0.01, 0.005, 0.002])
def test_default_k_max_is_the_law_stable_band_at_the_control_period(period):
    env = gym.make_vec(ENV_ID, num_envs=1, vectorization_mode="vector_entry_point", control_period=period)
    np.testing.assert_allclose(env.unwrapped._engine.core.k_max, band(period), rtol=1e-12)
    law = {"boundary_heave": 0.1, "epsilon": 5.0}
    env = gym.make_vec(
        ENV_ID,
        num_envs=1,
        vectorization_mode="vector_entry_point",
        control_period=period,
        gain_law_params=law,
    )
    np.testing.assert_allclose(env.unwrapped._engine.core.k_max, band(period, law), rtol=1e-12)


def test_band_values_at_10_and_2_ms():
    for period, k in ((0.01, 2.4), (0.002, 12.4)):
        env = gym.make(ENV_ID, control_period=period)
        assert env.unwrapped._engine.core.k_max == (k, k)


def drive(env_kwargs: dict, actions: np.ndarray, seed: int = 4) -> tuple[np.ndarray, np.ndarray]:
    env = gym.make_vec(ENV_ID, num_envs=len(actions), vectorization_mode="vector_entry_point", **env_kwargs)
    obs, _ = env.reset(seed=seed)
    rewards, states = [], []
    for _ in range(120):
        obs, r, *_rest, info = env.step(actions)
        rewards.append(r)
        states.append(info["state"])
    return np.array(rewards), np.array(states)


def test_band_edges_map_to_zero_and_k_max():
    """a = -1 is K = 0, a = +1 is K = k_max: the same car as a = 0 under twice the k_max."""
    k = band(0.01)
    top = drive({}, np.array([[1.0, 1.0], [-1.0, -1.0]]))
    wide = drive({"k_max": (2 * k[0], 2 * k[1])}, np.array([[0.0, 0.0], [-1.0, -1.0]]))
    for a, b in zip(top, wide, strict=True):
        np.testing.assert_array_equal(a, b)
    # ... and the band's top differs from its bottom.
    assert not np.allclose(top[1][:, 0], top[1][:, 1])


@pytest.mark.parametrize("damper_action", [-1.0, -0.2, 1.0])
def test_damper_actions_are_the_law_damper_weight(damper_action):
    """(a_h, a_p, d, d) in gains_damper is the gains env whose law cancels c = (d + 1)/2 · c_max of
    the dampers, bit for bit."""
    c_max = 0.6
    c = 0.5 * (damper_action + 1.0) * c_max
    gains = np.array([[-0.5, 0.25]], dtype=np.float64)
    rich = drive(
        {"gain_schedule": "gains_damper", "damper_cancel_max": c_max},
        np.hstack([gains, [[damper_action, damper_action]]]),
    )
    plain = drive({"gain_law_params": {"damper_cancel": c}}, gains)
    np.testing.assert_array_equal(rich[0], plain[0])
    np.testing.assert_array_equal(rich[1], plain[1])


def test_front_and_rear_damper_weights_act_on_their_own_corner():
    a = np.array([[-1.0, -1.0, 1.0, -1.0], [-1.0, -1.0, -1.0, 1.0], [-1.0, -1.0, -1.0, -1.0]])
    rewards, _ = drive({"gain_schedule": "gains_damper"}, a)
    assert len({tuple(rewards[:, i].round(12)) for i in range(3)}) == 3


def test_gains_damper_env_passes_the_checkers():
    env = gym.make(ENV_ID, gain_schedule="gains_damper")
    assert env.action_space.shape == (4,)
    assert env.observation_space.shape == (18,)
    assert env.unwrapped.obs_names[16:18] == ["action_damper_front", "action_damper_rear"]
    check_env(env.unwrapped, skip_render_check=True)
    venv = gym.make_vec(
        ENV_ID, num_envs=3, vectorization_mode="vector_entry_point", gain_schedule="gains_damper"
    )
    assert venv.action_space.shape == (3, 4)


def test_gains_damper_snapshot_continues_bit_for_bit():
    env = gym.make_vec(
        ENV_ID, num_envs=5, vectorization_mode="vector_entry_point", gain_schedule="gains_damper"
    )
    env.reset(seed=11)
    rng = np.random.default_rng(3)
    for _ in range(30):
        env.step(rng.uniform(-1, 1, (5, 4)))
    clone = pickle.loads(pickle.dumps(env))
    actions = rng.uniform(-1, 1, (40, 5, 4))
    for a in actions:
        x, y = env.step(a), clone.step(a)
        for u, v in zip(x[:4], y[:4], strict=True):
            np.testing.assert_array_equal(u, v)


def test_rbf_scheduler_in_gains_damper_holds_the_law_damper_weight():
    """The RBF scheduler has no damper law (the paper's adapts reaching gains): in the richer env
    it keeps the law's own damper weight, so it scores as in the gains env (up to the float32
    rounding of its damper action)."""
    law = {"damper_cancel": 0.3}
    venvs = [
        gym.make_vec(ENV_ID, num_envs=3, vectorization_mode="vector_entry_point", gain_law_params=law, **kw)
        for kw in ({}, {"gain_schedule": "gains_damper"})
    ]
    out = []
    for env in venvs:
        pol = RbfGainScheduler(env)
        obs, _ = env.reset(seed=2)
        total = np.zeros(3)
        for _ in range(100):
            a, _ = pol.predict(obs)
            obs, r, *_ = env.step(a)
            total += r
        out.append((total, a))
    np.testing.assert_allclose(out[0][0], out[1][0], rtol=1e-8)
    np.testing.assert_allclose(out[1][1][:, 2:], 2 * 0.3 - 1, rtol=1e-6)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"gain_schedule": "damper"}, r"gain_schedule = 'damper'.*'gains', 'gains_damper'"),
        ({"damper_cancel_max": 0.0}, r"damper_cancel_max"),
        ({"damper_cancel_max": 1.5}, r"damper_cancel_max"),
        ({"control_period": 0.3, "max_episode_steps": 10}, r"control_period.*k_max"),
    ],
)
def test_bad_gain_settings_raise_naming_the_field(kwargs, message):
    with pytest.raises(ValueError, match=message):
        gym.make(ENV_ID, **kwargs)


def test_gains_damper_in_force_mode_is_refused():
    with pytest.raises(ValueError, match="gain_schedule"):
        gym.make("halfcar_gym/HalfCarBench-v0", gain_schedule="gains_damper")


def test_wrong_action_length_names_the_action_set():
    env = gym.make(ENV_ID, gain_schedule="gains_damper")
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"shape \(4,\).*damper"):
        env.step(np.zeros(2))


def test_constant_policy_takes_four_values_and_builds_its_env():
    pol = ConstantGainPolicy((-1, -0.5, 0, 0.5))
    assert pol.env_kwargs == {"action_mode": "gain", "gain_schedule": "gains_damper"}
    with pytest.raises(ValueError, match="four"):
        ConstantGainPolicy((0, 0, 0))


def test_coordinate_search_finds_a_grid_minimum():
    """The search on a separable bowl lands on the grid point nearest its minimum."""
    target = np.array([0.5, -0.5, 0.0, 1.0])
    best, history = gc._coordinate_search(
        lambda c: ((c - target) ** 2).sum(axis=1), "gains_damper", levels=5, sweeps=2
    )
    np.testing.assert_array_equal(best, target)
    assert len(history) == 4 * 25
