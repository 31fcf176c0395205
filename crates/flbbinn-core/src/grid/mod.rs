//! Occupancy grid and the one place where world metres and cells are converted.
//!
//! Convention (ROS `map_server`): cell `(i, j)` is column `i` (x, to the right) and
//! row `j` (y, up from the bottom). The origin is the world position of the lower-left
//! corner of cell `(0, 0)`; cell `(i, j)` covers
//! `[ox + i*res, ox + (i+1)*res) x [oy + j*res, oy + (j+1)*res)` and its centre is at
//! `ox + (i + 0.5) * res`. Storage is row-major from the bottom row: `index = j*width + i`.

pub mod bits;

pub use bits::FreeBits;

use crate::error::{check_range, Error, Result};

/// A cell index `(column, row)`.
pub type Cell = (usize, usize);

/// The eight neighbour offsets, orthogonal first, then diagonal.
pub const NEIGHBORS8: [(i64, i64); 8] = [(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (-1, 1), (1, -1), (-1, -1)];

/// The smallest box `(lo, hi)` holding `cells` (not empty).
pub fn bounding_box(cells: &[Cell]) -> (Cell, Cell) {
    let lo = cells
        .iter()
        .fold((usize::MAX, usize::MAX), |a, c| (a.0.min(c.0), a.1.min(c.1)));
    let hi = cells.iter().fold((0, 0), |a, c| (a.0.max(c.0), a.1.max(c.1)));
    (lo, hi)
}

/// Largest grid the core accepts (cells); beyond this every structure needs gigabytes.
pub const MAX_CELLS: usize = 1 << 30;

/// A 2-D occupancy grid: every cell is free or blocked.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    width: usize,
    height: usize,
    resolution_m: f64,
    origin_m: (f64, f64),
    blocked: Vec<bool>,
}

impl Grid {
    /// A grid of free cells.
    pub fn new(width: usize, height: usize, resolution_m: f64, origin_m: (f64, f64)) -> Result<Self> {
        Self::from_blocked(
            width,
            height,
            resolution_m,
            origin_m,
            vec![false; width.saturating_mul(height)],
        )
    }

    /// A grid from a row-major (bottom row first) blocked mask.
    pub fn from_blocked(
        width: usize,
        height: usize,
        resolution_m: f64,
        origin_m: (f64, f64),
        blocked: Vec<bool>,
    ) -> Result<Self> {
        if width == 0 || height == 0 {
            return Err(Error::InvalidGrid(format!("size {width}x{height} has no cells")));
        }
        let cells = width.saturating_mul(height);
        if cells > MAX_CELLS {
            return Err(Error::OutOfMemory {
                what: format!("a {width}x{height} grid"),
                bytes: (cells as u64).saturating_mul(8),
            });
        }
        if blocked.len() != cells {
            return Err(Error::InvalidGrid(format!(
                "{} cell values given for a {width}x{height} grid",
                blocked.len()
            )));
        }
        check_range("resolution_m", resolution_m, 1e-6, 1e6)?;
        if resolution_m <= 0.0 {
            return Err(Error::InvalidParameter {
                name: "resolution_m",
                value: resolution_m,
                reason: "must be positive".into(),
            });
        }
        check_range("origin_x_m", origin_m.0, -1e9, 1e9)?;
        check_range("origin_y_m", origin_m.1, -1e9, 1e9)?;
        Ok(Self {
            width,
            height,
            resolution_m,
            origin_m,
            blocked,
        })
    }

    pub fn width(&self) -> usize {
        self.width
    }
    pub fn height(&self) -> usize {
        self.height
    }
    pub fn len(&self) -> usize {
        self.blocked.len()
    }
    pub fn is_empty(&self) -> bool {
        self.blocked.is_empty()
    }
    pub fn resolution_m(&self) -> f64 {
        self.resolution_m
    }
    pub fn origin_m(&self) -> (f64, f64) {
        self.origin_m
    }
    /// Row-major blocked mask, bottom row first.
    pub fn blocked_mask(&self) -> &[bool] {
        &self.blocked
    }

    #[inline]
    pub fn index(&self, c: Cell) -> usize {
        c.1 * self.width + c.0
    }
    #[inline]
    pub fn cell_of(&self, index: usize) -> Cell {
        (index % self.width, index / self.width)
    }
    #[inline]
    pub fn contains(&self, x: i64, y: i64) -> bool {
        x >= 0 && y >= 0 && (x as usize) < self.width && (y as usize) < self.height
    }
    #[inline]
    pub fn is_blocked(&self, c: Cell) -> bool {
        self.blocked[self.index(c)]
    }
    /// Blocked, with everything outside the map counted as blocked.
    #[inline]
    pub fn is_blocked_i(&self, x: i64, y: i64) -> bool {
        !self.contains(x, y) || self.blocked[y as usize * self.width + x as usize]
    }
    pub fn set_blocked(&mut self, c: Cell, value: bool) {
        let k = self.index(c);
        self.blocked[k] = value;
    }
    pub fn free_count(&self) -> usize {
        self.blocked.iter().filter(|b| !**b).count()
    }

    /// The box `lo..=hi` grown by `margin` cells on every side, clipped to the map.
    pub fn grown(&self, (lo, hi): (Cell, Cell), margin: usize) -> (Cell, Cell) {
        (
            (lo.0.saturating_sub(margin), lo.1.saturating_sub(margin)),
            (
                (hi.0 + margin).min(self.width - 1),
                (hi.1 + margin).min(self.height - 1),
            ),
        )
    }

    /// Checks that a cell is on the map; `what` names it in the error.
    pub fn check_cell(&self, what: &str, x: i64, y: i64) -> Result<Cell> {
        if !self.contains(x, y) {
            return Err(Error::OutOfBounds {
                what: what.to_string(),
                x,
                y,
                width: self.width,
                height: self.height,
            });
        }
        Ok((x as usize, y as usize))
    }

    /// World position (m) of a cell's centre.
    #[inline]
    pub fn cell_center(&self, c: Cell) -> (f64, f64) {
        (
            self.origin_m.0 + (c.0 as f64 + 0.5) * self.resolution_m,
            self.origin_m.1 + (c.1 as f64 + 0.5) * self.resolution_m,
        )
    }

    /// The world box (m) cell `c` covers: its lower-left and upper-right corners.
    #[inline]
    pub fn cell_box(&self, c: Cell) -> ((f64, f64), (f64, f64)) {
        let lo = (
            self.origin_m.0 + c.0 as f64 * self.resolution_m,
            self.origin_m.1 + c.1 as f64 * self.resolution_m,
        );
        (lo, (lo.0 + self.resolution_m, lo.1 + self.resolution_m))
    }

    /// Continuous cell coordinates of a world point (cell `(i, j)` spans `[i, i+1)`).
    #[inline]
    pub fn world_to_grid(&self, p: (f64, f64)) -> (f64, f64) {
        (
            (p.0 - self.origin_m.0) / self.resolution_m,
            (p.1 - self.origin_m.1) / self.resolution_m,
        )
    }

    /// The cell containing a world point, which may lie off the map.
    #[inline]
    pub fn world_to_cell_i(&self, p: (f64, f64)) -> (i64, i64) {
        let g = self.world_to_grid(p);
        (g.0.floor() as i64, g.1.floor() as i64)
    }

    /// The cell containing a world point, or an error naming `what`.
    pub fn world_to_cell(&self, what: &str, p: (f64, f64)) -> Result<Cell> {
        let (x, y) = self.world_to_cell_i(p);
        self.check_cell(what, x, y)
    }

    /// The grid with every cell blocked whose centre lies closer than `radius_m` to a
    /// blocked cell (the square, not its centre) or to the map's border (outside the map
    /// counts as blocked). This is the one inflation used for a robot footprint; with
    /// `radius_m <= resolution/2` nothing changes.
    pub fn inflated(&self, radius_m: f64) -> Grid {
        let offsets = self.inflation_offsets(radius_m);
        if offsets.is_empty() {
            return self.clone();
        }
        let mut out = self.clone();
        // outside the map counts as blocked, as for the collision checker: the cells
        // within the radius of the border are blocked too
        let reach = offsets
            .iter()
            .map(|&(dx, dy)| dx.abs().max(dy.abs()))
            .max()
            .unwrap_or(0);
        for y in 0..self.height as i64 {
            for x in 0..self.width as i64 {
                let near = x < reach || y < reach || x >= self.width as i64 - reach || y >= self.height as i64 - reach;
                if near && offsets.iter().any(|&(dx, dy)| !self.contains(x + dx, y + dy)) {
                    out.blocked[y as usize * self.width + x as usize] = true;
                }
            }
        }
        for y in 0..self.height as i64 {
            for x in 0..self.width as i64 {
                if self.blocked[y as usize * self.width + x as usize] {
                    for &(dx, dy) in &offsets {
                        if self.contains(x + dx, y + dy) {
                            let k = (y + dy) as usize * self.width + (x + dx) as usize;
                            out.blocked[k] = true;
                        }
                    }
                }
            }
        }
        out
    }

    /// Offsets (dx, dy) of the cells an obstacle cell blocks when inflated by
    /// `radius_m` (empty when `radius_m <= resolution/2`: nothing changes).
    fn inflation_offsets(&self, radius_m: f64) -> Vec<(i64, i64)> {
        // Every cell centre lies within half the map's smaller side of the border, which
        // counts as blocked: a larger radius blocks every cell as this one does, so the
        // offsets (and their memory) stay bounded by the map whatever radius is asked.
        let cap = self.width.min(self.height) as f64 / 2.0 + 1.0;
        let r = (radius_m / self.resolution_m).min(cap);
        let mut offsets = Vec::new();
        if r <= 0.5 {
            return offsets;
        }
        let reach = (r + 0.5).ceil() as i64;
        for dy in -reach..=reach {
            for dx in -reach..=reach {
                // distance from the centre of (0,0) to the square of (dx,dy)
                let ex = ((dx.abs() as f64) - 0.5).max(0.0);
                let ey = ((dy.abs() as f64) - 0.5).max(0.0);
                if (ex * ex + ey * ey).sqrt() < r {
                    offsets.push((dx, dy));
                }
            }
        }
        offsets
    }

    /// Brings `inflated` (this grid inflated by `radius_m`, as [`Grid::inflated`] made it)
    /// up to date after the cells `changed` of this grid changed, looking only at the
    /// cells they can reach. Returns the cells of `inflated` that changed.
    pub fn reinflate(&self, radius_m: f64, inflated: &mut Grid, changed: &[Cell]) -> Vec<Cell> {
        let offsets = self.inflation_offsets(radius_m);
        let mut touched: Vec<usize> = Vec::new();
        if offsets.is_empty() {
            touched.extend(changed.iter().map(|&c| self.index(c)));
        } else {
            for &(x, y) in changed {
                for &(dx, dy) in &offsets {
                    let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                    if self.contains(nx, ny) {
                        touched.push(ny as usize * self.width + nx as usize);
                    }
                }
            }
        }
        touched.sort_unstable();
        touched.dedup();
        let mut out = Vec::new();
        for k in touched {
            let (x, y) = ((k % self.width) as i64, (k / self.width) as i64);
            let blocked = if offsets.is_empty() {
                self.blocked[k]
            } else {
                offsets.iter().any(|&(dx, dy)| self.is_blocked_i(x - dx, y - dy))
            };
            if inflated.blocked[k] != blocked {
                inflated.blocked[k] = blocked;
                out.push(self.cell_of(k));
            }
        }
        out
    }

    /// Whether a move between two neighbouring cells is allowed: both free and, for a
    /// diagonal step, neither of the two orthogonal cells blocked (no corner cutting).
    #[inline]
    pub fn step_allowed(&self, from: Cell, dx: i64, dy: i64) -> bool {
        let (x, y) = (from.0 as i64, from.1 as i64);
        if self.is_blocked_i(x + dx, y + dy) {
            return false;
        }
        if dx != 0 && dy != 0 && (self.is_blocked_i(x + dx, y) || self.is_blocked_i(x, y + dy)) {
            return false;
        }
        true
    }

    /// The cells one allowed step from `c` ([`Grid::step_allowed`]): their indices and
    /// the step's length (1, or sqrt 2 for a diagonal).
    #[inline]
    pub fn moves(&self, c: Cell) -> impl Iterator<Item = (usize, f64)> + '_ {
        NEIGHBORS8
            .iter()
            .filter(move |&&(dx, dy)| self.step_allowed(c, dx, dy))
            .map(move |&(dx, dy)| {
                let n = self.index(((c.0 as i64 + dx) as usize, (c.1 as i64 + dy) as usize));
                (
                    n,
                    if dx != 0 && dy != 0 {
                        std::f64::consts::SQRT_2
                    } else {
                        1.0
                    },
                )
            })
    }

    /// Labels of the 8-connected free regions (no corner cutting), `u32::MAX` on blocked cells.
    pub fn components(&self) -> Vec<u32> {
        let mut label = vec![u32::MAX; self.len()];
        let mut next = 0u32;
        let mut stack = Vec::new();
        for start in 0..self.len() {
            if self.blocked[start] || label[start] != u32::MAX {
                continue;
            }
            label[start] = next;
            stack.push(start);
            while let Some(k) = stack.pop() {
                let c = self.cell_of(k);
                for (n, _) in self.moves(c) {
                    if label[n] == u32::MAX {
                        label[n] = next;
                        stack.push(n);
                    }
                }
            }
            next += 1;
        }
        label
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn world_cell_round_trip() {
        let g = Grid::new(10, 5, 0.5, (-2.0, 1.0)).unwrap();
        let c = (3, 4);
        let p = g.cell_center(c);
        assert_eq!(p, (-2.0 + 3.5 * 0.5, 1.0 + 4.5 * 0.5));
        assert_eq!(g.world_to_cell("p", p).unwrap(), c);
        assert!(g.world_to_cell("p", (-2.1, 1.5)).is_err());
    }

    #[test]
    fn a_huge_radius_blocks_every_cell_without_allocating_by_it() {
        let g = Grid::new(40, 9, 0.001, (0.0, 0.0)).unwrap();
        for r in [1e6, 1e300, f64::INFINITY] {
            let i = g.inflated(r);
            assert!((0..g.len()).all(|k| i.is_blocked(g.cell_of(k))), "{r}");
        }
        // just under half the smaller side leaves the middle row's cells free
        let i = Grid::new(40, 9, 1.0, (0.0, 0.0)).unwrap().inflated(4.4);
        assert!(!i.is_blocked((20, 4)) && i.is_blocked((20, 3)));
    }

    #[test]
    fn inflation_blocks_cells_within_radius() {
        let mut g = Grid::new(7, 7, 1.0, (0.0, 0.0)).unwrap();
        g.set_blocked((3, 3), true);
        assert_eq!(g.inflated(0.5).free_count(), 48);
        let f = g.inflated(0.9);
        // the four orthogonal neighbours (centre 0.5 away) are blocked, diagonals (0.707) too
        assert!(f.is_blocked((3, 4)) && f.is_blocked((4, 4)) && !f.is_blocked((3, 5)));
    }

    #[test]
    fn components_respect_corner_cutting() {
        // two free cells touching only diagonally between two blocked ones
        let g = Grid::from_blocked(2, 2, 1.0, (0.0, 0.0), vec![false, true, true, false]).unwrap();
        let l = g.components();
        assert_ne!(l[0], l[3]);
    }
}
