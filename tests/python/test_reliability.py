"""Reliability: inputs that cannot fit are refused before allocating, malformed scenario files
name the field, the vector env refuses a step before reset, submodules load lazily without
torch, and a panic inside a batch worker reaches Python as an exception and closes the env."""

import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

import halfcar_gym as hg
from halfcar_gym import scenarios

ENV_ID = "halfcar_gym/HalfCar-v0"


def test_a_simulation_whose_series_cannot_fit_is_refused_before_allocating():
    with pytest.raises(ValueError, match=r"duration = 1000000000 .*needs about .*TiB.*record=False"):
        hg.simulate("passive", duration=1e9)
    with pytest.raises(ValueError, match="duration"):
        hg.simulate(lambda x: (0.0, 0.0), duration=1e9)
    # The same request without recording is accepted (here kept short).
    assert hg.simulate("passive", duration=0.01, record=False).series == {}


@pytest.mark.parametrize(
    ("make", "field"),
    [
        (lambda: hg.simulate("passive", duration=1.0, road=hg.Road.iso8608("B", 1e-7)), "speed_mps"),
        (lambda: hg.Road.iso8608("B").sample(1e12), "duration"),
        (lambda: hg.simulate("passive", duration=1.0, road=hg.RoadProfile([0.0, 0.1], 1e9)), "dt"),
        (
            lambda: gym.make(ENV_ID, road=hg.Road.flat(1e-7)),
            "speed_mps",
        ),
        (lambda: gym.make(ENV_ID, preview=64, preview_spacing=1e9), "preview_spacing"),
    ],
)
def test_buffers_sized_by_an_argument_are_bounded(make, field):
    with pytest.raises(ValueError, match=field):
        make()


def test_a_scenario_road_that_is_a_number_names_the_field(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text('version = 1\nduration = 5\n[[scenario]]\nname = "x"\nroad = 3\n')
    with pytest.raises(ValueError) as e:
        scenarios.load(path)
    msg = str(e.value)
    assert "scenario[0].road: = 3 (an integer): expected a table such as" in msg
    assert "(line 5)" in msg
    # The missing header key is reported with it, as missing (not "= None").
    assert "suite: missing: expected suite = 's'" in msg and "2 problems" in msg


def test_vector_step_before_reset_raises():
    envs = gym.make_vec(ENV_ID, num_envs=2, vectorization_mode="vector_entry_point")
    with pytest.raises(gym.error.ResetNeeded, match="before calling reset"):
        envs.step(np.zeros((2, 2)))
    envs.reset(seed=0)
    envs.step(np.zeros((2, 2)))


def test_submodules_load_lazily_without_torch():
    code = (
        "import sys, halfcar_gym as hg\n"
        "heavy = ('torch', 'stable_baselines3', 'sb3_contrib', 'matplotlib', 'pymoo')\n"
        "heavy = [m for m in heavy if m in sys.modules]\n"
        "assert not heavy, heavy\n"
        "import numpy as np\n"
        "assert hg.fractional.gl(np.ones(4), 0.5, 0.01).shape == (4,)\n"
        "light = ('curriculum', 'policies', 'scenarios', 'tuning', 'evaluate', 'benchmark', 'training')\n"
        "for name in light:\n"
        "    assert getattr(hg, name).__name__ == 'halfcar_gym.' + name\n"
        "assert 'torch' not in sys.modules, 'a light submodule pulled torch'\n"
        "assert callable(hg.sb3.to_sb3) and callable(hg.agents.list)\n"
        "try:\n"
        "    hg.no_such_thing\n"
        "except AttributeError as e:\n"
        "    assert 'no_such_thing' in str(e)\n"
        "assert 'sb3' in dir(hg)\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, timeout=300)


@pytest.mark.parametrize("num_envs", [4, 64])  # on the calling thread, and in the worker pool
def test_a_panic_in_a_batch_worker_raises_and_closes_the_env(num_envs):
    envs = gym.make_vec(ENV_ID, num_envs=num_envs, vectorization_mode="vector_entry_point", num_threads=2)
    envs.reset(seed=0)
    envs.step(np.zeros((num_envs, 2)))
    core = envs.unwrapped._engine.core
    core._inject_panic(num_envs - 1)
    with pytest.raises(RuntimeError, match="batch worker panicked.*injected panic.*make a new environment"):
        envs.step(np.zeros((num_envs, 2)))
    # Clearly closed: every later use says so, nothing crashes.
    for call in (lambda: envs.step(np.zeros((num_envs, 2))), lambda: envs.reset(seed=1), core.get_state):
        with pytest.raises(RuntimeError, match="closed"):
            call()
    assert "closed" in repr(core)
    # Another env in the same process is unaffected.
    other = gym.make_vec(ENV_ID, num_envs=num_envs, vectorization_mode="vector_entry_point", num_threads=2)
    other.reset(seed=0)
    assert np.all(np.isfinite(other.step(np.zeros((num_envs, 2)))[0]))
