//! Short ways through the non-negative cells of a landscape inside a box, and string
//! pulling of a chain of cells: what the additions to the paper (chain bridges, graph
//! repair, local joins) build their segments from.

use crate::field::safety::free_window;
use crate::field::Field;
use crate::grid::Cell;
use crate::visibility::cells_see_each_other;

/// String pulling of a chain of cells whose neighbours see each other: from each kept
/// cell, the farthest later one it sees. Never longer than the chain.
pub fn pull(field: &Field, path: &[Cell]) -> Vec<Cell> {
    let mut kept = vec![path[0]];
    let mut at = 0;
    while at + 1 < path.len() {
        at = (at + 1..path.len())
            .rev()
            .find(|&j| j == at + 1 || cells_see_each_other(field, path[at], path[j]))
            .expect("neighbouring cells see each other");
        kept.push(path[at]);
    }
    kept
}

/// The shortest 8-connected way from `from` to `to` through non-negative cells inside
/// their bounding box widened by `margin` cells, string-pulled (each kept cell sees
/// the next), and the number of cells of the box; `None` when the box holds no such way.
pub fn local_path(field: &Field, from: Cell, to: Cell, margin: usize) -> Option<(Vec<Cell>, usize)> {
    let lo = (
        from.0.min(to.0).saturating_sub(margin),
        from.1.min(to.1).saturating_sub(margin),
    );
    let (window, (x0, y0)) = free_window(field, lo, (from.0.max(to.0) + margin, from.1.max(to.1) + margin))?;
    let (w, h) = (window.width(), window.height());
    let (path, _) = super::dijkstra::shortest_path(&window, (from.0 - x0, from.1 - y0), (to.0 - x0, to.1 - y0))?;
    let path: Vec<Cell> = path.into_iter().map(|(i, j)| (i + x0, j + y0)).collect();
    Some((pull(field, &path), w * h))
}
