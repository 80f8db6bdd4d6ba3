//! `experiments/envelope.toml`: which Table I schemes, which directions,
//! the bracket of the limit search; the scenario, the pulse train, the
//! criteria and the schemes themselves come from Table I's settings.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::framework::error::ExperimentError;
use crate::shared::settings::parse_settings;

/// The whole `envelope.toml`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvelopeSettings {
    /// Table I's settings (relative to this file): the base scenario, the
    /// pulse train (its direction replaced), the amplitudes' range and
    /// resolution, the criteria, the schemes. Required.
    pub table1: PathBuf,
    /// The plant variant of Table I the schemes run on. Default `ideal`.
    #[serde(default = "ideal")]
    pub variant: String,
    /// Table I's schemes to sweep, by name (without a variant suffix), in
    /// the tables' order. Required, not empty.
    pub schemes: Vec<String>,
    /// The horizontal directions.
    pub horizontal: Plane,
    /// The vertical directions.
    pub vertical: Plane,
    /// The bracket of the limit search.
    pub search: Bracket,
    /// What `--quick` changes.
    pub quick: Quick,
}

fn ideal() -> String {
    "ideal".into()
}

/// `[horizontal]` / `[vertical]`: how many directions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Plane {
    /// Horizontal: azimuths `k 360 / count` deg from +x_W towards +y_W.
    /// Vertical: elevations from -90 to 90 deg (both included) in the
    /// x_W-z_W plane on the +x_W side (1: elevation 0 only). 0 skips the
    /// plane. Required.
    pub count: usize,
}

/// `[search]`: the coarse bracket before the bisection.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bracket {
    /// First step above Table I's first amplitude, N. Required.
    pub first_step: f64,
    /// Each next step is this times the previous one, >= 1. Required.
    pub growth: f64,
}

/// `[quick]`: fewer directions; Table I's `[quick]` pulse train and
/// resolution.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Quick {
    /// Horizontal directions. Required.
    pub horizontal: usize,
    /// Vertical directions. Required.
    pub vertical: usize,
}

impl EnvelopeSettings {
    /// Parses and checks `text` (read from `file`).
    pub fn from_str(text: &str, file: &Path) -> Result<Self, ExperimentError> {
        parse_settings(text, file, Self::validate)
    }

    fn validate(&self) -> Result<(), (String, String)> {
        let err = |k: &str, r: String| Err((k.to_owned(), r));
        if self.schemes.is_empty() {
            return err("schemes", "must not be empty".into());
        }
        for (i, s) in self.schemes.iter().enumerate() {
            if self.schemes[..i].contains(s) {
                return err(&format!("schemes[{i}]"), format!("{s:?} appears twice"));
            }
        }
        if self.horizontal.count + self.vertical.count == 0 {
            return err("horizontal.count", "no direction in either plane".into());
        }
        if self.quick.horizontal + self.quick.vertical == 0 {
            return err("quick.horizontal", "no direction in either plane".into());
        }
        let b = &self.search;
        if !(b.first_step.is_finite() && b.first_step > 0.0) {
            return err(
                "search.first_step",
                format!("must be finite and positive, got {}", b.first_step),
            );
        }
        if !(b.growth.is_finite() && b.growth >= 1.0) {
            return err(
                "search.growth",
                format!("must be finite and >= 1, got {}", b.growth),
            );
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = "table1 = \"table1.toml\"\nschemes = [\"psfl\"]\n[horizontal]\ncount = 4\n\
                        [vertical]\ncount = 3\n[search]\nfirst_step = 1.0\ngrowth = 2.0\n\
                        [quick]\nhorizontal = 2\nvertical = 0\n";

    fn error(text: &str) -> String {
        EnvelopeSettings::from_str(text, Path::new("e.toml"))
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn good_settings_parse_and_bad_ones_name_their_key() {
        let s = EnvelopeSettings::from_str(GOOD, Path::new("e.toml")).unwrap();
        assert_eq!((s.variant.as_str(), s.horizontal.count), ("ideal", 4));
        let e = error(&GOOD.replace("growth = 2.0", "growth = 0.5"));
        assert!(e.contains("search.growth"), "{e}");
        let e = error(&GOOD.replace("[\"psfl\"]", "[\"psfl\", \"psfl\"]"));
        assert!(e.contains("schemes[1]"), "{e}");
        let e = error(&GOOD.replace("count = 4", "count = 4\ncuont = 1"));
        assert!(e.contains("cuont"), "{e}");
    }
}
