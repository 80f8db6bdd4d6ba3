//! A study: a deterministic list of independent units (a simulation, or a
//! scheme's bisection along one direction), each giving a serializable
//! result, and a step that turns all the results into the study's tables,
//! figures and report section. Running the units in slices (`--shard K/N`,
//! [`crate::framework::shard`]) and merging the slices' results gives exactly the
//! outputs of one run, because the outputs are written from the results in
//! the units' order only.

use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::framework::error::ExperimentError;
use crate::framework::progress::progress_bar;
use crate::framework::section::Section;

/// One study. `units` must be the same list, in the same order, on every
/// machine and every call for the same settings; `run_unit` must depend on
/// the unit only (seeded, no shared state), so that a unit gives the same
/// result whichever shard or thread runs it.
pub trait Study: Sync + Sized {
    /// The study's name: its binary, its settings file `<name>.toml`, its
    /// output folder, its partial files.
    const NAME: &'static str;
    /// What a unit is (a scheme and an amplitude, a direction, a sample).
    type Unit: Sync;
    /// A unit's result.
    type Result: Serialize + DeserializeOwned + Send;

    /// Reads the settings file `config` and builds the study, shortened to
    /// the settings' `[quick]` when `quick`.
    fn load(config: &Path, quick: bool) -> Result<Self, ExperimentError>;

    /// The units, in their one order.
    fn units(&self) -> Vec<Self::Unit>;

    /// Runs one unit. A diverging simulation is a result; an error means
    /// the unit could not be run at all (a settings or scenario error).
    fn run_unit(&self, unit: &Self::Unit) -> Result<Self::Result, ExperimentError>;

    /// Writes the tables and the figures into `out` from every unit's
    /// result (in the units' order) and returns the report section.
    fn write(
        &self,
        units: &[Self::Unit],
        results: &[Self::Result],
        out: &Path,
    ) -> Result<Section, ExperimentError>;

    /// The settings text that produced the results: written beside them and
    /// fingerprinted into partial files, so that merging shards of
    /// different settings is an error.
    fn settings_text(&self) -> &str;
}

/// Runs `indices` of `units` in parallel (rayon), results in the indices'
/// order, with a progress bar when `progress`.
pub fn run_units<S: Study>(
    study: &S,
    units: &[S::Unit],
    indices: &[usize],
    progress: bool,
) -> Result<Vec<S::Result>, ExperimentError> {
    let bar = progress_bar(progress, indices.len() as u64, S::NAME);
    let results = indices
        .par_iter()
        .map(|&i| {
            let r = study.run_unit(&units[i]);
            bar.inc(1);
            r
        })
        .collect::<Result<Vec<_>, _>>();
    bar.finish_and_clear();
    results
}

/// Runs every unit of `study` and writes its outputs into `out` (the
/// settings text as `settings.toml` too).
pub fn run_study<S: Study>(
    study: &S,
    out: &Path,
    progress: bool,
) -> Result<Section, ExperimentError> {
    let units = study.units();
    let all: Vec<usize> = (0..units.len()).collect();
    let results = run_units(study, &units, &all, progress)?;
    write_all(study, &units, &results, out)
}

/// Writes `settings.toml` and the study's outputs.
pub fn write_all<S: Study>(
    study: &S,
    units: &[S::Unit],
    results: &[S::Result],
    out: &Path,
) -> Result<Section, ExperimentError> {
    crate::shared::files::write(&out.join("settings.toml"), study.settings_text())?;
    let mut section = study.write(units, results, out)?;
    section.files.insert(0, PathBuf::from("settings.toml"));
    Ok(section)
}
