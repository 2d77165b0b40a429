"""A side view of the half car drawn with numpy only: road, wheels, suspension springs and the
pitched body. Vertical motion is exaggerated (×4) so that millimetres are visible."""

from __future__ import annotations

import numpy as np

WIDTH, HEIGHT = 600, 300
_PX_PER_M = 180.0  # horizontal scale
_VERT = 4.0  # vertical exaggeration
_WHEEL_Y, _BODY_Y, _WHEEL_R = 70.0, 170.0, 28.0
_SKY, _ROAD, _WHEEL, _BODY, _SPRING = (
    (235, 242, 250),
    (90, 90, 90),
    (30, 30, 30),
    (200, 60, 50),
    (40, 110, 200),
)


def _grid() -> tuple[np.ndarray, np.ndarray]:
    ys, xs = np.mgrid[0:HEIGHT, 0:WIDTH]
    return xs.astype(np.float32), (HEIGHT - 1 - ys).astype(np.float32)  # y up


_XS, _YS = _grid()


def _polygon(img: np.ndarray, pts: np.ndarray, color: tuple[int, int, int]) -> None:
    """Fill a convex polygon given counter-clockwise in (x, y-up) pixel coordinates."""
    inside = np.ones((HEIGHT, WIDTH), dtype=bool)
    for (x0, y0), (x1, y1) in zip(pts, np.roll(pts, -1, axis=0), strict=True):
        inside &= (x1 - x0) * (_YS - y0) - (y1 - y0) * (_XS - x0) >= 0
    img[inside] = color


def _disc(img: np.ndarray, cx: float, cy: float, r: float, color: tuple[int, int, int]) -> None:
    img[(_XS - cx) ** 2 + (_YS - cy) ** 2 <= r * r] = color


def _line(
    img: np.ndarray, p0: tuple[float, float], p1: tuple[float, float], color, width: float = 2.0
) -> None:
    n = int(max(abs(p1[0] - p0[0]), abs(p1[1] - p0[1]))) + 2
    for t in np.linspace(0.0, 1.0, n):
        x, y = p0[0] + t * (p1[0] - p0[0]), p0[1] + t * (p1[1] - p0[1])
        xi, yi = int(round(x)), HEIGHT - 1 - int(round(y))
        w = int(width)
        img[max(yi - w, 0) : max(yi + w, 0), max(xi - w, 0) : max(xi + w, 0)] = color


def draw(state: np.ndarray, road: np.ndarray, a: float, b: float) -> np.ndarray:
    """An RGB frame (HEIGHT × WIDTH × 3, uint8) of the car in ``state`` (8 values, m, rad) over
    road heights ``road`` = (front, rear) in m, with axle distances ``a``, ``b`` (m)."""
    img = np.empty((HEIGHT, WIDTH, 3), dtype=np.uint8)
    img[:] = _SKY
    zs, phi, zu1, zu2 = (float(v) if np.isfinite(v) else 0.0 for v in state[:4])
    zg1, zg2 = (float(v) if np.isfinite(v) else 0.0 for v in road[:2])
    cx = WIDTH / 2
    xf, xr = cx + a * _PX_PER_M, cx - b * _PX_PER_M
    ground = _WHEEL_Y - _WHEEL_R
    # Road: the line through both contact points, drawn as a filled band.
    yf, yr = ground + _VERT * _PX_PER_M * zg1, ground + _VERT * _PX_PER_M * zg2
    slope = (yf - yr) / (xf - xr)
    y_left, y_right = yr + slope * (0 - xr), yr + slope * (WIDTH - 1 - xr)
    _polygon(img, np.array([[0, 0], [WIDTH - 1, 0], [WIDTH - 1, y_right], [0, y_left]]), _ROAD)
    # Wheels.
    wf, wr = _WHEEL_Y + _VERT * _PX_PER_M * zu1, _WHEEL_Y + _VERT * _PX_PER_M * zu2
    _disc(img, xf, wf, _WHEEL_R, _WHEEL)
    _disc(img, xr, wr, _WHEEL_R, _WHEEL)
    # Body corners (front at +a): zs1 = zs − aφ, zs2 = zs + bφ.
    bf = _BODY_Y + _VERT * _PX_PER_M * (zs - a * phi)
    br = _BODY_Y + _VERT * _PX_PER_M * (zs + b * phi)
    # Springs: zig-zags from wheel centre to body underside.
    for x, y0, y1 in ((xf, wf, bf), (xr, wr, br)):
        ys = np.linspace(y0, y1, 9)
        xs = x + np.array([0, -8, 8, -8, 8, -8, 8, -8, 0], dtype=float)
        for k in range(8):
            _line(img, (xs[k], ys[k]), (xs[k + 1], ys[k + 1]), _SPRING, 1.5)
    ext = 40.0
    left, right = xr - ext, xf + ext
    y_at = lambda x: br + (bf - br) * (x - xr) / (xf - xr)  # noqa: E731
    _polygon(
        img,
        np.array(
            [[left, y_at(left)], [right, y_at(right)], [right, y_at(right) + 45], [left, y_at(left) + 45]]
        ),
        _BODY,
    )
    return img
