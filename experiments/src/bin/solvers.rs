//! `solvers`: one closed loop recorded with the active set, replayed
//! through every solver, and every solver's own closed loop (settings:
//! `experiments/solvers.toml`).

use aphri_experiments::framework::cli::{StudyArgs, print_outcome, study_main};
use aphri_experiments::studies::solvers::{NAME, Solvers};
use clap::Parser;

fn main() -> std::process::ExitCode {
    let args = StudyArgs::parse();
    match study_main(NAME, &args, Solvers::load) {
        Ok(outcome) => {
            print_outcome(NAME, &outcome, &args.out_or_default(NAME));
            std::process::ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("{NAME}: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}
