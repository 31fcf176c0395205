//! The one error type of the core. Every variant names the value that is wrong;
//! the Python layer maps each variant to one exception class (see `flbbinn-py`).

use thiserror::Error;

/// Errors raised by the core crate.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum Error {
    /// A numeric parameter is NaN, infinite, negative where it must not be, or absurd.
    #[error("parameter {name} = {value}: {reason}")]
    InvalidParameter {
        name: &'static str,
        value: f64,
        reason: String,
    },
    /// A grid has an impossible shape or data that does not match it.
    #[error("invalid grid: {0}")]
    InvalidGrid(String),
    /// A cell index lies outside the grid.
    #[error("{what} ({x}, {y}) is outside the {width}x{height} map")]
    OutOfBounds {
        what: String,
        x: i64,
        y: i64,
        width: usize,
        height: usize,
    },
    /// A robot or target stands on a blocked cell.
    #[error("{what} ({x}, {y}) is inside an obstacle")]
    Occupied { what: String, x: usize, y: usize },
    /// No robot can reach a target through free cells.
    #[error("target {index} at cell ({x}, {y}) is unreachable: no robot is in its connected free region")]
    Unreachable { index: usize, x: usize, y: usize },
    /// Not enough memory for the requested structures.
    #[error("not enough memory: {what} needs about {bytes} bytes")]
    OutOfMemory { what: String, bytes: u64 },
    /// A long computation was cancelled by its caller.
    #[error("cancelled")]
    Cancelled,
    /// A simulation was set up inconsistently.
    #[error("invalid scenario: {0}")]
    InvalidScenario(String),
}

/// Result alias of the core.
pub type Result<T> = std::result::Result<T, Error>;

/// Checks that `value` is finite and within `[lo, hi]`.
pub(crate) fn check_range(name: &'static str, value: f64, lo: f64, hi: f64) -> Result<()> {
    if !value.is_finite() {
        return Err(Error::InvalidParameter {
            name,
            value,
            reason: "must be a finite number".into(),
        });
    }
    if value < lo || value > hi {
        return Err(Error::InvalidParameter {
            name,
            value,
            reason: format!("must lie in [{lo}, {hi}]"),
        });
    }
    Ok(())
}
