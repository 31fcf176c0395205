"""Query latency: FLBBINN planning over the feature matrix against the strongest peers a
user would run instead, in the same run on the same free cells (activity >= 0 in the
safety landscape): A* on the 8-connected grid (octile heuristic, stops at the goal; its
path is the 8-connected optimum the lengths are set against) and Polyanya (optimal any
angle). Both peers are the bench crate's binaries and time themselves; FLBBINN's time
is the core's around its search (``FeatureMap.plan_info``'s ``time_s``), the same boundary.

Run from the repository root: ``python -m flbbinn.bench.query [--queries 200] [--map FILE ...] [--out docs/benchmarks/query.md]``
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Iterator

import numpy as np

from .. import _core
from ..featuremap import largest_region, learn_random
from ..maps import load_map
from ..scenario import load_scenario
from ..sim import run_learning
from .adapters import AStar8, BenchMap, CratePeer, Polyanya, learn_point_robot
from .validate import length as path_length


def learn_scenario(scenario_path: str) -> tuple[_core.FeatureMap, float, str]:
    """The feature map the scenario's robots learn, the learning time (s) and the map's size."""
    sc = load_scenario(scenario_path)
    t = time.perf_counter()
    _, fmap = run_learning(sc)
    return fmap, time.perf_counter() - t, f"{sc.map.width}x{sc.map.height}"


def learn_map(map_path: str, missions: int, seed: int, radius_m: float = 0.4) -> tuple[_core.FeatureMap, float, str]:
    """A feature map learned from `missions` seeded random BINN missions on a map file."""
    grid = load_map(map_path)
    t = time.perf_counter()
    fmap = learn_random(grid, radius_m, missions=missions, seed=seed)
    return fmap, time.perf_counter() - t, f"{grid.width}x{grid.height}"


def random_pairs(cells: np.ndarray, rng: np.random.Generator, n: int) -> Iterator[tuple[tuple[int, int], tuple[int, int]]]:
    """`n` queries: two distinct cells each of `cells` (rows of (j, i)), as (i, j) pairs."""
    for _ in range(n):
        (j0, i0), (j1, i1) = cells[rng.choice(len(cells), size=2, replace=False)]
        yield (int(i0), int(j0)), (int(i1), int(j1))


def timed_plan(fmap: _core.FeatureMap, a: tuple[int, int], b: tuple[int, int]) -> tuple[float | None, float]:
    """The length of FLBBINN's plan (None when the graph has no way) and its time (s):
    the core's, around its search (the binding's conversions apart), as the crate
    peers time theirs; a failed plan's time as Python saw it."""
    t0 = time.perf_counter()
    try:
        info = fmap.plan_info(a, b)
    except Exception:  # NoPath: counted by the caller, no length
        return None, time.perf_counter() - t0
    return float(info["length"]), float(info["time_s"])


#: Above this many free cells the exact any-angle reference (O(free^2)) is skipped.
REFERENCE_MAX_FREE = 20_000


def peers(blocked: np.ndarray, name: str) -> dict[str, CratePeer]:
    """The strongest peers, each prepared on `blocked` (a peer that is not built is left
    out and named on stderr)."""
    out: dict[str, CratePeer] = {}
    for p in (AStar8(), Polyanya()):
        why = p.available()
        if why is not None:
            print(f"skipping {p.name}: {why}", file=sys.stderr)
            continue
        p.prepare(BenchMap(name, "movingai", blocked), 0)
        out[p.name] = p
    return out


def run(name: str, fmap: _core.FeatureMap, learn_s: float, size: str, queries: int, seed: int) -> dict:
    """`queries` seeded random queries on `fmap`, each planned by FLBBINN, by A*8 and by
    Polyanya: times, length ratios, failures (one table row)."""
    # the all-pairs tables and the cells' sight rows: preprocessing, timed apart
    t = time.perf_counter()
    fmap.prepare_planning()
    prepare_s = time.perf_counter() - t
    land = fmap.landscape()
    # the same free cells for the peers: the safety landscape's non-negative cells
    blocked = np.ascontiguousarray(land < 0)
    rng = np.random.default_rng(seed)
    # queries between cells of the largest connected free region: every one has an answer
    cells = np.argwhere(largest_region(blocked, rng))
    with_ref = len(cells) <= REFERENCE_MAX_FREE
    ps = peers(blocked, name)
    t_f: list[float] = []
    t_p: dict[str, list[float]] = {k: [] for k in ps}
    ratio, ratio_any, ratio_ref, fails = [], [], [], 0
    try:
        for a, b in random_pairs(cells, rng, queries):
            length, plan_s = timed_plan(fmap, a, b)
            t_f.append(plan_s)
            lengths = {}
            for k, p in ps.items():
                lengths[k] = path_length(p.plan(a, b, 1.0))
                assert p.reported_time_s is not None  # the crate's peers time themselves
                t_p[k].append(p.reported_time_s)
            if length is None:
                fails += 1
                continue
            if "astar8" in lengths and lengths["astar8"] > 0:
                ratio.append(length / lengths["astar8"])
            if "polyanya" in lengths and lengths["polyanya"] > 0:
                ratio_any.append(length / lengths["polyanya"])
            if with_ref:
                ref = _core.anyangle_reference(blocked, a, b)
                if ref and ref[1] > 0:
                    ratio_ref.append(length / ref[1])
    finally:
        for p in ps.values():
            p.close()
    r, ra, rr = np.array(ratio), np.array(ratio_any), np.array(ratio_ref)
    med_f = float(np.median(t_f))
    return {
        "map": name,
        "size": size,
        "feature_neurons": len(fmap.neurons),
        "representativeness": fmap.representativeness(),
        "learning_s": learn_s,
        "prepare_s": prepare_s,
        "queries": queries,
        "flbbinn_median_s": med_f,
        "peers_median_s": {k: float(np.median(v)) for k, v in t_p.items()},
        "speedup": {k: float(np.median(v)) / med_f for k, v in t_p.items()},
        "no_path": fails,
        "region_cells": int(len(cells)),
        "length_ratio": {"median": float(np.median(r)), "max": float(r.max()), "min": float(r.min()), "share_le_1": float((r <= 1 + 1e-9).mean())}
        if r.size
        else None,
        "anyangle_ratio": {"median": float(np.median(ra)), "max": float(ra.max())} if ra.size else None,
        "reference_ratio": {"median": float(np.median(rr)), "max": float(rr.max())} if rr.size else None,
    }


def missions_tradeoff(map_path: str, missions: list[int], queries: int, seed: int) -> list[dict]:
    """Learning time against plan quality for each number of learning missions, on the
    benchmark's point-robot setting (robot radius 0, sigma = -1.5, as `flbbinn bench`'s
    FLBBINN adapter learns): random queries in the largest free region, each length
    divided by the 8-connected optimum over the same free cells."""

    g = load_map(map_path)
    out = []
    for k in missions:
        t = time.perf_counter()
        fmap = learn_point_robot(np.ascontiguousarray(g.blocked), g.source, k, seed)
        learn_s = time.perf_counter() - t
        fmap.prepare_planning()
        blocked = np.ascontiguousarray(fmap.landscape() < 0)
        rng = np.random.default_rng(seed + 1)
        cells = np.argwhere(largest_region(blocked, rng))
        pairs = list(random_pairs(cells, rng, queries))
        opt = [_core.grid_distances(blocked, [a])[b[1], b[0]] for a, b in pairs]

        def measure(pairs=pairs, opt=opt, fmap=fmap):
            ratio, t_q, fails = [], [], 0
            for (a, b), o in zip(pairs, opt):
                length, plan_s = timed_plan(fmap, a, b)
                if length is None:
                    fails += 1
                    continue
                t_q.append(plan_s)
                ratio.append(length / o)
            return np.array(ratio), t_q, fails

        r, t_q, fails = measure()
        # the same queries with the free space's corners in the graph
        fmap.set_corners(True)
        t = time.perf_counter()
        fmap.prepare_planning()
        corners_prepare_s = time.perf_counter() - t
        rc, t_qc, fails_c = measure()
        fmap.set_corners(False)
        out.append(
            {
                "map": map_path.rsplit("/", 1)[-1],
                "missions": k,
                "learning_s": learn_s,
                "feature_neurons": len(fmap.neurons),
                "representativeness": fmap.representativeness(),
                "queries": queries,
                "no_path": fails,
                "ratio_median": float(np.median(r)),
                "ratio_p90": float(np.percentile(r, 90)),
                "ratio_max": float(r.max()),
                "query_median_s": float(np.median(t_q)),
                "corners": {
                    "prepare_s": corners_prepare_s,
                    "no_path": fails_c,
                    "ratio_median": float(np.median(rc)),
                    "ratio_max": float(rc.max()),
                    "share_le_1": float((rc <= 1 + 1e-9).mean()),
                    "query_median_s": float(np.median(t_qc)),
                },
            }
        )
    return out


def tradeoff_markdown(rows: list[dict]) -> str:
    """The missions trade-off table as markdown."""
    lines = [
        "## Learning missions against plan quality",
        "",
        "The benchmark's point-robot setting (robot radius 0, sigma = -1.5, as `flbbinn bench` learns), "
        "K seeded random missions, then random queries in the largest free region; length divided by the "
        "8-connected optimum over the same free cells. *With corners*: the same neurons and queries with the free space's "
        "convex corners in the planning graph (feature parameter `corners`); 'tables' is its preprocessing.",
        "",
        "| map | missions K | learning (s) | feature neurons | R_rep | no path | length / 8-conn. median | 90th percentile | max | query median "
        "| with corners: tables | no path | median | max | share <= 1 | query median |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        c = r["corners"]
        lines.append(
            f"| {r['map']} | {r['missions']} | {r['learning_s']:.1f} | {r['feature_neurons']} | {r['representativeness']:.3f} | "
            f"{r['no_path']}/{r['queries']} | {r['ratio_median']:.3f} | {r['ratio_p90']:.3f} | {r['ratio_max']:.3f} | {r['query_median_s'] * 1e6:.0f} µs "
            f"| {c['prepare_s']:.2f} s | {c['no_path']}/{r['queries']} | {c['ratio_median']:.3f} | {c['ratio_max']:.3f} | {100 * c['share_le_1']:.0f} % | {c['query_median_s'] * 1e6:.0f} µs |"
        )
    return "\n".join(lines) + "\n"


def to_markdown(rows: list[dict], missions: int) -> str:
    """The query-latency table as markdown."""
    lines = [
        "# Query latency: FLBBINN against A* and Polyanya",
        "",
        "All three search the same free cells (activity >= 0 in the safety landscape, beta = 1, sigma = -0.5), in the same run. "
        "FLBBINN: start and goal join the feature neurons they see, then the shortest way over the feature graph "
        "and string pulling (`FeatureMap.plan`). A*8: A* on the 8-connected grid from the `pathfinding` crate (octile heuristic, "
        "stops at the goal, no corner cutting), the goal-directed search a user runs for the 8-connected optimum; "
        "Polyanya: optimal any-angle search (the `polyanya` crate). Both peers are the bench crate's binaries and time "
        "themselves (the pipe is not counted); FLBBINN is timed the same way, around the core's search (`FeatureMap.plan_info`'s "
        "`time_s`; the Python binding's conversions, about a microsecond a call, are not counted for any). Queries join random cells of the largest connected free region (every one "
        "has an answer); 'no path' counts FLBBINN's failures (the feature graph does not reach), where the simulator's robots "
        "fall back to BINN. Times are medians over the queries. Length ratios: FLBBINN path / A*'s (the 8-connected optimum), "
        "FLBBINN path / Polyanya's (the any-angle optimum through the cells' continuous free space) and FLBBINN path / the exact "
        f"any-angle reference with cell-centre vertices (`search::anyangle`; maps of up to {REFERENCE_MAX_FREE} free cells). "
        "The scenario learns from its own BINN run; a map file learns from seeded random BINN missions "
        f"(`featuremap.learn_random`, {missions} missions, converged fields, robot radius 0.4 m). 'Tables' is the "
        "preprocessing after learning (`FeatureMap.prepare_planning`), timed apart from the queries.",
        "",
        "| map | feature neurons | R_rep | learning (s) | tables (s) | queries | FLBBINN median | A*8 median | Polyanya median | "
        "speed-up vs A*8 | vs Polyanya | no path | length / 8-conn. median (min-max) | share <= 1 | length / Polyanya median (max) | "
        "length / cell-centre any-angle median (max) |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|---:|---|---|",
    ]
    for r in rows:
        lr, ra, rr = r["length_ratio"], r["anyangle_ratio"], r["reference_ratio"]
        pm, sp = r["peers_median_s"], r["speedup"]

        def us(v):
            return f"{v * 1e6:.0f} µs" if v is not None else "-"

        def x(v):
            return f"{v:.2f}x" if v is not None else "-"

        def ratio(d):
            return f"{d['median']:.3f} ({d['max']:.3f})" if d else "-"

        span = f"{lr['median']:.3f} ({lr['min']:.3f}-{lr['max']:.3f})" if lr else "-"
        share = f"{100 * lr['share_le_1']:.0f} %" if lr else "-"
        lines.append(
            f"| {r['size']} ({r['map']}) | {r['feature_neurons']} | {r['representativeness']:.3f} | {r['learning_s']:.2f} | {r['prepare_s']:.2f} | {r['queries']} | "
            f"{us(r['flbbinn_median_s'])} | {us(pm.get('astar8'))} | {us(pm.get('polyanya'))} | {x(sp.get('astar8'))} | {x(sp.get('polyanya'))} | "
            f"{r['no_path']} | {span} | {share} | {ratio(ra)} | {ratio(rr)} |"
        )
    lines += [
        "",
        "Regenerate with `cargo build --release -p flbbinn-bench && python -m flbbinn.bench.query --map ../shared/maps/movingai/den312d.map "
        "--map ../shared/maps/movingai/AR0011SR.map --map ../shared/maps/movingai/maze512-32-9.map --corners --missions-sweep 2 4 8 "
        "--out docs/benchmarks/query.md` (the reading notes below are written by hand).",
    ]
    return "\n".join(lines) + "\n"


def main() -> None:
    """The command line: ``python -m flbbinn.bench.query``."""
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--queries", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--scenario", default="scenarios/paper/static.yaml", help="scenario whose robots learn the feature map")
    ap.add_argument("--map", action="append", default=[], help="a map file to learn by random missions (repeatable)")
    ap.add_argument("--missions", type=int, default=4, help="random learning missions on each --map")
    ap.add_argument(
        "--missions-sweep",
        type=int,
        nargs="+",
        metavar="K",
        help="also tabulate learning time against plan quality for these numbers of missions on each --map",
    )
    ap.add_argument("--sweep-queries", type=int, default=100, help="queries a row of the missions table")
    ap.add_argument(
        "--corners", action="store_true", help="also plan each --map's queries with the free space's corners in the graph (feature parameter corners)"
    )
    ap.add_argument("--out")
    a = ap.parse_args()
    fmap, learn_s, size = learn_scenario(a.scenario)
    rows = [run(a.scenario, fmap, learn_s, size, a.queries, a.seed)]
    for m in a.map:
        fmap, learn_s, size = learn_map(m, a.missions, a.seed)
        name = m.rsplit("/", 1)[-1]
        rows.append(run(name, fmap, learn_s, size, a.queries, a.seed))
        if a.corners:
            # the same neurons, the same queries, with the free space's corners in the graph
            fmap.set_corners(True)
            rows.append(run(name + ", corners", fmap, learn_s, size, a.queries, a.seed))
    md = to_markdown(rows, a.missions)
    if a.missions_sweep:
        trade = [r for m in a.map for r in missions_tradeoff(m, a.missions_sweep, a.sweep_queries, a.seed)]
        md += "\n" + tradeoff_markdown(trade)
    print(md)
    if a.out:
        with open(a.out, "w") as f:
            f.write(md)


if __name__ == "__main__":
    main()
