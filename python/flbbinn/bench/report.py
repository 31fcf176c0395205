"""``flbbinn bench report DB --out DIR``: a markdown report of one experiment (the latest
by default) with its tables and plots: success and validity, length over the ``.scen``
optimum and over the any-angle reference, planning and preprocessing time, peak memory,
per planner and map kind; time against map size; FLBBINN's learning cost against map
size with its fitted exponent."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from .._io import save_figure
from ..errors import FlbbinnError
from ..plots import subplots
from . import db as dbm
from .adapters import FALLBACK_NOTE

NOT_RUN = ("too_large",)


def _runs(con, exp_id: int) -> list[dict]:
    cur = con.execute(
        """SELECT p.name AS planner, m.name AS map, m.kind, m.width, m.height, m.free_cells,
                  q.id AS query, q.optimal_length, r.success, r.valid, r.failure, r.length,
                  r.ratio_optimal, r.ratio_reference, r.plan_time_s, r.peak_rss_mb, r.message
           FROM runs r JOIN planners p ON p.id = r.planner_id JOIN queries q ON q.id = r.query_id
           JOIN maps m ON m.id = q.map_id WHERE r.experiment_id = ? ORDER BY m.name, p.name, q.id""",
        (exp_id,),
    )
    cols = [d[0] for d in cur.description]
    return [dict(zip(cols, r)) for r in cur.fetchall()]


def _prep(con, exp_id: int) -> list[dict]:
    cur = con.execute(
        """SELECT p.name AS planner, m.name AS map, m.kind, m.free_cells, m.width, m.height, x.time_s, x.peak_rss_mb, x.info
           FROM preprocess x JOIN planners p ON p.id = x.planner_id JOIN maps m ON m.id = x.map_id
           WHERE x.experiment_id = ? ORDER BY m.name, p.name""",
        (exp_id,),
    )
    cols = [d[0] for d in cur.description]
    return [dict(zip(cols, r)) for r in cur.fetchall()]


def _med(v) -> float | None:
    v = [x for x in v if x is not None]
    return float(np.median(v)) if v else None


def _ms(seconds: float | None) -> float | None:
    return seconds * 1e3 if seconds is not None else None


def _f(v, fmt="{:.3f}") -> str:
    return fmt.format(v) if v is not None and math.isfinite(v) else "–"


def summarise(runs: list[dict]) -> dict:
    """Per planner: counts, median ratios, median planning time."""
    out: dict = {}
    for r in runs:
        s = out.setdefault(
            r["planner"], {"n": 0, "ran": 0, "success": 0, "invalid": 0, "ratio_opt": [], "ratio_ref": [], "time": [], "failures": {}, "fallback": 0}
        )
        s["n"] += 1
        if r["failure"]:
            s["failures"][r["failure"]] = s["failures"].get(r["failure"], 0) + 1
        if r["failure"] in NOT_RUN:
            continue
        s["ran"] += 1
        s["success"] += r["success"]
        s["invalid"] += r["failure"] == "invalid"
        s["time"].append(r["plan_time_s"])
        s["fallback"] += bool(r["success"] and r.get("message") == FALLBACK_NOTE)
        if r["success"]:
            s["ratio_opt"].append(r["ratio_optimal"])
            s["ratio_ref"].append(r["ratio_reference"])
    return out


#: The peers a speed-up is measured against: the goal-directed 8-connected A* and, for
#: any-angle paths, Polyanya (dijkstra8 searches the whole map: only the optimum's check)
STRONGEST = ("astar8", "polyanya")


def speedups(runs: list[dict], of: str = "flbbinn", against: str = "astar8") -> dict[str, tuple[float, int, int]]:
    """Per map: (median planning time of `against` over that of `of`, over the queries
    both solved; how many those were; how many queries the map has)."""
    out = {}
    for m in sorted({r["map"] for r in runs}):
        rs = [r for r in runs if r["map"] == m]
        ok = {p: {r["query"]: r["plan_time_s"] for r in rs if r["planner"] == p and r["success"]} for p in (of, against)}
        both = sorted(set(ok[of]) & set(ok[against]))
        if both:
            a = float(np.median([ok[of][q] for q in both]))
            b = float(np.median([ok[against][q] for q in both]))
            out[m] = (b / a, len(both), len({r["query"] for r in rs}))
    return out


def report(db_path: str | Path, out: str | Path, experiment: int | None = None) -> Path:
    """Writes the report (README.md, the plots) of one experiment of the database
    (the latest when None) into `out`; returns the README's path."""
    out = Path(out)
    con = dbm.connect(db_path, write=False)
    out.mkdir(parents=True, exist_ok=True)
    if experiment is None:
        # the scale and team benchmarks' experiments have reports of their own (bench/scale.py, bench/team.py)
        row = con.execute("SELECT id FROM experiments WHERE name NOT IN ('scale', 'team') ORDER BY (finished IS NULL), id DESC").fetchone()
        if row is None:
            raise FlbbinnError(f"{db_path}: no experiment in the database")
        experiment = int(row[0])
    exp = dict(
        zip(
            ["id", "name", "config", "version", "host", "started", "finished"],
            con.execute("SELECT id, name, config, flbbinn_version, host, started, finished FROM experiments WHERE id = ?", (experiment,)).fetchone(),
        )
    )
    config = json.loads(exp["config"])
    runs = _runs(con, experiment)
    prep = _prep(con, experiment)
    skipped = con.execute("SELECT planner, reason FROM skipped WHERE experiment_id = ?", (experiment,)).fetchall()
    assigns = con.execute(
        """SELECT m.name, m.width, m.height, a.robots, a.targets, a.assigned_by_activity, a.activity_total, a.activity_max,
                  a.optimal_total, a.optimal_max, a.driven_total, a.driven_max, a.success
           FROM assignments a JOIN maps m ON m.id = a.map_id WHERE a.experiment_id = ? ORDER BY m.free_cells, m.name, a.instance""",
        (experiment,),
    ).fetchall()
    notes = dict(con.execute("SELECT name, note FROM planners").fetchall())
    # the default (through corners) learns from its own number of missions
    cm = {
        json.loads(q).get("missions")
        for (q,) in con.execute(
            "SELECT DISTINCT p.params FROM runs r JOIN planners p ON p.id = r.planner_id WHERE r.experiment_id = ? AND p.name = 'flbbinn'",
            (experiment,),
        )
    } - {None}
    corner_missions = f" (flbbinn, through corners: {', '.join(str(k) for k in sorted(cm))})" if cm else ""
    con.close()
    planners = sorted({r["planner"] for r in runs}, key=lambda p: (not p.startswith("flbbinn"), p))
    variants = [p for p in planners if p.startswith("flbbinn")]
    kinds = sorted({r["kind"] for r in runs})
    L: list[str] = []
    a = L.append
    a(f"# flbbinn bench: experiment {exp['id']} ({exp['name']})")
    a("")
    a(
        f"flbbinn {exp['version']} on {exp['host']}, started {exp['started']}, {'finished ' + exp['finished'] if exp['finished'] else 'NOT finished'}. "
        f"{config['per_map']} queries a map, planning budget {config['budget_s']} s (OMPL, fast marching), FLBBINN learning from "
        f"{config['missions']} random BINN missions a map{corner_missions}, seed {config['seed']}. Every path was checked by one validator "
        "(`flbbinn.bench.validate`: starts and ends at the query's cell centres, no segment meets a blocked cell's closed "
        "square, so no corner cutting); an invalid path counts as a failure. All planners plan for a point robot on the map's "
        "own cells (FLBBINN's safety landscape at sigma = -1.5: no clearance ring)."
    )
    a("")
    for name, why in skipped:
        a(f"- skipped **{name}**: {why}")
    if skipped:
        a("")
    a("## All maps")
    a("")
    a("| planner | queries | success | failures | length / .scen optimum (median) | length / any-angle reference (median) | planning time (median) | note |")
    a("| --- | --- | --- | --- | --- | --- | --- | --- |")
    summ = summarise(runs)
    for p in planners:
        s = summ[p]
        fails = ", ".join(f"{k} {v}" for k, v in sorted(s["failures"].items())) or "–"
        if s["fallback"]:
            fails += f" (and {s['fallback']} planned by the BINN fallback)"
        a(
            f"| {p} | {s['ran']} | {s['success']}/{s['ran']} | {fails} | {_f(_med(s['ratio_opt']))} | {_f(_med(s['ratio_ref']))} | "
            f"{_f(_ms(_med(s['time'])), '{:.3g} ms')} | {notes.get(p, '')} |"
        )
    a("")
    a("## Per map")
    a("")
    maps = sorted({(r["map"], r["kind"], r["width"], r["height"], r["free_cells"]) for r in runs}, key=lambda m: (m[1], m[4]))
    for name, kind, w, h, free in maps:
        a(f"### {name} ({kind}, {w} x {h}, {free} free cells)")
        a("")
        a("| planner | success | invalid | length / opt | length / ref | planning time (median) | preprocessing | peak memory |")
        a("| --- | --- | --- | --- | --- | --- | --- | --- |")
        rs = [r for r in runs if r["map"] == name]
        summ_m = summarise(rs)
        for p in planners:
            if p not in summ_m:
                continue
            s = summ_m[p]
            pp = next((x for x in prep if x["map"] == name and x["planner"] == p), None)
            peak = max([r["peak_rss_mb"] or 0 for r in rs if r["planner"] == p] + [pp["peak_rss_mb"] if pp else 0])
            info = json.loads(pp["info"]) if pp else {}
            extra = f" ({info['feature_neurons']} neurons, R_rep {info['r_rep']:.2f})" if "feature_neurons" in info else ""
            a(
                f"| {p} | {s['success']}/{s['ran']} | {s['invalid']} | {_f(_med(s['ratio_opt']))} | {_f(_med(s['ratio_ref']))} | "
                f"{_f(_ms(_med(s['time'])), '{:.3g} ms')} | {_f(pp['time_s'] if pp else None, '{:.3g} s')}{extra} | {_f(peak, '{:.0f} MB')} |"
            )
        a("")
    for of in variants:
        per = {against: speedups(runs, of, against) for against in STRONGEST}
        if not any(per.values()):
            continue
        a(f"## {of} against the strongest peers (median planning time ratio, per map, over the queries both solved; above 1: {of} is faster)")
        a("")
        a(f"| map | size | astar8 / {of} | queries | polyanya / {of} | queries |")
        a("| --- | --- | --- | --- | --- | --- |")
        for name, _kind, w, h, _free in maps:
            cells = []
            for against in STRONGEST:
                if name in per[against]:
                    r, n, tot = per[against][name]
                    cells += [f"{r:.2f}x", f"{n}/{tot}"]
                else:
                    cells += ["–", "–"]
            a(f"| {name} | {w} x {h} | {' | '.join(cells)} |")
        a("")
    if assigns:
        a("## Multi-robot instances: assignment by activity against the Hungarian optimum")
        a("")
        a(
            "Random robots and targets on the map (point robots, converged BINN fields). Costs on the path-distance matrix "
            "(robot start to target): the activity comparison's first choice of equations (9)-(11) against the Hungarian "
            "optimum with each robot at most ceil(targets / robots) targets; *driven*: what the robots then drove."
        )
        a("")
        a(
            "| map | instances | robots / targets | assigned at once | activity / optimal, total (mean) | activity / optimal, largest robot (mean) | driven total m (mean) | driven largest robot m (mean) | success |"
        )
        a("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
        by: dict = {}
        for row in assigns:
            by.setdefault(row[0], []).append(row)
        for name, rows in by.items():
            rt = [r[6] / r[8] for r in rows if r[8]]
            rm = [r[7] / r[9] for r in rows if r[9]]
            a(
                f"| {name} | {len(rows)} | {rows[0][3]} / {rows[0][4]} | {sum(r[5] for r in rows)}/{sum(r[4] for r in rows)} | "
                f"{_f(float(np.mean(rt)) if rt else None)} | {_f(float(np.mean(rm)) if rm else None)} | "
                f"{_f(float(np.mean([r[10] for r in rows])), '{:.1f}')} | {_f(float(np.mean([r[11] for r in rows])), '{:.1f}')} | {sum(r[12] for r in rows)}/{len(rows)} |"
            )
        a("")
    for of in variants:
        fl = [x for x in prep if x["planner"] == of and x["time_s"] > 0]
        if len(fl) < 2:
            continue
        xs = np.log([x["free_cells"] for x in fl])
        ys = np.log([x["time_s"] for x in fl])
        k, c = np.polyfit(xs, ys, 1)
        a(f"## {of}: learning cost against map size")
        a("")
        a(
            f"Preprocessing (learning and planning tables), fitted over {len(fl)} maps: time ≈ {math.exp(c):.3g} s × (free cells)^{k:.2f}; "
            + "; ".join(f"{x['map']} {x['free_cells']} free cells {x['time_s']:.2f} s" for x in sorted(fl, key=lambda x: x["free_cells"]))
            + "."
        )
        a("")
    # plots
    figs = []

    def per_kind(file: str, value, keep, title: str, log: bool = False, ylabel: str | None = None, one: bool = False, empty_note: str = "no runs") -> None:
        """One box plot a map kind of `value(run)` per planner over the runs `keep` takes."""
        fig, axes = subplots(1, len(kinds), figsize=(5.5 * len(kinds), 4.2), squeeze=False)
        for ax, kind in zip(axes[0], kinds):
            data = [[v for r in runs if r["planner"] == p and r["kind"] == kind and keep(r) for v in [value(r)] if v == v] for p in planners]
            ax.set_title(f"{kind} maps: {title}", fontsize=9)
            if not any(data):
                ax.text(0.5, 0.5, empty_note, ha="center", va="center", wrap=True, fontsize=9, transform=ax.transAxes)
                ax.set_xticks([])
                ax.set_yticks([])
                continue
            ax.boxplot([d or [np.nan] for d in data], tick_labels=planners)
            if one:
                ax.axhline(1.0, color="k", lw=0.8, ls=":")
            if log:
                ax.set_yscale("log")
            if ylabel:
                ax.set_ylabel(ylabel)
            ax.tick_params(axis="x", labelrotation=45, labelsize=8)
        fig.tight_layout()
        save_figure(fig, out / file, dpi=100)
        figs.append(file)

    per_kind(
        "length-ratio.png",
        lambda r: r["ratio_reference"] if r["ratio_reference"] else (r["ratio_optimal"] or np.nan),
        lambda r: r["success"],
        "length / any-angle reference (else / .scen optimum)",
        log=True,
        one=True,
        empty_note="no reference length on these maps:\nno .scen optimum, and the any-angle\nreference runs up to 20 000 free cells",
    )
    per_kind(
        "planning-time.png",
        lambda r: r["plan_time_s"] * 1e3,
        lambda r: r["failure"] not in NOT_RUN,
        "planning time per query",
        log=True,
        ylabel="planning time (ms)",
    )
    fig, ax = subplots(figsize=(6.5, 4.5))
    # more planners than the default cycle has colours: a colour and a marker each
    from matplotlib import colormaps

    tab20 = colormaps["tab20"]
    colours = [tab20(k / 20) for k in range(20)]
    for k, p in enumerate(planners):
        pts = []
        for name, _kind, _w, _h, free in maps:
            t = _med(r["plan_time_s"] for r in runs if r["map"] == name and r["planner"] == p and r["failure"] not in NOT_RUN)
            if t:
                pts.append((free, t * 1e3))
        if pts:
            pts.sort()
            ax.plot(*zip(*pts), "osD^v<>ph*X"[k % 11] + "-", color=colours[(2 * k) % 20 + (2 * k) // 20 % 2], label=p, ms=4)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("free cells of the map")
    ax.set_ylabel("median planning time (ms)")
    ax.legend(fontsize=7, ncol=2)
    ax.set_title("planning time against map size", fontsize=9)
    fig.tight_layout()
    save_figure(fig, out / "time-vs-size.png", dpi=100)
    figs.append("time-vs-size.png")
    a("## Plots")
    a("")
    for f in figs:
        a(f"![{f}]({f})")
        a("")
    a("## Reading it")
    a("")
    a(
        "- *success* counts valid paths; *invalid* paths (a blocked cell touched, a corner cut, a wrong end) are failures, "
        "as are `no_path`, `timeout` (no path within the budget) and `error`; `too_large` (the any-angle reference above "
        "20 000 free cells) means not run and is left out of the counts."
    )
    a(
        "- *length / opt* divides by the MovingAI `.scen` optimum (8-connected, sqrt(2) diagonals, no corner cutting), so "
        "any-angle planners go below 1; *length / ref* divides by the exact any-angle reference (flbbinn's, cell-centre "
        "vertices), run on maps of up to 20 000 free cells; continuous planners (RRT*, fast marching) may go below 1."
    )
    a(
        "- Planning time is per query, after the planner's preprocessing (FLBBINN's learning, the dijkstra8 graph), which is "
        "timed apart. Peak memory is the planner process's peak resident memory above what it inherited."
    )
    p = out / "README.md"
    p.write_text("\n".join(L) + "\n")
    return p
