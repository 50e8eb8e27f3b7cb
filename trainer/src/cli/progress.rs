//! Progress on the terminal (indicatif, drawn on stderr and hidden when it is not a
//! terminal): a spinner for work of unknown length, a bar for counted steps.

use indicatif::{ProgressBar, ProgressStyle};
use std::time::Duration;

/// A spinner showing `message`, ticking on its own until finished.
pub fn spinner(message: String) -> ProgressBar {
    let spinner = ProgressBar::new_spinner();
    spinner.set_message(message);
    spinner.enable_steady_tick(Duration::from_millis(200));
    spinner
}

/// A bar of `len` steps called `unit`, labelled `prefix`.
pub fn bar(len: usize, prefix: &'static str, unit: &str) -> ProgressBar {
    let bar = ProgressBar::new(len as u64);
    let template =
        format!("{{spinner}} {{prefix}} [{{bar:30}}] {{pos}}/{{len}} {unit} {{msg}} ({{elapsed}})");
    bar.set_style(
        ProgressStyle::with_template(&template)
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar.set_prefix(prefix);
    bar
}
