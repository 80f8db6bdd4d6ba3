//! What the studies share: the limit search, writing files, the text of
//! tables, reading settings, the TOML merge, the verdict on a run.

pub mod bisect;
pub mod files;
pub mod settings;
pub mod tables;
pub mod toml_merge;
pub mod verdict;
