//! Our addition to Algorithm 2 (switch [`FeatureParams::repair`]), run once after
//! learning: the parts of the feature graph that the robots' trajectories left apart
//! inside one free region are joined, and the graph's long detours are bridged.
//!
//! [`FeatureParams::repair`]: crate::features::FeatureParams::repair

use std::collections::BTreeMap;

use crate::features::set::{FeatureSet, NONE};
use crate::field::safety::free_grid;
use crate::field::Field;
use crate::geom::dist;
use crate::grid::Cell;
use crate::search::generic::{shortest_paths, Visit};
use crate::search::local::pull;
use crate::search::UnionFind;
use crate::visibility::cells_see_each_other;

/// Rounds of [`FeatureSet::bridge_detours`] at most.
pub const BRIDGE_ROUNDS: usize = 8;

/// The detour ratio above which [`FeatureSet::repair`] bridges a detour.
pub const DETOUR_RATIO: f64 = 1.5;

impl FeatureSet {
    /// With [`FeatureParams::repair`](crate::features::FeatureParams::repair), joins the
    /// graph's parts ([`FeatureSet::connect_components`]) and then bridges its detours
    /// of more than [`DETOUR_RATIO`] ([`FeatureSet::bridge_detours`]); returns the
    /// neurons added (0 with the switch off: the paper's rules).
    pub fn repair(&mut self, field: &Field) -> usize {
        if !self.params.repair {
            return 0;
        }
        self.connect_components(field) + self.bridge_detours(field, DETOUR_RATIO)
    }

    /// Our addition, run after learning: joins the parts of the feature graph that the
    /// robots' trajectories left apart inside one free region. From every represented
    /// cell at once, labelled with its neuron's part, a search spreads over the
    /// non-negative cells (8-connected, no corner cutting); where two labels meet, the
    /// way from one part's represented cell to the other's through the meeting cells is
    /// a candidate, the shortest kept per two parts. Candidates go shortest first and are
    /// skipped once their parts are joined; a taken one is string-pulled between the two
    /// neurons, and its corners become feature neurons (each sees the next). Afterwards
    /// every neuron whose region a search can walk to another's is in its part. Returns
    /// the number of neurons added.
    pub fn connect_components(&mut self, field: &Field) -> usize {
        let n = self.slots.len();
        let mut parts = UnionFind::new(n);
        for g in 0..n {
            for &h in self.adj[g].keys() {
                parts.unite(g, h);
            }
        }
        let (w, ht) = (self.width, self.height);
        if w == 0 || ht == 0 {
            return 0;
        }
        let Some(grid) = free_grid(field) else {
            return 0;
        };
        // multi-source search from every represented cell, labelled by part: a cell takes
        // the part of the cell its way comes from, known once it is settled
        let len = w * ht;
        let mut label = vec![usize::MAX; len];
        let mut sources = Vec::new();
        for (k, l) in label.iter_mut().enumerate() {
            let r = self.rep[k];
            if r != NONE && !grid.is_blocked(grid.cell_of(k)) {
                *l = parts.root(r as usize);
                sources.push((k, 0.0));
            }
        }
        // per pair of parts: (length, the two meeting cells)
        let mut best: BTreeMap<(usize, usize), (f64, usize, usize)> = BTreeMap::new();
        let mut done = vec![false; len];
        let tree = shortest_paths(
            len,
            sources,
            |_| 0.0,
            |k| grid.moves(grid.cell_of(k)),
            |k, d, _, tree| {
                done[k] = true;
                if tree.prev[k] != usize::MAX {
                    label[k] = label[tree.prev[k]];
                }
                // where two parts' searches meet: a way between them through k and nk
                for (nk, step) in grid.moves(grid.cell_of(k)) {
                    if done[nk] && label[nk] != label[k] {
                        let key = (label[k].min(label[nk]), label[k].max(label[nk]));
                        let total = d + step + tree.dist[nk];
                        let (a, b) = if label[k] < label[nk] { (k, nk) } else { (nk, k) };
                        if best.get(&key).is_none_or(|o| total < o.0) {
                            best.insert(key, (total, a, b));
                        }
                    }
                }
                Visit::Expand
            },
        );
        let trace = |k: usize| {
            let mut cells = tree.path_to(k);
            cells.reverse();
            cells
        };
        let mut pairs: Vec<(f64, usize, usize)> = best.into_values().collect();
        pairs.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)).then(x.2.cmp(&y.2)));
        let mut added = 0;
        for (_, a, b) in pairs {
            let (sa, sb) = (trace(a), trace(b));
            let (ra, rb) = (*sa.last().expect("source"), *sb.last().expect("source"));
            let (g, h) = (self.rep[ra] as usize, self.rep[rb] as usize);
            if g as u32 == NONE || h as u32 == NONE || parts.root(g) == parts.root(h) {
                continue;
            }
            // neuron g, a's source .. a, b .. b's source, neuron h: each sees the next
            let mut way = vec![self.slots[g].expect("live")];
            way.extend(sa.iter().rev().chain(sb.iter()).map(|&k| grid.cell_of(k)));
            way.push(self.slots[h].expect("live"));
            let pulled = pull(field, &way);
            for &c in &pulled[1..pulled.len() - 1] {
                let id = match self.slots.iter().position(|&s| s == Some(c)) {
                    Some(id) => id,
                    None => {
                        let id = self.add(field, c);
                        parts.push();
                        added += 1;
                        id
                    }
                };
                let nbrs: Vec<usize> = self.adj[id].keys().copied().collect();
                for u in nbrs {
                    parts.unite(id, u);
                }
            }
            debug_assert_eq!(parts.root(g), parts.root(h));
        }
        added
    }

    /// Shortens the feature graph's detours (our addition, run after learning and
    /// [`FeatureSet::connect_components`]): wherever the cells two feature neurons
    /// represent touch, `g -> a -> b -> h` (a represented by g, b by h, a and b
    /// neighbours) is a way between them; when the graph's shortest way from g to h is
    /// more than `ratio` times as long, the way, string-pulled, becomes a chain of new
    /// neurons. Pairs are taken in order of their detour, largest first, against the
    /// graph as the earlier bridges left it. Returns the number of neurons added (0
    /// when the graph is too large for all-pairs tables).
    pub fn bridge_detours(&mut self, field: &Field, ratio: f64) -> usize {
        // new neurons take cells over, so regions that touch change: again until none is
        // left (or after a few rounds)
        let mut added = 0;
        for _ in 0..BRIDGE_ROUNDS {
            match self.bridge_round(field, ratio) {
                Some(0) | None => break,
                Some(n) => added += n,
            }
        }
        added
    }

    /// One round of [`FeatureSet::bridge_detours`] on the regions as they touch now;
    /// `None` when the graph is too large for all-pairs tables.
    fn bridge_round(&mut self, field: &Field, ratio: f64) -> Option<usize> {
        let (w, ht) = (self.width, self.height);
        let (_, dense, paths) = self.all_pairs()?;
        // the shortest meeting of every two touching regions: (way length, a, b)
        let mut best: BTreeMap<(usize, usize), (f64, Cell, Cell)> = BTreeMap::new();
        for j in 0..ht {
            for i in 0..w {
                let ra = self.rep[j * w + i];
                if ra == NONE {
                    continue;
                }
                for &(dx, dy) in &[(1i64, 0i64), (0, 1), (1, 1), (1, -1)] {
                    let (x, y) = (i as i64 + dx, j as i64 + dy);
                    if x < 0 || y < 0 || x >= w as i64 || y >= ht as i64 {
                        continue;
                    }
                    let (a, b) = ((i, j), (x as usize, y as usize));
                    let rb = self.rep[b.1 * w + b.0];
                    if rb == NONE || rb == ra || !cells_see_each_other(field, a, b) {
                        continue;
                    }
                    let (g, h) = (ra as usize, rb as usize);
                    let (cg, ch) = (self.slots[g].expect("live"), self.slots[h].expect("live"));
                    let len = dist(cg, a) + dist(a, b) + dist(b, ch);
                    let key = (g.min(h), g.max(h));
                    let (a, b) = if g < h { (a, b) } else { (b, a) };
                    if best.get(&key).is_none_or(|o| len < o.0) {
                        best.insert(key, (len, a, b));
                    }
                }
            }
        }
        let mut detours: Vec<(f64, usize, usize, Cell, Cell)> = best
            .into_iter()
            .filter_map(|((g, h), (len, a, b))| {
                let d = paths.to(dense[h])[dense[g]];
                (d > ratio * len).then_some((d / len, g, h, a, b))
            })
            .collect();
        detours.sort_by(|x, y| y.0.total_cmp(&x.0).then(x.1.cmp(&y.1)).then(x.2.cmp(&y.2)));
        let mut added = 0;
        for (_, g, h, a, b) in detours {
            let (cg, ch) = (self.slots[g].expect("live"), self.slots[h].expect("live"));
            let len = dist(cg, a) + dist(a, b) + dist(b, ch);
            // an earlier bridge may have shortened this one already
            if self.graph_distance_within(g, h, ratio * len) {
                continue;
            }
            let pulled = pull(field, &[cg, a, b, ch]);
            for &c in &pulled[1..pulled.len() - 1] {
                if !self.slots.contains(&Some(c)) {
                    self.add(field, c);
                    added += 1;
                }
            }
        }
        Some(added)
    }

    /// Whether the feature graph joins `g` and `h` by a way no longer than `limit`
    /// (Dijkstra from `g`, stopped at `h` or beyond `limit`).
    fn graph_distance_within(&self, g: usize, h: usize, limit: f64) -> bool {
        let mut within = false;
        shortest_paths(
            self.slots.len(),
            [(g, 0.0)],
            |_| 0.0,
            |v| self.adj[v].iter().map(|(&u, &w)| (u, w)),
            |v, d, _, _| {
                if d > limit {
                    return Visit::Stop;
                }
                within = v == h;
                if within {
                    Visit::Stop
                } else {
                    Visit::Expand
                }
            },
        );
        within
    }
}
