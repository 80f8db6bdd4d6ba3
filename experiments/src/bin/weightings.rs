//! `weightings`: each pseudoinverse weighting crossed with each QP formulation (settings:
//! `experiments/weightings.toml`).

use aphri_experiments::framework::cli::{StudyArgs, print_outcome, study_main};
use aphri_experiments::studies::weightings::Weightings;
use clap::Parser;

fn main() -> std::process::ExitCode {
    let args = StudyArgs::parse();
    match study_main("weightings", &args, Weightings::load) {
        Ok(outcome) => {
            print_outcome("weightings", &outcome, &args.out_or_default("weightings"));
            std::process::ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("weightings: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}
