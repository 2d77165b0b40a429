"""The benchmark's figures (matplotlib, Agg backend), each titled with its setting (suite, control
period, run length, quick or full) and n (scenarios × seeds), intervals being 95 % CIs of the
mean over runs (Student t):

* ``pareto_<suite>_<P>ms.png``: body acceleration against the mean tire load of both axles;
* ``bars_<suite>_<P>ms.png``: each indicator's RMS and the cost as paired ratios to passive, with
  passive (1) and the optimum ``lqr`` as reference lines;
* ``psd_body_acc.png``: the healthy car's body-acceleration PSD (Welch) with the ISO 2631-1 bands;
* ``timeseries.png``: body acceleration and actuator forces under the paper's fault, onset marked;
* ``learning_curves.png``: the agents' evaluation returns with passive's and the optimum's.

References (filled markers: circles, diamonds when privileged, squares in gain mode) and learned
agents (triangles) are separate legend groups; every policy keeps one colour across figures
(40 distinct colours before any repeats) and a number, which labels its point in the scatter.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from .. import evaluate as ev
from .._core import INDICATORS
from .entries import OPTIMUM, PASSIVE, PRIVILEGED
from .report import BenchmarkResult, _ms

#: Figure resolution, dots per inch (keeps each PNG well under 200 KiB).
DPI = 100
#: The time series' moving RMS window, s.
RMS_WINDOW_S = 0.5
#: Welch segment length, s (frequency resolution 1/SEGMENT_S Hz), at any sampling period.
SEGMENT_S = 2.56
#: ISO 2631-1: the band where vertical whole-body vibration is felt most (Wk's peak), and the
#: band of the body's vertical resonances that suspension work reports.
ISO_SENSITIVE_HZ = (4.0, 8.0)
ISO_BAND_HZ = (1.0, 8.0)
_UNITS = {
    "body_acc": "body acceleration",
    "pitch_acc": "pitch acceleration",
    "defl_front": "front deflection",
    "defl_rear": "rear deflection",
    "tire_load_front": "front tire load",
    "tire_load_rear": "rear tire load",
    "cost": "episode cost",
}


# ---- style ---------------------------------------------------------------------------------------
def _palette(plt: Any) -> list[Any]:
    """Distinct colours, strong ones first: tab20's dark half, tab20b's darkest and middle tones,
    Dark2, then the light tones (tab20's greys left out: grey-black is passive's)."""
    a, b, d = plt.get_cmap("tab20"), plt.get_cmap("tab20b"), plt.get_cmap("Dark2")
    return (
        [a(i) for i in range(0, 20, 2) if i != 14]
        + [b(i) for i in range(0, 20, 4)]
        + [b(i) for i in range(2, 20, 4)]
        + [d(i) for i in range(8) if i != 7]
        + [a(i) for i in range(1, 20, 2) if i != 15]
        + [b(i) for i in range(1, 20, 2)]
    )


def _styles(plt: Any, result: BenchmarkResult) -> dict[str, dict[str, Any]]:
    """Per label: ``color``, ``marker``, ``group`` (``reference``/``agent``), ``number`` (1-based,
    table order, references first)."""
    colors = iter(_palette(plt) * 4)
    labels = list(dict.fromkeys(e.label for e in result.entries))
    refs = [lab for lab in labels if result.entry(lab).kind != "agent"]
    agents = [lab for lab in labels if result.entry(lab).kind == "agent"]
    out: dict[str, dict[str, Any]] = {}
    for i, lab in enumerate(refs + agents):
        e = result.entry(lab)
        if e.kind == "agent":
            marker, group = ("v" if e.mode == "gain" else "^"), "agent"
        else:
            marker, group = ("s" if e.mode == "gain" else "D" if lab in PRIVILEGED else "o"), "reference"
        color = "k" if lab == PASSIVE else next(colors)
        out[lab] = {"color": color, "marker": marker, "group": group, "number": i + 1}
    return out


def _n_text(result: BenchmarkResult, suite: str) -> str:
    s = result._suite(suite)
    k, m = len(s.scenarios), len(s.seeds)
    return f"n = {k} scenario{'s' if k > 1 else ''} × {m} seeds = {k * m} runs"


def _setting(result: BenchmarkResult, suite: str, period: float | None = None) -> str:
    s = result._suite(suite)
    quick = "quick" if result.settings.get("quick") else "full"
    per = "" if period is None else f", control every {period * 1e3:g} ms"
    return f"{suite} v{s.version}{per}, {s.duration:g} s runs, {quick} setting"


def _legend_axis(fig: Any, ax_leg: Any, styles: dict[str, dict[str, Any]], labels: list[str]) -> None:
    """The numbered legend in its own axes: references, then learned agents."""
    from matplotlib.lines import Line2D

    handles, texts = [], []
    for group, title in (("reference", "references"), ("agent", "learned agents")):
        mine = [lab for lab in labels if styles[lab]["group"] == group]
        if not mine:
            continue
        handles.append(Line2D([], [], linestyle="none"))
        texts.append(f"$\\bf{{{title.replace(' ', '~')}}}$")
        for lab in mine:
            st = styles[lab]
            handles.append(Line2D([], [], linestyle="none", marker=st["marker"], color=st["color"], ms=6))
            texts.append(f"{st['number']:>2}  {lab}")
    ax_leg.axis("off")
    ax_leg.legend(
        handles, texts, loc="upper left", fontsize=7, frameon=False, handletextpad=0.4, borderaxespad=0
    )


# ---- label placement -----------------------------------------------------------------------------
def _place_labels(
    ax: Any,
    xy: list[tuple[float, float]],
    texts: list[str],
    fontsize: float = 7,
    lines: list[tuple[tuple[float, float], tuple[float, float]]] = (),  # type: ignore[assignment]
) -> None:
    """Number labels beside their points without overlapping each other or the points (and, if
    they can, the ``lines``, e.g. error bars, in data coordinates): each label takes, in turn
    (densest points first), the free candidate position nearest its point, with a leader line
    when pushed out."""
    fig = ax.figure
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    to_px = ax.transData.transform
    pts = np.array([to_px(p) for p in xy])
    px_per_pt = fig.dpi / 72.0

    def extent(text: str) -> tuple[float, float]:
        probe = ax.text(0, 0, text, fontsize=fontsize)
        bb = probe.get_window_extent(renderer)
        probe.remove()
        return bb.width + 1.0, bb.height + 1.0

    boxes: list[tuple[float, float, float, float]] = []
    marker = 4.5 * px_per_pt
    obstacles = [(x - marker, y - marker, x + marker, y + marker) for x, y in pts]
    thin = []
    for a, b in lines:
        (x0, y0), (x1, y1) = to_px(a), to_px(b)
        thin.append((min(x0, x1) - 1.5, min(y0, y1) - 1.5, max(x0, x1) + 1.5, max(y0, y1) + 1.5))
    bbox = ax.get_window_extent()

    def overlap(
        b: tuple[float, float, float, float], others: list[tuple[float, float, float, float]]
    ) -> float:
        tot = 0.0
        for o in others:
            w = min(b[2], o[2]) - max(b[0], o[0])
            hh = min(b[3], o[3]) - max(b[1], o[1])
            if w > 0 and hh > 0:
                tot += w * hh
        return tot

    density = [int(np.sum(np.hypot(*(pts - p).T) < 30)) for p in pts]
    order = sorted(range(len(pts)), key=lambda i: -density[i])
    for i in order:
        w, h = extent(texts[i])
        best, best_cost = None, math.inf
        for ring in range(1, 25):
            r = 4.0 + 5.0 * ring
            for k in range(8 + 4 * (ring // 3)):  # more directions on the outer rings
                ang = 2 * math.pi * k / (8 + 4 * (ring // 3)) + math.pi / 4
                cx, cy = pts[i][0] + r * math.cos(ang), pts[i][1] + r * math.sin(ang)
                b = (cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2)
                outside = b[0] < bbox.x0 or b[2] > bbox.x1 or b[1] < bbox.y0 or b[3] > bbox.y1
                cost = (
                    1e4 * overlap(b, boxes)
                    + 10 * overlap(b, obstacles)
                    + 2 * overlap(b, thin)
                    + r
                    + (1e9 if outside else 0)
                )
                if cost < best_cost:
                    best, best_cost = (cx, cy, b), cost
            if best is not None and best_cost < 4.0 + 5.0 * (ring + 1):  # a free spot on this ring
                break
        assert best is not None
        cx, cy, b = best
        boxes.append(b)
        far = math.hypot(cx - pts[i][0], cy - pts[i][1]) > 10
        ax.annotate(
            texts[i],
            xy=xy[i],
            xytext=ax.transData.inverted().transform((cx, cy)),
            textcoords="data",
            fontsize=fontsize,
            ha="center",
            va="center",
            arrowprops={"arrowstyle": "-", "lw": 0.6, "color": "0.25", "shrinkA": 0, "shrinkB": 2}
            if far
            else None,
        )


# ---- figures -------------------------------------------------------------------------------------
def write_plots(result: BenchmarkResult, out: str | Path) -> list[Path]:
    """The PNG figures of the module docstring; returns the paths written."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out)
    styles = _styles(plt, result)
    paths: list[Path] = []
    for p in result.periods:
        for s in result.suites:
            labels = [
                lab
                for lab in result.labels(p)
                if result.select(policy=lab, period=p, suite=s.name, metric="cost")
            ]
            if not labels:
                continue
            paths.append(
                _pareto(plt, result, styles, p, s.name, labels, out / f"pareto_{s.name}_{_ms(p)}.png")
            )
            if any(lab == PASSIVE for lab in labels):
                paths.append(
                    _bars(plt, result, styles, p, s.name, labels, out / f"bars_{s.name}_{_ms(p)}.png")
                )
    if result.spectra:
        path = _psd(plt, result, styles, out / "psd_body_acc.png")
        if path is not None:
            paths.append(path)
    if result.series:
        paths.append(_timeseries(plt, result, styles, out / "timeseries.png"))
    if result.learning:
        paths.append(_learning(plt, result, styles, out / "learning_curves.png"))
    return paths


def _save(plt: Any, fig: Any, path: Path, dpi: float = DPI) -> Path:
    """Save as a 256-colour PNG (Pillow, a matplotlib dependency): a third of the RGBA size."""
    import io

    from PIL import Image

    buf = io.BytesIO()
    fig.savefig(buf, dpi=dpi, format="png")
    plt.close(fig)
    buf.seek(0)
    with Image.open(buf) as im:
        im.convert("RGB").quantize(colors=256, method=Image.Quantize.MEDIANCUT).save(path, optimize=True)
    return path


def _pareto(
    plt: Any,
    result: BenchmarkResult,
    styles: dict[str, dict[str, Any]],
    p: float,
    suite: str,
    labels: list[str],
    path: Path,
) -> Path:
    # The plot keeps its size (4.96 in tall, 0.68 in below the top); the figure grows downwards
    # when the numbered legend (one 0.155 in row per policy and group title) needs more room.
    rows = len(labels) + len({styles[lab]["group"] for lab in labels})
    top, plot_h, bottom = 0.68, 4.96, 0.56
    height = max(top + plot_h + bottom, top + 0.155 * rows + 0.2)
    fig = plt.figure(figsize=(10.5, height))
    ax = fig.add_axes((0.08, 1 - (top + plot_h) / height, 0.6, plot_h / height))
    ax_leg = fig.add_axes((0.71, 0.2 / height, 0.28, 1 - (top + 0.2) / height))
    xy, nums, at = [], [], {}
    bars: list[tuple[tuple[float, float], tuple[float, float]]] = []
    for lab in labels:
        mine = [
            r
            for r in result.runs
            if r["policy"] == lab and r["suite"] == suite and abs(r["period"] - p) < 1e-12
        ]
        tm, th, _ = ev.ci95([(r["tire_load_front"] + r["tire_load_rear"]) / 2 for r in mine])
        bm, bh, _ = ev.ci95([r["body_acc"] for r in mine])
        st = styles[lab]
        ax.errorbar(
            tm,
            bm,
            xerr=0 if math.isnan(th) else th,
            yerr=0 if math.isnan(bh) else bh,
            fmt=st["marker"],
            color=st["color"],
            ms=6 if st["group"] == "reference" else 8,
            mec="k" if st["group"] == "agent" else st["color"],
            mew=0.5,
            elinewidth=0.8,
            capsize=2,
            zorder=3,
        )
        xy.append((tm, bm))
        nums.append(str(st["number"]))
        if not math.isnan(th):
            bars += [((tm - th, bm), (tm + th, bm))]
        if not math.isnan(bh):
            bars += [((tm, bm - bh), (tm, bm + bh))]
        at[lab] = (tm, bm)
    for lab, ls, name in ((PASSIVE, ":", "passive"), (OPTIMUM, "--", f"{OPTIMUM} (optimum)")):
        if lab in at:
            ax.axhline(at[lab][1], color="0.4", ls=ls, lw=0.8, zorder=1)
            ax.axvline(at[lab][0], color="0.4", ls=ls, lw=0.8, zorder=1)
            ax.annotate(
                name,
                (1.0, at[lab][1]),
                xycoords=("axes fraction", "data"),
                xytext=(-2, 2),
                textcoords="offset points",
                ha="right",
                va="bottom",
                fontsize=7,
                color="0.3",
            )
    ax.margins(0.12)
    ax.set_xlabel("dynamic tire load, mean of both axles (N RMS)")
    ax.set_ylabel("body acceleration (m/s² RMS)")
    ax.grid(alpha=0.3)
    fig.suptitle(
        f"Comfort against road holding: {_setting(result, suite, p)}\n"
        f"mean ± 95 % CI over {_n_text(result, suite)}; lower left is better; "
        f"lines through passive (dotted) and {OPTIMUM}, the optimum (dashed)",
        fontsize=9,
    )
    _place_labels(ax, xy, nums, lines=bars)
    _legend_axis(fig, ax_leg, styles, labels)
    return _save(plt, fig, path)


def _bars(
    plt: Any,
    result: BenchmarkResult,
    styles: dict[str, dict[str, Any]],
    p: float,
    suite: str,
    labels: list[str],
    path: Path,
) -> Path:
    """A forest plot: per metric the paired ratio to passive with its 95 % CI, a row per policy."""
    metrics = [*INDICATORS, "cost"]
    refs = [lab for lab in labels if styles[lab]["group"] == "reference"]
    agents = [lab for lab in labels if styles[lab]["group"] == "agent"]
    order = refs + agents
    ypos = {lab: -(i + (1.0 if lab in agents else 0.0)) for i, lab in enumerate(order)}
    height = 1.6 + 0.2 * (len(order) + 1)
    fig, axes = plt.subplots(1, len(metrics), figsize=(15, height), sharey=True, layout="constrained")
    for ax, m in zip(axes, metrics, strict=True):
        vals: dict[str, tuple[float, float]] = {}
        for lab in order:
            r = result.select(policy=lab, period=p, suite=suite, metric=m, scenario="*", fault_kind="*")
            if r and not math.isnan(r[0]["ratio_passive"]):
                h = r[0]["ratio_passive_ci_half"]
                vals[lab] = (r[0]["ratio_passive"], 0.0 if math.isnan(h) else h)
        if not vals:
            continue
        lo = min(v - h for v, h in vals.values())
        hi = min(max(v + h for v, h in vals.values()), 2.0)
        pad = 0.06 * max(hi - lo, 0.05)
        left, right = lo - pad, hi + pad
        for lab, (v, h) in vals.items():
            st = styles[lab]
            if v > right:  # off the scale: an arrow at the edge with the value
                ax.plot(right, ypos[lab], ">", color=st["color"], ms=5)
                ax.annotate(
                    f"{v:.2f}",
                    (right, ypos[lab]),
                    xytext=(-4, 0),
                    textcoords="offset points",
                    ha="right",
                    va="center",
                    fontsize=6,
                )
                continue
            ax.errorbar(
                v, ypos[lab], xerr=h, fmt=st["marker"], color=st["color"], ms=4, elinewidth=0.9, capsize=1.5
            )
        ax.axvline(1.0, color="k", lw=0.8)
        if OPTIMUM in vals:
            ax.axvline(vals[OPTIMUM][0], color="0.35", lw=0.8, ls="--")
        ax.set_xlim(left, right)
        ax.set_title(_UNITS.get(m, m), fontsize=8)
        ax.set_xlabel(("cost" if m == "cost" else "RMS") + " / passive (–)", fontsize=7)
        ax.tick_params(labelsize=7)
        ax.grid(axis="x", alpha=0.3)
        if agents:
            ax.axhline(-(len(refs) + 0.5), color="0.6", lw=0.5)
    axes[0].set_yticks([ypos[lab] for lab in order], [f"{styles[lab]['number']}  {lab}" for lab in order])
    for t, lab in zip(axes[0].get_yticklabels(), order, strict=True):
        t.set_color("0.1" if styles[lab]["group"] == "reference" else "#8b1a1a")
    axes[0].set_ylim(min(ypos.values()) - 0.8, 0.8)
    fig.suptitle(
        f"Paired ratio to passive per indicator and cost: {_setting(result, suite, p)}; mean ± 95 % CI "
        f"over {_n_text(result, suite)}\nsolid line: passive = 1; dashed: {OPTIMUM}, the optimum; "
        "references above the thin line, learned agents (red names) below; lower is better",
        fontsize=9,
    )
    return _save(plt, fig, path)


def _psd(plt: Any, result: BenchmarkResult, styles: dict[str, dict[str, Any]], path: Path) -> Path | None:
    try:
        from scipy.signal import welch
    except ImportError:  # pragma: no cover - scipy comes with the bench extra's pymoo
        return None
    fig, (ax, ax_r) = plt.subplots(
        2, 1, figsize=(8.5, 7), sharex=True, gridspec_kw={"height_ratios": [2, 1]}, layout="constrained"
    )
    psds: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    first = next(iter(result.spectra.values()))
    for lab, sp in result.spectra.items():
        fs = 1.0 / sp["period"]
        x = np.asarray(sp["body_acc"], dtype=float)
        nper = min(x.shape[1], round(SEGMENT_S * fs))
        f, pxx = welch(x, fs=fs, window="hann", nperseg=nper, axis=-1)
        psds[lab] = (f[1:], pxx.mean(axis=0)[1:])
    ref_f, ref_p = psds.get(PASSIVE, (None, None))
    for lab, (f, pm) in psds.items():
        st = styles[lab]
        sp = result.spectra[lab]
        name = (
            f"{lab} ({'learned, ' if st['group'] == 'agent' else ''}{sp['period'] * 1e3:g} ms): "
            f"{band_rms(f, pm, *ISO_BAND_HZ):.3f} | {band_rms(f, pm, *ISO_SENSITIVE_HZ):.3f}"
        )
        ax.loglog(f, pm, color=st["color"], lw=1.3 if lab in (PASSIVE, OPTIMUM) else 1.0, label=name)
        if ref_f is not None and lab != PASSIVE:
            ax_r.loglog(f, pm / np.interp(f, ref_f, ref_p), color=st["color"], lw=1.0)
    for a in (ax, ax_r):
        a.axvspan(*ISO_SENSITIVE_HZ, color="orange", alpha=0.18, lw=0)
        for fb in ISO_BAND_HZ:
            a.axvline(fb, color="0.3", ls="--", lw=0.7)
        a.grid(which="both", alpha=0.25)
    ax_r.axhline(1.0, color="k", lw=0.8)
    ymax = max(pm.max() for _, pm in psds.values())
    ax.annotate(
        "",
        xy=(ISO_BAND_HZ[0], ymax * 2.2),
        xytext=(ISO_BAND_HZ[1], ymax * 2.2),
        arrowprops={"arrowstyle": "<->", "lw": 0.8},
    )
    ax.text(math.sqrt(ISO_BAND_HZ[0] * ISO_BAND_HZ[1]), ymax * 2.6, "1–8 Hz", ha="center", fontsize=8)
    ax.text(
        math.sqrt(ISO_SENSITIVE_HZ[0] * ISO_SENSITIVE_HZ[1]),
        ymax * 0.9,
        "ISO 2631-1\nmost sensitive\n4–8 Hz",
        ha="center",
        va="top",
        fontsize=7,
        color="#a05000",
    )
    ymin = min(pm.min() for _, pm in psds.values())
    ax.set_ylim(ymin / 20, ymax * 5)  # room for the legend below the curves
    lo = 1.0 / SEGMENT_S
    hi = max(0.5 / sp["period"] for sp in result.spectra.values())
    ax.set_xlim(lo, hi)
    ax.set_ylabel("body acceleration PSD (m²/s⁴/Hz)")
    ax_r.set_ylabel("PSD / passive's (–)")
    ax_r.set_xlabel("frequency (Hz)")
    ax.legend(
        fontsize=7.5,
        loc="lower left",
        title="policy (control period): RMS in 1–8 Hz | 4–8 Hz (m/s²)",
        title_fontsize=7.5,
    )
    n = len(first["seeds"])
    fig.suptitle(
        f"Body-acceleration PSD on the healthy car: {first['suite']}/{first['scenario']}, "
        f"n = {n} cars (seeds {first['seeds'][0]}..{first['seeds'][-1]}), "
        f"{len(first['body_acc'][0]) * first['period']:g} s each\n"
        f"mean of per-car Welch PSDs (Hann, {SEGMENT_S:g} s segments) of the body acceleration sampled "
        "once per control period (agent at its own)",
        fontsize=9,
    )
    return _save(plt, fig, path)


def _moving_rms(x: np.ndarray, n: int) -> np.ndarray:
    """RMS over the last ``n`` samples (fewer at the start)."""
    c = np.concatenate([[0.0], np.cumsum(np.square(x))])
    k = np.arange(1, len(x) + 1)
    lo = np.maximum(k - n, 0)
    return np.sqrt((c[k] - c[lo]) / (k - lo))


def band_rms(f: np.ndarray, psd: np.ndarray, lo: float, hi: float) -> float:
    """RMS (square root of the PSD's integral, trapezoid rule) between ``lo`` and ``hi`` Hz."""
    m = (f >= lo) & (f <= hi)
    return float(np.sqrt(np.trapezoid(psd[m], f[m])))


def _timeseries(plt: Any, result: BenchmarkResult, styles: dict[str, dict[str, Any]], path: Path) -> Path:
    fig, axes = plt.subplots(4, 1, figsize=(9, 8.5), sharex=True, layout="constrained")
    first = next(iter(result.series.values()))
    for lab, sr in result.series.items():
        st = styles[lab]
        kw = {
            "color": st["color"],
            "lw": 1.0 if lab == PASSIVE else 0.9,
            "label": f"{lab} ({sr['period'] * 1e3:g} ms)",
        }
        acc = np.asarray(sr["body_acc"], dtype=float)
        axes[0].plot(sr["t"], acc, **kw)
        axes[1].plot(sr["t"], _moving_rms(acc, max(1, round(RMS_WINDOW_S / sr["period"]))), **kw)
        force = np.asarray(sr["force"], dtype=float).reshape(len(sr["t"]), -1)
        axes[2].plot(sr["t"], force[:, 0], **kw)
        axes[3].plot(sr["t"], force[:, 1], **kw)
    onset = first.get("onset")
    for ax in axes:
        if onset is not None:
            ax.axvline(onset, color="crimson", lw=1.2, ls="--")
        ax.grid(alpha=0.3)
    if onset is not None:
        axes[0].annotate(
            f"fault onset, t = {onset:g} s",
            (onset, 1.0),
            xycoords=("data", "axes fraction"),
            xytext=(3, -3),
            textcoords="offset points",
            va="top",
            fontsize=8,
            color="crimson",
        )
    axes[0].set_ylabel("body acceleration\n(m/s²)")
    axes[1].set_ylabel(f"body acceleration,\nRMS of last {RMS_WINDOW_S:g} s (m/s²)")
    axes[2].set_ylabel("front actuator\nforce (N)")
    axes[3].set_ylabel("rear actuator\nforce (N)")
    axes[3].set_xlabel("time (s)")
    axes[0].legend(fontsize=8, ncol=2, loc="lower center", bbox_to_anchor=(0.5, 1.0), frameon=False)
    head = f"{first['suite']}/{first['scenario']}, seed {first['seed']}, one car"
    fig.suptitle(
        f"Under the paper's fault ({first['fault']}, from t = {onset:g} s): {head}\nbody acceleration "
        "and delivered actuator forces, sampled once per control period"
        if onset is not None
        else head,
        fontsize=9,
    )
    return _save(plt, fig, path)


def _learning(plt: Any, result: BenchmarkResult, styles: dict[str, dict[str, Any]], path: Path) -> Path:
    groups = result.learning
    fig, axes = plt.subplots(
        len(groups), 1, figsize=(11, 3.3 * len(groups) + 0.7), squeeze=False, layout="constrained"
    )
    for ax, g in zip(axes[:, 0], groups, strict=True):
        finals = []
        for lab in g["agents"]:
            steps, mean, _ = g["curves"][lab]
            ax.plot(steps / 1e6, mean, color=styles[lab]["color"], lw=1.3, marker=".", ms=4, label=lab)
            finals.append(mean)
        for key, name, ls in (("passive", "passive", ":"), ("optimum", f"{OPTIMUM} (optimum)", "--")):
            v = g.get(key, math.nan)
            if math.isnan(v):
                continue
            ax.axhline(v, color="k", ls=ls, lw=1.0, label=f"{name}: {v:.1f}")
        # Keep the references and the curves' later part in view (early evaluations can be far off).
        late = np.concatenate([m[len(m) // 3 :] for m in finals])
        refs = [g[k] for k in ("passive", "optimum") if not math.isnan(g.get(k, math.nan))]
        span = [*late, *refs]
        lo, hi = min(span), max(span)
        ax.set_ylim(lo - 0.12 * (hi - lo), hi + 0.12 * (hi - lo))
        ax.set_title(
            f"{g['setting']}, control every {g['period'] * 1e3:g} ms, {g['episode_s']:g} s episodes, "
            f"n = {g['cars']} held-out cars",
            fontsize=8,
        )
        ax.set_xlabel("training steps (millions of env steps)", fontsize=8)
        ax.set_ylabel("return per episode\n(mean over cars)", fontsize=8)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    fig.suptitle(
        "Learning curves: each agent's evaluation return on its held-out cars (seeds 500000 + i) under "
        "its training reward;\npassive (dotted) and the optimum lqr (dashed) driven on the same cars, "
        "faults and reward",
        fontsize=9,
    )
    return _save(plt, fig, path)
