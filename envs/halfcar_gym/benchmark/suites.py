"""What the benchmark runs on: the suites as run (:class:`SuiteRun`: scenarios and seeds), the quick
setting's reduction, and each scenario's fault kind."""

from __future__ import annotations

import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, replace

from .. import scenarios as _scenarios
from .._core import FAULT_KIND_NAMES
from ..scenarios import Scenario, Suite

DEFAULT_SUITES: tuple[str, ...] = (
    "paper-healthy",
    "paper-fault",
    "random-faults",
    "single-front",
    "single-rear",
    "rough-roads",
)
#: Control periods, s; the first is the main one (printed, plotted).
DEFAULT_PERIODS: tuple[float, ...] = (0.01, 0.002)
QUICK_SEEDS: tuple[int, ...] = (0, 1, 2)
QUICK_DURATION = 5.0
#: The quick setting's speed on the rough tier's healthy roads, km/h.
QUICK_SPEED_KMH = 100.0

_KIND_RE = re.compile(r"^(?:[A-H]-[0-9.]+kmh-)?(?:random|front|rear)-\d+-([a-z_]+)$")
_ROAD_RE = re.compile(r"^([A-H])-([0-9.]+)kmh(?:-|$)")


def road_of(sc: Scenario) -> str:
    """The road of a scenario of a suite of several roads, from its name ``<class>-<speed>kmh...``
    (the rough-road tier's), as ``"D 100 km/h"``; ``""`` for a suite's single road."""
    m = _ROAD_RE.match(sc.name)
    return f"{m.group(1)} {m.group(2)} km/h" if m else ""


def fault_kind(sc: Scenario) -> str:
    """The fault kind of a scenario: from its name ``random-NN-<kind>`` (``front-NN-<kind>``,
    ``rear-NN-<kind>`` in the single-actuator suites, ``<road>-random-NN-<kind>`` in the rough
    tier), else its faults (``none``, one kind, or ``front+rear`` kinds)."""
    m = _KIND_RE.match(sc.name)
    if m:
        return m.group(1)
    kinds = [sc.fault.front["kind"], sc.fault.rear["kind"]]
    kinds = [k for k in kinds if k != "none"]
    if not kinds:
        return "none"
    return kinds[0] if len(set(kinds)) == 1 else "+".join(kinds)


def _latest_onset(sc: Scenario) -> float:
    return max(float(sc.fault.front.get("onset", 0.0)), float(sc.fault.rear.get("onset", 0.0)))


def quick_scenarios(scenarios: Sequence[Scenario]) -> list[Scenario]:
    """One scenario per fault kind (the one whose latest onset is earliest), in suite order; in a
    suite of several roads (the rough tier) one healthy scenario per road at
    :data:`QUICK_SPEED_KMH`."""
    best: dict[tuple[str, str], Scenario] = {}
    for sc in scenarios:
        road = road_of(sc)
        if fault_kind(sc) == "none" and road and not road.endswith(f" {QUICK_SPEED_KMH:g} km/h"):
            continue
        k = (road if fault_kind(sc) == "none" else "", fault_kind(sc))
        if k not in best or _latest_onset(sc) < _latest_onset(best[k]):
            best[k] = sc
    keep = {id(s) for s in best.values()}
    return [s for s in scenarios if id(s) in keep]


@dataclass
class SuiteRun:
    """The scenarios and seeds one suite is run on."""

    name: str
    version: int
    scenarios: list[Scenario]
    seeds: list[int]

    @property
    def kinds(self) -> list[str]:
        """Fault kinds of the scenarios, in ``FAULT_KIND_NAMES`` order (others after)."""
        out: list[str] = []
        for sc in self.scenarios:
            if fault_kind(sc) not in out:
                out.append(fault_kind(sc))
        order = list(FAULT_KIND_NAMES)
        return sorted(out, key=lambda k: (order.index(k) if k in order else len(order), out.index(k)))

    @property
    def duration(self) -> float:
        return self.scenarios[0].duration


def prepare_suites(
    suites: Iterable[str | Suite], seeds: Sequence[int] | None, duration: float | None, quick: bool
) -> list[SuiteRun]:
    out = []
    for s in suites:
        suite = s if isinstance(s, Suite) else _scenarios.load(s)
        scs = list(suite)
        if quick:
            scs = quick_scenarios(scs)
        dur = duration if duration is not None else (QUICK_DURATION if quick else None)
        if dur is not None:
            scs = [replace(sc, duration=float(dur)) for sc in scs]
        ss = list(seeds) if seeds is not None else (list(QUICK_SEEDS) if quick else list(scs[0].seeds))
        out.append(SuiteRun(suite.name, suite.version, scs, [int(x) for x in ss]))
    if not out:
        raise ValueError("suites: expected at least one suite")
    return out
