//! flbbinn-core: the compute of flbbinn in pure Rust.
//!
//! * [`grid`]: occupancy grids and the world/cell convention (ROS `map_server`).
//! * [`field`]: the bio-inspired neural field (shunting equation (7)), exact steps,
//!   steady state, ordering-preserving arithmetic.
//! * [`features`]: feature learning (Algorithm 2): feature neurons, the feature
//!   matrix, representativeness; our additions in `features/additions/`.
//! * [`plan`]: fast path planning over the feature matrix (Algorithm 3); the planning
//!   index and our additions in `plan/index.rs` and `plan/additions/`.
//! * [`search`]: exact 8-connected shortest paths, graph search, the any-angle
//!   reference.
//! * [`geom`]: distances, angles and the Morton order.
//! * [`assign`]: activity-based task assignment and the Hungarian optimum.
//! * [`sim`]: the multi-robot rescue simulation and its collision checker.
//! * [`visibility`]: which cells a segment touches; straight-line checks through the
//!   activity landscape.
//!
//! The core never opens files, draws or imports Python.

pub mod assign;
pub mod error;
pub mod features;
pub mod field;
pub mod geom;
pub mod grid;
pub mod plan;
pub mod search;
pub mod sim;
pub mod visibility;

#[cfg(test)]
mod testkit;

pub use error::{Error, Result};
pub use field::{ActivityKey, Field, FieldParams, SteadyReport};
pub use grid::{Cell, Grid};
/// Re-exported so that callers can size thread pools for the parallel kernels.
pub use rayon;
