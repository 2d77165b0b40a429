"""What gain scheduling can buy under the paper's law: the RBF scheduler, the constants of each
action set (train-chosen, and the clairvoyant in-sample bound), the damper weights tracking the
optimum (``fosmc_lqr_damper``), the learned schedulers, and force-mode policies for scale, on
the same held-out cars.

Every row runs on the benchmark gain env's reward (``HalfCarGainBench-v0``, 10 ms, 10 s) on road
seeds 3100+ (used by no training run, no search and no suite): ``--cars`` seeds per scenario of
paper-healthy and paper-fault, ``--cars-random`` per scenario of random-faults (24 scenarios).
Cells: mean over cars of cost / passive cost of the same car, ± the 95 % t interval; ``Δ rbf``:
the paired difference to ``rbf_gain`` on the same cars (negative = better), ± its 95 % interval.

    .venv/bin/python scripts/results/gain_headroom.py --out docs/gain_headroom.md

The agents that left the curated zoo are read from their training runs (``runs/<name>-s0``, made
by ``make agents``); the shipped ones by name.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

import halfcar_gym as hg
from halfcar_gym import _registration
from halfcar_gym import evaluate as ev
from halfcar_gym import scenarios as _scenarios
from halfcar_gym.agents import load as load_agent
from halfcar_gym.benchmark.entries import GAIN_CONTROLLERS
from halfcar_gym.gain_scheduling import constants as gc
from halfcar_gym.gain_scheduling import search as gs
from halfcar_gym.policies import ConstantGainPolicy, RbfGainScheduler, ReferencePolicy

SUITES = ("paper-healthy", "paper-fault", "random-faults")
FORCE_AGENTS = ("ppo-force-healthy", "runs/ppo-force-road-healthy-s0", "ppo-force-residual-lqg-curriculum")
GAIN_AGENTS = (
    "ppo-gain-healthy",
    "runs/ppo-gain-curriculum-s0",
    "runs/ppo-gain-damper-healthy-s0",
    "runs/ppo-gain-damper-curriculum-s0",
    "runs/ppo-gain-damper-tracker-curriculum-s0",
    "ppo-gain-damper-tracker-fault-aware-curriculum",
)
REWARD = {"reward_weights": _registration.BENCHMARK_KWARGS["reward_weights"]}


def jobs(cars: int, cars_random: int) -> dict[str, list]:
    out = {}
    for suite in SUITES:
        n = cars_random if suite == "random-faults" else cars
        out[suite] = [(sc, list(range(3100, 3100 + n))) for sc in _scenarios.load(suite)]
    return out


def costs(spec, suite_jobs, mode: str, extra: dict | None = None) -> np.ndarray:
    over = {**REWARD, "action_mode": mode, **(extra or {})}
    eid = _registration.BENCHMARK_GAIN_ENV_ID if mode == "gain" else _registration.BENCHMARK_ENV_ID
    runs = ev.run_env(spec, suite_jobs, control_period=0.01, env_overrides=over, env_id=eid)
    return np.array([r["cost"] for job in runs for r in job])


def per_scenario_costs(policies: list, suite_jobs, schedule: str) -> np.ndarray:
    """Costs of a different constant action per scenario (the clairvoyant constants)."""
    out = []
    for pol, job in zip(policies, suite_jobs, strict=True):
        out.extend(costs(pol, [job], "gain", {"gain_schedule": schedule}))
    return np.array(out)


def cell(x: np.ndarray) -> str:
    mean, half, _ = ev.ci95(x)
    return f"{mean:.3f} ± {half:.3f}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cars", type=int, default=32, help="seeds per scenario of paper-healthy/paper-fault")
    ap.add_argument("--cars-random", type=int, default=4, help="seeds per scenario of random-faults")
    ap.add_argument("--out", type=Path, default=None, help="write the markdown table here")
    ap.add_argument("--json", type=Path, default=None, help="write the raw numbers here")
    ap.add_argument(
        "--agents",
        default=",".join(GAIN_AGENTS),
        help="comma-separated gain-mode agents (shipped names or run folders; default the shipped ones)",
    )
    ap.add_argument(
        "--search",
        action="store_true",
        help="also the schedule of each action set searched by CMA-ES on the training seeds "
        "(halfcar_gym.gain_scheduling.search; ~10 min per action set on 2 cores)",
    )
    ap.add_argument("--generations", type=int, default=30, help="CMA-ES generations of --search")
    args = ap.parse_args()
    t0 = time.time()
    J = jobs(args.cars, args.cars_random)
    rows: dict[str, dict[str, np.ndarray]] = {}
    notes: list[str] = []
    passive = {s: costs(lambda env: ReferencePolicy(env, "passive"), J[s], "force") for s in SUITES}

    def add(label: str, fn) -> None:
        rows[label] = {s: fn(s) / passive[s] for s in SUITES}
        print(label, {s: round(float(v.mean()), 4) for s, v in rows[label].items()}, flush=True)

    add("rbf_gain (RBF scheduler, gains)", lambda s: costs(lambda env: RbfGainScheduler(env), J[s], "gain"))
    healthy_only = gc.train_chosen_constant("gains", suites=("paper-healthy",))
    notes.append(f"constant chosen on the healthy suite only (gains): action {healthy_only.action}")
    pol_h = ConstantGainPolicy(healthy_only.action)
    add("constant, chosen on healthy only (gains)", lambda s: costs(pol_h, J[s], "gain", pol_h.env_kwargs))
    constant_rows: dict[str, str] = {}
    for schedule in ("gains", "gains_damper"):
        choice = gc.train_chosen_constant(schedule)
        notes.append(
            f"train-chosen constant ({schedule}): action {tuple(round(v, 2) for v in choice.action)}, "
            f"search score {choice.score:.4f} on seeds {list(choice.seeds)}"
        )
        pol = ConstantGainPolicy(choice.action)
        constant_rows[schedule] = f"constant, train-chosen ({schedule})"
        add(
            f"constant, train-chosen ({schedule})",
            lambda s, pol=pol: costs(pol, J[s], "gain", pol.env_kwargs),
        )
        if args.search:
            found = gs.search_schedule(schedule, start=choice.action, generations=args.generations)
            notes.append(
                f"searched schedule ({schedule}): CMA-ES from the train-chosen constant, "
                f"{found.evaluations} candidates, search score {found.start_score:.4f} -> {found.score:.4f} "
                f"(seeds {list(found.seeds)}, 5 s runs); weights {np.round(found.weights, 3).tolist()}"
            )
            sched = found.policy()
            add(
                f"schedule searched by CMA-ES ({schedule}, state feedback)",
                lambda s, p=sched: costs(p, J[s], "gain", p.env_kwargs),
            )
        clair = {}
        for s in SUITES:
            # In-sample: chosen on the very cars it is scored on (all scenarios share the seeds).
            best = gc.clairvoyant_constants(s, schedule, seeds=J[s][0][1])
            clair[s] = [ConstantGainPolicy(best[sc.name].action) for sc, _ in J[s]]
        add(
            f"constant, clairvoyant per scenario ({schedule}, in-sample bound)",
            lambda s, clair=clair, schedule=schedule: per_scenario_costs(clair[s], J[s], schedule),
        )
    for name, target in (("fosmc_lqr_damper", "lqr"), ("fosmc_lqr_fault_aware_damper", "lqr_fault_aware")):
        schedule = {"gain_schedule": GAIN_CONTROLLERS[name]}
        add(
            f"{name} (gains_damper tracking {target}, privileged)",
            lambda s, n=name, kw=schedule: costs(lambda env: ReferencePolicy(env, n), J[s], "gain", kw),
        )
    for name in [a for a in args.agents.split(",") if a]:
        try:
            agent = load_agent(name)
        except (ValueError, FileNotFoundError) as e:
            notes.append(f"{name}: not shipped ({e})")
            continue
        kw = dict(agent.env_kwargs)
        schedule = kw.get("gain_schedule", "gains")
        label = f"{name} (learned, {schedule})"
        add(label, lambda s, a=agent, kw=kw: costs(a, J[s], "gain", kw))
        const = rows[constant_rows[schedule]]
        notes.append(
            f"{label} − train-chosen constant ({schedule}), paired: "
            + ", ".join(f"{s} {cell(rows[label][s] - const[s])}" for s in SUITES)
        )
    add("lqr (force, the optimum)", lambda s: costs(lambda env: ReferencePolicy(env, "lqr"), J[s], "force"))
    for name in FORCE_AGENTS:
        agent = load_agent(name)
        add(f"{name} (force)", lambda s, a=agent: costs(a, J[s], "force", dict(a.env_kwargs)))
    base = rows["rbf_gain (RBF scheduler, gains)"]
    n = {s: len(passive[s]) for s in SUITES}
    lines = [
        "| row | "
        + " | ".join(f"{s} (n = {n[s]})" for s in SUITES)
        + " | Δ rbf "
        + " | Δ rbf ".join(("healthy", "fault", "random"))
        + " |",
        "|---|" + "---|" * (2 * len(SUITES)),
    ]
    for label, r in rows.items():
        diffs = [cell(r[s] - base[s]) if r is not base else "–" for s in SUITES]
        lines.append(
            f"| {label} | " + " | ".join(cell(r[s]) for s in SUITES) + " | " + " | ".join(diffs) + " |"
        )
    text = "\n".join(lines) + "\n\n" + "\n".join(f"- {x}" for x in notes) + "\n"
    text += f"\n{hg.__name__} gain headroom, {time.time() - t0:.0f} s wall time\n"
    print(text)
    if args.out:
        args.out.write_text(text)
    if args.json:
        args.json.write_text(json.dumps({k: {s: v.tolist() for s, v in r.items()} for k, r in rows.items()}))


if __name__ == "__main__":
    main()
