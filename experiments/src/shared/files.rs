//! Writing the studies' output files.

use std::path::{Path, PathBuf};

use crate::framework::error::ExperimentError;

/// Writes `text` to `path`, creating its directory.
pub fn write(path: &Path, text: &str) -> Result<(), ExperimentError> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(|e| ExperimentError::io(dir, e))?;
    }
    std::fs::write(path, text).map_err(|e| ExperimentError::io(path, e))
}

/// Writes each `(name, text)` to `out/name` and gives the names, relative
/// to `out`, in that order (a [`crate::framework::section::Section`]'s
/// `files`).
pub fn write_each<'a>(
    out: &Path,
    files: impl IntoIterator<Item = (&'a str, String)>,
) -> Result<Vec<PathBuf>, ExperimentError> {
    let mut written = Vec::new();
    for (name, text) in files {
        write(&out.join(name), &text)?;
        written.push(PathBuf::from(name));
    }
    Ok(written)
}
