"""halfcar-gym: a nonlinear half-car active suspension with actuator faults.

The numerics live in the Rust extension ``halfcar_gym._core``; this package adds the Python
front: :func:`simulate`, roads, faults, the reference controllers, and the Gymnasium
environment ``halfcar_gym/HalfCar-v0`` (registered on import).
"""

from . import _registration  # noqa: F401  (registers halfcar_gym/HalfCar-v0)
from ._core import (
    CONTROLLER_NAMES,
    INDICATORS,
    STATE_NAMES,
    Fault,
    Road,
    RoadProfile,
    controller_defaults,
    default_params,
    linearize,
    modes,
    wk_gain,
)
from .simulation import SimulationResult, simulate

__all__ = [
    "CONTROLLER_NAMES",
    "INDICATORS",
    "STATE_NAMES",
    "Fault",
    "Road",
    "RoadProfile",
    "SimulationResult",
    "controller_defaults",
    "default_params",
    "linearize",
    "modes",
    "simulate",
    "wk_gain",
]
__version__ = "0.1.0"
