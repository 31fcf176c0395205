//! Obstacles that change during a run: moving discs (equation (6)), sudden obstacles and
//! doors. Each is a pure function of time (and, for a sudden obstacle's trigger, of
//! when it fired), so the simulator, the collision checker and the tests all read the
//! same world from the same definition.

use super::collision::{point_segment, segment_segment, P2};
use crate::error::{check_range, Error, Result};
use crate::grid::{Cell, Grid};

fn within(what: String, v: f64, lo: f64, hi: f64) -> Result<()> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        Err(Error::InvalidScenario(format!("{what} = {v} must lie in [{lo}, {hi}]")))
    }
}

/// A disc obstacle by equation (6): a cell centre p is inside while
/// Γ = |p − c(t)|² / λ_o < 1. Its centre c(t) leaves `from_m` at `start_s` and moves in a
/// straight line at `speed_mps` to `to_m`, where it stops.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MovingDisc {
    pub from_m: P2,
    pub to_m: P2,
    pub speed_mps: f64,
    /// λ_o of equation (6), m² (the disc's radius is √λ_o).
    pub lambda_m2: f64,
    pub start_s: f64,
}

impl MovingDisc {
    /// The centre at time `t`.
    pub fn centre(&self, t: f64) -> P2 {
        let (dx, dy) = (self.to_m.0 - self.from_m.0, self.to_m.1 - self.from_m.1);
        let len = (dx * dx + dy * dy).sqrt();
        if len == 0.0 {
            return self.from_m;
        }
        let s = ((t - self.start_s).max(0.0) * self.speed_mps / len).min(1.0);
        (self.from_m.0 + s * dx, self.from_m.1 + s * dy)
    }

    /// Γ of equation (6) at a point and time.
    pub fn gamma(&self, p: P2, t: f64) -> f64 {
        let c = self.centre(t);
        ((p.0 - c.0).powi(2) + (p.1 - c.1).powi(2)) / self.lambda_m2
    }

    /// Whether the disc still moves at time `t`.
    pub fn moving(&self, t: f64) -> bool {
        let (dx, dy) = (self.to_m.0 - self.from_m.0, self.to_m.1 - self.from_m.1);
        let len = (dx * dx + dy * dy).sqrt();
        t < self.start_s + len / self.speed_mps
    }
}

/// When a sudden obstacle appears.
#[derive(Debug, Clone, PartialEq)]
pub enum Trigger {
    /// At a time (s).
    At(f64),
    /// When a robot's motion first crosses the segment between two world points.
    Line(P2, P2),
    /// When a robot first stands inside the world box (lower-left, upper-right corners).
    Region(P2, P2),
}

/// Cells that become an obstacle when the trigger fires, and stay one.
#[derive(Debug, Clone, PartialEq)]
pub struct Sudden {
    pub cells: Vec<Cell>,
    pub trigger: Trigger,
}

/// Cells that are an obstacle while the door is closed. `open` is its state at t = 0;
/// `toggles` are the times (s, increasing) at which it switches.
#[derive(Debug, Clone, PartialEq)]
pub struct Door {
    pub cells: Vec<Cell>,
    pub open: bool,
    pub toggles: Vec<f64>,
}

impl Door {
    pub fn open_at(&self, t: f64) -> bool {
        let n = self.toggles.iter().filter(|&&s| s <= t + 1e-9).count();
        self.open ^ (n % 2 == 1)
    }
}

/// What has happened to the sudden obstacles and doors: which have appeared, which
/// doors are open. A sudden obstacle whose trigger fired, or a door due to close, waits
/// while a robot's footprint overlaps its cells (nothing lands on a robot, no door
/// closes on one), so these follow the run rather than the clock alone.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct WorldState {
    pub appeared: Vec<bool>,
    pub doors_open: Vec<bool>,
}

/// Every changing obstacle of a run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Dynamics {
    pub discs: Vec<MovingDisc>,
    pub sudden: Vec<Sudden>,
    pub doors: Vec<Door>,
    /// Moving discs block the planning grid (the robots' field inputs and allowed moves)
    /// over the stretch their centre covers in the next `lookahead_s`, so a robot keeps
    /// out of the way of a disc coming at it rather than waiting to be hit.
    pub lookahead_s: f64,
}

impl Dynamics {
    pub fn is_empty(&self) -> bool {
        self.discs.is_empty() && self.sudden.is_empty() && self.doors.is_empty()
    }

    pub fn validate(&self, grid: &Grid) -> Result<()> {
        check_range("dynamic.lookahead_s", self.lookahead_s, 0.0, 1e4)?;
        for (k, d) in self.discs.iter().enumerate() {
            let what = |f: &str| format!("moving_obstacles[{k}].{f}");
            within(what("speed_mps"), d.speed_mps, 1e-9, 1e3)?;
            within(what("lambda_m2"), d.lambda_m2, 1e-9, 1e9)?;
            within(what("start_s"), d.start_s, 0.0, 1e9)?;
            for (f, p) in [("from", d.from_m), ("to", d.to_m)] {
                grid.world_to_cell(&what(f), p)?;
            }
        }
        let check_cells = |what: String, cells: &[Cell]| -> Result<()> {
            for &c in cells {
                grid.check_cell(&what, c.0 as i64, c.1 as i64)?;
            }
            Ok(())
        };
        for (k, s) in self.sudden.iter().enumerate() {
            check_cells(format!("sudden_obstacles[{k}].cells"), &s.cells)?;
            if let Trigger::At(t) = s.trigger {
                within(format!("sudden_obstacles[{k}].at_s"), t, 0.0, 1e9)?;
            }
        }
        for (k, d) in self.doors.iter().enumerate() {
            check_cells(format!("doors[{k}].cells"), &d.cells)?;
            if d.toggles.windows(2).any(|w| w[1] <= w[0]) || d.toggles.iter().any(|t| !t.is_finite() || *t < 0.0) {
                return Err(Error::InvalidScenario(format!(
                    "doors[{k}].toggles: {:?} must be increasing times >= 0",
                    d.toggles
                )));
            }
        }
        Ok(())
    }

    /// Whether nothing will change any more after time `t`: every disc has reached its
    /// end point, no door toggles later and every sudden obstacle has appeared.
    pub fn settled(&self, t: f64, state: &WorldState) -> bool {
        self.discs.iter().all(|d| !d.moving(t))
            && self.doors.iter().all(|d| d.toggles.iter().all(|&s| s <= t + 1e-9))
            && state.appeared.iter().all(|&a| a)
    }

    /// Whether a robot's motion from `a` to `b` fires the trigger.
    pub fn fires(trigger: &Trigger, t: f64, a: P2, b: P2) -> bool {
        match *trigger {
            Trigger::At(s) => t + 1e-9 >= s,
            Trigger::Line(p, q) => segment_segment(a, b, p, q) == 0.0,
            Trigger::Region(lo, hi) => b.0 >= lo.0 && b.0 <= hi.0 && b.1 >= lo.1 && b.1 <= hi.1,
        }
    }

    /// The cells (indices into `grid`, sorted, no repeats) the changing obstacles cover
    /// at time `t`: discs by equation (6) swept over `[t, t + sweep_s]`, the sudden
    /// obstacles that have appeared and the doors that are closed in `state`.
    pub fn cover(&self, grid: &Grid, t: f64, sweep_s: f64, state: &WorldState) -> Vec<usize> {
        let mut out = Vec::new();
        for d in &self.discs {
            let (a, b) = (d.centre(t), d.centre(t + sweep_s));
            let r = d.lambda_m2.sqrt();
            let lo = grid.world_to_cell_i((a.0.min(b.0) - r, a.1.min(b.1) - r));
            let hi = grid.world_to_cell_i((a.0.max(b.0) + r, a.1.max(b.1) + r));
            for y in lo.1.max(0)..=hi.1.min(grid.height() as i64 - 1) {
                for x in lo.0.max(0)..=hi.0.min(grid.width() as i64 - 1) {
                    let p = grid.cell_center((x as usize, y as usize));
                    // Γ < 1 at some instant of the sweep: the centre passes within √λ
                    let inside = if a == b {
                        d.gamma(p, t) < 1.0
                    } else {
                        let dd = point_segment(p, a, b);
                        dd * dd < d.lambda_m2
                    };
                    if inside {
                        out.push(y as usize * grid.width() + x as usize);
                    }
                }
            }
        }
        for (s, &on) in self.sudden.iter().zip(&state.appeared) {
            if on {
                out.extend(s.cells.iter().map(|&c| grid.index(c)));
            }
        }
        for (d, &open) in self.doors.iter().zip(&state.doors_open) {
            if !open {
                out.extend(d.cells.iter().map(|&c| grid.index(c)));
            }
        }
        out.sort_unstable();
        out.dedup();
        out
    }
}
