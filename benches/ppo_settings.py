"""Time to a good agent under PPO settings: the linear actor on a preset's observation (``fast``:
32 road points, ``lqr``'s information; ``fast-sensors``: the sensors and 15 frames, ``lqg``'s),
healthy, action scale 0.25, trained with each setting's cars, rollout, batch, epochs and step
size, scored by the evaluation callback every 100 k steps on its 8 held-out cars (seeds 500000+,
5 s) against the optimum with the same information.

    .venv/bin/python benches/ppo_settings.py [--settings shipped,fast] [--preset fast] \
        [--timesteps 1200000] [--threads 1] [--backend sb3]

Prints, per setting, the learning loop's wall time, the env's share of it, the evaluation curve
as cost / the optimum on the same cars (measured here first), the first evaluation at or below
1.05 × and the wall time to it (the loop's time scaled by its share of the steps). Setting
``fast`` is the preset's own YAML. One run at a time: time it on a quiet machine and say which.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import gymnasium as gym
import numpy as np

import halfcar_gym as hg
from halfcar_gym import presets
from halfcar_gym._registration import BENCHMARK_ENV_ID
from halfcar_gym.training import BACKENDS, EVAL_SEED_BASE, load_hyperparams, train

LINEAR = "dict(log_std_init=-2, ortho_init=True, activation_fn=nn.Tanh, net_arch=dict(pi=[], vf=[64, 64]))"
#: The optimum with each preset's information.
OPTIMUM = {"fast": "lqr", "fast-sensors": "lqg"}
EVAL_CARS = 8
STEPS = 500
#: name -> PPO hyper-parameters (the rest from the shipped ppo.yml).
SETTINGS = {
    "shipped": dict(n_envs=32, n_steps=256, batch_size=2048, n_epochs=10, learning_rate="lin_3e-4"),
    "B": dict(n_envs=64, n_steps=128, batch_size=4096, n_epochs=10, learning_rate="lin_1e-3"),
    "C": dict(n_envs=128, n_steps=64, batch_size=8192, n_epochs=5, learning_rate="lin_1e-3"),
    "D": dict(n_envs=64, n_steps=128, batch_size=8192, n_epochs=5, learning_rate="lin_2e-3"),
    "E": dict(n_envs=128, n_steps=64, batch_size=4096, n_epochs=4, learning_rate="lin_2e-3"),
    "F": dict(n_envs=128, n_steps=64, batch_size=4096, n_epochs=10, learning_rate="lin_1e-3"),
    "G": dict(n_envs=64, n_steps=128, batch_size=2048, n_epochs=10, learning_rate="lin_1e-3"),
    "H": dict(n_envs=128, n_steps=32, batch_size=4096, n_epochs=10, learning_rate="lin_1e-3"),
}


def optimum_cost(name: str, env_kwargs: dict) -> float:
    """The controller ``name``'s mean cost per step on the evaluation callback's cars."""
    env = gym.make_vec(
        BENCHMARK_ENV_ID,
        num_envs=EVAL_CARS,
        vectorization_mode="vector_entry_point",
        max_episode_steps=STEPS,
        **env_kwargs,
    )
    obs, _ = env.reset(seed=EVAL_SEED_BASE)
    policy, cost = hg.ReferencePolicy(env, name), np.zeros(EVAL_CARS)
    for _ in range(STEPS):
        actions, _ = policy.predict(obs)
        obs, reward, *_ = env.step(actions)
        cost -= reward
    env.close()
    return float(cost.mean() / STEPS)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--settings", default=",".join(SETTINGS), help=f"comma-separated, of {list(SETTINGS)}")
    ap.add_argument("--timesteps", type=int, default=1_200_000)
    ap.add_argument("--threads", type=int, default=1, help="torch threads")
    ap.add_argument("--preset", default="fast", choices=list(OPTIMUM), help="the observation and optimum")
    ap.add_argument("--backend", default="sb3", choices=BACKENDS, help="the learner")
    args = ap.parse_args()
    preset = presets.train_kwargs(args.preset)
    fast = load_hyperparams("ppo", BENCHMARK_ENV_ID, preset["conf"])
    settings = {**SETTINGS, "fast": {k: fast[k] for k in SETTINGS["shipped"]}}
    names = args.settings.split(",")
    unknown = [n for n in names if n not in settings]
    if unknown:
        ap.error(f"--settings {unknown}: expected some of {list(settings)}")
    env_kwargs = {"observe": preset["observe"], **preset["env_kwargs"]}
    reference = OPTIMUM[args.preset]
    optimum = optimum_cost(reference, env_kwargs)
    print(f"{reference} on the evaluation cars: {optimum:.4f} per step ({args.preset}, {args.backend})")
    head = ["setting", "n_envs", "n_steps", "batch", "epochs", "step size", "wall (s)", "env share"]
    head += [f"cost / {reference} every 100 k steps", "first ≤ 1.05", "wall to it (s)"]
    print("| " + " | ".join(head) + " |")
    print("|---|---:|---:|---:|---:|---|---:|---:|---|---:|---:|")
    with tempfile.TemporaryDirectory() as tmp:
        for name in names:
            hp = {**settings[name], "policy_kwargs": LINEAR}
            out = Path(tmp) / name
            result = train(
                "ppo", "force", observe=preset["observe"], timesteps=args.timesteps, out=out,
                hyperparams=hp, env_kwargs=preset["env_kwargs"], eval_freq=100_000, eval_cars=EVAL_CARS,
                progress=False, threads=args.threads, backend=args.backend,
            )  # fmt: skip
            curve = np.load(out / "evaluations.npz")
            ratios = -curve["results"].mean(axis=1) / STEPS / optimum
            hits = [int(t) for t, r in zip(curve["timesteps"], ratios, strict=True) if r <= 1.05]
            wall, ran = result.meta["wall_time_s"], result.meta["timesteps"]
            first = f"{hits[0]:,}" if hits else "–"
            to_it = f"{wall * hits[0] / ran:.1f}" if hits else "–"
            s = settings[name]
            cells = [
                name,
                s["n_envs"],
                s["n_steps"],
                s["batch_size"],
                s["n_epochs"],
                s["learning_rate"],
                wall,
                f"{result.meta['env_time_share']:.2f}",
            ]
            cells += [" ".join(f"{r:.3f}" for r in ratios), first, to_it]
            print("| " + " | ".join(str(c) for c in cells) + " |", flush=True)


if __name__ == "__main__":
    main()
