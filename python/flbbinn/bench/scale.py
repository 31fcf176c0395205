"""``flbbinn bench scale``: what BINN's fields cost as maps, teams and targets grow.

Two parts, into the bench's results database (tables ``scale_solves`` and
``scale_runs``) and a report with tables and plots:

* **One steady field against one Dijkstra.** On seeded random-rectangle maps of each
  size, from the same free cell in the same run: the steady solve of the field (A = 10,
  at the learning missions' tolerance 1e-6 and at the simulator's 1e-12) against
  scipy's 8-connected Dijkstra (``scipy.sparse.csgraph.dijkstra``, the graph built
  beforehand and not timed), each the best of ``repeats`` runs.
* **Whole runs.** A rescue scenario per (map size, robots, targets, compute model,
  world): ``steady`` (every field solved to its steady state at the simulator's
  tolerance 1e-12, after each change of the world again, in place round the change
  where it can be), ``steady-1e-6`` (the same at the learning missions' tolerance, the
  order of neighbouring activities robots read) or ``budget`` (the paper's synchronous
  updates, 20 a second), in a static world or a dynamic one (moving discs and a sudden
  obstacle). Each run in a
  fresh process, so its peak memory is its own: the real-time factor (simulated /
  wall seconds), the wall time of a control period (median and 99th percentile, timed
  between the simulator's progress calls, which come once a period), the peak resident
  memory, and the bytes the fields held at most (from their allocation sizes) per cell
  and field.

The report fits cost ~ size^a targets^b over the static steady runs (least squares
in logs) and prints the exponents.
"""

from __future__ import annotations

import json
import math
import multiprocessing
import platform
import resource
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

from .. import _core, sim
from .._io import atomic_write_bytes, save_figure
from .._version import __version__
from ..errors import FlbbinnError
from ..featuremap import largest_region
from ..maps import planning_blocked
from ..plots import subplots
from ..scenario import GeneratorSpec, build_scenario, generate_rectangles
from . import db as bdb
from .adapters import BenchMap, Dijkstra8

ROBOT_RADIUS_M = 0.3
A = 10.0


@dataclass(frozen=True)
class Case:
    """One whole run: a map of `size` x `size` 1 m cells, `robots` robots and `targets`
    targets, the compute model and whether the world changes."""

    size: int
    robots: int
    targets: int
    compute: str  # a key of COMPUTE
    dynamic: bool

    @property
    def label(self) -> str:
        return f"{self.size}^2 {self.robots}r/{self.targets}t {self.compute}{' dynamic' if self.dynamic else ''}"


#: the compute models of the runs: each field solved to its steady state (after each
#: change of the world again, in place round the change where it can be) at the
#: simulator's tolerance 1e-12 or at the learning missions' 1e-6 (the order of
#: neighbouring activities robots read), or only where robots read it (our addition
#: `steady_where_read`, at 1e-12), or the paper's synchronous updates, 20 a second
COMPUTE = {
    "steady": {"steady": True},
    "steady-1e-6": {"steady": True, "steady_tolerance": 1e-6},
    # our addition: each field solved only down to where robots read it
    "steady-read": {"steady": True, "steady_where_read": True},
    "budget": {"updates_per_s": 20.0},
}

#: map sizes of the field-solve comparison
SOLVE_SIZES = (256, 512, 1024, 2048)
QUICK_SOLVE_SIZES = (64, 128)
CASES = (
    Case(256, 4, 16, "steady", False),
    Case(512, 8, 32, "steady", False),
    Case(1024, 16, 64, "steady", False),
    Case(1024, 32, 128, "steady", False),
    # our addition: the same runs with each field solved only where robots read it
    Case(256, 4, 16, "steady-read", False),
    Case(512, 8, 32, "steady-read", False),
    Case(1024, 16, 64, "steady-read", False),
    Case(1024, 32, 128, "steady-read", False),
    Case(256, 4, 16, "budget", False),
    # every change of the world brings the steady fields to it again
    Case(128, 4, 8, "steady", True),
    Case(256, 4, 16, "steady", True),
    Case(256, 4, 16, "steady-1e-6", True),
    Case(256, 4, 16, "budget", True),
    # our addition in a changing world: each field kept, or settled in place over the
    # neurons it knows, where the change can move what it knows
    Case(256, 4, 16, "steady-read", True),
    Case(512, 8, 32, "steady", True),
    Case(512, 8, 32, "steady-read", True),
    # the dynamic case; with whole fields it would take hours
    Case(1024, 32, 128, "steady-read", True),
)
QUICK_CASES = (
    Case(64, 2, 4, "steady", False),
    Case(128, 4, 8, "steady", False),
    Case(128, 4, 8, "steady-read", False),
    Case(64, 2, 4, "budget", False),
    Case(64, 2, 4, "steady", True),
)


def rectangles(size: int, seed: int) -> GeneratorSpec:
    """Seeded random rectangles, 2-16 cells a side, covering about a third of the map."""
    return GeneratorSpec(size=(size, size), count=int(0.3 * size * size / 81), min_side=2, max_side=16, seed=seed)


def scenario_data(case: Case, seed: int) -> dict:
    """The scenario of a case (as a scenario file holds it), fixed by `seed`."""
    gen = rectangles(case.size, seed)
    grid = generate_rectangles(gen, seed, 1.0, (0.0, 0.0))
    rng = np.random.default_rng(seed)
    cells = np.argwhere(largest_region(planning_blocked(grid, ROBOT_RADIUS_M), rng))
    pick = cells[rng.choice(len(cells), size=case.robots + case.targets, replace=False)]
    pts = [[float(i) + 0.5, float(j) + 0.5] for j, i in pick]
    data: dict = {
        "name": f"scale-{case.label}",
        "seed": seed,
        "map": {"generator": gen.model_dump(exclude={"kind"}) | {"size": [case.size, case.size]}},
        "robots": [{"start": p, "speed_mps": 1.0, "radius_m": ROBOT_RADIUS_M} for p in pts[: case.robots]],
        "targets": pts[case.robots :],
        "parameters": {"A": A},
        # long enough to cross the map a few times; a run that does not finish says so
        "time": {"control_period_s": 0.1, "max_time_s": float(4 * case.size)},
    }
    if case.compute not in COMPUTE:
        raise FlbbinnError(f"scale: compute {case.compute!r} is none of {sorted(COMPUTE)}")
    data["time"] |= COMPUTE[case.compute]
    if case.dynamic:
        # the discs' ends and the sudden obstacle well away from every robot and target
        clear = [
            c for c in cells[rng.choice(len(cells), size=min(len(cells), 400), replace=False)] if min(math.dist((c[1] + 0.5, c[0] + 0.5), p) for p in pts) > 4.0
        ]
        if len(clear) < 3:
            raise FlbbinnError(f"scale: no room for the moving and sudden obstacles on {case.label}")
        far = [[float(i) + 0.5, float(j) + 0.5] for j, i in clear[:3]]
        data["dynamic"] = {
            "moving_obstacles": [{"from": far[0], "to": far[1], "lambda_m2": 1.0, "speed_mps": 0.5, "start_s": 0.0}],
            "sudden_obstacles": [{"shapes": [{"rect": [[far[2][0] - 1.0, far[2][1] - 1.0], [far[2][0] + 1.0, far[2][1] + 1.0]]}], "at_s": 5.0}],
        }
    return data


def _peak_rss_mb() -> float:
    """This process's peak resident memory. On Linux from VmHWM, which starts afresh
    with the process's image: ru_maxrss keeps the parent's peak across fork and exec."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024
    except OSError:
        pass
    # ru_maxrss is in kilobytes on Linux, bytes on macOS
    r = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return r / (1 << 20) if platform.system() == "Darwin" else r / 1024


def run_case(case: Case, seed: int) -> dict:
    """Runs one case (call it in a fresh process: the peak memory is the process's)."""
    data = scenario_data(case, seed)
    t0 = time.perf_counter()
    sc = build_scenario(data)
    stamps: list[float] = []

    def tick(*_) -> bool:
        stamps.append(time.perf_counter())
        return True

    t1 = time.perf_counter()
    # called every control period: the time between two calls is one period's work
    tot = sim.simulate(sc, tick, progress_every_s=0.0)
    wall = time.perf_counter() - t1
    tot["rescued"] = sum(t["rescued_by"] is not None for t in tot["targets"])
    periods = np.diff(np.array(stamps)) if len(stamps) > 1 else np.array([])
    cells = case.size * case.size
    return {
        "success": int(bool(tot["success"])),
        "rescued": int(tot["rescued"]),
        "end_reason": tot["end_reason"],
        "simulated_s": float(tot["end_time_s"]),
        "wall_s": wall,
        # the fields' first solve (steady) or set-up, before the first period ends
        "setup_s": (stamps[0] - t1) if stamps else wall,
        "realtime_factor": float(tot["end_time_s"]) / wall if wall > 0 else math.inf,
        "period_median_s": float(np.median(periods)) if periods.size else None,
        "period_p99_s": float(np.percentile(periods, 99)) if periods.size else None,
        "periods": len(stamps),
        "peak_rss_mb": _peak_rss_mb(),
        "field_bytes_peak": int(tot["field_bytes_peak"]),
        "bytes_per_cell_per_field": tot["field_bytes_peak"] / (cells * case.targets),
        "build_s": t1 - t0,
    }


def solve_vs_dijkstra(size: int, seed: int, repeats: int) -> list[dict]:
    """The steady field from one free cell against scipy's Dijkstra8 from the same cell,
    best of `repeats` each, at both tolerances."""
    from scipy.sparse.csgraph import dijkstra

    blocked = generate_rectangles(rectangles(size, seed), seed, 1.0, (0.0, 0.0)).blocked
    region = largest_region(blocked, np.random.default_rng(seed))
    cells = np.argwhere(region)
    j, i = cells[np.random.default_rng(seed).integers(len(cells))]
    d8 = Dijkstra8()
    d8.prepare(BenchMap(f"rectangles-{size}", "generated", blocked, source=f"random rectangles, seed {seed}"), seed)
    src = int(j) * size + int(i)
    rows = []
    for tol in (1e-6, 1e-12):
        best_d, best_s, sweeps = math.inf, math.inf, 0
        for _ in range(repeats):
            t = time.perf_counter()
            dijkstra(d8.graph, indices=src)
            best_d = min(best_d, time.perf_counter() - t)
            f = _core.Field(np.ascontiguousarray(blocked), {"a": A, "seal_corners": True})
            f.set_targets([(int(i), int(j))])
            t = time.perf_counter()
            r = f.solve_steady(tol, 100_000)
            best_s = min(best_s, time.perf_counter() - t)
            sweeps = int(r["sweeps"])
            if not r["converged"]:
                raise FlbbinnError(f"scale: the steady solve on {size}^2 did not converge ({r})")
        rows.append({"size": size, "free_cells": int(len(cells)), "tolerance": tol, "steady_s": best_s, "sweeps": sweeps, "dijkstra_s": best_d})
    return rows


def bench_scale(
    db: str | Path,
    quick: bool = False,
    seed: int = 0,
    repeats: int = 3,
    solve_sizes: tuple[int, ...] | None = None,
    cases: tuple[Case, ...] | None = None,
    progress: Callable[[int, int, str], object] | None = None,
) -> int:
    """Runs the scale benchmark into `db`; returns the experiment id."""
    solve_sizes = solve_sizes or (QUICK_SOLVE_SIZES if quick else SOLVE_SIZES)
    cases = cases or (QUICK_CASES if quick else CASES)
    config = {
        "kind": "scale",
        "quick": quick,
        "seed": seed,
        "repeats": repeats,
        "solve_sizes": list(solve_sizes),
        "cases": [asdict(c) for c in cases],
        "A": A,
    }
    con = bdb.connect(db)
    now = datetime.now(timezone.utc).isoformat(timespec="seconds")
    exp, _ = bdb.experiment(con, "scale", config, __version__, platform.node(), now)
    done_solves = {(r[0], r[1]) for r in con.execute("SELECT size, tolerance FROM scale_solves WHERE experiment_id = ?", (exp,))}
    done_runs = {tuple(r) for r in con.execute("SELECT size, robots, targets, compute, dynamic FROM scale_runs WHERE experiment_id = ?", (exp,))}
    total = len(solve_sizes) + len(cases)
    step = 0
    for size in solve_sizes:
        step += 1
        if progress:
            progress(step - 1, total, f"field {size}^2")
        if all((size, tol) in done_solves for tol in (1e-6, 1e-12)):
            continue
        for row in solve_vs_dijkstra(size, seed, repeats):
            con.execute(
                "INSERT OR REPLACE INTO scale_solves VALUES (?, ?, ?, ?, ?, ?, ?)",
                (exp, row["size"], row["free_cells"], row["tolerance"], row["steady_s"], row["sweeps"], row["dijkstra_s"]),
            )
        con.commit()
    ctx = multiprocessing.get_context("spawn")
    for case in cases:
        step += 1
        if progress:
            progress(step - 1, total, case.label)
        key = (case.size, case.robots, case.targets, case.compute, int(case.dynamic))
        if key in done_runs:
            continue
        # a fresh process a run: its peak memory is the run's own
        with ProcessPoolExecutor(max_workers=1, mp_context=ctx) as pool:
            r = pool.submit(run_case, case, seed).result()
        con.execute(
            "INSERT OR REPLACE INTO scale_runs VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
            (
                exp,
                *key,
                r["success"],
                r["rescued"],
                r["end_reason"],
                r["simulated_s"],
                r["wall_s"],
                r["setup_s"],
                r["realtime_factor"],
                r["period_median_s"],
                r["period_p99_s"],
                r["periods"],
                r["peak_rss_mb"],
                r["field_bytes_peak"],
                r["bytes_per_cell_per_field"],
            ),
        )
        con.commit()
    bdb.finish(con, exp)
    if progress:
        progress(total, total, "done")
    return exp


def fit_exponents(rows: list[dict]) -> dict | None:
    """Least squares of log wall = c + a log(size^2) + b log(targets) over `rows`."""
    if len(rows) < 3:
        return None
    x = np.array([[1.0, math.log(r["size"] ** 2), math.log(r["targets"])] for r in rows])
    y = np.array([math.log(r["wall_s"]) for r in rows])
    coef, *_ = np.linalg.lstsq(x, y, rcond=None)
    return {"cells": float(coef[1]), "targets": float(coef[2])}


def report(db: str | Path, out_dir: str | Path, experiment: int | None = None) -> Path:
    """README.md and plots of one scale experiment (default: the latest finished)."""
    out_dir = Path(out_dir)
    con = bdb.connect(db, write=False)
    experiment, meta = bdb.report_experiment(con, db, "scale", experiment)
    con.row_factory = lambda cur, r: {d[0]: v for d, v in zip(cur.description, r)}
    solves = con.execute("SELECT * FROM scale_solves WHERE experiment_id = ? ORDER BY size, tolerance DESC", (experiment,)).fetchall()
    runs = con.execute("SELECT * FROM scale_runs WHERE experiment_id = ? ORDER BY compute, dynamic, size, targets", (experiment,)).fetchall()
    con.close()
    out_dir.mkdir(parents=True, exist_ok=True)
    lines = [
        "# Scale benchmark",
        "",
        f"Experiment {experiment} (`flbbinn bench scale`), flbbinn {meta[1]}, host {meta[2]}, {meta[3]} to {meta[4]}. "
        f"Configuration: `{json.dumps(json.loads(meta[0]), sort_keys=True)}`.",
        "",
        "Maps are seeded random rectangles (2-16 cells a side, about a third of the map), 1 m cells, A = 10, our kernel "
        "(sealed corners). Regenerate with `flbbinn bench scale --db bench.sqlite --out docs/benchmarks/scale`.",
        "",
        "## One steady field against one Dijkstra",
        "",
        "From the same free cell in the same run, best of the configured repeats each: the field's steady solve "
        "(`Field.solve_steady`, one thread) and scipy's 8-connected Dijkstra (`scipy.sparse.csgraph.dijkstra`, "
        "its graph built beforehand, not timed).",
        "",
        "| map | free cells | tolerance | steady solve (s) | sweeps | Dijkstra8 (s) | steady / Dijkstra |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for s in solves:
        lines.append(
            f"| {s['size']}² | {s['free_cells']} | {s['tolerance']:.0e} | {s['steady_s']:.3f} | {s['sweeps']} | {s['dijkstra_s']:.3f} | "
            f"{s['steady_s'] / s['dijkstra_s']:.1f}× |"
        )
    lines += [
        "",
        "## Whole runs",
        "",
        "Each run in a fresh process. Real-time factor = simulated seconds / wall seconds of the run; a period is the "
        "wall time between two of the simulator's progress calls (one a control period of 0.1 s), the fields' first "
        "solve apart (`setup`); peak RSS is the process's; field bytes are the most the targets' fields held at once, "
        "from their allocation sizes, per cell and field. Compute: `steady` the paper's fields solved to their steady "
        "state over the whole map (tolerance 1e-12; `steady-1e-6` at 1e-6), `steady-read` the same solved only down to "
        "where robots read them (our addition `steady_where_read`, 1e-12: the same runs, event for event), `budget` "
        "the paper's synchronous updates, 20 a second.",
        "",
        "| map | robots | targets | compute | world | rescued | end | simulated s | wall s | setup s | real-time factor "
        "| period median (ms) | period p99 (ms) | peak RSS (MB) | field B / cell / field |",
        "|---|---:|---:|---|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in runs:
        med = "" if r["period_median_s"] is None else f"{1000 * r['period_median_s']:.2f}"
        p99 = "" if r["period_p99_s"] is None else f"{1000 * r['period_p99_s']:.2f}"
        lines.append(
            f"| {r['size']}² | {r['robots']} | {r['targets']} | {r['compute']} | {'dynamic' if r['dynamic'] else 'static'} | "
            f"{r['rescued']}/{r['targets']} | {r['end_reason']} | {r['simulated_s']:.1f} | {r['wall_s']:.2f} | {r['setup_s']:.2f} | "
            f"{r['realtime_factor']:.1f} | {med} | {p99} | {r['peak_rss_mb']:.0f} | {r['bytes_per_cell_per_field']:.2f} |"
        )
    fit = fit_exponents([r for r in runs if r["compute"] == "steady" and not r["dynamic"]])
    if fit:
        lines += [
            "",
            f"Fit over the static steady runs: wall time ~ cells^{fit['cells']:.2f} × targets^{fit['targets']:.2f} "
            "(least squares in logs; the runs vary both at once, so read the exponents as rough).",
        ]
    png = out_dir / "scale.png"
    _plot(solves, runs, png)
    lines += ["", "![cost against map size and targets](scale.png)", ""]
    path = out_dir / "README.md"
    atomic_write_bytes(path, "\n".join(lines).encode())
    return path


def _plot(solves: list[dict], runs: list[dict], path: Path) -> None:
    fig, (a0, a1) = subplots(1, 2, figsize=(11, 4.2))
    for tol, mark in ((1e-6, "o-"), (1e-12, "s-")):
        rows = [s for s in solves if s["tolerance"] == tol]
        if rows:
            a0.plot([r["size"] ** 2 for r in rows], [r["steady_s"] for r in rows], mark, label=f"steady solve, tol {tol:.0e}")
    rows = [s for s in solves if s["tolerance"] == 1e-6]
    if rows:
        a0.plot([r["size"] ** 2 for r in rows], [r["dijkstra_s"] for r in rows], "k^--", label="scipy Dijkstra8")
    a0.set(xscale="log", yscale="log", xlabel="map cells", ylabel="seconds (one field)", title="One steady field vs one Dijkstra")
    a0.legend(fontsize=8)
    for (compute, dyn), mark in (
        (("steady", 0), "o-"),
        (("steady-read", 0), "^-"),
        (("budget", 0), "s-"),
        (("steady", 1), "o:"),
        (("steady-1e-6", 1), "d:"),
        (("budget", 1), "s:"),
        (("steady-read", 1), "^:"),
    ):
        rows = [r for r in runs if r["compute"] == compute and r["dynamic"] == dyn]
        if rows:
            a1.plot(
                [r["size"] ** 2 * r["targets"] for r in rows],
                [r["wall_s"] for r in rows],
                mark,
                label=f"{compute}{' (ours: solved where read)' if compute == 'steady-read' else ''}, {'dynamic' if dyn else 'static'}",
            )
    a1.set(xscale="log", yscale="log", xlabel="map cells x targets", ylabel="wall seconds (whole run)", title="Whole runs")
    a1.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
