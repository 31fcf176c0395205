//! A feature set that a run learns into (Algorithm 2) or plans over (Algorithm 3).

use crate::features::FeatureSet;
use crate::field::Field;
use crate::grid::Cell;
use crate::plan::{Plan, PlanFailure, PlanIndex};

/// A feature set used during a run, on the run's planning grid, with its checks reading
/// `landscape` (see [`crate::field::safety_field`]). With `learn`, every cell a robot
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
    /// The neurons each repair during the run added (see [`Features::plan`]).
    pub repairs: Vec<usize>,
    /// The set's versions after the last repair during the run.
    repaired_at: Option<(u64, u64)>,
}

impl<'a> Features<'a> {
    /// A set that the run learns into (`learn`) and plans over (`plan`).
    pub fn new(
        set: &'a mut FeatureSet,
        index: &'a mut PlanIndex,
        landscape: &'a mut Field,
        learn: bool,
        plan: bool,
    ) -> Self {
        Self {
            set,
            index,
            landscape,
            learn,
            plan,
            history: Vec::new(),
            changes: Vec::new(),
            recorded: Default::default(),
            repairs: Vec::new(),
            repaired_at: None,
        }
    }

    /// Learning only: the robots climb the field and the set learns from their poses.
    pub fn learning(set: &'a mut FeatureSet, index: &'a mut PlanIndex, landscape: &'a mut Field) -> Self {
        Self::new(set, index, landscape, true, false)
    }

    /// Planning only: the robots follow feature-matrix plans; the set stays as it is
    /// (but for the repairs below).
    pub fn planning(set: &'a mut FeatureSet, index: &'a mut PlanIndex, landscape: &'a mut Field) -> Self {
        Self::new(set, index, landscape, false, true)
    }

    /// Algorithm 3 over the set, from `start` to `goal` (cells of the planning grid).
    /// With [`FeatureParams::repair`](crate::features::FeatureParams::repair) (ours), a
    /// plan that finds no way first repairs the set, once for each state of it (a change
    /// of the world that cut the graph's only way is bridged round through
    /// non-negative cells), and tries again; the paper's rules fall back to BINN.
    pub(super) fn plan(&mut self, start: Cell, goal: Cell) -> std::result::Result<Plan, PlanFailure> {
        let first = crate::plan::plan(self.set, self.index, self.landscape, start, goal);
        if first != Err(PlanFailure::NoPath)
            || !self.set.params().repair
            || self.repaired_at == Some(self.set.versions())
        {
            return first;
        }
        let added = self.set.repair(self.landscape);
        self.repaired_at = Some(self.set.versions());
        self.repairs.push(added);
        if added == 0 {
            return first;
        }
        crate::plan::plan(self.set, self.index, self.landscape, start, goal)
    }

    /// Records the set's changes since the last call at time `t`, and its R_rep.
    pub(super) fn record(&mut self, t: f64) {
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
