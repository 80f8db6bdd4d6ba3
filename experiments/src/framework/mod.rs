//! The framework every study runs in: the [`study::Study`] contract and its
//! run, what a study wrote, sharding and the shard merge, the command line,
//! the registration, `reproduce` and the report, the progress bar.

pub mod cli;
pub mod error;
pub mod progress;
pub mod registry;
pub mod report;
pub mod reproduce;
pub mod section;
pub mod shard;
pub mod study;
