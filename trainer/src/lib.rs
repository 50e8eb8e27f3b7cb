//! `lawer-trainer`: LAWER on the host.
//!
//! Read it top to bottom next to the paper:
//! - [`fqi`]: the FQI loop of eqs. 1-2 / Algorithm 1, generic over the regressors;
//! - [`lawer`]: the LAWER regressors (eqs. 11-14), fast sparse path;
//! - [`moments`]: eq. 14's sums from per-point products where the state has no angle;
//! - [`dense`]: the same equations, dense, as a reference;
//! - [`policy`]: the eq. 15 policy in `f64` (the shared implementation) and its export;
//! - [`baselines`]: the paper's CE-Tree, CE-Net and CE-LWR, sharing the FQI data handling;
//! - [`compact`]: a policy with a support budget for microcontrollers;
//! - [`data`]: the history, data collection and local forgetting (section 4.1);
//! - [`problem`]: dims, bounds, kernels and discount of a task or of logged data;
//! - [`bandwidth`]: choosing the kernel `D` from data by leave-one-out error;
//! - [`train`]: the online loop of collections and FQI runs;
//! - [`transitions_file`]: batch data files (`lawer fit`, `lawer train --save-data`);
//! - [`experiment`] and [`report`]: trials of every algorithm, their aggregation and figures;
//! - [`neighbours`]: fixed-radius neighbour search for the kernels;
//! - [`upright`]: which upright states a bounded action can hold at all (task analysis);
//! - [`cli`]: the `lawer` command line.
#![deny(unsafe_code)]
// Index loops read like the equations they implement.
#![allow(clippy::needless_range_loop)]
#![warn(missing_docs)]

pub mod bandwidth;
pub mod baselines;
pub mod bench;
pub mod cli;
pub mod compact;
pub mod data;
pub mod dense;
pub mod experiment;
pub mod fixtures;
pub mod fqi;
pub mod lawer;
pub mod moments;
pub mod neighbours;
pub mod policy;
pub mod problem;
pub mod report;
pub mod tasks;
pub mod train;
pub mod transitions_file;
pub mod upright;
