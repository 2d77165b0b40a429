"""Running a detector on the fault-diagnosis task: the fault suite (every kind on the front only and
on the rear only, sizes and onsets drawn as :class:`halfcar_gym.FaultSampler` draws them) and the
healthy cars on roads of ISO 8608 classes B-D at 40-120 km/h, recorded as the ``(truth, output)``
episodes :func:`halfcar_gym.fdi.score` takes.

A *detector* is a factory ``env -> policy`` whose policy drives the cars (``predict(obs)``, as
SB3's) and says after each ``predict`` what it diagnoses (``diagnosis()``: the per-step output
dict of :mod:`halfcar_gym.fdi.scoring`, arrays of shape ``(num_envs, 2)``). The reference detector
is ``lqg_ftc``'s (:func:`reference_detector`): it drives with the fault-tolerant controller whose
decisions its diagnosis makes.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from .._core import FaultSampler, Road
from .._registration import BENCHMARK_ENV_ID
from ..policies import ReferencePolicy
from .scoring import TRUTH_KEYS

#: Fault kinds of the task (the sampler's kinds).
TASK_KINDS: tuple[str, ...] = ("gain", "bias", "stuck", "dead", "intermittent", "drift")
#: Road classes and speeds (km/h) of the healthy cars.
HEALTHY_CLASSES: tuple[str, ...] = ("B", "C", "D")
HEALTHY_SPEEDS_KMH: tuple[float, ...] = (40.0, 60.0, 80.0, 100.0, 120.0)
#: Seeds of the task's cars start here (disjoint from the benchmark's suite seeds and training).
SEED_BASE = 770_000

Detector = Callable[[Any], Any]


def reference_detector(env: Any) -> ReferencePolicy:
    """The reference detector: ``lqg_ftc`` on every car (its diagnosis is its detector's)."""
    return ReferencePolicy(env, "lqg_ftc")


class GridRoadSampler:
    """An ISO 8608 road per episode: a class from ``classes`` and a speed (km/h) from
    ``speeds_kmh``, each uniformly (a grid, so that model-based detectors design once per speed)."""

    def __init__(self, classes: Sequence[str], speeds_kmh: Sequence[float]):
        self.classes, self.speeds_kmh = tuple(classes), tuple(float(v) for v in speeds_kmh)
        if not self.classes or not self.speeds_kmh:
            raise ValueError("GridRoadSampler: expected at least one class and one speed")
        for c in self.classes:
            Road.iso8608(c)

    def sample(self, rng: np.random.Generator) -> Road:
        c = self.classes[int(rng.integers(len(self.classes)))]
        v = self.speeds_kmh[int(rng.integers(len(self.speeds_kmh)))]
        return Road.iso8608(c, v / 3.6)

    def __repr__(self) -> str:
        return f"GridRoadSampler(classes={self.classes!r}, speeds_kmh={self.speeds_kmh!r})"


@dataclass(frozen=True)
class TaskSetting:
    """How much of the task is run: cars per (kind, actuator) group and healthy cars, episode
    lengths (s), the onset range (s) and the first seed."""

    fault_cars: int = 16
    fault_duration_s: float = 6.0
    onset_s: tuple[float, float] = (1.0, 3.0)
    healthy_cars: int = 60
    healthy_duration_s: float = 30.0
    seed: int = SEED_BASE

    def __post_init__(self) -> None:
        for name in ("fault_cars", "healthy_cars"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ValueError(f"{name} = {v!r}: expected an integer >= 1")
        for name in ("fault_duration_s", "healthy_duration_s"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"{name} = {v!r}: expected a duration > 0 s")
        lo, hi = self.onset_s
        if not (0 <= lo <= hi < self.fault_duration_s):
            raise ValueError(f"onset_s = {self.onset_s!r}: expected 0 <= low <= high < fault_duration_s")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or not 0 <= self.seed < 2**63:
            raise ValueError(f"seed = {self.seed!r}: expected an integer in [0, 2**63)")


QUICK = TaskSetting(fault_cars=4, healthy_cars=8, healthy_duration_s=10.0)


def _run(detector: Detector, cars: int, seed: int, duration_s: float, **env_kwargs: Any) -> Iterator[tuple]:
    env = gym.make_vec(
        BENCHMARK_ENV_ID,
        num_envs=cars,
        vectorization_mode="vector_entry_point",
        action_mode="force",
        max_episode_steps=int(round(duration_s / 0.01)),
        **env_kwargs,
    )
    try:
        obs, _ = env.reset(seed=seed)
        policy = detector(env)
        steps = env.unwrapped._engine.cfg["max_episode_steps"]
        infos, outputs = [], []
        for _ in range(steps):
            actions, _ = policy.predict(obs)
            out = policy.diagnosis()
            if out is None:
                raise ValueError(f"detector {detector!r}: its policy's diagnosis() returned None")
            outputs.append({k: np.asarray(v).copy() for k, v in out.items()})
            obs, _, terminated, truncated, info = env.step(actions)
            infos.append({k: np.asarray(info[k]).copy() for k in TRUTH_KEYS})
            if np.any(terminated):
                raise RuntimeError(
                    "a car of the fault-diagnosis task ended early (travel limit or divergence)"
                )
        for car in range(cars):
            truth = {k: np.stack([i[k][car] for i in infos]) for k in TRUTH_KEYS}
            truth["fault_kind"] = truth["fault_kind"][0]
            truth["fault_onset"] = truth["fault_onset"][0]
            output = {k: np.stack([o[k][car] for o in outputs]) for k in outputs[0]}
            yield truth, output
    finally:
        env.close()


def task_episodes(
    detector: Detector = reference_detector,
    setting: TaskSetting = TaskSetting(),
    kinds: Sequence[str] = TASK_KINDS,
    progress: Callable[[str], None] | None = None,
) -> list[tuple[dict, dict]]:
    """The task's episodes driven and diagnosed by ``detector``: ``setting.fault_cars`` cars per
    kind and actuator (class B at 60 km/h, the fault on one actuator, onset uniform on
    ``setting.onset_s``), then ``setting.healthy_cars`` healthy cars on the road grid."""
    episodes: list[tuple[dict, dict]] = []
    seed = setting.seed
    for kind in kinds:
        for axle in ("front", "rear"):
            if progress is not None:
                progress(f"{kind} {axle}")
            faults = FaultSampler(
                severity=1.0, kinds=[kind], failure_probability=1.0, onset_s=setting.onset_s, actuators=axle
            )
            episodes += _run(detector, setting.fault_cars, seed, setting.fault_duration_s, faults=faults)
            seed += setting.fault_cars
    if progress is not None:
        progress("healthy")
    road = GridRoadSampler(HEALTHY_CLASSES, HEALTHY_SPEEDS_KMH)
    episodes += _run(detector, setting.healthy_cars, seed, setting.healthy_duration_s, road=road)
    return episodes
