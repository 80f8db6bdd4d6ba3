//! Writing the studies' output files.

use std::path::Path;

use crate::framework::error::ExperimentError;

/// Writes `text` to `path`, creating its directory.
pub fn write(path: &Path, text: &str) -> Result<(), ExperimentError> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(|e| ExperimentError::io(dir, e))?;
    }
    std::fs::write(path, text).map_err(|e| ExperimentError::io(path, e))
}
