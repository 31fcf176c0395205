"""The command line: run, validate, exit codes, no half-written output."""

from __future__ import annotations

import json
import re
import subprocess
import sys

from conftest import SCENARIOS, foreign_sqlite


def cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "flbbinn.cli", *map(str, args)], capture_output=True, text=True, cwd=cwd)


def test_run_static_scenario(tmp_path):
    r = cli("run", SCENARIOS / "paper" / "static.yaml", "--out", tmp_path / "o")
    assert r.returncode == 0, r.stderr + r.stdout
    doc = json.loads((tmp_path / "o" / "results.json").read_text())
    assert doc["schema"] == "flbbinn/results" and doc["version"] == 2
    tot = doc["totals"]
    assert tot["success"] and tot["collisions"] == 0 and tot["rescued"] == 10
    assert tot["min_clearance_m"] > 0
    assert all(t["rescued_by"] in (0, 1) for t in doc["targets"])
    # both robots rescue targets, and every trajectory starts at its robot's start
    assert all(r["rescued"] for r in doc["robots"])
    assert doc["robots"][0]["trajectory"][0][1:] == [0.5, 34.5]
    a = doc["assignment"]
    assert len(a["hungarian_capped"]) == 10 and all(i in (0, 1) for i in a["hungarian_capped"])
    assert max(a["hungarian_capped"].count(0), a["hungarian_capped"].count(1)) <= a["cap_per_robot"] == 5
    # the nearest-robot cost is the least any assignment can cost
    assert a["nearest_robot_cost_m"] <= min(a["activity_cost_m"], a["hungarian_capped_cost_m"]) + 1e-9
    # feature learning: tens of neurons, a symmetric matrix with distances, R_rep in [0, 1]
    feats = doc["features"]
    assert 5 <= len(feats["feature_neurons"]) <= 60
    import numpy as np

    L = np.array(feats["feature_matrix_m"])
    assert (L == L.T).all() and (np.diag(L) == 0).all()
    pos = np.array([n["position_m"] for n in feats["feature_neurons"]])
    nz = L > 0
    d = np.linalg.norm(pos[:, None] - pos[None], axis=2)
    assert np.allclose(L[nz], d[nz])
    rr = [h["r_rep"] for h in feats["representativeness"]]
    assert all(0 <= x <= 1 for x in rr) and all(b >= a - 1e-12 for a, b in zip(rr, rr[1:]))
    # the query: FLBBINN's path is no longer than BINN's and its mission is shorter
    q = doc["query"]
    assert q["flbbinn"]["success"] and q["binn"]["success"]
    assert q["flbbinn"]["path_length_m"] <= q["binn"]["path_length_m"] + 1e-9
    assert q["flbbinn"]["mission_time_s"] < q["binn"]["mission_time_s"]
    assert q["flbbinn"]["path_m"][0] == q["start_m"] and q["flbbinn"]["path_m"][-1] == q["target_m"]
    for f in ("trajectories.png", "landscape.png", "landscape3d.png", "features.png"):
        assert (tmp_path / "o" / f).stat().st_size > 10_000
    assert "SUCCESS" in r.stdout


def test_a_paper_scenario_runs_by_name_from_any_folder(tmp_path):
    # the scenarios are package data: `flbbinn run static` needs no checkout
    r = cli("validate", "static", cwd=tmp_path)
    assert r.returncode == 0, r.stderr + r.stdout
    r = cli("run", "nonesuch", "--out", "o", cwd=tmp_path)
    assert r.returncode == 2 and "nonesuch" in r.stderr and not (tmp_path / "o").exists()


def test_the_a5_variant_fails_with_stalls(tmp_path):
    r = cli("run", SCENARIOS / "paper" / "static-a5.yaml", "--out", tmp_path / "o", "--no-figures")
    assert r.returncode == 1
    doc = json.loads((tmp_path / "o" / "results.json").read_text())
    assert not doc["totals"]["success"] and doc["totals"]["stalls"] > 0
    assert any(e["kind"] == "stall" for e in doc["events"])


def test_invalid_scenario_exit_code_and_no_output(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text((SCENARIOS / "paper" / "static.yaml").read_text().replace("[70, 35]", "[80, 3]"))
    r = cli("run", bad, "--out", tmp_path / "o")
    assert r.returncode == 2
    assert "robots[1].start: (80, 3) is outside the 70x70 map" in r.stderr
    assert not (tmp_path / "o").exists()
    r = cli("validate", bad)
    assert r.returncode == 2 and "outside the 70x70 map" in r.stderr
    r = cli("validate", SCENARIOS / "paper" / "static.yaml")
    assert r.returncode == 0 and "valid" in r.stdout


def test_help_on_every_command():
    for args in ([], ["run"], ["validate"]):
        r = cli(*args, "--help")
        assert r.returncode == 0 and "Usage" in r.stdout


def test_output_places_are_checked_before_any_work(tmp_path):
    import os
    import stat
    import time

    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    t = time.perf_counter()
    r = cli("learn", SCENARIOS / "paper" / "static.yaml", "--out", fifo)
    assert r.returncode == 2 and "not a regular file" in r.stderr
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)  # left as it was
    a_file = tmp_path / "f"
    a_file.write_text("x")
    r = cli("run", SCENARIOS / "paper" / "static.yaml", "--out", a_file)
    assert r.returncode == 2 and "not a folder" in r.stderr and a_file.read_text() == "x"
    r = cli("bench", "--quick", "--db", tmp_path)
    assert r.returncode == 2 and "--db" in r.stderr
    # refused before the work: no simulation ran (seconds, not the mission's time)
    assert time.perf_counter() - t < 30


def test_a_killed_runs_scratch_folder_is_swept_by_the_next_write(tmp_path):
    import os

    from flbbinn._io import SCRATCH_PREFIX, _started, scratch_dir

    dead = tmp_path / f"{SCRATCH_PREFIX}999999999-5-abc"  # no such process
    dead.mkdir()
    (dead / "results.json").write_text("{")
    parent = os.getppid()
    live = tmp_path / f"{SCRATCH_PREFIX}{parent}-{_started(parent)}-abc"  # a process that is running
    live.mkdir()
    reused = tmp_path / f"{SCRATCH_PREFIX}{parent}-{_started(parent) + 1}-abc"  # its id, another start
    reused.mkdir()
    # a user's folders whose names only look like ours are never touched
    users = [tmp_path / ".flbbinn-2024-notes", tmp_path / ".flbbinn-999999999", tmp_path / f"{SCRATCH_PREFIX}notes"]
    for u in users:
        u.mkdir()
    with scratch_dir(tmp_path) as tmp:
        assert tmp.name.startswith(f"{SCRATCH_PREFIX}{os.getpid()}-{_started(os.getpid())}-")
    assert not dead.exists() and not reused.exists() and live.exists() and not tmp.exists()
    assert all(u.is_dir() for u in users)


def test_bench_reads_and_writes_only_its_own_databases(tmp_path):
    other = foreign_sqlite(tmp_path / "other.sqlite")
    before = other.read_bytes()
    junk = tmp_path / "junk.sqlite"
    junk.write_text("not sqlite at all")
    for args in (
        ("bench", "report", other, "--out", tmp_path / "r"),
        ("bench", "report", junk, "--out", tmp_path / "r"),
        ("bench", "export", other, "--csv", tmp_path / "c"),
    ):
        r = cli(*args)
        assert r.returncode == 2 and "not a flbbinn bench results database" in " ".join(r.stderr.split()), r.stderr
    for args in (("bench", "--quick", "--db", other, "--planner", "astar8"), ("bench", "scale", "--quick", "--db", other)):
        r = cli(*args)
        assert r.returncode == 2 and "not a flbbinn bench results database" in " ".join(r.stderr.split()), r.stderr
    assert other.read_bytes() == before
    assert not (tmp_path / "r").exists() and not (tmp_path / "c").exists()


def test_names_from_files_stay_inside_their_folder():
    from flbbinn._io import safe_name

    for bad in ("../../etc/x", "/abs/name", ".hidden", "a/b"):
        s = safe_name(bad)
        assert "/" not in s and not s.startswith(".") and s


def _ros_map(tmp_path):
    """A 10 m x 6 m ROS map with a negative origin and a wall across the middle."""
    import numpy as np

    from flbbinn import OccupancyMap, write_ros

    b = np.zeros((60, 100), dtype=bool)
    b[0:40, 48:52] = True
    return write_ros(OccupancyMap.from_blocked(b, 0.1, (-5.0, -3.0)), tmp_path / "m.yaml")


def test_plan_takes_negative_coordinates_and_checks_the_ends_first_in_the_users_frame(tmp_path):
    m = _ros_map(tmp_path)
    r = cli("plan", m, "-4,-2", "4,-2", "--json", "--missions", "3")
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert abs(doc["path"][0][0] + 4) < 0.1 and abs(doc["path"][-1][0] - 4) < 0.1
    # for people the same path in metres to the millimetre
    human = cli("plan", m, "-4,-2", "4,-2", "--missions", "3")
    assert human.returncode == 0, human.stderr
    shown = " ".join(human.stdout.split())
    assert f"[{doc['path'][0][0]:.3f}, {doc['path'][0][1]:.3f}]" in shown and "planned in" in shown
    assert not re.search(r"\d\.\d{4}", shown.split(":", 1)[1])
    # a start in the wall, or off the map: before any learning, in the user's words, with
    # Nav2's failures as exit codes (3/4 outside the map, 5/6 occupied)
    for start, goal, words, code in (
        ("0,-2", "4,-2", "inside an obstacle", 5),
        ("-9,0", "4,-2", "outside the map", 3),
        ("-4,-2", "0,-2", "inside an obstacle", 6),
        ("-4,-2", "9,9", "outside the map", 4),
    ):
        r = cli("plan", m, start, goal)
        assert r.returncode == code and words in r.stderr and (start in r.stderr or goal in r.stderr), r.stderr
        assert "learning" not in r.stderr


def test_plan_keeps_its_time_budget_with_nav2s_timeout(tmp_path):
    m = _ros_map(tmp_path)
    r = cli("plan", m, "-4,-2", "4,-2", "--missions", "50", "--timeout", "0.2", "--mcap", tmp_path / "bag")
    assert r.returncode == 7 and "time budget ran out" in " ".join(r.stderr.split()), r.stderr
    assert not (tmp_path / "bag").exists()
    r = cli("plan", m, "-4,-2", "4,-2", "--json", "--missions", "3", "--timeout", "600")
    assert r.returncode == 0, r.stderr


def test_learn_a_map_once_then_plan_with_it(tmp_path):
    m = _ros_map(tmp_path)
    r = cli("learn", m, "--out", tmp_path / "fm.json", "--missions", "3")
    assert r.returncode == 0, r.stderr
    with_file = cli("plan", m, "-4,-2", "4,-2", "--json", "-f", tmp_path / "fm.json")
    direct = cli("plan", m, "-4,-2", "4,-2", "--json", "--missions", "3")
    assert with_file.returncode == 0 and direct.returncode == 0
    assert json.loads(with_file.stdout)["path"] == json.loads(direct.stdout)["path"]
    assert "learning" not in with_file.stderr


def test_plan_runs_a_scen_files_queries_with_one_feature_map():
    from conftest import MAPS

    arena = MAPS / "movingai" / "arena.map"
    r = cli("plan", arena, "--scen", MAPS / "movingai" / "arena.map.scen", "--bucket", "3", "--bucket", "12", "--json")
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    rows = doc["queries"]
    assert {q["bucket"] for q in rows} == {3, 12} and len(rows) == 20
    # every path checked by the bench's validator; any-angle, so never much above the
    # 8-connected optimum on this open map, and below it where it cuts across
    assert all(q["status"] == "planned" for q in rows)
    assert min(q["ratio_optimal"] for q in rows) < 1.0
    assert doc["summary"]["by_status"] == {"planned": 20}
    # a .scen of another map, or START with --scen: refused before any learning
    r = cli("plan", arena, "--scen", MAPS / "movingai" / "den312d-random-1.scen")
    assert r.returncode == 2 and "is for a 65x81 map" in " ".join(r.stderr.split())
    r = cli("plan", arena, "1,1", "--scen", MAPS / "movingai" / "arena.map.scen")
    assert r.returncode == 2 and "not both" in " ".join(r.stderr.split())


def test_a_mapf_instance_becomes_a_rescue_scenario(tmp_path):
    from conftest import MAPS

    room, scen = MAPS / "movingai" / "room-32-32-4.map", MAPS / "movingai" / "room-32-32-4-random-1.scen"
    out = tmp_path / "sub" / "room.yaml"
    r = cli("from-mapf", room, scen, "--robots", "8", "--targets", "12", "--out", out)
    assert r.returncode == 0, r.stderr
    from flbbinn.maps import read_scen
    from flbbinn.scenario import load_scenario

    sc = load_scenario(out)  # the map named relative to the scenario file
    q = read_scen(scen)
    assert len(sc.robots_m) == 8 and len(sc.targets_m) == 12
    # MovingAI (x, y from the top) -> the cell (x, 31 - y), its centre in world metres
    assert sc.robots_m[0] == (q[0].start[0] + 0.5, 31 - q[0].start[1] + 0.5)
    assert sc.targets_m[11] == (q[11].goal[0] + 0.5, 31 - q[11].goal[1] + 0.5)
    r = cli("run", out, "--out", tmp_path / "run", "--no-figures")
    assert r.returncode == 0, r.stdout + r.stderr
    # more agents than the file has: refused, nothing written
    r = cli("from-mapf", room, scen, "--robots", "9999", "--out", tmp_path / "x.yaml")
    assert r.returncode == 2 and not (tmp_path / "x.yaml").exists()
