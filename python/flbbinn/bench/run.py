"""``flbbinn bench``: every planner on every benchmark map, into the results database.

Maps: every MovingAI map in ``maps/movingai`` with queries drawn from its ``.scen``
file across its buckets (seeded: evenly spaced buckets, a random line in each), and
every ROS map in ``maps/ros`` (unknown cells as obstacles) with seeded random pairs of
cells in its largest free region. Everything is planned for a point robot on the
map's own cells, in cell-centre coordinates.

Each (planner, map) runs in a forked child process, so that its preprocessing and peak
memory are its own and a crash in a peer cannot take the benchmark down: the child
prepares the planner once (timed), then plans every query not yet in the database,
checks each path with the one validator (``validate.check_path``) and commits each
run at once.
"""

from __future__ import annotations

import json
import multiprocessing as mp
import os
import platform
import queue
import resource
import sqlite3
import time
from collections.abc import Callable
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

from .._version import __version__
from ..errors import FlbbinnError
from ..featuremap import largest_region
from ..maps import load_map, read_scen
from . import db as dbm
from .adapters import BenchMap, PlanFailed, Planner, all_planners
from .assignment import run_instance
from .validate import check_path, length

#: progress(done, total, label): runs finished of `total` (both None for a note on a phase)
Progress = Callable[[int | None, int | None, str], None]
#: a line for the user (a skipped planner, a resumed experiment)
Note = Callable[[str], None]

QUICK_MAPS = ["empty-32-32", "maze-32-32-2", "random-32-32-20", "room-32-32-4"]


@dataclass
class Query:
    start: tuple[int, int]
    goal: tuple[int, int]
    optimal: float | None
    bucket: int | None
    source: str


def shared_maps(shared: Path | None = None) -> Path:
    """The benchmark maps' folder: `shared`, else $FLBBINN_SHARED/maps, else ../shared/maps."""
    cands = [shared] if shared else [Path(os.environ["FLBBINN_SHARED"]) / "maps"] if "FLBBINN_SHARED" in os.environ else []
    cands += [Path.cwd().parent / "shared" / "maps", Path(__file__).resolve().parents[3].parent / "shared" / "maps"]
    for c in cands:
        if c is not None and (c / "movingai").is_dir():
            return c
    raise FlbbinnError(f"no benchmark maps (a folder with movingai/ and ros/) at {', '.join(map(str, cands))}: pass --maps DIR")


def _scen_for(map_path: Path) -> Path | None:
    for c in (map_path.with_name(map_path.name + ".scen"), map_path.with_name(map_path.stem + "-random-1.scen")):
        if c.is_file():
            return c
    return None


def load_maps(maps_dir: Path, quick: bool, per_map: int, seed: int) -> list[tuple[BenchMap, list[Query]]]:
    """Every MovingAI and ROS map under `maps_dir` with `per_map` queries each (their
    .scen's, else seeded random ones); with `quick`, the smaller maps only."""
    out = []
    for f in sorted((maps_dir / "movingai").glob("*.map")):
        if quick and f.stem not in QUICK_MAPS:
            continue
        scen = _scen_for(f)
        if scen is None:
            continue
        grid = load_map(f)
        bm = BenchMap(f.stem, "movingai", np.ascontiguousarray(grid.blocked), 1.0, str(f.relative_to(maps_dir)))
        lines = read_scen(scen)
        rng = np.random.default_rng(seed)
        buckets = sorted({q.bucket for q in lines})
        pick = [buckets[round(k * (len(buckets) - 1) / max(per_map - 1, 1))] for k in range(per_map)] if buckets else []
        qs = []
        for b in pick:
            cands = [q for q in lines if q.bucket == b]
            q = cands[int(rng.integers(len(cands)))]
            s = (q.start[0], bm.height - 1 - q.start[1])
            g = (q.goal[0], bm.height - 1 - q.goal[1])
            if bm.blocked[s[1], s[0]] or bm.blocked[g[1], g[0]]:
                continue
            qs.append(Query(s, g, q.optimal_length, q.bucket, scen.name))
        out.append((bm, _unique(qs)))
    if quick:
        return out
    for f in sorted((maps_dir / "ros").glob("*/*.yaml")):
        grid = load_map(f, "obstacle")
        bm = BenchMap(f.parent.name, "ros", np.ascontiguousarray(grid.blocked), grid.resolution_m, str(f.relative_to(maps_dir)))
        rng = np.random.default_rng(seed)
        cells = np.argwhere(largest_region(bm.blocked, rng))
        qs = []
        for _ in range(per_map):
            (j0, i0), (j1, i1) = cells[rng.choice(len(cells), size=2, replace=False)]
            qs.append(Query((int(i0), int(j0)), (int(i1), int(j1)), None, None, f"random seed {seed}"))
        out.append((bm, _unique(qs)))
    return out


def _unique(qs: list[Query]) -> list[Query]:
    seen, out = set(), []
    for q in qs:
        if (q.start, q.goal) not in seen:
            seen.add((q.start, q.goal))
            out.append(q)
    return out


def _rss_mb() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def _child(db_path: str, exp_id: int, planner: Planner, pid: int, m: BenchMap, map_id: int, todo: list, budget_s: float, seed: int, ticks) -> None:
    """Runs one planner on one map: preparation, then every query in `todo`."""
    con = dbm.connect(db_path)
    base = _rss_mb()
    t0 = time.perf_counter()
    try:
        info = planner.prepare(m, seed) or {}
        err = None
    except Exception as e:  # noqa: BLE001 - a peer's failure is recorded, not raised
        info, err = {"error": f"{type(e).__name__}: {e}"}, e
    prep = time.perf_counter() - t0
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024 - base
    con.execute(
        "INSERT OR IGNORE INTO preprocess VALUES (?, ?, ?, ?, ?, ?)",
        (exp_id, pid, map_id, prep, peak, json.dumps(info)),
    )
    con.commit()
    for qid, q in todo:
        t = time.perf_counter()
        path, fail, msg = None, None, None
        if err is not None:
            fail, msg = "error", f"preparation failed: {err}"
        else:
            planner.run_message = None
            try:
                path = planner.plan(q.start, q.goal, budget_s)
                msg = planner.run_message
            except PlanFailed as e:
                fail, msg = e.kind, str(e)
            except Exception as e:  # noqa: BLE001
                fail, msg = "error", f"{type(e).__name__}: {e}"
        dt = time.perf_counter() - t
        # a peer that times itself in its own process (polyanya) reports that time
        dt = planner.reported_time_s or dt
        planner.reported_time_s = None
        valid, L, ratio = 0, None, None
        if path is not None:
            v = check_path(m.blocked, q.start, q.goal, path)
            valid = int(v.valid)
            L = length(path)
            if not v.valid:
                fail, msg = "invalid", v.reason
            elif q.optimal:
                ratio = L / q.optimal
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024 - base
        con.execute(
            "INSERT OR IGNORE INTO runs (experiment_id, planner_id, query_id, success, valid, failure, message, length, ratio_optimal, plan_time_s, peak_rss_mb, waypoints) "
            "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
            (exp_id, pid, qid, int(path is not None and bool(valid)), valid, fail, msg, L, ratio, dt, peak, len(path) if path else None),
        )
        con.commit()
        ticks.put(1)
    con.close()


#: Multi-robot instances run on maps of up to this many free cells (each needs a
#: converged field per target).
INSTANCE_MAX_FREE = 70_000


def assignment_instances(
    con: sqlite3.Connection, exp_id: int, maps: list[tuple[BenchMap, list[Query]]], n: int, seed: int, progress: Progress | None = None, note: Note = print
) -> None:
    """`n` random multi-robot instances a map (up to INSTANCE_MAX_FREE free cells)."""
    for m, _ in maps:
        if m.free > INSTANCE_MAX_FREE:
            continue
        map_id = dbm.upsert(con, "maps", {"name": m.name})
        rng = np.random.default_rng([seed, 17])
        for k in range(n):
            row = run_instance(m, rng)
            if con.execute("SELECT 1 FROM assignments WHERE experiment_id = ? AND map_id = ? AND instance = ?", (exp_id, map_id, k)).fetchone():
                continue
            con.execute(
                "INSERT INTO assignments VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (
                    exp_id,
                    map_id,
                    k,
                    row["robots"],
                    row["targets"],
                    json.dumps(row["cells"]),
                    row["assigned_by_activity"],
                    row["activity_total"],
                    row["activity_max"],
                    row["optimal_total"],
                    row["optimal_max"],
                    row["driven_total"],
                    row["driven_max"],
                    int(row["success"]),
                ),
            )
            con.commit()
        if progress:
            progress(None, None, f"assignment instances on {m.name}")


def check_planners(planners: list[str] | None, every: list[Planner] | None = None) -> None:
    """Every name in `planners` is one of the bench's, `every` (default
    `all_planners()`; `FlbbinnError` listing them)."""
    names = [p.name for p in (every if every is not None else all_planners())]
    unknown = sorted(set(planners or ()) - set(names))
    if unknown:
        raise FlbbinnError(f"--planner {', '.join(unknown)}: no such planner (the bench has {', '.join(names)})")


def bench(
    db_path: Path,
    maps_dir: Path | None = None,
    quick: bool = False,
    per_map: int | None = None,
    budget_s: float | None = None,
    missions: int | None = None,
    seed: int = 0,
    planners: list[str] | None = None,
    progress: Progress | None = None,
    note: Note = print,
    instances: int | None = None,
) -> int:
    """Runs the benchmark into `db_path`; returns the experiment id. `instances`
    multi-robot instances a map (default 3; --quick 1) measure the assignment."""

    maps_dir = shared_maps(maps_dir)
    per_map = per_map or (3 if quick else 10)
    budget_s = budget_s or (0.2 if quick else 1.0)
    missions = missions or (4 if quick else 8)
    instances = (1 if quick else 3) if instances is None else instances
    every = all_planners(missions)
    check_planners(planners, every)
    chosen = [p for p in every if planners is None or p.name in planners]
    config = {
        "quick": quick,
        "per_map": per_map,
        "budget_s": budget_s,
        "missions": missions,
        "seed": seed,
        "planners": [p.name for p in chosen],
        "maps": str(maps_dir),
        "instances": instances,
    }
    con = dbm.connect(db_path)
    exp_id, resumed = dbm.experiment(con, "quick" if quick else "full", config, __version__, platform.node(), datetime.now(timezone.utc).isoformat())
    if resumed:
        note(f"resuming experiment {exp_id} (same configuration, unfinished)")
    runnable = []
    for p in chosen:
        why = p.available()
        if why:
            note(f"skipping {p.name}: {why}")
            con.execute("INSERT OR IGNORE INTO skipped VALUES (?, ?, ?)", (exp_id, p.name, why))
            con.commit()
        else:
            runnable.append(p)
    maps = load_maps(maps_dir, quick, per_map, seed)
    plan_ids = {p.name: dbm.upsert(con, "planners", {"name": p.name, "params": json.dumps(p.params, sort_keys=True)}, {"note": p.note}) for p in runnable}
    jobs, total = [], 0
    for m, qs in maps:
        map_id = dbm.upsert(
            con,
            "maps",
            {"name": m.name},
            {"kind": m.kind, "source": m.source, "width": m.width, "height": m.height, "free_cells": m.free, "resolution_m": m.resolution_m},
        )
        qids = [
            (
                dbm.upsert(
                    con,
                    "queries",
                    {"map_id": map_id, "sx": q.start[0], "sy": q.start[1], "gx": q.goal[0], "gy": q.goal[1]},
                    {"bucket": q.bucket, "optimal_length": q.optimal, "source": q.source},
                ),
                q,
            )
            for q in qs
        ]
        for p in runnable:
            ran = {r[0] for r in con.execute("SELECT query_id FROM runs WHERE experiment_id = ? AND planner_id = ?", (exp_id, plan_ids[p.name]))}
            todo = [(qid, q) for qid, q in qids if qid not in ran]
            if todo:
                jobs.append((p, m, map_id, todo))
                total += len(todo)
    con.close()
    ctx = mp.get_context("fork")
    ticks = ctx.Queue()
    done = 0
    if progress:
        progress(0, total, "")
    for p, m, map_id, todo in jobs:
        proc = ctx.Process(target=_child, args=(str(db_path), exp_id, p, plan_ids[p.name], m, map_id, todo, budget_s, seed, ticks))
        proc.start()
        while proc.is_alive() or not ticks.empty():
            try:
                ticks.get(timeout=0.2)
            except queue.Empty:
                continue
            done += 1
            if progress:
                progress(done, total, f"{p.name} on {m.name}")
        proc.join()
        if proc.exitcode != 0:
            note(f"{p.name} on {m.name} ended with exit code {proc.exitcode}; its missing runs are recorded as errors")
            con = dbm.connect(db_path)
            for qid, _ in todo:
                con.execute(
                    "INSERT OR IGNORE INTO runs (experiment_id, planner_id, query_id, success, valid, failure, message, plan_time_s) VALUES (?, ?, ?, 0, 0, 'error', ?, 0)",
                    (exp_id, plan_ids[p.name], qid, f"the planner's process ended with exit code {proc.exitcode}"),
                )
            con.commit()
            con.close()
    con = dbm.connect(db_path)
    if instances:
        assignment_instances(con, exp_id, maps, instances, seed, progress, note)
    fill_reference_ratios(con, exp_id)
    dbm.finish(con, exp_id)
    return exp_id


def fill_reference_ratios(con: sqlite3.Connection, exp_id: int) -> None:
    """length / the any-angle reference's length on the same query, where it ran."""
    con.execute(
        """UPDATE runs SET ratio_reference = length / (
               SELECT r.length FROM runs r JOIN planners p ON p.id = r.planner_id
               WHERE r.experiment_id = runs.experiment_id AND r.query_id = runs.query_id AND p.name = 'anyangle' AND r.success = 1)
           WHERE experiment_id = ? AND success = 1""",
        (exp_id,),
    )
    con.commit()
