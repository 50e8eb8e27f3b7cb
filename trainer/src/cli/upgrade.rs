//! `lawer upgrade`: a snapshot of an older format rewritten in the current one (same policy,
//! values unchanged, the spatial index added).

use super::plumbing::{self, read_snapshot, write_atomic, CliError};
use crate::policy::LawerPolicy;
use crate::tasks::DimsJob;
use lawer_shared::snapshot;
use std::path::PathBuf;

/// `lawer upgrade SNAPSHOT`.
#[derive(clap::Args, Debug)]
pub struct UpgradeArgs {
    /// The snapshot file (format 1 or 2).
    pub snapshot: PathBuf,
    /// Output file (default: SNAPSHOT with `-v2` before the extension).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Runs `lawer upgrade`.
pub fn run(args: UpgradeArgs) -> Result<(), CliError> {
    let bytes = read_snapshot(&args.snapshot)?;
    let (_, s, a) = crate::snapshot::shape(&bytes)
        .map_err(|e| CliError::input(format!("{}: {e}", args.snapshot.display())))?;
    let out = args.out.unwrap_or_else(|| {
        let stem = args
            .snapshot
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("policy");
        args.snapshot.with_file_name(format!("{stem}-v2.lawer"))
    });
    let job = UpgradeJob { bytes, out };
    plumbing::for_dims(s, a, job)
}

struct UpgradeJob {
    bytes: Vec<u8>,
    out: PathBuf,
}

impl DimsJob for UpgradeJob {
    type Output = Result<(), CliError>;
    fn run<const S: usize, const A: usize, const SA: usize>(self) -> Self::Output {
        let policy = LawerPolicy::<S, A>::from_snapshot(&self.bytes)
            .map_err(|e| CliError::input(e.to_string()))?;
        // The writer's output passes the loader's every check before it replaces anything.
        let bytes = policy
            .try_snapshot()
            .map_err(|e| CliError::input(format!("upgraded snapshot: {e}")))?;
        write_atomic(&self.out, &bytes)?;
        say!(
            "{} support points: {} bytes (format {}) -> {} bytes (format {}); wrote {}",
            policy.support.len(),
            self.bytes.len(),
            u16::from_le_bytes([self.bytes[4], self.bytes[5]]),
            bytes.len(),
            snapshot::VERSION,
            self.out.display()
        );
        Ok(())
    }
}
