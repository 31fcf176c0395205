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

/// Exponent of [`TINY`]: 1e-250 = m 2^-830.
pub(super) const TINY_EXP: i32 = -830;

/// What a change in ln of an activity of exponent `e` is measured against: 1 down to
/// 2^[`TINY_EXP`] (a relative change), below it |ln activity| (about `-e ln 2`), where
/// the field keeps a value's logarithm. The tolerance of every solve and settle is
/// read so.
#[inline(always)]
pub(super) fn ln_scale(e: i32) -> f64 {
    if e < TINY_EXP {
        -e as f64 * std::f64::consts::LN_2
    } else {
        1.0
    }
}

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
pub(super) fn split(v: f64) -> (f64, i32) {
    let bits = v.to_bits();
    let ex = ((bits >> 52) & 0x7ff) as i32;
    if ex == 0 {
        return split_subnormal(v);
    }
    (f64::from_bits((bits & !(0x7ff << 52)) | (1022 << 52)), ex - 1022)
}

#[cold]
fn split_subnormal(v: f64) -> (f64, i32) {
    // zero would recurse without end
    assert!(v > 0.0, "split of {v}: no activity has no mantissa");
    let (m, e) = split(v * pow2(64));
    (m, e - 64)
}

/// The steady-state solver's view of a field: its inputs and weights.
#[derive(Clone)]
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

/// How far (in powers of two) a scaled value may stray from its position's reference,
/// and a neighbour's reference from a position's own, before the sweeps rescale it or
/// update that position in extended range: every term of a sum then lies within 2^±801,
/// a factor and a prediction within 2^±1200 are checked before they are kept, so
/// nothing overflows or underflows in plain f64 unseen. (256 rescaled 143 133 values in
/// a maze512 solve, 400 58 319, 0.87x the time.)
const SPAN: i32 = 400;

/// The exponent `split` gives a positive, normal f64 (mantissa in [1/2, 1)).
#[inline(always)]
fn expo(w: f64) -> i32 {
    ((w.to_bits() >> 52) & 0x7ff) as i32 - 1022
}

/// A neuron's activity `w 2^ex` in extended range (no activity for `w = 0`).
#[inline(always)]
fn extended(w: f64, ex: i32) -> (f64, i32) {
    if w == 0.0 {
        return (0.0, ZERO_E);
    }
    let (m, e) = split(w);
    (m, e + ex)
}

/// A bound on |ln(a / b)| for two positive scaled values of one position (0 when
/// equal, infinite when one is no activity or not a number).
#[inline(always)]
fn ln_gap_scaled(a: f64, b: f64) -> f64 {
    if a == b {
        return 0.0;
    }
    if a > 0.0 && b > 0.0 && a < f64::INFINITY && b < f64::INFINITY {
        // |ln(x / y)| <= |x - y| / min(x, y)
        (a - b).abs() / a.min(b)
    } else {
        f64::INFINITY
    }
}

/// The neurons in sweep order, each with the positions of its neighbours: the sweeps
/// run in this position space. In activity order the neighbours of a position lie near
/// it, so a sweep reads memory almost in sequence instead of jumping along the front of
/// the first pass.
///
/// Each position holds its activity as a plain f64 `w` against a reference exponent
/// of its own, `w 2^ex`, and each neighbour's weight comes premultiplied by the ratio
/// of the two references: a neighbour's contribution is one multiply-add, without the
/// exponent arithmetic of extended range, at any magnitude. A value that strays more
/// than [`SPAN`] powers of two from its reference is rescaled (exactly: a power of
/// two), and a position whose neighbours' references lie farther than that from its
/// own is updated in extended range.
struct Positions {
    /// Per position, its kernel neighbours' positions (`len` for a padding, obstacle or
    /// unreached one, which holds no activity).
    nbp: Vec<[u32; 8]>,
    /// Per position, which neighbours come later in the order (and are free).
    later: Vec<u8>,
    targets: Vec<bool>,
    /// The values `w 2^ex` in sweep order, and a last one that is no activity.
    w: Vec<f64>,
    ex: Vec<i32>,
    /// Per position updated, its neighbours' weights times 2^(their ex - its ex), and
    /// whether a reference is out of [`SPAN`] (the position is updated in extended range).
    coef: Vec<[f64; 8]>,
    wide: Vec<bool>,
    /// The weights by neighbour slot, and the model.
    weight: [f64; 8],
    x: Excitation,
    /// For a sparse solve, which positions are due (none: every one, every sweep).
    due: Option<Due>,
}

/// Which positions the sweeps of a sparse solve update: those whose steady value the
/// changes of their neighbours since their own last update may have moved by more
/// than half the tolerance. A position not due is within that of its steady value
/// given its neighbours (or within its prior's residual more, if it was not updated
/// since the solve began), so skipping it changes no sweep's test.
struct Due {
    /// Per position, a bound on |ln| of the change of its steady value since its last
    /// update: the sum of |ln| of its neighbours' changes since, each of which moves
    /// the value by at most as much (`B S / (A + S)` changes by a smaller factor than
    /// `S`, and `S` by no more than its largest term). Infinite: the position is due.
    pending: Vec<f64>,
    /// Per position, how far the predictions of the current sweep moved it from its
    /// value before them (a bound on |ln|): a neighbour updated meanwhile read one.
    swing: Vec<f64>,
    half_tol: f64,
}

impl Due {
    fn new(pending: Vec<f64>, half_tol: f64) -> Self {
        let n = pending.len();
        Self {
            pending,
            swing: vec![0.0; n],
            half_tol,
        }
    }

    /// A position's value changed by `gap` (a bound on |ln| of the ratio): its
    /// neighbours `nbs` are due once the changes add up to more than half the tolerance
    /// (in the log-domain tail relative to |ln| of their value, as the sweeps' test is;
    /// `exponent` gives a position's exponent).
    #[inline]
    fn changed(&mut self, nbs: &[u32; 8], exponent: impl Fn(usize) -> i32, gap: f64) {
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
            let e = exponent(q);
            if *acc > self.half_tol * ln_scale(e) {
                *acc = f64::INFINITY;
            }
        }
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

    /// Position `q` was given a prediction that moved it by `gap` (a bound on |ln|): it
    /// is due, and its update tells its neighbours how far it moved.
    #[inline]
    fn predicted(&mut self, q: usize, gap: f64) {
        self.pending[q] = f64::INFINITY;
        self.swing[q] = self.swing[q].max(gap);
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

/// The prediction of the current sweep, by position: its stamp (the sweep that gave
/// it; a later neighbour's is read at random, and a stamp alone is 4 bytes), the
/// position's value before it (scaled to its reference, times 2 to the power beside
/// it, 0 unless the position was rescaled since), and the factor it was scaled by
/// (`m 2^e`, plain where `e` is 0; not a number: none to pass on). Both are exact at
/// any magnitude: in the far tail a first pass can be off by more than f64's range,
/// and a prediction dropped there would leave the correction to creep a cell a sweep.
struct Prediction {
    stamp: Vec<u32>,
    base: Vec<(f64, i32)>,
    factor: Vec<(f64, i32)>,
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
            let nks = kernel::kernel_neighbours(x.seal, &f.input, k, f.pw);
            let nbs = nks.map(|nb| if rank[nb] == u32::MAX { none } else { rank[nb] });
            let bits = (0..8).fold(0u8, |bits, i| {
                let is_later = nbs[i] != none && nbs[i] as usize > p && f.input[nks[i]] == INPUT_FREE;
                bits | (u8::from(is_later) << i)
            });
            nbp.push(nbs);
            later.push(bits);
        }
        drop(rank);
        let targets = order.iter().map(|&k| f.input[k] == INPUT_TARGET).collect();
        // the values and a last one of no activity, allocated once
        let mut vp: Vec<(f64, i32)> = Vec::with_capacity(len + 1);
        vp.extend(order.iter().map(|&k| v[k]));
        vp.push((0.0, ZERO_E));
        let due = due.map(|d| Due::new(order.iter().map(|&k| d.pending[k]).collect(), d.half_tol));
        let mut w: Vec<f64> = Vec::with_capacity(vp.len());
        w.extend(vp.iter().map(|&(m, _)| m));
        let mut ex: Vec<i32> = Vec::with_capacity(vp.len());
        ex.extend(vp.iter().map(|&(m, e)| if m == 0.0 { 0 } else { e }));
        // a position with no activity yet takes its reference from its neighbours
        for p in 0..len {
            if w[p] == 0.0 {
                let top = nbp[p]
                    .iter()
                    .map(|&q| vp[q as usize])
                    .filter(|v| v.0 > 0.0)
                    .map(|v| v.1)
                    .max();
                ex[p] = top.unwrap_or(0);
            }
        }
        drop(vp);
        let (wo, wd) = (x.wo, x.wd);
        let mut at = Self {
            nbp,
            later,
            targets,
            w,
            ex,
            coef: vec![[0.0; 8]; len],
            wide: vec![false; len],
            weight: [wo, wo, wo, wo, wd, wd, wd, wd],
            x: x.clone(),
            due,
        };
        for p in 0..len {
            at.row(p);
        }
        at
    }

    /// Position `p`'s coefficients from the references as they are.
    fn row(&mut self, p: usize) {
        let len = self.nbp.len();
        let ep = self.ex[p];
        let mut wide = self.targets[p] && (self.x.ee - ep).abs() > SPAN;
        let mut c = [0.0; 8];
        for (i, &q) in self.nbp[p].iter().enumerate() {
            let q = q as usize;
            // the last position (no activity) adds nothing
            if q >= len {
                continue;
            }
            let d = self.ex[q] - ep;
            if d.abs() > SPAN {
                wide = true;
            } else {
                c[i] = self.weight[i] * pow2(d);
            }
        }
        self.coef[p] = c;
        self.wide[p] = wide;
    }

    /// [`Positions::hold`] for a new value `nw` scaled to `p`'s reference (not a
    /// number where it is out of plain range), with `wide` the value in extended range
    /// where it was computed so.
    #[inline(always)]
    fn hold_scaled(&mut self, p: usize, nw: f64, wide: Option<(f64, i32)>, pred: &mut Prediction) {
        if nw == 0.0 || (nw > 0.0 && expo(nw).abs() <= SPAN) {
            self.w[p] = nw;
        } else {
            let v = wide.unwrap_or_else(|| extended(nw, self.ex[p]));
            self.hold(p, v, pred);
        }
    }

    /// Position `p` (updated by the sweeps) holds `v` from now on: scaled to its
    /// reference where that is within [`SPAN`], else under a new reference, with its
    /// coefficients and its neighbours' brought up to date and its prediction's base
    /// scaled along (or dropped where it would leave the range).
    fn hold(&mut self, p: usize, v: (f64, i32), pred: &mut Prediction) {
        if v.0 == 0.0 {
            self.w[p] = 0.0;
            return;
        }
        let d = v.1 - self.ex[p];
        if d.abs() <= SPAN {
            self.w[p] = v.0 * pow2(d);
            return;
        }
        self.ex[p] = v.1;
        self.w[p] = v.0;
        pred.base[p].1 -= d;
        self.row(p);
        let len = self.nbp.len();
        for i in 0..8 {
            let q = self.nbp[p][i] as usize;
            if q < len {
                self.row(q);
            }
        }
    }

    /// The value of position `p` in extended range.
    fn value(&self, p: usize) -> (f64, i32) {
        extended(self.w[p], self.ex[p])
    }

    /// The exponent of position `p`'s value (`ZERO_E` for none).
    #[inline(always)]
    fn exponent(w: &[f64], ex: &[i32], q: usize) -> i32 {
        if w[q] == 0.0 {
            ZERO_E
        } else {
            ex[q] + expo(w[q])
        }
    }

    /// The positions sorted again by their values, highest first, ties kept in their
    /// order, in place: returns the new order as old positions. The references and
    /// coefficients move with their positions (a coefficient belongs to a neighbour
    /// slot, not a position), so no row is built again; what is pending moves along.
    fn reorder(&mut self) -> Vec<u32> {
        let len = self.nbp.len();
        // each key computed once (a key function would read two values at random in
        // every comparison); the unstable sort on (key, place) gives the stable order
        let mut keyed: Vec<(u64, u32)> = (0..len).map(|p| (!order_key(self.value(p)), p as u32)).collect();
        keyed.sort_unstable();
        let mut perm = Vec::with_capacity(len);
        perm.extend(keyed.iter().map(|&(_, p)| p));
        drop(keyed);
        // old position -> new, for the neighbours (the last, no activity, stays)
        let mut to = vec![0u32; len];
        for (np, &op) in perm.iter().enumerate() {
            to[op as usize] = np as u32;
        }
        // in place along the permutation's cycles
        let mut moved = vec![false; len];
        for start in 0..len {
            if moved[start] || perm[start] as usize == start {
                continue;
            }
            let (nbp, coef, w, ex) = (self.nbp[start], self.coef[start], self.w[start], self.ex[start]);
            let (target, wide) = (self.targets[start], self.wide[start]);
            let pending = self.due.as_ref().map(|d| d.pending[start]);
            let mut j = start;
            loop {
                moved[j] = true;
                let k = perm[j] as usize;
                if k == start {
                    self.nbp[j] = nbp;
                    self.coef[j] = coef;
                    (self.w[j], self.ex[j], self.targets[j], self.wide[j]) = (w, ex, target, wide);
                    if let (Some(d), Some(v)) = (self.due.as_mut(), pending) {
                        d.pending[j] = v;
                    }
                    break;
                }
                self.nbp[j] = self.nbp[k];
                self.coef[j] = self.coef[k];
                (self.w[j], self.ex[j], self.targets[j], self.wide[j]) =
                    (self.w[k], self.ex[k], self.targets[k], self.wide[k]);
                if let Some(d) = self.due.as_mut() {
                    d.pending[j] = d.pending[k];
                }
                j = k;
            }
        }
        drop(moved);
        for (p, nbs) in self.nbp.iter_mut().enumerate() {
            let mut bits = 0u8;
            for (i, q) in nbs.iter_mut().enumerate() {
                if (*q as usize) < len {
                    *q = to[*q as usize];
                    bits |= u8::from(*q as usize > p && !self.targets[*q as usize]) << i;
                }
            }
            self.later[p] = bits;
        }
        if let Some(d) = self.due.as_mut() {
            d.swing.iter_mut().for_each(|s| *s = 0.0);
        }
        perm
    }

    /// Later neighbour `q` of `p` is predicted: its value `bq` before this sweep's
    /// predictions (scaled to `q`, times 2 to the power beside it) times the factor
    /// `g`, no higher than `p`'s value: `cap` scaled to `p`, or `cap_ext` where that is
    /// out of plain range.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn predict<const SPARSE: bool>(
        &mut self,
        p: usize,
        q: usize,
        bq: (f64, i32),
        g: (f64, i32),
        cap: f64,
        cap_ext: Option<(f64, i32)>,
        pred: &mut Prediction,
    ) {
        if !self.wide[p] && bq.1 == 0 && g.1 == 0 && cap_ext.is_none() {
            let v = (bq.0 * g.0).min(cap * pow2(self.ex[p] - self.ex[q]));
            if v > 0.0 && expo(v).abs() <= SPAN {
                self.w[q] = v;
                if let Some(d) = self.due.as_mut().filter(|_| SPARSE) {
                    d.predicted(q, ln_gap_scaled(v, bq.0));
                }
                return;
            }
        }
        // in extended range
        let b_ext = extended(bq.0, self.ex[q] + bq.1);
        let (gm, ge) = split(g.0);
        let c_ext = cap_ext.unwrap_or_else(|| extended(cap, self.ex[p]));
        let v = times(b_ext, (gm, ge + g.1), c_ext);
        self.hold(q, v, pred);
        if let Some(d) = self.due.as_mut().filter(|_| SPARSE) {
            d.predicted(q, ln_gap(v, b_ext));
        }
    }

    /// A bound on |ln| of the ratio of position `p`'s new value (`nw` scaled, not a
    /// number where out of plain range; `wide` in extended range where computed so) to
    /// a value `b` of it (scaled, times 2 to the power beside it).
    #[inline(always)]
    fn gap_to(&self, p: usize, nw: f64, wide: Option<(f64, i32)>, b: (f64, i32)) -> f64 {
        if b.1 == 0 && !nw.is_nan() {
            return ln_gap_scaled(nw, b.0);
        }
        let n = wide.unwrap_or_else(|| extended(nw, self.ex[p]));
        ln_gap(n, extended(b.0, self.ex[p] + b.1))
    }

    /// The factor position `p` changed by since the start of the sweep (new value as
    /// [`Positions::gap_to`] takes it, over `b`): plain where it is within 2^±800, else
    /// `m 2^e`; not a number where `b` is no activity.
    #[inline(always)]
    fn factor(&self, p: usize, nw: f64, wide: Option<(f64, i32)>, b: (f64, i32)) -> (f64, i32) {
        if b.1 == 0 && !nw.is_nan() {
            let g = nw / b.0;
            if g > 0.0 && expo(g).abs() <= 2 * SPAN {
                return (g, 0);
            }
        }
        let n = wide.unwrap_or_else(|| extended(nw, self.ex[p]));
        let be = extended(b.0, self.ex[p] + b.1);
        if n.0 == 0.0 || be.0 == 0.0 {
            return (f64::NAN, 0);
        }
        let (gm, ge) = split(n.0 / be.0);
        let ge = ge + n.1 - be.1;
        if ge.abs() <= 2 * SPAN {
            (gm * pow2(ge), 0)
        } else {
            (gm, ge)
        }
    }

    /// Gauss-Seidel sweeps until the change is below `tol`, `max_sweeps` are done in all,
    /// (with `stall`) a sweep stalls ([`STALL`]), when the order no longer suits the
    /// values and a new one would do better (without `stall` a stall switches the
    /// prediction off).
    fn sweep(&mut self, tol: f64, max_sweeps: usize, stall: bool, report: &mut SteadyReport) -> Stop {
        if self.due.is_some() {
            self.sweeps::<true>(tol, max_sweeps, stall, report)
        } else {
            self.sweeps::<false>(tol, max_sweeps, stall, report)
        }
    }

    /// [`Positions::sweep`]s until they converge or run out: where they stall, the
    /// positions are sorted again in place ([`Positions::reorder`]; `moved` is given
    /// each new order as old positions) and the sweeps go on, up to [`MAX_REORDERS`]
    /// times counted in `reorders`.
    fn sweep_in_order(
        &mut self,
        tol: f64,
        max_sweeps: usize,
        reorders: &mut usize,
        report: &mut SteadyReport,
        mut moved: impl FnMut(&[u32]),
    ) {
        loop {
            if self.sweep(tol, max_sweeps, *reorders < MAX_REORDERS, report) == Stop::Done {
                return;
            }
            *reorders += 1;
            moved(&self.reorder());
        }
    }

    /// [`Positions::sweep`], sparse or dense.
    fn sweeps<const SPARSE: bool>(
        &mut self,
        tol: f64,
        max_sweeps: usize,
        stall: bool,
        report: &mut SteadyReport,
    ) -> Stop {
        let len = self.nbp.len();
        let mut pred = Prediction {
            stamp: vec![u32::MAX; len + 1],
            base: vec![(0.0, 0); len + 1],
            factor: vec![(f64::NAN, 0); len + 1],
        };
        let mut predict = true;
        let mut last = f64::INFINITY;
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
                if let Some(d) = self.due.as_mut().filter(|_| SPARSE) {
                    let (was, s) = d.take(p);
                    if !was {
                        continue;
                    }
                    swing = s;
                }
                report.updates += 1;
                let nbs = self.nbp[p];
                let mask = if predict { self.later[p] } else { 0 };
                let stamped = mask != 0 && pred.stamp[p] == sweep;
                if stamped {
                    // pass the prediction on to the later neighbours not yet given one
                    let f = pred.factor[p];
                    if !f.0.is_nan() {
                        let cap = self.w[p];
                        for (i, &q) in nbs.iter().enumerate() {
                            let q = q as usize;
                            if mask & (1 << i) != 0 && pred.stamp[q] != sweep {
                                let bq = (self.w[q], 0);
                                pred.base[q] = bq;
                                pred.factor[q] = f;
                                pred.stamp[q] = sweep;
                                // a later neighbour is predicted no higher than this
                                // one: in an order that does not yet suit the values, a
                                // factor from far upstream sent the far end of a 2048 x
                                // 2048 map to B
                                self.predict::<SPARSE>(p, q, bq, f, cap, None, &mut pred);
                            }
                        }
                    }
                }
                let ow = self.w[p];
                // the new value scaled to p's reference (`nw`; not a number where that
                // is out of plain range), and in extended range where it was computed so
                let (nw, wide) = if self.wide[p] {
                    let (w, ex) = (&self.w, &self.ex);
                    let v = self
                        .x
                        .value_of(nbs.map(|q| extended(w[q as usize], ex[q as usize])), self.targets[p]);
                    let d = v.1 - self.ex[p];
                    let nw = if v.0 == 0.0 {
                        0.0
                    } else if d.abs() <= 2 * SPAN {
                        v.0 * pow2(d)
                    } else {
                        f64::NAN
                    };
                    (nw, Some(v))
                } else {
                    (self.value_scaled(p, &nbs), None)
                };
                if SPARSE {
                    // a neighbour read the value before this sweep's predictions, one of
                    // them, or the last (`ow`)
                    let gap = if swing > 0.0 {
                        self.gap_to(p, nw, wide, pred.base[p]) + swing
                    } else {
                        ln_gap_scaled(nw, ow)
                    };
                    if let Some(d) = self.due.as_mut() {
                        let (w, ex) = (&self.w, &self.ex);
                        d.changed(&nbs, |q| Self::exponent(w, ex, q), gap);
                    }
                }
                if ow == 0.0 || nw == 0.0 {
                    self.hold_scaled(p, nw, wide, &mut pred);
                    change = change.max(if ow == nw { 0.0 } else { 1.0 });
                    continue;
                }
                // The change against the value the neuron held, prediction included: at the
                // end of a sweep in which no neuron moved by more than `tol` each one is
                // within `tol` of its steady value given its neighbours' (the later ones
                // were held at their predicted values, which their updates then confirmed).
                // A bound without division first: most neurons set no new maximum.
                let ne = match wide {
                    Some(v) => v.1,
                    None => self.ex[p] + expo(nw),
                };
                let scale_ln = ln_scale(ne);
                if nw.is_nan() || (nw - ow).abs() > change * scale_ln * nw.min(ow) {
                    let (om, oe) = extended(ow, self.ex[p]);
                    let (nm, _) = wide.unwrap_or_else(|| extended(nw, self.ex[p]));
                    let (hm, he) = split(nm / om);
                    change = change.max(sweep_change(hm, he + ne - oe, ne));
                }
                if mask == 0 {
                    self.hold_scaled(p, nw, wide, &mut pred);
                    continue;
                }
                // the later neighbours are predicted to change as this one did since the
                // last sweep: new value / value at the start of the sweep
                let bw = if stamped { pred.base[p] } else { (ow, 0) };
                if let Some(d) = self.due.as_ref().filter(|_| SPARSE) {
                    // a sparse solve predicts only what moved: a prediction makes the
                    // neighbours due
                    if self.gap_to(p, nw, wide, bw) <= d.half_tol * scale_ln {
                        self.hold_scaled(p, nw, wide, &mut pred);
                        continue;
                    }
                }
                let g = self.factor(p, nw, wide, bw);
                // p's new value as its later neighbours' cap: scaled, or where that is
                // out of plain range, in extended range
                let cap_ext = if nw.is_nan() { wide } else { None };
                if !nw.is_nan() {
                    self.w[p] = nw;
                }
                let cap = self.w[p];
                for (i, &q) in nbs.iter().enumerate() {
                    let q = q as usize;
                    if mask & (1 << i) != 0 {
                        let bq = if pred.stamp[q] == sweep {
                            pred.base[q]
                        } else {
                            (self.w[q], 0)
                        };
                        pred.base[q] = bq;
                        pred.factor[q] = g;
                        pred.stamp[q] = sweep;
                        if g.0.is_nan() || bq.0 <= 0.0 {
                            // no prediction: the neighbour keeps its value
                            if let Some(d) = self.due.as_mut().filter(|_| SPARSE) {
                                d.predicted(q, 0.0);
                            }
                            continue;
                        }
                        self.predict::<SPARSE>(p, q, bq, g, cap, cap_ext, &mut pred);
                    }
                }
                self.hold_scaled(p, nw, wide, &mut pred);
            }
            report.sweeps += 1;
            report.max_change = change;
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

    /// The steady value of position `p` from its neighbours `nbs`, scaled to its
    /// reference (its row is within [`SPAN`]).
    #[inline(always)]
    fn value_scaled(&self, p: usize, nbs: &[u32; 8]) -> f64 {
        let (c, w) = (&self.coef[p], &self.w);
        let mut s = c[0] * w[nbs[0] as usize]
            + c[1] * w[nbs[1] as usize]
            + c[2] * w[nbs[2] as usize]
            + c[3] * w[nbs[3] as usize];
        s += c[4] * w[nbs[4] as usize]
            + c[5] * w[nbs[5] as usize]
            + c[6] * w[nbs[6] as usize]
            + c[7] * w[nbs[7] as usize];
        let ep = self.ex[p];
        if self.targets[p] {
            s += self.x.em * pow2(self.x.ee - ep);
        }
        if s > 0.0 {
            // S = s 2^ep; below 2^-1023, A + S is A
            self.x.b * s / (self.x.a + s * pow2(ep))
        } else {
            0.0
        }
    }
}

/// Why [`Positions::sweep`] stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Stop {
    /// Converged, or out of sweeps.
    Done,
    /// The order no longer suits the values.
    Stalled,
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

/// How many times a solve may sort its neurons again by their values.
const MAX_REORDERS: usize = 8;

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
        self.solve_excitation_cut(&mut Cut::none(), tol, max_sweeps)
    }

    /// [`Field::solve_excitation`] over the neurons the first pass sets before `cut`
    /// stops it (`field/partial.rs`): the neurons it leaves are held at rest.
    pub(crate) fn solve_excitation_cut(&mut self, cut: &mut Cut, tol: f64, max_sweeps: usize) -> SteadyReport {
        let x = Excitation::new(self);
        let n = self.z.len();
        // (mantissa, exponent) side by side: a neighbour is one read
        let mut v = vec![(0.0f64, ZERO_E); n];
        let mut done = vec![false; n];
        let targets: Vec<usize> = self.map_indices().filter(|&k| self.input[k] == INPUT_TARGET).collect();
        let order = self.first_pass(&x, &mut v, &mut done, &targets, cut);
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
            self.first_pass(&x, &mut v, &mut done, &edge, &mut Cut::none());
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
        v: Vec<(f64, i32)>,
        due: Option<DueByNeuron>,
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
        let mut at = Positions::new(self, x, &order, &v, due.as_ref());
        // the positions hold the values now
        drop((due, v));
        at.sweep_in_order(tol, max_sweeps, &mut reorders, &mut report, |perm| {
            order = perm.iter().map(|&p| order[p as usize]).collect();
        });
        // back to the field's representation; obstacles take their value from the final
        // neighbours
        for (p, &k) in order.iter().enumerate() {
            let (mk, ek) = at.value(p);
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
        drop(at);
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
    /// order (neurons it does not reach keep no activity and are left out). It stops
    /// where `cut` says (the neurons after it, too, keep no activity).
    fn first_pass(
        &self,
        x: &Excitation,
        v: &mut [(f64, i32)],
        done: &mut [bool],
        start: &[usize],
        cut: &mut Cut,
    ) -> Vec<usize> {
        let n = self.z.len();
        let mut heap = RaisingHeap::new(n);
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
            heap.raise(k, kt);
        }
        // from rest the pass sets every reached neuron: room for all at once
        let mut order = if done.iter().any(|&d| d) {
            Vec::new()
        } else {
            Vec::with_capacity(self.width * self.height)
        };
        while let Some(k) = heap.pop() {
            let vk = x.value(v, &self.input, k);
            if cut.stops_at(k, vk) {
                break;
            }
            done[k] = true;
            order.push(k);
            v[k] = vk;
            for (nk, _) in self.around(k) {
                if done[nk] || self.input[nk] == INPUT_INHIBIT {
                    continue;
                }
                let (tm, te) = x.value(v, &self.input, nk);
                if tm > 0.0 {
                    heap.raise(nk, order_key(tm, te));
                }
            }
        }
        order
    }
}

/// Where a first pass stops: at the first neuron whose value (from the neurons set
/// before it) is below `stop` in ln, once it has set the neurons of `wanted` (all of
/// them, or with `any` one), after which `stop` is `min(scale l - offset, -offset)`,
/// `l` the ln of that neuron's value.
#[derive(Debug)]
pub(crate) struct Cut {
    pub(crate) stop: f64,
    /// Padded indices, sorted.
    wanted: Vec<usize>,
    left: usize,
    scale: f64,
    offset: f64,
    /// Whether it stopped the pass before the pass set every neuron it reaches.
    pub(crate) stopped: bool,
}

impl Cut {
    /// A cut that never stops the pass.
    fn none() -> Self {
        Self::new(f64::NEG_INFINITY, Vec::new(), true, (1.0, 0.0))
    }

    pub(crate) fn new(stop: f64, mut wanted: Vec<usize>, any: bool, (scale, offset): (f64, f64)) -> Self {
        wanted.sort_unstable();
        wanted.dedup();
        let left = if any { wanted.len().min(1) } else { wanted.len() };
        Self {
            stop: if left > 0 { f64::NEG_INFINITY } else { stop },
            wanted,
            left,
            scale,
            offset,
            stopped: false,
        }
    }

    #[inline(always)]
    fn stops_at(&mut self, k: usize, v: (f64, i32)) -> bool {
        if self.stop == f64::NEG_INFINITY && self.left == 0 {
            return false;
        }
        let l = if v.0 > 0.0 { to_ln(v) } else { f64::NEG_INFINITY };
        if l < self.stop {
            self.stopped = true;
            return true;
        }
        if self.left > 0 && self.wanted.binary_search(&k).is_ok() {
            self.left -= 1;
            if self.left == 0 {
                self.stop = (self.scale * l - self.offset).min(-self.offset);
            }
        }
        false
    }
}

/// The first pass's queue: each neuron at most once, highest key first (ties: the
/// lowest index, the order a heap of (key, neuron) pairs pushed anew on every rise
/// pops them in, without its stale entries), in a 4-ary heap that knows where each
/// neuron sits.
struct RaisingHeap {
    heap: Vec<(f64, u32)>,
    /// Per neuron, its place in the heap (`u32::MAX`: not in it).
    at: Vec<u32>,
}

impl RaisingHeap {
    fn new(n: usize) -> Self {
        Self {
            heap: Vec::new(),
            at: vec![u32::MAX; n],
        }
    }

    /// Whether `a` comes out before `b`.
    #[inline(always)]
    fn before(a: (f64, u32), b: (f64, u32)) -> bool {
        match a.0.total_cmp(&b.0) {
            std::cmp::Ordering::Greater => true,
            std::cmp::Ordering::Less => false,
            std::cmp::Ordering::Equal => a.1 < b.1,
        }
    }

    /// Neuron `k` in the queue with key `key`, or its key raised to it (a lower key
    /// changes nothing). A neuron popped is not pushed again: the caller skips those.
    fn raise(&mut self, k: usize, key: f64) {
        let mut i = self.at[k] as usize;
        if i == u32::MAX as usize {
            i = self.heap.len();
            self.heap.push((key, k as u32));
        } else if key > self.heap[i].0 {
            self.heap[i].0 = key;
        } else {
            return;
        }
        let item = self.heap[i];
        while i > 0 {
            let up = (i - 1) / 4;
            let parent = self.heap[up];
            if !Self::before(item, parent) {
                break;
            }
            self.heap[i] = parent;
            self.at[parent.1 as usize] = i as u32;
            i = up;
        }
        self.heap[i] = item;
        self.at[k] = i as u32;
    }

    /// The first neuron out, and out of the queue.
    fn pop(&mut self) -> Option<usize> {
        let top = *self.heap.first()?;
        let last = self.heap.pop().expect("not empty");
        self.at[top.1 as usize] = u32::MAX;
        let len = self.heap.len();
        if len > 0 {
            let mut i = 0;
            loop {
                let first = 4 * i + 1;
                if first >= len {
                    break;
                }
                let mut best = first;
                for c in first + 1..(first + 4).min(len) {
                    if Self::before(self.heap[c], self.heap[best]) {
                        best = c;
                    }
                }
                if !Self::before(self.heap[best], last) {
                    break;
                }
                self.heap[i] = self.heap[best];
                self.at[self.heap[i].1 as usize] = i as u32;
                i = best;
            }
            self.heap[i] = last;
            self.at[last.1 as usize] = i as u32;
        }
        Some(top.1 as usize)
    }
}

#[cfg(test)]
mod tests {
    use crate::{Field, FieldParams, Grid};

    /// A warm start far off everywhere: each neuron's prior ln activity moved by up to
    /// ±400 (±577 powers of two, past [`super::SPAN`]), so that the sweeps must rescale
    /// values beyond their references and update neurons whose neighbours' references
    /// lie far apart in extended range. The result is the solve from rest.
    #[test]
    fn a_prior_far_off_is_rescaled_to_the_steady_state() {
        // a serpentine of 2-cell corridors: activity falls to about e^-1800 at its end
        let n = 48;
        let mut g = Grid::new(n, n, 1.0, (0.0, 0.0)).unwrap();
        for (k, j) in (2..n).step_by(3).enumerate() {
            for i in 0..n {
                let gap = if k % 2 == 0 { n - 1 } else { 0 };
                g.set_blocked((i, j), i != gap);
            }
        }
        let p = FieldParams {
            a: 10.0,
            seal_corners: true,
            ..FieldParams::default()
        };
        let mut cold = Field::new(&g, p).unwrap();
        cold.set_targets(&[(0, 0)]).unwrap();
        assert!(cold.solve_steady(1e-12, 100_000).unwrap().converged);
        let truth: Vec<f64> = (0..cold.z.len())
            .map(|k| super::kernel::ln_pos(&cold.z, &cold.lz, k))
            .collect();
        let cells: Vec<(usize, usize)> = (0..n)
            .flat_map(|j| (0..n).map(move |i| (i, j)))
            .filter(|&c| !g.is_blocked(c))
            .collect();
        let far = cells.iter().map(|&c| cold.ln_positive(c)).fold(0.0, f64::min);
        assert!(far < -1000.0, "the far end is at ln {far}");
        let mut warm = Field::new(&g, p).unwrap();
        warm.set_targets(&[(0, 0)]).unwrap();
        let off = |k: usize| ((k as u64).wrapping_mul(2_654_435_761) % 801) as f64 - 400.0;
        let free = |k: usize| warm.input[k] != super::INPUT_INHIBIT && truth[k].is_finite();
        let prior: Vec<Option<f64>> = (0..truth.len()).map(|k| free(k).then(|| truth[k] + off(k))).collect();
        let r = warm.solve_excitation_from(|k| prior[k], None, 1e-12, 100_000);
        assert!(r.converged, "{r:?}");
        for &c in &cells {
            let (a, b) = (warm.ln_positive(c), cold.ln_positive(c));
            assert!(
                (a - b).abs() <= 1e-9 * b.abs().max(1.0),
                "{c:?}: ln {a} against {b} from rest"
            );
        }
    }
}
