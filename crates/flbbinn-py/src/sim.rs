//! The rescue simulation (`flbbinn_core::sim`): its configuration as classes with
//! keyword constructors (`Robot`, `TimeModel`, `SimConfig`, `Disc`, `Sudden`, `Door`,
//! `Dynamics`), `simulate`, and its typed `Outcome`.

use numpy::{PyArray2, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::convert::{grid_from, to_2d};
use crate::errors::{bad_value, IntoPy, ScenarioError};
use crate::features::FeatureMap;
use crate::params::field_params;
use flbbinn_core as core;
use flbbinn_core::sim::{ComputeModel, Trigger};
use flbbinn_core::Grid;

/// A robot: an omnidirectional point with a disc footprint, from rest at `start_m`
/// (world metres); with `fail_at_s` it breaks down then.
#[pyclass(module = "flbbinn._core", name = "Robot", eq, from_py_object)]
#[derive(Clone, PartialEq)]
pub struct Robot(pub core::sim::RobotSpec);

#[pymethods]
impl Robot {
    #[new]
    #[pyo3(signature = (start_m, *, speed_mps = 1.0, radius_m = 0.0, fail_at_s = None))]
    fn new(
        py: Python<'_>,
        start_m: (f64, f64),
        speed_mps: f64,
        radius_m: f64,
        fail_at_s: Option<f64>,
    ) -> PyResult<Self> {
        let r = core::sim::RobotSpec {
            start_m,
            speed_mps,
            radius_m,
            fail_at_s,
        };
        r.check().py(py)?;
        Ok(Self(r))
    }
    #[getter]
    fn start_m(&self) -> (f64, f64) {
        self.0.start_m
    }
    #[getter]
    fn speed_mps(&self) -> f64 {
        self.0.speed_mps
    }
    #[getter]
    fn radius_m(&self) -> f64 {
        self.0.radius_m
    }
    #[getter]
    fn fail_at_s(&self) -> Option<f64> {
        self.0.fail_at_s
    }
    fn __repr__(&self) -> String {
        let r = &self.0;
        format!(
            "Robot(start_m={:?}, speed_mps={}, radius_m={}, fail_at_s={:?})",
            r.start_m, r.speed_mps, r.radius_m, r.fail_at_s
        )
    }
}

/// The time model: a control period, and how many field updates fit in it (a fixed
/// `updates_per_s`, a `neuron_updates_per_s` budget shared by all fields, or `steady`:
/// fields solved to their steady state, to `steady_tolerance`).
#[pyclass(module = "flbbinn._core", name = "TimeModel", eq, from_py_object)]
#[derive(Clone, PartialEq)]
pub struct TimeModel(pub core::sim::TimeModel);

#[pymethods]
impl TimeModel {
    #[new]
    #[pyo3(signature = (*, control_period_s = 0.1, max_time_s = 600.0, updates_per_s = None, neuron_updates_per_s = None, steady = false, steady_tolerance = None, steady_where_read = false))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        control_period_s: f64,
        max_time_s: f64,
        updates_per_s: Option<f64>,
        neuron_updates_per_s: Option<f64>,
        steady: bool,
        steady_tolerance: Option<f64>,
        steady_where_read: bool,
    ) -> PyResult<Self> {
        let chosen = [updates_per_s.is_some(), neuron_updates_per_s.is_some(), steady];
        if chosen.iter().filter(|&&c| c).count() > 1 {
            return Err(ScenarioError::new_err(
                "give one of updates_per_s, neuron_updates_per_s and steady",
            ));
        }
        if steady_tolerance.is_some() && !steady {
            return Err(ScenarioError::new_err(
                "steady_tolerance applies only with steady: true",
            ));
        }
        if steady_where_read && !steady {
            return Err(ScenarioError::new_err(
                "steady_where_read applies only with steady: true",
            ));
        }
        let compute = if steady {
            ComputeModel::Steady {
                tolerance: steady_tolerance.unwrap_or(ComputeModel::STEADY_TOLERANCE),
                where_read: steady_where_read,
            }
        } else if let Some(b) = neuron_updates_per_s {
            ComputeModel::NeuronUpdatesPerSecond(b)
        } else {
            ComputeModel::UpdatesPerSecond(updates_per_s.unwrap_or(20.0))
        };
        let t = core::sim::TimeModel {
            control_period_s,
            compute,
            max_time_s,
        };
        core::sim::SimConfig {
            time: t,
            ..Default::default()
        }
        .validate()
        .py(py)?;
        Ok(Self(t))
    }
    #[getter]
    fn control_period_s(&self) -> f64 {
        self.0.control_period_s
    }
    #[getter]
    fn max_time_s(&self) -> f64 {
        self.0.max_time_s
    }
    /// The compute model as (kind, value): ("updates_per_s", rate), ("neuron_updates_per_s",
    /// budget) or ("steady", tolerance).
    #[getter]
    fn compute(&self) -> (&'static str, f64) {
        match self.0.compute {
            ComputeModel::UpdatesPerSecond(r) => ("updates_per_s", r),
            ComputeModel::NeuronUpdatesPerSecond(b) => ("neuron_updates_per_s", b),
            ComputeModel::Steady { tolerance, .. } => ("steady", tolerance),
        }
    }
    /// Whether steady fields are solved only where robots read them (our addition).
    #[getter]
    fn steady_where_read(&self) -> bool {
        matches!(self.0.compute, ComputeModel::Steady { where_read: true, .. })
    }
    fn __repr__(&self) -> String {
        format!(
            "TimeModel(control_period_s={}, max_time_s={}, compute={:?})",
            self.0.control_period_s, self.0.max_time_s, self.0.compute
        )
    }
}

/// Everything a run needs besides the map, robots and targets: the field's parameters
/// (a `FieldParams` or a dict), the time model, the stall timeout, the gap kept
/// between robot footprints, the deadlock check (`deadlock_timeout_s`) and how a
/// deadlock is resolved (`deadlocks`, ours: "reassign", the waiting robots give their
/// targets back at once for the allocation to give again; "swap" the robots' targets,
/// else yield; "yield" into a side cell; "off": found and reported only), the
/// livelock check (`livelock_timeout_s`: moving this long on a pursuit without coming
/// nearer the target; the robot gives it back unless `deadlocks` is "off"), and how
/// targets are given to robots: `allocation`
/// "activity" (the paper's comparison, equations (9)-(11)), "auction" (the sequential
/// single-item auction) or "routes" (`routes`: one list of target indices a robot, in
/// the order to take them; a target in none is auctioned).
#[pyclass(module = "flbbinn._core", name = "SimConfig", eq, from_py_object)]
#[derive(Clone, PartialEq)]
pub struct SimConfig(pub core::sim::SimConfig);

#[pymethods]
impl SimConfig {
    #[new]
    #[pyo3(signature = (*, params = None, time = None, stall_timeout_s = 5.0, robot_margin_m = 0.05, allocation = "activity", routes = None, deadlock_timeout_s = 1.0, deadlocks = "reassign", livelock_timeout_s = 10.0))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        params: Option<&Bound<'_, PyAny>>,
        time: Option<TimeModel>,
        stall_timeout_s: f64,
        robot_margin_m: f64,
        allocation: &str,
        routes: Option<Vec<Vec<usize>>>,
        deadlock_timeout_s: f64,
        deadlocks: &str,
        livelock_timeout_s: f64,
    ) -> PyResult<Self> {
        let deadlocks = match deadlocks {
            "swap" => core::sim::DeadlockRule::Swap,
            "yield" => core::sim::DeadlockRule::Yield,
            "off" => core::sim::DeadlockRule::Off,
            "reassign" => core::sim::DeadlockRule::Reassign,
            other => {
                let v = other.into_pyobject(py)?;
                return Err(bad_value(
                    py,
                    "deadlocks",
                    v.as_any(),
                    "one of swap, yield, reassign, off",
                ));
            }
        };
        let allocation = match (allocation, routes) {
            ("activity", None) => core::sim::Allocation::Activity,
            ("auction", None) => core::sim::Allocation::Auction,
            ("routes", Some(r)) => core::sim::Allocation::Routes(r),
            ("routes", None) => return Err(ScenarioError::new_err("allocation 'routes' needs routes")),
            ("activity" | "auction", Some(_)) => {
                return Err(ScenarioError::new_err(format!(
                    "routes are given only with allocation 'routes' (not {allocation:?})"
                )))
            }
            (other, _) => {
                let v = other.into_pyobject(py)?;
                return Err(bad_value(
                    py,
                    "allocation",
                    v.as_any(),
                    "one of activity, auction, routes",
                ));
            }
        };
        let c = core::sim::SimConfig {
            field: field_params(py, params)?,
            time: time.map(|t| t.0).unwrap_or_default(),
            stall_timeout_s,
            robot_margin_m,
            allocation,
            deadlock_timeout_s,
            deadlocks,
            livelock_timeout_s,
        };
        c.validate().py(py)?;
        Ok(Self(c))
    }
    /// "activity", "auction" or "routes".
    #[getter]
    fn allocation(&self) -> &'static str {
        self.0.allocation.name()
    }
    /// "reassign", "swap", "yield" or "off".
    #[getter]
    fn deadlocks(&self) -> &'static str {
        self.0.deadlocks.name()
    }
    fn __repr__(&self) -> String {
        format!("SimConfig({:?})", self.0)
    }
}

/// A moving disc, equation (6): its centre leaves `from_m` at `start_s` and moves at
/// `speed_mps` to `to_m`, where it stops; a cell centre is inside while
/// |p - c|^2 / lambda_m2 < 1.
#[pyclass(module = "flbbinn._core", name = "Disc", eq, from_py_object)]
#[derive(Clone, PartialEq)]
pub struct Disc(pub core::sim::MovingDisc);

#[pymethods]
impl Disc {
    #[new]
    #[pyo3(signature = (from_m, to_m, *, speed_mps, lambda_m2, start_s = 0.0))]
    fn new(from_m: (f64, f64), to_m: (f64, f64), speed_mps: f64, lambda_m2: f64, start_s: f64) -> Self {
        Self(core::sim::MovingDisc {
            from_m,
            to_m,
            speed_mps,
            lambda_m2,
            start_s,
        })
    }
    fn __repr__(&self) -> String {
        format!("Disc({:?})", self.0)
    }
}

/// A sudden obstacle: `cells` that appear at `at_s`, or when a robot crosses the
/// segment `line_m` or enters the box `region_m` (exactly one of the three).
#[pyclass(module = "flbbinn._core", name = "Sudden", eq, from_py_object)]
#[derive(Clone, PartialEq)]
pub struct Sudden(pub core::sim::Sudden);

type Segment = ((f64, f64), (f64, f64));

#[pymethods]
impl Sudden {
    #[new]
    #[pyo3(signature = (cells, *, at_s = None, line_m = None, region_m = None))]
    fn new(
        cells: Vec<(usize, usize)>,
        at_s: Option<f64>,
        line_m: Option<Segment>,
        region_m: Option<Segment>,
    ) -> PyResult<Self> {
        let trigger = match (at_s, line_m, region_m) {
            (Some(t), None, None) => Trigger::At(t),
            (None, Some((a, b)), None) => Trigger::Line(a, b),
            (None, None, Some((a, b))) => Trigger::Region(a, b),
            _ => {
                return Err(ScenarioError::new_err(
                    "a sudden obstacle needs exactly one of at_s, line_m and region_m",
                ))
            }
        };
        Ok(Self(core::sim::Sudden { cells, trigger }))
    }
    fn __repr__(&self) -> String {
        format!("Sudden({} cells, {:?})", self.0.cells.len(), self.0.trigger)
    }
}

/// A door: `cells` that are blocked while it is closed; it starts `open` (or not) and
/// toggles at each time of `toggles_s`.
#[pyclass(module = "flbbinn._core", name = "Door", eq, from_py_object)]
#[derive(Clone, PartialEq)]
pub struct Door(pub core::sim::Door);

#[pymethods]
impl Door {
    #[new]
    #[pyo3(signature = (cells, *, open = true, toggles_s = Vec::new()))]
    fn new(cells: Vec<(usize, usize)>, open: bool, toggles_s: Vec<f64>) -> Self {
        Self(core::sim::Door {
            cells,
            open,
            toggles: toggles_s,
        })
    }
    fn __repr__(&self) -> String {
        format!(
            "Door({} cells, open={}, toggles_s={:?})",
            self.0.cells.len(),
            self.0.open,
            self.0.toggles
        )
    }
}

/// Every changing obstacle of a run. Moving discs block the planning grid over the way
/// their centre covers in the next `lookahead_s`.
#[pyclass(module = "flbbinn._core", name = "Dynamics", eq, from_py_object)]
#[derive(Clone, PartialEq)]
pub struct Dynamics(pub core::sim::Dynamics);

#[pymethods]
impl Dynamics {
    #[new]
    #[pyo3(signature = (*, discs = Vec::new(), sudden = Vec::new(), doors = Vec::new(), lookahead_s = 1.0))]
    fn new(discs: Vec<Disc>, sudden: Vec<Sudden>, doors: Vec<Door>, lookahead_s: f64) -> Self {
        Self(core::sim::Dynamics {
            discs: discs.into_iter().map(|d| d.0).collect(),
            sudden: sudden.into_iter().map(|s| s.0).collect(),
            doors: doors.into_iter().map(|d| d.0).collect(),
            lookahead_s,
        })
    }

    /// The cells (a `(height, width)` bool array) the changing obstacles cover at time
    /// `t` on a map of `shape` (height, width), `resolution_m` and `origin_m`, with
    /// `appeared` telling which sudden obstacles have appeared and `doors_open` which
    /// doors are open (from a run's world events): the world the collision checker
    /// reads, for figures.
    fn cover<'py>(
        &self,
        py: Python<'py>,
        shape: (usize, usize),
        resolution_m: f64,
        origin_m: (f64, f64),
        t: f64,
        state: (Vec<bool>, Vec<bool>),
    ) -> PyResult<Bound<'py, PyArray2<bool>>> {
        let (height, width) = shape;
        let g = Grid::new(width, height, resolution_m, origin_m).py(py)?;
        let d = &self.0;
        d.validate(&g).py(py)?;
        let (appeared, doors_open) = state;
        if appeared.len() != d.sudden.len() || doors_open.len() != d.doors.len() {
            return Err(ScenarioError::new_err(format!(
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
        Ok(to_2d(py, &mask, width))
    }

    fn __repr__(&self) -> String {
        let d = &self.0;
        format!(
            "Dynamics({} discs, {} sudden, {} doors, lookahead_s={})",
            d.discs.len(),
            d.sudden.len(),
            d.doors.len(),
            d.lookahead_s
        )
    }
}

/// What a feature map learned during a run: (time s, R_rep, feature neurons) after every
/// period in which the set changed, and (time s, neuron id, its cell or None) when a
/// neuron appeared or went.
type Learning = (Vec<(f64, f64, usize)>, Vec<(f64, usize, Option<(usize, usize)>)>);

/// What a run produced (`flbbinn_core::sim::Outcome`), its wall-clock cost apart, and,
/// with a feature map that learned, the set's story. `to_dict()` gives it all as the
/// results file's raw form.
#[pyclass(module = "flbbinn._core", name = "Outcome")]
pub struct Outcome {
    outcome: core::sim::Outcome,
    timings: core::sim::Timings,
    learning: Option<Learning>,
}

#[pymethods]
impl Outcome {
    /// Every target rescued and no collision.
    #[getter]
    fn success(&self) -> bool {
        self.outcome.success
    }
    #[getter]
    fn end_time_s(&self) -> f64 {
        self.outcome.end_time_s
    }
    /// Smallest gap between a robot's footprint and an obstacle or the map border (m).
    #[getter]
    fn min_clearance_m(&self) -> f64 {
        self.outcome.min_clearance_m
    }
    /// Collisions the checker counted.
    #[getter]
    fn collision_count(&self) -> usize {
        self.outcome.collisions.len()
    }
    /// Seconds spent on fields, assignment, plans and the world's changes.
    #[getter]
    fn compute_time_s(&self) -> f64 {
        self.timings.compute_s
    }
    /// The outcome as a dict: robots, targets, collisions, events (each with its kind,
    /// its words in `detail` and its typed fields; targets with `unrescued`, the reason
    /// one was not rescued), success, end_time_s, end_reason,
    /// min_clearance_m, neurons, fields, field_bytes_peak, neuron_updates, compute_time_s, distance_m,
    /// optimal_assignment, optimal_cost_m, activity_cost_m; after learning also
    /// representativeness and feature_changes.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = outcome_dict(py, &self.outcome, &self.timings)?;
        if let Some((history, changes)) = &self.learning {
            d.set_item("representativeness", history.clone())?;
            d.set_item("feature_changes", changes.clone())?;
        }
        Ok(d)
    }
    fn __repr__(&self) -> String {
        let rescued = self.outcome.targets.iter().filter(|t| t.rescued_by.is_some()).count();
        format!(
            "Outcome(success={}, {}/{} rescued, {} collisions, {:.1} s)",
            if self.outcome.success { "True" } else { "False" },
            rescued,
            self.outcome.targets.len(),
            self.outcome.collisions.len(),
            self.outcome.end_time_s
        )
    }
}

/// `[target][robot]` and `[target][target]` path distances.
type Distances = (Vec<Vec<f64>>, Vec<Vec<f64>>);

/// The path distances (m) a run of these arguments (as `simulate` takes them) starts
/// from, measured as the run measures them: (`[target][robot]` from the robots' starts,
/// `[target][target]`), `inf` where there is no way. What an allocation computed
/// outside the run (a routing solver's) is given.
#[pyfunction]
#[pyo3(signature = (blocked, resolution_m, origin_m, robots, targets, config, *, dynamics=None))]
#[allow(clippy::too_many_arguments)]
pub fn rescue_distances(
    py: Python<'_>,
    blocked: PyReadonlyArray2<'_, bool>,
    resolution_m: f64,
    origin_m: (f64, f64),
    robots: Vec<Robot>,
    targets: Vec<(f64, f64)>,
    config: SimConfig,
    dynamics: Option<Dynamics>,
) -> PyResult<Distances> {
    let dynamics = dynamics.map(|d| d.0).unwrap_or_default();
    let grid = grid_from(py, blocked, resolution_m, origin_m)?;
    let specs: Vec<core::sim::RobotSpec> = robots.into_iter().map(|r| r.0).collect();
    let problem = core::sim::Problem::new(&grid, &specs, &targets, &config.0).with_dynamics(&dynamics);
    let d = py.detach(|| core::sim::distances(&problem)).py(py)?;
    Ok((d.from_starts, d.between))
}

/// The sequential single-item auction of every target from the robots' starts
/// (MiniMax bids on path distances, as `allocation="auction"` runs it at the start of a
/// run): `from_starts[c][i]` from robot i's start to target c, `between[a][b]` from
/// target a to target b (`inf`: no way). One list of targets a robot, in the order won.
#[pyfunction]
pub fn auction_routes(from_starts: Vec<Vec<f64>>, between: Vec<Vec<f64>>) -> PyResult<Vec<Vec<usize>>> {
    let robots = from_starts.first().map_or(0, Vec::len);
    if from_starts.len() != between.len()
        || between.iter().any(|r| r.len() != between.len())
        || from_starts.iter().any(|r| r.len() != robots)
    {
        return Err(ScenarioError::new_err(format!(
            "auction_routes: from_starts is {} x {robots} and between {} rows: they must be targets x robots and targets x targets",
            from_starts.len(),
            between.len()
        )));
    }
    let mut bidders: Vec<core::assign::Bidder> = (0..robots)
        .map(|i| core::assign::Bidder {
            live: true,
            committed: 0.0,
            to_open: from_starts.iter().map(|row| row[i]).collect(),
        })
        .collect();
    let mut routes = vec![Vec::new(); robots];
    for (c, i) in core::assign::sequential_auction(&mut bidders, &between) {
        routes[i].push(c);
    }
    Ok(routes)
}

/// Runs a rescue simulation on the map `blocked` (a `(height, width)` bool array, row 0
/// the bottom row) of `resolution_m` and `origin_m`: `robots` from rest, `targets` as
/// (x, y) in metres, `config` (a `SimConfig`), the changing obstacles `dynamics`. With a
/// `feature_map`, `learn` offers the robots' BINN poses to it and `plan` makes the
/// robots follow feature-matrix plans (falling back to BINN where the graph has no
/// path); in a changing world the map's landscape and set follow the world and are left
/// as it ended. `progress(time_s, max_time_s, rescued, targets)` is called about once
/// every `progress_every_s` simulated seconds (1 by default; 0 for every control
/// period); returning False cancels the run (`CancelledError`).
#[pyfunction]
#[pyo3(signature = (blocked, resolution_m, origin_m, robots, targets, config, *, dynamics=None, feature_map=None, learn=true, plan=false, progress=None, progress_every_s=1.0))]
#[allow(clippy::too_many_arguments)]
pub fn simulate(
    py: Python<'_>,
    blocked: PyReadonlyArray2<'_, bool>,
    resolution_m: f64,
    origin_m: (f64, f64),
    robots: Vec<Robot>,
    targets: Vec<(f64, f64)>,
    config: SimConfig,
    dynamics: Option<Dynamics>,
    feature_map: Option<Bound<'_, FeatureMap>>,
    learn: bool,
    plan: bool,
    progress: Option<Bound<'_, PyAny>>,
    progress_every_s: f64,
) -> PyResult<Outcome> {
    if progress_every_s.is_nan() || progress_every_s < 0.0 {
        let v = progress_every_s.into_pyobject(py)?;
        return Err(bad_value(py, "progress_every_s", v.as_any(), "at least 0"));
    }
    if plan && feature_map.is_none() {
        let v = plan.into_pyobject(py)?;
        return Err(bad_value(py, "plan", v.as_any(), "plan=True needs a feature_map"));
    }
    let dynamics = dynamics.map(|d| d.0).unwrap_or_default();
    let grid = grid_from(py, blocked, resolution_m, origin_m)?;
    let specs: Vec<core::sim::RobotSpec> = robots.into_iter().map(|r| r.0).collect();
    let config = config.0;
    let mut py_err: Option<PyErr> = None;
    let mut last_report = -1.0;
    let problem = core::sim::Problem::new(&grid, &specs, &targets, &config).with_dynamics(&dynamics);
    // the run holds no GIL (other Python threads run beside it); the progress callback
    // takes it back for its call. A feature map's lock is taken without the GIL too.
    let progress: Option<Py<PyAny>> = progress.map(Bound::unbind);
    let fm = feature_map.as_ref().map(|f| f.get());
    let result = py.detach(|| {
        let mut guard = fm.map(|f| f.inner.write().unwrap_or_else(std::sync::PoisonError::into_inner));
        let mut features = guard.as_deref_mut().map(|m| {
            let crate::features::Inner { set, landscape, index } = m;
            core::sim::Features::new(set, index, landscape, learn, plan)
        });
        let run = core::sim::run(&problem, features.as_mut(), |p| {
            let Some(cb) = &progress else { return true };
            // report about once every progress_every_s, and let Ctrl-C through
            if p.time_s - last_report < progress_every_s && p.rescued < p.targets {
                return true;
            }
            last_report = p.time_s;
            Python::attach(|py| {
                if let Err(e) = py.check_signals() {
                    py_err = Some(e);
                    return false;
                }
                match cb.call1(py, (p.time_s, p.max_time_s, p.rescued, p.targets)) {
                    Ok(v) => v.is_none(py) || v.extract::<bool>(py).unwrap_or(true),
                    Err(e) => {
                        py_err = Some(e);
                        false
                    }
                }
            })
        });
        run.map(|r| (r, features.map(|l| (l.history, l.changes))))
    });
    if let Some(e) = py_err {
        return Err(e);
    }
    let ((outcome, timings), learning) = result.py(py)?;
    Ok(Outcome {
        outcome,
        timings,
        learning,
    })
}

fn outcome_dict<'py>(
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
        td.set_item("unrescued", t.unrescued.map(|u| u.name()))?;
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
        cd.set_item("broken_down", c.broken_down)?;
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
    d.set_item("end_reason", o.end_reason.name())?;
    d.set_item("min_clearance_m", o.min_clearance_m)?;
    d.set_item("neurons", o.neurons)?;
    d.set_item("fields", o.fields)?;
    d.set_item("field_bytes_peak", o.field_bytes_peak)?;
    d.set_item("neuron_updates", o.neuron_updates)?;
    d.set_item("compute_time_s", timings.compute_s)?;
    d.set_item("distance_m", o.distance_m.clone())?;
    d.set_item("optimal_assignment", o.optimal_assignment.clone())?;
    d.set_item("optimal_cost_m", o.optimal_cost_m)?;
    d.set_item("activity_cost_m", o.activity_cost_m)?;
    let dls = PyList::empty(py);
    for k in &o.deadlocks {
        let kd = PyDict::new(py);
        kd.set_item("time_s", k.time_s)?;
        kd.set_item("kind", k.kind.name())?;
        kd.set_item("robots", k.robots.clone())?;
        kd.set_item("yielder", k.yielder)?;
        kd.set_item("swapped", k.swapped)?;
        kd.set_item("reassigned", k.reassigned)?;
        kd.set_item("resolved_at_s", k.resolved_at_s)?;
        kd.set_item("resolution", k.resolution.map(|r| r.name()))?;
        dls.append(kd)?;
    }
    d.set_item("deadlocks", dls)?;
    d.set_item("longest_wait_s", o.longest_wait_s)?;
    let lls = PyList::empty(py);
    for k in &o.livelocks {
        let kd = PyDict::new(py);
        kd.set_item("time_s", k.time_s)?;
        kd.set_item("robot", k.robot)?;
        kd.set_item("target", k.target)?;
        kd.set_item("moving_s", k.moving_s)?;
        kd.set_item("moved_m", k.moved_m)?;
        kd.set_item("reassigned", k.reassigned)?;
        lls.append(kd)?;
    }
    d.set_item("livelocks", lls)?;
    Ok(d)
}

/// The typed fields of an event beside its words: `cell` of a stall, an evasion, a
/// robot trapped or a target out of reach; `other` and
/// `distance_m` of a collision; `segments`, `neurons` and `length_m` of a plan; `cause`
/// of a fallback (the plan failure's name, or "kept_failing"); `deadlock` (its kind:
/// "head_on", "cycle", "standing_still") and `robots` of a deadlock, `to` and `cell` of
/// a yield, `from` of a swap, `how` and `after_s` of a deadlock resolved, `moving_s`
/// and `moved_m` of a livelock; and, of a
/// world change,
/// `change` ("sudden", "door" or "disc") with `index` and `open` (a door), `moving` and
/// `at_m` (a disc) or `cells` (a sudden obstacle).
fn event_fields(d: &Bound<'_, PyDict>, kind: &core::sim::EventKind) -> PyResult<()> {
    use core::sim::{EventKind as K, FallbackCause, WorldChange as W};
    match kind {
        K::Assigned | K::Pursue | K::Rescued | K::Failure => {}
        K::Stall { cell } | K::Evade { cell } | K::Trapped { cell } | K::OutOfReach { cell } | K::GiveBack { cell } => {
            d.set_item("cell", *cell)?
        }
        K::Collision {
            other,
            distance_m,
            broken_down,
        } => {
            d.set_item("other", *other)?;
            d.set_item("distance_m", *distance_m)?;
            d.set_item("broken_down", *broken_down)?;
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
                FallbackCause::Plan(core::plan::PlanFailure::Incomplete) => "incomplete",
                FallbackCause::Plan(core::plan::PlanFailure::DoesNotTerminate) => "does_not_terminate",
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
        K::Repair { added } => d.set_item("added", *added)?,
        K::Deadlock { kind, robots } => {
            d.set_item("deadlock", kind.name())?;
            d.set_item("robots", robots.clone())?;
        }
        K::Swap { from } => d.set_item("from", *from)?,
        K::Yield { to, cell } => {
            d.set_item("to", *to)?;
            d.set_item("cell", *cell)?;
        }
        K::DeadlockResolved { how, after_s } => {
            d.set_item("how", how.name())?;
            d.set_item("after_s", *after_s)?;
        }
        K::Livelock { moving_s, moved_m } => {
            d.set_item("moving_s", *moving_s)?;
            d.set_item("moved_m", *moved_m)?;
        }
    }
    Ok(())
}
