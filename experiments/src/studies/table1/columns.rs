//! The table's columns: each scheme on each plant variant, plus the solver
//! check, as a scenario built from the base scenario and the overrides.

use std::path::{Path, PathBuf};

use aphri_control::{Registry, SolverConfig};
use aphri_model::place::parse_toml;
use aphri_sim::Scenario;
use toml::{Table, Value};

use crate::framework::error::ExperimentError;
use crate::shared::toml_merge::merge;
use crate::studies::table1::settings::{BaseScenario, Scheme, Table1Settings, Variant};

/// One column: a scheme on a plant variant with a solver.
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    /// The scheme's name with the variant's suffix (`psfl+lag`).
    pub scheme: String,
    /// The scheme's name in the settings (`psfl`).
    pub base_scheme: String,
    /// The inner-loop solver.
    pub solver: String,
    /// The plant variant's name.
    pub variant: String,
    /// Whether it is the solver check's rerun of a scheme.
    pub solver_check: bool,
    /// The scenario: the base with the scheme's controller and the
    /// variant's plant (the human and the duration are set per run).
    pub scenario: Scenario,
}

impl Column {
    /// `scheme` or, for a solver check, `scheme [solver]`: the column's
    /// heading.
    pub fn label(&self) -> String {
        if self.solver_check {
            format!("{} [{}]", self.scheme, self.solver)
        } else {
            self.scheme.clone()
        }
    }
}

/// The base scenario as a TOML table, its name for messages and the
/// directory its relative paths resolve against.
pub fn base_scenario(
    settings: &Table1Settings,
    settings_file: &Path,
) -> Result<(Table, String, PathBuf), ExperimentError> {
    load_base(&settings.scenario, settings_file)
}

/// [`base_scenario`] for any settings file's `scenario` key (a path
/// relative to `settings_file`, or an inline table).
pub fn load_base(
    scenario: &BaseScenario,
    settings_file: &Path,
) -> Result<(Table, String, PathBuf), ExperimentError> {
    let settings_dir = settings_file
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."));
    match scenario {
        BaseScenario::File(p) => {
            let path = settings_dir.join(p);
            let text = std::fs::read_to_string(&path).map_err(|e| ExperimentError::Config {
                file: settings_file.display().to_string(),
                line: None,
                key: "scenario".into(),
                reason: format!("cannot read the scenario {}: {e}", path.display()),
            })?;
            let table: Table =
                parse_toml(&text, "scenario").map_err(|e| ExperimentError::Config {
                    file: path.display().to_string(),
                    line: e.line,
                    key: e.key,
                    reason: e.what,
                })?;
            let dir = path
                .parent()
                .map(Path::to_path_buf)
                .unwrap_or_else(|| PathBuf::from("."));
            Ok((table, path.display().to_string(), dir))
        }
        BaseScenario::Inline(t) => Ok((
            t.clone(),
            format!("{} [scenario]", settings_file.display()),
            settings_dir,
        )),
    }
}

/// Every column, variants outer, schemes in the settings' order, the solver
/// check's columns after its variant's schemes; and notes on what was
/// skipped (a solver this build lacks).
pub fn columns(
    settings: &Table1Settings,
    settings_file: &Path,
) -> Result<(Vec<Column>, Vec<String>), ExperimentError> {
    let (base, name, dir) = base_scenario(settings, settings_file)?;
    let registry = Registry::with_builtins();
    let mut notes = Vec::new();
    let mut checks = Vec::new();
    if let Some(check) = &settings.solver_check {
        for solver in &check.solvers {
            match registry.build_solver(&SolverConfig::named(solver.clone())) {
                Ok(_) => checks.push(solver.clone()),
                Err(e) => notes.push(format!(
                    "solver check: {solver} skipped, not in this build ({e})"
                )),
            }
        }
    }
    let mut out = Vec::new();
    for variant in &settings.variants {
        for (i, scheme) in settings.schemes.iter().enumerate() {
            out.push(column(
                &base,
                &name,
                &dir,
                settings_file,
                i,
                scheme,
                &scheme.solver,
                variant,
                false,
            )?);
        }
        let Some(check) = &settings.solver_check else {
            continue;
        };
        if check
            .variants
            .as_ref()
            .is_some_and(|v| !v.contains(&variant.name))
        {
            continue;
        }
        let (i, scheme) = settings
            .schemes
            .iter()
            .enumerate()
            .find(|(_, s)| s.name == check.scheme)
            .ok_or_else(|| ExperimentError::Config {
                file: settings_file.display().to_string(),
                line: None,
                key: "solver_check.scheme".into(),
                reason: format!("{:?} is not one of the schemes", check.scheme),
            })?;
        for solver in &checks {
            out.push(column(
                &base,
                &name,
                &dir,
                settings_file,
                i,
                scheme,
                solver,
                variant,
                true,
            )?);
        }
    }
    Ok((out, notes))
}

#[allow(clippy::too_many_arguments)]
fn column(
    base: &Table,
    name: &str,
    dir: &Path,
    settings_file: &Path,
    index: usize,
    scheme: &Scheme,
    solver: &str,
    variant: &Variant,
    solver_check: bool,
) -> Result<Column, ExperimentError> {
    let label = format!("{}{}", scheme.name, variant.suffix);
    let mut scenario = scheme_scenario(
        base,
        name,
        dir,
        settings_file,
        index,
        scheme,
        solver,
        &label,
    )?;
    scenario.spec.plant.rotors.lag = variant.rotor_lag;
    scenario.spec.plant.arm.joint_stops = variant.joint_stops;
    Ok(Column {
        scheme: label,
        base_scheme: scheme.name.clone(),
        solver: solver.to_owned(),
        variant: variant.name.clone(),
        solver_check,
        scenario,
    })
}

/// The scenario `base` (named `name` in messages, its relative paths
/// resolving against `dir`) with `scheme` (the `index`-th of the settings
/// file `settings_file`) merged into its `[controller]` and `solver` as
/// its inner-loop solver; `label` names the scheme in errors. The plant is
/// the base's. Other studies run table1's schemes on their own scenarios
/// through this (one definition of a scheme).
#[allow(clippy::too_many_arguments)]
pub fn scheme_scenario(
    base: &Table,
    name: &str,
    dir: &Path,
    settings_file: &Path,
    index: usize,
    scheme: &Scheme,
    solver: &str,
    label: &str,
) -> Result<Scenario, ExperimentError> {
    let key = format!("schemes[{index}].controller.solver.kind");
    if let Some(kind) = scheme
        .controller
        .get("solver")
        .and_then(|s| s.get("kind"))
        .and_then(Value::as_str)
        && kind != scheme.solver
    {
        return Err(ExperimentError::Config {
            file: settings_file.display().to_string(),
            line: None,
            key,
            reason: format!(
                "{kind:?} contradicts the scheme's solver {:?}: set the solver with `solver` only",
                scheme.solver
            ),
        });
    }
    let mut table = base.clone();
    let controller = table
        .entry("controller")
        .or_insert_with(|| Value::Table(Table::new()));
    let Value::Table(controller) = controller else {
        return Err(ExperimentError::Config {
            file: name.to_owned(),
            line: None,
            key: "controller".into(),
            reason: "must be a table".into(),
        });
    };
    merge(controller, &scheme.controller);
    let mut fragment = Table::new();
    let mut solver_table = Table::new();
    solver_table.insert("kind".into(), Value::String(solver.to_owned()));
    fragment.insert("solver".into(), Value::Table(solver_table));
    merge(controller, &fragment);
    let text = toml::to_string(&table).map_err(|e| ExperimentError::Config {
        file: settings_file.display().to_string(),
        line: None,
        key: format!("schemes[{index}]"),
        reason: format!("cannot write the merged scenario: {e}"),
    })?;
    let file = PathBuf::from(format!(
        "{name} with schemes[{index}] ({}) merged",
        scheme.name
    ));
    Scenario::from_str(&text, &file, dir).map_err(|source| ExperimentError::Scenario {
        scheme: format!("{label} [{solver}]"),
        source,
    })
}
