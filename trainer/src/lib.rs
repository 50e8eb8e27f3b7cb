//! `lawer-trainer`: LAWER on the host (docs/design.md says where each equation lives).
//!
//! Read it top to bottom next to the paper:
//! - [`params`]: every hyper-parameter and its check (a task's own settings sit beside its
//!   plant, [`lawer_shared::settings`]);
//! - [`fqi`]: the FQI loop of eqs. 1-2 / Algorithm 1, generic over the learner;
//! - [`lawer`]: eqs. 11-15, the fast sparse path ([`lawer::sparse`], [`lawer::moments`]) and
//!   the dense reference ([`lawer::dense`]);
//! - [`policy`]: the eq. 15 policy in `f64` (the shared implementation) and its export;
//! - [`history`] and [`collect`]: the history with local forgetting (section 4.1), and data
//!   collection with the stochastic policy;
//! - [`plant`]: the plant as a learner touches it: every step counted by use, and noise;
//! - [`env`]: the online loop on a plant that is only reset and stepped (gymnasium's `Env`,
//!   a physical plant), every step counted;
//! - [`train`]: the online loop of collections and FQI runs; [`starts`]: the start states a
//!   policy is judged from; [`guard`]: `lawer-guard`, the variant beyond the paper whose held
//!   policy never gets worse from the task's start (safe policy improvement); [`lq`]: the
//!   local LQR controllers of `lawer-guard-lq`, fitted to the data where the plant is
//!   locally linear and the reward locally quadratic;
//! - [`offline`] and [`safe`]: value estimates from the history alone, and `lawer-safe`, the
//!   variant that chooses its policy with them, at the paper's plant steps;
//! - [`baselines`]: the paper's CE-Tree, CE-Net and CE-LWR in the same FQI loop;
//! - [`problem`]: dims, bounds, kernels and discount of a task or of logged data;
//! - [`bandwidth`]: choosing the kernel `D` from data by leave-one-out error;
//! - [`compact`]: a policy with a support budget for microcontrollers;
//! - [`flight`]: a snapshot flown by the `f32` runtime on the host;
//! - [`transitions_file`] and [`npz`]: batch data files, CSV and numpy (`lawer fit`,
//!   `lawer train --save-data`); [`thinning`]: local forgetting applied to batch data;
//!   [`batch`]: a file read and thinned as it streams;
//! - [`experiment`] and [`report`]: trials of every algorithm, their aggregation and figures;
//! - [`bench`] and [`fixtures`]: the sparse-against-dense benchmark and the checked-in
//!   fixtures;
//! - [`signing`]: Ed25519 keys and signed snapshots;
//! - [`neighbours`]: fixed-radius neighbour search for the kernels;
//! - [`tasks`]: from a task id to code for its dims;
//! - [`cli`]: the `lawer` command line (nothing above imports it).
#![deny(unsafe_code)]
// Index loops read like the equations they implement.
#![allow(clippy::needless_range_loop)]
#![deny(missing_docs)]

pub mod bandwidth;
pub mod baselines;
pub mod batch;
pub mod bench;
pub mod catch;
pub mod cli;
pub mod collect;
pub mod compact;
pub mod env;
pub mod experiment;
pub mod fixtures;
pub mod flight;
pub mod fqi;
pub mod golden;
pub mod guard;
pub mod history;
pub mod lawer;
pub mod lq;
pub mod neighbours;
pub mod npz;
pub mod offline;
pub mod params;
pub mod plant;
pub mod policy;
pub mod problem;
pub mod report;
pub mod safe;
pub mod signing;
pub mod snapshot;
pub mod starts;
pub mod tasks;
pub mod thinning;
pub mod train;
pub mod transitions_file;
