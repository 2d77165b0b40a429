"""The README's main job: the passive car against the reference controllers, healthy and with
both actuators at half effectiveness (δ = 0.5, the paper's fault).

Prints the six RMS indicators on an ISO 8608 class B road at 60 km/h, mean over seeds.
Run with ``python -m halfcar_gym.demo`` (or ``make demo``).
"""

from __future__ import annotations

import argparse

import numpy as np

from . import INDICATORS, Fault, Road, simulate

UNITS = {"body_acc": "m/s²", "pitch_acc": "rad/s²", "defl_front": "m", "defl_rear": "m",
         "tire_load_front": "N", "tire_load_rear": "N"}  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--duration", type=float, default=10.0, help="s")
    args = parser.parse_args()

    road = Road.iso8608("B", speed_mps=60 / 3.6)
    half = Fault.gain(0.5, 0.5)
    cases = {
        "passive": ("passive", None),
        "SMC": ("smc", None),
        "FRSMC": ("rbf_fosmc", None),
        "SMC δ=0.5": ("smc", half),
        "FRFTC δ=0.5": ("rbf_fosmc_ftc", half),
    }
    rows = {}
    for name, (controller, fault) in cases.items():
        runs = [
            simulate(controller, duration=args.duration, road=road, fault=fault, seed=s, record=False).metrics
            for s in range(args.seeds)
        ]
        rows[name] = {k: float(np.mean([r[k] for r in runs])) for k in INDICATORS}

    print(f"ISO 8608 class B, 60 km/h, {args.duration:g} s, mean RMS over {args.seeds} seeds")
    width = max(len(n) for n in cases) + 2
    print(f"{'indicator':<22}" + "".join(f"{n:>{width}}" for n in cases))
    for k in INDICATORS:
        label = f"{k} ({UNITS[k]})"
        fmt = ".1f" if k.startswith("tire") else ".4f"
        print(f"{label:<22}" + "".join(f"{rows[n][k]:>{width}{fmt}}" for n in cases))


if __name__ == "__main__":
    main()
