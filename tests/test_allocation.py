"""Task allocation beside the paper's activity comparison: the auction, the routing
solver and given routes run in the same simulator; the makespan's lower bound."""

from __future__ import annotations

import math

import pytest

from flbbinn import allocation, sim
from flbbinn.errors import ScenarioError
from flbbinn.scenario import build_scenario

needs_ortools = pytest.mark.skipif(allocation.routing_available() is not None, reason="OR-Tools is not installed")


def scenario(assignment: dict | None = None) -> dict:
    """Two robots in the west of a walled 30 x 14 room, one in the east; eight targets,
    most of them west: the activity comparison gives each to its nearest robot."""
    data = {
        "schema": "flbbinn/scenario",
        "version": 1,
        "coordinates": "cell",
        "map": {"size": [30, 14]},
        "obstacles": [{"rect": [[14, 0], [15, 9]]}],
        "robots": [{"start": [2, 2]}, {"start": [2, 11]}, {"start": [27, 2]}],
        "targets": [[5, 5], [6, 9], [9, 3], [11, 11], [4, 12], [8, 7], [20, 12], [25, 10]],
        "time": {"steady": True, "control_period_s": 0.1, "max_time_s": 400},
    }
    if assignment is not None:
        data["assignment"] = assignment
    return data


def run(assignment: dict | None = None) -> dict:
    return sim.run(build_scenario(scenario(assignment)))


def makespan(doc: dict) -> float:
    return max(t["time_s"] for t in doc["targets"])


@pytest.mark.parametrize("method", ["activity", "auction"])
def test_every_method_rescues_all_under_the_same_rules(method):
    doc = run({"method": method})
    assert doc["totals"]["success"], doc["events"][-5:]
    assert doc["assignment"]["method"] == method
    # no team rescues the farthest target before its nearest robot could reach it
    assert makespan(doc) >= doc["assignment"]["makespan_lower_bound_s"] - 1e-9
    assert doc["assignment"]["makespan_lower_bound_s"] > 0


def test_the_auction_balances_the_work_the_activity_comparison_gives_the_nearest():
    # six targets around robot 0, each nearer to it than to robot 1
    data = scenario() | {
        "obstacles": [],
        "robots": [{"start": [6, 7]}, {"start": [16, 7]}],
        "targets": [[2, 2], [2, 12], [9, 2], [9, 12], [5, 1], [5, 13]],
    }
    act, auc = (sim.run(build_scenario(data | ({"assignment": {"method": "auction"}} if m else {}))) for m in (False, True))
    assert set(act["assignment"]["activity"]) == {0}
    # the activity comparison takes no account of what a robot already holds
    assert act["assignment"]["activity"] != auc["assignment"]["activity"]
    # MiniMax bids spread the west targets over both west robots: the latest robot is done sooner
    assert makespan(auc) < makespan(act)


@needs_ortools
def test_routing_runs_its_routes_and_records_them_so_they_replay():
    doc = run({"method": "routing", "objective": "makespan", "solution_limit": 50})
    rt = doc["assignment"]["routing"]
    assert doc["totals"]["success"]
    assert sorted(c for r in rt["routes"] for c in r) == list(range(8))
    assert rt["stopped_by"] in ("solution_limit", "time_limit", "optimal")
    # the robots rescue their route's targets in its order (a target on the way may be
    # rescued early by whoever passes it, so compare each robot's own targets only)
    for i, route in enumerate(rt["routes"]):
        mine = [r["target"] for r in doc["robots"][i]["rescued"] if r["target"] in route]
        assert mine == [c for c in route if c in mine]
    # the same routes given back give the same run
    again = run({"method": "routes", "routes": rt["routes"]})
    assert again["robots"] == doc["robots"]
    assert again["assignment"]["method"] == "routes"


@needs_ortools
def test_the_routing_solver_minimises_what_it_is_asked():
    # four targets on a line at x = 10, 20, 30, 40; robot 0 at x = 0, robot 1 at x = 50
    pos = [10.0, 20.0, 30.0, 40.0]
    from_starts = [[p, 50.0 - p] for p in pos]
    between = [[abs(a - b) for b in pos] for a in pos]
    dist = allocation.solve_routes(from_starts, between, [1.0, 1.0], "distance", solution_limit=200)
    span = allocation.solve_routes(from_starts, between, [1.0, 1.0], "makespan", solution_limit=200)
    # least total distance: 40 m (one robot sweeps the line, or each its half)
    assert dist.value == pytest.approx(40.0)
    # least makespan: each robot its half, 20 s (every split of the line, checked)
    best = min(max(pos[k - 1] if k else 0.0, 50.0 - pos[k] if k < 4 else 0.0) for k in range(5))
    assert best == pytest.approx(20.0)
    assert span.value == pytest.approx(best)
    assert allocation.route_value(span.routes, from_starts, between, [1.0, 1.0], "makespan") == pytest.approx(best)
    # slower robots take longer: the makespan is in seconds
    slow = allocation.solve_routes(from_starts, between, [0.5, 0.5], "makespan", solution_limit=200)
    assert slow.value == pytest.approx(40.0)
    # a robot that cannot reach a target is never given it
    blocked = [[p, math.inf] for p in pos]
    r = allocation.solve_routes(blocked, between, [1.0, 1.0], "makespan", solution_limit=50)
    assert r.routes[1] == [] and sorted(r.routes[0]) == [0, 1, 2, 3]


def test_the_lower_bound_is_the_farthest_targets_nearest_robot():
    assert allocation.makespan_lower_bound([[3.0, 8.0], [10.0, 4.0], [math.inf, 6.0]], [1.0, 2.0]) == pytest.approx(3.0)
    assert allocation.makespan_lower_bound([], [1.0]) == 0.0


@pytest.mark.parametrize(
    "assignment,needle",
    [
        ({"method": "auction", "objective": "makespan"}, "objective: only for method: routing"),
        ({"method": "routes"}, "routes are given with method: routes"),
        ({"method": "activity", "routes": [[0]]}, "routes are given with method: routes"),
        ({"method": "routes", "routes": [[0], [1]]}, "2 lists for 3 robots"),
        ({"method": "routes", "routes": [[0], [8], []]}, "routes[1][0] = 8: there are 8 targets"),
        ({"method": "routes", "routes": [[0, 1], [1], []]}, "routes[1][0] = 1: target 1 is already in routes[0]"),
        ({"method": "hungarian"}, "assignment.method"),
    ],
)
def test_bad_assignments_are_named(assignment, needle):
    with pytest.raises(ScenarioError) as e:
        build_scenario(scenario(assignment))
    assert needle in str(e.value)
