"""Fault tolerance from the sensors: cost / passive of the references under one faulty actuator
(each kind, front and rear), both stuck, random faults and healthy cars, on the same held-out
cars (benchmark env, force mode, 10 ms, 5 s runs, fault from t = 1 s, seeds 880000+).

    .venv/bin/python scripts/fault_tolerance_table.py [--cars 16]

Prints a Markdown table (mean of the paired ratios cost / passive) and, for ``lqg_ftc`` against
``lqr_fault_aware`` (told the faults) and ``rbf_fosmc_ftc``, the paired difference with its 95 % CI
(Student t over cars).
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import numpy as np

import halfcar_gym as hg
from halfcar_gym._registration import BENCHMARK_ENV_ID
from halfcar_gym.evaluate import ci95

SEED = 880_000
POLICIES = ("rbf_fosmc_ftc", "lqr", "lqr_fault_aware", "lqg", "lqg_ftc")


def cases() -> dict[str, object]:
    out: dict[str, object] = {"healthy": None}
    for axle, (f, r) in (("front", (True, False)), ("rear", (False, True))):

        def pick(v: float, f: bool = f) -> tuple[float, float]:
            return (v, 0.0) if f else (0.0, v)

        out[f"bias +500 N {axle}"] = hg.Fault.bias(*pick(500.0), onset=1.0)
        out[f"bias −250 N {axle}"] = hg.Fault.bias(*pick(-250.0), onset=1.0)
        out[f"stuck {axle}"] = hg.Fault.stuck(f, r, onset=1.0)
        out[f"dead {axle}"] = hg.Fault.dead(f, r, onset=1.0)
        out[f"gain 0.3 {axle}"] = hg.Fault.gain(*((0.3, 1.0) if f else (1.0, 0.3)), onset=1.0)
        out[f"drift 0.2/s {axle}"] = hg.Fault.drift(f, r, rate_per_s=0.2, floor=0.2, onset=1.0)
        out[f"intermittent {axle}"] = hg.Fault.intermittent(f, r, period=1.0, duty=0.5, onset=1.0)
    out["both stuck"] = hg.Fault.stuck(True, True, onset=1.0)
    out["random (severity 1)"] = hg.FaultSampler(severity=1.0)
    return out


def run(name: str, fault: object, cars: int) -> np.ndarray:
    kw = {} if fault is None else {"faults": fault}
    env = gym.make_vec(BENCHMARK_ENV_ID, num_envs=cars, vectorization_mode="vector_entry_point",
                       action_mode="force", max_episode_steps=500, **kw)  # fmt: skip
    obs, _ = env.reset(seed=SEED)
    policy = hg.ReferencePolicy(env, name)
    cost = np.zeros(cars)
    for _ in range(500):
        actions, _ = policy.predict(obs)
        obs, reward, *_ = env.step(actions)
        cost -= reward
    env.close()
    return cost / 500


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cars", type=int, default=16)
    args = ap.parse_args()
    print("| fault | " + " | ".join(POLICIES) + " | lqg_ftc − told (95 % CI) | lqg_ftc − rbf_fosmc_ftc |")
    print("|---|" + "---:|" * (len(POLICIES) + 2))
    for label, fault in cases().items():
        cars = 3 * args.cars if label.startswith("random") else args.cars
        base = run("passive", fault, cars)
        ratio = {n: run(n, fault, cars) / base for n in POLICIES}
        cells = [f"{ratio[n].mean():.3f}" for n in POLICIES]
        for other in ("lqr_fault_aware", "rbf_fosmc_ftc"):
            m, h, _ = ci95(ratio["lqg_ftc"] - ratio[other])
            cells.append(f"{m:+.3f} ± {h:.3f}")
        print(f"| {label} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
