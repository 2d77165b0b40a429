"""The plant against scipy's adaptive integrator on the equations written out here."""

import numpy as np
import pytest
from conftest import smooth_profile
from scipy.integrate import solve_ivp

import halfcar_gym as hg

DT = 1e-3
DURATION = 3.0


def reference(p: dict, front: np.ndarray, speed: float) -> dict[str, float]:
    """Half car per paper eq. 3-4 with restoring signs (paper-notes P1-P4), written independently
    in plain floats, on the same piecewise-linear road the plant sees."""
    delay = (p["a"] + p["b"]) / speed
    last = front.size - 2
    front = front.tolist()

    def road(t: float) -> tuple[float, float]:
        """Height and slope of the front profile at time t (held at its first sample before t = 0)."""
        if t < 0.0:
            return front[0], 0.0
        k = min(int(t / DT - 1e-9), last)
        slope = (front[k + 1] - front[k]) / DT
        return front[k] + slope * (t - k * DT), slope

    ms, inertia, a, b = p["body_mass"], p["pitch_inertia"], p["a"], p["b"]
    m1, m2 = p["unsprung_mass_front"], p["unsprung_mass_rear"]
    ks, ksn, cs, csn = p["ks_front"], p["ksn_front"], p["cs_front"], p["csn_front"]
    kt, ct = p["kt_front"], p["ct_front"]
    assert all(p[k + "_front"] == p[k + "_rear"] for k in ("ks", "ksn", "cs", "csn", "kt", "ct"))

    def evaluate(t: float, x) -> tuple[list[float], list[float]]:
        zs, phi, zu1, zu2, vs, om, vu1, vu2 = x
        d1, d2 = zs - a * phi - zu1, zs + b * phi - zu2
        r1, r2 = vs - a * om - vu1, vs + b * om - vu2
        f1 = -(ks * d1 + ksn * d1**3) - (cs * r1 + csn * r1 * abs(r1))
        f2 = -(ks * d2 + ksn * d2**3) - (cs * r2 + csn * r2 * abs(r2))
        (g1, v1), (g2, v2) = road(t), road(t - delay)
        t1, t2 = kt * (g1 - zu1) + ct * (v1 - vu1), kt * (g2 - zu2) + ct * (v2 - vu2)
        dx = [
            vs,
            om,
            vu1,
            vu2,
            (f1 + f2) / ms,
            (-a * f1 + b * f2) / inertia,
            (-f1 + t1) / m1,
            (-f2 + t2) / m2,
        ]
        return dx, [dx[4], dx[5], d1, d2, t1, t2]

    # Integrate sample interval by sample interval: inside each the road is a straight line, the
    # right-hand side is smooth and the adaptive step is free to grow.
    x = np.zeros(8)
    states = []
    for k in range(int(round(DURATION / DT))):
        sol = solve_ivp(lambda t, x: evaluate(t, x)[0], (k * DT, (k + 1) * DT), x, method="DOP853",
                        rtol=1e-10, atol=1e-13)  # fmt: skip
        assert sol.success
        x = sol.y[:, -1]
        states.append(((k + 1) * DT, x))
    # The plant reports the road slope of the step just finished, hence t - 1e-12.
    samples = np.array([evaluate(t - 1e-12, x)[1] for t, x in states])
    rms = np.sqrt(np.mean(samples**2, axis=0))
    return dict(zip(hg.INDICATORS, rms.tolist(), strict=True))


def test_plant_matches_scipy_within_half_percent(params):
    speed = 60 / 3.6
    front = smooth_profile(DURATION + 0.5)
    road = hg.RoadProfile(front, DT, speed_mps=speed)
    ours = hg.simulate("passive", duration=DURATION, dt=DT, road=road, record=False).metrics
    ref = reference(params, front, speed)
    for key in hg.INDICATORS:
        assert ours[key] == pytest.approx(ref[key], rel=5e-3), key
