//! `lawer report`: experiment results aggregated into CSV, figures and report.md, merged
//! from the folders of several machines or shards.

use super::plumbing::CliError;
use crate::report::{Loaded, Missing, ReportFiles};
use std::path::PathBuf;

/// `lawer report DIR [DIR...]`.
#[derive(clap::Args, Debug)]
pub struct ReportArgs {
    /// Results folders of `lawer experiment` (one per machine or shard, merged; a trial
    /// found twice, or two settings within one task, is refused).
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Output folder (default: the first DIR's report/).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Fail (exit status 2, nothing written) if a recorded grid has trials without a
    /// result, instead of reporting what is there and listing them.
    #[arg(long)]
    pub complete: bool,
    /// Leave the wall-clock seconds out (written as 0), so that the reports of one grid run
    /// on different machines compare byte for byte.
    #[arg(long)]
    pub no_timings: bool,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// One line per missing trial, with the command that runs its shard again.
fn missing_lines(missing: &[Missing]) -> String {
    missing
        .iter()
        .map(|m| {
            format!(
                "  {} {} trial {}: shard {}/{} ({})",
                m.task,
                m.algorithm,
                m.trial,
                m.shard,
                m.shards,
                m.command_line()
            )
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// `--complete`'s refusal, in one line (errors are): the trials and their shards; `lawer
/// report` without it prints the commands.
fn incomplete(missing: &[Missing]) -> CliError {
    let list: Vec<_> = missing.iter().map(Missing::label).collect();
    CliError::input(format!(
        "{} planned trials have no result: {}; run their shards again",
        missing.len(),
        list.join(", ")
    ))
}

/// The human summary: the files written and what the grids miss.
fn print_written(files: &ReportFiles, loaded: &Loaded, missing: &[Missing]) {
    say!(
        "{} trials -> {}, {}, {} and {} figures{}",
        loaded.results.len(),
        files.summary_csv.display(),
        files.curves_csv.display(),
        files.markdown.display(),
        files.figures.len(),
        if files.png {
            ""
        } else {
            " (SVG only: no TrueType font found; set LAWER_FONT)"
        }
    );
    if loaded.grids.is_empty() {
        say!("no grid recorded: missing trials cannot be told");
    } else if missing.is_empty() {
        say!(
            "{} recorded grids, {} planned trials: nothing missing",
            loaded.grids.len(),
            loaded.planned
        );
    } else {
        eprintln!(
            "{} planned trials have no result:\n{}",
            missing.len(),
            missing_lines(missing)
        );
    }
}

/// Runs `lawer report`.
pub fn run(args: ReportArgs) -> Result<(), CliError> {
    let mut loaded = crate::report::load(&args.dirs).map_err(CliError::input)?;
    let missing = std::mem::take(&mut loaded.missing);
    if args.complete && !missing.is_empty() {
        return Err(incomplete(&missing));
    }
    if args.no_timings {
        for r in &mut loaded.results {
            r.seconds = 0.0;
            r.cycle_seconds.iter_mut().for_each(|s| *s = 0.0);
            r.learning_seconds = r.learning_seconds.map(|_| 0.0);
        }
    }
    let summary = |files: serde_json::Value| {
        serde_json::json!({"trials": loaded.results.len(), "grids": loaded.grids.len(),
                           "planned": loaded.planned, "missing": missing, "files": files})
    };
    if loaded.results.is_empty() {
        // Grids recorded, no trial finished yet: nothing to aggregate, only what is missing.
        if args.json {
            say!("{}", summary(serde_json::Value::Null));
        } else {
            eprintln!(
                "no trial has finished; {} planned trials have no result:\n{}",
                missing.len(),
                missing_lines(&missing)
            );
        }
        return Ok(());
    }
    let out = args.out.unwrap_or_else(|| args.dirs[0].join("report"));
    let files = crate::report::write(&loaded.results, &missing, &out).map_err(CliError::other)?;
    if args.json {
        say!("{}", summary(serde_json::json!(files)));
    } else {
        print_written(&files, &loaded, &missing);
    }
    Ok(())
}
