"""Trained agents shipped with the package, and loading of any training run.

    >>> import gymnasium, halfcar_gym
    >>> halfcar_gym.agents.list()
    ['bc-nmpc-residual-lqg-rough', 'bc-nmpc-residual-lqr-rough', 'ppo-force-healthy', ...]
    >>> halfcar_gym.agents.role("ppo-force-road-curriculum")   # why it ships (the curated zoo)
    'the best agent that learns the whole law under random faults without being told them'
    >>> agent = halfcar_gym.agents.load("ppo-force-road-curriculum")
    >>> env = gymnasium.make_vec(agent.env_id, num_envs=8,
    ...                          vectorization_mode="vector_entry_point", **agent.env_kwargs)
    >>> obs, _ = env.reset(seed=0)
    >>> actions, _ = agent.predict(obs)          # raw observations: normalisation is inside

:func:`load` takes a shipped agent's name or a run folder of either kind:

* ``halfcar-gym train``'s ``--out`` folder (the shipped agents are such folders, ``data/<name>/``):
  the stable-baselines3 ``model.zip``, the ``vecnormalize.pkl`` statistics it was trained with and
  ``meta.json``: algorithm, env id, the exact env kwargs, the training command, seed, steps and wall
  time (``agents/ship.py`` copies a run into the package);
* an RL Zoo run, ``logs/<algo>/<env>_<n>/`` (``python -m rl_zoo3.train``): ``<env>.zip``, and in
  ``<env>/`` the ``args.yml`` (algorithm, env id, env kwargs, seed), ``config.yml``
  (hyper-parameters, ``normalize``) and ``vecnormalize.pkl``; ``<env>`` is the env id with ``/``
  written ``-`` (``halfcar_gym-HalfCarBench-v0``). A path to one of the run's other ``.zip`` files
  (``best_model.zip``, a checkpoint) loads that model with the run's settings.

A run trained with observation normalisation loads only with its ``vecnormalize.pkl``; every file
that is missing or cannot be read gives a ValueError naming it. The shipped agents are a curated
zoo of at most 12 (:mod:`.roles`): each is the best shipped agent on one thing its model card
names. Loading needs stable-baselines3
(the ``rl`` extra: ``pip install 'halfcar-gym[rl]'``), and a run trained with ``--backend sbx``
(``"backend": "sbx"`` in meta.json; runs without the key are SB3's) SBX (``pip install
'halfcar-gym[sbx]'``).
"""

from __future__ import annotations

import builtins
import io
import json
import pickle
import re
import zipfile
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from .roles import ROLES, role

__all__ = ["ROLES", "Agent", "list", "load", "role"]

_DATA = "data"
_INFERENCE_ONLY = {"learning_rate": 0.0, "lr_schedule": lambda _: 0.0, "clip_range": lambda _: 0.0}
_INSTALL_HINT = "loading an agent needs stable-baselines3: pip install 'halfcar-gym[rl]'"


def _root() -> Path:
    return Path(str(resources.files(__name__) / _DATA))


def list() -> builtins.list[str]:  # noqa: A001 - the issue's API name
    """Names of the shipped agents, sorted."""
    root = _root()
    if not root.is_dir():
        return []
    return sorted(
        p.name for p in root.iterdir() if (p / "meta.json").is_file() and (p / "model.zip").is_file()
    )


def _algorithms(algo: str, backend: str, where: str) -> Any:
    from ..training import CONTRIB_ALGOS, algorithm_class

    try:
        return algorithm_class(algo, backend)
    except ValueError as e:  # an unknown algo or backend, or an algo the backend lacks
        raise ValueError(f"{where}: {e}") from None
    except ModuleNotFoundError as e:
        if backend == "sbx":  # algorithm_class's message says how to install it
            raise
        hint = (
            f"loading a {CONTRIB_ALGOS[algo]} agent needs sb3-contrib: pip install 'halfcar-gym[rl]'"
            if algo in CONTRIB_ALGOS
            else _INSTALL_HINT
        )
        raise ModuleNotFoundError(f"{hint} ({e})", name=e.name) from None


class _ZooLoader:
    """A YAML loader for RL Zoo's ``args.yml``/``config.yml``: safe, plus the one Python tag RL Zoo
    writes (``!!python/object/apply:collections.OrderedDict``), read as a dict."""

    @staticmethod
    def load(text: str) -> Any:
        import yaml

        class Loader(yaml.SafeLoader):
            pass

        def ordered_dict(loader: Any, node: Any) -> dict[Any, Any]:
            (pairs,) = loader.construct_sequence(node, deep=True)
            return {k: v for k, v in pairs}

        Loader.add_constructor("tag:yaml.org,2002:python/object/apply:collections.OrderedDict", ordered_dict)
        return yaml.load(text, Loader=Loader)  # noqa: S506 - a SafeLoader subclass


def _read_yaml(path: Path) -> dict[str, Any]:
    import yaml

    try:
        data = _ZooLoader.load(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as e:
        raise ValueError(f"{path}: cannot read it ({e})") from None
    except (yaml.YAMLError, ValueError, TypeError) as e:
        raise ValueError(f"{path}: not an RL Zoo YAML file ({str(e).splitlines()[0]})") from None
    if not isinstance(data, dict):
        raise ValueError(f"{path}: expected a mapping, got a {type(data).__name__}")
    return data


def _zoo_run(path: Path) -> tuple[Path, Path, Path] | None:
    """``(run folder, model zip, params folder <env>/)`` if ``path`` is an RL Zoo run folder (or a
    .zip model in one), else None."""
    run, model = (path.parent, path) if path.suffix == ".zip" else (path, None)
    if not run.is_dir():
        return None
    for params in sorted(p for p in run.iterdir() if p.is_dir() and (p / "args.yml").is_file()):
        return run, model or run / f"{params.name}.zip", params
    return None


def _zoo_meta(run: Path, params: Path) -> dict[str, Any]:
    """A training record like meta.json from an RL Zoo run's args.yml and config.yml."""
    import gymnasium as gym

    from ..training import env_kwargs_to_json

    args = _read_yaml(params / "args.yml")
    config = _read_yaml(params / "config.yml") if (params / "config.yml").is_file() else {}
    for key in ("algo", "env"):
        if not isinstance(args.get(key), str):
            raise ValueError(f"{params / 'args.yml'}: no {key!r} (expected RL Zoo's args.yml)")
    env_id = args["env"]
    try:
        spec_kw = dict(gym.spec(env_id).kwargs)
    except gym.error.Error as e:
        raise ValueError(
            f"{params / 'args.yml'}: env {env_id!r} is not registered (import halfcar_gym first?): {e}"
        ) from None
    user_kw = args.get("env_kwargs") or {}
    if not isinstance(user_kw, dict):
        raise ValueError(f"{params / 'args.yml'}: env_kwargs = {user_kw!r}: expected a mapping")
    try:
        env_kwargs = env_kwargs_to_json({**spec_kw, **user_kw})
    except ValueError as e:
        raise ValueError(f"{params / 'args.yml'}: {e}") from None
    normalize = config.get("normalize", False)
    if isinstance(normalize, str):
        import ast

        try:
            normalize = ast.literal_eval(normalize)
        except (ValueError, SyntaxError):
            raise ValueError(f"{params / 'config.yml'}: normalize = {normalize!r}: not a literal") from None
    if normalize is True:
        normalize = {}
    return {
        "algo": args["algo"],
        "env_id": env_id,
        "env_kwargs": env_kwargs,
        "action_mode": str(env_kwargs.get("action_mode", "force")),
        "hyperparams": config,
        "normalize": normalize if isinstance(normalize, dict) else None,
        "seed": args.get("seed"),
        "trained_with": "rl_zoo3",
    }


class Agent:
    """A trained SB3 policy with its observation normalisation and the env it was trained on.

    Attributes:
        name: the agent's name: its folder's (``<algo>/<env>_<n>`` for an RL Zoo run).
        meta: the training record (``meta.json``, or built from an RL Zoo run's YAML files).
        env_id: the registered env id it was trained on.
        action_mode: ``"force"`` or ``"gain"``.
    """

    def __init__(self, path: str | Path):
        path = Path(path)
        zoo = _zoo_run(path)
        if zoo is not None:
            run, model_path, params = zoo
            meta = _zoo_meta(run, params)
            norm_path = params / "vecnormalize.pkl"
            # A checkpoint rl_model_<n>_steps.zip goes with the statistics saved beside it.
            step = re.fullmatch(r"rl_model_(\d+)_steps\.zip", model_path.name)
            if step and (run / f"rl_model_vecnormalize_{step[1]}_steps.pkl").is_file():
                norm_path = run / f"rl_model_vecnormalize_{step[1]}_steps.pkl"
            name = f"{run.parent.name}/{run.name}"  # <algo>/<env>_<n>: runs of two algos differ
        else:
            run, model_path = (path.parent, path) if path.suffix == ".zip" else (path, path / "model.zip")
            # A checkpoint checkpoints/model_<n>_steps.zip belongs to the run folder above it.
            step = re.fullmatch(r"model_(\d+)_steps\.zip", model_path.name)
            if step and run.name == "checkpoints":
                run = run.parent
            meta_path = run / "meta.json"
            if not meta_path.is_file() or not model_path.is_file():
                raise ValueError(
                    f"agent {str(path)!r}: expected a halfcar-gym run folder (model.zip and meta.json) or "
                    "an RL Zoo run folder logs/<algo>/<env>_<n> (<env>.zip and <env>/args.yml)"
                )
            meta = _read_meta(meta_path)
            # A saved model other than the last goes with the statistics saved beside it.
            from ..training import BEST_MODEL, BEST_VECNORMALIZE

            norm_path, name = run / "vecnormalize.pkl", run.name
            if model_path.name == BEST_MODEL:
                norm_path, name = run / BEST_VECNORMALIZE, f"{run.name}-best"
            elif step:
                norm_path = model_path.parent / f"model_vecnormalize_{step[1]}_steps.pkl"
                name = f"{run.name}-{step[1]}"
        if not model_path.is_file():
            raise ValueError(f"agent {str(path)!r}: no model file {str(model_path)!r}")
        norm = None
        if norm_path.is_file():
            norm = norm_path.read_bytes()
        elif meta.get("normalize") is not None:
            raise ValueError(
                f"agent {str(path)!r}: trained with observation normalisation ({meta.get('normalize')}) but "
                f"{str(norm_path)!r} is missing: without its statistics the policy would see unscaled "
                "observations and act differently"
            )
        files = (str(model_path), str(norm_path))
        self._load(run, meta, model_path.read_bytes(), norm, name=name, files=files)

    def _load(
        self,
        path: Path,
        meta: dict[str, Any],
        model_zip: bytes,
        norm: bytes | None,
        *,
        name: str | None = None,
        files: tuple[str, str] | None = None,
    ) -> None:
        self.path = path
        self.name = name or path.name
        model_file, norm_file = files or (str(path / "model.zip"), str(path / "vecnormalize.pkl"))
        self.meta = meta
        self.env_id: str = meta["env_id"]
        self.action_mode: str = meta.get("action_mode", "force")
        self._files = (model_zip, norm)
        cls = _algorithms(meta["algo"], meta.get("backend", "sb3"), str(path / "meta.json"))
        _check_zip(model_zip, model_file)
        try:
            # Inference only: the training schedules are not needed (RL Zoo's are functions of
            # rl_zoo3, which need not be installed), as RL Zoo's own enjoy.py loads them.
            self.model = cls.load(io.BytesIO(model_zip), device="cpu", custom_objects=_INFERENCE_ONLY)
        except (zipfile.BadZipFile, EOFError, KeyError, ValueError, RuntimeError, pickle.PickleError) as e:
            raise ValueError(
                f"{model_file}: not a loadable {cls.__name__} model ({type(e).__name__}: {e})"
            ) from None
        except (AssertionError, AttributeError, TypeError) as e:
            # SB3 builds the algorithm's policy from the saved one: another algorithm's fails here.
            raise ValueError(
                f"{model_file}: not a loadable {cls.__name__} model: the training record says algo "
                f"{meta['algo']!r}; was the model saved by another algorithm? ({type(e).__name__}: {e})"
            ) from None
        self.meta.setdefault("timesteps", int(getattr(self.model, "num_timesteps", 0)))
        self._norm = None if norm is None else _read_norm(norm, norm_file)
        expected = self.model.observation_space.shape
        self._obs_dim = int(expected[0]) if expected else 0
        if self._norm is not None:
            rms = getattr(self._norm, "obs_rms", None)
            shape = tuple(getattr(rms, "mean", np.zeros(self._obs_dim)).shape)
            if getattr(self._norm, "norm_obs", True) and shape != (self._obs_dim,):
                raise ValueError(
                    f"{norm_file}: statistics of {shape} observations, the model {model_file} takes "
                    f"({self._obs_dim},): files of two different runs?"
                )

    def __getstate__(self) -> dict[str, Any]:
        # The files' bytes, so that a copy (a Ray task on another node) needs no shared folder.
        return {"path": str(self.path), "name": self.name, "meta": self.meta, "files": self._files}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self._load(Path(state["path"]), state["meta"], *state["files"], name=state.get("name"))

    @property
    def env_kwargs(self) -> dict[str, Any]:
        """Keyword arguments for ``gymnasium.make_vec(self.env_id, ...)`` (or any halfcar_gym id)
        that rebuild the env the agent was trained on, ``action_mode`` and ``control_period``
        included (a fresh copy each call: samplers are new objects)."""
        from ..training import env_kwargs_from_json

        return env_kwargs_from_json(self.meta["env_kwargs"])

    def normalize(self, obs: np.ndarray) -> np.ndarray:
        """``obs`` normalised with the training statistics (unchanged without them)."""
        obs = np.asarray(obs, dtype=np.float32)
        if self._norm is None or not getattr(self._norm, "norm_obs", True):
            return obs
        return self._norm.normalize_obs(obs).astype(np.float32)

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """Actions for raw env observations, shape ``(n, obs_dim)`` or ``(obs_dim,)``; SB3's signature."""
        obs = np.asarray(observation, dtype=np.float32)
        if obs.shape[-1:] != (self._obs_dim,):
            raise ValueError(
                f"observation shape {obs.shape}: agent {self.name!r} expects (..., {self._obs_dim}); build "
                "the env with agent.env_kwargs"
            )
        actions, state = self.model.predict(self.normalize(obs), state, episode_start, deterministic)
        return np.asarray(actions, dtype=np.float32), state

    def __repr__(self) -> str:
        m = self.meta
        return (
            f"Agent({self.name!r}, algo={m.get('algo')!r}, env_id={self.env_id!r}, "
            f"steps={m.get('timesteps')}, seed={m.get('seed')})"
        )


def _check_zip(data: bytes, where: str) -> None:
    """Refuse a model file that is not a whole zip archive (truncated, damaged), naming it."""
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as archive:
            damaged = archive.testzip()
            names = set(archive.namelist())
    except (zipfile.BadZipFile, EOFError, OSError, ValueError) as e:
        raise ValueError(f"{where}: not a whole zip archive, truncated or damaged ({e})") from None
    if damaged is not None:
        raise ValueError(f"{where}: damaged zip archive (member {damaged!r} fails its checksum)")
    if "data" not in names:
        raise ValueError(
            f"{where}: no 'data' member: not a whole stable-baselines3 model (truncated, or another file)"
        )


def _read_meta(path: Path) -> dict[str, Any]:
    try:
        meta = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise ValueError(f"{path}: not a readable JSON file ({e})") from None
    if not isinstance(meta, dict):
        raise ValueError(f"{path}: expected a JSON object (the training record), got a {type(meta).__name__}")
    for key, kind in (("algo", str), ("env_id", str), ("env_kwargs", dict)):
        if not isinstance(meta.get(key), kind):
            raise ValueError(
                f"{path}: {key!r} is {'missing' if key not in meta else repr(meta[key])}: expected a "
                f"{kind.__name__} (halfcar-gym train writes it)"
            )
    return meta


def _read_norm(data: bytes, where: str) -> Any:
    try:
        from stable_baselines3.common.vec_env import VecNormalize
    except ModuleNotFoundError as e:
        raise ModuleNotFoundError(f"{_INSTALL_HINT} ({e})", name=e.name) from None
    try:
        norm = pickle.loads(data)
    except Exception as e:  # any unpickling failure of a damaged file
        raise ValueError(f"{where}: not a readable VecNormalize pickle ({type(e).__name__}: {e})") from None
    if not isinstance(norm, VecNormalize):
        raise ValueError(f"{where}: holds a {type(norm).__name__}, expected stable-baselines3's VecNormalize")
    return norm


def load(name: str | Path) -> Agent:
    """A shipped agent by name (see :func:`list`), or a run folder by path: ``halfcar-gym train``'s
    output or an RL Zoo run ``logs/<algo>/<env>_<n>`` (or a ``.zip`` model inside either: a
    train run's ``best_model.zip``, the evaluation callback's best, or a checkpoint
    ``checkpoints/model_<n>_steps.zip``, each with the observation statistics saved with it)."""
    if isinstance(name, str) and name in list():
        return Agent(_root() / name)
    path = Path(name)
    if path.is_dir() or (path.suffix == ".zip" and path.is_file()):
        return Agent(path)
    raise ValueError(
        f"agent {str(name)!r}: expected one of {list()}, a halfcar-gym train output folder or an RL Zoo "
        "run folder (logs/<algo>/<env>_<n>)"
    )
