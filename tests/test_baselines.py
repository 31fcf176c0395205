"""The methods the paper compares with: Chi et al.'s feature matrix joins what FLBBINN's
refuses, and Yuan et al.'s frozen model keeps what a changed world blocks."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import SCENARIOS
from flbbinn import _core, sim
from flbbinn.baselines import yuan
from flbbinn.baselines.chi import chi_map, gap_comparison, gap_example, narrow_passes
from flbbinn.maps import OccupancyMap, planning_blocked
from flbbinn.scenario import load_scenario


def test_chi_joins_a_pair_across_a_narrow_gap_that_flbbinn_refuses():
    grid, cells, _ = gap_example()
    n1, n2 = 0, 1  # either side of the 0.8 m gap
    chi = chi_map(grid, 0.3, cells)
    flb = _core.FeatureMap.from_neurons(planning_blocked(grid, 0.3), cells, {"beta": 1.0, "sigma": -0.5}, {"join_radius": 0})
    assert chi.matrix()[n1, n2] > 0 and flb.matrix()[n1, n2] == 0
    # both keep the way round the wall's end
    assert chi.matrix()[2, 3] > 0 and flb.matrix()[2, 3] > 0
    cmp = gap_comparison()
    c, f = cmp["chi"], cmp["flbbinn"]
    assert c["success"] and f["success"]
    # Chi et al. go through the gap (shorter, one narrow pass); FLBBINN round it, with more clearance
    assert c["narrow_passes"] == 1 and f["narrow_passes"] == 0
    assert c["path_length_m"] < f["path_length_m"]
    assert f["min_clearance_m"] > c["min_clearance_m"] + 0.1


def test_narrow_passes_counts_gaps_below_two_diameters():
    b = np.zeros((40, 60), dtype=bool)
    b[:18, 29:31] = True
    b[22:, 29:31] = True  # a 0.4 m gap at 0.1 m cells
    grid = OccupancyMap.from_blocked(b, 0.1)
    through = [[1.0, 2.0], [5.0, 2.0]]
    assert narrow_passes(grid, through, 0.3) == 1
    # wide open: a line along the bottom of a room with no wall
    open_grid = OccupancyMap.from_blocked(np.zeros((40, 60), dtype=bool), 0.1)
    assert narrow_passes(open_grid, [[1.0, 2.0], [5.0, 2.0]], 0.3) == 0
    # twice through the same gap
    assert narrow_passes(grid, [[1.0, 2.0], [5.0, 2.0], [1.0, 2.0]], 0.3) == 2


@pytest.mark.skipif(yuan.available() is not None, reason="scikit-learn is not installed")
def test_yuan_keeps_an_edge_a_sudden_obstacle_blocks_and_hits_it_where_flbbinn_succeeds():
    sc = load_scenario(SCENARIOS / "paper" / "sudden.yaml")
    doc, fmap = sim.run_learning(sc)
    model, info = yuan.build(sc.map, 0.3, [r["trajectory"] for r in doc["robots"]])
    assert info["features"] >= 4 and info["tour_edges"] > 0
    s, g = sim.query_ends(sc)
    # the frozen model plans in the static map: its plan crosses cells the L covers once it appears
    wps = model.plan(sc.map.world_to_cell(*s), sc.map.world_to_cell(*g))
    assert wps is not None
    dyn_cells = {tuple(c) for d in sc.dynamics["sudden"] for c in d["cells"]}
    crossed = False
    for (x0, y0), (x1, y1) in zip(wps, wps[1:]):
        for t in np.linspace(0, 1, 400):
            crossed |= (round(x0 + t * (x1 - x0)), round(y0 + t * (y1 - y0))) in dyn_cells
    assert crossed
    run = yuan.run(sc, model, s, g)
    assert not run["success"] and run["collisions"] == 1
    # it hit what appeared: after L1 did (4 s), at one of the sudden obstacles' cells
    assert run["collision_at_s"] >= 4.0
    cx, cy = run["collision_m"]
    near = min(np.hypot(*np.subtract(sc.map.cell_center(i, j), (cx, cy))) for i, j in dyn_cells)
    assert near < 1.0, near
    ours = doc["query"]["flbbinn"]
    assert ours["success"] and ours["collisions"] == 0
