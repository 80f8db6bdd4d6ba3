//! Property tests of the dynamics at random states of random valid models
//! (and of the bundled model): CRBA, RNEA, ABA, c and g, the Coriolis
//! identity, J and Jdot nu against finite differences, G(q), and the
//! consistency of `Dynamics::terms` with the individual algorithms.
#![allow(clippy::unwrap_used, missing_docs)]

mod model_common;

use aphri_model::Spin;
use aphri_model::oracles::jacobian_and_bias;
use aphri_model::{
    Configuration, Data, Dynamics, InputSolve, Model, RigidBodyDynamics, Terms, aba, bias, crba,
    ee_pose, forward_kinematics, input_map, jacobian, rnea,
};
use model_common::{Rng, model_for};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3, Vector6};
use proptest::prelude::*;
use std::sync::Arc;

fn rnea_of(
    m: &Model,
    d: &mut Data,
    q: &Configuration,
    nu: &DVector<f64>,
    a: &DVector<f64>,
) -> DVector<f64> {
    let mut tau = DVector::zeros(m.nv());
    rnea(m, d, q, nu, a, &mut tau).unwrap();
    tau
}

fn mass_of(m: &Model, d: &mut Data, q: &Configuration) -> DMatrix<f64> {
    let mut mm = DMatrix::from_element(m.nv(), m.nv(), f64::NAN);
    crba(m, d, q, &mut mm).unwrap();
    mm
}

fn close(a: &DVector<f64>, b: &DVector<f64>, tol: f64) -> bool {
    (a - b).norm() <= tol * (1.0 + a.norm().max(b.norm()))
}

fn close_m(a: &DMatrix<f64>, b: &DMatrix<f64>, tol: f64) -> bool {
    (a - b).norm() <= tol * (1.0 + a.norm().max(b.norm()))
}

fn setup(seed: u64) -> (Model, Data, Configuration, DVector<f64>, Rng) {
    let m = model_for(seed);
    let d = Data::new(&m);
    let mut rng = Rng::new(seed.wrapping_mul(7919) + 1);
    let (q, nu) = model_common::random_state(&m, &mut rng);
    (m, d, q, nu, rng)
}

/// Right Jacobian of SO(3): `omega_body = J_r(phi) d/dt phi` for `R = R0 exp(phi)`.
fn right_jacobian(phi: &Vector3<f64>) -> Matrix3<f64> {
    let t = phi.norm();
    let k = aphri_model::spatial::skew(phi);
    if t < 1e-8 {
        return Matrix3::identity() - k * 0.5;
    }
    Matrix3::identity() - k * ((1.0 - t.cos()) / (t * t)) + k * k * ((t - t.sin()) / (t * t * t))
}

/// The inertia matrix in the exponential chart `xi -> q (+) xi` at `q`:
/// `M~(xi) = A(xi)^T M(q (+) xi) A(xi)` with `A` mapping `d/dt xi` to `nu`.
fn chart_mass(m: &Model, d: &mut Data, q: &Configuration, xi: &DVector<f64>) -> DMatrix<f64> {
    let qx = q.integrate(xi, 1.0).unwrap();
    let mm = mass_of(m, d, &qx);
    let mut a = DMatrix::identity(m.nv(), m.nv());
    let jr = right_jacobian(&Vector3::new(xi[3], xi[4], xi[5]));
    a.view_mut((3, 3), (3, 3)).copy_from(&jr);
    a.transpose() * mm * a
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 40, ..ProptestConfig::default() })]

    /// M is symmetric positive definite and each column equals
    /// rnea(q, 0, e_i) - rnea(q, 0, 0).
    #[test]
    fn mass_matrix_is_spd_and_matches_rnea(seed in any::<u64>()) {
        let (m, mut d, q, _, _) = setup(seed);
        let nv = m.nv();
        let mm = mass_of(&m, &mut d, &q);
        prop_assert!((&mm - mm.transpose()).norm() <= 1e-12 * mm.norm());
        prop_assert!(mm.clone().cholesky().is_some());
        let zero = DVector::zeros(nv);
        let g = rnea_of(&m, &mut d, &q, &zero, &zero);
        for i in 0..nv {
            let mut e = DVector::zeros(nv);
            e[i] = 1.0;
            let col = rnea_of(&m, &mut d, &q, &zero, &e) - &g;
            prop_assert!(close(&col, &mm.column(i).into_owned(), 1e-10), "column {i}");
        }
    }

    /// ABA inverts RNEA, and agrees with M^-1 (tau - c - g) from CRBA.
    #[test]
    fn aba_inverts_rnea(seed in any::<u64>()) {
        let (m, mut d, q, nu, mut rng) = setup(seed);
        let nv = m.nv();
        let a = DVector::from_fn(nv, |_, _| rng.uniform(-5.0, 5.0));
        let tau = rnea_of(&m, &mut d, &q, &nu, &a);
        let mut qdd = DVector::from_element(nv, f64::NAN);
        aba(&m, &mut d, &q, &nu, &tau, &mut qdd).unwrap();
        prop_assert!(close(&qdd, &a, 1e-9), "aba {qdd} vs {a}");
        let tau2 = DVector::from_fn(nv, |_, _| rng.uniform(-10.0, 10.0));
        aba(&m, &mut d, &q, &nu, &tau2, &mut qdd).unwrap();
        let mm = mass_of(&m, &mut d, &q);
        let (mut c, mut g) = (DVector::zeros(nv), DVector::zeros(nv));
        bias(&m, &mut d, &q, &nu, &mut c, &mut g).unwrap();
        let expected = mm.cholesky().unwrap().solve(&(tau2 - c - g));
        prop_assert!(close(&qdd, &expected, 1e-9));
    }

    /// c(q, 0) = 0, g = rnea(q, 0, 0), c + g = rnea(q, nu, 0); g does not
    /// depend on nu and c is quadratic in nu.
    #[test]
    fn coriolis_and_gravity_split_rnea(seed in any::<u64>()) {
        let (m, mut d, q, nu, _) = setup(seed);
        let nv = m.nv();
        let zero = DVector::zeros(nv);
        let (mut c, mut g) = (DVector::zeros(nv), DVector::zeros(nv));
        bias(&m, &mut d, &q, &zero, &mut c, &mut g).unwrap();
        prop_assert!(c.norm() <= 1e-12);
        let g0 = rnea_of(&m, &mut d, &q, &zero, &zero);
        prop_assert!(close(&g, &g0, 1e-12));
        bias(&m, &mut d, &q, &nu, &mut c, &mut g).unwrap();
        prop_assert!(close(&g, &g0, 1e-12));
        let cg = rnea_of(&m, &mut d, &q, &nu, &zero);
        prop_assert!(close(&(&c + &g), &cg, 1e-11));
        let (mut c2, mut g2) = (DVector::zeros(nv), DVector::zeros(nv));
        bias(&m, &mut d, &q, &(&nu * 2.0), &mut c2, &mut g2).unwrap();
        prop_assert!(close(&c2, &(&c * 4.0), 1e-11));
        // Gravity: the base force rows are the world-frame weight, whatever the attitude.
        let w = m.total_mass() * aphri_model::GRAVITY;
        prop_assert!((g[2] - w).abs() <= 1e-10 * w && g[0].abs() <= 1e-10 * w && g[1].abs() <= 1e-10 * w);
    }

    /// The Coriolis matrix C built independently from Christoffel symbols of
    /// finite-differenced CRBA matrices in the exponential chart at q
    /// satisfies C nu = c (from RNEA) and dM/dt = C + C^T (dM/dt by finite
    /// differences along integrate).
    #[test]
    fn coriolis_matrix_identity(seed in any::<u64>()) {
        let (m, mut d, q, nu, _) = setup(seed);
        let nv = m.nv();
        let h = 1e-5;
        // dM~/dxi_k at xi = 0 by central differences.
        let mut dm = Vec::with_capacity(nv);
        for k in 0..nv {
            let mut e = DVector::zeros(nv);
            e[k] = h;
            let plus = chart_mass(&m, &mut d, &q, &e);
            let minus = chart_mass(&m, &mut d, &q, &(-e));
            dm.push((plus - minus) / (2.0 * h));
        }
        let mut c_chart = DMatrix::zeros(nv, nv);
        for i in 0..nv {
            for j in 0..nv {
                let mut s = 0.0;
                for k in 0..nv {
                    s += 0.5 * (dm[k][(i, j)] + dm[j][(i, k)] - dm[i][(j, k)]) * nu[k];
                }
                c_chart[(i, j)] = s;
            }
        }
        // nu = A(xi) d/dt xi, dA/dt at xi = 0 is -[omega]x / 2 in the rotation block.
        let mut a_dot = DMatrix::zeros(nv, nv);
        let w = Vector3::new(nu[3], nu[4], nu[5]);
        a_dot.view_mut((3, 3), (3, 3)).copy_from(&(aphri_model::spatial::skew(&w) * -0.5));
        let mm = mass_of(&m, &mut d, &q);
        let cmat = c_chart - &mm * a_dot;
        let (mut c, mut g) = (DVector::zeros(nv), DVector::zeros(nv));
        bias(&m, &mut d, &q, &nu, &mut c, &mut g).unwrap();
        prop_assert!(close(&(&cmat * &nu), &c, 1e-6), "C nu {} vs c {}", &cmat * &nu, c);
        let mp = mass_of(&m, &mut d, &q.integrate(&nu, h).unwrap());
        let mn = mass_of(&m, &mut d, &q.integrate(&nu, -h).unwrap());
        let mdot = (mp - mn) / (2.0 * h);
        prop_assert!(close_m(&mdot, &(&cmat + cmat.transpose()), 1e-6));
        // And dM/dt - 2C is skew-symmetric.
        let n = &mdot - &cmat * 2.0;
        prop_assert!((&n + n.transpose()).norm() <= 1e-6 * (1.0 + mdot.norm()));
    }

    /// J against central differences of FK along integrate: linear rows are
    /// the EE origin velocity, angular rows the world angular velocity.
    #[test]
    fn jacobian_matches_finite_differences(seed in any::<u64>()) {
        let (m, mut d, q, nu, _) = setup(seed);
        let h = 1e-6;
        let mut jac = DMatrix::zeros(6, m.nv());
        jacobian(&m, &mut d, &q, m.ee_frame(), &mut jac).unwrap();
        let twist = &jac * &nu;
        let pp = ee_pose(&m, &mut d, &q.integrate(&nu, h).unwrap()).unwrap();
        let pm = ee_pose(&m, &mut d, &q.integrate(&nu, -h).unwrap()).unwrap();
        let v = (pp.trans - pm.trans) / (2.0 * h);
        // Small rotation: vee((R - R^T) / 2) = sin(angle) axis, accurate to
        // angle^2 (acos-based logarithms lose digits at tiny angles).
        let r = pp.rot * pm.rot.transpose();
        let dr = Vector3::new(r[(2, 1)] - r[(1, 2)], r[(0, 2)] - r[(2, 0)], r[(1, 0)] - r[(0, 1)]) / (4.0 * h);
        let fd = Vector6::new(v.x, v.y, v.z, dr.x, dr.y, dr.z);
        let tw = Vector6::from_iterator(twist.iter().copied());
        prop_assert!((fd - tw).norm() <= 1e-6 * (1.0 + tw.norm()), "fd {fd} vs J nu {tw}");
    }

    /// Jdot nu against central differences of J nu along the constant-nu
    /// trajectory q(t) = integrate(q, nu t) (so qdd = 0).
    #[test]
    fn jdot_nu_matches_finite_differences(seed in any::<u64>()) {
        let (m, mut d, q, nu, _) = setup(seed);
        let h = 1e-5;
        let ee = m.ee_frame();
        let mut jac = DMatrix::zeros(6, m.nv());
        let mut jdn = Vector6::zeros();
        let twist = jacobian_and_bias(&m, &mut d, &q, &nu, ee, &mut jac, &mut jdn).unwrap();
        let jn = &jac * &nu;
        prop_assert!((Vector6::from_iterator(jn.iter().copied()) - twist).norm() <= 1e-12 * (1.0 + twist.norm()));
        let mut jp = DMatrix::zeros(6, m.nv());
        let mut jm = DMatrix::zeros(6, m.nv());
        jacobian(&m, &mut d, &q.integrate(&nu, h).unwrap(), ee, &mut jp).unwrap();
        jacobian(&m, &mut d, &q.integrate(&nu, -h).unwrap(), ee, &mut jm).unwrap();
        let fd = (jp * &nu - jm * &nu) / (2.0 * h);
        let fd = Vector6::from_iterator(fd.iter().copied());
        prop_assert!((fd - jdn).norm() <= 1e-6 * (1.0 + jdn.norm()), "fd {fd} vs Jdot nu {jdn}");
    }

    /// G(q): the force rows of a rotor column are the rotor thrust axis in
    /// the world frame (from FK of the rotor frame), the torque rows the
    /// body-frame moment about the base origin plus the drag reaction; the
    /// joint block is the identity. J^T w_h does the work w_h . (J nu).
    ///
    /// The drag reaction is derived from the spin, not from the model's
    /// formula: a propeller turning counter-clockwise seen from the tip of
    /// its thrust axis carries a blade lying along the rotor frame's x axis
    /// toward its y axis, so its angular velocity is along `x_i x y_i`
    /// (clockwise: `y_i x x_i`). Air drag resists the spin; the motor,
    /// driving the propeller against it, is pushed the other way, so the
    /// torque on the body is `c_d f` opposite to the angular velocity.
    #[test]
    fn input_map_follows_rotor_frames(seed in any::<u64>()) {
        let (m, mut d, q, nu, mut rng) = setup(seed);
        let dims = m.dims();
        let mut g = DMatrix::zeros(dims.nv(), dims.n_u());
        input_map(&m, &q, &mut g).unwrap();
        forward_kinematics(&m, &mut d, &q).unwrap();
        let base = *d.body_placement(0);
        let cd = m.rotor_params().drag_to_thrust;
        for (i, r) in m.rotors().iter().enumerate() {
            let world = d.frame_placement(r.frame);
            let z_w: Vector3<f64> = world.rot.column(2).into();
            let arm_b = base.rot.transpose() * (world.trans - base.trans);
            let z_b = base.rot.transpose() * z_w;
            let x_b: Vector3<f64> = base.rot.transpose() * world.rot.column(0);
            let y_b: Vector3<f64> = base.rot.transpose() * world.rot.column(1);
            let spin_direction = match r.spin {
                Spin::Ccw => x_b.cross(&y_b),
                Spin::Cw => y_b.cross(&x_b),
            };
            let torque = arm_b.cross(&z_b) - spin_direction * cd;
            for k in 0..3 {
                prop_assert!((g[(k, i)] - z_w[k]).abs() < 1e-12);
                prop_assert!((g[(3 + k, i)] - torque[k]).abs() < 1e-12);
            }
        }
        let joint_block = g.view((6, dims.n_p), (dims.n_a, dims.n_a)).into_owned();
        prop_assert!(joint_block == DMatrix::identity(dims.n_a, dims.n_a));
        // Power of the human wrench: (J^T w)^T nu = w^T (J nu).
        let mut jac = DMatrix::zeros(6, m.nv());
        jacobian(&m, &mut d, &q, m.ee_frame(), &mut jac).unwrap();
        let w = DVector::from_fn(6, |_, _| rng.uniform(-10.0, 10.0));
        let lhs = (jac.transpose() * &w).dot(&nu);
        let rhs = w.dot(&(&jac * &nu));
        prop_assert!((lhs - rhs).abs() <= 1e-10 * (1.0 + lhs.abs()));
    }

    /// `solve_input_map` inverts `G(q)`: with six rotors it matches a dense
    /// LU of the input map and reproduces `tau`; with more rotors `G` is not
    /// square and the solve reports it.
    #[test]
    fn input_map_solve_inverts_the_input_map(seed in any::<u64>()) {
        let (m, _d, q, _nu, mut rng) = setup(seed);
        let dims = m.dims();
        let mut g = DMatrix::zeros(dims.nv(), dims.n_u());
        input_map(&m, &q, &mut g).unwrap();
        let mut dynamics = RigidBodyDynamics::new(Arc::new(m.clone()));
        let tau = DVector::from_fn(dims.nv(), |_, _| rng.uniform(-20.0, 20.0));
        let mut u = DVector::from_element(dims.n_u(), f64::NAN);
        let outcome = dynamics.solve_input_map(&q, &tau, &mut u).unwrap();
        if dims.n_p == 6 {
            prop_assert_eq!(outcome, InputSolve::Solved);
            let dense = g.clone().lu().solve(&tau).unwrap();
            prop_assert!((&u - &dense).norm() <= 1e-9 * (1.0 + dense.norm()));
            prop_assert!((&g * &u - &tau).norm() <= 1e-10 * (1.0 + tau.norm()));
        } else {
            prop_assert_eq!(outcome, InputSolve::Singular);
        }
        // Wrong sizes are errors.
        let mut short = DVector::zeros(dims.n_u() - 1);
        prop_assert!(dynamics.solve_input_map(&q, &tau, &mut short).is_err());
    }

    /// `Dynamics::terms` fills every field consistently with the individual
    /// algorithms, and `forward_dynamics` is ABA.
    #[test]
    fn terms_agree_with_algorithms(seed in any::<u64>()) {
        let (m, mut d, q, nu, mut rng) = setup(seed);
        let nv = m.nv();
        let model = Arc::new(m.clone());
        let mut dynamics = RigidBodyDynamics::new(model);
        let mut t = Terms::new(dynamics.dims());
        // Poison the outputs: terms must overwrite every entry.
        t.mass.fill(f64::NAN);
        t.coriolis.fill(f64::NAN);
        t.gravity.fill(f64::NAN);
        t.jacobian.fill(f64::NAN);
        t.input_map.fill(f64::NAN);
        dynamics.terms(&q, &nu, &mut t).unwrap();
        prop_assert!(close_m(&t.mass, &mass_of(&m, &mut d, &q), 1e-12));
        let (mut c, mut g) = (DVector::zeros(nv), DVector::zeros(nv));
        bias(&m, &mut d, &q, &nu, &mut c, &mut g).unwrap();
        prop_assert!(close(&t.coriolis, &c, 1e-12) && close(&t.gravity, &g, 1e-12));
        let mut jac = DMatrix::zeros(6, nv);
        let mut jdn = Vector6::zeros();
        let twist = jacobian_and_bias(&m, &mut d, &q, &nu, m.ee_frame(), &mut jac, &mut jdn).unwrap();
        prop_assert!(close_m(&t.jacobian, &jac, 1e-12));
        prop_assert!((t.jdot_nu - jdn).norm() <= 1e-12 * (1.0 + jdn.norm()));
        prop_assert!((t.ee_twist - twist).norm() <= 1e-12 * (1.0 + twist.norm()));
        let pose = ee_pose(&m, &mut d, &q).unwrap();
        prop_assert!((t.ee_position - pose.trans).norm() < 1e-12 && (t.ee_rotation - pose.rot).norm() < 1e-12);
        let mut g_map = DMatrix::zeros(nv, m.dims().n_u());
        input_map(&m, &q, &mut g_map).unwrap();
        prop_assert!(close_m(&t.input_map, &g_map, 1e-14));
        let tau = DVector::from_fn(nv, |_, _| rng.uniform(-10.0, 10.0));
        let (mut a1, mut a2) = (DVector::zeros(nv), DVector::zeros(nv));
        dynamics.forward_dynamics(&q, &nu, &tau, &mut a1).unwrap();
        aba(&m, &mut d, &q, &nu, &tau, &mut a2).unwrap();
        prop_assert!(close(&a1, &a2, 1e-14));
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// integrate and difference are inverse maps on R^3 x SO(3) x R^n_a:
    /// difference(q, integrate(q, nu, dt)) = nu dt (rotation angle below pi)
    /// and integrate(q1, difference(q1, q2), 1) = q2; the position update
    /// uses the world-frame velocity whatever the attitude.
    #[test]
    fn integrate_and_difference_are_inverse(seed in any::<u64>(), dt in -0.5f64..0.5) {
        let (m, _, q, nu, mut rng) = setup(seed);
        let q2 = q.integrate(&nu, dt).unwrap();
        prop_assert!((q2.p_b - q.p_b - Vector3::new(nu[0], nu[1], nu[2]) * dt).norm() < 1e-12);
        let d = q.difference(&q2).unwrap();
        prop_assert!(close(&d, &(&nu * dt), 1e-10));
        let (q3, _) = model_common::random_state(&m, &mut rng);
        let back = q.integrate(&q.difference(&q3).unwrap(), 1.0).unwrap();
        prop_assert!((back.p_b - q3.p_b).norm() < 1e-12);
        prop_assert!(back.quat_b.angle_to(&q3.quat_b) < 1e-9);
        prop_assert!((&back.q_a - &q3.q_a).norm() < 1e-12);
        let mut q4 = q.clone();
        q4.integrate_in_place(&nu, dt).unwrap();
        prop_assert!(q4 == q2);
    }
}

/// Free fall: with no input and at rest, every body falls with -9.81 m/s^2
/// along z_W (the base rows of qdd are world-frame accelerations) and
/// nothing rotates, whatever the attitude.
#[test]
fn free_fall_is_world_frame_gravity() {
    for seed in 0..8 {
        let (m, mut d, q, _, _) = setup(seed);
        let zero = DVector::zeros(m.nv());
        let mut qdd = DVector::zeros(m.nv());
        aba(&m, &mut d, &q, &zero, &zero, &mut qdd).unwrap();
        let mut expected = DVector::zeros(m.nv());
        expected[2] = -aphri_model::GRAVITY;
        assert!((qdd - expected).norm() < 1e-9, "seed {seed}");
    }
}

/// Hover of the bundled model: gravity compensation at the home
/// configuration by G u = g has a unique rotor solution (n_p = 6) inside the
/// thrust bounds, with joint torques inside the effort limits.
#[test]
fn bundled_model_hovers_within_bounds() {
    let m = model_common::bundled();
    let mut d = Data::new(&m);
    let q = Configuration::home(&m);
    let zero = DVector::zeros(m.nv());
    let g = rnea_of(&m, &mut d, &q, &zero, &zero);
    let mut gm = DMatrix::zeros(m.nv(), m.dims().n_u());
    input_map(&m, &q, &mut gm).unwrap();
    let u = gm.lu().solve(&g).unwrap();
    let lim = m.limits();
    for i in 0..u.len() {
        assert!(
            u[i] > lim.input_lower[i] && u[i] < lim.input_upper[i],
            "input {i} = {}",
            u[i]
        );
    }
}

/// A lone rigid body (no joints, centre of mass at the base origin) against
/// the Newton-Euler equations written by hand: `M = diag(m I, I_c)`,
/// `c = (0, omega x I_c omega)` (body-frame torque rows), `g = (m g_up, 0)`
/// in world-frame force rows, whatever the attitude.
#[test]
fn single_rigid_body_matches_newton_euler() {
    use aphri_model::ModelBuilder;
    use aphri_model::spatial::{Inertia, Transform};
    use nalgebra::{Rotation3, UnitQuaternion};
    let ic = Matrix3::new(0.03, 0.001, -0.002, 0.001, 0.04, 0.003, -0.002, 0.003, 0.05);
    let mass = 2.5;
    let mut b = ModelBuilder::new(
        "body",
        "base",
        Inertia::from_com(mass, Vector3::zeros(), ic),
    );
    for i in 0..6 {
        let psi = i as f64 * std::f64::consts::FRAC_PI_3;
        let tilt = if i % 2 == 0 { 0.4 } else { -0.4 };
        let rot = Rotation3::from_euler_angles(tilt, 0.0, psi).into_inner();
        let name = format!("r{i}");
        b.add_frame(
            &name,
            0,
            Transform::new(rot, Vector3::new(0.3 * psi.cos(), 0.3 * psi.sin(), 0.0)),
        )
        .unwrap();
        b.add_rotor(&name, if i % 2 == 0 { Spin::Ccw } else { Spin::Cw })
            .unwrap();
    }
    b.end_effector("base");
    let m = b.build().unwrap();
    assert_eq!(m.nv(), 6);
    let mut d = Data::new(&m);
    let q = Configuration {
        p_b: Vector3::new(1.0, 2.0, 3.0),
        quat_b: UnitQuaternion::from_euler_angles(0.4, -0.3, 1.2),
        q_a: DVector::zeros(0),
    };
    let nu = DVector::from_vec(vec![0.3, -0.2, 0.1, 0.7, -1.1, 0.4]);
    let mm = mass_of(&m, &mut d, &q);
    let mut expected = DMatrix::zeros(6, 6);
    expected.view_mut((0, 0), (3, 3)).fill_with_identity();
    expected.view_mut((0, 0), (3, 3)).scale_mut(mass);
    expected.view_mut((3, 3), (3, 3)).copy_from(&ic);
    assert!((&mm - &expected).norm() < 1e-12);
    let (mut c, mut g) = (DVector::zeros(6), DVector::zeros(6));
    bias(&m, &mut d, &q, &nu, &mut c, &mut g).unwrap();
    let w = Vector3::new(nu[3], nu[4], nu[5]);
    let gyro = w.cross(&(ic * w));
    let c_expected = DVector::from_vec(vec![0.0, 0.0, 0.0, gyro.x, gyro.y, gyro.z]);
    assert!((&c - c_expected).norm() < 1e-12, "{c}");
    let g_expected = DVector::from_vec(vec![0.0, 0.0, mass * aphri_model::GRAVITY, 0.0, 0.0, 0.0]);
    assert!((&g - g_expected).norm() < 1e-12, "{g}");
    // Loading through RigidBodyDynamics gives the same model as Model.
    let loaded = RigidBodyDynamics::from_manifest(model_common::bundled_manifest()).unwrap();
    assert_eq!(loaded.model().nv(), 9);
    // And the full Dynamics path works without joints.
    let mut dynamics = RigidBodyDynamics::new(Arc::new(m.clone()));
    let mut t = Terms::new(dynamics.dims());
    dynamics.terms(&q, &nu, &mut t).unwrap();
    assert_eq!(t.input_map.shape(), (6, 6));
}

/// A vehicle whose propellers all turn counter-clockwise seen from above is
/// yawed clockwise. Six rotors on a ring, each tilted about its radial arm by
/// +-0.4 rad in turn (upright rotors of one spin direction would make the
/// allocation rank deficient): at equal thrusts `f` the arms' yaw moments
/// `-+r f sin(0.4)` cancel in pairs, and each drag reaction, `c_d f` against
/// the spin axis, contributes `-c_d f cos(0.4)` about the base z axis.
/// Reversing every spin reverses the yaw.
#[test]
fn propellers_turning_one_way_yaw_the_body_the_other_way() {
    use aphri_model::ModelBuilder;
    use aphri_model::spatial::{Inertia, Transform};
    use nalgebra::Rotation3;
    let tilt: f64 = 0.4;
    let yaw_of = |spin: Spin| {
        let mut b = ModelBuilder::new(
            "ring",
            "base",
            Inertia::from_com(1.0, Vector3::zeros(), Matrix3::identity() * 0.01),
        );
        for i in 0..6 {
            let psi = i as f64 * std::f64::consts::FRAC_PI_3;
            let t = if i % 2 == 0 { tilt } else { -tilt };
            let rot = Rotation3::from_euler_angles(t, 0.0, psi).into_inner();
            let at = Vector3::new(0.25 * psi.cos(), 0.25 * psi.sin(), 0.0);
            let name = format!("r{i}");
            b.add_frame(&name, 0, Transform::new(rot, at)).unwrap();
            b.add_rotor(&name, spin).unwrap();
        }
        b.end_effector("base");
        let m = b.build().unwrap();
        let cd = m.rotor_params().drag_to_thrust;
        assert!(cd > 0.0);
        let thrust = DVector::from_element(6, 2.0);
        let wrench = m.allocation() * &thrust;
        assert!((wrench[2] - 12.0 * tilt.cos()).abs() < 1e-12, "{wrench}");
        (wrench[5], 12.0 * cd * tilt.cos())
    };
    let (ccw, magnitude) = yaw_of(Spin::Ccw);
    assert!(
        (ccw + magnitude).abs() < 1e-12,
        "yaw {ccw}, expected {}",
        -magnitude
    );
    let (cw, _) = yaw_of(Spin::Cw);
    assert!(
        (cw - magnitude).abs() < 1e-12,
        "yaw {cw}, expected {magnitude}"
    );
}

/// The bundled model's drag reactions follow the spins written in its
/// manifest (read here as text, not through the loader): `"ccw"` about
/// `+z_i` seen from the tip, so the torque along `z_i` is `-c_d` per newton
/// of thrust, and `"cw"` gives `+c_d`.
#[test]
fn bundled_drag_reactions_follow_the_manifest_spins() {
    let text = std::fs::read_to_string(model_common::bundled_manifest()).unwrap();
    let manifest: toml::Value = toml::from_str(&text).unwrap();
    let rotors = &manifest["rotors"];
    let cd = rotors["drag_to_thrust"].as_float().unwrap();
    let spins: Vec<&str> = rotors["spin"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    let m = model_common::bundled();
    assert_eq!(spins.len(), m.n_p());
    let g = m.allocation();
    for (i, r) in m.rotors().iter().enumerate() {
        let torque = Vector3::new(g[(3, i)], g[(4, i)], g[(5, i)]);
        let along_axis = torque.dot(&r.axis);
        let expected = match spins[i] {
            "ccw" => -cd,
            "cw" => cd,
            other => panic!("spin {other}"),
        };
        assert!(
            (along_axis - expected).abs() < 1e-12,
            "rotor {i} ({}): torque along its axis {along_axis}, expected {expected}",
            spins[i]
        );
    }
}
