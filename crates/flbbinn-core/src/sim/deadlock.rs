//! Robots that wait on each other: deadlocks detected on the wait-for graph and
//! resolved (our addition to the paper's run, switch `SimConfig::deadlocks`): by giving
//! the waiting robots' targets back at once for the allocation to give again (the
//! default), by swapping targets (TSWAP's rule), or by yielding into side cells.
//!
//! Each period a robot that wanted to move but could not, because another robot's
//! footprint was in the way, waits on that robot (`blocked_by`). When a robot has
//! waited `deadlock_timeout_s`, the chain of waits from it is followed: a cycle (two
//! robots head-on in a corridor, or more round a block) is a deadlock, and so is a
//! chain that ends at a robot standing still (idle, done, or waiting for activity).
//!
//! * `Reassign` (the default): the robots of it that wait on another of them give
//!   their targets back at once, as a stall does after `stall_timeout_s`, and the run's
//!   allocation gives them to other robots (the activity comparison, or an auction
//!   from where every robot is). The robots are interchangeable rescuers: one nearer
//!   the target on the far side of the jam takes it.
//! * `Swap`: TSWAP's target swap (see [`Mission::swap`]); where it cannot help, a yield.
//! * `Yield`: a robot of it steps aside into the nearest cell (in steps) off the way of
//!   the robot waiting on it and clear of every other robot, and holds there until that
//!   robot has gone past the place it left (or has no target to pass for, or
//!   `2 * stall_timeout_s` went by). In a cycle the robot with the nearest side cell
//!   yields (ties to the lower index): priority by the cost of getting out of the way.
//!   The robot waiting on a robot standing still is yielded to by that robot. This is
//!   the "yield into a side cell" of prioritised multi-robot traffic rules (a local
//!   method, like the swap moves of Push and Swap, Luna & Bekris 2011, without their
//!   completeness).
//!
//! Where the rule finds nothing to do, the stall timeout is the last resort. A robot
//! still waiting a deadlock timeout after its deadlock was found is in a deadlock
//! again, found and resolved anew.
//!
//! A deadlock is resolved when none of its robots waits on another of its robots any
//! more; the outcome says how ([`Resolution`]).

use std::collections::{HashMap, VecDeque};

use super::collision::P2;
use super::fields::TargetField;
use super::mission::{robot_cells_now, Mission};
use super::outcome::{Deadlock, DeadlockKind, EventKind, Resolution};
use super::DeadlockRule;
use crate::geom::{dist_m, point_segment};
use crate::grid::{Cell, NEIGHBORS8};

/// Cells a side-cell search visits before it gives up.
const YIELD_SEARCH: usize = 4096;
/// Steps of a robot's way ahead that a yielding robot keeps clear of.
const WAY_STEPS: usize = 48;

/// A robot getting out of another's way.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Yield {
    /// The robot it yields to.
    pub(super) to: usize,
    /// The side cell it heads for and holds.
    pub(super) cell: Cell,
    /// Where it stood when it began to yield.
    pub(super) from: P2,
    pub(super) since_s: f64,
    /// The deadlock it resolves (index into the outcome's list).
    pub(super) deadlock: usize,
}

impl<'r, 'f, 'a> Mission<'r, 'f, 'a> {
    /// The robot whose footprint (where it is and where it heads this period) robot `i`
    /// would close in on moving straight from `from` to `to`, the nearest such.
    pub(super) fn blocker(&self, i: usize, from: P2, to: P2) -> Option<usize> {
        let r = self.robots[i].radius_m + self.config.robot_margin_m;
        self.others_ahead(i)
            .into_iter()
            .filter_map(|(j, p, w, rj)| {
                let d = crate::geom::segment_segment(from, to, p, w) - (r + rj);
                (d < 0.0).then_some((d, j))
            })
            .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)))
            .map(|(_, j)| j)
    }

    /// Under a compute budget, robot `i` in `cell` with no step to take in target `c`'s
    /// field: the robot that holds the activity back, if one does. The other robots are
    /// inhibitory inputs of a stepped field (the paper's model), so a robot standing in a
    /// one-cell corridor or door keeps the target's activity from the robots behind it,
    /// which then see none, or a maximum where they stand, and want no step. It is the
    /// first robot whose cell is on `i`'s shortest way to the target (8-connected steps,
    /// robots ignored), where the activity is positive in the first cell past a robot
    /// (and the robots queued right after it) on that way: the activity came that far
    /// and stops there. None under the steady model, where robots are not inputs.
    pub(super) fn hidden_by(&mut self, i: usize, cell: Cell, c: usize) -> Option<usize> {
        if !matches!(self.fields[c], TargetField::Live(_)) {
            return None;
        }
        let fresh = matches!(&self.states[i].dark_way, Some((from, t, _)) if *from == cell && *t == c);
        if !fresh {
            let way = self.shortest_way(cell, self.target_cells[c]);
            self.states[i].dark_way = Some((cell, c, way));
        }
        let Some((_, _, way)) = &self.states[i].dark_way else {
            return None;
        };
        let at: HashMap<Cell, usize> = (0..self.robots.len())
            .filter(|&j| j != i)
            .map(|j| (robot_cells_now(&self.plan, self.states[j].pos), j))
            .collect();
        // the first robot on the way is the one waited on, where a robot on the way
        // (it, or one further on) has positive activity in the first cell past it and
        // the robots right behind it: a queue in a corridor holds the activity back as
        // one
        let first = way.iter().position(|w| at.contains_key(w))?;
        let field = &self.fields[c];
        let held = way
            .iter()
            .enumerate()
            .skip(first)
            .filter(|(k, w)| at.contains_key(*w) && (*k == 0 || !at.contains_key(&way[k - 1])))
            .any(|(k, _)| {
                way[k..]
                    .iter()
                    .find(|w| !at.contains_key(*w))
                    .is_some_and(|past| field.key(*past).ln_positive().is_some())
            });
        held.then(|| at[&way[first]])
    }

    /// The cells of a shortest way (in 8-connected steps of the planning grid, robots
    /// ignored) from `from` (excluded) to `to`; empty where there is none.
    fn shortest_way(&self, from: Cell, to: Cell) -> Vec<Cell> {
        let mut parent: HashMap<usize, usize> = HashMap::new();
        let (s, g) = (self.plan.index(from), self.plan.index(to));
        parent.insert(s, s);
        let mut queue = VecDeque::from([from]);
        while let Some(c) = queue.pop_front() {
            if self.plan.index(c) == g {
                break;
            }
            for &(dx, dy) in &NEIGHBORS8 {
                if !self.plan.step_allowed(c, dx, dy) {
                    continue;
                }
                let n = ((c.0 as i64 + dx) as usize, (c.1 as i64 + dy) as usize);
                let k = self.plan.index(n);
                if let std::collections::hash_map::Entry::Vacant(e) = parent.entry(k) {
                    e.insert(self.plan.index(c));
                    queue.push_back(n);
                }
            }
        }
        let mut way = Vec::new();
        if !parent.contains_key(&g) {
            return way;
        }
        let mut k = g;
        while k != s {
            way.push(self.plan.cell_of(k));
            k = parent[&k];
        }
        way.reverse();
        way
    }

    /// Robot `i`'s way ahead: where it is, then its polyline (FLBBINN) or the cells it
    /// would climb in its target's field ignoring the robots (BINN), up to
    /// [`WAY_STEPS`] steps.
    fn way(&self, i: usize) -> Vec<P2> {
        let s = &self.states[i];
        let mut pts = vec![s.pos];
        if let Some(w) = s.waypoint {
            pts.push(self.plan.cell_center(w));
        }
        if !s.route.is_empty() {
            pts.extend(s.route.iter().take(WAY_STEPS).copied());
            return pts;
        }
        let Some(c) = s.pursuit else { return pts };
        let mut cell = s.waypoint.unwrap_or_else(|| robot_cells_now(&self.plan, s.pos));
        let plan = &self.plan;
        for _ in 0..WAY_STEPS {
            if cell == self.target_cells[c] {
                break;
            }
            let at = cell;
            match self.command_neuron(c, at, |_, dx, dy| plan.step_allowed(at, dx, dy)) {
                Some(n) => {
                    pts.push(plan.cell_center(n));
                    cell = n;
                }
                None => break,
            }
        }
        pts
    }

    /// Whether a robot of radius `r` at `q` keeps clear of robot `w`'s way `way`.
    fn off_way(&self, q: P2, r: f64, w: usize, way: &[P2]) -> bool {
        let reach = r + self.robots[w].radius_m + self.config.robot_margin_m;
        match way {
            [p] => dist_m(q, *p) >= reach,
            _ => way.windows(2).all(|s| point_segment(q, s[0], s[1]) >= reach),
        }
    }

    /// The shortest way (in steps) for robot `i` from where it is to a cell `goal`
    /// accepts, through cells `passable` accepts, its first step clear of the other
    /// robots: (first step, that cell, steps). None within [`YIELD_SEARCH`] cells; then
    /// `in_the_way` is the robot that kept a first step from being taken, if one did.
    fn step_search(
        &self,
        i: usize,
        passable: impl Fn(P2) -> bool,
        goal: impl Fn(Cell, P2) -> bool,
        in_the_way: &mut Option<usize>,
    ) -> Option<(Cell, Cell, usize)> {
        let here = self.states[i].pos;
        let from = robot_cells_now(&self.plan, here);
        // visited cell -> (the first step of the shortest way to it, its steps)
        let mut first: HashMap<usize, (Cell, usize)> = HashMap::new();
        let mut queue = VecDeque::new();
        first.insert(self.plan.index(from), (from, 0));
        queue.push_back(from);
        while let Some(c) = queue.pop_front() {
            let (step0, steps) = first[&self.plan.index(c)];
            for &(dx, dy) in &NEIGHBORS8 {
                if first.len() >= YIELD_SEARCH {
                    return None;
                }
                if !self.plan.step_allowed(c, dx, dy) {
                    continue;
                }
                let n = ((c.0 as i64 + dx) as usize, (c.1 as i64 + dy) as usize);
                let k = self.plan.index(n);
                let b = self.plan.cell_center(n);
                if first.contains_key(&k) || !passable(b) {
                    continue;
                }
                let step = if c == from {
                    if !self.clear_of_robots(i, here, b) {
                        *in_the_way = in_the_way.or_else(|| self.blocker(i, here, b));
                        continue;
                    }
                    n
                } else {
                    step0
                };
                if goal(n, b) {
                    return Some((step, n, steps + 1));
                }
                first.insert(k, (step, steps + 1));
                queue.push_back(n);
            }
        }
        None
    }

    /// The first step and the side cell of the shortest way (in steps) for robot `y` to
    /// a cell off `way` (robot `w`'s) and clear of every other robot, through cells it
    /// may stand in without closing in on a robot; and its number of steps.
    fn side_cell(&self, y: usize, w: usize, way: &[P2]) -> Option<(Cell, Cell, usize)> {
        let ry = self.robots[y].radius_m;
        let others: Vec<(P2, f64)> = (0..self.robots.len())
            .filter(|&k| k != y)
            .map(|k| {
                (
                    self.states[k].pos,
                    self.robots[k].radius_m + ry + self.config.robot_margin_m,
                )
            })
            .collect();
        let free = |p: P2| others.iter().all(|&(o, reach)| dist_m(p, o) >= reach);
        self.step_search(y, free, |_, b| self.off_way(b, ry, w, way), &mut None)
    }

    /// The next cell of a yielding robot `i` toward its side cell (None: it is there, or
    /// no step is clear now; the robot in the way of the first step is then the one it
    /// waits on).
    pub(super) fn yield_step(&mut self, i: usize) -> Option<Cell> {
        let y = self.states[i].yielding?;
        let here = self.states[i].pos;
        let from = robot_cells_now(&self.plan, here);
        if from == y.cell {
            // there, or between cells on the way back to its centre
            return (self.plan.cell_center(from) != here).then_some(from);
        }
        let mut in_the_way = None;
        let step = self.step_search(i, |_| true, |n, _| n == y.cell, &mut in_the_way);
        if step.is_none() {
            self.states[i].blocked_by = self.states[i].blocked_by.or(in_the_way);
        }
        step.map(|(s, _, _)| s)
    }

    /// Once a period, after the moves: how long each robot has waited on another,
    /// deadlocks resolved, yields ended, and new deadlocks found and resolved.
    pub(super) fn watch_deadlocks(&mut self) {
        let (t, dt) = (self.t, self.dt());
        for s in self.states.iter_mut() {
            if s.blocked_by.is_some() {
                s.blocked_s += dt;
                self.longest_wait_s = self.longest_wait_s.max(s.blocked_s);
            } else {
                s.blocked_s = 0.0;
            }
        }
        self.resolved_deadlocks(t);
        self.end_yields(t);
        let timeout = self.config.deadlock_timeout_s;
        for i in 0..self.robots.len() {
            let s = &self.states[i];
            if s.blocked_by.is_none() || s.blocked_s + 1e-9 < timeout || s.yielding.is_some() {
                continue;
            }
            // a robot in a deadlock found lately waits for its resolution to act; one that
            // still waits a timeout later is in a deadlock again (what was done did not
            // end its wait), and it is found and resolved anew
            let lately = t - timeout + 1e-9;
            if self
                .deadlocks
                .iter()
                .any(|d| d.resolved_at_s.is_none() && d.robots.contains(&i) && d.time_s > lately)
            {
                continue;
            }
            let Some((kind, robots)) = self.wait_chain(i) else {
                continue;
            };
            // a robot whose waits lead into a cycle found lately (it queues behind a
            // head-on pair) is in that deadlock, not in a new one
            if kind != DeadlockKind::StandingStill
                && self.deadlocks.iter().any(|d| {
                    d.resolved_at_s.is_none()
                        && d.time_s > lately
                        && d.robots.len() == robots.len()
                        && robots.iter().all(|r| d.robots.contains(r))
                })
            {
                continue;
            }
            let k = self.deadlocks.len();
            self.deadlocks.push(Deadlock {
                time_s: t,
                kind,
                robots: robots.clone(),
                yielder: None,
                swapped: false,
                reassigned: false,
                resolved_at_s: None,
                resolution: None,
            });
            self.event(
                EventKind::Deadlock {
                    kind,
                    robots: robots.clone(),
                },
                i,
                self.states[i].pursuit,
            );
            match self.config.deadlocks {
                DeadlockRule::Off => {}
                DeadlockRule::Yield => self.yield_in(k, kind, &robots),
                DeadlockRule::Swap => {
                    if !self.swap(k, kind, &robots) {
                        self.yield_in(k, kind, &robots);
                    }
                }
                DeadlockRule::Reassign => {
                    self.deadlocks[k].reassigned = self.give_back(&robots);
                }
            }
        }
    }

    /// The deadlock robot `i`'s waits lead to, if they lead to one: the robots of a
    /// cycle, or the chain from `i` to a robot standing still (that robot last).
    fn wait_chain(&self, i: usize) -> Option<(DeadlockKind, Vec<usize>)> {
        let mut seq = vec![i];
        let mut k = self.states[i].blocked_by;
        while let Some(j) = k {
            if let Some(at) = seq.iter().position(|&x| x == j) {
                let cycle = seq[at..].to_vec();
                let kind = if cycle.len() == 2 {
                    DeadlockKind::HeadOn
                } else {
                    DeadlockKind::Cycle
                };
                return Some((kind, cycle));
            }
            seq.push(j);
            let s = &self.states[j];
            if s.blocked_by.is_none() {
                // a robot that broke down is an obstacle of the planning grid: the
                // fields lead around it, and nobody need wait for it to move
                let still = !s.moved && s.out.failed_at_s.is_none() && s.yielding.is_none();
                return still.then_some((DeadlockKind::StandingStill, seq));
            }
            k = s.blocked_by;
        }
        None
    }

    /// Ends deadlock `k` by swapping targets, TSWAP's rule (Okumura & Defago, "Solving
    /// simultaneous target assignment and path planning efficiently with time-independent
    /// execution", Artificial Intelligence 2023): round a cycle each robot takes the target
    /// of the robot it waits on, which is on its own side; a robot standing still in the
    /// way takes the target of the robot waiting on it, and that robot the still one's
    /// (if it has one). False where a swap cannot help: a robot of a cycle without a
    /// target, or the same robots swapped already in the last `2 * stall_timeout_s`
    /// (swapping back and forth).
    pub(super) fn swap(&mut self, k: usize, kind: DeadlockKind, robots: &[usize]) -> bool {
        let pursuit = |r: usize| self.states[r].pursuit;
        // (robot, its new target, the robot it takes it from)
        let moves: Vec<(usize, Option<usize>, usize)> = match kind {
            DeadlockKind::HeadOn | DeadlockKind::Cycle => {
                let mut out = Vec::with_capacity(robots.len());
                for &r in robots {
                    let (Some(ahead), Some(_)) = (self.states[r].blocked_by, pursuit(r)) else {
                        return false;
                    };
                    let Some(c) = pursuit(ahead) else { return false };
                    out.push((r, Some(c), ahead));
                }
                out
            }
            DeadlockKind::StandingStill => {
                let n = robots.len();
                let (w, j) = (robots[n - 2], robots[n - 1]);
                if pursuit(w).is_none() {
                    return false;
                }
                vec![(j, pursuit(w), w), (w, pursuit(j), j)]
            }
        };
        let recent = self.t - 2.0 * self.config.stall_timeout_s;
        let again = self.deadlocks.iter().any(|d| {
            d.swapped && d.time_s > recent && d.robots.iter().filter(|x| moves.iter().any(|m| m.0 == **x)).count() >= 2
        });
        if again {
            return false;
        }
        for &(r, new, _) in &moves {
            if let Some(c) = new {
                self.assigned[c] = Some(r);
                self.order[r].retain(|&o| o != c);
                self.order[r].insert(0, c);
            }
            let s = &mut self.states[r];
            s.pursuit = new;
            s.route.clear();
            s.route_for = None;
            s.binn = false;
            s.waited_s = 0.0;
            s.blocked_s = 0.0;
        }
        for &(r, new, from) in &moves {
            self.event(EventKind::Swap { from }, r, new);
        }
        self.deadlocks[k].swapped = true;
        true
    }

    /// The robots of a deadlock that wait on another of them give their targets back
    /// (not offered them again until a rescue or a change of the world, as after a stall).
    /// Whether one did.
    fn give_back(&mut self, robots: &[usize]) -> bool {
        let mut any = false;
        for &r in robots {
            let waits = self.states[r].blocked_by.is_some_and(|b| robots.contains(&b));
            let Some(c) = self.states[r].pursuit.filter(|_| waits) else {
                continue;
            };
            let cell = robot_cells_now(&self.plan, self.states[r].pos);
            self.give_target_back(r, c, self.t);
            self.states[r].route_for = None;
            self.event(EventKind::GiveBack { cell }, r, Some(c));
            any = true;
        }
        any
    }

    /// Resolves deadlock `k` by a yield (see the module); None found leaves it to the
    /// stall timeout.
    fn yield_in(&mut self, k: usize, kind: DeadlockKind, robots: &[usize]) {
        // (yielder, the robot it yields to)
        let candidates: Vec<(usize, usize)> = match kind {
            DeadlockKind::StandingStill => {
                let n = robots.len();
                vec![(robots[n - 1], robots[n - 2])]
            }
            DeadlockKind::HeadOn | DeadlockKind::Cycle => robots
                .iter()
                .filter_map(|&y| {
                    let w = robots.iter().copied().find(|&w| self.states[w].blocked_by == Some(y))?;
                    Some((y, w))
                })
                .collect(),
        };
        let best = candidates
            .into_iter()
            .filter(|&(y, _)| self.states[y].out.failed_at_s.is_none())
            .filter_map(|(y, w)| {
                let way = self.way(w);
                self.side_cell(y, w, &way).map(|(_, cell, steps)| (steps, y, w, cell))
            })
            .min_by_key(|&(steps, y, _, _)| (steps, y));
        let Some((_, y, w, cell)) = best else { return };
        let s = &mut self.states[y];
        s.yielding = Some(Yield {
            to: w,
            cell,
            from: s.pos,
            since_s: self.t,
            deadlock: k,
        });
        s.waypoint = None;
        s.route.clear();
        s.route_for = None;
        s.waited_s = 0.0;
        self.deadlocks[k].yielder = Some(y);
        self.event(EventKind::Yield { to: w, cell }, y, self.states[y].pursuit);
    }

    /// Marks the deadlocks whose robots no longer wait on each other.
    fn resolved_deadlocks(&mut self, t: f64) {
        for k in 0..self.deadlocks.len() {
            let d = &self.deadlocks[k];
            if d.resolved_at_s.is_some() {
                continue;
            }
            let waits = d
                .robots
                .iter()
                .any(|&r| self.states[r].blocked_by.is_some_and(|b| d.robots.contains(&b)));
            if waits {
                continue;
            }
            let gave_back = d.robots.iter().any(|&r| self.states[r].gave_back_since(d.time_s));
            let how = if d.reassigned {
                Resolution::Reassigned
            } else if d.swapped {
                Resolution::Swapped
            } else if d.yielder.is_some() {
                Resolution::Yielded
            } else if gave_back {
                Resolution::GaveBack
            } else {
                Resolution::MovedOn
            };
            let d = &mut self.deadlocks[k];
            d.resolved_at_s = Some(t);
            d.resolution = Some(how);
            let first = d.robots[0];
            let after_s = t - d.time_s;
            self.event(EventKind::DeadlockResolved { how, after_s }, first, None);
        }
    }

    /// Ends the yields whose robot yielded to has gone past (see the module).
    fn end_yields(&mut self, t: f64) {
        for y in 0..self.robots.len() {
            let Some(yd) = self.states[y].yielding else { continue };
            let w = yd.to;
            let ws = &self.states[w];
            let done = ws.out.failed_at_s.is_some()
                || ws.pursuit.is_none()
                || t - yd.since_s > 2.0 * self.config.stall_timeout_s
                || self.off_way(yd.from, self.robots[y].radius_m, w, &self.way(w));
            if done {
                let s = &mut self.states[y];
                s.yielding = None;
                s.waited_s = 0.0;
            }
        }
    }
}
