//! Our additions to Algorithm 2, each behind a switch of
//! [`FeatureParams`](crate::features::FeatureParams); with all of them off learning
//! follows the paper's rules.
//!
//! * [`chain`]: trajectories covered by chains of neurons that see each other (`chain`);
//! * [`repair`]: the graph's parts joined and its detours bridged after learning
//!   (`repair`).

pub mod chain;
pub mod repair;
