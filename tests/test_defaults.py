"""Our best is the default: `flbbinn.learn` and `FeatureMap.plan` with no options never
plan longer than the 8-connected optimum, on random maps with one-cell doors and
diagonal pinholes, and every segment of a plan is clear."""

from __future__ import annotations

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import flbbinn
from flbbinn import _core
from flbbinn.bench.validate import segment_hits
from flbbinn.maps import planning_blocked


def _map(seed: int) -> np.ndarray:
    """A 40 x 30 map: walls across with one-cell doors, blocks, and diagonal pinholes
    (two blocked cells touching at a corner, the cells beside them free)."""
    rng = np.random.default_rng(seed)
    b = np.zeros((30, 40), bool)
    for _ in range(rng.integers(1, 4)):
        x = int(rng.integers(5, 35))
        b[:, x] = True
        for _ in range(rng.integers(1, 3)):
            b[int(rng.integers(0, 30)), x] = False  # a one-cell door
    for _ in range(rng.integers(2, 6)):
        x, y = int(rng.integers(0, 36)), int(rng.integers(0, 26))
        b[y : y + int(rng.integers(1, 5)), x : x + int(rng.integers(1, 5))] = True
    for _ in range(rng.integers(1, 5)):
        x, y = int(rng.integers(1, 38)), int(rng.integers(1, 28))
        b[y, x] = b[y + 1, x + 1] = True  # a diagonal pinhole between them
        b[y + 1, x] = b[y, x + 1] = False
    return b


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 10_000))
def test_default_plans_are_never_longer_than_the_8_connected_optimum(seed):
    b = _map(seed)
    m = flbbinn.OccupancyMap.from_blocked(b, 1.0)
    try:
        fm = flbbinn.learn(m, robot_radius_m=0.0, seed=seed)
    except flbbinn.errors.MapError:
        return  # too few free cells in one region to learn on
    grown = planning_blocked(m, 0.0)
    free = np.argwhere(~grown)
    rng = np.random.default_rng(seed + 1)
    checked = 0
    for _ in range(12):
        (j0, i0), (j1, i1) = free[rng.choice(len(free), 2, replace=False)]
        opt = _core.grid_distances(np.ascontiguousarray(grown), [(int(i0), int(j0))])[j1, i1]
        s, g = m.cell_center(int(i0), int(j0)), m.cell_center(int(i1), int(j1))
        try:
            p = fm.plan(s, g)
        except flbbinn.errors.NoPathError:
            assert not np.isfinite(opt), f"{s} -> {g}: no plan, 8-connected {opt}"
            continue
        assert np.isfinite(opt), f"{s} -> {g}: planned across parts"
        assert p.length_m <= opt + 1e-9, f"seed {seed}: {s} -> {g}: {p.length_m} > 8-connected {opt} ({p.method})"
        pts = [(x - 0.5, y - 0.5) for x, y in p.path_m]
        for a, c in zip(pts, pts[1:]):
            assert segment_hits(grown, a, c) is None, f"seed {seed}: {a} -> {c} not clear"
        checked += 1
    assert checked > 0
