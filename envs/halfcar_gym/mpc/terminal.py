"""The terminal cost of :class:`NonlinearMPC`: the value function of ``lqr``, the optimum of the
linearised car, over the plant state and the front road's register.

``lqr`` is the exact optimum of the linear car under the env's reward with the road modelled as
the ISO 8608 first-order process. Its value is ``zᵀ P z`` (plus a constant) over
``z = [x; ρ]``, ``ρᵢ`` the front road ``i`` plant steps ago; ``P`` solves the Riccati equation of
the lifted model that ``halfcar_gym.lqr_design(..., dense=True)`` builds. With this terminal cost,
a road forecast by its expected value and the same model, a finite horizon gives the same first
command as the infinite one (certainty equivalence): on the linear car, unsaturated, the MPC is
``lqr``; on the nonlinear car it differs only where the nonlinearity acts within the horizon.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from .._core import lqr_design


@dataclass(frozen=True)
class TerminalCost:
    """``V(x, ρ) = xᵀ pxx x + 2 xᵀ pxr ρ`` (the ``ρ``-only part is constant for the MPC)."""

    pxx: np.ndarray  # (8, 8)
    pxr: np.ndarray  # (8, M)
    #: Front-road decay per plant step of the road model (``exp(−2π n00 v dt)``).
    road_decay: float
    delay_steps: int
    delay_frac: float

    @property
    def register_len(self) -> int:
        return self.pxr.shape[1]


def terminal_cost(
    params: Mapping[str, float | str],
    weights: Mapping[str, float],
    speed_mps: float,
    control_period: float,
    dt: float,
) -> TerminalCost:
    """The value function of ``lqr`` for a car of ``params`` at ``speed_mps`` under the reward
    ``weights``, control period and plant step ``dt`` (s)."""
    from scipy.linalg import solve_discrete_are

    controller = {
        "lqr_speed_mps": float(speed_mps),
        **{f"lqr_weight_{k}": float(v) for k, v in weights.items()},
    }
    d = lqr_design(control_period, dict(params), controller, dt=dt, dense=True)
    p = solve_discrete_are(d["a"], d["b"], d["q"], d["r"], s=d["n"])
    p = 0.5 * (p + p.T)
    # The Rust design solves the plant block on its own: the two must agree.
    err = np.abs(p[:8, :8] - d["pxx"]).max() / max(np.abs(d["pxx"]).max(), 1e-300)
    if not np.isfinite(p).all() or err > 1e-6:
        raise RuntimeError(
            f"lqr value function: the dense Riccati solution disagrees with the design ({err:.1e})"
        )
    return TerminalCost(
        pxx=p[:8, :8].copy(),
        pxr=p[:8, 8:].copy(),
        road_decay=float(d["road_decay"]),
        delay_steps=int(d["delay_steps"]),
        delay_frac=float(d["delay_frac"]),
    )
