"""Running a scenario: the Python face of the core simulator."""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable

import numpy as np

from . import _core, results
from .allocation import solve_routes
from .errors import PlanningError, ScenarioError
from .maps import planning_blocked
from .scenario import PAPER_RULES, CoreRun, FeaturesSpec, Scenario, rules_of, with_parameters

Progress = Callable[[float, float, int, int], object]
#: a world position (x, y) in metres
Point = tuple[float, float]


def run(scenario: Scenario, progress: Progress | None = None) -> dict:
    """Runs a scenario and returns its results document (see ``flbbinn.results``)."""
    return run_with_features(scenario, progress)[0]


def run_with_features(scenario: Scenario, progress: Progress | None = None, with_query: bool = True) -> tuple[dict, _core.FeatureMap | None]:
    """Runs a scenario; returns (results document, learned FeatureMap or None). With
    `with_query` (and a query in the scenario) the document holds the query's two runs."""
    fs = scenario.spec.features
    fmap = feature_map_for(scenario) if fs is not None and fs.enabled else None
    raw = simulate(scenario, progress, fmap)
    feats = None
    if fmap is not None:
        # our addition `repair` (a no-op by the paper's rules): the graph's parts joined
        # and its long detours bridged once the robots are done
        repaired = fmap.repair()
        feats = results.features_section(scenario, fmap, raw) | {"rules": rules_of(fmap.params), "repair_added_neurons": repaired}
    q = query(scenario, fmap) if with_query and fmap is not None and scenario.query_m is not None else None
    return results.build(scenario, raw, feats, q), fmap


def run_learning(scenario: Scenario, progress: Progress | None = None, with_query: bool = True) -> tuple[dict, _core.FeatureMap]:
    """`run_with_features` for a scenario that learns: its results document and the
    learned FeatureMap (`ScenarioError` when it has no enabled features block)."""
    features_of(scenario)
    doc, fmap = run_with_features(scenario, progress, with_query)
    if fmap is None:
        raise ScenarioError(f"{scenario.path or scenario.name}: features.enabled is false: the scenario learns nothing")
    return doc, fmap


def features_of(scenario: Scenario) -> FeaturesSpec:
    """The scenario's `features` block (`ScenarioError` when it has none)."""
    fs = scenario.spec.features
    if fs is None:
        raise ScenarioError(f"{scenario.name}: the scenario has no features block")
    return fs


def core_of(scenario: Scenario) -> CoreRun:
    """The scenario in the core's types (`ScenarioError` for one that was not loaded)."""
    if scenario.core is None:
        raise ScenarioError(f"{scenario.name}: the scenario was not built by load_scenario or build_scenario")
    return scenario.core


def landscape_parameters(scenario: Scenario) -> dict:
    """Field parameters of the landscape the scenario's feature checks read: under the
    paper's rules the robots' own (7); under ours the safety landscape's (the
    features block's beta, and its sigma where given)."""
    fs = features_of(scenario)
    if fs.rules in PAPER_RULES:
        return scenario.spec.field_dict()
    # the ring is a clearance, not a way the robot steps: no corner is sealed in it (a
    # sealed diagonal halves the inhibition beside a straight wall, and sigma = -0.1
    # then keeps sigma = -0.5's one-cell ring)
    params = {**scenario.spec.field_dict(), "beta": fs.beta, "seal_corners": False}
    if fs.sigma is not None:
        params["sigma"] = fs.sigma
    return params


def feature_parameters(scenario: Scenario) -> _core.FeatureParams:
    """The scenario's channel thresholds and switches (its rules and what it sets)."""
    return features_of(scenario).to_core()


def feature_map_for(scenario: Scenario) -> _core.FeatureMap:
    """An empty feature map over the scenario's planning grid and safety landscape."""
    radius = max(r.radius_m for r in scenario.spec.robots)
    blocked = planning_blocked(scenario.map, radius)
    return _core.FeatureMap(blocked, landscape_parameters(scenario), feature_parameters(scenario), margin=radius > 0)


def simulate(scenario: Scenario, progress: Progress | None = None, feature_map: _core.FeatureMap | None = None, progress_every_s: float = 1.0) -> dict:
    """Runs the scenario in the core and returns its raw outcome (a dict). With a
    feature map, the robots learn into it as they go. `progress` is called about once
    every `progress_every_s` simulated seconds (0: every control period)."""
    core = core_of(scenario)
    t0 = time.perf_counter()
    config, routing = allocation_config(scenario)
    out = _core.simulate(
        np.ascontiguousarray(scenario.map.blocked),
        scenario.map.resolution_m,
        scenario.map.origin_m,
        core.robots,
        [(t[0], t[1]) for t in scenario.targets_m],
        config,
        dynamics=core.dynamics,
        progress=progress,
        feature_map=feature_map,
        progress_every_s=progress_every_s,
    ).to_dict()
    out["wall_time_s"] = time.perf_counter() - t0
    out["allocation"] = scenario.spec.assignment.method
    if routing is not None:
        out["routing"] = routing
    return out


def allocation_config(scenario: Scenario) -> tuple[_core.SimConfig, dict | None]:
    """The core configuration a run of the scenario uses, and for ``assignment.method:
    routing`` the solver's record (objective, value, solve_s, stopped_by, routes): its
    routes are solved here, on the path distances the run itself measures."""
    core = core_of(scenario)
    a = scenario.spec.assignment
    if a.method != "routing":
        return core.config, None
    from_starts, between = _core.rescue_distances(
        np.ascontiguousarray(scenario.map.blocked),
        scenario.map.resolution_m,
        scenario.map.origin_m,
        core.robots,
        [(t[0], t[1]) for t in scenario.targets_m],
        core.config,
        dynamics=core.dynamics,
    )
    r = solve_routes(
        from_starts,
        between,
        [rb.speed_mps for rb in core.robots],
        objective=a.objective or a.OBJECTIVE,
        time_limit_s=a.time_limit_s or a.TIME_LIMIT_S,
        solution_limit=a.solution_limit or a.SOLUTION_LIMIT,
        initial=_core.auction_routes(from_starts, between),
    )
    record = {"objective": r.objective, "value": r.value, "solve_s": r.solve_s, "stopped_by": r.stopped_by, "start": "auction", "routes": r.routes}
    return scenario.spec.sim_config(r.routes), record


def world_at(scenario: Scenario, t: float, events: list[dict]) -> np.ndarray:
    """The obstacles ((height, width) bool, bottom row first) as they were at time `t`
    of a run whose events are `events`: static ones, moving discs by equation (6),
    sudden ones that had appeared by then, the doors closed then (from the events)."""
    m = scenario.map
    dynamics = core_of(scenario).dynamics
    if scenario.dynamics is None or dynamics is None:
        return m.blocked.copy()
    appeared = [False] * len(scenario.dynamics["sudden"])
    doors = [bool(d["open"]) for d in scenario.dynamics["doors"]]
    for e in events:
        if e["kind"] != "world" or e["time_s"] > t + 1e-9:
            continue
        if e["change"] == "sudden":
            appeared[e["index"]] = True
        elif e["change"] == "door":
            doors[e["index"]] = bool(e["open"])
    dyn = dynamics.cover((m.height, m.width), m.resolution_m, m.origin_m, float(t), (appeared, doors))
    return m.blocked | dyn


class ActivityLandscape:
    """The activity landscape of a run over time: at time `t`, the steady state of (7)
    with the targets still waiting then as its excitatory inputs, in the world as it was
    then (`world_at`), as log10 of positive activity ((height, width), bottom row first,
    -inf where activity is not positive), or None once every target is rescued. The last
    landscape is kept: asked again for a time with the same waiting targets and world, it
    returns the same array (the figure's animation and the ROS bag's ``/activity`` ask
    at every frame)."""

    def __init__(self, scenario: Scenario, results: dict):
        self.scenario, self.results = scenario, results
        self.radius_m = max(r.radius_m for r in scenario.spec.robots)
        self._key: tuple | None = None
        self._value: np.ndarray | None = None

    def at(self, t: float) -> np.ndarray | None:
        sc, m = self.scenario, self.scenario.map
        waiting = tuple(c for c, tg in enumerate(self.results["targets"]) if tg["time_s"] is None or tg["time_s"] > t)
        world = world_at(sc, t, self.results["events"])
        key = (waiting, world.tobytes())
        if key != self._key:
            self._key, self._value = key, None
            if waiting:
                blocked = planning_blocked(type(m).from_blocked(world, m.resolution_m, m.origin_m), self.radius_m)
                f = _core.Field(blocked, sc.spec.field_dict())
                f.set_targets([m.world_to_cell(*sc.targets_m[c]) for c in waiting])
                f.solve_steady(1e-10, 100_000)
                self._value = f.ln_positive() / np.log(10.0)
        return self._value


def landscape(scenario: Scenario, targets: list[int] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Steady-state activity of the field with the given targets (all by default) as its
    excitatory inputs, the classic multi-target BINN landscape. Returns (activity,
    ln of its positive part), both (height, width), bottom row first."""
    spec = scenario.spec
    blocked = planning_blocked(scenario.map, max(r.radius_m for r in spec.robots))
    f = _core.Field(blocked, spec.field_dict())
    idx = range(len(scenario.targets_m)) if targets is None else targets
    f.set_targets([scenario.map.world_to_cell(*scenario.targets_m[c]) for c in idx])
    f.solve_steady(1e-12, 100_000)
    return f.activity(), f.ln_positive()


def drive(scenario: Scenario, start_m: Point, target_m: Point, fmap: _core.FeatureMap | None = None) -> dict:
    """One robot (the scenario's first robot's kind) from rest at `start_m` to
    `target_m`: climbing the BINN field, or, with a feature map, following
    feature-matrix plans (BINN where the feature graph has no path). The scenario's
    changing obstacles change again, on the same schedule, from the robot's start."""
    m = scenario.map
    robot = scenario.spec.robots[0]
    core = core_of(scenario)
    raw = _core.simulate(
        np.ascontiguousarray(m.blocked),
        m.resolution_m,
        m.origin_m,
        [_core.Robot((start_m[0], start_m[1]), speed_mps=robot.speed_mps, radius_m=robot.radius_m)],
        [(target_m[0], target_m[1])],
        core.config,
        dynamics=core.dynamics,
        feature_map=fmap,
        learn=False,
        plan=fmap is not None,
    ).to_dict()
    r = raw["robots"][0]
    fallbacks = [e for e in raw["events"] if e["kind"] == "fallback"]
    return {
        "success": bool(raw["success"]),
        "path_m": [[x, y] for _, x, y in r["trajectory"]],
        "path_length_m": r["path_length_m"],
        "mission_time_s": r["mission_time_s"] if raw["success"] else None,
        "idle_time_s": r["idle_time_s"],
        "fallback": "binn" if fallbacks else None,
        # why the first fallback came: no_path, incomplete (R_rep < 1 by the paper's rules), ...
        "fallback_cause": fallbacks[0]["cause"] if fallbacks else None,
        "neurons": raw["neurons"],
        "replans": sum(e["kind"] == "plan" for e in raw["events"]),
        # our repair of the feature set during the run (feature parameter repair): the
        # neurons each one added
        "repairs": [e["added"] for e in raw["events"] if e["kind"] == "repair"],
        "min_clearance_m": raw["min_clearance_m"],
        "collisions": len(raw["collisions"]),
        "world_events": [e for e in raw["events"] if e["kind"] == "world"],
    }


def query_ends(scenario: Scenario, start_m: Point | None = None, target_m: Point | None = None) -> tuple[Point, Point]:
    """`start_m` and `target_m` when given, else the scenario's own query."""
    if start_m is not None and target_m is not None:
        return start_m, target_m
    if scenario.query_m is not None:
        return scenario.query_m
    raise ScenarioError(f"{scenario.name}: no query (features.query_start and query_target) and none given")


def follow_query(scenario: Scenario, fmap: _core.FeatureMap, s: Point, g: Point) -> dict:
    """The FLBBINN half of a query: one robot from rest at `s` following feature-matrix
    plans to `g` (replanning when a segment ahead is blocked, BINN where the matrix has
    no path), with its first plan and the neurons it used: the feature neurons, the
    corners and the grid cells a local join searched (every cell when it fell back).
    The robot plans over a copy of `fmap`: the world's changes on its way (which the
    feature set follows) leave `fmap` as it was."""
    m = scenario.map
    sc, gc = m.world_to_cell(*s), m.world_to_cell(*g)
    flb = drive(scenario, s, g, fmap.copy())
    try:
        p = fmap.plan_info(sc, gc)
        flb["plan"] = {
            "via": p["via"],
            "corners": p["corners"],
            "path_m": [list(m.cell_center(i, j)) for i, j in p["waypoints"]],
            "length_m": p["length"] * m.resolution_m,
            "searched_cells": p["searched_cells"],
        }
    except PlanningError as e:
        flb["plan"] = None
        flb["failure"], flb["message"] = type(e).__name__, str(e)
    if flb["fallback"] is None:
        # FLBBINN plans with the feature neurons (and, with `corners`, the corners of its
        # planning graph, and the cells a local join looked at); a fallback climbs the
        # whole grid
        flb["neurons"] = len(fmap.neurons) + fmap.corner_count() + (flb["plan"] or {}).get("searched_cells", 0)
    flb["feature_neurons"] = len(fmap.neurons)
    flb["corner_neurons"] = fmap.corner_count()
    flb["searched_cells"] = (flb["plan"] or {}).get("searched_cells", 0)
    flb["rules"] = rules_of(fmap.params)
    flb["r_rep"] = fmap.representativeness()
    return flb


def query(scenario: Scenario, fmap: _core.FeatureMap, start_m: Point | None = None, target_m: Point | None = None) -> dict:
    """A query run twice in the simulator, each time by one robot from rest: once
    following the feature-matrix plan (`follow_query`) and once with plain BINN
    (equation (2), beta = 0, whatever the scenario's beta).
    Defaults to the scenario's own query."""
    s, g = query_ends(scenario, start_m, target_m)
    # plain BINN, the comparison: equation (2) (beta = 0) on the scenario's kernel
    binn = drive(with_parameters(scenario, beta=0.0), s, g)
    return {"start_m": list(s), "target_m": list(g), "flbbinn": follow_query(scenario, fmap, s, g), "binn": binn}


def compare(scenario: Scenario, fmap: _core.FeatureMap, queries: int, seed: int, progress: Callable[[int, int], object] | None = None) -> dict:
    """`queries` seeded random start-goal pairs in free space (cells with safety
    activity >= 0 in the robots' free region), each solved by FLBBINN and by BINN."""
    rng = np.random.default_rng(seed)
    m = scenario.map
    blocked = planning_blocked(m, max(r.radius_m for r in scenario.spec.robots))
    land = fmap.landscape()
    start_cell = m.world_to_cell(*scenario.robots_m[0])
    reach = np.isfinite(_core.grid_distances(blocked, [start_cell]))
    cells = np.argwhere(reach & (land >= 0))
    rows = []
    for k in range(queries):
        (j0, i0), (j1, i1) = cells[rng.choice(len(cells), size=2, replace=False)]
        q = query(scenario, fmap, m.cell_center(int(i0), int(j0)), m.cell_center(int(i1), int(j1)))
        # the any-angle reference at FLBBINN's clearance (cells with safety activity < 0
        # are obstacles), from cell centre to cell centre like FLBBINN's plan
        ref = _core.anyangle_reference(np.ascontiguousarray(land < 0), (int(i0), int(j0)), (int(i1), int(j1)))
        q["reference"] = {"success": ref is not None, "path_length_m": ref[1] * m.resolution_m if ref else None}
        rows.append(q)
        if progress:
            progress(k + 1, queries)

    def stats(method: str, key: str) -> dict:
        return stats_of([r[method][key] for r in rows if r[method].get("success") and r[method].get(key) is not None])

    both = [r for r in rows if r["flbbinn"].get("success") and r["binn"].get("success")]

    def ratio(key: str) -> dict:
        return stats_of([r["flbbinn"][key] / r["binn"][key] for r in both if r["binn"][key]])

    with_ref = [r for r in rows if r["flbbinn"].get("success") and r["flbbinn"].get("plan") and r["reference"]["success"]]
    checks = landscape_parameters(scenario)
    return {
        "queries": queries,
        "seed": seed,
        "success": {m_: sum(bool(r[m_].get("success")) for r in rows) for m_ in ("flbbinn", "binn")},
        "flbbinn_fallbacks_to_binn": sum(r["flbbinn"].get("fallback") == "binn" for r in rows),
        "path_length_m": {m_: stats(m_, "path_length_m") for m_ in ("flbbinn", "binn")},
        "mission_time_s": {m_: stats(m_, "mission_time_s") for m_ in ("flbbinn", "binn")},
        "ratio_flbbinn_over_binn": {"path_length": ratio("path_length_m"), "mission_time": ratio("mission_time_s")},
        # the plan's polyline against the exact shortest clear polyline between the same
        # cell centres (>= 1 by construction); the driven path adds the start's offset
        "ratio_flbbinn_over_reference": stats_of(
            [r["flbbinn"]["plan"]["length_m"] / r["reference"]["path_length_m"] for r in with_ref if r["reference"]["path_length_m"]]
        ),
        "reference": "exact shortest polyline with cell-centre vertices whose segments touch only cells with safety activity >= 0",
        "neurons": {"flbbinn": len(fmap.neurons), "binn": int(m.width * m.height)},
        "clearance": {
            "flbbinn": f"segments clear of the {'landscape (7) of the goal' if features_of(scenario).rules in PAPER_RULES else 'safety ring'} "
            f"(beta {checks['beta']:g}, sigma {checks['sigma']:g})",
            "binn": f"climbs its target field by equation (2) (beta 0, sigma {scenario.spec.parameters.sigma:g}): no ring",
        },
        "runs": [
            {k: v for k, v in r.items() if k in ("start_m", "target_m", "reference")}
            | {m_: {k: v for k, v in r[m_].items() if k != "path_m"} for m_ in ("flbbinn", "binn")}
            for r in rows
        ],
    }


def stats_of(values: Iterable[float]) -> dict:
    """n, mean, median, std, min and max of `values` (just n = 0 when there are none)."""
    v = np.asarray(values, dtype=float)
    if v.size == 0:
        return {"n": 0}
    return {"n": int(v.size), "mean": float(v.mean()), "median": float(np.median(v)), "std": float(v.std()), "min": float(v.min()), "max": float(v.max())}
