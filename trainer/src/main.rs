//! The `lawer` binary: see [`lawer_trainer::cli`].

use clap::error::ErrorKind;
use clap::Parser;

fn main() {
    let cli = match lawer_trainer::cli::Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => match e.kind() {
            ErrorKind::DisplayHelp
            | ErrorKind::DisplayVersion
            | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => e.exit(),
            // Bad arguments: one line and exit status 2, like every other bad input.
            _ => {
                let text = e.render().to_string();
                let line = text.lines().next().unwrap_or("bad arguments");
                eprintln!("lawer: {}", line.trim_start_matches("error: "));
                std::process::exit(2);
            }
        },
    };
    if let Err(e) = lawer_trainer::cli::run(cli) {
        eprintln!("lawer: {}", e.message);
        std::process::exit(e.code);
    }
}
