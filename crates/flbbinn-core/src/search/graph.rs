//! Shortest paths on small weighted graphs (the feature graph): Dijkstra with a binary
//! heap over adjacency lists of non-negative weights.

use std::collections::BinaryHeap;

use super::MinItem as Item;

/// Shortest path from `source` to `target`: the vertices in order and the total weight,
/// or `None` when `target` is unreachable. `adj[v]` lists `(u, w)` with `w >= 0`.
pub fn dijkstra(adj: &[Vec<(usize, f64)>], source: usize, target: usize) -> Option<(Vec<usize>, f64)> {
    let n = adj.len();
    let mut dist = vec![f64::INFINITY; n];
    let mut prev = vec![usize::MAX; n];
    let mut heap = BinaryHeap::new();
    dist[source] = 0.0;
    heap.push(Item(0.0, source));
    while let Some(Item(d, v)) = heap.pop() {
        if d > dist[v] {
            continue;
        }
        if v == target {
            break;
        }
        for &(u, w) in &adj[v] {
            let nd = d + w;
            if nd < dist[u] {
                dist[u] = nd;
                prev[u] = v;
                heap.push(Item(nd, u));
            }
        }
    }
    if !dist[target].is_finite() {
        return None;
    }
    Some((super::walk_back(&prev, source, target), dist[target]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn matches_floyd_warshall(n in 1usize..9, edges in proptest::collection::vec((0usize..9, 0usize..9, 0.0f64..10.0), 0..30), s in 0usize..9, t in 0usize..9) {
            let (s, t) = (s % n, t % n);
            let mut adj = vec![Vec::new(); n];
            let mut fw = vec![vec![f64::INFINITY; n]; n];
            for (i, row) in fw.iter_mut().enumerate() {
                row[i] = 0.0;
            }
            for &(a, b, w) in &edges {
                let (a, b) = (a % n, b % n);
                adj[a].push((b, w));
                adj[b].push((a, w));
                fw[a][b] = fw[a][b].min(w);
                fw[b][a] = fw[b][a].min(w);
            }
            for k in 0..n { for i in 0..n { for j in 0..n {
                if fw[i][k] + fw[k][j] < fw[i][j] { fw[i][j] = fw[i][k] + fw[k][j]; }
            }}}
            match dijkstra(&adj, s, t) {
                None => prop_assert!(fw[s][t].is_infinite()),
                Some((path, d)) => {
                    prop_assert!((d - fw[s][t]).abs() < 1e-9);
                    prop_assert_eq!(path[0], s);
                    prop_assert_eq!(*path.last().unwrap(), t);
                    // the path's own weight is its reported length
                    let mut sum = 0.0;
                    for w in path.windows(2) {
                        let e = adj[w[0]].iter().filter(|e| e.0 == w[1]).map(|e| e.1).fold(f64::INFINITY, f64::min);
                        sum += e;
                    }
                    prop_assert!((sum - d).abs() < 1e-9);
                }
            }
        }
    }
}
