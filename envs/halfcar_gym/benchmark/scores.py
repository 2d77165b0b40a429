"""Normalised scores: ``100 × (passive − cost) / (passive − reference)`` per run, 0 = passive and
100 = the task's reference, on the same car (the run's scenario and seed: paired, as the ratio
columns are, so that a rougher road, which raises every cost, cancels).

The reference is :data:`SCORE_REFERENCE`, ``lqr_fault_aware``: the optimum for the linearised car,
told the true faults (privileged: a bound, not a rival); on a healthy car it is ``lqr`` itself,
and ``lqr`` stands in for it on healthy scenarios where it was not run. A suite where the linear
optimum is not the strongest reference names its own (:data:`SUITE_REFERENCES`: ``nmpc`` on the
rough roads' healthy cars, when it was run; there ``lqr`` scores below 100). A run whose reference
gains less than :data:`MIN_GAIN` of passive's cost (no headroom: a stuck actuator, where the told
optimum is no better than passive) has no score (NaN), and the means leave it out.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .entries import OPTIMUM, PASSIVE

#: The score's 100: the optimum told the faults (``lqr`` on a healthy car).
SCORE_REFERENCE = "lqr_fault_aware"
#: Healthy-car references stronger than the linear optimum, per suite, tried first.
SUITE_REFERENCES: dict[str, tuple[str, ...]] = {"rough-roads": ("nmpc",)}
#: The runs' and tidy rows' name of the score.
SCORE = "score"
#: A run whose reference gains less than this fraction of passive's cost has no score.
MIN_GAIN = 0.01


def score(cost: Any, passive: Any, reference: Any) -> Any:
    """``100 (passive − cost) / (passive − reference)``, elementwise; NaN where the reference
    gains less than :data:`MIN_GAIN` × passive or an input is NaN."""
    cost, passive, reference = (np.asarray(v, dtype=float) for v in (cost, passive, reference))
    gain = passive - reference
    with np.errstate(divide="ignore", invalid="ignore"):
        out = np.where(gain >= MIN_GAIN * np.abs(passive), 100.0 * (passive - cost) / gain, math.nan)
    return out if out.ndim else float(out)


def add_scores(runs: list[dict[str, Any]]) -> dict[tuple[float, str, str], str]:
    """Set every run's ``score`` in place (:func:`score` against passive's and the reference's run
    on the same car; NaN without them); returns the reference used per task ``(period, suite,
    scenario)``."""
    cost = {(float(r["period"]), r["suite"], r["scenario"], r["seed"], r["policy"]): r["cost"] for r in runs}
    refs: dict[tuple[float, str, str], str] = {}
    for r in runs:
        task = (float(r["period"]), r["suite"], r["scenario"])
        car = (*task, r["seed"])
        healthy = r["fault_kind"] == "none"
        names = [*(SUITE_REFERENCES.get(r["suite"], ()) if healthy else ()), SCORE_REFERENCE]
        names += [OPTIMUM] if healthy else []
        ref = next((n for n in names if (*car, n) in cost), None)
        p = cost.get((*car, PASSIVE))
        if ref is None or p is None:
            r[SCORE] = math.nan
            continue
        refs[task] = ref
        r[SCORE] = score(r["cost"], p, cost[(*car, ref)])
    return refs


def caption(refs: dict[tuple[float, str, str], str], period: float, suite: str) -> str:
    """The score's definition for a table of ``suite`` at ``period``, naming its reference(s)."""
    names = sorted({v for k, v in refs.items() if k[1] == suite and abs(k[0] - period) < 1e-12})
    if not names:
        return f"score: not computed (needs {PASSIVE} and {SCORE_REFERENCE}, or {OPTIMUM} on healthy cars)"
    return (
        "score = 100 × (passive − cost) / (passive − reference) per run on the same car (0 = passive, "
        f"100 = the reference: {' and '.join(names)}; {SCORE_REFERENCE} is {OPTIMUM} told the true "
        f"faults, privileged, and {OPTIMUM} itself on a healthy car); runs where the reference gains "
        f"less than {MIN_GAIN:.0%} of passive's cost have no score and are left out"
    )
