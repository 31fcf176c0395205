//! The thresholds of Algorithm 2's channels, and the switches of our additions to it and
//! to Algorithm 3. [`FeatureParams::paper`] is the paper's method as printed with the
//! fixes its Algorithm 3 needs to run, every addition off; [`FeatureParams::printed`]
//! is the paper's method as printed, its Algorithm 3's loop too.

use crate::error::{check_range, Result};

/// Thresholds of the channels (distances in cells, angles in radians) and the switches
/// of our additions. The paper's rules are every addition switched off
/// ([`FeatureParams::paper`]); the default, our best, switches on every addition but
/// `connect_nearest` (a speed knob that costs length).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FeatureParams {
    /// Turning-angle channel threshold Th_theta (the paper leaves it open; 30 degrees).
    pub th_theta_rad: f64,
    /// Euclidean distance channel Th1 (paper: 3).
    pub th1: f64,
    /// Secondary distance fusion Th2 (paper: 5).
    pub th2: f64,
    /// Neurons with more than this many connections take part in the fusion (paper: 3).
    pub fusion_degree: usize,
    /// Our addition (`features/additions/chain.rs`): keep each robot's trajectory
    /// covered by a chain of feature neurons that see each other, and never fuse away a
    /// neuron whose neighbours would lose their connection. Without it the graph learned
    /// from turning points alone falls apart into pieces wherever two consecutive turns
    /// do not see each other.
    pub chain: bool,
    /// Our addition (`features/additions/repair.rs`), run once after learning by
    /// [`crate::features::FeatureSet::repair`]: join the parts of the feature graph that
    /// the trajectories left apart, and bridge its long detours.
    pub repair: bool,
    /// Our addition (`plan/additions/join.rs`): an end of a plan that sees no feature
    /// neuron looks this far (cells) for a way through non-negative cells to one that
    /// does, and ends this near each other are also joined by the shortest way through
    /// the box around them; 0 keeps the paper's rule (such a plan fails and the robot
    /// falls back to BINN).
    pub join_radius: usize,
    /// Our addition: a plan's ends join only the `connect_nearest` nearest feature
    /// neurons they see (0, the default, is the paper's rule: every one they see).
    /// Fewer sight lines to walk, at some cost to the length of the plan.
    pub connect_nearest: usize,
    /// Our addition (`plan/additions/corners.rs`): plans also route through the convex
    /// corners of the free space (every free cell with a blocked diagonal neighbour
    /// whose two orthogonal neighbours between are free: where a taut way bends), joined
    /// to every corner and neuron they see. With them no plan is longer than the
    /// 8-connected optimum through the same cells (property-tested, not proven). On by
    /// default: our best; off under the paper's rules (the paper plans over the learned
    /// neurons alone). With `connect_nearest` > 0 plans use the neurons alone.
    pub corners: bool,
    /// Our addition: plans over the feature matrix before the representativeness R_rep
    /// reaches 1. The paper establishes the matrix "upon completion of the feature
    /// learning process (R_rep = 1)" (Sec. IV-C); until then its robots climb the BINN
    /// field, which is what a plan does with this off ([`PlanFailure::Incomplete`](crate::plan::PlanFailure::Incomplete)).
    pub plan_incomplete: bool,
    /// Our addition: a robot that fell back to BINN tries the feature matrix again every
    /// control period, and follows it again as soon as it has a way (a moving obstacle
    /// that blocked the only edge has passed, or BINN has brought the robot to where the
    /// graph reaches). The paper's robot climbs BINN for the rest of the way.
    pub replan_after_fallback: bool,
    /// Our addition (`plan/mod.rs`): a plan's ends join every feature neuron they see
    /// (or their `connect_nearest` nearest), and the route is the best over all of
    /// them. Off is the paper's rule: each end is joined to its corresponding feature
    /// neuron only, the one that represents its cell (R_rep's representative: the
    /// nearest feature neuron it sees), and the loop runs between those two.
    pub join_visible: bool,
    /// Our addition (`plan/mod.rs`): a plan goes straight when start and goal see each
    /// other, and its route is shortened by string pulling (a vertex goes when its
    /// neighbours see each other). The paper's Algorithm 3 returns the loop's path as
    /// it is.
    pub string_pull: bool,
    /// Our addition (`features/learn.rs`): the secondary distance fusion removes a
    /// neighbour of an N_D only if every cell it represents still sees another feature
    /// neuron, so fusion never lowers R_rep. The paper removes it.
    pub fusion_guard: bool,
    /// Our addition (`field/safety.rs`): the channels and the connection checks read
    /// the safety landscape, equation (7) with the obstacles as its only inputs, so the
    /// learned set does not depend on where the targets were. Off is the paper's rule:
    /// they read the landscape (7) the robots climb, with the targets of the moment as
    /// its excitatory inputs (the targets still waiting during a mission, a plan's goal
    /// afterwards), brought there by [`crate::features::FeatureSet::aim`].
    pub safety_landscape: bool,
    /// The paper's Algorithm 3 loop exactly as printed (`plan/printed.rs`): from
    /// f_target with `C(f_start) = 0` and every other cost infinite, `f_curr` moving to
    /// each neighbour it improves. As printed it never relaxes a neighbour (the cost at
    /// f_target is infinite), so it ends only where f_target is f_start; the plan then
    /// fails with [`PlanFailure::DoesNotTerminate`](crate::plan::PlanFailure::DoesNotTerminate)
    /// instead of spinning. Off (the fix it needs to run): the loop is read as the
    /// Dijkstra it describes, from f_target with `C(f_target) = 0`, `f_curr` the open
    /// neuron of least cost. Only acts where `join_visible` is off.
    pub loop_as_printed: bool,
}

impl Default for FeatureParams {
    fn default() -> Self {
        Self {
            chain: true,
            repair: true,
            join_radius: 60,
            corners: true,
            plan_incomplete: true,
            replan_after_fallback: true,
            join_visible: true,
            string_pull: true,
            fusion_guard: true,
            safety_landscape: true,
            ..Self::paper()
        }
    }
}

impl FeatureParams {
    /// The paper's method as printed, with the fix its Algorithm 3 needs to run (the
    /// loop read as a Dijkstra from f_target): its thresholds (Th_theta, which it
    /// leaves open, at 30 degrees) and every addition of ours off.
    pub fn paper() -> Self {
        Self {
            th_theta_rad: std::f64::consts::PI / 6.0,
            th1: 3.0,
            th2: 5.0,
            fusion_degree: 3,
            chain: false,
            repair: false,
            join_radius: 0,
            connect_nearest: 0,
            corners: false,
            plan_incomplete: false,
            replan_after_fallback: false,
            join_visible: false,
            string_pull: false,
            fusion_guard: false,
            safety_landscape: false,
            loop_as_printed: false,
        }
    }

    /// The paper's method exactly as printed, Algorithm 3's loop too
    /// ([`FeatureParams::loop_as_printed`]).
    pub fn printed() -> Self {
        Self {
            loop_as_printed: true,
            ..Self::paper()
        }
    }

    /// Whether these are the paper's rules (every addition off, whatever the thresholds
    /// and however the loop is read).
    pub fn is_paper(&self) -> bool {
        !self.chain
            && !self.repair
            && self.join_radius == 0
            && self.connect_nearest == 0
            && !self.corners
            && !self.plan_incomplete
            && !self.replan_after_fallback
            && !self.join_visible
            && !self.string_pull
            && !self.fusion_guard
            && !self.safety_landscape
    }

    pub fn validate(&self) -> Result<()> {
        check_range("th_theta_rad", self.th_theta_rad, 0.0, std::f64::consts::PI)?;
        check_range("th1", self.th1, 0.0, 1e9)?;
        check_range("th2", self.th2, 0.0, 1e9)?;
        Ok(())
    }
}
