"""``validate``, ``run`` and ``export``: a scenario checked, run, its results and bag."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING

import typer

from .._io import cannot_write, check_output_dir, check_output_file, scratch_dir
from .._lazy import lazy_import
from ..errors import FlbbinnError, ScenarioError
from .common import RULES_HELP, Rules, _bar, _check_bag_path, _fail, _load, _write_bag, app, console, out

if TYPE_CHECKING:
    import rich.table as rtable

    from .. import plots, sim
    from .. import results as res
    from .. import scenario as scn
else:
    plots = lazy_import("flbbinn.plots")
    res = lazy_import("flbbinn.results")
    rtable = lazy_import("rich.table")
    scn = lazy_import("flbbinn.scenario")
    sim = lazy_import("flbbinn.sim")


@app.command()
def validate(scenario: Path = typer.Argument(..., help="Scenario YAML file to check.")) -> None:
    """Check a scenario file and report every problem with its place. Exit 0 when valid."""
    try:
        sc = scn.load_scenario(scenario)
    except FlbbinnError as e:
        _fail(e)
    out.print(
        f"{scenario}: valid: {sc.map.width}x{sc.map.height} map ({sc.map.free_count()} free cells), "
        f"{len(sc.robots_m)} robots, {len(sc.targets_m)} targets; {sc.spec.describe_time()}",
        highlight=False,
    )
    for w in sc.warnings:
        console.print(f"warning: {scenario}: {w}", style="yellow", highlight=False, markup=False)


#: the files `run` writes into its folder
RUN_OUTPUTS = ("results.json", "trajectories.png", "features.png", "landscape.png", "landscape3d.png", "run.gif")


@app.command()
def run(
    scenario: Path = typer.Argument(
        ...,
        help="Scenario YAML file to run, or the name of a paper scenario installed with flbbinn (static, moving, sudden, house-open, house-closed, real-map, static-a5).",
    ),
    out_dir: Path = typer.Option(Path("out"), "--out", "-o", help="Directory for results.json and the figures."),
    figures: bool = typer.Option(True, help="Write the figures (trajectories, activity heat map and 3-D surface)."),
    animate: bool = typer.Option(
        False, "--animate", help="Also write DIR/run.gif: robots, changing obstacles, the activity landscape and feature neurons over the run."
    ),
    frames: int = typer.Option(80, "--frames", min=2, max=2000, help="Frames of the animation."),
    rules: Rules = typer.Option(None, "--rules", help=RULES_HELP),
    mcap: Path = typer.Option(
        None, "--mcap", help="Also write the run as a ROS 2 bag in MCAP storage in this new folder (for Foxglove, RViz, ros2 bag play; needs flbbinn[ros])."
    ),
) -> None:
    """Run a scenario: progress, a summary table, DIR/results.json and figures.

    Exit code 0 only when every target was rescued with no collision, 1 when the run
    completed without that, 2 on invalid input."""

    try:
        check_output_dir(out_dir)
        for name in RUN_OUTPUTS:
            check_output_file(out_dir / name)
        if mcap is not None:
            _check_bag_path(mcap)
        sc = _load(scenario, rules)
    except FlbbinnError as e:
        _fail(e)
    for w in sc.warnings:
        console.print(f"warning: {scenario}: {w}", style="yellow", highlight=False, markup=False)
    console.print(
        f"{sc.name}: {sc.map.width}x{sc.map.height} map, {len(sc.robots_m)} robots, {len(sc.targets_m)} targets; {sc.spec.describe_time()}", highlight=False
    )
    with _bar("[progress.description]{task.description}", "{task.fields[info]}") as bar:
        task = bar.add_task("simulating", total=sc.spec.time.max_time_s, info="")

        def progress(t, tmax, rescued, total):
            bar.update(task, completed=t, info=f"t={t:6.1f} s  rescued {rescued}/{total}")

        try:
            doc, fmap = sim.run_with_features(sc, progress)
        except FlbbinnError as e:
            _fail(e)
        except KeyboardInterrupt:
            console.print("cancelled; nothing written", style="yellow")
            raise typer.Exit(130) from None
        bar.update(task, completed=sc.spec.time.max_time_s)
    # everything goes to a scratch folder first, then moves in: no half-written output;
    # a failed write (a full disk, a name too long) is refused with its place
    try:
        _write_run(out_dir, sc, doc, fmap, figures, animate, frames, mcap)
    except OSError as e:
        _fail(cannot_write(out_dir, e))
    _summary(doc)
    out.print(
        f"wrote {out_dir / 'results.json'}"
        + (" and figures" if figures else "")
        + (" and run.gif" if animate else "")
        + (f", and the bag {mcap}" if mcap else ""),
        highlight=False,
    )
    raise typer.Exit(0 if doc["totals"]["success"] else 1)


def _write_run(out_dir: Path, sc, doc: dict, fmap, figures: bool, animate: bool, frames: int, mcap: Path | None) -> None:
    """`run`'s outputs: results.json, the figures and the animation written in a scratch
    folder, the bag, then every file moved in once all are made and their places checked
    again (a failure leaves the old outputs as they were)."""
    with scratch_dir(out_dir) as tmp:
        res.write(tmp / "results.json", doc)
        if figures:
            plots.trajectories(sc, doc, tmp / "trajectories.png")
            if fmap is not None:
                plots.feature_neurons(sc, doc, fmap.landscape(), tmp / "features.png")
            act, ln_pos = sim.landscape(sc)
            plots.landscape_heatmap(sc, act, ln_pos, tmp / "landscape.png")
            plots.landscape_surface(sc, ln_pos, tmp / "landscape3d.png")
        if animate:
            with _bar("animating", "{task.completed}/{task.total} frames") as bar:
                task = bar.add_task("a", total=frames)
                plots.animate(sc, doc, tmp / "run.gif", frames=frames, progress=lambda k, n: bar.update(task, completed=k))
        # the bag first (a new folder, moved in whole), then the files, each checked
        # again before any moves: a failure leaves the old outputs as they were
        if mcap is not None:
            _write_bag(mcap, sc, doc)
        made = sorted(tmp.iterdir())
        try:
            for f in made:
                check_output_file(out_dir / f.name)
        except FlbbinnError as e:
            _fail(e)
        for f in made:
            f.replace(out_dir / f.name)


@app.command()
def export(
    results_file: Path = typer.Argument(..., help="results.json of an earlier `flbbinn run`."),
    mcap: Path = typer.Option(..., "--mcap", help="The ROS 2 bag (MCAP storage) to write: a new folder."),
    scenario: Path = typer.Option(
        None, "--scenario", help="The run's scenario file; needed when its map is read from a file (results.json keeps the scenario, not where it was)."
    ),
) -> None:
    """Write an earlier run as a ROS 2 bag in MCAP storage (topics: docs in flbbinn.rosbag).

    Exit code 0 when written, 2 on invalid input."""
    try:
        _check_bag_path(mcap)
        doc = res.read(results_file)
        if scenario is not None:
            sc = scn.load_scenario(scenario)
            if json.loads(json.dumps(sc.to_dict())) != doc["scenario"]:
                raise ScenarioError(f"{scenario}: not the scenario {results_file} was run from (its echo there differs)")
        elif doc["scenario"]["map"].get("file") is not None:
            raise ScenarioError(
                f"{results_file}: its scenario reads the map from {doc['scenario']['map']['file']}, relative to the scenario file; "
                "give that file with --scenario"
            )
        else:
            sc = scn.build_scenario(doc["scenario"])
    except (FlbbinnError, OSError, json.JSONDecodeError) as e:
        _fail(e)
    _write_bag(mcap, sc, doc)
    out.print(f"wrote {mcap}", highlight=False)


def _summary(doc: dict) -> None:
    t = rtable.Table(title=f"{doc['scenario']['name']}: {'SUCCESS' if doc['totals']['success'] else 'FAILED'}")
    for col in ("robot", "rescued", "path (m)", "mission time (s)", "idle (s)", "stalls"):
        t.add_column(col, justify="right")
    for r in doc["robots"]:
        t.add_row(r["name"], str(len(r["rescued"])), f"{r['path_length_m']:.1f}", f"{r['mission_time_s']:.1f}", f"{r['idle_time_s']:.1f}", str(r["stalls"]))
    out.print(t)
    tot = doc["totals"]
    clr = tot["min_clearance_m"]
    a = doc["assignment"]
    if "features" in doc:
        f = doc["features"]
        out.print(f"feature neurons: {len(f['feature_neurons'])}, R_rep {f['final_representativeness']:.3f}", highlight=False)
    if "query" in doc:
        q = doc["query"]
        for k, label, neurons in (
            ("flbbinn", res.query_method(q["flbbinn"]), res.query_neurons(q["flbbinn"], tot["neurons"])),
            ("binn", "BINN (equation (2))", f"{tot['neurons']} grid neurons"),
        ):
            r = q[k]
            if r.get("path_length_m") is not None and r.get("success"):
                out.print(f"query by {label}: {neurons}, path {r['path_length_m']:.1f} m, time {r['mission_time_s']:.1f} s", highlight=False)
            else:
                out.print(f"query by {label}: failed ({r.get('failure', 'not reached')})", highlight=False)
    out.print(
        f"rescued {tot['rescued']}/{tot['targets']}, collisions {tot['collisions']}, min clearance "
        f"{'n/a' if clr is None else f'{clr:.2f} m'}, neurons {tot['neurons']} x {tot['fields']} fields, "
        f"compute {tot['compute_time_s']:.2f} s (wall {tot['wall_time_s']:.2f} s)\n"
        f"assignment cost (start-to-target path distances): {a.get('method', 'activity')} {a['activity_cost_m']:.1f} m; every target to its nearest "
        f"robot (the least possible) {a['nearest_robot_cost_m']:.1f} m; Hungarian with at most {a['cap_per_robot']} targets a robot "
        f"{a['hungarian_capped_cost_m']:.1f} m",
        highlight=False,
    )
    if tot.get("mission_time_s") is not None and tot["rescued"] == tot["targets"]:
        out.print(f"makespan {tot['mission_time_s']:.1f} s (no team could rescue all before {a['makespan_lower_bound_s']:.1f} s)", highlight=False)
    if tot.get("deadlocks"):
        out.print(
            f"deadlocks: {tot['deadlocks']} found, {tot['deadlocks_resolved']} resolved (rule {tot['deadlock_rule']}); "
            f"longest wait on another robot {tot['longest_wait_s']:.1f} s",
            highlight=False,
        )
    if tot.get("livelocks"):
        out.print(
            f"livelocks (robots that went back over their own way for {doc['scenario']['livelock_timeout_s']:g} s): "
            f"{tot['livelocks']} found, {tot['livelocks_resolved']} resolved by giving the target back",
            highlight=False,
        )
    if tot["end_reason"] != "all_rescued":
        left = ", ".join(f"target {g['index']}: {g['unrescued'].replace('_', ' ')}" for g in doc["targets"] if g.get("unrescued"))
        out.print(f"the run ended: {tot['end_reason'].replace('_', ' ')}; not rescued: {left}", highlight=False)
