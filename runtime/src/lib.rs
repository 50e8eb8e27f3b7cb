//! `lawer-runtime`: what runs on the controller. `no_std`, no allocation, safe Rust only
//! (`forbid(unsafe_code)`).
//!
//! - [`Policy`] loads a snapshot into fixed-capacity storage (`S` state dims, `A` action dims
//!   and at most `M` support points, all const generics), validating every byte first, and
//!   evaluates the Gaussian policy of eq. 15 in `f32` through the same code the trainer runs
//!   in `f64` ([`lawer_shared::policy`]).
//! - [`controller`] closes the loop over a simulated plant from [`lawer_shared`].
//!
//! ```
//! # use lawer_runtime::Policy;
//! let bytes = [0u8; 3];
//! let err = Policy::<2, 1, 64>::load(&bytes).unwrap_err();
//! assert!(matches!(err, lawer_runtime::SnapshotError::Truncated { .. }));
//! ```
#![no_std]
#![forbid(unsafe_code)]
// Index loops read like the equations they implement.
#![allow(clippy::needless_range_loop)]
#![deny(missing_docs)]

pub mod controller;
mod policy;

pub use lawer_shared::policy::{EvalError, PolicyOutput};
pub use lawer_shared::snapshot::SnapshotError;
pub use policy::Policy;
