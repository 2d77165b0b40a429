"""Train a stable-baselines3 agent on halfcar_gym/HalfCar-v0 and compare it with the passive car.

Examples (results go to --out, default runs/<algo>-<mode>):
    .venv/bin/python agents/train.py --algo ppo --mode force --timesteps 200000 --num-envs 16
    .venv/bin/python agents/train.py --algo sac --mode gain --timesteps 50000

Prints the six RMS indicators of the trained agent and of the passive car on the same seeds and
roads (one 10 s episode per evaluation car), and saves the model and VecNormalize statistics.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import gymnasium as gym
import numpy as np

import halfcar_gym as hg
from halfcar_gym.sb3 import to_sb3

ENV_ID = "halfcar_gym/HalfCar-v0"


def make_env(mode: str, num_envs: int, seed: int):
    vec = gym.make_vec(ENV_ID, num_envs=num_envs, vectorization_mode="vector_entry_point", action_mode=mode)
    env = to_sb3(vec)
    env.seed(seed)
    return env


def episode_rms(env, act, episodes_seed: int) -> dict[str, float]:
    """Mean over cars of the RMS of each indicator over one episode; `act(obs)` gives actions."""
    env.seed(episodes_seed)
    obs = env.reset()
    sums = np.zeros((env.num_envs, len(hg.INDICATORS)))
    steps = np.zeros(env.num_envs)
    done_once = np.zeros(env.num_envs, dtype=bool)
    while not done_once.all():
        obs, _, dones, infos = env.step(act(obs))
        for i, info in enumerate(infos):
            if done_once[i]:
                continue
            sums[i] += [info[k] ** 2 for k in hg.INDICATORS]
            steps[i] += 1
            done_once[i] |= bool(dones[i])
    rms = np.sqrt(sums / steps[:, None]).mean(axis=0)
    return dict(zip(hg.INDICATORS, rms.tolist(), strict=True))


def main() -> None:
    from stable_baselines3 import PPO, SAC
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    formatter = argparse.RawDescriptionHelpFormatter
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=formatter)
    parser.add_argument("--algo", choices=["ppo", "sac"], default="ppo")
    parser.add_argument("--mode", choices=["force", "gain"], default="force")
    parser.add_argument("--timesteps", type=int, default=100_000)
    parser.add_argument("--num-envs", type=int, default=16)
    parser.add_argument("--eval-cars", type=int, default=16)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args()
    out = args.out or Path("runs") / f"{args.algo}-{args.mode}"
    out.mkdir(parents=True, exist_ok=True)

    train = VecNormalize(VecMonitor(make_env(args.mode, args.num_envs, args.seed)))
    algo = {"ppo": PPO, "sac": SAC}[args.algo]
    model = algo("MlpPolicy", train, seed=args.seed, verbose=1)
    model.learn(total_timesteps=args.timesteps, progress_bar=False)
    model.save(out / "model")
    train.save(str(out / "vecnormalize.pkl"))

    evaluation = VecNormalize.load(str(out / "vecnormalize.pkl"), make_env(args.mode, args.eval_cars, 10_000))
    evaluation.training = False
    evaluation.norm_reward = False
    learned = episode_rms(evaluation, lambda obs: model.predict(obs, deterministic=True)[0], 10_000)
    zero = np.zeros((args.eval_cars, 2), dtype=np.float32)
    passive_env = make_env("force", args.eval_cars, 10_000)
    passive = episode_rms(passive_env, lambda obs: zero, 10_000)
    report = {"args": {k: str(v) for k, v in vars(args).items()}, "learned": learned, "passive": passive}
    (out / "evaluation.json").write_text(json.dumps(report, indent=2))
    print(f"{'indicator':<18}{'learned':>12}{'passive':>12}")
    for k in hg.INDICATORS:
        print(f"{k:<18}{learned[k]:>12.4g}{passive[k]:>12.4g}")


if __name__ == "__main__":
    main()
