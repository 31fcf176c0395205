"""Runs as ROS 2 bags in MCAP storage (`flbbinn.rosbag`), read back with an independent
reader (the mcap library's ROS 2 decoder, not rosbags, which wrote them) and checked
against results.json."""

from __future__ import annotations

import json
import subprocess
import sys
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from conftest import ROOT

pytest.importorskip("rosbags")
mcap_ros2 = pytest.importorskip("mcap_ros2.reader")
from mcap.reader import make_reader  # noqa: E402

from flbbinn import load_scenario, rosbag  # noqa: E402
from flbbinn import results as res  # noqa: E402
from flbbinn.sim import run_with_features  # noqa: E402

SCENARIO = ROOT / "scenarios" / "paper" / "moving.yaml"


@pytest.fixture(scope="module")
def run_and_bag(tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    bag = out / "bag"
    r = subprocess.run(
        [sys.executable, "-m", "flbbinn.cli", "run", str(SCENARIO), "--out", str(out / "o"), "--no-figures", "--mcap", str(bag)], capture_output=True, text=True
    )
    assert r.returncode == 0, r.stderr
    return res.read(out / "o" / "results.json"), bag


def messages(bag: Path) -> list:
    return list(mcap_ros2.read_ros2_messages(str(bag / f"{bag.name}.mcap")))


def test_the_bag_holds_every_topic_with_its_ros2_type(run_and_bag):
    doc, bag = run_and_bag
    types = {m.channel.topic: m.schema.name for m in messages(bag)}
    expected = {
        "/map": "nav_msgs/msg/OccupancyGrid",
        "/world": "nav_msgs/msg/OccupancyGrid",
        "/activity": "nav_msgs/msg/OccupancyGrid",
        "/tf": "tf2_msgs/msg/TFMessage",
        "/targets": "visualization_msgs/msg/MarkerArray",
        "/features": "visualization_msgs/msg/MarkerArray",
        "/events": "std_msgs/msg/String",
        "/clock": "rosgraph_msgs/msg/Clock",
    }
    for r in doc["robots"]:
        expected[f"/robots/{r['name']}/pose"] = "geometry_msgs/msg/PoseStamped"
        expected[f"/robots/{r['name']}/path"] = "nav_msgs/msg/Path"
    assert types == expected
    assert (bag / "metadata.yaml").exists()
    # the clock ticks every control period, from 0 to the end, in order
    clock = [m.ros_msg.clock.sec + m.ros_msg.clock.nanosec * 1e-9 for m in messages(bag) if m.channel.topic == "/clock"]
    assert clock[0] == 0.0 and clock == sorted(clock) and clock[-1] == pytest.approx(doc["totals"]["end_time_s"], abs=0.11)


def test_poses_transforms_and_events_are_those_of_results_json(run_and_bag):
    doc, bag = run_and_bag
    msgs = messages(bag)
    count = Counter(m.channel.topic for m in msgs)
    by = {}
    for m in msgs:
        by.setdefault(m.channel.topic, []).append(m)
    for r in doc["robots"]:
        traj = np.array(r["trajectory"])
        poses = by[f"/robots/{r['name']}/pose"]
        assert len(poses) == len(traj)
        got = np.array([(p.log_time_ns / 1e9, p.ros_msg.pose.position.x, p.ros_msg.pose.position.y) for p in poses])
        assert np.allclose(got, traj, atol=1e-9)
        # the header's stamp is the same simulated time
        last = poses[-1].ros_msg.header.stamp
        assert last.sec + last.nanosec / 1e9 == pytest.approx(traj[-1, 0], abs=1e-9)
        # the last path ends where the robot ended
        end = by[f"/robots/{r['name']}/path"][-1].ros_msg.poses[-1].pose.position
        assert (end.x, end.y) == pytest.approx(tuple(traj[-1, 1:]))
    times = {round(t, 9) for r in doc["robots"] for t, _, _ in r["trajectory"]}
    assert count["/tf"] == len(times)
    assert all({t.child_frame_id for t in m.ros_msg.transforms} <= {r["name"] for r in doc["robots"]} for m in by["/tf"])
    assert count["/events"] == len(doc["events"])
    assert [m.ros_msg.data.split(":")[0].split(" ")[0] for m in by["/events"]] == [e["kind"] for e in sorted(doc["events"], key=lambda e: e["time_s"])]
    # targets: red while waiting, green once rescued
    last = by["/targets"][-1].ros_msg.markers
    green = sum(mk.color.g > 0.5 for mk in last)
    assert len(last) == len(doc["targets"]) and green == doc["totals"]["rescued"]
    feats = by["/features"][0].ros_msg.markers
    assert len(feats[0].points) == len(doc["features"]["feature_neurons"])


def test_the_grids_are_the_map_the_changing_world_and_the_landscape(run_and_bag):
    doc, bag = run_and_bag
    sc = load_scenario(SCENARIO)
    by: dict = {}
    for m in messages(bag):
        by.setdefault(m.channel.topic, []).append(m)
    (grid,) = by["/map"]
    g = grid.ros_msg
    assert (g.info.width, g.info.height, g.info.resolution) == (sc.map.width, sc.map.height, pytest.approx(sc.map.resolution_m))
    data = np.array(g.data, dtype=np.int8).reshape(sc.map.height, sc.map.width)
    assert np.array_equal(data == 100, sc.map.blocked)
    # the discs move, so the world changes; it starts as the map and ends otherwise
    worlds = by["/world"]
    assert len(worlds) > 2 and worlds[0].log_time_ns == 0
    first = np.array(worlds[0].ros_msg.data, dtype=np.int8).reshape(data.shape)
    last = np.array(worlds[-1].ros_msg.data, dtype=np.int8).reshape(data.shape)
    assert (first == 100).sum() > (data == 100).sum() and not np.array_equal(first, last)
    # the landscape: -1 on obstacles, positive activity scaled into 1..100
    act = np.array(by["/activity"][0].ros_msg.data, dtype=np.int8).reshape(data.shape)
    assert np.array_equal(act == -1, first == 100)
    assert act.max() == 100 and act[act >= 0].min() >= 0
    # nearest a target the activity is highest
    tx, ty = sc.map.world_to_cell(*sc.targets_m[0])
    assert act[ty, tx] >= 95


def test_export_writes_the_same_bag_from_results_json(run_and_bag, tmp_path):
    doc, bag = run_and_bag
    results_file = bag.parent / "o" / "results.json"
    again = tmp_path / "again"
    r = subprocess.run([sys.executable, "-m", "flbbinn.cli", "export", str(results_file), "--mcap", str(again)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr

    def raw(b: Path) -> list:
        with open(b / f"{b.name}.mcap", "rb") as f:
            return [(c.topic, m.log_time, m.data) for _, c, m in make_reader(f).iter_messages()]

    assert raw(again) == raw(bag)
    # an existing folder is refused before anything is written
    r = subprocess.run([sys.executable, "-m", "flbbinn.cli", "export", str(results_file), "--mcap", str(again)], capture_output=True, text=True)
    assert r.returncode == 2 and "alreadyexists" in "".join(r.stderr.split())


def test_export_of_a_run_on_a_map_file_needs_its_scenario(tmp_path):
    sc = load_scenario(ROOT / "scenarios" / "paper" / "real-map.yaml")
    doc = {"schema": res.SCHEMA, "version": res.VERSION, "scenario": sc.to_dict(), "robots": [], "targets": [], "totals": {}, "events": []}
    f = tmp_path / "results.json"
    f.write_text(json.dumps(doc))
    r = subprocess.run([sys.executable, "-m", "flbbinn.cli", "export", str(f), "--mcap", str(tmp_path / "b")], capture_output=True, text=True)
    assert r.returncode == 2
    assert "--scenario" in r.stderr and not (tmp_path / "b").exists()


def test_a_bag_is_written_whole_or_not_at_all(tmp_path, monkeypatch):
    sc = load_scenario(ROOT / "scenarios" / "paper" / "static.yaml")
    doc, _ = run_with_features(sc)

    def broken(*a, **k):
        raise RuntimeError("disk full")

    monkeypatch.setattr(rosbag, "_write_topics", broken)
    with pytest.raises(RuntimeError):
        rosbag.write(tmp_path / "b", sc, doc)
    assert list(tmp_path.iterdir()) == []


def test_plan_writes_its_path_ends_and_feature_neurons(tmp_path):
    house = ROOT / "tests" / "data" / "maps" / "ros" / "aws-small-house" / "map.yaml"
    bag = tmp_path / "plan"
    r = subprocess.run(
        [sys.executable, "-m", "flbbinn.cli", "plan", str(house), "-8.4,-2.6", "7.9,-1.0", "--json", "--missions", "2", "--mcap", str(bag)],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    printed = json.loads(r.stdout)
    by = {m.channel.topic: m.ros_msg for m in messages(bag)}
    assert set(by) == {"/map", "/plan", "/start_goal", "/features"}
    # /map is the input map as map_server publishes it: cell for cell, unknown -1 kept
    from flbbinn import load_map

    m = load_map(house)
    grid = by["/map"]
    assert (grid.info.width, grid.info.height) == (m.width, m.height) and grid.info.resolution == pytest.approx(m.resolution_m)
    assert (grid.info.origin.position.x, grid.info.origin.position.y) == pytest.approx(m.origin_m)
    data = np.asarray(grid.data, dtype=np.int8).reshape(m.height, m.width)
    assert np.array_equal(data, m.occupancy) and (data == -1).any()
    # offered latched, as map_server offers it (the profile in the bag's metadata)
    import yaml

    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    topic = next(t["topic_metadata"] for t in meta["topics_with_message_count"] if t["topic_metadata"]["name"] == "/map")
    qos = topic["offered_qos_profiles"]
    qos = yaml.safe_load(qos) if isinstance(qos, str) else qos
    assert qos[0]["durability"] in (1, "transient_local") and qos[0]["reliability"] in (1, "reliable")
    got = [(p.pose.position.x, p.pose.position.y) for p in by["/plan"].poses]
    assert np.allclose(got, printed["path"])
    # each pose faces the next waypoint
    q = by["/plan"].poses[0].pose.orientation
    (x0, y0), (x1, y1) = got[0], got[1]
    assert 2 * np.arctan2(q.z, q.w) == pytest.approx(np.arctan2(y1 - y0, x1 - x0))
    start, goal = (mk.pose.position for mk in by["/start_goal"].markers)
    assert (start.x, start.y) == pytest.approx(got[0]) and (goal.x, goal.y) == pytest.approx(got[-1])
    assert len(by["/features"].markers[0].points) > 0
