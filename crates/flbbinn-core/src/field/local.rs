//! The steady state of a field after a local change of its world, solved in place on
//! the activities a [`SteadyField`] keeps: the work follows what changed, not the
//! map's area.
//!
//! The neurons the change lets activity reach that had none (a freed cell, a room
//! behind a door that opened) are set first, highest activity first, each from its
//! neighbours already set, as the cold solve's first pass does; then the neurons the
//! change reaches are relaxed (`field/relax.rs`): a neuron is updated only while its
//! neighbours' changes since its last update may have moved it by more than half the
//! tolerance, highest activity first, until none is due. Every neuron is then within
//! half the tolerance of its steady value given its neighbours. Until session 23 this
//! was the warm solve's sparse sweeps (`field/excite.rs`) over a box round the change
//! that grew while the change reached its border; building and sorting that box took
//! most of a settle's time once it grew to the far side of what a field set, and the
//! relaxation visits the neurons the change reaches only (docs/design.md).
//!
//! A field solved where read (`field/partial.rs`) is settled over the neurons its
//! solve set, those it held at rest kept at rest; what it knows is then worked out
//! again from its ring's bound, as after its solve, over the cells round those the
//! settle changed where the ring's highest neuron is not among them and the boxes of
//! what it set and knows keep their borders (else over its box; the same either way).
//!
//! Where the change could cut the targets off from part of the map (a door closing, a
//! disc filling a corridor), the neurons cut off must fall to rest, which sweeps never
//! reach. Whether it can is decided locally: the change cuts nothing when the free
//! neurons round the newly blocked cells that carried activity still reach each other
//! within two cells of them, through neurons not held at rest. Where it may, the
//! settle finds what no longer reaches a target through the neurons the field set (a
//! pass over its box: the whole map for a whole field) and sets it to rest, its steady
//! state where free space decays (`partial::applies`; for a field solved where read,
//! with the held neurons at rest). Where free space does not decay a region cut off
//! may keep activity of its own, and a whole field declines: a solve over the whole
//! map ([`Field::solve_steady_after`](super::Field::solve_steady_after)) is needed.
//! Until session 23 a whole field declined on every change that may cut.

use std::collections::HashMap;

use super::excite::{from_ln, order_key, to_ln, Excitation, ZERO_E};
use super::kernel::sealed;
use super::partial::{margin, round, Known, SetNeurons};
use super::relax::{relax, Neurons};
use super::{ActivityKey, FieldParams, SteadyField, SteadyReport};
use crate::error::{Error, Result};
use crate::grid::{bounding_box, Cell, Grid, NEIGHBORS8};
use crate::search::MinItem as HeapItem;

/// The field's inputs as the grid and the targets give them.
struct Inputs<'a> {
    grid: &'a Grid,
    targets: &'a [Cell],
    seal: bool,
}

impl Inputs<'_> {
    /// Blocked, with the cells off the map counted free (the field's padding holds
    /// no activity and seals no corner).
    fn blocked_at(&self, x: i64, y: i64) -> bool {
        self.grid.contains(x, y) && self.grid.is_blocked((x as usize, y as usize))
    }

    /// The neighbours of `c` the kernel reads, in the kernel's order ([`NEIGHBORS8`]):
    /// none off the map or, with the seal, across a blocked corner ([`sealed`]).
    fn kernel(&self, c: Cell) -> [Option<Cell>; 8] {
        let (x, y) = (c.0 as i64, c.1 as i64);
        let mut out = NEIGHBORS8.map(|(dx, dy)| {
            let (nx, ny) = (x + dx, y + dy);
            self.grid.contains(nx, ny).then_some((nx as usize, ny as usize))
        });
        if self.seal {
            let (e, w) = (self.blocked_at(x + 1, y), self.blocked_at(x - 1, y));
            let (n, s) = (self.blocked_at(x, y + 1), self.blocked_at(x, y - 1));
            for (slot, closed) in sealed(e, w, n, s) {
                if closed {
                    out[slot] = None;
                }
            }
        }
        out
    }
}

/// A rectangle of cells `lo..=hi` with one value per cell.
struct Boxed<T> {
    lo: Cell,
    hi: Cell,
    data: Vec<T>,
}

impl<T: Copy> Boxed<T> {
    fn new(lo: Cell, hi: Cell, v: T) -> Self {
        Self {
            lo,
            hi,
            data: vec![v; (hi.0 + 1 - lo.0) * (hi.1 + 1 - lo.1)],
        }
    }
    fn slot(&self, c: Cell) -> Option<usize> {
        (c.0 >= self.lo.0 && c.0 <= self.hi.0 && c.1 >= self.lo.1 && c.1 <= self.hi.1)
            .then(|| (c.1 - self.lo.1) * (self.hi.0 + 1 - self.lo.0) + c.0 - self.lo.0)
    }
    fn get(&self, c: Cell) -> Option<T> {
        self.slot(c).map(|k| self.data[k])
    }
    fn cells(&self) -> impl Iterator<Item = Cell> + '_ {
        (self.lo.1..=self.hi.1).flat_map(move |j| (self.lo.0..=self.hi.0).map(move |i| (i, j)))
    }
}

impl SteadyField {
    /// Brings this steady state (of a field with `params`, its targets `targets`) to
    /// the steady state after the cells `changed` changed in `grid` (blocked or freed;
    /// `grid` is the world now), in place, by relaxation over the neurons the change
    /// reaches (see the module's notes; the report's `sweeps` is the most updates one
    /// neuron took). A field solved where read (`field/partial.rs`) is settled as it
    /// was solved: the neurons its solve held at rest stay so (as do the cells off its
    /// box) and what it knows is worked out again from its ring. The neurons a change
    /// cut off from the targets fall to rest.
    /// `Ok(None)` where this does not apply, and nothing is changed: lateral
    /// inhibition or parameters under which an obstacle could turn positive, no target
    /// free, a target among the changed cells, or a change that may cut neurons off
    /// from the targets where free space does not decay (`partial::applies`);
    /// [`Field::solve_steady_after`](super::Field::solve_steady_after) then solves over
    /// the whole map (or a field solved where read is solved so again).
    pub fn settle(
        &mut self,
        grid: &Grid,
        params: &FieldParams,
        targets: &[Cell],
        changed: &[Cell],
        tol: f64,
        max_sweeps: usize,
    ) -> Result<Option<SteadyReport>> {
        crate::error::check_range("tol", tol, 0.0, 1.0)?;
        params.validate()?;
        let (w, h) = (self.width(), self.height());
        if grid.width() != w || grid.height() != h {
            return Err(Error::InvalidGrid(format!(
                "a {w} x {h} steady field for a {} x {} grid",
                grid.width(),
                grid.height()
            )));
        }
        for &c in targets.iter().chain(changed) {
            grid.check_cell("cell", c.0 as i64, c.1 as i64)?;
        }
        let inputs = Inputs {
            grid,
            targets,
            seal: params.seal_corners,
        };
        if !Excitation::applies_to(params)
            || !targets.iter().any(|&t| !grid.is_blocked(t))
            || changed.iter().any(|c| targets.contains(c))
        {
            return Ok(None);
        }
        let cut = self.may_cut(&inputs, changed);
        if cut && !super::partial::applies(params) {
            // (a region cut off may sustain activity of its own)
            return Ok(None);
        }
        if changed.is_empty() {
            return Ok(Some(SteadyReport {
                sweeps: 0,
                max_change: 0.0,
                converged: true,
                updates: 0,
            }));
        }
        let x = Excitation::with(params, 0);
        // newly blocked cells hold no activity until the obstacles are set at the end;
        // freed ones hold none until the first pass
        for &c in changed {
            self.set_solved(c, ActivityKey::NONE);
        }
        let mut changed = changed.to_vec();
        if cut {
            // what the change cut off falls to rest
            changed.extend(self.cut_off(&inputs));
        }
        let changed = &changed[..];
        let fresh = self.first_pass(&inputs, &x, changed);
        let seeds: Vec<Cell> = changed.iter().chain(&fresh).copied().collect();
        let mut touched: Vec<Cell> = changed.to_vec();
        // the neurons the change reaches, no box round it
        let due = seeds.iter().flat_map(|&c| std::iter::once(c).chain(around(grid, c)));
        let settled = Settled {
            field: self,
            inputs: &inputs,
        };
        let (moved, report) = relax(&settled, params, due, tol, max_sweeps);
        for (c, v) in moved {
            self.set_solved(c, key_of(v));
            touched.push(c);
        }
        // the obstacles beside what changed take their value from the final neighbours
        let (lo, hi) = grid.grown(bounding_box(&touched), 1);
        let mut set = Boxed::new(lo, hi, false);
        for &c in &touched {
            for n in std::iter::once(c).chain(around(grid, c)) {
                let Some(k) = set.slot(n) else { continue };
                if grid.is_blocked(n) && !set.data[k] {
                    set.data[k] = true;
                    let key = self.obstacle(&inputs, params, n);
                    self.set_solved(n, key);
                }
            }
        }
        if !self.is_whole() {
            // (the first pass set the fresh neurons before the relaxation's were kept)
            touched.extend(&fresh);
            self.know_again(&inputs, params, tol, &touched);
        }
        Ok(Some(report))
    }

    /// What a field solved where read knows after it was settled in place, the cells
    /// `touched` changed (their activity, or blocked or freed): the bound of its ring
    /// again, from its neurons as they settled (`field/partial.rs`). Worked out round
    /// those cells where the ring's highest neuron and the boxes allow it
    /// ([`Known::again`]), else over its box; the same either way.
    fn know_again(&mut self, inputs: &Inputs, params: &FieldParams, tol: f64, touched: &[Cell]) {
        let Some(within) = self.key_box() else { return };
        let d = margin(tol, params);
        let old = self.bound();
        let settled = Settled { field: self, inputs };
        let again = old.and_then(|b| Known::again(&settled, params, d, within, &b, touched));
        let Some(known) = again.or_else(|| Known::of(&settled, params, d, within)) else {
            return;
        };
        // the same floor and box of what is above it: what it knows changed round the
        // touched cells only
        let kept = old.and_then(|b| known.above_kept(&settled, &b, touched));
        let bound = if kept.is_some() {
            let marks = known.knows(&settled, kept);
            let zone: Vec<(Cell, bool)> = round(touched, within).into_iter().map(|c| (c, marks(c))).collect();
            drop(marks);
            for (c, k) in zone {
                self.set_knows(c, k);
            }
            known.bound(kept)
        } else {
            let above = known.above(&settled);
            let marks = known.knows(&settled, above);
            let cells = Boxed::new(within.0, within.1, ());
            let knows: Vec<bool> = cells.cells().map(&marks).collect();
            drop(marks);
            self.set_known(|c| cells.slot(c).is_some_and(|k| knows[k]));
            known.bound(above)
        };
        self.set_bounds(known.floor, known.moved, bound);
    }

    /// The steady value of free neuron `c` given its neighbours' activities as the
    /// field holds them (`target`: with the target's input).
    fn steady_at(&self, inputs: &Inputs, x: &Excitation, c: Cell, target: bool) -> (f64, i32) {
        x.value_of(
            inputs.kernel(c).map(|n| n.map_or((0.0, ZERO_E), |n| self.value(n))),
            target,
        )
    }

    /// A neuron's activity as the relaxation holds it (no activity at or below zero).
    fn value(&self, c: Cell) -> (f64, i32) {
        match self.ln_solved(c) {
            Some(l) => from_ln(l),
            None => (0.0, ZERO_E),
        }
    }

    /// ln of the positive activity the solve left at `c` (known or not: a field solved
    /// where read is settled as it was solved, `field/partial.rs`).
    fn ln_solved(&self, c: Cell) -> Option<f64> {
        self.solved(c).and_then(|k| k.ln_positive())
    }

    /// Whether the solve held `c` at rest (a field solved where read, beyond the
    /// neurons it set): it stays so.
    fn held(&self, c: Cell) -> bool {
        self.solved(c).is_none()
    }

    /// The steady value of obstacle `c` from its neighbours, as the field's kernel
    /// gives it (`(B S - D E) / (A + S + E)` with `S` the weighted positive activity
    /// around it, in plain f64).
    fn obstacle(&self, inputs: &Inputs, p: &FieldParams, c: Cell) -> ActivityKey {
        let wd = p.mu * std::f64::consts::FRAC_1_SQRT_2;
        let mut se = 0.0;
        for (slot, n) in inputs.kernel(c).into_iter().enumerate() {
            let z = n.and_then(|n| self.ln_solved(n)).map_or(0.0, f64::exp);
            se += if slot < 4 { p.mu } else { wd } * z;
        }
        ActivityKey::of_non_positive((p.b * se - p.d * p.e) / (p.a + se + p.e))
    }

    /// Whether blocking the newly blocked cells of `changed` may cut neurons off from
    /// the targets: the free neurons round them that carried activity do not all reach
    /// each other within two cells of them.
    fn may_cut(&self, inputs: &Inputs, changed: &[Cell]) -> bool {
        let grid = inputs.grid;
        let closed: Vec<Cell> = changed
            .iter()
            .copied()
            .filter(|&c| grid.is_blocked(c) && self.ln_solved(c).is_some())
            .collect();
        if closed.is_empty() {
            return false;
        }
        let mut ring: Vec<Cell> = closed
            .iter()
            .flat_map(|&c| around(grid, c))
            .filter(|&n| !grid.is_blocked(n) && self.ln_solved(n).is_some())
            .collect();
        ring.sort_unstable();
        ring.dedup();
        if ring.len() <= 1 {
            return false;
        }
        let seen = self.reached(inputs, grid.grown(bounding_box(&closed), 2), [ring[0]]);
        ring.iter().any(|&c| seen.get(c) != Some(true))
    }

    /// The cells of the box `lo..=hi` that the cells `from` (inside it) reach through
    /// free neurons not held at rest (held ones carry no activity), `from` among them.
    fn reached(&self, inputs: &Inputs, (lo, hi): (Cell, Cell), from: impl IntoIterator<Item = Cell>) -> Boxed<bool> {
        let grid = inputs.grid;
        let mut seen = Boxed::new(lo, hi, false);
        let mut stack = Vec::new();
        for c in from {
            if let Some(k) = seen.slot(c).filter(|&k| !seen.data[k]) {
                seen.data[k] = true;
                stack.push(c);
            }
        }
        while let Some(c) = stack.pop() {
            for n in inputs.kernel(c).into_iter().flatten() {
                if grid.is_blocked(n) || self.held(n) {
                    continue;
                }
                if let Some(k) = seen.slot(n).filter(|&k| !seen.data[k]) {
                    seen.data[k] = true;
                    stack.push(n);
                }
            }
        }
        seen
    }

    /// The neurons that hold activity but reach no target any more through neurons
    /// that are neither obstacles nor held at rest (for a field solved where read,
    /// whatever ways run through those held): set to no activity, their steady state
    /// (with the held ones at rest), and returned. (Where the settle calls it free
    /// space decays, so no region without a target sustains activity:
    /// `partial::applies`.)
    fn cut_off(&mut self, inputs: &Inputs) -> Vec<Cell> {
        let Some((lo, hi)) = self.key_box() else {
            return Vec::new();
        };
        let grid = inputs.grid;
        let targets = inputs
            .targets
            .iter()
            .copied()
            .filter(|&t| !grid.is_blocked(t) && !self.held(t));
        let seen = self.reached(inputs, (lo, hi), targets);
        let cut: Vec<Cell> = seen
            .cells()
            .zip(&seen.data)
            .filter(|&(c, &reached)| !reached && !grid.is_blocked(c) && self.ln_solved(c).is_some())
            .map(|(c, _)| c)
            .collect();
        for &c in &cut {
            self.set_solved(c, ActivityKey::NONE);
        }
        cut
    }

    /// The first pass over the neurons the change lets activity reach that had none
    /// (a freed cell, a room behind a door that opened): highest activity first, each
    /// set from its neighbours already set. Returns them.
    fn first_pass(&mut self, inputs: &Inputs, x: &Excitation, changed: &[Cell]) -> Vec<Cell> {
        let grid = inputs.grid;
        let value = |f: &Self, c: Cell| f.steady_at(inputs, x, c, false);
        let mut heap = std::collections::BinaryHeap::new();
        let mut best = HashMap::new();
        let mut push = |f: &Self, heap: &mut std::collections::BinaryHeap<HeapItem>, c: Cell| {
            let v = value(f, c);
            if v.0 > 0.0 {
                let key = order_key(v) as f64;
                if best.get(&c).is_none_or(|&b| key > b) {
                    best.insert(c, key);
                    heap.push(HeapItem(-key, grid.index(c)));
                }
            }
        };
        for &c in changed {
            if !grid.is_blocked(c) && !self.held(c) {
                push(self, &mut heap, c);
            }
        }
        let mut out = Vec::new();
        while let Some(HeapItem(_, k)) = heap.pop() {
            let c = grid.cell_of(k);
            if self.value(c).0 > 0.0 {
                continue;
            }
            let v = value(self, c);
            self.set_solved(c, key_of(v));
            out.push(c);
            for n in inputs.kernel(c).into_iter().flatten() {
                if !grid.is_blocked(n) && self.value(n).0 == 0.0 && !self.held(n) {
                    push(self, &mut heap, n);
                }
            }
        }
        out
    }
}

/// A field solved where read as it settled, for what it knows ([`Known`]).
struct Settled<'a> {
    field: &'a SteadyField,
    inputs: &'a Inputs<'a>,
}

impl SetNeurons for Settled<'_> {
    fn size(&self) -> (usize, usize) {
        (self.field.width(), self.field.height())
    }
    fn blocked(&self, c: Cell) -> bool {
        self.inputs.grid.is_blocked(c)
    }
    fn free(&self, c: Cell) -> bool {
        !self.blocked(c) && !self.inputs.targets.contains(&c)
    }
    fn set_ln(&self, c: Cell) -> f64 {
        self.field.ln_solved(c).unwrap_or(f64::NEG_INFINITY)
    }
    fn kernel(&self, c: Cell) -> [Option<Cell>; 8] {
        self.inputs.kernel(c)
    }
}

impl Neurons for Settled<'_> {
    fn kernel(&self, c: Cell) -> [Option<Cell>; 8] {
        self.inputs.kernel(c)
    }
    fn ln_updated(&self, c: Cell) -> Option<f64> {
        if self.inputs.grid.is_blocked(c) {
            None
        } else {
            self.field.ln_solved(c)
        }
    }
    fn target(&self, c: Cell) -> bool {
        self.inputs.targets.contains(&c)
    }
}

/// The key of a value the relaxation holds (`m 2^e`): no activity where `m` is zero.
fn key_of(v: (f64, i32)) -> ActivityKey {
    if v.0 > 0.0 {
        ActivityKey::of_ln(to_ln(v))
    } else {
        ActivityKey::NONE
    }
}

/// The map cells round `c` (up to eight).
fn around(grid: &Grid, c: Cell) -> impl Iterator<Item = Cell> + '_ {
    NEIGHBORS8.iter().filter_map(move |&(dx, dy)| {
        let (x, y) = (c.0 as i64 + dx, c.1 as i64 + dy);
        grid.contains(x, y).then_some((x as usize, y as usize))
    })
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::*;
    use crate::field::excite::TINY_EXP;
    use crate::field::partial::Reach;
    use crate::field::Field;
    use crate::testkit::{rectangles, sealed, walled_room};

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]

        /// What a field solved where read knows after settles in place, worked out
        /// round the cells each changed where it can be, is what working it out over
        /// its whole box gives (its floor, where changes move it, every cell it knows
        /// and what it keeps of the bound), settle after settle: random maps of
        /// rectangles, decay rates and tolerances, cells flipped where a change can move
        /// what it knows.
        #[test]
        fn what_a_settled_field_knows_worked_out_round_the_change_is_what_its_box_gives(
            n in 60usize..120,
            seed in 0u64..1000,
            a in prop::sample::select(vec![7.5, 10.0, 20.0]),
            seal in any::<bool>(),
            tol in prop::sample::select(vec![1e-6, 1e-10]),
            reach in 2usize..30,
            rounds in prop::collection::vec(prop::collection::vec(0usize..1_000_000, 1..6), 1..6),
        ) {
            let (mut g, target) = rectangles(n, seed);
            let params = FieldParams { a, seal_corners: seal, ..FieldParams::default() };
            let robot = (target.0.saturating_sub(reach).max(1)..target.0)
                .map(|i| (i, target.1))
                .find(|&c| !g.is_blocked(c))
                .unwrap_or(target);
            let (mut s, _, _) =
                SteadyField::solve_where_read(&g, params, target, Reach::All(&[robot]), None, tol, 100_000).unwrap();
            prop_assume!(!s.is_whole());
            let on_edge = |b: Option<(Cell, Cell)>, c: Cell| {
                b.is_some_and(|((x0, y0), (x1, y1))| c.0 == x0 || c.0 == x1 || c.1 == y0 || c.1 == y1)
            };
            for flips in rounds {
                // anywhere a change can move what it knows, the free neurons it knows on
                // the edge of their box, and the set neurons on the edge of theirs (where
                // the boxes may shrink)
                let cells = || (0..g.len()).map(|k| g.cell_of(k)).filter(|&c| s.moved_by(c) && c != target);
                let inside: Vec<Cell> = cells().collect();
                let free_known = |c: Cell| !g.is_blocked(c) && s.known(c).is_some();
                let known_box = cells().filter(|&c| free_known(c)).fold(None, |b, c| Some(crate::field::partial::hold(b, c)));
                let pools = [
                    inside.clone(),
                    cells().filter(|&c| free_known(c) && on_edge(known_box, c)).collect(),
                    // the fewest on one edge (all of them closed, the box shrinks)
                    {
                        let ((x0, y0), (x1, y1)) = s.key_box().unwrap();
                        let set: Vec<Cell> = cells().filter(|&c| !g.is_blocked(c) && s.ln_solved(c).is_some()).collect();
                        [(0, x0), (0, x1), (1, y0), (1, y1)]
                            .map(|(axis, at)| set.iter().copied().filter(|c| [c.0, c.1][axis] == at).collect::<Vec<Cell>>())
                            .into_iter()
                            .filter(|e| !e.is_empty())
                            .min_by_key(Vec::len)
                            .unwrap_or_default()
                    },
                ];
                // a round flips cells of one pool; of the edge's set neurons, all where
                // they are few
                let pool = match &pools[flips[0] % 3] {
                    p if p.is_empty() => &inside,
                    p => p,
                };
                let picks: Vec<Cell> = if flips[0] % 3 == 2 && pool.len() <= 6 {
                    pool.clone()
                } else {
                    flips.iter().map(|&f| pool[f % pool.len()]).collect()
                };
                let mut changed = Vec::new();
                for c in picks {
                    if !changed.contains(&c) {
                        g.set_blocked(c, !g.is_blocked(c));
                        changed.push(c);
                    }
                }
                if s.settle(&g, &params, &[target], &changed, tol, 100_000).unwrap().is_none() {
                    // declined: the simulator solves it where read again
                    return Ok(());
                }
                let inputs = Inputs { grid: &g, targets: &[target], seal };
                let settled = Settled { field: &s, inputs: &inputs };
                let within = s.key_box().unwrap();
                let known = Known::of(&settled, &params, margin(tol, &params), within).unwrap();
                let above = known.above(&settled);
                let knows = known.knows(&settled, above);
                prop_assert_eq!(s.floor(), known.floor);
                prop_assert_eq!(s.bound(), Some(known.bound(above)));
                for c in (0..g.len()).map(|k| g.cell_of(k)) {
                    prop_assert_eq!(s.moved_by(c), (known.moved.0.0..=known.moved.1.0).contains(&c.0) && (known.moved.0.1..=known.moved.1.1).contains(&c.1));
                    let inside = (within.0.0..=within.1.0).contains(&c.0) && (within.0.1..=within.1.1).contains(&c.1);
                    prop_assert_eq!(s.known(c).is_some(), inside && knows(c), "{:?}", c);
                }
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(24))]

        /// What the relaxation promises (`field/relax.rs`): after each settle of a
        /// field, whole or solved where read, as a block steps across it, every neuron
        /// it set with activity is within the tolerance of its steady value given its
        /// neighbours (what its solve left, and half the tolerance more for what the
        /// change reached), relative as the sweeps' test measures it: random maps of
        /// rectangles, decay rates and tolerances.
        #[test]
        fn a_relaxed_settle_leaves_every_set_neuron_at_its_steady_value_given_its_neighbours(
            n in 48usize..96,
            seed in 0u64..1000,
            a in prop::sample::select(vec![7.5, 10.0, 20.0]),
            tol in prop::sample::select(vec![1e-6, 1e-10]),
            steps in 1usize..10,
            whole in any::<bool>(),
        ) {
            let (mut g, target) = rectangles(n, seed);
            let params = sealed(a);
            let mut s = if whole {
                let mut f = Field::new(&g, params).unwrap();
                f.set_targets(&[target]).unwrap();
                f.solve_steady(tol, 100_000).unwrap();
                SteadyField::of(&f)
            } else {
                let robot = (0..g.len()).rev().map(|k| g.cell_of(k)).find(|&c| !g.is_blocked(c)).unwrap();
                let (s, _, _) = SteadyField::solve_where_read(&g, params, target, Reach::Any(&[robot]), None, tol, 100_000).unwrap();
                prop_assume!(!s.is_whole());
                s
            };
            let x = Excitation::with(&params, 0);
            let base = g.clone();
            let mut block: Vec<Cell> = Vec::new();
            for k in 0..steps {
                // a 2 x 2 block three rows off the target's, a cell a step
                let at = (target.0 + 2 + k, target.1 + 3);
                let now: Vec<Cell> = [(0, 0), (1, 0), (0, 1), (1, 1)]
                    .iter()
                    .map(|&(dx, dy)| (at.0 + dx, at.1 + dy))
                    .filter(|&c| c.0 < n && c.1 < n && !base.is_blocked(c) && c != target)
                    .collect();
                let changed: Vec<Cell> = block.iter().filter(|c| !now.contains(c)).chain(now.iter().filter(|c| !block.contains(c))).copied().collect();
                for &c in &changed {
                    g.set_blocked(c, now.contains(&c));
                }
                block = now;
                let Some(r) = s.settle(&g, &params, &[target], &changed, tol, 100_000).unwrap() else { continue };
                prop_assert!(r.converged, "{:?}", r);
                let inputs = Inputs { grid: &g, targets: &[target], seal: true };
                for c in (0..g.len()).map(|k| g.cell_of(k)) {
                    let Some(l) = s.ln_solved(c).filter(|_| !g.is_blocked(c)) else { continue };
                    let steady = s.steady_at(&inputs, &x, c, c == target);
                    prop_assert!(steady.0 > 0.0, "{:?} has activity, its neighbours none", c);
                    let scale = if l >= TINY_EXP as f64 * std::f64::consts::LN_2 { 1.0 } else { -l };
                    let off = (to_ln(steady) - l).abs();
                    prop_assert!(off <= 3.0 * tol * scale + 1e-13 * l.abs(), "{:?} step {}: off {:e}, tolerance {:e}", c, k, off, tol * scale);
                }
            }
        }
    }

    /// Two neurons at the edge of what a field solved where read set, whose other set
    /// neighbours all close (a disc passing there), are cut off from the target: the
    /// rest of their neighbours are held at rest and carry no activity, whatever ways
    /// run through them. So they fall to rest at once (their steady state then), and
    /// are not known; freed again, they take activity from the first pass. Until the
    /// cut check passed only through neurons that carry activity, the sweeps shrank
    /// such a pair a factor a sweep and never converged (a single one they set to zero,
    /// kept as a logarithm of minus infinity, on which the next settle recursed without
    /// end).
    #[test]
    fn neurons_cut_off_behind_neurons_held_at_rest_fall_to_rest() {
        let g = walled_room(80);
        let params = sealed(10.0);
        let (target, robot, tol) = ((10, 40), (16, 40), 1e-6);
        let (mut s, _, _) =
            SteadyField::solve_where_read(&g, params, target, Reach::All(&[robot]), None, tol, 100_000).unwrap();
        assert!(!s.is_whole());
        let inputs = Inputs {
            grid: &g,
            targets: &[target],
            seal: true,
        };
        let set = |s: &SteadyField, c: Cell| !g.is_blocked(c) && s.ln_solved(c).is_some();
        let beside_held = |s: &SteadyField, c: Cell| {
            inputs
                .kernel(c)
                .iter()
                .flatten()
                .any(|&m| !g.is_blocked(m) && s.held(m))
        };
        // two set neurons side by side, each beside held ones, away from the target
        let pair = (0..g.len())
            .map(|k| g.cell_of(k))
            .filter(|&c| set(&s, c) && c.0 > target.0 + 2 && beside_held(&s, c))
            .find_map(|c| {
                let m = inputs.kernel(c)[..4]
                    .iter()
                    .flatten()
                    .copied()
                    .find(|&m| set(&s, m) && beside_held(&s, m))?;
                Some([c, m])
            })
            .unwrap();
        let mut closed: Vec<Cell> = pair
            .iter()
            .flat_map(|&c| around(&g, c))
            .filter(|&m| set(&s, m) && !pair.contains(&m))
            .collect();
        closed.sort_unstable();
        closed.dedup();
        assert!(!closed.is_empty() && !closed.contains(&target));
        let mut h = g.clone();
        for &c in &closed {
            h.set_blocked(c, true);
        }
        let r = s.settle(&h, &params, &[target], &closed, tol, 1000).unwrap().unwrap();
        assert!(r.converged, "{r:?}");
        for c in pair {
            assert_eq!(s.solved(c), Some(ActivityKey::NONE), "{c:?} of {pair:?}");
            assert!(s.known(c).is_none());
        }
        for &c in &closed {
            h.set_blocked(c, false);
        }
        let r = s.settle(&h, &params, &[target], &closed, tol, 1000).unwrap().unwrap();
        assert!(r.converged, "{r:?}");
        for c in pair {
            assert!(s.ln_solved(c).is_some(), "{c:?} of {pair:?}");
        }
    }
}
