"""Neurons at their own spacing on large maps (issue 15): `flbbinn.learn` and the first
plan with the defaults (neurons a third of the robot's radius apart) on ROS maps
resampled to 3 cm, against the same with a neuron a map cell (``spacing_m=0``, within a
time budget) in the same run, and what the spacing costs in path length against the
8-connected shortest path on the map's own cells (`_core.grid_distances`, no corner
cutting; an any-angle path is up to 8 % shorter still).

Run: ``python -m flbbinn.bench.spacing [--maps DIR] [--queries 20] [--budget 300]
[--out docs/benchmarks/spacing.md]``
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time
from pathlib import Path

import numpy as np

from .. import _core, api
from .._io import atomic_write_bytes
from .._version import __version__
from ..errors import PlanningError, PlanTimeoutError
from ..maps import OccupancyMap, load_map, planning_blocked
from .validate import check_path

#: (name, map file under the maps folder, crop (x0, y0, w, h) in the file's cells or None)
MAPS = [
    ("hbrs-brsu-c069", "ros/hbrs-brsu-c069/map.yaml", None),
    ("willow-garage, west half", "ros/willow-garage/willow-2010-02-18-0.10.yaml", (0, 0, 283, 608)),
    ("willow-garage", "ros/willow-garage/willow-2010-02-18-0.10.yaml", None),
]
RESOLUTION_M = 0.03
RADIUS_M = 0.3


def _map(root: Path, file: str, crop) -> OccupancyMap:
    m = load_map(root / file)
    if crop is not None:
        m = m.cropped(*crop)
    return m.resampled(RESOLUTION_M)


def _learn_and_plan(m: OccupancyMap, queries: list, spacing_m: float | None, budget_s: float | None) -> dict:
    t0 = time.perf_counter()
    try:
        fm = api.learn(m, robot_radius_m=RADIUS_M, spacing_m=spacing_m, timeout_s=budget_s)
    except PlanTimeoutError:
        return {"learned": False, "learn_s": time.perf_counter() - t0}
    learn_s = time.perf_counter() - t0
    rows: list[api.Plan | None] = []
    for s, g in queries:
        try:
            p = fm.plan(m.cell_center(*s), m.cell_center(*g))
        except PlanningError:
            rows.append(None)
            continue
        rows.append(p)
    first = rows[0]
    return {
        "learned": True,
        "learn_s": learn_s,
        "first_plan_s": first.planning_time_s if first is not None else None,
        "neurons": len(fm.core.neurons),
        "neural_cells": int(fm.neural_grid.size),
        "spacing_m": fm.spacing_m,
        "plans": rows,
    }


def measure(root: Path, n_queries: int, budget_s: float) -> list[dict]:
    out = []
    for name, file, crop in MAPS:
        m = _map(root, file, crop)
        fine = planning_blocked(m, RADIUS_M)
        free = np.argwhere(~fine)
        rng = np.random.default_rng(0)
        queries: list[tuple[tuple[int, int], tuple[int, int]]] = []
        refs: list[float] = []
        while len(queries) < n_queries:
            (ja, ia), (jb, ib) = free[rng.choice(len(free), 2, replace=False)]
            d = float(_core.grid_distances(fine, [(int(ia), int(ja))])[jb, ib])
            if not np.isfinite(d):
                continue  # not connected
            queries.append(((int(ia), int(ja)), (int(ib), int(jb))))
            refs.append(d)
        row: dict = {"map": name, "cells": m.width * m.height, "width": m.width, "height": m.height, "free": int((~fine).sum())}
        row["spaced"] = _learn_and_plan(m, queries, None, None)
        row["per_cell"] = _learn_and_plan(m, queries, 0.0, budget_s)
        for key in ("spaced", "per_cell"):
            r = row[key]
            if not r["learned"]:
                continue
            ratios, valid, by = [], 0, {"flbbinn": 0, "binn": 0}
            for (s, g), p, best in zip(queries, r["plans"], refs):
                if p is None:
                    continue
                valid += check_path(fine, s, g, [(float(i), float(j)) for i, j in p.path_cells]).valid
                ratios.append(p.length_m / m.resolution_m / best)
                by[p.method] += 1
            r.update(valid=valid, planned=len(ratios), ratio_median=statistics.median(ratios) if ratios else None, ratio_max=max(ratios, default=None), by=by)
            r["plan_ms_median"] = statistics.median(p.planning_time_s * 1e3 for p in r["plans"] if p is not None) if ratios else None
            del r["plans"]
        out.append(row)
    return out


def table(rows: list[dict], n_queries: int, budget_s: float) -> str:
    lines = [
        f"# Neurons at their own spacing (flbbinn {__version__})",
        "",
        f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores. ROS maps of ../shared resampled to {RESOLUTION_M * 100:g} cm "
        f"(nearest neighbour, `OccupancyMap.resampled`), a robot of radius {RADIUS_M} m, `flbbinn.learn` with its defaults (8 missions, "
        f"neurons a third of the radius apart, {RADIUS_M / 3:.2g} m rounded down to whole cells) against a neuron a map cell (`spacing_m=0`, within a {budget_s:g} s budget), "
        f"one run each. {n_queries} seeded random queries a map between connected free cells, each path checked on the map's own cells, its length "
        "over the 8-connected shortest path there (`_core.grid_distances`). First plan: the first query's planning time "
        "(it builds the planning index). The missions learn in the largest free region; a query elsewhere (a room the grown walls close off) has no feature neurons and is planned by BINN's climb (*by BINN*), which is where the long plans and the worst lengths come from.",
        "",
        "| map | cells | free | neurons | neural grid cells | learning s | first plan s | learning + first plan s | valid / planned | by BINN | length ÷ 8-connected optimum, median (max) | plan ms, median |",
        "| --- | ---: | ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: | --- | ---: |",
    ]
    for r in rows:
        for key in ("spaced", "per_cell"):
            x = r[key]
            label = "a map cell each" if key == "per_cell" else f"{x.get('spacing_m', 0):.2g} m apart"
            if not x["learned"]:
                lines.append(
                    f"| {r['map']} | {r['cells']:,} | {r['free']:,} | {label} | {r['cells']:,} | > {x['learn_s']:.0f} (budget ran out) | — | — | — | — | — | — |"
                )
                continue
            total = x["learn_s"] + (x["first_plan_s"] or 0.0)
            ratio = f"{x['ratio_median']:.3f} ({x['ratio_max']:.3f})" if x["ratio_median"] is not None else "—"
            lines.append(
                f"| {r['map']} | {r['cells']:,} | {r['free']:,} | {label}: {x['neurons']} | {x['neural_cells']:,} | {x['learn_s']:.1f} | "
                f"{x['first_plan_s']:.3f} | {total:.1f} | {x['valid']} / {x['planned']} | {x['by']['binn']} | {ratio} | {x['plan_ms_median']:.2f} |"
            )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--maps", type=Path, default=Path(__file__).resolve().parents[3].parent / "shared" / "maps", help="the benchmark maps (../shared/maps)")
    ap.add_argument("--queries", type=int, default=20)
    ap.add_argument("--budget", type=float, default=300.0, help="time budget (s) for learning with a neuron a map cell")
    ap.add_argument("--out", type=Path, help="write the markdown table here too")
    args = ap.parse_args(argv)
    md = table(measure(args.maps, args.queries, args.budget), args.queries, args.budget)
    print(md, end="")
    if args.out is not None:
        atomic_write_bytes(args.out, md.encode())


if __name__ == "__main__":
    main()
