# Type stubs for the Rust extension module halfcar_gym._core.
from collections.abc import Callable, Mapping, Sequence
from os import PathLike
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

INDICATORS: list[str]
STATE_NAMES: list[str]
CONTROLLER_NAMES: list[str]

class Road:
    """A generated road input; build with the static methods."""

    @staticmethod
    def iso8608(
        road_class: str = "B",
        speed_mps: float = ...,
        *,
        n0: float = 0.1,
        n00: float = 0.011,
        two_sided: bool = False,
    ) -> Road: ...
    @staticmethod
    def literal(roughness: float = 64e-6, f0_hz: float = 0.01, speed_mps: float = ...) -> Road: ...
    @staticmethod
    def bump(
        height_m: float = 0.1, length_m: float = 5.0, start_s: float = 0.5, speed_mps: float = ...
    ) -> Road: ...
    @staticmethod
    def pothole(
        depth_m: float = 0.05, length_m: float = 1.0, start_s: float = 0.5, speed_mps: float = ...
    ) -> Road: ...
    @staticmethod
    def flat(speed_mps: float = ...) -> Road: ...
    @property
    def speed_mps(self) -> float: ...
    def sample(
        self, duration: float, dt: float = 1e-3, seed: int = 0, wheelbase: float = 2.4
    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]: ...

class RoadProfile:
    """A replayed road profile (m, every dt s from t = 0)."""

    def __init__(
        self,
        front: Sequence[float] | npt.ArrayLike,
        dt: float,
        rear: Sequence[float] | npt.ArrayLike | None = None,
        *,
        speed_mps: float = ...,
    ) -> None: ...
    @staticmethod
    def from_csv(
        path: str | PathLike[str], *, speed_mps: float = ..., dt: float | None = None
    ) -> RoadProfile: ...
    @property
    def front(self) -> npt.NDArray[np.float64]: ...
    @property
    def dt(self) -> float: ...
    @property
    def duration(self) -> float: ...
    @property
    def speed_mps(self) -> float: ...
    def sample(
        self, duration: float, dt: float = 1e-3, wheelbase: float = 2.4
    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]: ...

class Fault:
    """Faults of the front and rear actuators."""

    @staticmethod
    def none() -> Fault: ...
    @staticmethod
    def gain(front: float = 1.0, rear: float = 1.0, onset: float = 0.0) -> Fault: ...
    @staticmethod
    def bias(front: float = 0.0, rear: float = 0.0, onset: float = 0.0) -> Fault: ...
    @staticmethod
    def stuck(front: bool = True, rear: bool = True, onset: float = 0.0) -> Fault: ...
    @staticmethod
    def dead(front: bool = True, rear: bool = True, onset: float = 0.0) -> Fault: ...
    @staticmethod
    def intermittent(
        front: bool = True,
        rear: bool = True,
        period: float = 1.0,
        duty: float = 0.5,
        effectiveness: float = 0.0,
        onset: float = 0.0,
    ) -> Fault: ...
    @staticmethod
    def drift(
        front: bool = True,
        rear: bool = True,
        rate_per_s: float = 0.05,
        floor: float = 0.5,
        onset: float = 0.0,
    ) -> Fault: ...
    @staticmethod
    def split(front: Fault, rear: Fault) -> Fault: ...
    @property
    def front(self) -> dict[str, Any]: ...
    @property
    def rear(self) -> dict[str, Any]: ...
    def effectiveness(self, t: float) -> tuple[float, float]: ...

def default_params() -> dict[str, float | str]: ...
def linearize(params: Mapping[str, float | str] | None = None) -> dict[str, npt.NDArray[np.float64]]: ...
def modes(params: Mapping[str, float | str] | None = None) -> list[dict[str, Any]]: ...
def wk_gain(freq_hz: float, dt: float = 1e-3) -> float: ...
def simulate(
    controller: Literal["passive"] | str | Callable[[npt.NDArray[np.float64]], Any],
    *,
    duration: float,
    dt: float = 1e-3,
    road: Road | RoadProfile | None = None,
    fault: Fault | None = None,
    seed: int = 0,
    params: Mapping[str, float | str] | None = None,
    control_period: float | None = None,
    record: bool = True,
    initial_state: Sequence[float] | None = None,
    controller_params: Mapping[str, float | str] | None = None,
) -> dict[str, Any]: ...
def controller_defaults(name: str) -> dict[str, float | str]: ...

class VecCore:
    """N cars of one environment stepped together in Rust (the engine of the Gymnasium envs)."""

    def __init__(
        self,
        num_envs: int,
        *,
        action_mode: Literal["force", "gain"] | str = "force",
        road: Road | RoadProfile | None = None,
        fault: Fault | None = None,
        params: Mapping[str, float | str] | None = None,
        control_period: float = 0.01,
        dt: float = 1e-3,
        max_episode_steps: int = 1000,
        reward_weights: Mapping[str, float] | None = None,
        num_threads: int = 0,
        preview: int = 0,
        preview_spacing: float = 0.5,
        observe_fault: bool = False,
        terminate_on_travel: bool = True,
        k_max: tuple[float, float] | None = None,
        gain_law_params: Mapping[str, float | str] | None = None,
        seed: int = 0,
    ) -> None: ...
    @property
    def num_envs(self) -> int: ...
    @property
    def obs_dim(self) -> int: ...
    @property
    def obs_names(self) -> list[str]: ...
    @property
    def threads(self) -> int: ...
    @property
    def action_mode(self) -> Literal["force", "gain"]: ...
    @property
    def k_max(self) -> tuple[float, float]: ...
    @property
    def control_period(self) -> float: ...
    @staticmethod
    def info_layout() -> list[tuple[str, int, int]]: ...
    @staticmethod
    def indicator_names() -> list[str]: ...
    def set_road(self, index: int, road: Road | RoadProfile) -> None: ...
    def set_fault(self, index: int, fault: Fault) -> None: ...
    def reset(
        self, seed: int | None = None, mask: npt.NDArray[np.bool_] | None = None
    ) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.float64]]: ...
    def step(
        self, actions: npt.NDArray[np.float64]
    ) -> tuple[
        npt.NDArray[np.float32],
        npt.NDArray[np.float64],
        npt.NDArray[np.bool_],
        npt.NDArray[np.bool_],
        npt.NDArray[np.float64],
    ]: ...
    def attach_reference(self, name: str, params: Mapping[str, float | str] | None = None) -> int: ...
    def reference_actions(self, id: int) -> npt.NDArray[np.float32]: ...
    def release_reference(self, id: int) -> None: ...

# fractional
def gl(
    x: Sequence[float] | npt.ArrayLike,
    alpha: float,
    dt: float,
    memory: int | None = None,
    caputo: bool = True,
) -> npt.NDArray[np.float64]: ...
def oustaloup(
    x: Sequence[float] | npt.ArrayLike,
    alpha: float,
    dt: float,
    order: int = 5,
    band: tuple[float, float] = (1e-3, 1e4),
    method: Literal["exact", "tustin"] | str = "exact",
) -> npt.NDArray[np.float64]: ...
