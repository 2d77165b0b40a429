"""The benchmark's statistics: per group of runs (suite, fault kind, scenario) the mean and 95 % CI
(Student t, :func:`halfcar_gym.evaluate.ci95`) of every metric, and the paired change against
``rbf_fosmc_ftc`` and the paired ratios to ``passive`` and to the optimum ``lqr``, as tidy rows
(:data:`CSV_COLUMNS`)."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from .. import evaluate as ev
from .entries import OPTIMUM, PASSIVE, REFERENCE, Entry
from .scores import SCORE
from .suites import SuiteRun, fault_kind

#: Metrics of every run (``body_acc_wk``: sampled once per control period, see
#: :data:`halfcar_gym.evaluate.WK_CONTROL_RATE_NOTE`).
METRICS: tuple[str, ...] = ev.ENV_METRICS
CSV_COLUMNS: tuple[str, ...] = (
    "policy",
    "mode",
    "period",
    "suite",
    "scenario",
    "fault_kind",
    "metric",
    "n",
    "mean",
    "ci_low",
    "ci_high",
    "ci_half",
    "std",
    "reference",
    "change_pct",
    "change_ci_half",
    "ratio_passive",
    "ratio_passive_ci_half",
    "ratio_optimum",
    "ratio_optimum_ci_half",
)


def aggregate(
    runs: list[dict[str, Any]], entries: list[Entry], suites: list[SuiteRun], periods: list[float]
) -> list[dict[str, Any]]:
    """The tidy rows (:data:`CSV_COLUMNS`) of ``runs``: per period × suite × policy the groups of
    every run, per fault kind (suites with several) and per scenario (suites with several)."""
    by: dict[tuple[Any, ...], list[dict[str, Any]]] = {}
    for r in runs:
        by.setdefault((r["policy"], r["period"], r["suite"]), []).append(r)
    rows: list[dict[str, Any]] = []
    for p in periods:
        for sr in suites:
            groups: list[tuple[str, str, Callable[[dict[str, Any]], bool]]] = [("*", "*", lambda r: True)]
            if len(sr.kinds) > 1:
                groups += [("*", k, lambda r, k=k: r["fault_kind"] == k) for k in sr.kinds]
            if len(sr.scenarios) > 1:
                groups += [
                    (sc.name, fault_kind(sc), lambda r, n=sc.name: r["scenario"] == n) for sc in sr.scenarios
                ]
            ref_all = _sorted(by.get((REFERENCE, p, sr.name), []))
            pas_all = _sorted(by.get((PASSIVE, p, sr.name), []))
            opt_all = _sorted(by.get((OPTIMUM, p, sr.name), []))
            seen = set()
            for e in entries:
                if e.label in seen:
                    continue
                mine_all = _sorted(by.get((e.label, p, sr.name), []))
                if not mine_all:
                    continue
                seen.add(e.label)
                for scen, kind, keep in groups:
                    mine = [r for r in mine_all if keep(r)]
                    ref = [r for r in ref_all if keep(r)]
                    pas = [r for r in pas_all if keep(r)]
                    opt = [r for r in opt_all if keep(r)]
                    for m in (*METRICS, SCORE) if mine and SCORE in mine[0] else METRICS:
                        x = [r[m] for r in mine]
                        if m == SCORE:  # runs without headroom have no score (.scores)
                            x = [v for v in x if not math.isnan(v)]
                        mean, half, std = ev.ci95(x)
                        ch, ch_half = paired(mine, ref, m, lambda a, b: 100.0 * (a - b) / b)
                        ra, ra_half = paired(mine, pas, m, lambda a, b: a / b)
                        ro, ro_half = paired(mine, opt, m, lambda a, b: a / b)
                        rows.append(
                            {
                                "policy": e.label,
                                "mode": e.mode,
                                "period": p,
                                "suite": sr.name,
                                "scenario": scen,
                                "fault_kind": kind,
                                "metric": m,
                                "n": len(x),
                                "mean": mean,
                                "ci_low": mean - half,
                                "ci_high": mean + half,
                                "ci_half": half,
                                "std": std,
                                "reference": REFERENCE if ref else "",
                                "change_pct": ch,
                                "change_ci_half": ch_half,
                                "ratio_passive": ra,
                                "ratio_passive_ci_half": ra_half,
                                "ratio_optimum": ro,
                                "ratio_optimum_ci_half": ro_half,
                            }
                        )
    return rows


def _sorted(runs: list[dict[str, Any]]) -> list[dict[str, Any]]:
    return sorted(runs, key=lambda r: (r["scenario"], r["seed"]))


def paired(
    mine: list[dict[str, Any]],
    base: list[dict[str, Any]],
    metric: str,
    f: Callable[[np.ndarray, np.ndarray], np.ndarray],
) -> tuple[float, float]:
    """Mean and 95 % CI half-width of ``f(x, b)`` over runs paired by (scenario, seed)."""
    if not base or metric not in ev.IMPROVABLE:
        return math.nan, math.nan
    if [(r["scenario"], r["seed"]) for r in mine] != [(r["scenario"], r["seed"]) for r in base]:
        raise ValueError(f"metric {metric!r}: runs differ from the reference's, cannot pair")
    x = np.array([r[metric] for r in mine], dtype=float)
    b = np.array([r[metric] for r in base], dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        v = f(x, b)
    mean, half, _ = ev.ci95(v)
    return mean, half
