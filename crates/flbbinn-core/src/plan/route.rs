//! The routers of Algorithm 3: the shortest way from a start to a goal that do not see
//! each other, through the feature neurons each sees and the feature graph.
//!
//! `by_search` is the paper's loop written as a correct Dijkstra over the feature
//! graph with both ends joined to the neurons they see. `by_table` and `by_sight`
//! are ours: the same optimum read from the planning index's all-pairs tables and sight
//! rows ([`super::index`]) instead of searched (equal ways may break ties differently).

use super::index::{Sight, Tables};
use super::PlanFailure;
use crate::features::FeatureSet;
use crate::field::Field;
use crate::geom::dist;
use crate::grid::Cell;
use crate::search::MinItem;
use crate::visibility::cells_see_each_other;

/// The vertices (dense indices of the tables) of the shortest way from `s` to `g`
/// (which do not see each other) through the neurons each sees, read from the
/// all-pairs tables. With `h(v)`
/// the shortest way from neuron v to `g` through a neuron `g` sees (the tables' rows
/// of those neurons), the best way is the least `|s - v| + h(v)` over the neurons v
/// that `s` sees: tried in that order, the first that `s` sees is it. Every way
/// through a neuron j is at least `|s - j| + |j - g|`, so the neurons `g` might
/// see are taken in that order, and the search stops once that bound reaches the
/// best way found: most neurons need no sight line at all. The result is the
/// optimum of a search of the graph with both ends joined to every neuron they see.
pub(crate) fn by_table(t: &Tables, field: &Field, s: Cell, g: Cell) -> Result<Vec<usize>, PlanFailure> {
    const UNKNOWN: u8 = 0;
    const SEEN: u8 = 1;
    const HIDDEN: u8 = 2;
    let n = t.cells.len();
    // a heap, not a sort: usually only the first few are taken
    let mut cands: std::collections::BinaryHeap<MinItem> = (0..n)
        .map(|j| MinItem(dist(s, t.cells[j]) + dist(t.cells[j], g), j))
        .collect();
    let mut h = vec![f64::INFINITY; n];
    let mut exit = vec![usize::MAX; n];
    let mut from_s = vec![UNKNOWN; n];
    // the least |s - v| + h(v) over the neurons s sees, for the h of the moment
    let best_start = |h: &[f64], from_s: &mut [u8]| -> Option<(f64, usize)> {
        let mut order: std::collections::BinaryHeap<MinItem> = (0..n)
            .filter(|&v| h[v].is_finite() && from_s[v] != HIDDEN)
            .map(|v| MinItem(dist(s, t.cells[v]) + h[v], v))
            .collect();
        while let Some(MinItem(d, v)) = order.pop() {
            if from_s[v] == UNKNOWN {
                from_s[v] = if cells_see_each_other(field, s, t.cells[v]) {
                    SEEN
                } else {
                    HIDDEN
                };
            }
            if from_s[v] == SEEN {
                return Some((d, v));
            }
        }
        None
    };
    let mut best: Option<(f64, usize)> = None;
    let (mut joined, mut check_at) = (0usize, 1usize);
    loop {
        let done = cands.peek().is_none_or(|c| best.is_some_and(|(u, _)| c.0 >= u));
        if !done {
            let MinItem(_, j) = cands.pop().expect("not done");
            if !cells_see_each_other(field, g, t.cells[j]) {
                continue;
            }
            let dj = dist(g, t.cells[j]);
            for (v, &d) in t.paths.to(j).iter().enumerate() {
                if d + dj < h[v] {
                    h[v] = d + dj;
                    exit[v] = j;
                }
            }
            joined += 1;
            // the start side is asked again each time the goal's neurons double
            if joined < check_at {
                continue;
            }
            check_at *= 2;
        }
        // h only falls, so an earlier best stays an upper bound
        best = best_start(&h, &mut from_s).or(best);
        if done {
            break;
        }
    }
    let (_, v) = best.ok_or(PlanFailure::NoPath)?;
    let path = t.paths.path(v, exit[v]).expect("h(v) is finite");
    Ok(path)
}

/// The same route as [`by_table`], with the neurons `s` and `g`
/// see read from their sight rows: the least `|s - v| + d(v, j) + |j - g|` over the
/// pairs of them.
pub(crate) fn by_sight(t: &Tables, sight: &Sight, s: Cell, g: Cell) -> Result<Vec<usize>, PlanFailure> {
    let (vs, vg) = (sight.of(s), sight.of(g));
    let ds: Vec<f64> = vs.iter().map(|&v| dist(s, t.cells[v as usize])).collect();
    // Every way through j is at least |s - j| + |j - g|: the neurons g sees are taken
    // in that order and the rest skipped once it passes the best way (each skipped
    // one is a table row less to read). Of equal ways the one first in row order is
    // kept, as a plain scan of the rows would.
    let mut order: Vec<(f64, usize)> = vg
        .iter()
        .enumerate()
        .map(|(pj, &j)| {
            let c = t.cells[j as usize];
            (dist(s, c) + dist(c, g), pj)
        })
        .collect();
    order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    // (length, position in vg, position in vs)
    let mut best: Option<(f64, usize, usize)> = None;
    for (bound, pj) in order {
        // a margin for rounding: the bound is a sum of other distances
        if best.is_some_and(|(b, _, _)| bound - 1e-9 > b) {
            break;
        }
        let j = vg[pj] as usize;
        let (row, dj) = (t.paths.to(j), dist(t.cells[j], g));
        for (pv, (&v, &dv)) in vs.iter().zip(&ds).enumerate() {
            let d = dv + row[v as usize] + dj;
            if d.is_finite() && best.is_none_or(|(b, bj, bv)| d < b || (d == b && (pj, pv) < (bj, bv))) {
                best = Some((d, pj, pv));
            }
        }
    }
    let best = best.map(|(d, pj, pv)| (d, vs[pv] as usize, vg[pj] as usize));
    let (_, v, j) = best.ok_or(PlanFailure::NoPath)?;
    let path = t.paths.path(v, j).expect("d(v, j) is finite");
    Ok(path)
}

/// The same route by Dijkstra over the feature graph with both ends joined (each
/// end to every neuron it sees, or to its `connect_nearest` nearest).
pub(crate) fn by_search(set: &FeatureSet, field: &Field, s: Cell, g: Cell) -> Result<Vec<usize>, PlanFailure> {
    // vertices: feature ids, then the two ends (= n, n + 1)
    let n = set.id_count();
    let mut adj: Vec<Vec<(usize, f64)>> = (0..n).map(|id| set.edges(id).collect()).collect();
    adj.push(Vec::new());
    adj.push(Vec::new());
    let live = set.neurons();
    for (v, p) in [(n, s), (n + 1, g)] {
        // nearest first, so that `connect_nearest` keeps the nearest it sees
        let mut order: Vec<(f64, usize, Cell)> = live.iter().map(|&(id, c)| (dist(p, c), id, c)).collect();
        order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let cap = match set.params().connect_nearest {
            0 => usize::MAX,
            k => k,
        };
        let mut joined = 0;
        for (d, id, c) in order {
            if joined == cap {
                break;
            }
            if cells_see_each_other(field, p, c) {
                adj[v].push((id, d));
                adj[id].push((v, d));
                joined += 1;
            }
        }
    }
    let (path, _) = crate::search::graph::dijkstra(&adj, n, n + 1).ok_or(PlanFailure::NoPath)?;
    Ok(path[1..path.len() - 1].to_vec())
}
