"""An agent that imitates the nonlinear MPC: behaviour cloning of ``nmpc``'s residual onto ``lqr``
in a training run's env, saved as a run folder that :func:`halfcar_gym.agents.load`, the
benchmark and ``agents/ship.py`` take like any other.

    # 1. record the MPC on the run's training roads (several processes: --part i of --parts n)
    python agents/imitate_mpc.py collect --template runs/ppo-force-residual-lqr-rough-s0 \\
        --cars 8 --steps 6000 --part 0 --out /tmp/bc/part0.npz
    # 2. fit the template's actor to it and write the agent
    python agents/imitate_mpc.py fit --template runs/ppo-force-residual-lqr-rough-s0 \\
        --data /tmp/bc/part0.npz,/tmp/bc/part1.npz --seed 0 --out runs/bc-nmpc-residual-lqr-rough-s0

``collect`` drives the template's env (its ``env_kwargs``: roads, observation, ``residual_on``)
with :class:`halfcar_gym.mpc.NonlinearMPC`, whose action there is the residual that applies its
command, on training seeds (never the evaluation's 880000+), and records observations and
actions. ``fit`` normalises the observations by the data's own statistics (kept as the agent's
VecNormalize), fits the template's PPO actor mean to the actions by least squares (Adam), and
writes ``model.zip``, ``vecnormalize.pkl`` and ``meta.json`` (the template's env, the data and the
fit recorded).
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import sys
import time
from pathlib import Path

import numpy as np

from halfcar_gym.training import cpu_model

#: Car seeds of the recordings: part p, car i, seed COLLECT_SEED0 + 1000 p + i.
COLLECT_SEED0 = 5_000_000


def _meta(template: Path, residual_scale: float | None) -> dict:
    """The template's meta.json, its env's ``residual_scale`` replaced if given."""
    meta = json.loads((template / "meta.json").read_text())
    if residual_scale is not None:
        meta["env_kwargs"]["residual_scale"] = float(residual_scale)
    return meta


def _env(template: Path, cars: int, residual_scale: float | None):
    import gymnasium as gym

    from halfcar_gym.training import env_kwargs_from_json

    meta = _meta(template, residual_scale)
    kw = env_kwargs_from_json(meta["env_kwargs"])
    env = gym.make_vec(meta["env_id"], num_envs=cars, vectorization_mode="vector_entry_point", **kw)
    return env, meta


def collect(args: argparse.Namespace) -> None:
    from halfcar_gym.mpc import NonlinearMPC

    env, _ = _env(Path(args.template), args.cars, args.residual_scale)
    obs, _ = env.reset(seed=[COLLECT_SEED0 + 1000 * args.part + i for i in range(args.cars)])
    mpc = NonlinearMPC(env, horizon_s=args.horizon)
    xs, ys = [], []
    start = time.perf_counter()
    for _ in range(args.steps):
        action, _ = mpc.predict(obs)
        xs.append(obs.copy())
        ys.append(action.copy())
        obs, *_ = env.step(action)
    wall = time.perf_counter() - start
    np.savez_compressed(args.out, obs=np.concatenate(xs), actions=np.concatenate(ys), wall_s=wall,
                        stats=json.dumps(mpc.stats), horizon_s=args.horizon,
                        residual_scale=mpc.residual_scale)  # fmt: skip
    print(f"{args.out}: {args.steps * args.cars} samples in {wall:.0f} s; {mpc.stats}")


def fit(args: argparse.Namespace) -> None:
    import torch
    from stable_baselines3 import PPO

    template = Path(args.template)
    parts = [np.load(p) for p in args.data.split(",")]
    x = np.concatenate([p["obs"] for p in parts]).astype(np.float64)
    y = np.concatenate([p["actions"] for p in parts]).astype(np.float32)
    # The parts run side by side, one per core (the documented command): the wall time is the
    # slowest part's; the core time their sum.
    part_walls = [float(p["wall_s"]) for p in parts]
    collect_wall = max(part_walls)
    torch.manual_seed(args.seed)
    rng = np.random.default_rng(args.seed)
    model = PPO.load(template / "model.zip", device="cpu")
    from stable_baselines3.common.vec_env import VecNormalize

    from halfcar_gym.training import env_kwargs_from_json, make_sb3_env

    own = float(_meta(template, None)["env_kwargs"].get("residual_scale", 0.25))
    scales = {float(p["residual_scale"]) if "residual_scale" in p.files else own for p in parts}
    if len(scales) != 1:
        raise SystemExit(f"--data: recorded with different residual scales {sorted(scales)}")
    meta = _meta(template, scales.pop())
    venv = make_sb3_env(meta["env_id"], 1, env_kwargs_from_json(meta["env_kwargs"]), 0)
    norm = VecNormalize.load(str(template / "vecnormalize.pkl"), venv)
    norm.obs_rms.mean = x.mean(0)
    norm.obs_rms.var = x.var(0)
    norm.obs_rms.count = float(len(x))
    eps, clip = norm.epsilon, norm.clip_obs
    xn = np.clip((x - norm.obs_rms.mean) / np.sqrt(norm.obs_rms.var + eps), -clip, clip).astype(np.float32)
    policy = model.policy
    params = list(policy.mlp_extractor.policy_net.parameters()) + list(policy.action_net.parameters())
    opt = torch.optim.Adam(params, lr=args.lr)
    xt, yt = torch.from_numpy(xn), torch.from_numpy(y)
    held = rng.random(len(x)) < 0.1
    train_idx, val_idx = np.flatnonzero(~held), np.flatnonzero(held)

    def loss_of(idx: np.ndarray) -> torch.Tensor:
        latent = policy.mlp_extractor.forward_actor(
            policy.extract_features(xt[idx], policy.pi_features_extractor)
        )
        return torch.mean((policy.action_net(latent) - yt[idx]) ** 2)

    start = time.perf_counter()
    for epoch in range(args.epochs):
        order = rng.permutation(train_idx)
        for b in range(0, len(order), args.batch):
            opt.zero_grad()
            loss = loss_of(order[b : b + args.batch])
            loss.backward()
            opt.step()
        if epoch % 10 == 0 or epoch == args.epochs - 1:
            with torch.no_grad():
                print(
                    f"epoch {epoch}: train {loss_of(train_idx).item():.2e} "
                    f"held-out {loss_of(val_idx).item():.2e}"
                )
    fit_wall = time.perf_counter() - start
    with torch.no_grad():
        val = loss_of(val_idx).item()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    model.save(out / "model.zip")
    norm.save(str(out / "vecnormalize.pkl"))
    for k in ("best_model", "tensorboard_log", "env_time_s", "env_time_share"):
        meta.pop(k, None)
    meta.update(
        {
            "seed": args.seed,
            "timesteps": int(len(x)),
            "timesteps_requested": int(len(x)),
            "wall_time_s": round(collect_wall + fit_wall, 1),
            "command": shlex.join(["python", "agents/imitate_mpc.py", *sys.argv[1:]]),
            "imitation": {
                "expert": "nmpc",
                "expert_horizon_s": float(parts[0]["horizon_s"]),
                "samples": int(len(x)),
                "collect_wall_s": round(collect_wall, 1),
                "collect_core_s": round(sum(part_walls), 1),
                "collect_parts": len(parts),
                "fit_wall_s": round(fit_wall, 1),
                "epochs": args.epochs,
                "held_out_mse": val,
                "template": str(template),
                "data": args.data,
                "collect_seeds": f"{COLLECT_SEED0} + 1000 part + car",
            },
            "machine": f"{cpu_model()}, {os.cpu_count()} cores",
        }
    )
    (out / "meta.json").write_text(json.dumps(meta, indent=1))
    print(f"wrote {out}/ ({len(x)} samples, held-out MSE {val:.2e}, fit {fit_wall:.0f} s)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    c = sub.add_parser("collect")
    c.add_argument("--template", required=True)
    c.add_argument("--cars", type=int, default=8)
    c.add_argument("--steps", type=int, default=6000)
    c.add_argument("--part", type=int, default=0)
    c.add_argument("--horizon", type=float, default=0.01)
    c.add_argument(
        "--residual-scale", type=float, default=None, help="the env's residual_scale (default the template's)"
    )
    c.add_argument("--out", required=True)
    f = sub.add_parser("fit")
    f.add_argument("--template", required=True)
    f.add_argument("--data", required=True)
    f.add_argument("--seed", type=int, default=0)
    f.add_argument("--epochs", type=int, default=60)
    f.add_argument("--batch", type=int, default=1024)
    f.add_argument("--lr", type=float, default=1e-3)
    f.add_argument("--out", required=True)
    args = ap.parse_args()
    (collect if args.cmd == "collect" else fit)(args)


if __name__ == "__main__":
    main()
