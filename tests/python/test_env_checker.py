"""Gymnasium's own checker on the single env, registration, and make/make_vec."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.vector import AutoresetMode

import halfcar_gym as hg
from halfcar_gym.envs import HalfCarEnv, HalfCarVectorEnv, RoadSampler

ENV_ID = "halfcar_gym/HalfCar-v0"


@pytest.mark.parametrize("action_mode", ["force", "gain"])
@pytest.mark.parametrize("extra", [{}, {"preview": 4, "observe_fault": True}])
def test_check_env_passes(action_mode, extra):
    env = gym.make(ENV_ID, action_mode=action_mode, **extra)
    check_env(env.unwrapped)
    env.close()


def test_make_and_make_vec_give_the_native_classes():
    env = gym.make(ENV_ID)
    assert isinstance(env.unwrapped, HalfCarEnv)
    venv = gym.make_vec(ENV_ID, num_envs=3, vectorization_mode="vector_entry_point")
    assert isinstance(venv, HalfCarVectorEnv)
    assert venv.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    assert venv.observation_space.shape == (3, 12)
    assert venv.action_space.shape == (3, 2)
    assert venv.single_observation_space == env.observation_space
    # The default vectorization mode is the vector entry point too.
    assert isinstance(gym.make_vec(ENV_ID, num_envs=2), HalfCarVectorEnv)


def test_observation_layout_and_info_keys():
    env = gym.make(ENV_ID, action_mode="gain", preview=3, observe_fault=True).unwrapped
    assert env.observation_space.shape == (12 + 4 + 3 + 2,)
    assert env.obs_names[12:16] == ["s_heave", "s_pitch", "s_dot_heave", "s_dot_pitch"]
    obs, info = env.reset(seed=0, options={"fault": hg.Fault.gain(0.5, 0.25)})
    obs, reward, terminated, truncated, info = env.step(np.zeros(2, dtype=np.float32))
    for key in hg.INDICATORS:
        assert isinstance(info[key], float)
    np.testing.assert_allclose(info["fault_effectiveness"], [0.5, 0.25])
    np.testing.assert_allclose(obs[-2:], [0.5, 0.25])
    assert info["state"].shape == (8,)
    assert info["t"] == pytest.approx(0.01)
    assert not info["diverged"]


def test_passive_car_on_class_b_has_the_sanity_figures():
    env = gym.make(ENV_ID).unwrapped
    env.reset(seed=0)
    acc, total = [], 0.0
    for _ in range(1000):
        _, reward, terminated, truncated, info = env.step(np.zeros(2))
        acc.append(info["body_acc"])
        total += reward
        assert not terminated
    assert truncated
    assert 0.4 < np.sqrt(np.mean(np.square(acc))) < 1.6  # paper-notes: about 0.9 m/s²
    assert -3.0 < total / 1000 < -0.1


def test_render_rgb_array_single_and_vector():
    env = gym.make(ENV_ID, render_mode="rgb_array").unwrapped
    env.reset(seed=0)
    env.step(np.ones(2))
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.shape == (300, 600, 3)
    venv = gym.make_vec(ENV_ID, num_envs=2, render_mode="rgb_array")
    venv.reset(seed=0)
    frames = venv.render()
    assert len(frames) == 2 and frames[0].shape == (300, 600, 3)


def test_road_sampler_draws_per_episode_and_is_seeded():
    def speeds(seed):
        env = gym.make_vec(
            ENV_ID, num_envs=3, road=RoadSampler(("A", "C"), (10.0, 30.0)), max_episode_steps=2
        )
        env.reset(seed=seed)
        out = []
        for _ in range(6):
            obs, *_ = env.step(np.zeros((3, 2)))
            out.append(obs.copy())
        return np.array(out)

    np.testing.assert_array_equal(speeds(3), speeds(3))
    assert not np.array_equal(speeds(3), speeds(4))
