"""The README's headline table: the normalised score of a dozen references and shipped agents,
per suite (mean ± 95 % CI over runs: training seeds × cars × scenarios), the rliable IQM across
tasks and training seeds, and the rough-road tier's class E at 100 km/h (100 = ``nmpc``).

Reads a benchmark's output (``runs.csv``, ``aggregates.csv``: ``halfcar-gym benchmark --periods
0.01 --agents all,<extra seeds> --out DIR``) and the rough tier's costs
(``docs/data/rough_tier_table.json``, ``scripts/results/rough_tier_table.py``).

Usage: .venv/bin/python scripts/results/headline_table.py DIR [--rough docs/data/rough_tier_table.json]
"""

from __future__ import annotations

import argparse
import csv
import json
import math
from pathlib import Path

import numpy as np

from halfcar_gym.evaluate import ci95

#: The rows, in order, with what each is told (privileged information in the table's words).
ROWS: dict[str, str] = {
    "passive": "nothing",
    "lqr": "state, front road",
    "lqr_fault_aware": "state, front road, **the faults** (a bound)",
    "lqg": "sensors",
    "lqg_ftc": "sensors (finds the faults)",
    "rbf_fosmc_ftc": "state (estimates the faults)",
    "nmpc": "state, front road, the nonlinear car",
    "bc-nmpc-residual-lqr-rough": "as `lqr`",
    "ppo-force-residual-lqg-curriculum": "sensors",
    "ppo-force-road-linear-healthy": "state, front road",
    "ppo-force-sensors-history-linear-healthy": "sensors, 15 frames",
    "ppo-force-sensors-fdi-curriculum": "sensors, the detector's estimates",
}
SUITES = ("paper-healthy", "paper-fault", "random-faults")
ROUGH_ROAD, ROUGH_REFERENCE = "E-100", "nmpc"


def mean_ci(x: np.ndarray) -> str:
    """``mean ± half-width`` of the 95 % t interval (the mean alone for one run)."""
    mean, half, _ = ci95(x[np.isfinite(x)])
    if math.isnan(mean):
        return "–"
    return f"{mean:.0f}" + ("" if math.isnan(half) else f" ± {half:.0f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("bench", type=Path, help="a benchmark's output folder")
    ap.add_argument("--rough", type=Path, default=Path("docs/data/rough_tier_table.json"))
    args = ap.parse_args()
    with (args.bench / "runs.csv").open() as f:
        runs = [r for r in csv.DictReader(f) if math.isclose(float(r["period"]), 0.01)]
    with (args.bench / "aggregates.csv").open() as f:
        iqm = {r["policy"]: r for r in csv.DictReader(f) if r["metric"] == "IQM"}
    rough = json.loads(args.rough.read_text())["costs"]
    passive, reference = (np.array(rough[k][ROUGH_ROAD]) for k in ("passive", ROUGH_REFERENCE))

    head = ["policy", "told", "training seeds", *SUITES, "IQM [95 % CI]", "rough E, 100 km/h"]
    print("| " + " | ".join(head) + " |\n|" + "---|" * len(head))
    for name, told in ROWS.items():
        mine = [r for r in runs if r["group"] == name]
        seeds = {r["training_seed"] for r in mine if r["training_seed"] != ""}
        cells = [f"`{name}`", told, str(len(seeds)) if seeds else "–"]
        for suite in SUITES:
            cells.append(mean_ci(np.array([float(r["score"] or "nan") for r in mine if r["suite"] == suite])))
        a = iqm.get(name)
        cells.append(
            f"{float(a['estimate']):.0f} [{float(a['low']):.0f}, {float(a['high']):.0f}]" if a else "–"
        )
        cost = rough.get(name, {}).get(ROUGH_ROAD)
        cells.append(mean_ci(100 * (passive - np.array(cost)) / (passive - reference)) if cost else "–")
        print("| " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
