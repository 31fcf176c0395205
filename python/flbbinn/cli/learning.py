"""``learn`` and ``compare``: feature maps learned from a scenario or a map, and random
queries against BINN."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING

import typer

from .. import _core
from .._io import atomic_write_bytes, check_output_file
from .._lazy import lazy_import
from ..errors import FlbbinnError
from .common import RULES_HELP, SPACING_HELP, Rules, Unknown, _bar, _fail, _is_map_file, _learn_map, app, console, finite, out

if TYPE_CHECKING:
    import rich.table as rtable

    from .. import featuremap, maps, sim
    from .. import reproduce as rep
    from .. import scenario as scn
else:
    featuremap = lazy_import("flbbinn.featuremap")
    maps = lazy_import("flbbinn.maps")
    rep = lazy_import("flbbinn.reproduce")
    rtable = lazy_import("rich.table")
    scn = lazy_import("flbbinn.scenario")
    sim = lazy_import("flbbinn.sim")


def _learn_from(scenario: Path, rules: Rules | None = None, out_file: Path | None = None) -> tuple[scn.Scenario, _core.FeatureMap]:
    """Loads a scenario (learning switched on if it was not, by `rules` when given) and
    runs it; returns the scenario and the feature map its robots learned. `out_file`,
    where given, is checked not to be its map's file before the run."""
    sc = scn.load_scenario(scenario)
    if out_file is not None:
        check_output_file(out_file, reads=sc.map.files())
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
    radius_m: float = typer.Option(0.3, "--radius", min=0.0, callback=finite, help="With a map: the robot's radius (m)."),
    missions: int = typer.Option(
        None, min=1, max=100_000, help="With a map: random BINN missions to learn from (default 2 under our rules, 8 under the paper's)."
    ),
    seed: int = typer.Option(0, min=0, help="With a map: seed of the missions."),
    clearance_m: float = typer.Option(0.1, "--clearance", min=0.0, callback=finite, help="With a map: the safety ring's clearance (m), as for plan."),
    unknown: Unknown = typer.Option(Unknown.obstacle, help="With a ROS map: unknown cells are obstacle or free."),
    spacing_m: float = typer.Option(None, "--spacing", min=0.0, callback=finite, help=SPACING_HELP),
) -> None:
    """Learn a feature map and write it (JSON, schema flbbinn/feature-map v1), which
    `flbbinn plan --feature-map` and the API load back: from a scenario's run, or from
    seeded random missions on a map (learn once, plan many times)."""

    try:
        check_output_file(out_file, reads=[scenario])
        if _is_map_file(scenario):
            grid = maps.load_map(scenario, unknown.value)  # type: ignore[arg-type]
            check_output_file(out_file, reads=grid.files())
            fm = _learn_map(grid, radius_m, missions, seed, clearance_m, None, rules, spacing_m=spacing_m)
            fm.save(out_file)
            fmap = fm.core
        else:
            sc, fmap = _learn_from(scenario, rules, out_file)
            radius = max(r.radius_m for r in sc.spec.robots)
            featuremap.save(out_file, fmap, sc.map, radius, sim.landscape_parameters(sc))
    except FlbbinnError as e:
        _fail(e)
    out.print(f"{len(fmap.neurons)} feature neurons, R_rep {fmap.representativeness():.3f}; wrote {out_file}", highlight=False)


@app.command()
def compare(
    scenario: Path = typer.Argument(..., help="Scenario YAML file: its robots learn first (BINN missions)."),
    queries: int = typer.Option(20, "--queries", "-n", min=1, help="Random start-goal pairs in free space."),
    seed: int = typer.Option(0, min=0, help="Seed of the random pairs."),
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
