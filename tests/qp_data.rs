//! The shipped QP sequences under `benches/data/` and their generator.
//!
//! Until the controller records a closed-loop run, the sequences come from a
//! plausible model of the paper's platform (Sec. IV): a hexarotor with six
//! propellers tilted by +-25 deg about their arms (n_p = 6) and a 3-DoF arm
//! (n_a = 3), so n = 9 inputs u = [thrusts; torques]. At each 1 ms step the
//! base attitude and arm angles drift slowly, which changes the inertia M(q)
//! and the allocation G(q); a human pushes on the end effector with the
//! paper's train of growing force pulses (5..9 N); the outer loop asks for a
//! smooth acceleration a_q. Then (eq. 9) B = M^-1 G, h = M^-1(-c - g + w_ext),
//! P = B'B, f = B'(h - a_q), with thrusts in [0.5, 10] N and torques in
//! [-2, 2] Nm.
//!
//! - `qp_pf.jsonl`: P and f change at every step (the control-loop case);
//! - `qp_f_only.jsonl`: P frozen at its first value, f changes;
//! - `qp_rows6.jsonl`: `qp_pf` plus six general rows: the predicted base
//!   angular acceleration (rows of B) within +-8 rad/s^2 and the body-frame
//!   lateral force within +-7 N and vertical force within [25, 56] N (rows of G_w).
//!
//! `APHRI_REGENERATE_QP_DATA=1 cargo test --test qp_data` rewrites the files;
//! otherwise the test checks that they match the generator.
#![allow(clippy::unwrap_used, missing_docs)]

use std::path::PathBuf;

use aphri::qp::{
    ActiveSet, InputQp, InputSolver, Solution, Status, kkt_residual, read_sequence, to_json_line,
};
use nalgebra::{DMatrix, DVector, Matrix3, Rotation3, Vector3};

const STEPS: usize = 1000;
const DT: f64 = 1e-3;

fn data_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("benches/data")
}

/// Body-frame allocation G_w (6 x 6): thrust directions and moments.
fn allocation() -> DMatrix<f64> {
    let (arm, tilt, drag) = (0.3_f64, 25f64.to_radians(), 0.016);
    let mut g = DMatrix::zeros(6, 6);
    for i in 0..6 {
        let psi = i as f64 * std::f64::consts::FRAC_PI_3;
        let radial = Vector3::new(psi.cos(), psi.sin(), 0.0);
        let tangent = Vector3::new(-psi.sin(), psi.cos(), 0.0);
        let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
        let dir = Vector3::z() * tilt.cos() + tangent * (sign * tilt.sin());
        let moment = (radial * arm).cross(&dir) + dir * (sign * drag);
        for k in 0..3 {
            g[(k, i)] = dir[k];
            g[(3 + k, i)] = moment[k];
        }
    }
    g
}

struct Step {
    p: DMatrix<f64>,
    f: DVector<f64>,
    b: DMatrix<f64>,
    h: DVector<f64>,
    a_q: DVector<f64>,
    g_w: DMatrix<f64>,
}

/// The model at time `t`.
fn step(t: f64, g_body: &DMatrix<f64>) -> Step {
    let (m_base, m_arm) = (3.2, 1.0);
    let m_tot = m_base + m_arm;
    // Slowly drifting configuration.
    let roll = 0.08 * (1.3 * t).sin();
    let pitch = 0.06 * (0.9 * t + 0.4).sin();
    let yaw = 0.5 * t;
    let q_arm = [
        0.4 * (0.7 * t).sin(),
        0.9 + 0.3 * (1.1 * t).sin(),
        -0.6 + 0.4 * (0.5 * t + 1.0).cos(),
    ];
    let r = Rotation3::from_euler_angles(roll, pitch, yaw);
    // Inertia: M = N' D N with a configuration-dependent coupling N.
    let d = [m_tot, m_tot, m_tot, 0.09, 0.09, 0.15, 0.035, 0.02, 0.006];
    let mut n = DMatrix::<f64>::identity(9, 9);
    for l in 0..3 {
        let (s, c) = q_arm[l].sin_cos();
        // Arm joints move the composite centre of mass and couple to the base.
        n[(6 + l, 0)] = 0.05 * s;
        n[(6 + l, 1)] = 0.05 * c;
        n[(6 + l, 3 + l)] = 0.25 * c;
        n[(6 + l, 5)] = 0.1 * s;
        if l > 0 {
            n[(6 + l, 6 + l - 1)] = 0.3 * (q_arm[l] - q_arm[l - 1]).cos();
        }
    }
    let n_t = n.transpose();
    let m = &n_t * DMatrix::from_diagonal(&DVector::from_row_slice(&d)) * &n;
    // Allocation: base force in the world frame, torques in the body frame.
    let mut g = DMatrix::zeros(9, 9);
    let rm: Matrix3<f64> = *r.matrix();
    let force = rm * g_body.rows(0, 3);
    g.view_mut((0, 0), (3, 6)).copy_from(&force);
    g.view_mut((3, 0), (3, 6)).copy_from(&g_body.rows(3, 3));
    for l in 0..3 {
        g[(6 + l, 6 + l)] = 1.0;
    }
    // Gravity, Coriolis, human force (pulse train of growing amplitude).
    let mut grav = DVector::zeros(9);
    grav[2] = m_tot * 9.81;
    grav[3] = 0.3 * (q_arm[0]).sin();
    grav[4] = 0.4 * (q_arm[1]).cos();
    grav[7] = 1.2 * q_arm[1].cos();
    grav[8] = 0.5 * (q_arm[1] + q_arm[2]).cos();
    let cor = DVector::from_fn(9, |i, _| 0.02 * ((i as f64 + 1.0) * t).sin());
    let pulse = (5.0 * t).floor();
    let amplitude = 5.0 + pulse;
    let shape = (std::f64::consts::PI * (5.0 * t - pulse)).sin().powi(2);
    let fx = amplitude * shape;
    let mut w_ext = DVector::zeros(9);
    w_ext[0] = fx;
    w_ext[4] = -0.35 * fx;
    w_ext[5] = 0.05 * fx;
    w_ext[7] = 0.3 * fx * q_arm[1].sin();
    w_ext[8] = 0.15 * fx;
    // Outer-loop demand: hold the pose against the push, plus motion.
    let mut a_q = DVector::zeros(9);
    a_q[0] = -0.8 * fx / m_tot + 2.0 * (2.0 * t).sin();
    a_q[1] = 2.0 * (1.7 * t).cos();
    a_q[2] = 3.0 * (1.3 * t).sin();
    a_q[3] = 14.0 * (3.0 * t).sin();
    a_q[4] = 12.0 * (2.2 * t).cos() + 2.0 * fx;
    a_q[5] = 8.0 * (1.1 * t).sin();
    a_q[6] = 30.0 * (2.5 * t).sin();
    a_q[7] = 40.0 * (1.9 * t).cos();
    a_q[8] = 60.0 * (3.1 * t).sin();
    let m_inv = m.clone().cholesky().unwrap().inverse();
    let b = &m_inv * &g;
    let h = &m_inv * (-cor - grav + w_ext);
    let p = b.transpose() * &b;
    let p = (&p + p.transpose()) * 0.5;
    let f = b.transpose() * (&h - &a_q);
    Step {
        p,
        f,
        b,
        h,
        a_q,
        g_w: g_body.clone(),
    }
}

fn bounds() -> (DVector<f64>, DVector<f64>) {
    let lower = DVector::from_fn(9, |i, _| if i < 6 { 0.5 } else { -2.0 });
    let upper = DVector::from_fn(9, |i, _| if i < 6 { 10.0 } else { 2.0 });
    (lower, upper)
}

/// The three sequences: (pf, f-only, rows6).
fn generate() -> (Vec<InputQp>, Vec<InputQp>, Vec<InputQp>) {
    let g_body = allocation();
    let (lower, upper) = bounds();
    let first = step(0.0, &g_body);
    let mut pf = Vec::new();
    let mut f_only = Vec::new();
    let mut rows6 = Vec::new();
    for k in 0..STEPS {
        let t = k as f64 * DT;
        let s = step(t, &g_body);
        let qp = InputQp::new(s.p.clone(), s.f.clone(), lower.clone(), upper.clone()).unwrap();
        pf.push(qp.clone());
        // f-only: the first P = B0'B0, f = B0'(h - a_q) with this step's h and a_q.
        let f0 = first.b.transpose() * (&s.h - &s.a_q);
        f_only.push(InputQp::new(first.p.clone(), f0, lower.clone(), upper.clone()).unwrap());
        // Six rows: base angular acceleration B[3..6] u + h[3..6] in +-8 rad/s^2;
        // body lateral force in +-7 N, vertical force in [25, 56] N.
        let mut a = DMatrix::zeros(6, 9);
        a.view_mut((0, 0), (3, 9)).copy_from(&s.b.rows(3, 3));
        a.view_mut((3, 0), (3, 6)).copy_from(&s.g_w.rows(0, 3));
        let lim = 6.0;
        let lower_a = DVector::from_vec(vec![
            -lim - s.h[3],
            -lim - s.h[4],
            -lim - s.h[5],
            -5.0,
            -5.0,
            30.0,
        ]);
        let upper_a = DVector::from_vec(vec![
            lim - s.h[3],
            lim - s.h[4],
            lim - s.h[5],
            5.0,
            5.0,
            50.0,
        ]);
        rows6.push(qp.with_rows(a, lower_a, upper_a).unwrap());
    }
    (pf, f_only, rows6)
}

fn files() -> [(&'static str, usize); 3] {
    [
        ("qp_pf.jsonl", 0),
        ("qp_f_only.jsonl", 1),
        ("qp_rows6.jsonl", 2),
    ]
}

#[test]
fn shipped_sequences_match_the_generator() {
    let (pf, f_only, rows6) = generate();
    let seqs = [pf, f_only, rows6];
    let dir = data_dir();
    if std::env::var_os("APHRI_REGENERATE_QP_DATA").is_some() {
        for (name, k) in files() {
            let text: String = seqs[k].iter().map(|q| to_json_line(q) + "\n").collect();
            std::fs::write(dir.join(name), text).unwrap();
        }
    }
    for (name, k) in files() {
        let shipped = read_sequence(dir.join(name)).unwrap();
        assert_eq!(shipped.len(), seqs[k].len(), "{name}");
        for (i, (a, b)) in shipped.iter().zip(&seqs[k]).enumerate() {
            let close =
                |x: &DMatrix<f64>, y: &DMatrix<f64>| (x - y).amax() <= 1e-12 * (1.0 + y.amax());
            assert!(close(a.p(), b.p()), "{name} line {}: P", i + 1);
            assert!(
                (a.f() - b.f()).amax() <= 1e-12 * (1.0 + b.f().amax()),
                "{name} line {}: f",
                i + 1
            );
            assert_eq!(a.m(), b.m());
        }
    }
}

#[test]
fn generated_sequences_are_realistic() {
    let (pf, f_only, rows6) = generate();
    let seqs = [pf, f_only, rows6];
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
        // A few to six bounds active, and not always the same number.
        let saturated: usize = hist[1..=6].iter().sum();
        assert!(saturated >= seq.len() / 2, "{name}: {hist:?}");
        assert!(
            hist.iter().filter(|c| **c > 0).count() >= 3,
            "{name}: {hist:?}"
        );
        if cap > 0 {
            assert!(rows_active > 0, "{name}: no row ever active");
        }
    }
}
