//! The settings of the scenario-1 study (`experiments/scenario1.toml`):
//! strict TOML, checked by [`Scenario1Settings::validate`], errors naming
//! the key path.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::framework::error::ExperimentError;
use crate::shared::settings::{parse_settings, positive};
use crate::studies::table1::settings::BaseScenario;

/// The whole `scenario1.toml`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario1Settings {
    /// The scenario: a file relative to the settings file, or inline. Required.
    pub scenario: BaseScenario,
    /// The settings file whose `[[schemes]]` define the schemes, relative
    /// to this file. Required.
    pub table1: PathBuf,
    /// The schemes run, by name in `table1`'s `[[schemes]]`, in the
    /// tables' order. Required, not empty, no repeats.
    pub schemes: Vec<String>,
    /// The scheme standing for the paper's QP. Default `joint-space`.
    #[serde(default = "default_qp")]
    pub paper_qp: String,
    /// The scheme standing for the paper's PSFL. Default `psfl`.
    #[serde(default = "default_psfl")]
    pub paper_psfl: String,
    /// The scenario's phase holding the pushes; its input must be a pulse
    /// train. Default `collision`.
    #[serde(default = "default_collision")]
    pub collision_phase: String,
    /// When a run counts as recovered.
    #[serde(default)]
    pub criteria: RecoveryCriteria,
    /// What is kept of the signals for the figures.
    #[serde(default)]
    pub signals: SignalSettings,
    /// The push amplitude sweep.
    #[serde(default)]
    pub margin: MarginSettings,
    /// What `--quick` changes.
    #[serde(default)]
    pub quick: QuickSettings,
}

fn default_qp() -> String {
    "joint-space".into()
}

fn default_psfl() -> String {
    "psfl".into()
}

fn default_collision() -> String {
    "collision".into()
}

/// `[criteria]`: the bounds of the verdict ([`crate::shared::verdict`]) held to the
/// admittance filter's reference: a run is stable when it completes (finite
/// state, base tilt under the scenario's `stop.max_tilt_deg` throughout)
/// and, over the last `window` s, the EE stays within `max_position_error`
/// and `max_orientation_error` of the reference.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RecoveryCriteria {
    /// The final window, s. Default 1.
    pub window: f64,
    /// Largest `|p_r - p_e|` in the window, m. Default 0.01.
    pub max_position_error: f64,
    /// Largest angle between the reference's and the EE's orientation in
    /// the window, rad. Default 0.05.
    pub max_orientation_error: f64,
}

impl Default for RecoveryCriteria {
    fn default() -> Self {
        Self {
            window: 1.0,
            max_position_error: 0.01,
            max_orientation_error: 0.05,
        }
    }
}

/// `[signals]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SignalSettings {
    /// Keep every `every`-th control step (>= 1). Default 10.
    pub every: usize,
}

impl Default for SignalSettings {
    fn default() -> Self {
        Self { every: 10 }
    }
}

/// `[margin]`: the collision pushes' amplitude, swept, for each variant of
/// the pushes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MarginSettings {
    /// The amplitudes, N, increasing. Default `[5, 8, 11, 14, 17, 20, 25, 30]`.
    pub amplitudes: Vec<f64>,
    /// The bisection's resolution, N. Default 0.25.
    pub resolution: f64,
    /// The variants of the pushes; every scheme's margin is found for each.
    /// Default: one, the scenario's pushes as they are (`as-written`).
    pub variants: Vec<PushVariant>,
}

impl Default for MarginSettings {
    fn default() -> Self {
        Self {
            amplitudes: vec![5.0, 8.0, 11.0, 14.0, 17.0, 20.0, 25.0, 30.0],
            resolution: 0.25,
            variants: vec![PushVariant {
                name: "as-written".into(),
                direction: None,
                width: None,
            }],
        }
    }
}

/// `[[margin.variants]]`: the scenario's pushes with their direction or
/// width replaced.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PushVariant {
    /// Its name (no commas: it is a CSV field). Required, unique.
    pub name: String,
    /// The pushes' direction, world frame (normalized). Default: the scenario's.
    #[serde(default)]
    pub direction: Option<[f64; 3]>,
    /// Each push's duration, s. Default: the scenario's.
    #[serde(default)]
    pub width: Option<f64>,
}

/// `[quick]`: the margin of `--quick`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct QuickSettings {
    /// The amplitudes, N, increasing. Default `[8, 14]`.
    pub amplitudes: Vec<f64>,
    /// The bisection's resolution, N. Default 3.
    pub resolution: f64,
}

impl Default for QuickSettings {
    fn default() -> Self {
        Self {
            amplitudes: vec![8.0, 14.0],
            resolution: 3.0,
        }
    }
}

impl Scenario1Settings {
    /// Reads, parses and checks a settings file; returns it with its text.
    pub fn from_file(path: &Path) -> Result<(Self, String), ExperimentError> {
        let text = std::fs::read_to_string(path).map_err(|e| ExperimentError::io(path, e))?;
        Ok((Self::from_str(&text, path)?, text))
    }

    /// Parses and checks settings text; `file` names it in messages.
    pub fn from_str(text: &str, file: &Path) -> Result<Self, ExperimentError> {
        parse_settings(text, file, Self::validate)
    }

    /// Checks the values; an error is `(key path, reason)`.
    pub fn validate(&self) -> Result<(), (String, String)> {
        let err = |k: &str, r: String| Err((k.to_owned(), r));
        if self.schemes.is_empty() {
            return err("schemes", "must not be empty".into());
        }
        for (i, s) in self.schemes.iter().enumerate() {
            if self.schemes[..i].contains(s) {
                return err(&format!("schemes[{i}]"), format!("{s:?} appears twice"));
            }
        }
        for (key, name) in [
            ("paper_qp", &self.paper_qp),
            ("paper_psfl", &self.paper_psfl),
        ] {
            if !self.schemes.contains(name) {
                return err(key, format!("{name:?} is not one of `schemes`"));
            }
        }
        if self.collision_phase.is_empty() {
            return err("collision_phase", "must not be empty".into());
        }
        let c = &self.criteria;
        positive("criteria.window", c.window)?;
        positive("criteria.max_position_error", c.max_position_error)?;
        positive("criteria.max_orientation_error", c.max_orientation_error)?;
        if self.signals.every == 0 {
            return err("signals.every", "must be at least 1".into());
        }
        for (key, amplitudes, resolution) in [
            ("margin", &self.margin.amplitudes, self.margin.resolution),
            ("quick", &self.quick.amplitudes, self.quick.resolution),
        ] {
            if amplitudes.is_empty() {
                return err(&format!("{key}.amplitudes"), "must not be empty".into());
            }
            if amplitudes.iter().any(|a| !(a.is_finite() && *a > 0.0))
                || amplitudes.windows(2).any(|w| w[1] <= w[0])
            {
                return err(
                    &format!("{key}.amplitudes"),
                    format!("must be finite, positive and increasing, got {amplitudes:?}"),
                );
            }
            positive(&format!("{key}.resolution"), resolution)?;
        }
        let variants = &self.margin.variants;
        if variants.is_empty() {
            return err("margin.variants", "must not be empty".into());
        }
        for (i, v) in variants.iter().enumerate() {
            let key = format!("margin.variants[{i}]");
            if v.name.is_empty() || v.name.contains([',', '"', '\n']) {
                return err(
                    &format!("{key}.name"),
                    format!(
                        "must be a non-empty name without commas or quotes, got {:?}",
                        v.name
                    ),
                );
            }
            if variants[..i].iter().any(|w| w.name == v.name) {
                return err(
                    &format!("{key}.name"),
                    format!("{:?} appears twice", v.name),
                );
            }
            if let Some(d) = v.direction
                && (d.iter().any(|x| !x.is_finite()) || d.iter().all(|x| *x == 0.0))
            {
                return err(
                    &format!("{key}.direction"),
                    format!("must be finite and not zero, got {d:?}"),
                );
            }
            if let Some(w) = v.width {
                positive(&format!("{key}.width"), w)?;
            }
        }
        Ok(())
    }

    /// The margin's amplitudes and resolution, N: the full or the quick one.
    pub fn margin(&self, quick: bool) -> (Vec<f64>, f64) {
        if quick {
            (self.quick.amplitudes.clone(), self.quick.resolution)
        } else {
            (self.margin.amplitudes.clone(), self.margin.resolution)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const BASE: &str =
        "scenario = \"s.toml\"\ntable1 = \"t.toml\"\nschemes = [\"psfl\", \"joint-space\"]\n";

    #[test]
    fn the_defaults_parse() {
        let s = Scenario1Settings::from_str(BASE, Path::new("x.toml")).unwrap();
        assert_eq!(s.paper_qp, "joint-space");
        assert_eq!(s.signals.every, 10);
        assert_eq!(s.margin(true).0, vec![8.0, 14.0]);
    }

    #[test]
    fn an_unknown_key_names_its_line_and_path() {
        let text = format!("{BASE}[criteria]\nwindwo = 1.0\n");
        let e = Scenario1Settings::from_str(&text, Path::new("x.toml")).unwrap_err();
        let m = e.to_string();
        assert!(m.contains("x.toml:5"), "{m}");
        assert!(m.contains("criteria.windwo"), "{m}");
    }

    #[test]
    fn bad_values_name_their_key() {
        for (extra, key) in [
            ("[margin]\nresolution = 0.0\n", "margin.resolution"),
            ("[quick]\namplitudes = [20.0, 11.0]\n", "quick.amplitudes"),
            ("[signals]\nevery = 0\n", "signals.every"),
            ("paper_qp = \"qp\"\n", "paper_qp"),
            (
                "[[margin.variants]]\nname = \"a,b\"\n",
                "margin.variants[0].name",
            ),
            (
                "[[margin.variants]]\nname = \"a\"\nwidth = -1.0\n",
                "margin.variants[0].width",
            ),
        ] {
            let text = if extra.starts_with('[') {
                format!("{BASE}{extra}")
            } else {
                format!("{extra}{BASE}")
            };
            let e = Scenario1Settings::from_str(&text, Path::new("x.toml")).unwrap_err();
            assert!(e.to_string().contains(key), "{e}");
        }
    }
}
