"""Training (tiny runs per algorithm and mode), the saved run, and the shipped agents."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

import halfcar_gym as hg
from halfcar_gym import agents
from halfcar_gym._registration import BENCHMARK_ENV_ID, BENCHMARK_GAIN_ENV_ID, BENCHMARK_KWARGS
from halfcar_gym.training import (
    ALGOS,
    TRAIN_SEED_BASE,
    curriculum_sampler,
    env_kwargs_from_json,
    env_kwargs_to_json,
    load_hyperparams,
    train,
)

pytest.importorskip("stable_baselines3")
pytest.importorskip("sb3_contrib")

# Tiny settings: a few hundred env steps, so each run takes seconds.
TINY = {
    "ppo": {"n_envs": 2, "n_steps": 64, "batch_size": 64, "n_epochs": 1},
    "ppo_lstm": {"n_envs": 2, "n_steps": 64, "batch_size": 64, "n_epochs": 1},
    "sac": {"n_envs": 2, "learning_starts": 32, "buffer_size": 1000, "batch_size": 32, "train_freq": 4,
            "gradient_steps": 1},
    "td3": {"n_envs": 2, "learning_starts": 32, "buffer_size": 1000, "batch_size": 32, "train_freq": 4,
            "gradient_steps": 1},
    "tqc": {"n_envs": 2, "learning_starts": 32, "buffer_size": 1000, "batch_size": 32, "train_freq": 4,
            "gradient_steps": 1},
    "ars": {"n_envs": 4, "n_delta": 2, "n_top": 2},
}  # fmt: skip


@pytest.mark.parametrize("mode", ["force", "gain"])
@pytest.mark.parametrize("algo", ALGOS)
def test_tiny_training_run_saves_a_loadable_agent(tmp_path, algo, mode):
    faults = "curriculum" if algo == "ppo" else "none"
    res = train(algo, mode, faults=faults, timesteps=256, seed=1, out=tmp_path / "run",
                hyperparams=TINY[algo], env_kwargs={"max_episode_steps": 50}, eval_cars=2, eval_freq=128,
                progress=False)  # fmt: skip
    out = res.out
    for f in ("model.zip", "meta.json", "vecnormalize.pkl", "evaluations.npz"):
        assert (out / f).is_file(), f
    meta = json.loads((out / "meta.json").read_text())
    assert meta["algo"] == algo and meta["action_mode"] == mode and meta["seed"] == 1
    assert meta["timesteps"] >= 256 and meta["wall_time_s"] > 0 and 0 < meta["env_time_share"] < 1
    assert meta["env_id"] == (BENCHMARK_ENV_ID if mode == "force" else BENCHMARK_GAIN_ENV_ID)
    agent = agents.load(out)
    kw = agent.env_kwargs
    assert kw["action_mode"] == mode and kw["control_period"] == BENCHMARK_KWARGS["control_period"]
    assert kw["observe"] == "state" and kw["observe_fault"] == (faults == "curriculum")
    if faults == "curriculum":  # the env it was trained on, at the curriculum's end
        assert isinstance(kw["faults"], hg.FaultSampler) and kw["faults"].severity == 1.0
    env = gym.make_vec(agent.env_id, num_envs=3, vectorization_mode="vector_entry_point", **kw)
    obs, _ = env.reset(seed=5)
    actions, _ = agent.predict(obs)
    assert actions.shape == (3, 2) and actions.dtype == np.float32
    assert np.all(np.abs(actions) <= 1) and np.isfinite(actions).all()
    # Deterministic prediction is a pure function of the observation (and, recurrent, the state).
    np.testing.assert_array_equal(actions, agent.predict(obs)[0])
    if algo == "ppo_lstm":  # the LSTM's memory comes back as the state, and is used
        _, state = agent.predict(obs, episode_start=np.ones(3, dtype=bool))
        assert state is not None
        later, _ = agent.predict(obs, state=state, episode_start=np.zeros(3, dtype=bool))
        assert later.shape == (3, 2)


def test_best_model_and_checkpoints_load_with_their_own_statistics(tmp_path):
    """RL Zoo's best_model.zip: the evaluation callback's best, saved with the observation
    statistics of that moment; checkpoints load with theirs; model.zip stays the last."""
    res = train("ppo", "force", timesteps=512, seed=2, out=tmp_path / "run", hyperparams=TINY["ppo"],
                env_kwargs={"max_episode_steps": 50}, eval_cars=2, eval_freq=128, progress=False)  # fmt: skip
    out = res.out
    assert (out / "best_model.zip").is_file() and (out / "best_vecnormalize.pkl").is_file()
    best = res.meta["best_model"]
    curve = np.load(out / "evaluations.npz")
    k = int(np.argmax(curve["results"].mean(axis=1)))
    assert best["timesteps"] == int(curve["timesteps"][k])
    assert best["eval_mean_reward"] == pytest.approx(float(curve["results"][k].mean()))
    agent = agents.load(out / "best_model.zip")
    assert agent.name == "run-best" and agent.env_kwargs == agents.load(out).env_kwargs
    last = agents.load(out)
    env = gym.make_vec(agent.env_id, num_envs=2, vectorization_mode="vector_entry_point", **agent.env_kwargs)
    obs, _ = env.reset(seed=1)
    if k < len(curve["timesteps"]) - 1:  # an earlier best is another policy and other statistics
        assert not np.array_equal(agent.predict(obs)[0], last.predict(obs)[0])
        assert (out / "best_vecnormalize.pkl").read_bytes() != (out / "vecnormalize.pkl").read_bytes()
    ckpt = sorted((out / "checkpoints").glob("model_*_steps.zip"))[0]
    step = ckpt.stem.split("_")[1]
    assert agents.load(ckpt).name == f"run-{step}"
    assert agents.load(ckpt).predict(obs)[0].shape == (2, 2)


def test_agent_refuses_observations_of_another_env(tmp_path):
    res = train("ppo", "force", timesteps=128, out=tmp_path / "r", hyperparams=TINY["ppo"], eval_cars=1,
                progress=False)  # fmt: skip
    agent = agents.load(res.out)
    with pytest.raises(ValueError, match="expects"):
        agent.predict(np.zeros((2, 3), dtype=np.float32))


def test_bad_training_arguments_name_the_field(tmp_path):
    with pytest.raises(ValueError, match="algo"):
        train("dqn", "force", out=tmp_path / "x")
    with pytest.raises(ValueError, match="action_mode"):
        train("ppo", "torque", out=tmp_path / "x")
    with pytest.raises(ValueError, match="faults"):
        train("ppo", "force", faults="sometimes", out=tmp_path / "x")
    with pytest.raises(ValueError, match="exclude_kinds"):
        curriculum_sampler(["wobble"])
    with pytest.raises(ValueError, match="no such"):
        load_hyperparams("ppo", BENCHMARK_ENV_ID, tmp_path / "missing.yml")
    with pytest.raises(ValueError, match="agent"):
        agents.load("no-such-agent")


def test_hyperparameter_files_have_both_benchmark_envs():
    for algo in ALGOS:
        for env_id in (BENCHMARK_ENV_ID, BENCHMARK_GAIN_ENV_ID):
            hp = load_hyperparams(algo, env_id)
            assert hp["n_timesteps"] > 0
            policy = {"ppo_lstm": "MlpLstmPolicy", "ars": "LinearPolicy"}.get(algo, "MlpPolicy")
            assert hp["policy"] == policy


def test_env_kwargs_survive_json():
    sampler = curriculum_sampler(["stuck"])
    sampler.severity = 0.7
    kw = {"faults": sampler, "k_max": (4.0, 2.0), "observe": "state", "reward_weights": {"body_acc": 2.0}}
    back = env_kwargs_from_json(json.loads(json.dumps(env_kwargs_to_json(kw))))
    assert back["faults"].to_dict() == sampler.to_dict() and "stuck" not in back["faults"].kinds
    assert (
        back["k_max"] == (4.0, 2.0)
        and back["observe"] == "state"
        and back["reward_weights"] == {"body_acc": 2.0}
    )
    with pytest.raises(ValueError, match="env kwarg"):
        env_kwargs_to_json({"road": hg.Road.flat()})


def test_training_seeds_never_meet_the_benchmark_seeds():
    from halfcar_gym import scenarios
    from halfcar_gym.training import EVAL_SEED_BASE

    used = {s for name in scenarios.list() for sc in scenarios.load(name) for s in sc.seeds}
    assert max(used) < EVAL_SEED_BASE < TRAIN_SEED_BASE


@pytest.mark.parametrize("name", agents.list())
def test_shipped_agent_loads_predicts_and_records_its_training(name):
    agent = agents.load(name)
    meta = agent.meta
    for key in ("algo", "seed", "timesteps", "wall_time_s", "command", "env_kwargs", "env_id"):
        assert key in meta, key
    # Small files: 700 KiB (the RecurrentPPO agent's LSTM is the largest, 612 KiB; agents/ship.py).
    assert (agent.path / "model.zip").stat().st_size < 700 * 1024
    env = gym.make_vec(agent.env_id, num_envs=4, vectorization_mode="vector_entry_point", **agent.env_kwargs)
    obs, _ = env.reset(seed=11)
    total = np.zeros(4)
    for _ in range(100):
        actions, _ = agent.predict(obs)
        assert actions.shape == (4, *env.single_action_space.shape) and np.isfinite(actions).all()
        obs, reward, *_ = env.step(actions)
        total += reward
    assert np.isfinite(total).all()


def test_at_least_one_agent_ships_per_action_mode():
    modes = {agents.load(n).action_mode for n in agents.list()}
    assert modes == {"force", "gain"}


def test_evaluation_cars_drive_the_same_roads_at_every_evaluation():
    from halfcar_gym.training import _fixed_seed_env_class, make_sb3_env

    env = _fixed_seed_env_class()(make_sb3_env(BENCHMARK_ENV_ID, 3, {"max_episode_steps": 20}, 7), 7)
    zero = np.zeros((3, 2), dtype=np.float32)

    def episode():
        obs = [env.reset()]
        for _ in range(25):  # past the episode end: the autoreset draws must repeat too
            obs.append(env.step(zero)[0])
        return np.array(obs)

    first, second = episode(), episode()
    np.testing.assert_array_equal(first, second)
    # Without the wrapper a second reset is unseeded and moves on to new roads.
    plain = make_sb3_env(BENCHMARK_ENV_ID, 3, {"max_episode_steps": 20}, 7)
    runs = []
    for _ in range(2):
        plain.reset()
        runs.append([plain.step(zero)[0] for _ in range(5)][-1])
    np.testing.assert_array_equal(runs[0], first[5])
    assert not np.array_equal(runs[0], runs[1])


def test_the_same_run_twice_in_one_process_is_the_same_model(tmp_path):
    """The learner's thread count is set before the model is built (its orthogonal initialisation
    depends on it), so a run repeated in the same process gives the same weights."""
    import torch as th
    from stable_baselines3 import PPO

    th.set_num_threads(2)  # as a fresh process on a 2-core machine starts
    runs = [train("ppo", "force", timesteps=128, seed=3, out=tmp_path / f"r{i}", hyperparams=TINY["ppo"],
                  eval_cars=1, threads=1, progress=False).out for i in (0, 1)]  # fmt: skip
    a, b = (PPO.load(r / "model.zip").policy.state_dict() for r in runs)
    assert all(th.equal(a[k], b[k]) for k in a)
