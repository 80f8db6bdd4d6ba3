//! The shipped QP sequences under `benches/data/`, recorded from a closed
//! loop of the controller on the bundled model.
//!
//! The run: the robot hovers at the home configuration, holding the EE still
//! (stiff admittance), under human pushes along x of 7 N from 0.1 s to 0.4 s
//! and 9 N from 0.5 s to 0.8 s (beyond the 6.4 N that first saturates a
//! rotor, so bounds become active), then recovers; 1000 steps of 1 ms, joint-space formulation, diagonal IK
//! weighting (base rotation weighted 100), tilt guard on, active-set solver.
//! The plant integrates the model's own forward dynamics with RK4.
//!
//! - `qp_pf.jsonl`: every QP of the run, recorded with `QpRecorder` from
//!   `Controller::last_qp` (P and f change at every step);
//! - `qp_f_only.jsonl`: the same linear terms with P frozen at its first value;
//! - `qp_rows6.jsonl`: `qp_pf` plus six general rows computed at the recorded
//!   states: the predicted base angular acceleration `(B u + h)_omega` within
//!   +-6 rad/s^2, and the body-frame force of the rotors `G_w,f u` within
//!   +-5 N laterally and [30, 50] N vertically.
//!
//! `APHRI_REGENERATE_QP_DATA=1 cargo test --release --test qp_data` rewrites
//! the files; otherwise the tests check their shape, that they are
//! realistic, and that they are still what the current controller records:
//! a fresh recording in memory must match every entry to 1e-9 relative to
//! the size of its quantity (a recorded run depends on every floating-point
//! detail of the stack, so bit equality is not asserted: a test-profile
//! run differs from the files by up to 5e-12 of a quantity's size, while a
//! change of the controller, the model or the plant moves them far more).
#![allow(clippy::unwrap_used, missing_docs)]

use std::path::PathBuf;

use aphri::control::inner::Prediction;
use aphri::control::{Controller, ControllerConfig};
use aphri::model::{Dynamics, RigidBodyDynamics};
use aphri::qp::{
    ActiveSet, InputQp, InputSolver, QpRecorder, Solution, Status, kkt_residual, read_sequence,
};
use aphri_testkit::plant::{Plant, ee_sample, hover_state, model};
use nalgebra::{DMatrix, DVector, Vector6};

const STEPS: usize = 1000;
const DT: f64 = 1e-3;

fn data_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("benches/data")
}

const CONFIG: &str = r#"
[redundancy]
weighting = { kind = "diagonal", base_translation = 1.0, base_rotation = 100.0, arm = 1.0 }
[supervisor.stiffness]
kind = "constant"
k = 1.0e6
[admittance]
stiffness_rot = [1.0e4, 1.0e4, 1.0e4]
[formulation]
kind = "joint-space"
[formulation.tilt_guard]
enabled = true
# Every step builds and solves its QP, so that every QP is recorded.
[shortcut]
enabled = false
"#;

/// Runs the closed loop, returning the three sequences.
fn record() -> (Vec<InputQp>, Vec<InputQp>, Vec<InputQp>) {
    let m = model();
    let config = ControllerConfig::from_toml_str(CONFIG).unwrap();
    let mut controller = Controller::new(RigidBodyDynamics::new(m.clone()), &config).unwrap();
    let mut plant = Plant::new(m.clone());
    let mut probe = RigidBodyDynamics::new(m.clone());
    let mut terms = probe.new_terms();
    let mut prediction = Prediction::new(m.dims());
    let mut state = hover_state(&m);
    let desired = ee_sample(&mut plant.dynamics, &state);
    let mut recorder = QpRecorder::new(Vec::new());
    let mut rows = Vec::new();
    for k in 0..STEPS {
        let t = k as f64 * DT;
        let push = if (0.1..0.4).contains(&t) {
            7.0
        } else if (0.5..0.8).contains(&t) {
            9.0
        } else {
            0.0
        };
        let w_h = Vector6::new(push, 0.0, 0.0, 0.0, 0.0, 0.0);
        let u = controller
            .step(&state, &w_h, &desired, DT)
            .unwrap()
            .u
            .clone();
        let qp = controller.last_qp(0).unwrap();
        recorder.record(qp).unwrap();
        // Six rows at this state (see the module documentation).
        probe.terms(&state.q, &state.nu, &mut terms).unwrap();
        prediction.update(&terms, &w_h).unwrap();
        let mut a = DMatrix::zeros(6, 9);
        a.view_mut((0, 0), (3, 9))
            .copy_from(&prediction.b.rows(3, 3));
        a.view_mut((3, 0), (3, 6))
            .copy_from(&m.allocation().rows(0, 3));
        let h = &prediction.h;
        let lim = 6.0;
        let lower = DVector::from_vec(vec![
            -lim - h[3],
            -lim - h[4],
            -lim - h[5],
            -5.0,
            -5.0,
            30.0,
        ]);
        let upper = DVector::from_vec(vec![lim - h[3], lim - h[4], lim - h[5], 5.0, 5.0, 50.0]);
        rows.push(qp.clone().with_rows(a, lower, upper).unwrap());
        state = plant.step(&state, &u, &w_h, DT);
    }
    let text = String::from_utf8(recorder.into_inner().unwrap()).unwrap();
    let pf: Vec<InputQp> = aphri::qp::read_sequence_from(text.as_bytes()).unwrap();
    let first = pf[0].p().clone();
    let f_only = pf
        .iter()
        .map(|qp| {
            InputQp::new(
                first.clone(),
                qp.f().clone(),
                qp.lower().clone(),
                qp.upper().clone(),
            )
            .unwrap()
        })
        .collect();
    (pf, f_only, rows)
}

fn files() -> [(&'static str, usize); 3] {
    [
        ("qp_pf.jsonl", 0),
        ("qp_f_only.jsonl", 1),
        ("qp_rows6.jsonl", 2),
    ]
}

fn shipped() -> [Vec<InputQp>; 3] {
    let dir = data_dir();
    if std::env::var_os("APHRI_REGENERATE_QP_DATA").is_some() {
        let (pf, f_only, rows6) = record();
        for (name, seq) in files().iter().zip([&pf, &f_only, &rows6]) {
            let mut rec = QpRecorder::create(dir.join(name.0)).unwrap();
            for qp in seq.iter() {
                rec.record(qp).unwrap();
            }
            rec.flush().unwrap();
        }
    }
    files().map(|(name, _)| read_sequence(dir.join(name)).unwrap())
}

#[test]
fn shipped_sequences_have_the_documented_shape() {
    let [pf, f_only, rows6] = shipped();
    for seq in [&pf, &f_only, &rows6] {
        assert_eq!(seq.len(), STEPS);
        assert!(seq.iter().all(|q| q.n() == 9));
    }
    assert!(pf.iter().all(|q| q.m() == 0));
    assert!(rows6.iter().all(|q| q.m() == 6));
    assert!(f_only.iter().all(|q| q.p() == f_only[0].p()));
    for (a, b) in pf.iter().zip(&rows6) {
        assert_eq!(a.p(), b.p());
        assert_eq!(a.f(), b.f());
    }
    // P changes at every step of the closed loop.
    assert!(pf.windows(2).all(|w| w[0].p() != w[1].p()));
}

#[test]
fn shipped_sequences_are_realistic() {
    let seqs = shipped();
    for (name, k) in files() {
        let seq = &seqs[k];
        let cap = seq.iter().map(|q| q.m()).max().unwrap();
        let mut s = ActiveSet::default();
        s.setup(9, cap).unwrap();
        let mut sol = Solution::new(9, cap);
        let mut hist = [0usize; 10];
        let mut rows_active = 0;
        for qp in seq {
            s.solve(qp, &mut sol).unwrap();
            assert_eq!(sol.status, Status::Optimal, "{name}");
            assert!(kkt_residual(qp, &sol).max() <= 1e-9);
            hist[sol.active_bounds()] += 1;
            rows_active += sol
                .rows_active
                .iter()
                .filter(|a| **a != aphri::qp::Active::Inactive)
                .count();
        }
        println!(
            "{name}: active bounds histogram {hist:?}, mean active rows {:.2}",
            rows_active as f64 / seq.len() as f64
        );
        // Saturated for most of the run (the pushes and the recovery), with
        // a changing number of active constraints: the recorded run has 0 to
        // 3 bounds active (with rows, the rows take over part of it).
        let saturated: usize = hist[1..=6].iter().sum();
        assert!(saturated >= seq.len() / 2, "{name}: {hist:?}");
        assert!(
            hist.iter().filter(|c| **c > 0).count() >= 2,
            "{name}: {hist:?}"
        );
        if cap > 0 {
            assert!(rows_active > 0, "{name}: no row ever active");
        }
    }
}

/// OSQP with the default settings is deterministic: two fresh solvers give
/// the same iterates on the recorded sequence (with OSQP's automatic,
/// time-based `rho` interval they did not: 67 or 82 mean iterations).
#[cfg(feature = "osqp")]
#[test]
fn osqp_runs_are_reproducible() {
    use aphri::qp::{Solver, SolverKind, SolverSettings};
    let [pf, _, _] = shipped();
    let run = || {
        let mut s = Solver::with_setup(SolverKind::Osqp, &SolverSettings::default(), 9, 0).unwrap();
        let mut sol = Solution::new(9, 0);
        let mut out = Vec::new();
        for qp in pf.iter().take(200) {
            s.solve(qp, &mut sol).unwrap();
            out.push((sol.iterations, sol.u.clone()));
        }
        out
    };
    assert_eq!(run(), run());
}

/// Where two recordings first differ: the entry and the two values.
fn first_difference(shipped: &InputQp, fresh: &InputQp, tol: f64) -> Option<String> {
    if (shipped.n(), shipped.m()) != (fresh.n(), fresh.m()) {
        return Some(format!(
            "size: shipped n {} m {}, fresh n {} m {}",
            shipped.n(),
            shipped.m(),
            fresh.n(),
            fresh.m()
        ));
    }
    let a_shipped: Vec<f64> = shipped.a().iter().copied().collect();
    let a_fresh: Vec<f64> = fresh.a().iter().copied().collect();
    let fields: [(&str, &[f64], &[f64]); 7] = [
        ("P", shipped.p().as_slice(), fresh.p().as_slice()),
        ("f", shipped.f().as_slice(), fresh.f().as_slice()),
        (
            "lower",
            shipped.lower().as_slice(),
            fresh.lower().as_slice(),
        ),
        (
            "upper",
            shipped.upper().as_slice(),
            fresh.upper().as_slice(),
        ),
        ("A (column-major)", &a_shipped, &a_fresh),
        ("lower_A", shipped.lower_a(), fresh.lower_a()),
        ("upper_A", shipped.upper_a(), fresh.upper_a()),
    ];
    for (what, x, y) in fields {
        // Relative to the size of the quantity, so that small entries of a
        // large matrix are held to the matrix's scale.
        let scale = 1.0
            + x.iter()
                .filter(|v| v.is_finite())
                .fold(0.0_f64, |m, v| m.max(v.abs()));
        for (k, (a, b)) in x.iter().zip(y).enumerate() {
            let same = if a.is_finite() || b.is_finite() {
                (a - b).abs() <= tol * scale
            } else {
                a == b
            };
            if !same {
                return Some(format!(
                    "{what}[{k}]: shipped {a}, fresh {b} (difference {:e} of a scale {scale:e})",
                    (a - b).abs()
                ));
            }
        }
    }
    None
}

/// The shipped files are what the current controller records: the closed
/// loop is run again in memory and every QP compared with the file.
#[test]
fn shipped_sequences_match_a_fresh_recording() {
    let seqs = shipped();
    let (pf, f_only, rows6) = record();
    for ((name, k), fresh) in files().into_iter().zip([&pf, &f_only, &rows6]) {
        let shipped = &seqs[k];
        assert_eq!(
            shipped.len(),
            fresh.len(),
            "{name}: {} QPs shipped, {} recorded",
            shipped.len(),
            fresh.len()
        );
        for (i, (a, b)) in shipped.iter().zip(fresh.iter()).enumerate() {
            if let Some(diff) = first_difference(a, b, 1e-9) {
                panic!(
                    "benches/data/{name} no longer matches what the controller records \
                     (QP {i}, {diff}). If the change of the controller, model or plant \
                     is intended, regenerate the data with \
                     `APHRI_REGENERATE_QP_DATA=1 cargo test --release --features osqp --test qp_data`, \
                     commit benches/data/*.jsonl, and re-run the solver benches \
                     (book: Benchmarks), whose numbers were taken on the old data."
                );
            }
        }
    }
}
