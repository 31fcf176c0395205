"""Fig. 4: one robot rescuing one target at sigma = -1.5, -0.5 and -0.1, under the
paper's method (its robot climbs (7), whose negative ring sigma shapes) and under ours
(a plan over the learned neurons through the safety landscape), on ``fig4.yaml``; and
the beta sweep that chose the paper's beta (``scenario.PAPER_BETA``).

Each run learns from the scenario's mission at its sigma (and beta), then drives the
query, the mission's own way, by one robot from rest (`sim.follow_query`). Clearance is
the gap between the robot's footprint and the nearest obstacle cell of the map, taken
at every point of the driven path: its minimum, and its mean over the points within
`NEAR_M` of an obstacle (where clearance is a choice; in the open it is not).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .. import sim
from ..maps import OccupancyMap
from ..scenario import PAPER_SCENARIOS, Scenario, build_scenario, with_parameters, with_rules
from .variants import load_data

SIGMAS = [-1.5, -0.5, -0.1]
#: the betas the sweep tries (the paper: "a positive constant, beta in [0, 1]")
BETAS = [0.25, 0.5, 1.0]
#: points of a path this near an obstacle (m, footprint to cell) count for the mean
NEAR_M = 3.0
#: Fig. 4's methods: (name in the document, rules); the figure draws the last two
#: (as printed, the loop never runs below R_rep = 1, and its robot climbs as the fixed
#: method's does: the table shows it)
METHODS = [("printed", "printed"), ("paper", "paper"), ("ours", "flbbinn")]


def scenario_path(paper_dir: Path) -> Path:
    """``fig4.yaml`` in `paper_dir`, else the package's copy."""
    p = paper_dir / "fig4.yaml"
    return p if p.is_file() else PAPER_SCENARIOS / "fig4.yaml"


def clearance(m: OccupancyMap, path_m: list, radius_m: float) -> tuple[float | None, float | None]:
    """(minimum, mean within `NEAR_M`) of the gap between a robot of `radius_m` at each
    point of `path_m` and the nearest blocked cell of `m` (m); None for an empty path
    (the mean also where no point comes that near)."""
    if not path_m:
        return None, None
    jj, ii = np.nonzero(m.blocked)
    x0 = m.origin_m[0] + ii * m.resolution_m
    y0 = m.origin_m[1] + jj * m.resolution_m
    p = np.asarray(path_m, dtype=float)[:, :2]
    dx = np.maximum(np.maximum(x0[None, :] - p[:, :1], 0.0), p[:, :1] - x0[None, :] - m.resolution_m)
    dy = np.maximum(np.maximum(y0[None, :] - p[:, 1:], 0.0), p[:, 1:] - y0[None, :] - m.resolution_m)
    gap = np.hypot(dx, dy).min(axis=1) - radius_m
    near = gap[gap < NEAR_M]
    return float(gap.min()), (float(near.mean()) if near.size else None)


def run_one(base: Scenario, rules: str, sigma: float, beta: float | None = None) -> dict:
    """The query of `base` at `sigma` (and `beta`, unset: the rules') by `rules`, after
    learning from its mission: the driven path, its length and clearances."""
    sc = with_parameters(with_rules(base, rules), sigma=sigma, **({"beta": beta} if beta is not None else {}))
    _, fmap = sim.run_learning(sc, with_query=False)
    s, g = sim.query_ends(sc)
    r = sim.follow_query(sc, fmap, s, g)
    radius = max(rb.radius_m for rb in sc.spec.robots)
    low, mean = clearance(sc.map, r["path_m"], radius)
    return {
        "rules": rules,
        "sigma": sigma,
        "beta": sc.spec.field_dict()["beta"],
        "success": bool(r["success"]),
        "path_length_m": r["path_length_m"],
        "min_clearance_m": low,
        "mean_clearance_near_m": mean,
        "fallback_cause": r["fallback_cause"],
        "collisions": r["collisions"],
        "r_rep": r["r_rep"],
        "path_m": r["path_m"],
    }


def fig4(paper_dir: Path) -> dict:
    """Every run of Fig. 4 and of the beta sweep: ``{"paper": {sigma: run}, "ours":
    {sigma: run}, "beta_sweep": {beta: {sigma: run}}}`` (sigma and beta as text)."""
    path = scenario_path(paper_dir)
    base = build_scenario(load_data(path), path)
    out: dict = {"scenario": str(path.name), "near_m": NEAR_M}
    for name, rules in METHODS:
        out[name] = {f"{s:g}": run_one(base, rules, s) for s in SIGMAS}
    out["beta_sweep"] = {f"{b:g}": {f"{s:g}": _no_path(run_one(base, "paper", s, b)) for s in SIGMAS} for b in BETAS}
    return out


def _no_path(run: dict) -> dict:
    return {k: v for k, v in run.items() if k != "path_m"}


def distinct_paths(runs: dict) -> int:
    """How many different paths the runs of one method drove, told apart by their
    length and clearances (to a centimetre)."""
    key = lambda r: tuple(None if r[k] is None else round(r[k], 2) for k in ("path_length_m", "min_clearance_m", "mean_clearance_near_m"))  # noqa: E731
    return len({key(r) for r in runs.values() if r["path_length_m"] is not None})


def ordered_like_the_paper(runs: dict) -> dict:
    """Whether length and clearance follow sigma as in the paper's Fig. 4 (sigma = -1.5
    shortest and closest, -0.1 longest and farthest): each one not falling from sigma
    to sigma and rising overall."""

    def rises(key: str) -> bool:
        v = [runs[f"{s:g}"][key] for s in SIGMAS]
        if any(x is None for x in v):
            return False
        return all(b >= a - 1e-9 for a, b in zip(v, v[1:])) and v[-1] > v[0] + 1e-6

    return {"length": rises("path_length_m"), "clearance": rises("mean_clearance_near_m")}
