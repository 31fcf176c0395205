"""``flbbinn reproduce``: every result of the paper regenerated, with the paper's numbers
beside ours.

What runs (all seeded, all in the simulator, each robot from rest):

* Table I: the five scenarios of ``scenarios/paper`` (static, moving, sudden, house with
  door L open and closed). Each scenario's two robots rescue its targets with plain BINN
  while the feature set is learned (Algorithm 2); then its query (a new robot, a new
  target) is run once following the feature matrix (Algorithm 3) and once with plain
  BINN, with the scenario's changing obstacles changing again on the same schedule.
  Then the same over ``seeds`` random variants of each scenario: robots, targets and the
  query's ends at random free cells and, on the maps of convex blocks, every block moved
  by up to two cells.
* Table II: the real map (``real-map.yaml``, 324 x 103 cells of the Willow Garage map).
* Table III: the sigma study on the real map: the safety landscape's sigma at -1.5,
  -0.5 and -0.1, one learning run each, then the same random queries planned by FLBBINN.
* The parameter figure: steady activity landscapes of the static map for
  (A, mu) = (10, 1), (30, 1), (10, 0.1), (10, 5).

Results: ``DIR/REPRODUCTION.md`` (tables, paper beside ours, a sentence on each
difference), ``DIR/reproduction.json`` (schema ``flbbinn/reproduction`` version 1: every
number in the tables and every run behind them) and ``DIR/figures/``.
"""

from __future__ import annotations

import copy
import json
import math
import shutil
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from . import _core, plots, results, sim
from ._io import read_yaml
from ._version import __version__
from .errors import FlbbinnError, ScenarioError
from .featuremap import largest_region
from .maps import planning_blocked
from .scenario import Scenario, build_scenario, world_of

SCHEMA = "flbbinn/reproduction"
VERSION = 1

NAMES = ["static", "moving", "sudden", "house-open", "house-closed", "real-map"]


def find_scenarios(given: Path | None = None) -> Path:
    """The folder of the paper's scenario files: `given`, else ./scenarios/paper, else
    the one of the source tree this package was installed from in place."""
    candidates = [given] if given is not None else [Path.cwd() / "scenarios" / "paper", Path(__file__).resolve().parents[2] / "scenarios" / "paper"]
    for c in candidates:
        if all((c / f"{n}.yaml").is_file() for n in NAMES):
            return c
    raise FlbbinnError(
        f"the paper's scenario files ({', '.join(n + '.yaml' for n in NAMES)}) are not in "
        f"{' or '.join(str(c) for c in candidates)}: run from the repository's root or pass --scenarios DIR"
    )


#: Table I and II of the paper: (neurons, path length m, time s)
PAPER = {
    "static": {"binn": (4900, 60.4, 52.6), "flbbinn": (18, 49.5, 35.4)},
    "moving": {"binn": (4900, 60.4, 51.9), "flbbinn": (19, 59.1, 42.2)},
    "sudden": {"binn": (4900, 65.8, 57.4), "flbbinn": (26, 65.2, 46.6)},
    "house-open": {"binn": (4900, 69.4, 60.3), "flbbinn": (18, 67.5, 48.2)},
    "house-closed": {"binn": (4900, 149.3, 143.3), "flbbinn": (18, 148.6, 110.3)},
    "real-map": {"binn": (33372, 49.2, 75.4), "flbbinn": (21, 45.5, 25.2)},
}
#: Table III of the paper: sigma -> travel distance (m); 20/20 successes each
PAPER_SIGMA = {-1.5: 41.6, -0.5: 45.5, -0.1: 58.2}
TABLE1 = ["static", "moving", "sudden", "house-open", "house-closed"]
PARAMETER_SETS = [(10.0, 1.0), (30.0, 1.0), (10.0, 0.1), (10.0, 5.0)]

Progress = Callable[[str], None]


def _load_data(path: Path) -> dict:
    _, data, _ = read_yaml(path, ScenarioError)
    return data


def run_one(sc: Scenario) -> tuple[dict, _core.FeatureMap]:
    """The mission with learning and the query, FLBBINN and BINN."""
    return sim.run_learning(sc)


def _reference(sc: Scenario, fmap, doc: dict) -> float | None:
    """The exact any-angle length (m) of the query at FLBBINN's clearance in the world
    as the run ended (cells with safety activity < 0 are obstacles)."""
    land = fmap.landscape()
    m = sc.map
    s, g = (m.world_to_cell(*p) for p in sc.query_m)  # type: ignore[union-attr]
    if m.width * m.height > 40_000:
        return None
    ref = _core.anyangle_reference(np.ascontiguousarray(land < 0), s, g)
    return ref[1] * m.resolution_m if ref else None


def summary_row(sc: Scenario, doc: dict, fmap: _core.FeatureMap) -> dict:
    """One scenario's query, BINN against FLBBINN."""
    q = doc["query"]
    row = {"scenario": sc.name, "mission_success": doc["totals"]["success"], "mission_collisions": doc["totals"]["collisions"]}
    for k in ("binn", "flbbinn"):
        r = q[k]
        row[k] = {
            "success": bool(r["success"]),
            "neurons": r["neurons"],
            "path_length_m": r["path_length_m"],
            "mission_time_s": r["mission_time_s"],
            "collisions": r.get("collisions", 0),
            "min_clearance_m": r.get("min_clearance_m"),
            "world_events": len(r.get("world_events", [])),
        }
    f = q["flbbinn"]
    row["flbbinn"].update(
        feature_neurons=len(fmap.neurons),
        fallback=f.get("fallback"),
        replans=f.get("replans", 0),
        plan_length_m=(f.get("plan") or {}).get("length_m"),
        searched_cells=(f.get("plan") or {}).get("searched_cells", 0),
        r_rep=doc["features"]["final_representativeness"],
    )
    row["reference_m"] = _reference(sc, fmap, doc)
    return row


# ------------------------------------------------------------------ random variants


def _free_choices(sc: Scenario, fmap, rng: np.random.Generator, n: int, spacing: float = 3.0) -> list[tuple[int, int]]:
    """`n` cells at FLBBINN's clearance, in the largest such region, clear of every
    changing obstacle (and one cell around it) at any time, `spacing` cells apart."""
    m = sc.map
    land = fmap.landscape()
    ok = largest_region(np.ascontiguousarray(land < 0), rng) & (land >= 0)
    if sc.dynamics is not None:
        keep_out = np.zeros_like(ok)
        for s_ in sc.dynamics["sudden"] + sc.dynamics["doors"]:
            for i, j in s_["cells"]:
                keep_out[max(j - 1, 0) : j + 2, max(i - 1, 0) : i + 2] = True
        jj, ii = np.mgrid[0 : m.height, 0 : m.width]
        px, py = m.cell_center(ii, jj)
        for d in sc.dynamics["discs"]:
            (ax, ay), (bx, by) = d["from_m"], d["to_m"]
            vx, vy = bx - ax, by - ay
            L2 = max(vx * vx + vy * vy, 1e-12)
            t = np.clip(((px - ax) * vx + (py - ay) * vy) / L2, 0, 1)
            dist = np.hypot(px - (ax + t * vx), py - (ay + t * vy))
            keep_out |= dist < math.sqrt(d["lambda_m2"]) + 1.5 * m.resolution_m
        ok &= ~keep_out
    cells = np.argwhere(ok)
    out: list[tuple[int, int]] = []
    for k in rng.permutation(len(cells)):
        j, i = cells[k]
        if all(math.hypot(i - a, j - b) >= spacing for a, b in out):
            out.append((int(i), int(j)))
            if len(out) == n:
                return out
    raise FlbbinnError(f"{sc.name}: not {n} free cells {spacing} apart for a random variant")


def _to_spec(data: dict, cell: tuple[int, int], m) -> list[float]:
    """A cell (0-based) in the scenario file's coordinates."""
    i, j = cell
    frame = data.get("coordinates", "world")
    if frame == "cell1":
        return [i + 1, j + 1]
    if frame == "cell":
        return [i, j]
    return list(m.cell_center(i, j))


def random_variant(path: Path, seed: int) -> Scenario:
    """The scenario at `path` with its robots, targets and query ends moved to random
    free cells and, where its static obstacles are rectangles on a map of its own size
    (the convex blocks of static, moving and sudden), each block moved by up to two
    cells. The house keeps its walls (moving them would close or open its doors)."""
    data = _load_data(path)
    rng = np.random.default_rng(seed)
    data = copy.deepcopy(data)
    data["seed"] = int(seed)
    name = data.get("name", path.stem)
    data["name"] = f"{name}-seed{seed}"
    if not name.startswith("house") and "size" in data.get("map", {}):
        w, h = data["map"]["size"]
        for ob in data.get("obstacles", []):
            if "rect" in ob:
                dx, dy = (int(v) for v in rng.integers(-2, 3, size=2))
                (x0, y0), (x1, y1) = ob["rect"]
                dx = max(1 - min(x0, x1), min(dx, w - max(x0, x1)))
                dy = max(1 - min(y0, y1), min(dy, h - max(y0, y1)))
                ob["rect"] = [[x0 + dx, y0 + dy], [x1 + dx, y1 + dy]]
    # the map and its landscape first (the old positions may now be blocked)
    base = world_of(data, path)
    fmap = sim.feature_map_for(base)
    n_r, n_t = len(data["robots"]), len(data["targets"])
    cells = _free_choices(base, fmap, rng, n_r + n_t + 2)
    for r, c in zip(data["robots"], cells[:n_r]):
        r["start"] = _to_spec(data, c, base.map)
    data["targets"] = [_to_spec(data, c, base.map) for c in cells[n_r : n_r + n_t]]
    data["features"]["query_start"] = _to_spec(data, cells[-2], base.map)
    data["features"]["query_target"] = _to_spec(data, cells[-1], base.map)
    return build_scenario(data, path)


def _stats(values) -> dict:
    v = np.asarray([x for x in values if x is not None], dtype=float)
    if v.size == 0:
        return {"n": 0}
    return {"n": int(v.size), "mean": float(v.mean()), "std": float(v.std()), "min": float(v.min()), "max": float(v.max())}


def random_table(path: Path, seeds: list[int], progress: Progress | None = None) -> dict:
    """The scenario at `path` over one random variant a seed: every run's row and the
    mean, spread and success of each method."""
    rows = []
    for s in seeds:
        sc = random_variant(path, s)
        doc, fmap = run_one(sc)
        rows.append(summary_row(sc, doc, fmap) | {"seed": s})
        if progress:
            progress(f"{path.stem} seed {s}")
    out: dict = {"seeds": seeds, "runs": rows}
    for k in ("binn", "flbbinn"):
        ok = [r for r in rows if r[k]["success"]]
        out[k] = {
            "success": len(ok),
            "path_length_m": _stats(r[k]["path_length_m"] for r in ok),
            "mission_time_s": _stats(r[k]["mission_time_s"] for r in ok),
            "neurons": _stats(r[k]["feature_neurons"] if k == "flbbinn" else r[k]["neurons"] for r in rows),
            "collisions": sum(r[k]["collisions"] for r in rows),
        }
    out["flbbinn"]["fallbacks"] = sum(r["flbbinn"]["fallback"] is not None for r in rows)
    both = [r for r in rows if r["binn"]["success"] and r["flbbinn"]["success"]]
    out["time_ratio_flbbinn_over_binn"] = _stats(r["flbbinn"]["mission_time_s"] / r["binn"]["mission_time_s"] for r in both if r["binn"]["mission_time_s"])
    out["path_ratio_flbbinn_over_binn"] = _stats(r["flbbinn"]["path_length_m"] / r["binn"]["path_length_m"] for r in both if r["binn"]["path_length_m"])
    return out


# ------------------------------------------------------------------ sigma study


def sigma_study(path: Path, sigmas: list[float], queries: int, seed: int, progress: Progress | None = None) -> dict:
    """For each sigma: learn on the real map with the safety landscape at that sigma,
    then the same `queries` random start-goal pairs (free at the strictest clearance, so
    every sigma gets the same ones), each run by one robot following the feature matrix."""
    base = build_scenario(_load_data(path), path)
    rng = np.random.default_rng(seed)
    strict = _with_sigma(path, max(sigmas))
    fm_strict = sim.feature_map_for(strict)
    cells = _free_choices(strict, fm_strict, rng, 12 * queries, spacing=2.0)
    # pairs at least a third of the map's width apart, like the paper's runs across it
    far = strict.map.width / 3
    pairs: list = []
    pool = list(cells)
    while pool and len(pairs) < queries:
        a = pool.pop()
        b = next((c for c in pool if math.hypot(c[0] - a[0], c[1] - a[1]) >= far), None)
        if b is not None:
            pool.remove(b)
            pairs.append((a, b))
    if len(pairs) < queries:
        raise FlbbinnError(f"{path}: not {queries} query pairs {far:.0f} cells apart")
    out: dict = {"queries": queries, "seed": seed, "pairs": [[list(a), list(b)] for a, b in pairs], "sigma": {}}
    for s_ in sigmas:
        sc = _with_sigma(path, s_)
        _, fmap = sim.run_with_features(sc)
        if fmap is None:
            raise ScenarioError(f"{path}: the sigma study needs a scenario that learns (a features block)")
        runs = []
        for a, b in pairs:
            r = sim.drive(sc, base.map.cell_center(*a), base.map.cell_center(*b), fmap)
            runs.append({k: r[k] for k in ("success", "path_length_m", "mission_time_s", "min_clearance_m", "collisions", "fallback")})
        ok = [r for r in runs if r["success"]]
        out["sigma"][str(s_)] = {
            "feature_neurons": len(fmap.neurons),
            "success": len(ok),
            "path_length_m": _stats(r["path_length_m"] for r in ok),
            "min_clearance_m": min((r["min_clearance_m"] for r in runs if r["min_clearance_m"] is not None), default=None),
            "mean_min_clearance_m": _stats(r["min_clearance_m"] for r in runs).get("mean"),
            "collisions": sum(r["collisions"] for r in runs),
            "fallbacks": sum(r["fallback"] is not None for r in runs),
            "runs": runs,
        }
        if progress:
            progress(f"sigma {s_}")
    return out


def _with_sigma(path: Path, sigma: float) -> Scenario:
    data = copy.deepcopy(_load_data(path))
    data["features"]["sigma"] = sigma
    data["name"] = f"{data.get('name', path.stem)}-sigma{sigma:g}"
    return build_scenario(data, path)


# ------------------------------------------------------------------ figures


def parameter_figure(path: Path, out: Path) -> dict:
    """Steady landscapes of the static map with all targets for the paper's (A, mu)."""
    plt = plots._mpl()
    sc = build_scenario(_load_data(path), path)
    m = sc.map
    fig, axes = plt.subplots(2, 2, figsize=(10, 9.4))
    info = {}
    blocked = planning_blocked(m, max(r.radius_m for r in sc.spec.robots))
    for ax, (a, mu) in zip(axes.flat, PARAMETER_SETS):
        params = {**sc.spec.parameters.model_dump(), "A": a, "mu": mu}
        f = _core.Field(blocked, params)
        f.set_targets([m.world_to_cell(*t) for t in sc.targets_m])
        rep = f.solve_steady(1e-12, 100_000)
        lg, floor = plots._log10_positive(f.ln_positive())
        im = ax.imshow(lg, origin="lower", extent=m.extent_m(), cmap="magma", interpolation="nearest")
        fig.colorbar(im, ax=ax, shrink=0.8, label="log10 ζ")
        for t in sc.targets_m:
            ax.plot(*t, "*", ms=8, color="cyan", mec="k")
        finite = lg[~blocked & (lg > floor)]
        ax.set_title(f"A = {a:g}, μ = {mu:g}: log10 ζ from {finite.min():.1f} to {finite.max():.2f}", fontsize=9)
        info[f"A={a:g},mu={mu:g}"] = {"sweeps": rep["sweeps"], "log10_min": float(finite.min()), "log10_max": float(finite.max())}
    fig.suptitle("Parameter study: steady activity landscapes of the static map, all ten targets", fontsize=11)
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)
    return info


def scenario_figures(sc: Scenario, doc: dict, fmap: _core.FeatureMap, figdir: Path) -> list[str]:
    """A scenario's feature neurons, trajectories and landscape figures in `figdir`;
    returns their paths relative to the report."""
    name = sc.name
    files = [figdir / f"{name}-features.png", figdir / f"{name}-trajectories.png", figdir / f"{name}-landscape.png"]
    plots.feature_neurons(sc, doc, fmap.landscape(), files[0])
    plots.trajectories(sc, doc, files[1])
    act, ln_pos = sim.landscape(sc)
    plots.landscape_heatmap(sc, act, ln_pos, files[2])
    return [f"figures/{f.name}" for f in files]


def ratio_figure(tables: dict, out: Path) -> None:
    """Per scenario, FLBBINN's query time and path over BINN's, over the random seeds."""
    plt = plots._mpl()
    names = [n for n in TABLE1 if n in tables]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for ax, key, label in zip(axes, ("time_ratio_flbbinn_over_binn", "path_ratio_flbbinn_over_binn"), ("time", "path length")):
        data = [
            [
                r["flbbinn"]["mission_time_s" if key.startswith("time") else "path_length_m"]
                / r["binn"]["mission_time_s" if key.startswith("time") else "path_length_m"]
                for r in tables[n]["runs"]
                if r["binn"]["success"] and r["flbbinn"]["success"]
            ]
            for n in names
        ]
        ax.boxplot([d if d else [np.nan] for d in data], tick_labels=names, showmeans=True)
        ax.axhline(1.0, color="k", lw=0.8, ls=":")
        ax.set_ylabel(f"FLBBINN / BINN {label}")
        ax.tick_params(axis="x", labelrotation=20)
    fig.suptitle("Random variants: FLBBINN over BINN per query (below 1: FLBBINN better)", fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


# ------------------------------------------------------------------ the report


def reproduce(out_dir: Path, quick: bool = False, progress: Progress | None = None, seeds: int | None = None, scenarios: Path | None = None) -> dict:
    """Runs everything and writes the report into `out_dir` (whole or not at all)."""
    t0 = time.perf_counter()
    paper_dir = find_scenarios(scenarios)
    n_seeds = seeds if seeds is not None else (3 if quick else 20)
    seed_list = list(range(1, n_seeds + 1))
    sigma_queries = 5 if quick else 20
    out_dir.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(dir=out_dir, prefix=".flbbinn-"))
    try:
        figdir = tmp / "figures"
        figdir.mkdir()
        doc: dict = {"schema": SCHEMA, "version": VERSION, "flbbinn_version": __version__, "quick": quick, "seeds": seed_list}
        table1, figures, randoms = {}, {}, {}
        for name in TABLE1 + ["real-map"]:
            path = paper_dir / f"{name}.yaml"
            sc = build_scenario(_load_data(path), path)
            res, fmap = run_one(sc)
            table1[name] = summary_row(sc, res, fmap) | {"time_model": sc.spec.time.describe()}
            figures[name] = scenario_figures(sc, res, fmap, figdir)
            results.write(tmp / "runs" / f"{name}.json", res)
            if progress:
                progress(f"{name}")
        for name in TABLE1:
            randoms[name] = random_table(paper_dir / f"{name}.yaml", seed_list, progress)
        doc["table1"] = {k: table1[k] for k in TABLE1}
        doc["table1_random"] = randoms
        doc["table2"] = table1["real-map"]
        doc["table3"] = sigma_study(paper_dir / "real-map.yaml", [-1.5, -0.5, -0.1], sigma_queries, 7, progress)
        doc["parameters"] = parameter_figure(paper_dir / "static.yaml", figdir / "parameters.png")
        ratio_figure(randoms, figdir / "random-ratios.png")
        doc["figures"] = figures | {"parameters": "figures/parameters.png", "random": "figures/random-ratios.png"}
        doc["checks"] = direction_checks(doc)
        doc["wall_time_s"] = time.perf_counter() - t0
        (tmp / "reproduction.json").write_text(json.dumps(results._clean(doc), indent=1, allow_nan=False) + "\n")
        (tmp / "REPRODUCTION.md").write_text(markdown(doc))
        for f in tmp.iterdir():
            target = out_dir / f.name
            if target.is_dir():
                shutil.rmtree(target)
            f.replace(target)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return doc


def direction_checks(doc: dict) -> dict:
    """The paper's direction: far fewer neurons, lower mean time."""
    out = {}
    for name, row in list(doc["table1"].items()) + [("real-map", doc["table2"])]:
        f, b = row["flbbinn"], row["binn"]
        out[name] = {
            "fewer_neurons": f["feature_neurons"] * 10 <= b["neurons"],
            "lower_time": bool(f["success"] and b["success"] and f["mission_time_s"] < b["mission_time_s"]),
            "shorter_path": bool(f["success"] and b["success"] and f["path_length_m"] <= b["path_length_m"] + 1e-9),
        }
    for name, t in doc["table1_random"].items():
        ft, bt = t["flbbinn"]["mission_time_s"], t["binn"]["mission_time_s"]
        out[name]["lower_mean_time_random"] = bool(ft.get("n") and bt.get("n") and ft["mean"] < bt["mean"])
    return out


def against_paper(doc: dict) -> dict[str, str]:
    """Every scenario where a direction check failed, with the reason from the numbers."""
    out = {}
    rows = dict(doc["table1"]) | {"real-map": doc["table2"]}
    for name, c in doc["checks"].items():
        r = rows[name]
        f, b = r["flbbinn"], r["binn"]
        parts = []
        if not c["fewer_neurons"]:
            parts.append(f"FLBBINN learned {f['feature_neurons']} feature neurons, not far fewer than BINN's {b['neurons']}.")
        if not (f["success"] and b["success"]):
            parts.append(_difference(name, r, c).split(": ", 1)[1])
        else:
            if not c["shorter_path"]:
                parts.append(f"Its query path is longer ({f['path_length_m']:.1f} m against {b['path_length_m']:.1f} m): " + _why_longer(r))
            if not c["lower_time"]:
                parts.append(
                    f"Its query takes longer ({f['mission_time_s']:.1f} s against {b['mission_time_s']:.1f} s): the longer path costs more than BINN's wait for activity ({b['mission_time_s'] - b['path_length_m']:.1f} s)."
                )
        if c.get("lower_mean_time_random") is False:
            t = doc["table1_random"][name]
            ft, bt = t["flbbinn"]["mission_time_s"], t["binn"]["mission_time_s"]
            worse = [
                x["seed"]
                for x in t["runs"]
                if x["binn"]["success"] and x["flbbinn"]["success"] and x["flbbinn"]["mission_time_s"] > x["binn"]["mission_time_s"]
            ]
            fb = [x["seed"] for x in t["runs"] if x["flbbinn"]["fallback"]]
            parts.append(
                f"Over the random variants its mean time is not lower ({_ms(ft)} s against {_ms(bt)} s): FLBBINN was slower "
                f"with seeds {worse}" + (f", and fell back to BINN with seeds {fb}" if fb else "") + "; on the others its "
                "graph plan was longer than BINN's path by more than BINN's short wait (at 20 field updates a second activity "
                "crosses these maps in a few seconds)."
            )
        if parts:
            out[name] = " ".join(parts)
    return out


def _fmt(v, digits=1) -> str:
    if v is None:
        return "–"
    if isinstance(v, float) and not math.isfinite(v):
        return "–"
    return f"{v:.{digits}f}" if isinstance(v, float) else str(v)


def _ms(s: dict, digits=1) -> str:
    return f"{s['mean']:.{digits}f} ± {s['std']:.{digits}f}" if s.get("n") else "–"


def _why_longer(row: dict) -> str:
    """A sentence on why FLBBINN's query path is longer than BINN's, from the numbers."""
    f, b = row["flbbinn"], row["binn"]
    parts = []
    if f["fallback"]:
        parts.append("the robot fell back to BINN for part of the way (the feature graph had no clear path at some point)")
    ref, plan = row.get("reference_m"), f.get("plan_length_m")
    if ref and plan and plan > 1.05 * ref:
        parts.append(
            f"its first plan ({plan:.1f} m) is {plan / ref:.2f} times the exact any-angle path at the same clearance ({ref:.1f} m): "
            "the feature graph is learned from where the mission robots drove, not built, and they never drove the shorter way"
        )
    if f["world_events"] or b["world_events"]:
        parts.append(
            f"the world changed on the way ({f['world_events']} changes met by FLBBINN, {b['world_events']} by BINN): "
            "each method met the changing obstacles at different places and times"
        )
    if not parts or (ref and plan and plan <= 1.05 * ref):
        parts.append(
            "FLBBINN keeps out of the safety ring (beta = 1, sigma = -0.5, one cell beside every obstacle) while plain BINN (beta = 0) may pass right beside the obstacles"
        )
    return "; ".join(parts) + "."


def markdown(doc: dict) -> str:
    """REPRODUCTION.md from the reproduction document."""
    L: list[str] = []
    a = L.append
    a("# Reproduction of Li & Yang, IEEE TIE 2024, by flbbinn")
    a("")
    a(
        f"flbbinn {doc['flbbinn_version']}, {'quick run (' + str(len(doc['seeds'])) + ' seeds)' if doc['quick'] else 'full run (' + str(len(doc['seeds'])) + ' seeds)'}, "
        f"{doc['wall_time_s']:.0f} s on this machine. Every number below is in `reproduction.json` (schema "
        f"`{SCHEMA}` v{VERSION}); each scenario's full results.json is written to `runs/` beside this file (the copy in the repository, docs/reproduction, leaves them out)."
    )
    a("")
    a(
        "How we read the paper (SPEC.md and docs/design.md): the obstacle layouts are ours (the paper's figures are missing; "
        "each scenario file describes its layout). A scenario's two robots rescue its targets with plain BINN while the feature "
        "set is learned; then its query (a new robot, a new target) is run by one robot from rest, once following the feature "
        "matrix (FLBBINN) and once climbing the BINN field, in the simulator with the same time model (field updates at 20 per "
        "second, control period 0.1 s, speed 1 m/s), the scenario's changing obstacles changing again on the same schedule. "
        "BINN's time includes waiting for activity to reach the robot; FLBBINN plans at once. The paper's numbers come from its "
        "own layouts, so the lengths differ; the comparison is about direction."
    )
    a("")
    a("## Table I: the five scenarios, BINN against FLBBINN (the query)")
    a("")
    a(
        "| scenario | BINN neurons / path m / time s | FLBBINN neurons / path m / time s | paper BINN | paper FLBBINN | any-angle ref. m | cells searched | FLBBINN notes |"
    )
    a("| --- | --- | --- | --- | --- | --- | --- | --- |")
    rows = list(doc["table1"].items())
    for name, r in rows:
        p = PAPER[name]
        f, b = r["flbbinn"], r["binn"]
        note = []
        if f["fallback"]:
            note.append("fell back to BINN part of the way")
        note.append(f"{f['replans']} plan(s), R_rep {f['r_rep']:.2f}")
        a(
            f"| {name} | {b['neurons']} / {_fmt(b['path_length_m'])} / {_fmt(b['mission_time_s'])} | "
            f"{f['feature_neurons']} / {_fmt(f['path_length_m'])} / {_fmt(f['mission_time_s'])} | "
            f"{p['binn'][0]} / {p['binn'][1]} / {p['binn'][2]} | {p['flbbinn'][0]} / {p['flbbinn'][1]} / {p['flbbinn'][2]} | "
            f"{_fmt(r.get('reference_m'))} | {f['searched_cells']} | {'; '.join(note)} |"
        )
    a("")
    a(
        "Neurons as the paper counts them (SPEC section 5): FLBBINN's are its feature neurons |N_F|, BINN's every cell of one "
        "field. *Cells searched*: grid cells a local join of the first plan looked at (our addition, docs/design.md: an end "
        "that sees no feature neuron, or ends close together whose graph plan bends far from the straight line, are joined by "
        "the shortest way through the box around them); 0 means the plan used the feature graph alone. The any-angle "
        "reference is the exact shortest path at FLBBINN's clearance in the world as the run ended."
    )
    a("")
    a("### The differences, scenario by scenario")
    a("")
    for name, r in rows:
        a(_difference(name, r, doc["checks"][name]))
    a("")
    a(f"## Table I over random positions ({len(doc['seeds'])} seeds a scenario: mean ± std over the runs that succeeded)")
    a("")
    a(
        "Robots, targets and the query's ends at random free cells; on the maps of convex blocks (static, moving, sudden) every "
        "block moved by up to two cells; the house keeps its walls."
    )
    a("")
    a(
        "| scenario | BINN success | BINN path m | BINN time s | FLBBINN success | FLBBINN neurons | FLBBINN path m | FLBBINN time s | time ratio F/B | fallbacks | collisions B / F |"
    )
    a("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for name, t in doc["table1_random"].items():
        n = len(t["seeds"])
        b, f = t["binn"], t["flbbinn"]
        a(
            f"| {name} | {b['success']}/{n} | {_ms(b['path_length_m'])} | {_ms(b['mission_time_s'])} | {f['success']}/{n} | "
            f"{_ms(f['neurons'])} | {_ms(f['path_length_m'])} | {_ms(f['mission_time_s'])} | {_ms(t['time_ratio_flbbinn_over_binn'], 2)} | "
            f"{f['fallbacks']} | {b['collisions']} / {f['collisions']} |"
        )
    a("")
    a("![FLBBINN over BINN per query, random variants](figures/random-ratios.png)")
    a("")
    r = doc["table2"]
    p = PAPER["real-map"]
    a("## Table II: the real map")
    a("")
    a(
        "The Willow Garage office map (0.1 m cells) cropped to 324 x 103 cells (33,372 neurons, the paper's count), three robots, "
        "six targets, then a query across the map."
    )
    a("")
    a("| method | neurons | path m | time s | paper neurons / path m / time s |")
    a("| --- | --- | --- | --- | --- |")
    a(
        f"| BINN | {r['binn']['neurons']} | {_fmt(r['binn']['path_length_m'])} | {_fmt(r['binn']['mission_time_s'])} | {p['binn'][0]} / {p['binn'][1]} / {p['binn'][2]} |"
    )
    a(
        f"| FLBBINN | {r['flbbinn']['feature_neurons']} | {_fmt(r['flbbinn']['path_length_m'])} | {_fmt(r['flbbinn']['mission_time_s'])} | {p['flbbinn'][0]} / {p['flbbinn'][1]} / {p['flbbinn'][2]} |"
    )
    a("")
    a(_difference("real-map", r, doc["checks"]["real-map"]))
    a("")
    t3 = doc["table3"]
    a(f"## Table III: sigma on the real map ({t3['queries']} random queries each, the same for every sigma, ends at least a third of the map apart)")
    a("")
    a("| sigma | feature neurons | success | travel distance m (mean ± std) | min clearance m | collisions | fallbacks | paper distance m |")
    a("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for s_, v in t3["sigma"].items():
        a(
            f"| {s_} | {v['feature_neurons']} | {v['success']}/{t3['queries']} | {_ms(v['path_length_m'], 2)} | {_fmt(v['min_clearance_m'], 3)} | "
            f"{v['collisions']} | {v['fallbacks']} | {PAPER_SIGMA[float(s_)]} |"
        )
    a("")
    a(
        "Clearance is measured by the simulator's collision checker from the robot's 0.3 m footprint to the nearest obstacle "
        "cell of the map. sigma sets the width of FLBBINN's safety ring (SPEC section 4): none at -1.5, one cell at -0.5, two "
        "cells at -0.1. On this map a cell is 0.1 m, so the rings are 0 to 0.2 m wide and change the paths far less than the "
        "paper's (its sigma = -0.1 path is 28 % longer than at -0.5); the direction, longer paths and more clearance as sigma "
        "rises, is what to compare."
    )
    a("")
    a("## The parameter figure")
    a("")
    a("![activity landscapes for (A, mu)](figures/parameters.png)")
    a("")
    a(
        "Larger A makes activity fall faster with distance from a target (steeper cones, deeper valleys); larger mu spreads it "
        "further. At A = 10, mu = 5 the lateral gain exceeds A and free space settles on a plateau (SPEC section 1)."
    )
    a("")
    a("## Figures of every scenario")
    a("")
    for name, files in doc["figures"].items():
        if isinstance(files, list):
            a(f"### {name}")
            a("")
            a(" ".join(f"![{name} {Path(f).stem.split('-')[-1]}]({f})" for f in files))
            a("")
    a("## Where our results go against the paper's direction")
    a("")
    against = against_paper(doc)
    if not against:
        a("Nowhere: in every scenario FLBBINN plans with far fewer neurons, its query takes less time and its path is no longer.")
    for name, why in against.items():
        a(f"- **{name}**: {why}")
    a("")
    a("## Direction checks")
    a("")
    a("| scenario | far fewer neurons (≥ 10x) | lower time (query) | shorter or equal path | lower mean time (random) |")
    a("| --- | --- | --- | --- | --- |")
    for name, c in doc["checks"].items():
        yes = lambda v: "yes" if v else ("no" if v is not None else "–")  # noqa: E731
        a(f"| {name} | {yes(c['fewer_neurons'])} | {yes(c['lower_time'])} | {yes(c['shorter_path'])} | {yes(c.get('lower_mean_time_random'))} |")
    a("")
    return "\n".join(L)


def _difference(name: str, r: dict, check: dict) -> str:
    f, b = r["flbbinn"], r["binn"]
    p = PAPER[name]
    if not (f["success"] and b["success"]):
        who = [k.upper() for k, v in (("binn", b), ("flbbinn", f)) if not v["success"]]
        return f"- **{name}**: {' and '.join(who)} did not reach the query target within the time limit."
    s = (
        f"- **{name}**: FLBBINN plans with {f['feature_neurons']} feature neurons against BINN's {b['neurons']} "
        f"(paper {p['flbbinn'][0]} against {p['binn'][0]}); its time is {f['mission_time_s']:.1f} s against "
        f"{b['mission_time_s']:.1f} s ({f['mission_time_s'] / b['mission_time_s']:.2f} of BINN's; paper "
        f"{p['flbbinn'][2] / p['binn'][2]:.2f}). "
    )
    if b["mission_time_s"] - b["path_length_m"] > 1.0:
        s += f"BINN stood {b['mission_time_s'] - b['path_length_m']:.1f} s while activity spread to its robot. "
    if check["shorter_path"]:
        s += f"Its path is shorter or equal ({f['path_length_m']:.1f} m against {b['path_length_m']:.1f} m)."
    else:
        s += f"Its path is longer ({f['path_length_m']:.1f} m against {b['path_length_m']:.1f} m): " + _why_longer(r)
    return s
