//! The steady state of a field without lateral inhibition (beta = 0), in
//! extended-range floats.
//!
//! Far from its targets the activity of a large field is a product of thousands of
//! ratios below one (1e-1000 and less on a 512 x 512 maze), so the field keeps it in
//! the log domain, where every update costs logarithms and exponentials. The steady
//! solve needs neither: each value is held as `m * 2^e` (a mantissa in [1/2, 1) and an
//! i32 exponent, so it never underflows), a neighbour's contribution is its mantissa
//! scaled by a power of two built from the exponent bits, and an update is eight fused
//! multiply-adds and one division, with full f64 precision at every magnitude.
//!
//! With beta = 0 the steady value of a free neuron is `B S / (A + S)`, `S` the weighted
//! sum of its neighbours' positive activity (plus `E` at a target), and an obstacle
//! neuron (input `-E`) stays negative, so it passes nothing on, whenever `B S_max <= D
//! E` with `S_max` the sum of the weights times `B`; [`Excitation::applies`] checks
//! that. Obstacles get their value from their final neighbours once, at the end.

use super::kernel::{self, INPUT_FREE, INPUT_INHIBIT, INPUT_TARGET, TINY};
use super::{Field, FieldParams, SteadyReport};
use crate::search::MinItem as HeapItem;

/// Exponent of [`TINY`]: 1e-250 = m 2^-830.
pub(super) const TINY_EXP: i32 = -830;

/// 2^d as an f64 (0 below the normal range: such a term is below rounding next to a
/// term of exponent 0 or more, which every sum here has).
#[inline(always)]
fn pow2(d: i32) -> f64 {
    // exponent bits 0 (d = -1023) are the zero of f64
    f64::from_bits(((d.clamp(-1023, 1023) + 1023) as u64) << 52)
}

/// The exponent of no activity: far below any other, so it drops out of maxima and
/// its terms out of sums without a branch.
pub(super) const ZERO_E: i32 = -(1 << 29);

/// `v = m * 2^e` with m in [1/2, 1), for a positive, finite `v`.
#[inline(always)]
fn split(v: f64) -> (f64, i32) {
    let bits = v.to_bits();
    let ex = ((bits >> 52) & 0x7ff) as i32;
    if ex == 0 {
        return split_subnormal(v);
    }
    (f64::from_bits((bits & !(0x7ff << 52)) | (1022 << 52)), ex - 1022)
}

#[cold]
fn split_subnormal(v: f64) -> (f64, i32) {
    let (m, e) = split(v * pow2(64));
    (m, e - 64)
}

/// The steady-state solver's view of a field: its inputs and weights.
pub(crate) struct Excitation {
    pw: usize,
    a: f64,
    b: f64,
    wo: f64,
    wd: f64,
    /// E = em * 2^ee
    em: f64,
    ee: i32,
    /// Diagonals across a blocked corner are not connected.
    seal: bool,
}

impl Excitation {
    /// Whether the shortcut holds for these parameters: no lateral inhibition, and an
    /// obstacle's activity cannot turn positive however active its neighbours are.
    pub(crate) fn applies(f: &Field) -> bool {
        Self::applies_to(&f.params)
    }

    /// [`Excitation::applies`] for these parameters.
    pub(crate) fn applies_to(p: &FieldParams) -> bool {
        let s_max = p.b * p.mu * (4.0 + 4.0 * std::f64::consts::FRAC_1_SQRT_2);
        p.beta == 0.0 && p.e > 0.0 && p.b * s_max <= p.d * p.e
    }

    pub(crate) fn new(f: &Field) -> Self {
        Self::with(&f.params, f.pw)
    }

    /// The solver's view of fields of these parameters (rows `pw` apart).
    pub(crate) fn with(p: &FieldParams, pw: usize) -> Self {
        let (em, ee) = split(p.e);
        Self {
            pw,
            a: p.a,
            b: p.b,
            wo: p.mu,
            wd: p.mu * std::f64::consts::FRAC_1_SQRT_2,
            em,
            ee,
            seal: p.seal_corners,
        }
    }

    /// The steady value of free or target neuron `k` from its neighbours' current values
    /// (mantissa 0 for no positive activity).
    #[inline(always)]
    fn value(&self, v: &[(f64, i32)], input: &[i8], k: usize) -> (f64, i32) {
        let nb = kernel::kernel_neighbours(self.seal, input, k, self.pw);
        self.value_of(nb.map(|j| v[j]), input[k] == INPUT_TARGET)
    }

    /// The same from the eight neighbour values, orthogonal ones first.
    #[inline(always)]
    pub(super) fn value_of(&self, nb: [(f64, i32); 8], target: bool) -> (f64, i32) {
        let mut top = if target { self.ee } else { ZERO_E };
        for &(_, e) in &nb {
            top = top.max(e);
        }
        if top == ZERO_E {
            return (0.0, ZERO_E);
        }
        let term = |(m, e): (f64, i32)| m * pow2(e - top);
        let mut t = self.wo * (term(nb[0]) + term(nb[1]) + term(nb[2]) + term(nb[3]))
            + self.wd * (term(nb[4]) + term(nb[5]) + term(nb[6]) + term(nb[7]));
        if target {
            t += self.em * pow2(self.ee - top);
        }
        if t <= 0.0 {
            return (0.0, ZERO_E);
        }
        // S = t 2^top; the value is B S / (A + S) = (B t / (A + S)) 2^top
        let (mm, me) = split(self.b * t / (self.a + t * pow2(top)));
        (mm, me + top)
    }
}

/// `v` times `f`, capped at `b`.
#[inline(always)]
fn times(v: (f64, i32), f: (f64, i32), b: (f64, i32)) -> (f64, i32) {
    if v.0 == 0.0 {
        return v;
    }
    let (m, e) = split(v.0 * f.0);
    let e = e.saturating_add(v.1).saturating_add(f.1);
    if e > b.1 || (e == b.1 && m > b.0) {
        b
    } else {
        (m, e)
    }
}

/// How much a neuron changed in a sweep, as the log domain measures it: `g = gm 2^ge`
/// is the factor it changed by and `e` its new exponent. Down to 1e-250 the relative
/// change `1 - exp(-|ln g|)` (at most 1); below (e < -830), where a value's logarithm is
/// what the field keeps, `|ln g|` relative to `|ln activity|`, unbounded, so a far end
/// still rising by orders of magnitude reads as such.
#[inline(always)]
fn sweep_change(gm: f64, ge: i32, e: i32) -> f64 {
    let near = ge.abs() <= 1;
    let g = gm * pow2(ge.clamp(-1, 1));
    let ln_g = if near && (g - 1.0).abs() < 1e-3 {
        // first order is plenty for a convergence test
        (g - 1.0).abs()
    } else {
        (gm.ln() + ge as f64 * std::f64::consts::LN_2).abs()
    };
    if e < TINY_EXP {
        ln_g / (-e as f64 * std::f64::consts::LN_2)
    } else if ln_g < 1e-3 {
        ln_g
    } else {
        -(-ln_g).exp_m1()
    }
}

/// The neurons in sweep order, each with the positions of its neighbours: the sweeps
/// run in this position space. In activity order the neighbours of a position lie near
/// it, so a sweep reads memory almost in sequence instead of jumping along the front of
/// the first pass.
pub(super) struct Positions {
    /// Per position, its kernel neighbours' positions (`len` for a padding, obstacle or
    /// unreached one, which holds no activity).
    nbp: Vec<[u32; 8]>,
    /// Per position, which neighbours come later in the order (and are free).
    later: Vec<u8>,
    targets: Vec<bool>,
    /// The values in sweep order, and a last one that is no activity.
    vp: Vec<(f64, i32)>,
    /// For a sparse solve, which positions are due (none: every one, every sweep).
    due: Option<Due>,
}

/// Which positions the sweeps of a sparse solve update: those whose steady value the
/// changes of their neighbours since their own last update may have moved by more
/// than half the tolerance. A position not due is within that of its steady value
/// given its neighbours (or within its prior's residual more, if it was not updated
/// since the solve began), so skipping it changes no sweep's test.
pub(super) struct Due {
    /// Per position, a bound on |ln| of the change of its steady value since its last
    /// update: the sum of |ln| of its neighbours' changes since, each of which moves
    /// the value by at most as much (`B S / (A + S)` changes by a smaller factor than
    /// `S`, and `S` by no more than its largest term). Infinite: the position is due.
    pending: Vec<f64>,
    /// Per position, how far the predictions of the current sweep moved it from its
    /// value before them (a bound on |ln|): a neighbour updated meanwhile read one.
    swing: Vec<f64>,
    half_tol: f64,
    /// Positions from here on are held (a solve over a region: its border), and
    /// whether one of them came due (the region must grow).
    frozen_from: usize,
    grow: bool,
}

impl Due {
    pub(super) fn new(pending: Vec<f64>, half_tol: f64, frozen_from: usize) -> Self {
        let n = pending.len();
        Self {
            pending,
            swing: vec![0.0; n],
            half_tol,
            frozen_from,
            grow: false,
        }
    }

    /// A position's value changed by `gap` (a bound on |ln| of the ratio): its
    /// neighbours `nbs` are due once the changes add up to more than half the tolerance
    /// (in the log-domain tail relative to |ln| of their value, as the sweeps' test is).
    #[inline]
    fn changed(&mut self, nbs: &[u32; 8], vp: &[(f64, i32)], gap: f64) {
        if gap == 0.0 {
            return;
        }
        for &q in nbs {
            let q = q as usize;
            // the last position is no activity: never due
            let Some(acc) = self.pending.get_mut(q) else {
                continue;
            };
            if *acc == f64::INFINITY {
                continue;
            }
            *acc += gap;
            if *acc <= self.half_tol {
                continue;
            }
            let e = vp[q].1;
            if e >= TINY_EXP || *acc > self.half_tol * (-e as f64 * std::f64::consts::LN_2) {
                *acc = f64::INFINITY;
                self.grow |= q >= self.frozen_from;
            }
        }
    }

    /// The change pending at position `p` (infinite: due).
    pub(super) fn pending(&self, p: usize) -> f64 {
        self.pending[p]
    }

    /// Position `p` is updated now: it is no longer due and has nothing pending.
    /// Returns whether it was due, and how far its predictions moved it.
    #[inline]
    fn take(&mut self, p: usize) -> (bool, f64) {
        if self.pending[p] != f64::INFINITY {
            return (false, 0.0);
        }
        self.pending[p] = 0.0;
        (true, std::mem::take(&mut self.swing[p]))
    }

    /// Position `q` was given a prediction (now `now`, `before` it): it is due, and its
    /// update tells its neighbours how far it moved.
    #[inline]
    fn predicted(&mut self, q: usize, now: (f64, i32), before: (f64, i32)) {
        self.pending[q] = f64::INFINITY;
        self.swing[q] = self.swing[q].max(ln_gap(now, before));
    }
}

/// A bound on |ln(a / b)| for two activities: 0 when equal, infinite when one is none
/// or they are more than a factor of two apart (a neighbour is then due in any case).
#[inline(always)]
pub(super) fn ln_gap(a: (f64, i32), b: (f64, i32)) -> f64 {
    if a == b {
        return 0.0;
    }
    if a.0 == 0.0 || b.0 == 0.0 || (a.1 - b.1).abs() >= 2 {
        return f64::INFINITY;
    }
    // |ln(x / y)| <= |x - y| / min(x, y)
    let at = a.0 * pow2(a.1 - b.1);
    (at - b.0).abs() / at.min(b.0)
}

impl Positions {
    fn new(f: &Field, x: &Excitation, order: &[usize], v: &[(f64, i32)], due: Option<&DueByNeuron>) -> Self {
        let n = f.z.len();
        let mut rank = vec![u32::MAX; n];
        for (p, &k) in order.iter().enumerate() {
            rank[k] = p as u32;
        }
        let len = order.len();
        let none = len as u32;
        let mut nbp: Vec<[u32; 8]> = Vec::with_capacity(len);
        let mut later: Vec<u8> = Vec::with_capacity(len);
        for (p, &k) in order.iter().enumerate() {
            let nbs = kernel::kernel_neighbours(x.seal, &f.input, k, f.pw).map(|nb| {
                if rank[nb] == u32::MAX {
                    none
                } else {
                    rank[nb]
                }
            });
            let bits = nbs.iter().enumerate().fold(0u8, |bits, (i, &q)| {
                let is_later = q != none && q as usize > p && f.input[order[q as usize]] == INPUT_FREE;
                bits | (u8::from(is_later) << i)
            });
            nbp.push(nbs);
            later.push(bits);
        }
        let targets = order.iter().map(|&k| f.input[k] == INPUT_TARGET).collect();
        // the values and a last one of no activity, allocated once
        let mut vp: Vec<(f64, i32)> = Vec::with_capacity(len + 1);
        vp.extend(order.iter().map(|&k| v[k]));
        vp.push((0.0, ZERO_E));
        let due = due.map(|d| Due::new(order.iter().map(|&k| d.pending[k]).collect(), d.half_tol, len));
        Self::from_parts(nbp, later, targets, vp, due)
    }

    /// Positions from their parts: `nbp`, `later` and `targets` for the positions the
    /// sweeps update, `vp` for those and the held ones after them, then no activity.
    pub(super) fn from_parts(
        nbp: Vec<[u32; 8]>,
        later: Vec<u8>,
        targets: Vec<bool>,
        vp: Vec<(f64, i32)>,
        due: Option<Due>,
    ) -> Self {
        Self {
            nbp,
            later,
            targets,
            vp,
            due,
        }
    }

    /// The values, and what is due.
    pub(super) fn into_values(self) -> (Vec<(f64, i32)>, Option<Due>) {
        (self.vp, self.due)
    }

    /// The due state back by padded index (for a new order).
    fn due_back(&self, order: &[usize], d: &mut DueByNeuron) {
        if let Some(at) = &self.due {
            for (p, &k) in order.iter().enumerate() {
                d.pending[k] = at.pending[p];
            }
        }
    }

    /// Gauss-Seidel sweeps until the change is below `tol`, `max_sweeps` are done in all,
    /// (with `stall`) a sweep stalls ([`STALL`]), when the order no longer suits the
    /// values and a new one would do better (without `stall` a stall switches the
    /// prediction off), or a held position came due.
    pub(super) fn sweep(
        &mut self,
        x: &Excitation,
        tol: f64,
        max_sweeps: usize,
        stall: bool,
        report: &mut SteadyReport,
    ) -> Stop {
        let len = self.nbp.len();
        // the prediction given to a neuron in the current sweep, as separate arrays: a
        // later neighbour's stamp is read at random, and a stamp alone is 4 bytes
        let mut stamp = vec![u32::MAX; len + 1];
        let mut base = vec![(0.0, ZERO_E); len + 1];
        let mut factor = vec![(1.0, 0); len + 1];
        let mut predict = true;
        let mut last = f64::INFINITY;
        let (nbp, vp, due) = (&self.nbp, &mut self.vp, &mut self.due);
        while !report.converged && report.sweeps < max_sweeps {
            let sweep = if predict {
                (report.sweeps % (u32::MAX as usize - 2)) as u32
            } else {
                u32::MAX - 1
            };
            let mut change: f64 = 0.0;
            for p in 0..len {
                // how far the predictions of this sweep moved it (sparse solves)
                let mut swing = 0.0;
                if let Some(d) = due.as_mut() {
                    let (was, s) = d.take(p);
                    if !was {
                        continue;
                    }
                    swing = s;
                }
                report.updates += 1;
                let nbs = nbp[p];
                let mask = if predict { self.later[p] } else { 0 };
                let stamped = mask != 0 && stamp[p] == sweep;
                if stamped {
                    // pass the prediction on to the later neighbours not yet given one
                    let f = factor[p];
                    for (i, &q) in nbs.iter().enumerate() {
                        let q = q as usize;
                        if mask & (1 << i) != 0 && stamp[q] != sweep {
                            base[q] = vp[q];
                            factor[q] = f;
                            stamp[q] = sweep;
                            // a later neighbour is predicted no higher than this one: in
                            // an order that does not yet suit the values, a factor from
                            // far upstream sent the far end of a 2048 x 2048 map to B
                            vp[q] = times(vp[q], f, vp[p]);
                            if let Some(d) = due.as_mut() {
                                d.predicted(q, vp[q], base[q]);
                            }
                        }
                    }
                }
                let (om, oe) = vp[p];
                let (nm, ne) = x.value_of(nbs.map(|q| vp[q as usize]), self.targets[p]);
                vp[p] = (nm, ne);
                if let Some(d) = due.as_mut() {
                    // a neighbour read the value before this sweep's predictions, one of
                    // them, or the last (`om`)
                    let gap = if swing > 0.0 {
                        ln_gap((nm, ne), base[p]) + swing
                    } else {
                        ln_gap((nm, ne), (om, oe))
                    };
                    d.changed(&nbs, vp, gap);
                }
                if om == 0.0 || nm == 0.0 {
                    change = change.max(if om == nm { 0.0 } else { 1.0 });
                    continue;
                }
                // The change against the value the neuron held, prediction included: at the
                // end of a sweep in which no neuron moved by more than `tol` each one is
                // within `tol` of its steady value given its neighbours' (the later ones
                // were held at their predicted values, which their updates then confirmed).
                // A bound without division first: most neurons set no new maximum.
                let om_at = om * pow2((oe - ne).clamp(-2, 2));
                let diff = (nm - om_at).abs();
                let scale_ln = if ne < TINY_EXP {
                    -ne as f64 * std::f64::consts::LN_2
                } else {
                    1.0
                };
                if (oe - ne).abs() >= 2 || diff > change * scale_ln * nm.min(om_at) {
                    let (hm, he) = split(nm / om);
                    change = change.max(sweep_change(hm, he + ne - oe, ne));
                }
                if mask == 0 {
                    continue;
                }
                // the later neighbours are predicted to change as this one did since the
                // last sweep: new value / value at the start of the sweep
                let (bm, be) = if stamped { base[p] } else { (om, oe) };
                if let Some(d) = due.as_ref() {
                    // a sparse solve predicts only what moved: a prediction makes the
                    // neighbours due
                    if ln_gap((nm, ne), (bm, be)) <= d.half_tol * scale_ln {
                        continue;
                    }
                }
                let (gm, ge) = split(nm / bm);
                let g = (gm, ge + ne - be);
                for (i, &q) in nbs.iter().enumerate() {
                    let q = q as usize;
                    if mask & (1 << i) != 0 {
                        let b = if stamp[q] == sweep { base[q] } else { vp[q] };
                        base[q] = b;
                        factor[q] = g;
                        stamp[q] = sweep;
                        vp[q] = times(b, g, (nm, ne));
                        if let Some(d) = due.as_mut() {
                            d.predicted(q, vp[q], b);
                        }
                    }
                }
            }
            report.sweeps += 1;
            report.max_change = change;
            if due.as_ref().is_some_and(|d| d.grow) {
                return Stop::Grow;
            }
            if change <= tol && predict {
                // A sweep with predictions can settle where a neuron was computed from
                // a later neighbour held at its prediction (capped at the neuron's own
                // value) that another neuron then predicted again: each update is
                // small, yet that neuron is off its steady value. So a solve ends only
                // on a plain sweep, which reads every neighbour as it is.
                predict = false;
                last = change;
                continue;
            }
            report.converged = change <= tol;
            if !report.converged && change > STALL * last {
                if stall {
                    // a new order first, with the prediction
                    return Stop::Stalled;
                }
                // the prediction stopped helping: plain Gauss-Seidel converges
                // monotonically
                predict = false;
            }
            last = change;
        }
        Stop::Done
    }
}

/// Why [`Positions::sweep`] stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Stop {
    /// Converged, or out of sweeps.
    Done,
    /// The order no longer suits the values.
    Stalled,
    /// A held position came due: the region must grow.
    Grow,
}

/// `exp(l)` as `m 2^e` with m in [1/2, 1), at any magnitude.
pub(super) fn from_ln(l: f64) -> (f64, i32) {
    let e = (l / std::f64::consts::LN_2).floor() as i32 + 1;
    let (m, de) = split((l - e as f64 * std::f64::consts::LN_2).exp());
    (m, e + de)
}

/// `ln(m 2^e)` (for m > 0).
pub(super) fn to_ln((m, e): (f64, i32)) -> f64 {
    m.ln() + e as f64 * std::f64::consts::LN_2
}

/// A value's place in activity order (`m 2^e` with m in [1/2, 1) is ordered as e + m),
/// as an unsigned key that sorts the same way.
pub(super) fn order_key((m, e): (f64, i32)) -> u64 {
    let f = e as f64 + m;
    let bits = f.to_bits();
    if bits >> 63 == 1 {
        !bits
    } else {
        bits | (1 << 63)
    }
}

/// `order` sorted by activity, highest first, ties kept in their order: each key is
/// computed once (sorting by a key function read two values at random in every
/// comparison), and the unstable sort on (key, place) gives the stable sort's order.
fn sorted_by_activity(order: &[usize], v: &[(f64, i32)]) -> Vec<usize> {
    let mut keyed: Vec<(u64, u32)> = order
        .iter()
        .enumerate()
        .map(|(p, &k)| (!order_key(v[k]), p as u32))
        .collect();
    keyed.sort_unstable();
    // a new vector: collecting in place would keep the keys' allocation, twice the size
    let mut out = Vec::with_capacity(keyed.len());
    out.extend(keyed.iter().map(|&(_, p)| order[p as usize]));
    out
}

/// How many times a solve may sort its neurons again by their values.
pub(super) const MAX_REORDERS: usize = 8;

/// A sweep whose change is above this share of the last one's has stalled: the
/// neurons are sorted again (and the prediction starts over), or once they have been
/// [`MAX_REORDERS`] times, the prediction is switched off.
const STALL: f64 = 0.9;

/// The due state of a sparse solve by padded index ([`Due::pending`]), carried across
/// a new order.
struct DueByNeuron {
    pending: Vec<f64>,
    half_tol: f64,
}

impl Field {
    /// [`Field::solve_steady`] for a field where [`Excitation::applies`]: a first pass
    /// sets the neurons highest activity first from the neighbours already set (as
    /// fast marching does for travel times; a value set from the higher neighbours is a
    /// lower bound, since neighbours only raise a neuron), then Gauss-Seidel sweeps in
    /// that order, each neuron's later neighbours first scaled by the change its own
    /// upstream went through. The change of a sweep is relative, at every magnitude.
    ///
    /// The first pass misses what a neuron gets back from the neurons after it, most in
    /// open space, so it can order a region from the wrong side: a room it reached first
    /// through a corridor whose steady activity comes through another, wider way. A
    /// correction then crosses that region against the sweep order, a cell a sweep
    /// (over 100 sweeps on a 512 x 512 map of rectangles). So when the sweeps stall
    /// the neurons are sorted again by their current values and the sweeps go on in
    /// that order.
    pub(crate) fn solve_excitation(&mut self, tol: f64, max_sweeps: usize) -> SteadyReport {
        let x = Excitation::new(self);
        let n = self.z.len();
        // (mantissa, exponent) side by side: a neighbour is one read
        let mut v = vec![(0.0f64, ZERO_E); n];
        let mut done = vec![false; n];
        let targets: Vec<usize> = self.map_indices().filter(|&k| self.input[k] == INPUT_TARGET).collect();
        let order = self.first_pass(&x, &mut v, &mut done, &targets);
        self.excitation_sweeps(&x, order, v, None, tol, max_sweeps)
    }

    /// [`Field::solve_excitation`] from a previous steady state instead of the first
    /// pass: `prior(k)` is ln of the activity neuron `k` (padded index) had, `None` for
    /// none. The neurons the targets reach now start from it, sorted by it; neurons cut
    /// off start (and stay) at rest. Neurons the targets reach now that had no
    /// activity before (a door opened onto them) are set by the first pass from the
    /// others, highest first: sweeps alone would carry activity into such a region a
    /// cell a sweep.
    ///
    /// With `changed` (padded indices of the neurons whose input differs from the
    /// prior's), the sweeps are sparse: they update only the neurons a change may have
    /// moved by more than half the tolerance ([`Due`]), starting with those neurons,
    /// their neighbours and the neurons set afresh. Without it, every neuron every sweep.
    pub(crate) fn solve_excitation_from(
        &mut self,
        prior: impl Fn(usize) -> Option<f64>,
        changed: Option<&[usize]>,
        tol: f64,
        max_sweeps: usize,
    ) -> SteadyReport {
        let x = Excitation::new(self);
        let n = self.z.len();
        let mut v = vec![(0.0f64, ZERO_E); n];
        let mut order = self.reached(&x);
        // every neuron but the fresh ones is set; obstacles and padding are skipped
        let mut done = vec![true; n];
        let mut fresh = Vec::new();
        for &k in &order {
            let Some(l) = prior(k) else {
                done[k] = false;
                fresh.push(k);
                continue;
            };
            v[k] = from_ln(l);
        }
        if !fresh.is_empty() {
            // the fresh ones that border a set neuron (or are targets) start the pass
            let edge: Vec<usize> = fresh
                .iter()
                .copied()
                .filter(|&k| self.input[k] == INPUT_TARGET || self.around(k).any(|(nk, _)| done[nk] && v[nk].0 > 0.0))
                .collect();
            self.first_pass(&x, &mut v, &mut done, &edge);
        }
        order.sort_unstable_by_key(|&k| std::cmp::Reverse(order_key(v[k])));
        let due = changed.map(|changed| {
            let mut d = DueByNeuron {
                pending: vec![0.0; n],
                half_tol: 0.5 * tol,
            };
            for &k in changed.iter().chain(&fresh) {
                d.pending[k] = f64::INFINITY;
                for nb in kernel::neighbours8(k, self.pw) {
                    d.pending[nb] = f64::INFINITY;
                }
            }
            d
        });
        self.excitation_sweeps(&x, order, v, due, tol, max_sweeps)
    }

    /// The free and target neurons the targets reach through the kernel's connections.
    fn reached(&self, x: &Excitation) -> Vec<usize> {
        let n = self.z.len();
        // padding and obstacles are never reached
        let mut seen = vec![true; n];
        let mut stack = Vec::new();
        for k in self.map_indices() {
            match self.input[k] {
                INPUT_INHIBIT => {}
                INPUT_TARGET => stack.push(k),
                _ => seen[k] = false,
            }
        }
        // room for every neuron at once: grown by doubling it could hold twice as much
        let mut out = Vec::with_capacity(self.width * self.height);
        out.extend_from_slice(&stack);
        while let Some(k) = stack.pop() {
            for nb in kernel::kernel_neighbours(x.seal, &self.input, k, self.pw) {
                if !seen[nb] {
                    seen[nb] = true;
                    out.push(nb);
                    stack.push(nb);
                }
            }
        }
        out
    }

    /// The Gauss-Seidel sweeps of a steady solve from the values `v` in `order` (sparse
    /// with `due`), then the values back into the field.
    fn excitation_sweeps(
        &mut self,
        x: &Excitation,
        mut order: Vec<usize>,
        mut v: Vec<(f64, i32)>,
        mut due: Option<DueByNeuron>,
        tol: f64,
        max_sweeps: usize,
    ) -> SteadyReport {
        let mut report = SteadyReport {
            sweeps: 0,
            max_change: if order.is_empty() { 0.0 } else { f64::INFINITY },
            converged: order.is_empty(),
            updates: 0,
        };
        let mut reorders = 0;
        loop {
            let mut at = Positions::new(self, x, &order, &v, due.as_ref());
            let stop = at.sweep(x, tol, max_sweeps, reorders < MAX_REORDERS, &mut report);
            for (&k, &vk) in order.iter().zip(&at.vp) {
                v[k] = vk;
            }
            if stop != Stop::Stalled {
                break;
            }
            if let Some(d) = due.as_mut() {
                at.due_back(&order, d);
            }
            reorders += 1;
            order = sorted_by_activity(&order, &v);
        }
        // back to the field's representation; obstacles take their value from the final
        // neighbours
        for &k in &order {
            let (mk, ek) = v[k];
            if mk == 0.0 {
                continue;
            }
            let z = if ek >= -1021 {
                mk * pow2(ek)
            } else {
                mk * pow2(ek + 600) * pow2(-600)
            };
            self.z[k] = z;
            if z < TINY {
                self.lz[k] = to_ln((mk, ek));
            }
        }
        let c = self.consts;
        let pw = self.pw;
        let blocked: Vec<usize> = self.map_indices().filter(|&k| self.input[k] == INPUT_INHIBIT).collect();
        for k in blocked {
            let (zn, l) = kernel::update(&c, &self.z, &self.lz, &self.input, k, pw, f64::INFINITY);
            self.store(k, zn, l);
        }
        report
    }

    /// The first pass: free and target neurons not yet `done` (from rest: all of them)
    /// highest activity first, each set from its neighbours already set, starting from
    /// `start` (the targets, or the neurons bordering those set). Returns them in that
    /// order (neurons it does not reach keep no activity and are left out).
    fn first_pass(&self, x: &Excitation, v: &mut [(f64, i32)], done: &mut [bool], start: &[usize]) -> Vec<usize> {
        let n = self.z.len();
        let mut key = vec![f64::NEG_INFINITY; n];
        let mut heap = std::collections::BinaryHeap::new();
        // m * 2^e is ordered as e + m for mantissas in [1/2, 1)
        let order_key = |m: f64, e: i32| e as f64 + m;
        for &k in start {
            // a target first; another neuron by the value its set neighbours give it
            let kt = if self.input[k] == INPUT_TARGET {
                f64::INFINITY
            } else {
                let (tm, te) = x.value(v, &self.input, k);
                if tm == 0.0 {
                    continue;
                }
                order_key(tm, te)
            };
            key[k] = kt;
            heap.push(HeapItem(-kt, k));
        }
        // from rest the pass sets every reached neuron: room for all at once
        let mut order = if done.iter().any(|&d| d) {
            Vec::new()
        } else {
            Vec::with_capacity(self.width * self.height)
        };
        while let Some(HeapItem(neg, k)) = heap.pop() {
            if done[k] || -neg < key[k] {
                continue;
            }
            done[k] = true;
            order.push(k);
            v[k] = x.value(v, &self.input, k);
            for (nk, _) in self.around(k) {
                if done[nk] || self.input[nk] == INPUT_INHIBIT {
                    continue;
                }
                let (tm, te) = x.value(v, &self.input, nk);
                let kt = order_key(tm, te);
                if tm > 0.0 && kt > key[nk] {
                    key[nk] = kt;
                    heap.push(HeapItem(-kt, nk));
                }
            }
        }
        order
    }
}
