//! The one place where the core's errors become Python exceptions: each variant of
//! `flbbinn_core::Error` and of `PlanFailure` to one class of `flbbinn.errors`, with the
//! values it names kept as attributes (`name`, `value`, `what`, `cell`, `index`, ...).

use pyo3::prelude::*;
use pyo3::IntoPyObjectExt;

use flbbinn_core::plan::PlanFailure;
use flbbinn_core::Error;

pyo3::import_exception!(flbbinn.errors, ParameterError);
pyo3::import_exception!(flbbinn.errors, MapError);
pyo3::import_exception!(flbbinn.errors, MapTooLargeError);
pyo3::import_exception!(flbbinn.errors, ScenarioError);
pyo3::import_exception!(flbbinn.errors, OutOfMapError);
pyo3::import_exception!(flbbinn.errors, OccupiedError);
pyo3::import_exception!(flbbinn.errors, UnreachableError);
pyo3::import_exception!(flbbinn.errors, CancelledError);
pyo3::import_exception!(flbbinn.errors, StartBlockedError);
pyo3::import_exception!(flbbinn.errors, GoalBlockedError);
pyo3::import_exception!(flbbinn.errors, NoPathError);
pyo3::import_exception!(flbbinn.errors, IncompleteError);
pyo3::import_exception!(flbbinn.errors, LoopDoesNotTerminateError);

/// `err` with attributes set on its exception value.
fn with(py: Python<'_>, err: PyErr, attrs: &[(&str, Py<PyAny>)]) -> PyErr {
    let value = err.value(py);
    for (k, v) in attrs {
        if let Err(e) = value.setattr(*k, v) {
            return e;
        }
    }
    err
}

fn obj<'py, T: IntoPyObject<'py>>(py: Python<'py>, v: T) -> Py<PyAny> {
    match v.into_bound_py_any(py) {
        Ok(b) => b.unbind(),
        Err(_) => py.None(),
    }
}

/// A core error as the exception of its kind.
pub fn to_py(py: Python<'_>, e: Error) -> PyErr {
    let msg = e.to_string();
    match e {
        Error::InvalidParameter { name, value, reason } => with(
            py,
            ParameterError::new_err(msg),
            &[
                ("name", obj(py, name)),
                ("value", obj(py, value)),
                ("reason", obj(py, reason)),
            ],
        ),
        Error::InvalidGrid(_) => MapError::new_err(msg),
        Error::OutOfBounds {
            what,
            x,
            y,
            width,
            height,
        } => with(
            py,
            OutOfMapError::new_err(msg),
            &[
                ("what", obj(py, what)),
                ("cell", obj(py, (x, y))),
                ("width", obj(py, width)),
                ("height", obj(py, height)),
            ],
        ),
        Error::Occupied { what, x, y } => with(
            py,
            OccupiedError::new_err(msg),
            &[("what", obj(py, what)), ("cell", obj(py, (x, y)))],
        ),
        Error::Unreachable { index, x, y } => with(
            py,
            UnreachableError::new_err(msg),
            &[("index", obj(py, index)), ("cell", obj(py, (x, y)))],
        ),
        Error::OutOfMemory { what, bytes } => with(
            py,
            MapTooLargeError::new_err(msg),
            &[("what", obj(py, what)), ("bytes", obj(py, bytes))],
        ),
        Error::Cancelled => CancelledError::new_err(msg),
        Error::InvalidScenario(_) => ScenarioError::new_err(msg),
    }
}

/// A failed plan from `start` to `goal` (cells) as the exception of its kind, with
/// `start` and `goal` as attributes.
pub fn plan_to_py(py: Python<'_>, f: PlanFailure, start: (usize, usize), goal: (usize, usize)) -> PyErr {
    let err = match f {
        PlanFailure::StartBlocked => StartBlockedError::new_err(format!(
            "start {start:?} is off the map or inside the safety ring of an obstacle"
        )),
        PlanFailure::GoalBlocked => GoalBlockedError::new_err(format!(
            "goal {goal:?} is off the map or inside the safety ring of an obstacle"
        )),
        PlanFailure::NoPath => NoPathError::new_err(format!(
            "no collision-free chain of feature neurons joins {start:?} and {goal:?}"
        )),
        PlanFailure::Incomplete => IncompleteError::new_err(format!(
            "the feature matrix is not established (R_rep < 1): by the paper's rules a plan from {start:?} to {goal:?} waits for R_rep = 1 and the robot uses BINN"
        )),
        PlanFailure::DoesNotTerminate => LoopDoesNotTerminateError::new_err(format!(
            "Algorithm 3's loop as printed does not end for {start:?} to {goal:?}: it starts at f_target, whose cost is infinite, so it never improves a neighbour (rules: paper runs it as the Dijkstra it describes)"
        )),
    };
    with(py, err, &[("start", obj(py, start)), ("goal", obj(py, goal))])
}

/// A value of the wrong kind or out of range given to a binding: `name` is the argument
/// or key, `what` says what it must be.
pub fn bad_value(py: Python<'_>, name: &str, value: &Bound<'_, PyAny>, what: &str) -> PyErr {
    let shown = value.repr().map(|r| r.to_string()).unwrap_or_else(|_| "?".into());
    with(
        py,
        ParameterError::new_err(format!("{name} = {shown}: {what}")),
        &[
            ("name", obj(py, name)),
            ("value", value.clone().unbind()),
            ("reason", obj(py, what)),
        ],
    )
}

/// The core's result as Python's.
pub trait IntoPy<T> {
    fn py(self, py: Python<'_>) -> PyResult<T>;
}

impl<T> IntoPy<T> for flbbinn_core::Result<T> {
    fn py(self, py: Python<'_>) -> PyResult<T> {
        self.map_err(|e| to_py(py, e))
    }
}
