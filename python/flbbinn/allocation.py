"""Task allocation for a rescue team beside the paper's activity comparison: a routing
solver's sequences, and a lower bound on the makespan.

The activity comparison (equations (9)-(11)) and the sequential single-item auction run
inside the simulator (``assignment.method: activity | auction``). Here:

* :func:`solve_routes` routes every target with Google OR-Tools' vehicle-routing solver
  on the 8-connected path distances the run itself measures
  (``_core.rescue_distances``): one vehicle a robot, from its start, ending wherever
  its last target is (an open multi-depot routing problem), for the least makespan
  (the latest robot's travel time, with the total time as a tie-break) or for the least
  total distance. The search starts from the sequential auction's routes (the run's
  ``auction``, so routing is never worse than the plan it starts from; cheapest
  insertion when none are given), improved by guided local search until
  ``solution_limit`` solutions were seen or ``time_limit_s`` passed,
  whichever comes first: the solution limit makes a run repeat exactly on any machine;
  the time limit is a cap, and a result says which of the two stopped it. The
  sequences are executed by the same simulated robots (``Allocation::Routes``).
* :func:`makespan_lower_bound`: no team can rescue every target before the nearest
  robot could reach the farthest of them, alone and unhindered.

OR-Tools is an optional dependency (the ``bench`` extra).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Literal

from .errors import FlbbinnError

Objective = Literal["makespan", "distance"]

#: routes are solved in integer milliseconds of travel (or millimetres of distance)
_SCALE = 1000.0


class RoutingUnavailableError(FlbbinnError):
    """The routing solver (OR-Tools) is not installed."""


@dataclass(frozen=True)
class RoutingResult:
    """A routing solver's answer: one target sequence a robot, its objective value
    (seconds of makespan, or metres in all), the wall time it took, and what stopped
    the search (``solution_limit``, ``time_limit`` or ``optimal``: the search space was
    exhausted)."""

    routes: list[list[int]]
    objective: Objective
    value: float
    solve_s: float
    stopped_by: str


def routing_available() -> str | None:
    """None when OR-Tools can be imported, else why not."""
    try:
        import ortools.constraint_solver.pywrapcp  # noqa: F401, PLC0415 - optional (bench extra)
    except ImportError as e:
        return f"OR-Tools is not installed ({e}); pip install '.[bench]'"
    return None


def solve_routes(
    from_starts: list[list[float]],
    between: list[list[float]],
    speeds_mps: list[float],
    objective: Objective = "makespan",
    time_limit_s: float = 10.0,
    solution_limit: int = 2000,
    initial: list[list[int]] | None = None,
) -> RoutingResult:
    """Routes every target (see the module). `from_starts[c][i]` is the path distance (m)
    from robot i's start to target c, `between[a][b]` from target a to target b (`inf`
    where there is no way); `speeds_mps[i]` robot i's speed. With `initial` (one target
    list a robot, every target once, e.g. the auction's), the search starts from those
    routes instead of cheapest insertion, so it returns nothing worse than them."""
    why = routing_available()
    if why is not None:
        raise RoutingUnavailableError(why)
    from ortools.constraint_solver import pywrapcp, routing_enums_pb2  # noqa: PLC0415 - optional (bench extra)

    q, m = len(between), len(speeds_mps)
    if q == 0:
        return RoutingResult([[] for _ in range(m)], objective, 0.0, 0.0, "optimal")
    # nodes: targets 0..q-1, robot starts q..q+m-1, one shared end q+m (reached free)
    sink = q + m
    finite = [d for row in from_starts for d in row if math.isfinite(d)] + [d for row in between for d in row if math.isfinite(d)]
    # an arc with no way costs more than any route that avoids it
    big = int(_SCALE * (max(finite, default=1.0) + 1.0) * (q + 1) * 10)

    def metres(a: int, b: int) -> float:
        if b == sink or a == b:
            return 0.0
        if b >= q or a == sink:  # into a start, or out of the end: never taken
            return math.inf
        if a < q:
            return between[a][b]
        return from_starts[b][a - q]

    n = q + m + 1
    metre_matrix = [[metres(a, b) for b in range(n)] for a in range(n)]
    manager = pywrapcp.RoutingIndexManager(n, m, [q + i for i in range(m)], [sink] * m)
    routing = pywrapcp.RoutingModel(manager)
    # one cost matrix a speed (in the solver's C++ side, not called back into Python)
    by_speed: dict[float, int] = {}
    callbacks = []
    for i in range(m):
        per_m = 1.0 if objective == "distance" else 1.0 / speeds_mps[i]
        if per_m not in by_speed:
            matrix = [[int(round(d * per_m * _SCALE)) if math.isfinite(d) else big for d in row] for row in metre_matrix]
            by_speed[per_m] = routing.RegisterTransitMatrix(matrix)
        callbacks.append(by_speed[per_m])
        routing.SetArcCostEvaluatorOfVehicle(callbacks[-1], i)
    for c in range(q):
        # a robot that cannot reach a target may not take it
        for i in range(m):
            if not math.isfinite(from_starts[c][i]):
                routing.VehicleVar(manager.NodeToIndex(c)).RemoveValue(i)
    if objective == "makespan":
        routing.AddDimensionWithVehicleTransits(callbacks, 0, big * (q + 2), True, "time")
        # the latest robot's time dominates; the arc costs (total time) break ties
        routing.GetDimensionOrDie("time").SetGlobalSpanCostCoefficient(100)
    params = pywrapcp.DefaultRoutingSearchParameters()
    params.first_solution_strategy = routing_enums_pb2.FirstSolutionStrategy.PARALLEL_CHEAPEST_INSERTION
    params.local_search_metaheuristic = routing_enums_pb2.LocalSearchMetaheuristic.GUIDED_LOCAL_SEARCH
    params.time_limit.FromMilliseconds(max(1, int(time_limit_s * 1000)))
    params.solution_limit = solution_limit
    t0 = time.perf_counter()
    if initial is not None:
        routing.CloseModelWithParameters(params)
        start = routing.ReadAssignmentFromRoutes([list(r) for r in initial], True)
        if start is None:
            raise FlbbinnError("the initial routes do not fit the routing model (a target twice, or a robot given a target it cannot reach)")
        solution = routing.SolveFromAssignmentWithParameters(start, params)
    else:
        solution = routing.SolveWithParameters(params)
    solve_s = time.perf_counter() - t0
    if solution is None:
        raise FlbbinnError(f"the routing solver found no routes for {q} targets and {m} robots within {time_limit_s} s")
    routes: list[list[int]] = []
    for i in range(m):
        seq, k = [], routing.Start(i)
        while not routing.IsEnd(k):
            node = manager.IndexToNode(k)
            if node < q:
                seq.append(node)
            k = solution.Value(routing.NextVar(k))
        routes.append(seq)
    status = routing.status()
    # 1 ROUTING_SUCCESS (a limit stopped it), 7 ROUTING_OPTIMAL
    stopped_by = "optimal" if status == 7 else ("time_limit" if solve_s >= 0.98 * time_limit_s else "solution_limit")
    return RoutingResult(routes, objective, route_value(routes, from_starts, between, speeds_mps, objective), solve_s, stopped_by)


def route_value(routes: list[list[int]], from_starts: list[list[float]], between: list[list[float]], speeds_mps: list[float], objective: Objective) -> float:
    """A set of routes' makespan (s: the latest robot's travel time along its route) or
    total distance (m)."""
    per_robot = []
    for i, seq in enumerate(routes):
        d = sum(between[a][b] for a, b in zip(seq, seq[1:])) + (from_starts[seq[0]][i] if seq else 0.0)
        per_robot.append(d / speeds_mps[i] if objective == "makespan" else d)
    return max(per_robot, default=0.0) if objective == "makespan" else sum(per_robot)


def makespan_lower_bound(from_starts: list[list[float]], speeds_mps: list[float]) -> float:
    """A lower bound on the time (s) until the last target is rescued: over targets, the
    least time any robot needs to reach it from its start."""
    return max((min((d / v for d, v in zip(row, speeds_mps) if math.isfinite(d)), default=math.inf) for row in from_starts), default=0.0)
