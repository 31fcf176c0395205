"""Running a scenario: the Python face of the core simulator."""

from __future__ import annotations

import time
from typing import Callable

import numpy as np

from . import _core
from .maps import OccupancyMap
from .scenario import Scenario

Progress = Callable[[float, float, int, int], object]


def planning_blocked(grid: OccupancyMap, radius_m: float) -> np.ndarray:
    """The grid the planner and the field see: obstacles inflated by the robot radius."""
    return _core.inflate(np.ascontiguousarray(grid.blocked), grid.resolution_m, float(radius_m))


def simulate(scenario: Scenario, progress: Progress | None = None) -> dict:
    """Runs the scenario in the core and returns its raw outcome (a dict)."""
    spec = scenario.spec
    robots = [
        {"start_m": p, "speed_mps": r.speed_mps, "radius_m": r.radius_m, "fail_at_s": r.fail_at_s}
        for p, r in zip(scenario.robots_m, spec.robots)
    ]
    t0 = time.perf_counter()
    out = _core.simulate(
        np.ascontiguousarray(scenario.map.blocked),
        scenario.map.resolution_m,
        tuple(scenario.map.origin_m),
        robots,
        [tuple(t) for t in scenario.targets_m],
        params=spec.parameters.model_dump(),
        time=spec.time.core_dict(),
        stall_timeout_s=spec.stall_timeout_s,
        robot_margin_m=spec.robot_margin_m,
        progress=progress,
    )
    out["wall_time_s"] = time.perf_counter() - t0
    return out


def landscape(scenario: Scenario, targets: list[int] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Steady-state activity of the field with the given targets (all by default) as its
    excitatory inputs, the classic multi-target BINN landscape. Returns (activity,
    ln of its positive part), both (height, width), bottom row first."""
    spec = scenario.spec
    blocked = planning_blocked(scenario.map, max(r.radius_m for r in spec.robots))
    f = _core.Field(blocked, spec.parameters.model_dump())
    idx = range(len(scenario.targets_m)) if targets is None else targets
    f.set_targets([tuple(scenario.map.world_to_cell(*scenario.targets_m[c])) for c in idx])
    f.solve_steady(1e-12, 100_000)
    return f.activity(), f.ln_positive()
