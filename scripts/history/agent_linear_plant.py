"""Is the learned agents' lead over ``lqr`` the plant's nonlinearity? Score a shipped agent, lqr,
rbf_fosmc_ftc and passive on the benchmark env with the nonlinear spring and damper terms
switched off (``ksn = csn = 0``: the plant lqr is designed for) and with them on.

    .venv/bin/python scripts/history/agent_linear_plant.py [--agent ppo-force-healthy] [--cars 16]

Class B at 60 km/h, seeds 2000.. (never used by training or the suites), 5 s, healthy; cost =
mean −reward per control period, as a ratio to passive on the same cars.
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import numpy as np

import halfcar_gym as hg
from halfcar_gym import agents
from halfcar_gym._registration import BENCHMARK_ENV_ID

LINEAR = {"ksn_front": 0.0, "ksn_rear": 0.0, "csn_front": 0.0, "csn_rear": 0.0}


def cost(policy, env_kwargs: dict, cars: int) -> float:
    env = gym.make_vec(BENCHMARK_ENV_ID, num_envs=cars, vectorization_mode="vector_entry_point", **env_kwargs)
    obs, _ = env.reset(seed=2000)
    p = policy(env) if callable(policy) else policy
    steps = env.unwrapped._engine.cfg["max_episode_steps"]
    total = np.zeros(cars)
    for _ in range(steps):
        actions, _ = p.predict(obs)
        obs, reward, *_ = env.step(actions)
        total += reward
    return float(np.mean(-total / steps))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--agent", default="ppo-force-healthy")
    ap.add_argument("--cars", type=int, default=16)
    args = ap.parse_args()
    agent = agents.load(args.agent)
    print(f"| plant | passive cost | lqr | rbf_fosmc_ftc | {args.agent} |\n|---|---|---|---|---|")
    for name, params in (("nonlinear (default)", None), ("linear (ksn = csn = 0)", LINEAR)):
        extra = {} if params is None else {"params": params}
        c0 = cost(lambda env: hg.ReferencePolicy(env, "passive"), extra, args.cars)
        ratios = [cost(lambda env, n=n: hg.ReferencePolicy(env, n), extra, args.cars) / c0
                  for n in ("lqr", "rbf_fosmc_ftc")]  # fmt: skip
        ratios.append(cost(agent, {**agent.env_kwargs, **extra}, args.cars) / c0)
        print(f"| {name} | {c0:.4f} | " + " | ".join(f"{r:.3f} ×" for r in ratios) + " |")


if __name__ == "__main__":
    main()
