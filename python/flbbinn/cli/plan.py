"""``flbbinn plan``: a path on a map, or every query of a MovingAI .scen file."""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import typer

from .._lazy import lazy_import
from ..errors import (
    CancelledError,
    FlbbinnError,
    GoalBlockedError,
    GoalOccupiedError,
    GoalOutsideMapError,
    PlanningError,
    PlanTimeoutError,
    StartBlockedError,
    StartOccupiedError,
    StartOutsideMapError,
)
from .common import PLAN_EXIT_CODES, SPACING_HELP, Rules, Unknown, _check_bag_path, _extent, _fail, _learn_map, _point, app, console, finite, out

if TYPE_CHECKING:
    import numpy as np
    import rich.table as rtable

    from .. import api, featuremap, maps, rosbag, spacing
    from ..bench import scen as bscen
else:
    api = lazy_import("flbbinn.api")
    bscen = lazy_import("flbbinn.bench.scen")
    featuremap = lazy_import("flbbinn.featuremap")
    maps = lazy_import("flbbinn.maps")
    np = lazy_import("numpy")
    rosbag = lazy_import("flbbinn.rosbag")
    spacing = lazy_import("flbbinn.spacing")
    rtable = lazy_import("rich.table")


@dataclass(frozen=True)
class Learning:
    """How `plan` learns a feature map when none is given (the options as typed; None:
    not given)."""

    radius_m: float | None
    missions: int | None
    seed: int
    clearance_m: float | None
    sigma: float | None
    rules: Rules | None
    spacing_m: float | None

    def learn(self, grid, timeout_s: float | None = None) -> api.FeatureMap:
        radius = DEFAULT_RADIUS_M if self.radius_m is None else self.radius_m
        clearance = DEFAULT_CLEARANCE_M if self.clearance_m is None else self.clearance_m
        return _learn_map(grid, radius, self.missions, self.seed, clearance, self.sigma, self.rules, timeout_s, self.spacing_m)

    def check(self, fm: api.FeatureMap, source: Path) -> None:
        """A feature map plans as it was learned: a robot radius, spacing, clearance,
        sigma or rules given that differ from the file's are refused, both named."""
        land = fm.landscape_parameters.get("sigma")
        given = [
            ("--radius", self.radius_m, fm.robot_radius_m, "m"),
            (
                "--spacing",
                None if self.spacing_m is None else spacing.neuron_step(fm.map.resolution_m, fm.robot_radius_m, self.spacing_m) * fm.map.resolution_m,
                fm.spacing_m,
                "m",
            ),
            ("--sigma", self.sigma, land, ""),
            (
                "--clearance",
                None if self.clearance_m is None else api.landscape_parameters(fm.map.resolution_m * fm.neuron_step, self.clearance_m)["sigma"],
                land,
                " (as sigma)",
            ),
        ]
        for flag, value, learned, unit in given:
            if value is not None and learned is not None and abs(float(value) - float(learned)) > 1e-9:
                raise typer.BadParameter(
                    f"{flag} {value:g}{unit}, but {source} was learned with {learned:g}{unit}: learn a new feature map, or leave {flag} out"
                )
        if self.rules is not None and fm.rules != self.rules.value:
            raise typer.BadParameter(f"--rules {self.rules.value}, but {source} was learned by the {fm.rules} rules")


#: the robot radius and clearance `plan` learns with when none is given
DEFAULT_RADIUS_M = 0.3
DEFAULT_CLEARANCE_M = 0.1


@dataclass(frozen=True)
class Ends:
    """The plan's start and goal as typed (`texts`), in world metres, the goal's
    heading (rad) if given, and the frame they were given in."""

    start_m: tuple[float, float]
    goal_m: tuple[float, float]
    goal_yaw: float | None
    texts: tuple[str, str]
    cells: bool
    movingai: bool


def _ends(grid, start: str, goal: str, cells: bool, radius_m: float) -> Ends:
    """START and GOAL parsed in the user's frame and checked there, before any learning:
    on the map, and where the robot fits (Nav2's failures, each its own exit code)."""
    movingai = grid.meta.get("format") == "movingai"
    frame = "cells" if cells else "m"
    grown = maps.planning_blocked(grid, radius_m)
    points, yaw = [], None
    for what, text, outside, occupied in (
        ("START", start, StartOutsideMapError, StartOccupiedError),
        ("GOAL", goal, GoalOutsideMapError, GoalOccupiedError),
    ):
        p, heading = _pose(text, what, yaw_ok=what == "GOAL")
        if cells:
            i, j = round(p[0]), round(p[1])
            c = (i, grid.height - 1 - j) if movingai else (i, j)
        else:
            c = grid.world_to_cell(*p)
        if not grid.contains_cell(*c):
            raise outside(f"{what} {text} ({frame}) is outside the map ({grid.width} x {grid.height} cells, {_extent(grid)})")
        if grown[c[1], c[0]]:
            raise occupied(f"{what} {text} ({frame}) is {grid.why_blocked(*c, radius_m)}")
        points.append(grid.cell_center(*c) if cells else p)
        yaw = heading if heading is not None else yaw
    return Ends(points[0], points[1], yaw, (start, goal), cells, movingai)


def _pose(text: str, what: str, yaw_ok: bool) -> tuple[tuple[float, float], float | None]:
    """'x,y' (or, for the goal, 'x,y,yaw' with yaw in radians)."""
    parts = text.replace(" ", "").split(",")
    if len(parts) == 3 and yaw_ok:
        xy = _point(",".join(parts[:2]), what)
        try:
            yaw = float(parts[2])
        except ValueError:
            raise typer.BadParameter(f"{what} {text!r}: the yaw must be a number (rad)") from None
        if not math.isfinite(yaw):
            raise typer.BadParameter(f"{what} {text!r}: the yaw must be finite")
        return xy, yaw
    if len(parts) == 3:
        raise typer.BadParameter(f"{what} {text!r} must be 'x,y' (a heading only for the goal: 'x,y,yaw')")
    return _point(text, what), None


@app.command(context_settings={"ignore_unknown_options": True})
def plan(
    map_file: Path = typer.Argument(..., metavar="MAP", help="Map file: ROS map_server .yaml or MovingAI .map."),
    start: str = typer.Argument(None, help="Start 'x,y' (world metres, or cells with --cells); not with --scen."),
    goal: str = typer.Argument(None, help="Goal 'x,y', or 'x,y,yaw' with a heading in radians (world metres, or cells with --cells); not with --scen."),
    feature_map: Path = typer.Option(None, "--feature-map", "-f", help="Feature map file from `flbbinn learn` (default: learn one first)."),
    scen: Path = typer.Option(
        None,
        "--scen",
        help="A MovingAI .scen file of this .map: plan each of its queries with one feature map, check each path, and print its "
        "length against the file's optimum and its planning time.",
    ),
    bucket: list[int] = typer.Option(None, "--bucket", help="With --scen: only the queries of these buckets (repeatable)."),
    json_out: bool = typer.Option(False, "--json", help='Print {"path": [[x, y], ...], "length_m": ...} only ("length_cells" with --cells).'),
    cells: bool = typer.Option(
        False,
        "--cells",
        help="START, GOAL and the path in the map file's own cells: (i, j) is the centre of cell (i, j); for MovingAI x = column, y = row from the top.",
    ),
    radius_m: float = typer.Option(
        None,
        "--radius",
        callback=finite,
        help=f"Robot radius (m) to learn a feature map for (default {DEFAULT_RADIUS_M:g}); with --feature-map it must be the file's.",
    ),
    unknown: Unknown = typer.Option(Unknown.obstacle, help="Unknown cells of a ROS map: obstacle or free."),
    seed: int = typer.Option(0, min=0, help="Seed of the random learning missions."),
    missions: int = typer.Option(
        None, min=1, max=100_000, help="Random BINN missions to learn from when no feature map is given (default 2 under our rules, 8 under the paper's)."
    ),
    clearance_m: float = typer.Option(
        None,
        "--clearance",
        min=0.0,
        callback=finite,
        help=f"Clearance (m) the safety ring keeps beyond the robot's radius when learning here (default {DEFAULT_CLEARANCE_M:g}): the ring "
        "is this wide in cells (0 to 2), so it means the same at every resolution (a 1 m grid gets none, a 0.05 m grid two cells).",
    ),
    sigma: float = typer.Option(None, callback=finite, help="Safety threshold sigma itself, over --clearance: -1.5 no ring, -0.5 one cell, -0.1 two cells."),
    corners: bool = typer.Option(
        None,
        "--corners/--no-corners",
        help="Plan also through the free space's convex corners (never longer than the 8-connected optimum; our addition, on by default "
        "under our rules; --no-corners plans over the learned neurons alone).",
    ),
    rules: Rules = typer.Option(
        None,
        "--rules",
        help="Learn here by the paper's rules (every addition of ours off) or ours (flbbinn, the default); with --feature-map, the file's rules must match.",
    ),
    spacing_m: float = typer.Option(None, "--spacing", min=0.0, callback=finite, help=SPACING_HELP.replace("With a map: the", "When learning here: the")),
    mcap: Path = typer.Option(
        None, "--mcap", help="Also write the plan as a ROS 2 bag in MCAP storage in this new folder: /map, /plan, /start_goal, /features (needs flbbinn[ros])."
    ),
    timeout: float = typer.Option(
        None,
        "--timeout",
        min=0.001,
        callback=finite,
        help="Time budget (s) for learning and planning together; exit 7 (Nav2's TIMEOUT) when it runs out first.",
    ),
) -> None:
    """Plan a path with the feature matrix (Algorithm 3), or with --scen every query of
    a MovingAI .scen file. The path starts exactly at START and ends exactly at GOAL.
    Exit 0 with a path (every path, with --scen), 1 when no path exists (for some
    query), 3 / 4 when the start / goal is outside the map, 5 / 6 when it is occupied, 7
    when --timeout ran out (Nav2's failures), 130 when cancelled (Ctrl-C), 2 on other
    invalid input."""
    deadline = None if timeout is None else time.monotonic() + timeout
    learning = Learning(radius_m, missions, seed, clearance_m, sigma, rules, spacing_m)
    ends: Ends
    fm: api.FeatureMap
    planned: api.Plan
    try:
        grid = maps.load_map(map_file, unknown.value)  # type: ignore[arg-type]
        if scen is not None:
            _plan_scen(grid, map_file, scen, bucket, (start, goal), feature_map, json_out, learning, corners)
            return
        if start is None or goal is None:
            raise typer.BadParameter("give START and GOAL (or --scen FILE)")
        if mcap is not None:
            _check_bag_path(mcap)
        radius = featuremap.peek_radius(feature_map) if feature_map is not None else (radius_m if radius_m is not None else DEFAULT_RADIUS_M)
        ends = _ends(grid, start, goal, cells, radius)
        fm = _feature_map(grid, feature_map, learning, corners, deadline)
        if deadline is not None and time.monotonic() >= deadline:
            raise PlanTimeoutError(f"--timeout {timeout:g} s ran out before planning")
        planned = fm.plan(ends.start_m, ends.goal_m, corners=corners, goal_yaw=ends.goal_yaw)
        if planned.method == "binn":
            console.print(f"the feature matrix gave no plan ({planned.fallback}): BINN climbed the goal's field instead", highlight=False)
    except (StartBlockedError, GoalBlockedError, PlanTimeoutError) as e:
        # Nav2's failures, each its own exit code (PLAN_EXIT_CODES)
        _fail(e, PLAN_EXIT_CODES.get(type(e), 2))
    except CancelledError:
        console.print("cancelled; nothing written", style="yellow")
        raise typer.Exit(130) from None
    except PlanningError as e:
        _fail(e, 1)
    except FlbbinnError as e:
        _fail(e)
    _show_plan(grid, fm, planned, ends, json_out, mcap)


def _feature_map(grid, feature_map: Path | None, learning: Learning, corners: bool | None, deadline: float | None) -> api.FeatureMap:
    """The feature map `plan` plans over: the file's (checked against the options given),
    or one learned here within what is left of the deadline; planning through corners
    where `corners` says so (unset: as learned, on under our rules), their graph built
    now, so that a map whose corners do not fit is told at once."""
    if learning.rules in (Rules.paper, Rules.printed) and corners:
        raise typer.BadParameter(f"--corners is an addition of ours: the paper's rules (--rules {learning.rules.value}) have none")
    if feature_map is not None:
        fm = api.FeatureMap.load(feature_map, grid)
        learning.check(fm, feature_map)
    else:
        console.print("no feature map given: ", end="", highlight=False)
        fm = learning.learn(grid, None if deadline is None else max(deadline - time.monotonic(), 1e-9))
    if corners is not None:
        fm.core.set_corners(corners)
    if fm.core.params.corners or corners:
        fm.core.prepare_planning()
        if not fm.core.plans_use_corners():
            console.print(
                "the corners cannot be used here (a corner graph of over 2^26 edges, or the feature map's connect_nearest set): planning over the feature neurons alone",
                highlight=False,
            )
    return fm


def _show_plan(grid, fm: api.FeatureMap, planned: api.Plan, ends: Ends, json_out: bool, mcap: Path | None) -> None:
    """The plan on stdout, in the frame its ends were given in (JSON with --json), and as
    a bag with --mcap."""
    res, (ox, oy) = grid.resolution_m, grid.origin_m

    def shown(x: float, y: float) -> list[float]:
        if not ends.cells:
            return [float(x), float(y)]
        i, j = (x - ox) / res - 0.5, (y - oy) / res - 0.5
        if ends.movingai:
            j = grid.height - 1 - j
        return [round(v) if abs(v - round(v)) < 1e-9 else v for v in (i, j)]

    path = [shown(x, y) for x, y in planned.path_m]
    ms = planned.planning_time_s * 1e3
    if mcap is not None:
        centre = [tuple(p) for p in planned.path_m]
        try:
            rosbag.write_plan(mcap, grid, np.array(centre), centre[0], centre[-1], [tuple(p) for p in fm.neurons_m], fm.core.matrix())
        except FlbbinnError as e:
            _fail(e)
    if json_out:
        # the key carries the unit: with --cells the path and its length are in cells
        length = {"length_cells": planned.length_m / res} if ends.cells else {"length_m": planned.length_m}
        head = {"path": path} | length | {"method": planned.method, "planning_time_ms": ms}
        print(json.dumps(head | ({"goal_yaw": planned.goal_yaw} if planned.goal_yaw is not None else {})))
    else:
        # for people: metres to the millimetre (JSON keeps every digit)
        text = "[" + ", ".join(f"[{x:g}, {y:g}]" if ends.cells else f"[{x:.3f}, {y:.3f}]" for x, y in path) + "]"
        if planned.method == "binn":
            out.print(
                f"path of {len(path)} waypoints by BINN (the feature graph had no way), {planned.length_m:.2f} m, planned in {ms:.2f} ms: {text}",
                highlight=False,
            )
        else:
            via_corners = f" and {planned.corners} corners" if fm.core.plans_use_corners() else ""
            out.print(
                f"path of {len(path)} waypoints via {len(planned.feature_neurons)} feature neurons{via_corners}, {planned.length_m:.2f} m, "
                f"planned in {ms:.2f} ms: {text}",
                highlight=False,
            )
    if mcap is not None:  # on stderr: --json's stdout is the JSON alone
        console.print(f"wrote {mcap}", highlight=False)


def _plan_scen(
    grid, map_file: Path, scen: Path, bucket: list[int] | None, ends: tuple, feature_map: Path | None, json_out: bool, learning: Learning, corners: bool | None
) -> None:
    """`plan --scen`: one feature map (loaded, or learned once), every query planned and
    checked; a table (or JSON) and the exit code by whether every query got a valid path."""
    if ends[0] is not None or ends[1] is not None:
        raise typer.BadParameter("give START and GOAL, or --scen, not both")
    if grid.meta.get("format") != "movingai":
        raise typer.BadParameter(f"--scen needs a MovingAI .map; {map_file} is not one")
    queries = [q for q in maps.read_scen(scen) if not bucket or q.bucket in bucket]
    maps.check_scen_queries(grid, queries, str(scen))
    if not queries:
        raise typer.BadParameter(f"{scen}: no query{' in buckets ' + ', '.join(map(str, bucket)) if bucket else ''}")
    fm = _feature_map(grid, feature_map, learning, corners, None)
    fmap = fm.core
    doc = bscen.run_queries(fmap, grid, maps.planning_blocked(grid, fm.robot_radius_m), queries, fm.neuron_step)
    summary = doc["summary"]
    if json_out:
        print(json.dumps(doc))
    else:
        t = rtable.Table(title=f"{len(queries)} queries of {grid.source}")
        for col in ("bucket", "start", "goal", "optimum", "length", "ratio", "by", "ms", "status"):
            t.add_column(col, justify="right")
        for r in doc["queries"]:
            planned = "length" in r
            t.add_row(
                str(r["bucket"]),
                f"{r['start'][0]},{r['start'][1]}",
                f"{r['goal'][0]},{r['goal'][1]}",
                f"{r['optimal_length']:.2f}",
                f"{r['length']:.2f}" if planned else "-",
                f"{r['ratio_optimal']:.3f}" if planned and r["ratio_optimal"] is not None else "-",
                r.get("method", "-"),
                f"{r['planning_time_ms']:.2f}" if planned else "-",
                r["status"] + (f": {r['message']}" if r["status"] != "planned" else ""),
            )
        out.print(t)
        ratio, ms = summary["ratio_optimal"], summary["planning_time_ms"]
        statuses = ", ".join(f"{k.replace('_', ' ')} {v}" for k, v in sorted(summary["by_status"].items()))
        line = f"{statuses}; {summary['binn_fallbacks']} by BINN where the feature graph had no way"
        if ratio:
            line += f"; length / optimum median {ratio['median']:.3f} (max {ratio['max']:.3f}); planning median {ms['median']:.2f} ms (max {ms['max']:.2f})"
        out.print(line, highlight=False)
    if summary["by_status"].get("planned", 0) < len(queries):
        raise typer.Exit(1)
