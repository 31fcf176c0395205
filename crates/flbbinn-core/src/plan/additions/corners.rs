//! Our addition to Algorithm 3 (switch [`FeatureParams::corners`]): plans also route
//! through the convex corners of the free space, joined to every corner and neuron they
//! see. With them no plan is longer than the 8-connected optimum through the same cells
//! (property-tested, not proven).
//!
//! Up to [`MAX_SIBLING_VERTICES`] vertices the graph also holds each corner's two
//! siblings (the free cells beside the blocked one), where a taut way with cell-centre
//! bends may turn instead; such a graph holds the short ways the local join
//! (`join_radius`) looks for, so its plans skip that search. Beyond, a plan moves each
//! bend to a sibling when that is shorter (`plan::taut_bend`).
//!
//! Up to [`MAX_CORNER_TABLE_VERTICES`] neurons and corners together, with sight rows up
//! to [`MAX_CORNER_SIGHT_ENTRIES`], plans read all-pairs tables (`CornerGraph::Tabled`); beyond,
//! they search the corner graph per query (`CornerGraph::Searched`, up to
//! [`MAX_CORNER_EDGES`] edges); beyond that plans use the neurons alone.
//!
//! [`FeatureParams::corners`]: crate::features::FeatureParams::corners

use crate::features::FeatureSet;
use crate::field::safety::free_grid;
use crate::field::Field;
use crate::geom::{dist, morton};
use crate::grid::{Cell, FreeBits, Grid};
use crate::plan::index::{views, Sight, Tables, NOT_A_NEURON};
use crate::plan::PlanFailure;
use crate::search::generic::{shortest_paths, Visit};
use crate::visibility::visible_from;

/// Above this many edges (4 bytes each) the corner graph is not built and plans use the
/// neurons alone.
pub const MAX_CORNER_EDGES: usize = 1 << 26;

/// Up to this many vertices (neurons and corners) the corner graph gets all-pairs
/// tables (12 bytes a pair: 96 MiB at the limit). Larger than the feature graph's
/// [`crate::features::MAX_TABLE_NEURONS`]: a building's map has a couple of thousand
/// corners (hbrs-brsu-c069: 2 129 vertices), and there a query that reads tables is
/// about ten times faster than one that searches the graph (0.048 against 0.46 ms);
/// above it the tables' memory is what a large map's index would be made of (willow-garage
/// at 3 cm, 3 529 vertices: 416 MB peak with tables, 176 MB without, the API's query
/// median the same 2 ms: docs/benchmarks/bigmaps.md).
pub const MAX_CORNER_TABLE_VERTICES: usize = 2896;

/// Up to this many vertices with them, the corner graph also holds the two free cells
/// beside the blocked one at every convex corner (the corner's *siblings*): with
/// cell-centre vertices the taut way round an obstacle's corner point may bend at
/// either of them instead of the diagonal cell (maze-32-32-2: 122 of 141 queries
/// shorter with them). Beyond, they would triple a large map's vertices and push its
/// graph from the tables to a search per query; plans there move a bend to a sibling
/// afterwards instead (`plan::taut_bend`).
pub const MAX_SIBLING_VERTICES: usize = 1024;

/// Up to this many entries (2 bytes each: 128 MB at the limit) the corner graph gets
/// sight rows.
pub const MAX_CORNER_SIGHT_ENTRIES: usize = 1 << 26;

/// The planning graph of [`FeatureParams::corners`](crate::features::FeatureParams::corners):
/// the live feature neurons and the convex corners of the free space, in Morton order of
/// their cells (the vertices a cell sees are then near each other in the tables' rows,
/// which a query reads), every two that see each other joined by their distance, with
/// the sight rows over all of them.
#[derive(Debug, Clone)]
pub(crate) enum CornerGraph {
    /// Up to [`MAX_CORNER_TABLE_VERTICES`] vertices with rows up to [`MAX_CORNER_SIGHT_ENTRIES`].
    Tabled {
        tables: Tables,
        sight: Sight,
        /// Whether the corners' siblings are among the vertices ([`MAX_SIBLING_VERTICES`]).
        siblings: bool,
    },
    /// Larger: searched per query.
    Searched(CornerSearch),
}

/// The corner graph when it is too large for all-pairs tables or sight rows: the same
/// vertices and edges as compressed adjacency, searched per query
/// ([`CornerSearch::route`]); a query finds the vertices its ends see by shadowcasting
/// from them.
#[derive(Debug, Clone)]
pub(crate) struct CornerSearch {
    pub cells: Vec<Cell>,
    /// The feature id of every vertex ([`NOT_A_NEURON`] for a corner).
    pub ids: Vec<usize>,
    /// The vertex at every cell (`u32::MAX` where none).
    at: Vec<u32>,
    offsets: Vec<u32>,
    edges: Vec<u32>,
    pub free: FreeBits,
    width: usize,
    height: usize,
    siblings: bool,
}

/// The vertex at cell index `k` (`at`: a vertex per cell, `u32::MAX` where none) when it
/// is another than `v`: an edge of `v` in the corner graph.
pub(crate) fn other_vertex(at: &[u32], v: usize, k: u32) -> Option<u32> {
    Some(at[k as usize]).filter(|&u| u != u32::MAX && u as usize != v)
}

/// The four diagonal steps, in the order of [`blocked_corners`]' bits.
const DIAGONALS: [(i64, i64); 4] = [(1, 1), (1, -1), (-1, 1), (-1, -1)];

/// Whether `(x, y)` of `free` is a convex corner of the free space (a free cell with a
/// blocked diagonal neighbour on the map whose two orthogonal neighbours between are
/// free, where a taut way bends), as a bit for each of the [`DIAGONALS`] that makes it
/// one (0: not a corner). The two free cells between it and such a diagonal are the
/// corner's siblings.
fn blocked_corners(free: &Grid, x: i64, y: i64) -> u8 {
    let (w, h) = (free.width() as i64, free.height() as i64);
    let open = |x: i64, y: i64| x >= 0 && y >= 0 && x < w && y < h && !free.is_blocked_i(x, y);
    if !open(x, y) {
        return 0;
    }
    DIAGONALS.iter().enumerate().fold(0, |bits, (i, &(dx, dy))| {
        let convex = free.contains(x + dx, y + dy) && !open(x + dx, y + dy) && open(x + dx, y) && open(x, y + dy);
        bits | (u8::from(convex) << i)
    })
}

impl CornerGraph {
    /// The graph over the set's neurons and the landscape's corners; `None` when it
    /// has more than [`MAX_CORNER_EDGES`] edges.
    pub fn build(set: &FeatureSet, field: &Field) -> Option<Self> {
        Self::build_with(set, field, MAX_SIBLING_VERTICES)
    }

    /// [`CornerGraph::build`] with the corners' siblings among the vertices when there
    /// are at most `max_sibling_vertices` vertices with them.
    pub(crate) fn build_with(set: &FeatureSet, field: &Field, max_sibling_vertices: usize) -> Option<Self> {
        let (w, h) = (set.width(), set.height());
        let free = free_grid(field)?;
        // (cell, feature id) of every vertex: the neurons, then the corners
        let mut vertices: Vec<(Cell, usize)> = set.neurons().into_iter().map(|(id, c)| (c, id)).collect();
        let mut taken = vec![false; w * h];
        for &(c, _) in &vertices {
            taken[c.1 * w + c.0] = true;
        }
        let mut beside = Vec::new();
        for (k, taken) in taken.iter_mut().enumerate() {
            let (x, y) = ((k % w) as i64, (k / w) as i64);
            let blocked = blocked_corners(&free, x, y);
            if blocked == 0 {
                continue;
            }
            if !*taken {
                vertices.push(((x as usize, y as usize), NOT_A_NEURON));
                *taken = true;
            }
            for (i, &(dx, dy)) in DIAGONALS.iter().enumerate() {
                if blocked & (1 << i) != 0 {
                    beside.push(((x + dx) as usize, y as usize));
                    beside.push((x as usize, (y + dy) as usize));
                }
            }
        }
        beside.sort_unstable();
        beside.dedup();
        beside.retain(|c| !taken[c.1 * w + c.0]);
        let siblings = vertices.len() + beside.len() <= max_sibling_vertices;
        if siblings {
            vertices.extend(beside.into_iter().map(|c| (c, NOT_A_NEURON)));
        }
        vertices.sort_by_key(|&(c, _)| morton(c));
        let cells: Vec<Cell> = vertices.iter().map(|&(c, _)| c).collect();
        let mut at = vec![u32::MAX; w * h];
        for (v, c) in cells.iter().enumerate() {
            at[c.1 * w + c.0] = v as u32;
        }
        // What every vertex sees: all of it when the tables may hold the graph (the sight
        // rows are made of it), else only the vertices. Either gives the edges: every two
        // vertices that see each other (two neurons do exactly when the feature matrix
        // joins them).
        let seen = (cells.len() <= MAX_CORNER_TABLE_VERTICES).then(|| views(&free, &cells, |_, k| Some(k)));
        let lists: Vec<Vec<u32>> = match &seen {
            Some(seen) => seen
                .iter()
                .enumerate()
                .map(|(v, ks)| ks.iter().filter_map(|&k| other_vertex(&at, v, k)).collect())
                .collect(),
            None => views(&free, &cells, |v, k| other_vertex(&at, v, k)),
        };
        let Some(seen) = seen.filter(|s| s.iter().map(Vec::len).sum::<usize>() <= MAX_CORNER_SIGHT_ENTRIES) else {
            return CornerSearch::new(&free, vertices, at, lists, siblings).map(CornerGraph::Searched);
        };
        let adj: Vec<Vec<(usize, f64)>> = lists
            .iter()
            .enumerate()
            .map(|(v, us)| {
                us.iter()
                    .map(|&u| (u as usize, dist(cells[v], cells[u as usize])))
                    .collect()
            })
            .collect();
        let sight = Sight::from_seen(&free, &seen);
        Some(CornerGraph::Tabled {
            tables: Tables {
                ids: vertices.iter().map(|&(_, id)| id).collect(),
                paths: crate::search::graph::AllPairs::new(&adj),
                cells,
            },
            sight,
            siblings,
        })
    }

    /// Whether the corners' siblings are among the vertices: the graph then holds the
    /// taut ways with cell-centre bends, and a plan needs no local join.
    pub fn siblings(&self) -> bool {
        match self {
            CornerGraph::Tabled { siblings, .. } => *siblings,
            CornerGraph::Searched(c) => c.siblings,
        }
    }

    pub fn tabled(&self) -> Option<(&Tables, &Sight)> {
        match self {
            CornerGraph::Tabled { tables, sight, .. } => Some((tables, sight)),
            CornerGraph::Searched(_) => None,
        }
    }

    pub fn searched(&self) -> Option<&CornerSearch> {
        match self {
            CornerGraph::Searched(c) => Some(c),
            CornerGraph::Tabled { .. } => None,
        }
    }

    /// The free cells the graph was built over.
    pub fn free(&self) -> &FreeBits {
        match self {
            CornerGraph::Tabled { sight, .. } => &sight.free,
            CornerGraph::Searched(c) => &c.free,
        }
    }

    /// The corners among the vertices.
    pub fn corner_count(&self) -> usize {
        let (ids, n) = match self {
            CornerGraph::Tabled { tables, .. } => (&tables.ids, tables.cells.len()),
            CornerGraph::Searched(c) => (&c.ids, c.cells.len()),
        };
        n - ids.iter().filter(|&&i| i != NOT_A_NEURON).count()
    }
}

impl CornerSearch {
    /// The corner graph as adjacency from every vertex's list of the vertices it sees
    /// ([`other_vertex`]). `None` over [`MAX_CORNER_EDGES`] edges.
    pub(crate) fn new(
        free: &Grid,
        vertices: Vec<(Cell, usize)>,
        at: Vec<u32>,
        mut lists: Vec<Vec<u32>>,
        siblings: bool,
    ) -> Option<Self> {
        for l in &mut lists {
            l.sort_unstable();
        }
        let total: usize = lists.iter().map(Vec::len).sum();
        if total > MAX_CORNER_EDGES {
            return None;
        }
        let mut offsets = Vec::with_capacity(lists.len() + 1);
        offsets.push(0u32);
        let mut edges = Vec::with_capacity(total);
        for l in &lists {
            edges.extend_from_slice(l);
            offsets.push(edges.len() as u32);
        }
        Some(CornerSearch {
            cells: vertices.iter().map(|&(c, _)| c).collect(),
            ids: vertices.iter().map(|&(_, id)| id).collect(),
            at,
            offsets,
            edges,
            free: FreeBits::of(free),
            width: free.width(),
            height: free.height(),
            siblings,
        })
    }

    /// The vertices `p` sees, with their distances.
    pub fn visible(&self, p: Cell) -> Vec<(usize, f64)> {
        let mut out = Vec::new();
        let width = self.width;
        visible_from(
            p,
            width,
            self.height,
            |c| self.free.is_free(c),
            |c| {
                let v = self.at[c.1 * width + c.0];
                if v != u32::MAX {
                    out.push((v as usize, dist(p, c)));
                }
            },
        );
        out
    }

    pub(crate) fn neighbours(&self, v: usize) -> &[u32] {
        &self.edges[self.offsets[v] as usize..self.offsets[v + 1] as usize]
    }

    /// The vertices of the shortest way from the vertices `from_s` (with their distances
    /// from the start) to `g` through the vertices `to_g` sees (with their distances to
    /// it), by A* over the corner graph with the straight line to `g` as heuristic
    /// (consistent, so the first time the goal's bound is reached the way is optimal):
    /// the same optimum as the tables' routes over the same graph.
    pub fn route(&self, from_s: &[(usize, f64)], to_g: &[(usize, f64)], g: Cell) -> Result<Vec<usize>, PlanFailure> {
        let n = self.cells.len();
        let mut exit = vec![f64::INFINITY; n];
        for &(j, d) in to_g {
            exit[j] = d;
        }
        // the best way found so far: (length, the vertex it leaves the graph at)
        let mut best: Option<(f64, usize)> = None;
        let tree = shortest_paths(
            n,
            from_s.iter().copied(),
            |v| dist(self.cells[v], g),
            |v| {
                self.neighbours(v)
                    .iter()
                    .map(move |&u| (u as usize, dist(self.cells[v], self.cells[u as usize])))
            },
            |v, d, key, _| {
                // no way through a vertex is shorter than its key
                if best.is_some_and(|(b, _)| key >= b) {
                    return Visit::Stop;
                }
                let through = d + exit[v];
                if best.is_none_or(|(b, _)| through < b) {
                    best = Some((through, v));
                }
                Visit::Expand
            },
        );
        let (_, v) = best.filter(|(b, _)| b.is_finite()).ok_or(PlanFailure::NoPath)?;
        Ok(tree.path_to(v))
    }
}
