//! Table I as a [`Study`]: a unit is one column (a scheme on a plant
//! variant with a solver), its result the column's grid of amplitudes and
//! its bisection; the outputs are the tables, the figures and the report
//! section, written from the columns in their order.

pub mod campaign;
pub mod columns;
pub mod figures;
pub mod paper;
pub mod quasi_static;
pub mod reference;
pub mod report;
pub mod run;
pub mod settings;
pub mod tables;
pub mod write;

use std::path::{Path, PathBuf};

use crate::framework::error::ExperimentError;
use crate::framework::section::Section;
use crate::framework::study::Study;
use crate::shared::files::write;
use crate::studies::table1::campaign::{Campaign, ColumnResult, Table1Results, run_column};
use crate::studies::table1::columns::{Column, columns};
use crate::studies::table1::quasi_static::{
    Capacity, capacities, capacities_csv, capacities_md, rules,
};
use crate::studies::table1::report::{table1_glossary, table1_key_results, table1_section};
use crate::studies::table1::settings::{Plan, Table1Settings};
use crate::studies::table1::write::write_table1;

/// The Table I campaign of one settings file, ready to run.
#[derive(Debug, Clone)]
pub struct Table1Study {
    /// The settings.
    pub settings: Table1Settings,
    /// Their text (written beside the results).
    pub text: String,
    /// The settings file (the base scenario resolves against it).
    pub file: PathBuf,
    /// `--quick`.
    pub quick: bool,
    /// What runs: the pulse train, the amplitudes, the resolution.
    pub plan: Plan,
    /// The columns, in the table's order.
    pub columns: Vec<Column>,
    /// What was skipped, and why.
    pub notes: Vec<String>,
}

impl Table1Study {
    /// As [`Table1Study::load`], from the settings' text; `file` names it
    /// and resolves the base scenario.
    pub fn from_text(text: String, file: &Path, quick: bool) -> Result<Self, ExperimentError> {
        let settings = Table1Settings::from_str(&text, file)?;
        let plan = settings.plan(quick);
        let (columns, notes) = columns(&settings, file)?;
        Ok(Self {
            settings,
            text,
            file: file.to_path_buf(),
            quick,
            plan,
            columns,
            notes,
        })
    }

    /// The campaign the columns' results make.
    pub fn campaign(&self, results: &[ColumnResult]) -> Campaign {
        let plan = &self.plan;
        Campaign {
            results: Table1Results {
                quick: self.quick,
                pulses: plan.pulses.clone(),
                amplitudes: plan.amplitudes.clone(),
                resolution: plan.resolution,
                floor: plan.floor,
                criteria: self.settings.criteria.clone(),
                variants: self.settings.variants.clone(),
                columns: results.to_vec(),
                notes: self.notes.clone(),
            },
            columns: self.columns.clone(),
            plan: plan.clone(),
        }
    }
}

impl Table1Study {
    /// The quasi-static capacities along the pulses' direction, from the
    /// first column's model and initial state.
    pub fn quasi_static(&self) -> Result<Vec<Capacity>, ExperimentError> {
        let Some(column) = self.columns.first() else {
            return Ok(Vec::new());
        };
        let scenario_error = |source| ExperimentError::Scenario {
            scheme: column.scheme.clone(),
            source,
        };
        let model = column.scenario.load_model().map_err(scenario_error)?;
        let state = column
            .scenario
            .initial_state(&model)
            .map_err(scenario_error)?;
        let q = &self.settings.quasi_static;
        capacities(
            &model,
            &state,
            self.plan.pulses.direction,
            &rules(q.vectoring_max_tilt, self.settings.criteria.max_tilt_deg),
            q.step_deg,
        )
    }
}

impl Study for Table1Study {
    type Unit = usize;
    type Result = ColumnResult;

    const NAME: &'static str = "table1";

    /// Reads the settings at `config` and builds the columns.
    fn load(config: &Path, quick: bool) -> Result<Self, ExperimentError> {
        let text = std::fs::read_to_string(config).map_err(|e| ExperimentError::io(config, e))?;
        Self::from_text(text, config, quick)
    }

    fn units(&self) -> Vec<usize> {
        (0..self.columns.len()).collect()
    }

    fn run_unit(&self, unit: &usize) -> Result<ColumnResult, ExperimentError> {
        run_column(&self.columns[*unit], &self.plan, &self.settings.criteria)
    }

    fn write(
        &self,
        _units: &[usize],
        results: &[ColumnResult],
        out: &Path,
    ) -> Result<Section, ExperimentError> {
        let campaign = self.campaign(results);
        let mut files = write_table1(&campaign, out, self.settings.output.runs)?;
        let figures = figures::draw(&figures::hooks(), &campaign, out)?;
        let caps = self.quasi_static()?;
        let direction = self.plan.pulses.direction;
        for (name, text) in [
            (
                "quasi_static.md",
                capacities_md(&caps, direction, self.settings.quasi_static.step_deg),
            ),
            ("quasi_static.csv", capacities_csv(&caps)),
        ] {
            let path = out.join(name);
            write(&path, &text)?;
            files.push(path);
        }
        let markdown = table1_section(
            &campaign,
            &self.settings.report,
            &figures,
            &caps,
            self.settings.quasi_static.step_deg,
        );
        Ok(Section {
            markdown,
            figures,
            files: files
                .into_iter()
                .map(|p| p.strip_prefix(out).map(Path::to_path_buf).unwrap_or(p))
                .collect(),
            key_results: table1_key_results(&campaign.results, &self.settings.report),
            glossary: table1_glossary(&self.settings),
        })
    }

    fn settings_text(&self) -> &str {
        &self.text
    }
}
