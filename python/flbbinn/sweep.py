"""`flbbinn sweep`: a grid of runs of one scenario (its values varied, its seed varied),
each run's parameters and metrics a row of an SQLite database, on a local process pool
or a Ray cluster.

A sweep file (YAML, schema ``flbbinn/sweep`` version 1)::

    schema: flbbinn/sweep
    version: 1
    base: ../scenarios/paper/static.yaml     # relative to the sweep file
    vary:                                     # dotted places in the scenario, values
      parameters.A: [8, 10, 12]
      features.th1: [2, 3]
    seeds: [0, 1]                             # the scenario's `seed`

makes 3 x 2 x 2 = 12 runs. A run is keyed by its values (``run_key``); each row is
committed when its run ends, so a killed sweep resumes where it stopped and never
writes a run twice. Runs are deterministic: the same sweep gives the same rows (timing
columns apart) whatever the executor.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import multiprocessing
import os
import signal
import sqlite3
import time
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Annotated, Any, Final, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from . import sim
from ._version import __version__
from ._yaml import read_yaml
from .errors import FlbbinnError, ScenarioError
from .scenario import build_scenario

SCHEMA: Final = "flbbinn/sweep"
VERSION = 1

#: what a row records of a run (the results document's totals), then its timings
METRICS = ("success", "rescued", "targets", "collisions", "stalls", "end_reason", "mission_time_s", "path_length_m", "neuron_updates")
TIMINGS = ("compute_time_s", "wall_time_s")

DDL = """
CREATE TABLE IF NOT EXISTS sweeps (
    hash TEXT PRIMARY KEY, spec TEXT NOT NULL, flbbinn_version TEXT NOT NULL, created TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS sweep_runs (
    sweep TEXT NOT NULL REFERENCES sweeps(hash),
    run_key TEXT NOT NULL,
    params TEXT NOT NULL,
    seed INTEGER NOT NULL,
    error TEXT,
    success INTEGER, rescued INTEGER, targets INTEGER, collisions INTEGER, stalls INTEGER, end_reason TEXT,
    mission_time_s REAL, path_length_m REAL, neuron_updates INTEGER,
    compute_time_s REAL, wall_time_s REAL,
    PRIMARY KEY (sweep, run_key)
);
"""


class SweepSpec(BaseModel):
    """A sweep file, checked with its places."""

    model_config = ConfigDict(extra="forbid", populate_by_name=True)
    schema_: Literal["flbbinn/sweep"] = Field(SCHEMA, alias="schema")
    version: Literal[1] = 1
    base: str
    vary: dict[str, Annotated[list[Any], Field(min_length=1)]] = {}
    seeds: Annotated[list[Annotated[int, Field(ge=0, lt=2**63)]], Field(min_length=1)] = [0]


class Sweep:
    """A loaded sweep: its spec, the base scenario's data and where relative paths start."""

    def __init__(self, spec: SweepSpec, base_data: dict, base_path: Path):
        self.spec, self.base_data, self.base_path = spec, base_data, base_path
        text = json.dumps({"spec": spec.model_dump(by_alias=True), "base": base_data}, sort_keys=True, default=str)
        self.hash = hashlib.sha256(text.encode()).hexdigest()[:16]

    def runs(self) -> Iterator[tuple[str, dict, int]]:
        """(run_key, values, seed) of every run, in a fixed order."""
        keys = list(self.spec.vary)
        for combo in itertools.product(*(self.spec.vary[k] for k in keys)):
            values = dict(zip(keys, combo))
            for seed in self.spec.seeds:
                yield json.dumps({"values": values, "seed": seed}, sort_keys=True), values, seed


def load(path: str | os.PathLike) -> Sweep:
    """Reads a sweep file and its base scenario; every run's scenario is validated
    before any runs (a value that makes one invalid is named with the run)."""
    path = Path(path)
    _, data, _ = read_yaml(path, ScenarioError)
    try:
        spec = SweepSpec.model_validate(data)
    except ValidationError as e:
        raise ScenarioError(f"{path}: " + "; ".join(f"{'.'.join(map(str, err['loc']))}: {err['msg']}" for err in e.errors())) from None
    base_path = (path.parent / spec.base).resolve()
    _, base, _ = read_yaml(base_path, ScenarioError)
    if not isinstance(base, dict):
        raise ScenarioError(f"{base_path}: not a scenario file")
    sw = Sweep(spec, base, base_path)
    for _key, values, seed in sw.runs():
        try:
            build_scenario(scenario_data(sw.base_data, values, seed), base_path)
        except FlbbinnError as e:
            raise ScenarioError(f"{path}: the run with {values}, seed {seed}: {e}") from None
    return sw


def scenario_data(base: dict, values: dict, seed: int) -> dict:
    """The base scenario's data `base` with `values` set at their dotted places and `seed`."""
    data = copy.deepcopy(base)
    for place, v in values.items():
        node: Any = data
        *parents, last = place.split(".")
        for p in parents:
            if isinstance(node, list):
                node = node[_index(place, p, node)]
            else:
                if not isinstance(node.get(p), (dict, list)):
                    node[p] = {}
                node = node[p]
        if isinstance(node, list):
            node[_index(place, last, node)] = v
        else:
            node[last] = v
    data["seed"] = seed
    return data


def _index(place: str, part: str, node: list) -> int:
    """A list index of a dotted place (``robots.0.speed_mps``)."""
    if not part.isdigit() or int(part) >= len(node):
        raise ScenarioError(f"vary: {place}: {part!r} is not an index of a list of {len(node)}")
    return int(part)


def run_one(base_data: dict, base_path: str, values: dict, seed: int) -> dict:
    """One run's row (in a worker): its metrics, or the typed error it raised."""
    row: dict[str, Any] = {"error": None}
    t0 = time.perf_counter()
    try:
        doc = sim.run(build_scenario(scenario_data(base_data, values, seed), Path(base_path)))
    except FlbbinnError as e:
        row["error"] = f"{type(e).__name__}: {e}"
        row["wall_time_s"] = time.perf_counter() - t0
        return row
    tot = doc["totals"]
    row |= {k: tot.get(k) for k in METRICS} | {k: tot.get(k) for k in TIMINGS}
    row["success"] = int(bool(row["success"]))
    return row


def _init_worker(threads: int) -> None:
    # each worker's field solves share the cores instead of each taking them all
    os.environ["RAYON_NUM_THREADS"] = str(threads)
    # Ctrl-C reaches the whole process group: the sweep's own process stops its
    # workers, which must not die half-way through a run meanwhile
    signal.signal(signal.SIGINT, signal.SIG_IGN)


#: the tables a sweep database holds (SQLite's own apart)
_TABLES = {"sweeps", "sweep_runs"}


class NotASweepDatabase(FlbbinnError):
    """A file given as the sweep database that is not one a sweep wrote."""


def connect(db: str | os.PathLike) -> sqlite3.Connection:
    """The sweep database (created when new). An existing file is opened only if it is
    one a sweep wrote (its tables and no others): no other SQLite file gains tables."""
    path = Path(db)
    if path.exists() and (not path.is_file() or path.stat().st_size > 0):
        if not path.is_file():
            raise NotASweepDatabase(f"{path}: not a regular file")
        try:
            con = sqlite3.connect(f"{path.resolve().as_uri()}?mode=rw", uri=True, timeout=10)
            tables = {r[0] for r in con.execute("SELECT name FROM sqlite_master WHERE type = 'table'")} - {"sqlite_sequence"}
        except sqlite3.DatabaseError as e:
            raise NotASweepDatabase(f"{path}: not a flbbinn sweep database ({e}); nothing was changed") from None
        if tables != _TABLES:
            con.close()
            have = ", ".join(sorted(tables)) or "none"
            raise NotASweepDatabase(f"{path}: not a flbbinn sweep database (its tables: {have}); nothing was changed")
        return con
    con = sqlite3.connect(path, timeout=60)
    con.executescript(DDL)
    return con


def _stop(pool: ProcessPoolExecutor) -> None:
    """Stops a pool at once: queued runs cancelled, running ones' workers terminated."""
    procs = list(getattr(pool, "_processes", {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        if p.is_alive():
            p.terminate()
    for p in procs:
        p.join(timeout=5)


def run(
    sw: Sweep,
    db: str | os.PathLike,
    jobs: int = 1,
    ray_address: str | None = None,
    progress: Callable[[int, int], object] | None = None,
    limit: int | None = None,
) -> dict:
    """Runs every run of `sw` not yet in `db` (at most `limit` of them), on `jobs` local
    processes or, with `ray_address` ("local" for a local cluster of `jobs` CPUs), on
    Ray; returns counts."""
    con = connect(db)
    con.execute(
        "INSERT OR IGNORE INTO sweeps VALUES (?, ?, ?, ?)",
        (sw.hash, json.dumps(sw.spec.model_dump(by_alias=True)), __version__, time.strftime("%Y-%m-%dT%H:%M:%S")),
    )
    con.commit()
    done = {k for (k,) in con.execute("SELECT run_key FROM sweep_runs WHERE sweep = ?", (sw.hash,))}
    todo = [(k, v, s) for k, v, s in sw.runs() if k not in done]
    if limit is not None:
        todo = todo[:limit]
    total = len(todo)

    def store(key: str, values: dict, seed: int, row: dict) -> None:
        cols = ["sweep", "run_key", "params", "seed", "error", *METRICS, *TIMINGS]
        vals = [sw.hash, key, json.dumps(values, sort_keys=True), seed, row.get("error"), *(row.get(k) for k in METRICS), *(row.get(k) for k in TIMINGS)]
        con.execute(f"INSERT OR IGNORE INTO sweep_runs ({', '.join(cols)}) VALUES ({', '.join('?' * len(cols))})", vals)
        con.commit()

    finished = 0
    if ray_address is not None:
        finished = _run_ray(sw, todo, ray_address, store, progress, total, jobs)
    elif jobs <= 1:
        for key, values, seed in todo:
            store(key, values, seed, run_one(sw.base_data, str(sw.base_path), values, seed))
            finished += 1
            if progress:
                progress(finished, total)
    else:
        threads = max(1, (os.cpu_count() or 1) // jobs)
        # spawned, not forked: a child forked after this process started the core's
        # thread pool would wait on threads it does not have
        ctx = multiprocessing.get_context("spawn")
        pool = ProcessPoolExecutor(max_workers=jobs, mp_context=ctx, initializer=_init_worker, initargs=(threads,))
        futures: dict = {}
        stored: set = set()
        try:
            futures = {pool.submit(run_one, sw.base_data, str(sw.base_path), v, s): (k, v, s) for k, v, s in todo}
            for f in as_completed(futures):
                key, values, seed = futures[f]
                store(key, values, seed, f.result())
                stored.add(key)
                finished += 1
                if progress:
                    progress(finished, total)
        except BaseException:
            # interrupted (Ctrl-C, SIGTERM): every run finished is kept, the rest stopped
            # at once; the sweep resumes where it stopped
            for f, (key, values, seed) in futures.items():
                if key not in stored and f.done() and not f.cancelled() and f.exception() is None:
                    store(key, values, seed, f.result())
            _stop(pool)
            con.close()
            raise
        pool.shutdown()
    n = con.execute("SELECT COUNT(*) FROM sweep_runs WHERE sweep = ?", (sw.hash,)).fetchone()[0]
    con.close()
    return {"sweep": sw.hash, "ran": finished, "rows": n, "runs": sum(1 for _ in sw.runs())}


def _run_ray(sw: Sweep, todo: list, address: str, store, progress, total: int, jobs: int) -> int:
    """The runs as Ray tasks (one CPU and one field thread each), stored as they finish.
    ``address="local"`` starts a local cluster of `jobs` CPUs (every core when `jobs`
    is 1) and stops it after; any other address joins that cluster."""
    try:
        import ray
    except ImportError:
        raise FlbbinnError("--ray needs Ray: pip install '.[ray]'") from None
    started = not ray.is_initialized()
    if address == "local":
        ray.init(num_cpus=jobs if jobs > 1 else None, include_dashboard=False, ignore_reinit_error=True, log_to_driver=False)
    else:
        ray.init(address=address, ignore_reinit_error=True, log_to_driver=False)
    try:
        remote = ray.remote(num_cpus=1, runtime_env={"env_vars": {"RAYON_NUM_THREADS": "1"}})(run_one)
        refs = {remote.remote(sw.base_data, str(sw.base_path), v, s): (k, v, s) for k, v, s in todo}
        finished = 0
        pending = list(refs)
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            key, values, seed = refs[ready[0]]
            store(key, values, seed, ray.get(ready[0]))
            finished += 1
            if progress:
                progress(finished, total)
    finally:
        if started:
            ray.shutdown()
    return finished


def rows(db: str | os.PathLike, sweep_hash: str) -> list[dict]:
    """The sweep's rows, by run key."""
    con = connect(db)
    cur = con.execute("SELECT * FROM sweep_runs WHERE sweep = ? ORDER BY run_key", (sweep_hash,))
    names = [d[0] for d in cur.description]
    out = [dict(zip(names, r)) for r in cur.fetchall()]
    con.close()
    return out


def summary(sw: Sweep, db: str | os.PathLike) -> list[dict]:
    """Per varied place and value: runs, successes and the mean of each numeric metric."""
    out = []
    all_rows = rows(db, sw.hash)
    places = dict(sw.spec.vary) or {"seed": list(sw.spec.seeds)}
    for place, values in places.items():
        # in the sweep file's order of values
        by: dict[str, list[dict]] = {json.dumps(v): [] for v in values}
        for r in all_rows:
            v = json.loads(r["params"]).get(place) if place != "seed" else r["seed"]
            by.setdefault(json.dumps(v), []).append(r)
        for v, rs in by.items():
            if not rs:
                continue
            ok = [r for r in rs if r["error"] is None]
            mean = {}
            for k in ("mission_time_s", "path_length_m", "collisions"):
                vals = [r[k] for r in ok if r[k] is not None]
                mean[k] = sum(vals) / len(vals) if vals else None
            out.append(
                {"place": place, "value": json.loads(v), "runs": len(rs), "success": sum(r["success"] or 0 for r in rs), "errors": len(rs) - len(ok)} | mean
            )
    return out
