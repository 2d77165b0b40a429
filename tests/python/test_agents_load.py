"""agents.load: halfcar-gym runs and RL Zoo runs, mixes in the benchmark, and clear errors naming the
file for every damaged or missing piece."""

from __future__ import annotations

import json
import pickle
import re
import shutil
import sys
from collections import OrderedDict
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from halfcar_gym import agents
from halfcar_gym._registration import BENCHMARK_ENV_ID

pytest.importorskip("stable_baselines3")
yaml = pytest.importorskip("yaml")

from halfcar_gym.training import learner_threads, train  # noqa: E402

ZOO_ENV = BENCHMARK_ENV_ID.replace("/", "-")  # RL Zoo's folder and file name of the env id
ZOO_DATA = Path(__file__).parent / "data" / "rl_zoo3-run"
TINY = {"n_envs": 2, "n_steps": 64, "batch_size": 64, "n_epochs": 1}


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """A tiny halfcar-gym training run (healthy, observe='state')."""
    out = tmp_path_factory.mktemp("runs") / "ppo-tiny"
    train("ppo", "force", timesteps=100, out=out, hyperparams=TINY, eval_cars=1, progress=False)
    return out


def test_training_record_says_what_was_asked_and_what_ran(run):
    meta = json.loads((run / "meta.json").read_text())
    # 100 asked; PPO stops after whole rollouts of n_steps x n_envs = 128 steps.
    assert meta["timesteps_requested"] == 100 and meta["hyperparams"]["n_timesteps"] == 100
    assert meta["timesteps"] == 128
    assert meta["tensorboard_log"] == str(run / "tb") and (run / "tb").is_dir()
    assert (meta["torch_threads"], meta["torch_threads_from"]) == learner_threads()


def test_the_learner_takes_one_thread_unless_told(monkeypatch):
    monkeypatch.delenv("OMP_NUM_THREADS", raising=False)
    assert learner_threads() == (1, "the default, one per run")
    assert learner_threads(3) == (3, "as asked")
    monkeypatch.setenv("OMP_NUM_THREADS", "2")
    assert learner_threads() == (2, "from OMP_NUM_THREADS")
    assert learner_threads(1) == (1, "as asked")
    monkeypatch.setenv("OMP_NUM_THREADS", "lots")
    assert learner_threads() == (1, "the default, one per run")
    for bad in (0, -2, 1.5, True, "2"):
        with pytest.raises(ValueError, match="threads"):
            learner_threads(bad)


def test_progress_bar_counts_to_the_steps_that_run(tmp_path, capsys):
    train(
        "ppo",
        "force",
        timesteps=100,
        out=tmp_path / "r",
        hyperparams=TINY,
        eval_cars=1,
        eval_freq=64,
        progress=True,
    )
    err = capsys.readouterr().err
    assert "128/128" in err and "cost/step" in err
    assert re.search(r"\d/100\b", err) is None  # the bar's total is the steps that run, not the ask


def _zoo_run(src, root, *, normalize=True, env_kwargs=None):
    """The folder RL Zoo's ExperimentManager writes (logs/<algo>/<env>_<n>/), from a run's files:
    <env>.zip, <env>/vecnormalize.pkl, and config.yml and args.yml dumped as RL Zoo dumps them
    (yaml.dump of OrderedDicts)."""
    folder = root / "logs" / "ppo" / f"{ZOO_ENV}_1"
    params = folder / ZOO_ENV
    params.mkdir(parents=True)
    shutil.copyfile(src / "model.zip", folder / f"{ZOO_ENV}.zip")
    shutil.copyfile(src / "model.zip", folder / "best_model.zip")
    if normalize:
        shutil.copyfile(src / "vecnormalize.pkl", params / "vecnormalize.pkl")
    hp = json.loads((src / "meta.json").read_text())["hyperparams"]
    config = {k: v for k, v in hp.items() if k != "normalize"}
    config["normalize"] = "{'norm_obs': True, 'norm_reward': True}" if normalize else False
    (params / "config.yml").write_text(yaml.dump(OrderedDict(sorted(config.items()))))
    args = OrderedDict(
        [("algo", "ppo"), ("env", BENCHMARK_ENV_ID), ("env_kwargs", env_kwargs or {"observe": "state"}),
         ("seed", 7), ("n_timesteps", 128), ("gym_packages", ["halfcar_gym"])]
    )  # fmt: skip
    (params / "args.yml").write_text(yaml.dump(args))
    return folder


def _obs(agent, n=3, seed=11):
    env = gym.make_vec(agent.env_id, num_envs=n, vectorization_mode="vector_entry_point", **agent.env_kwargs)
    obs, _ = env.reset(seed=seed)
    env.close()
    return obs


def test_rl_zoo_run_folder_loads_and_acts_like_the_same_model(run, tmp_path):
    folder = _zoo_run(run, tmp_path)
    assert "!!python/object/apply:collections.OrderedDict" in (folder / ZOO_ENV / "args.yml").read_text()
    mine, zoo = agents.load(run), agents.load(folder)
    assert zoo.env_id == BENCHMARK_ENV_ID and zoo.action_mode == "force" and zoo.meta["seed"] == 7
    assert zoo.meta["algo"] == "ppo" and zoo.meta["trained_with"] == "rl_zoo3"
    kw = zoo.env_kwargs
    assert kw["observe"] == "state"
    assert kw["control_period"] == gym.spec(BENCHMARK_ENV_ID).kwargs["control_period"]
    obs = _obs(mine)
    np.testing.assert_array_equal(zoo.predict(obs)[0], mine.predict(obs)[0])
    # Its best_model.zip (or a checkpoint) with the run's settings.
    best = agents.load(folder / "best_model.zip")
    np.testing.assert_array_equal(best.predict(obs)[0], mine.predict(obs)[0])
    # A checkpoint goes with the statistics saved beside it (RL Zoo's names), else the run's.
    shutil.copyfile(run / "model.zip", folder / "rl_model_64_steps.zip")
    assert agents.load(folder / "rl_model_64_steps.zip")._norm is not None
    other = ZOO_DATA / "ppo" / f"{ZOO_ENV}_1" / ZOO_ENV / "vecnormalize.pkl"  # another run's statistics
    shutil.copyfile(other, folder / "rl_model_vecnormalize_64_steps.pkl")
    checkpoint = agents.load(folder / "rl_model_64_steps.zip")
    expected = pickle.loads(other.read_bytes()).obs_rms.mean
    assert not np.allclose(expected, zoo._norm.obs_rms.mean)
    np.testing.assert_array_equal(checkpoint._norm.obs_rms.mean, expected)
    # A copy (Ray tasks pickle agents) acts the same.
    np.testing.assert_array_equal(pickle.loads(pickle.dumps(zoo)).predict(obs)[0], mine.predict(obs)[0])


def test_a_real_rl_zoo_run_loads_without_rl_zoo3_and_benchmarks(tmp_path):
    """tests/python/data/rl_zoo3-run: written by rl_zoo3 2.9.2 (its command.txt), 8192 steps. Its
    model.zip pickles RL Zoo's learning-rate schedule, a function of rl_zoo3 (not installed here)."""
    from halfcar_gym.benchmark import agent_entries

    shutil.copytree(ZOO_DATA, tmp_path / "logs")
    folder = tmp_path / "logs" / "ppo" / f"{ZOO_ENV}_1"
    assert b"rl_zoo3" in (folder / f"{ZOO_ENV}.zip").read_bytes()
    agent = agents.load(folder)
    assert agent.name == f"ppo/{ZOO_ENV}_1" and agent.meta["seed"] == 3 and agent.meta["timesteps"] == 8192
    assert agent.meta["normalize"] == {"norm_obs": True, "norm_reward": True}
    assert agent.env_kwargs["observe"] == "state"
    obs = _obs(agent)
    actions, _ = agent.predict(obs)
    assert actions.shape == (3, 2) and np.isfinite(actions).all()
    best = agents.load(folder / "best_model.zip")
    assert best.meta["timesteps"] == 4096 and best.predict(obs)[0].shape == (3, 2)
    entries, failed = agent_entries(f"{folder}")
    assert failed == {} and [e.label for e in entries] == [f"ppo/{ZOO_ENV}_1"]


def test_a_run_without_its_normalisation_statistics_is_refused(run, tmp_path):
    folder = _zoo_run(run, tmp_path, normalize=True)
    (folder / ZOO_ENV / "vecnormalize.pkl").unlink()
    with pytest.raises(ValueError, match=r"vecnormalize\.pkl.*is missing"):
        agents.load(folder)
    mine = tmp_path / "mine"
    shutil.copytree(run, mine)
    (mine / "vecnormalize.pkl").unlink()
    with pytest.raises(ValueError, match=r"mine/vecnormalize\.pkl' is missing"):
        agents.load(mine)


def _truncate(path: Path, share: float) -> None:
    data = path.read_bytes()
    path.write_bytes(data[: int(len(data) * share)])


def _set_algo(path: Path, algo: str) -> None:
    meta = json.loads(path.read_text())
    path.write_text(json.dumps({**meta, "algo": algo}))


@pytest.mark.parametrize(
    "damage, file, match",
    [
        (lambda p: (p / "vecnormalize.pkl").write_bytes(pickle.dumps(3)), "vecnormalize.pkl", "holds a int"),
        (lambda p: (p / "vecnormalize.pkl").write_bytes(b"\x80\x04junk"), "vecnormalize.pkl",
         "not a readable"),
        (lambda p: (p / "model.zip").write_bytes((p / "model.zip").read_bytes()[:500]), "model.zip",
         "not a whole zip archive"),
        (lambda p: _truncate(p / "model.zip", 0.5), "model.zip", "truncated"),
        (lambda p: _truncate(p / "model.zip", 0.999), "model.zip", "truncated"),
        (lambda p: _set_algo(p / "meta.json", "sac"), "model.zip", "the training record says algo 'sac'"),
        (lambda p: (p / "meta.json").write_text("[]"), "meta.json", "expected a JSON object"),
        (lambda p: (p / "meta.json").write_text("{not json"), "meta.json", "not a readable JSON"),
        (lambda p: (p / "meta.json").write_text(json.dumps({"algo": "ppo", "env_kwargs": {}})), "meta.json",
         "'env_id' is missing"),
        (lambda p: (p / "meta.json").write_text(json.dumps({"env_id": BENCHMARK_ENV_ID, "env_kwargs": {}})),
         "meta.json", "'algo' is missing"),
    ],
)  # fmt: skip
def test_damaged_run_files_give_errors_naming_the_file(run, tmp_path, damage, file, match):
    bad = tmp_path / "bad"
    shutil.copytree(run, bad)
    damage(bad)
    with pytest.raises(ValueError, match=match) as e:
        agents.load(bad)
    assert str(bad / file) in str(e.value)


def test_rl_zoo_args_without_env_or_with_python_objects_are_refused(run, tmp_path):
    folder = _zoo_run(run, tmp_path)
    args = folder / ZOO_ENV / "args.yml"
    args.write_text(yaml.dump(OrderedDict([("algo", "ppo")])))
    with pytest.raises(ValueError, match=r"args\.yml: no 'env'"):
        agents.load(folder)
    args.write_text("!!python/object/apply:os.system ['true']\n")
    with pytest.raises(ValueError, match=r"args\.yml: not an RL Zoo YAML"):
        agents.load(folder)


def test_load_without_stable_baselines3_says_what_to_install(run, monkeypatch):
    for mod in [m for m in sys.modules if m == "stable_baselines3" or m.startswith("stable_baselines3.")]:
        monkeypatch.delitem(sys.modules, mod)
    monkeypatch.setitem(sys.modules, "stable_baselines3", None)
    with pytest.raises(ModuleNotFoundError, match=r"pip install 'halfcar-gym\[rl\]'"):
        agents.load(run)


def test_benchmark_agents_mix_all_with_run_folders(run, tmp_path):
    from halfcar_gym.benchmark import agent_entries

    folder = _zoo_run(run, tmp_path)
    entries, failed = agent_entries(f"all,{run},{folder}")
    labels = [e.label for e in entries]
    assert failed == {}
    assert labels == [*agents.list(), run.name, f"ppo/{folder.name}"]
    # The same agent named twice is benchmarked once; 'none' among names adds nothing.
    entries, _ = agent_entries([str(run), str(run), "none"])
    assert [e.label for e in entries] == [run.name]
    with pytest.raises(ValueError, match="no-such-agent"):
        agent_entries("all,no-such-agent")


def test_a_gain_run_records_its_resolved_gain_range(tmp_path):
    """k_max's default is derived from the control period: the record keeps the value it ran with
    (and damper_cancel_max with gains_damper), so the agent's env survives a change of default."""
    out = tmp_path / "gain"
    kw = {"gain_schedule": "gains_damper"}
    train("ppo", "gain", timesteps=100, out=out, env_kwargs=kw, hyperparams=TINY, eval_cars=1, progress=False)
    recorded = json.loads((out / "meta.json").read_text())["env_kwargs"]
    assert recorded["k_max"] == [2.4, 2.4] and recorded["damper_cancel_max"] == 1.0
    assert agents.load(out).env_kwargs["k_max"] == (2.4, 2.4)
