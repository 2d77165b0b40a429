"""Scale-out on a local Ray of 2 CPUs: the Ray executor gives the local executor's numbers, RLlib
samples from the native vector env, and a Tune sweep of two tiny trials completes."""

import csv
import os
import re
from dataclasses import replace

import numpy as np
import pytest

ray = pytest.importorskip("ray")
pytest.importorskip("ray.rllib")
pytest.importorskip("matplotlib")

from halfcar_gym import cli, scenarios, tuning  # noqa: E402
from halfcar_gym import evaluate as ev  # noqa: E402
from halfcar_gym.executor import LocalExecutor, RayExecutor, chunks, get_executor  # noqa: E402

# Ray and RLlib warn about their own deprecations and resources at import and start-up.
pytestmark = [
    pytest.mark.filterwarnings("ignore::DeprecationWarning"),
    pytest.mark.filterwarnings("ignore::FutureWarning"),
    pytest.mark.filterwarnings("ignore::UserWarning"),
    pytest.mark.filterwarnings("ignore::ResourceWarning"),
    pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning"),
]


@pytest.fixture(scope="module")
def local_ray():
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    os.environ.pop("RAY_ADDRESS", None)
    ray.init(num_cpus=2, include_dashboard=False, logging_level="WARNING")
    yield
    ray.shutdown()


def test_chunks_and_executor_names():
    assert chunks(list(range(7)), 3) == [[0, 1, 2], [3, 4], [5, 6]]
    assert chunks([1, 2], 5) == [[1], [2]]
    assert isinstance(get_executor(None), LocalExecutor)
    with pytest.raises(ValueError, match="executor"):
        get_executor("dask")
    with pytest.raises(ValueError, match="threads_per_task"):
        RayExecutor(threads_per_task=0)


def test_rllib_runner_seeds_are_disjoint_blocks_of_cars():
    from halfcar_gym import rllib
    from halfcar_gym.envs import HalfCarEnv

    env = rllib.env_creator({"num_envs": 4, "seed": 2})
    assert env.car_seed(2) == 3_000_000 and env.car_seed(2 + 3) == 3_000_000 + 3 * 4  # runners 0, 3
    assert env.car_seed(2 + 1_000_000 + 1) == 500_000 + 4  # evaluation runner 1
    env.reset(seed=2 + 1)
    seeds = [int(r.bit_generator.seed_seq.entropy) for r in env.unwrapped._engine.car_rngs]
    assert seeds == [3_000_004, 3_000_005, 3_000_006, 3_000_007]
    env.close()
    single = rllib.env_creator({"seed": 0, "action_mode": "gain"})
    assert isinstance(single, HalfCarEnv) and single.action_space.shape == (2,)


def _csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_benchmark_quick_ray_equals_local(local_ray, tmp_path):
    args = ["benchmark", "--quick", "--duration", "1", "--periods", "0.01", "--no-figures", "--no-progress",
            "--policies", "passive,lqr,rbf_fosmc_ftc,rbf_gain,const_gain",
            "--agents", "ppo-force-road-curriculum,ppo-gain-healthy"]  # fmt: skip
    assert cli.main([*args, "--out", str(tmp_path / "local")]) == 0
    assert cli.main([*args, "--out", str(tmp_path / "ray"), "--executor", "ray"]) == 0
    local, remote = _csv(tmp_path / "local" / "benchmark.csv"), _csv(tmp_path / "ray" / "benchmark.csv")
    assert len(local) > 100 and local == remote
    assert {r["policy"] for r in local} >= {"passive", "ppo-force-road-curriculum", "rbf_gain"}

    def summary(run):  # all but the wall time
        return re.sub(r"[0-9.]+ s wall", "", (tmp_path / run / "summary.md").read_text())

    assert summary("local") == summary("ray")
    assert ray.is_initialized()  # an executor leaves a Ray it did not start running


def test_tuning_and_paper_tables_ray_equal_local(local_ray):
    ex = RayExecutor()
    assert ex.workers == 2 and ex.threads_per_task == 1
    lo = np.array([b[0] for b in tuning.BOUNDS.values()])
    hi = np.array([b[1] for b in tuning.BOUNDS.values()])
    X = lo + np.random.default_rng(3).random((5, len(lo))) * (hi - lo)
    kw = {"seeds": (900, 901), "duration": 1.0}
    assert np.array_equal(tuning.objective("psftc", **kw)(X), tuning.objective("psftc", executor=ex, **kw)(X))
    healthy = [replace(s, duration=1.0) for s in scenarios.load("paper-healthy")]
    pols = {"SMC": {"controller": "smc"}, "FRSMC": {"controller": "rbf_fosmc"}}
    a = ev.evaluate(pols, healthy, seeds=[0, 1, 2], baseline="SMC")
    b = ev.evaluate(pols, healthy, seeds=[0, 1, 2], baseline="SMC", executor=ex)
    assert a.runs == b.runs and len(a.runs) == 6
    ra = tuning.tune("gasmc", pop_size=6, generations=2, seeds=(900,), duration=0.5)
    rb = tuning.tune("gasmc", pop_size=6, generations=2, seeds=(900,), duration=0.5, executor=ex)
    assert (ra.params, ra.objective, ra.evaluated) == (rb.params, rb.objective, rb.evaluated)


def test_rllib_iteration_samples_the_native_vector_env(local_ray):
    from halfcar_gym import rllib
    from halfcar_gym.envs import HalfCarVectorEnv

    config = (
        rllib.ppo_config(
            num_env_runners=2,
            num_envs_per_env_runner=8,
            seed=3,
            references=("passive",),
            evaluation_interval=1,
        )
        .training(train_batch_size_per_learner=512, minibatch_size=256, num_epochs=1)
        .env_runners(rollout_fragment_length=32)
    )
    algo = config.build_algo()
    try:
        result = algo.train()
        assert result["env_runners"]["num_env_steps_sampled_lifetime"] >= 512

        def inspect(runner):
            env = runner.env.unwrapped
            return (
                type(env).__name__,
                runner.num_envs,
                int(env._engine.car_rngs[0].bit_generator.seed_seq.entropy),
            )

        seen = algo.env_runner_group.foreach_env_runner(inspect, local_env_runner=False)
        assert sorted(seen) == [
            (HalfCarVectorEnv.__name__, 8, 4_000_000 + 8),
            (HalfCarVectorEnv.__name__, 8, 4_000_000 + 16),
        ]
        figures = result[rllib.EVAL_KEY]
        assert figures["passive"]["cost_passive"] == 1.0 and figures["policy"]["cost"] > 0
        policy = rllib.RLlibPolicy(algo)
        dim = policy.module.observation_space.shape[0]
        actions, _ = policy.predict(np.zeros((3, dim), dtype=np.float32))
        assert actions.shape == (3, 2) and np.all(np.abs(actions) <= 1)
    finally:
        algo.stop()
    with pytest.raises(ValueError, match="num_envs_per_env_runner"):
        rllib.ppo_config(num_envs_per_env_runner=0)
    with pytest.raises(ValueError, match="action_mode"):
        rllib.ppo_config(action_mode="torque")


def test_rllib_sac_trains_and_predicts(local_ray):
    from halfcar_gym import rllib

    config = (
        rllib.sac_config(num_env_runners=1, num_envs_per_env_runner=4, action_mode="gain")
        .env_runners(rollout_fragment_length=8)
        .training(num_steps_sampled_before_learning_starts=32)
    )
    algo = config.build_algo()
    try:
        for _ in range(2):
            result = algo.train()
        assert result["env_runners"]["num_env_steps_sampled_lifetime"] >= 64
        policy = rllib.RLlibPolicy(algo)
        obs = np.random.default_rng(0).normal(size=(5, policy.module.observation_space.shape[0]))
        a, _ = policy.predict(obs)
        b, _ = policy.predict(obs)
        assert a.shape == (5, 2) and np.all(np.abs(a) <= 1) and np.array_equal(a, b)
    finally:
        algo.stop()


def test_tune_sweep_of_two_tiny_trials(local_ray, tmp_path):
    from halfcar_gym import sweep

    result = sweep.sweep(
        ["ppo"], ["force"], ["none", "curriculum"], [0], out=tmp_path / "sw", timesteps=128,
        hyperparams={"n_envs": 2, "n_steps": 64, "batch_size": 64, "n_epochs": 1},
        env_kwargs={"max_episode_steps": 50}, eval_cars=1, eval_freq=128, duration=0.5,
        benchmark_suites=["paper-healthy"], references=["passive"],
    )  # fmt: skip
    assert [r["trial"] for r in result.rows] == ["ppo-force-none-s0", "ppo-force-curriculum-s0"]
    for r in result.rows:
        assert r["timesteps"] >= 128 and r["cost"] > 0 and 0.5 < r["cost_passive"] < 2
        assert (tmp_path / "sw" / "trials" / r["trial"] / "model.zip").is_file()
    assert len(_csv(tmp_path / "sw" / "sweep.csv")) == 2
    labels = set(result.benchmark.labels(0.01))
    assert {"passive", "ppo-force-none-s0", "ppo-force-curriculum-s0"} <= labels
    with pytest.raises(ValueError, match="faults"):
        sweep.sweep(faults=["sometimes"], out=tmp_path / "x")


def test_sweep_command_rejects_bad_input_before_starting_ray(capsys, tmp_path):
    assert cli.main(["sweep", "--seeds", "0,x", "--out", str(tmp_path)]) == 2
    assert "--seeds" in capsys.readouterr().err
    assert cli.main(["sweep", "--algos", "dqn", "--out", str(tmp_path)]) == 2
    assert "algos" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        cli.main(["benchmark", "--executor", "dask"])
    assert "invalid choice: 'dask'" in capsys.readouterr().err
