"""``flbbinn bench`` and its subcommands."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import typer

from .._io import check_output_dir, check_output_file
from .._lazy import lazy_import
from ..errors import FlbbinnError
from .common import _fail, _labelled_bar, app, console, finite, out

if TYPE_CHECKING:
    from .. import maps
    from ..bench import db as bdb
    from ..bench import ompl as bompl
    from ..bench import report as brep
    from ..bench import run as brun
    from ..bench import scale as bscale
    from ..bench import team as bteam
else:
    bdb = lazy_import("flbbinn.bench.db")
    bompl = lazy_import("flbbinn.bench.ompl")
    brep = lazy_import("flbbinn.bench.report")
    brun = lazy_import("flbbinn.bench.run")
    bscale = lazy_import("flbbinn.bench.scale")
    bteam = lazy_import("flbbinn.bench.team")
    maps = lazy_import("flbbinn.maps")


def _check_bench_db(db: Path) -> None:
    """`--db` must be writable and, when it exists, a results database of ours: refused
    before any work, so no other SQLite file gains tables."""
    check_output_file(db, "--db")
    if db.exists():
        bdb.connect(db).close()


bench_app = typer.Typer(help="FLBBINN against the planners people use, on the benchmark maps.", invoke_without_command=True, no_args_is_help=False)
app.add_typer(bench_app, name="bench")


@bench_app.callback()
def bench(
    ctx: typer.Context,
    db: Path = typer.Option(Path("bench.sqlite"), "--db", help="SQLite results database (appended to; an unfinished run of the same configuration resumes)."),
    quick: bool = typer.Option(False, "--quick", help="Four 32x32 maps, 3 queries each, 0.2 s budgets (for CI)."),
    maps: Path = typer.Option(None, "--maps", help="Folder with movingai/ and ros/ (default: ../shared/maps)."),
    queries: int = typer.Option(None, "--queries", min=1, help="Queries a map (default 10; --quick 3)."),
    budget: float = typer.Option(
        None, "--budget", min=0.01, callback=finite, help="Planning budget in seconds for the anytime planners (default 1; --quick 0.2)."
    ),
    planner: list[str] = typer.Option(None, "--planner", help="Run only these planners (repeatable)."),
    seed: int = typer.Option(0, min=0, help="Seed of the queries and of FLBBINN's learning missions."),
) -> None:
    """Run the benchmark into the results database (without a subcommand), or export or
    report one. Exit 0 when it ran, 2 on error."""
    if ctx.invoked_subcommand is not None:
        return
    try:
        brun.check_planners(planner or None)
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


#: the results database the bench commands read and write by default
DEFAULT_DB = Path("bench.sqlite")


def _the_db(positional: Path | None, option: Path | None) -> Path:
    """The results database of a subcommand that reads one: given as `DB` or, as the
    bench itself takes it, `--db` (one spelling or the other; both must agree)."""
    if positional is not None and option is not None and positional != option:
        _fail(typer.BadParameter(f"the database is given twice: {positional} and --db {option}"))
    return positional or option or DEFAULT_DB


@bench_app.command("export")
def bench_export(
    db_arg: Path = typer.Argument(None, metavar="[DB]", help="Results database (or --db; default bench.sqlite)."),
    db_opt: Path = typer.Option(None, "--db", help="Results database, as `flbbinn bench --db` takes it."),
    csv_dir: Path = typer.Option(None, "--csv", help="Folder for one CSV per table."),
    ompl: Path = typer.Option(
        None, "--ompl", help="SQLite file in OMPL's benchmark format (experiments, plannerConfigs, enums, runs, progress) for Planner Arena."
    ),
) -> None:
    """Write the results database as CSV (one file a table) or in OMPL's benchmark
    format, which Planner Arena loads (one OMPL experiment a map)."""
    db = _the_db(db_arg, db_opt)
    if not db.is_file():
        _fail(FlbbinnError(f"{db}: no such results database"))
    if csv_dir is None and ompl is None:
        _fail(typer.BadParameter("give --csv DIR, --ompl FILE or both"))
    try:
        if csv_dir is not None:
            check_output_dir(csv_dir, "--csv")
        if ompl is not None:
            check_output_file(ompl, "--ompl", reads=[db])
            bompl.check_replaceable(ompl)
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
    db_arg: Path = typer.Argument(None, metavar="[DB]", help="Results database (or --db; default bench.sqlite)."),
    db_opt: Path = typer.Option(None, "--db", help="Results database, as `flbbinn bench --db` takes it."),
    out_dir: Path = typer.Option(Path("bench-report"), "--out", "-o", help="Folder for README.md and the plots."),
    experiment: int = typer.Option(None, "--experiment", help="Experiment id (default: the latest finished)."),
) -> None:
    """A markdown report with tables and plots of one experiment."""
    db = _the_db(db_arg, db_opt)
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
    seed: int = typer.Option(0, min=0, help="Seed of the maps, robots, targets and obstacles."),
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
    time_limit: float = typer.Option(None, "--time-limit", min=0.01, callback=finite, help="The routing solver's time limit a run, s (default 5; --quick 2)."),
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
