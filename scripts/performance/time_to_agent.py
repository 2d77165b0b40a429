"""Learning curves against wall time (docs/performance.md, "Time to a good agent"): each run's
evaluation-callback cost over the cost of the optimum with the same information on the same
cars and episodes, at the learning loop's wall time of each evaluation (meta.json
``evaluation_wall_s``).

    python scripts/performance/time_to_agent.py RUN [RUN ...] --out docs/figures/time_to_agent.png

Runs named ``<setting>-s<seed>`` form one group per setting. The reference is ``lqr`` for a run
that observes the state, ``lqg`` for one on the sensors, driven through
:class:`halfcar_gym.policies.ReferencePolicy` on the run's evaluation env (its cars
``EVAL_SEED_BASE + i``, its episode length). Prints one Markdown row per run.
"""

from __future__ import annotations

import argparse
import json
import re
from pathlib import Path

import numpy as np
from stable_baselines3.common.evaluation import evaluate_policy

from halfcar_gym.policies import ReferencePolicy
from halfcar_gym.training import EVAL_SEED_BASE, env_kwargs_from_json, make_sb3_env

#: Each setting's label, marker and colour in the figure (others get the next free style).
STYLE = {
    "fast": ("fast (ARS)", "o", "tab:blue"),
    "fast-sensors": ("fast-sensors (ARS)", "o", "tab:blue"),
    "fast-ppo": ("fast-ppo (PPO)", "s", "tab:orange"),
    "fast-ppo-sensors": ("fast-ppo-sensors (PPO)", "s", "tab:orange"),
    "shipped-road-linear": ("shipped PPO setting", "^", "tab:green"),
    "shipped-sensors-linear": ("shipped PPO setting", "^", "tab:green"),
}
#: The y axis: cost over the optimum, clipped here (points above are drawn on the top edge).
Y_MAX = 1.5


def reference_return(meta: dict, cars: int) -> tuple[str, float]:
    """The optimum with the run's information and its mean episode return on the evaluation cars."""
    kw = env_kwargs_from_json(meta["env_kwargs"])
    name = "lqg" if kw.get("observe") == "sensors" else "lqr"
    env = make_sb3_env(meta["env_id"], cars, kw, EVAL_SEED_BASE)
    mean, _ = evaluate_policy(ReferencePolicy(env, name), env, n_eval_episodes=cars, deterministic=True)
    env.close()
    return name, float(mean)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+")
    ap.add_argument("--out", default="time_to_agent.png")
    args = ap.parse_args()
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2), sharey=True)
    panels = {"lqr": axes[0], "lqg": axes[1]}
    seen: set[tuple[str, str]] = set()
    print("| run | steps | learn (s) | evaluations | cost / optimum at each evaluation |")
    print("|---|---:|---:|---:|---|")
    for run in map(Path, args.runs):
        meta = json.loads((run / "meta.json").read_text())
        ev = np.load(run / "evaluations.npz")
        cars = ev["results"].shape[1]
        ref, ref_return = reference_return(meta, cars)
        ratio = ev["results"].mean(axis=1) / ref_return
        wall = np.asarray(meta["evaluation_wall_s"], dtype=float)
        setting = re.sub(r"-s\d+$", "", run.name)
        label, marker, colour = STYLE.get(setting, (setting, "D", "tab:purple"))
        ax = panels[ref]
        first = (ref, label) not in seen
        seen.add((ref, label))
        ax.plot(wall, np.minimum(ratio, Y_MAX), marker=marker, color=colour, ms=4, lw=1, alpha=0.8,
                label=label if first else None)  # fmt: skip
        curve = " ".join(f"{r:.3f}" for r in ratio)
        print(f"| {run.name} | {meta['timesteps']:,} | {meta['wall_time_s']} | {len(ratio)} | {curve} |")
    for ref, ax in panels.items():
        ax.axhline(1.0, color="k", lw=0.8)
        ax.axhline(1.05, color="k", lw=0.8, ls="--")
        target = 15 if ref == "lqr" else 60
        ax.axvline(target, color="grey", lw=0.8, ls=":")
        ax.text(target, Y_MAX, f" target {target} s", va="top", fontsize=8, color="grey")
        ax.text(1.1, 1.05, "1.05 ×", va="bottom", fontsize=8)
        ax.set_xscale("log")
        ax.set_xlim(1, 400)
        ax.set_ylim(0.98, Y_MAX + 0.01)
        ax.set_xlabel("learning wall time (s, log scale)")
        info = "the state and 32 road points" if ref == "lqr" else "the sensors and 15 past frames"
        ax.set_title(f"{info}: cost / {ref}", fontsize=10)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8, loc="upper right", bbox_to_anchor=(1.0, 0.9))
    axes[0].set_ylabel("evaluation cost / optimum (same cars)")
    fig.tight_layout()
    fig.savefig(args.out, dpi=100)
    print(f"\nwrote {args.out}")


if __name__ == "__main__":
    main()
