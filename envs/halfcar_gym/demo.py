"""The README's main job: passive against a skyhook-damped active car, healthy and faulted.

Prints the six RMS indicators on an ISO 8608 class B road at 60 km/h, mean over seeds.
Run with ``python -m halfcar_gym.demo`` (or ``make demo``).
"""

from __future__ import annotations

import argparse

import numpy as np

from . import INDICATORS, Fault, Road, simulate

UNITS = {"body_acc": "m/s²", "pitch_acc": "rad/s²", "defl_front": "m", "defl_rear": "m",
         "tire_load_front": "N", "tire_load_rear": "N"}  # fmt: skip


def skyhook(c_sky: float = 2500.0, a: float = 1.2, b: float = 1.2):
    """Ideal skyhook: each actuator pushes against the absolute velocity of its body corner."""

    def control(state: np.ndarray) -> tuple[float, float]:
        heave_rate, pitch_rate = state[4], state[5]
        return (-c_sky * (heave_rate - a * pitch_rate), -c_sky * (heave_rate + b * pitch_rate))

    return control


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--duration", type=float, default=10.0, help="s")
    args = parser.parse_args()

    road = Road.iso8608("B", speed_mps=60 / 3.6)
    cases = {
        "passive": ("passive", None),
        "skyhook": (skyhook(), None),
        "skyhook δ=0.5": (skyhook(), Fault.gain(0.5, 0.5)),
        "skyhook front dead": (skyhook(), Fault.dead(front=True, rear=False, onset=2.0)),
    }
    rows = {}
    for name, (controller, fault) in cases.items():
        runs = [
            simulate(controller, duration=args.duration, road=road, fault=fault, seed=s,
                     control_period=0.01, record=False).metrics
            for s in range(args.seeds)
        ]  # fmt: skip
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
