"""Yuan et al. 2022 as the paper describes it (Table III and "Discussions of
Environmental Feature Learning"): environmental features learned in a phase of their
own from a tour to manually set targets, then frozen; a Gaussian mixture model of the
tour's poses (the title of Yuan et al.'s paper), whose component means are the
features; edges where two means see each other past the obstacles grown by the
robot's radius (no activity ring), or where the tour drove from one component to the
next and the segment misses the map's obstacles (the body may clip a corner: the
model knows no clearance); the shortest path over the graph. The robot follows that plan as it was made: the model has no update when the
world changes, so a person or a box on its way is hit, not avoided.

Where the description is silent we chose (docs/design.md): the tour is the scenario's
own mission (its robots climbing BINN to its targets in the static world, the same
trajectories FLBBINN learns from) and, in Table III, a robot driven along the route to
be run (its ends set by hand, as Yuan et al.'s tour targets are); poses every 0.2 m; scikit-learn's
``GaussianMixture`` (full covariances, seeded) with the number of components of least
BIC among 4 to 60; each mean moved to the nearest free cell; no fallback (a query whose
ends see no feature, or whose features do not join, fails); a collision ends the run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .. import _core
from ..errors import FlbbinnError
from ..maps import OccupancyMap, planning_blocked
from ..scenario import Scenario
from .chi import NO_RING, chi_params

POSE_SPACING_M = 0.2
COMPONENTS = range(4, 61)


def available() -> str | None:
    """None when scikit-learn and scipy are installed, else why not."""
    try:
        import scipy.sparse.csgraph  # noqa: F401, PLC0415 - optional: only this baseline needs them
        import sklearn.mixture  # noqa: F401, PLC0415
    except ImportError as e:
        return f"scikit-learn or scipy is not installed ({e}); pip install '.[bench]'"
    return None


def tour_poses(trajectories: list[list], spacing_m: float = POSE_SPACING_M) -> np.ndarray:
    """(n, 2) poses every `spacing_m` along each trajectory of (t, x, y) points."""
    out = []
    for tr in trajectories:
        last = None
        for _, x, y in tr:
            if last is None or math.hypot(x - last[0], y - last[1]) >= spacing_m:
                out.append((x, y))
                last = (x, y)
    return np.asarray(out, dtype=float).reshape(-1, 2)


def fit_features(poses: np.ndarray, seed: int = 0) -> tuple[np.ndarray, int]:
    """The component means of the Gaussian mixture of least BIC over `COMPONENTS`, and
    its number of components."""
    from sklearn.mixture import GaussianMixture  # noqa: PLC0415 - optional dependency

    if len(poses) < 2 * COMPONENTS.start:
        raise FlbbinnError(f"a tour of {len(poses)} poses is too short for a mixture model")
    best: tuple[float, np.ndarray, int] | None = None
    for k in COMPONENTS:
        if k > len(poses) // 2:
            break
        gm = GaussianMixture(n_components=k, covariance_type="full", random_state=seed).fit(poses)
        bic = float(gm.bic(poses))
        if best is None or bic < best[0]:
            best = (bic, gm.means_, k)
    assert best is not None
    return best[1], best[2]


@dataclass
class Model:
    """Yuan et al.'s frozen model: features (cells of the planning grid), the tour's order
    of them and the map."""

    grid: OccupancyMap
    radius_m: float
    cells: list[tuple[int, int]]
    #: feature pairs the tour drove between directly (consecutive poses' components)
    tour_edges: set[tuple[int, int]] = field(default_factory=set)

    def plan(self, s: tuple[int, int], g: tuple[int, int]) -> list[tuple[int, int]] | None:
        """The shortest way from cell `s` to cell `g` over the features: edges where two
        features see each other past the grown obstacles (no ring), or where the tour drove
        from one to the other and the segment misses the map's obstacles; the ends joined
        to the features they see; None when there is none."""
        blocked = planning_blocked(self.grid, self.radius_m)
        if blocked[s[1], s[0]] or blocked[g[1], g[0]]:
            return None
        nodes = self.cells + [c for c in (s, g) if c not in self.cells]
        vis = _core.FeatureMap.from_neurons(blocked, nodes, NO_RING, chi_params()).matrix() > 0
        # the tour's transitions where the segment misses the map's own obstacles (the
        # robot's body may still clip a corner: the model knows no clearance)
        raw = np.ascontiguousarray(self.grid.blocked)
        bare = _core.FeatureMap.from_neurons(raw, nodes, NO_RING, chi_params()).matrix() > 0 if not any(raw[c[1], c[0]] for c in nodes) else vis
        n = len(nodes)
        w = np.zeros((n, n))
        for a in range(n):
            for b in range(a + 1, n):
                tour = ((a, b) in self.tour_edges or (b, a) in self.tour_edges) and bare[a, b]
                if vis[a, b] or tour:
                    w[a, b] = w[b, a] = max(math.dist(nodes[a], nodes[b]), 1e-9)
        from scipy.sparse.csgraph import shortest_path  # noqa: PLC0415 - optional (bench extra)

        si, gi = nodes.index(s), nodes.index(g)
        dist, pred = shortest_path(w, directed=False, indices=si, return_predecessors=True)
        if not np.isfinite(dist[gi]):
            return None
        way = [gi]
        while way[-1] != si:
            way.append(int(pred[way[-1]]))
        return [nodes[k] for k in reversed(way)]


def build(grid: OccupancyMap, radius_m: float, trajectories: list[list], seed: int = 0) -> tuple[Model, dict]:
    """The frozen model: the mixture's means on the nearest free cells, with the tour's
    transitions between them; and what it is made of."""
    poses = tour_poses(trajectories)
    means, k = fit_features(poses, seed)
    blocked = planning_blocked(grid, radius_m)
    free = np.argwhere(~blocked)
    cells: list[tuple[int, int]] = []
    index_of_mean = []
    for x, y in means:
        gx, gy = grid.world_to_grid(float(x), float(y))
        j, i = free[np.argmin((free[:, 0] + 0.5 - gy) ** 2 + (free[:, 1] + 0.5 - gx) ** 2)]
        c = (int(i), int(j))
        if c not in cells:
            cells.append(c)
        index_of_mean.append(cells.index(c))
    # the tour's transitions: each trajectory's poses labelled by their nearest mean
    edges: set[tuple[int, int]] = set()
    for tr in trajectories:
        pts = tour_poses([tr])
        if len(pts) < 2:
            continue
        labels = np.argmin(((pts[:, None, :] - means[None, :, :]) ** 2).sum(axis=2), axis=1)
        for a, b in zip(labels, labels[1:]):
            fa, fb = index_of_mean[a], index_of_mean[b]
            if fa != fb:
                edges.add((min(fa, fb), max(fa, fb)))
    model = Model(grid, radius_m, cells, edges)
    return model, {"components": k, "features": len(cells), "poses": int(len(poses)), "tour_edges": len(edges)}


def _clearance(world: np.ndarray, res: float, origin: tuple[float, float], p: tuple[float, float], reach_m: float) -> float:
    """Distance (m) from point `p` to the nearest blocked cell (as a square) within `reach_m`."""
    h, w = world.shape
    gx, gy = (p[0] - origin[0]) / res, (p[1] - origin[1]) / res
    n = int(math.ceil(reach_m / res)) + 1
    i0, i1 = max(int(gx) - n, 0), min(int(gx) + n + 1, w)
    j0, j1 = max(int(gy) - n, 0), min(int(gy) + n + 1, h)
    sub = world[j0:j1, i0:i1]
    if not sub.any():
        return reach_m
    jj, ii = np.nonzero(sub)
    ii, jj = ii + i0, jj + j0
    dx = np.maximum(np.maximum(ii - gx, gx - (ii + 1)), 0.0)
    dy = np.maximum(np.maximum(jj - gy, gy - (jj + 1)), 0.0)
    return float(min(np.hypot(dx, dy).min() * res, reach_m))


def run(sc: Scenario, model: Model, start_m: tuple[float, float], goal_m: tuple[float, float], dt: float = 0.1) -> dict:
    """The frozen model's robot (the scenario's first robot's kind) from rest at
    `start_m`: one plan over the model in the static map, followed as made while the
    scenario's changing obstacles change; success is the goal reached with no
    collision (a collision ends the run)."""
    m = sc.map
    robot = sc.spec.robots[0]
    r, v = robot.radius_m, robot.speed_mps
    s, g = m.world_to_cell(*start_m), m.world_to_cell(*goal_m)
    out = {
        "success": False,
        "reached": False,
        "path_length_m": 0.0,
        "mission_time_s": None,
        "min_clearance_m": None,
        "collisions": 0,
        "fallback": None,
        "fallback_cause": None,
        "replans": 0,
    }
    wps = model.plan(s, g)
    if wps is None:
        return out | {"failure": "no way over the model's features"}
    pts = [start_m] + [m.cell_center(i, j) for i, j in wps[1:-1]] + [goal_m]
    dyn = sc.dynamics
    core_dyn = sc.core.dynamics if sc.core is not None else None
    at_s = [d.get("at_s") for d in (dyn["sudden"] if dyn else [])]
    doors = [bool(d["open"]) for d in (dyn["doors"] if dyn else [])]
    seg = [math.dist(a, b) for a, b in zip(pts, pts[1:])]
    total = sum(seg)
    clear = math.inf
    t, done = 0.0, 0.0
    while True:
        # where the robot is at time t
        d, k = done, 0
        while k < len(seg) and d > seg[k]:
            d -= seg[k]
            k += 1
        if k >= len(seg):
            p = pts[-1]
        else:
            a, b = pts[k], pts[k + 1]
            f = d / seg[k] if seg[k] > 0 else 0.0
            p = (a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]))
        world = m.blocked
        if core_dyn is not None:
            appeared = [x is not None and x <= t + 1e-9 for x in at_s]
            world = world | core_dyn.cover((m.height, m.width), m.resolution_m, m.origin_m, t, (appeared, doors))
        c = _clearance(world, m.resolution_m, m.origin_m, p, r + 2 * m.resolution_m) - r
        clear = min(clear, c)
        if c < -1e-9:
            return out | {"path_length_m": done, "min_clearance_m": clear, "collisions": 1, "collision_at_s": t, "collision_m": list(p)}
        if done >= total - 1e-12:
            return out | {"success": True, "reached": True, "path_length_m": total, "mission_time_s": t, "min_clearance_m": clear}
        if t > sc.spec.time.max_time_s:
            return out | {"path_length_m": done, "min_clearance_m": clear}
        done = min(done + v * dt, total)
        t += dt
