"""The nonlinear half car and the env's reward as CasADi expressions: what :class:`NonlinearMPC`
optimises over.

The equations are the plant's (``src/model/plant.rs``): cubic springs, quadratic dampers
(``v|v|``, or ``v²`` with ``damper_law = "literal"``), linear tires, ideal actuators (the command,
clipped to the force limit, is the force). One control period is ``substeps`` classical RK4 steps
with the road linear in time over each (as the env integrates it at its plant step); the period's
cost is the mean over the substeps of the env's reward terms at each substep's end (body and pitch
acceleration, deflections over the travel limit, dynamic tire loads over the static loads, effort
over the force limit), so with ``substeps`` = plant steps per period it is the env's reward up to
the RK4 error and the env's cap on each term (100, never reached by a controlled car).

Everything that differs between cars (parameters, road, weights) is an input of the functions,
so one compiled solver serves every car.
"""

from __future__ import annotations

from collections.abc import Mapping

import casadi as ca
import numpy as np

#: The car parameters the equations read, in the order of :func:`car_vector`.
CAR_FIELDS: tuple[str, ...] = (
    "a",
    "b",
    "body_mass",
    "pitch_inertia",
    "unsprung_mass_front",
    "unsprung_mass_rear",
    "ks_front",
    "ks_rear",
    "ksn_front",
    "ksn_rear",
    "cs_front",
    "cs_rear",
    "csn_front",
    "csn_rear",
    "kt_front",
    "kt_rear",
    "ct_front",
    "ct_rear",
    "signed_damper",
)
#: The cost inputs, in the order of :func:`cost_vector`: the reward weights of the five terms,
#: the travel limit (m), the static tire loads front and rear (N) and the force limit (N).
COST_FIELDS: tuple[str, ...] = (
    "body_acc",
    "pitch_acc",
    "deflection",
    "tire_load",
    "effort",
    "travel_limit",
    "static_load_front",
    "static_load_rear",
    "force_limit",
)
#: Plant states (``info["state"]``'s order): heave, pitch, wheel heights, and their rates.
STATE_DIM = 8


def car_vector(params: Mapping[str, float | str]) -> np.ndarray:
    """The car inputs of the model from a parameter dict (``default_params()``'s keys)."""
    values = [float(params[k]) for k in CAR_FIELDS[:-1]]
    return np.array([*values, 1.0 if params.get("damper_law", "signed") == "signed" else 0.0])


def static_tire_load(params: Mapping[str, float | str]) -> tuple[float, float]:
    """Static tire loads front and rear, N (``Params::static_tire_load``)."""
    a, b, g = float(params["a"]), float(params["b"]), float(params["gravity"])
    m = float(params["body_mass"])
    return (
        (m * b / (a + b) + float(params["unsprung_mass_front"])) * g,
        (m * a / (a + b) + float(params["unsprung_mass_rear"])) * g,
    )


def cost_vector(params: Mapping[str, float | str], weights: Mapping[str, float]) -> np.ndarray:
    """The cost inputs of the model: ``weights`` (the env's reward weights) and the car's limits."""
    front, rear = static_tire_load(params)
    w = [float(weights[k]) for k in COST_FIELDS[:5]]
    return np.array([*w, float(params["travel_limit"]), front, rear, float(params["force_limit"])])


def _derivative(x, zg, vg, u, c):
    """State derivative, body and pitch accelerations, deflections and tire loads."""
    a, b, ms, ip, mu1, mu2 = c[0], c[1], c[2], c[3], c[4], c[5]
    ks, ksn, cs, csn = (c[6], c[7]), (c[8], c[9]), (c[10], c[11]), (c[12], c[13])
    kt, ct = (c[14], c[15]), (c[16], c[17])
    signed = c[18]
    zs = (x[0] - a * x[1], x[0] + b * x[1])
    vs = (x[4] - a * x[5], x[4] + b * x[5])
    d = (zs[0] - x[2], zs[1] - x[3])
    dd = (vs[0] - x[6], vs[1] - x[7])
    f, tire = [], []
    for i in range(2):
        q = dd[i] * (signed * ca.fabs(dd[i]) + (1 - signed) * dd[i])
        fp = -(ks[i] * d[i] + ksn[i] * d[i] ** 3) - (cs[i] * dd[i] + csn[i] * q)
        f.append(fp + u[i])
        tire.append(kt[i] * (zg[i] - x[2 + i]) + ct[i] * (vg[i] - x[6 + i]))
    body_acc = (f[0] + f[1]) / ms
    pitch_acc = (-a * f[0] + b * f[1]) / ip
    wheel_acc = ((-f[0] + tire[0]) / mu1, (-f[1] + tire[1]) / mu2)
    dx = ca.vertcat(x[4], x[5], x[6], x[7], body_acc, pitch_acc, wheel_acc[0], wheel_acc[1])
    return dx, body_acc, pitch_acc, d, tire


def period_function(substeps: int) -> ca.Function:
    """``F(x, u, front, rear, car, weights, period) -> (x_next, stage_cost)``: one control period of
    ``period`` s under command ``u`` (N, held), ``substeps`` RK4 steps over road heights
    ``front`` and ``rear`` (m) at the ``substeps + 1`` step boundaries."""
    x0 = ca.SX.sym("x", STATE_DIM)
    u = ca.SX.sym("u", 2)
    front = ca.SX.sym("front", substeps + 1)
    rear = ca.SX.sym("rear", substeps + 1)
    c = ca.SX.sym("car", len(CAR_FIELDS))
    w = ca.SX.sym("weights", len(COST_FIELDS))
    period = ca.SX.sym("period")
    h = period / substeps
    effort = (u[0] / w[8]) ** 2 + (u[1] / w[8]) ** 2
    x, total = x0, 0
    for j in range(substeps):
        z0 = (front[j], rear[j])
        z1 = (front[j + 1], rear[j + 1])
        vg = ((z1[0] - z0[0]) / h, (z1[1] - z0[1]) / h)
        zh = ((z0[0] + z1[0]) / 2, (z0[1] + z1[1]) / 2)
        k1 = _derivative(x, z0, vg, u, c)[0]
        k2 = _derivative(x + h / 2 * k1, zh, vg, u, c)[0]
        k3 = _derivative(x + h / 2 * k2, zh, vg, u, c)[0]
        k4 = _derivative(x + h * k3, z1, vg, u, c)[0]
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        _, body_acc, pitch_acc, d, tire = _derivative(x, z1, vg, u, c)
        total += (
            w[0] * body_acc**2
            + w[1] * pitch_acc**2
            + w[2] * ((d[0] / w[5]) ** 2 + (d[1] / w[5]) ** 2)
            + w[3] * ((tire[0] / w[6]) ** 2 + (tire[1] / w[7]) ** 2)
            + w[4] * effort
        )
    return ca.Function(
        "period",
        [x0, u, front, rear, c, w, period],
        [x, total / substeps],
        ["x", "u", "front", "rear", "car", "weights", "period"],
        ["x_next", "stage_cost"],
    )
