//! Invariants of the neural field.

use flbbinn_core::field::partial::Reach;
use flbbinn_core::field::{ActivityKey, Field, FieldParams, SteadyField};
use flbbinn_core::grid::{Cell, Grid, NEIGHBORS8};
use flbbinn_core::search::dijkstra;
use proptest::prelude::*;

fn room(w: usize, h: usize) -> Grid {
    Grid::new(w, h, 1.0, (0.0, 0.0)).unwrap()
}

fn binn(a: f64) -> FieldParams {
    FieldParams {
        a,
        ..FieldParams::default()
    }
}

/// A serpentine of corridors `width` cells wide separated by one-cell walls, with
/// the turn alternating between the right and left ends. Returns the grid, the
/// target (start of the serpentine) and the far end.
fn serpentine(n: usize, width: usize) -> (Grid, Cell, Cell) {
    let mut g = room(n, n);
    let period = width + 1;
    let mut j = width;
    let mut k = 0;
    while j < n {
        for i in 0..n {
            g.set_blocked((i, j), true);
        }
        let gap = if k % 2 == 0 { n - 1 } else { 0 };
        if j + 1 < n {
            g.set_blocked((gap, j), false);
        }
        j += period;
        k += 1;
    }
    // the last band may be cut off by the map edge: find the far end by distance
    let target = (0, 0);
    let d = dijkstra::distances(&g, &[target]);
    let far = (0..g.len())
        .filter(|&k| d[k].is_finite())
        .max_by(|&a, &b| d[a].total_cmp(&d[b]))
        .unwrap();
    let far = g.cell_of(far);
    (g, target, far)
}

/// Climbs the field from `from` by the command-neuron rule (no corner cutting) and
/// returns where it stops and how many steps it took.
fn climb(f: &Field, g: &Grid, from: Cell, max_steps: usize) -> (Cell, usize) {
    let mut c = from;
    for step in 0..max_steps {
        match f.command_neuron(c, |_, dx, dy| g.step_allowed(c, dx, dy)) {
            Some(n) => c = n,
            None => return (c, step),
        }
    }
    (c, max_steps)
}

/// Every free cell connected to the target except the target itself has an allowed
/// neighbour with strictly higher activity: climbing from anywhere ends at the target.
fn assert_no_stall(f: &Field, g: &Grid, target: Cell) -> usize {
    assert_no_stall_by(|c, allowed| f.command_neuron(c, allowed), g, target)
}

/// [`assert_no_stall`] for any command-neuron rule (a field's, a kept steady state's).
fn assert_no_stall_by(
    command: impl Fn(Cell, &dyn Fn(Cell, i64, i64) -> bool) -> Option<Cell>,
    g: &Grid,
    target: Cell,
) -> usize {
    let d = dijkstra::distances(g, &[target]);
    let mut checked = 0;
    for (k, dk) in d.iter().enumerate() {
        let c = g.cell_of(k);
        if !dk.is_finite() || c == target {
            continue;
        }
        let n = command(c, &|_, dx, dy| g.step_allowed(c, dx, dy));
        assert!(n.is_some(), "stall at {c:?}, {dk} cells of path from the target");
        checked += 1;
    }
    checked
}

#[test]
fn steady_state_matches_closed_form_everywhere() {
    for a in [5.0, 10.0] {
        let mut g = room(40, 30);
        for j in 5..25 {
            g.set_blocked((20, j), true);
        }
        let mut f = Field::new(
            &g,
            FieldParams {
                a,
                beta: 1.0,
                ..FieldParams::default()
            },
        )
        .unwrap();
        f.set_targets(&[(3, 4)]).unwrap();
        let rep = f.solve_steady(1e-13, 10_000).unwrap();
        assert!(rep.converged, "{rep:?}");
        let r = f.residual();
        assert!(r < 1e-9, "residual {r} at A = {a}");
    }
}

#[test]
fn transient_converges_to_the_steady_state() {
    let mut g = room(20, 20);
    g.set_blocked((10, 10), true);
    let mut f = Field::new(&g, binn(10.0)).unwrap();
    f.set_targets(&[(2, 3)]).unwrap();
    let mut s = f.clone();
    s.solve_steady(1e-14, 10_000).unwrap();
    for _ in 0..400 {
        f.step(0.5).unwrap();
    }
    for j in 0..20 {
        for i in 0..20 {
            let (a, b) = (f.activity((i, j)), s.activity((i, j)));
            assert!((a - b).abs() <= 1e-12 + 1e-9 * b.abs(), "({i},{j}): {a} vs {b}");
        }
    }
}

/// Explicit Euler of the same equation, for comparison (test only).
fn euler_step(g: &Grid, p: &FieldParams, z: &[f64], target: Cell, dt: f64) -> Vec<f64> {
    let (w, h) = (g.width(), g.height());
    let mut out = z.to_vec();
    for j in 0..h {
        for i in 0..w {
            let k = j * w + i;
            let mut se = 0.0;
            for &(dx, dy) in &NEIGHBORS8 {
                let (x, y) = (i as i64 + dx, j as i64 + dy);
                if g.contains(x, y) {
                    let wgt = p.mu / ((dx * dx + dy * dy) as f64).sqrt();
                    se += wgt * z[y as usize * w + x as usize].max(0.0);
                }
            }
            let mut si = 0.0;
            if (i, j) == target {
                se += p.e;
            }
            if g.is_blocked((i, j)) {
                si += p.e;
            }
            out[k] = z[k] + dt * (-p.a * z[k] + (p.b - z[k]) * se - (p.d + z[k]) * si);
        }
    }
    out
}

#[test]
fn exact_step_is_stable_where_euler_diverges() {
    let mut g = room(15, 15);
    g.set_blocked((7, 7), true);
    let p = binn(5.0);
    let target = (2, 2);
    let mut f = Field::new(&g, p).unwrap();
    f.set_targets(&[target]).unwrap();
    let mut z = vec![0.0; g.len()];
    for _ in 0..30 {
        f.step(1.0).unwrap();
        z = euler_step(&g, &p, &z, target, 1.0);
    }
    for _ in 0..300 {
        f.step(1.0).unwrap();
    }
    for j in 0..15 {
        for i in 0..15 {
            let v = f.activity((i, j));
            assert!((-p.d..=p.b).contains(&v), "exact step left [-D, B]: {v}");
        }
    }
    let diverged = z.iter().any(|v| !v.is_finite() || v.abs() > 1e6);
    assert!(diverged, "explicit Euler should diverge at dt = 1 s");
    // and the exact step at dt = 1 s lands on the steady state
    let mut s = f.clone();
    s.solve_steady(1e-14, 10_000).unwrap();
    assert!((f.activity((5, 5)) - s.activity((5, 5))).abs() < 1e-9);
}

#[test]
fn obstacle_free_activity_falls_strictly_with_path_distance() {
    let p = FieldParams {
        a: 6.83 * 1.0 * 1.0 + 0.01,
        ..FieldParams::default()
    };
    assert!(p.decays());
    // (A, width of the edge band left out): the map edge depresses activity over a
    // band that widens with the decay length, which diverges as A -> 6.83 mu B.
    for (a, band) in [(30.0, 1), (10.0, 2), (7.5, 5), (p.a, 14)] {
        let g = room(61, 53);
        let target = (23, 19);
        let mut f = Field::new(&g, binn(a)).unwrap();
        f.set_targets(&[target]).unwrap();
        f.solve_steady(1e-15, 20_000).unwrap();
        // in free space the path distance is the Euclidean distance
        let d: Vec<f64> = (0..g.len())
            .map(|k| {
                let c = g.cell_of(k);
                ((c.0 as f64 - target.0 as f64).powi(2) + (c.1 as f64 - target.1 as f64).powi(2)).sqrt()
            })
            .collect();
        // Every step toward the target between neighbouring cells climbs strictly. The
        // map edge is the one exception: an edge neuron has 5 neighbours, not 8, so
        // near the edge a step toward the target can lose activity. And the lattice is
        // not perfectly isotropic: a step that brings a robot only a few hundredths of
        // a cell nearer (moving sideways far from the target) is not compared.
        let min_drop = 0.1;
        let edge = |c: Cell| c.0 < band || c.1 < band || c.0 + band >= g.width() || c.1 + band >= g.height();
        let mut bad = Vec::new();
        for k in 0..g.len() {
            let c = g.cell_of(k);
            for &(dx, dy) in &NEIGHBORS8 {
                let (x, y) = (c.0 as i64 + dx, c.1 as i64 + dy);
                if !g.contains(x, y) {
                    continue;
                }
                let n = (x as usize, y as usize);
                if !edge(n) && d[g.index(n)] < d[k] - min_drop && f.key(n) <= f.key(c) {
                    bad.push((c, n));
                }
            }
        }
        assert!(
            bad.is_empty(),
            "A = {a}: {} steps toward the target do not climb, e.g. {:?}",
            bad.len(),
            &bad[..bad.len().min(5)]
        );
    }
}

#[test]
fn log_domain_keeps_order_where_f64_underflows() {
    let (g, target, far) = serpentine(96, 2);
    let mut f = Field::new(&g, binn(10.0)).unwrap();
    f.set_targets(&[target]).unwrap();
    f.solve_steady(1e-12, 100_000).unwrap();
    // plain f64 has flushed the far end to zero, the log part has not
    assert_eq!(f.activity(far), 0.0);
    assert!(f.ln_positive(far) < -1000.0 && f.ln_positive(far).is_finite());
    assert_no_stall(&f, &g, target);
}

/// The acceptance case: 512 x 512, the start more than 2000 cells of path from
/// the target, a robot climbing the steady field from any connected free cell arrives.
#[test]
fn climbing_reaches_the_target_from_everywhere_on_512() {
    let (g, target, far) = serpentine(512, 2);
    let d = dijkstra::distances(&g, &[target]);
    assert!(d[g.index(far)] > 2000.0, "far end only {} cells away", d[g.index(far)]);
    // also at the looser tolerance that learning missions solve to
    for (a, tol) in [(5.0, 1e-12), (10.0, 1e-12), (5.0, 1e-6), (10.0, 1e-6)] {
        let mut f = Field::new(&g, binn(a)).unwrap();
        f.set_targets(&[target]).unwrap();
        let rep = f.solve_steady(tol, 100_000).unwrap();
        assert!(rep.converged, "A = {a}: {rep:?}");
        // the prediction carries corrections down the far tail (e^-180 000 at A = 5):
        // without it, or with it dropped where values leave f64's range, they creep a
        // cell a sweep (58 800 sweeps)
        assert!(rep.sweeps < 100, "A = {a}, tolerance {tol:e}: {rep:?}");
        let checked = assert_no_stall(&f, &g, target);
        eprintln!(
            "A = {a}, tolerance {tol:e}: {} sweeps, {checked} cells climb, far end {:.0} cells of path away",
            rep.sweeps,
            d[g.index(far)]
        );
        assert!(checked > 100_000);
        let (end, steps) = climb(&f, &g, far, 1_000_000);
        assert_eq!(end, target, "A = {a}: stopped after {steps} steps");
    }
}

/// The plateau room (docs/design/field.md): a 70 x 70 walled room with a long inner wall. At A = 5 free space
/// settles on a plateau and the exact model itself has strict local maxima far from
/// the target (they persist in 80-bit arithmetic, so they are not rounding); a robot
/// climbing there stalls and the simulator reports it. At A = 10 there is none.
#[test]
fn paper_parameters_have_true_local_maxima_in_a_plateau_room() {
    let mut g = room(70, 70);
    for i in 0..70 {
        for j in [0, 69] {
            g.set_blocked((i, j), true);
            g.set_blocked((j, i), true);
        }
    }
    for i in 1..60 {
        g.set_blocked((i, 35), true);
    }
    let target = (3, 17);
    let maxima = |a: f64| {
        let mut f = Field::new(&g, binn(a)).unwrap();
        f.set_targets(&[target]).unwrap();
        f.solve_steady(1e-15, 50_000).unwrap();
        let d = dijkstra::distances(&g, &[target]);
        (0..g.len())
            .filter(|&k| d[k].is_finite() && g.cell_of(k) != target)
            .filter(|&k| {
                let c = g.cell_of(k);
                f.command_neuron(c, |_, dx, dy| g.step_allowed(c, dx, dy)).is_none()
            })
            .map(|k| g.cell_of(k))
            .collect::<Vec<_>>()
    };
    let at5 = maxima(5.0);
    assert!(!at5.is_empty(), "expected the plateau maxima at A = 5");
    assert!(at5.iter().all(|c| c.0 > 30), "maxima far from the target: {at5:?}");
    assert!(maxima(10.0).is_empty());
}

/// A seeded xorshift generator: each call gives a number below its argument.
fn xorshift(seed: u64) -> impl FnMut(usize) -> usize {
    let mut s = seed | 1;
    move |k: usize| {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s % k as u64) as usize
    }
}

/// A `w` x `h` room with `w * h / 6` cells blocked where `rnd` says (some twice).
fn walls(w: usize, h: usize, rnd: &mut impl FnMut(usize) -> usize) -> Grid {
    let mut g = room(w, h);
    for _ in 0..(w * h / 6) {
        g.set_blocked((rnd(w), rnd(h)), true);
    }
    g
}

/// A `w` x `h` map with obstacles scattered at `density` (seeded) and a free target cell.
fn scattered(w: usize, h: usize, seed: u64, density: f64) -> (Grid, (usize, usize)) {
    let mut g = room(w, h);
    let mut s = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    for k in 0..w * h {
        s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        if ((s >> 33) as f64 / (1u64 << 31) as f64) < density {
            let c = g.cell_of(k);
            g.set_blocked(c, true);
        }
    }
    let target = ((seed as usize) % w, (seed as usize / 7) % h);
    g.set_blocked(target, false);
    (g, target)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// The steady solve (extended-range floats for beta = 0) leaves a fixed point of
    /// the field's own update (kernel arithmetic, log domain where tiny), with random
    /// walls, targets and decay rates; only obstacles are negative.
    #[test]
    fn steady_solve_is_a_fixed_point_of_the_update(w in 3usize..48, h in 3usize..48, seed in any::<u64>(), a in 1.0f64..14.0, n_targets in 1usize..4, seal in any::<bool>()) {
        let mut rnd = xorshift(seed);
        let g = walls(w, h, &mut rnd);
        let targets: Vec<Cell> = (0..n_targets).map(|_| (rnd(w), rnd(h))).filter(|&c| !g.is_blocked(c)).collect();
        prop_assume!(!targets.is_empty());
        let mut f = Field::new(&g, FieldParams { seal_corners: seal, ..binn(a) }).unwrap();
        f.set_targets(&targets).unwrap();
        let rep = f.solve_steady(1e-13, 100_000).unwrap();
        prop_assert!(rep.converged, "{rep:?}");
        prop_assert!(f.residual() < 1e-9, "residual {}", f.residual());
        // the vectorised synchronous step reads the same connections: it leaves the
        // steady state where it is
        let before = f.activity_grid();
        f.step(1.0).unwrap();
        for (k, (&z0, &z1)) in before.iter().zip(&f.activity_grid()).enumerate() {
            prop_assert!((z1 - z0).abs() <= 1e-9 * z0.abs().max(1e-200), "cell {}: {} -> {}", k, z0, z1);
        }
        for j in 0..h {
            for i in 0..w {
                let z = f.activity((i, j));
                prop_assert!((-1.0..=1.0).contains(&z));
                prop_assert_eq!(z < 0.0, g.is_blocked((i, j)), "({}, {}) {}", i, j, z);
            }
        }
    }

    #[test]
    fn activity_stays_in_bounds_and_order_free(
        w in 3usize..24, h in 3usize..24, seed in 0u64..1000, density in 0.0f64..0.4,
        a in 1.0f64..40.0, beta in 0.0f64..1.0, sigma in -1.5f64..0.0, dt in 0.001f64..5.0, seal in any::<bool>(),
    ) {
        let (g, target) = scattered(w, h, seed, density);
        let p = FieldParams { a, beta, sigma, seal_corners: seal, ..FieldParams::default() };
        let mut f = Field::new(&g, p).unwrap();
        f.set_targets(&[target]).unwrap();
        for _ in 0..20 {
            f.step(dt).unwrap();
            for v in f.activity_grid() {
                prop_assert!(v >= -p.d - 1e-12 && v <= p.b + 1e-12, "{v}");
            }
        }
        // the same inputs give the same state on one thread as on many
        let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
        let mut one = Field::new(&g, p).unwrap();
        one.set_targets(&[target]).unwrap();
        pool.install(|| { for _ in 0..20 { one.step(dt).unwrap(); } });
        prop_assert_eq!(one.activity_grid(), f.activity_grid());
        // The steady solve converges fast when free space decays (A >= 6.83 mu B). Below
        // that, in the plateau regime, it may creep (the case kept below crept until the
        // solves measured positive activity relatively). So convergence is asserted
        // where the field decays, and bounds everywhere.
        let mut st = f.clone();
        let rep = st.solve_steady(1e-13, 20_000).unwrap();
        for v in st.activity_grid() {
            prop_assert!(v >= -p.d - 1e-12 && v <= p.b + 1e-12, "{v}");
        }
        if a >= 6.83 * p.mu * p.b {
            prop_assert!(rep.converged);
            prop_assert!(st.residual() < 1e-9);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// With corners sealed the field's connections are the robot's moves, so at A = 10
    /// (no plateau) a robot climbs to the target from every cell it can reach, on maps
    /// dense enough to be full of diagonal pinholes.
    #[test]
    fn sealed_corners_leave_no_cell_a_robot_cannot_climb_from(
        w in 4usize..40, h in 4usize..40, seed in 0u64..100_000, density in 0.2f64..0.45,
    ) {
        let (g, target) = scattered(w, h, seed, density);
        let mut f = Field::new(&g, FieldParams { a: 10.0, seal_corners: true, ..FieldParams::default() }).unwrap();
        f.set_targets(&[target]).unwrap();
        prop_assert!(f.solve_steady(1e-12, 100_000).unwrap().converged);
        let d = dijkstra::distances(&g, &[target]);
        for (k, dk) in d.iter().enumerate() {
            let c = g.cell_of(k);
            if c == target || g.is_blocked(c) {
                continue;
            }
            if dk.is_finite() {
                prop_assert!(f.command_neuron(c, |_, dx, dy| g.step_allowed(c, dx, dy)).is_some(), "stall at {:?}", c);
            } else {
                // no move leads there, so no activity does either
                prop_assert!(f.activity(c) <= 0.0, "{:?} unreachable but active: {}", c, f.activity(c));
            }
        }
    }
}

/// The case the seal is for: two free cells that touch only at a blocked corner. The
/// paper's kernel passes activity through it, so the cell beyond is active although no
/// move reaches it, and a robot there sits on a maximum it cannot leave towards the
/// target; sealed, that pocket holds no activity and every reachable cell climbs.
#[test]
fn a_diagonal_pinhole_leaks_activity_unless_sealed() {
    // a room x <= 3 with the target, walls at x = 4 and x = 5 open only at (4, 2) and
    // (5, 1), and a pocket x >= 6: (4, 2) and (5, 1) touch across (4, 1) and (5, 2),
    // both blocked, so no move joins the pocket to the room
    let mut g = room(9, 5);
    for j in 0..5 {
        g.set_blocked((4, j), j != 2);
        g.set_blocked((5, j), j != 1);
    }
    let target = (1, 2);
    let pocket = (7, 2);
    let d = dijkstra::distances(&g, &[target]);
    assert!(
        !d[g.index(pocket)].is_finite(),
        "the pocket must be unreachable by moves"
    );
    let solve = |seal: bool| {
        let mut f = Field::new(
            &g,
            FieldParams {
                a: 10.0,
                seal_corners: seal,
                ..FieldParams::default()
            },
        )
        .unwrap();
        f.set_targets(&[target]).unwrap();
        assert!(f.solve_steady(1e-13, 100_000).unwrap().converged);
        f
    };
    assert!(
        solve(false).activity(pocket) > 0.0,
        "the paper's kernel leaks through the pinhole"
    );
    assert_eq!(solve(true).activity(pocket), 0.0);
}

#[test]
fn the_steady_solve_converges_in_a_plateau_case_with_the_safety_term() {
    // the case the property test found: until the solves of (7) measured positive
    // activity relatively (docs/design.md) it still changed by 1e-5 after 100 000
    // sweeps, shrinking only like 1/sweeps; now it converges in about 240
    let (w, h, seed, density) = (22usize, 23usize, 568u64, 0.09241504733289961);
    let (g, target) = scattered(w, h, seed, density);
    let p = FieldParams {
        a: 4.511372778234738,
        beta: 0.5114601500771763,
        sigma: -0.6716294491432278,
        ..FieldParams::default()
    };
    let mut f = Field::new(&g, p).unwrap();
    f.set_targets(&[target]).unwrap();
    let r = f.solve_steady(1e-13, 20_000).unwrap();
    eprintln!(
        "after {} sweeps: change {:.3e}, residual {:.3e}",
        r.sweeps,
        r.max_change,
        f.residual()
    );
    assert!(r.converged && r.sweeps < 2_000, "{r:?}");
    assert!(f.residual() < 1e-9);
}

/// A `n` x `n` walled map of seeded random rectangles (2-16 cells a side) covering
/// about a third of it, and a free target cell in its largest part.
fn rectangles(n: usize, seed: u64) -> (Grid, Cell) {
    let mut g = room(n, n);
    let mut rnd = xorshift(seed);
    for k in 0..n {
        for c in [(k, 0), (k, n - 1), (0, k), (n - 1, k)] {
            g.set_blocked(c, true);
        }
    }
    for _ in 0..(0.3 * (n * n) as f64 / 81.0) as usize {
        let (w, h) = (2 + rnd(15), 2 + rnd(15));
        let (x, y) = (rnd(n - w), rnd(n - h));
        for j in y..y + h {
            for i in x..x + w {
                g.set_blocked((i, j), true);
            }
        }
    }
    // right of the centre on its row, else the first free cell (a row all blocked:
    // n = 48, seed 158)
    let centre = (n / 2..n)
        .map(|i| (i, n / 2))
        .chain((0..n * n).map(|k| (k % n, k / n)))
        .find(|&c| !g.is_blocked(c))
        .unwrap();
    (g, centre)
}

/// On open maps the first pass orders some regions from the wrong side (it misses what
/// a neuron gets back from those after it, most in open space), and corrections then
/// crossed them a cell a sweep: on this map the solve took 58 sweeps to 1e-12 (30 to
/// 1e-6) before the neurons were sorted again when the sweeps stall (24 and 13 since).
/// The state is still the update's fixed point and climbable from every cell.
#[test]
fn the_steady_solve_sorts_again_where_its_first_order_is_wrong() {
    let (g, target) = rectangles(384, 7);
    for tol in [1e-6, 1e-12] {
        // sealed corners: rectangles meet at corners, and the paper's kernel leaks there
        let mut f = Field::new(
            &g,
            FieldParams {
                seal_corners: true,
                ..binn(10.0)
            },
        )
        .unwrap();
        f.set_targets(&[target]).unwrap();
        let rep = f.solve_steady(tol, 100_000).unwrap();
        eprintln!("tolerance {tol:e}: {rep:?}, residual {:e}", f.residual());
        assert!(rep.converged, "{rep:?}");
        assert!(rep.sweeps <= 40, "{rep:?}");
        assert!(f.residual() <= 10.0 * tol, "residual {}", f.residual());
        let before = f.activity_grid();
        f.step(1.0).unwrap();
        let after = f.activity_grid();
        for (k, (&z0, &z1)) in before.iter().zip(&after).enumerate() {
            assert!(
                (z1 - z0).abs() <= 100.0 * tol * z0.abs().max(1e-200),
                "cell {k}: {z0} -> {z1}"
            );
        }
        assert!(assert_no_stall(&f, &g, target) > 90_000);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(40))]

    /// After a change of the world (cells blocked and freed, the target's region cut or
    /// joined, a door opened onto a region that had no activity), a solve from the state
    /// before gives the steady state a solve from rest gives, to the tolerance, and so
    /// do the sparse solve told which cells changed and the solve in place on the kept
    /// order of activities (where it does not decline); robots climb them all from every
    /// cell they can reach (sealed corners, A >= 10).
    #[test]
    fn a_solve_from_the_state_before_a_change_is_a_solve_from_rest(w in 4usize..60, h in 4usize..60, seed in any::<u64>(), a in 5.0f64..14.0, changes in 1usize..12, seal in any::<bool>()) {
        use flbbinn_core::field::SteadyField;
        let mut rnd = xorshift(seed);
        let mut g = walls(w, h, &mut rnd);
        let target = (rnd(w), rnd(h));
        g.set_blocked(target, false);
        let p = FieldParams { seal_corners: seal, ..binn(a) };
        let mut before = Field::new(&g, p).unwrap();
        before.set_targets(&[target]).unwrap();
        before.solve_steady(1e-13, 100_000).unwrap();
        let prior = SteadyField::of(&before);
        let mut changed = Vec::new();
        for _ in 0..changes {
            let c = (rnd(w), rnd(h));
            if c != target {
                let b = !g.is_blocked(c);
                g.set_blocked(c, b);
                changed.push(c);
            }
        }
        let mut cold = Field::new(&g, p).unwrap();
        cold.set_targets(&[target]).unwrap();
        prop_assert!(cold.solve_steady(1e-13, 100_000).unwrap().converged);
        for sparse in [false, true] {
            let mut warm = Field::new(&g, p).unwrap();
            warm.set_targets(&[target]).unwrap();
            let rep = if sparse {
                warm.solve_steady_after(&prior, &changed, 1e-13, 100_000).unwrap()
            } else {
                warm.solve_steady_from(&prior, 1e-13, 100_000).unwrap()
            };
            prop_assert!(rep.converged, "{:?}", rep);
            prop_assert!(warm.residual() < 1e-9, "sparse {}: residual {}", sparse, warm.residual());
            for j in 0..h {
                for i in 0..w {
                    let (x, y) = (cold.ln_positive((i, j)), warm.ln_positive((i, j)));
                    prop_assert_eq!(x.is_finite(), y.is_finite(), "sparse {}, ({}, {}): {} vs {}", sparse, i, j, x, y);
                    if x.is_finite() {
                        prop_assert!((x - y).abs() <= 1e-9 * x.abs().max(1.0), "sparse {}, ({}, {}): ln {} vs {}", sparse, i, j, x, y);
                    } else {
                        let (zx, zy) = (cold.activity((i, j)), warm.activity((i, j)));
                        prop_assert!((zx - zy).abs() <= 1e-9, "sparse {}, ({}, {}): {} vs {}", sparse, i, j, zx, zy);
                    }
                }
            }
            // with the seal and A = 10 or more free space has no local maximum (below 6.83
            // the model itself has them)
            if seal && a >= 10.0 {
                assert_no_stall(&warm, &g, target);
            }
        }
        let mut kept = prior.clone();
        if let Some(rep) = kept.settle(&g, &p, &[target], &changed, 1e-13, 100_000).unwrap() {
            prop_assert!(rep.converged, "{:?}", rep);
            same_order(&cold, &kept, w, h)?;
            if seal && a >= 10.0 {
                assert_no_stall_by(|c, allowed| kept.command_neuron(c, allowed), &g, target);
            }
        } else {
            prop_assert_eq!(&kept, &prior, "a solve that declines changes nothing");
        }
    }

    /// A change far from the target's walls and doors (a block appearing or going in
    /// open space) is solved in place, and gives what a solve from rest gives.
    #[test]
    fn a_local_change_is_solved_in_place(w in 20usize..90, h in 20usize..90, seed in any::<u64>(), side in 1usize..5) {
        use flbbinn_core::field::SteadyField;
        let mut rnd = xorshift(seed);
        let mut g = room(w, h);
        for _ in 0..(w * h / 40) {
            g.set_blocked((rnd(w), rnd(h)), true);
        }
        let target = (rnd(w), rnd(h));
        g.set_blocked(target, false);
        let p = FieldParams { seal_corners: true, ..binn(10.0) };
        let mut f = Field::new(&g, p).unwrap();
        f.set_targets(&[target]).unwrap();
        f.solve_steady(1e-13, 100_000).unwrap();
        let mut kept = SteadyField::of(&f);
        let at = (rnd(w - side), rnd(h - side));
        for step in 0..2 {
            // a block appears, then goes again
            let mut changed = Vec::new();
            for j in at.1..at.1 + side {
                for i in at.0..at.0 + side {
                    if (i, j) != target && (step == 1 || !g.is_blocked((i, j))) {
                        g.set_blocked((i, j), step == 0);
                        changed.push((i, j));
                    }
                }
            }
            let mut cold = Field::new(&g, p).unwrap();
            cold.set_targets(&[target]).unwrap();
            cold.solve_steady(1e-13, 100_000).unwrap();
            let before = kept.clone();
            match kept.settle(&g, &p, &[target], &changed, 1e-13, 100_000).unwrap() {
                Some(rep) => {
                    prop_assert!(rep.converged, "{:?}", rep);
                    same_order(&cold, &kept, w, h)?;
                    assert_no_stall_by(|c, allowed| kept.command_neuron(c, allowed), &g, target);
                }
                None => {
                    prop_assert_eq!(&kept, &before);
                    kept = SteadyField::of(&cold);
                }
            }
        }
    }
}

/// A kept steady state orders the neurons as the field does, to the solves' tolerance
/// (positive activity in ln; at or below zero to the f32 the kept order holds).
fn same_order(f: &Field, s: &flbbinn_core::field::SteadyField, w: usize, h: usize) -> Result<(), TestCaseError> {
    for j in 0..h {
        for i in 0..w {
            let (x, y) = (f.key((i, j)), s.key((i, j)));
            match (x.ln_positive(), y.ln_positive()) {
                (Some(a), Some(b)) => prop_assert!(
                    (a - b).abs() <= 1e-9 * a.abs().max(1.0),
                    "({}, {}): ln {} vs {}",
                    i,
                    j,
                    a,
                    b
                ),
                (None, None) => {
                    let (a, b) = (f.activity((i, j)), s.key((i, j)).non_positive().unwrap_or(f64::NAN));
                    prop_assert!(
                        (a - b).abs() <= 1e-6 * a.abs().max(1e-30),
                        "({}, {}): {} vs {}",
                        i,
                        j,
                        a,
                        b
                    );
                }
                (a, b) => prop_assert!(false, "({}, {}): {:?} vs {:?}", i, j, a, b),
            }
        }
    }
    Ok(())
}

/// Closing the only door of a room cuts it off: its neurons must fall to rest, which
/// no relaxation reaches. Where free space decays (A = 10) the solve in place finds
/// them and sets them to rest, and gives what a solve from rest gives; where it does
/// not (A = 5, a region cut off may keep activity of its own) it declines and changes
/// nothing. Opening the door again (the room has no activity, a first pass sets it) is
/// solved in place and gives what a solve from rest gives.
#[test]
fn closing_a_door_is_solved_in_place_where_free_space_decays_and_opening_it_is_too() {
    use flbbinn_core::field::SteadyField;
    for a in [10.0, 5.0] {
        let mut g = room(30, 20);
        for j in 0..20 {
            if j != 10 {
                g.set_blocked((15, j), true);
            }
        }
        let target = (3, 4);
        let p = FieldParams {
            seal_corners: true,
            ..binn(a)
        };
        let solve = |g: &Grid| {
            let mut f = Field::new(g, p).unwrap();
            f.set_targets(&[target]).unwrap();
            assert!(f.solve_steady(1e-13, 100_000).unwrap().converged);
            f
        };
        let open = SteadyField::of(&solve(&g));
        assert!(open.key((25, 10)).ln_positive().is_some());
        g.set_blocked((15, 10), true);
        let closed = solve(&g);
        assert!(closed.ln_positive((25, 10)).is_infinite());
        let mut kept = open.clone();
        let rep = kept.settle(&g, &p, &[target], &[(15, 10)], 1e-13, 100_000).unwrap();
        if a < 6.83 {
            assert_eq!(rep, None, "A = {a}");
            assert_eq!(kept, open, "a solve that declines changes nothing");
        } else {
            let rep = rep.expect("free space decays: solved in place");
            assert!(rep.converged, "{rep:?}");
            assert!(kept.key((25, 10)).ln_positive().is_none());
            same_order(&closed, &kept, 30, 20).unwrap();
            assert_no_stall_by(|c, allowed| kept.command_neuron(c, allowed), &g, target);
        }
        let mut kept = SteadyField::of(&closed);
        g.set_blocked((15, 10), false);
        let rep = kept
            .settle(&g, &p, &[target], &[(15, 10)], 1e-13, 100_000)
            .unwrap()
            .expect("a door opening is local");
        assert!(rep.converged, "{rep:?}");
        same_order(&solve(&g), &kept, 30, 20).unwrap();
        if a >= 10.0 {
            assert_no_stall_by(|c, allowed| kept.command_neuron(c, allowed), &g, target);
        }
    }
}

/// Checks a field solved where read (`field/partial.rs`) against the whole solve
/// `full` (to 1e-13): every key it knows is the whole solve's to `slack` in ln (a
/// non-positive one to 1e-6), every neuron it does not know is below its floor in the
/// whole solve, and from every free cell it knows the command neuron is the whole
/// solve's or one within `slack` of it. Returns how many cells it knows.
fn check_where_read(g: &Grid, full: &Field, s: &SteadyField, slack: f64) -> usize {
    let mut known = 0;
    for j in 0..g.height() {
        for i in 0..g.width() {
            let c = (i, j);
            let Some(k) = s.known(c) else {
                if let Some(l) = full.key(c).ln_positive() {
                    assert!(
                        l < s.floor() + 1e-9,
                        "{c:?} at ln {l} unknown above the floor {}",
                        s.floor()
                    );
                }
                continue;
            };
            known += 1;
            let f = full.key(c);
            match (k.ln_positive(), f.ln_positive()) {
                (Some(a), Some(b)) => assert!((a - b).abs() <= slack, "{c:?}: ln {a} against {b}"),
                (None, None) => {
                    let (a, b) = (k.non_positive().unwrap(), f.non_positive().unwrap());
                    assert!((a - b).abs() <= 1e-6, "{c:?}: {a} against {b}");
                }
                (a, b) => panic!("{c:?}: {a:?} against {b:?}"),
            }
            if !g.is_blocked(c) {
                let allowed = |_: Cell, dx: i64, dy: i64| g.step_allowed(c, dx, dy);
                let (mine, theirs) = (s.command_neuron(c, allowed), full.command_neuron(c, allowed));
                if mine != theirs {
                    // a tie to the tolerance
                    let ln = |n: Option<Cell>| n.map_or(full.key(c), |n| full.key(n)).ln_positive().unwrap();
                    assert!(
                        ln(mine) >= ln(theirs) - slack,
                        "from {c:?}: {mine:?} against {theirs:?}"
                    );
                }
            }
        }
    }
    known
}

/// The whole solve of `target`'s field to `tol`.
fn whole(g: &Grid, p: FieldParams, target: Cell, tol: f64) -> Field {
    let mut f = Field::new(g, p).unwrap();
    f.set_targets(&[target]).unwrap();
    assert!(f.solve_steady(tol, 100_000).unwrap().converged);
    f
}

/// The slack of a check against the whole solves to 1e-13 (`full` on each map of
/// `worlds`): twice what the whole solves to `tol` are off by from them, or `off`
/// where that is more, and twice the tolerance. A solve that stops where no neuron
/// moved by more than `tol` in a sweep is off by about `tol` over one less the
/// sweeps' contraction (0.3-0.45 a sweep), which the whole solves' error need not show:
/// they often stop well below it (a field solved where read on a 141^2 map at A = 10
/// and 1e-6 was off by 1.11e-6, the whole solve to 1e-6 by 4.3e-8).
fn slack(worlds: &[(&Grid, &Field)], p: FieldParams, target: Cell, tol: f64, off: f64) -> f64 {
    2.0 * worlds
        .iter()
        .map(|(m, f)| ln_gap(m, f, &whole(m, p, target, tol)))
        .fold(off, f64::max)
        + 2.0 * tol
}

/// The largest difference in ln between two fields' positive activities.
fn ln_gap(g: &Grid, a: &Field, b: &Field) -> f64 {
    (0..g.len())
        .map(|k| g.cell_of(k))
        .filter_map(|c| Some((a.key(c).ln_positive()? - b.key(c).ln_positive()?).abs()))
        .fold(0.0, f64::max)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// A field solved where read (our addition `where_read`) knows the steady state's
    /// order where it says it does, down to the cells it must reach: one of the robots
    /// (the assignment's read; then the highest robot is the whole solve's) or all of
    /// them, on random maps of rectangles, decay rates and tolerances.
    #[test]
    fn a_field_solved_where_read_is_the_steady_state_where_it_knows_it(
        n in 48usize..128,
        seed in 0u64..1000,
        a in prop::sample::select(vec![7.5, 10.0, 20.0]),
        seal in any::<bool>(),
        tol in prop::sample::select(vec![1e-6, 1e-10]),
        picks in prop::collection::vec(0usize..1_000_000, 1..6),
    ) {
        let (g, target) = rectangles(n, seed);
        let p = FieldParams { a, seal_corners: seal, ..FieldParams::default() };
        let full = whole(&g, p, target, 1e-13);
        // what the whole solve to `tol` is off by, and as much again
        let slack = slack(&[(&g, &full)], p, target, tol, 0.0);
        let reached: Vec<Cell> = (0..g.len()).map(|k| g.cell_of(k)).filter(|&c| full.key(c).ln_positive().is_some()).collect();
        let robots: Vec<Cell> = picks.iter().map(|&k| reached[k % reached.len()]).collect();
        for reach in [Reach::Any(&robots), Reach::All(&robots)] {
            let (s, _, _) = SteadyField::solve_where_read(&g, p, target, reach, None, tol, 100_000).unwrap();
            check_where_read(&g, &full, &s, slack);
            match reach {
                Reach::Any(r) => {
                    let best = |key: &dyn Fn(Cell) -> ActivityKey| r.iter().copied().max_by_key(|&c| key(c));
                    prop_assert!(r.iter().any(|&c| s.known(c).is_some()));
                    prop_assert_eq!(best(&|c| s.key(c)), best(&|c| full.key(c)));
                }
                Reach::All(r) => prop_assert!(r.iter().all(|&c| s.known(c).is_some())),
            }
        }
    }
}

/// On a random map of rectangles of `n` cells a side, a target's field with decay
/// rate `a` solved where read to `tol`, down to a robot among the highest twentieth of
/// the cells the field reaches (`pick`): the map, the target, the parameters, the whole
/// solve to 1e-13 and the field.
fn solved_near_target(
    n: usize,
    seed: u64,
    a: f64,
    seal: bool,
    tol: f64,
    pick: usize,
) -> (Grid, Cell, FieldParams, Field, SteadyField) {
    let (g, target) = rectangles(n, seed);
    let p = FieldParams {
        a,
        seal_corners: seal,
        ..FieldParams::default()
    };
    let full = whole(&g, p, target, 1e-13);
    let mut reached: Vec<Cell> = (0..g.len())
        .map(|k| g.cell_of(k))
        .filter(|&c| full.key(c).ln_positive().is_some())
        .collect();
    reached.sort_by_key(|c| std::cmp::Reverse(full.key(*c)));
    let robot = reached[pick % (reached.len() / 20).max(1)];
    let (s, _, _) = SteadyField::solve_where_read(&g, p, target, Reach::All(&[robot]), None, tol, 100_000).unwrap();
    (g, target, p, full, s)
}

/// Whether every cell `s` knows lies where a change of the world can move it.
fn known_inside_its_box(g: &Grid, s: &SteadyField) -> bool {
    (0..g.len())
        .map(|k| g.cell_of(k))
        .all(|c| s.known(c).is_none() || s.moved_by(c))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// A field solved where read stays the steady state where it knows it when the
    /// world changes where it says no change can move that (`SteadyField::moved_by`):
    /// cells blocked or freed just outside that box and further away, on random maps
    /// of rectangles, decay rates and tolerances, checked against the whole solve of
    /// the changed world; every cell it knows is inside the box.
    #[test]
    fn a_field_solved_where_read_is_kept_by_changes_that_cannot_move_it(
        n in 96usize..160,
        seed in 0u64..1000,
        a in prop::sample::select(vec![7.5, 10.0, 20.0]),
        seal in any::<bool>(),
        tol in prop::sample::select(vec![1e-6, 1e-10]),
        pick in 0usize..1_000_000,
        flips in prop::collection::vec(0usize..1_000_000, 1..40),
    ) {
        let (g, target, p, full, s) = solved_near_target(n, seed, a, seal, tol, pick);
        prop_assume!(!s.is_whole());
        prop_assert!(known_inside_its_box(&g, &s));
        // half the changes on the cells just outside the box, half anywhere outside it
        let outside: Vec<Cell> = (0..g.len()).map(|k| g.cell_of(k)).filter(|&c| !s.moved_by(c)).collect();
        prop_assume!(!outside.is_empty());
        let beside: Vec<Cell> = outside
            .iter()
            .copied()
            .filter(|&c| {
                NEIGHBORS8.iter().any(|&(dx, dy)| {
                    let (x, y) = (c.0 as i64 + dx, c.1 as i64 + dy);
                    g.contains(x, y) && s.moved_by((x as usize, y as usize))
                })
            })
            .collect();
        let mut h = g.clone();
        for (k, &f) in flips.iter().enumerate() {
            let c = if k % 2 == 0 && !beside.is_empty() { beside[f % beside.len()] } else { outside[f % outside.len()] };
            h.set_blocked(c, !h.is_blocked(c));
        }
        let changed = whole(&h, p, target, 1e-13);
        let slack = slack(&[(&g, &full), (&h, &changed)], p, target, tol, 0.0);
        check_where_read(&h, &changed, &s, slack);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// A field solved where read and settled in place after the world changed where it
    /// can move what it knows (cells blocked or freed among and beside the neurons it
    /// knows, as a disc or a sudden obstacle does), its neurons held at rest kept so,
    /// is the steady state where it then says it knows it: checked against the whole
    /// solve of the changed world, on random maps of rectangles, decay rates and
    /// tolerances. It stays known only where read: its box and what it knows do not
    /// grow past its neurons.
    #[test]
    fn a_field_solved_where_read_settled_in_place_is_the_steady_state_where_it_knows_it(
        n in 96usize..160,
        seed in 0u64..1000,
        a in prop::sample::select(vec![7.5, 10.0, 20.0]),
        seal in any::<bool>(),
        tol in prop::sample::select(vec![1e-6, 1e-10]),
        pick in 0usize..1_000_000,
        flips in prop::collection::vec(0usize..1_000_000, 1..8),
    ) {
        let (g, target, p, full, mut s) = solved_near_target(n, seed, a, seal, tol, pick);
        prop_assume!(!s.is_whole());
        // half the changes among the cells it knows, half anywhere a change can move it
        let inside: Vec<Cell> = (0..g.len()).map(|k| g.cell_of(k)).filter(|&c| s.moved_by(c) && c != target).collect();
        let known: Vec<Cell> = inside.iter().copied().filter(|&c| s.known(c).is_some()).collect();
        let mut h = g.clone();
        let mut changed = Vec::new();
        for (k, &f) in flips.iter().enumerate() {
            let c = if k % 2 == 0 && !known.is_empty() { known[f % known.len()] } else { inside[f % inside.len()] };
            if !changed.contains(&c) {
                h.set_blocked(c, !h.is_blocked(c));
                changed.push(c);
            }
        }
        let before = s.clone();
        let Some(_) = s.settle(&h, &p, &[target], &changed, tol, 100_000).unwrap() else {
            // a change that may cut a region off: declined, nothing changed
            prop_assert_eq!(&s, &before);
            return Ok(());
        };
        prop_assert!(!s.is_whole());
        let now = whole(&h, p, target, 1e-13);
        // what the whole solves to `tol` are off by, and the whole field settled in place
        // to `tol` (its sweeps stop on the same test, from another start), and as much
        // again
        let mut settled = SteadyField::of(&whole(&g, p, target, tol));
        let off = settled.settle(&h, &p, &[target], &changed, tol, 100_000).unwrap().map_or(0.0, |_| {
            (0..h.len())
                .map(|k| h.cell_of(k))
                .filter_map(|c| Some((settled.key(c).ln_positive()? - now.key(c).ln_positive()?).abs()))
                .fold(0.0, f64::max)
        });
        let slack = slack(&[(&g, &full), (&h, &now)], p, target, tol, off);
        check_where_read(&h, &now, &s, slack);
        prop_assert!(s.bytes() <= before.bytes());
        prop_assert!(known_inside_its_box(&g, &s));
    }
}

/// On a large map a robot near the target needs a small part of its field: solved
/// where read the field knows a few per cent of the map, in a box round them, right;
/// a read further away solves further, and a field solved from a given stop stops
/// there.
#[test]
fn a_field_solved_where_read_knows_little_of_a_large_map_and_grows_with_its_reads() {
    let (g, target) = rectangles(384, 3);
    let p = FieldParams {
        a: 10.0,
        seal_corners: true,
        ..FieldParams::default()
    };
    let full = whole(&g, p, target, 1e-13);
    let tol = 1e-6;
    let slack = slack(&[(&g, &full)], p, target, tol, 0.0);
    let near = (target.0 + 6..g.width())
        .map(|i| (i, target.1))
        .find(|&c| !g.is_blocked(c))
        .unwrap();
    let (s, _, solves) = SteadyField::solve_where_read(&g, p, target, Reach::All(&[near]), None, tol, 100_000).unwrap();
    let known = check_where_read(&g, &full, &s, slack);
    assert_eq!(solves, 1);
    assert!(!s.is_whole() && known < g.len() / 20, "knows {known} of {}", g.len());
    assert!(s.bytes() < (g.len() as u64) * 8 / 10, "{} bytes", s.bytes());
    // a cell far down: further solves, each deeper
    let far = (0..g.len())
        .map(|k| g.cell_of(k))
        .filter(|&c| s.known(c).is_none() && full.key(c).ln_positive().is_some_and(|l| l > 3.0 * s.floor()))
        .min_by(|a, b| full.key(*a).cmp(&full.key(*b)))
        .unwrap();
    let (t, _, _) =
        SteadyField::solve_where_read(&g, p, target, Reach::All(&[far]), Some(s.stop()), tol, 100_000).unwrap();
    let more = check_where_read(&g, &full, &t, slack);
    assert!(t.known(far).is_some() && more > known && t.floor() < s.floor());
    let (u, _, solves) =
        SteadyField::solve_where_read(&g, p, target, Reach::All(&[]), Some(s.stop()), tol, 100_000).unwrap();
    assert_eq!((solves, u.stop(), u.floor()), (1, s.stop(), s.floor()));
}

/// Equation (7) on a 3 x 1 map (obstacle, free cell, target) solved by the core against
/// its fixed point worked out here by hand: each neuron's steady value given its
/// neighbours, `(B S_e - D S_i) / (A + S_e + S_i)` with `S_e = [I]+ + w [zeta_l]+` and
/// `S_i = [I]- + beta w [zeta_l - sigma]-` (w = mu between orthogonal neighbours; the
/// padding beyond the map is at rest and adds nothing), iterated to convergence.
#[test]
fn equation_7_with_beta_matches_its_fixed_point_on_a_tiny_map() {
    for (beta, sigma) in [(1.0, -0.5), (1.0, -0.1), (0.5, -0.5), (0.25, -0.1), (0.0, -0.5)] {
        let p = FieldParams {
            a: 10.0,
            beta,
            sigma,
            ..FieldParams::default()
        };
        let mut g = room(3, 1);
        g.set_blocked((0, 0), true);
        let mut f = Field::new(&g, p).unwrap();
        f.set_targets(&[(2, 0)]).unwrap();
        f.solve_steady(1e-14, 100_000).unwrap();
        let pos = |z: f64| z.max(0.0);
        let below = |z: f64| (p.sigma - z).max(0.0);
        let steady = |input: f64, ns: &[f64]| {
            let se = input.max(0.0) + ns.iter().map(|&z| p.mu * pos(z)).sum::<f64>();
            let si = (-input).max(0.0) + ns.iter().map(|&z| p.beta * p.mu * below(z)).sum::<f64>();
            (p.b * se - p.d * si) / (p.a + se + si)
        };
        let mut z = [0.0f64; 3];
        for _ in 0..10_000 {
            z = [steady(-p.e, &[z[1]]), steady(0.0, &[z[0], z[2]]), steady(p.e, &[z[1]])];
        }
        for (i, &want) in z.iter().enumerate() {
            let got = f.activity((i, 0));
            assert!(
                (got - want).abs() < 1e-12,
                "beta {beta} sigma {sigma} cell {i}: {got} vs {want}"
            );
        }
        // the safety term lowers the free cell beside the obstacle exactly when beta > 0
        let plain = 1.0 * pos(z[2]) / (p.a + pos(z[2]));
        assert_eq!(z[1] < plain - 1e-9, beta > 0.0, "beta {beta}: {} vs {plain}", z[1]);
    }
}
