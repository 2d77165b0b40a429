"""Car i of make_vec(num_envs=N).reset(seed=s) follows make().reset(seed=s+i) step for step."""

import gymnasium as gym
import numpy as np
import pytest

import halfcar_gym as hg
from halfcar_gym.envs import HalfCarEnv

ENV_ID = "halfcar_gym/HalfCar-v0"
STEPS = 60


@pytest.mark.parametrize("action_mode", ["force", "gain", "gains_damper", "gains_damper_residual"])
@pytest.mark.parametrize("num_envs", [1, 4, 33])
@pytest.mark.parametrize("horizon", [None, 20])
def test_vector_matches_single(action_mode, num_envs, horizon):
    # A rough road, so that terminations and autoresets happen; with horizon=20 truncations too.
    kwargs = dict(action_mode=action_mode, road=hg.Road.iso8608("E", 25.0), preview=2)
    if action_mode != "force":
        # Gains well past the default band, so that the rough road ends episodes.
        schedule = "gains" if action_mode == "gain" else "gains_damper"
        kwargs.update(action_mode="gain", gain_schedule=schedule, k_max=(10.0, 5.0))
        if action_mode == "gains_damper_residual":  # a residual on the damper tracker
            kwargs.update(residual_on="fosmc_lqr_damper", residual_scale=1.0)
    seed = 17
    if horizon is None:
        venv = gym.make_vec(ENV_ID, num_envs=num_envs, num_threads=2, **kwargs)
        singles = [gym.make(ENV_ID, **kwargs) for _ in range(num_envs)]
    else:
        # gymnasium.make consumes max_episode_steps (its TimeLimit wrapper), so the env's own
        # horizon, which also sets the termination penalty, is given to the class directly.
        venv = gym.make_vec(ENV_ID, num_envs=num_envs, num_threads=2, max_episode_steps=horizon, **kwargs)
        singles = [HalfCarEnv(max_episode_steps=horizon, **kwargs) for _ in range(num_envs)]
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1.2, 1.2, size=(STEPS, num_envs, venv.single_action_space.shape[0])).astype(
        np.float32
    )

    vobs, vinfo = venv.reset(seed=seed)
    for i, env in enumerate(singles):
        obs, info = env.reset(seed=seed + i)
        np.testing.assert_array_equal(vobs[i], obs)
    done = np.zeros(num_envs, dtype=bool)
    ends = 0
    for k in range(STEPS):
        vobs, vrew, vterm, vtrunc, vinfo = venv.step(actions[k])
        for i, env in enumerate(singles):
            if done[i]:
                obs, info = env.reset()
                rew, term, trunc = 0.0, False, False
            else:
                obs, rew, term, trunc, info = env.step(actions[k, i])
            np.testing.assert_array_equal(vobs[i], obs, err_msg=f"car {i} step {k}")
            assert vrew[i] == rew, (i, k)
            assert (vterm[i], vtrunc[i]) == (term, trunc), (i, k)
            np.testing.assert_array_equal(vinfo["state"][i], info["state"])
            assert vinfo["body_acc"][i] == info["body_acc"]
            done[i] = term or trunc
            ends += term or trunc
    assert ends > 0 or (num_envs == 1 and horizon is None)


def test_thread_count_does_not_change_trajectories():
    out = []
    for threads in (1, 2):
        venv = gym.make_vec(ENV_ID, num_envs=64, num_threads=threads, max_episode_steps=15)
        venv.reset(seed=5)
        rng = np.random.default_rng(1)
        rows = []
        for _ in range(40):
            obs, rew, *_ = venv.step(rng.uniform(-1, 1, size=(64, 2)))
            rows.append((obs, rew))
        out.append(rows)
    for (o1, r1), (o2, r2) in zip(*out, strict=True):
        np.testing.assert_array_equal(o1, o2)
        np.testing.assert_array_equal(r1, r2)


def test_reset_options_set_road_and_fault_per_car():
    venv = gym.make_vec(ENV_ID, num_envs=2)
    faults = [hg.Fault.none(), hg.Fault.dead()]
    venv.reset(seed=0, options={"fault": faults, "road": hg.Road.flat()})
    obs, rew, term, trunc, info = venv.step(np.ones((2, 2)))
    np.testing.assert_array_equal(info["fault_effectiveness"], [[1, 1], [0, 0]])
    np.testing.assert_array_equal(info["road"], np.zeros((2, 2)))
    np.testing.assert_array_equal(info["force"][1], [0.0, 0.0])
    assert info["force"][0][0] == pytest.approx(3000.0)
