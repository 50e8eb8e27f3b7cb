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
    /// Rewrite only DIR/quantized/ from the existing DIR/pendulum.lawer and
    /// DIR/budgets/pendulum-m1024.lawer (seconds, not minutes).
    #[arg(long)]
    pub quantized_only: bool,
    /// Rewrite only the catch fixture (DIR/pendulum-catch.lawer and
    /// DIR/quantized/pendulum-catch.lawer) from the existing DIR/pendulum.lawer.
    #[arg(long)]
    pub catch_only: bool,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Writes DIR/quantized/: the fixture and the M = 1024 budget as fixed-point snapshots
/// (`pendulum.lawer`, `pendulum-m1024.lawer`), the runtime's return on each (`.return.txt`)
/// and the fixture's golden vectors at the f32 fixture's golden states (`pendulum.golden.json`).
fn write_quantized(dir: &std::path::Path) -> Result<(), CliError> {
    let out = dir.join("quantized");
    create_dir(&out)?;
    for (from, name) in [
        (dir.join("pendulum.lawer"), "pendulum"),
        (dir.join("budgets/pendulum-m1024.lawer"), "pendulum-m1024"),
    ] {
        let bytes = super::plumbing::read_snapshot(&from)?;
        let q = crate::fixtures::quantized(&bytes).map_err(CliError::other)?;
        write_atomic(&out.join(format!("{name}.lawer")), &q.snapshot)?;
        write_atomic(
            &out.join(format!("{name}.return.txt")),
            format!("{:.9}\n", q.runtime_return).as_bytes(),
        )?;
        say!(
            "{}: {} bytes, return {:.3} (f32 {:.3})",
            out.join(format!("{name}.lawer")).display(),
            q.snapshot.len(),
            q.runtime_return,
            q.f32_return
        );
        if name == "pendulum" {
            let golden: serde_json::Value = serde_json::from_slice(
                &std::fs::read(dir.join("pendulum.golden.json")).map_err(|e| {
                    CliError::input(format!(
                        "{}: {e}",
                        dir.join("pendulum.golden.json").display()
                    ))
                })?,
            )
            .map_err(|e| CliError::input(e.to_string()))?;
            let states: Vec<[f64; 2]> = serde_json::from_value(golden["states"].clone())
                .map_err(|e| CliError::input(e.to_string()))?;
            let g =
                crate::fixtures::quantized_golden(&q.snapshot, &states).map_err(CliError::other)?;
            write_json(&out.join("pendulum.golden.json"), &g)?;
        }
    }
    Ok(())
}

/// Writes the catch fixture ([`crate::fixtures::catch`]) made from DIR/pendulum.lawer:
/// DIR/pendulum-catch.lawer, its fixed-point copy DIR/quantized/pendulum-catch.lawer, and the
/// runtime's return on each (`.return.txt`).
fn write_catch(dir: &std::path::Path) -> Result<(), CliError> {
    let bytes = super::plumbing::read_snapshot(&dir.join("pendulum.lawer"))?;
    let c = crate::fixtures::catch(&bytes).map_err(CliError::other)?;
    create_dir(&dir.join("quantized"))?;
    for (path, snapshot, ret, acted) in [
        (
            dir.join("pendulum-catch"),
            &c.snapshot,
            c.runtime_return,
            c.catch_steps,
        ),
        (
            dir.join("quantized/pendulum-catch"),
            &c.quantized,
            c.quantized_return,
            c.quantized_catch_steps,
        ),
    ] {
        write_atomic(&path.with_extension("lawer"), snapshot)?;
        write_atomic(
            &path.with_extension("return.txt"),
            format!("{ret:.9}\n").as_bytes(),
        )?;
        say!(
            "{}: {} bytes, return {ret:.3} (the f32 fixture without the catch {:.3}); the catch acts on {acted} of 150 steps ({} laws offered)",
            path.with_extension("lawer").display(),
            snapshot.len(),
            c.without_catch,
            c.laws
        );
    }
    Ok(())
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
        say!("wrote {}", dir.join("signed").display());
        return Ok(());
    }
    if args.quantized_only {
        return write_quantized(dir);
    }
    if args.catch_only {
        return write_catch(dir);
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
    write_quantized(dir)?;
    write_catch(dir)?;
    if args.json {
        let summary = json!({
            "fixture": dir.join("pendulum.lawer").display().to_string(),
            "bytes": f.snapshot.len(),
            "support_points": f.support_points,
            "full_return": f.full_return,
            "runtime_return": f.runtime_return,
            "golden_states": f.golden_states,
        });
        say!("{summary}");
    } else {
        say!(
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
