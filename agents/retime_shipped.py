"""Re-measure shipped agents' training time: retrain each with its model card's command and seed,
one at a time, and where the run reproduces the shipped one record its wall time in the shipped
``meta.json`` (``quiet_retime``), which the model card prints beside the original.

    .venv/bin/python agents/retime_shipped.py ppo-gain-healthy sac-force-road-linear-healthy

Run it on an otherwise quiet machine (it trains one run at a time): the cards' first times were
taken with another training run on the other core. A run reproduces the shipped one when its
evaluation curve (the callback's mean return at every evaluation) is within ``--tolerance``
(relative, default 1 %: a network initialised with another thread count, or another torch
release, drifts by tenths of a percent) of the shipped ``evaluations.npz`` at every point;
otherwise nothing is recorded, and the table says so. Runs go to ``--work/<name>``; a finished
one there is reused, not retrained.
"""

from __future__ import annotations

import argparse
import datetime
import json
import shlex
import subprocess
import sys
from pathlib import Path

import numpy as np

from halfcar_gym import agents
from halfcar_gym.training import cpu_model

DATA = Path(agents.__file__).resolve().parent / "data"


def curve_difference(run: Path, shipped: Path) -> float:
    """Largest relative difference of the two evaluation curves (inf if their shapes differ)."""
    a = np.load(run / "evaluations.npz")["results"].mean(axis=1)
    b = np.load(shipped / "evaluations.npz")["results"].mean(axis=1)
    if a.shape != b.shape:
        return float("inf")
    return float(np.max(np.abs(a - b) / np.abs(b)))


def retrain(name: str, work: Path) -> Path:
    """The retrained run of shipped ``name`` (its card's command, output moved to ``work``)."""
    out = work / name
    if (out / "meta.json").is_file():
        return out
    meta = json.loads((DATA / name / "meta.json").read_text())
    argv = shlex.split(meta["command"])
    if argv[:2] != ["halfcar-gym", "train"] or "--out" not in argv:
        raise SystemExit(f"{name}: its command is not a halfcar-gym train run ({meta['command']!r})")
    argv[argv.index("--out") + 1] = str(out)
    argv[0] = str(Path(sys.executable).with_name("halfcar-gym"))
    subprocess.run(argv, check=True, capture_output=True, text=True)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("names", nargs="+", help="shipped agents (halfcar_gym.agents.list())")
    ap.add_argument("--work", type=Path, default=Path("runs/retime"), help="where the runs go")
    ap.add_argument("--tolerance", type=float, default=1e-2, help="largest relative curve difference")
    ap.add_argument("--load", default="one run at a time, otherwise quiet", help="what else ran")
    args = ap.parse_args()
    unknown = [n for n in args.names if n not in agents.list()]
    if unknown:
        raise SystemExit(f"not shipped: {unknown}; shipped: {agents.list()}")
    print("| agent | learn, now (s) | env share | the card's (s) | curve difference | recorded |")
    print("|---|---:|---:|---:|---:|---|")
    for name in args.names:
        run = retrain(name, args.work)
        new = json.loads((run / "meta.json").read_text())
        path = DATA / name / "meta.json"
        shipped = json.loads(path.read_text())
        diff = curve_difference(run, DATA / name)
        ok = diff <= args.tolerance
        if ok:
            shipped["quiet_retime"] = {
                "wall_time_s": new["wall_time_s"],
                "env_time_share": new["env_time_share"],
                "machine": f"{cpu_model()}, {new['machine']}",
                "load": args.load,
                "date": datetime.date.today().isoformat(),
                "curve_difference": round(diff, 6),
                "versions": new["versions"],
            }
            path.write_text(json.dumps(shipped, indent=2) + "\n")
        print(f"| `{name}` | {new['wall_time_s']} | {new['env_time_share']} | {shipped['wall_time_s']} | "
              f"{diff:.2e} | {'yes' if ok else 'no: not the shipped run'} |")  # fmt: skip


if __name__ == "__main__":
    main()
