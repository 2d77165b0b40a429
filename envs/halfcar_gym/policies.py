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
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from .envs._engine import Engine
from .envs.half_car import HalfCarEnv

__all__ = ["RbfGainScheduler", "ReferencePolicy"]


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
        name: ``passive``, ``smc``, ``fosmc``, ``rbf_fosmc`` or ``rbf_fosmc_ftc`` in force mode;
            ``smc`` (only if the env law has ``alpha = 0``), ``fosmc`` or ``rbf_fosmc`` in gain mode.
        params: overrides of ``halfcar_gym.controller_defaults(name)``. In gain mode the sliding
            law is the env's (``gain_law_params``), so only ``gain_*``, ``rbf_*``, ``k_min``,
            ``k_max`` and ``ftc_*`` keys are accepted.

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
    (the networks' gain range; keep it within the env's ``k_max`` or the actions clip).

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
        super().__init__(env, "rbf_fosmc", params)
