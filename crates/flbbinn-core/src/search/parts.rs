//! The connected parts of a grid's free cells: which ends an 8-connected way without
//! corner cutting can join at all, told before any search.

use crate::grid::Grid;

/// A label for every cell of `grid`, row by row: 0 on a blocked cell, and 1, 2, ... for
/// the parts of the free cells, in the order of their first cell. A robot steps to a
/// diagonal cell only when both cells beside the step are free, so two free cells are in
/// one part exactly when they are 4-connected: exactly when
/// [`crate::search::dijkstra::distances`] between them is finite.
pub fn parts(grid: &Grid) -> Vec<u32> {
    let (w, h) = (grid.width(), grid.height());
    let mut label = vec![0u32; w * h];
    let mut next = 0u32;
    let mut stack = Vec::new();
    for k in 0..w * h {
        if label[k] != 0 || grid.is_blocked((k % w, k / w)) {
            continue;
        }
        next += 1;
        label[k] = next;
        stack.push(k);
        while let Some(c) = stack.pop() {
            let (x, y) = (c % w, c / w);
            let mut visit = |n: usize| {
                if label[n] == 0 && !grid.is_blocked((n % w, n / w)) {
                    label[n] = next;
                    stack.push(n);
                }
            };
            if x > 0 {
                visit(c - 1);
            }
            if x + 1 < w {
                visit(c + 1);
            }
            if y > 0 {
                visit(c - w);
            }
            if y + 1 < h {
                visit(c + w);
            }
        }
    }
    label
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::search::dijkstra::distances;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn parts_join_exactly_the_cells_a_way_joins(w in 1usize..20, h in 1usize..20, density in 0u32..60, seed in any::<u64>()) {
            let mut s = seed | 1;
            let mut g = Grid::new(w, h, 1.0, (0.0, 0.0)).unwrap();
            for k in 0..w * h {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                if (s % 100) < density as u64 {
                    g.set_blocked((k % w, k / w), true);
                }
            }
            let label = parts(&g);
            let free: Vec<usize> = (0..w * h).filter(|&k| !g.is_blocked((k % w, k / w))).collect();
            for &k in &free {
                let d = distances(&g, &[(k % w, k / w)]);
                for &j in &free {
                    prop_assert_eq!(label[k] == label[j], d[j].is_finite(), "{} and {}", k, j);
                }
                prop_assert!(label[k] > 0);
            }
        }
    }
}
