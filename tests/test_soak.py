"""The soak: seeded random scenarios, each checked (no collision, every target rescued
or a typed reason, no crash, no hang). CI runs 50; `flbbinn soak 1000` is the nightly size."""

from __future__ import annotations

import json
import subprocess
import sys

from flbbinn import sim, soak
from flbbinn.scenario import build_scenario


def test_fifty_random_scenarios_pass_every_check():
    results = soak.run(50, seed=0)
    failed = [(c.seed, c.problems) for c, _ in results if not c.passed]
    assert failed == []
    s = soak.summary([c for c, _ in results])
    assert s["collisions"] == 0
    # the generator gives the checks something to check: changing worlds, breakdowns
    kinds = s["events"]
    assert kinds.get("world", 0) > 0 and kinds.get("failure", 0) > 0
    assert any("features" in d for _, d in results) and any("dynamic" in d for _, d in results)
    # and dense teams meeting head-on in one-cell doors, whose deadlocks are all resolved
    assert s["dense_cases"] > 0 and s["deadlocks"] > 0
    assert s["deadlocks_resolved"] == s["deadlocks"]
    assert s["longest_wait_s"] <= soak.WAIT_LIMIT_S


def test_a_case_is_fixed_by_its_seed_and_loads_as_a_scenario_file():
    assert soak.random_scenario(7) == soak.random_scenario(7)
    assert soak.random_scenario(7) != soak.random_scenario(8)
    sc = build_scenario(soak.random_scenario(7))
    assert sc.spec.name == "soak-7"


def test_the_checks_fail_a_case_with_a_collision_or_a_target_left_without_reason(monkeypatch):
    real = sim.run

    def broken(sc, progress=None):
        doc = real(sc, progress)
        doc["totals"] |= {"collisions": 3, "collisions_broken_down": 1, "deadlocks": 2, "deadlocks_resolved": 1, "longest_wait_s": 30.0}
        doc["targets"][0] |= {"rescued_by": None, "unrescued": None}
        return doc

    monkeypatch.setattr(sim, "run", broken)
    case, _ = soak.check(0, 3)
    assert not case.passed
    assert "2 collisions of robots that could move" in case.problems and case.collisions_broken_down == 1
    assert any("no reason" in p for p in case.problems)
    assert "1 of 2 deadlocks not resolved" in case.problems
    assert any("waited 30.0 s on another" in p for p in case.problems)


def test_the_command_writes_its_results_and_exits_by_the_checks(tmp_path):
    r = subprocess.run([sys.executable, "-m", "flbbinn.cli", "soak", "3", "--seed", "5", "--out", str(tmp_path)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    doc = json.loads((tmp_path / "soak.json").read_text())
    assert doc["schema"] == "flbbinn/soak" and doc["version"] == 1
    assert [c["seed"] for c in doc["cases"]] == [5, 6, 7]
    assert doc["summary"]["passed"] == 3
    assert not (tmp_path / "failed").exists()
