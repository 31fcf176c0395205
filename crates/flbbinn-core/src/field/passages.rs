//! Ours: the safety ring is at least one cell wide beside every obstacle, and yields
//! where it would close a passage.
//!
//! The negative ring of the safety landscape keeps plans `sigma`'s clearance from the
//! obstacles. Where (7) makes none (sigma at or below the obstacles' own activity, as
//! -1.5), a segment between two free cell centres of the planning grid, which is grown
//! so that every free *centre* keeps the robot's radius, may still pass a blocked
//! corner closer than the radius, and the robot touches it (on Fig. 4's 1 m map at
//! sigma = -1.5, three collisions). A free cell beside a blocked one (or the map's edge)
//! is the only kind whose square can come within the radius of an obstacle: if a point
//! of a cell's square is within it, so is the centre of one of its eight neighbours, so
//! that neighbour is blocked in the grown grid. So the ring always holds those cells
//! (the margin, read as a negative zero's neighbour where (7) leaves them at rest), and
//! a segment through non-negative cells keeps the radius.
//!
//! A door or corridor narrower than the ring on both its sides is all ring: (7)
//! closes it, and every plan through it with it, though the robot (the planning grid is
//! already grown by its radius) fits. Under our rules such a passage stays open through
//! its cells farthest from the walls: the ring cells are taken least inhibited first
//! (the highest activity, farthest from the obstacles), a watershed over the free
//! cells, and where one of them would join two parts of the clear space, the way
//! through the cells taken so far from it to each part (the least inhibited way, found
//! best first) reads as clear. A part of the free space that is all ring gets its least
//! inhibited cell. Everywhere else the ring is as (7) makes it (with the margin), so
//! paths keep the clearance sigma asks for where space allows.
//!
//! Clear means 4-connected: a diagonal step between two clear cells whose orthogonal
//! neighbours are both in the ring touches them (the sight lines read every cell a
//! segment touches), so it would not be a way.

use std::collections::BinaryHeap;

use super::kernel::INPUT_INHIBIT;
use super::Field;
use crate::search::{MinItem, UnionFind};

/// A free cell that reads as its state.
pub(crate) const AS_STATE: u8 = 0;
/// A ring cell that reads as clear: a passage's way.
pub(crate) const OPEN: u8 = 1;
/// A free cell at rest or above that reads as negative: the ring's margin.
pub(crate) const CLOSED: u8 = 2;

/// How each cell of `field` reads (row-major, from the bottom row) under the rules of
/// the module's notes: with `margin`, [`CLOSED`] for the margin cells (7) leaves at
/// rest or above; [`OPEN`] for the ring cells a passage needs; [`AS_STATE`] for the
/// others. A point robot needs no margin: a segment that touches a blocked square
/// touches its cell, which the sight line reads.
pub(crate) fn reading(field: &Field, margin: bool) -> Vec<u8> {
    let (w, h) = (field.width(), field.height());
    let n = w * h;
    let free: Vec<bool> = (0..n).map(|k| field.input((k % w, k / w)) != INPUT_INHIBIT).collect();
    let z: Vec<f64> = (0..n).map(|k| field.state((k % w, k / w))).collect();
    // the margin: free cells beside a blocked one or the map's edge
    let beside = |k: usize| {
        let (i, j) = ((k % w) as i64, (k / w) as i64);
        (-1..=1).any(|dy| {
            (-1..=1).any(|dx| {
                let (x, y) = (i + dx, j + dy);
                x < 0 || y < 0 || x >= w as i64 || y >= h as i64 || !free[y as usize * w + x as usize]
            })
        })
    };
    let margin: Vec<bool> = (0..n).map(|k| margin && free[k] && z[k] >= 0.0 && beside(k)).collect();
    let ring = |k: usize| free[k] && (z[k] < 0.0 || margin[k]);
    let mut open = vec![false; n];
    let mut out: Vec<u8> = margin.iter().map(|&m| if m { CLOSED } else { AS_STATE }).collect();
    if !(0..n).any(ring) {
        return out;
    }
    let around = |k: usize| {
        let (i, j) = (k % w, k / w);
        [
            (i + 1 < w).then(|| k + 1),
            (i > 0).then(|| k - 1),
            (j + 1 < h).then(|| k + w),
            (j > 0).then(|| k - w),
        ]
        .into_iter()
        .flatten()
    };
    // the parts of the free space, and of the clear space (free, out of the ring)
    let mut parts = UnionFind::new(n);
    let mut clear = UnionFind::new(n);
    for k in 0..n {
        for nb in around(k).filter(|&nb| nb > k && free[k] && free[nb]) {
            parts.unite(k, nb);
            if !ring(k) && !ring(nb) {
                clear.unite(k, nb);
            }
        }
    }
    // taken[k]: when the watershed took cell k (0 for a clear cell, MAX for none yet)
    let mut taken = vec![u32::MAX; n];
    let mut seeded = vec![false; n];
    let mut holds_clear = vec![false; n];
    for k in (0..n).filter(|&k| free[k] && !ring(k)) {
        taken[k] = 0;
        seeded[parts.root(k)] = true;
        holds_clear[clear.root(k)] = true;
    }
    let mut order: Vec<usize> = (0..n).filter(|&k| ring(k)).collect();
    order.sort_by(|&a, &b| z[b].total_cmp(&z[a]).then(a.cmp(&b)));
    for (t, &x) in order.iter().enumerate() {
        let t = t as u32 + 1;
        taken[x] = t;
        // the clear parts beside x, one cell of each
        let mut sides: Vec<(usize, usize)> = Vec::new();
        for nb in around(x).filter(|&nb| taken[nb] < t) {
            let r = clear.root(nb);
            if holds_clear[r] && sides.iter().all(|&(q, _)| q != r) {
                sides.push((r, nb));
            }
        }
        let part = parts.root(x);
        if !seeded[part] {
            // a part of the free space that is all ring: its least inhibited cell
            seeded[part] = true;
            open[x] = true;
            holds_clear[clear.root(x)] = true;
        }
        if sides.len() >= 2 {
            open[x] = true;
            for &(_, y) in &sides {
                open_way(y, t, &z, &taken, &mut open, &around);
            }
        }
        let mut holds = holds_clear[clear.root(x)];
        for nb in around(x).filter(|&nb| taken[nb] < t) {
            holds |= holds_clear[clear.root(nb)];
            clear.unite(nb, x);
        }
        holds_clear[clear.root(x)] = holds;
    }
    for k in (0..n).filter(|&k| open[k]) {
        out[k] = OPEN;
    }
    out
}

/// Opens the least inhibited way from `from` through the cells taken before `t` to the
/// nearest clear or opened one (best first, highest activity first).
fn open_way<I: Iterator<Item = usize>>(
    from: usize,
    t: u32,
    z: &[f64],
    taken: &[u32],
    open: &mut [bool],
    around: &impl Fn(usize) -> I,
) {
    let reached = |k: usize, open: &[bool]| taken[k] == 0 || open[k];
    if reached(from, open) {
        return;
    }
    let mut parent: std::collections::HashMap<usize, usize> = std::collections::HashMap::new();
    parent.insert(from, from);
    let mut heap = BinaryHeap::new();
    heap.push(MinItem(-z[from], from));
    while let Some(MinItem(_, k)) = heap.pop() {
        if reached(k, open) {
            let mut at = parent[&k];
            while at != from {
                open[at] = true;
                at = parent[&at];
            }
            open[from] = true;
            return;
        }
        for nb in around(k) {
            if taken[nb] < t && !parent.contains_key(&nb) {
                parent.insert(nb, k);
                heap.push(MinItem(-z[nb], nb));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::field::{safety_field, Field, FieldParams};
    use crate::grid::{Cell, Grid};
    use crate::search::UnionFind;
    use proptest::prelude::*;

    fn ring(sigma: f64) -> FieldParams {
        FieldParams {
            a: 10.0,
            beta: 1.0,
            sigma,
            ..FieldParams::default()
        }
    }

    /// 4-connected parts of the cells `keep` accepts: a label a cell (`usize::MAX` for
    /// the others).
    fn parts(g: &Grid, keep: impl Fn(Cell) -> bool) -> Vec<usize> {
        let (w, h) = (g.width(), g.height());
        let mut uf = UnionFind::new(w * h);
        for k in 0..w * h {
            let c = g.cell_of(k);
            if !keep(c) {
                continue;
            }
            if c.0 + 1 < w && keep((c.0 + 1, c.1)) {
                uf.unite(k, k + 1);
            }
            if c.1 + 1 < h && keep((c.0, c.1 + 1)) {
                uf.unite(k, k + w);
            }
        }
        (0..w * h)
            .map(|k| if keep(g.cell_of(k)) { uf.root(k) } else { usize::MAX })
            .collect()
    }

    fn beside_blocked(g: &Grid, c: Cell) -> bool {
        (-1i64..=1).any(|dy| {
            (-1i64..=1).any(|dx| {
                let (x, y) = (c.0 as i64 + dx, c.1 as i64 + dy);
                x < 0
                    || y < 0
                    || x >= g.width() as i64
                    || y >= g.height() as i64
                    || g.is_blocked((x as usize, y as usize))
            })
        })
    }

    /// Each part of the free space holds exactly one part of the clear cells
    /// (activity >= 0 as read), and only ring cells were opened.
    fn closes_nothing(g: &Grid, f: &Field) -> Result<(), String> {
        let free = parts(g, |c| !g.is_blocked(c));
        let clear = parts(g, |c| !g.is_blocked(c) && f.activity(c) >= 0.0);
        let mut seen: std::collections::HashMap<usize, usize> = Default::default();
        for k in 0..g.len() {
            if clear[k] == usize::MAX {
                continue;
            }
            if let Some(&other) = seen.get(&free[k]) {
                if other != clear[k] {
                    return Err(format!("free part of {:?} holds two clear parts", g.cell_of(k)));
                }
            }
            seen.insert(free[k], clear[k]);
        }
        for (k, part) in free.iter().enumerate() {
            if *part != usize::MAX && !seen.contains_key(part) {
                return Err(format!("the free part of {:?} has no clear cell", g.cell_of(k)));
            }
            let c = g.cell_of(k);
            let r = f.reading.get(k).copied().unwrap_or(super::AS_STATE);
            if r == super::OPEN && (g.is_blocked(c) || (f.state(c) >= 0.0 && !beside_blocked(g, c))) {
                return Err(format!("{c:?} opened but not in the ring"));
            }
            // the margin: beside an obstacle no free cell reads clear unless opened
            if !g.is_blocked(c) && beside_blocked(g, c) && f.activity(c) >= 0.0 && r != super::OPEN {
                return Err(format!("{c:?} beside an obstacle reads clear"));
            }
        }
        Ok(())
    }

    #[test]
    fn a_door_the_ring_fills_stays_open_through_its_middle() {
        // two rooms, a wall between them with a door two cells wide: a one-cell ring on
        // each jamb fills it (sigma = -0.5), a two-cell ring too (sigma = -0.1)
        for sigma in [-0.5, -0.1] {
            let mut g = Grid::new(21, 12, 1.0, (0.0, 0.0)).unwrap();
            for j in 0..12 {
                if !(5..=6).contains(&j) {
                    g.set_blocked((10, j), true);
                }
            }
            let mut f = safety_field(&g, ring(sigma)).unwrap();
            let (left, right) = ((3, 6), (17, 6));
            let clear = |f: &Field| parts(&g, |c| !g.is_blocked(c) && f.activity(c) >= 0.0);
            let before = clear(&f);
            assert_ne!(
                before[6 * 21 + 3],
                before[6 * 21 + 17],
                "sigma {sigma}: the ring closes the door"
            );
            f.fit_ring(true);
            let opened: Vec<Cell> = (0..g.len()).map(|k| g.cell_of(k)).filter(|&c| f.opened(c)).collect();
            assert!(!opened.is_empty());
            let after = clear(&f);
            let at = |c: Cell| c.1 * 21 + c.0;
            assert_eq!(after[at(left)], after[at(right)], "sigma {sigma}: the door is open");
            closes_nothing(&g, &f).unwrap();
            // the way through the door goes through it, and nothing far from it opened
            assert!(opened.iter().all(|c| c.0.abs_diff(10) <= 3), "{opened:?}");
            // the ring is kept where space allows: the wall's ring away from the door
            assert!(f.activity((9, 1)) < 0.0 && f.activity((11, 10)) < 0.0);
            // worked out again, nothing changes
            assert!(f.fit_ring(true).is_empty());
        }
    }

    #[test]
    fn an_open_room_opens_nothing() {
        let mut g = Grid::new(20, 20, 1.0, (0.0, 0.0)).unwrap();
        for j in 8..12 {
            for i in 8..12 {
                g.set_blocked((i, j), true);
            }
        }
        for sigma in [-1.5, -0.1] {
            let mut f = safety_field(&g, ring(sigma)).unwrap();
            f.fit_ring(true);
            assert!((0..g.len()).all(|k| !f.opened(g.cell_of(k))), "sigma {sigma}");
            // the ring, or at least its margin, beside the block and the map's edge
            assert!(f.activity((7, 9)) < 0.0 && f.activity((0, 5)) < 0.0);
            assert!(f.activity((3, 3)) >= 0.0);
        }
    }

    #[test]
    fn with_no_ring_the_margin_keeps_segments_off_the_corners() {
        // sigma = -1.5: (7) leaves every free cell at rest, so a segment through free
        // cells alone may pass a blocked square at no distance
        let mut g = Grid::new(16, 16, 1.0, (0.0, 0.0)).unwrap();
        for j in 6..10 {
            for i in 6..10 {
                g.set_blocked((i, j), true);
            }
        }
        // the least distance from the segment between two cell centres to the block
        let gap = |a: Cell, b: Cell| {
            (0..=400)
                .map(|t| {
                    let t = t as f64 / 400.0;
                    let (x, y) = (
                        a.0 as f64 + 0.5 + t * (b.0 as f64 - a.0 as f64),
                        a.1 as f64 + 0.5 + t * (b.1 as f64 - a.1 as f64),
                    );
                    let (dx, dy) = ((6.0 - x).max(x - 10.0).max(0.0), (6.0 - y).max(y - 10.0).max(0.0));
                    dx.hypot(dy)
                })
                .fold(f64::INFINITY, f64::min)
        };
        let free: Vec<Cell> = (0..g.len())
            .map(|k| g.cell_of(k))
            .filter(|&c| !g.is_blocked(c))
            .collect();
        let close = |f: &Field| {
            let mut n = 0;
            for (x, &a) in free.iter().enumerate() {
                for &b in &free[x + 1..] {
                    if crate::visibility::cells_see_each_other(f, a, b) && gap(a, b) < 0.3 {
                        n += 1;
                    }
                }
            }
            n
        };
        let mut f = safety_field(&g, ring(-1.5)).unwrap();
        assert!(close(&f) > 0, "the bare landscape lets a segment graze the block");
        f.fit_ring(true);
        assert_eq!(close(&f), 0);
        assert!(f.activity((5, 5)) < 0.0 && f.activity((3, 3)) >= 0.0);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        /// On random maps of rectangles and scattered cells, the opened ring leaves
        /// every part of the free space one part of clear cells, and opens only ring
        /// cells.
        #[test]
        fn the_opened_ring_closes_no_passage(n in 8usize..40, seed in any::<u64>(), scatter in 0u32..30, sigma in prop::sample::select(vec![-0.9, -0.5, -0.3, -0.1])) {
            let (mut g, _) = crate::testkit::rectangles(n, seed);
            let mut s = seed ^ 0x9e37_79b9;
            for k in 0..g.len() {
                s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                if ((s >> 33) % 100) < scatter as u64 {
                    g.set_blocked(g.cell_of(k), true);
                }
            }
            let mut f = safety_field(&g, ring(sigma)).unwrap();
            f.fit_ring(true);
            prop_assert!(closes_nothing(&g, &f).is_ok(), "{:?}", closes_nothing(&g, &f));
        }
    }
}
