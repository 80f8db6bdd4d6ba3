//! `reproduce`: every registered study (`aphri_experiments::studies::STUDIES`:
//! table1, scenario1, weightings, envelope, stiffness_laws, solvers,
//! mismatch), each into `out/<study>/`, and `out/REPORT.md`.

use clap::Parser;

fn main() -> std::process::ExitCode {
    let args = aphri_experiments::framework::reproduce::ReproduceArgs::parse();
    let studies = aphri_experiments::studies::STUDIES;
    match aphri_experiments::framework::reproduce::reproduce_main(args, studies) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("reproduce: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}
