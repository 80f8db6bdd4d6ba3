//! `stiffness_laws`: drag the EE out of the region and let go, for every
//! stiffness law x anchor x region (settings: `experiments/stiffness_laws.toml`).

use aphri_experiments::framework::cli::{StudyArgs, print_outcome, study_main};
use aphri_experiments::studies::stiffness_laws::{NAME, StiffnessLaws};
use clap::Parser;

fn main() -> std::process::ExitCode {
    let args = StudyArgs::parse();
    match study_main(NAME, &args, StiffnessLaws::load) {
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
