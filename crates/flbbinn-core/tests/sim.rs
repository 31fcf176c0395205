//! Outcomes of the rescue simulation.

mod common;
use common::{config, robot, walled};
use flbbinn_core::field::FieldParams;
use flbbinn_core::grid::Grid;
use flbbinn_core::sim::{
    run, Dynamics, EndReason, EventKind, MovingDisc, Outcome, Problem, RobotSpec, Sudden, Trigger, Unrescued,
};
use flbbinn_core::{Error, Field};

#[test]
fn two_robots_rescue_everything_deterministically() {
    let mut g = walled(30, 30);
    for j in 5..22 {
        g.set_blocked((15, j), true);
    }
    let robots = [robot(2.5, 2.5), robot(27.5, 27.5)];
    let targets = [(5.5, 25.5), (25.5, 5.5), (20.5, 15.5), (10.5, 10.5)];
    let cfg = config(10.0, 300.0);
    let a = run(&Problem::new(&g, &robots, &targets, &cfg), None, |_| true)
        .unwrap()
        .0;
    assert!(a.success, "{:?}", a.events);
    assert!(a.collisions.is_empty());
    assert!(a.targets.iter().all(|t| t.rescued_by.is_some()));
    assert!(a.min_clearance_m > 0.0);
    let b = run(&Problem::new(&g, &robots, &targets, &cfg), None, |_| true)
        .unwrap()
        .0;
    // wall-clock timings are apart: the whole outcome repeats, bit for bit
    assert_eq!(a, b);
}

#[test]
fn robots_swapping_places_never_collide() {
    let g = walled(12, 7);
    // each robot's target is the other's start
    let robots = [robot(2.5, 3.5), robot(9.5, 3.5)];
    let targets = [(9.5, 3.5), (2.5, 3.5)];
    let out = run(&Problem::new(&g, &robots, &targets, &config(10.0, 120.0)), None, |_| {
        true
    })
    .unwrap()
    .0;
    assert!(out.collisions.is_empty(), "{:?}", out.collisions);
    assert!(out.success, "{:?}", out.events);
}

#[test]
fn a_failed_robot_gives_its_target_to_another() {
    let g = walled(25, 10);
    let mut r0 = robot(3.5, 5.5);
    r0.fail_at_s = Some(1.0);
    let robots = [r0, robot(21.5, 5.5)];
    let targets = [(6.5, 5.5), (19.5, 5.5)];
    let out = run(&Problem::new(&g, &robots, &targets, &config(10.0, 200.0)), None, |_| {
        true
    })
    .unwrap()
    .0;
    assert!((out.robots[0].failed_at_s.unwrap() - 1.0).abs() < 1e-9);
    assert!(out
        .events
        .iter()
        .any(|e| e.kind == EventKind::Failure && e.robot == Some(0)));
    assert_eq!(out.targets[0].rescued_by, Some(1), "{:?}", out.events);
    assert!(out.success);
}

#[test]
fn a_robot_at_a_true_local_maximum_reports_a_stall() {
    // the plateau room at A = 5 (docs/design/field.md): find a strict local maximum of the settled field
    let mut g = walled(70, 70);
    for i in 1..60 {
        g.set_blocked((i, 35), true);
    }
    let target = (3usize, 17usize);
    let mut f = Field::new(&g, FieldParams::default()).unwrap();
    f.set_targets(&[target]).unwrap();
    f.solve_steady(1e-15, 50_000).unwrap();
    let max = (0..g.len())
        .map(|k| g.cell_of(k))
        .find(|&c| {
            c != target && !g.is_blocked(c) && f.command_neuron(c, |_, dx, dy| g.step_allowed(c, dx, dy)).is_none()
        })
        .expect("a local maximum");
    let start = g.cell_center(max);
    // A slow robot, so that the field settles (a few seconds of neural time) before it
    // has gone anywhere. A robot at walking speed instead follows the spreading front,
    // which comes from the target, and gets there before the plateau forms.
    let mut slow = robot(start.0, start.1);
    slow.speed_mps = 0.02;
    let out = run(
        &Problem::new(&g, &[slow], &[g.cell_center(target)], &config(5.0, 200.0)),
        None,
        |_| true,
    )
    .unwrap()
    .0;
    assert!(!out.success);
    assert!(out.robots[0].stalls >= 1);
    assert!(out.events.iter().any(|e| matches!(e.kind, EventKind::Stall { .. })));
    // it waited at the maximum (as plain BINN does) instead of wandering off
    let far = out.robots[0]
        .trajectory
        .iter()
        .map(|p| ((p.1 - start.0).powi(2) + (p.2 - start.1).powi(2)).sqrt())
        .fold(0.0, f64::max);
    assert!(far < 3.0, "wandered {far} m");
    // it gave the target up, nobody else can take it and nothing changes: the run
    // stops in that period (the time limit is 200 s), saying why
    let stall = out
        .events
        .iter()
        .find(|e| matches!(e.kind, EventKind::Stall { .. }))
        .unwrap();
    assert_eq!(out.end_reason, EndReason::NoneCanAct);
    assert!(out.end_time_s <= stall.time_s + 1e-9, "ran on to {} s", out.end_time_s);
    assert_eq!(out.targets[0].unrescued, Some(Unrescued::GivenUp));
}

#[test]
fn a_run_whose_robots_all_broke_down_stops_and_says_why() {
    let g = walled(30, 30);
    let mut a = robot(2.5, 2.5);
    a.fail_at_s = Some(3.0);
    let mut b = robot(2.5, 27.5);
    b.fail_at_s = Some(5.0);
    let out = run(
        &Problem::new(&g, &[a, b], &[(27.5, 27.5), (27.5, 2.5)], &config(10.0, 500.0)),
        None,
        |_| true,
    )
    .unwrap()
    .0;
    assert!(!out.success);
    assert_eq!(out.end_reason, EndReason::NoRobotLeft);
    assert!(out.end_time_s < 6.0, "ran on to {} s", out.end_time_s);
    assert!(out.targets.iter().all(|t| t.unrescued == Some(Unrescued::NoRobotLeft)));
    // a run that ends in time says so, and a rescued target has no reason
    let out = run(
        &Problem::new(&g, &[robot(2.5, 2.5)], &[(27.5, 27.5), (3.5, 2.5)], &config(10.0, 8.0)),
        None,
        |_| true,
    )
    .unwrap()
    .0;
    assert_eq!(out.end_reason, EndReason::TimeLimit);
    let reasons: Vec<_> = out.targets.iter().map(|t| t.unrescued).collect();
    assert_eq!(reasons, vec![Some(Unrescued::TimeLimit), None]);
}

#[test]
fn unreachable_and_occupied_are_errors_before_anything_runs() {
    let mut g = walled(20, 20);
    for i in 1..19 {
        g.set_blocked((i, 10), true);
    }
    let e = run(
        &Problem::new(&g, &[robot(5.5, 5.5)], &[(5.5, 15.5)], &config(10.0, 1e6)),
        None,
        |_| true,
    )
    .unwrap_err();
    assert!(matches!(e, Error::Unreachable { index: 0, .. }), "{e}");
    let e = run(
        &Problem::new(&g, &[robot(0.5, 5.5)], &[(5.5, 3.5)], &config(10.0, 10.0)),
        None,
        |_| true,
    )
    .unwrap_err();
    assert_eq!(e.to_string(), "robots[0].start (0, 5) is inside an obstacle");
    let e = run(
        &Problem::new(&g, &[robot(5.5, 5.5)], &[(55.5, 3.5)], &config(10.0, 10.0)),
        None,
        |_| true,
    )
    .unwrap_err();
    assert_eq!(e.to_string(), "targets[0] (55, 3) is outside the 20x20 map");
}

#[test]
fn a_progress_callback_can_cancel() {
    let g = walled(20, 20);
    let mut calls = 0;
    let e = run(
        &Problem::new(&g, &[robot(2.5, 2.5)], &[(17.5, 17.5)], &config(10.0, 100.0)),
        None,
        |_| {
            calls += 1;
            calls < 5
        },
    )
    .unwrap_err();
    assert_eq!(e, Error::Cancelled);
    assert_eq!(calls, 5);
}

/// The learning world of the two tests below: four blocks in a walled 50 x 40 room.
fn blocks() -> (Grid, [RobotSpec; 2], [(f64, f64); 6]) {
    let mut g = walled(50, 40);
    for (x0, y0, x1, y1) in [(10, 8, 16, 20), (25, 22, 40, 25), (30, 5, 34, 15), (8, 28, 18, 32)] {
        for j in y0..=y1 {
            for i in x0..=x1 {
                g.set_blocked((i, j), true);
            }
        }
    }
    let robots = [robot(2.5, 2.5), robot(47.5, 37.5)];
    let targets = [
        (45.5, 3.5),
        (3.5, 36.5),
        (22.5, 15.5),
        (38.5, 30.5),
        (20.5, 35.5),
        (44.5, 18.5),
    ];
    (g, robots, targets)
}

fn safety(g: &Grid) -> Field {
    flbbinn_core::field::safety_field(
        &g.inflated(0.3),
        FieldParams {
            a: 10.0,
            beta: 1.0,
            ..FieldParams::default()
        },
    )
    .unwrap()
}

#[test]
fn robots_learn_feature_neurons_while_they_rescue() {
    use flbbinn_core::features::{FeatureParams, FeatureSet};
    use flbbinn_core::plan::PlanIndex;
    use flbbinn_core::sim::Features;
    let (g, robots, targets) = blocks();
    let mut landscape = safety(&g);
    let mut set = FeatureSet::new(g.width(), g.height(), FeatureParams::default()).unwrap();
    let mut index = PlanIndex::new();
    let mut learning = Features::learning(&mut set, &mut index, &mut landscape);
    let out = run(
        &Problem::new(&g, &robots, &targets, &config(10.0, 400.0)),
        Some(&mut learning),
        |_| true,
    )
    .unwrap()
    .0;
    assert!(out.success);
    let h = learning.history.clone();
    assert!(!h.is_empty());
    for w in h.windows(2) {
        assert!(w[1].1 >= w[0].1 - 1e-12, "R_rep fell: {:?} -> {:?}", w[0], w[1]);
    }
    let n = set.len();
    assert!((5..=80).contains(&n), "{n} feature neurons");
    assert!(set.neurons().iter().all(|&(_, c)| landscape.activity(c) >= 0.0));
}

#[test]
fn robots_follow_feature_plans_and_fall_back_to_binn() {
    use flbbinn_core::features::{FeatureParams, FeatureSet};
    use flbbinn_core::plan::PlanIndex;
    use flbbinn_core::sim::Features;
    use flbbinn_core::visibility::segment_clear;
    let (g, robots, targets) = blocks();
    let mut landscape = safety(&g);
    let mut set = FeatureSet::new(g.width(), g.height(), FeatureParams::default()).unwrap();
    let mut index = PlanIndex::new();
    let binn = run(
        &Problem::new(&g, &robots, &targets, &config(10.0, 400.0)),
        Some(&mut Features::learning(&mut set, &mut index, &mut landscape)),
        |_| true,
    )
    .unwrap()
    .0;
    assert!(binn.success);
    // the same mission again, planned over what was learned
    let mut index = PlanIndex::new();
    let mut planning = Features::planning(&mut set, &mut index, &mut landscape);
    let out = run(
        &Problem::new(&g, &robots, &targets, &config(10.0, 400.0)),
        Some(&mut planning),
        |_| true,
    )
    .unwrap()
    .0;
    assert!(
        out.success,
        "{:?}",
        out.events
            .iter()
            .filter(|e| matches!(e.kind, EventKind::Stall { .. }))
            .collect::<Vec<_>>()
    );
    assert!(out.collisions.is_empty());
    let plans = out
        .events
        .iter()
        .filter(|e| matches!(e.kind, EventKind::Plan { .. }))
        .count();
    assert!(plans >= targets.len() - 1, "{plans} plans");
    // a robot that never climbed the field moved only along clear segments of its plans
    let climbed = |i: usize| {
        out.events
            .iter()
            .any(|e| matches!(e.kind, EventKind::Fallback { .. }) && e.robot == Some(i))
    };
    assert!((0..robots.len()).any(|i| !climbed(i)));
    for (_, r) in out.robots.iter().enumerate().filter(|&(i, _)| !climbed(i)) {
        for w in r.trajectory.windows(2) {
            assert!(segment_clear(&landscape, (w[0].1, w[0].2), (w[1].1, w[1].2)), "{w:?}");
        }
    }
    let total = |o: &flbbinn_core::sim::Outcome| o.robots.iter().map(|r| r.path_length_m).sum::<f64>();
    eprintln!(
        "mission: BINN {:.1} m in {:.1} s, FLBBINN {:.1} m in {:.1} s",
        total(&binn),
        binn.end_time_s,
        total(&out),
        out.end_time_s
    );
    // single queries: no waiting for activity to spread, straight segments
    let mut faster = 0;
    for (k, &goal) in targets.iter().enumerate() {
        let one = [robots[k % 2]];
        let b = run(&Problem::new(&g, &one, &[goal], &config(10.0, 400.0)), None, |_| true)
            .unwrap()
            .0;
        let mut index = PlanIndex::new();
        let mut planning = Features::planning(&mut set, &mut index, &mut landscape);
        let f = run(
            &Problem::new(&g, &one, &[goal], &config(10.0, 400.0)),
            Some(&mut planning),
            |_| true,
        )
        .unwrap()
        .0;
        assert!(b.success && f.success);
        eprintln!(
            "query {k}: BINN {:.1} m {:.1} s, FLBBINN {:.1} m {:.1} s",
            b.robots[0].path_length_m, b.end_time_s, f.robots[0].path_length_m, f.end_time_s
        );
        faster += (f.end_time_s < b.end_time_s) as usize;
    }
    // one query may detour where the robots never drove (the graph is learned, not built)
    assert!(
        faster >= targets.len() - 1,
        "FLBBINN faster in only {faster} of {} queries",
        targets.len()
    );
    // with an empty feature set (and no local joins, no corners) every plan that is not
    // a straight line fails: BINN does it
    let paper = FeatureParams {
        join_radius: 0,
        corners: false,
        ..FeatureParams::default()
    };
    let mut empty = FeatureSet::new(g.width(), g.height(), paper).unwrap();
    let mut index = PlanIndex::new();
    let mut none = Features::planning(&mut empty, &mut index, &mut landscape);
    let out = run(
        &Problem::new(&g, &robots, &targets, &config(10.0, 400.0)),
        Some(&mut none),
        |_| true,
    )
    .unwrap()
    .0;
    assert!(out.success);
    assert!(out.events.iter().any(|e| matches!(e.kind, EventKind::Fallback { .. })));
}

/// Memory of the fields, from their allocation sizes: a steady field keeps 8 bytes a
/// neuron (the order of its activities), one a compute budget steps 34 a padded neuron
/// (two f64 states, double-buffered, and two input bytes); both rescue every target.
#[test]
fn steady_fields_keep_eight_bytes_a_neuron() {
    use flbbinn_core::field::stored::STEADY_BYTES_PER_NEURON;
    use flbbinn_core::sim::ComputeModel;
    let (g, robots, targets) = blocks();
    let mut steady = config(10.0, 300.0);
    steady.time.compute = ComputeModel::Steady {
        tolerance: 1e-12,
        where_read: false,
    };
    let s = run(&Problem::new(&g, &robots, &targets, &steady), None, |_| true)
        .unwrap()
        .0;
    let b = run(&Problem::new(&g, &robots, &targets, &config(10.0, 300.0)), None, |_| {
        true
    })
    .unwrap()
    .0;
    assert!(s.success && b.success, "{:?} {:?}", s.end_reason, b.end_reason);
    let (w, h) = (g.width() as u64, g.height() as u64);
    let q = targets.len() as u64;
    assert_eq!(s.field_bytes_peak, q * STEADY_BYTES_PER_NEURON * w * h);
    assert_eq!(b.field_bytes_peak, q * 34 * (w + 2) * (h + 2));
}

/// An `n x n` map of `blocks` scattered blocks with 4 robots far apart and `targets`
/// targets, and the outcomes of its run with whole fields and with fields solved where
/// read (1e-6), in the world `dynamics` changes.
fn where_read_against_whole(n: usize, blocks: usize, targets: usize, dynamics: &Dynamics) -> (Outcome, Outcome) {
    use flbbinn_core::sim::ComputeModel;
    let mut g = walled(n, n);
    let mut s = 7u64;
    let mut rnd = |k: usize| {
        s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((s >> 33) as usize) % k
    };
    for _ in 0..blocks {
        let (x, y, w, h) = (2 + rnd(n - 12), 2 + rnd(n - 12), 1 + rnd(6), 1 + rnd(6));
        for j in y..y + h {
            for i in x..x + w {
                g.set_blocked((i, j), true);
            }
        }
    }
    let mut free = std::iter::repeat_with(|| (rnd(n), rnd(n))).filter(|&c| {
        (c.0.saturating_sub(1)..=c.0 + 1).all(|i| (c.1.saturating_sub(1)..=c.1 + 1).all(|j| !g.is_blocked((i, j))))
    });
    let robots: Vec<RobotSpec> = (0..4)
        .map(|_| free.next().unwrap())
        .map(|(i, j)| robot(i as f64 + 0.5, j as f64 + 0.5))
        .collect();
    let targets: Vec<(f64, f64)> = (0..targets)
        .map(|_| free.next().unwrap())
        .map(|(i, j)| (i as f64 + 0.5, j as f64 + 0.5))
        .collect();
    let outcome = |where_read: bool| {
        let mut c = config(10.0, 3000.0);
        c.time.compute = ComputeModel::Steady {
            tolerance: 1e-6,
            where_read,
        };
        let problem = Problem::new(&g, &robots, &targets, &c).with_dynamics(dynamics);
        run(&problem, None, |_| true).unwrap().0
    };
    (outcome(false), outcome(true))
}

/// Fields solved only where robots read them (our addition `where_read`) give the run
/// the whole fields give, event for event, holding less: on a 400 x 400 map of
/// scattered blocks with robots far apart, whose reads (the assignment after each
/// rescue, the climbs) solve the fields further down.
#[test]
fn fields_solved_where_read_give_the_run_whole_fields_give() {
    let (whole, read) = where_read_against_whole(400, 1000, 12, &Dynamics::default());
    assert!(whole.success, "{:?}", whole.end_reason);
    assert_eq!(read.events, whole.events);
    assert_eq!(read.targets, whole.targets);
    assert_eq!(read.robots, whole.robots);
    assert_eq!(read.end_time_s, whole.end_time_s);
    assert!(
        read.field_bytes_peak * 2 < whole.field_bytes_peak && read.neuron_updates < whole.neuron_updates,
        "{} bytes and {} updates against {} and {}",
        read.field_bytes_peak,
        read.neuron_updates,
        whole.field_bytes_peak,
        whole.neuron_updates
    );
}

/// In a world that changes (a disc crossing a 200 x 200 map, a sudden wall) fields
/// solved where read give the run whole fields give too: a field that knows only part
/// of the map is kept through the changes that cannot move what it knows
/// (`SteadyField::moved_by`) and solved over the whole map at the first that can.
#[test]
fn fields_solved_where_read_give_the_run_whole_fields_give_in_a_changing_world() {
    let dynamics = Dynamics {
        discs: vec![MovingDisc {
            from_m: (10.5, 190.5),
            to_m: (190.5, 10.5),
            speed_mps: 1.0,
            lambda_m2: 4.0,
            start_s: 0.0,
        }],
        sudden: vec![Sudden {
            // a wall across the map, open at one end
            cells: (1..170).flat_map(|i| (100..102).map(move |j| (i, j))).collect(),
            trigger: Trigger::At(30.0),
        }],
        lookahead_s: 1.0,
        ..Dynamics::default()
    };
    let (whole, read) = where_read_against_whole(200, 250, 8, &dynamics);
    assert!(whole.success, "{:?}", whole.end_reason);
    assert_eq!(read.events, whole.events);
    assert_eq!(read.targets, whole.targets);
    assert_eq!(read.robots, whole.robots);
    assert_eq!(read.end_time_s, whole.end_time_s);
}
