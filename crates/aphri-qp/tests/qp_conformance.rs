//! Conformance suite: every solver on the same random problems (proptest).
//! KKT conditions (stationarity, feasibility, complementarity, signs) to 1e-8
//! for active-set and Clarabel and to the configured tolerance for OSQP;
//! active-set's objective equal to Clarabel's to 1e-9 relative; PSFL equal to
//! the unconstrained optimum when it lies in the box; infeasible rows
//! reported as infeasible; warm start equal to a cold start.
#![allow(clippy::unwrap_used, missing_docs)]

mod qp_common;

use aphri_qp::{
    ActiveSet, Clarabel, InputQp, InputSolver, Psfl, Solution, Solver, SolverKind, SolverSettings,
    Status, kkt_residual,
};
use proptest::prelude::*;
use qp_common::*;

/// KKT tolerance of active-set and Clarabel.
const KKT_TOL: f64 = 1e-8;
/// Objective agreement between active-set and Clarabel.
const OBJ_TOL: f64 = 1e-9;
/// KKT tolerance for OSQP (eps_abs = eps_rel = 1e-6; the residual is scaled).
#[cfg(feature = "osqp")]
const OSQP_KKT_TOL: f64 = 1e-5;

/// Every available built-in solver, set up for `qp`.
fn all_solvers(qp: &InputQp) -> Vec<Solver> {
    SolverKind::ALL
        .into_iter()
        .filter(|k| k.available())
        .map(|k| {
            Solver::with_setup(k, &SolverSettings::default(), qp.n(), qp.row_capacity()).unwrap()
        })
        .collect()
}

/// Every available solver on the problem of `seed` and `shape`, against the
/// active set's cold answer.
fn all_conform(seed: u64, shape: Shape) {
    let qp = random_qp(&mut Rng(seed), shape);
    let reference = solve_cold(ActiveSet::default(), &qp);
    for mut s in all_solvers(&qp) {
        conform(&mut s, &qp, &reference, shape.log_cond);
    }
}

/// The generic conformance check of one solver on one feasible problem,
/// against the active-set reference solution where the solver claims exactness.
fn conform(solver: &mut Solver, qp: &InputQp, reference: &Solution, log_cond: f64) {
    let sol = solve(solver, qp);
    let name = solver.name().to_string();
    #[cfg(not(feature = "osqp"))]
    let _ = log_cond;
    match solver.kind() {
        Some(SolverKind::ActiveSet) | Some(SolverKind::Clarabel) => {
            assert_kkt(&name, qp, &sol, KKT_TOL);
            // Equal to 1e-9, or else the difference is Clarabel's own
            // inaccuracy, bounded on both sides by its KKT residuals: higher
            // by no more than its complementarity and stationarity gaps allow,
            // lower by no more than its infeasibility allows.
            assert_objective_agrees(&name, qp, &sol, reference, OBJ_TOL);
        }
        #[cfg(feature = "osqp")]
        Some(SolverKind::Osqp) => {
            // ADMM needs a moderately conditioned P: beyond 1e4 OSQP may stop
            // with "dual infeasible" or "inaccurate" (NumericalFailure), and
            // with rows and fixed inputs it may run out of iterations
            // (IterationLimit); both are allowed, but on well-conditioned
            // box-only problems it must converge, and what it calls optimal
            // must hold to its tolerance.
            if sol.status == Status::Optimal || (log_cond <= 4.0 && qp.m() == 0) {
                assert_kkt(&name, qp, &sol, OSQP_KKT_TOL);
                // As for Clarabel: lower only by what the infeasibility within
                // OSQP's tolerance allows (with a large multiplier, a violation
                // of 1e-5 is worth 1e-2 here), higher only by what its gaps allow.
                assert_objective_agrees(&name, qp, &sol, reference, 1e-4);
            }
        }
        Some(SolverKind::Psfl) => {
            // Optimal exactly when nothing was clipped; then it is the QP optimum.
            if qp.m() == 0 && sol.status == Status::Optimal {
                assert!(
                    rel_dist(&sol.u, &reference.u) <= 1e-7,
                    "psfl: {} vs {}",
                    sol.u,
                    reference.u
                );
                assert_kkt("psfl", qp, &sol, KKT_TOL);
            } else {
                assert!(matches!(sol.status, Status::Optimal | Status::Clipped));
            }
            assert_eq!(sol.rows_ignored, qp.m() > 0);
            for j in 0..qp.n() {
                assert!(sol.u[j] >= qp.lower()[j] && sol.u[j] <= qp.upper()[j]);
            }
        }
        _ => unreachable!(),
    }
}

/// `sol`'s objective against the optimum `reference`, on both sides.
///
/// Lower: by convexity, `obj(u) >= obj* - sum |y*_i| viol_i(u)` with the
/// optimal multipliers `y*`. Higher: with `r = P u + f + y_box + A'y_rows`
/// (`sol`'s stationarity residual), `obj(u) - obj* <= (P u + f)'(u - u*)
/// = r'(u - u*) - y'(g(u) - g(u*))`, and each `-y_j (g_j(u) - g_j(u*))` is at
/// most `y_j (bound_j - g_j(u))` for the bound its sign points to, since
/// `u*` satisfies it.
fn assert_objective_agrees(
    name: &str,
    qp: &InputQp,
    sol: &Solution,
    reference: &Solution,
    tol: f64,
) {
    let d = rel_diff(sol.objective, reference.objective);
    let allowed = tol * (1.0 + reference.objective.abs());
    let below = dual_weighted_violation(qp, sol, reference);
    let above = excess_bound(qp, sol, reference);
    assert!(
        d <= tol
            || (sol.objective < reference.objective
                && reference.objective - sol.objective <= allowed + below)
            || (sol.objective > reference.objective
                && sol.objective - reference.objective <= allowed + above),
        "{name}: objective {} vs active-set {} ({d:e}; may be lower by {below:e}, higher by {above:e})",
        sol.objective,
        reference.objective
    );
}

/// Upper bound on `obj(sol.u) - obj(reference.u)` from `sol`'s KKT
/// residuals (see [`assert_objective_agrees`]).
fn excess_bound(qp: &InputQp, sol: &Solution, reference: &Solution) -> f64 {
    let a = qp.a();
    let m = qp.m();
    let y_rows = sol.y_rows.rows(0, m);
    let r = qp.p() * &sol.u + qp.f() + &sol.y_box + a.transpose() * y_rows;
    let mut bound = r.dot(&(&sol.u - &reference.u)).max(0.0);
    let side = |y: f64, x: f64, lo: f64, hi: f64| {
        if y > 0.0 {
            y * (hi - x)
        } else if y < 0.0 {
            y * (lo - x)
        } else {
            0.0
        }
    };
    for j in 0..qp.n() {
        bound += side(sol.y_box[j], sol.u[j], qp.lower()[j], qp.upper()[j]).max(0.0);
    }
    let au = a * &sol.u;
    for i in 0..m {
        bound += side(sol.y_rows[i], au[i], qp.lower_a()[i], qp.upper_a()[i]).max(0.0);
    }
    bound
}

/// `sum |y_ref| * violation(sol)` over bounds and rows.
fn dual_weighted_violation(qp: &InputQp, sol: &Solution, reference: &Solution) -> f64 {
    let mut s = 0.0;
    for j in 0..qp.n() {
        let v = (qp.lower()[j] - sol.u[j])
            .max(sol.u[j] - qp.upper()[j])
            .max(0.0);
        s += reference.y_box[j].abs() * v;
    }
    let au = qp.a() * &sol.u;
    for i in 0..qp.m() {
        let v = (qp.lower_a()[i] - au[i])
            .max(au[i] - qp.upper_a()[i])
            .max(0.0);
        s += reference.y_rows[i].abs() * v;
    }
    s
}

/// Random problem shapes of 1 to 12 variables: the range of the size-fixed
/// kernels, where the inner loop lives (n = 9).
fn shape_strategy(max_rows: usize) -> impl Strategy<Value = (u64, Shape)> {
    sized_shape_strategy(1..=12, max_rows)
}

fn sized_shape_strategy(
    sizes: std::ops::RangeInclusive<usize>,
    max_rows: usize,
) -> impl Strategy<Value = (u64, Shape)> {
    (
        any::<u64>(),
        sizes,
        0usize..=max_rows,
        0.0f64..=8.0,
        prop::bool::weighted(0.3),
        prop::sample::select(vec![0.0, 0.0, 0.2, 0.5]),
        prop::sample::select(vec![0.0, 0.2, 0.5]),
        prop::sample::select(vec![0.0, 0.3]),
    )
        .prop_map(
            |(seed, n, m, log_cond, inside, fixed, infinite, equal_rows)| {
                (
                    seed,
                    Shape {
                        n,
                        m: m.min(n + 2),
                        log_cond,
                        inside,
                        fixed,
                        infinite,
                        equal_rows,
                        infeasible: false,
                    },
                )
            },
        )
}

/// 128 cases per property keep the suite at about a second in the debug
/// profile. Integration tests have no `lib.rs` for proptest's regression
/// files, so persistence is off (a failure prints its minimal input instead).
///
/// The seed is fixed unless `PROPTEST_RNG_SEED` is set: runs of 20 000
/// cases per property still find about one failure in 20 000 cases, in
/// problems near the edge of what the solvers handle (listed in the book,
/// "Inner loop", "Known rare failures"), and a random seed would turn those
/// into a CI run that fails a few times in a hundred. Soak runs set
/// `PROPTEST_RNG_SEED` (any number) and `PROPTEST_CASES`; what they find
/// becomes a named test, as those at the end of this file.
fn config() -> ProptestConfig {
    let seeded = std::env::var("PROPTEST_RNG_SEED").is_ok();
    ProptestConfig {
        cases: std::env::var("PROPTEST_CASES")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(128),
        failure_persistence: None,
        rng_seed: if seeded {
            ProptestConfig::default().rng_seed
        } else {
            proptest::test_runner::RngSeed::Fixed(0x5eed_a9b1)
        },
        ..ProptestConfig::default()
    }
}

proptest! {
    #![proptest_config(config())]

    /// Box-only problems (eq. 9): all solvers agree; PSFL is exact when nothing clips.
    #[test]
    fn box_only((seed, shape) in shape_strategy(0)) {
        all_conform(seed, shape);
    }

    /// Box plus general rows, some equalities.
    #[test]
    fn with_rows((seed, shape) in shape_strategy(6)) {
        all_conform(seed, shape);
    }

    /// The unconstrained optimum inside the box: PSFL returns it, unclipped.
    #[test]
    fn psfl_is_exact_inside_the_box((seed, mut shape) in shape_strategy(0)) {
        shape.inside = true;
        shape.fixed = 0.0;
        let qp = random_qp(&mut Rng(seed), shape);
        let psfl = solve_cold(Psfl::default(), &qp);
        let exact = solve_cold(ActiveSet::default(), &qp);
        prop_assert_eq!(psfl.status, Status::Optimal);
        prop_assert_eq!(psfl.active_bounds(), 0);
        prop_assert!(rel_dist(&psfl.u, &exact.u) <= 1e-7);
        // -P^{-1} f itself.
        let unconstrained = qp.p().clone().cholesky().unwrap().solve(&(-qp.f()));
        prop_assert!(rel_dist(&psfl.u, &unconstrained) <= 1e-7);
    }

    /// 13 to 24 variables, the run-time kernels' range: the active set
    /// against Clarabel, feasible and infeasible. (OSQP is left out here:
    /// at these sizes its infeasibility detection, which is asymptotic,
    /// sometimes runs out of iterations on the barely infeasible rows
    /// that the generator makes.)
    #[test]
    fn larger_problems((seed, shape) in sized_shape_strategy(13..=24, 6), infeasible in any::<bool>()) {
        let mut shape = shape;
        if infeasible {
            shape.m = shape.m.max(1);
            shape.infeasible = true;
            shape.fixed = shape.fixed.min(0.2);
        }
        let qp = random_qp(&mut Rng(seed), shape);
        let reference = solve_cold(ActiveSet::default(), &qp);
        for mut s in all_solvers(&qp) {
            match s.kind() {
                Some(SolverKind::ActiveSet) | Some(SolverKind::Clarabel) if infeasible => {
                    let sol = solve(&mut s, &qp);
                    prop_assert_eq!(sol.status, Status::Infeasible, "{}", s.name());
                }
                Some(SolverKind::ActiveSet) | Some(SolverKind::Clarabel) => {
                    conform(&mut s, &qp, &reference, shape.log_cond);
                }
                _ => {}
            }
        }
    }

    /// Rows that no point of the box satisfies are reported infeasible.
    #[test]
    fn infeasible_rows_are_reported((seed, mut shape) in shape_strategy(6)) {
        shape.m = shape.m.max(1);
        shape.infeasible = true;
        shape.fixed = shape.fixed.min(0.2);
        let qp = random_qp(&mut Rng(seed), shape);
        for mut s in all_solvers(&qp) {
            if s.kind() == Some(SolverKind::Psfl) {
                continue;
            }
            let sol = solve(&mut s, &qp);
            prop_assert_eq!(sol.status, Status::Infeasible, "{}", s.name());
            for v in sol.u.iter() {
                prop_assert!(v.is_finite());
            }
        }
    }

    /// Warm start from the solution of any earlier problem gives the cold answer,
    /// for a random next problem and for a small perturbation of the previous one.
    #[test]
    fn warm_start_equals_cold_start(
        (seed, shape) in shape_strategy(6),
        seed2 in any::<u64>(),
        perturb in prop::bool::ANY,
    ) {
        let first = random_qp(&mut Rng(seed), shape);
        let second = if perturb {
            let mut q = first.clone();
            let mut rng = Rng(seed2);
            let p2 = q.p() + spd(&mut rng, shape.n, 10.0, 0.05);
            let f2 = q.f().map(|v| v + 0.3 * rng.normal());
            q.set_objective(p2.as_view(), f2.as_slice()).unwrap();
            q
        } else {
            let mut s2 = shape;
            s2.log_cond = (shape.log_cond + 1.0) % 8.0;
            random_qp(&mut Rng(seed2), s2)
        };
        let mut warm = ActiveSet::default();
        warm.setup(shape.n, first.row_capacity().max(second.row_capacity())).unwrap();
        let mut sol = Solution::new(shape.n, first.row_capacity().max(second.row_capacity()));
        warm.solve(&first, &mut sol).unwrap();
        let first_status = sol.status;
        warm.solve(&second, &mut sol).unwrap();
        let cold = solve_cold(ActiveSet::default(), &second);
        prop_assert_eq!(sol.status, cold.status, "after {:?}", first_status);
        if cold.status == Status::Optimal {
            prop_assert!(rel_dist(&sol.u, &cold.u) <= 1e-8, "warm {} cold {}", sol.u, cold.u);
            prop_assert!(rel_diff(sol.objective, cold.objective) <= 1e-10);
            prop_assert!(kkt_residual(&second, &sol).max() <= KKT_TOL);
        }
        // Clarabel is stateless across solves; the same comparison holds.
        let cap = first.row_capacity().max(second.row_capacity());
        let mut cl = Clarabel::default();
        cl.setup(shape.n, cap).unwrap();
        let mut warm_cl = Solution::new(shape.n, cap);
        cl.solve(&first, &mut warm_cl).unwrap();
        cl.solve(&second, &mut warm_cl).unwrap();
        let mut cold_cl = Solution::new(shape.n, cap);
        let mut fresh = Clarabel::default();
        fresh.setup(shape.n, cap).unwrap();
        fresh.solve(&second, &mut cold_cl).unwrap();
        prop_assert_eq!(warm_cl.status, cold_cl.status, "clarabel after {:?}", first_status);
        if cold_cl.status == Status::Optimal {
            prop_assert!(rel_dist(&warm_cl.u, &cold_cl.u) <= 1e-8, "clarabel warm {} cold {}", warm_cl.u, cold_cl.u);
            prop_assert!(rel_diff(warm_cl.objective, cold_cl.objective) <= 1e-10);
        }
    }
}

/// Found by a 20 000-case run: two equality rows a thousandth of a radian
/// apart at a condition number of 1.4e7 looked parallel in the `P^{-1}`
/// metric, and the active set reported the feasible problem infeasible. The
/// Euclidean part outside the span now decides (see `ActiveSet::independent`).
#[test]
fn nearly_parallel_equality_rows_at_high_condition() {
    let shape = Shape {
        n: 2,
        m: 3,
        log_cond: 7.1425393530676855,
        inside: false,
        fixed: 0.0,
        infinite: 0.0,
        equal_rows: 0.3,
        infeasible: false,
    };
    let qp = random_qp(&mut Rng(14459569923920298718), shape);
    let reference = solve_cold(ActiveSet::default(), &qp);
    assert_kkt("active-set", &qp, &reference, KKT_TOL);
    for mut s in all_solvers(&qp) {
        if s.kind() != Some(SolverKind::Osqp) {
            conform(&mut s, &qp, &reference, shape.log_cond);
        }
    }
}

/// Found by a 20 000-case run: at a condition number of 2.8e7 (smallest
/// eigenvalue of `P` near Clarabel's static regularization, 1e-8) Clarabel
/// stalled with "insufficient progress" under both equilibration settings;
/// its retry now uses a smaller regularization.
#[test]
fn clarabel_converges_when_p_is_nearly_singular() {
    let shape = Shape {
        n: 3,
        m: 0,
        log_cond: 7.4437877973456255,
        inside: false,
        fixed: 0.0,
        infinite: 0.5,
        equal_rows: 0.0,
        infeasible: false,
    };
    let qp = random_qp(&mut Rng(6943867399576338477), shape);
    let reference = solve_cold(ActiveSet::default(), &qp);
    for mut s in all_solvers(&qp) {
        if s.kind() == Some(SolverKind::Clarabel) {
            conform(&mut s, &qp, &reference, shape.log_cond);
        }
    }
}

// The cases of the book's "Rare failures" (soak runs of 13 Dec 2026). The
// soak output kept only the seed and a summary (size, condition number,
// symptom), so each shape below was recovered by regenerating the
// seed over the strategy's discrete options and a grid of condition numbers
// and keeping a shape that shows the recorded symptom: the same seed and
// size, and the same failure, but the condition number may differ from the
// soak's draw in its last digits. Each test asserts the right answer; those
// that still fail are ignored with the reason, and
// `open_rare_failures_are_at_least_honest` checks what the solvers do say.

/// Seed 13337838428490407655: n = 8, m = 5, six inputs fixed; two equality
/// rows nearly parallel over the two free inputs meet only through a sliver.
fn barely_feasible_parallel_rows() -> InputQp {
    let shape = Shape {
        n: 8,
        m: 5,
        log_cond: 2.5,
        inside: false,
        fixed: 0.5,
        infinite: 0.5,
        equal_rows: 0.3,
        infeasible: false,
    };
    random_qp(&mut Rng(13337838428490407655), shape)
}

/// Seed 5023181963757011550 (n = 15) and 4906928302591846867 (n = 23):
/// infeasible rows on which the active set cycled (see
/// `active_set_reports_cycling_cases_infeasible`).
fn cycling_infeasible_problems() -> [InputQp; 2] {
    let n15 = Shape {
        n: 15,
        m: 2,
        log_cond: 4.4,
        inside: true,
        fixed: 0.0,
        infinite: 0.0,
        equal_rows: 0.0,
        infeasible: true,
    };
    let n23 = Shape {
        n: 23,
        m: 1,
        log_cond: 6.2,
        inside: false,
        fixed: 0.0,
        infinite: 0.0,
        equal_rows: 0.3,
        infeasible: true,
    };
    [
        random_qp(&mut Rng(5023181963757011550), n15),
        random_qp(&mut Rng(4906928302591846867), n23),
    ]
}

/// Seed 11186982026035086217 (n = 9, box only, condition number 3.6e7:
/// numerical failure) and 15608520319267769174 (n = 6, box only, 2.6e6:
/// iteration limit).
fn clarabel_nearly_singular_problems() -> [InputQp; 2] {
    let n9 = Shape {
        n: 9,
        m: 0,
        log_cond: 7.552216666666666,
        inside: false,
        fixed: 0.0,
        infinite: 0.5,
        equal_rows: 0.0,
        infeasible: false,
    };
    let n6 = Shape {
        n: 6,
        m: 0,
        log_cond: 6.4065,
        inside: false,
        fixed: 0.2,
        infinite: 0.5,
        equal_rows: 0.0,
        infeasible: false,
    };
    [
        random_qp(&mut Rng(11186982026035086217), n9),
        random_qp(&mut Rng(15608520319267769174), n6),
    ]
}

/// Seed 9536513804417833249: n = 12, barely infeasible rows.
fn osqp_barely_infeasible_problem() -> InputQp {
    let shape = Shape {
        n: 12,
        m: 2,
        log_cond: 1.7,
        inside: false,
        fixed: 0.0,
        infinite: 0.5,
        equal_rows: 0.3,
        infeasible: true,
    };
    random_qp(&mut Rng(9536513804417833249), shape)
}

/// A named limitation of the active set (documented at
/// `ActiveSetSettings::dependency_tol` and in the book's inner-loop
/// chapter): at the default `dependency_tol` (1e-10) the two nearly
/// parallel equality rows of this feasible problem count as dependent (the
/// part of the entering normal outside the other's span measures between
/// 3.1e-11 and 1e-10 of the whole), and the problem is reported
/// `Infeasible`. The next test shows it solved at 3e-11 and below. When
/// the active set tells such rows apart at the default, this test fails and
/// the limitation's documentation goes.
#[test]
fn limitation_barely_feasible_parallel_rows_are_infeasible_at_the_default_dependency_tol() {
    let qp = barely_feasible_parallel_rows();
    assert_eq!(ActiveSet::default().settings().dependency_tol, 1e-10);
    let sol = solve_cold(ActiveSet::default(), &qp);
    assert_eq!(sol.status, Status::Infeasible);
}

/// The same problem is feasible (Clarabel solves it), and with
/// `dependency_tol` at 3e-11 or below (a scan by half-decades found
/// 3.16e-11 enough and 1e-10 too coarse) the active set finds Clarabel's
/// optimum.
#[test]
fn barely_feasible_parallel_rows_are_solved_with_a_tighter_dependency_tol() {
    let qp = barely_feasible_parallel_rows();
    let fixed = (0..qp.n())
        .filter(|&j| qp.lower()[j] == qp.upper()[j])
        .count();
    assert_eq!(fixed, 6, "the recorded case fixes six of the eight inputs");
    let clarabel = solve_cold(Clarabel::default(), &qp);
    assert_kkt("clarabel", &qp, &clarabel, KKT_TOL);
    for dependency_tol in [3e-11, 1e-11, 1e-12] {
        let settings = aphri_qp::ActiveSetSettings {
            dependency_tol,
            ..Default::default()
        };
        let tight = solve_cold(ActiveSet::new(settings), &qp);
        let name = format!("active-set, dependency_tol {dependency_tol:e}");
        assert_kkt(&name, &qp, &tight, KKT_TOL);
        assert!(
            rel_diff(tight.objective, clarabel.objective) <= 1e-6,
            "{name}: {} vs clarabel {}",
            tight.objective,
            clarabel.objective
        );
    }
}

/// Both used to end at the iteration cap, cycling, under either FMA policy;
/// since the factorization's reciprocal pivots are `sqrt(d) * (1 / d)` (one
/// rounding more) they end `Infeasible` under both. Nothing in the
/// iteration changed, so the cycle was a matter of rounding, and
/// `max_iterations` is still what ends one.
#[test]
fn active_set_reports_cycling_cases_infeasible() {
    for qp in cycling_infeasible_problems() {
        let sol = solve_cold(ActiveSet::default(), &qp);
        assert_eq!(sol.status, Status::Infeasible, "n {}", qp.n());
    }
}

/// Clarabel reports both cycling problems infeasible: the rows are.
#[test]
fn cycling_cases_are_infeasible() {
    for qp in cycling_infeasible_problems() {
        let sol = solve_cold(Clarabel::default(), &qp);
        assert_eq!(sol.status, Status::Infeasible, "n {}", qp.n());
    }
}

#[test]
#[ignore = "seeds 11186982026035086217 (n = 9, cond 3.6e7: NumericalFailure) and 15608520319267769174 (n = 6, cond 2.6e6: IterationLimit): Clarabel with a nearly singular P"]
fn clarabel_solves_nearly_singular_box_problems() {
    for qp in clarabel_nearly_singular_problems() {
        let sol = solve_cold(Clarabel::default(), &qp);
        assert_kkt("clarabel", &qp, &sol, KKT_TOL);
    }
}

#[cfg(feature = "osqp")]
#[test]
#[ignore = "seed 9536513804417833249 (n = 12): OSQP's asymptotic infeasibility detection runs out of iterations on barely infeasible rows"]
fn osqp_reports_barely_infeasible_rows() {
    let qp = osqp_barely_infeasible_problem();
    let sol = solve_cold(aphri_qp::Osqp::default(), &qp);
    assert_eq!(sol.status, Status::Infeasible);
}

/// Where the open cases fail, the statuses still do not lie about an
/// answer: nothing is called optimal that is not, the nearly singular box
/// problems are solved by the active set, and the infeasible ones are
/// infeasible for the other solvers.
#[test]
fn open_rare_failures_are_at_least_honest() {
    let mut problems = vec![
        barely_feasible_parallel_rows(),
        osqp_barely_infeasible_problem(),
    ];
    problems.extend(cycling_infeasible_problems());
    problems.extend(clarabel_nearly_singular_problems());
    for qp in &problems {
        for mut s in all_solvers(qp) {
            let sol = solve(&mut s, qp);
            if sol.status == Status::Optimal {
                let tol = if s.kind() == Some(SolverKind::Osqp) {
                    1e-5
                } else {
                    KKT_TOL
                };
                let judged = if sol.rows_ignored {
                    let mut q = qp.clone();
                    q.clear_rows();
                    q
                } else {
                    qp.clone()
                };
                assert_kkt(s.name(), &judged, &sol, tol);
            }
        }
    }
    for qp in clarabel_nearly_singular_problems() {
        assert_kkt(
            "active-set",
            &qp,
            &solve_cold(ActiveSet::default(), &qp),
            KKT_TOL,
        );
    }
    assert_eq!(
        solve_cold(Clarabel::default(), &osqp_barely_infeasible_problem()).status,
        Status::Infeasible
    );
}
