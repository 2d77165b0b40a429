"""Smoke runs of the ``halfcar-gym`` console command (paper reproduction and evaluate)."""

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


@pytest.mark.skipif(shutil.which("halfcar-gym") is None and not (sys.prefix and shutil.which(
    "halfcar-gym", path=f"{sys.prefix}/bin")), reason="console script not installed")  # fmt: skip
def test_console_script_installed():
    exe = shutil.which("halfcar-gym") or shutil.which("halfcar-gym", path=f"{sys.prefix}/bin")
    r = subprocess.run([exe, "--help"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and "paper" in r.stdout
