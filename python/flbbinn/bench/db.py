"""The results database of ``flbbinn bench``: SQLite, in the spirit of OMPL's benchmark
database (experiments, planners, maps, queries, runs), schema version 1.

Every run is committed as soon as it is measured, so an interrupted benchmark loses
nothing finished. An experiment is keyed by a hash of its configuration: running the
same configuration again resumes the unfinished experiment of that hash (skipping the
(planner, query) pairs it holds, so a killed run resumes without duplicates) or, once
it has finished, appends a new experiment.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import sqlite3
from datetime import datetime, timezone
from pathlib import Path

from .._io import atomic_write_bytes
from ..errors import FlbbinnError

SCHEMA_VERSION = 1

DDL = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS experiments (
    id INTEGER PRIMARY KEY,
    name TEXT NOT NULL,
    config_hash TEXT NOT NULL,
    config TEXT NOT NULL,
    flbbinn_version TEXT NOT NULL,
    host TEXT NOT NULL,
    started TEXT NOT NULL,
    finished TEXT
);
CREATE TABLE IF NOT EXISTS planners (
    id INTEGER PRIMARY KEY,
    name TEXT NOT NULL,
    params TEXT NOT NULL,
    note TEXT NOT NULL,
    UNIQUE (name, params)
);
CREATE TABLE IF NOT EXISTS maps (
    id INTEGER PRIMARY KEY,
    name TEXT NOT NULL UNIQUE,
    kind TEXT NOT NULL,
    source TEXT NOT NULL,
    width INTEGER NOT NULL,
    height INTEGER NOT NULL,
    free_cells INTEGER NOT NULL,
    resolution_m REAL NOT NULL
);
CREATE TABLE IF NOT EXISTS queries (
    id INTEGER PRIMARY KEY,
    map_id INTEGER NOT NULL REFERENCES maps(id),
    bucket INTEGER,
    sx INTEGER NOT NULL, sy INTEGER NOT NULL, gx INTEGER NOT NULL, gy INTEGER NOT NULL,
    optimal_length REAL,
    source TEXT NOT NULL,
    UNIQUE (map_id, sx, sy, gx, gy)
);
CREATE TABLE IF NOT EXISTS preprocess (
    experiment_id INTEGER NOT NULL REFERENCES experiments(id),
    planner_id INTEGER NOT NULL REFERENCES planners(id),
    map_id INTEGER NOT NULL REFERENCES maps(id),
    time_s REAL NOT NULL,
    peak_rss_mb REAL,
    info TEXT NOT NULL,
    PRIMARY KEY (experiment_id, planner_id, map_id)
);
CREATE TABLE IF NOT EXISTS runs (
    id INTEGER PRIMARY KEY,
    experiment_id INTEGER NOT NULL REFERENCES experiments(id),
    planner_id INTEGER NOT NULL REFERENCES planners(id),
    query_id INTEGER NOT NULL REFERENCES queries(id),
    success INTEGER NOT NULL,
    valid INTEGER NOT NULL,
    failure TEXT,
    message TEXT,
    length REAL,
    ratio_optimal REAL,
    ratio_reference REAL,
    plan_time_s REAL NOT NULL,
    peak_rss_mb REAL,
    waypoints INTEGER,
    UNIQUE (experiment_id, planner_id, query_id)
);
CREATE TABLE IF NOT EXISTS assignments (
    experiment_id INTEGER NOT NULL REFERENCES experiments(id),
    map_id INTEGER NOT NULL REFERENCES maps(id),
    instance INTEGER NOT NULL,
    robots INTEGER NOT NULL,
    targets INTEGER NOT NULL,
    cells TEXT NOT NULL,
    assigned_by_activity INTEGER NOT NULL,
    activity_total REAL, activity_max REAL,
    optimal_total REAL, optimal_max REAL,
    driven_total REAL, driven_max REAL,
    success INTEGER NOT NULL,
    PRIMARY KEY (experiment_id, map_id, instance)
);
CREATE TABLE IF NOT EXISTS scale_solves (
    experiment_id INTEGER NOT NULL REFERENCES experiments(id),
    size INTEGER NOT NULL,
    free_cells INTEGER NOT NULL,
    tolerance REAL NOT NULL,
    steady_s REAL NOT NULL,
    sweeps INTEGER NOT NULL,
    dijkstra_s REAL NOT NULL,
    PRIMARY KEY (experiment_id, size, tolerance)
);
CREATE TABLE IF NOT EXISTS scale_runs (
    experiment_id INTEGER NOT NULL REFERENCES experiments(id),
    size INTEGER NOT NULL,
    robots INTEGER NOT NULL,
    targets INTEGER NOT NULL,
    compute TEXT NOT NULL,
    dynamic INTEGER NOT NULL,
    success INTEGER NOT NULL,
    rescued INTEGER NOT NULL,
    end_reason TEXT NOT NULL,
    simulated_s REAL NOT NULL,
    wall_s REAL NOT NULL,
    setup_s REAL NOT NULL,
    realtime_factor REAL NOT NULL,
    period_median_s REAL,
    period_p99_s REAL,
    periods INTEGER NOT NULL,
    peak_rss_mb REAL NOT NULL,
    field_bytes_peak INTEGER NOT NULL,
    bytes_per_cell_per_field REAL NOT NULL,
    PRIMARY KEY (experiment_id, size, robots, targets, compute, dynamic)
);
CREATE TABLE IF NOT EXISTS team_runs (
    experiment_id INTEGER NOT NULL REFERENCES experiments(id),
    map TEXT NOT NULL,
    robots INTEGER NOT NULL,
    targets INTEGER NOT NULL,
    instance INTEGER NOT NULL,
    method TEXT NOT NULL,
    success INTEGER NOT NULL,
    rescued INTEGER NOT NULL,
    makespan_s REAL,
    lower_bound_s REAL NOT NULL,
    distance_m REAL NOT NULL,
    idle_s REAL NOT NULL,
    reassignments INTEGER NOT NULL,
    collisions INTEGER NOT NULL,
    allocation_s REAL NOT NULL,
    compute_s REAL NOT NULL,
    routing_value REAL,
    routing_stopped_by TEXT,
    PRIMARY KEY (experiment_id, map, robots, targets, instance, method)
);
CREATE TABLE IF NOT EXISTS dense_runs (
    experiment_id INTEGER NOT NULL REFERENCES experiments(id),
    map TEXT NOT NULL,
    robots INTEGER NOT NULL,
    breakdowns INTEGER NOT NULL,
    rule TEXT NOT NULL,
    fields TEXT NOT NULL DEFAULT 'steady',
    success INTEGER NOT NULL,
    rescued INTEGER NOT NULL,
    targets INTEGER NOT NULL,
    reachable INTEGER NOT NULL,
    collisions INTEGER NOT NULL,
    deadlocks INTEGER NOT NULL,
    resolved INTEGER NOT NULL,
    reassigned INTEGER NOT NULL,
    swapped INTEGER NOT NULL,
    yielded INTEGER NOT NULL,
    gave_back INTEGER NOT NULL,
    stalls INTEGER NOT NULL,
    livelocks INTEGER,
    livelocks_resolved INTEGER,
    longest_wait_s REAL NOT NULL,
    makespan_s REAL,
    distance_m REAL NOT NULL,
    wall_s REAL NOT NULL,
    PRIMARY KEY (experiment_id, map, robots, breakdowns, rule, fields)
);
CREATE TABLE IF NOT EXISTS skipped (
    experiment_id INTEGER NOT NULL REFERENCES experiments(id),
    planner TEXT NOT NULL,
    reason TEXT NOT NULL,
    PRIMARY KEY (experiment_id, planner)
);
"""

TABLES = [
    "experiments",
    "planners",
    "maps",
    "queries",
    "preprocess",
    "runs",
    "assignments",
    "scale_solves",
    "scale_runs",
    "team_runs",
    "dense_runs",
    "skipped",
]


class NotABenchDatabase(FlbbinnError):
    """A file given as the results database that is not one flbbinn bench wrote."""


class DatabaseLockedError(FlbbinnError):
    """The results database is held by another process past `LOCK_WAIT_S`."""


#: how long a bench command waits for a database another process holds (s)
LOCK_WAIT_S = 10.0


def _open_ours(path: Path, mode: str) -> sqlite3.Connection:
    """An existing file opened in `mode` (``ro`` or ``rw``), refused unless it is a
    results database of flbbinn bench (its meta table names the schema version)."""
    try:
        con = sqlite3.connect(f"{path.resolve().as_uri()}?mode={mode}", uri=True, timeout=LOCK_WAIT_S)
        tables = {r[0] for r in con.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
        row = con.execute("SELECT value FROM meta WHERE key = 'schema_version'").fetchone() if "meta" in tables else None
    except sqlite3.OperationalError as e:
        if "locked" in str(e) or "busy" in str(e):
            raise DatabaseLockedError(f"{path}: another process holds the database (waited {LOCK_WAIT_S:g} s); try again when it is done") from None
        raise NotABenchDatabase(f"{path}: not a flbbinn bench results database ({e})") from None
    except sqlite3.DatabaseError as e:
        raise NotABenchDatabase(f"{path}: not a flbbinn bench results database ({e})") from None
    if row is None or "experiments" not in tables:
        con.close()
        raise NotABenchDatabase(f"{path}: not a flbbinn bench results database (no schema version or tables of its own); nothing was changed")
    if int(row[0]) != SCHEMA_VERSION:
        con.close()
        raise NotABenchDatabase(f"{path}: results database schema {row[0]}, this flbbinn writes {SCHEMA_VERSION}")
    return con


def connect(path: str | Path, write: bool = True) -> sqlite3.Connection:
    """The benchmark database at `path`: created with its schema when new (with
    `write`), else opened (read-only without `write`) and refused with
    `NotABenchDatabase` unless flbbinn bench wrote it, so no other SQLite file gains
    tables."""
    path = Path(path)
    if path.exists() and path.stat().st_size > 0:
        con = _open_ours(path, "rw" if write else "ro")
    elif not write:
        raise NotABenchDatabase(f"{path}: no such results database")
    else:
        path.parent.mkdir(parents=True, exist_ok=True)
        con = sqlite3.connect(path, timeout=60)
        con.executescript(DDL)
        con.execute("INSERT OR IGNORE INTO meta VALUES ('schema_version', ?)", (str(SCHEMA_VERSION),))
        con.commit()
    con.execute("PRAGMA foreign_keys = ON")
    if write:
        _migrate(con)
        # tables a later version of this schema added to an older file of the same version
        con.executescript(DDL)
    return con


def _migrate(con: sqlite3.Connection) -> None:
    """Brings the tables of an older file of this schema version up to date: dense runs
    of before the livelocks and budget fields were measured are kept as steady runs,
    their livelocks unknown (NULL)."""
    cols = [r[1] for r in con.execute("PRAGMA table_info(dense_runs)")]
    if cols and "fields" not in cols:
        con.execute("ALTER TABLE dense_runs RENAME TO dense_runs_old")
        con.executescript(DDL)
        con.execute(f"INSERT INTO dense_runs ({', '.join(cols)}) SELECT {', '.join(cols)} FROM dense_runs_old")
        con.execute("DROP TABLE dense_runs_old")
        con.commit()


def upsert(con: sqlite3.Connection, table: str, key: dict, values: dict | None = None) -> int:
    """The id of the row matching `key`, inserted with `values` when missing."""
    where = " AND ".join(f"{k} = ?" for k in key)
    row = con.execute(f"SELECT id FROM {table} WHERE {where}", tuple(key.values())).fetchone()
    if row:
        return int(row[0])
    cols = {**key, **(values or {})}
    cur = con.execute(f"INSERT INTO {table} ({', '.join(cols)}) VALUES ({', '.join('?' * len(cols))})", tuple(cols.values()))
    con.commit()
    assert cur.lastrowid is not None  # an INSERT gives the row an id
    return int(cur.lastrowid)


def experiment(con: sqlite3.Connection, name: str, config: dict, version: str, host: str, now: str) -> tuple[int, bool]:
    """(id, resumed): the unfinished experiment of this configuration, or a new one."""
    text = json.dumps(config, sort_keys=True)
    h = hashlib.sha256(text.encode()).hexdigest()[:16]
    row = con.execute("SELECT id FROM experiments WHERE config_hash = ? AND finished IS NULL ORDER BY id DESC", (h,)).fetchone()
    if row:
        return int(row[0]), True
    cur = con.execute(
        "INSERT INTO experiments (name, config_hash, config, flbbinn_version, host, started) VALUES (?, ?, ?, ?, ?, ?)",
        (name, h, text, version, host, now),
    )
    con.commit()
    assert cur.lastrowid is not None  # an INSERT gives the row an id
    return int(cur.lastrowid), False


def finish(con: sqlite3.Connection, experiment: int) -> None:
    """Marks `experiment` finished now, commits and closes `con`."""
    con.execute("UPDATE experiments SET finished = ? WHERE id = ?", (datetime.now(timezone.utc).isoformat(timespec="seconds"), experiment))
    con.commit()
    con.close()


def report_experiment(con: sqlite3.Connection, db: str | Path, name: str, experiment: int | None) -> tuple[int, tuple]:
    """The experiment a report of benchmark `name` is of (`experiment`, else the latest
    finished one) and its (config, flbbinn_version, host, started, finished)."""
    if experiment is None:
        row = con.execute("SELECT id FROM experiments WHERE name = ? AND finished IS NOT NULL ORDER BY id DESC", (name,)).fetchone()
        if row is None:
            raise FlbbinnError(f"{db}: no finished {name} experiment")
        experiment = int(row[0])
    meta = con.execute("SELECT config, flbbinn_version, host, started, finished FROM experiments WHERE id = ?", (experiment,)).fetchone()
    if meta is None:
        raise FlbbinnError(f"{db}: no experiment {experiment}")
    return experiment, meta


def export_csv(db: str | Path, out: str | Path) -> list[Path]:
    """Every table as DIR/<table>.csv (header row first)."""
    out = Path(out)
    con = connect(db, write=False)
    out.mkdir(parents=True, exist_ok=True)
    files = []
    present = {r[0] for r in con.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
    # a database written before a table was added lacks it
    for t in (t for t in TABLES if t in present):
        cur = con.execute(f"SELECT * FROM {t}")
        f = out / f"{t}.csv"
        buf = io.StringIO(newline="")
        w = csv.writer(buf)
        w.writerow([d[0] for d in cur.description])
        w.writerows(cur.fetchall())
        # whole or not at all: a full disk leaves the old file, never an empty one
        atomic_write_bytes(f, buf.getvalue().encode())
        files.append(f)
    con.close()
    return files
