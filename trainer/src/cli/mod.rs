//! The `lawer` command line (docs/design.md, "Command line"): one file per subcommand, each
//! with its arguments (checked by clap's value parsers and the parameters' `check()`) and its
//! work; what they share is in `plumbing`. Nothing outside `cli` imports from it.

/// `println!` for the subcommands' output, through [`stdout::line`] (a closed pipe is a quiet
/// exit, not a panic).
macro_rules! say {
    ($($arg:tt)*) => {
        $crate::cli::stdout::line(format_args!($($arg)*))
    };
}

mod bench;
mod compact;
mod experiment;
mod fit;
mod fixtures;
mod golden;
mod inspect;
mod inspect_quantized;
mod kernels;
mod keygen;
mod plant;
mod plumbing;
mod progress;
mod report;
mod run;
mod run_starts;
mod sample;
mod sign;
mod stdout;
mod train;
mod upgrade;

pub use compact::convert as convert_snapshot;
pub use fit::{fit_arrays, parse_args as parse_fit_args, FitArgs, Fitted};
pub use golden::{parse_states, vectors as golden_vectors};
pub use inspect::summary as inspect_summary;
pub use plumbing::{read_at_most, write_atomic, CliError};
pub use stdout::printable;

use clap::{Parser, Subcommand};

/// `lawer`: learn smooth continuous-action controllers with LAWER and run them.
#[derive(Parser, Debug)]
#[command(name = "lawer", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Train LAWER on a task; writes DIR/policy.lawer and DIR/report.json.
    Train(train::TrainArgs),
    /// Shrink a snapshot to at most M support points, changing the policy as little as possible.
    Compact(compact::CompactArgs),
    /// Load a snapshot with the runtime and print a summary.
    Inspect(inspect::InspectArgs),
    /// Run a snapshot with the runtime in the simulated control loop.
    Run(run::RunArgs),
    /// Fit LAWER to a file of logged transitions (no data collection) and export a snapshot:
    /// for a built-in task (`--task`), or for your own system (`--state-dims` and
    /// `--action-bounds`).
    Fit(fit::FitArgs),
    /// Write batch data of a built-in task from an untrained, exploring controller (episodes
    /// from random starts with random actions), in the format `lawer fit` reads.
    Sample(sample::SampleArgs),
    /// Run independent trials of LAWER and the CE baselines on a task, one result file per
    /// (task, algorithm, trial) under DIR/TASK/ALGORITHM/trial-K.json; finished trials are
    /// skipped, so a killed run resumes.
    Experiment(experiment::ExperimentArgs),
    /// Aggregate experiment results into CSV, figures (PNG and SVG) and report.md.
    Report(report::ReportArgs),
    /// Regenerate fixtures/: the compact pendulum snapshot, golden vectors, runtime return.
    Fixtures(fixtures::FixturesArgs),
    /// Golden vectors of any snapshot for its self-test on target: states and the host's
    /// outputs as JSON, a Rust module (`lawer_runtime::selftest`) and a C header
    /// (`lawer_selftest`).
    Golden(golden::GoldenArgs),
    /// Time the sparse LAWER regressors against the dense reference on pendulum data.
    Bench(bench::BenchArgs),
    /// Rewrite a snapshot of an older format (1) in the current one (2), adding its index.
    Upgrade(upgrade::UpgradeArgs),
    /// Write a new Ed25519 signing key (KEY) and its public key (KEY.pub).
    Keygen(keygen::KeygenArgs),
    /// Sign a snapshot with a key from `lawer keygen` (Ed25519 over the framed snapshot).
    Sign(sign::SignArgs),
    /// Check that a snapshot is signed by a public key: exit 0, or 2 with the reason.
    Verify(sign::VerifyArgs),
}

/// Runs the parsed command line.
pub fn run(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        Command::Train(args) => train::run(args),
        Command::Compact(args) => compact::run(args),
        Command::Inspect(args) => inspect::run(args),
        Command::Run(args) => run::run(args),
        Command::Fit(args) => fit::run(args),
        Command::Sample(args) => sample::run(args),
        Command::Experiment(args) => experiment::run(args),
        Command::Report(args) => report::run(args),
        Command::Fixtures(args) => fixtures::run(args),
        Command::Golden(args) => golden::run(args),
        Command::Bench(args) => bench::run(args),
        Command::Upgrade(args) => upgrade::run(args),
        Command::Keygen(args) => keygen::run(args),
        Command::Sign(args) => sign::run_sign(args),
        Command::Verify(args) => sign::run_verify(args),
    }
}
