//! Graph search: exact 8-connected grid paths, and shortest paths on small graphs.

pub mod anyangle;
pub mod dijkstra;
pub mod generic;
pub mod graph;
pub mod local;
pub mod parts;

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

/// Disjoint sets of `0..n` (union by linking, path halving): the parts of a graph.
#[derive(Debug, Clone)]
pub struct UnionFind {
    parent: Vec<usize>,
}

impl UnionFind {
    pub fn new(n: usize) -> Self {
        Self {
            parent: (0..n).collect(),
        }
    }

    /// Adds a singleton set; returns its element.
    pub fn push(&mut self) -> usize {
        self.parent.push(self.parent.len());
        self.parent.len() - 1
    }

    /// The representative of `v`'s set.
    pub fn root(&mut self, mut v: usize) -> usize {
        while self.parent[v] != v {
            self.parent[v] = self.parent[self.parent[v]];
            v = self.parent[v];
        }
        v
    }

    /// Joins the sets of `a` and `b` (`a`'s root is linked below `b`'s).
    pub fn unite(&mut self, a: usize, b: usize) {
        let (a, b) = (self.root(a), self.root(b));
        if a != b {
            self.parent[a] = b;
        }
    }
}
