"""Fractional-order operators on sampled signals (paper eqs. 18-20, note C5).

Two discretisations of ``D^alpha`` (a derivative for ``alpha > 0``, an integral for ``alpha < 0``),
both running in Rust with the GIL released:

* :func:`gl` -- Grünwald–Letnikov with the short-memory principle, first order in ``dt``;
  Caputo form by default.
* :func:`oustaloup` -- Oustaloup's recursive approximation of ``s^alpha``: ``2N + 1`` first-order
  sections fitted over a frequency band, run as a discrete filter.

Both take any 1-D sequence of finite floats and return a float64 array of the same length;
bad input raises ``ValueError`` naming the field and its allowed range.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from . import _core

__all__ = ["gl", "oustaloup"]


def gl(
    x: Sequence[float] | npt.ArrayLike,
    alpha: float,
    dt: float,
    memory: int | None = None,
    caputo: bool = True,
) -> npt.NDArray[np.float64]:
    """Grünwald–Letnikov fractional derivative or integral of ``x``.

    ``y[k] = dt**-alpha * sum_{j < L} w_j x[k - j]`` with ``w_0 = 1``,
    ``w_j = (1 - (alpha + 1) / j) w_{j-1}``. First order in ``dt`` at fixed ``t > 0``.

    Args:
        x: samples ``x[k] = x(k dt)``, from ``t = 0``.
        alpha: order in ``[-2, 2]``; ``> 0`` derivative, ``< 0`` integral, ``0`` identity.
        dt: sample period in s, ``> 0``.
        memory: short-memory length ``L`` in samples (``>= 1``); the truncation error is bounded by
            ``sup|x - x[0]| (L dt)**-alpha / |Gamma(1 - alpha)|`` for ``0 < alpha < 1``.
            ``None`` (default) keeps the full memory, ``L = len(x)``.
        caputo: apply the derivative to ``x - x[0]`` (Caputo form). Ignored for integrals, where
            Caputo and Riemann–Liouville agree; for ``1 < alpha <= 2`` only ``x[0]`` is removed.

    Returns:
        ``D^alpha x`` at the sample times, same length as ``x``.
    """
    return _core.gl(x, alpha, dt, memory, caputo)


def oustaloup(
    x: Sequence[float] | npt.ArrayLike,
    alpha: float,
    dt: float,
    order: int = 5,
    band: tuple[float, float] = (1e-3, 1e4),
    method: str = "exact",
) -> npt.NDArray[np.float64]:
    """Oustaloup recursive approximation of ``s**alpha`` applied to ``x``, from rest.

    ``G(s) = K prod_{k=-N..N} (s + w'_k) / (s + w_k)`` with
    ``w'_k = wb (wh/wb)**((k + N + (1 - alpha)/2) / (2N + 1))``,
    ``w_k = wb (wh/wb)**((k + N + (1 + alpha)/2) / (2N + 1))`` and ``K = wh**alpha``.
    It follows ``(jw)**alpha`` (gain ``w**alpha``, phase ``alpha pi / 2``) about a decade inside
    the band, and the discrete filter only well below Nyquist ``pi / dt``.

    Args:
        x: samples ``x[k] = x(k dt)``; the input is taken as 0 before ``t = 0``.
        alpha: order in ``(-1, 1)``; ``> 0`` derivative, ``< 0`` integral.
        dt: sample period in s, ``> 0``.
        order: N in ``[1, 50]``; the filter has ``2N + 1`` sections.
        band: ``(wb, wh)`` in rad/s, ``0 < wb < wh``; keep ``wh >= 1e4`` for the suspension.
        method: ``"exact"`` (matched pole-zero, best magnitude) or ``"tustin"`` (bilinear, best phase).

    Returns:
        The filtered signal, same length as ``x``.
    """
    try:
        lo, hi = band
    except (TypeError, ValueError):
        raise ValueError(f"band must be a pair (wb, wh) in rad/s, got {band!r}") from None
    return _core.oustaloup(x, alpha, dt, order, (float(lo), float(hi)), method)
