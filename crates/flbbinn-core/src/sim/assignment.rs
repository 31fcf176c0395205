//! Task assignment during a run, equations (9)-(11): targets nobody holds go to the
//! robot with the highest activity in their field (planning over a feature set, the
//! shortest plan); a robot takes its targets one by one.

use std::time::Instant;

use super::mission::{robot_cells_now, Mission};
use super::outcome::EventKind;
use crate::assign;
use crate::grid::Cell;

impl<'r, 'f, 'a> Mission<'r, 'f, 'a> {
    /// Assignment of the targets nobody holds, by comparing activity (9)-(11).
    pub(super) fn assign(&mut self) {
        let open: Vec<usize> = self
            .active()
            .into_iter()
            .filter(|&c| self.assigned[c].is_none())
            .collect();
        if open.is_empty() {
            return;
        }
        let robot_cells: Vec<Cell> = self.states.iter().map(|s| robot_cells_now(&self.plan, s.pos)).collect();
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

    /// Picks the next target of robot `i` when it has none: its assigned targets one by
    /// one, highest activity first (FLBBINN: shortest plan first).
    pub(super) fn pursue(&mut self, i: usize, cell: Cell) {
        if self.states[i].pursuit.is_some() {
            return;
        }
        let mine = (0..self.target_cells.len())
            .filter(|&c| self.assigned[c] == Some(i) && self.targets[c].rescued_by.is_none());
        let best = match self.features.as_deref_mut().filter(|l| l.plan) {
            // FLBBINN: the nearest by plan length (no plan: last)
            // each plan once, not once per comparison
            Some(l) => mine
                .map(|c| {
                    let len = l.plan(cell, self.target_cells[c]).map_or(f64::INFINITY, |p| p.length);
                    (len, c)
                })
                .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)))
                .map(|(_, c)| c),
            None => mine.max_by_key(|&c| self.fields[c].key(cell)),
        };
        if let Some(c) = best {
            self.states[i].pursuit = Some(c);
            self.states[i].waited_s = 0.0;
            self.event(EventKind::Pursue, i, Some(c));
        }
    }
}
