//! Geometry shared by every module: points in metres, distances between cells and
//! between segments, heading changes, and the Morton order of cells.

use crate::grid::Cell;

/// A point in world metres (x right, y up).
pub type P2 = (f64, f64);

/// Euclidean distance between two cell centres, in cells.
pub fn dist(a: Cell, b: Cell) -> f64 {
    ((a.0 as f64 - b.0 as f64).powi(2) + (a.1 as f64 - b.1 as f64).powi(2)).sqrt()
}

/// Euclidean distance between two points (in their unit).
pub fn dist_m(a: P2, b: P2) -> f64 {
    norm(sub(a, b))
}

/// |a - b| wrapped to [0, pi]: the turning angle of the turning-angle channel.
pub fn turning_angle(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(2.0 * std::f64::consts::PI);
    d.min(2.0 * std::f64::consts::PI - d)
}

/// The Morton (Z-order) code of a cell: its coordinates' bits interleaved.
pub fn morton(c: Cell) -> u64 {
    let spread = |v: usize| {
        let mut x = v as u64 & 0xffff_ffff;
        x = (x | (x << 16)) & 0x0000_ffff_0000_ffff;
        x = (x | (x << 8)) & 0x00ff_00ff_00ff_00ff;
        x = (x | (x << 4)) & 0x0f0f_0f0f_0f0f_0f0f;
        x = (x | (x << 2)) & 0x3333_3333_3333_3333;
        (x | (x << 1)) & 0x5555_5555_5555_5555
    };
    spread(c.0) | (spread(c.1) << 1)
}

/// `a - b`.
pub fn sub(a: P2, b: P2) -> P2 {
    (a.0 - b.0, a.1 - b.1)
}

/// The dot product.
pub fn dot(a: P2, b: P2) -> f64 {
    a.0 * b.0 + a.1 * b.1
}

/// The length of a vector.
pub fn norm(a: P2) -> f64 {
    dot(a, a).sqrt()
}

/// Distance from point `p` to segment `ab`.
pub fn point_segment(p: P2, a: P2, b: P2) -> f64 {
    let ab = sub(b, a);
    let l2 = dot(ab, ab);
    let t = if l2 > 0.0 {
        (dot(sub(p, a), ab) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    norm(sub(p, (a.0 + t * ab.0, a.1 + t * ab.1)))
}

fn orient(a: P2, b: P2, c: P2) -> f64 {
    (b.0 - a.0) * (c.1 - a.1) - (b.1 - a.1) * (c.0 - a.0)
}

/// Whether segments `ab` and `cd` properly or improperly intersect.
fn segments_intersect(a: P2, b: P2, c: P2, d: P2) -> bool {
    let (d1, d2) = (orient(c, d, a), orient(c, d, b));
    let (d3, d4) = (orient(a, b, c), orient(a, b, d));
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0)) && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0)) {
        return true;
    }
    (d1 == 0.0 && point_segment(a, c, d) == 0.0)
        || (d2 == 0.0 && point_segment(b, c, d) == 0.0)
        || (d3 == 0.0 && point_segment(c, a, b) == 0.0)
        || (d4 == 0.0 && point_segment(d, a, b) == 0.0)
}

/// Distance between segments `ab` and `cd`.
pub fn segment_segment(a: P2, b: P2, c: P2, d: P2) -> f64 {
    if segments_intersect(a, b, c, d) {
        return 0.0;
    }
    point_segment(a, c, d)
        .min(point_segment(b, c, d))
        .min(point_segment(c, a, b))
        .min(point_segment(d, a, b))
}

/// Distance from segment `ab` to the axis-aligned box `[lo, hi]`.
pub fn segment_box(a: P2, b: P2, lo: P2, hi: P2) -> f64 {
    let inside = |p: P2| p.0 >= lo.0 && p.0 <= hi.0 && p.1 >= lo.1 && p.1 <= hi.1;
    if inside(a) || inside(b) {
        return 0.0;
    }
    let corners = [lo, (hi.0, lo.1), hi, (lo.0, hi.1)];
    let mut best = f64::INFINITY;
    for e in 0..4 {
        best = best.min(segment_segment(a, b, corners[e], corners[(e + 1) % 4]));
    }
    best
}
