"""Size and time of environment snapshots: the core bytes of ``env.unwrapped.get_state()`` of the
benchmark envs at 1 and 256 cars, and the median wall time of ``get_state`` and ``set_state``.

Each env is reset and stepped 200 times with random actions (past the first control periods, so
that every memory holds data), then snapshotted ``--repeat`` times. Prints one line per env and
size: core bytes, whole-dict pickle bytes, and the medians (ms) of ``get_state``/``set_state`` of
the Rust core (``VecCore``, the bytes alone) and of the env (the dict with the Python side).

    .venv/bin/python scripts/reliability/snapshot_cost.py
    .venv/bin/python scripts/reliability/snapshot_cost.py --repeat 50 --cars 1 256
"""

from __future__ import annotations

import argparse
import pickle
import statistics
import sys
import time

import gymnasium as gym
import numpy as np

from halfcar_gym._registration import BENCHMARK_ENV_ID, BENCHMARK_GAIN_ENV_ID

ENV_IDS = (BENCHMARK_ENV_ID, BENCHMARK_GAIN_ENV_ID)


def median_ms(call, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        call()
        times.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(times)


def measure(env_id: str, n: int, repeat: int) -> str:
    env = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point")
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(200):
        env.step(rng.uniform(-1, 1, (n, 2)))
    state = env.unwrapped.get_state()
    core = env.unwrapped._engine.core
    core_get = median_ms(core.get_state, repeat)
    core_set = median_ms(lambda: core.set_state(state["core"]), repeat)
    env_get = median_ms(env.unwrapped.get_state, repeat)
    env_set = median_ms(lambda: env.unwrapped.set_state(state), repeat)
    env.close()
    return (
        f"{env_id} cars={n}: core {len(state['core'])} B (dict pickle {len(pickle.dumps(state))} B); "
        f"core get_state {core_get:.3f} ms, set_state {core_set:.3f} ms; env get_state {env_get:.3f} ms, "
        f"set_state {env_set:.3f} ms (medians of {repeat})"
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=30)
    ap.add_argument("--cars", type=int, nargs="+", default=[1, 256])
    args = ap.parse_args(argv)
    for env_id in ENV_IDS:
        for n in args.cars:
            print(measure(env_id, n, args.repeat))
    return 0


if __name__ == "__main__":
    sys.exit(main())
