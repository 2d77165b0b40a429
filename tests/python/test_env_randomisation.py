"""Fault sampling and domain randomisation inside the env: drawn in Rust per car and episode
from the car's own stream (independent of N and thread count), steerable between episodes,
reported in info."""

import gymnasium as gym
import numpy as np
import pytest

import halfcar_gym as hg

ENV_ID = "halfcar_gym/HalfCar-v0"
KINDS = hg.FAULT_KIND_NAMES


def _fault_trace(num_envs, num_threads, seed=100, steps=13, **kw):
    """fault_kind, fault_onset and fault_effectiveness of every car at every step: episodes of
    4 steps, so 13 steps cross three next-step autoresets."""
    env = gym.make_vec(
        ENV_ID,
        num_envs=num_envs,
        num_threads=num_threads,
        max_episode_steps=4,
        faults=hg.FaultSampler(failure_probability=0.8, onset_s=(0.0, 0.03)),
        **kw,
    )
    _, info = env.reset(seed=seed)
    rows = [(info["fault_kind"], info["fault_onset"], info["fault_effectiveness"])]
    actions = np.full((num_envs, 2), 0.3)
    for _ in range(steps):
        _, _, _, _, info = env.step(actions)
        rows.append((info["fault_kind"], info["fault_onset"], info["fault_effectiveness"]))
    env.close()
    return tuple(np.stack([r[j] for r in rows]) for j in range(3))


def test_same_seed_same_faults_for_car_i_whatever_n_and_threads():
    k1, o1, e1 = _fault_trace(1, 1, seed=107)
    k5, o5, e5 = _fault_trace(5, 1, seed=100)
    k64, o64, e64 = _fault_trace(64, 4, seed=100)
    k64b, _, e64b = _fault_trace(64, 1, seed=100)
    np.testing.assert_array_equal(k64, k64b)
    np.testing.assert_array_equal(e64, e64b)
    # car 7 of the 64-car batch seeded 100 is the lone car seeded 107
    np.testing.assert_array_equal(k64[:, 7], k1[:, 0])
    np.testing.assert_array_equal(o64[:, 7], o1[:, 0])
    np.testing.assert_array_equal(e64[:, 7], e1[:, 0])
    # car 3 of 5 and of 64 agree
    np.testing.assert_array_equal(k5[:, 3], k64[:, 3])
    np.testing.assert_array_equal(e5[:, 3], e64[:, 3])
    # the faults change between episodes and the cars differ
    assert len({tuple(r) for r in k64[:, :, 0].T.tolist()}) > 20


def test_env_draws_are_those_of_fault_sampler_draw():
    sampler = hg.FaultSampler(failure_probability=1.0)
    env = gym.make_vec(ENV_ID, num_envs=3, max_episode_steps=2, faults=sampler, num_threads=1)
    _, info = env.reset(seed=40)
    zero = np.zeros((3, 2))
    for episode in range(4):
        for i in range(3):
            f = sampler.draw(40 + i, episode)
            expect_kind = [KINDS.index(f.front["kind"]), KINDS.index(f.rear["kind"])]
            assert info["fault_kind"][i].tolist() == expect_kind
            assert info["fault_onset"][i].tolist() == [f.front["onset"], f.rear["onset"]]
        for _ in range(3):  # two steps, then the next-step autoreset
            _, _, _, _, info = env.step(zero)


def test_fault_active_flips_at_onset_and_severity_zero_is_healthy():
    env = gym.make(
        ENV_ID,
        faults=hg.FaultSampler(kinds=["gain"], failure_probability=1.0, onset_s=(0.05, 0.05)),
        max_episode_steps=10,
    )
    _, info = env.reset(seed=1)
    assert info["fault_kind"].tolist() == [1, 1] and info["fault_active"].tolist() == [False, False]
    for k in range(1, 10):
        _, _, _, _, info = env.step(np.zeros(2, dtype=np.float32))
        t = info["t"]
        assert info["fault_active"].tolist() == [t >= 0.05 - 1e-12] * 2, (k, t)
        assert info["fault_onset"].tolist() == [0.05, 0.05]
    assert np.all(info["fault_effectiveness"] < 1.0)
    env.unwrapped.set_fault_severity(0.0)
    for seed in range(20):
        _, info = env.reset(seed=seed)
        assert info["fault_kind"].tolist() == [0, 0]
        assert not info["fault_active"].any()


def test_severity_changes_between_episodes_without_rebuilding():
    env = gym.make_vec(
        ENV_ID,
        num_envs=16,
        max_episode_steps=3,
        num_threads=1,
        faults=hg.FaultSampler(severity=0.0, failure_probability=1.0),
    )
    core = env.unwrapped._engine.core
    _, info = env.reset(seed=0)
    assert not info["fault_kind"].any()
    env.unwrapped.fault_severity = 1.0  # as SB3 set_attr does
    assert env.unwrapped.fault_severity == 1.0
    zero = np.zeros((16, 2))
    _, _, _, _, info = env.step(zero)
    assert not info["fault_kind"].any(), "episodes under way keep their faults"
    for _ in range(3):
        _, _, _, _, info = env.step(zero)  # the 4th step autoresets every car
    assert info["fault_kind"].all() and info["t"].max() == 0.0
    assert env.unwrapped._engine.core is core
    with pytest.raises(ValueError, match="severity"):
        env.unwrapped.set_fault_severity(1.5)
    assert env.unwrapped.fault_severity == 1.0
    sampler = env.unwrapped.fault_sampler
    sampler.kinds = ["dead"]
    env.unwrapped.set_fault_sampler(sampler)
    _, info = env.reset(seed=0)
    assert (info["fault_kind"] == KINDS.index("dead")).all()


def test_through_the_sb3_adapter():
    pytest.importorskip("stable_baselines3")
    from halfcar_gym.sb3 import to_sb3

    venv = to_sb3(gym.make_vec(ENV_ID, num_envs=4, faults=hg.FaultSampler(severity=0.2), max_episode_steps=2))
    venv.env_method("set_fault_severity", 0.7)
    assert venv.get_attr("fault_severity") == [0.7] * 4
    venv.set_attr("fault_severity", 0.9)
    assert venv.get_attr("fault_severity") == [0.9] * 4
    venv.seed(5)
    venv.reset()
    venv.step_async(np.zeros((4, 2), dtype=np.float32))
    _, _, _, infos = venv.step_wait()
    assert set(infos[0]) >= {
        "fault_kind",
        "fault_onset",
        "fault_active",
        "fault_effectiveness",
        "episode_rms",
        "fault_bias_n",
        "fault_stuck_force_n",
    }
    assert infos[0]["fault_kind"].dtype == np.int64 and infos[0]["episode_rms"].shape == (6,)


def _run(env, steps, policy):
    _, info = env.reset(seed=3)
    for _ in range(steps):
        _, _, term, trunc, info = env.step(policy(info["state"]))
        if term or trunc:
            break
    return info


def _grid(a):
    """Actions on a 1/1024 grid, so that action · 3000 N is exact in both paths."""
    return np.clip(np.round(a * 1024) / 1024, -1, 1)


K = np.array([[-2000.0, 0, 0, 0, -800, 100, 0, 0], [0, -1500.0, 0, 0, 0, -900, 50, 0]])


def test_episode_rms_on_the_final_step_equals_simulate():
    fault = hg.Fault.split(hg.Fault.drift(rate_per_s=0.5, floor=0.3, onset=0.2), hg.Fault.stuck(onset=0.4))
    road = hg.Road.iso8608("C", 15.0)
    env = gym.make(ENV_ID, road=road, faults=fault, max_episode_steps=80, terminate_on_travel=False)
    info = _run(env, 80, lambda x: _grid(K @ x / 3000.0))
    res = hg.simulate(
        lambda x: _grid(K @ x / 3000.0) * 3000.0,
        duration=0.8,
        road=road,
        fault=fault,
        seed=3,
        control_period=0.01,
    )
    expect = [res.metrics[k] for k in hg.INDICATORS]
    np.testing.assert_array_equal(info["episode_rms"], expect)


def test_domain_randomisation_in_the_env_matches_its_draw():
    dr = hg.DomainRandomisation(
        road_classes=["B", "D"],
        speed_mps=(12.0, 25.0),
        mass=0.2,
        stiffness=0.1,
        damping=0.2,
        force_limit_n=(1000.0, 2000.0),
    )
    env = gym.make_vec(
        ENV_ID, num_envs=40, num_threads=4, randomisation=dr, max_episode_steps=30, terminate_on_travel=False
    )
    _, info = env.reset(seed=9)
    for _ in range(30):
        _, _, _, trunc, info = env.step(np.ones((40, 2)))
    assert trunc.all()
    for i in (0, 17, 39):
        params, road = dr.draw(9 + i, 0)
        assert np.all(np.abs(info["force"][i]) <= params["force_limit"] + 1e-9)
        res = hg.simulate(
            lambda x, fl=params["force_limit"]: (fl, fl),
            duration=0.3,
            road=road,
            seed=9 + i,
            params={k: v for k, v in params.items()},
            control_period=0.01,
        )
        np.testing.assert_allclose(
            info["episode_rms"][i], [res.metrics[k] for k in hg.INDICATORS], rtol=1e-12
        )
    # next episode: a new draw
    _, _, _, _, info2 = env.step(np.ones((40, 2)))
    assert info2["t"].max() == 0.0
    p1, _ = dr.draw(9, 1)
    assert p1 != dr.draw(9, 0)[0]


def test_bad_sampler_arguments():
    with pytest.raises(ValueError, match="randomisation"):
        gym.make(ENV_ID, randomisation={"mass": 0.1})
    with pytest.raises(ValueError, match="faults"):
        gym.make(ENV_ID, faults="dead")
    env = gym.make(ENV_ID)
    with pytest.raises(ValueError, match="FaultSampler"):
        env.unwrapped.set_fault_severity(0.5)
    with pytest.raises(ValueError, match="sampler"):
        env.unwrapped.set_fault_sampler("gain")
    env = gym.make(ENV_ID, faults=hg.FaultSampler())
    with pytest.raises(ValueError, match="options"):
        env.reset(seed=0, options={"fault": hg.Fault.dead()})


def test_randomisation_switched_off_takes_effect_at_the_next_reset():
    dr = hg.DomainRandomisation(road_classes=None, force_limit_n=(1000.0, 1000.0))
    env = gym.make_vec(ENV_ID, num_envs=2, randomisation=dr, max_episode_steps=3, num_threads=1)
    env.reset(seed=0)
    ones = np.ones((2, 2))
    _, _, _, _, info = env.step(ones)
    assert np.allclose(np.abs(info["force"]), 1000.0)
    env.unwrapped.set_randomisation(None)
    assert env.unwrapped.randomisation is None
    _, _, _, _, info = env.step(ones)
    assert np.allclose(np.abs(info["force"]), 1000.0), "the episode under way keeps its draw"
    env.step(ones)
    env.step(ones)  # autoreset
    _, _, _, _, info = env.step(ones)
    assert np.allclose(np.abs(info["force"]), 3000.0)
    env.unwrapped.set_randomisation(dr)
    env.reset(seed=0)
    _, _, _, _, info = env.step(ones)
    assert np.allclose(np.abs(info["force"]), 1000.0)
