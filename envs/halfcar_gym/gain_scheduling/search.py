"""A searched, non-learned gain schedule: the causal state-feedback law
:class:`~halfcar_gym.policies.FeatureGainSchedule` with its weights found by CMA-ES.

Between the train-chosen constant (:mod:`halfcar_gym.gain_scheduling.constants`) and a learned
scheduler sits a schedule of a few parameters searched directly on the objective: the gain
action as a clipped linear function of the sliding surfaces' magnitudes, their reaching products
``S·Ṡ`` (what the RBF scheduler adapts on) and the body rates. :func:`search_schedule` starts
CMA-ES (the ``cma`` package, the ``bench`` extra) at the train-chosen constant of the same action
set (the bias column; every feature weight 0) and minimises the same score: the mean over suites
of mean cost / mean passive cost on the training seeds
(:data:`~halfcar_gym.gain_scheduling.constants.TRAINING_SEEDS`, disjoint from every suite), every
suite's scenarios with their faults. Every candidate of one
generation runs as the cars of one vector env per scenario, in lock step.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from .. import _registration
from .. import evaluate as ev
from ..policies import ConstantGainPolicy, FeatureGainSchedule
from . import constants as gc


class _Population:
    """Car ``c·S + k`` of a batch runs candidate ``c`` (weights ``(C, A, 1 + F)``) on seed ``k``."""

    def __init__(self, weights: np.ndarray, scales: np.ndarray, per_candidate: int, schedule: str):
        self.weights = np.repeat(np.asarray(weights, dtype=np.float64), per_candidate, axis=0)
        self.scales = scales
        self.env_kwargs = gc.env_overrides(schedule)

    def predict(
        self, observation: np.ndarray, state: Any = None, episode_start: Any = None, deterministic=True
    ):
        f = FeatureGainSchedule.features(observation) / self.scales
        reps = len(f) // len(self.weights)
        w = np.tile(self.weights, (reps, 1, 1))
        a = w[:, :, 0] + np.einsum("naf,nf->na", w[:, :, 1:], f)
        return np.clip(a, -1.0, 1.0).astype(np.float32), state


class _FeatureRecorder(ConstantGainPolicy):
    """A constant action that also keeps the features of every observation it is shown."""

    def __init__(self, action: Sequence[float]):
        super().__init__(action)
        self.seen: list[np.ndarray] = []

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        self.seen.append(FeatureGainSchedule.features(np.atleast_2d(observation)))
        return super().predict(observation, state, episode_start, deterministic)


def feature_scales(jobs: list, action: Sequence[float], period: float, schedule: str) -> np.ndarray:
    """RMS of each feature of :class:`FeatureGainSchedule` under the constant ``action`` on
    ``jobs`` (the scale a unit weight refers to)."""
    rec = _FeatureRecorder(action)
    for _, sc, seeds in jobs:
        ev.run_env(
            rec,
            [(sc, seeds)],
            control_period=period,
            env_overrides=gc.env_overrides(schedule),
            env_id=_registration.BENCHMARK_GAIN_ENV_ID,
        )
    x = np.concatenate(rec.seen)
    return np.sqrt(np.mean(x * x, axis=0)) + 1e-12


@dataclass
class ScheduleSearch:
    """The searched schedule and how it was found."""

    schedule: str
    #: The best weights, ``(A, 1 + F)``, and the feature scales they refer to.
    weights: np.ndarray
    scales: np.ndarray
    #: Mean over the suites of mean cost / mean passive cost on the search seeds.
    score: float
    #: The same for the starting constant (the train-chosen constant's search score).
    start_score: float
    per_suite: dict[str, float]
    evaluations: int
    seeds: tuple[int, ...]
    history: list[float] = field(default_factory=list, repr=False)

    def policy(self) -> FeatureGainSchedule:
        """The schedule as a policy of gain mode."""
        return FeatureGainSchedule(self.weights, self.scales)


def search_schedule(
    schedule: str = "gains",
    *,
    start: Sequence[float] | None = None,
    period: float = 0.01,
    seeds: Sequence[int] = gc.TRAINING_SEEDS,
    suites: Sequence[gc.SuiteSpec] = gc.SUITES,
    duration: float | None = 5.0,
    generations: int = 30,
    popsize: int | None = None,
    sigma0: float = 0.3,
    seed: int = 0,
) -> ScheduleSearch:
    """CMA-ES over the weights of :class:`FeatureGainSchedule` for ``schedule``, starting at the
    constant ``start`` (default: :func:`~halfcar_gym.gain_scheduling.constants.train_chosen_constant` of the
    same action set) and scored like it (see the module docs). ``duration``: s per run (default
    5, the search's budget; ``None``: the scenarios' own). Needs ``cma`` (the ``bench`` extra)."""
    try:
        import cma
    except ImportError as e:  # pragma: no cover - the bench extra
        raise ImportError("search_schedule needs cma: pip install 'halfcar-gym[bench]'") from e
    if generations < 1:
        raise ValueError(f"generations = {generations}: expected >= 1")
    a_dim = gc.action_dim(schedule)
    if start is None:
        start = gc.train_chosen_constant(
            schedule, period=period, seeds=seeds, suites=suites, duration=duration
        ).action
    start = np.asarray(start, dtype=np.float64)
    if start.shape != (a_dim,):
        raise ValueError(f"start = {start.tolist()}: expected {a_dim} actions for {schedule!r}")
    jobs = gc.suite_jobs(suites, seeds)
    if duration is not None:
        jobs = [(n, replace(sc, duration=float(duration)), s) for n, sc, s in jobs]
    passive = gc.passive_costs(jobs, period)
    names = [n for n, _, _ in jobs]
    scales = feature_scales(jobs, start, period, schedule)
    n_feat = len(FeatureGainSchedule.FEATURES)

    def ratios(w: np.ndarray) -> dict[str, np.ndarray]:
        costs = gc.candidate_costs(
            lambda per: _Population(w, scales, per, schedule), len(w), jobs, period, schedule
        )
        return gc.suite_ratios(costs, names, passive)

    def score(w: np.ndarray) -> np.ndarray:
        return np.mean(list(ratios(w).values()), axis=0)

    # The search vector: a bias offset and the feature weights per action.
    dim = a_dim * (1 + n_feat)

    def weights_of(x: np.ndarray) -> np.ndarray:
        w = np.asarray(x, dtype=np.float64).reshape(len(x), a_dim, 1 + n_feat).copy()
        w[:, :, 0] += start
        return w

    start_score = float(score(weights_of(np.zeros((1, dim))))[0])
    opts = {"seed": seed + 1, "verbose": -9, "maxiter": generations}
    if popsize is not None:
        opts["popsize"] = popsize
    es = cma.CMAEvolutionStrategy(np.zeros(dim), sigma0, opts)
    best_x, best = np.zeros(dim), start_score
    history = [start_score]
    evaluations = 1
    while not es.stop():
        xs = es.ask()
        s = score(weights_of(np.array(xs)))
        evaluations += len(xs)
        es.tell(xs, s.tolist())
        if s.min() < best:
            best, best_x = float(s.min()), np.array(xs[int(np.argmin(s))])
        history.append(float(s.min()))
    w = weights_of(best_x[None, :])
    per = {k: float(v[0]) for k, v in ratios(w).items()}
    return ScheduleSearch(
        schedule, w[0], scales, best, start_score, per, evaluations, tuple(int(s) for s in seeds), history
    )
