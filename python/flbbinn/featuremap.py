"""Feature maps on disk: JSON, schema ``flbbinn/feature-map`` version 1.

A file holds the map it was learned on (size, resolution, origin and a SHA-256 of the
planning grid), the robot radius, the safety-landscape parameters, the channel
thresholds, the feature neurons (cells and world positions) and, for reading, the
feature matrix in metres and R_rep. Loading rebuilds the matrix and the representation
from the neurons, so a file whose neuron list was edited by hand loads as edited.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from . import _core, spacing
from ._io import atomic_write_bytes, available_memory_bytes, read_input
from .bench.validate import segment_hits
from .errors import (
    CancelledError,
    FlbbinnError,
    GoalBlockedError,
    IncompleteError,
    LoopDoesNotTerminateError,
    MapError,
    MapTooLargeError,
    NoPathError,
    ParameterError,
    PlanningError,
    PlanTimeoutError,
    StartBlockedError,
)
from .maps import OccupancyMap, planning_blocked
from .scenario import PAPER_RULES, Parameters, feature_params_dict, rules_of

SCHEMA = "flbbinn/feature-map"
VERSION = 1

DEFAULT_FIELD = {"A": 10.0, "beta": 1.0, "sigma": -0.5}
DEFAULT_FEATURES = {"th_theta_deg": 30.0, "th1": 3.0, "th2": 5.0}


#: sigma of the safety landscape for a ring of 0, 1 and 2 cells (beta = 1, A = 10:
#: docs/design.md measures the rings); a wider ring is not on offer.
SIGMA_FOR_RING = {0: -1.5, 1: -0.5, 2: -0.1}


def sigma_for(resolution_m: float, clearance_m: float) -> float:
    """The sigma whose safety ring is closest to `clearance_m` metres on cells of
    `resolution_m` (0 to 2 cells): the same clearance at every resolution, so a door the
    robot fits through on a coarse grid is not closed by a ring a cell wide."""
    if not (math.isfinite(clearance_m) and clearance_m >= 0):
        raise ParameterError(f"clearance_m = {clearance_m}: must be a finite number >= 0")
    return SIGMA_FOR_RING[min(2, round(clearance_m / resolution_m))]


def binn_path(blocked: np.ndarray, start: tuple[int, int], goal: tuple[int, int], rules: str = "flbbinn") -> list[tuple[int, int]] | None:
    """Plain BINN on a planning grid (`blocked`, obstacles grown by the robot): the
    goal's field at its steady state (the default parameters under `rules`: A = 10,
    corners sealed under ours), climbed from `start` by the command-neuron rule; None
    when the climb stalls."""
    f = _core.Field(np.ascontiguousarray(blocked), Parameters().to_core(rules))
    f.set_targets([goal])
    f.solve_steady(1e-12, 100_000)
    path, reached = f.climb(start)
    return path if reached else None


@dataclass(frozen=True)
class CellPlan:
    """A plan on a planning grid, in its cells: the waypoints, the feature neurons it
    went through, its length (cells), how it was made (``flbbinn``: Algorithm 3 over the
    feature matrix; ``binn``: the goal's field climbed where the matrix had no way),
    the corners it used, why it fell back (None when it did not) and the wall time the
    plan took (s)."""

    waypoints: list[tuple[int, int]]
    via: list[int]
    length: float
    method: str
    corners: int
    fallback: str | None
    planning_time_s: float


def plan_or_climb(
    fmap: _core.FeatureMap,
    blocked: np.ndarray,
    start: tuple[int, int],
    goal: tuple[int, int],
    step: int = 1,
    neurons: np.ndarray | None = None,
    ring: np.ndarray | None = None,
) -> CellPlan:
    """Plans as the robots do: over the feature matrix (Algorithm 3), and where it has no
    way (or an end lies in its safety ring, where the robot still fits) by BINN's climb
    of the goal's field on `blocked`, the map's planning grid. `NoPathError` when the
    climb stalls too; other `PlanningError`s as the matrix raises them.

    With neurons `step` map cells apart (`spacing`; `fmap` learned on the neural grid
    `neurons`, `spacing.coarsen(blocked, step)`; `ring` its safety ring, activity < 0,
    computed from `fmap` when not given), the plan is made over the neural grid,
    its ends joined to the user's cells, and checked on `blocked`'s own cells; where it
    fails that check, or the neural grid has no way, BINN climbs the goal's field on
    `blocked` (the map's own cells). The waypoints are map cells either way."""
    if step == 1:
        return _plan_or_climb_cells(fmap, blocked, start, goal)
    t0 = time.perf_counter()
    grid = spacing.coarsen(blocked, step) if neurons is None else neurons
    # the ends join neurons outside the safety ring (activity < 0), where plans may end
    ring = np.asarray(fmap.landscape()) < 0 if ring is None else ring
    ends = [spacing.join_end(blocked, grid, c, step, avoid=ring) for c in (start, goal)]
    if ends[0] is None or ends[1] is None:
        why = f"the {'start' if ends[0] is None else 'goal'} sees no free neuron near it"
    else:
        try:
            cp = _plan_or_climb_cells(fmap, grid, ends[0], ends[1])
        except NoPathError as e:
            why = f"no way over the neurons ({e})"
        else:
            wps = spacing.on_map_cells(cp.waypoints, start, goal, step)
            if spacing.valid_on_map(blocked, start, goal, wps):
                return CellPlan(wps, cp.via, _length(wps), cp.method, cp.corners, cp.fallback, time.perf_counter() - t0)
            why = "the neurons' plan meets a blocked map cell"
    return _climbed(fmap, blocked, start, goal, why, "BINN's climb on the map's cells stalled", t0)


def _length(cells: list[tuple[int, int]]) -> float:
    """A path's length in cells."""
    return float(sum(math.dist(a, b) for a, b in zip(cells, cells[1:])))


def _climbed(fmap: _core.FeatureMap, blocked: np.ndarray, start: tuple[int, int], goal: tuple[int, int], why: str, stalled: str, t0: float) -> CellPlan:
    """The fallback of `plan_or_climb`: BINN's climb on `blocked`, made because `why`,
    string-pulled; `NoPathError` saying `why` and `stalled` when the climb stalls too."""
    climbed = binn_path(blocked, start, goal, rules_of(fmap.params))
    if climbed is None:
        raise NoPathError(f"{why}; and {stalled}: no path")
    land = np.asarray(fmap.landscape())
    # where a pulled segment may not go: the obstacles, and on the map's own cells the
    # ring (its margin keeps a robot's radius off the corners); elsewhere the cells
    # beside an obstacle, which hold that margin
    ring = land < 0 if land.shape == blocked.shape else _beside(blocked)
    pulled = pull_string(climbed, blocked | ring)
    return CellPlan(pulled, [], _length(pulled), "binn", 0, why, time.perf_counter() - t0)


def _beside(blocked: np.ndarray) -> np.ndarray:
    """The free cells beside a blocked one or the map's edge (8-neighbours)."""
    pad = np.pad(blocked, 1, constant_values=True)
    h, w = blocked.shape
    near = np.zeros_like(blocked)
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            near |= pad[1 + dy : 1 + dy + h, 1 + dx : 1 + dx + w]
    return near & ~blocked


#: how many of the next cells string pulling tries to reach from each kept one
PULL_AHEAD = 32


def pull_string(cells: list[tuple[int, int]], avoid: np.ndarray) -> list[tuple[int, int]]:
    """A grid way (8-connected moves) string-pulled: from each kept cell, a jump to the
    farthest of the next `PULL_AHEAD` whose segment touches no cell of `avoid` (a move
    to the next cell is always kept: it is the way's own step). Never longer."""
    if len(cells) < 3:
        return list(cells)
    kept = [0]
    at = 0
    while at + 1 < len(cells):
        nxt = at + 1
        for j in range(min(len(cells) - 1, at + PULL_AHEAD), at + 1, -1):
            if segment_hits(avoid, (float(cells[at][0]), float(cells[at][1])), (float(cells[j][0]), float(cells[j][1]))) is None:
                nxt = j
                break
        kept.append(nxt)
        at = nxt
    return [cells[k] for k in kept]


def fallback_reason(e: PlanningError) -> str:
    """Why the feature matrix gave no plan, in words with no unit (the cells of the
    core's own message would be wrong in a metres API)."""
    if isinstance(e, StartBlockedError):
        return "the start lies in the safety ring of an obstacle, where the robot fits but the feature graph keeps out"
    if isinstance(e, GoalBlockedError):
        return "the goal lies in the safety ring of an obstacle, where the robot fits but the feature graph keeps out"
    if isinstance(e, IncompleteError):
        return "the feature matrix is not established (R_rep < 1: by the paper's rules a robot climbs until it is)"
    if isinstance(e, LoopDoesNotTerminateError):
        return "Algorithm 3's loop as printed does not terminate (it starts where the cost is infinite)"
    return "no collision-free chain of feature neurons joins the start and the goal"


def _plan_or_climb_cells(fmap: _core.FeatureMap, blocked: np.ndarray, start: tuple[int, int], goal: tuple[int, int]) -> CellPlan:
    """`plan_or_climb` with a neuron a map cell."""
    t0 = time.perf_counter()
    try:
        info = fmap.plan_info((start[0], start[1]), (goal[0], goal[1]))
    except (NoPathError, StartBlockedError, GoalBlockedError) as e:
        why = f"{fallback_reason(e)} ({len(fmap.neurons)} feature neurons, R_rep {fmap.representativeness():.3f})"
    except PlanningError as e:
        raise type(e)(f"{e} ({len(fmap.neurons)} feature neurons, R_rep {fmap.representativeness():.3f})") from None
    else:
        wps = [(int(w[0]), int(w[1])) for w in info["waypoints"]]
        return CellPlan(wps, list(info["via"]), float(info["length"]), "flbbinn", int(info.get("corners", 0)), None, time.perf_counter() - t0)
    # outside the handler: the climb's own failure stands alone, as before
    return _climbed(fmap, blocked, start, goal, why, "BINN's climb stalled", t0)


def fingerprint(blocked: np.ndarray) -> str:
    """The SHA-256 of a blocked mask and its size: a feature-map file names the map it was learned on by it."""
    b = np.ascontiguousarray(blocked, dtype=np.uint8)
    return hashlib.sha256(f"{b.shape[1]}x{b.shape[0]}:".encode() + b.tobytes()).hexdigest()


def empty(grid: OccupancyMap, radius_m: float, field: dict | None = None, features: dict | _core.FeatureParams | None = None) -> _core.FeatureMap:
    """An empty feature map over a map's planning grid; `features` a `FeatureParams`, or a
    dict of its names over `DEFAULT_FEATURES`."""
    if not isinstance(features, _core.FeatureParams):
        features = {**DEFAULT_FEATURES, **(features or {})}
    return _core.FeatureMap(planning_blocked(grid, radius_m), {**DEFAULT_FIELD, **(field or {})}, features, margin=radius_m > 0)


def document(fmap: _core.FeatureMap, grid: OccupancyMap, radius_m: float, field: dict, step: int = 1) -> dict:
    """The feature-map file's document of `fmap`, learned on `grid` for a robot of
    `radius_m` with the landscape parameters `field` (with every feature parameter of
    `fmap` and the rules they make up: ``paper`` when every addition is off); with
    neurons `step` map cells apart, the neurons' cells are cells of the neural grid
    (`spacing`), their positions those of the map cells that stand for them
    (`spacing.neuron_cell`), and ``neuron_step`` says so."""
    blocked = planning_blocked(grid, radius_m)

    def centre(i: int, j: int) -> list[float]:
        return list(grid.cell_center(*spacing.neuron_cell((i, j), step)))

    doc = {
        "schema": SCHEMA,
        "version": VERSION,
        "map": {
            "source": grid.source,
            "width": grid.width,
            "height": grid.height,
            "resolution_m": grid.resolution_m,
            "origin_m": list(grid.origin_m),
            "planning_grid_sha256": fingerprint(blocked),
        },
        "robot_radius_m": radius_m,
        "neuron_step": step,
        "landscape_parameters": field,
        "rules": rules_of(fmap.params),
        "feature_parameters": feature_params_dict(fmap.params),
        "feature_neurons": [{"number": k + 1, "cell": [i, j], "position_m": centre(i, j)} for k, (_, i, j) in enumerate(fmap.neurons)],
        "feature_matrix_m": (fmap.matrix() * grid.resolution_m * step).tolist(),
        "representativeness": fmap.representativeness(),
    }
    return doc


def save(path: str | os.PathLike, fmap: _core.FeatureMap, grid: OccupancyMap, radius_m: float, field: dict, step: int = 1) -> Path:
    """Writes `document(...)` to `path` as JSON, whole or not at all."""
    doc = document(fmap, grid, radius_m, field, step)
    return atomic_write_bytes(path, (json.dumps(doc, indent=1) + "\n").encode())


class _File(BaseModel):
    """The parts of a feature-map file the loader reads, checked with their places."""

    model_config = ConfigDict(extra="allow")

    class _Map(BaseModel):
        model_config = ConfigDict(extra="allow")
        width: Annotated[int, Field(ge=1)]
        height: Annotated[int, Field(ge=1)]
        planning_grid_sha256: str
        source: str | None = None

    class _Neuron(BaseModel):
        model_config = ConfigDict(extra="allow")
        cell: tuple[Annotated[int, Field(ge=0, le=1 << 31)], Annotated[int, Field(ge=0, le=1 << 31)]]

    schema_: Literal["flbbinn/feature-map"] = Field(alias="schema")
    version: Literal[1]
    map: _Map
    robot_radius_m: Annotated[float, Field(ge=0, le=1e3, allow_inf_nan=False)]
    #: map cells a neuron's side stands for (1 in files from before neurons had a spacing)
    neuron_step: Annotated[int, Field(ge=1, le=1 << 16)] = 1
    landscape_parameters: dict[str, Any]
    feature_parameters: dict[str, Any]
    feature_neurons: list[_Neuron]


def peek_radius(path: str | os.PathLike) -> float:
    """The robot radius a feature-map file was learned for (its full check is `load`'s)."""
    try:
        r = json.loads(read_input(path, OSError)).get("robot_radius_m")
        return float(r) if isinstance(r, (int, float)) and not isinstance(r, bool) and math.isfinite(r) and 0 <= r <= 1e3 else 0.0
    except (OSError, json.JSONDecodeError, RecursionError, AttributeError):
        return 0.0


def load(path: str | os.PathLike, grid: OccupancyMap) -> tuple[_core.FeatureMap, dict]:
    """Loads a feature map for `grid`; returns (FeatureMap, the document). A file that is
    not one, or a value out of its range, is a `FlbbinnError` naming the file and the
    value's place (e.g. ``fm.json: feature_neurons[3].cell: ...``); the same neuron twice
    is kept once."""
    path = Path(path)
    text = read_input(path, FlbbinnError, "feature map")
    try:
        doc = json.loads(text)
    except (json.JSONDecodeError, RecursionError) as e:
        raise FlbbinnError(f"{path}: cannot read a feature map: {e}") from e
    return from_document(doc, grid, str(path)), doc


def from_document(doc: Any, grid: OccupancyMap, where: str) -> _core.FeatureMap:
    """The feature map a document (`document`, a file's contents) describes, on `grid`;
    errors name `where` and the value's place."""
    if not isinstance(doc, dict) or doc.get("schema") != SCHEMA or doc.get("version") != VERSION:
        raise FlbbinnError(f"{where}: not a {SCHEMA} version {VERSION} file")
    try:
        f = _File.model_validate(doc)
    except ValidationError as e:
        places = "; ".join(
            f"{'.'.join(str(x) if not isinstance(x, int) else f'[{x}]' for x in err['loc']).replace('.[', '[')}: {err['msg']}" for err in e.errors()
        )
        raise FlbbinnError(f"{where}: {places}") from None
    radius = f.robot_radius_m
    blocked = planning_blocked(grid, radius)
    if (f.map.width, f.map.height) != (grid.width, grid.height) or f.map.planning_grid_sha256 != fingerprint(blocked):
        raise MapError(f"{where}: the feature map was learned on another map ({f.map.width}x{f.map.height} {f.map.source}), not on {grid.source}")
    neurons = spacing.coarsen(blocked, f.neuron_step)
    hh, ww = neurons.shape
    seen: dict[tuple[int, int], None] = {}
    for k, n in enumerate(f.feature_neurons):
        c = (int(n.cell[0]), int(n.cell[1]))
        if not (0 <= c[0] < ww and 0 <= c[1] < hh):
            grid_name = f"{ww}x{hh} neural grid" if f.neuron_step > 1 else f"{grid.width}x{grid.height} map"
            raise FlbbinnError(f"{where}: feature_neurons[{k}].cell: {list(c)} is outside the {grid_name}")
        seen.setdefault(c)
    cells = list(seen)
    # the matrix of n neurons is rebuilt pair by pair: refused before it would not fit
    need = len(cells) ** 2 * PAIR_BYTES
    have = available_memory_bytes()
    if need > 0.8 * have:
        raise MapTooLargeError(
            f"{where}: feature_neurons: {len(cells)} neurons need about {need / 2**30:.1f} GiB to rebuild their matrix; "
            f"this process may use {have / 2**30:.1f} GiB (a learned map of this one has far fewer)"
        )
    # as learned: the ring's margin for a robot with a radius on the map's own cells
    # (`learn` on a coarser neural grid learns for a point, its plans checked on the map)
    margin = radius > 0 and f.neuron_step == 1
    try:
        return _core.FeatureMap.from_neurons(neurons, cells, f.landscape_parameters, f.feature_parameters, margin=margin)
    except (ParameterError, ValueError, TypeError) as e:
        key = str(e).split(" = ", 1)[0].strip()
        place = "landscape_parameters" if key in f.landscape_parameters else "feature_parameters" if key in f.feature_parameters else "parameters"
        raise FlbbinnError(f"{where}: {place}.{key}: {str(e).split(' = ', 1)[-1]}" if place != "parameters" else f"{where}: {e}") from None


#: bytes a pair of feature neurons costs while a set is rebuilt from its neurons
#: (measured: 270 MB at 2000 neurons, 75 MB at 500, on a 100 x 100 map)
PAIR_BYTES = 64


def largest_region(blocked: np.ndarray, rng: np.random.Generator, tries: int = 8) -> np.ndarray:
    """Mask of the largest 8-connected free region (no corner cutting) among those of up
    to `tries` seeded random free cells; stops early at one holding over half the free
    cells."""
    free = np.argwhere(~blocked)
    best = None
    for _ in range(tries):
        j, i = free[rng.integers(len(free))]
        reach = np.isfinite(_core.grid_distances(np.ascontiguousarray(blocked), [(int(i), int(j))]))
        if best is None or reach.sum() > best.sum():
            best = reach
        if best.sum() > 0.5 * len(free):
            break
    if best is None:
        raise MapError(f"largest_region: {tries} tries on a map with {len(free)} free cells")
    return best


#: The relative change per sweep at which the learning missions' steady solves stop:
#: robots climb the field, which needs the order of neighbouring activities, not
#: twelve digits (fields solved to it are climbed the same way as at 1e-12 in the
#: tests; about half the sweeps).
LEARNING_TOLERANCE = 1e-6


def learn_random(
    grid: OccupancyMap,
    radius_m: float,
    missions: int = 4,
    seed: int = 0,
    field: dict | None = None,
    features: dict | _core.FeatureParams | None = None,
    progress: Callable[[int, int, int, float], None] | None = None,
    deadline: float | None = None,
    cancel: Any = None,
) -> _core.FeatureMap:
    """Learns a feature map from `missions` seeded random plain-BINN missions: each puts
    two robots and four targets at random free cells of the largest free region. The
    missions run on converged fields (the steady state of each target's field), since
    on a large map waiting for activity to spread would dominate the learning time and
    change nothing the robots learn in a static world (solved to
    `LEARNING_TOLERANCE`). With the feature parameter `repair` (our addition, on by
    default, off in the paper's rules), the parts of the feature graph the trajectories
    left apart are then joined where the cells they represent touch, and detours of more
    than 1.5 x the way through touching cells are bridged (`FeatureMap.repair`).

    `deadline` (a `time.monotonic()` instant) stops the learning with
    `PlanTimeoutError` once passed, `cancel` (anything with ``is_set()``, such as a
    `threading.Event`) with `CancelledError` once set; both are looked at between
    missions and about once a simulated second within one."""
    rng = np.random.default_rng(seed)

    def stopped() -> None:
        if cancel is not None and cancel.is_set():
            raise CancelledError("learning the feature map was cancelled")
        if deadline is not None and time.monotonic() >= deadline:
            raise PlanTimeoutError("the time budget ran out while the feature map was being learned")

    def go_on(*_) -> bool:
        return not ((cancel is not None and cancel.is_set()) or (deadline is not None and time.monotonic() >= deadline))

    fmap = empty(grid, radius_m, field, features)
    blocked = planning_blocked(grid, radius_m)
    free = np.argwhere(~blocked)
    if len(free) == 0:
        raise MapError(f"{grid.source}: no free cell for a robot of radius {radius_m} m")
    cells = np.argwhere(largest_region(blocked, rng))
    # fields solved where read under our rules: the same missions, event for event
    time_model = _core.TimeModel(
        control_period_s=0.1,
        steady=True,
        steady_tolerance=LEARNING_TOLERANCE,
        steady_where_read=rules_of(fmap.params) == "flbbinn",
        max_time_s=20.0 * (grid.width + grid.height) * grid.resolution_m,
    )
    # the missions' fields: under the paper's rules the robots climb the landscape (7)
    # the checks read; under ours the default parameters (plain BINN)
    rules = rules_of(fmap.params)
    land = {**DEFAULT_FIELD, **(field or {})}
    mission = Parameters(**{k: v for k, v in land.items() if k in Parameters.model_fields}) if rules in PAPER_RULES else Parameters()
    config = _core.SimConfig(params=mission.to_core(rules), time=time_model)
    watched = deadline is not None or cancel is not None
    for k in range(missions):
        stopped()
        pick = cells[rng.choice(len(cells), size=6, replace=False)]
        pts = [grid.cell_center(int(i), int(j)) for j, i in pick]
        try:
            _core.simulate(
                np.ascontiguousarray(grid.blocked),
                grid.resolution_m,
                grid.origin_m,
                [_core.Robot(p, speed_mps=1.0, radius_m=radius_m) for p in pts[:2]],
                pts[2:],
                config,
                feature_map=fmap,
                progress=go_on if watched else None,
            )
        except CancelledError:
            stopped()
            raise
        if progress:
            progress(k + 1, missions, len(fmap.neurons), fmap.representativeness())
    stopped()
    fmap.repair()
    return fmap
