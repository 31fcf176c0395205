//! What the unit tests share: seeded small worlds, the safety landscape the features
//! are learned on, learning missions along shortest paths, and walled rooms and maps
//! of rectangles for the targets' fields.

use crate::features::FeatureSet;
use crate::field::{Field, FieldParams};
use crate::grid::{Cell, Grid};
use crate::search::dijkstra;

pub fn world(seed: u64) -> (Grid, Field) {
    let mut g = Grid::new(40, 30, 1.0, (0.0, 0.0)).unwrap();
    let mut s = seed.wrapping_mul(2862933555777941757).wrapping_add(3037000493);
    let mut rnd = |n: usize| {
        s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((s >> 33) as usize) % n
    };
    for _ in 0..6 {
        let (x, y, w, h) = (rnd(34) + 3, rnd(24) + 3, rnd(6) + 1, rnd(6) + 1);
        for j in y..(y + h).min(29) {
            for i in x..(x + w).min(39) {
                g.set_blocked((i, j), true);
            }
        }
    }
    let f = safety(&g);
    (g, f)
}

/// The safety landscape of the tests: A = 10, beta = 1, sigma = -0.5.
pub fn safety(g: &Grid) -> Field {
    crate::field::safety_field(
        g,
        FieldParams {
            a: 10.0,
            beta: 1.0,
            sigma: -0.5,
            ..FieldParams::default()
        },
    )
    .unwrap()
}

/// Walks shortest paths between pseudo-random free cells and offers every pose.
pub fn learn(
    g: &Grid,
    f: &Field,
    set: &mut FeatureSet,
    seed: u64,
    missions: usize,
    mut after: impl FnMut(&FeatureSet),
) {
    let free: Vec<Cell> = (0..g.len())
        .map(|k| g.cell_of(k))
        .filter(|&c| f.activity(c) >= 0.0 && !g.is_blocked(c))
        .collect();
    let mut s = seed;
    let mut pick = || {
        s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        free[((s >> 33) as usize) % free.len()]
    };
    for _ in 0..missions {
        let (a, b) = (pick(), pick());
        let Some((path, _)) = dijkstra::shortest_path(g, a, b) else {
            continue;
        };
        for w in path.windows(3) {
            let h = |p: Cell, q: Cell| (q.1 as f64 - p.1 as f64).atan2(q.0 as f64 - p.0 as f64);
            set.offer(f, w[1], h(w[0], w[1]), h(w[1], w[2]));
            after(set);
        }
    }
}

/// A 24 x 24 map of scattered blocked cells (a fifth to a third of them): many corners.
pub fn scattered(seed: u64) -> (Grid, Field) {
    let mut g = Grid::new(24, 24, 1.0, (0.0, 0.0)).unwrap();
    let mut s = seed.wrapping_mul(2862933555777941757).wrapping_add(7);
    let mut rnd = |n: u64| {
        s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (s >> 33) % n
    };
    let density = 20 + rnd(15);
    for k in 0..g.len() {
        if rnd(100) < density {
            g.set_blocked(g.cell_of(k), true);
        }
    }
    let f = safety(&g);
    (g, f)
}

/// An `n` x `n` room walled round its border.
pub fn walled_room(n: usize) -> Grid {
    let mut g = Grid::new(n, n, 1.0, (0.0, 0.0)).unwrap();
    for k in 0..n {
        for c in [(k, 0), (k, n - 1), (0, k), (n - 1, k)] {
            g.set_blocked(c, true);
        }
    }
    g
}

/// A target's field at decay rate `a`, its corners sealed (as the missions solve it).
pub fn sealed(a: f64) -> FieldParams {
    FieldParams {
        a,
        seal_corners: true,
        ..FieldParams::default()
    }
}

/// A walled `n` x `n` map of seeded random rectangles (2-16 cells a side, about a
/// third of it; never all of its free space) and the free cell nearest its centre.
pub fn rectangles(n: usize, seed: u64) -> (Grid, Cell) {
    let mut g = walled_room(n);
    let mut s = seed.wrapping_mul(2862933555777941757).wrapping_add(3037000493);
    let mut rnd = |m: usize| {
        s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((s >> 33) as usize) % m
    };
    for _ in 0..(0.3 * (n * n) as f64 / 81.0) as usize {
        let (w, h) = (2 + rnd(15), 2 + rnd(15));
        let (x, y) = (rnd(n - w), rnd(n - h));
        // a rectangle that would cover every free cell left is not placed (on a small
        // map one can: n = 17 filled its whole room)
        let covers_all = (0..g.len())
            .map(|k| g.cell_of(k))
            .filter(|&c| !g.is_blocked(c))
            .all(|(i, j)| (x..x + w).contains(&i) && (y..y + h).contains(&j));
        if covers_all {
            continue;
        }
        for j in y..y + h {
            for i in x..x + w {
                g.set_blocked((i, j), true);
            }
        }
    }
    let centre = (0..g.len())
        .map(|k| g.cell_of(k))
        .filter(|&c| !g.is_blocked(c))
        .min_by_key(|&(i, j)| i.abs_diff(n / 2) + j.abs_diff(n / 2))
        .unwrap();
    (g, centre)
}

#[test]
fn a_small_map_of_rectangles_keeps_a_free_cell() {
    // this seed's rectangles once covered the whole room of a 17 x 17 map (the passages
    // property test then panicked looking for its centre)
    let (g, centre) = rectangles(17, 13366226860747268322);
    assert!(!g.is_blocked(centre));
}
