"""What beating rbf_fosmc_ftc on stuck actuators costs everywhere else: the fault-aware optimum
designed for a heavier effort weight (``lqr_effort_scale`` k: the design's effort weight times k,
the env's reward unchanged), on the benchmark env's cars.

    .venv/bin/python scripts/results/stuck_tradeoff.py [--scales 1 100 300 1000 3000 10000] [--agents A,B]

A stuck actuator freezes the force it delivered at the onset, and the static deflection that
force leaves at its corner cannot be removed (docs/results.md, "Stuck actuators"); what a
controller can do beforehand is command less force. For the linear plant, LQR over its effort
weight traces the least state cost for each force variance, so this sweep is the frontier any
controller moves along. Suites (5 s episodes, seeds used by no training run):
healthy 32 cars (seeds 3000+); random faults ``FaultSampler(1.0)`` 192 cars (3500+);
per fault kind, both actuators failing with that kind as in the ``random-faults`` suite
(``FaultSampler(kinds=[kind], failure_probability=1)``), 64 cars each (4000+).
Prints cost / passive and paired ratios (mean ± 95 % CI).
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import gymnasium as gym
import numpy as np

import halfcar_gym as hg
from halfcar_gym import agents
from halfcar_gym._registration import BENCHMARK_ENV_ID
from halfcar_gym.evaluate import ci95

#: Every fault kind but "none".
KINDS = tuple(hg.FAULT_KIND_NAMES[1:])


def fmt(x: np.ndarray, percent: bool = False) -> str:
    m, h, _ = ci95(x)
    return f"{(m - 1) * 100:+.1f} % ± {h * 100:.1f}" if percent else f"{m:.3f} ± {h:.3f}"


def run(make: Callable, env_kwargs: dict, cars: int, faults, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Mean cost per step and force RMS (N, both actuators) per car over one episode."""
    env = gym.make_vec(BENCHMARK_ENV_ID, num_envs=cars, vectorization_mode="vector_entry_point",
                       faults=faults, **env_kwargs)  # fmt: skip
    obs, _ = env.reset(seed=seed)
    policy = make(env)
    steps = env.unwrapped._engine.cfg["max_episode_steps"]
    cost, force2 = np.zeros(cars), np.zeros(cars)
    for _ in range(steps):
        actions, _ = policy.predict(obs, deterministic=True)
        obs, reward, _, _, info = env.step(actions)
        cost -= reward
        force2 += (np.asarray(info["force"]) ** 2).mean(axis=1)
    env.close()
    return cost / steps, np.sqrt(force2 / steps)


def reference(name: str, params: dict | None = None) -> tuple[Callable, dict]:
    return (lambda env: hg.ReferencePolicy(env, name, params)), {"action_mode": "force"}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scales", type=float, nargs="+", default=[1, 100, 300, 1000, 3000, 10000])
    ap.add_argument("--agents", default="", help="comma-separated shipped agents (force mode) to add")
    args = ap.parse_args()
    t0 = time.perf_counter()
    rows: dict[str, tuple[Callable, dict]] = {"rbf_fosmc_ftc": reference("rbf_fosmc_ftc")}
    for k in args.scales:
        rows[f"lqr_fault_aware, k = {k:g}"] = reference("lqr_fault_aware", {"lqr_effort_scale": k})
    for name in filter(None, (a.strip() for a in args.agents.split(","))):
        a = agents.load(name)
        rows[name] = (lambda env, a=a: a), {k: v for k, v in a.env_kwargs.items() if k != "faults"}
    suites = {"healthy": (32, None, 3000), "random": (192, hg.FaultSampler(1.0), 3500)}
    for kind in KINDS:
        suites[kind] = (64, hg.FaultSampler(kinds=[kind], failure_probability=1.0), 4000)
    costs: dict[str, dict[str, np.ndarray]] = {}
    rms: dict[str, np.ndarray] = {}
    for suite, (cars, faults, seed) in suites.items():
        passive = run(*reference("passive"), cars, faults, seed)[0]
        for name, (make, kw) in rows.items():
            c, f = run(make, kw, cars, faults, seed)
            costs.setdefault(name, {})[suite] = c / passive
            if suite == "healthy":
                rms[name] = f
    base = costs[f"lqr_fault_aware, k = {args.scales[0]:g}"]
    head = "| policy | force RMS healthy (N) | healthy: cost / passive | random faults: cost / passive |"
    print(f"{head} random: vs k = {args.scales[0]:g} |")
    print("|---|---|---|---|---|")
    for name, c in costs.items():
        print(f"| {name} | {rms[name].mean():.0f} | {fmt(c['healthy'])} | {fmt(c['random'])} "
              f"| {fmt(c['random'] / base['random'], True)} |")  # fmt: skip
    print()
    print("| policy | " + " | ".join(f"{k}: vs rbf_fosmc_ftc" for k in KINDS) + " |")
    print("|---|" + "---|" * len(KINDS))
    ref = costs["rbf_fosmc_ftc"]
    for name, c in costs.items():
        if name != "rbf_fosmc_ftc":
            print(f"| {name} | " + " | ".join(fmt(c[k] / ref[k], True) for k in KINDS) + " |")
    print(f"\n({time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
