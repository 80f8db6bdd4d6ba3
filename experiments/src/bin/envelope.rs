//! `envelope`: the stability limit against the push direction (settings:
//! `experiments/envelope.toml`).

use aphri_experiments::framework::cli::{StudyArgs, print_outcome, study_main};
use aphri_experiments::studies::envelope::Envelope;
use clap::Parser;

fn main() -> std::process::ExitCode {
    let args = StudyArgs::parse();
    match study_main("envelope", &args, Envelope::load) {
        Ok(outcome) => {
            print_outcome("envelope", &outcome, &args.out_or_default("envelope"));
            std::process::ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("envelope: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}
