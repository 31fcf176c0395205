"""flbbinn sweep: a grid of runs into SQLite, the same rows on one process, on a pool and
on Ray, resumable without duplicates."""

from __future__ import annotations

import importlib.util
import os
import signal
import sqlite3
import subprocess
import sys
import time

import pytest

from flbbinn import sweep
from flbbinn.errors import ScenarioError

SCENARIO = """schema: flbbinn/scenario
version: 1
map: {size: [30, 30]}
obstacles:
  - rect: [[10, 5], [12, 25]]
  - rect: [[18, 0], [20, 18]]
robots:
  - start: [1.5, 1.5]
  - start: [28.5, 28.5]
targets: [[15.5, 15.5], [5.5, 25.5], [25.5, 4.5]]
time: {steady: true, max_time_s: 300}
"""
SWEEP = """schema: flbbinn/sweep
version: 1
base: s.yaml
vary:
  parameters.A: [8, 10]
  robots.0.speed_mps: [0.8, 1.2]
seeds: [0, 1]
"""
TIMING = {"compute_time_s", "wall_time_s"}


def _files(tmp_path, sweep_text=SWEEP):
    (tmp_path / "s.yaml").write_text(SCENARIO)
    (tmp_path / "sweep.yaml").write_text(sweep_text)
    return tmp_path / "sweep.yaml"


def _rows(db, h):
    return [{k: v for k, v in r.items() if k not in TIMING} for r in sweep.rows(db, h)]


def test_the_same_rows_on_one_process_and_on_a_pool(tmp_path):
    sw = sweep.load(_files(tmp_path))
    assert len(list(sw.runs())) == 8
    one = sweep.run(sw, tmp_path / "one.sqlite", jobs=1)
    two = sweep.run(sw, tmp_path / "two.sqlite", jobs=2)
    assert one["rows"] == two["rows"] == 8
    a, b = _rows(tmp_path / "one.sqlite", sw.hash), _rows(tmp_path / "two.sqlite", sw.hash)
    assert a == b and all(r["error"] is None for r in a)
    # the varied values reached the runs: the robot's speed changes the mission time
    times = {(r["params"], r["seed"]): r["mission_time_s"] for r in a}
    assert len(set(times.values())) > 1


def test_a_killed_sweep_resumes_without_duplicates(tmp_path):
    sw = sweep.load(_files(tmp_path))
    db = tmp_path / "db.sqlite"
    first = sweep.run(sw, db, limit=3)
    assert (first["ran"], first["rows"]) == (3, 3)
    rest = sweep.run(sw, db, jobs=2)
    assert (rest["ran"], rest["rows"]) == (5, 8)
    assert sweep.run(sw, db)["ran"] == 0
    keys = [r["run_key"] for r in sweep.rows(db, sw.hash)]
    assert len(keys) == len(set(keys)) == 8


@pytest.mark.parametrize(
    ("vary", "needle"),
    [
        ("  parameters.A: [-1]", r"(?s)the run with \{'parameters.A': -1\}, seed 0: .*parameters.A: parameter A = -1"),
        ("  robots.7.speed_mps: [1]", r"robots.7.speed_mps: '7' is not an index of a list of 2"),
    ],
)
def test_a_sweep_that_makes_an_invalid_scenario_is_refused_before_any_run(tmp_path, vary, needle):
    text = SWEEP.split("vary:\n")[0] + "vary:\n" + vary + "\nseeds: [0]\n"
    with pytest.raises(ScenarioError, match=needle):
        sweep.load(_files(tmp_path, text))


def test_the_command_writes_a_summary_and_a_plot(tmp_path):
    f = _files(tmp_path)
    r = subprocess.run(
        [sys.executable, "-m", "flbbinn.cli", "sweep", str(f), "--db", str(tmp_path / "db.sqlite"), "-j", "2", "--out", str(tmp_path / "out")],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    md = (tmp_path / "out" / "summary.md").read_text()
    assert "| parameters.A | 8 | 4 |" in md and (tmp_path / "out" / "sweep.png").stat().st_size > 5000


#: 5 x 5 values x 8 seeds: the 200 runs of issue 17's target
SWEEP_200 = """schema: flbbinn/sweep
version: 1
base: s.yaml
vary:
  parameters.A: [8, 9, 10, 11, 12]
  robots.0.speed_mps: [0.8, 0.9, 1.0, 1.1, 1.2]
seeds: [0, 1, 2, 3, 4, 5, 6, 7]
"""


@pytest.mark.skipif(importlib.util.find_spec("ray") is None, reason="Ray is not installed (pip install '.[ray]')")
def test_two_hundred_runs_give_the_same_rows_on_a_pool_and_on_a_local_ray_cluster(tmp_path):
    sw = sweep.load(_files(tmp_path, SWEEP_200))
    pool = sweep.run(sw, tmp_path / "pool.sqlite", jobs=2)
    ray = sweep.run(sw, tmp_path / "ray.sqlite", jobs=2, ray_address="local")
    assert pool["rows"] == ray["rows"] == ray["ran"] == 200
    a, b = _rows(tmp_path / "pool.sqlite", sw.hash), _rows(tmp_path / "ray.sqlite", sw.hash)
    assert a == b and all(r["error"] is None for r in a)
    assert len({r["mission_time_s"] for r in a}) > 1  # the values reached the runs
    import ray as ray_module

    assert not ray_module.is_initialized()  # the local cluster it started is stopped


def test_a_sweep_killed_mid_run_resumes_without_duplicates(tmp_path):
    """SIGKILL, not a polite stop: the rows committed stay, the next run does the rest."""
    f = _files(tmp_path, SWEEP_200)
    db = tmp_path / "db.sqlite"
    cmd = [sys.executable, "-m", "flbbinn.cli", "sweep", str(f), "--db", str(db), "-j", "2"]
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    done = 0
    deadline = time.monotonic() + 120
    while done < 20 and time.monotonic() < deadline and p.poll() is None:
        time.sleep(0.2)
        if db.exists():
            with sqlite3.connect(db, timeout=10) as con:
                try:
                    done = con.execute("SELECT COUNT(*) FROM sweep_runs").fetchone()[0]
                except sqlite3.OperationalError:
                    done = 0
    os.killpg(p.pid, signal.SIGKILL)
    p.wait()
    sw = sweep.load(f)
    kept = len(sweep.rows(db, sw.hash))
    assert 20 <= kept < 200, kept
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    keys = [row["run_key"] for row in sweep.rows(db, sw.hash)]
    assert len(keys) == len(set(keys)) == 200
    # the resumed rows are the runs' own: the same as a sweep that was never killed
    sweep.run(sw, tmp_path / "whole.sqlite", jobs=2)
    assert _rows(db, sw.hash) == _rows(tmp_path / "whole.sqlite", sw.hash)
