//! Every built-in solver through the public conformance harness
//! (`aphri_qp::testing::check_solver`), as a solver author would check their
//! own: one test per solver, with the settings that say what the solver
//! promises. The harness's seed is fixed, so these are repeatable; the
//! proptest suite (`qp_conformance.rs`) explores further.
#![allow(clippy::unwrap_used, missing_docs)]

use aphri_qp::testing::{ConformanceReport, ConformanceSettings, check_solver};
use aphri_qp::{ActiveSet, Clarabel, InputSolver, Psfl, Solver, SolverKind, SolverSettings};

fn run(solver: &mut impl InputSolver, settings: &ConformanceSettings) -> ConformanceReport {
    let report = check_solver(solver, settings).unwrap_or_else(|failure| panic!("{failure}"));
    println!("{}: {report:?}", solver.name());
    assert_eq!(report.cases, 4 * settings.cases_per_family);
    assert_eq!(report.solves, 3 * report.cases);
    report
}

/// The active set is exact: every feasible problem solved to 1e-8, every
/// infeasible one reported, the warm start invisible in the answer.
#[test]
fn active_set_conforms() {
    let settings = ConformanceSettings::default();
    let report = run(&mut ActiveSet::default(), &settings);
    assert_eq!(report.iteration_limit + report.numerical_failure, 0);
    // Three solves of each infeasible case.
    assert_eq!(report.infeasible, 3 * settings.cases_per_family);
    assert_eq!(report.rows_ignored, 0);
}

/// Clarabel is exact to the same tolerance; it is stateless across solves,
/// so warm and cold answers are identical.
#[test]
fn clarabel_conforms() {
    let settings = ConformanceSettings::default();
    let report = run(&mut Clarabel::default(), &settings);
    assert_eq!(report.infeasible, 3 * settings.cases_per_family);
    assert_eq!(report.max_warm_cold_distance, 0.0);
}

/// OSQP (ADMM) to its tolerance (eps 1e-6; the scaled residual 1e-5); it must
/// converge on moderately conditioned box-only problems, and it may stop
/// early where ADMM is slow (rows, conditioning beyond 1e4). Its
/// infeasibility detection is asymptotic, so sizes stop at 12 (the book,
/// "Known rare failures").
#[cfg(feature = "osqp")]
#[test]
fn osqp_conforms() {
    let settings = ConformanceSettings {
        sizes: 1..=12,
        kkt_tol: 1e-5,
        warm_tol: 1e-3,
        must_converge_log_cond: 4.0,
        must_converge_with_rows: false,
        ..ConformanceSettings::default()
    };
    let report = run(&mut aphri_qp::Osqp::default(), &settings);
    assert!(report.optimal > report.solves / 2, "{report:?}");
}

/// PSFL clips the unconstrained optimum to the box and ignores the rows: it
/// says so (`Clipped`, `rows_ignored`), and what it calls optimal is.
#[test]
fn psfl_conforms() {
    let settings = ConformanceSettings {
        allow_clipped: true,
        ..ConformanceSettings::default()
    };
    let report = run(&mut Psfl::default(), &settings);
    assert_eq!(report.infeasible, 0);
    assert!(report.rows_ignored > 0 && report.clipped > 0 && report.optimal > 0);
    assert_eq!(report.max_warm_cold_distance, 0.0);
}

/// The run-time selection (`Solver`) is checked the same way, here as a
/// trait object.
#[test]
fn selected_solver_conforms_through_dyn() {
    let settings = ConformanceSettings {
        cases_per_family: 8,
        ..ConformanceSettings::default()
    };
    let mut solver = Solver::new(SolverKind::ActiveSet, &SolverSettings::default()).unwrap();
    let dynamic: &mut dyn InputSolver = &mut solver;
    let report = check_solver(dynamic, &settings).unwrap_or_else(|f| panic!("{f}"));
    assert_eq!(report.cases, 32);
}
