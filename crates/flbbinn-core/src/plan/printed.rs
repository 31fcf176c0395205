//! Algorithm 3 as the paper prints it: each end joined to its corresponding feature
//! neuron only (the one that represents its cell), the loop run from f_target, and the
//! loop's path returned as it is; and the one reading of the loop that lets it run.
//!
//! The printed loop (Li & Yang 2024, Algorithm 3):
//!
//! ```text
//! C(f_start) = 0; C(f_neig) = +inf; P.init = f_target; f_curr = f_target
//! while f_curr != f_start:
//!     N_neig = find(L(f_curr, f_neig) > 0)
//!     for all f_neig in N_neig:
//!         C_dist = C(f_curr) + L(f_curr, f_neig)
//!         if C_dist < C(f_neig):
//!             C(f_neig) = C_dist; f_neig.parent -> f_curr; f_curr = f_neig; update P
//! return P
//! ```
//!
//! Two printed steps cannot work. The cost is zero at f_start but the loop starts at
//! f_target, whose cost is infinite, so `C_dist` is infinite and no neighbour is ever
//! improved: the loop spins unless f_target is f_start. And `f_curr` moves to each
//! neighbour it improves, in the middle of the loop over the old one's neighbours, so
//! the walk can reach a neuron none of whose neighbours it improves and spin there.
//! [`FeatureParams::loop_as_printed`] runs it as printed, and a plan whose loop would
//! spin fails with [`PlanFailure::DoesNotTerminate`]. Off, the loop is read as the
//! Dijkstra it describes (the fix it needs): `C(f_target) = 0`, and `f_curr` the open
//! neuron of least cost; the parents from f_start back to f_target are the route.

use super::{Plan, PlanFailure};
use crate::features::FeatureSet;
use crate::field::Field;
use crate::geom::dist;
use crate::grid::Cell;
use crate::visibility::cells_see_each_other;

/// Algorithm 3 from `start` to `goal` with each end joined to its corresponding feature
/// neuron (its representative); with
/// [`FeatureParams::string_pull`](crate::features::FeatureParams::string_pull) (ours)
/// straight when they see each other and the route string-pulled.
pub(super) fn plan(set: &FeatureSet, field: &Field, start: Cell, goal: Cell) -> Result<Plan, PlanFailure> {
    let on = |c: Cell| c.0 < set.width() && c.1 < set.height() && field.activity(c) >= 0.0;
    if !on(start) {
        return Err(PlanFailure::StartBlocked);
    }
    if !on(goal) {
        return Err(PlanFailure::GoalBlocked);
    }
    let params = set.params();
    if !params.plan_incomplete && !set.all_represented(field) {
        return Err(PlanFailure::Incomplete);
    }
    if params.string_pull && cells_see_each_other(field, start, goal) {
        return Ok(Plan {
            waypoints: vec![start, goal],
            via: Vec::new(),
            corners: 0,
            length: dist(start, goal),
            searched_cells: 0,
        });
    }
    // the corresponding feature neurons: a cell with none sees no feature neuron
    let (Some(fs), Some(ft)) = (set.representative(start), set.representative(goal)) else {
        return Err(PlanFailure::NoPath);
    };
    let route = if params.loop_as_printed {
        printed_loop(set, fs, ft)?
    } else {
        dijkstra_loop(set, fs, ft)?
    };
    // start, the route's neurons from f_start to f_target, goal
    let mut nodes: Vec<(Cell, Option<usize>)> = vec![(start, None)];
    for &id in &route {
        nodes.push((set.cell(id).expect("live feature neuron"), Some(id)));
    }
    nodes.push((goal, None));
    nodes.dedup_by(|b, a| {
        a.0 == b.0 && {
            // an end on its own neuron's cell: keep the neuron's id
            a.1 = a.1.or(b.1);
            true
        }
    });
    if params.string_pull {
        let sees = |a: usize, b: usize| match (nodes[a].1, nodes[b].1) {
            (Some(i), Some(h)) => set.connected(i, h),
            _ => cells_see_each_other(field, nodes[a].0, nodes[b].0),
        };
        let kept = super::pull_string(nodes.len(), sees);
        nodes = kept.into_iter().map(|k| nodes[k]).collect();
    }
    let waypoints: Vec<Cell> = nodes.iter().map(|n| n.0).collect();
    let length = waypoints.windows(2).map(|w| dist(w[0], w[1])).sum();
    Ok(Plan {
        via: nodes.iter().filter_map(|n| n.1).collect(),
        waypoints,
        corners: 0,
        length,
        searched_cells: 0,
    })
}

/// The printed loop, step for step, from `ft` (f_target) to `fs` (f_start): the ids of
/// the walk's path from f_start to f_target, or [`PlanFailure::DoesNotTerminate`] when
/// a pass of the loop changes nothing (it would then repeat for ever) or the walk runs
/// past every bound a terminating walk keeps (each pass lowers a cost; `n^2` passes).
/// `L(f_curr, f_neig)` reads the matrix as printed: 0 where the two are not connected.
fn printed_loop(set: &FeatureSet, fs: usize, ft: usize) -> Result<Vec<usize>, PlanFailure> {
    let n = set.id_count();
    let mut cost = vec![f64::INFINITY; n];
    let mut parent = vec![usize::MAX; n];
    cost[fs] = 0.0;
    let mut curr = ft;
    let matrix = |g: usize, h: usize| set.edges(g).find(|&(k, _)| k == h).map_or(0.0, |(_, d)| d);
    let mut passes = 0usize;
    while curr != fs {
        // N_neig is found once, for the f_curr at the head of the pass
        let neig: Vec<usize> = set.edges(curr).map(|(h, _)| h).collect();
        let mut changed = false;
        for f_neig in neig {
            let c_dist = cost[curr] + matrix(curr, f_neig);
            if c_dist < cost[f_neig] {
                cost[f_neig] = c_dist;
                parent[f_neig] = curr;
                curr = f_neig;
                changed = true;
            }
        }
        passes += 1;
        if !changed || passes > n.saturating_mul(n).max(1) {
            return Err(PlanFailure::DoesNotTerminate);
        }
    }
    // P: from f_start back along the parents to f_target
    let mut path = vec![fs];
    let mut at = fs;
    while at != ft {
        at = parent[at];
        if at == usize::MAX || path.len() > n {
            return Err(PlanFailure::DoesNotTerminate);
        }
        path.push(at);
    }
    Ok(path)
}

/// The loop read as a Dijkstra from `ft` (f_target, cost 0) over the feature matrix,
/// `f_curr` the open neuron of least cost, until f_start is taken: the ids from f_start
/// along the parents to f_target.
fn dijkstra_loop(set: &FeatureSet, fs: usize, ft: usize) -> Result<Vec<usize>, PlanFailure> {
    let adj: Vec<Vec<(usize, f64)>> = (0..set.id_count()).map(|id| set.edges(id).collect()).collect();
    let (mut path, _) = crate::search::graph::dijkstra(&adj, ft, fs).ok_or(PlanFailure::NoPath)?;
    path.reverse();
    Ok(path)
}
