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

/// Shortest paths between every pair of vertices of a small undirected graph: one
/// Dijkstra per vertex (in parallel), kept as dense `n x n` tables. Row `t` holds, for
/// every vertex `v`, the distance from `v` to `t` and the vertex after `v` on a shortest
/// way to `t`, so a query reads a row, and a path is a walk of next hops.
#[derive(Debug, Clone)]
pub struct AllPairs {
    n: usize,
    dist: Vec<f64>,
    next: Vec<u32>,
}

impl AllPairs {
    /// `adj[v]` lists `(u, w)` with `w >= 0`, and `(v, w)` is in `adj[u]` (undirected).
    pub fn new(adj: &[Vec<(usize, f64)>]) -> Self {
        use rayon::prelude::*;
        let n = adj.len();
        let rows: Vec<(Vec<f64>, Vec<u32>)> = (0..n)
            .into_par_iter()
            .map(|t| {
                let mut dist = vec![f64::INFINITY; n];
                let mut prev = vec![u32::MAX; n];
                let mut heap = BinaryHeap::new();
                dist[t] = 0.0;
                prev[t] = t as u32;
                heap.push(Item(0.0, t));
                while let Some(Item(d, v)) = heap.pop() {
                    if d > dist[v] {
                        continue;
                    }
                    for &(u, w) in &adj[v] {
                        let nd = d + w;
                        if nd < dist[u] {
                            dist[u] = nd;
                            prev[u] = v as u32;
                            heap.push(Item(nd, u));
                        }
                    }
                }
                // from t outward, prev[u] is u's neighbour toward t
                (dist, prev)
            })
            .collect();
        let mut dist = Vec::with_capacity(n * n);
        let mut next = Vec::with_capacity(n * n);
        for (d, p) in rows {
            dist.extend(d);
            next.extend(p);
        }
        Self { n, dist, next }
    }

    pub fn len(&self) -> usize {
        self.n
    }

    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Distances from every vertex to `t` (infinite where unreachable).
    pub fn to(&self, t: usize) -> &[f64] {
        &self.dist[t * self.n..(t + 1) * self.n]
    }

    /// The vertices of a shortest path from `v` to `t` (both included), or `None` when
    /// `t` cannot be reached from `v`.
    pub fn path(&self, v: usize, t: usize) -> Option<Vec<usize>> {
        if !self.dist[t * self.n + v].is_finite() {
            return None;
        }
        let mut path = vec![v];
        while *path.last().expect("non-empty") != t {
            let at = *path.last().expect("non-empty");
            path.push(self.next[t * self.n + at] as usize);
        }
        Some(path)
    }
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

        #[test]
        fn all_pairs_match_single_source(n in 1usize..12, edges in proptest::collection::vec((0usize..12, 0usize..12, 0.0f64..10.0), 0..40)) {
            let mut adj = vec![Vec::new(); n];
            for &(a, b, w) in &edges {
                let (a, b) = (a % n, b % n);
                adj[a].push((b, w));
                adj[b].push((a, w));
            }
            let ap = AllPairs::new(&adj);
            for s in 0..n {
                for t in 0..n {
                    match (dijkstra(&adj, s, t), ap.path(s, t)) {
                        (None, None) => prop_assert!(ap.to(t)[s].is_infinite()),
                        (Some((_, d)), Some(path)) => {
                            prop_assert!((ap.to(t)[s] - d).abs() < 1e-9);
                            prop_assert_eq!(path[0], s);
                            prop_assert_eq!(*path.last().unwrap(), t);
                            let mut sum = 0.0;
                            for w in path.windows(2) {
                                sum += adj[w[0]].iter().filter(|e| e.0 == w[1]).map(|e| e.1).fold(f64::INFINITY, f64::min);
                            }
                            prop_assert!((sum - d).abs() < 1e-9);
                        }
                        (a, b) => prop_assert!(false, "dijkstra {:?} vs table {:?}", a, b),
                    }
                }
            }
        }
    }
}
