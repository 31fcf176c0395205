//! Grids and search (`flbbinn_core::grid`, `flbbinn_core::search`): the one inflation
//! rule, exact 8-connected distances and the any-angle reference.

use numpy::{PyArray2, PyReadonlyArray2};
use pyo3::prelude::*;

use crate::convert::{cell, cells, grid_from, to_2d};
use flbbinn_core as core;

/// The blocked mask inflated for a robot of `radius_m` (the core's one inflation rule).
#[pyfunction]
pub fn inflate<'py>(
    py: Python<'py>,
    blocked: PyReadonlyArray2<'_, bool>,
    resolution_m: f64,
    radius_m: f64,
) -> PyResult<Bound<'py, PyArray2<bool>>> {
    let g = grid_from(py, blocked, resolution_m, (0.0, 0.0))?;
    let f = g.inflated(radius_m);
    Ok(to_2d(py, f.blocked_mask(), f.width()))
}

/// Bytes the fields of `fields` targets over a width x height grid need at most: stepped
/// fields, or with `steady` the kept steady fields and the solves in flight (one a
/// thread of the field pool).
#[pyfunction]
#[pyo3(signature = (width, height, fields=1, steady=false))]
pub fn field_memory_estimate(width: usize, height: usize, fields: usize, steady: bool) -> u64 {
    let compute = if steady {
        core::sim::ComputeModel::Steady {
            tolerance: core::sim::ComputeModel::STEADY_TOLERANCE,
            where_read: false,
        }
    } else {
        core::sim::ComputeModel::UpdatesPerSecond(1.0)
    };
    compute.fields_memory_estimate(width, height, fields, core::rayon::current_num_threads())
}

/// 8-connected path distances (cells) from the nearest of `sources`; inf where
/// unreachable.
#[pyfunction]
pub fn grid_distances<'py>(
    py: Python<'py>,
    blocked: PyReadonlyArray2<'_, bool>,
    sources: Vec<(i64, i64)>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let g = grid_from(py, blocked, 1.0, (0.0, 0.0))?;
    let sources = cells(py, g.width(), g.height(), "source", &sources)?;
    let d = py.detach(|| core::search::dijkstra::distances(&g, &sources));
    Ok(to_2d(py, &d, g.width()))
}

/// The connected parts of the free cells of `blocked` (height, width): 0 on a blocked
/// cell, 1, 2, ... for each part (cells an 8-connected way without corner cutting joins).
#[pyfunction]
pub fn grid_parts<'py>(py: Python<'py>, blocked: PyReadonlyArray2<'_, bool>) -> PyResult<Bound<'py, PyArray2<u32>>> {
    let g = grid_from(py, blocked, 1.0, (0.0, 0.0))?;
    let label = py.detach(|| core::search::parts::parts(&g));
    Ok(to_2d(py, &label, g.width()))
}

/// A path of cells and its length in cells.
type Polyline = (Vec<(usize, usize)>, f64);

/// The any-angle reference: the shortest polyline between the centres of `start` and
/// `goal` (cells) with cell-centre vertices and clear segments over the cells not
/// `blocked`, as (vertices, length in cells), or None when there is none.
#[pyfunction]
pub fn anyangle_reference(
    py: Python<'_>,
    blocked: PyReadonlyArray2<'_, bool>,
    start: (i64, i64),
    goal: (i64, i64),
) -> PyResult<Option<Polyline>> {
    let g = grid_from(py, blocked, 1.0, (0.0, 0.0))?;
    let start = cell(py, g.width(), g.height(), "start", start)?;
    let goal = cell(py, g.width(), g.height(), "goal", goal)?;
    let free: Vec<bool> = (0..g.len()).map(|k| !g.is_blocked(g.cell_of(k))).collect();
    let (w, h) = (g.width(), g.height());
    Ok(py.detach(|| core::search::anyangle::shortest(w, h, &free, start, goal)))
}
