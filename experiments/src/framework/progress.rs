//! The progress bar of a study's runs.

use std::io::IsTerminal;

use indicatif::{ProgressBar, ProgressStyle};

/// One bar of `len` steps on stderr; hidden unless asked for and stderr
/// is a terminal.
pub fn progress_bar(show: bool, len: u64, name: &str) -> ProgressBar {
    if !(show && std::io::stderr().is_terminal()) {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(len);
    if let Ok(style) = ProgressStyle::with_template(
        "{prefix} [{elapsed_precise}] {wide_bar} {pos}/{len} runs, eta {eta}",
    ) {
        bar.set_style(style);
    }
    bar.set_prefix(name.to_owned());
    bar
}
