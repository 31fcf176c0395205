"""Map readers and writers: every shared map loads; round trips; malformed files."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from conftest import MAPS, SCENARIOS
from flbbinn.errors import MapFormatError
from flbbinn.maps import FREE, OCCUPIED, UNKNOWN, OccupancyMap, load_map, read_movingai, read_ros, read_scen, write_movingai, write_ros

# (file, width, height, passable) from maps/SOURCES.md
MOVINGAI = [
    ("empty-32-32.map", 32, 32, 1024),
    ("random-32-32-20.map", 32, 32, 819),
    ("maze-32-32-2.map", 32, 32, 666),
    ("room-32-32-4.map", 32, 32, 682),
    ("random-64-64-10.map", 64, 64, 3687),
    ("warehouse-10-20-10-2-1.map", 161, 63, 5699),
    ("den312d.map", 65, 81, 2445),
    ("Berlin_1_256.map", 256, 256, 47540),
    ("AR0011SR.map", 512, 512, 120458),
    ("Boston_2_256.map", 256, 256, 48617),
    ("arena.map", 49, 49, 2054),
    ("maze512-32-9.map", 512, 512, 253792),
]

# (yaml, width, height, free %, occupied %) from maps/SOURCES.md, under each yaml's thresholds
ROS = [
    ("willow-garage/willow-2010-02-18-0.10.yaml", 566, 608, 31.7, 0.2),
    ("aws-small-house/map.yaml", 500, 500, 25.2, 1.4),
    ("aws-bookstore/map.yaml", 384, 384, 42.0, 3.4),
    ("nav2-depot/depot.yaml", 604, 307, 96.8, 3.2),
]


@pytest.mark.parametrize("name,w,h,passable", MOVINGAI)
def test_every_movingai_map_loads(maps_dir, name, w, h, passable):
    m = load_map(maps_dir / "movingai" / name)
    assert (m.width, m.height) == (w, h)
    assert m.free_count() == passable


def _pgm_pixels(path):
    """An independent P5 parser for the check (header, then width*height bytes)."""
    data = path.read_bytes()
    fields, pos = [], 0
    while len(fields) < 4:
        while data[pos : pos + 1].isspace():
            pos += 1
        if data[pos : pos + 1] == b"#":
            pos = data.index(b"\n", pos)
            continue
        end = pos
        while not data[end : end + 1].isspace():
            end += 1
        fields.append(data[pos:end])
        pos = end
    w, h = int(fields[1]), int(fields[2])
    return np.frombuffer(data[pos + 1 : pos + 1 + w * h], dtype=np.uint8).reshape(h, w)


@pytest.mark.parametrize("name,w,h,free_pct,occ_pct", ROS)
def test_every_ros_map_loads_with_its_thresholds(maps_dir, name, w, h, free_pct, occ_pct):
    # the real building lives beside the scenario that uses it
    y = (SCENARIOS / "maps" / name) if name.startswith("willow") else (maps_dir / "ros" / name)
    m = read_ros(y)
    assert (m.width, m.height) == (w, h)
    n = w * h
    assert abs(100 * (m.occupancy == FREE).sum() / n - free_pct) < 0.06
    assert abs(100 * (m.occupancy == OCCUPIED).sum() / n - occ_pct) < 0.06
    # unknown is never silently free: by default it blocks
    assert m.free_count() == (m.occupancy == FREE).sum()
    # the same counts from an independent parse of the image and map_server's rule
    import yaml

    meta = yaml.safe_load(y.read_text())
    pix = _pgm_pixels(y.parent / meta["image"]).astype(float)
    occ = (255 - pix) / 255
    assert (occ < meta["free_thresh"]).sum() == (m.occupancy == FREE).sum()
    assert (occ > meta["occupied_thresh"]).sum() == (m.occupancy == OCCUPIED).sum()
    # image row 0 is the top of the map: our row 0 is the bottom
    assert np.array_equal(m.occupancy[-1] == FREE, occ[0] < meta["free_thresh"])


def test_movingai_round_trip(maps_dir, tmp_path):
    m = read_movingai(maps_dir / "movingai" / "den312d.map")
    write_movingai(m, tmp_path / "d.map")
    assert np.array_equal(read_movingai(tmp_path / "d.map").blocked, m.blocked)


def test_willow_walls_block_only_when_unknown_blocks(maps_dir):
    y = SCENARIOS / "maps" / "willow-garage" / "willow-2010-02-18-0.10.yaml"
    strict, loose = read_ros(y), read_ros(y, unknown="free")
    assert loose.free_count() > 3 * strict.free_count()


def test_scen_files_read(maps_dir):
    q = read_scen(maps_dir / "movingai" / "arena.map.scen")
    assert len(q) == 160 and q[0].start == (1, 11) and q[0].optimal_length == 1
    q = read_scen(maps_dir / "movingai" / "den312d-random-1.scen")
    assert len(q) == 1000
    m = read_movingai(maps_dir / "movingai" / "den312d.map")
    for s in q[:50]:
        # .scen cells (x, y from the top) are free in our bottom-up grid
        assert not m.blocked[m.height - 1 - s.start[1], s.start[0]]


def test_ros_round_trip(tmp_path):
    rng = np.random.default_rng(3)
    occ = rng.choice(np.array([FREE, OCCUPIED, UNKNOWN], dtype=np.int8), size=(17, 23))
    m = OccupancyMap(occ, 0.05, (-1.5, 2.25))
    write_ros(m, tmp_path / "m.yaml")
    back = read_ros(tmp_path / "m.yaml")
    assert np.array_equal(back.occupancy, occ)
    assert back.resolution_m == 0.05 and back.origin_m == (-1.5, 2.25)


@settings(max_examples=25, deadline=None)
@given(arrays(np.int8, st.tuples(st.integers(1, 12), st.integers(1, 12)), elements=st.sampled_from([FREE, OCCUPIED, UNKNOWN])))
def test_ros_round_trip_property(tmp_path_factory, occ):
    d = tmp_path_factory.mktemp("rt")
    write_ros(OccupancyMap(occ, 0.1), d / "m.yaml")
    assert np.array_equal(read_ros(d / "m.yaml").occupancy, occ)


def test_ros_modes_negate_and_png(tmp_path):
    from PIL import Image

    pix = np.array([[0, 128, 255], [10, 200, 250]], dtype=np.uint8)
    Image.fromarray(pix).save(tmp_path / "m.png")
    base = "image: m.png\nresolution: 1.0\norigin: [0, 0, 0]\noccupied_thresh: 0.65\nfree_thresh: 0.196\n"
    (tmp_path / "a.yaml").write_text(base + "negate: 0\n")
    (tmp_path / "b.yaml").write_text(base + "negate: 1\n")
    (tmp_path / "c.yaml").write_text(base + "negate: 0\nmode: raw\n")
    a, b, c = (read_ros(tmp_path / f"{k}.yaml").occupancy[::-1] for k in "abc")
    assert a.tolist() == [[OCCUPIED, UNKNOWN, FREE], [OCCUPIED, UNKNOWN, FREE]]
    assert b.tolist() == [[FREE, UNKNOWN, OCCUPIED], [FREE, OCCUPIED, OCCUPIED]]
    # raw: the pixel is the occupancy value 0..100; 128 and above are not valid costs
    assert c.tolist() == [[FREE, UNKNOWN, UNKNOWN], [FREE, UNKNOWN, UNKNOWN]]


def test_malformed_files_name_file_and_line(tmp_path):
    p = tmp_path / "bad.map"
    p.write_text("type octile\nheight 2\nwidth 3\nmap\n...\n.X.\n")
    with pytest.raises(MapFormatError, match=r"bad.map:6: unknown terrain 'X'"):
        read_movingai(p)
    p.write_text("type octile\nheight 3\nwidth 3\nmap\n...\n...\n")
    with pytest.raises(MapFormatError, match="height 3 but 2 rows"):
        read_movingai(p)
    y = tmp_path / "m.yaml"
    y.write_text("image: m.pgm\nresolution: [1\n")
    with pytest.raises(MapFormatError, match="m.yaml"):
        read_ros(y)
    y.write_text("image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n")
    (tmp_path / "m.pgm").write_bytes(b"P5\n4 4\n255\n\x00\x01")
    with pytest.raises(MapFormatError, match="m.pgm: malformed"):
        read_ros(y)
    y.write_text("image: m.pgm\nresolution: -1\norigin: [0, 0, 0]\n")
    with pytest.raises(MapFormatError, match=r"m.yaml:2: resolution"):
        read_ros(y)
    with pytest.raises(MapFormatError, match="unknown map format '.txt'"):
        load_map(tmp_path / "x.txt")


def test_a_map_goes_to_a_nav2_occupancy_grid_and_back():
    from types import SimpleNamespace as NS

    from flbbinn.errors import MapFormatError

    m = load_map(MAPS / "ros" / "aws-small-house" / "map.yaml")
    msg = m.to_occupancy_grid(frame_id="map")
    assert (msg.info.width, msg.info.height, msg.info.resolution) == (m.width, m.height, m.resolution_m)
    assert (msg.info.origin.position.x, msg.info.origin.position.y) == m.origin_m and msg.info.origin.orientation.w == 1.0
    assert len(msg.data) == m.width * m.height and set(msg.data) <= {-1, 0, 100}
    back = OccupancyMap.from_occupancy_grid(msg)
    assert np.array_equal(back.occupancy, m.occupancy) and back.origin_m == m.origin_m and back.meta["frame_id"] == "map"
    # a message object's own fields are filled, as rclpy's OccupancyGrid() would be
    empty = NS(header=NS(frame_id=""), info=NS(origin=NS(position=NS(x=9.0, y=9.0, z=0.0), orientation=NS(x=0.0, y=0.0, z=0.5, w=0.5))), data=[])
    assert m.to_occupancy_grid(empty, frame_id="odom") is empty and empty.info.origin.orientation.z == 0.0
    # values between the thresholds are unknown (map_server's trinary reading), -1 too
    q = NS(x=0.0, y=0.0, z=0.0, w=1.0)
    small = NS(
        header=NS(frame_id="map"), info=NS(width=4, height=1, resolution=0.5, origin=NS(position=NS(x=1.0, y=2.0), orientation=q)), data=[0, 50, 100, -1]
    )
    g = OccupancyMap.from_occupancy_grid(small, unknown="free")
    assert g.occupancy.tolist() == [[0, -1, 100, -1]] and g.blocked.tolist() == [[False, False, True, False]]
    # a rotated origin, or data that does not fill the grid, is refused
    small.info.origin.orientation = NS(x=0.0, y=0.0, z=0.3827, w=0.9239)
    with pytest.raises(MapFormatError, match="rotated"):
        OccupancyMap.from_occupancy_grid(small)
    small.info.origin.orientation, small.data = q, [0, 0]
    with pytest.raises(MapFormatError, match="data has 2 cells, info says 4 x 1"):
        OccupancyMap.from_occupancy_grid(small)
