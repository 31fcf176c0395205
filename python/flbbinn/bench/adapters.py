"""The planners under test, each behind one small interface.

A planner is made once per map (``prepare``: its preprocessing, timed apart) and then
asked ``plan(start, goal, budget_s)`` for each query. Points are in cell-centre
coordinates (cell (i, j) at (i, j), see ``validate``); a plan returns the path as a
list of points or raises ``PlanFailed`` with a typed reason. Every adapter plans for a
point robot on the map's own free cells (MovingAI's optima are for a point); where a
planner keeps more clearance or less than that, its note says so.

A peer that is not installed is reported by ``available()`` with the reason, and the
runner skips it with a note; nothing here imports a peer at module load.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import _core
from ..baselines.chi import chi_map
from ..errors import PlanningError
from ..featuremap import binn_path, learn_random
from ..maps import OccupancyMap

#: A cell (i, j): column, row.
Cell = tuple[int, int]
#: A plan's points in cell-centre coordinates.
Waypoints = list[tuple[float, float]]


class PlanFailed(Exception):
    """A planner returned no path: `kind` is one of no_path, start_blocked,
    goal_blocked, timeout, too_large, error."""

    def __init__(self, kind: str, message: str = ""):
        super().__init__(message or kind)
        self.kind = kind


@dataclass
class BenchMap:
    name: str
    kind: str  # "movingai" or "ros"
    blocked: np.ndarray  # (height, width), [j, i]
    resolution_m: float = 1.0
    source: str = ""

    @property
    def width(self) -> int:
        """Cells across (i)."""
        return self.blocked.shape[1]

    @property
    def height(self) -> int:
        """Cells down (j)."""
        return self.blocked.shape[0]

    @property
    def free(self) -> int:
        """How many cells are free."""
        return int((~self.blocked).sum())

    def check_ends(self, start: tuple[int, int], goal: tuple[int, int]) -> None:
        """Raises start_blocked or goal_blocked when a query's end is a blocked cell."""
        for what, c in (("start_blocked", start), ("goal_blocked", goal)):
            if self.blocked[c[1], c[0]]:
                raise PlanFailed(what)


@dataclass
class Planner:
    name: str
    note: str = ""
    params: dict = field(default_factory=dict)
    prep_info: dict = field(default_factory=dict)
    #: a remark on the last successful plan, stored as the run's message
    run_message: str | None = None
    #: a peer that times itself in its own process sets this after each plan
    reported_time_s: float | None = None

    def available(self) -> str | None:
        """None when it can run here, else why not."""
        return None

    def prepare(self, m: BenchMap, seed: int) -> dict:
        """Preprocessing on map `m` (timed apart from the queries), seeded by `seed`;
        returns what it built, for the run's record."""
        self.map = m
        return {}

    def plan(self, start: Cell, goal: Cell, budget_s: float) -> Waypoints:
        """The path from cell `start` to cell `goal` as points in cell-centre
        coordinates, within `budget_s` seconds where the planner takes a budget; raises
        `PlanFailed` with its reason."""
        raise NotImplementedError


def _needs(module: str) -> str | None:
    try:
        __import__(module)
    except Exception as e:  # noqa: BLE001 - any import failure means "not here"
        return f"{module} is not installed ({type(e).__name__}: {e}); pip install '.[bench]'"
    return None


# ------------------------------------------------------------------ ours


#: The message of a FLBBINN run whose feature graph had no way and BINN planned it.
FALLBACK_NOTE = "fell back to BINN (no way through the feature graph)"


def learn_point_robot(blocked: np.ndarray, name: str, missions: int, seed: int, sigma: float = -1.5, paper: bool = False) -> _core.FeatureMap:
    """The feature map FLBBINN's bench adapter plans over: `missions` seeded random BINN
    missions on the map's own cells (1 m cells, a point robot, the safety landscape at
    `sigma`), parts joined and detours bridged (`featuremap.learn_random`); with `paper`,
    by the paper's rules (every addition of ours off: no chains, no repair, no joins)."""
    grid = OccupancyMap.from_blocked(blocked, 1.0, (0.0, 0.0), name)
    features = _core.FeatureParams.paper() if paper else None
    return learn_random(grid, 0.0, missions=missions, seed=seed, field={"sigma": sigma}, features=features)


class MatrixPlanner(Planner):
    """A planner over a feature matrix (`self.fmap`, built by `prepare`) with the
    paper's fallback: where the matrix has no way, BINN climbs the goal's field (its
    solve counts in that query's time) and the run says so. A plan over the matrix is
    timed around the core's search (`FeatureMap.plan_info`'s `time_s`), as the crate
    peers time theirs, so the binding's conversions count for neither."""

    fmap: _core.FeatureMap

    def _prepare_fallback(self, m: BenchMap, seed: int) -> None:
        self.map = m
        self._binn = Binn()
        self._binn.prepare(m, seed)

    def plan(self, start: Cell, goal: Cell, budget_s: float) -> Waypoints:
        try:
            info = self.fmap.plan_info(start, goal)
        except PlanningError as e:
            kind = {"StartBlockedError": "start_blocked", "GoalBlockedError": "goal_blocked"}.get(type(e).__name__, "no_path")
            if kind != "no_path":
                raise PlanFailed(kind, str(e)) from None
            self.run_message = FALLBACK_NOTE
            return self._binn.plan(start, goal, budget_s)
        self.reported_time_s = info["time_s"]
        return [(float(i), float(j)) for i, j in info["waypoints"]]


class Flbbinn(MatrixPlanner):
    """Feature-matrix planning (Algorithm 3) after learning from `missions` seeded
    random BINN missions on the map (steady fields), with the safety landscape at
    sigma = -1.5 (no ring: the same point-robot clearance as the other planners). With
    `paper`, learned and planned by the paper's rules (every addition of ours off)."""

    def __init__(self, missions: int = 2, sigma: float = -1.5, corners: bool = True, paper: bool = False):
        corners = corners and not paper
        if paper:
            note = "feature matrix after K random BINN missions by the paper's rules (no chains, no repair, no local joins); BINN when the graph has no way; sigma = -1.5 (no safety ring, point robot)"
        else:
            note = "feature matrix after K random BINN missions, parts of a free region joined, detours bridged; BINN when the graph has no way; sigma = -1.5 (no safety ring, point robot)"
        if corners:
            note += "; plans also through the free space's convex corners (feature parameter corners)"
        # the defaults (corners: ours, our best) are `flbbinn`; the learned neurons alone
        # (the ablation of corners) `flbbinn-neurons`
        name = "flbbinn-paper" if paper else "flbbinn" if corners else "flbbinn-neurons"
        extra = {"corners": corners} if not paper else {"rules": "paper"}
        super().__init__(name, note, {"missions": missions, "sigma": sigma, "fallback": "binn", **extra})
        self.corners = corners
        self.paper = paper

    def prepare(self, m: BenchMap, seed: int) -> dict:
        self._prepare_fallback(m, seed)
        self.fmap = learn_point_robot(m.blocked, m.name, self.params["missions"], seed, self.params["sigma"], paper=self.paper)
        self.fmap.set_corners(self.corners)
        # the feature graph's all-pairs tables are part of preprocessing, not of a query
        tables = self.fmap.prepare_planning()
        info = {"feature_neurons": len(self.fmap.neurons), "r_rep": self.fmap.representativeness(), "tables": tables}
        if self.corners:
            info["corners"] = self.fmap.plans_use_corners()
        return info


class Chi(MatrixPlanner):
    """Chi et al.'s feature matrix (`baselines.chi`): the neurons FLBBINN learns by the
    paper's rules from `missions` random BINN missions, joined wherever the segment
    between two is clear of the map's obstacles (a point robot: no growth, no ring);
    shortest path over it; BINN when it has no way."""

    def __init__(self, missions: int = 8):
        super().__init__(
            "chi",
            "Chi et al.'s matrix over the paper-rules neurons of K random BINN missions: segments clear of obstacles, no ring; BINN when it has no way",
            {"missions": missions, "fallback": "binn"},
        )

    def prepare(self, m: BenchMap, seed: int) -> dict:
        self._prepare_fallback(m, seed)
        learned = learn_point_robot(m.blocked, m.name, self.params["missions"], seed, paper=True)
        grid = OccupancyMap.from_blocked(m.blocked, 1.0, (0.0, 0.0), m.name)
        self.fmap = chi_map(grid, 0.0, [(i, j) for _, i, j in learned.neurons])
        tables = self.fmap.prepare_planning()
        return {"feature_neurons": len(self.fmap.neurons), "r_rep": self.fmap.representativeness(), "tables": tables}


class Binn(Planner):
    """Plain BINN: the goal's field solved to its steady state (A = 10, beta = 0, with our
    kernel rule: no connection across a blocked corner), then a point robot climbs it
    by the command-neuron rule (12), no corner cutting (a stall is a failure). Planning
    time includes the field solve (one per query)."""

    def __init__(self):
        super().__init__("binn", "steady field of the goal, then climbing it (12); time includes the field solve", {"A": 10.0, "seal_corners": True})

    def plan(self, start: Cell, goal: Cell, budget_s: float) -> Waypoints:
        m = self.map
        m.check_ends(start, goal)
        cells = binn_path(m.blocked, start, goal)
        if cells is None:
            raise PlanFailed("no_path", "the climb stalled (no neighbour more active)")
        return [(float(i), float(j)) for i, j in cells]


# ------------------------------------------------------------------ exact references


class Dijkstra8(Planner):
    """Exact 8-connected shortest path, sqrt(2) diagonals, no corner cutting: the
    MovingAI optimum. scipy.sparse.csgraph over the free cells, one search per query."""

    def __init__(self):
        super().__init__("dijkstra8", "scipy.sparse.csgraph.dijkstra on the 8-connected graph, no corner cutting (the .scen optimum)")

    def available(self) -> str | None:
        return _needs("scipy")

    def prepare(self, m: BenchMap, seed: int) -> dict:
        from scipy.sparse import coo_matrix

        self.map = m
        h, w = m.blocked.shape
        free = ~m.blocked
        jj, ii = np.mgrid[0:h, 0:w]
        rows, cols, vals = [], [], []
        for dx, dy in ((1, 0), (0, 1), (1, 1), (1, -1)):
            ok = (ii + dx < w) & (jj + dy >= 0) & (jj + dy < h)
            i2, j2 = np.where(ok, ii + dx, 0), np.where(ok, jj + dy, 0)
            ok &= free & free[j2, i2]
            if dx and dy:
                # both orthogonal neighbours free: no corner cutting
                ok &= free[jj, i2] & free[j2, ii]
            src = (jj * w + ii)[ok]
            dst = (j2 * w + i2)[ok]
            cost = math.sqrt(2.0) if dx and dy else 1.0
            rows += [src, dst]
            cols += [dst, src]
            vals += [np.full(src.size, cost), np.full(src.size, cost)]
        self.graph = coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(h * w, h * w)).tocsr()
        return {"edges": int(self.graph.nnz)}

    def plan(self, start: Cell, goal: Cell, budget_s: float) -> Waypoints:
        from scipy.sparse.csgraph import dijkstra

        m = self.map
        w = m.width
        s, g = start[1] * w + start[0], goal[1] * w + goal[0]
        m.check_ends(start, goal)
        dist, pred = dijkstra(self.graph, indices=s, return_predecessors=True, limit=np.inf)
        if not np.isfinite(dist[g]):
            raise PlanFailed("no_path")
        path = [g]
        while path[-1] != s:
            path.append(int(pred[path[-1]]))
        return [(float(k % w), float(k // w)) for k in reversed(path)]


class AnyAngle(Planner):
    """The exact any-angle reference of flbbinn (visibility graph of every free cell
    centre, A*): the shortest polyline with cell-centre vertices whose segments touch
    only free cells. O(free^2): skipped above `max_free` free cells."""

    def __init__(self, max_free: int = 20_000):
        super().__init__(
            "anyangle", "exact shortest polyline over free cell centres (flbbinn's reference); maps up to 20 000 free cells", {"max_free": max_free}
        )

    def plan(self, start: Cell, goal: Cell, budget_s: float) -> Waypoints:
        m = self.map
        if m.free > self.params["max_free"]:
            raise PlanFailed("too_large", f"{m.free} free cells > {self.params['max_free']}")
        m.check_ends(start, goal)
        ref = _core.anyangle_reference(np.ascontiguousarray(m.blocked), start, goal)
        if ref is None:
            raise PlanFailed("no_path")
        return [(float(i), float(j)) for i, j in ref[0]]


# ------------------------------------------------------------------ peers


class Ompl(Planner):
    """OMPL 2 (the `ompl` wheel): a 2-D real vector space over the map, a point valid
    when every cell within 0.05 of it is free, motions checked every 0.05 cells,
    `budget_s` of planning. RRTConnect stops at its first path; RRT* and PRM* use the
    whole budget. The raw solution path is returned (not simplified)."""

    ALGOS = {"ompl-rrtconnect": "RRTConnect", "ompl-rrtstar": "RRTstar", "ompl-prmstar": "PRMstar"}

    def __init__(self, name: str):
        super().__init__(name, f"OMPL {self.ALGOS[name]}, fixed time budget, grid validity checker (0.05-cell margin)", {"algorithm": self.ALGOS[name]})

    def available(self) -> str | None:
        return _needs("ompl")

    def plan(self, start: Cell, goal: Cell, budget_s: float) -> Waypoints:
        from ompl import base as ob
        from ompl import geometric as og
        from ompl import util as ou

        ou.setLogLevel(ou.LOG_NONE)
        m = self.map
        blocked = m.blocked
        h, w = blocked.shape
        e = 0.05

        def valid(s) -> bool:
            x, y = s[0], s[1]
            i0, i1 = math.floor(x + 0.5 - e), math.floor(x + 0.5 + e)
            j0, j1 = math.floor(y + 0.5 - e), math.floor(y + 0.5 + e)
            if i0 < 0 or j0 < 0 or i1 >= w or j1 >= h:
                return False
            return not blocked[j0 : j1 + 1, i0 : i1 + 1].any()

        space = ob.RealVectorStateSpace(2)
        bounds = ob.RealVectorBounds(2)
        bounds.setLow(0, -0.5)
        bounds.setHigh(0, w - 0.5)
        bounds.setLow(1, -0.5)
        bounds.setHigh(1, h - 0.5)
        space.setBounds(bounds)
        ss = og.SimpleSetup(space)
        ss.setStateValidityChecker(valid)
        si = ss.getSpaceInformation()
        si.setStateValidityCheckingResolution(0.05 / max(w, h))
        a, b = space.allocState(), space.allocState()
        a[0], a[1] = float(start[0]), float(start[1])
        b[0], b[1] = float(goal[0]), float(goal[1])
        if not valid(a):
            raise PlanFailed("start_blocked")
        if not valid(b):
            raise PlanFailed("goal_blocked")
        ss.setStartAndGoalStates(a, b)
        ss.setPlanner(getattr(og, self.params["algorithm"])(si))
        ss.solve(float(budget_s))
        if not ss.haveExactSolutionPath():
            raise PlanFailed("timeout", f"no exact solution in {budget_s} s")
        p = ss.getSolutionPath()
        return [(p.getState(k)[0], p.getState(k)[1]) for k in range(p.getStateCount())]


class Fmm(Planner):
    """scikit-fmm: travel time from the goal by fast marching over the free cells, then
    steepest descent of it from the start over the 8 neighbours (no corner cutting),
    one cell a step, to the goal."""

    def __init__(self):
        super().__init__("skfmm", "scikit-fmm travel time from the goal, then steepest descent over 8 neighbours")

    def available(self) -> str | None:
        return _needs("skfmm")

    def plan(self, start: Cell, goal: Cell, budget_s: float) -> Waypoints:
        import skfmm

        m = self.map
        m.check_ends(start, goal)
        phi = np.ones(m.blocked.shape)
        phi[goal[1], goal[0]] = -1.0
        t = skfmm.travel_time(np.ma.MaskedArray(phi, m.blocked), np.ones(m.blocked.shape))
        T = np.ma.filled(t, np.inf).astype(float)
        T[goal[1], goal[0]] = -1.0
        if not np.isfinite(T[start[1], start[0]]):
            raise PlanFailed("no_path")
        h, w = T.shape
        blocked = m.blocked
        c = tuple(start)
        pts = [c]
        deadline = time.perf_counter() + budget_s
        while c != tuple(goal):
            if time.perf_counter() > deadline:
                raise PlanFailed("timeout")
            best = None
            for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (-1, 1), (1, -1), (-1, -1)):
                x, y = c[0] + dx, c[1] + dy
                if not (0 <= x < w and 0 <= y < h) or blocked[y, x]:
                    continue
                if dx and dy and (blocked[c[1], x] or blocked[y, c[0]]):
                    continue
                if best is None or T[y, x] < T[best[1], best[0]]:
                    best = (x, y)
            if best is None or T[best[1], best[0]] >= T[c[1], c[0]]:
                raise PlanFailed("no_path", f"the travel time has a local minimum at {c}")
            c = best
            pts.append(c)
        return [(float(x), float(y)) for x, y in pts]


class PyAstar(Planner):
    """pyastar2d with diagonals: note that it cuts corners and prices a diagonal step
    at 1, like a straight one, so its paths are often invalid here and its lengths
    measured in the Euclidean metric are longer than its cost."""

    def __init__(self):
        super().__init__("pyastar2d", "pyastar2d, allow_diagonal: cuts corners, diagonals cost 1 (invalid paths are expected)")

    def available(self) -> str | None:
        return _needs("pyastar2d")

    def prepare(self, m: BenchMap, seed: int) -> dict:
        self.map = m
        self.weights = np.where(m.blocked, np.inf, 1.0).astype(np.float32)
        return {}

    def plan(self, start: Cell, goal: Cell, budget_s: float) -> Waypoints:
        import pyastar2d

        m = self.map
        m.check_ends(start, goal)
        path = pyastar2d.astar_path(self.weights, (start[1], start[0]), (goal[1], goal[0]), allow_diagonal=True)
        if path is None:
            raise PlanFailed("no_path")
        return [(float(c), float(r)) for r, c in path]


class CratePeer(Planner):
    """A peer built by the benchmark-only crate `crates/flbbinn-bench`, run as its own
    process and fed one JSON line a query; it times itself (the pipe is not counted).
    Its binary is found at $FLBBINN_<NAME>, else in the `target/` of the source tree
    this package was installed from in place or of the current folder, else on PATH."""

    BINARY = ""
    ENV = ""

    def __init__(self, name: str, note: str, params: dict | None = None):
        super().__init__(name, note, params or {})
        self.proc: subprocess.Popen | None = None

    @classmethod
    def binary(cls) -> str | None:
        """Where the peer's binary is (None when it is not built)."""
        if os.environ.get(cls.ENV):
            return os.environ[cls.ENV]
        for root in (Path(__file__).resolve().parents[3], Path.cwd()):
            for c in (root / "target" / "release" / cls.BINARY, root / "target" / "debug" / cls.BINARY):
                if c.is_file():
                    return str(c)
        return shutil.which(cls.BINARY)

    def available(self) -> str | None:
        if self.binary() is None:
            return f"the {self.BINARY} binary is not built (cargo build --release -p flbbinn-bench), or set ${self.ENV}"
        return None

    def _map_line(self, m: BenchMap) -> dict:
        return {"width": m.width, "height": m.height, "blocked": np.flatnonzero(m.blocked.ravel()).tolist()}

    def prepare(self, m: BenchMap, seed: int) -> dict:
        self.map = m
        binary = self.binary()
        if binary is None:
            raise RuntimeError(self.available())
        proc = self.proc = subprocess.Popen([binary], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, bufsize=1)
        assert proc.stdin is not None and proc.stdout is not None  # both piped
        proc.stdin.write(json.dumps(self._map_line(m)) + "\n")
        proc.stdin.flush()
        line = proc.stdout.readline()
        if not line:
            raise RuntimeError(f"{self.BINARY} ended while reading the map")
        return json.loads(line)

    def close(self) -> None:
        """Ends the peer's process (it ends at the end of its input)."""
        proc, self.proc = self.proc, None
        if proc is not None and proc.stdin is not None:
            proc.stdin.close()
            proc.wait(timeout=30)

    def plan(self, start: Cell, goal: Cell, budget_s: float) -> Waypoints:
        m = self.map
        m.check_ends(start, goal)
        proc = self.proc
        if proc is None or proc.stdin is None or proc.stdout is None:
            raise PlanFailed("error", f"{self.BINARY} is not running (prepare first)")
        proc.stdin.write(json.dumps([start[0], start[1], goal[0], goal[1]]) + "\n")
        proc.stdin.flush()
        line = proc.stdout.readline()
        if not line:
            raise PlanFailed("error", f"{self.BINARY} ended")
        ans = json.loads(line)
        self.reported_time_s = ans["time_s"]
        if ans["path"] is None:
            raise PlanFailed("no_path")
        return [(float(p[0]), float(p[1])) for p in ans["path"]]


class Polyanya(CratePeer):
    """Polyanya (the `polyanya` crate 0.18): optimal any-angle search on a navigation mesh
    of the free space (the map's rectangle with each row's runs of blocked cells as
    rectangles grown by 0.01 cells, triangulated and merged). Its answers hug obstacle
    corners at that 0.01 margin."""

    BINARY = "flbbinn-polyanya"
    ENV = "FLBBINN_POLYANYA"

    def __init__(self, margin: float = 0.01):
        super().__init__(
            "polyanya", "Polyanya on a navigation mesh of the free space (obstacles grown by 0.01 cells); time measured in its own process", {"margin": margin}
        )

    def _map_line(self, m: BenchMap) -> dict:
        return super()._map_line(m) | {"margin": self.params["margin"]}


class AStar8(CratePeer):
    """A* on the 8-connected grid (the `pathfinding` crate): octile heuristic, stops at
    the goal, no corner cutting, diagonals sqrt(2): the goal-directed search a user runs
    for the 8-connected optimum, the fair baseline of a query's speed (dijkstra8 searches
    the whole map and stays as the `.scen` optimum's check)."""

    BINARY = "flbbinn-astar8"
    ENV = "FLBBINN_ASTAR8"

    def __init__(self) -> None:
        super().__init__("astar8", "A* (pathfinding crate), octile heuristic, stops at the goal, no corner cutting; time measured in its own process")


def _dedup(pts: list) -> list:
    out = [pts[0]]
    for p in pts[1:]:
        if math.dist(p, out[-1]) > 1e-12:
            out.append(p)
    return out


#: Learning missions of the flbbinn planner (corners, the defaults): with the corners in
#: the graph the plans' length no longer depends on how much the missions covered
#: (docs/benchmarks/query.md, second table), so it learns from fewer.
CORNERS_MISSIONS = 2


def all_planners(missions: int = 8) -> list[Planner]:
    """Every planner `flbbinn bench` compares: FLBBINN with its defaults (corners,
    learning from `CORNERS_MISSIONS`), and over its learned neurons alone learning from
    `missions` random missions (its paper-rules variant, `Flbbinn(paper=True)`, is asked
    for by name)."""
    return [
        Flbbinn(CORNERS_MISSIONS),
        Flbbinn(missions, corners=False),
        Chi(missions),
        Binn(),
        Dijkstra8(),
        AnyAngle(),
        Ompl("ompl-rrtconnect"),
        Ompl("ompl-rrtstar"),
        Ompl("ompl-prmstar"),
        Fmm(),
        PyAstar(),
        Polyanya(),
        AStar8(),
    ]
