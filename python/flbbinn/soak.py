"""The soak: seeded random scenarios run end to end, each checked by what must hold
whatever the scenario.

Each case is a scenario file's data (`random_scenario`). One in five is a dense team
(`dense_scenario`): rooms joined by one-cell doors, 8 to 32 robots each sent to its own
target, meeting head-on in the doors. The others: a random-rectangle map of 20 to
60 cells a side at 1 m, 1 to 6 robots and 1 to 12 targets on free cells of one region,
the default parameters (no ``parameters`` block: what a user who writes none gets), and
at random a steady or a budgeted compute model, moving discs, a sudden obstacle, a door
that closes and opens, a robot that breaks down, and feature learning with a query. A
case passes when it loads, runs without an exception, the independent checker counts
no collision of a robot that can move, every target is rescued or carries a typed
reason (``unrescued``), every deadlock and every livelock found is resolved, no robot
waits on another longer than ``WAIT_LIMIT_S``, and its wall time stays under the limit. A moving obstacle
follows its own course, so one may run into a robot that has broken down: those
collisions are counted apart (``collisions_broken_down``), not failures of the robots. Success (every target rescued, no collision) is
reported beside: a sudden obstacle may cut a target off, which the reason then says.

`flbbinn soak N --seed S --out DIR` writes ``soak.json`` (schema ``flbbinn/soak``
version 1: one row a case with its seed, outcome and problems) and, for each case
that failed a check, its scenario file under ``failed/``, so that ``flbbinn run``
reproduces it.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import yaml

from . import sim
from ._io import atomic_write_bytes
from ._version import __version__
from .errors import FlbbinnError
from .featuremap import largest_region
from .maps import planning_blocked
from .scenario import GeneratorSpec, build_scenario, generate_rectangles

SCHEMA = "flbbinn/soak"
VERSION = 1
#: a case whose run takes longer than this (wall seconds) counts as a hang
WALL_LIMIT_S = 120.0
ROBOT_RADIUS_M = 0.3


#: the share of cases that are dense teams in rooms with one-cell doors
DENSE_SHARE = 0.2
#: a robot that waited on another robot longer than this (s) counts as left waiting
WAIT_LIMIT_S = 10.0


def dense_scenario(seed: int, rng: np.random.Generator) -> dict:
    """A dense team (our issue 20): rooms of 4 x 4 free cells behind one-cell walls, each
    wall with a one-cell door, 8 to 32 robots each sent to its own target (``assignment:
    routes``) at a random cell of the rooms: robots meet head-on in the doors."""
    nx, ny = (int(v) for v in rng.integers(3, 7, size=2))
    w, h = 5 * nx + 1, 5 * ny + 1
    walls: list[dict] = []
    for k in range(nx + 1):
        x = 5 * k
        for j in range(ny):
            # one wall segment a room side, a door in it unless it is the map's edge
            door = 5 * j + 1 + int(rng.integers(0, 4)) if 0 < k < nx else None
            walls += [{"rect": [[x, y], [x + 1, y + 1]]} for y in range(5 * j, 5 * j + 6) if y != door]
    for k in range(ny + 1):
        y = 5 * k
        for i in range(nx):
            door = 5 * i + 1 + int(rng.integers(0, 4)) if 0 < k < ny else None
            walls += [{"rect": [[x, y], [x + 1, y + 1]]} for x in range(5 * i, 5 * i + 6) if x != door]
    free = [(x + 0.5, y + 0.5) for x in range(w) for y in range(h) if x % 5 and y % 5]
    n = int(rng.integers(8, min(33, len(free) // 3)))
    pick = rng.choice(len(free), size=2 * n, replace=False)
    pts = [list(free[k]) for k in pick]
    return {
        "name": f"soak-{seed}-dense",
        "seed": seed,
        "map": {"size": [w, h]},
        "obstacles": walls,
        "robots": [{"start": p, "speed_mps": 1.0, "radius_m": ROBOT_RADIUS_M} for p in pts[:n]],
        "targets": pts[n:],
        "assignment": {"method": "routes", "routes": [[i] for i in range(n)]},
        "time": {"control_period_s": 0.1, "steady": True, "max_time_s": float(20 * (w + h))},
    }


def random_scenario(seed: int) -> dict:
    """The data of one random scenario (as a scenario file holds it), fixed by `seed`."""
    rng = np.random.default_rng(seed)
    if rng.random() < DENSE_SHARE:
        return dense_scenario(seed, rng)
    w, h = (int(v) for v in rng.integers(20, 61, size=2))
    gen = {"size": [w, h], "count": int(w * h // 70), "min_side": 1, "max_side": 6, "seed": seed}
    grid = generate_rectangles(GeneratorSpec.model_validate(gen), seed, 1.0, (0.0, 0.0))
    region = largest_region(planning_blocked(grid, ROBOT_RADIUS_M), rng)
    cells = np.argwhere(region)
    n_robots, n_targets = int(rng.integers(1, 7)), int(rng.integers(1, 13))
    n_robots = min(n_robots, max(1, len(cells) // 4))
    n_targets = min(n_targets, max(1, len(cells) // 4))
    pick = cells[rng.choice(len(cells), size=n_robots + n_targets + 1, replace=len(cells) < n_robots + n_targets + 1)]
    pts = [[float(i) + 0.5, float(j) + 0.5] for j, i in pick]
    robots: list[dict] = [{"start": p, "speed_mps": round(float(rng.uniform(0.6, 1.5)), 2), "radius_m": ROBOT_RADIUS_M} for p in pts[:n_robots]]
    starts = pts[:n_robots]
    data: dict = {
        "name": f"soak-{seed}",
        "seed": seed,
        "map": {"generator": gen},
        "robots": robots,
        "targets": pts[n_robots : n_robots + n_targets],
        "time": {"control_period_s": 0.1, "max_time_s": float(10 * (w + h))},
    }
    if rng.random() < 0.5:
        data["time"]["steady"] = True
    if n_robots > 1 and rng.random() < 0.3:
        robots[0]["fail_at_s"] = round(float(rng.uniform(1.0, 30.0)), 1)
    dynamic: dict = {}

    def away_from_robots(gap: float) -> list[float] | None:
        for _ in range(20):
            j, i = cells[rng.integers(len(cells))]
            p = [float(i) + 0.5, float(j) + 0.5]
            if all(math.dist(p, q) > gap for q in starts):
                return p
        return None

    discs = []
    for _ in range(int(rng.integers(0, 3))):
        lam = round(float(rng.uniform(0.3, 2.0)), 2)
        a, b = away_from_robots(math.sqrt(lam) + ROBOT_RADIUS_M + 1.5), away_from_robots(0.0)
        if a is not None and b is not None:
            discs.append(
                {"from": a, "to": b, "lambda_m2": lam, "speed_mps": round(float(rng.uniform(0.2, 0.8)), 2), "start_s": round(float(rng.uniform(0, 10)), 1)}
            )
    if discs:
        dynamic["moving_obstacles"] = discs
    if rng.random() < 0.3:
        p = away_from_robots(3.0)
        if p is not None:
            x, y = p
            dynamic["sudden_obstacles"] = [{"shapes": [{"rect": [[x - 0.5, y - 0.5], [x + 1.5, y + 1.5]]}], "at_s": round(float(rng.uniform(2, 30)), 1)}]
    if rng.random() < 0.3:
        p = away_from_robots(3.0)
        if p is not None:
            x, y = p
            t0 = round(float(rng.uniform(2, 20)), 1)
            dynamic["doors"] = [{"shapes": [{"rect": [[x - 0.5, y - 1.5], [x + 0.5, y + 1.5]]}], "open": True, "toggles_s": [t0, t0 + 10.0]}]
    if dynamic:
        data["dynamic"] = dynamic
    if rng.random() < 0.3:
        data["features"] = {"enabled": True, "query_start": pts[0], "query_target": pts[-1]}
    return data


@dataclass
class Case:
    """One soak case: its seed, what the run gave, and the checks it failed."""

    index: int
    seed: int
    robots: int = 0
    targets: int = 0
    rescued: int = 0
    collisions: int = 0
    collisions_broken_down: int = 0
    success: bool = False
    end_reason: str | None = None
    unrescued: dict[str, int] = field(default_factory=dict)
    events: dict[str, int] = field(default_factory=dict)
    dense: bool = False
    deadlocks: int = 0
    deadlocks_resolved: int = 0
    longest_wait_s: float = 0.0
    livelocks: int = 0
    livelocks_resolved: int = 0
    wall_s: float = 0.0
    problems: list[str] = field(default_factory=list)

    @property
    def passed(self) -> bool:
        return not self.problems


def check(index: int, seed: int, wall_limit_s: float = WALL_LIMIT_S) -> tuple[Case, dict]:
    """Builds and runs case `seed`; returns what it gave and its scenario data."""
    data = random_scenario(seed)
    case = Case(index, seed, robots=len(data["robots"]), targets=len(data["targets"]), dense="assignment" in data)
    t0 = time.perf_counter()
    try:
        sc = build_scenario(data)

        def watchdog(*_) -> bool:
            return time.perf_counter() - t0 < wall_limit_s

        doc = sim.run(sc, watchdog)
    except FlbbinnError as e:
        case.problems.append(f"{type(e).__name__}: {e}")
        case.wall_s = time.perf_counter() - t0
        return case, data
    except Exception as e:  # noqa: BLE001 - the soak reports whatever escapes
        case.problems.append(f"untyped {type(e).__name__}: {e}")
        case.wall_s = time.perf_counter() - t0
        return case, data
    case.wall_s = time.perf_counter() - t0
    tot = doc["totals"]
    case.rescued, case.success, case.end_reason = tot["rescued"], bool(tot["success"]), tot["end_reason"]
    case.collisions_broken_down = tot["collisions_broken_down"]
    case.collisions = tot["collisions"] - case.collisions_broken_down
    for g in doc["targets"]:
        if g["rescued_by"] is None:
            why = g.get("unrescued") or "none"
            case.unrescued[why] = case.unrescued.get(why, 0) + 1
            if why == "none":
                case.problems.append(f"target {g['index']} not rescued and no reason given")
    for ev in doc["events"]:
        case.events[ev["kind"]] = case.events.get(ev["kind"], 0) + 1
    if case.collisions:
        case.problems.append(f"{case.collisions} collisions of robots that could move")
    case.deadlocks, case.deadlocks_resolved, case.longest_wait_s = tot["deadlocks"], tot["deadlocks_resolved"], tot["longest_wait_s"]
    if case.deadlocks_resolved < case.deadlocks:
        case.problems.append(f"{case.deadlocks - case.deadlocks_resolved} of {case.deadlocks} deadlocks not resolved")
    if case.longest_wait_s > WAIT_LIMIT_S:
        case.problems.append(f"a robot waited {case.longest_wait_s:.1f} s on another (limit {WAIT_LIMIT_S} s)")
    case.livelocks, case.livelocks_resolved = tot["livelocks"], tot["livelocks_resolved"]
    if case.livelocks_resolved < case.livelocks:
        case.problems.append(f"{case.livelocks - case.livelocks_resolved} of {case.livelocks} livelocks not resolved")
    return case, data


def run(n: int, seed: int = 0, progress: Callable[[int, Case], object] | None = None, wall_limit_s: float = WALL_LIMIT_S) -> list[tuple[Case, dict]]:
    """Cases `seed`, `seed + 1`, ... `seed + n - 1`, each checked."""
    out = []
    for k in range(n):
        case, data = check(k, seed + k, wall_limit_s)
        out.append((case, data))
        if progress:
            progress(k + 1, case)
    return out


def summary(cases: list[Case]) -> dict:
    """Counts over the cases: passed, succeeded, collisions, reasons, events."""
    reasons: dict[str, int] = {}
    events: dict[str, int] = {}
    for c in cases:
        for k, v in c.unrescued.items():
            reasons[k] = reasons.get(k, 0) + v
        for k, v in c.events.items():
            events[k] = events.get(k, 0) + v
    walls = sorted(c.wall_s for c in cases)
    return {
        "cases": len(cases),
        "passed": sum(c.passed for c in cases),
        "succeeded": sum(c.success for c in cases),
        "collisions": sum(c.collisions for c in cases),
        "cases_with_collisions": sum(c.collisions > 0 for c in cases),
        "collisions_broken_down": sum(c.collisions_broken_down for c in cases),
        "cases_with_collisions_broken_down": sum(c.collisions_broken_down > 0 for c in cases),
        "targets": sum(c.targets for c in cases),
        "rescued": sum(c.rescued for c in cases),
        "unrescued": reasons,
        "events": events,
        "dense_cases": sum(c.dense for c in cases),
        "deadlocks": sum(c.deadlocks for c in cases),
        "deadlocks_resolved": sum(c.deadlocks_resolved for c in cases),
        "longest_wait_s": max((c.longest_wait_s for c in cases), default=0.0),
        "livelocks": sum(c.livelocks for c in cases),
        "livelocks_resolved": sum(c.livelocks_resolved for c in cases),
        "wall_s": {"total": sum(walls), "max": walls[-1] if walls else 0.0},
    }


def write(out_dir: Path, seed: int, results: list[tuple[Case, dict]]) -> Path:
    """``soak.json`` and the failed cases' scenario files under ``failed/``."""
    cases = [c for c, _ in results]
    doc = {
        "schema": SCHEMA,
        "version": VERSION,
        "flbbinn_version": __version__,
        "seed": seed,
        "summary": summary(cases),
        "cases": [asdict(c) | {"passed": c.passed} for c in cases],
    }
    for c, data in results:
        if not c.passed:
            atomic_write_bytes(out_dir / "failed" / f"soak-{c.seed}.yaml", yaml.safe_dump(data, sort_keys=False).encode())
    path = out_dir / "soak.json"
    return atomic_write_bytes(path, json.dumps(doc, indent=1).encode())
