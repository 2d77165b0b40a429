"""halfcar_gym.fractional: GL and Oustaloup against closed forms, and input validation."""

import math

import numpy as np
import pytest

from halfcar_gym import fractional
from halfcar_gym.fractional import gl, oustaloup


@pytest.mark.parametrize("alpha", [0.3, 0.5, 0.8])
def test_gl_power_law(alpha: float) -> None:
    # D^alpha t = t^(1 - alpha) / Gamma(2 - alpha); GL is first order in dt.
    dt = 1e-4
    t = np.arange(10_001) * dt
    y = gl(t, alpha, dt)
    exact = t ** (1 - alpha) / math.gamma(2 - alpha)
    window = t >= 0.1
    assert y.shape == t.shape and y.dtype == np.float64
    assert np.max(np.abs(y[window] / exact[window] - 1)) < 1e-3


def test_gl_half_derivative_of_sqrt_and_integral_of_one() -> None:
    dt = 1e-4
    t = np.arange(10_001) * dt
    d = gl(np.sqrt(t), 0.5, dt)
    assert abs(d[-1] / (math.sqrt(math.pi) / 2) - 1) < 1e-3
    # I^0.5 1 = t^0.5 / Gamma(1.5); a plain list is accepted too.
    i = gl([1.0] * len(t), -0.5, dt)
    assert abs(i[-1] / (1.0 / math.gamma(1.5)) - 1) < 1e-3


def test_gl_caputo_and_short_memory() -> None:
    dt = 1e-3
    x = np.full(2000, 3.0)
    assert np.all(np.abs(gl(x, 0.5, dt)) < 1e-9)
    rl = gl(x, 0.5, dt, caputo=False)
    assert abs(rl[-1] / (3.0 * 2.0**-0.5 / math.gamma(0.5)) - 1) < 1e-3
    t = np.arange(20_001) * dt
    s = np.sin(2 * t)
    full = gl(s, 0.5, dt)
    errors = [np.max(np.abs(gl(s, 0.5, dt, memory=m) - full)) for m in (500, 2000, 8000)]
    assert errors[0] > errors[1] > errors[2]
    assert errors[0] < (500 * dt) ** -0.5 / math.gamma(0.5)


@pytest.mark.parametrize("method", ["exact", "tustin"])
@pytest.mark.parametrize("alpha", [0.5, -0.5])
def test_oustaloup_on_a_sine(alpha: float, method: str) -> None:
    dt = 1e-3
    period = 625  # samples: omega ~ 10.05 rad/s, whole periods in the fit window
    omega = 2 * np.pi / (period * dt)
    t = np.arange(48 * period) * dt
    y = oustaloup(np.sin(omega * t), alpha, dt, method=method)
    tail, yt = t[-16 * period :], y[-16 * period :]
    a = 2 * np.mean(yt * np.sin(omega * tail))
    b = 2 * np.mean(yt * np.cos(omega * tail))
    assert abs(math.hypot(a, b) / omega**alpha - 1) < 0.01
    assert abs(math.degrees(math.atan2(b, a) - alpha * np.pi / 2)) < 1.0


def test_gl_and_oustaloup_agree_on_a_sine() -> None:
    dt = 1e-3
    t = np.arange(30_000) * dt
    x = np.sin(10 * t)
    diff = np.abs(gl(x, 0.5, dt) - oustaloup(x, 0.5, dt))[20_000:]
    assert np.max(diff) / 10**0.5 < 0.03


def test_empty_input_gives_empty_output() -> None:
    assert gl([], 0.5, 1e-3).shape == (0,)
    assert oustaloup(np.array([]), 0.5, 1e-3).shape == (0,)


@pytest.mark.parametrize(
    ("call", "field"),
    [
        (lambda: gl([0.0, math.nan, 1.0], 0.5, 1e-3), r"x\[1\]"),
        (lambda: gl([0.0, math.inf], 0.5, 1e-3), r"x\[1\]"),
        (lambda: gl([[0.0, 1.0]], 0.5, 1e-3), r"\bx\b.*1-D"),
        (lambda: gl(["a"], 0.5, 1e-3), r"\bx\b"),
        (lambda: gl([0.0, 1.0], 0.5, 0.0), r"\bdt\b"),
        (lambda: gl([0.0, 1.0], 0.5, -1e-3), r"\bdt\b"),
        (lambda: gl([0.0, 1.0], 2.5, 1e-3), r"\balpha\b.*\[-2, 2\]"),
        (lambda: gl([0.0, 1.0], 0.5, 1e-3, memory=0), r"\bmemory\b"),
        (lambda: oustaloup([0.0, math.nan], 0.5, 1e-3), r"x\[1\]"),
        (lambda: oustaloup([0.0, 1.0], 0.5, 0.0), r"\bdt\b"),
        (lambda: oustaloup([0.0, 1.0], 0.5, 1e-3, order=0), r"\border\b"),
        (lambda: oustaloup([0.0, 1.0], 0.5, 1e-3, order=-3), r"\border = -3\b"),
        (lambda: oustaloup([0.0, 1.0], 0.5, 1e-3, band=(1e4, 1e-3)), r"\bband\b"),
        (lambda: oustaloup([0.0, 1.0], 0.5, 1e-3, band=(0.0, 1e4)), r"\bband\b"),
        (lambda: oustaloup([0.0, 1.0], 0.5, 1e-3, band=(1.0,)), r"\bband\b"),
        (lambda: oustaloup([0.0, 1.0], 0.5, 1e-3, method="euler"), r"\bmethod\b.*exact.*tustin"),
        (lambda: oustaloup([0.0, 1.0], 1.0, 1e-3), r"\balpha\b.*\(-1, 1\)"),
    ],
)
def test_bad_input_raises_value_error_naming_the_field(call, field: str) -> None:
    with pytest.raises(ValueError, match=field):
        call()


def test_module_exports_and_docstrings() -> None:
    assert fractional.__all__ == ["gl", "oustaloup"]
    assert gl.__doc__ and "Grünwald" in gl.__doc__
    assert oustaloup.__doc__ and "Oustaloup" in oustaloup.__doc__
