//! The targets' fields: one per unrescued target. Under a compute budget a field is
//! the model itself, stepped every period; under the steady compute model it is solved
//! to its steady state and kept as the order of its activities (8 bytes a neuron,
//! [`SteadyField`]), the solver's state dropped. With `where_read` (our addition) a
//! steady field is solved only down to where robots read it, and further down when a
//! read goes below what it knows (`field/partial.rs`). A rescued target's field is
//! released.

use std::cell::RefCell;

use rayon::prelude::*;

use crate::error::Result;
use crate::field::partial::{margin, Reach};
use crate::field::{ActivityKey, Field, FieldParams, SteadyField};
use crate::grid::{Cell, Grid};

/// The field of one target, as the compute model keeps it.
#[derive(Debug, Clone)]
pub(super) enum TargetField {
    /// Stepped by the compute budget.
    Live(Box<Field>),
    /// Solved to its steady state; what robots read of it.
    Steady(SteadyField),
    /// Solved to its steady state where robots read it, solved further down by a read
    /// below what it knows ([`TargetField::reach`]).
    WhereRead(RefCell<SteadyField>),
    /// Its target is rescued: nothing is kept.
    Released,
}

/// What a field solved where read is solved again from: the world, the field's
/// parameters, its target and the tolerance.
#[derive(Debug, Clone, Copy)]
pub(super) struct Solve<'g> {
    pub(super) plan: &'g Grid,
    pub(super) params: FieldParams,
    pub(super) target: Cell,
    pub(super) tolerance: f64,
}

impl TargetField {
    /// The key of `c`'s activity; for a field solved where read, below every key it
    /// knows where `c` is below its floor (see [`TargetField::reach`]).
    pub(super) fn key(&self, c: Cell) -> ActivityKey {
        match self {
            Self::Live(f) => f.key(c),
            Self::Steady(s) => s.key(c),
            Self::WhereRead(s) => s.borrow().key(c),
            Self::Released => ActivityKey::NONE,
        }
    }

    /// Whether the field knows what `reach` asks (all but a field solved where read
    /// know everything).
    pub(super) fn reaches(&self, reach: Reach) -> bool {
        match self {
            Self::WhereRead(s) => {
                let s = s.borrow();
                s.is_whole() || reach.met_by(&s)
            }
            _ => true,
        }
    }

    /// A field solved where read solved further down until it knows what `reach` asks
    /// (no change for the others). Returns the neuron updates that took.
    pub(super) fn reach(&self, at: Solve, reach: Reach) -> Result<u64> {
        let Self::WhereRead(s) = self else { return Ok(0) };
        if self.reaches(reach) {
            return Ok(0);
        }
        let deeper = 1.5 * s.borrow().stop() - margin(at.tolerance, &at.params);
        let (f, r, _) = SteadyField::solve_where_read(
            at.plan,
            at.params,
            at.target,
            reach,
            Some(deeper),
            at.tolerance,
            100_000,
        )?;
        *s.borrow_mut() = f;
        Ok(r.updates)
    }

    /// The command neuron (12) from `from` among the neighbours `allowed` accepts (of a
    /// field solved where read, exact where it knows `from`: [`TargetField::reach`]
    /// first).
    pub(super) fn command_neuron(&self, from: Cell, allowed: impl Fn(Cell, i64, i64) -> bool) -> Option<Cell> {
        match self {
            Self::Live(f) => f.command_neuron(from, allowed),
            Self::Steady(s) => s.command_neuron(from, allowed),
            Self::WhereRead(s) => s.borrow().command_neuron(from, allowed),
            Self::Released => None,
        }
    }

    /// Bytes the field holds (from its allocation sizes).
    pub(super) fn bytes(&self) -> u64 {
        match self {
            Self::Live(f) => f.bytes(),
            Self::Steady(s) => s.bytes(),
            Self::WhereRead(s) => s.borrow().bytes(),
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
    solve_each(targets, |tc| {
        let mut f = Field::new(plan, params)?;
        f.set_targets(&[tc])?;
        let r = f.solve_steady(tolerance, 100_000)?;
        Ok((TargetField::Steady(SteadyField::of(&f)), r.sweeps as u64))
    })
}

/// Each target's steady field solved where read: down to the highest of the robots'
/// cells `robots` (the assignment's read), side by side. Returns them with the neuron
/// updates they took together.
pub(super) fn fields_where_read(
    plan: &Grid,
    params: FieldParams,
    targets: &[Cell],
    robots: &[Cell],
    tolerance: f64,
) -> Result<(Vec<TargetField>, u64)> {
    solve_each(targets, |tc| {
        let (s, r, _) = SteadyField::solve_where_read(plan, params, tc, Reach::Any(robots), None, tolerance, 100_000)?;
        Ok((TargetField::WhereRead(RefCell::new(s)), r.updates))
    })
}

/// `solve` for each target's cell, side by side: the fields, and the sum of the
/// counts they came with.
fn solve_each(
    targets: &[Cell],
    solve: impl Fn(Cell) -> Result<(TargetField, u64)> + Sync,
) -> Result<(Vec<TargetField>, u64)> {
    let solved = targets.par_iter().map(|&tc| solve(tc)).collect::<Result<Vec<_>>>()?;
    let count = solved.iter().map(|(_, n)| n).sum();
    Ok((solved.into_iter().map(|(f, _)| f).collect(), count))
}

/// Brings the steady fields `fields` (each with its target's cell) to the world `plan`
/// after the cells `changed` changed, side by side: each in place by relaxation over
/// the neurons the change reaches ([`SteadyField::settle`]: the work follows what
/// changed), or where that declines (a change that may cut a region off) solved again
/// from it over the whole map ([`Field::solve_steady_after`]). A field solved where
/// read that knows only part of the map is kept as it is where no changed cell can
/// move what it knows ([`SteadyField::moved_by`]), and otherwise settled in place as
/// it was solved (its neurons held at rest stay so) or, where that declines, solved
/// where read again from its first pass's stop. Returns the neuron updates they took together.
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
            let kept = match field {
                TargetField::Steady(s) => s,
                TargetField::WhereRead(s) => s.get_mut(),
                _ => return Ok(0),
            };
            if !kept.is_whole() && !changed.iter().any(|&c| kept.moved_by(c)) {
                return Ok(0);
            }
            if let Some(r) = kept.settle(plan, &params, &target, changed, tolerance, 100_000)? {
                return Ok(r.updates);
            }
            let (s, updates) = if kept.is_whole() {
                let mut f = Field::new(plan, params)?;
                f.set_targets(&target)?;
                let r = f.solve_steady_after(kept, changed, tolerance, 100_000)?;
                (SteadyField::of(&f), r.updates)
            } else {
                let stop = Some(kept.stop());
                let (s, r, _) =
                    SteadyField::solve_where_read(plan, params, *tc, Reach::Any(&[]), stop, tolerance, 100_000)?;
                (s, r.updates)
            };
            *kept = s;
            Ok(updates)
        })
        .collect::<Result<Vec<u64>>>()?;
    Ok(updates.into_iter().sum())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testkit::{sealed, walled_room};

    /// A field solved where read near its target on a large room is kept through a
    /// change far from it (no updates, the same keys), and settled in place at a change
    /// beside what it knows: then it still knows only part of the map, the robot's cell
    /// among it, as the whole solve of the changed world has it, for fewer updates than
    /// that solve took, the neurons its solve held at rest still held so.
    #[test]
    fn a_field_solved_where_read_is_kept_through_changes_that_cannot_move_it_only() {
        let n = 160;
        let mut g = walled_room(n);
        let params = sealed(10.0);
        let (target, robot, tol) = ((20, 20), (26, 20), 1e-6);
        let (mut fields, _) = fields_where_read(&g, params, &[target], &[robot], tol).unwrap();
        let TargetField::WhereRead(s) = &fields[0] else {
            panic!("not solved where read")
        };
        let before = s.borrow().clone();
        assert!(!before.is_whole() && before.known(robot).is_some());
        let far = (140, 140);
        assert!(!before.moved_by(far) && before.moved_by((24, 24)));
        g.set_blocked(far, true);
        let updates = settle_fields(&g, params, &mut [(&mut fields[0], target)], &[far], tol).unwrap();
        let TargetField::WhereRead(s) = &fields[0] else {
            panic!("not solved where read")
        };
        assert_eq!((updates, &*s.borrow()), (0, &before));
        g.set_blocked((24, 24), true);
        let updates = settle_fields(&g, params, &mut [(&mut fields[0], target)], &[(24, 24)], tol).unwrap();
        let mut f = Field::new(&g, params).unwrap();
        f.set_targets(&[target]).unwrap();
        let r = f.solve_steady(tol, 100_000).unwrap();
        let TargetField::WhereRead(s) = &fields[0] else {
            panic!("not solved where read")
        };
        let s = s.borrow();
        assert!(!s.is_whole() && s.known(robot).is_some() && *s != before);
        assert!(
            updates > 0 && updates < r.updates,
            "{updates} updates against {}",
            r.updates
        );
        // a set neuron beside the neurons held at rest, blocked and freed again: those
        // are still held so (the first pass that sets it again stops there)
        let cells = || (0..n * n).map(|k| (k % n, k / n));
        let held = |f: &SteadyField, c: Cell| f.solved(c).is_none();
        let edge = cells()
            .find(|&(i, j)| {
                s.solved((i, j)).is_some_and(|k| k.ln_positive().is_some())
                    && i > 0
                    && !g.is_blocked((i - 1, j))
                    && held(&s, (i - 1, j))
            })
            .unwrap();
        let was = s.clone();
        drop(s);
        for blocked in [true, false] {
            g.set_blocked(edge, blocked);
            settle_fields(&g, params, &mut [(&mut fields[0], target)], &[edge], tol).unwrap();
        }
        let TargetField::WhereRead(s) = &fields[0] else {
            panic!("not solved where read")
        };
        let s = s.borrow();
        assert!(s.solved(edge).is_some_and(|k| k.ln_positive().is_some()));
        for c in cells().filter(|&c| held(&was, c)) {
            assert!(held(&s, c), "{c:?} held at rest no longer");
        }
        for j in 0..n {
            for i in 0..n {
                if let Some(l) = s.known((i, j)).and_then(|k| k.ln_positive()) {
                    let w = f.key((i, j)).ln_positive().unwrap();
                    assert!((l - w).abs() < 1e-4, "({i}, {j}): ln {l} against {w}");
                }
            }
        }
    }
}
