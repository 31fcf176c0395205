//! A field's steady state kept as no more than the order of its activities: 8 bytes a
//! neuron, against the [`BYTES_PER_NEURON`](super::BYTES_PER_NEURON) a field that
//! steps needs (two states, double-buffered, and its inputs).
//!
//! What robots read from a steady field is the order of activities: the command
//! neuron (12) compares a cell with its neighbours, the assignment (9)-(11) compares
//! the fields at a robot's cell. Positive activity is kept as its logarithm, exactly as
//! [`Field::key`] orders it; activity at or below zero (obstacles, and free neurons
//! under lateral inhibition), where no robot climbs, in single precision inside an f64
//! NaN, so its order is kept to about 7 digits.

use super::partial::Bound;
use super::{command_neuron, ActivityKey, Field};
use crate::grid::Cell;

/// A quiet NaN with a marker bit: the upper half of a key that holds activity <= 0
/// (an f32) in its lower half. No logarithm of a positive activity is a NaN.
const NON_POSITIVE: u64 = 0x7ffc_0000_0000_0000;
const UPPER: u64 = 0xffff_ffff_0000_0000;
/// Another NaN: the key of a neuron a field solved where read (`field/partial.rs`) does
/// not know, whose activity is below the field's floor.
pub(super) const UNKNOWN: u64 = 0x7ffd_0000_0000_0000;

/// Bytes a [`SteadyField`] holds per neuron.
pub const STEADY_BYTES_PER_NEURON: u64 = 8;

/// The order of a field's activities at its steady state, one `u64` a neuron.
///
/// A field solved where read (`field/partial.rs`) knows the order only down to its
/// `floor` (ln of activity): every neuron it does not know is below it. It keeps what
/// its solve left over the box round the neurons the solve set (so that a change of
/// the world settles it in place, `field/local.rs`), and which of them it knows.
#[derive(Debug, Clone, PartialEq)]
pub struct SteadyField {
    width: usize,
    height: usize,
    /// The box the keys cover: its lower corner and size (the whole map for a field
    /// solved over it).
    x0: usize,
    y0: usize,
    bw: usize,
    bh: usize,
    /// What the solve left, row by row over the box ([`UNKNOWN`] where it held a
    /// neuron at rest).
    keys: Vec<u64>,
    /// One bit a cell of the box, set where it knows the order; empty for a field
    /// solved over the whole map (it knows every neuron).
    knows: Vec<u64>,
    /// Below it the order is not known; `-inf` for a field solved over the whole map.
    floor: f64,
    /// ln of activity where the first pass of a field solved where read stopped (its
    /// next solve goes further down); `-inf` for a field solved over the whole map.
    stop: f64,
    /// The cells (lower and upper corner, inclusive) where a change of the world can
    /// move what it knows: the whole map, or for a field solved where read the box round
    /// the neurons its solve set and two cells beyond (`field/partial.rs`).
    moved: (Cell, Cell),
    /// What a field solved where read keeps of the bound that worked out what it knows
    /// (`field/partial.rs`); `None` for a field solved over the whole map.
    bound: Option<Bound>,
}

pub(super) fn encode(k: ActivityKey) -> u64 {
    match k.ln_positive() {
        Some(l) => l.to_bits(),
        None => NON_POSITIVE | u64::from((k.value as f32).to_bits()),
    }
}

fn decode(bits: u64) -> ActivityKey {
    if bits == UNKNOWN {
        // below every activity the field knows
        ActivityKey::of_ln(f64::NEG_INFINITY)
    } else if bits & UPPER == NON_POSITIVE {
        ActivityKey {
            positive: false,
            value: f64::from(f32::from_bits(bits as u32)),
        }
    } else {
        ActivityKey {
            positive: true,
            value: f64::from_bits(bits),
        }
    }
}

impl SteadyField {
    /// The order of `field`'s activities as they are now (solve it first).
    pub fn of(field: &Field) -> Self {
        let (w, h) = (field.width(), field.height());
        let mut keys = Vec::with_capacity(w * h);
        for j in 0..h {
            for i in 0..w {
                keys.push(encode(field.key((i, j))));
            }
        }
        Self::whole(w, h, keys)
    }

    /// A field known over the whole `w x h` map, its keys row by row.
    fn whole(w: usize, h: usize, keys: Vec<u64>) -> Self {
        Self {
            width: w,
            height: h,
            x0: 0,
            y0: 0,
            bw: w,
            bh: h,
            keys,
            knows: Vec::new(),
            floor: f64::NEG_INFINITY,
            stop: f64::NEG_INFINITY,
            moved: ((0, 0), (w.saturating_sub(1), h.saturating_sub(1))),
            bound: None,
        }
    }

    /// A field whose solve left `solved` (`None`: held at rest) over the box at
    /// `(x0, y0)` of `bw x bh` (nothing outside it), known where `knows` says, every
    /// other neuron below `floor`, what it knows moved by changes of the world within
    /// the box `moved` only.
    pub(super) fn partial(
        (w, h): (usize, usize),
        (x0, y0, bw, bh): (usize, usize, usize, usize),
        solved: impl Fn(Cell) -> Option<ActivityKey>,
        floor: f64,
        stop: f64,
        moved: (Cell, Cell),
        bound: Bound,
    ) -> Self {
        let mut keys = Vec::with_capacity(bw * bh);
        for j in y0..y0 + bh {
            for i in x0..x0 + bw {
                keys.push(solved((i, j)).map_or(UNKNOWN, encode));
            }
        }
        Self {
            width: w,
            height: h,
            x0,
            y0,
            bw,
            bh,
            keys,
            knows: vec![0; (bw * bh).div_ceil(64).max(1)],
            floor,
            stop,
            moved,
            bound: Some(bound),
        }
    }

    /// Marks which cells of its box it knows (a field solved where read; clears the
    /// rest).
    pub(super) fn set_known(&mut self, knows: impl Fn(Cell) -> bool) {
        debug_assert!(!self.is_whole());
        self.knows.fill(0);
        for j in 0..self.bh {
            for i in 0..self.bw {
                if knows((self.x0 + i, self.y0 + j)) {
                    let k = j * self.bw + i;
                    self.knows[k / 64] |= 1 << (k % 64);
                }
            }
        }
    }

    /// Marks whether it knows cell `c` of its box (a field solved where read).
    pub(super) fn set_knows(&mut self, c: Cell, knows: bool) {
        debug_assert!(!self.is_whole());
        if let Some(k) = self.slot(c) {
            let bit = 1 << (k % 64);
            if knows {
                self.knows[k / 64] |= bit;
            } else {
                self.knows[k / 64] &= !bit;
            }
        }
    }

    /// Its floor, the box where changes can move what it knows and what it keeps of
    /// the bound, after a solve in place (`field/local.rs`).
    pub(super) fn set_bounds(&mut self, floor: f64, moved: (Cell, Cell), bound: Bound) {
        (self.floor, self.moved, self.bound) = (floor, moved, Some(bound));
    }

    /// What a field solved where read keeps of its bound (`None` for a whole field).
    pub(super) fn bound(&self) -> Option<Bound> {
        self.bound
    }

    /// The box its keys cover (lower and upper corner, inclusive); `None` for none.
    pub(super) fn key_box(&self) -> Option<(Cell, Cell)> {
        (self.bw > 0 && self.bh > 0).then(|| ((self.x0, self.y0), (self.x0 + self.bw - 1, self.y0 + self.bh - 1)))
    }

    /// Whether it knows the order everywhere (solved over the whole map).
    pub fn is_whole(&self) -> bool {
        self.floor == f64::NEG_INFINITY
    }

    /// ln of the activity below which it does not know the order (`-inf`: nowhere).
    pub fn floor(&self) -> f64 {
        self.floor
    }

    /// ln of the activity where the first pass of its solve stopped (`-inf`: it did
    /// not stop).
    pub fn stop(&self) -> f64 {
        self.stop
    }

    /// Whether a change of the world at `c` (a cell blocked or freed) can move what it
    /// knows: anywhere for a field solved over the whole map; for a field solved where
    /// read only near the neurons its solve set (`field/partial.rs`), since every other
    /// neuron is below its ring's bound whatever the world there.
    pub fn moved_by(&self, c: Cell) -> bool {
        let ((x0, y0), (x1, y1)) = self.moved;
        (x0..=x1).contains(&c.0) && (y0..=y1).contains(&c.1)
    }

    /// Where `c`'s key is kept, if it is.
    fn slot(&self, c: Cell) -> Option<usize> {
        let (i, j) = (c.0.wrapping_sub(self.x0), c.1.wrapping_sub(self.y0));
        (i < self.bw && j < self.bh).then_some(j * self.bw + i)
    }

    fn bits(&self, c: Cell) -> u64 {
        match self.slot(c) {
            Some(k) if self.knows.is_empty() || self.knows[k / 64] >> (k % 64) & 1 == 1 => self.keys[k],
            _ => UNKNOWN,
        }
    }

    /// What its solve left at `c`, known or not (for a solve in place,
    /// `field/local.rs`); `None` where it held the neuron at rest (and off its box).
    pub(crate) fn solved(&self, c: Cell) -> Option<ActivityKey> {
        let b = self.slot(c).map_or(UNKNOWN, |k| self.keys[k]);
        (b != UNKNOWN).then(|| decode(b))
    }

    /// Sets what a solve in place leaves at `c`; nothing off its box (a field solved
    /// where read keeps what lies there held at rest).
    pub(super) fn set_solved(&mut self, c: Cell, k: ActivityKey) {
        if let Some(slot) = self.slot(c) {
            self.keys[slot] = encode(k);
        }
    }

    /// The key of `c`'s activity where the field knows it; `None` where it is below
    /// the floor.
    pub fn known(&self, c: Cell) -> Option<ActivityKey> {
        let b = self.bits(c);
        (b != UNKNOWN).then(|| decode(b))
    }

    pub fn width(&self) -> usize {
        self.width
    }

    pub fn height(&self) -> usize {
        self.height
    }

    /// Bytes its keys take (what it allocates: [`STEADY_BYTES_PER_NEURON`] a neuron of
    /// its box, and a bit more for a field solved where read).
    pub fn bytes(&self) -> u64 {
        ((self.keys.capacity() + self.knows.capacity()) * std::mem::size_of::<u64>()) as u64
    }

    /// The ordered key of a neuron's activity, as [`Field::key`] gave it (activity at
    /// or below zero to single precision); below every key it knows where it does not
    /// know it ([`SteadyField::known`]).
    pub fn key(&self, c: Cell) -> ActivityKey {
        decode(self.bits(c))
    }

    /// [`Field::command_neuron`] on the stored order (exact from a cell it knows: a
    /// neighbour it does not know is below the floor, so below that cell).
    pub fn command_neuron(&self, from: Cell, allowed: impl Fn(Cell, i64, i64) -> bool) -> Option<Cell> {
        command_neuron(self.width, self.height, |c| self.key(c), from, allowed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::field::FieldParams;
    use crate::grid::Grid;

    /// Positive activity keeps its exact key and every neuron its command neuron; at or
    /// below zero the key is the f32 of the value.
    #[test]
    fn the_stored_order_is_the_fields_order() {
        let mut g = Grid::new(40, 30, 1.0, (0.0, 0.0)).unwrap();
        for j in 3..25 {
            g.set_blocked((20, j), true);
        }
        for (i, j) in [(5, 5), (6, 6), (30, 10), (31, 11), (10, 20)] {
            g.set_blocked((i, j), true);
        }
        for (beta, seal) in [(0.0, true), (0.0, false), (1.0, false)] {
            let p = FieldParams {
                a: 10.0,
                beta,
                seal_corners: seal,
                ..FieldParams::default()
            };
            let mut f = Field::new(&g, p).unwrap();
            f.set_targets(&[(35, 25)]).unwrap();
            f.solve_steady(1e-12, 100_000).unwrap();
            let s = SteadyField::of(&f);
            assert_eq!(s.bytes(), STEADY_BYTES_PER_NEURON * 40 * 30);
            for j in 0..30 {
                for i in 0..40 {
                    let (a, b) = (f.key((i, j)), s.key((i, j)));
                    match a.ln_positive() {
                        Some(l) => assert_eq!(b.ln_positive(), Some(l)),
                        None => {
                            assert_eq!(b.ln_positive(), None);
                            assert_eq!(b.value, f64::from(a.value as f32));
                        }
                    }
                    let allowed = |_: Cell, dx: i64, dy: i64| g.step_allowed((i, j), dx, dy);
                    assert_eq!(
                        f.command_neuron((i, j), allowed),
                        s.command_neuron((i, j), allowed),
                        "beta {beta} ({i},{j})"
                    );
                }
            }
        }
    }
}
