"""The SBX (JAX) learner: halfcar-gym train --backend sbx, its saved runs, their loading and
benchmarking, the translation of the YAML's torch policy_kwargs, and the errors."""

from __future__ import annotations

import json
import sys

import gymnasium as gym
import numpy as np
import pytest

from halfcar_gym import agents, benchmark, cli
from halfcar_gym.training import algorithm_class, sbx_policy_kwargs, train

# No skip: the sbx extra is in the Makefile's EXTRAS, so make test and CI have it.

# Tiny settings: a few hundred env steps; most of the time is JAX compiling the updates once.
TINY = {
    "ppo": {"n_envs": 2, "n_steps": 64, "batch_size": 64, "n_epochs": 1},
    # The shipped sac.yml's gSDE log_std_init has no SBX equivalent (test below): net_arch only.
    "sac": {"n_envs": 2, "learning_starts": 32, "buffer_size": 1000, "batch_size": 32, "train_freq": 4,
            "gradient_steps": 1, "policy_kwargs": "dict(net_arch=[64, 64])"},
}  # fmt: skip


@pytest.fixture(scope="module", params=["ppo", "sac"])
def sbx_run(request, tmp_path_factory):
    algo = request.param
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("PJRT_NPROC", "1")  # train sets XLA's threads there: restored afterwards
        res = train(algo, "force", timesteps=256, seed=1, out=tmp_path_factory.mktemp(f"sbx-{algo}"),
                    hyperparams=TINY[algo], env_kwargs={"max_episode_steps": 50}, eval_cars=2,
                    eval_freq=256, checkpoints=1, threads=1, progress=False, backend="sbx")  # fmt: skip
    return algo, res.out


def _observations(agent, n=3):
    """Observations of n cars a few random steps after a reset (cars at rest all look alike)."""
    env = gym.make_vec(agent.env_id, num_envs=n, vectorization_mode="vector_entry_point", **agent.env_kwargs)
    obs, _ = env.reset(seed=5)
    rng = np.random.default_rng(0)
    for _ in range(5):
        obs, *_ = env.step(rng.uniform(-1, 1, (n, 2)).astype(np.float32))
    space = env.single_action_space
    env.close()
    return obs, space


def test_sbx_run_records_its_backend_and_loads_with_sbx(sbx_run):
    algo, out = sbx_run
    meta = json.loads((out / "meta.json").read_text())
    assert meta["algo"] == algo and meta["backend"] == "sbx" and meta["xla_threads"] == 1
    assert meta["timesteps"] >= 256 and "sbx-rl" in meta["versions"] and "jax" in meta["versions"]
    agent = agents.load(out)
    assert isinstance(agent.model, algorithm_class(algo, "sbx"))
    obs, space = _observations(agent)
    actions, _ = agent.predict(obs)
    assert actions.shape == (3, 2) and actions.dtype == np.float32 and np.isfinite(actions).all()
    assert all(space.contains(a) for a in actions)
    # Deterministic actions are a function of the saved run: the same from a second load.
    np.testing.assert_array_equal(actions, agents.load(out).predict(obs)[0])
    np.testing.assert_array_equal(actions, agent.predict(obs)[0])


def test_benchmark_scores_an_sbx_run(sbx_run):
    _, out = sbx_run
    period = agents.load(out).env_kwargs["control_period"]
    result = benchmark.run(["paper-healthy"], periods=[period], seeds=[0], duration=0.2, policies=["passive"],
                           agents=[str(out)], series=False, progress=False)  # fmt: skip
    costs = [r["cost"] for r in result.runs if r["policy"] == out.name]
    assert len(costs) == 1 and np.isfinite(costs[0]) and costs[0] > 0


def test_runs_without_a_backend_key_load_with_sb3():
    from stable_baselines3.common.base_class import BaseAlgorithm

    name = agents.list()[0]
    agent = agents.load(name)
    assert "backend" not in agent.meta and isinstance(agent.model, BaseAlgorithm)
    assert not type(agent.model).__module__.startswith("sbx")


def test_policy_kwargs_are_translated():
    import flax.linen
    from torch import nn

    ppo = {
        "log_std_init": -2,
        "ortho_init": True,
        "activation_fn": nn.Tanh,
        "net_arch": {"pi": [64], "vf": [64]},
    }
    assert sbx_policy_kwargs("ppo", ppo) == {**ppo, "activation_fn": flax.linen.tanh}
    assert sbx_policy_kwargs("td3", {"activation_fn": nn.ReLU})["activation_fn"] is flax.linen.relu
    # TQC's gSDE log_std_init without use_sde: unused by SB3 too, so left out.
    tqc = {"log_std_init": -3, "net_arch": [64, 64], "n_quantiles": 25}
    assert sbx_policy_kwargs("tqc", tqc) == {"net_arch": [64, 64], "n_quantiles": 25}


@pytest.mark.parametrize(
    ("algo", "policy_kwargs", "key"),
    [
        ("ppo", "dict(net_arch=[64], full_std=True)", "full_std"),
        ("ppo", "dict(activation_fn=nn.GELU)", "activation_fn"),
        ("td3", "dict(net_arch=[64], optimizer_kwargs=dict(eps=1e-5))", "optimizer_kwargs"),
        ("sac", None, "log_std_init"),  # the shipped sac.yml: gSDE (use_sde) with log_std_init
    ],
)
def test_untranslatable_policy_kwargs_name_the_key(tmp_path, monkeypatch, algo, policy_kwargs, key):
    monkeypatch.setenv("PJRT_NPROC", "1")
    hp = {} if policy_kwargs is None else {"policy_kwargs": policy_kwargs}
    with pytest.raises(ValueError, match=rf"policy_kwargs {key} = "):
        train(algo, "force", out=tmp_path / "x", hyperparams=hp, progress=False, backend="sbx")
    assert not (tmp_path / "x").exists()


def test_bad_backend_and_algorithm_name_the_field(tmp_path, monkeypatch):
    monkeypatch.setenv("PJRT_NPROC", "1")
    with pytest.raises(ValueError, match=r"backend = 'sbx'.*'ppo_lstm'.*\['ppo', 'sac', 'td3', 'tqc'\]"):
        train("ppo_lstm", "force", out=tmp_path / "x", progress=False, backend="sbx")
    with pytest.raises(ValueError, match=r"backend = 'bogus': expected one of \['sb3', 'sbx'\]"):
        train("ppo", "force", out=tmp_path / "x", progress=False, backend="bogus")


def test_missing_sbx_gives_the_install_hint(sbx_run, tmp_path, monkeypatch, capsys):
    _, out = sbx_run
    monkeypatch.setitem(sys.modules, "sbx", None)  # import sbx now raises ModuleNotFoundError
    monkeypatch.setenv("PJRT_NPROC", "1")
    with pytest.raises(ModuleNotFoundError, match=r"pip install 'halfcar-gym\[sbx\]'"):
        agents.load(out)
    assert cli.main(["train", "--algo", "ppo", "--backend", "sbx", "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert "pip install 'halfcar-gym[sbx]'" in err and "[rl,bench]" not in err


def test_train_command_passes_the_backend(monkeypatch, tmp_path, capsys):
    from halfcar_gym import training

    seen = {}

    def fake_train(algo, action_mode, **kw):
        seen.update(algo=algo, **kw)
        return training.TrainResult(out=tmp_path, meta={"wall_time_s": 1.0, "timesteps": 10})

    monkeypatch.setattr(training, "train", fake_train)
    assert (
        cli.main(["train", "--algo", "sac", "--backend", "sbx", "--out", str(tmp_path), "--no-progress"]) == 0
    )
    assert seen["algo"] == "sac" and seen["backend"] == "sbx"
    assert "trained sac with sbx" in capsys.readouterr().out
    assert cli.main(["train", "--algo", "ppo", "--out", str(tmp_path), "--no-progress"]) == 0
    assert seen["backend"] == "sb3"
    with pytest.raises(SystemExit) as e:
        cli.main(["train", "--algo", "ppo", "--backend", "jax"])
    assert e.value.code == 2 and "invalid choice: 'jax'" in capsys.readouterr().err
