"""Reliability, round two (issue 19): each failure an adversarial user found, as a test of the
behaviour that replaced it (items 1-12; the scenario-file and Ray items are in
test_scenarios_bounds.py and test_executor_errors.py)."""

import math
import re
import signal
import subprocess
import sys
import textwrap
import time

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.error import ClosedEnvironmentError, ResetNeeded
from gymnasium.vector import AutoresetMode

import halfcar_gym as hg
from halfcar_gym.envs import HalfCarEnv, RoadSampler

ENV_ID = "halfcar_gym/HalfCar-v0"


def make_vec(n=2, **kw):
    return gym.make_vec(ENV_ID, num_envs=n, vectorization_mode="vector_entry_point", **kw)


# ---- 1. RoadProfile.from_csv is bounded before allocating ---------------------------------------
def test_from_csv_with_a_tiny_time_step_is_refused_naming_dt(tmp_path):
    path = tmp_path / "road.csv"
    path.write_text("time,height\n0,0\n1e-12,0.1\n1,0\n")
    with pytest.raises(ValueError, match=r"dt = 1e-12 .*smallest time step.*at most 67108864 samples"):
        hg.RoadProfile.from_csv(path)
    normal = tmp_path / "normal.csv"
    normal.write_text("time,height\n0,0\n0.5,0.1\n1,0\n")
    with pytest.raises(ValueError, match=r"dt = 1e-12.*at most 67108864 samples"):
        hg.RoadProfile.from_csv(normal, dt=1e-12)
    # Within the cap it loads (0.5 s steps resampled at 1 ms: 1001 samples).
    assert hg.RoadProfile.from_csv(normal, dt=1e-3).duration == pytest.approx(1.0)


# ---- 2. Ctrl-C stops long Rust calls within a second ------------------------------------------
INTERRUPTIBLE = {
    "passive": 'hg.simulate("passive", duration=1e9, record=False)',
    "lqr": 'hg.simulate("lqr", duration=1e9, record=False)',
    "ftc-10ms": 'hg.simulate("rbf_fosmc_ftc", duration=1e9, record=False, control_period=0.01)',
    "callable": "hg.simulate(lambda x: (0.0, 0.0), duration=1e9, record=False)",
}


@pytest.mark.parametrize("name", sorted(INTERRUPTIBLE))
def test_ctrl_c_stops_a_long_simulation_within_a_second(name):
    code = textwrap.dedent(
        f"""
        import sys, time, halfcar_gym as hg
        print("ready", flush=True)
        try:
            {INTERRUPTIBLE[name]}
        except KeyboardInterrupt:
            print("interrupted", time.monotonic(), flush=True)
            sys.exit(3)
        sys.exit(0)
        """
    )
    with subprocess.Popen(
        [sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    ) as proc:
        try:
            assert proc.stdout.readline().strip() == "ready"
            time.sleep(1.0)  # well inside the Rust loop
            assert proc.poll() is None, "the run ended on its own"
            sent = time.monotonic()
            proc.send_signal(signal.SIGINT)
            line = proc.stdout.readline().split()
            _, err = proc.communicate(timeout=10)
            assert proc.returncode == 3, err
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.communicate()
    assert line[0] == "interrupted"
    assert float(line[1]) - sent < 1.0, f"KeyboardInterrupt {float(line[1]) - sent:.2f} s after SIGINT"


# ---- 3. corrupt snapshots are refused ----------------------------------------------------------
def _mutations(good: bytes, count: int, seed: int):
    rng = np.random.default_rng(seed)
    for k in range(count):
        bad = bytearray(good)
        if k % 2 == 0:  # one flipped bit
            i = int(rng.integers(0, len(bad)))
            bad[i] ^= 1 << int(rng.integers(0, 8))
        else:  # a short overwrite of 1-8 bytes
            i = int(rng.integers(0, len(bad) - 8))
            for j in range(int(rng.integers(1, 9))):
                bad[i + j] = int(rng.integers(0, 256))
        if bytes(bad) != good:
            yield bytes(bad)


def test_200_random_mutations_of_a_snapshot_are_all_refused():
    env = make_vec(3, faults=hg.FaultSampler(), preview=2, residual_on="lqr")
    env.reset(seed=1)
    for _ in range(30):
        env.step(np.full((3, 2), 0.3))
    state = env.unwrapped.get_state()
    before = env.unwrapped._engine.core.get_state()
    refused = 0
    for bad in _mutations(state["core"], 200, seed=4):
        with pytest.raises(ValueError, match="snapshot"):
            env.unwrapped.set_state({**state, "core": bad})
        refused += 1
    assert refused >= 190
    assert env.unwrapped._engine.core.get_state() == before, "a refused snapshot changed the env"
    for cut in (len(state["core"]) - 1, len(state["core"]) // 3):
        with pytest.raises(ValueError, match="corrupt"):
            env.unwrapped.set_state({**state, "core": state["core"][:cut]})
    with pytest.raises(ValueError, match="corrupt"):
        env.unwrapped.set_state({**state, "core": state["core"] + b"\0"})


# ---- 4. a snapshot of a differently configured env is refused, naming what differs ------------
DIFFERENT = [
    ({"reward_weights": {"effort": 0.5}}, r"reward_weights\['effort'\]: 0.01 here, 0.5 in the snapshot"),
    ({"max_episode_steps": 500}, "max_episode_steps: 1000 here, 500 in the snapshot"),
    ({"control_period": 0.02}, r"control_period: 0.01 s here, 0.02 s in the snapshot"),
    ({"dt": 5e-4}, "dt: 0.001 here, 0.0005 in the snapshot"),
    ({"road": hg.Road.iso8608("C")}, "road: "),
    ({"faults": hg.Fault.gain(0.5, 0.5)}, "faults: "),
    ({"terminate_on_travel": False}, "terminate_on_travel: true here, false in the snapshot"),
    ({"action_mode": "gain", "k_max": (8.0, 5.0)}, r"k_max: \[2.4, 2.4\] here, \[8.0, 5.0\]"),
    ({"road": RoadSampler()}, "road sampler: 'None' here, .halfcar_gym.envs._engine.RoadSampler"),
]


@pytest.mark.parametrize(("changed", "message"), DIFFERENT)
def test_a_snapshot_of_a_differently_configured_env_is_refused(changed, message):
    base = {"action_mode": "gain"} if "k_max" in changed else {}
    theirs = make_vec(2, **changed)
    theirs.reset(seed=0)
    ours = make_vec(2, **base)
    ours.reset(seed=0)
    before = ours.unwrapped.get_state()
    with pytest.raises(ValueError, match="differently configured") as e:
        ours.unwrapped.set_state(theirs.unwrapped.get_state())
    assert re.search(message, str(e.value)), str(e.value)
    after = ours.unwrapped.get_state()
    assert after["core"] == before["core"]
    # The single env refuses the same.
    one, other = gym.make(ENV_ID, **base).unwrapped, gym.make(ENV_ID, **changed).unwrapped
    one.reset(seed=0)
    other.reset(seed=0)
    with pytest.raises(ValueError, match="differently configured"):
        one.set_state(other.get_state())


@pytest.mark.parametrize("mode", [AutoresetMode.SAME_STEP, AutoresetMode.DISABLED])
def test_a_snapshot_of_another_autoreset_mode_is_refused(mode):
    theirs = make_vec(2, autoreset_mode=mode, max_episode_steps=3)
    theirs.reset(seed=0)
    ours = make_vec(2, max_episode_steps=3)
    ours.reset(seed=0)
    with pytest.raises(ValueError, match="autoreset"):
        ours.unwrapped.set_state(theirs.unwrapped.get_state())
    # Ours still ends and autoresets its episodes as NEXT_STEP does.
    for _ in range(3):
        _, _, _, trunc, _ = ours.step(np.zeros((2, 2)))
    assert trunc.all()
    _, reward, term, trunc, _ = ours.step(np.ones((2, 2)))
    assert not trunc.any() and not term.any() and (reward == 0).all()


# ---- 5. Python samplers draw once per episode: single env == native vector env ----------------
def test_a_python_road_sampler_gives_the_single_env_the_vector_envs_episodes():
    kw = {"road": RoadSampler(), "max_episode_steps": 4}
    single = gym.make(ENV_ID, **kw)
    native = make_vec(1, **kw)
    obs_s, _ = single.reset(seed=3)
    obs_v, _ = native.reset(seed=3)
    np.testing.assert_array_equal(obs_s, obs_v[0])
    rng = np.random.default_rng(0)
    for _ in range(4):  # four episodes, each ended by truncation
        for _ in range(4):
            a = rng.uniform(-1, 1, 2)
            o_s, r_s, _, tr_s, _ = single.step(a)
            o_v, r_v, _, tr_v, _ = native.step(a[None])
            np.testing.assert_array_equal(o_s, o_v[0])
            assert r_s == r_v[0]
        assert tr_s and tr_v[0]
        obs_s, _ = single.reset()
        obs_v = native.step(np.zeros((1, 2)))[0]  # the next-step autoreset
        np.testing.assert_array_equal(obs_s, obs_v[0])


# ---- 6. gym.make(max_episode_steps=N) is make_vec(max_episode_steps=N) -------------------------
def test_gym_make_max_episode_steps_is_the_envs_own_limit():
    bump = hg.Road.bump(height_m=0.25, length_m=2.0, start_s=0.05)
    single = gym.make(ENV_ID, max_episode_steps=50, road=bump)
    native = make_vec(1, max_episode_steps=50, road=bump)
    assert single.unwrapped._engine.cfg["max_episode_steps"] == 50
    assert single.unwrapped.spec.kwargs["max_episode_steps"] == 50
    single.reset(seed=0)
    native.reset(seed=0)
    for k in range(50):
        a = np.array([1.0, -1.0]) if k % 20 < 10 else np.array([-1.0, 1.0])
        _, r_s, te_s, tr_s, _ = single.step(a)
        _, r_v, te_v, tr_v, _ = native.step(a[None])
        assert (r_s, te_s, tr_s) == (r_v[0], te_v[0], tr_v[0]), k
        if te_s or tr_s:
            break
    assert te_s or tr_s


def test_set_state_into_a_fresh_gym_make_env_steps_at_once():
    first = gym.make(ENV_ID)
    first.reset(seed=2)
    for _ in range(5):
        first.step(np.array([0.2, -0.1]))
    state = first.unwrapped.get_state()
    fresh = gym.make(ENV_ID)
    fresh.unwrapped.set_state(state)
    a = np.array([0.3, 0.3])
    np.testing.assert_array_equal(fresh.step(a)[0], first.step(a)[0])


# ---- 7. step before reset and after the end of an episode --------------------------------------
def test_single_env_step_before_reset_or_after_the_end_raises_reset_needed():
    env = HalfCarEnv(max_episode_steps=2)
    with pytest.raises(ResetNeeded, match="before reset"):
        env.step(np.zeros(2))
    env.reset(seed=0)
    env.step(np.zeros(2))
    assert env.step(np.zeros(2))[3]  # truncated
    with pytest.raises(ResetNeeded, match="episode ended"):
        env.step(np.zeros(2))
    env.reset()
    env.step(np.zeros(2))


# ---- 8. seeds ---------------------------------------------------------------------------------
@pytest.mark.parametrize("seed", [2**70, -1, "x", 1.5])
def test_a_bad_reset_seed_raises_value_error_and_leaves_np_random_alone(seed):
    env = HalfCarEnv()
    env.reset(seed=1)
    before = env.np_random.bit_generator.state
    with pytest.raises(ValueError, match="seed"):
        env.reset(seed=seed)
    assert env.np_random.bit_generator.state == before


@pytest.mark.parametrize(("seed", "error"), [(-1, ValueError), (2**70, ValueError), ("x", TypeError)])
def test_a_bad_simulate_seed_names_seed(seed, error):
    with pytest.raises(error, match=r"seed = .*\[0, 2\*\*64 - 1\]"):
        hg.simulate("passive", duration=0.01, seed=seed)
    assert hg.simulate("passive", duration=0.01, seed=2**64 - 1).diverged_at is None


# ---- 9. bad per-car reset options change nothing ---------------------------------------------
@pytest.mark.parametrize(
    ("key", "good"), [("fault", lambda: hg.Fault.dead()), ("road", lambda: hg.Road.flat())]
)
def test_a_bad_per_car_reset_option_is_not_partly_applied(key, good):
    env = make_vec(2)
    env.reset(seed=0)
    before = env.unwrapped.get_state()["core"]
    with pytest.raises(TypeError, match=rf"options\['{key}'\]\[1\] = 5"):
        env.reset(options={key: [good(), 5]})
    assert env.unwrapped.get_state()["core"] == before
    _, info = env.reset(seed=0)
    fresh = make_vec(2)
    _, info_fresh = fresh.reset(seed=0)
    np.testing.assert_array_equal(info["fault_effectiveness"], info_fresh["fault_effectiveness"])
    np.testing.assert_array_equal(info["road"], info_fresh["road"])


def test_reset_options_that_are_not_a_dict_raise_type_error():
    for env in (HalfCarEnv(), make_vec(2)):
        with pytest.raises(TypeError, match="options = 'junk'"):
            env.reset(options="junk")


# ---- 10. close, complex actions, readable ranges -----------------------------------------------
@pytest.mark.parametrize("vector", [False, True])
def test_a_closed_env_refuses_step_reset_and_snapshots(vector):
    env = make_vec(2) if vector else HalfCarEnv()
    env.reset(seed=0)
    action = np.zeros((2, 2)) if vector else np.zeros(2)
    env.close()
    env.close()  # twice is harmless
    for call in (lambda: env.step(action), lambda: env.reset(seed=0), env.get_state):
        with pytest.raises(ClosedEnvironmentError, match="closed"):
            call()


def test_complex_actions_are_refused():
    env = HalfCarEnv()
    env.reset(seed=0)
    with pytest.raises(TypeError, match="complex"):
        env.step(np.array([0.1 + 1j, 0.0]))
    vec = make_vec(2)
    vec.reset(seed=0)
    with pytest.raises(TypeError, match="complex"):
        vec.step(np.zeros((2, 2), dtype=complex))


def test_the_residual_scale_range_is_written_readably():
    with pytest.raises(ValueError) as e:
        HalfCarEnv(residual_on="lqr", residual_scale=2.0)
    assert "residual_scale = 2 is out of range: expected (0, 1]" in str(e.value)
    assert len(str(e.value)) < 200


# ---- 11. simulate: unstable steps, divergence, whole durations ---------------------------------
def test_simulate_refuses_a_plant_step_beyond_the_stable_range():
    with pytest.raises(ValueError, match=r"dt = 0.5 is out of range: expected \(0, 0.01\]"):
        hg.simulate("passive", duration=1.0, dt=0.5)
    with pytest.raises(ValueError, match=r"dt = 0.5 .*\(0, 0.01\]"):
        HalfCarEnv(dt=0.5, control_period=0.5)


def test_simulate_refuses_a_duration_that_is_not_whole_plant_steps():
    with pytest.raises(ValueError, match=r"duration = 0.0015 .*whole multiple of dt = 0.001"):
        hg.simulate("passive", duration=1.5e-3)
    assert hg.simulate("passive", duration=2e-3).series["t"].shape == (2,)


def test_simulate_reports_a_state_beyond_physical_bounds_as_diverged():
    # A body launched at 150 m/s: beyond the bounds at once (before, the run went on to 1e72).
    r = hg.simulate("passive", duration=1.0, initial_state=[0, 0, 0, 0, 150.0, 0, 0, 0])
    assert r.diverged_at == pytest.approx(1e-3)
    assert hg.simulate("passive", duration=1.0).diverged_at is None


# ---- 12. long runs stay finite ----------------------------------------------------------------
def test_the_fault_tolerant_controller_stays_finite_for_3000_s():
    r = hg.simulate("rbf_fosmc_ftc", duration=3000, record=False)
    assert r.diverged_at is None
    assert all(math.isfinite(v) for v in r.metrics.values())
    assert 0.4 < r.metrics["body_acc"] < 0.7


FAULTS = {
    "healthy": None,
    "gain": lambda: hg.Fault.gain(0.5, 0.5, onset=1.0),
    "bias": lambda: hg.Fault.bias(300.0, -300.0, onset=1.0),
    "stuck": lambda: hg.Fault.stuck(onset=1.0),
    "dead": lambda: hg.Fault.dead(onset=1.0),
    "intermittent": lambda: hg.Fault.intermittent(onset=1.0),
    "drift": lambda: hg.Fault.drift(onset=1.0),
}


@pytest.mark.parametrize("controller", hg.CONTROLLER_NAMES)
def test_every_controller_stays_finite_under_every_fault_kind(controller):
    # CI-sized (120 s each at the 1 ms default); scripts/reliability/long_run.py runs the full hour
    # (docs/reliability.md).
    for fault, make in FAULTS.items():
        r = hg.simulate(controller, duration=120.0, fault=None if make is None else make(), record=False)
        assert r.diverged_at is None, (controller, fault)
        assert all(math.isfinite(v) for v in r.metrics.values()), (controller, fault)
