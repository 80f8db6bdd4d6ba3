//! The `aphri` command line. Each subcommand lives in its own module.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod control;
mod fields;
mod inspect;
mod lines;
mod qp;
mod simulate;

/// aphri: aerial manipulators in physical contact with people.
#[derive(Debug, Parser)]
#[command(name = "aphri", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Evaluate the dynamics of a model at states read as JSON lines on stdin.
    Inspect(inspect::InspectArgs),
    /// Work with recorded inner-loop QP sequences.
    Qp(qp::QpArgs),
    /// Run a scenario: the plant, the human and the controller in closed loop.
    Simulate(simulate::SimulateArgs),
    /// Run the controller alone for an outside simulator (JSON lines on stdio).
    Control(control::ControlArgs),
}

fn main() -> ExitCode {
    match Cli::parse().command {
        Command::Inspect(args) => inspect::run(args),
        Command::Qp(args) => qp::run(args),
        Command::Simulate(args) => simulate::run(args),
        Command::Control(args) => control::run(args),
    }
}
