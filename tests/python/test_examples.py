"""Every script in examples/ runs as a user runs it (a fresh process in an empty folder), in its
smoke setting (HALFCAR_GYM_SMOKE=1), and prints or writes what it promises."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def needs(*modules: str) -> pytest.MarkDecorator:
    missing = [m for m in modules if importlib.util.find_spec(m) is None]
    return pytest.mark.skipif(bool(missing), reason=f"needs {missing}")


def _run(name: str, cwd: Path, timeout: float = 600) -> str:
    env = {**os.environ, "HALFCAR_GYM_SMOKE": "1", "MPLBACKEND": "Agg", "OMP_NUM_THREADS": "1"}
    r = subprocess.run(
        [sys.executable, str(EXAMPLES / name)],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    assert r.returncode == 0, f"{name} exited {r.returncode}:\n{r.stdout[-3000:]}\n{r.stderr[-3000:]}"
    assert "Traceback" not in r.stderr
    return r.stdout


def test_every_example_is_tested():
    tested = {"train_and_benchmark.py", "fault_curriculum.py", "own_controller.py", "record_video.py",
              "ray_sweep.py", "bc_from_dataset.py"}  # fmt: skip
    assert {p.name for p in EXAMPLES.glob("*.py")} == tested


@needs("minari", "h5py")
def test_bc_from_dataset(tmp_path):
    out = _run("bc_from_dataset.py", tmp_path)
    assert "dataset halfcar/healthy/lqr-v0: 4 episodes, 2000 steps" in out
    clone = next(line for line in out.splitlines() if line.startswith("clone: cost / lqr"))
    assert float(clone.split()[4].rstrip(",")) < 1.05  # the clone of lqr is within 5 % of it
    assert "the recording's own normalised score: 100.0" in out


def test_own_controller(tmp_path):
    out = _run("own_controller.py", tmp_path)
    for label in ("passive", "skyhook (yours)", "rbf_fosmc_ftc"):
        assert f"{label}: body_acc" in out
    assert "| metric | passive | skyhook (yours) | rbf_fosmc_ftc |" in out and "| cost |" in out


@needs("stable_baselines3")
def test_train_and_benchmark(tmp_path):
    out = _run("train_and_benchmark.py", tmp_path)
    assert (tmp_path / "runs" / "ppo-example" / "model.zip").is_file()
    assert (tmp_path / "benchmark-example" / "benchmark.csv").is_file()
    for row in ("| passive |", "| lqr |", "| rbf_fosmc_ftc |", "| ppo-force-healthy |", "| ppo-example |"):
        assert row in out, row


@needs("stable_baselines3")
def test_fault_curriculum(tmp_path):
    out = _run("fault_curriculum.py", tmp_path)
    assert "severity at the end: 1.00" in out
    assert "ppo: mean cost per step" in out and "passive: mean cost per step" in out


@needs("stable_baselines3", "moviepy")
def test_record_video(tmp_path):
    out = _run("record_video.py", tmp_path)
    videos = list((tmp_path / "videos").glob("*.mp4"))
    assert len(videos) == 1 and videos[0].stat().st_size > 1000, out


@needs("stable_baselines3", "ray")
def test_ray_sweep(tmp_path):
    out = _run("ray_sweep.py", tmp_path)
    assert "ppo-force-none-s0" in out
    assert (tmp_path / "sweep-example" / "sweep.csv").is_file()
