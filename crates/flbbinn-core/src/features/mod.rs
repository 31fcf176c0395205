//! Feature learning, Algorithm 2 of Li & Yang (2024): the robots' poses are distilled
//! into a few feature neurons and a feature matrix `L(g, h)`.
//!
//! Learning is incremental: each cell a robot enters is offered with its heading
//! before and after ([`FeatureSet::offer`]); nothing rescans the grid per step except
//! the representation of the cells a change touches. All collision checks go through
//! [`crate::visibility::cells_see_each_other`] on the landscape the caller passes.

use std::collections::BTreeMap;

use crate::error::{check_range, Result};
use crate::field::Field;
use crate::grid::Cell;
use crate::search::MinItem;
use crate::visibility::{cells_see_each_other, visible_from};

/// Thresholds of the channels. Distances in cells, angles in radians.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FeatureParams {
    /// Turning-angle channel threshold Th_theta (the paper leaves it open; 30 degrees).
    pub th_theta_rad: f64,
    /// Euclidean distance channel Th1 (paper: 3).
    pub th1: f64,
    /// Secondary distance fusion Th2 (paper: 5).
    pub th2: f64,
    /// Neurons with more than this many connections take part in the fusion (paper: 3).
    pub fusion_degree: usize,
    /// Our addition: keep each robot's trajectory covered by a chain of feature neurons
    /// that see each other ([`FeatureSet::offer_from`]), and never fuse away a neuron
    /// whose neighbours would lose their connection. Without it the graph learned from
    /// turning points alone falls apart into pieces wherever two consecutive turns do
    /// not see each other.
    pub chain: bool,
    /// Our addition: an end of a plan that sees no feature neuron looks this far (cells)
    /// for a way through non-negative cells to one that does ([`FeatureSet::plan`]);
    /// 0 keeps the paper's rule (such a plan fails and the robot falls back to BINN).
    pub join_radius: usize,
    /// Our addition: a plan's ends join only the `connect_nearest` nearest feature
    /// neurons they see (0, the default, is the paper's rule: every one they see).
    /// Fewer sight lines to walk, at some cost to the length of the plan.
    pub connect_nearest: usize,
    /// Our addition: plans also route through the convex corners of the free space
    /// (every free cell with a blocked diagonal neighbour whose two orthogonal
    /// neighbours between are free: where a taut way bends), joined to every corner and
    /// neuron they see. With them no plan is longer than the 8-connected optimum through
    /// the same cells (property-tested, not proven). Off by default (the paper plans over
    /// the learned neurons alone). Up to [`MAX_TABLE_NEURONS`] neurons and corners
    /// together, with sight rows up to [`MAX_SIGHT_ENTRIES`], plans read all-pairs tables;
    /// beyond, they search the corner graph per query (up to [`MAX_CORNER_EDGES`]
    /// edges); beyond that, and with `connect_nearest` > 0, plans use the neurons alone.
    pub corners: bool,
}

impl Default for FeatureParams {
    fn default() -> Self {
        Self {
            th_theta_rad: std::f64::consts::PI / 6.0,
            th1: 3.0,
            th2: 5.0,
            fusion_degree: 3,
            chain: true,
            join_radius: 60,
            connect_nearest: 0,
            corners: false,
        }
    }
}

impl FeatureParams {
    pub fn validate(&self) -> Result<()> {
        check_range("th_theta_rad", self.th_theta_rad, 0.0, std::f64::consts::PI)?;
        check_range("th1", self.th1, 0.0, 1e9)?;
        check_range("th2", self.th2, 0.0, 1e9)?;
        Ok(())
    }
}

/// What an offered pose did to the set.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct OfferOutcome {
    pub candidate: bool,
    pub added: bool,
    pub replaced: bool,
    pub removed: usize,
}

/// What [`FeatureSet::world_changed`] did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct WorldUpdate {
    /// Feature neurons removed because their activity turned negative.
    pub removed: usize,
    pub edges_removed: usize,
    pub edges_added: usize,
    /// Cells whose representative changed (or that lost or gained one).
    pub representation_changed: usize,
}

const NONE: u32 = u32::MAX;

/// How far (cells) a chain bridge may stray outside the box of the cells it joins.
pub const BRIDGE_MARGIN: usize = 8;

/// How many of the next vertices of a plan string pulling tries to reach from each
/// kept one.
pub const PULL_AHEAD: usize = 32;

/// The landscape every feature check reads: the steady state of equation (7) with the
/// obstacles as its only inputs (no target). Free space away from obstacles reads
/// exactly 0 (collision-free), and the negative ring around obstacles is set by sigma
/// and beta alone, so the learned set does not depend on where the targets were and
/// can be reused for new ones. (The sign of a target field near a wall depends on how
/// much excitation reaches it, SPEC section 4.)
pub fn safety_field(grid: &crate::grid::Grid, params: crate::field::FieldParams) -> Result<Field> {
    let mut f = Field::new(grid, params)?;
    f.solve_steady(1e-12, 10_000)?;
    Ok(f)
}

/// The learned feature neurons, their connections and the cells they represent.
#[derive(Debug)]
pub struct FeatureSet {
    params: FeatureParams,
    width: usize,
    height: usize,
    /// Feature neurons by id; removed ones leave `None` so ids stay stable.
    slots: Vec<Option<Cell>>,
    /// Sparse symmetric feature matrix: `adj[g][h] = |N_g - N_h|` when connected.
    adj: Vec<BTreeMap<usize, f64>>,
    /// Representing feature neuron of every cell (`NONE` when unrepresented).
    rep: Vec<u32>,
    /// Cells each feature neuron has represented (indices; entries whose `rep` moved on
    /// since are stale and filtered out when read), so no change scans the grid for them.
    members: Vec<Vec<u32>>,
    /// Per robot: the feature neuron its trajectory last connected to, and the last cell
    /// since that still saw it (the chain of [`FeatureSet::offer_from`]).
    chains: Vec<(Option<usize>, Option<Cell>)>,
    represented: usize,
    /// Cached count of non-negative cells of the landscape (static landscapes; call
    /// [`FeatureSet::landscape_changed`] when it changes).
    free: std::sync::atomic::AtomicUsize,
    /// Shortest ways between all feature neurons, built on the first plan after the
    /// set last changed (see [`FeatureSet::prepare_planning`]).
    tables: std::sync::OnceLock<Option<Tables>>,
    /// For every cell, the feature neurons it sees (see [`Sight`]), built by
    /// [`FeatureSet::prepare_planning`] or by a plan of a static set once
    /// [`SIGHT_AFTER_PLANS`] plans over the same neurons asked for them.
    sight: std::sync::OnceLock<Option<Sight>>,
    /// With [`FeatureParams::corners`]: the tables and sight rows over the feature
    /// neurons and the free space's convex corners together (built by
    /// [`FeatureSet::prepare_planning`] or, while the landscape never changed, by the
    /// first plan that routes).
    completed: std::sync::OnceLock<Option<Completed>>,
    /// Whether plans build [`Sight`] themselves: true until the landscape first changes
    /// (a world that keeps changing would rebuild it after every change).
    sight_auto: bool,
    /// Plans since the neurons last changed (learning that plans between offers would
    /// otherwise rebuild the sight rows for a plan or two each time).
    plans: std::sync::atomic::AtomicUsize,
    /// Counts additions and landscape changes: between two, a neuron the fusion found
    /// not replaceable stays so (removals only take seers away), and `kept[h]` holds
    /// the count at which neuron `h` was last found so.
    epoch: u64,
    kept: Vec<u64>,
}

/// The feature graph's all-pairs shortest ways, over the live neurons in id order (in
/// [`Completed`], over the neurons and the corners in Morton order).
#[derive(Debug, Clone)]
struct Tables {
    /// The feature id of every dense index ([`NOT_A_NEURON`] for a corner).
    ids: Vec<usize>,
    /// The dense index of every neuron id (`usize::MAX` for removed ones).
    dense: Vec<usize>,
    cells: Vec<Cell>,
    paths: crate::search::graph::AllPairs,
}

/// Which feature neurons every cell sees, as compressed rows: the cells of index
/// `k = j * width + i` own `neurons[offsets[k]..offsets[k + 1]]`, dense indices of
/// [`Tables`] in increasing order. Found by shadowcasting from each neuron (the same
/// test as a sight line, [`visible_from`]), so a plan's ends find their neurons by
/// reading a row instead of walking a sight line to every candidate.
/// With them, for every cell that sees no neuron, the first step of its shortest
/// 8-connected way to the nearest cell that does (an index into
/// [`crate::grid::NEIGHBORS8`], [`STAY`] where no such way exists), so that a plan's end
/// in a place the robots never saw into walks to the graph instead of searching.
#[derive(Debug, Clone)]
struct Sight {
    offsets: Vec<u32>,
    neurons: Vec<u16>,
    toward: Vec<u8>,
    /// The free cells (activity >= 0) as bits, row-major: a sight line between two
    /// cells reads 1/64 of the memory the landscape's activities take (a plan's first
    /// sight lines are mostly cache misses otherwise).
    free: Vec<u64>,
}

/// The planning graph of [`FeatureParams::corners`]: the live feature neurons and the
/// convex corners of the free space, in Morton order of their cells (the vertices a
/// cell sees are then near each other in the tables' rows, which a query reads), every
/// two that see each other joined by their distance, with the sight rows over all of
/// them.
#[derive(Debug, Clone)]
enum Completed {
    /// Up to [`MAX_TABLE_NEURONS`] vertices with rows up to [`MAX_SIGHT_ENTRIES`].
    Tabled { tables: Tables, sight: Sight },
    /// Larger: searched per query.
    Searched(CornerSearch),
}

impl Completed {
    fn tabled(&self) -> Option<(&Tables, &Sight)> {
        match self {
            Completed::Tabled { tables, sight } => Some((tables, sight)),
            Completed::Searched(_) => None,
        }
    }

    fn searched(&self) -> Option<&CornerSearch> {
        match self {
            Completed::Searched(c) => Some(c),
            Completed::Tabled { .. } => None,
        }
    }
}

/// For every one of `cells` (index v), `keep(v, k)` of the index k of every cell it sees
/// (shadowcasting from it, in parallel), where that is not `None`.
fn views(free: &crate::grid::Grid, cells: &[Cell], keep: impl Fn(usize, u32) -> Option<u32> + Sync) -> Vec<Vec<u32>> {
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

/// The vertex at cell index `k` (`at`: a vertex per cell, `u32::MAX` where none) when it
/// is another than `v`: an edge of `v` in the corner graph.
fn other_vertex(at: &[u32], v: usize, k: u32) -> Option<u32> {
    Some(at[k as usize]).filter(|&u| u != u32::MAX && u as usize != v)
}

/// The free cells of `free` as bits, row-major.
fn free_bits(free: &crate::grid::Grid) -> Vec<u64> {
    let mut bits = vec![0u64; free.len().div_ceil(64)];
    for (k, word) in bits.iter_mut().enumerate() {
        for b in 0..64.min(free.len() - 64 * k) {
            if !free.is_blocked(free.cell_of(64 * k + b)) {
                *word |= 1 << b;
            }
        }
    }
    bits
}

fn bit(bits: &[u64], k: usize) -> bool {
    bits[k / 64] >> (k % 64) & 1 == 1
}

/// [`crate::visibility::centres_clear`] over free cells kept as bits.
fn bits_clear(bits: &[u64], width: usize, a: Cell, b: Cell) -> bool {
    crate::visibility::centres_clear(a, b, |c| bit(bits, c.1 * width + c.0))
}

/// The corner graph when it is too large for all-pairs tables or sight rows (more than
/// [`MAX_TABLE_NEURONS`] vertices, or rows over [`MAX_SIGHT_ENTRIES`]): the same
/// vertices and edges as compressed adjacency, searched per query
/// ([`FeatureSet::route_by_corner_search`]); a query finds the vertices its ends see by
/// shadowcasting from them.
#[derive(Debug, Clone)]
struct CornerSearch {
    cells: Vec<Cell>,
    /// The feature id of every vertex ([`NOT_A_NEURON`] for a corner).
    ids: Vec<usize>,
    /// The vertex at every cell (`u32::MAX` where none).
    at: Vec<u32>,
    offsets: Vec<u32>,
    edges: Vec<u32>,
    free: Vec<u64>,
}

/// Above this many edges (4 bytes each) the corner graph is not built and plans use the
/// neurons alone.
pub const MAX_CORNER_EDGES: usize = 1 << 26;

impl CornerSearch {
    /// The vertices `p` sees, with their distances.
    fn visible(&self, width: usize, height: usize, p: Cell) -> Vec<(usize, f64)> {
        let mut out = Vec::new();
        visible_from(
            p,
            width,
            height,
            |c| bit(&self.free, c.1 * width + c.0),
            |c| {
                let v = self.at[c.1 * width + c.0];
                if v != u32::MAX {
                    out.push((v as usize, dist(p, c)));
                }
            },
        );
        out
    }

    fn neighbours(&self, v: usize) -> &[u32] {
        &self.edges[self.offsets[v] as usize..self.offsets[v + 1] as usize]
    }
}

/// The id of a vertex of [`Completed`] that is a corner, not a feature neuron.
const NOT_A_NEURON: usize = usize::MAX;

/// The Morton (Z-order) code of a cell: its coordinates' bits interleaved.
fn morton(c: Cell) -> u64 {
    let spread = |v: usize| {
        let mut x = v as u64 & 0xffff_ffff;
        x = (x | (x << 16)) & 0x0000_ffff_0000_ffff;
        x = (x | (x << 8)) & 0x00ff_00ff_00ff_00ff;
        x = (x | (x << 4)) & 0x0f0f_0f0f_0f0f_0f0f;
        x = (x | (x << 2)) & 0x3333_3333_3333_3333;
        (x | (x << 1)) & 0x5555_5555_5555_5555
    };
    spread(c.0) | (spread(c.1) << 1)
}

/// No step: the cell sees a neuron, or no way leads to one.
const STAY: u8 = u8::MAX;

impl Sight {
    /// `None` when the rows would hold more than [`MAX_SIGHT_ENTRIES`] entries. `free`
    /// blocks the cells of negative activity.
    fn new(free: &crate::grid::Grid, cells: &[Cell]) -> Option<Self> {
        Self::seen(free, cells).map(|seen| Self::from_seen(free, &seen))
    }

    /// The cells (indices) each of `cells` sees, by shadowcasting; `None` when they are
    /// more than `u16` can number or hold more than [`MAX_SIGHT_ENTRIES`] entries.
    fn seen(free: &crate::grid::Grid, cells: &[Cell]) -> Option<Vec<Vec<u32>>> {
        if cells.len() > u16::MAX as usize {
            return None;
        }
        let seen = views(free, cells, |_, k| Some(k));
        let total: usize = seen.iter().map(Vec::len).sum();
        (total <= MAX_SIGHT_ENTRIES).then_some(seen)
    }

    /// The rows from what every vertex sees ([`Sight::seen`]), and the steps toward the
    /// cells whose rows are not empty.
    fn from_seen(free: &crate::grid::Grid, seen: &[Vec<u32>]) -> Self {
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
        // neuron by neuron in increasing order, so every row comes out sorted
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
            free: free_bits(free),
        }
    }

    /// Whether the segment between the centres of `a` and `b` is clear: the same answer
    /// as [`cells_see_each_other`] on the landscape the rows were built from.
    fn clear(&self, width: usize, a: Cell, b: Cell) -> bool {
        bits_clear(&self.free, width, a, b)
    }

    /// The cells from `p` along the steps of `toward` to the nearest cell that sees a
    /// neuron (just `[p]` when `p` sees one or none can be reached).
    fn walk(&self, width: usize, p: Cell) -> Vec<Cell> {
        let mut path = vec![p];
        let mut c = p;
        while let Some(&(dx, dy)) = crate::grid::NEIGHBORS8.get(self.toward[c.1 * width + c.0] as usize) {
            c = ((c.0 as i64 + dx) as usize, (c.1 as i64 + dy) as usize);
            path.push(c);
        }
        path
    }

    /// The neurons (dense indices) cell `k` sees, increasing.
    fn of(&self, k: usize) -> &[u16] {
        &self.neurons[self.offsets[k] as usize..self.offsets[k + 1] as usize]
    }
}

/// A static set's plans build the sight rows themselves once this many plans over the
/// same neurons asked for them.
pub const SIGHT_AFTER_PLANS: usize = 4;

/// Above this many entries (2 bytes each, beside 4 bytes of offsets a cell) plans do
/// without [`Sight`] and walk sight lines to the neurons that might be seen.
pub const MAX_SIGHT_ENTRIES: usize = 1 << 24;

/// Above this many feature neurons plans search the graph each time instead of keeping
/// all-pairs tables (n^2 entries of 12 bytes: 50 MB at 2048).
pub const MAX_TABLE_NEURONS: usize = 2048;

/// Rounds of [`FeatureSet::bridge_detours`] at most.
pub const BRIDGE_ROUNDS: usize = 8;

fn dist(a: Cell, b: Cell) -> f64 {
    ((a.0 as f64 - b.0 as f64).powi(2) + (a.1 as f64 - b.1 as f64).powi(2)).sqrt()
}

/// String pulling of a chain of cells whose neighbours see each other: from each kept
/// cell, the farthest later one it sees. Never longer than the chain.
fn pull(field: &Field, path: &[Cell]) -> Vec<Cell> {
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

/// |a - b| wrapped to [0, pi].
pub fn turning_angle(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(2.0 * std::f64::consts::PI);
    d.min(2.0 * std::f64::consts::PI - d)
}

impl FeatureSet {
    pub fn new(width: usize, height: usize, params: FeatureParams) -> Result<Self> {
        params.validate()?;
        Ok(Self {
            params,
            width,
            height,
            slots: Vec::new(),
            adj: Vec::new(),
            rep: vec![NONE; width * height],
            members: Vec::new(),
            chains: Vec::new(),
            represented: 0,
            free: std::sync::atomic::AtomicUsize::new(usize::MAX),
            tables: std::sync::OnceLock::new(),
            sight: std::sync::OnceLock::new(),
            completed: std::sync::OnceLock::new(),
            sight_auto: true,
            plans: std::sync::atomic::AtomicUsize::new(0),
            epoch: 1,
            kept: Vec::new(),
        })
    }

    /// Builds the all-pairs tables and the cells' sight rows that plans read (done by
    /// the first plan of a static set otherwise; after a change of the landscape only
    /// here), so that a caller can time it as preprocessing. Returns whether plans use
    /// the tables (they do up to [`MAX_TABLE_NEURONS`] neurons and with
    /// `connect_nearest` = 0) or, with [`FeatureParams::corners`], the corner graph
    /// (tabled or searched per query, see [`FeatureSet::plans_use_corners`]).
    pub fn prepare_planning(&self, field: &Field) -> bool {
        if self.completed(field, true).is_some() {
            return true;
        }
        let tables = self.params.connect_nearest == 0 && self.tables().is_some();
        if tables {
            self.sight_rows(field, true);
        }
        tables
    }

    /// Whether plans route through the free space's corners too: asked for (see
    /// [`FeatureParams::corners`]) and built, by [`FeatureSet::prepare_planning`] or by
    /// plans of a static set.
    pub fn plans_use_corners(&self) -> bool {
        self.completed.get().is_some_and(Option::is_some)
    }

    /// The corners in the planning graph beside the neurons (0 while plans use none).
    pub fn corner_count(&self) -> usize {
        let (ids, n) = match self.completed.get() {
            Some(Some(Completed::Tabled { tables, .. })) => (&tables.ids, tables.cells.len()),
            Some(Some(Completed::Searched(c))) => (&c.ids, c.cells.len()),
            _ => return 0,
        };
        n - ids.iter().filter(|&&i| i != NOT_A_NEURON).count()
    }

    /// The planning graph over the neurons and the corners, if [`FeatureParams::corners`]
    /// asks for it and it fits: built when `build` or, for a set whose landscape never
    /// changed, by the first plan that routes (a caller who asked for corners wants them
    /// from the first plan on; a world that keeps changing builds it only when asked).
    fn completed(&self, field: &Field, build: bool) -> Option<&Completed> {
        if !self.params.corners || self.params.connect_nearest != 0 {
            return None;
        }
        if !(build || self.sight_auto) {
            return self.completed.get().and_then(Option::as_ref);
        }
        self.completed.get_or_init(|| self.build_completed(field)).as_ref()
    }

    fn build_completed(&self, field: &Field) -> Option<Completed> {
        let (w, h) = (self.width, self.height);
        let (free, _) = self.window(field, (0, 0), (w - 1, h - 1))?;
        // (cell, feature id) of every vertex: the neurons, then the corners
        let mut vertices: Vec<(Cell, usize)> = self.neurons().into_iter().map(|(id, c)| (c, id)).collect();
        let mut taken = vec![false; w * h];
        for &(c, _) in &vertices {
            taken[c.1 * w + c.0] = true;
        }
        let open = |x: i64, y: i64| x >= 0 && y >= 0 && x < w as i64 && y < h as i64 && !free.is_blocked_i(x, y);
        for (k, &taken) in taken.iter().enumerate() {
            let (x, y) = ((k % w) as i64, (k / w) as i64);
            if taken || !open(x, y) {
                continue;
            }
            // a blocked diagonal neighbour (on the map) whose two orthogonal neighbours are free
            let corner = [(1, 1), (1, -1), (-1, 1), (-1, -1)].iter().any(|&(dx, dy)| {
                free.contains(x + dx, y + dy) && !open(x + dx, y + dy) && open(x + dx, y) && open(x, y + dy)
            });
            if corner {
                vertices.push(((x as usize, y as usize), NOT_A_NEURON));
            }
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
        let seen = (cells.len() <= MAX_TABLE_NEURONS).then(|| views(&free, &cells, |_, k| Some(k)));
        let lists: Vec<Vec<u32>> = match &seen {
            Some(seen) => seen
                .iter()
                .enumerate()
                .map(|(v, ks)| ks.iter().filter_map(|&k| other_vertex(&at, v, k)).collect())
                .collect(),
            None => views(&free, &cells, |v, k| other_vertex(&at, v, k)),
        };
        let Some(seen) = seen.filter(|s| s.iter().map(Vec::len).sum::<usize>() <= MAX_SIGHT_ENTRIES) else {
            return Self::corner_search(&free, vertices, at, lists).map(Completed::Searched);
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
        let mut dense = vec![usize::MAX; self.slots.len()];
        for (v, &(_, id)) in vertices.iter().enumerate() {
            if id != NOT_A_NEURON {
                dense[id] = v;
            }
        }
        let sight = Sight::from_seen(&free, &seen);
        Some(Completed::Tabled {
            tables: Tables {
                ids: vertices.iter().map(|&(_, id)| id).collect(),
                dense,
                paths: crate::search::graph::AllPairs::new(&adj),
                cells,
            },
            sight,
        })
    }

    /// The corner graph as adjacency (see [`CornerSearch`]) from every vertex's list of
    /// the vertices it sees ([`other_vertex`]). `None` over [`MAX_CORNER_EDGES`] edges.
    fn corner_search(
        free: &crate::grid::Grid,
        vertices: Vec<(Cell, usize)>,
        at: Vec<u32>,
        mut lists: Vec<Vec<u32>>,
    ) -> Option<CornerSearch> {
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
            free: free_bits(free),
        })
    }

    /// The sight rows over the tables' neurons: built now when `build` (or, for a set
    /// whose landscape never changed, once [`SIGHT_AFTER_PLANS`] plans over the same
    /// neurons asked for them), else only if already there. A plan asks only when it
    /// routes through the graph or joins a far end.
    fn sight_rows(&self, field: &Field, build: bool) -> Option<&Sight> {
        let plans = self.plans.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        if build || (self.sight_auto && plans >= SIGHT_AFTER_PLANS) {
            let t = self.tables()?;
            self.sight
                .get_or_init(|| {
                    let (free, _) = self.window(field, (0, 0), (self.width - 1, self.height - 1))?;
                    Sight::new(&free, &t.cells)
                })
                .as_ref()
        } else {
            self.sight.get().and_then(Option::as_ref)
        }
    }

    fn tables(&self) -> Option<&Tables> {
        self.tables
            .get_or_init(|| {
                let live = self.neurons();
                if live.len() > MAX_TABLE_NEURONS {
                    return None;
                }
                let mut dense = vec![usize::MAX; self.slots.len()];
                for (v, &(id, _)) in live.iter().enumerate() {
                    dense[id] = v;
                }
                let adj: Vec<Vec<(usize, f64)>> = live
                    .iter()
                    .map(|&(id, _)| self.adj[id].iter().map(|(&h, &d)| (dense[h], d)).collect())
                    .collect();
                Some(Tables {
                    ids: live.iter().map(|&(id, _)| id).collect(),
                    dense,
                    cells: live.iter().map(|&(_, c)| c).collect(),
                    paths: crate::search::graph::AllPairs::new(&adj),
                })
            })
            .as_ref()
    }

    /// Drops the planning tables after a change of the neurons or their connections.
    fn graph_changed(&mut self) {
        self.tables = std::sync::OnceLock::new();
        self.sight = std::sync::OnceLock::new();
        self.completed = std::sync::OnceLock::new();
        self.plans.store(0, std::sync::atomic::Ordering::Relaxed);
    }

    pub fn params(&self) -> &FeatureParams {
        &self.params
    }

    /// Switches [`FeatureParams::corners`] (the learned set stays as it is).
    pub fn set_corners(&mut self, on: bool) {
        if self.params.corners != on {
            self.params.corners = on;
            self.completed = std::sync::OnceLock::new();
        }
    }

    /// Live feature neurons as (id, cell), in id order.
    pub fn neurons(&self) -> Vec<(usize, Cell)> {
        self.slots
            .iter()
            .enumerate()
            .filter_map(|(i, s)| s.map(|c| (i, c)))
            .collect()
    }

    pub fn len(&self) -> usize {
        self.slots.iter().filter(|s| s.is_some()).count()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    pub fn cell(&self, id: usize) -> Option<Cell> {
        self.slots.get(id).copied().flatten()
    }

    /// Connections of a feature neuron: (other id, distance in cells).
    pub fn edges(&self, id: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        self.adj
            .get(id)
            .into_iter()
            .flat_map(|m| m.iter().map(|(&h, &d)| (h, d)))
    }

    /// The feature matrix as a dense row-major `n x n` array over the live neurons in id
    /// order: `L(g, h)` is their distance when connected, else 0.
    pub fn matrix(&self) -> (Vec<usize>, Vec<f64>) {
        let ids: Vec<usize> = self.neurons().into_iter().map(|(i, _)| i).collect();
        let pos: BTreeMap<usize, usize> = ids.iter().enumerate().map(|(k, &i)| (i, k)).collect();
        let n = ids.len();
        let mut m = vec![0.0; n * n];
        for (g, &i) in ids.iter().enumerate() {
            for (h, d) in self.edges(i) {
                m[g * n + pos[&h]] = d;
            }
        }
        (ids, m)
    }

    /// The feature neuron representing a cell, if any.
    pub fn representative(&self, c: Cell) -> Option<usize> {
        let r = self.rep[c.1 * self.width + c.0];
        (r != NONE).then_some(r as usize)
    }

    /// Cells represented by a feature neuron, in row-major order from the bottom row.
    pub fn represented_by(&self, id: usize) -> Vec<Cell> {
        self.member_indices(id)
            .into_iter()
            .map(|k| (k as usize % self.width, k as usize / self.width))
            .collect()
    }

    fn member_indices(&self, id: usize) -> Vec<u32> {
        let Some(list) = self.members.get(id) else {
            return Vec::new();
        };
        let mut v: Vec<u32> = list
            .iter()
            .copied()
            .filter(|&k| self.rep[k as usize] == id as u32)
            .collect();
        v.sort_unstable();
        v.dedup();
        v
    }

    /// R_rep = represented / neurons with activity >= 0 in `field`.
    pub fn representativeness(&self, field: &Field) -> f64 {
        use std::sync::atomic::Ordering::Relaxed;
        let free = match self.free.load(Relaxed) {
            usize::MAX => {
                let n = (0..self.rep.len())
                    .filter(|&k| field.activity((k % self.width, k / self.width)) >= 0.0)
                    .count();
                self.free.store(n, Relaxed);
                n
            }
            n => n,
        };
        if free == 0 {
            return 0.0;
        }
        self.represented as f64 / free as f64
    }

    /// Forgets what was cached about the landscape (for when it changes).
    pub fn landscape_changed(&mut self) {
        self.epoch += 1;
        self.sight = std::sync::OnceLock::new();
        self.completed = std::sync::OnceLock::new();
        self.sight_auto = false;
        self.free.store(usize::MAX, std::sync::atomic::Ordering::Relaxed);
    }

    pub fn width(&self) -> usize {
        self.width
    }
    pub fn height(&self) -> usize {
        self.height
    }

    fn all_represented(&self, field: &Field) -> bool {
        self.representativeness(field) >= 1.0
    }

    /// A feature set made of the given neurons, in order, without running the channels
    /// (for loading a saved or edited feature map): the feature matrix and the
    /// representation are rebuilt against `field`. Cells off the map or with negative
    /// activity are refused with their index.
    pub fn from_neurons(
        width: usize,
        height: usize,
        params: FeatureParams,
        field: &Field,
        cells: &[Cell],
    ) -> Result<Self> {
        let mut set = Self::new(width, height, params)?;
        for (k, &c) in cells.iter().enumerate() {
            if c.0 >= width || c.1 >= height {
                return Err(crate::Error::OutOfBounds {
                    what: format!("feature neuron {k}"),
                    x: c.0 as i64,
                    y: c.1 as i64,
                    width,
                    height,
                });
            }
            if field.activity(c) < 0.0 {
                return Err(crate::Error::Occupied {
                    what: format!("feature neuron {k}"),
                    x: c.0,
                    y: c.1,
                });
            }
            set.add(field, c);
        }
        Ok(set)
    }

    /// Offers the cell a robot has just entered, with its heading on the step into it
    /// (`theta_prev`) and on the step out of it (`theta_cur`). Runs the channels of
    /// Algorithm 2 against the landscape `field`.
    pub fn offer(&mut self, field: &Field, cell: Cell, theta_prev: f64, theta_cur: f64) -> OfferOutcome {
        let mut out = OfferOutcome::default();
        // turning-angle channel
        if turning_angle(theta_cur, theta_prev) <= self.params.th_theta_rad || field.activity(cell) < 0.0 {
            return out;
        }
        out.candidate = true;
        if !self.all_represented(field) {
            // Euclidean distance channel
            if self.neurons().iter().all(|&(_, c)| dist(c, cell) > self.params.th1) {
                self.add(field, cell);
                out.added = true;
            }
        } else {
            out.replaced = self.optimise(field, cell);
        }
        // neural activity channel
        out.removed += self.drop_negative(field);
        // CheckNeighbor and the secondary distance fusion
        out.removed += self.fuse(field);
        out
    }

    /// [`FeatureSet::offer`] for the pose of robot `robot`, plus the chain: when the
    /// robot's cell no longer sees the feature neuron its trajectory last connected to,
    /// the last cell that did becomes a feature neuron (unless one lies within Th1 of it,
    /// which then takes its place if it sees the cell), so consecutive stretches of a
    /// trajectory stay joined in the feature graph. Across negative cells (a BINN path
    /// through the safety ring) the chain holds only if the cells on either side see
    /// each other.
    pub fn offer_from(
        &mut self,
        field: &Field,
        robot: usize,
        cell: Cell,
        theta_prev: f64,
        theta_cur: f64,
    ) -> OfferOutcome {
        let mut out = self.offer(field, cell, theta_prev, theta_cur);
        if !self.params.chain {
            return out;
        }
        if self.chains.len() <= robot {
            self.chains.resize(robot + 1, (None, None));
        }
        if field.activity(cell) < 0.0 {
            // a stretch through the safety ring: the chain waits for the robot to come out
            return out;
        }
        let live = |s: &Self, id: Option<usize>| id.filter(|&i| s.slots.get(i).copied().flatten().is_some());
        let anchor = live(self, self.chains[robot].0);
        let Some(a) = anchor else {
            // start a chain at the neuron this cell sees nearest
            self.chains[robot] = (self.representative(cell), Some(cell));
            return out;
        };
        let ac = self.slots[a].expect("live anchor");
        if cells_see_each_other(field, ac, cell) {
            self.chains[robot].1 = Some(cell);
            return out;
        }
        let Some(p) = self.chains[robot].1.filter(|&p| cells_see_each_other(field, p, cell)) else {
            // The robot crossed negative cells since the last cell that saw the anchor (a
            // BINN step cuts through the safety ring): bridge the two through
            // non-negative cells, so the stretches stay joined by clear segments.
            let bridged = self.chains[robot].1.and_then(|last| self.bridge(field, a, last, cell));
            if bridged.is_some() {
                out.added = true;
            }
            // nothing joins the anchor to this cell otherwise: the chain starts again here
            self.chains[robot] = (bridged.or_else(|| self.representative(cell)), Some(cell));
            return out;
        };
        let near = self
            .neurons()
            .into_iter()
            .filter(|&(_, c)| dist(c, p) <= self.params.th1)
            .min_by(|x, y| dist(x.1, p).total_cmp(&dist(y.1, p)).then(x.0.cmp(&y.0)));
        let next = match near {
            Some((i, c)) => cells_see_each_other(field, c, cell).then_some(i),
            None => {
                out.added = true;
                Some(self.add(field, p))
            }
        };
        self.chains[robot] = (next.or_else(|| self.representative(cell)), Some(cell));
        out
    }

    /// The landscape changed inside the box `lo..=hi` (an obstacle appeared, moved or
    /// went): the channels keep the set valid without a rebuild. Feature neurons now
    /// negative go (neural activity channel, their cells handed on as on any removal);
    /// the connection of every pair whose segment can touch the box is checked again
    /// (edges that now cross negative cells leave L, pairs that see each other again
    /// join it); and every cell whose view of its representative, or of a nearer
    /// feature neuron, can cross the box gets the nearest neuron it sees. Segments
    /// whose bounding box misses the box are unaffected and are not looked at.
    pub fn world_changed(&mut self, field: &Field, lo: Cell, hi: Cell) -> WorldUpdate {
        use rayon::prelude::*;
        self.landscape_changed();
        let meets = |a: Cell, b: Cell| {
            a.0.min(b.0) <= hi.0 && a.0.max(b.0) >= lo.0 && a.1.min(b.1) <= hi.1 && a.1.max(b.1) >= lo.1
        };
        let mut up = WorldUpdate {
            removed: self.drop_negative(field),
            ..Default::default()
        };
        let live = self.neurons();
        for (x, &(a, ca)) in live.iter().enumerate() {
            for &(b, cb) in &live[x + 1..] {
                if !meets(ca, cb) {
                    continue;
                }
                let sees = cells_see_each_other(field, ca, cb);
                if sees && !self.adj[a].contains_key(&b) {
                    let d = dist(ca, cb);
                    self.adj[a].insert(b, d);
                    self.adj[b].insert(a, d);
                    up.edges_added += 1;
                } else if !sees && self.adj[a].remove(&b).is_some() {
                    self.adj[b].remove(&a);
                    up.edges_removed += 1;
                }
            }
        }
        if up.edges_added + up.edges_removed > 0 {
            self.graph_changed();
        }
        let (w, slots, rep) = (self.width, &self.slots, &self.rep);
        let changes: Vec<(u32, u32)> = (0..self.rep.len())
            .into_par_iter()
            .filter_map(|k| {
                let c = (k % w, k / w);
                let old = rep[k];
                let cur = (old != NONE).then(|| slots[old as usize].expect("live representative"));
                if field.activity(c) < 0.0 {
                    return (old != NONE).then_some((k as u32, NONE));
                }
                let d_cur = cur.map_or(f64::INFINITY, |f| dist(c, f));
                // nearer neurons whose view may have opened, nearest first
                let mut cands: Vec<(f64, usize, Cell)> = live
                    .iter()
                    .filter(|&&(i, f)| i as u32 != old && dist(c, f) < d_cur && meets(c, f))
                    .map(|&(i, f)| (dist(c, f), i, f))
                    .collect();
                cands.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                if let Some(&(_, i, _)) = cands.iter().find(|&&(_, _, f)| cells_see_each_other(field, c, f)) {
                    return Some((k as u32, i as u32));
                }
                match cur {
                    Some(f) if !meets(c, f) || cells_see_each_other(field, c, f) => None,
                    None => None,
                    Some(_) => {
                        // the view of the representative closed: the next nearest it sees
                        let mut rest: Vec<(f64, usize, Cell)> = live
                            .iter()
                            .filter(|&&(i, f)| i as u32 != old && dist(c, f) >= d_cur)
                            .map(|&(i, f)| (dist(c, f), i, f))
                            .collect();
                        rest.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                        let next = rest
                            .into_iter()
                            .find(|&(_, _, f)| cells_see_each_other(field, c, f))
                            .map_or(NONE, |(_, i, _)| i as u32);
                        Some((k as u32, next))
                    }
                }
            })
            .collect();
        for (k, r) in changes {
            let old = self.rep[k as usize];
            match (old == NONE, r == NONE) {
                (true, false) => self.represented += 1,
                (false, true) => self.represented -= 1,
                _ => {}
            }
            self.rep[k as usize] = r;
            if r != NONE {
                self.members[r as usize].push(k);
            }
            up.representation_changed += 1;
        }
        // a world that keeps changing (a moving disc) keeps re-homing the same cells:
        // drop the stale entries of a list once they are most of it
        for id in 0..self.members.len() {
            if self.members[id].len() > 64 {
                let live = self.member_indices(id);
                if 2 * live.len() < self.members[id].len() {
                    self.members[id] = live;
                }
            }
        }
        up
    }

    /// The box `lo..=hi` (clipped to the map) as a grid of its own whose blocked cells are
    /// those with negative activity, and the map cell of its cell (0, 0).
    fn window(&self, field: &Field, lo: Cell, hi: Cell) -> Option<(crate::grid::Grid, Cell)> {
        let (x1, y1) = (hi.0.min(self.width - 1), hi.1.min(self.height - 1));
        let (w, h) = (x1 - lo.0 + 1, y1 - lo.1 + 1);
        let mask: Vec<bool> = (0..w * h)
            .map(|k| field.activity((lo.0 + k % w, lo.1 + k / w)) < 0.0)
            .collect();
        let g = crate::grid::Grid::from_blocked(w, h, 1.0, (0.0, 0.0), mask).ok()?;
        Some((g, lo))
    }

    /// The shortest 8-connected way from `from` to `to` through non-negative cells inside
    /// their bounding box widened by `margin` cells, string-pulled (each kept cell sees
    /// the next); `None` when the box holds no such way.
    fn local_path(&self, field: &Field, from: Cell, to: Cell, margin: usize) -> Option<(Vec<Cell>, usize)> {
        let lo = (
            from.0.min(to.0).saturating_sub(margin),
            from.1.min(to.1).saturating_sub(margin),
        );
        let (window, (x0, y0)) = self.window(field, lo, (from.0.max(to.0) + margin, from.1.max(to.1) + margin))?;
        let (w, h) = (window.width(), window.height());
        let (path, _) =
            crate::search::dijkstra::shortest_path(&window, (from.0 - x0, from.1 - y0), (to.0 - x0, to.1 - y0))?;
        let path: Vec<Cell> = path.into_iter().map(|(i, j)| (i + x0, j + y0)).collect();
        Some((pull(field, &path), w * h))
    }

    /// Joins feature neuron `anchor` (which `from` sees) to `to` by the shortest
    /// 8-connected way through non-negative cells inside their bounding box widened by
    /// [`BRIDGE_MARGIN`] cells, string-pulled; each corner of it becomes a feature neuron
    /// (an existing one within Th1 that sees both its neighbours on the way stands in for
    /// it). Returns the neuron at the last corner, which sees `to`; `None` when the box
    /// holds no such way.
    fn bridge(&mut self, field: &Field, anchor: usize, from: Cell, to: Cell) -> Option<usize> {
        let (path, _) = self.local_path(field, from, to, BRIDGE_MARGIN)?;
        let mut prev = self.slots[anchor].expect("live anchor");
        let mut last = anchor;
        for win in path.windows(2) {
            let (c, next) = (win[0], win[1]);
            let stand_in = self
                .neurons()
                .into_iter()
                .filter(|&(_, f)| {
                    dist(f, c) <= self.params.th1
                        && cells_see_each_other(field, f, prev)
                        && cells_see_each_other(field, f, next)
                })
                .min_by(|x, y| dist(x.1, c).total_cmp(&dist(y.1, c)).then(x.0.cmp(&y.0)));
            last = match stand_in {
                Some((i, _)) => i,
                None => self.add(field, c),
            };
            prev = self.slots[last].expect("live neuron");
        }
        Some(last)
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
        let mut parent: Vec<usize> = (0..n).collect();
        fn root(parent: &mut [usize], mut v: usize) -> usize {
            while parent[v] != v {
                parent[v] = parent[parent[v]];
                v = parent[v];
            }
            v
        }
        fn unite(parent: &mut [usize], a: usize, b: usize) {
            let (a, b) = (root(parent, a), root(parent, b));
            if a != b {
                parent[a] = b;
            }
        }
        for g in 0..n {
            for &h in self.adj[g].keys() {
                unite(&mut parent, g, h);
            }
        }
        let (w, ht) = (self.width, self.height);
        if w == 0 || ht == 0 {
            return 0;
        }
        let Some((grid, _)) = self.window(field, (0, 0), (w - 1, ht - 1)) else {
            return 0;
        };
        // multi-source search from every represented cell, labelled by part
        let len = w * ht;
        let mut dist = vec![f64::INFINITY; len];
        let mut label = vec![usize::MAX; len];
        let mut prev = vec![usize::MAX; len];
        let mut done = vec![false; len];
        let mut heap = std::collections::BinaryHeap::new();
        for k in 0..len {
            let r = self.rep[k];
            if r != NONE && !grid.is_blocked(grid.cell_of(k)) {
                dist[k] = 0.0;
                label[k] = root(&mut parent, r as usize);
                heap.push(MinItem(0.0, k));
            }
        }
        // per pair of parts: (length, the two meeting cells)
        let mut best: BTreeMap<(usize, usize), (f64, usize, usize)> = BTreeMap::new();
        while let Some(MinItem(d, k)) = heap.pop() {
            if done[k] || d > dist[k] {
                continue;
            }
            done[k] = true;
            for (nk, step) in grid.moves(grid.cell_of(k)) {
                if done[nk] {
                    if label[nk] != label[k] {
                        let key = (label[k].min(label[nk]), label[k].max(label[nk]));
                        let total = d + step + dist[nk];
                        let (a, b) = if label[k] < label[nk] { (k, nk) } else { (nk, k) };
                        if best.get(&key).is_none_or(|o| total < o.0) {
                            best.insert(key, (total, a, b));
                        }
                    }
                    continue;
                }
                if d + step < dist[nk] {
                    dist[nk] = d + step;
                    label[nk] = label[k];
                    prev[nk] = k;
                    heap.push(MinItem(d + step, nk));
                }
            }
        }
        let trace = |mut k: usize| {
            let mut cells = vec![k];
            while prev[k] != usize::MAX {
                k = prev[k];
                cells.push(k);
            }
            cells
        };
        let mut pairs: Vec<(f64, usize, usize)> = best.into_values().collect();
        pairs.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)).then(x.2.cmp(&y.2)));
        let mut added = 0;
        for (_, a, b) in pairs {
            let (sa, sb) = (trace(a), trace(b));
            let (ra, rb) = (*sa.last().expect("source"), *sb.last().expect("source"));
            let (g, h) = (self.rep[ra] as usize, self.rep[rb] as usize);
            if g as u32 == NONE || h as u32 == NONE || root(&mut parent, g) == root(&mut parent, h) {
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
                        parent.push(id);
                        added += 1;
                        id
                    }
                };
                let nbrs: Vec<usize> = self.adj[id].keys().copied().collect();
                for u in nbrs {
                    unite(&mut parent, id, u);
                }
            }
            debug_assert_eq!(root(&mut parent, g), root(&mut parent, h));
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
        let tables = self.tables()?;
        let dense = &tables.dense;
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
                let d = tables.paths.to(dense[h])[dense[g]];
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
        let mut best = BTreeMap::new();
        let mut heap = std::collections::BinaryHeap::new();
        best.insert(g, 0.0);
        heap.push(MinItem(0.0, g));
        while let Some(MinItem(d, v)) = heap.pop() {
            if d > limit {
                return false;
            }
            if v == h {
                return true;
            }
            if best.get(&v).is_some_and(|&b| d > b) {
                continue;
            }
            for (&u, &w) in &self.adj[v] {
                let nd = d + w;
                if best.get(&u).is_none_or(|&b| nd < b) {
                    best.insert(u, nd);
                    heap.push(MinItem(nd, u));
                }
            }
        }
        false
    }

    fn add(&mut self, field: &Field, cell: Cell) -> usize {
        self.graph_changed();
        let id = self.slots.len();
        self.slots.push(Some(cell));
        self.adj.push(BTreeMap::new());
        self.members.push(Vec::new());
        self.kept.push(0);
        self.epoch += 1;
        // the cells in view of the new neuron, by shadowcasting from it (its work grows
        // with what it sees, not with the map)
        let w = self.width;
        let mut seen: Vec<u32> = Vec::new();
        visible_from(
            cell,
            w,
            self.height,
            |c| field.activity(c) >= 0.0,
            |c| seen.push((c.1 * w + c.0) as u32),
        );
        seen.sort_unstable();
        for (h, c) in self.neurons() {
            if h != id && seen.binary_search(&((c.1 * w + c.0) as u32)).is_ok() {
                let d = dist(cell, c);
                self.adj[id].insert(h, d);
                self.adj[h].insert(id, d);
            }
        }
        // the cells it sees that it is nearer to than their representative
        let (slots, rep) = (&self.slots, &self.rep);
        seen.retain(|&k| {
            let c = (k as usize % w, k as usize / w);
            match rep[k as usize] {
                NONE => true,
                r => dist(c, cell) < dist(c, slots[r as usize].expect("live representative")),
            }
        });
        let gained = seen;
        for &k in &gained {
            if self.rep[k as usize] == NONE {
                self.represented += 1;
            }
            self.rep[k as usize] = id as u32;
        }
        self.members[id] = gained;
        id
    }

    fn remove(&mut self, field: &Field, id: usize) {
        use rayon::prelude::*;
        self.graph_changed();
        self.slots[id] = None;
        for h in std::mem::take(&mut self.adj[id]).into_keys() {
            self.adj[h].remove(&id);
        }
        let cells = self.member_indices(id);
        self.members[id] = Vec::new();
        let live = self.neurons();
        let w = self.width;
        // each orphaned cell goes to the nearest feature neuron it sees (ties: lower id)
        let next: Vec<u32> = cells
            .par_iter()
            .map(|&k| {
                let c = (k as usize % w, k as usize / w);
                let mut cands: Vec<(f64, usize, Cell)> = live.iter().map(|&(i, f)| (dist(c, f), i, f)).collect();
                cands.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                cands
                    .into_iter()
                    .find(|&(_, _, f)| field.activity(c) >= 0.0 && cells_see_each_other(field, c, f))
                    .map_or(NONE, |(_, i, _)| i as u32)
            })
            .collect();
        for (&k, &r) in cells.iter().zip(&next) {
            self.rep[k as usize] = r;
            if r == NONE {
                self.represented -= 1;
            } else {
                self.members[r as usize].push(k);
            }
        }
    }

    fn drop_negative(&mut self, field: &Field) -> usize {
        let bad: Vec<usize> = self
            .neurons()
            .into_iter()
            .filter(|&(_, c)| field.activity(c) < 0.0)
            .map(|(i, _)| i)
            .collect();
        for &i in &bad {
            self.remove(field, i);
        }
        bad.len()
    }

    /// Secondary distance fusion: for every neuron with more than `fusion_degree`
    /// connections (N_D), its connected neighbours closer than Th2 are removed. Our
    /// guards: a neighbour goes only if every cell it represents still sees another
    /// feature neuron, so fusion never lowers R_rep (the paper is silent on this), and,
    /// with `chain`, only if each of its neighbours is also a neighbour of N_D, so no
    /// path through the graph is lost.
    fn fuse(&mut self, field: &Field) -> usize {
        let mut removed = 0;
        for i in 0..self.slots.len() {
            if self.slots[i].is_none() || self.adj[i].len() <= self.params.fusion_degree {
                continue;
            }
            let close: Vec<usize> = self.adj[i]
                .iter()
                .filter(|&(_, &d)| d < self.params.th2)
                .map(|(&h, _)| h)
                .collect();
            for h in close {
                let keeps_links =
                    !self.params.chain || self.adj[h].keys().all(|&k| k == i || self.adj[i].contains_key(&k));
                if self.slots[h].is_none() || self.slots[i].is_none() || !keeps_links || self.kept[h] == self.epoch {
                    continue;
                }
                if self.replaceable(field, h) {
                    self.remove(field, h);
                    removed += 1;
                } else {
                    self.kept[h] = self.epoch;
                }
            }
        }
        removed
    }

    /// Whether every cell `id` represents sees some other feature neuron.
    fn replaceable(&self, field: &Field, id: usize) -> bool {
        // nearest first: the neurons most likely to see the cells `id` represents
        let at = self.slots[id].expect("live neuron");
        let mut others: Vec<Cell> = self
            .neurons()
            .into_iter()
            .filter(|&(i, _)| i != id)
            .map(|(_, c)| c)
            .collect();
        others.sort_by(|a, b| dist(*a, at).total_cmp(&dist(*b, at)));
        self.represented_by(id)
            .into_iter()
            .all(|c| others.iter().any(|&f| cells_see_each_other(field, c, f)))
    }

    /// Mean distance from a cell to a set of cells, d(N) of equation (20).
    fn mean_distance(c: Cell, cells: &[Cell]) -> f64 {
        cells.iter().map(|&n| dist(c, n)).sum::<f64>() / cells.len().max(1) as f64
    }

    /// Optimisation once R_rep = 1: `cell` replaces its nearest feature neuron when it
    /// sees every cell that neuron represents and is nearer to them on average.
    fn optimise(&mut self, field: &Field, cell: Cell) -> bool {
        let Some((imin, cmin)) = self
            .neurons()
            .into_iter()
            .min_by(|a, b| dist(a.1, cell).total_cmp(&dist(b.1, cell)).then(a.0.cmp(&b.0)))
        else {
            return false;
        };
        if cmin == cell {
            return false;
        }
        let set = self.represented_by(imin);
        if set.is_empty() || !set.iter().all(|&n| cells_see_each_other(field, cell, n)) {
            return false;
        }
        if Self::mean_distance(cell, &set) >= Self::mean_distance(cmin, &set) {
            return false;
        }
        // the old neuron's cells all see the new one, so none loses its representative
        self.add(field, cell);
        self.remove(field, imin);
        true
    }
}

impl Clone for FeatureSet {
    fn clone(&self) -> Self {
        Self {
            params: self.params,
            width: self.width,
            height: self.height,
            slots: self.slots.clone(),
            adj: self.adj.clone(),
            rep: self.rep.clone(),
            members: self.members.clone(),
            chains: self.chains.clone(),
            represented: self.represented,
            free: std::sync::atomic::AtomicUsize::new(self.free.load(std::sync::atomic::Ordering::Relaxed)),
            tables: self.tables.clone(),
            sight: self.sight.clone(),
            completed: self.completed.clone(),
            sight_auto: self.sight_auto,
            plans: std::sync::atomic::AtomicUsize::new(self.plans.load(std::sync::atomic::Ordering::Relaxed)),
            epoch: self.epoch,
            kept: self.kept.clone(),
        }
    }
}

/// Why a feature-matrix plan failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlanFailure {
    /// The start is off the map or has negative activity.
    StartBlocked,
    /// The goal is off the map or has negative activity.
    GoalBlocked,
    /// No chain of collision-free segments through the feature graph joins them.
    NoPath,
}

/// A plan over the feature matrix: waypoints (cells, start and goal included), the
/// feature neurons it uses (ids) and its length in cells.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    pub waypoints: Vec<Cell>,
    pub via: Vec<usize>,
    /// Waypoints that are corners of the free space ([`FeatureParams::corners`]).
    pub corners: usize,
    pub length: f64,
    /// Grid cells the local searches of [`FeatureParams::join_radius`] looked at (0 for
    /// a plan over the feature graph alone): with the feature neurons, what it cost.
    pub searched_cells: usize,
}

impl FeatureSet {
    /// Algorithm 3: straight when start and goal see each other; otherwise each joins the
    /// feature neurons it sees and Dijkstra searches the feature graph; the path is then
    /// shortened by string pulling (a vertex goes when the ones before and after it see
    /// each other). Every segment of the result is collision-free through `field`.
    pub fn plan(&self, field: &Field, start: Cell, goal: Cell) -> std::result::Result<Plan, PlanFailure> {
        let graph = self.plan_graph(field, start, goal);
        // Our addition: ends within join_radius of each other are also joined by the
        // shortest way through the box around them, and the shorter plan is taken,
        // when the graph's plan fails or bends far from the straight line (the graph
        // is learned from where robots drove, and may not hold the short way).
        let r = self.params.join_radius;
        let straight = dist(start, goal);
        let detour = match &graph {
            Ok(p) => p.length > 1.1 * straight,
            Err(PlanFailure::NoPath) => true,
            Err(_) => false,
        };
        if r == 0 || straight > r as f64 || !detour {
            return graph;
        }
        let margin = (r / 4).max(BRIDGE_MARGIN);
        match (self.local_path(field, start, goal, margin), graph) {
            (Some((w, cells)), g) => {
                let length: f64 = w.windows(2).map(|p| dist(p[0], p[1])).sum();
                let searched = cells + g.as_ref().map_or(0, |p| p.searched_cells);
                match g {
                    Ok(p) if p.length <= length => Ok(Plan {
                        searched_cells: searched,
                        ..p
                    }),
                    _ => Ok(Plan {
                        waypoints: w,
                        via: Vec::new(),
                        corners: 0,
                        length,
                        searched_cells: searched,
                    }),
                }
            }
            (None, g) => g,
        }
    }

    fn plan_graph(&self, field: &Field, start: Cell, goal: Cell) -> std::result::Result<Plan, PlanFailure> {
        let on = |c: Cell| c.0 < self.width && c.1 < self.height && field.activity(c) >= 0.0;
        if !on(start) {
            return Err(PlanFailure::StartBlocked);
        }
        if !on(goal) {
            return Err(PlanFailure::GoalBlocked);
        }
        // the sight rows' free bits when they are built already (asking for them here
        // would build the tables for plans that need none)
        let built = match self.completed.get() {
            Some(Some(Completed::Tabled { sight, .. })) if self.params.corners => Some(&sight.free),
            Some(Some(Completed::Searched(c))) if self.params.corners => Some(&c.free),
            _ => self.sight.get().and_then(Option::as_ref).map(|v| &v.free),
        };
        let clear = |a: Cell, b: Cell| match built {
            Some(bits) => bits_clear(bits, self.width, a, b),
            None => cells_see_each_other(field, a, b),
        };
        if clear(start, goal) {
            return Ok(Plan {
                waypoints: vec![start, goal],
                via: Vec::new(),
                corners: 0,
                length: dist(start, goal),
                searched_cells: 0,
            });
        }
        // With `corners`, the graph over the neurons and the corners, when built; else
        // the tables and sight rows over the neurons, asked for only by a plan that needs
        // them (a plan after a change that needs neither builds neither). A corner graph
        // searched per query has neither tables nor rows.
        let completed_once = std::cell::OnceCell::new();
        let completed = || *completed_once.get_or_init(|| self.completed(field, false));
        let tables = || match completed() {
            Some(c) => c.tabled().map(|(t, _)| t),
            None if self.params.connect_nearest == 0 => self.tables(),
            None => None,
        };
        let sight_once = std::cell::OnceCell::new();
        let sight = || {
            *sight_once.get_or_init(|| match completed() {
                Some(c) => c.tabled().map(|(_, v)| v),
                None => tables().and_then(|_| self.sight_rows(field, false)),
            })
        };
        let corner_rows = || completed().and_then(Completed::tabled).map(|(_, v)| v);
        // the vertices a cell sees in a searched corner graph (one shadowcast; kept for
        // the start and the goal, which a join asks and the route then reads)
        let searched = || completed().and_then(Completed::searched);
        let ends = [(start, std::cell::OnceCell::new()), (goal, std::cell::OnceCell::new())];
        let view = |c: &CornerSearch, p: Cell| -> std::borrow::Cow<'_, [(usize, f64)]> {
            match ends.iter().find(|(e, _)| *e == p) {
                Some((_, kept)) => kept
                    .get_or_init(|| c.visible(self.width, self.height, p))
                    .as_slice()
                    .into(),
                None => c.visible(self.width, self.height, p).into(),
            }
        };
        let sees_corner = |p: Cell| searched().is_some_and(|c| !view(c, p).is_empty());
        let (head, c1) = self.join(field, &sight, &corner_rows, &sees_corner, start, goal);
        let (mut tail, c2) = self.join(field, &sight, &corner_rows, &sees_corner, goal, start);
        tail.reverse();
        let (s, g) = (*head.last().expect("non-empty"), tail[0]);
        // (cell, feature id, index in the tables or the searched corner graph)
        type Node = (Cell, Option<usize>, Option<usize>);
        let plain = |cells: &[Cell]| cells.iter().map(|&c| (c, None, None)).collect::<Vec<Node>>();
        // vertex v of the tables or the searched graph, whose ids name its neuron
        let vertex = |cells: &[Cell], ids: &[usize], v: usize| -> Node {
            (cells[v], Some(ids[v]).filter(|&i| i != NOT_A_NEURON), Some(v))
        };
        let mut nodes = plain(&head);
        if clear(s, goal) {
            // the way out of the start already sees the goal
            nodes.push((goal, None, None));
        } else if clear(start, g) {
            nodes = plain(&[start]);
            nodes.extend(plain(&tail));
        } else if clear(s, g) {
            nodes.extend(plain(&tail));
        } else {
            match (tables(), sight(), searched()) {
                (_, _, Some(c)) => {
                    let route = Self::route_by_corner_search(c, &view(c, s), &view(c, g), g)?;
                    nodes.extend(route.into_iter().map(|v| vertex(&c.cells, &c.ids, v)));
                }
                (Some(t), v, None) => {
                    let route = match v {
                        Some(v) => Self::route_by_sight(t, v, self.width, s, g)?,
                        None => Self::route_by_table(t, field, s, g)?,
                    };
                    nodes.extend(route.into_iter().map(|v| vertex(&t.cells, &t.ids, v)));
                }
                (None, _, None) => {
                    let route = self.route_by_search(field, s, g)?;
                    nodes.extend(
                        route
                            .into_iter()
                            .map(|i| (self.slots[i].expect("live feature neuron"), Some(i), None)),
                    );
                }
            }
            nodes.extend(tail.iter().map(|&c| (c, None, None)));
        }
        // String pulling: from each kept point, jump to the farthest of the next
        // PULL_AHEAD points it sees. Dropping a vertex whose neighbours see each other
        // never lengthens the path. (Looking at every later point cost a sight line per
        // pair: a 3 000-cell way through the 512 x 512 maze has a hundred vertices.)
        // Two feature neurons see each other exactly when the feature matrix connects
        // them (kept so through every change), so between two of the route's neurons the
        // answer is a lookup; so it is between a cell and a vertex of the tables with the
        // sight rows; only two cells (or vertices without rows) walk a sight line.
        let sees = |a: usize, b: usize| {
            let ((ca, ia, da), (cb, ib, db)) = (nodes[a], nodes[b]);
            if let (Some(i), Some(h)) = (ia, ib) {
                return self.adj[i].contains_key(&h);
            }
            match sight() {
                Some(v) => {
                    let row = |c: Cell, d: usize| v.of(c.1 * self.width + c.0).binary_search(&(d as u16)).is_ok();
                    match (da, db) {
                        (_, Some(d)) => row(ca, d),
                        (Some(d), None) => row(cb, d),
                        (None, None) => v.clear(self.width, ca, cb),
                    }
                }
                None => clear(ca, cb),
            }
        };
        let mut kept = vec![0];
        let mut at = 0;
        while at + 1 < nodes.len() {
            let next = (at + 1..nodes.len().min(at + 1 + PULL_AHEAD))
                .rev()
                .find(|&j| j == at + 1 || sees(at, j))
                .expect("the next vertex is always visible");
            kept.push(next);
            at = next;
        }
        let waypoints: Vec<Cell> = kept.iter().map(|&k| nodes[k].0).collect();
        let via: Vec<usize> = kept.iter().filter_map(|&k| nodes[k].1).collect();
        let corners = kept
            .iter()
            .filter(|&&k| nodes[k].1.is_none() && nodes[k].2.is_some())
            .count();
        let length = waypoints.windows(2).map(|w| dist(w[0], w[1])).sum();
        Ok(Plan {
            waypoints,
            via,
            corners,
            length,
            searched_cells: c1 + c2,
        })
    }

    /// The vertices (dense indices of the tables) of the shortest way from `s` to `g`
    /// (which do not see each other) through the neurons each sees, read from the
    /// all-pairs tables. With `h(v)`
    /// the shortest way from neuron v to `g` through a neuron `g` sees (the tables' rows
    /// of those neurons), the best way is the least `|s - v| + h(v)` over the neurons v
    /// that `s` sees: tried in that order, the first that `s` sees is it. Every way
    /// through a neuron j is at least `|s - j| + |j - g|`, so the neurons `g` might
    /// see are taken in that order, and the search stops once that bound reaches the
    /// best way found: most neurons need no sight line at all. The result is the
    /// optimum of a search of the graph with both ends joined to every neuron they see.
    fn route_by_table(t: &Tables, field: &Field, s: Cell, g: Cell) -> std::result::Result<Vec<usize>, PlanFailure> {
        const UNKNOWN: u8 = 0;
        const SEEN: u8 = 1;
        const HIDDEN: u8 = 2;
        let n = t.cells.len();
        // a heap, not a sort: usually only the first few are taken
        let mut cands: std::collections::BinaryHeap<MinItem> = (0..n)
            .map(|j| MinItem(dist(s, t.cells[j]) + dist(t.cells[j], g), j))
            .collect();
        let mut h = vec![f64::INFINITY; n];
        let mut exit = vec![usize::MAX; n];
        let mut from_s = vec![UNKNOWN; n];
        // the least |s - v| + h(v) over the neurons s sees, for the h of the moment
        let best_start = |h: &[f64], from_s: &mut [u8]| -> Option<(f64, usize)> {
            let mut order: std::collections::BinaryHeap<MinItem> = (0..n)
                .filter(|&v| h[v].is_finite() && from_s[v] != HIDDEN)
                .map(|v| MinItem(dist(s, t.cells[v]) + h[v], v))
                .collect();
            while let Some(MinItem(d, v)) = order.pop() {
                if from_s[v] == UNKNOWN {
                    from_s[v] = if cells_see_each_other(field, s, t.cells[v]) {
                        SEEN
                    } else {
                        HIDDEN
                    };
                }
                if from_s[v] == SEEN {
                    return Some((d, v));
                }
            }
            None
        };
        let mut best: Option<(f64, usize)> = None;
        let (mut joined, mut check_at) = (0usize, 1usize);
        loop {
            let done = cands.peek().is_none_or(|c| best.is_some_and(|(u, _)| c.0 >= u));
            if !done {
                let MinItem(_, j) = cands.pop().expect("not done");
                if !cells_see_each_other(field, g, t.cells[j]) {
                    continue;
                }
                let dj = dist(g, t.cells[j]);
                for (v, &d) in t.paths.to(j).iter().enumerate() {
                    if d + dj < h[v] {
                        h[v] = d + dj;
                        exit[v] = j;
                    }
                }
                joined += 1;
                // the start side is asked again each time the goal's neurons double
                if joined < check_at {
                    continue;
                }
                check_at *= 2;
            }
            // h only falls, so an earlier best stays an upper bound
            best = best_start(&h, &mut from_s).or(best);
            if done {
                break;
            }
        }
        let (_, v) = best.ok_or(PlanFailure::NoPath)?;
        let path = t.paths.path(v, exit[v]).expect("h(v) is finite");
        Ok(path)
    }

    /// The same route as [`FeatureSet::route_by_table`], with the neurons `s` and `g`
    /// see read from their sight rows: the least `|s - v| + d(v, j) + |j - g|` over the
    /// pairs of them.
    fn route_by_sight(
        t: &Tables,
        sight: &Sight,
        width: usize,
        s: Cell,
        g: Cell,
    ) -> std::result::Result<Vec<usize>, PlanFailure> {
        let (vs, vg) = (sight.of(s.1 * width + s.0), sight.of(g.1 * width + g.0));
        let ds: Vec<f64> = vs.iter().map(|&v| dist(s, t.cells[v as usize])).collect();
        // Every way through j is at least |s - j| + |j - g|: the neurons g sees are taken
        // in that order and the rest skipped once it passes the best way (each skipped
        // one is a table row less to read). Of equal ways the one first in row order is
        // kept, as a plain scan of the rows would.
        let mut order: Vec<(f64, usize)> = vg
            .iter()
            .enumerate()
            .map(|(pj, &j)| {
                let c = t.cells[j as usize];
                (dist(s, c) + dist(c, g), pj)
            })
            .collect();
        order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        // (length, position in vg, position in vs)
        let mut best: Option<(f64, usize, usize)> = None;
        for (bound, pj) in order {
            // a margin for rounding: the bound is a sum of other distances
            if best.is_some_and(|(b, _, _)| bound - 1e-9 > b) {
                break;
            }
            let j = vg[pj] as usize;
            let (row, dj) = (t.paths.to(j), dist(t.cells[j], g));
            for (pv, (&v, &dv)) in vs.iter().zip(&ds).enumerate() {
                let d = dv + row[v as usize] + dj;
                if d.is_finite() && best.is_none_or(|(b, bj, bv)| d < b || (d == b && (pj, pv) < (bj, bv))) {
                    best = Some((d, pj, pv));
                }
            }
        }
        let best = best.map(|(d, pj, pv)| (d, vs[pv] as usize, vg[pj] as usize));
        let (_, v, j) = best.ok_or(PlanFailure::NoPath)?;
        let path = t.paths.path(v, j).expect("d(v, j) is finite");
        Ok(path)
    }

    /// The vertices of the shortest way from the vertices `from_s` (with their distances
    /// from the start) to `g` through the vertices `to_g` sees (with their distances to
    /// it), by A* over the corner graph with the straight line to `g` as heuristic
    /// (consistent, so the first time the goal's bound is reached the way is optimal):
    /// the same optimum as the tables' routes over the same graph.
    fn route_by_corner_search(
        c: &CornerSearch,
        from_s: &[(usize, f64)],
        to_g: &[(usize, f64)],
        g: Cell,
    ) -> std::result::Result<Vec<usize>, PlanFailure> {
        let n = c.cells.len();
        let mut exit = vec![f64::INFINITY; n];
        for &(j, d) in to_g {
            exit[j] = d;
        }
        let mut cost = vec![f64::INFINITY; n];
        let mut prev = vec![u32::MAX; n];
        let mut heap = std::collections::BinaryHeap::new();
        for &(v, d) in from_s {
            if d < cost[v] {
                cost[v] = d;
                heap.push(MinItem(d + dist(c.cells[v], g), v));
            }
        }
        let mut best: Option<(f64, usize)> = None;
        while let Some(MinItem(f, v)) = heap.pop() {
            if best.is_some_and(|(b, _)| f >= b) {
                break;
            }
            if f > cost[v] + dist(c.cells[v], g) {
                continue;
            }
            let through = cost[v] + exit[v];
            if best.is_none_or(|(b, _)| through < b) {
                best = Some((through, v));
            }
            for &u in c.neighbours(v) {
                let u = u as usize;
                let nd = cost[v] + dist(c.cells[v], c.cells[u]);
                if nd < cost[u] {
                    cost[u] = nd;
                    prev[u] = v as u32;
                    heap.push(MinItem(nd + dist(c.cells[u], g), u));
                }
            }
        }
        let (_, mut v) = best.filter(|(b, _)| b.is_finite()).ok_or(PlanFailure::NoPath)?;
        let mut path = vec![v];
        while prev[v] != u32::MAX {
            v = prev[v] as usize;
            path.push(v);
        }
        path.reverse();
        Ok(path)
    }

    /// The same route by Dijkstra over the feature graph with both ends joined (each
    /// end to every neuron it sees, or to its `connect_nearest` nearest).
    fn route_by_search(&self, field: &Field, s: Cell, g: Cell) -> std::result::Result<Vec<usize>, PlanFailure> {
        // vertices: feature ids, then the two ends (= n, n + 1)
        let n = self.slots.len();
        let mut adj: Vec<Vec<(usize, f64)>> = self
            .adj
            .iter()
            .map(|m| m.iter().map(|(&h, &d)| (h, d)).collect())
            .collect();
        adj.push(Vec::new());
        adj.push(Vec::new());
        let live = self.neurons();
        for (v, p) in [(n, s), (n + 1, g)] {
            // nearest first, so that `connect_nearest` keeps the nearest it sees
            let mut order: Vec<(f64, usize, Cell)> = live.iter().map(|&(id, c)| (dist(p, c), id, c)).collect();
            order.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            let cap = match self.params.connect_nearest {
                0 => usize::MAX,
                k => k,
            };
            let mut joined = 0;
            for (d, id, c) in order {
                if joined == cap {
                    break;
                }
                if cells_see_each_other(field, p, c) {
                    adj[v].push((id, d));
                    adj[id].push((v, d));
                    joined += 1;
                }
            }
        }
        let (path, _) = crate::search::graph::dijkstra(&adj, n, n + 1).ok_or(PlanFailure::NoPath)?;
        Ok(path[1..path.len() - 1].to_vec())
    }

    /// The cells from `p` to the nearest cell (by 8-connected path through non-negative
    /// cells, within [`FeatureParams::join_radius`] cells of `p`) that sees a feature
    /// neuron (or, with `corner_rows`, the rows of [`Completed`], a corner) or (when
    /// `other` is that near) `other`; just `[p]` when `p` sees one itself or no such
    /// cell is near.
    fn join<'s>(
        &'s self,
        field: &Field,
        sight: &dyn Fn() -> Option<&'s Sight>,
        corner_rows: &dyn Fn() -> Option<&'s Sight>,
        sees_corner: &dyn Fn(Cell) -> bool,
        p: Cell,
        other: Cell,
    ) -> (Vec<Cell>, usize) {
        // A cell sees some feature neuron exactly when it has a representative (the
        // nearest neuron it sees, kept up to date by every change of the set), so the
        // search asks the representation instead of walking sight lines to every neuron.
        // With the corners, a cell joins when its row holds a corner too.
        let sees_a_neuron = |c: Cell| {
            let k = c.1 * self.width + c.0;
            self.rep[k] != NONE || corner_rows().is_some_and(|v| !v.of(k).is_empty())
        };
        let r = self.params.join_radius;
        // `other` is looked for only when it lies within the radius of `p`: a sight line
        // from every cell looked at to a far end cost most of a plan's time (maze512:
        // two thirds), and the way to a far end goes through the graph anyway.
        let near = other.0.abs_diff(p.0) <= r && other.1.abs_diff(p.1) <= r;
        let sees = |c: Cell| c == other || sees_a_neuron(c) || (near && cells_see_each_other(field, c, other));
        if r == 0 || sees_a_neuron(p) || sees_corner(p) {
            return (vec![p], 0);
        }
        // a far `other`: the way to the nearest cell that sees a neuron is known (not
        // bounded by the radius, and never longer than the windows' way)
        if let Some(v) = if near { None } else { sight() } {
            let path = v.walk(self.width, p);
            let walked = path.len();
            return (path, walked);
        }
        // Within join_radius, the nearest cell that sees a neuron or `other`; failing
        // that (a pocket the robots never saw into, deeper than the radius), windows of
        // twice the size, up to the whole map, searched for a cell that sees a neuron
        // (or `other` itself), without sight lines to `other`, which cost one walk per
        // cell looked at.
        let mut searched = 0;
        let mut radius = r;
        loop {
            let Some((window, (x0, y0))) = self.window(
                field,
                (p.0.saturating_sub(radius), p.1.saturating_sub(radius)),
                (p.0 + radius, p.1 + radius),
            ) else {
                return (vec![p], searched);
            };
            searched += window.width() * window.height();
            let local = (p.0 - x0, p.1 - y0);
            // outward from p, stopping at the first cell accepted
            let found = if radius == r {
                crate::search::dijkstra::nearest(&window, local, |c| sees((c.0 + x0, c.1 + y0)))
            } else {
                crate::search::dijkstra::nearest(&window, local, |c| {
                    let c = (c.0 + x0, c.1 + y0);
                    c == other || sees_a_neuron(c)
                })
            };
            if let Some((path, _)) = found {
                return (path.into_iter().map(|(i, j)| (i + x0, j + y0)).collect(), searched);
            }
            let covers =
                p.0 <= radius && p.1 <= radius && p.0 + radius >= self.width - 1 && p.1 + radius >= self.height - 1;
            if covers {
                return (vec![p], searched);
            }
            radius *= 2;
        }
    }
}

#[cfg(test)]
mod tests;
