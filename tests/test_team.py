"""Dense teams without deadlock, and `flbbinn bench team`: MAPF instances as rescues,
each robot sent to its own agent's goal, so that robots meet head-on in one-cell
corridors and doors."""

from __future__ import annotations

import sqlite3
import subprocess
import sys

import pytest

from conftest import MAPS
from flbbinn import sim
from flbbinn.bench import db as bdb
from flbbinn.bench.team import dense_row, dense_scenario
from flbbinn.scenario import build_scenario


def dense(name: str, robots: int, rule: str, breakdowns: int = 0, fields: str = "steady") -> dict:
    return dense_row(sim.run(build_scenario(dense_scenario(MAPS, name, robots, rule, breakdowns, fields))), 0.0)


@pytest.mark.parametrize("name", ["warehouse-10-20-10-2-1", "room-32-32-4"])
def test_sixty_four_robots_head_on_rescue_everything_and_resolve_every_deadlock(name):
    r = dense(name, 64, "reassign")
    assert r["rescued"] == r["reachable"] == r["targets"] == 64
    assert r["collisions"] == 0
    # the instance has deadlocks, and the rule ends each one at once, none by a stall
    assert r["deadlocks"] >= 10
    assert r["resolved"] == r["reassigned"] == r["deadlocks"]
    assert r["gave_back"] == 0 and r["stalls"] == 0
    # nobody is left waiting on another robot until the stall timeout (5 s)
    assert r["longest_wait_s"] < 5.0


def test_robots_that_break_down_in_the_aisles_are_gone_round_and_their_targets_taken_over():
    r = dense("warehouse-10-20-10-2-1", 64, "reassign", breakdowns=4)
    assert r["rescued"] == r["reachable"] == 64
    assert r["collisions"] == 0
    assert r["resolved"] == r["deadlocks"] and r["stalls"] == 0


def test_swapping_targets_ends_the_same_deadlocks_without_a_stall():
    r = dense("room-32-32-4", 64, "swap")
    assert r["rescued"] == 64 and r["collisions"] == 0
    assert r["resolved"] == r["deadlocks"] > 10
    assert r["swapped"] > 0 and r["gave_back"] == 0 and r["stalls"] == 0


def test_without_a_rule_the_same_deadlocks_last_until_a_robot_gives_up():
    r = dense("room-32-32-4", 64, "off")
    assert r["collisions"] == 0 and r["deadlocks"] > 0
    assert r["swapped"] == r["yielded"] == r["reassigned"] == 0
    assert r["gave_back"] > 0 and r["stalls"] > 0
    assert r["longest_wait_s"] >= 5.0


def test_under_a_compute_budget_robots_wait_on_the_robot_that_holds_the_activity_back():
    # the other robots are inhibitory inputs of a stepped field: one standing in a door
    # hides the target from the robots behind it, which see no activity. Counted as a
    # wait on it, the deadlock rule ends it (before, one target of this instance was
    # still waited for at the time limit, 1280 s)
    r = dense("room-32-32-4", 64, "reassign", fields="budget")
    assert r["rescued"] == r["reachable"] == 64 and r["collisions"] == 0
    assert r["deadlocks"] > 0 and r["resolved"] == r["reassigned"] == r["deadlocks"]


def test_robots_sent_back_and_forth_by_changing_fields_are_livelocks_and_give_their_targets_back():
    # fields stepped by a budget change as the robots (inhibitory inputs) move, and send
    # robots back and forth between the aisles
    off = dense("warehouse-10-20-10-2-1", 32, "off", fields="budget")
    assert off["livelocks"] > 0 and off["livelocks_resolved"] == 0
    on = dense("warehouse-10-20-10-2-1", 32, "reassign", fields="budget")
    assert on["livelocks"] > 0 and on["livelocks_resolved"] == on["livelocks"]
    assert on["rescued"] == on["reachable"] == 32 and on["collisions"] == 0


def test_an_older_database_keeps_its_dense_runs_as_steady_ones(tmp_path):
    path = tmp_path / "old.sqlite"
    con = bdb.connect(path)
    exp, _ = bdb.experiment(con, "team", {}, "0.1.0", "host", "2026-12-16T00:00:00+00:00")
    con.execute("DROP TABLE dense_runs")
    old_cols = "experiment_id, map, robots, breakdowns, rule, success, rescued, targets, reachable, collisions, deadlocks, resolved, reassigned, swapped, yielded, gave_back, stalls, longest_wait_s, makespan_s, distance_m, wall_s"
    con.execute(f"CREATE TABLE dense_runs ({old_cols}, PRIMARY KEY (experiment_id, map, robots, breakdowns, rule))")
    con.execute(f"INSERT INTO dense_runs VALUES ({', '.join(['?'] * 21)})", (exp, "room", 8, 0, "off", *[1] * 16))
    con.commit()
    con.close()
    con = bdb.connect(path)
    row = con.execute("SELECT map, rule, fields, livelocks, rescued FROM dense_runs").fetchall()
    assert row == [("room", "off", "steady", None, 1)]


def test_bench_team_quick_fills_its_tables_and_writes_its_report(tmp_path):
    db, out = tmp_path / "b.sqlite", tmp_path / "report"
    cmd = [sys.executable, "-m", "flbbinn.cli", "bench", "team", "--quick", "--db", str(db), "--out", str(out), "--maps", str(MAPS)]
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    con = sqlite3.connect(db)
    # 2 maps x 2 sizes x 1 instance x 4 allocations; 2 maps x 2 team sizes x 2 breakdowns
    # x 4 rules with steady fields, and 2 maps x 2 team sizes x 2 rules with budget fields
    methods = [m for (m,) in con.execute("SELECT DISTINCT method FROM team_runs ORDER BY method")]
    assert methods == ["activity", "auction", "routing-distance", "routing-makespan"]
    assert con.execute("SELECT COUNT(*) FROM team_runs").fetchone()[0] == 16
    assert con.execute("SELECT fields, COUNT(*) FROM dense_runs GROUP BY fields ORDER BY fields").fetchall() == [("budget", 8), ("steady", 32)]
    assert con.execute("SELECT COUNT(*) FROM dense_runs WHERE livelocks IS NULL").fetchone()[0] == 0
    # every method rescued everything; no makespan beats its lower bound
    bad = con.execute("SELECT COUNT(*) FROM team_runs WHERE rescued < targets OR collisions > 0 OR makespan_s < lower_bound_s - 1e-9").fetchone()[0]
    assert bad == 0
    text = (out / "README.md").read_text()
    assert "Each method's makespan ÷ the best known" in text and "Dense teams" in text
    assert "Fields stepped by a compute budget" in text
    assert (out / "team.png").stat().st_size > 10_000 and (out / "dense.png").stat().st_size > 10_000
    # a second run of the same configuration is a new experiment; the report is the latest's
    assert "team experiment 1 written" in " ".join(r.stdout.split())


def test_bench_team_names_a_missing_map(tmp_path):
    (tmp_path / "movingai").mkdir()
    cmd = [sys.executable, "-m", "flbbinn.cli", "bench", "team", "--quick", "--db", str(tmp_path / "b.sqlite"), "--maps", str(tmp_path)]
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 2
    assert "room-32-32-4.map:amapoftheteambenchmarkismissing" in "".join(r.stderr.split())
