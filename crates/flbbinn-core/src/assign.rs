//! Task assignment: the paper's activity comparison, equations (9)-(11), the optimal
//! (Hungarian) assignment on path distances that is reported beside it, and the
//! sequential single-item auction, a standard multi-robot task-allocation baseline.

use pathfinding::kuhn_munkres::kuhn_munkres_min;
use pathfinding::matrix::Matrix;

use crate::field::ActivityKey;

/// Assigns each target to the robot with the highest activity in that target's field
/// (equation (11)). `activity[c][i]` is robot `i`'s activity in target `c`'s field,
/// `None` where robot `i` is unavailable. No robot with positive activity yet leaves the
/// target unassigned (`None`); a tie for the maximum goes to the lowest robot index (the
/// paper does not say: left unassigned, a tie between two idle robots standing
/// symmetrically about a target lasts for ever).
pub fn by_activity(activity: &[Vec<Option<ActivityKey>>]) -> Vec<Option<usize>> {
    activity
        .iter()
        .map(|row| {
            let positive = row.iter().map(|k| k.filter(|k| k.ln_positive().is_some()));
            first_best(positive, |a, b| a.cmp(b))
        })
        .collect()
}

/// Assigns each target to the robot with the shortest distance to it (`dist[c][i]`,
/// `None` where robot `i` is unavailable or has no path): FLBBINN's comparison of
/// feature-matrix plan lengths. No robot with a path leaves the target unassigned; a
/// tie goes to the lowest robot index.
pub fn by_distance(dist: &[Vec<Option<f64>>]) -> Vec<Option<usize>> {
    dist.iter()
        .map(|row| first_best(row.iter().copied(), |a, b| b.total_cmp(a)))
        .collect()
}

/// The index of the best value (`better(a, b) == Greater` when `a` beats `b`), the
/// first of equals; `None` when there is no value.
fn first_best<K: Copy>(
    row: impl Iterator<Item = Option<K>>,
    better: impl Fn(&K, &K) -> std::cmp::Ordering,
) -> Option<usize> {
    let mut best: Option<(K, usize)> = None;
    for (i, k) in row.enumerate() {
        let Some(k) = k else { continue };
        if best.is_none_or(|(b, _)| better(&k, &b) == std::cmp::Ordering::Greater) {
            best = Some((k, i));
        }
    }
    best.map(|(_, i)| i)
}

/// The minimum-total-distance assignment of targets to robots, each robot taking at most
/// `ceil(targets / robots)` targets. `dist[c][i]` is the path distance from robot `i` to
/// target `c` (`inf` when unreachable). Returns the robot of each target (`None` when no
/// robot can reach it) and the total distance.
pub fn optimal(dist: &[Vec<f64>]) -> (Vec<Option<usize>>, f64) {
    let q = dist.len();
    if q == 0 {
        return (Vec::new(), 0.0);
    }
    let m = dist[0].len();
    if m == 0 {
        return (vec![None; q], 0.0);
    }
    let slots = q.div_ceil(m);
    let finite_max = dist
        .iter()
        .flatten()
        .copied()
        .filter(|d| d.is_finite())
        .fold(0.0_f64, f64::max);
    // Scaled to integers (1e-6 cell) for the exact integer Hungarian method; an
    // unreachable pair costs more than any feasible assignment.
    let scale = 1e6;
    let big = ((finite_max + 1.0) * scale * (q as f64 + 1.0)).min(1e15) as i64;
    let cols = m * slots;
    let mut mat = Matrix::new(q, cols, 0i64);
    for (c, row) in dist.iter().enumerate() {
        for col in 0..cols {
            let d = row[col % m];
            mat[(c, col)] = if d.is_finite() { (d * scale).round() as i64 } else { big };
        }
    }
    let (_, cols_of) = kuhn_munkres_min(&mat);
    let mut total = 0.0;
    let out = cols_of
        .iter()
        .enumerate()
        .map(|(c, &col)| {
            let i = col % m;
            let d = dist[c][i];
            if d.is_finite() {
                total += d;
                Some(i)
            } else {
                None
            }
        })
        .collect();
    (out, total)
}

/// A robot's place in a sequential auction: what it has committed to so far.
#[derive(Debug, Clone, PartialEq)]
pub struct Bidder {
    /// Whether it may bid (it has not broken down).
    pub live: bool,
    /// The path distance of its commitments: from where it is through the targets it
    /// holds, in their order.
    pub committed: f64,
    /// The path distance from the end of its commitments (its last target, or where it
    /// is when it holds none) to each open target, in the order of `open`; `inf` where
    /// it has no way there or may not take it.
    pub to_open: Vec<f64>,
}

/// The sequential single-item auction, MiniMax bids (Lagoudakis et al., "Auction-based
/// multi-robot routing", RSS 2005): in each round every robot bids, for every open
/// target, its commitments plus the path distance from their end to that target; the
/// lowest bid of all wins, the target is appended to the winner's sequence, and the
/// winner's distances from the new end are the rows of `between` (`between[a][b]`: from
/// open target `a` to open target `b`, both indices into the open targets). Ties go to
/// the lower target, then the lower robot. Returns (open index, robot) in the order won;
/// a target no robot can reach is left out.
pub fn sequential_auction(bidders: &mut [Bidder], between: &[Vec<f64>]) -> Vec<(usize, usize)> {
    let q = between.len();
    let mut open = vec![true; q];
    let mut won = Vec::with_capacity(q);
    loop {
        let mut best: Option<(f64, usize, usize)> = None;
        for k in (0..q).filter(|&k| open[k]) {
            for (i, b) in bidders.iter().enumerate().filter(|(_, b)| b.live) {
                let bid = b.committed + b.to_open[k];
                if bid.is_finite() && best.is_none_or(|(v, _, _)| bid < v) {
                    best = Some((bid, k, i));
                }
            }
        }
        let Some((_, k, i)) = best else { break };
        open[k] = false;
        let b = &mut bidders[i];
        b.committed += b.to_open[k];
        b.to_open.clone_from(&between[k]);
        won.push((k, i));
    }
    won
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bidder(committed: f64, to_open: Vec<f64>) -> Bidder {
        Bidder {
            live: true,
            committed,
            to_open,
        }
    }

    #[test]
    fn auction_bids_commitments_plus_distance() {
        // robot 0 at x = 0, robot 1 at x = 10; targets at x = 1, 2, 3 on a line: robot 0
        // wins 1 (bid 1), then 2 (1 + 1 = 2 beats robot 1's 8), then 3 (3 beats 7)
        let pos = [1.0, 2.0, 3.0];
        let between: Vec<Vec<f64>> = pos
            .iter()
            .map(|a| pos.iter().map(|b| f64::abs(a - b)).collect())
            .collect();
        let mut b = vec![bidder(0.0, vec![1.0, 2.0, 3.0]), bidder(0.0, vec![9.0, 8.0, 7.0])];
        assert_eq!(sequential_auction(&mut b, &between), vec![(0, 0), (1, 0), (2, 0)]);
        assert!((b[0].committed - 3.0).abs() < 1e-12);
        // commitments count: robot 0 already holds 6 m of work, so robot 1 takes the far
        // target; robot 0 the nearest (a tie of 7, to the lower target), and the middle
        // one (a tie of 8, to the lower robot)
        let mut b = vec![bidder(6.0, vec![1.0, 2.0, 3.0]), bidder(0.0, vec![9.0, 8.0, 7.0])];
        let won = sequential_auction(&mut b, &between);
        assert_eq!(won, vec![(0, 0), (2, 1), (1, 0)]);
        // a robot that broke down does not bid; a target nobody reaches is left out
        let mut b = vec![
            Bidder {
                live: false,
                ..bidder(0.0, vec![1.0, 1.0, f64::INFINITY])
            },
            bidder(0.0, vec![4.0, 5.0, f64::INFINITY]),
        ];
        let between = vec![vec![0.0, 1.0, f64::INFINITY]; 3];
        assert_eq!(sequential_auction(&mut b, &between), vec![(0, 1), (1, 1)]);
    }

    #[test]
    fn distance_comparison_takes_the_minimum_and_the_first_of_a_tie() {
        let got = by_distance(&[
            vec![Some(3.0), Some(2.0), None],
            vec![Some(1.0), Some(1.0)],
            vec![None, None],
            vec![None, Some(5.0), Some(5.0)],
        ]);
        assert_eq!(got, vec![Some(1), Some(0), None, Some(1)]);
    }

    #[test]
    fn optimal_balances_and_minimises() {
        // two robots, two targets: crossing is worse than straight
        let d = vec![vec![1.0, 10.0], vec![10.0, 1.0]];
        let (a, t) = optimal(&d);
        assert_eq!(a, vec![Some(0), Some(1)]);
        assert!((t - 2.0).abs() < 1e-9);
        // unreachable target stays unassigned
        let d = vec![vec![f64::INFINITY, f64::INFINITY], vec![3.0, 1.0]];
        let (a, _) = optimal(&d);
        assert_eq!(a[0], None);
        assert_eq!(a[1], Some(1));
    }

    #[test]
    fn optimal_matches_brute_force_with_balanced_loads() {
        let mut s: u64 = 7;
        let mut rnd = || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (s >> 33) as f64 / (1u64 << 31) as f64 * 50.0
        };
        for q in 1usize..=6 {
            for m in 1usize..=3 {
                let d: Vec<Vec<f64>> = (0..q).map(|_| (0..m).map(|_| rnd()).collect()).collect();
                let cap = q.div_ceil(m);
                // every assignment of q targets to m robots with at most cap each
                let mut best = f64::INFINITY;
                for code in 0..m.pow(q as u32) {
                    let (mut c, mut load, mut cost) = (code, vec![0; m], 0.0);
                    for row in &d {
                        let i = c % m;
                        c /= m;
                        load[i] += 1;
                        cost += row[i];
                    }
                    if load.iter().all(|&l| l <= cap) {
                        best = best.min(cost);
                    }
                }
                let (a, total) = optimal(&d);
                assert!((total - best).abs() < 1e-4, "q {q} m {m}: {total} vs {best}");
                assert!(a.iter().all(|x| x.is_some()));
            }
        }
    }
}
