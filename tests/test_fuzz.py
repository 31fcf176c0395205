"""Bad input gets a typed error: random and mangled files through every parser either
load or raise one of flbbinn's errors, never another exception."""

from __future__ import annotations

import json

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from conftest import SCENARIOS
from flbbinn import featuremap
from flbbinn.errors import FlbbinnError
from flbbinn.maps import OccupancyMap, read_movingai, read_ros, read_scen
from flbbinn.scenario import load_scenario

SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
STATIC = (SCENARIOS / "paper" / "static.yaml").read_text()
MAP = "type octile\nheight 4\nwidth 5\nmap\n.....\n.@@..\n.....\n..T..\n"


def _typed(load):
    try:
        load()
    except FlbbinnError:
        pass


@SETTINGS
@given(st.data())
def test_mangled_scenarios_load_or_raise_a_typed_error(tmp_path, data):
    lines = STATIC.splitlines()
    k = data.draw(st.integers(0, len(lines) - 1))
    junk = data.draw(
        st.sampled_from(
            [
                "",
                "  - [1e309, 3]",
                "robots: 7",
                "map: {size: [0, 3]}",
                "time: {max_time_s: -1}",
                "[[[",
                "seed: -1",
                "- {start: [nan, 1]}",
                "features: {th1: .inf}",
                "\t:",
                "name: ../../x",
            ]
        )
    )
    lines[k] = junk if data.draw(st.booleans()) else lines[k] + junk
    p = tmp_path / "s.yaml"
    p.write_text("\n".join(lines))
    _typed(lambda: load_scenario(p))


@SETTINGS
@given(st.text(alphabet="type octilehgwdma\n .@TGSW0123456789-", max_size=200))
def test_random_movingai_maps_load_or_raise_a_typed_error(tmp_path, text):
    p = tmp_path / "m.map"
    p.write_text(text)
    _typed(lambda: read_movingai(p))


@SETTINGS
@given(st.lists(st.sampled_from(MAP.splitlines()), max_size=10), st.integers(-3, 3))
def test_shuffled_movingai_files_and_scens_load_or_raise_a_typed_error(tmp_path, lines, shift):
    p = tmp_path / "m.map"
    p.write_text("\n".join(lines))
    _typed(lambda: read_movingai(p))
    s = tmp_path / "m.scen"
    s.write_text("version 1\n" + "\n".join(f"0\tm.map\t5\t4\t{shift}\t0\t3\t{shift + 2}\t2.5" for _ in lines))
    _typed(lambda: read_scen(s))


@SETTINGS
@given(
    st.dictionaries(
        st.sampled_from(["image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh", "mode"]),
        st.one_of(st.integers(-5, 300), st.floats(allow_nan=True), st.text(max_size=8), st.lists(st.floats(allow_nan=True), max_size=4)),
    )
)
def test_random_ros_yamls_load_or_raise_a_typed_error(tmp_path, d):
    (tmp_path / "m.pgm").write_bytes(b"P5\n4 3\n255\n" + bytes(range(0, 240, 20)))
    p = tmp_path / "m.yaml"
    p.write_text(json.dumps(d))
    _typed(lambda: read_ros(p))


@SETTINGS
@given(
    st.sampled_from(["feature_neurons", "map", "robot_radius_m", "landscape_parameters", "feature_parameters"]),
    st.one_of(
        st.none(),
        st.integers(-10, 10),
        st.floats(allow_nan=True),
        st.text(max_size=5),
        st.lists(st.integers(-3, 40), max_size=3),
        st.just([{"cell": [1e9, 2]}]),
        st.just({"th1": "x"}),
    ),
)
def test_hand_edited_feature_maps_load_or_raise_a_typed_error(tmp_path, key, value):
    grid = OccupancyMap.from_blocked(np.zeros((12, 12), dtype=bool), 1.0)
    fmap = featuremap.empty(grid, 0.3)
    fmap.offer((3, 3), 0.0, 2.0)
    p = featuremap.save(tmp_path / "fm.json", fmap, grid, 0.3, {"sigma": -0.5})
    doc = json.loads(p.read_text())
    doc[key] = value
    p.write_text(json.dumps(doc))
    _typed(lambda: featuremap.load(p, grid))


def test_classes_of_bad_input_that_used_to_get_through(tmp_path):
    import pytest

    from flbbinn.errors import MapFormatError, MapTooLargeError, ScenarioError

    # a key given twice (the first robots list was dropped)
    p = tmp_path / "s.yaml"
    p.write_text(STATIC + "\nseed: 3\n")
    with pytest.raises(ScenarioError, match="key 'seed' given twice"):
        load_scenario(p)
    # yaml nested too deeply for the parser
    p.write_text("a: " + "[" * 2000 + "]" * 2000 + "\n")
    with pytest.raises(ScenarioError, match="nested too deeply|malformed yaml"):
        load_scenario(p)
    # a MovingAI header whose height is smaller than its rows (the map was cut)
    m = tmp_path / "m.map"
    m.write_text("type octile\nheight 2\nwidth 3\nmap\n...\n...\n...\n")
    with pytest.raises(MapFormatError, match="height 2 but 3 rows"):
        read_movingai(m)
    # negate must be 0 or 1; a NaN origin; a device is not a map file
    (tmp_path / "m.pgm").write_bytes(b"P5\n4 3\n255\n" + bytes(12))
    y = tmp_path / "m.yaml"
    for bad, needle in (("negate: 0.5", "negate"), ("origin: [.nan, 0, 0]", "origin")):
        y.write_text(f"image: m.pgm\nresolution: 0.1\n{'origin: [0, 0, 0]' if 'origin' not in bad else bad}\n{bad if 'origin' not in bad else ''}\n")
        with pytest.raises(MapFormatError, match=needle):
            read_ros(y)
    with pytest.raises(MapFormatError, match="not a regular file"):
        read_movingai(__import__("pathlib").Path("/dev/zero"))
    # a negative seed (numpy's generators take none) is refused with its place
    for text in ("map: {generator: {size: [20, 20], seed: -1}}", "seed: -5\nmap: {size: [20, 20]}"):
        p.write_text(f"{text}\nrobots: [{{start: [1, 1]}}]\n")
        with pytest.raises(ScenarioError, match=r"seed: Input should be greater than or equal to 0"):
            load_scenario(p)
    # a PGM header that claims a huge image is refused before a pixel is read
    (tmp_path / "big.pgm").write_bytes(b"P5\n40000 40000\n255\n" + bytes(10))
    y.write_text("image: big.pgm\nresolution: 0.1\norigin: [0, 0, 0]\n")
    with pytest.raises((MapTooLargeError, MapFormatError)):
        read_ros(y)


@SETTINGS
@given(st.text(max_size=30))
def test_command_line_points_parse_or_raise_a_bad_parameter(text):
    import math

    import typer

    from flbbinn.cli.common import _point

    try:
        x, y = _point(text, "START")
    except typer.BadParameter as e:
        assert "START" in str(e)
    else:
        assert math.isfinite(x) and math.isfinite(y)


def test_a_map_made_here_is_checked_against_memory_before_it_is_allocated(tmp_path, monkeypatch):
    import resource
    import time

    import pytest

    from flbbinn import scenario
    from flbbinn.errors import MapTooLargeError

    # a machine with 4 GiB free, whatever this one has
    monkeypatch.setattr(scenario, "available_memory_bytes", lambda: 4 << 30)
    p = tmp_path / "s.yaml"
    for block in ("{generator: {size: [20000, 20000], count: 5}}", "{size: [20000, 20000]}"):
        p.write_text(f"map: {block}\nrobots: [{{start: [1, 1]}}]\ntargets: [[5, 5]]\n")
        before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        t = time.perf_counter()
        with pytest.raises(MapTooLargeError, match=r"map\.(generator\.)?size: .* needs about .* GiB"):
            load_scenario(p)
        # refused at once, without allocating the map (a GiB of cells at least)
        assert time.perf_counter() - t < 5
        assert resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before < 200_000  # KiB
