//! The time-stepped multi-robot rescue simulation with plain (field-climbing) BINN.
//!
//! Each control period of `control_period_s`:
//! 1. every target's field (one per unrescued target, excitatory input at that target
//!    only; the robots other than the one pursuing it are inhibitory inputs) advances
//!    by one period of neural time in as many synchronous updates as the compute
//!    model allows (a fixed update rate, or a budget of neuron-updates per second
//!    shared by all fields, so a bigger map updates less often);
//! 2. unassigned targets are assigned by comparing activity, equations (9)-(11);
//! 3. each robot moves at most `speed * period` toward its command neuron (12) in the
//!    field of the target it pursues, waits when no allowed neighbour beats its cell,
//!    and reports a stall when it has waited with positive activity for
//!    `stall_timeout_s` (its target is then given back for reassignment);
//! 4. the independent collision checker measures every motion against the original
//!    grid and against every other robot.

pub mod collision;

use std::time::Instant;

use crate::assign;
use crate::error::{check_range, Error, Result};
use crate::features::FeatureSet;
use crate::field::{Field, FieldParams};
use crate::grid::{Cell, Grid};
use crate::search::dijkstra;
use collision::{motion_distance, obstacle_distance, segment_segment, Motion, P2};

/// A robot: omnidirectional point with a disc footprint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotSpec {
    pub start_m: P2,
    pub speed_mps: f64,
    pub radius_m: f64,
    /// When set, the robot breaks down at this time: it stops where it is (an
    /// obstacle to the others) and its targets are assigned again.
    pub fail_at_s: Option<f64>,
}

/// How many field updates fit in a control period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ComputeModel {
    /// A fixed number of synchronous updates per second of every field.
    UpdatesPerSecond(f64),
    /// A budget of neuron-updates per second shared by all fields.
    NeuronUpdatesPerSecond(f64),
}

/// The time model of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeModel {
    pub control_period_s: f64,
    pub compute: ComputeModel,
    pub max_time_s: f64,
}

impl Default for TimeModel {
    fn default() -> Self {
        Self {
            control_period_s: 0.1,
            compute: ComputeModel::UpdatesPerSecond(20.0),
            max_time_s: 600.0,
        }
    }
}

/// Everything a run needs besides the map, robots and targets.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimConfig {
    pub field: FieldParams,
    pub time: TimeModel,
    /// Waiting this long with positive activity and no better neighbour is a stall.
    pub stall_timeout_s: f64,
    /// Extra gap kept between robot footprints when choosing a move (m).
    pub robot_margin_m: f64,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            field: FieldParams::default(),
            time: TimeModel::default(),
            stall_timeout_s: 5.0,
            robot_margin_m: 0.05,
        }
    }
}

impl SimConfig {
    pub fn validate(&self) -> Result<()> {
        self.field.validate()?;
        check_range("control_period_s", self.time.control_period_s, 1e-4, 60.0)?;
        check_range("max_time_s", self.time.max_time_s, 0.0, 1e7)?;
        match self.time.compute {
            ComputeModel::UpdatesPerSecond(r) => check_range("updates_per_s", r, 1e-6, 1e6)?,
            ComputeModel::NeuronUpdatesPerSecond(r) => check_range("neuron_updates_per_s", r, 1.0, 1e13)?,
        }
        check_range("stall_timeout_s", self.stall_timeout_s, 0.0, 1e6)?;
        check_range("robot_margin_m", self.robot_margin_m, 0.0, 1e3)?;
        Ok(())
    }
}

/// What happened during a run.
#[derive(Debug, Clone, PartialEq)]
pub enum EventKind {
    Assigned,
    Pursue,
    Rescued,
    Stall,
    Failure,
    Collision,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Event {
    pub time_s: f64,
    pub kind: EventKind,
    pub robot: Option<usize>,
    pub target: Option<usize>,
    pub detail: String,
}

#[derive(Debug, Clone, PartialEq)]
pub struct RobotOutcome {
    /// (t s, x m, y m), one sample per control period.
    pub trajectory: Vec<(f64, f64, f64)>,
    /// (target index, time s) in rescue order.
    pub rescued: Vec<(usize, f64)>,
    pub path_length_m: f64,
    /// Time of this robot's last rescue (0 when it rescued none).
    pub mission_time_s: f64,
    /// Time this robot stood still while targets remained.
    pub idle_time_s: f64,
    pub stalls: usize,
    /// When the robot broke down, if it did.
    pub failed_at_s: Option<f64>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct TargetOutcome {
    pub position_m: P2,
    pub rescued_by: Option<usize>,
    pub time_s: Option<f64>,
    /// The robot the activity comparison first gave this target to.
    pub first_assigned_to: Option<usize>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Collision {
    pub time_s: f64,
    pub robot: usize,
    /// The other robot, or `None` for an obstacle.
    pub other: Option<usize>,
    pub distance_m: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    pub robots: Vec<RobotOutcome>,
    pub targets: Vec<TargetOutcome>,
    pub collisions: Vec<Collision>,
    pub events: Vec<Event>,
    /// Every target rescued and no collision.
    pub success: bool,
    pub end_time_s: f64,
    /// Smallest gap between a robot's footprint and an obstacle or the map border (m).
    pub min_clearance_m: f64,
    /// Neurons of one field (the whole grid) and the number of fields used.
    pub neurons: usize,
    pub fields: usize,
    pub neuron_updates: u64,
    pub compute_time_s: f64,
    /// Path distance (m) from robot i's start to target c: `distance_m[c][i]`.
    pub distance_m: Vec<Vec<f64>>,
    pub optimal_assignment: Vec<Option<usize>>,
    pub optimal_cost_m: f64,
    /// Cost on the same matrix of the activity comparison's first assignment.
    pub activity_cost_m: f64,
}

/// Progress reported once a period; return `false` to cancel the run.
#[derive(Debug, Clone, Copy)]
pub struct Progress {
    pub time_s: f64,
    pub max_time_s: f64,
    pub rescued: usize,
    pub targets: usize,
}

struct RobotState {
    pos: P2,
    waypoint: Option<Cell>,
    pursuit: Option<usize>,
    waited_s: f64,
    out: RobotOutcome,
}

/// Feature learning during a run: every cell a robot enters is offered to `set`, whose
/// checks read `landscape` (see [`crate::features::safety_field`]), on the same grid as
/// the run's planning grid.
pub struct Learning<'a> {
    pub set: &'a mut FeatureSet,
    pub landscape: &'a Field,
    /// (time s, R_rep, feature neurons) after every period in which the set changed.
    pub history: Vec<(f64, f64, usize)>,
}

/// Validates a problem and runs it to the end (all rescued, or `max_time_s`).
pub fn run(
    grid: &Grid,
    robots: &[RobotSpec],
    targets: &[P2],
    config: &SimConfig,
    progress: impl FnMut(&Progress) -> bool,
) -> Result<Outcome> {
    run_learning(grid, robots, targets, config, None, progress)
}

/// [`run`], learning feature neurons from the robots' poses as they go.
pub fn run_learning(
    grid: &Grid,
    robots: &[RobotSpec],
    targets: &[P2],
    config: &SimConfig,
    mut learning: Option<&mut Learning<'_>>,
    mut progress: impl FnMut(&Progress) -> bool,
) -> Result<Outcome> {
    config.validate()?;
    if robots.is_empty() {
        return Err(Error::InvalidScenario("no robots".into()));
    }
    let mut max_r: f64 = 0.0;
    for (i, r) in robots.iter().enumerate() {
        check_range("speed_mps", r.speed_mps, 1e-6, 1e3)?;
        check_range("radius_m", r.radius_m, 0.0, 1e3)?;
        if let Some(f) = r.fail_at_s {
            check_range("fail_at_s", f, 0.0, 1e9)
                .map_err(|_| Error::InvalidScenario(format!("robots[{i}].fail_at_s = {f} must be a time >= 0")))?;
        }
        max_r = max_r.max(r.radius_m);
    }
    // One consistent inflation for the robot footprint: the field and the moves use it.
    let plan = grid.inflated(max_r);
    if let Some(l) = &learning {
        if (l.set.width(), l.set.height()) != (plan.width(), plan.height())
            || (l.landscape.width(), l.landscape.height()) != (plan.width(), plan.height())
        {
            return Err(Error::InvalidScenario(
                "the feature set and its landscape must have the map's size".into(),
            ));
        }
    }
    let mut headings: Vec<Option<f64>> = vec![None; robots.len()];
    let mut target_cells = Vec::with_capacity(targets.len());
    for (c, &t) in targets.iter().enumerate() {
        let cell = plan.world_to_cell(&format!("targets[{c}]"), t)?;
        if plan.is_blocked(cell) {
            return Err(Error::Occupied {
                what: format!("targets[{c}]"),
                x: cell.0,
                y: cell.1,
            });
        }
        target_cells.push(cell);
    }
    let mut start_cells = Vec::with_capacity(robots.len());
    for (i, r) in robots.iter().enumerate() {
        let cell = plan.world_to_cell(&format!("robots[{i}].start"), r.start_m)?;
        if plan.is_blocked(cell) {
            return Err(Error::Occupied {
                what: format!("robots[{i}].start"),
                x: cell.0,
                y: cell.1,
            });
        }
        start_cells.push(cell);
    }
    // Reachability and path distances, once, before anything runs.
    let res = grid.resolution_m();
    let mut distance_m = Vec::with_capacity(targets.len());
    for (c, &tc) in target_cells.iter().enumerate() {
        let d = dijkstra::distances(&plan, &[tc]);
        let row: Vec<f64> = start_cells.iter().map(|&s| d[plan.index(s)] * res).collect();
        if row.iter().all(|v| !v.is_finite()) {
            return Err(Error::Unreachable {
                index: c,
                x: tc.0,
                y: tc.1,
            });
        }
        distance_m.push(row);
    }
    let (optimal_assignment, optimal_cost_m) = assign::optimal(&distance_m);

    let mut fields = Vec::with_capacity(targets.len());
    for &tc in &target_cells {
        let mut f = Field::new(&plan, config.field)?;
        f.set_targets(&[tc])?;
        fields.push(f);
    }
    let mut states: Vec<RobotState> = robots
        .iter()
        .zip(&start_cells)
        .map(|(r, &c)| {
            let centre = plan.cell_center(c);
            RobotState {
                pos: r.start_m,
                waypoint: (centre != r.start_m).then_some(c),
                pursuit: None,
                waited_s: 0.0,
                out: RobotOutcome {
                    trajectory: vec![(0.0, r.start_m.0, r.start_m.1)],
                    rescued: Vec::new(),
                    path_length_m: 0.0,
                    mission_time_s: 0.0,
                    idle_time_s: 0.0,
                    stalls: 0,
                    failed_at_s: None,
                },
            }
        })
        .collect();
    let q = targets.len();
    let mut outcome_targets: Vec<TargetOutcome> = targets
        .iter()
        .map(|&p| TargetOutcome {
            position_m: p,
            rescued_by: None,
            time_s: None,
            first_assigned_to: None,
        })
        .collect();
    let mut assigned: Vec<Option<usize>> = vec![None; q];
    let mut banned = vec![vec![false; robots.len()]; q];
    let mut events = Vec::new();
    let mut collisions = Vec::new();
    let mut min_clearance = f64::INFINITY;
    let mut neuron_updates = 0u64;
    let mut compute_time = 0.0;
    let mut update_acc = 0.0;
    let mut last_update_t = 0.0;
    let dt = config.time.control_period_s;
    let neurons = plan.len();
    let mut t = 0.0;
    let mut periods: u64 = 0;
    let mut rescued_count = 0;

    // A robot starting on a target rescues it at once.
    rescue_at(
        &plan,
        &target_cells,
        &mut states,
        &mut outcome_targets,
        &mut events,
        &mut rescued_count,
        0.0,
    );

    while rescued_count < q && t < config.time.max_time_s - 1e-9 {
        let period_end = (periods + 1) as f64 * dt;
        // Breakdowns: the robot stops for good and gives its targets back.
        for i in 0..robots.len() {
            if states[i].out.failed_at_s.is_none() && robots[i].fail_at_s.is_some_and(|f| f <= t + 1e-9) {
                states[i].out.failed_at_s = Some(t);
                states[i].pursuit = None;
                states[i].waypoint = None;
                for a in assigned.iter_mut() {
                    if *a == Some(i) {
                        *a = None;
                    }
                }
                events.push(Event {
                    time_s: t,
                    kind: EventKind::Failure,
                    robot: Some(i),
                    target: None,
                    detail: "robot broke down; its targets are reassigned".into(),
                });
            }
        }
        let clock = Instant::now();
        // 1. Field inputs and compute.
        let active: Vec<usize> = (0..q).filter(|&c| outcome_targets[c].rescued_by.is_none()).collect();
        let rate = match config.time.compute {
            ComputeModel::UpdatesPerSecond(r) => r,
            ComputeModel::NeuronUpdatesPerSecond(b) => b / (neurons * active.len().max(1)) as f64,
        };
        update_acc += rate * dt;
        let n = update_acc.floor() as usize;
        update_acc -= n as f64;
        for &c in &active {
            let pursuer = states.iter().position(|s| s.pursuit == Some(c));
            let others: Vec<Cell> = states
                .iter()
                .enumerate()
                .filter(|(i, _)| Some(*i) != pursuer && pursuer.is_some())
                .filter_map(|(_, s)| plan.world_to_cell("robot", s.pos).ok())
                .collect();
            fields[c].set_inhibitory(&others)?;
            if n > 0 {
                fields[c].advance(period_end - last_update_t, n)?;
            }
        }
        if n > 0 {
            neuron_updates += (n * neurons * active.len()) as u64;
            last_update_t = period_end;
        }
        // 2. Assignment of the targets nobody holds, by comparing activity.
        let robot_cells: Vec<Cell> = states
            .iter()
            .map(|s| plan.world_to_cell_i(s.pos))
            .map(|(x, y)| (x as usize, y as usize))
            .collect();
        let open: Vec<usize> = active.iter().copied().filter(|&c| assigned[c].is_none()).collect();
        if !open.is_empty() {
            let act: Vec<Vec<_>> = open
                .iter()
                .map(|&c| {
                    (0..robots.len())
                        .map(|i| {
                            (!banned[c][i] && states[i].out.failed_at_s.is_none())
                                .then(|| fields[c].key(robot_cells[i]))
                        })
                        .collect()
                })
                .collect();
            for (&c, a) in open.iter().zip(assign::by_activity(&act)) {
                if let Some(i) = a {
                    assigned[c] = Some(i);
                    if outcome_targets[c].first_assigned_to.is_none() {
                        outcome_targets[c].first_assigned_to = Some(i);
                    }
                    events.push(Event {
                        time_s: t,
                        kind: EventKind::Assigned,
                        robot: Some(i),
                        target: Some(c),
                        detail: String::new(),
                    });
                }
            }
        }
        compute_time += clock.elapsed().as_secs_f64();

        // 3. Motion (and learning from the poses).
        let mut learned = false;
        let mut motions: Vec<Motion> = Vec::with_capacity(robots.len());
        let mut reassign = false;
        for i in 0..robots.len() {
            let spec = robots[i];
            let mut budget = spec.speed_mps * dt;
            let full = budget;
            let mut motion: Motion = vec![(t, states[i].pos.0, states[i].pos.1)];
            let mut waiting_with_activity = false;
            let failed = states[i].out.failed_at_s.is_some();
            loop {
                if failed {
                    break;
                }
                if states[i].waypoint.is_none() {
                    let cell = robot_cells_now(&plan, states[i].pos);
                    if states[i].pursuit.is_none() {
                        // take its assigned targets one by one: highest activity first
                        let best = (0..q)
                            .filter(|&c| assigned[c] == Some(i) && outcome_targets[c].rescued_by.is_none())
                            .max_by_key(|&c| fields[c].key(cell));
                        if let Some(c) = best {
                            states[i].pursuit = Some(c);
                            states[i].waited_s = 0.0;
                            events.push(Event {
                                time_s: t,
                                kind: EventKind::Pursue,
                                robot: Some(i),
                                target: Some(c),
                                detail: String::new(),
                            });
                        }
                    }
                    let Some(c) = states[i].pursuit else { break };
                    let here = plan.cell_center(cell);
                    let others: Vec<(P2, P2, f64)> = states
                        .iter()
                        .enumerate()
                        .filter(|(j, _)| *j != i)
                        .map(|(j, s)| {
                            (
                                s.pos,
                                s.waypoint.map(|w| plan.cell_center(w)).unwrap_or(s.pos),
                                robots[j].radius_m,
                            )
                        })
                        .collect();
                    let margin = config.robot_margin_m;
                    let cmd = fields[c].command_neuron(cell, |n, dx, dy| {
                        if !plan.step_allowed(cell, dx, dy) {
                            return false;
                        }
                        let to = plan.cell_center(n);
                        others
                            .iter()
                            .all(|&(p, w, r)| segment_segment(here, to, p, w) >= spec.radius_m + r + margin)
                    });
                    match cmd {
                        Some(n) => {
                            states[i].waypoint = Some(n);
                            states[i].waited_s = 0.0;
                            let theta = (n.1 as f64 - cell.1 as f64).atan2(n.0 as f64 - cell.0 as f64);
                            if let (Some(l), Some(prev)) = (learning.as_deref_mut(), headings[i]) {
                                let o = l.set.offer(l.landscape, cell, prev, theta);
                                learned |= o.added || o.replaced || o.removed > 0;
                            }
                            headings[i] = Some(theta);
                        }
                        None => {
                            waiting_with_activity = fields[c].key(cell).ln_positive().is_some();
                            break;
                        }
                    }
                }
                let w = plan.cell_center(states[i].waypoint.unwrap());
                let p = states[i].pos;
                let d = ((w.0 - p.0).powi(2) + (w.1 - p.1).powi(2)).sqrt();
                if d <= budget {
                    states[i].pos = w;
                    states[i].waypoint = None;
                    budget -= d;
                    let tt = t + (full - budget) / spec.speed_mps;
                    motion.push((tt, w.0, w.1));
                    let before = rescued_count;
                    rescue_at(
                        &plan,
                        &target_cells,
                        &mut states,
                        &mut outcome_targets,
                        &mut events,
                        &mut rescued_count,
                        tt,
                    );
                    if rescued_count > before {
                        reassign = true;
                    }
                    if budget <= 1e-12 {
                        break;
                    }
                } else {
                    let s = budget / d;
                    states[i].pos = (p.0 + s * (w.0 - p.0), p.1 + s * (w.1 - p.1));
                    budget = 0.0;
                    motion.push((period_end, states[i].pos.0, states[i].pos.1));
                    break;
                }
            }
            let moved = full - budget;
            states[i].out.path_length_m += moved;
            if rescued_count < q && !failed {
                states[i].out.idle_time_s += budget / spec.speed_mps;
            }
            if waiting_with_activity {
                states[i].waited_s += dt;
                if states[i].waited_s >= config.stall_timeout_s {
                    let c = states[i].pursuit.take().unwrap();
                    assigned[c] = None;
                    banned[c][i] = true;
                    states[i].out.stalls += 1;
                    states[i].waited_s = 0.0;
                    let cell = robot_cells_now(&plan, states[i].pos);
                    events.push(Event {
                        time_s: period_end,
                        kind: EventKind::Stall,
                        robot: Some(i),
                        target: Some(c),
                        detail: format!("no neighbour of cell ({}, {}) has higher activity", cell.0, cell.1),
                    });
                }
            }
            if motion.last().map(|m| m.0) != Some(period_end) {
                motion.push((period_end, states[i].pos.0, states[i].pos.1));
            }
            motions.push(motion);
        }
        if reassign {
            // A rescue changes who is nearest: targets nobody pursues are compared again.
            for c in 0..q {
                if !states.iter().any(|s| s.pursuit == Some(c)) {
                    assigned[c] = None;
                }
                banned[c].iter_mut().for_each(|b| *b = false);
            }
        }

        // 4. The independent collision check.
        for (i, m) in motions.iter().enumerate() {
            let r = robots[i].radius_m;
            for w in m.windows(2) {
                let d = obstacle_distance(grid, (w[0].1, w[0].2), (w[1].1, w[1].2), r + 2.0 * res);
                min_clearance = min_clearance.min(d - r);
                if d < r - 1e-9 || (r == 0.0 && d == 0.0) {
                    collisions.push(Collision {
                        time_s: w[1].0,
                        robot: i,
                        other: None,
                        distance_m: d,
                    });
                    events.push(Event {
                        time_s: w[1].0,
                        kind: EventKind::Collision,
                        robot: Some(i),
                        target: None,
                        detail: format!("{d:.3} m from an obstacle"),
                    });
                }
            }
            for j in (i + 1)..motions.len() {
                let d = motion_distance(m, &motions[j]);
                if d < r + robots[j].radius_m - 1e-9 {
                    collisions.push(Collision {
                        time_s: period_end,
                        robot: i,
                        other: Some(j),
                        distance_m: d,
                    });
                    events.push(Event {
                        time_s: period_end,
                        kind: EventKind::Collision,
                        robot: Some(i),
                        target: None,
                        detail: format!("{d:.3} m from robot {j}"),
                    });
                }
            }
        }
        periods += 1;
        t = periods as f64 * dt;
        if let Some(l) = learning.as_deref_mut() {
            if learned {
                let r = l.set.representativeness(l.landscape);
                l.history.push((t, r, l.set.len()));
            }
        }
        for s in states.iter_mut() {
            s.out.trajectory.push((t, s.pos.0, s.pos.1));
        }
        if !progress(&Progress {
            time_s: t,
            max_time_s: config.time.max_time_s,
            rescued: rescued_count,
            targets: q,
        }) {
            return Err(Error::Cancelled);
        }
    }

    let activity_cost_m = outcome_targets
        .iter()
        .enumerate()
        .filter_map(|(c, o)| o.first_assigned_to.map(|i| distance_m[c][i]))
        .fold(0.0, |a, b| a + b); // not sum(): an empty f64 sum is -0.0
    let success = rescued_count == q && collisions.is_empty();
    Ok(Outcome {
        robots: states.into_iter().map(|s| s.out).collect(),
        targets: outcome_targets,
        collisions,
        events,
        success,
        end_time_s: t,
        min_clearance_m: min_clearance,
        neurons,
        fields: q,
        neuron_updates,
        compute_time_s: compute_time,
        distance_m,
        optimal_assignment,
        optimal_cost_m,
        activity_cost_m,
    })
}

fn robot_cells_now(plan: &Grid, p: P2) -> Cell {
    let (x, y) = plan.world_to_cell_i(p);
    (x as usize, y as usize)
}

/// Rescues every unrescued target whose cell centre a robot stands on.
fn rescue_at(
    plan: &Grid,
    target_cells: &[Cell],
    states: &mut [RobotState],
    targets: &mut [TargetOutcome],
    events: &mut Vec<Event>,
    count: &mut usize,
    t: f64,
) {
    for (i, s) in states.iter_mut().enumerate() {
        if s.waypoint.is_some() {
            continue;
        }
        let cell = robot_cells_now(plan, s.pos);
        if plan.cell_center(cell) != s.pos {
            continue;
        }
        for (c, &tc) in target_cells.iter().enumerate() {
            if tc == cell && targets[c].rescued_by.is_none() {
                targets[c].rescued_by = Some(i);
                targets[c].time_s = Some(t);
                s.out.rescued.push((c, t));
                s.out.mission_time_s = t;
                *count += 1;
                if s.pursuit == Some(c) || s.pursuit.is_none_or(|p| targets[p].rescued_by.is_some()) {
                    s.pursuit = None;
                }
                events.push(Event {
                    time_s: t,
                    kind: EventKind::Rescued,
                    robot: Some(i),
                    target: Some(c),
                    detail: String::new(),
                });
            }
        }
    }
}
