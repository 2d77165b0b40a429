"""Constant gain-mode actions as the baselines of gain scheduling.

A scheduler is worth its keep only if it beats the best *constant* action of the same action set.
Two such constants, on the benchmark gain env (``HalfCarGainBench-v0``, its reward):

* :func:`train_chosen_constant`: one constant for every scenario, chosen on training seeds
  (:data:`TRAINING_SEEDS`, never used by the benchmark's suites) across every suite, healthy and
  faulty (each suite weighs the same): the honest baseline, a row of the benchmark.
* :func:`clairvoyant_constants`: per scenario the constant that is best on the very seeds it is
  scored on. In-sample, so an upper bound of what a constant can do, not a baseline.

Both search a grid of :data:`LEVELS` values per action over [-1, 1] by coordinate search: the
switching gains (heave, pitch) on their grid with the damper weights fixed, then the damper
weights (front, rear) with the gains fixed, and so on for ``sweeps`` rounds (one pair grid for
``gain_schedule="gains"``). Every candidate of one round runs as the cars of one vector env per
scenario, in lock step.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from .. import _registration
from .. import evaluate as ev
from .. import scenarios as _scenarios
from ..policies import ReferencePolicy
from ..scenarios import Scenario

#: Grid values per action.
LEVELS = 5
#: Road seeds of the search (disjoint from every suite's seeds and from the benchmark's tuning
#: seeds 900-903).
TRAINING_SEEDS: tuple[int, ...] = (700, 701, 702, 703)
#: Suites a train-chosen constant is chosen across.
SUITES: tuple[str, ...] = ("paper-healthy", "paper-fault", "random-faults")
#: The action pairs a coordinate search grids together, per gain schedule.
_GROUPS = {"gains": ((0, 1),), "gains_damper": ((0, 1), (2, 3))}


def action_dim(schedule: str) -> int:
    """Values per gain-mode action of ``schedule`` (``"gains"``: 2, ``"gains_damper"``: 4)."""
    if schedule not in _GROUPS:
        raise ValueError(f"schedule = {schedule!r}: expected one of {list(_GROUPS)}")
    return 2 * len(_GROUPS[schedule])


def env_overrides(schedule: str) -> dict[str, Any]:
    """The benchmark gain env's reward and ``schedule``."""
    action_dim(schedule)
    return {
        "reward_weights": _registration.BENCHMARK_KWARGS["reward_weights"],
        "action_mode": "gain",
        "gain_schedule": schedule,
    }


class _SequenceTable:
    """Car ``c`` of a batch plays row ``c`` of ``sequences`` ``(cars, blocks, A)``: block
    ``t // block_steps`` at its step ``t`` (the step count rides in the predict ``state``), the
    last block held after the end; one block is a constant action per car."""

    def __init__(self, sequences: np.ndarray, block_steps: int, schedule: str):
        self.sequences = np.clip(np.asarray(sequences, dtype=np.float32), -1.0, 1.0)
        self.block_steps = int(block_steps)
        self.env_kwargs = env_overrides(schedule)

    def predict(
        self, observation: np.ndarray, state: Any = None, episode_start: Any = None, deterministic=True
    ):
        t = 0 if state is None else int(state)
        block = min(t // self.block_steps, self.sequences.shape[1] - 1)
        return self.sequences[:, block, :], t + 1


#: A suite by name, or ``(name, scenarios)`` (e.g. the benchmark's quick subset).
SuiteSpec = str | tuple[str, Sequence[Scenario]]


def suite_jobs(
    suites: Sequence[SuiteSpec], seeds: Sequence[int] | None
) -> list[tuple[str, Scenario, list[int]]]:
    """``(suite name, scenario, seeds)`` per scenario of ``suites`` (``seeds``: default each
    scenario's own)."""
    out = []
    for spec in suites:
        name, scs = (spec, list(_scenarios.load(spec))) if isinstance(spec, str) else (spec[0], list(spec[1]))
        for sc in scs:
            out.append((name, sc, [int(s) for s in (seeds if seeds is not None else sc.seeds)]))
    return out


def candidate_costs(
    policy_for: Callable[[int], Any],
    candidates: int,
    jobs: list[tuple[str, Scenario, list[int]]],
    period: float,
    schedule: str,
) -> np.ndarray:
    """Mean cost per control period of ``candidates`` policies run together, shape (candidates,
    jobs, seeds of the job padded with NaN). One batch per scenario, candidate-major: car c·S + k
    is candidate c on seed k; ``policy_for(S)`` builds the batch's policy for S seeds per candidate."""
    width = max(len(s) for _, _, s in jobs)
    out = np.full((candidates, len(jobs), width), np.nan)
    for j, (_, sc, seeds) in enumerate(jobs):
        runs = ev.run_env(
            policy_for(len(seeds)),
            [(sc, [s for _ in range(candidates) for s in seeds])],
            control_period=period,
            env_overrides=env_overrides(schedule),
            env_id=_registration.BENCHMARK_GAIN_ENV_ID,
        )[0]
        out[:, j, : len(seeds)] = np.array([r["cost"] for r in runs]).reshape(candidates, len(seeds))
    return out


def _costs(
    candidates: np.ndarray, jobs: list[tuple[str, Scenario, list[int]]], period: float, schedule: str
) -> np.ndarray:
    """:func:`candidate_costs` of constant actions ``candidates`` (C, A)."""
    return candidate_costs(
        lambda per: _SequenceTable(np.repeat(candidates, per, axis=0)[:, None, :], 1, schedule),
        len(candidates),
        jobs,
        period,
        schedule,
    )


def suite_ratios(costs: np.ndarray, names: Sequence[str], passive: np.ndarray) -> dict[str, np.ndarray]:
    """Per suite (``names``: each job's suite): mean cost / mean passive cost of each candidate,
    from :func:`candidate_costs`' array and :func:`passive_costs`'."""
    out = {}
    for suite in dict.fromkeys(names):
        idx = [j for j, n in enumerate(names) if n == suite]
        out[suite] = np.nanmean(costs[:, idx], axis=(1, 2)) / np.nanmean(passive[idx])
    return out


def passive_costs(jobs: list[tuple[str, Scenario, list[int]]], period: float) -> np.ndarray:
    """Passive cost per control period of every job's seeds, ``(jobs, seeds padded with NaN)``."""
    width = max(len(s) for _, _, s in jobs)
    out = np.full((len(jobs), width), np.nan)
    for j, (_, sc, seeds) in enumerate(jobs):
        runs = ev.run_env(
            lambda env: ReferencePolicy(env, "passive"),
            [(sc, seeds)],
            control_period=period,
            env_overrides={"reward_weights": _registration.BENCHMARK_KWARGS["reward_weights"]},
            env_id=_registration.BENCHMARK_ENV_ID,
        )[0]
        out[j, : len(seeds)] = [r["cost"] for r in runs]
    return out


def _start(schedule: str) -> np.ndarray:
    """The search's starting action: no switching gain (heave, pitch at the band's bottom), the
    damper weights in the middle of their range."""
    a = np.full(action_dim(schedule), -1.0)
    a[2:] = 0.0
    return a


def _coordinate_search(score, schedule: str, levels: int, sweeps: int) -> tuple[np.ndarray, list[dict]]:
    """``score(candidates (C, A)) -> (C,)`` minimised by coordinate search over pairs."""
    grid = np.linspace(-1.0, 1.0, levels)
    best = _start(schedule)
    history: list[dict] = []
    groups = _GROUPS[schedule]
    for _ in range(sweeps if len(groups) > 1 else 1):
        for pair in groups:
            cands = np.repeat(best[None, :], levels * levels, axis=0)
            cands[:, list(pair)] = list(itertools.product(grid, grid))
            s = score(cands)
            history.extend({"action": c.tolist(), "score": float(v)} for c, v in zip(cands, s, strict=True))
            best = cands[int(np.argmin(s))].copy()
    return best, history


@dataclass
class ConstantChoice:
    """A constant gain-mode action and how it was chosen."""

    schedule: str
    action: tuple[float, ...]
    #: Mean over the suites of mean cost / mean passive cost, on the seeds it was chosen on.
    score: float
    #: Per suite: mean cost / mean passive cost of ``action`` on the search seeds.
    per_suite: dict[str, float]
    period: float
    seeds: tuple[int, ...] | None
    evaluated: list[dict] = field(default_factory=list, repr=False)


def train_chosen_constant(
    schedule: str = "gains",
    *,
    period: float = 0.01,
    seeds: Sequence[int] = TRAINING_SEEDS,
    suites: Sequence[SuiteSpec] = SUITES,
    levels: int = LEVELS,
    sweeps: int = 2,
    duration: float | None = None,
) -> ConstantChoice:
    """The constant of ``schedule`` with the least mean over ``suites`` of (mean cost / mean
    passive cost) on ``seeds``, every suite's scenarios with their faults (see the module docs).
    ``suites``: names, or ``(name, scenarios)`` pairs; ``duration``: s per run instead of the
    scenarios' own."""
    jobs = suite_jobs(suites, seeds)
    if duration is not None:
        jobs = [(n, replace(sc, duration=float(duration)), s) for n, sc, s in jobs]
    passive = passive_costs(jobs, period)
    names = [n for n, _, _ in jobs]

    def ratios(c: np.ndarray) -> dict[str, np.ndarray]:
        return suite_ratios(_costs(c, jobs, period, schedule), names, passive)

    def score(c: np.ndarray) -> np.ndarray:
        return np.mean(list(ratios(c).values()), axis=0)

    best, history = _coordinate_search(score, schedule, levels, sweeps)
    per = {k: float(v[0]) for k, v in ratios(best[None, :]).items()}
    return ConstantChoice(
        schedule,
        tuple(float(v) for v in best),
        float(np.mean(list(per.values()))),
        per,
        period,
        tuple(int(s) for s in seeds),
        history,
    )


def clairvoyant_constants(
    suite: SuiteSpec,
    schedule: str = "gains",
    *,
    period: float = 0.01,
    seeds: Sequence[int] | None = None,
    levels: int = LEVELS,
    sweeps: int = 2,
    duration: float | None = None,
) -> dict[str, ConstantChoice]:
    """Per scenario of ``suite``: the constant of ``schedule`` with the least mean cost on the
    seeds it is scored on (``seeds``, default the scenario's own): an in-sample bound."""
    out = {}
    for name, sc, ss in suite_jobs([suite], seeds):
        if duration is not None:
            sc = replace(sc, duration=float(duration))
        job = [(name, sc, ss)]
        passive = float(np.nanmean(passive_costs(job, period)))

        def score(c: np.ndarray, job=job, passive=passive) -> np.ndarray:
            return np.nanmean(_costs(c, job, period, schedule), axis=(1, 2)) / passive

        best, history = _coordinate_search(score, schedule, levels, sweeps)
        value = float(score(best[None, :])[0])
        out[sc.name] = ConstantChoice(
            schedule, tuple(float(v) for v in best), value, {name: value}, period, tuple(ss), history
        )
    return out
