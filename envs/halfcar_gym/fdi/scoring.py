"""Scoring of an actuator fault detector (fault detection and isolation, FDI) against the truth.

The metrics follow the fault-diagnosis benchmarks (DAMADICS, the DX competitions, the wind-turbine
FDI/FTC benchmark of Odgaard et al. 2013): detection delay, missed detections, false alarms per
car-hour, isolation accuracy with a confusion matrix, and the error of the estimated fault size.

One *episode* is one car over ``T`` control steps, starting at ``t = 0`` (the env's reset). It is
a pair of mappings of numpy arrays (``A = 2`` actuators, 0 front, 1 rear; SI units):

``truth`` (the env's per-step ``info``; :func:`stack_infos` builds it from vector-env infos):
    ``t`` (T,) s at the end of each step, strictly increasing, ``t[0] > 0``;
    ``fault_kind`` (A,) int codes into :data:`KIND_NAMES`; ``fault_onset`` (A,) s;
    ``fault_active`` (T, A) bool, exactly ``kind != "none" and t >= onset``;
    ``fault_effectiveness`` (T, A) true δ; ``fault_bias_n`` (T, A) N; ``fault_stuck_force_n`` (T, A) N.

``output`` (the detector's per-step output):
    ``alarm`` (T, A) bool (or 0/1 integers); ``kind`` (T, A) int codes *or* ``kind_probs``
    (T, A, K) probabilities (the predicted kind is the argmax, the first on ties);
    ``effectiveness`` (T, A) estimated δ; ``bias_n`` (T, A) estimated offset, N, of the model
    delivered force = δ·(healthy force) + offset. The true offset is
    ``fault_bias_n + fault_stuck_force_n``.

Rules (parameters in :class:`FdiConfig`):

* *Fault event*: an actuator whose kind is not ``"none"``; it is *observed* when some step has
  ``t >= onset`` (``fault_active``). Unobserved events (onset after the episode) are left out.
* *Persistent alarm*: a maximal run of an actuator's alarm of at least ``persistence`` steps.
* *Detection time*: ``t`` at the first step at which the event's actuator alarm has been on for
  ``persistence`` consecutive steps, counting only steps with ``t >= onset`` (an alarm already on
  before the onset is detected ``persistence - 1`` steps after the onset step, and its run is
  also a false alarm if it started while the car was healthy). ``delay = detection time - onset``.
* *Detected*: detected at any time in the episode (the delay is reported for every detected
  event, late ones included). *Missed*: not detected by ``onset + deadline_s[kind]``.
  *Censored*: not detected, and the episode ends before ``onset + deadline`` (undecidable):
  neither detected nor missed, left out of the missed-detection rate's denominator.
* *Settled*: the episode lasts to ``t >= onset + settle_s``; the isolation verdict and the
  estimation errors are taken only for settled events (the others count in ``n_unsettled``).
* *Isolation*: at the episode's last step. The predicted label of an event on actuator ``a`` is
  ``"<kind>@<actuator>"`` of ``a`` if ``a`` alarms with a kind other than ``"none"``; else that of
  the other actuator if it is healthy (not an event itself) and alarms with a kind (the wrong
  actuator blamed); else ``"none@<a>"``. Correct iff the label is the true one.
* *Estimation*: RMSE of δ and of the offset over the settled steps (``t >= onset + settle_s``),
  pooled over all the events of a kind.
* *False alarms*: car-level persistent alarm = any actuator inside a persistent alarm; each
  maximal run of it counts once, as false if it starts at a step where no actuator is faulty
  (``fault_active`` false on both). Healthy car time = ``min(t[-1], earliest onset)`` (``t[-1]``
  for a healthy car).
* *Size* of an event, over its active steps: ``max |true offset|`` (N) for bias and stuck,
  ``1 - min δ`` (dimensionless) for gain, dead, intermittent and drift.

Times are compared with a tolerance of :data:`TIME_TOL_S` where sums of times are involved
(deadline, settling). Statistics with no data are ``None``, never NaN.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

__all__ = [
    "ACTUATOR_NAMES",
    "KIND_NAMES",
    "FdiConfig",
    "FdiEvent",
    "FdiScore",
    "HealthyScore",
    "KindScore",
    "TIME_TOL_S",
    "TRUTH_KEYS",
    "confusion_labels",
    "score",
    "stack_infos",
]

#: Fault kind codes: code ``i`` is ``KIND_NAMES[i]`` (0 = healthy); ``halfcar_gym.FAULT_KIND_NAMES``.
KIND_NAMES: tuple[str, ...] = ("none", "gain", "bias", "stuck", "dead", "intermittent", "drift")
#: Actuator names by index.
ACTUATOR_NAMES: tuple[str, ...] = ("front", "rear")
#: Tolerance (s) of the time comparisons against ``onset + deadline`` and ``onset + settle_s``.
TIME_TOL_S = 1e-9

_K = len(KIND_NAMES)
_A = len(ACTUATOR_NAMES)
_FAULT_KINDS = KIND_NAMES[1:]
_OFFSET_KINDS = frozenset({"bias", "stuck"})
_DEFAULT_DEADLINES_S: dict[str, float] = {
    "gain": 1.0,
    "bias": 0.5,
    "stuck": 0.5,
    "dead": 0.5,
    "intermittent": 2.0,
    "drift": 3.0,
}
_PROB_TOL = 1e-6
_TRUTH_SERIES = ("fault_effectiveness", "fault_bias_n", "fault_stuck_force_n")
#: Keys of a ``truth`` mapping.
TRUTH_KEYS: tuple[str, ...] = ("t", "fault_kind", "fault_onset", "fault_active", *_TRUTH_SERIES)


def confusion_labels() -> tuple[str, ...]:
    """Labels of the confusion matrix: ``"<kind>@<actuator>"``, kind-major (``none@front``,
    ``none@rear``, ``gain@front``, ...)."""
    return tuple(f"{k}@{a}" for k in KIND_NAMES for a in ACTUATOR_NAMES)


def _label_index(kind: int, actuator: int) -> int:
    return kind * _A + actuator


# ---- configuration ------------------------------------------------------------------------------
@dataclass(frozen=True)
class FdiConfig:
    """Parameters of the scoring.

    Attributes:
        persistence: Control steps an alarm must stay on to count (>= 1; default 3).
        deadline_s: Per fault kind, the time after the onset (s) by which a fault must be detected
            not to be missed; a partial mapping overrides the defaults (gain 1.0, bias 0.5,
            stuck 0.5, dead 0.5, intermittent 2.0, drift 3.0). Stored read-only.
        settle_s: Time after the onset (s, >= 0; default 0.5) from which the isolation verdict and
            the estimation errors are taken.
    """

    persistence: int = 3
    deadline_s: Mapping[str, float] = field(default_factory=lambda: dict(_DEFAULT_DEADLINES_S))
    settle_s: float = 0.5

    def __post_init__(self) -> None:
        p = self.persistence
        if isinstance(p, bool) or not isinstance(p, int | np.integer) or p < 1:
            raise ValueError(f"FdiConfig.persistence: must be an integer >= 1 (control steps), got {p!r}")
        object.__setattr__(self, "persistence", int(p))
        s = self.settle_s
        if isinstance(s, bool) or not isinstance(s, int | float | np.number) or not (0 <= s < math.inf):
            raise ValueError(f"FdiConfig.settle_s: must be a finite number >= 0 (s), got {s!r}")
        object.__setattr__(self, "settle_s", float(s))
        if not isinstance(self.deadline_s, Mapping):
            raise ValueError(
                "FdiConfig.deadline_s: must be a mapping kind name -> s, "
                f"got {type(self.deadline_s).__name__}"
            )
        merged = dict(_DEFAULT_DEADLINES_S)
        for k, v in self.deadline_s.items():
            if k not in _DEFAULT_DEADLINES_S:
                raise ValueError(
                    f"FdiConfig.deadline_s: unknown kind {k!r}; allowed: {', '.join(_FAULT_KINDS)}"
                )
            if isinstance(v, bool) or not isinstance(v, int | float | np.number) or not (0 < v < math.inf):
                raise ValueError(f"FdiConfig.deadline_s[{k!r}]: must be a finite number > 0 (s), got {v!r}")
            merged[k] = float(v)
        object.__setattr__(self, "deadline_s", MappingProxyType(merged))

    def to_json_dict(self) -> dict[str, Any]:
        """The parameters as plain Python values."""
        return {
            "persistence": self.persistence,
            "deadline_s": {k: self.deadline_s[k] for k in _FAULT_KINDS},
            "settle_s": self.settle_s,
        }


# ---- results ------------------------------------------------------------------------------------
@dataclass(frozen=True)
class FdiEvent:
    """One fault event (one faulty actuator of one episode).

    Attributes:
        episode: Index of the episode in the scored sequence.
        kind: True fault kind name.
        actuator: 0 front, 1 rear.
        size: Fault size over the active steps: ``max |true offset|`` (N) for bias and stuck,
            else ``1 - min δ``.
        size_unit: ``"N"`` or ``"1"`` (dimensionless).
        onset_s: Onset time, s.
        detected: Whether a persistent alarm on the actuator was met at or after the onset.
        delay_s: Detection time minus onset, s (``None`` if not detected).
        missed: Not detected by ``onset + deadline``.
        censored: Not detected, episode ended before ``onset + deadline`` (neither detected nor
            missed).
        settled: The episode lasts to ``onset + settle_s``.
        predicted: Predicted label at the last step (``None`` if not settled).
        isolated: Whether ``predicted`` is the true label (``None`` if not settled).
    """

    episode: int
    kind: str
    actuator: int
    size: float
    size_unit: str
    onset_s: float
    detected: bool
    delay_s: float | None
    missed: bool
    censored: bool
    settled: bool
    predicted: str | None
    isolated: bool | None

    @property
    def label(self) -> str:
        """The true label, ``"<kind>@<actuator>"``."""
        return f"{self.kind}@{ACTUATOR_NAMES[self.actuator]}"


@dataclass(frozen=True)
class KindScore:
    """Scores over the events of one fault kind (``None`` where there is no data).

    Attributes:
        events: Fault events of the kind (censored and unsettled ones included).
        detection_delay_median_s: Median detection delay of the detected events, s.
        detection_delay_p95_s: 95th percentile (linear interpolation) of the delays, s.
        missed_detection_rate: Missed events / (events - censored).
        isolation_accuracy: Correctly isolated / settled events.
        effectiveness_rmse: RMSE of the estimated δ over the settled steps of all events.
        bias_rmse_n: RMSE of the estimated offset over the same steps, N.
        n_unsettled: Events left out of isolation and estimation (episode too short).
        n_censored: Events left out of the missed-detection rate (episode too short).
    """

    events: int
    detection_delay_median_s: float | None
    detection_delay_p95_s: float | None
    missed_detection_rate: float | None
    isolation_accuracy: float | None
    effectiveness_rmse: float | None
    bias_rmse_n: float | None
    n_unsettled: int
    n_censored: int


@dataclass(frozen=True)
class HealthyScore:
    """False alarms over the time the cars were healthy (car level).

    Attributes:
        false_alarms_per_hour: ``false_alarms / car_hours`` (``None`` if no healthy time).
        false_alarms: Car-level persistent alarm runs starting while no actuator was faulty.
        car_hours: Total healthy car time, h.
    """

    false_alarms_per_hour: float | None
    false_alarms: int
    car_hours: float


@dataclass(frozen=True)
class FdiScore:
    """The score of a detector over a set of episodes (see the module docstring for the rules).

    Attributes:
        healthy: False alarms.
        kinds: Per fault kind name (every kind but ``"none"``, in :data:`KIND_NAMES` order).
        confusion_labels: Row and column labels of ``confusion_matrix``.
        confusion_matrix: Read-only int array, rows the true label, columns the predicted label,
            over the settled events.
        events: The fault events, in episode order, front before rear.
        config: The parameters used.
        n_episodes: Number of episodes scored.
    """

    healthy: HealthyScore
    kinds: Mapping[str, KindScore]
    confusion_labels: tuple[str, ...]
    confusion_matrix: np.ndarray
    events: tuple[FdiEvent, ...]
    config: FdiConfig
    n_episodes: int

    def to_json_dict(self) -> dict[str, Any]:
        """The summary as plain Python values (``json.dumps`` works; ``None`` for no data)."""
        return {
            "healthy": {
                "false_alarms_per_hour": self.healthy.false_alarms_per_hour,
                "false_alarms": self.healthy.false_alarms,
                "car_hours": self.healthy.car_hours,
            },
            "kinds": {
                name: {
                    "events": ks.events,
                    "detection_delay_median_s": ks.detection_delay_median_s,
                    "detection_delay_p95_s": ks.detection_delay_p95_s,
                    "missed_detection_rate": ks.missed_detection_rate,
                    "isolation_accuracy": ks.isolation_accuracy,
                    "effectiveness_rmse": ks.effectiveness_rmse,
                    "bias_rmse_n": ks.bias_rmse_n,
                }
                for name, ks in self.kinds.items()
            },
            "confusion": {
                "labels": list(self.confusion_labels),
                "matrix": [[int(v) for v in row] for row in self.confusion_matrix],
            },
            "config": self.config.to_json_dict(),
        }

    def markdown_table(self) -> str:
        """A Markdown table, one row per fault kind, and a line with the false-alarm rate."""

        def fmt(v: float | None, spec: str) -> str:
            return "–" if v is None else format(v, spec)

        lines = [
            "| kind | events | median delay (s) | p95 delay (s) | missed | isolation | δ RMSE "
            "| offset RMSE (N) |",
            "|---|---:|---:|---:|---:|---:|---:|---:|",
        ]
        for name, ks in self.kinds.items():
            lines.append(
                f"| {name} | {ks.events} | {fmt(ks.detection_delay_median_s, '.3f')} "
                f"| {fmt(ks.detection_delay_p95_s, '.3f')} | {fmt(ks.missed_detection_rate, '.1%')} "
                f"| {fmt(ks.isolation_accuracy, '.1%')} | {fmt(ks.effectiveness_rmse, '.3f')} "
                f"| {fmt(ks.bias_rmse_n, '.1f')} |"
            )
        h = self.healthy
        lines.append("")
        lines.append(
            f"False alarms: {h.false_alarms} in {h.car_hours:.3f} healthy car-hours "
            f"({fmt(h.false_alarms_per_hour, '.2f')} per car-hour)."
        )
        return "\n".join(lines)


# ---- validation ---------------------------------------------------------------------------------
def _get(m: Mapping[str, Any], key: str, where: str) -> Any:
    if key not in m:
        raise ValueError(f"{where}: missing key {key!r}")
    return m[key]


def _array(
    m: Mapping[str, Any], key: str, where: str, shape: tuple[int, ...], shape_s: str, dtypes: str, must: str
) -> np.ndarray:
    """``m[key]`` as an array of a dtype kind in ``dtypes`` and of ``shape``; ``must`` says what
    it must hold when the dtype is wrong."""
    raw = _get(m, key, where)
    try:
        a = np.asarray(raw)
    except (TypeError, ValueError) as e:
        raise ValueError(f"{where}[{key!r}]: not an array of numbers ({e})") from None
    if a.dtype.kind not in dtypes:
        raise ValueError(f"{where}[{key!r}]: {must}, got dtype {a.dtype}")
    if a.shape != shape:
        raise ValueError(f"{where}[{key!r}]: expected shape {shape_s} = {shape}, got {a.shape}")
    return a


def _floats(m: Mapping[str, Any], key: str, where: str, shape: tuple[int, ...], shape_s: str) -> np.ndarray:
    a = _array(m, key, where, shape, shape_s, "biuf", "must hold real numbers")
    a = a.astype(np.float64, copy=False)
    if not np.isfinite(a).all():
        raise ValueError(f"{where}[{key!r}]: contains NaN or inf (must be finite)")
    return a


def _codes(m: Mapping[str, Any], key: str, where: str, shape: tuple[int, ...], shape_s: str) -> np.ndarray:
    a = _array(m, key, where, shape, shape_s, "iuf", f"must hold integer kind codes 0..{_K - 1}")
    if a.dtype.kind == "f":
        if not np.isfinite(a).all():
            raise ValueError(f"{where}[{key!r}]: contains NaN or inf (must be integer kind codes)")
        if (a != np.round(a)).any():
            raise ValueError(f"{where}[{key!r}]: kind codes must be integers 0..{_K - 1}")
    bad = (a < 0) | (a > _K - 1)
    if bad.any():
        v = a[bad].flat[0].item()
        raise ValueError(
            f"{where}[{key!r}]: unknown kind code {v!r}; allowed 0..{_K - 1} ({', '.join(KIND_NAMES)})"
        )
    return a.astype(np.int64)


def _flags(m: Mapping[str, Any], key: str, where: str, shape: tuple[int, ...], shape_s: str) -> np.ndarray:
    a = _array(m, key, where, shape, shape_s, "biu", "must be bool (or 0/1 integers)")
    if a.dtype.kind != "b":
        if ((a != 0) & (a != 1)).any():
            raise ValueError(
                f"{where}[{key!r}]: must be bool (or 0/1 integers); found values other than 0, 1"
            )
        a = a != 0
    return a


@dataclass(frozen=True)
class _Truth:
    t: np.ndarray
    kind: np.ndarray
    onset: np.ndarray
    active: np.ndarray
    effectiveness: np.ndarray
    offset: np.ndarray


@dataclass(frozen=True)
class _Output:
    alarm: np.ndarray
    kind: np.ndarray
    effectiveness: np.ndarray
    offset: np.ndarray


def _validate_truth(truth: Mapping[str, Any]) -> _Truth:
    where = "truth"
    if not isinstance(truth, Mapping):
        raise ValueError(f"truth: must be a mapping of arrays, got {type(truth).__name__}")
    for key in TRUTH_KEYS:
        _get(truth, key, where)
    t_raw = np.asarray(truth["t"])
    if t_raw.ndim != 1 or t_raw.shape[0] < 1:
        raise ValueError(f"truth['t']: expected shape (T,) with T >= 1, got {t_raw.shape}")
    n = t_raw.shape[0]
    t = _floats(truth, "t", where, (n,), "(T,)")
    if t[0] <= 0:
        raise ValueError(
            f"truth['t']: must be the time at the end of each step (> 0; the episode starts at 0), "
            f"got t[0] = {t[0]!r}"
        )
    dt = np.diff(t)
    if (dt <= 0).any():
        i = int(np.argmax(dt <= 0))
        raise ValueError(
            f"truth['t']: must be strictly increasing; t[{i + 1}] = {t[i + 1]!r} <= t[{i}] = {t[i]!r}"
        )
    kind = _codes(truth, "fault_kind", where, (_A,), "(2,)")
    onset = _floats(truth, "fault_onset", where, (_A,), "(2,)")
    if (onset < 0).any():
        raise ValueError(f"truth['fault_onset']: must be >= 0 (s), got {onset.tolist()}")
    active = _flags(truth, "fault_active", where, (n, _A), "(T, 2)")
    expected = (kind != 0)[None, :] & (t[:, None] >= onset[None, :])
    if (active != expected).any():
        i, a = (int(v[0]) for v in np.nonzero(active != expected))
        raise ValueError(
            f"truth['fault_active']: must be exactly fault_kind != none and t >= fault_onset; "
            f"differs at step {i} ({ACTUATOR_NAMES[a]}: t = {t[i]!r}, onset = {onset[a]!r}, "
            f"kind = {KIND_NAMES[kind[a]]}, fault_active = {bool(active[i, a])})"
        )
    eff = _floats(truth, "fault_effectiveness", where, (n, _A), "(T, 2)")
    bias = _floats(truth, "fault_bias_n", where, (n, _A), "(T, 2)")
    stuck = _floats(truth, "fault_stuck_force_n", where, (n, _A), "(T, 2)")
    return _Truth(t=t, kind=kind, onset=onset, active=active, effectiveness=eff, offset=bias + stuck)


def _validate_output(output: Mapping[str, Any], n: int) -> _Output:
    where = "output"
    if not isinstance(output, Mapping):
        raise ValueError(f"output: must be a mapping of arrays, got {type(output).__name__}")
    has_kind, has_probs = "kind" in output, "kind_probs" in output
    if has_kind == has_probs:
        raise ValueError(
            "output: give exactly one of 'kind' (T, 2) int codes or 'kind_probs' (T, 2, K) probabilities; "
            + ("got both" if has_kind else "got neither")
        )
    for key in ("alarm", "effectiveness", "bias_n"):
        _get(output, key, where)
    alarm = _flags(output, "alarm", where, (n, _A), "(T, 2)")
    if has_kind:
        kind = _codes(output, "kind", where, (n, _A), "(T, 2)")
    else:
        probs = _floats(output, "kind_probs", where, (n, _A, _K), f"(T, 2, K={_K})")
        if (probs < -_PROB_TOL).any() or (probs > 1 + _PROB_TOL).any():
            raise ValueError("output['kind_probs']: probabilities must lie in [0, 1]")
        dev = np.abs(probs.sum(axis=-1) - 1.0)
        if (dev > _PROB_TOL).any():
            i, a = (int(v[0]) for v in np.nonzero(dev > _PROB_TOL))
            raise ValueError(
                f"output['kind_probs']: rows must sum to 1 (within {_PROB_TOL:g}); "
                f"step {i}, {ACTUATOR_NAMES[a]} sums to {float(probs[i, a].sum())!r}"
            )
        kind = np.argmax(probs, axis=-1).astype(np.int64)
    eff = _floats(output, "effectiveness", where, (n, _A), "(T, 2)")
    off = _floats(output, "bias_n", where, (n, _A), "(T, 2)")
    return _Output(alarm=alarm, kind=kind, effectiveness=eff, offset=off)


# ---- scoring ------------------------------------------------------------------------------------
def _runs(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Starts and stops (exclusive) of the runs of True in a 1-D bool array."""
    d = np.diff(np.concatenate(([0], a.astype(np.int8), [0])))
    return np.flatnonzero(d == 1), np.flatnonzero(d == -1)


def _persistent(a: np.ndarray, p: int) -> np.ndarray:
    """Mask of the steps inside runs of True of at least ``p`` steps."""
    out = np.zeros(a.shape, dtype=bool)
    for s, e in zip(*_runs(a), strict=True):
        if e - s >= p:
            out[s:e] = True
    return out


def _first_persistent(a: np.ndarray, p: int) -> int | None:
    """Index of the first step at which ``a`` has been True for ``p`` consecutive steps."""
    for s, e in zip(*_runs(a), strict=True):
        if e - s >= p:
            return int(s + p - 1)
    return None


@dataclass
class _KindAcc:
    events: int = 0
    delays: list[float] = field(default_factory=list)
    missed: int = 0
    censored: int = 0
    unsettled: int = 0
    settled: int = 0
    isolated: int = 0
    eff_sq: float = 0.0
    off_sq: float = 0.0
    n_samples: int = 0


def _score_episode(
    k: int,
    tr: _Truth,
    out: _Output,
    cfg: FdiConfig,
    acc: dict[str, _KindAcc],
    confusion: np.ndarray,
    events: list[FdiEvent],
) -> tuple[int, float]:
    """Score one episode into the accumulators; returns (false alarms, healthy time in s)."""
    t = tr.t
    faulty = tr.kind != 0
    for a in range(_A):
        if not faulty[a] or not tr.active[:, a].any():
            continue  # healthy, or the onset comes after the episode (unobserved)
        name = KIND_NAMES[tr.kind[a]]
        onset = float(tr.onset[a])
        ka = acc[name]
        ka.events += 1
        act = tr.active[:, a]
        i0 = int(np.argmax(act))
        if name in _OFFSET_KINDS:
            size, unit = float(np.max(np.abs(tr.offset[act, a]))), "N"
        else:
            size, unit = float(1.0 - np.min(tr.effectiveness[act, a])), "1"
        # detection
        j = _first_persistent(out.alarm[i0:, a], cfg.persistence)
        deadline = onset + cfg.deadline_s[name]
        delay = None if j is None else float(t[i0 + j] - onset)
        detected = delay is not None
        if detected:
            ka.delays.append(delay)
            missed = bool(t[i0 + j] > deadline + TIME_TOL_S)
            censored = False
        else:
            censored = bool(t[-1] < deadline - TIME_TOL_S)
            missed = not censored
        ka.missed += missed
        ka.censored += censored
        # isolation and estimation
        settled = bool(t[-1] >= onset + cfg.settle_s - TIME_TOL_S)
        predicted: str | None = None
        isolated: bool | None = None
        if settled:
            ka.settled += 1
            b = 1 - a
            if out.alarm[-1, a] and out.kind[-1, a] != 0:
                pred = _label_index(int(out.kind[-1, a]), a)
            elif not faulty[b] and out.alarm[-1, b] and out.kind[-1, b] != 0:
                pred = _label_index(int(out.kind[-1, b]), b)
            else:
                pred = _label_index(0, a)
            true = _label_index(int(tr.kind[a]), a)
            confusion[true, pred] += 1
            predicted = confusion_labels()[pred]
            isolated = pred == true
            ka.isolated += isolated
            steps = t >= onset + cfg.settle_s - TIME_TOL_S
            e_eff = out.effectiveness[steps, a] - tr.effectiveness[steps, a]
            e_off = out.offset[steps, a] - tr.offset[steps, a]
            ka.eff_sq += float(np.dot(e_eff, e_eff))
            ka.off_sq += float(np.dot(e_off, e_off))
            ka.n_samples += int(steps.sum())
        else:
            ka.unsettled += 1
        events.append(
            FdiEvent(
                episode=k,
                kind=name,
                actuator=a,
                size=size,
                size_unit=unit,
                onset_s=onset,
                detected=detected,
                delay_s=delay,
                missed=missed,
                censored=censored,
                settled=settled,
                predicted=predicted,
                isolated=isolated,
            )
        )
    # false alarms: car-level persistent alarm runs starting while no actuator is faulty
    car = np.zeros(t.shape, dtype=bool)
    for a in range(_A):
        car |= _persistent(out.alarm[:, a], cfg.persistence)
    starts, _ = _runs(car)
    healthy_step = ~tr.active.any(axis=1)
    false_alarms = int(healthy_step[starts].sum())
    onsets = tr.onset[faulty]
    healthy_s = float(min(t[-1], onsets.min())) if onsets.size else float(t[-1])
    return false_alarms, healthy_s


def _ratio(num: float, den: float) -> float | None:
    return None if den == 0 else float(num / den)


def score(
    episodes: Iterable[tuple[Mapping[str, Any], Mapping[str, Any]]], config: FdiConfig | None = None
) -> FdiScore:
    """Score a detector over ``episodes``, an iterable of ``(truth, output)`` pairs (one car
    each; see the module docstring for the keys and the rules). ``config`` defaults to
    ``FdiConfig()``. The inputs are not modified.

    Raises:
        ValueError: On bad input, naming the episode, the field and what is allowed.
    """
    cfg = FdiConfig() if config is None else config
    if not isinstance(cfg, FdiConfig):
        raise ValueError(f"config: must be an FdiConfig, got {type(cfg).__name__}")
    acc = {name: _KindAcc() for name in _FAULT_KINDS}
    labels = confusion_labels()
    confusion = np.zeros((len(labels), len(labels)), dtype=np.int64)
    events: list[FdiEvent] = []
    false_alarms = 0
    healthy_s = 0.0
    n_episodes = 0
    for k, pair in enumerate(episodes):
        try:
            if isinstance(pair, str | bytes) or not isinstance(pair, Sequence) or len(pair) != 2:
                raise ValueError("must be a (truth, output) pair")
            tr = _validate_truth(pair[0])
            out = _validate_output(pair[1], tr.t.shape[0])
        except ValueError as e:
            raise ValueError(f"episode {k}: {e}") from None
        fa, hs = _score_episode(k, tr, out, cfg, acc, confusion, events)
        false_alarms += fa
        healthy_s += hs
        n_episodes += 1
    if n_episodes == 0:
        raise ValueError("episodes: empty (need at least one (truth, output) pair)")
    kinds: dict[str, KindScore] = {}
    for name, ka in acc.items():
        delays = np.asarray(ka.delays, dtype=np.float64)
        kinds[name] = KindScore(
            events=ka.events,
            detection_delay_median_s=float(np.median(delays)) if delays.size else None,
            detection_delay_p95_s=float(np.percentile(delays, 95)) if delays.size else None,
            missed_detection_rate=_ratio(ka.missed, ka.events - ka.censored),
            isolation_accuracy=_ratio(ka.isolated, ka.settled),
            effectiveness_rmse=None if ka.n_samples == 0 else math.sqrt(ka.eff_sq / ka.n_samples),
            bias_rmse_n=None if ka.n_samples == 0 else math.sqrt(ka.off_sq / ka.n_samples),
            n_unsettled=ka.unsettled,
            n_censored=ka.censored,
        )
    car_hours = healthy_s / 3600.0
    confusion.setflags(write=False)
    return FdiScore(
        healthy=HealthyScore(
            false_alarms_per_hour=_ratio(false_alarms, car_hours),
            false_alarms=false_alarms,
            car_hours=car_hours,
        ),
        kinds=MappingProxyType(kinds),
        confusion_labels=labels,
        confusion_matrix=confusion,
        events=tuple(events),
        config=cfg,
        n_episodes=n_episodes,
    )


# ---- building the truth from env infos ----------------------------------------------------------
def stack_infos(infos: Sequence[Mapping[str, Any]], car: int) -> dict[str, np.ndarray]:
    """One car's ``truth`` mapping from the per-step info dicts of a vector env.

    Args:
        infos: One episode's infos, one per step; each maps the keys of :data:`TRUTH_KEYS` to
            arrays with a leading car axis N (``t`` of shape (N,) or (N, 1); ``fault_kind`` int
            or integer-valued float codes; ``fault_active`` bool or 0/1). Other keys are ignored.
        car: The car index, ``0 <= car < N``.

    Returns:
        ``t`` (T,), ``fault_kind`` (2,) int64, ``fault_onset`` (2,), ``fault_active`` (T, 2)
        bool, and ``fault_effectiveness``, ``fault_bias_n``, ``fault_stuck_force_n`` (T, 2) float64.

    Raises:
        ValueError: On a missing key, a wrong shape, a car index out of range, or a fault kind or
            onset that changes within the infos (an episode boundary).
    """
    infos = list(infos)
    if not infos:
        raise ValueError("infos: empty (need one info dict per step)")
    if isinstance(car, bool) or not isinstance(car, int | np.integer):
        raise ValueError(f"car: must be an integer car index, got {car!r}")
    per_key: dict[str, list[np.ndarray]] = {key: [] for key in TRUTH_KEYS}
    n_cars: int | None = None
    for i, info in enumerate(infos):
        if not isinstance(info, Mapping):
            raise ValueError(f"infos[{i}]: must be an info dict, got {type(info).__name__}")
        for key in TRUTH_KEYS:
            if key not in info:
                raise ValueError(f"infos[{i}]: missing key {key!r}")
            v = np.asarray(info[key])
            if key == "t" and v.ndim == 2 and v.shape[1] == 1:
                v = v[:, 0]
            want = "(N,)" if key == "t" else "(N, 2)"
            if v.ndim != (1 if key == "t" else 2) or (key != "t" and v.shape[1] != _A):
                raise ValueError(
                    f"infos[{i}][{key!r}]: expected shape {want} (or (N, 1) for 't'), got {v.shape}"
                )
            if n_cars is None:
                n_cars = v.shape[0]
                if not 0 <= car < n_cars:
                    raise ValueError(f"car: index {car} out of range for {n_cars} cars")
            elif v.shape[0] != n_cars:
                raise ValueError(
                    f"infos[{i}][{key!r}]: expected {n_cars} cars (leading axis), got {v.shape[0]}"
                )
            per_key[key].append(v[car])
    out: dict[str, np.ndarray] = {"t": np.asarray(per_key["t"], dtype=np.float64)}
    for key in ("fault_kind", "fault_onset"):
        rows = np.asarray(per_key[key])
        if (rows != rows[0]).any():
            i = int(np.argmax((rows != rows[0]).any(axis=1)))
            raise ValueError(
                f"infos[{i}][{key!r}]: car {car}'s {key} changes within the infos "
                f"({rows[0].tolist()} -> {rows[i].tolist()}); pass the infos of one episode"
            )
        out[key] = rows[0].copy()
    kind = out["fault_kind"]
    if kind.dtype.kind == "f":
        if not np.isfinite(kind).all() or (kind != np.round(kind)).any():
            raise ValueError(f"infos[0]['fault_kind']: kind codes must be integers, got {kind.tolist()}")
        out["fault_kind"] = kind.astype(np.int64)
    elif kind.dtype.kind in "iu":
        out["fault_kind"] = kind.astype(np.int64)
    else:
        raise ValueError(f"infos[0]['fault_kind']: must hold integer kind codes, got dtype {kind.dtype}")
    out["fault_onset"] = out["fault_onset"].astype(np.float64)
    active = np.asarray(per_key["fault_active"])
    if active.dtype.kind != "b":
        if active.dtype.kind not in "iuf" or ((active != 0) & (active != 1)).any():
            raise ValueError("infos[...]['fault_active']: must be bool or 0/1")
        active = active != 0
    out["fault_active"] = active
    for key in _TRUTH_SERIES:
        out[key] = np.asarray(per_key[key], dtype=np.float64)
    return out
