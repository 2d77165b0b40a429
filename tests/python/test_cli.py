"""Smoke runs of the ``halfcar-gym`` console command (paper reproduction, evaluate, benchmark, train)."""

import csv
import io
import shutil
import subprocess
import sys

import pytest

from halfcar_gym import cli

pytest.importorskip("matplotlib")


def test_paper_quick(tmp_path, capsys):
    out = tmp_path / "tmp"
    assert cli.main(["paper", "--quick", "--seeds", "2", "--out", str(out), "--no-progress"]) == 0
    printed = capsys.readouterr().out
    assert "Table 2 (healthy)" in printed and "Table 3 (δ = 0.5" in printed
    assert "| body_acc | " in printed and "GASMC (paper)" in printed and "0.1464" in printed
    for name in ["table2.csv", "table2.md", "table3.csv", "table3.md", "fig12.png", "fig19.png"]:
        assert (out / name).stat().st_size > 0, name
    for k in [*range(6, 12), *range(13, 19)]:
        png = out / f"fig{k:02d}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", png
    rows = list(csv.DictReader(io.StringIO((out / "table3.csv").read_text())))
    assert {r["policy"] for r in rows} == {"NF(SMC)", "Fault", "PSFTC", "FRFTC"}
    fault = next(r for r in rows if r["policy"] == "Fault" and r["metric"] == "body_acc")
    assert float(fault["paper"]) == 0.5041 and int(fault["n"]) == 2
    assert float(fault["improvement_pct"]) == 0.0


def test_evaluate_subcommand(tmp_path, capsys):
    path = tmp_path / "e.csv"
    rc = cli.main(["evaluate", "--suite", "paper-fault", "--controllers", "passive,smc,psftc", "--seeds", "2",
                   "--baseline", "passive", "--csv", str(path)])  # fmt: skip
    assert rc == 0
    printed = capsys.readouterr().out
    assert "| metric | passive | smc | psftc |" in printed
    assert path.read_text().startswith("policy,suite,scenario,metric")
    assert cli.main(["evaluate", "--suite", "paper-fault", "--controllers", "nope", "--seeds", "1"]) == 2
    assert "policy 'nope'" in capsys.readouterr().err


def test_benchmark_quick_subcommand(tmp_path, capsys):
    out = tmp_path / "tmp"
    # --quick with flags that keep it to a second: one suite, 2 seeds, 1 s, two policies, no agents.
    argv = [
        "benchmark",
        "--quick",
        "--out",
        str(out),
        "--suite",
        "paper-healthy",
        "--seeds",
        "2",
        "--duration",
        "1",
        "--periods",
        "0.002,0.01",
        "--policies",
        "passive,rbf_fosmc_ftc",
        "--agents",
        "none",
        "--no-progress",
    ]
    assert cli.main(argv) == 0
    printed = capsys.readouterr().out
    assert "paper-healthy v1 at 2 ms control: 1 scenario(s) × seeds 0..1, 1 s each" in printed
    assert "| passive | force |" in printed and "| rbf_fosmc_ftc | force |" in printed
    assert "at 10 ms control" not in printed  # only the main period is printed
    # No lqr here: the quick note gives the CI half-width of cost / passive.
    assert "Quick setting: 2 seeds, 1 s runs" in printed and "95 % CI half-width of cost / passive" in printed
    assert "at 10 ms control" in (out / "summary.md").read_text()
    rows = list(csv.DictReader(io.StringIO((out / "benchmark.csv").read_text())))
    assert {r["policy"] for r in rows} == {"passive", "rbf_fosmc_ftc"}
    assert {float(r["period"]) for r in rows} == {0.002, 0.01}
    for name in [
        "table_paper-healthy_2ms.md",
        "table_paper-healthy_10ms.md",
        "pareto_paper-healthy_2ms.png",
        "bars_paper-healthy_10ms.png",
        "timeseries.png",
    ]:
        assert (out / name).stat().st_size > 0, name
    assert cli.main(["benchmark", "--policies", "nope", "--agents", "none", "--out", str(out)]) == 2
    assert "policy 'nope'" in capsys.readouterr().err
    with pytest.raises(SystemExit) as e:
        cli.main(["benchmark", "--periods", "2ms"])
    assert e.value.code == 2 and "--periods" in capsys.readouterr().err


def test_benchmark_help_says_what_quick_reduces(capsys):
    with pytest.raises(SystemExit) as e:
        cli.main(["benchmark", "--help"])
    assert e.value.code == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "--quick" in text and "5 s runs" in text and "one scenario per fault kind" in text
    from halfcar_gym.benchmark.entries import DEFAULT_POLICIES

    listed = text.split("default all:")[1].split(")")[0].replace(",", " ").split()
    assert listed == list(DEFAULT_POLICIES)  # the help's list (written out, no import) is the real one


def test_train_help_and_bad_algo(capsys):
    with pytest.raises(SystemExit) as e:
        cli.main(["train", "--help"])
    assert e.value.code == 0
    text = capsys.readouterr().out
    for flag in [
        "--algo",
        "--action-mode",
        "--faults",
        "--exclude-kinds",
        "--observe",
        "--timesteps",
        "--seed",
        "--out",
        "--conf",
        "--params",
        "--no-progress",
        "--threads",
        "{ppo,ppo_lstm,sac,td3,tqc,ars}",
    ]:
        assert flag in text, flag
    with pytest.raises(SystemExit) as e:
        cli.main(["train", "--algo", "nope"])
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert "invalid choice: 'nope'" in err and "Traceback" not in err
    with pytest.raises(SystemExit) as e:
        cli.main(["train", "--algo", "sac", "--timesteps", "0"])
    assert e.value.code == 2 and "--timesteps 0" in capsys.readouterr().err
    with pytest.raises(SystemExit, match="KEY:VALUE"):
        cli.main(["train", "--algo", "sac", "--params", "learning_rate"])
    assert cli.main(["train", "--algo", "ppo", "--threads", "0"]) == 2
    err = capsys.readouterr().err
    assert "threads = 0: expected an integer >= 1" in err and "Traceback" not in err


def test_train_calls_training(monkeypatch, tmp_path, capsys):
    """The subcommand passes its flags to halfcar_gym.training.train (stubbed: no training here)."""
    from halfcar_gym import training

    seen = {}

    def fake_train(algo, action_mode, **kw):
        seen.update(algo=algo, action_mode=action_mode, **kw)
        return training.TrainResult(out=tmp_path, meta={"wall_time_s": 1.5, "timesteps": 10})

    monkeypatch.setattr(training, "train", fake_train)
    argv = [
        "train",
        "--algo",
        "td3",
        "--action-mode",
        "gain",
        "--faults",
        "curriculum",
        "--exclude-kinds",
        "dead,stuck",
        "--observe",
        "sensors",
        "--timesteps",
        "10",
        "--seed",
        "3",
        "--out",
        str(tmp_path),
        "--no-progress",
        "--no-observe-fault",
        "--observe-force",
        "--residual-on",
        "lqr",
        "--params",
        "learning_rate:1e-4",
        "policy_kwargs:dict(net_arch=dict(pi=[], vf=[64, 64]))",
        "use_sde:true",
    ]
    assert cli.main(argv) == 0
    assert seen["hyperparams"] == {
        "learning_rate": 1e-4,
        "policy_kwargs": "dict(net_arch=dict(pi=[], vf=[64, 64]))",
        "use_sde": True,
    }
    assert seen["observe_fault"] is False and seen["observe_force"] is True
    assert seen["env_kwargs"] == {"residual_on": "lqr"}
    assert seen["algo"] == "td3" and seen["action_mode"] == "gain" and seen["faults"] == "curriculum"
    assert seen["exclude_kinds"] == ["dead", "stuck"] and seen["observe"] == "sensors"
    assert seen["timesteps"] == 10 and seen["seed"] == 3 and seen["progress"] is False
    assert seen["command"].startswith("halfcar-gym train --algo td3")
    printed = capsys.readouterr().out
    assert "1.5 s wall time" in printed and str(tmp_path) in printed


def test_train_preset_fills_the_flags_not_given(monkeypatch, tmp_path, capsys):
    """--preset supplies the algorithm, observation, env settings and YAML; flags beside it win;
    --algo against the preset's, or neither --algo nor --preset, is refused by name."""
    from halfcar_gym import presets, training

    seen = {}

    def fake_train(algo, action_mode, **kw):
        seen.clear()
        seen.update(algo=algo, action_mode=action_mode, **kw)
        return training.TrainResult(out=tmp_path, meta={"wall_time_s": 1.0, "timesteps": 10})

    monkeypatch.setattr(training, "train", fake_train)
    assert cli.main(["train", "--preset", "fast", "--out", str(tmp_path / "a"), "--no-progress"]) == 0
    assert seen["algo"] == "ars" and seen["action_mode"] == "force" and seen["observe"] == "state"
    assert seen["env_kwargs"] == {"road_history": 32, "action_scale": 0.25, "max_episode_steps": 200}
    assert seen["conf"] == training.hyperparams_path() / "ars_fast.yml" and seen["conf"].is_file()
    argv = ["train", "--preset", "fast-sensors", "--history", "8", "--out", str(tmp_path / "b")]
    assert cli.main(argv) == 0
    assert seen["observe"] == "sensors"
    assert seen["env_kwargs"] == {"history": 8, "action_scale": 0.25, "max_episode_steps": 200}
    argv = ["train", "--preset", "fast-ppo", "--max-episode-steps", "300", "--out", str(tmp_path / "c")]
    assert cli.main(argv) == 0
    assert seen["algo"] == "ppo" and seen["conf"] == training.hyperparams_path() / "ppo_fast.yml"
    assert seen["env_kwargs"] == {"road_history": 32, "action_scale": 0.25, "max_episode_steps": 300}
    capsys.readouterr()
    assert cli.main(["train", "--preset", "fast", "--algo", "sac"]) == 2
    assert "--algo sac with --preset fast: the preset trains ars" in capsys.readouterr().err
    assert cli.main(["train", "--timesteps", "10"]) == 2
    assert "--algo is required without --preset" in capsys.readouterr().err
    with pytest.raises(ValueError, match="preset = 'slow': expected one of"):
        presets.get("slow")
    assert tuple(presets.PRESETS) == cli.TRAIN_PRESETS
    for name in presets.PRESETS:  # each preset's YAML has the benchmark env's section
        kw = presets.train_kwargs(name)
        hp = training.load_hyperparams(kw["algo"], training.env_id_for(kw["action_mode"]), kw["conf"])
        linear = hp["policy"] == "LinearPolicy" or "pi=[]" in hp["policy_kwargs"]
        assert hp["n_timesteps"] > 0 and linear


@pytest.mark.skipif(shutil.which("halfcar-gym") is None and not (sys.prefix and shutil.which(
    "halfcar-gym", path=f"{sys.prefix}/bin")), reason="console script not installed")  # fmt: skip
def test_console_script_installed():
    exe = shutil.which("halfcar-gym") or shutil.which("halfcar-gym", path=f"{sys.prefix}/bin")
    r = subprocess.run([exe, "--help"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and "paper" in r.stdout
