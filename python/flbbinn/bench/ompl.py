"""The results database in OMPL's benchmark format, which Planner Arena
(plannerarena.org) loads: the tables ``experiments``, ``plannerConfigs``, ``enums``,
``runs`` and ``progress`` with the columns OMPL's ``ompl_benchmark_statistics.py``
creates, and the run properties as extra ``runs`` columns of the types it declares
(REAL, INTEGER, BOOLEAN, ENUM).

One OMPL experiment is one map of one flbbinn experiment (OMPL compares planners on one
problem; flbbinn's experiment spans maps): its runs are the map's queries, one row a
planner and query. ``time`` is the query's planning time (s) and ``preprocess_time``
the planner's preparation of that map (learning, for FLBBINN), apart; ``memory`` the
peak resident set (MB); ``solved`` whether a path came back, ``correct_solution``
whether the bench's validator accepted it; ``status`` an enum whose value 0 is an
exact solution and the others flbbinn's failure kinds. flbbinn's planners are not
anytime, so ``progress`` is there and empty. The file's SQLite ``application_id`` is
``APPLICATION_ID``: an export replaces only a file an export wrote.
"""

from __future__ import annotations

import json
import os
import sqlite3
import tempfile
from pathlib import Path

from ..errors import OutputError
from . import db as dbm

#: SQLite's application_id of an OMPL export ("FLBO"): the mark of a file export may replace
APPLICATION_ID = 0x464C424F


def check_replaceable(out: str | Path) -> None:
    """An existing `out` is replaced only if it is empty or an earlier export (its
    application_id): `OutputError` for any other file, which is left as it is."""
    out = Path(out)
    if not out.exists() or (out.is_file() and out.stat().st_size == 0):
        return
    try:
        con = sqlite3.connect(f"{out.resolve().as_uri()}?mode=ro", uri=True, timeout=10)
        try:
            app = con.execute("PRAGMA application_id").fetchone()[0]
        finally:
            con.close()
    except sqlite3.DatabaseError:
        app = None
    if app != APPLICATION_ID:
        raise OutputError(f"--ompl {out}: exists and is not an OMPL export of flbbinn bench; nothing was replaced (remove it or name another file)")


DDL = """
CREATE TABLE experiments
    (id INTEGER PRIMARY KEY AUTOINCREMENT, name VARCHAR(512),
    totaltime REAL, timelimit REAL, memorylimit REAL, runcount INTEGER,
    version VARCHAR(128), hostname VARCHAR(1024), cpuinfo TEXT,
    date DATETIME, seed INTEGER, setup TEXT);
CREATE TABLE plannerConfigs
    (id INTEGER PRIMARY KEY AUTOINCREMENT,
    name VARCHAR(512) NOT NULL, settings TEXT);
CREATE TABLE enums
    (name VARCHAR(512), value INTEGER, description TEXT,
    PRIMARY KEY (name, value));
CREATE TABLE runs
    (id INTEGER PRIMARY KEY AUTOINCREMENT, experimentid INTEGER, plannerid INTEGER,
    FOREIGN KEY (experimentid) REFERENCES experiments(id) ON DELETE CASCADE,
    FOREIGN KEY (plannerid) REFERENCES plannerConfigs(id) ON DELETE CASCADE);
CREATE TABLE progress
    (runid INTEGER, time REAL, PRIMARY KEY (runid, time),
    FOREIGN KEY (runid) REFERENCES runs(id) ON DELETE CASCADE);
"""

#: the run properties, as OMPL's script adds them to ``runs`` (name, type)
RUN_PROPERTIES = [
    ("time", "REAL"),
    ("memory", "REAL"),
    ("solved", "BOOLEAN"),
    ("approximate_solution", "BOOLEAN"),
    ("correct_solution", "BOOLEAN"),
    ("solution_length", "REAL"),
    ("solution_segments", "INTEGER"),
    ("status", "ENUM"),
    ("preprocess_time", "REAL"),
    ("ratio_optimal", "REAL"),
    ("ratio_reference", "REAL"),
    ("query", "INTEGER"),
]
EXACT = "exact solution"


def export(db_path: str | Path, out: str | Path) -> dict:
    """Writes the database `db_path` to `out` in OMPL's format (whole or not at all);
    returns the rows written per table."""
    src = dbm.connect(db_path, write=False)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=out.parent, prefix=f".{out.name}.", suffix=".tmp")
    os.close(fd)
    try:
        dst = sqlite3.connect(tmp)
        dst.execute(f"PRAGMA application_id = {APPLICATION_ID}")
        dst.executescript(DDL)
        for name, kind in RUN_PROPERTIES:
            dst.execute(f"ALTER TABLE runs ADD {name} {kind}")
        counts = _fill(src, dst)
        dst.commit()
        dst.close()
        os.replace(tmp, out)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    finally:
        src.close()
    return counts


def _fill(src: sqlite3.Connection, dst: sqlite3.Connection) -> dict:
    failures = sorted({r[0] for r in src.execute("SELECT DISTINCT failure FROM runs WHERE failure IS NOT NULL")} | {"invalid"})
    status = [EXACT, *failures]
    dst.executemany("INSERT INTO enums VALUES ('status', ?, ?)", list(enumerate(status)))
    planner_ids: dict[int, int] = {}
    for pid, name, params, note in src.execute("SELECT id, name, params, note FROM planners ORDER BY id"):
        cur = dst.execute("INSERT INTO plannerConfigs (name, settings) VALUES (?, ?)", (name, json.dumps({"params": json.loads(params), "note": note})))
        assert cur.lastrowid is not None
        planner_ids[pid] = cur.lastrowid
    experiments = 0
    runs = 0
    for eid, ename, config, version, host, started in src.execute(
        "SELECT id, name, config, flbbinn_version, host, started FROM experiments ORDER BY id"
    ).fetchall():
        cfg = json.loads(config)
        maps = src.execute(
            "SELECT DISTINCT m.id, m.name, m.kind, m.width, m.height, m.resolution_m FROM runs r JOIN queries q ON r.query_id = q.id "
            "JOIN maps m ON q.map_id = m.id WHERE r.experiment_id = ? ORDER BY m.id",
            (eid,),
        ).fetchall()
        for mid, mname, kind, w, h, res in maps:
            prep = {p: t for p, t in src.execute("SELECT planner_id, time_s FROM preprocess WHERE experiment_id = ? AND map_id = ?", (eid, mid))}
            rows = src.execute(
                "SELECT r.planner_id, r.query_id, r.success, r.valid, r.failure, r.length, r.ratio_optimal, r.ratio_reference, r.plan_time_s, "
                "r.peak_rss_mb, r.waypoints FROM runs r JOIN queries q ON r.query_id = q.id WHERE r.experiment_id = ? AND q.map_id = ? ORDER BY r.id",
                (eid, mid),
            ).fetchall()
            queries = len({r[1] for r in rows})
            setup = {
                "flbbinn_experiment": eid,
                "flbbinn_name": ename,
                "map": {"name": mname, "kind": kind, "width": w, "height": h, "resolution_m": res},
                "config": cfg,
            }
            cur = dst.execute(
                "INSERT INTO experiments (name, totaltime, timelimit, memorylimit, runcount, version, hostname, cpuinfo, date, seed, setup) "
                "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (
                    mname,
                    sum(r[8] for r in rows) + sum(prep.values()),
                    cfg.get("budget_s"),
                    0.0,
                    queries,
                    f"flbbinn {version}",
                    host,
                    "",
                    started,
                    cfg.get("seed"),
                    json.dumps(setup),
                ),
            )
            experiments += 1
            for pid, qid, ok, valid, failure, length, ratio, ratio_ref, t, rss, wps in rows:
                st = EXACT if ok and valid else (failure or "invalid")
                dst.execute(
                    "INSERT INTO runs (experimentid, plannerid, time, memory, solved, approximate_solution, correct_solution, solution_length, "
                    "solution_segments, status, preprocess_time, ratio_optimal, ratio_reference, query) VALUES (?, ?, ?, ?, ?, 0, ?, ?, ?, ?, ?, ?, ?, ?)",
                    (
                        cur.lastrowid,
                        planner_ids[pid],
                        t,
                        rss,
                        int(bool(ok)),
                        int(bool(ok and valid)),
                        length,
                        (wps - 1) if wps else None,
                        status.index(st),
                        prep.get(pid),
                        ratio,
                        ratio_ref,
                        qid,
                    ),
                )
                runs += 1
    return {"experiments": experiments, "plannerConfigs": len(planner_ids), "enums": len(status), "runs": runs, "progress": 0}
