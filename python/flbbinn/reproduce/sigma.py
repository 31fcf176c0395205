"""Table III as the paper ran it: the real map with moving people and objects and sudden
obstacles, one long route across it repeated with different dynamic elements, at
sigma = -1.5, -0.5 and -0.1, by FLBBINN with the paper's method (as printed, and with
the fix its Algorithm 3 needs to run: its robots climb (7) at each sigma) and with ours
(and by Yuan et al.'s frozen model, `baselines.yuan`).

The route is the scenario's query, from the west end of the map to the east corridor.
Each repetition k draws, seeded by (seed, k): `PEOPLE` moving discs (a person or a
trolley, radius 0.3 m by equation (6)) each walking 4 m across the route at 0.4-1.0
m/s from a random time in the first 20 s, and `BOXES` sudden obstacles (0.6 m squares)
that appear on the route at a random time between 3 and 25 s; the target stays
reachable with every box in place (a draw that would cut the route is drawn again).
Learning is the scenario's own mission, once per sigma and rules, in the static map;
each repetition then starts from that learned map.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable
from pathlib import Path

import numpy as np

from .. import _core, sim
from ..baselines import yuan
from ..errors import FlbbinnError, ScenarioError
from ..maps import planning_blocked
from ..scenario import Scenario, build_scenario, with_rules
from .methods import graph_parts
from .variants import load_data, stats

Progress = Callable[[str], None]

PEOPLE = 3
BOXES = 2
#: Table III's methods: (name, the rules it learned and plans by, planned below R_rep = 1)
TABLE3_METHODS = [("printed", "printed", False), ("paper", "paper", False), ("paper_early", "paper", True), ("ours", "flbbinn", False)]
PERSON_LAMBDA_M2 = 0.09
BOX_M = 0.6


def with_sigma(path: Path, sigma: float, dynamic: dict | None = None, data: dict | None = None) -> Scenario:
    """The scenario at `path` (or its `data`) with equation (7)'s sigma at `sigma` (the
    paper's robots climb it and its checks read it; ours' safety landscape takes it
    too), and `dynamic` as its changing obstacles (a scenario file's ``dynamic``
    block)."""
    d = copy.deepcopy(data if data is not None else load_data(path))
    d["parameters"] = {**d.get("parameters", {}), "sigma": sigma}
    d["features"].pop("sigma", None)
    d["name"] = f"{d.get('name', path.stem)}-sigma{sigma:g}"
    if dynamic is not None:
        d["dynamic"] = dynamic
    return build_scenario(d, path)


def route_cells(blocked: np.ndarray, s: tuple[int, int], g: tuple[int, int]) -> list[tuple[int, int]]:
    """The 8-connected shortest way from cell `s` to cell `g` through the free cells of
    `blocked` (steepest descent of the distance from `s`, from `g` back)."""
    dist = _core.grid_distances(np.ascontiguousarray(blocked), [s])
    if not np.isfinite(dist[g[1], g[0]]):
        raise FlbbinnError(f"no way from {s} to {g}")
    h, w = dist.shape
    out = [g]
    c = g
    while c != s:
        best = min(
            ((c[0] + dx, c[1] + dy) for dx in (-1, 0, 1) for dy in (-1, 0, 1) if (dx or dy) and 0 <= c[0] + dx < w and 0 <= c[1] + dy < h),
            key=lambda q: dist[q[1], q[0]],
        )
        if dist[best[1], best[0]] >= dist[c[1], c[0]]:
            break
        c = best
        out.append(c)
    return out[::-1]


def dynamic_elements(sc: Scenario, route: list[tuple[int, int]], rng: np.random.Generator, tries: int = 100) -> dict:
    """One repetition's moving people and sudden boxes (a scenario file's ``dynamic``
    block, in the scenario's cell coordinates): see the module's docstring."""
    m = sc.map
    radius = max(r.radius_m for r in sc.spec.robots)
    blocked = planning_blocked(m, radius)
    res = m.resolution_m
    ends = (np.array(route[0]), np.array(route[-1]))
    inner = [c for c in route if min(np.hypot(*(np.array(c) - e)) for e in ends) * res > 3.0]
    if len(inner) < 10:
        raise ScenarioError(f"{sc.name}: the route is too short for dynamic elements")
    jj, ii = np.mgrid[0 : m.height, 0 : m.width]
    # a stopped person grown by its radius, the robot's and 1.5 cells more, so that no
    # corridor is left open only through a diagonal pinhole (docs/design.md)
    grow_p = (math.sqrt(PERSON_LAMBDA_M2) + radius) / res + 1.5
    grow_b = int(math.ceil(radius / res))
    half_box = BOX_M / res / 2
    s_cell, g_cell = route[0], route[-1]
    starts = [s_cell, *(m.world_to_cell(*p) for p in sc.robots_m)]

    def free_at(p: np.ndarray) -> bool:
        i, j = int(p[0]), int(p[1])
        return 0 <= i < m.width and 0 <= j < m.height and not blocked[j, i]

    def clear_walk(a: np.ndarray, b: np.ndarray) -> bool:
        n = int(np.ceil(np.hypot(*(b - a)))) + 1
        return all(free_at(a + (b - a) * t) for t in np.linspace(0.0, 1.0, n))

    def person() -> dict:
        while True:
            c = np.array(inner[rng.integers(len(inner))], dtype=float)
            ang = rng.uniform(0, math.pi)
            half = 2.0 / res * np.array([math.cos(ang), math.sin(ang)])
            a, b = (c + half, c - half) if rng.random() < 0.5 else (c - half, c + half)
            # on no robot at t = 0 (a scenario that is a collision at the start is refused):
            # the mission's robots and the route's
            gap = math.sqrt(PERSON_LAMBDA_M2) + radius + res
            apart = all(np.hypot(*(a - np.array(c, dtype=float))) * res > gap for c in starts)
            if clear_walk(a, b) and apart:
                return {
                    "from": [float(a[0]), float(a[1])],
                    "to": [float(b[0]), float(b[1])],
                    "speed_mps": float(rng.uniform(0.4, 1.0)),
                    "lambda_m2": PERSON_LAMBDA_M2,
                    "start_s": float(rng.uniform(0, 20)),
                }

    for _ in range(tries):
        people = [person() for _ in range(PEOPLE)]
        boxes = []
        # the planning grid once everything has stopped or appeared
        mask = blocked.copy()
        for p in people:
            mask |= np.hypot(ii + 0.5 - p["to"][0], jj + 0.5 - p["to"][1]) < grow_p
        for _ in range(BOXES):
            c = inner[rng.integers(len(inner))]
            x0, y0 = int(round(c[0] - half_box)), int(round(c[1] - half_box))
            x1, y1 = x0 + int(round(2 * half_box)) - 1, y0 + int(round(2 * half_box)) - 1
            boxes.append({"shapes": [{"rect": [[x0, y0], [x1, y1]]}], "at_s": float(rng.uniform(3, 25))})
            mask[max(y0 - grow_b, 0) : y1 + grow_b + 1, max(x0 - grow_b, 0) : x1 + grow_b + 1] = True
        if mask[s_cell[1], s_cell[0]] or mask[g_cell[1], g_cell[0]]:
            continue
        d = _core.grid_distances(np.ascontiguousarray(mask), [s_cell])
        if np.isfinite(d[g_cell[1], g_cell[0]]):
            return {"lookahead_s": 1.0, "moving_obstacles": people, "sudden_obstacles": boxes}
    raise ScenarioError(f"{sc.name}: no draw of {PEOPLE} people and {BOXES} boxes in {tries} that leaves the target reachable")


def table3(path: Path, sigmas: list[float], reps: int, seed: int, progress: Progress | None = None) -> dict:
    """For each sigma and rules: learn once, then the route `reps` times, each with its
    own dynamic elements (the same for every sigma and method); and Yuan et al.'s
    frozen model (no sigma: no ring) on the same runs, where scikit-learn is here."""
    data = load_data(path)
    if data.get("coordinates") != "cell":
        raise ScenarioError(f"{path}: Table III draws its dynamic elements in cells (coordinates: cell)")
    base = with_sigma(path, -0.5, data=data)
    s, g = sim.query_ends(base)
    sc_, gc_ = base.map.world_to_cell(*s), base.map.world_to_cell(*g)
    route = route_cells(planning_blocked(base.map, max(r.radius_m for r in base.spec.robots)), sc_, gc_)
    dyns = [dynamic_elements(base, route, np.random.default_rng([seed, k])) for k in range(reps)]
    out: dict = {
        "reps": reps,
        "seed": seed,
        "route_m": [list(s), list(g)],
        "route_length_m": float(sum(math.dist(a, b) for a, b in zip(route, route[1:])) * base.map.resolution_m),
        "people": PEOPLE,
        "boxes": BOXES,
        "dynamics": dyns,
        "sigma": {},
    }
    why = yuan.available()
    if why is None:
        doc, _ = sim.run_learning(base, with_query=False)
        # the tour: the mission's robots to its targets, and a robot driven along the
        # route to be run (its ends set by hand, as Yuan et al. set the tour's targets)
        along = sim.drive(base, s, g)
        tour = [r["trajectory"] for r in doc["robots"]] + [[(0.0, x, y) for x, y in along["path_m"]]]
        model, info = yuan.build(base.map, max(r.radius_m for r in base.spec.robots), tour, seed)
        yruns = [yuan.run(with_sigma(path, -0.5, dyn, data=data), model, s, g) for dyn in dyns]
        out["yuan"] = _aggregate([_summary(r) for r in yruns]) | {"model": info, "runs": [_summary(r) for r in yruns]}
    else:
        out["yuan"] = {"skipped": why}
    for sig in sigmas:
        learned = {}
        for rules in ("printed", "paper", "flbbinn"):
            sc = with_rules(with_sigma(path, sig, data=data), rules)
            _, fmap = sim.run_learning(sc, with_query=False)
            learned[rules] = fmap
        # the parts of our graph before repair: what the repair joins
        d0 = copy.deepcopy(data)
        d0["parameters"] = {**d0.get("parameters", {}), "sigma": sig}
        d0["features"] |= {"repair": False}
        _, unrepaired = sim.run_learning(build_scenario(d0, path), with_query=False)
        entry: dict = {
            "learned": {k: {"feature_neurons": len(f.neurons), "components": graph_parts(f), "r_rep": f.representativeness()} for k, f in learned.items()}
            | {"flbbinn_before_repair": {"feature_neurons": len(unrepaired.neurons), "components": graph_parts(unrepaired)}},
        }
        runs: dict[str, list] = {name: [] for name, _, _ in TABLE3_METHODS}
        for k, dyn in enumerate(dyns):
            sc_k = with_sigma(path, sig, dyn, data=data)
            for name, rules, early in TABLE3_METHODS:
                fmap = learned[rules]
                fmap.set_plan_incomplete(early or rules == "flbbinn")
                r = sim.follow_query(with_rules(sc_k, rules), fmap, s, g)
                runs[name].append(_summary(r))
            learned["paper"].set_plan_incomplete(False)
            if progress:
                progress(f"table III sigma {sig:g} run {k + 1}/{reps}")
        for name, rs in runs.items():
            if not rs:
                continue
            entry[name] = _aggregate(rs) | {"runs": rs}
        out["sigma"][f"{sig:g}"] = entry
    return out


def _summary(r: dict) -> dict:
    """One run as Table III reads it: success is the target reached with no collision."""
    return {
        "reached": bool(r.get("reached", r["success"])),
        "success": bool(r["success"]) and r["collisions"] == 0,
        "path_length_m": r["path_length_m"],
        "mission_time_s": r["mission_time_s"],
        "min_clearance_m": r["min_clearance_m"],
        "collisions": r["collisions"],
        "fallback": r.get("fallback"),
        "fallback_cause": r.get("fallback_cause"),
        "replans": r.get("replans", 0),
        # Yuan et al.'s model: no way over its features (it has no fallback)
        "no_plan": r.get("failure") is not None,
    }


def _aggregate(rs: list[dict]) -> dict:
    ok = [r for r in rs if r["success"]]
    clear = [r["min_clearance_m"] for r in rs if r["min_clearance_m"] is not None]
    return {
        "success": len(ok),
        "reached": sum(r["reached"] for r in rs),
        "path_length_m": stats(r["path_length_m"] for r in ok),
        "min_clearance_m": min(clear) if clear else None,
        "mean_min_clearance_m": float(np.mean(clear)) if clear else None,
        "collisions": sum(r["collisions"] for r in rs),
        "fallbacks": sum(r["fallback"] is not None for r in rs),
        "no_plan": sum(r["no_plan"] for r in rs),
    }
