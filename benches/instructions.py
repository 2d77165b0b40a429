"""Instructions per env-step, counted by valgrind's callgrind: a figure that repeats to about 1 %
on a machine whose timings swing by tens of percent (a shared host), for A/B runs of two builds.

Each variant runs twice under callgrind, ``--lo`` and ``--hi`` steps after the same start, and
the difference over ``(hi - lo) · N`` is what one env-step costs (start-up, imports and the
reset drop out). Variants: ``force``, ``gain`` (``make_vec(N).step`` under fixed actions) and
``ctrl:<name>`` (a reference controller in the loop; ``ctrl:rbf_gain`` is ``rbf_fosmc`` driving a
gain-mode env). With ``--by-file`` the count per plant step is split by the source file the
instructions come from (the Rust core needs line tables for that: build it with
``CARGO_PROFILE_RELEASE_DEBUG=line-tables-only``).

Run: ``.venv/bin/python benches/instructions.py [--sizes 1024] [--lo 5] [--hi 25]
[--only force,gain,ctrl:rbf_gain] [--by-file]``; to compare two builds, run it with each
(``PYTHONPATH`` pointing at the other checkout's ``envs``). ``PYTHONHASHSEED=0`` and
``OPENBLAS_NUM_THREADS=1`` are set for the runs: without them the counts move by a few percent
(dict order, and the spinning of BLAS's idle threads).
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

VARIANTS = ("force", "gain", "ctrl:fosmc", "ctrl:rbf_fosmc", "ctrl:rbf_gain")
PLANT_STEPS = 10  # per env-step at the default control period

# The loop that runs under callgrind: `variant n steps`.
LOOP = """
import sys
import gymnasium as gym
import numpy as np
import halfcar_gym as hg
variant, n, steps = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
name = variant.removeprefix("ctrl:")
mode = "gain" if variant in ("gain", "ctrl:rbf_gain") else "force"
env = gym.make_vec("halfcar_gym/HalfCar-v0", num_envs=n, vectorization_mode="vector_entry_point",
                   num_threads=1, action_mode=mode)
obs, _ = env.reset(seed=0)
if variant.startswith("ctrl:"):
    policy = hg.ReferencePolicy(env, "rbf_fosmc" if name == "rbf_gain" else name)
    for _ in range(steps):
        obs = env.step(policy.predict(obs)[0])[0]
else:
    dim = env.single_action_space.shape[0]
    a = np.random.default_rng(0).uniform(-0.3, 0.3, size=(n, dim)).astype(np.float32)
    for _ in range(steps):
        env.step(a)
"""


def callgrind(variant: str, n: int, steps: int, out: Path) -> int:
    """Total instructions of the loop run for `steps` steps; the profile written to `out`."""
    env = dict(os.environ, PYTHONHASHSEED="0", OPENBLAS_NUM_THREADS="1")
    cmd = ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}"]
    cmd += [sys.executable, "-c", LOOP, variant, str(n), str(steps)]
    run = subprocess.run(cmd, env=env, capture_output=True, text=True, check=True)
    found = re.search(r"Collected : (\d+)", run.stderr)
    if found is None:
        raise RuntimeError(f"callgrind printed no total:\n{run.stderr[-2000:]}")
    return int(found.group(1))


def by_file(profile: Path) -> dict[str, int]:
    """Self instructions of `profile` per source file (inlined code counts in its own file)."""
    text = subprocess.run(
        ["callgrind_annotate", "--auto=no", "--threshold=100", str(profile)],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    files: dict[str, int] = {}
    for line in text.splitlines():
        m = re.match(r"\s*([\d,]+) \([^)]*\)\s+(\S+?):\S", line)
        if m and "PROGRAM TOTALS" not in line:
            key = _source_name(m.group(2))
            files[key] = files.get(key, 0) + int(m.group(1).replace(",", ""))
    return files


def _source_name(path: str) -> str:
    """A short name of a source file: the project's own relative to the repository, a crate's
    as `crate-version/path`, the standard library's as `std: path`, anything else its name."""
    if "/registry/src/" in path:
        return "/".join(path.split("/registry/src/", 1)[1].split("/")[1:])
    if path.startswith("/rustc/"):
        return "std: " + path.split("/library/", 1)[-1].split("/src/", 1)[-1]
    if path.startswith("src/"):
        return path
    if "/src/" in path:
        return "src/" + path.split("/src/", 1)[1]
    return Path(path).name


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", type=int, nargs="+", default=[1024])
    ap.add_argument("--lo", type=int, default=5, help="steps of the shorter run")
    ap.add_argument("--hi", type=int, default=25, help="steps of the longer run")
    ap.add_argument("--only", default=",".join(VARIANTS[:3] + VARIANTS[4:]), help="comma-separated variants")
    ap.add_argument("--by-file", action="store_true", help="split the count per plant step by source file")
    args = ap.parse_args()
    if not args.hi > args.lo >= 0:
        ap.error(f"--hi must exceed --lo >= 0 (got lo={args.lo}, hi={args.hi})")
    variants = [v for v in args.only.split(",") if v]
    for v in variants:
        if v not in VARIANTS:
            ap.error(f"unknown variant {v!r}; choose from {', '.join(VARIANTS)}")
    print("| variant | N | instructions per env-step |\n|---|---:|---:|")
    splits = []
    with tempfile.TemporaryDirectory() as tmp:
        for n in args.sizes:
            for v in variants:
                lo, hi = Path(tmp, "lo.out"), Path(tmp, "hi.out")
                count = callgrind(v, n, args.hi, hi) - callgrind(v, n, args.lo, lo)
                env_steps = (args.hi - args.lo) * n
                print(f"| {v} | {n} | {count / env_steps:,.0f} |", flush=True)
                if args.by_file:
                    a, b = by_file(lo), by_file(hi)
                    plant_steps = env_steps * PLANT_STEPS
                    per = {k: (b.get(k, 0) - a.get(k, 0)) / plant_steps for k in a.keys() | b.keys()}
                    splits.append((v, n, per))
    for v, n, per in splits:
        print(f"\n{v}, N = {n}: instructions per plant step per car, by source file")
        print("| file | instructions | share |\n|---|---:|---:|")
        total = sum(per.values())
        for k, c in sorted(per.items(), key=lambda kv: -kv[1]):
            if c >= 0.005 * total:
                print(f"| {k} | {c:.1f} | {100 * c / total:.1f} % |")
        print(f"| all | {total:.1f} | 100 % |")


if __name__ == "__main__":
    main()
