"""Table I by the paper's protocol: robots, targets, the query's ends and (on the maps
of convex blocks) the obstacles at random, one variant a seed, every method on each."""

from __future__ import annotations

import copy
import math
from collections.abc import Callable, Iterable
from pathlib import Path

import numpy as np

from .. import _core, sim
from .._yaml import read_yaml
from ..errors import FlbbinnError, ScenarioError
from ..featuremap import largest_region
from ..maps import OccupancyMap
from ..scenario import Scenario, build_scenario, world_of
from .methods import COMPARED, RANDOM_METHODS, direction, ratio, run_methods

Progress = Callable[[str], None]


def load_data(path: Path) -> dict:
    """A scenario file's data (before validation)."""
    _, data, _ = read_yaml(path, ScenarioError)
    return data


def free_choices(sc: Scenario, fmap: _core.FeatureMap, rng: np.random.Generator, n: int, spacing: float = 3.0) -> list[tuple[int, int]]:
    """`n` cells at FLBBINN's clearance, in the largest such region, clear of every
    changing obstacle (and one cell around it) at any time, `spacing` cells apart."""
    m = sc.map
    land = fmap.landscape()
    ok = largest_region(np.ascontiguousarray(land < 0), rng) & (land >= 0)
    if sc.dynamics is not None:
        keep_out = np.zeros_like(ok)
        for s_ in sc.dynamics["sudden"] + sc.dynamics["doors"]:
            for i, j in s_["cells"]:
                keep_out[max(j - 1, 0) : j + 2, max(i - 1, 0) : i + 2] = True
        jj, ii = np.mgrid[0 : m.height, 0 : m.width]
        px, py = m.cell_center(ii, jj)
        for d in sc.dynamics["discs"]:
            (ax, ay), (bx, by) = d["from_m"], d["to_m"]
            vx, vy = bx - ax, by - ay
            L2 = max(vx * vx + vy * vy, 1e-12)
            t = np.clip(((px - ax) * vx + (py - ay) * vy) / L2, 0, 1)
            dist = np.hypot(px - (ax + t * vx), py - (ay + t * vy))
            keep_out |= dist < math.sqrt(d["lambda_m2"]) + 1.5 * m.resolution_m
        ok &= ~keep_out
    cells = np.argwhere(ok)
    out: list[tuple[int, int]] = []
    for k in rng.permutation(len(cells)):
        j, i = cells[k]
        if all(math.hypot(i - a, j - b) >= spacing for a, b in out):
            out.append((int(i), int(j)))
            if len(out) == n:
                return out
    raise FlbbinnError(f"{sc.name}: not {n} free cells {spacing} apart for a random variant")


def to_spec(data: dict, cell: tuple[int, int], m: OccupancyMap) -> list[float]:
    """A cell (0-based) in the scenario file's coordinates."""
    i, j = cell
    frame = data.get("coordinates", "world")
    if frame == "cell1":
        return [i + 1, j + 1]
    if frame == "cell":
        return [i, j]
    return list(m.cell_center(i, j))


def random_variant(path: Path, seed: int) -> Scenario:
    """The scenario at `path` with its robots, targets and query ends moved to random
    free cells and, where its static obstacles are rectangles on a map of its own size
    (the convex blocks of static, moving and sudden), each block moved by up to two
    cells; a block that touches the map's edge is a wall and stays (moving wall W of
    the moving scenario would open the way its U closes). The house keeps its walls
    (moving them would close or open its doors)."""
    data = copy.deepcopy(load_data(path))
    rng = np.random.default_rng(seed)
    data["seed"] = int(seed)
    name = data.get("name", path.stem)
    data["name"] = f"{name}-seed{seed}"
    if not name.startswith("house") and "size" in data.get("map", {}):
        w, h = data["map"]["size"]
        lo = 1 if data.get("coordinates") == "cell1" else 0
        for ob in data.get("obstacles", []):
            if "rect" in ob:
                dx, dy = (int(v) for v in rng.integers(-2, 3, size=2))
                (x0, y0), (x1, y1) = ob["rect"]
                if min(x0, x1) <= lo or min(y0, y1) <= lo or max(x0, x1) >= w - 1 + lo or max(y0, y1) >= h - 1 + lo:
                    continue
                dx = max(1 - min(x0, x1), min(dx, w - max(x0, x1)))
                dy = max(1 - min(y0, y1), min(dy, h - max(y0, y1)))
                ob["rect"] = [[x0 + dx, y0 + dy], [x1 + dx, y1 + dy]]
    # the map and its landscape first (the old positions may now be blocked)
    base = world_of(data, path)
    fmap = sim.feature_map_for(base)
    n_r, n_t = len(data["robots"]), len(data["targets"])
    cells = free_choices(base, fmap, rng, n_r + n_t + 2)
    for r, c in zip(data["robots"], cells[:n_r]):
        r["start"] = to_spec(data, c, base.map)
    data["targets"] = [to_spec(data, c, base.map) for c in cells[n_r : n_r + n_t]]
    data["features"]["query_start"] = to_spec(data, cells[-2], base.map)
    data["features"]["query_target"] = to_spec(data, cells[-1], base.map)
    return build_scenario(data, path)


def stats(values: Iterable[float | None]) -> dict:
    """n, mean, std, min and max of the values that are not None (n = 0 when none are)."""
    v = np.array([x for x in values if x is not None], dtype=float)
    if v.size == 0:
        return {"n": 0}
    return {"n": int(v.size), "mean": float(v.mean()), "std": float(v.std()), "min": float(v.min()), "max": float(v.max())}


def summarise(rows: list[dict]) -> dict:
    """Per method over the runs: successes, mean and spread of path, time, wait and
    neurons used, collisions, fallbacks; per FLBBINN method, its ratios to BINN and how
    many queries went the paper's way."""
    out: dict = {"runs": len(rows)}
    for k in RANDOM_METHODS:
        ok = [r for r in rows if r[k]["success"]]
        out[k] = {
            "success": len(ok),
            "path_length_m": stats(r[k]["path_length_m"] for r in ok),
            "mission_time_s": stats(r[k]["mission_time_s"] for r in ok),
            "wait_s": stats(r[k]["wait_s"] for r in ok),
            "neurons": stats(r[k]["neurons"] for r in rows),
            "collisions": sum(r[k]["collisions"] for r in rows),
            "fallbacks": sum(r[k]["fallback"] is not None for r in rows),
            "min_clearance_m": min((r[k]["min_clearance_m"] for r in rows if r[k]["min_clearance_m"] is not None), default=None),
            "narrow_passes": sum(r[k]["narrow_passes"] for r in rows),
        }
    for k in (m for m in COMPARED if m in RANDOM_METHODS):
        out[k]["time_ratio"] = stats(ratio(r, k, "mission_time_s") for r in rows)
        out[k]["path_ratio"] = stats(ratio(r, k, "path_length_m") for r in rows)
        out[k]["lower_time"] = sum(direction(r, k)["lower_time"] for r in rows)
        out[k]["shorter_path"] = sum(direction(r, k)["shorter_path"] for r in rows)
        out[k]["feature_neurons"] = stats(r[k]["feature_neurons"] for r in rows)
        out[k]["searched_cells"] = stats(r[k]["searched_cells"] for r in rows)
        causes: dict[str, int] = {}
        for r in rows:
            if r[k]["fallback_cause"]:
                causes[r[k]["fallback_cause"]] = causes.get(r[k]["fallback_cause"], 0) + 1
        out[k]["fallback_causes"] = causes
    return out


def random_table(path: Path, seeds: list[int], progress: Progress | None = None) -> dict:
    """The scenario at `path` over one random variant a seed: every run's row (paths
    left out) and the summary of each method."""
    rows = []
    for s in seeds:
        r = run_methods(random_variant(path, s), RANDOM_METHODS)["row"]
        for k in RANDOM_METHODS:
            r[k].pop("path_m", None)
        rows.append(r | {"seed": s})
        if progress:
            progress(f"{path.stem} seed {s}")
    return {"seeds": seeds, "rows": rows, "summary": summarise(rows)}
