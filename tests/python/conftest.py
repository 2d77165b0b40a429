"""Shared fixtures for the pytest suite."""

import numpy as np
import pytest

import halfcar_gym as hg


@pytest.fixture(scope="session")
def params() -> dict:
    return hg.default_params()


def smooth_profile(duration: float, dt: float = 1e-3) -> np.ndarray:
    """A smooth test road: three sines between 0.7 and 9 Hz, a few mm high."""
    t = np.arange(0.0, duration + dt / 2, dt)
    return (
        0.004 * np.sin(2 * np.pi * 0.7 * t)
        + 0.002 * np.sin(2 * np.pi * 3.1 * t + 1.0)
        + 0.0008 * np.sin(2 * np.pi * 9.0 * t + 2.0)
    )
