"""Measurements behind docs/scaling.md.

    .venv/bin/python scripts/scaling/ray_scaling.py benchmark [--quick]   # a two-node Ray on loopback
    .venv/bin/python scripts/scaling/ray_scaling.py rllib [--iterations 4] # RLlib vs SB3 sampling

``benchmark``: starts a Ray head of 1 CPU on 127.0.0.1 with ``ray start`` and times
``halfcar-gym benchmark --executor ray`` against it; adds a worker node of 1 CPU on 127.0.0.2
and times it again; times the local executor too; checks the three CSVs are identical; stops Ray.

``rllib``: env steps sampled per second by RLlib PPO (:func:`halfcar_gym.rllib.ppo_config`, 32
cars per EnvRunner, 8192-step batches) with 1 and 2 EnvRunners, against SB3 PPO with the
settings of ``halfcar_gym/hyperparams/ppo.yml`` (32 cars, 8192-step rollouts) on the same env, each
with its sampling time (rollout collection) and its whole-iteration time (sampling + update).
Every learner and sampler uses one torch thread.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

BIN = Path(sys.executable).parent


def _ray(*args: str) -> None:
    subprocess.run([str(BIN / "ray"), *args], check=True, capture_output=True, text=True, timeout=180)


def _bench(out: Path, quick: bool, executor: str, address: str | None) -> float:
    cmd = [str(BIN / "halfcar-gym"), "benchmark", "--out", str(out), "--no-figures", "--no-progress"]
    cmd += ["--quick"] if quick else []
    cmd += ["--executor", executor] + (["--ray-address", address] if address else [])
    t = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True, text=True, timeout=3600)
    return time.perf_counter() - t


def benchmark(args: argparse.Namespace) -> dict:
    os.environ["RAY_USAGE_STATS_ENABLED"] = "0"
    tmp = Path(args.tmp)
    address = "127.0.0.1:6391"
    res: dict = {"quick": args.quick}
    subprocess.run([str(BIN / "ray"), "stop", "--force"], capture_output=True, timeout=120)
    try:
        _ray("start", "--head", "--node-ip-address=127.0.0.1", "--port=6391", "--num-cpus=1",
             "--include-dashboard=false", "--disable-usage-stats")  # fmt: skip
        time.sleep(3)
        res["ray_1_worker_s"] = _bench(tmp / "ray1", args.quick, "ray", address)
        _ray("start", f"--address={address}", "--node-ip-address=127.0.0.2", "--num-cpus=1",
             "--disable-usage-stats")  # fmt: skip
        time.sleep(5)
        res["ray_2_workers_s"] = _bench(tmp / "ray2", args.quick, "ray", address)
    finally:
        subprocess.run([str(BIN / "ray"), "stop", "--force"], capture_output=True, timeout=120)
    res["local_s"] = _bench(tmp / "local", args.quick, "local", None)
    csvs = [(tmp / d / "benchmark.csv").read_text() for d in ("local", "ray1", "ray2")]
    res["identical"] = csvs[0] == csvs[1] == csvs[2]
    res["speedup_2_vs_1"] = res["ray_1_worker_s"] / res["ray_2_workers_s"]
    print(
        f"| executor | wall (s) |\n|---|---:|\n| local | {res['local_s']:.1f} |\n"
        f"| ray, 1 worker node | {res['ray_1_worker_s']:.1f} |\n"
        f"| ray, 2 worker nodes | {res['ray_2_workers_s']:.1f} |\n"
        f"speed-up 2 vs 1: {res['speedup_2_vs_1']:.2f}x; CSVs identical: {res['identical']}"
    )
    return res


def _rllib(runners: int, iterations: int, normalize_obs: bool = True) -> dict:
    import ray
    import torch

    from halfcar_gym import rllib

    torch.set_num_threads(1)  # the learner runs in this process; Ray's workers get 1 thread each
    ray.init(num_cpus=2, include_dashboard=False, logging_level="ERROR")
    try:
        config = rllib.ppo_config(
            num_env_runners=runners, num_envs_per_env_runner=32, normalize_obs=normalize_obs
        ).env_runners(rollout_fragment_length=8192 // (32 * max(runners, 1)))
        algo = config.build_algo()
        algo.train()  # warm-up: runner start, first reset, compilation of the learner's update
        steps = sample_s = total = 0.0
        for _ in range(iterations):
            t = time.perf_counter()
            r = algo.train()
            total += time.perf_counter() - t
            steps += r["env_runners"]["num_env_steps_sampled"]
            sample_s += r["timers"]["env_runner_sampling_timer"]
        algo.stop()
    finally:
        ray.shutdown()
    return {"steps": steps, "sampling_steps_per_s": steps / sample_s, "iteration_steps_per_s": steps / total}


def _sb3(iterations: int) -> dict:
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from halfcar_gym import training

    # One torch thread: with two on this 2-core machine under any other load, a PPO update took
    # 12.9 s instead of 0.45 s (threads spinning against each other).
    torch.set_num_threads(1)
    hp = training.load_hyperparams("ppo", training.env_id_for("force"))
    env = VecNormalize(VecMonitor(training.make_sb3_env(training.env_id_for("force"), 32, {}, 0)))
    model = PPO("MlpPolicy", env, seed=0, **training._algo_kwargs(hp))

    class Clock(BaseCallback):
        def __init__(self):
            super().__init__()
            self.sample_s, self._t = 0.0, 0.0

        def _on_rollout_start(self):
            self._t = time.perf_counter()

        def _on_rollout_end(self):
            self.sample_s += time.perf_counter() - self._t

        def _on_step(self):
            return True

    model.learn(8192)  # warm-up
    clock = Clock()
    t = time.perf_counter()
    model.learn(8192 * iterations, callback=clock, reset_num_timesteps=False)
    total = time.perf_counter() - t
    steps = 8192 * iterations
    return {
        "steps": steps,
        "sampling_steps_per_s": steps / clock.sample_s,
        "iteration_steps_per_s": steps / total,
    }


def rllib_cmd(args: argparse.Namespace) -> dict:
    res = {
        "sb3": _sb3(args.iterations),
        "rllib_1_runner": _rllib(1, args.iterations),
        "rllib_2_runners": _rllib(2, args.iterations),
        "rllib_1_runner_no_obs_filter": _rllib(1, args.iterations, normalize_obs=False),
        "rllib_0_runners_sampling_in_driver": _rllib(0, args.iterations),
    }
    print("| trainer | env steps/s sampling | env steps/s whole iteration |\n|---|---:|---:|")
    for k, v in res.items():
        print(f"| {k} | {v['sampling_steps_per_s']:,.0f} | {v['iteration_steps_per_s']:,.0f} |")
    return res


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="what", required=True)
    b = sub.add_parser("benchmark")
    b.add_argument("--quick", action="store_true")
    b.add_argument("--tmp", default="/tmp/halfcar-ray-scaling")
    r = sub.add_parser("rllib")
    r.add_argument("--iterations", type=int, default=4)
    ap.add_argument("--json", default=None, help="also write the figures here")
    args = ap.parse_args()
    res = benchmark(args) if args.what == "benchmark" else rllib_cmd(args)
    if args.json:
        Path(args.json).write_text(json.dumps(res, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
