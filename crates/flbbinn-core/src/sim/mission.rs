//! One run in progress: the world, the fields, the robots and what has been recorded;
//! its set-up, its control period, and its end.

use std::cell::RefCell;
use std::time::Instant;

use rayon::prelude::*;

use super::collision::{Motion, P2};
use super::deadlock::Yield;
use super::dynamic::{Dynamics, WorldState};
use super::fields::{fields_where_read, live_fields, steady_fields, Solve, TargetField};
use super::livelock::PursuitProgress;
use super::outcome::{
    Collision, Deadlock, EndReason, Event, EventKind, Livelock, Outcome, RobotOutcome, TargetOutcome, Timings,
    Unrescued,
};
use super::world::{dynamic_cover, Cover};
use super::{Allocation, ComputeModel, Features, PathDistances, RobotSpec, SimConfig};
use crate::assign;
use crate::error::{Error, Result};
use crate::field::partial::Reach;
use crate::field::ActivityKey;
use crate::grid::{Cell, Grid};
use crate::search::dijkstra;

/// A robot's state between periods.
pub(super) struct RobotState {
    pub(super) pos: P2,
    /// The neighbour cell a BINN step is heading for.
    pub(super) waypoint: Option<Cell>,
    pub(super) pursuit: Option<usize>,
    pub(super) waited_s: f64,
    /// FLBBINN: the rest of the polyline (world points, cell centres) and the target it
    /// was planned for; `binn` once the feature graph failed for the current pursuit.
    pub(super) route: std::collections::VecDeque<P2>,
    pub(super) route_for: Option<usize>,
    pub(super) binn: bool,
    pub(super) heading: Option<f64>,
    /// In a moving disc's way (`sim/evade.rs`): getting out of it, or trapped there
    /// (each reported once a spell).
    pub(super) evading: bool,
    pub(super) trapped: bool,
    /// The cell it is getting out of the way to.
    pub(super) escape_to: Option<Cell>,
    /// The robot in the way of the move it wanted this period (`sim/deadlock.rs`), and
    /// how long it has waited on robots without a break.
    pub(super) blocked_by: Option<usize>,
    pub(super) blocked_s: f64,
    /// Whether it moved this period.
    pub(super) moved: bool,
    /// Stepping aside out of another robot's way.
    pub(super) yielding: Option<Yield>,
    /// When it last gave a target back (a stall, out of reach).
    pub(super) gave_back_s: Option<f64>,
    /// Under a compute budget, waiting where no activity reaches: its shortest way to
    /// the target it waits for, from the cell it waits in (`sim/deadlock.rs`).
    pub(super) dark_way: Option<(Cell, usize, Vec<Cell>)>,
    /// How far it has come on its pursuit (`sim/livelock.rs`).
    pub(super) progress: PursuitProgress,
    pub(super) out: RobotOutcome,
}

impl RobotState {
    /// Whether it gave a target back at or after `t`.
    pub(super) fn gave_back_since(&self, t: f64) -> bool {
        self.gave_back_s.is_some_and(|g| g >= t - 1e-9)
    }

    /// A robot at rest at its start, in cell `c` whose centre is `centre`.
    fn at_start(r: &RobotSpec, centre: P2, c: Cell) -> Self {
        RobotState {
            pos: r.start_m,
            waypoint: (centre != r.start_m).then_some(c),
            pursuit: None,
            waited_s: 0.0,
            route: Default::default(),
            route_for: None,
            binn: false,
            heading: None,
            evading: false,
            trapped: false,
            escape_to: None,
            blocked_by: None,
            blocked_s: 0.0,
            moved: false,
            yielding: None,
            gave_back_s: None,
            dark_way: None,
            progress: PursuitProgress::default(),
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
    }
}

/// What the solves that reads of fields solved where read took since `step` counted.
#[derive(Debug, Default)]
pub(super) struct ReadSolves {
    updates: u64,
    seconds: f64,
    error: Option<Error>,
}

/// One run in progress: the world, the fields, the robots and what has been recorded.
pub(super) struct Mission<'r, 'f, 'a> {
    /// The static obstacles.
    pub(super) grid: &'r Grid,
    pub(super) dynamics: &'r Dynamics,
    /// Static and changing obstacles as they are now: the collision checker reads it.
    pub(super) world: Grid,
    /// Static obstacles and the cells moving discs sweep in the next lookahead: `plan`
    /// is this inflated.
    pub(super) plan_src: Grid,
    /// `plan_src` inflated by the largest robot radius: fields and moves use it.
    pub(super) plan: Grid,
    /// The static obstacles inflated the same way (in a changing world only): where a
    /// robot may go when it gets out of a moving obstacle's way.
    pub(super) static_plan: Option<Grid>,
    /// The planning grid's free regions once the world changes no more.
    pub(super) settled_regions: Option<Vec<u32>>,
    pub(super) max_r: f64,
    /// Which sudden obstacles have appeared and which doors are open.
    pub(super) state: WorldState,
    /// Sudden obstacles whose trigger fired but that wait for a robot to move away.
    pub(super) pending: Vec<bool>,
    /// The cells (indices, sorted) of robots that broke down: obstacles in the planning
    /// grid from then on, so that fields and plans lead the others around them.
    pub(super) wrecks: Vec<usize>,
    pub(super) cover: Cover,
    /// Disc motion last period, to report its changes.
    pub(super) discs_moving: Vec<bool>,
    pub(super) robots: &'r [RobotSpec],
    pub(super) config: &'r SimConfig,
    pub(super) features: Option<&'f mut Features<'a>>,
    pub(super) target_cells: Vec<Cell>,
    pub(super) fields: Vec<TargetField>,
    /// What solving fields further down where they were read took (`where_read`), for
    /// `step` to count or return: reads need not be mutable.
    pub(super) read_solves: RefCell<ReadSolves>,
    /// The most bytes the fields held at once.
    pub(super) field_bytes_peak: u64,
    pub(super) states: Vec<RobotState>,
    pub(super) targets: Vec<TargetOutcome>,
    pub(super) assigned: Vec<Option<usize>>,
    /// Under an auction or given routes: each robot's targets in the order it takes them.
    pub(super) order: Vec<Vec<usize>>,
    /// Under an auction or given routes: the open targets are to be auctioned (at the
    /// start, after a target was given back or the world changed).
    pub(super) auction_due: bool,
    /// Path distance (m) between targets, `between_m[a][b]` (under an auction or given
    /// routes; empty otherwise).
    pub(super) between_m: Vec<Vec<f64>>,
    pub(super) banned: Vec<Vec<bool>>,
    pub(super) events: Vec<Event>,
    /// How many of the feature set's repairs are in `events`.
    pub(super) repairs_reported: usize,
    pub(super) collisions: Vec<Collision>,
    pub(super) min_clearance: f64,
    pub(super) neuron_updates: u64,
    pub(super) timings: Timings,
    pub(super) update_acc: f64,
    pub(super) last_update_t: f64,
    pub(super) t: f64,
    pub(super) periods: u64,
    pub(super) rescued_count: usize,
    pub(super) distance_m: Vec<Vec<f64>>,
    pub(super) optimal_assignment: Vec<Option<usize>>,
    pub(super) optimal_cost_m: f64,
    pub(super) deadlocks: Vec<Deadlock>,
    pub(super) longest_wait_s: f64,
    pub(super) livelocks: Vec<Livelock>,
}

impl<'r, 'f, 'a> Mission<'r, 'f, 'a> {
    pub(super) fn new(
        grid: &'r Grid,
        dynamics: &'r Dynamics,
        robots: &'r [RobotSpec],
        targets: &[P2],
        config: &'r SimConfig,
        features: Option<&'f mut Features<'a>>,
    ) -> Result<Self> {
        let StartWorld {
            max_r,
            plan,
            static_plan,
            world,
            plan_src,
            state,
            cover,
            target_cells,
            start_cells,
        } = StartWorld::new(grid, dynamics, robots, targets, config)?;
        if let Some(l) = &features {
            if (l.set.width(), l.set.height()) != (plan.width(), plan.height())
                || (l.landscape.width(), l.landscape.height()) != (plan.width(), plan.height())
            {
                return Err(Error::InvalidScenario(
                    "the feature set and its landscape must have the map's size".into(),
                ));
            }
        }
        let queued = !matches!(config.allocation, Allocation::Activity);
        let PathDistances {
            from_starts: distance_m,
            between: between_m,
        } = distance_matrix(
            &plan,
            static_plan.as_ref(),
            grid.resolution_m(),
            &start_cells,
            &target_cells,
            queued,
        )?;
        let (optimal_assignment, optimal_cost_m) = assign::optimal(&distance_m);

        let clock = Instant::now();
        let mut neuron_updates = 0u64;
        let fields = match config.time.compute {
            ComputeModel::Steady {
                tolerance,
                where_read: true,
            } => {
                // each down to the robots' highest: side by side on the cores
                let (fields, updates) = fields_where_read(&plan, config.field, &target_cells, &start_cells, tolerance)?;
                neuron_updates += updates;
                fields
            }
            ComputeModel::Steady { tolerance, .. } => {
                // one solve per target, independent: side by side on the cores
                let (fields, sweeps) = steady_fields(&plan, config.field, &target_cells, tolerance)?;
                neuron_updates += sweeps * plan.len() as u64;
                fields
            }
            _ => live_fields(&plan, config.field, &target_cells)?,
        };
        let field_bytes_peak = fields.iter().map(TargetField::bytes).sum();
        let states = robots
            .iter()
            .zip(&start_cells)
            .map(|(r, &c)| RobotState::at_start(r, plan.cell_center(c), c))
            .collect();
        let q = targets.len();
        let mut m = Self {
            grid,
            dynamics,
            world,
            plan_src,
            plan,
            static_plan,
            settled_regions: None,
            max_r,
            pending: vec![false; dynamics.sudden.len()],
            wrecks: Vec::new(),
            state,
            cover,
            discs_moving: dynamics.discs.iter().map(|d| d.moving(0.0)).collect(),
            robots,
            config,
            features,
            target_cells,
            fields,
            read_solves: RefCell::default(),
            field_bytes_peak,
            states,
            targets: targets
                .iter()
                .map(|&p| TargetOutcome {
                    position_m: p,
                    rescued_by: None,
                    time_s: None,
                    first_assigned_to: None,
                    unrescued: None,
                })
                .collect(),
            assigned: vec![None; q],
            order: vec![Vec::new(); robots.len()],
            auction_due: queued,
            between_m,
            banned: vec![vec![false; robots.len()]; q],
            events: Vec::new(),
            repairs_reported: 0,
            collisions: Vec::new(),
            min_clearance: f64::INFINITY,
            neuron_updates,
            timings: Timings {
                compute_s: clock.elapsed().as_secs_f64(),
            },
            update_acc: 0.0,
            last_update_t: 0.0,
            t: 0.0,
            periods: 0,
            rescued_count: 0,
            distance_m,
            optimal_assignment,
            optimal_cost_m,
            deadlocks: Vec::new(),
            longest_wait_s: 0.0,
            livelocks: Vec::new(),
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
        if let Allocation::Routes(routes) = &config.allocation {
            for (i, r) in routes.iter().enumerate() {
                for &c in r {
                    m.hold(i, c);
                }
            }
        }
        // A robot starting on a target rescues it at once.
        m.rescue(0.0);
        m.aim_landscape()?;
        Ok(m)
    }

    /// Under the paper's landscape (`safety_landscape` off) the feature set's landscape
    /// is the field (7) of the targets still waiting: brought there when they changed.
    fn aim_landscape(&mut self) -> Result<()> {
        let waiting: Vec<Cell> = (0..self.target_cells.len())
            .filter(|&c| self.targets[c].rescued_by.is_none())
            .map(|c| self.target_cells[c])
            .collect();
        let t = self.t;
        if let Some(l) = self.features.as_deref_mut() {
            if l.set.aim(l.landscape, &waiting)?.is_some() {
                l.record(t);
            }
        }
        Ok(())
    }

    pub(super) fn dt(&self) -> f64 {
        self.config.time.control_period_s
    }

    /// One control period.
    pub(super) fn step(&mut self) -> Result<()> {
        let period_end = (self.periods + 1) as f64 * self.dt();
        let wrecked = self.breakdowns();
        let clock = Instant::now();
        self.advance_fields(period_end)?;
        self.assign();
        self.report_repairs(None);
        self.timings.compute_s += clock.elapsed().as_secs_f64();
        // the assignment's reads are in its time
        self.read_solves.get_mut().seconds = 0.0;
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
        self.aim_landscape()?;
        self.check(&motions, period_end);
        self.periods += 1;
        self.t = self.periods as f64 * self.dt();
        self.watch_deadlocks();
        self.watch_livelocks();
        if !self.dynamics.is_empty() || wrecked {
            let clock = Instant::now();
            self.world_moves(&motions)?;
            self.timings.compute_s += clock.elapsed().as_secs_f64();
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
        self.count_read_solves()
    }

    /// Breakdowns: the robot stops for good, gives its targets back and becomes an
    /// obstacle of the planning grid (a wreck). Whether one broke down.
    fn breakdowns(&mut self) -> bool {
        let t = self.t;
        let mut any = false;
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
                        self.auction_due = true;
                    }
                }
                self.events.push(Event {
                    time_s: t,
                    kind: EventKind::Failure,
                    robot: Some(i),
                    target: None,
                });
                let (p, r) = (self.states[i].pos, self.robots[i].radius_m);
                let (lo, hi) = (
                    self.grid.world_to_cell_i((p.0 - r, p.1 - r)),
                    self.grid.world_to_cell_i((p.0 + r, p.1 + r)),
                );
                for y in lo.1.max(0)..=hi.1.min(self.grid.height() as i64 - 1) {
                    for x in lo.0.max(0)..=hi.0.min(self.grid.width() as i64 - 1) {
                        let c = (x as usize, y as usize);
                        let (a, b) = self.grid.cell_box(c);
                        if super::collision::segment_box(p, p, a, b) < r.max(1e-9) {
                            self.wrecks.push(self.grid.index(c));
                        }
                    }
                }
                any = true;
            }
        }
        if any {
            self.wrecks.sort_unstable();
            self.wrecks.dedup();
            self.settled_regions = None;
        }
        any
    }

    pub(super) fn active(&self) -> Vec<usize> {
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
            if let TargetField::Live(f) = &mut self.fields[c] {
                f.set_inhibitory(&others)?;
                if n > 0 {
                    f.advance(period_end - self.last_update_t, n)?;
                }
            }
        }
        if n > 0 {
            self.neuron_updates += (n * neurons * active.len()) as u64;
            self.last_update_t = period_end;
        }
        Ok(())
    }

    /// The repairs of the feature set since the last call, as events of `robot`.
    pub(super) fn report_repairs(&mut self, robot: Option<usize>) {
        let Some(l) = self.features.as_deref() else { return };
        let new: Vec<usize> = l.repairs[self.repairs_reported..].to_vec();
        self.repairs_reported = l.repairs.len();
        for added in new {
            self.events.push(Event {
                time_s: self.t,
                kind: EventKind::Repair { added },
                robot,
                target: None,
            });
        }
    }

    pub(super) fn event(&mut self, kind: EventKind, robot: usize, target: Option<usize>) {
        self.events.push(Event {
            time_s: self.t,
            kind,
            robot: Some(robot),
            target,
        });
    }

    pub(super) fn rescue(&mut self, t: f64) {
        rescue_at(
            &self.plan,
            &self.target_cells,
            &mut self.states,
            &mut self.targets,
            &mut self.events,
            &mut self.rescued_count,
            t,
        );
        // a rescued target's field is needed no more
        for c in 0..self.fields.len() {
            if self.targets[c].rescued_by.is_some() {
                self.fields[c] = TargetField::Released;
            }
        }
        // nor pursued: a robot whose target another robot came across takes its next one
        for s in self.states.iter_mut() {
            if s.pursuit.is_some_and(|p| self.targets[p].rescued_by.is_some()) {
                s.pursuit = None;
            }
        }
    }

    /// What solving target `c`'s field again takes (a field solved where read).
    pub(super) fn solve_of(&self, c: usize) -> Solve<'_> {
        let tolerance = match self.config.time.compute {
            ComputeModel::Steady { tolerance, .. } => tolerance,
            _ => ComputeModel::STEADY_TOLERANCE,
        };
        Solve {
            plan: &self.plan,
            params: self.config.field,
            target: self.target_cells[c],
            tolerance,
        }
    }

    /// Target `c`'s field solved further down until it knows what `reach` asks (a field
    /// solved where read; what that took, or its error, is kept for `step`). `None`
    /// where the solve failed.
    pub(super) fn reach(&self, c: usize, reach: Reach) -> Option<()> {
        // every climb's step reads through here: no clock where nothing is to solve
        if self.fields[c].reaches(reach) {
            return Some(());
        }
        let clock = Instant::now();
        let r = self.fields[c].reach(self.solve_of(c), reach);
        let mut kept = self.read_solves.borrow_mut();
        match r {
            Ok(updates) => {
                if updates > 0 {
                    kept.updates += updates;
                    kept.seconds += clock.elapsed().as_secs_f64();
                }
                Some(())
            }
            Err(e) => {
                kept.error.get_or_insert(e);
                None
            }
        }
    }

    /// The command neuron (12) of target `c`'s field from `from` among the neighbours
    /// `allowed` accepts, its field solved down to `from` first.
    pub(super) fn command_neuron(
        &self,
        c: usize,
        from: Cell,
        allowed: impl Fn(Cell, i64, i64) -> bool,
    ) -> Option<Cell> {
        self.reach(c, Reach::All(&[from]))?;
        self.fields[c].command_neuron(from, allowed)
    }

    /// The key of `cell`'s activity in target `c`'s field, solved down to it first.
    pub(super) fn key_at(&self, c: usize, cell: Cell) -> ActivityKey {
        self.reach(c, Reach::All(&[cell]));
        self.fields[c].key(cell)
    }

    /// Counts what the solves that reads took since the last call took (updates,
    /// compute time, the fields' bytes), and returns the first error one met.
    fn count_read_solves(&mut self) -> Result<()> {
        let kept = std::mem::take(self.read_solves.get_mut());
        if kept.updates > 0 {
            self.neuron_updates += kept.updates;
            self.timings.compute_s += kept.seconds;
            self.note_field_bytes();
        }
        kept.error.map_or(Ok(()), Err)
    }

    /// Keeps the most bytes the fields have held at once.
    pub(super) fn note_field_bytes(&mut self) {
        let now = self.fields.iter().map(TargetField::bytes).sum();
        self.field_bytes_peak = self.field_bytes_peak.max(now);
    }

    /// The robots that have not broken down.
    fn live(&self) -> Vec<usize> {
        (0..self.robots.len())
            .filter(|&i| self.states[i].out.failed_at_s.is_none())
            .collect()
    }

    /// The free regions of the planning grid robot `i` is in, or, when its cell is
    /// blocked there (a robot may stand in a cell the planning grid blocks near a parked
    /// disc or a wreck), those it can step into, by `labels` ([`Grid::components`]).
    fn robot_regions(&self, labels: &[u32], i: usize) -> Vec<u32> {
        let c = robot_cells_now(&self.plan, self.states[i].pos);
        let own = labels[self.plan.index(c)];
        if own != u32::MAX {
            return vec![own];
        }
        let mut out = Vec::new();
        for &(dx, dy) in &crate::grid::NEIGHBORS8 {
            let (x, y) = (c.0 as i64 + dx, c.1 as i64 + dy);
            if x >= 0 && y >= 0 && (x as usize) < self.plan.width() && (y as usize) < self.plan.height() {
                let n = (x as usize, y as usize);
                // a step the map allows (not through a corner of the static obstacles)
                if !self.grid.is_blocked(n)
                    && (dx == 0
                        || dy == 0
                        || !self.grid.is_blocked((x as usize, c.1)) && !self.grid.is_blocked((c.0, y as usize)))
                {
                    out.push(labels[self.plan.index(n)]);
                }
            }
        }
        out.retain(|&l| l != u32::MAX);
        out
    }

    /// Whether a robot in `regions` ([`Mission::robot_regions`]) has a way to target `c`
    /// in the planning grid as it is, by `labels`.
    fn reaches(&self, labels: &[u32], regions: &[u32], c: usize) -> bool {
        let t = labels[self.plan.index(self.target_cells[c])];
        t != u32::MAX && regions.contains(&t)
    }

    /// Whether a robot can still do anything: one has not broken down, and either the
    /// world may still change (which lifts the stall bans and may open ways) or one of
    /// them has neither given up some target left nor lost every way to it.
    pub(super) fn someone_can_act(&mut self) -> bool {
        let live = self.live();
        if live.is_empty() {
            return false;
        }
        if !self.dynamics.settled(self.t, &self.state) {
            return true;
        }
        // the world changes no more: its regions once
        let labels = self.settled_regions.take().unwrap_or_else(|| self.plan.components());
        let regions: Vec<Vec<u32>> = live.iter().map(|&i| self.robot_regions(&labels, i)).collect();
        let any = self.active().into_iter().any(|c| {
            live.iter()
                .zip(&regions)
                .any(|(&i, r)| !self.banned[c][i] && self.reaches(&labels, r, c))
        });
        self.settled_regions = Some(labels);
        any
    }

    /// Why the run ended, and why each target left was not rescued.
    fn end_reasons(&mut self) -> EndReason {
        if self.rescued_count == self.target_cells.len() {
            return EndReason::AllRescued;
        }
        let live = self.live();
        let can_act = self.someone_can_act();
        let labels = self.plan.components();
        let regions: Vec<Vec<u32>> = live.iter().map(|&i| self.robot_regions(&labels, i)).collect();
        for c in self.active() {
            let reason = if live.is_empty() {
                Unrescued::NoRobotLeft
            } else if !regions.iter().any(|r| self.reaches(&labels, r, c)) {
                Unrescued::Unreachable
            } else if live.iter().all(|&i| self.banned[c][i]) {
                Unrescued::GivenUp
            } else {
                Unrescued::TimeLimit
            };
            self.targets[c].unrescued = Some(reason);
        }
        if live.is_empty() {
            EndReason::NoRobotLeft
        } else if can_act {
            EndReason::TimeLimit
        } else {
            EndReason::NoneCanAct
        }
    }

    pub(super) fn finish(mut self) -> (Outcome, Timings) {
        let end_reason = self.end_reasons();
        let activity_cost_m = self
            .targets
            .iter()
            .enumerate()
            .filter_map(|(c, o)| o.first_assigned_to.map(|i| self.distance_m[c][i]))
            .fold(0.0, |a, b| a + b); // not sum(): an empty f64 sum is -0.0
        let success = self.rescued_count == self.target_cells.len() && self.collisions.is_empty();
        let outcome = Outcome {
            robots: self.states.into_iter().map(|s| s.out).collect(),
            targets: self.targets,
            collisions: self.collisions,
            events: self.events,
            success,
            end_time_s: self.t,
            end_reason,
            min_clearance_m: self.min_clearance,
            neurons: self.plan.len(),
            fields: self.target_cells.len(),
            field_bytes_peak: self.field_bytes_peak,
            neuron_updates: self.neuron_updates,
            distance_m: self.distance_m,
            optimal_assignment: self.optimal_assignment,
            optimal_cost_m: self.optimal_cost_m,
            activity_cost_m,
            deadlocks: self.deadlocks,
            longest_wait_s: self.longest_wait_s,
            livelocks: self.livelocks,
        };
        (outcome, self.timings)
    }
}

/// The world at the start of a run, checked: the planning grids, the changing
/// obstacles as they are at time 0, and the robots' and targets' cells.
pub(super) struct StartWorld {
    pub(super) max_r: f64,
    pub(super) plan: Grid,
    pub(super) static_plan: Option<Grid>,
    pub(super) world: Grid,
    pub(super) plan_src: Grid,
    pub(super) state: WorldState,
    pub(super) cover: Cover,
    pub(super) target_cells: Vec<Cell>,
    pub(super) start_cells: Vec<Cell>,
}

impl StartWorld {
    pub(super) fn new(
        grid: &Grid,
        dynamics: &Dynamics,
        robots: &[RobotSpec],
        targets: &[P2],
        config: &SimConfig,
    ) -> Result<Self> {
        config.validate()?;
        if robots.is_empty() {
            return Err(Error::InvalidScenario("no robots".into()));
        }
        config.allocation.validate(robots.len(), targets.len())?;
        let mut max_r: f64 = 0.0;
        for (i, r) in robots.iter().enumerate() {
            r.validate(i)?;
            max_r = max_r.max(r.radius_m);
        }
        dynamics.validate(grid)?;
        // One consistent inflation for the robot footprint: the field and the moves use it.
        let mut plan = grid.inflated(max_r);
        let static_plan = (!dynamics.is_empty()).then(|| plan.clone());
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
        let (_, pc) = dynamic_cover(grid, dynamics, 0.0, &state, &[], &mut cover, &mut world, &mut plan_src);
        plan_src.reinflate(max_r, &mut plan, &pc);
        Ok(StartWorld {
            max_r,
            plan,
            static_plan,
            world,
            plan_src,
            state,
            cover,
            target_cells,
            start_cells,
        })
    }

    /// The path distances (m) a run starts from: `[target][robot]` from the robots' starts,
    /// and `[target][target]` (see [`distance_matrix`]).
    pub(super) fn distances(&self, res: f64) -> Result<PathDistances> {
        distance_matrix(
            &self.plan,
            self.static_plan.as_ref(),
            res,
            &self.start_cells,
            &self.target_cells,
            true,
        )
    }
}

/// The free planning-grid cell of a world point, or a typed error naming `what`.
pub(super) fn free_cell(plan: &Grid, what: &str, p: P2) -> Result<Cell> {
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

pub(super) fn robot_cells_now(plan: &Grid, p: P2) -> Cell {
    let (x, y) = plan.world_to_cell_i(p);
    (x as usize, y as usize)
}

/// Rescues every unrescued target whose cell centre a robot stands on.
pub(super) fn rescue_at(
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
                });
            }
        }
    }
}

/// Reachability and path distances (m), once, before anything runs: `[target][robot]`
/// in the world as it is at the start (`plan`), and where the changing obstacles cut a
/// target off then, in the static map (a closed door may open later); with `between`,
/// also `[target][target]` the same way (else empty). A target no robot can reach
/// either way is an error.
fn distance_matrix(
    plan: &Grid,
    static_plan: Option<&Grid>,
    res: f64,
    start_cells: &[Cell],
    target_cells: &[Cell],
    between: bool,
) -> Result<PathDistances> {
    // one search a target, side by side on the cores
    let rows: Vec<(Vec<f64>, Vec<f64>)> = target_cells
        .par_iter()
        .map(|&tc| {
            let d = dijkstra::distances(plan, &[tc]);
            let read = |d: &[f64], g: &Grid, cells: &[Cell]| -> Vec<f64> {
                cells.iter().map(|&s| d[g.index(s)] * res).collect()
            };
            let mut row = read(&d, plan, start_cells);
            let mut to_targets = if between {
                read(&d, plan, target_cells)
            } else {
                Vec::new()
            };
            drop(d);
            if let Some(sp) = static_plan.filter(|_| row.iter().chain(&to_targets).any(|v| !v.is_finite())) {
                let ds = dijkstra::distances(sp, &[tc]);
                for (v, s) in row
                    .iter_mut()
                    .zip(read(&ds, sp, start_cells))
                    .chain(to_targets.iter_mut().zip(read(&ds, sp, target_cells)))
                {
                    if !v.is_finite() {
                        *v = s;
                    }
                }
            }
            (row, to_targets)
        })
        .collect();
    let mut distance_m = Vec::with_capacity(target_cells.len());
    let mut between_m = Vec::with_capacity(if between { target_cells.len() } else { 0 });
    for (c, ((row, to_targets), &tc)) in rows.into_iter().zip(target_cells).enumerate() {
        if row.iter().all(|v| !v.is_finite()) {
            return Err(Error::Unreachable {
                index: c,
                x: tc.0,
                y: tc.1,
            });
        }
        distance_m.push(row);
        if between {
            between_m.push(to_targets);
        }
    }
    Ok(PathDistances {
        from_starts: distance_m,
        between: between_m,
    })
}
