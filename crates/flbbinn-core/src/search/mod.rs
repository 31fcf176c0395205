//! Graph search: exact 8-connected grid paths, and shortest paths on small graphs.

pub mod anyangle;
pub mod dijkstra;
pub mod graph;

use std::cmp::Ordering;

/// A (key, vertex) pair ordered so that `BinaryHeap` pops the smallest key first (ties:
/// the smallest vertex), shared by every Dijkstra here.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct MinItem(pub f64, pub usize);

impl Eq for MinItem {}

impl PartialOrd for MinItem {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

impl Ord for MinItem {
    fn cmp(&self, o: &Self) -> Ordering {
        o.0.total_cmp(&self.0).then(o.1.cmp(&self.1))
    }
}

/// The path from `source` to `target` by following `prev` back from `target`.
pub(crate) fn walk_back(prev: &[usize], source: usize, target: usize) -> Vec<usize> {
    let mut path = vec![target];
    while *path.last().unwrap() != source {
        path.push(prev[*path.last().unwrap()]);
    }
    path.reverse();
    path
}
