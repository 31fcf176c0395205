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

use super::excite::{Cut, Excitation};
use super::kernel::{self, INPUT_FREE, INPUT_INHIBIT, INPUT_TARGET};
use super::stored::SteadyField;
use super::{Field, FieldParams, SteadyReport};
use crate::error::Result;
use crate::grid::{Cell, Grid};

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

impl Field {
    /// The order of its activities after a solve whose first pass stopped at `stop`,
    /// where it knows them: `d` above its ring's highest activity (module notes).
    fn known_where_read(&self, d: f64, stop: f64) -> SteadyField {
        let (pw, p) = (self.pw, self.params);
        let seal = p.seal_corners;
        let set = |k: usize| matches!(self.input[k], INPUT_FREE | INPUT_TARGET) && self.ln_at(k) > f64::NEG_INFINITY;
        // the kernel's slots: four orthogonal neighbours, then four diagonal ones
        let (wo, wd) = (p.mu.ln(), (p.mu * std::f64::consts::FRAC_1_SQRT_2).ln());
        let ln_w = |slot: usize| if slot < 4 { wo } else { wd };
        let weight = |slot: usize| ln_w(slot).exp();
        // the ring: free neurons left at rest beside set ones
        let mut top = f64::NEG_INFINITY;
        for k in self.map_indices() {
            if self.input[k] != INPUT_FREE || set(k) {
                continue;
            }
            let nb = kernel::kernel_neighbours(seal, &self.input, k, pw);
            let (mut ln_s, mut s) = (f64::NEG_INFINITY, 0.0);
            for (slot, &j) in nb.iter().enumerate() {
                if set(j) {
                    ln_s = ln_add(ln_s, ln_w(slot) + self.ln_at(j));
                } else if self.input[j] == INPUT_FREE && self.in_map(j) {
                    s += weight(slot);
                }
            }
            if ln_s > f64::NEG_INFINITY {
                let m = (p.b / p.a).ln() + ln_s - (1.0 - p.b * s / p.a).ln();
                top = top.max(m);
            }
        }
        let floor = top + d;
        // the free neurons it knows (padded indices; each ln taken once), and their box;
        // the box of the set neurons, for the changes that can move what it knows
        let mut knows = vec![false; self.z.len()];
        let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0, 0);
        let (mut sx0, mut sy0, mut sx1, mut sy1) = (usize::MAX, usize::MAX, 0, 0);
        for k in self.map_indices() {
            if matches!(self.input[k], INPUT_FREE | INPUT_TARGET) {
                let l = self.ln_at(k);
                if l > f64::NEG_INFINITY {
                    let (i, j) = (k % pw - 1, k / pw - 1);
                    (sx0, sy0, sx1, sy1) = (sx0.min(i), sy0.min(j), sx1.max(i), sy1.max(j));
                    if l >= floor {
                        knows[k] = true;
                        (x0, y0, x1, y1) = (x0.min(i), y0.min(j), x1.max(i), y1.max(j));
                    }
                }
            }
        }
        // What it knows follows from the set neurons, their inputs and connections
        // (which the cells beside them decide, corners sealed or not) and the ring's
        // bound, which reads the ring's neighbours: two cells beyond the set neurons.
        // Every other neuron is below the ring's highest whatever the world there (no
        // maximum but the target), so a change elsewhere moves what it knows by no more
        // than holding those neurons at rest did. (The target is set: never empty.)
        let moved = (
            (sx0.saturating_sub(2), sy0.saturating_sub(2)),
            ((sx1 + 2).min(self.width - 1), (sy1 + 2).min(self.height - 1)),
        );
        if x0 == usize::MAX {
            return SteadyField::partial((self.width, self.height), (0, 0, 0, 0), |_| None, floor, stop, moved);
        }
        // an obstacle takes its value from its neighbours: known where they all are
        let key = |c: Cell| {
            let k = self.pidx(c);
            let known = if self.input[k] == INPUT_INHIBIT {
                self.around(k).all(|(j, _)| self.input[j] == INPUT_INHIBIT || knows[j])
            } else {
                knows[k]
            };
            known.then(|| self.key(c))
        };
        SteadyField::partial(
            (self.width, self.height),
            (x0, y0, x1 - x0 + 1, y1 - y0 + 1),
            key,
            floor,
            stop,
            moved,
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
