//! `lawer report`: experiment results aggregated into CSV, figures and report.md.

use super::plumbing::CliError;
use std::path::PathBuf;

/// `lawer report DIR`.
#[derive(clap::Args, Debug)]
pub struct ReportArgs {
    /// The results folder of `lawer experiment`.
    pub dir: PathBuf,
    /// Output folder (default: DIR/report).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Runs `lawer report`.
pub fn run(args: ReportArgs) -> Result<(), CliError> {
    let results = crate::report::load(&args.dir).map_err(CliError::input)?;
    let out = args.out.unwrap_or_else(|| args.dir.join("report"));
    let files = crate::report::write(&results, &out).map_err(CliError::other)?;
    if args.json {
        say!(
            "{}",
            serde_json::json!({"trials": results.len(), "files": files})
        );
    } else {
        say!(
            "{} trials -> {}, {}, {} and {} figures{}",
            results.len(),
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
    }
    Ok(())
}
