"""Training wall time against torch's thread count, on a quiet machine and beside one busy core.

    .venv/bin/python benches/training_threads.py [--threads 1,2] [--reps 3] [--timesteps 300000]

Each run is ``halfcar-gym train`` of the linear-actor PPO setting (healthy, road history 32,
action scale 0.25) in a fresh process, timed by its own ``wall_time_s`` (the learning loop, not
the imports); "busy" runs it beside a process that spins on one core. Rounds alternate the
settings, so a slow spell of a shared host falls on all of them. Prints a Markdown table of the
median and the range per setting, and each busy median against the quiet one of the same
threads. ``--threads default`` runs without ``--threads`` (the learner's default).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

LINEAR = (
    "policy_kwargs:dict(log_std_init=-2, ortho_init=True, activation_fn=nn.Tanh, "
    "net_arch=dict(pi=[], vf=[64, 64]))"
)
SPIN = "while True: pass"


def one_run(threads: str, busy: bool, timesteps: int, out: Path) -> float:
    """The learning loop's wall time (s) of one training run."""
    cmd = [sys.executable, "-m", "halfcar_gym.cli", "train", "--algo", "ppo", "--road-history", "32"]
    cmd += ["--action-scale", "0.25", "--params", LINEAR, "--timesteps", str(timesteps), "--out", str(out)]
    cmd += ["--no-progress"] + ([] if threads == "default" else ["--threads", threads])
    env = {k: v for k, v in os.environ.items() if k != "OMP_NUM_THREADS"}
    spinner = subprocess.Popen([sys.executable, "-c", SPIN]) if busy else None
    try:
        subprocess.run(cmd, check=True, env=env, stdout=subprocess.DEVNULL)
    finally:
        if spinner is not None:
            spinner.kill()
            spinner.wait()
    return float(json.loads((out / "meta.json").read_text())["wall_time_s"])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--threads", default="1,2", help="comma-separated thread counts, or 'default'")
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--timesteps", type=int, default=300_000)
    args = ap.parse_args()
    settings = [(t, busy) for t in args.threads.split(",") for busy in (False, True)]
    times: dict[tuple[str, bool], list[float]] = {s: [] for s in settings}
    with tempfile.TemporaryDirectory() as tmp:
        for rep in range(args.reps):
            for threads, busy in settings:
                out = Path(tmp) / f"{threads}-{busy}-{rep}"
                times[(threads, busy)].append(one_run(threads, busy, args.timesteps, out))
    print(f"| torch threads | load | wall (s), median of {args.reps} | range (s) | busy / quiet |")
    print("|---|---|---:|---:|---:|")
    for threads, busy in settings:
        t = times[(threads, busy)]
        ratio = statistics.median(t) / statistics.median(times[(threads, False)])
        load = "one busy core" if busy else "quiet"
        cells = [threads, load, f"{statistics.median(t):.1f}", f"{min(t):.1f}-{max(t):.1f}", f"{ratio:.2f}"]
        print("| " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
