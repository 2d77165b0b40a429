"""The open-loop bound of gain scheduling: one episode's gain-mode action sequence optimised
directly, knowing the road and the fault in advance.

No causal scheduler of an action set can beat the best action *sequence* of the same episode: it
sees the road as it comes, the sequence is chosen with the whole episode known. So the best
sequence bounds what scheduling that action set can buy under the law, whatever the scheduler
(RBF, learned or searched). :func:`open_loop_bound` holds the action constant over blocks of
``block`` seconds and searches the blocks' values by CMA-ES (the ``cma`` package, the ``bench``
extra), one search per (scenario, road seed), every search's candidates run together as the cars
of one vector env per generation. It starts at a constant action (e.g. the train-chosen
constant), so the found sequence is never worse than that constant on its own road. CMA-ES may
stop short of the true optimum of the sequence: the figure is the best sequence found, a bound
that the true open-loop optimum can only lower.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from .. import _registration
from .. import evaluate as ev
from ..scenarios import Scenario
from . import constants as gc


@dataclass
class OpenLoopBound:
    """The best action sequence found for each (scenario, road seed) and its cost."""

    schedule: str
    block: float
    #: ``(scenario name, seed)`` per search, in the order of the arrays below.
    runs: list[tuple[str, int]]
    #: Best sequence per run, ``(runs, blocks, A)``, actions in [-1, 1].
    sequences: np.ndarray
    #: Mean cost per control period of the best sequence / of the starting constant, per run.
    cost: np.ndarray
    start_cost: np.ndarray
    #: Passive cost per control period on the same road, per run.
    passive: np.ndarray
    generations: int
    evaluations: int
    #: Per generation: mean over runs of the best cost so far / passive.
    history: list[float] = field(default_factory=list, repr=False)

    @property
    def ratio(self) -> np.ndarray:
        """Cost / passive cost per run."""
        return self.cost / self.passive


def open_loop_bound(
    scenarios: Sequence[Scenario],
    seeds: Sequence[int],
    schedule: str = "gains_damper",
    *,
    start: Sequence[float],
    block: float = 0.1,
    period: float = 0.01,
    duration: float = 5.0,
    generations: int = 300,
    popsize: int = 24,
    sigma0: float = 0.3,
    seed: int = 0,
) -> OpenLoopBound:
    """CMA-ES over the block-constant action sequence of each ``(scenario, seed)`` episode of
    ``duration`` s on the benchmark gain env (its reward, ``schedule``), from the constant
    ``start`` (see the module docs). ``block``: s per block, a whole number of control periods."""
    try:
        import cma
    except ImportError as e:  # pragma: no cover - the bench extra
        raise ImportError("open_loop_bound needs cma: pip install 'halfcar-gym[bench]'") from e
    a_dim = gc.action_dim(schedule)
    start = np.asarray(start, dtype=np.float64)
    if start.shape != (a_dim,):
        raise ValueError(f"start = {start.tolist()}: expected {a_dim} actions for {schedule!r}")
    if np.any(np.abs(start) > 1.0):
        raise ValueError(f"start = {start.tolist()}: expected every action in [-1, 1]")
    block_steps = round(block / period)
    if block_steps < 1 or abs(block_steps * period - block) > 1e-9:
        raise ValueError(f"block = {block} s: expected a whole number (>= 1) of periods of {period} s")
    if generations < 1 or popsize < 2:
        raise ValueError(f"generations = {generations}, popsize = {popsize}: expected >= 1 and >= 2")
    steps = round(duration / period)
    blocks = -(-steps // block_steps)
    dim = blocks * a_dim
    # Scenario-major: run i·S + j is scenario i on seed j.
    timed = [replace(sc, duration=float(duration)) for sc in scenarios]
    seeds = [int(s) for s in seeds]
    runs = [(sc, s) for sc in timed for s in seeds]
    if not runs:
        raise ValueError("expected at least one scenario and one seed")
    # The runs' scenario names say which run is which.
    if len({sc.name for sc in scenarios}) != len(scenarios):
        raise ValueError(f"scenarios {[sc.name for sc in scenarios]}: expected distinct names")
    n = len(seeds)
    passive = gc.passive_costs([("", sc, seeds) for sc in timed], period).ravel()

    def costs(per_run: list[np.ndarray]) -> list[np.ndarray]:
        """Cost of each candidate sequence ``(C, blocks, A)`` of each run, all in one lock step:
        one batch per scenario, its runs' candidates side by side."""
        jobs = [
            (sc, [seeds[j] for j in range(n) for _ in range(len(per_run[i * n + j]))])
            for i, sc in enumerate(timed)
        ]
        out = ev.run_env(
            gc._SequenceTable(np.concatenate(per_run), block_steps, schedule),
            jobs,
            control_period=period,
            env_overrides=gc.env_overrides(schedule),
            env_id=_registration.BENCHMARK_GAIN_ENV_ID,
        )
        flat = np.array([r["cost"] for job in out for r in job])
        return np.split(flat, np.cumsum([len(c) for c in per_run])[:-1])

    def sequences(xs: np.ndarray) -> np.ndarray:
        return np.clip(start[None, None, :] + np.asarray(xs).reshape(len(xs), blocks, a_dim), -1.0, 1.0)

    zero = np.zeros((1, dim))
    start_cost = np.array([c[0] for c in costs([sequences(zero)] * len(runs))])
    opts = {
        "verbose": -9,
        "popsize": int(popsize),
        "bounds": [list(-1.0 - np.tile(start, blocks)), list(1.0 - np.tile(start, blocks))],
    }
    searches = [
        cma.CMAEvolutionStrategy(np.zeros(dim), sigma0, {**opts, "seed": seed + 1 + k})
        for k in range(len(runs))
    ]
    best_x = [np.zeros(dim) for _ in runs]
    best = start_cost.copy()
    history = [float(np.mean(best / passive))]
    evaluations = len(runs)
    for _ in range(generations):
        xs = [np.array(es.ask()) for es in searches]
        scores = costs([sequences(x) for x in xs])
        for k, (es, x, s) in enumerate(zip(searches, xs, scores, strict=True)):
            es.tell(list(x), s.tolist())
            i = int(np.argmin(s))
            if s[i] < best[k]:
                best[k], best_x[k] = float(s[i]), x[i].copy()
        evaluations += sum(len(x) for x in xs)
        history.append(float(np.mean(best / passive)))
    return OpenLoopBound(
        schedule,
        float(block),
        [(sc.name, s) for sc, s in runs],
        np.stack([sequences(x[None, :])[0] for x in best_x]),
        best,
        start_cost,
        passive,
        int(generations),
        evaluations,
        history,
    )
