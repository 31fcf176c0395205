//! The bio-inspired neural field: one shunting neuron per grid cell, equation (7).
//!
//! * Exact exponential step: inputs are frozen over a step, so each neuron relaxes
//!   toward its equilibrium `zeta*` as `zeta* + (zeta - zeta*) exp(-(A+Se+Si) dt)`,
//!   stable for every `dt` (explicit Euler diverges above about 0.024 s).
//! * Synchronous (Jacobi) updates, parallel over rows with rayon: every neuron reads
//!   the previous state, so results never depend on cell order or thread count.
//! * Mixed linear/log arithmetic (see [`kernel`]) keeps the order of activity exact
//!   where plain f64 would flush it to zero (A = 10 falls by 1e-65 across 70 cells).
//! * A separate steady-state solve from a cold (zero) start: Gauss-Seidel sweeps of
//!   `zeta <- zeta*`, in activity order and in extended-range floats for beta = 0
//!   (`field/excite.rs`), otherwise in order of path distance from the targets.
//! * After a change of the world, the same sweeps from the steady state before: over
//!   the whole field ([`Field::solve_steady_from`]), only where the change reaches
//!   ([`Field::solve_steady_after`]), or in place on the kept activities by relaxation
//!   over the neurons the change reaches ([`SteadyField::settle`], `field/local.rs`,
//!   `field/relax.rs`).

mod excite;
pub mod kernel;
mod local;
pub mod params;
pub mod partial;
mod passages;
mod relax;
pub mod safety;
pub mod stored;

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::grid::{Cell, Grid, NEIGHBORS8};
use crate::search::MinItem as HeapItem;
use kernel::{Consts, INPUT_FREE, INPUT_INHIBIT, INPUT_TARGET, TINY};
pub use params::FieldParams;
pub use safety::safety_field;
pub use stored::SteadyField;

/// Bytes the field needs per neuron (two state arrays, double-buffered, plus inputs).
pub const BYTES_PER_NEURON: u64 = 8 * 4 + 2 + 1;

/// Bytes a steady solve holds per neuron beside the field's own, at most: the values
/// (16), the first pass's set flags (1) and order (8), the sweeps' positions (their
/// neighbours 32, flags 3, scaled values and references 12, coefficients 64, and the
/// prediction's stamp, base and factor 36), the values back in extended range (16), and
/// for a sparse solve after a change what is due (8 by neuron, 16 by position). The
/// test `a_steady_solve_holds_what_its_estimate_says` counts the allocations.
pub const STEADY_SOLVE_BYTES_PER_NEURON: u64 = 16 + 1 + 8 + 32 + 3 + 12 + 64 + 36 + 16 + 8 + 16;

/// A totally ordered view of one neuron's activity: positive activity compares by its
/// logarithm, so values far below f64's range still order correctly.
#[derive(Debug, Clone, Copy)]
pub struct ActivityKey {
    positive: bool,
    value: f64,
}

impl ActivityKey {
    /// No activity (zero), as an unreached neuron has.
    pub const NONE: ActivityKey = ActivityKey {
        positive: false,
        value: 0.0,
    };

    /// The key of a positive activity of logarithm `ln`.
    pub(crate) fn of_ln(ln: f64) -> Self {
        Self {
            positive: true,
            value: ln,
        }
    }

    /// The key of an activity at or below zero.
    pub(crate) fn of_non_positive(value: f64) -> Self {
        Self { positive: false, value }
    }

    /// zeta for activity at or below zero, `None` otherwise.
    pub fn non_positive(&self) -> Option<f64> {
        (!self.positive).then_some(self.value)
    }

    /// ln(zeta) for positive activity, `None` otherwise.
    pub fn ln_positive(&self) -> Option<f64> {
        self.positive.then_some(self.value)
    }
}

impl Ord for ActivityKey {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.positive
            .cmp(&other.positive)
            .then(self.value.total_cmp(&other.value))
    }
}
impl PartialOrd for ActivityKey {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}
impl PartialEq for ActivityKey {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other).is_eq()
    }
}
impl Eq for ActivityKey {}

/// What a steady-state solve did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SteadyReport {
    pub sweeps: usize,
    /// Largest change in the last sweep (absolute for |zeta| >= 1e-250; below that the
    /// change of ln zeta relative to |ln zeta|).
    pub max_change: f64,
    pub converged: bool,
    /// Neuron updates its sweeps made (a sparse solve skips the neurons a change did
    /// not reach).
    pub updates: u64,
}

/// The neural field over a grid.
#[derive(Debug, Clone)]
pub struct Field {
    width: usize,
    height: usize,
    pw: usize,
    params: FieldParams,
    consts: Consts,
    /// Static input per neuron (obstacle / target / free), padded.
    base: Vec<i8>,
    /// Input in force: `base` overridden by the extra inhibitory cells.
    input: Vec<i8>,
    extra: Vec<usize>,
    /// Padded indices of the targets (a freed obstacle cell that is one is a target again).
    targets: Vec<usize>,
    z: Vec<f64>,
    lz: Vec<f64>,
    z_next: Vec<f64>,
    lz_next: Vec<f64>,
    time_s: f64,
    updates: u64,
    /// Ours, on the safety landscape ([`Field::fit_ring`]): how each cell reads,
    /// row-major ([`passages::AS_STATE`], [`passages::OPEN`] or [`passages::CLOSED`]);
    /// empty: every cell as its state.
    reading: Vec<u8>,
    /// Whether [`Field::fit_ring`] fitted the ring, with its margin or without.
    ring_margin: Option<bool>,
}

fn alloc<T: Clone>(n: usize, v: T, what: &str) -> Result<Vec<T>> {
    let mut out = Vec::new();
    out.try_reserve_exact(n).map_err(|_| Error::OutOfMemory {
        what: what.to_string(),
        bytes: (n * std::mem::size_of::<T>()) as u64,
    })?;
    out.resize(n, v);
    Ok(out)
}

impl Field {
    /// A field at rest (activity 0) whose obstacles are the grid's blocked cells.
    pub fn new(grid: &Grid, params: FieldParams) -> Result<Self> {
        params.validate()?;
        let (w, h) = (grid.width(), grid.height());
        let pw = w + 2;
        let n = pw * (h + 2);
        let what = format!("a {w}x{h} neural field");
        let mut base = alloc(n, INPUT_FREE, &what)?;
        for j in 0..h {
            for i in 0..w {
                if grid.is_blocked((i, j)) {
                    base[(j + 1) * pw + i + 1] = INPUT_INHIBIT;
                }
            }
        }
        Ok(Self {
            width: w,
            height: h,
            pw,
            params,
            consts: Consts::new(&params),
            input: base.clone(),
            base,
            extra: Vec::new(),
            targets: Vec::new(),
            z: alloc(n, 0.0, &what)?,
            lz: alloc(n, f64::NEG_INFINITY, &what)?,
            z_next: alloc(n, 0.0, &what)?,
            lz_next: alloc(n, f64::NEG_INFINITY, &what)?,
            time_s: 0.0,
            updates: 0,
            reading: Vec::new(),
            ring_margin: None,
        })
    }

    /// Memory the field of a `width x height` grid needs, in bytes.
    pub fn memory_estimate(width: usize, height: usize) -> u64 {
        ((width as u64 + 2) * (height as u64 + 2)).saturating_mul(BYTES_PER_NEURON)
    }

    /// Memory a steady solve of a field of a `width x height` grid needs beside the
    /// field itself, in bytes ([`STEADY_SOLVE_BYTES_PER_NEURON`] a neuron).
    pub fn steady_solve_memory_estimate(width: usize, height: usize) -> u64 {
        ((width as u64 + 2) * (height as u64 + 2)).saturating_mul(STEADY_SOLVE_BYTES_PER_NEURON)
    }

    /// Bytes its per-neuron arrays allocate (states, double buffer, inputs).
    pub fn bytes(&self) -> u64 {
        let f = std::mem::size_of::<f64>();
        ((self.z.capacity() + self.lz.capacity() + self.z_next.capacity() + self.lz_next.capacity()) * f
            + self.base.capacity()
            + self.input.capacity()) as u64
    }

    pub fn params(&self) -> &FieldParams {
        &self.params
    }
    pub fn width(&self) -> usize {
        self.width
    }
    pub fn height(&self) -> usize {
        self.height
    }
    pub fn neurons(&self) -> usize {
        self.width * self.height
    }
    /// Neural time simulated so far (s).
    pub fn time_s(&self) -> f64 {
        self.time_s
    }
    /// Number of synchronous updates done so far.
    pub fn updates(&self) -> u64 {
        self.updates
    }

    #[inline]
    fn pidx(&self, c: Cell) -> usize {
        (c.1 + 1) * self.pw + c.0 + 1
    }

    fn check(&self, c: Cell) -> Result<()> {
        if c.0 >= self.width || c.1 >= self.height {
            return Err(Error::OutOfBounds {
                what: "cell".into(),
                x: c.0 as i64,
                y: c.1 as i64,
                width: self.width,
                height: self.height,
            });
        }
        Ok(())
    }

    /// Makes a cell an obstacle (inhibitory input -E) or frees it (a freed target cell is
    /// a target again). The activity carries on from where it was: call
    /// [`Field::settle_window`] or keep stepping.
    pub fn set_obstacle(&mut self, c: Cell, blocked: bool) -> Result<()> {
        self.check(c)?;
        let k = self.pidx(c);
        self.base[k] = if blocked {
            INPUT_INHIBIT
        } else if self.targets.contains(&k) {
            INPUT_TARGET
        } else {
            INPUT_FREE
        };
        if !self.extra.contains(&k) {
            self.input[k] = self.base[k];
        }
        Ok(())
    }

    /// Replaces the targets (excitatory input +E). Target cells that are obstacles win.
    pub fn set_targets(&mut self, targets: &[Cell]) -> Result<()> {
        for &t in targets {
            self.check(t)?;
        }
        for v in self.base.iter_mut() {
            if *v == INPUT_TARGET {
                *v = INPUT_FREE;
            }
        }
        self.targets = targets.iter().map(|&t| self.pidx(t)).collect();
        for &t in targets {
            let k = self.pidx(t);
            if self.base[k] == INPUT_FREE {
                self.base[k] = INPUT_TARGET;
            }
        }
        self.rebuild_input();
        Ok(())
    }

    /// The targets (excitatory input +E where not an obstacle), as set.
    pub fn targets(&self) -> Vec<Cell> {
        self.targets
            .iter()
            .map(|&k| (k % self.pw - 1, k / self.pw - 1))
            .collect()
    }

    /// Replaces the extra inhibitory cells (other robots), on top of the static input.
    pub fn set_inhibitory(&mut self, cells: &[Cell]) -> Result<()> {
        for &c in cells {
            self.check(c)?;
        }
        for &k in &self.extra {
            self.input[k] = self.base[k];
        }
        self.extra = cells.iter().map(|&c| self.pidx(c)).collect();
        for &k in &self.extra {
            self.input[k] = INPUT_INHIBIT;
        }
        Ok(())
    }

    fn rebuild_input(&mut self) {
        self.input.copy_from_slice(&self.base);
        for &k in &self.extra {
            self.input[k] = INPUT_INHIBIT;
        }
    }

    /// Input code in force at a cell: 1 target, -1 inhibitory, 0 none.
    pub fn input(&self, c: Cell) -> i8 {
        self.input[self.pidx(c)]
    }

    /// Sets every neuron back to rest.
    pub fn reset(&mut self) {
        self.z.fill(0.0);
        self.lz.fill(f64::NEG_INFINITY);
        self.time_s = 0.0;
        self.updates = 0;
    }

    /// One synchronous exact step of `dt_s` seconds over the whole field.
    pub fn step(&mut self, dt_s: f64) -> Result<()> {
        crate::error::check_range("dt_s", dt_s, 0.0, 1e9)?;
        self.jacobi(dt_s);
        self.time_s += dt_s;
        self.updates += 1;
        Ok(())
    }

    /// `n` synchronous steps that together advance the field by `duration_s`.
    pub fn advance(&mut self, duration_s: f64, n: usize) -> Result<()> {
        if n == 0 {
            return Ok(());
        }
        let dt = duration_s / n as f64;
        for _ in 0..n {
            self.step(dt)?;
        }
        Ok(())
    }

    fn jacobi(&mut self, dt: f64) {
        let (pw, h) = (self.pw, self.height);
        let c = self.consts;
        let (z, lz, input) = (&self.z, &self.lz, &self.input);
        let rows = &mut self.z_next[pw..(h + 1) * pw];
        let lrows = &mut self.lz_next[pw..(h + 1) * pw];
        rows.par_chunks_mut(pw)
            .zip(lrows.par_chunks_mut(pw))
            .enumerate()
            .for_each(|(r, (zr, lr))| kernel::step_row(&c, z, lz, input, pw, r + 1, zr, lr, dt));
        std::mem::swap(&mut self.z, &mut self.z_next);
        std::mem::swap(&mut self.lz, &mut self.lz_next);
    }

    /// [`Field::solve_steady`] over the neurons its first pass sets before `cut` stops
    /// it, the others held at rest (`field/partial.rs`; where the excitation solver
    /// applies and there are targets).
    fn solve_steady_cut(&mut self, cut: &mut excite::Cut, tol: f64, max_sweeps: usize) -> Result<SteadyReport> {
        self.start_solve(tol)?;
        Ok(self.solve_excitation_cut(cut, tol, max_sweeps))
    }

    /// A cold solve's start: the tolerance checked, the field at rest, and a size the
    /// solvers' u32 ranks and stamps hold (half the memory traffic of the sweeps'
    /// random reads; a field of 2^32 neurons is far beyond what the memory check
    /// admits).
    fn start_solve(&mut self, tol: f64) -> Result<()> {
        crate::error::check_range("tol", tol, 0.0, 1.0)?;
        self.reset();
        if self.z.len() >= u32::MAX as usize {
            return Err(Error::InvalidGrid(format!(
                "{} x {} neurons: too many for the steady solve (at most 2^32)",
                self.width, self.height
            )));
        }
        Ok(())
    }

    /// Whether padded index `k` is a neuron of the map (not of the padding).
    fn in_map(&self, k: usize) -> bool {
        let (i, j) = (k % self.pw, k / self.pw);
        i >= 1 && j >= 1 && i <= self.width && j <= self.height
    }

    /// Solves for the steady state (d zeta / dt = 0) of the current inputs from a cold
    /// start, by Gauss-Seidel sweeps of `zeta <- zeta*`: for beta = 0 with targets, in
    /// the order of a first pass that sets the neurons highest activity first (in
    /// extended-range floats where obstacles cannot turn positive, `field/excite.rs`),
    /// otherwise in order of 8-connected path distance from the targets. Stops when no
    /// neuron changes by more than `tol` (relative where activity is positive, with
    /// the safety term too, except at neurons it inhibits, whose activity is a
    /// difference that cancels near zero: far from a target (7)'s activity is as small
    /// as (2)'s, and an absolute test stopped its solve with false maxima left in it;
    /// absolute where activity is not positive; relative in ln for activity below
    /// 1e-250) or after `max_sweeps`.
    pub fn solve_steady(&mut self, tol: f64, max_sweeps: usize) -> Result<SteadyReport> {
        self.start_solve(tol)?;
        if self.input.contains(&INPUT_TARGET) && excite::Excitation::applies(self) {
            return Ok(self.solve_excitation(tol, max_sweeps));
        }
        let order = if self.params.beta == 0.0 && self.input.contains(&INPUT_TARGET) {
            self.activity_order()
        } else {
            self.sweep_order()
        };
        let mut rank = vec![u32::MAX; self.z.len()];
        for (p, &k) in order.iter().enumerate() {
            rank[k] = p as u32;
        }
        // padding cells keep rank MAX and are never scaled
        let mut stamp = vec![u32::MAX; self.z.len()];
        let mut pre: Vec<f64> = vec![0.0; self.z.len()];
        // exp(pre), so that scaling a neuron in plain f64 needs no exp
        let mut pre_f = vec![1.0; self.z.len()];
        let mut predict = true;
        let (pw, c) = (self.pw, self.consts);
        let decays = self.params.a > self.params.lateral_gain() * self.params.b;
        let mut report = SteadyReport {
            sweeps: 0,
            max_change: f64::INFINITY,
            converged: false,
            updates: 0,
        };
        while report.sweeps < max_sweeps {
            let mut change: f64 = 0.0;
            // Activity far from a target is a product of ratios along the path to it,
            // and each ratio depends on the neurons beyond it. Plain forward sweeps read
            // those from the previous sweep, scaled to an upstream that has since
            // changed, and need about as many sweeps as the longest path has cells. So
            // each neuron's later neighbours are first scaled by the change its own
            // upstream went through (a prediction the sweep then corrects).
            // The prediction is not guaranteed to help (strong inhibition near
            // obstacles can make it overshoot); once a sweep fails to shrink the change,
            // plain Gauss-Seidel, which converges monotonically, takes over.
            let sweep = if predict {
                (report.sweeps % (u32::MAX as usize - 2)) as u32
            } else {
                u32::MAX - 1
            };
            for (p, &k) in order.iter().enumerate() {
                let p = p as u32;
                let pre_k = if predict && stamp[k] == sweep { pre[k] } else { 0.0 };
                let nbs = kernel::kernel_neighbours(c.seal, &self.input, k, pw);
                let input = &self.input;
                let later: [bool; 8] = nbs.map(|nb| rank[nb] > p && rank[nb] != u32::MAX && input[nb] == INPUT_FREE);
                if pre_k != 0.0 {
                    let f = pre_k.exp();
                    for (nb, later) in nbs.into_iter().zip(later) {
                        if later && stamp[nb] != sweep {
                            self.scale_positive(nb, pre_k, f);
                            pre[nb] = pre_k;
                            pre_f[nb] = f;
                            stamp[nb] = sweep;
                        }
                    }
                }
                // Logarithms only where the values need them: a neuron in plain f64 on
                // both sides of its update changes by the plain ratio.
                let z_old = self.z[k];
                let ln_old = |z: &[f64], lz: &[f64]| kernel::ln_pos(z, lz, k);
                let l_old = if z_old.abs() < kernel::TINY {
                    ln_old(&self.z, &self.lz)
                } else {
                    f64::NAN
                };
                let (zn, l) = kernel::update(&c, &self.z, &self.lz, &self.input, k, pw, f64::INFINITY);
                let d = difference(
                    z_old,
                    l_old - pre_k,
                    zn,
                    l,
                    !kernel::inhibited(&c, &self.z, &self.input, k, pw),
                );
                change = change.max(d);
                if !predict {
                    self.store(k, zn, l);
                    continue;
                }
                let g = if z_old >= kernel::TINY && zn >= kernel::TINY {
                    (zn / z_old).ln() + pre_k
                } else {
                    let l_old = ln_old(&self.z, &self.lz);
                    let l_new = l.unwrap_or_else(|| zn.ln());
                    l_new - (l_old - pre_k)
                };
                self.store(k, zn, l);
                if !g.is_finite() {
                    continue;
                }
                let eg = g.exp();
                for (nb, later) in nbs.into_iter().zip(later) {
                    if later {
                        let (before, fb) = if stamp[nb] == sweep {
                            (pre[nb], pre_f[nb])
                        } else {
                            (0.0, 1.0)
                        };
                        self.scale_positive(nb, g - before, eg / fb);
                        pre[nb] = g;
                        pre_f[nb] = eg;
                        stamp[nb] = sweep;
                    }
                }
            }
            report.sweeps += 1;
            report.updates += order.len() as u64;
            // where free space decays, positive activity that the safety term has cut
            // off from every target decays to rest by a constant ratio a sweep, which a
            // relative test would never call converged: it is set to rest, its steady
            // state (below that decay rate such a region may keep activity of its own)
            let cut = c.safety && decays && !self.targets.is_empty() && self.rest_cut_off();
            if change >= report.max_change {
                predict = false;
            }
            report.max_change = change;
            if change <= tol && !cut {
                report.converged = true;
                break;
            }
        }
        Ok(report)
    }

    /// Sets to rest every positive neuron that no chain of positive neurons (the
    /// kernel's connections) joins to a target; whether there was one. Such a neuron
    /// gets no excitation from outside its chain, so where free space decays rest is
    /// the steady state it falls to.
    fn rest_cut_off(&mut self) -> bool {
        let (pw, seal) = (self.pw, self.consts.seal);
        let positive = |z: &[f64], lz: &[f64], k: usize| z[k] > 0.0 || (z[k] == 0.0 && lz[k] > f64::NEG_INFINITY);
        let mut reached = vec![false; self.z.len()];
        let mut stack: Vec<usize> = self
            .targets
            .iter()
            .copied()
            .filter(|&k| positive(&self.z, &self.lz, k))
            .collect();
        for &k in &stack {
            reached[k] = true;
        }
        while let Some(k) = stack.pop() {
            for nb in kernel::kernel_neighbours(seal, &self.input, k, pw) {
                if !reached[nb] && self.in_map(nb) && positive(&self.z, &self.lz, nb) {
                    reached[nb] = true;
                    stack.push(nb);
                }
            }
        }
        let cut: Vec<usize> = (0..self.z.len())
            .filter(|&k| !reached[k] && self.in_map(k) && positive(&self.z, &self.lz, k))
            .collect();
        for &k in &cut {
            self.z[k] = 0.0;
            self.lz[k] = f64::NEG_INFINITY;
        }
        !cut.is_empty()
    }

    /// [`Field::solve_steady`] starting from `prior`, the steady state of this field's
    /// inputs before a change (the world's or the targets'), where the shortcut of
    /// `field/excite.rs` applies: the sweeps start from the old values in their order
    /// instead of a first pass from rest (neurons that had no activity and have now,
    /// behind a door that opened, are set by a first pass from the others), and converge
    /// to the same steady state by the same test. Otherwise a solve from rest.
    pub fn solve_steady_from(&mut self, prior: &SteadyField, tol: f64, max_sweeps: usize) -> Result<SteadyReport> {
        self.solve_warm(prior, None, tol, max_sweeps)
    }

    /// [`Field::solve_steady_from`] where the inputs of `changed` are all that differ
    /// from the prior's (cells blocked or freed, targets set or taken away): the sweeps
    /// then update only the neurons the change reaches, each while its neighbours'
    /// changes since its last update may have moved it by more than half the tolerance.
    /// The work follows what changed, not the map's area; the test that ends the solve
    /// is the full solve's, over the neurons the sweeps update.
    pub fn solve_steady_after(
        &mut self,
        prior: &SteadyField,
        changed: &[Cell],
        tol: f64,
        max_sweeps: usize,
    ) -> Result<SteadyReport> {
        for &c in changed {
            self.check(c)?;
        }
        self.solve_warm(prior, Some(changed), tol, max_sweeps)
    }

    fn solve_warm(
        &mut self,
        prior: &SteadyField,
        changed: Option<&[Cell]>,
        tol: f64,
        max_sweeps: usize,
    ) -> Result<SteadyReport> {
        crate::error::check_range("tol", tol, 0.0, 1.0)?;
        if prior.width() != self.width || prior.height() != self.height {
            return Err(Error::InvalidGrid(format!(
                "a {} x {} prior for a {} x {} field",
                prior.width(),
                prior.height(),
                self.width,
                self.height
            )));
        }
        let warm =
            self.input.contains(&INPUT_TARGET) && excite::Excitation::applies(self) && self.z.len() < u32::MAX as usize;
        if !warm {
            return self.solve_steady(tol, max_sweeps);
        }
        self.reset();
        let pw = self.pw;
        // a neuron a field solved where read does not know starts afresh
        let ln = |k: usize| prior.known((k % pw - 1, k / pw - 1)).and_then(|k| k.ln_positive());
        let changed: Option<Vec<usize>> = changed.map(|c| c.iter().map(|&c| self.pidx(c)).collect());
        Ok(self.solve_excitation_from(ln, changed.as_deref(), tol, max_sweeps))
    }

    /// Brings the cells of the box `lo..=hi` (clipped to the map) to the steady state of
    /// the current inputs by Gauss-Seidel sweeps, the cells outside held as they are.
    /// For a local change (an obstacle that appears, moves or goes) of a field whose
    /// influence is local, such as the safety landscape with no target (its negative
    /// ring is a few cells wide), a box a few cells larger than the change gives the same
    /// state as a full [`Field::solve_steady`] at a fraction of the cost.
    pub fn settle_window(&mut self, lo: Cell, hi: Cell, tol: f64, max_sweeps: usize) -> Result<SteadyReport> {
        crate::error::check_range("tol", tol, 0.0, 1.0)?;
        let (x1, y1) = (hi.0.min(self.width - 1), hi.1.min(self.height - 1));
        let (pw, c) = (self.pw, self.consts);
        // a landscape's window: its signs are what is read
        let relative = self.params.beta == 0.0;
        let mut report = SteadyReport {
            sweeps: 0,
            max_change: 0.0,
            converged: lo.0 > x1 || lo.1 > y1,
            updates: 0,
        };
        while !report.converged && report.sweeps < max_sweeps {
            let mut change: f64 = 0.0;
            for j in lo.1..=y1 {
                for i in lo.0..=x1 {
                    let k = (j + 1) * pw + i + 1;
                    let l_old = kernel::ln_pos(&self.z, &self.lz, k);
                    let (zn, l) = kernel::update(&c, &self.z, &self.lz, &self.input, k, pw, f64::INFINITY);
                    change = change.max(difference(self.z[k], l_old, zn, l, relative));
                    self.store(k, zn, l);
                }
            }
            report.sweeps += 1;
            report.updates += ((x1 + 1 - lo.0) * (y1 + 1 - lo.1)) as u64;
            report.max_change = change;
            report.converged = change <= tol;
        }
        Ok(report)
    }

    /// Multiplies a positive activity by `exp(g)`, keeping the z/lz invariant.
    /// [`Field::scale_ln_positive`] with `f` = exp(g) given: a neuron in plain f64 whose
    /// scaled value stays in plain f64 is multiplied, with no logarithm.
    #[inline]
    fn scale_positive(&mut self, k: usize, g: f64, f: f64) {
        let v = self.z[k];
        if v >= kernel::TINY && f.is_finite() && f > 0.0 {
            let z = (v * f).min(self.params.b);
            if z >= kernel::TINY {
                self.z[k] = z;
                return;
            }
        }
        self.scale_ln_positive(k, g);
    }

    fn scale_ln_positive(&mut self, k: usize, g: f64) {
        let l = kernel::ln_pos(&self.z, &self.lz, k);
        if !l.is_finite() || g == 0.0 {
            return;
        }
        let l = (l + g).min(self.params.b.ln());
        let z = l.exp();
        self.z[k] = z;
        if z < TINY {
            self.lz[k] = l;
        }
    }

    /// A first pass that sets every neuron, highest activity first, from the neighbours
    /// already set (as fast marching does for travel times), and returns that order for
    /// the Gauss-Seidel sweeps. Path distance is a poor guide to activity where a wide
    /// room and a narrow corridor lead to the same place (activity fades about 0.4 in ln
    /// a cell across open space and over 2 along a corridor): on AR0011SR a sweep in
    /// path-distance order left a room at ln -170 that the corrections crossed a cell a
    /// sweep, 232 sweeps in all. For beta = 0 only (a neuron is then raised, never
    /// lowered, by its neighbours, so a value set from the higher ones is a lower bound).
    fn activity_order(&mut self) -> Vec<usize> {
        let (pw, c) = (self.pw, self.consts);
        let n = self.z.len();
        let mut key = vec![f64::NEG_INFINITY; n];
        let mut done = vec![false; n];
        let mut heap = std::collections::BinaryHeap::new();
        let ln_of = |zn: f64, l: Option<f64>| {
            if zn >= TINY {
                zn.ln()
            } else {
                l.unwrap_or(f64::NEG_INFINITY)
            }
        };
        for k in self.map_indices() {
            if self.input[k] == INPUT_TARGET {
                key[k] = f64::INFINITY;
                heap.push(HeapItem(f64::NEG_INFINITY, k));
            }
        }
        let mut order = Vec::with_capacity(self.width * self.height);
        while let Some(HeapItem(neg, k)) = heap.pop() {
            if done[k] || -neg < key[k] {
                continue;
            }
            done[k] = true;
            order.push(k);
            let (zn, l) = kernel::update(&c, &self.z, &self.lz, &self.input, k, pw, f64::INFINITY);
            self.store(k, zn, l);
            if self.input[k] == INPUT_INHIBIT {
                continue;
            }
            for (nk, _) in self.around(k) {
                if done[nk] {
                    continue;
                }
                if self.input[nk] == INPUT_INHIBIT {
                    // obstacles take their (negative) value from the set neighbours at
                    // the end of the pass; they pass no activity on
                    if key[nk] == f64::NEG_INFINITY {
                        key[nk] = f64::MIN;
                    }
                    continue;
                }
                let (zt, lt) = kernel::update(&c, &self.z, &self.lz, &self.input, nk, pw, f64::INFINITY);
                let kt = ln_of(zt, lt);
                if kt > key[nk] {
                    key[nk] = kt;
                    heap.push(HeapItem(-kt, nk));
                }
            }
        }
        let touched: Vec<usize> = self.map_indices().filter(|&k| !done[k] && key[k] == f64::MIN).collect();
        for k in touched {
            let (zn, l) = kernel::update(&c, &self.z, &self.lz, &self.input, k, pw, f64::INFINITY);
            self.store(k, zn, l);
            done[k] = true;
            order.push(k);
        }
        order.extend(self.map_indices().filter(|&k| !done[k]));
        order
    }

    /// Neurons in order of path distance from the targets (then every other neuron).
    fn sweep_order(&self) -> Vec<usize> {
        let targets = self
            .map_indices()
            .filter(|&k| self.input[k] == INPUT_TARGET)
            .map(|k| (k, 0.0));
        let mut order = Vec::with_capacity(self.width * self.height);
        let mut seen = vec![false; self.z.len()];
        crate::search::generic::shortest_paths(
            self.z.len(),
            targets.collect::<Vec<_>>(),
            |_| 0.0,
            // obstacles are reached but pass nothing on
            |k| self.around(k).filter(move |_| self.input[k] != INPUT_INHIBIT),
            |k, _, _, _| {
                seen[k] = true;
                order.push(k);
                crate::search::generic::Visit::Expand
            },
        );
        order.extend(self.map_indices().filter(|&k| !seen[k]));
        order
    }

    /// Padded indices of the map's neurons, row by row from the bottom.
    fn map_indices(&self) -> impl Iterator<Item = usize> + '_ {
        let pw = self.pw;
        (1..=self.height).flat_map(move |j| (1..=self.width).map(move |i| j * pw + i))
    }

    /// The map neurons around padded index `k`, with the distance to each (1 or sqrt 2).
    fn around(&self, k: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        let (w, h, pw) = (self.width as i64, self.height as i64, self.pw);
        let (i, j) = ((k % pw) as i64, (k / pw) as i64);
        NEIGHBORS8.iter().filter_map(move |&(dx, dy)| {
            let (ni, nj) = (i + dx, j + dy);
            (ni >= 1 && nj >= 1 && ni <= w && nj <= h).then(|| {
                let step = if dx != 0 && dy != 0 {
                    std::f64::consts::SQRT_2
                } else {
                    1.0
                };
                (nj as usize * pw + ni as usize, step)
            })
        })
    }

    /// Stores a neuron's new state as [`kernel::update`] returns it.
    #[inline]
    fn store(&mut self, k: usize, zn: f64, l: Option<f64>) {
        self.z[k] = zn;
        if let Some(l) = l {
            self.lz[k] = l;
        }
    }

    /// The activity of a neuron (plain f64; may be 0 where the true value is below
    /// 1e-308), as [`Field::fit_ring`] reads a free cell: 0 where it opened a passage, a
    /// negative zero's neighbour (`-f64::MIN_POSITIVE`) in the ring's margin.
    pub fn activity(&self, c: Cell) -> f64 {
        let k = self.pidx(c);
        let v = self.z[k];
        if self.reading.is_empty() || self.input[k] == INPUT_INHIBIT {
            return v;
        }
        match self.reading[c.1 * self.width + c.0] {
            passages::OPEN if v < 0.0 => 0.0,
            passages::CLOSED if v >= 0.0 => -f64::MIN_POSITIVE,
            _ => v,
        }
    }

    /// The activity of a neuron as its state holds it (no passage opened).
    pub(crate) fn state(&self, c: Cell) -> f64 {
        self.z[self.pidx(c)]
    }

    /// Ours, for the safety landscape (`field/passages.rs`): with `margin` (a robot
    /// with a radius) the ring is at least one cell wide beside every obstacle (a
    /// segment between two free cell centres then keeps the robot's radius from the
    /// obstacles, which the planning grid alone does not give at a corner), and it
    /// yields where it would close a passage: of every door or corridor that is all
    /// ring, the way through its cells farthest from the walls reads as clear (activity
    /// 0), the rest of the ring as (7) makes it. Worked out from the state as it is now;
    /// the cells whose reading changed are returned.
    pub fn fit_ring(&mut self, margin: bool) -> Vec<Cell> {
        self.ring_margin = Some(margin);
        let new = passages::reading(self, margin);
        let w = self.width;
        let reads = |r: &[u8], k: usize| r.get(k).copied().unwrap_or(passages::AS_STATE);
        let changed: Vec<Cell> = (0..new.len())
            .filter(|&k| reads(&new, k) != reads(&self.reading, k))
            .map(|k| (k % w, k / w))
            .collect();
        self.reading = if new.iter().any(|&r| r != passages::AS_STATE) {
            new
        } else {
            Vec::new()
        };
        changed
    }

    /// [`Field::fit_ring`] again, as it was fitted last (nothing where it never was):
    /// after a change of the state. The cells whose reading changed.
    pub fn refit_ring(&mut self) -> Vec<Cell> {
        match self.ring_margin {
            Some(margin) => self.fit_ring(margin),
            None => Vec::new(),
        }
    }

    /// Whether a free cell reads as clear only because [`Field::fit_ring`] opened it.
    pub fn opened(&self, c: Cell) -> bool {
        self.activity(c) >= 0.0 && self.state(c) < 0.0
    }

    /// ln of the positive part of the activity (`-inf` where activity <= 0).
    pub fn ln_positive(&self, c: Cell) -> f64 {
        let k = self.pidx(c);
        if self.z[k] <= 0.0 && self.lz[k] == f64::NEG_INFINITY {
            return f64::NEG_INFINITY;
        }
        kernel::ln_pos(&self.z, &self.lz, k)
    }

    /// The exactly ordered key of a neuron's activity.
    pub fn key(&self, c: Cell) -> ActivityKey {
        let k = self.pidx(c);
        let l = self.ln_positive(c);
        if l > f64::NEG_INFINITY {
            ActivityKey {
                positive: true,
                value: l,
            }
        } else {
            ActivityKey {
                positive: false,
                value: self.z[k],
            }
        }
    }

    /// Activity of every neuron, row-major from the bottom row.
    pub fn activity_grid(&self) -> Vec<f64> {
        self.collect(|f, c| f.activity(c))
    }

    /// ln of the positive part of every neuron, row-major from the bottom row.
    pub fn ln_positive_grid(&self) -> Vec<f64> {
        self.collect(|f, c| f.ln_positive(c))
    }

    fn collect(&self, g: impl Fn(&Self, Cell) -> f64) -> Vec<f64> {
        let mut out = Vec::with_capacity(self.neurons());
        for j in 0..self.height {
            for i in 0..self.width {
                out.push(g(self, (i, j)));
            }
        }
        out
    }

    /// Steady-state residual of every neuron, measured as the solvers' change: relative
    /// `|zeta - zeta*| / max` where both are positive (and the safety term does not
    /// inhibit the neuron), else `|zeta - zeta*|`, and
    /// `|ln zeta - ln zeta*| / |ln zeta|` in the log-domain tail.
    pub fn residual(&self) -> f64 {
        let (pw, c) = (self.pw, self.consts);
        let mut worst: f64 = 0.0;
        for j in 1..=self.height {
            for i in 1..=self.width {
                let k = j * pw + i;
                let (zs, l) = kernel::update(&c, &self.z, &self.lz, &self.input, k, pw, f64::INFINITY);
                let d = difference(
                    self.z[k],
                    kernel::ln_pos(&self.z, &self.lz, k),
                    zs,
                    l,
                    !kernel::inhibited(&c, &self.z, &self.input, k, pw),
                );
                worst = worst.max(d);
            }
        }
        worst
    }

    /// The neighbour a robot climbing the field moves to (the command neuron of (12)):
    /// among the neighbours `allowed` accepts, the one with the highest activity, if it
    /// beats the current cell. Ties go to the first in [`NEIGHBORS8`] order.
    pub fn command_neuron(&self, from: Cell, allowed: impl Fn(Cell, i64, i64) -> bool) -> Option<Cell> {
        command_neuron(self.width, self.height, |c| self.key(c), from, allowed)
    }
}

/// The command neuron of (12) on a `width x height` grid whose activities `key`
/// orders: among the neighbours of `from` that `allowed` accepts, the one with the
/// highest activity, if it beats `from`'s. Ties go to the first in [`NEIGHBORS8`] order.
pub(crate) fn command_neuron(
    width: usize,
    height: usize,
    key: impl Fn(Cell) -> ActivityKey,
    from: Cell,
    allowed: impl Fn(Cell, i64, i64) -> bool,
) -> Option<Cell> {
    let mut best: Option<(ActivityKey, Cell)> = None;
    let here = key(from);
    for &(dx, dy) in &NEIGHBORS8 {
        let (x, y) = (from.0 as i64 + dx, from.1 as i64 + dy);
        if x < 0 || y < 0 || x >= width as i64 || y >= height as i64 {
            continue;
        }
        let n = (x as usize, y as usize);
        if !allowed(n, dx, dy) {
            continue;
        }
        let k = key(n);
        if k > here && best.is_none_or(|(b, _)| k > b) {
            best = Some((k, n));
        }
    }
    best.map(|(_, c)| c)
}

/// How far apart two activities are: with `relative` (where positive activity
/// is a product of ratios and has full relative precision: not at a neuron the safety
/// term inhibits, whose activity is a difference that cancels near zero,
/// [`kernel::inhibited`]) relative when both are positive (the change over the
/// larger); absolute where one is zero or negative (or, without `relative`, where
/// either is at least 1e-250),
/// otherwise (both in the log domain) the difference of their logarithms relative to
/// their size (a log value of magnitude L carries only about L * 2.2e-16 of precision).
/// An absolute measure for small positive activity would call a field converged whose
/// far part is still orders of magnitude off: on AR0011SR a solve stopped at a change
/// of 1.6e-14 with a room at 1e-145 that one more step raised to 1e-54.
fn difference(z0: f64, l0: f64, z1: f64, l1: Option<f64>, relative: bool) -> f64 {
    if relative && z0 > 0.0 && z1 > 0.0 && (z0 >= TINY || z1 >= TINY) {
        return (z1 - z0).abs() / z0.max(z1);
    }
    if z0.abs() >= TINY || z1.abs() >= TINY {
        return (z1 - z0).abs();
    }
    let l1 = l1.unwrap_or(f64::NEG_INFINITY);
    if l0 == l1 {
        return 0.0;
    }
    if l0 == f64::NEG_INFINITY || l1 == f64::NEG_INFINITY {
        // one side is zero or negative: compare the plain values
        return (z1 - z0).abs().max(f64::MIN_POSITIVE);
    }
    (l1 - l0).abs() / l0.abs().max(1.0)
}
