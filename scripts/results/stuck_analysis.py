"""Why stuck actuators cost what they cost: per car, the force a stuck actuator froze at and the
episode's cost, for the optimum, the fault-aware optimum, lqg, rbf_fosmc_ftc, passive and the
force-mode shipped agents, on the same cars (benchmark env, ``FaultSampler(kinds=["stuck"])``,
48 cars, seeds 3600+, 5 s).

    .venv/bin/python scripts/results/stuck_analysis.py [--cars 48] [--no-agents]

Prints cost / passive (paired, mean ± 95 % CI), the mean |frozen force| (N) and the slope of the
cost against it (least squares over cars).
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import numpy as np

import halfcar_gym as hg
from halfcar_gym import agents
from halfcar_gym._registration import BENCHMARK_ENV_ID
from halfcar_gym.evaluate import ci95


def run(make, kwargs: dict, cars: int) -> tuple[np.ndarray, np.ndarray]:
    env = gym.make_vec(BENCHMARK_ENV_ID, num_envs=cars, vectorization_mode="vector_entry_point",
                       faults=hg.FaultSampler(kinds=["stuck"]), **kwargs)  # fmt: skip
    obs, info = env.reset(seed=3600)
    policy = make(env)
    cost, frozen = np.zeros(cars), np.zeros(cars)
    for _ in range(env.unwrapped._engine.cfg["max_episode_steps"]):
        actions, _ = policy.predict(obs)
        obs, reward, _, _, info = env.step(actions)
        cost -= reward
        active = info["fault_active"].astype(bool)
        frozen = np.where(
            active.any(axis=1), np.abs(np.where(active, info["force"], 0.0)).sum(axis=1), frozen
        )
    return cost / env.unwrapped._engine.cfg["max_episode_steps"], frozen


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cars", type=int, default=48)
    ap.add_argument("--no-agents", action="store_true")
    args = ap.parse_args()
    policies = {n: ((lambda env, n=n: hg.ReferencePolicy(env, n)), {"action_mode": "force"})
                for n in ("passive", "lqr", "lqr_fault_aware", "lqg", "rbf_fosmc_ftc")}  # fmt: skip
    if not args.no_agents:
        for name in agents.list():
            a = agents.load(name)
            if a.env_kwargs.get("action_mode") == "force":
                kw = {k: v for k, v in a.env_kwargs.items() if k != "faults"}
                policies[name] = ((lambda env, a=a: a), kw)
    base, _ = run(*policies["passive"], args.cars)
    print("| policy | cost / passive (stuck) | mean frozen force (N) | cost per 100 N frozen |")
    print("|---|---|---|---|")
    for name, (make, kw) in policies.items():
        cost, frozen = run(make, kw, args.cars)
        r = cost / base
        mean, half, _ = ci95(r)
        slope = np.polyfit(frozen, cost, 1)[0] * 100 if frozen.std() > 0 else float("nan")
        print(f"| {name} | {mean:.3f} ± {half:.3f} | {frozen.mean():.0f} | {slope:+.3f} |")


if __name__ == "__main__":
    main()
