"""The shared engine of the single and the vector environment: keyword validation, the Rust
batch (:class:`halfcar_gym._core.VecCore`), per-car road and fault samplers, and info dicts."""

from __future__ import annotations

import copy
import math
import numbers
import operator
import re
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from gymnasium.error import ClosedEnvironmentError

from .. import _core
from .._core import DomainRandomisation, Fault, FaultSampler, Road, RoadProfile

#: Keyword arguments both environments accept, with their defaults.
DEFAULTS: dict[str, Any] = {
    "action_mode": "force",
    "road": None,
    "faults": None,
    "randomisation": None,
    "params": None,
    "control_period": 0.01,
    "max_episode_steps": 1000,
    "reward_weights": None,
    "num_threads": None,
    "render_mode": None,
    "preview": 0,
    "preview_spacing": 0.5,
    "observe_fault": False,
    "observe": "sensors",
    "observe_force": False,
    "observe_diagnosis": False,
    "terminate_on_travel": True,
    "k_max": None,
    "gain_schedule": "gains",
    "damper_cancel_max": 1.0,
    "gain_law_params": None,
    "dt": 1e-3,
    "residual_on": None,
    "residual_scale": 0.25,
    "action_scale": 1.0,
    "road_history": 0,
    "history": 0,
}

RENDER_MODES = ["rgb_array"]
#: ``observe``: ``"sensors"`` (what a car can measure) or ``"state"`` (privileged: adds the tire
#: deflections and the road slope, so the observation holds the whole state ``lqr`` uses).
OBSERVE_MODES = ("sensors", "state")
#: ``gain_schedule``: what gain mode's action schedules, ``"gains"`` (heave, pitch switching
#: gains) or ``"gains_damper"`` (those, then the equivalent control's damper weight front, rear).
GAIN_SCHEDULES = ("gains", "gains_damper")
#: What each action value is, per action mode (and gain schedule), for error messages.
ACTION_NAMES = {
    "force": "front, rear",
    "gain": "heave gain, pitch gain",
    "gains_damper": "heave gain, pitch gain, front damper weight, rear damper weight",
}
_SEED_LIMIT = 2**63
#: Action dtypes ``VecCore.step`` reads without a conversion in Python.
_ACTION_DTYPES = (np.dtype(np.float64), np.dtype(np.float32))
#: Version of the env snapshots of ``get_state()`` (the dict around the core's bytes, whose own
#: format version the Rust core checks); a snapshot of another version raises ValueError.
ENV_STATE_VERSION = 2
_STATE_KIND = "halfcar_gym env state"


class RoadSampler:
    """Draws an ISO 8608 road per episode: a class uniformly from ``classes`` and a speed (m/s)
    uniformly from ``speed_mps = (low, high)``.

    Any object with a ``sample(rng) -> Road | RoadProfile`` method can be passed as ``road``;
    ``rng`` is the car's :class:`numpy.random.Generator` (seeded with the car's seed).
    """

    def __init__(
        self, classes: Sequence[str] = ("A", "B", "C"), speed_mps: tuple[float, float] = (10.0, 30.0)
    ):
        classes = tuple(classes)
        if not classes:
            raise ValueError("RoadSampler classes must name at least one ISO 8608 class (A-H)")
        for c in classes:
            Road.iso8608(c)  # raises ValueError naming road_class
        low, high = (float(v) for v in speed_mps)
        if not (math.isfinite(low) and math.isfinite(high) and 0 < low <= high):
            raise ValueError(
                f"RoadSampler speed_mps = {speed_mps!r}: expected (low, high) with 0 < low <= high"
            )
        self.classes, self.speed_mps = classes, (low, high)

    def sample(self, rng: np.random.Generator) -> Road:
        """One road."""
        c = self.classes[int(rng.integers(len(self.classes)))]
        return Road.iso8608(c, float(rng.uniform(*self.speed_mps)))

    def __repr__(self) -> str:
        return f"RoadSampler(classes={self.classes!r}, speed_mps={self.speed_mps!r})"


def _is_sampler(obj: Any) -> bool:
    if isinstance(obj, (Road, RoadProfile, Fault, FaultSampler)):
        return False  # Road.sample(duration) samples heights, it is not a sampler of roads
    return callable(getattr(obj, "sample", None)) or callable(obj)


def _draw(sampler: Any, rng: np.random.Generator) -> Any:
    return sampler.sample(rng) if callable(getattr(sampler, "sample", None)) else sampler(rng)


def _int(name: str, value: Any, low: int, high: int | None = None) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ValueError(f"{name} = {value!r}: expected an integer >= {low}")
    value = int(value)
    if value < low or (high is not None and value > high):
        rng = f"[{low}, {high}]" if high is not None else f">= {low}"
        raise ValueError(f"{name} = {value}: expected an integer in {rng}")
    return value


def _float(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(float(value)):
        raise ValueError(f"{name} = {value!r}: expected a finite number")
    if float(value) <= 0:
        raise ValueError(f"{name} = {value!r}: expected a number > 0")
    return float(value)


def check_kwargs(kwargs: Mapping[str, Any]) -> dict[str, Any]:
    """The defaults overridden by ``kwargs``; unknown names and bad values raise ValueError."""
    unknown = sorted(set(kwargs) - set(DEFAULTS))
    if unknown:
        raise ValueError(f"unknown keyword argument(s) {unknown}: expected some of {sorted(DEFAULTS)}")
    cfg = {**DEFAULTS, **kwargs}
    if cfg["action_mode"] not in ("force", "gain"):
        raise ValueError(f"action_mode = {cfg['action_mode']!r}: expected 'force' or 'gain'")
    if cfg["render_mode"] is not None and cfg["render_mode"] not in RENDER_MODES:
        raise ValueError(f"render_mode = {cfg['render_mode']!r}: expected None or one of {RENDER_MODES}")
    road = cfg["road"]
    if road is not None and not isinstance(road, (Road, RoadProfile)) and not _is_sampler(road):
        raise ValueError(f"road = {road!r}: expected a Road, a RoadProfile or a sampler with .sample(rng)")
    faults = cfg["faults"]
    if faults is not None and not isinstance(faults, (Fault, FaultSampler)) and not _is_sampler(faults):
        raise ValueError(
            f"faults = {faults!r}: expected a Fault, a FaultSampler or a sampler with .sample(rng)"
        )
    rand = cfg["randomisation"]
    if rand is not None and not isinstance(rand, DomainRandomisation):
        raise ValueError(f"randomisation = {rand!r}: expected None or a halfcar_gym.DomainRandomisation")
    if cfg["params"] is not None and not isinstance(cfg["params"], Mapping):
        raise ValueError(f"params = {cfg['params']!r}: expected a dict of parameter name to value")
    if cfg["reward_weights"] is not None and not isinstance(cfg["reward_weights"], Mapping):
        raise ValueError(
            f"reward_weights = {cfg['reward_weights']!r}: expected a dict of term name to weight"
        )
    if cfg["gain_law_params"] is not None and not isinstance(cfg["gain_law_params"], Mapping):
        raise ValueError(
            f"gain_law_params = {cfg['gain_law_params']!r}: expected a dict of sliding-law parameter "
            "name to value (keys of halfcar_gym.controller_defaults('fosmc'))"
        )
    cfg["control_period"] = _float("control_period", cfg["control_period"])
    cfg["dt"] = _float("dt", cfg["dt"])
    cfg["preview_spacing"] = _float("preview_spacing", cfg["preview_spacing"])
    cfg["max_episode_steps"] = _int("max_episode_steps", cfg["max_episode_steps"], 1)
    cfg["preview"] = _int("preview", cfg["preview"], 0, 64)
    if cfg["num_threads"] is not None:
        cfg["num_threads"] = _int("num_threads", cfg["num_threads"], 0, 1024)
    if cfg["k_max"] is not None:
        k = tuple(cfg["k_max"])
        if len(k) != 2:
            raise ValueError(
                f"k_max = {cfg['k_max']!r}: expected two numbers (heave m/s^(2+α), pitch rad/s^(2+α))"
            )
        cfg["k_max"] = (_float("k_max[0]", k[0]), _float("k_max[1]", k[1]))
    if cfg["residual_on"] is not None and not isinstance(cfg["residual_on"], str):
        raise ValueError(f"residual_on = {cfg['residual_on']!r}: expected None or a controller name")
    if cfg["gain_schedule"] not in GAIN_SCHEDULES:
        raise ValueError(
            f"gain_schedule = {cfg['gain_schedule']!r}: expected one of {list(GAIN_SCHEDULES)} (what gain "
            "mode's action schedules: the two switching gains, or those and the damper weight per corner)"
        )
    cfg["damper_cancel_max"] = _float("damper_cancel_max", cfg["damper_cancel_max"])
    cfg["residual_scale"] = _float("residual_scale", cfg["residual_scale"])
    cfg["action_scale"] = _float("action_scale", cfg["action_scale"])
    cfg["road_history"] = _int("road_history", cfg["road_history"], 0, 64)
    cfg["history"] = _int("history", cfg["history"], 0, 32)
    if cfg["observe"] not in OBSERVE_MODES:
        raise ValueError(f"observe = {cfg['observe']!r}: expected one of {list(OBSERVE_MODES)}")
    for name in ("observe_fault", "observe_force", "observe_diagnosis", "terminate_on_travel"):
        if not isinstance(cfg[name], (bool, np.bool_)):
            raise ValueError(f"{name} = {cfg[name]!r}: expected True or False")
    return cfg


class Engine:
    """``num_envs`` cars in one Rust batch, with the samplers and info conversion around it."""

    def __init__(self, num_envs: int, cfg: dict[str, Any], num_threads: int, autoreset: bool = True):
        self.num_envs = num_envs
        self.cfg = cfg
        road, faults = cfg["road"], cfg["faults"]
        self.road_sampler = road if road is not None and _is_sampler(road) else None
        self.fault_sampler = faults if faults is not None and _is_sampler(faults) else None
        native = faults if isinstance(faults, FaultSampler) else None
        self.core = _core.VecCore(
            num_envs,
            action_mode=cfg["action_mode"],
            road=None if self.road_sampler is not None else road,
            fault=faults if isinstance(faults, Fault) else None,
            params=None if cfg["params"] is None else dict(cfg["params"]),
            control_period=cfg["control_period"],
            dt=cfg["dt"],
            max_episode_steps=cfg["max_episode_steps"],
            reward_weights=None if cfg["reward_weights"] is None else dict(cfg["reward_weights"]),
            num_threads=num_threads,
            preview=cfg["preview"],
            preview_spacing=cfg["preview_spacing"],
            observe_fault=bool(cfg["observe_fault"]),
            observe_state=cfg["observe"] == "state",
            observe_force=bool(cfg["observe_force"]),
            observe_diagnosis=bool(cfg["observe_diagnosis"]),
            residual_on=cfg["residual_on"],
            residual_scale=cfg["residual_scale"],
            action_scale=cfg["action_scale"],
            road_history=cfg["road_history"],
            history=cfg["history"],
            terminate_on_travel=bool(cfg["terminate_on_travel"]),
            k_max=cfg["k_max"],
            gain_schedule=cfg["gain_schedule"],
            damper_cancel_max=cfg["damper_cancel_max"],
            gain_law_params=None if cfg["gain_law_params"] is None else dict(cfg["gain_law_params"]),
            autoreset=autoreset,
        )
        #: The native (Rust) fault sampler and domain randomisation, private copies.
        self.native_sampler: FaultSampler | None = None
        self.randomisation: DomainRandomisation | None = None
        self.set_fault_sampler(native)
        self.set_randomisation(cfg["randomisation"])
        self._derive()
        self.car_rngs: list[np.random.Generator] | None = None
        self.last_info: np.ndarray | None = None
        self.seeded = False

    #: Attributes computed from the core (never pickled: rebuilt on load).
    _DERIVED = (
        "obs_dim",
        "action_dim",
        "action_names",
        "obs_names",
        "layout",
        "indicators",
        "_action_shape",
        "_info_plan",
        "_info_fast",
        "info_keys",
    )

    def _derive(self) -> None:
        self.obs_dim = self.core.obs_dim
        self.obs_names = self.core.obs_names
        self.layout = self.core.info_layout()
        self.indicators = self.core.indicator_names()
        self.action_dim = self.core.action_dim
        self.action_names = ACTION_NAMES[self.core.action_mode if self.action_dim == 2 else "gains_damper"]
        self._action_shape = (self.num_envs, self.action_dim)
        self._info_plan = self._plan_info()
        self._info_fast = self._fast_info_plan()
        self.info_keys = frozenset(self._info_fast[0])

    def __getstate__(self) -> dict[str, Any]:
        return {k: v for k, v in self.__dict__.items() if k not in self._DERIVED}

    def __setstate__(self, d: dict[str, Any]) -> None:
        # What a pickle gives is checked, and what derives from the core is rebuilt from it, so
        # that a changed pickle is refused here or gives an engine consistent with its core.
        need = {"num_envs", "cfg", "core", "road_sampler", "fault_sampler", "native_sampler", "randomisation"}
        need |= {"car_rngs", "last_info", "seeded"}
        missing = sorted(need - set(d))
        if missing:
            raise ValueError(
                f"pickled halfcar_gym engine: missing attributes {missing} (the pickle is corrupt)"
            )
        if not isinstance(d["core"], _core.VecCore) or d["num_envs"] != d["core"].num_envs:
            raise ValueError(
                "pickled halfcar_gym engine: its core does not match its number of cars (corrupt)"
            )
        self.__dict__.update(d)
        self._derive()

    # ---- native samplers (drawn in Rust at each car's reset from its own stream) ---------------
    def set_fault_sampler(self, sampler: FaultSampler | None) -> None:
        if sampler is not None and not isinstance(sampler, FaultSampler):
            raise ValueError(f"sampler = {sampler!r}: expected None or a halfcar_gym.FaultSampler")
        if sampler is not None:
            self.fault_sampler = None  # replaces a Python fault sampler
        self.native_sampler = None if sampler is None else sampler.copy()
        self.core.set_fault_sampler(self.native_sampler)

    def set_fault_severity(self, severity: float) -> None:
        if self.native_sampler is None:
            raise ValueError(
                "set_fault_severity needs faults=halfcar_gym.FaultSampler(...) (or set_fault_sampler first)"
            )
        if isinstance(severity, bool) or not isinstance(severity, numbers.Real):
            raise ValueError(f"severity = {severity!r}: expected a number in [0, 1]")
        self.native_sampler.severity = float(severity)  # validates
        self.core.set_fault_sampler(self.native_sampler)

    def set_randomisation(self, randomisation: DomainRandomisation | None) -> None:
        if randomisation is not None and not isinstance(randomisation, DomainRandomisation):
            raise ValueError(
                f"randomisation = {randomisation!r}: expected None or a halfcar_gym.DomainRandomisation"
            )
        self.randomisation = None if randomisation is None else randomisation.copy()
        self.core.set_randomisation(self.randomisation)

    # ---- per-car samplers -------------------------------------------------------------------
    def _resample(self, i: int) -> None:
        assert self.car_rngs is not None
        if self.road_sampler is not None:
            self.core.set_road(i, _draw(self.road_sampler, self.car_rngs[i]))
        if self.fault_sampler is not None:
            self.core.set_fault(i, _draw(self.fault_sampler, self.car_rngs[i]))

    def check_reset(self, seed: Any, options: Any) -> tuple[int | None, dict[str, Any]]:
        """``(seed, options)`` of a reset, checked whole before anything changes: a bad seed,
        option, mask or per-car value raises ValueError/TypeError naming it and leaves the env
        (its generators, pending roads and faults included) as it was."""
        if options is not None and not isinstance(options, Mapping):
            raise TypeError(
                f"options = {options!r}: expected None or a dict with some of road, fault, reset_mask"
            )
        options = dict(options or {})
        unknown = sorted(set(options) - {"road", "fault", "faults", "reset_mask"})
        if unknown:
            raise ValueError(f"unknown reset option(s) {unknown}: expected some of road, fault, reset_mask")
        n = self.num_envs
        seed = self._check_seed(seed)
        mask = options.get("reset_mask")
        if mask is not None:
            mask = np.asarray(mask)
            if mask.shape != (n,) or mask.dtype != np.bool_:
                raise ValueError(
                    f"reset_mask must be a bool array of shape ({n},), got {mask.dtype} {mask.shape}"
                )
            options["reset_mask"] = mask
        for key, types, names in (
            ("road", (Road, RoadProfile), "a halfcar_gym.Road or RoadProfile"),
            ("fault", (Fault,), "a halfcar_gym.Fault"),
        ):
            value = options.get(key, options.get("faults") if key == "fault" else None)
            if value is None:
                continue
            if key == "fault" and self.native_sampler is not None:
                raise ValueError(
                    "options['fault'] cannot be combined with faults=FaultSampler (it draws the faults "
                    "at every reset): call set_fault_sampler(None) first"
                )
            per_car = list(value) if isinstance(value, (list, tuple)) else [value] * n
            if len(per_car) != n:
                raise ValueError(f"options[{key!r}] must be one value or a list of {n}, got {len(per_car)}")
            for i, v in enumerate(per_car):
                if not isinstance(v, types):
                    where = (
                        f"options[{key!r}][{i}]" if isinstance(value, (list, tuple)) else f"options[{key!r}]"
                    )
                    raise TypeError(f"{where} = {v!r}: expected {names}")
            options[key] = per_car
        options.pop("faults", None)  # its value is options["fault"] now
        return seed, options

    def _check_seed(self, seed: Any) -> int | list[int | None] | None:
        """A reset's seed: None, an int s (car i on s + i) or one seed per car (None: the car's
        own next seed), as Gymnasium's vector envs take it."""
        n = self.num_envs
        if seed is None or isinstance(seed, numbers.Integral):
            return None if seed is None else _int("seed", seed, 0, _SEED_LIMIT - n)
        if isinstance(seed, (str, bytes)) or not hasattr(seed, "__len__"):
            raise ValueError(f"seed = {seed!r}: expected None, an integer >= 0 or a list of {n} seeds")
        seeds = list(seed)
        if len(seeds) != n:
            raise ValueError(f"seed is a list of {len(seeds)}: expected one seed (or None) per car, {n}")
        return [None if s is None else _int(f"seed[{i}]", s, 0, _SEED_LIMIT - 1) for i, s in enumerate(seeds)]

    def reset(
        self,
        seed: int | Sequence[int | None] | None,
        options: Mapping[str, Any] | None,
        np_random: np.random.Generator,
    ) -> tuple[np.ndarray, np.ndarray]:
        seed, options = self.check_reset(seed, options)
        n = self.num_envs
        seeds = seed if isinstance(seed, list) else [None if seed is None else seed + i for i in range(n)]
        if not self.seeded and None in seeds:
            # A car that was never seeded and gets no seed: seed it from the env's generator.
            base = int(np_random.integers(0, 2**62))
            seeds = [base + i if s is None else s for i, s in enumerate(seeds)]
        mask = options.get("reset_mask")
        selected = range(n) if mask is None else np.flatnonzero(mask).tolist()
        if any(s is not None for s in seeds):
            self.seeded = True
            if self.car_rngs is None:
                self.car_rngs = [np.random.default_rng(s) for s in seeds]
            for i in selected:
                if seeds[i] is not None:
                    self.car_rngs[i] = np.random.default_rng(seeds[i])
        for key, setter in (("road", self.core.set_road), ("fault", self.core.set_fault)):
            per_car = options.get(key)
            if per_car is None:
                continue
            for i in selected:
                setter(i, per_car[i])
        for i in selected:
            if self.road_sampler is not None and options.get("road") is None:
                self._resample_one("road", i)
            if self.fault_sampler is not None and options.get("fault") is None:
                self._resample_one("fault", i)
        obs, info = self.core.reset(seed if isinstance(seed, int) else seeds, mask)
        self.last_info = info
        return obs, info

    def _resample_one(self, what: str, i: int) -> None:
        assert self.car_rngs is not None
        if what == "road":
            self.core.set_road(i, _draw(self.road_sampler, self.car_rngs[i]))
        else:
            self.core.set_fault(i, _draw(self.fault_sampler, self.car_rngs[i]))

    def step(
        self, actions: Any, resample: bool = True
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """One step of the core. With ``resample`` the Python road/fault samplers draw the next
        episode of each car that ended (for the autoreset that follows); without, the reset that
        the caller makes draws (``reset`` does)."""
        a = actions
        # Fast path: a float array of the right shape goes straight to Rust, which checks the
        # values (finite, naming the car) once. Anything else is converted here first.
        if type(a) is not np.ndarray or a.dtype not in _ACTION_DTYPES or a.shape != self._action_shape:
            a = self._convert_actions(a)
        obs, reward, terminated, truncated, info = self.core.step(a)
        self.last_info = info
        if resample and (self.road_sampler is not None or self.fault_sampler is not None):
            for i in np.flatnonzero(terminated | truncated).tolist():
                # Drawn now, used by the next-step autoreset (or the next reset).
                self._resample(i)
        return obs, reward, terminated, truncated, info

    def _convert_actions(self, actions: Any) -> np.ndarray:
        n, d = self.num_envs, self.action_dim
        if np.iscomplexobj(actions):
            raise TypeError(
                f"actions must be real numbers (float64 or float32) of shape ({n}, {d}), got complex values"
            )
        try:
            a = np.asarray(actions, dtype=np.float64)
        except (TypeError, ValueError) as e:
            raise ValueError(f"actions cannot be read as float64 numbers of shape ({n}, {d}): {e}") from e
        if a.shape == (d * n,) and n == 1:
            a = a.reshape(1, d)
        if a.shape != (n, d):
            raise ValueError(
                f"actions must have shape ({n}, {d}) (one row per car: {self.action_names}), got {a.shape}"
            )
        return a

    # ---- snapshots --------------------------------------------------------------------------
    def python_state(self) -> dict[str, Any]:
        """What lives on the Python side: the per-car numpy generators of the road/fault
        samplers, the samplers themselves (copied), the seeding flag and the last info."""
        return {
            "car_rngs": None if self.car_rngs is None else [g.bit_generator.state for g in self.car_rngs],
            "seeded": self.seeded,
            "last_info": None if self.last_info is None else self.last_info.copy(),
            "native_sampler": None if self.native_sampler is None else self.native_sampler.copy(),
            "randomisation": None if self.randomisation is None else self.randomisation.copy(),
            "road_sampler": copy.deepcopy(self.road_sampler),
            "fault_sampler": copy.deepcopy(self.fault_sampler),
        }

    def set_python_state(self, state: Mapping[str, Any]) -> Any:
        """Check ``state`` (of :meth:`python_state`) and return a function that applies it, so
        that a bad snapshot changes nothing."""
        missing = sorted({"car_rngs", "seeded", "last_info", "native_sampler", "randomisation"} - set(state))
        if missing:
            raise ValueError(f"env state: missing entries {missing} (not a snapshot of get_state())")
        rngs = None
        if state["car_rngs"] is not None:
            if len(state["car_rngs"]) != self.num_envs:
                raise ValueError(
                    f"env state: {len(state['car_rngs'])} car generators for an env of {self.num_envs} cars"
                )
            rngs = []
            for st in state["car_rngs"]:
                g = np.random.Generator(np.random.PCG64())
                try:
                    g.bit_generator.state = st
                except (TypeError, ValueError, KeyError) as e:
                    raise ValueError(f"env state: a car generator state that numpy refuses: {e}") from e
                rngs.append(g)
        native, rand = state["native_sampler"], state["randomisation"]
        if native is not None and not isinstance(native, FaultSampler):
            raise ValueError(f"env state: native_sampler = {native!r}: expected None or a FaultSampler")
        if rand is not None and not isinstance(rand, DomainRandomisation):
            raise ValueError(f"env state: randomisation = {rand!r}: expected None or a DomainRandomisation")
        last = state["last_info"]

        def apply() -> None:
            self.car_rngs = rngs
            self.seeded = bool(state["seeded"])
            self.last_info = None if last is None else np.array(last, dtype=np.float64)
            self.native_sampler = None if native is None else native.copy()
            self.randomisation = None if rand is None else rand.copy()
            if "road_sampler" in state:
                self.road_sampler = copy.deepcopy(state["road_sampler"])
            if "fault_sampler" in state:
                self.fault_sampler = copy.deepcopy(state["fault_sampler"])

        return apply

    def python_config(self) -> dict[str, str]:
        """What configures the env on the Python side (beside the Rust core's own arguments,
        which the core compares itself): the kinds of the Python road and fault samplers."""
        return {"road sampler": _describe(self.road_sampler), "fault sampler": _describe(self.fault_sampler)}

    # ---- info -------------------------------------------------------------------------------
    def _plan_info(self) -> list[tuple[str, int, int, int]]:
        """``(key, kind, start, stop)`` per info key: kind 0 a float column, 1 a float block,
        2 a bool column, 3 a bool block, 4 an int64 block."""
        plan: list[tuple[str, int, int, int]] = []
        for key, start, stop in self.layout:
            if key == "indicators":
                plan.extend((name, 0, start + k, start + k + 1) for k, name in enumerate(self.indicators))
            elif key in ("diverged", "travel_exceeded"):
                plan.append((key, 2, start, stop))
            elif key == "fault_kind":
                plan.append((key, 4, start, stop))
            elif key == "fault_active":
                plan.append((key, 3, start, stop))
            elif key == "t":
                plan.append((key, 0, start, stop))
            else:
                plan.append((key, 1, start, stop))
        return plan

    def _fast_info_plan(self) -> tuple[Any, ...]:
        """What ``info_dict`` of every car needs, precomputed: a dict of the keys in their order
        (to copy), the column range of the bool entries (converted once), one getter of every
        float view, one of every bool view of the converted range, the int64 entry, and the keys
        in the order the getters return their values."""
        plan = self._info_plan
        floats = [
            (key, (slice(None), start) if kind == 0 else (slice(None), slice(start, stop)))
            for key, kind, start, stop in plan
            if kind in (0, 1)
        ]
        bools = [(key, kind, start, stop) for key, kind, start, stop in plan if kind in (2, 3)]
        lo = min(start for _, _, start, _ in bools)
        hi = max(stop for _, _, _, stop in bools)
        bool_views = [
            (key, (slice(None), start - lo) if kind == 2 else (slice(None), slice(start - lo, stop - lo)))
            for key, kind, start, stop in bools
        ]
        ints = [(key, (slice(None), slice(start, stop))) for key, kind, start, stop in plan if kind == 4]
        # A getter of several indices returns a tuple (of one index, the bare item).
        if len(floats) < 2 or len(bool_views) < 2 or len(ints) != 1:
            raise RuntimeError(
                "halfcar_gym info layout: expected two or more float and bool entries and one int entry"
            )
        gathered = tuple(key for key, _ in floats + bool_views + ints)
        # Copying a dict of the keys in their order and updating its values is faster than
        # building one (no resizes), and keeps the keys' order whatever order the values come in.
        template = dict.fromkeys(key for key, *_ in plan)
        float_getter = operator.itemgetter(*(index for _, index in floats))
        bool_getter = operator.itemgetter(*(index for _, index in bool_views))
        return template, slice(lo, hi), float_getter, bool_getter, ints[0][1], gathered

    def info_dict(self, info: np.ndarray, row: int | None = None) -> dict[str, Any]:
        """Info of every car (``row=None``, arrays with a leading N axis) or of car ``row``.

        The arrays of every car are views of ``info`` (one fresh buffer per step, of which
        ``VecCore.step`` returns a copy), except the bool and int entries (converted; the core
        writes a flag as exactly 0.0 or 1.0). ``fault_kind`` codes index
        ``halfcar_gym.FAULT_KIND_NAMES``."""
        out: dict[str, Any] = {}
        if row is None:
            template, flag_cols, float_getter, bool_getter, int_index, keys = self._info_fast
            values = float_getter(info) + bool_getter(info[:, flag_cols].astype(bool))
            values += (info[int_index].astype(np.int64),)
            out = template.copy()
            out.update(zip(keys, values, strict=True))
            return out
        data = info[row]
        for key, kind, start, stop in self._info_plan:
            if kind == 0:
                out[key] = float(data[start])
            elif kind == 1:
                out[key] = data[start:stop].copy()
            elif kind == 2:
                out[key] = bool(data[start] > 0.5)
            elif kind == 3:
                out[key] = data[start:stop] > 0.5
            else:
                out[key] = data[start:stop].astype(np.int64)
        return out


def _describe(obj: Any) -> str:
    """A description of a sampler that is the same for equal samplers of two envs: its type and
    its repr, without memory addresses."""
    if obj is None:
        return "None"
    text = re.sub(r" at 0x[0-9a-fA-F]+", "", repr(obj))
    return f"{type(obj).__module__}.{type(obj).__qualname__}: {text}"


def _check_open(env: Any, what: str) -> None:
    if getattr(env, "_closed", False):
        raise ClosedEnvironmentError(
            f"{what}() on a closed {type(env).__name__}: close() released it; make a new environment"
        )


class Snapshots:
    """``get_state``/``set_state`` and pickling, shared by the single and the vector env.

    A state is a dict: ``version`` (:data:`ENV_STATE_VERSION`), ``env`` (the class name), ``core``
    (the Rust batch's bytes: cars, roads and their RNG positions, rear delay lines, previews,
    faults and samplers, controller memories of attached reference policies and residual base
    controllers, metrics, episode counters), ``engine`` (the Python samplers and their numpy
    generators), ``np_random`` and ``env_extra`` (the env's own flags). ``set_state`` restores it
    in place: the env (and every ``ReferencePolicy`` attached to it) then continues bit for bit as
    it did after ``get_state``."""

    _engine: Engine
    #: Attributes a pickle of the env must hold.
    _PICKLED: frozenset[str] = frozenset(
        {"_engine", "_closed", "action_space", "observation_space", "obs_names"}
    )

    def _extra_state(self) -> dict[str, Any]:
        return {}

    def _set_extra_state(self, extra: Mapping[str, Any]) -> None:
        pass

    def get_state(self) -> dict[str, Any]:
        """A snapshot of the whole state, to branch an episode with :meth:`set_state`."""
        _check_open(self, "get_state")
        rng = getattr(self, "_np_random", None)
        return {
            "kind": _STATE_KIND,
            "version": ENV_STATE_VERSION,
            "env": type(self).__name__,
            "config": self._config(),
            "core": self._engine.core.get_state(),
            "engine": self._engine.python_state(),
            "np_random": None
            if rng is None
            else (rng.bit_generator.state, getattr(self, "_np_random_seed", None)),
            "env_extra": self._extra_state(),
        }

    def set_state(self, state: Mapping[str, Any]) -> None:
        """Restore a snapshot of :meth:`get_state` taken from this env (same class, number of
        cars and observation layout). Anything else raises ValueError and changes nothing."""
        if not isinstance(state, Mapping) or state.get("kind") != _STATE_KIND:
            raise ValueError(f"state = {type(state).__name__}: expected a snapshot dict of get_state()")
        version = state.get("version")
        if version != ENV_STATE_VERSION:
            raise ValueError(
                f"env state version = {version!r}: expected {ENV_STATE_VERSION} (this release of "
                "halfcar_gym reads only its own snapshots; rebuild the env from its arguments instead)"
            )
        _check_open(self, "set_state")
        if state.get("env") != type(self).__name__:
            raise ValueError(f"env state of a {state.get('env')}: expected one of a {type(self).__name__}")
        theirs, ours = state.get("config"), self._config()
        if not isinstance(theirs, Mapping):
            raise ValueError("env state: 'config' missing or not a dict (not a snapshot of get_state())")
        core = state.get("core")
        if not isinstance(core, (bytes, bytearray)):
            raise ValueError("env state: 'core' must be the bytes of VecCore.get_state()")
        # The core checks its bytes (checksum) and its configuration first, naming each field
        # that differs; then the Python side's own settings.
        self._engine.core.check_state(bytes(core))
        differ = [
            f"{k}: {ours.get(k)!r} here, {theirs.get(k)!r} in the snapshot"
            for k in ours
            if k != "core fingerprint" and ours.get(k) != theirs.get(k)
        ]
        if differ:
            raise ValueError(
                "env state of a differently configured environment (" + "; ".join(differ) + "): restore "
                "snapshots into an environment built with the same arguments"
            )
        core = state.get("core")
        if not isinstance(core, (bytes, bytearray)):
            raise ValueError("env state: 'core' must be the bytes of VecCore.get_state()")
        apply = self._engine.set_python_state(state.get("engine") or {})
        rng = None
        if state.get("np_random") is not None:
            st, seed = state["np_random"]
            rng = np.random.Generator(np.random.PCG64())
            try:
                rng.bit_generator.state = st
            except (TypeError, ValueError, KeyError) as e:
                raise ValueError(f"env state: an np_random state that numpy refuses: {e}") from e
        self._engine.core.set_state(bytes(core))  # validates everything before changing anything
        apply()
        if rng is not None:
            self._np_random, self._np_random_seed = rng, seed
        self._set_extra_state(state.get("env_extra") or {})

    def _config(self) -> dict[str, Any]:
        """The configuration a snapshot must match: the core's fingerprint (the core names what
        differs itself), the Python samplers and the env's own settings."""
        return {
            "core fingerprint": int(self._engine.core.config_fingerprint),
            **self._engine.python_config(),
            **self._extra_config(),
        }

    def _extra_config(self) -> dict[str, Any]:
        return {}

    def __getstate__(self) -> dict[str, Any]:
        _check_open(self, "pickle")
        return {**self.__dict__, "_halfcar_state_version": ENV_STATE_VERSION}

    def __setstate__(self, d: dict[str, Any]) -> None:
        version = d.get("_halfcar_state_version")
        if version != ENV_STATE_VERSION:
            raise ValueError(
                f"pickled halfcar_gym env of state version {version!r}: this release reads version "
                f"{ENV_STATE_VERSION} only (rebuild the env from its arguments instead)"
            )
        d = dict(d)
        del d["_halfcar_state_version"]
        missing = sorted(self._PICKLED - set(d))
        if missing or not isinstance(d.get("_engine"), Engine):
            raise ValueError(
                f"pickled {type(self).__name__}: missing or wrong attributes {missing or ['_engine']} "
                "(the pickle is corrupt); rebuild the env from its arguments instead"
            )
        self.__dict__.update(d)


class SamplerControls:
    """Curriculum and randomisation controls shared by the single and the vector env (reachable
    through SB3's ``env_method``/``set_attr``). Changes reach each car at its next reset; the
    episodes under way are not altered and nothing is rebuilt."""

    _engine: Engine

    def set_fault_severity(self, severity: float) -> None:
        """Set the severity (in [0, 1]) of the ``FaultSampler`` the faults are drawn from."""
        self._engine.set_fault_severity(severity)

    def set_fault_sampler(self, sampler: FaultSampler | None) -> None:
        """Draw the faults from ``sampler`` (copied) from each car's next reset on; ``None``
        stops drawing (the cars keep their last faults until given others)."""
        self._engine.set_fault_sampler(sampler)

    def set_randomisation(self, randomisation: DomainRandomisation | None) -> None:
        """Draw parameters and road from ``randomisation`` (copied) from each car's next reset on."""
        self._engine.set_randomisation(randomisation)

    @property
    def fault_severity(self) -> float | None:
        """Severity of the fault sampler (None without one); settable, e.g. with SB3 ``set_attr``."""
        s = self._engine.native_sampler
        return None if s is None else s.severity

    @fault_severity.setter
    def fault_severity(self, severity: float) -> None:
        self._engine.set_fault_severity(severity)

    @property
    def fault_sampler(self) -> FaultSampler | None:
        """A copy of the fault sampler (None without one): edit it and pass it to ``set_fault_sampler``."""
        s = self._engine.native_sampler
        return None if s is None else s.copy()

    @property
    def randomisation(self) -> DomainRandomisation | None:
        """A copy of the domain randomisation (None without one)."""
        r = self._engine.randomisation
        return None if r is None else r.copy()
