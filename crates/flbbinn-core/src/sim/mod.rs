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
//!    `Features::plan` a robot instead plans a polyline over the feature set
//!    (Algorithm 3) and follows it; it plans again when a segment ahead is no longer
//!    clear in the landscape, and climbs the field (BINN) when the feature graph has
//!    no path;
//! 4. the independent collision checker measures every motion against the original
//!    grid and against every other robot.

pub mod assignment;
pub mod collision;
pub mod config;
mod deadlock;
pub mod dynamic;
mod evade;
pub mod features;
mod fields;
mod livelock;
mod mission;
pub mod motion;
pub mod outcome;
pub mod world;

use crate::error::{Error, Result};
use crate::grid::Grid;
use collision::P2;
pub use config::{Allocation, ComputeModel, DeadlockRule, RobotSpec, SimConfig, TimeModel};
pub use dynamic::{Door, Dynamics, MovingDisc, Sudden, Trigger, WorldState};
pub use features::Features;
use mission::{Mission, StartWorld};
pub use outcome::{
    Collision, Deadlock, DeadlockKind, EndReason, Event, EventKind, FallbackCause, Livelock, Outcome, Progress,
    Resolution, RobotOutcome, TargetOutcome, Timings, Unrescued, WorldChange,
};

/// A world without changing obstacles.
static STATIC_WORLD: Dynamics = Dynamics {
    discs: Vec::new(),
    sudden: Vec::new(),
    doors: Vec::new(),
    lookahead_s: 0.0,
};

/// A rescue problem: the map, its changing obstacles, the robots, the targets (world
/// metres) and the run's configuration.
#[derive(Debug, Clone, Copy)]
pub struct Problem<'a> {
    /// The static obstacles.
    pub grid: &'a Grid,
    /// The moving discs, sudden obstacles and doors.
    pub dynamics: &'a Dynamics,
    pub robots: &'a [RobotSpec],
    pub targets: &'a [P2],
    pub config: &'a SimConfig,
}

impl<'a> Problem<'a> {
    /// A problem in a static world.
    pub fn new(grid: &'a Grid, robots: &'a [RobotSpec], targets: &'a [P2], config: &'a SimConfig) -> Self {
        Self {
            grid,
            dynamics: &STATIC_WORLD,
            robots,
            targets,
            config,
        }
    }

    /// The same problem among changing obstacles.
    pub fn with_dynamics(self, dynamics: &'a Dynamics) -> Self {
        Self { dynamics, ..self }
    }
}

/// Path distances (m) between a run's robots and targets.
#[derive(Debug, Clone, PartialEq)]
pub struct PathDistances {
    /// From robot i's start to target c: `from_starts[c][i]`.
    pub from_starts: Vec<Vec<f64>>,
    /// From target a to target b: `between[a][b]` (empty where a run did not need them).
    pub between: Vec<Vec<f64>>,
}

/// The path distances (m) a run of `problem` starts from, as it measures them (8-connected
/// over the planning grid at time 0, the static map where a changing obstacle cuts a
/// target off then), `inf` where there is no way. What an allocation computed outside
/// the run (a routing solver's) is given.
pub fn distances(problem: &Problem<'_>) -> Result<PathDistances> {
    let p = problem;
    StartWorld::new(p.grid, p.dynamics, p.robots, p.targets, p.config)?.distances(p.grid.resolution_m())
}

/// Validates a problem and runs it to the end (all rescued, or `max_time_s`). With
/// `features`, the robots learn into a feature set, plan over it, or both. In a changing
/// world every period brings the world to the current time and passes on only what
/// changed: the planning grid (re-inflated around the changed cells), every field's
/// inputs, the safety landscape (settled in a window around the change) and the feature
/// set ([`crate::features::FeatureSet::world_changed`]); robots whose next cell or
/// polyline is no longer clear choose again, and targets nobody pursues are assigned
/// again. The run stops early when no robot can act any more (every one broke down, or
/// every one left gave up every target in a world that changes no more), with the
/// reason in [`Outcome::end_reason`] and each target's in [`TargetOutcome::unrescued`].
/// `progress` is called once a period; when it returns `false` the run stops with
/// [`Error::Cancelled`].
pub fn run(
    problem: &Problem<'_>,
    features: Option<&mut Features<'_>>,
    mut progress: impl FnMut(&Progress) -> bool,
) -> Result<(Outcome, Timings)> {
    let p = problem;
    let mut m = Mission::new(p.grid, p.dynamics, p.robots, p.targets, p.config, features)?;
    while m.rescued_count < m.target_cells.len() && m.t < p.config.time.max_time_s - 1e-9 && m.someone_can_act() {
        m.step()?;
        if !progress(&Progress {
            time_s: m.t,
            max_time_s: p.config.time.max_time_s,
            rescued: m.rescued_count,
            targets: m.target_cells.len(),
        }) {
            return Err(Error::Cancelled);
        }
    }
    Ok(m.finish())
}
