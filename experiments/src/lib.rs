//! The paper's experiments on the simulator: the Table I campaign (every
//! inner-loop scheme under a train of force pulses of rising amplitude, on
//! each plant variant) and the `reproduce` command that runs every
//! experiment and writes `REPORT.md`.
//!
//! The campaign is data: the schemes, the plant variants, the amplitudes and
//! the stability criteria come from `experiments/table1.toml`
//! ([`settings::Table1Settings`]).

pub mod app;
pub mod bisect;
pub mod campaign;
pub mod cli;
pub mod columns;
pub mod error;
pub mod figures;
pub mod merge;
pub mod output;
pub mod paper;
pub mod quasi_static;
pub mod report;
pub mod run;
pub mod settings;
pub mod shard;
pub mod studies;
pub mod study;
pub mod table1;
pub mod tables;
pub mod verdict;

pub use bisect::{Bisection, GridScan, Limit, bisect, find_limit, limit_from_grid, scan};
pub use campaign::{Campaign, ColumnResult, Table1Results};
pub use columns::{Column, columns};
pub use error::ExperimentError;
pub use figures::{Figure, FigureHook};
pub use run::RunRow;
pub use settings::Table1Settings;
pub use shard::{Shard, merge, run_shard};
pub use study::{Section, Study, run_study};
pub use table1::Table1Study;
