//! Our additions to Algorithm 3, each behind a switch of
//! [`FeatureParams`](crate::features::FeatureParams); with all of them off a plan follows
//! the paper's rules.
//!
//! * [`join`]: local joins (`join_radius`);
//! * [`corners`]: the corner graph (`corners`).

pub mod corners;
pub mod join;
