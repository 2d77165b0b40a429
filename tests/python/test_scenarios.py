"""Scenario suites: shipped, loadable by name, validated, and reproducible from their seed by
``simulate`` and by the env."""

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import halfcar_gym as hg
from halfcar_gym import scenarios

ENV_ID = "halfcar_gym/HalfCar-v0"
K = np.array([[-2000.0, 0, 0, 0, -800, 100, 0, 0], [0, -1500.0, 0, 0, 0, -900, 50, 0]])


def policy(x):
    """A state feedback in [-1, 1] on a 1/1024 grid, so that action · 3000 N is exact."""
    return np.clip(np.round(K @ x / 3000.0 * 1024) / 1024, -1, 1)


def test_the_shipped_suites_load():
    assert {"paper-healthy", "paper-fault", "random-faults"} <= set(scenarios.list())
    for name in scenarios.list():
        suite = scenarios.load(name)
        assert suite.name == name and suite.version >= 1 and len(suite) >= 1
        assert suite.path.is_file() and suite.path.parent == Path(scenarios.__file__).parent
    healthy = scenarios.load("paper-healthy")[0]
    assert healthy.fault == hg.Fault.none()
    assert healthy.road.speed_mps == pytest.approx(60 / 3.6)
    assert "roughness: 6.4e-5" in repr(healthy.road)  # class B
    fault = scenarios.load("paper-fault")[0]
    assert fault.fault == hg.Fault.gain(0.5, 0.5)
    assert fault.fault.effectiveness(3.0) == (0.5, 0.5)


def test_random_faults_is_a_fixed_draw_over_all_kinds():
    a, b = scenarios.load("random-faults"), scenarios.load("random-faults")
    assert [s.fault for s in a] == [s.fault for s in b]
    kinds = [s.fault.front["kind"] for s in a]
    assert set(kinds) == {"gain", "bias", "stuck", "dead", "intermittent", "drift"}
    assert len({repr(s.fault) for s in a}) == len(a)
    # Scenario k is FaultSampler(...).draw(draw_seed, episode=k) with kinds cycling.
    import tomllib

    cfg = tomllib.loads(a.path.read_text())["generate"]
    kw = {k: tuple(v) if isinstance(v, list) and k != "kinds" else v for k, v in cfg["fault_sampler"].items()}
    s7 = hg.FaultSampler(**{**kw, "kinds": [kw["kinds"][7 % 6]]})
    assert a[7].fault == s7.draw(cfg["draw_seed"], episode=7)


def test_simulate_reproduces_a_scenario_from_its_seed():
    sc = scenarios.load("random-faults")["random-04-intermittent"]
    short = {"duration": 1.0}
    r1 = hg.simulate("passive", road=sc.road, fault=sc.fault, seed=sc.seeds[1], **short).metrics
    r2 = hg.simulate("passive", road=sc.road, fault=sc.fault, seed=sc.seeds[1], **short).metrics
    assert r1 == r2
    r3 = hg.simulate("passive", road=sc.road, fault=sc.fault, seed=sc.seeds[2], **short).metrics
    assert r1 != r3
    full = sc.simulate("passive", seed=sc.seeds[0], record=False)
    assert full.metrics == sc.simulate("passive", record=False).metrics


@pytest.mark.parametrize(("suite", "name"), [("paper-fault", 0), ("random-faults", "random-02-stuck")])
def test_the_env_reproduces_a_scenario_exactly(suite, name):
    sc = scenarios.load(suite)[name]
    env = gym.make(ENV_ID, **sc.env_kwargs(terminate_on_travel=False))
    seed = sc.seeds[1]
    _, info = env.reset(seed=seed)
    states = []
    while True:
        _, _, term, trunc, info = env.step(policy(info["state"]))
        states.append(info["state"])
        if term or trunc:
            break
    assert len(states) == round(sc.duration / 0.01)
    res = sc.simulate(lambda x: policy(x) * 3000.0, seed=seed, control_period=0.01)
    # The same trajectory bit for bit (state at the end of every control period) ...
    np.testing.assert_array_equal(np.array(states), res.series["state"][9::10])
    # ... and the same RMS summary.
    np.testing.assert_array_equal(info["episode_rms"], [res.metrics[k] for k in hg.INDICATORS])


def test_unknown_suite_names_the_choices():
    with pytest.raises(ValueError, match="unknown scenario suite 'paper-nope'.*paper-fault"):
        scenarios.load("paper-nope")


GOOD = """suite = "{stem}"
version = 1
duration = 1.0
seeds = [0]

[[scenario]]
name = "one"
road = {{ kind = "flat", speed_mps = 10.0 }}
fault = {{ kind = "dead", onset = 0.5 }}

[[scenario]]
name = "two"
road = {{ kind = "iso8608", class = "C", speed_kmh = 36.0 }}
fault = {{ front = {{ kind = "gain", effectiveness = 0.3 }}, rear = {{ kind = "none" }} }}
params = {{ body_mass = 700.0 }}
"""


def _write(tmp_path, text, stem="mine"):
    p = tmp_path / f"{stem}.toml"
    p.write_text(text.format(stem=stem) if "{stem}" in text else text)
    return p


def test_a_suite_file_from_a_path(tmp_path):
    suite = scenarios.load(_write(tmp_path, GOOD))
    assert [s.name for s in suite] == ["one", "two"]
    assert suite["two"].fault == hg.Fault.split(hg.Fault.gain(0.3, 1.0), hg.Fault.none())
    assert suite["two"].params == {"body_mass": 700.0}
    assert suite["two"].road.speed_mps == pytest.approx(10.0)
    assert suite["one"].env_kwargs()["max_episode_steps"] == 100


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (lambda t: t.replace('name = "two"', 'name = "two"\nspeed = [1'), r"line 1[0-9]"),  # TOML syntax
        (lambda t: t.replace('class = "C"', 'class = "Q"'), r"line 13\).*scenario\[1\]\.road.*road_class"),
        (lambda t: t.replace('kind = "dead"', 'kind = "melted"'), r"line 9\).*scenario\[0\]\.fault\.kind"),
        (lambda t: t.replace("onset = 0.5", "onset = -1.0"), r"line 9\).*scenario\[0\]\.fault.*onset"),
        (lambda t: t.replace("version = 1", "version = 0"), r"line 2.*version"),
        (lambda t: t.replace("duration = 1.0", "duration = -1.0"), r"line 3.*duration"),
        (lambda t: t.replace("seeds = [0]", "seeds = []"), r"line 4.*seeds"),
        (lambda t: t.replace("body_mass", "body_mas"), r"line 15\).*scenario\[1\]\.params\.body_mas"),
        (lambda t: t.replace('name = "two"', 'name = "one"'), r"duplicate"),
        (lambda t: t.replace('suite = "mine"', 'suite = "other"'), r"line 1.*suite.*file name"),
    ],
)
def test_malformed_files_name_the_file_and_line(tmp_path, edit, match):
    path = _write(tmp_path, edit(GOOD.format(stem="mine")))
    with pytest.raises(ValueError, match=match) as e:
        scenarios.load(path)
    assert str(path) in str(e.value)


def test_the_toml_files_are_in_the_wheel(tmp_path):
    """The suites ship as package data: they live in the package directory that maturin's
    python-source packs whole (checked on a built wheel in the report)."""
    pkg = Path(hg.__file__).parent
    for name in ("paper-healthy", "paper-fault", "random-faults"):
        assert (pkg / "scenarios" / f"{name}.toml").is_file()


def test_evaluate_and_the_command_line():
    import subprocess
    import sys

    rows = scenarios.evaluate("paper-fault", "passive", seeds=[0, 1])
    assert [r["seed"] for r in rows] == [0, 1] and rows[0]["suite"] == "paper-fault"
    sc = scenarios.load("paper-fault")[0]
    assert rows[1]["body_acc"] == sc.simulate("passive", seed=1, record=False).metrics["body_acc"]
    out = subprocess.run(
        [sys.executable, "-m", "halfcar_gym.scenarios", "list"], capture_output=True, text=True, check=True
    ).stdout
    assert out.split() == scenarios.list()
