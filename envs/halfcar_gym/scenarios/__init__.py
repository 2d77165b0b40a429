"""Scenario suites: named, versioned sets of evaluation scenarios shipped as TOML files beside
this module (``paper-healthy``, ``paper-fault``, ``random-faults``, ``single-front``,
``single-rear``, ``rough-roads``).

    >>> from halfcar_gym import scenarios
    >>> scenarios.list()
    ['paper-fault', 'paper-healthy', 'random-faults', 'rough-roads', 'single-front', 'single-rear']
    >>> suite = scenarios.load("paper-fault")
    >>> sc = suite[0]
    >>> result = sc.simulate("rbf_fosmc", seed=sc.seeds[0])   # one run, metrics in result.metrics
    >>> env = gymnasium.make("halfcar_gym/HalfCar-v0", **sc.env_kwargs())

A scenario is fully determined by its file plus a seed: the file fixes the road kind, speed and
class, the faults (drawn once, reproducibly, for generated suites), the parameter overrides and
the duration; the seed fixes the road's random stream.

File format (all times in s, speeds in m/s or km/h)::

    suite = "name"            # must match the file name
    version = 1               # integer >= 1; bump it whenever a value changes
    description = "..."
    duration = 10.0           # s
    dt = 0.001                # plant step, s (optional, default 0.001)
    seeds = [0, 1, 2]         # evaluation seeds (non-negative integers)
    params = { body_mass = 650.0 }   # optional overrides of default_params(), for every scenario

    [[scenario]]              # any number of these ...
    name = "..."
    road = { kind = "iso8608", class = "B", speed_kmh = 60.0 }  # or flat, literal, bump, pothole
    fault = { kind = "gain", front = 0.5, rear = 0.5, onset = 0.0 }
    # or per axle: fault = { front = { kind = "dead", onset = 1.0 }, rear = { kind = "none" } }
    params = { ... }          # optional, on top of the suite's

    [generate]                # ... and/or generated ones: `count` faults drawn with a FaultSampler
    count = 24
    draw_seed = 1             # scenario k: FaultSampler(**fault_sampler, kinds=[kinds[k % K]])
    name = "random-{index:02d}-{kind}"   #    .draw(draw_seed, episode=k)
    road = { ... }            # or roads = [{ ... }, ...]: scenario k on roads[(k // K) % R]
                              # (name field {road}: "D-100kmh" for class D at 100 km/h)
    [generate.fault_sampler]  # FaultSampler keywords (lists for the ranges)

Malformed files raise ``ValueError`` naming the file and the line (TOML syntax) or the file, the
field and the line of its ``[[scenario]]`` (bad values).
"""

from __future__ import annotations

import builtins
import json
import re
import sys
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from .._core import Fault, FaultSampler, Road, default_params, simulate

#: Longest run of a scenario, s (an hour: the long-run horizon of docs/reliability.md).
MAX_DURATION = 3600.0
#: Largest plant step, s (``simulate``'s bound: RK4 is unstable on the wheel modes beyond).
MAX_DT = 0.01
#: Most scenarios one ``[generate]`` table may draw.
MAX_GENERATED = 10_000

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib

__all__ = ["Scenario", "Suite", "evaluate", "list", "load"]

_FAULT_KINDS = ("none", "gain", "bias", "stuck", "dead", "intermittent", "drift")
_ROAD_KINDS = ("iso8608", "literal", "bump", "pothole", "flat")


@dataclass(frozen=True)
class Scenario:
    """One evaluation scenario: run it with :meth:`simulate` or build an env with :meth:`env_kwargs`.

    Attributes:
        name: scenario name, unique in its suite.
        suite: the suite's name; ``version`` its version.
        road: the :class:`~halfcar_gym.Road`.
        fault: the :class:`~halfcar_gym.Fault` of both actuators.
        params: overrides of :func:`~halfcar_gym.default_params` (name → value).
        duration: simulated time, s; ``dt`` the plant step, s.
        seeds: evaluation seeds (road random stream).
    """

    name: str
    suite: str
    version: int
    road: Road
    fault: Fault
    params: Mapping[str, float | str] = field(default_factory=dict)
    duration: float = 10.0
    dt: float = 1e-3
    seeds: tuple[int, ...] = (0,)

    def simulate(self, controller: Any, *, seed: int | None = None, **kwargs: Any):
        """:func:`halfcar_gym.simulate` of ``controller`` on this scenario with ``seed`` (default
        the first of :attr:`seeds`); ``kwargs`` go to ``simulate`` (``control_period``, ...)."""
        from ..simulation import simulate

        return simulate(
            controller,
            duration=self.duration,
            dt=self.dt,
            road=self.road,
            fault=self.fault,
            seed=self.seeds[0] if seed is None else seed,
            params=dict(self.params) or None,
            **kwargs,
        )

    def env_kwargs(self, control_period: float = 0.01, **overrides: Any) -> dict[str, Any]:
        """Keyword arguments of ``gymnasium.make("halfcar_gym/HalfCar-v0", ...)`` (and ``make_vec``)
        for this scenario: road, faults, params, dt, control period and an episode of
        ``duration`` s. Reset the env with one of :attr:`seeds` to reproduce a run."""
        steps = round(self.duration / control_period)
        if steps < 1 or abs(steps * control_period - self.duration) > 1e-9 * max(1.0, self.duration):
            raise ValueError(
                f"control_period = {control_period}: expected a divisor of the duration {self.duration} s"
            )
        kw: dict[str, Any] = {
            "road": self.road,
            "faults": self.fault,
            "params": dict(self.params) or None,
            "dt": self.dt,
            "control_period": control_period,
            "max_episode_steps": steps,
        }
        kw.update(overrides)
        return kw


@dataclass(frozen=True)
class Suite:
    """A named, versioned list of scenarios loaded from ``path``; iterable and indexable by
    position or scenario name."""

    name: str
    version: int
    description: str
    scenarios: tuple[Scenario, ...]
    path: Path

    def __iter__(self) -> Iterator[Scenario]:
        return iter(self.scenarios)

    def __len__(self) -> int:
        return len(self.scenarios)

    def __getitem__(self, key: int | str) -> Scenario:
        if isinstance(key, str):
            for s in self.scenarios:
                if s.name == key:
                    return s
            raise KeyError(f"no scenario {key!r} in suite {self.name!r}")
        return self.scenarios[key]


def _suite_dir() -> Path:
    return Path(str(resources.files(__name__)))


def list() -> builtins.list[str]:  # noqa: A001 - the documented name
    """Names of the suites shipped with the package."""
    return sorted(p.stem for p in _suite_dir().glob("*.toml"))


def load(name: str | Path) -> Suite:
    """The suite named ``name`` (see :func:`list`) or read from the TOML file at path ``name``.

    Raises ``ValueError`` for unknown names and malformed files (naming the file and line)."""
    path = Path(name)
    if path.suffix != ".toml":
        names = list()
        if str(name) not in names:
            raise ValueError(f"unknown scenario suite {str(name)!r}: expected one of {names} or a .toml path")
        path = _suite_dir() / f"{name}.toml"
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as e:
        raise ValueError(f"scenario suite file {str(path)!r} cannot be read: {e}") from e
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ValueError(f"{path}: malformed TOML: {e}") from e
    return _Parser(path, text).suite(data)


def _toml_type(value: Any) -> str:
    """The TOML name of a parsed value's type, for error messages."""
    names = {bool: "boolean", int: "integer", float: "float", str: "string", builtins.list: "array"}
    return names.get(type(value), type(value).__name__)


class _Parser:
    def __init__(self, path: Path, text: str):
        self.path = path
        lines = text.splitlines()
        self.scenario_lines = [
            i + 1 for i, ln in enumerate(lines) if re.match(r"\s*\[\[\s*scenario\s*\]\]", ln)
        ]
        self.lines = lines

    def _line_of(self, key: str) -> int | None:
        for i, ln in enumerate(self.lines):
            if re.match(rf"\s*\[?\s*{re.escape(key)}\b", ln):
                return i + 1
        return None

    def _field_line(self, i: int, key: str) -> int | None:
        """Line of ``key = ...`` inside the i-th ``[[scenario]]`` (else the header's line)."""
        if i >= len(self.scenario_lines):
            return None
        start = self.scenario_lines[i]
        stop = self.scenario_lines[i + 1] if i + 1 < len(self.scenario_lines) else len(self.lines) + 1
        for n in range(start, stop - 1):
            if re.match(rf"\s*{re.escape(key)}\s*=", self.lines[n]):
                return n + 1
        return start

    def error(self, where: str, msg: str, line: int | None = None) -> ValueError:
        at = f" (line {line})" if line is not None else ""
        err = ValueError(f"{self.path}{at}: {where}: {msg}")
        err.problem = (f"(line {line}) " if line is not None else "") + f"{where}: {msg}"  # type: ignore[attr-defined]
        return err

    def combined(self, problems: builtins.list[ValueError]) -> ValueError:
        """One error for all the problems found (the first alone when there is one)."""
        if len(problems) == 1:
            return problems[0]
        parts = [getattr(e, "problem", str(e)) for e in problems]
        return ValueError(f"{self.path}: {len(parts)} problems: " + "; ".join(parts))

    def suite(self, data: dict[str, Any]) -> Suite:
        known = {
            "suite",
            "version",
            "description",
            "duration",
            "dt",
            "seeds",
            "params",
            "scenario",
            "generate",
        }
        # Every problem of the file is reported at once (header, then each scenario), so that a
        # missing header key does not hide a bad scenario field.
        problems: builtins.list[ValueError] = []

        def check(fn: Any, *args: Any) -> Any:
            try:
                return fn(*args)
            except ValueError as e:
                problems.append(e)
                return None

        unknown = sorted(set(data) - known)
        if unknown:
            problems.append(
                self.error(
                    unknown[0], f"unknown key: expected some of {sorted(known)}", self._line_of(unknown[0])
                )
            )
        name = data.get("suite")
        if "suite" not in data:
            problems.append(
                self.error(
                    "suite", f"missing: expected suite = {self.path.stem!r} (the file's name) at the top"
                )
            )
        elif name != self.path.stem:
            problems.append(
                self.error(
                    "suite", f"= {name!r}: expected the file name {self.path.stem!r}", self._line_of("suite")
                )
            )
        version = data.get("version")
        if isinstance(version, bool) or not isinstance(version, int) or version < 1:
            what = "missing" if "version" not in data else f"= {version!r}"
            problems.append(
                self.error("version", f"{what}: expected an integer >= 1", self._line_of("version"))
            )
        duration = check(self.number, "duration", data.get("duration"), self._line_of("duration"))
        dt = check(self.number, "dt", data.get("dt", 1e-3), self._line_of("dt"))
        if duration is not None and duration > MAX_DURATION:
            problems.append(
                self.error(
                    "duration",
                    f"= {duration!r}: expected at most {MAX_DURATION:g} s per run",
                    self._line_of("duration"),
                )
            )
            duration = None
        if dt is not None and dt > MAX_DT:
            problems.append(
                self.error("dt", f"= {dt!r}: expected a plant step in (0, {MAX_DT}] s", self._line_of("dt"))
            )
            dt = None
        if duration is not None and dt is not None:
            steps = round(duration / dt)
            if steps < 1 or abs(steps * dt - duration) > 1e-9 * duration:
                problems.append(
                    self.error(
                        "duration",
                        f"= {duration!r}: expected a whole multiple of dt = {dt} s",
                        self._line_of("duration"),
                    )
                )
        seeds = data.get("seeds", [0])
        if (
            not isinstance(seeds, builtins.list)
            or not seeds
            or not all(isinstance(s, int) and not isinstance(s, bool) and 0 <= s < 2**62 for s in seeds)
        ):
            problems.append(
                self.error(
                    "seeds",
                    f"= {seeds!r}: expected a non-empty list of integers >= 0",
                    self._line_of("seeds"),
                )
            )
            seeds = [0]
        elif len(set(seeds)) != len(seeds):
            dup = sorted({x for x in seeds if seeds.count(x) > 1})
            problems.append(
                self.error(
                    "seeds",
                    f"= {seeds!r}: seed(s) {dup} appear more than once (each run would be counted twice)",
                    self._line_of("seeds"),
                )
            )
        base_params = check(self.params, "params", data.get("params", {}), self._line_of("params")) or {}
        common = {"suite": name, "version": version, "duration": duration, "dt": dt, "seeds": tuple(seeds)}
        scenarios: builtins.list[Scenario] = []
        entries = data.get("scenario", [])
        if not isinstance(entries, builtins.list):
            problems.append(self.error("scenario", "expected [[scenario]] tables", self._line_of("scenario")))
            entries = []
        for i, entry in enumerate(entries):
            try:
                scenarios.append(self.scenario(i, entry, base_params, common))
            except ValueError as e:
                problems.append(e)
        if "generate" in data:
            generated = check(self.generate, data["generate"], base_params, common)
            scenarios.extend(generated or [])
        if problems:
            raise self.combined(problems)
        if not scenarios:
            raise self.error("scenario", "the suite has no scenarios ([[scenario]] or [generate])")
        names = [s.name for s in scenarios]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise self.error("scenario", f"duplicate scenario name(s) {dup}")
        return Suite(name, version, str(data.get("description", "")), tuple(scenarios), self.path)

    def scenario(
        self, i: int, entry: Any, base_params: dict[str, float | str], common: dict[str, Any]
    ) -> Scenario:
        line = self.scenario_lines[i] if i < len(self.scenario_lines) else None
        where = f"scenario[{i}]"
        if not isinstance(entry, dict):
            raise self.error(where, "expected a table", line)
        unknown = sorted(set(entry) - {"name", "road", "fault", "params"})
        if unknown:
            raise self.error(f"{where}.{unknown[0]}", "unknown key: expected name, road, fault, params", line)
        sname = entry.get("name")
        if not isinstance(sname, str) or not sname:
            what = "missing" if "name" not in entry else f"= {sname!r}"
            raise self.error(
                f"{where}.name", f"{what}: expected a non-empty string", self._field_line(i, "name")
            )
        params = {
            **base_params,
            **self.params(f"{where}.params", entry.get("params", {}), self._field_line(i, "params")),
        }
        return Scenario(
            name=sname,
            road=self.road(f"{where}.road", entry.get("road"), self._field_line(i, "road")),
            fault=self.fault(
                f"{where}.fault", entry.get("fault", {"kind": "none"}), self._field_line(i, "fault")
            ),
            params=params,
            **common,
        )

    def number(self, where: str, value: Any, line: int | None) -> float:
        if (
            isinstance(value, bool)
            or not isinstance(value, (int, float))
            or not value > 0
            or value == float("inf")
        ):
            what = "missing" if value is None else f"= {value!r}"
            raise self.error(where, f"{what}: expected a finite number > 0", line)
        return float(value)

    def params(self, where: str, value: Any, line: int | None) -> dict[str, float | str]:
        if not isinstance(value, dict):
            raise self.error(where, f"= {value!r}: expected a table of parameter name to value", line)
        known = default_params()
        for k in value:
            if k not in known:
                raise self.error(f"{where}.{k}", f"unknown parameter: expected one of {sorted(known)}", line)
        # The values are checked now, by the core's own validation (one plant step of a car
        # built from them), not at the first simulate.
        try:
            simulate("passive", duration=1e-3, params=dict(value), record=False)
        except (TypeError, ValueError) as e:
            raise self.error(where, f"= {value!r}: {e}", line) from e
        return dict(value)

    def road(self, where: str, spec: Any, line: int | None) -> Road:
        if not isinstance(spec, dict):
            got = (
                "missing"
                if spec is None
                else f"= {spec!r} (an {_toml_type(spec)})"
                if _toml_type(spec)[0] in "aeiou"
                else f"= {spec!r} (a {_toml_type(spec)})"
            )
            raise self.error(
                where,
                f"{got}: expected a table such as "
                '{ kind = "iso8608", class = "B", speed_kmh = 60.0 }, '
                f"kind one of {builtins.list(_ROAD_KINDS)}",
                line,
            )
        args = dict(spec)
        kind = args.pop("kind", None)
        if kind not in _ROAD_KINDS:
            raise self.error(
                f"{where}.kind", f"= {kind!r}: expected one of {builtins.list(_ROAD_KINDS)}", line
            )
        if "speed_kmh" in args:
            if "speed_mps" in args:
                raise self.error(where, "give speed_kmh or speed_mps, not both", line)
            kmh = args.pop("speed_kmh")
            args["speed_mps"] = self.number(f"{where}.speed_kmh", kmh, line) / 3.6
        if "class" in args:
            args["road_class"] = args.pop("class")
        try:
            return getattr(Road, kind)(**args)
        except (TypeError, ValueError) as e:
            raise self.error(where, str(e), line) from e

    def fault(self, where: str, spec: Any, line: int | None) -> Fault:
        if not isinstance(spec, dict):
            raise self.error(where, f"= {spec!r}: expected a table", line)
        if "kind" not in spec and isinstance(spec.get("front"), dict) and isinstance(spec.get("rear"), dict):
            unknown = sorted(set(spec) - {"front", "rear"})
            if unknown:
                raise self.error(f"{where}.{unknown[0]}", "unknown key: expected front, rear", line)
            front = self._one_axle(f"{where}.front", spec["front"], line, "front")
            rear = self._one_axle(f"{where}.rear", spec["rear"], line, "rear")
            return Fault.split(front, rear)
        args = dict(spec)
        kind = args.pop("kind", None)
        if kind not in _FAULT_KINDS:
            raise self.error(
                f"{where}.kind", f"= {kind!r}: expected one of {builtins.list(_FAULT_KINDS)}", line
            )
        try:
            return getattr(Fault, kind)(**args)
        except (TypeError, ValueError) as e:
            raise self.error(where, str(e), line) from e

    def _one_axle(self, where: str, spec: Any, line: int | None, axle: str) -> Fault:
        """A fault on one axle only, from a per-axle table (``kind``, ``onset`` and the kind's
        field: ``effectiveness`` for gain, ``bias_n`` for bias, ...)."""
        if not isinstance(spec, dict):
            raise self.error(where, f"= {spec!r}: expected a table", line)
        args = dict(spec)
        kind = args.pop("kind", None)
        if kind not in _FAULT_KINDS:
            raise self.error(
                f"{where}.kind", f"= {kind!r}: expected one of {builtins.list(_FAULT_KINDS)}", line
            )
        other = "rear" if axle == "front" else "front"
        try:
            if kind == "none":
                if args:
                    raise ValueError(f"unexpected field(s) {sorted(args)} for kind 'none'")
                return Fault.none()
            if kind == "gain":
                return Fault.gain(**{axle: args.pop("effectiveness", 1.0), other: 1.0}, **args)
            if kind == "bias":
                return Fault.bias(**{axle: args.pop("bias_n", 0.0), other: 0.0}, **args)
            return getattr(Fault, kind)(**{axle: True, other: False}, **args)
        except (TypeError, ValueError) as e:
            raise self.error(where, str(e), line) from e

    def generate(
        self, gen: Any, base_params: dict[str, float | str], common: dict[str, Any]
    ) -> builtins.list[Scenario]:
        line = self._line_of("generate")
        if not isinstance(gen, dict):
            raise self.error("generate", "expected a table", line)
        unknown = sorted(
            set(gen) - {"count", "draw_seed", "name", "road", "roads", "fault_sampler", "params"}
        )
        if unknown:
            raise self.error(f"generate.{unknown[0]}", "unknown key", line)
        count, draw_seed = gen.get("count"), gen.get("draw_seed")
        for key, value in (("count", count), ("draw_seed", draw_seed)):
            if isinstance(value, bool) or not isinstance(value, int) or value < (1 if key == "count" else 0):
                what = "missing" if key not in gen else f"= {value!r}"
                raise self.error(
                    f"generate.{key}", f"{what}: expected an integer >= {int(key == 'count')}", line
                )
        if count > MAX_GENERATED:
            raise self.error(
                "generate.count", f"= {count!r}: expected an integer in [1, {MAX_GENERATED}]", line
            )
        pattern = gen.get("name", "generated-{index}")
        if "roads" in gen:
            if "road" in gen:
                raise self.error("generate.roads", "give road or roads, not both", line)
            tables = gen["roads"]
            if not isinstance(tables, builtins.list) or not tables:
                raise self.error("generate.roads", "expected a non-empty list of road tables", line)
            roads = [self.road(f"generate.roads[{j}]", t, line) for j, t in enumerate(tables)]
            labels = [road_label(t, j) for j, t in enumerate(tables)]
        else:
            roads, labels = (
                [self.road("generate.road", gen.get("road"), line)],
                [road_label(gen.get("road"), 0)],
            )
        params = {**base_params, **self.params("generate.params", gen.get("params", {}), line)}
        sampler_kw = gen.get("fault_sampler", {})
        if not isinstance(sampler_kw, dict):
            raise self.error("generate.fault_sampler", "expected a table of FaultSampler keywords", line)
        sampler_kw = {
            k: tuple(v) if isinstance(v, builtins.list) and k != "kinds" else v for k, v in sampler_kw.items()
        }
        try:
            sampler = FaultSampler(**sampler_kw)
        except (TypeError, ValueError) as e:
            raise self.error(
                "generate.fault_sampler", str(e), self._line_of("[generate.fault_sampler")
            ) from e
        kinds = sampler.kinds
        out = []
        for k in range(count):
            one = sampler.copy()
            one.kinds = [kinds[k % len(kinds)]]
            fault = one.draw(draw_seed, episode=k)
            r = (k // len(kinds)) % len(roads)
            try:
                name = pattern.format(index=k, kind=kinds[k % len(kinds)], road=labels[r])
            except (KeyError, IndexError, ValueError) as e:
                raise self.error(
                    "generate.name", f"= {pattern!r}: {e!r} (fields: index, kind, road)", line
                ) from e
            out.append(Scenario(name=name, road=roads[r], fault=fault, params=params, **common))
        return out


def road_label(table: Any, index: int) -> str:
    """A name for a road table: ``<class>-<speed>kmh`` for an ISO 8608 road given by class and
    km/h (``D-100kmh``), else ``road<index>``."""
    if (
        isinstance(table, dict)
        and table.get("kind") == "iso8608"
        and "class" in table
        and "speed_kmh" in table
    ):
        return f"{table['class']}-{float(table['speed_kmh']):g}kmh"
    return f"road{index}"


def evaluate(
    suite: Suite | str, controller: Any, *, seeds: Sequence[int] | None = None, **kwargs: Any
) -> builtins.list[dict[str, Any]]:
    """Run ``controller`` (a name of ``CONTROLLER_NAMES`` or a callable, as for
    :func:`halfcar_gym.simulate`) on every scenario of ``suite`` (a :class:`Suite` or a name)
    and every seed (default the suite's): one row per run with ``suite``, ``version``,
    ``scenario``, ``seed`` and the six RMS indicators. ``kwargs`` go to ``simulate``."""
    if not isinstance(suite, Suite):
        suite = load(suite)
    rows = []
    for sc in suite:
        for seed in sc.seeds if seeds is None else seeds:
            m = sc.simulate(controller, seed=int(seed), record=False, **kwargs).metrics
            rows.append(
                {"suite": suite.name, "version": suite.version, "scenario": sc.name, "seed": seed, **m}
            )
    return rows


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m halfcar_gym.scenarios [list | show SUITE | run SUITE CONTROLLER]``."""
    import argparse

    ap = argparse.ArgumentParser(prog="python -m halfcar_gym.scenarios", description=main.__doc__)
    sub = ap.add_subparsers(dest="cmd", required=True)
    sub.add_parser("list", help="names of the shipped suites")
    show = sub.add_parser("show", help="the scenarios of a suite as JSON")
    show.add_argument("suite")
    run = sub.add_parser("run", help="RMS indicators of a controller on every scenario and seed (JSON lines)")
    run.add_argument("suite")
    run.add_argument("controller")
    args = ap.parse_args(argv)
    if args.cmd == "list":
        print("\n".join(list()))
    elif args.cmd == "show":
        print(describe(load(args.suite)))
    else:
        for row in evaluate(args.suite, args.controller):
            print(json.dumps(row))
    return 0


def describe(suite: Suite) -> str:
    """A JSON listing of the suite (scenario names, roads, faults) for humans and diffs."""
    rows = [
        {
            "name": s.name,
            "road": repr(s.road),
            "front": s.fault.front,
            "rear": s.fault.rear,
            "params": dict(s.params),
        }
        for s in suite
    ]
    return json.dumps({"suite": suite.name, "version": suite.version, "scenarios": rows}, indent=2)
