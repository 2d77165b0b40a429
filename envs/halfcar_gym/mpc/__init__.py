"""A nonlinear model-predictive reference controller (needs the ``mpc`` extra: CasADi).

:class:`NonlinearMPC` solves, every control period, a receding-horizon optimal control problem on
the true nonlinear half car and the env's own reward, with ``lqr``'s information (privileged: the
plant state and the front road over the wheelbase) and ``lqr``'s value function as terminal cost.
"""

from .controller import MAX_HORIZON_S, NonlinearMPC

__all__ = ["MAX_HORIZON_S", "NonlinearMPC"]
