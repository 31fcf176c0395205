"""A MAPF benchmark instance (a MovingAI ``.map`` and one of its ``-random-N.scen``
files) as a multi-robot rescue scenario: robots at the first k starts, targets at the
goals of the first t queries (t = k unless given), in the map's own cells. The MAPF
files give each agent a distinct start and a distinct goal, so the robots start apart."""

from __future__ import annotations

import os
from pathlib import Path

from .errors import MapError, ScenarioError
from .maps import check_scen_queries, load_map, read_scen


def rescue_scenario(map_path: Path, scen_path: Path, robots: int, targets: int | None, out: Path, radius_m: float = 0.3, speed_mps: float = 1.0) -> dict:
    """The scenario data (as a scenario file holds it) for a file to be written at
    `out` (the map is named relative to it)."""
    grid = load_map(map_path)
    if grid.meta.get("format") != "movingai":
        raise MapError(f"{map_path}: not a MovingAI .map")
    queries = read_scen(scen_path)
    check_scen_queries(grid, queries, str(scen_path))
    t = robots if targets is None else targets
    for what, k in (("robots", robots), ("targets", t)):
        if not 1 <= k <= len(queries):
            raise ScenarioError(f"{scen_path}: --{what} {k}: the file has {len(queries)} agents (1 to {len(queries)})")

    def cell(p: tuple[int, int]) -> list[int]:
        return [p[0], grid.height - 1 - p[1]]

    rel = os.path.relpath(Path(map_path).resolve(), Path(out).resolve().parent)
    return {
        "schema": "flbbinn/scenario",
        "version": 1,
        "name": f"{Path(scen_path).stem}-{robots}r{t}t",
        "description": f"{robots} robots at the first starts and {t} targets at the first goals of {Path(scen_path).name} on {Path(map_path).name}",
        "coordinates": "cell",
        "map": {"file": rel},
        "robots": [{"start": cell(q.start), "radius_m": radius_m, "speed_mps": speed_mps} for q in queries[:robots]],
        "targets": [cell(q.goal) for q in queries[:t]],
        "time": {"control_period_s": 0.1, "steady": True, "max_time_s": float(20 * (grid.width + grid.height))},
    }
