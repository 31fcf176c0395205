"""A MovingAI ``.scen`` file's queries planned with one feature map: each path checked
by the bench's validator, its length set against the file's optimum, its planning
time measured (``flbbinn plan MAP --scen FILE``)."""

from __future__ import annotations

import statistics

import numpy as np

from .. import featuremap
from .._core import FeatureMap
from ..errors import PlanningError
from ..maps import OccupancyMap, ScenQuery
from .validate import check_path


def movingai_cell(grid: OccupancyMap, p: tuple[int, int]) -> tuple[int, int]:
    """A MovingAI cell (x = column, y = row from the top) as a grid cell (bottom row 0)."""
    return (p[0], grid.height - 1 - p[1])


def run_queries(fmap: FeatureMap, grid: OccupancyMap, blocked: np.ndarray, queries: list[ScenQuery], neuron_step: int = 1) -> dict:
    """Every query planned as `flbbinn plan` plans one (`featuremap.plan_or_climb`, the
    neurons `neuron_step` map cells apart) on the planning grid `blocked`; per query its
    result, and a summary."""
    rows = []
    for n, q in enumerate(queries):
        s, g = movingai_cell(grid, q.start), movingai_cell(grid, q.goal)
        row: dict = {"index": n, "bucket": q.bucket, "start": list(q.start), "goal": list(q.goal), "optimal_length": q.optimal_length}
        if blocked[s[1], s[0]] or blocked[g[1], g[0]]:
            rows.append(row | {"status": "end_blocked", "message": "an end is inside an obstacle or closer to one than the robot's radius"})
            continue
        try:
            p = featuremap.plan_or_climb(fmap, blocked, s, g, neuron_step)
        except PlanningError as e:
            rows.append(row | {"status": "no_path", "message": str(e)})
            continue
        verdict = check_path(blocked, s, g, [(float(i), float(j)) for i, j in p.waypoints])
        ratio = p.length / q.optimal_length if q.optimal_length > 0 else None
        rows.append(
            row
            | {
                "status": "planned" if verdict.valid else "invalid",
                "message": verdict.reason,
                "method": p.method,
                "length": p.length,
                "ratio_optimal": ratio,
                "planning_time_ms": p.planning_time_s * 1e3,
            }
        )
    return {"queries": rows, "summary": summarize(rows)}


def summarize(rows: list[dict]) -> dict:
    """Counts by status, the fallbacks, and the median and worst length ratio and the
    median planning time of the planned queries."""
    planned = [r for r in rows if r["status"] == "planned"]
    ratios = [r["ratio_optimal"] for r in planned if r["ratio_optimal"] is not None]
    times = [r["planning_time_ms"] for r in planned]
    by: dict[str, int] = {}
    for r in rows:
        by[r["status"]] = by.get(r["status"], 0) + 1
    return {
        "queries": len(rows),
        "by_status": by,
        "binn_fallbacks": sum(r.get("method") == "binn" for r in planned),
        "ratio_optimal": {"median": statistics.median(ratios), "max": max(ratios), "min": min(ratios)} if ratios else None,
        "planning_time_ms": {"median": statistics.median(times), "max": max(times)} if times else None,
    }
