"""Scenario files: YAML, schema ``flbbinn/scenario`` version 1, read and checked once.

Every problem is reported with its place (``robots[1].start: (80, 3) is outside the
70x70 map``) and, where the file is known, its line. Positions are read in the frame
named by ``coordinates``:

* ``world``: metres in the map frame (ROS convention, origin = lower-left corner);
* ``cell``: 0-based cell indices (i, j), j counted up from the bottom row, meaning the
  cell's centre;
* ``cell1``: the paper's 1-based cells, (1, 1) the lower-left cell.

Rectangles in cell frames are inclusive cell ranges; in ``world`` they cover the cells
whose centres lie inside. Polygons cover the cells whose centres lie inside.
"""

from __future__ import annotations

import copy
import dataclasses
import difflib
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, ClassVar, Final, Literal

import numpy as np
import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from . import _core
from ._io import available_memory_bytes
from ._yaml import read_yaml
from .errors import MapError, MapTooLargeError, ParameterError, ScenarioError
from .maps import OCCUPIED, OccupancyMap, load_map, planning_blocked

SCHEMA: Final = "flbbinn/scenario"
VERSION = 1

Finite = Annotated[float, Field(allow_inf_nan=False)]
Point = tuple[Finite, Finite]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class GeneratorSpec(_Strict):
    """A seeded map of random axis-aligned rectangles inside a walled border."""

    kind: Literal["random_rectangles"] = "random_rectangles"
    size: tuple[Annotated[int, Field(gt=0)], Annotated[int, Field(gt=0)]]
    count: Annotated[int, Field(ge=0, le=100_000)] = 10
    min_side: Annotated[int, Field(ge=1)] = 2
    max_side: Annotated[int, Field(ge=1)] = 8
    border: bool = True
    seed: Annotated[int, Field(ge=0, lt=2**63)] | None = None


class MapSpec(_Strict):
    """Exactly one of: ``size`` (an empty map), ``rows`` (inline, top row first, MovingAI
    characters), ``file`` (ROS yaml or MovingAI .map, relative to the scenario), or
    ``generator``."""

    size: tuple[Annotated[int, Field(gt=0)], Annotated[int, Field(gt=0)]] | None = None
    rows: list[str] | None = None
    file: str | None = None
    generator: GeneratorSpec | None = None
    resolution_m: Annotated[float, Field(gt=0, allow_inf_nan=False)] = 1.0
    origin_m: Point = (0.0, 0.0)
    unknown: Literal["obstacle", "free"] = "obstacle"
    crop: tuple[Annotated[int, Field(ge=0)], Annotated[int, Field(ge=0)], Annotated[int, Field(gt=0)], Annotated[int, Field(gt=0)]] | None = None
    """With ``file``: keep the window [x0, y0, width, height] of the file's cells (x0, y0
    the lower-left cell, counted from the bottom row); the world frame stays the file's."""

    @model_validator(mode="after")
    def _one_source(self):
        given = [k for k in ("size", "rows", "file", "generator") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError(f"give exactly one of size, rows, file, generator (got {given or 'none'})")
        if self.crop is not None and self.file is None:
            raise ValueError("crop applies to a map file only")
        return self


class RectObstacle(_Strict):
    rect: tuple[Point, Point]


class PolygonObstacle(_Strict):
    polygon: list[Point]

    @field_validator("polygon")
    @classmethod
    def _three(cls, v):
        if len(v) < 3:
            raise ValueError("a polygon needs at least 3 vertices")
        return v


class CellsObstacle(_Strict):
    cells: list[Point]


Obstacle = RectObstacle | PolygonObstacle | CellsObstacle


# The numbers of robots, parameters and time are typed here and checked by the core
# (its `validate` is the one source of their limits), which names the value; the
# loader puts each error at its place in the file (`_core_run`).


class RobotSpec(_Strict):
    start: Point
    speed_mps: float = 1.0
    radius_m: float = 0.3
    name: str | None = None
    fail_at_s: float | None = None
    """The robot breaks down at this time (its targets are then reassigned)."""


#: The lateral gain of a free neuron's eight neighbours at full activity, per mu and B
#: (4 + 4 / sqrt 2): where mu B times it reaches A, open space settles on a plateau
#: with true local maxima (docs/design.md).
LATERAL_GAIN = 4.0 + 4.0 / 2.0**0.5
#: A where the preset leaves it: ours avoids the plateau (A = 10 > 6.83), the paper's is 5.
PRESET_A = {"flbbinn": 10.0, "paper": 5.0}
#: beta of equation (7) under the paper's method, which says only "a positive constant,
#: beta in [0, 1]" (docs/design.md says how it was chosen)
PAPER_BETA = 1.0
#: the rules that are the paper's method: as printed, and as printed with the fix its
#: Algorithm 3 needs to run
PAPER_RULES = ("paper", "printed")


class Parameters(_Strict):
    """Equation (7). ``preset: flbbinn`` (the default) has A = 10, above the lateral gain
    6.83 mu B, so free space has no plateau and no true local maximum;
    ``preset: paper`` is the paper's A = 5. Every other value is the paper's, and a value
    given here overrides the preset's.

    ``beta`` (v_kl = beta w_kl, the safety term's weight), unset, is the paper's
    ``PAPER_BETA`` under the paper's method (``features.rules: paper`` or ``printed``, or
    ``preset: paper``): its robots climb (7), whose negative ring sigma shapes. Under our
    rules it is 0 (the robots' fields are plain BINN, equation (2)), and the clearance
    comes from the safety landscape the feature checks read (``features.sigma``,
    ``features.beta``). Traditional BINN, the comparison method, is beta = 0 always.

    ``seal_corners`` is our kernel rule (docs/design.md): a diagonal neighbour across a
    blocked corner is not connected, as a robot may not step there, so activity cannot
    leak through a diagonal pinhole into a place the robot cannot reach (a true local
    maximum of the climb). Unset, it is on under ``preset: flbbinn`` and off under
    ``preset: paper`` and under ``features.rules: paper`` (the paper's method as written)."""

    preset: Literal["flbbinn", "paper"] = "flbbinn"
    A: float | None = None
    B: float = 1.0
    D: float = 1.0
    mu: float = 1.0
    E: float = 70.0
    sigma: float = -0.5
    beta: float | None = None
    seal_corners: bool | None = None

    @property
    def a(self) -> float:
        """A as given, else the preset's."""
        return self.A if self.A is not None else PRESET_A[self.preset]

    def beta_for(self, rules: str = "flbbinn") -> float:
        """``beta`` as given, else the paper's under its method or preset, else 0."""
        if self.beta is not None:
            return self.beta
        return PAPER_BETA if rules in PAPER_RULES or self.preset == "paper" else 0.0

    def seal(self, rules: str = "flbbinn") -> bool:
        """``seal_corners`` as given, else on for ``preset: flbbinn`` under our rules."""
        if self.seal_corners is not None:
            return self.seal_corners
        return self.preset == "flbbinn" and rules == "flbbinn"

    def field_dict(self, rules: str = "flbbinn") -> dict[str, float | bool]:
        """The field parameters by the core's names (A and the kernel rule resolved)."""
        return {
            "A": self.a,
            "B": self.B,
            "D": self.D,
            "mu": self.mu,
            "E": self.E,
            "sigma": self.sigma,
            "beta": self.beta_for(rules),
            "seal_corners": self.seal(rules),
        }

    def to_core(self, rules: str = "flbbinn") -> _core.FieldParams:
        """The core's field parameters."""
        return _core.FieldParams(a=self.a, b=self.B, d=self.D, mu=self.mu, e=self.E, sigma=self.sigma, beta=self.beta_for(rules), seal_corners=self.seal(rules))

    def warnings(self) -> list[str]:
        """Why these parameters may fail on a user's map: the plateau regime."""
        gain = LATERAL_GAIN * self.mu * self.B
        if self.a > gain:
            return []
        return [
            f"parameters: A = {self.a:g} is not above the lateral gain 6.83 mu B = {gain:.2f}: open space settles on a plateau "
            "whose true local maxima stall robots far from a target (docs/design.md); A = 10 (preset: flbbinn, the default) avoids it"
        ]


class TimeSpec(_Strict):
    """The control period and the compute model: ``updates_per_s`` (a fixed update rate
    of every field), ``neuron_updates_per_s`` (a budget shared by all fields) or
    ``steady: true`` (every field solved to its steady state before the robots move:
    converged BINN, for static worlds and large maps; ``steady_tolerance``, default
    1e-12, is the relative change per sweep at which a solve stops;
    ``steady_where_read``, our addition, solves each field only down to where robots
    read it, and further when a read goes below: the same runs event for event, at a
    fraction of the time and memory on large maps; unset, it is on with ``steady:
    true`` under our rules and off under the paper's, whose fields cover the map)."""

    control_period_s: float = 0.1
    updates_per_s: float | None = None
    neuron_updates_per_s: float | None = None
    steady: bool = False
    steady_tolerance: float | None = None
    steady_where_read: bool | None = None
    max_time_s: float = 600.0

    def where_read(self, ours: bool) -> bool:
        """``steady_where_read`` as given, else on for steady fields under our rules."""
        return self.steady_where_read if self.steady_where_read is not None else (self.steady and ours)

    def to_core(self, ours: bool = True) -> _core.TimeModel:
        """The core's time model under our rules (`ours`) or the paper's
        (`ScenarioError` when more than one compute model is given, `ParameterError`
        naming a value out of range)."""
        d: dict[str, Any] = {"control_period_s": self.control_period_s, "max_time_s": self.max_time_s, "steady": self.steady}
        if self.where_read(ours):
            d["steady_where_read"] = True
        for k in ("updates_per_s", "neuron_updates_per_s", "steady_tolerance"):
            if getattr(self, k) is not None:
                d[k] = getattr(self, k)
        return _core.TimeModel(**d)

    def describe(self, ours: bool = True) -> str:
        """The time model in words, as the core reads it (results.json's `time_model`)."""
        kind, value = self.to_core(ours).compute
        if kind == "steady":
            where = " (solved where read)" if self.where_read(ours) else ""
            return f"period {self.control_period_s} s, fields at their steady state{where}"
        if kind == "neuron_updates_per_s":
            return f"period {self.control_period_s} s, compute budget {value:.3g} neuron-updates/s shared by all fields"
        return f"period {self.control_period_s} s, {value:g} field updates/s"


class AssignmentSpec(_Strict):
    """How targets are given to robots. ``activity``: the paper's comparison, equations
    (9)-(11) (the default). The task-allocation baselines it is measured against:
    ``auction`` (the sequential single-item auction, MiniMax bids on path distances),
    ``routing`` (a vehicle-routing solver's sequences for the least ``objective``,
    ``makespan`` or total ``distance``, searched until ``solution_limit`` solutions or
    ``time_limit_s``; needs OR-Tools, the bench extra), or ``routes`` (sequences given
    in ``routes``, one list of target indices a robot, as results.json records a
    routing run's). A target in no sequence, or given back during the run (a stall, a
    breakdown), is auctioned."""

    method: Literal["activity", "auction", "routing", "routes"] = "activity"
    objective: Literal["makespan", "distance"] | None = None
    time_limit_s: Annotated[float, Field(gt=0, le=3600, allow_inf_nan=False)] | None = None
    solution_limit: Annotated[int, Field(ge=1, le=10**7)] | None = None
    routes: list[list[Annotated[int, Field(ge=0)]]] | None = None

    @model_validator(mode="after")
    def _fits_method(self) -> AssignmentSpec:
        given = [k for k in ("objective", "time_limit_s", "solution_limit") if getattr(self, k) is not None]
        if given and self.method != "routing":
            raise ValueError(f"{', '.join(given)}: only for method: routing (not {self.method})")
        if (self.routes is not None) != (self.method == "routes"):
            raise ValueError("routes are given with method: routes, and only then")
        return self

    #: the routing solver's defaults
    OBJECTIVE: ClassVar[Literal["makespan", "distance"]] = "makespan"
    TIME_LIMIT_S: ClassVar[float] = 10.0
    SOLUTION_LIMIT: ClassVar[int] = 100


#: The switches of our additions to Algorithms 2 and 3 (each off in the paper's rules).
ADDITIONS = (
    "chain",
    "repair",
    "join_radius",
    "connect_nearest",
    "corners",
    "plan_incomplete",
    "replan_after_fallback",
    "join_visible",
    "string_pull",
    "fusion_guard",
    "safety_landscape",
)
#: Every feature parameter, as the core's FeatureParams names them.
FEATURE_KEYS = ("th_theta_deg", "th1", "th2", "fusion_degree", *ADDITIONS, "loop_as_printed")


def feature_params_dict(p: _core.FeatureParams) -> dict:
    """Every feature parameter of `p` by name (a feature-map file's
    ``feature_parameters``); the thresholds to nine decimals, as written."""
    d = {k: getattr(p, k) for k in FEATURE_KEYS}
    d["th_theta_deg"] = round(d["th_theta_deg"], 9)
    return d


def rules_of(p: _core.FeatureParams) -> str:
    """``printed`` when every addition of `p` is off and Algorithm 3's loop runs as
    printed, ``paper`` when every addition is off, else ``flbbinn``."""
    if not p.is_paper:
        return "flbbinn"
    return "printed" if p.loop_as_printed else "paper"


class FeaturesSpec(_Strict):
    """Feature learning (Algorithm 2) during the run, and an optional query planned
    afterwards with the feature matrix and, for comparison, with plain BINN.
    Thresholds are in cells.

    ``rules`` picks the method:

    * ``flbbinn`` (the default) is ours, the paper's Algorithms 2 and 3 with our
      additions on. The checks read the safety landscape: equation (7) with the
      obstacles as its only inputs, whose negative ring (the clearance) is set by
      ``sigma`` (``parameters.sigma`` unless given here) and ``beta``.
    * ``paper`` is the paper's method as printed, with the fix its Algorithm 3 needs to
      run (the loop read as the Dijkstra it describes), every addition off. The robots
      climb (7) with ``parameters.beta`` (the paper's, unset) and ``parameters.sigma``,
      and the checks read that same landscape, with the targets still waiting (a
      plan's goal afterwards) as its inputs; ``sigma`` and ``beta`` here are then an
      error (they are ours).
    * ``printed`` is the paper's method exactly as printed, its Algorithm 3's loop too
      (which does not terminate: docs/design.md).

    Each addition is also a switch of its own (``chain``, ``repair``, ``join_radius``,
    ``connect_nearest``, ``corners``, ``plan_incomplete``, ``replan_after_fallback``,
    ``join_visible``, ``string_pull``, ``fusion_guard``, ``safety_landscape``; unset: as
    the rules have it); under the paper's rules switching one on is an error
    (ablations of ours switch them off under ``rules: flbbinn``)."""

    enabled: bool = True
    rules: Literal["flbbinn", "paper", "printed"] = "flbbinn"
    th_theta_deg: Annotated[float, Field(ge=0, le=180, allow_inf_nan=False)] = 30.0
    th1: Annotated[float, Field(ge=0, le=1e6, allow_inf_nan=False)] = 3.0
    th2: Annotated[float, Field(ge=0, le=1e6, allow_inf_nan=False)] = 5.0
    beta: Annotated[float, Field(ge=0, le=1, allow_inf_nan=False)] = 1.0
    sigma: Annotated[float, Field(le=0, ge=-1e6, allow_inf_nan=False)] | None = None
    chain: bool | None = None
    """Each trajectory stays covered by a chain of feature neurons that see each other
    (our addition, on under ``rules: flbbinn``)."""
    repair: bool | None = None
    """After learning, the feature graph's parts are joined and its long detours
    bridged (our addition, on under ``rules: flbbinn``)."""
    join_radius: Annotated[int, Field(ge=0, le=100_000)] | None = None
    """Cells a plan's end that sees no feature neuron may search for a way to one (our
    addition, 60 under ``rules: flbbinn``; 0 is the paper's rule: such a plan fails and
    the robot falls back to BINN)."""
    connect_nearest: Annotated[int, Field(ge=0, le=1_000_000)] | None = None
    """A plan's ends join only their k nearest visible feature neurons (our addition, a
    speed knob; 0, the default, is the paper's rule: every one they see)."""
    plan_incomplete: bool | None = None
    """Plans follow the feature matrix before R_rep reaches 1 (our addition, on under
    ``rules: flbbinn``; the paper establishes the matrix at R_rep = 1 and its robots
    use BINN until then)."""
    replan_after_fallback: bool | None = None
    """A robot that fell back to BINN tries the feature matrix again every control
    period (our addition, on under ``rules: flbbinn``; the paper's robot climbs BINN
    for the rest of the way)."""
    corners: bool | None = None
    """Plans also route through the convex corners of the free space (our addition, on
    under ``rules: flbbinn``; off is the paper's rule: the learned neurons alone). With them no plan is longer than
    the 8-connected optimum through the same cells (property-tested), at the cost of a
    larger planning graph (read from tables up to 2896 neurons and corners, searched per
    query beyond)."""
    join_visible: bool | None = None
    """A plan's ends join every feature neuron they see and the route is the best over
    them (our addition, on under ``rules: flbbinn``; the paper joins each end to its
    corresponding feature neuron, the one that represents its cell)."""
    string_pull: bool | None = None
    """A plan goes straight when start and goal see each other and its route is
    string-pulled (our addition, on under ``rules: flbbinn``; the paper returns the
    loop's path as it is)."""
    fusion_guard: bool | None = None
    """The secondary distance fusion removes a neuron only if every cell it represents
    still sees another (our addition, on under ``rules: flbbinn``: R_rep never falls)."""
    safety_landscape: bool | None = None
    """The checks read the target-free safety landscape (our addition, on under
    ``rules: flbbinn``; the paper's read the landscape the robots climb, with the
    targets of the moment)."""
    query_start: Point | None = None
    query_target: Point | None = None

    @model_validator(mode="after")
    def _both(self):
        if (self.query_start is None) != (self.query_target is None):
            raise ValueError("give both query_start and query_target, or neither")
        if self.rules in PAPER_RULES:
            on = [k for k in ADDITIONS if getattr(self, k)]
            if on:
                raise ValueError(
                    f"{', '.join(f'{k} = {getattr(self, k)}' for k in on)}: an addition of ours, and rules: {self.rules} has every "
                    "addition off (switch additions off under rules: flbbinn for an ablation)"
                )
            ours = [k for k in ("sigma", "beta") if k in self.model_fields_set]
            if ours:
                raise ValueError(
                    f"{', '.join(f'features.{k} = {getattr(self, k)}' for k in ours)}: our safety landscape's, and under rules: "
                    f"{self.rules} the checks read the landscape the robots climb (set parameters.sigma and parameters.beta)"
                )
        return self

    def to_core(self) -> _core.FeatureParams:
        """The core's feature parameters: the rules' switches, then those set here."""
        base = {"paper": _core.FeatureParams.paper, "printed": _core.FeatureParams.printed}.get(self.rules, _core.FeatureParams)()
        d: dict[str, Any] = feature_params_dict(base) | {"th_theta_deg": self.th_theta_deg, "th1": self.th1, "th2": self.th2}
        d |= {k: getattr(self, k) for k in ADDITIONS if getattr(self, k) is not None}
        return _core.FeatureParams(**d)


class MovingObstacle(_Strict):
    """A disc by equation (6): cells whose centre p has |p - c|^2 / lambda < 1. Its centre
    leaves ``from`` at ``start_s`` and moves at ``speed_mps`` straight to ``to``, where it
    stops. ``lambda_m2`` is in m^2 whatever the coordinates (the radius is its root)."""

    from_: Point = Field(alias="from")
    to: Point
    speed_mps: Annotated[float, Field(gt=0, le=1e3, allow_inf_nan=False)] = 0.5
    lambda_m2: Annotated[float, Field(gt=0, le=1e9, allow_inf_nan=False)] = 4.0
    start_s: Annotated[float, Field(ge=0, allow_inf_nan=False)] = 0.0

    model_config = ConfigDict(extra="forbid", frozen=True, populate_by_name=True)


class SuddenObstacle(_Strict):
    """Shapes (as in ``obstacles``; an L is two rects) that appear together at ``at_s``,
    or when a robot first crosses ``trigger_line`` (two points) or stands in
    ``trigger_region`` (two corners), and stay."""

    shapes: Annotated[list[Obstacle], Field(min_length=1)]
    at_s: Annotated[float, Field(ge=0, allow_inf_nan=False)] | None = None
    trigger_line: tuple[Point, Point] | None = None
    trigger_region: tuple[Point, Point] | None = None

    @model_validator(mode="after")
    def _one_trigger(self):
        given = [k for k in ("at_s", "trigger_line", "trigger_region") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError(f"give exactly one of at_s, trigger_line, trigger_region (got {given or 'none'})")
        if self.trigger_line is not None and self.trigger_line[0] == self.trigger_line[1]:
            raise ValueError(f"trigger_line {list(self.trigger_line)} has no length: no robot would ever cross it")
        if self.trigger_region is not None:
            (x0, y0), (x1, y1) = self.trigger_region
            if x0 == x1 or y0 == y1:
                raise ValueError(f"trigger_region {list(self.trigger_region)} has no area: no robot would ever stand in it")
        return self


class DoorSpec(_Strict):
    """Shapes that are an obstacle while the door is closed. ``open`` is its state at the
    start; it switches at each time of ``toggles_s`` (increasing). A door open with no
    toggles would never close, and is refused."""

    shapes: Annotated[list[Obstacle], Field(min_length=1)]
    open: bool = True
    toggles_s: list[Annotated[float, Field(ge=0, allow_inf_nan=False)]] = []

    @field_validator("toggles_s")
    @classmethod
    def _increasing(cls, v):
        if any(b <= a for a, b in zip(v, v[1:])):
            raise ValueError(f"{v} must be increasing")
        return v

    @model_validator(mode="after")
    def _does_something(self):
        if self.open and not self.toggles_s:
            raise ValueError("open with no toggles_s: the door never closes (give toggles_s; a door that never opens is open: false)")
        return self


class DynamicSpec(_Strict):
    """Obstacles that change during the run. Moving discs block the robots' planning grid
    over the way their centre covers in the next ``lookahead_s`` (so robots keep out of
    their way); the collision checker reads equation (6) itself."""

    moving_obstacles: list[MovingObstacle] = []
    sudden_obstacles: list[SuddenObstacle] = []
    doors: list[DoorSpec] = []
    lookahead_s: Annotated[float, Field(ge=0, le=1e4, allow_inf_nan=False)] = 1.0

    def is_empty(self) -> bool:
        """Whether nothing in the world changes."""
        return not (self.moving_obstacles or self.sudden_obstacles or self.doors)


class ScenarioSpec(_Strict):
    schema_: Literal["flbbinn/scenario"] = Field(SCHEMA, alias="schema")
    version: Literal[1] = 1
    name: str = "scenario"
    description: str = ""
    seed: Annotated[int, Field(ge=0, lt=2**63)] = 0
    coordinates: Literal["world", "cell", "cell1"] = "world"
    map: MapSpec
    obstacles: list[Obstacle] = []
    robots: Annotated[list[RobotSpec], Field(min_length=1)]
    targets: list[Point] = []
    parameters: Parameters = Parameters()
    time: TimeSpec = TimeSpec()
    planner: Literal["binn"] = "binn"
    stall_timeout_s: Annotated[float, Field(gt=0, le=1e6, allow_inf_nan=False)] = 5.0
    robot_margin_m: Annotated[float, Field(ge=0, le=100, allow_inf_nan=False)] = 0.05
    #: a robot that has waited this long on another starts a deadlock check
    deadlock_timeout_s: Annotated[float, Field(gt=0, le=1e6, allow_inf_nan=False)] = 1.0
    #: how deadlocks are resolved (ours): ``reassign`` (the waiting robots give their
    #: targets back at once, for the allocation to give again), ``swap`` targets
    #: (TSWAP's rule, else yield), ``yield`` into a side cell, ``off``: found and reported
    #: only. Default ``reassign`` under preset flbbinn and our rules, ``off`` otherwise.
    deadlock_rule: Literal["reassign", "swap", "yield", "off"] | None = None
    #: a robot that has moved this long on a pursuit without coming nearer its target is
    #: in a livelock: it gives the target back, unless the deadlock rule is ``off``
    #: (then the livelock is reported only)
    livelock_timeout_s: Annotated[float, Field(gt=0, le=1e6, allow_inf_nan=False)] = 10.0
    features: FeaturesSpec | None = None
    dynamic: DynamicSpec = DynamicSpec()
    assignment: AssignmentSpec = AssignmentSpec()

    model_config = ConfigDict(extra="forbid", frozen=True, populate_by_name=True)

    @model_validator(mode="after")
    def _routes_fit(self) -> ScenarioSpec:
        routes = self.assignment.routes
        if routes is None:
            return self
        if len(routes) != len(self.robots):
            raise ValueError(f"assignment.routes: {len(routes)} lists for {len(self.robots)} robots (one a robot)")
        seen: dict[int, int] = {}
        for i, r in enumerate(routes):
            for j, c in enumerate(r):
                if c >= len(self.targets):
                    raise ValueError(f"assignment.routes[{i}][{j}] = {c}: there are {len(self.targets)} targets")
                if c in seen:
                    raise ValueError(f"assignment.routes[{i}][{j}] = {c}: target {c} is already in routes[{seen[c]}]")
                seen[c] = i
        return self

    @model_validator(mode="after")
    def _paper_kernel(self) -> ScenarioSpec:
        if self.rules in PAPER_RULES and self.parameters.seal_corners:
            raise ValueError(
                "parameters.seal_corners = True: an addition of ours, and features.rules: paper has every addition off "
                "(switch it off under rules: flbbinn for an ablation)"
            )
        if self.rules in PAPER_RULES and self.deadlock_rule not in (None, "off"):
            raise ValueError(f"deadlock_rule = {self.deadlock_rule}: an addition of ours, and features.rules: paper has every addition off")
        return self

    @property
    def deadlocks(self) -> str:
        """``deadlock_rule`` as given, else ``reassign`` for preset flbbinn under our rules."""
        if self.deadlock_rule is not None:
            return self.deadlock_rule
        return "reassign" if self.parameters.preset == "flbbinn" and self.rules == "flbbinn" else "off"

    @property
    def rules(self) -> str:
        """The features block's rules (``flbbinn`` without one)."""
        return self.features.rules if self.features is not None else "flbbinn"

    def field_dict(self) -> dict[str, float | bool]:
        """The run's field parameters by the core's names, resolved under its rules."""
        return self.parameters.field_dict(self.rules)

    def describe_time(self) -> str:
        """The run's time model in words, resolved under its rules."""
        return self.time.describe(self.rules == "flbbinn")

    def sim_config(self, routes: list[list[int]] | None = None) -> _core.SimConfig:
        """The core's configuration of a run: field parameters under the scenario's
        rules, time model, stall timeout, robot gap and allocation. A ``routing``
        scenario's sequences come from its solver at run time (`routes`); until then it
        reads as an auction."""
        method = self.assignment.method
        if method == "routes":
            routes = self.assignment.routes
        allocation = "routes" if routes is not None else ("auction" if method == "routing" else method)
        return _core.SimConfig(
            params=self.parameters.to_core(self.rules),
            time=self.time.to_core(self.rules == "flbbinn"),
            stall_timeout_s=self.stall_timeout_s,
            robot_margin_m=self.robot_margin_m,
            allocation=allocation,
            routes=routes,
            deadlock_timeout_s=self.deadlock_timeout_s,
            deadlocks=self.deadlocks,
            livelock_timeout_s=self.livelock_timeout_s,
        )


@dataclass(frozen=True)
class CoreRun:
    """A scenario in the core's types, converted once when it is loaded."""

    config: _core.SimConfig
    robots: list[_core.Robot]
    dynamics: _core.Dynamics | None


class Scenario:
    """A validated scenario: the spec, the built map and every position in world metres."""

    def __init__(
        self,
        spec: ScenarioSpec,
        grid: OccupancyMap,
        robots_m: list[tuple[float, float]],
        targets_m: list[tuple[float, float]],
        path: Path | None,
        query_m: tuple[tuple[float, float], tuple[float, float]] | None = None,
        dynamics: dict | None = None,
        core: CoreRun | None = None,
    ):
        self.spec = spec
        #: the scenario in the core's types (`simulate`'s arguments)
        self.core = core
        #: the changing obstacles in the core's form (world metres, cells), or None
        self.dynamics: dict | None = dynamics
        self.map = grid
        self.robots_m: list[tuple[float, float]] = robots_m
        self.targets_m: list[tuple[float, float]] = targets_m
        self.path = path
        #: (start, target) of the feature-matrix query in world metres, if any
        self.query_m = query_m
        #: what may go wrong with the scenario as written (it is valid)
        self.warnings: list[str] = []

    @property
    def name(self) -> str:
        """The scenario's name (its file's `name`)."""
        return self.spec.name

    def to_dict(self) -> dict:
        """The scenario as written (its echo in results.json)."""
        return self.spec.model_dump(mode="json", by_alias=True)

    # a scenario pickles (for process pools and Ray tasks) without its core objects,
    # which are converted again from the spec where it is unpickled; the map travels
    # with it, so the other side need not have the map file
    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        state["core"] = self.core is not None
        return state

    def __setstate__(self, state: dict) -> None:
        had_core = state.pop("core")
        self.__dict__.update(state)
        self.core = _core_run(self.spec, self.robots_m, self.dynamics, _Problems(self.path, None)) if had_core else None


# ---------------------------------------------------------------- errors with places


def _loc(loc: tuple) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif part in ("RectObstacle", "PolygonObstacle", "CellsObstacle") or str(part).startswith(("function-", "tuple[")):
            continue
        else:
            out += ("." if out else "") + str(part)
    return out or "(top level)"


def _line_of(root, loc: tuple) -> int | None:
    """Line (1-based) of the yaml node at a location, or of its nearest parent."""
    node, line = root, getattr(root, "start_mark", None)
    line = line.line + 1 if line else None
    for part in loc:
        if isinstance(node, yaml.MappingNode):
            nxt = next((v for k, v in node.value if k.value == part), None)
        elif isinstance(node, yaml.SequenceNode) and isinstance(part, int) and part < len(node.value):
            nxt = node.value[part]
        else:
            nxt = None
        if nxt is None:
            break
        node, line = nxt, nxt.start_mark.line + 1
    return line


class _Problems:
    def __init__(self, path: Path | None, root):
        self.path, self.root = path, root
        self.items: list[str] = []

    def add(self, loc: tuple, msg: str) -> None:
        where = _loc(loc)
        line = _line_of(self.root, loc) if self.root is not None else None
        prefix = f"{self.path}:{line}: " if self.path and line else (f"{self.path}: " if self.path else "")
        self.items.append(f"{prefix}{where}: {msg}")

    def raise_if_any(self, cls=ScenarioError) -> None:
        if self.items:
            n = len(self.items)
            head = f"{n} problem{'s' if n > 1 else ''} in scenario"
            raise cls(head + ":\n  " + "\n  ".join(self.items), self.items)


# ---------------------------------------------------------------- loading


def with_rules(scenario: Scenario, rules: str) -> Scenario:
    """`scenario` with its features block's ``rules`` set to `rules` (``paper`` or
    ``flbbinn``; a scenario without a features block gains one), the field's kernel rule
    resolved under them. `ScenarioError` when the scenario switches on an addition that
    the paper's rules have off."""
    fs = scenario.spec.features
    data = (fs.model_dump(by_alias=True, exclude_unset=True) if fs is not None else {}) | {"rules": rules}
    where = scenario.path or scenario.name
    try:
        new = FeaturesSpec.model_validate(data)
    except ValidationError as e:
        raise ScenarioError(
            f"{where}: features with rules: {rules}: " + "; ".join(err["msg"] for err in e.errors()), [str(err["msg"]) for err in e.errors()]
        ) from None
    if rules in PAPER_RULES and scenario.spec.parameters.seal_corners:
        msg = "parameters.seal_corners = True: an addition of ours, and rules: paper has every addition off"
        raise ScenarioError(f"{where}: {msg}", [msg])
    out = copy.copy(scenario)
    out.spec = scenario.spec.model_copy(update={"features": new})
    if scenario.core is not None:
        out.core = dataclasses.replace(scenario.core, config=out.spec.sim_config())
    return out


def with_parameters(scenario: Scenario, **values: Any) -> Scenario:
    """`scenario` with the field parameters `values` (``parameters`` names: ``beta``,
    ``sigma``, ``A``, ...) set, its run configuration built again."""
    out = copy.copy(scenario)
    out.spec = scenario.spec.model_copy(update={"parameters": scenario.spec.parameters.model_copy(update=values)})
    if scenario.core is not None:
        out.core = dataclasses.replace(scenario.core, config=out.spec.sim_config())
    return out


def traditional_binn(scenario: Scenario) -> Scenario:
    """`scenario` as traditional BINN, the paper's comparison method, runs it: equation
    (2) (beta = 0: no safety term), the paper's kernel and rules."""
    return with_parameters(with_rules(scenario, "paper"), beta=0.0)


#: the paper's scenario files, installed with the package (the repository's
#: ``scenarios`` is a link to the same folder)
PAPER_SCENARIOS = Path(__file__).resolve().parent / "scenarios" / "paper"


def scenario_path(name: str | os.PathLike) -> Path:
    """`name` as a path when it is a file, else the bundled paper scenario of that name
    (``static``, ``moving``, ...: `PAPER_SCENARIOS`), so that ``flbbinn run static``
    works from any folder; else `name` as given (the loader then says it is missing)."""
    p = Path(name)
    bundled = PAPER_SCENARIOS / f"{p.name}.yaml"
    if not p.is_file() and p.parent == Path(".") and p.suffix == "" and bundled.is_file():
        return bundled
    return p


def load_scenario(path: str | os.PathLike) -> Scenario:
    """Reads, validates and builds a scenario file (or a bundled paper scenario by name:
    `scenario_path`). Raises ScenarioError listing every problem."""
    path = scenario_path(path)
    if not path.exists() and path.parent == Path(".") and path.suffix == "":
        names = sorted(p.stem for p in PAPER_SCENARIOS.glob("*.yaml"))
        near = difflib.get_close_matches(path.name, names, n=1)
        hint = f"did you mean {near[0]!r}? " if near else ""
        raise ScenarioError(f"{path}: no such file, nor a bundled scenario ({hint}the bundled ones: {', '.join(names)})")
    _, data, root = read_yaml(path, ScenarioError)
    if not isinstance(data, dict):
        raise ScenarioError(f"{path}: a scenario must be a YAML mapping")
    return build_scenario(data, path, root)


def _known_keys() -> list[str]:
    """Every key some part of a scenario file may have (its models' field names and
    aliases): what a mistyped key is matched against."""
    keys: set[str] = set()
    seen: set[type[BaseModel]] = {ScenarioSpec}
    todo: list[type[BaseModel]] = [ScenarioSpec]
    while todo:
        for name, f in todo.pop().model_fields.items():
            keys |= {name, f.alias or name}
            new = [t for t in _models_in(f.annotation) if t not in seen]
            seen.update(new)
            todo += new
    return sorted(keys)


def _models_in(annotation: Any, depth: int = 0) -> list[type[BaseModel]]:
    """The pydantic models an annotation names (inside lists, unions, Annotated)."""
    if depth > 6:
        return []
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [annotation]
    out: list[type[BaseModel]] = []
    for a in getattr(annotation, "__args__", ()) or ():
        out += _models_in(a, depth + 1)
    return out


def _validated_map(data: dict, path: Path | None, probs: _Problems):
    """Validates the data and builds its map with the obstacles: (spec, map)."""
    schema = data.get("schema", SCHEMA)
    if schema != SCHEMA:
        probs.add(("schema",), f"{schema!r} is not {SCHEMA!r}")
    version = data.get("version", VERSION)
    if version != VERSION:
        probs.add(("version",), f"version {version!r} is not supported (this flbbinn reads version {VERSION})")
    probs.raise_if_any()
    try:
        spec = ScenarioSpec.model_validate(data)
    except ValidationError as e:
        for err in e.errors():
            msg = err["msg"].removeprefix("Value error, ")
            if err["type"] == "extra_forbidden" and err["loc"]:
                near = difflib.get_close_matches(str(err["loc"][-1]), _known_keys(), n=1, cutoff=0.7)
                msg = f"no such key{f' (did you mean {near[0]!r}?)' if near else ''}"
            probs.add(tuple(err["loc"]), msg)
        probs.raise_if_any()
        raise  # pragma: no cover
    base = path.parent if path else Path.cwd()
    grid = _build_map(spec, base, probs)
    probs.raise_if_any()
    assert grid is not None  # built, or its problems were raised
    _apply_obstacles(spec, grid, probs)
    return spec, grid


def build_scenario(data: dict, path: Path | None = None, root: yaml.Node | None = None) -> Scenario:
    """Validates scenario data (as a file holds it) and builds it; `path` names the file
    in errors and anchors relative map files, `root` (its YAML node tree) gives lines."""
    probs = _Problems(path, root)
    spec, grid = _validated_map(data, path, probs)
    robots_m = [_place(spec, grid, r.start, ("robots", i, "start"), probs) for i, r in enumerate(spec.robots)]
    targets_m = [_place(spec, grid, t, ("targets", c), probs) for c, t in enumerate(spec.targets)]
    query_m = None
    fs = spec.features
    if fs is not None and fs.query_start is not None:
        query_m = (
            _place(spec, grid, fs.query_start, ("features", "query_start"), probs),
            _place(spec, grid, fs.query_target, ("features", "query_target"), probs),
        )
    dynamics = _build_dynamics(spec, grid, probs)
    core = _core_run(spec, robots_m, dynamics, probs)
    probs.raise_if_any()
    _check_start(spec, grid, robots_m, core, probs)
    probs.raise_if_any()
    _check_memory(grid.width, grid.height, max(1, len(targets_m)), steady=spec.time.steady)
    _check_reachable(spec, grid, robots_m, targets_m, probs)
    _check_query(spec, grid, query_m, probs)
    probs.raise_if_any()
    sc = Scenario(spec, grid, robots_m, targets_m, path, query_m, dynamics, core)
    sc.warnings = spec.parameters.warnings()
    return sc


def world_of(data: dict, path: Path | None = None) -> Scenario:
    """The map, obstacles and changing obstacles of scenario data, without placing its
    robots and targets (for choosing new positions; `robots_m` and `targets_m` are empty)."""
    probs = _Problems(path, None)
    spec, grid = _validated_map(data, path, probs)
    dynamics = _build_dynamics(spec, grid, probs)
    core = _core_run(spec, [], dynamics, probs)
    probs.raise_if_any()
    return Scenario(spec, grid, [], [], path, None, dynamics, core)


def _build_map(spec: ScenarioSpec, base: Path, probs: _Problems) -> OccupancyMap | None:
    m = spec.map
    if m.size is not None:
        w, h = m.size
        _check_size(w, h, ("map", "size"), probs)
        if probs.items:
            return None
        return OccupancyMap(np.zeros((h, w), np.int8), m.resolution_m, m.origin_m, m.unknown, "<size>")
    if m.rows is not None:
        if not m.rows or len({len(r) for r in m.rows}) != 1:
            probs.add(("map", "rows"), "rows must be non-empty and all of the same length")
            return None
        bad = {ch for r in m.rows for ch in r} - set(".GS@OTW")
        if bad:
            probs.add(("map", "rows"), f"unknown characters {''.join(sorted(bad))!r} (use . for free, @ for blocked)")
            return None
        blocked = np.array([[ch in "@OTW" for ch in r] for r in m.rows[::-1]])
        return OccupancyMap.from_blocked(blocked, m.resolution_m, m.origin_m, "<rows>")
    if m.file is not None:
        f = Path(m.file)
        f = f if f.is_absolute() else base / f
        try:
            grid = load_map(f, m.unknown)
        except MapError as e:
            probs.add(("map", "file"), str(e))
            return None
        if m.crop is not None:
            try:
                grid = grid.cropped(*m.crop)
            except MapError as e:
                probs.add(("map", "crop"), str(e))
                return None
        return grid
    g = m.generator
    assert g is not None  # the schema takes exactly one of size, rows, file and generator
    _check_size(g.size[0], g.size[1], ("map", "generator", "size"), probs)
    if g.min_side > g.max_side:
        probs.add(("map", "generator"), f"min_side {g.min_side} exceeds max_side {g.max_side}")
    if probs.items:
        return None
    return generate_rectangles(g, spec.seed, m.resolution_m, m.origin_m)


def _check_size(w: int, h: int, loc, probs: _Problems) -> None:
    """A map made here (``size``, ``generator``) is checked before it is allocated: at
    most 2^30 cells, and memory for it and one field (the targets' fields are checked
    once they are known)."""
    if w * h > (1 << 30):
        probs.add(loc, f"{w}x{h} = {w * h} cells is more than the 2^30 flbbinn handles")
        return
    try:
        _check_memory(w, h, 1)
    except MapTooLargeError as e:
        # the typed error, with the place in the file
        probs.add(loc, str(e))
        probs.raise_if_any(MapTooLargeError)


def generate_rectangles(g: GeneratorSpec, scenario_seed: int, resolution_m: float, origin_m: tuple[float, float]) -> OccupancyMap:
    """Random rectangles from a seeded numpy Generator; the same seed gives the same map."""
    rng = np.random.default_rng(g.seed if g.seed is not None else scenario_seed)
    w, h = g.size
    blocked = np.zeros((h, w), dtype=bool)
    if g.border:
        blocked[0, :] = blocked[-1, :] = blocked[:, 0] = blocked[:, -1] = True
    for _ in range(g.count):
        rw, rh = rng.integers(g.min_side, g.max_side + 1, size=2)
        x0 = rng.integers(0, max(1, w - rw + 1))
        y0 = rng.integers(0, max(1, h - rh + 1))
        blocked[y0 : y0 + rh, x0 : x0 + rw] = True
    return OccupancyMap.from_blocked(blocked, resolution_m, origin_m, f"<random_rectangles seed {g.seed if g.seed is not None else scenario_seed}>")


def _to_grid(spec: ScenarioSpec, grid: OccupancyMap, p) -> tuple[float, float]:
    """Continuous cell coordinates (cell (i, j) spans [i, i+1)) of a position."""
    if spec.coordinates == "world":
        return grid.world_to_grid(p[0], p[1])
    off = 1.0 if spec.coordinates == "cell1" else 0.0
    return (p[0] - off + 0.5, p[1] - off + 0.5)


def _fmt(p) -> str:
    return "(" + ", ".join(f"{v:g}" for v in p) + ")"


def _place(spec, grid: OccupancyMap, p, loc, probs: _Problems):
    gx, gy = _to_grid(spec, grid, p)
    i, j = math.floor(gx), math.floor(gy)
    if not grid.contains_cell(i, j):
        probs.add(loc, f"{_fmt(p)} is outside the {grid.width}x{grid.height} map")
        return None
    if grid.blocked[j, i]:
        probs.add(loc, f"{_fmt(p)} is inside an obstacle")
        return None
    return grid.grid_to_world(gx, gy)


def _cells_in_rect(spec, grid: OccupancyMap, a, b):
    if spec.coordinates == "world":
        (x0, y0), (x1, y1) = _to_grid(spec, grid, a), _to_grid(spec, grid, b)
        i0, i1 = math.ceil(min(x0, x1) - 0.5), math.floor(max(x0, x1) - 0.5)
        j0, j1 = math.ceil(min(y0, y1) - 0.5), math.floor(max(y0, y1) - 0.5)
    else:
        off = 1 if spec.coordinates == "cell1" else 0
        i0, i1 = sorted((round(a[0]) - off, round(b[0]) - off))
        j0, j1 = sorted((round(a[1]) - off, round(b[1]) - off))
    return i0, i1, j0, j1


def _shape_mask(spec: ScenarioSpec, grid: OccupancyMap, ob, loc: tuple, probs: _Problems) -> np.ndarray:
    """The cells (a (height, width) bool mask) a rect, polygon or cell list covers."""
    mask = np.zeros((grid.height, grid.width), dtype=bool)
    if isinstance(ob, RectObstacle):
        i0, i1, j0, j1 = _cells_in_rect(spec, grid, *ob.rect)
        if i1 < 0 or j1 < 0 or i0 >= grid.width or j0 >= grid.height:
            probs.add(loc + ("rect",), f"{_fmt(ob.rect[0])}-{_fmt(ob.rect[1])} lies outside the {grid.width}x{grid.height} map")
            return mask
        mask[max(j0, 0) : min(j1, grid.height - 1) + 1, max(i0, 0) : min(i1, grid.width - 1) + 1] = True
    elif isinstance(ob, PolygonObstacle):
        poly = np.array([_to_grid(spec, grid, p) for p in ob.polygon])
        # only the cells of the polygon's bounding box are tested: a few bytes a cell
        # of it, not of the map
        lo = np.clip(np.floor(poly.min(axis=0)).astype(np.int64), 0, [grid.width, grid.height])
        hi = np.clip(np.ceil(poly.max(axis=0)).astype(np.int64), 0, [grid.width, grid.height])
        if (hi > lo).all():
            jj, ii = np.mgrid[lo[1] : hi[1], lo[0] : hi[0]]
            mask[lo[1] : hi[1], lo[0] : hi[0]] = _points_in_polygon(ii + 0.5, jj + 0.5, poly)
        if not mask.any():
            probs.add(loc + ("polygon",), "covers no cell centre of the map")
    else:
        for k, p in enumerate(ob.cells):
            gx, gy = _to_grid(spec, grid, p)
            i, j = math.floor(gx), math.floor(gy)
            if not grid.contains_cell(i, j):
                probs.add(loc + ("cells", k), f"{_fmt(p)} is outside the {grid.width}x{grid.height} map")
                continue
            mask[j, i] = True
    return mask


def _apply_obstacles(spec: ScenarioSpec, grid: OccupancyMap, probs: _Problems) -> None:
    occ = grid.occupancy
    for n, ob in enumerate(spec.obstacles):
        occ[_shape_mask(spec, grid, ob, ("obstacles", n), probs)] = OCCUPIED


def _world(spec: ScenarioSpec, grid: OccupancyMap, p, loc, probs: _Problems) -> tuple[float, float] | None:
    """A position in world metres that must lie on the map (it may be in an obstacle)."""
    gx, gy = _to_grid(spec, grid, p)
    if not grid.contains_cell(math.floor(gx), math.floor(gy)):
        probs.add(loc, f"{_fmt(p)} is outside the {grid.width}x{grid.height} map")
        return None
    return grid.grid_to_world(gx, gy)


def _build_dynamics(spec: ScenarioSpec, grid: OccupancyMap, probs: _Problems) -> dict | None:
    """The changing obstacles in the core's form: world metres and (i, j) cells."""
    d = spec.dynamic
    if d.is_empty():
        return None

    def cells(shapes, loc) -> list[tuple[int, int]]:
        mask = np.zeros((grid.height, grid.width), dtype=bool)
        for n, sh in enumerate(shapes):
            mask |= _shape_mask(spec, grid, sh, loc + ("shapes", n), probs)
        jj, ii = np.nonzero(mask)
        return [(int(i), int(j)) for i, j in zip(ii, jj)]

    out: dict[str, Any] = {"lookahead_s": d.lookahead_s, "discs": [], "sudden": [], "doors": []}
    for k, m in enumerate(d.moving_obstacles):
        loc = ("dynamic", "moving_obstacles", k)
        a = _world(spec, grid, m.from_, loc + ("from",), probs)
        b = _world(spec, grid, m.to, loc + ("to",), probs)
        out["discs"].append({"from_m": a, "to_m": b, "speed_mps": m.speed_mps, "lambda_m2": m.lambda_m2, "start_s": m.start_s})
    for k, so in enumerate(d.sudden_obstacles):
        loc = ("dynamic", "sudden_obstacles", k)
        item: dict[str, Any] = {"cells": cells(so.shapes, loc)}
        if so.at_s is not None:
            item["at_s"] = so.at_s
        else:
            key, pts = ("line_m", so.trigger_line) if so.trigger_line is not None else ("region_m", so.trigger_region)
            where = "trigger_line" if key == "line_m" else "trigger_region"
            assert pts is not None  # the schema takes exactly one trigger
            found = [_world(spec, grid, p, loc + (where, n), probs) for n, p in enumerate(pts)]
            ends = [e for e in found if e is not None]
            if key == "region_m" and len(ends) == 2:
                ends = [(min(ends[0][0], ends[1][0]), min(ends[0][1], ends[1][1])), (max(ends[0][0], ends[1][0]), max(ends[0][1], ends[1][1]))]
            item[key] = tuple(ends)
        out["sudden"].append(item)
    for k, door in enumerate(d.doors):
        loc = ("dynamic", "doors", k)
        out["doors"].append({"cells": cells(door.shapes, loc), "open": door.open, "toggles_s": list(door.toggles_s)})
    return out


#: where in a scenario file each of the core's named values lives
_CORE_PLACES = {
    **{k: ("parameters", k) for k in ("A", "B", "D", "E", "mu", "sigma", "beta", "seal_corners")},
    **{k: ("time", k) for k in ("control_period_s", "max_time_s", "updates_per_s", "neuron_updates_per_s", "steady_tolerance", "steady_where_read")},
    "stall_timeout_s": ("stall_timeout_s",),
    "robot_margin_m": ("robot_margin_m",),
    "deadlock_timeout_s": ("deadlock_timeout_s",),
    "livelock_timeout_s": ("livelock_timeout_s",),
}


def _checked(probs: _Problems, where: tuple, make):
    """`make()`, with a core error put at its place: the place of the value it names
    (`_CORE_PLACES`, or under `where`), else `where`. None when it failed."""
    try:
        return make()
    except ParameterError as e:
        name = getattr(e, "name", None)
        if where[0] == "robots" or name not in _CORE_PLACES:
            place = where + ((name,) if name else ())
        else:
            place = _CORE_PLACES[name]
        probs.add(place, str(e))
    except ScenarioError as e:
        probs.add(where, str(e))
    return None


def _core_run(spec: ScenarioSpec, robots_m, dynamics: dict | None, probs: _Problems) -> CoreRun | None:
    """The scenario in the core's types: every number checked by the core, its errors
    put at their places in the file (None after earlier problems)."""
    if probs.items:
        return None
    params = _checked(probs, ("parameters",), lambda: spec.parameters.to_core(spec.rules))
    time = _checked(probs, ("time",), spec.time.to_core)
    config = _checked(probs, ("time",), spec.sim_config) if params and time else None
    robots = [
        _checked(probs, ("robots", i), lambda r=r, p=p: _core.Robot(tuple(p), speed_mps=r.speed_mps, radius_m=r.radius_m, fail_at_s=r.fail_at_s))
        for i, (r, p) in enumerate(zip(spec.robots, robots_m))
        if p is not None
    ]
    dyn = _checked(probs, ("dynamic",), lambda: core_dynamics(dynamics)) if dynamics is not None else None
    if config is None or None in robots:
        return None
    return CoreRun(config, robots, dyn)


def core_dynamics(d: dict) -> _core.Dynamics:
    """The changing obstacles of a scenario (its `dynamics`) as the core's `Dynamics`."""
    return _core.Dynamics(
        discs=[_core.Disc(x["from_m"], x["to_m"], speed_mps=x["speed_mps"], lambda_m2=x["lambda_m2"], start_s=x["start_s"]) for x in d["discs"]],
        sudden=[_core.Sudden(x["cells"], **{k: v for k, v in x.items() if k != "cells"}) for x in d["sudden"]],
        doors=[_core.Door(x["cells"], open=x["open"], toggles_s=x["toggles_s"]) for x in d["doors"]],
        lookahead_s=d["lookahead_s"],
    )


def _points_in_polygon(x: np.ndarray, y: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Even-odd rule, vectorised over the query points."""
    inside = np.zeros(x.shape, dtype=bool)
    n = len(poly)
    for k in range(n):
        (x0, y0), (x1, y1) = poly[k], poly[(k + 1) % n]
        crosses = (y0 > y) != (y1 > y)
        with np.errstate(divide="ignore", invalid="ignore"):
            xi = x0 + (y - y0) * (x1 - x0) / (y1 - y0)
        inside ^= crosses & (x < xi)
    return inside


def _check_memory(width: int, height: int, fields: int, steady: bool = False) -> None:
    """Refuses a run whose fields (stepped, or with `steady` the kept steady fields and
    the solves in flight) and grids would not fit in the memory free now."""
    need = _core.field_memory_estimate(width, height, fields, steady) + width * height * 24
    have = available_memory_bytes()
    if need > 0.8 * have:
        raise MapTooLargeError(
            f"a {width}x{height} map with {fields} target field(s) needs about {need / 2**30:.1f} GiB; this process may use {have / 2**30:.1f} GiB"
        )


def _check_start(spec: ScenarioSpec, grid: OccupancyMap, robots_m: list, core: CoreRun | None, probs: _Problems) -> None:
    """A scenario that is a collision at t = 0 is refused: robots that overlap, or a
    robot under a changing obstacle (a door closed at the start, a moving disc) then."""
    for j, (b, rb) in enumerate(zip(robots_m, spec.robots)):
        for i in range(j):
            a, ra = robots_m[i], spec.robots[i]
            if math.dist(a, b) < ra.radius_m + rb.radius_m:
                probs.add(("robots", j, "start"), f"{_fmt(rb.start)} overlaps robot {i} at {_fmt(ra.start)} (their discs touch at t = 0)")
    if core is None or core.dynamics is None:
        return
    d = spec.dynamic
    closed_now = ([False] * len(d.sudden_obstacles), [door.open for door in d.doors])
    cover = core.dynamics.cover((grid.height, grid.width), grid.resolution_m, grid.origin_m, 0.0, closed_now)
    for j, (p, r) in enumerate(zip(robots_m, spec.robots)):
        if _disc_meets(grid, cover, p, r.radius_m):
            probs.add(("robots", j, "start"), f"{_fmt(r.start)} is under a changing obstacle at t = 0 (a closed door or a moving obstacle)")


def _disc_meets(grid: OccupancyMap, cells: np.ndarray, p: tuple[float, float], radius_m: float) -> bool:
    """Whether the disc of `radius_m` at `p` (world metres) overlaps a True cell of `cells`."""
    i0, j0 = grid.world_to_cell(p[0] - radius_m, p[1] - radius_m)
    i1, j1 = grid.world_to_cell(p[0] + radius_m, p[1] + radius_m)
    for cj in range(max(j0, 0), min(j1, grid.height - 1) + 1):
        for ci in range(max(i0, 0), min(i1, grid.width - 1) + 1):
            if cells[cj, ci]:
                x0, y0 = grid.grid_to_world(ci, cj)
                x1, y1 = grid.grid_to_world(ci + 1, cj + 1)
                if math.hypot(max(x0 - p[0], 0.0, p[0] - x1), max(y0 - p[1], 0.0, p[1] - y1)) < radius_m:
                    return True
    return False


def _check_query(spec: ScenarioSpec, grid: OccupancyMap, query_m, probs: _Problems) -> None:
    """The query (driven after the mission by a robot of the first robot's kind) is
    checked at load time, not after the whole mission: both ends where the robot fits,
    the target reachable from the start in the static map."""
    if query_m is None or spec.features is None:
        return
    radius = spec.robots[0].radius_m
    blocked = planning_blocked(grid, radius)
    (si, sj), (gi, gj) = (grid.world_to_cell(*p) for p in query_m)
    fs = spec.features
    for key, given, (i, j) in (("query_start", fs.query_start, (si, sj)), ("query_target", fs.query_target, (gi, gj))):
        if blocked[j, i]:
            probs.add(("features", key), f"{_fmt(given)} is inside an obstacle or closer to one than the robot's radius {radius:g} m")
    if probs.items:
        return
    if not math.isfinite(_core.grid_distances(blocked, [(si, sj)])[gj, gi]):
        probs.add(
            ("features", "query_target"), f"{_fmt(fs.query_target)} is unreachable from query_start {_fmt(fs.query_start)} for a robot of radius {radius:g} m"
        )


def _check_reachable(spec, grid: OccupancyMap, robots_m, targets_m, probs: _Problems) -> None:
    """A target no robot can reach is reported at load time, never waited for."""
    if not targets_m:
        return
    blocked = planning_blocked(grid, max(r.radius_m for r in spec.robots))
    starts = [grid.world_to_cell(*p) for p in robots_m]
    dist = _core.grid_distances(blocked, starts)
    for c, p in enumerate(targets_m):
        i, j = grid.world_to_cell(*p)
        if blocked[j, i]:
            probs.add(("targets", c), f"{_fmt(spec.targets[c])} is too close to an obstacle for a robot of radius {max(r.radius_m for r in spec.robots)} m")
        elif not math.isfinite(dist[j, i]):
            probs.add(("targets", c), f"{_fmt(spec.targets[c])} is unreachable: no robot is in its connected free region")
