"""Plan throughput of one `FeatureMap` from 1 and from N threads (the GIL released
while the core plans): the same queries, each thread a share of them, best of
`--repeat` rounds. Prints plans per second for each thread count and the ratio.

    .venv/bin/python scripts/bench_threads.py [--map MAP] [--queries 400] [--threads 2]
"""

from __future__ import annotations

import argparse
import threading
import time
from pathlib import Path

import numpy as np

import flbbinn
from flbbinn.maps import planning_blocked

ROOT = Path(__file__).resolve().parents[1]


def _round(plan, queries: list, threads: int) -> float:
    """Seconds for `threads` threads to `plan` every query once between them."""
    parts = [queries[k::threads] for k in range(threads)]
    go = threading.Barrier(threads + 1)

    def work(qs: list) -> None:
        go.wait()
        for q in qs:
            try:
                plan(*q)
            except flbbinn.errors.PlanningError:
                pass

    ts = [threading.Thread(target=work, args=(p,)) for p in parts]
    for t in ts:
        t.start()
    go.wait()
    t0 = time.perf_counter()
    for t in ts:
        t.join()
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--map", type=Path, default=ROOT.parent / "shared" / "maps" / "ros" / "aws-small-house" / "map.yaml")
    ap.add_argument("--queries", type=int, default=400)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=5)
    a = ap.parse_args()
    m = flbbinn.load_map(a.map)
    fm = flbbinn.learn(m, robot_radius_m=0.2, seed=0)
    fm.core.prepare_planning()
    free = np.argwhere(~planning_blocked(m, 0.2))
    rng = np.random.default_rng(0)
    queries = []
    for _ in range(a.queries):
        (j0, i0), (j1, i1) = free[rng.choice(len(free), 2, replace=False)]
        queries.append((m.cell_center(int(i0), int(j0)), m.cell_center(int(i1), int(j1))))
    cells = [tuple(fm.map.world_to_cell(*p) for p in q) for q in queries]
    # the metres API (ends joined exactly, checks in Python) and the core's plan alone
    for label, plan, qs in (("FeatureMap.plan", fm.plan, queries), ("_core.FeatureMap.plan", fm.core.plan, cells * 50)):
        _round(plan, qs, 1)  # warm
        best = {n: min(_round(plan, qs, n) for _ in range(a.repeat)) for n in (1, a.threads)}
        for n, s in best.items():
            print(f"{label}, {n} thread(s): {len(qs) / s:8.0f} plans/s ({s:.3f} s for {len(qs)} plans, best of {a.repeat})")
        print(f"{label}: throughput {a.threads} threads / 1 thread: {best[1] / best[a.threads]:.2f}x")


if __name__ == "__main__":
    main()
