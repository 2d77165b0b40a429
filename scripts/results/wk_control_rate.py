"""How far the ISO 2631 Wk RMS of body acceleration sampled once per control period (what the
benchmark's env runs compute, halfcar_gym.evaluate with WkFilterBank) is from simulate's value at
the 1 ms plant step, on the same car, road, seed and controller.

    PYTHONPATH=envs .venv/bin/python scripts/results/wk_control_rate.py [--seeds 5] [--duration 10]

Prints, per controller and control period, the mean and the largest relative error (env / simulate
- 1) over the seeds; the same for the unweighted body-acceleration RMS of the samples taken once
per control period (what sampling alone loses, without the filter); and for the env's own
unweighted RMS, which is at the plant rate (a check that the runs are the same).
"""

from __future__ import annotations

import argparse
from dataclasses import replace

import numpy as np

import halfcar_gym as hg
from halfcar_gym import evaluate as ev
from halfcar_gym._registration import BENCHMARK_ENV_ID, BENCHMARK_KWARGS
from halfcar_gym.policies import ReferencePolicy


def errors(controller: str, period: float, seeds: list[int], duration: float) -> dict[str, np.ndarray]:
    sc = replace(hg.scenarios.load("paper-healthy")[0], duration=duration)
    over = {"action_mode": "force", "reward_weights": BENCHMARK_KWARGS["reward_weights"]}

    def factory(env):
        return ReferencePolicy(env, controller)

    env_runs = ev.run_env(
        factory,
        [(sc, seeds)],
        control_period=period,
        env_overrides=over,
        env_id=BENCHMARK_ENV_ID,
        record=("body_acc",),
    )[0]
    wk, acc, sampled = [], [], []
    for seed, r in zip(seeds, env_runs, strict=True):
        sim = hg.simulate(
            controller,
            duration=duration,
            dt=sc.dt,
            road=sc.road,
            fault=sc.fault,
            seed=seed,
            control_period=period,
            record=False,
            controller_params=(
                {f"lqr_weight_{k}": v for k, v in BENCHMARK_KWARGS["reward_weights"].items()}
                if controller == "lqr"
                else None
            ),
        )
        wk.append(r["body_acc_wk"] / sim.extra["body_acc_wk"] - 1.0)
        acc.append(r["body_acc"] / sim.metrics["body_acc"] - 1.0)
        per_period = np.sqrt(np.mean(np.square(r["series"]["body_acc"])))
        sampled.append(per_period / sim.metrics["body_acc"] - 1.0)
    return {"wk": np.array(wk), "acc": np.array(acc), "sampled": np.array(sampled)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--duration", type=float, default=10.0)
    args = ap.parse_args()
    seeds = list(range(args.seeds))
    print(f"paper-healthy (class B, 60 km/h), {args.duration:g} s, seeds {seeds}; plant step 1 ms")
    print(
        "controller      period  Wk RMS rel. error: mean  max|.|   "
        "sampled body_acc RMS: mean   env body_acc RMS: max|.|"
    )
    for controller in ("passive", "lqr", "rbf_fosmc_ftc"):
        for period in (0.01, 0.002):
            e = errors(controller, period, seeds, args.duration)
            print(
                f"{controller:<15} {period * 1e3:4g} ms  {100 * e['wk'].mean():+8.2f} %  "
                f"{100 * np.abs(e['wk']).max():6.2f} %   {100 * e['sampled'].mean():+8.2f} %   "
                f"{100 * np.abs(e['acc']).max():.1e} %"
            )


if __name__ == "__main__":
    main()
