//! Thin PyO3 bindings of `flbbinn-core`: convert arrays, call the core, map errors.
//! Arrays are `(height, width)` with row 0 the bottom row of the map (y up).

use numpy::{PyArray2, PyReadonlyArray2};
use pyo3::exceptions::{PyKeyError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use flbbinn_core as core;
use flbbinn_core::sim::{ComputeModel, Door, Dynamics, MovingDisc, RobotSpec, SimConfig, Sudden, TimeModel, Trigger};
use flbbinn_core::{Error, FieldParams, Grid};

/// The one place where core errors become Python exceptions (classes in `flbbinn.errors`).
fn to_py(py: Python<'_>, e: Error) -> PyErr {
    let class = match &e {
        Error::InvalidParameter { .. } => "ParameterError",
        Error::InvalidGrid(_) => "MapError",
        Error::OutOfBounds { .. } => "OutOfMapError",
        Error::Occupied { .. } => "OccupiedError",
        Error::Unreachable { .. } => "UnreachableError",
        Error::OutOfMemory { .. } => "MapTooLargeError",
        Error::Cancelled => "CancelledError",
        Error::InvalidScenario(_) => "ScenarioError",
    };
    match py.import("flbbinn.errors").and_then(|m| m.getattr(class)) {
        Ok(cls) => match cls.call1((e.to_string(),)) {
            Ok(inst) => PyErr::from_value(inst),
            Err(err) => err,
        },
        Err(err) => err,
    }
}

fn grid_from(blocked: PyReadonlyArray2<'_, bool>, resolution_m: f64, origin_m: (f64, f64)) -> Result<Grid, Error> {
    let a = blocked.as_array();
    let (h, w) = (a.shape()[0], a.shape()[1]);
    let mask: Vec<bool> = a.iter().copied().collect();
    Grid::from_blocked(w, h, resolution_m, origin_m, mask)
}

fn params_from(d: Option<&Bound<'_, PyDict>>) -> PyResult<FieldParams> {
    let mut p = FieldParams::default();
    if let Some(d) = d {
        for (k, v) in d.iter() {
            let key: String = k.extract()?;
            let v: f64 = v.extract()?;
            match key.as_str() {
                "A" | "a" => p.a = v,
                "B" | "b" => p.b = v,
                "D" | "d" => p.d = v,
                "mu" => p.mu = v,
                "E" | "e" => p.e = v,
                "sigma" => p.sigma = v,
                "beta" => p.beta = v,
                other => return Err(PyKeyError::new_err(format!("unknown field parameter {other:?}"))),
            }
        }
    }
    Ok(p)
}

fn to_2d<'py>(py: Python<'py>, v: Vec<f64>, w: usize, h: usize) -> Bound<'py, PyArray2<f64>> {
    let rows: Vec<Vec<f64>> = v.chunks(w).map(|r| r.to_vec()).collect();
    debug_assert_eq!(rows.len(), h);
    PyArray2::from_vec2(py, &rows).expect("rectangular")
}

/// The neural field over a grid (equation (7); beta = 0 is plain BINN).
#[pyclass(module = "flbbinn._core")]
struct Field {
    inner: core::Field,
    grid: Grid,
}

#[pymethods]
impl Field {
    #[new]
    #[pyo3(signature = (blocked, params=None))]
    fn new(py: Python<'_>, blocked: PyReadonlyArray2<'_, bool>, params: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let p = params_from(params)?;
        let g = grid_from(blocked, 1.0, (0.0, 0.0)).map_err(|e| to_py(py, e))?;
        let inner = core::Field::new(&g, p).map_err(|e| to_py(py, e))?;
        Ok(Self { inner, grid: g })
    }

    /// Climbs the activity from `start` by the command-neuron rule (12): to the allowed
    /// neighbour (free, no corner cutting) with the highest activity while it beats the
    /// current cell. Returns (cells visited, whether it ended on a target).
    #[pyo3(signature = (start, max_steps=10_000_000))]
    fn climb(&self, py: Python<'_>, start: (usize, usize), max_steps: usize) -> PyResult<(Vec<(usize, usize)>, bool)> {
        self.grid
            .check_cell("start", start.0 as i64, start.1 as i64)
            .map_err(|e| to_py(py, e))?;
        let mut cells = vec![start];
        let mut c = start;
        for _ in 0..max_steps {
            if self.inner.input(c) == core::field::kernel::INPUT_TARGET {
                return Ok((cells, true));
            }
            let g = &self.grid;
            match self.inner.command_neuron(c, |_, dx, dy| g.step_allowed(c, dx, dy)) {
                Some(n) => {
                    c = n;
                    cells.push(n);
                }
                None => return Ok((cells, false)),
            }
        }
        Ok((cells, false))
    }

    /// Targets as (i, j) cells.
    fn set_targets(&mut self, py: Python<'_>, cells: Vec<(usize, usize)>) -> PyResult<()> {
        self.inner.set_targets(&cells).map_err(|e| to_py(py, e))
    }

    /// Extra inhibitory cells (other robots).
    fn set_inhibitory(&mut self, py: Python<'_>, cells: Vec<(usize, usize)>) -> PyResult<()> {
        self.inner.set_inhibitory(&cells).map_err(|e| to_py(py, e))
    }

    fn set_obstacle(&mut self, py: Python<'_>, cell: (usize, usize), blocked: bool) -> PyResult<()> {
        self.inner.set_obstacle(cell, blocked).map_err(|e| to_py(py, e))?;
        self.grid.set_blocked(cell, blocked);
        Ok(())
    }

    /// One synchronous exact step of dt_s seconds (releases the GIL).
    fn step(&mut self, py: Python<'_>, dt_s: f64) -> PyResult<()> {
        let inner = &mut self.inner;
        py.detach(|| inner.step(dt_s)).map_err(|e| to_py(py, e))
    }

    /// n synchronous steps that together advance the field by duration_s.
    fn advance(&mut self, py: Python<'_>, duration_s: f64, n: usize) -> PyResult<()> {
        let inner = &mut self.inner;
        py.detach(|| inner.advance(duration_s, n)).map_err(|e| to_py(py, e))
    }

    /// Steady state from a cold start; returns {"sweeps", "max_change", "converged"}.
    #[pyo3(signature = (tol=1e-12, max_sweeps=100_000))]
    fn solve_steady<'py>(&mut self, py: Python<'py>, tol: f64, max_sweeps: usize) -> PyResult<Bound<'py, PyDict>> {
        let inner = &mut self.inner;
        let r = py
            .detach(|| inner.solve_steady(tol, max_sweeps))
            .map_err(|e| to_py(py, e))?;
        let d = PyDict::new(py);
        d.set_item("sweeps", r.sweeps)?;
        d.set_item("max_change", r.max_change)?;
        d.set_item("converged", r.converged)?;
        Ok(d)
    }

    /// Largest steady-state residual over all neurons.
    fn residual(&self) -> f64 {
        self.inner.residual()
    }

    /// Activity (height, width); may read 0 where the true value is below 1e-308.
    fn activity<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        to_2d(py, self.inner.activity_grid(), self.inner.width(), self.inner.height())
    }

    /// ln of the positive part of the activity (height, width); -inf where <= 0.
    fn ln_positive<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        to_2d(
            py,
            self.inner.ln_positive_grid(),
            self.inner.width(),
            self.inner.height(),
        )
    }

    #[getter]
    fn neurons(&self) -> usize {
        self.inner.neurons()
    }
    #[getter]
    fn time_s(&self) -> f64 {
        self.inner.time_s()
    }
    #[getter]
    fn updates(&self) -> u64 {
        self.inner.updates()
    }
}

/// (waypoint cells, feature-neuron ids used, length in cells).
type PlanTuple = (Vec<(usize, usize)>, Vec<usize>, f64);

/// A learned feature map: feature neurons, the feature matrix and representation,
/// over the safety landscape of a grid (equation (7) with obstacles as the only inputs).
#[pyclass(module = "flbbinn._core")]
struct FeatureMap {
    set: core::features::FeatureSet,
    landscape: core::Field,
    index: core::plan::PlanIndex,
}

fn feature_params_from(d: Option<&Bound<'_, PyDict>>) -> PyResult<core::features::FeatureParams> {
    let mut p = core::features::FeatureParams::default();
    if let Some(d) = d {
        for (k, v) in d.iter() {
            let key: String = k.extract()?;
            match key.as_str() {
                "th_theta_deg" => p.th_theta_rad = v.extract::<f64>()?.to_radians(),
                "th1" => p.th1 = v.extract()?,
                "th2" => p.th2 = v.extract()?,
                "fusion_degree" => p.fusion_degree = v.extract()?,
                "chain" => p.chain = v.extract()?,
                "join_radius" => p.join_radius = v.extract()?,
                "connect_nearest" => p.connect_nearest = v.extract()?,
                "corners" => p.corners = v.extract()?,
                other => return Err(PyKeyError::new_err(format!("unknown feature parameter {other:?}"))),
            }
        }
    }
    Ok(p)
}

#[pymethods]
impl FeatureMap {
    /// `blocked` is the planning grid (already inflated); `params` the field parameters
    /// of the safety landscape (sigma and beta set its clearance); `features` the
    /// channel thresholds (th_theta_deg, th1, th2 in cells).
    #[new]
    #[pyo3(signature = (blocked, params=None, features=None))]
    fn new(
        py: Python<'_>,
        blocked: PyReadonlyArray2<'_, bool>,
        params: Option<&Bound<'_, PyDict>>,
        features: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let g = grid_from(blocked, 1.0, (0.0, 0.0)).map_err(|e| to_py(py, e))?;
        let fp = params_from(params)?;
        let landscape = py
            .detach(|| core::field::safety_field(&g, fp))
            .map_err(|e| to_py(py, e))?;
        let set = core::features::FeatureSet::new(g.width(), g.height(), feature_params_from(features)?)
            .map_err(|e| to_py(py, e))?;
        Ok(Self {
            set,
            landscape,
            index: core::plan::PlanIndex::new(),
        })
    }

    /// A feature map made of the given neuron cells, in order (loading a saved or edited
    /// map): the matrix and the representation are rebuilt against the landscape.
    #[staticmethod]
    #[pyo3(signature = (blocked, cells, params=None, features=None))]
    fn from_neurons(
        py: Python<'_>,
        blocked: PyReadonlyArray2<'_, bool>,
        cells: Vec<(usize, usize)>,
        params: Option<&Bound<'_, PyDict>>,
        features: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let g = grid_from(blocked, 1.0, (0.0, 0.0)).map_err(|e| to_py(py, e))?;
        let landscape = core::field::safety_field(&g, params_from(params)?).map_err(|e| to_py(py, e))?;
        let set = core::features::FeatureSet::from_neurons(
            g.width(),
            g.height(),
            feature_params_from(features)?,
            &landscape,
            &cells,
        )
        .map_err(|e| to_py(py, e))?;
        Ok(Self {
            set,
            landscape,
            index: core::plan::PlanIndex::new(),
        })
    }

    /// Offers a pose: the cell entered and the headings (radians) into and out of it.
    fn offer(&mut self, cell: (usize, usize), theta_prev: f64, theta_cur: f64) -> bool {
        let o = self.set.offer(&self.landscape, cell, theta_prev, theta_cur);
        o.added || o.replaced || o.removed > 0
    }

    /// Feature neurons as (id, i, j).
    #[getter]
    fn neurons(&self) -> Vec<(usize, usize, usize)> {
        self.set.neurons().into_iter().map(|(id, c)| (id, c.0, c.1)).collect()
    }

    /// The dense feature matrix over the live neurons (in `neurons` order), in cells.
    fn matrix<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let (ids, m) = self.set.matrix();
        let n = ids.len();
        let rows: Vec<Vec<f64>> = if n == 0 {
            Vec::new()
        } else {
            m.chunks(n).map(|r| r.to_vec()).collect()
        };
        if n == 0 {
            return PyArray2::zeros(py, [0, 0], false);
        }
        PyArray2::from_vec2(py, &rows).expect("square")
    }

    fn representativeness(&self) -> f64 {
        self.set.representativeness(&self.landscape)
    }

    /// Joins the parts of the feature graph whose represented cells touch (a bridge of
    /// one or two new neurons each; our addition, run after learning); returns the
    /// number of neurons added.
    fn connect_components(&mut self, py: Python<'_>) -> usize {
        let (set, landscape) = (&mut self.set, &self.landscape);
        py.detach(|| set.connect_components(landscape))
    }

    /// Bridges the feature graph's detours: where the cells of two neurons touch and
    /// the graph's way between them is over `ratio` times the way through the touching
    /// cells, that way becomes new neurons (our addition, run after learning); returns
    /// the number of neurons added.
    #[pyo3(signature = (ratio=1.5))]
    fn bridge_detours(&mut self, py: Python<'_>, ratio: f64) -> PyResult<usize> {
        if !(ratio >= 1.0 && ratio.is_finite()) {
            return Err(pyo3::exceptions::PyValueError::new_err(format!(
                "bridge_detours: ratio {ratio} must be a finite number >= 1"
            )));
        }
        let (set, landscape) = (&mut self.set, &self.landscape);
        Ok(py.detach(|| set.bridge_detours(landscape, ratio)))
    }

    /// Builds what plans read now: the all-pairs shortest-way tables of the feature
    /// graph and, for every cell, the neurons it sees and its first step toward the
    /// nearest cell that sees one (plans of an unchanged map build them otherwise), so
    /// that it can be timed as preprocessing; returns whether plans read the tables
    /// (up to 2048 neurons, and with connect_nearest = 0).
    fn prepare_planning(&mut self, py: Python<'_>) -> bool {
        let (set, landscape, index) = (&self.set, &self.landscape, &mut self.index);
        py.detach(|| index.prepare(set, landscape))
    }

    /// Switches the feature parameter `corners`: plans also route through the free
    /// space's convex corners (the learned neurons stay as they are).
    fn set_corners(&mut self, on: bool) {
        self.set.set_corners(on);
    }

    /// Whether plans also route through the free space's convex corners (asked for by
    /// the feature parameter `corners` and built: from tables up to 2048 neurons and
    /// corners, searched per query beyond, up to 2^26 edges).
    fn plans_use_corners(&self) -> bool {
        self.index.uses_corners(&self.set)
    }

    /// The corners in the planning graph beside the feature neurons (0 while plans use
    /// none).
    fn corner_count(&self) -> usize {
        self.index.corner_count(&self.set)
    }

    /// Cells represented by a feature neuron.
    fn represented_by(&self, id: usize) -> Vec<(usize, usize)> {
        self.set.represented_by(id)
    }

    /// Safety-landscape activity (height, width).
    fn landscape<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        to_2d(
            py,
            self.landscape.activity_grid(),
            self.landscape.width(),
            self.landscape.height(),
        )
    }

    /// Plans over the feature matrix between two cells; returns (waypoints, via ids,
    /// length in cells) or raises PlanningError naming the failure.
    fn plan(&mut self, py: Python<'_>, start: (usize, usize), goal: (usize, usize)) -> PyResult<PlanTuple> {
        let p = self.plan_or_raise(py, start, goal)?;
        Ok((p.waypoints, p.via, p.length))
    }

    /// Like `plan`, as a dict: waypoints, via, length (cells), searched_cells (grid
    /// cells its local searches looked at; 0 for a plan over the feature graph alone)
    /// and corners (waypoints that are corners of the free space, not neurons).
    fn plan_info<'py>(
        &mut self,
        py: Python<'py>,
        start: (usize, usize),
        goal: (usize, usize),
    ) -> PyResult<Bound<'py, PyDict>> {
        let p = self.plan_or_raise(py, start, goal)?;
        let d = PyDict::new(py);
        d.set_item("waypoints", p.waypoints)?;
        d.set_item("via", p.via)?;
        d.set_item("length", p.length)?;
        d.set_item("searched_cells", p.searched_cells)?;
        d.set_item("corners", p.corners)?;
        Ok(d)
    }
}

impl FeatureMap {
    fn plan_or_raise(
        &mut self,
        py: Python<'_>,
        start: (usize, usize),
        goal: (usize, usize),
    ) -> PyResult<core::plan::Plan> {
        use core::plan::PlanFailure;
        match core::plan::plan(&self.set, &mut self.index, &self.landscape, start, goal) {
            Ok(p) => Ok(p),
            Err(f) => {
                let (class, msg) = match f {
                    PlanFailure::StartBlocked => (
                        "StartBlockedError",
                        format!("start {start:?} is off the map or inside the safety ring of an obstacle"),
                    ),
                    PlanFailure::GoalBlocked => (
                        "GoalBlockedError",
                        format!("goal {goal:?} is off the map or inside the safety ring of an obstacle"),
                    ),
                    PlanFailure::NoPath => (
                        "NoPathError",
                        format!("no collision-free chain of feature neurons joins {start:?} and {goal:?}"),
                    ),
                };
                let cls = py.import("flbbinn.errors")?.getattr(class)?;
                Err(PyErr::from_value(cls.call1((msg,))?))
            }
        }
    }
}

/// The blocked mask inflated for a robot of radius_m (the core's one inflation rule).
#[pyfunction]
fn inflate<'py>(
    py: Python<'py>,
    blocked: PyReadonlyArray2<'_, bool>,
    resolution_m: f64,
    radius_m: f64,
) -> PyResult<Bound<'py, PyArray2<bool>>> {
    let g = grid_from(blocked, resolution_m, (0.0, 0.0)).map_err(|e| to_py(py, e))?;
    let f = g.inflated(radius_m);
    let rows: Vec<Vec<bool>> = f.blocked_mask().chunks(f.width()).map(|r| r.to_vec()).collect();
    Ok(PyArray2::from_vec2(py, &rows).expect("rectangular"))
}

/// Bytes a field over a width x height grid needs.
#[pyfunction]
fn field_memory_estimate(width: usize, height: usize) -> u64 {
    core::Field::memory_estimate(width, height)
}

/// 8-connected path distances (cells) from the sources; inf where unreachable.
#[pyfunction]
fn grid_distances<'py>(
    py: Python<'py>,
    blocked: PyReadonlyArray2<'_, bool>,
    sources: Vec<(usize, usize)>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let g = grid_from(blocked, 1.0, (0.0, 0.0)).map_err(|e| to_py(py, e))?;
    for &s in &sources {
        g.check_cell("source", s.0 as i64, s.1 as i64)
            .map_err(|e| to_py(py, e))?;
    }
    let d = py.detach(|| core::search::dijkstra::distances(&g, &sources));
    Ok(to_2d(py, d, g.width(), g.height()))
}

/// A path of cells and its length in cells.
type Polyline = (Vec<(usize, usize)>, f64);

/// The any-angle reference: the shortest polyline between the centres of `start` and
/// `goal` (cells) with cell-centre vertices and clear segments over the cells not
/// `blocked`, as (vertices, length in cells), or None when there is none.
#[pyfunction]
fn anyangle_reference(
    py: Python<'_>,
    blocked: PyReadonlyArray2<'_, bool>,
    start: (usize, usize),
    goal: (usize, usize),
) -> PyResult<Option<Polyline>> {
    let g = grid_from(blocked, 1.0, (0.0, 0.0)).map_err(|e| to_py(py, e))?;
    for (what, c) in [("start", start), ("goal", goal)] {
        g.check_cell(what, c.0 as i64, c.1 as i64).map_err(|e| to_py(py, e))?;
    }
    let free: Vec<bool> = (0..g.len()).map(|k| !g.is_blocked(g.cell_of(k))).collect();
    let (w, h) = (g.width(), g.height());
    Ok(py.detach(|| core::search::anyangle::shortest(w, h, &free, start, goal)))
}

fn item<'py>(d: &Bound<'py, PyDict>, k: &str, what: &str) -> PyResult<Bound<'py, PyAny>> {
    d.get_item(k)?
        .ok_or_else(|| PyKeyError::new_err(format!("{what} needs {k:?}")))
}

/// The changing obstacles from their dict form (see `simulate`).
fn dynamics_from(d: &Bound<'_, PyDict>) -> PyResult<Dynamics> {
    let mut out = Dynamics {
        lookahead_s: match d.get_item("lookahead_s")? {
            Some(v) => v.extract()?,
            None => 1.0,
        },
        ..Dynamics::default()
    };
    let list = |k: &str| -> PyResult<Vec<Bound<'_, PyDict>>> {
        match d.get_item(k)? {
            Some(v) => v.extract(),
            None => Ok(Vec::new()),
        }
    };
    for m in list("discs")? {
        out.discs.push(MovingDisc {
            from_m: item(&m, "from_m", "a disc")?.extract()?,
            to_m: item(&m, "to_m", "a disc")?.extract()?,
            speed_mps: item(&m, "speed_mps", "a disc")?.extract()?,
            lambda_m2: item(&m, "lambda_m2", "a disc")?.extract()?,
            start_s: m.get_item("start_s")?.map_or(Ok(0.0), |v| v.extract())?,
        });
    }
    for s in list("sudden")? {
        let trigger = if let Some(t) = s.get_item("at_s")? {
            Trigger::At(t.extract()?)
        } else if let Some(l) = s.get_item("line_m")? {
            let (a, b): ((f64, f64), (f64, f64)) = l.extract()?;
            Trigger::Line(a, b)
        } else if let Some(r) = s.get_item("region_m")? {
            let (a, b): ((f64, f64), (f64, f64)) = r.extract()?;
            Trigger::Region(a, b)
        } else {
            return Err(PyKeyError::new_err("a sudden obstacle needs at_s, line_m or region_m"));
        };
        out.sudden.push(Sudden {
            cells: item(&s, "cells", "a sudden obstacle")?.extract()?,
            trigger,
        });
    }
    for door in list("doors")? {
        out.doors.push(Door {
            cells: item(&door, "cells", "a door")?.extract()?,
            open: door.get_item("open")?.map_or(Ok(true), |v| v.extract())?,
            toggles: door.get_item("toggles_s")?.map_or(Ok(Vec::new()), |v| v.extract())?,
        });
    }
    Ok(out)
}

/// The cells (a (height, width) bool array) the changing obstacles of `dynamics` (the
/// dict form of `simulate`) cover at time `t`, with `appeared` telling which sudden
/// obstacles have appeared and `doors_open` which doors are open (from a run's world
/// events): the world the collision checker reads, for figures.
#[pyfunction]
#[pyo3(signature = (width, height, resolution_m, origin_m, dynamics, t, appeared, doors_open))]
fn dynamic_cover<'py>(
    py: Python<'py>,
    width: usize,
    height: usize,
    resolution_m: f64,
    origin_m: (f64, f64),
    dynamics: &Bound<'py, PyDict>,
    t: f64,
    appeared: Vec<bool>,
    doors_open: Vec<bool>,
) -> PyResult<Bound<'py, PyArray2<bool>>> {
    let g = Grid::new(width, height, resolution_m, origin_m).map_err(|e| to_py(py, e))?;
    let d = dynamics_from(dynamics)?;
    d.validate(&g).map_err(|e| to_py(py, e))?;
    if appeared.len() != d.sudden.len() || doors_open.len() != d.doors.len() {
        return Err(PyValueError::new_err(format!(
            "{} appeared flags for {} sudden obstacles, {} door states for {} doors",
            appeared.len(),
            d.sudden.len(),
            doors_open.len(),
            d.doors.len()
        )));
    }
    let state = core::sim::WorldState { appeared, doors_open };
    let mut mask = vec![false; width * height];
    for k in d.cover(&g, t, 0.0, &state) {
        mask[k] = true;
    }
    let rows: Vec<Vec<bool>> = mask.chunks(width).map(|r| r.to_vec()).collect();
    PyArray2::from_vec2(py, &rows).map_err(|e| PyValueError::new_err(e.to_string()))
}

/// Runs a rescue simulation. `robots` is a list of dicts with start_m, speed_mps,
/// radius_m and optionally fail_at_s; `targets` a list of (x, y) in metres; `time` a dict with
/// control_period_s, max_time_s and updates_per_s, neuron_updates_per_s or steady
/// (True: fields solved to their steady state before the robots move). With a
/// feature_map, `learn` offers the robots' BINN poses to it and `plan` makes the robots
/// follow feature-matrix plans (falling back to BINN where the graph has no path).
/// `dynamics` holds the changing obstacles: `discs` (from_m, to_m, speed_mps,
/// lambda_m2, start_s), `sudden` (cells and one of at_s, line_m, region_m), `doors`
/// (cells, open, toggles_s) and `lookahead_s`; with it, the feature map's landscape
/// and set follow the world and are left as it ended.
#[pyfunction]
#[pyo3(signature = (blocked, resolution_m, origin_m, robots, targets, params=None, time=None, stall_timeout_s=5.0, robot_margin_m=0.05, progress=None, feature_map=None, learn=true, plan=false, dynamics=None))]
#[allow(clippy::too_many_arguments)]
fn simulate<'py>(
    py: Python<'py>,
    blocked: PyReadonlyArray2<'_, bool>,
    resolution_m: f64,
    origin_m: (f64, f64),
    robots: Vec<Bound<'py, PyDict>>,
    targets: Vec<(f64, f64)>,
    params: Option<&Bound<'py, PyDict>>,
    time: Option<&Bound<'py, PyDict>>,
    stall_timeout_s: f64,
    robot_margin_m: f64,
    progress: Option<Bound<'py, PyAny>>,
    feature_map: Option<Bound<'py, FeatureMap>>,
    learn: bool,
    plan: bool,
    dynamics: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let dynamics = dynamics.map(dynamics_from).transpose()?.unwrap_or_default();
    if plan && feature_map.is_none() {
        return Err(PyValueError::new_err("plan=True needs a feature_map"));
    }
    let grid = grid_from(blocked, resolution_m, origin_m).map_err(|e| to_py(py, e))?;
    let mut specs = Vec::new();
    for r in &robots {
        let get = |k: &str| -> PyResult<Bound<'py, PyAny>> {
            r.get_item(k)?
                .ok_or_else(|| PyKeyError::new_err(format!("robot needs {k:?}")))
        };
        specs.push(RobotSpec {
            start_m: get("start_m")?.extract()?,
            speed_mps: get("speed_mps")?.extract()?,
            radius_m: get("radius_m")?.extract()?,
            fail_at_s: match r.get_item("fail_at_s")? {
                Some(v) if !v.is_none() => Some(v.extract()?),
                _ => None,
            },
        });
    }
    let mut tm = TimeModel::default();
    if let Some(t) = time {
        if let Some(v) = t.get_item("control_period_s")? {
            tm.control_period_s = v.extract()?;
        }
        if let Some(v) = t.get_item("max_time_s")? {
            tm.max_time_s = v.extract()?;
        }
        if let Some(v) = t.get_item("updates_per_s")? {
            tm.compute = ComputeModel::UpdatesPerSecond(v.extract()?);
        }
        if let Some(v) = t.get_item("neuron_updates_per_s")? {
            tm.compute = ComputeModel::NeuronUpdatesPerSecond(v.extract()?);
        }
        if let Some(v) = t.get_item("steady")? {
            if v.extract::<bool>()? {
                let tolerance = match t.get_item("steady_tolerance")? {
                    Some(v) => v.extract()?,
                    None => ComputeModel::STEADY_TOLERANCE,
                };
                tm.compute = ComputeModel::Steady { tolerance };
            }
        }
    }
    let config = SimConfig {
        field: params_from(params)?,
        time: tm,
        stall_timeout_s,
        robot_margin_m,
    };
    let mut py_err: Option<PyErr> = None;
    let mut last_report = -1.0;
    let mut fm = feature_map.as_ref().map(|f| f.borrow_mut());
    let mut learning = fm.as_deref_mut().map(|f| core::sim::Features {
        set: &mut f.set,
        index: &mut f.index,
        landscape: &mut f.landscape,
        learn,
        plan,
        history: Vec::new(),
        changes: Vec::new(),
        recorded: Default::default(),
    });
    let problem = core::sim::Problem::new(&grid, &specs, &targets, &config).with_dynamics(&dynamics);
    let result = core::sim::run(&problem, learning.as_mut(), |p| {
        let Some(cb) = &progress else { return true };
        // report about once a simulated second, and let Ctrl-C through
        if p.time_s - last_report < 1.0 && p.rescued < p.targets {
            return true;
        }
        last_report = p.time_s;
        if let Err(e) = py.check_signals() {
            py_err = Some(e);
            return false;
        }
        match cb.call1((p.time_s, p.max_time_s, p.rescued, p.targets)) {
            Ok(v) => v.is_none() || v.extract::<bool>().unwrap_or(true),
            Err(e) => {
                py_err = Some(e);
                false
            }
        }
    });
    if let Some(e) = py_err {
        return Err(e);
    }
    let (o, timings) = result.map_err(|e| to_py(py, e))?;
    let d = outcome_to_dict(py, &o, &timings)?;
    if let Some(l) = learning {
        d.set_item(
            "representativeness",
            l.history.iter().map(|&(t, r, n)| (t, r, n)).collect::<Vec<_>>(),
        )?;
        d.set_item(
            "feature_changes",
            l.changes.iter().map(|&(t, id, c)| (t, id, c)).collect::<Vec<_>>(),
        )?;
    }
    Ok(d)
}

fn outcome_to_dict<'py>(
    py: Python<'py>,
    o: &core::sim::Outcome,
    timings: &core::sim::Timings,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let robots = PyList::empty(py);
    for r in &o.robots {
        let rd = PyDict::new(py);
        rd.set_item(
            "trajectory",
            r.trajectory.iter().map(|&(t, x, y)| vec![t, x, y]).collect::<Vec<_>>(),
        )?;
        rd.set_item("rescued", r.rescued.clone())?;
        rd.set_item("path_length_m", r.path_length_m)?;
        rd.set_item("mission_time_s", r.mission_time_s)?;
        rd.set_item("idle_time_s", r.idle_time_s)?;
        rd.set_item("stalls", r.stalls)?;
        rd.set_item("failed_at_s", r.failed_at_s)?;
        robots.append(rd)?;
    }
    d.set_item("robots", robots)?;
    let targets = PyList::empty(py);
    for t in &o.targets {
        let td = PyDict::new(py);
        td.set_item("position_m", t.position_m)?;
        td.set_item("rescued_by", t.rescued_by)?;
        td.set_item("time_s", t.time_s)?;
        td.set_item("first_assigned_to", t.first_assigned_to)?;
        targets.append(td)?;
    }
    d.set_item("targets", targets)?;
    let cols = PyList::empty(py);
    for c in &o.collisions {
        let cd = PyDict::new(py);
        cd.set_item("time_s", c.time_s)?;
        cd.set_item("robot", c.robot)?;
        cd.set_item("other", c.other)?;
        cd.set_item("distance_m", c.distance_m)?;
        cols.append(cd)?;
    }
    d.set_item("collisions", cols)?;
    let evs = PyList::empty(py);
    for e in &o.events {
        let ed = PyDict::new(py);
        ed.set_item("time_s", e.time_s)?;
        ed.set_item("kind", e.kind.name())?;
        ed.set_item("robot", e.robot)?;
        ed.set_item("target", e.target)?;
        ed.set_item("detail", e.detail())?;
        event_fields(&ed, &e.kind)?;
        evs.append(ed)?;
    }
    d.set_item("events", evs)?;
    d.set_item("success", o.success)?;
    d.set_item("end_time_s", o.end_time_s)?;
    d.set_item("min_clearance_m", o.min_clearance_m)?;
    d.set_item("neurons", o.neurons)?;
    d.set_item("fields", o.fields)?;
    d.set_item("neuron_updates", o.neuron_updates)?;
    d.set_item("compute_time_s", timings.compute_s)?;
    d.set_item("distance_m", o.distance_m.clone())?;
    d.set_item("optimal_assignment", o.optimal_assignment.clone())?;
    d.set_item("optimal_cost_m", o.optimal_cost_m)?;
    d.set_item("activity_cost_m", o.activity_cost_m)?;
    Ok(d)
}

/// The typed fields of an event beside its words: `cell` of a stall; `other` and
/// `distance_m` of a collision; `segments`, `neurons` and `length_m` of a plan; `cause`
/// of a fallback (the plan failure's name, or "kept_failing"); and, of a world change,
/// `change` ("sudden", "door" or "disc") with `index` and `open` (a door), `moving` and
/// `at_m` (a disc) or `cells` (a sudden obstacle).
fn event_fields(d: &Bound<'_, PyDict>, kind: &core::sim::EventKind) -> PyResult<()> {
    use core::sim::{EventKind as K, FallbackCause, WorldChange as W};
    match kind {
        K::Assigned | K::Pursue | K::Rescued | K::Failure => {}
        K::Stall { cell } => d.set_item("cell", *cell)?,
        K::Collision { other, distance_m } => {
            d.set_item("other", *other)?;
            d.set_item("distance_m", *distance_m)?;
        }
        K::Plan {
            segments,
            neurons,
            length_m,
        } => {
            d.set_item("segments", *segments)?;
            d.set_item("neurons", *neurons)?;
            d.set_item("length_m", *length_m)?;
        }
        K::Fallback { cause } => {
            let name = match cause {
                FallbackCause::Plan(core::plan::PlanFailure::StartBlocked) => "start_blocked",
                FallbackCause::Plan(core::plan::PlanFailure::GoalBlocked) => "goal_blocked",
                FallbackCause::Plan(core::plan::PlanFailure::NoPath) => "no_path",
                FallbackCause::KeptFailing => "kept_failing",
            };
            d.set_item("cause", name)?;
        }
        K::World(w) => match *w {
            W::SuddenAppeared { index, cells } => {
                d.set_item("change", "sudden")?;
                d.set_item("index", index)?;
                d.set_item("cells", cells)?;
            }
            W::Door { index, open } => {
                d.set_item("change", "door")?;
                d.set_item("index", index)?;
                d.set_item("open", open)?;
            }
            W::Disc { index, moving, at_m } => {
                d.set_item("change", "disc")?;
                d.set_item("index", index)?;
                d.set_item("moving", moving)?;
                d.set_item("at_m", at_m)?;
            }
        },
    }
    Ok(())
}

/// Field update benchmark: `repeats` synchronous steps on a free width x height field
/// that has settled around one target; returns the seconds of each update.
#[pyfunction]
fn bench_field_update(
    py: Python<'_>,
    width: usize,
    height: usize,
    repeats: usize,
    threads: usize,
) -> PyResult<Vec<f64>> {
    let g = Grid::new(width, height, 1.0, (0.0, 0.0)).map_err(|e| to_py(py, e))?;
    let mut f = core::Field::new(&g, FieldParams::default()).map_err(|e| to_py(py, e))?;
    f.set_targets(&[(width / 2, height / 2)]).map_err(|e| to_py(py, e))?;
    // start from a settled field so every neuron takes the regular (linear) path
    f.solve_steady(0.0, 2).map_err(|e| to_py(py, e))?;
    let pool = rayon_pool(threads)?;
    let times = py.detach(|| {
        pool.install(|| {
            f.step(0.1).ok();
            (0..repeats)
                .map(|_| {
                    let t = std::time::Instant::now();
                    f.step(0.1).ok();
                    t.elapsed().as_secs_f64()
                })
                .collect()
        })
    });
    Ok(times)
}

/// Memory bandwidth of this machine: copies a `bytes`-sized f64 buffer `repeats` times
/// on `threads` threads; returns bytes moved (read + written) per second.
#[pyfunction]
fn bench_memory_bandwidth(py: Python<'_>, bytes: usize, repeats: usize, threads: usize) -> PyResult<f64> {
    use core::rayon::prelude::*;
    let n = bytes / 8;
    let src: Vec<f64> = (0..n).map(|i| i as f64).collect();
    let mut dst = vec![0.0f64; n];
    let pool = rayon_pool(threads)?;
    let chunk = n.div_ceil(threads.max(1) * 8).max(1);
    let secs = py.detach(|| {
        pool.install(|| {
            let run = |dst: &mut Vec<f64>| {
                dst.par_chunks_mut(chunk)
                    .zip(src.par_chunks(chunk))
                    .for_each(|(d, s)| d.copy_from_slice(s));
            };
            run(&mut dst);
            let t = std::time::Instant::now();
            for _ in 0..repeats {
                run(&mut dst);
            }
            t.elapsed().as_secs_f64()
        })
    });
    std::hint::black_box(&dst);
    Ok((2 * n * 8 * repeats) as f64 / secs)
}

fn rayon_pool(threads: usize) -> PyResult<core::rayon::ThreadPool> {
    core::rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Field>()?;
    m.add_class::<FeatureMap>()?;
    m.add_function(wrap_pyfunction!(field_memory_estimate, m)?)?;
    m.add_function(wrap_pyfunction!(grid_distances, m)?)?;
    m.add_function(wrap_pyfunction!(anyangle_reference, m)?)?;
    m.add_function(wrap_pyfunction!(inflate, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(dynamic_cover, m)?)?;
    m.add_function(wrap_pyfunction!(bench_field_update, m)?)?;
    m.add_function(wrap_pyfunction!(bench_memory_bandwidth, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
