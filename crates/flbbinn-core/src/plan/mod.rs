//! Fast path planning over the feature matrix, Algorithm 3 of Li & Yang (2024): straight
//! when start and goal see each other; otherwise each joins the feature neurons it sees,
//! the feature graph is searched for the shortest way, and the way is shortened by
//! string pulling. Every segment of the result is collision-free through the landscape.
//!
//! * this file: Algorithm 3 ([`plan`]) with our joins of every neuron an end sees, and
//!   string pulling;
//! * [`printed`]: Algorithm 3 as the paper prints it (each end joined to its
//!   corresponding neuron, the loop from f_target), and the fix its loop needs to run;
//! * [`route`]: the shortest way through the graph (the paper's search, and the same
//!   optimum read from the index);
//! * [`index`]: the planning index (ours: tables, sight rows, the corner graph), owned
//!   apart from the learned set;
//! * [`additions`]: ours, each behind a switch of
//!   [`FeatureParams`](crate::features::FeatureParams): local joins (`join_radius`) and
//!   corners (`corners`).

pub mod additions;
pub mod index;
mod printed;
pub mod route;

use std::cell::OnceCell;

use crate::features::FeatureSet;
use crate::field::Field;
use crate::geom::dist;
use crate::grid::Cell;
use crate::visibility::cells_see_each_other;
use additions::corners::CornerSearch;
use additions::join::{join, with_local_way};
pub use index::PlanIndex;
use index::NOT_A_NEURON;

/// How many of the next vertices of a plan string pulling tries to reach from each
/// kept one.
pub const PULL_AHEAD: usize = 32;

/// Why a feature-matrix plan failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlanFailure {
    /// The start is off the map or has negative activity.
    StartBlocked,
    /// The goal is off the map or has negative activity.
    GoalBlocked,
    /// No chain of collision-free segments through the feature graph joins them.
    NoPath,
    /// The feature matrix is not established: R_rep < 1 and
    /// [`FeatureParams::plan_incomplete`](crate::features::FeatureParams::plan_incomplete)
    /// is off (the paper's rule; its robots use BINN until R_rep = 1).
    Incomplete,
    /// Algorithm 3's loop as printed
    /// ([`FeatureParams::loop_as_printed`](crate::features::FeatureParams::loop_as_printed))
    /// would run for ever: a pass of it changed nothing (`plan/printed.rs`).
    DoesNotTerminate,
}

/// A plan over the feature matrix: waypoints (cells, start and goal included), the
/// feature neurons it uses (ids) and its length in cells.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    pub waypoints: Vec<Cell>,
    pub via: Vec<usize>,
    /// Waypoints that are corners of the free space
    /// ([`FeatureParams::corners`](crate::features::FeatureParams::corners)).
    pub corners: usize,
    pub length: f64,
    /// Grid cells the local searches of `join_radius` looked at (0 for a plan over the
    /// feature graph alone): with the feature neurons, what it cost.
    pub searched_cells: usize,
}

/// Algorithm 3 from `start` to `goal` over `set`, its checks reading `field` (the
/// landscape the set was learned on, as it is now). Ours, with `join_radius`: an end
/// inside the ring (beside a wall, where the robot fits) first steps out of it on the
/// grid. With `join_visible` (ours) each end joined to every neuron it sees, `index` brought to the set's state first and its
/// parts built as the plan needs them; without, as printed (`plan/printed.rs`). Then our
/// local join (`join_radius`), unless the plan ran over a corner graph with the
/// corners' siblings (`additions/corners.rs`), which holds the ways that search looks
/// for.
pub fn plan(
    set: &FeatureSet,
    index: &mut PlanIndex,
    field: &Field,
    start: Cell,
    goal: Cell,
) -> Result<Plan, PlanFailure> {
    index.follow(set);
    plan_shared(set, index, field, start, goal)
}

/// [`plan`] over an index shared with other threads: `index` is read, never changed
/// (its parts are built once, by whichever plan asks first). An index not brought to
/// `set`'s state by [`PlanIndex::follow`] is not read: the plan then builds what it
/// needs for itself (the same plan, slower).
pub fn plan_shared(
    set: &FeatureSet,
    index: &PlanIndex,
    field: &Field,
    start: Cell,
    goal: Cell,
) -> Result<Plan, PlanFailure> {
    if !index.follows(set) {
        let mut own = PlanIndex::new();
        own.follow(set);
        return plan_shared(set, &own, field, start, goal);
    }
    // ours (`join_radius`): an end inside the ring steps out of it on the grid first
    let head = additions::join::out_of_ring(set, field, start);
    let tail = additions::join::out_of_ring(set, field, goal);
    if head.is_none() && tail.is_none() {
        return plan_between(set, index, field, start, goal);
    }
    let s = head.as_ref().map_or(start, |(w, _)| *w.last().expect("non-empty"));
    let g = tail.as_ref().map_or(goal, |(w, _)| *w.last().expect("non-empty"));
    let inner = if s == g {
        Plan {
            waypoints: vec![s],
            via: Vec::new(),
            corners: 0,
            length: 0.0,
            searched_cells: 0,
        }
    } else {
        plan_between(set, index, field, s, g)?
    };
    let mut waypoints: Vec<Cell> = head.as_ref().map_or(vec![], |(w, _)| w[..w.len() - 1].to_vec());
    waypoints.extend(&inner.waypoints);
    if let Some((w, _)) = &tail {
        waypoints.extend(w.iter().rev().skip(1));
    }
    let searched = head.as_ref().map_or(0, |h| h.1) + tail.as_ref().map_or(0, |t| t.1);
    Ok(Plan {
        length: waypoints.windows(2).map(|w| dist(w[0], w[1])).sum(),
        waypoints,
        searched_cells: inner.searched_cells + searched,
        ..inner
    })
}

/// [`plan`] between two ends out of the ring (or that stay in it).
fn plan_between(
    set: &FeatureSet,
    index: &PlanIndex,
    field: &Field,
    start: Cell,
    goal: Cell,
) -> Result<Plan, PlanFailure> {
    let graph = if set.params().join_visible {
        plan_graph(set, index, field, start, goal)
    } else {
        printed::plan(set, field, start, goal)
    };
    // a corner graph with its siblings holds the taut ways the local join looks for
    let taut = set.params().corners && index.built_corner_graph().is_some_and(|c| c.siblings());
    if taut && graph.is_ok() {
        return graph;
    }
    with_local_way(set, field, start, goal, graph)
}

/// (cell, feature id, index in the tables or the searched corner graph)
type Node = (Cell, Option<usize>, Option<usize>);

fn plan_graph(
    set: &FeatureSet,
    index: &PlanIndex,
    field: &Field,
    start: Cell,
    goal: Cell,
) -> Result<Plan, PlanFailure> {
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
    // the free bits of the sight rows or the corner graph when they are built already
    // (asking for them here would build the tables for plans that need none)
    let built = match index.built_corner_graph() {
        Some(c) if params.corners => Some(c.free()),
        _ => index.built_sight().map(|v| &v.free),
    };
    let clear = |a: Cell, b: Cell| match built {
        Some(bits) => bits.clear(a, b),
        None => cells_see_each_other(field, a, b),
    };
    if params.string_pull && clear(start, goal) {
        return Ok(Plan {
            waypoints: vec![start, goal],
            via: Vec::new(),
            corners: 0,
            length: dist(start, goal),
            searched_cells: 0,
        });
    }
    // With `corners`, the graph over the neurons and the corners, when built; else the
    // tables and sight rows over the neurons, asked for only by a plan that needs them
    // (a plan after a change that needs neither builds neither). A corner graph
    // searched per query has neither tables nor rows.
    let corner_once = OnceCell::new();
    let corner_graph = || *corner_once.get_or_init(|| index.corner_graph(set, field, false));
    let tables = || match corner_graph() {
        Some(c) => c.tabled().map(|(t, _)| t),
        None if params.connect_nearest == 0 => index.tables(set),
        None => None,
    };
    let sight_once = OnceCell::new();
    let sight = || {
        *sight_once.get_or_init(|| match corner_graph() {
            Some(c) => c.tabled().map(|(_, v)| v),
            None => tables().and_then(|_| index.sight(set, field, false)),
        })
    };
    let corner_rows = || corner_graph().and_then(|c| c.tabled()).map(|(_, v)| v);
    // the vertices a cell sees in a searched corner graph (one shadowcast; kept for the
    // start and the goal, which a join asks and the route then reads)
    let searched = || corner_graph().and_then(|c| c.searched());
    let ends = [(start, OnceCell::new()), (goal, OnceCell::new())];
    let view = |c: &CornerSearch, p: Cell| -> std::borrow::Cow<'_, [(usize, f64)]> {
        match ends.iter().find(|(e, _)| *e == p) {
            Some((_, kept)) => kept.get_or_init(|| c.visible(p)).as_slice().into(),
            None => c.visible(p).into(),
        }
    };
    let sees_corner = |p: Cell| searched().is_some_and(|c| !view(c, p).is_empty());
    let (head, c1) = join(set, field, &sight, &corner_rows, &sees_corner, start, goal);
    let (mut tail, c2) = join(set, field, &sight, &corner_rows, &sees_corner, goal, start);
    tail.reverse();
    let (s, g) = (*head.last().expect("non-empty"), tail[0]);
    let plain = |cells: &[Cell]| cells.iter().map(|&c| (c, None, None)).collect::<Vec<Node>>();
    // vertex v of the tables or the searched graph, whose ids name its neuron
    let vertex = |cells: &[Cell], ids: &[usize], v: usize| -> Node {
        (cells[v], Some(ids[v]).filter(|&i| i != NOT_A_NEURON), Some(v))
    };
    let mut nodes = plain(&head);
    if clear(s, goal) {
        // the way out of the start already sees the goal
        nodes.push((goal, None, None));
    } else if clear(start, g) {
        nodes = plain(&[start]);
        nodes.extend(plain(&tail));
    } else if clear(s, g) {
        nodes.extend(plain(&tail));
    } else {
        match (tables(), sight(), searched()) {
            (_, _, Some(c)) => {
                let r = c.route(&view(c, s), &view(c, g), g)?;
                nodes.extend(r.into_iter().map(|v| vertex(&c.cells, &c.ids, v)));
            }
            (Some(t), v, None) => {
                let r = match v {
                    Some(v) => route::by_sight(t, v, s, g)?,
                    None => route::by_table(t, field, s, g)?,
                };
                nodes.extend(r.into_iter().map(|v| vertex(&t.cells, &t.ids, v)));
            }
            (None, _, None) => {
                let r = route::by_search(set, field, s, g)?;
                nodes.extend(
                    r.into_iter()
                        .map(|i| (set.cell(i).expect("live feature neuron"), Some(i), None)),
                );
            }
        }
        nodes.extend(tail.iter().map(|&c| (c, None, None)));
    }
    // Two feature neurons see each other exactly when the feature matrix connects them
    // (kept so through every change), so between two of the route's neurons the answer
    // is a lookup; so it is between a cell and a vertex of the tables with the sight
    // rows; only two cells (or vertices without rows) walk a sight line.
    let sees = |a: usize, b: usize| {
        let ((ca, ia, da), (cb, ib, db)) = (nodes[a], nodes[b]);
        if let (Some(i), Some(h)) = (ia, ib) {
            return set.connected(i, h);
        }
        match sight() {
            Some(v) => {
                let row = |c: Cell, d: usize| v.of(c).binary_search(&(d as u16)).is_ok();
                match (da, db) {
                    (_, Some(d)) => row(ca, d),
                    (Some(d), None) => row(cb, d),
                    (None, None) => v.clear(ca, cb),
                }
            }
            None => clear(ca, cb),
        }
    };
    let kept = if params.string_pull {
        pull_string(nodes.len(), sees)
    } else {
        (0..nodes.len()).collect()
    };
    let mut waypoints: Vec<Cell> = kept.iter().map(|&k| nodes[k].0).collect();
    if params.corners {
        for i in 1..waypoints.len().saturating_sub(1) {
            let k = kept[i];
            if nodes[k].1.is_none() && nodes[k].2.is_some() {
                waypoints[i] = taut_bend(waypoints[i - 1], waypoints[i], waypoints[i + 1], &on, &clear);
            }
        }
    }
    let via: Vec<usize> = kept.iter().filter_map(|&k| nodes[k].1).collect();
    let corners = kept
        .iter()
        .filter(|&&k| nodes[k].1.is_none() && nodes[k].2.is_some())
        .count();
    let length = waypoints.windows(2).map(|w| dist(w[0], w[1])).sum();
    Ok(Plan {
        waypoints,
        via,
        corners,
        length,
        searched_cells: c1 + c2,
    })
}

/// The bend of a plan at corner cell `c` between `a` and `b`, moved to a sibling of
/// `c` when that is shorter: the taut way round an obstacle's corner point may bend,
/// with cell-centre vertices, at either free cell beside the blocked one instead of the
/// diagonal one the corner graph holds (`plan/additions/corners.rs`). A sibling is a
/// free cell that touches both `c` and a blocked diagonal neighbour of `c`; it replaces
/// `c` only when it sees `a` and `b`, so the plan stays collision-free and only gets
/// shorter.
fn taut_bend(a: Cell, c: Cell, b: Cell, free: &impl Fn(Cell) -> bool, clear: &impl Fn(Cell, Cell) -> bool) -> Cell {
    let at = |dx: i64, dy: i64| {
        let (x, y) = (c.0 as i64 + dx, c.1 as i64 + dy);
        (x >= 0 && y >= 0).then_some((x as usize, y as usize))
    };
    let mut best = (dist(a, c) + dist(c, b), c);
    for (dx, dy) in [(1, 1), (1, -1), (-1, 1), (-1, -1)] {
        // only a blocked diagonal (off the map's far side counts) has siblings
        if at(dx, dy).is_none_or(free) {
            continue;
        }
        for s in [at(dx, 0), at(0, dy)].into_iter().flatten() {
            let through = dist(a, s) + dist(s, b);
            if through < best.0 - 1e-12 && free(s) && clear(a, s) && clear(s, b) {
                best = (through, s);
            }
        }
    }
    best.1
}

/// String pulling of a way of `n` vertices whose neighbours see each other: from each
/// kept vertex, a jump to the farthest of the next [`PULL_AHEAD`] it sees. Dropping a
/// vertex whose neighbours see each other never lengthens the way. (Looking at every
/// later vertex cost a sight line per pair: a 3 000-cell way through the 512 x 512
/// maze has a hundred vertices.) Returns the indices kept, first and last included.
fn pull_string(n: usize, sees: impl Fn(usize, usize) -> bool) -> Vec<usize> {
    let mut kept = vec![0];
    let mut at = 0;
    while at + 1 < n {
        let next = (at + 1..n.min(at + 1 + PULL_AHEAD))
            .rev()
            .find(|&j| j == at + 1 || sees(at, j))
            .expect("the next vertex is always visible");
        kept.push(next);
        at = next;
    }
    kept
}

#[cfg(test)]
mod tests;
