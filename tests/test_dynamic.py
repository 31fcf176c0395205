"""Changing worlds: the schema of moving and sudden obstacles and doors, and the paper's
moving, sudden and house scenarios run through the simulator."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from conftest import SCENARIOS
from flbbinn import run, sim
from flbbinn.errors import ScenarioError
from flbbinn.scenario import build_scenario, load_scenario

BASE = """schema: flbbinn/scenario
version: 1
coordinates: cell1
map: {size: [30, 20]}
robots:
  - start: [2, 10]
targets:
  - [28, 10]
"""


def write(tmp_path, text):
    p = tmp_path / "s.yaml"
    p.write_text(text)
    return p


@pytest.mark.parametrize(
    "dynamic, message",
    [
        ("{moving_obstacles: [{from: [5, 5], to: [40, 5]}]}", r"dynamic\.moving_obstacles\[0\]\.to: \(40, 5\) is outside the 30x20 map"),
        ("{moving_obstacles: [{from: [5, 5], to: [9, 5], speed_mps: 0}]}", r"dynamic\.moving_obstacles\[0\]\.speed_mps: .*greater than 0"),
        (
            "{sudden_obstacles: [{shapes: [{rect: [[5, 5], [6, 6]]}], at_s: 3, trigger_line: [[1, 1], [2, 2]]}]}",
            r"sudden_obstacles\[0\]: give exactly one of at_s, trigger_line, trigger_region",
        ),
        ("{sudden_obstacles: [{shapes: [{rect: [[5, 5], [6, 6]]}]}]}", r"sudden_obstacles\[0\]: give exactly one of .*got none"),
        ("{sudden_obstacles: [{shapes: [{rect: [[50, 5], [60, 6]]}], at_s: 1}]}", r"sudden_obstacles\[0\]\.shapes\[0\]\.rect: .* lies outside the 30x20 map"),
        ("{doors: [{shapes: [{cells: [[5, 5]]}], toggles_s: [5, 3]}]}", r"doors\[0\]\.toggles_s: \[5\.0, 3\.0\] must be increasing"),
        ("{doors: [{shapes: [], open: false}]}", r"doors\[0\]\.shapes: .*at least 1"),
        ("{doors: [{shapes: [{cells: [[5, 5]]}]}]}", r"doors\[0\]: .*the door never closes"),
        ("{sudden_obstacles: [{shapes: [{cells: [[5, 5]]}], trigger_line: [[3, 3], [3, 3]]}]}", r"sudden_obstacles\[0\]: .*trigger_line .* has no length"),
        ("{sudden_obstacles: [{shapes: [{cells: [[5, 5]]}], trigger_region: [[3, 3], [9, 3]]}]}", r"sudden_obstacles\[0\]: .*trigger_region .* has no area"),
    ],
)
def test_bad_dynamic_obstacles_are_named_with_their_place(tmp_path, dynamic, message):
    with pytest.raises(ScenarioError, match=message) as e:
        load_scenario(write(tmp_path, BASE + f"dynamic: {dynamic}\n"))
    assert "s.yaml:" in str(e.value)  # the file and line


def test_a_door_that_closes_makes_the_robot_wait_for_it_to_open(tmp_path):
    # a wall across the room with one door; closed from 0 to 20 s, then open
    text = (
        BASE
        + """obstacles:
  - rect: [[15, 1], [15, 8]]
  - rect: [[15, 12], [15, 20]]
dynamic:
  doors:
    - shapes: [{rect: [[15, 9], [15, 11]]}]
      open: false
      toggles_s: [20]
time: {max_time_s: 200}
stall_timeout_s: 60
parameters: {A: 10}
"""
    )
    sc = load_scenario(write(tmp_path, text))
    doc = run(sc)
    assert doc["totals"]["success"], doc["events"]
    assert doc["totals"]["collisions"] == 0
    assert any(e["kind"] == "world" and e["detail"] == "door 0 opened" and abs(e["time_s"] - 20) < 0.11 for e in doc["events"])
    # nobody passes the door column while it is closed
    for t, x, _y in doc["robots"][0]["trajectory"]:
        if t < 20:
            assert x < 14.0
    assert doc["targets"][0]["time_s"] > 20 + 12


def _eq6(sc, t):
    """The moving discs' cells by equation (6), written out here from the scenario."""
    m = sc.map
    jj, ii = np.mgrid[0 : m.height, 0 : m.width]
    px, py = m.origin_m[0] + (ii + 0.5) * m.resolution_m, m.origin_m[1] + (jj + 0.5) * m.resolution_m
    out = np.zeros((m.height, m.width), dtype=bool)
    for d in sc.dynamics["discs"]:
        (ax, ay), (bx, by) = d["from_m"], d["to_m"]
        length = math.hypot(bx - ax, by - ay)
        s = min(max(t - d["start_s"], 0) * d["speed_mps"] / length, 1.0)
        cx, cy = ax + s * (bx - ax), ay + s * (by - ay)
        out |= ((px - cx) ** 2 + (py - cy) ** 2) / d["lambda_m2"] < 1.0
    return out


def test_moving_scenario_follows_equation_6_and_robots_keep_clear():
    sc = load_scenario(SCENARIOS / "paper" / "moving.yaml")
    doc = run(sc)
    assert doc["totals"]["success"] and doc["totals"]["collisions"] == 0
    for t in np.arange(0, 80, 0.1):
        world = sim.world_at(sc, float(t), doc["events"])
        assert np.array_equal(world & ~sc.map.blocked, _eq6(sc, float(t)) & ~sc.map.blocked), t
    # no robot stands in an obstacle cell, moving ones included, at any period
    for r in doc["robots"]:
        for t, x, y in r["trajectory"][::5]:
            i, j = sc.map.world_to_cell(x, y)
            assert not sim.world_at(sc, t, doc["events"])[j, i], (t, x, y)
    stop = [e for e in doc["events"] if e["kind"] == "world" and "stopped" in e["detail"]]
    assert len(stop) == 4 and all(abs(e["time_s"] - 14.0) < 0.15 for e in stop)


def test_moving_bar_closes_the_gap_into_a_u_before_the_query_robot_gets_there():
    """The paper's moving scenario: the bar stops spanning (20, 45)-(50, 39) and closes
    the gap between C and D before the query's robot can reach it, so BINN's query goes
    another, far longer way than in the same map without the bar (and than in the
    static scenario)."""
    path = SCENARIOS / "paper" / "moving.yaml"
    sc = load_scenario(path)
    q = run(sc)["query"]
    data = yaml.safe_load(path.read_text())
    data["dynamic"]["moving_obstacles"] = []
    still = run(build_scenario(data, path))["query"]
    static = run(load_scenario(SCENARIOS / "paper" / "static.yaml"))["query"]
    stopped = max(e["time_s"] for e in q["binn"]["world_events"] if "stopped" in e["detail"])
    # the gap between C (x to 44) and D (x from 52) at y 39-42 (cell1) is shut across then
    world = sim.world_at(sc, stopped, q["binn"]["world_events"])
    assert all(world[38:42, i].any() for i in range(44, 51))
    # ... before a robot from the query's start could be there at its speed
    (sx, sy), speed = q["start_m"], sc.spec.robots[0].speed_mps
    assert stopped < math.hypot(47.5 - sx, 39.5 - sy) / speed / 2
    for k in ("binn", "flbbinn"):
        assert q[k]["success"] and q[k]["collisions"] == 0
    # without the bar the way runs through the gap; with it, round E in the west
    through_gap = lambda p: any(44 <= x <= 52 and 38 <= y <= 43 for x, y in p)  # noqa: E731
    assert through_gap(still["binn"]["path_m"]) and not through_gap(q["binn"]["path_m"])
    assert min(x for x, _ in q["binn"]["path_m"]) < 10
    assert q["binn"]["path_length_m"] > still["binn"]["path_length_m"] + 30
    assert q["binn"]["path_length_m"] > static["binn"]["path_length_m"] + 30


def test_sudden_obstacles_appear_and_robots_go_round_them():
    sc = load_scenario(SCENARIOS / "paper" / "sudden.yaml")
    doc = run(sc)
    assert doc["totals"]["success"] and doc["totals"]["collisions"] == 0
    q = doc["query"]
    for k in ("flbbinn", "binn"):
        assert q[k]["success"] and q[k]["collisions"] == 0
        appeared = [e["time_s"] for e in q[k]["world_events"]]
        # L1 at 4 s; L2 only if the robot's way crosses its trigger line
        assert abs(appeared[0] - 4.0) < 0.11
        crossed = any(min(a[1], b[1]) <= 29.5 <= max(a[1], b[1]) and 29 <= a[0] <= 50 for a, b in zip(q[k]["path_m"], q[k]["path_m"][1:]))
        assert (len(appeared) == 2) == crossed
    # the L in front of it costs BINN a detour against the static scenario's query
    static = run(load_scenario(SCENARIOS / "paper" / "static.yaml"))["query"]
    assert q["binn"]["path_length_m"] > static["binn"]["path_length_m"] + 5
    assert q["flbbinn"]["replans"] >= 2


def test_house_with_door_closed_takes_the_far_longer_way():
    docs = {k: run(load_scenario(SCENARIOS / "paper" / f"house-{k}.yaml")) for k in ("open", "closed")}
    for d in docs.values():
        assert d["totals"]["success"] and d["totals"]["collisions"] == 0
    o, c = docs["open"]["query"], docs["closed"]["query"]
    for k in ("flbbinn", "binn"):
        assert c[k]["success"]
        assert c[k]["path_length_m"] > o[k]["path_length_m"] + 25, (k, o[k]["path_length_m"], c[k]["path_length_m"])
        # never through door L's cells while it is closed
        door = {(i, 39) for i in range(10, 15)} | {(i, 40) for i in range(10, 15)}
        m = load_scenario(SCENARIOS / "paper" / "house-closed.yaml").map
        assert not any(tuple(m.world_to_cell(x, y)) in door for x, y in c[k]["path_m"])
