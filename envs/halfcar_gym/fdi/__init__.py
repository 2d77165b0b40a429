"""Fault detection and isolation (FDI) benchmark task: scoring a detector's per-step output
against the env's fault labels (:mod:`halfcar_gym.fdi.scoring`)."""

from .scoring import (
    ACTUATOR_NAMES,
    KIND_NAMES,
    TIME_TOL_S,
    TRUTH_KEYS,
    FdiConfig,
    FdiEvent,
    FdiScore,
    HealthyScore,
    KindScore,
    confusion_labels,
    score,
    stack_infos,
)

__all__ = [
    "ACTUATOR_NAMES",
    "KIND_NAMES",
    "TIME_TOL_S",
    "TRUTH_KEYS",
    "FdiConfig",
    "FdiEvent",
    "FdiScore",
    "HealthyScore",
    "KindScore",
    "confusion_labels",
    "score",
    "stack_infos",
]
