//! aphri: a toolkit for research on controlling aerial manipulators in physical
//! contact with people.
//!
//! This facade re-exports the library crates:
//! - [`model`]: URDF + manifest import and rigid-body dynamics;
//! - [`qp`]: the inner-loop input solvers;
//! - [`control`]: supervisor, admittance, outer loop, redundancy resolution and formulations;
//! - [`sim`]: the simulator, human input, scenarios and recording;
//! - [`plot`]: SVG figures (time series, EE paths) with one colour per scheme.
//! - [`linalg`]: the dense kernels the solvers and the controller share.

pub use aphri_control as control;
pub use aphri_linalg as linalg;
pub use aphri_model as model;
pub use aphri_plot as plot;
pub use aphri_qp as qp;
pub use aphri_sim as sim;

/// The book's chapters (`book/src`), compiled by `cargo test --doc`: every
/// ```` ```rust ```` block of the design notes is a doc-test, so an example
/// that no longer matches the API fails the build of the tests.
#[cfg(doctest)]
pub mod book {
    macro_rules! chapters {
        ($($name:ident => $file:literal),* $(,)?) => {
            $(
                #[doc = include_str!(concat!("../book/src/", $file))]
                pub mod $name {}
            )*
        };
    }

    chapters! {
        overview => "overview.md",
        architecture => "architecture.md",
        conventions => "conventions.md",
        modelling => "modelling.md",
        inner_loop => "inner-loop.md",
        controller => "controller.md",
        outer_loop => "outer-loop.md",
        redundancy => "redundancy.md",
        objectives => "objectives.md",
        admittance => "admittance.md",
        supervisor => "supervisor.md",
        formulations => "formulations.md",
        simulator => "simulator.md",
        human_input => "human-input.md",
        scenarios => "scenarios.md",
        plotting => "plotting.md",
        extending => "extending.md",
        experiments => "experiments.md",
        scenario1 => "studies/scenario1.md",
        weightings => "studies/weightings.md",
        envelope => "studies/envelope.md",
        stiffness_laws => "studies/stiffness_laws.md",
        solvers => "studies/solvers.md",
        mismatch => "studies/mismatch.md",
        sweeps => "sweeps.md",
        benchmarks => "benchmarks.md",
        paper_notes => "paper-notes.md",
        reference_recording => "reference-recording.md",
        appendix_robot => "appendix-robot.md",
    }
}
