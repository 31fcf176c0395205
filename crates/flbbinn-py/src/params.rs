//! The parameter structs of the core as Python classes with keyword constructors:
//! `FieldParams` (equation (7)) and `FeatureParams` (Algorithm 2's thresholds and the
//! switches of our additions). Functions that take them also take a dict of the same
//! names (a feature-map file stores one); unknown names and values that are not numbers
//! raise `ParameterError` naming them.

use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::{bad_value, IntoPy};
use flbbinn_core as core;

/// Parameters of the neural field, equation (7): A, B, D, mu, E, sigma and beta
/// (beta = 0 is plain BINN, equation (2)), and our kernel rule `seal_corners` (no
/// connection across a blocked corner). Defaults are the paper's values, the rule off.
#[pyclass(module = "flbbinn._core", name = "FieldParams", eq, from_py_object)]
#[derive(Clone, PartialEq)]
pub struct FieldParams(pub core::FieldParams);

#[pymethods]
impl FieldParams {
    /// Every value is checked (`ParameterError` names the first one out of range).
    #[new]
    #[pyo3(signature = (*, a = 5.0, b = 1.0, d = 1.0, mu = 1.0, e = 70.0, sigma = -0.5, beta = 0.0, seal_corners = false))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        a: f64,
        b: f64,
        d: f64,
        mu: f64,
        e: f64,
        sigma: f64,
        beta: f64,
        seal_corners: bool,
    ) -> PyResult<Self> {
        let p = core::FieldParams {
            a,
            b,
            d,
            mu,
            e,
            sigma,
            beta,
            seal_corners,
        };
        p.validate().py(py)?;
        Ok(Self(p))
    }

    /// Passive decay rate A (1/s).
    #[getter]
    fn a(&self) -> f64 {
        self.0.a
    }
    /// Upper bound B of the activity.
    #[getter]
    fn b(&self) -> f64 {
        self.0.b
    }
    /// Lower bound D (activity stays in [-D, B]).
    #[getter]
    fn d(&self) -> f64 {
        self.0.d
    }
    /// Lateral weight constant mu.
    #[getter]
    fn mu(&self) -> f64 {
        self.0.mu
    }
    /// External input magnitude E.
    #[getter]
    fn e(&self) -> f64 {
        self.0.e
    }
    /// Threshold sigma of the inhibitory lateral connections (<= 0).
    #[getter]
    fn sigma(&self) -> f64 {
        self.0.sigma
    }
    /// Inhibitory-to-excitatory weight ratio beta in [0, 1].
    #[getter]
    fn beta(&self) -> f64 {
        self.0.beta
    }
    /// Ours: a diagonal neighbour across a blocked corner is not connected (a robot may
    /// not step there), so activity cannot leak through a diagonal pinhole.
    #[getter]
    fn seal_corners(&self) -> bool {
        self.0.seal_corners
    }

    fn __repr__(&self) -> String {
        let p = &self.0;
        format!(
            "FieldParams(a={}, b={}, d={}, mu={}, e={}, sigma={}, beta={}, seal_corners={})",
            p.a,
            p.b,
            p.d,
            p.mu,
            p.e,
            p.sigma,
            p.beta,
            if p.seal_corners { "True" } else { "False" }
        )
    }
}

/// Thresholds of Algorithm 2's channels (distances in cells, the angle in degrees) and
/// the switches of our additions; `FeatureParams.paper()` is the paper's rules, every
/// addition off.
#[pyclass(module = "flbbinn._core", name = "FeatureParams", eq, from_py_object)]
#[derive(Clone, PartialEq)]
pub struct FeatureParams(pub core::features::FeatureParams);

#[pymethods]
impl FeatureParams {
    #[new]
    #[pyo3(signature = (*, th_theta_deg = 30.0, th1 = 3.0, th2 = 5.0, fusion_degree = 3, chain = true, repair = true, join_radius = 60, connect_nearest = 0, corners = true, plan_incomplete = true, replan_after_fallback = true, join_visible = true, string_pull = true, fusion_guard = true, safety_landscape = true, loop_as_printed = false))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        th_theta_deg: f64,
        th1: f64,
        th2: f64,
        fusion_degree: usize,
        chain: bool,
        repair: bool,
        join_radius: usize,
        connect_nearest: usize,
        corners: bool,
        plan_incomplete: bool,
        replan_after_fallback: bool,
        join_visible: bool,
        string_pull: bool,
        fusion_guard: bool,
        safety_landscape: bool,
        loop_as_printed: bool,
    ) -> PyResult<Self> {
        let p = core::features::FeatureParams {
            th_theta_rad: th_theta_deg.to_radians(),
            th1,
            th2,
            fusion_degree,
            chain,
            repair,
            join_radius,
            connect_nearest,
            corners,
            plan_incomplete,
            replan_after_fallback,
            join_visible,
            string_pull,
            fusion_guard,
            safety_landscape,
            loop_as_printed,
        };
        p.validate().py(py)?;
        Ok(Self(p))
    }

    /// The paper's method as printed with the fix its Algorithm 3 needs to run (the
    /// loop read as a Dijkstra): its thresholds and every addition of ours off.
    #[staticmethod]
    fn paper() -> Self {
        Self(core::features::FeatureParams::paper())
    }

    /// The paper's method exactly as printed, Algorithm 3's loop too.
    #[staticmethod]
    fn printed() -> Self {
        Self(core::features::FeatureParams::printed())
    }

    /// Turning-angle channel threshold (degrees).
    #[getter]
    fn th_theta_deg(&self) -> f64 {
        self.0.th_theta_rad.to_degrees()
    }
    /// Euclidean distance channel Th1 (cells).
    #[getter]
    fn th1(&self) -> f64 {
        self.0.th1
    }
    /// Secondary distance fusion Th2 (cells).
    #[getter]
    fn th2(&self) -> f64 {
        self.0.th2
    }
    /// Neurons with more connections than this take part in the fusion.
    #[getter]
    fn fusion_degree(&self) -> usize {
        self.0.fusion_degree
    }
    /// Ours: chains of neurons along each trajectory.
    #[getter]
    fn chain(&self) -> bool {
        self.0.chain
    }
    /// Ours: the graph's parts joined and its detours bridged after learning.
    #[getter]
    fn repair(&self) -> bool {
        self.0.repair
    }
    /// Ours: local joins of a plan's ends within this many cells (0: the paper's rule).
    #[getter]
    fn join_radius(&self) -> usize {
        self.0.join_radius
    }
    /// Ours: a plan's ends join only this many nearest neurons (0: every one they see).
    #[getter]
    fn connect_nearest(&self) -> usize {
        self.0.connect_nearest
    }
    /// Ours: plans also route through the free space's convex corners.
    #[getter]
    fn corners(&self) -> bool {
        self.0.corners
    }
    /// Ours: plans over the feature matrix before R_rep reaches 1 (the paper's robots
    /// use BINN until then).
    #[getter]
    fn plan_incomplete(&self) -> bool {
        self.0.plan_incomplete
    }
    /// Ours: a robot that fell back to BINN tries the feature matrix again each period.
    #[getter]
    fn replan_after_fallback(&self) -> bool {
        self.0.replan_after_fallback
    }
    /// Ours: a plan's ends join every feature neuron they see (the paper's: their
    /// corresponding neuron only).
    #[getter]
    fn join_visible(&self) -> bool {
        self.0.join_visible
    }
    /// Ours: straight when start and goal see each other, and the route string-pulled.
    #[getter]
    fn string_pull(&self) -> bool {
        self.0.string_pull
    }
    /// Ours: the fusion removes a neuron only if its cells still see another one.
    #[getter]
    fn fusion_guard(&self) -> bool {
        self.0.fusion_guard
    }
    /// Ours: the checks read the target-free safety landscape (the paper's: the
    /// robots' landscape (7) with the targets of the moment).
    #[getter]
    fn safety_landscape(&self) -> bool {
        self.0.safety_landscape
    }
    /// Algorithm 3's loop exactly as printed (the paper's method as printed); off, the
    /// loop is read as the Dijkstra it describes.
    #[getter]
    fn loop_as_printed(&self) -> bool {
        self.0.loop_as_printed
    }
    /// Whether every addition is off.
    #[getter]
    fn is_paper(&self) -> bool {
        self.0.is_paper()
    }

    fn __repr__(&self) -> String {
        let p = &self.0;
        let b = |v: bool| if v { "True" } else { "False" };
        format!(
            "FeatureParams(th_theta_deg={}, th1={}, th2={}, fusion_degree={}, chain={}, repair={}, join_radius={}, connect_nearest={}, corners={}, plan_incomplete={}, replan_after_fallback={}, join_visible={}, string_pull={}, fusion_guard={}, safety_landscape={}, loop_as_printed={})",
            (p.th_theta_rad.to_degrees() * 1e9).round() / 1e9,
            p.th1,
            p.th2,
            p.fusion_degree,
            b(p.chain),
            b(p.repair),
            p.join_radius,
            p.connect_nearest,
            b(p.corners),
            b(p.plan_incomplete),
            b(p.replan_after_fallback),
            b(p.join_visible),
            b(p.string_pull),
            b(p.fusion_guard),
            b(p.safety_landscape),
            b(p.loop_as_printed)
        )
    }
}

/// A number from a dict's value, or `ParameterError` naming the key.
fn number(py: Python<'_>, key: &str, v: &Bound<'_, PyAny>) -> PyResult<f64> {
    if v.is_instance_of::<pyo3::types::PyBool>() {
        return Err(bad_value(py, key, v, "must be a number"));
    }
    v.extract::<f64>()
        .map_err(|_| bad_value(py, key, v, "must be a number"))
}

fn count(py: Python<'_>, key: &str, v: &Bound<'_, PyAny>) -> PyResult<usize> {
    if v.is_instance_of::<pyo3::types::PyBool>() {
        return Err(bad_value(py, key, v, "must be a whole number >= 0"));
    }
    v.extract::<usize>()
        .map_err(|_| bad_value(py, key, v, "must be a whole number >= 0"))
}

fn flag(py: Python<'_>, key: &str, v: &Bound<'_, PyAny>) -> PyResult<bool> {
    v.extract::<bool>()
        .map_err(|_| bad_value(py, key, v, "must be true or false"))
}

/// Field parameters from a `FieldParams`, a dict of its names (A, B, D, E also in
/// capitals, as scenario files write them) or `None` (the defaults).
pub fn field_params(py: Python<'_>, arg: Option<&Bound<'_, PyAny>>) -> PyResult<core::FieldParams> {
    let Some(arg) = arg.filter(|a| !a.is_none()) else {
        return Ok(core::FieldParams::default());
    };
    if let Ok(p) = arg.extract::<FieldParams>() {
        return Ok(p.0);
    }
    let d = arg
        .cast::<PyDict>()
        .map_err(|_| bad_value(py, "params", arg, "must be a FieldParams or a dict"))?;
    let mut p = core::FieldParams::default();
    for (k, v) in d.iter() {
        let key: String = k
            .extract()
            .map_err(|_| bad_value(py, "params", &k, "names must be strings"))?;
        if key == "seal_corners" {
            p.seal_corners = flag(py, &key, &v)?;
            continue;
        }
        let x = number(py, &key, &v)?;
        match key.as_str() {
            "A" | "a" => p.a = x,
            "B" | "b" => p.b = x,
            "D" | "d" => p.d = x,
            "mu" => p.mu = x,
            "E" | "e" => p.e = x,
            "sigma" => p.sigma = x,
            "beta" => p.beta = x,
            _ => {
                return Err(bad_value(
                    py,
                    &key,
                    &v,
                    "is not a field parameter (A, B, D, mu, E, sigma, beta, seal_corners)",
                ))
            }
        }
    }
    p.validate().py(py)?;
    Ok(p)
}

/// Feature parameters from a `FeatureParams`, a dict of its names or `None` (the
/// defaults).
pub fn feature_params(py: Python<'_>, arg: Option<&Bound<'_, PyAny>>) -> PyResult<core::features::FeatureParams> {
    let Some(arg) = arg.filter(|a| !a.is_none()) else {
        return Ok(core::features::FeatureParams::default());
    };
    if let Ok(p) = arg.extract::<FeatureParams>() {
        return Ok(p.0);
    }
    let d = arg
        .cast::<PyDict>()
        .map_err(|_| bad_value(py, "features", arg, "must be a FeatureParams or a dict"))?;
    let mut p = core::features::FeatureParams::default();
    for (k, v) in d.iter() {
        let key: String = k
            .extract()
            .map_err(|_| bad_value(py, "features", &k, "names must be strings"))?;
        match key.as_str() {
            "th_theta_deg" => p.th_theta_rad = number(py, &key, &v)?.to_radians(),
            "th1" => p.th1 = number(py, &key, &v)?,
            "th2" => p.th2 = number(py, &key, &v)?,
            "fusion_degree" => p.fusion_degree = count(py, &key, &v)?,
            "chain" => p.chain = flag(py, &key, &v)?,
            "repair" => p.repair = flag(py, &key, &v)?,
            "join_radius" => p.join_radius = count(py, &key, &v)?,
            "connect_nearest" => p.connect_nearest = count(py, &key, &v)?,
            "corners" => p.corners = flag(py, &key, &v)?,
            "plan_incomplete" => p.plan_incomplete = flag(py, &key, &v)?,
            "replan_after_fallback" => p.replan_after_fallback = flag(py, &key, &v)?,
            "join_visible" => p.join_visible = flag(py, &key, &v)?,
            "string_pull" => p.string_pull = flag(py, &key, &v)?,
            "fusion_guard" => p.fusion_guard = flag(py, &key, &v)?,
            "safety_landscape" => p.safety_landscape = flag(py, &key, &v)?,
            "loop_as_printed" => p.loop_as_printed = flag(py, &key, &v)?,
            _ => {
                return Err(bad_value(
                    py,
                    &key,
                    &v,
                    "is not a feature parameter (th_theta_deg, th1, th2, fusion_degree, chain, repair, join_radius, connect_nearest, corners, plan_incomplete, replan_after_fallback, join_visible, string_pull, fusion_guard, safety_landscape, loop_as_printed)",
                ))
            }
        }
    }
    p.validate().py(py)?;
    Ok(p)
}
