//! `lawer-runtime`: what runs on the controller. `no_std`, no allocation, safe Rust only
//! (`forbid(unsafe_code)`).
//!
//! - [`Policy`] validates a snapshot's bytes once (`S` state dims and `A` action dims are
//!   const generics) and then evaluates the Gaussian policy of eq. 15 in `f32` straight from
//!   them (a snapshot in flash costs no RAM), visiting only the cells of the snapshot's
//!   spatial index within the kernel cut-off, through the same code the trainer runs in `f64`
//!   ([`lawer_shared::policy`]). docs/runtime.md has its cost.
//! - [`QuantizedPolicy`] does the same for a fixed-point snapshot (`lawer compact
//!   --quantize`): integer arithmetic per support point, for cores without an FPU.
//! - [`controller::Evaluate`] is what both have in common: the controller loop flies either.
//! - [`signature`] (feature `signature`): `Policy::load_signed` accepts a snapshot only if
//!   it is signed by the key the firmware was built with (Ed25519, `ed25519-dalek`).
//! - [`controller`] closes the loop over a simulated plant from [`lawer_shared`].
//! - [`selftest`](selftest()) checks a loaded policy on its target against the golden vectors
//!   `lawer golden` made on the host (its identity, then its arithmetic).
//!
//! ```
//! # use lawer_runtime::Policy;
//! let bytes = [0u8; 3];
//! let err = Policy::<2, 1>::load(&bytes).unwrap_err();
//! assert!(matches!(err, lawer_runtime::SnapshotError::Truncated { .. }));
//! ```
#![no_std]
#![forbid(unsafe_code)]
// Index loops read like the equations they implement.
#![allow(clippy::needless_range_loop)]
#![deny(missing_docs)]

pub mod controller;
mod policy;
mod quantized;
pub mod selftest;
#[cfg(feature = "signature")]
pub mod signature;

pub use lawer_shared::policy::{EvalError, PolicyOutput};
pub use lawer_shared::snapshot::SnapshotError;
pub use lawer_shared::worst_case::WorstCase;
pub use policy::{Policy, Trace};
pub use quantized::QuantizedPolicy;
pub use selftest::{selftest, Golden};
