"""The detection-delay bound: what a perfect detector that is late by τ is worth. The controller
is ``lqg`` (sensors) until τ after the onset, then ``lqr_fault_aware`` told the fault (both
policies advance every step on the same cars, so the switch hands over a warm controller). At
τ = 0 it is the told optimum; the row of ``lqg_ftc`` beside it places the reference detector's
own delay. Same cases, cars, seeds and cost as ``fault_tolerance_table.py`` (the fault from
t = 1 s; random faults left out, their onsets differ per car).

    .venv/bin/python scripts/results/detection_delay_bound.py [--cars 16] [--delays 0,0.05,0.1,0.2,0.5]

Prints a Markdown table of cost / passive (mean of the paired ratios over cars).
"""

from __future__ import annotations

import argparse

import numpy as np
from fault_tolerance_table import cases, run

import halfcar_gym as hg

ONSET_S = 1.0
PERIOD_S = 0.01


class ToldLate:
    """``lqg`` until ``delay_s`` after the onset, then ``lqr_fault_aware`` (both predict every
    step, so the switch hands over a warm controller)."""

    def __init__(self, env, delay_s: float):
        self.sensors = hg.ReferencePolicy(env, "lqg")
        self.told = hg.ReferencePolicy(env, "lqr_fault_aware")
        self.delay_s, self.step = delay_s, 0

    def predict(self, obs):
        a_sensors, _ = self.sensors.predict(obs)
        a_told, _ = self.told.predict(obs)
        late = self.step * PERIOD_S >= ONSET_S + self.delay_s - 1e-9
        self.step += 1
        return (a_told if late else a_sensors), None


def told_late(fault: object, cars: int, delay_s: float) -> np.ndarray:
    """Mean cost per step of ``lqg`` handing over to the told optimum ``delay_s`` after the onset."""
    return run(f"told {delay_s:g} s late", fault, cars, make_policy=lambda env: ToldLate(env, delay_s))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cars", type=int, default=16)
    ap.add_argument("--delays", default="0,0.05,0.1,0.2,0.5", help="comma-separated τ, s")
    args = ap.parse_args()
    delays = [float(d) for d in args.delays.split(",")]
    head = [f"told {d:g} s late" for d in delays] + ["lqg_ftc", "lqg"]
    print("| fault | " + " | ".join(head) + " |")
    print("|---|" + "---:|" * len(head))
    for label, fault in cases().items():
        if fault is None or label.startswith("random"):
            continue
        base = run("passive", fault, args.cars)
        cells = [told_late(fault, args.cars, d) / base for d in delays]
        cells += [run(n, fault, args.cars) / base for n in ("lqg_ftc", "lqg")]
        print(f"| {label} | " + " | ".join(f"{c.mean():.3f}" for c in cells) + " |", flush=True)


if __name__ == "__main__":
    main()
