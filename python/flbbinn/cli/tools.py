"""``reproduce``, ``from-mapf``, ``sweep`` and ``soak``."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import typer

from .._io import atomic_write_bytes, check_output_dir, check_output_file
from .._lazy import lazy_import
from ..errors import FlbbinnError
from .common import _bar, _fail, app, console, finite, out

if TYPE_CHECKING:
    import rich.table as rtable
    import yaml

    from .. import mapf, plots
    from .. import reproduce as rep
    from .. import scenario as scn
    from .. import soak as soak_mod
    from .. import sweep as sweep_mod
else:
    mapf = lazy_import("flbbinn.mapf")
    plots = lazy_import("flbbinn.plots")
    rep = lazy_import("flbbinn.reproduce")
    rtable = lazy_import("rich.table")
    scn = lazy_import("flbbinn.scenario")
    soak_mod = lazy_import("flbbinn.soak")
    sweep_mod = lazy_import("flbbinn.sweep")
    yaml = lazy_import("yaml")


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
    radius_m: float = typer.Option(0.3, "--radius", min=0.0, callback=finite, help="Robot radius (m; the map's cells are 1 m)."),
    speed_mps: float = typer.Option(1.0, "--speed", min=0.0, callback=finite, help="Robot speed (m/s)."),
) -> None:
    """Write a multi-robot rescue scenario from a MAPF instance: robots at the first
    starts of a -random-N.scen, targets at its first goals (steady fields; the map file
    named relative to the scenario). It is validated before it is written. Exit 0, or 2
    on invalid input."""
    try:
        check_output_file(out_file, reads=[map_file, scen])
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
        check_output_file(db, "--db", reads=[sweep_file])
        if out_dir is not None:
            check_output_dir(out_dir)
        sw = sweep_mod.load(sweep_file)
        sweep_mod.connect(db).close()
        try:
            with _bar("sweep", "{task.completed}/{task.total} runs") as bar:
                task = bar.add_task("s", total=None)
                counts = sweep_mod.run(sw, db, jobs, ray_address, progress=lambda k, n: bar.update(task, completed=k, total=n))
        except (KeyboardInterrupt, SystemExit) as stop:
            code = stop.code if isinstance(stop, SystemExit) and isinstance(stop.code, int) else 130
            console.print(f"stopped: the runs finished so far are in {db}; the same command resumes the sweep", style="yellow", highlight=False)
            raise typer.Exit(code) from None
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
    seed: int = typer.Option(0, "--seed", min=0, max=2**62, help="Seed of the first scenario (case k has seed S + k)."),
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
