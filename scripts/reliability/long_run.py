"""Long-run stability: every reference controller (``halfcar_gym.CONTROLLER_NAMES``) drives one car
for an hour of simulated time (default 3,600 s, ISO 8608 class B at 60 km/h) on a healthy car and
under each fault kind (gain, bias, stuck, dead, intermittent, drift; from t = 1 s), at the default
control period of ``simulate`` (every 1 ms plant step) and at the env's 10 ms. A run passes when
it never leaves physical bounds (``diverged_at is None``) and its six RMS indicators are finite.

    .venv/bin/python scripts/reliability/long_run.py                    # the full hour (about 5 min here)
    .venv/bin/python scripts/reliability/long_run.py --duration 300 --markdown docs-table.md

Prints one line per run and a Markdown table; exits non-zero if any run failed.
"""

from __future__ import annotations

import argparse
import math
import sys
import time

import halfcar_gym as hg

#: One fault of every kind, on both actuators from t = 1 s.
FAULTS = {
    "healthy": None,
    "gain": lambda: hg.Fault.gain(0.5, 0.5, onset=1.0),
    "bias": lambda: hg.Fault.bias(300.0, -300.0, onset=1.0),
    "stuck": lambda: hg.Fault.stuck(True, True, onset=1.0),
    "dead": lambda: hg.Fault.dead(True, True, onset=1.0),
    "intermittent": lambda: hg.Fault.intermittent(True, True, period=1.0, duty=0.5, onset=1.0),
    "drift": lambda: hg.Fault.drift(True, True, rate_per_s=0.05, floor=0.5, onset=1.0),
}


def run(controller: str, fault: str, duration: float, control_period: float | None, seed: int) -> dict:
    make = FAULTS[fault]
    t0 = time.perf_counter()
    r = hg.simulate(
        controller,
        duration=duration,
        fault=None if make is None else make(),
        seed=seed,
        control_period=control_period,
        record=False,
    )
    finite = all(math.isfinite(v) for v in r.metrics.values())
    return {
        "controller": controller,
        "fault": fault,
        "period": "1 ms" if control_period is None else f"{control_period * 1e3:g} ms",
        "ok": r.diverged_at is None and finite,
        "diverged_at": r.diverged_at,
        "body_acc": r.metrics["body_acc"],
        "defl_front": r.metrics["defl_front"],
        "wall_s": time.perf_counter() - t0,
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--duration", type=float, default=3600.0, help="simulated seconds per run")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--controllers", default=",".join(hg.CONTROLLER_NAMES))
    ap.add_argument("--faults", default=",".join(FAULTS))
    ap.add_argument("--periods", default="default,0.01", help="control periods: 'default' (1 ms) and/or s")
    ap.add_argument("--markdown", default=None, help="also write the table to this file")
    args = ap.parse_args(argv)
    periods = [None if p == "default" else float(p) for p in args.periods.split(",")]
    rows = []
    for period in periods:
        for controller in args.controllers.split(","):
            for fault in args.faults.split(","):
                row = run(controller, fault, args.duration, period, args.seed)
                rows.append(row)
                print(
                    f"{row['period']:>6} {controller:>14} {fault:>12}: "
                    f"{'ok' if row['ok'] else 'FAILED'} diverged_at={row['diverged_at']} "
                    f"body_acc={row['body_acc']:.4g} m/s² ({row['wall_s']:.1f} s)",
                    flush=True,
                )
    faults = args.faults.split(",")
    lines = [
        f"{args.duration:g} s per run, seed {args.seed}, ISO 8608 B at 60 km/h: body_acc RMS (m/s²), "
        "or the time it diverged",
        "",
        "| period | controller | " + " | ".join(faults) + " |",
        "| --- | --- | " + " | ".join("---" for _ in faults) + " |",
    ]
    for period in periods:
        label = "1 ms" if period is None else f"{period * 1e3:g} ms"
        for controller in args.controllers.split(","):
            cells = []
            for fault in faults:
                (row,) = [
                    r
                    for r in rows
                    if r["period"] == label and r["controller"] == controller and r["fault"] == fault
                ]
                cells.append(
                    f"{row['body_acc']:.4f}" if row["ok"] else f"**diverged at {row['diverged_at']} s**"
                )
            lines.append(f"| {label} | {controller} | " + " | ".join(cells) + " |")
    failed = [r for r in rows if not r["ok"]]
    lines += ["", f"{len(rows) - len(failed)} of {len(rows)} runs finite over {args.duration:g} s."]
    table = "\n".join(lines)
    print(table)
    if args.markdown:
        with open(args.markdown, "w", encoding="utf-8") as f:
            f.write(table + "\n")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
