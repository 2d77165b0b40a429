"""Reference policies: the controllers of the paper driving the environment like a learned agent.

:class:`ReferencePolicy` runs one controller of ``halfcar_gym.CONTROLLER_NAMES`` per car, in
Rust, against the car's privileged state, and answers SB3-style
``predict(obs, state, episode_start, deterministic) -> (actions, state)``. It works on the
native vector env (``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")``), the
single env (``gymnasium.make``), the SB3 adapter (:func:`halfcar_gym.sb3.to_sb3`) and wrappers of
them (it unwraps to the Rust batch; the observation it is given is not used).

* Force mode: the action is the controller's command divided by the force limit, clipped to
  [-1, 1] (the env's own saturation), so ``ReferencePolicy(env, "smc")`` driving a force-mode env
  reproduces ``simulate("smc", control_period=...)`` on the same road and seed.
* Gain mode: the action is the pair of switching gains ``K`` the controller used, as
  ``2 K / k_max - 1`` clipped to [-1, 1]; the env's own FOSMC law (``gain_law_params``) turns them
  into forces. :class:`RbfGainScheduler` is the paper's RBF scheduler in this form, so "learned
  gain scheduling vs RBF gain scheduling" is a swap of policy on the same env.

A controller is reset whenever its car starts a new episode (reset or autoreset), read from the
env itself (``episode_start`` is accepted and not needed). Call ``predict`` once per step, with
the observation the env just returned: asking twice before stepping returns the same actions.
A car whose episode has just ended (its next step is an autoreset) gets zeros.

:class:`~halfcar_gym.mpc.NonlinearMPC` (the ``mpc`` extra), the nonlinear model-predictive
reference, is reachable here too (``halfcar_gym.policies.NonlinearMPC``).

Two simple baselines read only the observation (no env needed, any number of cars):
:class:`SkyhookPolicy` (force mode: skyhook dampers at the two body corners) and
:class:`ConstantGainPolicy` (gain mode: the same switching gains all the time). Both carry
``env_kwargs = {"action_mode": ...}`` so :func:`halfcar_gym.evaluate.evaluate` builds the env in
their mode.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ._core import default_params
from .envs._engine import Engine
from .envs.half_car import HalfCarEnv

__all__ = ["ConstantGainPolicy", "NonlinearMPC", "RbfGainScheduler", "ReferencePolicy", "SkyhookPolicy"]  # noqa: F822


def __getattr__(name: str) -> Any:
    # The nonlinear MPC needs CasADi (the mpc extra): imported when first asked for.
    if name == "NonlinearMPC":
        from .mpc import NonlinearMPC

        return NonlinearMPC
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _engine_of(env: Any) -> tuple[Engine, bool]:
    """The Rust engine under ``env`` and whether ``env`` is a single (non-vector) env."""
    seen: list[Any] = []
    obj = env
    while obj is not None and not any(obj is s for s in seen) and len(seen) < 64:
        seen.append(obj)
        engine = getattr(obj, "_engine", None)
        if isinstance(engine, Engine):
            return engine, isinstance(obj, HalfCarEnv)
        # Gymnasium wrappers (.env / .unwrapped), SB3 VecEnvWrapper and our adapter (.venv).
        nxt = None
        for attr in ("venv", "env", "unwrapped"):
            try:
                cand = getattr(obj, attr, None)
            except AttributeError:
                cand = None
            if cand is not None and not any(cand is s for s in seen):
                nxt = cand
                break
        obj = nxt
    raise ValueError(
        f"env = {type(env).__name__}: expected a halfcar_gym environment (gymnasium.make / make_vec "
        "of halfcar_gym/HalfCar-v0, halfcar_gym.sb3.to_sb3, or a wrapper of them)"
    )


class ReferencePolicy:
    """Controller ``name`` of ``halfcar_gym.CONTROLLER_NAMES`` run on every car of ``env``.

    Args:
        env: a halfcar_gym environment (single, native vector, SB3 adapter, or a wrapper).
        name: any of ``halfcar_gym.CONTROLLER_NAMES`` in force mode; ``smc`` (only if the env
            law has ``alpha = 0``), ``fosmc``, ``rbf_fosmc`` or, with
            ``gain_schedule="gains_damper"``, ``fosmc_lqr_damper`` (the damper weights track
            ``lqr``'s force; privileged) or ``fosmc_lqr_fault_aware_damper`` (they track
            ``lqr_fault_aware``'s; also told the faults) or ``fosmc_lqg_ftc_damper`` (they track
            ``lqg_ftc``'s; sensors only) in gain mode.
        params: overrides of ``halfcar_gym.controller_defaults(name)``. In gain mode the sliding
            law is the env's (``gain_law_params``), so only ``gain_*``, ``rbf_*``, ``k_min``,
            ``k_max``, ``ftc_*`` and ``lqr_*`` keys are accepted.

    Raises ValueError naming the bad name or key.
    """

    def __init__(self, env: Any, name: str = "rbf_fosmc", params: Mapping[str, Any] | None = None):
        if not isinstance(name, str):
            raise ValueError(f"name = {name!r}: expected a controller name (str)")
        if params is not None and not isinstance(params, Mapping):
            raise ValueError(f"params = {params!r}: expected a dict of parameter name to value")
        self._engine, self._single = _engine_of(env)
        core = self._engine.core
        self.name = name
        self.action_mode: str = core.action_mode
        self.num_envs: int = core.num_envs
        self._core = core
        self._id: int | None = core.attach_reference(name, None if params is None else dict(params))

    def predict(
        self,
        observation: Any = None,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """The actions for the coming control period and ``state`` unchanged.

        Actions are float32, shape ``(num_envs, 2)`` (``(2,)`` for a single env). ``observation``,
        ``episode_start`` and ``deterministic`` are accepted for SB3 compatibility and unused:
        the controllers read the privileged state and see episode starts in the env itself.
        """
        if self._id is None:
            raise ValueError("predict() on a closed ReferencePolicy")
        actions = self._core.reference_actions(self._id)
        return (actions[0] if self._single else actions), state

    def diagnosis(self) -> dict[str, np.ndarray] | None:
        """The fault diagnosis behind the last :meth:`predict`, for a controller that diagnoses
        faults (``lqg_ftc``; ``None`` for the others): ``alarm`` (bool), ``kind`` (int codes of
        ``halfcar_gym.FAULT_KIND_NAMES``), ``effectiveness`` and ``bias_n`` (the estimated force
        offset, N; a stuck actuator's force), each ``(num_envs, 2)`` front and rear (``(2,)`` for
        a single env): the per-step output :func:`halfcar_gym.fdi.score` takes."""
        if self._id is None:
            raise ValueError("diagnosis() on a closed ReferencePolicy")
        out = self._core.reference_diagnosis(self._id)
        if out is None or not self._single:
            return out
        return {key: value[0] for key, value in out.items()}

    def close(self) -> None:
        """Free the per-car controllers (the policy cannot predict afterwards)."""
        if self._id is not None:
            self._core.release_reference(self._id)
            self._id = None

    def __repr__(self) -> str:
        return (
            f"{type(self).__name__}(name={self.name!r}, action_mode={self.action_mode!r}, "
            f"num_envs={self.num_envs})"
        )


class RbfGainScheduler(ReferencePolicy):
    """The paper's RBF gain scheduler (of ``rbf_fosmc``) as a gain-mode policy.

    Each car's RBF networks learn online from the env law's sliding variables, exactly as inside
    ``simulate("rbf_fosmc")``, and their gains are the action (``2 K / k_max - 1``). ``params``
    may override ``gain_*`` (the networks' starting gains), ``rbf_*``, ``k_min`` and ``k_max``
    (the networks' gain range; default the smaller of the env's ``k_max``, its band, so that the
    networks never adapt past what the env applies: ``simulate("rbf_fosmc", controller_params=
    {"k_max": ...})`` with that value is the same controller). In a ``gain_schedule=
    "gains_damper"`` env the damper-weight actions hold the env law's own ``damper_cancel``: the
    paper's update law adapts reaching gains from ``S·Ṡ`` and has nothing to say about a damper
    weight.

    Raises ValueError unless ``env`` is in ``action_mode="gain"``.
    """

    def __init__(self, env: Any, params: Mapping[str, Any] | None = None):
        engine, _ = _engine_of(env)
        if engine.core.action_mode != "gain":
            raise ValueError(
                f"RbfGainScheduler needs an env with action_mode='gain', got "
                f"action_mode={engine.core.action_mode!r} (use ReferencePolicy(env, 'rbf_fosmc') in "
                "force mode)"
            )
        own = dict(params or {})
        # The networks' gain range is the env's band: gains beyond it would only be clipped by
        # the env while the networks' adaptation winds up past what is applied.
        own.setdefault("k_max", min(engine.core.k_max))
        super().__init__(env, "rbf_fosmc", own)


#: Observation scales of heave velocity (m/s) and pitch rate (rad/s), entries 0 and 1 of every
#: halfcar_gym observation.
_RATE_SCALE = 0.2


class SkyhookPolicy:
    """Skyhook damping from the observation alone, for a force-mode env (any observation layout
    of halfcar_gym: it reads entries 0 and 1).

    The body corner velocities ``ż_front = ż − a φ̇`` and ``ż_rear = ż + b φ̇`` come from the
    heave velocity ``ż = 0.2 obs[0]`` (m/s) and the pitch rate ``φ̇ = 0.2 obs[1]`` (rad/s); each
    actuator pushes against its corner's absolute velocity, ``u_i = −c_sky ż_i`` (N), and the
    action is ``u / force_limit`` clipped to [-1, 1]. ``a``, ``b`` and ``force_limit`` come from
    :func:`halfcar_gym.default_params` with ``params`` overrides.

    Default ``c_sky`` (N·s/m): the smallest mean episode cost (mean −reward per control period,
    the benchmark env's reward ``BENCHMARK_KWARGS["reward_weights"]``) of a grid on the benchmark
    env (``halfcar_gym._registration.BENCHMARK_ENV_ID``: control every 10 ms, 5 s, ISO 8608
    class B at 60 km/h, healthy) over seeds 900..903 (disjoint from the benchmark's suite seeds);
    ``c_sky = 0`` is the passive car. The cost is flat from 2000 to 3000 (at 2 ms too: 0.9473 at
    2500)::

        .venv/bin/python -c "from halfcar_gym.benchmark import skyhook_grid; skyhook_grid()"
        c_sky         0    500   1000   1500   2000   2500   3000   4000   6000   8000
        cost     1.0754 1.0052 0.9714 0.9554 0.9492 0.9489 0.9523 0.9657 1.0049 1.0506
        body_acc 0.6310 0.6147 0.6057 0.6006 0.5978 0.5964 0.5959 0.5968 0.6017 0.6084

    Skyhook only adds damping to the body's absolute motion and cannot remove what the passive
    damper transmits from the wheels: at its best here it lowers the cost by 12 % and body
    acceleration by 7 % against passive (more damping lowers body acceleration a little more but
    costs deflection and tire load).

    Args:
        c_sky: skyhook damping per corner, N·s/m (>= 0).
        params: overrides of ``default_params()`` (``a``, ``b``, ``force_limit``).
    """

    DEFAULT_C_SKY = 2500.0

    def __init__(self, c_sky: float = DEFAULT_C_SKY, params: Mapping[str, Any] | None = None):
        c = float(c_sky)
        if not np.isfinite(c) or c < 0:
            raise ValueError(f"c_sky = {c_sky!r}: expected a finite number >= 0 (N·s/m)")
        p = {**default_params(), **dict(params or {})}
        self.c_sky = c
        self.a, self.b, self.force_limit = float(p["a"]), float(p["b"]), float(p["force_limit"])
        self.name = "skyhook"

    @property
    def env_kwargs(self) -> dict[str, Any]:
        """``{"action_mode": "force"}``: what :func:`halfcar_gym.evaluate.evaluate` builds the env with."""
        return {"action_mode": "force"}

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """float32 actions ``(..., 2)`` for observations ``(..., D)`` and ``state`` unchanged."""
        obs = np.asarray(observation, dtype=np.float64)
        if obs.ndim < 1 or obs.shape[-1] < 2:
            raise ValueError(f"observation shape {obs.shape}: expected (..., D) with D >= 2")
        heave = _RATE_SCALE * obs[..., 0]
        pitch = _RATE_SCALE * obs[..., 1]
        corners = np.stack([heave - self.a * pitch, heave + self.b * pitch], axis=-1)
        actions = np.clip(-self.c_sky * corners / self.force_limit, -1.0, 1.0)
        return actions.astype(np.float32), state

    def __repr__(self) -> str:
        return f"SkyhookPolicy(c_sky={self.c_sky:g})"


def _gain_env_kwargs(actions: int) -> dict[str, Any]:
    """The gain-mode env of a policy with 2 actions (the gains) or 4 (and the damper weights)."""
    if actions == 4:
        return {"action_mode": "gain", "gain_schedule": "gains_damper"}
    return {"action_mode": "gain"}


class ConstantGainPolicy:
    """The same gain-mode action for every car and step: ``(a_heave, a_pitch)`` in [-1, 1]², the
    switching gains ``k = (a + 1)/2 · k_max`` of the env's sliding law held constant, or with
    four values ``(a_heave, a_pitch, a_damper_front, a_damper_rear)`` for an env of
    ``gain_schedule="gains_damper"`` (damper weights ``c = (a + 1)/2 · damper_cancel_max``).

    Raises ValueError unless ``gains`` is two or four finite numbers in [-1, 1]."""

    def __init__(self, gains: Sequence[float] = (0.0, 0.0)):
        g = np.asarray(gains, dtype=np.float64)
        if g.shape not in ((2,), (4,)) or not np.all(np.isfinite(g)) or np.any(np.abs(g) > 1.0):
            raise ValueError(
                f"gains = {gains!r}: expected two numbers (heave, pitch) or four (heave, pitch, damper "
                "front, damper rear), each in [-1, 1]"
            )
        self.gains = tuple(float(v) for v in g)
        self._action = g.astype(np.float32)
        self.name = "const_gain(" + ", ".join(f"{v:+.2f}" for v in self.gains) + ")"

    @property
    def env_kwargs(self) -> dict[str, Any]:
        """What :func:`halfcar_gym.evaluate.evaluate` builds the env with: ``{"action_mode":
        "gain"}``, and ``"gain_schedule": "gains_damper"`` for four values."""
        return _gain_env_kwargs(len(self.gains))

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """float32 actions: ``(A,)`` for one observation ``(D,)``, ``(N, A)`` for ``(N, D)``."""
        obs = np.asarray(observation)
        if obs.ndim <= 1:
            return self._action.copy(), state
        return np.tile(self._action, (*obs.shape[:-1], 1)), state

    def __repr__(self) -> str:
        return "ConstantGainPolicy(gains=(" + ", ".join(f"{v:g}" for v in self.gains) + "))"


class FeatureGainSchedule:
    """A causal state-feedback gain schedule of gain mode: ``a = clip(W · [1, f / scale], -1, 1)``,
    per car and step, over the observation features :data:`FEATURES` (the sliding surfaces'
    magnitudes and reaching products, the body rates) divided by ``scales``. ``weights`` is
    ``(A, 1 + len(FEATURES))`` for A = 2 (``gain_schedule="gains"``) or 4 (``"gains_damper"``);
    its first column alone is a constant action (:class:`ConstantGainPolicy`). It reads only the
    observation of the gain env (default layout, no extra observation options).

    Raises ValueError on a weight matrix of the wrong shape or non-finite entries, or scales that
    are not positive."""

    #: Observation features the schedule reads, ``|x|`` or a product of two observations.
    FEATURES: tuple[str, ...] = (
        "|s_heave|",
        "|s_pitch|",
        "s_heave*s_dot_heave",
        "s_pitch*s_dot_pitch",
        "|heave_rate|",
        "|pitch_rate|",
    )
    #: Where the features' observations sit in the gain env's observation (``obs_names``).
    _INDEX = {
        "heave_rate": 0,
        "pitch_rate": 1,
        "s_heave": 12,
        "s_pitch": 13,
        "s_dot_heave": 14,
        "s_dot_pitch": 15,
    }

    def __init__(self, weights: Any, scales: Sequence[float]):
        w = np.asarray(weights, dtype=np.float64)
        f = len(self.FEATURES)
        if w.ndim != 2 or w.shape[0] not in (2, 4) or w.shape[1] != 1 + f or not np.all(np.isfinite(w)):
            raise ValueError(
                f"weights: shape {w.shape}, expected (2 or 4, {1 + f}) finite values "
                f"(a bias and one weight per feature of {list(self.FEATURES)})"
            )
        s = np.asarray(scales, dtype=np.float64)
        if s.shape != (f,) or not np.all(np.isfinite(s) & (s > 0)):
            raise ValueError(f"scales = {scales!r}: expected {f} positive numbers, one per feature")
        self.weights, self.scales = w, s
        self.name = f"feature_gain_schedule({w.shape[0]} actions)"

    @property
    def env_kwargs(self) -> dict[str, Any]:
        """``{"action_mode": "gain"}``, with ``"gain_schedule": "gains_damper"`` for 4 actions."""
        return _gain_env_kwargs(self.weights.shape[0])

    @classmethod
    def features(cls, observation: np.ndarray) -> np.ndarray:
        """The raw features :data:`FEATURES` of observations ``(N, D)``: ``(N, F)``."""
        o = np.asarray(observation, dtype=np.float64)
        i = cls._INDEX
        return np.stack(
            [
                np.abs(o[:, i["s_heave"]]),
                np.abs(o[:, i["s_pitch"]]),
                o[:, i["s_heave"]] * o[:, i["s_dot_heave"]],
                o[:, i["s_pitch"]] * o[:, i["s_dot_pitch"]],
                np.abs(o[:, i["heave_rate"]]),
                np.abs(o[:, i["pitch_rate"]]),
            ],
            axis=1,
        )

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """float32 actions: ``(A,)`` for one observation ``(D,)``, ``(N, A)`` for ``(N, D)``."""
        obs = np.asarray(observation)
        one = obs.ndim == 1
        f = self.features(obs[None, :] if one else obs) / self.scales
        a = np.clip(self.weights[:, 0] + f @ self.weights[:, 1:].T, -1.0, 1.0).astype(np.float32)
        return (a[0] if one else a), state

    def __repr__(self) -> str:
        return f"FeatureGainSchedule(weights={self.weights.tolist()}, scales={self.scales.tolist()})"
