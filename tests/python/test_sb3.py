"""The SB3 adapter and training smoke tests (PPO on the vector env, SAC on the single env)."""

import gymnasium as gym
import numpy as np
import pytest

import halfcar_gym as hg

sb3 = pytest.importorskip("stable_baselines3")

from stable_baselines3 import PPO, SAC  # noqa: E402
from stable_baselines3.common.env_checker import check_env as sb3_check_env  # noqa: E402
from stable_baselines3.common.vec_env import VecMonitor, VecNormalize  # noqa: E402

from halfcar_gym.sb3 import to_sb3  # noqa: E402

ENV_ID = "halfcar_gym/HalfCar-v0"


@pytest.mark.parametrize("action_mode", ["force", "gain"])
def test_sb3_check_env(action_mode):
    sb3_check_env(gym.make(ENV_ID, action_mode=action_mode).unwrapped)


def test_same_step_reset_with_terminal_observation_and_time_limit_flag():
    venv = to_sb3(gym.make_vec(ENV_ID, num_envs=3, max_episode_steps=4, road=hg.Road.flat()))
    venv.seed(3)
    first = venv.reset()
    for _ in range(4):
        venv.step_async(np.full((3, 2), 0.2, dtype=np.float32))
        obs, rewards, dones, infos = venv.step_wait()
        assert rewards.dtype == np.float32 and np.all(rewards < 0)
    assert dones.all()
    for i in range(3):
        assert infos[i]["TimeLimit.truncated"] is True
        term = infos[i]["terminal_observation"]
        assert term.shape == (12,) and not np.array_equal(term, obs[i])
        np.testing.assert_array_equal(obs[i], first[i])  # reset at once, same step
        assert venv.reset_infos[i]["t"] == 0.0
    # The next step is an ordinary step of the new episode (not a NEXT_STEP reset).
    obs, rewards, dones, infos = venv.step(np.full((3, 2), 0.2, dtype=np.float32))
    assert np.all(rewards < 0) and not dones.any()
    assert all(info["t"] == pytest.approx(0.01) for info in infos)


def test_terminated_is_not_time_limit_truncated():
    venv = to_sb3(gym.make_vec(ENV_ID, num_envs=2, road=hg.Road.bump(0.3, 2.0, 0.0, 10.0)))
    venv.reset()
    for _ in range(200):
        _, _, dones, infos = venv.step(np.ones((2, 2), dtype=np.float32))
        if dones.any():
            break
    assert dones.any()
    i = int(np.flatnonzero(dones)[0])
    assert infos[i]["TimeLimit.truncated"] is False
    assert infos[i]["travel_exceeded"] or infos[i]["diverged"]


def test_seed_set_options_and_attribute_access():
    def run(seed):
        venv = to_sb3(gym.make_vec(ENV_ID, num_envs=2))
        venv.seed(seed)
        venv.reset()
        return venv.step(np.full((2, 2), 0.3, dtype=np.float32))[0]

    np.testing.assert_array_equal(run(1), run(1))
    assert not np.array_equal(run(1), run(2))
    # Car 1 of seed 1 is car 0 of seed 2.
    np.testing.assert_array_equal(run(1)[1], run(2)[0])

    venv = to_sb3(gym.make_vec(ENV_ID, num_envs=2, observe_fault=True))
    venv.set_options({"fault": hg.Fault.gain(0.5, 0.5)})
    obs = venv.reset()
    np.testing.assert_array_equal(obs[:, -2:], np.full((2, 2), 0.5, dtype=np.float32))
    assert venv.get_attr("render_mode") == [None, None]
    assert venv.get_attr("num_envs", indices=[1]) == [2]
    venv.set_attr("custom_flag", 7)
    assert venv.get_attr("custom_flag") == [7, 7]
    assert venv.env_method("__repr__", indices=0)[0].startswith("HalfCarVectorEnv")
    assert venv.env_is_wrapped(gym.Wrapper) == [False, False]


def test_ppo_learns_on_the_normalised_monitored_vector_env():
    venv = VecNormalize(VecMonitor(to_sb3(gym.make_vec(ENV_ID, num_envs=8, max_episode_steps=200))))
    model = PPO("MlpPolicy", venv, n_steps=128, batch_size=256, n_epochs=2, seed=0, device="cpu")
    model.learn(total_timesteps=4096)
    assert model.num_timesteps >= 4096
    obs = venv.reset()
    action, _ = model.predict(obs, deterministic=True)
    assert action.shape == (8, 2)
    assert len(model.ep_info_buffer) > 0  # VecMonitor saw whole episodes


def test_sac_runs_on_the_single_env():
    env = gym.make(ENV_ID, max_episode_steps=100)
    model = SAC("MlpPolicy", env, learning_starts=50, batch_size=64, train_freq=4, seed=0, device="cpu")
    model.learn(total_timesteps=300)
    assert model.num_timesteps == 300


def test_lazy_info_rows_read_like_dicts():
    venv = to_sb3(gym.make_vec(ENV_ID, num_envs=3, max_episode_steps=2))
    venv.reset()
    ref = gym.make_vec(ENV_ID, num_envs=3, max_episode_steps=2)
    ref.reset(seed=None)
    _, _, dones, infos = venv.step(np.full((3, 2), 0.1, dtype=np.float32))
    assert len(infos) == 3 and not dones.any()
    row = infos[1]
    assert row.get("episode") is None and "episode" not in row and "terminal_observation" not in row
    assert row["TimeLimit.truncated"] is False and isinstance(row["t"], float)
    assert row["state"].shape == (8,) and isinstance(row["diverged"], bool)
    plain = row.copy()
    assert type(plain) is dict and set(plain) == set(row.keys()) and plain == row
    row["extra"] = 1  # a change turns the row into a dict, the other rows are untouched
    assert row["extra"] == 1 and "extra" not in infos[0]
    _, _, dones, infos = venv.step(np.full((3, 2), 0.1, dtype=np.float32))
    assert dones.all()
    assert all(i["TimeLimit.truncated"] and i["terminal_observation"].shape == (12,) for i in infos)
    assert all(r["t"] == 0.0 for r in venv.reset_infos)
    mon = VecMonitor(venv)
    mon.reset()
    mon.step(np.zeros((3, 2), dtype=np.float32))
    _, _, dones, infos = mon.step(np.zeros((3, 2), dtype=np.float32))
    assert dones.all() and all(info["episode"]["l"] == 2 for info in infos)


def test_info_rows_read_after_later_steps_hold_their_own_step():
    """The rows build their arrays at the first read of a key, from the buffer of their own step:
    rows kept over later steps (and resets) still read what that step returned."""
    venv = to_sb3(gym.make_vec(ENV_ID, num_envs=2, max_episode_steps=3))
    venv.seed(5)
    venv.reset()
    kept = []
    for _ in range(5):  # through one same-step reset
        kept.append(venv.step(np.full((2, 2), 0.3, dtype=np.float32))[3])
    times = [[row["t"] for row in infos] for infos in kept]
    assert times == [[0.01, 0.01], [0.02, 0.02], [0.03, 0.03], [0.01, 0.01], [0.02, 0.02]]
    fresh = to_sb3(gym.make_vec(ENV_ID, num_envs=2, max_episode_steps=3))
    fresh.seed(5)
    fresh.reset()
    for infos in kept:  # the same steps, read at once: equal rows
        now = fresh.step(np.full((2, 2), 0.3, dtype=np.float32))[3]
        for a, b in zip(infos, now, strict=True):
            assert a.keys() == b.keys()
            for key in a:
                np.testing.assert_array_equal(a[key], b[key])
