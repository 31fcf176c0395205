"""`flbbinn reproduce --quick`: every table of the paper regenerated with the paper's
numbers, the paper's method as written and ours side by side; every sentence that
states a direction agrees with the numbers beside it; every claim of the paper that is
not reproduced is listed."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import ROOT
from flbbinn.reproduce.methods import FLBBINN_METHODS, LABELS, METHODS, RANDOM_METHODS, direction
from flbbinn.reproduce.paper import implied_waits, robot_speed
from flbbinn.reproduce.report import table3_trend
from flbbinn.reproduce.sigma import TABLE3_METHODS


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("rep") / "rep"
    # from the repository's root, as the README runs it (the scenarios are not installed)
    r = subprocess.run([sys.executable, "-m", "flbbinn.cli", "reproduce", "--quick", "--out", str(out)], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0, r.stderr + r.stdout
    return out, json.loads((out / "reproduction.json").read_text()), (out / "REPRODUCTION.md").read_text()


def test_every_table_shows_the_papers_method_beside_ours(quick):
    out, doc, md = quick
    assert doc["schema"] == "flbbinn/reproduction" and doc["version"] == 2 and doc["quick"]
    for title in ("Table I: the worked example", "Table I by the paper's protocol", "Table II", "Table III", "parameter figure", "Fig. 4"):
        assert title in md
    # the paper's numbers beside ours
    assert "4900 / 60.4 / 52.6" in md and "33372 / 49.2 / 75.4" in md
    assert set(doc["table1"]) == {"static", "moving", "sudden", "house-open", "house-closed"}
    for name, row in list(doc["table1"].items()) + [("real-map", doc["table2"])]:
        for k in METHODS:
            r = row[k]
            if k != "chi":  # Chi et al.'s plans keep no ring and may touch an obstacle
                assert r["collisions"] == 0, (name, k)
            if k not in ("chi", "paper_a5"):  # the paper's A = 5 stalls on its plateau
                assert r["success"], (name, k)
            # neurons counted the same way for all: what the plan used, each part in its own field
            if r["feature_neurons"] is None or r["fallback"] or r["repaired_neurons"]:
                assert r["neurons"] == row["grid_neurons"], (name, k)
            else:
                assert r["neurons"] == r["feature_neurons"] + r["corner_neurons"] + r["searched_cells"], (name, k)
        assert row["paper"]["rules"] == "paper" and row["ours"]["rules"] == "flbbinn" and row["printed"]["rules"] == "printed"
        # the paper's A = 5 beside our A = 10, its mission's stalls and rescues counted
        for k in ("paper", "paper_a5"):
            m = row["missions"][k]
            assert 0 <= m["rescued"] <= m["targets"] and m["stalls"] >= 0
        assert 0.0 <= row["r_rep_sensed"]["paper"] <= 1.0
    for t in doc["table1_random"].values():
        assert set(RANDOM_METHODS) <= set(t["summary"])
        assert len(t["rows"]) == len(doc["seeds"])
    for e in doc["table3"]["sigma"].values():
        assert {"printed", "paper", "paper_early", "ours"} <= set(e)
    # Fig. 4: three sigma under the paper's method and ours, each path with its clearances
    for name in ("paper", "ours"):
        runs = doc["fig4"][name]
        assert set(runs) == {"-1.5", "-0.5", "-0.1"}
        for r in runs.values():
            assert r["path_length_m"] > 0 and r["min_clearance_m"] is not None and r["mean_clearance_near_m"] is not None
            assert f"{r['path_length_m']:.1f}" in md
    assert doc["fig4"]["paper"]["-0.5"]["beta"] == doc["paper_beta"] > 0 and doc["fig4"]["ours"]["-0.5"]["beta"] == 0
    assert set(doc["fig4"]["beta_sweep"]) == {"0.25", "0.5", "1"}
    # every figure the report links exists
    figs = [doc["figures"]["parameters"], doc["figures"]["random"], doc["figures"]["sigma"]]
    figs += [p for v in doc["figures"].values() if isinstance(v, list) for p in v]
    for f in figs:
        assert (out / f).stat().st_size > 10_000, f
        assert f in md


def test_every_direction_sentence_agrees_with_its_numbers(quick):
    _, doc, md = quick
    rows = dict(doc["table1"]) | {"real-map": doc["table2"]}
    for name, row in rows.items():
        for k in FLBBINN_METHODS:
            d = direction(row, k)
            text = doc["sentences"][name][k]
            assert text in md
            assert doc["claims"][name][k]["lower_time"] == d["lower_time"]
            f, b = row[k], row["binn"]
            if not (f["success"] and b["success"]):
                assert "did not reach the query target" in text
                continue
            if f["path_length_m"] < b["path_length_m"] - 1e-9:
                assert "its path is shorter" in text
            elif f["path_length_m"] > b["path_length_m"] + 1e-9:
                assert "its path is longer" in text
            assert ("took less time" in text) == d["lower_time"], (name, k, text)
            assert ("used far fewer neurons" in text) == d["fewer_neurons"], (name, k, text)
            assert ("never established" in text) == (f["fallback_cause"] == "incomplete")
    # each claim of the paper not reproduced is listed, with the paper's rules among them
    for k in FLBBINN_METHODS:
        failed = [n for n, r in rows.items() if not r[k]["success"]]
        head = f"{LABELS[k]}, the worked example: did not reach the query target in "
        assert [f for f in doc["findings"] if f.startswith(head)] == (
            [head + f"{len(failed)} of {len(rows)} scenarios: " + _after(doc, head)] if failed else []
        )
        for claim, words in (("fewer_neurons", "far fewer neurons"), ("lower_time", "less time"), ("shorter_path", "a path no longer")):
            bad = [n for n, r in rows.items() if not direction(r, k)[claim] and r[k]["success"]]
            head = f"{LABELS[k]}, the worked example: not {words} than BINN in "
            listed = [f for f in doc["findings"] if f.startswith(head)]
            assert listed == ([head + f"{len(bad)} of {len(rows)} scenarios: " + listed[0].split("scenarios: ", 1)[1]] if bad else []), (k, claim)
            for n in bad:
                assert n in listed[0]
    # Table III against the paper's direction (travel rising with sigma, 20/20 each)
    t3 = doc["table3"]
    for k, _, _ in TABLE3_METHODS:
        tr = table3_trend(t3, k)
        same = tr["travel_rises"] and all(v == t3["reps"] for v in tr["success"])
        way = "the paper's direction" if same else "not the paper's direction"
        head = f"{LABELS[k]}, Table III ({way}):"
        assert len([f for f in doc["findings"] if f.startswith(head)]) == 1, k
    # every random variant whose R_rep reached 1 under the paper's gate is named
    for n, t in doc["table1_random"].items():
        for r in t["rows"]:
            for k in ("printed", "paper"):
                if r[k]["fallback"] is None and r[k]["success"] and r["binn"]["success"] or r[k]["fallback_cause"] == "does_not_terminate":
                    assert any(f.startswith(f"{LABELS[k]}, {n} seed {r['seed']}: R_rep reached 1") for f in doc["findings"]), (k, n, r["seed"])
    section = md.split("## Where the paper's claims are not reproduced")[1].split("## Direction checks")[0]
    for f in doc["findings"]:
        assert f in section


def test_time_model_is_calibrated_once_and_reported(quick):
    _, doc, md = quick
    tm = doc["time_model"]
    assert tm["speed_mps"] == robot_speed() == 1.4
    # the static query's BINN waits as long as the paper implies (the calibration), within 0.2 s
    assert abs(tm["waits"]["static"]["ours_s"] - implied_waits()["static"]) < 0.2
    # a larger network waits longer under the same budget
    assert tm["waits"]["real-map"]["ours_s"] > 5 * tm["waits"]["static"]["ours_s"]
    assert "the paper's implied wait" in md and "the paper's stated wait" in md and "45.3 s" in md


def test_table3_says_how_clearance_follows_sigma(quick):
    _, doc, md = quick
    t3 = doc["table3"]
    assert set(t3["sigma"]) == {"-1.5", "-0.5", "-0.1"}
    for e in t3["sigma"].values():
        for k, _, _ in TABLE3_METHODS:
            assert e[k]["collisions"] == 0
            assert len(e[k]["runs"]) == t3["reps"]
    for k in ("ours",):
        clear = [t3["sigma"][s][k]["mean_min_clearance_m"] for s in ("-1.5", "-0.5", "-0.1")]
        rises = all(b >= a - 1e-9 for a, b in zip(clear, clear[1:])) and clear[-1] > clear[0] + 1e-3
        assert any(("the mean min clearance rises" in n) == rises for n in doc["table3_notes"] if n.startswith("FLBBINN, ours:"))


def test_reproduce_elsewhere_names_where_it_looked(tmp_path):
    bad = subprocess.run(
        [sys.executable, "-m", "flbbinn.cli", "reproduce", "--quick", "--scenarios", str(tmp_path), "--out", str(tmp_path / "x")],
        capture_output=True,
        text=True,
    )
    assert bad.returncode == 2 and "--scenarios DIR" in bad.stderr and not (tmp_path / "x" / "REPRODUCTION.md").exists()


def test_outside_a_checkout_reproduce_finds_the_scenarios_installed_with_the_package(tmp_path, monkeypatch):
    import flbbinn
    from flbbinn.reproduce import NAMES, PAPER_SCENARIOS, find_scenarios

    monkeypatch.chdir(tmp_path)
    found = find_scenarios()
    assert found == PAPER_SCENARIOS and found.is_relative_to(Path(flbbinn.__file__).resolve().parent)
    assert all((found / f"{n}.yaml").is_file() for n in NAMES)
    # the real map's scenario reads its building from beside it, in the package too
    sc = flbbinn.load_scenario(found / "real-map.yaml")
    assert sc.map.width > 0
    # the repository's scenarios folder is the same files (a link to the package's; an
    # installed, not editable, package has copies of them)
    assert (ROOT / "scenarios" / "paper").resolve() == ROOT / "python" / "flbbinn" / "scenarios" / "paper"
    for f in sorted((ROOT / "scenarios" / "paper").glob("*.yaml")):
        assert (PAPER_SCENARIOS / f.name).read_bytes() == f.read_bytes(), f.name


def _after(doc: dict, head: str) -> str:
    """The rest of the finding that starts with `head`, after its count."""
    return next(f for f in doc["findings"] if f.startswith(head)).split("scenarios: ", 1)[1]
