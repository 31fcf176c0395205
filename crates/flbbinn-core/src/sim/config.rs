//! What a run is given besides the map: the robots, the time model (how many field
//! updates fit in a control period: the model of on-board compute) and the run's
//! thresholds. `validate` is the one source of their limits.

use super::collision::P2;
use crate::error::{check_range, Error, Result};
use crate::field::stored::STEADY_BYTES_PER_NEURON;
use crate::field::{Field, FieldParams};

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
    /// ([`crate::field::Field::solve_steady`]); [`ComputeModel::STEADY_TOLERANCE`] by default.
    /// With `where_read` (our addition; off is the paper's fields over the whole map)
    /// a field is solved only down to where robots read it, and further when a read
    /// goes below (`field/partial.rs`): the same order of activities where it is read,
    /// at a fraction of the solve and of the memory on a large map.
    Steady { tolerance: f64, where_read: bool },
}

impl ComputeModel {
    /// The steady solves' default tolerance.
    pub const STEADY_TOLERANCE: f64 = 1e-12;

    /// Bytes the fields of `fields` targets on a `width x height` grid need at most under
    /// this model, `threads` solving side by side: a stepped field each
    /// ([`Field::memory_estimate`]); under the steady model the kept order of each
    /// ([`STEADY_BYTES_PER_NEURON`] a cell), and a field and its solve's state for each
    /// solve in flight ([`Field::steady_solve_memory_estimate`]).
    pub fn fields_memory_estimate(&self, width: usize, height: usize, fields: usize, threads: usize) -> u64 {
        let stepped = Field::memory_estimate(width, height);
        match self {
            ComputeModel::Steady { .. } => {
                let kept = (width as u64 * height as u64).saturating_mul(STEADY_BYTES_PER_NEURON);
                let solving = stepped.saturating_add(Field::steady_solve_memory_estimate(width, height));
                (fields as u64)
                    .saturating_mul(kept)
                    .saturating_add((fields.min(threads.max(1)) as u64).saturating_mul(solving))
            }
            _ => (fields as u64).saturating_mul(stepped),
        }
    }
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

/// How targets are given to robots.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Allocation {
    /// The paper's activity comparison, equations (9)-(11) (when robots plan over a
    /// feature set, their plan lengths): every target nobody holds goes to the robot
    /// with the highest activity in its field, compared again after every rescue and
    /// world change; a robot takes its targets highest activity first.
    #[default]
    Activity,
    /// The sequential single-item auction with MiniMax bids on 8-connected path
    /// distances ([`crate::assign::sequential_auction`]): a baseline of multi-robot
    /// task allocation. Targets are auctioned at the start and again whenever one is
    /// given back (a stall, a breakdown, out of reach, a deadlock) or the world changes,
    /// and taken in the order won.
    Auction,
    /// Given sequences, one per robot, in the order to take them (a routing solver's);
    /// a target in none, or given back later, is auctioned.
    Routes(Vec<Vec<usize>>),
}

impl Allocation {
    /// Its name in results and scenario files.
    pub fn name(&self) -> &'static str {
        match self {
            Allocation::Activity => "activity",
            Allocation::Auction => "auction",
            Allocation::Routes(_) => "routes",
        }
    }

    /// Checks given routes against the run's robots and targets: one list a robot, each
    /// target at most once.
    pub fn validate(&self, robots: usize, targets: usize) -> Result<()> {
        let Allocation::Routes(routes) = self else {
            return Ok(());
        };
        if routes.len() != robots {
            return Err(Error::InvalidScenario(format!(
                "routes: {} lists for {robots} robots (one a robot)",
                routes.len()
            )));
        }
        let mut seen = vec![None; targets];
        for (i, r) in routes.iter().enumerate() {
            for (j, &c) in r.iter().enumerate() {
                if c >= targets {
                    return Err(Error::InvalidScenario(format!(
                        "routes[{i}][{j}] = {c}: there are {targets} targets (0 to {})",
                        targets.saturating_sub(1)
                    )));
                }
                if let Some(k) = seen[c].replace(i) {
                    return Err(Error::InvalidScenario(format!(
                        "routes[{i}][{j}] = {c}: target {c} is already in routes[{k}]"
                    )));
                }
            }
        }
        Ok(())
    }
}

/// Everything a run needs besides the map, robots and targets.
#[derive(Debug, Clone, PartialEq)]
pub struct SimConfig {
    pub field: FieldParams,
    pub time: TimeModel,
    /// Waiting this long with positive activity and no better neighbour is a stall.
    pub stall_timeout_s: f64,
    /// Extra gap kept between robot footprints when choosing a move (m).
    pub robot_margin_m: f64,
    /// How targets are given to robots.
    pub allocation: Allocation,
    /// A robot that has waited this long on another robot starts a deadlock check.
    pub deadlock_timeout_s: f64,
    /// How deadlocks are resolved (ours; `Off`: only found and reported, the stall
    /// timeout the only way out).
    pub deadlocks: DeadlockRule,
    /// A robot that has moved this long on a pursuit without coming nearer its target
    /// is in a livelock (`sim/livelock.rs`); resolved as `deadlocks` says (`Off`:
    /// reported only, any other rule: it gives the target back).
    pub livelock_timeout_s: f64,
}

/// How the run resolves deadlocks (`sim/deadlock.rs`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DeadlockRule {
    /// Found and reported only.
    Off,
    /// A robot of the deadlock yields into a side cell.
    Yield,
    /// The robots swap their targets (rotate them round a cycle), as TSWAP does; where
    /// that cannot help, a robot yields.
    Swap,
    /// The robots that wait give their targets back at once, for the allocation to
    /// give to another robot (the stall's way out, without waiting for its timeout).
    #[default]
    Reassign,
}

impl DeadlockRule {
    pub fn name(&self) -> &'static str {
        match self {
            DeadlockRule::Off => "off",
            DeadlockRule::Yield => "yield",
            DeadlockRule::Swap => "swap",
            DeadlockRule::Reassign => "reassign",
        }
    }
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            field: FieldParams::default(),
            time: TimeModel::default(),
            stall_timeout_s: 5.0,
            robot_margin_m: 0.05,
            allocation: Allocation::Activity,
            deadlock_timeout_s: 1.0,
            deadlocks: DeadlockRule::Reassign,
            livelock_timeout_s: 10.0,
        }
    }
}

impl RobotSpec {
    /// Checks the robot's numbers (`InvalidParameter` names the first out of range).
    pub fn check(&self) -> Result<()> {
        check_range("speed_mps", self.speed_mps, 1e-6, 1e3)?;
        check_range("radius_m", self.radius_m, 0.0, 1e3)?;
        if let Some(f) = self.fail_at_s {
            check_range("fail_at_s", f, 0.0, 1e9)?;
        }
        Ok(())
    }

    /// [`RobotSpec::check`] for robot `i` of a run (its breakdown time named by place).
    pub fn validate(&self, i: usize) -> Result<()> {
        self.check().map_err(|e| match e {
            Error::InvalidParameter {
                name: "fail_at_s",
                value,
                ..
            } => Error::InvalidScenario(format!("robots[{i}].fail_at_s = {value} must be a time >= 0")),
            e => e,
        })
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
            ComputeModel::Steady { tolerance, .. } => check_range("steady_tolerance", tolerance, 1e-15, 1e-2)?,
        }
        check_range("stall_timeout_s", self.stall_timeout_s, 0.0, 1e6)?;
        check_range("robot_margin_m", self.robot_margin_m, 0.0, 1e3)?;
        check_range("deadlock_timeout_s", self.deadlock_timeout_s, 0.0, 1e6)?;
        check_range("livelock_timeout_s", self.livelock_timeout_s, 0.0, 1e6)?;
        Ok(())
    }
}
