"""Bad actions and bad keyword arguments: ValueError naming the car or the field; state untouched."""

import gymnasium as gym
import numpy as np
import pytest

import halfcar_gym as hg
from halfcar_gym.envs import HalfCarEnv

ENV_ID = "halfcar_gym/HalfCar-v0"


@pytest.mark.parametrize(
    ("bad", "match"),
    [
        (np.zeros((3, 3)), "shape"),
        (np.zeros(6), "shape"),
        (np.array([[0, 0], [0, np.nan], [0, 0], [0, 0]][:3]), "car 1"),
        (np.array([[0, 0], [0, 0], [np.inf, 0]]), "car 2"),
        (np.array([[0, 0], [-np.inf, 0], [0, 0]]), "car 1"),
        (np.array([["a", "b"], ["c", "d"], ["e", "f"]]), "float64"),
        ([[0, 0], [0, 0]], "shape"),
    ],
)
def test_bad_vector_actions_raise_and_leave_state_untouched(bad, match):
    venv = gym.make_vec(ENV_ID, num_envs=3)
    venv.reset(seed=0)
    venv.step(np.full((3, 2), 0.3))
    ref = gym.make_vec(ENV_ID, num_envs=3)
    ref.reset(seed=0)
    ref.step(np.full((3, 2), 0.3))
    with pytest.raises(ValueError, match=match):
        venv.step(bad)
    a = np.full((3, 2), -0.2)
    got, want = venv.step(a), ref.step(a)
    np.testing.assert_array_equal(got[0], want[0])
    np.testing.assert_array_equal(got[1], want[1])


@pytest.mark.parametrize("bad", [np.zeros(3), np.array([np.nan, 0.0]), np.array([0.0, np.inf]), "xy", None])
def test_bad_single_actions_name_car_0(bad):
    env = gym.make(ENV_ID).unwrapped
    env.reset(seed=0)
    with pytest.raises(ValueError, match="car 0"):
        env.step(bad)
    assert env.step(np.zeros(2))[4]["t"] == pytest.approx(0.01)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"action_mode": "torque"}, "action_mode"),
        ({"control_period": -0.01}, "control_period"),
        ({"control_period": 0.0105}, "control_period"),
        ({"reward_weights": {"comfort": 1.0}}, "reward_weights"),
        ({"reward_weights": {"body_acc": -1.0}}, "body_acc"),
        ({"params": {"body_mass": -5.0}}, "body_mass"),
        ({"params": {"wings": 2.0}}, "params"),
        ({"preview": 65}, "preview"),
        ({"preview_spacing": 0.0}, "preview_spacing"),
        ({"road": "B"}, "road"),
        ({"faults": 0.5}, "faults"),
        ({"k_max": (1.0, -1.0)}, "k_max"),
        ({"colour": "red"}, "colour"),
        ({"observe_fault": "yes"}, "observe_fault"),
    ],
)
def test_bad_kwargs_raise_value_error_naming_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        gym.make(ENV_ID, **kwargs)
    with pytest.raises(ValueError, match=field):
        gym.make_vec(ENV_ID, num_envs=2, **kwargs)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"max_episode_steps": 0}, "max_episode_steps"),
        ({"max_episode_steps": 1.5}, "max_episode_steps"),
        ({"render_mode": "human"}, "render_mode"),
    ],
)
def test_bad_vector_kwargs(kwargs, field):
    # gymnasium.make handles these itself (TimeLimit, HumanRendering) before the env sees them, and
    # how it fails depends on the gymnasium release (an AssertionError in 1.2); the env itself and
    # the native vector env raise ValueError naming the field.
    with pytest.raises(ValueError, match=field):
        gym.make_vec(ENV_ID, num_envs=2, **kwargs)
    if kwargs != {"render_mode": "human"}:
        with pytest.raises(ValueError, match=field):
            HalfCarEnv(**kwargs)


def test_bad_num_envs_threads_and_options():
    with pytest.raises(ValueError, match="num_envs"):
        gym.make_vec(ENV_ID, num_envs=0)
    with pytest.raises(ValueError, match="num_threads"):
        gym.make_vec(ENV_ID, num_envs=2, num_threads=-1)
    venv = gym.make_vec(ENV_ID, num_envs=2)
    with pytest.raises(ValueError, match="reset_mask"):
        venv.reset(options={"reset_mask": np.array([True])})
    with pytest.raises(ValueError, match="unknown reset option"):
        venv.reset(options={"weather": "rain"})
    with pytest.raises(ValueError, match="options\\['fault'\\]"):
        venv.reset(options={"fault": [hg.Fault.none()] * 3})
    with pytest.raises((ValueError, gym.error.Error), match="[Ss]eed"):
        venv.reset(seed=-1)
