"""Feature maps: learned, saved, loaded back whole, edited; `flbbinn learn` and `plan`."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

import flbbinn
from conftest import SCENARIOS
from flbbinn import featuremap
from flbbinn.errors import FlbbinnError, MapError, NoPathError, StartBlockedError


@pytest.fixture(scope="module")
def learned(tmp_path_factory):
    sc = flbbinn.load_scenario(SCENARIOS / "paper" / "static.yaml")
    doc, fmap = flbbinn.run_with_features(sc)
    d = tmp_path_factory.mktemp("fm")
    field = {**sc.spec.parameters.field_dict(), "beta": 1.0}
    featuremap.save(d / "fm.json", fmap, sc.map, 0.3, field)
    flbbinn.write_ros(sc.map, d / "map.yaml")
    return sc, fmap, d


def test_save_and_load_round_trip(learned):
    sc, fmap, d = learned
    back, doc = featuremap.load(d / "fm.json", sc.map)
    assert [n[1:] for n in back.neurons] == [n[1:] for n in fmap.neurons]
    assert np.array_equal(back.matrix(), fmap.matrix())
    assert back.representativeness() == fmap.representativeness()
    assert doc["schema"] == "flbbinn/feature-map" and len(doc["feature_neurons"]) == len(fmap.neurons)


def test_an_edited_map_loads_as_edited_and_a_foreign_map_is_refused(learned, tmp_path):
    sc, fmap, d = learned
    doc = json.loads((d / "fm.json").read_text())
    doc["feature_neurons"] = doc["feature_neurons"][:-1]
    (tmp_path / "e.json").write_text(json.dumps(doc))
    back, _ = featuremap.load(tmp_path / "e.json", sc.map)
    assert len(back.neurons) == len(fmap.neurons) - 1
    other = flbbinn.OccupancyMap.from_blocked(np.zeros((70, 70), bool))
    with pytest.raises(MapError, match="learned on another map"):
        featuremap.load(d / "fm.json", other)
    doc["feature_neurons"].append({"cell": [20, 25]})  # inside block A
    (tmp_path / "b.json").write_text(json.dumps(doc))
    with pytest.raises(FlbbinnError, match="feature neuron .* is inside an obstacle"):
        featuremap.load(tmp_path / "b.json", sc.map)


def test_plans_are_clear_and_failures_typed(learned):
    sc, fmap, _ = learned
    land = fmap.landscape()
    rng = np.random.default_rng(1)
    free = np.argwhere(land >= 0)
    planned = 0
    for _ in range(60):
        (j0, i0), (j1, i1) = free[rng.integers(len(free), size=2)]
        try:
            wps, via, length = fmap.plan((int(i0), int(j0)), (int(i1), int(j1)))
        except NoPathError:
            continue
        planned += 1
        assert wps[0] == (i0, j0) and wps[-1] == (i1, j1)
        for (a, b), (c, e) in zip(wps, wps[1:]):
            # an independent dense sample of each segment stays on non-negative cells
            for t in np.linspace(0, 1, 400):
                x, y = a + 0.5 + t * (c - a), b + 0.5 + t * (e - b)
                assert land[int(np.floor(y)), int(np.floor(x))] >= 0
        assert length >= np.hypot(i1 - i0, j1 - j0) - 1e-9
    assert planned >= 50
    with pytest.raises(StartBlockedError):
        fmap.plan((20, 25), (1, 1))


def cli(*args):
    return subprocess.run([sys.executable, "-m", "flbbinn.cli", *map(str, args)], capture_output=True, text=True)


def test_learn_and_plan_commands(learned, tmp_path):
    sc, fmap, d = learned
    r = cli("learn", SCENARIOS / "paper" / "static.yaml", "--out", tmp_path / "fm.json")
    assert r.returncode == 0, r.stderr
    r = cli("plan", d / "map.yaml", "34.5,1.5", "59.5,51.5", "--feature-map", tmp_path / "fm.json", "--json")
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert doc["path"][0] == [34.5, 1.5] and doc["path"][-1] == [59.5, 51.5]
    assert doc["length_m"] >= np.hypot(25, 50)
    # a start inside block A is named in the user's frame, with Nav2's START_OCCUPIED as
    # the exit code (5); a malformed point is other invalid input (2)
    r = cli("plan", d / "map.yaml", "20.5,25.5", "59.5,51.5", "--feature-map", tmp_path / "fm.json")
    assert r.returncode == 5 and "START 20.5,25.5 (m) is inside an obstacle" in r.stderr
    r = cli("plan", d / "map.yaml", "1,2,3", "59.5,51.5")
    assert r.returncode == 2
    # off-centre ends are where the path starts and ends; a goal heading is the last pose's
    r = cli("plan", d / "map.yaml", "34.31,1.62", "59.73,51.48,1.25", "--feature-map", tmp_path / "fm.json", "--json")
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert doc["path"][0] == [34.31, 1.62] and doc["path"][-1] == [59.73, 51.48] and doc["goal_yaw"] == 1.25
    # a feature map plans as it was learned: another radius, spacing or sigma is refused,
    # both values named
    for opt, value, named in (("--radius", "0.22", "0.3"), ("--sigma", "-0.1", "-0.5")):
        r = cli("plan", d / "map.yaml", "34.5,1.5", "59.5,51.5", "--feature-map", tmp_path / "fm.json", opt, value)
        assert r.returncode == 2 and opt in r.stderr and value in r.stderr and named in r.stderr, r.stderr
    r = cli("plan", d / "map.yaml", "34.5,1.5", "59.5,51.5", "--feature-map", tmp_path / "fm.json", "--radius", "0.3")
    assert r.returncode == 0, r.stderr


def test_plan_on_a_movingai_map_in_its_own_cells(maps_dir):
    r = cli("plan", maps_dir / "movingai" / "den312d.map", "51,59", "55,22", "--cells", "--json", "--sigma", "-1.5", "--missions", "12")
    assert r.returncode == 0, r.stderr
    assert "learning from 12 random BINN missions" in r.stderr
    doc = json.loads(r.stdout)
    assert doc["path"][0] == [51, 59] and doc["path"][-1] == [55, 22]
    # in cells, under a key that says so
    assert "length_m" not in doc
    assert abs(doc["length_cells"] - sum(np.hypot(*np.subtract(a, b)) for a, b in zip(doc["path"], doc["path"][1:]))) < 1e-6
    m = flbbinn.read_movingai(maps_dir / "movingai" / "den312d.map")
    for x, y in doc["path"]:
        assert not m.blocked[m.height - 1 - y, x]


def test_compare_reports_both_methods(tmp_path):
    r = cli("compare", SCENARIOS / "paper" / "static.yaml", "--queries", "5", "--seed", "2", "--out", tmp_path / "c.json")
    assert r.returncode == 0, r.stderr
    rep = json.loads((tmp_path / "c.json").read_text())
    assert rep["queries"] == 5 and len(rep["runs"]) == 5
    assert rep["neurons"]["binn"] == 4900 and 5 <= rep["neurons"]["flbbinn"] <= 60
    for m in ("flbbinn", "binn"):
        assert 0 <= rep["success"][m] <= 5
        s = rep["path_length_m"][m]
        if s["n"]:
            assert s["min"] <= s["median"] <= s["max"]
    rr = rep["ratio_flbbinn_over_reference"]
    assert rr["n"] == 0 or rr["min"] >= 1 - 1e-9
    # no plan is shorter than the exact any-angle reference between the same centres
    rr = rep["ratio_flbbinn_over_reference"]
    assert rr["n"] == 0 or rr["min"] >= 1 - 1e-9
    # FLBBINN's straight segments are never longer than BINN's 8-connected climb by much
    pl = rep["ratio_flbbinn_over_binn"]["path_length"]
    assert pl["n"] == 0 or pl["median"] <= 1.1
    # the same seed gives the same report
    r2 = cli("compare", SCENARIOS / "paper" / "static.yaml", "--queries", "5", "--seed", "2", "--out", tmp_path / "d.json")
    assert r2.returncode == 0, r2.stderr
    assert json.loads((tmp_path / "d.json").read_text()) == rep


def test_reference_bounds_the_plans(learned):
    """The any-angle reference is never longer than the 8-connected optimum and never
    shorter than the straight line, and no FLBBINN plan beats it."""
    sc, fmap, _ = learned
    from flbbinn import _core

    blocked = np.ascontiguousarray(fmap.landscape() < 0)
    free = np.argwhere(~blocked)
    rng = np.random.default_rng(4)
    planned = 0
    for _ in range(12):
        (j0, i0), (j1, i1) = free[rng.choice(len(free), size=2, replace=False)]
        a, b = (int(i0), int(j0)), (int(i1), int(j1))
        d8 = _core.grid_distances(blocked, [a])[b[1], b[0]]
        ref = _core.anyangle_reference(blocked, a, b)
        if not np.isfinite(d8):
            assert ref is None
            continue
        path, length = ref
        assert path[0] == a and path[-1] == b
        assert np.hypot(a[0] - b[0], a[1] - b[1]) - 1e-9 <= length <= d8 + 1e-9
        try:
            _, _, plan_len = fmap.plan(a, b)
        except NoPathError:
            continue
        planned += 1
        assert plan_len >= length - 1e-9
    assert planned >= 6


def test_robots_follow_the_feature_matrix_in_the_simulator(learned):
    """The query in the simulator: the FLBBINN robot does not wait for activity to
    spread, so it arrives sooner than the BINN robot; planning needs a feature map."""
    sc, fmap, _ = learned
    from flbbinn import _core, sim

    q = sim.query(sc, fmap)
    assert q["flbbinn"]["success"] and q["binn"]["success"]
    f = q["flbbinn"]
    # it planned over the neurons and the corners of the free space (the defaults)
    assert f["fallback"] is None and f["feature_neurons"] == len(fmap.neurons) and f["corner_neurons"] == fmap.corner_count() > 0
    assert f["neurons"] == f["feature_neurons"] + f["corner_neurons"] + f["searched_cells"]
    assert q["flbbinn"]["mission_time_s"] < q["binn"]["mission_time_s"]
    assert q["flbbinn"]["path_length_m"] <= q["binn"]["path_length_m"] + 1e-9
    with pytest.raises(ValueError, match="feature_map"):
        _core.simulate(np.zeros((5, 5), bool), 1.0, (0.0, 0.0), [_core.Robot((0.5, 0.5), radius_m=0.0)], [(3.5, 3.5)], _core.SimConfig(), plan=True)


def test_bridging_detours_keeps_plans_clear_and_refuses_a_ratio_below_one(learned):
    sc, fmap, d = learned
    # over the graph alone (no local joins: a join is taken or not by how far the graph's
    # way bends, so with one a plan can get longer when the graph gets shorter)
    doc = json.loads((d / "fm.json").read_text())
    doc["feature_parameters"]["join_radius"] = 0
    (d / "fm-nojoin.json").write_text(json.dumps(doc))
    back, _ = featuremap.load(d / "fm-nojoin.json", sc.map)
    with pytest.raises(ValueError, match="ratio = 0.5: must be"):
        back.bridge_detours(0.5)
    land = back.landscape()
    free = np.argwhere(land >= 0)
    rng = np.random.default_rng(3)
    pairs = [(tuple(int(v) for v in free[a][::-1]), tuple(int(v) for v in free[b][::-1])) for a, b in rng.integers(len(free), size=(40, 2))]
    planned = []
    for a, b in pairs:
        try:
            planned.append(((a, b), back.plan(a, b)[2]))
        except NoPathError:  # an end that sees no neuron: no plan without a local join
            continue
    assert len(planned) >= 20
    pairs = [q for q, _ in planned]
    before = [length for _, length in planned]
    added = back.bridge_detours(1.0)
    assert added > 0 and len(back.neurons) == len(fmap.neurons) + added
    after = []
    for a, b in pairs:
        wps, _, length = back.plan(a, b)
        assert wps[0] == a and wps[-1] == b
        for (x0, y0), (x1, y1) in zip(wps, wps[1:]):
            for t in np.linspace(0, 1, 200):
                x, y = x0 + t * (x1 - x0), y0 + t * (y1 - y0)
                assert land[int(round(y)), int(round(x))] >= 0
        after.append(length)
    # more neurons and connections: the ways through the graph get no longer overall
    assert sum(after) <= sum(before) + 1e-9


def test_plans_through_corners_are_no_longer_than_8_connected_and_round_trip(learned, tmp_path):
    """With the free space's corners in the graph (feature parameter corners), no plan is
    longer than the 8-connected optimum through the same cells; without them some are
    on this map; the parameter survives a save and load."""
    sc, fmap, d = learned
    from flbbinn import _core

    fmap.set_corners(True)
    try:
        featuremap.save(tmp_path / "fc.json", fmap, sc.map, 0.3, {**sc.spec.parameters.field_dict(), "beta": 1.0})
    finally:
        fmap.set_corners(False)
    back, doc = featuremap.load(tmp_path / "fc.json", sc.map)
    assert doc["feature_parameters"]["corners"] is True and not back.plans_use_corners()
    blocked = np.ascontiguousarray(back.landscape() < 0)
    free = np.argwhere(~blocked)
    rng = np.random.default_rng(7)
    longer_without, planned = 0, 0
    for _ in range(150):
        (j0, i0), (j1, i1) = free[rng.choice(len(free), size=2, replace=False)]
        a, b = (int(i0), int(j0)), (int(i1), int(j1))
        d8 = _core.grid_distances(blocked, [a])[b[1], b[0]]
        if not np.isfinite(d8):
            continue
        info = back.plan_info(a, b)
        assert info["waypoints"][0] == a and info["waypoints"][-1] == b
        assert info["length"] <= d8 + 1e-9
        # the core's own time for the plan (what the benchmarks set beside the peers')
        assert 0 < info["time_s"] < 1
        planned += 1
        longer_without += fmap.plan(a, b)[2] > d8 + 1e-9
    assert planned >= 100 and back.plans_use_corners()
    assert longer_without > 0
    # the corners count with the neurons a plan uses (the scenario's query reports them)
    assert back.corner_count() > 0 and fmap.corner_count() == 0


def test_plan_command_with_corners(maps_dir):
    args = ("plan", maps_dir / "movingai" / "den312d.map", "51,59", "55,22", "--cells", "--sigma", "-1.5", "--missions", "2")
    r = cli(*args, "--corners")
    assert r.returncode == 0, r.stderr
    assert "corners" in r.stdout
    plain, corners = (json.loads(cli(*args, *extra, "--json").stdout)["length_cells"] for extra in ((), ("--corners",)))
    assert corners <= plain + 1e-9


def test_learning_repairs_the_graph_by_the_switch_alone(maps_dir):
    """`learn_random` repairs the learned graph (our addition) exactly when the feature
    parameter `repair` is on: off, the set is what the missions left."""
    m = flbbinn.read_movingai(maps_dir / "movingai" / "den312d.map")
    on = featuremap.learn_random(m, 0.0, missions=2, seed=0, field={"sigma": -1.5})
    off = featuremap.learn_random(m, 0.0, missions=2, seed=0, field={"sigma": -1.5}, features={"repair": False})
    assert on.params.repair and not off.params.repair
    # the repair joined parts and bridged detours with neurons of its own
    assert len(on.neurons) > len(off.neurons)
    # off, asking for the repair does nothing
    assert off.repair() == 0


@pytest.mark.parametrize("name", ["maze-32-32-2", "random-32-32-20"])
def test_plan_with_no_options_answers_every_query_with_a_path(maps_dir, name):
    """`flbbinn plan MAP START GOAL --cells` and nothing else: on maps of one-cell
    corridors a default ring would close every door; the clearance is in metres (none on
    a 1 m grid), and where the feature graph has no way BINN climbs the goal's field, as
    the robots do. Every .scen query (cells from the top) with a path gets one."""
    from flbbinn.maps import read_scen

    queries = [q for q in read_scen(maps_dir / "movingai" / f"{name}-random-1.scen") if np.isfinite(q.optimal_length)][::25][:5]
    assert len(queries) == 5
    methods = set()
    for q in queries:
        r = cli("plan", maps_dir / "movingai" / f"{name}.map", f"{q.start[0]},{q.start[1]}", f"{q.goal[0]},{q.goal[1]}", "--cells", "--json")
        assert r.returncode == 0, (q, r.stderr)
        doc = json.loads(r.stdout)
        assert doc["path"][0] == list(q.start) and doc["path"][-1] == list(q.goal)
        m = flbbinn.read_movingai(maps_dir / "movingai" / f"{name}.map")
        assert all(not m.blocked[m.height - 1 - y, x] for x, y in doc["path"])
        methods.add(doc["method"])
    assert methods <= {"flbbinn", "binn"}
