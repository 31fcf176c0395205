"""Multi-robot instances of ``flbbinn bench``: random robots and targets on a map, the
activity-based assignment of equations (9)-(11) against the Hungarian optimum.

Each instance puts `robots` robots and `targets` targets at random cells of the map's
largest free region (point robots, seeded) and runs the rescue in the simulator with
converged BINN fields. Reported: the assignment's cost on the path-distance matrix
(robot start to target, 8-connected), total and the largest robot's share, for the
activity comparison's first choice and for the Hungarian optimum (each robot at most
ceil(targets / robots) targets), and the distances the robots then drove.
"""

from __future__ import annotations

import math

import numpy as np

from .. import _core
from ..featuremap import largest_region
from ..scenario import Parameters
from .adapters import BenchMap


def per_robot(dist: list[list[float]], choice: list, robots: int) -> list[float]:
    """Each robot's summed start-to-target distance under an assignment."""
    out = [0.0] * robots
    for c, i in enumerate(choice):
        if i is not None and math.isfinite(dist[c][i]):
            out[i] += dist[c][i]
    return out


def run_instance(m: BenchMap, rng: np.random.Generator, robots: int = 3, targets: int = 6) -> dict:
    """One random instance: `robots` robots and `targets` targets in the largest free
    region, assigned by comparing activity and by the optimum, then simulated."""
    cells = np.argwhere(largest_region(m.blocked, rng))
    pick = cells[rng.choice(len(cells), size=robots + targets, replace=False)]
    pts = [(int(i) + 0.5, int(j) + 0.5) for j, i in pick]
    raw = _core.simulate(
        np.ascontiguousarray(m.blocked),
        1.0,
        (0.0, 0.0),
        [_core.Robot(p, speed_mps=1.0, radius_m=0.0) for p in pts[:robots]],
        pts[robots:],
        _core.SimConfig(
            params=Parameters().to_core(),
            time=_core.TimeModel(control_period_s=0.5, steady=True, max_time_s=20.0 * (m.width + m.height)),
            stall_timeout_s=5.0,
        ),
    ).to_dict()
    dist = raw["distance_m"]
    act = [t["first_assigned_to"] for t in raw["targets"]]
    a, o = per_robot(dist, act, robots), per_robot(dist, raw["optimal_assignment"], robots)
    driven = [r["path_length_m"] for r in raw["robots"]]
    return {
        "robots": robots,
        "targets": targets,
        "cells": [[int(i), int(j)] for j, i in pick],
        "assigned_by_activity": sum(x is not None for x in act),
        "activity_total": sum(a),
        "activity_max": max(a),
        "optimal_total": sum(o),
        "optimal_max": max(o),
        "driven_total": sum(driven),
        "driven_max": max(driven),
        "success": bool(raw["success"]),
    }
