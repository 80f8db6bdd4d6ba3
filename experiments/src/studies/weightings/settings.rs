//! `experiments/weightings.toml`: the formulations, the weightings, the
//! amplitudes, the limit search and `[quick]`.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use toml::Table;

use crate::framework::error::ExperimentError;
use crate::shared::settings::parse_settings;
use crate::studies::envelope::settings::Bracket;

/// The whole `weightings.toml`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WeightingsSettings {
    /// Table I's settings (relative to this file): the scenario, the pulse
    /// train, the amplitude range, the resolution, the criteria and the
    /// formulations' schemes. Required.
    pub table1: PathBuf,
    /// Table I's plant variant. Default `ideal`.
    #[serde(default = "ideal")]
    pub variant: String,
    /// Table I's schemes whose formulations are crossed with the
    /// weightings, by name, in the tables' order. Required, not empty.
    pub formulations: Vec<String>,
    /// The amplitudes of the runs, N, increasing. Required, not empty.
    pub amplitudes: Vec<f64>,
    /// The weightings, in the tables' order. Required, not empty.
    pub weightings: Vec<NamedWeighting>,
    /// The bracket of the limit search.
    pub search: Bracket,
    /// What `--quick` changes.
    pub quick: QuickWeightings,
}

fn ideal() -> String {
    "ideal".into()
}

/// `[[weightings]]`: a named `redundancy.weighting`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NamedWeighting {
    /// Its name in the tables. Required, unique.
    pub name: String,
    /// The controller's `redundancy.weighting` table (`kind` = `identity`,
    /// `diagonal` with its weights, or `inertia`). Required.
    pub weighting: Table,
}

/// `[quick]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QuickWeightings {
    /// The amplitudes of the runs, N, increasing. Required, not empty.
    pub amplitudes: Vec<f64>,
}

impl WeightingsSettings {
    /// Parses and checks `text` (read from `file`).
    pub fn from_str(text: &str, file: &Path) -> Result<Self, ExperimentError> {
        let config = |key: String, reason: String| ExperimentError::Config {
            file: file.display().to_string(),
            line: None,
            key,
            reason,
        };
        let s: Self = parse_settings(text, file, |_| Ok(()))?;
        let increasing = |key: &str, v: &[f64]| {
            if v.is_empty()
                || v.iter().any(|a| !a.is_finite() || *a < 0.0)
                || v.windows(2).any(|w| w[1] <= w[0])
            {
                Err(config(
                    key.into(),
                    format!("must be finite, >= 0, increasing and not empty, got {v:?}"),
                ))
            } else {
                Ok(())
            }
        };
        increasing("amplitudes", &s.amplitudes)?;
        increasing("quick.amplitudes", &s.quick.amplitudes)?;
        if s.formulations.is_empty() {
            return Err(config("formulations".into(), "must not be empty".into()));
        }
        if s.weightings.is_empty() {
            return Err(config("weightings".into(), "must not be empty".into()));
        }
        for (i, w) in s.weightings.iter().enumerate() {
            if w.name.is_empty() || w.name.contains(['/', ',']) {
                return Err(config(
                    format!("weightings[{i}].name"),
                    "must not be empty nor hold `/` or `,`".into(),
                ));
            }
            if s.weightings[..i].iter().any(|v| v.name == w.name) {
                return Err(config(
                    format!("weightings[{i}].name"),
                    format!("{:?} appears twice", w.name),
                ));
            }
            if !w.weighting.contains_key("kind") {
                return Err(config(
                    format!("weightings[{i}].weighting"),
                    "needs a `kind` (identity, diagonal, inertia)".into(),
                ));
            }
        }
        let b = &s.search;
        if !(b.first_step.is_finite() && b.first_step > 0.0) {
            return Err(config(
                "search.first_step".into(),
                format!("must be finite and positive, got {}", b.first_step),
            ));
        }
        if !(b.growth.is_finite() && b.growth >= 1.0) {
            return Err(config(
                "search.growth".into(),
                format!("must be finite and >= 1, got {}", b.growth),
            ));
        }
        Ok(s)
    }
}

#[cfg(test)]
mod settings_tests {
    use super::*;

    const GOOD: &str = "table1 = \"table1.toml\"\nformulations = [\"joint-space\"]\n\
                        amplitudes = [6.0, 7.0]\n[[weightings]]\nname = \"identity\"\n\
                        weighting = { kind = \"identity\" }\n[search]\nfirst_step = 1.0\n\
                        growth = 2.0\n[quick]\namplitudes = [6.0]\n";

    fn error(text: &str) -> String {
        WeightingsSettings::from_str(text, Path::new("w.toml"))
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn good_settings_parse_and_bad_ones_name_their_key() {
        let s = WeightingsSettings::from_str(GOOD, Path::new("w.toml")).unwrap();
        assert_eq!(s.weightings[0].name, "identity");
        let e = error(&GOOD.replace("[6.0, 7.0]", "[7.0, 6.0]"));
        assert!(e.contains("amplitudes"), "{e}");
        let e = error(&GOOD.replace("{ kind = \"identity\" }", "{ arm = 1.0 }"));
        assert!(e.contains("weightings[0].weighting"), "{e}");
        let e = error(&GOOD.replace("growth = 2.0", "growth = 0.0"));
        assert!(e.contains("search.growth"), "{e}");
    }
}
