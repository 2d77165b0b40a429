"""The native vector environment (``gymnasium.make_vec("halfcar_gym/HalfCar-v0", num_envs=N)``):
N cars in one Rust batch, stepped with rayon across cars, GIL released, next-step autoreset."""

from __future__ import annotations

import os
from typing import Any

import numpy as np
from gymnasium import logger, spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from . import render as _render
from ._engine import RENDER_MODES, Engine, SamplerControls, check_kwargs
from .half_car import OBS_CLIP, _default_geometry


class HalfCarVectorEnv(SamplerControls, VectorEnv):
    """N half cars (see :class:`halfcar_gym.envs.HalfCarEnv` for actions, observations, reward
    and episode end) stepped together in Rust.

    Car ``i`` of ``reset(seed=s)`` follows ``HalfCarEnv().reset(seed=s + i)`` bit for bit under
    the same actions, whatever ``num_envs`` or ``num_threads``. Autoreset is NEXT_STEP: the step
    after a car's episode ended resets it (its action is ignored, reward 0, terminated and
    truncated false) and returns its first observation.

    Arguments are those of :class:`HalfCarEnv` plus ``num_envs`` and ``num_threads`` (default all
    cores; 1 = always on the calling thread). ``reset(options=...)`` takes ``road`` and ``fault``
    (one value for all cars or a list of N) and ``reset_mask`` (bool array of N: reset only those
    cars). ``info`` holds the same keys as the single env's, as arrays with a leading N axis.

    With ``faults=halfcar_gym.FaultSampler(...)`` / ``randomisation=DomainRandomisation(...)`` each
    car draws in Rust, at each of its resets, from its own stream (car i's draws depend only on
    its seed and episode index). ``set_fault_severity(x)`` (or ``fault_severity = x``, e.g. via
    SB3 ``set_attr``), ``set_fault_sampler`` and ``set_randomisation`` change the settings for the
    cars' next episodes without rebuilding anything.
    """

    metadata = {"render_modes": RENDER_MODES, "render_fps": 100, "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 1, **kwargs: Any):
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs = {num_envs!r}: expected an integer >= 1")
        cfg = check_kwargs(kwargs)
        threads = cfg["num_threads"]
        if threads is None:
            threads = (
                len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
            )
        self.num_envs = int(num_envs)
        self._engine = Engine(self.num_envs, cfg, num_threads=threads)
        self.render_mode = cfg["render_mode"]
        self.metadata = {**self.metadata, "render_fps": int(round(1.0 / cfg["control_period"]))}
        self.obs_names = list(self._engine.obs_names)
        self.single_action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.single_observation_space = spaces.Box(
            -OBS_CLIP, OBS_CLIP, shape=(self._engine.obs_dim,), dtype=np.float32
        )
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self._params = {**_default_geometry(), **(cfg["params"] or {})}

    @property
    def num_threads(self) -> int:
        """Threads a step runs on (1 below the parallel threshold of 32 cars)."""
        return self._engine.core.threads

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        obs, info = self._engine.reset(seed, options, self.np_random)
        return obs, self._engine.info_dict(info)

    def step(
        self, actions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self._engine.step(actions)
        return obs, reward, terminated, truncated, self._engine.info_dict(info)

    def render(self) -> tuple[np.ndarray, ...] | None:
        if self.render_mode is None:
            logger.warn("render() called without a render_mode; pass render_mode='rgb_array' to make_vec()")
            return None
        layout = {k: (a, b) for k, a, b in self._engine.layout}
        (s0, s1), (r0, r1) = layout["state"], layout["road"]
        info = self._engine.last_info
        return tuple(
            _render.draw(row[s0:s1], row[r0:r1], self._params["a"], self._params["b"]) for row in info
        )
