//! Graph search on grids.

pub mod dijkstra;
