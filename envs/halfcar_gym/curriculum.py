"""Fault curricula: schedules of the fault severity (or any other sampler setting) over training,
and the stable-baselines3 callback :class:`FaultCurriculumCallback` that applies one.

A schedule maps training progress to a level::

    level = schedule.update(num_timesteps, finished_episode_returns)

``finished_episode_returns`` are the returns of the episodes that ended since the last call
(only :class:`PerformanceGatedSchedule` looks at them). Schedules are plain Python and need
neither torch nor stable-baselines3; the callback imports stable-baselines3 when it is built.

    >>> from halfcar_gym.sb3 import FaultCurriculumCallback, to_sb3
    >>> from halfcar_gym.curriculum import LinearSchedule
    >>> venv = to_sb3(gymnasium.make_vec("halfcar_gym/HalfCar-v0", num_envs=64,
    ...                                  faults=halfcar_gym.FaultSampler(severity=0.0)))
    >>> cb = FaultCurriculumCallback(LinearSchedule(0.0, 1.0, steps=200_000))
    >>> PPO("MlpPolicy", venv).learn(200_000, callback=cb)   # logs curriculum/severity

The new level reaches each car at its next episode (the sampler draws at reset), so a change
never alters an episode under way.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from typing import Any

import numpy as np

__all__ = [  # noqa: F822 - FaultCurriculumCallback is built on access (module __getattr__)
    "FaultCurriculumCallback",
    "LinearSchedule",
    "PerformanceGatedSchedule",
    "Schedule",
    "StepSchedule",
]


def _level(name: str, value: Any, low: float = 0.0, high: float = 1.0) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ValueError(f"{name} = {value!r}: expected a number in [{low}, {high}]")
    v = float(value)
    if not (math.isfinite(v) and low <= v <= high):
        raise ValueError(f"{name} = {value!r}: expected a number in [{low}, {high}]")
    return v


def _count(name: str, value: Any, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
        raise ValueError(f"{name} = {value!r}: expected an integer >= {low}")
    return int(value)


class Schedule:
    """Base class: ``update(num_timesteps, returns) -> level``; ``value`` is the current level."""

    value: float

    def update(self, num_timesteps: int, returns: Sequence[float] = ()) -> float:
        raise NotImplementedError


class LinearSchedule(Schedule):
    """From ``start`` at ``start_step`` linearly to ``end`` at ``start_step + steps`` (timesteps),
    constant outside. Levels in [0, 1]."""

    def __init__(self, start: float = 0.0, end: float = 1.0, steps: int = 100_000, start_step: int = 0):
        self.start, self.end = _level("start", start), _level("end", end)
        self.steps, self.start_step = _count("steps", steps, 1), _count("start_step", start_step, 0)
        self.value = self.start

    def update(self, num_timesteps: int, returns: Sequence[float] = ()) -> float:
        frac = min(max((num_timesteps - self.start_step) / self.steps, 0.0), 1.0)
        self.value = self.start + (self.end - self.start) * frac
        return self.value

    def __repr__(self) -> str:
        return f"LinearSchedule({self.start}, {self.end}, steps={self.steps}, start_step={self.start_step})"


class StepSchedule(Schedule):
    """Piecewise constant: ``values[0]`` before ``boundaries[0]`` timesteps, ``values[k]`` from
    ``boundaries[k-1]`` on. ``len(values) == len(boundaries) + 1``, boundaries increasing."""

    def __init__(self, boundaries: Sequence[int], values: Sequence[float]):
        self.boundaries = tuple(_count(f"boundaries[{i}]", b, 0) for i, b in enumerate(boundaries))
        self.values = tuple(_level(f"values[{i}]", v) for i, v in enumerate(values))
        if len(self.values) != len(self.boundaries) + 1:
            raise ValueError(
                f"values has {len(self.values)} entries: expected len(boundaries) + 1 = "
                f"{len(self.boundaries) + 1}"
            )
        for i in range(1, len(self.boundaries)):
            if self.boundaries[i] <= self.boundaries[i - 1]:
                raise ValueError(f"boundaries = {self.boundaries}: expected strictly increasing timesteps")
        self.value = self.values[0]

    def update(self, num_timesteps: int, returns: Sequence[float] = ()) -> float:
        k = sum(1 for b in self.boundaries if num_timesteps >= b)
        self.value = self.values[k]
        return self.value

    def __repr__(self) -> str:
        return f"StepSchedule({list(self.boundaries)}, {list(self.values)})"


class PerformanceGatedSchedule(Schedule):
    """Raise the level through ``levels`` (increasing, in [0, 1]) each time the mean return of
    the last ``window`` finished episodes reaches ``threshold``; the window is cleared on each
    raise so the next gate is judged on episodes at the new level. Never lowers the level."""

    def __init__(self, levels: Sequence[float], threshold: float, window: int = 20):
        self.levels = tuple(_level(f"levels[{i}]", v) for i, v in enumerate(levels))
        if not self.levels:
            raise ValueError("levels = []: expected at least one level in [0, 1]")
        if any(b <= a for a, b in zip(self.levels, self.levels[1:], strict=False)):
            raise ValueError(f"levels = {list(self.levels)}: expected strictly increasing levels")
        if (
            isinstance(threshold, bool)
            or not isinstance(threshold, (int, float))
            or not math.isfinite(threshold)
        ):
            raise ValueError(f"threshold = {threshold!r}: expected a finite number (an episode return)")
        self.threshold = float(threshold)
        self.window = _count("window", window, 1)
        self.index = 0
        self.value = self.levels[0]
        self.recent: deque[float] = deque(maxlen=self.window)

    @property
    def mean_return(self) -> float | None:
        """Mean of the recent returns (None until the window is full)."""
        return float(np.mean(self.recent)) if len(self.recent) == self.window else None

    def update(self, num_timesteps: int, returns: Sequence[float] = ()) -> float:
        self.recent.extend(float(r) for r in returns)
        mean = self.mean_return
        if mean is not None and mean >= self.threshold and self.index + 1 < len(self.levels):
            self.index += 1
            self.value = self.levels[self.index]
            self.recent.clear()
        return self.value

    def __repr__(self) -> str:
        return (
            f"PerformanceGatedSchedule({list(self.levels)}, threshold={self.threshold}, window={self.window})"
        )


def _callback_base() -> type:
    try:
        from stable_baselines3.common.callbacks import BaseCallback
    except ImportError as e:  # pragma: no cover - depends on the installed extras
        raise ImportError(
            "FaultCurriculumCallback needs stable-baselines3: pip install 'halfcar-gym[rl]'"
        ) from e
    return BaseCallback


_CALLBACK_DOC = """SB3 callback applying ``schedule`` to the training env after every step and logging the
    level as ``log_key`` (default ``curriculum/severity``) to the SB3 logger (TensorBoard, CSV,
    stdout).

    Args:
        schedule: a :class:`Schedule`.
        method: the env method called with the new level through ``VecEnv.env_method``
            (default ``set_fault_severity`` of the halfcar vector env); ``None`` to use ``attr``.
        attr: attribute set through ``VecEnv.set_attr`` when ``method`` is None.
        log_key: logger key.
        verbose: 1 prints each change.

    Episode returns for :class:`PerformanceGatedSchedule` are accumulated from the rewards the
    callback sees (no ``Monitor`` needed). A change is applied only when the level changes; it
    reaches each car at its next episode. ``history`` lists ``(num_timesteps, level)`` changes.

    Built on first access (module ``__getattr__``), so importing :mod:`halfcar_gym.curriculum`
    does not import stable-baselines3.
    """


def __getattr__(name: str) -> Any:
    if name == "FaultCurriculumCallback":
        cls = _make_callback_class()
        globals()[name] = cls
        return cls
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _make_callback_class() -> type:
    base = _callback_base()

    class FaultCurriculumCallback(base):  # type: ignore[valid-type,misc]
        __doc__ = _CALLBACK_DOC

        def __init__(
            self,
            schedule: Schedule,
            method: str | None = "set_fault_severity",
            attr: str | None = None,
            log_key: str = "curriculum/severity",
            verbose: int = 0,
        ):
            super().__init__(verbose)
            if not callable(getattr(schedule, "update", None)):
                raise ValueError(f"schedule = {schedule!r}: expected a Schedule with .update(steps, returns)")
            if (method is None) == (attr is None):
                raise ValueError("give exactly one of method= (an env method) or attr= (an env attribute)")
            self.schedule = schedule
            self.method, self.attr, self.log_key = method, attr, log_key
            self.level: float | None = None
            self.history: list[tuple[int, float]] = []
            self._returns: np.ndarray | None = None

        def _apply(self, level: float) -> None:
            if self.level is not None and level == self.level:
                return
            env = self.training_env
            if self.method is not None:
                env.env_method(self.method, level)
            else:
                env.set_attr(self.attr, level)
            self.level = level
            self.history.append((int(self.num_timesteps), level))
            if self.verbose:
                print(f"curriculum: {self.log_key} = {level:.4g} at {self.num_timesteps} steps")

        def _on_training_start(self) -> None:
            self._returns = np.zeros(self.training_env.num_envs)
            self._apply(float(self.schedule.update(int(self.num_timesteps), ())))
            self.logger.record(self.log_key, self.level)

        def _on_step(self) -> bool:
            rewards = np.asarray(self.locals.get("rewards", ()), dtype=np.float64).reshape(-1)
            dones = np.asarray(self.locals.get("dones", ()), dtype=bool).reshape(-1)
            finished: list[float] = []
            if self._returns is not None and rewards.shape == self._returns.shape:
                self._returns += rewards
                if dones.shape == rewards.shape and dones.any():
                    finished = self._returns[dones].tolist()
                    self._returns[dones] = 0.0
            self._apply(float(self.schedule.update(int(self.num_timesteps), finished)))
            self.logger.record(self.log_key, self.level)
            return True

    FaultCurriculumCallback.__module__ = __name__
    FaultCurriculumCallback.__qualname__ = "FaultCurriculumCallback"
    return FaultCurriculumCallback
