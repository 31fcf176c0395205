"""One conformance test for every planner: FLBBINN (our rules, the paper's rules,
corners), Chi et al., BINN and every peer installed here go through the same checks on the same
queries, as the bench checks them: a returned path runs from the start to the goal
through free cells without cutting a corner, and is never shorter than the exact
any-angle optimum; a failure is typed."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import MAPS
from flbbinn import _core
from flbbinn.bench import adapters as A
from flbbinn.bench.validate import check_path, length
from flbbinn.maps import read_movingai, read_scen

PLANNERS = [*A.all_planners(missions=3), A.Flbbinn(3, paper=True)]


@pytest.fixture(scope="module")
def room():
    m = read_movingai(MAPS / "movingai" / "room-32-32-4.map")
    b = np.ascontiguousarray(m.blocked)
    # .scen cells count y from the top; ours from the bottom
    flip = lambda c: (c[0], m.height - 1 - c[1])
    queries = [(flip(q.start), flip(q.goal), q.optimal_length) for q in read_scen(MAPS / "movingai" / "room-32-32-4-random-1.scen")[::40][:8]]
    return A.BenchMap("room-32-32-4", "movingai", b), queries


@pytest.mark.parametrize("planner", PLANNERS, ids=[p.name for p in PLANNERS])
def test_every_planner_returns_valid_paths_or_typed_failures(room, planner):
    m, queries = room
    why = planner.available()
    if why:
        pytest.skip(why)
    planner.prepare(m, 0)
    solved = 0
    for s, g, _opt in queries:
        try:
            path = planner.plan(s, g, 0.5)
        except A.PlanFailed as e:
            assert e.kind in ("no_path", "start_blocked", "goal_blocked", "timeout"), e.kind
            continue
        check = check_path(m.blocked, s, g, path)
        # pyastar2d cuts corners by design (its note says so); every other path is valid
        assert check.valid or planner.name == "pyastar2d", f"{planner.name} {s} -> {g}: {check}"
        ref = _core.anyangle_reference(m.blocked, s, g)
        assert ref is not None
        # no polyline through free cell centres is shorter than the exact any-angle path;
        # the continuous planners (Polyanya, OMPL) may cut in between the centres
        if planner.name.startswith(("flbbinn", "binn", "chi", "dijkstra8", "astar8", "anyangle", "skfmm")):
            assert length(path) >= ref[1] - 1e-9, f"{planner.name} {s} -> {g}: {length(path)} < {ref[1]}"
        solved += 1
    # every planner that plans on grids solves these small open rooms; OMPL's sampling
    # planners get a wall-clock budget (0.5 s), so how many they solve follows the
    # machine's load (RRT* solved 3 of 8 while a compile ran beside it): one at least
    least = 1 if planner.name.startswith("ompl") else len(queries) // 2
    assert solved >= least, f"{planner.name}: {solved} of {len(queries)}"
