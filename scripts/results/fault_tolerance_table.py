"""Fault tolerance from the sensors: cost / passive of the references under one faulty actuator
(each kind, front and rear), both stuck, random faults and healthy cars, on the same held-out
cars (benchmark env, force mode, 10 ms, 5 s runs, fault from t = 1 s, seeds 880000+).

    .venv/bin/python scripts/results/fault_tolerance_table.py [--cars 16] [--gain] [--agents a,b,...|DIR,...]

Prints a Markdown table (mean of the paired ratios cost / passive) and, for ``lqg_ftc`` against
``lqr_fault_aware`` (told the faults) and ``rbf_fosmc_ftc``, the paired difference with its 95 % CI
(Student t over cars). ``--gain`` adds the gain-mode references (``rbf_gain``, the paper's RBF
scheduling, and ``fosmc_lqg_ftc_damper``, the damper weights tracking ``lqg_ftc``) on the same cars
and cost; agents run in their own action mode and are compared with ``lqg_ftc`` and
``rbf_fosmc_ftc`` (force mode) or with ``fosmc_lqg_ftc_damper`` and ``rbf_gain`` (gain mode).
``--action-clip A`` clips the force-mode references' actions to ±A (a share of the force limit:
what they lose in an agent's action range, e.g. 0.25 for ``action_scale = 0.25``).
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import numpy as np

import halfcar_gym as hg
from halfcar_gym.benchmark.entries import GAIN_CONTROLLERS, env_id_of
from halfcar_gym.evaluate import ci95

SEED = 880_000
POLICIES = ("rbf_fosmc_ftc", "lqr", "lqr_fault_aware", "lqg", "lqg_ftc")
GAIN_POLICIES = ("rbf_gain", "fosmc_lqg_ftc_damper")


def cases() -> dict[str, object]:
    out: dict[str, object] = {"healthy": None}
    for axle, (f, r) in (("front", (True, False)), ("rear", (False, True))):

        def pick(v: float, f: bool = f) -> tuple[float, float]:
            return (v, 0.0) if f else (0.0, v)

        out[f"bias +500 N {axle}"] = hg.Fault.bias(*pick(500.0), onset=1.0)
        out[f"bias −250 N {axle}"] = hg.Fault.bias(*pick(-250.0), onset=1.0)
        out[f"stuck {axle}"] = hg.Fault.stuck(f, r, onset=1.0)
        out[f"dead {axle}"] = hg.Fault.dead(f, r, onset=1.0)
        out[f"gain 0.3 {axle}"] = hg.Fault.gain(*((0.3, 1.0) if f else (1.0, 0.3)), onset=1.0)
        out[f"drift 0.2/s {axle}"] = hg.Fault.drift(f, r, rate_per_s=0.2, floor=0.2, onset=1.0)
        out[f"intermittent {axle}"] = hg.Fault.intermittent(f, r, period=1.0, duty=0.5, onset=1.0)
    out["both stuck"] = hg.Fault.stuck(True, True, onset=1.0)
    out["random (severity 1)"] = hg.FaultSampler(severity=1.0)
    return out


def _agent(spec: str):
    from halfcar_gym import agents

    return agents.load(spec)


def run(
    name: str, fault: object, cars: int, agent=None, clip: float | None = None, make_policy=None
) -> np.ndarray:
    """Mean cost per step of each of ``cars`` cars under ``name`` (a reference, or ``agent``, or
    in force mode the policy ``make_policy(env)`` builds); ``clip``: the actions clipped to ±clip."""
    if agent is not None:
        kw = {k: v for k, v in agent.env_kwargs.items() if k not in ("faults", "reward_weights")}
    elif name in GAIN_POLICIES:
        kw = {"action_mode": "gain", "gain_schedule": GAIN_CONTROLLERS.get(name, "gains")}
    else:
        kw = {"action_mode": "force"}
    kw["max_episode_steps"] = 500
    if fault is not None:
        kw["faults"] = fault
    env_id = env_id_of(kw.get("action_mode", "force"))
    env = gym.make_vec(env_id, num_envs=cars, vectorization_mode="vector_entry_point", **kw)
    obs, _ = env.reset(seed=SEED)
    if agent is not None:
        policy = agent
    elif make_policy is not None:
        policy = make_policy(env)
    elif name == "rbf_gain":
        policy = hg.RbfGainScheduler(env)
    else:
        policy = hg.ReferencePolicy(env, name)
    cost = np.zeros(cars)
    for _ in range(500):
        actions, _ = policy.predict(obs)
        if clip is not None:
            actions = np.clip(actions, -clip, clip)
        obs, reward, *_ = env.step(actions)
        cost -= reward
    env.close()
    return cost / 500


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cars", type=int, default=16)
    ap.add_argument("--gain", action="store_true", help="add the gain-mode references")
    ap.add_argument("--agents", default="", help="shipped agents or run folders to add")
    ap.add_argument("--action-clip", type=float, default=None, help="clip the force references' actions")
    args = ap.parse_args()
    if args.action_clip is not None and not 0.0 < args.action_clip <= 1.0:
        ap.error(f"--action-clip {args.action_clip}: expected a share of the force limit in (0, 1]")
    agents = {a: _agent(a) for a in args.agents.split(",") if a}
    references = [*POLICIES, *(GAIN_POLICIES if args.gain else ())]
    names = [*references, *agents]
    compared = [("lqg_ftc", "lqr_fault_aware"), ("lqg_ftc", "rbf_fosmc_ftc")]
    if args.gain:
        compared.append(("fosmc_lqg_ftc_damper", "rbf_gain"))
    for a, agent in agents.items():
        gain = agent.env_kwargs.get("action_mode") == "gain"
        bases = ("fosmc_lqg_ftc_damper", "rbf_gain") if gain else ("lqg_ftc", "rbf_fosmc_ftc")
        compared += [(a, b) for b in bases]
    missing = {b for _, b in compared} - set(names)
    if missing:
        ap.error(f"--agents in gain mode need --gain (their references {sorted(missing)})")
    head = [f"{a} − {b} (95 % CI)" for a, b in compared]
    print("| fault | " + " | ".join(names + head) + " |")
    print("|---|" + "---:|" * (len(names) + len(head)))
    for label, fault in cases().items():
        cars = 3 * args.cars if label.startswith("random") else args.cars
        base = run("passive", fault, cars)
        ratio = {
            n: run(n, fault, cars, clip=None if n in GAIN_POLICIES else args.action_clip) / base
            for n in references
        }
        ratio.update({a: run(a, fault, cars, agent) / base for a, agent in agents.items()})
        cells = [f"{ratio[n].mean():.3f}" for n in names]
        for a, b in compared:
            m, h, _ = ci95(ratio[a] - ratio[b])
            cells.append(f"{m:+.3f} ± {h:.3f}")
        print(f"| {label} | " + " | ".join(cells) + " |", flush=True)


if __name__ == "__main__":
    main()
