"""Types of the native module `flbbinn._core` (the PyO3 bindings of flbbinn-core).

Arrays are ``(height, width)`` with row 0 the bottom row of the map (y up); cells are
``(i, j)`` = (column, row); world positions are metres. Checked in CI against the built
module by ``python -m mypy.stubtest flbbinn._core``.
"""

from collections.abc import Callable
from typing import Any, Literal, final

import numpy as np
import numpy.typing as npt

__version__: str
__all__ = [
    "Disc",
    "Door",
    "Dynamics",
    "FeatureMap",
    "FeatureParams",
    "Field",
    "FieldParams",
    "Outcome",
    "Robot",
    "SimConfig",
    "Sudden",
    "TimeModel",
    "__version__",
    "anyangle_reference",
    "auction_routes",
    "bench_field_update",
    "bench_memory_bandwidth",
    "field_memory_estimate",
    "grid_distances",
    "grid_parts",
    "inflate",
    "rescue_distances",
    "simulate",
]

_Cell = tuple[int, int]
_Point = tuple[float, float]
_BoolGrid = npt.NDArray[np.bool_]
_FloatGrid = npt.NDArray[np.float64]

@final
class FieldParams:
    """Equation (7): A, B, D, mu, E, sigma, beta (beta = 0 is plain BINN, equation (2)),
    and our kernel rule seal_corners (off: the paper's kernel)."""

    def __new__(
        cls,
        *,
        a: float = 5.0,
        b: float = 1.0,
        d: float = 1.0,
        mu: float = 1.0,
        e: float = 70.0,
        sigma: float = ...,
        beta: float = 0.0,
        seal_corners: bool = False,
    ) -> FieldParams: ...
    @property
    def a(self) -> float: ...
    @property
    def b(self) -> float: ...
    @property
    def d(self) -> float: ...
    @property
    def mu(self) -> float: ...
    @property
    def e(self) -> float: ...
    @property
    def sigma(self) -> float: ...
    @property
    def beta(self) -> float: ...
    @property
    def seal_corners(self) -> bool: ...

@final
class FeatureParams:
    """Algorithm 2's thresholds (cells; the angle in degrees) and our additions' switches."""

    def __new__(
        cls,
        *,
        th_theta_deg: float = 30.0,
        th1: float = 3.0,
        th2: float = 5.0,
        fusion_degree: int = 3,
        chain: bool = True,
        repair: bool = True,
        join_radius: int = 60,
        connect_nearest: int = 0,
        corners: bool = True,
        plan_incomplete: bool = True,
        replan_after_fallback: bool = True,
        join_visible: bool = True,
        string_pull: bool = True,
        fusion_guard: bool = True,
        safety_landscape: bool = True,
        loop_as_printed: bool = False,
    ) -> FeatureParams: ...
    @staticmethod
    def paper() -> FeatureParams: ...
    @staticmethod
    def printed() -> FeatureParams: ...
    @property
    def th_theta_deg(self) -> float: ...
    @property
    def th1(self) -> float: ...
    @property
    def th2(self) -> float: ...
    @property
    def fusion_degree(self) -> int: ...
    @property
    def chain(self) -> bool: ...
    @property
    def repair(self) -> bool: ...
    @property
    def join_radius(self) -> int: ...
    @property
    def connect_nearest(self) -> int: ...
    @property
    def corners(self) -> bool: ...
    @property
    def plan_incomplete(self) -> bool: ...
    @property
    def replan_after_fallback(self) -> bool: ...
    @property
    def join_visible(self) -> bool: ...
    @property
    def string_pull(self) -> bool: ...
    @property
    def fusion_guard(self) -> bool: ...
    @property
    def safety_landscape(self) -> bool: ...
    @property
    def loop_as_printed(self) -> bool: ...
    @property
    def is_paper(self) -> bool: ...

_FieldParamsLike = FieldParams | dict[str, float] | None
_FeatureParamsLike = FeatureParams | dict[str, float | int | bool] | None

@final
class Field:
    """The neural field over a grid: one neuron per cell of `blocked`."""

    def __new__(cls, blocked: _BoolGrid, params: _FieldParamsLike = None) -> Field: ...
    def climb(self, start: _Cell, max_steps: int = 10000000) -> tuple[list[_Cell], bool]: ...
    def set_targets(self, targets: list[_Cell]) -> None: ...
    def set_inhibitory(self, inhibitory: list[_Cell]) -> None: ...
    def set_obstacle(self, at: _Cell, blocked: bool) -> None: ...
    def step(self, dt_s: float) -> None: ...
    def advance(self, duration_s: float, n: int) -> None: ...
    def solve_steady(self, tol: float = 1e-12, max_sweeps: int = 100000) -> dict[str, Any]: ...
    def solve_steady_after(self, changed: list[_Cell], tol: float = 1e-12, max_sweeps: int = 100000) -> dict[str, Any]: ...
    def residual(self) -> float: ...
    def activity(self) -> _FloatGrid: ...
    def ln_positive(self) -> _FloatGrid: ...
    @property
    def neurons(self) -> int: ...
    @property
    def time_s(self) -> float: ...
    @property
    def updates(self) -> int: ...

@final
class FeatureMap:
    """A learned feature map over the safety landscape of a planning grid, with the
    index its plans read."""

    def __new__(cls, blocked: _BoolGrid, params: _FieldParamsLike = None, features: _FeatureParamsLike = None, *, margin: bool = False) -> FeatureMap: ...
    @staticmethod
    def from_neurons(
        blocked: _BoolGrid, cells: list[_Cell], params: _FieldParamsLike = None, features: _FeatureParamsLike = None, *, margin: bool = False
    ) -> FeatureMap: ...
    def offer(self, at: _Cell, theta_prev: float, theta_cur: float) -> bool: ...
    @property
    def neurons(self) -> list[tuple[int, int, int]]: ...
    @property
    def params(self) -> FeatureParams: ...
    def matrix(self) -> _FloatGrid: ...
    def representativeness(self) -> float: ...
    def connect_components(self) -> int: ...
    def bridge_detours(self, ratio: float = 1.5) -> int: ...
    def repair(self) -> int: ...
    def prepare_planning(self) -> bool: ...
    def set_corners(self, on: bool) -> None: ...
    def set_plan_incomplete(self, on: bool) -> None: ...
    def copy(self) -> FeatureMap: ...
    def __copy__(self) -> FeatureMap: ...
    def plans_use_corners(self) -> bool: ...
    def corner_count(self) -> int: ...
    def represented_by(self, id: int) -> list[_Cell]: ...
    def seen_from(self, cells: list[_Cell]) -> _BoolGrid: ...
    def landscape(self) -> _FloatGrid: ...
    def plan(self, start: _Cell, goal: _Cell) -> tuple[list[_Cell], list[int], float]: ...
    def plan_info(self, start: _Cell, goal: _Cell) -> dict[str, Any]: ...

@final
class Robot:
    """An omnidirectional point robot with a disc footprint."""

    def __new__(cls, start_m: _Point, *, speed_mps: float = 1.0, radius_m: float = 0.0, fail_at_s: float | None = None) -> Robot: ...
    @property
    def start_m(self) -> _Point: ...
    @property
    def speed_mps(self) -> float: ...
    @property
    def radius_m(self) -> float: ...
    @property
    def fail_at_s(self) -> float | None: ...

@final
class TimeModel:
    """The control period and how many field updates fit in it."""

    def __new__(
        cls,
        *,
        control_period_s: float = 0.1,
        max_time_s: float = 600.0,
        updates_per_s: float | None = None,
        neuron_updates_per_s: float | None = None,
        steady: bool = False,
        steady_tolerance: float | None = None,
        steady_where_read: bool = False,
    ) -> TimeModel: ...
    @property
    def control_period_s(self) -> float: ...
    @property
    def max_time_s(self) -> float: ...
    @property
    def compute(self) -> tuple[Literal["updates_per_s", "neuron_updates_per_s", "steady"], float]: ...
    @property
    def steady_where_read(self) -> bool: ...

@final
class SimConfig:
    """A run's field parameters, time model, stall timeout, robot gap and allocation
    (``activity``, ``auction`` or ``routes`` with `routes`)."""

    def __new__(
        cls,
        *,
        params: _FieldParamsLike = None,
        time: TimeModel | None = None,
        stall_timeout_s: float = 5.0,
        robot_margin_m: float = 0.05,
        allocation: str = "activity",
        routes: list[list[int]] | None = None,
        deadlock_timeout_s: float = 1.0,
        deadlocks: str = "reassign",
        livelock_timeout_s: float = 10.0,
    ) -> SimConfig: ...
    @property
    def allocation(self) -> str: ...
    @property
    def deadlocks(self) -> str: ...

@final
class Disc:
    """A moving disc obstacle, equation (6)."""

    def __new__(cls, from_m: _Point, to_m: _Point, *, speed_mps: float, lambda_m2: float, start_s: float = 0.0) -> Disc: ...

@final
class Sudden:
    """Cells that appear at a time, or when a robot crosses a line or enters a region."""

    def __new__(
        cls, cells: list[_Cell], *, at_s: float | None = None, line_m: tuple[_Point, _Point] | None = None, region_m: tuple[_Point, _Point] | None = None
    ) -> Sudden: ...

@final
class Door:
    """Cells blocked while the door is closed; toggles at each of `toggles_s`."""

    def __new__(cls, cells: list[_Cell], *, open: bool = True, toggles_s: list[float] = ...) -> Door: ...

@final
class Dynamics:
    """Every changing obstacle of a run."""

    def __new__(cls, *, discs: list[Disc] = ..., sudden: list[Sudden] = ..., doors: list[Door] = ..., lookahead_s: float = 1.0) -> Dynamics: ...
    def cover(self, shape: tuple[int, int], resolution_m: float, origin_m: _Point, t: float, state: tuple[list[bool], list[bool]]) -> _BoolGrid: ...

@final
class Outcome:
    """What a run produced; `to_dict()` is the raw form of a results file."""

    @property
    def success(self) -> bool: ...
    @property
    def end_time_s(self) -> float: ...
    @property
    def min_clearance_m(self) -> float: ...
    @property
    def collision_count(self) -> int: ...
    @property
    def compute_time_s(self) -> float: ...
    def to_dict(self) -> dict[str, Any]: ...

def simulate(
    blocked: _BoolGrid,
    resolution_m: float,
    origin_m: _Point,
    robots: list[Robot],
    targets: list[_Point],
    config: SimConfig,
    *,
    dynamics: Dynamics | None = None,
    feature_map: FeatureMap | None = None,
    learn: bool = True,
    plan: bool = False,
    progress: Callable[[float, float, int, int], object] | None = None,
    progress_every_s: float = 1.0,
) -> Outcome: ...
def rescue_distances(
    blocked: _BoolGrid,
    resolution_m: float,
    origin_m: _Point,
    robots: list[Robot],
    targets: list[_Point],
    config: SimConfig,
    *,
    dynamics: Dynamics | None = None,
) -> tuple[list[list[float]], list[list[float]]]: ...
def auction_routes(from_starts: list[list[float]], between: list[list[float]]) -> list[list[int]]: ...
def inflate(blocked: _BoolGrid, resolution_m: float, radius_m: float) -> _BoolGrid: ...
def field_memory_estimate(width: int, height: int, fields: int = 1, steady: bool = False) -> int: ...
def grid_distances(blocked: _BoolGrid, sources: list[_Cell]) -> _FloatGrid: ...
def grid_parts(blocked: _BoolGrid) -> npt.NDArray[np.uint32]: ...
def anyangle_reference(blocked: _BoolGrid, start: _Cell, goal: _Cell) -> tuple[list[_Cell], float] | None: ...
def bench_field_update(width: int, height: int, repeats: int, threads: int) -> list[float]: ...
def bench_memory_bandwidth(bytes: int, repeats: int, threads: int) -> float: ...
