//! `lawer compact`: a snapshot shrunk to a support budget ([`crate::compact`]).

use super::plumbing::{self, read_snapshot, snapshot_bytes, write_atomic, CliError};
use super::stdout::printable;
use crate::compact::compact;
use crate::flight::fly;
use crate::policy::LawerPolicy;
use crate::tasks::{dispatch, dispatch_dims, DimsJob, TaskJob};
use crate::train::evaluate;
use lawer_shared::settings::TaskSettings;
use lawer_shared::snapshot;
use lawer_shared::{Task, TaskId};
use serde_json::json;
use std::path::PathBuf;

/// `lawer compact SNAPSHOT --budget M`.
#[derive(clap::Args, Debug)]
pub struct CompactArgs {
    /// The snapshot file.
    pub snapshot: PathBuf,
    /// Support points to keep.
    #[arg(long, value_parser = plumbing::at_least_one)]
    pub budget: usize,
    /// Write a fixed-point snapshot (16-bit codes, integer evaluation, for cores without an
    /// FPU) instead of an `f32` one.
    #[arg(long)]
    pub quantize: bool,
    /// Output file (default: SNAPSHOT with `-mM` before the extension, `-mMq` quantized).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Runs `lawer compact`.
pub fn run(args: CompactArgs) -> Result<(), CliError> {
    let bytes = read_snapshot(&args.snapshot)?;
    let (task, s, a) = crate::snapshot::shape(&bytes)
        .map_err(|e| CliError::input(format!("{}: {e}", args.snapshot.display())))?;
    let id =
        TaskId::from_code(task).ok_or_else(|| CliError::input("snapshot names an unknown task"))?;
    let budget = args.budget;
    let out = args.out.unwrap_or_else(|| {
        let stem = args
            .snapshot
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("policy");
        let q = if args.quantize { "q" } else { "" };
        args.snapshot
            .with_file_name(format!("{stem}-m{budget}{q}.lawer"))
    });
    if super::sign::same_file(&out, &args.snapshot) {
        return Err(CliError::input(format!(
            "{} is the input: compact writes its copy to another --out",
            out.display()
        )));
    }
    if snapshot::frame(&bytes).is_ok_and(|f| f.signature.is_some()) {
        eprintln!(
            "lawer: note: {} is signed; the compacted copy is not (sign it with `lawer sign`)",
            printable(&args.snapshot.display().to_string())
        );
    }
    let job = CompactJob {
        bytes,
        budget,
        out,
        json: args.json,
        quantize: args.quantize,
    };
    // A built-in task's plant also reports the returns; a custom one has none.
    let job = match dispatch(id, job) {
        Ok(done) => return done,
        Err(job) => job,
    };
    plumbing::for_dims(s, a, job)
}

/// The runtime's return flying snapshot bytes on the task's plant (`None` if it fails).
type Flown<'a> = dyn Fn(&[u8]) -> Option<f64> + 'a;

struct CompactJob {
    bytes: Vec<u8>,
    budget: usize,
    out: PathBuf,
    json: bool,
    quantize: bool,
}

impl TaskJob for CompactJob {
    type Output = Result<(), CliError>;
    fn run<T: Task<S, A>, const S: usize, const A: usize, const SA: usize>(
        self,
        task: &T,
        _settings: &TaskSettings<S, A>,
    ) -> Self::Output {
        let flown = |bytes: &[u8]| fly(bytes, task, None, None).ok().map(|e| e.total_return);
        self.compact::<S, A>(Some(&|p| evaluate(task, p)), Some(&flown))
    }
}

impl DimsJob for CompactJob {
    type Output = Result<(), CliError>;
    fn run<const S: usize, const A: usize, const SA: usize>(self) -> Self::Output {
        self.compact::<S, A>(None, None)
    }
}

impl CompactJob {
    fn compact<const S: usize, const A: usize>(
        self,
        plant: Option<&dyn Fn(&LawerPolicy<S, A>) -> f64>,
        runtime: Option<&Flown<'_>>,
    ) -> Result<(), CliError> {
        let full = LawerPolicy::<S, A>::from_snapshot(&self.bytes)
            .map_err(|e| CliError::input(e.to_string()))?;
        let small = compact(&full, self.budget);
        let f32_bytes = snapshot_bytes(&small, "the compacted policy")?;
        let bytes = if self.quantize {
            small
                .to_quantized_snapshot()
                .map_err(|e| CliError::input(format!("cannot quantize: {e}")))?
        } else {
            f32_bytes.clone()
        };
        write_atomic(&self.out, &bytes)?;
        // The runtime's returns: the f32 snapshot and, quantized, the fixed-point one.
        let f32_return = runtime.and_then(|f| f(&f32_bytes));
        let quantized_return = runtime.filter(|_| self.quantize).and_then(|f| f(&bytes));
        let report = json!({
            "task": full.task.name(),
            "budget": self.budget,
            "support_points": small.support.len(),
            "full_support_points": full.support.len(),
            "bytes": bytes.len(),
            "full_bytes": self.bytes.len(),
            "full_return": plant.map(|f| f(&full)),
            "return": plant.map(|f| f(&small)),
            "runtime_f32_return": f32_return,
            "quantized": self.quantize,
            "runtime_quantized_return": quantized_return,
            "out": self.out.display().to_string(),
        });
        if self.json {
            say!("{report}");
        } else {
            let returns = match plant {
                Some(_) => format!(
                    "; return {:.2} -> {:.2}",
                    report["full_return"].as_f64().unwrap_or(f64::NAN),
                    report["return"].as_f64().unwrap_or(f64::NAN)
                ),
                None => String::new(),
            };
            let returns = match (f32_return, quantized_return) {
                (Some(a), Some(b)) => format!(
                    "{returns}; runtime return f32 {a:.2}, fixed-point {b:.2} ({:+.2}%)",
                    100.0 * (b - a) / a.abs()
                ),
                _ => returns,
            };
            say!(
                "{} support points -> {} ({} -> {} bytes){returns}; wrote {}",
                full.support.len(),
                small.support.len(),
                self.bytes.len(),
                bytes.len(),
                self.out.display()
            );
        }
        Ok(())
    }
}

/// Snapshot `bytes` compacted to at most `budget` support points (none: as it is) and, with
/// `quantize`, written as a fixed-point snapshot: what `lawer compact` writes, for callers
/// that are not the command line (the Python face). A signature does not carry over.
pub fn convert(bytes: &[u8], budget: Option<usize>, quantize: bool) -> Result<Vec<u8>, CliError> {
    let (_, s, a) = crate::snapshot::shape(bytes).map_err(|e| CliError::input(e.to_string()))?;
    if budget == Some(0) {
        return Err(CliError::input(
            "the budget must be at least 1 support point",
        ));
    }
    let job = Convert {
        bytes,
        budget,
        quantize,
    };
    dispatch_dims(s, a, job).unwrap_or_else(|_| {
        Err(CliError::input(format!(
            "{s} state and {a} action dims are not supported by this build"
        )))
    })
}

struct Convert<'a> {
    bytes: &'a [u8],
    budget: Option<usize>,
    quantize: bool,
}

impl DimsJob for Convert<'_> {
    type Output = Result<Vec<u8>, CliError>;
    fn run<const S: usize, const A: usize, const SA: usize>(self) -> Self::Output {
        let full = LawerPolicy::<S, A>::from_snapshot(self.bytes)
            .map_err(|e| CliError::input(e.to_string()))?;
        let policy = match self.budget {
            Some(m) => compact(&full, m),
            None => full,
        };
        if self.quantize {
            policy
                .to_quantized_snapshot()
                .map_err(|e| CliError::input(format!("cannot quantize: {e}")))
        } else {
            snapshot_bytes(&policy, "the compacted policy")
        }
    }
}
