//! The time-stepped multi-robot rescue simulation: robots climb the BINN field, or
//! follow FLBBINN polylines planned over a feature set and fall back to BINN.
//!
//! Each control period of `control_period_s`:
//! 1. every target's field (one per unrescued target, excitatory input at that target
//!    only; the robots other than the one pursuing it are inhibitory inputs) advances
//!    by one period of neural time in as many synchronous updates as the compute
//!    model allows (a fixed update rate, or a budget of neuron-updates per second
//!    shared by all fields, so a bigger map updates less often);
//! 2. unassigned targets are assigned by comparing activity, equations (9)-(11) (when
//!    robots plan over a feature set, by comparing their plan lengths, the activity
//!    deciding only where no robot has a plan);
//! 3. each robot moves at most `speed * period` toward its command neuron (12) in the
//!    field of the target it pursues, waits when no allowed neighbour beats its cell,
//!    and reports a stall when it has waited with positive activity for
//!    `stall_timeout_s` (its target is then given back for reassignment). With
//!    [`Features::plan`] a robot instead plans a polyline over the feature set
//!    (Algorithm 3) and follows it; it plans again when a segment ahead is no longer
//!    clear in the landscape, and climbs the field (BINN) when the feature graph has
//!    no path;
//! 4. the independent collision checker measures every motion against the original
//!    grid and against every other robot.

pub mod collision;
pub mod dynamic;

use std::time::Instant;

use crate::assign;
use crate::error::{check_range, Error, Result};
use crate::features::FeatureSet;
use crate::plan::{Plan, PlanFailure, PlanIndex};
use crate::field::{Field, FieldParams};
use crate::grid::{Cell, Grid};
use crate::search::dijkstra;
use crate::visibility::segment_clear;
use collision::{motion_distance, obstacle_distance, segment_segment, Motion, P2};
pub use dynamic::{Door, Dynamics, MovingDisc, Sudden, Trigger, WorldState};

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
    /// Every field is solved to its steady state (targets and obstacles as inputs) before
    /// the robots move, and stays there: converged BINN, for static worlds and for
    /// learning runs on large maps where propagating activity would dominate the run.
    /// Robots keep clear of each other through the move check alone. Each solve runs
    /// until no neuron changes by more than `tolerance` (relative) in a sweep
    /// ([`Field::solve_steady`]); [`ComputeModel::STEADY_TOLERANCE`] by default.
    Steady { tolerance: f64 },
}

impl ComputeModel {
    /// The steady solves' default tolerance.
    pub const STEADY_TOLERANCE: f64 = 1e-12;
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
            ComputeModel::Steady { tolerance } => check_range("steady_tolerance", tolerance, 1e-15, 1e-2)?,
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
    /// A robot planned a polyline over the feature set.
    Plan,
    /// The feature graph had no path (or the plan kept failing): the robot climbs the field.
    Fallback,
    /// The world changed: a sudden obstacle appeared, a door opened or closed, or a
    /// moving obstacle started or stopped.
    World,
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
    /// The neighbour cell a BINN step is heading for.
    waypoint: Option<Cell>,
    pursuit: Option<usize>,
    waited_s: f64,
    /// FLBBINN: the rest of the polyline (world points, cell centres) and the target it
    /// was planned for; `binn` once the feature graph failed for the current pursuit.
    route: std::collections::VecDeque<P2>,
    route_for: Option<usize>,
    binn: bool,
    heading: Option<f64>,
    out: RobotOutcome,
}

/// A feature set used during a run, on the run's planning grid, with its checks reading
/// `landscape` (see [`crate::features::safety_field`]). With `learn`, every cell a robot
/// enters on a BINN step is offered to the set (Algorithm 2); with `plan`, robots follow
/// polylines planned over it (Algorithm 3).
pub struct Features<'a> {
    pub set: &'a mut FeatureSet,
    /// The planning index of `set` (its owner's, so that what a run builds serves the
    /// plans after it).
    pub index: &'a mut PlanIndex,
    /// Follows the changing obstacles of a run (and is left as the world ended).
    pub landscape: &'a mut Field,
    pub learn: bool,
    pub plan: bool,
    /// (time s, R_rep, feature neurons) after every period in which the set changed.
    pub history: Vec<(f64, f64, usize)>,
    /// (time s, neuron id, its cell) when a feature neuron appeared, (time s, id, `None`)
    /// when it went: the set's story over the run, for figures and animations.
    pub changes: Vec<(f64, usize, Option<Cell>)>,
    /// The live neurons as last recorded in `changes`.
    pub recorded: std::collections::BTreeMap<usize, Cell>,
}

impl<'a> Features<'a> {
    /// Learning only: the robots climb the field and the set learns from their poses.
    pub fn learning(set: &'a mut FeatureSet, index: &'a mut PlanIndex, landscape: &'a mut Field) -> Self {
        Self {
            set,
            index,
            landscape,
            learn: true,
            plan: false,
            history: Vec::new(),
            changes: Vec::new(),
            recorded: Default::default(),
        }
    }

    /// Planning only: the robots follow feature-matrix plans; the set stays as it is.
    pub fn planning(set: &'a mut FeatureSet, index: &'a mut PlanIndex, landscape: &'a mut Field) -> Self {
        Self {
            set,
            index,
            landscape,
            learn: false,
            plan: true,
            history: Vec::new(),
            changes: Vec::new(),
            recorded: Default::default(),
        }
    }

    /// Algorithm 3 over the set, from `start` to `goal` (cells of the planning grid).
    fn plan(&mut self, start: Cell, goal: Cell) -> std::result::Result<Plan, PlanFailure> {
        crate::plan::plan(self.set, self.index, self.landscape, start, goal)
    }

    /// Records the set's changes since the last call at time `t`, and its R_rep.
    fn record(&mut self, t: f64) {
        let now: std::collections::BTreeMap<usize, Cell> = self.set.neurons().into_iter().collect();
        for (&id, &c) in &self.recorded {
            if now.get(&id) != Some(&c) {
                self.changes.push((t, id, None));
            }
        }
        for (&id, &c) in &now {
            if self.recorded.get(&id) != Some(&c) {
                self.changes.push((t, id, Some(c)));
            }
        }
        self.recorded = now;
        let r = self.set.representativeness(self.landscape);
        self.history.push((t, r, self.set.len()));
    }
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

/// [`run`] with a feature set: learning from the robots' poses, planning over it, or both.
pub fn run_learning(
    grid: &Grid,
    robots: &[RobotSpec],
    targets: &[P2],
    config: &SimConfig,
    features: Option<&mut Features<'_>>,
    progress: impl FnMut(&Progress) -> bool,
) -> Result<Outcome> {
    run_dynamic(grid, &Dynamics::default(), robots, targets, config, features, progress)
}

/// [`run_learning`] in a changing world: `grid` holds the static obstacles and
/// `dynamics` the moving discs, sudden obstacles and doors. Every period the world is
/// brought to the current time and only what changed is passed on: the planning grid
/// (re-inflated around the changed cells), every field's inputs, the safety landscape
/// (settled in a window around the change) and the feature set
/// ([`FeatureSet::world_changed`]); robots whose next cell or polyline is no longer
/// clear choose again, and targets nobody pursues are assigned again.
pub fn run_dynamic(
    grid: &Grid,
    dynamics: &Dynamics,
    robots: &[RobotSpec],
    targets: &[P2],
    config: &SimConfig,
    features: Option<&mut Features<'_>>,
    mut progress: impl FnMut(&Progress) -> bool,
) -> Result<Outcome> {
    let mut m = Mission::new(grid, dynamics, robots, targets, config, features)?;
    while m.rescued_count < m.target_cells.len() && m.t < config.time.max_time_s - 1e-9 {
        m.step()?;
        if !progress(&Progress {
            time_s: m.t,
            max_time_s: config.time.max_time_s,
            rescued: m.rescued_count,
            targets: m.target_cells.len(),
        }) {
            return Err(Error::Cancelled);
        }
    }
    Ok(m.finish())
}

/// One run in progress: the world, the fields, the robots and what has been recorded.
struct Mission<'r, 'f, 'a> {
    /// The static obstacles.
    grid: &'r Grid,
    dynamics: &'r Dynamics,
    /// Static and changing obstacles as they are now: the collision checker reads it.
    world: Grid,
    /// Static obstacles and the cells moving discs sweep in the next lookahead: `plan`
    /// is this inflated.
    plan_src: Grid,
    /// `plan_src` inflated by the largest robot radius: fields and moves use it.
    plan: Grid,
    max_r: f64,
    /// Which sudden obstacles have appeared and which doors are open.
    state: WorldState,
    /// Sudden obstacles whose trigger fired but that wait for a robot to move away.
    pending: Vec<bool>,
    cover: Cover,
    /// Disc motion last period, to report its changes.
    discs_moving: Vec<bool>,
    robots: &'r [RobotSpec],
    config: &'r SimConfig,
    features: Option<&'f mut Features<'a>>,
    target_cells: Vec<Cell>,
    fields: Vec<Field>,
    states: Vec<RobotState>,
    targets: Vec<TargetOutcome>,
    assigned: Vec<Option<usize>>,
    banned: Vec<Vec<bool>>,
    events: Vec<Event>,
    collisions: Vec<Collision>,
    min_clearance: f64,
    neuron_updates: u64,
    compute_time: f64,
    update_acc: f64,
    last_update_t: f64,
    t: f64,
    periods: u64,
    rescued_count: usize,
    distance_m: Vec<Vec<f64>>,
    optimal_assignment: Vec<Option<usize>>,
    optimal_cost_m: f64,
}

impl<'r, 'f, 'a> Mission<'r, 'f, 'a> {
    fn new(
        grid: &'r Grid,
        dynamics: &'r Dynamics,
        robots: &'r [RobotSpec],
        targets: &[P2],
        config: &'r SimConfig,
        features: Option<&'f mut Features<'a>>,
    ) -> Result<Self> {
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
        dynamics.validate(grid)?;
        // One consistent inflation for the robot footprint: the field and the moves use it.
        let mut plan = grid.inflated(max_r);
        if let Some(l) = &features {
            if (l.set.width(), l.set.height()) != (plan.width(), plan.height())
                || (l.landscape.width(), l.landscape.height()) != (plan.width(), plan.height())
            {
                return Err(Error::InvalidScenario(
                    "the feature set and its landscape must have the map's size".into(),
                ));
            }
        }
        let mut target_cells = Vec::with_capacity(targets.len());
        for (c, &t) in targets.iter().enumerate() {
            target_cells.push(free_cell(&plan, &format!("targets[{c}]"), t)?);
        }
        let mut start_cells = Vec::with_capacity(robots.len());
        for (i, r) in robots.iter().enumerate() {
            start_cells.push(free_cell(&plan, &format!("robots[{i}].start"), r.start_m)?);
        }
        // The changing obstacles as they are at the start.
        let mut world = grid.clone();
        let mut plan_src = grid.clone();
        let state = WorldState {
            appeared: dynamics
                .sudden
                .iter()
                .map(|s| Dynamics::fires(&s.trigger, 0.0, (f64::NAN, f64::NAN), (f64::NAN, f64::NAN)))
                .collect(),
            doors_open: dynamics.doors.iter().map(|d| d.open_at(0.0)).collect(),
        };
        let mut cover = Cover::default();
        let (_, pc) = dynamic_cover(grid, dynamics, 0.0, &state, &mut cover, &mut world, &mut plan_src);
        plan_src.reinflate(max_r, &mut plan, &pc);
        // Reachability and path distances, once, before anything runs: in the world as it
        // is at the start, and where the changing obstacles cut a target off then, in the
        // static map (a closed door may open later).
        let res = grid.resolution_m();
        let static_plan = (!dynamics.is_empty()).then(|| grid.inflated(max_r));
        let mut distance_m = Vec::with_capacity(targets.len());
        for (c, &tc) in target_cells.iter().enumerate() {
            let d = dijkstra::distances(&plan, &[tc]);
            let mut row: Vec<f64> = start_cells.iter().map(|&s| d[plan.index(s)] * res).collect();
            if let Some(sp) = static_plan.as_ref().filter(|_| row.iter().any(|v| !v.is_finite())) {
                let d = dijkstra::distances(sp, &[tc]);
                for (v, &s) in row.iter_mut().zip(&start_cells) {
                    if !v.is_finite() {
                        *v = d[sp.index(s)] * res;
                    }
                }
            }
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

        let clock = Instant::now();
        let mut neuron_updates = 0u64;
        let mut fields = Vec::with_capacity(targets.len());
        for &tc in &target_cells {
            let mut f = Field::new(&plan, config.field)?;
            f.set_targets(&[tc])?;
            fields.push(f);
        }
        if let ComputeModel::Steady { tolerance } = config.time.compute {
            // one solve per target, independent: side by side on the cores
            neuron_updates += solve_all_steady(fields.iter_mut(), tolerance)? * plan.len() as u64;
        }
        let states = robots
            .iter()
            .zip(&start_cells)
            .map(|(r, &c)| {
                let centre = plan.cell_center(c);
                RobotState {
                    pos: r.start_m,
                    waypoint: (centre != r.start_m).then_some(c),
                    pursuit: None,
                    waited_s: 0.0,
                    route: Default::default(),
                    route_for: None,
                    binn: false,
                    heading: None,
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
        let mut m = Self {
            grid,
            dynamics,
            world,
            plan_src,
            plan,
            max_r,
            pending: vec![false; dynamics.sudden.len()],
            state,
            cover,
            discs_moving: dynamics.discs.iter().map(|d| d.moving(0.0)).collect(),
            robots,
            config,
            features,
            target_cells,
            fields,
            states,
            targets: targets
                .iter()
                .map(|&p| TargetOutcome {
                    position_m: p,
                    rescued_by: None,
                    time_s: None,
                    first_assigned_to: None,
                })
                .collect(),
            assigned: vec![None; q],
            banned: vec![vec![false; robots.len()]; q],
            events: Vec::new(),
            collisions: Vec::new(),
            min_clearance: f64::INFINITY,
            neuron_updates,
            compute_time: clock.elapsed().as_secs_f64(),
            update_acc: 0.0,
            last_update_t: 0.0,
            t: 0.0,
            periods: 0,
            rescued_count: 0,
            distance_m,
            optimal_assignment,
            optimal_cost_m,
        };
        // the landscape starts from the world as it is now (a previous run in a changing
        // world may have left it in another state)
        let stale: Vec<Cell> = match m.features.as_deref() {
            Some(l) => (0..m.plan.len())
                .map(|k| m.plan.cell_of(k))
                .filter(|&c| (l.landscape.input(c) == crate::field::kernel::INPUT_INHIBIT) != m.plan.is_blocked(c))
                .collect(),
            None => Vec::new(),
        };
        m.landscape_follows(&stale)?;
        if let Some(l) = m.features.as_deref_mut() {
            l.record(0.0);
        }
        // A robot starting on a target rescues it at once.
        m.rescue(0.0);
        Ok(m)
    }

    fn dt(&self) -> f64 {
        self.config.time.control_period_s
    }

    /// One control period.
    fn step(&mut self) -> Result<()> {
        let period_end = (self.periods + 1) as f64 * self.dt();
        self.breakdowns();
        let clock = Instant::now();
        self.advance_fields(period_end)?;
        self.assign();
        self.compute_time += clock.elapsed().as_secs_f64();
        let mut motions: Vec<Motion> = Vec::with_capacity(self.robots.len());
        let mut learned = false;
        let mut reassign = false;
        for i in 0..self.robots.len() {
            let (motion, l, r) = self.move_robot(i, period_end);
            motions.push(motion);
            learned |= l;
            reassign |= r;
        }
        if reassign {
            // A rescue changes who is nearest.
            self.reopen();
        }
        self.check(&motions, period_end);
        self.periods += 1;
        self.t = self.periods as f64 * self.dt();
        if !self.dynamics.is_empty() {
            let clock = Instant::now();
            self.world_moves(&motions)?;
            self.compute_time += clock.elapsed().as_secs_f64();
        }
        if let Some(l) = self.features.as_deref_mut() {
            if learned {
                l.record(self.t);
            }
        }
        let t = self.t;
        for s in self.states.iter_mut() {
            s.out.trajectory.push((t, s.pos.0, s.pos.1));
        }
        Ok(())
    }

    /// The changing world at the end of a period: triggers fired by this period's
    /// motions, then every obstacle brought to the current time and passed on.
    fn world_moves(&mut self, motions: &[Motion]) -> Result<()> {
        let t = self.t;
        for (k, s) in self.dynamics.sudden.iter().enumerate() {
            if self.state.appeared[k] {
                continue;
            }
            let fired = match s.trigger {
                Trigger::At(_) => Dynamics::fires(&s.trigger, t, (0.0, 0.0), (0.0, 0.0)),
                _ => motions.iter().any(|m| {
                    m.windows(2)
                        .any(|w| Dynamics::fires(&s.trigger, t, (w[0].1, w[0].2), (w[1].1, w[1].2)))
                }),
            };
            self.pending[k] |= fired;
            if self.pending[k] && !self.robot_on(&s.cells) {
                self.state.appeared[k] = true;
                self.world_event(format!("sudden obstacle {k} appeared ({} cells)", s.cells.len()));
            }
        }
        for (k, d) in self.dynamics.doors.iter().enumerate() {
            let open = d.open_at(t);
            if open != self.state.doors_open[k] && (open || !self.robot_on(&d.cells)) {
                self.state.doors_open[k] = open;
                self.world_event(format!("door {k} {}", if open { "opened" } else { "closed" }));
            }
        }
        for (k, d) in self.dynamics.discs.iter().enumerate() {
            let moving = d.moving(t);
            if moving != self.discs_moving[k] {
                self.discs_moving[k] = moving;
                let c = d.centre(t);
                let what = if moving { "started" } else { "stopped" };
                self.world_event(format!("moving obstacle {k} {what} at ({:.2}, {:.2})", c.0, c.1));
            }
        }
        let (world_changed, plan_src_changed) = dynamic_cover(
            self.grid,
            self.dynamics,
            t,
            &self.state,
            &mut self.cover,
            &mut self.world,
            &mut self.plan_src,
        );
        // a robot the world closed in on is in collision now, whatever it does next
        if !world_changed.is_empty() {
            let res = self.grid.resolution_m();
            for i in 0..self.robots.len() {
                let (r, p) = (self.robots[i].radius_m, self.states[i].pos);
                let d = obstacle_distance(&self.world, p, p, r + 2.0 * res);
                if d < r - 1e-9 || (r == 0.0 && d == 0.0) {
                    self.record_collision(t, i, None, d);
                }
            }
        }
        let changed = self.plan_src.reinflate(self.max_r, &mut self.plan, &plan_src_changed);
        if changed.is_empty() {
            return Ok(());
        }
        for f in self.fields.iter_mut() {
            for &c in &changed {
                f.set_obstacle(c, self.plan.is_blocked(c))?;
            }
        }
        if let ComputeModel::Steady { tolerance } = self.config.time.compute {
            let active = self.active();
            let fields = self
                .fields
                .iter_mut()
                .enumerate()
                .filter(|(c, _)| active.contains(c))
                .map(|(_, f)| f);
            self.neuron_updates += solve_all_steady(fields, tolerance)? * self.plan.len() as u64;
        }
        self.landscape_follows(&changed)?;
        for s in self.states.iter_mut() {
            // a robot heading for a cell that closed chooses again from where it is
            if s.waypoint.is_some_and(|w| self.plan.is_blocked(w)) {
                s.waypoint = None;
            }
        }
        // the world changed who is nearest, and a robot that stalled may have a way now
        self.reopen();
        Ok(())
    }

    /// Targets nobody pursues are compared again, and stall bans are lifted.
    fn reopen(&mut self) {
        for c in 0..self.target_cells.len() {
            if !self.states.iter().any(|s| s.pursuit == Some(c)) {
                self.assigned[c] = None;
            }
            self.banned[c].iter_mut().for_each(|b| *b = false);
        }
    }

    /// Passes changed planning cells on to the safety landscape and the feature set.
    fn landscape_follows(&mut self, changed: &[Cell]) -> Result<()> {
        let Some(l) = self.features.as_deref_mut() else {
            return Ok(());
        };
        if changed.is_empty() {
            return Ok(());
        }
        for &c in changed {
            l.landscape.set_obstacle(c, self.plan.is_blocked(c))?;
        }
        let lo = changed
            .iter()
            .fold((usize::MAX, usize::MAX), |a, c| (a.0.min(c.0), a.1.min(c.1)));
        let hi = changed.iter().fold((0, 0), |a, c| (a.0.max(c.0), a.1.max(c.1)));
        let (w, h) = (self.plan.width(), self.plan.height());
        // settle a window a few cells wider than the change, wider again while its
        // outermost cells still move (the ring's reach depends on sigma and beta)
        let mut margin = 4usize;
        let (lo, hi) = loop {
            let a = (lo.0.saturating_sub(margin), lo.1.saturating_sub(margin));
            let b = ((hi.0 + margin).min(w - 1), (hi.1 + margin).min(h - 1));
            let border: Vec<Cell> = (a.1..=b.1)
                .flat_map(|y| (a.0..=b.0).map(move |x| (x, y)))
                .filter(|&(x, y)| x == a.0 || x == b.0 || y == a.1 || y == b.1)
                .collect();
            let before: Vec<f64> = border.iter().map(|&c| l.landscape.activity(c)).collect();
            let r = l.landscape.settle_window(a, b, 1e-12, 10_000)?;
            self.neuron_updates += (r.sweeps * (b.0 - a.0 + 1) * (b.1 - a.1 + 1)) as u64;
            let whole = a == (0, 0) && b == (w - 1, h - 1);
            let still = border
                .iter()
                .zip(&before)
                .all(|(&c, &v)| (l.landscape.activity(c) - v).abs() <= 1e-9);
            if whole || still {
                break (a, b);
            }
            margin *= 2;
        };
        let up = l.set.world_changed(l.landscape, lo, hi);
        if up.removed > 0 || up.edges_removed > 0 || up.edges_added > 0 {
            l.record(self.t);
        }
        Ok(())
    }

    /// Whether a robot's footprint (with the move margin) overlaps any of `cells`.
    fn robot_on(&self, cells: &[Cell]) -> bool {
        let res = self.grid.resolution_m();
        let o = self.grid.origin_m();
        self.states.iter().zip(self.robots).any(|(s, r)| {
            let reach = r.radius_m + self.config.robot_margin_m;
            cells.iter().any(|&(i, j)| {
                let lo = (o.0 + i as f64 * res, o.1 + j as f64 * res);
                let hi = (lo.0 + res, lo.1 + res);
                collision::segment_box(s.pos, s.pos, lo, hi) < reach
            })
        })
    }

    fn world_event(&mut self, detail: String) {
        self.events.push(Event {
            time_s: self.t,
            kind: EventKind::World,
            robot: None,
            target: None,
            detail,
        });
    }

    /// Breakdowns: the robot stops for good and gives its targets back.
    fn breakdowns(&mut self) {
        let t = self.t;
        for i in 0..self.robots.len() {
            let s = &mut self.states[i];
            if s.out.failed_at_s.is_none() && self.robots[i].fail_at_s.is_some_and(|f| f <= t + 1e-9) {
                s.out.failed_at_s = Some(t);
                s.pursuit = None;
                s.waypoint = None;
                s.route.clear();
                for a in self.assigned.iter_mut() {
                    if *a == Some(i) {
                        *a = None;
                    }
                }
                self.events.push(Event {
                    time_s: t,
                    kind: EventKind::Failure,
                    robot: Some(i),
                    target: None,
                    detail: "robot broke down; its targets are reassigned".into(),
                });
            }
        }
    }

    fn active(&self) -> Vec<usize> {
        (0..self.target_cells.len())
            .filter(|&c| self.targets[c].rescued_by.is_none())
            .collect()
    }

    /// Field inputs and compute: as many synchronous updates as the compute model allows.
    fn advance_fields(&mut self, period_end: f64) -> Result<()> {
        let active = self.active();
        let neurons = self.plan.len();
        let rate = match self.config.time.compute {
            ComputeModel::UpdatesPerSecond(r) => r,
            ComputeModel::NeuronUpdatesPerSecond(b) => b / (neurons * active.len().max(1)) as f64,
            ComputeModel::Steady { .. } => return Ok(()),
        };
        self.update_acc += rate * self.dt();
        let n = self.update_acc.floor() as usize;
        self.update_acc -= n as f64;
        for &c in &active {
            let pursuer = self.states.iter().position(|s| s.pursuit == Some(c));
            let others: Vec<Cell> = self
                .states
                .iter()
                .enumerate()
                .filter(|(i, _)| Some(*i) != pursuer && pursuer.is_some())
                .filter_map(|(_, s)| self.plan.world_to_cell("robot", s.pos).ok())
                .collect();
            self.fields[c].set_inhibitory(&others)?;
            if n > 0 {
                self.fields[c].advance(period_end - self.last_update_t, n)?;
            }
        }
        if n > 0 {
            self.neuron_updates += (n * neurons * active.len()) as u64;
            self.last_update_t = period_end;
        }
        Ok(())
    }

    /// Assignment of the targets nobody holds, by comparing activity (9)-(11).
    fn assign(&mut self) {
        let open: Vec<usize> = self
            .active()
            .into_iter()
            .filter(|&c| self.assigned[c].is_none())
            .collect();
        if open.is_empty() {
            return;
        }
        let robot_cells: Vec<Cell> = self.states.iter().map(|s| robot_cells_now(&self.plan, s.pos)).collect();
        let act: Vec<Vec<_>> = open
            .iter()
            .map(|&c| {
                (0..self.robots.len())
                    .map(|i| {
                        (!self.banned[c][i] && self.states[i].out.failed_at_s.is_none())
                            .then(|| self.fields[c].key(robot_cells[i]))
                    })
                    .collect()
            })
            .collect();
        let mut choice = assign::by_activity(&act);
        if let Some(l) = self.features.as_deref_mut().filter(|l| l.plan) {
            // FLBBINN compares feature-matrix plan lengths; the activity decides only
            // where no robot has a plan
            let clock = Instant::now();
            let lengths: Vec<Vec<Option<f64>>> = open
                .iter()
                .map(|&c| {
                    (0..self.robots.len())
                        .map(|i| {
                            if self.banned[c][i] || self.states[i].out.failed_at_s.is_some() {
                                return None;
                            }
                            l.plan(robot_cells[i], self.target_cells[c])
                                .ok()
                                .map(|p| p.length)
                        })
                        .collect()
                })
                .collect();
            self.compute_time += clock.elapsed().as_secs_f64();
            for (k, d) in assign::by_distance(&lengths).into_iter().enumerate() {
                if lengths[k].iter().any(Option::is_some) {
                    choice[k] = d;
                }
            }
        }
        for (&c, a) in open.iter().zip(choice) {
            if let Some(i) = a {
                self.assigned[c] = Some(i);
                if self.targets[c].first_assigned_to.is_none() {
                    self.targets[c].first_assigned_to = Some(i);
                }
                self.events.push(Event {
                    time_s: self.t,
                    kind: EventKind::Assigned,
                    robot: Some(i),
                    target: Some(c),
                    detail: String::new(),
                });
            }
        }
    }

    fn event(&mut self, kind: EventKind, robot: usize, target: Option<usize>, detail: String) {
        self.events.push(Event {
            time_s: self.t,
            kind,
            robot: Some(robot),
            target,
            detail,
        });
    }

    /// Where the other robots are and are heading this period: (position, next point, radius).
    fn others(&self, i: usize) -> Vec<(P2, P2, f64)> {
        self.states
            .iter()
            .enumerate()
            .filter(|(j, _)| *j != i)
            .map(|(j, s)| {
                let next = s
                    .waypoint
                    .map(|w| self.plan.cell_center(w))
                    .or_else(|| s.route.front().copied())
                    .unwrap_or(s.pos);
                (s.pos, next, self.robots[j].radius_m)
            })
            .collect()
    }

    /// Whether robot `i` may move straight from `from` to `to` without closing in on
    /// another robot's footprint (with the margin).
    fn clear_of_robots(&self, i: usize, from: P2, to: P2) -> bool {
        let r = self.robots[i].radius_m + self.config.robot_margin_m;
        self.others(i)
            .iter()
            .all(|&(p, w, rj)| segment_segment(from, to, p, w) >= r + rj)
    }

    /// Picks the next target of robot `i` when it has none: its assigned targets one by
    /// one, highest activity first (FLBBINN: shortest plan first).
    fn pursue(&mut self, i: usize, cell: Cell) {
        if self.states[i].pursuit.is_some() {
            return;
        }
        let mine = (0..self.target_cells.len())
            .filter(|&c| self.assigned[c] == Some(i) && self.targets[c].rescued_by.is_none());
        let best = match self.features.as_deref_mut().filter(|l| l.plan) {
            // FLBBINN: the nearest by plan length (no plan: last)
            // each plan once, not once per comparison
            Some(l) => mine
                .map(|c| {
                    let len = l.plan(cell, self.target_cells[c]).map_or(f64::INFINITY, |p| p.length);
                    (len, c)
                })
                .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)))
                .map(|(_, c)| c),
            None => mine.max_by_key(|&c| self.fields[c].key(cell)),
        };
        if let Some(c) = best {
            self.states[i].pursuit = Some(c);
            self.states[i].waited_s = 0.0;
            self.event(EventKind::Pursue, i, Some(c), String::new());
        }
    }

    /// FLBBINN: whether the polyline ahead of robot `i` is still clear in the landscape.
    fn route_clear(&self, i: usize) -> bool {
        let Some(l) = self.features.as_deref() else {
            return false;
        };
        let s = &self.states[i];
        let mut from = self.to_cells(s.pos);
        s.route.iter().all(|&p| {
            let to = self.to_cells(p);
            let ok = segment_clear(l.landscape, from, to);
            from = to;
            ok
        })
    }

    /// A world point in continuous cell coordinates of the planning grid.
    fn to_cells(&self, p: P2) -> (f64, f64) {
        let (o, r) = (self.plan.origin_m(), self.plan.resolution_m());
        ((p.0 - o.0) / r, (p.1 - o.1) / r)
    }

    /// FLBBINN: plans robot `i`'s polyline to target `c` over the feature set; on failure
    /// the robot climbs the field for this pursuit.
    fn plan_route(&mut self, i: usize, cell: Cell, c: usize) {
        let clock = Instant::now();
        let Some(l) = self.features.as_deref_mut() else { return };
        let result = l.plan(cell, self.target_cells[c]);
        self.compute_time += clock.elapsed().as_secs_f64();
        let s = &mut self.states[i];
        s.route.clear();
        s.route_for = Some(c);
        match result {
            Ok(p) => {
                if self.plan.cell_center(cell) != s.pos {
                    s.route.push_back(self.plan.cell_center(cell));
                }
                s.route
                    .extend(p.waypoints[1..].iter().map(|&w| self.plan.cell_center(w)));
                let detail = format!(
                    "{} segments via {} feature neurons, {:.2} m",
                    p.waypoints.len() - 1,
                    p.via.len(),
                    p.length * self.plan.resolution_m()
                );
                self.event(EventKind::Plan, i, Some(c), detail);
            }
            Err(e) => {
                s.binn = true;
                self.event(
                    EventKind::Fallback,
                    i,
                    Some(c),
                    format!("{e:?}: climbs the field instead"),
                );
            }
        }
    }

    /// Moves robot `i` through one period. Returns its motion, whether the feature set
    /// changed and whether a target was rescued.
    fn move_robot(&mut self, i: usize, period_end: f64) -> (Motion, bool, bool) {
        let spec = self.robots[i];
        let (t, dt) = (self.t, self.dt());
        let mut budget = spec.speed_mps * dt;
        let full = budget;
        let mut motion: Motion = vec![(t, self.states[i].pos.0, self.states[i].pos.1)];
        let mut waiting_with_activity = false;
        let mut learned = false;
        let mut rescued = false;
        let failed = self.states[i].out.failed_at_s.is_some();
        let planning = self.features.as_deref().is_some_and(|f| f.plan);
        let mut replans = 0;
        loop {
            if failed {
                break;
            }
            {
                // a plan belongs to one pursuit
                let s = &mut self.states[i];
                if s.route_for != s.pursuit {
                    s.route.clear();
                    s.route_for = None;
                    s.binn = false;
                }
            }
            if self.states[i].waypoint.is_none() && self.states[i].route.is_empty() {
                let cell = robot_cells_now(&self.plan, self.states[i].pos);
                self.pursue(i, cell);
                let Some(c) = self.states[i].pursuit else { break };
                if planning && self.states[i].binn && self.states[i].heading.is_some() && replans == 0 {
                    // climbing the field after a failed plan: try the feature graph again
                    // from each new cell, so BINN only bridges to where the graph reaches
                    let clock = Instant::now();
                    let l = self.features.as_deref_mut().expect("planning has features");
                    let ok = l.plan(cell, self.target_cells[c]).is_ok();
                    self.compute_time += clock.elapsed().as_secs_f64();
                    if ok {
                        self.states[i].binn = false;
                    }
                }
                if planning && !self.states[i].binn {
                    if replans > 2 {
                        self.states[i].binn = true;
                        let detail = "the plan kept failing: climbs the field instead".to_string();
                        self.event(EventKind::Fallback, i, Some(c), detail);
                    } else {
                        replans += 1;
                        self.plan_route(i, cell, c);
                        continue;
                    }
                }
                match self.binn_step(i, cell, c) {
                    Some(l) => learned |= l,
                    None => {
                        waiting_with_activity = self.fields[c].key(cell).ln_positive().is_some();
                        break;
                    }
                }
            }
            let w = match self.states[i].waypoint {
                Some(w) => self.plan.cell_center(w),
                None => {
                    // FLBBINN: the segment ahead must still be clear, and free of robots
                    if !self.route_clear(i) {
                        self.states[i].route.clear();
                        continue;
                    }
                    let p = self.states[i].pos;
                    let w = self.states[i].route[0];
                    let d = ((w.0 - p.0).powi(2) + (w.1 - p.1).powi(2)).sqrt();
                    let s = (budget / d).min(1.0);
                    if !self.clear_of_robots(i, p, (p.0 + s * (w.0 - p.0), p.1 + s * (w.1 - p.1))) {
                        waiting_with_activity = true;
                        break;
                    }
                    w
                }
            };
            let p = self.states[i].pos;
            let d = ((w.0 - p.0).powi(2) + (w.1 - p.1).powi(2)).sqrt();
            if d <= budget {
                let s = &mut self.states[i];
                s.pos = w;
                if s.waypoint.take().is_none() {
                    s.route.pop_front();
                }
                s.waited_s = 0.0;
                budget -= d;
                let tt = t + (full - budget) / spec.speed_mps;
                motion.push((tt, w.0, w.1));
                let before = self.rescued_count;
                self.rescue(tt);
                rescued |= self.rescued_count > before;
                if budget <= 1e-12 {
                    break;
                }
            } else {
                let s = budget / d;
                self.states[i].pos = (p.0 + s * (w.0 - p.0), p.1 + s * (w.1 - p.1));
                budget = 0.0;
                motion.push((period_end, self.states[i].pos.0, self.states[i].pos.1));
                break;
            }
        }
        let q = self.target_cells.len();
        let s = &mut self.states[i];
        s.out.path_length_m += full - budget;
        if self.rescued_count < q && !failed {
            s.out.idle_time_s += budget / spec.speed_mps;
        }
        if waiting_with_activity {
            s.waited_s += dt;
            if s.waited_s >= self.config.stall_timeout_s {
                let c = s.pursuit.take().expect("a waiting robot pursues a target");
                s.route.clear();
                s.out.stalls += 1;
                s.waited_s = 0.0;
                self.assigned[c] = None;
                self.banned[c][i] = true;
                let cell = robot_cells_now(&self.plan, s.pos);
                self.events.push(Event {
                    time_s: period_end,
                    kind: EventKind::Stall,
                    robot: Some(i),
                    target: Some(c),
                    detail: format!("no allowed move from cell ({}, {})", cell.0, cell.1),
                });
            }
        }
        if motion.last().map(|m| m.0) != Some(period_end) {
            motion.push((period_end, self.states[i].pos.0, self.states[i].pos.1));
        }
        (motion, learned, rescued)
    }

    /// BINN: sets robot `i`'s waypoint to the command neuron of target `c`'s field, and
    /// offers the pose to the feature set when learning. `None` when no allowed
    /// neighbour beats the robot's cell; otherwise whether the feature set changed.
    fn binn_step(&mut self, i: usize, cell: Cell, c: usize) -> Option<bool> {
        let here = self.plan.cell_center(cell);
        let others = self.others(i);
        let r = self.robots[i].radius_m + self.config.robot_margin_m;
        let plan = &self.plan;
        let n = self.fields[c].command_neuron(cell, |n, dx, dy| {
            if !plan.step_allowed(cell, dx, dy) {
                return false;
            }
            let to = plan.cell_center(n);
            others
                .iter()
                .all(|&(p, w, rj)| segment_segment(here, to, p, w) >= r + rj)
        })?;
        let s = &mut self.states[i];
        s.waypoint = Some(n);
        s.waited_s = 0.0;
        let theta = (n.1 as f64 - cell.1 as f64).atan2(n.0 as f64 - cell.0 as f64);
        let mut learned = false;
        if let (Some(l), Some(prev)) = (self.features.as_deref_mut(), s.heading) {
            if l.learn {
                let o = l.set.offer_from(l.landscape, i, cell, prev, theta);
                learned = o.added || o.replaced || o.removed > 0;
            }
        }
        s.heading = Some(theta);
        Some(learned)
    }

    /// The independent collision check of this period's motions.
    fn check(&mut self, motions: &[Motion], period_end: f64) {
        let res = self.grid.resolution_m();
        for (i, m) in motions.iter().enumerate() {
            let r = self.robots[i].radius_m;
            for w in m.windows(2) {
                let d = obstacle_distance(&self.world, (w[0].1, w[0].2), (w[1].1, w[1].2), r + 2.0 * res);
                self.min_clearance = self.min_clearance.min(d - r);
                if d < r - 1e-9 || (r == 0.0 && d == 0.0) {
                    self.record_collision(w[1].0, i, None, d);
                }
            }
            for (j, other) in motions.iter().enumerate().skip(i + 1) {
                let d = motion_distance(m, other);
                if d < r + self.robots[j].radius_m - 1e-9 {
                    self.record_collision(period_end, i, Some(j), d);
                }
            }
        }
    }

    fn record_collision(&mut self, time_s: f64, robot: usize, other: Option<usize>, distance_m: f64) {
        self.collisions.push(Collision {
            time_s,
            robot,
            other,
            distance_m,
        });
        let detail = match other {
            None => format!("{distance_m:.3} m from an obstacle"),
            Some(j) => format!("{distance_m:.3} m from robot {j}"),
        };
        self.events.push(Event {
            time_s,
            kind: EventKind::Collision,
            robot: Some(robot),
            target: None,
            detail,
        });
    }

    fn rescue(&mut self, t: f64) {
        rescue_at(
            &self.plan,
            &self.target_cells,
            &mut self.states,
            &mut self.targets,
            &mut self.events,
            &mut self.rescued_count,
            t,
        );
    }

    fn finish(self) -> Outcome {
        let activity_cost_m = self
            .targets
            .iter()
            .enumerate()
            .filter_map(|(c, o)| o.first_assigned_to.map(|i| self.distance_m[c][i]))
            .fold(0.0, |a, b| a + b); // not sum(): an empty f64 sum is -0.0
        let success = self.rescued_count == self.target_cells.len() && self.collisions.is_empty();
        Outcome {
            robots: self.states.into_iter().map(|s| s.out).collect(),
            targets: self.targets,
            collisions: self.collisions,
            events: self.events,
            success,
            end_time_s: self.t,
            min_clearance_m: self.min_clearance,
            neurons: self.plan.len(),
            fields: self.target_cells.len(),
            neuron_updates: self.neuron_updates,
            compute_time_s: self.compute_time,
            distance_m: self.distance_m,
            optimal_assignment: self.optimal_assignment,
            optimal_cost_m: self.optimal_cost_m,
            activity_cost_m,
        }
    }
}

/// The changing obstacles' cells now (`world`) and over the discs' lookahead (`plan`),
/// as sorted cell indices.
#[derive(Debug, Clone, Default)]
struct Cover {
    world: Vec<usize>,
    plan: Vec<usize>,
}

/// Brings `world` (static + changing obstacles now) and `plan_src` (static + changing
/// obstacles over the discs' lookahead) from `prev` to time `t`, touching only the
/// cells that entered or left a cover. Returns the cells of each that changed.
fn dynamic_cover(
    grid: &Grid,
    dynamics: &Dynamics,
    t: f64,
    state: &WorldState,
    prev: &mut Cover,
    world: &mut Grid,
    plan_src: &mut Grid,
) -> (Vec<Cell>, Vec<Cell>) {
    let mut out = (Vec::new(), Vec::new());
    if dynamics.is_empty() {
        return out;
    }
    let now = Cover {
        world: dynamics.cover(grid, t, 0.0, state),
        plan: dynamics.cover(grid, t, dynamics.lookahead_s, state),
    };
    for (old, new, target, changed) in [
        (&prev.world, &now.world, &mut *world, &mut out.0),
        (&prev.plan, &now.plan, &mut *plan_src, &mut out.1),
    ] {
        // symmetric difference of two sorted lists
        let (mut a, mut b) = (0, 0);
        let mut diff = Vec::new();
        while a < old.len() || b < new.len() {
            match (old.get(a), new.get(b)) {
                (Some(x), Some(y)) if x == y => {
                    a += 1;
                    b += 1;
                }
                (Some(&x), Some(&y)) if x < y => {
                    diff.push(x);
                    a += 1;
                }
                (Some(&x), None) => {
                    diff.push(x);
                    a += 1;
                }
                (_, Some(&y)) => {
                    diff.push(y);
                    b += 1;
                }
                (None, None) => unreachable!(),
            }
        }
        for k in diff {
            let c = grid.cell_of(k);
            let blocked = grid.blocked_mask()[k] || new.binary_search(&k).is_ok();
            if target.is_blocked(c) != blocked {
                target.set_blocked(c, blocked);
                changed.push(c);
            }
        }
    }
    *prev = now;
    out
}

/// The free planning-grid cell of a world point, or a typed error naming `what`.
fn free_cell(plan: &Grid, what: &str, p: P2) -> Result<Cell> {
    let cell = plan.world_to_cell(what, p)?;
    if plan.is_blocked(cell) {
        return Err(Error::Occupied {
            what: what.to_string(),
            x: cell.0,
            y: cell.1,
        });
    }
    Ok(cell)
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
/// Solves fields to their steady state side by side (rayon); returns the sweeps they
/// took together.
fn solve_all_steady<'a>(fields: impl Iterator<Item = &'a mut Field>, tolerance: f64) -> Result<u64> {
    use rayon::prelude::*;
    let mut fields: Vec<&mut Field> = fields.collect();
    let sweeps = fields
        .par_iter_mut()
        .map(|f| f.solve_steady(tolerance, 100_000).map(|r| r.sweeps as u64))
        .collect::<Result<Vec<u64>>>()?;
    Ok(sweeps.into_iter().sum())
}
