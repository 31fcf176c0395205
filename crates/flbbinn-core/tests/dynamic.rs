//! Changing worlds: moving discs (equation (6)), sudden obstacles and doors.

mod common;
use common::{config, robot, walled};
use flbbinn_core::features::{FeatureParams, FeatureSet};
use flbbinn_core::field::safety_field;
use flbbinn_core::field::FieldParams;
use flbbinn_core::grid::{Cell, Grid};
use flbbinn_core::plan::PlanIndex;
use flbbinn_core::sim::{run, Door, Dynamics, EventKind, Features, MovingDisc, Problem, Sudden, Trigger, WorldChange};
use flbbinn_core::Field;

fn landscape(g: &Grid) -> Field {
    safety_field(
        g,
        FieldParams {
            a: 10.0,
            beta: 1.0,
            ..FieldParams::default()
        },
    )
    .unwrap()
}

/// Equation (6) written out here, independently of the library: the cells whose centre
/// has Γ = |p − c(t)|² / λ < 1, with c(t) moving from `a` to `b` at `v` from t = 0.
fn eq6_cells(g: &Grid, a: (f64, f64), b: (f64, f64), v: f64, lambda: f64, t: f64) -> Vec<usize> {
    let len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
    let s = (v * t / len).min(1.0);
    let c = (a.0 + s * (b.0 - a.0), a.1 + s * (b.1 - a.1));
    (0..g.len())
        .filter(|&k| {
            let (i, j) = (k % g.width(), k / g.width());
            let p = (i as f64 + 0.5, j as f64 + 0.5);
            ((p.0 - c.0).powi(2) + (p.1 - c.1).powi(2)) / lambda < 1.0
        })
        .collect()
}

/// One disc moving from `from_m` at `speed_mps` from t = 0, the planning grid looking
/// 1 s ahead.
fn one_disc(from_m: (f64, f64), to_m: (f64, f64), speed_mps: f64, lambda_m2: f64) -> Dynamics {
    Dynamics {
        discs: vec![MovingDisc {
            from_m,
            to_m,
            speed_mps,
            lambda_m2,
            start_s: 0.0,
        }],
        lookahead_s: 1.0,
        ..Dynamics::default()
    }
}

#[test]
fn a_moving_disc_covers_the_cells_of_equation_6_at_every_period() {
    let g = walled(40, 30);
    let disc = MovingDisc {
        from_m: (5.3, 20.1),
        to_m: (33.7, 9.4),
        speed_mps: 0.7,
        lambda_m2: 6.5,
        start_s: 0.0,
    };
    let d = Dynamics {
        discs: vec![disc],
        ..Dynamics::default()
    };
    let mut moved = 0;
    let mut last = Vec::new();
    for p in 0..700 {
        let t = p as f64 * 0.1;
        let cells = d.cover(&g, t, 0.0, &Default::default());
        assert_eq!(cells, eq6_cells(&g, disc.from_m, disc.to_m, 0.7, 6.5, t), "t = {t}");
        moved += (cells != last) as usize;
        last = cells;
    }
    assert!(moved > 20, "the disc changed cells only {moved} times");
    // it stopped at its end point
    assert_eq!(
        d.cover(&g, 1e4, 0.0, &Default::default()),
        eq6_cells(&g, disc.from_m, disc.to_m, 0.7, 6.5, 1e4)
    );
    assert!(!disc.moving(60.0) && disc.moving(40.0));
}

#[test]
fn robots_keep_out_of_a_moving_disc_at_every_period() {
    // the disc comes down across the middle of the room while both robots cross it
    let g = walled(40, 20);
    let d = one_disc((20.0, 17.0), (20.0, 3.0), 0.5, 4.0);
    let disc = d.discs[0];
    let robots = [robot(2.5, 10.5), robot(2.5, 5.5)];
    let targets = [(37.5, 10.5), (37.5, 5.5)];
    let out = run(
        &Problem::new(&g, &robots, &targets, &config(10.0, 300.0)).with_dynamics(&d),
        None,
        |_| true,
    )
    .unwrap()
    .0;
    assert!(out.success, "{:?}", out.events);
    for r in &out.robots {
        for &(t, x, y) in &r.trajectory {
            let cell = (x.floor() as usize, y.floor() as usize);
            let k = cell.1 * g.width() + cell.0;
            assert!(
                !eq6_cells(&g, disc.from_m, disc.to_m, 0.5, 4.0, t).contains(&k),
                "a robot stood in the disc at t = {t}: ({x}, {y})"
            );
        }
    }
    assert!(out
        .events
        .iter()
        .any(|e| matches!(e.kind, EventKind::World(WorldChange::Disc { moving: false, .. }))));
    // and the disc was in their way: some robot passed close to it
    let closest = out
        .robots
        .iter()
        .flat_map(|r| r.trajectory.iter())
        .map(|&(t, x, y)| {
            let c = disc.centre(t);
            ((x - c.0).powi(2) + (y - c.1).powi(2)).sqrt()
        })
        .fold(f64::INFINITY, f64::min);
    assert!(
        closest < 2.0 + 1.5,
        "the robots never came near the disc ({closest:.2} m)"
    );
    assert!(out.collisions.is_empty());
}

/// A learned feature set on a room with two pillars, and the grid.
fn learned_room() -> (Grid, FeatureSet, Field) {
    let mut g = walled(36, 24);
    for j in 1..14 {
        g.set_blocked((12, j), true);
    }
    for j in 10..23 {
        g.set_blocked((24, j), true);
    }
    let mut land = landscape(&g.inflated(0.3));
    let mut set = FeatureSet::new(g.width(), g.height(), FeatureParams::default()).unwrap();
    let robots = [robot(3.5, 3.5), robot(32.5, 20.5)];
    let targets = [(32.5, 3.5), (3.5, 20.5), (18.5, 4.5), (18.5, 19.5)];
    let mut index = PlanIndex::new();
    let mut f = Features::learning(&mut set, &mut index, &mut land);
    let out = run(
        &Problem::new(&g, &robots, &targets, &config(10.0, 400.0)).with_dynamics(&Dynamics::default()),
        Some(&mut f),
        |_| true,
    )
    .unwrap()
    .0;
    assert!(out.success);
    (g, set, land)
}

#[test]
fn feature_neurons_and_edges_under_a_new_obstacle_go_and_come_back() {
    let (g, mut set, mut land) = learned_room();
    let plan = g.inflated(0.3);
    // an edge of the graph, and a block dropped on its middle and on one neuron
    let (a, b, ca, cb) = {
        let ns = set.neurons();
        let mut best = None;
        for &(a, ca) in &ns {
            for (b, _) in set.edges(a) {
                let cb = set.cell(b).unwrap();
                let len = ((ca.0 as f64 - cb.0 as f64).powi(2) + (ca.1 as f64 - cb.1 as f64).powi(2)).sqrt();
                if len > 6.0 && best.is_none() {
                    best = Some((a, b, ca, cb));
                }
            }
        }
        best.expect("a long edge")
    };
    let mid = ((ca.0 + cb.0) / 2, (ca.1 + cb.1) / 2);
    let block: Vec<Cell> = (mid.0 - 1..=mid.0 + 1)
        .flat_map(|x| (mid.1 - 1..=mid.1 + 1).map(move |y| (x, y)))
        .filter(|&c| !plan.is_blocked(c))
        .collect();
    let victim = set
        .neurons()
        .into_iter()
        .find(|&(i, _)| i != a && i != b)
        .expect("a third neuron");
    let mut cells = block.clone();
    cells.push(victim.1);
    let r_before = set.representativeness(&land);
    // the world changes through the simulator's own path: a sudden obstacle at t = 0
    let d = Dynamics {
        sudden: vec![Sudden {
            cells: cells.clone(),
            trigger: Trigger::At(0.0),
        }],
        ..Dynamics::default()
    };
    let mut index = PlanIndex::new();
    let mut f = Features::planning(&mut set, &mut index, &mut land);
    let one = [robot(3.5, 3.5)];
    let cfg = config(10.0, 20.0);
    let problem = Problem::new(&g, &one, &[(4.5, 5.5)], &cfg).with_dynamics(&d);
    run(&problem, Some(&mut f), |_| true).unwrap();
    assert!(
        set.cell(victim.0).is_none(),
        "the neuron under the obstacle is still there"
    );
    assert!(
        set.edges(a).all(|(h, _)| h != b),
        "the edge across the obstacle is still in L"
    );
    let (ids, m) = set.matrix();
    let n = ids.len();
    let (ia, ib) = (
        ids.iter().position(|&i| i == a).unwrap(),
        ids.iter().position(|&i| i == b).unwrap(),
    );
    assert_eq!(m[ia * n + ib], 0.0);
    for &c in &cells {
        assert!(land.activity(c) < 0.0);
        assert!(set.representative(c).is_none());
    }
    // every edge left is clear, every represented cell sees its representative
    for (i, c) in set.neurons() {
        for (h, _) in set.edges(i) {
            assert!(flbbinn_core::visibility::cells_see_each_other(
                &land,
                c,
                set.cell(h).unwrap()
            ));
        }
    }
    for k in 0..g.len() {
        let c = g.cell_of(k);
        if let Some(r) = set.representative(c) {
            assert!(
                flbbinn_core::visibility::cells_see_each_other(&land, c, set.cell(r).unwrap()),
                "{c:?}"
            );
        }
    }
    // the landscape settled locally equals a full solve of the changed world
    let mut changed = plan.clone();
    for &c in &cells {
        changed.set_blocked(c, true);
    }
    let full = landscape(&changed);
    for k in 0..g.len() {
        let c = g.cell_of(k);
        assert!((full.activity(c) - land.activity(c)).abs() < 1e-9, "{c:?}");
    }
    // the block goes again (a door that opens): the edge between a and b is back
    let d = Dynamics {
        doors: vec![Door {
            cells: cells.clone(),
            open: false,
            toggles: vec![0.5],
        }],
        ..Dynamics::default()
    };
    let mut index = PlanIndex::new();
    let mut f = Features::planning(&mut set, &mut index, &mut land);
    let out = run(
        &Problem::new(&g, &one, &[(4.5, 5.5)], &config(10.0, 20.0)).with_dynamics(&d),
        Some(&mut f),
        |_| true,
    )
    .unwrap()
    .0;
    assert!(out
        .events
        .iter()
        .any(|e| e.kind == EventKind::World(WorldChange::Door { index: 0, open: true })));
    assert!(set.edges(a).any(|(h, _)| h == b), "the edge did not come back");
    let fresh = landscape(&plan);
    for k in 0..g.len() {
        let c = g.cell_of(k);
        assert!((fresh.activity(c) - land.activity(c)).abs() < 1e-9);
    }
    // the victim's cells are represented again (by some other neuron)
    assert!(set.representativeness(&land) >= r_before - 0.02);
}

#[test]
fn a_sudden_obstacle_on_the_planned_path_makes_the_robot_replan() {
    let (g, mut set, mut land) = learned_room();
    // the straight way from (3.5, 17.5) to (20.5, 17.5) is clear at first
    let start = (3.5, 17.5);
    let goal = (20.5, 17.5);
    let wall: Vec<Cell> = (12..=22).map(|j| (14, j)).collect();
    for trigger in [Trigger::At(3.0), Trigger::Line((8.0, 10.0), (8.0, 23.0))] {
        let d = Dynamics {
            sudden: vec![Sudden {
                cells: wall.clone(),
                trigger: trigger.clone(),
            }],
            ..Dynamics::default()
        };
        for planning in [true, false] {
            let mut s2 = set.clone();
            let mut l2 = land.clone();
            let mut index = PlanIndex::new();
            let mut f = Features::planning(&mut s2, &mut index, &mut l2);
            let out = run(
                &Problem::new(&g, &[robot(start.0, start.1)], &[goal], &config(10.0, 200.0)).with_dynamics(&d),
                planning.then_some(&mut f),
                |_| true,
            )
            .unwrap()
            .0;
            assert!(out.success, "{trigger:?} planning={planning}: {:?}", out.events);
            assert!(out.collisions.is_empty());
            let appeared = out
                .events
                .iter()
                .find(|e| matches!(e.kind, EventKind::World(_)))
                .expect("the obstacle appeared")
                .time_s;
            assert!(appeared > 0.5 && appeared < out.end_time_s);
            // the robot goes around: longer than the straight line
            assert!(
                out.robots[0].path_length_m > 17.0 + 4.0,
                "{}",
                out.robots[0].path_length_m
            );
            if planning {
                let plans: Vec<f64> = out
                    .events
                    .iter()
                    .filter(|e| matches!(e.kind, EventKind::Plan { .. } | EventKind::Fallback { .. }))
                    .map(|e| e.time_s)
                    .collect();
                assert!(
                    plans.iter().any(|&t| t >= appeared),
                    "no new plan after the obstacle: {plans:?}"
                );
            }
        }
    }
    let _ = (&mut set, &mut land);
}

mod reinflate {
    use flbbinn_core::grid::Grid;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        /// Re-inflating only around the changed cells gives the grid a full inflation gives.
        #[test]
        fn matches_a_full_inflation(
            blocked in proptest::collection::vec(any::<bool>(), 20 * 15),
            flips in proptest::collection::vec((0usize..20, 0usize..15), 1..30),
            radius in prop_oneof![Just(0.3), Just(0.8), Just(1.6)],
        ) {
            let mut g = Grid::new(20, 15, 1.0, (0.0, 0.0)).unwrap();
            for (k, &b) in blocked.iter().enumerate() {
                g.set_blocked((k % 20, k / 20), b && k % 3 == 0);
            }
            let mut inflated = g.inflated(radius);
            let mut changed = Vec::new();
            for &c in &flips {
                let now = g.is_blocked(c);
                g.set_blocked(c, !now);
                changed.push(c);
            }
            let before = inflated.clone();
            let reported = g.reinflate(radius, &mut inflated, &changed);
            let full = g.inflated(radius);
            prop_assert_eq!(inflated.blocked_mask(), full.blocked_mask());
            for k in 0..g.len() {
                let c = g.cell_of(k);
                let differs = before.is_blocked(c) != inflated.is_blocked(c);
                prop_assert_eq!(differs, reported.contains(&c));
            }
        }
    }
}

#[test]
fn nothing_appears_on_a_robot_and_no_door_closes_on_one() {
    // the robot drives along y = 5.5 and is over x = 8..12 at about t = 6 s
    let g = walled(30, 11);
    let cells: Vec<Cell> = (8..=12).flat_map(|x| (4..=6).map(move |y| (x, y))).collect();
    let robots = [robot(2.5, 5.5)];
    for sudden in [true, false] {
        let d = if sudden {
            Dynamics {
                sudden: vec![Sudden {
                    cells: cells.clone(),
                    trigger: Trigger::At(7.0),
                }],
                ..Dynamics::default()
            }
        } else {
            Dynamics {
                doors: vec![Door {
                    cells: cells.clone(),
                    open: true,
                    toggles: vec![7.0],
                }],
                ..Dynamics::default()
            }
        };
        let out = run(
            &Problem::new(&g, &robots, &[(27.5, 5.5)], &config(10.0, 100.0)).with_dynamics(&d),
            None,
            |_| true,
        )
        .unwrap()
        .0;
        assert!(out.success && out.collisions.is_empty(), "{:?}", out.collisions);
        let at = out
            .events
            .iter()
            .find(|e| matches!(e.kind, EventKind::World(_)))
            .expect("it happened")
            .time_s;
        // the robot was in the cells at 7 s; it waited until the robot had gone
        let x_at = |t: f64| out.robots[0].trajectory.iter().find(|p| p.0 >= t - 1e-9).unwrap().1;
        assert!(x_at(7.0) < 13.0 + 0.35, "the test needs the robot there at 7 s");
        assert!(
            at > 7.0 && x_at(at) >= 13.0 + 0.3 - 1e-9,
            "appeared at {at} with the robot at x = {}",
            x_at(at)
        );
    }
}

/// A disc crossing a room along y = 10.5 while robot 1, slow and next to the only
/// target, keeps robot 0 (given, in the disc's way) idle the whole run.
fn idle_in_a_discs_way(robot0: flbbinn_core::sim::RobotSpec) -> flbbinn_core::sim::Outcome {
    let g = walled(40, 20);
    let d = one_disc((2.5, 10.5), (30.5, 10.5), 0.5, 2.25);
    let mut slow = robot(37.5, 14.5);
    slow.speed_mps = 0.05;
    run(
        &Problem::new(&g, &[robot0, slow], &[(37.5, 17.5)], &config(10.0, 120.0)).with_dynamics(&d),
        None,
        |_| true,
    )
    .unwrap()
    .0
}

/// A robot with nothing to do stands in a moving disc's way: it gets out of it (the
/// predicted cover of the lookahead), the run says so, and nothing is hit.
#[test]
fn an_idle_robot_gets_out_of_a_moving_discs_way() {
    let out = idle_in_a_discs_way(robot(10.5, 10.5));
    assert_eq!(out.targets[0].rescued_by, Some(1), "{:?}", out.events);
    assert!(out.collisions.is_empty(), "{:?}", out.collisions);
    assert!(out
        .events
        .iter()
        .any(|e| e.robot == Some(0) && matches!(e.kind, EventKind::Evade { .. })));
    // it moved, and only as far as it had to
    let r0 = &out.robots[0];
    assert!(
        r0.path_length_m > 1.0 && r0.path_length_m < 10.0,
        "{}",
        r0.path_length_m
    );
}

/// Boxed in where a disc is coming, a robot cannot get out: the run says so.
#[test]
fn a_robot_with_no_way_out_of_a_discs_way_is_reported_trapped() {
    // a dead-end corridor one cell wide, the disc coming down it
    let mut g = walled(12, 7);
    for i in 1..11 {
        for j in [2, 4] {
            g.set_blocked((i, j), true);
        }
    }
    for j in 1..6 {
        g.set_blocked((1, j), true);
    }
    let d = one_disc((10.5, 3.5), (3.5, 3.5), 0.5, 0.2);
    let mut slow = robot(9.5, 5.5);
    slow.speed_mps = 0.05;
    let robots = [robot(2.5, 3.5), slow];
    let targets = [(10.5, 5.5)];
    let out = run(
        &Problem::new(&g, &robots, &targets, &config(10.0, 40.0)).with_dynamics(&d),
        None,
        |_| true,
    )
    .unwrap()
    .0;
    assert!(
        out.events
            .iter()
            .any(|e| e.robot == Some(0) && matches!(e.kind, EventKind::Trapped { .. })),
        "{:?}",
        out.events
    );
}

/// A robot that broke down in a disc's way cannot get out of it: the disc runs into it,
/// and the checker says the robot could not move.
#[test]
fn a_disc_running_into_a_broken_down_robot_is_a_collision_marked_as_such() {
    let mut broken = robot(10.5, 10.5);
    broken.fail_at_s = Some(1.0);
    let out = idle_in_a_discs_way(broken);
    assert!(!out.collisions.is_empty());
    assert!(out.collisions.iter().all(|c| c.robot == 0 && c.broken_down));
    assert!(!out.success);
}

/// A sudden wall cuts a target off for good: once nothing can change any more the run
/// stops, the target unreachable, instead of waiting for the time limit.
#[test]
fn a_target_cut_off_for_good_ends_the_run_as_unreachable() {
    let mut g = walled(40, 20);
    for j in 1..19 {
        if j != 10 {
            g.set_blocked((30, j), true);
        }
    }
    let d = Dynamics {
        sudden: vec![Sudden {
            cells: vec![(30, 10)],
            trigger: Trigger::At(1.0),
        }],
        ..Dynamics::default()
    };
    let out = run(
        &Problem::new(
            &g,
            &[robot(2.5, 10.5)],
            &[(36.5, 10.5), (5.5, 5.5)],
            &config(10.0, 1000.0),
        )
        .with_dynamics(&d),
        None,
        |_| true,
    )
    .unwrap()
    .0;
    assert_eq!(out.targets[1].unrescued, None);
    assert_eq!(
        out.targets[0].unrescued,
        Some(flbbinn_core::sim::Unrescued::Unreachable)
    );
    assert_eq!(out.end_reason, flbbinn_core::sim::EndReason::NoneCanAct);
    assert!(out.end_time_s < 60.0, "ran on to {} s", out.end_time_s);
}

/// A disc parks on the target a robot pursues: with fields at their steady state no
/// activity of it reaches the robot any more, so the robot gives it back (instead of
/// waiting to the time limit), rescues the other target, and the run ends saying why.
#[test]
fn a_robot_gives_back_a_target_a_disc_parked_on() {
    use flbbinn_core::sim::{ComputeModel, EndReason, Unrescued};
    let g = walled(40, 20);
    let d = one_disc((30.5, 3.5), (30.5, 10.5), 2.0, 2.25);
    let mut cfg = config(10.0, 1000.0);
    cfg.time.compute = ComputeModel::Steady {
        tolerance: 1e-10,
        where_read: false,
    };
    let out = run(
        &Problem::new(&g, &[robot(20.5, 10.5)], &[(30.5, 10.5), (3.5, 10.5)], &cfg).with_dynamics(&d),
        None,
        |_| true,
    )
    .unwrap()
    .0;
    assert!(
        out.events
            .iter()
            .any(|e| matches!(e.kind, EventKind::OutOfReach { .. }) && e.target == Some(0)),
        "{:?}",
        out.events
    );
    assert_eq!(out.targets[1].rescued_by, Some(0));
    assert_eq!(out.targets[0].unrescued, Some(Unrescued::Unreachable));
    assert_eq!(out.end_reason, EndReason::NoneCanAct);
    assert!(
        out.end_time_s < 100.0 && out.collisions.is_empty(),
        "{} s, {:?}",
        out.end_time_s,
        out.collisions
    );
}
