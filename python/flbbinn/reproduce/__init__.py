"""``flbbinn reproduce``: every result of the paper regenerated, with the paper's numbers,
the paper's method as written and ours side by side.

What runs (all seeded, all in the simulator, each robot from rest, the time model of
`calibrate`):

* Table I, the worked example: the five scenarios of ``scenarios/paper`` (static,
  moving, sudden, house with door L open and closed). Each scenario's robots rescue its
  targets with plain BINN while the feature set is learned (Algorithm 2), once by the
  paper's rules and once by ours; then its query (a new robot, a new target) is run by
  every method of `methods` with the scenario's changing obstacles changing again.
* Table I by the paper's protocol (`variants`): the same over random robots, targets
  and obstacles, ``seeds`` variants a scenario.
* Table II: the real map (``real-map.yaml``, 324 x 103 cells of the Willow Garage map).
* Table III (`sigma`): the real map with moving people and sudden obstacles, one
  route repeated with different dynamic elements, at sigma = -1.5, -0.5 and -0.1.
* The parameter figure, Fig. 4 (one rescue at three sigma), Fig. 6 (Chi et al.'s
  connection against FLBBINN's on a hand-made gap) and each scenario's figures.

Results: ``DIR/REPRODUCTION.md`` (`report`), ``DIR/reproduction.json`` (schema
``flbbinn/reproduction`` version 2: every number in the tables, the sentences and the
runs behind them), ``DIR/runs/`` and ``DIR/figures/``.
"""

from __future__ import annotations

import json
import shutil
import time
from collections.abc import Callable
from pathlib import Path

from .. import results
from .._io import safe_name, scratch_dir
from .._version import __version__
from ..baselines.chi import gap_comparison
from ..errors import FlbbinnError
from ..scenario import PAPER_BETA, PAPER_SCENARIOS, build_scenario
from . import fig4, figures
from .methods import COMPARED, LABELS, METHODS, direction, run_methods
from .paper import PAPER, TABLE1, implied_speeds, implied_waits, robot_speed
from .report import SCHEMA, VERSION, claims, findings, markdown, sentence, table3_notes
from .sigma import table3
from .variants import load_data, random_table

NAMES = [*TABLE1, "real-map"]
SIGMAS = [-1.5, -0.5, -0.1]

Progress = Callable[[str], None]

__all__ = ["LABELS", "METHODS", "NAMES", "PAPER", "PAPER_SCENARIOS", "find_scenarios", "reproduce", "steps"]


def find_scenarios(given: Path | None = None) -> Path:
    """The folder of the paper's scenario files: `given`, else ./scenarios/paper (a
    checkout's, or the user's own), else the package's own copy (``flbbinn/scenarios``,
    package data: `reproduce` runs wherever flbbinn is installed)."""
    candidates = [given] if given is not None else [Path.cwd() / "scenarios" / "paper", PAPER_SCENARIOS]
    for c in candidates:
        if all((c / f"{n}.yaml").is_file() for n in NAMES):
            return c
    raise FlbbinnError(
        f"the paper's scenario files ({', '.join(n + '.yaml' for n in NAMES)}) are not in "
        f"{' or '.join(str(c) for c in candidates)}: run from the repository's root or pass --scenarios DIR"
    )


def plan(quick: bool, seeds: int | None) -> tuple[int, int]:
    """(random seeds a scenario, Table III runs) for a run."""
    return (seeds if seeds is not None else (3 if quick else 20)), (5 if quick else 20)


def steps(quick: bool, seeds: int | None = None) -> int:
    """How many progress steps a run reports."""
    n, reps = plan(quick, seeds)
    return len(NAMES) + len(TABLE1) * n + len(SIGMAS) * reps + 1


def _strip_paths(row: dict) -> dict:
    return {k: ({kk: vv for kk, vv in v.items() if kk != "path_m"} if isinstance(v, dict) and k in METHODS else v) for k, v in row.items()}


def reproduce(out_dir: Path, quick: bool = False, progress: Progress | None = None, seeds: int | None = None, scenarios: Path | None = None) -> dict:
    """Runs everything and writes the report into `out_dir` (whole or not at all)."""
    t0 = time.perf_counter()
    paper_dir = find_scenarios(scenarios)
    n_seeds, reps = plan(quick, seeds)
    seed_list = list(range(1, n_seeds + 1))
    with scratch_dir(out_dir) as tmp:
        figdir = tmp / "figures"
        figdir.mkdir()
        doc: dict = {
            "schema": SCHEMA,
            "version": VERSION,
            "flbbinn_version": __version__,
            "quick": quick,
            "seeds": seed_list,
            "methods": LABELS,
            "paper_beta": PAPER_BETA,
        }
        rows, figs = {}, {}
        for name in NAMES:
            path = paper_dir / f"{name}.yaml"
            sc = build_scenario(load_data(path), path)
            run = run_methods(sc)
            rows[name] = run["row"] | {"time_model": sc.spec.describe_time()}
            figs[name] = figures.scenario_figures(sc, run, figdir)
            for rules, d in run["docs"].items():
                results.write(tmp / "runs" / f"{safe_name(name)}-{rules}.json", d)
            if progress:
                progress(name)
        speed = robot_speed()
        doc["time_model"] = {
            "speed_mps": speed,
            "implied_speeds": implied_speeds(),
            "budget": _budget(paper_dir),
            "waits": {n: {"neurons": rows[n]["grid_neurons"], "ours_s": rows[n]["binn"]["wait_s"], "paper_s": w} for n, w in implied_waits(speed).items()},
        }
        doc["table1"] = {k: _strip_paths(rows[k]) for k in TABLE1}
        doc["table2"] = _strip_paths(rows["real-map"])
        doc["table1_random"] = {name: random_table(paper_dir / f"{name}.yaml", seed_list, progress) for name in TABLE1}
        t3 = table3(paper_dir / "real-map.yaml", SIGMAS, reps, 7, progress)
        doc["table3"] = t3
        doc["table3_notes"] = table3_notes(t3)
        doc["parameters"] = figures.parameter_figure(paper_dir / "static.yaml", figdir / "parameters.png")
        figures.ratio_figure(doc["table1_random"], figdir / "random-ratios.png")
        gap = gap_comparison()
        figures.gap_figure(gap, figdir / "fig6-gap.png")
        doc["gap"] = {k: ({kk: vv for kk, vv in v.items() if kk != "landscape"} if isinstance(v, dict) else v) for k, v in gap.items()}
        sigma_png, doc["fig4"] = _sigma_figure(paper_dir, figdir)
        doc["figures"] = figs | {
            "parameters": "figures/parameters.png",
            "random": "figures/random-ratios.png",
            "sigma": sigma_png,
            "gap": "figures/fig6-gap.png",
        }
        every = dict(doc["table1"]) | {"real-map": doc["table2"]}
        doc["checks"] = {n: {k: direction(r, k) for k in COMPARED} for n, r in every.items()}
        for n, t in doc["table1_random"].items():
            for k in (m for m in COMPARED if m in t["summary"]):
                fm, bm = t["summary"][k]["mission_time_s"], t["summary"]["binn"]["mission_time_s"]
                doc["checks"][n][k]["lower_mean_time_random"] = bool(fm.get("n") and bm.get("n") and fm["mean"] < bm["mean"])
        doc["sentences"] = {n: {k: sentence(n, r, k) for k in COMPARED} for n, r in every.items()}
        doc["claims"] = {n: {k: claims(r, k) for k in COMPARED} for n, r in every.items()}
        doc["findings"] = findings(doc)
        if progress:
            progress("report")
        doc["wall_time_s"] = time.perf_counter() - t0
        (tmp / "reproduction.json").write_text(json.dumps(results._clean(doc), indent=1, allow_nan=False) + "\n")
        (tmp / "REPRODUCTION.md").write_text(markdown(doc))
        for f in tmp.iterdir():
            target = out_dir / f.name
            if target.is_dir():
                shutil.rmtree(target)
            f.replace(target)
    return doc


def _budget(paper_dir: Path) -> float | None:
    """The compute budget the static scenario file holds (the calibrated one)."""
    t = load_data(paper_dir / "static.yaml").get("time", {})
    v = t.get("neuron_updates_per_s")
    return float(v) if v is not None else None


def _sigma_figure(paper_dir: Path, figdir: Path) -> tuple[str, dict]:
    """Fig. 4 (`fig4`): its runs, drawn; the figure's path and the document (paths left out)."""
    doc = fig4.fig4(paper_dir)
    path = fig4.scenario_path(paper_dir)
    out = figdir / "fig4-sigma.png"
    figures.sigma_figure(build_scenario(load_data(path), path), doc, out)
    for name, _ in fig4.METHODS:
        for r in doc[name].values():
            r.pop("path_m", None)
    return f"figures/{out.name}", doc
