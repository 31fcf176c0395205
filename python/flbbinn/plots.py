"""Figures: the map with trajectories, and the activity landscape as a heat map and a
3-D surface, like the paper's figures. matplotlib is imported here only."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from . import results as res
from ._io import save_figure
from .maps import UNKNOWN, OccupancyMap
from .scenario import Scenario
from .sim import ActivityLandscape, world_at

if TYPE_CHECKING:
    from matplotlib.figure import Figure

# matplotlib is imported when a figure is made, not with this module: `flbbinn --help`
# and every command that draws nothing start without it


def _figure(**kw) -> Figure:
    from matplotlib.figure import Figure

    return Figure(**kw)


def _line(**kw):
    from matplotlib.lines import Line2D

    return Line2D([], [], **kw)


ROBOT_COLORS = ["tab:blue", "tab:red", "tab:green", "tab:purple", "tab:orange", "tab:brown", "tab:pink", "tab:cyan"]


def subplots(nrows: int = 1, ncols: int = 1, figsize: tuple[float, float] = (6.4, 4.8), **kw) -> tuple[Figure, Any]:
    """A figure and its axes (as `matplotlib.pyplot.subplots` gives them), made without
    pyplot: no backend is chosen or switched (a notebook's stays as it is), nothing is
    registered with pyplot, and the figure is freed with its last reference."""
    fig = _figure(figsize=figsize)
    return fig, fig.subplots(nrows, ncols, **kw)


def _new_or_given(ax, figsize: tuple[float, float]):
    """The axes to draw on: `ax` (its figure), or those of a new figure."""
    if ax is not None:
        return ax.figure, ax
    return subplots(figsize=figsize)


def _finish(fig: Figure, path: Path | None, dpi: int) -> Figure:
    """Lays out the figure and writes it to `path` when one is given."""
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path, dpi=dpi, bbox_inches="tight")
    return fig


#: the grey of unknown cells (obstacles dark, free space white)
UNKNOWN_GRAY = 0.62


def _crop_to_known(ax, m: OccupancyMap) -> None:
    """On a map with unknown cells (a ROS map round a building), the view keeps to the
    known cells and a margin of a twentieth of their span (at least two cells), and
    later drawing does not widen it; the map's keys (obstacle, unknown) join the
    legend."""
    from matplotlib.patches import Rectangle

    unknown = m.occupancy == UNKNOWN
    if not unknown.any() or unknown.all():
        return
    jj, ii = np.nonzero(~unknown)
    x0, x1, y0, y1 = m.extent_m()
    r = m.resolution_m
    margin = max(2 * r, 0.05 * max(int(np.ptp(ii)) + 1, int(np.ptp(jj)) + 1) * r)
    ax.set_xlim(max(x0, x0 + ii.min() * r - margin), min(x1, x0 + (ii.max() + 1) * r + margin))
    ax.set_ylim(max(y0, y0 + jj.min() * r - margin), min(y1, y0 + (jj.max() + 1) * r + margin))
    ax.set_autoscale_on(False)
    # keys of the map for the legend (empty patches: they draw nothing on the map)
    for color, label in ((0.15, "obstacle"), (UNKNOWN_GRAY, "unknown")):
        ax.add_patch(Rectangle((x0, y0), 0, 0, facecolor=str(color), edgecolor="0.3", lw=0.5, label=label))


def _draw_map(ax, scenario: Scenario, results: dict | None = None, t: float | None = None) -> None:
    """The static obstacles (dark), unknown cells (grey; the view cropped to the known
    part), and the changing obstacles (orange) as they were at time `t` of the run (its
    end by default), with each moving disc's way (dashed)."""
    m = scenario.map
    unknown = m.occupancy == UNKNOWN
    ax.imshow(
        np.where(unknown, UNKNOWN_GRAY, np.where(m.blocked, 0.15, 1.0)),
        origin="lower",
        extent=m.extent_m(),
        cmap="gray",
        vmin=0,
        vmax=1,
        interpolation="nearest",
    )
    _crop_to_known(ax, m)
    if scenario.dynamics is not None and results is not None:
        when = results["totals"]["end_time_s"] if t is None else t
        dyn = world_at(scenario, when, results["events"]) & ~m.blocked
        ax.imshow(np.ma.masked_where(~dyn, dyn), origin="lower", extent=m.extent_m(), cmap="Oranges", vmin=0, vmax=1.3, interpolation="nearest")
        for d in scenario.dynamics["discs"]:
            (ax_, ay), (bx, by) = d["from_m"], d["to_m"]
            ax.plot([ax_, bx], [ay, by], "--", color="tab:orange", lw=1)
            from matplotlib.patches import Circle

            ax.add_patch(Circle((ax_, ay), d["lambda_m2"] ** 0.5, fill=False, ls=":", color="tab:orange"))
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")


def _legend(ax, extra: list[tuple[Any, str]]) -> None:
    """A legend of the labelled lines and `extra` marks (handle, label), outside the
    map on the right so that it covers no data."""
    handles, labels = ax.get_legend_handles_labels()
    for h, label in extra:
        handles.append(h)
        labels.append(label)
    ax.legend(handles, labels, loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8, framealpha=0.9, borderaxespad=0.0)


def _mark(marker: str, color: str, ms: float = 9, mec: str = "k", ls: str = "none"):
    return _line(marker=marker, color=color, ms=ms, mec=mec, ls=ls)


def trajectories(scenario: Scenario, results: dict, path: Path | None = None, ax=None) -> Figure:
    """The map, each robot's trajectory with its start, and the numbered targets, on
    `ax` (or a new figure); written to `path` when given. Returns the figure."""
    m = scenario.map
    fig, ax = _new_or_given(ax, (8.2, 6.4 * m.height / max(m.width, 1) + 0.6))
    _draw_map(ax, scenario, results)
    for r in results["robots"]:
        color = ROBOT_COLORS[r["index"] % len(ROBOT_COLORS)]
        tr = np.array(r["trajectory"])
        ax.plot(tr[:, 1], tr[:, 2], "-", color=color, lw=1.6, label=f"{r['name']}: {r['path_length_m']:.1f} m")
        ax.plot(tr[0, 1], tr[0, 2], "s", color=color, ms=8, mec="k")
    for t in results["targets"]:
        x, y = t["position_m"]
        ok = t["rescued_by"] is not None
        ax.plot(x, y, "*", ms=13, color="gold" if ok else "white", mec="k")
        ax.annotate(str(t["index"] + 1), (x, y), xytext=(4, 4), textcoords="offset points", fontsize=8)
    tot = results["totals"]
    status = "success" if tot["success"] else "FAILED"
    ax.set_title(
        f"{scenario.name}: {tot['rescued']}/{tot['targets']} rescued, {tot['collisions']} collisions ({status})",
        fontsize=10,
    )
    _legend(ax, [(_mark("s", "0.7"), "robot start"), (_mark("*", "gold", 13), "target, rescued"), (_mark("*", "white", 13), "target, not rescued")])
    return _finish(fig, path, 130)


def _log10_positive(ln_pos: np.ndarray) -> tuple[np.ndarray, float]:
    """log10 of the positive activity with non-positive cells set to a floor below it."""
    lg = ln_pos / np.log(10.0)
    finite = lg[np.isfinite(lg)]
    floor = float(np.floor(finite.min())) - 1 if finite.size else -1.0
    return np.where(np.isfinite(lg), lg, floor), floor


def landscape_heatmap(scenario: Scenario, activity: np.ndarray, ln_pos: np.ndarray, path: Path | None = None, axes=None) -> Figure:
    """Two panels: the activity itself, and log10 of its positive part (the structure the
    robots climb, which spans hundreds of orders of magnitude far from the targets), on
    `axes` (two axes of one figure, or a new figure); written to `path` when given."""
    m = scenario.map
    aspect = m.height / max(m.width, 1)
    if axes is None:
        fig, axes = subplots(1, 2, figsize=(12.5, 5.6 * aspect + 0.9))
    else:
        fig = axes[0].figure
    lg, floor = _log10_positive(ln_pos)
    panels = [(activity, "neural activity ζ", "viridis"), (lg, "log10 ζ (ζ > 0; obstacles at the floor)", "magma")]
    for ax, (img, label, cmap) in zip(axes, panels):
        im = ax.imshow(img, origin="lower", extent=m.extent_m(), cmap=cmap, interpolation="nearest")
        fig.colorbar(im, ax=ax, label=label, shrink=0.85)
        for t in scenario.targets_m:
            ax.plot(*t, "*", ms=9, color="cyan", mec="k")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_aspect("equal")
    p = scenario.spec.field_dict()
    fig.suptitle(
        f"{scenario.name}: steady activity landscape, all targets (cyan stars) (A={p['A']:g}, μ={p['mu']:g}, β={p['beta']:g}, σ={p['sigma']:g})", fontsize=10
    )
    return _finish(fig, path, 110)


def landscape_surface(scenario: Scenario, ln_pos: np.ndarray, path: Path | None = None, ax=None) -> Figure:
    """3-D surface of log10 of the positive activity: a cone rises at every target. On
    `ax` (3-D axes) or a new figure; written to `path` when given."""
    m = scenario.map
    x0, x1, y0, y1 = m.extent_m()
    xs = np.linspace(x0, x1, m.width, endpoint=False) + m.resolution_m / 2
    ys = np.linspace(y0, y1, m.height, endpoint=False) + m.resolution_m / 2
    X, Y = np.meshgrid(xs, ys)
    lg, _ = _log10_positive(ln_pos)
    if ax is None:
        fig = _figure(figsize=(7.5, 5.5))
        ax = fig.add_subplot(projection="3d")
    else:
        fig = ax.figure
    step = max(1, max(m.width, m.height) // 150)
    ax.plot_surface(X[::step, ::step], Y[::step, ::step], lg[::step, ::step], cmap="magma", linewidth=0, antialiased=False, rstride=1, cstride=1)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("log10 ζ")
    ax.view_init(elev=35, azim=-120)
    ax.set_title(f"{scenario.name}: activity landscape (log10 of positive activity)", fontsize=10)
    return _finish(fig, path, 120)


def feature_neurons(scenario: Scenario, results: dict, landscape: np.ndarray, path: Path | None = None, label: str | None = None, ax=None) -> Figure:
    """Feature neurons numbered on the map with the edges of the feature matrix, the
    safety ring they keep out of, the robots' trajectories, and the query's heuristic
    path beside its BINN path, like the paper's figures. The legend names what drove the
    query (`label`, by default `results.query_method`: e.g. "FLBBINN (ours), then BINN
    (no_path)" after a fallback); the title names the rules the features were learned by.
    On `ax` or a new figure; written to `path` when given."""
    m = scenario.map
    fig, ax = _new_or_given(ax, (8.6, 6.8 * m.height / max(m.width, 1) + 0.6))
    _draw_map(ax, scenario, results)
    ring = (landscape < 0) & ~m.blocked
    ax.imshow(np.ma.masked_where(~ring, ring), origin="lower", extent=m.extent_m(), cmap="autumn", alpha=0.35, interpolation="nearest")
    for k, r in enumerate(results["robots"]):
        tr = np.array(r["trajectory"])
        ax.plot(tr[:, 1], tr[:, 2], "-", color="0.6", lw=0.8, label="robots' trajectories (learning)" if k == 0 else None)
    feats = results["features"]
    pos = np.array([n["position_m"] for n in feats["feature_neurons"]]).reshape(-1, 2)
    mat = np.array(feats["feature_matrix_m"])
    for g in range(len(pos)):
        for h in range(g + 1, len(pos)):
            if mat.size and mat[g, h] > 0:
                ax.plot(pos[[g, h], 0], pos[[g, h], 1], "-", color="tab:cyan", lw=0.5, alpha=0.6)
    ax.plot(pos[:, 0], pos[:, 1], "o", ms=7, mfc="tab:red", mec="k", label="feature neuron (numbered)")
    for n in feats["feature_neurons"]:
        ax.annotate(str(n["number"]), n["position_m"], xytext=(3, 3), textcoords="offset points", fontsize=7)
    q = results.get("query")
    if q:
        if q["binn"].get("path_m"):
            b = np.array(q["binn"]["path_m"])
            ax.plot(b[:, 0], b[:, 1], "--", color="tab:purple", lw=1.5, label=f"BINN {q['binn']['path_length_m']:.1f} m")
        if q["flbbinn"].get("success"):
            f = np.array(q["flbbinn"]["path_m"])
            label = label or res.query_method(q["flbbinn"])
            ax.plot(f[:, 0], f[:, 1], "-", color="tab:green", lw=2.2, label=f"{label} {q['flbbinn']['path_length_m']:.1f} m")
        ax.plot(*q["start_m"], "s", ms=9, color="tab:green", mec="k", label="query start")
        ax.plot(*q["target_m"], "*", ms=14, color="gold", mec="k", label="query target")
    ring_mark = _line(marker="s", ls="none", ms=9, color="red", alpha=0.35)
    _legend(ax, [(_line(color="tab:cyan", lw=1), "feature matrix edge"), (ring_mark, "safety ring (activity < 0)")])
    ax.set_title(
        f"{scenario.name}{' (the paper rules)' if feats.get('rules') == 'paper' else ''}: {len(pos)} feature neurons, R_rep = {feats['final_representativeness']:.3f} (shaded: the safety ring, activity < 0)",
        fontsize=9,
    )
    return _finish(fig, path, 130)


def animate(scenario: Scenario, results: dict, path: Path, frames: int = 80, fps: int = 8, progress: Callable[[int, int], None] | None = None) -> Path:
    """A GIF of a run: the activity landscape of the targets still waiting (steady state
    in the world of that moment, log scale), static and changing obstacles, the robots
    with their trails, the targets (gold once rescued) and the feature neurons as they
    appear and go, with axes in metres, the robots' names and the time. `frames` evenly
    spaced instants from the start to the end."""
    from matplotlib.animation import PillowWriter

    m = scenario.map
    end = max(results["totals"]["end_time_s"], 1e-9)
    times = np.linspace(0.0, end, frames)
    trajs = [np.array(r["trajectory"]) for r in results["robots"]]
    changes = (results.get("features") or {}).get("neuron_changes", [])
    fig, ax = subplots(figsize=(6.4, 5.2 * m.height / max(m.width, 1) + 0.7))
    names = [r["name"] for r in results["robots"]]
    writer = PillowWriter(fps=fps)
    activity = ActivityLandscape(scenario, results)

    def landscape_at(t: float):
        lg = activity.at(t)
        return (None if lg is None else _log10_positive(lg * np.log(10.0))[0]), world_at(scenario, t, results["events"])

    with writer.saving(fig, str(path), dpi=80):
        for k, t in enumerate(times):
            ax.clear()
            lg, world = landscape_at(t)
            if lg is not None:
                ax.imshow(lg, origin="lower", extent=m.extent_m(), cmap="magma", interpolation="nearest", alpha=0.9)
            ax.imshow(np.ma.masked_where(~m.blocked, m.blocked), origin="lower", extent=m.extent_m(), cmap="gray_r", vmin=0, vmax=1.2, interpolation="nearest")
            dyn = world & ~m.blocked
            if dyn.any():
                ax.imshow(np.ma.masked_where(~dyn, dyn), origin="lower", extent=m.extent_m(), cmap="Oranges", vmin=0, vmax=1.3, interpolation="nearest")
            live: dict = {}
            for ch in changes:
                if ch["time_s"] <= t + 1e-9:
                    if ch["cell"] is None:
                        live.pop(ch["id"], None)
                    else:
                        live[ch["id"]] = ch["cell"]
            if live:
                pts = np.array([m.cell_center(i, j) for i, j in live.values()])
                ax.plot(pts[:, 0], pts[:, 1], "o", ms=4, mfc="tab:cyan", mec="k", mew=0.5)
            for tg in results["targets"]:
                done = tg["time_s"] is not None and tg["time_s"] <= t
                ax.plot(*tg["position_m"], "*", ms=10, color="gold" if done else "white", mec="k")
            for i, tr in enumerate(trajs):
                seen = tr[tr[:, 0] <= t + 1e-9]
                color = ROBOT_COLORS[i % len(ROBOT_COLORS)]
                ax.plot(seen[:, 1], seen[:, 2], "-", color=color, lw=1.2)
                ax.plot(seen[-1, 1], seen[-1, 2], "o", ms=7, color=color, mec="w", label=names[i])
            ax.set_xlim(m.extent_m()[0], m.extent_m()[1])
            ax.set_ylim(m.extent_m()[2], m.extent_m()[3])
            ax.set_aspect("equal")
            ax.set_xlabel("x (m)", fontsize=8)
            ax.set_ylabel("y (m)", fontsize=8)
            ax.tick_params(labelsize=7)
            _legend(ax, [(_mark("*", "gold", 10), "rescued"), (_mark("*", "white", 10), "waiting"), (_mark("o", "tab:cyan", 5), "feature neuron")])
            rescued = sum(tg["time_s"] is not None and tg["time_s"] <= t for tg in results["targets"])
            ax.set_title(f"{scenario.name}  t = {t:5.1f} s  rescued {rescued}/{len(results['targets'])}  feature neurons {len(live)}", fontsize=8)
            fig.tight_layout()
            writer.grab_frame()
            if progress:
                progress(k + 1, frames)
    return path


def plan_on_map(grid: OccupancyMap, plan, feature_map=None, path: Path | None = None, ax=None) -> Figure:
    """A map (world metres) with a plan (`flbbinn.Plan`: its path, start and goal) and,
    given the `flbbinn.FeatureMap` it was planned on, the feature neurons and the edges of
    the feature matrix. On `ax` or a new figure; written to `path` when given."""
    fig, ax = _new_or_given(ax, (8.4, 6.4 * grid.height / max(grid.width, 1) + 0.6))
    ax.imshow(np.where(grid.blocked, 0.15, 1.0), origin="lower", extent=grid.extent_m(), cmap="gray", vmin=0, vmax=1, interpolation="nearest")
    if feature_map is not None:
        pts = feature_map.neurons_m
        mat = feature_map.core.matrix()
        for g, h in zip(*np.nonzero(np.triu(mat, 1))):
            ax.plot(pts[[g, h], 0], pts[[g, h], 1], "-", color="tab:cyan", lw=0.5, alpha=0.6)
        ax.plot(pts[:, 0], pts[:, 1], "o", ms=5, mfc="tab:red", mec="k", mew=0.5, label=f"feature neurons ({len(pts)})")
    p = np.asarray(plan.path_m)
    ax.plot(p[:, 0], p[:, 1], "-", color="tab:green", lw=2.2, label=f"plan by {plan.method}: {plan.length_m:.2f} m")
    ax.plot(*p[0], "s", ms=9, color="tab:green", mec="k", label="start")
    ax.plot(*p[-1], "*", ms=14, color="gold", mec="k", label="goal")
    extra = [(_line(color="tab:cyan", lw=1), "feature matrix edge")] if feature_map is not None else []
    _legend(ax, extra)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    ax.set_title(f"{grid.source.rsplit('/', 1)[-1]}: {len(p)} waypoints, planned in {plan.planning_time_s * 1e3:.2f} ms", fontsize=9)
    return _finish(fig, path, 130)


def sweep_figure(summary: list[dict], path: Path | None = None) -> Figure:
    """A sweep's metrics against each value it varied (``sweep.summary``): mean mission
    time and path length, and the share of runs that succeeded, a panel a varied place."""
    places = list(dict.fromkeys(r["place"] for r in summary))
    fig, axes = subplots(1, len(places), figsize=(4.6 * len(places), 3.8), squeeze=False)
    for ax, place in zip(axes[0], places):
        rs = [r for r in summary if r["place"] == place]
        xs = list(range(len(rs)))
        ax.plot(xs, [r["mission_time_s"] for r in rs], "o-", label="mission time (s)")
        ax.plot(xs, [r["path_length_m"] for r in rs], "s-", label="path length (m)")
        ax.set_xticks(xs, [str(r["value"]) for r in rs])
        ax.set_xlabel(place)
        ax.set_ylabel("mean over the runs")
        share = ax.twinx()
        share.bar(xs, [r["success"] / r["runs"] for r in rs], alpha=0.15, color="tab:green", label="succeeded (share)")
        share.set_ylim(0, 1.05)
        share.set_ylabel("share succeeded")
        ax.legend(fontsize=8, loc="upper left")
    return _finish(fig, path, 110)
