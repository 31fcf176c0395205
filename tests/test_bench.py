"""flbbinn bench: the validator, the adapters on a map whose optimum is known by hand,
the results database (one row per run, a killed run resumes without duplicates)."""

from __future__ import annotations

import math
import sqlite3
import subprocess
import sys

import numpy as np
import pytest

from conftest import MAPS
from flbbinn.bench import adapters as A
from flbbinn.bench.validate import check_path, length


def _map():
    # 7 x 5, a wall at x = 3 from y = 1 to 4; the way round goes under it, through (3, 0)
    b = np.zeros((5, 7), bool)
    b[1:5, 3] = True
    return b


def test_validator_rejects_corner_cuts_blocked_cells_and_wrong_ends():
    b = np.zeros((4, 4), bool)
    b[1, 2] = b[2, 1] = True  # two blocked cells meeting at a corner
    assert check_path(b, (0, 0), (3, 3), [(0, 0), (3, 0), (3, 3)]).valid
    # through the corner where the two blocked cells meet: cut
    v = check_path(b, (1, 1), (2, 2), [(1, 1), (2, 2)])
    assert not v.valid and "meets blocked cell" in v.reason
    # a diagonal step beside one blocked cell touches its square: refused, as in MovingAI
    c = np.zeros((3, 3), bool)
    c[0, 1] = True
    assert not check_path(c, (0, 0), (1, 1), [(0, 0), (1, 1)]).valid
    assert check_path(c, (0, 0), (1, 1), [(0, 0), (0, 1), (1, 1)]).valid
    # across a blocked cell
    assert not check_path(b, (0, 1), (3, 1), [(0, 1), (3, 1)]).valid
    # ends elsewhere, starts elsewhere, leaves the map
    assert "ends at" in check_path(b, (0, 0), (3, 3), [(0, 0), (3, 0), (3, 2)]).reason
    assert "starts at" in check_path(b, (0, 0), (3, 0), [(0, 1), (3, 0)]).reason
    assert "off the" in check_path(b, (0, 0), (3, 0), [(0, 0), (0, -1), (3, -1), (3, 0)]).reason


def test_adapters_agree_on_a_map_whose_optimum_is_known():
    b = _map()
    m = A.BenchMap("hand", "test", b)
    s, g = (1, 3), (5, 3)
    # by hand: (3, 0) can be entered only from (2, 0) or (4, 0) (a diagonal into it passes
    # the corner of (3, 1)); (1, 3) -> (2, 0) is one diagonal and two straight steps, so
    # 8-connected: 2 (2 + sqrt 2) + 2
    opt8 = 6 + 2 * math.sqrt(2)
    # any-angle through cell centres: (1, 3) -> (2, 0) -> (4, 0) -> (5, 3); (1, 3) -> (3, 0)
    # straight would touch the square of (3, 1)
    ref = math.hypot(1, 3) + 2 + math.hypot(1, 3)
    got = {}
    for p in A.all_planners(missions=3):
        # pyastar2d cuts corners by design (its note says so): not one of those that agree
        if p.available() or p.name == "pyastar2d":
            continue
        p.prepare(m, 0)
        path = p.plan(s, g, 0.5)
        assert check_path(b, s, g, path).valid, p.name
        got[p.name] = length(path)
    assert got["dijkstra8"] == pytest.approx(opt8)
    # the goal-directed A* finds the same optimum (integer micro-cell costs: 1e-6 relative)
    if "astar8" in got:
        assert got["astar8"] == pytest.approx(opt8, rel=1e-6)
    assert got["anyangle"] == pytest.approx(ref)
    # grid descents: 8-connected paths, no shorter than the optimum
    for name in ("skfmm", "binn"):
        if name in got:
            assert opt8 - 1e-9 <= got[name] <= 1.2 * opt8, name
    assert got["flbbinn-neurons"] >= ref - 1e-9
    # the defaults, through the corners: between the any-angle reference and the
    # 8-connected optimum
    assert ref - 1e-9 <= got["flbbinn"] <= opt8 + 1e-9
    # Polyanya is optimal in the continuous plane: round the corners, 0.01 cells off them
    if "polyanya" in got:
        assert got["polyanya"] == pytest.approx(2 * math.hypot(1.49, 2.51) + 1.02, abs=1e-4)
    # the continuous planners may not beat the continuous optimum round the wall's corners
    corner = math.hypot(1.5, 2.5) + 1.0 + math.hypot(1.5, 2.5)
    for name in ("ompl-rrtconnect", "ompl-rrtstar", "ompl-prmstar", "polyanya"):
        if name in got:
            assert got[name] >= corner - 1e-6, name


def test_flbbinn_falls_back_to_binn_when_its_graph_has_no_way():
    from flbbinn import _core
    from flbbinn.featuremap import DEFAULT_FEATURES, DEFAULT_FIELD

    b = _map()
    m = A.BenchMap("hand", "test", b)
    p = A.Flbbinn(missions=1, corners=False)
    p.prepare(m, 0)
    s, g = (1, 3), (5, 3)
    assert p.plan(s, g, 0.5) and p.run_message is None
    # a feature map with no neuron (and no local joins, no corners): no way through the
    # graph, so BINN plans it
    no_way = {**DEFAULT_FEATURES, "join_radius": 0, "corners": False}
    p.fmap = _core.FeatureMap.from_neurons(np.ascontiguousarray(b), [], {**DEFAULT_FIELD, "sigma": -1.5}, no_way)
    path = p.plan(s, g, 0.5)
    assert p.run_message == A.FALLBACK_NOTE
    assert check_path(b, s, g, path).valid
    assert length(path) == pytest.approx(6 + 2 * math.sqrt(2))


def _rows(db):
    con = sqlite3.connect(db)
    n = con.execute("SELECT COUNT(*) FROM runs").fetchone()[0]
    dup = con.execute("SELECT COUNT(*) FROM (SELECT experiment_id, planner_id, query_id FROM runs GROUP BY 1, 2, 3 HAVING COUNT(*) > 1)").fetchone()[0]
    exps = con.execute("SELECT COUNT(*), SUM(finished IS NOT NULL) FROM experiments").fetchone()
    con.close()
    return n, dup, exps


#: a bench run stopped part-way, after two planners had each finished a map (as Ctrl-C
#: would stop it), in a process of its own (the bench forks its planners' processes)
STOPPED = """
import sys
from pathlib import Path
from flbbinn.bench import run

class Stop(Exception):
    pass

def stop(done, total, label):
    if done is not None and done >= 2:
        raise Stop

try:
    run.bench(Path(sys.argv[1]), Path(sys.argv[2]), quick=True, progress=stop, note=lambda _: None)
except Stop:
    sys.exit(3)
"""


def test_bench_quick_one_row_per_run_and_an_interrupted_run_resumes(tmp_path):
    db = tmp_path / "b.sqlite"
    # every planner that is installed here, as CI runs it, on the benchmark maps
    cmd = [sys.executable, "-m", "flbbinn.cli", "bench", "--quick", "--db", str(db), "--maps", str(MAPS)]
    planners = [p.name for p in A.all_planners() if p.available() is None]
    r = subprocess.run([sys.executable, "-c", STOPPED, str(db), str(MAPS)], capture_output=True, text=True)
    assert r.returncode == 3, r.stderr
    n0, dup, (exps, finished) = _rows(db)
    assert n0 >= 2 and dup == 0 and exps == 1 and not finished
    # the same command again resumes that experiment and completes it
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "resuming experiment 1" in r.stderr
    n1, dup, (exps, finished) = _rows(db)
    # 4 maps x 3 queries x every planner, each once
    assert (n1, dup, exps, finished) == (12 * len(planners), 0, 1, 1)
    # and once more: a new experiment appended
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 0
    assert _rows(db)[2] == (2, 2)
    # export and report
    r = subprocess.run([sys.executable, "-m", "flbbinn.cli", "bench", "export", str(db), "--csv", str(tmp_path / "csv")], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "csv" / "runs.csv").read_text().count("\n") == 2 * 12 * len(planners) + 1
    _check_ompl_export(db, tmp_path / "ompl.db", planners)
    r = subprocess.run([sys.executable, "-m", "flbbinn.cli", "bench", "report", str(db), "--out", str(tmp_path / "rep")], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    md = (tmp_path / "rep" / "README.md").read_text()
    assert "| flbbinn |" in md and ("dijkstra8" not in planners or "| dijkstra8 |" in md)
    for f in ("length-ratio.png", "planning-time.png", "time-vs-size.png"):
        assert (tmp_path / "rep" / f).stat().st_size > 5000
    assert "assignment by activity against the Hungarian optimum" in md
    con = sqlite3.connect(db)
    # one multi-robot instance a map (the activity assignment may beat the optimum's total:
    # the optimum caps each robot at ceil(targets / robots) targets, the activity does not)
    rows = con.execute("SELECT activity_total, optimal_total, assigned_by_activity, targets, success FROM assignments WHERE experiment_id = 1").fetchall()
    assert len(rows) == 4 and all(o > 0 and 0 <= n <= t for a, o, n, t, ok in rows)
    # every dijkstra8 path is optimal against the .scen files, every returned path valid
    bad = con.execute(
        "SELECT COUNT(*) FROM runs r JOIN planners p ON p.id = r.planner_id WHERE p.name = 'dijkstra8' AND ABS(r.ratio_optimal - 1) > 1e-6"
    ).fetchone()[0]
    # every invalid path is pyastar2d's (it cuts corners by design)
    invalid = con.execute("SELECT p.name FROM runs r JOIN planners p ON p.id = r.planner_id WHERE r.failure = 'invalid'").fetchall()
    assert bad == 0 and {n for (n,) in invalid} <= {"pyastar2d"}


def _check_ompl_export(db, out, planners):
    """The OMPL export (Planner Arena's format) read back: its tables and columns as
    OMPL's benchmark script makes them, and the counts against flbbinn's database."""
    r = subprocess.run([sys.executable, "-m", "flbbinn.cli", "bench", "export", str(db), "--ompl", str(out)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    con = sqlite3.connect(out)
    tables = {t for (t,) in con.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
    assert {"experiments", "plannerConfigs", "enums", "runs", "progress"} <= tables

    def cols(t):
        return {c[1]: c[2] for c in con.execute(f"PRAGMA table_info({t})")}

    assert set(cols("experiments")) == {
        "id",
        "name",
        "totaltime",
        "timelimit",
        "memorylimit",
        "runcount",
        "version",
        "hostname",
        "cpuinfo",
        "date",
        "seed",
        "setup",
    }
    assert set(cols("plannerConfigs")) == {"id", "name", "settings"}
    assert set(cols("progress")) == {"runid", "time"}
    run_cols = cols("runs")
    assert {"experimentid": "INTEGER", "plannerid": "INTEGER", "time": "REAL", "solved": "BOOLEAN", "status": "ENUM"}.items() <= run_cols.items()
    src = sqlite3.connect(db)
    # two flbbinn experiments of 4 maps: 8 OMPL experiments; every run once
    assert con.execute("SELECT COUNT(*) FROM experiments").fetchone()[0] == 8
    assert con.execute("SELECT COUNT(*) FROM runs").fetchone()[0] == src.execute("SELECT COUNT(*) FROM runs").fetchone()[0]
    assert {n for (n,) in con.execute("SELECT name FROM plannerConfigs")} == set(planners)
    assert con.execute("SELECT runcount FROM experiments").fetchall() == [(3,)] * 8
    # a run is solved exactly where flbbinn's was a valid success, and status 0 says so
    ok = src.execute("SELECT COUNT(*) FROM runs WHERE success = 1 AND valid = 1").fetchone()[0]
    assert con.execute("SELECT COUNT(*) FROM runs WHERE correct_solution = 1 AND status = 0").fetchone()[0] == ok
    assert con.execute("SELECT description FROM enums WHERE name = 'status' AND value = 0").fetchone()[0] == "exact solution"


def test_missions_tradeoff_tabulates_learning_against_plan_quality(maps_dir):
    from flbbinn.bench.query import missions_tradeoff, tradeoff_markdown

    rows = missions_tradeoff(str(maps_dir / "movingai" / "maze-32-32-2.map"), [1, 3], queries=12, seed=0)
    assert [r["missions"] for r in rows] == [1, 3]
    for r in rows:
        assert r["learning_s"] > 0 and r["feature_neurons"] > 0 and 0 < r["representativeness"] <= 1
        assert r["no_path"] < r["queries"]
        # any-angle plans can be shorter than the 8-connected optimum, never by more than 1 - 0.9238
        assert 0.92 <= r["ratio_median"] <= r["ratio_p90"] <= r["ratio_max"]
        # with the corners in the graph none is longer than the 8-connected optimum
        c = r["corners"]
        assert c["no_path"] == 0 and c["share_le_1"] == 1.0 and 0.92 <= c["ratio_median"] <= c["ratio_max"] <= 1 + 1e-9
    # more missions see more of the map
    assert rows[1]["representativeness"] >= rows[0]["representativeness"]
    md = tradeoff_markdown(rows)
    assert md.count("| maze-32-32-2.map |") == 2


def test_the_startup_benchmark_times_every_command(tmp_path):
    from flbbinn.bench import startup

    out = tmp_path / "startup.md"
    startup.main(["--runs", "1", "--out", str(out)])
    rows = [line for line in out.read_text().splitlines() if line.startswith("| `")]
    assert [r.split("`")[1] for r in rows] == [label for label, _ in startup.COMMANDS]
    assert all(float(r.split("|")[2]) > 0 for r in rows)
