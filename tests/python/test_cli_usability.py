"""The console command as a new user meets it: --version, help with defaults, the shipped
hyper-parameters, and a one-line error (never a traceback) for bad files, folders and addresses."""

from __future__ import annotations

import argparse
import re
import socket
from pathlib import Path

import pytest

import halfcar_gym
from halfcar_gym import cli
from halfcar_gym.training import ALGOS, hyperparams_path

PACKAGE = Path(halfcar_gym.__file__).resolve().parent


def _run(argv, capsys):
    code = cli.main(argv)
    out = capsys.readouterr()
    return code, out.out, out.err


def _subparsers():
    ap_holder = {}
    real = argparse.ArgumentParser.parse_args

    def grab(self, args=None, namespace=None):
        ap_holder.setdefault("ap", self)
        raise SystemExit(0)

    argparse.ArgumentParser.parse_args = grab
    try:
        with pytest.raises(SystemExit):
            cli.main(["--help"])
    finally:
        argparse.ArgumentParser.parse_args = real
    ap = ap_holder["ap"]
    action = next(a for a in ap._actions if isinstance(a, argparse._SubParsersAction))
    return ap, action.choices


def test_version(capsys):
    with pytest.raises(SystemExit) as e:
        cli.main(["--version"])
    assert e.value.code == 0 and capsys.readouterr().out.strip() == f"halfcar-gym {halfcar_gym.__version__}"


def test_top_level_help_lists_every_command_without_rst_markup(capsys):
    with pytest.raises(SystemExit):
        cli.main(["--help"])
    text = capsys.readouterr().out
    _, commands = _subparsers()
    for name in commands:
        assert re.search(rf"^ +{name}\b", text, re.M), name
    assert "``" not in text


def test_every_option_with_a_default_shows_it(capsys):
    _, commands = _subparsers()
    for name, parser in commands.items():
        text = parser.format_help()
        assert "``" not in text, name
        for action in parser._actions:
            if action.option_strings and action.default not in (None, False, "", argparse.SUPPRESS):
                if isinstance(action, argparse._HelpAction):
                    continue
                help_text = parser._get_formatter()._get_help_string(action)
                assert "default" in help_text, (name, action.option_strings, help_text)
    t = commands["train"].format_help()
    assert "ppo 3,000,000 (force)" in " ".join(t.split())  # the YAML's n_timesteps, not just its name


def test_hyperparams_are_package_data_and_the_command_prints_or_writes_them(tmp_path, capsys):
    code, out, _ = _run(["hyperparams"], capsys)
    folder = Path(out.strip())
    assert code == 0 and folder == hyperparams_path() and folder.resolve().parent == PACKAGE
    from halfcar_gym.presets import PRESETS

    shipped = sorted([*(f"{a}.yml" for a in ALGOS), *(p.conf for p in PRESETS.values())])
    assert sorted(p.name for p in folder.glob("*.yml")) == shipped
    code, out, _ = _run(["hyperparams", "--algo", "sac"], capsys)
    assert code == 0 and Path(out.strip()) == folder / "sac.yml"
    code, out, _ = _run(["hyperparams", "--write", str(tmp_path / "hp")], capsys)
    written = [Path(line) for line in out.split()]
    assert code == 0 and sorted(p.name for p in written) == shipped
    for p in written:
        assert p.read_bytes() == (folder / p.name).read_bytes()
    code, out, _ = _run(["hyperparams", "--algo", "ppo", "--write", str(tmp_path / "one")], capsys)
    assert code == 0 and out.split() == [str(tmp_path / "one" / "ppo.yml")]


def _error(argv, capsys):
    code, out, err = _run(argv, capsys)
    assert code == 2, (argv, out, err)
    assert "Traceback" not in err and err.startswith("halfcar-gym: error: ")
    return err


@pytest.mark.parametrize(
    "command", [["paper", "--quick"], ["benchmark", "--quick"], ["train", "--algo", "ppo"], ["sweep"]]
)
def test_out_that_is_a_file_or_cannot_be_made(command, tmp_path, capsys):
    file = tmp_path / "a-file"
    file.write_text("x")
    err = _error([*command, "--out", str(file)], capsys)
    assert f"--out '{file}': is a file" in err
    err = _error([*command, "--out", str(file / "below")], capsys)
    assert "--out" in err and "cannot write there" in err


def test_evaluate_csv_to_a_folder_or_a_missing_folder(tmp_path, capsys):
    base = ["evaluate", "--suite", "paper-healthy", "--controllers", "passive", "--seeds", "1"]
    err = _error([*base, "--csv", str(tmp_path)], capsys)
    assert "--csv" in err and "is a folder" in err
    err = _error([*base, "--csv", str(tmp_path / "no" / "x.csv")], capsys)
    assert "does not exist" in err
    err = _error([*base, "--baseline", "lqr"], capsys)
    assert "--baseline 'lqr'" in err


def test_malformed_or_mismatched_hyperparameter_files(tmp_path, capsys):
    pytest.importorskip("stable_baselines3")
    bad = tmp_path / "bad.yml"
    bad.write_text("halfcar_gym/HalfCarBench-v0:\n  n_envs: [1, 2\n")
    err = _error(["train", "--algo", "ppo", "--conf", str(bad), "--out", str(tmp_path / "r")], capsys)
    assert str(bad) in err and "not valid YAML at line" in err
    listing = tmp_path / "list.yml"
    listing.write_text("- 1\n- 2\n")
    err = _error(["train", "--algo", "ppo", "--conf", str(listing), "--out", str(tmp_path / "r")], capsys)
    assert "a mapping of env ids" in err
    ppo = str(hyperparams_path("ppo"))
    err = _error(["train", "--algo", "sac", "--conf", ppo, "--out", str(tmp_path / "r")], capsys)
    assert "gae_lambda" in err and "not arguments of SAC" in err and "another algorithm" in err
    assert not (tmp_path / "r" / "model.zip").exists()


def test_ray_address_where_nothing_listens_fails_fast(tmp_path, capsys):
    with socket.socket() as s:  # a loopback port that was free a moment ago
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    err = _error(["benchmark", "--quick", "--executor", "ray", "--ray-address", f"127.0.0.1:{port}",
                  "--out", str(tmp_path)], capsys)  # fmt: skip
    assert f"--ray-address '127.0.0.1:{port}': no Ray cluster answers there" in err
    argv = ["benchmark", "--executor", "ray", "--ray-address", "nonsense", "--out", str(tmp_path)]
    err = _error(argv, capsys)
    assert "expected 'auto', 'host:port'" in err


@pytest.mark.parametrize("command", [["paper", "--quick"], ["benchmark", "--quick"]])
def test_figures_without_matplotlib_say_so_before_running(command, tmp_path, capsys, monkeypatch):
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util, "find_spec", lambda name, *a: None if name == "matplotlib" else real(name, *a)
    )
    err = _error([*command, "--out", str(tmp_path / "o")], capsys)
    assert "pip install 'halfcar-gym[bench]'" in err and "--no-figures" in err
    assert not any((tmp_path / "o").glob("*.csv"))  # refused before the run


def test_evaluate_takes_agents_beside_controllers(capsys):
    pytest.importorskip("stable_baselines3")
    argv = ["evaluate", "--suite", "paper-healthy", "--controllers", "passive"]
    argv += ["--agents", "ppo-force-healthy", "--seeds", "1", "--baseline", "passive"]
    code, out, err = _run(argv, capsys)
    assert code == 0, err
    assert "control every 10 ms" in out and "units: body_acc" in out
    assert "| metric | passive | ppo-force-healthy |" in out
