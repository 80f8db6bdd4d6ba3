//! Reading a study's settings file: strict TOML, every error naming the
//! file, the line and the key path.

use std::path::Path;

use aphri_model::place::{key_line, parse_toml};
use aphri_sim::Scenario;

use crate::framework::error::ExperimentError;

/// `x` rounded to 1e-9.
pub fn round_nano(x: f64) -> f64 {
    (x * 1e9).round() / 1e9
}

/// Parses settings `text` of type `T` and checks them with `validate`
/// (which names a bad value by its key path); every study's settings go
/// through it. Every error names `file`, the line and the key path
/// (`file:line: key.path: what`; a syntax error has no key, a missing key
/// at the top level no line).
pub fn parse_settings<T: serde::de::DeserializeOwned>(
    text: &str,
    file: &Path,
    validate: impl FnOnce(&T) -> Result<(), (String, String)>,
) -> Result<T, ExperimentError> {
    let settings: T = parse_toml(text, "settings file").map_err(|e| ExperimentError::Config {
        file: file.display().to_string(),
        line: e.line,
        key: e.key,
        reason: e.what,
    })?;
    validate(&settings).map_err(|(key, reason)| ExperimentError::Config {
        file: file.display().to_string(),
        line: key_line(text, &key),
        key,
        reason,
    })?;
    Ok(settings)
}

/// A check of `validate`: `v` finite and positive, else the error naming `key`.
pub fn positive(key: &str, v: f64) -> Result<(), (String, String)> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err((
            key.to_owned(),
            format!("must be finite and positive, got {v}"),
        ))
    }
}

/// A check of `validate`: `v` finite and `>= 0`, else the error naming `key`.
pub fn non_negative(key: &str, v: f64) -> Result<(), (String, String)> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err((key.to_owned(), format!("must be finite and >= 0, got {v}")))
    }
}

/// The scenario `file` of study `study`'s settings `config`, read relative
/// to the folder of `config` (the settings' `scenario = "..."`).
pub fn scenario_beside(
    config: &Path,
    file: &Path,
    study: &str,
) -> Result<Scenario, ExperimentError> {
    let dir = config.parent().unwrap_or_else(|| Path::new("."));
    Scenario::from_file(&dir.join(file)).map_err(|source| ExperimentError::Scenario {
        scheme: study.into(),
        source,
    })
}
