//! Feature learning, Algorithm 2 of Li & Yang (2024): the robots' poses are distilled
//! into a few feature neurons and a feature matrix `L(g, h)`.
//!
//! Where each part of the algorithm lives:
//!
//! * [`set`]: the learned set, the feature matrix (18) and the representation behind
//!   R_rep (17);
//! * [`learn`]: offering a pose to the channels (turning angle, Euclidean distance Th1,
//!   neural activity), CheckNeighbor and the secondary distance fusion (Th2), and the
//!   optimisation once R_rep = 1 (19)-(20);
//! * [`world`]: keeping the set valid when the world changes;
//! * [`params`]: the thresholds, and the switches of our additions
//!   ([`FeatureParams::paper`] is every one off);
//! * [`additions`]: ours, each behind its switch: chains of neurons along each
//!   trajectory (`chain`) and the graph's repair after learning (`repair`).
//!
//! Learning is incremental: each cell a robot enters is offered with its heading
//! before and after ([`FeatureSet::offer`]); nothing rescans the grid per step except
//! the representation of the cells a change touches. All collision checks go through
//! [`crate::visibility::cells_see_each_other`] on the landscape the caller passes
//! ([`crate::field::safety_field`]). Planning over the set is [`crate::plan`].

pub mod additions;
pub mod learn;
pub mod params;
pub mod set;
pub mod world;

pub use learn::OfferOutcome;
pub use params::FeatureParams;
pub use set::{FeatureSet, MAX_TABLE_NEURONS};
pub use world::WorldUpdate;

#[cfg(test)]
mod tests;
