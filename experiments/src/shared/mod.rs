//! What the studies share: the limit search, writing files, the text of
//! tables, reading settings, the TOML merge.

pub mod bisect;
pub mod files;
pub mod settings;
pub mod tables;
pub mod toml_merge;
