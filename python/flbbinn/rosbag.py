"""Runs as ROS 2 bags in MCAP storage, the files Foxglove and RViz users open: written by
rosbags (extra ``ros``: pure Python, no ROS install) with ROS 2 Humble's message types,
every message stamped in simulated time (seconds from the start of the run; the bag's
clock starts at 0).

Topics (frame ``map``, the scenario's world frame in metres):

* ``/map`` (``nav_msgs/msg/OccupancyGrid``): the input map as map_server publishes it
  (free 0, occupied 100, unknown -1; its origin and resolution), once at 0 s, offered
  reliable and transient_local (latched, as map_server's), its QoS profile in the bag's
  metadata so that ``ros2 bag play`` offers it so to Nav2 and RViz.
* ``/clock`` (``rosgraph_msgs/msg/Clock``): the simulated time, every control period (the
  robots' trajectory times), for ``use_sim_time`` nodes.
* ``/world`` (``nav_msgs/msg/OccupancyGrid``): static and changing obstacles as they are,
  at 0 s and whenever they change (moving discs, sudden obstacles, doors), looked at every
  ``SAMPLE_S`` and at every world event; only for a scenario with changing obstacles.
* ``/activity`` (``nav_msgs/msg/OccupancyGrid``): the activity landscape the robots climb,
  the steady state of (7) with the targets still waiting as inputs, in the world as it is
  (the landscape of the animation, `sim.ActivityLandscape`): log10 of positive activity
  scaled to 1..100 over the run's range, 0 where activity is not positive (no target's
  activity reaches there), -1 on obstacles; at 0 s and whenever it changes (a rescue, a change of the world).
* ``/robots/NAME/pose`` (``geometry_msgs/msg/PoseStamped``): every point of the robot's
  trajectory (one a control period), facing the way it last moved.
* ``/robots/NAME/path`` (``nav_msgs/msg/Path``): the way it has driven so far (a pose
  every ``PATH_STEP_M`` of driving, and where it is), every ``PATH_EVERY_S`` and at its
  last point.
* ``/tf`` (``tf2_msgs/msg/TFMessage``): ``map`` to each robot's frame (its name), at every
  trajectory time.
* ``/targets`` (``visualization_msgs/msg/MarkerArray``): a sphere a target, red while it
  waits and green once rescued, at 0 s and at each rescue.
* ``/features`` (``visualization_msgs/msg/MarkerArray``): the feature neurons (a sphere
  list) and the feature matrix's edges (a line list), at the end of a run that learned.
* ``/events`` (``std_msgs/msg/String``): every event of results.json, its words prefixed
  by its kind, robot and target, at its time.

`write` takes a run's results document and its scenario; `flbbinn run --mcap FILE`
writes one with the run, `flbbinn export results.json --mcap FILE` from an earlier run.
"""

from __future__ import annotations

import math
import os
import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ._io import cannot_write
from .api import poses_facing_next
from .errors import FlbbinnError
from .maps import OccupancyMap
from .scenario import Scenario
from .sim import ActivityLandscape, world_at

#: how often the changing world and the landscape are looked at (s)
SAMPLE_S = 0.5
#: how often each robot's driven path is published (s), and the least driving between
#: two of its poses (m), so that a long run's paths stay small
PATH_EVERY_S = 5.0
PATH_STEP_M = 0.25
FRAME = "map"


class RosbagUnavailable(FlbbinnError):
    """rosbags, which writes the bags, is not installed (``pip install 'flbbinn[ros]'``)."""


def _ns(t: float) -> int:
    return int(round(t * 1e9))


class _Messages:
    """Builds ROS 2 Humble messages with rosbags' type store."""

    def __init__(self) -> None:
        try:
            from rosbags.typesys import Stores, get_typestore
        except ImportError as e:
            raise RosbagUnavailable("writing a ROS 2 bag needs rosbags: pip install 'flbbinn[ros]'") from e
        self.store = get_typestore(Stores.ROS2_HUMBLE)
        self.T = self.store.types

    def stamp(self, t: float):
        ns = _ns(t)
        return self.T["builtin_interfaces/msg/Time"](sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)

    def header(self, t: float, frame: str = FRAME):
        return self.T["std_msgs/msg/Header"](stamp=self.stamp(t), frame_id=frame)

    def point(self, x: float, y: float, z: float = 0.0):
        return self.T["geometry_msgs/msg/Point"](x=float(x), y=float(y), z=float(z))

    def yaw(self, theta: float):
        return self.T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=math.sin(theta / 2), w=math.cos(theta / 2))

    def pose(self, x: float, y: float, theta: float = 0.0):
        return self.T["geometry_msgs/msg/Pose"](position=self.point(x, y), orientation=self.yaw(theta))

    def pose_stamped(self, t: float, x: float, y: float, theta: float):
        return self.T["geometry_msgs/msg/PoseStamped"](header=self.header(t), pose=self.pose(x, y, theta))

    def grid(self, t: float, m: OccupancyMap, data: np.ndarray):
        info = self.T["nav_msgs/msg/MapMetaData"](
            map_load_time=self.stamp(t),
            resolution=float(m.resolution_m),
            width=m.width,
            height=m.height,
            origin=self.pose(*m.origin_m),
        )
        return self.T["nav_msgs/msg/OccupancyGrid"](header=self.header(t), info=info, data=np.ascontiguousarray(data, dtype=np.int8).ravel())

    def color(self, r: float, g: float, b: float, a: float = 1.0):
        return self.T["std_msgs/msg/ColorRGBA"](r=r, g=g, b=b, a=a)

    def marker(self, t: float, ns: str, ident: int, kind: int, scale: float, color, pose=None, points=()):
        T = self.T
        return T["visualization_msgs/msg/Marker"](
            header=self.header(t),
            ns=ns,
            id=ident,
            type=kind,
            action=0,
            pose=pose if pose is not None else self.pose(0.0, 0.0),
            scale=T["geometry_msgs/msg/Vector3"](x=scale, y=scale, z=scale),
            color=color,
            lifetime=T["builtin_interfaces/msg/Duration"](sec=0, nanosec=0),
            frame_locked=False,
            points=list(points),
            colors=[],
            texture_resource="",
            texture=T["sensor_msgs/msg/CompressedImage"](header=self.header(t), format="", data=np.zeros(0, dtype=np.uint8)),
            uv_coordinates=[],
            text="",
            mesh_resource="",
            mesh_file=T["visualization_msgs/msg/MeshFile"](filename="", data=np.zeros(0, dtype=np.uint8)),
            mesh_use_embedded_materials=False,
        )

    def marker_array(self, markers: list):
        return self.T["visualization_msgs/msg/MarkerArray"](markers=markers)


def _headings(traj: np.ndarray) -> np.ndarray:
    """The heading at each trajectory point: the way the robot last moved (0 before it
    first moves)."""
    theta = np.zeros(len(traj))
    last = 0.0
    for k in range(1, len(traj)):
        dx, dy = traj[k, 1] - traj[k - 1, 1], traj[k, 2] - traj[k - 1, 2]
        if dx * dx + dy * dy > 1e-12:
            last = math.atan2(dy, dx)
        theta[k] = last
    if len(traj) > 1:
        theta[0] = theta[1] if np.hypot(traj[1, 1] - traj[0, 1], traj[1, 2] - traj[0, 2]) > 1e-6 else 0.0
    return theta


def _sample_times(results: dict) -> list[float]:
    """When the world and the landscape are looked at: every SAMPLE_S, and at every
    world change and rescue (just after it)."""
    end = float(results["totals"]["end_time_s"])
    ts = set(np.round(np.arange(0.0, end + 1e-9, SAMPLE_S), 9).tolist())
    ts |= {round(float(e["time_s"]), 9) for e in results["events"] if e["kind"] in ("world", "rescued")}
    return sorted(t for t in ts if t <= end + 1e-9)


def _activity_cells(lg: np.ndarray | None, blocked: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """The landscape as occupancy values: 1..100 over log10 activity from `lo` to `hi`,
    0 where it is not positive, -1 on obstacles."""
    out = np.zeros(blocked.shape, dtype=np.int8)
    if lg is not None:
        pos = np.isfinite(lg)
        span = max(hi - lo, 1e-12)
        out[pos] = np.clip(1 + np.round(99 * (lg[pos] - lo) / span), 1, 100).astype(np.int8)
    out[blocked] = -1
    return out


class _Sink:
    """Messages gathered by topic, then written in time order (rosbags writes them as
    given)."""

    def __init__(self, writer: Any, messages: _Messages):
        self.w, self.M = writer, messages
        self.conns: dict[str, Any] = {}
        self.msgs: list[tuple[int, int, str, Any]] = []

    def put(self, topic: str, msgtype: str, t: float, msg) -> None:
        if topic not in self.conns:
            qos = _latched() if topic in LATCHED else ()
            self.conns[topic] = self.w.add_connection(topic, msgtype, typestore=self.M.store, offered_qos_profiles=qos)
        self.msgs.append((_ns(t), len(self.msgs), topic, msg))

    def flush(self) -> None:
        for ns, _, topic, msg in sorted(self.msgs, key=lambda x: (x[0], x[1])):
            conn = self.conns[topic]
            self.w.write(conn, ns, self.M.store.serialize_cdr(msg, conn.msgtype))


#: topics offered latched (reliable, transient_local, keep last 1), as map_server offers /map
LATCHED = frozenset({"/map"})


def _latched() -> tuple:
    """The QoS profile map_server offers /map with."""
    from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime

    never = QosTime(sec=0, nsec=0)
    return (Qos(QosHistory.KEEP_LAST, 1, QosReliability.RELIABLE, QosDurability.TRANSIENT_LOCAL, never, never, QosLiveliness.AUTOMATIC, never, False),)


def _write_bag(path: str | os.PathLike, fill: Callable[[_Sink], None]) -> Path:
    """A new rosbag2 folder in MCAP storage at `path` (metadata.yaml and the .mcap file,
    as ``ros2 bag`` makes them) with what `fill` puts in: written in a scratch folder
    beside it and moved in whole; an existing `path` is refused."""
    try:
        from rosbags.rosbag2 import StoragePlugin, Writer
    except ImportError as e:
        raise RosbagUnavailable("writing a ROS 2 bag needs rosbags: pip install 'flbbinn[ros]'") from e
    M = _Messages()
    path = Path(path)
    if path.exists():
        raise FlbbinnError(f"{path}: already exists (a bag is written as a new folder)")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        scratch = Path(tempfile.mkdtemp(prefix=f".{path.name}.", dir=path.parent))
    except OSError as e:
        raise cannot_write(path, e) from e
    try:
        bag = scratch / path.name
        with Writer(bag, version=8, storage_plugin=StoragePlugin.MCAP) as w:
            sink = _Sink(w, M)
            fill(sink)
            sink.flush()
        os.replace(bag, path)
    except OSError as e:
        raise cannot_write(path, e) from e
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    return path


def write(path: str | os.PathLike, scenario: Scenario, results: dict, *, progress: Callable[[int, int], object] | None = None) -> Path:
    """Writes the run `results` of `scenario` as a rosbag2 in MCAP storage at `path` (a
    new folder; see the module for its topics)."""
    return _write_bag(path, lambda sink: _write_topics(sink, scenario, results, progress))


def write_plan(
    path: str | os.PathLike, grid: OccupancyMap, path_m: np.ndarray, start_m: tuple[float, float], goal_m: tuple[float, float], neurons_m: list, matrix
) -> Path:
    """Writes a plan (`flbbinn plan --mcap`) as a rosbag2 in MCAP storage at `path`, all at
    0 s: ``/map``, ``/plan`` (``nav_msgs/msg/Path``, each pose facing the next waypoint),
    ``/start_goal`` (two markers: start blue, goal red) and ``/features`` (the feature
    neurons it planned over, at `neurons_m`, with `matrix`'s edges)."""

    def fill(sink: _Sink) -> None:
        M, T = sink.M, sink.M.T
        sink.put("/map", "nav_msgs/msg/OccupancyGrid", 0.0, M.grid(0.0, grid, grid.occupancy))
        poses = [M.pose_stamped(0.0, x, y, a) for x, y, a in poses_facing_next(path_m)]
        sink.put("/plan", "nav_msgs/msg/Path", 0.0, T["nav_msgs/msg/Path"](header=M.header(0.0), poses=poses))
        size = 0.6 if grid.resolution_m > 0.5 else 0.3
        ends = [
            M.marker(0.0, "start_goal", k, _Marker.SPHERE, size, color, pose=M.pose(*p))
            for k, (p, color) in enumerate(((start_m, M.color(0.1, 0.3, 0.9)), (goal_m, M.color(0.85, 0.1, 0.1))))
        ]
        sink.put("/start_goal", "visualization_msgs/msg/MarkerArray", 0.0, M.marker_array(ends))
        sink.put("/features", "visualization_msgs/msg/MarkerArray", 0.0, M.marker_array(_feature_markers(M, 0.0, neurons_m, matrix)))

    return _write_bag(path, fill)


class _Marker:
    """visualization_msgs/Marker's types."""

    SPHERE, LINE_LIST, SPHERE_LIST = 2, 5, 7


def _feature_markers(M: _Messages, t: float, neurons_m: list, matrix) -> list:
    """The feature neurons (a sphere list) and the feature matrix's edges (a line list)."""
    neurons = M.marker(t, "feature_neurons", 0, _Marker.SPHERE_LIST, 0.5, M.color(0.1, 0.4, 0.9), points=[M.point(x, y) for x, y in neurons_m])
    n = len(neurons_m)
    pairs = [(a, b) for a in range(n) for b in range(a + 1, n) if matrix[a][b] > 0 or matrix[b][a] > 0]
    pts = [M.point(*neurons_m[k]) for a, b in pairs for k in (a, b)]
    edges = M.marker(t, "feature_matrix", 1, _Marker.LINE_LIST, 0.05, M.color(0.0, 0.6, 0.7), points=pts)
    return [neurons, edges]


def _write_topics(sink: _Sink, scenario: Scenario, results: dict, progress) -> None:
    M, T, put = sink.M, sink.M.T, sink.put
    m = scenario.map
    # the map as map_server would publish its file: unknown stays -1
    put("/map", "nav_msgs/msg/OccupancyGrid", 0.0, M.grid(0.0, m, m.occupancy))

    # the changing world and the landscape, where they change
    times = _sample_times(results)
    landscape = ActivityLandscape(scenario, results)
    frames: list[tuple[float, np.ndarray, np.ndarray | None]] = []
    last_world: bytes | None = None
    last_land: object = None
    for k, t in enumerate(times):
        world = world_at(scenario, t, results["events"]) if scenario.dynamics is not None else m.blocked
        lg = landscape.at(t)
        if scenario.dynamics is not None and world.tobytes() != last_world:
            put("/world", "nav_msgs/msg/OccupancyGrid", t, M.grid(t, m, np.where(world, 100, 0)))
            last_world = world.tobytes()
        if lg is not last_land:
            frames.append((t, world, lg))
            last_land = lg
        if progress:
            progress(k + 1, len(times))
    finite = [lg[np.isfinite(lg)] for _, _, lg in frames if lg is not None and np.isfinite(lg).any()]
    lo = min((float(v.min()) for v in finite), default=0.0)
    hi = max((float(v.max()) for v in finite), default=1.0)
    for t, world, lg in frames:
        put("/activity", "nav_msgs/msg/OccupancyGrid", t, M.grid(t, m, _activity_cells(lg, world, lo, hi)))

    # robots: poses, driven paths, transforms
    tf: dict[int, list] = {}
    for r in results["robots"]:
        name = r["name"]
        traj = np.asarray(r["trajectory"], dtype=float)
        theta = _headings(traj)
        path_poses: list = []
        last_kept: tuple[float, float] | None = None
        next_path = 0.0
        for k, (t, x, y) in enumerate(traj):
            ps = M.pose_stamped(t, x, y, theta[k])
            put(f"/robots/{name}/pose", "geometry_msgs/msg/PoseStamped", t, ps)
            if last_kept is None or math.dist(last_kept, (x, y)) >= PATH_STEP_M:
                path_poses.append(ps)
                last_kept = (x, y)
            if t + 1e-9 >= next_path or k == len(traj) - 1:
                # a copy: the list goes on growing, and messages are serialised at the end
                poses = [*path_poses] if path_poses[-1] is ps else [*path_poses, ps]
                put(f"/robots/{name}/path", "nav_msgs/msg/Path", t, T["nav_msgs/msg/Path"](header=M.header(t), poses=poses))
                next_path = t + PATH_EVERY_S
            tr = T["geometry_msgs/msg/Transform"](
                translation=T["geometry_msgs/msg/Vector3"](x=float(x), y=float(y), z=0.0),
                rotation=M.yaw(theta[k]),
            )
            tf.setdefault(_ns(t), []).append(T["geometry_msgs/msg/TransformStamped"](header=M.header(t), child_frame_id=name, transform=tr))
    for ns in sorted(tf):
        put("/tf", "tf2_msgs/msg/TFMessage", ns / 1e9, T["tf2_msgs/msg/TFMessage"](transforms=tf[ns]))
        put("/clock", "rosgraph_msgs/msg/Clock", ns / 1e9, T["rosgraph_msgs/msg/Clock"](clock=M.stamp(ns / 1e9)))

    # targets: waiting red, rescued green
    rescues = sorted({0.0} | {float(g["time_s"]) for g in results["targets"] if g["time_s"] is not None})
    for t in rescues:
        markers = [
            M.marker(
                t,
                "targets",
                g["index"],
                _Marker.SPHERE,
                0.6 * m.resolution_m if m.resolution_m > 0.5 else 0.6,
                M.color(0.1, 0.7, 0.2) if g["time_s"] is not None and g["time_s"] <= t + 1e-9 else M.color(0.85, 0.1, 0.1),
                pose=M.pose(*g["position_m"]),
            )
            for g in results["targets"]
        ]
        put("/targets", "visualization_msgs/msg/MarkerArray", t, M.marker_array(markers))

    # the feature neurons and matrix a run learned
    feats = results.get("features")
    if feats:
        end = float(results["totals"]["end_time_s"])
        pos = [n["position_m"] for n in feats["feature_neurons"]]
        put("/features", "visualization_msgs/msg/MarkerArray", end, M.marker_array(_feature_markers(M, end, pos, feats["feature_matrix_m"])))

    # events, in words
    for e in results["events"]:
        who = "".join(f" {k} {e[k]}" for k in ("robot", "target") if e.get(k) is not None)
        put("/events", "std_msgs/msg/String", e["time_s"], T["std_msgs/msg/String"](data=f"{e['kind']}{who}: {e['detail']}"))
