//! Getting out of the way. A robot (idle, stalled, waiting or on its way) that stands
//! where a moving disc will soon pass steps aside: "soon" is the lookahead plus the
//! time the robot needs to clear the disc's width, so that it starts early enough to
//! make it. It heads for the nearest cell (in steps) clear of the rest of every disc's
//! way (its sweep to its end point), through cells where it touches nothing now, so it
//! steps aside rather than running ahead of a disc down its path; where no such cell
//! is near (a corridor), for the nearest cell clear of the discs' sweeps over that
//! horizon. Where neither is near it is trapped, and the run reports it (once a spell,
//! as it reports the start of an escape).

use std::collections::{HashMap, VecDeque};

use super::collision::{obstacle_distance, point_segment, P2};
use super::mission::{robot_cells_now, Mission};
use super::outcome::EventKind;
use crate::grid::{Cell, NEIGHBORS8};

/// Cells an escape search visits before it gives up.
const ESCAPE_SEARCH: usize = 4096;

impl<'r, 'f, 'a> Mission<'r, 'f, 'a> {
    /// How long robot `i` looks ahead for disc `d`: the lookahead and twice the time it
    /// needs to clear the disc's radius, its own and a cell.
    fn horizon(&self, i: usize, lambda_m2: f64) -> f64 {
        let gap = lambda_m2.sqrt() + self.robots[i].radius_m + self.plan.resolution_m();
        self.dynamics.lookahead_s + 2.0 * gap / self.robots[i].speed_mps
    }

    /// Whether robot `i` at `p` is clear of every moving disc's way from now over its
    /// horizon (with `whole_way`, to the disc's end point), grown by the disc's radius,
    /// the robot's and a cell (the cover is rasterised).
    fn clear_of_discs(&self, i: usize, p: P2, whole_way: bool) -> bool {
        let r = self.robots[i].radius_m + self.plan.resolution_m();
        self.dynamics.discs.iter().all(|d| {
            let now = d.centre(self.t);
            let then = if whole_way {
                d.to_m
            } else {
                d.centre(self.t + self.horizon(i, d.lambda_m2))
            };
            now == then || point_segment(p, now, then) >= d.lambda_m2.sqrt() + r
        })
    }

    /// Gives robot `i` a waypoint out of a moving disc's way when it stands in it and is
    /// not already stepping to a cell clear of it (checked every period: a step across
    /// a cell takes a slow robot many).
    pub(super) fn get_out_of_the_way(&mut self, i: usize) {
        if self.static_plan.is_none() || self.dynamics.discs.is_empty() {
            return;
        }
        let s = &self.states[i];
        if s.out.failed_at_s.is_some() {
            return;
        }
        if self.clear_of_discs(i, s.pos, false) {
            let s = &mut self.states[i];
            s.evading = false;
            s.trapped = false;
            s.escape_to = None;
            return;
        }
        if let Some(w) = s.waypoint {
            if !self.plan.is_blocked(w) && self.clear_of_discs(i, self.plan.cell_center(w), false) {
                return;
            }
        }
        let cell = robot_cells_now(&self.plan, s.pos);
        let target = s.pursuit;
        // the cell it set out for, while that is still clear: a robot between two cells
        // would otherwise be sent back and forth as it crosses the border between them
        let kept = s.escape_to.filter(|&g| self.safe_cell(i, g));
        let step = match kept {
            Some(g) if g == cell => Some((g, g)),
            Some(g) => self
                .escape_step(i, cell, false, |n| n == g)
                .or_else(|| self.escape_step(i, cell, true, |n| self.safe_cell(i, n))),
            None => self.escape_step(i, cell, true, |n| self.safe_cell(i, n)),
        };
        match step {
            Some((n, goal)) => {
                let s = &mut self.states[i];
                s.waypoint = Some(n);
                s.escape_to = Some(goal);
                s.trapped = false;
                if !std::mem::replace(&mut s.evading, true) {
                    self.event(EventKind::Evade { cell }, i, target);
                }
            }
            None => {
                let s = &mut self.states[i];
                s.evading = false;
                s.escape_to = None;
                if !std::mem::replace(&mut s.trapped, true) {
                    self.event(EventKind::Trapped { cell }, i, target);
                }
            }
        }
    }

    /// A cell robot `i` may stand in: free in the planning grid and clear of the discs'
    /// ways over its horizon.
    fn safe_cell(&self, i: usize, c: Cell) -> bool {
        !self.plan.is_blocked(c) && self.clear_of_discs(i, self.plan.cell_center(c), false)
    }

    /// The first step of the shortest way (in steps) from `from` to a cell `goal`
    /// accepts, and that cell; with `prefer_clear_way`, one clear of the rest of the
    /// discs' ways if one is near, else the nearest (see the module). Moves the
    /// static grid allows, into cells where robot `i` touches no obstacle now, the first
    /// of them also clear of the other robots.
    fn escape_step(
        &self,
        i: usize,
        from: Cell,
        prefer_clear_way: bool,
        goal: impl Fn(Cell) -> bool,
    ) -> Option<(Cell, Cell)> {
        let sp = self.static_plan.as_ref()?;
        let r = self.robots[i].radius_m;
        let here = self.states[i].pos;
        let reach = r + 2.0 * self.plan.resolution_m();
        let touches = |a, b| obstacle_distance(&self.world, a, b, reach) < r - 1e-9;
        // visited cell -> the first step of the way to it
        let mut first: HashMap<usize, Cell> = HashMap::new();
        let mut queue = VecDeque::new();
        // the nearest accepted cell that is not clear of the discs' whole ways
        let mut nearest = None;
        first.insert(sp.index(from), from);
        queue.push_back(from);
        while let Some(c) = queue.pop_front() {
            for &(dx, dy) in &NEIGHBORS8 {
                if first.len() >= ESCAPE_SEARCH {
                    return nearest;
                }
                if !sp.step_allowed(c, dx, dy) {
                    continue;
                }
                let n = ((c.0 as i64 + dx) as usize, (c.1 as i64 + dy) as usize);
                let k = sp.index(n);
                if first.contains_key(&k) {
                    continue;
                }
                let (a, b) = (self.plan.cell_center(c), self.plan.cell_center(n));
                let step = if c == from {
                    if touches(here, b) || !self.clear_of_robots(i, here, b) {
                        continue;
                    }
                    n
                } else {
                    if touches(a, b) {
                        continue;
                    }
                    first[&sp.index(c)]
                };
                if goal(n) {
                    if !prefer_clear_way || self.clear_of_discs(i, b, true) {
                        return Some((step, n));
                    }
                    nearest = nearest.or(Some((step, n)));
                }
                first.insert(k, step);
                queue.push_back(n);
            }
        }
        nearest
    }
}
