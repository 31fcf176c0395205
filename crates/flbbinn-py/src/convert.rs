//! Conversions at the boundary: numpy arrays to grids and back, and cells given by
//! Python (checked against the map, so a negative or too large value is a typed error,
//! never an overflow).

use numpy::{PyArray2, PyReadonlyArray2};
use pyo3::prelude::*;

use crate::errors::IntoPy;
use flbbinn_core::grid::Cell;
use flbbinn_core::Grid;

/// The grid of a `(height, width)` bool array (row 0 the bottom row, y up).
pub fn grid_from(
    py: Python<'_>,
    blocked: PyReadonlyArray2<'_, bool>,
    resolution_m: f64,
    origin_m: (f64, f64),
) -> PyResult<Grid> {
    let a = blocked.as_array();
    let (h, w) = (a.shape()[0], a.shape()[1]);
    let mask: Vec<bool> = a.iter().copied().collect();
    Grid::from_blocked(w, h, resolution_m, origin_m, mask).py(py)
}

/// A row-major `width * height` vector as a `(height, width)` array.
pub fn to_2d<'py, T: numpy::Element + Clone>(py: Python<'py>, v: &[T], w: usize) -> Bound<'py, PyArray2<T>> {
    let rows: Vec<Vec<T>> = v.chunks(w.max(1)).map(|r| r.to_vec()).collect();
    PyArray2::from_vec2(py, &rows).expect("rectangular")
}

/// A cell `(i, j)` given by Python, checked against `grid`: `OutOfMapError` naming
/// `what` when it lies outside.
pub fn cell(py: Python<'_>, grid_w: usize, grid_h: usize, what: &str, c: (i64, i64)) -> PyResult<Cell> {
    if c.0 < 0 || c.1 < 0 || c.0 as u64 >= grid_w as u64 || c.1 as u64 >= grid_h as u64 {
        return Err(crate::errors::to_py(
            py,
            flbbinn_core::Error::OutOfBounds {
                what: what.to_string(),
                x: c.0,
                y: c.1,
                width: grid_w,
                height: grid_h,
            },
        ));
    }
    Ok((c.0 as usize, c.1 as usize))
}

/// [`cell`] for every one of `cells`, named `what[k]`.
pub fn cells(py: Python<'_>, grid_w: usize, grid_h: usize, what: &str, cs: &[(i64, i64)]) -> PyResult<Vec<Cell>> {
    cs.iter()
        .enumerate()
        .map(|(k, &c)| cell(py, grid_w, grid_h, &format!("{what}[{k}]"), c))
        .collect()
}
