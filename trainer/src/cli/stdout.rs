//! What the subcommands print on standard output. A reader that goes away before the output
//! ends (`lawer inspect F | head -1`) ends the program quietly with status 141, what a
//! program killed by `SIGPIPE` reports, instead of the panic `println!` gives; any other
//! write failure is one line on stderr and status 1.

use std::fmt;
use std::io::{self, Write};

/// Writes one line (`args` and a newline) to standard output.
pub fn line(args: fmt::Arguments<'_>) {
    let mut out = io::stdout().lock();
    if let Err(e) = out.write_fmt(args).and_then(|()| out.write_all(b"\n")) {
        failed(&e)
    }
}

fn failed(e: &io::Error) -> ! {
    if e.kind() == io::ErrorKind::BrokenPipe {
        std::process::exit(141);
    }
    eprintln!("lawer: cannot write to standard output: {e}");
    std::process::exit(1)
}
