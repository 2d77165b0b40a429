"""Severity schedules and the SB3 curriculum callback."""

import csv
import sys

import gymnasium as gym
import numpy as np
import pytest

import halfcar_gym as hg
from halfcar_gym.curriculum import LinearSchedule, PerformanceGatedSchedule, StepSchedule

ENV_ID = "halfcar_gym/HalfCar-v0"


def test_importing_the_curriculum_does_not_import_sb3():
    import subprocess

    code = (
        "import sys, halfcar_gym.curriculum; "
        "print('stable_baselines3' in sys.modules, 'torch' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["False", "False"]


def test_linear_schedule():
    s = LinearSchedule(0.2, 1.0, steps=1000, start_step=100)
    assert [s.update(t) for t in (0, 100, 600, 1100, 5000)] == pytest.approx([0.2, 0.2, 0.6, 1.0, 1.0])
    down = LinearSchedule(1.0, 0.0, steps=10)
    assert down.update(5) == pytest.approx(0.5)


def test_step_schedule():
    s = StepSchedule([100, 300], [0.0, 0.5, 1.0])
    assert [s.update(t) for t in (0, 99, 100, 299, 300, 10**6)] == [0.0, 0.0, 0.5, 0.5, 1.0, 1.0]


def test_performance_gated_schedule_raises_only_past_the_threshold():
    s = PerformanceGatedSchedule([0.0, 0.5, 1.0], threshold=-10.0, window=3)
    assert s.update(0, [-20.0, -5.0]) == 0.0  # window not full
    assert s.update(10, [-20.0]) == 0.0  # mean -15 < -10
    assert s.update(20, [-5.0, -5.0]) == 0.5  # last 3: -5, -5, -20 → mean -10 ≥ -10
    assert s.update(30, [-1.0, -1.0]) == 0.5  # window cleared on the raise: 2 of 3
    assert s.update(40, [-1.0]) == 1.0
    assert s.update(50, [0.0] * 10) == 1.0  # never beyond the last level
    assert s.index == 2


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda: LinearSchedule(-0.1, 1.0), "start"),
        (lambda: LinearSchedule(0.0, 1.5), "end"),
        (lambda: LinearSchedule(0.0, 1.0, steps=0), "steps"),
        (lambda: StepSchedule([10], [0.0]), "values"),
        (lambda: StepSchedule([10, 5], [0.0, 0.5, 1.0]), "boundaries"),
        (lambda: StepSchedule([10], [0.0, 2.0]), r"values\[1\]"),
        (lambda: PerformanceGatedSchedule([], threshold=0.0), "levels"),
        (lambda: PerformanceGatedSchedule([0.5, 0.2], threshold=0.0), "levels"),
        (lambda: PerformanceGatedSchedule([0.0, 1.0], threshold=float("nan")), "threshold"),
        (lambda: PerformanceGatedSchedule([0.0, 1.0], threshold=0.0, window=0), "window"),
    ],
)
def test_bad_schedules(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def _learn(model, path, steps, callback):
    from stable_baselines3.common.logger import configure

    logger = configure(str(path), ["csv"])
    model.set_logger(logger)
    try:
        model.learn(steps, callback=callback)
    finally:
        logger.close()


def _logged(path):
    with open(path / "progress.csv", newline="") as f:
        return [float(r["curriculum/severity"]) for r in csv.DictReader(f) if r.get("curriculum/severity")]


def _venv(n=8, steps=32):
    from halfcar_gym.sb3 import to_sb3

    return to_sb3(
        gym.make_vec(
            ENV_ID,
            num_envs=n,
            num_threads=1,
            max_episode_steps=steps,
            faults=hg.FaultSampler(severity=0.0, failure_probability=1.0),
        )
    )


def test_a_curriculum_run_raises_severity_in_the_sb3_log(tmp_path):
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import PPO

    from halfcar_gym.sb3 import FaultCurriculumCallback

    venv = _venv()
    model = PPO("MlpPolicy", venv, n_steps=64, batch_size=256, n_epochs=1, device="cpu", seed=0)
    cb = FaultCurriculumCallback(LinearSchedule(0.0, 1.0, steps=3072))
    _learn(model, tmp_path, 4096, cb)
    logged = _logged(tmp_path)
    print("logged curriculum/severity:", [round(v, 3) for v in logged])
    assert len(logged) == 8
    assert all(b > a for a, b in zip(logged[:5], logged[1:6], strict=True)), logged
    assert logged[5:] == [1.0, 1.0, 1.0]
    assert logged[0] < 0.2 and logged[-1] == 1.0
    assert venv.get_attr("fault_severity") == [1.0] * 8
    # the env really draws faults now
    venv.seed(1)
    venv.reset()
    kinds = np.array([info["fault_kind"] for info in venv.reset_infos])
    assert kinds.all()
    assert cb.history[0] == (0, 0.0) and cb.history[-1][1] == 1.0


def test_a_performance_gated_curriculum_through_set_attr(tmp_path):
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import PPO

    from halfcar_gym.sb3 import FaultCurriculumCallback

    venv = _venv()
    model = PPO("MlpPolicy", venv, n_steps=64, batch_size=256, n_epochs=1, device="cpu", seed=0)
    gated = PerformanceGatedSchedule([0.0, 0.25, 0.5, 0.75, 1.0], threshold=-1e9, window=8)
    cb = FaultCurriculumCallback(gated, method=None, attr="fault_severity")
    _learn(model, tmp_path, 1024, cb)
    logged = _logged(tmp_path)
    print("logged curriculum/severity (gated):", logged)
    # 8 cars × 32-step episodes: 8 finished episodes every 32 steps, one raise per window
    assert logged == [0.5, 1.0]
    # An unreachable threshold never raises.
    venv2 = _venv()
    model = PPO("MlpPolicy", venv2, n_steps=64, batch_size=256, n_epochs=1, device="cpu", seed=0)
    never = FaultCurriculumCallback(PerformanceGatedSchedule([0.0, 1.0], threshold=1e9))
    _learn(model, tmp_path / "never", 512, never)
    assert _logged(tmp_path / "never") == [0.0]
    assert venv2.get_attr("fault_severity") == [0.0] * 8


def test_callback_arguments_are_checked():
    pytest.importorskip("stable_baselines3")
    from halfcar_gym.sb3 import FaultCurriculumCallback

    with pytest.raises(ValueError, match="schedule"):
        FaultCurriculumCallback(0.5)
    with pytest.raises(ValueError, match="exactly one"):
        FaultCurriculumCallback(LinearSchedule(), method="set_fault_severity", attr="fault_severity")
