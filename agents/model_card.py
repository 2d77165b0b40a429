"""A model card per agent, from its training record (``meta.json``) and a benchmark CSV.

    .venv/bin/halfcar-gym benchmark --out benchmark-results          # or --quick
    .venv/bin/python agents/model_card.py benchmark-results/benchmark.csv [--agents a,b] [--out DIR]

Writes ``MODEL_CARD.md`` into each agent's folder (the shipped ones under
``envs/halfcar_gym/agents/data/<name>/``, or a run folder given by path), or into ``--out DIR`` as
``<name>.md``. A card says what the agent is (algorithm, env, action mode, control period, what it
observes, the faults it trained on, seed, steps, wall time, command, versions), its episode cost
on every suite of the CSV against passive, the optimum ``lqr`` (privileged), the sensors' optimum
``lqg`` and the paper's fault-tolerant ``rbf_fosmc_ftc`` (mean ± 95 % CI, the CSV's paired ratios
and changes), the cost by
fault kind, and its limits, each derived from the record and the numbers (privileged inputs,
fault kinds where it does worse than ``rbf_fosmc_ftc``, one training seed, CIs over few runs).
"""

from __future__ import annotations

import argparse
import csv
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

REFERENCES = ("passive", "lqr", "lqg", "rbf_fosmc_ftc")
CURRICULUM = "a curriculum of random faults, severity 0 → 1 over the first third of training"


def _half(h: float) -> float:
    return 0.0 if math.isnan(h) else h


def read_csv(path: str | Path) -> list[dict[str, Any]]:
    """The benchmark CSV's rows (``halfcar_gym.benchmark.write``), numbers as floats."""
    rows = []
    with open(path, newline="", encoding="utf-8") as f:
        for r in csv.DictReader(f):
            for k in ("period", "n", "mean", "ci_half", "change_pct", "change_ci_half", "ratio_passive",
                      "ratio_passive_ci_half", "ratio_optimum", "ratio_optimum_ci_half"):  # fmt: skip
                try:
                    r[k] = float(r[k]) if r.get(k) not in (None, "") else math.nan
                except ValueError:
                    r[k] = math.nan
            rows.append(r)
    if not rows:
        raise ValueError(f"{path}: no rows (expected halfcar-gym benchmark's benchmark.csv)")
    return rows


def _cell(rows: Sequence[Mapping[str, Any]], policy: str, suite: str, period: float, kind: str = "*",
          metric: str = "cost") -> Mapping[str, Any] | None:  # fmt: skip
    for r in rows:
        if (r["policy"] == policy and r["suite"] == suite and r["scenario"] == "*" and r["fault_kind"] == kind
                and r["metric"] == metric and abs(r["period"] - period) < 1e-12):  # fmt: skip
            return r
    return None


def _pm(mean: float, half: float, digits: int = 3, pct: bool = False) -> str:
    if math.isnan(mean):
        return "–"
    unit = " %" if pct else ""
    sign = "+" if pct and mean > 0 else ""
    half_s = "" if math.isnan(half) else f" ± {half:.{1 if pct else digits}f}"
    return f"{sign}{mean:.{1 if pct else digits}f}{unit}{half_s}"


def _observes(meta: Mapping[str, Any]) -> list[str]:
    kw = meta.get("env_kwargs", {})
    out = [
        "the full plant state up to a common vertical offset, and the road slope under the wheelbase "
        '(`observe="state"`: privileged, what `lqr` uses)'
        if kw.get("observe") == "state"
        else 'the car\'s sensors only (`observe="sensors"`: velocities, deflections, accelerations)'
    ]
    if kw.get("observe_fault"):
        out.append("each actuator's effectiveness (`observe_fault`: privileged fault state)")
    if kw.get("observe_force"):
        out.append("the delivered actuator forces (`observe_force`: a load cell)")
    if kw.get("observe_diagnosis"):
        out.append(
            "the reference fault detector's alarm and estimates (`observe_diagnosis`: from the sensors, "
            "not privileged)"
        )
    if kw.get("preview"):
        out.append(f"{kw['preview']} road preview points (`preview`)")
    if kw.get("road_history"):
        out.append(
            f"{kw['road_history']} points of the front road over the wheelbase delay (`road_history`: "
            "privileged, what the optimum `lqr` reads)"
        )
    if kw.get("history"):
        out.append(f"its last {kw['history']} observations (`history`)")
    if meta.get("algo") == "ppo_lstm":
        out.append("an LSTM's memory of what it has observed (RecurrentPPO)")
    if kw.get("residual_on") and kw.get("action_mode") == "gain":
        out.append(
            f"the action of its base scheduler `{kw['residual_on']}` (it learns a residual on it, "
            "in action units × `residual_scale`)"
        )
    elif kw.get("residual_on"):
        out.append(f"the forces of its base controller `{kw['residual_on']}` (it learns a residual on it)")
    scale = float(kw.get("action_scale", 1.0))
    if scale != 1.0:
        out.append(f"(its action: ±{scale:g} × the force limit per unit, `action_scale`)")
    return out


def _imitation(im: Mapping[str, Any]) -> str:
    """The training line of a behaviour-cloned agent (``agents/imitate_mpc.py``)."""
    return (
        f"- Behaviour cloning, not RL: the actor fitted by least squares to `{im['expert']}`'s residual "
        f"(horizon {im['expert_horizon_s']} s) over {im['samples']} recorded periods "
        f"({im['collect_wall_s']} s to record in {im.get('collect_parts', 1)} processes side by side, "
        f"{im['fit_wall_s']} s to fit; held-out MSE "
        f"{im['held_out_mse']:.2e}); the PPO run `{im['template']}` gave the network's form, the env and "
        "the starting weights"
    )


def _retime(rt: Mapping[str, Any]) -> str:
    """The card's line for a re-measured training time (``agents/retime_shipped.py``)."""
    return (
        f"- Re-timed {rt['date']} ({rt['machine']}; {rt['load']}): the same command and seed learned in "
        f"{rt['wall_time_s']} s, its learning curve within {rt['curve_difference']:.1e} of this run's "
        "(the wall time above was taken beside another training run)"
    )


def _score(rows: Sequence[Mapping[str, Any]], name: str, suite: str, period: float) -> str:
    r = _cell(rows, name, suite, period, metric="score")
    return "–" if r is None else _pm(r["mean"], r["ci_half"], digits=1)


def card(
    name: str, meta: Mapping[str, Any], rows: Sequence[Mapping[str, Any]], role: str | None = None
) -> str:
    """The Markdown model card of agent ``name``; ``role``: why it ships (the curated zoo's
    :data:`halfcar_gym.agents.ROLES`)."""
    kw = meta.get("env_kwargs", {})
    hp = meta.get("hyperparams") or {}
    period = float(kw.get("control_period", 0.01))
    mine = [r for r in rows if r["policy"] == name and abs(r["period"] - period) < 1e-12]
    if not mine:
        raise ValueError(f"agent {name!r}: no rows at its {period * 1e3:g} ms period in the benchmark CSV")
    suites = list(dict.fromkeys(r["suite"] for r in mine))
    faults = meta.get("faults", "none")
    excluded = meta.get("exclude_kinds") or []
    mode = str(kw.get("action_mode", "force"))
    if mode == "gain":
        what = {"gains_damper": "the switching gains and the damper weight per corner"}
        scheduled = what.get(kw.get("gain_schedule", "gains"), "the two switching gains")
        mode += f" ({scheduled}, k_max {kw.get('k_max')})"
    lines = [
        f"# {name}",
        "",
        f"A {str(meta.get('algo', '?')).upper()} "
        + ("policy (behaviour-cloned, see Training)" if meta.get("imitation") else "agent")
        + f" for `{meta.get('env_id')}` in "
        f"{mode} mode, controlling every {period * 1e3:g} ms. Load it with "
        f"`halfcar_gym.agents.load({name!r})`.",
        *(["", f"Why it ships: {role}."] if role else []),
        "",
        "## Training",
        "- Faults: "
        + ("none (healthy car)" if faults == "none" else CURRICULUM)
        + (f", never drawing {', '.join(excluded)}" if excluded else ""),
        *(
            [
                "- Roads: the rough tier's (`HalfCarRoughBench-v0`: ISO 8608 classes B-E at 40-120 km/h, "
                "class and speed drawn per episode)"
            ]
            if meta.get("roads") == "rough"
            else []
        ),
        *([_imitation(meta["imitation"])] if meta.get("imitation") else []),
        f"- Seed {meta.get('seed')}, {meta.get('timesteps')} env steps, {meta.get('wall_time_s')} s wall "
        f"time ({meta.get('machine', '?')}); command: `{meta.get('command', '?')}`",
        *([_retime(meta["quiet_retime"])] if meta.get("quiet_retime") else []),
        *(
            [
                f"- The model is the evaluation callback's best (`best_model.zip`, RL Zoo's `--load-best`), "
                f"at {meta['best_model']['timesteps']} steps: chosen on the training run's evaluation "
                "cars (seeds 500000+), never on the benchmark's"
            ]
            if meta.get("shipped_model") == "best_model.zip" and meta.get("best_model")
            else []
        ),
        f"- Policy: {hp.get('policy', 'MlpPolicy')}"
        + (f", `policy_kwargs={hp['policy_kwargs']}`" if hp.get("policy_kwargs") else ""),
        "- Versions: " + ", ".join(f"{k} {v}" for k, v in (meta.get("versions") or {}).items()),
        "",
        "## What it observes",
        *[f"- {o}" for o in _observes(meta)],
        "",
        "## Scores",
        "Episode cost (mean −reward per control period under the benchmark reward; passive ≈ 1), mean ± "
        "95 % CI over the runs (n) of each suite; `× passive` and `× lqr` the paired ratios, Δ the paired "
        "change against `rbf_fosmc_ftc` (negative = cheaper). `lqr` is the optimum for the linearised car "
        "(privileged: the state and the front road over the wheelbase delay; nothing beats it on the linear "
        "plant), `lqg` the optimum for what the sensors see. `score` = 100 × (passive − cost) / (passive − "
        "reference) per run, 0 = passive, 100 = `lqr_fault_aware` (`lqr` told the faults; `lqr` itself on a "
        "healthy car), runs without headroom left out.",
        "",
        f"| suite | n | {name} | × passive | × lqr | score | Δ vs rbf_fosmc_ftc | passive | lqr | lqg "
        "| rbf_fosmc_ftc |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    limits: list[str] = []
    for s in suites:
        me = _cell(rows, name, s, period)
        if me is None:
            continue
        refs = [_cell(rows, p, s, period) for p in REFERENCES]
        ref_txt = [_pm(r["mean"], r["ci_half"]) if r else "–" for r in refs]
        lines.append(
            f"| {s} | {me['n']:.0f} | {_pm(me['mean'], me['ci_half'])} | "
            f"{_pm(me['ratio_passive'], me['ratio_passive_ci_half'])} | "
            f"{_pm(me.get('ratio_optimum', math.nan), me.get('ratio_optimum_ci_half', math.nan))} | "
            f"{_score(rows, name, s, period)} | "
            f"{_pm(me['change_pct'], me['change_ci_half'], pct=True)} | " + " | ".join(ref_txt) + " |"
        )
        if me["n"] <= 5:
            limits.append(f"`{s}`: only {me['n']:.0f} runs: wide CIs, close policies are not separated.")
        if me["change_pct"] - _half(me["change_ci_half"]) > 0:
            limits.append(
                f"`{s}`: costlier than `rbf_fosmc_ftc` beyond the CI "
                f"({_pm(me['change_pct'], me['change_ci_half'], pct=True)})."
            )
        ratio = me.get("ratio_optimum", math.nan)
        if not math.isnan(ratio) and ratio > 1.0:
            limits.append(
                f"`{s}`: {100 * (ratio - 1):.1f} % above the optimum `lqr` (paired ratio "
                f"{_pm(ratio, me.get('ratio_optimum_ci_half', math.nan))})."
            )
    kinds = [r for r in mine if r["scenario"] == "*" and r["fault_kind"] != "*" and r["metric"] == "cost"]
    if kinds:
        lines += ["", "## By fault kind", "", f"| suite | kind | n | {name} | Δ vs rbf_fosmc_ftc | lqr |",
                  "|---|---|---|---|---|---|"]  # fmt: skip
        for r in kinds:
            lqr = _cell(rows, "lqr", r["suite"], period, r["fault_kind"])
            lqr_txt = _pm(lqr["mean"], lqr["ci_half"]) if lqr else "–"
            lines.append(
                f"| {r['suite']} | {r['fault_kind']} | {r['n']:.0f} | {_pm(r['mean'], r['ci_half'])} | "
                f"{_pm(r['change_pct'], r['change_ci_half'], pct=True)} | {lqr_txt} |"
            )
            low = r["change_pct"] - _half(r["change_ci_half"])
            if r["change_pct"] > 0:
                sure = "beyond the CI" if low > 0 else "within the CI"
                limits.append(
                    f"`{r['suite']}`, {r['fault_kind']} faults: costlier than `rbf_fosmc_ftc` "
                    f"({_pm(r['change_pct'], r['change_ci_half'], pct=True)}, {sure})."
                )
    if kw.get("observe") == "state" or kw.get("observe_fault"):
        limits.append("Privileged inputs (see above): a production car does not measure them all.")
    if faults == "none":
        limits.append("Trained on a healthy car only.")
    if excluded:
        limits.append(f"Never saw {', '.join(excluded)} faults in training.")
    limits.append(f"One training seed ({meta.get('seed')}); trained and scored at {period * 1e3:g} ms only.")
    lines += ["", "## Limits", *[f"- {x}" for x in limits], ""]
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    import json

    from halfcar_gym import agents

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("csv", help="a benchmark.csv written by halfcar-gym benchmark")
    ap.add_argument(
        "--agents", default=None, help="comma-separated shipped names or run folders (default: shipped)"
    )
    ap.add_argument(
        "--out", default=None, help="write <name>.md here instead of MODEL_CARD.md in each folder"
    )
    args = ap.parse_args(argv)
    rows = read_csv(args.csv)
    names = agents.list() if args.agents is None else [a for a in args.agents.split(",") if a]
    for a in names:
        folder = agents._root() / a if a in agents.list() else Path(a)
        meta = json.loads((folder / "meta.json").read_text(encoding="utf-8"))
        name = folder.name
        dest = Path(args.out) / f"{name}.md" if args.out else folder / "MODEL_CARD.md"
        dest.parent.mkdir(parents=True, exist_ok=True)
        dest.write_text(card(name, meta, rows, agents.role(name)), encoding="utf-8")
        print(dest)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
