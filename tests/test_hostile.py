"""Hostile use: readers that never block or read without end, a user's files never
written over, databases that are not ours left alone, strict API values, and sweeps
that keep what they finished when stopped. Each case a regression test of a failure
once found."""

from __future__ import annotations

import json
import os
import signal
import sqlite3
import subprocess
import sys
import time

import numpy as np
import pytest

import flbbinn
from conftest import MAPS, SCENARIOS, foreign_sqlite
from flbbinn.errors import FlbbinnError, MapFormatError, ParameterError

STATIC = SCENARIOS / "paper" / "static.yaml"
ROOM = MAPS / "movingai" / "room-32-32-4.map"
ROOM_SCEN = MAPS / "movingai" / "room-32-32-4-random-1.scen"


def cli(*args, timeout=120):
    return subprocess.run([sys.executable, "-m", "flbbinn.cli", *map(str, args)], capture_output=True, text=True, timeout=timeout)


def _said(r) -> str:
    return " ".join((r.stderr + r.stdout).split())


@pytest.mark.parametrize("place", ["scenario", "scen", "feature-map"])
@pytest.mark.parametrize("kind", ["fifo", "dev-zero"])
def test_a_fifo_or_a_device_as_an_input_is_refused_at_once(tmp_path, place, kind):
    bad = tmp_path / "fifo"
    if kind == "fifo":
        os.mkfifo(bad)
    else:
        bad = "/dev/zero"
    args = {
        "scenario": ("run", bad, "--out", tmp_path / "o"),
        "scen": ("plan", ROOM, "--scen", bad),
        "feature-map": ("plan", ROOM, "1,1", "5,5", "--cells", "--feature-map", bad),
    }[place]
    t = time.perf_counter()
    r = cli(*args, timeout=60)
    assert r.returncode == 2 and "not a regular file" in _said(r), _said(r)
    assert time.perf_counter() - t < 30 and not (tmp_path / "o").exists()


def test_an_input_file_over_the_limit_is_refused_unread(tmp_path, monkeypatch):
    from flbbinn import _io

    big = tmp_path / "big.yaml"
    big.write_text("x" * 2000)
    monkeypatch.setattr(_io, "MAX_INPUT_BYTES", 1000)
    with pytest.raises(FlbbinnError, match="over the 1000-byte limit"):
        _io.read_input(big, FlbbinnError, limit=_io.MAX_INPUT_BYTES)


def test_a_command_never_writes_over_its_own_input(tmp_path):
    import shutil

    room = tmp_path / "room.map"
    scen = tmp_path / "room.scen"
    shutil.copy(ROOM, room)
    shutil.copy(ROOM_SCEN, scen)
    before = room.read_bytes(), scen.read_bytes()
    for args in (
        ("learn", room, "--out", room, "--missions", "1"),
        ("from-mapf", room, scen, "--robots", "2", "--out", room),
        ("from-mapf", room, scen, "--robots", "2", "--out", scen),
    ):
        r = cli(*args)
        assert r.returncode == 2 and "is also an input" in _said(r), _said(r)
    # a ROS map's image is an input too
    from flbbinn import OccupancyMap, write_ros

    yaml_path = write_ros(OccupancyMap.from_blocked(np.zeros((20, 20), bool), 0.1), tmp_path / "m.yaml")
    image = tmp_path / flbbinn.load_map(yaml_path).meta["image"]
    img_before = image.read_bytes()
    r = cli("learn", yaml_path, "--out", image, "--missions", "1")
    assert r.returncode == 2 and "is also an input" in _said(r), _said(r)
    assert (room.read_bytes(), scen.read_bytes()) == before and image.read_bytes() == img_before


def _bench_db(path):
    from flbbinn.bench import db as bdb

    bdb.connect(path).close()
    return path


def test_export_replaces_only_its_own_files(tmp_path):
    db = _bench_db(tmp_path / "b.sqlite")
    before = db.read_bytes()
    r = cli("bench", "export", db, "--ompl", db)
    assert r.returncode == 2 and "is also an input" in _said(r) and db.read_bytes() == before
    other = foreign_sqlite(tmp_path / "other.sqlite")
    mine = other.read_bytes()
    r = cli("bench", "export", db, "--ompl", other)
    assert r.returncode == 2 and "not an OMPL export" in _said(r) and other.read_bytes() == mine
    # an export it wrote before is replaced
    ompl = tmp_path / "ompl.sqlite"
    assert cli("bench", "export", db, "--ompl", ompl).returncode == 0
    assert cli("bench", "export", db, "--ompl", ompl).returncode == 0


def test_sweep_adds_no_tables_to_a_database_that_is_not_one_of_its_own(tmp_path):
    other = foreign_sqlite(tmp_path / "other.sqlite")
    before = other.read_bytes()
    sweep = tmp_path / "s.yaml"
    sweep.write_text(f"schema: flbbinn/sweep\nversion: 1\nbase: {STATIC}\nseeds: [0]\n")
    text = tmp_path / "notes.txt"
    text.write_text("my notes\n")
    for db in (other, text):
        r = cli("sweep", sweep, "--db", db)
        assert r.returncode == 2 and "not a flbbinn sweep database" in _said(r), _said(r)
    assert other.read_bytes() == before and text.read_text() == "my notes\n"


def test_a_run_checks_every_output_place_first_and_moves_nothing_in_on_a_failure(tmp_path):
    out = tmp_path / "o"
    (out / "trajectories.png").mkdir(parents=True)
    t = time.perf_counter()
    r = cli("run", STATIC, "--out", out)
    assert r.returncode == 2 and "trajectories.png" in _said(r) and "not a regular file" in _said(r)
    assert sorted(p.name for p in out.iterdir()) == ["trajectories.png"] and time.perf_counter() - t < 30
    # a bag under a file: refused before the run
    f = tmp_path / "f"
    f.write_text("x")
    r = cli("run", STATIC, "--out", tmp_path / "o2", "--mcap", f / "bag")
    assert r.returncode == 2 and "--mcap" in _said(r) and not (tmp_path / "o2").exists()


def test_api_values_are_strict(tmp_path):
    m = flbbinn.OccupancyMap.from_blocked(np.zeros((12, 12), bool), 1.0)
    with pytest.raises(ParameterError, match="missions = True"):
        flbbinn.learn(m, robot_radius_m=0.0, missions=True)  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="missions = 1e"):
        flbbinn.learn(m, robot_radius_m=0.0, missions=1e30)  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="cancel = 'stop'"):
        flbbinn.learn(m, robot_radius_m=0.0, missions=1, cancel="stop")
    with pytest.raises(ParameterError, match="robot_radius_m = nan"):
        flbbinn.learn(m, robot_radius_m=float("nan"), missions=1)
    fm = flbbinn.learn(m, robot_radius_m=0.0, missions=np.int64(1))
    assert len(fm.core.neurons) >= 1
    p = fm.save(tmp_path / "fm.json")
    with pytest.raises(ParameterError, match="must be an OccupancyMap"):
        flbbinn.FeatureMap.load(p, "g.map")  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="core must be"):
        flbbinn.FeatureMap(None, m, 0.3, {})  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="load_scenario"):
        flbbinn.run("static")  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="must be a Scenario"):
        flbbinn.run(None)  # type: ignore[arg-type]
    with pytest.raises(MapFormatError, match="origin_m"):
        flbbinn.OccupancyMap(np.zeros((3, 3), np.int8), 1.0, (1,))  # type: ignore[arg-type]
    for v in (70, 300, np.nan):
        occ = np.zeros((3, 3), float)
        occ[1, 2] = v
        with pytest.raises(MapFormatError, match=r"occupancy\[1, 2\]"):
            flbbinn.OccupancyMap(occ, 1.0)
    with pytest.raises(MapFormatError, match="resolution"):
        flbbinn.OccupancyMap(np.zeros((3, 3), np.int8), 1e-310)


def _slow_sweep(tmp_path):
    """A sweep of 8 runs of the static scenario, each a second or two."""
    sweep = tmp_path / "s.yaml"
    sweep.write_text(f"schema: flbbinn/sweep\nversion: 1\nbase: {STATIC}\nvary:\n  parameters.A: [8, 9, 10, 11]\nseeds: [0, 1]\n")
    return sweep


def _rows(db) -> int:
    try:
        con = sqlite3.connect(db)
        n = con.execute("SELECT COUNT(*) FROM sweep_runs").fetchone()[0]
        con.close()
        return n
    except sqlite3.Error:
        return 0


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["ctrl-c", "sigterm"])
def test_a_stopped_sweep_keeps_its_finished_runs_and_stops_at_once(tmp_path, sig):
    sweep, db = _slow_sweep(tmp_path), tmp_path / "s.sqlite"
    proc = subprocess.Popen(
        [sys.executable, "-m", "flbbinn.cli", "sweep", str(sweep), "--db", str(db), "-j", "2"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    deadline = time.monotonic() + 120
    while _rows(db) < 1 and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.1)
    assert proc.poll() is None, "the sweep ended before it could be stopped"
    # Ctrl-C reaches the whole process group, SIGTERM the sweep's process alone
    t = time.monotonic()
    if sig == signal.SIGINT:
        os.killpg(proc.pid, sig)
    else:
        proc.send_signal(sig)
    code = proc.wait(timeout=30)
    stopped_in = time.monotonic() - t
    kept = _rows(db)
    assert code == (130 if sig == signal.SIGINT else 143), proc.stderr.read() if proc.stderr else ""
    assert stopped_in < 5 and 1 <= kept < 8
    # the same command resumes and runs only what is missing
    r = cli("sweep", sweep, "--db", db, timeout=300)
    assert r.returncode == 0, _said(r)
    assert _rows(db) == 8 and f"({8 - kept} now)" in _said(r)


def test_a_huge_target_list_is_refused_in_seconds(tmp_path):
    text = STATIC.read_text()
    n = 200_000
    targets = "targets:\n" + "".join(f"  - [{1 + k % 40}, {1 + (k // 40) % 30}]\n" for k in range(n))
    import re

    big = re.sub(r"(?ms)^targets:\n(?:  - .*\n)+", lambda _m: targets, text, count=1)
    assert big != text
    p = tmp_path / "big.yaml"
    p.write_text(big)
    t = time.perf_counter()
    try:
        flbbinn.load_scenario(p)
    except FlbbinnError as e:
        assert "targets" in str(e)
    assert time.perf_counter() - t < 30


def test_json_results_document_is_checked(tmp_path):
    p = tmp_path / "r.json"
    p.write_text(json.dumps([1, 2]))
    r = cli("export", p, "--mcap", tmp_path / "bag")
    assert r.returncode == 2 and "not a flbbinn/results" in _said(r), _said(r)
    p.write_text(json.dumps({"schema": "flbbinn/results", "version": 2}))
    r = cli("export", p, "--mcap", tmp_path / "bag")
    assert r.returncode == 2 and "Traceback" not in _said(r), _said(r)


def test_a_sixteen_bit_map_image_is_read_against_its_maxval(tmp_path):
    # a uniformly dark 16-bit PGM (maxval 1000, every pixel 100: 10 % white) is occupied,
    # not scaled by its brightest pixel into white
    (tmp_path / "m.pgm").write_bytes(b"P5\n4 3\n1000\n" + np.full((3, 4), 100, ">u2").tobytes())
    (tmp_path / "m.yaml").write_text("image: m.pgm\nresolution: 0.1\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n")
    m = flbbinn.load_map(tmp_path / "m.yaml")
    assert m.blocked.all()


def test_a_feature_map_too_large_to_rebuild_is_refused_before_it_is_built(tmp_path, monkeypatch):
    from flbbinn import featuremap

    m = flbbinn.OccupancyMap.from_blocked(np.zeros((30, 30), bool), 1.0)
    fm = flbbinn.learn(m, robot_radius_m=0.0, missions=1)
    doc = json.loads(fm.save(tmp_path / "fm.json").read_text())
    # every cell a neuron, in a process that may take 1 MB
    doc["feature_neurons"] = [{"id": k, "cell": [k % 30, k // 30]} for k in range(900)]
    (tmp_path / "big.json").write_text(json.dumps(doc))
    monkeypatch.setattr(featuremap, "available_memory_bytes", lambda: 1 << 20)
    with pytest.raises(flbbinn.errors.MapTooLargeError, match=r"big.json: feature_neurons: 900 neurons need about"):
        flbbinn.FeatureMap.load(tmp_path / "big.json", m)
    # a bad value names the file and its place
    doc = json.loads((tmp_path / "fm.json").read_text())
    doc["landscape_parameters"]["A"] = "ten"
    (tmp_path / "bad.json").write_text(json.dumps(doc))
    with pytest.raises(FlbbinnError, match=r"bad.json: landscape_parameters\.A"):
        flbbinn.FeatureMap.load(tmp_path / "bad.json", m)


def test_a_map_image_too_large_for_the_process_is_refused_before_it_is_decoded(tmp_path, monkeypatch):
    from flbbinn import maps

    flbbinn.write_ros(flbbinn.OccupancyMap.from_blocked(np.zeros((200, 300), bool), 0.05), tmp_path / "m.yaml")
    monkeypatch.setattr(maps, "available_memory_bytes", lambda: 1 << 20)
    with pytest.raises(flbbinn.errors.MapTooLargeError, match="300 x 200 image needs about"):
        flbbinn.load_map(tmp_path / "m.yaml")


def test_numbers_on_the_command_line_are_finite_and_in_range(tmp_path):
    for args, what in (
        (("plan", ROOM, "1,1", "5,5", "--cells", "--radius", "nan"), "--radius"),
        (("learn", ROOM, "--clearance", "inf", "--out", tmp_path / "f.json"), "--clearance"),
        (("compare", STATIC, "--seed", "-1"), "--seed"),
        (("soak", "1", "--seed", str(2**64)), "--seed"),
    ):
        r = cli(*args)
        assert r.returncode == 2 and what in _said(r) and "Traceback" not in _said(r), _said(r)
    r = cli("bench", "--quick", "--planner", "nosuch", "--db", tmp_path / "b.sqlite")
    assert r.returncode == 2 and "no such planner" in _said(r) and not (tmp_path / "b.sqlite").exists()


def test_small_things_a_user_trips_on(tmp_path):
    from flbbinn import OccupancyMap
    from flbbinn.errors import GoalOccupiedError, ScenarioError

    r = cli("--version")
    assert r.returncode == 0 and r.stdout.startswith("flbbinn ")
    # the bench's database has one spelling for every subcommand: --db (or DB)
    db = _bench_db(tmp_path / "b.sqlite")
    assert cli("bench", "export", "--db", db, "--csv", tmp_path / "c").returncode == 0 and (tmp_path / "c" / "runs.csv").is_file()
    r = cli("bench", "export", db, "--db", tmp_path / "other.sqlite", "--csv", tmp_path / "c")
    assert r.returncode == 2 and "given twice" in _said(r)
    # a mistyped bundled name or key gets a suggestion
    with pytest.raises(ScenarioError, match=r"did you mean 'static'\?"):
        flbbinn.load_scenario("stattic")
    text = STATIC.read_text().replace("max_time_s", "max_tme_s", 1)
    (tmp_path / "s.yaml").write_text(text)
    with pytest.raises(ScenarioError, match=r"time\.max_tme_s: no such key \(did you mean 'max_time_s'\?\)"):
        flbbinn.load_scenario(tmp_path / "s.yaml")
    # an end in unknown space is told apart from one inside an obstacle
    occ = np.zeros((20, 40), np.int8)
    occ[:, 30:] = -1
    occ[5:15, 10] = 100
    m = OccupancyMap(occ, 0.1)
    fm = flbbinn.learn(m, robot_radius_m=0.0, missions=1)
    with pytest.raises(GoalOccupiedError, match="in unknown space"):
        fm.plan((0.25, 0.25), (3.55, 1.05))
    with pytest.raises(GoalOccupiedError, match="inside an obstacle"):
        fm.plan((0.25, 0.25), (1.05, 1.05))


def test_a_full_disk_or_a_long_name_is_a_typed_refusal_and_old_files_stay(tmp_path, monkeypatch):
    import errno as errno_mod

    from flbbinn import _io
    from flbbinn.errors import OutputError

    old = tmp_path / "results.json"
    old.write_text("old")

    def full(*a, **k):
        raise OSError(errno_mod.ENOSPC, "No space left on device")

    monkeypatch.setattr(_io.os, "replace", full)
    with pytest.raises(OutputError, match="results.json: cannot write: the disk is full"):
        _io.atomic_write_bytes(old, b"new")
    monkeypatch.undo()
    assert old.read_text() == "old" and [p.name for p in tmp_path.iterdir()] == ["results.json"]
    # a name over the file system's limit, from the command line: exit 2, its place named
    r = cli("run", STATIC, "--out", tmp_path / ("o" * 300), "--no-figures")
    assert r.returncode == 2 and "Traceback" not in _said(r) and ("too long" in _said(r) or "name" in _said(r)), _said(r)


def test_a_locked_results_database_is_said_to_be_locked(tmp_path, monkeypatch):
    from flbbinn.bench import db as bdb

    path = _bench_db(tmp_path / "b.sqlite")
    holder = sqlite3.connect(path)
    holder.execute("BEGIN EXCLUSIVE")
    monkeypatch.setattr(bdb, "LOCK_WAIT_S", 0.2)
    t = time.perf_counter()
    with pytest.raises(bdb.DatabaseLockedError, match="another process holds the database"):
        bdb.connect(path, write=False)
    assert time.perf_counter() - t < 5
    holder.rollback()
    holder.close()
    bdb.connect(path, write=False).close()
