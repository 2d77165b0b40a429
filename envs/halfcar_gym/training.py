"""Training stable-baselines3 agents on the native vector env, RL Zoo style.

    halfcar-gym train --algo sac --action-mode force --faults curriculum --timesteps 300000 --seed 0

* Hyper-parameters come from ``<algo>.yml``, shipped as package data (``halfcar-gym hyperparams
  --algo sac`` prints its path, :func:`hyperparams_path` returns it) in RL Zoo's format (one section
  per env id; ``n_timesteps``, ``policy``, ``n_envs``, ``normalize``, ``policy_kwargs`` as a Python
  string, ``lin_<x>`` schedules, every other key goes to the algorithm), so the same file works
  with ``python -m rl_zoo3.train --algo sac --env halfcar_gym/HalfCarBench-v0 --gym-packages halfcar_gym
  -conf "$(halfcar-gym hyperparams --algo sac)"``.
* The env is ``to_sb3(make_vec(env_id, n_envs, vectorization_mode="vector_entry_point", ...))`` under
  ``VecMonitor`` and ``VecNormalize``; the statistics are saved with the model.
* Seeds: training car i of seed S starts from seed ``TRAIN_SEED_BASE * (S + 1) + i`` and the
  evaluation callback's car i drives seed ``EVAL_SEED_BASE + i`` at every evaluation; the
  benchmark's scenario suites use small seeds (0..99), so no training or model-selection episode
  shares a road with the benchmark.
* Fault curriculum (``faults="curriculum"``): a :class:`~halfcar_gym.FaultSampler` whose severity a
  :class:`~halfcar_gym.curriculum.FaultCurriculumCallback` raises linearly from 0 to 1 over the
  first third of training; ``exclude_kinds`` removes kinds (held-out fault kinds).
* Backends: ``"sb3"`` (stable-baselines3 and sb3-contrib, torch) or ``"sbx"`` (SBX, ``sbx-rl``: the
  same algorithms in JAX with SB3's API, the ``sbx`` extra; :data:`SBX_ALGOS`). SBX drives the same
  env, wrappers and callbacks; the YAML's ``policy_kwargs`` are translated by
  :func:`sbx_policy_kwargs`.
* Written to ``out``: ``model.zip``, ``vecnormalize.pkl``, ``meta.json`` (command, algo, backend, the
  YAML (``conf``), env id, env kwargs, hyper-parameters, seed, steps, wall time, share of wall time
  spent in the env),
  ``evaluations.npz`` (learning curve on the held-out evaluation cars), TensorBoard logs in ``tb/``
  and checkpoints in ``checkpoints/``.
"""

from __future__ import annotations

import ast
import json
import math
import platform
import sys
import time
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from . import _registration
from ._core import FAULT_KIND_NAMES, DomainRandomisation, FaultSampler

__all__ = [
    "ALGOS",
    "BACKENDS",
    "EVAL_SEED_BASE",
    "SBX_ALGOS",
    "TRAIN_SEED_BASE",
    "TrainResult",
    "algorithm_class",
    "cpu_model",
    "env_kwargs_from_json",
    "env_kwargs_to_json",
    "hyperparams_path",
    "load_hyperparams",
    "sbx_policy_kwargs",
    "train",
    "writable_folder",
]

ALGOS = ("ppo", "ppo_lstm", "sac", "td3", "tqc", "ars")
#: Algorithms of sb3-contrib (RL Zoo's names): ``ppo_lstm`` is ``RecurrentPPO``; ``ars`` is
#: sb3-contrib's ARS with its candidates on their own cars (:class:`halfcar_gym.ars.VectorARS`).
CONTRIB_ALGOS = {"ppo_lstm": "RecurrentPPO", "tqc": "TQC"}
#: Learners: stable-baselines3 (torch) or SBX (``sbx-rl``, JAX, the ``sbx`` extra).
BACKENDS = ("sb3", "sbx")
#: The algorithms SBX has among :data:`ALGOS` (no RecurrentPPO).
SBX_ALGOS = ("ppo", "sac", "td3", "tqc")
_SBX_INSTALL_HINT = "the sbx backend needs sbx-rl (JAX): pip install 'halfcar-gym[sbx]'"
#: SB3 ``policy_kwargs`` that SBX's policy of each algorithm takes with the same meaning (SBX's
#: ``ortho_init`` initialises only the action layer orthogonally; ``activation_fn`` is translated).
SBX_POLICY_KEYS = {
    "ppo": ("net_arch", "activation_fn", "log_std_init", "ortho_init"),
    "sac": ("net_arch", "activation_fn", "n_critics"),
    "td3": ("net_arch", "activation_fn", "n_critics"),
    "tqc": ("net_arch", "activation_fn", "n_critics", "n_quantiles"),
}
#: SB3's gSDE settings of SAC and TQC, read only with ``use_sde``. SBX's actors output their log std
#: and have no gSDE noise matrix: left out without ``use_sde`` (SB3 ignores them there too), refused with it.
_SB3_GSDE_KEYS = ("log_std_init", "use_expln", "clip_mean", "full_std")
#: torch activations (``nn.<name>``) and the flax.linen functions of the same formula and defaults.
SBX_ACTIVATIONS = {"Tanh": "tanh", "ReLU": "relu", "ELU": "elu", "LeakyReLU": "leaky_relu", "SiLU": "silu"}
#: Env settings an algorithm trains with in force mode unless ``env_kwargs`` says otherwise: the
#: off-policy algorithms at ±750 N per unit action (their uniform warm-up and entropy target are
#: set in action units; docs/api.md, ``action_scale``).
FORCE_ENV_KWARGS: dict[str, dict[str, Any]] = {algo: {"action_scale": 0.25} for algo in ("sac", "td3", "tqc")}
#: Training car i of seed S starts on seed ``TRAIN_SEED_BASE * (S + 1) + i``.
TRAIN_SEED_BASE = 1_000_000
#: Evaluation-callback car i starts on seed ``EVAL_SEED_BASE + i``.
EVAL_SEED_BASE = 500_000
#: Fault kinds a curriculum draws by default: every kind the sampler knows.
CURRICULUM_KINDS = tuple(k for k in FAULT_KIND_NAMES if k != "none")

#: Keys of an RL Zoo section that are not algorithm arguments.
_ZOO_KEYS = (
    "n_timesteps",
    "policy",
    "n_envs",
    "normalize",
    "env_wrapper",
    "callback",
    "frame_stack",
    "noise_type",
    "noise_std",
)


def algorithm_class(algo: str, backend: str = "sb3") -> Any:
    """The class of ``algo`` (RL Zoo's names, :data:`ALGOS`) in ``backend`` (:data:`BACKENDS`):
    stable-baselines3's or sb3-contrib's, or SBX's (:data:`SBX_ALGOS`)."""
    if algo not in ALGOS:
        raise ValueError(f"algo = {algo!r}: expected one of {list(ALGOS)}")
    if backend not in BACKENDS:
        raise ValueError(f"backend = {backend!r}: expected one of {list(BACKENDS)}")
    if backend == "sbx":
        if algo not in SBX_ALGOS:
            raise ValueError(
                f"backend = 'sbx': SBX has no algo {algo!r}; with backend 'sbx', algo is one of "
                f"{list(SBX_ALGOS)}"
            )
        try:
            with warnings.catch_warnings():
                # tfp-nightly (SBX's distributions) reads an attribute deprecated in jax 0.10.
                warnings.filterwarnings("ignore", "jax.core.pytype_aval_mappings", DeprecationWarning)
                import sbx
        except ModuleNotFoundError as e:
            raise ModuleNotFoundError(f"{_SBX_INSTALL_HINT} ({e})", name=e.name) from None
        return getattr(sbx, algo.upper())
    if algo == "ars":
        from .ars import VectorARS

        return VectorARS
    if algo in CONTRIB_ALGOS:
        import sb3_contrib

        return getattr(sb3_contrib, CONTRIB_ALGOS[algo])
    from stable_baselines3 import PPO, SAC, TD3

    return {"ppo": PPO, "sac": SAC, "td3": TD3}[algo]


#: Road settings a run trains on: the benchmark env's (class B at 60 km/h) or the rough tier's.
ROAD_SETTINGS = ("nominal", "rough")


def env_id_for(action_mode: str, roads: str = "nominal") -> str:
    """The registered benchmark env of an action mode and road setting
    (``halfcar_gym/HalfCarBench-v0``, ``...GainBench-v0`` or, rough, ``...RoughBench-v0``)."""
    if action_mode not in ("force", "gain"):
        raise ValueError(f"action_mode = {action_mode!r}: expected 'force' or 'gain'")
    if roads not in ROAD_SETTINGS:
        raise ValueError(f"roads = {roads!r}: expected one of {list(ROAD_SETTINGS)}")
    if roads == "rough":
        if action_mode != "force":
            raise ValueError("roads = 'rough': only in action_mode 'force'")
        return _registration.ROUGH_ENV_ID
    return _registration.BENCHMARK_ENV_ID if action_mode == "force" else _registration.BENCHMARK_GAIN_ENV_ID


def hyperparams_path(algo: str | None = None) -> Path:
    """The shipped hyper-parameter folder (package data), or ``<algo>.yml`` in it."""
    if algo is not None and algo not in ALGOS:
        raise ValueError(f"algo = {algo!r}: expected one of {list(ALGOS)}")
    folder = resources.files(__package__) / "hyperparams"
    # An installed package (wheel, editable or checkout) is a folder on disk: no temporary copy.
    path = Path(str(folder if algo is None else folder / f"{algo}.yml"))
    if not path.exists():  # pragma: no cover - a broken install
        raise ValueError(f"hyper-parameters {str(path)!r} are missing from the installed package")
    return path


def load_hyperparams(algo: str, env_id: str, conf: str | Path | None = None) -> dict[str, Any]:
    """The RL Zoo section ``env_id`` of ``conf`` (default the shipped ``<algo>.yml``)."""
    import yaml

    if algo not in ALGOS:
        raise ValueError(f"algo = {algo!r}: expected one of {list(ALGOS)}")
    path = Path(conf) if conf is not None else hyperparams_path(algo)
    if not path.is_file():
        raise ValueError(f"conf = {str(path)!r}: no such hyper-parameter file")
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as e:
        raise ValueError(f"conf = {str(path)!r}: cannot read it ({e})") from None
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        problem = getattr(e, "problem", None) or str(e).splitlines()[0]
        raise ValueError(f"conf = {str(path)!r}: not valid YAML{where}: {problem}") from None
    data = {} if data is None else data
    if not isinstance(data, dict):
        raise ValueError(
            f"conf = {str(path)!r}: expected RL Zoo's format, a mapping of env ids to sections, "
            f"got a {type(data).__name__}"
        )
    if env_id not in data:
        raise ValueError(f"conf {str(path)!r} has no section {env_id!r}: it has {sorted(map(str, data))}")
    section = data[env_id]
    if not isinstance(section, dict):
        raise ValueError(f"conf {str(path)!r}: section {env_id!r} is not a mapping of hyper-parameters")
    return dict(section)


def check_algo_kwargs(algo: str, cls: Any, kwargs: Mapping[str, Any], conf: str | Path | None) -> None:
    """ValueError naming the keys of ``kwargs`` that ``cls`` (the algorithm) does not take."""
    import inspect

    allowed = set(inspect.signature(cls.__init__).parameters) - {"self", "policy", "env"}
    bad = sorted(set(kwargs) - allowed)
    if bad:
        where = "the shipped hyper-parameters" if conf is None else f"conf {str(conf)!r}"
        raise ValueError(
            f"{where}: {', '.join(bad)} {'is not an argument' if len(bad) == 1 else 'are not arguments'} "
            f"of {cls.__name__} (--algo {algo}); it takes {sorted(allowed)} and RL Zoo's keys "
            f"{list(_ZOO_KEYS)} (is the file for another algorithm?)"
        )


def _schedule(value: Any) -> Any:
    if isinstance(value, str) and value.startswith("lin_"):
        start = float(value[4:])
        return lambda progress: progress * start
    return value


def _algo_kwargs(hp: Mapping[str, Any]) -> dict[str, Any]:
    from torch import nn  # policy_kwargs strings may name nn.* (RL Zoo's syntax)

    kw = {k: v for k, v in hp.items() if k not in _ZOO_KEYS}
    if isinstance(kw.get("policy_kwargs"), str):
        # A trusted config file's Python expression, evaluated as RL Zoo does.
        kw["policy_kwargs"] = eval(kw["policy_kwargs"], {"nn": nn, "dict": dict})
    for key in ("learning_rate", "clip_range"):
        if key in kw:
            kw[key] = _schedule(kw[key])
    if isinstance(kw.get("train_freq"), list):
        kw["train_freq"] = tuple(kw["train_freq"])
    noise = hp.get("noise_type")
    if noise is not None:  # RL Zoo's action-noise keys (TD3, SAC), for the env's 2 actions
        from stable_baselines3.common.noise import NormalActionNoise, OrnsteinUhlenbeckActionNoise

        if noise not in ("normal", "ornstein-uhlenbeck"):
            raise ValueError(f"noise_type = {noise!r}: expected 'normal' or 'ornstein-uhlenbeck'")
        sigma = float(hp.get("noise_std", 0.1)) * np.ones(2)
        cls = NormalActionNoise if noise == "normal" else OrnsteinUhlenbeckActionNoise
        kw["action_noise"] = cls(mean=np.zeros(2), sigma=sigma)
    return kw


def sbx_policy_kwargs(algo: str, policy_kwargs: Mapping[str, Any], use_sde: bool = False) -> dict[str, Any]:
    """SB3 ``policy_kwargs`` of ``algo`` (torch activations, RL Zoo's ``nn.Tanh``) as SBX's policy
    takes them: the keys of :data:`SBX_POLICY_KEYS` kept, ``activation_fn`` mapped to flax.linen
    (:data:`SBX_ACTIVATIONS`), SAC's and TQC's gSDE keys left out without ``use_sde`` (unused by SB3
    there too). Any other key, or a gSDE key with ``use_sde``, raises ValueError naming it."""
    from torch import nn

    out: dict[str, Any] = {}
    for key, value in policy_kwargs.items():
        if algo in ("sac", "tqc") and key in _SB3_GSDE_KEYS:
            if use_sde:
                raise ValueError(
                    f"policy_kwargs {key} = {value!r}: a gSDE setting of SB3's {algo} (use_sde = True); "
                    "SBX's actor outputs its log std and has no gSDE noise matrix, so it has no SBX "
                    "equivalent: drop it from policy_kwargs (e.g. --params "
                    "policy_kwargs:'dict(net_arch=[64, 64])') or set use_sde:false"
                )
            continue
        if key not in SBX_POLICY_KEYS[algo]:
            raise ValueError(
                f"policy_kwargs {key} = {value!r}: no SBX equivalent for {algo} (backend 'sbx'); SBX's "
                f"policy takes {list(SBX_POLICY_KEYS[algo])} of SB3's"
            )
        if key == "activation_fn":
            name = next((n for n in SBX_ACTIVATIONS if value is getattr(nn, n)), None)
            if name is None:
                raise ValueError(
                    f"policy_kwargs activation_fn = {value!r}: no flax equivalent known (backend 'sbx'); "
                    f"expected one of {['nn.' + n for n in SBX_ACTIVATIONS]}"
                )
            import flax.linen

            value = getattr(flax.linen, SBX_ACTIVATIONS[name])
        out[key] = value
    return out


def _normalize_kwargs(value: Any) -> dict[str, Any] | None:
    if value in (None, False):
        return None
    if value is True:
        return {}
    if isinstance(value, str):
        value = ast.literal_eval(value)
    return dict(value)


# ---- env kwargs that survive JSON (for meta.json and shipped agents) ------------------------------
def env_kwargs_to_json(kwargs: Mapping[str, Any]) -> dict[str, Any]:
    """``kwargs`` with a FaultSampler written as ``{"fault_sampler": {...}}`` and a
    DomainRandomisation as ``{"domain_randomisation": {...}}``; other objects refused."""
    out: dict[str, Any] = {}
    for k, v in kwargs.items():
        if isinstance(v, FaultSampler):
            out[k] = {"fault_sampler": v.to_dict()}
        elif isinstance(v, DomainRandomisation):
            out[k] = {"domain_randomisation": env_kwargs_to_json(v.to_dict())}
        elif v is None or isinstance(v, (bool, int, float, str, list, tuple, dict)):
            out[k] = list(v) if isinstance(v, tuple) else v
        else:
            raise ValueError(
                f"env kwarg {k} = {v!r}: only numbers, strings, dicts, FaultSampler and "
                "DomainRandomisation are saved"
            )
    return out


def env_kwargs_from_json(data: Mapping[str, Any]) -> dict[str, Any]:
    """The inverse of :func:`env_kwargs_to_json`."""
    out: dict[str, Any] = {}
    for k, v in data.items():
        if isinstance(v, Mapping) and set(v) == {"fault_sampler"}:
            d = dict(v["fault_sampler"])
            out[k] = FaultSampler(d.pop("severity"), d.pop("kinds"), **{a: _tuple(b) for a, b in d.items()})
        elif isinstance(v, Mapping) and set(v) == {"domain_randomisation"}:
            d = dict(v["domain_randomisation"])
            out[k] = DomainRandomisation(d.pop("road_classes"), _tuple(d.pop("speed_mps")),
                                         **{a: _tuple(b) for a, b in d.items()})  # fmt: skip
        elif k == "k_max" and v is not None:
            out[k] = tuple(v)
        else:
            out[k] = v
    return out


def _tuple(v: Any) -> Any:
    return tuple(v) if isinstance(v, list) else v


def curriculum_sampler(exclude_kinds: Sequence[str] = (), severity: float = 0.0) -> FaultSampler:
    """The curriculum's fault sampler at ``severity`` (0: its start, which the callback raises;
    1: its end, every kind at full size)."""
    bad = sorted(set(exclude_kinds) - set(CURRICULUM_KINDS))
    if bad:
        raise ValueError(f"exclude_kinds = {bad}: expected some of {list(CURRICULUM_KINDS)}")
    kinds = [k for k in CURRICULUM_KINDS if k not in exclude_kinds]
    if not kinds:
        raise ValueError("exclude_kinds removes every fault kind")
    return FaultSampler(severity, kinds)


@dataclass
class TrainResult:
    """What :func:`train` wrote and measured."""

    out: Path
    meta: dict[str, Any] = field(default_factory=dict)


def _timed_env_class():
    from stable_baselines3.common.vec_env import VecEnvWrapper

    class TimedVecEnv(VecEnvWrapper):
        """Counts the wall time spent inside the wrapped env's reset and step."""

        def __init__(self, venv):
            super().__init__(venv)
            self.env_seconds = 0.0

        def reset(self):
            t = time.perf_counter()
            obs = self.venv.reset()
            self.env_seconds += time.perf_counter() - t
            return obs

        def step_wait(self):
            t = time.perf_counter()
            out = self.venv.step_wait()
            self.env_seconds += time.perf_counter() - t
            return out

    return TimedVecEnv


def _fixed_seed_env_class():
    from stable_baselines3.common.vec_env import VecEnvWrapper

    class FixedSeedVecEnv(VecEnvWrapper):
        """Reseeds car i with ``seed + i`` at every reset, so each evaluation drives the same roads
        (and draws the same faults): learning curves compare like with like."""

        def __init__(self, venv, seed: int):
            super().__init__(venv)
            self.base_seed = seed

        def reset(self):
            self.venv.seed(self.base_seed)
            return self.venv.reset()

        def step_wait(self):
            return self.venv.step_wait()

    return FixedSeedVecEnv


#: The evaluation callback's best model (the name SB3's EvalCallback and RL Zoo give it) and the
#: observation statistics it goes with, saved beside ``model.zip`` whenever an evaluation beats
#: every earlier one.
BEST_MODEL = "best_model.zip"
BEST_VECNORMALIZE = "best_vecnormalize.pkl"


def _save_best_class():
    from stable_baselines3.common.callbacks import BaseCallback

    class SaveBestStatistics(BaseCallback):
        """On a new best evaluation: the training VecNormalize's statistics beside the best model
        (what RL Zoo's SaveVecNormalizeCallback does), and the step and score of that best."""

        def __init__(self, folder: Path):
            super().__init__()
            self.folder = folder
            self.best: dict[str, float] = {}

        def _on_step(self) -> bool:
            norm = self.model.get_vec_normalize_env()
            if norm is not None:
                norm.save(str(self.folder / BEST_VECNORMALIZE))
            parent = self.parent
            self.best = {
                "timesteps": int(self.num_timesteps),
                "eval_mean_reward": float(getattr(parent, "best_mean_reward", math.nan)),
            }
            return True

    return SaveBestStatistics


def _evaluation_clock_class():
    from stable_baselines3.common.callbacks import BaseCallback

    class EvaluationClock(BaseCallback):
        """After each evaluation: the wall time since learning started (s), for learning curves
        against wall time (meta.json ``evaluation_wall_s``, beside ``evaluations.npz``)."""

        def __init__(self) -> None:
            super().__init__()
            self.seconds: list[float] = []

        def _on_training_start(self) -> None:
            self.start = time.perf_counter()

        def _on_step(self) -> bool:
            self.seconds.append(round(time.perf_counter() - self.start, 2))
            return True

    return EvaluationClock


def make_sb3_env(env_id: str, n_envs: int, env_kwargs: Mapping[str, Any], seed: int):
    """``to_sb3(make_vec(...))`` seeded so that car i starts on ``seed + i``."""
    import gymnasium as gym

    from .sb3 import to_sb3

    venv = to_sb3(
        gym.make_vec(env_id, num_envs=n_envs, vectorization_mode="vector_entry_point", **env_kwargs)
    )
    venv.seed(seed)
    return venv


def train(
    algo: str = "ppo",
    action_mode: str = "force",
    *,
    faults: str = "none",
    exclude_kinds: Sequence[str] = (),
    roads: str = "nominal",
    observe: str = "state",
    observe_fault: bool | None = None,
    observe_force: bool | None = None,
    timesteps: int | None = None,
    seed: int = 0,
    out: str | Path | None = None,
    conf: str | Path | None = None,
    env_kwargs: Mapping[str, Any] | None = None,
    hyperparams: Mapping[str, Any] | None = None,
    eval_cars: int = 8,
    eval_freq: int | None = None,
    checkpoints: int = 4,
    progress: bool = True,
    verbose: int = 0,
    command: str | None = None,
    threads: int | None = None,
    backend: str = "sb3",
) -> TrainResult:
    """Train ``algo`` on the benchmark env of ``action_mode`` and save it under ``out``.

    Args:
        faults: ``"none"`` (healthy) or ``"curriculum"`` (random faults, severity 0 → 1).
        exclude_kinds: fault kinds the curriculum never draws (held out).
        roads: ``"nominal"`` (the benchmark env's class B at 60 km/h) or ``"rough"`` (the rough
            tier's roads, ``halfcar_gym/HalfCarRoughBench-v0``: class and speed per episode).
        observe: the env's ``observe`` (``"state"`` privileged, ``"sensors"``).
        observe_fault: add the actuator effectiveness to the observation (default: with faults).
        observe_force: add the delivered actuator forces to the observation (default: with faults;
            what a load cell measures: it shows a stuck or biased actuator).
        timesteps: total env steps (default the YAML's ``n_timesteps``).
        env_kwargs, hyperparams: overrides of the env's and the YAML's settings.
        eval_cars, eval_freq: the evaluation callback's held-out cars, and its period in env steps
            (default ``timesteps / 10``).
        threads: the learner's threads (default :func:`learner_threads`: 1, or ``OMP_NUM_THREADS``):
            torch's; with ``backend="sbx"`` also XLA's CPU thread pool, through ``PJRT_NPROC``, which
            XLA reads once, when JAX's CPU backend starts (the process's first JAX computation: a
            later run in the same process keeps the first's count); compiling an update (once per
            shape) uses other threads. ``XLA_FLAGS``' ``--xla_cpu_multi_thread_eigen=false
            intra_op_parallelism_threads=N`` does not limit jaxlib 0.10's CPU runtime (measured: as
            many busy threads as without it).
        backend: ``"sb3"`` (stable-baselines3, torch) or ``"sbx"`` (SBX, JAX: :data:`SBX_ALGOS`, the
            ``sbx`` extra; ``policy_kwargs`` translated by :func:`sbx_policy_kwargs`).
    """
    from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback, EvalCallback
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from .curriculum import FaultCurriculumCallback, LinearSchedule

    if faults not in ("none", "curriculum"):
        raise ValueError(f"faults = {faults!r}: expected 'none' or 'curriculum'")
    if seed < 0:
        raise ValueError(f"seed = {seed}: expected an integer >= 0")
    torch_threads, threads_reason = learner_threads(threads)
    if backend == "sbx":
        import os

        os.environ["PJRT_NPROC"] = str(torch_threads)  # before JAX starts (sbx imports it)
    env_id = env_id_for(action_mode, roads)
    hp = {**load_hyperparams(algo, env_id, conf), **(hyperparams or {})}
    total = int(timesteps if timesteps is not None else hp.get("n_timesteps", 100_000))
    if total < 1:
        raise ValueError(f"timesteps = {total}: expected >= 1")
    n_envs = int(hp.get("n_envs", 8))
    if n_envs < 1:
        raise ValueError(f"n_envs = {n_envs}: expected >= 1 (hyper-parameters)")
    cls = algorithm_class(algo, backend)
    algo_kw = _algo_kwargs(hp)
    check_algo_kwargs(algo, cls, algo_kw, conf)
    if backend == "sbx" and algo_kw.get("policy_kwargs"):
        algo_kw["policy_kwargs"] = sbx_policy_kwargs(
            algo, algo_kw["policy_kwargs"], bool(algo_kw.get("use_sde"))
        )
    kw: dict[str, Any] = {"observe": observe}
    with_faults = faults == "curriculum"
    kw["observe_fault"] = with_faults if observe_fault is None else bool(observe_fault)
    kw["observe_force"] = with_faults if observe_force is None else bool(observe_force)
    if with_faults:
        kw["faults"] = curriculum_sampler(exclude_kinds)
    if action_mode == "force" and not (env_kwargs or {}).get("residual_on"):
        # A residual's unit is residual_scale (default 0.25, the same ±750 N); action_scale stays 1.
        kw.update(FORCE_ENV_KWARGS.get(algo, {}))
    kw.update(env_kwargs or {})
    out = Path(out) if out is not None else Path("runs") / f"{algo}-{action_mode}-{faults}-s{seed}"
    writable_folder(out, f"out = {str(out)!r}")
    import gymnasium as gym

    spec_kw = dict(gym.spec(env_id).kwargs)  # the registered env's settings, beneath ours
    episode_steps = int(kw.get("max_episode_steps", spec_kw.get("max_episode_steps", 1)))
    planned = planned_timesteps(algo, total, n_envs, algo_kw, episode_steps)

    timed_class = _timed_env_class()
    timed = timed_class(make_sb3_env(env_id, n_envs, kw, TRAIN_SEED_BASE * (seed + 1)))
    norm = _normalize_kwargs(hp.get("normalize"))
    gamma = float(algo_kw.get("gamma", 0.99))
    venv = VecMonitor(timed)
    if norm is not None:
        venv = VecNormalize(venv, gamma=gamma, **norm)
    # The env at the curriculum's end (full severity): what the evaluation callback drives and
    # what meta.json records as the agent's env (the engine copies the sampler it is given).
    end_kw = dict(kw)
    if with_faults:
        end_kw["faults"] = curriculum_sampler(exclude_kinds, severity=1.0)
    # Wrapped like the training env, so that EvalCallback can sync the VecNormalize statistics.
    # Reseeded at every evaluation: the learning curve is measured on the same held-out cars.
    fixed = _fixed_seed_env_class()(make_sb3_env(env_id, eval_cars, end_kw, EVAL_SEED_BASE), EVAL_SEED_BASE)
    eval_env = VecMonitor(timed_class(fixed))
    if norm is not None:
        eval_env = VecNormalize(eval_env, training=False, gamma=gamma, **{**norm, "norm_reward": False})

    tb = out / "tb"
    try:
        import tensorboard  # noqa: F401
    except ImportError:
        tb = None
    import torch

    # Before the model is built: its initialisation (the orthogonal layers' QR) depends on the
    # thread count, so a run would otherwise differ from the same run repeated in one process.
    torch.set_num_threads(torch_threads)
    model = cls(
        hp.get("policy", "MlpPolicy"),
        venv,
        seed=seed,
        verbose=verbose,
        tensorboard_log=None if tb is None else str(tb),
        **algo_kw,
    )
    freq = max(1, (eval_freq or max(total // 10, 1)) // n_envs)
    save_best = _save_best_class()(out)
    clock = _evaluation_clock_class()()
    callbacks = [
        EvalCallback(
            eval_env,
            n_eval_episodes=eval_cars,
            eval_freq=freq,
            log_path=str(out),
            # RL Zoo's best_model.zip: the checkpoint of the best evaluation, for model selection
            # on the evaluation cars (never the benchmark's seeds); model.zip stays the last.
            best_model_save_path=str(out),
            callback_on_new_best=save_best,
            callback_after_eval=clock,
            deterministic=True,
            verbose=0,
        ),
        CheckpointCallback(
            save_freq=max(1, total // max(checkpoints, 1) // n_envs),
            save_path=str(out / "checkpoints"),
            name_prefix="model",
            save_vecnormalize=norm is not None,
        ),  # fmt: skip
    ]
    if with_faults:
        callbacks.append(FaultCurriculumCallback(LinearSchedule(0.0, 1.0, steps=max(total // 3, 1))))
    if progress:
        callbacks.append(_progress_callback(planned, callbacks[0]))
    start = time.perf_counter()
    model.learn(total_timesteps=total, callback=CallbackList(callbacks), progress_bar=False,
                tb_log_name=f"{algo}-{action_mode}-{faults}-s{seed}")  # fmt: skip
    wall = time.perf_counter() - start
    model.save(out / "model")
    if norm is not None:
        venv.save(str(out / "vecnormalize.pkl"))
    # What the agent's env is, to rebuild it: the registered env's kwargs plus ours.
    if action_mode == "gain":
        # The gain range as resolved for this run (its default is derived from the control
        # period), so that the agent's env stays the same if a default changes: read off the
        # training env's own core (the end env differs from it in its faults only).
        core = timed.venv.venv.unwrapped._engine.core
        end_kw.setdefault("k_max", tuple(core.k_max))
        if core.gain_schedule == "gains_damper":
            end_kw.setdefault("damper_cancel_max", core.damper_cancel_max)
    meta = {
        "algo": algo,
        "backend": backend,
        "env_id": env_id,
        "conf": str(conf if conf is not None else hyperparams_path(algo)),
        "env_kwargs": env_kwargs_to_json({**spec_kw, **end_kw}),
        "action_mode": action_mode,
        "faults": faults,
        "roads": roads,
        "exclude_kinds": list(exclude_kinds),
        # The settings this run used: n_timesteps is what was asked for (--timesteps or the YAML's).
        "hyperparams": {**hp, "n_timesteps": total},
        "normalize": norm,
        "seed": seed,
        "timesteps_requested": total,
        # Whole rollouts (PPO: n_steps x n_envs) or whole train_freq x n_envs steps: >= requested.
        "timesteps": int(model.num_timesteps),
        "tensorboard_log": None if tb is None else str(tb),
        # The evaluation callback's best (BEST_MODEL): load it with agents.load(out / BEST_MODEL).
        "best_model": save_best.best or None,
        "wall_time_s": round(wall, 1),
        # The learning loop's wall time at each evaluation (the rows of evaluations.npz).
        "evaluation_wall_s": clock.seconds,
        "env_time_s": round(timed.env_seconds, 1),
        "env_time_share": round(timed.env_seconds / wall, 4) if wall > 0 else math.nan,
        "command": command or " ".join(sys.argv),
        "machine": f"{platform.machine()}, {_cores()} cores",
        "torch_threads": torch_threads,
        "torch_threads_from": threads_reason,
        **({"xla_threads": torch_threads} if backend == "sbx" else {}),
        "versions": _versions(backend),
    }
    (out / "meta.json").write_text(json.dumps(meta, indent=2, default=str) + "\n")
    venv.close()
    eval_env.close()
    return TrainResult(out=out, meta=meta)


def writable_folder(path: str | Path, label: str) -> Path:
    """``path`` as a folder that exists (made here) and can be written, else a ValueError that
    starts with ``label`` (how the caller names the argument and its value)."""
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise ValueError(f"{label}: is a file, expected a folder (new or existing)")
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / ".halfcar-gym-write-test"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as e:
        raise ValueError(f"{label}: cannot write there ({e.strerror or e})") from None
    return out


def planned_timesteps(
    algo: str, total: int, n_envs: int, algo_kw: Mapping[str, Any], episode_steps: int = 1
) -> int:
    """The env steps ``model.learn(total)`` will take: SB3 stops only after a whole rollout (PPO:
    ``n_steps x n_envs``), a whole collection (``train_freq x n_envs`` steps) or a whole ARS
    iteration (``n_eval_episodes`` episodes of ``episode_steps`` on every car), so often more."""
    if algo == "ppo":
        chunk = int(algo_kw.get("n_steps", 2048)) * n_envs
    elif algo == "ars":
        chunk = int(algo_kw.get("n_eval_episodes", 1)) * episode_steps * n_envs
    else:
        freq = algo_kw.get("train_freq", 1)
        steps = freq[0] if isinstance(freq, tuple) and freq[1:] in ((), ("step",)) else freq
        chunk = (int(steps) if isinstance(steps, int) else 1) * n_envs
    return -(-total // chunk) * chunk


def _progress_callback(total: int, evaluation: Any) -> Any:
    """A tqdm bar over ``total`` env steps showing the training episodes' cost per step (mean
    −reward, passive ≈ 1 on the benchmark env) and the last evaluation's."""
    from stable_baselines3.common.callbacks import BaseCallback
    from tqdm.auto import tqdm

    class Progress(BaseCallback):
        def _on_training_start(self) -> None:
            self.bar = tqdm(total=total, unit="step", desc="training", dynamic_ncols=True)
            self.last = 0

        def _on_step(self) -> bool:
            n = int(self.model.num_timesteps)
            self.bar.update(n - self.last)
            self.last = n
            if self.n_calls % 16 == 0:
                stats = {}
                eps = [e for e in self.model.ep_info_buffer or () if e.get("l")]
                if eps:
                    stats["cost/step"] = f"{np.mean([-e['r'] / e['l'] for e in eps]):.3f}"
                mean = getattr(evaluation, "last_mean_reward", -np.inf)
                if np.isfinite(mean) and getattr(evaluation, "evaluations_length", None):
                    length = float(np.mean(evaluation.evaluations_length[-1]))
                    stats["eval cost/step"] = f"{-mean / max(length, 1.0):.3f}"
                if stats:
                    self.bar.set_postfix(stats, refresh=False)
            return True

        def _on_training_end(self) -> None:
            self.bar.close()

    return Progress()


def learner_threads(requested: int | None = None) -> tuple[int, str]:
    """The learner's thread count for a training run (torch's; with SBX also XLA's, see :func:`train`)
    and where it came from: ``requested`` if given, else ``OMP_NUM_THREADS`` if set, else 1.

    One thread by default, measured (docs/performance.md, "Training threads"): on a 2-core
    machine two threads were up to 1.3 × faster than one when the machine was quiet and 5 ×
    slower beside one busy core (their OpenMP workers wait on each other), while one thread
    beside a busy core ran as fast as quiet. Raises ValueError unless ``requested`` is an
    integer >= 1."""
    import os

    if requested is not None:
        if isinstance(requested, bool) or not isinstance(requested, (int, np.integer)) or requested < 1:
            raise ValueError(f"threads = {requested!r}: expected an integer >= 1 (torch's threads)")
        return int(requested), "as asked"
    env = os.environ.get("OMP_NUM_THREADS", "").strip()
    if env.isdigit() and int(env) >= 1:
        return int(env), "from OMP_NUM_THREADS"
    return 1, "the default, one per run"


def cpu_model() -> str:
    """The CPU's model name (``/proc/cpuinfo``), else the platform's machine: what timings name."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.machine()


def _cores() -> int:
    import os

    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


def _versions(backend: str = "sb3") -> dict[str, str]:
    import importlib.metadata as md

    out = {}
    sbx = ("sbx-rl", "jax", "jaxlib", "flax", "optax") if backend == "sbx" else ()
    for pkg in ("halfcar-gym", "stable-baselines3", "sb3-contrib", "torch", *sbx, "gymnasium", "numpy"):
        try:
            out[pkg] = md.version(pkg)
        except md.PackageNotFoundError:
            pass
    return out


def learning_curve(run_dir: str | Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(timesteps, mean return, std)`` of the evaluation callback's ``evaluations.npz``."""
    data = np.load(Path(run_dir) / "evaluations.npz")
    results = np.asarray(data["results"], dtype=float)
    return np.asarray(data["timesteps"]), results.mean(axis=1), results.std(axis=1)
