"""Soak test of the native vector env: many env steps over many cars with random faults (every kind,
severity 1), domain randomisation (road class and speed, masses, inertia, stiffness, damping, force
limit) and random actions (some beyond the clip range), sampling the resident memory (RSS) and
the step rate as it goes, and checking every observation and reward for finiteness.

    .venv/bin/python scripts/reliability/soak.py                     # 10^7 env steps over 1024 cars
    .venv/bin/python scripts/reliability/soak.py --steps 1e6 --threads 1 --json soak.json

It also takes a snapshot (``get_state``) every ``--snapshot-every`` vector steps and restores it
into a copy every other time, so that the snapshot path is soaked too. Exits non-zero if an
observation or reward is not finite, or if the RSS grows by more than ``--max-growth-mib``
between the first sample after warm-up and the end.
"""

from __future__ import annotations

import argparse
import json
import os
import pickle
import sys
import time

import gymnasium as gym
import numpy as np

import halfcar_gym as hg


def rss_mib() -> float:
    """Resident set size of this process, MiB (Linux /proc; ru_maxrss elsewhere)."""
    try:
        with open("/proc/self/status", encoding="ascii") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=float, default=1e7, help="env steps in all (cars x vector steps)")
    ap.add_argument("--cars", type=int, default=1024)
    ap.add_argument("--threads", type=int, default=None, help="rayon threads (default: all cores)")
    ap.add_argument("--episode", type=int, default=500, help="max_episode_steps")
    ap.add_argument("--samples", type=int, default=20, help="RSS/rate samples over the run")
    ap.add_argument(
        "--snapshot-every", type=int, default=500, help="vector steps between snapshots (0: none)"
    )
    ap.add_argument("--max-growth-mib", type=float, default=50.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", default=None, help="write the samples and the summary here")
    args = ap.parse_args(argv)

    vector_steps = max(1, int(round(args.steps / args.cars)))
    env = gym.make_vec(
        "halfcar_gym/HalfCar-v0",
        num_envs=args.cars,
        vectorization_mode="vector_entry_point",
        num_threads=args.threads,
        max_episode_steps=args.episode,
        faults=hg.FaultSampler(severity=1.0),
        randomisation=hg.DomainRandomisation(
            road_classes=["A", "B", "C", "D", "E"],
            speed_mps=(5.0, 40.0),
            mass=0.2,
            inertia=0.2,
            stiffness=0.2,
            damping=0.3,
            force_limit_n=(1000.0, 4000.0),
        ),
        observe_fault=True,
        preview=4,
    )
    rng = np.random.default_rng(args.seed)
    obs, _ = env.reset(seed=args.seed)
    every = max(1, vector_steps // args.samples)
    samples: list[dict[str, float]] = []
    episodes = 0
    bad = 0
    snapshots = 0
    snapshot_bytes = 0
    t0 = time.perf_counter()
    last_t, last_k = t0, 0
    step_time = 0.0
    print(
        f"soak: {vector_steps} vector steps x {args.cars} cars = {vector_steps * args.cars:.3g} env steps, "
        f"{env.unwrapped.num_threads} threads, pid {os.getpid()}"
    )
    print(f"{'env steps':>12} {'RSS MiB':>9} {'env steps/s':>12} {'episodes':>9}")
    for k in range(1, vector_steps + 1):
        actions = rng.uniform(-1.2, 1.2, (args.cars, 2))
        s = time.perf_counter()
        obs, reward, term, trunc, _ = env.step(actions)
        step_time += time.perf_counter() - s
        episodes += int(np.count_nonzero(term | trunc))
        if not (np.isfinite(obs).all() and np.isfinite(reward).all()):
            bad += 1
        if args.snapshot_every and k % args.snapshot_every == 0:
            state = env.unwrapped.get_state()
            snapshot_bytes = len(state["core"])
            snapshots += 1
            if snapshots % 2 == 0:
                twin = pickle.loads(pickle.dumps(env))
                twin.unwrapped.set_state(state)
                del twin
            del state
        if k % every == 0 or k == vector_steps:
            now = time.perf_counter()
            rate = (k - last_k) * args.cars / (now - last_t)
            last_t, last_k = now, k
            row = {
                "env_steps": k * args.cars,
                "rss_mib": rss_mib(),
                "env_steps_per_s": rate,
                "episodes": episodes,
            }
            samples.append(row)
            print(f"{row['env_steps']:>12.4g} {row['rss_mib']:>9.1f} {rate:>12.4g} {episodes:>9}", flush=True)
    wall = time.perf_counter() - t0
    # Baseline after warm-up: the first sample once a snapshot and a pickled copy have been made
    # (the allocator keeps the memory of their buffers for reuse).
    warm = 2 * args.snapshot_every * args.cars if args.snapshot_every else 0
    base = next((r["rss_mib"] for r in samples[1:] if r["env_steps"] >= warm), samples[-1]["rss_mib"])
    growth = samples[-1]["rss_mib"] - base
    summary = {
        "env_steps": vector_steps * args.cars,
        "cars": args.cars,
        "threads": env.unwrapped.num_threads,
        "wall_s": wall,
        "env_steps_per_s": vector_steps * args.cars / wall,
        "env_steps_per_s_in_step": vector_steps * args.cars / step_time,
        "episodes": episodes,
        "snapshots": snapshots,
        "snapshot_mib": snapshot_bytes / 2**20,
        "rss_first_mib": samples[0]["rss_mib"],
        "rss_after_warmup_mib": base,
        "rss_last_mib": samples[-1]["rss_mib"],
        "rss_max_mib": max(r["rss_mib"] for r in samples),
        "rss_growth_mib": growth,
        "non_finite_steps": bad,
    }
    print(json.dumps(summary, indent=2))
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump({"args": vars(args), "summary": summary, "samples": samples}, f, indent=2)
    ok = bad == 0 and growth <= args.max_growth_mib
    print("soak: OK" if ok else "soak: FAILED")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
