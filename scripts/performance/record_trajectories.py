"""Record, or compare bit for bit, the trajectories of several vector-env configurations: a check
that a performance change leaves every number unchanged.

Each configuration is stepped 150 times with fixed random actions (or a reference controller's)
on a rough road, so that terminations, truncations and autoresets happen; observations, rewards,
the terminated/truncated flags and every info key are stored.

Run ``.venv/bin/python scripts/performance/record_trajectories.py --out /tmp/before.npz`` before a change and
``--out /tmp/after.npz --compare /tmp/before.npz`` after it: the second prints one line per
configuration and exits 1 unless every array is identical byte for byte.
"""

from __future__ import annotations

import argparse
import sys

import gymnasium as gym
import numpy as np

import halfcar_gym as hg

ENV_ID = "halfcar_gym/HalfCar-v0"
STEPS = 150
ROUGH = {"road": hg.Road.iso8608("E", 25.0)}
DR = hg.DomainRandomisation(
    road_classes=["B", "E"], speed_mps=(12.0, 25.0), mass=0.2, stiffness=0.1, damping=0.2
)

#: name -> (num_envs, num_threads, make_vec kwargs, reference controller or None).
CONFIGS: dict[str, tuple[int, int, dict, str | None]] = {
    "force_n37_2thr": (37, 2, dict(ROUGH, preview=2, observe_fault=True, observe_force=True), None),
    "force_n1": (1, 1, dict(ROUGH, observe="state"), None),
    "force_n4096_1thr": (4096, 1, dict(max_episode_steps=60), None),
    "gain_n37_2thr": (37, 2, dict(ROUGH, action_mode="gain", max_episode_steps=50), None),
    "faults_n37_2thr": (37, 2, dict(ROUGH, faults=hg.FaultSampler(severity=0.8), max_episode_steps=40), None),
    "random_n37_2thr": (37, 2, dict(randomisation=DR, max_episode_steps=30), None),
    "residual_lqr_n37": (37, 2, dict(ROUGH, residual_on="lqr", max_episode_steps=70), None),
    "ctrl_fosmc_n37": (37, 2, dict(ROUGH, max_episode_steps=45), "fosmc"),
    "ctrl_rbf_gain_n37": (37, 2, dict(ROUGH, action_mode="gain", max_episode_steps=45), "rbf_fosmc"),
    "ctrl_rbf_ftc_n37": (
        37,
        2,
        dict(ROUGH, faults=hg.FaultSampler(severity=0.8), max_episode_steps=45),
        "rbf_fosmc_ftc",
    ),
    "ctrl_lqr_n37": (37, 2, dict(ROUGH, max_episode_steps=45), "lqr"),
    "gain_n1024_1thr": (1024, 1, dict(ROUGH, action_mode="gain", max_episode_steps=120), None),
    "gain_random_n37": (37, 2, dict(randomisation=DR, action_mode="gain", max_episode_steps=35), None),
    "ctrl_fosmc_gain_n64": (64, 1, dict(ROUGH, action_mode="gain", max_episode_steps=110), "fosmc"),
    "ctrl_rbf_fosmc_n37": (37, 2, dict(ROUGH, max_episode_steps=140), "rbf_fosmc"),
    "ctrl_lqr_random_n37": (37, 2, dict(randomisation=DR, max_episode_steps=45), "lqr"),
    "ctrl_tracker_gd_n37": (37, 2, dict(ROUGH, action_mode="gain", gain_schedule="gains_damper",
                                        max_episode_steps=60), "fosmc_lqr_damper"),
    "ctrl_gains_damper_n37": (37, 2, dict(ROUGH, action_mode="gain", gain_schedule="gains_damper",
                                          max_episode_steps=60), "rbf_fosmc"),
    "residual_tracker_fa_n37": (37, 2, dict(ROUGH, action_mode="gain", gain_schedule="gains_damper",
                                            faults=hg.FaultSampler(severity=0.8), max_episode_steps=60,
                                            residual_on="fosmc_lqr_fault_aware_damper"), None),
}  # fmt: skip


def record(n: int, threads: int, kwargs: dict, controller: str | None) -> dict[str, np.ndarray]:
    env = gym.make_vec(ENV_ID, num_envs=n, num_threads=threads, **kwargs)
    policy = hg.ReferencePolicy(env, controller) if controller else None
    obs, info = env.reset(seed=11)
    rows: dict[str, list[np.ndarray]] = {"obs0": [obs]}
    actions = np.random.default_rng(3).uniform(-1.2, 1.2, size=(STEPS, *env.action_space.shape))
    for k in range(STEPS):
        a = policy.predict()[0] if policy else actions[k]
        obs, rew, term, trunc, info = env.step(a)
        for key, v in [("obs", obs), ("reward", rew), ("terminated", term), ("truncated", trunc)]:
            rows.setdefault(key, []).append(np.asarray(v))
        for key, v in info.items():
            rows.setdefault(f"info.{key}", []).append(np.asarray(v))
    env.close()
    return {key: np.stack(v) for key, v in rows.items()}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True, help="where to write the recording (.npz)")
    ap.add_argument("--compare", help="an earlier recording to compare with, byte for byte")
    args = ap.parse_args()
    arrays = {}
    for name, (n, threads, kwargs, controller) in CONFIGS.items():
        for key, v in record(n, threads, kwargs, controller).items():
            arrays[f"{name}/{key}"] = v
    np.savez(args.out, **arrays)
    if not args.compare:
        print(f"{len(arrays)} arrays written to {args.out}")
        return 0
    old = np.load(args.compare)
    bad = sorted(set(old.files) ^ set(arrays))
    for name in CONFIGS:
        keys = [k for k in arrays if k.startswith(f"{name}/")]
        diff = [k for k in keys if k in old.files and old[k].tobytes() != arrays[k].tobytes()]
        ends = int(arrays[f"{name}/terminated"].sum() + arrays[f"{name}/truncated"].sum())
        verdict = "identical" if not diff else f"DIFFER {diff}"
        print(f"{name}: {len(keys)} arrays, {ends} episode ends, {verdict}")
        bad += diff
    if bad:
        print(f"not identical: {bad}")
        return 1
    print(f"all {len(arrays)} arrays identical byte for byte to {args.compare}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
