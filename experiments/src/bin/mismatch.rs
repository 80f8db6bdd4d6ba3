//! `mismatch`: the Monte Carlo over perturbed plants, Table I's limit per
//! sample and scheme (settings: `experiments/mismatch.toml`).

use aphri_experiments::framework::cli::{StudyArgs, print_outcome, study_main};
use aphri_experiments::studies::mismatch::MismatchStudy;
use clap::Parser;

fn main() -> std::process::ExitCode {
    let args = StudyArgs::parse();
    match study_main("mismatch", &args, MismatchStudy::load) {
        Ok(outcome) => {
            print_outcome("mismatch", &outcome, &args.out_or_default("mismatch"));
            std::process::ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("mismatch: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}
