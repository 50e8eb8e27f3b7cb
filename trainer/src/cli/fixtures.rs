//! `lawer fixtures`: regenerates fixtures/ ([`crate::fixtures`]).

use super::plumbing::{create_dir, write_atomic, write_json, CliError};
use serde_json::json;
use std::path::PathBuf;

/// `lawer fixtures`.
#[derive(clap::Args, Debug)]
pub struct FixturesArgs {
    /// Folder to write into.
    #[arg(long, default_value = "fixtures")]
    pub dir: PathBuf,
    /// Rewrite only DIR/signed/ from the existing DIR/pendulum.lawer (seconds, not minutes).
    #[arg(long)]
    pub signed_only: bool,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Writes DIR/signed/ from `snapshot` ([`crate::fixtures::signed`]).
fn write_signed(dir: &std::path::Path, snapshot: &[u8]) -> Result<(), CliError> {
    let signed = dir.join("signed");
    create_dir(&signed)?;
    let files = crate::fixtures::signed(snapshot).map_err(|e| CliError::input(e.to_string()))?;
    for (name, bytes) in files {
        write_atomic(&signed.join(name), &bytes)?;
    }
    Ok(())
}

/// Runs `lawer fixtures`.
pub fn run(args: FixturesArgs) -> Result<(), CliError> {
    let dir = &args.dir;
    create_dir(dir)?;
    if args.signed_only {
        let path = dir.join("pendulum.lawer");
        let bytes = super::plumbing::read_snapshot(&path)?;
        write_signed(dir, &bytes)?;
        println!("wrote {}", dir.join("signed").display());
        return Ok(());
    }
    let f = crate::fixtures::pendulum().map_err(|e| CliError::other(e.to_string()))?;
    write_atomic(&dir.join("pendulum.lawer"), &f.snapshot)?;
    write_json(&dir.join("pendulum.golden.json"), &f.golden)?;
    // The firmware compares against this number; a plain text file keeps it free of JSON.
    write_atomic(
        &dir.join("pendulum.return.txt"),
        format!("{:.9}\n", f.runtime_return).as_bytes(),
    )?;
    write_signed(dir, &f.snapshot)?;
    let budgets = dir.join("budgets");
    create_dir(&budgets)?;
    for (m, bytes, ret) in &f.budgets {
        write_atomic(&budgets.join(format!("pendulum-m{m}.lawer")), bytes)?;
        write_atomic(
            &budgets.join(format!("pendulum-m{m}.return.txt")),
            format!("{ret:.9}\n").as_bytes(),
        )?;
    }
    if args.json {
        let summary = json!({
            "fixture": dir.join("pendulum.lawer").display().to_string(),
            "bytes": f.snapshot.len(),
            "support_points": f.support_points,
            "full_return": f.full_return,
            "runtime_return": f.runtime_return,
            "golden_states": f.golden_states,
        });
        println!("{summary}");
    } else {
        println!(
            "{}: {} bytes, {} support points, return {:.3} (full policy {:.3}); {} golden states",
            dir.join("pendulum.lawer").display(),
            f.snapshot.len(),
            f.support_points,
            f.runtime_return,
            f.full_return,
            f.golden_states
        );
    }
    Ok(())
}
