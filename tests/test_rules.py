"""The paper's rules and ours: one switch (features.rules, --rules) that turns every
addition of ours off, and what the paper's rules then do."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from conftest import SCENARIOS
from flbbinn import _core, sim
from flbbinn.errors import IncompleteError, NoPathError, ScenarioError
from flbbinn.maps import planning_blocked
from flbbinn.scenario import ADDITIONS, feature_params_dict, load_scenario, with_rules

STATIC = SCENARIOS / "paper" / "static.yaml"


def cli(*args):
    return subprocess.run([sys.executable, "-m", "flbbinn.cli", *map(str, args)], capture_output=True, text=True)


def test_paper_rules_are_every_addition_off_and_ours_are_on():
    paper = with_rules(load_scenario(STATIC), "paper")
    p = sim.feature_parameters(paper)
    assert p.is_paper
    assert not any(getattr(p, k) for k in ADDITIONS)
    ours = sim.feature_parameters(load_scenario(STATIC))
    assert not ours.is_paper
    assert ours.chain and ours.repair and ours.join_radius > 0 and ours.plan_incomplete
    # the thresholds are the file's under both rules
    assert (p.th1, p.th2, round(p.th_theta_deg, 9)) == (ours.th1, ours.th2, round(ours.th_theta_deg, 9))


@pytest.mark.parametrize(
    "addition",
    ["chain: true", "repair: true", "join_radius: 60", "connect_nearest: 4", "corners: true", "plan_incomplete: true", "replan_after_fallback: true"],
)
def test_an_addition_switched_on_under_the_papers_rules_is_refused(tmp_path, addition):
    text = STATIC.read_text().replace("features:\n", f"features:\n  rules: paper\n  {addition}\n", 1)
    p = tmp_path / "s.yaml"
    p.write_text(text)
    with pytest.raises(ScenarioError, match=addition.split(":")[0]):
        load_scenario(p)


def test_the_kernel_rule_is_ours_and_off_under_the_papers_rules_or_preset(tmp_path):
    sc = load_scenario(STATIC)
    assert sc.spec.field_dict()["seal_corners"] and sc.core is not None
    paper = with_rules(sc, "paper")
    # the run's configuration follows: BINN by the paper's rules has the paper's kernel
    assert not paper.spec.field_dict()["seal_corners"]
    assert not sim.landscape_parameters(paper)["seal_corners"]
    p = tmp_path / "s.yaml"
    p.write_text(STATIC.read_text().replace("parameters: {A: 10,", "parameters: {preset: paper, A: 10,"))
    assert not load_scenario(p).spec.field_dict()["seal_corners"]
    p.write_text(STATIC.read_text().replace("features:\n", "features:\n  rules: paper\n", 1).replace("sigma: -0.5}", "sigma: -0.5, seal_corners: true}", 1))
    with pytest.raises(ScenarioError, match="seal_corners"):
        load_scenario(p)
    p.write_text(STATIC.read_text().replace("sigma: -0.5}", "sigma: -0.5, seal_corners: true}", 1))
    with pytest.raises(ScenarioError, match="seal_corners"):
        with_rules(load_scenario(p), "paper")


def test_an_addition_switched_off_under_our_rules_is_an_ablation(tmp_path):
    p = tmp_path / "s.yaml"
    p.write_text(STATIC.read_text().replace("features:\n", "features:\n  chain: false\n  join_radius: 0\n", 1))
    fp = sim.feature_parameters(load_scenario(p))
    assert not fp.chain and fp.join_radius == 0 and fp.repair and not fp.is_paper


@pytest.fixture(scope="module")
def paper_map():
    return sim.run_learning(with_rules(load_scenario(STATIC), "paper"))


def test_papers_rules_learn_without_our_additions(paper_map):
    doc, fmap = paper_map
    ours_doc, ours = sim.run_learning(load_scenario(STATIC))
    assert doc["features"]["rules"] == "paper" and ours_doc["features"]["rules"] == "flbbinn"
    # no repair by the paper's rules; the chains and the repair add neurons to ours
    assert doc["features"]["repair_added_neurons"] == 0
    assert len(ours.neurons) > len(fmap.neurons)


def test_papers_rules_plan_only_over_an_established_matrix(paper_map):
    """Below R_rep = 1 the paper's matrix is not established: every plan says so (and
    the query robot climbs BINN); with that one rule lifted, no plan searches a grid
    cell or goes through a corner."""
    doc, fmap = paper_map
    assert fmap.representativeness() < 1.0, "the test needs the static run's R_rep below 1 (it is 0.998)"
    land = fmap.landscape()
    free = np.argwhere(land >= 0)
    rng = np.random.default_rng(3)
    pairs = [tuple((int(c[1]), int(c[0])) for c in free[rng.choice(len(free), 2, replace=False)]) for _ in range(60)]
    for a, b in pairs:
        with pytest.raises(IncompleteError):
            fmap.plan_info(a, b)
    q = doc["query"]["flbbinn"]
    assert q["fallback"] == "binn" and q["plan"] is None and q["failure"] == "IncompleteError"
    # the same neurons with plans allowed before R_rep = 1 (our rule, nothing else of ours)
    sc = with_rules(load_scenario(STATIC), "paper")
    params = _core.FeatureParams(**(feature_params_dict(fmap.params) | {"plan_incomplete": True}))
    early = _core.FeatureMap.from_neurons(planning_blocked(sc.map, 0.3), [(i, j) for _, i, j in fmap.neurons], sim.landscape_parameters(sc), params)
    planned = 0
    for a, b in pairs:
        try:
            info = early.plan_info(a, b)
        except IncompleteError:
            pytest.fail("plan_incomplete is on")
        except NoPathError:
            continue
        planned += 1
        assert info["searched_cells"] == 0 and info["corners"] == 0
    assert planned >= 30


def test_rules_on_the_command_line(tmp_path):
    r = cli("learn", STATIC, "--rules", "paper", "-o", tmp_path / "fm.json")
    assert r.returncode == 0, r.stderr
    doc = json.loads((tmp_path / "fm.json").read_text())
    assert doc["rules"] == "paper" and doc["feature_parameters"]["join_radius"] == 0
    # a feature map learned by the paper's rules plans by them: R_rep < 1, so no plan over
    # the matrix, and the robot's way is BINN's, as the paper's robots do
    ros = tmp_path / "map.yaml"
    from flbbinn import write_ros

    write_ros(load_scenario(STATIC).map, ros)
    r = cli("plan", ros, "5,5", "60,60", "-f", tmp_path / "fm.json", "--json")
    assert r.returncode == 0 and "R_rep" in r.stderr and "IncompleteError" not in r.stdout
    assert json.loads(r.stdout)["method"] == "binn"
    r = cli("plan", ros, "5,5", "60,60", "-f", tmp_path / "fm.json", "--rules", "flbbinn")
    assert r.returncode == 2 and "paper rules" in r.stderr
    r = cli("plan", ros, "5,5", "60,60", "--rules", "paper", "--corners")
    assert r.returncode == 2 and "addition" in r.stderr
    r = cli("run", SCENARIOS / "paper" / "static.yaml", "--rules", "nonsense")
    assert r.returncode == 2


def test_fallback_on_an_incomplete_matrix_is_still_a_no_path_error():
    # code that catches NoPathError (the bench's fallback to BINN) catches this too
    assert issubclass(IncompleteError, NoPathError)
