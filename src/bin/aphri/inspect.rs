//! `aphri inspect MODEL.toml`: not implemented yet (issue 2).

use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `aphri inspect`.
#[derive(Debug, clap::Args)]
pub struct InspectArgs {
    /// Model manifest (TOML).
    pub model: PathBuf,
}

/// Runs the subcommand.
pub fn run(_args: InspectArgs) -> ExitCode {
    eprintln!("aphri inspect: not implemented yet");
    ExitCode::from(2)
}
