"""Env-steps/s of ``make_vec("halfcar_gym/HalfCar-v0", num_envs=N).step`` (one env-step = one car
advanced by one control period of 10 plant RK4 steps), with one thread and with all threads.

Run: ``.venv/bin/python benches/throughput.py [--seconds 1.0] [--sizes 1 16 256 4096]``.
Prints a Markdown table (the one in docs/performance.md).
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import gymnasium as gym
import numpy as np

import halfcar_gym  # noqa: F401  (registers the env)


def measure(num_envs: int, threads: int, seconds: float, action_mode: str) -> float:
    env = gym.make_vec(
        "halfcar_gym/HalfCar-v0", num_envs=num_envs, num_threads=threads, action_mode=action_mode
    )
    env.reset(seed=0)
    actions = np.random.default_rng(0).uniform(-0.3, 0.3, size=(num_envs, 2)).astype(np.float32)
    for _ in range(3):  # warm-up
        env.step(actions)
    steps, start = 0, time.perf_counter()
    while True:
        for _ in range(10):
            env.step(actions)
        steps += 10
        elapsed = time.perf_counter() - start
        if elapsed >= seconds:
            break
    env.close()
    return steps * num_envs / elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--seconds", type=float, default=1.0, help="time per measurement, s")
    parser.add_argument("--sizes", type=int, nargs="+", default=[1, 16, 256, 4096])
    parser.add_argument("--action-mode", default="force", choices=["force", "gain"])
    args = parser.parse_args()
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    print(f"# {platform.processor() or platform.machine()}, {cores} cores, action_mode={args.action_mode}")
    print()
    print(f"| num_envs | 1 thread (env-steps/s) | {cores} threads (env-steps/s) | speed-up |")
    print("|---:|---:|---:|---:|")
    for n in args.sizes:
        one = measure(n, 1, args.seconds, args.action_mode)
        many = measure(n, cores, args.seconds, args.action_mode)
        print(f"| {n} | {one:,.0f} | {many:,.0f} | {many / one:.2f}× |")


if __name__ == "__main__":
    main()
