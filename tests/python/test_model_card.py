"""agents/model_card.py: a card from a training record and benchmark rows says what the numbers say."""

from __future__ import annotations

import csv
import importlib.util
import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
_spec = importlib.util.spec_from_file_location("model_card", ROOT / "agents" / "model_card.py")
model_card = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(model_card)

COLUMNS = ["policy", "mode", "period", "suite", "scenario", "fault_kind", "metric", "n", "mean", "ci_low",
           "ci_high", "ci_half", "std", "reference", "change_pct", "change_ci_half", "ratio_passive",
           "ratio_passive_ci_half", "ratio_optimum", "ratio_optimum_ci_half"]  # fmt: skip
META = {
    "algo": "ppo",
    "env_id": "halfcar_gym/HalfCarBench-v0",
    "faults": "curriculum",
    "exclude_kinds": ["stuck"],
    "seed": 2,
    "timesteps": 3006464,
    "wall_time_s": 155.1,
    "machine": "x86_64, 2 cores",
    "command": "halfcar-gym train",
    "versions": {"halfcar-gym": "0.1.0"},
    "env_kwargs": {
        "action_mode": "force",
        "control_period": 0.01,
        "observe": "sensors",
        "observe_force": True,
    },
}


def _row(policy, suite, kind, mean, half, change=0.0, change_half=1.0, ratio=1.0, n=18, optimum=1.0):
    return {
        "policy": policy,
        "mode": "force",
        "period": 0.01,
        "suite": suite,
        "scenario": "*",
        "fault_kind": kind,
        "metric": "cost",
        "n": n,
        "mean": mean,
        "ci_low": mean - half,
        "ci_high": mean + half,
        "ci_half": half,
        "std": half,
        "reference": "rbf_fosmc_ftc",
        "change_pct": change,
        "change_ci_half": change_half,
        "ratio_passive": ratio,
        "ratio_passive_ci_half": 0.05,
        "ratio_optimum": optimum,
        "ratio_optimum_ci_half": 0.04,
    }


@pytest.fixture
def rows(tmp_path):
    data = [
        _row("passive", "random-faults", "*", 1.04, 0.06),
        _row("lqr", "random-faults", "*", 0.93, 0.04),
        _row("rbf_fosmc_ftc", "random-faults", "*", 0.906, 0.035),
        _row("lqg", "random-faults", "*", 0.95, 0.05),
        _row(
            "me",
            "random-faults",
            "*",
            0.8912,
            0.089,
            change=-2.3,
            change_half=6.1,
            ratio=0.869,
            optimum=0.958,
        ),
        _row("me", "random-faults", "stuck", 1.21, 0.05, change=+12.0, change_half=4.0, n=3),
        _row("me", "random-faults", "bias", 0.80, 0.05, change=-9.5, change_half=5.7, n=3),
        _row("lqr", "random-faults", "stuck", 1.05, 0.1, n=3),
        _row("me", "random-faults", "*", 0.5, 0.1) | {"period": 0.002},  # another period: not this agent's
        _row("me", "random-faults", "*", 61.25, 4.5) | {"metric": "score"},
    ]
    path = tmp_path / "benchmark.csv"
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS)
        w.writeheader()
        w.writerows(data)
    return model_card.read_csv(path)


def test_card_reports_the_scores_at_the_agents_period(rows):
    text = model_card.card("me", META, rows, role="the best agent on something")
    assert "Why it ships: the best agent on something." in text
    assert "Why it ships" not in model_card.card("me", META, rows)
    assert (
        "| random-faults | 18 | 0.891 ± 0.089 | 0.869 ± 0.050 | 0.958 ± 0.040 | 61.2 ± 4.5 | -2.3 % ± 6.1 | "
        "1.040 ± 0.060 | "
        "0.930 ± 0.040 | 0.950 ± 0.050 | 0.906 ± 0.035 |" in text
    )
    assert "0.500" not in text  # the 2 ms row is not this agent's
    assert "| random-faults | stuck | 3 | 1.210 ± 0.050 | +12.0 % ± 4.0 | 1.050 ± 0.100 |" in text
    assert "sensors only" in text and "load cell" in text and "never drawing stuck" in text
    assert "Seed 2, 3006464 env steps, 155.1 s" in text


def test_limits_follow_the_numbers(rows):
    limits = model_card.card("me", META, rows).split("## Limits")[1]
    assert "stuck faults: costlier than `rbf_fosmc_ftc` (+12.0 % ± 4.0, beyond the CI)" in limits
    assert "bias" not in limits  # cheaper there
    assert "Never saw stuck faults" in limits and "Privileged" not in limits  # sensors, no fault state
    assert "`random-faults`: only" not in limits  # 18 runs
    assert "above the optimum" not in limits  # 0.958 × lqr: below it here


def test_limits_say_how_far_above_the_optimum(rows):
    rows = [dict(r, ratio_optimum=1.12) if r["policy"] == "me" else r for r in rows]
    limits = model_card.card("me", META, rows).split("## Limits")[1]
    assert "`random-faults`: 12.0 % above the optimum `lqr` (paired ratio 1.120 ± 0.040)" in limits


def test_cli_writes_a_card_per_agent_and_refuses_a_csv_without_it(rows, tmp_path):
    run = tmp_path / "me"
    run.mkdir()
    (run / "meta.json").write_text(json.dumps(META))
    csv_path = tmp_path / "benchmark.csv"
    assert model_card.main([str(csv_path), "--agents", str(run)]) == 0
    assert (run / "MODEL_CARD.md").read_text().startswith("# me\n")
    with pytest.raises(ValueError, match="no rows"):
        model_card.card("someone-else", META, rows)


def test_a_quiet_retime_is_printed_beside_the_first_time(rows):
    rt = {"wall_time_s": 99.5, "env_time_share": 0.05, "date": "2026-12-25", "machine": "AMD EPYC, 2 cores",
          "load": "one run at a time", "curve_difference": 2.3e-4, "versions": {}}  # fmt: skip
    retimed = {**META, "quiet_retime": rt}
    text = model_card.card("me", retimed, rows)
    assert "155.1 s wall" in text
    assert "Re-timed 2026-12-25 (AMD EPYC, 2 cores; one run at a time): the same command and seed " in text
    assert "learned in 99.5 s, its learning curve within 2.3e-04 of this run's" in text
    assert "Re-timed" not in model_card.card("me", META, rows)
