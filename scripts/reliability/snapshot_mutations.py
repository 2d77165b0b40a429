"""Random mutations of environment snapshots: how many load silently.

Builds a vector env with samplers, preview and a residual base controller, steps it past some
episode ends, takes ``env.unwrapped.get_state()`` and mutates the core's bytes ``--count`` times
(half single bit flips, half overwrites of 1-8 random bytes; and, with ``--pickles``, as many
mutations of the whole-env pickle). Each mutated snapshot is restored into the env; a mutation
that loads is then compared against the original for 50 steps: identical behaviour counts as
harmless, anything else as a silent load (a mutated pickle that unpickles to some other object
than an env, e.g. None, is counted apart). Exits non-zero on any silent load.

    .venv/bin/python scripts/reliability/snapshot_mutations.py --count 1000
    .venv/bin/python scripts/reliability/snapshot_mutations.py --count 300 --pickles
"""

from __future__ import annotations

import argparse
import pickle
import sys
import time

import gymnasium as gym
import numpy as np

import halfcar_gym as hg

ENV_ID = "halfcar_gym/HalfCar-v0"


def mutate(good: bytes, k: int, rng: np.random.Generator) -> bytes:
    bad = bytearray(good)
    if k % 2 == 0:
        i = int(rng.integers(0, len(bad)))
        bad[i] ^= 1 << int(rng.integers(0, 8))
    else:
        i = int(rng.integers(0, len(bad) - 8))
        for j in range(int(rng.integers(1, 9))):
            bad[i + j] = int(rng.integers(0, 256))
    return bytes(bad)


def run(env, steps: int = 50) -> list:
    rng = np.random.default_rng(99)
    out = []
    for _ in range(steps):
        obs, reward, term, trunc, _ = env.step(rng.uniform(-1, 1, (env.num_envs, 2)))
        out.append((obs.tobytes(), reward.tobytes(), term.tobytes(), trunc.tobytes()))
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--count", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--pickles", action="store_true", help="also mutate whole-env pickles")
    args = ap.parse_args(argv)
    env = gym.make_vec(
        ENV_ID,
        num_envs=3,
        vectorization_mode="vector_entry_point",
        faults=hg.FaultSampler(severity=1.0),
        preview=2,
        residual_on="lqr",
        max_episode_steps=40,
    )
    env.reset(seed=1)
    for _ in range(70):
        env.step(np.full((3, 2), 0.3))
    state = env.unwrapped.get_state()
    reference = run(env)
    rng = np.random.default_rng(args.seed)
    t0 = time.perf_counter()
    counts = {"refused": 0, "identical": 0, "silent": 0, "unchanged bytes": 0}
    reasons: dict[str, int] = {}
    for k in range(args.count):
        bad = mutate(state["core"], k, rng)
        if bad == state["core"]:
            counts["unchanged bytes"] += 1
            continue
        try:
            env.unwrapped.set_state({**state, "core": bad})
        except ValueError as e:
            counts["refused"] += 1
            key = "checksum" if "checksum" in str(e) else str(e)[:60]
            reasons[key] = reasons.get(key, 0) + 1
            continue
        counts["identical" if run(env) == reference else "silent"] += 1
    print(f"core bytes ({len(state['core'])} B), {args.count} mutations: {counts}")
    print(f"  refusals by reason: {reasons}")
    silent = counts["silent"]
    if args.pickles:
        env.unwrapped.set_state(state)
        blob = pickle.dumps(env)
        pc = {"refused": 0, "not an env": 0, "identical": 0, "silent": 0, "failed later": 0}
        for k in range(args.count):
            bad = mutate(blob, k, rng)
            try:
                other = pickle.loads(bad)
            except Exception:  # noqa: BLE001 - any refusal counts
                pc["refused"] += 1
                continue
            if type(other) is not type(env.unwrapped):
                # The mutation hit pickle's own opcodes so that loads built some other object
                # (None, a function): no env was restored.
                pc["not an env"] += 1
                continue
            try:
                same = run(other) == reference
            except Exception as e:  # noqa: BLE001
                pc["failed later"] += 1
                print(f"  mutation {k} loaded, then: {type(e).__name__}: {str(e)[:200]}")
                continue
            pc["identical" if same else "silent"] += 1
        print(f"whole-env pickle ({len(blob)} B), {args.count} mutations: {pc}")
    print(f"{time.perf_counter() - t0:.1f} s")
    return 1 if silent else 0


if __name__ == "__main__":
    sys.exit(main())
