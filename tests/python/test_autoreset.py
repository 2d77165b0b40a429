"""NEXT_STEP autoreset, tested the way Gymnasium's tests/vector/test_autoreset_mode.py does:
episodes of different lengths (here through reset_mask offsets), then checking obs, rewards and
flags step by step."""

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode

import halfcar_gym as hg

ENV_ID = "halfcar_gym/HalfCar-v0"


def make(n=3, steps=3):
    return gym.make_vec(ENV_ID, num_envs=n, max_episode_steps=steps, road=hg.Road.flat())


def test_next_step_autoreset():
    envs = make()
    assert envs.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    reset_obs, info = envs.reset(seed=0)
    a = np.full((3, 2), 0.5)
    # Car 0 starts one step later: it ends one step after the others.
    envs.step(a)
    obs0, _ = envs.reset(seed=0, options={"reset_mask": np.array([True, False, False])})
    np.testing.assert_array_equal(obs0[0], reset_obs[0])

    obs, rewards, term, trunc, info = envs.step(a)
    assert np.all(rewards < 0)
    np.testing.assert_array_equal(trunc, [False, False, False])
    obs, rewards, term, trunc, info = envs.step(a)
    np.testing.assert_array_equal(trunc, [False, True, True])
    np.testing.assert_array_equal(term, [False, False, False])
    assert np.all(rewards < 0)
    # Cars 1, 2 are reset now: reset observation, reward 0, flags false; car 0 ends.
    obs, rewards, term, trunc, info = envs.step(np.full((3, 2), -1.0))
    np.testing.assert_array_equal(obs[1:, :10], np.zeros((2, 10)))
    np.testing.assert_array_equal(obs[1:, 10:], np.zeros((2, 2)))  # the action was ignored
    np.testing.assert_array_equal(rewards[1:], [0.0, 0.0])
    assert rewards[0] < 0
    np.testing.assert_array_equal(trunc, [True, False, False])
    np.testing.assert_array_equal(info["t"], [0.03, 0.0, 0.0])
    # Car 0 is reset now, cars 1 and 2 run their first step of the new episode.
    obs, rewards, term, trunc, info = envs.step(a)
    assert rewards[0] == 0.0 and np.all(rewards[1:] < 0)
    np.testing.assert_array_equal(trunc, [False, False, False])
    np.testing.assert_allclose(info["t"], [0.0, 0.01, 0.01])
    np.testing.assert_array_equal(obs[1:, 10:], np.full((2, 2), 0.5, dtype=np.float32))


def test_autoreset_continues_the_seed_stream_like_single_reset():
    envs = gym.make_vec(ENV_ID, num_envs=1, max_episode_steps=2)
    single = gym.make(ENV_ID).unwrapped
    envs.reset(seed=9)
    single.reset(seed=9)
    for _ in range(2):
        envs.step(np.zeros((1, 2)))
    envs.step(np.zeros((1, 2)))  # autoreset
    v = [envs.step(np.zeros((1, 2)))[0][0] for _ in range(2)]
    single.reset(seed=9)
    single.reset()
    s = [single.step(np.zeros(2))[0] for _ in range(2)]
    np.testing.assert_array_equal(v, s)


def test_partial_reset_mask_leaves_other_cars_alone():
    envs = make(n=4, steps=100)
    envs.reset(seed=1)
    for _ in range(5):
        before, *_ = envs.step(np.zeros((4, 2)))
    mask = np.array([False, True, False, True])
    obs, info = envs.reset(options={"reset_mask": mask})
    np.testing.assert_array_equal(obs[~mask], before[~mask])
    np.testing.assert_array_equal(info["t"], [0.05, 0.0, 0.05, 0.0])
