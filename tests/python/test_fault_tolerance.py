"""Fault tolerance from the sensors: the stuck model (no command can pick the stuck force), the
fault labels in info (single and vector env alike), the FaultSampler's single-actuator draws,
lqg_ftc's diagnosis through ReferencePolicy, the linear-plant invariant under faults (the told
optimum is not beaten) and the ``halfcar-gym fdi`` command."""

import json

import gymnasium as gym
import numpy as np
import pytest
import scipy.stats

import halfcar_gym as hg
from halfcar_gym import cli
from halfcar_gym._registration import BENCHMARK_ENV_ID

ENV_ID = "halfcar_gym/HalfCar-v0"
LINEAR = {"ksn_front": 0.0, "ksn_rear": 0.0, "csn_front": 0.0, "csn_rear": 0.0}


def _vec(cars, **kwargs):
    return gym.make_vec(BENCHMARK_ENV_ID, num_envs=cars, vectorization_mode="vector_entry_point",
                        action_mode="force", **kwargs)  # fmt: skip


@pytest.mark.parametrize("name", ["lqr_fault_aware", "lqg_ftc", "lqr"])
def test_a_stuck_actuator_keeps_the_force_delivered_before_the_onset(name):
    """Whatever is commanded at or after the onset (a told controller included), the stuck rear
    delivers the force of the period before it, and the label says so."""
    env = _vec(3, faults=hg.Fault.stuck(False, True, onset=1.0), max_episode_steps=200)
    obs, _ = env.reset(seed=41)
    policy = hg.ReferencePolicy(env, name)
    forces, commands, labels = [], [], []
    for _ in range(200):
        actions, _ = policy.predict(obs)
        obs, _, _, _, info = env.step(actions)
        forces.append(info["force"][:, 1].copy())
        commands.append(actions[:, 1].copy())
        labels.append(info["fault_stuck_force_n"][:, 1].copy())
    forces, commands, labels = np.array(forces), np.array(commands), np.array(labels)
    before = forces[99]  # the period [0.99, 1.00) s
    np.testing.assert_array_equal(forces[100:], np.broadcast_to(before, forces[100:].shape))
    np.testing.assert_array_equal(labels[100:], np.broadcast_to(before, labels[100:].shape))
    assert np.all(labels[:99] == 0.0)
    assert np.ptp(commands[100:], axis=0).min() > 0 or name == "lqr_fault_aware"


def test_fault_labels_agree_between_single_and_vector_env():
    fault = hg.Fault.split(
        front=hg.Fault.bias(-320.0, 0.0, onset=0.2), rear=hg.Fault.stuck(False, True, onset=0.3)
    )
    single = gym.make(ENV_ID, action_mode="force", faults=fault, max_episode_steps=60)
    vec = gym.make_vec(ENV_ID, num_envs=2, vectorization_mode="vector_entry_point", action_mode="force",
                       faults=fault, max_episode_steps=60)  # fmt: skip
    single.reset(seed=5)
    vec.reset(seed=[5, 6])
    rng = np.random.default_rng(0)
    for _ in range(50):
        a = rng.uniform(-0.2, 0.2, size=2).astype(np.float32)
        _, _, _, _, i1 = single.step(a)
        _, _, _, _, iv = vec.step(np.stack([a, a]))
        for key in ("fault_bias_n", "fault_stuck_force_n", "fault_active"):
            np.testing.assert_array_equal(i1[key], iv[key][0], err_msg=key)
    assert i1["fault_bias_n"].tolist() == [-320.0, 0.0]
    assert i1["fault_stuck_force_n"][0] == 0.0 and i1["fault_stuck_force_n"][1] != 0.0


def test_fault_sampler_fails_one_actuator_on_request():
    front = hg.FaultSampler(failure_probability=1.0, actuators="front")
    assert front.actuators == "front" and hg.FaultSampler(**front.to_dict()) == front
    one = hg.FaultSampler(failure_probability=1.0, actuators="one")
    sides = set()
    for seed in range(200):
        f = front.draw(seed)
        assert f.rear == hg.Fault.none().rear and f.front["kind"] != "none"
        g = one.draw(seed)
        failed = [g.front["kind"] != "none", g.rear["kind"] != "none"]
        assert sum(failed) == 1
        sides.add(failed.index(True))
    assert sides == {0, 1}
    # The same numbers for the kept actuator: "front" keeps both's front draw.
    both = hg.FaultSampler(failure_probability=1.0)
    assert both.draw(3).front == front.draw(3).front
    with pytest.raises(ValueError, match="actuators"):
        hg.FaultSampler(actuators="middle")
    with pytest.raises(ValueError, match="actuators"):
        front.actuators = "left"
    assert front.actuators == "front"


def test_lqg_ftc_reports_its_diagnosis_and_lqg_none():
    env = _vec(2, faults=hg.Fault.bias(400.0, 0.0, onset=0.5), max_episode_steps=100)
    obs, _ = env.reset(seed=3)
    ftc, lqg = hg.ReferencePolicy(env, "lqg_ftc"), hg.ReferencePolicy(env, "lqg")
    for _ in range(100):
        actions, _ = ftc.predict(obs)
        lqg.predict(obs)
        obs, *_ = env.step(actions)
    assert lqg.diagnosis() is None
    d = ftc.diagnosis()
    assert d["alarm"].dtype == bool and d["alarm"].shape == (2, 2)
    assert d["alarm"][:, 0].all() and not d["alarm"][:, 1].any()
    assert (d["kind"][:, 0] == hg.FAULT_KIND_NAMES.index("bias")).all()
    np.testing.assert_allclose(d["bias_n"][:, 0], 400.0, atol=1.0)
    single = gym.make(ENV_ID, action_mode="force")
    single.reset(seed=0)
    p = hg.ReferencePolicy(single, "lqg_ftc")
    p.predict(None)
    assert p.diagnosis()["effectiveness"].shape == (2,)
    p.close()
    with pytest.raises(ValueError, match="closed"):
        p.diagnosis()


def _cost(name, fault, cars=12, seed=7300):
    env = _vec(cars, faults=fault, params=LINEAR)
    obs, _ = env.reset(seed=seed)
    policy = hg.ReferencePolicy(env, name)
    total = np.zeros(cars)
    steps = env.unwrapped._engine.cfg["max_episode_steps"]
    for _ in range(steps):
        actions, _ = policy.predict(obs)
        obs, reward, *_ = env.step(actions)
        total -= reward
    return total / steps


@pytest.mark.parametrize(
    "fault",
    [
        hg.Fault.bias(500.0, 0.0, onset=1.0),
        hg.Fault.dead(False, True, onset=1.0),
        hg.Fault.gain(0.3, 1.0, onset=1.0),
    ],
    ids=["bias-front", "dead-rear", "gain-front"],
)
def test_the_told_optimum_is_not_beaten_on_the_linear_plant(fault):
    """Where lqr_fault_aware is told the fault, lqg_ftc (which must find it) is not below it beyond
    the paired 95 % CI on the plant both model; and it comes within 0.03 × passive of it."""
    told, ftc, passive = (_cost(n, fault) for n in ("lqr_fault_aware", "lqg_ftc", "passive"))
    diff = ftc - told
    half = scipy.stats.t.ppf(0.975, len(diff) - 1) * diff.std(ddof=1) / np.sqrt(len(diff))
    assert diff.mean() + half > 0, (diff.mean(), half)
    assert (diff / passive).mean() < 0.03, (diff / passive).mean()


def test_fdi_command_writes_scores(tmp_path, capsys):
    out = tmp_path / "fdi"
    argv = ["fdi", "--quick", "--kinds", "bias,dead", "--cars", "2", "--healthy-cars", "2", "--no-progress"]
    assert cli.main([*argv, "--out", str(out)]) == 0
    data = json.loads((out / "fdi.json").read_text())
    assert set(data) >= {"healthy", "kinds", "confusion"}
    assert data["healthy"]["false_alarms_per_hour"] == 0.0
    for kind in ("bias", "dead"):
        k = data["kinds"][kind]
        assert k["events"] == 4 and k["isolation_accuracy"] == 1.0 and k["missed_detection_rate"] == 0.0
        assert 0 < k["detection_delay_median_s"] <= 0.1
    assert (out / "fdi.md").read_text().startswith("# reference detector")
    assert (out / "fdi_delay.png").stat().st_size > 0
    assert "| bias |" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("extra", "field"),
    [(["--kinds", "melted"], "--kinds"), (["--seed", "-1"], "--seed"), (["--cars", "0"], "--cars"),
     (["--detector", "nowhere:thing"], "--detector"), (["--detector", "plain"], "--detector")],
)  # fmt: skip
def test_fdi_command_refuses_bad_input_in_one_line_and_writes_nothing(tmp_path, capsys, extra, field):
    out = tmp_path / "bad"
    assert cli.main(["fdi", "--quick", "--no-progress", "--out", str(out), *extra]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and field in err[0], err
    assert not any(out.iterdir()) if out.exists() else True


def test_the_sensors_damper_tracker_reports_lqg_ftcs_diagnosis():
    """fosmc_lqg_ftc_damper's weights track lqg_ftc (whose filter takes the commands applied): on
    a dead front it raises the alarm and diagnoses the kind, in gain mode."""
    env = gym.make_vec(ENV_ID, num_envs=2, vectorization_mode="vector_entry_point", action_mode="gain",
                       gain_schedule="gains_damper", faults=hg.Fault.dead(True, False, onset=0.5),
                       max_episode_steps=150)  # fmt: skip
    obs, _ = env.reset(seed=8)
    policy = hg.ReferencePolicy(env, "fosmc_lqg_ftc_damper")
    for _ in range(150):
        actions, _ = policy.predict(obs)
        obs, *_ = env.step(actions)
    d = policy.diagnosis()
    assert d["alarm"][:, 0].all() and not d["alarm"][:, 1].any()
    assert (d["kind"][:, 0] == hg.FAULT_KIND_NAMES.index("dead")).all()


def test_observe_diagnosis_shows_what_lqg_ftc_diagnoses():
    """The env's observe_diagnosis runs the reference detector on the applied commands: driven by
    lqg_ftc, its six entries are lqg_ftc's own diagnosis (float32), alarm and estimates."""
    env = _vec(2, faults=hg.Fault.bias(0.0, -300.0, onset=0.4), observe_diagnosis=True, max_episode_steps=120)
    names = env.unwrapped._engine.obs_names
    fdi = [f"fdi_{q}_{a}" for q in ("alarm", "effectiveness", "offset") for a in ("front", "rear")]
    cols = [names.index(n) for n in fdi]
    obs, _ = env.reset(seed=12)
    np.testing.assert_array_equal(obs[:, cols[:2]], 0.0)
    policy = hg.ReferencePolicy(env, "lqg_ftc")
    for _ in range(100):
        actions, _ = policy.predict(obs)
        obs, *_ = env.step(actions)
        seen = obs[:, cols]
        policy.predict(obs)  # the diagnosis of the period just driven (same actions until stepped)
        d = policy.diagnosis()
        unit = 0.1 * hg.default_params()["force_limit"]
        expect = np.concatenate([d["alarm"], d["effectiveness"], d["bias_n"] / unit], axis=1).astype(
            np.float32
        )
        np.testing.assert_allclose(seen, expect, rtol=1e-6, atol=1e-6)
    assert (obs[:, cols[1]] == 1.0).all() and (obs[:, cols[0]] == 0.0).all()
    np.testing.assert_allclose(obs[:, cols[5]] * unit, -300.0, atol=1.0)


def test_observe_diagnosis_continues_from_a_snapshot_after_the_alarm():
    def make():
        return _vec(
            2, faults=hg.Fault.dead(True, False, onset=0.3), observe_diagnosis=True, max_episode_steps=200
        )

    env, rng = make(), np.random.default_rng(1)
    env.reset(seed=4)
    for _ in range(60):
        env.step(rng.uniform(-0.3, 0.3, size=(2, 2)).astype(np.float32))
    state = env.unwrapped.get_state()
    other = make()
    other.unwrapped.set_state(state)
    for _ in range(60):
        a = rng.uniform(-0.3, 0.3, size=(2, 2)).astype(np.float32)
        o1, *_ = env.step(a)
        o2, *_ = other.step(a)
        np.testing.assert_array_equal(o1, o2)
    names = env.unwrapped._engine.obs_names
    assert (o1[:, names.index("fdi_alarm_front")] == 1.0).all()
