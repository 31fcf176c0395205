"""`flbbinn bench scale`: the field-solve comparison and whole runs into the database,
the report, and the memory the fields hold."""

from __future__ import annotations

import sqlite3

import pytest

from flbbinn.bench import scale


def test_scale_runs_into_the_database_and_reports(tmp_path):
    pytest.importorskip("scipy")
    db = tmp_path / "b.sqlite"
    cases = (scale.Case(40, 2, 3, "steady", False), scale.Case(40, 2, 3, "budget", False), scale.Case(40, 1, 2, "steady", True))
    exp = scale.bench_scale(db, seed=3, repeats=1, solve_sizes=(48,), cases=cases)
    con = sqlite3.connect(db)
    solves = con.execute("SELECT size, tolerance, steady_s, sweeps, dijkstra_s FROM scale_solves WHERE experiment_id = ?", (exp,)).fetchall()
    assert sorted((s, t) for s, t, *_ in solves) == [(48, 1e-12), (48, 1e-6)]
    assert all(st > 0 and sw >= 1 and dj > 0 for _, _, st, sw, dj in solves)
    runs = {
        (c, d): (rescued, rtf, bpc, rss)
        for c, d, rescued, rtf, bpc, rss in con.execute(
            "SELECT compute, dynamic, rescued, realtime_factor, bytes_per_cell_per_field, peak_rss_mb FROM scale_runs WHERE experiment_id = ?", (exp,)
        )
    }
    assert set(runs) == {("steady", 0), ("budget", 0), ("steady", 1)}
    # every target rescued on these small maps, faster than real time
    assert all(r[0] == n for r, n in zip((runs[("steady", 0)], runs[("budget", 0)], runs[("steady", 1)]), (3, 3, 2)))
    assert all(r[1] > 1 for r in runs.values())
    # from the allocation sizes: a steady field keeps 8 bytes a cell, a stepped one 34
    # a padded neuron (42 x 42 of them for 40 x 40 cells)
    assert runs[("steady", 0)][2] == 8.0
    assert runs[("budget", 0)][2] == 34 * 42 * 42 / (40 * 40)
    assert all(r[3] > 10 for r in runs.values())
    con.close()
    p = scale.report(db, tmp_path / "rep")
    text = p.read_text()
    assert "One steady field against one Dijkstra" in text and "| 40² | 2 | 3 | steady | static | 3/3 |" in text
    assert (tmp_path / "rep" / "scale.png").stat().st_size > 1000


def test_fitted_exponents_recover_a_known_law():
    rows = [{"size": s, "targets": t, "wall_s": 1e-6 * (s * s) ** 1.2 * t**0.8} for s in (64, 128, 256) for t in (2, 8)]
    fit = scale.fit_exponents(rows)
    assert fit is not None
    assert abs(fit["cells"] - 1.2) < 1e-9 and abs(fit["targets"] - 0.8) < 1e-9


def test_each_compute_model_is_the_scenarios_time_model():
    steady = scale.scenario_data(scale.Case(40, 1, 2, "steady", False), 3)["time"]
    loose = scale.scenario_data(scale.Case(40, 1, 2, "steady-1e-6", True), 3)["time"]
    budget = scale.scenario_data(scale.Case(40, 1, 2, "budget", False), 3)["time"]
    assert steady["steady"] is True and "steady_tolerance" not in steady
    assert loose["steady"] is True and loose["steady_tolerance"] == 1e-6
    assert budget["updates_per_s"] == 20.0 and "steady" not in budget
    read = scale.scenario_data(scale.Case(40, 1, 2, "steady-read", False), 3)["time"]
    assert read["steady"] is True and read["steady_where_read"] is True
    assert "steady_where_read" not in steady
    with pytest.raises(scale.FlbbinnError, match="compute 'fast'"):
        scale.scenario_data(scale.Case(40, 1, 2, "fast", False), 3)
