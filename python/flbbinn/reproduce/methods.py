"""The methods every table compares, run on one scenario.

* ``binn``: traditional BINN climbs the query target's field: equation (2) (beta = 0),
  the paper's kernel (no ``seal_corners``). The paper's comparison method.
* ``printed``: FLBBINN, the paper's method exactly as printed (``rules: printed``):
  its robots climb (7) (the paper's beta, ``scenario.PAPER_BETA``), Algorithm 2's
  checks read that landscape, Algorithm 3's loop runs as printed (from f_target with
  the cost zero at f_start: it does not terminate unless both ends share their
  feature neuron), each end joined to its corresponding feature neuron, every
  addition of ours off. The paper establishes the matrix at R_rep = 1; below it the
  query robot climbs (7).
* ``paper``: the same with the fix Algorithm 3 needs to run (``rules: paper``): the
  loop read as the Dijkstra it describes, from f_target with cost zero there.
* ``paper_early``: ``paper``'s learned neurons planned over before R_rep = 1 (one
  rule of ours, ``plan_incomplete``, and nothing else): what the paper's Algorithm 3
  does with the paper's Algorithm 2's neurons once it is allowed to run.
* ``paper_a5``: ``paper`` with the paper's own A = 5 (our scenarios use A = 10): the
  plateau regime, whose stalls and rescues the row's mission counts.
* ``chi``: Chi et al.'s feature matrix (`baselines.chi`) over the neurons the paper's
  rules learned: joined wherever the segment is clear of the obstacles grown by the
  robot's radius, with no activity ring.
* ``ours``: FLBBINN by our rules (the scenario as written: chains, repair, local joins,
  planning before R_rep = 1, trying the matrix again after a fallback, the safety
  landscape with its passages open).

Each method's neurons are counted the same way: everything its query's plan used, the
feature neurons, the corners and the grid cells a local join searched, each also in a
column of its own; a FLBBINN query that fell back to BINN used every grid cell too.
"""

from __future__ import annotations

import math

import numpy as np

from .. import _core, sim
from ..baselines.chi import chi_map, narrow_passes
from ..scenario import Scenario, traditional_binn, with_parameters, with_rules

METHODS = ["binn", "printed", "paper", "paper_early", "paper_a5", "chi", "ours"]
#: the methods that plan over features, each set against BINN
COMPARED = ["printed", "paper", "paper_early", "paper_a5", "chi", "ours"]
#: FLBBINN's: the paper's claims are about these
FLBBINN_METHODS = ["printed", "paper", "paper_early", "paper_a5", "ours"]
#: the paper's method: as printed, and as printed with the fix its loop needs
PAPER_METHODS = ["printed", "paper", "paper_early", "paper_a5"]
LABELS = {
    "binn": "BINN (equation (2))",
    "printed": "FLBBINN, the paper's method as printed",
    "paper": "FLBBINN, the paper's method as printed, with the fix its Algorithm 3 needs to run",
    "paper_early": "FLBBINN, as printed with the fix, planned below R_rep = 1",
    "paper_a5": "FLBBINN, as printed with the fix, at the paper's A = 5",
    "chi": "Chi et al.'s matrix (the paper's neurons, no ring)",
    "ours": "FLBBINN, ours",
}
SHORT = {
    "binn": "BINN",
    "printed": "paper as printed",
    "paper": "paper, fixed",
    "paper_early": "paper, fixed, < R_rep 1",
    "paper_a5": "paper, fixed, A = 5",
    "chi": "Chi et al.",
    "ours": "ours",
}
#: the paper's A (our scenarios use 10: docs/design.md)
PAPER_A = 5.0
#: the methods of the random variants: the paper's A = 5 only in the worked example
#: (its missions stall on the plateau and run to the time limit)
RANDOM_METHODS = [k for k in METHODS if k != "paper_a5"]


def reference_m(sc: Scenario, fmap: _core.FeatureMap) -> float | None:
    """The exact any-angle length (m) of the query at FLBBINN's clearance in the world
    as the run ended (cells with safety activity < 0 are obstacles); None above 40 000
    cells (the reference is O(free^2))."""
    m = sc.map
    if m.width * m.height > 40_000:
        return None
    s, g = (m.world_to_cell(*p) for p in sim.query_ends(sc))
    ref = _core.anyangle_reference(np.ascontiguousarray(fmap.landscape() < 0), s, g)
    return ref[1] * m.resolution_m if ref else None


def _row(run: dict, speed: float, cells: int) -> dict:
    """One method's query as the tables read it."""
    t, length = run.get("mission_time_s"), run.get("path_length_m")
    plan = run.get("plan") or {}
    fell_back = run.get("fallback") is not None
    # a repair during the run searched the free cells from every neuron's region
    repaired = any(run.get("repairs") or [])
    feature = run.get("feature_neurons")
    return {
        "success": bool(run["success"]),
        "path_length_m": length,
        "mission_time_s": t,
        # the time not spent driving: BINN's wait for activity, and a fallback's
        "wait_s": (t - length / speed) if t is not None and length is not None else None,
        "collisions": run.get("collisions", 0),
        "min_clearance_m": run.get("min_clearance_m"),
        "world_events": len(run.get("world_events", [])),
        "fallback": run.get("fallback"),
        "fallback_cause": run.get("fallback_cause"),
        "replans": run.get("replans", 0),
        "feature_neurons": feature,
        "corner_neurons": run.get("corner_neurons", 0),
        "searched_cells": run.get("searched_cells", 0),
        # everything the plan used; a method that climbs BINN (or fell back to it, or
        # repaired its graph by a search of the free cells) used every neuron of the
        # grid (the feature neurons are grid neurons)
        "neurons": cells if (feature is None or fell_back or repaired) else run["neurons"],
        "repaired_neurons": sum(run.get("repairs") or []),
        "plan_length_m": plan.get("length_m"),
        "r_rep": run.get("r_rep"),
        "rules": run.get("rules"),
        "path_m": run.get("path_m"),
    }


def run_methods(sc: Scenario, methods: list[str] | None = None) -> dict:
    """Every method of `methods` (all, `METHODS`, by default) on the scenario's query
    after its learning mission(s): the tables' row, with the learned feature maps and
    result documents behind it."""
    wanted = METHODS if methods is None else methods
    ours_sc = with_rules(sc, "flbbinn")
    paper_sc = with_rules(sc, "paper")
    printed_sc = with_rules(sc, "printed")
    a5_sc = with_parameters(paper_sc, A=PAPER_A)
    ours_doc, ours_map = sim.run_learning(ours_sc)
    paper_doc, paper_map = sim.run_learning(paper_sc, with_query=False)
    printed_doc, printed_map = sim.run_learning(printed_sc, with_query=False)
    s, g = sim.query_ends(sc)
    speed = sc.spec.robots[0].speed_mps
    cells = sc.map.width * sc.map.height
    q = ours_doc["query"]
    runs = {
        "binn": sim.drive(traditional_binn(sc), s, g),
        "ours": q["flbbinn"],
        "printed": sim.follow_query(printed_sc, printed_map, s, g),
        "paper": sim.follow_query(paper_sc, paper_map, s, g),
    }
    docs = {"ours": ours_doc, "paper": paper_doc, "printed": printed_doc}
    maps = {"ours": ours_map, "paper": paper_map, "printed": printed_map}
    if "paper_a5" in wanted:
        docs["paper_a5"], maps["paper_a5"] = sim.run_learning(a5_sc, with_query=False)
        runs["paper_a5"] = sim.follow_query(a5_sc, maps["paper_a5"], s, g)
    paper_map.set_plan_incomplete(True)
    try:
        runs["paper_early"] = sim.follow_query(paper_sc, paper_map, s, g)
    finally:
        paper_map.set_plan_incomplete(False)
    radius = max(r.radius_m for r in sc.spec.robots)
    chi = chi_map(sc.map, radius, [(i, j) for _, i, j in paper_map.neurons])
    runs["chi"] = sim.follow_query(paper_sc, chi, s, g)
    row: dict = {
        "scenario": sc.name,
        "mission_success": ours_doc["totals"]["success"],
        "mission_collisions": ours_doc["totals"]["collisions"],
        "speed_mps": speed,
        "grid_neurons": cells,
        "reference_m": reference_m(sc, ours_map),
        "learned": {k: {"feature_neurons": len(f.neurons), "r_rep": f.representativeness(), "components": graph_parts(f)} for k, f in maps.items()},
        # R_rep's denominator: every non-negative cell (the paper's reading, above)
        # against the cells its mission's robots sensed
        "r_rep_sensed": {k: r_rep_sensed(sc, maps[k], docs[k]) for k in ("paper", "ours")},
        # each learning mission: targets rescued of all, stalls (the paper's A = 5 has
        # true local maxima: docs/design.md)
        "missions": {k: mission_counts(d) for k, d in docs.items()},
    }
    row |= {k: _row(runs[k], speed, cells) for k in wanted}
    for k in wanted:
        row[k]["narrow_passes"] = narrow_passes(sc.map, row[k]["path_m"] or [], radius)
    # the paper's learned set, planned below R_rep = 1: the paper's rules but for that one
    row["paper_early"]["rules"] = "paper"
    row["chi"]["rules"] = "chi"
    row["binn"]["neurons"] = cells
    row["binn"]["feature_neurons"] = None
    return {"row": row, "docs": docs, "maps": maps}


def r_rep_sensed(sc: Scenario, fmap: _core.FeatureMap, doc: dict) -> float | None:
    """R_rep over the cells the mission's robots sensed (in sight, through the
    landscape, of a cell one of them passed) instead of every non-negative cell: the
    represented ones among them over all of them; None when they sensed none."""
    m = sc.map
    passed = sorted({m.world_to_cell(x, y) for r in doc["robots"] for _, x, y in r["trajectory"]})
    sensed = fmap.seen_from(passed) & (fmap.landscape() >= 0)
    represented = np.zeros_like(sensed)
    for i, _, _ in fmap.neurons:
        for a, b in fmap.represented_by(i):
            represented[b, a] = True
    n = int(sensed.sum())
    return float((represented & sensed).sum() / n) if n else None


def mission_counts(doc: dict) -> dict:
    """A learning mission's targets rescued (of all), stalls and collisions."""
    t = doc["totals"]
    return {"rescued": t["rescued"], "targets": t["targets"], "stalls": t["stalls"], "collisions": t["collisions"]}


def graph_parts(fmap: _core.FeatureMap) -> int:
    """Connected parts of the learned feature graph (its matrix's nonzero entries)."""
    mat = fmap.matrix()
    n = len(mat)
    seen = [False] * n
    parts = 0
    for k in range(n):
        if seen[k]:
            continue
        parts += 1
        stack = [k]
        seen[k] = True
        while stack:
            a = stack.pop()
            for b in np.flatnonzero(mat[a] > 0):
                if not seen[b]:
                    seen[b] = True
                    stack.append(int(b))
    return parts


def direction(row: dict, method: str) -> dict:
    """The paper's claims for one FLBBINN method against BINN on one query: far fewer
    neurons (ten times), less time, a path no longer."""
    f, b = row[method], row["binn"]
    both = f["success"] and b["success"]
    return {
        "fewer_neurons": f["neurons"] * 10 <= b["neurons"],
        "lower_time": bool(both and f["mission_time_s"] < b["mission_time_s"]),
        "shorter_path": bool(both and f["path_length_m"] <= b["path_length_m"] + 1e-9),
    }


def ratio(row: dict, method: str, key: str) -> float | None:
    """`method`'s `key` over BINN's on one query (None unless both succeeded)."""
    f, b = row[method], row["binn"]
    if not (f["success"] and b["success"]) or not b[key]:
        return None
    v = f[key] / b[key]
    return v if math.isfinite(v) else None
