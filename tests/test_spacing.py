"""Neurons at their own spacing (issue 15): a conservative neural grid, plans checked on
the map's own cells, a fallback where the neurons close a passage the robot fits."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import flbbinn
from conftest import MAPS
from flbbinn import spacing
from flbbinn.bench.validate import check_path
from flbbinn.maps import OccupancyMap, planning_blocked


@settings(max_examples=60, deadline=None)
@given(arrays(np.bool_, st.tuples(st.integers(1, 23), st.integers(1, 23))), st.integers(1, 6))
def test_a_neuron_is_free_only_where_every_cell_it_stands_for_is(blocked, step):
    neurons = spacing.coarsen(blocked, step)
    h, w = blocked.shape
    assert neurons.shape == (-(-h // step), -(-w // step))
    for nj, ni in np.ndindex(*neurons.shape):
        block = blocked[nj * step : (nj + 1) * step, ni * step : (ni + 1) * step]
        inside = block.shape == (step, step)
        assert neurons[nj, ni] == (not inside or bool(block.any()))
        if not neurons[nj, ni]:
            i, j = spacing.neuron_cell((ni, nj), step)
            assert not blocked[j, i]


def test_the_step_is_the_spacing_in_whole_cells():
    assert spacing.step_for(0.05, spacing.default_spacing_m(0.3)) == 2
    assert spacing.step_for(0.03, 0.1) == 3
    assert spacing.step_for(1.0, 0.1) == 1 and spacing.step_for(0.05, 0.0) == 1


def _house():
    return flbbinn.load_map(MAPS / "ros" / "aws-small-house" / "map.yaml")


def test_plans_over_coarser_neurons_are_valid_on_the_maps_own_cells():
    m = _house()
    fm = flbbinn.learn(m, robot_radius_m=0.3, missions=4, seed=2)
    assert fm.neuron_step == 2 and fm.spacing_m == 0.1 and "0.1 m apart" in repr(fm)
    # learned on the known part of the map; the plans' cells are its cells
    m = fm.map
    fine = planning_blocked(m, 0.3)
    # the neural grid is far smaller than the map's, and the feature neurons lie on it
    assert len(fm.core.neurons) > 0 and fm.core.landscape().shape == ((m.height + 1) // 2, (m.width + 1) // 2)
    rng = np.random.default_rng(0)
    free = np.argwhere(~fine)
    planned = 0
    for _ in range(12):
        (ja, ia), (jb, ib) = free[rng.choice(len(free), 2, replace=False)]
        p = fm.plan(m.cell_center(ia, ja), m.cell_center(ib, jb))
        cells = [(float(i), float(j)) for i, j in p.path_cells]
        assert check_path(fine, (ia, ja), (ib, jb), cells).valid, (p, p.fallback)
        planned += p.method == "flbbinn"
    assert planned >= 6


def test_where_the_neurons_close_a_passage_the_robot_fits_binn_climbs_the_maps_cells():
    # 2 cm cells, a wall with a 0.68 m door: a 0.3 m robot fits, with 4 cells (0.08 m)
    # of free way left in it once the wall is grown by its radius, fewer than its
    # neurons' 5 cells (0.1 m), so no free neuron is left in the door
    b = np.zeros((100, 200), dtype=bool)
    b[:, 98:102] = True
    b[40:74, 98:102] = False
    m = OccupancyMap.from_blocked(b, 0.02, (0.0, 0.0))
    fm = flbbinn.learn(m, robot_radius_m=0.3, missions=3, seed=0)
    assert fm.neuron_step == 5
    door_neurons = fm.neural_grid[:, 98 // 5 : 102 // 5 + 1]
    assert door_neurons.all()  # the neural grid has the door shut
    p = fm.plan((0.5, 1.0), (3.5, 1.0))
    assert p.method == "binn" and p.fallback is not None
    fine = planning_blocked(m, 0.3)
    s, g = m.world_to_cell(0.5, 1.0), m.world_to_cell(3.5, 1.0)
    assert check_path(fine, s, g, [(float(i), float(j)) for i, j in p.path_cells]).valid
    # with a neuron a cell the feature graph itself goes through
    fm1 = flbbinn.learn(m, robot_radius_m=0.3, missions=3, seed=0, spacing_m=0)
    assert fm1.neuron_step == 1


def test_an_end_beside_a_wall_joins_the_nearest_neuron_it_sees():
    b = np.zeros((30, 30), dtype=bool)
    b[:, 0:3] = True
    # cell (3, 10) is free, its neuron (step 2: cells 2-3) is not
    neurons = spacing.coarsen(b, 2)
    assert neurons[5, 1]
    assert spacing.join_end(b, neurons, (3, 10), 2) in {(2, 4), (2, 5), (2, 6)}
    assert spacing.join_end(b, neurons, (8, 8), 2) == (4, 4)


def test_a_spaced_feature_map_saves_loads_and_plans_alike_from_the_command_line(tmp_path):
    m = _house()
    fm = flbbinn.learn(m, robot_radius_m=0.3, missions=2, seed=1)
    f = fm.save(tmp_path / "fm.json")
    doc = json.loads(f.read_text())
    # the file names the grid it was learned on: the known part of the map
    assert doc["neuron_step"] == 2 and doc["map"]["width"] == m.known_part().width < m.width
    again = flbbinn.FeatureMap.load(f, m)
    assert again.neuron_step == 2 and np.array_equal(again.neurons_m, fm.neurons_m)
    start, goal = (-8.4, -2.6), (7.9, -1.0)
    p = fm.plan(start, goal)
    assert np.array_equal(again.plan(start, goal).path_m, p.path_m)
    house = MAPS / "ros" / "aws-small-house" / "map.yaml"
    r = subprocess.run(
        [sys.executable, "-m", "flbbinn.cli", "plan", str(house), "-8.4,-2.6", "7.9,-1.0", "--json", "-f", str(f)], capture_output=True, text=True
    )
    assert r.returncode == 0, r.stderr
    assert np.allclose(json.loads(r.stdout)["path"], p.path_m)
