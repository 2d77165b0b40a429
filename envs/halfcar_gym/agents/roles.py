"""Why each shipped agent is in the package: the curated zoo.

At most :data:`MAX_SHIPPED` agents ship, each the best of the shipped agents on one thing (a task,
an observation set, an algorithm, an action set), by the interquartile mean of the normalised
score over the default suites (``halfcar-gym benchmark``; docs/results.md, "The curated zoo").
Agents that were superseded left the package; ``agents/train_shipped.sh`` still remakes them.
"""

from __future__ import annotations

#: The zoo's size limit.
MAX_SHIPPED = 12

#: Shipped agent -> what it is the best shipped agent at (its model card says it too).
ROLES: dict[str, str] = {
    "bc-nmpc-residual-lqr-rough": (
        "the best agent overall, and on the rough roads with `lqr`'s information: behaviour cloning of "
        "the nonlinear MPC's residual on `lqr`"
    ),
    "bc-nmpc-residual-lqg-rough": (
        "the best agent on the sensors alone, and on the rough roads from the sensors: behaviour "
        "cloning of the nonlinear MPC's residual on `lqg`"
    ),
    "ppo-force-residual-lqg-curriculum": (
        "the best agent trained by reinforcement learning: PPO, a residual on `lqg`, sensors only, "
        "random faults"
    ),
    "ppo-force-road-linear-healthy": (
        "the best agent that learns the whole control law (no base controller) with `lqr`'s "
        "information: PPO with a linear actor"
    ),
    "ppo-force-sensors-history-linear-healthy": (
        "the best agent that learns the whole law from the sensors alone (15 frames): PPO with a linear actor"
    ),
    "sac-force-road-linear-healthy": "the best SAC agent (a linear actor on `lqr`'s information)",
    "ppo-force-road-curriculum": (
        "the best agent that learns the whole law under random faults without being told them"
    ),
    "ppo-force-sensors-fdi-curriculum": (
        "the agent that observes the reference fault detector (its alarm and estimates, computed "
        "from the sensors)"
    ),
    "ppo-lstm-force-sensors-healthy": "the recurrent agent: RecurrentPPO, an LSTM on the sensors",
    "ppo-gain-damper-tracker-fault-aware-curriculum": (
        "the best gain-mode agent: a residual on the damper weights that track `lqr_fault_aware` "
        "(told the faults)"
    ),
    "ppo-gain-healthy": "the best agent on the paper's action set, the two switching gains",
    "ppo-force-healthy": (
        "the default `halfcar-gym train` setting (PPO, an MLP on the state): the best of the agents "
        "trained with the default settings, and what a first run compares with"
    ),
}


def role(name: str) -> str | None:
    """What the shipped agent ``name`` is the best shipped agent at (None for another name)."""
    return ROLES.get(name)
