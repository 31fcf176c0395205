//! Task assignment during a run, equations (9)-(11): targets nobody holds go to the
//! robot with the highest activity in their field (planning over a feature set, the
//! shortest plan); a robot takes its targets one by one. The baselines of task
//! allocation ([`super::Allocation`]) hold targets in sequences instead: won in a
//! sequential auction, or given as routes.

use std::time::Instant;

use super::mission::{robot_cells_now, Mission};
use super::outcome::EventKind;
use super::Allocation;
use crate::assign::{self, Bidder};
use crate::field::partial::Reach;
use crate::grid::Cell;
use crate::search::dijkstra;

impl<'r, 'f, 'a> Mission<'r, 'f, 'a> {
    /// Gives the targets nobody holds to robots, by the run's allocation.
    pub(super) fn assign(&mut self) {
        match self.config.allocation {
            Allocation::Activity => self.assign_by_activity(),
            Allocation::Auction | Allocation::Routes(_) => self.auction(),
        }
    }

    /// The targets not rescued that nobody holds.
    fn open_targets(&self) -> Vec<usize> {
        self.active()
            .into_iter()
            .filter(|&c| self.assigned[c].is_none())
            .collect()
    }

    /// Robot `i` holds target `c` (appended to its sequence).
    pub(super) fn hold(&mut self, i: usize, c: usize) {
        self.assigned[c] = Some(i);
        self.order[i].retain(|&o| o != c);
        self.order[i].push(c);
        if self.targets[c].first_assigned_to.is_none() {
            self.targets[c].first_assigned_to = Some(i);
        }
        self.event(EventKind::Assigned, i, Some(c));
    }

    /// Robot `i`'s targets left, in its order.
    fn sequence(&self, i: usize) -> Vec<usize> {
        self.order[i]
            .iter()
            .copied()
            .filter(|&c| self.assigned[c] == Some(i) && self.targets[c].rescued_by.is_none())
            .collect()
    }

    /// The sequential auction of the open targets ([`assign::sequential_auction`]), when
    /// one is due. Each robot's commitments are measured from where it is now (at the
    /// start, from the distance matrix; later, one search from its cell).
    fn auction(&mut self) {
        if !std::mem::take(&mut self.auction_due) {
            return;
        }
        let open = self.open_targets();
        if open.is_empty() {
            return;
        }
        let clock = Instant::now();
        let res = self.plan.resolution_m();
        let at_start = self.periods == 0;
        let mut bidders = Vec::with_capacity(self.robots.len());
        for i in 0..self.robots.len() {
            let live = self.states[i].out.failed_at_s.is_none();
            let seq = self.sequence(i);
            // path distance from the robot to target c
            let from_here: Box<dyn Fn(usize) -> f64> = if !live {
                Box::new(|_| f64::INFINITY)
            } else if at_start {
                let d = &self.distance_m;
                Box::new(move |c| d[c][i])
            } else {
                let cell = robot_cells_now(&self.plan, self.states[i].pos);
                let d = dijkstra::distances(&self.plan, &[cell]);
                let (plan, cells) = (&self.plan, &self.target_cells);
                Box::new(move |c| d[plan.index(cells[c])] * res)
            };
            let committed = match seq.first() {
                Some(&first) => from_here(first) + seq.windows(2).map(|w| self.between_m[w[0]][w[1]]).sum::<f64>(),
                None => 0.0,
            };
            let to_open = open
                .iter()
                .map(|&c| match (self.banned[c][i], seq.last()) {
                    (true, _) => f64::INFINITY,
                    (false, Some(&last)) => self.between_m[last][c],
                    (false, None) => from_here(c),
                })
                .collect();
            bidders.push(Bidder {
                live,
                committed,
                to_open,
            });
        }
        let between: Vec<Vec<f64>> = open
            .iter()
            .map(|&a| open.iter().map(|&b| self.between_m[a][b]).collect())
            .collect();
        let won = assign::sequential_auction(&mut bidders, &between);
        self.timings.compute_s += clock.elapsed().as_secs_f64();
        for (k, i) in won {
            self.hold(i, open[k]);
        }
    }

    /// Assignment of the targets nobody holds, by comparing activity (9)-(11).
    fn assign_by_activity(&mut self) {
        let open = self.open_targets();
        if open.is_empty() {
            return;
        }
        let robot_cells: Vec<Cell> = self.states.iter().map(|s| robot_cells_now(&self.plan, s.pos)).collect();
        for &c in &open {
            // a field solved where read, down to the highest of the robots that may
            // hold the target: below its floor the others are below that robot
            let able: Vec<Cell> = (0..self.robots.len())
                .filter(|&i| !self.banned[c][i] && self.states[i].out.failed_at_s.is_none())
                .map(|i| robot_cells[i])
                .collect();
            self.reach(c, Reach::Any(&able));
        }
        let act: Vec<Vec<_>> = open
            .iter()
            .map(|&c| {
                (0..self.robots.len())
                    .map(|i| {
                        (!self.banned[c][i] && self.states[i].out.failed_at_s.is_none())
                            .then(|| self.fields[c].key(robot_cells[i]))
                    })
                    .collect()
            })
            .collect();
        let mut choice = assign::by_activity(&act);
        if let Some(l) = self.features.as_deref_mut().filter(|l| l.plan) {
            // FLBBINN compares feature-matrix plan lengths; the activity decides only
            // where no robot has a plan
            let clock = Instant::now();
            let lengths: Vec<Vec<Option<f64>>> = open
                .iter()
                .map(|&c| {
                    (0..self.robots.len())
                        .map(|i| {
                            if self.banned[c][i] || self.states[i].out.failed_at_s.is_some() {
                                return None;
                            }
                            l.plan(robot_cells[i], self.target_cells[c]).ok().map(|p| p.length)
                        })
                        .collect()
                })
                .collect();
            self.timings.compute_s += clock.elapsed().as_secs_f64();
            for (k, d) in assign::by_distance(&lengths).into_iter().enumerate() {
                if lengths[k].iter().any(Option::is_some) {
                    choice[k] = d;
                }
            }
        }
        for (&c, a) in open.iter().zip(choice) {
            if let Some(i) = a {
                self.assigned[c] = Some(i);
                if self.targets[c].first_assigned_to.is_none() {
                    self.targets[c].first_assigned_to = Some(i);
                }
                self.event(EventKind::Assigned, i, Some(c));
            }
        }
    }

    /// The target among `targets` whose field is highest at `cell` (ties: the last),
    /// each field solved down to `cell` first (a field solved where read; a robot holds
    /// the targets it is highest for, so their fields know its cell already).
    fn highest_at(&self, targets: &[usize], cell: Cell) -> Option<usize> {
        for &c in targets {
            self.reach(c, Reach::All(&[cell]));
        }
        targets.iter().copied().max_by_key(|&c| self.fields[c].key(cell))
    }

    /// Picks the next target of robot `i` when it has none: its assigned targets one by
    /// one, highest activity first (FLBBINN: shortest plan first).
    pub(super) fn pursue(&mut self, i: usize, cell: Cell) {
        if self.states[i].pursuit.is_some() {
            return;
        }
        let mine = (0..self.target_cells.len())
            .filter(|&c| self.assigned[c] == Some(i) && self.targets[c].rescued_by.is_none());
        let queued = !matches!(self.config.allocation, Allocation::Activity);
        let best = match self.features.as_deref_mut().filter(|l| l.plan) {
            // a sequence is taken in its order
            _ if queued => self.sequence(i).first().copied(),
            // FLBBINN: the nearest by plan length (no plan: last)
            // each plan once, not once per comparison
            Some(l) => mine
                .map(|c| {
                    let len = l.plan(cell, self.target_cells[c]).map_or(f64::INFINITY, |p| p.length);
                    (len, c)
                })
                .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)))
                .map(|(_, c)| c),
            None => self.highest_at(&mine.collect::<Vec<_>>(), cell),
        };
        if let Some(c) = best {
            self.states[i].pursuit = Some(c);
            self.states[i].waited_s = 0.0;
            self.event(EventKind::Pursue, i, Some(c));
        }
    }
}
