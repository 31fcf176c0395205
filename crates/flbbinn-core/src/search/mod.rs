//! Graph search: exact 8-connected grid paths, and shortest paths on small graphs.

pub mod dijkstra;
pub mod graph;
