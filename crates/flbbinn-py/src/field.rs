//! The neural field (`flbbinn_core::field`) as `Field`.

use numpy::{PyArray2, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{cell, cells, grid_from, to_2d};
use crate::errors::IntoPy;
use crate::params::field_params;
use flbbinn_core as core;
use flbbinn_core::Grid;

/// The neural field over a grid (equation (7); beta = 0 is plain BINN): one neuron per
/// cell of `blocked` (a `(height, width)` bool array, row 0 the bottom row), cells
/// `(i, j)` = (column, row).
#[pyclass(module = "flbbinn._core")]
pub struct Field {
    inner: core::Field,
    grid: Grid,
}

#[pymethods]
impl Field {
    /// `params`: a `FieldParams` or a dict of its names (the paper's values by default).
    #[new]
    #[pyo3(signature = (blocked, params=None))]
    fn new(py: Python<'_>, blocked: PyReadonlyArray2<'_, bool>, params: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let p = field_params(py, params)?;
        let g = grid_from(py, blocked, 1.0, (0.0, 0.0))?;
        let inner = core::Field::new(&g, p).py(py)?;
        Ok(Self { inner, grid: g })
    }

    /// Climbs the activity from `start` by the command-neuron rule (12): to the allowed
    /// neighbour (free, no corner cutting) with the highest activity while it beats the
    /// current cell. Returns (cells visited, whether it ended on a target).
    #[pyo3(signature = (start, max_steps=10_000_000))]
    fn climb(&self, py: Python<'_>, start: (i64, i64), max_steps: usize) -> PyResult<(Vec<(usize, usize)>, bool)> {
        let start = cell(py, self.grid.width(), self.grid.height(), "start", start)?;
        let mut path = vec![start];
        let mut c = start;
        for _ in 0..max_steps {
            if self.inner.input(c) == core::field::kernel::INPUT_TARGET {
                return Ok((path, true));
            }
            let g = &self.grid;
            match self.inner.command_neuron(c, |_, dx, dy| g.step_allowed(c, dx, dy)) {
                Some(n) => {
                    c = n;
                    path.push(n);
                }
                None => return Ok((path, false)),
            }
        }
        Ok((path, false))
    }

    /// Targets as (i, j) cells: the field's excitatory inputs.
    fn set_targets(&mut self, py: Python<'_>, targets: Vec<(i64, i64)>) -> PyResult<()> {
        let cs = cells(py, self.grid.width(), self.grid.height(), "targets", &targets)?;
        self.inner.set_targets(&cs).py(py)
    }

    /// Extra inhibitory cells (other robots).
    fn set_inhibitory(&mut self, py: Python<'_>, inhibitory: Vec<(i64, i64)>) -> PyResult<()> {
        let cs = cells(py, self.grid.width(), self.grid.height(), "inhibitory", &inhibitory)?;
        self.inner.set_inhibitory(&cs).py(py)
    }

    /// Blocks or frees one cell.
    fn set_obstacle(&mut self, py: Python<'_>, at: (i64, i64), blocked: bool) -> PyResult<()> {
        let c = cell(py, self.grid.width(), self.grid.height(), "cell", at)?;
        self.inner.set_obstacle(c, blocked).py(py)?;
        self.grid.set_blocked(c, blocked);
        Ok(())
    }

    /// One synchronous exact step of `dt_s` seconds (releases the GIL).
    fn step(&mut self, py: Python<'_>, dt_s: f64) -> PyResult<()> {
        let inner = &mut self.inner;
        py.detach(|| inner.step(dt_s)).py(py)
    }

    /// `n` synchronous steps that together advance the field by `duration_s` seconds.
    fn advance(&mut self, py: Python<'_>, duration_s: f64, n: usize) -> PyResult<()> {
        let inner = &mut self.inner;
        py.detach(|| inner.advance(duration_s, n)).py(py)
    }

    /// Steady state from a cold start, until no neuron changes by more than `tol` in a
    /// sweep or after `max_sweeps`; returns {"sweeps", "max_change", "converged",
    /// "updates"} (neuron updates made).
    #[pyo3(signature = (tol=1e-12, max_sweeps=100_000))]
    fn solve_steady<'py>(&mut self, py: Python<'py>, tol: f64, max_sweeps: usize) -> PyResult<Bound<'py, PyDict>> {
        let inner = &mut self.inner;
        let r = py.detach(|| inner.solve_steady(tol, max_sweeps)).py(py)?;
        report(py, &r)
    }

    /// The steady state again after a change of the world: the cells `changed` were
    /// blocked or freed (`set_obstacle`) or made or unmade targets, and the field still
    /// holds its steady state from before. The sweeps start from it and update only the
    /// neurons the change reaches, to the same steady state and by the same test as
    /// `solve_steady` (a solve from rest where the fast solve does not apply, as with
    /// lateral inhibition); returns what `solve_steady` does.
    #[pyo3(signature = (changed, tol=1e-12, max_sweeps=100_000))]
    fn solve_steady_after<'py>(
        &mut self,
        py: Python<'py>,
        changed: Vec<(i64, i64)>,
        tol: f64,
        max_sweeps: usize,
    ) -> PyResult<Bound<'py, PyDict>> {
        let changed = cells(py, self.grid.width(), self.grid.height(), "changed", &changed)?;
        let prior = core::field::SteadyField::of(&self.inner);
        let inner = &mut self.inner;
        let r = py
            .detach(|| inner.solve_steady_after(&prior, &changed, tol, max_sweeps))
            .py(py)?;
        report(py, &r)
    }

    /// Largest steady-state residual over all neurons.
    fn residual(&self) -> f64 {
        self.inner.residual()
    }

    /// Activity (height, width); may read 0 where the true value is below 1e-308.
    fn activity<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        to_2d(py, &self.inner.activity_grid(), self.inner.width())
    }

    /// ln of the positive part of the activity (height, width); -inf where <= 0.
    fn ln_positive<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        to_2d(py, &self.inner.ln_positive_grid(), self.inner.width())
    }

    /// Neurons of the field (the grid's cells).
    #[getter]
    fn neurons(&self) -> usize {
        self.inner.neurons()
    }

    /// Neural time advanced so far (s).
    #[getter]
    fn time_s(&self) -> f64 {
        self.inner.time_s()
    }

    /// Synchronous updates so far.
    #[getter]
    fn updates(&self) -> u64 {
        self.inner.updates()
    }

    fn __repr__(&self) -> String {
        format!(
            "Field({} x {} neurons, {} updates, {:.3} s)",
            self.inner.width(),
            self.inner.height(),
            self.inner.updates(),
            self.inner.time_s()
        )
    }
}

/// A steady solve's report as a dict.
fn report<'py>(py: Python<'py>, r: &core::field::SteadyReport) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("sweeps", r.sweeps)?;
    d.set_item("max_change", r.max_change)?;
    d.set_item("converged", r.converged)?;
    d.set_item("updates", r.updates)?;
    Ok(d)
}
