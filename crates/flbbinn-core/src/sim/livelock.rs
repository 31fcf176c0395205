//! Robots that move without progress: livelocks, found by a no-progress timeout per
//! pursuit (our addition to the paper's run, resolved as `SimConfig::deadlocks` says).
//!
//! A robot climbing a field that does not change cannot go round without progress:
//! every BINN step enters a cell of higher activity than its own, so it never enters a
//! cell twice. What can send it back over its own way is everything else: stepping
//! aside for another robot (a yield) and coming back, getting out of a moving
//! obstacle's way, a FLBBINN polyline planned again the way it came, and a field that
//! keeps changing under it (a door that opens and shuts on the short way sends it to
//! the long way and back, and neither is ever finished).
//!
//! So progress is measured without the field: a robot moving into a cell it has not
//! been in on this pursuit makes progress, one moving into a cell it has been in does
//! not. A robot that has spent `livelock_timeout_s` of its pursuit moving over cells it
//! had already been in (in all, not in one spell: a back-and-forth that now and then
//! reaches a new cell is still one), and driven at least two cells' length so, is in
//! a livelock. Under every deadlock rule but
//! `Off` it gives its target back at once, as a stall does, and the allocation gives
//! the target again (to another robot; to it again only after a rescue or a change of
//! the world); under `Off` the livelock is reported only and the robot goes on.

use std::collections::HashSet;

use super::mission::{robot_cells_now, Mission};
use super::outcome::{EventKind, Livelock};
use super::DeadlockRule;

/// The least distance (in cells) a robot in a livelock has driven back over its way: one
/// that dithers between two cells at a maximum of a field still filling waits, and the
/// stall is its way out.
const AGAIN_CELLS: f64 = 2.0;

/// What a robot has covered on its pursuit.
#[derive(Debug, Clone, Default, PartialEq)]
pub(super) struct PursuitProgress {
    /// The target it pursues.
    pursuit: Option<usize>,
    /// The cells (indices) it has been in on this pursuit.
    visited: HashSet<usize>,
    /// Time it spent moving over cells it had been in before (s), and the distance it
    /// drove then (m).
    again_s: f64,
    again_m: f64,
    /// Its path length at the end of the last period (m).
    driven_m: f64,
    /// The cell it was in then, and whether it had been in it before.
    cell: usize,
    back: bool,
}

impl<'r, 'f, 'a> Mission<'r, 'f, 'a> {
    /// Once a period, after the moves: what each robot covered on its pursuit, and the
    /// livelocks found resolved (see the module).
    pub(super) fn watch_livelocks(&mut self) {
        let (t, dt) = (self.t, self.dt());
        for i in 0..self.robots.len() {
            let s = &self.states[i];
            let cell = self.plan.index(robot_cells_now(&self.plan, s.pos));
            let (driven, moved) = (s.out.path_length_m, s.moved);
            let Some(c) = s.pursuit.filter(|_| s.out.failed_at_s.is_none()) else {
                self.states[i].progress = PursuitProgress::default();
                continue;
            };
            let p = &mut self.states[i].progress;
            if p.pursuit != Some(c) {
                *p = PursuitProgress {
                    pursuit: Some(c),
                    visited: HashSet::from([cell]),
                    driven_m: driven,
                    cell,
                    ..PursuitProgress::default()
                };
                continue;
            }
            if cell != p.cell {
                p.back = !p.visited.insert(cell);
                p.cell = cell;
            }
            if moved && p.back {
                p.again_s += dt;
                p.again_m += driven - p.driven_m;
            }
            p.driven_m = driven;
            if p.again_s + 1e-9 < self.config.livelock_timeout_s || p.again_m < AGAIN_CELLS * self.plan.resolution_m() {
                continue;
            }
            let (moving_s, moved_m) = (p.again_s, p.again_m);
            let reassigned = self.config.deadlocks != DeadlockRule::Off;
            self.livelocks.push(Livelock {
                time_s: t,
                robot: i,
                target: c,
                moving_s,
                moved_m,
                reassigned,
            });
            self.event(EventKind::Livelock { moving_s, moved_m }, i, Some(c));
            if reassigned {
                self.give_target_back(i, c, t);
                self.states[i].route_for = None;
                self.states[i].progress = PursuitProgress::default();
            } else {
                // reported again after as long again
                let p = &mut self.states[i].progress;
                p.again_s = 0.0;
                p.again_m = 0.0;
            }
        }
    }
}
