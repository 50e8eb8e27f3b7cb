//! `lawer golden`: golden vectors of any snapshot for its self-test on target
//! ([`crate::golden`]): `DIR/golden.json`, `DIR/golden.rs` (for
//! `lawer_runtime::selftest`) and `DIR/golden.h` (for C `lawer_selftest`).

use super::plumbing::{
    create_dir, read_at_most, read_snapshot, write_atomic, write_json, CliError,
};
use crate::golden::{emit, golden, GoldenError, GoldenSet, States};
use crate::tasks::{dispatch_dims, DimsJob};
use lawer_shared::{quant, snapshot};
use serde_json::json;
use std::path::PathBuf;

/// `lawer golden SNAPSHOT [--states N | --from FILE] --out DIR`.
#[derive(clap::Args, Debug)]
pub struct GoldenArgs {
    /// The snapshot (`f32` or fixed point, any shape).
    pub snapshot: PathBuf,
    /// Golden states to draw near the support points.
    #[arg(long, default_value_t = 256, value_parser = super::plumbing::at_least_one, conflicts_with = "from")]
    pub states: usize,
    /// Take the states from FILE instead: a JSON array of arrays, or CSV / whitespace rows of
    /// S numbers (a header line is skipped).
    #[arg(long)]
    pub from: Option<PathBuf>,
    /// Seed of the drawn states.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// The most bytes a `--from` file may have.
const MAX_STATES_FILE: usize = 64 << 20;

/// Runs `lawer golden`.
pub fn run(args: GoldenArgs) -> Result<(), CliError> {
    let bytes = read_snapshot(&args.snapshot)?;
    let name = args.snapshot.display().to_string();
    let states = match &args.from {
        None => States::Drawn {
            n: args.states,
            seed: args.seed,
        },
        Some(path) => {
            let text = read_at_most(path, MAX_STATES_FILE, "a states file")?;
            let text = String::from_utf8(text)
                .map_err(|_| CliError::input(format!("{}: not UTF-8 text", path.display())))?;
            States::Given(
                parse_states(&text)
                    .map_err(|e| CliError::input(format!("{}: {e}", path.display())))?,
            )
        }
    };
    let set = vectors(&bytes, &states).map_err(|e| CliError::input(format!("{name}: {e}")))?;
    create_dir(&args.out)?;
    let label = args
        .snapshot
        .file_name()
        .map(|f| f.to_string_lossy().into_owned())
        .unwrap_or_else(|| name.clone());
    write_json(&args.out.join("golden.json"), &emit::to_json(&set, &label))?;
    write_atomic(
        &args.out.join("golden.rs"),
        emit::to_rust(&set, &label).as_bytes(),
    )?;
    write_atomic(
        &args.out.join("golden.h"),
        emit::to_c(&set, &label).as_bytes(),
    )?;
    let summary = json!({
        "snapshot": name,
        "out": args.out.display().to_string(),
        "states": set.states.len(),
        "dropped_states": set.dropped,
        "fixed_point": set.fixed_point,
        "state_dim": set.dims.0,
        "action_dim": set.dims.1,
        "files": ["golden.json", "golden.rs", "golden.h"],
    });
    if args.json {
        say!("{summary}");
    } else {
        say!(
            "{} golden states of {} ({}x{}, {}) in {}{}",
            set.states.len(),
            name,
            set.dims.0,
            set.dims.1,
            if set.fixed_point {
                "fixed point"
            } else {
                "f32"
            },
            args.out.display(),
            match set.dropped {
                0 => String::new(),
                d => format!(
                    " ({d} given states dropped: at the cut-off's edge or outside the data)"
                ),
            }
        );
    }
    Ok(())
}

/// The golden vectors of `bytes`, whatever its shape and kind.
pub fn vectors(bytes: &[u8], states: &States) -> Result<GoldenSet, GoldenError> {
    let frame = snapshot::frame(bytes).map_err(GoldenError::Snapshot)?;
    let (s, a) = if frame.quantized {
        let p = quant::parse(bytes).map_err(GoldenError::Snapshot)?;
        (p.state_dim as usize, p.action_dim as usize)
    } else {
        let p = snapshot::parse(bytes).map_err(GoldenError::Snapshot)?;
        (p.state_dim as usize, p.action_dim as usize)
    };
    struct Job<'a>(&'a [u8], &'a States);
    impl DimsJob for Job<'_> {
        type Output = Result<GoldenSet, GoldenError>;
        fn run<const S: usize, const A: usize, const SA: usize>(self) -> Self::Output {
            golden::<S, A>(self.0, self.1)
        }
    }
    dispatch_dims(s, a, Job(bytes, states))
        .unwrap_or(Err(GoldenError::Snapshot(snapshot::SnapshotError::Decode)))
}

/// States from text: a JSON array of arrays, or rows of numbers separated by commas or
/// whitespace (a first line that does not parse is a header).
pub fn parse_states(text: &str) -> Result<Vec<Vec<f64>>, String> {
    if text.trim_start().starts_with('[') {
        return serde_json::from_str(text).map_err(|e| format!("not a JSON array of arrays: {e}"));
    }
    let mut rows = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        let row: Result<Vec<f64>, _> = line
            .split(|c: char| c == ',' || c.is_whitespace())
            .filter(|f| !f.is_empty())
            .map(|f| f.parse::<f64>())
            .collect();
        match row {
            Ok(r) => rows.push(r),
            Err(_) if rows.is_empty() && i == 0 => continue,
            Err(e) => return Err(format!("line {}: {e}", i + 1)),
        }
    }
    Ok(rows)
}
