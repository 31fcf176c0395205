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
//! over the box round the neurons it set, with a bit a cell for what it knows.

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
}

impl Known {
    /// What the set neurons of `s` (all inside `within`, inclusive corners) let a field
    /// know, `d` above its ring's highest activity; `None` where the solve set none.
    pub(super) fn of(s: &impl SetNeurons, p: &FieldParams, d: f64, within: (Cell, Cell)) -> Option<Self> {
        let (w, h) = s.size();
        let set = |c: Cell| !s.blocked(c) && s.set_ln(c) > f64::NEG_INFINITY;
        // the kernel's slots: four orthogonal neighbours, then four diagonal ones
        let (wo, wd) = (p.mu.ln(), (p.mu * std::f64::consts::FRAC_1_SQRT_2).ln());
        let ln_w = |slot: usize| if slot < 4 { wo } else { wd };
        let weight = |slot: usize| ln_w(slot).exp();
        // the ring (free neurons left at rest beside set ones, so at most a cell beyond
        // the set ones) and the box of the set neurons, for the changes that can move
        // what it knows
        let ((ax, ay), (bx, by)) = within;
        let (lo, hi) = (
            (ax.saturating_sub(1), ay.saturating_sub(1)),
            ((bx + 1).min(w - 1), (by + 1).min(h - 1)),
        );
        let mut top = f64::NEG_INFINITY;
        let (mut sx0, mut sy0, mut sx1, mut sy1) = (usize::MAX, usize::MAX, 0, 0);
        for j in lo.1..=hi.1 {
            for i in lo.0..=hi.0 {
                let c = (i, j);
                if set(c) {
                    (sx0, sy0, sx1, sy1) = (sx0.min(i), sy0.min(j), sx1.max(i), sy1.max(j));
                    continue;
                }
                if !s.free(c) {
                    continue;
                }
                let (mut ln_s, mut sum) = (f64::NEG_INFINITY, 0.0);
                for (slot, n) in s.kernel(c).into_iter().enumerate() {
                    let Some(n) = n else { continue };
                    if set(n) {
                        ln_s = ln_add(ln_s, ln_w(slot) + s.set_ln(n));
                    } else if s.free(n) {
                        sum += weight(slot);
                    }
                }
                if ln_s > f64::NEG_INFINITY {
                    let m = (p.b / p.a).ln() + ln_s - (1.0 - p.b * sum / p.a).ln();
                    top = top.max(m);
                }
            }
        }
        if sx0 == usize::MAX {
            return None;
        }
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
        Some(Self {
            floor: top + d,
            set: ((sx0, sy0), (sx1, sy1)),
            moved,
        })
    }

    /// Which cells it knows: the free neurons and target at or above the floor, and
    /// inside their box the obstacles (which take their values from their neighbours)
    /// whose neighbours on the map are all obstacles or known.
    pub(super) fn knows<'s>(&self, s: &'s impl SetNeurons) -> impl Fn(Cell) -> bool + 's {
        let floor = self.floor;
        let above = move |c: Cell| !s.blocked(c) && s.set_ln(c) >= floor;
        let ((x0, y0), (x1, y1)) = self.set;
        let (mut kx0, mut ky0, mut kx1, mut ky1) = (usize::MAX, usize::MAX, 0, 0);
        for j in y0..=y1 {
            for i in x0..=x1 {
                if above((i, j)) {
                    (kx0, ky0, kx1, ky1) = (kx0.min(i), ky0.min(j), kx1.max(i), ky1.max(j));
                }
            }
        }
        let (w, h) = s.size();
        move |c: Cell| {
            if !s.blocked(c) {
                return above(c);
            }
            let inside = (kx0..=kx1).contains(&c.0) && (ky0..=ky1).contains(&c.1);
            inside
                && NEIGHBORS8.iter().all(|&(dx, dy)| {
                    let (x, y) = (c.0 as i64 + dx, c.1 as i64 + dy);
                    if x < 0 || y < 0 || x >= w as i64 || y >= h as i64 {
                        return true;
                    }
                    let n = (x as usize, y as usize);
                    s.blocked(n) || above(n)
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
        let mut f = SteadyField::partial(
            s.size(),
            (x0, y0, x1 - x0 + 1, y1 - y0 + 1),
            solved,
            self.floor,
            stop,
            self.moved,
        );
        f.set_known(self.knows(s));
        f
    }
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
