use super::*;
use crate::field::{safety_field, FieldParams};
use crate::geom::{dist, turning_angle};
use crate::grid::{Cell, Grid};
use crate::search::dijkstra;
use crate::testkit::{learn, world};
use crate::visibility::cells_see_each_other;
use proptest::prelude::*;
use std::collections::BTreeMap;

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

/// The clearance the safety landscape gives beside a straight wall (beta = 1): the width
/// of the negative ring is 0 cells at sigma = -1.5 (plain BINN: the safety term never
/// fires), 1 cell at -0.5 and, at -0.1, 2 cells at A = 10 but 3 at A = 5, where the
/// second ring cell (-0.1009) falls just below sigma and makes the third barely
/// negative (-4.6e-4). With a target in the field the ring measured 0 / 1 / 2 (a straight
/// wall, beta = 1, steady) and thins beside the target.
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

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    /// Our chain addition: one robot driving through non-negative cells leaves one part of
    /// the feature graph, however far the distance channel (Th1) keeps neurons apart. (It
    /// once restarted unjoined wherever a neuron within Th1 of the chain's last cell did
    /// not see the robot's cell: the real map's graph fell into 7 parts at sigma = -1.5.)
    #[test]
    fn one_robots_chain_is_one_part_of_the_graph(seed in 0u64..10_000, th1 in 1.0f64..12.0) {
        let (g, f) = world(seed);
        let mut free_grid = g.clone();
        for k in 0..g.len() {
            let c = g.cell_of(k);
            free_grid.set_blocked(c, f.activity(c) < 0.0);
        }
        let free: Vec<Cell> = (0..g.len()).map(|k| g.cell_of(k)).filter(|&c| !free_grid.is_blocked(c)).collect();
        let (a, b) = (free[(seed as usize * 7919) % free.len()], free[(seed as usize * 104_729 + 13) % free.len()]);
        let Some((path, _)) = dijkstra::shortest_path(&free_grid, a, b) else { return Ok(()) };
        let params = FeatureParams { th1, th2: 0.0, repair: false, ..FeatureParams::default() };
        let mut set = FeatureSet::new(g.width(), g.height(), params).unwrap();
        let h = |p: Cell, q: Cell| (q.1 as f64 - p.1 as f64).atan2(q.0 as f64 - p.0 as f64);
        for w in path.windows(3) {
            set.offer_from(&f, 0, w[1], h(w[0], w[1]), h(w[1], w[2]));
        }
        let n_parts = parts(&set).values().collect::<std::collections::BTreeSet<_>>().len();
        prop_assert!(n_parts <= 1, "{} parts from one trajectory of {} cells", n_parts, path.len());
    }
}

#[test]
fn the_papers_landscape_is_the_steady_field_of_the_targets_of_the_moment() {
    let (g, _) = world(2);
    let params = FieldParams {
        a: 10.0,
        beta: 1.0,
        sigma: -0.5,
        ..FieldParams::default()
    };
    let mut land = safety_field(&g, params).unwrap();
    let mut set = FeatureSet::new(g.width(), g.height(), FeatureParams::paper()).unwrap();
    learn(&g, &land, &mut set, 3, 20, |_| {});
    assert!(set.len() > 3);
    // a target in the ring beside an obstacle: negative without it, positive with it
    let target = (0..g.len())
        .map(|k| g.cell_of(k))
        .find(|&c| !g.is_blocked(c) && land.activity(c) < 0.0)
        .expect("a ring cell");
    let up = set.aim(&mut land, &[target]).unwrap();
    assert!(up.is_some(), "the landscape took the target");
    assert!(land.activity(target) > 0.0);
    let mut fresh = crate::field::Field::new(&g, params).unwrap();
    fresh.set_targets(&[target]).unwrap();
    fresh.solve_steady(1e-12, 100_000).unwrap();
    for k in 0..g.len() {
        let c = g.cell_of(k);
        assert!((land.activity(c) - fresh.activity(c)).abs() < 1e-9, "{c:?}");
    }
    // the set is valid in the new landscape: neurons non-negative, edges exactly the
    // pairs that see each other, each cell's representative the nearest it sees
    let live = set.neurons();
    for &(_, c) in &live {
        assert!(land.activity(c) >= 0.0);
    }
    for (x, &(a, ca)) in live.iter().enumerate() {
        for &(b, cb) in &live[x + 1..] {
            assert_eq!(
                set.connected(a, b),
                cells_see_each_other(&land, ca, cb),
                "{ca:?} {cb:?}"
            );
        }
    }
    for k in 0..g.len() {
        let c = g.cell_of(k);
        let nearest = live
            .iter()
            .filter(|&&(_, f)| land.activity(c) >= 0.0 && cells_see_each_other(&land, c, f))
            .map(|&(_, f)| dist(c, f))
            .fold(f64::INFINITY, f64::min);
        let rep = set
            .representative(c)
            .map_or(f64::INFINITY, |i| dist(c, set.cell(i).unwrap()));
        assert!(
            (rep - nearest).abs() < 1e-9 || rep == nearest,
            "{c:?}: {rep} vs {nearest}"
        );
    }
    // the same targets again: nothing to do; the targets gone: the safety landscape
    assert!(set.aim(&mut land, &[target]).unwrap().is_none());
    assert!(set.aim(&mut land, &[]).unwrap().is_some());
    let bare = safety_field(&g, params).unwrap();
    assert!((land.activity(target) - bare.activity(target)).abs() < 1e-9);
    // ours reads the safety landscape whatever the targets
    let mut ours = FeatureSet::new(g.width(), g.height(), FeatureParams::default()).unwrap();
    assert!(ours.aim(&mut land, &[target]).unwrap().is_none());
    assert!(land.activity(target) < 0.0);
}
