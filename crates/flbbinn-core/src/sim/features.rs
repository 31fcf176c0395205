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
    pub(super) fn plan(&mut self, start: Cell, goal: Cell) -> std::result::Result<Plan, PlanFailure> {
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
