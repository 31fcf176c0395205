//! Free cells kept as bits: a sight line between two cells reads 1/64 of the memory the
//! landscape's activities take (a plan's first sight lines are mostly cache misses
//! otherwise).

use super::{Cell, Grid};

/// The free cells of a grid as bits, row-major from the bottom row.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FreeBits {
    words: Vec<u64>,
    width: usize,
}

impl FreeBits {
    /// The cells of `grid` that are not blocked.
    pub fn of(grid: &Grid) -> Self {
        let mut words = vec![0u64; grid.len().div_ceil(64)];
        for (k, word) in words.iter_mut().enumerate() {
            for b in 0..64.min(grid.len() - 64 * k) {
                if !grid.is_blocked(grid.cell_of(64 * k + b)) {
                    *word |= 1 << b;
                }
            }
        }
        Self {
            words,
            width: grid.width(),
        }
    }

    /// Whether the cell of row-major index `k` is free.
    pub fn get(&self, k: usize) -> bool {
        self.words[k / 64] >> (k % 64) & 1 == 1
    }

    /// Whether cell `c` is free.
    pub fn is_free(&self, c: Cell) -> bool {
        self.get(c.1 * self.width + c.0)
    }

    /// [`crate::visibility::centres_clear`] over these cells: the same answer as
    /// [`crate::visibility::cells_see_each_other`] on the landscape they were taken from.
    pub fn clear(&self, a: Cell, b: Cell) -> bool {
        crate::visibility::centres_clear(a, b, |c| self.is_free(c))
    }
}
