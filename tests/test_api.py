"""The Python API over the core: the field, determinism."""

from __future__ import annotations

import numpy as np
import pytest

import flbbinn
from conftest import SCENARIOS
from flbbinn import results
from flbbinn.errors import OutOfMapError, ParameterError


def test_field_from_python_bounds_and_steady_state():
    blocked = np.zeros((20, 30), dtype=bool)
    blocked[5:15, 12] = True
    f = flbbinn.Field(blocked, {"A": 10.0, "beta": 1.0})
    f.set_targets([(3, 4)])
    for _ in range(50):
        f.step(0.5)
        a = f.activity()
        assert a.shape == (20, 30) and a.min() >= -1 and a.max() <= 1
    rep = f.solve_steady(1e-13, 10_000)
    assert rep["converged"] and f.residual() < 1e-9
    a = f.activity()
    assert a[4, 3] == a.max() and (a[blocked] < 0).all()
    lp = f.ln_positive()
    assert np.isneginf(lp[blocked]).all()


def test_a_field_is_solved_again_after_a_change_from_its_steady_state():
    """`solve_steady_after`: after a block appears on the far side of a wall, the
    re-solve from the field's steady state updates a part of what a solve from rest
    does and lands where that does; a changed cell off the map is a typed error."""
    blocked = np.zeros((40, 60), dtype=bool)
    blocked[8:32, 25] = True
    params = {"A": 10.0}
    f = flbbinn.Field(blocked, params)
    f.set_targets([(5, 20)])
    assert f.solve_steady(1e-12, 100_000)["converged"]
    changed = [(40, 18), (40, 19), (41, 18), (41, 19)]
    moved = blocked.copy()
    for i, j in changed:
        f.set_obstacle((i, j), True)
        moved[j, i] = True
    again = f.solve_steady_after(changed, 1e-12, 100_000)
    g = flbbinn.Field(moved, params)
    g.set_targets([(5, 20)])
    fresh = g.solve_steady(1e-12, 100_000)
    assert again["converged"] and fresh["converged"]
    assert 0 < again["updates"] < fresh["updates"] / 2
    a, b = f.ln_positive(), g.ln_positive()
    ok = np.isfinite(b)
    assert (np.isfinite(a) == ok).all()
    assert np.max(np.abs(a[ok] - b[ok]) / np.maximum(np.abs(b[ok]), 1)) < 1e-9
    with pytest.raises(OutOfMapError):
        f.solve_steady_after([(60, 0)])


def test_a_converged_field_is_steady_far_from_its_target(maps_dir):
    """AR0011SR, goal (392, 79): a solve that judged small activity by absolute change
    stopped (change 1.6e-14) with a room at 1e-145 that one more step raised to 1e-54,
    and (341, 178) looked like a local maximum. Converged now means steady everywhere,
    and a robot climbs from there to the goal."""
    from flbbinn.maps import load_map

    b = np.ascontiguousarray(load_map(maps_dir / "movingai" / "AR0011SR.map").blocked)
    f = flbbinn.Field(b, {"A": 10.0})
    f.set_targets([(392, 79)])
    assert f.solve_steady(1e-12, 100_000)["converged"]
    assert f.residual() < 1e-9
    before = f.ln_positive()
    f.step(1e9)  # one synchronous step to the steady value of every neuron
    after = f.ln_positive()
    ok = np.isfinite(before)
    assert (np.isfinite(after) == ok).all()
    assert np.max(np.abs(after[ok] - before[ok]) / np.maximum(np.abs(before[ok]), 1)) < 1e-9
    cells, reached = f.climb((341, 178))
    assert reached and cells[-1] == (392, 79)


@pytest.mark.parametrize("name", ["maze512-32-9.map", "AR0011SR.map"])
def test_fields_solved_to_the_learning_tolerance_are_climbed_without_a_stall(maps_dir, name):
    """Learning missions solve their fields to 1e-6 (not 1e-12): the climb from random
    cells of the target's region still reaches the target, and its way is the same
    as on the field solved to 1e-12 from most of them."""
    from flbbinn.featuremap import largest_region
    from flbbinn.maps import load_map

    b = np.ascontiguousarray(load_map(maps_dir / "movingai" / name).blocked)
    rng = np.random.default_rng(3)
    cells = np.argwhere(largest_region(b, rng))
    j, i = cells[rng.integers(len(cells))]
    fields = {}
    for tol in (1e-12, 1e-6):
        f = flbbinn.Field(b, {"A": 10.0})
        f.set_targets([(int(i), int(j))])
        assert f.solve_steady(tol, 100_000)["converged"]
        fields[tol] = f
    same = 0
    starts = cells[rng.choice(len(cells), size=60, replace=False)]
    for y, x in starts:
        ways = []
        for f in fields.values():
            way, reached = f.climb((int(x), int(y)))
            assert reached and way[-1] == (int(i), int(j)), f"stalled at {way[-1]} from {(int(x), int(y))}"
            ways.append(way)
        same += ways[0] == ways[1]
    assert same >= 45, f"only {same} of 60 climbs kept their way"


def test_core_errors_become_typed_exceptions():
    with pytest.raises(ParameterError, match="A = -1"):
        flbbinn.Field(np.zeros((3, 3), dtype=bool), {"A": -1.0})
    f = flbbinn.Field(np.zeros((3, 3), dtype=bool))
    with pytest.raises(OutOfMapError, match=r"\(5, 1\) is outside the 3x3 map"):
        f.set_targets([(5, 1)])
    assert issubclass(OutOfMapError, flbbinn.FlbbinnError)


def test_same_scenario_same_result():
    sc = flbbinn.load_scenario(SCENARIOS / "paper" / "static.yaml")
    a, b = flbbinn.run(sc).to_dict(), flbbinn.run(sc).to_dict()
    for doc in (a, b):
        for k in ("compute_time_s", "wall_time_s"):
            doc["totals"].pop(k)
    assert a == b


def test_a_robot_breakdown_is_reassigned(tmp_path):
    p = tmp_path / "f.yaml"
    p.write_text(
        """schema: flbbinn/scenario
version: 1
coordinates: cell
map: {size: [25, 9]}
parameters: {A: 10}
robots:
  - {start: [2, 4], fail_at_s: 1.0}
  - {start: [22, 4]}
targets:
  - [5, 4]
  - [19, 4]
"""
    )
    res = flbbinn.run(flbbinn.load_scenario(p))
    doc = res.to_dict()
    assert doc["robots"][0]["failed_at_s"] == pytest.approx(1.0)
    assert doc["targets"][0]["rescued_by"] == 1
    assert doc["totals"]["success"]
    assert any(e["kind"] == "failure" for e in doc["events"])
    # the typed view says the same, in metres and seconds
    assert isinstance(res, flbbinn.RunResult)
    assert res.success and res.rescued == 2 and res.collisions == 0
    assert res.robots[0].failed_at_s == pytest.approx(1.0) and res.robots[1].failed_at_s is None
    assert res.targets[0].rescued_by == 1 and res.robots[1].rescued == [1, 0]
    assert res.mission_time_s == max(t.time_s for t in res.targets)
    traj = res.robots[1].trajectory
    assert traj.shape[1] == 3 and traj[0, 1:] == pytest.approx(doc["robots"][1]["trajectory"][0][1:])
    assert np.all(np.diff(traj[:, 0]) > 0)  # time runs forward
    assert "2/2 rescued" in repr(res) and res["totals"] is doc["totals"]
    saved = res.save(tmp_path / "results.json")
    assert results.read(saved) == doc


def _house():
    from conftest import MAPS

    return flbbinn.load_map(MAPS / "ros" / "aws-small-house" / "map.yaml")


def test_learn_and_plan_speak_metres_and_a_feature_map_pickles():
    import pickle

    from flbbinn.errors import GoalBlockedError, GoalOccupiedError, StartBlockedError, StartOutsideMapError

    m = _house()
    fm = flbbinn.learn(m, robot_radius_m=0.3, missions=2, seed=1)
    assert "FeatureMap(" in repr(fm) and "rules flbbinn" in repr(fm) and "robot 0.3 m" in repr(fm)
    pts = fm.neurons_m
    assert pts.shape == (len(fm.core.neurons), 2)
    # the neurons lie in the map's own frame: its origin is negative
    x0, x1, y0, y1 = m.extent_m()
    assert ((pts[:, 0] > x0) & (pts[:, 0] < x1) & (pts[:, 1] > y0) & (pts[:, 1] < y1)).all() and (pts < 0).any()
    start, goal = tuple(pts[0]), tuple(pts[-1])
    p = fm.plan(start, goal)
    assert p.path_m.shape[1] == 2 and np.allclose(p.path_m[0], start) and np.allclose(p.path_m[-1], goal)
    seg = np.linalg.norm(np.diff(p.path_m, axis=0), axis=1).sum()
    assert p.length_m == pytest.approx(seg, rel=1e-9) and p.planning_time_s > 0 and p.method in ("flbbinn", "binn")
    # cells of the feature map's own grid: the known part of the map
    assert p.path_cells[0] == fm.map.world_to_cell(*start)
    # as poses (Nav2's shape): each faces the next waypoint
    poses = p.poses()
    assert poses.shape == (len(p.path_m), 3) and np.allclose(poses[:, :2], p.path_m)
    if len(p.path_m) > 1:
        d = p.path_m[1] - p.path_m[0]
        assert poses[0, 2] == pytest.approx(np.arctan2(d[1], d[0]))
    nav = p.to_nav_path(frame_id="map")
    q = nav.poses[0].pose.orientation
    assert len(nav.poses) == len(p.path_m) and q.z == pytest.approx(np.sin(poses[0, 2] / 2)) and q.w == pytest.approx(np.cos(poses[0, 2] / 2))
    # a pickle plans the same path; the top-level plan learns when given a map
    again = pickle.loads(pickle.dumps(fm))
    assert again.plan(start, goal).length_m == p.length_m and repr(again) == repr(fm)
    # ends off the map or in a wall: typed, in metres
    with pytest.raises(StartOutsideMapError, match=r"start \(100, 0\) m is off the map") as e:
        fm.plan((100.0, 0.0), goal)
    # Nav2's ComputePathToPose codes, and the broader classes still catch them
    assert e.value.NAV2_ERROR_CODE == 303 and isinstance(e.value, StartBlockedError)
    wall = tuple(m.cell_center(*map(int, np.argwhere(m.occupancy == 100)[0][::-1])))
    with pytest.raises(GoalOccupiedError, match="inside an obstacle") as e2:
        fm.plan(start, wall)
    assert e2.value.NAV2_ERROR_CODE == 306 and isinstance(e2.value, GoalBlockedError)
    with pytest.raises(ParameterError, match="must be an OccupancyMap"):
        flbbinn.learn(m.blocked)  # type: ignore[arg-type]


def test_the_example_script_runs():
    import subprocess
    import sys
    from pathlib import Path

    script = Path(__file__).resolve().parents[1] / "examples" / "plan_on_a_map.py"
    r = subprocess.run([sys.executable, str(script)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "the saved and the pickled feature map plan the same path" in r.stdout


def test_a_plan_keeps_its_time_budget_and_can_be_cancelled():
    import threading
    import time

    from flbbinn.errors import CancelledError, PlanTimeoutError

    m = _house()
    s, g = (-8.4, -2.6), (7.9, -1.0)
    # eight learning missions take seconds: a budget of a tenth of one runs out first
    t0 = time.monotonic()
    with pytest.raises(PlanTimeoutError) as e:
        flbbinn.plan(m, s, g, timeout_s=0.1, missions=8)
    assert e.value.NAV2_ERROR_CODE == 307
    assert time.monotonic() - t0 < 3.0
    # an event set from another thread stops the learning
    stop = threading.Event()
    threading.Timer(0.1, stop.set).start()
    t0 = time.monotonic()
    with pytest.raises(CancelledError):
        flbbinn.plan(m, s, g, cancel=stop, missions=8)
    assert time.monotonic() - t0 < 3.0
    # a budget that suffices changes nothing
    p = flbbinn.plan(m, s, g, timeout_s=600, missions=2, seed=1)
    assert np.array_equal(p.path_m, flbbinn.plan(m, s, g, missions=2, seed=1).path_m)
    with pytest.raises(ParameterError):
        flbbinn.plan(m, s, g, timeout_s=0)


def test_a_run_lets_other_python_threads_run(monkeypatch):
    """`simulate` holds no GIL while it computes (issue 17: sweeps and servers run it in
    threads): a Python thread beside a run keeps running. Were the GIL held, that thread
    would stand still for the whole native call."""
    import threading
    import time

    from flbbinn import _core

    sc = flbbinn.load_scenario("moving")  # its learning run is the longest native call here
    native: list[float] = []
    simulate = _core.simulate

    def timed(*args, **kwargs):
        native.append(time.perf_counter())
        try:
            return simulate(*args, **kwargs)
        finally:
            native.append(time.perf_counter())

    monkeypatch.setattr(_core, "simulate", timed)
    th = threading.Thread(target=flbbinn.run, args=(sc,))
    ticks = [time.perf_counter()]
    th.start()
    while th.is_alive():
        ticks.append(time.perf_counter())
    th.join()
    # the longest native call (a scenario that learns runs more than one)
    t0, t1 = max(zip(native[::2], native[1::2]), key=lambda c: c[1] - c[0])
    inside = np.array([t0] + [t for t in ticks if t0 < t < t1] + [t1])
    assert t1 - t0 > 0.05, "the run is too short to tell"
    assert np.max(np.diff(inside)) < 0.5 * (t1 - t0), (float(np.max(np.diff(inside))), t1 - t0)


def test_a_scenario_pickles_and_runs_the_same_where_it_is_unpickled():
    """For process pools and Ray tasks: the map travels inside, the core's objects are
    converted again on the other side."""
    import pickle

    sc = flbbinn.load_scenario("moving")  # a changing world
    again = pickle.loads(pickle.dumps(sc))
    assert again.core is not None and again.map.width == sc.map.width and again.dynamics == sc.dynamics
    a, b = flbbinn.run(sc).to_dict(), flbbinn.run(again).to_dict()
    for doc in (a, b):
        for k in ("compute_time_s", "wall_time_s"):
            doc["totals"].pop(k)
    assert a == b


@pytest.fixture(scope="module")
def small_house():
    from conftest import ROOT

    m = flbbinn.load_map(ROOT / "tests" / "data" / "maps" / "ros" / "aws-small-house" / "map.yaml")
    return m, flbbinn.learn(m, robot_radius_m=0.2, missions=2, seed=0)


def test_a_plan_starts_and_ends_exactly_where_asked_and_keeps_clear(small_house):
    from flbbinn.bench.validate import segment_hits
    from flbbinn.maps import planning_blocked

    m, fm = small_house
    blocked = planning_blocked(m, 0.2)
    free = np.argwhere(~blocked)
    rng = np.random.default_rng(5)
    planned = 0
    for _ in range(30):
        (j0, i0), (j1, i1) = free[rng.choice(len(free), 2, replace=False)]
        s = np.array(m.cell_center(int(i0), int(j0))) + rng.uniform(-0.024, 0.024, 2)
        g = np.array(m.cell_center(int(i1), int(j1))) + rng.uniform(-0.024, 0.024, 2)
        try:
            p = fm.plan(tuple(s), tuple(g), goal_yaw=0.5)
        except flbbinn.errors.NoPathError:
            continue
        planned += 1
        assert np.array_equal(p.path_m[0], s) and np.array_equal(p.path_m[-1], g)
        assert abs(p.length_m - np.hypot(*np.diff(p.path_m, axis=0).T).sum()) < 1e-9
        assert p.poses()[-1][2] == 0.5 and p.goal_yaw == 0.5
        # every segment clear of the planning grid's obstacles, in map-cell coordinates
        pts = [((x - m.origin_m[0]) / m.resolution_m - 0.5, (y - m.origin_m[1]) / m.resolution_m - 0.5) for x, y in p.path_m]
        for a, b in zip(pts, pts[1:]):
            assert segment_hits(blocked, a, b) is None
        assert p.fallback is None or not any(ch.isdigit() for ch in p.fallback.split("(")[0])
    assert planned >= 20
    with pytest.raises(ParameterError, match="goal_yaw"):
        fm.plan(tuple(s), tuple(g), goal_yaw=float("nan"))


def test_a_learned_map_refuses_learning_options_and_a_fallback_is_pulled(small_house):
    m, fm = small_house
    with pytest.raises(ParameterError, match="robot_radius_m"):
        flbbinn.plan(fm, (0.0, 0.0), (1.0, 1.0), robot_radius_m=0.3)
    # by the paper's rules (R_rep < 1) every plan climbs the goal's field: string-pulled,
    # far fewer waypoints than the climb's cells (Fig. 4's map of four blocks, 1 m cells)
    small = flbbinn.load_scenario(SCENARIOS / "paper" / "fig4.yaml").map
    paper = flbbinn.learn(small, robot_radius_m=0.3, missions=1, seed=0, rules="paper")
    p = paper.plan((1.5, 1.5), (38.5, 28.5))
    assert p.method == "binn" and "R_rep" in p.fallback
    cells = sum(max(abs(a[0] - b[0]), abs(a[1] - b[1])) for a, b in zip(p.path_cells, p.path_cells[1:]))
    assert cells > 30 and len(p.path_cells) < cells / 3


def test_plans_do_not_depend_on_unknown_border_cells_or_a_float32_resolution(small_house):
    m, fm = small_house
    x0, y0, w, h = m.known_part().meta["known_part"]
    # a user's crop that keeps part of the unknown border, and the map read with its
    # resolution in single precision
    user = m.cropped(x0 // 2, y0 // 2, x0 // 2 + w + (m.width - x0 - w) // 2, y0 // 2 + h + (m.height - y0 - h) // 2)
    single = flbbinn.OccupancyMap(m.occupancy, np.float32(m.resolution_m), m.origin_m, m.unknown, "float32")
    others = [flbbinn.learn(g, robot_radius_m=0.2, missions=2, seed=0) for g in (user, single)]
    assert (fm.map.width, fm.map.height) == (w, h) == (others[0].map.width, others[0].map.height)
    free = np.argwhere(~flbbinn.maps.planning_blocked(fm.map, 0.2))
    rng = np.random.default_rng(9)
    for _ in range(10):
        (j0, i0), (j1, i1) = free[rng.choice(len(free), 2, replace=False)]
        s, g = fm.map.cell_center(int(i0), int(j0)), fm.map.cell_center(int(i1), int(j1))
        p = fm.plan(s, g)
        for o in others:
            q = o.plan(s, g)
            assert q.path_m.shape == p.path_m.shape and np.abs(q.path_m - p.path_m).max() < 1e-6
