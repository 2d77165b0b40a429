"""The earlier LQR, ``lqr_independent_road`` (the rear road modelled as independent of the front):
discretisation (Van Loan), Riccati solution and gain against scipy, the predicted cost, and the
controller against passive through simulate and ReferencePolicy. The optimum, ``lqr``, is
tested in test_lqr_optimum.py.

The continuous model and cost are rebuilt here from ``linearize()`` and the reward's definition
(docs/api.md "Reward"), independently of the Rust code."""

import numpy as np
import pytest
import scipy.integrate
import scipy.linalg

import halfcar_gym as hg
from halfcar_gym import _core
from halfcar_gym.envs import HalfCarVectorEnv

PERIODS = [0.002, 0.01]
IND = "lqr_independent_road"
WEIGHTS = {"body_acc": 1.0, "pitch_acc": 0.5, "deflection": 1.0, "tire_load": 0.5, "effort": 0.01}


def continuous_model(params, omega0, w=WEIGHTS):
    """Az (10×10), Bz (10×2) and the cost rate Qc (12×12) of [z; u], z = [x; zg1; zg2]."""
    lin = hg.linearize(params)
    a, b, e = lin["A"], lin["B"], lin["E"]
    az = np.zeros((10, 10))
    az[:8, :8] = a
    az[:8, 8:] = e[:, :2] - omega0 * e[:, 2:]
    az[8:, 8:] = -omega0 * np.eye(2)
    bz = np.zeros((10, 2))
    bz[:8] = b
    p = {**hg.default_params(), **(params or {})}
    tl, fl = p["travel_limit"], p["force_limit"]
    lsum = p["a"] + p["b"]
    load = [
        (p["body_mass"] * p["b"] / lsum + p["unsprung_mass_front"]) * p["gravity"],
        (p["body_mass"] * p["a"] / lsum + p["unsprung_mass_rear"]) * p["gravity"],
    ]
    kt, ct = [p["kt_front"], p["kt_rear"]], [p["ct_front"], p["ct_rear"]]
    rows, weights = [], []
    for i in (4, 5):  # z̈s, φ̈ (feedthrough from u)
        rows.append(np.concatenate([az[i], bz[i]]))
    weights += [w["body_acc"], w["pitch_acc"]]
    for i, arm in enumerate([-p["a"], p["b"]]):  # d_i = zs + arm·φ − zu_i
        r = np.zeros(12)
        r[0], r[1], r[2 + i] = 1.0, arm, -1.0
        rows.append(r / tl)
        weights.append(w["deflection"])
    for i in range(2):  # kt (zg − zu) + ct (żg − żu), żg = −ω0 zg
        r = np.zeros(12)
        r[2 + i], r[6 + i], r[8 + i] = -kt[i], -ct[i], kt[i] - ct[i] * omega0
        rows.append(r / load[i])
        weights.append(w["tire_load"])
    for i in range(2):
        r = np.zeros(12)
        r[10 + i] = 1.0 / fl
        rows.append(r)
        weights.append(w["effort"])
    cd = np.array(rows)
    return az, bz, cd.T @ np.diag(weights) @ cd


def stage_cost(d, z, u):
    return z @ d["qd"] @ z + 2 * z @ d["nd"] @ u + u @ d["rd"] @ u


def close(actual, desired, rtol):
    np.testing.assert_allclose(actual, desired, rtol=rtol, atol=rtol * np.abs(desired).max())


@pytest.mark.parametrize("period", PERIODS)
def test_riccati_solution_and_gain_match_scipy(period):
    d = _core.lqr_design(period, controller=IND)
    p = scipy.linalg.solve_discrete_are(d["ad"], d["bd"], d["qd"], d["rd"], s=d["nd"])
    close(d["p"], p, 1e-8)
    np.testing.assert_allclose(d["p"], d["p"].T, rtol=0, atol=1e-12 * np.abs(p).max())
    k = np.linalg.solve(d["rd"] + d["bd"].T @ p @ d["bd"], d["bd"].T @ p @ d["ad"] + d["nd"].T)
    assert d["k"].shape == (2, 10)
    close(d["k"], k, 1e-8)
    assert d["control_period"] == period
    assert d["omega0"] == pytest.approx(2 * np.pi * 0.011 * 60 / 3.6, rel=1e-12)


@pytest.mark.parametrize("period", PERIODS)
def test_van_loan_discretisation_matches_quadrature(period):
    d = _core.lqr_design(period, controller=IND)
    az, bz, qc = continuous_model(None, d["omega0"])
    f = np.zeros((12, 12))
    f[:10, :10], f[:10, 10:] = az, bz
    phi = scipy.linalg.expm(f * period)
    close(d["ad"], phi[:10, :10], 1e-9)
    close(d["bd"], phi[:10, 10:], 1e-9)
    # Simpson over 2000 intervals of the held trajectory [z(s); u] = exp(F s) [z0; u].
    n = 2000
    step = scipy.linalg.expm(f * period / n)
    e = np.eye(12)
    values = np.empty((n + 1, 12, 12))
    for j in range(n + 1):
        values[j] = e.T @ qc @ e
        e = step @ e
    s = scipy.integrate.simpson(values, dx=period / n, axis=0) / period
    close(d["qd"], s[:10, :10], 1e-6)
    close(d["nd"], s[:10, 10:], 1e-6)
    close(d["rd"], s[10:, 10:], 1e-6)


@pytest.mark.parametrize("period", PERIODS)
def test_closed_loop_cost_is_the_riccati_prediction_and_stable(period):
    d = _core.lqr_design(period, controller=IND)
    acl = d["ad"] - d["bd"] @ d["k"]
    assert np.abs(np.linalg.eigvals(acl)).max() < 1.0
    z0 = np.array([0.02, -0.01, 0.005, -0.004, 0.1, 0.05, -0.3, 0.2, 0.01, -0.02])
    z, total = z0.copy(), 0.0
    for _ in range(int(60 / period)):
        u = -d["k"] @ z
        total += stage_cost(d, z, u)
        z = acl @ z
    assert np.abs(z).max() < 1e-12
    assert total == pytest.approx(z0 @ d["p"] @ z0, rel=1e-6)


def test_design_follows_params_and_weights():
    base = _core.lqr_design(0.002, controller=IND)
    heavy = _core.lqr_design(0.002, params={"body_mass": 700.0}, controller=IND)
    soft = _core.lqr_design(0.002, controller_params={"lqr_weight_effort": 1.0}, controller=IND)
    assert not np.allclose(base["k"], heavy["k"])
    assert np.abs(soft["k"]).max() < np.abs(base["k"]).max()
    slow = _core.lqr_design(0.002, controller_params={"lqr_speed_mps": 5.0}, controller=IND)
    assert slow["omega0"] == pytest.approx(2 * np.pi * 0.011 * 5.0)
    assert hg.lqr_design is _core.lqr_design


def test_defaults_are_the_env_reward_weights():
    d = hg.controller_defaults("lqr")
    assert d == {
        "lqr_speed_mps": pytest.approx(60 / 3.6),
        **{f"lqr_weight_{k}": v for k, v in WEIGHTS.items()},
        "lqr_effort_scale": 1.0,
    }


def test_lqr_beats_passive_on_body_acceleration():
    road = hg.Road.iso8608("B", speed_mps=60 / 3.6)
    run = {"duration": 5.0, "control_period": 0.002, "road": road, "record": False}
    for seed in range(4):
        lqr = hg.simulate(IND, seed=seed, **run)
        passive = hg.simulate("passive", seed=seed, **run)
        assert lqr.metrics["body_acc"] < passive.metrics["body_acc"], seed
        assert lqr.diverged_at is None


def mean_cost(env, policy, steps, seed):
    env.reset(seed=seed)
    total = 0.0
    for _ in range(steps):
        a, _ = policy.predict(None)
        _, reward, terminated, truncated, _ = env.step(a)
        assert not terminated.any()
        total += -reward.mean()
    return total / steps


def make_vec(n=4, **kwargs):
    return HalfCarVectorEnv(num_envs=n, **{"action_mode": "force", "terminate_on_travel": False, **kwargs})


def test_reference_policy_lqr_costs_less_than_passive():
    steps = 1500
    env = make_vec(control_period=0.002, max_episode_steps=steps)
    lqr = mean_cost(env, hg.ReferencePolicy(env, IND), steps, seed=0)
    passive = mean_cost(env, hg.ReferencePolicy(env, "passive"), steps, seed=0)
    assert lqr < 0.8 * passive, (lqr, passive)


def test_reference_policy_designs_on_the_env_reward_weights():
    """The action is clip(−K z / force_limit) with K designed on the env's weights (not the defaults)."""
    weights = {"body_acc": 2.0, "pitch_acc": 0.1, "deflection": 3.0, "tire_load": 1.0, "effort": 0.05}
    env = make_vec(n=2, control_period=0.005, reward_weights=weights, max_episode_steps=100)
    policy = hg.ReferencePolicy(env, IND, {"lqr_weight_effort": 10.0})  # the env's weights win
    k = _core.lqr_design(
        0.005, controller_params={f"lqr_weight_{n}": v for n, v in weights.items()}, controller=IND
    )["k"]
    _, info = env.reset(seed=3)
    for _ in range(20):
        a, _ = policy.predict(None)
        z = np.concatenate([info["state"], info["road"]], axis=1)
        expected = np.clip(-(z @ k.T) / hg.default_params()["force_limit"], -1, 1)
        np.testing.assert_allclose(a, expected, rtol=1e-5, atol=1e-6)
        _, _, _, _, info = env.step(a)
    assert np.abs(a).max() > 1e-3


@pytest.mark.parametrize(
    ("params", "field"),
    [
        ({"lqr_weight_bogus": 1.0}, "lqr_weight_bogus"),
        ({"lqr_weight_tire_load": -1.0}, "lqr_weight_tire_load"),
        ({"lqr_weight_body_acc": float("nan")}, "lqr_weight_body_acc"),
        ({"lqr_weight_effort": 0.0}, "lqr_weight_effort"),
        ({"lqr_speed_mps": 0.0}, "lqr_speed_mps"),
    ],
)
def test_bad_lqr_params(params, field):
    with pytest.raises(ValueError, match=field):
        hg.simulate("lqr", duration=0.1, controller_params=params)
    with pytest.raises(ValueError, match=field):
        _core.lqr_design(0.002, controller_params=params, controller=IND)


def test_lqr_is_refused_in_gain_mode_and_bad_periods():
    env = make_vec(n=2, action_mode="gain")
    with pytest.raises(ValueError, match="lqr"):
        hg.ReferencePolicy(env, "lqr")
    with pytest.raises(ValueError, match="control_period"):
        _core.lqr_design(0.0, controller=IND)
    with pytest.raises(ValueError, match="body_mass"):
        _core.lqr_design(0.002, params={"body_mass": -1.0}, controller=IND)
