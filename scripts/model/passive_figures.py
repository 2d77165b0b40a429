"""Passive RMS figures on ISO 8608 class B at 60 km/h, with the ISO-exact one-sided road and the
two-sided gain (docs/model.md): a thin call to :func:`halfcar_gym.evaluate.evaluate`, mean ± 95 %
CI (Student t) over seeds.

Usage: .venv/bin/python scripts/model/passive_figures.py [--seeds 10] [--duration 20]
"""

import argparse

import halfcar_gym as hg
from halfcar_gym.evaluate import evaluate
from halfcar_gym.scenarios import Scenario

METRICS = [*hg.INDICATORS, "body_acc_wk"]


def main() -> None:
    fmt = argparse.RawDescriptionHelpFormatter
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=fmt)
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--duration", type=float, default=20.0)
    args = parser.parse_args()
    roads = {
        "ISO one-sided (default)": hg.Road.iso8608("B", 60 / 3.6),
        "two-sided gain": hg.Road.iso8608("B", 60 / 3.6, two_sided=True),
    }
    print(
        f"passive, class B, 60 km/h, {args.duration:g} s, RK4 dt = 1 ms, {args.seeds} seeds: mean ± 95 % CI"
    )
    scenarios = [
        Scenario(name, "passive-figures", 1, road, hg.Fault.none(), duration=args.duration,
                 seeds=tuple(range(args.seeds)))
        for name, road in roads.items()
    ]  # fmt: skip
    table = evaluate({"passive": "passive"}, scenarios)
    print(f"| indicator | {' | '.join(roads)} |")
    print("|---|" + "---|" * len(roads))
    for m in METRICS:
        cells = [f"{table.value('passive', m, n):.4g} ± {table.value('passive', m, n, 'ci_half'):.2g}"
                 for n in roads]  # fmt: skip
        print(f"| {m} | {' | '.join(cells)} |")


if __name__ == "__main__":
    main()
