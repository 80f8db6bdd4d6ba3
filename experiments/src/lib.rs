//! The paper's experiments on the simulator: the Table I campaign (every
//! inner-loop scheme under a train of force pulses of rising amplitude, on
//! each plant variant) and the `reproduce` command that runs every
//! experiment and writes `REPORT.md`.
//!
//! The campaign is data: the schemes, the plant variants, the amplitudes and
//! the stability criteria come from `experiments/table1.toml`
//! ([`studies::table1::settings::Table1Settings`]).

pub mod framework;
pub mod shared;
pub mod studies;

/// The `main` of the binary `name` of a registered study
/// ([`studies::STUDIES`]): `src/bin/<name>.rs` is this one call.
pub fn study_binary(name: &str) -> std::process::ExitCode {
    framework::registry::binary_main(name, studies::STUDIES)
}

pub use framework::error::ExperimentError;
pub use framework::section::{Figure, Section};
pub use framework::shard::{Shard, merge, run_shard};
pub use framework::study::{Study, run_study};
pub use shared::bisect::{Bisection, GridScan, Limit, bisect, find_limit, limit_from_grid, scan};
pub use studies::table1::Table1Study;
pub use studies::table1::campaign::{Campaign, ColumnResult, Table1Results};
pub use studies::table1::columns::{Column, columns};
pub use studies::table1::figures::FigureHook;
pub use studies::table1::run::RunRow;
pub use studies::table1::settings::Table1Settings;
