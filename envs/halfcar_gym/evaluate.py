"""Evaluation harness: policies × scenario suite × seeds → a tidy table of mean ± 95 % CI.

    >>> from halfcar_gym import evaluate as ev
    >>> table = ev.evaluate(["smc", "gasmc", "rbf_fosmc"], "paper-healthy", seeds=range(10), baseline="smc")
    >>> print(table.to_markdown())
    >>> table.to_csv("table.csv")

Policies (``policies`` is a list of specs, or a mapping label → spec):

* a name of ``CONTROLLER_NAMES`` (``passive``, ``smc``, ``fosmc``, ``rbf_fosmc``,
  ``rbf_fosmc_ftc``) or of a tuned baseline (``gasmc``, ``psftc``; see :mod:`halfcar_gym.baselines`);
* a dict ``{"controller": name, **controller_params}`` (overrides of ``controller_defaults``);
* an object with SB3-style ``predict(obs, state, episode_start, deterministic) -> (actions, state)``,
  or a factory ``env -> such object`` (e.g. ``lambda env: ReferencePolicy(env, "smc")``).

Named controllers (the first two kinds) run through :func:`halfcar_gym.simulate` (one car per
scenario × seed, GIL released, a thread per core); ``predict`` policies run on the native vector
env (:func:`run_env`), one car per seed, one batch per scenario (the batches of one policy
stepped in lock step, a shared ``predict`` object asked once per step for all of them), with
``terminate_on_travel=False`` so every run lasts the scenario's duration. For vector-env runs
``body_acc_wk`` is NaN (the Wk filter is only in ``simulate``), ``travel_hits``/``peak_force``
are sampled every control period instead of every plant step, and one more metric is collected:
``cost``, the episode cost, the mean over the episode's control periods of −reward (the env's
own reward; no termination penalty since the travel limit does not end the episode). Named
controller runs have ``cost`` = NaN when a table mixes both kinds.

The env of a ``predict`` policy (:func:`env_settings`): the policy's own ``env_kwargs`` if it
has that attribute (a dict, e.g. a shipped agent's: ``action_mode``, ``control_period``,
``observe``, ``observe_fault``, ``preview``, ``reward_weights``, ...), then ``env_overrides``
(e.g. ``{"action_mode": "gain"}`` for ``lambda env: RbfGainScheduler(env)``), then the
scenario's road, faults, params, ``dt`` and episode length, domain randomisation off. The control
period is the policy's ``env_kwargs["control_period"]`` if it has one (the scenario's duration
must then be a multiple of it), else ``env_control_period``; the env id the policy's ``env_id``
if it has one and it is registered, else ``halfcar_gym/HalfCar-v0``; the kwargs above override
the registered ones (a registered id brings only its other defaults, e.g. the reward weights).

Statistics, per policy, scenario and metric over the seeds (``n`` runs): mean, sample standard
deviation, the 95 % confidence interval of the mean with Student's t (``t_{0.975, n-1} s/√n``),
and the improvement against ``baseline`` in percent, **paired over seeds**: for each seed
``100 (b − x)/b`` (positive = smaller than the baseline, the paper's "decreased by"), then its
mean and 95 % CI. With more than one scenario, rows with ``scenario = "*"`` pool every
scenario × seed pair. The t quantile is computed here (no scipy at runtime; see
:func:`t_quantile`).
"""

from __future__ import annotations

import csv
import io
import math
import os
from collections.abc import Callable, Iterable, Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from ._core import CONTROLLER_NAMES, INDICATORS, WkFilterBank, default_params
from .baselines import BASELINES, load_baseline
from .scenarios import Scenario, Suite, load

__all__ = [
    "ENV_METRICS",
    "METRICS",
    "Table",
    "ci95",
    "env_settings",
    "evaluate",
    "merge",
    "paired_improvement",
    "resolve",
    "run_env",
    "run_named",
    "t_quantile",
]

#: Metrics collected per run: the six RMS indicators, ISO 2631 Wk-weighted body acceleration
#: (m/s²), travel-limit hits (plant steps beyond the travel limit, both axles) and peak
#: delivered force (N, larger axle).
METRICS: tuple[str, ...] = (*INDICATORS, "body_acc_wk", "travel_hits", "peak_force")

#: Metrics of vector-env (``predict``) runs: :data:`METRICS` plus ``cost``, the mean over the
#: episode's control periods of −reward (NaN for ``simulate`` runs).
ENV_METRICS: tuple[str, ...] = (*METRICS, "cost")

#: How the Wk RMS of env runs (``body_acc_wk`` of :func:`run_env`) relates to ``simulate``'s, as
#: measured by ``scripts/results/wk_control_rate.py`` (paper-healthy, class B at 60 km/h, 10 s, seeds 0-4).
WK_CONTROL_RATE_NOTE = (
    "Wk body_acc of env runs is the ISO 2631-1 Wk-weighted RMS of the body acceleration sampled "
    "once per control period (the env's info), not at the 1 ms plant step as in simulate. Against "
    "simulate's value on the same car, road and controller (paper-healthy, 10 s, seeds 0-4, "
    "scripts/results/wk_control_rate.py) the mean difference is -0.02 % (passive), -1.4 % (lqr) and "
    "+0.6 % (rbf_fosmc_ftc) at 2 ms, and -1.1 % (passive), -2.5 % (rbf_fosmc_ftc) and -10.9 % "
    "(lqr; worst seed -11.7 %) at 10 ms, where samples at the ends of the control periods miss the "
    "acceleration steps of the held actuator force (unweighted, those samples read 9.2 % low for "
    "lqr). Compare Wk across policies at 2 ms; at 10 ms it favours policies with large force steps."
)

#: Metrics for which the improvement % is computed (the rest are counts or peaks).
IMPROVABLE: tuple[str, ...] = (*INDICATORS, "body_acc_wk", "cost")


# ---- statistics ----------------------------------------------------------------------------------
def _betacf(a: float, b: float, x: float) -> float:
    """Continued fraction of the regularised incomplete beta function (modified Lentz)."""
    tiny = 1e-300
    qab, qap, qam = a + b, a + 1.0, a - 1.0
    c, d = 1.0, 1.0 - qab * x / qap
    d = 1.0 / (d if abs(d) > tiny else tiny)
    h = d
    for m in range(1, 300):
        m2 = 2 * m
        aa = m * (b - m) * x / ((qam + m2) * (a + m2))
        d = 1.0 + aa * d
        d = 1.0 / (d if abs(d) > tiny else tiny)
        c = 1.0 + aa / c if abs(c) > tiny else 1.0 + aa / tiny
        h *= d * c
        aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2))
        d = 1.0 + aa * d
        d = 1.0 / (d if abs(d) > tiny else tiny)
        c = 1.0 + aa / c if abs(c) > tiny else 1.0 + aa / tiny
        delta = d * c
        h *= delta
        if abs(delta - 1.0) < 1e-15:
            break
    return h


def _betainc(a: float, b: float, x: float) -> float:
    """Regularised incomplete beta I_x(a, b)."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    ln = math.lgamma(a + b) - math.lgamma(a) - math.lgamma(b) + a * math.log(x) + b * math.log1p(-x)
    front = math.exp(ln)
    if x < (a + 1.0) / (a + b + 2.0):
        return front * _betacf(a, b, x) / a
    return 1.0 - front * _betacf(b, a, 1.0 - x) / b


def _t_cdf(t: float, df: float) -> float:
    tail = 0.5 * _betainc(df / 2.0, 0.5, df / (df + t * t))
    return 1.0 - tail if t >= 0 else tail


def t_quantile(p: float, df: float) -> float:
    """Quantile of Student's t with ``df`` degrees of freedom (``0 < p < 1``, ``df > 0``).

    Bisection on the CDF written with the regularised incomplete beta function (continued
    fraction), to ~1e-12: matches ``scipy.stats.t.ppf`` (tested) without making scipy (~40 MB) a
    runtime dependency for one number per table cell."""
    if not 0.0 < p < 1.0:
        raise ValueError(f"p = {p}: expected 0 < p < 1")
    if not df > 0:
        raise ValueError(f"df = {df}: expected df > 0")
    if p == 0.5:
        return 0.0
    if p < 0.5:
        return -t_quantile(1.0 - p, df)
    lo, hi = 0.0, 1.0
    while _t_cdf(hi, df) < p:
        hi *= 2.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if _t_cdf(mid, df) < p:
            lo = mid
        else:
            hi = mid
        if hi - lo < 1e-13 * max(1.0, hi):
            break
    return 0.5 * (lo + hi)


def ci95(values: Iterable[float]) -> tuple[float, float, float]:
    """``(mean, half_width, std)`` of ``values``: the 95 % CI of the mean is ``mean ± half_width``
    with ``half_width = t_{0.975, n-1} · std / √n`` (``std`` with ddof = 1). ``n = 1`` gives a NaN
    half-width and std; NaNs in ``values`` propagate."""
    v = np.asarray(list(values), dtype=float)
    n = v.size
    if n == 0:
        return math.nan, math.nan, math.nan
    mean = float(v.mean())
    if n < 2:
        return mean, math.nan, math.nan
    std = float(v.std(ddof=1))
    return mean, t_quantile(0.975, n - 1) * std / math.sqrt(n), std


def paired_improvement(values: Sequence[float], baseline: Sequence[float]) -> tuple[float, float]:
    """Improvement of ``values`` over ``baseline`` in percent, paired element by element (same
    seed): ``100 (b − x)/b`` per pair, returned as ``(mean, 95 % CI half-width)``."""
    x, b = np.asarray(values, dtype=float), np.asarray(baseline, dtype=float)
    if x.shape != b.shape:
        raise ValueError(f"paired_improvement: {x.shape} values against {b.shape} baseline values")
    with np.errstate(divide="ignore", invalid="ignore"):
        pct = 100.0 * (b - x) / b
    mean, half, _ = ci95(pct)
    return mean, half


# ---- policies ------------------------------------------------------------------------------------
@dataclass(frozen=True)
class NamedController:
    """A reference controller run through ``simulate``: ``controller`` of ``CONTROLLER_NAMES``
    with ``params`` overrides of ``controller_defaults``."""

    controller: str
    params: Mapping[str, Any] = field(default_factory=dict)


def resolve(spec: Any) -> NamedController | Any:
    """A policy spec as a :class:`NamedController` (names, tuned baseline names, dicts) or the
    spec itself (``predict`` objects and factories). Raises ValueError for unknown names."""
    if isinstance(spec, NamedController):
        return spec
    if isinstance(spec, str):
        if spec in CONTROLLER_NAMES:
            return NamedController(spec)
        if spec in BASELINES:
            name, params = load_baseline(spec)
            return NamedController(name, params)
        raise ValueError(
            f"policy {spec!r}: expected one of {list(CONTROLLER_NAMES) + list(BASELINES)}, a dict with "
            "'controller', or an object with predict()"
        )
    if isinstance(spec, Mapping):
        params = dict(spec)
        name = params.pop("controller", None)
        if name not in CONTROLLER_NAMES:
            raise ValueError(
                f"policy {spec!r}: a dict policy needs 'controller' = one of {list(CONTROLLER_NAMES)}"
            )
        return NamedController(name, params)
    if hasattr(spec, "predict") or callable(spec):
        return spec
    raise ValueError(f"policy {spec!r}: expected a name, a dict, or an object with predict()")


def _label(spec: Any, i: int) -> str:
    if isinstance(spec, str):
        return spec
    if isinstance(spec, Mapping):
        return str(spec.get("controller", f"policy{i}"))
    return getattr(spec, "name", None) or f"{type(spec).__name__}{i}"


def _metrics_of(result: Any) -> dict[str, float]:
    e = result.extra
    return {
        **{k: float(result.metrics[k]) for k in INDICATORS},
        "body_acc_wk": float(e["body_acc_wk"]),
        "travel_hits": float(e["travel_hits_front"] + e["travel_hits_rear"]),
        "peak_force": float(max(e["peak_force_front"], e["peak_force_rear"])),
    }


def run_named(
    jobs: Sequence[tuple[Scenario, NamedController, int]],
    *,
    duration: float | None = None,
    control_period: float | None = None,
    workers: int | None = None,
) -> list[dict[str, float]]:
    """Metrics (keys :data:`METRICS`) of each ``(scenario, controller, seed)`` job, in order, run
    through ``simulate`` on ``workers`` threads (default: all cores; the simulation releases the
    GIL). ``duration`` overrides the scenarios' duration (s)."""

    def one(job: tuple[Scenario, NamedController, int]) -> dict[str, float]:
        sc, nc, seed = job
        from .simulation import simulate

        r = simulate(
            nc.controller,
            duration=sc.duration if duration is None else duration,
            dt=sc.dt,
            road=sc.road,
            fault=sc.fault,
            seed=int(seed),
            params=dict(sc.params) or None,
            control_period=control_period,
            record=False,
            controller_params=dict(nc.params) or None,
        )
        return _metrics_of(r)

    workers = workers or os.cpu_count() or 1
    if workers == 1 or len(jobs) < 4:
        return [one(j) for j in jobs]
    with ThreadPoolExecutor(max_workers=workers) as pool:
        return list(pool.map(one, jobs, chunksize=max(1, len(jobs) // (8 * workers))))


def env_settings(
    spec: Any,
    sc: Scenario,
    *,
    control_period: float = 0.01,
    duration: float | None = None,
    env_overrides: Mapping[str, Any] | None = None,
    env_id: str | None = None,
) -> tuple[str, dict[str, Any]]:
    """``(env_id, make_vec kwargs)`` of the env ``spec`` (a ``predict`` object or a factory) is
    evaluated on for scenario ``sc``: ``spec.env_kwargs`` (if it has them) < ``env_overrides`` <
    the scenario's road, faults, params, ``dt`` and episode length (``duration`` default the
    scenario's), ``terminate_on_travel=False`` and ``randomisation=None`` unless overridden. The
    control period is ``env_overrides["control_period"]``, else the policy's, else
    ``control_period``. Raises ValueError if the duration is not a multiple of it."""
    own = getattr(spec, "env_kwargs", None)
    own = dict(own) if isinstance(own, Mapping) else {}
    over = dict(env_overrides or {})
    cp = float(over.get("control_period", own.get("control_period", control_period)))
    dur = sc.duration if duration is None else duration
    kw: dict[str, Any] = {k: v for k, v in own.items() if k != "render_mode"}
    kw.update(over)
    try:
        kw.update(replace(sc, duration=dur).env_kwargs(cp))
    except ValueError as e:
        raise ValueError(f"policy {_label(spec, 0)!r} on scenario {sc.name!r}: {e}") from e
    for key, default in (("terminate_on_travel", False), ("randomisation", None)):
        if key not in over:
            kw[key] = default
    from . import _registration

    default_id = _registration.ENV_ID
    if env_id is None:
        import gymnasium

        env_id = getattr(spec, "env_id", None)
        if env_id not in gymnasium.registry:  # e.g. a run saved under an id since renamed
            env_id = default_id
    return env_id, kw


def _reset(env: Any, seeds: Sequence[int]) -> Any:
    """Reset the vector env so that car i starts on ``seeds[i]``."""
    seeds = [int(s) for s in seeds]
    if seeds == list(range(seeds[0], seeds[0] + len(seeds))):
        return env.reset(seed=seeds[0])[0]
    return env.reset(seed=seeds)[0]


class _Batch:
    """One vector env (one scenario, a car per seed) and its per-car accumulators. A car's
    metrics are those of its first episode (a car that diverges early autoresets; the rest of
    its steps are ignored). ``body_acc_wk`` is the RMS of the Wk-weighted body acceleration
    sampled once per control period ``period`` (:class:`~halfcar_gym._core.WkFilterBank`; see
    :data:`WK_CONTROL_RATE_NOTE` for how it differs from ``simulate``'s plant-rate value)."""

    def __init__(self, env: Any, obs: Any, n: int, limit: float, record: Sequence[str], period: float):
        self.env, self.obs, self.n, self.limit = env, obs, n, limit
        self.wk = WkFilterBank(n, period)
        self.cost_sum = np.zeros(n)
        self.count = np.zeros(n)
        self.done = np.zeros(n, dtype=bool)
        self.rms = np.full((n, len(INDICATORS)), math.nan)
        self.peak = np.zeros(n)
        self.hits = np.zeros(n)
        self.starts = np.ones(n, dtype=bool)
        self.record = tuple(record)
        self.series: dict[str, list[np.ndarray]] = {k: [] for k in ("t", *self.record)}

    def step(self, actions: Any) -> None:
        obs, reward, term, trunc, info = self.env.step(actions)
        ended = np.logical_or(term, trunc)
        live = None if not self.done.any() else ~self.done
        reward = np.asarray(reward, dtype=float)
        force = np.abs(info["force"]).max(axis=1)
        over = (np.abs(info["defl_front"]) > self.limit).astype(float)
        over += np.abs(info["defl_rear"]) > self.limit
        self.wk.step(np.asarray(info["body_acc"], dtype=float), live=live)
        if live is None:  # every car still in its first episode (the usual case)
            self.cost_sum -= reward
            self.count += 1
            np.maximum(self.peak, force, out=self.peak)
            self.hits += over
        else:
            self.cost_sum[live] -= reward[live]
            self.count[live] += 1
            self.peak[live] = np.maximum(self.peak[live], force[live])
            self.hits[live] += over[live]
            ended &= live
        if ended.any():
            self.rms[ended] = np.asarray(info["episode_rms"], dtype=float)[ended]
            self.done |= ended
        self.starts = np.logical_or(term, trunc)
        self.obs = obs
        if self.record:
            self.series["t"].append(np.asarray(info["t"], dtype=float).copy())
            for k in self.record:
                self.series[k].append(np.asarray(info[k], dtype=float).copy())

    def results(self) -> list[dict[str, Any]]:
        out = []
        wk = self.wk.rms()
        for i in range(self.n):
            m: dict[str, Any] = {k: float(self.rms[i, j]) for j, k in enumerate(INDICATORS)}
            m.update(
                body_acc_wk=float(wk[i]),
                travel_hits=float(self.hits[i]),
                peak_force=float(self.peak[i]),
                cost=float(self.cost_sum[i] / self.count[i]) if self.count[i] else math.nan,
            )
            if self.record:
                m["series"] = {k: np.array([v[i] for v in vs]) for k, vs in self.series.items()}
            out.append(m)
        return out


def run_env(
    spec: Any,
    jobs: Sequence[tuple[Scenario, Sequence[int]]],
    *,
    control_period: float = 0.01,
    duration: float | None = None,
    env_overrides: Mapping[str, Any] | None = None,
    env_id: str | None = None,
    record: Sequence[str] = (),
) -> list[list[dict[str, Any]]]:
    """Metrics (keys :data:`ENV_METRICS`) of ``spec`` driving the native vector env: for each
    ``(scenario, seeds)`` job one batch with car i on ``seeds[i]`` for one episode; returns one
    list of per-seed dicts per job. The env is :func:`env_settings`'s. Batches of equal episode
    length run in lock step: a ``predict`` object is asked once per step for all their cars
    (observations concatenated), a factory ``env -> policy`` builds one policy per batch.
    ``record``: info keys (e.g. ``"body_acc"``) whose per-step values are returned under
    ``"series"`` (with ``"t"``), arrays of one value per control period."""
    import gymnasium as gym

    shared = hasattr(spec, "predict")
    batches: list[_Batch] = []
    steps: list[int] = []
    try:
        for sc, seeds in jobs:
            eid, kw = env_settings(
                spec,
                sc,
                control_period=control_period,
                duration=duration,
                env_overrides=env_overrides,
                env_id=env_id,
            )
            n = len(seeds)
            if n < 1:
                raise ValueError(f"scenario {sc.name!r}: expected at least one seed")
            env = gym.make_vec(eid, num_envs=n, vectorization_mode="vector_entry_point", **kw)
            limit = float(
                {**default_params(), **dict(sc.params), **dict(kw.get("params") or {})}["travel_limit"]
            )
            batches.append(_Batch(env, None, n, limit, record, float(kw["control_period"])))
            batches[-1].obs = _reset(env, seeds)
            steps.append(int(kw["max_episode_steps"]))
        for length in sorted(set(steps)):
            group = [b for b, s in zip(batches, steps, strict=True) if s == length]
            if shared:
                _lockstep_shared(spec, group, length)
            else:
                _lockstep_factory(spec, group, length)
        return [b.results() for b in batches]
    finally:
        for b in batches:
            b.env.close()


def _lockstep_shared(policy: Any, group: list[_Batch], length: int) -> None:
    offsets = np.cumsum([0] + [b.n for b in group])
    state = None
    for _ in range(length):
        obs = np.concatenate([np.asarray(b.obs) for b in group]) if len(group) > 1 else group[0].obs
        starts = np.concatenate([b.starts for b in group])
        actions, state = policy.predict(obs, state=state, episode_start=starts, deterministic=True)
        actions = np.asarray(actions)
        for b, lo, hi in zip(group, offsets[:-1], offsets[1:], strict=True):
            b.step(actions[lo:hi])


def _lockstep_factory(factory: Any, group: list[_Batch], length: int) -> None:
    policies = [factory(b.env) for b in group]
    try:
        states: list[Any] = [None] * len(group)
        for _ in range(length):
            for k, (b, pol) in enumerate(zip(group, policies, strict=True)):
                actions, states[k] = pol.predict(
                    b.obs, state=states[k], episode_start=b.starts, deterministic=True
                )
                b.step(actions)
    finally:
        for pol in policies:
            close = getattr(pol, "close", None)
            if callable(close):
                close()


def _run_predict(
    spec: Any,
    sc: Scenario,
    seeds: Sequence[int],
    control_period: float,
    duration: float | None,
    env_overrides: Mapping[str, Any] | None = None,
) -> list[dict[str, float]]:
    """One vector-env batch: car i on seed ``seeds[i]``, driven by ``spec`` for one episode
    (:func:`run_env` of one job)."""
    return run_env(
        spec, [(sc, seeds)], control_period=control_period, duration=duration, env_overrides=env_overrides
    )[0]


# ---- table ---------------------------------------------------------------------------------------
COLUMNS: tuple[str, ...] = (
    "policy",
    "suite",
    "scenario",
    "metric",
    "n",
    "mean",
    "ci_low",
    "ci_high",
    "ci_half",
    "std",
    "baseline",
    "improvement_pct",
    "improvement_ci_half",
)


def _fmt(x: Any, digits: int = 4) -> str:
    if isinstance(x, float):
        if math.isnan(x):
            return "–"
        return f"{x:.{digits}g}"
    return str(x)


@dataclass
class Table:
    """Result of :func:`evaluate`.

    Attributes:
        rows: tidy rows (dicts with keys :data:`COLUMNS`), one per policy × scenario × metric
            (plus ``scenario = "*"`` pooled rows when the suite has several scenarios).
        runs: one dict per policy × scenario × seed with the raw metrics.
        policies: labels in order; ``baseline``: the baseline's label or None.
    """

    rows: list[dict[str, Any]]
    runs: list[dict[str, Any]]
    policies: list[str]
    baseline: str | None = None

    def select(self, **where: Any) -> list[dict[str, Any]]:
        """Rows whose columns equal the given values, e.g. ``select(metric="body_acc")``."""
        return [r for r in self.rows if all(r[k] == v for k, v in where.items())]

    def value(self, policy: str, metric: str, scenario: str | None = None, column: str = "mean") -> Any:
        """One cell: ``column`` of ``policy``/``metric`` (``scenario`` default: the pooled or only one)."""
        rows = self.select(policy=policy, metric=metric)
        if scenario is None:
            pooled = [r for r in rows if r["scenario"] == "*"]
            rows = pooled or rows
        else:
            rows = [r for r in rows if r["scenario"] == scenario]
        if len(rows) != 1:
            raise KeyError(
                f"{len(rows)} rows for policy={policy!r}, metric={metric!r}, scenario={scenario!r}"
            )
        return rows[0][column]

    def to_csv(
        self,
        path: str | os.PathLike[str] | None = None,
        *,
        paper: Mapping[str, Mapping[str, float]] | None = None,
    ) -> str:
        """The tidy rows as CSV (header :data:`COLUMNS`, plus ``paper`` if ``paper`` (policy →
        metric → value) is given; floats with full precision, NaN empty); written to ``path`` if
        given; returns the text."""
        buf = io.StringIO()
        names = list(COLUMNS) + (["paper"] if paper is not None else [])
        w = csv.DictWriter(buf, fieldnames=names, lineterminator="\n")
        w.writeheader()
        for r in self.rows:
            row = {k: r[k] for k in COLUMNS}
            if paper is not None:
                row["paper"] = paper.get(r["policy"], {}).get(r["metric"], math.nan)
            w.writerow({k: ("" if isinstance(v, float) and math.isnan(v) else v) for k, v in row.items()})
        text = buf.getvalue()
        if path is not None:
            Path(path).write_text(text, encoding="utf-8")
        return text

    def to_markdown(
        self,
        *,
        scenario: str | None = None,
        metrics: Sequence[str] | None = None,
        improvement: bool = True,
        paper: Mapping[str, Mapping[str, float]] | None = None,
        labels: Mapping[str, str] | None = None,
    ) -> str:
        """A wide Markdown table: one row per metric, one column per policy with ``mean ± CI
        half-width`` and (if a baseline is set and ``improvement``) the paired improvement % ± its
        95 % CI half-width.
        ``paper`` (policy → metric → value) adds a "paper" column after each policy it names;
        ``labels`` renames policy columns. ``scenario`` default: the pooled or only scenario.
        ``metrics`` default: :data:`METRICS`, plus ``cost`` if the table has it."""
        labels = dict(labels or {})
        if metrics is None:
            have = {r["metric"] for r in self.rows}
            metrics = [m for m in ENV_METRICS if m in have] or list(METRICS)
        header = ["metric"]
        for p in self.policies:
            header.append(labels.get(p, p))
            if paper and p in paper:
                header.append(f"{labels.get(p, p)} (paper)")
        lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
        for m in metrics:
            cells = [m]
            for p in self.policies:
                mean = self.value(p, m, scenario)
                half = self.value(p, m, scenario, "ci_half")
                cell = _fmt(mean) + ("" if math.isnan(half) else f" ± {_fmt(half, 2)}")
                if improvement and self.baseline and p != self.baseline and m in IMPROVABLE:
                    imp = self.value(p, m, scenario, "improvement_pct")
                    imp_half = self.value(p, m, scenario, "improvement_ci_half")
                    if not math.isnan(imp):
                        cell += (
                            f" ({imp:+.1f} %" + ("" if math.isnan(imp_half) else f" ± {imp_half:.1f}") + ")"
                        )
                cells.append(cell)
                if paper and p in paper:
                    cells.append(_fmt(paper[p].get(m, math.nan)))
            lines.append("| " + " | ".join(cells) + " |")
        return "\n".join(lines) + "\n"

    def to_markdown_long(self) -> str:
        """The tidy rows as a Markdown table (every column of :data:`COLUMNS`)."""
        lines = ["| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
        for r in self.rows:
            lines.append("| " + " | ".join(_fmt(r[c]) for c in COLUMNS) + " |")
        return "\n".join(lines) + "\n"


def merge(
    parts: Sequence[tuple[Table, Mapping[str, str]]],
    *,
    baseline: str | None = None,
    suite: str = "merged",
    scenario: str = "merged",
) -> Table:
    """One table from several: the policies of each ``(table, {old label: new label})`` part
    (only those named), their runs renamed to ``scenario`` so that policies evaluated on different
    scenarios (e.g. SMC healthy beside SMC under a fault) share one column set, paired over seeds
    against ``baseline`` (a new label). Each part must hold a single scenario."""
    runs: list[dict[str, Any]] = []
    labels: list[str] = []
    for table, names in parts:
        if len({r["scenario"] for r in table.runs}) != 1:
            raise ValueError("merge: each part must hold exactly one scenario")
        for old, new in names.items():
            if old not in table.policies:
                raise ValueError(f"merge: no policy {old!r} in {table.policies}")
            labels.append(new)
            runs += [{**r, "policy": new, "scenario": scenario} for r in table.runs if r["policy"] == old]
    if len(set(labels)) != len(labels):
        raise ValueError(f"merge: duplicate labels {labels}")
    if baseline is not None and baseline not in labels:
        raise ValueError(f"baseline = {baseline!r}: expected one of {labels}")
    return Table(_aggregate(runs, labels, [scenario], suite, baseline), runs, labels, baseline)


def evaluate(
    policies: Sequence[Any] | Mapping[str, Any],
    suite: Suite | str | Sequence[Scenario],
    *,
    seeds: Iterable[int] | None = None,
    baseline: str | None = None,
    duration: float | None = None,
    control_period: float | None = None,
    env_control_period: float = 0.01,
    env_overrides: Mapping[str, Any] | None = None,
    workers: int | None = None,
    progress: Callable[[int], None] | None = None,
    executor: Any = None,
) -> Table:
    """Run every policy on every scenario of ``suite`` and every seed; see the module docstring.

    Args:
        policies: list of specs (labels from the names) or mapping label → spec.
        suite: a :class:`~halfcar_gym.scenarios.Suite`, its name, or a list of scenarios.
        seeds: road seeds (default: the suite's, per scenario).
        baseline: label of the policy the improvement % is computed against (None: none).
        duration: override of the scenarios' duration, s.
        control_period: control period of the named controllers in ``simulate`` (default: every
            plant step, as in docs/results.md).
        env_control_period: control period of the vector env for ``predict`` policies, s (a
            policy's own ``env_kwargs["control_period"]`` wins).
        env_overrides: env kwargs for every ``predict`` policy (e.g. ``{"action_mode": "gain"}``),
            on top of the policy's ``env_kwargs``; see :func:`env_settings`.
        workers: threads for ``simulate`` (default: all cores).
        progress: called with the number of runs just finished (e.g. a tqdm ``update``).
        executor: where the tasks (one per policy × scenario) run: ``"local"`` (default), ``"ray"``
            or an :class:`~halfcar_gym.executor.Executor`; the numbers are the same on every one.
    """
    if isinstance(suite, str):
        suite = load(suite)
    scenarios = list(suite)
    if not scenarios:
        raise ValueError("suite: expected at least one scenario")
    suite_name = suite.name if isinstance(suite, Suite) else scenarios[0].suite
    items = list(policies.items()) if isinstance(policies, Mapping) else [
        (_label(p, i), p) for i, p in enumerate(policies)
    ]  # fmt: skip
    labels = [k for k, _ in items]
    if len(set(labels)) != len(labels):
        raise ValueError(f"policies: duplicate labels {labels}; pass a mapping label → spec")
    if baseline is not None and baseline not in labels:
        raise ValueError(f"baseline = {baseline!r}: expected one of the policies {labels}")
    resolved = [(k, resolve(p)) for k, p in items]
    seed_list = None if seeds is None else [int(s) for s in seeds]

    from .executor import using

    with using(executor) as ex:
        threads = workers if ex.threads_per_task is None else ex.threads_per_task
        tasks = [
            _EvalTask(label, pol, sc, seed_list or [int(s) for s in sc.seeds], duration, control_period,
                      env_control_period, None if env_overrides is None else dict(env_overrides), threads)
            for label, pol in resolved
            for sc in scenarios
        ]  # fmt: skip
        sizes = {len(t.seeds) for t in tasks}
        per_task = sizes.pop() if len(sizes) == 1 else None
        done = ex.map(
            _run_eval_task,
            tasks,
            progress=None if progress is None or per_task is None else (lambda k: progress(k * per_task)),
        )
    if progress is not None and per_task is None:
        progress(sum(len(t.seeds) for t in tasks))
    runs = [r for rs in done for r in rs]
    rows = _aggregate(runs, labels, [sc.name for sc in scenarios], suite_name, baseline)
    return Table(rows=rows, runs=runs, policies=labels, baseline=baseline)


def with_threads(env_overrides: Mapping[str, Any] | None, threads: int | None) -> dict[str, Any]:
    """``env_overrides`` with the vector env's ``num_threads`` set (unchanged for None)."""
    over = dict(env_overrides or {})
    if threads is not None:
        over["num_threads"] = threads
    return over


@dataclass
class _EvalTask:
    """One :func:`evaluate` task: policy ``label`` on ``scenario`` over ``seeds``."""

    label: str
    policy: Any
    scenario: Scenario
    seeds: list[int]
    duration: float | None
    control_period: float | None
    env_control_period: float
    env_overrides: dict[str, Any] | None
    threads: int | None


def _run_eval_task(t: _EvalTask) -> list[dict[str, Any]]:
    if isinstance(t.policy, NamedController):
        jobs = [(t.scenario, t.policy, s) for s in t.seeds]
        results = run_named(jobs, duration=t.duration, control_period=t.control_period, workers=t.threads)
    else:
        results = run_env(
            t.policy,
            [(t.scenario, t.seeds)],
            control_period=t.env_control_period,
            duration=t.duration,
            env_overrides=with_threads(t.env_overrides, t.threads),
        )[0]
    return [
        {"policy": t.label, "scenario": t.scenario.name, "seed": s, **m}
        for s, m in zip(t.seeds, results, strict=True)
    ]


def _aggregate(
    runs: list[dict[str, Any]], labels: list[str], scenario_names: list[str], suite: str, baseline: str | None
) -> list[dict[str, Any]]:
    metrics = ENV_METRICS if any("cost" in r for r in runs) else METRICS
    groups = list(scenario_names) + (["*"] if len(scenario_names) > 1 else [])
    by: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for r in runs:
        by.setdefault((r["policy"], r["scenario"]), []).append(r)
        if len(scenario_names) > 1:
            by.setdefault((r["policy"], "*"), []).append(r)
    rows = []
    for label in labels:
        for g in groups:
            mine = sorted(by.get((label, g), []), key=lambda r: (r["scenario"], r["seed"]))
            base = (
                sorted(by.get((baseline, g), []), key=lambda r: (r["scenario"], r["seed"]))
                if baseline
                else []
            )
            for m in metrics:
                mean, half, std = ci95(r.get(m, math.nan) for r in mine)
                imp, imp_half = math.nan, math.nan
                if baseline and m in IMPROVABLE:
                    if [(r["scenario"], r["seed"]) for r in mine] != [
                        (r["scenario"], r["seed"]) for r in base
                    ]:
                        raise ValueError(f"policy {label!r}: seeds differ from the baseline's, cannot pair")
                    imp, imp_half = paired_improvement(
                        [r.get(m, math.nan) for r in mine], [r.get(m, math.nan) for r in base]
                    )
                rows.append(
                    {
                        "policy": label,
                        "suite": suite,
                        "scenario": g,
                        "metric": m,
                        "n": len(mine),
                        "mean": mean,
                        "ci_low": mean - half,
                        "ci_high": mean + half,
                        "ci_half": half,
                        "std": std,
                        "baseline": baseline or "",
                        "improvement_pct": imp,
                        "improvement_ci_half": imp_half,
                    }
                )
    return rows
