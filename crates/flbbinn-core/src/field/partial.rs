//! A target's steady field solved only where it is read (our addition, the switch
//! `where_read` of the steady compute model; the paper's fields cover the map).
//!
//! What robots read of a target's field is the order of activities near the robots
//! that climb it and, for the assignment (9)-(11), which robot's cell is highest. Both
//! lie in a super-level set round the target: a robot climbs upward, and the robot
//! with the highest activity is above every other. So the first pass (highest
//! activity first) stops below the level the reads need and the sweeps run over the
//! neurons it set, the others held at rest; a read further down solves again, further.
//!
//! Which neurons it knows. Where free space decays (`A > 6.83 mu B`) no neuron but a
//! target is a maximum of its neighbours (at one, `S <= 6.83 mu x`, so
//! `x = B S / (A + S) < 6.83 mu B x / A < x`), so every neuron the pass left has a way
//! up to one of the ring just outside the set neurons, and none is above the highest
//! of the ring. Each ring neuron's steady value is at most `(B / A) (S + s M)`, `S` from the
//! set neurons beside it, `s` the weight of its other neighbours, `M` the ring's
//! highest; so `M <= max (B / A) S / (1 - B s / A)`. The field knows the neurons at
//! least [`margin`] above that in ln: there the rest held at rest moves a value by
//! about `(M / value)^2` (a perturbation travels down to the ring and back), under the
//! tolerance. The bound uses the solved values of the set neurons, lower bounds of
//! their steady values, so it is an estimate; the property test compares what it
//! knows with the whole solve.
//!
//! Changing worlds. The same bound holds whatever the world outside the set neurons,
//! their ring and the ring's neighbours, so a cell blocked or freed beyond that box
//! ([`SteadyField::moved_by`]) moves what the field knows by no more than holding
//! those neurons at rest did: the simulator keeps such a field through that change.
//! A change inside the box is settled in place (`field/local.rs`) over the neurons the
//! solve set, the others still held at rest: the bound holds for any set of neurons
//! held so, with the values they settle to, so what the field knows is worked out
//! again from its ring. For that a field solved where read keeps what its solve left
//! over the box round the neurons it set, with a bit a cell for what it knows, and
//! of the bound ([`Bound`]) its highest ring neuron and the boxes of the neurons it
//! set and of those above its floor: a ring neuron's bound reads only its eight
//! neighbours, so after a settle the bound is worked out again round the cells the
//! settle changed, unless the highest ring neuron is among them or a box may shrink
//! ([`Known::again`]). Neurons a change cuts off from the target through the neurons
//! it set (their other ways through held ones) fall to rest, as held ones are.

use super::excite::{Cut, Excitation};
use super::kernel::{self, INPUT_FREE, INPUT_INHIBIT, INPUT_TARGET};
use super::stored::SteadyField;
use super::ActivityKey;
use super::{Field, FieldParams, SteadyReport};
use crate::error::Result;
use crate::grid::{Cell, Grid, NEIGHBORS8};

/// How far (in ln of activity) above the ring's highest activity a field solved where
/// read knows the order, for a solve to tolerance `tol` with parameters `p`: the
/// ring's pull on a neuron `d` above it is about `e^(-2 d)`, so half of `ln(1 / tol)`,
/// and room for the bound's estimate; more where free space decays slowly (A near its
/// lateral gain `6.83 mu B`, where the solved values near the ring are furthest below
/// their steady ones), by a quarter more on what the property test needed (margins
/// found too small there, at 1e-6: 13 at A = 10, 20 at A = 7.5).
pub fn margin(tol: f64, p: &FieldParams) -> f64 {
    let slow = 1.0 + p.mu * p.b / (p.a - p.lateral_gain() * p.b);
    1.25 * slow * (0.5 * (1.0 / tol).ln() + 6.0)
}

/// What a solve where read must know.
#[derive(Debug, Clone, Copy)]
pub enum Reach<'a> {
    /// At least one of these cells (the assignment: the highest of the robots).
    Any(&'a [Cell]),
    /// All of these cells.
    All(&'a [Cell]),
}

impl Reach<'_> {
    /// Whether `s` knows what this asks (any of no cells: yes).
    pub fn met_by(&self, s: &SteadyField) -> bool {
        let knows = |c: &Cell| s.known(*c).is_some();
        match self {
            Reach::Any(cells) => cells.is_empty() || cells.iter().any(knows),
            Reach::All(cells) => cells.iter().all(knows),
        }
    }
}

/// Whether a field of these parameters can be solved where read: no lateral
/// inhibition, obstacles that cannot turn positive, and free space that decays.
pub fn applies(p: &FieldParams) -> bool {
    Excitation::applies_to(p) && p.a > p.lateral_gain() * p.b
}

impl SteadyField {
    /// The steady field of `target` in `plan`, solved where `reach` needs it (over the
    /// whole map where [`applies`] does not hold or the first pass sets every neuron
    /// before it would stop): its first pass stops at `stop` (ln of activity) where
    /// given, otherwise below the cells of `reach` by its own values. Where that does
    /// not reach them it solves again, further down. Returns the report of its last
    /// solve (with the updates of all) and the solves it took.
    pub fn solve_where_read(
        plan: &Grid,
        params: FieldParams,
        target: Cell,
        reach: Reach,
        stop: Option<f64>,
        tol: f64,
        max_sweeps: usize,
    ) -> Result<(SteadyField, SteadyReport, usize)> {
        let mut f = Field::new(plan, params)?;
        f.set_targets(&[target])?;
        if !applies(&params) || plan.is_blocked(target) {
            let r = f.solve_steady(tol, max_sweeps)?;
            return Ok((SteadyField::of(&f), r, 1));
        }
        let d = margin(tol, &params);
        let (cells, any) = match reach {
            Reach::Any(c) => (c, true),
            Reach::All(c) => (c, false),
        };
        for &c in cells {
            plan.check_cell("cell", c.0 as i64, c.1 as i64)?;
        }
        let wanted: Vec<usize> = cells.iter().map(|&c| f.pidx(c)).collect();
        // below the first wanted neuron set (any) or the last: the pass's values are
        // lower bounds, off by up to about a fifth of ln near the stop
        let deeper = (1.25, 2.0 * d);
        let mut cut = match stop {
            Some(s) => Cut::new(s, Vec::new(), any, deeper),
            None => Cut::new(f64::NEG_INFINITY, wanted, any, deeper),
        };
        let (mut solves, mut updates) = (0, 0);
        loop {
            solves += 1;
            let mut r = f.solve_steady_cut(&mut cut, tol, max_sweeps)?;
            // the updates of all its solves
            updates += r.updates;
            r.updates = updates;
            if !cut.stopped {
                return Ok((SteadyField::of(&f), r, solves));
            }
            let s = f.known_where_read(d, cut.stop);
            if reach.met_by(&s) {
                return Ok((s, r, solves));
            }
            let stop = 1.5 * cut.stop - d;
            drop(s);
            f = Field::new(plan, params)?;
            f.set_targets(&[target])?;
            cut = Cut::new(stop, Vec::new(), any, deeper);
        }
    }
}

/// The neurons a solve where read set, as what it knows is worked out from them (the
/// solve's [`Field`], or a [`SteadyField`] solved again in place, `field/local.rs`).
pub(super) trait SetNeurons {
    /// The map's width and height.
    fn size(&self) -> (usize, usize);
    /// Whether `c` is an obstacle.
    fn blocked(&self, c: Cell) -> bool;
    /// Whether `c` is a free neuron (neither an obstacle nor a target).
    fn free(&self, c: Cell) -> bool;
    /// ln of the activity the solve set at free neuron or target `c` (`-inf` or less
    /// where it set none: held at rest).
    fn set_ln(&self, c: Cell) -> f64;
    /// The neighbours of `c` the kernel reads, in the kernel's order (four orthogonal,
    /// then four diagonal): none off the map or across a sealed corner.
    fn kernel(&self, c: Cell) -> [Option<Cell>; 8];
}

/// What a field solved where read knows, worked out from the neurons its solve set
/// (module notes).
pub(super) struct Known {
    /// ln of the activity at and above which it knows the order.
    pub(super) floor: f64,
    /// The box round the set neurons (lower and upper corner, inclusive).
    pub(super) set: (Cell, Cell),
    /// Where a change of the world can move what it knows: the set neurons' box and
    /// two cells beyond.
    pub(super) moved: (Cell, Cell),
    /// ln of the ring's highest bound (the floor less the margin), and the ring neuron
    /// it came from (the first in the map's row order among equal ones).
    top: (f64, Cell),
}

/// What a field solved where read keeps of how it worked out what it knows, so that a
/// settle in place works it out again round the cells it changed ([`Known::again`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Bound {
    /// ln of the ring's highest bound and its ring neuron ([`Known`]).
    top: (f64, Cell),
    /// The set neurons' box.
    set: (Cell, Cell),
    /// The box of the neurons at or above the floor that are not obstacles (`None`:
    /// none).
    above: Option<(Cell, Cell)>,
}

/// The ring's bound at one neuron: the logarithms of the kernel's two weights (four
/// orthogonal neighbours, then four diagonal ones) and the weights.
struct Ring {
    ln_w: [f64; 2],
    w: [f64; 2],
    a: f64,
    b: f64,
}

impl Ring {
    fn new(p: &FieldParams) -> Self {
        let ln_w = [p.mu.ln(), (p.mu * std::f64::consts::FRAC_1_SQRT_2).ln()];
        Self {
            ln_w,
            w: ln_w.map(f64::exp),
            a: p.a,
            b: p.b,
        }
    }

    /// ln of the most the steady value of free neuron `c` of `s` can be when it is a
    /// ring neuron (left at rest beside set ones): `(B / A) S / (1 - B s / A)` with `S`
    /// from the set neurons beside it and `s` the weight of its other free neighbours
    /// (module notes); `None` where no set neuron is beside it.
    fn bound(&self, s: &impl SetNeurons, c: Cell) -> Option<f64> {
        let (mut ln_s, mut sum) = (f64::NEG_INFINITY, 0.0);
        for (slot, n) in s.kernel(c).into_iter().enumerate() {
            let Some(n) = n else { continue };
            let k = usize::from(slot >= 4);
            if is_set(s, n) {
                ln_s = ln_add(ln_s, self.ln_w[k] + s.set_ln(n));
            } else if s.free(n) {
                sum += self.w[k];
            }
        }
        (ln_s > f64::NEG_INFINITY).then(|| (self.b / self.a).ln() + ln_s - (1.0 - self.b * sum / self.a).ln())
    }
}

/// Whether the solve set `c` (a free neuron or target with activity).
fn is_set(s: &impl SetNeurons, c: Cell) -> bool {
    !s.blocked(c) && s.set_ln(c) > f64::NEG_INFINITY
}

/// `(lo, hi)` grown to hold `c`.
pub(super) fn hold(b: Option<(Cell, Cell)>, c: Cell) -> (Cell, Cell) {
    match b {
        None => (c, c),
        Some(((x0, y0), (x1, y1))) => ((x0.min(c.0), y0.min(c.1)), (x1.max(c.0), y1.max(c.1))),
    }
}

/// Whether `c` lies on the border of the box `b`.
fn on_border(((x0, y0), (x1, y1)): (Cell, Cell), c: Cell) -> bool {
    (x0..=x1).contains(&c.0) && (y0..=y1).contains(&c.1) && (c.0 == x0 || c.0 == x1 || c.1 == y0 || c.1 == y1)
}

/// `(x, y)` before `(u, v)` in the map's row order.
fn row_before(a: Cell, b: Cell) -> bool {
    (a.1, a.0) < (b.1, b.0)
}

impl Known {
    /// What the set neurons of `s` (all inside `within`, inclusive corners) let a field
    /// know, `d` above its ring's highest activity; `None` where the solve set none.
    pub(super) fn of(s: &impl SetNeurons, p: &FieldParams, d: f64, within: (Cell, Cell)) -> Option<Self> {
        let (lo, hi) = ring_box(s, within);
        let ring = Ring::new(p);
        // the ring (free neurons left at rest beside set ones, so at most a cell beyond
        // the set ones) and the box of the set neurons, for the changes that can move
        // what it knows
        let mut top = (f64::NEG_INFINITY, lo);
        let (mut set, mut lowest) = (None, f64::INFINITY);
        for j in lo.1..=hi.1 {
            for i in lo.0..=hi.0 {
                let c = (i, j);
                if is_set(s, c) {
                    set = Some(hold(set, c));
                    lowest = lowest.min(s.set_ln(c));
                } else if s.free(c) {
                    if let Some(m) = ring.bound(s, c).filter(|&m| m > top.0) {
                        top = (m, c);
                    }
                }
            }
        }
        // no ring (no free neuron beside a set one reads it: a change closed the set
        // neurons' part of the map off from the rest): it knows every set neuron, and
        // every other free one is at rest
        let floor = if top.0 > f64::NEG_INFINITY { top.0 + d } else { lowest };
        Some(Self::with(s, set?, top, floor))
    }

    /// The same after the cells `touched` changed (their activity, or blocked or freed;
    /// every other cell as it was), worked out round them from `old`, what it kept of
    /// the bound before: the ring's bound where the change reaches it (a cell from the
    /// change) and the set neurons' box. `None` where it must be worked out over the
    /// whole box again ([`Known::of`]): where the ring's highest neuron is among those
    /// cells (its bound may have fallen), or a touched cell on the border of the set
    /// neurons' box is no longer set (the box may shrink), or it had no ring.
    pub(super) fn again(
        s: &impl SetNeurons,
        p: &FieldParams,
        d: f64,
        within: (Cell, Cell),
        old: &Bound,
        touched: &[Cell],
    ) -> Option<Self> {
        if old.top.0 == f64::NEG_INFINITY {
            return None;
        }
        let (lo, hi) = ring_box(s, within);
        let ring = Ring::new(p);
        let mut set = Some(old.set);
        for &c in touched {
            if is_set(s, c) {
                set = Some(hold(set, c));
            } else if on_border(old.set, c) {
                return None;
            }
        }
        let mut top = old.top;
        for c in round(touched, (lo, hi)) {
            if c == old.top.1 {
                return None;
            }
            if is_set(s, c) || !s.free(c) {
                continue;
            }
            if let Some(m) = ring
                .bound(s, c)
                .filter(|&m| m > top.0 || m == top.0 && row_before(c, top.1))
            {
                top = (m, c);
            }
        }
        Some(Self::with(s, set?, top, top.0 + d))
    }

    fn with(s: &impl SetNeurons, set: (Cell, Cell), top: (f64, Cell), floor: f64) -> Self {
        let (w, h) = s.size();
        let ((sx0, sy0), (sx1, sy1)) = set;
        // What it knows follows from the set neurons, their inputs and connections
        // (which the cells beside them decide, corners sealed or not) and the ring's
        // bound, which reads the ring's neighbours: two cells beyond the set neurons.
        // Every other neuron is below the ring's highest whatever the world there (no
        // maximum but the target), so a change elsewhere moves what it knows by no more
        // than holding those neurons at rest did.
        let moved = (
            (sx0.saturating_sub(2), sy0.saturating_sub(2)),
            ((sx1 + 2).min(w - 1), (sy1 + 2).min(h - 1)),
        );
        Self { floor, set, moved, top }
    }

    /// The box of the neurons of `s` at or above the floor that are not obstacles
    /// (`None`: none), over the set neurons' box.
    pub(super) fn above(&self, s: &impl SetNeurons) -> Option<(Cell, Cell)> {
        let ((x0, y0), (x1, y1)) = self.set;
        let mut b = None;
        for j in y0..=y1 {
            for i in x0..=x1 {
                if self.is_above(s, (i, j)) {
                    b = Some(hold(b, (i, j)));
                }
            }
        }
        b
    }

    /// The box of [`Known::above`] after the cells `touched` changed, where neither
    /// the floor nor that box moved from what `old` kept: what it knows then changed
    /// round those cells only. `None` otherwise (a touched cell above the floor outside
    /// the box, or one on its border no longer above it).
    pub(super) fn above_kept(&self, s: &impl SetNeurons, old: &Bound, touched: &[Cell]) -> Option<(Cell, Cell)> {
        let b = old.above.filter(|_| self.top.0 == old.top.0)?;
        let ((x0, y0), (x1, y1)) = b;
        for &c in touched {
            let inside = (x0..=x1).contains(&c.0) && (y0..=y1).contains(&c.1);
            if if self.is_above(s, c) { !inside } else { on_border(b, c) } {
                return None;
            }
        }
        Some(b)
    }

    fn is_above(&self, s: &impl SetNeurons, c: Cell) -> bool {
        !s.blocked(c) && s.set_ln(c) >= self.floor
    }

    /// What it keeps of the bound, with `above` the box of [`Known::above`].
    pub(super) fn bound(&self, above: Option<(Cell, Cell)>) -> Bound {
        Bound {
            top: self.top,
            set: self.set,
            above,
        }
    }

    /// Which cells it knows, with `above` the box of [`Known::above`]: the free
    /// neurons and target at or above the floor, and inside that box the obstacles
    /// (which take their values from their neighbours) whose neighbours on the map are
    /// all obstacles or known.
    pub(super) fn knows<'s>(
        &'s self,
        s: &'s impl SetNeurons,
        above: Option<(Cell, Cell)>,
    ) -> impl Fn(Cell) -> bool + 's {
        let (w, h) = s.size();
        move |c: Cell| {
            if !s.blocked(c) {
                return self.is_above(s, c);
            }
            let Some(((kx0, ky0), (kx1, ky1))) = above else {
                return false;
            };
            let inside = (kx0..=kx1).contains(&c.0) && (ky0..=ky1).contains(&c.1);
            inside
                && NEIGHBORS8.iter().all(|&(dx, dy)| {
                    let (x, y) = (c.0 as i64 + dx, c.1 as i64 + dy);
                    if x < 0 || y < 0 || x >= w as i64 || y >= h as i64 {
                        return true;
                    }
                    let n = (x as usize, y as usize);
                    s.blocked(n) || self.is_above(s, n)
                })
        }
    }

    /// The field that knows this of `s`, what its solve left (`solved`: `None` where it
    /// held a neuron at rest) kept over the set neurons' box; its first pass stopped at
    /// `stop`.
    pub(super) fn field(
        &self,
        s: &impl SetNeurons,
        solved: impl Fn(Cell) -> Option<ActivityKey>,
        stop: f64,
    ) -> SteadyField {
        let ((x0, y0), (x1, y1)) = self.set;
        let above = self.above(s);
        let mut f = SteadyField::partial(
            s.size(),
            (x0, y0, x1 - x0 + 1, y1 - y0 + 1),
            solved,
            self.floor,
            stop,
            self.moved,
            self.bound(above),
        );
        f.set_known(self.knows(s, above));
        f
    }
}

/// The cells the ring's bound reads for the set neurons inside `within`: that box and
/// a cell beyond, on the map.
fn ring_box(s: &impl SetNeurons, ((ax, ay), (bx, by)): (Cell, Cell)) -> (Cell, Cell) {
    let (w, h) = s.size();
    (
        (ax.saturating_sub(1), ay.saturating_sub(1)),
        ((bx + 1).min(w - 1), (by + 1).min(h - 1)),
    )
}

/// The cells `touched` and their eight neighbours inside the box `(lo, hi)`, each once.
pub(super) fn round(touched: &[Cell], (lo, hi): (Cell, Cell)) -> Vec<Cell> {
    let Some(((x0, y0), (x1, y1))) = touched.iter().fold(None, |b, &c| Some(hold(b, c))) else {
        return Vec::new();
    };
    let (bx0, by0) = (x0.saturating_sub(1).max(lo.0), y0.saturating_sub(1).max(lo.1));
    let (bx1, by1) = ((x1 + 1).min(hi.0), (y1 + 1).min(hi.1));
    if bx0 > bx1 || by0 > by1 {
        return Vec::new();
    }
    let bw = bx1 + 1 - bx0;
    let mut seen = vec![false; bw * (by1 + 1 - by0)];
    let mut out = Vec::new();
    for &(x, y) in touched {
        for j in y.saturating_sub(1).max(by0)..=(y + 1).min(by1) {
            for i in x.saturating_sub(1).max(bx0)..=(x + 1).min(bx1) {
                let k = (j - by0) * bw + i - bx0;
                if !seen[k] {
                    seen[k] = true;
                    out.push((i, j));
                }
            }
        }
    }
    out
}

impl SetNeurons for Field {
    fn size(&self) -> (usize, usize) {
        (self.width, self.height)
    }
    fn blocked(&self, c: Cell) -> bool {
        self.input[self.pidx(c)] == INPUT_INHIBIT
    }
    fn free(&self, c: Cell) -> bool {
        self.input[self.pidx(c)] == INPUT_FREE
    }
    fn set_ln(&self, c: Cell) -> f64 {
        let k = self.pidx(c);
        if matches!(self.input[k], INPUT_FREE | INPUT_TARGET) {
            self.ln_at(k)
        } else {
            f64::NEG_INFINITY
        }
    }
    fn kernel(&self, c: Cell) -> [Option<Cell>; 8] {
        let pw = self.pw;
        kernel::kernel_neighbours(self.params.seal_corners, &self.input, self.pidx(c), pw)
            .map(|j| self.in_map(j).then(|| (j % pw - 1, j / pw - 1)))
    }
}

impl Field {
    /// The order of its activities after a solve whose first pass stopped at `stop`,
    /// where it knows them: `d` above its ring's highest activity (module notes).
    fn known_where_read(&self, d: f64, stop: f64) -> SteadyField {
        let map = ((0, 0), (self.width - 1, self.height - 1));
        // (the target is set: never none)
        let known = Known::of(self, &self.params, d, map).expect("a solve where read sets its target");
        known.field(
            self,
            |c| {
                let k = self.pidx(c);
                let held = self.input[k] != INPUT_INHIBIT && self.ln_at(k) == f64::NEG_INFINITY;
                (!held).then(|| self.key(c))
            },
            stop,
        )
    }

    /// ln of the positive activity at padded index `k` (`-inf` for none).
    fn ln_at(&self, k: usize) -> f64 {
        if self.z[k] > 0.0 || self.lz[k] > f64::NEG_INFINITY {
            kernel::ln_pos(&self.z, &self.lz, k)
        } else {
            f64::NEG_INFINITY
        }
    }
}

/// ln(e^a + e^b).
fn ln_add(a: f64, b: f64) -> f64 {
    let (hi, lo) = if a > b { (a, b) } else { (b, a) };
    if lo == f64::NEG_INFINITY {
        hi
    } else {
        hi + (lo - hi).exp().ln_1p()
    }
}
