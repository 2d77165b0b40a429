"""What a benchmark run measured (:class:`BenchmarkResult`) and its text forms: the tidy CSV, the
Markdown tables with their headers, ``summary.md`` with its notes, and :func:`write`, which writes
them all (and the figures of :mod:`.plots`)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .. import evaluate as ev
from . import scores
from .entries import OPTIMUM, PRIVILEGED, REFERENCE, Entry
from .stats import CSV_COLUMNS
from .suites import SuiteRun, fault_kind, road_of


def _score_text(mean: float, half: float) -> str:
    """A score cell: ``mean ± half`` to 0.1 (``–`` without a score)."""
    if math.isnan(mean):
        return "–"
    return f"{mean:.1f}" + ("" if math.isnan(half) else f" ± {half:.1f}")


@dataclass
class BenchmarkResult:
    """What :func:`run` measured.

    Attributes:
        rows: tidy rows, keys :data:`CSV_COLUMNS`.
        runs: one dict per policy × period × suite × scenario × seed (``policy``, ``mode``,
            ``period``, ``suite``, ``scenario``, ``fault_kind``, ``seed`` and :data:`METRICS`).
        entries: the policies in table order; ``not_run``: ``{(label, period): reason}``.
        suites: the suites as run; ``periods``: control periods, s (the first is the main one).
        const_gain: per period and constant-action baseline its choice (:func:`const_gain_choice`).
        series: ``{label: {"t", "body_acc", "force", "onset", ...}}``: one run under the paper's
            fault (:func:`.series.record`); ``spectra``: ``{label: {"body_acc": cars × T, ...}}``
            on the healthy car; ``learning``: the agents' learning curves with the references'
            returns on the same cars (:func:`.series.learning_references`).
        score_refs: per task ``(period, suite, scenario)`` the name of the score's reference
            (:func:`.scores.add_scores`).
        settings: how it was run (for the table headers); ``wall_s``: seconds.
    """

    rows: list[dict[str, Any]]
    runs: list[dict[str, Any]]
    entries: list[Entry]
    not_run: dict[tuple[str, float], str]
    suites: list[SuiteRun]
    periods: list[float]
    const_gain: dict[float, dict[str, dict[str, Any]]] = field(default_factory=dict)
    series: dict[str, dict[str, Any]] = field(default_factory=dict)
    spectra: dict[str, dict[str, Any]] = field(default_factory=dict)
    learning: list[dict[str, Any]] = field(default_factory=list)
    score_refs: dict[tuple[float, str, str], str] = field(default_factory=dict)
    settings: dict[str, Any] = field(default_factory=dict)
    wall_s: float = math.nan

    def select(self, **where: Any) -> list[dict[str, Any]]:
        """Rows whose columns equal the given values (``period`` compared to 1e-12)."""
        out = []
        for r in self.rows:
            ok = True
            for k, v in where.items():
                if k == "period":
                    ok = ok and abs(r[k] - float(v)) < 1e-12
                else:
                    ok = ok and r[k] == v
            if ok:
                out.append(r)
        return out

    def value(
        self,
        policy: str,
        metric: str,
        period: float,
        suite: str,
        *,
        scenario: str = "*",
        fault_kind: str = "*",
        column: str = "mean",
    ) -> Any:
        """One cell of the tidy rows."""
        rows = self.select(
            policy=policy, metric=metric, period=period, suite=suite, scenario=scenario, fault_kind=fault_kind
        )
        if len(rows) != 1:
            raise KeyError(f"{len(rows)} rows for {policy!r}, {metric!r}, {period}, {suite!r}, {scenario!r}")
        return rows[0][column]

    def labels(self, period: float) -> list[str]:
        """Policies in table order at ``period``, run or not."""
        out = []
        for e in self.entries:
            if e.kind == "const" and abs(e.period - period) > 1e-12:  # type: ignore[operator]
                continue
            out.append(e.label)
        return out

    def entry(self, label: str) -> Entry:
        return next(e for e in self.entries if e.label == label)

    def to_csv(self, path: str | Path | None = None) -> str:
        """The tidy rows as CSV (NaN empty); written to ``path`` if given; returns the text."""
        import csv
        import io

        buf = io.StringIO()
        w = csv.DictWriter(buf, fieldnames=list(CSV_COLUMNS), lineterminator="\n")
        w.writeheader()
        for r in self.rows:
            w.writerow(
                {k: ("" if isinstance(r[k], float) and math.isnan(r[k]) else r[k]) for k in CSV_COLUMNS}
            )
        text = buf.getvalue()
        if path is not None:
            Path(path).write_text(text, encoding="utf-8")
        return text

    def _suite(self, name: str) -> SuiteRun:
        return next(s for s in self.suites if s.name == name)

    def header(self, period: float, suite: str) -> str:
        s = self._suite(suite)
        seeds = s.seeds
        seed_txt = f"{seeds[0]}..{seeds[-1]}" if seeds == list(range(seeds[0], seeds[-1] + 1)) else str(seeds)
        setting = "quick" if self.settings.get("quick") else "full"
        return (
            f"{suite} v{s.version} at {period * 1e3:g} ms control: {len(s.scenarios)} scenario(s) × seeds "
            f"{seed_txt}, {s.duration:g} s each, native vector env ({setting} setting); "
            "mean ± 95 % CI (Student t) over runs; cost = mean −reward per control period (benchmark "
            "reward); "
            f"cost / passive, cost / {OPTIMUM} = paired ratios ({OPTIMUM}: the optimum for the linearised "
            "car; it reads the state and the front road over the wheelbase delay; privileged: "
            f"{', '.join(PRIVILEGED)}); Δ = paired change vs {REFERENCE} (negative = lower); "
            + scores.caption(self.score_refs, period, suite)
        )

    def markdown(self, period: float, suite: str) -> str:
        """The main table of ``suite`` at ``period``: a row per policy."""
        cols = [
            ("body_acc", "body_acc (m/s²)", 1.0),
            ("pitch_acc", "pitch_acc (rad/s²)", 1.0),
            ("defl_front", "defl_front (mm)", 1e3),
            ("defl_rear", "defl_rear (mm)", 1e3),
            ("tire_load_front", "tire_load_front (N)", 1.0),
            ("tire_load_rear", "tire_load_rear (N)", 1.0),
            ("body_acc_wk", "Wk body_acc (m/s²)", 1.0),
            ("cost", "cost", 1.0),
        ]
        head = [
            "policy",
            "mode",
            *[c[1] for c in cols],
            "cost / passive",
            f"cost / {OPTIMUM}",
            "score",
            f"Δcost vs {REFERENCE}",
            f"Δbody_acc vs {REFERENCE}",
        ]
        lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        for label in self.labels(period):
            e = self.entry(label)
            reason = self.not_run.get((label, period))
            if reason is not None:
                lines.append(
                    "| " + " | ".join([label, e.mode, f"not run: {reason}"] + [""] * (len(head) - 3)) + " |"
                )
                continue
            if not self.select(policy=label, period=period, suite=suite, metric="cost"):
                continue
            cells = [label, e.mode]
            for metric, _, scale in cols:
                cells.append(self._cell(label, metric, period, suite, scale))
            cells.append(self._ratio_cell(label, "cost", period, suite))
            cells.append(self._ratio_cell(label, "cost", period, suite, "ratio_optimum"))
            cells.append(self._score_cell(label, period, suite))
            for metric in ("cost", "body_acc"):
                cells.append(self._change_cell(label, metric, period, suite))
            lines.append("| " + " | ".join(cells) + " |")
        return "\n".join(lines) + "\n"

    def kinds_markdown(self, period: float, suite: str) -> str:
        """Episode cost by fault kind (``mean ± CI (Δ vs rbf_fosmc_ftc %)``), a row per policy; empty
        if the suite has a single kind."""
        kinds = self._suite(suite).kinds
        if len(kinds) < 2:
            return ""
        head = ["policy", "mode", *kinds, "score (all kinds)"]
        lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        for label in self.labels(period):
            if (label, period) in self.not_run:
                continue
            if not self.select(policy=label, period=period, suite=suite, metric="cost"):
                continue
            cells = [label, self.entry(label).mode]
            for k in kinds:
                c = self._cell(label, "cost", period, suite, 1.0, fault_kind=k)
                ch = self._change_cell(label, "cost", period, suite, fault_kind=k)
                cells.append(c + ("" if ch in ("–", "0") else f" ({ch})"))
            cells.append(self._score_cell(label, period, suite))
            lines.append("| " + " | ".join(cells) + " |")
        return "\n".join(lines) + "\n"

    def roads_markdown(self, period: float, suite: str) -> str:
        """Healthy cost / passive per road (``mean ± CI``, paired on the same cars), a row per
        policy; empty unless the suite drives several roads (the rough tier)."""
        scs = [sc for sc in self._suite(suite).scenarios if road_of(sc) and fault_kind(sc) == "none"]
        if len(scs) < 2:
            return ""
        head = ["policy", "mode", *(road_of(sc) for sc in scs), "score (these roads)"]
        lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        for label in self.labels(period):
            if (label, period) in self.not_run:
                continue
            cells = [label, self.entry(label).mode]
            for sc in scs:
                r = self.select(policy=label, metric="cost", period=period, suite=suite, scenario=sc.name)
                if not r or math.isnan(r[0]["ratio_passive"]):
                    cells.append("–")
                    continue
                x, half = r[0]["ratio_passive"], r[0]["ratio_passive_ci_half"]
                cells.append(f"{x:.3f}" + ("" if math.isnan(half) else f" ± {half:.3f}"))
            cells.append(self._roads_score_cell(label, period, suite, [sc.name for sc in scs]))
            if any(c != "–" for c in cells[2:]):
                lines.append("| " + " | ".join(cells) + " |")
        return "\n".join(lines) + "\n"

    def _cell(
        self, label: str, metric: str, period: float, suite: str, scale: float, fault_kind: str = "*"
    ) -> str:
        r = self.select(
            policy=label, metric=metric, period=period, suite=suite, scenario="*", fault_kind=fault_kind
        )
        if not r or math.isnan(r[0]["mean"]):
            return "–"
        mean, half = r[0]["mean"] * scale, r[0]["ci_half"] * scale
        return ev._fmt(mean) + ("" if math.isnan(half) else f" ± {ev._fmt(half, 2)}")

    def _change_cell(self, label: str, metric: str, period: float, suite: str, fault_kind: str = "*") -> str:
        r = self.select(
            policy=label, metric=metric, period=period, suite=suite, scenario="*", fault_kind=fault_kind
        )
        if not r or math.isnan(r[0]["change_pct"]):
            return "–"
        if label == REFERENCE:
            return "0"
        ch, half = r[0]["change_pct"], r[0]["change_ci_half"]
        return f"{ch:+.1f} %" + ("" if math.isnan(half) else f" ± {half:.1f}")

    def _score_cell(self, label: str, period: float, suite: str, fault_kind: str = "*") -> str:
        r = self.select(
            policy=label, metric=scores.SCORE, period=period, suite=suite, scenario="*", fault_kind=fault_kind
        )
        return _score_text(r[0]["mean"], r[0]["ci_half"]) if r else "–"

    def _roads_score_cell(self, label: str, period: float, suite: str, scenarios: list[str]) -> str:
        x = [
            r[scores.SCORE]
            for r in self.runs
            if r["policy"] == label
            and abs(r["period"] - period) < 1e-12
            and r["suite"] == suite
            and r["scenario"] in scenarios
            and not math.isnan(r[scores.SCORE])
        ]
        mean, half, _ = ev.ci95(x)
        return _score_text(mean, half)

    def _ratio_cell(
        self, label: str, metric: str, period: float, suite: str, column: str = "ratio_passive"
    ) -> str:
        r = self.select(policy=label, metric=metric, period=period, suite=suite, scenario="*", fault_kind="*")
        if not r or math.isnan(r[0][column]):
            return "–"
        x, half = r[0][column], r[0][f"{column}_ci_half"]
        return f"{x:.3f}" + ("" if math.isnan(half) else f" ± {half:.3f}")

    def main_tables(self) -> str:
        """The main tables (main period, every suite) with their headers."""
        p = self.periods[0]
        return "\n".join(f"{self.header(p, s.name)}\n\n{self.markdown(p, s.name)}" for s in self.suites)

    def ci_half_widths(self, period: float, suite: str, column: str = "ratio_optimum") -> list[float]:
        """The 95 % CI half-widths of ``column`` (``ratio_optimum``: cost / lqr; ``ratio_passive``)
        of every policy's cost on ``suite`` at ``period`` (the normaliser itself left out)."""
        out = []
        for r in self.select(metric="cost", period=period, suite=suite, scenario="*", fault_kind="*"):
            h = r[f"{column}_ci_half"]
            if not math.isnan(h) and h > 0:
                out.append(float(h))
        return out

    def quick_note(self) -> str:
        """In the quick setting, what its n can resolve: per suite at the main period the measured
        95 % CI half-widths over the policies of cost / lqr (cost / passive without lqr); empty
        in the full setting."""
        if not self.settings.get("quick"):
            return ""
        p = self.periods[0]
        names = {"ratio_optimum": f"cost / {OPTIMUM}", "ratio_passive": "cost / passive"}
        for column in names:
            parts = []
            for s in self.suites:
                h = self.ci_half_widths(p, s.name, column)
                if h:
                    parts.append(
                        f"{s.name} (n = {len(s.scenarios)} × {len(s.seeds)}) {min(h):.3f}-{max(h):.3f}, "
                        f"median {float(np.median(h)):.3f}"
                    )
            if parts:
                break
        else:
            return ""
        name = names[column]
        return (
            f"Quick setting: {len(self.suites[0].seeds)} seeds, {self.suites[0].duration:g} s runs, one "
            "scenario per fault kind, too few to separate close policies. The 95 % CI half-width of "
            f"{name} at {p * 1e3:g} ms is {'; '.join(parts)}: policies whose {name} differ by less "
            "than about that cannot be ranked from this run. Rerun without --quick (every scenario, "
            "the suites' own seeds, 10 s runs) before comparing them."
        )

    def summary(self, aggregates: Any = None) -> str:
        """Every table: per period × suite the main table and the fault-kind breakdown, the
        ``aggregates`` (:func:`.aggregates.aggregate`) if given, then notes."""
        parts = ["# Benchmark", "", self._settings_text(), ""]
        for p in self.periods:
            for s in self.suites:
                parts += [
                    f"## {s.name}, control every {p * 1e3:g} ms",
                    "",
                    self.header(p, s.name),
                    "",
                    self.markdown(p, s.name),
                ]
                kinds = self.kinds_markdown(p, s.name)
                if kinds:
                    parts += [f"Episode cost by fault kind ({s.name}, {p * 1e3:g} ms):", "", kinds]
                roads = self.roads_markdown(p, s.name)
                if roads:
                    parts += [f"Healthy cost / passive by road ({s.name}, {p * 1e3:g} ms):", "", roads]
        if aggregates is not None:
            from .aggregates import markdown

            parts += ["## Scores across suites and training seeds", "", markdown(aggregates)]
        parts += ["## Notes", "", *self._notes()]
        return "\n".join(parts) + "\n"

    def _settings_text(self) -> str:
        st = self.settings
        return (
            f"Suites {', '.join(f'{s.name} v{s.version}' for s in self.suites)}; control periods "
            f"{', '.join(f'{p * 1e3:g} ms' for p in self.periods)} (main {self.periods[0] * 1e3:g} ms); "
            f"{'quick' if st.get('quick') else 'full'} setting; halfcar_gym {st.get('version', '?')}; "
            f"{self.wall_s:.1f} s wall time."
        )

    def _notes(self) -> list[str]:
        notes = [f"* {self.quick_note()}"] if self.quick_note() else []
        for p, chosen in self.const_gain.items():
            for name, g in chosen.items():
                k = g["key"]
                per = ", ".join(f"{s} {v:.3f}" for s, v in g["per_suite"].items())
                notes.append(
                    f"* {name} at {p * 1e3:g} ms: constant action {[round(v, 2) for v in g['best']]} "
                    f"({k['schedule']}), chosen by coordinate search on a {k['levels']}-level grid per "
                    f"action over [-1, 1] on tuning seeds {k['seeds']} ({k['duration']:g} s) across "
                    f"every suite's scenarios with their faults (cost / passive there: {per})"
                    f"{' (cached)' if g.get('cached') else ''}."
                )
        for e in self.entries:
            if e.kind == "agent":
                m = e.meta
                notes.append(
                    f"* agent {e.label}: {m.get('algo', '?')}, seed {m.get('seed', '?')}, "
                    f"{m.get('timesteps', '?')} steps, {m.get('wall_time_s', '?')} s training, env "
                    f"{m.get('env_id', '?')}, {e.mode} mode, control every {e.period * 1e3:g} ms."  # type: ignore[operator]
                )
        for (label, p), why in self.not_run.items():
            notes.append(f"* {label} not run at {p * 1e3:g} ms: {why}.")
        for name, why in self.settings.get("agents_failed", {}).items():
            notes.append(f"* agent {name} not loaded: {why}.")
        if not any(e.kind == "agent" for e in self.entries):
            notes.append("* no shipped agents (halfcar_gym.agents.list() is empty or --agents none).")
        notes.append(f"* {ev.WK_CONTROL_RATE_NOTE}")
        return notes


def _ms(p: float) -> str:
    return f"{p * 1e3:g}ms"


def write(result: BenchmarkResult, out: str | Path, *, figures: bool = True) -> list[Path]:
    """Write the CSV, the Markdown tables, ``summary.md`` and (``figures``, needs matplotlib) the
    PNGs into ``out``; returns the paths written."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / "benchmark.csv"]
    result.to_csv(paths[0])
    for p in result.periods:
        for s in result.suites:
            path = out / f"table_{s.name}_{_ms(p)}.md"
            path.write_text(f"{result.header(p, s.name)}\n\n{result.markdown(p, s.name)}", encoding="utf-8")
            paths.append(path)
            breakdowns = (
                ("kinds", "Episode cost by fault kind.", result.kinds_markdown(p, s.name)),
                ("roads", "Healthy cost / passive by road.", result.roads_markdown(p, s.name)),
            )
            for prefix, caption, table in breakdowns:
                if table:
                    path = out / f"{prefix}_{s.name}_{_ms(p)}.md"
                    path.write_text(f"{caption} {result.header(p, s.name)}\n\n{table}", encoding="utf-8")
                    paths.append(path)
    from . import aggregates

    paths.append(aggregates.write_runs_csv(result, out / "runs.csv"))
    agg = aggregates.aggregate(result)
    if agg is not None:
        path = out / "aggregates.md"
        path.write_text(aggregates.markdown(agg), encoding="utf-8")
        paths += [path, aggregates.write_csv(agg, out / "aggregates.csv")]
        if figures:
            paths.append(aggregates.plot(agg, out / "aggregates.png"))
    (out / "summary.md").write_text(result.summary(agg), encoding="utf-8")
    paths.append(out / "summary.md")
    if figures:
        from .plots import write_plots

        paths += write_plots(result, out)
    return paths
