"""The reference controllers on ISO 8608 class B at 60 km/h, healthy and under δ = 0.5 (docs/results.md).

Mean ± 95 % confidence half-width over seeds of the six RMS indicators.
Usage: .venv/bin/python scripts/controller_figures.py [--seeds 10] [--duration 10] [--control-period 0.001]
       [--controller-params '{"damper_cancel": 1}']
"""

import argparse
import json

import numpy as np

import halfcar_gym as hg

CASES = [
    ("healthy", None, ["passive", "smc", "fosmc", "rbf_fosmc", "rbf_fosmc_ftc"]),
    ("δ = 0.5", "gain", ["smc", "fosmc", "rbf_fosmc", "rbf_fosmc_ftc"]),
]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--duration", type=float, default=10.0)
    parser.add_argument("--control-period", type=float, default=1e-3)
    parser.add_argument("--controller-params", type=json.loads, default=None,
                        help="JSON overrides for every named controller")  # fmt: skip
    args = parser.parse_args()
    print(f"class B, 60 km/h, {args.duration:g} s, control every {args.control_period * 1e3:g} ms, "
          f"{args.seeds} seeds: mean ± 95 % CI half-width")  # fmt: skip
    print(
        "| case | controller | "
        + " | ".join(hg.INDICATORS)
        + " | body_acc vs passive, paired | peak force (N) |"
    )
    print("|---|---|" + "---|" * (len(hg.INDICATORS) + 2))
    passive = [hg.simulate("passive", duration=args.duration, seed=s, record=False).metrics["body_acc"]
               for s in range(args.seeds)]  # fmt: skip
    for case, fault_kind, names in CASES:
        fault = hg.Fault.gain(0.5, 0.5) if fault_kind else None
        for name in names:
            runs = [hg.simulate(name, duration=args.duration, seed=s, fault=fault,
                                control_period=args.control_period, record=False,
                                controller_params=None if name == "passive" else args.controller_params)
                    for s in range(args.seeds)]  # fmt: skip
            cells = []
            for key in hg.INDICATORS:
                v = np.array([r.metrics[key] for r in runs])
                half = 1.96 * v.std(ddof=1) / np.sqrt(len(v)) if len(v) > 1 else 0.0
                cells.append(f"{v.mean():.4g} ± {half:.2g}")
            change = 100 * (np.array([r.metrics["body_acc"] for r in runs]) / passive - 1)
            half = 1.96 * change.std(ddof=1) / np.sqrt(len(change)) if len(change) > 1 else 0.0
            cells.append(f"{change.mean():+.1f} % ± {half:.1f}")
            peak = max(r.extra["peak_force_front"] for r in runs)
            print(f"| {case} | {name} | " + " | ".join(cells) + f" | {peak:.0f} |")


if __name__ == "__main__":
    main()
