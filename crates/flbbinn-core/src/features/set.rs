//! The learned set of Algorithm 2: feature neurons N_F with stable ids, the sparse
//! feature matrix L(g, h) (18), and the representation behind R_rep (17): every cell's
//! nearest feature neuron that it sees.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicUsize, Ordering::Relaxed};

use super::FeatureParams;
use crate::error::Result;
use crate::field::Field;
use crate::geom::dist;
use crate::grid::Cell;
use crate::search::graph::AllPairs;
use crate::visibility::{cells_see_each_other, visible_from};

/// A cell without a representative.
pub(crate) const NONE: u32 = u32::MAX;

/// Above this many feature neurons the graph keeps no all-pairs tables (n^2 entries of
/// 12 bytes: 50 MB at 2048): plans search it instead, and detours are not bridged.
pub const MAX_TABLE_NEURONS: usize = 2048;

/// The live neurons as (id, cell), each id's dense index (`usize::MAX` for removed
/// ids), and the shortest ways between them: [`FeatureSet::all_pairs`].
pub type GraphTables = (Vec<(usize, Cell)>, Vec<usize>, AllPairs);

/// The learned feature neurons, their connections and the cells they represent. It holds
/// what Algorithm 2 learns and nothing else: the indices that make plans fast live in
/// [`crate::plan::PlanIndex`], which follows the set by its [`FeatureSet::versions`].
#[derive(Debug, Clone)]
pub struct FeatureSet {
    pub(crate) params: FeatureParams,
    pub(crate) width: usize,
    pub(crate) height: usize,
    /// Feature neurons by id; removed ones leave `None` so ids stay stable.
    pub(crate) slots: Vec<Option<Cell>>,
    /// Sparse symmetric feature matrix: `adj[g][h] = |N_g - N_h|` when connected.
    pub(crate) adj: Vec<BTreeMap<usize, f64>>,
    /// Representing feature neuron of every cell (`NONE` when unrepresented).
    pub(crate) rep: Vec<u32>,
    /// Cells each feature neuron has represented (indices; entries whose `rep` moved on
    /// since are stale and filtered out when read), so no change scans the grid for them.
    pub(crate) members: Vec<Vec<u32>>,
    /// Per robot: the feature neuron its trajectory last connected to, and the last cell
    /// since that still saw it (the chain of [`FeatureSet::offer_from`]).
    pub(crate) chains: Vec<(Option<usize>, Option<Cell>)>,
    pub(crate) represented: usize,
    /// The count of non-negative cells of the landscape, the denominator of R_rep
    /// (counted on first use after the landscape last changed).
    free: FreeCount,
    /// Counts additions and landscape changes: between two, a neuron the fusion found
    /// not replaceable stays so (removals only take seers away), and `kept[h]` holds
    /// the count at which neuron `h` was last found so.
    pub(crate) epoch: u64,
    pub(crate) kept: Vec<u64>,
    /// Changes of the neurons or their connections, and of the landscape (see
    /// [`FeatureSet::versions`]).
    graph_version: u64,
    landscape_version: u64,
}

/// The non-negative cells of the landscape, counted once (`usize::MAX`: not yet).
#[derive(Debug)]
struct FreeCount(AtomicUsize);

impl Clone for FreeCount {
    fn clone(&self) -> Self {
        Self(AtomicUsize::new(self.0.load(Relaxed)))
    }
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
            free: FreeCount(AtomicUsize::new(usize::MAX)),
            epoch: 1,
            kept: Vec::new(),
            graph_version: 0,
            landscape_version: 0,
        })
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

    pub fn params(&self) -> &FeatureParams {
        &self.params
    }

    /// Switches [`FeatureParams::corners`] (the learned set stays as it is).
    pub fn set_corners(&mut self, on: bool) {
        self.params.corners = on;
    }

    /// Switches [`FeatureParams::plan_incomplete`] (the learned set stays as it is).
    pub fn set_plan_incomplete(&mut self, on: bool) {
        self.params.plan_incomplete = on;
    }

    /// (graph version, landscape version): the first changes with every change of the
    /// neurons or their connections, the second with every change of the landscape.
    /// A landscape version above 0 means the world has changed since the set began.
    pub fn versions(&self) -> (u64, u64) {
        (self.graph_version, self.landscape_version)
    }

    pub fn width(&self) -> usize {
        self.width
    }

    pub fn height(&self) -> usize {
        self.height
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

    /// The number of ids given out (removed neurons keep theirs).
    pub fn id_count(&self) -> usize {
        self.slots.len()
    }

    /// Connections of a feature neuron: (other id, distance in cells).
    pub fn edges(&self, id: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        self.adj
            .get(id)
            .into_iter()
            .flat_map(|m| m.iter().map(|(&h, &d)| (h, d)))
    }

    /// Whether the feature matrix connects neurons `g` and `h` (they see each other).
    pub fn connected(&self, g: usize, h: usize) -> bool {
        self.adj.get(g).is_some_and(|m| m.contains_key(&h))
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

    /// Shortest ways through the feature graph between all live neurons, in id order,
    /// with each id's dense index (`usize::MAX` for removed ids); `None` above
    /// [`MAX_TABLE_NEURONS`] neurons.
    pub fn all_pairs(&self) -> Option<GraphTables> {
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
        let paths = AllPairs::new(&adj);
        Some((live, dense, paths))
    }

    /// The feature neuron representing a cell, if any.
    pub fn representative(&self, c: Cell) -> Option<usize> {
        let r = self.rep[c.1 * self.width + c.0];
        (r != NONE).then_some(r as usize)
    }

    /// Whether the cell of row-major index `k` sees some feature neuron: exactly when it
    /// has a representative (the nearest it sees, kept so by every change of the set).
    pub fn sees_a_neuron(&self, k: usize) -> bool {
        self.rep[k] != NONE
    }

    /// Cells represented by a feature neuron, in row-major order from the bottom row.
    pub fn represented_by(&self, id: usize) -> Vec<Cell> {
        self.member_indices(id)
            .into_iter()
            .map(|k| (k as usize % self.width, k as usize / self.width))
            .collect()
    }

    pub(crate) fn member_indices(&self, id: usize) -> Vec<u32> {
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

    /// R_rep = represented / neurons with activity >= 0 in `field` (17).
    pub fn representativeness(&self, field: &Field) -> f64 {
        let free = match self.free.0.load(Relaxed) {
            usize::MAX => {
                let n = (0..self.rep.len())
                    .filter(|&k| field.activity((k % self.width, k / self.width)) >= 0.0)
                    .count();
                self.free.0.store(n, Relaxed);
                n
            }
            n => n,
        };
        if free == 0 {
            return 0.0;
        }
        self.represented as f64 / free as f64
    }

    pub(crate) fn all_represented(&self, field: &Field) -> bool {
        self.representativeness(field) >= 1.0
    }

    /// The landscape changed: forgets what was counted of it.
    pub fn landscape_changed(&mut self) {
        self.epoch += 1;
        self.landscape_version += 1;
        self.free.0.store(usize::MAX, Relaxed);
    }

    /// The neurons or their connections changed.
    pub(crate) fn graph_changed(&mut self) {
        self.graph_version += 1;
    }

    /// Adds a feature neuron at `cell`: connected to every neuron it sees, and the
    /// representative of every cell it sees that is nearer to it than to its own.
    pub(crate) fn add(&mut self, field: &Field, cell: Cell) -> usize {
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

    /// Removes feature neuron `id`: its connections go, and each cell it represented
    /// goes to the nearest other neuron it sees (ties: the lower id).
    pub(crate) fn remove(&mut self, field: &Field, id: usize) {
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
}
