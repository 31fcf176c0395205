//! Exact 8-connected shortest paths on a grid: unit orthogonal steps, sqrt 2 diagonal
//! steps, no corner cutting (the metric of the MovingAI `.scen` optimal lengths).

use super::generic::{shortest_paths, Visit};
use crate::grid::{Cell, Grid};

/// Path distance (in cells) from the nearest source to every cell; `inf` where
/// unreachable or blocked.
pub fn distances(grid: &Grid, sources: &[Cell]) -> Vec<f64> {
    let sources = sources
        .iter()
        .filter(|&&s| !grid.is_blocked(s))
        .map(|&s| (grid.index(s), 0.0));
    shortest_paths(
        grid.len(),
        sources,
        |_| 0.0,
        |k| grid.moves(grid.cell_of(k)),
        |_, _, _, _| Visit::Expand,
    )
    .dist
}

/// Octile distance between two cells: the 8-connected length with no obstacles.
pub fn octile(a: Cell, b: Cell) -> f64 {
    let (dx, dy) = (a.0.abs_diff(b.0) as f64, a.1.abs_diff(b.1) as f64);
    dx.max(dy) + (std::f64::consts::SQRT_2 - 1.0) * dx.min(dy)
}

/// The share of the octile distance the early-stopping search takes as its heuristic:
/// below 1, so that a cell on a shortest way has a key below the start's by at least
/// `1e-9` times its distance to the start, far above the keys' rounding.
const HEURISTIC_SHARE: f64 = 1.0 - 1e-9;

/// Shortest 8-connected path between two cells (inclusive), with its length in cells.
///
/// The distances to `goal` by an A* toward `start` (octile heuristic scaled by
/// [`HEURISTIC_SHARE`]), then the descent from `start` over them. Every cell on a
/// shortest way has a key below the start's, so it is settled, with the distance a full
/// Dijkstra gives it, before the search stops at the start: the same path, tie for tie,
/// as the descent over a full Dijkstra from `goal` (property-tested against it), which
/// settled every cell of the map, most for nothing.
pub fn shortest_path(grid: &Grid, start: Cell, goal: Cell) -> Option<(Vec<Cell>, f64)> {
    if grid.is_blocked(start) || grid.is_blocked(goal) {
        return None;
    }
    let ks = grid.index(start);
    let dist = shortest_paths(
        grid.len(),
        [(grid.index(goal), 0.0)],
        |k| HEURISTIC_SHARE * octile(grid.cell_of(k), start),
        |k| grid.moves(grid.cell_of(k)),
        |k, _, _, _| if k == ks { Visit::Stop } else { Visit::Expand },
    )
    .dist;
    descend(grid, &dist, start, goal)
}

/// The way down `dist` (distances to `goal`, exact on every cell of a shortest way)
/// from `start` to `goal`, with its length; `None` when `start` has no way.
fn descend(grid: &Grid, dist: &[f64], start: Cell, goal: Cell) -> Option<(Vec<Cell>, f64)> {
    let d0 = dist[grid.index(start)];
    if !d0.is_finite() {
        return None;
    }
    let mut path = vec![start];
    let mut c = start;
    while c != goal {
        c = grid.cell_of(downhill(grid, dist, c).expect("a finite distance has a way down"));
        path.push(c);
    }
    Some((path, d0))
}

/// The neighbour of `c` (its index) that a shortest way to the sources of `dist` (from
/// [`distances`]) takes next: the least `dist[n] + step` over the moves from `c` (ties:
/// the first move in [`crate::grid::NEIGHBORS8`] order); `None` when no move leads to
/// a finite distance.
pub fn downhill(grid: &Grid, dist: &[f64], c: Cell) -> Option<usize> {
    let mut best = (f64::INFINITY, None);
    for (n, step) in grid.moves(c) {
        let v = dist[n] + step;
        if v < best.0 {
            best = (v, Some(n));
        }
    }
    best.1
}

/// The shortest 8-connected path from `start` to the nearest cell that `accept` takes
/// (ties: the lowest index), searched outward from `start` and stopped there: the path
/// (both ends included) and its length, or `None` when no reachable cell is taken.
pub fn nearest(grid: &Grid, start: Cell, mut accept: impl FnMut(Cell) -> bool) -> Option<(Vec<Cell>, f64)> {
    if grid.is_blocked(start) {
        return None;
    }
    let mut found = None;
    let tree = shortest_paths(
        grid.len(),
        [(grid.index(start), 0.0)],
        |_| 0.0,
        |k| grid.moves(grid.cell_of(k)),
        |k, d, _, _| {
            if accept(grid.cell_of(k)) {
                found = Some((k, d));
                return Visit::Stop;
            }
            Visit::Expand
        },
    );
    let (k, d) = found?;
    Some((tree.path_to(k).into_iter().map(|v| grid.cell_of(v)).collect(), d))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn open_grid_octile_distance() {
        let g = Grid::new(10, 10, 1.0, (0.0, 0.0)).unwrap();
        let d = distances(&g, &[(0, 0)]);
        let k = g.index((7, 3));
        assert!((d[k] - (4.0 + 3.0 * std::f64::consts::SQRT_2)).abs() < 1e-12);
        let (p, len) = shortest_path(&g, (7, 3), (0, 0)).unwrap();
        assert_eq!(p.first(), Some(&(7, 3)));
        assert_eq!(p.last(), Some(&(0, 0)));
        assert!((len - d[k]).abs() < 1e-12);
    }

    #[test]
    fn wall_blocks_and_no_corner_cutting() {
        let mut g = Grid::new(3, 3, 1.0, (0.0, 0.0)).unwrap();
        g.set_blocked((1, 0), true);
        g.set_blocked((0, 1), true);
        let d = distances(&g, &[(0, 0)]);
        assert!(d[g.index((1, 1))].is_infinite());
    }

    #[test]
    fn nearest_stops_at_the_closest_accepted_cell() {
        let mut g = Grid::new(12, 5, 1.0, (0.0, 0.0)).unwrap();
        for j in 0..4 {
            g.set_blocked((5, j), true);
        }
        // accepted: x >= 8; the way goes over the wall's top at (5, 4)
        let (p, len) = nearest(&g, (2, 0), |c| c.0 >= 8).unwrap();
        let d = distances(&g, &[(2, 0)]);
        let best = (0..g.len())
            .filter(|&k| g.cell_of(k).0 >= 8)
            .map(|k| d[k])
            .fold(f64::INFINITY, f64::min);
        assert!((len - best).abs() < 1e-12);
        assert_eq!(p[0], (2, 0));
        assert!(p.last().unwrap().0 >= 8);
        assert!(p.contains(&(5, 4)));
        let steps: f64 = p
            .windows(2)
            .map(|w| {
                if w[0].0 != w[1].0 && w[0].1 != w[1].1 {
                    std::f64::consts::SQRT_2
                } else {
                    1.0
                }
            })
            .sum();
        assert!((steps - len).abs() < 1e-12);
        assert!(nearest(&g, (2, 0), |_| false).is_none());
        assert!(nearest(&g, (5, 0), |_| true).is_none());
    }

    /// The descent over a full Dijkstra from the goal: what `shortest_path` was before
    /// its search stopped early, and must still give tie for tie.
    fn full_descent(grid: &Grid, start: Cell, goal: Cell) -> Option<(Vec<Cell>, f64)> {
        descend(grid, &distances(grid, &[goal]), start, goal)
    }

    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        /// On random grids (open rooms, scattered cells, a quarter to a half blocked)
        /// the goal-directed search gives the full search's path, cell for cell, and
        /// its length to the bit.
        #[test]
        fn the_early_stop_keeps_the_full_searchs_path(
            w in 2usize..40,
            h in 2usize..40,
            density in 0.0f64..0.5,
            seed in 0u64..1_000_000,
        ) {
            let mut g = Grid::new(w, h, 1.0, (0.0, 0.0)).unwrap();
            let mut x = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1;
            let mut next = || {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                x
            };
            for k in 0..g.len() {
                if (next() % 1000) as f64 / 1000.0 < density {
                    g.set_blocked(g.cell_of(k), true);
                }
            }
            for _ in 0..12 {
                let a = g.cell_of(next() as usize % g.len());
                let b = g.cell_of(next() as usize % g.len());
                let fast = shortest_path(&g, a, b);
                let full = full_descent(&g, a, b);
                prop_assert_eq!(fast.is_some(), full.is_some());
                if let (Some((p, l)), Some((q, m))) = (fast, full) {
                    prop_assert_eq!(p, q);
                    prop_assert_eq!(l.to_bits(), m.to_bits());
                }
            }
        }
    }
}
