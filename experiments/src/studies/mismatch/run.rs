//! One unit of the mismatch study: a scheme on a sample's plant, its
//! limits under both verdicts and its verdicts without a push.

use super::{MismatchStudy, Probe, Stage, Unit, UnitResult, Verdict, VerdictLimit};
use crate::framework::error::ExperimentError;
use crate::shared::bisect::limit_from_grid;
use crate::studies::table1::columns::Column;
use crate::studies::table1::run::run as run_column;

impl MismatchStudy {
    /// The verdict at `amplitude`: from the run already made there, or a
    /// new run (recorded in `runs` with `stage`).
    fn verdict(
        &self,
        column: &Column,
        amplitude: f64,
        stage: Stage,
        verdict: Verdict,
        runs: &mut Vec<Probe>,
    ) -> Result<bool, ExperimentError> {
        if let Some(p) = runs.iter().find(|p| p.amplitude_n == amplitude) {
            return Ok(verdict.of(p));
        }
        let (row, _) = run_column(column, &self.plan.pulses, amplitude, &self.criteria)?;
        let probe = Probe::new(stage, &row);
        let v = verdict.of(&probe);
        runs.push(probe);
        Ok(v)
    }

    /// The limit under `verdict`: the grid walked upward to its first
    /// failure (the amplitudes above it are not run), then Table I's
    /// bisection between the last stable grid amplitude (or the floor) and
    /// that failure, which assumes one change of verdict in that interval;
    /// then the verdict at the fixed amplitude. Runs made before are reused.
    fn limit(
        &self,
        column: &Column,
        verdict: Verdict,
        runs: &mut Vec<Probe>,
    ) -> Result<VerdictLimit, ExperimentError> {
        let mut grid = Vec::new();
        for &a in &self.plan.amplitudes {
            let ok = self.verdict(column, a, Stage::Grid, verdict, runs)?;
            grid.push((a, ok));
            if !ok {
                break;
            }
        }
        let limit = limit_from_grid(&grid, self.plan.resolution, self.plan.floor, |a| {
            self.verdict(column, a, Stage::Bisection, verdict, runs)
        })?;
        let at_fixed = self.verdict(
            column,
            self.settings.fixed_amplitude,
            Stage::Fixed,
            verdict,
            runs,
        )?;
        Ok(VerdictLimit { limit, at_fixed })
    }
}

/// Table I's limit, then the limit of completing (which reuses the runs of
/// the first: a run that meets Table I's verdict completes), then a run
/// without a push (whether the floor's assumption holds).
pub(super) fn run(study: &MismatchStudy, unit: &Unit) -> Result<UnitResult, ExperimentError> {
    let column = study.column(unit.sample, unit.scheme);
    let mut runs = Vec::new();
    let table1 = study.limit(&column, Verdict::Table1, &mut runs)?;
    let completes = study.limit(&column, Verdict::Completes, &mut runs)?;
    let hover_stable = study.verdict(&column, 0.0, Stage::Hover, Verdict::Table1, &mut runs)?;
    let hover_completes =
        study.verdict(&column, 0.0, Stage::Hover, Verdict::Completes, &mut runs)?;
    Ok(UnitResult {
        hover_stable,
        hover_completes,
        sample: study.samples[unit.sample].index,
        scheme: study.columns[unit.scheme].base_scheme.clone(),
        table1,
        completes,
        runs,
    })
}
