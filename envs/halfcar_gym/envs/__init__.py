"""Gymnasium environments: :class:`HalfCarEnv` (single) and :class:`HalfCarVectorEnv` (native
Rust vector env), both registered as ``halfcar_gym/HalfCar-v0``."""

from ._engine import RoadSampler
from .half_car import HalfCarEnv
from .vector import HalfCarVectorEnv

__all__ = ["HalfCarEnv", "HalfCarVectorEnv", "RoadSampler"]
