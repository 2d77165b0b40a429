"""halfcar-gym: a nonlinear half-car active suspension with actuator faults.

The numerics live in the Rust extension ``halfcar_gym._core``; this package adds the Python
front: :func:`simulate`, roads, faults, and (later) the Gymnasium environments.
"""

from . import _registration  # noqa: F401  (registers halfcar_gym/HalfCar-v0)
from ._core import (
    INDICATORS,
    STATE_NAMES,
    Fault,
    Road,
    RoadProfile,
    default_params,
    linearize,
    modes,
    wk_gain,
)
from .simulation import SimulationResult, simulate

__all__ = [
    "INDICATORS",
    "STATE_NAMES",
    "Fault",
    "Road",
    "RoadProfile",
    "SimulationResult",
    "default_params",
    "linearize",
    "modes",
    "simulate",
    "wk_gain",
]
__version__ = "0.1.0"
