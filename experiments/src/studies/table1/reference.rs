//! The Table I settings another study builds on.

use std::path::{Path, PathBuf};

use crate::framework::error::ExperimentError;
use crate::studies::table1::settings::Table1Settings;

/// The Table I settings another study builds on: its `table1` key, a path
/// relative to the study's settings file.
#[derive(Debug, Clone)]
pub struct Table1Ref {
    /// The Table I settings file.
    pub file: PathBuf,
    /// Its text.
    pub text: String,
    /// The settings.
    pub settings: Table1Settings,
    /// Its base scenario as read, as TOML.
    pub scenario_text: String,
}

impl Table1Ref {
    /// Reads the Table I settings at `relative` to the study's `config`.
    pub fn read(config: &Path, relative: &Path) -> Result<Self, ExperimentError> {
        let dir = config.parent().unwrap_or(Path::new("."));
        let file = dir.join(relative);
        let text = std::fs::read_to_string(&file).map_err(|e| ExperimentError::Config {
            file: config.display().to_string(),
            line: None,
            key: "table1".into(),
            reason: format!("cannot read {}: {e}", file.display()),
        })?;
        let settings = Table1Settings::from_str(&text, &file)?;
        let (scenario, _, _) = crate::studies::table1::columns::base_scenario(&settings, &file)?;
        let scenario_text = toml::to_string(&scenario).unwrap_or_default();
        Ok(Self {
            file,
            text,
            settings,
            scenario_text,
        })
    }

    /// The settings text study `name` fingerprints and writes beside its
    /// results: a `--quick` marker, its own text, then Table I's and its base
    /// scenario's as read (so that shards of other Table I settings do not
    /// merge).
    pub fn record(&self, name: &str, quick: bool, own: &str, relative: &Path) -> String {
        format!(
            "# {name}{}\n{own}\n# ---- {} (the Table I settings read) ----\n{}\n\
             # ---- Table I's base scenario, as read ----\n{}",
            if quick { " --quick" } else { "" },
            relative.display(),
            self.text,
            self.scenario_text
        )
    }
}
