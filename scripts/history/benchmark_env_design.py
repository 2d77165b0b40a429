"""The measurements behind the benchmark env's settings (docs/api.md, "The benchmark envs").

    .venv/bin/python scripts/history/benchmark_env_design.py          # about 20 s

1. Reward weights: the full-state LQR, designed on each candidate reward, against passive on the
   same cars (its cost ratio, and what it does to each indicator): v0's default weights let the
   optimum trade road holding for comfort; the benchmark's balanced weights do not.
2. Control period: the same under the benchmark reward at 2 and 10 ms.
3. Discount: the LQR designed with discount γ (scipy's DARE on √γ Ad, √γ Bd) and scored on the
   undiscounted env cost: how short a horizon still finds the optimum, at 2 and 10 ms.

Class B at 60 km/h, 8 cars on seeds 700..707 (never used by training or the benchmark suites),
5 s each, ``terminate_on_travel=False``; cost = mean −reward per control period.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import scipy.linalg as sl

import halfcar_gym as hg
from halfcar_gym._registration import BENCHMARK_ENV_ID, BENCHMARK_REWARD_WEIGHTS

V0_WEIGHTS = {"body_acc": 1.0, "pitch_acc": 0.5, "deflection": 1.0, "tire_load": 0.5, "effort": 0.01}
CARS, SEED, DURATION = 8, 700, 5.0


def run(gain: np.ndarray | None, weights: dict[str, float], period: float) -> tuple[float, np.ndarray]:
    """Mean per-step cost and the six RMS indicators of u = −K z (None: passive)."""
    steps = round(DURATION / period)
    env = gym.make_vec(BENCHMARK_ENV_ID, num_envs=CARS, vectorization_mode="vector_entry_point",
                       control_period=period, max_episode_steps=steps, reward_weights=weights)  # fmt: skip
    _, info = env.reset(seed=SEED)
    total = np.zeros(CARS)
    limit = hg.default_params()["force_limit"]
    for _ in range(steps):
        if gain is None:
            a = np.zeros((CARS, 2), dtype=np.float32)
        else:
            z = np.hstack([info["state"], info["road"]])
            a = np.clip(-(z @ gain.T) / limit, -1, 1).astype(np.float32)
        _, r, _, _, info = env.step(a)
        total += r
    return float(np.mean(-total / steps)), info["episode_rms"].mean(axis=0)


def design(weights: dict[str, float], period: float) -> dict[str, np.ndarray]:
    return hg.lqr_design(period, controller_params={f"lqr_weight_{k}": v for k, v in weights.items()})


def discounted_gain(d: dict[str, np.ndarray], gamma: float) -> np.ndarray:
    a, b, q, r, n = (d[k] for k in ("ad", "bd", "qd", "rd", "nd"))
    s = np.sqrt(gamma)
    p = sl.solve_discrete_are(s * a, s * b, q, r, s=n)
    return np.linalg.solve(r + gamma * b.T @ p @ b, gamma * b.T @ p @ a + n.T)


def row(label: str, cost: float, passive: float, rms: np.ndarray, rms0: np.ndarray) -> str:
    rel = rms / rms0
    return (f"| {label} | {cost:.4f} | {cost / passive:.3f} | {rel[0]:.2f} | {rel[1]:.2f} | "
            f"{rel[2]:.2f} / {rel[3]:.2f} | {rel[4]:.2f} / {rel[5]:.2f} |")  # fmt: skip


HEADER = ("| case | lqr cost | × passive | body acc | pitch acc | deflection f / r | tire load f / r |\n"
          "|---|---|---|---|---|---|---|")  # fmt: skip


def main() -> None:
    print("1-2. LQR designed on each reward, indicators as a ratio to passive on the same cars\n")
    print(HEADER)
    for period in (0.002, 0.01):
        for name, w in (("v0 default", V0_WEIGHTS), ("benchmark (balanced)", BENCHMARK_REWARD_WEIGHTS)):
            c0, r0 = run(None, w, period)
            c, r = run(design(w, period)["k"], w, period)
            print(row(f"{name}, {period * 1e3:g} ms", c, c0, r, r0))
    print("\n3. LQR designed with discount γ, scored undiscounted (benchmark reward)\n")
    print("| period | γ | horizon T/(1−γ) | cost × passive | body acc × passive | tire load f × passive |")
    print("|---|---|---|---|---|---|")
    for period in (0.002, 0.01):
        w = BENCHMARK_REWARD_WEIGHTS
        d = design(w, period)
        c0, r0 = run(None, w, period)
        for gamma in (0.95, 0.98, 0.99, 0.995, 0.999, 1.0):
            k = d["k"] if gamma == 1.0 else discounted_gain(d, gamma)
            c, r = run(k, w, period)
            horizon = "∞" if gamma == 1.0 else f"{period / (1 - gamma):.2f} s"
            print(f"| {period * 1e3:g} ms | {gamma} | {horizon} | {c / c0:.3f} | {r[0] / r0[0]:.2f} | "
                  f"{r[4] / r0[4]:.2f} |")  # fmt: skip


if __name__ == "__main__":
    main()
