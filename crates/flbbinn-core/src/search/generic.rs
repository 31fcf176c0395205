//! The one Dijkstra (with a heuristic, A*) that every shortest-path search of the crate
//! runs: over vertices `0..n`, with the edges of a vertex given by the caller, a binary
//! heap ordered by (key, vertex) so that ties go to the lower vertex, and stale heap
//! entries skipped. A caller sees each vertex once as it is settled, nearest first, and
//! says whether to expand it, pass over it or stop.

use std::collections::BinaryHeap;

use super::MinItem;

/// What a search does with a vertex it has just settled.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Visit {
    /// Relax its edges.
    Expand,
    /// Stop the search here.
    Stop,
}

/// The distances (infinite where unreached) and predecessors (`usize::MAX` for the
/// sources and the unreached) of a search.
#[derive(Debug, Clone)]
pub struct Tree {
    pub dist: Vec<f64>,
    pub prev: Vec<usize>,
}

impl Tree {
    /// The vertices from the source of `v`'s way to `v`, both included.
    pub fn path_to(&self, v: usize) -> Vec<usize> {
        let mut path = vec![v];
        while self.prev[*path.last().expect("non-empty")] != usize::MAX {
            path.push(self.prev[*path.last().expect("non-empty")]);
        }
        path.reverse();
        path
    }
}

/// Shortest ways from `sources` (vertex, starting distance) over vertices `0..n`:
/// `edges(v)` gives v's edges `(u, w)`, `w >= 0`, in the order ties should be explored;
/// `heuristic(v)` a consistent lower bound of the rest of the way (0 for a Dijkstra);
/// `visit(v, d, key, tree)` sees each vertex once as it is settled, with its distance
/// `d` and heap key `d + heuristic(v)`, nearest key first (ties: the lower vertex).
pub fn shortest_paths<I>(
    n: usize,
    sources: impl IntoIterator<Item = (usize, f64)>,
    heuristic: impl Fn(usize) -> f64,
    mut edges: impl FnMut(usize) -> I,
    mut visit: impl FnMut(usize, f64, f64, &Tree) -> Visit,
) -> Tree
where
    I: IntoIterator<Item = (usize, f64)>,
{
    let mut tree = Tree {
        dist: vec![f64::INFINITY; n],
        prev: vec![usize::MAX; n],
    };
    let mut heap = BinaryHeap::new();
    for (v, d) in sources {
        if d < tree.dist[v] {
            tree.dist[v] = d;
            heap.push(MinItem(d + heuristic(v), v));
        }
    }
    while let Some(MinItem(key, v)) = heap.pop() {
        let d = tree.dist[v];
        if key > d + heuristic(v) {
            continue;
        }
        if visit(v, d, key, &tree) == Visit::Stop {
            break;
        }
        for (u, w) in edges(v) {
            let nd = d + w;
            if nd < tree.dist[u] {
                tree.dist[u] = nd;
                tree.prev[u] = v;
                heap.push(MinItem(nd + heuristic(u), u));
            }
        }
    }
    tree
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_small_graph_by_hand() {
        // 0 -1- 1 -1- 2, 0 -3- 2, 2 -1- 3
        let adj: Vec<Vec<(usize, f64)>> = vec![
            vec![(1, 1.0), (2, 3.0)],
            vec![(0, 1.0), (2, 1.0)],
            vec![(0, 3.0), (1, 1.0), (3, 1.0)],
            vec![(2, 1.0)],
        ];
        let mut order = Vec::new();
        let t = shortest_paths(
            4,
            [(0, 0.0)],
            |_| 0.0,
            |v| adj[v].clone(),
            |v, d, _, _| {
                order.push((v, d));
                Visit::Expand
            },
        );
        assert_eq!(t.dist, vec![0.0, 1.0, 2.0, 3.0]);
        assert_eq!(t.path_to(3), vec![0, 1, 2, 3]);
        assert_eq!(order, vec![(0, 0.0), (1, 1.0), (2, 2.0), (3, 3.0)]);
        // stopped at 2: 3 is never settled
        let t = shortest_paths(
            4,
            [(0, 0.0)],
            |_| 0.0,
            |v| adj[v].clone(),
            |v, _, _, _| if v == 2 { Visit::Stop } else { Visit::Expand },
        );
        assert!(t.dist[3].is_infinite());
    }
}
