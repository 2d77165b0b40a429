"""Normalised scores (halfcar_gym.benchmark.scores) and their rliable aggregates
(halfcar_gym.benchmark.aggregates): the formula on known costs, the pairing by car, the grouping of
training seeds, and a small benchmark scored end to end."""

import csv
import io
import math

import numpy as np
import pytest

from halfcar_gym import benchmark
from halfcar_gym.benchmark import aggregates, scores


def test_score_on_known_costs():
    # passive 1.0, reference 0.6: the reference's gain is 0.4.
    assert scores.score(1.0, 1.0, 0.6) == 0.0
    assert scores.score(0.6, 1.0, 0.6) == pytest.approx(100.0)
    assert scores.score(0.8, 1.0, 0.6) == pytest.approx(50.0)
    assert scores.score(0.5, 1.0, 0.6) == pytest.approx(125.0)  # better than the reference
    assert scores.score(1.2, 1.0, 0.6) == pytest.approx(-50.0)  # worse than passive
    got = scores.score([0.8, 0.7], [1.0, 2.0], [0.6, 1.0])
    np.testing.assert_allclose(got, [50.0, 130.0])


def test_no_headroom_has_no_score():
    # The reference gains under MIN_GAIN × passive's cost: no score, not a huge one.
    assert math.isnan(scores.score(0.9, 1.0, 1.0 - 0.5 * scores.MIN_GAIN))
    assert math.isnan(scores.score(0.9, 1.0, 1.2))  # the reference worse than passive
    assert math.isnan(scores.score(math.nan, 1.0, 0.6))
    assert scores.score(0.99, 1.0, 1.0 - scores.MIN_GAIN) == pytest.approx(100.0)


def _run(policy, cost, seed, scenario="s", kind="none"):
    return {
        "policy": policy,
        "cost": cost,
        "seed": seed,
        "scenario": scenario,
        "suite": "suite",
        "period": 0.01,
        "fault_kind": kind,
    }


def test_add_scores_pairs_runs_by_car():
    runs = [
        # Healthy scenario: lqr stands in for the fault-aware reference; seed 1 is rougher.
        _run("passive", 1.0, 0),
        _run("passive", 3.0, 1),
        _run("lqr", 0.5, 0),
        _run("lqr", 1.0, 1),
        _run("agent", 0.75, 0),
        _run("agent", 2.0, 1),
        # Faulty scenario: only lqr_fault_aware is a reference there; bias_only has none.
        _run("passive", 1.0, 0, "fault", "bias"),
        _run("lqr", 0.9, 0, "fault", "bias"),
        _run("lqr_fault_aware", 0.8, 0, "fault", "bias"),
        _run("agent", 0.9, 0, "fault", "bias"),
        _run("passive", 1.0, 0, "bias_only", "bias"),
        _run("lqr", 0.8, 0, "bias_only", "bias"),
    ]
    # The rough roads' healthy cars: nmpc, stronger than lqr there, is the reference when run.
    runs += [
        {**_run("passive", 1.0, 0), "suite": "rough-roads"},
        {**_run("lqr", 0.8, 0), "suite": "rough-roads"},
        {**_run("nmpc", 0.75, 0), "suite": "rough-roads"},
    ]
    refs = scores.add_scores(runs)
    assert runs[-2]["score"] == pytest.approx(80.0) and runs[-1]["score"] == pytest.approx(100.0)
    assert refs.pop((0.01, "rough-roads", "s")) == "nmpc"
    by = {(r["policy"], r["scenario"], r["seed"]): r["score"] for r in runs}
    assert by[("agent", "s", 0)] == pytest.approx(50.0)
    assert by[("agent", "s", 1)] == pytest.approx(50.0)  # paired: the same car's passive and lqr
    assert by[("lqr", "s", 1)] == pytest.approx(100.0) and by[("passive", "s", 1)] == 0.0
    assert by[("agent", "fault", 0)] == pytest.approx(50.0)  # against lqr_fault_aware, not lqr
    assert by[("lqr", "fault", 0)] == pytest.approx(50.0)
    assert math.isnan(by[("lqr", "bias_only", 0)])  # lqr is not the reference on a faulty car
    assert refs == {(0.01, "suite", "s"): "lqr", (0.01, "suite", "fault"): "lqr_fault_aware"}
    caption = scores.caption(refs, 0.01, "suite")
    assert "lqr and lqr_fault_aware" in caption and "0 = passive" in caption
    assert "not computed" in scores.caption(refs, 0.002, "suite")


def test_group_of_training_seeds():
    assert aggregates.group_of("ppo-x-s3", {"seed": 3}) == ("ppo-x", 3)
    assert aggregates.group_of("agent:ppo-x-s3", {"seed": 3}) == ("ppo-x", 3)
    assert aggregates.group_of("ppo-x", {"seed": 0}) == ("ppo-x", 0)  # the shipped seed
    assert aggregates.group_of("ppo-x-s3", {"seed": 4}) == ("ppo-x-s3", 4)  # the name lies: own group
    assert aggregates.group_of("lqr", {}) == ("lqr", None)


class _Agent:
    """A stand-in for one training seed of a shipped agent: zero force, so it scores 0."""

    def __init__(self, name, seed):
        from halfcar_gym._registration import BENCHMARK_ENV_ID

        self.name, self.path, self.env_id = name, None, BENCHMARK_ENV_ID
        self.meta = {"algo": "fake", "seed": seed, "timesteps": 0, "wall_time_s": 0.0, "env_id": self.env_id}
        self.env_kwargs = {"action_mode": "force", "control_period": 0.01, "observe": "state"}

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = np.asarray(observation)
        return np.zeros((*obs.shape[:-1], 2), dtype=np.float32), state


@pytest.fixture(scope="module")
def small_result():
    return benchmark.run(
        ["paper-healthy", "paper-fault"],
        periods=[0.01],
        seeds=[0, 1, 2],
        duration=1.0,
        policies=["passive", "lqr", "lqr_fault_aware", "lqg"],
        agents=[_Agent("zero-s1", 1), _Agent("zero-s2", 2)],
        progress=False,
    )


def test_benchmark_tables_carry_scores(small_result, tmp_path):
    r = small_result
    assert r.value("passive", "score", 0.01, "paper-healthy") == 0.0
    assert r.value("lqr", "score", 0.01, "paper-healthy") == pytest.approx(100.0)
    assert r.value("lqr_fault_aware", "score", 0.01, "paper-fault") == pytest.approx(100.0)
    assert r.value("zero-s1", "score", 0.01, "paper-fault") == pytest.approx(0.0, abs=1e-9)
    lqg = r.value("lqg", "score", 0.01, "paper-healthy")
    # The sensors' optimum is near the privileged one (on the nonlinear car over 1 s, either may
    # lead by a little).
    assert lqg == pytest.approx(100.0, abs=5.0)
    md = r.markdown(0.01, "paper-healthy")
    assert "| score |" in md.splitlines()[0]
    assert "100 = the reference: lqr" in r.header(0.01, "paper-healthy")

    benchmark.write(r, tmp_path, figures=False)
    rows = list(csv.DictReader(io.StringIO((tmp_path / "runs.csv").read_text())))
    assert list(rows[0]) == list(aggregates.RUNS_COLUMNS)
    zero = [row for row in rows if row["group"] == "zero"]
    assert {row["training_seed"] for row in zero} == {"1", "2"} and len(zero) == 2 * 2 * 3
    lqr = [float(row["score"]) for row in rows if row["policy"] == "lqr" and row["suite"] == "paper-healthy"]
    np.testing.assert_allclose(lqr, 100.0)


def test_aggregates_over_tasks_and_training_seeds(small_result, tmp_path):
    pytest.importorskip("rliable")
    agg = aggregates.aggregate(small_result, reps=50, improvement_reps=20)
    assert agg.groups["zero"] == ["zero-s1", "zero-s2"] and agg.agents == ["zero"]
    assert agg.tasks == [("paper-healthy", "class-B-60kmh"), ("paper-fault", "class-B-60kmh-gain-0.5")]
    assert agg.seeds == [0, 1, 2] and not agg.dropped
    assert agg.scores["zero"].shape == (2 * 3, len(agg.tasks))  # training seeds × evaluation seeds
    assert agg.scores["lqr"].shape == (3, len(agg.tasks))
    np.testing.assert_allclose(agg.point["passive"], [0.0, 0.0, 0.0, 100.0], atol=1e-9)  # gap 100
    assert agg.point["lqr_fault_aware"][0] == pytest.approx(100.0)
    lo, hi = agg.interval["lqg"][0][0], agg.interval["lqg"][1][0]
    assert lo <= agg.point["lqg"][0] <= hi
    assert agg.improvement["zero"][0] == pytest.approx(0.0)  # zero force never beats lqg
    md = aggregates.markdown(agg)
    assert "| zero | 6 |" in md and "IQM" in md
    with aggregates.write_csv(agg, tmp_path / "agg.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0]) == list(aggregates.AGGREGATES_COLUMNS)
    iqm = {r["policy"]: r for r in rows if r["metric"] == "IQM"}
    assert float(iqm["lqr_fault_aware"]["estimate"]) == pytest.approx(100.0) and iqm["zero"]["runs"] == "6"
    assert [r["metric"] for r in rows if r["policy"] == "zero"][-1] == "P(better than lqg)"
    pytest.importorskip("matplotlib")
    assert aggregates.plot(agg, tmp_path / "agg.png").read_bytes()[:4] == b"\x89PNG"
