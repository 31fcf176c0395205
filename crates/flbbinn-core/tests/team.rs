//! Task allocation in the simulator: the activity comparison's baselines (the sequential
//! auction and given routes) run under the same motion and collision rules.

mod common;
use common::{config, robot, walled};
use flbbinn_core::sim::{
    distances, run, Allocation, ComputeModel, DeadlockKind, DeadlockRule, EventKind, Problem, Resolution, SimConfig,
};
use flbbinn_core::Error;

fn with(allocation: Allocation) -> SimConfig {
    SimConfig {
        allocation,
        ..config(10.0, 300.0)
    }
}

/// The targets robot `i` rescued, in order.
fn rescued(out: &flbbinn_core::sim::Outcome, i: usize) -> Vec<usize> {
    out.robots[i].rescued.iter().map(|&(c, _)| c).collect()
}

#[test]
fn the_auction_gives_each_target_to_the_lowest_bid_and_robots_take_them_in_order() {
    let g = walled(30, 12);
    let robots = [robot(2.5, 5.5), robot(27.5, 5.5)];
    // three targets up the west side, one near the east robot
    let targets = [(5.5, 9.5), (4.5, 2.5), (8.5, 2.5), (24.5, 9.5)];
    let cfg = with(Allocation::Auction);
    let out = run(&Problem::new(&g, &robots, &targets, &cfg), None, |_| true)
        .unwrap()
        .0;
    assert!(out.success, "{:?}", out.events);
    // MiniMax bids: the west robot's commitments grow with each target it wins, yet the
    // east robot is farther from every west target than they add up to
    let assigned: Vec<Option<usize>> = out.targets.iter().map(|t| t.first_assigned_to).collect();
    assert_eq!(assigned, vec![Some(0), Some(0), Some(0), Some(1)]);
    // every target was assigned once, at the start
    let assigned_events = out.events.iter().filter(|e| e.kind == EventKind::Assigned).count();
    assert_eq!(assigned_events, 4);
    assert!(out
        .events
        .iter()
        .filter(|e| e.kind == EventKind::Assigned)
        .all(|e| e.time_s == 0.0));
    // won in the order nearest first from the robot's end: (4.5, 2.5), (8.5, 2.5), then up
    assert_eq!(rescued(&out, 0), vec![1, 2, 0]);
    assert_eq!(rescued(&out, 1), vec![3]);
}

#[test]
fn given_routes_are_taken_in_their_order() {
    let g = walled(14, 12);
    let robots = [robot(2.5, 5.5)];
    let targets = [(8.5, 2.5), (8.5, 9.5)];
    for (route, expect) in [(vec![0, 1], vec![0, 1]), (vec![1, 0], vec![1, 0])] {
        let cfg = with(Allocation::Routes(vec![route.clone()]));
        let out = run(&Problem::new(&g, &robots, &targets, &cfg), None, |_| true)
            .unwrap()
            .0;
        assert!(out.success, "{route:?}: {:?}", out.events);
        assert_eq!(rescued(&out, 0), expect, "{route:?}");
    }
    // a target in no route is auctioned
    let cfg = with(Allocation::Routes(vec![vec![1]]));
    let out = run(&Problem::new(&g, &robots, &targets, &cfg), None, |_| true)
        .unwrap()
        .0;
    assert!(out.success);
    assert_eq!(rescued(&out, 0), vec![1, 0]);
}

#[test]
fn a_target_given_back_is_auctioned_again() {
    let g = walled(25, 10);
    let mut r0 = robot(3.5, 5.5);
    r0.fail_at_s = Some(1.0);
    let robots = [r0, robot(21.5, 5.5)];
    let targets = [(7.5, 5.5), (19.5, 5.5)];
    let cfg = with(Allocation::Auction);
    let out = run(&Problem::new(&g, &robots, &targets, &cfg), None, |_| true)
        .unwrap()
        .0;
    assert_eq!(out.targets[0].first_assigned_to, Some(0));
    assert_eq!(out.targets[0].rescued_by, Some(1), "{:?}", out.events);
    let reassigned = out
        .events
        .iter()
        .filter(|e| e.kind == EventKind::Assigned && e.target == Some(0))
        .map(|e| (e.robot, e.time_s > 0.9))
        .collect::<Vec<_>>();
    assert_eq!(reassigned, vec![(Some(0), false), (Some(1), true)]);
    assert!(out.success);
}

#[test]
fn routes_that_do_not_fit_the_run_are_refused() {
    let g = walled(10, 10);
    let robots = [robot(2.5, 2.5), robot(7.5, 7.5)];
    let targets = [(2.5, 7.5), (7.5, 2.5)];
    for (routes, words) in [
        (vec![vec![0, 1]], "1 lists for 2 robots"),
        (vec![vec![0], vec![2]], "routes[1][0] = 2: there are 2 targets"),
        (
            vec![vec![0, 1], vec![1]],
            "routes[1][0] = 1: target 1 is already in routes[0]",
        ),
    ] {
        let cfg = with(Allocation::Routes(routes));
        match run(&Problem::new(&g, &robots, &targets, &cfg), None, |_| true) {
            Err(Error::InvalidScenario(m)) => assert!(m.contains(words), "{m}"),
            other => panic!("{other:?}"),
        }
    }
}

#[test]
fn the_distances_given_out_are_the_runs_own() {
    let mut g = walled(20, 20);
    for j in 3..17 {
        g.set_blocked((10, j), true);
    }
    let robots = [robot(2.5, 2.5), robot(17.5, 17.5)];
    let targets = [(5.5, 15.5), (15.5, 5.5), (12.5, 12.5)];
    let cfg = with(Allocation::Auction);
    let p = Problem::new(&g, &robots, &targets, &cfg);
    let d = distances(&p).unwrap();
    let (to_robots, between) = (d.from_starts, d.between);
    let out = run(&p, None, |_| true).unwrap().0;
    assert_eq!(to_robots, out.distance_m);
    assert_eq!(between.len(), 3);
    for (a, row) in between.iter().enumerate() {
        assert_eq!(row[a], 0.0);
        for (b, &d) in row.iter().enumerate() {
            assert!((d - between[b][a]).abs() < 1e-9);
        }
    }
    // across the wall: around its end
    assert!(between[0][1] > 14.0, "{between:?}");
}

/// Two rooms joined by a one-cell corridor along y = 3 (x 6 to 14), with a one-cell
/// pocket off its middle at (10, 4) when `pocket`.
fn corridor(pocket: bool) -> flbbinn_core::grid::Grid {
    let mut g = walled(21, 7);
    for x in 6..=14 {
        for y in [1, 2, 4, 5] {
            g.set_blocked((x, y), true);
        }
    }
    if pocket {
        g.set_blocked((10, 4), false);
    }
    g
}

/// Robots in the corridor head-on, each with its target in the room behind the other.
fn head_on(rule: DeadlockRule, pocket: bool) -> flbbinn_core::sim::Outcome {
    let g = corridor(pocket);
    let robots = [robot(7.5, 3.5), robot(13.5, 3.5)];
    let targets = [(18.5, 3.5), (2.5, 3.5)];
    let cfg = SimConfig {
        deadlocks: rule,
        ..steady(Allocation::Routes(vec![vec![0], vec![1]]))
    };
    run(&Problem::new(&g, &robots, &targets, &cfg), None, |_| true)
        .unwrap()
        .0
}

/// Steady fields (robots are not inputs of each other's fields: under a compute budget
/// a robot in a one-cell corridor is an inhibitory input that keeps the activity of the
/// others' targets from the robots behind it).
fn steady(allocation: Allocation) -> SimConfig {
    let mut c = with(allocation);
    c.time.compute = ComputeModel::Steady {
        tolerance: ComputeModel::STEADY_TOLERANCE,
        where_read: false,
    };
    c
}

#[test]
fn head_on_robots_in_a_corridor_are_found_in_a_deadlock_and_swap_their_targets() {
    let out = head_on(DeadlockRule::Swap, false);
    assert!(out.success, "{:?}", out.events);
    assert!(out.collisions.is_empty());
    let d = &out.deadlocks[0];
    assert_eq!(d.kind, DeadlockKind::HeadOn);
    let mut robots = d.robots.clone();
    robots.sort_unstable();
    assert_eq!(robots, vec![0, 1]);
    assert_eq!(d.resolution, Some(Resolution::Swapped));
    // each turned round to the target on its own side: robot 0 rescued target 1
    assert_eq!(out.targets[1].rescued_by, Some(0));
    assert_eq!(out.targets[0].rescued_by, Some(1));
    assert!(out.deadlocks.iter().all(|d| d.resolved_at_s.is_some()));
    // nobody waited on the other much longer than the deadlock timeout
    assert!(out.longest_wait_s < 1.5, "{}", out.longest_wait_s);
    assert!(out.robots.iter().all(|r| r.stalls == 0));
}

#[test]
fn a_robot_yields_into_a_side_cell_and_each_reaches_its_own_target() {
    let out = head_on(DeadlockRule::Yield, true);
    assert!(out.success, "{:?}", out.events);
    assert!(out.collisions.is_empty());
    let d = &out.deadlocks[0];
    assert_eq!(d.resolution, Some(Resolution::Yielded));
    let y = d.yielder.expect("a robot yielded");
    // it stepped into the pocket
    let into: Vec<_> = out
        .events
        .iter()
        .filter_map(|e| match e.kind {
            EventKind::Yield { cell, .. } if e.robot == Some(y) => Some(cell),
            _ => None,
        })
        .collect();
    assert_eq!(into, vec![(10, 4)]);
    assert_eq!(out.targets[0].rescued_by, Some(0));
    assert_eq!(out.targets[1].rescued_by, Some(1));
    assert!(out.robots.iter().all(|r| r.stalls == 0));
}

#[test]
fn without_a_rule_the_deadlock_is_found_and_only_the_stall_ends_it() {
    let out = head_on(DeadlockRule::Off, false);
    assert!(out.collisions.is_empty());
    let d = &out.deadlocks[0];
    assert_eq!(d.kind, DeadlockKind::HeadOn);
    assert!(d.yielder.is_none() && !d.swapped);
    assert_eq!(d.resolution, Some(Resolution::GaveBack), "{:?}", out.events);
    // the wait lasted to the stall timeout
    assert!(out.longest_wait_s >= 4.9, "{}", out.longest_wait_s);
    assert!(out.robots.iter().map(|r| r.stalls).sum::<usize>() >= 1);
}

#[test]
fn a_robot_queued_behind_a_head_on_pair_finds_their_deadlock_not_a_new_one() {
    let g = corridor(false);
    // robot 2 follows robot 0 into the corridor and waits on it: its waits lead into the
    // pair's cycle, which is one deadlock, found once
    let robots = [robot(7.5, 3.5), robot(13.5, 3.5), robot(4.5, 3.5)];
    let targets = [(18.5, 3.5), (2.5, 3.5), (17.5, 1.5)];
    for rule in [DeadlockRule::Off, DeadlockRule::Reassign] {
        let cfg = SimConfig {
            deadlocks: rule,
            ..steady(Allocation::Routes(vec![vec![0], vec![1], vec![2]]))
        };
        let out = run(&Problem::new(&g, &robots, &targets, &cfg), None, |_| true)
            .unwrap()
            .0;
        assert!(out.collisions.is_empty());
        let pair = |d: &&flbbinn_core::sim::Deadlock| {
            d.kind == DeadlockKind::HeadOn && d.robots.contains(&0) && d.robots.contains(&1)
        };
        // found again only once a timeout has passed since it was last found (a wait
        // that outlasts its resolution), never twice within one
        let times: Vec<f64> = out.deadlocks.iter().filter(pair).map(|d| d.time_s).collect();
        assert!(!times.is_empty(), "{rule:?}: the pair's deadlock");
        for w in times.windows(2) {
            assert!(w[1] - w[0] > cfg.deadlock_timeout_s - 1e-6, "{rule:?}: {times:?}");
        }
        if rule == DeadlockRule::Reassign {
            assert!(out.success, "{:?}", out.events);
            assert!(
                out.deadlocks
                    .iter()
                    .all(|d| d.resolution == Some(Resolution::Reassigned)),
                "{:?}",
                out.deadlocks
            );
        }
    }
}

#[test]
fn a_robot_standing_in_the_way_takes_over_the_target_or_steps_aside() {
    let g = corridor(true);
    // robot 1 has nothing to do and stands in the corridor between robot 0 and its target
    let robots = [robot(3.5, 3.5), robot(12.5, 3.5)];
    let targets = [(18.5, 3.5)];
    for rule in [DeadlockRule::Swap, DeadlockRule::Yield] {
        let cfg = SimConfig {
            deadlocks: rule,
            ..steady(Allocation::Routes(vec![vec![0], vec![]]))
        };
        let out = run(&Problem::new(&g, &robots, &targets, &cfg), None, |_| true)
            .unwrap()
            .0;
        assert!(out.success, "{rule:?}: {:?}", out.events);
        assert!(out.collisions.is_empty());
        let d = &out.deadlocks[0];
        assert_eq!(d.kind, DeadlockKind::StandingStill, "{rule:?}");
        assert_eq!(d.robots.last(), Some(&1));
        match rule {
            // the robot in the way is nearer: it goes, robot 0 is left without one
            DeadlockRule::Swap => assert_eq!(out.targets[0].rescued_by, Some(1)),
            // it steps into the pocket and robot 0 goes past
            _ => {
                assert_eq!(d.yielder, Some(1));
                assert_eq!(out.targets[0].rescued_by, Some(0));
            }
        }
    }
}

#[test]
fn by_default_the_waiting_robots_give_their_targets_back_and_the_auction_gives_them_again() {
    assert_eq!(SimConfig::default().deadlocks, DeadlockRule::Reassign);
    let out = head_on(DeadlockRule::Reassign, false);
    assert!(out.success, "{:?}", out.events);
    assert!(out.collisions.is_empty());
    let d = &out.deadlocks[0];
    assert_eq!(d.kind, DeadlockKind::HeadOn);
    assert!(d.reassigned && !d.swapped && d.yielder.is_none());
    assert_eq!(d.resolution, Some(Resolution::Reassigned));
    let given_back = out
        .events
        .iter()
        .filter(|e| matches!(e.kind, EventKind::GiveBack { .. }))
        .count();
    assert_eq!(given_back, 2);
    // each robot was auctioned the target behind it, a second after they met
    assert_eq!(out.targets[1].rescued_by, Some(0));
    assert_eq!(out.targets[0].rescued_by, Some(1));
    assert!(out.robots.iter().all(|r| r.stalls == 0));
    assert!(out.longest_wait_s < 1.5, "{}", out.longest_wait_s);
}

/// A room split by a wall at y = 8 with two ways north: a door at x = 19, the nearer
/// way from robot 0 (at x = 14.5, south) to the target (north of it), and a gap at
/// x = 8. The door opens and shuts every `period_s`, too soon for the robot to reach
/// either way: the field sends it east toward the door while it is open and west toward
/// the gap while it is shut. Robot 1 waits in the north-east corner with no route of its
/// own.
fn door_that_keeps_changing(rule: DeadlockRule, period_s: f64) -> flbbinn_core::sim::Outcome {
    let mut g = walled(30, 16);
    for x in 1..29 {
        if x != 19 && x != 8 {
            g.set_blocked((x, 8), true);
        }
    }
    let robots = [robot(14.5, 4.5), robot(27.5, 14.5)];
    let targets = [(14.5, 12.5)];
    let d = flbbinn_core::sim::Dynamics {
        doors: vec![flbbinn_core::sim::Door {
            cells: vec![(19, 8)],
            open: true,
            toggles: (1..200).map(|k| k as f64 * period_s).collect(),
        }],
        ..Default::default()
    };
    let cfg = SimConfig {
        deadlocks: rule,
        time: flbbinn_core::sim::TimeModel {
            compute: ComputeModel::Steady {
                tolerance: 1e-9,
                where_read: false,
            },
            ..config(10.0, 120.0).time
        },
        ..with(Allocation::Routes(vec![vec![0], vec![]]))
    };
    run(
        &Problem::new(&g, &robots, &targets, &cfg).with_dynamics(&d),
        None,
        |_| true,
    )
    .unwrap()
    .0
}

#[test]
fn a_robot_sent_back_and_forth_by_a_changing_world_is_in_a_livelock_and_gives_its_target_back() {
    // reported only: robot 0 goes back and forth, and nobody reaches the target
    let off = door_that_keeps_changing(DeadlockRule::Off, 3.0);
    assert!(!off.livelocks.is_empty(), "{:?}", off.events);
    assert!(off.livelocks.iter().all(|l| l.robot == 0 && !l.reassigned));
    assert!(off
        .livelocks
        .iter()
        .all(|l| l.moving_s >= 10.0 - 1e-9 && l.moved_m > 5.0));
    assert_eq!(off.targets[0].rescued_by, None);
    // it really went back and forth: it crossed x = 17 westward again and again, and
    // never got north of the wall
    let xs: Vec<f64> = off.robots[0].trajectory.iter().map(|p| p.1).collect();
    let westward = xs.windows(2).filter(|w| w[0] >= 17.0 && w[1] < 17.0).count();
    assert!(westward >= 5, "{westward}");
    assert!(off.robots[0].trajectory.iter().all(|p| p.2 < 8.0));
    // resolved: it gives the target back at the first livelock, the auction gives it to
    // robot 1, which rescues it
    let on = door_that_keeps_changing(DeadlockRule::Reassign, 3.0);
    assert!(on.success, "{:?}", on.events);
    assert_eq!(on.livelocks.len(), 1);
    let l = &on.livelocks[0];
    assert!(l.reassigned && l.robot == 0 && l.target == 0);
    assert_eq!(on.targets[0].rescued_by, Some(1));
    assert!(on
        .events
        .iter()
        .any(|e| matches!(e.kind, EventKind::Livelock { .. }) && e.robot == Some(0)));
    // a door that opens and shuts slowly enough lets it through: no livelock
    let slow = door_that_keeps_changing(DeadlockRule::Reassign, 40.0);
    assert!(slow.success && slow.livelocks.is_empty(), "{:?}", slow.livelocks);
    assert_eq!(slow.targets[0].rescued_by, Some(0));
}

/// A one-cell corridor along y = 2: robot 0 at its west end is sent to a target at its
/// east end, `idle` robots with no route of their own stand in a queue between them. The
/// fields are stepped by a compute budget, so the idle robots are inhibitory inputs of
/// the target's field and keep its activity from robot 0.
fn idle_robots_in_a_corridor(rule: DeadlockRule, idle: usize) -> flbbinn_core::sim::Outcome {
    let mut g = walled(20, 5);
    for x in 1..19 {
        g.set_blocked((x, 1), true);
        g.set_blocked((x, 3), true);
    }
    let mut robots = vec![robot(2.5, 2.5)];
    robots.extend((0..idle).map(|k| robot(10.5 + k as f64, 2.5)));
    let mut routes = vec![vec![0]];
    routes.extend((0..idle).map(|_| vec![]));
    let cfg = SimConfig {
        deadlocks: rule,
        ..with(Allocation::Routes(routes))
    };
    assert!(matches!(cfg.time.compute, ComputeModel::UpdatesPerSecond(_)));
    run(&Problem::new(&g, &robots, &[(16.5, 2.5)], &cfg), None, |_| true)
        .unwrap()
        .0
}

#[test]
fn a_robot_that_holds_the_activity_back_under_a_compute_budget_is_waited_on() {
    for idle in [1, 2] {
        // reported only: robot 0 sees no activity and waits on robot 1 (the first of the
        // queue) to the time limit
        let off = idle_robots_in_a_corridor(DeadlockRule::Off, idle);
        assert!(!off.success);
        let d = &off.deadlocks[0];
        assert_eq!(d.kind, DeadlockKind::StandingStill, "{idle}");
        assert_eq!(d.robots[..2], [0, 1], "{idle}");
        assert!(off.longest_wait_s > 100.0, "{}", off.longest_wait_s);
        // no activity ever reached robot 0, so it never stalled
        assert_eq!(off.robots[0].stalls, 0);
        assert!(off.robots[0].path_length_m < 0.5);
        // resolved: robot 0 gives the target back and the auction gives it to an idle robot
        let on = idle_robots_in_a_corridor(DeadlockRule::Reassign, idle);
        assert!(on.success, "{idle}: {:?}", on.events);
        assert_eq!(on.deadlocks[0].resolution, Some(Resolution::Reassigned));
        assert_ne!(on.targets[0].rescued_by, Some(0));
        assert!(on.longest_wait_s < 2.0, "{}", on.longest_wait_s);
    }
}
