"""The landscape each method's robots climb and its checks read: the paper's equation
(7) with beta > 0 under its rules (sigma shapes its robots' paths), plain BINN (2) as
the comparison, and ours' safety landscape, whose ring keeps sigma's clearance but
closes no door the robot fits through."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from conftest import SCENARIOS
from flbbinn import _core, sim
from flbbinn.errors import LoopDoesNotTerminateError, ScenarioError
from flbbinn.maps import planning_blocked
from flbbinn.scenario import PAPER_BETA, build_scenario, load_scenario, traditional_binn, with_parameters, with_rules

FIG4 = SCENARIOS / "paper" / "fig4.yaml"
STATIC = SCENARIOS / "paper" / "static.yaml"


def test_the_papers_method_climbs_equation_7_and_binn_equation_2():
    sc = load_scenario(STATIC)
    assert PAPER_BETA > 0
    for rules in ("paper", "printed"):
        paper = with_rules(sc, rules)
        assert paper.spec.field_dict()["beta"] == PAPER_BETA
        assert paper.spec.parameters.to_core(paper.spec.rules).beta == PAPER_BETA
        # its checks read that same landscape (7)
        land = sim.landscape_parameters(paper)
        assert land == paper.spec.field_dict()
        assert not sim.feature_parameters(paper).safety_landscape
    # ours: plain BINN fields, the safety landscape's ring for the checks
    assert sc.spec.field_dict()["beta"] == 0.0 and sim.landscape_parameters(sc)["beta"] == 1.0
    assert sim.feature_parameters(sc).safety_landscape
    # traditional BINN, the comparison, is equation (2) whatever the scenario's rules
    binn = traditional_binn(with_rules(sc, "paper"))
    assert binn.spec.field_dict()["beta"] == 0.0 and not binn.spec.field_dict()["seal_corners"]
    # the preset is the paper's parameters too
    pre = with_parameters(sc, preset="paper", A=None)
    assert pre.spec.field_dict()["beta"] == PAPER_BETA and pre.spec.field_dict()["A"] == 5.0


def test_sigma_changes_the_papers_robot_and_not_binn(tmp_path):
    base = load_scenario(FIG4)
    paper, binn = {}, {}
    for s in (-1.5, -0.5, -0.1):
        sc = with_parameters(with_rules(base, "paper"), sigma=s)
        doc = sim.run(sc)
        traj = np.array(doc["robots"][0]["trajectory"])[:, 1:]
        paper[s] = (round(doc["robots"][0]["path_length_m"], 6), traj.tobytes())
        b = sim.run(traditional_binn(sc))
        binn[s] = b["robots"][0]["path_length_m"]
        assert doc["totals"]["success"] and b["totals"]["success"]
    # three sigma, three different paths of the paper's robot; one of BINN's
    assert len({v[1] for v in paper.values()}) == 3
    assert paper[-0.1][0] > paper[-1.5][0]
    assert len({round(v, 9) for v in binn.values()}) == 1


def test_features_sigma_is_ours_and_refused_under_the_papers_rules(tmp_path):
    p = tmp_path / "s.yaml"
    p.write_text(FIG4.read_text().replace("  th1: 3\n", "  th1: 3\n  sigma: -0.1\n", 1).replace("features:\n", "features:\n  rules: paper\n", 1))
    with pytest.raises(ScenarioError, match="features.sigma"):
        load_scenario(p)


def test_the_printed_loop_fails_as_it_must_and_the_fixed_loop_plans():
    sc = load_scenario(FIG4)
    blocked = np.ascontiguousarray(planning_blocked(sc.map, 0.3))
    # neurons along the bottom and up the right side, from the start's corner to the
    # target's
    cells = [(5, 2), (34, 2), (37, 14), (36, 22)]
    land = sc.spec.field_dict() | {"beta": PAPER_BETA}
    s, g = (3, 3), (37, 27)
    for rules, loop in (("printed", True), ("paper", False)):
        fp = getattr(_core.FeatureParams, rules)()
        assert fp.loop_as_printed == loop and fp.is_paper
        fm = _core.FeatureMap.from_neurons(blocked, cells, land, fp)
        # R_rep < 1 with these few neurons: planned below it, the loop is what is tested
        fm.set_plan_incomplete(True)
        if loop:
            with pytest.raises(LoopDoesNotTerminateError):
                fm.plan_info(s, g)
        else:
            info = fm.plan_info(s, g)
            # no string pulling: the route runs through its neurons, each end joined to
            # its own
            assert info["waypoints"] == [s, (5, 2), (34, 2), (36, 22), g] and len(info["via"]) == 3


def door_scenario(tmp_path: Path, door_m: float, sigma: float, rules: str) -> object:
    """Two rooms of 0.1 m cells, a wall between them with a door `door_m` wide, one
    robot left of it and its target right of it."""
    n = round(door_m / 0.1)
    lo = 15 - n // 2
    wall = [{"rect": [[30, 0], [30, lo - 1]]}, {"rect": [[30, lo + n], [30, 29]]}]
    d = {
        "schema": "flbbinn/scenario",
        "version": 1,
        "name": "door",
        "seed": 1,
        "coordinates": "cell",
        "map": {"size": [61, 30], "resolution_m": 0.1},
        "obstacles": wall,
        "robots": [{"start": [8, 15], "speed_mps": 1.0, "radius_m": 0.3}],
        "targets": [[52, 15]],
        "parameters": {"sigma": sigma},
        "time": {"control_period_s": 0.1, "steady": True, "max_time_s": 60},
        "features": {"rules": rules, "query_start": [8, 15], "query_target": [52, 15]},
    }
    return build_scenario(d, tmp_path / "door.yaml")


def clear_parts(land: np.ndarray, blocked: np.ndarray) -> np.ndarray:
    """4-connected parts of the cells the checks read as clear."""
    from scipy import ndimage

    labels, _ = ndimage.label((land >= 0) & ~blocked)
    return labels


#: the ring sigma makes beside a straight wall (beta = 1, A = 10), in cells
RING = {-1.5: 0, -0.5: 1, -0.1: 2}


@pytest.mark.parametrize("sigma", [-1.5, -0.5, -0.1])
def test_a_door_one_diameter_plus_the_clearance_wide_stays_open_under_ours(tmp_path, sigma):
    pytest.importorskip("scipy")
    # 2 r + the clearance sigma asks for (its ring, 0.1 m a cell); with no ring the door
    # is one cell wider, as a door exactly the robot's width is closed by the planning
    # grid itself (a cell centre 0.3 m from both jambs is within the radius of either)
    door = 0.6 + 0.1 * RING[sigma] + (0.1 if RING[sigma] == 0 else 0.0)
    ours = door_scenario(tmp_path, door, sigma, "flbbinn")
    blocked = planning_blocked(ours.map, 0.3)
    assert blocked[15, 25:36].sum() < 11, "the planning grid leaves the door open"
    labels = clear_parts(sim.feature_map_for(ours).landscape(), blocked)
    assert labels[15, 8] and labels[15, 8] == labels[15, 52], "ours keeps the door open"
    doc = sim.run_with_features(ours)[0]
    q = doc["query"]["flbbinn"]
    assert q["success"] and q["fallback"] is None and q["collisions"] == 0
    if RING[sigma]:
        # the paper's (7) closes it: a ring on each jamb fills the door
        paper = door_scenario(tmp_path, door, sigma, "paper")
        labels = clear_parts(sim.feature_map_for(paper).landscape(), blocked)
        assert not labels[15, 8] or labels[15, 8] != labels[15, 52]
