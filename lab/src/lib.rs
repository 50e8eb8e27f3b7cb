//! `lawer-lab`: research diagnostics beside lawer, not part of the product (`publish = false`).
//!
//! - [`upright`]: which upright states a bounded action can hold at all (docs/acrobot.md);
//! - [`planner`]: whether a controller that knows the plant meets the acrobot's success
//!   criterion (exact-model CEM-MPC, docs/acrobot.md);
//! - `examples/rest_point.rs`, `examples/walls.rs`: why LAWER's puddle agents rest short of
//!   the goal (docs/results.md).
#![deny(unsafe_code)]
#![allow(clippy::needless_range_loop)]
#![deny(missing_docs)]

pub mod planner;
pub mod upright;
