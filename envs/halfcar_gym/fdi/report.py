"""What ``halfcar-gym fdi`` writes: ``fdi.json`` (the scores), ``fdi.md`` (the table) and
``fdi_delay.png`` (detection delay against fault size, by kind)."""

from __future__ import annotations

import importlib
import json
from pathlib import Path
from typing import Any

import numpy as np

from .scoring import FdiScore

#: Detection-delay target of the reference detector (s) for stuck, dead and bias >= 250 N.
DELAY_TARGET_S = 0.1
#: Bias size (N) from which the delay target applies.
BIAS_TARGET_N = 250.0


def load_detector(spec: str) -> Any:
    """``"reference"`` or ``"module:function"``, a factory ``env -> policy`` with ``predict`` and
    ``diagnosis``; ValueError naming the spec if it cannot be imported."""
    from .reference import reference_detector

    if spec == "reference":
        return reference_detector
    module, sep, name = spec.partition(":")
    if not sep or not module or not name:
        raise ValueError(f"--detector {spec!r}: expected 'reference' or 'module:function'")
    try:
        factory = getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError) as e:
        raise ValueError(f"--detector {spec!r}: {e}") from e
    if not callable(factory):
        raise ValueError(f"--detector {spec!r}: not callable")
    return factory


def subset_rows(result: FdiScore) -> list[tuple[str, int, float | None, float | None]]:
    """Rows of the delay target's subsets: bias with |b| >= 250 N, stuck, dead (label, events,
    median delay s, missed rate)."""
    rows = []
    for label, keep in (
        (f"bias ≥ {BIAS_TARGET_N:.0f} N", lambda e: e.kind == "bias" and e.size >= BIAS_TARGET_N),
        ("bias < 250 N", lambda e: e.kind == "bias" and e.size < BIAS_TARGET_N),
    ):
        ev = [e for e in result.events if keep(e)]
        delays = [e.delay_s for e in ev if e.detected and e.delay_s is not None]
        med = float(np.median(delays)) if delays else None
        judged = [e for e in ev if not e.censored]
        missed = sum(e.missed for e in judged) / len(judged) if judged else None
        rows.append((label, len(ev), med, missed))
    return rows


def markdown(result: FdiScore, title: str) -> str:
    lines = [f"# {title}", "", result.markdown_table(), "", "| subset | events | median delay (s) | missed |"]
    lines.append("|---|---:|---:|---:|")
    for label, n, med, missed in subset_rows(result):
        m = "–" if med is None else f"{med:.3f}"
        r = "–" if missed is None else f"{100 * missed:.1f}%"
        lines.append(f"| {label} | {n} | {m} | {r} |")
    return "\n".join(lines) + "\n"


def figure(result: FdiScore, path: Path, caption: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    markers = {"gain": "o", "bias": "s", "stuck": "^", "dead": "v", "intermittent": "D", "drift": "P"}
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    for ax, unit, xlabel in (
        (axes[0], "N", "fault size: |bias| or |stuck force| (N)"),
        (axes[1], "1", "fault size: 1 − min effectiveness (–)"),
    ):
        for kind, marker in markers.items():
            ev = [e for e in result.events if e.kind == kind and e.size_unit == unit and e.detected]
            if ev:
                ax.scatter(
                    [e.size for e in ev], [e.delay_s for e in ev], marker=marker, label=kind, alpha=0.75
                )
        ax.axhline(DELAY_TARGET_S, color="k", ls="--", lw=1, label=f"target {DELAY_TARGET_S} s")
        ax.set_xlabel(xlabel)
        ax.set_yscale("log")
        ax.legend(loc="upper right", fontsize=8)
    axes[0].set_ylabel("detection delay (s)")
    fig.suptitle(caption, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def write(result: FdiScore, out: Path, caption: str) -> list[Path]:
    """Write ``fdi.json``, ``fdi.md`` and ``fdi_delay.png`` into ``out`` (which exists)."""
    data = result.to_json_dict()
    data["subsets"] = [
        {"subset": label, "events": n, "detection_delay_median_s": med, "missed_detection_rate": missed}
        for label, n, med, missed in subset_rows(result)
    ]
    paths = [out / "fdi.json", out / "fdi.md", out / "fdi_delay.png"]
    paths[0].write_text(json.dumps(data, indent=2) + "\n")
    paths[1].write_text(markdown(result, caption))
    figure(result, paths[2], caption)
    return paths
