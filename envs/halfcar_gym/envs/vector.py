"""The native vector environment (``gymnasium.make_vec("halfcar_gym/HalfCar-v0", num_envs=N)``):
N cars in one Rust batch, stepped with rayon across cars, GIL released; next-step (default),
same-step or no autoreset."""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium import logger, spaces
from gymnasium.error import ResetNeeded
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from . import render as _render
from ._engine import RENDER_MODES, Engine, SamplerControls, Snapshots, _check_open, check_kwargs
from .half_car import OBS_CLIP, _default_geometry


class HalfCarVectorEnv(Snapshots, SamplerControls, VectorEnv):
    """N half cars (see :class:`halfcar_gym.envs.HalfCarEnv` for actions, observations, reward
    and episode end) stepped together in Rust.

    Car ``i`` of ``reset(seed=s)`` follows ``HalfCarEnv().reset(seed=s + i)`` bit for bit under
    the same actions, whatever ``num_envs`` or ``num_threads``. ``step`` before the first
    ``reset`` raises ``gymnasium.error.ResetNeeded`` (as the single env does).

    ``autoreset_mode`` (``gymnasium.vector.AutoresetMode`` or its value, also in
    ``metadata["autoreset_mode"]``):

    * ``NEXT_STEP`` (default): the step after a car's episode ended resets it (its action is
      ignored, reward 0, terminated and truncated false) and returns its first observation;
    * ``SAME_STEP``: the step that ends a car's episode resets it: it returns the reward and flags
      of the ended step, the first observation of the new episode and the new episode's info, and
      ``info["final_obs"]`` (object array of N: the last observation of the ended episode, None for
      the other cars), ``info["final_info"]`` (the ended step's info, each key with its ``_key``
      mask) with the masks ``info["_final_obs"]``, ``info["_final_info"]``, as Gymnasium 1.x does;
    * ``DISABLED``: nothing is reset by a step; stepping while a car's episode has ended raises
      ValueError naming the cars: reset them with ``reset(options={"reset_mask": mask})``.

    The three modes follow the same per-car seed streams: car i's k-th episode is the same.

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
    _PICKLED = Snapshots._PICKLED | {"num_envs", "autoreset_mode", "_has_reset", "_ended"}

    def __init__(
        self, num_envs: int = 1, autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP, **kwargs: Any
    ):
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs = {num_envs!r}: expected an integer >= 1")
        try:
            mode = AutoresetMode(autoreset_mode)
        except ValueError:
            raise ValueError(
                f"autoreset_mode = {autoreset_mode!r}: expected a gymnasium.vector.AutoresetMode or one of "
                f"{[m.value for m in AutoresetMode]}"
            ) from None
        cfg = check_kwargs(kwargs)
        threads = cfg["num_threads"]
        if threads is None:
            threads = (
                len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
            )
        self.num_envs = int(num_envs)
        self.autoreset_mode = mode
        self._engine = Engine(
            self.num_envs, cfg, num_threads=threads, autoreset=mode == AutoresetMode.NEXT_STEP
        )
        self._has_reset = False
        self._closed = False
        #: Cars whose episode ended on the last step and are not reset yet (DISABLED mode).
        self._ended = np.zeros(self.num_envs, dtype=bool)
        self.render_mode = cfg["render_mode"]
        self.metadata = {
            **self.metadata,
            "render_fps": int(round(1.0 / cfg["control_period"])),
            "autoreset_mode": mode,
        }
        self.obs_names = list(self._engine.obs_names)
        self.single_action_space = spaces.Box(-1.0, 1.0, shape=(self._engine.action_dim,), dtype=np.float32)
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
        self, *, seed: int | Sequence[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Gymnasium's vector reset. ``seed``: None, an int s (car i on s + i, as
        ``HalfCarEnv().reset(seed=s + i)``) or a list of one seed per car (None: that car's own
        next seed); ``options["reset_mask"]`` resets only the cars where it is True."""
        _check_open(self, "reset")
        # Seed and options checked whole before anything (np_random included) changes.
        checked, _ = self._engine.check_reset(seed, options)
        super().reset(seed=checked if isinstance(checked, int) else None)
        mask = (options or {}).get("reset_mask")
        obs, info = self._engine.reset(seed, options, self.np_random)
        self._has_reset = True
        if mask is None:
            self._ended[:] = False
        else:
            self._ended[np.asarray(mask, dtype=bool)] = False
        return obs, self._engine.info_dict(info)

    def step(
        self, actions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        _check_open(self, "step")
        if not self._has_reset:
            raise ResetNeeded("Cannot call step() before calling reset() on the vector env (make_vec)")
        mode = self.autoreset_mode
        if mode is AutoresetMode.NEXT_STEP:  # the common case, nothing per car in Python
            obs, reward, terminated, truncated, raw = self._engine.step(actions)
            return obs, reward, terminated, truncated, self._engine.info_dict(raw)
        if mode == AutoresetMode.DISABLED and self._ended.any():
            cars = np.flatnonzero(self._ended).tolist()
            raise ValueError(
                f"cars {cars[:10]}{' ...' if len(cars) > 10 else ''} ended their episode and "
                "autoreset_mode is DISABLED: reset them first, e.g. "
                "env.reset(options={'reset_mask': terminated | truncated})"
            )
        # DISABLED: the user's masked reset draws the ended cars' next roads and faults.
        obs, reward, terminated, truncated, raw = self._engine.step(
            actions, resample=mode != AutoresetMode.DISABLED
        )
        done = terminated | truncated
        if mode == AutoresetMode.DISABLED:
            self._ended |= done
        if mode != AutoresetMode.SAME_STEP or not done.any():
            return obs, reward, terminated, truncated, self._engine.info_dict(raw)
        final_obs = np.full(self.num_envs, None, dtype=object)
        for i in np.flatnonzero(done).tolist():
            final_obs[i] = obs[i].copy()
        final_info: dict[str, Any] = {}
        for key, value in self._engine.info_dict(raw).items():
            value = np.array(value)
            value[~done] = 0
            final_info[key] = value
            final_info[f"_{key}"] = done.copy()
        # Reset the ended cars now (their Python samplers drew in engine.step): each car's next
        # episode is the one NEXT_STEP would give it.
        obs, new_raw = self._engine.core.reset(None, done)
        self._engine.last_info = new_raw
        info = self._engine.info_dict(new_raw)
        info.update(
            final_obs=final_obs, _final_obs=done.copy(), final_info=final_info, _final_info=done.copy()
        )
        return obs, reward, terminated, truncated, info

    def close_extras(self, **kwargs: Any) -> None:
        """``close()``: every later ``step``, ``reset``, ``get_state``, ``set_state`` or pickle
        raises ``gymnasium.error.ClosedEnvironmentError``. Closing twice is harmless."""
        self._closed = True

    def _extra_config(self) -> dict[str, Any]:
        return {"autoreset_mode": self.autoreset_mode.value}

    def _extra_state(self) -> dict[str, Any]:
        return {"has_reset": self._has_reset, "ended": self._ended.copy()}

    def _set_extra_state(self, extra: dict[str, Any]) -> None:
        self._has_reset = bool(extra.get("has_reset", True))
        ended = np.asarray(extra.get("ended", np.zeros(self.num_envs, dtype=bool)), dtype=bool)
        self._ended = ended.copy() if ended.shape == (self.num_envs,) else np.zeros(self.num_envs, dtype=bool)

    def render(self) -> tuple[np.ndarray, ...] | None:
        if self.render_mode is None:
            logger.warn("render() called without a render_mode; pass render_mode='rgb_array' to make_vec()")
            return None
        p, layout = self._params, self._engine.layout
        return tuple(
            _render.draw_info(row, layout, p["a"], p["b"], p["force_limit"]) for row in self._engine.last_info
        )
