"""Snapshots: ``copy.deepcopy``, ``pickle`` and ``get_state``/``set_state`` of the single env, the
vector env and ``VecCore`` carry the whole state (plant, road and its RNG position, rear delay
line, preview, faults and samplers, controller memories of attached reference policies and of
residual base controllers, metrics, episode counters), so that a copy continues bit for bit."""

import copy
import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import halfcar_gym as hg
from halfcar_gym import _core
from halfcar_gym.envs import RoadSampler

ENV_ID = "halfcar_gym/HalfCar-v0"
STEPS_AFTER = 200


def _same_info(a, b):
    assert a.keys() == b.keys()
    for k in a:
        if isinstance(a[k], dict):
            _same_info(a[k], b[k])
        elif isinstance(a[k], np.ndarray) and a[k].dtype == object:
            for x, y in zip(a[k], b[k], strict=True):
                assert (x is None and y is None) or np.array_equal(x, y)
        else:
            np.testing.assert_array_equal(a[k], b[k], err_msg=k)


def _same_step(a, b):
    for x, y in zip(a[:4], b[:4], strict=True):
        np.testing.assert_array_equal(x, y)
    _same_info(a[4], b[4])


VECTOR_SETTINGS = [
    pytest.param(
        {
            "faults": hg.FaultSampler(severity=1.0),
            "randomisation": hg.DomainRandomisation(mass=0.2, damping=0.2),
        },
        "rbf_fosmc_ftc",
        id="force-faults-randomisation-ftc-reference",
    ),
    pytest.param(
        {"residual_on": "lqr", "preview": 4, "observe_fault": True, "faults": hg.FaultSampler()},
        "smc",
        id="residual-lqr-preview",
    ),
    pytest.param(
        {"action_mode": "gain", "road": RoadSampler()}, "rbf_fosmc", id="gain-rbf-python-road-sampler"
    ),
    pytest.param(
        {"action_mode": "gain", "gain_schedule": "gains_damper", "faults": hg.FaultSampler()},
        "fosmc_lqr_damper",
        id="gains-damper-lqr-tracker",
    ),
]


@pytest.mark.parametrize(("kwargs", "reference"), VECTOR_SETTINGS)
@pytest.mark.parametrize("how", ["deepcopy", "pickle", "set_state"])
def test_a_vector_copy_at_a_random_step_continues_bit_for_bit(kwargs, reference, how):
    rng = np.random.default_rng(7)
    env = gym.make_vec(
        ENV_ID, num_envs=5, vectorization_mode="vector_entry_point", max_episode_steps=60, **kwargs
    )
    policy = hg.ReferencePolicy(env, reference)
    env.reset(seed=11)
    for _ in range(int(rng.integers(20, 90))):  # past some episode ends
        actions, _ = policy.predict(None)
        env.step(np.clip(actions + rng.normal(0, 0.3, actions.shape), -1, 1))
    if how == "deepcopy":
        other, other_policy = copy.deepcopy((env, policy))
    elif how == "pickle":
        other, other_policy = pickle.loads(pickle.dumps((env, policy)))
    else:
        state = env.unwrapped.get_state()
        other, other_policy = env, policy
    noise = [rng.normal(0, 0.3, env.action_space.shape) for _ in range(STEPS_AFTER)]

    def run(e, p):
        out = []
        for n in noise:
            a, _ = p.predict(None)
            out.append(e.step(np.clip(a + n, -1, 1)))
        return out

    first = run(env, policy)
    if how == "set_state":
        env.unwrapped.set_state(state)
    second = run(other, other_policy)
    for a, b in zip(first, second, strict=True):
        _same_step(a, b)


@pytest.mark.parametrize("how", ["deepcopy", "pickle", "set_state"])
def test_a_single_env_copy_continues_bit_for_bit(how):
    env = gym.make(ENV_ID, faults=hg.FaultSampler(), preview=2, max_episode_steps=50)
    rng = np.random.default_rng(3)
    env.reset(seed=5)
    for _ in range(int(rng.integers(10, 70))):
        _, _, term, trunc, _ = env.step(rng.uniform(-1, 1, 2))
        if term or trunc:
            env.reset()
    state = env.unwrapped.get_state()
    other = {"deepcopy": copy.deepcopy, "pickle": lambda e: pickle.loads(pickle.dumps(e))}.get(
        how, lambda e: e
    )(env)
    actions = rng.uniform(-1, 1, (STEPS_AFTER, 2))

    def run(e):
        out = []
        for a in actions:
            res = e.step(a)
            out.append(res)
            if res[2] or res[3]:
                out.append(e.reset())  # an unseeded reset continues the car's seed stream
        return out

    first = run(env)
    if how == "set_state":
        env.unwrapped.set_state(state)
    second = run(other)
    assert len(first) == len(second)
    for a, b in zip(first, second, strict=True):
        if len(a) == 2:
            np.testing.assert_array_equal(a[0], b[0])
            _same_info(a[1], b[1])
        else:
            np.testing.assert_array_equal(a[0], b[0])
            assert a[1:4] == b[1:4]
            _same_info(a[4], b[4])


def test_same_step_autoreset_env_copies_too():
    env = gym.make_vec(
        ENV_ID,
        num_envs=3,
        vectorization_mode="vector_entry_point",
        autoreset_mode=AutoresetMode.SAME_STEP,
        max_episode_steps=7,
    )
    env.reset(seed=2)
    for _ in range(5):
        env.step(np.full((3, 2), 0.2))
    other = pickle.loads(pickle.dumps(env))
    assert other.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    for _ in range(20):
        _same_step(env.step(np.full((3, 2), -0.4)), other.step(np.full((3, 2), -0.4)))


def test_vec_core_pickles_alone_and_is_independent_of_the_original():
    core = _core.VecCore(3, preview=2, seed=4)
    core.reset(4)
    core.step(np.full((3, 2), 0.5))
    twin = pickle.loads(pickle.dumps(core))
    assert (twin.num_envs, twin.obs_names) == (core.num_envs, core.obs_names)
    a = core.step(np.full((3, 2), 0.1))
    core.step(np.full((3, 2), 0.9))  # moving the original does not move the copy
    b = twin.step(np.full((3, 2), 0.1))
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x, y)
    assert _core.VecCore.from_state(core.get_state()).num_envs == 3


def test_set_state_restores_in_place_with_the_attached_policies():
    env = gym.make_vec(ENV_ID, num_envs=2, vectorization_mode="vector_entry_point")
    policy = hg.ReferencePolicy(env, "rbf_fosmc")
    env.reset(seed=0)
    for _ in range(30):
        env.step(policy.predict(None)[0])
    state = env.unwrapped.get_state()
    before = [env.step(policy.predict(None)[0])[0] for _ in range(10)]
    env.unwrapped.set_state(state)
    after = [env.step(policy.predict(None)[0])[0] for _ in range(10)]
    np.testing.assert_array_equal(before, after)


def test_a_snapshot_of_another_version_or_env_raises_value_error_and_changes_nothing():
    env = gym.make_vec(ENV_ID, num_envs=2, vectorization_mode="vector_entry_point")
    env.reset(seed=0)
    state = env.unwrapped.get_state()
    core_bytes = state["core"]
    # The format version is the u32 after the 8 magic bytes.
    old = bytearray(core_bytes)
    old[8:12] = (0).to_bytes(4, "little")
    with pytest.raises(ValueError, match="snapshot version.*0.*format version 8"):
        env.unwrapped.set_state({**state, "core": bytes(old)})
    with pytest.raises(ValueError, match="env state version = 99"):
        env.unwrapped.set_state({**state, "version": 99})
    with pytest.raises(ValueError, match="snapshot version"):
        _core.VecCore.from_state(bytes(old))
    with pytest.raises(ValueError, match="magic bytes"):
        env.unwrapped._engine.core.set_state(b"not a snapshot")
    for cut in (12, 100, len(core_bytes) // 2, len(core_bytes) - 1):
        with pytest.raises(ValueError, match="corrupt"):
            _core.VecCore.from_state(core_bytes[:cut])
    with pytest.raises(ValueError, match="corrupt"):
        _core.VecCore.from_state(core_bytes + b"\0")
    other = gym.make_vec(ENV_ID, num_envs=3, vectorization_mode="vector_entry_point")
    other.reset(seed=0)
    with pytest.raises(ValueError, match="2 car.*3 cars"):
        other.unwrapped.set_state(state)
    single = gym.make(ENV_ID).unwrapped
    with pytest.raises(ValueError, match="HalfCarVectorEnv"):
        single.set_state(state)
    pickled = env.unwrapped.__getstate__()
    pickled["_halfcar_state_version"] = 0
    blank = object.__new__(type(env.unwrapped))
    with pytest.raises(ValueError, match="state version 0"):
        blank.__setstate__(pickled)
    # Nothing changed: the env still steps as it did.
    a = env.step(np.zeros((2, 2)))
    env.unwrapped.set_state(state)
    _same_step(a, env.step(np.zeros((2, 2))))


def test_random_bytes_never_crash_the_loader():
    core = _core.VecCore(2, preview=1, residual_on="lqr")
    good = bytearray(core.get_state())
    rng = np.random.default_rng(0)
    for _ in range(300):
        bad = bytearray(good)
        for i in rng.integers(12, len(bad), size=int(rng.integers(1, 6))):
            bad[int(i)] = int(rng.integers(0, 256))
        try:
            restored = _core.VecCore.from_state(bytes(bad))
        except ValueError:
            continue
        restored.reset(0)  # a snapshot that loads is a working core
        obs = restored.step(np.zeros((2, 2)))[0]
        assert obs.shape == (2, restored.obs_dim)


def test_set_state_with_another_sampler_reports_and_draws_the_snapshots():
    """A snapshot carries the fault sampler and the domain randomisation the cars draw from at
    their resets: after ``set_state`` the env reports the snapshot's (not its own) and draws as
    the snapshot's env does, reset for reset."""
    made = {
        "faults": hg.FaultSampler(severity=0.5),
        "randomisation": hg.DomainRandomisation(mass=0.2),
    }
    source = gym.make(ENV_ID, **made)
    target = gym.make(ENV_ID, faults=hg.FaultSampler(severity=1.0, kinds=["dead"]))
    source.reset(seed=1)
    target.reset(seed=2)
    target.unwrapped.set_state(source.unwrapped.get_state())
    assert repr(target.unwrapped.fault_sampler) == repr(made["faults"])
    assert target.unwrapped.fault_severity == 0.5
    assert repr(target.unwrapped.randomisation) == repr(made["randomisation"])
    for seed in (100, 101, 102):
        _, a = source.reset(seed=seed)
        _, b = target.reset(seed=seed)
        _same_info(a, b)
