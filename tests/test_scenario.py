"""Scenario validation: every problem named with its place."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import SCENARIOS
from flbbinn import scenario as scenario_module
from flbbinn.errors import MapTooLargeError, ScenarioError
from flbbinn.scenario import load_scenario

BASE = """schema: flbbinn/scenario
version: 1
coordinates: cell1
map: {size: [70, 70]}
obstacles:
  - rect: [[10, 10], [20, 20]]
robots:
  - start: [1, 1]
  - start: [5, 5]
targets:
  - [60, 60]
"""


def write(tmp_path, text, name="s.yaml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_static_scenario_is_valid():
    sc = load_scenario(SCENARIOS / "paper" / "static.yaml")
    assert (sc.map.width, sc.map.height) == (70, 70)
    assert len(sc.robots_m) == 2 and len(sc.targets_m) == 10
    # paper cell (1, 35) is our cell (0, 34), centre (0.5, 34.5) m
    assert sc.robots_m[0] == (0.5, 34.5)


def test_position_outside_the_map_is_named(tmp_path):
    p = write(tmp_path, BASE.replace("start: [5, 5]", "start: [81, 4]"))
    with pytest.raises(ScenarioError) as e:
        load_scenario(p)
    assert "robots[1].start: (81, 4) is outside the 70x70 map" in str(e.value)
    assert f"{p}:9:" in str(e.value)


def test_every_problem_is_reported_at_once(tmp_path):
    text = BASE.replace("start: [5, 5]", "start: [15, 15]").replace("- [60, 60]", "- [60, 60]\n  - [12, 12]\n  - [0, 90]")
    with pytest.raises(ScenarioError) as e:
        load_scenario(write(tmp_path, text))
    probs = e.value.problems
    assert any("robots[1].start: (15, 15) is inside an obstacle" in m for m in probs)
    assert any("targets[1]: (12, 12) is inside an obstacle" in m for m in probs)
    assert any("targets[2]: (0, 90) is outside the 70x70 map" in m for m in probs)


@pytest.mark.parametrize(
    "params,needle",
    [
        ("{A: .nan}", "parameters.A"),
        ("{A: -5}", "parameters.A"),
        ("{beta: 3}", "parameters.beta"),
        ("{sigma: 0.5}", "parameters.sigma"),
        ("{E: 1e30}", "parameters.E"),
        ("{gamma: 1}", "parameters.gamma"),
    ],
)
def test_bad_parameters(tmp_path, params, needle):
    with pytest.raises(ScenarioError, match=needle):
        load_scenario(write(tmp_path, BASE + f"parameters: {params}\n"))


def test_steady_tolerance_is_checked_and_reaches_the_core(tmp_path):
    sc = load_scenario(write(tmp_path, BASE + "time: {steady: true, steady_tolerance: 1.0e-6}\n"))
    assert sc.spec.time.to_core().compute == ("steady", 1e-6)
    assert load_scenario(write(tmp_path, BASE + "time: {steady: true}\n")).spec.time.to_core().compute == ("steady", 1e-12)
    with pytest.raises(ScenarioError, match="time.steady_tolerance"):
        load_scenario(write(tmp_path, BASE + "time: {steady: true, steady_tolerance: 0.5}\n"))
    with pytest.raises(ScenarioError, match="steady_tolerance applies only with steady"):
        load_scenario(write(tmp_path, BASE + "time: {steady_tolerance: 1.0e-6}\n"))


def test_fields_solved_where_read_are_a_switch_of_the_steady_model(tmp_path):
    # our addition: on by default for steady fields under our rules (the same runs),
    # off under the paper's (its fields cover the map) and where switched off
    plain = load_scenario(write(tmp_path, BASE + "time: {steady: true}\n")).spec
    assert plain.time.to_core().steady_where_read and "solved where read" in plain.describe_time()
    assert not plain.time.to_core(ours=False).steady_where_read and "where read" not in plain.time.describe(ours=False)
    off = load_scenario(write(tmp_path, BASE + "time: {steady: true, steady_where_read: false}\n")).spec
    assert not off.time.to_core().steady_where_read and "where read" not in off.describe_time()
    paper = load_scenario(write(tmp_path, BASE + "features: {rules: paper}\ntime: {steady: true}\n")).spec
    assert "where read" not in paper.describe_time() and "where_read: false" in repr(paper.sim_config())
    sc = load_scenario(write(tmp_path, BASE + "time: {steady: true, steady_where_read: true}\n"))
    assert sc.spec.time.to_core().steady_where_read and "solved where read" in sc.spec.time.describe()
    with pytest.raises(ScenarioError, match="steady_where_read applies only with steady"):
        load_scenario(write(tmp_path, BASE + "time: {steady_where_read: true}\n"))


def test_malformed_yaml_names_the_line(tmp_path):
    with pytest.raises(ScenarioError, match=r"s.yaml:6:\d+: malformed yaml"):
        load_scenario(write(tmp_path, BASE.replace("obstacles:", "obstacles: [")))


def test_unreachable_target_is_reported_fast(tmp_path):
    # a target sealed inside a box of obstacles on a 400x400 map
    text = (
        BASE.replace("size: [70, 70]", "size: [400, 400]")
        .replace(
            "  - rect: [[10, 10], [20, 20]]",
            "  - rect: [[100, 100], [120, 100]]\n  - rect: [[100, 120], [120, 120]]\n  - rect: [[100, 100], [100, 120]]\n  - rect: [[120, 100], [120, 120]]",
        )
        .replace("- [60, 60]", "- [110, 110]")
    )
    # refused when loaded, before anything runs
    with pytest.raises(ScenarioError, match=r"targets\[0\]: \(110, 110\) is unreachable"):
        load_scenario(write(tmp_path, text))


def test_map_too_large_is_refused_with_an_estimate(tmp_path, monkeypatch):
    # as on a machine with 16 GiB free, whatever this one has
    monkeypatch.setattr(scenario_module, "available_memory_bytes", lambda: 16 << 30)
    with pytest.raises(MapTooLargeError, match=r"30000x30000 map .* needs about [\d.]+ GiB"):
        load_scenario(write(tmp_path, BASE.replace("size: [70, 70]", "size: [30000, 30000]")))


def test_the_memory_check_counts_steady_fields_as_kept():
    from flbbinn import _core

    cells = 4096 * 4096
    stepped = _core.field_memory_estimate(4096, 4096, 64)
    steady = _core.field_memory_estimate(4096, 4096, 64, True)
    assert stepped == 64 * _core.field_memory_estimate(4096, 4096)
    # 8 bytes a cell a field kept, and the solves in flight (at most one a thread)
    assert 64 * 8 * cells < steady < stepped / 2
    assert _core.field_memory_estimate(4096, 4096, 1, True) > _core.field_memory_estimate(4096, 4096, 1)


def test_map_sources(tmp_path):
    rows = (
        BASE.replace("map: {size: [70, 70]}", "map:\n  rows: ['.....', '.@@..', '.....']")
        .replace("obstacles:\n  - rect: [[10, 10], [20, 20]]\n", "")
        .replace("[5, 5]", "[5, 3]")
        .replace("[60, 60]", "[3, 1]")
    )
    sc = load_scenario(write(tmp_path, rows))
    assert sc.map.blocked[1, 1] and sc.map.blocked[1, 2] and not sc.map.blocked[0, 1]
    with pytest.raises(ScenarioError, match="map.file"):
        load_scenario(write(tmp_path, BASE.replace("map: {size: [70, 70]}", "map: {file: nowhere.map}")))
    with pytest.raises(ScenarioError, match="exactly one of"):
        load_scenario(write(tmp_path, BASE.replace("map: {size: [70, 70]}", "map: {size: [70, 70], file: a.map}")))


def test_generator_is_seeded(tmp_path):
    g = (
        BASE.replace("map: {size: [70, 70]}", "map: {generator: {size: [70, 70], count: 25}}")
        .replace("obstacles:\n  - rect: [[10, 10], [20, 20]]\n", "")
        .replace("[1, 1]", "[2, 2]")
        .replace("[5, 5]", "[3, 2]")
    )
    # seeds whose maps leave the robot and the target free (a ScenarioError fails the test)
    a = load_scenario(write(tmp_path, g.replace("version: 1", "version: 1\nseed: 4"), "a.yaml")).map.blocked
    b = load_scenario(write(tmp_path, g.replace("version: 1", "version: 1\nseed: 4"), "b.yaml")).map.blocked
    c = load_scenario(write(tmp_path, g.replace("version: 1", "version: 1\nseed: 5"), "c.yaml")).map.blocked
    assert (a == b).all() and not (a == c).all()


@pytest.mark.parametrize(
    "robot,needle",
    [
        ("speed_mps: 5000", r"s.yaml:9: robots\[1\].speed_mps: parameter speed_mps = 5000: must lie in"),
        ("speed_mps: 0", r"robots\[1\].speed_mps"),
        ("radius_m: -1", r"robots\[1\].radius_m"),
        ("fail_at_s: -2", r"robots\[1\].fail_at_s"),
    ],
)
def test_robot_limits_are_the_cores_and_named_at_their_line(tmp_path, robot, needle):
    # the core's validate is the one source of the limits; the loader names the place
    with pytest.raises(ScenarioError, match=needle):
        load_scenario(write(tmp_path, BASE.replace("  - start: [5, 5]", f"  - {{start: [5, 5], {robot}}}")))
    # the core takes a speed up to 1000 m/s (the schema used to stop at 100)
    sc = load_scenario(write(tmp_path, BASE.replace("  - start: [5, 5]", "  - {start: [5, 5], speed_mps: 500}")))
    assert sc.core is not None and sc.core.robots[1].speed_mps == 500


def test_time_limits_are_the_cores(tmp_path):
    with pytest.raises(ScenarioError, match=r"time.control_period_s: parameter control_period_s = 0"):
        load_scenario(write(tmp_path, BASE + "time: {control_period_s: 0}\n"))
    with pytest.raises(ScenarioError, match="give one of updates_per_s, neuron_updates_per_s and steady"):
        load_scenario(write(tmp_path, BASE + "time: {steady: true, updates_per_s: 3}\n"))


def test_default_parameters_avoid_the_plateau_and_the_papers_are_one_word_away(tmp_path):
    sc = load_scenario(write(tmp_path, BASE))
    assert sc.spec.parameters.a == 10.0 and sc.warnings == []
    paper = load_scenario(write(tmp_path, BASE + "parameters: {preset: paper}\n"))
    assert paper.spec.parameters.a == 5.0
    assert any("plateau" in w for w in paper.warnings)
    # a value given overrides the preset's; the warning follows the values, not the name
    assert load_scenario(write(tmp_path, BASE + "parameters: {preset: paper, A: 12}\n")).warnings == []
    assert any("plateau" in w for w in load_scenario(write(tmp_path, BASE + "parameters: {A: 6}\n")).warnings)


@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        ("", r"robots\[1\]\.start: .* overlaps robot 0"),
        ("dynamic:\n  moving_obstacles:\n    - {from: [1, 1], to: [9, 1], lambda_m2: 4}\n", r"robots\[0\]\.start: .* under a changing obstacle"),
    ],
)
def test_a_collision_at_t0_is_refused_at_its_place(tmp_path, extra, needle):
    text = BASE.replace("  - start: [5, 5]\n", "  - start: [1.2, 1]\n" if not extra else "  - start: [5, 5]\n") + extra
    with pytest.raises(ScenarioError, match=needle):
        load_scenario(write(tmp_path, text))


def test_e_zero_is_refused_at_its_place(tmp_path):
    with pytest.raises(ScenarioError, match=r"parameters\.E"):
        load_scenario(write(tmp_path, BASE + "parameters: {E: 0}\n"))


@pytest.mark.parametrize(
    ("query", "needle"),
    [
        ("query_start: [1, 1], query_target: [15, 15]", r"features\.query_target: .* inside an obstacle"),
        ("query_start: [15, 12], query_target: [60, 60]", r"features\.query_start: .* inside an obstacle"),
        # the north-east corner walled off: reachable by nobody
        ("query_start: [1, 1], query_target: [68, 68]", r"features\.query_target: .* unreachable from query_start"),
    ],
)
def test_the_query_is_checked_when_the_scenario_loads(tmp_path, query, needle):
    walls = "  - rect: [[65, 65], [70, 66]]\n  - rect: [[65, 65], [66, 70]]\n"
    text = BASE.replace("obstacles:\n", "obstacles:\n" + walls) + f"features: {{{query}}}\n"
    with pytest.raises(ScenarioError, match=needle):
        load_scenario(write(tmp_path, text))


def test_a_polygon_covers_the_cells_whose_centre_it_holds(tmp_path):
    from flbbinn.scenario import _points_in_polygon

    tri = [[10.2, 5.5], [40.7, 12.1], [22.4, 50.3]]
    sc = load_scenario(write(tmp_path, BASE.replace("obstacles:\n", f"obstacles:\n  - polygon: {tri}\n")))
    # the whole map tested by the even-odd rule (in cell1 coordinates the point (i, j) is
    # the centre of cell (i - 1, j - 1): grid coordinates are 0.5 less)
    jj, ii = np.mgrid[0:70, 0:70]
    want = _points_in_polygon(ii + 0.5, jj + 0.5, np.array(tri) - 0.5)
    rect = np.zeros_like(want)
    rect[9:20, 9:20] = True  # the file's rect [[10, 10], [20, 20]]
    assert want.sum() > 300
    assert np.array_equal(sc.map.blocked, want | rect)
