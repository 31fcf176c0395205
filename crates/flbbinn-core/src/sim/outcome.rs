//! What a run produced: per robot and target, the collisions the checker counted, and
//! every event, typed. Wall-clock timings are apart ([`Timings`]), so two outcomes of the
//! same problem compare equal.

use super::collision::P2;
use crate::grid::Cell;
use crate::plan::PlanFailure;

/// What happened during a run, with what it happened to.
#[derive(Debug, Clone, PartialEq)]
pub enum EventKind {
    /// The run's allocation gave a robot a target: the activity comparison (or, planning,
    /// the plan lengths), an auction, or given routes.
    Assigned,
    /// A robot set out for one of its targets.
    Pursue,
    Rescued,
    /// A robot waited `stall_timeout_s` with positive activity and no allowed move from
    /// `cell`; its target is given back.
    Stall {
        cell: Cell,
    },
    /// No activity of its target's field reaches the robot in `cell`, and none will
    /// (the field is at its steady state, or the target's cell is covered): it gives the
    /// target back until the world changes or a target is rescued.
    OutOfReach {
        cell: Cell,
    },
    /// A robot broke down; its targets are assigned again.
    Failure,
    /// A robot in `cell` stood where a changing obstacle is about to be (its predicted
    /// cover) and set out of its way.
    Evade {
        cell: Cell,
    },
    /// A robot in `cell` stood in a changing obstacle's predicted cover with no way out
    /// near it (boxed in by obstacles or robots).
    Trapped {
        cell: Cell,
    },
    /// The checker found a robot closer than its radius to an obstacle (`other` = None)
    /// or than both radii to another robot.
    Collision {
        other: Option<usize>,
        distance_m: f64,
        /// The robot had broken down (see [`Collision::broken_down`]).
        broken_down: bool,
    },
    /// A robot planned a polyline over the feature set.
    Plan {
        segments: usize,
        neurons: usize,
        length_m: f64,
    },
    /// The robot climbs the field (BINN) for this pursuit instead of planning.
    Fallback {
        cause: FallbackCause,
    },
    /// The world changed.
    World(WorldChange),
    /// A plan found no way and the feature set was repaired (ours: feature parameter
    /// `repair`), adding `added` neurons.
    Repair {
        added: usize,
    },
    /// Robots wait on each other (`sim/deadlock.rs`): the event's robot has waited
    /// `deadlock_timeout_s` and its waits lead to a deadlock of `robots`.
    Deadlock {
        kind: DeadlockKind,
        robots: Vec<usize>,
    },
    /// The event's robot steps aside into side cell `cell`, out of robot `to`'s way.
    Yield {
        to: usize,
        cell: Cell,
    },
    /// To end a deadlock the event's robot in `cell` gives the event's target back for
    /// the allocation to give to another robot (it is not offered it again until a
    /// rescue or a change of the world, as after a stall).
    GiveBack {
        cell: Cell,
    },
    /// To end a deadlock the event's robot takes the event's target over from robot
    /// `from` (no target: it gave its own to `from` and takes its next).
    Swap {
        from: usize,
    },
    /// A deadlock the event's robot waited in is over: none of its robots waits on
    /// another of them, `after_s` after it was found.
    DeadlockResolved {
        how: Resolution,
        after_s: f64,
    },
    /// The event's robot has spent `moving_s` of its pursuit of the event's target
    /// moving over cells it had been in before on it, and driven `moved_m` so
    /// (`sim/livelock.rs`).
    Livelock {
        moving_s: f64,
        moved_m: f64,
    },
}

/// What a deadlock looked like when it was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DeadlockKind {
    /// Two robots wait on each other (head-on in a corridor or door).
    HeadOn,
    /// Three or more robots wait on each other round a cycle.
    Cycle,
    /// A chain of waits ends at a robot standing still (idle, done, or waiting for
    /// activity), last in the list.
    StandingStill,
}

impl DeadlockKind {
    pub fn name(&self) -> &'static str {
        match self {
            DeadlockKind::HeadOn => "head_on",
            DeadlockKind::Cycle => "cycle",
            DeadlockKind::StandingStill => "standing_still",
        }
    }
}

/// How a deadlock ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Resolution {
    /// Its waiting robots gave their targets back at once (`DeadlockRule::Reassign`).
    Reassigned,
    /// Its robots swapped their targets.
    Swapped,
    /// A robot of it yielded into a side cell.
    Yielded,
    /// A waiting robot gave its target back at the stall timeout and went elsewhere.
    GaveBack,
    /// The waits ended without either (a robot moved on by itself).
    MovedOn,
}

impl Resolution {
    pub fn name(&self) -> &'static str {
        match self {
            Resolution::Reassigned => "reassigned",
            Resolution::Swapped => "swapped",
            Resolution::Yielded => "yielded",
            Resolution::GaveBack => "gave_back",
            Resolution::MovedOn => "moved_on",
        }
    }
}

/// A robot that moved without progress on its pursuit (`sim/livelock.rs`).
#[derive(Debug, Clone, PartialEq)]
pub struct Livelock {
    pub time_s: f64,
    pub robot: usize,
    pub target: usize,
    /// How long it moved over cells it had already been in on this pursuit (s), and
    /// how far it drove so (m).
    pub moving_s: f64,
    pub moved_m: f64,
    /// Whether it gave the target back for the allocation to give again (every rule but
    /// `DeadlockRule::Off`, which only reports).
    pub reassigned: bool,
}

/// A deadlock found during a run and how it ended.
#[derive(Debug, Clone, PartialEq)]
pub struct Deadlock {
    pub time_s: f64,
    pub kind: DeadlockKind,
    pub robots: Vec<usize>,
    /// The robot that stepped aside, if one did.
    pub yielder: Option<usize>,
    /// Whether its robots swapped targets.
    pub swapped: bool,
    /// Whether its waiting robots gave their targets back at once.
    pub reassigned: bool,
    /// When none of its robots waited on another of them any more (None: at the end
    /// of the run they still did).
    pub resolved_at_s: Option<f64>,
    pub resolution: Option<Resolution>,
}

/// Why a robot fell back to BINN.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FallbackCause {
    /// The feature-matrix plan failed.
    Plan(PlanFailure),
    /// Plans kept failing to be followed (their segments blocked again and again).
    KeptFailing,
}

/// A change of the world (`index` numbers the obstacle in its list of the dynamics).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum WorldChange {
    /// A sudden obstacle of `cells` cells appeared.
    SuddenAppeared { index: usize, cells: usize },
    /// A door opened or closed.
    Door { index: usize, open: bool },
    /// A moving obstacle started or stopped, its centre at `at_m`.
    Disc { index: usize, moving: bool, at_m: P2 },
}

impl EventKind {
    /// The kind's name in results files.
    pub fn name(&self) -> &'static str {
        match self {
            EventKind::Assigned => "assigned",
            EventKind::Pursue => "pursue",
            EventKind::Rescued => "rescued",
            EventKind::Stall { .. } => "stall",
            EventKind::Failure => "failure",
            EventKind::OutOfReach { .. } => "out_of_reach",
            EventKind::Evade { .. } => "evade",
            EventKind::Trapped { .. } => "trapped",
            EventKind::Collision { .. } => "collision",
            EventKind::Plan { .. } => "plan",
            EventKind::Fallback { .. } => "fallback",
            EventKind::World(_) => "world",
            EventKind::Repair { .. } => "repair",
            EventKind::Deadlock { .. } => "deadlock",
            EventKind::Yield { .. } => "yield",
            EventKind::Swap { .. } => "swap",
            EventKind::GiveBack { .. } => "give_back",
            EventKind::DeadlockResolved { .. } => "deadlock_resolved",
            EventKind::Livelock { .. } => "livelock",
        }
    }
}

/// One event: when, to which robot and target, and what.
#[derive(Debug, Clone, PartialEq)]
pub struct Event {
    pub time_s: f64,
    pub kind: EventKind,
    pub robot: Option<usize>,
    pub target: Option<usize>,
}

impl Event {
    /// The event in words, for people (results files keep it beside the typed fields).
    pub fn detail(&self) -> String {
        match &self.kind {
            EventKind::Assigned | EventKind::Pursue | EventKind::Rescued => String::new(),
            EventKind::Stall { cell } => format!("no allowed move from cell ({}, {})", cell.0, cell.1),
            EventKind::Failure => "robot broke down; its targets are reassigned".into(),
            EventKind::OutOfReach { cell } => format!(
                "no activity of the target reaches cell ({}, {}): given back until the world changes",
                cell.0, cell.1
            ),
            EventKind::Evade { cell } => format!(
                "a changing obstacle is about to cover cell ({}, {}): getting out of its way",
                cell.0, cell.1
            ),
            EventKind::Trapped { cell } => format!(
                "a changing obstacle is about to cover cell ({}, {}) and no way out is near",
                cell.0, cell.1
            ),
            EventKind::Collision {
                other,
                distance_m,
                broken_down,
            } => {
                let what = other.map_or_else(|| "an obstacle".to_string(), |j| format!("robot {j}"));
                let why = if *broken_down {
                    " (the robot had broken down)"
                } else {
                    ""
                };
                format!("{distance_m:.3} m from {what}{why}")
            }
            EventKind::Plan {
                segments,
                neurons,
                length_m,
            } => format!("{segments} segments via {neurons} feature neurons, {length_m:.2} m"),
            EventKind::Fallback {
                cause: FallbackCause::Plan(e),
            } => format!("{e:?}: climbs the field instead"),
            EventKind::Fallback {
                cause: FallbackCause::KeptFailing,
            } => "the plan kept failing: climbs the field instead".into(),
            EventKind::World(WorldChange::SuddenAppeared { index, cells }) => {
                format!("sudden obstacle {index} appeared ({cells} cells)")
            }
            EventKind::World(WorldChange::Door { index, open }) => {
                format!("door {index} {}", if *open { "opened" } else { "closed" })
            }
            EventKind::World(WorldChange::Disc { index, moving, at_m }) => {
                let what = if *moving { "started" } else { "stopped" };
                format!("moving obstacle {index} {what} at ({:.2}, {:.2})", at_m.0, at_m.1)
            }
            EventKind::Repair { added } => {
                format!("no way through the feature graph: repaired it, {added} neurons added")
            }
            EventKind::Deadlock { kind, robots } => format!("{} deadlock of robots {robots:?}", kind.name()),
            EventKind::Yield { to, cell } => {
                format!("steps aside to cell ({}, {}), out of robot {to}'s way", cell.0, cell.1)
            }
            EventKind::GiveBack { cell } => {
                format!(
                    "gives its target back in cell ({}, {}) to end a deadlock",
                    cell.0, cell.1
                )
            }
            EventKind::Swap { from } => match self.target {
                Some(c) => format!("takes target {c} over from robot {from} to end a deadlock"),
                None => format!("gives its target to robot {from} to end a deadlock"),
            },
            EventKind::DeadlockResolved { how, after_s } => {
                format!("deadlock over after {after_s:.1} s ({})", how.name())
            }
            EventKind::Livelock { moving_s, moved_m } => {
                format!("went back over its own way for {moving_s:.1} s ({moved_m:.1} m) without reaching its target (livelock)")
            }
        }
    }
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
    /// The robot the run's allocation first gave this target to (the activity comparison by default).
    pub first_assigned_to: Option<usize>,
    /// Why it was not rescued (None when it was).
    pub unrescued: Option<Unrescued>,
}

/// Why a target was not rescued, judged at the end of the run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Unrescued {
    /// Every robot had broken down.
    NoRobotLeft,
    /// No robot that could still move had a way to it in the world as it ended.
    Unreachable,
    /// Every robot that could still move had stalled on it and given it back.
    GivenUp,
    /// The run reached `max_time_s` first.
    TimeLimit,
}

impl Unrescued {
    /// The reason's name in results files.
    pub fn name(&self) -> &'static str {
        match self {
            Unrescued::NoRobotLeft => "no_robot_left",
            Unrescued::Unreachable => "unreachable",
            Unrescued::GivenUp => "given_up",
            Unrescued::TimeLimit => "time_limit",
        }
    }
}

/// Why a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EndReason {
    /// Every target was rescued.
    AllRescued,
    /// `max_time_s` was reached.
    TimeLimit,
    /// Every robot had broken down.
    NoRobotLeft,
    /// No robot could act any more: every one that can move had given up every target
    /// left, in a world that changes no more (nothing could lift the bans).
    NoneCanAct,
}

impl EndReason {
    /// The reason's name in results files.
    pub fn name(&self) -> &'static str {
        match self {
            EndReason::AllRescued => "all_rescued",
            EndReason::TimeLimit => "time_limit",
            EndReason::NoRobotLeft => "no_robot_left",
            EndReason::NoneCanAct => "none_can_act",
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Collision {
    pub time_s: f64,
    pub robot: usize,
    /// The other robot, or `None` for an obstacle.
    pub other: Option<usize>,
    pub distance_m: f64,
    /// The robot had broken down, and so had the other robot if there is one: nothing
    /// that could move was at fault (a moving obstacle, which follows its own course,
    /// ran into it).
    pub broken_down: bool,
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
    pub end_reason: EndReason,
    /// Smallest gap between a robot's footprint and an obstacle or the map border (m).
    pub min_clearance_m: f64,
    /// Neurons of one field (the whole grid) and the number of fields used.
    pub neurons: usize,
    pub fields: usize,
    /// The most bytes the targets' fields held at once (from their allocation sizes;
    /// a solver's working state while it solves apart): a steady field keeps 8 bytes a
    /// neuron, a field stepped by a budget 34 a padded neuron ([`crate::field::Field::bytes`]),
    /// a rescued target's none. Counted between periods: while the fields are solved
    /// again after a change of the world, each is held twice (the state before, which
    /// the new solve starts from, and the new one) until the new replaces it.
    pub field_bytes_peak: u64,
    pub neuron_updates: u64,
    /// Path distance (m) from robot i's start to target c: `distance_m[c][i]`.
    pub distance_m: Vec<Vec<f64>>,
    pub optimal_assignment: Vec<Option<usize>>,
    pub optimal_cost_m: f64,
    /// Cost on the same matrix of the activity comparison's first assignment.
    pub activity_cost_m: f64,
    /// Deadlocks found and how each ended (`sim/deadlock.rs`).
    pub deadlocks: Vec<Deadlock>,
    /// The longest a robot waited on another robot without a break (s).
    pub longest_wait_s: f64,
    /// Robots that went back over their own way on a pursuit (`sim/livelock.rs`).
    pub livelocks: Vec<Livelock>,
}

/// The wall-clock cost of a run (apart from its [`Outcome`], which a seed fixes).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Timings {
    /// Seconds spent on the fields, the assignment, the plans and the world's changes.
    pub compute_s: f64,
}

/// Progress reported once a period; return `false` to cancel the run.
#[derive(Debug, Clone, Copy)]
pub struct Progress {
    pub time_s: f64,
    pub max_time_s: f64,
    pub rescued: usize,
    pub targets: usize,
}
