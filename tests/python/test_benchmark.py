"""The benchmark (halfcar_gym.benchmark) on a reduced setting, and the two simple baselines of
halfcar_gym.policies it adds (SkyhookPolicy, ConstantGainPolicy)."""

import csv
import io
import math
from dataclasses import replace

import gymnasium as gym
import numpy as np
import pytest

import halfcar_gym as hg
from halfcar_gym import benchmark
from halfcar_gym import evaluate as ev
from halfcar_gym._registration import BENCHMARK_ENV_ID, BENCHMARK_GAIN_ENV_ID
from halfcar_gym.policies import ConstantGainPolicy, SkyhookPolicy

pytest.importorskip("matplotlib")

PNG = b"\x89PNG\r\n\x1a\n"


class ZeroAgent:
    """A stand-in for a shipped agent (halfcar_gym.agents.Agent's interface): zero force, so its
    cost must equal passive's; it checks that it sees the observation of its own env."""

    def __init__(self, path, period=0.002):
        self.name = "fake-zero"
        self.path = path
        self.env_id = BENCHMARK_ENV_ID
        self.meta = {"algo": "fake", "seed": 0, "timesteps": 0, "wall_time_s": 0.0, "env_id": self.env_id}
        self.period = period
        self.shapes = set()

    @property
    def env_kwargs(self):
        # A training reward different from the benchmark's: the benchmark must override it.
        return {
            "action_mode": "force",
            "control_period": self.period,
            "observe": "state",
            "max_episode_steps": 2500,
            "reward_weights": {"body_acc": 7.0},
        }

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = np.asarray(observation)
        self.shapes.add(obs.shape[-1])
        return np.zeros((*obs.shape[:-1], 2), dtype=np.float32), state


def _hand_cost(sc, seeds, period, action=(0.0, 0.0), mode="force"):
    """Mean over the seeds of the mean −reward per control period of the registered benchmark env
    (its own reward weights), by hand."""
    kw = sc.env_kwargs(period)
    env_id = BENCHMARK_GAIN_ENV_ID if mode == "gain" else BENCHMARK_ENV_ID
    env = gym.make_vec(env_id, num_envs=len(seeds), vectorization_mode="vector_entry_point", **kw)
    env.reset(seed=seeds[0])
    total = np.zeros(len(seeds))
    a = np.tile(np.asarray(action, dtype=np.float32), (len(seeds), 1))
    for _ in range(kw["max_episode_steps"]):
        _, r, term, trunc, _ = env.step(a)
        total -= r
    assert trunc.all() and not term.any()
    env.close()
    return float(np.mean(total / kw["max_episode_steps"]))


def test_run_writes_tables_csv_and_figures(tmp_path):
    run_dir = tmp_path / "agent"
    run_dir.mkdir()
    np.savez(
        run_dir / "evaluations.npz",
        timesteps=np.array([100, 200, 300]),
        results=-np.array([[1.0, 1.2], [0.8, 0.9], [0.6, 0.7]]),
    )
    agent = ZeroAgent(run_dir)
    policies = ["passive", "skyhook", "rbf_fosmc_ftc", "rbf_gain", "const_gain", "const_gain_damper"]
    result = benchmark.run(
        ["paper-fault"],
        periods=[0.002, 0.01],
        seeds=[0, 1],
        duration=1.0,
        policies=policies,
        agents=[agent],
        const_gain_grid_size=2,
        cache_dir=tmp_path,
        progress=False,
    )
    out = tmp_path / "out"
    paths = benchmark.write(result, out)
    assert agent.shapes == {15}  # observe="state" of its own env_kwargs

    rows = list(csv.DictReader(io.StringIO((out / "benchmark.csv").read_text())))
    assert list(rows[0]) == list(benchmark.CSV_COLUMNS)
    main = [r for r in rows if float(r["period"]) == 0.002]
    labels = {r["policy"] for r in main}
    const = next(lab for lab in labels if lab.startswith("const_gain(") and lab.count(",") == 1)
    damper = next(lab for lab in labels if lab.startswith("const_gain(") and lab.count(",") == 3)
    assert labels == {"passive", "skyhook", "rbf_fosmc_ftc", "rbf_gain", const, damper, "fake-zero"}
    for label in labels:
        for m in benchmark.METRICS:
            assert sum(r["policy"] == label and r["metric"] == m for r in main) == 1, (label, m)
    # The agent runs at its own period only.
    assert "fake-zero" not in {r["policy"] for r in rows if float(r["period"]) == 0.01}
    assert ("fake-zero", 0.01) in result.not_run
    assert "not run" in result.markdown(0.01, "paper-fault") and "not run" not in result.markdown(
        0.002, "paper-fault"
    )

    for r in main:
        if r["policy"] == "rbf_fosmc_ftc" and r["change_pct"] != "":
            assert float(r["change_pct"]) == 0.0
        if r["metric"] == "cost":
            assert math.isfinite(float(r["mean"])) and int(r["n"]) == 2
    assert result.value("rbf_fosmc_ftc", "body_acc", 0.002, "paper-fault", column="change_pct") == 0.0
    assert result.value("passive", "cost", 0.002, "paper-fault", column="ratio_passive") == 1.0

    # Independent check: passive's cost is the mean −reward of zero actions, by hand.
    sc = replace(hg.scenarios.load("paper-fault")[0], duration=1.0)
    for period in (0.002, 0.01):
        want = _hand_cost(sc, [0, 1], period)
        assert result.value("passive", "cost", period, "paper-fault") == pytest.approx(want, rel=1e-12)
    # The zero agent is passive in its own env, with the benchmark's reward (not its training one).
    assert result.value("fake-zero", "cost", 0.002, "paper-fault") == pytest.approx(
        result.value("passive", "cost", 0.002, "paper-fault"), rel=1e-12
    )
    # The chosen constants are rows of their own, with the search cached.
    gains = result.const_gain[0.002]["const_gain"]["best"]
    assert len(gains) == 2 and len(result.const_gain[0.002]["const_gain_damper"]["best"]) == 4
    assert result.value(const, "cost", 0.002, "paper-fault") == pytest.approx(
        _hand_cost(sc, [0, 1], 0.002, gains, "gain"), rel=1e-12
    )
    cache = tmp_path / "const_gain_choice.json"
    assert cache.is_file()
    again = benchmark.const_gain_choice("gains", 0.002, result.suites, levels=2, cache=cache)
    assert again["cached"] and again["best"] == gains

    md = (out / "summary.md").read_text()
    assert (
        "| policy | mode | body_acc (m/s²)" in md and "cost / passive" in md and "| fake-zero | force |" in md
    )
    for name in [
        "pareto_paper-fault_2ms.png",
        "bars_paper-fault_2ms.png",
        "pareto_paper-fault_10ms.png",
        "timeseries.png",
        "learning_curves.png",
        "table_paper-fault_2ms.md",
    ]:
        assert out / name in paths, name
        if name.endswith(".png"):
            assert (out / name).read_bytes()[:8] == PNG, name
    assert set(result.series) == {"passive", "rbf_fosmc_ftc", "fake-zero"}
    assert len(result.series["passive"]["body_acc"]) == 500


def test_fault_kind_breakdown_and_quick_selection():
    suite = hg.scenarios.load("random-faults")
    quick = benchmark.quick_scenarios(list(suite))
    kinds = [benchmark.fault_kind(sc) for sc in quick]
    assert sorted(kinds) == sorted(["gain", "bias", "stuck", "dead", "intermittent", "drift"])
    assert benchmark.fault_kind(hg.scenarios.load("paper-fault")[0]) == "gain"
    assert benchmark.fault_kind(hg.scenarios.load("paper-healthy")[0]) == "none"
    two = [s for s in quick if benchmark.fault_kind(s) in ("dead", "bias")]
    custom = replace(suite, scenarios=tuple(replace(s, duration=0.5) for s in two))
    result = benchmark.run(
        [custom],
        periods=[0.01],
        seeds=[0, 1],
        policies=["passive", "rbf_fosmc_ftc"],
        agents=None,
        series=False,
        progress=False,
    )
    dead = result.value("passive", "cost", 0.01, "random-faults", fault_kind="dead")
    per_scenario = [r for r in result.runs if r["policy"] == "passive" and r["fault_kind"] == "dead"]
    assert dead == pytest.approx(np.mean([r["cost"] for r in per_scenario]))
    table = result.kinds_markdown(0.01, "random-faults")
    assert table.splitlines()[0] == "| policy | mode | bias | dead | score (all kinds) |"


def test_bad_policy_name():
    with pytest.raises(ValueError, match="policy 'nope'"):
        benchmark.run(["paper-healthy"], policies=["nope"], agents=None, progress=False)


def test_skyhook_lowers_body_acc_against_passive():
    # The benchmark's main setting: class B, 60 km/h, control every 2 ms, 5 s (shorter runs are
    # dominated by the start and skyhook does not win on every seed there).
    sc = replace(hg.scenarios.load("paper-healthy")[0], duration=5.0)
    table = ev.evaluate(
        {"passive": lambda env: hg.ReferencePolicy(env, "passive"), "skyhook": SkyhookPolicy()},
        [sc],
        seeds=[0, 1, 2],
        env_control_period=0.002,
        baseline="passive",
    )
    for seed in (0, 1, 2):
        p = next(r for r in table.runs if r["policy"] == "passive" and r["seed"] == seed)
        s = next(r for r in table.runs if r["policy"] == "skyhook" and r["seed"] == seed)
        assert s["body_acc"] < p["body_acc"] and s["cost"] < p["cost"]
    assert table.value("skyhook", "body_acc", column="improvement_pct") > 2.0


def test_skyhook_action_by_hand(params):
    pol = SkyhookPolicy(c_sky=2000.0)
    obs = np.zeros((3, 12), dtype=np.float32)
    obs[0, :2] = (1.0, 0.5)  # ż = 0.2 m/s, φ̇ = 0.1 rad/s
    obs[1, :2] = (-10.0, 0.0)  # ż = −2 m/s: saturates
    actions, state = pol.predict(obs)
    a, b, f = params["a"], params["b"], params["force_limit"]
    assert actions.dtype == np.float32 and actions.shape == (3, 2) and state is None
    np.testing.assert_allclose(
        actions[0], [-2000 * (0.2 - a * 0.1) / f, -2000 * (0.2 + b * 0.1) / f], rtol=1e-6
    )
    np.testing.assert_array_equal(actions[1], [1.0, 1.0])
    np.testing.assert_array_equal(actions[2], [0.0, 0.0])
    assert pol.predict(obs[0])[0].shape == (2,)
    assert SkyhookPolicy().c_sky == SkyhookPolicy.DEFAULT_C_SKY
    with pytest.raises(ValueError, match="c_sky"):
        SkyhookPolicy(-1.0)


def test_constant_gain_policy():
    pol = ConstantGainPolicy((0.5, -1.0))
    actions, _ = pol.predict(np.zeros((4, 16), dtype=np.float32))
    assert actions.shape == (4, 2) and actions.dtype == np.float32
    np.testing.assert_array_equal(actions, np.tile([0.5, -1.0], (4, 1)))
    np.testing.assert_array_equal(pol.predict(np.zeros(16))[0], [0.5, -1.0])
    assert pol.env_kwargs == {"action_mode": "gain"}
    for bad in [(1.5, 0.0), (0.0,), (math.nan, 0.0)]:
        with pytest.raises(ValueError, match="gains"):
            ConstantGainPolicy(bad)
    # Drives a gain-mode env (its env_kwargs: even given the force-mode id) and equals the hand loop.
    sc = replace(hg.scenarios.load("paper-healthy")[0], duration=0.5)
    runs = ev.run_env(pol, [(sc, [0, 1])], control_period=0.01, env_id=BENCHMARK_ENV_ID)[0]
    assert np.mean([r["cost"] for r in runs]) == pytest.approx(
        _hand_cost(sc, [0, 1], 0.01, (0.5, -1.0), "gain")
    )
