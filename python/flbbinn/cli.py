"""The ``flbbinn`` command line."""

from __future__ import annotations

import json
import math
import signal
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from enum import Enum
from pathlib import Path
from typing import TYPE_CHECKING

import typer
from rich.console import Console

from . import _core
from ._io import atomic_write_bytes, check_output_dir, check_output_file, scratch_dir
from ._lazy import lazy_import
from .errors import (
    CancelledError,
    FlbbinnError,
    GoalBlockedError,
    GoalOccupiedError,
    GoalOutsideMapError,
    PlanningError,
    PlanTimeoutError,
    ScenarioError,
    StartBlockedError,
    StartOccupiedError,
    StartOutsideMapError,
)

# the compute, the scenarios and the bench load when a command first needs them, so that
# `flbbinn --help` starts fast (flbbinn._lazy)
if TYPE_CHECKING:
    import numpy as np
    import rich.progress as rprogress
    import rich.table as rtable
    import yaml

    from . import api, featuremap, mapf, maps, plots, rosbag, sim, spacing
    from . import reproduce as rep
    from . import results as res
    from . import scenario as scn
    from . import soak as soak_mod
    from . import sweep as sweep_mod
    from .bench import db as bdb
    from .bench import ompl as bompl
    from .bench import report as brep
    from .bench import run as brun
    from .bench import scale as bscale
    from .bench import scen as bscen
    from .bench import team as bteam
else:
    np = lazy_import("numpy")
    rprogress = lazy_import("rich.progress")
    rtable = lazy_import("rich.table")
    yaml = lazy_import("yaml")
    api = lazy_import("flbbinn.api")
    featuremap = lazy_import("flbbinn.featuremap")
    mapf = lazy_import("flbbinn.mapf")
    maps = lazy_import("flbbinn.maps")
    plots = lazy_import("flbbinn.plots")
    rosbag = lazy_import("flbbinn.rosbag")
    sim = lazy_import("flbbinn.sim")
    spacing = lazy_import("flbbinn.spacing")
    rep = lazy_import("flbbinn.reproduce")
    res = lazy_import("flbbinn.results")
    scn = lazy_import("flbbinn.scenario")
    soak_mod = lazy_import("flbbinn.soak")
    sweep_mod = lazy_import("flbbinn.sweep")
    bdb = lazy_import("flbbinn.bench.db")
    bompl = lazy_import("flbbinn.bench.ompl")
    brep = lazy_import("flbbinn.bench.report")
    brun = lazy_import("flbbinn.bench.run")
    bscale = lazy_import("flbbinn.bench.scale")
    bscen = lazy_import("flbbinn.bench.scen")
    bteam = lazy_import("flbbinn.bench.team")

app = typer.Typer(
    help="flbbinn: bio-inspired neural network planning for multi-robot rescue (Li & Yang, IEEE TIE 2024).",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
)
console = Console(stderr=True)
out = Console()


class Rules(str, Enum):
    """``--rules``: the paper's method as printed (``printed``), as printed with the fix
    its Algorithm 3 needs to run (``paper``), or ours (``flbbinn``, with our additions)."""

    paper = "paper"
    printed = "printed"
    flbbinn = "flbbinn"


class Unknown(str, Enum):
    """``--unknown``: how a ROS map's unknown cells are read."""

    obstacle = "obstacle"
    free = "free"


#: `flbbinn plan`'s exit codes for Nav2's ComputePathToPose failures (1: no valid path,
#: 2: any other invalid input, 130: cancelled)
PLAN_EXIT_CODES: dict[type, int] = {StartOutsideMapError: 3, GoalOutsideMapError: 4, StartOccupiedError: 5, GoalOccupiedError: 6, PlanTimeoutError: 7}

SPACING_HELP = "With a map: the neurons' spacing (m), whole map cells, each blocked where any of its cells is (default: a third of the robot's radius; --spacing 0: one a map cell)."
RULES_HELP = (
    "Feature learning and planning by the paper's method as printed with the fix its Algorithm 3 needs to run (paper), "
    "exactly as printed (printed: its loop does not terminate), or ours (flbbinn); default: the scenario's features.rules."
)


def _load(scenario: Path, rules: Rules | None) -> scn.Scenario:
    """A scenario file (or a bundled paper scenario by name), with `--rules` over its
    features.rules when given."""
    sc = scn.load_scenario(scenario)
    if rules is None:
        return sc
    if sc.spec.features is None:
        raise ScenarioError(f"{scenario}: --rules {rules.value}, but the scenario learns nothing (it has no features block)")
    return scn.with_rules(sc, rules.value)


def _fail(e: Exception, code: int = 2) -> None:
    console.print(f"error: {e}", style="red", highlight=False, markup=False)
    raise typer.Exit(code)


@app.command()
def validate(scenario: Path = typer.Argument(..., help="Scenario YAML file to check.")) -> None:
    """Check a scenario file and report every problem with its place. Exit 0 when valid."""
    try:
        sc = scn.load_scenario(scenario)
    except FlbbinnError as e:
        _fail(e)
    out.print(
        f"{scenario}: valid: {sc.map.width}x{sc.map.height} map ({sc.map.free_count()} free cells), "
        f"{len(sc.robots_m)} robots, {len(sc.targets_m)} targets; {sc.spec.time.describe()}",
        highlight=False,
    )
    for w in sc.warnings:
        console.print(f"warning: {scenario}: {w}", style="yellow", highlight=False, markup=False)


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
        if mcap is not None:
            _check_bag_path(mcap)
        sc = _load(scenario, rules)
    except FlbbinnError as e:
        _fail(e)
    for w in sc.warnings:
        console.print(f"warning: {scenario}: {w}", style="yellow", highlight=False, markup=False)
    console.print(
        f"{sc.name}: {sc.map.width}x{sc.map.height} map, {len(sc.robots_m)} robots, {len(sc.targets_m)} targets; {sc.spec.time.describe()}", highlight=False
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
    # everything goes to a scratch folder first, then moves in: no half-written output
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
        for f in tmp.iterdir():
            f.replace(out_dir / f.name)
    if mcap is not None:
        _write_bag(mcap, sc, doc)
    _summary(doc)
    out.print(
        f"wrote {out_dir / 'results.json'}"
        + (" and figures" if figures else "")
        + (" and run.gif" if animate else "")
        + (f", and the bag {mcap}" if mcap else ""),
        highlight=False,
    )
    raise typer.Exit(0 if doc["totals"]["success"] else 1)


def _check_bag_path(path: Path) -> None:
    """A bag is written as a new folder: refused before the run when it exists."""
    if path.exists():
        raise FlbbinnError(f"--mcap {path}: already exists (a bag is written as a new folder)")


def _write_bag(path: Path, sc: scn.Scenario, doc: dict) -> None:
    with _bar("writing the bag", "{task.completed}/{task.total} instants") as bar:
        task = bar.add_task("b", total=None)
        try:
            rosbag.write(path, sc, doc, progress=lambda k, n: bar.update(task, completed=k, total=n))
        except FlbbinnError as e:
            _fail(e)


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


def _learn_from(scenario: Path, rules: Rules | None = None) -> tuple[scn.Scenario, _core.FeatureMap]:
    """Loads a scenario (learning switched on if it was not, by `rules` when given) and
    runs it; returns the scenario and the feature map its robots learned."""
    sc = scn.load_scenario(scenario)
    if sc.spec.features is None or not sc.spec.features.enabled:
        sc.spec = sc.spec.model_copy(update={"features": scn.FeaturesSpec()})
    if rules is not None:
        sc = scn.with_rules(sc, rules.value)
    with console.status("learning while the robots rescue"):
        _, fmap = sim.run_learning(sc)
    return sc, fmap


@app.command()
def learn(
    scenario: Path = typer.Argument(
        ...,
        metavar="SCENARIO_OR_MAP",
        help="Scenario YAML file (its robots learn while they rescue), or a map file (ROS map_server .yaml or MovingAI .map: seeded random BINN missions).",
    ),
    out_file: Path = typer.Option(Path("feature-map.json"), "--out", "-o", help="Feature map file to write."),
    rules: Rules = typer.Option(None, "--rules", help=RULES_HELP),
    radius_m: float = typer.Option(0.3, "--radius", min=0.0, help="With a map: the robot's radius (m)."),
    missions: int = typer.Option(8, min=1, help="With a map: random BINN missions to learn from."),
    seed: int = typer.Option(0, min=0, help="With a map: seed of the missions."),
    clearance_m: float = typer.Option(0.1, "--clearance", min=0.0, help="With a map: the safety ring's clearance (m), as for plan."),
    unknown: Unknown = typer.Option(Unknown.obstacle, help="With a ROS map: unknown cells are obstacle or free."),
    spacing_m: float = typer.Option(None, "--spacing", min=0.0, help=SPACING_HELP),
) -> None:
    """Learn a feature map and write it (JSON, schema flbbinn/feature-map v1), which
    `flbbinn plan --feature-map` and the API load back: from a scenario's run, or from
    seeded random missions on a map (learn once, plan many times)."""

    try:
        check_output_file(out_file)
        if _is_map_file(scenario):
            grid = maps.load_map(scenario, unknown.value)  # type: ignore[arg-type]
            fm = _learn_map(grid, radius_m, missions, seed, clearance_m, None, rules, spacing_m=spacing_m)
            fm.save(out_file)
            fmap = fm.core
        else:
            sc, fmap = _learn_from(scenario, rules)
            radius = max(r.radius_m for r in sc.spec.robots)
            featuremap.save(out_file, fmap, sc.map, radius, sim.landscape_parameters(sc))
    except FlbbinnError as e:
        _fail(e)
    out.print(f"{len(fmap.neurons)} feature neurons, R_rep {fmap.representativeness():.3f}; wrote {out_file}", highlight=False)


@app.command()
def compare(
    scenario: Path = typer.Argument(..., help="Scenario YAML file: its robots learn first (BINN missions)."),
    queries: int = typer.Option(20, "--queries", "-n", min=1, help="Random start-goal pairs in free space."),
    seed: int = typer.Option(0, help="Seed of the random pairs."),
    out_file: Path = typer.Option(None, "--out", "-o", help="Write the report as JSON here too."),
    rules: Rules = typer.Option(None, "--rules", help=RULES_HELP),
) -> None:
    """After learning, solve random queries by FLBBINN and by BINN; report success,
    path length and mission time for both (mean, median, spread), their ratios, and
    FLBBINN's plan length over the exact any-angle reference at the same clearance."""

    try:
        if out_file is not None:
            check_output_file(out_file)
        sc, fmap = _learn_from(scenario, rules)
        with _bar("queries", "{task.completed}/{task.total}") as bar:
            task = bar.add_task("q", total=queries)
            rep = sim.compare(sc, fmap, queries, seed, lambda k, n: bar.update(task, completed=k))
    except FlbbinnError as e:
        _fail(e)
    t = rtable.Table(title=f"{sc.name}: {queries} random queries (seed {seed})")
    for col in ("method", "neurons", "success", "path m (mean / median / std)", "time s (mean / median / std)"):
        t.add_column(col, justify="right")
    for mth in ("flbbinn", "binn"):
        pl, mt = rep["path_length_m"][mth], rep["mission_time_s"][mth]
        f = lambda s_: f"{s_['mean']:.1f} / {s_['median']:.1f} / {s_['std']:.1f}" if s_["n"] else "-"  # noqa: E731
        t.add_row(mth.upper(), str(rep["neurons"][mth]), f"{rep['success'][mth]}/{queries}", f(pl), f(mt))
    out.print(t)
    r = rep["ratio_flbbinn_over_binn"]
    if r["path_length"]["n"]:
        out.print(
            f"FLBBINN / BINN: path length median {r['path_length']['median']:.3f}, mission time median {r['mission_time']['median']:.3f} (over {r['path_length']['n']} queries both solved)",
            highlight=False,
        )
    rr = rep["ratio_flbbinn_over_reference"]
    if rr["n"]:
        out.print(
            f"FLBBINN plan / any-angle reference: median {rr['median']:.3f}, mean {rr['mean']:.3f}, max {rr['max']:.3f} (over {rr['n']} planned queries)",
            highlight=False,
        )
    if rep["flbbinn_fallbacks_to_binn"]:
        out.print(f"FLBBINN fell back to BINN in {rep['flbbinn_fallbacks_to_binn']} of {queries} queries (no path through the feature graph)", highlight=False)
    out.print(f"clearance: FLBBINN {rep['clearance']['flbbinn']}; BINN {rep['clearance']['binn']}", highlight=False)
    if out_file:
        # whole or not at all: a full disk leaves the old file, not a truncated one
        body = (json.dumps(rep, indent=1) + "\n").encode()
        atomic_write_bytes(out_file, body)


@app.command()
def reproduce(
    out_dir: Path = typer.Option(Path("reproduction"), "--out", "-o", help="Directory for REPRODUCTION.md, reproduction.json, runs/ and figures/."),
    quick: bool = typer.Option(False, "--quick", help="3 random seeds a scenario and 5 Table III runs a sigma instead of 20 and 20 (for CI)."),
    seeds: int = typer.Option(None, "--seeds", min=1, help="Random seeds a scenario (overrides --quick's and the full run's)."),
    scenarios: Path = typer.Option(None, "--scenarios", help="Folder of the paper's scenario files (default: ./scenarios/paper)."),
) -> None:
    """Regenerate every result of the paper (Tables I-III, the parameter figure, Fig. 4,
    every scenario's figures) with the paper's numbers, the paper's method as written and
    ours side by side, into DIR/REPRODUCTION.md. Exit 0 when it ran (where the paper's
    claims are not reproduced is listed there and printed), 2 on error."""

    try:
        check_output_dir(out_dir)
    except FlbbinnError as e:
        _fail(e)
    total = rep.steps(quick, seeds)
    with _bar("[progress.description]{task.description}", "{task.completed}/{task.total}") as bar:
        task = bar.add_task("reproducing", total=total)

        def progress(label: str) -> None:
            bar.update(task, advance=1, description=f"reproducing: {label}")

        try:
            doc = rep.reproduce(out_dir, quick=quick, progress=progress, seeds=seeds, scenarios=scenarios)
        except FlbbinnError as e:
            _fail(e)
        except KeyboardInterrupt:
            console.print("cancelled; nothing written", style="yellow")
            raise typer.Exit(130) from None
    out.print(f"wrote {out_dir / 'REPRODUCTION.md'} ({doc['wall_time_s']:.0f} s)", highlight=False)
    for f in doc["findings"]:
        out.print(f"not reproduced: {f}", highlight=False)


@app.command("from-mapf")
def from_mapf(
    map_file: Path = typer.Argument(..., metavar="MAP", help="A MovingAI .map of a MAPF benchmark."),
    scen: Path = typer.Argument(..., help="One of its -random-N.scen files."),
    out_file: Path = typer.Option(..., "--out", "-o", help="Scenario file to write."),
    robots: int = typer.Option(..., "--robots", min=1, help="Robots, at the first starts of the file."),
    targets: int = typer.Option(None, "--targets", min=1, help="Targets, at the first goals (default: as many as robots)."),
    radius_m: float = typer.Option(0.3, "--radius", min=0.0, help="Robot radius (m; the map's cells are 1 m)."),
    speed_mps: float = typer.Option(1.0, "--speed", min=0.0, help="Robot speed (m/s)."),
) -> None:
    """Write a multi-robot rescue scenario from a MAPF instance: robots at the first
    starts of a -random-N.scen, targets at its first goals (steady fields; the map file
    named relative to the scenario). It is validated before it is written. Exit 0, or 2
    on invalid input."""
    try:
        check_output_file(out_file)
        data = mapf.rescue_scenario(map_file, scen, robots, targets, out_file, radius_m, speed_mps)
        # validated with the map where it is now (the file's folder may not exist yet)
        sc = scn.build_scenario(data | {"map": {"file": str(map_file.resolve())}}, out_file)
        text = yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=100).encode()
        atomic_write_bytes(out_file, text)
    except FlbbinnError as e:
        _fail(e)
    out.print(f"wrote {out_file}: {len(sc.robots_m)} robots, {len(sc.targets_m)} targets on {sc.map.width}x{sc.map.height}", highlight=False)


@app.command("sweep")
def sweep_cmd(
    sweep_file: Path = typer.Argument(..., metavar="SWEEP", help="Sweep file (YAML: base scenario, values to vary, seeds)."),
    db: Path = typer.Option(Path("sweep.sqlite"), "--db", help="SQLite database of the runs (a killed sweep resumes)."),
    jobs: int = typer.Option(1, "--jobs", "-j", min=1, help="Local worker processes (each gets cores / jobs field threads)."),
    ray_address: str = typer.Option(
        None,
        "--ray",
        metavar="ADDRESS",
        help="Run on a Ray cluster at ADDRESS ('local': a local one of --jobs CPUs, every core with -j 1); pip install '.[ray]'.",
    ),
    out_dir: Path = typer.Option(None, "--out", "-o", help="Folder for the summary table (summary.md) and its plot (sweep.png)."),
) -> None:
    """Run a grid of runs of one scenario (values x seeds), one row a run in the
    database, and print the metrics against each varied value. Exit 0 when every run
    ran (its scenario may still fail), 2 on invalid input."""
    try:
        check_output_file(db, "--db")
        if out_dir is not None:
            check_output_dir(out_dir)
        sw = sweep_mod.load(sweep_file)
        with _bar("sweep", "{task.completed}/{task.total} runs") as bar:
            task = bar.add_task("s", total=None)
            counts = sweep_mod.run(sw, db, jobs, ray_address, progress=lambda k, n: bar.update(task, completed=k, total=n))
        summary = sweep_mod.summary(sw, db)
    except FlbbinnError as e:
        _fail(e)
    t = rtable.Table(title=f"sweep {counts['sweep']}: {counts['rows']}/{counts['runs']} runs in {db} ({counts['ran']} now)")
    for col in ("varied", "value", "runs", "succeeded", "errors", "mission time (s)", "path (m)"):
        t.add_column(col, justify="right")
    lines = ["| varied | value | runs | succeeded | errors | mission time (s) | path (m) |", "|---|---|---:|---:|---:|---:|---:|"]
    for r in summary:
        cells = [r["place"], str(r["value"]), str(r["runs"]), str(r["success"]), str(r["errors"])]
        cells += [f"{r[k]:.1f}" if r[k] is not None else "-" for k in ("mission_time_s", "path_length_m")]
        t.add_row(*cells)
        lines.append("| " + " | ".join(cells) + " |")
    out.print(t)
    if out_dir is not None:
        md = (f"# Sweep {counts['sweep']} of {sw.base_path.name}\n\n" + "\n".join(lines) + "\n\n![sweep](sweep.png)\n").encode()
        atomic_write_bytes(out_dir / "summary.md", md)
        plots.sweep_figure(summary, out_dir / "sweep.png")
        out.print(f"wrote {out_dir / 'summary.md'} and sweep.png", highlight=False)


@app.command()
def soak(
    n: int = typer.Argument(50, min=1, help="How many random scenarios."),
    seed: int = typer.Option(0, "--seed", min=0, help="Seed of the first scenario (case k has seed S + k)."),
    out_dir: Path = typer.Option(None, "--out", "-o", help="Directory for soak.json and the failed cases' scenario files."),
) -> None:
    """Run N seeded random scenarios (maps, robots, targets, moving and sudden obstacles,
    doors, breakdowns, learning and queries, the default parameters) and check each: it
    loads and runs, no collision, every target rescued or a typed reason why not, no
    hang. Exit 0 when every case passed, 1 when one failed (its scenario is written to
    DIR/failed/), 2 on bad input."""
    if out_dir is not None:
        try:
            check_output_dir(out_dir)
        except FlbbinnError as e:
            _fail(e)
    with _bar("soak", "{task.completed}/{task.total}  {task.fields[info]}") as bar:
        task = bar.add_task("soak", total=n, info="")
        failed = 0

        def progress(k: int, case) -> None:
            nonlocal failed
            failed += not case.passed
            bar.update(task, completed=k, info=f"{failed} failed")

        results = soak_mod.run(n, seed, progress)
    summary = soak_mod.summary([c for c, _ in results])
    t = rtable.Table(title=f"soak: {n} scenarios from seed {seed}")
    for col in (
        "passed",
        "succeeded",
        "collisions",
        "hit while broken down",
        "rescued",
        "not rescued (why)",
        "deadlocks resolved",
        "livelocks resolved",
        "longest wait s",
        "wall s (max)",
    ):
        t.add_column(col, justify="right")
    why = ", ".join(f"{k.replace('_', ' ')} {v}" for k, v in sorted(summary["unrescued"].items())) or "-"
    t.add_row(
        f"{summary['passed']}/{n}",
        f"{summary['succeeded']}/{n}",
        str(summary["collisions"]),
        f"{summary['collisions_broken_down']} in {summary['cases_with_collisions_broken_down']} cases",
        f"{summary['rescued']}/{summary['targets']}",
        why,
        f"{summary['deadlocks_resolved']}/{summary['deadlocks']} ({summary['dense_cases']} dense cases)",
        f"{summary['livelocks_resolved']}/{summary['livelocks']}",
        f"{summary['longest_wait_s']:.1f}",
        f"{summary['wall_s']['total']:.0f} ({summary['wall_s']['max']:.1f})",
    )
    out.print(t)
    for c, _ in results:
        if not c.passed:
            out.print(f"case {c.index} (seed {c.seed}): {'; '.join(c.problems)}", highlight=False)
    if out_dir is not None:
        out.print(f"wrote {soak_mod.write(out_dir, seed, results)}", highlight=False)
    if summary["passed"] < n:
        raise typer.Exit(1)


def _bar(label: str, counter: str = "{task.completed}/{task.total}", transient: bool = False) -> rprogress.Progress:
    """A progress bar on stderr: `label` and `counter` (rich templates of the task:
    ``{task.description}``, ``{task.completed}``, ``{task.fields[info]}``, ...) beside
    the bar, and the time elapsed."""
    columns = (rprogress.TextColumn(label), rprogress.BarColumn(), rprogress.TextColumn(counter), rprogress.TimeElapsedColumn())
    return rprogress.Progress(*columns, console=console, transient=transient)


def _check_bench_db(db: Path) -> None:
    """`--db` must be writable and, when it exists, a results database of ours: refused
    before any work, so no other SQLite file gains tables."""
    check_output_file(db, "--db")
    if db.exists():
        bdb.connect(db).close()


@contextmanager
def _labelled_bar(name: str) -> Iterator[Callable[[int | None, int | None, str], None]]:
    """A progress bar that a `progress(done, total, label)` callback moves."""
    with _bar("[progress.description]{task.description}", "{task.completed}/{task.total}") as bar:
        task = bar.add_task(name, total=None)

        def progress(done: int | None, total: int | None, label: str) -> None:
            bar.update(task, completed=done, total=total, description=f"{name} {label}")

        yield progress


bench_app = typer.Typer(help="FLBBINN against the planners people use, on the benchmark maps.", invoke_without_command=True, no_args_is_help=False)
app.add_typer(bench_app, name="bench")


@bench_app.callback()
def bench(
    ctx: typer.Context,
    db: Path = typer.Option(Path("bench.sqlite"), "--db", help="SQLite results database (appended to; an unfinished run of the same configuration resumes)."),
    quick: bool = typer.Option(False, "--quick", help="Four 32x32 maps, 3 queries each, 0.2 s budgets (for CI)."),
    maps: Path = typer.Option(None, "--maps", help="Folder with movingai/ and ros/ (default: ../shared/maps)."),
    queries: int = typer.Option(None, "--queries", min=1, help="Queries a map (default 10; --quick 3)."),
    budget: float = typer.Option(None, "--budget", min=0.01, help="Planning budget in seconds for the anytime planners (default 1; --quick 0.2)."),
    planner: list[str] = typer.Option(None, "--planner", help="Run only these planners (repeatable)."),
    seed: int = typer.Option(0, help="Seed of the queries and of FLBBINN's learning missions."),
) -> None:
    """Run the benchmark into the results database (without a subcommand), or export or
    report one. Exit 0 when it ran, 2 on error."""
    if ctx.invoked_subcommand is not None:
        return
    try:
        _check_bench_db(db)
    except FlbbinnError as e:
        _fail(e)
    with _labelled_bar("bench") as progress:
        try:
            exp = brun.bench(
                db,
                maps,
                quick=quick,
                per_map=queries,
                budget_s=budget,
                seed=seed,
                planners=planner or None,
                progress=progress,
                note=lambda m: console.print(m, highlight=False, markup=False),
            )
        except FlbbinnError as e:
            _fail(e)
    out.print(f"experiment {exp} written to {db}; `flbbinn bench report {db} --out DIR` makes its report", highlight=False)


@bench_app.command("export")
def bench_export(
    db: Path = typer.Argument(..., help="Results database."),
    csv_dir: Path = typer.Option(None, "--csv", help="Folder for one CSV per table."),
    ompl: Path = typer.Option(
        None, "--ompl", help="SQLite file in OMPL's benchmark format (experiments, plannerConfigs, enums, runs, progress) for Planner Arena."
    ),
) -> None:
    """Write the results database as CSV (one file a table) or in OMPL's benchmark
    format, which Planner Arena loads (one OMPL experiment a map)."""
    if not db.is_file():
        _fail(FlbbinnError(f"{db}: no such results database"))
    if csv_dir is None and ompl is None:
        _fail(typer.BadParameter("give --csv DIR, --ompl FILE or both"))
    try:
        if csv_dir is not None:
            check_output_dir(csv_dir, "--csv")
        if ompl is not None:
            check_output_file(ompl, "--ompl")
        if csv_dir is not None:
            for f in bdb.export_csv(db, csv_dir):
                out.print(f"wrote {f}", highlight=False)
        if ompl is not None:
            counts = bompl.export(db, ompl)
            out.print(f"wrote {ompl} (" + ", ".join(f"{k} {v}" for k, v in counts.items()) + ")", highlight=False)
    except FlbbinnError as e:
        _fail(e)


@bench_app.command("report")
def bench_report(
    db: Path = typer.Argument(..., help="Results database."),
    out_dir: Path = typer.Option(Path("bench-report"), "--out", "-o", help="Folder for README.md and the plots."),
    experiment: int = typer.Option(None, "--experiment", help="Experiment id (default: the latest finished)."),
) -> None:
    """A markdown report with tables and plots of one experiment."""

    if not db.is_file():
        _fail(FlbbinnError(f"{db}: no such results database"))
    try:
        check_output_dir(out_dir)
        p = brep.report(db, out_dir, experiment)
    except FlbbinnError as e:
        _fail(e)
    out.print(f"wrote {p}", highlight=False)


@bench_app.command("scale")
def bench_scale(
    db: Path = typer.Option(Path("bench.sqlite"), "--db", help="SQLite results database (appended to; an unfinished run of the same configuration resumes)."),
    out_dir: Path = typer.Option(None, "--out", "-o", help="Also write the report (README.md and scale.png) into this folder."),
    quick: bool = typer.Option(False, "--quick", help="64 and 128 cell maps, a few robots and targets (for CI)."),
    repeats: int = typer.Option(3, "--repeats", min=1, help="Runs of each field solve and Dijkstra; the best counts."),
    seed: int = typer.Option(0, help="Seed of the maps, robots, targets and obstacles."),
) -> None:
    """What the fields cost as maps, teams and targets grow: one steady field against
    scipy's Dijkstra8, and whole runs (real-time factor, period times, memory) into the
    results database. Exit 0 when it ran, 2 on error."""
    try:
        _check_bench_db(db)
        if out_dir is not None:
            check_output_dir(out_dir)
    except FlbbinnError as e:
        _fail(e)
    with _labelled_bar("scale") as progress:
        try:
            exp = bscale.bench_scale(db, quick=quick, seed=seed, repeats=repeats, progress=progress)
            report = bscale.report(db, out_dir, exp) if out_dir is not None else None
        except FlbbinnError as e:
            _fail(e)
    out.print(f"scale experiment {exp} written to {db}" + (f"; report {report}" if report else ""), highlight=False)


@bench_app.command("team")
def bench_team(
    db: Path = typer.Option(Path("bench.sqlite"), "--db", help="SQLite results database (appended to; an unfinished run of the same configuration resumes)."),
    out_dir: Path = typer.Option(None, "--out", "-o", help="Also write the report (README.md, team.png, dense.png) into this folder."),
    maps_dir: Path = typer.Option(None, "--maps", help="The maps folder (movingai/NAME.map and NAME-random-1.scen); default ../shared/maps."),
    quick: bool = typer.Option(False, "--quick", help="Two small maps, a few robots and targets, short routing (for CI)."),
    instances: int = typer.Option(None, "--instances", min=1, help="Random instances of each team size (default 2; --quick 1)."),
    time_limit: float = typer.Option(None, "--time-limit", min=0.01, help="The routing solver's time limit a run, s (default 5; --quick 2)."),
    seed: int = typer.Option(0, min=0, help="Seed of the robots and targets."),
) -> None:
    """How well the team does its job: the activity comparison's makespan, distance and
    compute against the sequential auction and OR-Tools routing in the same simulator,
    with a lower bound; and dense MAPF instances with head-on traffic under each deadlock
    rule. Exit 0 when it ran, 2 on error."""
    try:
        _check_bench_db(db)
        if out_dir is not None:
            check_output_dir(out_dir)
        maps = brun.shared_maps(maps_dir)
        bteam.check_maps(maps, quick)
    except FlbbinnError as e:
        _fail(e)
    with _labelled_bar("team") as progress:
        try:
            exp = bteam.bench_team(db, maps, quick=quick, seed=seed, instances=instances, time_limit_s=time_limit, progress=progress)
            report = bteam.report(db, out_dir, exp) if out_dir is not None else None
        except FlbbinnError as e:
            _fail(e)
    out.print(f"team experiment {exp} written to {db}" + (f"; report {report}" if report else ""), highlight=False)


def _extent(grid) -> str:
    x0, x1, y0, y1 = grid.extent_m()
    return f"x {x0:g} to {x1:g} m, y {y0:g} to {y1:g} m"


def _learn_map(
    grid,
    radius_m: float,
    missions: int,
    seed: int,
    clearance_m: float,
    sigma: float | None,
    rules: Rules | None,
    timeout_s: float | None = None,
    spacing_m: float | None = None,
) -> api.FeatureMap:
    """A feature map learned from seeded random BINN missions on `grid`, its safety ring
    `clearance_m` wide (or at `sigma`), by `rules`, within `timeout_s` wall seconds, its
    neurons `spacing_m` apart (default: `flbbinn.spacing`'s)."""
    paper = rules in (Rules.paper, Rules.printed)
    step = spacing.neuron_step(grid.resolution_m, radius_m, spacing_m)
    sigma_here = sigma if sigma is not None else api.landscape_parameters(grid.resolution_m * step, clearance_m)["sigma"]
    console.print(
        f"learning from {missions} random BINN missions (seed {seed}, sigma {sigma_here:g}, neurons {step * grid.resolution_m:g} m apart)"
        f"{f' by the paper rules ({rules.value})' if paper and rules is not None else ''}",
        highlight=False,
    )
    with _bar("learning", "{task.completed}/{task.total} missions", transient=True) as bar:
        task = bar.add_task("l", total=missions)
        fm = api.learn(
            grid,
            radius_m,
            missions,
            seed,
            rules=rules.value if rules is not None else "flbbinn",
            progress=lambda k, n, neurons, rep: bar.update(task, completed=k),
            clearance_m=clearance_m,
            sigma=sigma,
            timeout_s=timeout_s,
            spacing_m=spacing_m,
        )
    return fm


def _is_map_file(path: Path) -> bool:
    """A map file (MovingAI .map, ROS map yaml) rather than a scenario file."""
    if path.suffix == ".map":
        return True
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, UnicodeDecodeError, yaml.YAMLError):  # the scenario loader reports it
        return False
    return isinstance(data, dict) and "image" in data and "schema" not in data


def _point(text: str, what: str) -> tuple[float, float]:
    try:
        x, y = (float(v) for v in text.replace(" ", "").split(","))
    except ValueError:
        raise typer.BadParameter(f"{what} {text!r} must be 'x,y'") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise typer.BadParameter(f"{what} {text!r}: both numbers must be finite")
    return x, y


@app.command(context_settings={"ignore_unknown_options": True})
def plan(
    map_file: Path = typer.Argument(..., metavar="MAP", help="Map file: ROS map_server .yaml or MovingAI .map."),
    start: str = typer.Argument(None, help="Start 'x,y' (world metres, or cells with --cells); not with --scen."),
    goal: str = typer.Argument(None, help="Goal 'x,y' (world metres, or cells with --cells); not with --scen."),
    feature_map: Path = typer.Option(None, "--feature-map", "-f", help="Feature map file from `flbbinn learn` (default: learn one first)."),
    scen: Path = typer.Option(
        None,
        "--scen",
        help="A MovingAI .scen file of this .map: plan each of its queries with one feature map, check each path, and print its "
        "length against the file's optimum and its planning time.",
    ),
    bucket: list[int] = typer.Option(None, "--bucket", help="With --scen: only the queries of these buckets (repeatable)."),
    json_out: bool = typer.Option(False, "--json", help='Print {"path": [[x, y], ...], "length_m": ...} only ("length_cells" with --cells).'),
    cells: bool = typer.Option(
        False,
        "--cells",
        help="START, GOAL and the path in the map file's own cells: (i, j) is the centre of cell (i, j); for MovingAI x = column, y = row from the top.",
    ),
    radius_m: float = typer.Option(0.3, "--radius", help="Robot radius (m) when learning a feature map here."),
    unknown: Unknown = typer.Option(Unknown.obstacle, help="Unknown cells of a ROS map: obstacle or free."),
    seed: int = typer.Option(0, min=0, help="Seed of the random learning missions."),
    missions: int = typer.Option(8, min=1, help="Random BINN missions to learn from when no feature map is given."),
    clearance_m: float = typer.Option(
        0.1,
        "--clearance",
        min=0.0,
        help="Clearance (m) the safety ring keeps beyond the robot's radius when learning here: the ring is this wide in cells "
        "(0 to 2), so it means the same at every resolution (a 1 m grid gets none, a 0.05 m grid two cells).",
    ),
    sigma: float = typer.Option(None, help="Safety threshold sigma itself, over --clearance: -1.5 no ring, -0.5 one cell, -0.1 two cells."),
    corners: bool = typer.Option(
        False, "--corners", help="Plan also through the free space's convex corners (never longer than the 8-connected optimum; our addition)."
    ),
    rules: Rules = typer.Option(
        None,
        "--rules",
        help="Learn here by the paper's rules (every addition of ours off) or ours (flbbinn, the default); with --feature-map, the file's rules must match.",
    ),
    spacing_m: float = typer.Option(None, "--spacing", min=0.0, help=SPACING_HELP.replace("With a map: the", "When learning here: the")),
    mcap: Path = typer.Option(
        None, "--mcap", help="Also write the plan as a ROS 2 bag in MCAP storage in this new folder: /map, /plan, /start_goal, /features (needs flbbinn[ros])."
    ),
    timeout: float = typer.Option(
        None, "--timeout", min=0.001, help="Time budget (s) for learning and planning together; exit 7 (Nav2's TIMEOUT) when it runs out first."
    ),
) -> None:
    """Plan a path with the feature matrix (Algorithm 3), or with --scen every query of
    a MovingAI .scen file. Exit 0 with a path (every path, with --scen), 1 when no path
    exists (for some query), 3 / 4 when the start / goal is outside the map, 5 / 6 when
    it is occupied, 7 when --timeout ran out (Nav2's failures), 130 when cancelled
    (Ctrl-C), 2 on other invalid input."""

    deadline = None if timeout is None else time.monotonic() + timeout
    try:
        grid = maps.load_map(map_file, unknown.value)  # type: ignore[arg-type]
        movingai = grid.meta.get("format") == "movingai"
        if scen is not None:
            if start is not None or goal is not None:
                raise typer.BadParameter("give START and GOAL, or --scen, not both")
            if not movingai:
                raise typer.BadParameter(f"--scen needs a MovingAI .map; {map_file} is not one")
            queries = [q for q in maps.read_scen(scen) if not bucket or q.bucket in bucket]
            maps.check_scen_queries(grid, queries, str(scen))
            if not queries:
                raise typer.BadParameter(f"{scen}: no query{' in buckets ' + ', '.join(map(str, bucket)) if bucket else ''}")
            _plan_scen(grid, queries, feature_map, json_out, radius_m, missions, seed, clearance_m, sigma, corners, rules, spacing_m)
            return
        if start is None or goal is None:
            raise typer.BadParameter("give START and GOAL (or --scen FILE)")
        if mcap is not None:
            _check_bag_path(mcap)

        def to_cell(p):
            if cells:
                i, j = round(p[0]), round(p[1])
                return (i, grid.height - 1 - j) if movingai else (i, j)
            return grid.world_to_cell(*p)

        def from_cell(c):
            i, j = c
            if cells:
                return [i, grid.height - 1 - j] if movingai else [i, j]
            return list(grid.cell_center(i, j))

        s, g = to_cell(_point(start, "START")), to_cell(_point(goal, "GOAL"))
        # the ends first, in the user's own frame, before any learning
        frame = "cells" if cells else "m"
        radius_here = radius_m
        if feature_map is not None:
            radius_here = featuremap.peek_radius(feature_map)
        grown = maps.planning_blocked(grid, radius_here)
        for what, text, c, outside, occupied in (
            ("START", start, s, StartOutsideMapError, StartOccupiedError),
            ("GOAL", goal, g, GoalOutsideMapError, GoalOccupiedError),
        ):
            if not grid.contains_cell(*c):
                raise outside(f"{what} {text} ({frame}) is outside the map ({grid.width} x {grid.height} cells, {_extent(grid)})")
            if grown[c[1], c[0]]:
                raise occupied(f"{what} {text} ({frame}) is inside an obstacle, or closer to one than the robot's radius {radius_here:g} m")
        if rules in (Rules.paper, Rules.printed) and corners:
            raise typer.BadParameter("--corners is an addition of ours: the paper's rules (--rules paper) have none")
        fm: api.FeatureMap
        if feature_map is not None:
            fm = api.FeatureMap.load(feature_map, grid)
            if rules is not None and fm.rules != rules.value:
                raise typer.BadParameter(f"--rules {rules.value}, but {feature_map} was learned by the {fm.rules} rules")
        else:
            console.print("no feature map given: ", end="", highlight=False)
            left = None if deadline is None else max(deadline - time.monotonic(), 1e-9)
            fm = _learn_map(grid, radius_m, missions, seed, clearance_m, sigma, rules, left, spacing_m)
        fmap: _core.FeatureMap = fm.core
        if corners:
            fmap.set_corners(True)
            # built now, so that a map whose corners do not fit is told at once
            fmap.prepare_planning()
            if not fmap.plans_use_corners():
                console.print(
                    "the corners cannot be used here (a corner graph of over 2^26 edges, or the feature map's connect_nearest set): planning over the feature neurons alone",
                    highlight=False,
                )
        if deadline is not None and time.monotonic() >= deadline:
            raise PlanTimeoutError(f"--timeout {timeout:g} s ran out before planning")
        planned: featuremap.CellPlan = featuremap.plan_or_climb(fmap, maps.planning_blocked(grid, fm.robot_radius_m), s, g, fm.neuron_step)
        if planned.method == "binn":
            console.print(f"the feature matrix gave no plan ({planned.fallback}): BINN climbed the goal's field instead", highlight=False)
    except (StartBlockedError, GoalBlockedError, PlanTimeoutError) as e:
        # Nav2's failures, each its own exit code (PLAN_EXIT_CODES)
        _fail(e, PLAN_EXIT_CODES.get(type(e), 2))
    except CancelledError:
        console.print("cancelled; nothing written", style="yellow")
        raise typer.Exit(130) from None
    except PlanningError as e:
        _fail(e, 1)
    except FlbbinnError as e:
        _fail(e)
    path = [from_cell(c) for c in planned.waypoints]
    length_m = planned.length * grid.resolution_m
    ms = planned.planning_time_s * 1e3
    if mcap is not None:
        centre = [grid.cell_center(i, j) for i, j in planned.waypoints]
        neurons = [tuple(p) for p in fm.neurons_m]
        try:
            rosbag.write_plan(mcap, grid, np.array(centre), centre[0], centre[-1], neurons, fmap.matrix())
        except FlbbinnError as e:
            _fail(e)
    if json_out:
        # the key carries the unit: with --cells the path and its length are in cells
        print(
            json.dumps(
                ({"path": path, "length_cells": planned.length} if cells else {"path": path, "length_m": length_m})
                | {"method": planned.method, "planning_time_ms": ms}
            )
        )
    else:
        # for people: metres to the millimetre (JSON keeps every digit)
        shown = "[" + ", ".join(f"[{x:g}, {y:g}]" if cells else f"[{x:.3f}, {y:.3f}]" for x, y in path) + "]"
        if planned.method == "binn":
            out.print(f"path of {len(path)} cells by BINN (the feature graph had no way), {length_m:.2f} m, planned in {ms:.2f} ms: {shown}", highlight=False)
        else:
            via_corners = f" and {planned.corners} corners" if fmap.plans_use_corners() else ""
            out.print(
                f"path of {len(path)} waypoints via {len(planned.via)} feature neurons{via_corners}, {length_m:.2f} m, planned in {ms:.2f} ms: {shown}",
                highlight=False,
            )
    if mcap is not None:  # on stderr: --json's stdout is the JSON alone
        console.print(f"wrote {mcap}", highlight=False)


def _plan_scen(grid, queries, feature_map, json_out, radius_m, missions, seed, clearance_m, sigma, corners, rules, spacing_m) -> None:
    """`plan --scen`: one feature map (loaded, or learned once), every query planned and
    checked; a table (or JSON) and the exit code by whether every query got a valid path."""
    if rules in (Rules.paper, Rules.printed) and corners:
        raise typer.BadParameter(f"--corners is an addition of ours: the paper's rules (--rules {rules.value}) have none")
    fm = (
        api.FeatureMap.load(feature_map, grid)
        if feature_map is not None
        else _learn_map(grid, radius_m, missions, seed, clearance_m, sigma, rules, spacing_m=spacing_m)
    )
    fmap = fm.core
    if corners:
        fmap.set_corners(True)
        fmap.prepare_planning()
    doc = bscen.run_queries(fmap, grid, maps.planning_blocked(grid, fm.robot_radius_m), queries, fm.neuron_step)
    summary = doc["summary"]
    if json_out:
        print(json.dumps(doc))
    else:
        t = rtable.Table(title=f"{len(queries)} queries of {grid.source}")
        for col in ("bucket", "start", "goal", "optimum", "length", "ratio", "by", "ms", "status"):
            t.add_column(col, justify="right")
        for r in doc["queries"]:
            planned = "length" in r
            t.add_row(
                str(r["bucket"]),
                f"{r['start'][0]},{r['start'][1]}",
                f"{r['goal'][0]},{r['goal'][1]}",
                f"{r['optimal_length']:.2f}",
                f"{r['length']:.2f}" if planned else "-",
                f"{r['ratio_optimal']:.3f}" if planned and r["ratio_optimal"] is not None else "-",
                r.get("method", "-"),
                f"{r['planning_time_ms']:.2f}" if planned else "-",
                r["status"] + (f": {r['message']}" if r["status"] != "planned" else ""),
            )
        out.print(t)
        ratio, ms = summary["ratio_optimal"], summary["planning_time_ms"]
        statuses = ", ".join(f"{k.replace('_', ' ')} {v}" for k, v in sorted(summary["by_status"].items()))
        line = f"{statuses}; {summary['binn_fallbacks']} by BINN where the feature graph had no way"
        if ratio:
            line += f"; length / optimum median {ratio['median']:.3f} (max {ratio['max']:.3f}); planning median {ms['median']:.2f} ms (max {ms['max']:.2f})"
        out.print(line, highlight=False)
    if summary["by_status"].get("planned", 0) < len(queries):
        raise typer.Exit(1)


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


def _terminated(signum, frame) -> None:
    """SIGTERM ends a command as Ctrl-C does, its scratch folders removed on the way out."""
    raise SystemExit(128 + signum)


def main() -> None:
    """The `flbbinn` command line."""
    signal.signal(signal.SIGTERM, _terminated)
    try:
        app()
    except FlbbinnError as e:  # pragma: no cover - commands handle their own
        console.print(f"error: {e}", style="red", markup=False)
        sys.exit(2)


if __name__ == "__main__":
    main()
