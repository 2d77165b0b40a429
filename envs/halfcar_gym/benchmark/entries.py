"""The benchmarked policies: :class:`Entry`, the reference and baseline entries, the agents'
entries, and the benchmark env of each action mode."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .. import _registration
from .._core import CONTROLLER_NAMES
from ..baselines import load_baseline
from ..policies import ConstantGainPolicy, RbfGainScheduler, ReferencePolicy, SkyhookPolicy

#: The reference of the paired change, and the normaliser of the ratio column.
REFERENCE = "rbf_fosmc_ftc"
PASSIVE = "passive"
#: The optimum yardstick: the normaliser of the ``cost / lqr`` column.
OPTIMUM = "lqr"
#: Policies that know more than any sensor measures (the road, the true faults).
PRIVILEGED: tuple[str, ...] = (
    "lqr",
    "lqr_preview",
    "lqr_fault_aware",
    "lqr_independent_road",
    "fosmc_lqr_damper",
    "fosmc_lqr_fault_aware_damper",
    "nmpc",
)
#: The nonlinear MPC reference (the mpc extra): opt-in, as it solves an optimisation per car and
#: control period (about 20 ms each, docs/performance.md); only at the main control period.
MODEL_PREDICTIVE: tuple[str, ...] = ("nmpc",)
FORCE_POLICIES: tuple[str, ...] = (
    "passive",
    "skyhook",
    "lqr",
    "lqr_preview",
    "lqr_fault_aware",
    "lqr_independent_road",
    "lqg",
    "lqg_ftc",
    "smc",
    "fosmc",
    "rbf_fosmc",
    "rbf_fosmc_ftc",
    "gasmc",
    "psftc",
)
#: Gain-mode schedulers of the controller family: name -> the gain schedule they act on.
GAIN_CONTROLLERS: dict[str, str] = {
    "fosmc_lqr_damper": "gains_damper",
    "fosmc_lqr_fault_aware_damper": "gains_damper",
    "fosmc_lqg_ftc_damper": "gains_damper",
}
GAIN_POLICIES: tuple[str, ...] = ("rbf_gain", *GAIN_CONTROLLERS, "const_gain", "const_gain_damper")
#: The gain schedule of each constant-action baseline.
CONST_SCHEDULES: dict[str, str] = {"const_gain": "gains", "const_gain_damper": "gains_damper"}
#: Every non-agent policy.
DEFAULT_POLICIES: tuple[str, ...] = FORCE_POLICIES + GAIN_POLICIES


@dataclass
class Entry:
    """One benchmarked policy: ``spec`` (a ``predict`` object or a factory ``env -> policy``) run
    through :func:`halfcar_gym.evaluate.run_env` with ``env_overrides``; ``period`` (s) if it runs
    at one control period only (agents), else None."""

    label: str
    mode: str
    spec: Any
    env_overrides: dict[str, Any] = field(default_factory=dict)
    period: float | None = None
    kind: str = "baseline"
    meta: dict[str, Any] = field(default_factory=dict)
    path: Path | None = None
    env_id: str | None = None

    def __post_init__(self) -> None:
        if self.env_id is None:
            self.env_id = env_id_of(self.mode)


def _reference(name: str, params: Mapping[str, Any] | None = None) -> Callable[[Any], ReferencePolicy]:
    def make(env: Any) -> ReferencePolicy:
        return ReferencePolicy(env, name, params)

    make.__name__ = name
    return make


def _rbf_gain(env: Any) -> RbfGainScheduler:
    return RbfGainScheduler(env)


def _nmpc(env: Any) -> Any:
    from ..mpc import NonlinearMPC

    return NonlinearMPC(env)


#: The benchmark's cost is the benchmark env's reward (``BENCHMARK_KWARGS["reward_weights"]``),
#: whatever an agent was trained with.
_COST = {"reward_weights": _registration.BENCHMARK_KWARGS.get("reward_weights")}


def env_id_of(mode: str) -> str:
    """The registered benchmark env of an action mode."""
    return _registration.BENCHMARK_GAIN_ENV_ID if mode == "gain" else _registration.BENCHMARK_ENV_ID


def baseline_entries(
    names: Sequence[str], const_actions: Mapping[str, Sequence[float]] | None = None
) -> list[Entry]:
    """Entries of the non-agent policies ``names`` (of :data:`DEFAULT_POLICIES`); ``const_gain``
    and ``const_gain_damper`` need their action in ``const_actions`` (keyed by name). Raises
    ValueError for unknown names."""
    out = []
    for name in names:
        if name == "skyhook":
            out.append(Entry(name, "force", SkyhookPolicy(), {**_COST, "action_mode": "force"}))
        elif name in ("gasmc", "psftc"):
            ctrl, params = load_baseline(name)
            out.append(Entry(name, "force", _reference(ctrl, params), {**_COST, "action_mode": "force"}))
        elif name == "nmpc":
            period = _registration.BENCHMARK_KWARGS["control_period"]
            out.append(Entry(name, "force", _nmpc, {**_COST, "action_mode": "force"}, period))
        elif name == "rbf_gain":
            out.append(Entry(name, "gain", _rbf_gain, {**_COST, "action_mode": "gain"}))
        elif name in GAIN_CONTROLLERS:
            kw = {**_COST, "action_mode": "gain", "gain_schedule": GAIN_CONTROLLERS[name]}
            out.append(Entry(name, "gain", _reference(name), kw))
        elif name in CONST_SCHEDULES:
            action = (const_actions or {}).get(name)
            if action is None:
                raise ValueError(f"{name}: expected its chosen constant action")
            pol = ConstantGainPolicy(action)
            out.append(Entry(_const_label(action), "gain", pol, {**_COST, **pol.env_kwargs}))
        elif name in CONTROLLER_NAMES and name in FORCE_POLICIES:
            out.append(Entry(name, "force", _reference(name), {**_COST, "action_mode": "force"}))
        else:
            raise ValueError(f"policy {name!r}: expected one of {[*DEFAULT_POLICIES, *MODEL_PREDICTIVE]}")
    return out


def _const_label(action: Sequence[float]) -> str:
    return "const_gain(" + ", ".join(f"{v:+.2f}" for v in action) + ")"


def agent_entries(agents: Any) -> tuple[list[Entry], dict[str, str]]:
    """Entries of ``agents``: ``"all"`` (every shipped one), None / ``"none"`` / ``[]`` (none), or
    names, run folders (``halfcar-gym train``'s or RL Zoo's) or agent objects (``predict``,
    ``env_kwargs``, ``meta``), as a list or a comma-separated string, where ``"all"`` may stand
    among them (``"all,runs/mine"``). Shipped agents that cannot be loaded are returned as
    ``{name: reason}``; a named or given run that cannot be loaded raises."""
    if agents is None or (isinstance(agents, str) and agents.strip() in ("none", "")):
        return [], {}
    from .. import agents as shipped

    failed: dict[str, str] = {}
    if isinstance(agents, str):
        agents = [a.strip() for a in agents.split(",") if a.strip()]
    elif isinstance(agents, Path):
        agents = [agents]
    items: list[Any] = []
    tolerant: set[str] = set()
    for a in agents:
        if isinstance(a, str) and a == "all":
            tolerant.update(shipped.list())
            items += [n for n in shipped.list() if n not in items]
        elif isinstance(a, str) and a == "none":
            continue
        elif a not in items:
            items.append(a)
    out: list[Entry] = []
    for a in items:
        if isinstance(a, (str, Path)):
            try:
                obj = shipped.load(a)
            except ImportError as e:  # stable-baselines3 (the rl extra) missing
                failed[str(a)] = f"cannot load: {e}"
                continue
            except Exception as e:  # a broken shipped agent must not stop the benchmark of the rest
                if not (isinstance(a, str) and a in tolerant):
                    raise
                failed[str(a)] = f"cannot load: {type(e).__name__}: {e}"
                continue
        else:
            obj = a
        kw = dict(getattr(obj, "env_kwargs", None) or {})
        meta = dict(getattr(obj, "meta", None) or {})
        label = str(getattr(obj, "name", None) or meta.get("name") or f"agent{len(out)}")
        if label in DEFAULT_POLICIES or any(e.label == label for e in out):
            label = f"agent:{label}"
        mode = str(kw.get("action_mode", getattr(obj, "action_mode", "force")))
        period = float(kw.get("control_period", _registration.BENCHMARK_KWARGS["control_period"]))
        path = getattr(obj, "path", None)
        import gymnasium

        own_id = getattr(obj, "env_id", None) or meta.get("env_id")
        env_id = own_id if own_id in gymnasium.registry else env_id_of(mode)
        out.append(
            Entry(
                label,
                mode,
                obj,
                dict(_COST),
                period,
                "agent",
                meta,
                None if path is None else Path(path),
                env_id,
            )
        )
    return out, failed
