"""Query latency: FLBBINN planning over the feature matrix against an exact 8-connected
Dijkstra over the full grid (the core's, one search per query), on the same free cells
(activity >= 0 in the safety landscape), with both path lengths, in the same run.

Run from the repository root: ``python -m flbbinn.bench.query [--queries 200] [--out docs/benchmarks/query.md]``
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from .. import _core, load_scenario, run_with_features


def run(scenario_path: str, queries: int, seed: int) -> dict:
    sc = load_scenario(scenario_path)
    t = time.perf_counter()
    _, fmap = run_with_features(sc)
    learn_s = time.perf_counter() - t
    land = fmap.landscape()
    free_mask = land >= 0
    # the same free cells for the grid search: the safety landscape's non-negative cells
    blocked = ~free_mask
    cells = np.argwhere(free_mask)
    rng = np.random.default_rng(seed)
    t_f, t_d, ratio, fails = [], [], [], 0
    for _ in range(queries):
        (j0, i0), (j1, i1) = cells[rng.choice(len(cells), size=2, replace=False)]
        a, b = (int(i0), int(j0)), (int(i1), int(j1))
        t0 = time.perf_counter()
        try:
            _, _, length = fmap.plan(a, b)
        except Exception:  # NoPath: counted, no length
            length = None
        t1 = time.perf_counter()
        d = _core.grid_distances(blocked, [a])
        t2 = time.perf_counter()
        t_f.append(t1 - t0)
        t_d.append(t2 - t1)
        opt = d[b[1], b[0]]
        if length is None or not np.isfinite(opt):
            fails += 1
        else:
            ratio.append(length / opt)
    r = np.array(ratio)
    return {
        "scenario": str(scenario_path),
        "size": f"{sc.map.width}x{sc.map.height}",
        "feature_neurons": len(fmap.neurons),
        "learning_s": learn_s,
        "queries": queries,
        "flbbinn_median_s": float(np.median(t_f)),
        "dijkstra8_median_s": float(np.median(t_d)),
        "speedup": float(np.median(t_d) / np.median(t_f)),
        "no_path": fails,
        "length_ratio": {"median": float(np.median(r)), "max": float(r.max()), "min": float(r.min()), "share_le_1": float((r <= 1 + 1e-9).mean())},
    }


def to_markdown(rows: list[dict]) -> str:
    lines = [
        "# Query latency: FLBBINN against 8-connected Dijkstra",
        "",
        "Both search the same free cells (activity >= 0 in the safety landscape, beta = 1, sigma = -0.5). "
        "FLBBINN: start and goal join the feature neurons they see, then Dijkstra over the feature graph "
        "(`FeatureMap.plan`). Dijkstra8: the core's exact 8-connected search over the whole grid, no corner "
        "cutting. Times are medians over the queries, measured in the same run. Length ratio = FLBBINN path / "
        "8-connected optimum.",
        "",
        "| map | feature neurons | learning (s) | queries | FLBBINN median | Dijkstra8 median | speed-up | no path | length ratio median (min-max) | share <= 1 |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---|---:|",
    ]
    for r in rows:
        lr = r["length_ratio"]
        lines.append(
            f"| {r['size']} ({r['scenario']}) | {r['feature_neurons']} | {r['learning_s']:.2f} | {r['queries']} | "
            f"{r['flbbinn_median_s'] * 1e6:.0f} µs | {r['dijkstra8_median_s'] * 1e6:.0f} µs | {r['speedup']:.1f}x | "
            f"{r['no_path']} | {lr['median']:.3f} ({lr['min']:.3f}-{lr['max']:.3f}) | {100 * lr['share_le_1']:.0f} % |"
        )
    lines += ["", "Regenerate with `python -m flbbinn.bench.query --out docs/benchmarks/query.md`."]
    return "\n".join(lines) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--queries", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--scenario", default="scenarios/paper/static.yaml", help="scenario whose robots learn the feature map")
    ap.add_argument("--out")
    a = ap.parse_args()
    rows = [run(a.scenario, a.queries, a.seed)]
    md = to_markdown(rows)
    print(md)
    if a.out:
        with open(a.out, "w") as f:
            f.write(md)


if __name__ == "__main__":
    main()
