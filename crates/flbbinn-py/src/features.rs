//! A learned feature map (`flbbinn_core::features`, Algorithm 2) with the planning over
//! it (`flbbinn_core::plan`, Algorithm 3) as `FeatureMap`: the learned set, the safety
//! landscape its checks read, and the planning index, held together.

use numpy::{PyArray2, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::{PoisonError, RwLock};

use crate::convert::{cell, grid_from, to_2d};
use crate::errors::{bad_value, plan_to_py, IntoPy};
use crate::params::{feature_params, field_params, FeatureParams};
use flbbinn_core as core;

/// (waypoint cells, feature-neuron ids used, length in cells).
type PlanTuple = (Vec<(usize, usize)>, Vec<usize>, f64);

/// A learned feature map: feature neurons, the feature matrix and representation,
/// over the safety landscape of a grid (equation (7) with obstacles as the only
/// inputs), with the index its plans read. Shared by any number of Python threads:
/// plans under our rules read it together (the GIL released), the rest take turns.
/// Every lock is taken without the GIL, so a thread that holds one never waits for it.
#[pyclass(module = "flbbinn._core", frozen)]
pub struct FeatureMap {
    pub(crate) inner: RwLock<Inner>,
    /// Width and height (fixed for the map's life): checked with the GIL held.
    size: (usize, usize),
}

/// What a `FeatureMap` holds.
pub(crate) struct Inner {
    pub(crate) set: core::features::FeatureSet,
    pub(crate) landscape: core::Field,
    pub(crate) index: core::plan::PlanIndex,
}

impl FeatureMap {
    fn of(inner: Inner) -> Self {
        let size = (inner.set.width(), inner.set.height());
        Self {
            inner: RwLock::new(inner),
            size,
        }
    }

    fn end(&self, py: Python<'_>, what: &str, c: (i64, i64)) -> PyResult<(usize, usize)> {
        cell(py, self.size.0, self.size.1, what, c)
    }

    /// Reads the map without the GIL (other threads plan meanwhile).
    fn read<T: Send>(&self, py: Python<'_>, f: impl FnOnce(&Inner) -> T + Send) -> T {
        py.detach(|| f(&self.inner.read().unwrap_or_else(PoisonError::into_inner)))
    }

    /// Changes the map without the GIL, once no plan reads it.
    fn write<T: Send>(&self, py: Python<'_>, f: impl FnOnce(&mut Inner) -> T + Send) -> T {
        py.detach(|| f(&mut self.inner.write().unwrap_or_else(PoisonError::into_inner)))
    }

    /// The plan and the seconds the core took for it (the binding's conversions apart).
    /// Under our rules the landscape is fixed and plans share the map; the paper's aims
    /// its landscape at each goal, so its plans take turns.
    fn plan_or_raise(&self, py: Python<'_>, start: (i64, i64), goal: (i64, i64)) -> PyResult<(core::plan::Plan, f64)> {
        let (s, g) = (self.end(py, "start", start)?, self.end(py, "goal", goal)?);
        let lock = &self.inner;
        let (plan, time_s) = py
            .detach(|| {
                let t = std::time::Instant::now();
                let shared = {
                    let m = lock.read().unwrap_or_else(PoisonError::into_inner);
                    let ready = m.set.params().safety_landscape && m.index.follows(&m.set);
                    ready.then(|| core::plan::plan_shared(&m.set, &m.index, &m.landscape, s, g))
                };
                let plan = match shared {
                    Some(p) => p,
                    None => {
                        let mut m = lock.write().unwrap_or_else(PoisonError::into_inner);
                        let Inner { set, landscape, index } = &mut *m;
                        // the paper's landscape is the goal's field (7): aimed at it first
                        set.aim(landscape, &[g])?;
                        core::plan::plan(set, index, landscape, s, g)
                    }
                };
                Ok::<_, core::Error>((plan, t.elapsed().as_secs_f64()))
            })
            .py(py)?;
        plan.map(|p| (p, time_s)).map_err(|f| plan_to_py(py, f, s, g))
    }
}

/// The planning grid of `blocked`, its safety landscape (solved without the GIL) and the
/// feature parameters, from a `FeatureMap`'s arguments.
fn landscape_of(
    py: Python<'_>,
    blocked: PyReadonlyArray2<'_, bool>,
    params: Option<&Bound<'_, PyAny>>,
    features: Option<&Bound<'_, PyAny>>,
    margin: bool,
) -> PyResult<(core::Grid, core::Field, core::features::FeatureParams)> {
    let fp = field_params(py, params)?;
    let features = feature_params(py, features)?;
    let g = grid_from(py, blocked, 1.0, (0.0, 0.0))?;
    let landscape = py
        .detach(|| {
            let mut f = core::field::safety_field(&g, fp)?;
            // ours: the ring closes no passage the robot fits through
            if features.safety_landscape {
                f.fit_ring(margin);
            }
            Ok::<_, core::Error>(f)
        })
        .py(py)?;
    Ok((g, landscape, features))
}

#[pymethods]
impl FeatureMap {
    /// An empty feature map. `blocked` is the planning grid (already inflated); `params`
    /// the field parameters of the safety landscape (sigma and beta set its clearance),
    /// a `FieldParams` or a dict; `features` the channel thresholds and switches, a
    /// `FeatureParams` or a dict (th_theta_deg, th1, th2 in cells, ...); `margin`: the
    /// robot has a radius, so under our safety landscape its ring is at least a cell
    /// beside every obstacle (a point robot needs none).
    #[new]
    #[pyo3(signature = (blocked, params=None, features=None, *, margin=false))]
    fn new(
        py: Python<'_>,
        blocked: PyReadonlyArray2<'_, bool>,
        params: Option<&Bound<'_, PyAny>>,
        features: Option<&Bound<'_, PyAny>>,
        margin: bool,
    ) -> PyResult<Self> {
        let (g, landscape, features) = landscape_of(py, blocked, params, features, margin)?;
        let set = core::features::FeatureSet::new(g.width(), g.height(), features).py(py)?;
        Ok(Self::of(Inner {
            set,
            landscape,
            index: core::plan::PlanIndex::new(),
        }))
    }

    /// A feature map made of the given neuron cells, in order (loading a saved or edited
    /// map): the matrix and the representation are rebuilt against the landscape.
    #[staticmethod]
    #[pyo3(signature = (blocked, cells, params=None, features=None, *, margin=false))]
    fn from_neurons(
        py: Python<'_>,
        blocked: PyReadonlyArray2<'_, bool>,
        cells: Vec<(i64, i64)>,
        params: Option<&Bound<'_, PyAny>>,
        features: Option<&Bound<'_, PyAny>>,
        margin: bool,
    ) -> PyResult<Self> {
        let (g, landscape, features) = landscape_of(py, blocked, params, features, margin)?;
        let neurons = crate::convert::cells(py, g.width(), g.height(), "feature neuron", &cells)?;
        let set = py
            .detach(|| core::features::FeatureSet::from_neurons(g.width(), g.height(), features, &landscape, &neurons))
            .py(py)?;
        Ok(Self::of(Inner {
            set,
            landscape,
            index: core::plan::PlanIndex::new(),
        }))
    }

    /// Offers a pose to Algorithm 2's channels: the cell entered and the headings
    /// (radians) into and out of it. Returns whether the set changed.
    fn offer(&self, py: Python<'_>, at: (i64, i64), theta_prev: f64, theta_cur: f64) -> PyResult<bool> {
        let c = self.end(py, "cell", at)?;
        let o = self.write(py, |m| m.set.offer(&m.landscape, c, theta_prev, theta_cur));
        Ok(o.added || o.replaced || o.removed > 0)
    }

    /// Feature neurons as (id, i, j).
    #[getter]
    fn neurons(&self, py: Python<'_>) -> Vec<(usize, usize, usize)> {
        self.read(py, |m| {
            m.set.neurons().into_iter().map(|(id, c)| (id, c.0, c.1)).collect()
        })
    }

    /// The channel thresholds and switches.
    #[getter]
    fn params(&self, py: Python<'_>) -> FeatureParams {
        FeatureParams(self.read(py, |m| *m.set.params()))
    }

    /// The dense feature matrix L(g, h) (18) over the live neurons (in `neurons` order),
    /// in cells: their distance when connected, else 0.
    fn matrix<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let (ids, m) = self.read(py, |m| m.set.matrix());
        let n = ids.len();
        if n == 0 {
            return PyArray2::zeros(py, [0, 0], false);
        }
        to_2d(py, &m, n)
    }

    /// R_rep (17): represented cells over the cells with safety activity >= 0.
    fn representativeness(&self, py: Python<'_>) -> f64 {
        self.read(py, |m| m.set.representativeness(&m.landscape))
    }

    /// Joins the parts of the feature graph whose represented cells touch (our
    /// addition, run after learning); returns the number of neurons added.
    fn connect_components(&self, py: Python<'_>) -> usize {
        self.write(py, |m| m.set.connect_components(&m.landscape))
    }

    /// Bridges the feature graph's detours: where the cells of two neurons touch and
    /// the graph's way between them is over `ratio` times the way through the touching
    /// cells, that way becomes new neurons (our addition, run after learning); returns
    /// the number of neurons added.
    #[pyo3(signature = (ratio=1.5))]
    fn bridge_detours(&self, py: Python<'_>, ratio: f64) -> PyResult<usize> {
        if !(ratio >= 1.0 && ratio.is_finite()) {
            let v = ratio.into_pyobject(py)?;
            return Err(bad_value(py, "ratio", v.as_any(), "must be a finite number >= 1"));
        }
        Ok(self.write(py, |m| m.set.bridge_detours(&m.landscape, ratio)))
    }

    /// With the feature parameter `repair` (our addition; off in the paper's rules):
    /// `connect_components`, then `bridge_detours(1.5)`. Returns the neurons added.
    fn repair(&self, py: Python<'_>) -> usize {
        self.write(py, |m| m.set.repair(&m.landscape))
    }

    /// Builds what plans read now (the planning index: the all-pairs tables of the
    /// feature graph and the cells' sight rows, or with `corners` the corner graph;
    /// plans build them on first use otherwise), so that it can be timed as
    /// preprocessing; returns whether plans read the tables or the corner graph.
    fn prepare_planning(&self, py: Python<'_>) -> bool {
        self.write(py, |m| m.index.prepare(&m.set, &m.landscape))
    }

    /// Switches the feature parameter `corners`: plans also route through the free
    /// space's convex corners (the learned neurons stay as they are).
    fn set_corners(&self, py: Python<'_>, on: bool) {
        self.write(py, |m| m.set.set_corners(on));
    }

    /// An independent copy (the learned set and the landscape; its planning index is
    /// rebuilt on first use). A run in a changing world changes the map it plans over:
    /// run each on a copy to start every run from the same learned map.
    fn copy(&self, py: Python<'_>) -> Self {
        Self::of(self.read(py, |m| Inner {
            set: m.set.clone(),
            landscape: m.landscape.clone(),
            index: core::plan::PlanIndex::new(),
        }))
    }
    fn __copy__(&self, py: Python<'_>) -> Self {
        self.copy(py)
    }

    /// Switches the feature parameter `plan_incomplete`: plans follow the feature matrix
    /// before R_rep reaches 1 (ours), or wait for R_rep = 1 as the paper's rules do (the
    /// learned neurons stay as they are).
    fn set_plan_incomplete(&self, py: Python<'_>, on: bool) {
        self.write(py, |m| m.set.set_plan_incomplete(on));
    }

    /// Whether plans also route through the free space's convex corners (asked for by
    /// the feature parameter `corners` and built: tabled up to 2896 neurons and corners,
    /// searched per query beyond, up to 2^26 edges).
    fn plans_use_corners(&self, py: Python<'_>) -> bool {
        self.read(py, |m| m.index.uses_corners(&m.set))
    }

    /// The corners in the planning graph beside the feature neurons (0 while plans use
    /// none).
    fn corner_count(&self, py: Python<'_>) -> usize {
        self.read(py, |m| m.index.corner_count(&m.set))
    }

    /// The cells in sight of any of `cells` through the landscape (a segment from its
    /// centre touching only cells with activity >= 0): what robots at those cells
    /// sensed, as a (height, width) bool array.
    fn seen_from<'py>(&self, py: Python<'py>, cells: Vec<(i64, i64)>) -> PyResult<Bound<'py, PyArray2<bool>>> {
        let (w, h) = self.size;
        let mut from = Vec::with_capacity(cells.len());
        for c in cells {
            from.push(self.end(py, "cell", c)?);
        }
        from.sort_unstable();
        from.dedup();
        let seen = self.read(py, |m| {
            let land = &m.landscape;
            let mut seen = vec![false; w * h];
            for &o in &from {
                core::visibility::visible_from(o, w, h, |c| land.activity(c) >= 0.0, |c| seen[c.1 * w + c.0] = true);
            }
            seen
        });
        Ok(to_2d(py, &seen, w))
    }

    /// Cells represented by a feature neuron.
    fn represented_by(&self, py: Python<'_>, id: usize) -> Vec<(usize, usize)> {
        self.read(py, |m| m.set.represented_by(id))
    }

    /// Safety-landscape activity (height, width).
    fn landscape<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let a = self.read(py, |m| m.landscape.activity_grid());
        to_2d(py, &a, self.size.0)
    }

    /// Plans over the feature matrix between two cells (Algorithm 3); returns
    /// (waypoints, via ids, length in cells) or raises a `PlanningError` naming the
    /// failure (`StartBlockedError`, `GoalBlockedError`, `NoPathError`).
    fn plan(&self, py: Python<'_>, start: (i64, i64), goal: (i64, i64)) -> PyResult<PlanTuple> {
        let (p, _) = self.plan_or_raise(py, start, goal)?;
        Ok((p.waypoints, p.via, p.length))
    }

    /// Like `plan`, as a dict: waypoints, via, length (cells), searched_cells (grid
    /// cells its local searches looked at; 0 for a plan over the feature graph alone),
    /// corners (waypoints that are corners of the free space, not neurons) and time_s
    /// (seconds the core planned for, the binding's conversions apart: the time a
    /// benchmark sets beside a peer that times its own search).
    fn plan_info<'py>(&self, py: Python<'py>, start: (i64, i64), goal: (i64, i64)) -> PyResult<Bound<'py, PyDict>> {
        let (p, time_s) = self.plan_or_raise(py, start, goal)?;
        let d = PyDict::new(py);
        d.set_item("waypoints", p.waypoints)?;
        d.set_item("via", p.via)?;
        d.set_item("length", p.length)?;
        d.set_item("searched_cells", p.searched_cells)?;
        d.set_item("corners", p.corners)?;
        d.set_item("time_s", time_s)?;
        Ok(d)
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        let (n, r) = self.read(py, |m| (m.set.len(), m.set.representativeness(&m.landscape)));
        format!(
            "FeatureMap({} x {}, {n} feature neurons, R_rep {r:.3})",
            self.size.0, self.size.1
        )
    }
}
