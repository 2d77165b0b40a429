"""Spread over training seeds: every ``runs/<name>-s<seed>`` of the shipped agents' recipes on the
benchmark suites at the main period, beside passive, lqr and rbf_fosmc_ftc on the same runs.

    .venv/bin/python scripts/history/training_seeds.py [--runs runs] [--quick]

Prints, per recipe and suite, each seed's cost / passive and the mean ± 95 % CI over seeds
(Student t), and each seed's wall time; the runs come from ``bash agents/train_shipped.sh``.
"""

from __future__ import annotations

import argparse
import re
from collections import defaultdict
from pathlib import Path

from halfcar_gym import benchmark
from halfcar_gym._registration import BENCHMARK_KWARGS
from halfcar_gym.agents import load
from halfcar_gym.evaluate import ci95

REFERENCES = ["passive", "lqr", "rbf_fosmc_ftc"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=Path, default=Path("runs"))
    ap.add_argument("--quick", action="store_true", help="the benchmark's quick setting")
    args = ap.parse_args()
    dirs = sorted(p for p in args.runs.glob("*-s[0-9]*") if (p / "meta.json").is_file())
    recipes: dict[str, list[Path]] = defaultdict(list)
    for d in dirs:
        recipes[re.sub(r"-s\d+$", "", d.name)].append(d)
    multi = {k: v for k, v in recipes.items() if len(v) > 1}
    if not multi:
        raise SystemExit(f"no recipe with several seeds under {args.runs}")
    agents = [load(d) for v in multi.values() for d in v]
    period = BENCHMARK_KWARGS["control_period"]
    result = benchmark.run(periods=[period], policies=REFERENCES, agents=agents, quick=args.quick,
                           series=False, progress=False)  # fmt: skip
    for suite in benchmark.DEFAULT_SUITES:
        print(f"\n{suite}, {period * 1e3:g} ms ({'quick' if args.quick else 'full'} setting): cost / passive")
        for ref in REFERENCES[1:]:
            print(f"  {ref}: {result.value(ref, 'cost', period, suite, column='ratio_passive'):.3f}")
        for recipe, runs in multi.items():
            ratios = [result.value(d.name, "cost", period, suite, column="ratio_passive") for d in runs]
            mean, half, _ = ci95(ratios)
            walls = [load(d).meta["wall_time_s"] for d in runs]
            seeds = [d.name.rsplit("-s", 1)[1] for d in runs]
            each = ", ".join(f"s{s} {r:.3f}" for s, r in zip(seeds, ratios, strict=True))
            print(f"  {recipe}: {mean:.3f} ± {half:.3f} over {len(runs)} seeds ({each}); wall {walls} s")


if __name__ == "__main__":
    main()
