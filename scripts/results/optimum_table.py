"""The optimum yardstick against everything else, on the benchmark env: cost / passive of the LQR
family, lqg, the paper's fault-tolerant controller and the shipped force-mode agents, healthy
on the nonlinear and the linear plant (ksn = csn = 0, the plant the LQR designs are optimal for),
and under random faults; the Riccati prediction of lqr's cost on the linear plant; design times.

    .venv/bin/python scripts/results/optimum_table.py [--cars 16] [--fault-cars 48] [--no-agents]

Setting: ``halfcar_gym/HalfCarBench-v0`` (10 ms control, balanced reward), class B at 60 km/h,
5 s, seeds 3000+ (healthy) and 3500+ (faults, ``FaultSampler(severity=1.0)``), used by no
training run and no suite; cost = mean −reward per control period; ratios paired per car, mean
± 95 % CI (Student t). Physical columns (nonlinear, healthy): RMS over the run and the cars.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np
import scipy.linalg

import halfcar_gym as hg
from halfcar_gym import _core, agents
from halfcar_gym._registration import BENCHMARK_ENV_ID, BENCHMARK_REWARD_WEIGHTS
from halfcar_gym.evaluate import ci95

LINEAR = {"ksn_front": 0.0, "ksn_rear": 0.0, "csn_front": 0.0, "csn_rear": 0.0}
REFERENCES = {
    "passive": ("passive", None),
    "lqr_independent_road": ("lqr_independent_road", None),
    "lqr": ("lqr", None),
    "lqr_preview (0.1 s)": ("lqr_preview", None),
    "lqr_preview (0.3 s)": ("lqr_preview", {"lqr_preview_s": 0.3}),
    "lqr_fault_aware": ("lqr_fault_aware", None),
    "lqg": ("lqg", None),
    "rbf_fosmc_ftc": ("rbf_fosmc_ftc", None),
}


def run(policy_of, cars: int, seed: int, kwargs: dict) -> dict[str, np.ndarray]:
    env = gym.make_vec(BENCHMARK_ENV_ID, num_envs=cars, vectorization_mode="vector_entry_point", **kwargs)
    obs, info = env.reset(seed=seed)
    policy = policy_of(env)
    steps = env.unwrapped._engine.cfg["max_episode_steps"]
    cost = np.zeros(cars)
    sq = {k: np.zeros(cars) for k in ("body_acc", "pitch_acc", "defl_rear", "tire_load_rear")}
    force = np.zeros(cars)
    for _ in range(steps):
        actions, _ = policy.predict(obs)
        obs, reward, _, _, info = env.step(actions)
        cost -= reward
        for k in sq:
            sq[k] += info[k] ** 2
        force += (info["force"] ** 2).mean(axis=1)
    out = {k: np.sqrt(v / steps) for k, v in sq.items()}
    out["force"] = np.sqrt(force / steps)
    out["cost"] = cost / steps
    return out


def ratio(x: np.ndarray, base: np.ndarray) -> str:
    mean, half, _ = ci95(x / base)
    return f"{mean:.3f} ± {half:.3f}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cars", type=int, default=16)
    ap.add_argument("--fault-cars", type=int, default=48)
    ap.add_argument("--no-agents", action="store_true")
    args = ap.parse_args()
    policies = {
        name: (lambda env, c=c, p=p: hg.ReferencePolicy(env, c, p)) for name, (c, p) in REFERENCES.items()
    }
    kwargs_of = {name: {"action_mode": "force"} for name in policies}
    if not args.no_agents:
        for name in agents.list():
            agent = agents.load(name)
            if agent.env_kwargs.get("action_mode") == "force":
                policies[name] = lambda env, a=agent: a
                kwargs_of[name] = dict(agent.env_kwargs)
    t0 = time.perf_counter()
    rows = {}
    for name, make in policies.items():
        kw = kwargs_of[name]
        healthy = run(make, args.cars, 3000, kw)
        linear = run(make, args.cars, 3000, {**kw, "params": LINEAR})
        faults = run(make, args.fault_cars, 3500, {**kw, "faults": hg.FaultSampler(severity=1.0)})
        rows[name] = (healthy, linear, faults)
    base = rows["passive"]
    print(
        f"Benchmark env, class B 60 km/h, 5 s; healthy: {args.cars} cars (seeds 3000+); random faults "
        f"(severity 1): {args.fault_cars} cars (seeds 3500+); cost / passive paired per car, mean ± 95 % CI\n"
    )
    print(
        "| policy | cost / passive (nonlinear) | linear plant | random faults | body acc (m/s²) | "
        "pitch acc (rad/s²) | rear defl (mm) | rear tire load (N) | force RMS (N) |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for name, (h, lin, f) in rows.items():
        cells = [
            ratio(h["cost"], base[0]["cost"]),
            ratio(lin["cost"], base[1]["cost"]),
            ratio(f["cost"], base[2]["cost"]),
        ]
        phys = [
            h["body_acc"].mean(),
            h["pitch_acc"].mean(),
            1e3 * h["defl_rear"].mean(),
            h["tire_load_rear"].mean(),
        ]
        phys.append(h["force"].mean())
        print(f"| {name} | " + " | ".join(cells) + " | " + " | ".join(f"{v:.3g}" for v in phys) + " |")
    print(f"\n(wall {time.perf_counter() - t0:.0f} s)")
    # The Riccati prediction on the linear plant, against the closed loop.
    weights = {f"lqr_weight_{k}": v for k, v in BENCHMARK_REWARD_WEIGHTS.items()}
    t = time.perf_counter()
    _core.lqr_design(0.01, params=LINEAR, controller_params=weights)
    design_s = time.perf_counter() - t
    d = _core.lqr_design(0.01, params=LINEAR, controller_params=weights, dense=True)
    p = scipy.linalg.solve_discrete_are(d["a"], d["b"], d["q"], d["r"], s=d["n"])
    predicted = np.trace(d["g"].T @ p @ d["g"]) + np.trace(d["q_noise"])
    print(f"\nlqr design (register of {d['register_len']} entries at 60 km/h): {1e3 * design_s:.2f} ms")
    for seed in (7000, 8000, 9100):
        kw = {"action_mode": "force", "max_episode_steps": 2000, "params": LINEAR}
        env = gym.make_vec(BENCHMARK_ENV_ID, num_envs=256, vectorization_mode="vector_entry_point", **kw)
        obs, _ = env.reset(seed=seed)
        pol = hg.ReferencePolicy(env, "lqr")
        total = np.zeros(256)
        for k in range(2000):
            a, _ = pol.predict(obs)
            obs, r, *_ = env.step(a)
            if k >= 50:
                total -= r
        c = total / 1950
        se = c.std(ddof=1) / np.sqrt(len(c))
        print(
            f"linear plant, 256 cars × 19.5 s, seeds {seed}+: closed loop {c.mean():.4f} ± {1.96 * se:.4f}, "
            f"Riccati prediction {predicted:.4f} ({100 * (c.mean() / predicted - 1):+.2f} %)"
        )


if __name__ == "__main__":
    main()
