"""Every output names what produced it (issue 19): a query that fell back to BINN says so
in the summary, in results.json and in the figure's legend; the assignment references
are named by what they are."""

from __future__ import annotations

import json
import subprocess
import sys

import matplotlib.figure
import numpy as np
import pytest

from flbbinn import plots, results
from flbbinn.scenario import load_scenario

#: Two rooms joined by a door in the wall at x = 15; the robots and their targets stay in
#: the west room, so the learned graph has no neuron the query's east target sees; with
#: the local joins, the repair and the corners off the query must fall back to BINN.
ROOMS = """schema: flbbinn/scenario
version: 1
name: rooms
coordinates: cell
map: {size: [30, 20]}
obstacles:
  - rect: [[15, 0], [15, 7]]
  - rect: [[15, 12], [15, 19]]
robots:
  - {start: [2, 2], speed_mps: 1.0, radius_m: 0.3}
targets: [[10, 16], [3, 12], [11, 3]]
parameters: {A: 10}
time: {steady: true, max_time_s: 300}
features:
  join_radius: 0
  repair: false
  corners: false
  query_start: [4, 4]
  query_target: [26, 16]
"""


@pytest.fixture(scope="module")
def fell_back(tmp_path_factory):
    d = tmp_path_factory.mktemp("rooms")
    (d / "rooms.yaml").write_text(ROOMS)
    r = subprocess.run([sys.executable, "-m", "flbbinn.cli", "run", d / "rooms.yaml", "--out", d / "out"], capture_output=True, text=True)
    return d, r


def test_a_fallback_is_named_in_the_summary_and_results(fell_back):
    d, r = fell_back
    assert r.returncode == 0, r.stderr + r.stdout
    doc = json.loads((d / "out" / "results.json").read_text())
    q = doc["query"]["flbbinn"]
    assert q["success"] and q["fallback"] == "binn" and q["fallback_cause"] == "no_path" and q["rules"] == "flbbinn"
    # the summary says the query was BINN's, and counts the grid, not the feature neurons
    line = next(x for x in r.stdout.splitlines() if x.startswith("query by") and "BINN (" in x)
    assert "no_path" in line and f"{doc['totals']['neurons']} grid neurons" in line
    assert "assignment cost (start-to-target path distances)" in r.stdout and "the least possible" in r.stdout
    assert "no team could rescue all before" in " ".join(r.stdout.split())


def test_a_fallback_is_named_in_the_figures_legend(fell_back, monkeypatch):
    d, _ = fell_back
    doc = json.loads((d / "out" / "results.json").read_text())
    sc = load_scenario(d / "rooms.yaml")
    seen: list[str] = []
    save = matplotlib.figure.Figure.savefig

    def spy(fig, *a, **k):
        for ax in fig.axes:
            if ax.get_legend() is not None:
                seen.extend(t.get_text() for t in ax.get_legend().get_texts())
        return save(fig, *a, **k)

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", spy)
    plots.feature_neurons(sc, doc, np.zeros((sc.map.height, sc.map.width)), d / "f.png")
    # the legend names the method that drove each part: BINN after the fallback
    label = next(t for t in seen if "no_path" in t)
    assert label.startswith(results.query_method(doc["query"]["flbbinn"])) and "BINN" in label
    assert not any(t.startswith("FLBBINN (ours) ") and "BINN" not in t for t in seen)


def test_query_method_names_each_case():
    assert results.query_method({"rules": "flbbinn", "fallback": None}) == "FLBBINN (ours)"
    assert (
        results.query_method({"rules": "paper", "fallback": "binn", "fallback_cause": "incomplete"})
        == "climbing (7) (FLBBINN (the paper's method, fixed loop) waits for R_rep = 1)"
    )
    assert results.query_method({"rules": "flbbinn", "fallback": "binn", "fallback_cause": "no_path", "replans": 2}) == "FLBBINN (ours), then BINN (no_path)"
    n = results.query_neurons({"feature_neurons": 7, "corner_neurons": 0, "searched_cells": 30, "fallback": None}, 600)
    assert n == "7 feature neurons + 30 searched cells"
    assert results.query_neurons({"feature_neurons": 7, "fallback": "binn"}, 600).startswith("600 grid neurons")


def test_figures_draw_on_a_given_axes_and_leave_the_backend_alone(fell_back):
    from matplotlib.figure import Figure

    d, _ = fell_back
    doc = json.loads((d / "out" / "results.json").read_text())
    sc = load_scenario(d / "rooms.yaml")
    before = matplotlib.get_backend()
    fig = Figure()
    left, right = fig.subplots(1, 2)
    assert plots.trajectories(sc, doc, ax=left) is fig
    assert plots.feature_neurons(sc, doc, np.zeros((sc.map.height, sc.map.width)), ax=right) is fig
    # every mark is explained: robots' lines and starts, targets, neurons, edges, the ring
    names = {t.get_text() for ax in (left, right) for t in ax.get_legend().get_texts()}
    assert {"robot start", "target, rescued", "feature neuron (numbered)", "feature matrix edge", "safety ring (activity < 0)"} <= names
    assert matplotlib.get_backend() == before


def test_a_real_maps_figures_keep_to_its_known_part_and_key_unknown_apart():
    import matplotlib.pyplot as plt

    sc = load_scenario("real-map")
    m = sc.map
    known = np.argwhere(m.occupancy != -1)
    fig, ax = plt.subplots()
    plots._draw_map(ax, sc)
    x0, _, y0, _ = m.extent_m()
    r = m.resolution_m
    lo_x, hi_x = x0 + known[:, 1].min() * r, x0 + (known[:, 1].max() + 1) * r
    lo_y, hi_y = y0 + known[:, 0].min() * r, y0 + (known[:, 0].max() + 1) * r
    (ax0, ax1), (ay0, ay1) = ax.get_xlim(), ax.get_ylim()
    # within a twentieth of the known span (and two cells) of the known part
    span = max(hi_x - lo_x, hi_y - lo_y)
    assert lo_x - 0.05 * span - 2 * r - 1e-9 <= ax0 <= lo_x and hi_x <= ax1 <= hi_x + 0.05 * span + 2 * r + 1e-9
    assert lo_y - 0.05 * span - 2 * r - 1e-9 <= ay0 <= lo_y and hi_y <= ay1 <= hi_y + 0.05 * span + 2 * r + 1e-9
    labels = ax.get_legend_handles_labels()[1]
    assert "unknown" in labels and "obstacle" in labels
    plt.close(fig)
