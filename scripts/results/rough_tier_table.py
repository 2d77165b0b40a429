"""The rough-road tier's per-road table (docs/results.md, "The rough-road tier"): healthy cost /
passive of the references, the nonlinear MPC and agents on held-out cars, per road, with paired
95 % CIs, and each policy's paired change against ``lqr`` (and ``nmpc``) on every road.

    python scripts/results/rough_tier_table.py --agents runs/ppo-force-residual-lqr-rough-s0 [--cars 16]

Every policy drives the same cars (seeds 880000 + i, never used in training) for ``--duration``
s on each road of ``--roads`` (``<class>-<km/h>``); the benchmark env (10 ms control, benchmark
reward), no termination at the bump stop. Writes ``--out`` (JSON of every car's cost; an existing
one on the same cars is added to, so agents can be run after the references) and prints Markdown.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from halfcar_gym import Fault, Road
from halfcar_gym import evaluate as ev
from halfcar_gym.benchmark.entries import agent_entries, baseline_entries
from halfcar_gym.scenarios import Scenario

ROADS = ("B-60", "C-100", "D-100", "E-60", "E-100", "C-40", "D-70", "E-120")
POLICIES = ("passive", "lqr", "lqg", "rbf_fosmc_ftc", "nmpc")
SEED0 = 880_000


def scenario(road: str, duration: float) -> Scenario:
    cls, kmh = road.split("-")
    return Scenario(
        name=road, suite="rough-tier-table", version=1, road=Road.iso8608(cls, float(kmh) / 3.6),
        fault=Fault.none(), duration=duration,
    )  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--roads", default=",".join(ROADS))
    ap.add_argument("--policies", default=",".join(POLICIES))
    ap.add_argument("--agents", default="")
    ap.add_argument("--cars", type=int, default=16)
    ap.add_argument("--duration", type=float, default=5.0)
    ap.add_argument("--out", default="rough_tier_table.json")
    args = ap.parse_args()
    roads = [r for r in args.roads.split(",") if r]
    entries = baseline_entries([p for p in args.policies.split(",") if p])
    entries += agent_entries(args.agents or None)[0]
    seeds = [SEED0 + i for i in range(args.cars)]
    costs: dict[str, dict[str, list[float]]] = {}
    walls: dict[str, float] = {}
    out = Path(args.out)
    if out.exists():  # add to an earlier run on the same cars (its policies are not rerun)
        old = json.loads(out.read_text())
        if old["seeds"] != seeds or old["duration"] != args.duration:
            raise SystemExit(f"{out}: an earlier run on other cars or another duration; pick another --out")
        costs, walls = old["costs"], old["wall_s"]
    for e in entries:
        if e.label in costs and all(r in costs[e.label] for r in roads):
            continue
        start = time.perf_counter()
        jobs = [(scenario(r, args.duration), seeds) for r in roads]
        res = ev.run_env(e.spec, jobs, duration=args.duration, env_overrides=e.env_overrides, env_id=e.env_id)
        costs[e.label] = {r: [float(m["cost"]) for m in ms] for r, ms in zip(roads, res, strict=True)}
        walls[e.label] = time.perf_counter() - start
        print(f"{e.label}: {walls[e.label]:.0f} s", flush=True)
    roads = [r for r in roads if all(r in c for c in costs.values())]
    out.write_text(json.dumps({"seeds": seeds, "duration": args.duration, "costs": costs,
                                          "wall_s": walls}, indent=1))  # fmt: skip

    def ratio(label: str, base: str, road: str) -> str:
        x, b = np.array(costs[label][road]), np.array(costs[base][road])
        m, h, _ = ev.ci95(x / b)
        return f"{m:.3f} ± {h:.3f}"

    def change(label: str, base: str, road: str) -> str:
        x, b, p = (np.array(costs[k][road]) for k in (label, base, "passive"))
        m, h, _ = ev.ci95((x - b) / p)
        return f"{m:+.3f} ± {h:.3f}"

    print(
        f"\ncost / passive, healthy, {args.cars} held-out cars × {args.duration:g} s "
        "(mean ± 95 % CI, paired)\n"
    )
    print("| policy | " + " | ".join(roads) + " |\n|---|" + "---|" * len(roads))
    for label in costs:
        print(f"| {label} | " + " | ".join(ratio(label, "passive", r) for r in roads) + " |")
    for base in ("lqr", "nmpc"):
        if base not in costs:
            continue
        print(f"\nchange against {base}, × passive (mean ± 95 % CI, paired; negative = cheaper)\n")
        print("| policy | " + " | ".join(roads) + " |\n|---|" + "---|" * len(roads))
        for label in costs:
            if label not in (base, "passive"):
                print(f"| {label} | " + " | ".join(change(label, base, r) for r in roads) + " |")


if __name__ == "__main__":
    main()
