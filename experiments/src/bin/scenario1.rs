//! `scenario1`: the paper's scenario 1 (Sec. IV-B, Figs. 4-8) per scheme
//! (settings: `experiments/scenario1.toml`).

use aphri_experiments::framework::cli::{StudyArgs, print_outcome, study_main};
use aphri_experiments::studies::scenario1::Scenario1;
use clap::Parser;

fn main() -> std::process::ExitCode {
    let args = StudyArgs::parse();
    match study_main("scenario1", &args, Scenario1::load) {
        Ok(outcome) => {
            print_outcome("scenario1", &outcome, &args.out_or_default("scenario1"));
            std::process::ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("scenario1: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}
