//! The framework every study runs in: the [`study::Study`] contract, its
//! run, sharding and the shard merge, the command line, `reproduce`.

pub mod cli;
pub mod error;
pub mod progress;
pub mod report;
pub mod reproduce;
pub mod section;
pub mod shard;
pub mod study;
