"""Scores aggregated across tasks and training seeds with rliable (Agarwal et al., "Deep RL at the
edge of the statistical precipice", NeurIPS 2021): interquartile mean (IQM), mean, median and
optimality gap with stratified bootstrap 95 % intervals, performance profiles, and the
probability of improvement over a comparator.

A task is one scenario of one suite at the main control period; a run is one training seed on
one evaluation car (seed), so a controller has as many runs as the tasks' common evaluation seeds
and an agent trained with several seeds that many times more. Agents are grouped by training
seed: runs named ``<name>-s<seed>`` whose record says ``seed`` join the group ``<name>`` (the
shipped agent of that name is its seed in its record). Tasks where some policy has no score (no
headroom, :mod:`.scores`) are left out, and named.

Needs rliable (the ``bench`` extra); :func:`aggregate` returns None without it.
"""

from __future__ import annotations

import csv
import math
import re
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .entries import PASSIVE
from .report import BenchmarkResult
from .scores import MIN_GAIN, SCORE, SCORE_REFERENCE

#: Bootstrap resamples of the aggregate intervals (full, quick setting).
REPS, REPS_QUICK = 2000, 500
#: Resamples of the probability of improvement (a Mann-Whitney statistic per task and resample:
#: the slow one).
IMPROVEMENT_REPS, IMPROVEMENT_REPS_QUICK = 500, 100
#: The comparator of the probability of improvement: the optimum on what the sensors see.
IMPROVEMENT_OVER = "lqg"
#: The performance profile's thresholds, score.
TAUS = np.linspace(-25.0, 125.0, 151)
#: The aggregate metrics, in table order.
METRIC_NAMES: tuple[str, ...] = ("IQM", "mean", "median", "optimality gap")
#: The raw runs' CSV columns.
RUNS_COLUMNS: tuple[str, ...] = (
    "policy",
    "group",
    "training_seed",
    "mode",
    "period",
    "suite",
    "scenario",
    "fault_kind",
    "seed",
    "cost",
    SCORE,
)


@dataclass
class Aggregates:
    """What :func:`aggregate` computed.

    Attributes:
        groups: group label -> its entries' labels (one per training seed).
        tasks: ``(suite, scenario)`` in column order; ``dropped``: tasks left out, with why.
        seeds: the evaluation seeds every task shares.
        scores: group -> runs × tasks score matrix.
        point, interval: group -> the :data:`METRIC_NAMES` estimates and their 95 % intervals
            (2 × 4: low, high).
        improvement: group -> (P(group > comparator), low, high) of the learned ``agents``;
            ``comparator``: its label.
        reps: bootstrap resamples (aggregates, improvement).
    """

    groups: dict[str, list[str]]
    tasks: list[tuple[str, str]]
    dropped: dict[tuple[str, str], str]
    seeds: list[int]
    scores: dict[str, np.ndarray]
    point: dict[str, np.ndarray] = field(default_factory=dict)
    interval: dict[str, np.ndarray] = field(default_factory=dict)
    improvement: dict[str, tuple[float, float, float]] = field(default_factory=dict)
    agents: list[str] = field(default_factory=list)
    comparator: str = IMPROVEMENT_OVER
    reps: tuple[int, int] = (REPS, IMPROVEMENT_REPS)
    period: float = math.nan


@contextmanager
def _seeded_bootstrap() -> Iterator[None]:
    """rliable hands arch's bootstrap a ``RandomState`` (our seed, for repeatable intervals), which
    arch 7 deprecates with a FutureWarning; silence only that one."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="random_state is deprecated", category=FutureWarning)
        yield


def group_of(label: str, meta: dict[str, Any]) -> tuple[str, Any]:
    """An entry's group and training seed: ``<name>-s<seed>`` (``seed`` in its record) joins
    ``<name>``; anything else is its own group (seed from the record, if any)."""
    seed = meta.get("seed")
    name = label.removeprefix("agent:")
    if seed is not None:
        m = re.fullmatch(rf"(.+)-s{int(seed)}", name)
        if m:
            return m.group(1), seed
    return name, seed


def runs_table(result: BenchmarkResult) -> list[dict[str, Any]]:
    """Every run's cost and score with its group and training seed (:data:`RUNS_COLUMNS`)."""
    out = []
    for r in result.runs:
        e = result.entry(r["policy"])
        group, tseed = group_of(e.label, e.meta) if e.kind == "agent" else (e.label, None)
        out.append(
            {
                **{k: r[k] for k in ("policy", "mode", "period", "suite", "scenario", "fault_kind", "seed")},
                "group": group,
                "training_seed": "" if tseed is None else tseed,
                "cost": r["cost"],
                SCORE: r.get(SCORE, math.nan),
            }
        )
    return out


def write_runs_csv(result: BenchmarkResult, path: str | Path) -> Path:
    """The raw per-run costs and scores as CSV (NaN empty), for others to recompute aggregates."""
    path = Path(path)
    with path.open("w", newline="", encoding="utf-8") as f:
        w = csv.DictWriter(f, fieldnames=list(RUNS_COLUMNS), lineterminator="\n")
        w.writeheader()
        for row in runs_table(result):
            w.writerow({k: ("" if isinstance(v, float) and math.isnan(v) else v) for k, v in row.items()})
    return path


def score_matrices(
    result: BenchmarkResult, period: float | None = None
) -> tuple[
    dict[str, list[str]], list[tuple[str, str]], dict[tuple[str, str], str], list[int], dict[str, np.ndarray]
]:
    """``(groups, tasks, dropped, seeds, scores)`` of :class:`Aggregates` at ``period`` (default
    the main one)."""
    p = result.periods[0] if period is None else period
    table = [r for r in runs_table(result) if abs(r["period"] - p) < 1e-12]
    groups: dict[str, list[str]] = {}
    for r in table:
        members = groups.setdefault(r["group"], [])
        if r["policy"] not in members:
            members.append(r["policy"])
    by = {(r["policy"], r["suite"], r["scenario"], r["seed"]): r[SCORE] for r in table}
    tasks = list(dict.fromkeys((r["suite"], r["scenario"]) for r in table))
    seeds_of = {t: sorted({r["seed"] for r in table if (r["suite"], r["scenario"]) == t}) for t in tasks}
    common = sorted(set.intersection(*(set(s) for s in seeds_of.values()))) if tasks else []
    dropped: dict[tuple[str, str], str] = {}
    for t in tasks:
        missing = [
            lab
            for members in groups.values()
            for lab in members
            if any(math.isnan(by.get((lab, *t, s), math.nan)) for s in common)
        ]
        if PASSIVE in missing:
            dropped[t] = (
                f"no headroom: {SCORE_REFERENCE} gains < {MIN_GAIN:.0%} of passive's cost on some car"
            )
        elif missing:
            dropped[t] = f"no score for {', '.join(missing)}"
    kept = [t for t in tasks if t not in dropped]
    scores = {
        g: np.array([[by[(lab, *t, s)] for t in kept] for lab in members for s in common], dtype=float)
        for g, members in groups.items()
    }
    return groups, kept, dropped, common, scores


def aggregate(
    result: BenchmarkResult, *, reps: int | None = None, improvement_reps: int | None = None, seed: int = 0
) -> Aggregates | None:
    """The aggregates of ``result`` at its main control period (None without rliable, or without
    scored tasks); ``reps`` default :data:`REPS` (:data:`REPS_QUICK` in the quick setting)."""
    try:
        from rliable import library as rly
        from rliable import metrics
    except ImportError:
        return None
    groups, tasks, dropped, seeds, scores = score_matrices(result)
    if not tasks:
        return None
    quick = bool(result.settings.get("quick"))
    reps = reps or (REPS_QUICK if quick else REPS)
    improvement_reps = improvement_reps or (IMPROVEMENT_REPS_QUICK if quick else IMPROVEMENT_REPS)

    def estimates(s: np.ndarray) -> np.ndarray:
        return np.array(
            [
                metrics.aggregate_iqm(s),
                metrics.aggregate_mean(s),
                metrics.aggregate_median(s),
                metrics.aggregate_optimality_gap(s, 100.0),
            ]
        )

    with _seeded_bootstrap():
        point, interval = rly.get_interval_estimates(
            scores, estimates, reps=reps, random_state=np.random.RandomState(seed)
        )
    learned = [g for g, members in groups.items() if result.entry(members[0]).kind == "agent"]
    agg = Aggregates(
        groups,
        tasks,
        dropped,
        seeds,
        scores,
        point=dict(point),
        interval=dict(interval),
        agents=learned,
        reps=(reps, improvement_reps),
        period=result.periods[0],
    )
    if IMPROVEMENT_OVER in scores:
        pairs = {g: (scores[g], scores[IMPROVEMENT_OVER]) for g in learned}
        if pairs:
            with _seeded_bootstrap():
                p_point, p_int = rly.get_interval_estimates(
                    pairs,
                    metrics.probability_of_improvement,
                    reps=improvement_reps,
                    random_state=np.random.RandomState(seed),
                )
            agg.improvement = {g: (float(p_point[g]), *(float(v) for v in np.ravel(p_int[g]))) for g in pairs}
    return agg


def by_iqm(agg: Aggregates, groups: Any = None) -> list[str]:
    """``groups`` (default every group) from the highest IQM down."""
    return sorted(agg.point if groups is None else groups, key=lambda g: -agg.point[g][0])


def markdown(agg: Aggregates) -> str:
    """The aggregate table (a row per group, best IQM first) with its caption."""
    n_runs = {g: s.shape[0] for g, s in agg.scores.items()}
    head = ["policy", "runs", *METRIC_NAMES, f"P(better than {agg.comparator})"]
    lines = [caption(agg), "", "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for g in by_iqm(agg):
        cells = [g, str(n_runs[g])]
        for i in range(len(METRIC_NAMES)):
            lo, hi = agg.interval[g][0][i], agg.interval[g][1][i]
            cells.append(f"{agg.point[g][i]:.1f} [{lo:.1f}, {hi:.1f}]")
        imp = agg.improvement.get(g)
        cells.append("–" if imp is None else f"{imp[0]:.2f} [{imp[1]:.2f}, {imp[2]:.2f}]")
        lines.append("| " + " | ".join(cells) + " |")
    if agg.dropped:
        lines += [
            "",
            "Tasks left out: " + "; ".join(f"{s}/{sc} ({why})" for (s, sc), why in agg.dropped.items()),
        ]
    return "\n".join(lines) + "\n"


#: The aggregates' CSV columns: one row per group and metric.
AGGREGATES_COLUMNS: tuple[str, ...] = ("policy", "kind", "runs", "metric", "estimate", "low", "high")


def write_csv(agg: Aggregates, path: str | Path) -> Path:
    """The aggregate table as CSV: a row per group and metric (:data:`METRIC_NAMES`, then
    ``P(better than <comparator>)`` for the agents), point estimate and 95 % interval."""
    path = Path(path)
    with path.open("w", newline="", encoding="utf-8") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(AGGREGATES_COLUMNS)
        for g in by_iqm(agg):
            kind, runs = ("agent" if g in agg.agents else "controller"), agg.scores[g].shape[0]
            for i, metric in enumerate(METRIC_NAMES):
                lo, hi = agg.interval[g][0][i], agg.interval[g][1][i]
                w.writerow([g, kind, runs, metric, f"{agg.point[g][i]:.4f}", f"{lo:.4f}", f"{hi:.4f}"])
            if g in agg.improvement:
                w.writerow(
                    [
                        g,
                        kind,
                        runs,
                        f"P(better than {agg.comparator})",
                        *(f"{v:.4f}" for v in agg.improvement[g]),
                    ]
                )
    return path


def caption(agg: Aggregates) -> str:
    n_seeds = len(agg.seeds)
    return (
        f"Scores aggregated with rliable over {len(agg.tasks)} tasks (scenarios of "
        f"{len({s for s, _ in agg.tasks})} suites at {agg.period * 1e3:g} ms control) × runs (training "
        f"seeds × the {n_seeds} evaluation seeds every task shares); score 0 = passive, 100 = "
        f"{SCORE_REFERENCE} (the optimum told the faults; lqr on a healthy car); point estimates with "
        f"stratified bootstrap 95 % intervals ({agg.reps[0]} resamples); optimality gap = mean "
        f"shortfall below 100 (lower is better); P(better than {agg.comparator}) = probability that a "
        f"run of the agent scores above a run of {agg.comparator} on a task, averaged over tasks "
        f"({agg.reps[1]} resamples)."
    )


#: The controllers whose performance profiles :func:`plot` draws by default (those present), and
#: how many of the best agents (by IQM) beside them: ten curves, ten distinct colours.
PROFILE_CONTROLLERS: tuple[str, ...] = (PASSIVE, "lqr", "lqg", "lqg_ftc", "rbf_fosmc_ftc")
PROFILE_AGENTS = 5


def profiled(agg: Aggregates) -> list[str]:
    """The groups :func:`plot` profiles by default: :data:`PROFILE_CONTROLLERS` and the
    :data:`PROFILE_AGENTS` agents of the highest IQM."""
    best = by_iqm(agg, agg.agents)[:PROFILE_AGENTS]
    return [*best, *(g for g in PROFILE_CONTROLLERS if g in agg.scores)]


def plot(agg: Aggregates, path: str | Path, *, highlight: list[str] | None = None) -> Path:
    """``path``: the IQM with its interval per group (left) and the performance profiles (the
    fraction of runs scoring above τ) of ``highlight`` (right; default :func:`profiled`)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from rliable import library as rly
    from rliable import plot_utils

    order = by_iqm(agg)[::-1]  # the best at the top of the plot
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(12, max(4.0, 0.28 * len(order) + 1.5)))
    y = np.arange(len(order))
    lo = np.array([agg.interval[g][0][0] for g in order])
    hi = np.array([agg.interval[g][1][0] for g in order])
    mid = np.array([agg.point[g][0] for g in order])
    is_agent = np.array([g in agg.agents for g in order])
    for mask, marker, label in ((~is_agent, "o", "controllers"), (is_agent, "^", "learned agents")):
        ax.errorbar(
            mid[mask],
            y[mask],
            xerr=[mid[mask] - lo[mask], hi[mask] - mid[mask]],
            fmt=marker,
            capsize=3,
            label=label,
        )
    for x, name in ((0.0, "passive"), (100.0, SCORE_REFERENCE)):
        ax.axvline(x, color="0.5", ls="--", lw=0.8)
        ax.annotate(name, (x, 1.0), xycoords=("data", "axes fraction"), ha="center", va="bottom", fontsize=8)
    ax.set_yticks(y, order, fontsize=8)
    ax.set_xlabel("IQM of the score (0 = passive, 100 = reference)")
    ax.legend(loc="lower right", fontsize=8)
    shown = [g for g in dict.fromkeys(highlight or profiled(agg)) if g in agg.scores]
    profiles, cis = rly.create_performance_profile({g: agg.scores[g] for g in shown}, TAUS, reps=200)
    palette = plt.get_cmap("tab10").colors
    plot_utils.plot_performance_profiles(
        profiles,
        TAUS,
        performance_profile_cis=cis,
        colors={g: palette[i % len(palette)] for i, g in enumerate(shown)},
        linestyles={g: "solid" if g in agg.agents else "dashed" for g in shown},
        xlabel=r"score threshold $\tau$ (0 = passive, 100 = reference)",
        ylabel=r"fraction of runs with score > $\tau$",
        labelsize="medium",
        ticklabelsize="medium",
        ax=ax2,
    )
    ax2.legend(
        fontsize=7,
        loc="lower left",
        title=("solid: agents" if highlight else f"solid: the {PROFILE_AGENTS} best agents by IQM")
        + "; dashed: controllers",
        title_fontsize=7,
    )
    n = {g: agg.scores[g].shape[0] for g in order}
    fig.suptitle(
        f"Scores over {len(agg.tasks)} tasks at {agg.period * 1e3:g} ms; runs per policy "
        f"{min(n.values())}-{max(n.values())}; 95 % stratified bootstrap intervals",
        fontsize=10,
    )
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
