"""results.json: schema ``flbbinn/results`` version 2, written by this one serializer.

Layout (all lengths in metres, times in seconds, positions in world metres):

``schema``, ``version``, ``flbbinn_version``, ``scenario`` (the scenario echoed),
``time_model`` (how field updates were budgeted), ``robots[]`` (``trajectory`` as
[t, x, y] per control period, ``rescued`` [{target, time_s}], ``path_length_m``,
``mission_time_s``, ``idle_time_s``, ``stalls``, ``failed_at_s``), ``targets[]`` (``position_m``,
``rescued_by``, ``time_s``, ``first_assigned_to``, ``unrescued``: why it was not
rescued, one of ``no_robot_left``, ``unreachable``, ``given_up``, ``time_limit``, or
null), ``totals`` (``success``, ``end_reason``: ``all_rescued``, ``time_limit``,
``no_robot_left`` or ``none_can_act``, the run stopping as soon as no robot can act;
``collisions``, ``min_clearance_m``, ``neurons``, ``fields``, ``field_bytes_peak``, ``neuron_updates``,
``compute_time_s``, ``wall_time_s``, ``mission_time_s``, ``path_length_m``),
``assignment`` (``method``: how targets were given to robots, ``activity`` (the paper's
comparison), ``auction``, ``routing`` or ``routes``; ``activity``, the robot each
target was first given to by that method, and ``hungarian_capped`` robot per target,
their costs on the path-distance matrix ``distance_m[target][robot]``,
``nearest_robot_cost_m``, every target to its nearest robot: the least any assignment
can cost, and ``makespan_lower_bound_s``, the least time any robot needs to reach the
farthest target from its start: no team rescues all sooner; with ``routing``, the
solver's ``objective``, ``value``, ``solve_s``, ``stopped_by``, ``start`` (the routes its search started from: ``auction``) and ``routes``, which
``assignment.method: routes`` replays), ``collisions[]``, ``events[]``;
with feature learning, ``features`` (``feature_neurons`` [{number, id, cell,
position_m}], ``feature_matrix_m``, ``representativeness`` over time, ``neuron_changes``: when each
neuron appeared and went) and, with a
query, ``query`` (``flbbinn`` and ``binn``, each with ``neurons``, ``path_length_m``,
``mission_time_s``, ``path_m``; FLBBINN's also ``rules``, ``fallback`` and
``fallback_cause``, ``feature_neurons``, ``corner_neurons``, ``searched_cells``).

Version 2 (flbbinn 0.1, issue 19): ``assignment.optimal`` and ``optimal_cost_m`` became
``hungarian_capped`` and ``hungarian_capped_cost_m`` (with ``cap_per_robot``): a minimum
under a cap of ceil(targets / robots) targets a robot, which the activity assignment
does not have, so it is no lower bound; ``nearest_robot_cost_m`` is one. Later in
version 2 (additions a reader of v2 may miss, nothing renamed): ``totals.end_reason``,
``targets[].unrescued``, ``collisions[].broken_down`` and ``totals.collisions_broken_down``
(collisions of a robot that had broken down, which a moving obstacle ran into), the
event kinds ``evade``, ``trapped`` and ``out_of_reach`` (with ``cell``), and
``totals.field_bytes_peak`` (the most bytes the targets' fields held at once: 8 a
neuron for a steady field, 34 a padded neuron for one a compute budget steps, none
once rescued); ``assignment.method``, ``assignment.routing`` and
``assignment.makespan_lower_bound_s`` (issue 20: task-allocation baselines); ``totals.idle_time_s``, ``totals.deadlock_rule``,
``totals.deadlocks``, ``totals.deadlocks_resolved``, ``totals.longest_wait_s`` (the
longest a robot waited on another without a break), ``deadlocks[]`` (``time_s``,
``kind``: ``head_on``, ``cycle`` or ``standing_still``, ``robots``, ``yielder``,
``swapped``, ``resolved_at_s``, ``resolution``: ``swapped``, ``yielded``,
``gave_back`` or ``moved_on``) and the event kinds ``deadlock``, ``swap``, ``yield``
and ``deadlock_resolved`` (issue 20: dense teams); ``totals.livelocks``,
``totals.livelocks_resolved`` (those whose robot gave its target back: every rule but
``off``), ``livelocks[]`` (``time_s``, ``robot``, ``target``, ``moving_s``: how long it
moved without coming nearer its target, ``moved_m``, ``reassigned``) and the event kind
``livelock`` (issue 20: robots that move without progress).
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

from . import _core
from ._io import atomic_write_bytes, read_input
from ._version import __version__
from .allocation import makespan_lower_bound
from .errors import FlbbinnError
from .scenario import Scenario

SCHEMA = "flbbinn/results"
VERSION = 2


def _clean(v):
    """JSON has no inf/NaN: they become null."""
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, dict):
        return {k: _clean(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_clean(x) for x in v]
    return v


def features_section(scenario: Scenario, fmap: _core.FeatureMap, raw: dict) -> dict:
    """The learned feature set: neurons (id, cell, position), the feature matrix in
    metres over the neurons in that order, and R_rep over time."""
    m = scenario.map
    neurons = [{"number": k + 1, "id": i, "cell": [a, b], "position_m": list(m.cell_center(a, b))} for k, (i, a, b) in enumerate(fmap.neurons)]
    mat = (fmap.matrix() * m.resolution_m).tolist()
    hist = raw.get("representativeness", [])
    return {
        "feature_neurons": neurons,
        "feature_matrix_m": mat,
        "representativeness": [{"time_s": t, "r_rep": r, "neurons": n} for t, r, n in hist],
        # when each feature neuron appeared (cell) and went (null), by id
        "neuron_changes": [{"time_s": t, "id": i, "cell": (list(c) if c is not None else None)} for t, i, c in raw.get("feature_changes", [])],
        "final_representativeness": fmap.representativeness(),
        "landscape": "steady state of equation (7) with obstacles as the only inputs; collision-free = activity >= 0",
    }


def build(scenario: Scenario, out: dict, features: dict | None = None, query: dict | None = None) -> dict:
    """The results document (schema flbbinn/results) of a scenario's run: the core's
    outcome `out`, the learned features' section and the query's runs, in world units."""
    robots = []
    for i, r in enumerate(out["robots"]):
        robots.append(
            {
                "index": i,
                "name": scenario.spec.robots[i].name or f"R{i + 1}",
                "trajectory": [[round(t, 6), round(x, 6), round(y, 6)] for t, x, y in r["trajectory"]],
                "rescued": [{"target": c, "time_s": t} for c, t in r["rescued"]],
                "path_length_m": r["path_length_m"],
                "mission_time_s": r["mission_time_s"],
                "idle_time_s": r["idle_time_s"],
                "stalls": r["stalls"],
                "failed_at_s": r["failed_at_s"],
            }
        )
    rescued_times = [t["time_s"] for t in out["targets"] if t["time_s"] is not None]
    totals = {
        "success": bool(out["success"]),
        "rescued": sum(t["rescued_by"] is not None for t in out["targets"]),
        "targets": len(out["targets"]),
        "collisions": len(out["collisions"]),
        # of which a moving obstacle ran into a robot that had broken down (it cannot move)
        "collisions_broken_down": sum(bool(c.get("broken_down")) for c in out["collisions"]),
        "stalls": sum(r["stalls"] for r in out["robots"]),
        "min_clearance_m": out["min_clearance_m"],
        "neurons": out["neurons"],
        "fields": out["fields"],
        "field_bytes_peak": out["field_bytes_peak"],
        "neuron_updates": out["neuron_updates"],
        "compute_time_s": out["compute_time_s"],
        "wall_time_s": out["wall_time_s"],
        "end_time_s": out["end_time_s"],
        "end_reason": out["end_reason"],
        "mission_time_s": max(rescued_times) if rescued_times else None,
        "path_length_m": sum(r["path_length_m"] for r in out["robots"]),
        "idle_time_s": sum(r["idle_time_s"] for r in out["robots"]),
        "deadlock_rule": scenario.spec.deadlocks,
        "deadlocks": len(out["deadlocks"]),
        "deadlocks_resolved": sum(d["resolved_at_s"] is not None for d in out["deadlocks"]),
        "longest_wait_s": out["longest_wait_s"],
        "livelocks": len(out["livelocks"]),
        "livelocks_resolved": sum(k["reassigned"] for k in out["livelocks"]),
    }
    return _clean(
        {
            "schema": SCHEMA,
            "version": VERSION,
            "flbbinn_version": __version__,
            "scenario": scenario.to_dict(),
            "time_model": scenario.spec.describe_time(),
            "robots": robots,
            "targets": [dict(index=c, **t) for c, t in enumerate(out["targets"])],
            "totals": totals,
            "assignment": assignment_section(out, [r.speed_mps for r in scenario.spec.robots]),
            "collisions": out["collisions"],
            "deadlocks": out["deadlocks"],
            "livelocks": out["livelocks"],
            "events": out["events"],
            **({"features": features} if features is not None else {}),
            **({"query": query} if query is not None else {}),
        }
    )


def assignment_section(out: dict, speeds_mps: list[float]) -> dict:
    """The assignment of a run and the references it is measured against, each named by
    what it is: costs are sums of path distances from each robot's start to its targets."""
    dist = out["distance_m"]
    robots = len(dist[0]) if dist else 0
    nearest = [min((d for d in row if math.isfinite(d)), default=math.inf) for row in dist]
    return {
        "method": out.get("allocation", "activity"),
        **({"routing": out["routing"]} if "routing" in out else {}),
        "makespan_lower_bound_s": makespan_lower_bound(dist, speeds_mps),
        "activity": [t["first_assigned_to"] for t in out["targets"]],
        "activity_cost_m": out["activity_cost_m"],
        "hungarian_capped": out["optimal_assignment"],
        "hungarian_capped_cost_m": out["optimal_cost_m"],
        "cap_per_robot": -(-len(dist) // robots) if robots else 0,
        "nearest_robot_cost_m": sum(nearest),
        "distance_m": dist,
        "note": (
            "costs: sums of path distances from each robot's start to its targets; hungarian_capped: the least cost with "
            "at most cap_per_robot targets a robot (the activity assignment has no cap, so this is no lower bound of it); "
            "nearest_robot_cost_m: every target to its nearest robot, the least any assignment can cost"
        ),
    }


def query_method(run: dict, name: str | None = None) -> str:
    """What drove a FLBBINN query, in words: the method (`name`, else FLBBINN with its
    rules), and the field its robot climbed after a fallback, with the cause (e.g.
    "FLBBINN (ours), then BINN (no_path)"; under the paper's method the robot climbs
    its own landscape, equation (7))."""
    rules = run.get("rules")
    names = {"paper": " (the paper's method, fixed loop)", "printed": " (the paper's method as printed)", "flbbinn": " (ours)"}
    name = name or "FLBBINN" + names.get(rules or "", "")
    climbed = "climbing (7)" if rules in ("paper", "printed") else "BINN"
    cause = run.get("fallback_cause")
    if run.get("fallback") is None:
        return name
    if cause == "incomplete":
        return f"{climbed} ({name} waits for R_rep = 1)"
    return f"{name}, then {climbed} ({cause})" if run.get("replans") else f"{climbed} ({name}: {cause})"


def query_neurons(run: dict, grid_neurons: int) -> str:
    """The neurons a FLBBINN query used, named: feature neurons, corners, searched cells,
    or the whole grid when it climbed BINN."""
    feature = run.get("feature_neurons", run.get("neurons"))
    if run.get("fallback") is not None:
        climbed = "climbing (7)" if run.get("rules") in ("paper", "printed") else "BINN"
        return f"{grid_neurons} grid neurons ({climbed}; {feature} feature neurons learned)"
    parts = [f"{feature} feature neurons"]
    if run.get("corner_neurons"):
        parts.append(f"{run['corner_neurons']} corners")
    if run.get("searched_cells"):
        parts.append(f"{run['searched_cells']} searched cells")
    return " + ".join(parts)


def write(path: str | os.PathLike, results: dict) -> Path:
    """Writes results.json whole or not at all."""
    text = json.dumps(results, indent=1, allow_nan=False) + "\n"
    return atomic_write_bytes(path, text.encode())


def read(path: str | os.PathLike) -> dict:
    """A results.json, checked to be this schema and version."""
    try:
        doc = json.loads(read_input(path, FlbbinnError, "results"))
    except (json.JSONDecodeError, RecursionError) as e:
        raise FlbbinnError(f"{path}: not a {SCHEMA} file: {e}") from None
    if not isinstance(doc, dict) or doc.get("schema") != SCHEMA or doc.get("version") != VERSION:
        raise FlbbinnError(f"{path}: not a {SCHEMA} v{VERSION} file")
    # the parts every reader of a results document opens, each of its kind
    for key, kind in (("scenario", dict), ("robots", list), ("targets", list), ("totals", dict), ("events", list)):
        if not isinstance(doc.get(key), kind):
            raise FlbbinnError(f"{path}: {key}: missing or not a {kind.__name__} (not a whole {SCHEMA} file)")
    if not isinstance(doc["scenario"].get("map"), dict):
        raise FlbbinnError(f"{path}: scenario.map: missing or not a dict (not a whole {SCHEMA} file)")
    return doc
