"""The report's figures: each scenario's worked example (the feature neurons by the
paper's rules and by ours, with the query's paths), the parameter figure, the random
variants' ratios per method, Fig. 4 (the same rescue at three sigma) and Fig. 6 (Chi
et al.'s connection against FLBBINN's on a narrow gap)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .. import _core, plots, results, sim
from .._io import safe_name, save_figure
from ..baselines.chi import gap_example
from ..maps import planning_blocked
from ..scenario import Scenario, build_scenario
from .methods import COMPARED, SHORT
from .paper import TABLE1
from .variants import load_data

PARAMETER_SETS = [(10.0, 1.0), (30.0, 1.0), (10.0, 0.1), (10.0, 5.0)]


def parameter_figure(path: Path, out: Path) -> dict:
    """Steady landscapes of the static map with all targets for the paper's (A, mu)."""
    sc = build_scenario(load_data(path), path)
    m = sc.map
    fig, axes = plots.subplots(2, 2, figsize=(10, 9.4))
    info = {}
    blocked = planning_blocked(m, max(r.radius_m for r in sc.spec.robots))
    for ax, (a, mu) in zip(axes.flat, PARAMETER_SETS):
        params = {**sc.spec.field_dict(), "A": a, "mu": mu}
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
    save_figure(fig, out, dpi=100)
    return info


def scenario_figures(sc: Scenario, run: dict, figdir: Path) -> list[str]:
    """A scenario's worked example: the feature neurons learned by the paper's rules and
    by ours (each with its query path beside BINN's), the mission's trajectories and
    the landscape; returns their paths relative to the report."""
    name = safe_name(sc.name)
    docs, maps, row = run["docs"], run["maps"], run["row"]
    files = [figdir / f"{name}-features-paper.png", figdir / f"{name}-features.png", figdir / f"{name}-trajectories.png", figdir / f"{name}-landscape.png"]
    for f, rules, method in ((files[0], "paper", "paper_early"), (files[1], "ours", "ours")):
        doc = dict(docs[rules])
        # the query's paths as the tables have them (the paper's rules below R_rep = 1)
        start, goal = sim.query_ends(sc)
        q: dict = {"start_m": list(start), "target_m": list(goal)}
        q["binn"] = {"path_m": row["binn"]["path_m"], "path_length_m": row["binn"]["path_length_m"], "success": row["binn"]["success"]}
        r = row[method]
        q["flbbinn"] = {k: r[k] for k in ("path_m", "path_length_m", "success", "rules", "fallback", "fallback_cause", "replans")}
        doc["query"] = q
        label = results.query_method(q["flbbinn"], "FLBBINN (the paper's method, fixed loop, planned below R_rep = 1)" if method == "paper_early" else None)
        plots.feature_neurons(sc, doc, maps[rules].landscape(), f, label=label)
    plots.trajectories(sc, docs["ours"], files[2])
    act, ln_pos = sim.landscape(sc)
    plots.landscape_heatmap(sc, act, ln_pos, files[3])
    return [f"figures/{f.name}" for f in files]


def ratio_figure(tables: dict, out: Path) -> None:
    """Per scenario and FLBBINN method, its query time and path over BINN's, over the
    random seeds (below 1: better than BINN)."""
    names = [n for n in TABLE1 if n in tables]
    fig, axes = plots.subplots(1, 2, figsize=(12, 4.4))
    colors = {"printed": "tab:red", "paper": "tab:orange", "paper_early": "tab:olive", "paper_a5": "tab:brown", "chi": "tab:purple", "ours": "tab:green"}
    shown = [m for m in COMPARED if all(m in tables[n]["summary"] for n in names)]
    width = 0.8 / len(shown)
    for ax, key, label in zip(axes, ("mission_time_s", "path_length_m"), ("time", "path length")):
        for k, m in enumerate(shown):
            data = []
            for n in names:
                rows = tables[n]["rows"]
                data.append([r[m][key] / r["binn"][key] for r in rows if r[m]["success"] and r["binn"]["success"] and r["binn"][key]] or [np.nan])
            pos = np.arange(len(names)) + (k - (len(shown) - 1) / 2) * width
            bp = ax.boxplot(data, positions=pos, widths=width * 0.9, showmeans=True, patch_artist=True, manage_ticks=False)
            for b in bp["boxes"]:
                b.set_facecolor(colors[m])
                b.set_alpha(0.6)
            ax.plot([], [], "s", color=colors[m], label=SHORT[m])
        ax.set_xticks(np.arange(len(names)), names, rotation=20)
        ax.axhline(1.0, color="k", lw=0.8, ls=":")
        ax.set_ylabel(f"FLBBINN / BINN {label}")
        ax.legend(fontsize=8)
    fig.suptitle("Random variants: each method over BINN per query (below 1: better than BINN)", fontsize=10)
    fig.tight_layout()
    save_figure(fig, out, dpi=110)


def sigma_figure(sc: Scenario, runs: dict, out: Path) -> None:
    """Fig. 4: one robot rescuing one target at each sigma, under the paper's method
    (left: its robot climbs (7)) and under ours (right: a plan over the learned neurons
    through the safety landscape), each path's length and clearances in the legend.
    `runs`: the Fig. 4 document (`fig4.fig4`); `sc`: its scenario."""
    m = sc.map
    colors = {"-1.5": "tab:blue", "-0.5": "tab:red", "-0.1": "tab:green"}
    fig, axes = plots.subplots(1, 2, figsize=(13, 13 * m.height / m.width / 2 + 1.6))
    titles = {"paper": "the paper's method: the robot climbs (7), β = {beta:g}", "ours": "ours: a plan through the safety landscape"}
    start, goal = sim.query_ends(sc)
    for ax, name in zip(axes, ("paper", "ours")):
        plots._draw_map(ax, sc)
        beta = next(iter(runs[name].values()))["beta"]
        for s, r in runs[name].items():
            if not r["path_m"]:
                continue
            xy = np.array(r["path_m"])
            clear = "–" if r["mean_clearance_near_m"] is None else f"{r['mean_clearance_near_m']:.2f}"
            low = "–" if r["min_clearance_m"] is None else f"{r['min_clearance_m']:.2f}"
            how = f", {r['fallback_cause']}" if r["fallback_cause"] else ""
            ax.plot(
                xy[:, 0],
                xy[:, 1],
                "-",
                color=colors.get(s, "k"),
                lw=1.8,
                label=f"σ = {s}: {r['path_length_m']:.1f} m, clearance mean {clear} / min {low} m{how}",
            )
        ax.plot(*start, "s", ms=9, color="k")
        ax.plot(*goal, "*", ms=14, color="gold", mec="k")
        ax.legend(loc="upper left", fontsize=7.5, framealpha=0.92)
        ax.set_title(titles[name].format(beta=beta), fontsize=10)
    fig.suptitle(
        f"Fig. 4: one robot, one target at three σ (clearance: robot footprint to the nearest obstacle, mean over the points within {runs['near_m']:g} m)",
        fontsize=10,
    )
    fig.tight_layout()
    save_figure(fig, out, dpi=120)


def gap_figure(cmp: dict, out: Path) -> None:
    """Fig. 6: Chi et al.'s connection against the neural-activity connection on the
    hand-made gap map: the same four neurons, each method's matrix and its robot's way."""
    grid, cells, _ = gap_example()
    fig, axes = plots.subplots(1, 2, figsize=(11, 4.9))
    for ax, key, title in zip(axes, ("chi", "flbbinn"), ("Chi et al.: segment clear of the grown obstacles", "FLBBINN: segment clear of the safety ring too")):
        v = cmp[key]
        ax.imshow(np.where(grid.blocked, 0.15, 1.0), origin="lower", extent=grid.extent_m(), cmap="gray", vmin=0, vmax=1, interpolation="nearest")
        ring = (v["landscape"] < 0) & ~grid.blocked
        ax.imshow(np.ma.masked_where(~ring, ring), origin="lower", extent=grid.extent_m(), cmap="autumn", alpha=0.35, interpolation="nearest")
        pos = np.array([grid.cell_center(i, j) for i, j in cells])
        for a, b in v["edges"]:
            ax.plot(pos[[a, b], 0], pos[[a, b], 1], "-", color="tab:cyan", lw=1.5)
        ax.plot(pos[:, 0], pos[:, 1], "o", ms=9, mfc="tab:red", mec="k")
        for k, p in enumerate(pos):
            ax.annotate(f"N{k + 1}", p, xytext=(4, 4), textcoords="offset points", fontsize=9)
        path = np.array(v["path_m"])
        ax.plot(
            path[:, 0],
            path[:, 1],
            "-",
            color="tab:green",
            lw=2.2,
            label=f"{v['path_length_m']:.2f} m, clearance {v['min_clearance_m']:.2f} m, {v['narrow_passes']} narrow gap(s)",
        )
        ax.plot(*grid.cell_center(*cmp["start"]), "s", ms=9, color="tab:green", mec="k")
        ax.plot(*grid.cell_center(*cmp["goal"]), "*", ms=14, color="gold", mec="k")
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.legend(loc="upper right", fontsize=8)
        ax.set_aspect("equal")
    fig.suptitle("Fig. 6: N1 and N2 see each other through a 0.8 m gap (a 0.6 m robot); Chi et al. join them, FLBBINN does not", fontsize=10)
    fig.tight_layout()
    save_figure(fig, out, dpi=110)
