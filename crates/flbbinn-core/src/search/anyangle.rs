//! The any-angle reference: the exact shortest path between two cell centres among
//! polylines whose vertices are cell centres and whose segments are clear (every cell a
//! segment touches is free, [`crate::visibility::centres_clear`]). This is the model in
//! which FLBBINN plans, so FLBBINN length / reference length >= 1 always, and every
//! 8-connected path without corner cutting is such a polyline, so the reference is never
//! longer than the 8-connected optimum.
//!
//! A* with the Euclidean distance as heuristic (consistent, so the first time the goal
//! is popped its length is optimal) over the visibility graph of every free cell: exact
//! by definition, and O(free^2) time, so meant for maps of up to some 10^4 free cells.
//! Keeping only the cells beside obstacles (where a taut path bends in the continuous
//! plane) is not exact on the lattice: the property test found a path 13.74 cells long
//! through an interior centre where the boundary cells alone give 13.96.

use std::collections::BinaryHeap;

use super::MinItem;
use crate::geom::dist;
use crate::grid::Cell;
use crate::visibility::centres_clear;

/// Shortest clear polyline from `start` to `goal` over `free` (row-major from the
/// bottom row, `width * height`): the vertices (start and goal included) and the length
/// in cells, or `None` when start or goal is not free or no such path exists.
pub fn shortest(width: usize, height: usize, free: &[bool], start: Cell, goal: Cell) -> Option<(Vec<Cell>, f64)> {
    assert_eq!(free.len(), width * height);
    let is_free = |c: Cell| free[c.1 * width + c.0];
    if !is_free(start) || !is_free(goal) {
        return None;
    }
    let sees = |a: Cell, b: Cell| centres_clear(a, b, is_free);
    if sees(start, goal) {
        return Some((vec![start, goal], dist(start, goal)));
    }
    let mut cand: Vec<Cell> = (0..width * height)
        .map(|k| (k % width, k / width))
        .filter(|&c| is_free(c) && c != start && c != goal)
        .collect();
    cand.push(start);
    cand.push(goal);
    let (s, t) = (cand.len() - 2, cand.len() - 1);
    let n = cand.len();
    let mut g = vec![f64::INFINITY; n];
    let mut prev = vec![usize::MAX; n];
    let mut closed = vec![false; n];
    let mut heap = BinaryHeap::new();
    g[s] = 0.0;
    heap.push(MinItem(dist(start, goal), s));
    while let Some(MinItem(_, u)) = heap.pop() {
        if closed[u] {
            continue;
        }
        closed[u] = true;
        if u == t {
            break;
        }
        let cu = cand[u];
        for v in 0..n {
            if closed[v] {
                continue;
            }
            let nd = g[u] + dist(cu, cand[v]);
            // the cheap tests first: no better, or no better than the goal already has
            if nd >= g[v] || nd + dist(cand[v], goal) >= g[t] {
                continue;
            }
            if sees(cu, cand[v]) {
                g[v] = nd;
                prev[v] = u;
                heap.push(MinItem(nd + dist(cand[v], goal), v));
            }
        }
    }
    if !g[t].is_finite() {
        return None;
    }
    let path = super::walk_back(&prev, s, t);
    Some((path.into_iter().map(|k| cand[k]).collect(), g[t]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::Grid;
    use crate::search::dijkstra;
    use proptest::prelude::*;

    #[test]
    fn around_a_wall_by_hand() {
        // a wall x = 3, y = 0..=3 in a 7 x 6 room, from (1, 1) to (5, 1)
        let (w, h) = (7, 6);
        let mut free = vec![true; w * h];
        for y in 0..=3 {
            free[y * w + 3] = false;
        }
        let (path, len) = shortest(w, h, &free, (1, 1), (5, 1)).unwrap();
        // a clear segment past the wall's top (y in [3, 4]) touches row 3 unless it stays
        // at y >= 4.5 over column 3: the vertices are (2, 4) and (4, 4)
        assert_eq!(path, vec![(1, 1), (2, 4), (4, 4), (5, 1)]);
        let want = 2.0 * (1.0f64 + 9.0).sqrt() + 2.0;
        assert!((len - want).abs() < 1e-12, "{len} vs {want}");
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(24))]
        #[test]
        fn reference_is_exact_and_below_the_8_connected_optimum(seed in 0u64..100_000, fill in 5u64..35) {
            let (w, h) = (14usize, 11usize);
            let mut s = seed.wrapping_mul(0x9E3779B97F4A7C15).wrapping_add(1);
            let mut rnd = || { s ^= s << 13; s ^= s >> 7; s ^= s << 17; s };
            let free: Vec<bool> = (0..w * h).map(|_| rnd() % 100 >= fill).collect();
            let cells: Vec<Cell> = (0..w * h).filter(|&k| free[k]).map(|k| (k % w, k / w)).collect();
            prop_assume!(cells.len() >= 2);
            let a = cells[(rnd() % cells.len() as u64) as usize];
            let b = cells[(rnd() % cells.len() as u64) as usize];
            let got = shortest(w, h, &free, a, b);
            let mut g = Grid::new(w, h, 1.0, (0.0, 0.0)).unwrap();
            for (k, &fr) in free.iter().enumerate() {
                g.set_blocked((k % w, k / w), !fr);
            }
            let d8 = dijkstra::distances(&g, &[a])[b.1 * w + b.0];
            // brute force: Floyd-Warshall over the visibility graph of all free centres
            let n = cells.len();
            let mut d = vec![f64::INFINITY; n * n];
            for i in 0..n {
                for j in 0..n {
                    if i == j {
                        d[i * n + j] = 0.0;
                    } else if centres_clear(cells[i], cells[j], |c| free[c.1 * w + c.0]) {
                        d[i * n + j] = dist(cells[i], cells[j]);
                    }
                }
            }
            for k in 0..n {
                for i in 0..n {
                    for j in 0..n {
                        let v = d[i * n + k] + d[k * n + j];
                        if v < d[i * n + j] {
                            d[i * n + j] = v;
                        }
                    }
                }
            }
            let ia = cells.iter().position(|&c| c == a).unwrap();
            let ib = cells.iter().position(|&c| c == b).unwrap();
            let want = d[ia * n + ib];
            match &got {
                Some((p, len)) => {
                    prop_assert!((len - want).abs() < 1e-9, "A* {len} ({p:?}) vs brute force {want}");
                    prop_assert!(*len <= d8 + 1e-9, "reference {len} > 8-connected {d8}");
                    prop_assert_eq!(p[0], a);
                    prop_assert_eq!(*p.last().unwrap(), b);
                    let mut sum = 0.0;
                    for s in p.windows(2) {
                        prop_assert!(centres_clear(s[0], s[1], |c| free[c.1 * w + c.0]));
                        sum += dist(s[0], s[1]);
                    }
                    prop_assert!((sum - len).abs() < 1e-9);
                }
                None => prop_assert!(!want.is_finite() && !d8.is_finite()),
            }
        }
    }
}
