//! Our addition to Algorithm 3 (switch [`FeatureParams::join_radius`]): local joins.
//! An end of a plan that sees no feature neuron walks a short way through non-negative
//! cells to one that does (the paper's rule fails such a plan, and the robot falls back
//! to BINN), and ends near each other are also joined by the shortest way through the
//! box around them when the graph's plan fails or bends far from the straight line (the
//! graph is learned from where robots drove, and may not hold the short way).
//!
//! [`FeatureParams::join_radius`]: crate::features::FeatureParams::join_radius

use crate::features::additions::chain::BRIDGE_MARGIN;
use crate::features::FeatureSet;
use crate::field::safety::free_window;
use crate::field::Field;
use crate::geom::dist;
use crate::grid::Cell;
use crate::plan::index::Sight;
use crate::plan::{Plan, PlanFailure};
use crate::search::local::local_path;
use crate::visibility::cells_see_each_other;

/// `graph`, the plan over the feature graph from `start` to `goal`, or the shortest way
/// through the box around them when they lie within `join_radius` of each other and it
/// is shorter, and the graph's plan fails or is more than 1.1 times the straight line.
pub(crate) fn with_local_way(
    set: &FeatureSet,
    field: &Field,
    start: Cell,
    goal: Cell,
    graph: Result<Plan, PlanFailure>,
) -> Result<Plan, PlanFailure> {
    let r = set.params().join_radius;
    let straight = dist(start, goal);
    let detour = match &graph {
        Ok(p) => p.length > 1.1 * straight,
        Err(PlanFailure::NoPath) => true,
        Err(_) => false,
    };
    if r == 0 || straight > r as f64 || !detour {
        return graph;
    }
    let margin = (r / 4).max(BRIDGE_MARGIN);
    match (local_path(field, start, goal, margin), graph) {
        (Some((w, cells)), g) => {
            let length: f64 = w.windows(2).map(|p| dist(p[0], p[1])).sum();
            let searched = cells + g.as_ref().map_or(0, |p| p.searched_cells);
            match g {
                Ok(p) if p.length <= length => Ok(Plan {
                    searched_cells: searched,
                    ..p
                }),
                _ => Ok(Plan {
                    waypoints: w,
                    via: Vec::new(),
                    corners: 0,
                    length,
                    searched_cells: searched,
                }),
            }
        }
        (None, g) => g,
    }
}

/// The cells from `p` to the nearest cell (by 8-connected path through non-negative
/// cells, within `join_radius` cells of `p`) that sees a feature
/// neuron (or, with `corner_rows`, the corner graph's rows, a corner) or (when
/// `other` is that near) `other`; just `[p]` when `p` sees one itself or no such
/// cell is near.
pub(crate) fn join<'s>(
    set: &FeatureSet,
    field: &Field,
    sight: &dyn Fn() -> Option<&'s Sight>,
    corner_rows: &dyn Fn() -> Option<&'s Sight>,
    sees_corner: &dyn Fn(Cell) -> bool,
    p: Cell,
    other: Cell,
) -> (Vec<Cell>, usize) {
    // A cell sees some feature neuron exactly when it has a representative (the
    // nearest neuron it sees, kept up to date by every change of the set), so the
    // search asks the representation instead of walking sight lines to every neuron.
    // With the corners, a cell joins when its row holds a corner too.
    let sees_a_neuron =
        |c: Cell| set.sees_a_neuron(c.1 * set.width() + c.0) || corner_rows().is_some_and(|v| !v.of(c).is_empty());
    let r = set.params().join_radius;
    // `other` is looked for only when it lies within the radius of `p`: a sight line
    // from every cell looked at to a far end cost most of a plan's time (maze512:
    // two thirds), and the way to a far end goes through the graph anyway.
    let near = other.0.abs_diff(p.0) <= r && other.1.abs_diff(p.1) <= r;
    let sees = |c: Cell| c == other || sees_a_neuron(c) || (near && cells_see_each_other(field, c, other));
    if r == 0 || sees_a_neuron(p) || sees_corner(p) {
        return (vec![p], 0);
    }
    // a far `other`: the way to the nearest cell that sees a neuron is known (not
    // bounded by the radius, and never longer than the windows' way)
    if let Some(v) = if near { None } else { sight() } {
        let path = v.walk(p);
        let walked = path.len();
        return (path, walked);
    }
    // Within join_radius, the nearest cell that sees a neuron or `other`; failing
    // that (a pocket the robots never saw into, deeper than the radius), windows of
    // twice the size, up to the whole map, searched for a cell that sees a neuron
    // (or `other` itself), without sight lines to `other`, which cost one walk per
    // cell looked at.
    let mut searched = 0;
    let mut radius = r;
    loop {
        let Some((window, (x0, y0))) = free_window(
            field,
            (p.0.saturating_sub(radius), p.1.saturating_sub(radius)),
            (p.0 + radius, p.1 + radius),
        ) else {
            return (vec![p], searched);
        };
        searched += window.width() * window.height();
        let local = (p.0 - x0, p.1 - y0);
        // outward from p, stopping at the first cell accepted
        let found = if radius == r {
            crate::search::dijkstra::nearest(&window, local, |c| sees((c.0 + x0, c.1 + y0)))
        } else {
            crate::search::dijkstra::nearest(&window, local, |c| {
                let c = (c.0 + x0, c.1 + y0);
                c == other || sees_a_neuron(c)
            })
        };
        if let Some((path, _)) = found {
            return (path.into_iter().map(|(i, j)| (i + x0, j + y0)).collect(), searched);
        }
        let covers =
            p.0 <= radius && p.1 <= radius && p.0 + radius >= set.width() - 1 && p.1 + radius >= set.height() - 1;
        if covers {
            return (vec![p], searched);
        }
        radius *= 2;
    }
}

/// How far (cells) an end inside the ring looks for a cell out of it.
pub(crate) const OUT_OF_RING: usize = 16;

/// Ours, with `join_radius`: the way out of the ring from an end that stands in it
/// (free on the planning grid, negative in the landscape: beside a wall, where the
/// robot fits but a segment from it could pass a corner too close): the shortest
/// 8-connected grid way, no corner cut, through the planning grid's free cells to the
/// nearest non-negative cell within [`OUT_OF_RING`] cells, both ends included, and
/// the cells it searched. `None` for an end out of the ring, an obstacle, or with no
/// way out near.
pub(crate) fn out_of_ring(set: &FeatureSet, field: &Field, p: Cell) -> Option<(Vec<Cell>, usize)> {
    let free = |c: Cell| field.input(c) != crate::field::kernel::INPUT_INHIBIT;
    if set.params().join_radius == 0
        || p.0 >= set.width()
        || p.1 >= set.height()
        || !free(p)
        || field.activity(p) >= 0.0
    {
        return None;
    }
    let r = OUT_OF_RING.min(set.params().join_radius);
    let (x0, y0) = (p.0.saturating_sub(r), p.1.saturating_sub(r));
    let (x1, y1) = ((p.0 + r).min(set.width() - 1), (p.1 + r).min(set.height() - 1));
    let (w, h) = (x1 - x0 + 1, y1 - y0 + 1);
    let mask: Vec<bool> = (0..w * h).map(|k| !free((x0 + k % w, y0 + k / w))).collect();
    let window = crate::grid::Grid::from_blocked(w, h, 1.0, (0.0, 0.0), mask).ok()?;
    let (path, _) = crate::search::dijkstra::nearest(&window, (p.0 - x0, p.1 - y0), |c| {
        field.activity((c.0 + x0, c.1 + y0)) >= 0.0
    })?;
    Some((path.into_iter().map(|(i, j)| (i + x0, j + y0)).collect(), w * h))
}
