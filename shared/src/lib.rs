//! `lawer-shared`: the `no_std`, allocation-free core that the trainer, the runtime and the
//! firmware agree on.
//!
//! - [`task`] and its implementations ([`pendulum`], [`acrobot`], [`puddle`]): the paper's
//!   benchmark plants exactly as docs/design.md defines them (dynamics, rewards, bounds, starts).
//! - [`kernel`]: the Gaussian kernels `w_i(s) = exp(-(s_i - s)^T D (s_i - s))` with wrapped
//!   angle differences (paper section 4).
//! - [`ridge`]: the locally weighted ridge regression behind eqs. 13, 14 and 15.
//! - [`policy`]: the Gaussian policy of eq. 15, generic over `f32`/`f64`, the one
//!   implementation that both the trainer (f64) and the runtime (f32) run.
//! - [`real`]: `f32`/`f64` with `exp`/`ln` from `libm` in every build;
//! - [`snapshot`]: the byte format of an exported policy (framing, schema, CRC).
//! - [`quant`]: fixed-point policies for cores without an FPU (format and integer eq. 15).
//! - [`worst_case`]: the most cells and points one evaluation of a snapshot can read.
#![no_std]
#![forbid(unsafe_code)]
// Index loops read like the equations they implement.
#![allow(clippy::needless_range_loop)]
#![deny(missing_docs)]

pub mod acrobot;
pub mod angle;
pub mod catch;
pub mod episode;
pub mod exp;
pub mod grid;
pub mod kernel;
pub mod pendulum;
pub mod policy;
pub mod puddle;
pub mod quant;
pub mod real;
pub mod ridge;
pub mod rk4;
pub mod settings;
pub mod snapshot;
pub mod task;
pub mod worst_case;

pub use task::{Step, Task, TaskId};
