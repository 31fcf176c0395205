//! The collision checker. It is independent of every planner: it knows only the
//! original occupancy grid, the robots' radii and the motions they made.

use super::outcome::{Collision, Event, EventKind};
use crate::grid::Grid;

use crate::geom::{dot, norm, sub};
pub use crate::geom::{point_segment, segment_box, segment_segment, P2};

/// Smallest distance from segment `ab` (world metres) to a blocked cell or to the map
/// border, looking no further than `reach_m` (returns `reach_m` when nothing is nearer).
pub fn obstacle_distance(grid: &Grid, a: P2, b: P2, reach_m: f64) -> f64 {
    let res = grid.resolution_m();
    let (ox, oy) = grid.origin_m();
    let (w, h) = (grid.width() as f64 * res, grid.height() as f64 * res);
    // the border: distance to the outside of the map rectangle
    let mut best = reach_m;
    for p in [a, b] {
        let (x, y) = (p.0 - ox, p.1 - oy);
        if x < 0.0 || y < 0.0 || x > w || y > h {
            return 0.0;
        }
        best = best.min(x).min(y).min(w - x).min(h - y);
    }
    let lo = grid.world_to_cell_i((a.0.min(b.0) - reach_m, a.1.min(b.1) - reach_m));
    let hi = grid.world_to_cell_i((a.0.max(b.0) + reach_m, a.1.max(b.1) + reach_m));
    for j in lo.1.max(0)..=hi.1.min(grid.height() as i64 - 1) {
        for i in lo.0.max(0)..=hi.0.min(grid.width() as i64 - 1) {
            let c = (i as usize, j as usize);
            if grid.is_blocked(c) {
                let (blo, bhi) = grid.cell_box(c);
                best = best.min(segment_box(a, b, blo, bhi));
            }
        }
    }
    best
}

/// A robot's motion over one control period: a polyline of (time s, x m, y m).
pub type Motion = Vec<(f64, f64, f64)>;

fn at(m: &Motion, t: f64) -> P2 {
    if t <= m[0].0 {
        return (m[0].1, m[0].2);
    }
    for w in m.windows(2) {
        let (t0, t1) = (w[0].0, w[1].0);
        if t <= t1 {
            let s = if t1 > t0 { (t - t0) / (t1 - t0) } else { 1.0 };
            return (w[0].1 + s * (w[1].1 - w[0].1), w[0].2 + s * (w[1].2 - w[0].2));
        }
    }
    let l = m[m.len() - 1];
    (l.1, l.2)
}

/// Exact smallest distance between two robots moving along their polylines over the
/// same time span: between consecutive breakpoints both move linearly.
pub fn motion_distance(m1: &Motion, m2: &Motion) -> f64 {
    let mut ts: Vec<f64> = m1.iter().chain(m2.iter()).map(|p| p.0).collect();
    ts.sort_by(f64::total_cmp);
    ts.dedup();
    let mut best = f64::INFINITY;
    for w in ts.windows(2).chain(std::iter::once(&[ts[0], ts[0]][..])) {
        let (t0, t1) = (w[0], w[w.len() - 1]);
        let (a0, b0) = (at(m1, t0), at(m2, t0));
        let (a1, b1) = (at(m1, t1), at(m2, t1));
        // relative position r(s) = r0 + s (r1 - r0), s in [0, 1]
        let r0 = sub(a0, b0);
        let dr = sub(sub(a1, b1), r0);
        let l2 = dot(dr, dr);
        let s = if l2 > 0.0 {
            (-dot(r0, dr) / l2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        best = best.min(norm((r0.0 + s * dr.0, r0.1 + s * dr.1)));
    }
    best
}

/// The independent check of a period's motions, against the world as it is and
/// against every other robot; what it finds is recorded as collisions.
impl<'r, 'f, 'a> super::mission::Mission<'r, 'f, 'a> {
    /// The independent collision check of this period's motions.
    pub(super) fn check(&mut self, motions: &[Motion], period_end: f64) {
        let res = self.grid.resolution_m();
        for (i, m) in motions.iter().enumerate() {
            let r = self.robots[i].radius_m;
            for w in m.windows(2) {
                let d = obstacle_distance(&self.world, (w[0].1, w[0].2), (w[1].1, w[1].2), r + 2.0 * res);
                self.min_clearance = self.min_clearance.min(d - r);
                if d < r - 1e-9 || (r == 0.0 && d == 0.0) {
                    self.record_collision(w[1].0, i, None, d);
                }
            }
            for (j, other) in motions.iter().enumerate().skip(i + 1) {
                let d = motion_distance(m, other);
                if d < r + self.robots[j].radius_m - 1e-9 {
                    self.record_collision(period_end, i, Some(j), d);
                }
            }
        }
    }

    pub(super) fn record_collision(&mut self, time_s: f64, robot: usize, other: Option<usize>, distance_m: f64) {
        // a robot that can move and runs into a broken-down one is not excused
        let failed = |k: usize| self.states[k].out.failed_at_s.is_some();
        let broken_down = failed(robot) && other.is_none_or(failed);
        self.collisions.push(Collision {
            time_s,
            robot,
            other,
            distance_m,
            broken_down,
        });
        self.events.push(Event {
            time_s,
            kind: EventKind::Collision {
                other,
                distance_m,
                broken_down,
            },
            robot: Some(robot),
            target: None,
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn geometry_primitives() {
        assert!((point_segment((0.0, 1.0), (-1.0, 0.0), (1.0, 0.0)) - 1.0).abs() < 1e-12);
        assert_eq!(segment_segment((0.0, 0.0), (1.0, 1.0), (0.0, 1.0), (1.0, 0.0)), 0.0);
        assert!((segment_box((0.0, 0.0), (0.0, 2.0), (1.0, 0.0), (2.0, 1.0)) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn crossing_robots_meet() {
        let m1 = vec![(0.0, 0.0, 0.0), (1.0, 1.0, 1.0)];
        let m2 = vec![(0.0, 1.0, 0.0), (1.0, 0.0, 1.0)];
        assert!(motion_distance(&m1, &m2) < 1e-12);
        let m3 = vec![(0.0, 5.0, 0.0), (1.0, 5.0, 1.0)];
        assert!((motion_distance(&m1, &m3) - 4.0).abs() < 1e-12);
    }

    #[test]
    fn obstacle_distance_sees_cells_and_border() {
        let mut g = Grid::new(5, 5, 1.0, (0.0, 0.0)).unwrap();
        g.set_blocked((3, 2), true);
        let d = obstacle_distance(&g, (1.5, 2.5), (2.2, 2.5), 3.0);
        assert!((d - 0.8).abs() < 1e-12, "{d}");
        assert_eq!(obstacle_distance(&g, (1.5, 2.5), (-0.1, 2.5), 3.0), 0.0);
    }
}
