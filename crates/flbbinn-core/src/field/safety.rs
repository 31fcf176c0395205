//! The safety landscape: the field every feature check reads under our rules, and the
//! grid of its non-negative cells that local searches walk.

use super::{Field, FieldParams};
use crate::error::Result;
use crate::grid::{Cell, Grid};

/// The landscape every feature check reads: the steady state of equation (7) with the
/// obstacles as its only inputs (no target). Free space away from obstacles reads
/// exactly 0 (collision-free), and the negative ring around obstacles is set by sigma
/// and beta alone, so the learned set does not depend on where the targets were and
/// can be reused for new ones. (The sign of a target field near a wall depends on how
/// much excitation reaches it: docs/design/features.md.)
pub fn safety_field(grid: &Grid, params: FieldParams) -> Result<Field> {
    let mut f = Field::new(grid, params)?;
    f.solve_steady(LANDSCAPE_TOLERANCE, LANDSCAPE_SWEEPS)?;
    Ok(f)
}

/// The tolerance every landscape the feature checks read is solved to.
pub const LANDSCAPE_TOLERANCE: f64 = 1e-12;
/// The most sweeps a landscape's solve takes.
pub const LANDSCAPE_SWEEPS: usize = 100_000;

/// The box `lo..=hi` of `field` (clipped to the map) as a grid of its own whose blocked
/// cells are those with negative activity, and the map cell of its cell (0, 0).
pub fn free_window(field: &Field, lo: Cell, hi: Cell) -> Option<(Grid, Cell)> {
    let (x1, y1) = (hi.0.min(field.width() - 1), hi.1.min(field.height() - 1));
    let (w, h) = (x1 - lo.0 + 1, y1 - lo.1 + 1);
    let mask: Vec<bool> = (0..w * h)
        .map(|k| field.activity((lo.0 + k % w, lo.1 + k / w)) < 0.0)
        .collect();
    let g = Grid::from_blocked(w, h, 1.0, (0.0, 0.0), mask).ok()?;
    Some((g, lo))
}

/// The whole of `field` as a grid whose blocked cells are those with negative activity.
pub fn free_grid(field: &Field) -> Option<Grid> {
    if field.width() == 0 || field.height() == 0 {
        return None;
    }
    free_window(field, (0, 0), (field.width() - 1, field.height() - 1)).map(|(g, _)| g)
}
