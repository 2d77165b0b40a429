""":class:`NonlinearMPC`: a receding-horizon optimal controller on the true nonlinear half car
and the env's own reward, privileged like ``lqr``.

Each control period and car it solves, with CasADi and IPOPT (multiple shooting, exact
Hessian, warm-started from the previous period's solution shifted by one period),

    min Σₖ ℓ(xₖ, uₖ) + V(x_H, ρ_H)   s.t.  xₖ₊₁ = F(xₖ, uₖ, road),  |uₖ| ≤ force limit,

``ℓ`` the env's reward terms over the period (:mod:`.model`), ``F`` the nonlinear car over the
period, ``V`` the value function of ``lqr`` (:mod:`.terminal`), and applies ``u₀``. What it is
told (privileged, as ``lqr``): the plant state and the front road's heights over the last
wheelbase delay, which the rear wheel will drive over; the front road ahead is forecast by its
expected value under the ISO 8608 model (``lqr``'s road model), so it has no preview. It is not
told the faults. Ideal actuators (``actuator_tau = 0``, no slew limit) only.

When a solve fails (IPOPT does not converge, or a non-finite result) the car gets ``lqr``'s
command for that period and :attr:`NonlinearMPC.stats` counts it; ``predict`` never raises for
a solver failure and never returns NaN.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._core import controller_defaults
from ..policies import ReferencePolicy, _engine_of
from . import model
from .terminal import TerminalCost, terminal_cost

#: Longest horizon, s.
MAX_HORIZON_S = 2.0
#: Most IPOPT iterations a solve may be given.
MAX_ITERATIONS = 1000
#: State scales of the decision variables (m, rad, m/s, rad/s): the NLP sees x / scale.
STATE_SCALE = np.array([0.02, 0.01, 0.02, 0.02, 0.2, 0.1, 1.0, 1.0])


def _positive(name: str, value: Any, upper: float) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {value!r}: expected a number in (0, {upper}]") from None
    if not (math.isfinite(v) and 0.0 < v <= upper):
        raise ValueError(f"{name} = {value!r}: expected a number in (0, {upper}]")
    return v


@dataclass
class _Car:
    """One car's warm start and what it was last asked."""

    at: tuple[int, int] | None = None
    action: np.ndarray = field(default_factory=lambda: np.zeros(2, dtype=np.float32))
    w0: np.ndarray | None = None
    lam_x: np.ndarray | None = None
    lam_g: np.ndarray | None = None


class NonlinearMPC:
    """Receding-horizon optimal control of every car of ``env`` (force mode), SB3-style
    ``predict``.

    Args:
        env: a halfcar_gym environment in force mode (single, native vector, SB3 adapter or a
            wrapper of them). In an env with ``residual_on`` the action is the residual that makes
            the env apply the MPC's command (the command minus the base controller's, over
            ``residual_scale`` × the force limit): what an agent learning that residual imitates.
        horizon_s: prediction horizon, s: a whole number of control periods in (0, 2] s.
        step_s: integration step of the prediction model, s: a whole number of plant steps that
            divides the control period (default the plant step, the env's own integration).
        terminal: end the horizon with ``lqr``'s value function (default); False: no terminal
            cost (a plain finite-horizon MPC, for the horizon study).
        max_iter: IPOPT iterations per solve, 1 to 1000.
        tol: IPOPT's convergence tolerance, in (0, 1].
        solver_options: further IPOPT options (``{"ipopt.<name>": value}`` or ``{"<name>": value}``).

    Raises ValueError naming the bad argument and its allowed range.
    """

    def __init__(
        self,
        env: Any,
        *,
        horizon_s: float = 0.05,
        step_s: float | None = None,
        terminal: bool = True,
        max_iter: int = 50,
        tol: float = 1e-6,
        solver_options: Mapping[str, Any] | None = None,
    ):
        self._engine, self._single = _engine_of(env)
        core = self._engine.core
        cfg = self._engine.cfg
        if core.action_mode != "force":
            raise ValueError(f"env action_mode = {core.action_mode!r}: NonlinearMPC needs 'force'")
        self.period = float(core.control_period)
        self.dt = float(cfg["dt"])
        horizon_s = _positive("horizon_s", horizon_s, MAX_HORIZON_S)
        self.horizon = round(horizon_s / self.period)
        if self.horizon < 1 or abs(self.horizon * self.period - horizon_s) > 1e-9:
            raise ValueError(
                f"horizon_s = {horizon_s!r}: expected a whole number of control periods of {self.period} s "
                f"in (0, {MAX_HORIZON_S}]"
            )
        plant_steps = round(self.period / self.dt)
        step = self.dt if step_s is None else _positive("step_s", step_s, self.period)
        per_step = round(step / self.dt)
        if per_step < 1 or abs(per_step * self.dt - step) > 1e-9 or plant_steps % per_step:
            raise ValueError(
                f"step_s = {step_s!r}: expected a whole number of plant steps of {self.dt} s that divides "
                f"the control period {self.period} s"
            )
        self.plant_steps, self.per_step = plant_steps, per_step
        self.substeps = plant_steps // per_step
        if not isinstance(terminal, (bool, np.bool_)):
            raise ValueError(f"terminal = {terminal!r}: expected True or False")
        self.terminal = bool(terminal)
        if (
            isinstance(max_iter, bool)
            or not isinstance(max_iter, (int, np.integer))
            or not (1 <= max_iter <= MAX_ITERATIONS)
        ):
            raise ValueError(f"max_iter = {max_iter!r}: expected an integer in [1, {MAX_ITERATIONS}]")
        tol = _positive("tol", tol, 1.0)
        if solver_options is not None and not isinstance(solver_options, Mapping):
            raise ValueError(f"solver_options = {solver_options!r}: expected a dict of IPOPT option to value")
        options = {"ipopt.max_iter": int(max_iter), "ipopt.tol": tol}
        for k, v in (solver_options or {}).items():
            if not isinstance(k, str):
                raise ValueError(f"solver_options key {k!r}: expected an IPOPT option name (str)")
            options[k if k.startswith("ipopt.") else f"ipopt.{k}"] = v
        defaults = controller_defaults("lqr")
        weights = {
            k: defaults[f"lqr_weight_{k}"]
            for k in ("body_acc", "pitch_acc", "deflection", "tire_load", "effort")
        }
        weights.update({k: float(v) for k, v in (cfg.get("reward_weights") or {}).items() if k in weights})
        self.weights = weights
        self.action_scale = float(cfg.get("action_scale", 1.0))
        self.num_envs = int(core.num_envs)
        self._core = core
        self._solver = self._build(options)
        self._fallback = ReferencePolicy(env, "lqr")
        residual_on = cfg.get("residual_on")
        self._base = None if not residual_on else ReferencePolicy(env, residual_on)
        self.residual_scale = float(cfg.get("residual_scale", 0.25))
        self._cars = [_Car() for _ in range(self.num_envs)]
        self._designs: dict[tuple, TerminalCost] = {}
        self._times: list[float] = []
        self.failures = 0
        self.solves = 0

    # ---- the NLP ------------------------------------------------------------------------------
    def _build(self, options: Mapping[str, Any]):
        import casadi as ca

        h, n, s = self.horizon, self.plant_steps, self.substeps
        first, rest = model.period_function(n), model.period_function(s)
        n_road = self._road_points()
        x0 = ca.MX.sym("x0", model.STATE_DIM)
        front = ca.MX.sym("front", n_road)
        rear = ca.MX.sym("rear", n_road)
        car = ca.MX.sym("car", len(model.CAR_FIELDS))
        wts = ca.MX.sym("weights", len(model.COST_FIELDS))
        pxx = ca.MX.sym("pxx", model.STATE_DIM, model.STATE_DIM)
        qlin = ca.MX.sym("qlin", model.STATE_DIM)
        xs = ca.MX.sym("xs", model.STATE_DIM, h + 1)
        us = ca.MX.sym("us", 2, h)
        scale = ca.DM(STATE_SCALE)
        limit = wts[len(model.COST_FIELDS) - 1]
        cost = 0
        gaps = [xs[:, 0] - x0 / scale]
        for k in range(h):
            xk = xs[:, k] * scale
            # The first period at the plant step (the command applied), the others at step_s.
            f, start, width = (first, 0, n) if k == 0 else (rest, n + 1 + (k - 1) * (s + 1), s)
            window = slice(start, start + width + 1)
            x_next, stage = f(xk, us[:, k] * limit, front[window], rear[window], car, wts, self.period)
            cost += stage
            gaps.append(xs[:, k + 1] - x_next / scale)
        x_end = xs[:, h] * scale
        if self.terminal:
            cost += ca.bilin(pxx, x_end, x_end) + ca.dot(qlin, x_end)
        w = ca.vertcat(ca.vec(xs), ca.vec(us))
        p = ca.vertcat(x0, front, rear, car, wts, ca.vec(pxx), qlin)
        nlp = {"x": w, "p": p, "f": cost, "g": ca.vertcat(*gaps)}
        opts = {
            "ipopt.print_level": 0,
            "print_time": False,
            "ipopt.sb": "yes",
            "ipopt.warm_start_init_point": "yes",
            "ipopt.mu_strategy": "adaptive",
            "error_on_fail": False,
            "expand": True,
            **options,
        }
        solver = ca.nlpsol("nonlinear_mpc", "ipopt", nlp, opts)
        self._n_states = model.STATE_DIM * (h + 1)
        n = self._n_states + 2 * h
        self._lbx = np.full(n, -np.inf)
        self._ubx = np.full(n, np.inf)
        self._lbx[self._n_states :] = -1.0
        self._ubx[self._n_states :] = 1.0
        return solver

    def _road_points(self) -> int:
        """Road heights the NLP reads: the first period's plant steps, then the others' substeps
        (the first period's end repeated as the others' start)."""
        return self.plant_steps + 1 + (self.horizon - 1) * (self.substeps + 1)

    def _road_times(self) -> np.ndarray:
        """Plant steps from now of each road height the NLP reads (:meth:`_road_points`)."""
        n = self.plant_steps
        t = [np.arange(n + 1)]
        for k in range(1, self.horizon):
            t.append(k * n + np.arange(0, n + 1, self.per_step))
        return np.concatenate(t)

    def _design(self, view: Mapping[str, Any]) -> TerminalCost:
        params = view["params"]
        key = (tuple(sorted((k, str(v)) for k, v in params.items())), float(view["speed_mps"]))
        d = self._designs.get(key)
        if d is None:
            if len(self._designs) >= 32:
                self._designs.pop(next(iter(self._designs)))
            d = terminal_cost(params, self.weights, view["speed_mps"], self.period, self.dt)
            self._designs[key] = d
        return d

    def _parameters(self, view: Mapping[str, Any], design: TerminalCost) -> np.ndarray:
        """The NLP's parameter vector: state, road over the horizon, car, weights, terminal."""
        n_ahead = self.horizon * self.plant_steps
        history = np.asarray(view["front_history"], dtype=float)  # f[k], f[k-1], ...
        steps, frac = int(view["delay_steps"]), float(view["delay_frac"])
        f_now = history[0]
        ahead = f_now * design.road_decay ** np.arange(1, n_ahead + 1)
        # seq[t] = f[k - len(history) + 1 + t]: the history oldest first, then the forecast.
        seq = np.concatenate([history[::-1], ahead])
        now = len(history) - 1
        t = now + self._road_times()
        front = seq[t]
        if view["rear_is_delayed_front"]:
            rear = (1.0 - frac) * seq[t - steps] + frac * seq[t - steps - 1]
        else:  # a profile with its own rear heights: hold the rear's current height
            rear = np.full_like(front, float(view["road"][1]))
        params = view["params"]
        if self.terminal:
            m = design.register_len
            idx = now + n_ahead - np.arange(m)
            rho = seq[idx]
            qlin = 2.0 * design.pxr @ rho
            pxx = design.pxx
        else:
            qlin, pxx = np.zeros(model.STATE_DIM), np.zeros((model.STATE_DIM, model.STATE_DIM))
        return np.concatenate(
            [
                np.asarray(view["state"], dtype=float),
                front,
                rear,
                model.car_vector(params),
                model.cost_vector(params, self.weights),
                pxx.ravel(order="F"),
                qlin,
            ]
        )

    def _initial_guess(self, x0: np.ndarray) -> np.ndarray:
        xs = np.tile(x0 / STATE_SCALE, self.horizon + 1)
        return np.concatenate([xs, np.zeros(2 * self.horizon)])

    def _shifted(self, w: np.ndarray) -> np.ndarray:
        """The previous solution one period on (its last period repeated)."""
        n, h = model.STATE_DIM, self.horizon
        xs = w[: self._n_states].reshape(h + 1, n)
        us = w[self._n_states :].reshape(h, 2)
        xs = np.vstack([xs[1:], xs[-1:]])
        us = np.vstack([us[1:], us[-1:]])
        return np.concatenate([xs.ravel(), us.ravel()])

    def _solve(self, car: _Car, view: Mapping[str, Any]) -> np.ndarray | None:
        """The first command over the force limit, or None when the solve failed."""
        if view["params"].get("actuator_tau", 0.0) != 0.0 or math.isfinite(
            float(view["params"].get("actuator_rate_limit", math.inf))
        ):
            return None
        design = self._design(view)
        p = self._parameters(view, design)
        x0 = np.asarray(view["state"], dtype=float)
        warm = car.w0 is not None
        w0 = self._shifted(car.w0) if warm else self._initial_guess(x0)
        w0[: model.STATE_DIM] = x0 / STATE_SCALE
        args: dict[str, Any] = {"x0": w0, "p": p, "lbx": self._lbx, "ubx": self._ubx, "lbg": 0.0, "ubg": 0.0}
        if warm and car.lam_x is not None:
            args["lam_x0"], args["lam_g0"] = car.lam_x, car.lam_g
        start = time.perf_counter()
        try:
            sol = self._solver(**args)
        except RuntimeError:
            sol = None
        self._times.append(time.perf_counter() - start)
        self.solves += 1
        ok = sol is not None and self._solver.stats().get("success", False)
        if ok:
            w = np.asarray(sol["x"]).ravel()
            u = w[self._n_states : self._n_states + 2]
            ok = bool(np.isfinite(w).all())
        if not ok:
            self.failures += 1
            car.w0 = car.lam_x = car.lam_g = None
            return None
        car.w0 = w
        car.lam_x = np.asarray(sol["lam_x"]).ravel()
        car.lam_g = np.asarray(sol["lam_g"]).ravel()
        return u

    # ---- SB3-style interface ------------------------------------------------------------------
    def predict(
        self,
        observation: Any = None,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """The actions for the coming control period (float32, ``(num_envs, 2)``, ``(2,)`` for a
        single env) and ``state`` unchanged; the observation is not used (the controller reads
        the privileged state from the env). A car whose episode just ended gets zeros."""
        out = np.zeros((self.num_envs, 2), dtype=np.float32)
        fallback = None
        base = None if self._base is None else np.asarray(self._base.predict()[0]).reshape(self.num_envs, 2)
        for i, car in enumerate(self._cars):
            view = self._core.plant_view(i)
            if view["needs_reset"]:
                continue
            at = (int(view["episode"]), int(view["steps"]))
            if car.at == at:
                out[i] = car.action
                continue
            if car.at is None or car.at[0] != at[0]:
                car.w0 = car.lam_x = car.lam_g = None
            u = self._solve(car, view)
            if u is None:
                if fallback is None:
                    fallback = np.asarray(self._fallback.predict()[0]).reshape(self.num_envs, 2)
                action = fallback[i]
            else:
                action = np.clip(u / self.action_scale, -1.0, 1.0)
            if base is not None:  # the residual onto the base controller's command
                action = np.clip((action - base[i]) / self.residual_scale, -1.0, 1.0)
            car.at, car.action = at, np.asarray(action, dtype=np.float32)
            out[i] = car.action
        return (out[0] if self._single else out), state

    @property
    def stats(self) -> dict[str, float]:
        """Solves so far, how many failed (``lqr``'s command was used), and the solve time per
        car and period (mean, median, 95th percentile, max; s)."""
        t = np.asarray(self._times) if self._times else np.zeros(1)
        return {
            "solves": self.solves,
            "failures": self.failures,
            "solve_time_mean_s": float(t.mean()),
            "solve_time_median_s": float(np.median(t)),
            "solve_time_p95_s": float(np.percentile(t, 95)),
            "solve_time_max_s": float(t.max()),
        }
