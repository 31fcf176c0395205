"""Neurons at their own spacing (issue 15): the paper's neurons stand L_n apart (1 m in
its simulations, about 0.1 m on its real map), not one per map pixel. A map of 3 cm
pixels has 11 times as many pixels as neurons 0.1 m apart, and BINN's fields, learning
and the feature graph cost what the neurons cost.

The neural grid is built conservatively from the map's planning grid (the obstacles
already grown by the robot's radius at the map's own resolution): a neuron stands for
`step` x `step` map cells and is blocked when any of them is (cells past the map's edge
count as blocked). A straight way through free neurons therefore crosses only free map
cells. Plans are made over the neural grid and then checked, segment by segment, on the
map's own cells (`bench.validate`, the bench's one path checker, the rule every
planner's path is held to), from the start and goal the user gave; an end whose neuron
is blocked (it lies within a neuron of a wall) joins the nearest free neuron it sees on
the map's cells (and one outside the safety ring where its own lies in it: a plan over
the feature matrix may not end in the ring). Where the coarser grid closes a passage the robot fits through, the plan
falls back to BINN's climb on the map's own cells, so a plan is found wherever the robot
fits.
"""

from __future__ import annotations

import math

import numpy as np

from .bench.validate import check_path
from .maps import OccupancyMap

#: the default spacing, as a share of the robot's radius: a third of a 0.3 m robot's
#: radius is the paper's 0.1 m, and a passage where the robot has 2/3 of its radius to
#: spare keeps a free neuron across it wherever the neurons fall
SPACING_PER_RADIUS = 1.0 / 3.0


def default_spacing_m(robot_radius_m: float) -> float:
    """The neurons' spacing (m) for a robot of `robot_radius_m`: `SPACING_PER_RADIUS`
    of its radius."""
    return SPACING_PER_RADIUS * float(robot_radius_m)


def step_for(resolution_m: float, spacing_m: float) -> int:
    """Map cells a neuron's side stands for: `spacing_m` in cells of `resolution_m`,
    rounded down, at least 1 (one neuron a cell, as before, when the map is coarser than
    the spacing)."""
    return max(1, int(math.floor(spacing_m / resolution_m + 1e-9)))


def neuron_step(resolution_m: float, robot_radius_m: float, spacing_m: float | None = None) -> int:
    """`step_for` the spacing asked for, or by default `default_spacing_m` of the robot."""
    return step_for(resolution_m, default_spacing_m(robot_radius_m) if spacing_m is None else spacing_m)


def coarsen(blocked: np.ndarray, step: int) -> np.ndarray:
    """The neural grid of a planning grid (height, width; row 0 the bottom row): neuron
    (I, J) stands for map cells i in [I step, (I + 1) step) and j likewise, and is
    blocked when any of them is or lies past the map's edge."""
    if step == 1:
        return np.ascontiguousarray(blocked, dtype=bool)
    h, w = blocked.shape
    hh, ww = -(-h // step), -(-w // step)
    padded = np.ones((hh * step, ww * step), dtype=bool)
    padded[:h, :w] = blocked
    return np.ascontiguousarray(padded.reshape(hh, step, ww, step).any(axis=(1, 3)))


def neural_map(grid: OccupancyMap, planning: np.ndarray, step: int) -> OccupancyMap:
    """The neural grid as a map of its own: `coarsen(planning, step)` with cells
    `step` times the map's, at the same origin (obstacles already grown: plan on it with
    a robot radius of 0)."""
    return OccupancyMap.from_blocked(coarsen(planning, step), grid.resolution_m * step, grid.origin_m, source=f"{grid.source} (neurons {step}x{step} cells)")


def neuron_of(cell: tuple[int, int], step: int) -> tuple[int, int]:
    """The neuron a map cell belongs to."""
    return cell[0] // step, cell[1] // step


def neuron_cell(neuron: tuple[int, int], step: int) -> tuple[int, int]:
    """The map cell that stands for a neuron in plans and files: its middle cell (the
    neuron's centre for an odd `step`, the cell above and right of it for an even one),
    free whenever the neuron is."""
    return neuron[0] * step + step // 2, neuron[1] * step + step // 2


def join_end(
    planning: np.ndarray, neurons: np.ndarray, cell: tuple[int, int], step: int, rings: int = 6, avoid: np.ndarray | None = None
) -> tuple[int, int] | None:
    """The neuron an end joins: its own when free (and not in `avoid`, e.g. the safety
    ring, where a plan may not end), else the nearest such one (within `rings` neurons)
    whose cell (`neuron_cell`) the end sees on the map's own cells; None when there is
    none."""
    ni, nj = neuron_of(cell, step)
    hh, ww = neurons.shape
    bad = neurons if avoid is None else neurons | avoid
    if not bad[nj, ni]:
        return ni, nj
    best: tuple[float, tuple[int, int]] | None = None
    for r in range(1, rings + 1):
        for dj in range(-r, r + 1):
            for di in range(-r, r + 1):
                if max(abs(di), abs(dj)) != r:
                    continue
                i, j = ni + di, nj + dj
                if not (0 <= i < ww and 0 <= j < hh) or bad[j, i]:
                    continue
                c = neuron_cell((i, j), step)
                d = math.dist(c, cell)
                if (best is None or d < best[0]) and valid_on_map(planning, cell, c, [cell, c]):
                    best = (d, (i, j))
        if best is not None:
            return best[1]
    return None


def on_map_cells(neuron_path: list[tuple[int, int]], start: tuple[int, int], goal: tuple[int, int], step: int) -> list[tuple[int, int]]:
    """A plan over neurons as map cells, from the map cell `start` to `goal`: the
    user's ends, the neurons' cells (`neuron_cell`) between."""
    out = [start]
    for p in [neuron_cell(n, step) for n in neuron_path] + [goal]:
        if p != out[-1]:
            out.append(p)
    return out


def valid_on_map(planning: np.ndarray, start: tuple[int, int], goal: tuple[int, int], cells: list[tuple[int, int]]) -> bool:
    """Whether the plan is a valid way on the map's own planning cells."""
    return check_path(planning, start, goal, [(float(i), float(j)) for i, j in cells]).valid
