//! What registering a study gives the framework: its name and, as plain
//! functions, its binary's run and its part of `reproduce`, and the `main`
//! of a registered study's binary (a study's unit
//! and result types stay its own). The list itself is
//! [`crate::studies::STUDIES`].

use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;

use clap::Parser;

use crate::framework::cli::{Outcome, StudyArgs, print_outcome, study_main};
use crate::framework::error::ExperimentError;
use crate::framework::report::StudyReport;
use crate::framework::study::{Study, run_study};

/// A registered study.
#[derive(Debug, Clone, Copy)]
pub struct Registered {
    /// [`Study::NAME`]: its binary, its settings `<name>.toml`, its folder.
    pub name: &'static str,
    /// Its binary's work: load, then run whole, run a slice, or merge.
    pub main: fn(&StudyArgs) -> Result<Outcome, ExperimentError>,
    /// Its part of `reproduce`: loads it from the settings file (with
    /// `--quick` or not) and runs it whole into `<out>/<name>`, timed.
    pub reproduce: fn(&Path, bool, &Path) -> Result<StudyReport, ExperimentError>,
}

impl Registered {
    /// The registration of `S`.
    pub const fn of<S: Study>() -> Self {
        Self {
            name: S::NAME,
            main: study_main::<S>,
            reproduce: load_and_run_timed::<S>,
        }
    }
}

/// Loads `S` from `config` and runs it whole into `out_root/<name>`, timed.
fn load_and_run_timed<S: Study>(
    config: &Path,
    quick: bool,
    out_root: &Path,
) -> Result<StudyReport, ExperimentError> {
    run_timed(&S::load(config, quick)?, out_root)
}

/// Runs `study` whole into `out_root/<name>` and times it.
pub fn run_timed<S: Study>(study: &S, out_root: &Path) -> Result<StudyReport, ExperimentError> {
    let started = Instant::now();
    let units = study.units().len();
    let section = run_study(study, &out_root.join(S::NAME), true)?;
    let wall_time_s = started.elapsed().as_secs_f64();
    eprintln!("{}: {units} units in {wall_time_s:.1} s", S::NAME);
    Ok(StudyReport {
        folder: S::NAME.to_owned(),
        section,
        wall_time_s,
        units,
    })
}

/// The `main` of the binary of study `name` (`src/bin/<name>.rs`, its file
/// name): parses the command line, runs the study of that name in
/// `studies` and prints what it did; on an error prints `<name>: <error>`
/// and exits with failure.
pub fn binary_main(name: &str, studies: &[Registered]) -> ExitCode {
    let Some(study) = studies.iter().find(|s| s.name == name) else {
        eprintln!("{name}: no study of this name is registered");
        return ExitCode::FAILURE;
    };
    let args = StudyArgs::parse();
    match (study.main)(&args) {
        Ok(outcome) => {
            print_outcome(name, &outcome, &args.out_or_default(name));
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("{name}: {e}");
            ExitCode::FAILURE
        }
    }
}
