//! Timing helpers of `python -m flbbinn.bench.field_update`: one field update, and this
//! machine's memory bandwidth, measured in the same process.

use pyo3::prelude::*;

use crate::errors::IntoPy;
use flbbinn_core as core;
use flbbinn_core::{FieldParams, Grid};

/// Field update benchmark: `repeats` synchronous steps on a free width x height field
/// that has settled around one target; returns the seconds of each update.
#[pyfunction]
pub fn bench_field_update(
    py: Python<'_>,
    width: usize,
    height: usize,
    repeats: usize,
    threads: usize,
) -> PyResult<Vec<f64>> {
    let g = Grid::new(width, height, 1.0, (0.0, 0.0)).py(py)?;
    let mut f = core::Field::new(&g, FieldParams::default()).py(py)?;
    f.set_targets(&[(width / 2, height / 2)]).py(py)?;
    // start from a settled field so every neuron takes the regular (linear) path
    f.solve_steady(0.0, 2).py(py)?;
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
pub fn bench_memory_bandwidth(py: Python<'_>, bytes: usize, repeats: usize, threads: usize) -> PyResult<f64> {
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
