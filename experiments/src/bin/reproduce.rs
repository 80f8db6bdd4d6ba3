//! `reproduce`: every experiment (today: table1) and `out/REPORT.md`.

use clap::Parser;

fn main() -> std::process::ExitCode {
    let args = aphri_experiments::app::ReproduceArgs::parse();
    match aphri_experiments::app::reproduce_main(args) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("reproduce: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}
