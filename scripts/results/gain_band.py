"""Where gain mode's actions are useful: cost / passive of constant switching gains and constant
damper weights, against the sampled loop gain g = (ε + K/Φ) T of the law's reaching dynamics
(docs/api.md, "Gain mode's action band").

Each row: the benchmark gain env's reward (``HalfCarGainBench-v0``), class B at 60 km/h, 5 s,
mean over road seeds 900..915 (the tuning seeds), healthy and with both actuators at half
effectiveness (the paper's fault). Gains are set through an explicit ``k_max``, so the table does
not depend on the default band it justifies.

    .venv/bin/python scripts/results/gain_band.py
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

import halfcar_gym as hg
from halfcar_gym import _registration
from halfcar_gym import evaluate as ev
from halfcar_gym import scenarios as _scenarios
from halfcar_gym.policies import ConstantGainPolicy, ReferencePolicy

SEEDS = list(range(900, 916))
K_WIDE = (40.0, 40.0)
REWARD = {"reward_weights": _registration.BENCHMARK_KWARGS["reward_weights"]}


def mean_cost(spec, sc, period: float, extra: dict) -> float:
    mode = extra.get("action_mode", "force")
    eid = _registration.BENCHMARK_GAIN_ENV_ID if mode == "gain" else _registration.BENCHMARK_ENV_ID
    runs = ev.run_env(
        spec, [(sc, SEEDS)], control_period=period, env_overrides={**REWARD, **extra}, env_id=eid
    )
    return float(np.mean([r["cost"] for r in runs[0]]))


def action(k: float) -> float:
    return 2.0 * k / K_WIDE[0] - 1.0


def main() -> None:
    law = hg.controller_defaults("fosmc")
    eps, phi = law["epsilon"], law["boundary_heave"]
    scenarios = {
        "healthy": replace(_scenarios.load("paper-healthy")[0], duration=5.0),
        "δ = 0.5": replace(_scenarios.load("paper-fault")[0], duration=5.0),
    }
    gain_env = {"action_mode": "gain", "k_max": K_WIDE}
    for period in (0.01, 0.002):
        edge = phi * (0.5 - eps * period) / period
        print(f"\ncontrol period {period * 1e3:g} ms (band edge g = 0.5: K = {edge:g})")
        print("surface  K       g      " + "  ".join(f"{n:>8}" for n in scenarios))
        passive = {
            n: mean_cost(lambda env: ReferencePolicy(env, "passive"), sc, period, {})
            for n, sc in scenarios.items()
        }
        for surface, ks in (("heave", (0, 0.5, 1, 2, 3, 5, 10)), ("pitch", (0, 0.5, 1, 2, 3, 5))):
            for k in ks:
                a = (action(k), action(0.0)) if surface == "heave" else (action(0.0), action(k))
                cells = [
                    mean_cost(ConstantGainPolicy(a), sc, period, gain_env) / passive[n]
                    for n, sc in scenarios.items()
                ]
                g = (eps + k / phi) * period
                print(f"{surface:<8} {k:<7g} {g:<6.3f} " + "  ".join(f"{c:8.4f}" for c in cells))
        print("damper weight c (K = 0 heave, 0.5 pitch)")
        for c in (0.0, 0.25, 0.5, 0.75, 1.0):
            kw = {**gain_env, "gain_law_params": {"damper_cancel": c}}
            cells = [
                mean_cost(ConstantGainPolicy((action(0), action(0.5))), sc, period, kw) / passive[n]
                for n, sc in scenarios.items()
            ]
            print(f"damper   {c:<7g} {'':<6} " + "  ".join(f"{v:8.4f}" for v in cells))


if __name__ == "__main__":
    main()
