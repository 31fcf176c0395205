//! Straight-line visibility on a grid: which cells a segment touches, and whether a
//! segment is collision-free through the activity landscape (every touched cell has
//! activity >= 0). One routine serves every caller that asks "can I go straight?".
//!
//! Points are in continuous cell coordinates: cell `(i, j)` spans `[i, i+1) x [j, j+1)`,
//! its centre is `(i + 0.5, j + 0.5)`. The walk is a supercover: every cell whose
//! closed square the segment meets is visited, including both cells beside a segment
//! that runs along a grid line and all cells around a grid vertex it passes through
//! (a point within 1e-9 of a grid line counts as on it). Visibility is symmetric.

use crate::field::Field;
use crate::grid::Cell;

/// Visits every cell the segment `a -> b` touches, in order from `a`, until `visit`
/// returns `false`; cells outside `[0, width) x [0, height)` are passed to `outside`
/// instead. Returns `false` when a visit stopped the walk.
pub fn supercover(
    a: (f64, f64),
    b: (f64, f64),
    width: usize,
    height: usize,
    mut visit: impl FnMut(Cell) -> bool,
    mut outside: impl FnMut(i64, i64) -> bool,
) -> bool {
    let mut call = |x: i64, y: i64| -> bool {
        if x >= 0 && y >= 0 && (x as usize) < width && (y as usize) < height {
            visit((x as usize, y as usize))
        } else {
            outside(x, y)
        }
    };
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    // every cell whose closed square contains the point p
    // A coordinate within ON_LINE of a grid line counts as on it, so that a segment
    // through a grid vertex touches all four cells whichever way it is walked (the
    // crossing points carry rounding error).
    const ON_LINE: f64 = 1e-9;
    let span = |v: f64| -> (i64, i64) {
        let r = v.round();
        if (v - r).abs() <= ON_LINE {
            (r as i64 - 1, r as i64)
        } else {
            (v.floor() as i64, v.floor() as i64)
        }
    };
    let around = |p: (f64, f64), call: &mut dyn FnMut(i64, i64) -> bool| -> bool {
        let ((x0, x1), (y0, y1)) = (span(p.0), span(p.1));
        let xs: &[i64] = if x0 != x1 { &[x0, x1] } else { &[x0] };
        let ys: &[i64] = if y0 != y1 { &[y0, y1] } else { &[y0] };
        for &y in ys {
            for &x in xs {
                if !call(x, y) {
                    return false;
                }
            }
        }
        true
    };
    if dx == 0.0 && dy == 0.0 {
        return around(a, &mut call);
    }
    // Parameters t in [0, 1] where the segment crosses a vertical or horizontal grid
    // line; between two consecutive crossings it stays inside one cell, at a crossing
    // it touches the cells around the crossing point.
    let mut ts = vec![0.0, 1.0];
    for (d, s0, s1) in [(dx, a.0, b.0), (dy, a.1, b.1)] {
        if d != 0.0 {
            let (lo, hi) = (s0.min(s1), s0.max(s1));
            let mut g = lo.ceil();
            while g <= hi {
                ts.push((g - s0) / d);
                g += 1.0;
            }
        }
    }
    ts.sort_by(f64::total_cmp);
    ts.dedup();
    let at = |t: f64| (a.0 + t * dx, a.1 + t * dy);
    for w in ts.windows(2) {
        if !around(at(w[0]), &mut call) {
            return false;
        }
        let mid = at(0.5 * (w[0] + w[1]));
        if !around(mid, &mut call) {
            return false;
        }
    }
    around(b, &mut call)
}

/// Whether the segment `a -> b` (continuous cell coordinates) is collision-free through
/// the landscape: every cell it touches is on the map and has activity >= 0.
pub fn segment_clear(field: &Field, a: (f64, f64), b: (f64, f64)) -> bool {
    supercover(
        a,
        b,
        field.width(),
        field.height(),
        |c| field.activity(c) >= 0.0,
        |_, _| false,
    )
}

/// The same test between two cell centres.
pub fn cells_see_each_other(field: &Field, a: Cell, b: Cell) -> bool {
    centres_clear(a, b, |c| field.activity(c) >= 0.0)
}

/// Whether every cell that the segment between the centres of `a` and `b` touches
/// satisfies `free`: the same cells as [`supercover`] visits, found in exact integer
/// arithmetic and without allocating (the hot path of feature learning). The cells
/// touched lie in the bounding box of `a` and `b`, so none is off the map. They are
/// visited column by column from `a` (row by row when the segment is steeper than 45
/// degrees) and the walk stops at the first cell that is not free.
pub fn centres_clear(a: Cell, b: Cell, mut free: impl FnMut(Cell) -> bool) -> bool {
    let (dx, dy) = (b.0 as i64 - a.0 as i64, b.1 as i64 - a.1 as i64);
    if dx == 0 && dy == 0 {
        return free(a);
    }
    // walk along the major axis u; v is the minor one
    let steep = dy.abs() > dx.abs();
    let (u0, v0, du, dv) = if steep {
        (a.1 as i64, a.0 as i64, dy, dx)
    } else {
        (a.0 as i64, a.1 as i64, dx, dy)
    };
    let (su, n) = (du.signum(), du.abs());
    let mut at = |u: i64, v: i64| -> bool {
        let c = if steep {
            (v as usize, u as usize)
        } else {
            (u as usize, v as usize)
        };
        free(c)
    };
    // Doubled coordinates, with the minor one scaled by 2n: along the segment the minor
    // coordinate is V(s) = 2n v0 + W(s), W(s) = n + s dv, at s = doubled distance along
    // the major axis from the centre of `a` (s in [0, 2n]). Column k spans s in
    // [2k - 1, 2k + 1] (clipped to [0, 2n]) and meets the minor cells v with
    // v 2n <= Vmax and (v + 1) 2n >= Vmin, i.e. v0 + ceil(Wmin / 2n) - 1 ..= v0 +
    // floor(Wmax / 2n). W grows by 2 dv per column and |2 dv| <= 2n, so floor and
    // remainder are carried from column to column without dividing.
    let two_n = 2 * n;
    // floor and ceil of W / 2n at the column's two ends; W(0) = n, so floor 0, ceil 1
    let (mut fa, mut ca) = (0i64, 1i64);
    // W(1) = n + dv lies in [0, 2n]
    let mut w = n + dv;
    let mut q = i64::from(w >= two_n);
    w -= q * two_n;
    for k in 0..=n {
        let u = u0 + su * k;
        let (fb, cb) = if k == n {
            // W(2n) = n + 2n dv
            (dv, dv + 1)
        } else {
            (q, q + i64::from(w > 0))
        };
        let (first, last) = if dv >= 0 {
            (v0 + ca - 1, v0 + fb)
        } else {
            (v0 + cb - 1, v0 + fa)
        };
        let (from, to, step) = if dv >= 0 { (first, last, 1) } else { (last, first, -1) };
        let mut v = from;
        loop {
            if !at(u, v) {
                return false;
            }
            if v == to {
                break;
            }
            v += step;
        }
        (fa, ca) = (fb, cb);
        w += 2 * dv;
        if w >= two_n {
            w -= two_n;
            q += 1;
        } else if w < 0 {
            w += two_n;
            q -= 1;
        }
    }
    true
}

/// Calls `visit` once for every cell `c` of the `width x height` map with
/// `centres_clear(origin, c, free)` (the same test from either end: the segment is the
/// same), in no particular order. Recursive shadowcasting in exact integer
/// arithmetic, octant by octant: a cell's centre is in view when its slope lies in no
/// shadow, the closed interval of slopes over which a blocked square meets the
/// segment. The work grows with the cells in view (and the edges of their shadows),
/// not with the map: the representation of a new feature neuron is found from it.
pub fn visible_from(
    origin: Cell,
    width: usize,
    height: usize,
    free: impl Fn(Cell) -> bool,
    mut visit: impl FnMut(Cell),
) {
    if origin.0 >= width || origin.1 >= height || !free(origin) {
        return;
    }
    visit(origin);
    let (ox, oy) = (origin.0 as i64, origin.1 as i64);
    let (w, h) = (width as i64, height as i64);
    for (sx, sy, swap) in [
        (1, 1, false),
        (1, -1, false),
        (-1, 1, false),
        (-1, -1, false),
        (1, 1, true),
        (1, -1, true),
        (-1, 1, true),
        (-1, -1, true),
    ] {
        // local (u, v), 0 <= v <= u, to map coordinates
        let at = |u: i64, v: i64| -> Option<Cell> {
            let (x, y) = if swap {
                (ox + sx * v, oy + sy * u)
            } else {
                (ox + sx * u, oy + sy * v)
            };
            (x >= 0 && y >= 0 && x < w && y < h).then_some((x as usize, y as usize))
        };
        // a cell on an axis or a diagonal belongs to two octants: one reports it
        let reports = |u: i64, v: i64| {
            if v == 0 {
                if swap {
                    sx == 1
                } else {
                    sy == 1
                }
            } else {
                !(v == u && swap)
            }
        };
        let depth = match (swap, sx, sy) {
            (false, 1, _) => w - 1 - ox,
            (false, _, _) => ox,
            (true, _, 1) => h - 1 - oy,
            (true, _, _) => oy,
        };
        let mut gaps = vec![Gap {
            lo: Slope { n: 0, d: 1 },
            lo_open: false,
            hi: Slope { n: 1, d: 1 },
            hi_open: false,
        }];
        // square (0, 1) touches the diagonal at its corner (0.5, 0.5)
        if at(0, 1).is_some_and(|c| !free(c)) {
            shade(&mut gaps, Slope { n: 1, d: 1 }, Slope { n: 1, d: 0 });
        }
        let mut shadows: Vec<(Slope, Slope)> = Vec::new();
        for u in 1..=depth {
            if gaps.is_empty() {
                break;
            }
            // Square (u, v) spans x in [u - 1/2, u + 1/2]: for cells beyond this column
            // it shades slopes [(2v - 1) / (2u + 1), (2v + 1) / (2u - 1)]; only v in
            // 0..=u+1 reach [0, 1]. The centre (u, v) has slope v / u; besides the
            // shadows of nearer columns only the square itself and, for v = u, square
            // (u, u - 1) (by its corner) meet the segment to it.
            let (mut next, mut p) = (0i64, 0usize);
            let mut below_blocked = false;
            shadows.clear();
            let mut run: Option<(i64, i64)> = None;
            let close_run = |run: &mut Option<(i64, i64)>, shadows: &mut Vec<(Slope, Slope)>| {
                if let Some((a, b)) = run.take() {
                    shadows.push((
                        Slope {
                            n: 2 * a - 1,
                            d: 2 * u + 1,
                        },
                        Slope {
                            n: 2 * b + 1,
                            d: 2 * u - 1,
                        },
                    ));
                }
            };
            for gi in 0..gaps.len() {
                let g = gaps[gi];
                // the v whose square or centre can meet this gap (a superset; each v is
                // then tested exactly)
                let (lo, hi) = (g.lo.n as f64 / g.lo.d as f64, g.hi.n as f64 / g.hi.d as f64);
                let v0 = (((lo * (2 * u - 1) as f64 - 1.0) / 2.0).floor() as i64 - 1)
                    .max(next)
                    .max(0);
                let v1 = (((hi * (2 * u + 1) as f64 + 1.0) / 2.0).ceil() as i64 + 1).min(u + 1);
                for v in v0..=v1 {
                    if v > next {
                        // a v skipped between two gaps ends the run of blocked squares
                        close_run(&mut run, &mut shadows);
                        below_blocked = false;
                    }
                    next = v + 1;
                    let cell = at(u, v);
                    let blocked = cell.is_some_and(|c| !free(c));
                    if blocked {
                        run = Some(run.map_or((v, v), |(a, _)| (a, v)));
                    } else {
                        close_run(&mut run, &mut shadows);
                    }
                    if let (Some(c), false, true) = (cell, blocked, v <= u) {
                        let s = Slope { n: v, d: u };
                        while p < gaps.len() && !gaps[p].below_hi(s) {
                            p += 1;
                        }
                        let seen = p < gaps.len() && gaps[p].above_lo(s) && !(v == u && below_blocked);
                        if seen && reports(u, v) {
                            visit(c);
                        }
                    }
                    below_blocked = blocked;
                }
            }
            close_run(&mut run, &mut shadows);
            for &(a, b) in &shadows {
                shade(&mut gaps, a, b);
            }
        }
    }
}

/// A slope `n / d` of the octant frame (`d = 0` with `n > 0` is +infinity), compared
/// by cross-multiplying: exact.
#[derive(Debug, Clone, Copy)]
struct Slope {
    n: i64,
    d: i64,
}

impl Slope {
    fn le(self, o: Slope) -> bool {
        self.n * o.d <= o.n * self.d
    }
    fn lt(self, o: Slope) -> bool {
        self.n * o.d < o.n * self.d
    }
    fn eq(self, o: Slope) -> bool {
        self.n * o.d == o.n * self.d
    }
}

/// An interval of slopes still in view, each end open or closed.
#[derive(Debug, Clone, Copy)]
struct Gap {
    lo: Slope,
    lo_open: bool,
    hi: Slope,
    hi_open: bool,
}

impl Gap {
    fn nonempty(&self) -> bool {
        self.lo.lt(self.hi) || (self.lo.eq(self.hi) && !self.lo_open && !self.hi_open)
    }
    fn above_lo(&self, s: Slope) -> bool {
        self.lo.lt(s) || (!self.lo_open && self.lo.eq(s))
    }
    fn below_hi(&self, s: Slope) -> bool {
        s.lt(self.hi) || (!self.hi_open && s.eq(self.hi))
    }
}

/// Removes the closed interval `[a, b]` (a <= b) from sorted, disjoint gaps: what is
/// left of each is its part below `a` and its part above `b`.
fn shade(gaps: &mut Vec<Gap>, a: Slope, b: Slope) {
    let mut out = Vec::with_capacity(gaps.len() + 1);
    for g in gaps.drain(..) {
        let below = if a.le(g.hi) {
            Gap {
                hi: a,
                hi_open: true,
                ..g
            }
        } else {
            g
        };
        let above = if g.lo.le(b) {
            Gap {
                lo: b,
                lo_open: true,
                ..g
            }
        } else {
            g
        };
        out.extend([below, above].into_iter().filter(Gap::nonempty));
    }
    *gaps = out;
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::Grid;
    use crate::sim::collision::segment_box;
    use proptest::prelude::*;
    use std::collections::BTreeSet;

    fn cells(a: (f64, f64), b: (f64, f64)) -> BTreeSet<(i64, i64)> {
        let (mut inside, mut outside) = (BTreeSet::new(), BTreeSet::new());
        supercover(
            a,
            b,
            1000,
            1000,
            |c| {
                inside.insert((c.0 as i64, c.1 as i64));
                true
            },
            |x, y| {
                outside.insert((x, y));
                true
            },
        );
        inside.extend(outside);
        inside
    }

    #[test]
    fn axis_aligned_and_vertex_cases() {
        // along a grid line: both rows beside it
        let c = cells((0.5, 2.0), (2.5, 2.0));
        assert!(c.contains(&(1, 1)) && c.contains(&(1, 2)));
        // through a vertex: all four cells around it
        let c = cells((0.5, 0.5), (1.5, 1.5));
        assert_eq!(c, [(0, 0), (0, 1), (1, 0), (1, 1)].into_iter().collect());
        // a short segment inside one cell
        assert_eq!(cells((3.2, 4.1), (3.7, 4.9)), [(3, 4)].into_iter().collect());
    }

    #[test]
    fn landscape_check_sees_negative_cells() {
        let mut g = Grid::new(10, 10, 1.0, (0.0, 0.0)).unwrap();
        g.set_blocked((5, 5), true);
        let mut f = Field::new(
            &g,
            crate::FieldParams {
                a: 10.0,
                ..Default::default()
            },
        )
        .unwrap();
        f.set_targets(&[(1, 1)]).unwrap();
        f.solve_steady(1e-12, 10_000).unwrap();
        assert!(!cells_see_each_other(&f, (5, 0), (5, 9)));
        assert!(cells_see_each_other(&f, (4, 0), (4, 9)));
        // grazing the blocked cell's corner is not clear
        assert!(!cells_see_each_other(&f, (4, 4), (6, 6)));
        // off the map is never clear
        assert!(!segment_clear(&f, (0.5, 0.5), (-0.5, 0.5)));
    }

    proptest! {
        #[test]
        fn centre_walk_touches_the_supercover_cells(ax in 0usize..40, ay in 0usize..40, bx in 0usize..40, by in 0usize..40) {
            let centre = |c: (usize, usize)| (c.0 as f64 + 0.5, c.1 as f64 + 0.5);
            let want = cells(centre((ax, ay)), centre((bx, by)));
            let mut got = BTreeSet::new();
            let mut order = Vec::new();
            centres_clear((ax, ay), (bx, by), |c| {
                got.insert((c.0 as i64, c.1 as i64));
                order.push(c);
                true
            });
            prop_assert_eq!(&got, &want);
            prop_assert_eq!(order[0], (ax, ay));
            // a blocked cell anywhere on it stops the walk
            for &(x, y) in &want {
                prop_assert!(!centres_clear((ax, ay), (bx, by), |c| c != (x as usize, y as usize)));
            }
        }

        #[test]
        fn shadowcasting_sees_exactly_the_clear_centres(w in 1usize..22, h in 1usize..22, density in 0u32..60, seed in any::<u64>(), ox in 0usize..22, oy in 0usize..22) {
            let (ox, oy) = (ox % w, oy % h);
            let mut s = seed | 1;
            let blocked: Vec<bool> = (0..w * h)
                .map(|_| {
                    s ^= s << 13;
                    s ^= s >> 7;
                    s ^= s << 17;
                    (s % 100) < density as u64
                })
                .collect();
            let free = |c: Cell| !blocked[c.1 * w + c.0];
            let mut got = Vec::new();
            visible_from((ox, oy), w, h, free, |c| got.push(c));
            let n = got.len();
            let got: BTreeSet<Cell> = got.into_iter().collect();
            prop_assert_eq!(n, got.len(), "a cell reported twice");
            let want: BTreeSet<Cell> = (0..w * h)
                .map(|k| (k % w, k / w))
                .filter(|&c| centres_clear(c, (ox, oy), free))
                .collect();
            prop_assert_eq!(&got, &want);
            for &c in &want {
                prop_assert!(centres_clear((ox, oy), c, free));
            }
        }

        #[test]
        fn supercover_is_exactly_the_touched_cells(ax in 0.0f64..20.0, ay in 0.0f64..20.0, bx in 0.0f64..20.0, by in 0.0f64..20.0, snap in 0u8..4) {
            // snapping to cell centres or grid lines exercises the degenerate cases
            let s = |v: f64| match snap { 1 => v.floor() + 0.5, 2 => v.round(), _ => v };
            let (a, b) = ((s(ax), s(ay)), (s(bx), s(by)));
            let got = cells(a, b);
            // every visited cell's closed square meets the segment (to within 1e-9)
            for &(x, y) in &got {
                let d = segment_box(a, b, (x as f64, y as f64), (x as f64 + 1.0, y as f64 + 1.0));
                prop_assert!(d <= 2e-9, "cell ({x}, {y}) is {d} from the segment");
            }
            // walking it backwards touches the same cells
            prop_assert_eq!(&got, &cells(b, a));
            // and every cell that a dense sample of the segment falls in is visited
            for k in 0..=2000 {
                let t = k as f64 / 2000.0;
                let p = (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1));
                let c = (p.0.floor() as i64, p.1.floor() as i64);
                prop_assert!(got.contains(&c), "missed {c:?}");
            }
        }
    }
}
