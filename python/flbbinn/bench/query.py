"""Query latency: FLBBINN planning over the feature matrix against an exact 8-connected
Dijkstra over the full grid (the core's, one search per query), on the same free cells
(activity >= 0 in the safety landscape), with both path lengths, in the same run.

Run from the repository root: ``python -m flbbinn.bench.query [--queries 200] [--map FILE ...] [--out docs/benchmarks/query.md]``
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Iterator

import numpy as np

from .. import _core
from ..featuremap import largest_region, learn_random
from ..maps import load_map
from ..scenario import load_scenario
from ..sim import run_learning
from .adapters import learn_point_robot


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
    """The length of FLBBINN's plan (None when the graph has no way) and its time (s)."""
    t0 = time.perf_counter()
    try:
        _, _, length = fmap.plan(a, b)
    except Exception:  # NoPath: counted by the caller, no length
        length = None
    return length, time.perf_counter() - t0


#: Above this many free cells the exact any-angle reference (O(free^2)) is skipped.
REFERENCE_MAX_FREE = 20_000


def run(name: str, fmap: _core.FeatureMap, learn_s: float, size: str, queries: int, seed: int) -> dict:
    """`queries` seeded random queries on `fmap`, each planned by FLBBINN and by the
    full-grid Dijkstra: times, length ratios, failures (one table row)."""
    # the all-pairs tables and the cells' sight rows: preprocessing, timed apart
    t = time.perf_counter()
    fmap.prepare_planning()
    prepare_s = time.perf_counter() - t
    land = fmap.landscape()
    free_mask = land >= 0
    # the same free cells for the grid search: the safety landscape's non-negative cells
    blocked = np.ascontiguousarray(~free_mask)
    cells = np.argwhere(free_mask)
    rng = np.random.default_rng(seed)
    t_f, t_d, ratio, ratio_ref, fails = [], [], [], [], 0
    # queries between cells of the largest connected free region, so that every query has an answer

    comp = largest_region(blocked, rng)
    cells = np.argwhere(comp)
    with_ref = len(cells) <= REFERENCE_MAX_FREE
    for a, b in random_pairs(cells, rng, queries):
        length, plan_s = timed_plan(fmap, a, b)
        t1 = time.perf_counter()
        d = _core.grid_distances(blocked, [a])
        t2 = time.perf_counter()
        t_f.append(plan_s)
        t_d.append(t2 - t1)
        opt = d[b[1], b[0]]
        if length is None or not np.isfinite(opt):
            fails += 1
            continue
        ratio.append(length / opt)
        if with_ref:
            ref = _core.anyangle_reference(blocked, a, b)
            if ref and ref[1] > 0:
                ratio_ref.append(length / ref[1])
    r, rr = np.array(ratio), np.array(ratio_ref)
    return {
        "map": name,
        "size": size,
        "feature_neurons": len(fmap.neurons),
        "representativeness": fmap.representativeness(),
        "learning_s": learn_s,
        "prepare_s": prepare_s,
        "queries": queries,
        "flbbinn_median_s": float(np.median(t_f)),
        "dijkstra8_median_s": float(np.median(t_d)),
        "speedup": float(np.median(t_d) / np.median(t_f)),
        "no_path": fails,
        "region_cells": int(len(cells)),
        "length_ratio": {"median": float(np.median(r)), "max": float(r.max()), "min": float(r.min()), "share_le_1": float((r <= 1 + 1e-9).mean())},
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
        "# Query latency: FLBBINN against 8-connected Dijkstra",
        "",
        "Both search the same free cells (activity >= 0 in the safety landscape, beta = 1, sigma = -0.5). "
        "FLBBINN: start and goal join the feature neurons they see, then Dijkstra over the feature graph "
        "and string pulling (`FeatureMap.plan`). Dijkstra8: the core's exact 8-connected search over the whole grid, no corner "
        "cutting. Queries join random cells of the largest connected free region (every one has an answer); "
        "'no path' counts FLBBINN's failures (the feature graph does not reach), where the simulator's robots fall "
        "back to BINN. Times are medians over the queries, measured in the same run. Length ratio = FLBBINN path / "
        "8-connected optimum; reference ratio = FLBBINN path / exact any-angle reference (shortest clear polyline "
        f"with cell-centre vertices, `search::anyangle`; computed on maps of up to {REFERENCE_MAX_FREE} free cells). "
        "The scenario learns from its own BINN run; a map file learns from seeded random BINN missions "
        f"(`featuremap.learn_random`, {missions} missions, converged fields, robot radius 0.4 m). 'Tables' is the "
        "preprocessing after learning (`FeatureMap.prepare_planning`: the graph's all-pairs shortest ways and, for every "
        "cell, the neurons it sees and its first step toward the nearest cell that sees one), timed apart from the queries.",
        "",
        "| map | feature neurons | R_rep | learning (s) | tables (s) | queries | FLBBINN median | Dijkstra8 median | speed-up | no path | length / 8-conn. median (min-max) | share <= 1 | length / any-angle median (max) |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|---:|---|",
    ]
    for r in rows:
        lr, rr = r["length_ratio"], r["reference_ratio"]
        ref = f"{rr['median']:.3f} ({rr['max']:.3f})" if rr else "-"
        lines.append(
            f"| {r['size']} ({r['map']}) | {r['feature_neurons']} | {r['representativeness']:.3f} | {r['learning_s']:.2f} | {r['prepare_s']:.2f} | {r['queries']} | "
            f"{r['flbbinn_median_s'] * 1e6:.0f} µs | {r['dijkstra8_median_s'] * 1e6:.0f} µs | {r['speedup']:.1f}x | "
            f"{r['no_path']} | {lr['median']:.3f} ({lr['min']:.3f}-{lr['max']:.3f}) | {100 * lr['share_le_1']:.0f} % | {ref} |"
        )
    lines += [
        "",
        "Regenerate with `python -m flbbinn.bench.query --map ../shared/maps/movingai/den312d.map --map ../shared/maps/movingai/AR0011SR.map --map ../shared/maps/movingai/maze512-32-9.map --corners --missions-sweep 2 4 8 --out docs/benchmarks/query.md` (the reading notes below are written by hand).",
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
