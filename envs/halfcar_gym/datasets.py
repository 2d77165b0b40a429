"""Offline datasets in the Minari format: episodes of a reference controller or a shipped agent on
the benchmark env (``halfcar-gym dataset``; the ``datasets`` extra: Minari with HDF5).

    >>> from halfcar_gym import datasets
    >>> ds = datasets.record("lqr", episodes=16, out="minari", observe="state", road_history=32)
    >>> ds = minari.load_dataset(ds.spec.dataset_id)          # MINARI_DATASETS_PATH=minari

Each episode is one car of the benchmark env (force mode, 10 ms control, 5 s = 500 steps, the
benchmark reward) on its own road seed (``seed + i``): observations (501, including the reset's),
actions (the policy's, in the env's action units), rewards, terminations, truncations, and in
``infos`` the fault labels of every step (``fault_kind``, ``fault_active``, ``fault_onset``,
``fault_effectiveness``, ``fault_bias_n``, ``fault_stuck_force_n``, front and rear) with the time
``t``. ``ref_min_score`` is passive's mean return and ``ref_max_score`` the reference's (``lqr`` by
default) on the same cars, so ``minari.get_normalized_score(ds, returns)`` is the benchmark's
normalised score over 100: 0 = passive, 1 = the reference.
"""

from __future__ import annotations

import dataclasses
import os
import warnings
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from . import _registration
from .policies import ReferencePolicy

#: ``info`` keys stored with every step.
INFO_KEYS: tuple[str, ...] = (
    "t",
    "fault_kind",
    "fault_active",
    "fault_onset",
    "fault_effectiveness",
    "fault_bias_n",
    "fault_stuck_force_n",
)
#: Fault settings of a recording: healthy, or random faults at full severity (the curriculum's
#: sampler at its end: every kind, sizes and onsets drawn per episode).
FAULTS = ("none", "random")
_FAULT_TEXT = {
    "none": "healthy",
    "random": "random faults: the curriculum's sampler at severity 1, every kind",
}
#: Most episodes one recording takes.
MAX_EPISODES = 100_000


def _policy(name: str, agent: Any, env: Any) -> tuple[Any, str]:
    """The policy ``name`` (``agent`` when it is a loaded agent) on ``env`` and the algorithm name
    the dataset records."""
    if agent is not None:
        return agent, f"{agent.meta.get('algo', 'agent')} ({name})"
    if name == "nmpc":
        from .mpc import NonlinearMPC

        return NonlinearMPC(env), "nmpc (halfcar_gym.mpc.NonlinearMPC)"
    return ReferencePolicy(env, name), name


def _env_kwargs(agent: Any, faults: str, env_kwargs: Mapping[str, Any]) -> tuple[str, dict[str, Any]]:
    """The env id and kwargs of a recording: ``agent``'s own env (its observation), else the
    benchmark env with ``env_kwargs``; healthy or random faults; no domain randomisation."""
    env_id, kw = _registration.BENCHMARK_ENV_ID, {"action_mode": "force"}
    if agent is not None:
        env_id, kw = agent.env_id, dict(agent.env_kwargs)
    kw.update(env_kwargs)
    kw["randomisation"] = None
    if faults == "random":
        from .training import curriculum_sampler

        kw["faults"] = curriculum_sampler(severity=1.0)
    else:
        kw["faults"] = None
    return env_id, kw


def _run(make_policy: Any, env_id: str, kw: Mapping[str, Any], seeds: list[int], record: bool):
    """One episode per car on ``seeds``; the episode buffers (``record``) and the returns."""
    import gymnasium as gym

    env = gym.make_vec(env_id, num_envs=len(seeds), vectorization_mode="vector_entry_point", **kw)
    try:
        obs, info = env.reset(seed=seeds)
        policy = make_policy(env)
        n, steps = len(seeds), int(env.unwrapped._engine.cfg["max_episode_steps"])
        observations, actions, rewards, terms, truncs = [obs], [], [], [], []
        infos = {k: [np.asarray(info[k])] for k in INFO_KEYS} if record else {}
        done = np.zeros(n, dtype=bool)
        length = np.full(n, steps)
        for k in range(steps):
            action, _ = policy.predict(obs)
            action = np.asarray(action, dtype=np.float32).reshape(n, -1)
            obs, reward, term, trunc, info = env.step(action)
            for lst, v in (
                (observations, obs),
                (actions, action),
                (rewards, reward),
                (terms, term),
                (truncs, trunc),
            ):
                lst.append(np.asarray(v))
            for key in infos:
                infos[key].append(np.asarray(info[key]))
            ended = (term | trunc) & ~done
            length[ended] = k + 1
            done |= term | trunc
            if done.all():
                break
    finally:
        env.close()
    r = np.stack(rewards)  # (T, n)
    returns = np.array([r[: length[i], i].sum() for i in range(n)])
    if not record:
        return None, returns
    from minari.data_collector import EpisodeBuffer

    o, a, te, tr = (np.stack(x) for x in (observations, actions, terms, truncs))
    inf = {k: np.stack(v) for k, v in infos.items()}
    buffers = []
    for i, seed in enumerate(seeds):
        t = int(length[i])
        buffers.append(
            EpisodeBuffer(
                id=i,
                seed=int(seed),
                observations=o[: t + 1, i],
                actions=a[:t, i],
                rewards=list(r[:t, i].astype(float)),
                terminations=list(te[:t, i].astype(bool)),
                truncations=list(tr[:t, i].astype(bool)),
                infos={k: v[: t + 1, i] for k, v in inf.items()},
            )
        )
    return buffers, returns


def record(
    policy: str,
    *,
    episodes: int,
    out: str | Path,
    faults: str = "none",
    seed: int = 0,
    reference: str = "lqr",
    dataset_id: str | None = None,
    env_kwargs: Mapping[str, Any] | None = None,
) -> Any:
    """Record ``episodes`` episodes of ``policy`` (a reference controller name of
    ``CONTROLLER_NAMES``, ``nmpc``, or a shipped agent's name or run folder, in its own env) as
    the Minari dataset ``dataset_id`` (default ``halfcar/<faults>/<policy>-v0``) under ``out``
    (``MINARI_DATASETS_PATH``); returns the :class:`minari.MinariDataset`. ``env_kwargs`` (e.g.
    ``observe="state"``) go to the env of a reference controller. Raises ValueError naming a bad
    argument."""
    try:
        import minari
    except ImportError as e:  # pragma: no cover - without the datasets extra
        raise ImportError("halfcar_gym.datasets needs Minari: pip install 'halfcar-gym[datasets]'") from e
    if not isinstance(policy, str) or not policy:
        raise ValueError(f"policy = {policy!r}: expected a controller name, 'nmpc' or a shipped agent")
    if isinstance(episodes, bool) or not isinstance(episodes, int) or not 1 <= episodes <= MAX_EPISODES:
        raise ValueError(f"episodes = {episodes!r}: expected an integer in [1, {MAX_EPISODES}]")
    if faults not in FAULTS:
        raise ValueError(f"faults = {faults!r}: expected one of {list(FAULTS)}")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"seed = {seed!r}: expected an integer >= 0")
    from ._core import CONTROLLER_NAMES

    if reference not in CONTROLLER_NAMES:
        raise ValueError(f"reference = {reference!r}: expected one of {list(CONTROLLER_NAMES)}")
    agent = None
    if policy not in CONTROLLER_NAMES and policy != "nmpc":
        from . import agents

        agent = agents.load(policy)
    env_id, kw = _env_kwargs(agent, faults, dict(env_kwargs or {}))
    name = Path(policy).name if policy not in CONTROLLER_NAMES else policy
    dataset_id = dataset_id or f"halfcar/{'healthy' if faults == 'none' else 'random-faults'}/{name}-v0"
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    seeds = [seed + i for i in range(episodes)]
    made: dict[str, str] = {}

    def make(env: Any) -> Any:
        p, made["algo"] = _policy(policy, agent, env)
        return p

    buffers, _ = _run(make, env_id, kw, seeds, record=True)
    # The normalisers on the same cars: passive (the env's zero action) and the reference.
    # (An agent's residual and action scale left out: these drive the plain force-mode env.)
    base_kw = {k: v for k, v in kw.items() if k not in ("residual_on", "action_scale")}
    _, passive = _run(lambda env: ReferencePolicy(env, "passive"), env_id, base_kw, seeds, record=False)
    _, best = _run(lambda env: ReferencePolicy(env, reference), env_id, base_kw, seeds, record=False)
    import gymnasium as gym

    spec = gym.spec(env_id)
    json_kw = {k: v for k, v in {**spec.kwargs, **kw}.items() if k not in ("faults", "randomisation")}
    spec = dataclasses.replace(spec, kwargs=json_kw)
    previous = os.environ.get("MINARI_DATASETS_PATH")
    os.environ["MINARI_DATASETS_PATH"] = str(out.resolve())
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            return minari.create_dataset_from_buffers(
                dataset_id,
                buffers,
                env=spec,
                eval_env=spec,
                algorithm_name=made.get("algo", policy),
                author="halfcar-gym",
                ref_min_score=float(np.mean(passive)),
                ref_max_score=float(np.mean(best)),
                description=(
                    f"{episodes} episodes of {policy} on {env_id} ({_FAULT_TEXT[faults]}), "
                    f"road seeds {seed}..{seed + episodes - 1}; ref_min_score = passive's mean return, "
                    f"ref_max_score = {reference}'s, on the same cars."
                ),
            )
    finally:
        if previous is None:
            os.environ.pop("MINARI_DATASETS_PATH", None)
        else:
            os.environ["MINARI_DATASETS_PATH"] = previous
