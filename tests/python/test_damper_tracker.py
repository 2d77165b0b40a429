"""``fosmc_lqr_damper``: gain mode's damper weights scheduled to track the optimum ``lqr``.

A gain-mode env (``gain_schedule="gains_damper"``) driven by the tracker's gains and weights
applies the forces the tracker commands in force mode; the weights use both edges of their band;
the tracker is refused where it cannot act. (That it does not beat ``lqr`` on the linear plant is
in test_lqr_optimum.py, with every reference controller.)
"""

import gymnasium as gym
import numpy as np
import pytest

import halfcar_gym as hg
from halfcar_gym.policies import ReferencePolicy

ENV_ID = "halfcar_gym/HalfCar-v0"
ROAD = hg.Road.iso8608("D")


def _drive(env, policy, steps, seed):
    env.reset(seed=seed)
    actions, states, costs = [], [], []
    for _ in range(steps):
        a, _ = policy.predict(None)
        actions.append(a)
        _, reward, terminated, truncated, info = env.step(a)
        assert not (terminated.any() or truncated.any())
        states.append(np.array(info["state"], copy=True))
        costs.append(-reward)
    return np.array(actions), np.array(states), np.array(costs).sum(axis=0)


def test_gain_mode_weights_apply_the_trackers_forces():
    kw = dict(road=ROAD, control_period=0.01, max_episode_steps=400)
    gain = gym.make_vec(ENV_ID, num_envs=3, action_mode="gain", gain_schedule="gains_damper", **kw)
    force = gym.make_vec(ENV_ID, num_envs=3, action_mode="force", **kw)
    acts, s_gain, _ = _drive(gain, ReferencePolicy(gain, "fosmc_lqr_damper"), 300, seed=20)
    _, s_force, _ = _drive(force, ReferencePolicy(force, "fosmc_lqr_damper"), 300, seed=20)
    # The same forces up to the actions' trip through float32.
    np.testing.assert_allclose(s_gain, s_force, rtol=0, atol=1e-6 * np.abs(s_force).max())
    # Gains: the law's defaults; damper weights: both band edges and the inside.
    k_max = gain.unwrapped._engine.core.k_max
    gains = hg.controller_defaults("fosmc_lqr_damper")
    np.testing.assert_allclose(acts[:, :, 0], 2 * gains["gain_heave"] / k_max[0] - 1, atol=1e-6)
    weights = acts[:, :, 2:]
    assert weights.min() == -1.0 and weights.max() == 1.0
    assert ((weights > -1) & (weights < 1)).mean() > 0.2


def test_refused_where_it_cannot_act():
    with pytest.raises(ValueError, match="gains_damper"):
        ReferencePolicy(gym.make_vec(ENV_ID, num_envs=2, action_mode="gain"), "fosmc_lqr_damper")
    env = gym.make_vec(ENV_ID, num_envs=2, action_mode="gain", gain_schedule="gains_damper")
    with pytest.raises(ValueError, match="gain mode"):
        ReferencePolicy(env, "fosmc_lqr_damper", params={"lambda": 3.0})
    with pytest.raises(ValueError, match="split"):
        hg.simulate("fosmc_lqr_damper", duration=0.1, controller_params={"split": "heave_only"})
