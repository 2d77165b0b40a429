"""``fosmc_lqr_damper`` / ``fosmc_lqr_fault_aware_damper`` / ``fosmc_lqg_ftc_damper``: gain mode's
damper weights scheduled to track the optimum ``lqr`` (or ``lqr_fault_aware``, or the sensors'
fault-tolerant ``lqg_ftc``).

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


TRACKERS = ["fosmc_lqr_damper", "fosmc_lqr_fault_aware_damper", "fosmc_lqg_ftc_damper"]


@pytest.mark.parametrize("name", TRACKERS)
def test_gain_mode_weights_apply_the_trackers_forces(name):
    kw = dict(road=ROAD, control_period=0.01, max_episode_steps=400, faults=hg.Fault.gain(0.6, 0.8))
    gain = gym.make_vec(ENV_ID, num_envs=3, action_mode="gain", gain_schedule="gains_damper", **kw)
    force = gym.make_vec(ENV_ID, num_envs=3, action_mode="force", **kw)
    acts, s_gain, _ = _drive(gain, ReferencePolicy(gain, name), 300, seed=20)
    _, s_force, _ = _drive(force, ReferencePolicy(force, name), 300, seed=20)
    # The same forces up to the actions' trip through float32.
    np.testing.assert_allclose(s_gain, s_force, rtol=0, atol=1e-6 * np.abs(s_force).max())
    # Gains: the law's defaults; damper weights: both band edges and the inside.
    k_max = gain.unwrapped._engine.core.k_max
    gains = hg.controller_defaults(name)
    np.testing.assert_allclose(acts[:, :, 0], 2 * gains["gain_heave"] / k_max[0] - 1, atol=1e-6)
    weights = acts[:, :, 2:]
    assert weights.min() == -1.0 and weights.max() == 1.0
    assert ((weights > -1) & (weights < 1)).mean() > 0.2


def test_the_fault_aware_tracker_is_the_plain_one_on_a_healthy_car_only():
    def run(name, fault):
        env = gym.make_vec(ENV_ID, num_envs=2, action_mode="gain", gain_schedule="gains_damper", road=ROAD,
                           faults=fault, max_episode_steps=200)  # fmt: skip
        return _drive(env, ReferencePolicy(env, name), 150, seed=3)[0]

    np.testing.assert_array_equal(run(TRACKERS[0], None), run(TRACKERS[1], None))
    fault = hg.Fault.gain(0.5, 0.5)
    assert not np.array_equal(run(TRACKERS[0], fault), run(TRACKERS[1], fault))


@pytest.mark.parametrize("name", TRACKERS)
def test_refused_where_it_cannot_act(name):
    with pytest.raises(ValueError, match="gains_damper"):
        ReferencePolicy(gym.make_vec(ENV_ID, num_envs=2, action_mode="gain"), name)
    env = gym.make_vec(ENV_ID, num_envs=2, action_mode="gain", gain_schedule="gains_damper")
    with pytest.raises(ValueError, match="gain mode"):
        ReferencePolicy(env, name, params={"lambda": 3.0})
    with pytest.raises(ValueError, match="split"):
        hg.simulate(name, duration=0.1, controller_params={"split": "heave_only"})
