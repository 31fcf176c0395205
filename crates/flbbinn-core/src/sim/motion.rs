//! Robot motion in a control period: BINN steps toward the command neuron (12), or
//! FLBBINN polylines over the feature set (Algorithm 3) with replanning and the fallback
//! to BINN; moves that would close in on another robot wait; a robot that waits too long
//! with positive activity stalls.

use std::time::Instant;

use super::collision::{segment_segment, Motion, P2};
use super::mission::{robot_cells_now, Mission};
use super::outcome::{Event, EventKind, FallbackCause};
use super::ComputeModel;
use crate::geom::dist_m;
use crate::grid::Cell;
use crate::visibility::segment_clear;

impl<'r, 'f, 'a> Mission<'r, 'f, 'a> {
    /// Moves robot `i` through one period. Returns its motion, whether the feature set
    /// changed and whether a target was rescued.
    pub(super) fn move_robot(&mut self, i: usize, period_end: f64) -> (Motion, bool, bool) {
        let spec = self.robots[i];
        let (t, dt) = (self.t, self.dt());
        let mut budget = spec.speed_mps * dt;
        let full = budget;
        let mut motion: Motion = vec![(t, self.states[i].pos.0, self.states[i].pos.1)];
        let mut waiting_with_activity = false;
        let mut learned = false;
        let mut rescued = false;
        let failed = self.states[i].out.failed_at_s.is_some();
        let planning = self.features.as_deref().is_some_and(|f| f.plan);
        let mut replans = 0;
        let start = self.states[i].pos;
        self.states[i].blocked_by = None;
        self.get_out_of_the_way(i);
        loop {
            if failed {
                break;
            }
            if self.states[i].yielding.is_some() && self.states[i].waypoint.is_none() {
                // stepping aside (`sim/deadlock.rs`): toward the side cell, or holding it
                match self.yield_step(i) {
                    Some(n) => self.states[i].waypoint = Some(n),
                    None => break,
                }
            }
            {
                // a plan belongs to one pursuit
                let s = &mut self.states[i];
                if s.route_for != s.pursuit {
                    s.route.clear();
                    s.route_for = None;
                    s.binn = false;
                }
            }
            if self.states[i].waypoint.is_none() && self.states[i].route.is_empty() {
                let cell = robot_cells_now(&self.plan, self.states[i].pos);
                self.pursue(i, cell);
                let Some(c) = self.states[i].pursuit else { break };
                let retry = self
                    .features
                    .as_deref()
                    .is_some_and(|f| f.set.params().replan_after_fallback);
                if planning && retry && self.states[i].binn && replans == 0 {
                    // climbing the field after a failed plan (our addition
                    // `replan_after_fallback`): try the feature graph again each period,
                    // so BINN only bridges to where the graph reaches, and a robot that
                    // waits for activity goes on by the graph once its way is clear again
                    let clock = Instant::now();
                    let l = self.features.as_deref_mut().expect("planning has features");
                    let ok = l.plan(cell, self.target_cells[c]).is_ok();
                    self.timings.compute_s += clock.elapsed().as_secs_f64();
                    if ok {
                        self.states[i].binn = false;
                    }
                }
                if planning && !self.states[i].binn {
                    if replans > 2 {
                        self.states[i].binn = true;
                        let cause = FallbackCause::KeptFailing;
                        self.event(EventKind::Fallback { cause }, i, Some(c));
                    } else {
                        replans += 1;
                        self.plan_route(i, cell, c);
                        continue;
                    }
                }
                match self.binn_step(i, cell, c) {
                    Some(l) => learned |= l,
                    None => {
                        self.states[i].blocked_by = self.binn_blocker(cell, c, i);
                        waiting_with_activity = self.key_at(c, cell).ln_positive().is_some();
                        if self.states[i].blocked_by.is_none() {
                            // under a compute budget the other robots are inhibitory
                            // inputs: one may hold the activity back
                            self.states[i].blocked_by = self.hidden_by(i, cell, c);
                        }
                        // No activity of the target's field reaches the robot, and none
                        // will: the field is at its steady state, or the target's own cell
                        // is covered. The target is out of its reach until the world
                        // changes (waiting for it would last to the time limit).
                        let steady = matches!(self.config.time.compute, ComputeModel::Steady { .. });
                        if !waiting_with_activity && (steady || self.plan.is_blocked(self.target_cells[c])) {
                            self.out_of_reach(i, c, cell);
                        }
                        break;
                    }
                }
            }
            let w = match self.states[i].waypoint {
                Some(w) => self.plan.cell_center(w),
                None => {
                    // FLBBINN: the segment ahead must still be clear, and free of robots
                    if !self.route_clear(i) {
                        self.states[i].route.clear();
                        continue;
                    }
                    let p = self.states[i].pos;
                    let w = self.states[i].route[0];
                    let d = dist_m(w, p);
                    let s = (budget / d).min(1.0);
                    let to = (p.0 + s * (w.0 - p.0), p.1 + s * (w.1 - p.1));
                    if !self.clear_of_robots(i, p, to) {
                        self.states[i].blocked_by = self.blocker(i, p, to);
                        waiting_with_activity = true;
                        break;
                    }
                    w
                }
            };
            let p = self.states[i].pos;
            let d = dist_m(w, p);
            if d <= budget {
                let s = &mut self.states[i];
                s.pos = w;
                if s.waypoint.take().is_none() {
                    s.route.pop_front();
                }
                s.waited_s = 0.0;
                budget -= d;
                let tt = t + (full - budget) / spec.speed_mps;
                motion.push((tt, w.0, w.1));
                let before = self.rescued_count;
                self.rescue(tt);
                rescued |= self.rescued_count > before;
                if budget <= 1e-12 {
                    break;
                }
            } else {
                let s = budget / d;
                self.states[i].pos = (p.0 + s * (w.0 - p.0), p.1 + s * (w.1 - p.1));
                budget = 0.0;
                motion.push((period_end, self.states[i].pos.0, self.states[i].pos.1));
                break;
            }
        }
        let q = self.target_cells.len();
        let s = &mut self.states[i];
        s.moved = s.pos != start;
        if s.yielding.is_some() {
            // holding a side cell is no stall
            waiting_with_activity = false;
            s.waited_s = 0.0;
        }
        s.out.path_length_m += full - budget;
        if self.rescued_count < q && !failed {
            s.out.idle_time_s += budget / spec.speed_mps;
        }
        if waiting_with_activity {
            s.waited_s += dt;
            if s.waited_s >= self.config.stall_timeout_s {
                let c = s.pursuit.expect("a waiting robot pursues a target");
                s.out.stalls += 1;
                let cell = robot_cells_now(&self.plan, s.pos);
                self.give_target_back(i, c, period_end);
                self.events.push(Event {
                    time_s: period_end,
                    kind: EventKind::Stall { cell },
                    robot: Some(i),
                    target: Some(c),
                });
            }
        }
        if motion.last().map(|m| m.0) != Some(period_end) {
            motion.push((period_end, self.states[i].pos.0, self.states[i].pos.1));
        }
        (motion, learned, rescued)
    }

    /// Robot `i` gives target `c` back: no activity of its field reaches cell `cell`.
    /// It is not offered the target again until the world changes or a target is rescued.
    fn out_of_reach(&mut self, i: usize, c: usize, cell: Cell) {
        self.give_target_back(i, c, self.t);
        self.event(EventKind::OutOfReach { cell }, i, Some(c));
    }

    /// Robot `i` gives target `c`, the one it pursues, back at time `t` (a stall, out of
    /// reach, a deadlock): the allocation gives it again, not to `i` until the world
    /// changes or a target is rescued.
    pub(super) fn give_target_back(&mut self, i: usize, c: usize, t: f64) {
        let s = &mut self.states[i];
        s.pursuit = None;
        s.route.clear();
        s.waited_s = 0.0;
        s.gave_back_s = Some(t);
        self.assigned[c] = None;
        self.auction_due = true;
        self.banned[c][i] = true;
    }

    /// BINN: sets robot `i`'s waypoint to the command neuron of target `c`'s field, and
    /// offers the pose to the feature set when learning. `None` when no allowed
    /// neighbour beats the robot's cell; otherwise whether the feature set changed.
    fn binn_step(&mut self, i: usize, cell: Cell, c: usize) -> Option<bool> {
        let here = self.plan.cell_center(cell);
        let others = self.others(i);
        let r = self.robots[i].radius_m + self.config.robot_margin_m;
        let plan = &self.plan;
        let n = self.command_neuron(c, cell, |n, dx, dy| {
            if !plan.step_allowed(cell, dx, dy) {
                return false;
            }
            let to = plan.cell_center(n);
            others
                .iter()
                .all(|&(p, w, rj)| segment_segment(here, to, p, w) >= r + rj)
        })?;
        let s = &mut self.states[i];
        s.waypoint = Some(n);
        s.waited_s = 0.0;
        let theta = (n.1 as f64 - cell.1 as f64).atan2(n.0 as f64 - cell.0 as f64);
        let mut learned = false;
        if let (Some(l), Some(prev)) = (self.features.as_deref_mut(), s.heading) {
            if l.learn {
                let o = l.set.offer_from(l.landscape, i, cell, prev, theta);
                learned = o.added || o.replaced || o.removed > 0;
            }
        }
        s.heading = Some(theta);
        Some(learned)
    }

    /// Where the other robots are and are heading this period: (position, next point, radius).
    fn others(&self, i: usize) -> Vec<(P2, P2, f64)> {
        self.others_ahead(i).into_iter().map(|(_, p, w, r)| (p, w, r)).collect()
    }

    /// [`Mission::others`] with each robot's index first.
    pub(super) fn others_ahead(&self, i: usize) -> Vec<(usize, P2, P2, f64)> {
        self.states
            .iter()
            .enumerate()
            .filter(|(j, _)| *j != i)
            .map(|(j, s)| {
                let next = s
                    .waypoint
                    .map(|w| self.plan.cell_center(w))
                    .or_else(|| s.route.front().copied())
                    .unwrap_or(s.pos);
                (j, s.pos, next, self.robots[j].radius_m)
            })
            .collect()
    }

    /// When robot `i` in `cell` has no BINN step in target `c`'s field: the robot in the
    /// way of the step it would take were the other robots not there (None: no such
    /// step, it waits for activity or stands at a maximum).
    fn binn_blocker(&self, cell: Cell, c: usize, i: usize) -> Option<usize> {
        let plan = &self.plan;
        let n = self.command_neuron(c, cell, |_, dx, dy| plan.step_allowed(cell, dx, dy))?;
        self.blocker(i, plan.cell_center(cell), plan.cell_center(n))
    }

    /// Whether robot `i` may move straight from `from` to `to` without closing in on
    /// another robot's footprint (with the margin).
    pub(super) fn clear_of_robots(&self, i: usize, from: P2, to: P2) -> bool {
        let r = self.robots[i].radius_m + self.config.robot_margin_m;
        self.others(i)
            .iter()
            .all(|&(p, w, rj)| segment_segment(from, to, p, w) >= r + rj)
    }

    /// FLBBINN: whether the polyline ahead of robot `i` is still clear in the landscape.
    fn route_clear(&self, i: usize) -> bool {
        let Some(l) = self.features.as_deref() else {
            return false;
        };
        let s = &self.states[i];
        let mut from = self.plan.world_to_grid(s.pos);
        s.route.iter().all(|&p| {
            let to = self.plan.world_to_grid(p);
            let ok = segment_clear(l.landscape, from, to) || self.grid_step(from, to);
            from = to;
            ok
        })
    }

    /// Whether the segment between two grid points is one move of the planning grid
    /// (the cells holding them equal or 8-adjacent, the step allowed: no corner cut):
    /// the way a plan's end steps out of the ring (`plan/additions/join.rs`), clear of
    /// obstacles as a BINN step is, though the ring reads it negative.
    fn grid_step(&self, from: (f64, f64), to: (f64, f64)) -> bool {
        let cell = |p: (f64, f64)| (p.0.floor() as i64, p.1.floor() as i64);
        let ((ax, ay), (bx, by)) = (cell(from), cell(to));
        let (dx, dy) = (bx - ax, by - ay);
        if dx.abs() > 1 || dy.abs() > 1 || ax < 0 || ay < 0 || self.plan.is_blocked_i(ax, ay) {
            return false;
        }
        (dx == 0 && dy == 0) || self.plan.step_allowed((ax as usize, ay as usize), dx, dy)
    }

    /// FLBBINN: plans robot `i`'s polyline to target `c` over the feature set; on failure
    /// the robot climbs the field for this pursuit.
    pub(super) fn plan_route(&mut self, i: usize, cell: Cell, c: usize) {
        let clock = Instant::now();
        let Some(l) = self.features.as_deref_mut() else { return };
        let result = l.plan(cell, self.target_cells[c]);
        self.timings.compute_s += clock.elapsed().as_secs_f64();
        self.report_repairs(Some(i));
        let s = &mut self.states[i];
        s.route.clear();
        s.route_for = Some(c);
        match result {
            Ok(p) => {
                if self.plan.cell_center(cell) != s.pos {
                    s.route.push_back(self.plan.cell_center(cell));
                }
                s.route
                    .extend(p.waypoints[1..].iter().map(|&w| self.plan.cell_center(w)));
                let kind = EventKind::Plan {
                    segments: p.waypoints.len() - 1,
                    neurons: p.via.len(),
                    length_m: p.length * self.plan.resolution_m(),
                };
                self.event(kind, i, Some(c));
            }
            Err(e) => {
                s.binn = true;
                let cause = FallbackCause::Plan(e);
                self.event(EventKind::Fallback { cause }, i, Some(c));
            }
        }
    }
}
