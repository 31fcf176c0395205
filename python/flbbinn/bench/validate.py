"""The one path checker of ``flbbinn bench``, independent of every planner; plans over
neurons coarser than the map's cells are held to it too (`flbbinn.spacing`).

Frame: cell-centre coordinates, the centre of cell (i, j) at (i, j) and the cell the
closed square [i - 0.5, i + 0.5] x [j - 0.5, j + 0.5]; ``blocked`` is (height, width),
indexed [j, i]. A path is valid when it starts at the start cell's centre and ends at
the goal cell's centre (within ``tol``), stays on the map, and no segment meets the
closed square of a blocked cell. Touching a blocked square counts: a segment through
the corner where two blocked cells meet diagonally is cutting that corner, and a
diagonal step beside one blocked cell is refused exactly as in the MovingAI rules
(no corner cutting).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

#: Squares are grown by this much so that touching within rounding counts as touching.
EPS = 1e-9


@dataclass(frozen=True)
class Verdict:
    valid: bool
    reason: str = ""


def segment_hits(blocked: np.ndarray, a: tuple[float, float], b: tuple[float, float], allowed: Sequence[tuple[int, int]] = ()) -> tuple[int, int] | None:
    """A blocked cell whose closed square the segment a-b meets, or None (slab test,
    vectorised over the blocked cells of the segment's bounding box); the cells (i, j)
    in `allowed` are not hits."""
    h, w = blocked.shape
    x0, x1 = sorted((a[0], b[0]))
    y0, y1 = sorted((a[1], b[1]))
    i0, i1 = max(math.floor(x0 + 0.5 - EPS), 0), min(math.floor(x1 + 0.5 + EPS), w - 1)
    j0, j1 = max(math.floor(y0 + 0.5 - EPS), 0), min(math.floor(y1 + 0.5 + EPS), h - 1)
    if i0 > i1 or j0 > j1:
        return None
    jj, ii = np.nonzero(blocked[j0 : j1 + 1, i0 : i1 + 1])
    if ii.size == 0:
        return None
    ii, jj = ii + i0, jj + j0
    for i, j in allowed:
        keep = (ii != i) | (jj != j)
        ii, jj = ii[keep], jj[keep]
    tmin = np.zeros(ii.shape)
    tmax = np.ones(ii.shape)
    for p, d, c in ((a[0], b[0] - a[0], ii), (a[1], b[1] - a[1], jj)):
        lo, hi = c - 0.5 - EPS, c + 0.5 + EPS
        if d == 0.0:
            inside = (p >= lo) & (p <= hi)
            tmin = np.where(inside, tmin, 2.0)
            continue
        t1, t2 = (lo - p) / d, (hi - p) / d
        tmin = np.maximum(tmin, np.minimum(t1, t2))
        tmax = np.minimum(tmax, np.maximum(t1, t2))
    hit = np.nonzero(tmin <= tmax)[0]
    return (int(ii[hit[0]]), int(jj[hit[0]])) if hit.size else None


def check_path(blocked: np.ndarray, start: tuple[float, float], goal: tuple[float, float], path: Sequence[Sequence[float]], tol: float = 1e-6) -> Verdict:
    """Whether `path` (points in cell-centre coordinates) is a valid way from the centre
    of cell `start` to the centre of cell `goal` through the free cells of `blocked`."""
    pts = [(float(p[0]), float(p[1])) for p in path]
    if not pts:
        return Verdict(False, "empty path")
    if any(not (math.isfinite(x) and math.isfinite(y)) for x, y in pts):
        return Verdict(False, "a point is not finite")
    if math.dist(pts[0], start) > tol:
        return Verdict(False, f"starts at {pts[0]}, not at the start {start}")
    if math.dist(pts[-1], goal) > tol:
        return Verdict(False, f"ends at {pts[-1]}, not at the goal {goal}")
    h, w = blocked.shape
    for x, y in pts:
        if not (-0.5 <= x <= w - 0.5 and -0.5 <= y <= h - 0.5):
            return Verdict(False, f"({x:.3f}, {y:.3f}) is off the {w}x{h} map")
    if len(pts) == 1:
        hit = segment_hits(blocked, pts[0], pts[0])
        return Verdict(False, f"stands in blocked cell {hit}") if hit else Verdict(True)
    for k, (a, b) in enumerate(zip(pts, pts[1:])):
        hit = segment_hits(blocked, a, b)
        if hit is not None:
            return Verdict(False, f"segment {k} ({a[0]:.3f}, {a[1]:.3f})-({b[0]:.3f}, {b[1]:.3f}) meets blocked cell {hit}")
    return Verdict(True)


def length(path: Sequence[Sequence[float]]) -> float:
    """The polyline's Euclidean length (in the points' unit)."""
    p = np.asarray(path, dtype=float)
    return float(np.hypot(*np.diff(p, axis=0).T).sum()) if len(p) > 1 else 0.0
