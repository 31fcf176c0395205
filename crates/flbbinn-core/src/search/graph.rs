//! Shortest paths on small weighted graphs (the feature graph): Dijkstra with a binary
//! heap over adjacency lists of non-negative weights.

use super::generic::{shortest_paths, Visit};

/// Shortest path from `source` to `target`: the vertices in order and the total weight,
/// or `None` when `target` is unreachable. `adj[v]` lists `(u, w)` with `w >= 0`.
pub fn dijkstra(adj: &[Vec<(usize, f64)>], source: usize, target: usize) -> Option<(Vec<usize>, f64)> {
    let tree = shortest_paths(
        adj.len(),
        [(source, 0.0)],
        |_| 0.0,
        |v| adj[v].iter().copied(),
        |v, _, _, _| if v == target { Visit::Stop } else { Visit::Expand },
    );
    let d = tree.dist[target];
    d.is_finite().then(|| (tree.path_to(target), d))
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
                let tree = shortest_paths(
                    n,
                    [(t, 0.0)],
                    |_| 0.0,
                    |v| adj[v].iter().copied(),
                    |_, _, _, _| Visit::Expand,
                );
                // from t outward, prev[u] is u's neighbour toward t
                let mut prev: Vec<u32> = tree.prev.iter().map(|&p| p as u32).collect();
                prev[t] = t as u32;
                (tree.dist, prev)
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
