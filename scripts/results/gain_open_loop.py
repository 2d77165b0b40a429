"""The open-loop bound of each gain action set beside the RBF scheduler, the train-chosen constant
and force mode, on the same roads.

For each action set (``gains``, ``gains_damper``) and each road (``--seeds``, 5 s) of the paper's
healthy and faulty scenarios, :func:`halfcar_gym.gain_scheduling.open_loop.open_loop_bound` searches the
episode's block-constant action sequence by CMA-ES from the train-chosen constant: non-causal, the
road and the fault known in advance, so no scheduler of that action set can do better on that
road. Cells: mean over roads of cost / passive cost of the same road ± the 95 % t interval;
``Δ rbf``: the paired difference to ``rbf_gain`` on the same roads.

    .venv/bin/python scripts/results/gain_open_loop.py --json benchmark-results/gain_open_loop.json
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from halfcar_gym import _registration
from halfcar_gym import evaluate as ev
from halfcar_gym import scenarios as _scenarios
from halfcar_gym.benchmark.entries import GAIN_CONTROLLERS
from halfcar_gym.gain_scheduling import constants as gc
from halfcar_gym.gain_scheduling.open_loop import open_loop_bound
from halfcar_gym.policies import RbfGainScheduler, ReferencePolicy

SUITES = ("paper-healthy", "paper-fault")
REWARD = {"reward_weights": _registration.BENCHMARK_KWARGS["reward_weights"]}


def reference_costs(name: str, sc, seeds: list[int], mode: str, duration: float) -> np.ndarray:
    over = {**REWARD, "action_mode": mode}
    if name in GAIN_CONTROLLERS:
        over["gain_schedule"] = GAIN_CONTROLLERS[name]
    eid = _registration.BENCHMARK_GAIN_ENV_ID if mode == "gain" else _registration.BENCHMARK_ENV_ID
    if name == "rbf_gain":
        policy = lambda env: RbfGainScheduler(env)  # noqa: E731 - a factory env -> policy
    else:
        policy = lambda env: ReferencePolicy(env, name)  # noqa: E731
    runs = ev.run_env(
        policy,
        [(replace(sc, duration=duration), seeds)],
        control_period=0.01,
        env_overrides=over,
        env_id=eid,
    )[0]
    return np.array([r["cost"] for r in runs])


def cell(x: np.ndarray) -> str:
    mean, half, _ = ev.ci95(x)
    return f"{mean:.3f} ± {half:.3f}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--schedules", default="gains,gains_damper", help="comma-separated action sets")
    ap.add_argument("--seeds", default="3100,3101,3102,3103", help="comma-separated road seeds")
    ap.add_argument("--generations", type=int, default=300, help="CMA-ES generations per road")
    ap.add_argument("--popsize", type=int, default=24, help="CMA-ES candidates per generation")
    ap.add_argument("--block", type=float, default=0.1, help="s per block of constant action")
    ap.add_argument("--duration", type=float, default=5.0, help="s per episode")
    ap.add_argument("--json", type=Path, default=None, help="write the raw numbers here")
    ap.add_argument(
        "--references-only",
        action="store_true",
        help="only the reference rows on the same roads (no search: seconds, not the search's ~40 min)",
    )
    args = ap.parse_args()
    seeds = [int(s) for s in args.seeds.split(",")]
    scenarios = [_scenarios.load(s)[0] for s in SUITES]
    t0 = time.time()
    passive, refs = {}, {}
    for suite, sc in zip(SUITES, scenarios, strict=True):
        passive[suite] = reference_costs("passive", sc, seeds, "force", args.duration)
        refs[suite] = {
            "rbf_gain": reference_costs("rbf_gain", sc, seeds, "gain", args.duration),
            "fosmc_lqr_damper (gains_damper tracking lqr, causal, privileged)": reference_costs(
                "fosmc_lqr_damper", sc, seeds, "gain", args.duration
            ),
            "fosmc_lqr_fault_aware_damper (tracking lqr_fault_aware, also told the faults)": reference_costs(
                "fosmc_lqr_fault_aware_damper", sc, seeds, "gain", args.duration
            ),
            "lqr (force, the optimum)": reference_costs("lqr", sc, seeds, "force", args.duration),
        }
    rows: dict[str, dict[str, np.ndarray]] = {}
    raw: dict = {"seeds": seeds, "duration": args.duration, "block": args.block}
    for schedule in [] if args.references_only else args.schedules.split(","):
        choice = gc.train_chosen_constant(schedule)
        t = time.time()
        bound = open_loop_bound(
            scenarios,
            seeds,
            schedule,
            start=choice.action,
            block=args.block,
            duration=args.duration,
            generations=args.generations,
            popsize=args.popsize,
        )
        wall = time.time() - t
        n = len(seeds)
        rows[f"constant, train-chosen ({schedule})"] = {
            s: bound.start_cost[i * n : (i + 1) * n] / passive[s] for i, s in enumerate(SUITES)
        }
        rows[f"open-loop bound ({schedule})"] = {
            s: bound.cost[i * n : (i + 1) * n] / passive[s] for i, s in enumerate(SUITES)
        }
        seq = bound.sequences
        raw[schedule] = {
            "start": list(choice.action),
            "cost": bound.cost.tolist(),
            "start_cost": bound.start_cost.tolist(),
            "passive": bound.passive.tolist(),
            "history": bound.history,
            "evaluations": bound.evaluations,
            "wall_s": wall,
            "mean_action": seq.mean(axis=(0, 1)).tolist(),
            "share_at_bottom": (seq <= -0.99).mean(axis=(0, 1)).tolist(),
            "share_at_top": (seq >= 0.99).mean(axis=(0, 1)).tolist(),
        }
        print(
            f"{schedule}: start {choice.action}, {bound.evaluations} evaluations in {wall:.0f} s; "
            f"mean over roads best/passive by generation: {bound.history[0]:.3f} -> "
            f"{bound.history[len(bound.history) // 2]:.3f} -> {bound.history[-1]:.3f}; "
            f"share of blocks at -1: {np.round(raw[schedule]['share_at_bottom'], 2).tolist()}, "
            f"at +1: {np.round(raw[schedule]['share_at_top'], 2).tolist()}",
            flush=True,
        )
    for name in refs["paper-healthy"]:
        rows[name] = {s: refs[s][name] / passive[s] for s in SUITES}
    rbf = {s: refs[s]["rbf_gain"] / passive[s] for s in SUITES}
    print(f"\n{len(seeds)} roads ({seeds}), {args.duration} s, {time.time() - t0:.0f} s wall time\n")
    head = " | ".join(SUITES)
    print(f"| row | {head} | Δ rbf healthy | Δ rbf fault |\n|---|---|---|---|---|")
    for name, per in rows.items():
        d = [cell(per[s] - rbf[s]) if name != "rbf_gain" else "–" for s in SUITES]
        print(f"| {name} | {cell(per[SUITES[0]])} | {cell(per[SUITES[1]])} | {d[0]} | {d[1]} |")
    raw["rows"] = {k: {s: v.tolist() for s, v in per.items()} for k, per in rows.items()}
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(raw, indent=1))


if __name__ == "__main__":
    main()
