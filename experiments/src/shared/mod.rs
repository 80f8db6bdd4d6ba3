//! What the studies share: the limit search, the TOML merge.

pub mod bisect;
pub mod toml_merge;
