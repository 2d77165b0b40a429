"""Named training settings: ``halfcar-gym train --preset NAME`` (or
``training.train(**presets.train_kwargs(NAME))``).

A preset fixes the algorithm, the action mode, the observation and the hyper-parameters (an RL
Zoo YAML shipped beside the algorithms' own, so ``python -m rl_zoo3.train -conf`` reads it too);
the flags given beside it override it. The settings and their limits were measured on one core
of a 2-core machine, over five training seeds (ARS) or three (PPO) (docs/performance.md, "Time to
a good agent"):

* ``fast``: ARS (:class:`halfcar_gym.ars.VectorARS`) with a linear policy on ``lqr``'s
  information (the state and 32 points of the front road over the wheelbase delay), 64
  directions on 128 cars per 2 s iteration: about 10 s of learning to 1.01-1.02 × ``lqr``;
* ``fast-sensors``: the same on the sensors alone and their last 15 frames (what ``lqg`` sees),
  with smaller exploration: about 18 s to 1.01 × ``lqg``;
* ``fast-ppo``, ``fast-ppo-sensors``: PPO with a linear actor on the same information, many cars
  per rollout and few epochs at a large learning rate: 25-33 s to 1.05-1.09 × ``lqr``, about a
  minute to 1.05-1.13 × ``lqg`` (a gradient learner, e.g. to start a fault curriculum from).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

__all__ = ["PRESETS", "Preset", "get", "train_kwargs"]


@dataclass(frozen=True)
class Preset:
    """One named setting.

    Attributes:
        description: one line for ``--help``.
        algo, action_mode, observe: as :func:`halfcar_gym.training.train` takes them.
        env_kwargs: the env settings (``road_history``, ``history``, ``action_scale``).
        conf: the RL Zoo YAML in the shipped hyper-parameter folder.
    """

    description: str
    algo: str
    action_mode: str
    observe: str
    env_kwargs: Mapping[str, Any] = field(default_factory=dict)
    conf: str = ""


PRESETS: dict[str, Preset] = {
    "fast": Preset(
        "ARS, linear policy, the state and the front road (lqr's information), healthy",
        "ars",
        "force",
        "state",
        {"road_history": 32, "action_scale": 0.25, "max_episode_steps": 200},
        "ars_fast.yml",
    ),
    "fast-sensors": Preset(
        "ARS, linear policy, the sensors and their last 15 frames (lqg's information), healthy",
        "ars",
        "force",
        "sensors",
        {"history": 15, "action_scale": 0.25, "max_episode_steps": 200},
        "ars_fast_sensors.yml",
    ),
    "fast-ppo": Preset(
        "PPO, linear actor, the state and the front road (lqr's information), healthy",
        "ppo",
        "force",
        "state",
        {"road_history": 32, "action_scale": 0.25},
        "ppo_fast.yml",
    ),
    "fast-ppo-sensors": Preset(
        "PPO, linear actor, the sensors and their last 15 frames (lqg's information), healthy",
        "ppo",
        "force",
        "sensors",
        {"history": 15, "action_scale": 0.25},
        "ppo_fast_sensors.yml",
    ),
}


def get(name: str) -> Preset:
    """The preset ``name``; ValueError naming the allowed ones otherwise."""
    if name not in PRESETS:
        raise ValueError(f"preset = {name!r}: expected one of {list(PRESETS)}")
    return PRESETS[name]


def train_kwargs(name: str) -> dict[str, Any]:
    """Keyword arguments of :func:`halfcar_gym.training.train` for the preset ``name``."""
    from .training import hyperparams_path

    p = get(name)
    return {
        "algo": p.algo,
        "action_mode": p.action_mode,
        "observe": p.observe,
        "env_kwargs": dict(p.env_kwargs),
        "conf": hyperparams_path() / p.conf,
    }
