//! The planning index: what makes Algorithm 3 fast without changing its answer. It is
//! ours, owned apart from the learned set (by whoever plans: the simulator's robots, a
//! Python `FeatureMap`), and follows the set by its versions, so nothing in
//! [`FeatureSet`] is a cache.
//!
//! * `Tables`: the feature graph's all-pairs shortest ways.
//! * `Sight`: for every cell, the feature neurons it sees, and for a cell that sees
//!   none the first step toward the nearest cell that does.
//! * With [`FeatureParams::corners`], the corner graph (`CornerGraph`).
//!
//! Each part is built when [`PlanIndex::prepare`] asks or on its first use by a plan.
//! The rule for a world that changes: once the set's landscape has changed (its
//! landscape version is above 0), the sight rows and the corner graph are built only
//! when asked (a world that keeps changing would rebuild them after every change), and
//! plans that need the tables rebuild only those.
//!
//! [`FeatureParams::corners`]: crate::features::FeatureParams::corners

use std::sync::OnceLock;

use super::additions::corners::CornerGraph;
use crate::features::FeatureSet;
use crate::field::safety::free_grid;
use crate::field::Field;
use crate::grid::{Cell, FreeBits, Grid};
use crate::search::graph::AllPairs;
use crate::visibility::visible_from;

pub use crate::features::MAX_TABLE_NEURONS;

/// Above this many entries (2 bytes each, beside 4 bytes of offsets a cell) plans do
/// without the sight rows and walk sight lines to the neurons that might be seen.
pub const MAX_SIGHT_ENTRIES: usize = 1 << 24;

/// The feature graph's all-pairs shortest ways, over the live neurons in id order (in
/// the corner graph, over the neurons and the corners in Morton order).
#[derive(Debug, Clone)]
pub(crate) struct Tables {
    /// The feature id of every dense index ([`NOT_A_NEURON`] for a corner).
    pub ids: Vec<usize>,
    pub cells: Vec<Cell>,
    pub paths: AllPairs,
}

/// The id of a vertex of the planning graph that is a corner, not a feature neuron.
pub(crate) const NOT_A_NEURON: usize = usize::MAX;

impl Tables {
    /// Over the set's neurons; `None` above [`MAX_TABLE_NEURONS`].
    fn of(set: &FeatureSet) -> Option<Self> {
        let (live, _, paths) = set.all_pairs()?;
        Some(Tables {
            ids: live.iter().map(|&(id, _)| id).collect(),
            cells: live.iter().map(|&(_, c)| c).collect(),
            paths,
        })
    }
}

/// Which vertices every cell sees, as compressed rows: the cells of index
/// `k = j * width + i` own `neurons[offsets[k]..offsets[k + 1]]`, dense indices of
/// [`Tables`] in increasing order. Found by shadowcasting from each vertex (the same
/// test as a sight line, [`visible_from`]), so a plan's ends find their neurons by
/// reading a row instead of walking a sight line to every candidate.
/// With them, for every cell that sees no vertex, the first step of its shortest
/// 8-connected way to the nearest cell that does (an index into
/// [`crate::grid::NEIGHBORS8`], [`STAY`] where no such way exists), so that a plan's end
/// in a place the robots never saw into walks to the graph instead of searching.
#[derive(Debug, Clone)]
pub(crate) struct Sight {
    offsets: Vec<u32>,
    neurons: Vec<u16>,
    toward: Vec<u8>,
    /// The free cells (activity >= 0).
    pub free: FreeBits,
    width: usize,
}

/// No step: the cell sees a vertex, or no way leads to one.
const STAY: u8 = u8::MAX;

/// For every one of `cells` (index v), `keep(v, k)` of the index k of every cell it sees
/// (shadowcasting from it, in parallel), where that is not `None`.
pub(crate) fn views(free: &Grid, cells: &[Cell], keep: impl Fn(usize, u32) -> Option<u32> + Sync) -> Vec<Vec<u32>> {
    use rayon::prelude::*;
    let (width, height) = (free.width(), free.height());
    cells
        .par_iter()
        .enumerate()
        .map(|(v, &c)| {
            let mut out = Vec::new();
            visible_from(
                c,
                width,
                height,
                |q| !free.is_blocked(q),
                |q| out.extend(keep(v, (q.1 * width + q.0) as u32)),
            );
            out
        })
        .collect()
}

impl Sight {
    /// `None` when the rows would hold more than [`MAX_SIGHT_ENTRIES`] entries. `free`
    /// blocks the cells of negative activity.
    fn new(free: &Grid, cells: &[Cell]) -> Option<Self> {
        Self::seen(free, cells).map(|seen| Self::from_seen(free, &seen))
    }

    /// The cells (indices) each of `cells` sees, by shadowcasting; `None` when they are
    /// more than `u16` can number or hold more than [`MAX_SIGHT_ENTRIES`] entries.
    fn seen(free: &Grid, cells: &[Cell]) -> Option<Vec<Vec<u32>>> {
        if cells.len() > u16::MAX as usize {
            return None;
        }
        let seen = views(free, cells, |_, k| Some(k));
        let total: usize = seen.iter().map(Vec::len).sum();
        (total <= MAX_SIGHT_ENTRIES).then_some(seen)
    }

    /// The rows from what every vertex sees ([`Sight::seen`]), and the steps toward the
    /// cells whose rows are not empty.
    pub(crate) fn from_seen(free: &Grid, seen: &[Vec<u32>]) -> Self {
        use crate::grid::NEIGHBORS8;
        use rayon::prelude::*;
        let (width, height) = (free.width(), free.height());
        let total: usize = seen.iter().map(Vec::len).sum();
        let mut offsets = vec![0u32; width * height + 1];
        for v in seen {
            for &k in v {
                offsets[k as usize + 1] += 1;
            }
        }
        for k in 0..width * height {
            offsets[k + 1] += offsets[k];
        }
        let seers: Vec<Cell> = (0..width * height)
            .filter(|&k| offsets[k + 1] > offsets[k])
            .map(|k| (k % width, k / width))
            .collect();
        let d = crate::search::dijkstra::distances(free, &seers);
        let toward: Vec<u8> = (0..width * height)
            .into_par_iter()
            .map(|k| {
                if !(d[k].is_finite() && d[k] > 0.0) {
                    return STAY;
                }
                let c = (k % width, k / width);
                let n = crate::search::dijkstra::downhill(free, &d, c).expect("a finite distance has a way down");
                let step = ((n % width) as i64 - c.0 as i64, (n / width) as i64 - c.1 as i64);
                NEIGHBORS8.iter().position(|&m| m == step).expect("a move") as u8
            })
            .collect();
        let mut fill = offsets.clone();
        let mut neurons = vec![0u16; total];
        // vertex by vertex in increasing order, so every row comes out sorted
        for (v, ks) in seen.iter().enumerate() {
            for &k in ks {
                neurons[fill[k as usize] as usize] = v as u16;
                fill[k as usize] += 1;
            }
        }
        Self {
            offsets,
            neurons,
            toward,
            free: FreeBits::of(free),
            width,
        }
    }

    /// Whether the segment between the centres of `a` and `b` is clear: the same answer
    /// as [`crate::visibility::cells_see_each_other`] on the landscape the rows were
    /// built from.
    pub fn clear(&self, a: Cell, b: Cell) -> bool {
        self.free.clear(a, b)
    }

    /// The cells from `p` along the steps of `toward` to the nearest cell that sees a
    /// vertex (just `[p]` when `p` sees one or none can be reached).
    pub fn walk(&self, p: Cell) -> Vec<Cell> {
        let mut path = vec![p];
        let mut c = p;
        while let Some(&(dx, dy)) = crate::grid::NEIGHBORS8.get(self.toward[c.1 * self.width + c.0] as usize) {
            c = ((c.0 as i64 + dx) as usize, (c.1 as i64 + dy) as usize);
            path.push(c);
        }
        path
    }

    /// The vertices (dense indices) cell `c` sees, increasing.
    pub fn of(&self, c: Cell) -> &[u16] {
        let k = c.1 * self.width + c.0;
        &self.neurons[self.offsets[k] as usize..self.offsets[k + 1] as usize]
    }
}

/// The planning index of one feature set (see the module's documentation).
#[derive(Debug, Clone, Default)]
pub struct PlanIndex {
    /// The set's versions and corner switch the parts below were built for.
    built_for: Option<((u64, u64), bool)>,
    tables: OnceLock<Option<Tables>>,
    sight: OnceLock<Option<Sight>>,
    corners: OnceLock<Option<CornerGraph>>,
}

impl PlanIndex {
    pub fn new() -> Self {
        Self::default()
    }

    /// Drops the parts built for another state of `set` (its neurons, their connections,
    /// its landscape or its corner switch).
    pub fn follow(&mut self, set: &FeatureSet) {
        let now = (set.versions(), set.params().corners);
        let Some((then, corners)) = self.built_for else {
            self.built_for = Some(now);
            return;
        };
        if now.0 .0 != then.0 {
            self.tables = OnceLock::new();
            self.sight = OnceLock::new();
            self.corners = OnceLock::new();
        } else if now.0 .1 != then.1 {
            self.sight = OnceLock::new();
            self.corners = OnceLock::new();
        } else if now.1 != corners {
            self.corners = OnceLock::new();
        }
        self.built_for = Some(now);
    }

    /// Whether the index was last brought to this state of `set`.
    pub fn follows(&self, set: &FeatureSet) -> bool {
        self.built_for == Some((set.versions(), set.params().corners))
    }

    /// Builds what plans read now: the all-pairs tables and the cells' sight rows, or,
    /// with [`FeatureParams::corners`](crate::features::FeatureParams::corners), the
    /// corner graph, so that a caller can time it as preprocessing. Returns whether plans
    /// use the tables (they do up to [`MAX_TABLE_NEURONS`] neurons and with
    /// `connect_nearest` = 0) or the corner graph (tabled or searched per query).
    pub fn prepare(&mut self, set: &FeatureSet, field: &Field) -> bool {
        self.follow(set);
        if self.corner_graph(set, field, true).is_some() {
            return true;
        }
        let tables = set.params().connect_nearest == 0 && self.tables(set).is_some();
        if tables {
            self.sight(set, field, true);
        }
        tables
    }

    /// Whether plans route through the free space's corners too: asked for and built
    /// (by [`PlanIndex::prepare`] or by plans of a set whose landscape never changed).
    pub fn uses_corners(&self, set: &FeatureSet) -> bool {
        self.follows(set) && set.params().corners && self.corners.get().is_some_and(Option::is_some)
    }

    /// The corners in the planning graph beside the neurons (0 while plans use none).
    pub fn corner_count(&self, set: &FeatureSet) -> usize {
        match self.corners.get() {
            Some(Some(g)) if self.uses_corners(set) => g.corner_count(),
            _ => 0,
        }
    }

    /// Whether the set's landscape never changed: then plans build the parts they use.
    fn builds_on_use(set: &FeatureSet) -> bool {
        set.versions().1 == 0
    }

    /// The corner graph, if the set asks for it and it fits: built when `build` or, for a
    /// set whose landscape never changed, by the first plan that routes.
    pub(crate) fn corner_graph(&self, set: &FeatureSet, field: &Field, build: bool) -> Option<&CornerGraph> {
        let p = set.params();
        if !p.corners || p.connect_nearest != 0 {
            return None;
        }
        if !(build || Self::builds_on_use(set)) {
            return self.corners.get().and_then(Option::as_ref);
        }
        self.corners.get_or_init(|| CornerGraph::build(set, field)).as_ref()
    }

    /// Puts a corner graph in place, for tests of graphs too large to be searched small.
    #[cfg(test)]
    pub(crate) fn set_corner_graph(&mut self, g: CornerGraph) {
        self.corners = OnceLock::new();
        self.corners.set(Some(g)).expect("empty");
    }

    /// The corner graph if it is built already.
    pub(crate) fn built_corner_graph(&self) -> Option<&CornerGraph> {
        self.corners.get().and_then(Option::as_ref)
    }

    /// The sight rows over the tables' neurons: built when `build` (or, for a set whose
    /// landscape never changed, on first use), else only if already there. A plan asks
    /// only when it routes through the graph or joins a far end.
    pub(crate) fn sight(&self, set: &FeatureSet, field: &Field, build: bool) -> Option<&Sight> {
        if build || Self::builds_on_use(set) {
            let t = self.tables(set)?;
            self.sight
                .get_or_init(|| Sight::new(&free_grid(field)?, &t.cells))
                .as_ref()
        } else {
            self.built_sight()
        }
    }

    /// The sight rows if they are built already.
    pub(crate) fn built_sight(&self) -> Option<&Sight> {
        self.sight.get().and_then(Option::as_ref)
    }

    pub(crate) fn tables(&self, set: &FeatureSet) -> Option<&Tables> {
        self.tables.get_or_init(|| Tables::of(set)).as_ref()
    }
}
