"""The single half-car environment (``halfcar_gym/HalfCar-v0`` with ``gymnasium.make``)."""

from __future__ import annotations

import dataclasses
import numbers
import sys
from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.envs.registration import EnvSpec
from gymnasium.error import ResetNeeded

from . import render as _render
from ._engine import RENDER_MODES, Engine, SamplerControls, Snapshots, _check_open, check_kwargs

OBS_CLIP = 10.0


class HalfCarEnv(Snapshots, SamplerControls, gym.Env[np.ndarray, np.ndarray]):
    """
    ## Description

    A nonlinear half car (body heave and pitch, two wheels, cubic springs, quadratic dampers,
    tires) drives over a road with two active suspension actuators, front and rear, that may be
    faulty. The agent commands the actuators every control period (default 10 ms = 10 RK4 plant
    steps of 1 ms) to keep the ride comfortable (low body and pitch acceleration) without hitting
    the bump stops or unloading the tires. The simulation runs in Rust; the vector form
    (``gymnasium.make_vec``) steps thousands of cars in one call.

    ## Action Space

    ``Box(-1, 1, (A,), float32)``, A = 2 (4 with ``gain_schedule="gains_damper"``); values outside [-1, 1] are clipped.

    | `action_mode` | Meaning |
    |---|---|
    | `"force"` (default) | commanded forces `a · force_limit` N (default ±3 kN) per actuator |
    | `"gain"` | switching gains `k = (a + 1)/2 · k_max` of the fractional-order sliding-mode law (FOSMC, α = 0.3 by default, tuned by `gain_law_params`) run inside Rust every period: heave surface (m/s^(2+α)) and pitch surface (rad/s^(2+α)); `k_max` defaults to the law's stable band at the control period, `Φ (0.5 − ε T) / T` (2.4 at 10 ms, 12.4 at 2 ms: docs/api.md, "Gain mode") |
    | `"gain"`, `gain_schedule="gains_damper"` | 4 values: the two gains, then the equivalent control's damper weight front and rear, `c = (a + 1)/2 · damper_cancel_max` (the fraction of each passive damper force the law cancels) |

    ## Observation Space

    ``Box(-10, 10, (D,), float32)``: sensor readings divided by a scale, clipped to ±10
    (non-finite values read 0). Names are in ``env.obs_names``.

    | Index | Observation | Unit | Scale |
    |---|---|---|---|
    | 0 | body heave velocity | m/s | 0.2 |
    | 1 | pitch rate | rad/s | 0.2 |
    | 2, 3 | suspension deflection front, rear | m | travel limit (0.1) |
    | 4, 5 | deflection rate front, rear | m/s | 0.5 |
    | 6, 7 | wheel velocity front, rear | m/s | 1 |
    | 8 | body heave acceleration | m/s² | 2 |
    | 9 | pitch acceleration | rad/s² | 1 |
    | 10, 11 | last applied action (clipped) | – | 1 |
    | gain mode: next 4 | sliding variables S_heave, S_pitch, Ṡ_heave, Ṡ_pitch of the law's last command (*) | m/s^(1+α), rad/s^(1+α), m/s^(2+α), rad/s^(2+α) | 0.05, 0.05, 2, 2 |
    | `gain_schedule="gains_damper"`: next 2 | last applied damper-weight actions front, rear (clipped) | – | 1 |
    | `preview=K`: next K | road height j·`preview_spacing` ahead of the front wheel minus the height under it (j = 1..K) | m | 0.05 |
    | `observe_fault=True`: next 2 | actuator effectiveness front, rear (1 healthy, 0 dead) | – | 1 |
    | `observe="state"`: next 3 | tire deflection front, rear; road height rear minus front (privileged) | m | 0.01, 0.01, 0.05 |
    | `residual_on=name`: next 2 | the base controller's forces of the last period | N | `residual_scale · force_limit` |
    | `residual_on=name`, gain mode: next A (the action dimension) instead | the base scheduler's action of the last period | – | 1 |
    | `observe_force=True`: next 2 | delivered actuator forces at the end of the period (after faults; a load cell) | N | 0.1 · force_limit |
    | `observe_diagnosis=True`: next 6 | the reference fault detector's alarm front, rear (0/1), estimated effectiveness front, rear, estimated force offset front, rear (from the sensors and the commands: not privileged; :mod:`halfcar_gym.fdi`) | –, –, N | 1, 1, 0.1 · force_limit |
    | `road_history=K`: next K | front road height j·(a+b)/(v K) s ago minus the height under the front wheel now, j = 1..K (privileged: what the rear wheel is about to drive over, what `lqr` uses) | m | 0.05 |
    | `history=H`: last H × all the above | the observation of each of the H previous control periods, newest first (the reset observation before the first) | – | – |

    (*) In gain mode S and Ṡ are those the law computed at the start of the control period that
    just ran (zeros after a reset; Ṡ by finite difference over the period): what the RBF gain
    scheduler of ``rbf_fosmc`` learns from (see ``halfcar_gym.policies.RbfGainScheduler``).

    ## Rewards

    ``r = −(w_body_acc·c1 + w_pitch_acc·c2 + w_deflection·c3 + w_tire_load·c4 + w_effort·c5)``,
    each ``c`` the mean over the period's plant steps of a normalised square (capped at 100):
    ``(z̈s / 1 m/s²)²``, ``(φ̈ / 1 rad/s²)²``, ``Σ (dᵢ / travel_limit)²``, ``Σ (Fᵢ / static tire loadᵢ)²``,
    ``Σ (uᵢ / force_limit)²``. Default weights: body_acc 1, pitch_acc 0.5, deflection 1,
    tire_load 0.5, effort 0.01. On termination the reward also gets
    ``−termination · (max_episode_steps − steps)`` (default termination weight 5), so that ending
    an episode early never pays. A passive car on the default road earns about −1 per step.

    ## Starting State

    At rest in static equilibrium at the start of the road; the road realisation follows the seed.

    ## Episode End

    1. Termination: a suspension goes beyond its travel limit (±0.1 m; disable with
       ``terminate_on_travel=False``) — ``info["travel_exceeded"]``.
    2. Termination: the state diverges (non-finite, |pitch| > 1 rad, a rate beyond 100, or a
       wheel more than 1 m from the road) — ``info["diverged"]``.
    3. Truncation: ``max_episode_steps`` control periods (default 1000 = 10 s); with
       ``gymnasium.make(id, max_episode_steps=N)`` the env takes N as its own limit.

    ``step`` before ``reset`` or after the episode ended raises ``gymnasium.error.ResetNeeded``;
    after ``close()`` every call raises ``gymnasium.error.ClosedEnvironmentError``.

    ## Info

    ``body_acc`` (m/s²), ``pitch_acc`` (rad/s²), ``defl_front``, ``defl_rear`` (m),
    ``tire_load_front``, ``tire_load_rear`` (N): the six indicators at the end of the step;
    ``fault_effectiveness`` (2,); privileged ``state`` (8,, see ``halfcar_gym.STATE_NAMES``),
    ``force`` (delivered, N), ``road`` (heights, m), ``t`` (s), ``diverged``, ``travel_exceeded``;
    ``fault_kind`` (2, int: index into ``halfcar_gym.FAULT_KIND_NAMES`` = none, gain, bias, stuck,
    dead, intermittent, drift), ``fault_onset`` (2, s; 0 when healthy), ``fault_active`` (2, bool:
    a fault whose onset has passed; whether an intermittent fault acts right now shows in
    ``fault_effectiveness``), ``episode_rms`` (6, the RMS of the six indicators since the reset in
    ``halfcar_gym.INDICATORS`` order: on the last step of an episode, its summary); the fault
    labels ``fault_bias_n`` (2, N: a bias fault's extra force while it acts, else 0) and
    ``fault_stuck_force_n`` (2, N: the force a stuck actuator froze at, else 0), the ground truth
    of the fault-diagnosis task (:mod:`halfcar_gym.fdi`).

    ## Arguments

    ```python
    >>> import gymnasium as gym, halfcar_gym
    >>> env = gym.make("halfcar_gym/HalfCar-v0", action_mode="gain", road=halfcar_gym.Road.iso8608("C", 20.0))
    >>> obs, info = env.reset(seed=0, options={"fault": halfcar_gym.Fault.gain(0.5, 0.5)})
    ```

    | Parameter | Type | Default | Description |
    |---|---|---|---|
    | `action_mode` | str | `"force"` | `"force"` or `"gain"` |
    | `road` | Road, RoadProfile or sampler | ISO 8608 B at 60 km/h | a sampler has `.sample(rng)` (e.g. `RoadSampler`) and is drawn every episode |
    | `faults` | Fault, FaultSampler or sampler | healthy | actuator faults, fixed or drawn every episode; a `halfcar_gym.FaultSampler` draws in Rust from each car's own stream (reproducible whatever N and threads), its severity changeable between episodes (`set_fault_severity`, `fault_severity`, `set_fault_sampler`) |
    | `randomisation` | DomainRandomisation | None | road class and speed, masses, inertia, stiffnesses, damping and force limit drawn per car and episode in Rust (`set_randomisation`) |
    | `params` | dict | Table 1 | overrides of `halfcar_gym.default_params()` |
    | `control_period` | float | 0.01 | s, a whole multiple of `dt` |
    | `dt` | float | 0.001 | plant (RK4) step, s |
    | `max_episode_steps` | int | 1000 | control periods before truncation |
    | `reward_weights` | dict | see Rewards | `body_acc`, `pitch_acc`, `deflection`, `tire_load`, `effort`, `termination` |
    | `preview` | int | 0 | road preview points (0-64) |
    | `preview_spacing` | float | 0.5 | m between preview points |
    | `observe_fault` | bool | False | add the actuator effectiveness to the observation |
    | `observe_diagnosis` | bool | False | add the reference fault detector's alarm and estimates (from the sensors; :mod:`halfcar_gym.fdi`) |
    | `observe` | str | `"sensors"` | `"state"` adds the tire deflections and road slope (the whole state, privileged) |
    | `residual_on` | str | None | force mode: the action is a residual force on this controller's (e.g. `"lqr"`); gain mode: a residual on this scheduler's action (`"fosmc"`, `"rbf_fosmc"`, `"fosmc_lqr_damper"` with `gain_schedule="gains_damper"`), the applied action its action plus `a · residual_scale`, clipped |
    | `residual_scale` | float | 0.25 | residual per unit action: force, as a fraction of the force limit (force mode); action units (gain mode) |
    | `action_scale` | float | 1.0 | force mode without `residual_on`: force per unit action, fraction of the force limit, (0, 1] |
    | `road_history` | int | 0 | points of the front road's recent history observed (0-64, privileged) |
    | `history` | int | 0 | previous observation frames appended (0-32), natively (frame stacking) |
    | `terminate_on_travel` | bool | True | end the episode at the bump stop |
    | `k_max` | (float, float) or None | None | largest gains in gain mode (m/s^(2+α), rad/s^(2+α)); None: the law's stable band at the control period |
    | `gain_schedule` | str | `"gains"` | what gain mode's action schedules: `"gains"` (2 values) or `"gains_damper"` (4: gains, then damper weight front, rear) |
    | `damper_cancel_max` | float | 1.0 | largest scheduled damper weight of `"gains_damper"`, (0, 1] |
    | `gain_law_params` | dict | `fosmc` defaults | gain mode's sliding law: keys of `halfcar_gym.controller_defaults("fosmc")` except `gain_*`, `rbf_*`, `k_min`, `k_max`, `ftc_*` |
    | `num_threads` | int | all cores | vector env only (ignored here) |
    | `render_mode` | str | None | `"rgb_array"` |

    ``reset(options=...)`` takes ``road`` and ``fault`` (applied from this reset on; ``fault`` not with
    a ``FaultSampler``). The draws of episode k of a car seeded s are
    ``FaultSampler.draw(s, k)`` and ``DomainRandomisation.draw(s, k)`` (k = 0 the seeded reset).

    ## Snapshots

    ``copy.deepcopy(env)`` and ``pickle`` copy the whole state (plant, road and its random stream,
    faults, samplers, controller memories, metrics, counters): the copy continues bit for bit like
    the original. ``s = env.unwrapped.get_state()`` / ``env.unwrapped.set_state(s)`` branch an
    episode in place; snapshots are versioned and checksummed, and carry the configuration: another
    version, changed bytes or the snapshot of a differently configured env raise ValueError
    (naming what differs) and change nothing.

    ## Version History
    * v0: initial version (with fault samplers, domain randomisation and the fault/episode info;
      later `observe="state"` and `residual_on`, defaults unchanged).
    * `halfcar_gym/HalfCarBench-v0`, `halfcar_gym/HalfCarGainBench-v0`: this env with the
      benchmark's settings (`halfcar_gym._registration.BENCHMARK_KWARGS`: 10 ms, 5 s episodes,
      no termination at the bump stop, balanced reward; docs/api.md).
    """  # noqa: E501 (tables)

    metadata = {"render_modes": RENDER_MODES, "render_fps": 100}
    _spec: EnvSpec | None = None
    _PICKLED = Snapshots._PICKLED | {"_needs_reset", "_kwargs"}

    def __init__(self, **kwargs: Any):
        cfg = check_kwargs(kwargs)
        self._kwargs = dict(kwargs)
        # No autoreset in the core: an episode that ended needs reset() (ResetNeeded otherwise),
        # and the Python samplers draw once per episode, at the reset (as SyncVectorEnv does).
        self._engine = Engine(1, cfg, num_threads=1, autoreset=False)
        self._needs_reset = True
        self._closed = False
        self.render_mode = cfg["render_mode"]
        self.metadata = {**self.metadata, "render_fps": int(round(1.0 / cfg["control_period"]))}
        self.obs_names = list(self._engine.obs_names)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(self._engine.action_dim,), dtype=np.float32)
        self.observation_space = spaces.Box(
            -OBS_CLIP, OBS_CLIP, shape=(self._engine.obs_dim,), dtype=np.float32
        )
        self._params = {**_default_geometry(), **(cfg["params"] or {})}

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        _check_open(self, "reset")
        if seed is not None and not isinstance(seed, numbers.Integral):
            raise ValueError(f"seed = {seed!r}: expected None or an integer >= 0")
        # Seed and options are checked whole before anything (np_random included) changes.
        self._engine.check_reset(seed, options)
        super().reset(seed=seed)
        obs, info = self._engine.reset(seed, options, self.np_random)
        self._needs_reset = False
        return obs[0], self._engine.info_dict(info, 0)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        _check_open(self, "step")
        if self._needs_reset:
            raise ResetNeeded(
                "Cannot call step() before reset(), nor after the episode ended (terminated or "
                "truncated): call reset() first"
            )
        d, names = self._engine.action_dim, self._engine.action_names
        if np.iscomplexobj(action):
            raise TypeError(f"action of car 0 must be {d} real numbers ({names}), got complex values")
        try:
            a = np.asarray(action, dtype=np.float64)
        except (TypeError, ValueError) as e:
            raise ValueError(f"action of car 0 cannot be read as {d} float64 numbers: {e}") from e
        if a.shape != (d,):
            raise ValueError(f"action of car 0 must have shape ({d},) ({names}), got {a.shape}")
        obs, reward, terminated, truncated, info = self._engine.step(a.reshape(1, d), resample=False)
        self._needs_reset = bool(terminated[0] or truncated[0])
        return (
            obs[0],
            float(reward[0]),
            bool(terminated[0]),
            bool(truncated[0]),
            self._engine.info_dict(info, 0),
        )

    def close(self) -> None:
        """Release the car: every later ``step``, ``reset``, ``get_state``, ``set_state`` or
        pickle raises ``gymnasium.error.ClosedEnvironmentError``. Closing twice is harmless."""
        self._closed = True

    def _extra_state(self) -> dict[str, Any]:
        return {"needs_reset": self._needs_reset}

    def _set_extra_state(self, extra: Mapping[str, Any]) -> None:
        self._needs_reset = bool(extra.get("needs_reset", False))

    @property
    def spec(self) -> EnvSpec | None:
        """The ``EnvSpec`` that made this env (``gymnasium.make`` sets it)."""
        return self._spec

    @spec.setter
    def spec(self, value: EnvSpec | None) -> None:
        # gymnasium.make(id, max_episode_steps=n) wraps the env in TimeLimit(n) but builds it
        # with the registered kwargs (its own counter at 1000): the two limits then disagree and
        # the termination penalty counts from the wrong end. make() assigns the spec right after
        # building the env, with its max_episode_steps argument in the calling frame: the env
        # takes it over here, so that it is the env make_vec(id, max_episode_steps=n) builds.
        n = _make_max_episode_steps()
        if n is not None and n != self._engine.cfg["max_episode_steps"]:
            self._reconfigure(max_episode_steps=n)
            if value is not None:
                value = dataclasses.replace(value, kwargs={**value.kwargs, "max_episode_steps": n})
        self._spec = value

    def _reconfigure(self, **changes: Any) -> None:
        """Rebuild the env (before its first reset) with ``changes`` to its arguments."""
        spec = getattr(self, "_spec", None)
        HalfCarEnv.__init__(self, **{**self._kwargs, **changes})
        self._spec = spec

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' to make()")
            return None
        _check_open(self, "render")
        if self._engine.last_info is None:
            raise ResetNeeded("Cannot call render() before reset()")
        p = self._params
        row = self._engine.last_info[0]
        return _render.draw_info(row, self._engine.layout, p["a"], p["b"], p["force_limit"])


def _make_max_episode_steps() -> int | None:
    """The ``max_episode_steps`` argument of the ``gymnasium.make`` call that is assigning the
    spec right now (None when it is not make, or the argument is None or -1)."""
    frame = sys._getframe(2)  # the caller of the spec setter
    for _ in range(3):
        if frame is None:
            break
        if (
            frame.f_code.co_name == "make"
            and frame.f_globals.get("__name__") == "gymnasium.envs.registration"
        ):
            n = frame.f_locals.get("max_episode_steps")
            if isinstance(n, (int, np.integer)) and not isinstance(n, bool) and n >= 1:
                return int(n)
            return None
        frame = frame.f_back
    return None


def _default_geometry() -> dict[str, float]:
    """What the picture needs of the default parameters: the axle distances (m), the force limit (N)."""
    from .._core import default_params

    p = default_params()
    return {"a": p["a"], "b": p["b"], "force_limit": p["force_limit"]}
