"""Passive RMS figures on ISO 8608 class B at 60 km/h, mean ± std over seeds (docs/model.md).

Usage: .venv/bin/python scripts/passive_figures.py [--seeds 10] [--duration 20]
"""

import argparse

import numpy as np

import halfcar_gym as hg


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--duration", type=float, default=20.0)
    args = parser.parse_args()
    roads = {
        "ISO one-sided (default)": hg.Road.iso8608("B", 60 / 3.6),
        "two-sided gain": hg.Road.iso8608("B", 60 / 3.6, two_sided=True),
    }
    print(f"passive, class B, 60 km/h, {args.duration:g} s, RK4 dt = 1 ms, {args.seeds} seeds: mean ± std")
    print(f"| indicator | {' | '.join(roads)} |")
    print("|---|" + "---|" * len(roads))
    figures = {
        name: [hg.simulate("passive", duration=args.duration, road=road, seed=s, record=False)
               for s in range(args.seeds)]
        for name, road in roads.items()
    }  # fmt: skip
    for key in [*hg.INDICATORS, "body_acc_wk"]:
        cells = []
        for runs in figures.values():
            values = [r.metrics[key] if key in r.metrics else r.extra[key] for r in runs]
            cells.append(f"{np.mean(values):.4g} ± {np.std(values):.2g}")
        print(f"| {key} | {' | '.join(cells)} |")


if __name__ == "__main__":
    main()
