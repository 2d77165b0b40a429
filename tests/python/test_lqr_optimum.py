"""The optimum yardstick ``lqr`` (the road as a register of the front road over the wheelbase
delay, the cost exactly the env's reward): its design against scipy on the dense lifted model,
its closed-loop cost against the Riccati prediction on the linear plant, the invariant that no
reference and no shipped agent beats it there, and preview / fault-aware / independent-road
orderings. Seeds 7000+ are used nowhere else."""

import gymnasium as gym
import numpy as np
import pytest
import scipy.linalg
import scipy.stats

import halfcar_gym as hg
from halfcar_gym import _core, agents
from halfcar_gym._registration import BENCHMARK_ENV_ID, BENCHMARK_KWARGS, BENCHMARK_REWARD_WEIGHTS

LINEAR = {"ksn_front": 0.0, "ksn_rear": 0.0, "csn_front": 0.0, "csn_rear": 0.0}
BENCH_WEIGHTS = {f"lqr_weight_{k}": v for k, v in BENCHMARK_REWARD_WEIGHTS.items()}


def dense(controller="lqr", **kwargs):
    kwargs.setdefault("controller_params", BENCH_WEIGHTS)
    return _core.lqr_design(0.01, controller=controller, dense=True, **kwargs)


def scipy_solution(d):
    p = scipy.linalg.solve_discrete_are(d["a"], d["b"], d["q"], d["r"], s=d["n"])
    k = np.linalg.solve(d["r"] + d["b"].T @ p @ d["b"], d["b"].T @ p @ d["a"] + d["n"].T)
    return p, k


@pytest.mark.parametrize(
    ("controller", "extra"),
    [
        ("lqr", {}),
        ("lqr", {"effectiveness": (0.5, 1.0)}),
        ("lqr_preview", {"controller_params": {**BENCH_WEIGHTS, "lqr_preview_s": 0.05}}),
        (
            "lqr",
            {"params": {"body_mass": 700.0}, "controller_params": {**BENCH_WEIGHTS, "lqr_speed_mps": 25.0}},
        ),
    ],
)
def test_register_design_is_the_dense_riccati_solution(controller, extra):
    """The structured solution (plant block, then the register's Stein equation) is scipy's
    solve_discrete_are on the whole lifted model, gain and plant block alike."""
    d = dense(controller, **extra)
    m = d["register_len"]
    assert d["a"].shape == (8 + m, 8 + m)
    assert m == d["preview_steps"] + d["delay_steps"] + 2
    p, k = scipy_solution(d)
    ours = np.concatenate([d["kx"], d["kr"].T], axis=1)
    np.testing.assert_allclose(ours, k, rtol=0, atol=1e-8 * np.abs(k).max())
    np.testing.assert_allclose(d["pxx"], p[:8, :8], rtol=0, atol=1e-8 * np.abs(p[:8, :8]).max())
    assert np.abs(np.linalg.eigvals(d["a"] - d["b"] @ k)).max() < 1.0


def test_register_follows_speed_and_shift():
    d = dense()
    assert (d["delay_steps"], d["period_steps"], d["register_len"]) == (144, 10, 146)
    assert d["road_decay"] == pytest.approx(np.exp(-2 * np.pi * 0.011 * 60 / 3.6 * 1e-3))
    a = d["a"]
    # The register shifts by a period: ρ'_{i} = ρ_{i-10}; its head is the road model's prediction.
    np.testing.assert_array_equal(a[8 + 10 :, 8:-10], np.eye(136))
    np.testing.assert_allclose(a[8:18, 8], d["road_decay"] ** np.arange(10, 0, -1))
    slow = _core.lqr_design(0.01, controller_params={"lqr_speed_mps": 30 / 3.6})
    assert slow["delay_steps"] == 288 and slow["kr"].shape == (290, 2)


def run_cost(policy_of, cars, seed, params=None, env_kwargs=None, steps=None, warmup=0):
    """Mean −reward per control period of each car (after ``warmup`` periods)."""
    kwargs = dict(env_kwargs or {"action_mode": "force"})
    if params is not None:
        kwargs["params"] = params
    env = gym.make_vec(BENCHMARK_ENV_ID, num_envs=cars, vectorization_mode="vector_entry_point", **kwargs)
    obs, _ = env.reset(seed=seed)
    policy = policy_of(env)
    steps = steps or BENCHMARK_KWARGS["max_episode_steps"]
    total = np.zeros(cars)
    for k in range(steps):
        actions, _ = policy.predict(obs)
        obs, reward, terminated, truncated, _ = env.step(actions)
        assert not terminated.any()
        if k >= warmup:
            total -= reward
        if truncated.any():
            assert k == steps - 1
    return total / (steps - warmup)


def reference(name, params=None):
    return lambda env: hg.ReferencePolicy(env, name, params)


#: A cautious optimum: the design's effort weight 1000 × the reward's (`lqr_effort_scale`).
CAUTIOUS = {"lqr_effort_scale": 1000.0}


def test_closed_loop_cost_is_the_riccati_prediction_on_the_linear_plant():
    """On the plant lqr models, its mean cost per period is trace(GᵀPG) + E[noise terms], the
    Riccati prediction, within 1 % (and within the sampling error's 99.9 % interval)."""
    d = dense(params=LINEAR)
    p, _ = scipy_solution(d)
    predicted = np.trace(d["g"].T @ p @ d["g"]) + np.trace(d["q_noise"])
    # 256 cars × 19.5 s after 0.5 s of warm-up (the road starts flat and the car at rest): a
    # standard error of 0.33 % of the cost.
    kwargs = {"action_mode": "force", "max_episode_steps": 2000}
    cost = run_cost(reference("lqr"), 256, 7000, params=LINEAR, env_kwargs=kwargs, steps=2000, warmup=50)
    half = scipy.stats.t.ppf(0.9995, len(cost) - 1) * cost.std(ddof=1) / np.sqrt(len(cost))
    assert abs(cost.mean() - predicted) < half, (cost.mean(), predicted, half)
    assert abs(cost.mean() - predicted) < 0.01 * predicted, (cost.mean(), predicted)


@pytest.fixture(scope="module")
def linear_costs():
    """Each policy's per-car cost on the linear plant, 12 healthy cars × 5 s, same seeds."""
    costs = {}
    for name in (
        "lqr",
        "lqg",
        "lqg_ftc",
        "passive",
        "smc",
        "fosmc",
        "rbf_fosmc",
        "rbf_fosmc_ftc",
        "lqr_independent_road",
        "fosmc_lqr_damper",
        "fosmc_lqr_fault_aware_damper",
        "fosmc_lqg_ftc_damper",
    ):
        costs[name] = run_cost(reference(name), cars=12, seed=7100, params=LINEAR)
    costs["lqr (cautious)"] = run_cost(reference("lqr", CAUTIOUS), cars=12, seed=7100, params=LINEAR)
    for name in agents.list():
        agent = agents.load(name)
        if agent.env_kwargs.get("action_mode") != "force":
            continue
        costs[name] = run_cost(lambda env, a=agent: a, 12, 7100, params=LINEAR, env_kwargs=agent.env_kwargs)
    return costs


def test_nothing_beats_lqr_on_the_linear_plant(linear_costs):
    """The invariant of a yardstick: on the plant it is optimal for, no reference controller and
    no shipped agent has a paired cost below lqr's beyond its 95 % CI."""
    lqr = linear_costs["lqr"]
    assert len(linear_costs) >= 8
    for name, cost in linear_costs.items():
        if name == "lqr":
            continue
        diff = cost - lqr
        half = scipy.stats.t.ppf(0.975, len(diff) - 1) * diff.std(ddof=1) / np.sqrt(len(diff))
        assert diff.mean() + half > 0, f"{name} beats lqr: {diff.mean():+.4f} ± {half:.4f}"


def test_the_optimum_is_where_the_wheelbase_delay_puts_it(linear_costs):
    """lqr ≈ 0.68 × passive on the linear plant; the independent-road design about 0.83 ×."""
    ratio = linear_costs["lqr"] / linear_costs["passive"]
    old = linear_costs["lqr_independent_road"] / linear_costs["passive"]
    assert 0.60 < ratio.mean() < 0.72, ratio.mean()
    assert (old - ratio).mean() > 0.1, (old.mean(), ratio.mean())


def test_lqg_sees_less_than_lqr_but_nearly_as_much(linear_costs):
    """The sensors' optimum costs at least lqr's (it knows less) and, its filter reading the road
    from the wheels, at most 3 % more here."""
    ratio = linear_costs["lqg"] / linear_costs["lqr"]
    assert ratio.mean() >= 1.0 - 1e-3, ratio.mean()
    assert ratio.mean() < 1.03, ratio.mean()


def test_preview_and_fault_knowledge_only_help():
    """More information never costs: preview 0.3 s ≤ 0.1 s ≤ none; under random faults the
    fault-aware design ≤ the healthy design (paired, same cars)."""
    base = run_cost(reference("lqr"), 12, 7200)
    short = run_cost(lambda env: hg.ReferencePolicy(env, "lqr_preview"), 12, 7200)
    long = run_cost(lambda env: hg.ReferencePolicy(env, "lqr_preview", {"lqr_preview_s": 0.3}), 12, 7200)
    assert (short < base).all() and (long < short).all()
    faults = {"action_mode": "force", "faults": hg.FaultSampler(severity=1.0)}
    healthy = run_cost(reference("lqr"), 24, 7300, env_kwargs=faults)
    aware = run_cost(reference("lqr_fault_aware"), 24, 7300, env_kwargs=faults)
    assert (aware - healthy).mean() < 0
    assert (aware <= healthy + 1e-3).mean() > 0.8


def test_effort_scale_weighs_the_designs_effort_only():
    """`lqr_effort_scale` k designs as if the effort weight were k times larger, whatever weights
    the env's reward gives the controller: the same gains as `lqr_weight_effort` × k, less force
    in the env, and (the reward unchanged) a higher cost than the optimum's."""
    scaled = _core.lqr_design(0.01, controller_params={**BENCH_WEIGHTS, "lqr_effort_scale": 10.0})
    heavier = {**BENCH_WEIGHTS, "lqr_weight_effort": 10.0 * BENCH_WEIGHTS["lqr_weight_effort"]}
    weighted = _core.lqr_design(0.01, controller_params=heavier)
    plain = _core.lqr_design(0.01, controller_params=BENCH_WEIGHTS)
    for key in ("kx", "kr", "kb"):
        np.testing.assert_allclose(scaled[key], weighted[key], rtol=1e-12, atol=1e-12)
    assert np.abs(scaled["kx"]).sum() < np.abs(plain["kx"]).sum()
    env = gym.make_vec(BENCHMARK_ENV_ID, num_envs=4, vectorization_mode="vector_entry_point")
    rms = {}
    for label, params in (("optimum", None), ("cautious", CAUTIOUS)):
        env.reset(seed=7400)
        policy = hg.ReferencePolicy(env, "lqr_fault_aware", params)
        forces = []
        for _ in range(200):
            actions, _ = policy.predict(None)
            forces.append(env.step(actions)[4]["force"])
        rms[label] = float(np.sqrt(np.mean(np.square(forces))))
    assert rms["cautious"] < 0.85 * rms["optimum"], rms
    assert hg.controller_defaults("lqr")["lqr_effort_scale"] == 1.0
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(ValueError, match="lqr_effort_scale"):
            hg.simulate("lqr", duration=0.1, controller_params={"lqr_effort_scale": bad})
        with pytest.raises(ValueError, match="lqr_effort_scale"):
            hg.ReferencePolicy(env, "lqr", {"lqr_effort_scale": bad})


def test_a_cautious_optimum_pays_less_on_stuck_actuators_and_more_elsewhere():
    """The frontier of scripts/results/stuck_tradeoff.py on 192 cars: the fault-aware optimum designed
    for 3000 × the effort weight commands less force, so a stuck actuator freezes at less and the
    car pays less (paired, both actuators stuck), while healthy it pays more than the optimum."""
    stuck = {"action_mode": "force", "faults": hg.FaultSampler(kinds=["stuck"], failure_probability=1.0)}
    cautious = reference("lqr_fault_aware", {"lqr_effort_scale": 3000.0})
    optimum = reference("lqr_fault_aware")
    # 192 cars: the frozen force varies widely from car to car (measured 0.107 ± 0.031 here).
    gain = run_cost(optimum, 192, 7500, env_kwargs=stuck) - run_cost(cautious, 192, 7500, env_kwargs=stuck)
    half = scipy.stats.t.ppf(0.975, len(gain) - 1) * gain.std(ddof=1) / np.sqrt(len(gain))
    assert gain.mean() - half > 0, (gain.mean(), half)
    assert (run_cost(cautious, 8, 7600) > run_cost(optimum, 8, 7600)).all()


def test_lqr_family_names_and_bad_input():
    for name in ("lqr", "lqr_preview", "lqr_fault_aware", "lqr_independent_road", "lqg"):
        assert name in hg.CONTROLLER_NAMES
    assert hg.controller_defaults("lqg")["lqg_sensor_noise"] == 0.03
    with pytest.raises(ValueError, match="lqg_sensor_noise"):
        hg.simulate("lqg", duration=0.1, controller_params={"lqg_sensor_noise": 0.0})
    assert hg.controller_defaults("lqr_preview")["lqr_preview_s"] == 0.1
    assert "lqr_preview_s" not in hg.controller_defaults("lqr")
    with pytest.raises(ValueError, match="lqr_preview_s"):
        hg.simulate("lqr", duration=0.1, controller_params={"lqr_preview_s": 0.1})
    with pytest.raises(ValueError, match="lqr_preview_s"):
        hg.simulate("lqr_preview", duration=0.1, controller_params={"lqr_preview_s": -0.1})
    with pytest.raises(ValueError, match="controller"):
        _core.lqr_design(0.01, controller="fosmc")
    with pytest.raises(ValueError, match="control_period"):
        _core.lqr_design(0.0105, dt=1e-3)
    with pytest.raises(ValueError, match="effectiveness"):
        _core.lqr_design(0.01, effectiveness=(1.5, 1.0))
    # simulate at another plant step and period: the design follows the car.
    r = hg.simulate("lqr", duration=2.0, dt=5e-4, control_period=0.005, seed=3, record=False)
    p = hg.simulate("passive", duration=2.0, dt=5e-4, control_period=0.005, seed=3, record=False)
    assert r.diverged_at is None and r.metrics["body_acc"] < p.metrics["body_acc"]
