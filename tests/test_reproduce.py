"""`flbbinn reproduce --quick`: every table of the paper regenerated, in the paper's direction
where we reach it, and every place we do not named with its reason."""

from __future__ import annotations

import json
import subprocess
import sys

from conftest import ROOT


def test_reproduce_quick_writes_every_table_and_names_every_difference(tmp_path):
    out = tmp_path / "rep"
    # from the repository's root, as the README runs it (the scenarios are not installed)
    r = subprocess.run([sys.executable, "-m", "flbbinn.cli", "reproduce", "--quick", "--out", str(out)], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0, r.stderr + r.stdout
    doc = json.loads((out / "reproduction.json").read_text())
    assert doc["schema"] == "flbbinn/reproduction" and doc["version"] == 1 and doc["quick"]
    md = (out / "REPRODUCTION.md").read_text()
    for title in ("Table I:", "Table I over random positions", "Table II", "Table III", "parameter figure"):
        assert title in md
    # the paper's numbers beside ours
    assert "4900 / 60.4 / 52.6" in md and "33372 / 49.2 / 75.4" in md
    assert set(doc["table1"]) == {"static", "moving", "sudden", "house-open", "house-closed"}
    for name, row in list(doc["table1"].items()) + [("real-map", doc["table2"])]:
        # the paper's direction on neurons: far fewer, everywhere
        assert row["flbbinn"]["feature_neurons"] * 10 <= row["binn"]["neurons"], name
        assert row["binn"]["success"] and row["flbbinn"]["success"], name
        assert row["binn"]["collisions"] == 0 and row["flbbinn"]["collisions"] == 0
    # FLBBINN's mean query time is lower than BINN's in most scenarios ...
    checks = doc["checks"]
    assert sum(c["lower_time"] for c in checks.values()) >= 4, checks
    # ... and every scenario that goes against the paper is named with a reason
    against = md.split("## Where our results go against the paper's direction")[1].split("## Direction checks")[0]
    for name, c in checks.items():
        bad = not (c["fewer_neurons"] and c["lower_time"] and c["shorter_path"] and c.get("lower_mean_time_random", True))
        assert (f"**{name}**" in against) == bad, (name, c)
    # Table III: three sigmas, the same queries, no collision; sigma -1.5 keeps the least clearance
    t3 = doc["table3"]["sigma"]
    assert set(t3) == {"-1.5", "-0.5", "-0.1"}
    assert all(v["collisions"] == 0 for v in t3.values())
    assert t3["-1.5"]["min_clearance_m"] <= min(t3["-0.5"]["min_clearance_m"], t3["-0.1"]["min_clearance_m"])
    # elsewhere, without --scenarios, it says where it looked, exit code 2, nothing written
    bad = subprocess.run(
        [sys.executable, "-m", "flbbinn.cli", "reproduce", "--quick", "--scenarios", str(tmp_path), "--out", str(tmp_path / "x")],
        capture_output=True,
        text=True,
    )
    assert bad.returncode == 2 and "--scenarios DIR" in bad.stderr and not (tmp_path / "x" / "REPRODUCTION.md").exists()
    # every figure the report links exists
    for f in ["figures/parameters.png", "figures/random-ratios.png"] + [p for v in doc["figures"].values() if isinstance(v, list) for p in v]:
        assert (out / f).stat().st_size > 10_000, f
        assert f in md
