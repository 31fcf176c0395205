//! Thin PyO3 bindings of `flbbinn-core`: they convert and call, nothing else. One file
//! per core module they expose, arrays `(height, width)` with row 0 the bottom row of
//! the map (y up), cells `(i, j)` = (column, row).
//!
//! * `errors.rs`: the one map from core errors to `flbbinn.errors`;
//! * `convert.rs`: arrays, grids and checked cells;
//! * `params.rs`: `FieldParams`, `FeatureParams`;
//! * `field.rs`: `Field`;
//! * `features.rs`: `FeatureMap` (learning and planning);
//! * `sim.rs`: the simulation's configuration, `simulate` and `Outcome`;
//! * `search.rs`: inflation, grid distances, the any-angle reference;
//! * `bench.rs`: timing helpers of the field-update benchmark.

mod bench;
mod convert;
mod errors;
mod features;
mod field;
mod params;
mod search;
mod sim;

use pyo3::prelude::*;

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<params::FieldParams>()?;
    m.add_class::<params::FeatureParams>()?;
    m.add_class::<field::Field>()?;
    m.add_class::<features::FeatureMap>()?;
    m.add_class::<sim::Robot>()?;
    m.add_class::<sim::TimeModel>()?;
    m.add_class::<sim::SimConfig>()?;
    m.add_class::<sim::Disc>()?;
    m.add_class::<sim::Sudden>()?;
    m.add_class::<sim::Door>()?;
    m.add_class::<sim::Dynamics>()?;
    m.add_class::<sim::Outcome>()?;
    m.add_function(wrap_pyfunction!(sim::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(sim::rescue_distances, m)?)?;
    m.add_function(wrap_pyfunction!(sim::auction_routes, m)?)?;
    m.add_function(wrap_pyfunction!(search::field_memory_estimate, m)?)?;
    m.add_function(wrap_pyfunction!(search::grid_distances, m)?)?;
    m.add_function(wrap_pyfunction!(search::grid_parts, m)?)?;
    m.add_function(wrap_pyfunction!(search::anyangle_reference, m)?)?;
    m.add_function(wrap_pyfunction!(search::inflate, m)?)?;
    m.add_function(wrap_pyfunction!(bench::bench_field_update, m)?)?;
    m.add_function(wrap_pyfunction!(bench::bench_memory_bandwidth, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
