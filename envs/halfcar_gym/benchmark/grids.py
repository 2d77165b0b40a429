"""The tuned simple baselines: the constant gain-mode actions chosen on tuning seeds across the
suites (``const_gain``, ``const_gain_damper``) and the skyhook damping sweep that picked
:class:`~halfcar_gym.policies.SkyhookPolicy`'s default."""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from .. import evaluate as ev
from .. import scenarios as _scenarios
from .._core import INDICATORS
from ..gain_scheduling import constants as gain_constants
from ..policies import SkyhookPolicy
from ..scenarios import Scenario
from .entries import _COST, env_id_of
from .suites import DEFAULT_PERIODS, SuiteRun

#: Seeds of the constant-gain search and the skyhook grid (disjoint from the suites' seeds).
TUNING_SEEDS: tuple[int, ...] = (900, 901, 902, 903)
TUNING_DURATION = 5.0
#: The constant-gain choices' cache file in ``cache_dir``.
GRID_FILE = "const_gain_choice.json"


def _tuning_scenario(duration: float = TUNING_DURATION) -> Scenario:
    return replace(_scenarios.load("paper-healthy")[0], duration=duration)


def _mean_cost(
    spec: Any, period: float, seeds: Sequence[int], overrides: Mapping[str, Any], threads: int | None = None
) -> dict[str, float]:
    mode = str(overrides.get("action_mode", "force"))
    runs = ev.run_env(
        spec,
        [(_tuning_scenario(), list(seeds))],
        control_period=period,
        env_overrides=ev.with_threads(overrides, threads),
        env_id=env_id_of(mode),
    )[0]
    return {m: float(np.mean([r[m] for r in runs])) for m in ("cost", *INDICATORS)}


def const_gain_choice(
    schedule: str,
    period: float,
    suites: Sequence[SuiteRun],
    *,
    levels: int = 5,
    seeds: Sequence[int] = TUNING_SEEDS,
    duration: float = TUNING_DURATION,
    cache: str | Path | None = None,
) -> dict[str, Any]:
    """The constant gain-mode action of ``schedule`` (``"gains"`` or ``"gains_damper"``) chosen
    on ``seeds`` (disjoint from the suites' own) across every suite of ``suites`` with its faults,
    by :func:`halfcar_gym.gain_scheduling.constants.train_chosen_constant` (``levels`` per action,
    ``duration`` s per run): ``{"best": [...], "score": ..., "per_suite": {...}, "key": {...}, "evaluated":
    [...], "cached": bool}``. ``cache``: a JSON file read if it holds this exact setting, else
    (re)written."""
    if levels < 2:
        raise ValueError(f"levels = {levels}: expected >= 2 grid values per action")
    key = {
        "schedule": schedule,
        "period": float(period),
        "levels": int(levels),
        "seeds": [int(s) for s in seeds],
        "duration": float(duration),
        "suites": {sr.name: [f"v{sr.version}/{sc.name}" for sc in sr.scenarios] for sr in suites},
        "reward_weights": _COST["reward_weights"],
        "env_id": env_id_of("gain"),
    }
    stored: list[dict[str, Any]] = []
    path = Path(cache) if cache is not None else None
    if path is not None and path.is_file():
        try:
            stored = list(json.loads(path.read_text()).get("results", []))
        except (ValueError, AttributeError):
            stored = []
        for entry in stored:
            if entry.get("key") == key:
                return {**entry, "cached": True}
    choice = gain_constants.train_chosen_constant(
        schedule,
        period=period,
        seeds=seeds,
        suites=[(sr.name, sr.scenarios) for sr in suites],
        levels=levels,
        duration=duration,
    )
    entry = {
        "key": key,
        "best": list(choice.action),
        "score": choice.score,
        "per_suite": choice.per_suite,
        "evaluated": choice.evaluated,
    }
    if path is not None:
        stored = [e for e in stored if e.get("key") != key] + [entry]
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps({"results": stored}, indent=1) + "\n")
    return {**entry, "cached": False}


def skyhook_grid(
    c_values: Sequence[float] = (0, 500, 1000, 1500, 2000, 2500, 3000, 4000, 6000, 8000),
    *,
    period: float = DEFAULT_PERIODS[0],
    seeds: Sequence[int] = TUNING_SEEDS,
    show: bool = True,
) -> dict[float, dict[str, float]]:
    """Mean cost and indicators of :class:`SkyhookPolicy` per ``c_sky`` (N·s/m) on the healthy
    class B scenario (5 s, control every ``period``) over ``seeds``: how its default was picked."""
    out = {
        float(c): _mean_cost(SkyhookPolicy(c), period, seeds, {**_COST, "action_mode": "force"})
        for c in c_values
    }
    if show:
        print("c_sky    " + " ".join(f"{c:>6g}" for c in out))
        for m in ("cost", "body_acc"):
            print(f"{m:<8} " + " ".join(f"{v[m]:6.4f}" for v in out.values()))
    return out
