"""What the commands share: the app, its consoles, the rules and unknown-cell options,
errors to exit codes, progress bars, loading scenarios and learning a map."""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from enum import Enum
from pathlib import Path
from typing import TYPE_CHECKING

import typer
from rich.console import Console

from .._io import check_new_dir, read_input
from .._lazy import lazy_import
from .._version import __version__
from ..errors import FlbbinnError, GoalOccupiedError, GoalOutsideMapError, PlanTimeoutError, ScenarioError, StartOccupiedError, StartOutsideMapError

if TYPE_CHECKING:
    import rich.progress as rprogress
    import yaml

    from .. import api, rosbag, spacing
    from .. import scenario as scn
else:
    api = lazy_import("flbbinn.api")
    rosbag = lazy_import("flbbinn.rosbag")
    rprogress = lazy_import("rich.progress")
    scn = lazy_import("flbbinn.scenario")
    spacing = lazy_import("flbbinn.spacing")
    yaml = lazy_import("yaml")


app = typer.Typer(
    help="flbbinn: bio-inspired neural network planning for multi-robot rescue (Li & Yang, IEEE TIE 2024).",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
)


console = Console(stderr=True)


out = Console()


def _version(value: bool) -> None:
    if value:
        out.print(f"flbbinn {__version__}", highlight=False)
        raise typer.Exit(0)


@app.callback()
def _main(
    version: bool = typer.Option(False, "--version", callback=_version, is_eager=True, help="Print the version and exit."),
) -> None:
    """flbbinn: bio-inspired neural network planning for multi-robot rescue (Li & Yang, IEEE TIE 2024)."""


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


def _bar(label: str, counter: str = "{task.completed}/{task.total}", transient: bool = False) -> rprogress.Progress:
    """A progress bar on stderr: `label` and `counter` (rich templates of the task:
    ``{task.description}``, ``{task.completed}``, ``{task.fields[info]}``, ...) beside
    the bar, and the time elapsed."""
    columns = (rprogress.TextColumn(label), rprogress.BarColumn(), rprogress.TextColumn(counter), rprogress.TimeElapsedColumn())
    return rprogress.Progress(*columns, console=console, transient=transient)


@contextmanager
def _labelled_bar(name: str) -> Iterator[Callable[[int | None, int | None, str], None]]:
    """A progress bar that a `progress(done, total, label)` callback moves."""
    with _bar("[progress.description]{task.description}", "{task.completed}/{task.total}") as bar:
        task = bar.add_task(name, total=None)

        def progress(done: int | None, total: int | None, label: str) -> None:
            bar.update(task, completed=done, total=total, description=f"{name} {label}")

        yield progress


def _check_bag_path(path: Path) -> None:
    """Before the run: a bag is written as a new folder in a writable one, by rosbags
    (`flbbinn[ros]`), so each is refused now rather than after the work."""
    import importlib.util

    check_new_dir(path, "--mcap")
    if importlib.util.find_spec("rosbags") is None:
        raise rosbag.RosbagUnavailable(f"--mcap {path}: writing a ROS 2 bag needs rosbags: pip install 'flbbinn[ros]'")


def _write_bag(path: Path, sc: scn.Scenario, doc: dict) -> None:
    with _bar("writing the bag", "{task.completed}/{task.total} instants") as bar:
        task = bar.add_task("b", total=None)
        try:
            rosbag.write(path, sc, doc, progress=lambda k, n: bar.update(task, completed=k, total=n))
        except FlbbinnError as e:
            _fail(e)


def _extent(grid) -> str:
    x0, x1, y0, y1 = grid.extent_m()
    return f"x {x0:g} to {x1:g} m, y {y0:g} to {y1:g} m"


def _learn_map(
    grid,
    radius_m: float,
    missions: int | None,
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
    if missions is None:
        missions = api.default_missions(rules.value if rules is not None else "flbbinn")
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
        # a map_server yaml is a few lines: a larger file is a scenario, parsed once by its loader
        data = yaml.load(read_input(path, OSError, limit=1 << 16), Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))
    except (OSError, yaml.YAMLError):  # the scenario loader reports it
        return False
    return isinstance(data, dict) and "image" in data and "schema" not in data


def finite(value: float | None) -> float | None:
    """A number option's check beside its range: NaN and infinity are refused (a NaN
    passes every range check)."""
    if value is not None and not math.isfinite(value):
        raise typer.BadParameter(f"{value!r} is not a finite number")
    return value


def _point(text: str, what: str) -> tuple[float, float]:
    try:
        x, y = (float(v) for v in text.replace(" ", "").split(","))
    except ValueError:
        raise typer.BadParameter(f"{what} {text!r} must be 'x,y'") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise typer.BadParameter(f"{what} {text!r}: both numbers must be finite")
    return x, y
