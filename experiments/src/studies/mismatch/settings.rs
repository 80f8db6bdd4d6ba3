//! The settings of the mismatch Monte Carlo (`experiments/mismatch.toml`):
//! strict TOML, checked by [`MismatchStudySettings::validate`], errors
//! naming the key path.

use std::path::{Path, PathBuf};

use aphri_sim::noise::NoiseSettings;
use serde::{Deserialize, Serialize};

use crate::framework::error::ExperimentError;
use crate::shared::settings::parse_settings;

/// The whole `mismatch.toml`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MismatchStudySettings {
    /// The Table I settings, relative to this file: the base scenario, the
    /// schemes, the plant variant, the pulse train, the amplitude grid, the
    /// bisection's resolution and floor, and the criteria. Required.
    pub table1: PathBuf,
    /// The Table I plant variant every sample starts from (its rotor lag
    /// and joint stops). Default `lag`.
    #[serde(default = "default_variant")]
    pub variant: String,
    /// The schemes, by name in `table1`'s `[[schemes]]`, in the tables'
    /// order. Required, not empty, no repeats.
    pub schemes: Vec<String>,
    /// The master seed: sample `i`'s draws come from a generator seeded by
    /// `(seed, i)` only. Default 1.
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Number of perturbed samples (indices `1..=samples`). Default 16.
    #[serde(default = "default_samples")]
    pub samples: usize,
    /// Add sample 0: the nominal plant of the variant, without noise
    /// (Table I's column, for the check). Default true.
    #[serde(default = "yes")]
    pub nominal: bool,
    /// The amplitude at which the fraction of stable plants is counted, N.
    /// Default 2.
    #[serde(default = "default_fixed")]
    pub fixed_amplitude: f64,
    /// The spread of the plant's parameters.
    #[serde(default)]
    pub perturbation: Perturbation,
    /// The measurement noise of every perturbed sample (the keys of a
    /// scenario's `[plant.noise]`; its seed is drawn per sample).
    #[serde(default)]
    pub noise: NoiseSettings,
    /// What `--quick` changes.
    #[serde(default)]
    pub quick: QuickSettings,
}

fn default_variant() -> String {
    "lag".into()
}

fn default_seed() -> u64 {
    1
}

fn default_samples() -> usize {
    16
}

fn default_fixed() -> f64 {
    2.0
}

fn yes() -> bool {
    true
}

/// `[perturbation]`: every draw is uniform on a symmetric interval.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Perturbation {
    /// Each moving body's mass scale is uniform on `[1 - mass, 1 + mass]`. Default 0.1.
    pub mass: f64,
    /// Each moving body's inertia scale (about its centre of mass),
    /// uniform on `[1 - inertia, 1 + inertia]`, independent of its mass.
    /// Default 0.1.
    pub inertia: f64,
    /// Each component of each moving body's centre-of-mass shift, body
    /// frame, uniform on `[-com_shift, com_shift]`, m. Default 0.003.
    pub com_shift: f64,
    /// The rotors' thrust coefficient scale, uniform on
    /// `[1 - thrust_coefficient, 1 + thrust_coefficient]`. Default 0.05.
    pub thrust_coefficient: f64,
}

impl Default for Perturbation {
    fn default() -> Self {
        Self {
            mass: 0.1,
            inertia: 0.1,
            com_shift: 0.003,
            thrust_coefficient: 0.05,
        }
    }
}

/// `[quick]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct QuickSettings {
    /// Number of perturbed samples. Default 2.
    pub samples: usize,
    /// Use Table I's `[quick]` pulse train, amplitudes and resolution
    /// (true) or its full ones (false). Default true.
    pub table1_quick: bool,
}

impl Default for QuickSettings {
    fn default() -> Self {
        Self {
            samples: 2,
            table1_quick: true,
        }
    }
}

impl MismatchStudySettings {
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
        if self.variant.is_empty() {
            return err("variant", "must not be empty".into());
        }
        if self.schemes.is_empty() {
            return err("schemes", "must not be empty".into());
        }
        for (i, s) in self.schemes.iter().enumerate() {
            if self.schemes[..i].contains(s) {
                return err(&format!("schemes[{i}]"), format!("{s:?} appears twice"));
            }
            if s.contains([',', '"', '\n']) {
                return err(
                    &format!("schemes[{i}]"),
                    format!("{s:?}: no commas or quotes (it is a CSV field)"),
                );
            }
        }
        if self.samples == 0 && !self.nominal {
            return err(
                "samples",
                "must be at least 1 when `nominal` is false".into(),
            );
        }
        if self.quick.samples == 0 && !self.nominal {
            return err(
                "quick.samples",
                "must be at least 1 when `nominal` is false".into(),
            );
        }
        if !(self.fixed_amplitude.is_finite() && self.fixed_amplitude > 0.0) {
            return err(
                "fixed_amplitude",
                format!("must be finite and positive, got {}", self.fixed_amplitude),
            );
        }
        let p = &self.perturbation;
        for (key, v, max) in [
            ("perturbation.mass", p.mass, 1.0),
            ("perturbation.inertia", p.inertia, 1.0),
            ("perturbation.thrust_coefficient", p.thrust_coefficient, 1.0),
            ("perturbation.com_shift", p.com_shift, f64::INFINITY),
        ] {
            if !(v.is_finite() && v >= 0.0 && v < max) {
                return err(
                    key,
                    if max.is_finite() {
                        format!("must be in [0, {max}) (a scale must stay positive), got {v}")
                    } else {
                        format!("must be finite and >= 0, got {v}")
                    },
                );
            }
        }
        self.noise
            .validate()
            .map_err(|e| (format!("noise.{}", sim_key(&e)), e.to_string()))
    }

    /// The number of perturbed samples: the full or the quick one.
    pub fn samples(&self, quick: bool) -> usize {
        if quick {
            self.quick.samples
        } else {
            self.samples
        }
    }
}

/// The key path a simulator error names (empty when it names none).
fn sim_key(e: &aphri_sim::SimError) -> String {
    match e {
        aphri_sim::SimError::Scenario { key, .. } => key.clone(),
        _ => String::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const BASE: &str = "table1 = \"t.toml\"\nschemes = [\"psfl\", \"joint-space\"]\n";

    #[test]
    fn the_defaults_parse() {
        let s = MismatchStudySettings::from_str(BASE, Path::new("x.toml")).unwrap();
        assert_eq!(s.variant, "lag");
        assert_eq!(s.samples(false), 16);
        assert_eq!(s.samples(true), 2);
        assert!(s.nominal);
        assert_eq!(s.perturbation.thrust_coefficient, 0.05);
    }

    #[test]
    fn an_unknown_key_names_its_line_and_path() {
        let text = format!("{BASE}[perturbation]\nmas = 0.1\n");
        let e = MismatchStudySettings::from_str(&text, Path::new("x.toml")).unwrap_err();
        let m = e.to_string();
        assert!(m.contains("x.toml:4"), "{m}");
        assert!(m.contains("perturbation.mas"), "{m}");
    }

    #[test]
    fn bad_values_name_their_key() {
        for (extra, key) in [
            ("[perturbation]\nmass = 1.5\n", "perturbation.mass"),
            (
                "[perturbation]\ncom_shift = -0.1\n",
                "perturbation.com_shift",
            ),
            ("[noise]\nforce = -1.0\n", "noise.force"),
            ("fixed_amplitude = 0.0\n", "fixed_amplitude"),
            (
                "schemes = [\"a\", \"a\"]\ntable1 = \"t.toml\"\n",
                "schemes[1]",
            ),
        ] {
            let text = if extra.starts_with('[') {
                format!("{BASE}{extra}")
            } else if extra.starts_with("schemes") {
                extra.to_owned()
            } else {
                format!("{extra}{BASE}")
            };
            let e = MismatchStudySettings::from_str(&text, Path::new("x.toml")).unwrap_err();
            assert!(e.to_string().contains(key), "{key}: {e}");
        }
    }
}
