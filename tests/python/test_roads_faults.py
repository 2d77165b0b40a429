"""Roads and faults as seen from Python."""

import numpy as np
import pytest

import halfcar_gym as hg


def test_rear_is_front_delayed_by_wheelbase_over_speed():
    speed = 60 / 3.6
    front, rear = hg.Road.iso8608("C", speed).sample(5.0, seed=7)
    lag = round(2.4 / speed / 1e-3)
    assert lag == 144
    np.testing.assert_array_equal(rear[lag:], front[:-lag])
    np.testing.assert_array_equal(rear[:lag], 0.0)


def test_bump_height_and_pothole_depth():
    front, _ = hg.Road.bump(height_m=0.08, length_m=5.0, start_s=0.5, speed_mps=12.5).sample(2.0)
    assert front.max() == pytest.approx(0.08, rel=1e-3)
    assert front[:500].max() == 0.0
    hole, _ = hg.Road.pothole(depth_m=0.05).sample(2.0)
    assert hole.min() == pytest.approx(-0.05, rel=1e-3)


def test_profile_replay_and_csv(tmp_path):
    t = np.arange(0, 3.0001, 0.002)
    z = 0.01 * np.sin(2 * np.pi * t)
    path = tmp_path / "road.csv"
    np.savetxt(path, np.column_stack([t, z]), delimiter=",", header="time,height", comments="")
    prof = hg.RoadProfile.from_csv(path)
    assert prof.dt == pytest.approx(0.002)
    assert prof.duration == pytest.approx(3.0)
    front, _ = prof.sample(2.0, dt=1e-3)
    np.testing.assert_allclose(front, 0.01 * np.sin(2 * np.pi * np.arange(2001) * 1e-3), atol=2e-6)
    r = hg.simulate("passive", duration=2.0, road=prof)
    assert r.metrics["body_acc"] > 0


def test_gain_fault_scales_the_delivered_force_after_onset():
    r = hg.simulate(lambda s: (1000.0, 800.0), duration=1.0, road=hg.Road.flat(),
                    fault=hg.Fault.gain(0.5, 0.25, onset=0.5))  # fmt: skip
    t, f, rr = r.series["t"], r.series["force_front"], r.series["force_rear"]
    before, after = t <= 0.5, t > 0.5 + 1e-3
    np.testing.assert_allclose(f[before], 1000.0)
    np.testing.assert_allclose(f[after], 500.0)
    np.testing.assert_allclose(rr[after], 200.0)


def test_bias_stuck_dead_and_intermittent():
    flat = hg.Road.flat()
    ramp = lambda s: (0.0, 0.0)  # noqa: E731
    bias = hg.simulate(ramp, duration=0.2, road=flat, fault=hg.Fault.bias(300.0, -200.0))
    np.testing.assert_allclose(bias.series["force_front"], 300.0)
    np.testing.assert_allclose(bias.series["force_rear"], -200.0)

    t_now = {"t": 0.0}

    def rising(state):
        t_now["t"] += 1e-3
        return (1e4 * t_now["t"], 1e4 * t_now["t"])

    stuck = hg.simulate(
        rising, duration=0.3, road=flat, fault=hg.Fault.stuck(front=True, rear=False, onset=0.1)
    )
    f = stuck.series["force_front"]
    assert np.all(f[105:] == f[100])
    assert stuck.series["force_rear"][-1] > f[-1]

    dead = hg.simulate(lambda s: (500.0, 500.0), duration=0.2, road=flat, fault=hg.Fault.dead(rear=False))
    np.testing.assert_allclose(dead.series["force_front"], 0.0)
    np.testing.assert_allclose(dead.series["force_rear"], 500.0)

    inter = hg.simulate(lambda s: (500.0, 500.0), duration=4.0, road=flat,
                        fault=hg.Fault.intermittent(period=1.0, duty=0.25))  # fmt: skip
    off = np.mean(inter.series["force_front"] == 0.0)
    assert off == pytest.approx(0.25, abs=0.01)


def test_fault_description():
    f = hg.Fault.split(hg.Fault.gain(0.3, 1.0, onset=2.0), hg.Fault.bias(0.0, 50.0))
    assert f.front == {"kind": "gain", "effectiveness": 0.3, "onset": 2.0}
    assert f.rear["kind"] == "bias" and f.rear["bias_n"] == 50.0
    assert f.effectiveness(1.0) == (1.0, 1.0)
    assert f.effectiveness(2.5) == (0.3, 1.0)


def test_roads_pickle_and_copy():
    import copy
    import pickle

    roads = [
        hg.Road.iso8608("D", 20.0, two_sided=True),
        hg.Road.literal(),
        hg.Road.bump(0.05, 2.0, 1.0, 10.0),
        hg.Road.pothole(),
        hg.Road.flat(12.0),
        hg.RoadProfile(np.linspace(0, 0.01, 50), 0.01, rear=np.zeros(50), speed_mps=8.0),
    ]
    for road in roads:
        for clone in (pickle.loads(pickle.dumps(road)), copy.deepcopy(road)):
            assert repr(clone) == repr(road)
            np.testing.assert_array_equal(clone.sample(1.0)[0], road.sample(1.0)[0])


def test_faults_pickle_and_copy():
    import copy
    import pickle

    faults = [
        hg.Fault.none(),
        hg.Fault.gain(0.5, 0.25, onset=1.5),
        hg.Fault.split(hg.Fault.bias(120.0, 0.0), hg.Fault.stuck(onset=2.0)),
        hg.Fault.dead(front=False),
        hg.Fault.intermittent(period=0.5, duty=0.3, effectiveness=0.2, onset=0.1),
        hg.Fault.drift(),
    ]
    for fault in faults:
        for clone in (pickle.loads(pickle.dumps(fault)), copy.deepcopy(fault)):
            assert clone == fault
            assert clone.front == fault.front and clone.rear == fault.rear
