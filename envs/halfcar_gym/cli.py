"""The ``halfcar-gym`` console command (``halfcar-gym --help``, ``halfcar-gym COMMAND --help``)."""

from __future__ import annotations

import argparse
import json
import math
import shlex
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

from . import evaluate as ev
from . import scenarios, tuning
from ._core import INDICATORS
from .executor import add_executor_args, get_executor

DESCRIPTION = (
    "Nonlinear half-car active suspension with actuator faults: a Rust simulator served as Gymnasium "
    "environments, the paper's controllers, learned agents and their benchmark. halfcar-gym COMMAND --help "
    "tells more."
)
EPILOG = """\
e.g.
  halfcar-gym train --algo ppo --timesteps 60000 --out runs/mine
  halfcar-gym benchmark --quick --agents all,runs/mine
  python -m rl_zoo3.train --algo ppo --env halfcar_gym/HalfCarBench-v0 --gym-packages halfcar_gym \\
      -conf "$(halfcar-gym hyperparams --algo ppo)" --env-kwargs observe:"'state'"
"""


#: The benchmark command's default suites: the paper's and the random faults, so that `make demo`
#: stays about two minutes (all six suites of DEFAULT_SUITES took 447 s quick, docs/api.md).
CLI_SUITES = ("paper-healthy", "paper-fault", "random-faults")


class _HelpFormatter(argparse.HelpFormatter):
    """Shows each option's default (unless None/False or the help text already says it)."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        default = action.default
        if (
            "default" in text
            or default in (None, False, "", argparse.SUPPRESS)
            or not action.option_strings
            or isinstance(action, argparse._HelpAction | argparse._VersionAction)
        ):
            return text
        shown = ",".join(map(str, default)) if isinstance(default, list | tuple) else "%(default)s"
        return f"{text} (default {shown})"


class _TopHelpFormatter(argparse.RawDescriptionHelpFormatter, _HelpFormatter):
    """Keeps the epilog's examples as written."""


def _check_out_dir(path: str | Path, flag: str = "--out") -> Path:
    """``path`` as a folder that exists (made here) and can be written, else ValueError."""
    from .training import writable_folder

    return writable_folder(path, f"{flag} {str(Path(path))!r}")


def _check_out_file(path: str | Path, flag: str) -> Path:
    out = Path(path)
    if out.is_dir():
        raise ValueError(f"{flag} {str(out)!r}: is a folder, expected a file name")
    if not out.parent.is_dir():
        raise ValueError(f"{flag} {str(out)!r}: its folder {str(out.parent)!r} does not exist")
    return out


def _check_figures(args: argparse.Namespace) -> None:
    """Figures need matplotlib (the bench extra): say so before a long run, not after it."""
    import importlib.util

    if not getattr(args, "no_figures", True) and importlib.util.find_spec("matplotlib") is None:
        raise ValueError(
            "figures need matplotlib: pip install 'halfcar-gym[bench]', or pass --no-figures for the "
            "tables and CSV only"
        )


def _check_ray_address(args: argparse.Namespace) -> None:
    """A ``--ray-address host:port`` where nothing listens fails in a second, not after Ray's
    tens of seconds of retries."""
    address = getattr(args, "ray_address", None)
    if not address or getattr(args, "executor", "ray") != "ray" or address in ("auto", "local"):
        return
    import socket

    hostport = address.split("://", 1)[-1]
    host, _, port = hostport.rpartition(":")
    if not host or not port.isdigit():
        raise ValueError(f"--ray-address {address!r}: expected 'auto', 'host:port' or 'ray://host:port'")
    try:
        with socket.create_connection((host.strip("[]"), int(port)), timeout=2.0):
            pass
    except OSError as e:
        raise ValueError(
            f"--ray-address {address!r}: no Ray cluster answers there ({e.strerror or e}); start one "
            "with 'ray start --head' or leave --ray-address out to start a local Ray"
        ) from None


#: The paper's Table 2 (healthy) and Table 3 (δ = 0.5), RMS in SI units. Table 3 prints the
#: faulty rear deflection as 0.2461 (ten times every other value; probably 0.0246): kept as printed.
PAPER_TABLE2: dict[str, dict[str, float]] = {
    "SMC": dict(zip(INDICATORS, (0.1856, 0.3207, 0.0134, 0.0127, 329.5, 320.1), strict=True)),
    "GASMC": dict(zip(INDICATORS, (0.1464, 0.3031, 0.0125, 0.0117, 314.9, 303.4), strict=True)),
    "FRSMC": dict(zip(INDICATORS, (0.1318, 0.2678, 0.0109, 0.0099, 279.1, 266.94), strict=True)),
}
PAPER_TABLE3: dict[str, dict[str, float]] = {
    "NF(SMC)": PAPER_TABLE2["SMC"],
    "Fault": dict(zip(INDICATORS, (0.5041, 0.3653, 0.0256, 0.2461, 676.7, 642.1), strict=True)),
    "PSFTC": dict(zip(INDICATORS, (0.1595, 0.3272, 0.0142, 0.0133, 344.4, 332.5), strict=True)),
    "FRFTC": dict(zip(INDICATORS, (0.1514, 0.3195, 0.0129, 0.0116, 320.1, 316.5), strict=True)),
}
SERIES = [
    ("body_acc", "body acceleration (m/s²)"),
    ("pitch_acc", "pitch acceleration (rad/s²)"),
    ("defl_front", "front suspension deflection (m)"),
    ("defl_rear", "rear suspension deflection (m)"),
    ("tire_load_front", "front tire dynamic load (N)"),
    ("tire_load_rear", "rear tire dynamic load (N)"),
]


def _improvement_pct(table: ev.Table, policy: str, metric: str) -> float:
    return float(table.value(policy, metric, column="improvement_pct"))


def paper_improvement(paper: Mapping[str, Mapping[str, float]], policy: str, base: str, metric: str) -> float:
    """The paper's improvement % of ``policy`` over ``base`` from its tables."""
    b = paper[base][metric]
    return 100.0 * (b - paper[policy][metric]) / b


def _bar_chart(path: Path, table: ev.Table, paper: Mapping[str, Mapping[str, float]], policies: Sequence[str],
               base: str, title: str) -> None:  # fmt: skip
    import matplotlib.pyplot as plt
    import numpy as np

    fig, ax = plt.subplots(figsize=(9, 4))
    x = np.arange(len(INDICATORS))
    width = 0.8 / (2 * len(policies))
    for i, p in enumerate(policies):
        ours = [_improvement_pct(table, p, m) for m in INDICATORS]
        err = [table.value(p, m, column="improvement_ci_half") for m in INDICATORS]
        err = [0.0 if math.isnan(e) else e for e in err]
        theirs = [paper_improvement(paper, p, base, m) for m in INDICATORS]
        ax.bar(x + (2 * i) * width - 0.4 + width / 2, ours, width, yerr=err, label=f"{p} (ours)")
        ax.bar(x + (2 * i + 1) * width - 0.4 + width / 2, theirs, width, label=f"{p} (paper)", hatch="//",
               alpha=0.6)  # fmt: skip
    ax.axhline(0, color="k", lw=0.8)
    ax.set_xticks(x, INDICATORS, rotation=20)
    ax.set_ylabel(f"improvement over {base} (%)")
    ax.set_title(title)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def _time_series(out: Path, first_fig: int, runs: Sequence[tuple[str, Any]], title: str) -> list[Path]:
    """One PNG per signal of SERIES, each with every ``(label, SimulationResult)``."""
    import matplotlib.pyplot as plt

    paths = []
    for k, (key, ylabel) in enumerate(SERIES):
        fig, ax = plt.subplots(figsize=(8, 3))
        for label, r in runs:
            t = r.series["t"]
            keep = t <= 5.0
            ax.plot(t[keep], r.series[key][keep], lw=0.9, label=label)
        ax.set_xlabel("t (s)")
        ax.set_ylabel(ylabel)
        ax.set_title(f"Fig. {first_fig + k}: {ylabel.split(' (')[0]}, {title}")
        ax.legend(fontsize=8)
        fig.tight_layout()
        path = out / f"fig{first_fig + k:02d}.png"
        fig.savefig(path, dpi=90)
        plt.close(fig)
        paths.append(path)
    return paths


class _Progress:
    def __init__(self, total: int, enabled: bool = True):
        self.bar = None
        if enabled:
            try:
                from tqdm import tqdm

                self.bar = tqdm(total=total, desc="halfcar-gym paper", unit="run", file=sys.stderr)
            except ImportError:  # pragma: no cover - without the bench extra
                self.bar = None

    def __call__(self, n: int) -> None:
        if self.bar is not None:
            self.bar.update(n)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def paper(args: argparse.Namespace) -> int:
    _check_out_dir(args.out)
    _check_figures(args)
    _check_ray_address(args)
    with get_executor(args.executor, address=args.ray_address) as ex:
        return _paper(args, ex)


def _paper(args: argparse.Namespace, ex: Any) -> int:
    t0 = time.perf_counter()
    out = _check_out_dir(args.out)
    duration = args.duration if args.duration is not None else (5.0 if args.quick else None)
    seeds = list(range(args.seeds))
    over = dict(args.controller_params or {})
    specs: dict[str, Any] = {
        name: {"controller": "smc", **tuning.load_baseline(name)[1], **over} for name in tuning.BASELINES
    }
    if args.retune:
        results = []
        for name in tuning.BASELINES:
            r = tuning.tune(name, fixed=over, executor=ex)
            print(
                f"retuned {name}: J = {r.objective:.4f} (smc {r.smc_objective:.4f}), {r.evaluated} "
                f"candidates in {r.wall_s:.1f} s ({r.candidates_per_s:.0f}/s)"
            )
            results.append(r)
            specs[name] = {"controller": "smc", **r.params}
        tuning.write_baselines(results, out / "tuned_baselines.toml")
    gasmc, psftc = specs["gasmc"], specs["psftc"]
    smc = {"controller": "smc", **over}
    frsmc = {"controller": "rbf_fosmc", **over}
    frftc = {"controller": "rbf_fosmc_ftc", **over}

    healthy = scenarios.load("paper-healthy")
    fault = scenarios.load("paper-fault")
    if duration is not None:
        healthy = [replace(s, duration=duration) for s in healthy]
        fault = [replace(s, duration=duration) for s in fault]
    cp = args.control_period
    n_runs = len(seeds) * 6 + (0 if args.no_figures else 6)
    progress = _Progress(n_runs, enabled=not args.no_progress)
    kw = {"seeds": seeds, "control_period": cp, "progress": progress, "executor": ex}
    t2 = ev.evaluate({"SMC": smc, "GASMC": gasmc, "FRSMC": frsmc}, healthy, baseline="SMC", **kw)
    f3 = ev.evaluate({"Fault": smc, "PSFTC": psftc, "FRFTC": frftc}, fault, **kw)
    t3 = ev.merge(
        [(t2, {"SMC": "NF(SMC)"}), (f3, {"Fault": "Fault", "PSFTC": "PSFTC", "FRFTC": "FRFTC"})],
        baseline="Fault",
        suite="paper-healthy+paper-fault",
        scenario="δ = 0.5 (NF(SMC): healthy)",
    )
    what = (
        f"ISO 8608 class B, 60 km/h, {healthy[0].duration:g} s, seeds 0..{len(seeds) - 1}, "
        f"control every {(cp or healthy[0].dt) * 1e3:g} ms; mean ± 95 % CI (Student t) over seeds, "
        "(paired improvement %)"
        + (f"; controller_params {json.dumps(over)} for every controller" if over else "")
        + ("; GASMC/PSFTC retuned" if args.retune else "; GASMC/PSFTC from data/tuned_baselines.toml")
    )
    texts = {}
    for name, table, paper_t, head in (
        ("table2", t2, PAPER_TABLE2, "Table 2 (healthy), improvement vs SMC"),
        ("table3", t3, PAPER_TABLE3, "Table 3 (δ = 0.5; NF(SMC) healthy), improvement vs Fault"),
    ):
        table.to_csv(out / f"{name}.csv", paper=paper_t)
        md = table.to_markdown(paper=paper_t)
        texts[name] = f"{head}. {what}\n\n{md}"
        (out / f"{name}.md").write_text(texts[name], encoding="utf-8")

    if not args.no_figures:
        import matplotlib

        matplotlib.use("Agg")
        s0 = seeds[0]

        def one(sc, spec):
            nc = ev.resolve(spec)
            return sc.simulate(
                nc.controller, seed=s0, control_period=cp, controller_params=dict(nc.params) or None
            )

        h = [(lab, one(healthy[0], sp)) for lab, sp in (("SMC", smc), ("GASMC", gasmc), ("FRSMC", frsmc))]
        progress(3)
        f = [(lab, one(fault[0], sp)) for lab, sp in (("Fault", smc), ("PSFTC", psftc), ("FRFTC", frftc))]
        progress(3)
        _time_series(out, 6, h, f"healthy, seed {s0}")
        _time_series(out, 13, f, f"δ = 0.5, seed {s0}")
        _bar_chart(out / "fig12.png", t2, PAPER_TABLE2, ["GASMC", "FRSMC"], "SMC",
                   "Fig. 12: improvement over SMC (healthy)")  # fmt: skip
        _bar_chart(out / "fig19.png", t3, PAPER_TABLE3, ["PSFTC", "FRFTC"], "Fault",
                   "Fig. 19: improvement over Fault (SMC, δ = 0.5)")  # fmt: skip
    progress.close()
    print(texts["table2"])
    print(texts["table3"])
    print(f"wrote {out}/ in {time.perf_counter() - t0:.1f} s")
    return 0


#: Units of the RMS indicators and the other metrics of ``evaluate`` tables.
UNITS = (
    "units: body_acc, body_acc_wk m/s²; pitch_acc rad/s²; defl_front, defl_rear m; tire_load_front, "
    "tire_load_rear N (RMS over the run); travel_hits steps; peak_force N"
)


def evaluate_cmd(args: argparse.Namespace) -> int:
    names = _csv_list(args.controllers or "")
    csv = None if args.csv is None else _check_out_file(args.csv, "--csv")
    seeds = None if args.seeds is None else list(range(args.seeds))
    suite = scenarios.load(args.suite)
    policies: dict[str, Any] = {n: n for n in names}
    if args.agents:
        from .benchmark import agent_entries

        entries, failed = agent_entries(args.agents)
        if failed:
            raise ValueError("; ".join(f"agent {k}: {v}" for k, v in failed.items()))
        policies.update({e.label: e.spec for e in entries})
    if not policies:
        raise ValueError("give --controllers, --agents or both")
    if args.baseline is not None and args.baseline not in policies:
        raise ValueError(f"--baseline {args.baseline!r}: expected one of {sorted(policies)}")
    table = ev.evaluate(
        policies,
        suite,
        seeds=seeds,
        baseline=args.baseline,
        control_period=args.control_period,
        env_control_period=args.control_period,
    )
    if csv is not None:
        table.to_csv(csv)
    print(
        f"suite {suite.name} v{suite.version}, control every {args.control_period * 1e3:g} ms (agents at "
        "their own period): mean ± 95 % CI over seeds"
        + (f", (paired improvement % vs {args.baseline})" if args.baseline else "")
    )
    print(UNITS)
    print(table.to_markdown())
    return 0


def _csv_list(text: str) -> list[str]:
    return [x.strip() for x in text.split(",") if x.strip()]


def _periods(text: str) -> list[float]:
    try:
        out = [float(x) for x in _csv_list(text)]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r}: expected comma-separated periods in s (0.01,0.002)"
        ) from None
    if not out or any(not (p > 0 and math.isfinite(p)) for p in out):
        raise argparse.ArgumentTypeError(f"{text!r}: expected control periods > 0 (s)")
    return out


def benchmark_quick_seeds() -> tuple[int, ...]:
    from .benchmark import QUICK_SEEDS

    return QUICK_SEEDS


def benchmark_cmd(args: argparse.Namespace) -> int:
    from . import benchmark

    t0 = time.perf_counter()
    _check_out_dir(args.out)
    _check_figures(args)
    _check_ray_address(args)
    suites = _csv_list(args.suite)
    agents: Any = args.agents
    if agents not in ("all", "none"):
        agents = _csv_list(agents)
    policies = None if args.policies is None else _csv_list(args.policies)
    with get_executor(args.executor, address=args.ray_address) as ex:
        result = benchmark.run(
            suites,
            periods=args.periods,
            seeds=None if args.seeds is None else list(range(args.seeds)),
            duration=args.duration,
            quick=args.quick,
            policies=policies,
            agents=agents,
            cache_dir=args.out,
            series=not args.no_figures,
            progress=not args.no_progress,
            executor=ex,
        )
    benchmark.write(result, args.out, figures=not args.no_figures)
    print(result.main_tables())
    if result.quick_note():
        print(f"{result.quick_note()}\n")
    print(
        f"wrote {args.out}/ (benchmark.csv, summary.md, tables{'' if args.no_figures else ', figures'}) "
        f"in {time.perf_counter() - t0:.1f} s ({args.executor} executor)"
    )
    return 0


def dataset_cmd(args: argparse.Namespace) -> int:
    from . import datasets

    env_kwargs: dict[str, Any] = {}
    if args.observe is not None:
        env_kwargs["observe"] = args.observe
    if args.road_history is not None:
        env_kwargs["road_history"] = args.road_history
    ds = datasets.record(
        args.policy,
        episodes=args.episodes,
        out=args.out,
        faults=args.faults,
        seed=args.seed,
        reference=args.reference,
        dataset_id=args.dataset_id,
        env_kwargs=env_kwargs,
    )
    meta = ds.storage.metadata
    print(
        f"wrote the Minari dataset {ds.spec.dataset_id} ({ds.total_episodes} episodes, "
        f"{ds.total_steps} steps) "
        f"under {args.out}/; ref_min_score (passive) {meta.get('ref_min_score'):.2f}, ref_max_score "
        f"({args.reference}) {meta.get('ref_max_score'):.2f}\n"
        f'load it: MINARI_DATASETS_PATH={args.out} python -c "import minari; '
        f"print(minari.load_dataset('{ds.spec.dataset_id}'))\""
    )
    return 0


def fdi_cmd(args: argparse.Namespace) -> int:
    from . import fdi
    from .fdi import reference, report

    t0 = time.perf_counter()
    kinds = _csv_list(args.kinds)
    unknown = [k for k in kinds if k not in reference.TASK_KINDS]
    if not kinds or unknown:
        raise ValueError(
            f"--kinds {args.kinds!r}: expected a comma list of {', '.join(reference.TASK_KINDS)}"
        )
    for flag, value in (("--cars", args.cars), ("--healthy-cars", args.healthy_cars)):
        if value is not None and value < 1:
            raise ValueError(f"{flag} {value}: expected an integer >= 1")
    if not 0 <= args.seed < 2**63 - 10**6:
        raise ValueError(f"--seed {args.seed}: expected an integer in [0, 2**63 - 10**6)")
    detector = report.load_detector(args.detector)
    base = reference.QUICK if args.quick else reference.TaskSetting()
    setting = replace(
        base,
        fault_cars=args.cars if args.cars is not None else base.fault_cars,
        healthy_cars=args.healthy_cars if args.healthy_cars is not None else base.healthy_cars,
        seed=args.seed,
    )
    out = _check_out_dir(args.out)
    say = None if args.no_progress else (lambda what: print(f"fdi: {what}", file=sys.stderr, flush=True))
    episodes = reference.task_episodes(detector, setting, kinds, progress=say)
    result = fdi.score(episodes)
    caption = (
        f"{args.detector} detector: {setting.fault_cars} cars per kind and actuator "
        f"({setting.fault_duration_s:g} s, onset {setting.onset_s[0]:g}-{setting.onset_s[1]:g} s, class B "
        f"60 km/h), {setting.healthy_cars} healthy cars × {setting.healthy_duration_s:g} s (classes B-D, "
        f"40-120 km/h); seeds from {setting.seed}"
    )
    paths = report.write(result, out, caption)
    print(report.markdown(result, caption))
    print(f"wrote {', '.join(str(p) for p in paths)} in {time.perf_counter() - t0:.1f} s")
    return 0


#: ``--algo`` choices (halfcar_gym.training.ALGOS; repeated so that --help needs no import).
TRAIN_ALGOS = ("ppo", "ppo_lstm", "sac", "td3", "tqc", "ars")
#: ``--preset`` choices (halfcar_gym.presets.PRESETS).
TRAIN_PRESETS = ("fast", "fast-sensors", "fast-ppo", "fast-ppo-sensors")
#: ``--backend`` choices (halfcar_gym.training.BACKENDS).
TRAIN_BACKENDS = ("sb3", "sbx")
#: Top-level modules of the sbx extra: a missing one gets that extra's install hint.
_SBX_MODULES = ("sbx", "jax", "jaxlib", "flax", "optax", "tensorflow_probability")


def _number(text: str) -> int | float | None:
    """``text`` as an int or a float (``1e-4`` included, which YAML 1.1 reads as a string)."""
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return None


def _train_params(pairs: Sequence[str] | None) -> dict[str, Any]:
    """``KEY:VALUE`` overrides of the YAML section (RL Zoo's ``-params``): VALUE a number, else
    read as YAML (booleans, strings such as ``policy_kwargs:"dict(net_arch=[64, 64])"``)."""
    import yaml

    out: dict[str, Any] = {}
    for pair in pairs or ():
        key, sep, value = pair.partition(":")
        if not sep or not key:
            raise SystemExit(
                f"halfcar-gym train: --params {pair!r}: expected KEY:VALUE, e.g. learning_rate:1e-4"
            )
        try:
            number = _number(value)
            out[key] = number if number is not None else yaml.safe_load(value)
        except yaml.YAMLError as e:
            raise SystemExit(f"halfcar-gym train: --params {pair!r}: VALUE is not YAML ({e})") from None
    return out


def train_cmd(args: argparse.Namespace, argv: Sequence[str] | None) -> int:
    from . import training

    if args.out is not None:
        _check_out_dir(args.out)
    _apply_preset(args)
    threads, source = training.learner_threads(args.threads)
    which = "torch and XLA" if args.backend == "sbx" else "torch"
    print(f"{which} threads: {threads}, {source} (--threads N to change)", flush=True)
    result = training.train(
        args.algo,
        args.action_mode,
        faults=args.faults,
        exclude_kinds=_csv_list(args.exclude_kinds or ""),
        roads=args.roads,
        observe=args.observe,
        timesteps=args.timesteps,
        seed=args.seed,
        out=args.out,
        conf=args.conf,
        observe_fault=args.observe_fault,
        observe_force=args.observe_force,
        env_kwargs=_train_env_kwargs(args),
        hyperparams=_train_params(args.params),
        progress=not args.no_progress,
        command=shlex.join(["halfcar-gym", *(sys.argv[1:] if argv is None else argv)]),
        threads=args.threads,
        backend=args.backend,
    )
    print(
        f"trained {args.algo} with {args.backend} ({args.action_mode} mode, faults {args.faults}, "
        f"{args.roads} roads) for {result.meta.get('timesteps')} steps in {result.meta.get('wall_time_s')} s "
        f"wall time; wrote {result.out}/"
    )
    if result.meta.get("tensorboard_log"):
        print(f"TensorBoard logs: tensorboard --logdir {result.meta['tensorboard_log']}")
    print(f"score it: halfcar-gym benchmark --quick --agents all,{result.out}")
    return 0


def hyperparams_cmd(args: argparse.Namespace) -> int:
    import shutil

    from .training import ALGOS, hyperparams_path

    if args.write is None:
        print(hyperparams_path(args.algo))
        return 0
    from .presets import PRESETS

    dest = _check_out_dir(args.write, "--write")
    names = (
        [f"{args.algo}.yml"]
        if args.algo
        else [*(f"{a}.yml" for a in ALGOS), *(p.conf for p in PRESETS.values())]
    )
    for name in names:  # the algorithms' YAML, and without --algo the presets' too
        target = dest / name
        shutil.copyfile(hyperparams_path() / name, target)
        print(target)
    return 0


def _apply_preset(args: argparse.Namespace) -> None:
    """``train``'s flags completed from ``--preset`` (the flags given win) and the defaults."""
    from . import presets

    p = presets.get(args.preset) if args.preset else None
    if p is None and args.algo is None:
        raise ValueError(f"--algo is required without --preset (one of {list(TRAIN_ALGOS)})")
    if p is not None and args.algo not in (None, p.algo):
        raise ValueError(
            f"--algo {args.algo} with --preset {args.preset}: the preset trains {p.algo} (its "
            f"hyper-parameters are {p.algo}'s); drop one of them"
        )
    kw = presets.train_kwargs(args.preset) if p else {}
    args.algo = args.algo or kw.get("algo")
    args.action_mode = args.action_mode or kw.get("action_mode", "force")
    args.observe = args.observe or kw.get("observe", "state")
    args.conf = args.conf or kw.get("conf")
    for flag, value in kw.get("env_kwargs", {}).items():
        if getattr(args, flag) is None:
            setattr(args, flag, value)


def _train_env_kwargs(args: argparse.Namespace) -> dict[str, Any]:
    """The env overrides of ``train``'s flags (only those given)."""
    kw: dict[str, Any] = {}
    if args.residual_on is not None:
        kw["residual_on"] = args.residual_on
    if args.observe_diagnosis:
        kw["observe_diagnosis"] = True
    for flag in ("action_scale", "road_history", "history", "max_episode_steps", "gain_schedule"):
        if getattr(args, flag) is not None:
            kw[flag] = getattr(args, flag)
    return kw


def sweep_cmd(args: argparse.Namespace) -> int:
    from . import sweep

    _check_out_dir(args.out)
    _check_ray_address(args)
    try:
        seeds = [int(x) for x in _csv_list(args.train_seeds)]
    except ValueError:
        raise ValueError(f"--seeds {args.train_seeds!r}: expected comma-separated integers >= 0") from None
    result = sweep.sweep(
        _csv_list(args.algos),
        _csv_list(args.action_modes),
        _csv_list(args.faults),
        seeds,
        out=args.out,
        timesteps=args.timesteps,
        cpus_per_trial=args.cpus_per_trial,
        max_concurrent=args.max_concurrent,
        address=args.ray_address,
        benchmark=not args.no_benchmark,
        benchmark_quick=not args.full_benchmark,
    )
    print(sweep.table(result))
    if result.benchmark is not None:
        print(result.benchmark.main_tables())
    print(f"wrote {result.out}/ in {result.wall_s:.1f} s")
    return 0


def _yaml_steps() -> str:
    """The shipped YAMLs' n_timesteps per algorithm and mode, for --timesteps' help."""
    try:
        import yaml  # noqa: F401  (the rl extra)

        from .training import ALGOS, env_id_for, load_hyperparams
    except ImportError:  # without pyyaml: no values to show
        return "see halfcar-gym hyperparams"

    def steps(algo: str, mode: str) -> str | None:
        try:
            return f"{int(load_hyperparams(algo, env_id_for(mode))['n_timesteps']):,} ({mode})"
        except ValueError:  # the YAML has no section for this mode (ars: force only)
            return None

    return ", ".join(
        f"{a} " + " / ".join(x for x in (steps(a, "force"), steps(a, "gain")) if x) for a in ALGOS
    )


def _add_paper_parser(sub: Any) -> None:
    """The ``paper`` command's arguments."""
    p = sub.add_parser(
        "paper",
        help="reproduce the paper's Tables 2 and 3 and Figs. 6-19",
        formatter_class=_HelpFormatter,
        description="The paper's Section 4 on this model: Table 2 (SMC, GASMC, FRSMC; healthy, improvement "
        "against SMC) and Table 3 (NF(SMC) healthy, Fault = SMC under δ = 0.5, PSFTC, FRFTC under δ = 0.5; "
        "improvement against Fault), each with the paper's numbers beside ours, as table2/table3 .csv/.md, "
        "the bar charts fig12.png, fig19.png and the time series fig06-fig11.png (healthy) and "
        "fig13-fig18.png (δ = 0.5) of the first seed's first 5 s. Roads: the paper-healthy and paper-fault "
        "suites (ISO 8608 class B, 60 km/h), control every plant step (1 ms). GASMC and PSFTC come from the "
        "shipped tuned_baselines.toml (--retune reruns GA/PSO first). Figures and progress bars need the "
        "bench extra.",
    )
    p.add_argument("--seeds", type=int, default=10, help="road seeds 0..N-1")
    p.add_argument("--out", default="paper-results", help="output directory")
    p.add_argument("--retune", action="store_true", help="rerun the GA/PSO tuning of GASMC and PSFTC")
    p.add_argument("--quick", action="store_true", help="5 s runs instead of the suites' 10 s")
    p.add_argument("--duration", type=float, default=None, help="s per run (overrides --quick)")
    p.add_argument("--control-period", type=float, default=None, help="s (default: every 1 ms plant step)")
    p.add_argument(
        "--controller-params",
        type=json.loads,
        default=None,
        help="JSON overrides for every controller, e.g. '{\"damper_cancel\": 1}' "
        "(add --retune to tune GASMC/PSFTC under them too)",
    )
    p.add_argument("--no-figures", action="store_true", help="tables only")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_executor_args(p)


def _add_evaluate_parser(sub: Any) -> None:
    """The ``evaluate`` command's arguments."""
    e = sub.add_parser(
        "evaluate",
        help="controllers and agents on one scenario suite: a mean ± 95 %% CI table",
        formatter_class=_HelpFormatter,
        description="Named controllers (through simulate, on the v0 reward's design) and agents (shipped "
        "names or run folders, through the native vector env at their own control period) on every "
        "scenario x seed of a suite: the RMS indicators, mean ± 95 % CI over seeds. For the benchmark "
        "env's reward and the cost column use halfcar-gym benchmark.",
    )
    e.add_argument("--suite", required=True, help=f"one of {scenarios.list()} or a .toml path")
    e.add_argument(
        "--controllers", default="", help="comma-separated names (passive, smc, fosmc, rbf_fosmc, "
        "rbf_fosmc_ftc, lqr, gasmc, psftc)"
    )  # fmt: skip
    e.add_argument("--agents", default="", help="comma-separated shipped agent names, run folders or 'all'")
    e.add_argument("--seeds", type=int, default=None, help="seeds 0..N-1 (default: the suite's)")
    e.add_argument("--baseline", default=None, help="a controller or agent: adds paired improvement %%")
    e.add_argument(
        "--control-period", type=float, default=0.01, help="s between controller calls (the benchmark's)"
    )
    e.add_argument("--csv", default=None, help="also write the tidy rows to this CSV file")


def _add_benchmark_parser(sub: Any) -> None:
    """The ``benchmark`` command's arguments."""
    b = sub.add_parser(
        "benchmark",
        help="every controller, baseline and shipped agent on the same cars: tables, CSV, figures",
        description="Every reference controller (passive, skyhook, the optimum lqr and lqr_preview, "
        "lqr_fault_aware, lqr_independent_road, lqg, smc, fosmc, rbf_fosmc, rbf_fosmc_ftc, gasmc, psftc), "
        "the gain-mode RBF scheduler and best constant gains, and every "
        "shipped agent, on the same cars, roads and faults through the native vector env "
        "(halfcar_gym/HalfCarBench-v0, HalfCarGainBench-v0), so every one has the same episode cost. Writes "
        "benchmark.csv, a Markdown table per period × suite, summary.md and PNG figures to --out; "
        "prints the tables of the main (first) period. See halfcar_gym.benchmark.",
        formatter_class=_HelpFormatter,
    )
    b.add_argument(
        "--quick",
        action="store_true",
        help=f"reduced setting (about a minute): seeds {', '.join(map(str, benchmark_quick_seeds()))} "
        "instead of the suites' own, 5 s runs instead of 10 s, and one scenario per fault kind "
        "in random-faults (6 of 24, the earliest onsets; in rough-roads also the healthy roads at "
        "100 km/h); same policies and periods",
    )
    b.add_argument(
        "--suite",
        default=",".join(CLI_SUITES),
        help=f"comma-separated suite names (default: {','.join(CLI_SUITES)}; also single-front, "
        "single-rear and the rough-road tier rough-roads, which the API's DEFAULT_SUITES include)",
    )
    b.add_argument("--out", default="benchmark-results", help="output directory")
    b.add_argument(
        "--periods",
        type=_periods,
        default=[0.01, 0.002],
        help="comma-separated control periods in s, the first the main one",
    )
    b.add_argument(
        "--seeds", type=int, default=None, help="seeds 0..N-1 for every suite (default: the suites')"
    )
    b.add_argument("--duration", type=float, default=None, help="s per run (default 10; --quick 5)")
    b.add_argument(
        "--agents",
        default="all",
        help="comma-separated shipped agent names and run folders (halfcar-gym train's or RL Zoo's "
        "logs/<algo>/<env>_<n>), 'all' (every shipped agent; mixes like all,runs/mine) or 'none'",
    )
    b.add_argument(
        "--policies",
        default=None,
        help="comma-separated non-agent policies (default all: passive, skyhook, lqr, lqr_preview, "
        "lqr_fault_aware, lqr_independent_road, lqg, lqg_ftc, smc, fosmc, rbf_fosmc, rbf_fosmc_ftc, gasmc, "
        "psftc, rbf_gain, fosmc_lqr_damper, fosmc_lqr_fault_aware_damper, fosmc_lqg_ftc_damper, const_gain, "
        "const_gain_damper); "
        "nmpc, the nonlinear MPC (the mpc extra; about 20 ms per car and period), only when named",
    )
    b.add_argument("--no-figures", action="store_true", help="tables and CSV only")
    b.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_executor_args(b)


def _add_train_parser(sub: Any) -> None:
    """The ``train`` command's arguments."""
    t = sub.add_parser(
        "train",
        help="train a stable-baselines3 (or, --backend sbx, SBX) agent on the benchmark env (needs the rl "
        "extra)",
        description="Train an agent with halfcar_gym.training.train on the benchmark env "
        "(halfcar_gym/HalfCarBench-v0, or HalfCarGainBench-v0 in gain mode): hyper-parameters from the "
        "shipped <algo>.yml (RL Zoo format; halfcar-gym hyperparams prints where), model.zip, "
        "vecnormalize.pkl, meta.json, evaluations.npz, checkpoints/ and TensorBoard logs (tb/) written to "
        "--out.",
        formatter_class=_HelpFormatter,
    )
    t.add_argument("--algo", default=None, choices=TRAIN_ALGOS, help="algorithm (required without --preset)")
    t.add_argument(
        "--preset",
        default=None,
        choices=TRAIN_PRESETS,
        help="a named setting (halfcar_gym.presets): fast (PPO, linear actor, lqr's information) or "
        "fast-sensors (the same on the sensors and 15 frames); the flags given beside it override it",
    )
    t.add_argument(
        "--action-mode", default=None, choices=("force", "gain"), help="env action mode (default force)"
    )
    t.add_argument(
        "--faults",
        default="none",
        choices=("none", "curriculum"),
        help="healthy, or random faults whose severity rises 0 -> 1 over the first third",
    )
    t.add_argument(
        "--exclude-kinds", default="", help="comma-separated fault kinds the curriculum never draws"
    )
    t.add_argument(
        "--roads",
        default="nominal",
        choices=("nominal", "rough"),
        help="roads: the benchmark env's class B at 60 km/h, or the rough tier's (classes B-E at 40-120 "
        "km/h drawn per episode, halfcar_gym/HalfCarRoughBench-v0; force mode)",
    )
    t.add_argument(
        "--observe",
        default=None,
        choices=("state", "sensors"),
        help="observation: the full state (privileged, what lqr uses; the default) or the car's sensors",
    )
    t.add_argument(
        "--timesteps",
        type=int,
        default=None,
        help=f"env steps (default: the YAML's n_timesteps: {_yaml_steps()})",
    )
    t.add_argument("--seed", type=int, default=0, help="training seed")
    t.add_argument(
        "--out", default=None, help="output directory (default runs/<algo>-<mode>-<faults>-s<seed>)"
    )
    t.add_argument(
        "--conf",
        default=None,
        help="RL Zoo YAML (default: the shipped <algo>.yml, see halfcar-gym hyperparams)",
    )
    t.add_argument(
        "--observe-fault",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="observe the actuator effectiveness (privileged; default: with --faults curriculum)",
    )
    t.add_argument(
        "--observe-force",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="observe the delivered actuator forces (a load cell; default: with --faults curriculum)",
    )
    t.add_argument(
        "--residual-on",
        default=None,
        help="learn a residual on this reference controller (env residual_on): force mode e.g. lqr, "
        "gain mode a scheduler of the law (fosmc, rbf_fosmc, fosmc_lqr_damper or "
        "fosmc_lqr_fault_aware_damper with gains_damper)",
    )
    t.add_argument(
        "--action-scale",
        type=float,
        default=None,
        help="force mode: force per unit action / force limit, (0, 1] (env action_scale; default 1)",
    )
    t.add_argument(
        "--gain-schedule",
        choices=["gains", "gains_damper"],
        default=None,
        help="gain mode: schedule the two switching gains (default), or those and the damper weight "
        "per corner (env gain_schedule)",
    )
    t.add_argument(
        "--road-history",
        type=int,
        default=None,
        help="observe K points of the front road over the wheelbase delay (privileged; default 0)",
    )
    t.add_argument(
        "--history", type=int, default=None, help="observe the H previous observations too (default 0)"
    )
    t.add_argument(
        "--max-episode-steps",
        type=int,
        default=None,
        help="training episodes of N control periods (env max_episode_steps; default 500, 5 s)",
    )
    t.add_argument(
        "--observe-diagnosis",
        action="store_true",
        help="observe the reference fault detector's alarm, effectiveness and force-offset estimates "
        "(from the sensors: not privileged)",
    )
    t.add_argument(
        "--params",
        nargs="+",
        metavar="KEY:VALUE",
        default=None,
        help="override the YAML's hyper-parameters (RL Zoo's -params), e.g. learning_rate:1e-4 "
        "policy_kwargs:'dict(net_arch=dict(pi=[], vf=[64, 64]))'",
    )
    t.add_argument(
        "--threads",
        type=int,
        default=None,
        help="the learner's threads: torch's, and with --backend sbx XLA's too (PJRT_NPROC) (default 1, "
        "or OMP_NUM_THREADS: two torch threads beside a busy core ran 5x slower than one, "
        "docs/performance.md)",
    )
    t.add_argument(
        "--backend",
        default="sb3",
        choices=TRAIN_BACKENDS,
        help="the learner: stable-baselines3 (torch, default), or sbx: SBX, the same algorithms in JAX "
        "(ppo, sac, td3, tqc; policy_kwargs translated; needs the sbx extra: pip install "
        "'halfcar-gym[sbx]')",
    )
    t.add_argument("--no-progress", action="store_true", help="no progress bar")


def _add_sweep_parser(sub: Any) -> None:
    """The ``sweep`` command's arguments."""
    w = sub.add_parser(
        "sweep",
        help="a Ray Tune sweep: algorithm x action mode x curriculum x seed, scored by the benchmark",
        description="Train one agent per grid point with the train command's recipe (Ray Tune trials), "
        "score each on held-out cars, then benchmark them all against the references. Writes "
        "sweep.csv, the benchmark's tables and Tune's experiment folder to --out. Needs the ray extra.",
        formatter_class=_HelpFormatter,
    )
    w.add_argument("--algos", default="ppo", help=f"comma-separated, of {', '.join(TRAIN_ALGOS)}")
    w.add_argument("--action-modes", default="force", help="comma-separated: force, gain")
    w.add_argument("--faults", default="none,curriculum", help="comma-separated: none, curriculum")
    w.add_argument("--seeds", dest="train_seeds", default="0", help="comma-separated training seeds")
    w.add_argument("--timesteps", type=int, default=None, help="env steps per trial (default: the YAML's)")
    w.add_argument("--out", default="sweep-results", help="output directory")
    w.add_argument("--cpus-per-trial", type=int, default=1, help="CPUs each trial reserves")
    w.add_argument("--max-concurrent", type=int, default=0, help="trials at once (default: as CPUs allow)")
    w.add_argument("--full-benchmark", action="store_true", help="the full benchmark afterwards, not --quick")
    w.add_argument("--no-benchmark", action="store_true", help="skip the benchmark of the trained agents")
    add_executor_args(w, executor=False)


def _add_dataset_parser(sub: Any) -> None:
    """The ``dataset`` command's arguments."""
    d = sub.add_parser(
        "dataset",
        help="record a reference controller or shipped agent as a Minari dataset (needs the datasets extra)",
        description="Record episodes of --policy on the benchmark env (one car per episode, 5 s, road seeds "
        "--seed, --seed + 1, ...) as a Minari offline-RL dataset under --out (its MINARI_DATASETS_PATH): "
        "observations, actions, rewards, terminations, truncations and the fault labels in infos; "
        "ref_min_score is passive's mean return and ref_max_score the --reference's on the same cars.",
        formatter_class=_HelpFormatter,
    )
    d.add_argument(
        "--policy", required=True, help="a controller name (e.g. lqr), nmpc, or a shipped agent / run"
    )
    d.add_argument("--episodes", type=int, required=True, help="episodes (cars), 1 to 100000")
    d.add_argument("--out", required=True, help="the datasets' folder (MINARI_DATASETS_PATH)")
    d.add_argument("--faults", default="none", choices=("none", "random"), help="healthy, or random faults")
    d.add_argument("--seed", type=int, default=0, help="first road seed")
    d.add_argument("--reference", default="lqr", help="the controller of ref_max_score")
    d.add_argument("--dataset-id", default=None, help="default halfcar/<healthy|random-faults>/<policy>-v0")
    d.add_argument(
        "--observe", default=None, choices=("state", "sensors"), help="a controller's env observation"
    )
    d.add_argument("--road-history", type=int, default=None, help="a controller's env road history points")


def _add_fdi_parser(sub: Any) -> None:
    """The ``fdi`` command's arguments."""
    f = sub.add_parser(
        "fdi",
        help="score a fault detector on the fault-diagnosis task (fdi.json, fdi.md, fdi_delay.png)",
        formatter_class=_HelpFormatter,
        description="Drives the task's cars with the detector and scores its per-step diagnosis against the "
        "env's fault labels: every fault kind on the front only and on the rear only (sizes and onsets as "
        "FaultSampler draws them, class B at 60 km/h) and healthy cars on classes B-D at 40-120 km/h. "
        "Metrics: detection delay (median, 95th percentile; an alarm counts once held 3 control periods), "
        "missed detections by a per-kind deadline, false alarms per healthy car-hour, isolation accuracy "
        "(kind × actuator confusion matrix), effectiveness and force-offset RMSE after 0.5 s.",
    )
    f.add_argument("--out", default="fdi-results", metavar="DIR", help="folder to write into")
    f.add_argument("--quick", action="store_true", help="4 cars per kind and actuator, 8 healthy cars × 10 s")
    f.add_argument(
        "--detector",
        default="reference",
        metavar="SPEC",
        help="'reference' (lqg_ftc's detector) or module:function, a factory env -> policy with predict() "
        "and diagnosis() (see halfcar_gym.fdi.reference)",
    )
    f.add_argument(
        "--kinds",
        default="gain,bias,stuck,dead,intermittent,drift",
        help="fault kinds of the task (comma list)",
    )
    f.add_argument("--cars", type=int, default=None, help="cars per kind and actuator (default 16, quick 4)")
    f.add_argument("--healthy-cars", type=int, default=None, help="healthy cars (default 60, quick 8)")
    f.add_argument("--seed", type=int, default=770_000, help="first car seed (cars take consecutive seeds)")
    f.add_argument("--no-progress", action="store_true", help="no progress lines on stderr")


def _add_hyperparams_parser(sub: Any) -> None:
    """The ``hyperparams`` command's arguments."""
    h = sub.add_parser(
        "hyperparams",
        help="where the shipped RL Zoo hyper-parameter files are (for python -m rl_zoo3.train -conf)",
        formatter_class=_HelpFormatter,
        description="Prints the folder of the shipped hyper-parameter files (package data, RL Zoo's format: "
        "one section per benchmark env id), or with --algo the file of one algorithm, or copies them into "
        "--write DIR to edit. e.g. python -m rl_zoo3.train --algo ppo --env halfcar_gym/HalfCarBench-v0 "
        '--gym-packages halfcar_gym -conf "$(halfcar-gym hyperparams --algo ppo)" '
        "--env-kwargs observe:\"'state'\"",
    )
    h.add_argument(
        "--algo", choices=TRAIN_ALGOS, default=None, help="one algorithm's file (default: the folder)"
    )
    h.add_argument(
        "--write", default=None, metavar="DIR", help="copy the file(s) into DIR and print their paths"
    )


def main(argv: Sequence[str] | None = None) -> int:
    from . import __version__

    ap = argparse.ArgumentParser(
        prog="halfcar-gym", description=DESCRIPTION, epilog=EPILOG, formatter_class=_TopHelpFormatter
    )
    ap.add_argument("--version", action="version", version=f"halfcar-gym {__version__}")
    sub = ap.add_subparsers(dest="cmd", required=True, metavar="COMMAND")
    _add_paper_parser(sub)
    _add_evaluate_parser(sub)
    _add_benchmark_parser(sub)
    _add_train_parser(sub)
    _add_sweep_parser(sub)
    _add_fdi_parser(sub)
    _add_dataset_parser(sub)
    _add_hyperparams_parser(sub)
    args = ap.parse_args(argv)
    if getattr(args, "seeds", None) is not None and args.seeds < 1:
        ap.error(f"--seeds {args.seeds}: expected >= 1")
    if getattr(args, "duration", None) is not None and not args.duration > 0:
        ap.error(f"--duration {args.duration}: expected > 0")
    if args.cmd == "train" and args.timesteps is not None and args.timesteps < 1:
        ap.error(f"--timesteps {args.timesteps}: expected >= 1")
    if args.cmd == "sweep" and args.timesteps is not None and args.timesteps < 1:
        ap.error(f"--timesteps {args.timesteps}: expected >= 1")
    commands = {
        "sweep": lambda: sweep_cmd(args),
        "paper": lambda: paper(args),
        "evaluate": lambda: evaluate_cmd(args),
        "benchmark": lambda: benchmark_cmd(args),
        "train": lambda: train_cmd(args, argv),
        "hyperparams": lambda: hyperparams_cmd(args),
        "fdi": lambda: fdi_cmd(args),
        "dataset": lambda: dataset_cmd(args),
    }
    try:
        return commands[args.cmd]()
    except ValueError as err:
        print(f"halfcar-gym: error: {err}", file=sys.stderr)
        return 2
    except ImportError as err:
        sbx = (getattr(err, "name", None) or "").partition(".")[0] in _SBX_MODULES
        hint = "pip install 'halfcar-gym[sbx]'" if sbx else "pip install 'halfcar-gym[rl,bench]'"
        message = err if hint in str(err) else f"{err} (install the extras: {hint})"
        print(f"halfcar-gym: error: {message}", file=sys.stderr)
        return 2
    except OSError as err:  # a file or folder that cannot be read or written, a refused connection
        where = f": {err.filename!r}" if getattr(err, "filename", None) else ""
        print(f"halfcar-gym: error: {err.strerror or err}{where}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("halfcar-gym: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    raise SystemExit(main())
