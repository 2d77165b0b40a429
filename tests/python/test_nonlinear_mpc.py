"""The nonlinear MPC reference: its model against the env, its optimality on the linear car (where
it must be ``lqr``), its fallback on a solver failure, and bad input."""

import gymnasium as gym
import numpy as np
import pytest

import halfcar_gym as hg
from halfcar_gym import _registration

pytest.importorskip("casadi")

from halfcar_gym.mpc import NonlinearMPC, model  # noqa: E402
from halfcar_gym.mpc.terminal import terminal_cost  # noqa: E402
from halfcar_gym.policies import ReferencePolicy  # noqa: E402

LINEAR = {"ksn_front": 0.0, "ksn_rear": 0.0, "csn_front": 0.0, "csn_rear": 0.0}
BENCH = "halfcar_gym/HalfCarBench-v0"


def _env(n=2, road=None, params=None, seeds=(880000, 880001), **kw):
    env = gym.make_vec(BENCH, num_envs=n, vectorization_mode="vector_entry_point",
                       road=road or hg.Road.iso8608("B", 60 / 3.6), params=params, **kw)  # fmt: skip
    env.reset(seed=list(seeds[:n]))
    return env


def _drive(env, policy, steps):
    cost, actions = np.zeros(env.num_envs), []
    for _ in range(steps):
        a, _ = policy.predict(None)
        actions.append(np.array(a))
        _, r, *_ = env.step(a)
        cost -= r
    return cost, np.array(actions)


def test_plant_view_is_the_state_and_the_road_register():
    env = _env(1, road=hg.Road.iso8608("D", 100 / 3.6))
    core = env.unwrapped._engine.core
    for _ in range(30):
        _, _, _, _, info = env.step(np.array([[0.1, -0.1]], dtype=np.float32))
    v = core.plant_view(0)
    np.testing.assert_array_equal(v["state"], info["state"][0])
    h, d, f = v["front_history"], v["delay_steps"], v["delay_frac"]
    assert len(h) == d + 2 and d == int(2.4 / (100 / 3.6) / 1e-3)
    assert h[0] == v["road"][0]
    assert v["road"][1] == pytest.approx((1 - f) * h[d] + f * h[d + 1], abs=1e-15)
    assert v["steps"] == 30 and not v["needs_reset"] and v["params"] == hg.default_params()
    with pytest.raises(ValueError, match="car index"):
        core.plant_view(1)


def test_model_is_the_env_over_one_period():
    """The CasADi period function advances the env's state to integration round-off and costs
    the env's reward (no term near the env's cap on this road)."""
    env = _env(1, road=hg.Road.iso8608("C", 80 / 3.6))
    core = env.unwrapped._engine.core
    f = model.period_function(10)
    p = hg.default_params()
    for k in range(40):
        before = core.plant_view(0)
        a = np.array([0.2, -0.3]) * np.sin(k / 5)
        _, r, *_ = env.step(a[None].astype(np.float32))
        after = core.plant_view(0)
        front = after["front_history"][:11][::-1]
        h, d, fr = before["front_history"], before["delay_steps"], before["delay_frac"]
        rear = np.array([(1 - fr) * h[d - j] + fr * h[d - j + 1] for j in range(11)])
        x, c = f(before["state"], a * 3000.0, front, rear, model.car_vector(p),
                 model.cost_vector(p, _registration.BENCHMARK_REWARD_WEIGHTS), 0.01)  # fmt: skip
        np.testing.assert_allclose(np.array(x).ravel(), after["state"], rtol=0, atol=1e-8)
        assert float(c) == pytest.approx(-r[0], rel=1e-6)


def test_terminal_cost_is_the_lqr_value_function():
    w = _registration.BENCHMARK_REWARD_WEIGHTS
    t = terminal_cost(hg.default_params(), w, 100 / 3.6, 0.01, 1e-3)
    ctrl = {"lqr_speed_mps": 100 / 3.6, **{f"lqr_weight_{k}": v for k, v in w.items()}}
    d = hg.lqr_design(0.01, None, ctrl)
    np.testing.assert_allclose(t.pxx, d["pxx"], rtol=0, atol=1e-8 * np.abs(d["pxx"]).max())
    assert t.register_len == d["register_len"] and t.delay_steps == d["delay_steps"]


def test_on_the_linear_car_it_is_lqr():
    """On the linear car, unsaturated, certainty equivalence makes the MPC with lqr's value as
    terminal cost give lqr's commands: the same actions and the same cost (target: within 1 %)."""
    base, pol_env = _env(params=LINEAR), _env(params=LINEAR)
    c_lqr, a_lqr = _drive(base, ReferencePolicy(base, "lqr"), 40)
    mpc = NonlinearMPC(pol_env, horizon_s=0.02)
    c_mpc, a_mpc = _drive(pol_env, mpc, 40)
    np.testing.assert_allclose(a_mpc, a_lqr, rtol=0, atol=1e-4)
    np.testing.assert_allclose(c_mpc, c_lqr, rtol=1e-4)
    assert mpc.stats["failures"] == 0 and mpc.stats["solves"] == 80


def test_on_a_rough_road_it_is_cheaper_than_lqr():
    road = hg.Road.iso8608("E", 100 / 3.6)
    base, pol_env = _env(road=road), _env(road=road)
    c_lqr, _ = _drive(base, ReferencePolicy(base, "lqr"), 60)
    c_mpc, _ = _drive(pol_env, NonlinearMPC(pol_env, horizon_s=0.02), 60)
    assert (c_mpc < c_lqr).all()


def test_a_failed_solve_falls_back_to_lqr_and_is_counted():
    """One IPOPT iteration never converges: every period falls back to lqr's command."""
    base, pol_env = _env(), _env()
    _, a_lqr = _drive(base, ReferencePolicy(base, "lqr"), 5)
    mpc = NonlinearMPC(pol_env, horizon_s=0.02, max_iter=1)
    _, a = _drive(pol_env, mpc, 5)
    np.testing.assert_array_equal(a, a_lqr)
    assert np.isfinite(a).all()
    assert mpc.stats["failures"] == mpc.stats["solves"] == 10


def test_asking_twice_before_stepping_returns_the_same_actions():
    env = _env(1)
    mpc = NonlinearMPC(env, horizon_s=0.02)
    a1, _ = mpc.predict(None)
    a2, _ = mpc.predict(None)
    np.testing.assert_array_equal(a1, a2)
    assert mpc.stats["solves"] == 1


@pytest.mark.parametrize(
    "kw, field",
    [
        ({"horizon_s": 0.0}, "horizon_s"),
        ({"horizon_s": 0.015}, "horizon_s"),
        ({"horizon_s": 3.0}, "horizon_s"),
        ({"horizon_s": "long"}, "horizon_s"),
        ({"step_s": 0.003}, "step_s"),
        ({"step_s": 0.0005}, "step_s"),
        ({"step_s": float("nan")}, "step_s"),
        ({"max_iter": 0}, "max_iter"),
        ({"max_iter": 2.5}, "max_iter"),
        ({"tol": -1.0}, "tol"),
        ({"terminal": "yes"}, "terminal"),
        ({"solver_options": "fast"}, "solver_options"),
        ({"solver_options": {1: 2}}, "solver_options"),
    ],
)
def test_bad_settings_name_the_field(kw, field):
    env = _env(1)
    with pytest.raises(ValueError, match=field):
        NonlinearMPC(env, **kw)


def test_it_needs_a_force_mode_env():
    gain = gym.make("halfcar_gym/HalfCarGainBench-v0")
    with pytest.raises(ValueError, match="action_mode"):
        NonlinearMPC(gain)


def test_in_a_residual_env_it_applies_the_same_commands():
    """Driving an env with residual_on = "lqr", its residual makes the env apply its command: the
    same cost as in the plain env (the residual unit, ±750 N, is not reached here)."""
    road = hg.Road.iso8608("C", 80 / 3.6)
    plain, residual = _env(road=road), _env(road=road, residual_on="lqr")
    c_plain, _ = _drive(plain, NonlinearMPC(plain, horizon_s=0.02), 30)
    c_res, a_res = _drive(residual, NonlinearMPC(residual, horizon_s=0.02), 30)
    assert np.abs(a_res).max() < 1.0
    np.testing.assert_allclose(c_res, c_plain, rtol=1e-6)
