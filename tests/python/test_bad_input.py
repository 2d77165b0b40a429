"""Bad input raises ValueError naming the field and the allowed range; nothing panics."""

import math

import numpy as np
import pytest

import halfcar_gym as hg


@pytest.mark.parametrize(
    ("params", "field"),
    [
        ({"body_mass": 0.0}, "body_mass"),
        ({"body_mass": -600.0}, "body_mass"),
        ({"ks_front": -1.0}, "ks_front"),
        ({"kt_rear": math.nan}, "kt_rear"),
        ({"pitch_inertia": math.inf}, "pitch_inertia"),
        ({"cs_rear": -5.0}, "cs_rear"),
        ({"force_limit": 0.0}, "force_limit"),
        ({"wheel_mass": 50.0}, "wheel_mass"),
        ({"damper_law": "cubic"}, "damper_law"),
    ],
)
def test_bad_params(params, field):
    with pytest.raises(ValueError, match=field):
        hg.simulate("passive", duration=0.1, params=params)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"duration": 0.0}, "duration"),
        ({"duration": -1.0}, "duration"),
        ({"duration": 1.0, "dt": 0.0}, "dt"),
        ({"duration": 1.0, "dt": -1e-3}, "dt"),
        ({"duration": 1.0, "control_period": 0.0015}, "control_period"),
        ({"duration": 1.0, "initial_state": [0.0] * 7}, "initial_state"),
    ],
)
def test_bad_run_settings(kwargs, field):
    with pytest.raises(ValueError, match=field):
        hg.simulate("passive", **kwargs)


def test_bad_faults():
    with pytest.raises(ValueError, match=r"front\.effectiveness.*\[0, 1\]"):
        hg.Fault.gain(1.5, 1.0)
    with pytest.raises(ValueError, match=r"rear\.effectiveness"):
        hg.Fault.gain(1.0, -0.1)
    with pytest.raises(ValueError, match="onset"):
        hg.Fault.dead(onset=-1.0)
    with pytest.raises(ValueError, match="duty"):
        hg.Fault.intermittent(duty=1.5)
    with pytest.raises(ValueError, match="bias"):
        hg.Fault.bias(math.nan, 0.0)


def test_bad_roads():
    with pytest.raises(ValueError, match="road_class"):
        hg.Road.iso8608("Z")
    with pytest.raises(ValueError, match="speed_mps"):
        hg.Road.iso8608("B", speed_mps=0.0)
    with pytest.raises(ValueError, match="front"):
        hg.RoadProfile([], 1e-3)
    with pytest.raises(ValueError, match=r"front\[2\]"):
        hg.RoadProfile([0.0, 0.1, math.nan, 0.0], 1e-3)
    with pytest.raises(ValueError, match="rear"):
        hg.RoadProfile([0.0] * 10, 1e-3, rear=[0.0] * 9)
    with pytest.raises(ValueError, match="dt"):
        hg.RoadProfile([0.0] * 10, 0.0)
    short = hg.RoadProfile(np.zeros(1001), 1e-3)
    with pytest.raises(ValueError, match="road profile duration"):
        hg.simulate("passive", duration=2.0, road=short)


def test_bad_csv(tmp_path):
    path = tmp_path / "bad.csv"
    path.write_text("time,height\n0,0\n0.1,0.01\n0.05,0.0\n")
    with pytest.raises(ValueError, match="line 4"):
        hg.RoadProfile.from_csv(path)
    path.write_text("time,height\n0,0\n0.1,abc\n")
    with pytest.raises(ValueError, match="line 3"):
        hg.RoadProfile.from_csv(path)


def test_bad_controllers():
    with pytest.raises(ValueError, match="controller"):
        hg.simulate("telepathy", duration=0.1)
    with pytest.raises(ValueError, match="finite"):
        hg.simulate(lambda s: (math.nan, 0.0), duration=0.1)
    with pytest.raises(TypeError, match="two forces"):
        hg.simulate(lambda s: "up", duration=0.1)
    with pytest.raises(ValueError, match="two finite forces"):
        hg.simulate(lambda s: (1.0, 2.0, 3.0), duration=0.1)
    with pytest.raises(ZeroDivisionError):
        hg.simulate(lambda s: 1 / 0, duration=0.1)
    with pytest.raises(TypeError):
        hg.simulate(42, duration=0.1)
