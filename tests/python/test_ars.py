"""VectorARS (halfcar_gym.ars): sb3-contrib's ARS with every candidate on its own cars and each
direction's two candidates on the same roads; its runs, loading, and the errors."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from sb3_contrib import ARS
from stable_baselines3.common.callbacks import CallbackList
from stable_baselines3.common.vec_env import DummyVecEnv

from halfcar_gym import agents
from halfcar_gym._registration import BENCHMARK_ENV_ID
from halfcar_gym.ars import ROAD_SEED_RANGE, VectorARS
from halfcar_gym.sb3 import to_sb3
from halfcar_gym.training import algorithm_class, train


def _env(n: int, **kw):
    kw = {"road_history": 4, "max_episode_steps": 30, **kw}
    return to_sb3(gym.make_vec(BENCHMARK_ENV_ID, num_envs=n, vectorization_mode="vector_entry_point", **kw))


def _candidates(model: VectorARS, scale: float, rng: np.random.Generator) -> th.Tensor:
    return th.as_tensor(rng.normal(0, scale, (model.pop_size, model.n_params)), dtype=th.float32)


def _callback(model) -> CallbackList:
    """A callback set up as ``learn`` sets it up (with the model's episode buffers)."""
    _, cb = model._setup_learn(10**6, CallbackList([]))
    return cb


@pytest.mark.parametrize(
    "policy, policy_kwargs",
    [("LinearPolicy", {}), ("MlpPolicy", {"net_arch": [8], "with_bias": True, "squash_output": True})],
)
def test_each_car_gets_its_candidates_action(policy, policy_kwargs):
    """Car c drives candidate c mod 2 n_delta: the batched forward equals that candidate's own
    predict (clipped to the action box, or unscaled when the policy squashes)."""
    env = _env(8)
    model = VectorARS(policy, env, n_delta=2, policy_kwargs=policy_kwargs, zero_policy=False, seed=0)
    weights = _candidates(model, 1.0, np.random.default_rng(1))
    obs = np.random.default_rng(2).normal(0, 3, (8, env.observation_space.shape[0])).astype(np.float32)
    actions = model._batched_forward(weights, reps=2)(obs)
    one = model.policy
    for c in range(8):
        one.load_from_vector(weights[c % 4].numpy())
        expected, _ = one.predict(obs[c : c + 1], deterministic=True)
        np.testing.assert_allclose(actions[c], expected[0], rtol=1e-5, atol=1e-6)
    assert (np.abs(actions) <= 1).all() and (np.abs(actions) == 1).any()  # some clipped
    env.close()


def test_a_directions_two_candidates_drive_the_same_roads():
    """With w + δ = w − δ, the two candidates of a direction earn the same return to the last bit
    (same roads), while different directions' roads differ; 2 cars per candidate are summed."""
    env = _env(8)
    model = VectorARS("LinearPolicy", env, n_delta=2, seed=0)
    half = _candidates(model, 0.05, np.random.default_rng(3))[:2]
    th.manual_seed(0)
    returns = model.evaluate_candidates(th.cat([half, half]), _callback(model)).numpy()
    assert returns[0] == returns[2] and returns[1] == returns[3]
    assert returns[0] != returns[1]
    assert model.num_timesteps == 8 * 30 and len(model.ep_info_buffer) == 8
    # The same generator state draws the same roads: the evaluation is reproducible.
    th.manual_seed(0)
    again = model.evaluate_candidates(th.cat([half, half]), _callback(model)).numpy()
    np.testing.assert_array_equal(returns, again)
    env.close()


def test_road_seeds_are_outside_every_evaluation_range():
    """The training roads' seeds: above the benchmark's, evaluation callback's and PPO training's."""
    low, high = ROAD_SEED_RANGE
    assert low > 10**9 and high <= 2**63 - 1


def test_n_envs_that_is_not_a_multiple_of_the_candidates_is_refused(tmp_path):
    env = _env(6)
    with pytest.raises(ValueError, match=r"n_envs = 6: expected a multiple of 2 x n_delta = 4"):
        VectorARS("LinearPolicy", env, n_delta=2, seed=0)
    env.close()
    with pytest.raises(ValueError, match=r"n_envs = 6: expected a multiple of 2 x n_delta = 8"):
        hp = {"n_envs": 6, "n_delta": 4, "n_top": 2}
        train("ars", "force", timesteps=100, hyperparams=hp, progress=False, out=tmp_path)


def test_a_vecenv_without_per_car_seeds_falls_back_with_a_warning():
    env = DummyVecEnv([lambda: gym.make("Pendulum-v1", max_episode_steps=20)] * 4)
    model = VectorARS("LinearPolicy", env, n_delta=2, seed=0)
    with pytest.warns(UserWarning, match="takes no per-car seeds"):
        weights = _candidates(model, 0.1, np.random.default_rng(0))
        returns = model.evaluate_candidates(weights, _callback(model))
    assert returns.shape == (4,) and th.isfinite(returns).all()


def test_adapter_takes_one_seed_per_car():
    env = _env(3)
    env.seed([7, 7, 9])
    obs = env.reset()
    for _ in range(5):
        obs, *_ = env.step(np.full((3, 2), 0.3, dtype=np.float32))
    np.testing.assert_array_equal(obs[0], obs[1])  # the same road
    assert not np.array_equal(obs[0], obs[2])
    with pytest.raises(ValueError, match="seed: 2 seeds for 3 cars, expected one per car"):
        env.seed([1, 2])
    env.close()


TINY = {"n_envs": 8, "n_delta": 4, "n_top": 2}


@pytest.fixture(scope="module")
def ars_runs(tmp_path_factory):
    kw = dict(timesteps=960, hyperparams=TINY, env_kwargs={"road_history": 4, "max_episode_steps": 40},
              eval_cars=2, eval_freq=480, checkpoints=1, threads=1, progress=False)  # fmt: skip
    return [train("ars", "force", seed=0, out=tmp_path_factory.mktemp(f"ars{i}"), **kw).out for i in (0, 1)]


def test_training_records_its_run_and_repeats_itself(ars_runs):
    a, b = ars_runs
    meta = json.loads((a / "meta.json").read_text())
    assert meta["algo"] == "ars" and meta["timesteps"] == 960
    assert meta["env_kwargs"]["max_episode_steps"] == 40
    clock = meta["evaluation_wall_s"]
    assert len(clock) == 2 and clock == sorted(clock) and clock[-1] <= meta["wall_time_s"] + 0.1
    wa, wb = (VectorARS.load(p / "model.zip").weights for p in (a, b))
    assert th.equal(wa, wb) and wa.abs().sum() > 0  # the same seed, the same weights; it moved from zero


def test_a_run_loads_as_an_agent_and_with_sb3_contribs_ars(ars_runs):
    agent = agents.load(ars_runs[0])
    assert isinstance(agent.model, algorithm_class("ars"))
    env = gym.make_vec(agent.env_id, num_envs=3, vectorization_mode="vector_entry_point", **agent.env_kwargs)
    obs, _ = env.reset(seed=4)
    for _ in range(5):
        obs, *_ = env.step(np.full((3, 2), 0.2, dtype=np.float32))
    actions, _ = agent.predict(obs)
    assert actions.shape == (3, 2) and np.isfinite(actions).all()
    plain = ARS.load(ars_runs[0] / "model.zip")  # RL Zoo's class reads the file
    assert th.equal(plain.weights, agent.model.weights)
    env.close()


def test_sbx_has_no_ars():
    with pytest.raises(ValueError, match="SBX has no algo 'ars'"):
        algorithm_class("ars", "sbx")
