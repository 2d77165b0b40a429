"""The lqr yardstick against passive in the env (force mode), per control period (docs/controller.md).

For each control period: a vector env of N cars (seeds 0..N-1), ISO 8608 class B at 60 km/h,
``terminate_on_travel=False``, one episode of ``duration`` s. Printed per controller: the mean
per-step cost (−reward, over all steps and cars), the six RMS indicators of ``info["episode_rms"]``
at the last step and the RMS delivered force (``info["force"]`` once per control period, both
actuators), mean over cars; and the ratio of lqr's cost to passive's.

Usage: .venv/bin/python scripts/history/lqr_yardstick.py [--cars 10] [--duration 10]
       [--periods 0.001,0.002,0.005,0.01] [--fault-period 0.002]
"""

import argparse

import numpy as np

import halfcar_gym as hg
from halfcar_gym.envs import HalfCarVectorEnv


def run(name: str, period: float, cars: int, duration: float, faults) -> dict:
    steps = round(duration / period)
    env = HalfCarVectorEnv(
        num_envs=cars,
        action_mode="force",
        road=hg.Road.iso8608("B", speed_mps=60 / 3.6),
        control_period=period,
        max_episode_steps=steps,
        terminate_on_travel=False,
        **({} if faults is None else {"faults": faults}),
    )
    policy = hg.ReferencePolicy(env, name)
    env.reset(seed=0)
    cost, force_sq = 0.0, 0.0
    for step in range(steps):
        actions, _ = policy.predict(None)
        _, reward, terminated, truncated, info = env.step(actions)
        assert not terminated.any(), f"{name}: terminated at step {step}"
        cost += float(-reward.mean())
        force_sq += float((np.asarray(info["force"]) ** 2).mean())
    assert truncated.all()
    rms = np.asarray(info["episode_rms"]).mean(axis=0)
    env.close()
    indicators = dict(zip(hg.INDICATORS, rms, strict=True))
    return {"cost": cost / steps, **indicators, "force_rms": np.sqrt(force_sq / steps)}


def table(title: str, rows: dict[str, dict]) -> None:
    keys = ["cost", *hg.INDICATORS, "force_rms"]
    print(f"\n{title}")
    print("| controller | " + " | ".join(keys) + " |")
    print("|---|" + "---|" * len(keys))
    for name, r in rows.items():
        print(f"| {name} | " + " | ".join(f"{r[k]:.4g}" for k in keys) + " |")


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--cars", type=int, default=10)
    parser.add_argument("--duration", type=float, default=10.0)
    parser.add_argument("--periods", default="0.001,0.002,0.005,0.01")
    parser.add_argument("--fault-period", type=float, default=0.002)
    args = parser.parse_args()
    cases = [(float(p), None, "healthy") for p in args.periods.split(",")]
    cases.append((args.fault_period, hg.FaultSampler(severity=1.0), "FaultSampler(severity=1.0)"))
    summary = []
    for period, faults, label in cases:
        rows = {name: run(name, period, args.cars, args.duration, faults) for name in ("passive", "lqr")}
        ratio = rows["lqr"]["cost"] / rows["passive"]["cost"]
        summary.append((period, label, rows["lqr"]["cost"], rows["passive"]["cost"], ratio))
        table(
            f"control period {period * 1e3:g} ms, {label}, class B 60 km/h, {args.cars} cars (seeds "
            f"0..{args.cars - 1}), {args.duration:g} s; lqr/passive cost = {ratio:.3f}",
            rows,
        )
    print("\n| period (ms) | faults | lqr cost | passive cost | lqr/passive |")
    print("|---|---|---|---|---|")
    for period, label, lqr, passive, ratio in summary:
        print(f"| {period * 1e3:g} | {label} | {lqr:.4g} | {passive:.4g} | {ratio:.3f} |")


if __name__ == "__main__":
    main()
