//! `aphri qp replay FILE --solver NAME`: not implemented yet (issue 3).

use std::process::ExitCode;

/// Arguments of `aphri qp`.
#[derive(Debug, clap::Args)]
pub struct QpArgs {
    /// Recorded QP sequence (JSON lines).
    pub file: Option<std::path::PathBuf>,
}

/// Runs the subcommand.
pub fn run(_args: QpArgs) -> ExitCode {
    eprintln!("aphri qp: not implemented yet");
    ExitCode::from(2)
}
