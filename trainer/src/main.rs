//! The `lawer` binary: see [`lawer_trainer::cli`].

use clap::Parser;

fn main() {
    let cli = lawer_trainer::cli::Cli::parse();
    if let Err(e) = lawer_trainer::cli::run(cli) {
        eprintln!("lawer: {}", e.message);
        std::process::exit(e.code);
    }
}
