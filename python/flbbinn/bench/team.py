"""``flbbinn bench team``: how well the team does its job, and dense teams without deadlock.

Two parts, into the bench's results database (tables ``team_runs`` and ``dense_runs``)
and a report with tables and figures:

* **Rescue against strong task allocation.** On each MAPF map, seeded random robots and
  targets in the largest free region (robots 0.3 m, 1 m/s, steady fields), the same
  instance run in the same simulator under the same motion and collision rules with
  four allocations: the paper's activity comparison (equations (9)-(11)), the sequential
  single-item auction (MiniMax bids), and OR-Tools' vehicle routing for the least
  makespan and for the least total distance (``flbbinn.allocation``), its sequences
  executed by the robots. Per run: the makespan (the last rescue), its lower bound
  (``allocation.makespan_lower_bound``), the distance driven, idle time, reassignments,
  collisions and compute time; the report divides each makespan by the best any
  method reached on that instance.
* **Dense teams.** A MAPF benchmark instance as a rescue: k robots at the first k starts
  of the map's ``-random-1.scen``, each given the goal of its own agent (``assignment:
  routes``), so robots cross the map in both directions through one-cell corridors and
  doors, head-on. Each deadlock rule (``reassign``, ``swap``, ``yield``, ``off``) on the same
  instance: the share of reachable targets rescued, collisions, deadlocks found and
  how each ended, livelocks found and resolved, the longest a robot waited on another,
  the makespan. With steady fields, and again with fields stepped by a compute budget
  (the paper's model, where the other robots are inhibitory inputs of a field) under
  ``reassign`` and ``off``.
"""

from __future__ import annotations

import collections
import json
import math
import platform
import time
from collections.abc import Callable
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

from .. import mapf, sim
from .._io import atomic_write_bytes, save_figure
from .._version import __version__
from ..allocation import routing_available
from ..errors import FlbbinnError
from ..featuremap import largest_region
from ..maps import load_map, planning_blocked
from ..plots import subplots
from ..scenario import build_scenario
from . import db as bdb

ROBOT_RADIUS_M = 0.3
#: the MAPF maps (``movingai/NAME.map`` with ``NAME-random-1.scen``)
MAPS = ("warehouse-10-20-10-2-1", "room-32-32-4", "maze-32-32-2", "random-32-32-20")
QUICK_MAPS = ("room-32-32-4", "random-32-32-20")
SIZES = ((2, 4), (4, 16), (8, 32), (16, 64), (32, 128), (64, 256))
QUICK_SIZES = ((2, 4), (4, 8))
DENSE_ROBOTS = (16, 32, 64, 128)
QUICK_DENSE_ROBOTS = (8, 16)
RULES = ("reassign", "swap", "yield", "off")
#: fields of the dense runs: steady under every rule; stepped by a compute budget under
#: these rules, without breakdowns, up to BUDGET_ROBOTS robots
BUDGET_RULES = ("reassign", "off")
BUDGET_ROBOTS = 64
#: (method, objective) of the allocations compared
METHODS = (("activity", None), ("auction", None), ("routing", "makespan"), ("routing", "distance"))


def method_name(method: str, objective: str | None) -> str:
    return f"routing-{objective}" if method == "routing" else method


def team_scenario(map_path: Path, robots: int, targets: int, seed: int, method: str, objective: str | None, time_limit_s: float, solution_limit: int) -> dict:
    """One instance (seeded robots and targets in the map's largest free region) under
    one allocation, as a scenario file holds it."""
    grid = load_map(map_path)
    rng = np.random.default_rng(seed)
    cells = np.argwhere(largest_region(planning_blocked(grid, ROBOT_RADIUS_M), rng))
    if len(cells) < robots + targets:
        raise FlbbinnError(f"{map_path}: {len(cells)} free cells for {robots} robots and {targets} targets")
    pick = cells[rng.choice(len(cells), size=robots + targets, replace=False)]
    pts = [[int(i), int(j)] for j, i in pick]
    assignment: dict = {"method": method}
    if method == "routing":
        assignment |= {"objective": objective, "time_limit_s": time_limit_s, "solution_limit": solution_limit}
    return {
        "schema": "flbbinn/scenario",
        "version": 1,
        "name": f"team-{map_path.stem}-{robots}r{targets}t-{seed}-{method_name(method, objective)}",
        "seed": seed,
        "coordinates": "cell",
        "map": {"file": str(map_path.resolve())},
        "robots": [{"start": p, "radius_m": ROBOT_RADIUS_M, "speed_mps": 1.0} for p in pts[:robots]],
        "targets": pts[robots:],
        "time": {"control_period_s": 0.1, "steady": True, "max_time_s": float(20 * (grid.width + grid.height))},
        "assignment": assignment,
    }


#: robots of a dense instance that break down (the first of them, at BREAKDOWN_AT_S,
#: wherever they are then: in an aisle or a door, most of them)
BREAKDOWNS = (0, 4)
BREAKDOWN_AT_S = 10.0


def dense_scenario(maps_dir: Path, name: str, robots: int, rule: str, breakdowns: int = 0, fields: str = "steady") -> dict:
    """The dense instance of `name` with `robots` robots under deadlock rule `rule`, the
    first `breakdowns` of them breaking down at BREAKDOWN_AT_S; `fields` ``steady`` or
    ``budget`` (the scenario's default compute budget)."""
    movingai = maps_dir / "movingai"
    out = movingai / f"{name}-dense.yaml"  # the map is named relative to it (never written)
    data = mapf.rescue_scenario(movingai / f"{name}.map", movingai / f"{name}-random-1.scen", robots, None, out, radius_m=ROBOT_RADIUS_M)
    data["map"] = {"file": str((movingai / f"{name}.map").resolve())}
    data["assignment"] = {"method": "routes", "routes": [[i] for i in range(robots)]}
    data["deadlock_rule"] = rule
    for r in data["robots"][:breakdowns]:
        r["fail_at_s"] = BREAKDOWN_AT_S
    if fields == "budget":
        data["time"].pop("steady")
    return data


def team_row(doc: dict) -> dict:
    """A team run's row from its results document."""
    t, a = doc["totals"], doc["assignment"]
    assigned = [e["target"] for e in doc["events"] if e["kind"] == "assigned"]
    routing = a.get("routing") or {}
    return {
        "success": int(bool(t["success"])),
        "rescued": t["rescued"],
        "makespan_s": t["mission_time_s"] if t["rescued"] == t["targets"] else None,
        "lower_bound_s": a["makespan_lower_bound_s"],
        "distance_m": t["path_length_m"],
        "idle_s": t["idle_time_s"],
        "reassignments": len(assigned) - len(set(assigned)),
        "collisions": t["collisions"],
        "allocation_s": routing.get("solve_s", 0.0),
        "compute_s": t["compute_time_s"],
        "routing_value": routing.get("value"),
        "routing_stopped_by": routing.get("stopped_by"),
    }


def dense_row(doc: dict, wall_s: float) -> dict:
    """A dense run's row from its results document."""
    t = doc["totals"]
    how = collections.Counter(d["resolution"] for d in doc["deadlocks"])
    unreachable = sum(x["unrescued"] == "unreachable" for x in doc["targets"])
    moving = t["collisions"] - t["collisions_broken_down"]
    return {
        "success": int(bool(t["success"])),
        "rescued": t["rescued"],
        "targets": t["targets"],
        "reachable": t["targets"] - unreachable,
        "collisions": moving,
        "deadlocks": t["deadlocks"],
        "resolved": t["deadlocks_resolved"],
        "reassigned": how["reassigned"],
        "swapped": how["swapped"],
        "yielded": how["yielded"],
        "gave_back": how["gave_back"],
        "stalls": t["stalls"],
        "livelocks": t["livelocks"],
        "livelocks_resolved": t["livelocks_resolved"],
        "longest_wait_s": t["longest_wait_s"],
        "makespan_s": t["mission_time_s"] if t["rescued"] == t["targets"] else None,
        "distance_m": t["path_length_m"],
        "wall_s": wall_s,
    }


def check_maps(maps_dir: Path, quick: bool = False) -> tuple[str, ...]:
    """The benchmark's maps, each checked to be in `maps_dir` with its scen file."""
    maps = QUICK_MAPS if quick else MAPS
    for name in maps:
        for suffix in (".map", "-random-1.scen"):
            if not (maps_dir / "movingai" / f"{name}{suffix}").is_file():
                raise FlbbinnError(f"{maps_dir / 'movingai' / (name + suffix)}: a map of the team benchmark is missing (--maps)")
    return maps


def bench_team(
    db: str | Path,
    maps_dir: Path,
    quick: bool = False,
    seed: int = 0,
    instances: int | None = None,
    time_limit_s: float | None = None,
    progress: Callable[[int, int, str], object] | None = None,
) -> int:
    """Runs the team benchmark into `db`; returns the experiment id."""
    maps = check_maps(maps_dir, quick)
    sizes = QUICK_SIZES if quick else SIZES
    dense_robots = QUICK_DENSE_ROBOTS if quick else DENSE_ROBOTS
    instances = instances or (1 if quick else 2)
    time_limit_s = time_limit_s or (2.0 if quick else 5.0)
    solution_limit = 20 if quick else 100
    why_not = routing_available()
    methods = [m for m in METHODS if m[0] != "routing" or why_not is None]
    config = {
        "kind": "team",
        "quick": quick,
        "seed": seed,
        "maps": list(maps),
        "sizes": [list(s) for s in sizes],
        "instances": instances,
        "methods": [method_name(*m) for m in methods],
        "routing": {"time_limit_s": time_limit_s, "solution_limit": solution_limit},
        "dense_robots": list(dense_robots),
        "breakdowns": list(BREAKDOWNS),
        "breakdown_at_s": BREAKDOWN_AT_S,
        "rules": list(RULES),
        "budget": {"rules": list(BUDGET_RULES), "robots": [k for k in dense_robots if k <= BUDGET_ROBOTS]},
    }
    con = bdb.connect(db)
    now = datetime.now(timezone.utc).isoformat(timespec="seconds")
    exp, _ = bdb.experiment(con, "team", config, __version__, platform.node(), now)
    if why_not is not None:
        con.execute("INSERT OR IGNORE INTO skipped VALUES (?, ?, ?)", (exp, "routing", why_not))
    done_team = {tuple(r) for r in con.execute("SELECT map, robots, targets, instance, method FROM team_runs WHERE experiment_id = ?", (exp,))}
    done_dense = {tuple(r) for r in con.execute("SELECT map, robots, breakdowns, rule, fields FROM dense_runs WHERE experiment_id = ?", (exp,))}
    dense_cases = [(name, k, b, rule, "steady") for name in maps for k in dense_robots for b in BREAKDOWNS for rule in RULES]
    dense_cases += [(name, k, 0, rule, "budget") for name in maps for k in dense_robots if k <= BUDGET_ROBOTS for rule in BUDGET_RULES]
    total = len(maps) * len(sizes) * instances * len(methods) + len(dense_cases)
    step = 0
    for name in maps:
        map_path = maps_dir / "movingai" / f"{name}.map"
        for robots, targets in sizes:
            for inst in range(instances):
                for method, objective in methods:
                    step += 1
                    label = method_name(method, objective)
                    if progress:
                        progress(step - 1, total, f"{name} {robots}r/{targets}t #{inst} {label}")
                    if (name, robots, targets, inst, label) in done_team:
                        continue
                    data = team_scenario(map_path, robots, targets, seed + inst, method, objective, time_limit_s, solution_limit)
                    r = team_row(sim.run(build_scenario(data)))
                    con.execute(
                        "INSERT OR REPLACE INTO team_runs VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                        (exp, name, robots, targets, inst, label, *r.values()),
                    )
                    con.commit()
    for name, k, b, rule, fields in dense_cases:
        step += 1
        if progress:
            progress(step - 1, total, f"dense {name} {k} robots{f' ({b} break down)' if b else ''}, {rule}, {fields} fields")
        if (name, k, b, rule, fields) in done_dense:
            continue
        t0 = time.perf_counter()
        doc = sim.run(build_scenario(dense_scenario(maps_dir, name, k, rule, b, fields)))
        r = {"map": name, "robots": k, "breakdowns": b, "rule": rule, "fields": fields, **dense_row(doc, time.perf_counter() - t0)}
        con.execute(f"INSERT OR REPLACE INTO dense_runs (experiment_id, {', '.join(r)}) VALUES (?{', ?' * len(r)})", (exp, *r.values()))
        con.commit()
    bdb.finish(con, exp)
    if progress:
        progress(total, total, "done")
    return exp


def _fmt(v: float | None, digits: int = 1) -> str:
    return "—" if v is None else f"{v:.{digits}f}"


def report(db: str | Path, out_dir: str | Path, experiment: int | None = None) -> Path:
    """README.md and figures of one team experiment (default: the latest finished)."""
    out_dir = Path(out_dir)
    con = bdb.connect(db, write=False)
    experiment, meta = bdb.report_experiment(con, db, "team", experiment)
    skipped = con.execute("SELECT planner, reason FROM skipped WHERE experiment_id = ?", (experiment,)).fetchall()
    con.row_factory = lambda cur, r: {d[0]: v for d, v in zip(cur.description, r)}
    team = con.execute("SELECT * FROM team_runs WHERE experiment_id = ? ORDER BY map, robots, targets, instance, method", (experiment,)).fetchall()
    dense = con.execute("SELECT * FROM dense_runs WHERE experiment_id = ? ORDER BY map, breakdowns, robots, rule", (experiment,)).fetchall()
    for r in dense:
        r.setdefault("fields", "steady")  # a file the migration has not touched (opened read-only)
    steady = [r for r in dense if r["fields"] == "steady"]
    budget = [r for r in dense if r["fields"] == "budget"]
    con.close()
    config = json.loads(meta[0])
    methods = config["methods"]
    out_dir.mkdir(parents=True, exist_ok=True)
    # the best makespan any method reached on each instance
    best: dict[tuple, float] = {}
    for r in team:
        key = (r["map"], r["robots"], r["targets"], r["instance"])
        if r["makespan_s"] is not None:
            best[key] = min(best.get(key, math.inf), r["makespan_s"])
    lines = [
        "# Team benchmark",
        "",
        f"Experiment {experiment} (`flbbinn bench team`), flbbinn {meta[1]}, host {meta[2]}, {meta[3]} to {meta[4]}. "
        f"Configuration: `{json.dumps(config, sort_keys=True)}`.",
        "",
        "Regenerate with `flbbinn bench team --db bench.sqlite --out docs/benchmarks/team`. Robots of radius 0.3 m at 1 m/s on "
        "the MAPF maps' 1 m cells, steady fields, control period 0.1 s, every method in the same simulator under the same "
        "motion and collision rules. A robot rescues any target whose cell centre it stands on, on its way or not.",
        "",
    ]
    if skipped:
        lines += [f"Skipped: {p} ({why})." for p, why in skipped] + [""]
    lines += [
        "## Rescue against strong task allocation",
        "",
        "Makespan: the time of the last rescue (— where a run did not rescue all). ÷ best: the makespan over the best any "
        "method reached on that instance. Lower bound: no team can rescue every target before the nearest robot could "
        "reach the farthest of them alone (`allocation.makespan_lower_bound`). Routing: OR-Tools on the 8-connected path "
        f"distances, guided local search until {config['routing']['solution_limit']} solutions or "
        f"{config['routing']['time_limit_s']} s; its compute time is in *alloc s*.",
        "",
        "| map | robots | targets | # | method | rescued | makespan s | ÷ best | lower bound s | distance m | idle s | reassigned | collisions | alloc s | sim compute s |",
        "|---|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in team:
        b = best.get((r["map"], r["robots"], r["targets"], r["instance"]))
        ratio = r["makespan_s"] / b if r["makespan_s"] is not None and b else None
        lines.append(
            f"| {r['map']} | {r['robots']} | {r['targets']} | {r['instance']} | {r['method']} | {r['rescued']}/{r['targets']} | "
            f"{_fmt(r['makespan_s'])} | {_fmt(ratio, 2)} | {_fmt(r['lower_bound_s'])} | {r['distance_m']:.0f} | {r['idle_s']:.0f} | "
            f"{r['reassignments']} | {r['collisions']} | {r['allocation_s']:.2f} | {r['compute_s']:.2f} |"
        )
    lines += [
        "",
        "### Each method's makespan ÷ the best known",
        "",
        "| method | instances | all rescued | median | worst | worst on | ÷ lower bound (median) |",
        "|---|---:|---:|---:|---:|---|---:|",
    ]
    for m in methods:
        rows = [r for r in team if r["method"] == m]
        ratios = []
        for r in rows:
            b = best.get((r["map"], r["robots"], r["targets"], r["instance"]))
            if r["makespan_s"] is not None and b:
                ratios.append((r["makespan_s"] / b, f"{r['map']} {r['robots']}r/{r['targets']}t #{r['instance']}", r["makespan_s"] / r["lower_bound_s"]))
        if not rows:
            continue
        worst = max(ratios) if ratios else None
        lines.append(
            f"| {m} | {len(rows)} | {sum(r['rescued'] == r['targets'] for r in rows)} | {_fmt(float(np.median([x[0] for x in ratios])) if ratios else None, 2)} | "
            f"{_fmt(worst[0] if worst else None, 2)} | {worst[1] if worst else '—'} | {_fmt(float(np.median([x[2] for x in ratios])) if ratios else None, 2)} |"
        )
    by = {m: [r for r in team if r["method"] == m] for m in methods}
    if by.get("activity") and all(r["makespan_s"] is not None for r in by["activity"]):
        # the activity comparison against the others, over the largest team size
        big = max(r["robots"] for r in team)
        dist = {m: float(np.mean([r["distance_m"] for r in rows if r["robots"] == big])) for m, rows in by.items() if rows}
        span = {
            m: float(np.mean([r["makespan_s"] for r in rows if r["robots"] == big and r["makespan_s"] is not None] or [np.nan]))
            for m, rows in by.items()
            if rows
        }
        lines += [
            "",
            f"Where the activity comparison is worse, and why: it gives every target to the robot with the highest activity in "
            f"its field, the nearest by path, whatever that robot already holds. With {big} robots it drives "
            + ", ".join(f"{dist[m]:.0f} m ({m})" for m in dist)
            + " on average, near the least, but its makespan is "
            + ", ".join(f"{span[m]:.1f} s ({m})" for m in span)
            + ": a robot near a cluster of targets takes them all in turn while others stand idle (see the idle column). "
            "The auction's bids include each robot's commitments, and the routing solver balances the latest robot's time.",
        ]
    lines += [
        "",
        "![makespan against team size](team.png)",
        "",
        "## Dense teams: head-on traffic",
        "",
        "k robots at the first k starts of the map's `-random-1.scen`, each given its own agent's goal (`assignment: routes`): "
        "robots cross in both directions through one-cell corridors and doors. Deadlock rules: `reassign` (the default: "
        "the waiting robots give their targets back at once and the auction gives them again), `swap` (targets swapped, "
        "TSWAP's rule, else a robot yields), `yield` (a robot steps into a side cell), `off` (found and "
        "reported only; the stall timeout of 5 s gives a target back). Deadlocks are found after a robot waited 1 s on "
        "another. *Broken*: the first robots break down at "
        f"{config.get('breakdown_at_s', BREAKDOWN_AT_S):g} s wherever they are (an aisle or a door, most of them), obstacles from then on; "
        "their targets go to others. *Reachable*: targets not cut off for good (a wreck may close a dead end). "
        "*Collisions*: of robots that could move. *Gave back*: ended by the stall timeout. *Livelocks*: found / resolved; "
        "a robot that spent 10 s of a pursuit moving back over cells it had been in on it (`sim/livelock.rs`) gives its "
        "target back under every rule but `off`, which only reports.",
        "",
    ]
    header = [
        "| map | robots | broken | rule | rescued / reachable | collisions | deadlocks | resolved | reassigned | swapped | yielded | gave back | stalls | livelocks | longest wait s | makespan s | distance m | wall s |",
        "|---|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]

    def dense_line(r: dict) -> str:
        ll = "—" if r["livelocks"] is None else f"{r['livelocks']}/{r['livelocks_resolved']}"
        return (
            f"| {r['map']} | {r['robots']} | {r['breakdowns']} | {r['rule']} | {r['rescued']}/{r['reachable']} | {r['collisions']} | {r['deadlocks']} | {r['resolved']} | "
            f"{r['reassigned']} | {r['swapped']} | {r['yielded']} | {r['gave_back']} | {r['stalls']} | {ll} | {r['longest_wait_s']:.1f} | {_fmt(r['makespan_s'])} | "
            f"{r['distance_m']:.0f} | {r['wall_s']:.1f} |"
        )

    lines += ["### Steady fields", "", *header, *(dense_line(r) for r in steady)]
    lines += ["", "![dense teams: longest wait and makespan by deadlock rule](dense.png)", ""]
    if budget:
        lines += [
            "### Fields stepped by a compute budget",
            "",
            "The same instances with the scenario's default compute budget instead of steady fields: the paper's model, "
            "where every robot but a target's pursuer is an inhibitory input of that target's field. A robot standing in a "
            "one-cell door then holds the target's activity back from the robots behind it: they see none, or a maximum "
            "where they stand, and are counted as waiting on that robot (`sim/deadlock.rs`). Fields that change as robots "
            "move also send robots back and forth between two ways: the livelocks.",
            "",
            *header,
            *(dense_line(r) for r in budget),
            "",
        ]
    _plot_team(team, methods, out_dir / "team.png")
    _plot_dense(steady, out_dir / "dense.png")
    path = out_dir / "README.md"
    atomic_write_bytes(path, "\n".join(lines).encode())
    return path


def _plot_team(team: list[dict], methods: list[str], path: Path) -> None:
    maps = sorted({r["map"] for r in team})
    fig, axes = subplots(1, max(1, len(maps)), figsize=(4.2 * max(1, len(maps)), 3.8), squeeze=False)
    for ax, name in zip(axes[0], maps):
        rows = [r for r in team if r["map"] == name]
        sizes = sorted({r["robots"] for r in rows})
        for m, mark in zip(methods, ("o-", "s-", "^-", "v-")):
            ys = [np.mean([r["makespan_s"] for r in rows if r["method"] == m and r["robots"] == k and r["makespan_s"] is not None] or [np.nan]) for k in sizes]
            ax.plot(sizes, ys, mark, label=m)
        lb = [np.mean([r["lower_bound_s"] for r in rows if r["robots"] == k]) for k in sizes]
        ax.plot(sizes, lb, "k--", label="lower bound")
        targets = {r["robots"]: r["targets"] for r in rows}
        ax.set_xscale("log", base=2)
        ax.set(xlabel="robots (targets " + ", ".join(str(targets[k]) for k in sizes) + ")", ylabel="makespan s", title=name, ylim=(0, None))
        ax.minorticks_off()
        ax.set_xticks(sizes, [str(k) for k in sizes])
    axes[0][0].legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)


def _plot_dense(dense: list[dict], path: Path) -> None:
    maps = sorted({r["map"] for r in dense})
    fig, (a0, a1) = subplots(1, 2, figsize=(13, 3.9))
    styles = {"reassign": "D-", "swap": "o--", "yield": "s-.", "off": "^:"}
    colours = dict(zip(maps, ("C0", "C1", "C2", "C3", "C4")))
    for name in maps:
        for rule, st in styles.items():
            rows = [r for r in dense if r["map"] == name and r["rule"] == rule and r["breakdowns"] == 0]
            if rows:
                ks = [r["robots"] for r in rows]
                a0.plot(ks, [r["longest_wait_s"] for r in rows], st, color=colours[name], label=f"{name}, {rule}")
                a1.plot(ks, [r["makespan_s"] if r["makespan_s"] is not None else np.nan for r in rows], st, color=colours[name], label=f"{name}, {rule}")
    ks = sorted({r["robots"] for r in dense})
    for ax in (a0, a1):
        ax.set_xscale("log", base=2)
        ax.minorticks_off()
        ax.set_xticks(ks, [str(k) for k in ks])
    a0.set(xlabel="robots (each to its own MAPF goal; none breaks down)", ylabel="longest wait on a robot (s)", title="Waiting on each other", ylim=(0, None))
    a1.set(xlabel="robots (each to its own MAPF goal; none breaks down)", ylabel="makespan s", title="Last rescue", ylim=(0, None))
    a1.legend(fontsize=6.5, loc="upper left", bbox_to_anchor=(1.02, 1.0), title="map, deadlock rule", title_fontsize=7)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
