//! The steady state after a local change by relaxation over the neurons the change
//! reaches: no box round the change, no pass over neurons it leaves alone. A neuron
//! is due once the changes of its neighbours since its last update add up to more
//! than half the tolerance (relative to |ln activity| below 2^-830), as a sparse
//! sweep's neuron is in a warm solve (`field/excite.rs`, `Due`). The due neurons are
//! updated in rounds, highest activity first: one made due by a neuron before it in
//! the round's order is updated in the same round, one before it in the next. An
//! update takes a neuron a little past its steady value given its neighbours
//! (successive over-relaxation, [`OVER`]), and what it is then off by stays pending on
//! it. The relaxation ends when no neuron is due: every one is then within half the
//! tolerance of its steady value given its neighbours, as after the last sparse sweep.
//! Values are kept as `m 2^e` (any magnitude, the sweeps' extended range).
//!
//! It settles every kept steady field (`field/local.rs`). It replaced sparse sweeps
//! over a box round the change, which spent most of a settle's time building and
//! sorting the box once it grew to the far side of what a field set (session 22 for
//! fields solved where read, session 23 for whole ones). Its values agree with a full
//! solve's to the tolerance (the settle tests compare them).

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

use super::excite::{from_ln, ln_gap, ln_scale, order_key, split, Excitation, ZERO_E};
use super::{FieldParams, SteadyReport};
use crate::grid::Cell;

/// An activity `m 2^e` at any magnitude (mantissa 0: none).
type Activity = (f64, i32);

/// No neighbour (off the map, across a sealed corner).
const NONE: u32 = u32::MAX;

/// What the relaxation reads of the field and its world.
pub(super) trait Neurons {
    /// The neighbours the kernel reads, orthogonal ones first (`None`: none).
    fn kernel(&self, c: Cell) -> [Option<Cell>; 8];
    /// ln of `c`'s activity where the relaxation updates it (a free neuron the field
    /// set, with positive activity), else `None`: it adds nothing to its neighbours.
    fn ln_updated(&self, c: Cell) -> Option<f64>;
    /// Whether `c` is a target (its excitatory input).
    fn target(&self, c: Cell) -> bool;
}

/// A neuron the relaxation met.
struct Node {
    cell: Cell,
    /// Its activity now, `m 2^e` (mantissa 0: none), and before.
    v: (f64, i32),
    before: (f64, i32),
    /// The sum of |ln| of its neighbours' changes since its last update.
    pending: f64,
    /// Its neighbours' nodes (built on its first update).
    nbs: Option<[u32; 8]>,
    /// Whether the relaxation updates it (else it holds no activity throughout).
    free: bool,
    target: bool,
    due: bool,
    updates: u32,
}

/// Cells by node, hashed by their coordinates.
#[derive(Default)]
struct CellHash(u64);

impl Hasher for CellHash {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(b as u64);
        }
    }
    fn write_usize(&mut self, v: usize) {
        self.write_u64(v as u64);
    }
    fn write_u64(&mut self, v: u64) {
        self.0 = (self.0.rotate_left(26) ^ v).wrapping_mul(0x9e37_79b9_7f4a_7c15);
    }
}

/// The relaxation's state: the nodes met, by cell.
struct Relaxation<'a, N: Neurons> {
    neurons: &'a N,
    nodes: Vec<Node>,
    slot: HashMap<Cell, u32, BuildHasherDefault<CellHash>>,
    half_tol: f64,
    x: Excitation,
}

impl<N: Neurons> Relaxation<'_, N> {
    /// The node of `c`, made on first sight.
    fn node(&mut self, c: Cell) -> u32 {
        if let Some(&k) = self.slot.get(&c) {
            return k;
        }
        let k = self.nodes.len() as u32;
        let ln = self.neurons.ln_updated(c);
        let v = ln.map_or((0.0, ZERO_E), from_ln);
        self.nodes.push(Node {
            cell: c,
            v,
            before: v,
            pending: 0.0,
            nbs: None,
            free: ln.is_some(),
            target: ln.is_some() && self.neurons.target(c),
            due: false,
            updates: 0,
        });
        self.slot.insert(c, k);
        k
    }

    /// The neighbours' nodes of node `k`.
    fn neighbours(&mut self, k: u32) -> [u32; 8] {
        if let Some(nbs) = self.nodes[k as usize].nbs {
            return nbs;
        }
        let cells = self.neurons.kernel(self.nodes[k as usize].cell);
        let nbs = cells.map(|n| n.map_or(NONE, |n| self.node(n)));
        self.nodes[k as usize].nbs = Some(nbs);
        nbs
    }

    /// The steady value of node `k` from its neighbours `nbs` as they are now.
    fn steady(&self, k: u32, nbs: &[u32; 8]) -> (f64, i32) {
        let v = nbs.map(|q| {
            if q == NONE {
                (0.0, ZERO_E)
            } else {
                self.nodes[q as usize].v
            }
        });
        self.x.value_of(v, self.nodes[k as usize].target)
    }

    /// Whether a neuron of activity `v` with `pending` accumulated is due: once that
    /// is more than half the tolerance (below 2^-830 relative to |ln v|: [`ln_scale`],
    /// as the sweeps' test measures), and one of no activity at the first change round
    /// it.
    fn is_due(&self, v: (f64, i32), pending: f64) -> bool {
        if v.0 == 0.0 {
            return pending > 0.0;
        }
        pending > self.half_tol * ln_scale(v.1)
    }
}

/// How far past its steady value an update takes a neuron, as a factor of its change
/// in ln (successive over-relaxation). A neuron's activity reads its neighbours' in
/// proportion, so a correction passed on each update shrinks slowly (by about 0.65 a
/// round with A = 10: 65 rounds to 1e-12 on the scale benchmark's fields); over-relaxed
/// the rounds are fewer. Measured on the first 100 simulated seconds of the 1024^2
/// dynamic case with 32 targets (101 changes): 21.2 M updates plain, 14.3 M at 1.1,
/// 10.6 M at 1.15, 10.4 M at 1.2, 13.8 M at 1.25, 18.2 M at 1.3, 57.5 M at 1.5. Tuned
/// at A = 10; over its first 30 simulated seconds with 16 targets, 1.2 against plain:
/// 106.8 M updates against 175.6 M at A = 7.5, but 1.79 M against 1.03 M at A = 20,
/// where the correction shrinks faster on its own.
const OVER: f64 = 1.2;

/// `steady` over-relaxed from `old` by [`OVER`] where the change is small (at most a
/// factor e^0.5; a larger one is the change itself arriving), and a bound on |ln| of
/// what it then is off `steady` by.
fn over_relaxed(old: (f64, i32), steady: (f64, i32)) -> ((f64, i32), f64) {
    if old.0 <= 0.0 || steady.0 <= 0.0 {
        return (steady, 0.0);
    }
    let d = (steady.0 / old.0).ln() + (steady.1 - old.1) as f64 * std::f64::consts::LN_2;
    if d.abs() > 0.5 {
        return (steady, 0.0);
    }
    let over = (OVER - 1.0) * d;
    let (m, e) = split(steady.0 * over.exp());
    ((m, e + steady.1), over.abs() * (1.0 + 1e-9))
}

/// A monotone priority queue on `u64` keys (a radix heap): each key pushed is at
/// least the last one popped, as in a round of the relaxation, where a neuron comes
/// due in this round only after the one just updated.
struct Radix {
    /// The last key popped.
    last: u64,
    /// By the highest bit in which a key differs from `last` (0: equal).
    buckets: [Vec<(u64, u32)>; 65],
    len: usize,
}

impl Default for Radix {
    fn default() -> Self {
        Self {
            last: 0,
            buckets: std::array::from_fn(|_| Vec::new()),
            len: 0,
        }
    }
}

impl Radix {
    fn bucket(&self, key: u64) -> usize {
        64 - (key ^ self.last).leading_zeros() as usize
    }

    fn push(&mut self, key: u64, v: u32) {
        debug_assert!(key >= self.last);
        let b = self.bucket(key);
        self.buckets[b].push((key, v));
        self.len += 1;
    }

    /// The entry of the lowest key (ties in an order the pushes fix).
    fn pop(&mut self) -> Option<(u64, u32)> {
        if self.len == 0 {
            return None;
        }
        if self.buckets[0].is_empty() {
            let i = (1..65).find(|&i| !self.buckets[i].is_empty())?;
            let spill = std::mem::take(&mut self.buckets[i]);
            self.last = spill.iter().map(|e| e.0).min()?;
            for e in &spill {
                let b = self.bucket(e.0);
                self.buckets[b].push(*e);
            }
            // (the bucket's allocation kept for later)
            self.buckets[i] = spill;
            self.buckets[i].clear();
        }
        self.len -= 1;
        self.buckets[0].pop()
    }
}

/// Relaxes the field `neurons` describes to its steady state after a change (with
/// `params`, to `tol`): `seeds` and their neighbours due first. Returns the neurons
/// whose activity moved, each with its new one (`m 2^e`, mantissa 0: none), and the
/// report: `sweeps` the most updates any neuron took (at most `max_sweeps`; where a
/// neuron would take more the relaxation stops, not converged), `max_change` the
/// largest change still pending, relative as the sweeps' test measures it.
pub(super) fn relax(
    neurons: &impl Neurons,
    params: &FieldParams,
    seeds: impl IntoIterator<Item = Cell>,
    tol: f64,
    max_sweeps: usize,
) -> (Vec<(Cell, Activity)>, SteadyReport) {
    let mut r = Relaxation {
        neurons,
        nodes: Vec::new(),
        slot: HashMap::default(),
        half_tol: 0.5 * tol,
        x: Excitation::with(params, 0),
    };
    let mut report = SteadyReport {
        sweeps: 0,
        max_change: 0.0,
        converged: true,
        updates: 0,
    };
    // the neurons due in this round, highest first, and those due in the next (a
    // neuron made due by one after it in this round's order)
    let mut heap = Radix::default();
    let mut next: Vec<u32> = Vec::new();
    for c in seeds {
        let k = r.node(c);
        let node = &mut r.nodes[k as usize];
        if node.free && !node.due {
            node.due = true;
            heap.push(!order_key(node.v), k);
        }
    }
    'rounds: loop {
        while let Some((at, k)) = heap.pop() {
            let nbs = r.neighbours(k);
            let steady = r.steady(k, &nbs);
            let node = &mut r.nodes[k as usize];
            let (new, residual) = over_relaxed(node.v, steady);
            node.due = false;
            node.pending = residual;
            node.updates += 1;
            report.updates += 1;
            report.sweeps = report.sweeps.max(node.updates as usize);
            let g = ln_gap(node.v, new);
            node.v = new;
            if node.updates as usize >= max_sweeps {
                report.converged = false;
                break 'rounds;
            }
            if residual > 0.0 && r.is_due(new, residual) {
                r.nodes[k as usize].due = true;
                next.push(k);
            }
            if g == 0.0 {
                continue;
            }
            for &q in &nbs {
                if q == NONE {
                    continue;
                }
                let n = &r.nodes[q as usize];
                if !n.free || n.due {
                    continue;
                }
                let (v, pending) = (n.v, n.pending + g);
                let due = r.is_due(v, pending);
                let n = &mut r.nodes[q as usize];
                n.pending = pending;
                if due {
                    n.due = true;
                    // after this one in the order: this round; before it: the next
                    let key = !order_key(v);
                    if key > at {
                        heap.push(key, q);
                    } else {
                        next.push(q);
                    }
                }
            }
        }
        if next.is_empty() {
            break;
        }
        // (a new round: the heap is empty, any key may come first)
        heap.last = 0;
        for q in next.drain(..) {
            heap.push(!order_key(r.nodes[q as usize].v), q);
        }
    }
    // (what is still pending, where the relaxation ran out)
    for n in &r.nodes {
        if n.free && n.v.0 > 0.0 {
            report.max_change = report.max_change.max(n.pending / ln_scale(n.v.1));
        }
    }
    let moved = r
        .nodes
        .iter()
        .filter(|n| n.free && n.v != n.before)
        .map(|n| (n.cell, n.v))
        .collect();
    (moved, report)
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::*;
    use crate::field::excite::to_ln;

    proptest! {
        /// The radix heap pops what a binary heap pops, key for key, under any pushes
        /// that keep it monotone (no key below the last popped).
        #[test]
        fn a_radix_heap_pops_the_keys_a_binary_heap_pops(ops in prop::collection::vec((any::<bool>(), 0u64..1 << 20, 0u8..64), 1..400)) {
            let mut radix = Radix::default();
            let mut reference = std::collections::BinaryHeap::new();
            let mut last = 0u64;
            for (k, &(pop, key, shift)) in ops.iter().enumerate() {
                if pop {
                    let got = radix.pop().map(|e| e.0);
                    let want = reference.pop().map(|std::cmp::Reverse(e)| e);
                    prop_assert_eq!(got, want);
                    last = got.unwrap_or(last);
                } else {
                    let key = last.saturating_add(key << (shift % 44));
                    radix.push(key, k as u32);
                    reference.push(std::cmp::Reverse(key));
                }
            }
            while let Some(std::cmp::Reverse(want)) = reference.pop() {
                prop_assert_eq!(radix.pop().map(|e| e.0), Some(want));
            }
            prop_assert_eq!(radix.pop(), None);
        }

        /// An over-relaxed update lands past the steady value, on the far side of the
        /// old one, and is off it by no more than what it leaves pending.
        #[test]
        fn an_over_relaxed_update_is_off_its_steady_value_by_what_it_leaves_pending(m in 0.5f64..1.0, e in -3000i32..0, d in -0.6f64..0.6) {
            let old = (m, e);
            let (sm, de) = split(m * d.exp());
            let steady = (sm, e + de);
            let (new, pending) = over_relaxed(old, steady);
            let (a, b, c) = (to_ln(old), to_ln(steady), to_ln(new));
            let off = (c - b).abs();
            prop_assert!(off <= pending + 1e-15 * (1.0 + a.abs()), "off {} pending {}", off, pending);
            if d.abs() <= 0.5 {
                prop_assert!((c - b) * (b - a) >= 0.0, "{} {} {}", a, b, c);
                prop_assert!(((c - a) - OVER * (b - a)).abs() <= 1e-9 * (1.0 + a.abs()));
            } else {
                prop_assert_eq!(new, steady);
                prop_assert_eq!(pending, 0.0);
            }
        }
    }
}
