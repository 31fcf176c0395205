use super::*;
use crate::features::{FeatureParams, FeatureSet};
use crate::geom::dist;
use crate::grid::{Cell, Grid};
use crate::search::dijkstra;
use crate::testkit::{learn, safety, scattered, world};
use crate::visibility::cells_see_each_other;
use additions::corners::{other_vertex, CornerGraph, CornerSearch};
use index::views;
use proptest::prelude::*;

#[test]
fn plans_are_chains_of_clear_segments() {
    let (g, f) = world(1);
    let mut set = FeatureSet::new(g.width(), g.height(), FeatureParams::default()).unwrap();
    learn(&g, &f, &mut set, 17, 30, |_| {});
    let mut ix = PlanIndex::new();
    let free: Vec<Cell> = (0..g.len())
        .map(|k| g.cell_of(k))
        .filter(|&c| f.activity(c) >= 0.0)
        .collect();
    let (mut ok, mut straight) = (0, 0);
    for k in 0..200 {
        let (a, b) = (free[(k * 7919) % free.len()], free[(k * 104_729 + 13) % free.len()]);
        match plan(&set, &mut ix, &f, a, b) {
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
    let blocked = (0..g.len()).map(|k| g.cell_of(k)).find(|&c| g.is_blocked(c)).unwrap();
    assert_eq!(
        plan(&set, &mut ix, &f, blocked, free[0]),
        Err(PlanFailure::StartBlocked)
    );
    assert_eq!(plan(&set, &mut ix, &f, free[0], blocked), Err(PlanFailure::GoalBlocked));
    // an end in the ring (free on the map) steps out of it by grid moves first (ours,
    // with join_radius); by the paper's rules it is a typed failure
    let ring = (0..g.len())
        .map(|k| g.cell_of(k))
        .find(|&c| !g.is_blocked(c) && f.activity(c) < 0.0)
        .unwrap();
    let p = plan(&set, &mut ix, &f, ring, free[0]).expect("out of the ring");
    assert_eq!(p.waypoints[0], ring);
    let (a, b) = (p.waypoints[0], p.waypoints[1]);
    assert!(
        a.0.abs_diff(b.0) <= 1
            && a.1.abs_diff(b.1) <= 1
            && g.step_allowed(a, b.0 as i64 - a.0 as i64, b.1 as i64 - a.1 as i64)
    );
    let paper = FeatureSet::from_neurons(
        g.width(),
        g.height(),
        FeatureParams::paper(),
        &f,
        &set.neurons().into_iter().map(|(_, c)| c).collect::<Vec<_>>(),
    )
    .unwrap();
    assert_eq!(
        plan(&paper, &mut PlanIndex::new(), &f, ring, free[0]),
        Err(PlanFailure::StartBlocked)
    );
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
    // the learned neurons alone (no corners): the local join is what finds the way
    let paper = FeatureParams {
        join_radius: 0,
        corners: false,
        ..FeatureParams::default()
    };
    let set = FeatureSet::from_neurons(40, 20, paper, &f, &cells).unwrap();
    assert!(
        !cells_see_each_other(&f, start, (15, 9)),
        "the test needs a hidden start"
    );
    assert_eq!(
        plan(&set, &mut PlanIndex::new(), &f, start, goal),
        Err(PlanFailure::NoPath)
    );
    let joined = FeatureParams {
        corners: false,
        ..FeatureParams::default()
    };
    let set = FeatureSet::from_neurons(40, 20, joined, &f, &cells).unwrap();
    let p = plan(&set, &mut PlanIndex::new(), &f, start, goal).expect("joined");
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
    let (mut ix_few, mut ix_every) = (PlanIndex::new(), PlanIndex::new());
    for k in 0..150 {
        let (a, b) = (free[(k * 7919) % free.len()], free[(k * 104_729 + 13) % free.len()]);
        let (Ok(p), Ok(q)) = (plan(&few, &mut ix_few, &f, a, b), plan(&every, &mut ix_every, &f, a, b)) else {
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
        let mut ix = PlanIndex::new();
        for round in 0..2 {
            let free: Vec<Cell> = (0..g.len()).map(|k| g.cell_of(k)).filter(|&c| f.activity(c) >= 0.0).collect();
            ix.follow(&set);
            let tables = ix.tables(&set).expect("a small set keeps tables");
            // a static set's plans build the sight rows on first use; after the change of
            // the world, only when asked
            prop_assert_eq!(ix.sight(&set, &f, false).is_some(), round == 0);
            let sight = ix.sight(&set, &f, true).expect("a small set keeps sight rows");
            // each cell's row holds exactly the neurons it sees
            for k in 0..g.len() {
                let c = g.cell_of(k);
                let brute: Vec<u16> = (0..tables.cells.len())
                    .filter(|&v| cells_see_each_other(&f, c, tables.cells[v]))
                    .map(|v| v as u16)
                    .collect();
                prop_assert_eq!(sight.of(c), &brute[..], "cell {:?}", c);
            }
            // an end that sees no neuron walks the shortest way to the nearest one that does
            let mask: Vec<bool> = (0..g.len()).map(|k| f.activity(g.cell_of(k)) < 0.0).collect();
            let free_grid = crate::grid::Grid::from_blocked(g.width(), g.height(), 1.0, (0.0, 0.0), mask).unwrap();
            for k in 0..g.len() {
                let c = g.cell_of(k);
                if f.activity(c) < 0.0 || set.representative(c).is_some() {
                    continue;
                }
                let walk = sight.walk(c);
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
                let by_sight = route::by_sight(tables, sight, a, b);
                // the tables' routes are dense indices; the search's feature ids
                let ids = |r: Vec<usize>| r.into_iter().map(|v| tables.ids[v]).collect::<Vec<usize>>();
                let by_sight = by_sight.map(ids);
                match (route::by_table(tables, &f, a, b).map(ids), route::by_search(&set, &f, a, b)) {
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
        corners: false,
        ..FeatureParams::default()
    };
    let set = FeatureSet::from_neurons(90, 70, params, &f, &cells).unwrap();
    assert!(!cells_see_each_other(&f, start, (2, 2)));
    // a static set walks the steps its sight rows keep toward the nearest seen cell;
    // after a change of the landscape (no sight rows) growing windows are searched
    let mut changed = set.clone();
    changed.landscape_changed();
    let (mut ix, mut ix_changed) = (PlanIndex::new(), PlanIndex::new());
    assert!(ix.prepare(&set, &f) && ix_changed.prepare(&changed, &f));
    // a changed landscape's rows, once asked for, go again at its next change
    changed.landscape_changed();
    for (set, ix, how) in [
        (&set, &mut ix, "the walk"),
        (&changed, &mut ix_changed, "growing windows"),
    ] {
        let p = plan(set, ix, &f, start, goal).unwrap_or_else(|e| panic!("{how}: {e:?}"));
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
    assert!(ix.built_sight().is_some() && ix_changed.built_sight().is_none());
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
        let mut ix = PlanIndex::new();
        if prepared {
            prop_assert!(ix.prepare(&set, &f));
            prop_assert!(ix.uses_corners(&set));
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
            match plan(&set, &mut ix, &f, a, b) {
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
        prop_assert!(prepared || !routed || ix.uses_corners(&set), "plans routed without the corners");
    }
}

/// Plans `queries` seeded queries between `cells` (each to a cell its start reaches
/// on `free_grid`) and checks each: planned, no longer than the 8-connected optimum,
/// from the start to the goal, every segment clear. Returns the plans.
fn plans_keep_the_bound(
    set: &FeatureSet,
    ix: &mut PlanIndex,
    f: &Field,
    free_grid: &Grid,
    cells: &[Cell],
    seed: u64,
    queries: usize,
) -> Result<Vec<Plan>, TestCaseError> {
    let mut out = Vec::with_capacity(queries);
    for k in 0..queries {
        let a = cells[(k * 31 + seed as usize) % cells.len()];
        let d = dijkstra::distances(free_grid, &[a]);
        let reach: Vec<Cell> = cells
            .iter()
            .copied()
            .filter(|&c| d[free_grid.index(c)].is_finite())
            .collect();
        let b = reach[(k * 104_729 + 13) % reach.len()];
        let opt = d[free_grid.index(b)];
        let p = plan(set, ix, f, a, b);
        prop_assert!(p.is_ok(), "{a:?} -> {b:?}: {p:?}");
        let p = p.unwrap();
        prop_assert!(
            p.length <= opt + 1e-9,
            "{a:?} -> {b:?}: {} > 8-connected {}",
            p.length,
            opt
        );
        prop_assert_eq!(p.waypoints[0], a);
        prop_assert_eq!(*p.waypoints.last().unwrap(), b);
        for w in p.waypoints.windows(2) {
            prop_assert!(
                cells_see_each_other(f, w[0], w[1]),
                "{:?} -> {:?} not clear",
                w[0],
                w[1]
            );
        }
        out.push(p);
    }
    Ok(out)
}

/// A bend at a corner moves to the corner's sibling when that is shorter and still
/// clear: the taut way from (6, 2) round the end of the wall to (0, 1) bends at (4, 1),
/// below the wall's last cell, not at the diagonal corner (5, 1) (a case from
/// maze-32-32-2), and stays where no sibling is shorter or clear.
#[test]
fn a_bend_moves_to_the_corners_sibling_when_that_is_shorter() {
    let mut g = Grid::new(8, 4, 1.0, (0.0, 0.0)).unwrap();
    for i in 1..5 {
        g.set_blocked((i, 2), true);
    }
    let free = |c: Cell| c.0 < 8 && c.1 < 4 && !g.is_blocked(c);
    let clear = |a: Cell, b: Cell| crate::visibility::centres_clear(a, b, free);
    // (6, 2) does not see (0, 1): the way bends round the wall's end at (4.5, 1.5)
    assert!(!clear((6, 2), (0, 1)));
    assert_eq!(taut_bend((6, 2), (5, 1), (0, 1), &free, &clear), (4, 1));
    // (5, 2), the other sibling, would be shorter still but cannot see (0, 1)
    assert!(dist((6, 2), (5, 2)) + dist((5, 2), (0, 1)) < dist((6, 2), (4, 1)) + dist((4, 1), (0, 1)));
    assert!(!clear((5, 2), (0, 1)));
    // from straight above the corner the diagonal cell is already the shortest bend
    assert_eq!(taut_bend((5, 3), (5, 1), (0, 1), &free, &clear), (5, 1));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(16))]
    /// A corner graph with the corners' siblings (as a small map's is) plans with no
    /// local join (no grid cell searched); built without them (as a large map's is), fewer
    /// vertices, and the plans, with their bends moved to siblings, still keep
    /// the bound by the 8-connected optimum and clear segments.
    #[test]
    fn corner_graphs_with_and_without_siblings_keep_the_bound(seed in 0u64..100_000, kind in 0u8..2) {
        let (g, f) = if kind == 0 { world(seed) } else { scattered(seed) };
        let params = FeatureParams { corners: true, ..FeatureParams::default() };
        let mut set = FeatureSet::new(g.width(), g.height(), params).unwrap();
        learn(&g, &f, &mut set, seed ^ 0x5eed, 2, |_| {});
        let with = CornerGraph::build_with(&set, &f, usize::MAX).expect("a small corner graph");
        let without = CornerGraph::build_with(&set, &f, 0).expect("a small corner graph");
        prop_assume!(without.corner_count() > 0);
        prop_assert!(with.siblings() && !without.siblings());
        let count = |c: &CornerGraph| c.tabled().expect("tables").0.cells.len();
        prop_assert!(count(&with) > count(&without));
        let mask: Vec<bool> = (0..g.len()).map(|k| f.activity(g.cell_of(k)) < 0.0).collect();
        let free_grid = Grid::from_blocked(g.width(), g.height(), 1.0, (0.0, 0.0), mask).unwrap();
        let cells: Vec<Cell> = (0..g.len()).map(|k| g.cell_of(k)).filter(|&c| f.activity(c) >= 0.0).collect();
        for (graph, siblings) in [(with, true), (without, false)] {
            let mut ix = PlanIndex::new();
            ix.follow(&set);
            ix.set_corner_graph(graph);
            let plans = plans_keep_the_bound(&set, &mut ix, &f, &free_grid, &cells, seed, 40)?;
            if siblings {
                for p in &plans {
                    prop_assert_eq!(p.searched_cells, 0, "{:?} -> {:?} searched the grid", p.waypoints[0], p.waypoints.last());
                }
            }
        }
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
    let mut ix = PlanIndex::new();
    assert!(ix.prepare(&set, &f) && ix.uses_corners(&set));
    // told only that the landscape changed: the corners may have moved
    set.landscape_changed();
    assert!(!ix.uses_corners(&set));
    assert!(ix.prepare(&set, &f) && ix.uses_corners(&set));
    // a wall across the middle, with a gap
    for j in 3..27 {
        g.set_blocked((20, j), true);
    }
    let f = safety(&g);
    set.world_changed(&f, (0, 0), (39, 29));
    assert!(!ix.uses_corners(&set));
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
            assert!(ix.prepare(&set, &f) && ix.uses_corners(&set));
        }
        let mut longer = 0;
        for &(a, b) in &pairs {
            let opt = dijkstra::distances(&free_grid, &[a])[free_grid.index(b)];
            let Ok(p) = plan(&set, &mut ix, &f, a, b) else { continue };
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
        assert_eq!(ix.uses_corners(&set), round == 1);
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
        let tabled = CornerGraph::build(&set, &f).expect("a small corner graph");
        let (t, v) = tabled.tabled().expect("tables");
        let free = crate::field::safety::free_grid(&f).unwrap();
        let vertices: Vec<(Cell, usize)> = t.cells.iter().copied().zip(t.ids.iter().copied()).collect();
        let mut at = vec![u32::MAX; g.len()];
        for (k, &(c, _)) in vertices.iter().enumerate() {
            at[c.1 * g.width() + c.0] = k as u32;
        }
        let cells: Vec<Cell> = vertices.iter().map(|&(c, _)| c).collect();
        let lists = views(&free, &cells, |v, k| other_vertex(&at, v, k));
        let searched = CornerSearch::new(&free, vertices, at, lists, tabled.siblings()).expect("few edges");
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
            let (va, vb) = (searched.visible(a), searched.visible(b));
            // the views are the sight rows
            let row = |p: Cell| v.of(p).iter().map(|&x| x as usize).collect::<Vec<usize>>();
            let mut seen: Vec<usize> = va.iter().map(|&(x, _)| x).collect();
            seen.sort_unstable();
            prop_assert_eq!(&seen, &row(a));
            let by_table = route::by_sight(t, v, a, b);
            let by_search = searched.route(&va, &vb, b);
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
        let mut big = PlanIndex::new();
        big.follow(&set);
        big.set_corner_graph(CornerGraph::Searched(searched));
        prop_assert!(big.uses_corners(&set));
        let mask: Vec<bool> = (0..g.len()).map(|k| f.activity(g.cell_of(k)) < 0.0).collect();
        let free_grid = Grid::from_blocked(g.width(), g.height(), 1.0, (0.0, 0.0), mask).unwrap();
        plans_keep_the_bound(&set, &mut big, &f, &free_grid, &cells, seed, 40)?;
    }
}

#[test]
fn the_papers_rules_plan_only_over_an_established_matrix() {
    let (g, f) = world(1);
    let free: Vec<Cell> = (0..g.len())
        .map(|k| g.cell_of(k))
        .filter(|&c| f.activity(c) >= 0.0)
        .collect();
    let one = [free[free.len() / 2]];
    let (a, b) = (free[0], free[free.len() - 1]);
    let paper = FeatureParams::paper();
    let set = FeatureSet::from_neurons(g.width(), g.height(), paper, &f, &one).unwrap();
    assert!(set.representativeness(&f) < 1.0, "the test needs an incomplete set");
    assert_eq!(
        plan(&set, &mut PlanIndex::new(), &f, a, b),
        Err(PlanFailure::Incomplete)
    );
    // the blocked-end checks come first
    let blocked = (0..g.len())
        .map(|k| g.cell_of(k))
        .find(|&c| f.activity(c) < 0.0)
        .unwrap();
    assert_eq!(
        plan(&set, &mut PlanIndex::new(), &f, blocked, b),
        Err(PlanFailure::StartBlocked)
    );
    // our switch alone lets the same set plan (or fail for want of a way, not of R_rep)
    let early = FeatureParams {
        plan_incomplete: true,
        ..paper
    };
    let set = FeatureSet::from_neurons(g.width(), g.height(), early, &f, &one).unwrap();
    assert_ne!(
        plan(&set, &mut PlanIndex::new(), &f, a, b),
        Err(PlanFailure::Incomplete)
    );
}

#[test]
fn the_papers_rules_are_every_addition_off() {
    let paper = FeatureParams::paper();
    assert!(paper.is_paper());
    assert!(!FeatureParams::default().is_paper());
    let one_on = [
        FeatureParams { chain: true, ..paper },
        FeatureParams { repair: true, ..paper },
        FeatureParams {
            join_radius: 1,
            ..paper
        },
        FeatureParams {
            connect_nearest: 1,
            ..paper
        },
        FeatureParams { corners: true, ..paper },
        FeatureParams {
            plan_incomplete: true,
            ..paper
        },
        FeatureParams {
            replan_after_fallback: true,
            ..paper
        },
    ];
    for p in one_on {
        assert!(!p.is_paper(), "{p:?} counts as the paper's rules");
    }
}

/// A block in the middle of a 30 x 20 room and four neurons round it: start and goal
/// below it on either side, so the only way runs over the top.
fn round_a_block(params: FeatureParams) -> (Field, FeatureSet) {
    let mut g = Grid::new(30, 20, 1.0, (0.0, 0.0)).unwrap();
    for j in 0..14 {
        for i in 13..17 {
            g.set_blocked((i, j), true);
        }
    }
    let f = safety(&g);
    let cells = [(5, 5), (5, 17), (25, 17), (25, 5)];
    let set = FeatureSet::from_neurons(30, 20, params, &f, &cells).unwrap();
    (f, set)
}

#[test]
fn the_printed_loop_never_leaves_f_target_unless_it_is_f_start() {
    // R_rep < 1 here: planned below it, the loop alone is what is tested
    let printed = FeatureParams {
        plan_incomplete: true,
        ..FeatureParams::printed()
    };
    let (f, set) = round_a_block(printed);
    let (start, goal) = ((3, 3), (27, 3));
    assert_ne!(set.representative(start), set.representative(goal));
    assert_eq!(
        plan(&set, &mut PlanIndex::new(), &f, start, goal),
        Err(PlanFailure::DoesNotTerminate)
    );
    // both ends represented by the same neuron: the loop ends at once, and the plan
    // goes through that neuron even though the ends see each other (no shortcut)
    let near = (8, 3);
    assert!(cells_see_each_other(&f, start, near));
    let p = plan(&set, &mut PlanIndex::new(), &f, start, near).expect("f_target is f_start");
    assert_eq!(p.waypoints, vec![start, (5, 5), near]);
}

#[test]
fn the_papers_loop_read_as_a_dijkstra_joins_the_ends_representatives_unpulled() {
    let paper = FeatureParams {
        plan_incomplete: true,
        ..FeatureParams::paper()
    };
    let (f, set) = round_a_block(paper);
    let (start, goal) = ((3, 3), (27, 3));
    let p = plan(&set, &mut PlanIndex::new(), &f, start, goal).expect("a way over the block");
    // every neuron of the route stays: no string pulling
    assert_eq!(p.waypoints, vec![start, (5, 5), (5, 17), (25, 17), (25, 5), goal]);
    assert_eq!(p.via.len(), 4);
    let len: f64 = p.waypoints.windows(2).map(|w| dist(w[0], w[1])).sum();
    assert!((p.length - len).abs() < 1e-9);
    // ends that see each other still go through their neuron; with ours' string
    // pulling they go straight
    let near = (8, 3);
    let p = plan(&set, &mut PlanIndex::new(), &f, start, near).unwrap();
    assert_eq!(p.waypoints, vec![start, (5, 5), near]);
    let pulled = FeatureParams {
        string_pull: true,
        ..paper
    };
    let (f, set) = round_a_block(pulled);
    let p = plan(&set, &mut PlanIndex::new(), &f, start, near).unwrap();
    assert_eq!(p.waypoints, vec![start, near]);
    // string-pulled, the way over the block is shorter and still clear
    let q = plan(&set, &mut PlanIndex::new(), &f, start, goal).unwrap();
    assert!(q.length < len - 1e-9, "{} >= {len}", q.length);
    for w in q.waypoints.windows(2) {
        assert!(cells_see_each_other(&f, w[0], w[1]), "{w:?}");
    }
}
