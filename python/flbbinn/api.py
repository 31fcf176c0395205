"""The Python API in the robot's units: maps in, positions in world metres, lengths in
metres, times in seconds; cells only where a name says so (``..._cells``).

    >>> import flbbinn
    >>> m = flbbinn.load_map("map.yaml")                               # doctest: +SKIP
    >>> fm = flbbinn.learn(m, robot_radius_m=0.3, missions=8)          # doctest: +SKIP
    >>> p = fm.plan((-3.2, 1.1), (2.0, 4.0))                           # doctest: +SKIP
    >>> p.path_m, p.length_m, p.planning_time_s                        # doctest: +SKIP

A `FeatureMap` pickles (as its feature-map file, the neurons and the map), prints what it
is, and saves and loads the files ``flbbinn learn`` writes.
"""

from __future__ import annotations

import math
import numbers
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace
from typing import Any, Literal, TypeVar, Union, cast, overload

import numpy as np
import numpy.typing as npt

from . import _core, featuremap, results, sim, spacing
from .bench.validate import segment_hits
from .errors import (
    CancelledError,
    GoalOccupiedError,
    GoalOutsideMapError,
    NoPathError,
    ParameterError,
    PlanTimeoutError,
    StartOccupiedError,
    StartOutsideMapError,
)
from .maps import OccupancyMap, planning_blocked
from .scenario import Scenario, rules_of

Point = tuple[float, float]
#: a point as callers give one: a tuple, a list or an array of two numbers (x, y), m
PointLike = Union[Sequence[float], "npt.NDArray[np.floating[Any]]"]
#: how a plan was made: over the feature matrix, or BINN's climb where it had no way
Method = Literal["flbbinn", "binn"]
_Msg = TypeVar("_Msg")


def poses_facing_next(path_m, goal_yaw: float | None = None) -> np.ndarray:
    """Waypoints (n, 2) in metres as poses, an (n, 3) array of x, y and yaw: each facing
    the next waypoint, the last keeping the last heading, or turned to `goal_yaw` (rad)
    where given."""
    p = np.asarray(path_m, dtype=float).reshape(-1, 2)
    yaw = np.zeros(len(p))
    if len(p) > 1:
        d = np.diff(p, axis=0)
        yaw[:-1] = np.arctan2(d[:, 1], d[:, 0])
        yaw[-1] = yaw[-2]
    if goal_yaw is not None and len(p):
        yaw[-1] = goal_yaw
    return np.column_stack([p, yaw])


@dataclass(frozen=True)
class Plan:
    """A planned path. `path_m`: the waypoints, an (n, 2) array of world metres, from
    exactly the requested start to exactly the requested goal; `length_m`;
    `planning_time_s` (the plan's own wall time); `method`: ``flbbinn`` (Algorithm 3
    over the feature matrix) or ``binn`` (the goal's field climbed where the matrix had
    no way, string-pulled); the feature neurons it went through (their ids) and how many
    corners; `fallback` says why it fell back (None when it did not); `path_cells` the
    cells of the plan on the feature map's own grid (``FeatureMap.map``, the known part
    of the map it was learned on), the ends' cells at either end: `path_m` starts and
    ends at the requested points instead of their centres; `goal_yaw` the heading asked
    for at the goal (rad), None for none."""

    path_m: npt.NDArray[np.float64]
    length_m: float
    planning_time_s: float
    method: Method
    feature_neurons: list[int]
    corners: int
    fallback: str | None
    path_cells: list[tuple[int, int]]
    goal_yaw: float | None = None

    def poses(self) -> npt.NDArray[np.float64]:
        """The waypoints as poses in the map frame, an (n, 3) array of x (m), y (m) and
        yaw (rad): each pose faces the next waypoint, the last keeps the last heading or
        takes `goal_yaw` (as a Nav2 planner returns them)."""
        return poses_facing_next(self.path_m, self.goal_yaw)

    @overload
    def to_nav_path(self, msg: None = None, frame_id: str = "map") -> SimpleNamespace: ...
    @overload
    def to_nav_path(self, msg: _Msg, frame_id: str = "map") -> _Msg: ...
    def to_nav_path(self, msg: Any = None, frame_id: str = "map") -> Any:
        """The plan as a ``nav_msgs/Path``: fills `msg` (e.g. rclpy's ``Path()``, whose
        ``poses`` list takes namespaces with the PoseStamped fields) and returns it, or
        returns a namespace with its fields; orientations are yaw quaternions."""
        NS = SimpleNamespace
        if msg is None:
            msg = NS(header=NS(frame_id=frame_id), poses=[])
        msg.header.frame_id = frame_id
        msg.poses = [
            NS(
                header=NS(frame_id=frame_id),
                pose=NS(position=NS(x=float(x), y=float(y), z=0.0), orientation=NS(x=0.0, y=0.0, z=float(np.sin(t / 2)), w=float(np.cos(t / 2)))),
            )
            for x, y, t in self.poses()
        ]
        return msg

    def __repr__(self) -> str:
        return f"Plan({len(self.path_m)} waypoints, {self.length_m:.2f} m by {self.method}, {self.planning_time_s * 1e3:.2f} ms)"


class FeatureMap:
    """A feature map learned on an `OccupancyMap` for a robot of `robot_radius_m`: the
    feature neurons and matrix (``core``, the native `flbbinn._core.FeatureMap`), the map,
    and the safety landscape's parameters it was learned with."""

    def __init__(
        self,
        core: _core.FeatureMap,
        grid: OccupancyMap,
        robot_radius_m: float,
        landscape_parameters: dict,
        neuron_step: int = 1,
        whole_map: OccupancyMap | None = None,
    ):
        if not isinstance(core, _core.FeatureMap):
            raise ParameterError(f"FeatureMap: core must be a flbbinn._core.FeatureMap (flbbinn.learn makes one), not {type(core).__name__}")
        if not isinstance(grid, OccupancyMap):
            raise ParameterError(f"FeatureMap: grid must be an OccupancyMap, not {type(grid).__name__}")
        self.core = core
        #: the grid it was learned on: the known part of `whole_map` (`OccupancyMap.known_part`)
        self.map = grid
        #: the map it was given, unknown border and all: where a plan's ends are checked
        self.whole_map = whole_map if whole_map is not None else grid
        self.robot_radius_m = float(robot_radius_m)
        self.landscape_parameters = dict(landscape_parameters)
        #: map cells a neuron's side stands for (`flbbinn.spacing`; 1: a neuron a cell)
        self.neuron_step = int(neuron_step)
        self._blocked = planning_blocked(grid, self.robot_radius_m)
        self._neurons = spacing.coarsen(self._blocked, self.neuron_step)
        # where a plan over the neurons may not end (their safety ring), kept for every plan
        self._ring = np.asarray(core.landscape()) < 0 if self.neuron_step > 1 else None
        self._kept_no_cross: np.ndarray | None = None
        self._kept_parts: np.ndarray | None = None

    @property
    def spacing_m(self) -> float:
        """The neurons' spacing (m)."""
        return self.neuron_step * self.map.resolution_m

    @property
    def neural_grid(self) -> np.ndarray:
        """The neurons' grid, (height, width) booleans, True where a neuron is blocked
        (any map cell it stands for is, `spacing.coarsen`); the map's planning grid when
        the neurons are its cells."""
        return self._neurons

    @property
    def rules(self) -> str:
        """``paper`` when every addition of ours is off, else ``flbbinn``."""
        return rules_of(self.core.params)

    @property
    def representativeness(self) -> float:
        """R_rep, equation (17)."""
        return self.core.representativeness()

    @property
    def neurons_m(self) -> np.ndarray:
        """Where the feature neurons are: the centres of the map cells that stand for them
        (`spacing.neuron_cell`), a (k, 2) array of world metres."""
        k = self.neuron_step
        return np.array([self.map.cell_center(*spacing.neuron_cell((i, j), k)) for _, i, j in self.core.neurons], dtype=float).reshape(-1, 2)

    def plan(self, start_m: PointLike, goal_m: PointLike, corners: bool | None = None, goal_yaw: float | None = None) -> Plan:
        """A path from `start_m` to `goal_m` (world metres), as the robots plan one: over
        the feature matrix, and where it has no way by BINN's climb. It starts exactly
        at `start_m` and ends exactly at `goal_m`: the first and last waypoints are the
        points themselves where the segment to the next waypoint is clear, else a short
        stub joins each point to its own cell's centre. Nav2's failures as typed errors,
        the point in metres: `StartOutsideMapError`, `StartOccupiedError` (the robot
        does not fit there), `GoalOutsideMapError`, `GoalOccupiedError` (subclasses of
        `StartBlockedError` / `GoalBlockedError`), `NoPathError`; each has Nav2's
        ComputePathToPose code as ``NAV2_ERROR_CODE``. `corners` (unset: as learned, on
        under our rules) has the free space's convex corners join the planning graph
        (ours, our default; never longer than the 8-connected
        optimum). `goal_yaw` (rad), where given, is the last pose's heading."""
        ends = []
        points = []
        for what, p, outside, occupied in (
            ("start", start_m, StartOutsideMapError, StartOccupiedError),
            ("goal", goal_m, GoalOutsideMapError, GoalOccupiedError),
        ):
            x, y = (float(v) for v in p)
            if not (math.isfinite(x) and math.isfinite(y)):
                raise outside(f"{what} ({x}, {y}): both coordinates must be finite numbers (m)")
            i, j = self.map.world_to_cell(x, y)
            if not self.whole_map.contains_cell(*self.whole_map.world_to_cell(x, y)):
                x0, x1, y0, y1 = self.whole_map.extent_m()
                raise outside(f"{what} ({x:g}, {y:g}) m is off the map (x {x0:g} to {x1:g} m, y {y0:g} to {y1:g} m)")
            if not self.map.contains_cell(i, j) or self._blocked[j, i]:
                why = self.whole_map.why_blocked(*self.whole_map.world_to_cell(x, y), self.robot_radius_m)
                raise occupied(f"{what} ({x:g}, {y:g}) m is {why}")
            ends.append((i, j))
            points.append((x, y))
        if goal_yaw is not None and not math.isfinite(float(goal_yaw)):
            raise ParameterError(f"goal_yaw = {goal_yaw!r}: must be a finite angle (rad)")
        # ends in parts of the map no way joins: told at once (no field is solved to find it)
        parts = self._parts()
        (si, sj), (gi, gj) = ends
        if parts[sj, si] != parts[gj, gi]:
            raise NoPathError(
                f"no way from the start ({points[0][0]:g}, {points[0][1]:g}) m to the goal ({points[1][0]:g}, {points[1][1]:g}) m: "
                f"they lie in parts of the map no way joins for a robot of radius {self.robot_radius_m:g} m"
            )
        if corners is not None and corners != self.core.plans_use_corners():
            self.core.set_corners(corners)
        cp = featuremap.plan_or_climb(self.core, self._blocked, ends[0], ends[1], self.neuron_step, self._neurons, self._ring)
        path = self._exact_ends([self.map.cell_center(i, j) for i, j in cp.waypoints], points[0], points[1], ends)
        length = float(np.hypot(*np.diff(path, axis=0).T).sum()) if len(path) > 1 else 0.0
        yaw = None if goal_yaw is None else float(goal_yaw)
        return Plan(path, length, cp.planning_time_s, cast(Method, cp.method), list(cp.via), cp.corners, cp.fallback, list(cp.waypoints), yaw)

    def _parts(self) -> np.ndarray:
        """The connected parts of the planning grid's free cells, labelled (kept): a
        robot steps to a diagonal cell only when both cells beside the step are free, so
        two cells are joined exactly when 4-connected."""
        if self._kept_parts is None:
            self._kept_parts = np.asarray(_core.grid_parts(np.ascontiguousarray(self._blocked)))
        return self._kept_parts

    def _no_cross(self) -> np.ndarray:
        """The cells a plan may not cross: blocked on the planning grid, or (neurons a
        cell apart) in the safety ring. Kept under our rules, whose landscape is fixed;
        the paper's aims its landscape at each goal, so it is read after each plan."""
        if self.neuron_step != 1:
            return self._blocked
        if self._kept_no_cross is not None:
            return self._kept_no_cross
        out = self._blocked | (np.asarray(self.core.landscape()) < 0)
        if self.core.params.safety_landscape:
            self._kept_no_cross = out
        return out

    def _exact_ends(self, centres: list, start: Point, goal: Point, cells: list[tuple[int, int]]) -> np.ndarray:
        """The plan's waypoints (cell centres, m) from exactly `start` to exactly `goal`:
        an end takes the place of its cell's centre where the segment from it to the next
        waypoint touches no cell the plan may not cross (blocked on the planning grid, or
        in the safety ring, its own cell apart), else joins the centre by a stub inside
        its own cell."""
        check = self._no_cross()
        m = self.map

        def grid(p: Point) -> tuple[float, float]:
            gx, gy = m.world_to_grid(*p)
            return gx - 0.5, gy - 0.5

        def clear(a: Point, b: Point) -> bool:
            return segment_hits(check, grid(a), grid(b), cells) is None

        seq: list[Point] = [(float(c[0]), float(c[1])) for c in centres]
        # the start's cell centre goes where the start sees the next waypoint, then the
        # goal's where the waypoint before it sees the goal
        if len(seq) >= 2 and clear(start, seq[1]):
            seq.pop(0)
        if clear(seq[-2] if len(seq) >= 2 else start, goal):
            seq.pop()
        # an end within a micrometre of its cell's centre takes its place (no stub that
        # short: a resolution read in single precision moves the centres by that much)
        if seq and math.dist(seq[0], start) < 1e-6:
            seq.pop(0)
        if seq and math.dist(seq[-1], goal) < 1e-6:
            seq.pop()
        out = [start, *seq, goal]
        if math.dist(start, goal) < 1e-6 and not seq:
            out = [start]
        return np.array(out, dtype=float).reshape(-1, 2)

    def save(self, path: str | os.PathLike) -> Path:
        """Writes the feature-map file (``flbbinn/feature-map`` v1), whole or not at all."""
        return featuremap.save(path, self.core, self.map, self.robot_radius_m, self.landscape_parameters, self.neuron_step)

    @classmethod
    def load(cls, path: str | os.PathLike, grid: OccupancyMap) -> FeatureMap:
        """A feature-map file learned on `grid` (refused, with its place, otherwise)."""
        if not isinstance(grid, OccupancyMap):
            raise ParameterError(f"FeatureMap.load: grid must be an OccupancyMap (flbbinn.load_map), not {type(grid).__name__}")
        known = grid.known_part()
        core, doc = featuremap.load(path, known)
        return cls(core, known, float(doc["robot_radius_m"]), doc["landscape_parameters"], int(doc.get("neuron_step", 1)), grid)

    def __getstate__(self) -> dict:
        doc = featuremap.document(self.core, self.map, self.robot_radius_m, self.landscape_parameters, self.neuron_step)
        return {"document": doc, "map": self.map, "whole_map": self.whole_map}

    def __setstate__(self, state: dict) -> None:
        grid = state["map"]
        doc = state["document"]
        core = featuremap.from_document(doc, grid, "<pickle>")
        whole = state.get("whole_map", grid)
        self.__init__(core, grid, doc["robot_radius_m"], doc["landscape_parameters"], doc.get("neuron_step", 1), whole)  # type: ignore[misc]

    def __repr__(self) -> str:
        m = self.map
        return (
            f"FeatureMap({len(self.core.neurons)} neurons, R_rep {self.representativeness:.3f}, rules {self.rules}, "
            f"robot {self.robot_radius_m:g} m, on {m.source} {m.width}x{m.height} at {m.resolution_m:g} m, "
            f"neurons {self.spacing_m:g} m apart)"
        )


def landscape_parameters(resolution_m: float, clearance_m: float = 0.1, sigma: float | None = None) -> dict:
    """The safety landscape's parameters of a learned map: ring `clearance_m` metres
    wide on cells of `resolution_m` (`featuremap.sigma_for`), or at `sigma` itself."""
    return {**featuremap.DEFAULT_FIELD, "sigma": sigma if sigma is not None else featuremap.sigma_for(resolution_m, clearance_m)}


def learn(
    grid: OccupancyMap,
    robot_radius_m: float = 0.3,
    missions: int | None = None,
    seed: int = 0,
    clearance_m: float = 0.1,
    rules: str = "flbbinn",
    progress: Callable[[int, int, int, float], None] | None = None,
    sigma: float | None = None,
    timeout_s: float | None = None,
    cancel: Any = None,
    spacing_m: float | None = None,
) -> FeatureMap:
    """Learns a feature map on `grid` from `missions` seeded random BINN missions (unset:
    `default_missions(rules)`, 2 under ours, whose plans through the free space's corners
    do not depend on how much the missions covered, 8 under the paper's) for a
    robot of `robot_radius_m` (m), its safety ring `clearance_m` (m) beyond the radius
    (the same at every resolution; or the ring's threshold `sigma` itself), by our rules
    or (``rules="paper"``) the paper's. `progress(mission, missions, neurons, r_rep)`
    after each mission. `timeout_s`: a time budget (wall seconds), `PlanTimeoutError`
    (Nav2's TIMEOUT, 307) when it runs out; `cancel`: a `threading.Event` (anything with
    ``is_set()``), `CancelledError` once it is set.

    The neurons stand `spacing_m` apart (rounded down to whole map cells, at least one:
    0 is one neuron a map cell;
    default a third of the robot's radius, `spacing.default_spacing_m`: 0.1 m for a
    0.3 m robot), each blocked when any map cell it stands for is; plans are checked on
    the map's own cells (`flbbinn.spacing`)."""
    if not isinstance(grid, OccupancyMap):
        raise ParameterError(f"learn: map must be an OccupancyMap (flbbinn.load_map), not {type(grid).__name__}")
    # unknown border rows and columns a user could crop away change nothing
    whole, grid = grid, grid.known_part()
    if rules not in ("flbbinn", "paper", "printed"):
        raise ParameterError(f"learn: rules = {rules!r}: must be 'flbbinn', 'paper' or 'printed'")
    missions = _whole("learn", "missions", default_missions(rules) if missions is None else missions, 1, MAX_MISSIONS)
    seed = _whole("learn", "seed", seed, 0, 2**64 - 1)
    robot_radius_m = _real("learn", "robot_radius_m", robot_radius_m, 0.0, 1e3)
    clearance_m = _real("learn", "clearance_m", clearance_m, 0.0, 1e3)
    if spacing_m is not None:
        spacing_m = _real("learn", "spacing_m", spacing_m, 0.0, 1e6, "(m; below a map cell, a neuron a cell)")
    if sigma is not None:
        sigma = _real("learn", "sigma", sigma, -1e6, 0.0)
    _check_cancel("learn", cancel)
    step = spacing.neuron_step(grid.resolution_m, robot_radius_m, spacing_m)
    # with neurons coarser than the map's cells, they learn on their own grid, built from
    # the map's planning grid (the obstacles grown at the map's resolution): radius 0 there
    on, radius = (grid, robot_radius_m) if step == 1 else (spacing.neural_map(grid, planning_blocked(grid, robot_radius_m), step), 0.0)
    field = landscape_parameters(on.resolution_m, clearance_m, sigma)
    core = featuremap.learn_random(
        on,
        radius,
        missions,
        seed,
        field=field,
        features=_core.FeatureParams.paper() if rules == "paper" else _core.FeatureParams.printed() if rules == "printed" else None,
        progress=progress,
        deadline=_deadline(timeout_s),
        cancel=cancel,
    )
    return FeatureMap(core, grid, robot_radius_m, field, step, whole)


def default_missions(rules: str = "flbbinn") -> int:
    """Learning missions when none are asked for: 2 under our rules (with the corners in
    the planning graph a plan's length no longer depends on the missions' coverage:
    docs/benchmarks/query.md), 8 under the paper's, whose plans use the neurons alone."""
    return 2 if rules == "flbbinn" else 8


#: the most learning missions asked for at once
MAX_MISSIONS = 100_000


def _whole(fn: str, name: str, v: Any, lo: int, hi: int) -> int:
    """`v` as a whole number in lo..=hi (any integer type, numpy's too; not a bool), or a
    `ParameterError` naming it."""
    if isinstance(v, bool) or not isinstance(v, numbers.Integral) or not lo <= int(v) <= hi:
        raise ParameterError(f"{fn}: {name} = {v!r}: must be a whole number from {lo} to {hi}")
    return int(v)


def _real(fn: str, name: str, v: Any, lo: float, hi: float, unit: str = "") -> float:
    """`v` as a finite number in lo..=hi (not a bool), or a `ParameterError` naming it."""
    if isinstance(v, bool) or not isinstance(v, numbers.Real) or not (math.isfinite(float(v)) and lo <= float(v) <= hi):
        raise ParameterError(f"{fn}: {name} = {v!r}: must be a finite number from {lo:g} to {hi:g}" + (f" {unit}" if unit else ""))
    return float(v)


def _check_cancel(fn: str, cancel: Any) -> None:
    """`cancel` is None or has a callable ``is_set`` (a `threading.Event`)."""
    if cancel is not None and not callable(getattr(cancel, "is_set", None)):
        raise ParameterError(f"{fn}: cancel = {cancel!r}: must be a threading.Event (anything with is_set()) or None")


def _deadline(timeout_s: float | None) -> float | None:
    """The `time.monotonic()` instant a budget of `timeout_s` seconds from now ends."""
    if timeout_s is None:
        return None
    if not (isinstance(timeout_s, (int, float)) and math.isfinite(timeout_s) and timeout_s > 0):
        raise ParameterError(f"timeout_s = {timeout_s!r}: must be a number of seconds > 0")
    return time.monotonic() + float(timeout_s)


def plan(
    map_or_feature_map: OccupancyMap | FeatureMap,
    start_m: PointLike,
    goal_m: PointLike,
    corners: bool | None = None,
    timeout_s: float | None = None,
    cancel: Any = None,
    goal_yaw: float | None = None,
    *,
    robot_radius_m: float | None = None,
    missions: int | None = None,
    seed: int | None = None,
    clearance_m: float | None = None,
    rules: Literal["flbbinn", "paper", "printed"] | None = None,
    sigma: float | None = None,
    spacing_m: float | None = None,
    progress: Callable[[int, int, int, float], None] | None = None,
) -> Plan:
    """A path from `start_m` to `goal_m` (world metres) on a `FeatureMap`, or on an
    `OccupancyMap` after learning one (`learn`'s options, `robot_radius_m` to
    `progress`, apply, unset ones taking `learn`'s defaults; given with a `FeatureMap`,
    which plans as it was learned, they are a `ParameterError`).
    `timeout_s` (wall seconds) bounds the learning and the plan together:
    `PlanTimeoutError` (Nav2's TIMEOUT) when it runs out first; `cancel` (a
    `threading.Event`) stops it with `CancelledError`; `goal_yaw` (rad) is the last
    pose's heading."""
    deadline = _deadline(timeout_s)
    _check_cancel("plan", cancel)
    given_options = {
        "robot_radius_m": robot_radius_m,
        "missions": missions,
        "seed": seed,
        "clearance_m": clearance_m,
        "rules": rules,
        "sigma": sigma,
        "spacing_m": spacing_m,
        "progress": progress,
    }
    learn_options: dict[str, Any] = {k: v for k, v in given_options.items() if v is not None}
    if isinstance(map_or_feature_map, FeatureMap):
        fm = map_or_feature_map
        if learn_options:
            # a feature map plans as it was learned: options that would change it are refused
            given = ", ".join(f"{k} = {v!r}" for k, v in sorted(learn_options.items()))
            raise ParameterError(
                f"plan: {given}: options for learning, but a learned FeatureMap was given ({fm!r}); learn a new one with them, or leave them out"
            )
    else:
        left = None if deadline is None else max(deadline - time.monotonic(), 1e-9)
        fm = learn(map_or_feature_map, timeout_s=left, cancel=cancel, **learn_options)
    if cancel is not None and cancel.is_set():
        raise CancelledError("the plan was cancelled")
    if deadline is not None and time.monotonic() >= deadline:
        raise PlanTimeoutError(f"the time budget of {timeout_s:g} s ran out before planning")
    return fm.plan(start_m, goal_m, corners=corners, goal_yaw=goal_yaw)


@dataclass(frozen=True)
class RobotResult:
    """One robot of a run: its `trajectory` an (n, 3) array of time (s), x (m), y (m) at
    every control period; the targets it rescued (indices, in order), `path_length_m`,
    `mission_time_s` (its last rescue), `idle_time_s`, `stalls`, `failed_at_s` (None:
    it did not break down)."""

    name: str
    trajectory: np.ndarray
    rescued: list[int]
    path_length_m: float
    mission_time_s: float
    idle_time_s: float
    stalls: int
    failed_at_s: float | None


@dataclass(frozen=True)
class TargetResult:
    """One target of a run: `position_m`, who rescued it and when (None: nobody), and
    why not (`unrescued`: ``unreachable``, ``time_limit``, ...)."""

    index: int
    position_m: tuple[float, float]
    rescued_by: int | None
    time_s: float | None
    unrescued: str | None


class RunResult:
    """What `flbbinn.run` gives: a run's results typed, in metres and seconds, over its
    results document (``flbbinn.results``, schema ``flbbinn/results``), which
    `to_dict()` returns and `save()` writes as results.json. Indexing reads the document
    (``r["totals"]``), as code written for the dict did."""

    def __init__(self, doc: dict):
        self._doc = doc
        t = doc["totals"]
        self.success: bool = bool(t["success"])
        self.end_reason: str = t["end_reason"]
        self.end_time_s: float = float(t["end_time_s"])
        #: the time of the last rescue (None when nothing was rescued)
        self.mission_time_s: float | None = t["mission_time_s"]
        self.rescued: int = int(t["rescued"])
        self.path_length_m: float = float(t["path_length_m"])
        self.collisions: int = int(t["collisions"])
        self.robots = [
            RobotResult(
                name=r["name"],
                trajectory=np.asarray(r["trajectory"], dtype=float).reshape(-1, 3),
                rescued=[int(x["target"]) for x in r["rescued"]],
                path_length_m=float(r["path_length_m"]),
                mission_time_s=float(r["mission_time_s"]),
                idle_time_s=float(r["idle_time_s"]),
                stalls=int(r["stalls"]),
                failed_at_s=r["failed_at_s"],
            )
            for r in doc["robots"]
        ]
        self.targets = [
            TargetResult(index=g["index"], position_m=tuple(g["position_m"]), rescued_by=g["rescued_by"], time_s=g["time_s"], unrescued=g.get("unrescued"))
            for g in doc["targets"]
        ]
        #: every event, as results.json holds it (time_s, kind, robot, target, detail, ...)
        self.events: list[dict] = doc["events"]
        self.deadlocks: list[dict] = doc.get("deadlocks", [])
        self.livelocks: list[dict] = doc.get("livelocks", [])

    def to_dict(self) -> dict:
        """The results document (the same object: edits show in the result)."""
        return self._doc

    def save(self, path: str | os.PathLike) -> Path:
        """Writes results.json (atomically) to `path`."""
        return results.write(path, self._doc)

    def __getitem__(self, key: str):
        return self._doc[key]

    def __eq__(self, other: object) -> bool:
        return isinstance(other, RunResult) and self._doc == other._doc

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        span = f"{self.mission_time_s:.1f} s" if self.mission_time_s is not None else "-"
        return (
            f"RunResult({self._doc['scenario'].get('name', '?')}: {self.rescued}/{len(self.targets)} rescued, makespan {span}, "
            f"{self.path_length_m:.1f} m driven, {self.collisions} collisions, {self.end_reason})"
        )


def run(scenario: Scenario, progress: Callable[[float, float, int, int], object] | None = None) -> RunResult:
    """Runs a scenario (`flbbinn.load_scenario`); `progress(time_s, max_time_s, rescued,
    targets)` about once a simulated second (returning False cancels it)."""
    if not isinstance(scenario, Scenario):
        hint = " (flbbinn.load_scenario loads one by file or bundled name)" if isinstance(scenario, (str, os.PathLike)) else ""
        raise ParameterError(f"run: scenario must be a Scenario, not {type(scenario).__name__}{hint}")
    if progress is not None and not callable(progress):
        raise ParameterError(f"run: progress = {progress!r}: must be callable or None")
    return RunResult(sim.run(scenario, progress))
