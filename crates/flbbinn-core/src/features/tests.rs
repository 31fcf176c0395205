use super::*;
use crate::field::FieldParams;
use crate::grid::Grid;
use crate::search::dijkstra;
use proptest::prelude::*;

fn world(seed: u64) -> (Grid, Field) {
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
fn safety(g: &Grid) -> Field {
    safety_field(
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
fn learn(g: &Grid, f: &Field, set: &mut FeatureSet, seed: u64, missions: usize, mut after: impl FnMut(&FeatureSet)) {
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

#[test]
fn turning_angle_wraps() {
    use std::f64::consts::PI;
    assert!((turning_angle(PI - 0.1, -PI + 0.1) - 0.2).abs() < 1e-12);
    assert!((turning_angle(0.0, PI / 2.0) - PI / 2.0).abs() < 1e-12);
}

#[test]
fn learning_keeps_every_invariant() {
    for seed in 0..4 {
        let (g, f) = world(seed);
        let mut set = FeatureSet::new(g.width(), g.height(), FeatureParams::default()).unwrap();
        let mut last = 0.0;
        learn(&g, &f, &mut set, seed + 11, 25, |s| {
            let r = s.representativeness(&f);
            assert!((0.0..=1.0).contains(&r));
            assert!(r >= last - 1e-12, "R_rep fell from {last} to {r}");
            last = r;
        });
        let ns = set.neurons();
        eprintln!(
            "seed {seed}: {} feature neurons, R_rep {:.3}",
            ns.len(),
            set.representativeness(&f)
        );
        assert!(ns.len() >= 3, "seed {seed}: {} feature neurons", ns.len());
        for &(i, c) in &ns {
            assert!(f.activity(c) >= 0.0);
            for &(j, d) in &ns {
                if i < j {
                    assert!(dist(c, d) > set.params().th1, "{c:?} and {d:?} closer than Th1");
                }
            }
        }
        // L is symmetric, zero on the diagonal, the distance where non-zero, and non-zero
        // exactly where the two neurons see each other through the landscape
        let (ids, m) = set.matrix();
        let n = ids.len();
        for g_ in 0..n {
            assert_eq!(m[g_ * n + g_], 0.0);
            for h in 0..n {
                assert_eq!(m[g_ * n + h], m[h * n + g_]);
                let (a, b) = (set.cell(ids[g_]).unwrap(), set.cell(ids[h]).unwrap());
                if g_ != h {
                    let sees = cells_see_each_other(&f, a, b);
                    assert_eq!(m[g_ * n + h] != 0.0, sees);
                    if sees {
                        assert!((m[g_ * n + h] - dist(a, b)).abs() < 1e-12);
                    }
                }
            }
        }
        // every represented cell has the nearest feature neuron it can see
        for k in 0..g.len() {
            let c = g.cell_of(k);
            let best = ns
                .iter()
                .filter(|&&(_, fc)| f.activity(c) >= 0.0 && cells_see_each_other(&f, c, fc))
                .map(|&(_, fc)| dist(c, fc))
                .fold(f64::INFINITY, f64::min);
            match set.representative(c) {
                Some(r) => assert!((dist(c, set.cell(r).unwrap()) - best).abs() < 1e-12),
                None => assert!(best.is_infinite(), "{c:?} sees a feature neuron but is unrepresented"),
            }
        }
    }
}

#[test]
fn learning_is_deterministic() {
    let (g, f) = world(3);
    let run = || {
        let mut set = FeatureSet::new(g.width(), g.height(), FeatureParams::default()).unwrap();
        learn(&g, &f, &mut set, 5, 15, |_| {});
        (set.neurons(), set.matrix())
    };
    assert_eq!(run(), run());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(8))]
    #[test]
    fn feature_neurons_stay_apart_and_non_negative(seed in 0u64..10_000) {
        let (g, f) = world(seed);
        let mut set = FeatureSet::new(g.width(), g.height(), FeatureParams::default()).unwrap();
        learn(&g, &f, &mut set, seed, 8, |_| {});
        let ns = set.neurons();
        for (a, &(_, c)) in ns.iter().enumerate() {
            prop_assert!(f.activity(c) >= 0.0);
            for &(_, d) in &ns[a + 1..] {
                prop_assert!(dist(c, d) > set.params().th1);
            }
        }
    }
}

#[test]
fn plans_are_chains_of_clear_segments() {
    let (g, f) = world(1);
    let mut set = FeatureSet::new(g.width(), g.height(), FeatureParams::default()).unwrap();
    learn(&g, &f, &mut set, 17, 30, |_| {});
    let free: Vec<Cell> = (0..g.len())
        .map(|k| g.cell_of(k))
        .filter(|&c| f.activity(c) >= 0.0)
        .collect();
    let (mut ok, mut straight) = (0, 0);
    for k in 0..200 {
        let (a, b) = (free[(k * 7919) % free.len()], free[(k * 104_729 + 13) % free.len()]);
        match set.plan(&f, a, b) {
            Ok(p) => {
                ok += 1;
                straight += (p.waypoints.len() == 2) as usize;
                assert_eq!(p.waypoints[0], a);
                assert_eq!(*p.waypoints.last().unwrap(), b);
                let mut len = 0.0;
                for w in p.waypoints.windows(2) {
                    assert!(
                        cells_see_each_other(&f, w[0], w[1]),
                        "segment {:?} -> {:?} is blocked",
                        w[0],
                        w[1]
                    );
                    len += dist(w[0], w[1]);
                }
                assert!((len - p.length).abs() < 1e-9);
                // never shorter than the straight line
                assert!(p.length >= dist(a, b) - 1e-9);
            }
            Err(e) => assert_eq!(e, PlanFailure::NoPath),
        }
    }
    eprintln!("{ok}/200 planned ({straight} straight)");
    assert!(ok > 150, "only {ok} of 200 queries planned");
    // a blocked start or goal is a typed failure
    let blocked = (0..g.len())
        .map(|k| g.cell_of(k))
        .find(|&c| f.activity(c) < 0.0)
        .unwrap();
    assert_eq!(set.plan(&f, blocked, free[0]), Err(PlanFailure::StartBlocked));
    assert_eq!(set.plan(&f, free[0], blocked), Err(PlanFailure::GoalBlocked));
}

/// The clearance the safety landscape gives beside a straight wall (beta = 1): the width
/// of the negative ring is 0 cells at sigma = -1.5 (plain BINN: the safety term never
/// fires), 1 cell at -0.5 and, at -0.1, 2 cells at A = 10 but 3 at A = 5, where the
/// second ring cell (-0.1009) falls just below sigma and makes the third barely
/// negative (-4.6e-4). SPEC measured 0 / 1 / 2 with a target in the field.
#[test]
fn safety_ring_width_follows_sigma() {
    for (a, sigma, width) in [
        (5.0, -1.5, 0usize),
        (5.0, -0.5, 1),
        (5.0, -0.1, 3),
        (10.0, -1.5, 0),
        (10.0, -0.5, 1),
        (10.0, -0.1, 2),
    ] {
        let mut g = Grid::new(20, 9, 1.0, (0.0, 0.0)).unwrap();
        for i in 0..20 {
            g.set_blocked((i, 0), true);
        }
        let f = safety_field(
            &g,
            FieldParams {
                a,
                beta: 1.0,
                sigma,
                ..FieldParams::default()
            },
        )
        .unwrap();
        let ring = (1..9).take_while(|&j| f.activity((10, j)) < 0.0).count();
        assert_eq!(
            ring,
            width,
            "A = {a}, sigma = {sigma}: column {:?}",
            (1..9).map(|j| f.activity((10, j))).collect::<Vec<_>>()
        );
        assert_eq!(f.activity((10, 8)), 0.0);
    }
}

#[test]
fn a_set_rebuilt_from_its_neurons_is_the_same() {
    let (g, f) = world(2);
    let mut set = FeatureSet::new(g.width(), g.height(), FeatureParams::default()).unwrap();
    learn(&g, &f, &mut set, 9, 20, |_| {});
    let cells: Vec<Cell> = set.neurons().into_iter().map(|(_, c)| c).collect();
    let back = FeatureSet::from_neurons(g.width(), g.height(), FeatureParams::default(), &f, &cells).unwrap();
    assert_eq!(back.matrix().1, set.matrix().1);
    assert_eq!(back.representativeness(&f), set.representativeness(&f));
    for k in 0..g.len() {
        let c = g.cell_of(k);
        let d = |s: &FeatureSet| s.representative(c).map(|r| dist(c, s.cell(r).unwrap()));
        assert_eq!(d(&back), d(&set));
    }
    let blocked = (0..g.len())
        .map(|k| g.cell_of(k))
        .find(|&c| f.activity(c) < 0.0)
        .unwrap();
    assert!(FeatureSet::from_neurons(g.width(), g.height(), FeatureParams::default(), &f, &[blocked]).is_err());
}

#[test]
fn an_end_that_sees_no_neuron_joins_the_graph_by_a_short_clear_way() {
    // a wall with a gap; one neuron on each side far from the ends' view
    let mut g = Grid::new(40, 20, 1.0, (0.0, 0.0)).unwrap();
    for j in 0..20 {
        if !(8..=10).contains(&j) {
            g.set_blocked((20, j), true);
        }
    }
    // a pillar that hides the start from the neurons
    for j in 12..19 {
        for i in 3..6 {
            g.set_blocked((i, j), true);
        }
    }
    let f = safety(&g);
    let cells = [(15, 9), (25, 9)];
    let (start, goal) = ((1, 15), (35, 3));
    let paper = FeatureParams {
        join_radius: 0,
        ..FeatureParams::default()
    };
    let set = FeatureSet::from_neurons(40, 20, paper, &f, &cells).unwrap();
    assert!(
        !cells_see_each_other(&f, start, (15, 9)),
        "the test needs a hidden start"
    );
    assert_eq!(set.plan(&f, start, goal), Err(PlanFailure::NoPath));
    let set = FeatureSet::from_neurons(40, 20, FeatureParams::default(), &f, &cells).unwrap();
    let p = set.plan(&f, start, goal).expect("joined");
    assert_eq!((p.waypoints[0], *p.waypoints.last().unwrap()), (start, goal));
    for w in p.waypoints.windows(2) {
        assert!(cells_see_each_other(&f, w[0], w[1]), "{w:?}");
    }
    // it goes through the gap, and not much longer than the exact 8-connected way
    let (_, opt) = dijkstra::shortest_path(&g, start, goal).unwrap();
    assert!(p.length <= opt + 1e-9, "{} > {}", p.length, opt);
}

#[test]
fn ends_joined_to_the_nearest_neurons_only_still_plan_clear_chains() {
    let (g, f) = world(3);
    let mut all = FeatureSet::new(g.width(), g.height(), FeatureParams::default()).unwrap();
    learn(&g, &f, &mut all, 5, 30, |_| {});
    let cells: Vec<Cell> = all.neurons().into_iter().map(|(_, c)| c).collect();
    let near = FeatureParams {
        connect_nearest: 2,
        join_radius: 0,
        ..FeatureParams::default()
    };
    let few = FeatureSet::from_neurons(g.width(), g.height(), near, &f, &cells).unwrap();
    let every = FeatureSet::from_neurons(
        g.width(),
        g.height(),
        FeatureParams {
            join_radius: 0,
            ..FeatureParams::default()
        },
        &f,
        &cells,
    )
    .unwrap();
    let free: Vec<Cell> = (0..g.len())
        .map(|k| g.cell_of(k))
        .filter(|&c| f.activity(c) >= 0.0)
        .collect();
    let (mut same, mut shorter, mut n) = (0, 0, 0);
    for k in 0..150 {
        let (a, b) = (free[(k * 7919) % free.len()], free[(k * 104_729 + 13) % free.len()]);
        let (Ok(p), Ok(q)) = (few.plan(&f, a, b), every.plan(&f, a, b)) else {
            continue;
        };
        n += 1;
        for w in p.waypoints.windows(2) {
            assert!(cells_see_each_other(&f, w[0], w[1]));
        }
        // fewer connections lengthen the graph path or leave it; string pulling of a
        // different path could, rarely, come out shorter
        same += ((p.length - q.length).abs() < 1e-9) as usize;
        shorter += (p.length < q.length - 1e-9) as usize;
    }
    assert!(
        n > 100 && same > n / 2,
        "{same} of {n} plans as short as with every connection"
    );
    assert!(shorter <= n / 20, "{shorter} of {n} shorter");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(12))]
    /// The route read from the all-pairs tables is as short as Dijkstra's over the graph
    /// with both ends joined, before and after a change of the world drops neurons and
    /// connections (the tables must follow).
    #[test]
    fn table_routes_are_as_short_as_graph_search(seed in 0u64..10_000) {
        let (mut g, mut f) = world(seed);
        let mut set = FeatureSet::new(g.width(), g.height(), FeatureParams::default()).unwrap();
        learn(&g, &f, &mut set, seed ^ 0x5eed, 25, |_| {});
        // one graph per free region, as `learn_random` leaves it: more ends have a way
        set.connect_components(&f);
        let route_len = |set: &FeatureSet, r: &[usize], a: Cell, b: Cell| {
            let mut pts = vec![a];
            pts.extend(r.iter().map(|&i| set.cell(i).unwrap()));
            pts.push(b);
            pts.windows(2).map(|w| dist(w[0], w[1])).sum::<f64>()
        };
        for round in 0..2 {
            let free: Vec<Cell> = (0..g.len()).map(|k| g.cell_of(k)).filter(|&c| f.activity(c) >= 0.0).collect();
            let tables = set.tables().expect("a small set keeps tables");
            // a static set's plans build the sight rows once SIGHT_AFTER_PLANS plans met
            // the same neurons; after the change of the world, only when asked
            for k in 0..=SIGHT_AFTER_PLANS {
                let built = set.sight_rows(&f, false).is_some();
                prop_assert_eq!(built, round == 0 && k == SIGHT_AFTER_PLANS, "plan {}", k);
            }
            let sight = set.sight_rows(&f, true).expect("a small set keeps sight rows");
            // each cell's row holds exactly the neurons it sees
            for k in 0..g.len() {
                let c = g.cell_of(k);
                let brute: Vec<u16> = (0..tables.cells.len())
                    .filter(|&v| cells_see_each_other(&f, c, tables.cells[v]))
                    .map(|v| v as u16)
                    .collect();
                prop_assert_eq!(sight.of(k), &brute[..], "cell {:?}", c);
            }
            // an end that sees no neuron walks the shortest way to the nearest one that does
            let mask: Vec<bool> = (0..g.len()).map(|k| f.activity(g.cell_of(k)) < 0.0).collect();
            let free_grid = crate::grid::Grid::from_blocked(g.width(), g.height(), 1.0, (0.0, 0.0), mask).unwrap();
            for k in 0..g.len() {
                let c = g.cell_of(k);
                if f.activity(c) < 0.0 || set.representative(c).is_some() {
                    continue;
                }
                let walk = sight.walk(g.width(), c);
                let nearest = crate::search::dijkstra::nearest(&free_grid, c, |x| set.representative(x).is_some());
                match nearest {
                    None => prop_assert_eq!(walk, vec![c]),
                    Some((_, d)) => {
                        let end = *walk.last().unwrap();
                        prop_assert!(set.representative(end).is_some(), "{c:?}: the walk ends at {end:?}, unseen");
                        let mut len = 0.0;
                        for w in walk.windows(2) {
                            let (dx, dy) = (w[1].0 as i64 - w[0].0 as i64, w[1].1 as i64 - w[0].1 as i64);
                            prop_assert!(free_grid.step_allowed(w[0], dx, dy), "{c:?}: step {:?} -> {:?}", w[0], w[1]);
                            len += dist(w[0], w[1]);
                        }
                        prop_assert!((len - d).abs() < 1e-9, "{c:?}: walk {len}, nearest {d}");
                    }
                }
            }
            let mut compared = 0;
            // pairs until 40 routes were compared: after the wall some worlds keep few neurons
            for k in 0..4000 {
                if compared == 40 {
                    break;
                }
                let n = free.len();
                // a new pair for every k: the offset k / n moves b once a goes round
                let (a, b) = (free[(k * 7919 + round) % n], free[(k * 104_729 + k / n + 13) % n]);
                if cells_see_each_other(&f, a, b) {
                    continue;
                }
                let by_sight = FeatureSet::route_by_sight(tables, sight, g.width(), a, b);
                // the tables' routes are dense indices; the search's feature ids
                let ids = |r: Vec<usize>| r.into_iter().map(|v| tables.ids[v]).collect::<Vec<usize>>();
                let by_sight = by_sight.map(ids);
                match (FeatureSet::route_by_table(tables, &f, a, b).map(ids), set.route_by_search(&f, a, b)) {
                    (Ok(r1), Ok(r2)) => {
                        let (l1, l2) = (route_len(&set, &r1, a, b), route_len(&set, &r2, a, b));
                        prop_assert!((l1 - l2).abs() < 1e-9, "{a:?} -> {b:?}: tables {l1}, search {l2}");
                        let l3 = route_len(&set, &by_sight.expect("a way"), a, b);
                        prop_assert!((l3 - l2).abs() < 1e-9, "{a:?} -> {b:?}: sight rows {l3}, search {l2}");
                        compared += 1;
                        // consecutive route neurons are connected in the feature matrix
                        for w in r1.windows(2) {
                            prop_assert!(set.edges(w[0]).any(|(h, _)| h == w[1]));
                        }
                        prop_assert!(cells_see_each_other(&f, a, set.cell(r1[0]).unwrap()));
                        prop_assert!(cells_see_each_other(&f, b, set.cell(*r1.last().unwrap()).unwrap()));
                    }
                    (Err(e1), Err(e2)) => {
                        prop_assert_eq!(e1, e2);
                        prop_assert_eq!(by_sight, Err(e1));
                    }
                    (x, y) => prop_assert!(false, "tables {:?}, search {:?}", x, y),
                }
            }
            prop_assert!(compared >= 10, "only {compared} routes compared");
            // a wall across the middle: neurons and connections change
            for j in 5..25 {
                g.set_blocked((20, j), true);
            }
            f = safety(&g);
            set.world_changed(&f, (0, 0), (39, 29));
        }
    }
}

/// Parts of the feature graph: a label per live neuron id.
fn parts(set: &FeatureSet) -> BTreeMap<usize, usize> {
    let mut label = BTreeMap::new();
    for (id, _) in set.neurons() {
        if label.contains_key(&id) {
            continue;
        }
        let mut stack = vec![id];
        label.insert(id, id);
        while let Some(v) = stack.pop() {
            for (u, _) in set.edges(v) {
                if let std::collections::btree_map::Entry::Vacant(e) = label.entry(u) {
                    e.insert(id);
                    stack.push(u);
                }
            }
        }
    }
    label
}

#[test]
fn parts_of_the_feature_graph_in_one_free_region_are_joined() {
    let mut joined_some = false;
    for seed in 0..12 {
        let (g, f) = world(seed);
        let mut set = FeatureSet::new(g.width(), g.height(), FeatureParams::default()).unwrap();
        learn(&g, &f, &mut set, seed ^ 0xbeef, 3, |_| {});
        let before = parts(&set).values().collect::<std::collections::BTreeSet<_>>().len();
        let n0 = set.len();
        let added = set.connect_components(&f);
        assert_eq!(set.len(), n0 + added);
        let label = parts(&set);
        let after = label.values().collect::<std::collections::BTreeSet<_>>().len();
        assert!(after <= before, "seed {seed}: {before} parts became {after}");
        joined_some |= after < before;
        // no two 8-adjacent cells that see each other are represented by different parts
        for j in 0..g.height() {
            for i in 0..g.width() {
                let Some(r) = set.representative((i, j)) else { continue };
                for (dx, dy) in [(1usize, 0usize), (0, 1), (1, 1)] {
                    let b = (i + dx, j + dy);
                    if b.0 >= g.width() || b.1 >= g.height() || !cells_see_each_other(&f, (i, j), b) {
                        continue;
                    }
                    if let Some(q) = set.representative(b) {
                        assert_eq!(
                            label[&r], label[&q],
                            "seed {seed}: ({i}, {j}) and {b:?} in different parts"
                        );
                    }
                }
            }
        }
        // every two neurons one search can walk between (non-negative cells) share a part
        let free = Grid::from_blocked(
            g.width(),
            g.height(),
            1.0,
            (0.0, 0.0),
            (0..g.len()).map(|k| f.activity(g.cell_of(k)) < 0.0).collect(),
        )
        .unwrap();
        let live = set.neurons();
        for &(a, ca) in &live {
            let d = dijkstra::distances(&free, &[ca]);
            for &(b, cb) in &live {
                if d[free.index(cb)].is_finite() {
                    assert_eq!(
                        label[&a], label[&b],
                        "seed {seed}: neurons {a} and {b} share a region, not a part"
                    );
                }
            }
        }
        // the matrix is still symmetric, with clear segments of the right length
        for (id, c) in set.neurons() {
            assert!(f.activity(c) >= 0.0);
            for (h, d) in set.edges(id) {
                assert!(set.edges(h).any(|(k, e)| k == id && e == d));
                assert!(cells_see_each_other(&f, c, set.cell(h).unwrap()));
            }
        }
    }
    assert!(joined_some, "no seed had parts to join: the test checks nothing");
}

#[test]
fn an_end_deeper_in_an_unseen_pocket_than_join_radius_still_joins() {
    // an L of corridors: along y = 2 to x = 80, then up x = 80 to y = 60
    let mut g = Grid::new(90, 70, 1.0, (0.0, 0.0)).unwrap();
    for j in 0..70 {
        for i in 0..90 {
            let corridor = ((1..=3).contains(&j) && i <= 81) || ((79..=81).contains(&i) && (1..=61).contains(&j));
            g.set_blocked((i, j), !corridor);
        }
    }
    let f = safety(&g);
    let cells = [(2, 2)];
    let (start, goal) = ((80, 58), (5, 2));
    let params = FeatureParams {
        join_radius: 10,
        ..FeatureParams::default()
    };
    let set = FeatureSet::from_neurons(90, 70, params, &f, &cells).unwrap();
    assert!(!cells_see_each_other(&f, start, (2, 2)));
    // a static set walks the steps its sight rows keep toward the nearest seen cell;
    // after a change of the landscape (no sight rows) growing windows are searched
    let mut changed = set.clone();
    changed.landscape_changed();
    assert!(set.prepare_planning(&f) && changed.prepare_planning(&f));
    // a changed landscape's rows, once asked for, go again at its next change
    changed.landscape_changed();
    for (set, how) in [(&set, "the walk"), (&changed, "growing windows")] {
        let p = set.plan(&f, start, goal).unwrap_or_else(|e| panic!("{how}: {e:?}"));
        assert_eq!((p.waypoints[0], *p.waypoints.last().unwrap()), (start, goal));
        for w in p.waypoints.windows(2) {
            assert!(cells_see_each_other(&f, w[0], w[1]), "{how}: {w:?}");
        }
        // the pocket's part of x = 80 the one neuron does not see: y from 4 up to 58
        let (lo, hi) = if how == "the walk" {
            (54, 60)
        } else {
            (21 * 21 + 1, usize::MAX)
        };
        assert!(
            (lo..=hi).contains(&p.searched_cells),
            "{how}: {} cells",
            p.searched_cells
        );
    }
    assert!(set.sight.get().is_some() && changed.sight.get().is_none());
}

/// Shortest ways over the feature graph between all live neurons (the all-pairs
/// tables' search, itself tested against Floyd-Warshall).
fn graph_distances(set: &FeatureSet) -> BTreeMap<(usize, usize), f64> {
    let ids: Vec<usize> = set.neurons().into_iter().map(|(id, _)| id).collect();
    let at = |id: usize| ids.iter().position(|&x| x == id).unwrap();
    let adj: Vec<Vec<(usize, f64)>> = ids
        .iter()
        .map(|&g| set.edges(g).map(|(h, w)| (at(h), w)).collect())
        .collect();
    let all = crate::search::graph::AllPairs::new(&adj);
    let mut out = BTreeMap::new();
    for (b, &h) in ids.iter().enumerate() {
        for (a, &g) in ids.iter().enumerate() {
            out.insert((g, h), all.to(b)[a]);
        }
    }
    out
}

#[test]
fn bridged_graphs_have_no_detour_between_touching_regions() {
    let ratio = 1.5;
    let mut bridged = 0;
    for seed in 0..6 {
        let (g, f) = world(seed);
        let mut set = FeatureSet::new(g.width(), g.height(), FeatureParams::default()).unwrap();
        learn(&g, &f, &mut set, seed + 3, 10, |_| {});
        set.connect_components(&f);
        let before = set.neurons().len();
        let r_before = set.representativeness(&f);
        bridged += set.bridge_detours(&f, ratio);
        // new neurons are on non-negative cells and joined to every neuron they see
        for (id, c) in set.neurons() {
            assert!(f.activity(c) >= 0.0);
            for (h, e) in set.neurons() {
                if h != id {
                    assert_eq!(set.edges(id).any(|(x, _)| x == h), cells_see_each_other(&f, c, e));
                }
            }
        }
        assert!(set.representativeness(&f) >= r_before);
        assert!(set.neurons().len() >= before);
        // every two touching regions: the graph's way is within ratio of the way
        // through the touching cells
        let d = graph_distances(&set);
        let cell = |id: usize| set.cell(id).unwrap();
        let rep = |c: Cell| set.representative(c);
        for j in 0..g.height() {
            for i in 0..g.width() {
                let a = (i, j);
                for b in [(i + 1, j), (i, j + 1), (i + 1, j + 1)] {
                    if b.0 >= g.width() || b.1 >= g.height() || !cells_see_each_other(&f, a, b) {
                        continue;
                    }
                    let (Some(ra), Some(rb)) = (rep(a), rep(b)) else {
                        continue;
                    };
                    if ra == rb {
                        continue;
                    }
                    let way = dist(cell(ra), a) + dist(a, b) + dist(b, cell(rb));
                    let dg = d[&(ra, rb)];
                    assert!(
                        dg <= ratio * way + 1e-9,
                        "seed {seed}: {ra} -> {rb}: graph {dg}, through {a:?} {b:?} {way}"
                    );
                }
            }
        }
    }
    assert!(bridged > 0, "no world needed a bridge: the test shows nothing");
}

/// A 24 x 24 map of scattered blocked cells (a fifth to a third of them): many corners.
fn scattered(seed: u64) -> (Grid, Field) {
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

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]
    /// With the corners of the free space in the planning graph, no plan is longer than
    /// the 8-connected optimum through the same cells (activity >= 0), every segment is
    /// clear and the plan runs from the start to the goal; with a learned set, with no
    /// neurons at all, on rectangles and on scattered cells.
    #[test]
    fn plans_through_corners_are_no_longer_than_8_connected(seed in 0u64..100_000, missions in 0usize..6, kind in 0u8..2) {
        let (g, f) = if kind == 0 { world(seed) } else { scattered(seed) };
        let params = FeatureParams { corners: true, ..FeatureParams::default() };
        let mut set = FeatureSet::new(g.width(), g.height(), params).unwrap();
        learn(&g, &f, &mut set, seed ^ 0xc0de, missions, |_| {});
        // built when asked, or by the first plan that routes
        let prepared = seed % 2 == 0;
        if prepared {
            prop_assert!(set.prepare_planning(&f));
            prop_assert!(set.plans_use_corners());
        }
        let mut routed = false;
        let mask: Vec<bool> = (0..g.len()).map(|k| f.activity(g.cell_of(k)) < 0.0).collect();
        let free_grid = Grid::from_blocked(g.width(), g.height(), 1.0, (0.0, 0.0), mask).unwrap();
        let free: Vec<Cell> = (0..g.len()).map(|k| g.cell_of(k)).filter(|&c| f.activity(c) >= 0.0).collect();
        prop_assume!(free.len() > 2);
        let mut compared = 0;
        for k in 0..60 {
            let a = free[(k * 7919 + seed as usize) % free.len()];
            let d = dijkstra::distances(&free_grid, &[a]);
            // mostly a goal in the start's region (scattered cells leave many regions)
            let reach: Vec<Cell> = free.iter().copied().filter(|&c| d[free_grid.index(c)].is_finite()).collect();
            let b = if k % 4 == 0 { free[(k * 104_729 + 13) % free.len()] } else { reach[(k * 104_729 + 13) % reach.len()] };
            let opt = d[free_grid.index(b)];
            match set.plan(&f, a, b) {
                Ok(p) => {
                    prop_assert!(opt.is_finite(), "{a:?} -> {b:?}: planned across regions");
                    prop_assert!(p.length <= opt + 1e-9, "{a:?} -> {b:?}: {} > 8-connected {}", p.length, opt);
                    prop_assert_eq!(p.waypoints[0], a);
                    prop_assert_eq!(*p.waypoints.last().unwrap(), b);
                    for w in p.waypoints.windows(2) {
                        prop_assert!(cells_see_each_other(&f, w[0], w[1]), "{:?} -> {:?} not clear", w[0], w[1]);
                    }
                    compared += 1;
                    routed |= p.waypoints.len() > 2;
                }
                Err(e) => prop_assert!(!opt.is_finite(), "{a:?} -> {b:?}: {e:?} with an 8-connected way {opt}"),
            }
        }
        prop_assert!(compared > 0);
        prop_assert!(prepared || !routed || set.plans_use_corners(), "plans routed without the corners");
    }
}

/// After a change of the world the corner graph is dropped (plans keep to the neurons
/// and stay clear in the new landscape) until asked for again, and then it follows the
/// new landscape: no plan longer than its 8-connected optimum.
#[test]
fn the_corner_graph_follows_a_change_of_the_world() {
    let (mut g, f) = world(11);
    let mut set = FeatureSet::new(
        g.width(),
        g.height(),
        FeatureParams {
            corners: true,
            ..FeatureParams::default()
        },
    )
    .unwrap();
    learn(&g, &f, &mut set, 5, 8, |_| {});
    assert!(set.prepare_planning(&f) && set.plans_use_corners());
    // told only that the landscape changed: the corners may have moved
    set.landscape_changed();
    assert!(!set.plans_use_corners());
    assert!(set.prepare_planning(&f) && set.plans_use_corners());
    // a wall across the middle, with a gap
    for j in 3..27 {
        g.set_blocked((20, j), true);
    }
    let f = safety(&g);
    set.world_changed(&f, (0, 0), (39, 29));
    assert!(!set.plans_use_corners());
    let free: Vec<Cell> = (0..g.len())
        .map(|k| g.cell_of(k))
        .filter(|&c| f.activity(c) >= 0.0)
        .collect();
    let mask: Vec<bool> = (0..g.len()).map(|k| f.activity(g.cell_of(k)) < 0.0).collect();
    let free_grid = Grid::from_blocked(g.width(), g.height(), 1.0, (0.0, 0.0), mask).unwrap();
    let pairs: Vec<(Cell, Cell)> = (0..80)
        .map(|k| (free[(k * 7919) % free.len()], free[(k * 104_729 + 17) % free.len()]))
        .collect();
    for round in 0..2 {
        if round == 1 {
            assert!(set.prepare_planning(&f) && set.plans_use_corners());
        }
        let mut longer = 0;
        for &(a, b) in &pairs {
            let opt = dijkstra::distances(&free_grid, &[a])[free_grid.index(b)];
            let Ok(p) = set.plan(&f, a, b) else { continue };
            for w in p.waypoints.windows(2) {
                assert!(
                    cells_see_each_other(&f, w[0], w[1]),
                    "round {round}: {:?} -> {:?} not clear",
                    w[0],
                    w[1]
                );
            }
            longer += (p.length > opt + 1e-9) as usize;
        }
        // after a change plans build no corner graph themselves
        assert_eq!(set.plans_use_corners(), round == 1);
        if round == 1 {
            assert_eq!(longer, 0);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(16))]
    /// The corner graph searched per query (for graphs too large for tables) gives ways
    /// as short as the tables' over the same vertices, and plans through it keep the
    /// bound by the 8-connected optimum.
    #[test]
    fn searched_corner_routes_are_as_short_as_the_tables(seed in 0u64..100_000, kind in 0u8..2) {
        let (g, f) = if kind == 0 { world(seed) } else { scattered(seed) };
        let mut set = FeatureSet::new(g.width(), g.height(), FeatureParams { corners: true, ..FeatureParams::default() }).unwrap();
        learn(&g, &f, &mut set, seed ^ 0xabc, 3, |_| {});
        let tabled = set.build_completed(&f).expect("a small corner graph");
        let (t, v) = tabled.tabled().expect("tables");
        let (free, _) = set.window(&f, (0, 0), (g.width() - 1, g.height() - 1)).unwrap();
        let vertices: Vec<(Cell, usize)> = t.cells.iter().copied().zip(t.ids.iter().copied()).collect();
        let mut at = vec![u32::MAX; g.len()];
        for (k, &(c, _)) in vertices.iter().enumerate() {
            at[c.1 * g.width() + c.0] = k as u32;
        }
        let cells: Vec<Cell> = vertices.iter().map(|&(c, _)| c).collect();
        let lists = views(&free, &cells, |v, k| other_vertex(&at, v, k));
        let searched = FeatureSet::corner_search(&free, vertices, at, lists).expect("few edges");
        let cells: Vec<Cell> = (0..g.len()).map(|k| g.cell_of(k)).filter(|&c| f.activity(c) >= 0.0).collect();
        prop_assume!(cells.len() > 2);
        let len = |cells: &[Cell], r: &[usize], a: Cell, b: Cell| {
            let mut pts = vec![a];
            pts.extend(r.iter().map(|&v| cells[v]));
            pts.push(b);
            pts.windows(2).map(|w| dist(w[0], w[1])).sum::<f64>()
        };
        for k in 0..40 {
            let (a, b) = (cells[(k * 7919 + seed as usize) % cells.len()], cells[(k * 104_729 + 5) % cells.len()]);
            if cells_see_each_other(&f, a, b) {
                continue;
            }
            let (va, vb) = (searched.visible(g.width(), g.height(), a), searched.visible(g.width(), g.height(), b));
            // the views are the sight rows
            let row = |p: Cell| v.of(p.1 * g.width() + p.0).iter().map(|&x| x as usize).collect::<Vec<usize>>();
            let mut seen: Vec<usize> = va.iter().map(|&(x, _)| x).collect();
            seen.sort_unstable();
            prop_assert_eq!(&seen, &row(a));
            let by_table = FeatureSet::route_by_sight(t, v, g.width(), a, b);
            let by_search = FeatureSet::route_by_corner_search(&searched, &va, &vb, b);
            match (by_table, by_search) {
                (Ok(r1), Ok(r2)) => {
                    let (l1, l2) = (len(&t.cells, &r1, a, b), len(&searched.cells, &r2, a, b));
                    prop_assert!((l1 - l2).abs() < 1e-9, "{a:?} -> {b:?}: tables {l1}, search {l2}");
                    for w in r2.windows(2) {
                        prop_assert!(searched.neighbours(w[0]).contains(&(w[1] as u32)));
                    }
                }
                (Err(e1), Err(e2)) => prop_assert_eq!(e1, e2),
                (x, y) => prop_assert!(false, "tables {:?}, search {:?}", x, y),
            }
        }
        // whole plans over the searched graph (as a map too large for the tables gets)
        let mut big = set.clone();
        big.completed = std::sync::OnceLock::new();
        prop_assert!(big.completed.set(Some(Completed::Searched(searched))).is_ok());
        prop_assert!(big.plans_use_corners());
        let mask: Vec<bool> = (0..g.len()).map(|k| f.activity(g.cell_of(k)) < 0.0).collect();
        let free_grid = Grid::from_blocked(g.width(), g.height(), 1.0, (0.0, 0.0), mask).unwrap();
        for k in 0..40 {
            let a = cells[(k * 31 + seed as usize) % cells.len()];
            let d = dijkstra::distances(&free_grid, &[a]);
            let reach: Vec<Cell> = cells.iter().copied().filter(|&c| d[free_grid.index(c)].is_finite()).collect();
            let b = reach[(k * 104_729 + 13) % reach.len()];
            let opt = d[free_grid.index(b)];
            let p = big.plan(&f, a, b);
            prop_assert!(p.is_ok(), "{a:?} -> {b:?}: {p:?}");
            let p = p.unwrap();
            prop_assert!(p.length <= opt + 1e-9, "{a:?} -> {b:?}: {} > 8-connected {}", p.length, opt);
            prop_assert_eq!(p.waypoints[0], a);
            prop_assert_eq!(*p.waypoints.last().unwrap(), b);
            for w in p.waypoints.windows(2) {
                prop_assert!(cells_see_each_other(&f, w[0], w[1]), "{:?} -> {:?} not clear", w[0], w[1]);
            }
        }
    }
}
