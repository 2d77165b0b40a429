"""``reset(seed=[...])``: car i of a vector env on its own seed, as Gymnasium's vector envs take it.

Car i of ``make_vec(...).reset(seed=seeds)`` must follow ``make().reset(seed=seeds[i])`` step for
step, for any seeds (repeated, decreasing, smaller than i), with the Python road/fault samplers
drawing from the car's own seed; a ``None`` entry keeps that car's own next seed; a bad list
names the entry and changes nothing.
"""

import gymnasium as gym
import numpy as np
import pytest

import halfcar_gym as hg
from halfcar_gym import scenarios
from halfcar_gym.evaluate import run_env
from halfcar_gym.policies import ReferencePolicy
from halfcar_gym.sb3 import to_sb3

ENV_ID = "halfcar_gym/HalfCar-v0"


def _rough_road(rng):
    """A Python road sampler: the road class drawn from the car's generator."""
    return hg.Road.iso8608(["C", "D", "E"][int(rng.integers(3))], 25.0)


def _fault(rng):
    return hg.Fault.gain(float(rng.uniform(0.3, 1.0)), float(rng.uniform(0.3, 1.0)))


@pytest.mark.parametrize("seeds", [[5, 0, 5, 1], [3, 2, 1, 0], [0, 0, 0, 0]])
def test_each_car_follows_the_single_env_on_its_seed(seeds):
    kwargs = dict(road=_rough_road, faults=_fault, max_episode_steps=25)
    venv = gym.make_vec(ENV_ID, num_envs=len(seeds), **kwargs)
    singles = [hg.envs.HalfCarEnv(**kwargs) for _ in seeds]
    vobs, _ = venv.reset(seed=seeds)
    for i, env in enumerate(singles):
        obs, _ = env.reset(seed=seeds[i])
        np.testing.assert_array_equal(vobs[i], obs, err_msg=f"car {i}")
    rng = np.random.default_rng(1)
    done = np.zeros(len(seeds), dtype=bool)
    for k in range(60):  # past two autoresets: the next episodes' roads and faults too
        a = np.tile(rng.uniform(-0.3, 0.3, size=2), (len(seeds), 1)).astype(np.float32)
        vobs, vrew, vterm, vtrunc, _ = venv.step(a)
        for i, env in enumerate(singles):
            if done[i]:
                obs, rew = env.reset()[0], 0.0
                term = trunc = False
            else:
                obs, rew, term, trunc, _ = env.step(a[i])
            np.testing.assert_array_equal(vobs[i], obs, err_msg=f"car {i} step {k}")
            assert vrew[i] == rew
            done[i] = term or trunc
    # Equal seeds under equal actions give equal cars.
    if seeds == [0, 0, 0, 0]:
        assert all(np.array_equal(vobs[0], vobs[i]) for i in range(4))


def test_int_seed_is_the_consecutive_list():
    a = gym.make_vec(ENV_ID, num_envs=3, road=_rough_road)
    b = gym.make_vec(ENV_ID, num_envs=3, road=_rough_road)
    np.testing.assert_array_equal(a.reset(seed=10)[0], b.reset(seed=[10, 11, 12])[0])
    for _ in range(30):
        act = np.full((3, 2), 0.1, dtype=np.float32)
        np.testing.assert_array_equal(a.step(act)[0], b.step(act)[0])


def test_none_entry_keeps_the_cars_own_next_seed():
    a = gym.make_vec(ENV_ID, num_envs=3, road=_rough_road)
    b = gym.make_vec(ENV_ID, num_envs=3, road=_rough_road)
    a.reset(seed=4)
    b.reset(seed=4)
    obs_a, _ = a.reset()  # every car its own next seed
    obs_b, _ = b.reset(seed=[None, 9, None])
    for i in (0, 2):
        np.testing.assert_array_equal(obs_a[i], obs_b[i])
    single = hg.envs.HalfCarEnv(road=_rough_road)
    np.testing.assert_array_equal(obs_b[1], single.reset(seed=9)[0])


def test_seed_list_with_a_mask_reseeds_only_the_masked_cars():
    venv = gym.make_vec(ENV_ID, num_envs=3, road=_rough_road)
    before, _ = venv.reset(seed=0)
    obs, _ = venv.reset(seed=[7, 8, 9], options={"reset_mask": np.array([False, True, False])})
    np.testing.assert_array_equal(obs[0], before[0])
    np.testing.assert_array_equal(obs[1], hg.envs.HalfCarEnv(road=_rough_road).reset(seed=8)[0])


@pytest.mark.parametrize(
    "seed, match",
    [
        ([1, 2], r"list of 2: expected one seed \(or None\) per car, 3"),
        ([1, -1, 2], r"seed\[1\] = -1"),
        ([1, 2.5, 3], r"seed\[1\] = 2.5"),
        ([1, True, 3], r"seed\[1\] = True"),
        ("abc", "expected None, an integer >= 0 or a list of 3 seeds"),
        (1.5, "expected None, an integer >= 0 or a list of 3 seeds"),
    ],
)
def test_bad_seed_list_names_the_entry_and_changes_nothing(seed, match):
    venv = gym.make_vec(ENV_ID, num_envs=3, road=_rough_road)
    ref = gym.make_vec(ENV_ID, num_envs=3, road=_rough_road)
    venv.reset(seed=1)
    ref.reset(seed=1)
    with pytest.raises(ValueError, match=match):
        venv.reset(seed=seed)
    act = np.zeros((3, 2), dtype=np.float32)
    for _ in range(5):
        np.testing.assert_array_equal(venv.step(act)[0], ref.step(act)[0])


def test_single_env_rejects_a_seed_list():
    with pytest.raises(ValueError, match="expected None or an integer"):
        hg.envs.HalfCarEnv().reset(seed=[1])


def test_native_core_takes_a_seed_list():
    venv = gym.make_vec(ENV_ID, num_envs=2)
    core = venv.unwrapped._engine.core
    with pytest.raises(ValueError, match="list of 2 such integers"):
        core.reset([1, 2, 3], None)
    with pytest.raises(ValueError, match="list of 2 such integers"):
        core.reset([1, -2], None)
    obs, _ = core.reset([3, None], None)
    np.testing.assert_array_equal(obs[0], hg.envs.HalfCarEnv().reset(seed=3)[0])


def test_sb3_adapter_per_car_seeds_smaller_than_the_index():
    venv = to_sb3(gym.make_vec(ENV_ID, num_envs=3, road=_rough_road))
    venv._seeds = [5, 0, 1]  # SB3 keeps per-car seeds here (VecEnv.seed sets consecutive ones)
    obs = venv.reset()
    for i, s in enumerate([5, 0, 1]):
        np.testing.assert_array_equal(obs[i], hg.envs.HalfCarEnv(road=_rough_road).reset(seed=s)[0])


def test_run_env_repeats_a_seed_at_any_index():
    scenario = scenarios.load("paper-healthy")[0]

    def lqr(env):
        return ReferencePolicy(env, "lqr")

    (rows,) = run_env(lqr, [(scenario, [3, 0, 3])], duration=1.0)
    assert rows[0]["cost"] == rows[2]["cost"] != rows[1]["cost"]
    (alone,) = run_env(lqr, [(scenario, [0])], duration=1.0)
    assert rows[1]["cost"] == alone[0]["cost"]
