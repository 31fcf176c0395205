//! The changing world during a run: triggers, doors and discs brought to the current
//! time, and what changed passed on to the planning grid, the fields, the safety
//! landscape and the feature set.

use super::collision::{self, obstacle_distance, Motion};
use super::dynamic::{Dynamics, Trigger, WorldState};
use super::fields::{settle_fields, TargetField};
use super::mission::Mission;
use super::outcome::{Event, EventKind, WorldChange};
use super::{Allocation, ComputeModel};
use crate::error::Result;
use crate::grid::{bounding_box, Cell, Grid};

impl<'r, 'f, 'a> Mission<'r, 'f, 'a> {
    /// The changing world at the end of a period: triggers fired by this period's
    /// motions, then every obstacle brought to the current time and passed on.
    pub(super) fn world_moves(&mut self, motions: &[Motion]) -> Result<()> {
        let t = self.t;
        for (k, s) in self.dynamics.sudden.iter().enumerate() {
            if self.state.appeared[k] {
                continue;
            }
            let fired = match s.trigger {
                Trigger::At(_) => Dynamics::fires(&s.trigger, t, (0.0, 0.0), (0.0, 0.0)),
                _ => motions.iter().any(|m| {
                    m.windows(2)
                        .any(|w| Dynamics::fires(&s.trigger, t, (w[0].1, w[0].2), (w[1].1, w[1].2)))
                }),
            };
            self.pending[k] |= fired;
            if self.pending[k] && !self.robot_on(&s.cells) {
                self.state.appeared[k] = true;
                let change = WorldChange::SuddenAppeared {
                    index: k,
                    cells: s.cells.len(),
                };
                self.world_event(change);
            }
        }
        for (k, d) in self.dynamics.doors.iter().enumerate() {
            let open = d.open_at(t);
            if open != self.state.doors_open[k] && (open || !self.robot_on(&d.cells)) {
                self.state.doors_open[k] = open;
                self.world_event(WorldChange::Door { index: k, open });
            }
        }
        for (k, d) in self.dynamics.discs.iter().enumerate() {
            let moving = d.moving(t);
            if moving != self.discs_moving[k] {
                self.discs_moving[k] = moving;
                let at_m = d.centre(t);
                self.world_event(WorldChange::Disc { index: k, moving, at_m });
            }
        }
        let (world_changed, plan_src_changed) = dynamic_cover(
            self.grid,
            self.dynamics,
            t,
            &self.state,
            &self.wrecks,
            &mut self.cover,
            &mut self.world,
            &mut self.plan_src,
        );
        // a robot the world closed in on is in collision now, whatever it does next
        if !world_changed.is_empty() {
            let res = self.grid.resolution_m();
            for i in 0..self.robots.len() {
                let (r, p) = (self.robots[i].radius_m, self.states[i].pos);
                let d = obstacle_distance(&self.world, p, p, r + 2.0 * res);
                if d < r - 1e-9 || (r == 0.0 && d == 0.0) {
                    self.record_collision(t, i, None, d);
                }
            }
        }
        let changed = self.plan_src.reinflate(self.max_r, &mut self.plan, &plan_src_changed);
        if changed.is_empty() {
            return Ok(());
        }
        if let ComputeModel::Steady { tolerance, .. } = self.config.time.compute {
            // brought to the world as it is now, each from its state before
            let active = self.active();
            let mut fields: Vec<(&mut TargetField, Cell)> = self
                .fields
                .iter_mut()
                .zip(&self.target_cells)
                .enumerate()
                .filter(|(c, _)| active.contains(c))
                .map(|(_, (f, &tc))| (f, tc))
                .collect();
            let updates = settle_fields(&self.plan, self.config.field, &mut fields, &changed, tolerance)?;
            self.neuron_updates += updates;
            self.note_field_bytes();
        } else {
            for f in self.fields.iter_mut() {
                if let TargetField::Live(f) = f {
                    for &c in &changed {
                        f.set_obstacle(c, self.plan.is_blocked(c))?;
                    }
                }
            }
        }
        self.landscape_follows(&changed)?;
        for s in self.states.iter_mut() {
            // a robot heading for a cell that closed chooses again from where it is
            if s.waypoint.is_some_and(|w| self.plan.is_blocked(w)) {
                s.waypoint = None;
            }
        }
        // the world changed who is nearest, and a robot that stalled may have a way now
        self.reopen();
        Ok(())
    }

    /// Targets nobody pursues are compared again, and stall bans are lifted. Under an
    /// auction or given routes the sequences stay; targets given back are auctioned.
    pub(super) fn reopen(&mut self) {
        let activity = matches!(self.config.allocation, Allocation::Activity);
        for c in 0..self.target_cells.len() {
            if activity && !self.states.iter().any(|s| s.pursuit == Some(c)) {
                self.assigned[c] = None;
            }
            self.banned[c].iter_mut().for_each(|b| *b = false);
        }
        self.auction_due = !activity;
    }

    /// Passes changed planning cells on to the safety landscape and the feature set.
    pub(super) fn landscape_follows(&mut self, changed: &[Cell]) -> Result<()> {
        let Some(l) = self.features.as_deref_mut() else {
            return Ok(());
        };
        if changed.is_empty() {
            return Ok(());
        }
        for &c in changed {
            l.landscape.set_obstacle(c, self.plan.is_blocked(c))?;
        }
        let change = bounding_box(changed);
        let (w, h) = (self.plan.width(), self.plan.height());
        // settle a window a few cells wider than the change, wider again while its
        // outermost cells still move (the ring's reach depends on sigma and beta)
        let mut margin = 4usize;
        let (lo, hi) = loop {
            let (a, b) = self.plan.grown(change, margin);
            let border: Vec<Cell> = (a.1..=b.1)
                .flat_map(|y| (a.0..=b.0).map(move |x| (x, y)))
                .filter(|&(x, y)| x == a.0 || x == b.0 || y == a.1 || y == b.1)
                .collect();
            let before: Vec<f64> = border.iter().map(|&c| l.landscape.activity(c)).collect();
            let r = l.landscape.settle_window(a, b, 1e-12, 10_000)?;
            self.neuron_updates += (r.sweeps * (b.0 - a.0 + 1) * (b.1 - a.1 + 1)) as u64;
            let whole = a == (0, 0) && b == (w - 1, h - 1);
            let still = border
                .iter()
                .zip(&before)
                .all(|(&c, &v)| (l.landscape.activity(c) - v).abs() <= 1e-9);
            if whole || still {
                break (a, b);
            }
            margin *= 2;
        };
        // ours: the ring closes no passage (what it opens may move beyond the window)
        let (lo, hi) = if l.set.params().safety_landscape {
            let opened = l.landscape.refit_ring();
            opened.iter().fold((lo, hi), |(a, b), &c| {
                ((a.0.min(c.0), a.1.min(c.1)), (b.0.max(c.0), b.1.max(c.1)))
            })
        } else {
            (lo, hi)
        };
        let up = l.set.world_changed(l.landscape, lo, hi);
        if up.removed > 0 || up.edges_removed > 0 || up.edges_added > 0 {
            l.record(self.t);
        }
        Ok(())
    }

    /// Whether a robot's footprint (with the move margin) overlaps any of `cells`.
    fn robot_on(&self, cells: &[Cell]) -> bool {
        self.states.iter().zip(self.robots).any(|(s, r)| {
            let reach = r.radius_m + self.config.robot_margin_m;
            cells.iter().any(|&c| {
                let (lo, hi) = self.grid.cell_box(c);
                collision::segment_box(s.pos, s.pos, lo, hi) < reach
            })
        })
    }

    fn world_event(&mut self, change: WorldChange) {
        self.events.push(Event {
            time_s: self.t,
            kind: EventKind::World(change),
            robot: None,
            target: None,
        });
    }
}

/// The changing obstacles' cells now (`world`) and over the discs' lookahead (`plan`),
/// as sorted cell indices.
#[derive(Debug, Clone, Default)]
pub(super) struct Cover {
    world: Vec<usize>,
    plan: Vec<usize>,
}

/// Brings `world` (static + changing obstacles now) and `plan_src` (static + changing
/// obstacles over the discs' lookahead, and the `wrecks`: cells of robots that broke
/// down, sorted) from `prev` to time `t`, touching only the cells that entered or left
/// a cover. Returns the cells of each that changed.
#[allow(clippy::too_many_arguments)]
pub(super) fn dynamic_cover(
    grid: &Grid,
    dynamics: &Dynamics,
    t: f64,
    state: &WorldState,
    wrecks: &[usize],
    prev: &mut Cover,
    world: &mut Grid,
    plan_src: &mut Grid,
) -> (Vec<Cell>, Vec<Cell>) {
    let mut out = (Vec::new(), Vec::new());
    if dynamics.is_empty() && prev.plan.len() == wrecks.len() {
        // wrecks only come: the cover is the wrecks, as before
        return out;
    }
    let mut plan = dynamics.cover(grid, t, dynamics.lookahead_s, state);
    plan.extend_from_slice(wrecks);
    plan.sort_unstable();
    plan.dedup();
    let now = Cover {
        world: dynamics.cover(grid, t, 0.0, state),
        plan,
    };
    for (old, new, target, changed) in [
        (&prev.world, &now.world, &mut *world, &mut out.0),
        (&prev.plan, &now.plan, &mut *plan_src, &mut out.1),
    ] {
        // symmetric difference of two sorted lists
        let (mut a, mut b) = (0, 0);
        let mut diff = Vec::new();
        while a < old.len() || b < new.len() {
            match (old.get(a), new.get(b)) {
                (Some(x), Some(y)) if x == y => {
                    a += 1;
                    b += 1;
                }
                (Some(&x), Some(&y)) if x < y => {
                    diff.push(x);
                    a += 1;
                }
                (Some(&x), None) => {
                    diff.push(x);
                    a += 1;
                }
                (_, Some(&y)) => {
                    diff.push(y);
                    b += 1;
                }
                (None, None) => unreachable!(),
            }
        }
        for k in diff {
            let c = grid.cell_of(k);
            let blocked = grid.blocked_mask()[k] || new.binary_search(&k).is_ok();
            if target.is_blocked(c) != blocked {
                target.set_blocked(c, blocked);
                changed.push(c);
            }
        }
    }
    *prev = now;
    out
}
