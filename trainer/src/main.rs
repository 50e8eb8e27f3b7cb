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
                let line = line.trim_start_matches("error: ");
                eprintln!("lawer: {}", lawer_trainer::cli::printable(line));
                std::process::exit(2);
            }
        },
    };
    if let Err(e) = lawer_trainer::cli::run(cli) {
        // One line whatever the message quotes (a file name, a header): control characters
        // are shown escaped, never sent to the terminal.
        eprintln!("lawer: {}", lawer_trainer::cli::printable(&e.message));
        std::process::exit(e.code);
    }
}
