"""Running the benchmark: :func:`run` splits every policy × control period × suite into tasks of at
most :data:`SCENARIOS_PER_TASK` scenarios, runs them on an executor, aggregates the runs
(:mod:`.stats`) and records the time series of the figures."""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from .. import evaluate as ev
from ..executor import Executor, chunks, using
from ..scenarios import Suite
from . import series as figure_series
from .entries import (
    CONST_SCHEDULES,
    DEFAULT_POLICIES,
    Entry,
    agent_entries,
    baseline_entries,
)
from .grids import GRID_FILE, TUNING_SEEDS, const_gain_choice
from .report import BenchmarkResult
from .scores import add_scores
from .stats import aggregate
from .suites import DEFAULT_PERIODS, DEFAULT_SUITES, SuiteRun, fault_kind, prepare_suites


def _progress(total: int, enabled: bool):
    if not enabled:
        return None
    try:
        from tqdm import tqdm
    except ImportError:  # pragma: no cover - without the bench extra
        return None
    return tqdm(total=total, desc="halfcar-gym benchmark", unit="batch", file=sys.stderr)


#: At most this many scenarios of a suite per task (random-faults' 24 make 3 tasks), so that a
#: cluster has tasks of a few seconds to balance; every executor uses the same split.
SCENARIOS_PER_TASK = 8


def _task_parts(sr: SuiteRun) -> list[SuiteRun]:
    n = -(-len(sr.scenarios) // SCENARIOS_PER_TASK)
    return [replace(sr, scenarios=part) for part in chunks(sr.scenarios, n)]


@dataclass
class _Task:
    """One benchmark task: ``entry`` at control ``period`` on every scenario and seed of ``suite``,
    with the vector env on ``threads`` threads (None: its default)."""

    entry: Entry
    period: float
    suite: SuiteRun
    threads: int | None = None

    @property
    def steps(self) -> float:
        """Car control periods the task runs (its cost, for scheduling)."""
        return len(self.suite.scenarios) * len(self.suite.seeds) * self.suite.duration / self.period


def _run_task(t: _Task) -> list[dict[str, Any]] | str:
    """The task's per-run rows, or why an agent could not run (a baseline's error is raised)."""
    e, sr = t.entry, t.suite
    try:
        results = ev.run_env(
            e.spec,
            [(sc, sr.seeds) for sc in sr.scenarios],
            control_period=t.period,
            env_overrides=ev.with_threads(e.env_overrides, t.threads),
            env_id=e.env_id,
        )
    except ValueError as err:
        if e.kind != "agent":
            raise
        return str(err)
    runs = []
    for sc, ms in zip(sr.scenarios, results, strict=True):
        for seed, m in zip(sr.seeds, ms, strict=True):
            runs.append(
                {
                    "policy": e.label,
                    "mode": e.mode,
                    "period": t.period,
                    "suite": sr.name,
                    "scenario": sc.name,
                    "fault_kind": fault_kind(sc),
                    "seed": seed,
                    **m,
                }
            )
    return runs


def run(
    suites: Sequence[str | Suite] = DEFAULT_SUITES,
    *,
    periods: Sequence[float] = DEFAULT_PERIODS,
    seeds: Sequence[int] | None = None,
    duration: float | None = None,
    quick: bool = False,
    policies: Sequence[str] | None = None,
    agents: Any = "all",
    const_gain_grid_size: int = 5,
    tuning_seeds: Sequence[int] = TUNING_SEEDS,
    cache_dir: str | Path | None = None,
    series: bool = True,
    progress: bool = True,
    executor: Executor | str | None = None,
) -> BenchmarkResult:
    """Run the benchmark; see the module docstring.

    Args:
        suites: suite names or :class:`~halfcar_gym.scenarios.Suite` objects.
        periods: control periods, s (the first is the main one).
        seeds: road seeds for every suite (default: each suite's own; ``quick``: 0, 1, 2).
        duration: s per run (default: the suites' 10 s; ``quick``: 5 s).
        quick: the reduced setting of the module docstring.
        policies: non-agent policies, a subset of :data:`DEFAULT_POLICIES` (default all of them,
            ``lqr`` only if available).
        agents: ``"all"`` (shipped ones), None / ``"none"``, or names, folders or agent objects.
        const_gain_grid_size: grid values per action of the constant-action search.
        tuning_seeds: seeds of that search.
        cache_dir: where the search is cached (``const_gain_choice.json``); None: not cached.
        series: also record the figures' data (:mod:`.series`): the PSD's and the fault time
            series' runs of passive, lqr, rbf_fosmc_ftc and the best agent, and the references'
            returns beside the agents' learning curves.
        progress: a tqdm bar on stderr.
        executor: where the tasks (one per policy × period × suite; at most
            :data:`SCENARIOS_PER_TASK` scenarios each) run:
            ``"local"`` (default), ``"ray"`` or an
            :class:`~halfcar_gym.executor.Executor`; the numbers are the same on every executor.
    """
    t0 = time.perf_counter()
    with using(executor) as ex:
        periods = [float(p) for p in periods]
        if not periods or any(not (p > 0 and math.isfinite(p)) for p in periods):
            raise ValueError(f"periods = {periods}: expected control periods > 0 (s)")
        runs_on = prepare_suites(suites, seeds, duration, quick)
        if policies is None:
            names = list(DEFAULT_POLICIES)
        else:
            names = list(dict.fromkeys(policies))
        agent_list, failed = agent_entries(agents)
        # Validate the names before any long run.
        baseline_entries([n for n in names if n not in CONST_SCHEDULES])

        cache = None if cache_dir is None else Path(cache_dir) / GRID_FILE
        entries_by_period: dict[float, list[Entry]] = {}
        const: dict[float, dict[str, Any]] = {}
        for p in periods:
            chosen: dict[str, list[float]] = {}
            for name, schedule in CONST_SCHEDULES.items():
                if name in names:
                    c = const_gain_choice(
                        schedule, p, runs_on, levels=const_gain_grid_size, seeds=tuning_seeds, cache=cache
                    )
                    const.setdefault(p, {})[name] = c
                    chosen[name] = c["best"]
            es = baseline_entries(names, chosen)
            for e in es:
                if e.label.startswith("const_gain("):
                    e.kind, e.period = "const", p
            entries_by_period[p] = es

        # Table order: baselines (each period's const gain in its place), then agents.
        entries: list[Entry] = []
        for p in periods:
            for e in entries_by_period[p]:
                if not any(x.label == e.label and x.kind == e.kind and x.period == e.period for x in entries):
                    entries.append(e)
        entries += agent_list

        todo = [(p, e) for p in periods for e in entries_by_period[p] + agent_list]
        tasks: list[_Task] = []
        not_run: dict[tuple[str, float], str] = {}
        for p, e in todo:
            if e.kind == "agent" and abs(e.period - p) > 1e-12:  # type: ignore[operator]
                not_run[(e.label, p)] = f"agent's control period is {e.period * 1e3:g} ms"  # type: ignore[operator]
            else:
                parts = [part for sr in runs_on for part in _task_parts(sr)]
                tasks += [_Task(e, p, part, ex.threads_per_task) for part in parts]
        bar = _progress(len(tasks), progress)
        try:
            # Longest first (control periods × cars), so that parallel workers finish together; the
            # outcomes go back to the tasks' order, so the results do not depend on it.
            order = sorted(range(len(tasks)), key=lambda i: -tasks[i].steps)
            done = ex.map(_run_task, [tasks[i] for i in order], progress=None if bar is None else bar.update)
            outcomes: list[Any] = [None] * len(tasks)
            for i, out in zip(order, done, strict=True):
                outcomes[i] = out
        finally:
            if bar is not None:
                bar.close()
        runs: list[dict[str, Any]] = []
        for t, out in zip(tasks, outcomes, strict=True):
            if isinstance(out, str):
                not_run.setdefault((t.entry.label, t.period), out)
        for t, out in zip(tasks, outcomes, strict=True):
            if not isinstance(out, str) and (t.entry.label, t.period) not in not_run:
                runs += out

    score_refs = add_scores(runs)
    rows = aggregate(runs, entries, runs_on, periods)
    from .. import __version__

    result = BenchmarkResult(
        rows=rows,
        runs=runs,
        entries=entries,
        not_run=not_run,
        suites=runs_on,
        periods=periods,
        const_gain=const,
        score_refs=score_refs,
        settings={"quick": quick, "version": __version__, "agents_failed": failed},
    )
    if series:
        result.series, result.spectra = figure_series.record(
            result, entries_by_period[periods[0]] + agent_list
        )
        result.learning = figure_series.learning_references(agent_list)
    result.wall_s = time.perf_counter() - t0
    return result
