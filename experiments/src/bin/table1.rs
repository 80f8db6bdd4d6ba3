//! `table1`: the paper's Table I campaign (settings: `experiments/table1.toml`).

use clap::Parser;

fn main() -> std::process::ExitCode {
    let args = aphri_experiments::framework::cli::StudyArgs::parse();
    match aphri_experiments::framework::reproduce::table1_main(&args) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("table1: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}
