"""The horizon and integration step the nonlinear MPC needs (docs/performance.md, "Nonlinear MPC"):
cost / ``lqr`` on the same cars and the solve time per car and period, for each horizon × step
(× terminal cost on or off), on a rough road of the nonlinear car and on the linear car.

    python scripts/performance/mpc_horizon_study.py [--cars 4] [--duration 2]

Cars on seeds 880000 + i; the benchmark env (10 ms control, benchmark reward).
"""

from __future__ import annotations

import argparse
import platform

import gymnasium as gym
import numpy as np

import halfcar_gym
from halfcar_gym import evaluate as ev
from halfcar_gym.mpc import NonlinearMPC
from halfcar_gym.policies import ReferencePolicy

LINEAR = {"ksn_front": 0.0, "ksn_rear": 0.0, "csn_front": 0.0, "csn_rear": 0.0}
SEED0 = 880_000


def run(make, road: str, cars: int, duration: float, params=None):
    cls, kmh = road.split("-")
    env = gym.make_vec(
        "halfcar_gym/HalfCarBench-v0",
        num_envs=cars, vectorization_mode="vector_entry_point",
        road=halfcar_gym.Road.iso8608(cls, float(kmh) / 3.6), params=params,
    )  # fmt: skip
    env.reset(seed=[SEED0 + i for i in range(cars)])
    policy = make(env)
    cost = np.zeros(cars)
    for _ in range(round(duration / 0.01)):
        action, _ = policy.predict(None)
        _, r, *_ = env.step(action)
        cost -= r
    env.close()
    return cost, policy


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cars", type=int, default=4)
    ap.add_argument("--duration", type=float, default=2.0)
    ap.add_argument("--roads", default="E-100,D-100")
    args = ap.parse_args()
    print(
        f"CPU: {platform.processor() or platform.machine()}; {args.cars} cars × {args.duration:g} s "
        "per cell\n"
    )
    print(
        "| car | road | horizon (s) | step (ms) | terminal | cost / lqr | solve mean (ms) | p95 (ms) "
        "| failures |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    cells = [(r, None, h, s, True) for r in args.roads.split(",") for h in (0.01, 0.02, 0.05, 0.1, 0.2)
             for s in (0.001, 0.005)]  # fmt: skip
    cells += [(args.roads.split(",")[0], None, h, 0.001, False) for h in (0.05, 0.2)]
    cells += [("B-60", LINEAR, h, 0.001, True) for h in (0.01, 0.05)]
    base: dict[tuple[str, bool], np.ndarray] = {}
    for road, params, horizon, step, terminal in cells:
        if step > horizon:
            continue
        key = (road, params is not None)
        if key not in base:
            base[key], _ = run(lambda e: ReferencePolicy(e, "lqr"), road, args.cars, args.duration, params)
        cost, pol = run(
            lambda e, h=horizon, s=step, t=terminal: NonlinearMPC(e, horizon_s=h, step_s=s, terminal=t),
            road, args.cars, args.duration, params,
        )  # fmt: skip
        m, half, _ = ev.ci95(cost / base[key])
        st = pol.stats
        print(
            f"| {'linear' if params else 'nonlinear'} | {road} | {horizon:g} | {step * 1e3:g} | "
            f"{'lqr value' if terminal else 'none'} | {m:.4f} ± {half:.4f} | "
            f"{st['solve_time_mean_s'] * 1e3:.1f} | "
            f"{st['solve_time_p95_s'] * 1e3:.1f} | {st['failures']} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
