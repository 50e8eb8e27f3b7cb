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

/// `text` safe to print on a terminal: control characters (escape sequences, carriage
/// returns, newlines, bidirectional overrides) written as `\u{..}` escapes, so a snapshot's
/// free text cannot move the cursor, recolour or hide what `lawer` prints around it.
pub fn printable(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        let bidi = matches!(c, '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}' | '\u{200e}' | '\u{200f}');
        if c.is_control() || bidi {
            out.extend(c.escape_unicode());
        } else {
            out.push(c);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::printable;

    #[test]
    fn escapes_and_controls_are_shown_not_obeyed() {
        assert_eq!(printable("lawer 0.1.0"), "lawer 0.1.0");
        assert_eq!(printable("a\x1b[2Kb"), "a\\u{1b}[2Kb");
        assert_eq!(printable("x\ry\n"), "x\\u{d}y\\u{a}");
        assert_eq!(printable("\u{202e}abc"), "\\u{202e}abc");
        assert_eq!(printable("θ=π"), "θ=π");
    }
}
