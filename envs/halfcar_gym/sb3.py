"""stable-baselines3 adapter: :func:`to_sb3` turns the native vector environment into an SB3
``VecEnv`` (same-step reset, ``terminal_observation`` and ``TimeLimit.truncated`` in per-car info
dicts), usable under ``VecMonitor`` and ``VecNormalize``.

This module imports stable-baselines3 (and so torch); ``import halfcar_gym`` does not.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping, MutableMapping, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices, VecEnvObs, VecEnvStepReturn

from .curriculum import FaultCurriculumCallback
from .envs.vector import HalfCarVectorEnv

__all__ = ["FaultCurriculumCallback", "HalfCarSB3VecEnv", "to_sb3"]

_TIME_LIMIT = "TimeLimit.truncated"
_TERMINAL = "terminal_observation"
_MISSING = object()
#: The keys a row may hold beside the vector env's info keys.
_ROW_KEYS = frozenset((_TIME_LIMIT, _TERMINAL))


class _StepInfo:
    """What the info rows of one step share: the info arrays of every car (views of the step's
    one info buffer, built from it at the first read of a row's key: SB3 asks every row for
    keys it does not hold, ``episode`` and ``is_success``, at every step), their keys,
    ``TimeLimit.truncated`` of every car (None: no such key, reset infos) and the terminal
    observations of the cars that ended, by car."""

    __slots__ = ("_info", "_engine", "_raw", "keys", "time_limit", "terminal")

    def __init__(
        self,
        info: dict[str, Any] | None,
        time_limit: np.ndarray | None,
        terminal: dict[int, np.ndarray],
        engine: Any = None,
        raw: np.ndarray | None = None,
    ) -> None:
        self._info, self._engine, self._raw = info, engine, raw
        self.keys = frozenset(info) if info is not None else engine.info_keys
        self.time_limit, self.terminal = time_limit, terminal

    @property
    def info(self) -> dict[str, Any]:
        if self._info is None:
            self._info = self._engine.info_dict(self._raw)
        return self._info


class InfoRow(MutableMapping):
    """Car ``i``'s info dict of one step, built only when read: reading one key (``get``,
    ``[]``, ``in``) costs one lookup; iterating, ``copy()``, or changing the row turns it into a
    plain dict first. Holds the keys of the vector env's info (one car's values: floats, bools
    and small arrays), ``TimeLimit.truncated`` and, for a car whose episode ended in the step,
    ``terminal_observation``. ``copy()`` returns a plain ``dict``.
    """

    __slots__ = ("_shared", "_i", "_dict")

    def __init__(self, shared: _StepInfo, i: int) -> None:
        self._shared, self._i, self._dict = shared, i, None

    def _lookup(self, key: str) -> Any:
        s, i = self._shared, self._i
        if key in s.keys:
            v = s.info[key][i]
            return v.copy() if isinstance(v, np.ndarray) else v.item()
        if key == _TIME_LIMIT and s.time_limit is not None:
            return bool(s.time_limit[i])
        if key == _TERMINAL:
            return s.terminal.get(i, _MISSING)
        return _MISSING

    def _materialise(self) -> dict[str, Any]:
        d = self._dict
        if d is None:
            s, i = self._shared, self._i
            d = {key: self._lookup(key) for key in s.info}
            if s.time_limit is not None:
                d[_TIME_LIMIT] = bool(s.time_limit[i])
            if i in s.terminal:
                d[_TERMINAL] = s.terminal[i]
            self._dict = d
        return d

    def __getitem__(self, key: str) -> Any:
        if self._dict is not None:
            return self._dict[key]
        v = self._lookup(key)
        if v is _MISSING:
            raise KeyError(key)
        return v

    def get(self, key: str, default: Any = None) -> Any:
        if self._dict is not None:
            return self._dict.get(key, default)
        s = self._shared
        if key not in s.keys and key not in _ROW_KEYS:  # SB3 asks every row at every step
            return default
        v = self._lookup(key)
        return default if v is _MISSING else v

    def __contains__(self, key: object) -> bool:
        if self._dict is not None:
            return key in self._dict
        s = self._shared
        return (
            key in s.keys
            or (key == _TIME_LIMIT and s.time_limit is not None)
            or (key == _TERMINAL and self._i in s.terminal)
        )

    def __setitem__(self, key: str, value: Any) -> None:
        self._materialise()[key] = value

    def __delitem__(self, key: str) -> None:
        del self._materialise()[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._materialise())

    def __len__(self) -> int:
        return len(self._materialise())

    def copy(self) -> dict[str, Any]:
        return dict(self._materialise())

    def __eq__(self, other: object) -> bool:
        if isinstance(other, Mapping):
            return self._materialise() == dict(other)
        return NotImplemented

    def __repr__(self) -> str:
        return repr(self._materialise())

    def __reduce__(self) -> tuple[Any, ...]:
        return (dict, (self._materialise(),))


class HalfCarSB3VecEnv(VecEnv):
    """An SB3 ``VecEnv`` over a :class:`~halfcar_gym.envs.HalfCarVectorEnv`.

    A car whose episode ends is reset in the same step (SB3's convention): its info dict holds
    ``terminal_observation`` (the last observation of the ended episode) and
    ``TimeLimit.truncated`` (truncated and not terminated, for PPO's bootstrap), and the returned
    observation is the first of the new episode. ``seed(s)`` seeds car i with ``s + i`` at the
    next reset, ``seed([s0, s1, ...])`` car i with ``s_i`` (one seed per car); ``set_options``
    passes ``road``/``fault`` options to the next reset.

    ``step`` returns the infos as a list of :class:`InfoRow`, dict-like rows built only when
    read, from views of the step's one info buffer: SB3's per-car ``info.get("episode")`` or
    ``infos[i].get("terminal_observation")`` cost a lookup, not a dict of 25 entries per car.
    ``copy()`` (as ``VecMonitor`` does) gives a plain dict; ``reset_infos`` are rows too.

    The cars live in one Rust batch, so ``get_attr``/``set_attr``/``env_method`` act on the one
    vector env and return its value once per requested index.
    """

    def __init__(self, vector_env: HalfCarVectorEnv):
        base = vector_env.unwrapped
        if not isinstance(base, HalfCarVectorEnv):
            raise ValueError(
                f"vector_env must be a HalfCarVectorEnv (from make_vec), got {type(base).__name__}"
            )
        self.venv = base
        self._engine = base._engine
        self._actions: np.ndarray | None = None
        super().__init__(base.num_envs, base.single_observation_space, base.single_action_space)

    # ---- core API ---------------------------------------------------------------------------
    def seed(self, seed: int | Sequence[int] | None = None) -> Sequence[int | None]:
        """SB3's ``seed``: car i starts its next episode on ``seed + i``; or, given one seed per
        car, on ``seed[i]`` (checked at the next reset, as an int seed is)."""
        if seed is None or isinstance(seed, (int, np.integer)):
            return super().seed(None if seed is None else int(seed))
        seeds = list(seed)
        if len(seeds) != self.num_envs:
            raise ValueError(f"seed: {len(seeds)} seeds for {self.num_envs} cars, expected one per car")
        self._seeds = seeds
        return self._seeds

    def reset(self) -> VecEnvObs:
        n = self.num_envs
        seeds = self._seeds
        options = self._merged_options()
        if all(s is None for s in seeds):
            obs, info = self.venv.reset(options=options)
        elif all(s is not None for s in seeds) and all(s == seeds[0] + i for i, s in enumerate(seeds)):
            obs, info = self.venv.reset(seed=int(seeds[0]), options=options)
        else:  # arbitrary per-car seeds (None: that car's own next seed)
            obs, info = self.venv.reset(seed=list(seeds), options=options)
        shared = _StepInfo(info, None, {})
        self.reset_infos = [InfoRow(shared, i) for i in range(n)]
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self) -> VecEnvStepReturn:
        if self._actions is None:
            raise RuntimeError("step_async must be called before step_wait")
        obs, reward, terminated, truncated, raw = self._engine.step(self._actions)
        self._actions = None
        dones = terminated | truncated
        terminal: dict[int, np.ndarray] = {}
        if dones.any():
            idx = np.flatnonzero(dones)
            terminal = dict(zip(idx.tolist(), obs[idx], strict=True))  # rows of a copy
            new_obs, new_raw = self._engine.core.reset(None, dones)
            self._engine.last_info = new_raw
            reset_shared = _StepInfo(None, None, {}, self._engine, new_raw)
            for i in terminal:
                self.reset_infos[i] = InfoRow(reset_shared, i)
            obs = new_obs
        # Rows built lazily: nothing per car here beyond one small object each.
        shared = _StepInfo(None, truncated & ~terminated, terminal, self._engine, raw)
        infos = list(map(InfoRow, [shared] * self.num_envs, range(self.num_envs)))
        return obs, reward.astype(np.float32), dones, infos

    def close(self) -> None:
        self.venv.close()

    # ---- attributes and methods ---------------------------------------------------------------
    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        value = getattr(self.venv, attr_name)
        return [value for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        setattr(self.venv, attr_name, value)

    def env_method(
        self, method_name: str, *method_args, indices: VecEnvIndices = None, **method_kwargs
    ) -> list[Any]:
        result = getattr(self.venv, method_name)(*method_args, **method_kwargs)
        picked = list(self._get_indices(indices))
        if isinstance(result, (tuple, list)) and len(result) == self.num_envs:
            return [result[i] for i in picked]
        return [result for _ in picked]

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        if self.venv.render_mode != "rgb_array":
            return [None for _ in range(self.num_envs)]
        return list(self.venv.render() or ())

    def set_options(self, options: list[dict] | dict | None = None) -> None:
        """Options (``road``, ``fault``) for the next reset: one dict for all cars or one per car.

        Unlike SB3's default this does not deep-copy: roads and faults are immutable."""
        if options is None:
            options = {}
        if isinstance(options, dict):
            self._options = [dict(options) for _ in range(self.num_envs)]
        else:
            if len(options) != self.num_envs:
                raise ValueError(
                    f"set_options: expected one dict or a list of {self.num_envs}, got {len(options)}"
                )
            self._options = [dict(o) for o in options]

    # ---- helpers ----------------------------------------------------------------------------
    def _merged_options(self) -> dict[str, Any] | None:
        opts = self._options
        if not any(opts):
            return None
        keys = set().union(*(o.keys() for o in opts))
        unknown = keys - {"road", "fault"}
        if unknown:
            raise ValueError(f"unknown option(s) {sorted(unknown)} in set_options: expected road, fault")
        merged: dict[str, Any] = {}
        for key in keys:
            values = [o.get(key) for o in opts]
            if any(v is None for v in values):
                raise ValueError(f"set_options: {key!r} must be given for every car or none")
            merged[key] = values
        return merged

    def _get_indices(self, indices: VecEnvIndices) -> Iterable[int]:
        if indices is None:
            return range(self.num_envs)
        if isinstance(indices, int):
            return [indices]
        return indices


def to_sb3(vector_env: HalfCarVectorEnv) -> HalfCarSB3VecEnv:
    """The SB3 ``VecEnv`` over ``vector_env`` (a ``make_vec("halfcar_gym/HalfCar-v0", ...)``)."""
    return HalfCarSB3VecEnv(vector_env)
