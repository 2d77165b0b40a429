"""Copy a training run into the package's shipped agents (``envs/halfcar_gym/agents/data/<name>``).

    .venv/bin/python agents/ship.py runs/sac-force-curriculum-s0 sac-force-curriculum

Copies ``model.zip``, ``vecnormalize.pkl``, ``meta.json`` and ``evaluations.npz`` (the learning
curve; with ``--best`` the evaluation callback's ``best_model.zip`` and its statistics as the
model, recorded in ``meta.json`` as ``shipped_model``), after loading the run with
:func:`halfcar_gym.agents.load` and predicting on a fresh env built from its ``env_kwargs`` (so
nothing broken ships). Refuses a model over ``--max-kib``.
"""

from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path

import gymnasium as gym
import numpy as np

import halfcar_gym as hg  # noqa: F401  (registers the envs)
from halfcar_gym import agents
from halfcar_gym.training import BEST_MODEL, BEST_VECNORMALIZE

DATA = Path(agents.__file__).resolve().parent / "data"
FILES = ("model.zip", "vecnormalize.pkl", "meta.json", "evaluations.npz")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run", type=Path, help="a halfcar-gym train output folder")
    ap.add_argument("name", help="the shipped agent's name")
    ap.add_argument("--max-kib", type=int, default=700, help="largest model.zip accepted (KiB)")
    ap.add_argument(
        "--best",
        action="store_true",
        help="ship the evaluation callback's best model (best_model.zip and its statistics, chosen "
        "on the training run's evaluation cars, RL Zoo's --load-best) instead of the last",
    )
    args = ap.parse_args()
    model = args.run / (BEST_MODEL if args.best else "model.zip")
    norm = args.run / (BEST_VECNORMALIZE if args.best else "vecnormalize.pkl")
    agent = agents.load(model)
    size = model.stat().st_size
    if size > args.max_kib * 1024:
        raise SystemExit(f"{model} is {size // 1024} KiB > --max-kib {args.max_kib}")
    env = gym.make_vec(agent.env_id, num_envs=2, vectorization_mode="vector_entry_point", **agent.env_kwargs)
    obs, _ = env.reset(seed=0)
    actions, _ = agent.predict(obs)
    if actions.shape != (2, *env.single_action_space.shape) or not np.isfinite(actions).all():
        raise SystemExit(f"{args.run}: predict gave {actions!r}")
    dest = DATA / args.name
    dest.mkdir(parents=True, exist_ok=True)
    sources = {"model.zip": model, "vecnormalize.pkl": norm}
    for f in FILES:
        src = sources.get(f, args.run / f)
        if src.is_file():
            shutil.copy2(src, dest / f)
    if args.best:
        # The card and the loader read which model this is from the record.
        meta = json.loads((args.run / "meta.json").read_text())
        meta["shipped_model"] = BEST_MODEL
        (dest / "meta.json").write_text(json.dumps(meta, indent=2) + "\n")
    which = f"best at {agent.meta['best_model']['timesteps']} steps of " if args.best else ""
    print(f"shipped {args.name}: {size // 1024} KiB model, {which}{agent.meta['timesteps']} steps, "
          f"{agent.meta['wall_time_s']} s, seed {agent.meta['seed']} -> {dest}")  # fmt: skip


if __name__ == "__main__":
    main()
