"""SAME_STEP and DISABLED autoreset of the native vector env, checked the way Gymnasium's own
tests/vector/test_autoreset_mode.py checks SyncVectorEnv (episodes of different lengths, then obs,
rewards, flags and the ``final_obs``/``final_info`` entries step by step), plus the equivalence of
the three modes: each car's k-th episode is the same whichever mode runs it."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.error import ResetNeeded
from gymnasium.vector import AutoresetMode

import halfcar_gym as hg

ENV_ID = "halfcar_gym/HalfCar-v0"


def make(mode, n=3, steps=3, **kw):
    return gym.make_vec(
        ENV_ID,
        num_envs=n,
        vectorization_mode="vector_entry_point",
        max_episode_steps=steps,
        autoreset_mode=mode,
        **{"road": hg.Road.flat(), **kw},
    )


def staggered(envs, a):
    """Car 0 one step behind the others (as Gymnasium's test gives it a longer episode)."""
    reset_obs, _ = envs.reset(seed=0)
    envs.step(a)
    obs0, _ = envs.reset(options={"reset_mask": np.array([True, False, False])})
    np.testing.assert_array_equal(obs0[0], reset_obs[0])
    return reset_obs


@pytest.mark.parametrize("mode", list(AutoresetMode))
def test_autoreset_metadata_and_values(mode):
    for value in (mode, mode.value):
        envs = make(value)
        assert envs.metadata["autoreset_mode"] == mode
        assert envs.unwrapped.autoreset_mode == mode
    with pytest.raises(ValueError, match="autoreset_mode"):
        make("sometimes")


@pytest.mark.parametrize("mode", list(AutoresetMode))
def test_step_before_reset_raises_like_the_single_env(mode):
    envs = make(mode)
    with pytest.raises(ResetNeeded):
        envs.step(np.zeros((3, 2)))
    single = gym.make(ENV_ID)
    with pytest.raises(ResetNeeded):
        single.step(np.zeros(2))


def test_autoreset_within_step():
    envs = make(AutoresetMode.SAME_STEP)
    a = np.full((3, 2), 0.5)
    reset_obs = staggered(envs, a)
    obs, rewards, term, trunc, info = envs.step(a)
    assert "final_obs" not in info and np.all(rewards < 0)
    obs, rewards, term, trunc, info = envs.step(a)
    # Cars 1, 2 end now: their reward and flags are those of the last step, their observation is
    # the first of the new episode, the ended episode's last observation is in final_obs.
    np.testing.assert_array_equal(trunc, [False, True, True])
    np.testing.assert_array_equal(term, [False, False, False])
    assert np.all(rewards < 0)
    np.testing.assert_array_equal(obs[1:], reset_obs[1:])
    np.testing.assert_array_equal(info["_final_obs"], [False, True, True])
    np.testing.assert_array_equal(info["_final_info"], [False, True, True])
    assert info["final_obs"][0] is None
    for i in (1, 2):
        assert info["final_obs"][i] in envs.single_observation_space
        assert info["final_obs"][i][10] == pytest.approx(0.5)  # the ended step's action
    np.testing.assert_allclose(info["final_info"]["t"], [0.0, 0.03, 0.03])
    np.testing.assert_array_equal(info["final_info"]["_t"], [False, True, True])
    np.testing.assert_allclose(info["t"], [0.02, 0.0, 0.0])  # the new episodes' info
    obs, rewards, term, trunc, info = envs.step(a)
    np.testing.assert_array_equal(trunc, [True, False, False])
    np.testing.assert_array_equal(info["_final_obs"], [True, False, False])
    assert np.all(rewards < 0)  # no step is spent on a reset
    np.testing.assert_allclose(info["t"], [0.0, 0.01, 0.01])
    assert info["final_obs"][0] in envs.single_observation_space


def test_autoreset_disabled():
    envs = make(AutoresetMode.DISABLED)
    a = np.full((3, 2), 0.5)
    staggered(envs, a)
    envs.step(a)
    obs, rewards, term, trunc, info = envs.step(a)
    np.testing.assert_array_equal(trunc, [False, True, True])
    assert "final_obs" not in info
    with pytest.raises(ValueError, match=r"cars \[1, 2\] ended.*DISABLED.*reset_mask"):
        envs.step(a)
    obs, info = envs.reset(options={"reset_mask": term | trunc})
    np.testing.assert_allclose(info["t"], [0.02, 0.0, 0.0])
    obs, rewards, term, trunc, info = envs.step(a)
    np.testing.assert_array_equal(trunc, [True, False, False])
    assert np.all(rewards < 0)
    with pytest.raises(ValueError, match=r"cars \[0\] ended"):
        envs.step(a)
    envs.reset(options={"reset_mask": trunc})
    obs, rewards, term, trunc, info = envs.step(a)
    np.testing.assert_allclose(info["t"], [0.01, 0.02, 0.02])


def _action(car, episode, step):
    """The action of a car's step of an episode, whatever the mode (and so the global step)."""
    rng = np.random.default_rng([car, episode, step])
    return rng.uniform(-1, 1, 2)


def _episodes(mode, n_steps=40, n=4):
    """Per car, the list of (obs, reward) transitions of each complete episode."""
    envs = make(mode, n=n, steps=7, faults=hg.FaultSampler(), road=hg.envs.RoadSampler())
    envs.reset(seed=3)
    episodes = [[[]] for _ in range(n)]
    ended = np.zeros(n, dtype=bool)
    for _ in range(n_steps):
        if mode == AutoresetMode.DISABLED and ended.any():
            envs.reset(options={"reset_mask": ended})
        a = np.array([_action(i, len(episodes[i]), len(episodes[i][-1])) for i in range(n)])
        obs, reward, term, trunc, info = envs.step(a)
        for i in range(n):
            if mode == AutoresetMode.NEXT_STEP and ended[i]:
                continue  # the reset step
            done = term[i] or trunc[i]
            last = info["final_obs"][i] if mode == AutoresetMode.SAME_STEP and done else obs[i]
            episodes[i][-1].append((last.tobytes(), reward[i]))
            if done:
                episodes[i].append([])
        ended = term | trunc
    return [[e for e in car if len(e) == 7] for car in episodes]


def test_the_three_modes_run_the_same_episodes():
    same = _episodes(AutoresetMode.SAME_STEP)
    assert all(len(car) >= 4 for car in same)
    for mode in (AutoresetMode.NEXT_STEP, AutoresetMode.DISABLED):
        other = _episodes(mode)
        for a, b in zip(same, other, strict=True):
            k = min(len(a), len(b))
            assert a[:k] == b[:k]
