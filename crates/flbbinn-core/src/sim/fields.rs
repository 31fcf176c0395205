//! The targets' fields: one per unrescued target. Under a compute budget a field is
//! the model itself, stepped every period; under the steady compute model it is solved
//! to its steady state and kept as the order of its activities (8 bytes a neuron,
//! [`SteadyField`]), the solver's state dropped. A rescued target's field is released.

use rayon::prelude::*;

use crate::error::Result;
use crate::field::{ActivityKey, Field, FieldParams, SteadyField};
use crate::grid::{Cell, Grid};

/// The field of one target, as the compute model keeps it.
#[derive(Debug, Clone)]
pub(super) enum TargetField {
    /// Stepped by the compute budget.
    Live(Box<Field>),
    /// Solved to its steady state; what robots read of it.
    Steady(SteadyField),
    /// Its target is rescued: nothing is kept.
    Released,
}

impl TargetField {
    pub(super) fn key(&self, c: Cell) -> ActivityKey {
        match self {
            Self::Live(f) => f.key(c),
            Self::Steady(s) => s.key(c),
            Self::Released => ActivityKey::NONE,
        }
    }

    /// The command neuron (12) from `from` among the neighbours `allowed` accepts.
    pub(super) fn command_neuron(&self, from: Cell, allowed: impl Fn(Cell, i64, i64) -> bool) -> Option<Cell> {
        match self {
            Self::Live(f) => f.command_neuron(from, allowed),
            Self::Steady(s) => s.command_neuron(from, allowed),
            Self::Released => None,
        }
    }

    /// Bytes the field holds (from its allocation sizes).
    pub(super) fn bytes(&self) -> u64 {
        match self {
            Self::Live(f) => f.bytes(),
            Self::Steady(s) => s.bytes(),
            Self::Released => 0,
        }
    }
}

/// A field stepped by the budget for each target, at rest.
pub(super) fn live_fields(plan: &Grid, params: FieldParams, targets: &[Cell]) -> Result<Vec<TargetField>> {
    targets
        .iter()
        .map(|&tc| {
            let mut f = Field::new(plan, params)?;
            f.set_targets(&[tc])?;
            Ok(TargetField::Live(Box::new(f)))
        })
        .collect()
}

/// The steady state of each target's field in the world `plan`, solved side by side
/// (rayon; a solver's state lives only while it solves); returns them with the sweeps
/// they took together.
pub(super) fn steady_fields(
    plan: &Grid,
    params: FieldParams,
    targets: &[Cell],
    tolerance: f64,
) -> Result<(Vec<TargetField>, u64)> {
    let solved = targets
        .par_iter()
        .map(|&tc| {
            let mut f = Field::new(plan, params)?;
            f.set_targets(&[tc])?;
            let r = f.solve_steady(tolerance, 100_000)?;
            Ok((TargetField::Steady(SteadyField::of(&f)), r.sweeps as u64))
        })
        .collect::<Result<Vec<_>>>()?;
    let sweeps = solved.iter().map(|(_, s)| s).sum();
    Ok((solved.into_iter().map(|(f, _)| f).collect(), sweeps))
}

/// Brings the steady fields `fields` (each with its target's cell) to the world `plan`
/// after the cells `changed` changed, side by side: each in place over a box round the
/// change ([`SteadyField::settle`]: the work follows what changed), or where that
/// declines (a change that may cut a region off) solved again from it over the whole
/// map ([`Field::solve_steady_after`]). Returns the neuron updates they took together.
pub(super) fn settle_fields(
    plan: &Grid,
    params: FieldParams,
    fields: &mut [(&mut TargetField, Cell)],
    changed: &[Cell],
    tolerance: f64,
) -> Result<u64> {
    let updates = fields
        .par_iter_mut()
        .map(|(field, tc)| {
            let target = [*tc];
            if let TargetField::Steady(s) = field {
                if let Some(r) = s.settle(plan, &params, &target, changed, tolerance, 100_000)? {
                    return Ok(r.updates);
                }
            }
            let mut f = Field::new(plan, params)?;
            f.set_targets(&target)?;
            let r = match field {
                TargetField::Steady(s) => f.solve_steady_after(s, changed, tolerance, 100_000)?,
                _ => f.solve_steady(tolerance, 100_000)?,
            };
            **field = TargetField::Steady(SteadyField::of(&f));
            Ok(r.updates)
        })
        .collect::<Result<Vec<u64>>>()?;
    Ok(updates.into_iter().sum())
}
