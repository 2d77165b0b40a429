"""The reference controllers on ISO 8608 class B at 60 km/h, healthy and under δ = 0.5 (docs/results.md).

A thin call to :func:`halfcar_gym.evaluate.evaluate`: per case, mean ± 95 % CI (Student t) over
seeds of the six RMS indicators, Wk-weighted body acceleration and peak force, and the paired
improvement against passive on the same roads (positive = smaller than passive).
Usage: .venv/bin/python scripts/controller/controller_figures.py [--seeds 10] [--duration 10]
       [--control-period 0.001] [--controller-params '{"damper_cancel": 1}']
"""

import argparse
import json

import halfcar_gym as hg
from halfcar_gym.evaluate import evaluate
from halfcar_gym.scenarios import Scenario

NAMES = ["passive", "smc", "fosmc", "rbf_fosmc", "rbf_fosmc_ftc"]
CASES = {"healthy": hg.Fault.none(), "δ = 0.5": hg.Fault.gain(0.5, 0.5)}
METRICS = [*hg.INDICATORS, "body_acc_wk", "peak_force"]


def main() -> None:
    fmt = argparse.RawDescriptionHelpFormatter
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=fmt)
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--duration", type=float, default=10.0)
    parser.add_argument("--control-period", type=float, default=1e-3)
    parser.add_argument("--controller-params", type=json.loads, default=None,
                        help="JSON overrides for every named controller")  # fmt: skip
    args = parser.parse_args()
    extra = args.controller_params or {}
    policies = {n: n if n == "passive" or not extra else {"controller": n, **extra} for n in NAMES}
    road = hg.Road.iso8608("B", 60 / 3.6)
    for case, fault in CASES.items():
        sc = Scenario(case, "controller-figures", 1, road, fault, duration=args.duration,
                      seeds=tuple(range(args.seeds)))  # fmt: skip
        table = evaluate(policies, [sc], baseline="passive", control_period=args.control_period)
        period = f"{args.control_period * 1e3:g} ms"
        print(f"\n{case}, class B, 60 km/h, {args.duration:g} s, control every {period}, {args.seeds} seeds: "
              "mean ± 95 % CI (paired improvement % vs passive ± CI)\n")  # fmt: skip
        print(table.to_markdown(metrics=METRICS))


if __name__ == "__main__":
    main()
