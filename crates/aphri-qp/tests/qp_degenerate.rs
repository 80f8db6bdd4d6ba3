//! Named degenerate and adversarial cases, bad input, and the run-time
//! selection API.
#![allow(clippy::unwrap_used, missing_docs)]

mod qp_common;

use aphri_qp::{
    Active, ActiveSet, ActiveSetSettings, Clarabel, InputQp, InputSolver, Psfl, QpError, Solution,
    Solver, SolverKind, SolverSettings, Status, kkt_residual,
};
use nalgebra::{DMatrix, DVector, dmatrix, dvector};
use qp_common::*;

/// Every exact solver (active-set, Clarabel, and OSQP when built) on `qp`:
/// each must end with `expected`; when optimal, KKT to the solver's tolerance
/// and the same objective as the active-set method.
fn check_all(qp: &InputQp, expected: Status) -> Solution {
    let reference = solve_cold(ActiveSet::default(), qp);
    assert_eq!(reference.status, expected, "active-set");
    let mut kinds = vec![(SolverKind::Clarabel, 1e-8)];
    if SolverKind::Osqp.available() {
        kinds.push((SolverKind::Osqp, 1e-5));
    }
    for (kind, tol) in kinds {
        let mut s = Solver::with_setup(kind, &SolverSettings::default(), qp.n(), qp.row_capacity())
            .unwrap();
        let sol = solve(&mut s, qp);
        assert_eq!(sol.status, expected, "{kind}");
        if expected == Status::Optimal {
            assert_kkt(kind.name(), qp, &sol, tol);
            assert!(rel_diff(sol.objective, reference.objective) <= tol.max(1e-9));
        }
    }
    if expected == Status::Optimal {
        assert_kkt("active-set", qp, &reference, 1e-9);
    }
    reference
}

fn boxed(p: DMatrix<f64>, f: DVector<f64>, lo: DVector<f64>, hi: DVector<f64>) -> InputQp {
    InputQp::new(p, f, lo, hi).unwrap()
}

#[test]
fn unconstrained_optimum_at_a_corner_is_degenerate_but_terminates() {
    // f = -P x0 with x0 at a vertex of the box: every bound is weakly active
    // (zero multiplier), the classic cycling trap of primal methods.
    let mut rng = Rng(7);
    let n = 9;
    let p = spd(&mut rng, n, 1e4, 2.0);
    let lo = DVector::from_element(n, -1.0);
    let hi = DVector::from_element(n, 1.0);
    let x0 = DVector::from_fn(n, |i, _| if i % 2 == 0 { 1.0 } else { -1.0 });
    let qp = boxed(p.clone(), -(&p * &x0), lo, hi);
    let sol = check_all(&qp, Status::Optimal);
    assert!(rel_dist(&sol.u, &x0) <= 1e-12);
    assert!(sol.iterations <= 2 * n, "{} iterations", sol.iterations);
    // Nudged slightly: the optimum moves off the corner, still finite.
    let f2 = -(&p * &x0) + DVector::from_fn(n, |i, _| 1e-13 * i as f64);
    let qp2 = boxed(p, f2, qp.lower().clone(), qp.upper().clone());
    check_all(&qp2, Status::Optimal);
}

#[test]
fn many_rows_through_the_optimum_are_degenerate_but_terminate() {
    // Eight inequality rows on three variables all pass through the
    // unconstrained optimum: all weakly active, linearly dependent.
    let mut rng = Rng(11);
    let n = 3;
    let p = spd(&mut rng, n, 100.0, 1.0);
    let x0 = dvector![0.3, -0.2, 0.5];
    let a = DMatrix::from_fn(8, n, |_, _| rng.normal());
    let ax = &a * &x0;
    let qp = boxed(
        p.clone(),
        -(&p * &x0),
        DVector::from_element(n, -1.0),
        DVector::from_element(n, 1.0),
    )
    .with_rows(a, ax.clone(), ax.map(|v| v + 1.0))
    .unwrap();
    let sol = check_all(&qp, Status::Optimal);
    assert!(rel_dist(&sol.u, &x0) <= 1e-9);
    // Pushed out of the cone of the rows: they become strongly active.
    let qp2 = {
        let mut q = qp.clone();
        let f = q.f() + dvector![5.0, 5.0, 5.0];
        q.set_linear(f.as_slice()).unwrap();
        q
    };
    check_all(&qp2, Status::Optimal);
}

#[test]
fn all_bounds_active() {
    let mut rng = Rng(3);
    let n = 9;
    let p = spd(&mut rng, n, 1e3, 1.0);
    let f = DVector::from_fn(n, |i, _| if i < 5 { 1e3 } else { -1e3 });
    let lo = DVector::from_element(n, 0.0);
    let hi = DVector::from_element(n, 10.0);
    let qp = boxed(p, f, lo, hi);
    let sol = check_all(&qp, Status::Optimal);
    assert_eq!(sol.active_bounds(), n);
    for j in 0..n {
        let side = if j < 5 { Active::Lower } else { Active::Upper };
        assert_eq!(sol.box_active[j], side);
        assert!(if j < 5 {
            sol.y_box[j] < 0.0
        } else {
            sol.y_box[j] > 0.0
        });
    }
}

#[test]
fn lower_equals_upper_everywhere() {
    let mut rng = Rng(5);
    let n = 6;
    let p = spd(&mut rng, n, 10.0, 1.0);
    let fixed = DVector::from_fn(n, |i, _| i as f64 - 2.0);
    let f = DVector::from_fn(n, |_, _| rng.normal());
    let qp = boxed(p.clone(), f.clone(), fixed.clone(), fixed.clone());
    let sol = check_all(&qp, Status::Optimal);
    assert_eq!(sol.u, fixed);
    assert!(sol.box_active.iter().all(|a| *a == Active::Equal));
    // The multipliers are the whole gradient: y = -(P u + f).
    assert!(((&sol.y_box + &p * &fixed + &f).amax()) < 1e-12);
    let psfl = solve_cold(Psfl::default(), &qp);
    assert_eq!(psfl.u, fixed);
}

#[test]
fn rank_deficient_and_duplicated_rows() {
    let mut rng = Rng(13);
    let n = 5;
    let p = spd(&mut rng, n, 1e3, 1.0);
    let f = DVector::from_fn(n, |_, _| 3.0 * rng.normal());
    let r1 = DVector::from_fn(n, |_, _| rng.normal());
    let r2 = DVector::from_fn(n, |_, _| rng.normal());
    // Rows: r1, r2, r1 + r2, 2 r1 - r2, r1 again (duplicate), r2 again as equality.
    let rows = [
        r1.clone(),
        r2.clone(),
        &r1 + &r2,
        2.0 * &r1 - &r2,
        r1.clone(),
        r2.clone(),
    ];
    let a = DMatrix::from_fn(6, n, |i, j| rows[i][j]);
    let qp = boxed(
        p,
        f,
        DVector::from_element(n, -2.0),
        DVector::from_element(n, 2.0),
    )
    .with_rows(
        a,
        dvector![-0.5, -0.3, -0.7, -1.0, -0.5, 0.2],
        dvector![0.5, 0.3, 0.7, 1.0, 0.5, 0.2],
    )
    .unwrap();
    check_all(&qp, Status::Optimal);
}

#[test]
fn conflicting_equality_rows_are_infeasible() {
    let n = 3;
    let a = dmatrix![1.0, 1.0, 0.0; 1.0, 1.0, 0.0; 0.0, 0.0, 1.0];
    let qp = boxed(
        DMatrix::identity(n, n),
        dvector![0.1, 0.2, 0.3],
        DVector::from_element(n, -5.0),
        DVector::from_element(n, 5.0),
    )
    .with_rows(a, dvector![1.0, 2.0, 0.0], dvector![1.0, 2.0, 0.0])
    .unwrap();
    check_all(&qp, Status::Infeasible);
}

#[test]
fn row_on_fixed_variables_only() {
    // Row 0 involves only the fixed variables 0 and 1: consistent, then not.
    let n = 4;
    let p = DMatrix::identity(n, n) * 2.0;
    let lo = dvector![1.0, 2.0, -1.0, -1.0];
    let hi = dvector![1.0, 2.0, 1.0, 1.0];
    let a = dmatrix![1.0, 1.0, 0.0, 0.0; 0.0, 1.0, 1.0, 1.0];
    let ok = boxed(
        p.clone(),
        dvector![0.0, 0.0, -3.0, 1.0],
        lo.clone(),
        hi.clone(),
    )
    .with_rows(a.clone(), dvector![3.0, 1.0], dvector![3.0, 2.5])
    .unwrap();
    check_all(&ok, Status::Optimal);
    let bad = boxed(p, dvector![0.0, 0.0, -3.0, 1.0], lo, hi)
        .with_rows(a, dvector![3.5, 1.0], dvector![4.0, 2.5])
        .unwrap();
    check_all(&bad, Status::Infeasible);
}

#[test]
fn prioritized_second_stage_keeps_the_first_stage_optimum() {
    // Stage 1: the inner-loop QP (eq. 9) with saturation. Stage 2: a secondary
    // objective (stay near hover inputs) subject to the box and equality rows
    // B1 u = B1 u1 that hold the first stage's optimal accelerations on the
    // first six outputs. With active bounds these rows are dependent on the
    // fixed variables and on each other.
    let mut rng = Rng(17);
    let n = 9;
    let b = DMatrix::from_fn(n, n, |_, _| rng.normal()) + DMatrix::identity(n, n) * 3.0;
    let p = b.transpose() * &b;
    let target = DVector::from_fn(n, |_, _| 4.0 * rng.normal());
    let f = -(b.transpose() * &target);
    let lo = DVector::from_element(n, -1.0);
    let hi = DVector::from_element(n, 1.0);
    let stage1 = boxed(p, f, lo.clone(), hi.clone());
    let s1 = check_all(&stage1, Status::Optimal);
    assert!(
        s1.active_bounds() >= 3,
        "want saturation, got {}",
        s1.active_bounds()
    );
    let b1 = b.rows(0, 6).into_owned();
    let held = &b1 * &s1.u;
    let u_ref = DVector::from_element(n, 0.2);
    let mut stage2 = boxed(DMatrix::zeros(n, n), DVector::zeros(n), lo, hi)
        .with_rows(b1.clone(), held.clone(), held.clone())
        .unwrap();
    stage2.add_regularization(1.0, u_ref.as_slice()).unwrap();
    let mut solver = ActiveSet::default();
    solver.setup(n, 6).unwrap();
    let mut s2 = Solution::new(n, 6);
    solver.solve(&stage2, &mut s2).unwrap();
    assert_eq!(s2.status, Status::Optimal);
    assert!(kkt_residual(&stage2, &s2).max() <= 1e-9);
    assert!(((&b1 * &s2.u) - &held).amax() <= 1e-9);
    // Warm start of the second stage from the first stage's solver state.
    let mut warm = ActiveSet::default();
    warm.setup(n, 6).unwrap();
    let mut ws = Solution::new(n, 6);
    warm.solve(&stage1, &mut ws).unwrap();
    warm.solve(&stage2, &mut ws).unwrap();
    assert_eq!(ws.status, Status::Optimal);
    assert!(rel_dist(&ws.u, &s2.u) <= 1e-9);
}

#[test]
fn warm_start_recovers_from_a_stale_working_set() {
    // The sign of f flips between solves: every previous bound is now wrong.
    let mut rng = Rng(19);
    let n = 9;
    let p = spd(&mut rng, n, 1e2, 1.0);
    let f = DVector::from_fn(n, |_, _| 5.0 * rng.normal());
    let lo = DVector::from_element(n, -0.5);
    let hi = DVector::from_element(n, 0.5);
    let a = DMatrix::from_fn(3, n, |_, _| rng.normal());
    let first = boxed(p.clone(), f.clone(), lo.clone(), hi.clone())
        .with_rows(
            a.clone(),
            dvector![-1.0, -1.0, -1.0],
            dvector![1.0, 1.0, 1.0],
        )
        .unwrap();
    let second = boxed(p, -f, lo, hi)
        .with_rows(a, dvector![-1.0, -1.0, -1.0], dvector![1.0, 1.0, 1.0])
        .unwrap();
    let mut warm = ActiveSet::default();
    warm.setup(n, 3).unwrap();
    let mut sol = Solution::new(n, 3);
    warm.solve(&first, &mut sol).unwrap();
    assert!(sol.active_bounds() > 0);
    warm.solve(&second, &mut sol).unwrap();
    let cold = solve_cold(ActiveSet::default(), &second);
    assert_eq!(sol.status, Status::Optimal);
    assert!(rel_dist(&sol.u, &cold.u) <= 1e-10);
    // reset() forgets the warm start.
    warm.reset();
    warm.solve(&second, &mut sol).unwrap();
    assert_eq!(sol.iterations, cold.iterations);
}

#[test]
fn iteration_cap_gives_iteration_limit() {
    let mut rng = Rng(23);
    let n = 9;
    let p = spd(&mut rng, n, 10.0, 1.0);
    let f = DVector::from_element(n, 100.0);
    let qp = boxed(
        p,
        f,
        DVector::from_element(n, 0.0),
        DVector::from_element(n, 1.0),
    );
    let settings = ActiveSetSettings {
        max_iterations: 2,
        ..Default::default()
    };
    let sol = solve_cold(ActiveSet::new(settings), &qp);
    assert_eq!(sol.status, Status::IterationLimit);
    assert_eq!(sol.iterations, 2);
    assert!(sol.u.iter().all(|v| v.is_finite()));
}

#[test]
fn indefinite_or_overflowing_p_is_a_numerical_failure_not_a_nan() {
    let indefinite = dmatrix![1.0, 2.0; 2.0, 1.0];
    let qp = boxed(
        indefinite,
        dvector![1.0, 1.0],
        dvector![-1.0, -1.0],
        dvector![1.0, 1.0],
    );
    for sol in [
        solve_cold(ActiveSet::default(), &qp),
        solve_cold(Psfl::default(), &qp),
    ] {
        assert_eq!(sol.status, Status::NumericalFailure);
    }
    // Entries near f64::MAX: products and sums overflow unless the solver
    // is careful. The answer is known in closed form: P is diagonal, so the
    // minimizer is -f_j / P_jj = (-1, 1), on the box's corner (and the
    // gradient P u + f vanishes there, so every multiplier is zero). A
    // solver may give up (NumericalFailure), but what it returns as an
    // answer must be that one, never a NaN or another point.
    let huge = dmatrix![1e308, 0.0; 0.0, 1e308];
    let qp = boxed(
        huge,
        dvector![1e308, -1e308],
        dvector![-1.0, -1.0],
        dvector![1.0, 1.0],
    );
    let exact = dvector![-1.0, 1.0];
    for sol in [
        solve_cold(ActiveSet::default(), &qp),
        solve_cold(Psfl::default(), &qp),
    ] {
        match sol.status {
            Status::NumericalFailure => {}
            Status::Optimal | Status::Clipped => {
                assert!(rel_dist(&sol.u, &exact) <= 1e-12, "{sol:?}");
                if sol.status == Status::Optimal {
                    assert!(
                        sol.y_box.iter().all(|y| y.abs() <= 1e-12 * 1e308),
                        "{sol:?}"
                    );
                }
            }
            other => panic!("status {other:?}: {sol:?}"),
        }
    }
}

#[test]
fn semidefinite_p_needs_regularization() {
    // n_p > 6: P = B'B is singular; lambda ||u - u_ref||^2 makes it definite.
    let b = dmatrix![1.0, 1.0, 0.0; 0.0, 1.0, 1.0];
    let p = b.transpose() * &b;
    let mut qp = boxed(
        p,
        dvector![-1.0, -2.0, -1.0],
        DVector::from_element(3, -5.0),
        DVector::from_element(3, 5.0),
    );
    assert_eq!(
        solve_cold(ActiveSet::default(), &qp).status,
        Status::NumericalFailure
    );
    qp.add_regularization(1e-3, &[0.5, 0.5, 0.5]).unwrap();
    check_all(&qp, Status::Optimal);
    assert!(matches!(
        qp.add_regularization(-1.0, &[0.0; 3]),
        Err(QpError::Regularization { .. })
    ));
    assert!(matches!(
        qp.add_regularization(1.0, &[0.0; 2]),
        Err(QpError::Dimension { what: "u_ref", .. })
    ));
}

#[test]
fn bad_input_returns_the_right_error() {
    let eye = DMatrix::<f64>::identity(2, 2);
    let v = |a: f64, b: f64| dvector![a, b];
    let e = InputQp::new(
        DMatrix::identity(3, 3),
        v(0.0, 0.0),
        v(0.0, 0.0),
        v(1.0, 1.0),
    );
    assert!(matches!(e, Err(QpError::Dimension { what: "P", .. })));
    let e = InputQp::new(eye.clone(), v(f64::NAN, 0.0), v(0.0, 0.0), v(1.0, 1.0));
    assert!(matches!(
        e,
        Err(QpError::NotFinite {
            what: "f",
            index: 0,
            ..
        })
    ));
    let e = InputQp::new(eye.clone(), v(0.0, 0.0), v(2.0, 0.0), v(1.0, 1.0));
    assert!(matches!(
        e,
        Err(QpError::Bounds {
            what: "box",
            index: 0,
            ..
        })
    ));
    let e = InputQp::new(
        eye.clone(),
        v(0.0, 0.0),
        v(0.0, f64::INFINITY),
        v(1.0, f64::INFINITY),
    );
    assert!(matches!(e, Err(QpError::Bounds { index: 1, .. })));
    let e = InputQp::new(
        dmatrix![1.0, 0.5; 0.0, 1.0],
        v(0.0, 0.0),
        v(0.0, 0.0),
        v(1.0, 1.0),
    );
    assert!(matches!(e, Err(QpError::NotSymmetric { .. })));
    // P from a column-major slice: wrong length, asymmetry located (on the
    // size-specialized path, n = 9, and the general one, n = 3), and the
    // previous P kept on error.
    for n in [3, 9] {
        let mut qp = InputQp::with_capacity(n, 0);
        let e = qp.set_quadratic_columns(&vec![0.0; n * n - 1]);
        assert!(matches!(e, Err(QpError::Dimension { .. })), "n {n}");
        let mut p = DMatrix::<f64>::identity(n, n) * 2.0;
        qp.set_quadratic_columns(p.as_slice()).unwrap();
        p[(n - 1, 1)] = 1e-3;
        let e = qp.set_quadratic_columns(p.as_slice());
        assert!(
            matches!(e, Err(QpError::NotSymmetric { row, col: 1, .. }) if row == n - 1),
            "n {n}: {e:?}"
        );
        assert_eq!(qp.p(), &(DMatrix::<f64>::identity(n, n) * 2.0), "n {n}");
        p[(1, n - 1)] = 1e-3;
        qp.set_quadratic_columns(p.as_slice()).unwrap();
        assert_eq!(qp.p(), &p);
    }
    let mut qp = InputQp::with_capacity(2, 1);
    let e = qp.set_rows(DMatrix::zeros(2, 2).as_view(), &[0.0, 0.0], &[1.0, 1.0]);
    assert!(matches!(e, Err(QpError::RowCapacity { m: 2, capacity: 1 })));
    let e = qp.set_rows(dmatrix![1.0, 1.0].as_view(), &[1.0], &[0.0]);
    assert!(matches!(e, Err(QpError::Bounds { what: "rows", .. })));

    // A solver set up for another size, and a solution of the wrong size.
    let qp = InputQp::new(eye, v(0.0, 0.0), v(0.0, 0.0), v(1.0, 1.0)).unwrap();
    for kind in SolverKind::ALL.into_iter().filter(|k| k.available()) {
        let mut s = Solver::with_setup(kind, &SolverSettings::default(), 3, 0).unwrap();
        let mut sol = Solution::new(2, 0);
        assert!(
            matches!(s.solve(&qp, &mut sol), Err(QpError::Dimension { .. })),
            "{kind}"
        );
        let mut s = Solver::with_setup(kind, &SolverSettings::default(), 2, 0).unwrap();
        let mut sol = Solution::new(3, 0);
        assert!(
            matches!(s.solve(&qp, &mut sol), Err(QpError::Dimension { .. })),
            "{kind}"
        );
    }
    let rows = qp
        .clone()
        .with_rows(dmatrix![1.0, 1.0], dvector![0.0], dvector![1.0])
        .unwrap();
    let mut s = ActiveSet::default();
    s.setup(2, 0).unwrap();
    let mut sol = Solution::new(2, 1);
    assert!(matches!(
        s.solve(&rows, &mut sol),
        Err(QpError::RowCapacity { .. })
    ));
}

#[test]
fn solver_names_settings_and_selection() {
    for kind in SolverKind::ALL {
        let name = kind.to_string();
        assert_eq!(name.parse::<SolverKind>().unwrap(), kind);
        let json = serde_json::to_string(&kind).unwrap();
        assert_eq!(json, format!("\"{name}\""));
        assert_eq!(serde_json::from_str::<SolverKind>(&json).unwrap(), kind);
    }
    assert_eq!(
        SolverKind::ALL.map(|k| k.name()),
        ["active-set", "clarabel", "osqp", "psfl"]
    );
    assert!(matches!(
        "gurobi".parse::<SolverKind>(),
        Err(QpError::UnknownSolver { .. })
    ));
    // Settings: every section optional, unknown fields rejected, validated.
    let s: SolverSettings = serde_json::from_str("{}").unwrap();
    assert_eq!(s, SolverSettings::default());
    let s: SolverSettings = serde_json::from_str(
        r#"{"active-set": {"max_iterations": 7}, "clarabel": {"max_iter": 50}}"#,
    )
    .unwrap();
    assert_eq!(s.active_set.max_iterations, 7);
    assert_eq!(
        s.active_set.primal_tol,
        ActiveSetSettings::default().primal_tol
    );
    assert!(serde_json::from_str::<SolverSettings>(r#"{"active-set": {"max_iter": 7}}"#).is_err());
    let mut bad = SolverSettings::default();
    bad.active_set.primal_tol = -1.0;
    assert!(matches!(
        Solver::new(SolverKind::ActiveSet, &bad),
        Err(QpError::Setting {
            solver: "active-set",
            field: "primal_tol",
            ..
        })
    ));
    bad = SolverSettings::default();
    bad.clarabel.tol_feas = 0.0;
    assert!(matches!(
        bad.validate(),
        Err(QpError::Setting {
            solver: "clarabel",
            ..
        })
    ));
    let osqp = Solver::new(SolverKind::Osqp, &SolverSettings::default());
    if cfg!(feature = "osqp") {
        assert_eq!(osqp.unwrap().name(), "osqp");
    } else {
        assert!(matches!(
            osqp,
            Err(QpError::Unavailable { solver: "osqp", .. })
        ));
    }
    fn is_send<T: Send>(_: &T) {}
    let s = Solver::new(SolverKind::Clarabel, &SolverSettings::default()).unwrap();
    is_send(&s);
    assert_eq!(s.kind(), Some(SolverKind::Clarabel));
    let c = Solver::custom(Box::new(Clarabel::default()));
    assert_eq!(c.kind(), None);
    assert_eq!(c.name(), "clarabel");
}

#[test]
fn problem_capacity_may_exceed_the_solver_capacity() {
    // An InputQp made with room for 5 rows but holding 2, solved by solvers
    // set up for exactly 2 rows; then the rows change and shrink.
    let mut rng = Rng(29);
    let n = 4;
    let p = spd(&mut rng, n, 10.0, 1.0);
    let mut qp = InputQp::with_capacity(n, 5);
    qp.set_objective(p.as_view(), &[1.0, -2.0, 0.5, 3.0])
        .unwrap();
    qp.set_bounds(&[-1.0; 4], &[1.0; 4]).unwrap();
    let a = DMatrix::from_fn(2, n, |_, _| rng.normal());
    qp.set_rows(a.as_view(), &[-0.1, -0.2], &[0.1, 0.2])
        .unwrap();
    for kind in [SolverKind::ActiveSet, SolverKind::Clarabel] {
        let mut s = Solver::with_setup(kind, &SolverSettings::default(), n, 2).unwrap();
        let mut sol = Solution::new(n, 2);
        s.solve(&qp, &mut sol).unwrap();
        assert_kkt(kind.name(), &qp, &sol, 1e-8);
        let mut q2 = qp.clone();
        q2.set_rows(a.rows(0, 1), &[-0.05], &[0.05]).unwrap();
        s.solve(&q2, &mut sol).unwrap();
        assert_kkt(kind.name(), &q2, &sol, 1e-8);
        q2.clear_rows();
        s.solve(&q2, &mut sol).unwrap();
        assert_kkt(kind.name(), &q2, &sol, 1e-8);
    }
}
