"""Chi et al.'s feature matrix (the paper's eq. (18) discussion and Fig. 6): the same
learned feature neurons as FLBBINN's, joined wherever the straight segment between two
of them is clear of the obstacles grown by the robot's radius alone, with no activity
ring; the shortest path over that matrix. FLBBINN joins two neurons only where the
segment keeps out of the safety ring too, so it refuses narrow gaps and cut corners
that Chi et al. take.

`narrow_passes` counts where a path goes through a gap narrower than two robot
diameters, the places the paper says FLBBINN keeps its robots out of.
"""

from __future__ import annotations

import math

import numpy as np

from .. import _core
from ..maps import OccupancyMap, planning_blocked
from ..scenario import feature_params_dict

#: No activity ring: with no lateral inhibition (beta = 0) only the grown obstacles
#: themselves have negative activity, whatever sigma is.
NO_RING = {"beta": 0.0, "sigma": -1.5}


def chi_params() -> _core.FeatureParams:
    """Planning over the matrix alone (no local joins, no corners, no repair), at any
    R_rep: each end joined to every neuron it sees and the route string-pulled, over a
    landscape of the grown obstacles alone (target-free: `NO_RING` has no ring for a
    goal to change)."""
    ours_planning = {"plan_incomplete": True, "join_visible": True, "string_pull": True, "safety_landscape": True}
    return _core.FeatureParams(**(feature_params_dict(_core.FeatureParams.paper()) | ours_planning))


def chi_map(grid: OccupancyMap, radius_m: float, cells: list[tuple[int, int]]) -> _core.FeatureMap:
    """Chi et al.'s matrix over `cells` (feature neurons learned on `grid` for a robot of
    `radius_m`): two are joined where the segment between them touches only cells that
    are free of the obstacles grown by the radius."""
    blocked = planning_blocked(grid, radius_m)
    keep = [c for c in cells if not blocked[c[1], c[0]]]
    return _core.FeatureMap.from_neurons(blocked, keep, NO_RING, chi_params())


def narrow_passes(grid: OccupancyMap, path_m: list, radius_m: float, step_m: float | None = None) -> int:
    """How many times the path passes through a gap narrower than two robot diameters:
    runs of points (every `step_m`, a tenth of a cell by default) where the free width
    across the path's heading, from obstacle to obstacle of the map (not grown), is
    below 4 x `radius_m`."""
    if len(path_m) < 2:
        return 0
    res = grid.resolution_m
    step = step_m or res / 2
    blocked = grid.blocked
    limit = 4.0 * radius_m

    def free(x: float, y: float) -> bool:
        i, j = grid.world_to_cell(x, y)
        return grid.contains_cell(i, j) and not blocked[j, i]

    def reach(x: float, y: float, ux: float, uy: float) -> float:
        d = 0.0
        while d < limit:
            if not free(x + ux * d, y + uy * d):
                return d
            d += step
        return limit

    narrow_runs, inside = 0, False
    for (x0, y0), (x1, y1) in zip(path_m, path_m[1:]):
        seg = math.hypot(x1 - x0, y1 - y0)
        if seg < 1e-12:
            continue
        ux, uy = (x1 - x0) / seg, (y1 - y0) / seg
        for t in np.arange(0.0, seg, step):
            x, y = x0 + ux * t, y0 + uy * t
            width = reach(x, y, -uy, ux) + reach(x, y, uy, -ux)
            if width < limit:
                if not inside:
                    narrow_runs += 1
                inside = True
            else:
                inside = False
    return narrow_runs


def gap_example(resolution_m: float = 0.1) -> tuple[OccupancyMap, list[tuple[int, int]], tuple[tuple[int, int], tuple[int, int]]]:
    """Fig. 6's map, made by hand: a 6 m x 5 m room split by a wall with a 0.8 m gap
    (narrower than two diameters of a 0.3 m robot) and an open way round the wall's
    end; feature neurons on both sides of the gap and round the end; a query across.
    Returns (map, neuron cells, (start cell, goal cell))."""
    w, h = round(6.0 / resolution_m), round(5.0 / resolution_m)
    blocked = np.zeros((h, w), dtype=bool)
    x0, x1 = round(2.9 / resolution_m), round(3.1 / resolution_m)
    gap0, gap1 = round(1.2 / resolution_m), round(2.0 / resolution_m)
    top = round(3.0 / resolution_m)
    blocked[:gap0, x0:x1] = True
    blocked[gap1:top, x0:x1] = True
    grid = OccupancyMap.from_blocked(blocked, resolution_m, (0.0, 0.0), "fig6-gap")

    def cell(x: float, y: float) -> tuple[int, int]:
        return (round(x / resolution_m), round(y / resolution_m))

    neurons = [cell(2.0, 1.6), cell(4.0, 1.6), cell(2.3, 3.8), cell(3.7, 3.8)]
    return grid, neurons, (cell(0.8, 0.6), cell(5.2, 0.6))


def follow(grid: OccupancyMap, fmap: _core.FeatureMap, start: tuple[int, int], goal: tuple[int, int], radius_m: float, speed_mps: float = 1.4) -> dict:
    """One robot from rest at cell `start` following `fmap`'s plans to cell `goal` in
    the simulator (BINN where the matrix has no way): its path, length, min clearance,
    collisions and the narrow gaps it went through."""
    time = _core.TimeModel(control_period_s=0.1, steady=True, max_time_s=120.0)
    raw = _core.simulate(
        np.ascontiguousarray(grid.blocked),
        grid.resolution_m,
        grid.origin_m,
        [_core.Robot(grid.cell_center(*start), speed_mps=speed_mps, radius_m=radius_m)],
        [grid.cell_center(*goal)],
        _core.SimConfig(time=time),
        feature_map=fmap.copy(),
        learn=False,
        plan=True,
    ).to_dict()
    r = raw["robots"][0]
    path = [[x, y] for _, x, y in r["trajectory"]]
    return {
        "success": bool(raw["success"]),
        "path_m": path,
        "path_length_m": r["path_length_m"],
        "min_clearance_m": raw["min_clearance_m"],
        "collisions": len(raw["collisions"]),
        "narrow_passes": narrow_passes(grid, path, radius_m),
        "fallback": any(e["kind"] == "fallback" for e in raw["events"]),
    }


def gap_comparison(radius_m: float = 0.3) -> dict:
    """Chi et al. and FLBBINN (the paper's landscape (7), ring at sigma = -0.5, beta = 1)
    on `gap_example`: the two matrices over the same neurons, planned alike, and each
    one's run across the room."""
    grid, cells, (s, g) = gap_example()
    blocked = planning_blocked(grid, radius_m)
    papers = _core.FeatureParams(**(feature_params_dict(chi_params()) | {"safety_landscape": False}))
    flbbinn = _core.FeatureMap.from_neurons(blocked, cells, {"beta": 1.0, "sigma": -0.5}, papers)
    out: dict = {"neurons": [list(c) for c in cells], "start": list(s), "goal": list(g)}
    for name, fmap in (("chi", chi_map(grid, radius_m, cells)), ("flbbinn", flbbinn)):
        out[name] = follow(grid, fmap, s, g, radius_m) | {
            "edges": [[a, b] for a in range(len(cells)) for b in range(a + 1, len(cells)) if fmap.matrix()[a, b] > 0]
        }
        out[name]["landscape"] = fmap.landscape()
    return out
