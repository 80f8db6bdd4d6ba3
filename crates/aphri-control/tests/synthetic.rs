//! Identities of the redundancy resolution and of the formulations on
//! synthetic dynamics terms (random SPD `M`, random invertible `G`, a
//! floating-base-shaped `J`), independent of any robot model.
#![allow(clippy::unwrap_used, missing_docs)]

use aphri_control::inner::Prediction;
use aphri_control::inner::{
    BuiltinFormulation, Formulation, FormulationConfig, FormulationInput, InnerSolution,
    TiltGuardSettings,
};
use aphri_control::motion::redundancy::{Redundancy, RedundancySettings};
use aphri_control::motion::weighting::{WeightingConfig, WeightingContext};
use aphri_model::{Configuration, Dims, Limits, Terms};
use nalgebra::{DMatrix, DVector, UnitQuaternion, Vector3, Vector6};
use proptest::prelude::*;

mod common;
use common::{DIMS, Unconstrained, feedback_linearizing_input, limits, seeded, synthetic_terms};

fn weightings() -> Vec<WeightingConfig> {
    vec![
        WeightingConfig::Identity,
        WeightingConfig::Diagonal {
            base_translation: 10.0,
            base_rotation: 3.0,
            arm: 0.2,
        },
        WeightingConfig::Inertia,
    ]
}

/// The weighted minimum-norm solution by an independent route: the KKT system
/// `[W J'; J 0] [x; l] = [0; b]` solved by LU.
fn kkt_min_norm(w: &DMatrix<f64>, j: &DMatrix<f64>, b: &Vector6<f64>) -> DVector<f64> {
    let nv = w.nrows();
    let mut k = DMatrix::zeros(nv + 6, nv + 6);
    k.view_mut((0, 0), (nv, nv)).copy_from(w);
    k.view_mut((0, nv), (nv, 6)).copy_from(&j.transpose());
    k.view_mut((nv, 0), (6, nv)).copy_from(j);
    let mut rhs = DVector::zeros(nv + 6);
    rhs.rows_mut(nv, 6).copy_from(b);
    let sol = k.lu().solve(&rhs).unwrap();
    sol.rows(0, nv).into_owned()
}

fn weight_matrix(config: &WeightingConfig, terms: &Terms) -> DMatrix<f64> {
    let nv = DIMS.nv();
    match config {
        WeightingConfig::Identity => DMatrix::identity(nv, nv),
        WeightingConfig::Diagonal {
            base_translation,
            base_rotation,
            arm,
        } => DMatrix::from_diagonal(&DVector::from_fn(nv, |i, _| match i {
            0..3 => *base_translation,
            3..6 => *base_rotation,
            _ => *arm,
        })),
        WeightingConfig::Inertia => terms.mass.clone(),
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn pseudoinverse_identities_hold_for_every_weighting(
        seed in proptest::collection::vec(-1.0f64..1.0, 97),
        a_e in proptest::array::uniform6(-3.0f64..3.0),
        a_z in proptest::collection::vec(-2.0f64..2.0, 9),
    ) {
        let terms = synthetic_terms(&seed);
        let mut prediction = Prediction::new(DIMS);
        prediction.update(&terms, &Vector6::zeros()).unwrap();
        let a_e = Vector6::from(a_e);
        let a_z = DVector::from_vec(a_z);
        for config in weightings() {
            let settings = RedundancySettings { weighting: config.clone().into(), ..Default::default() };
            let mut red = Redundancy::new(&settings, DIMS).unwrap();
            let ctx = WeightingContext { terms: &terms, prediction: &prediction };
            let mut a_q = DVector::zeros(DIMS.nv());
            let report = red.resolve(&ctx, &a_e, &a_z, &mut a_q).unwrap();
            prop_assert!(!report.damped);
            let j = &terms.jacobian;
            let pinv = red.pseudoinverse().unwrap();
            // J J_W^+ = I.
            let jj = j * pinv;
            prop_assert!((jj - DMatrix::identity(6, 6)).norm() < 1e-9, "{:?}", config);
            // J (I - J_W^+ J) = 0.
            let proj = DMatrix::identity(9, 9) - pinv * j;
            prop_assert!((j * proj).norm() < 1e-9);
            // The task is achieved: J a_q + Jdot nu = a_e, whatever a_z is.
            let achieved = j * &a_q + terms.jdot_nu;
            prop_assert!((achieved - DVector::from_column_slice(a_e.as_slice())).norm() < 1e-9);
            // With a_z = 0, a_q is the W-weighted minimum-norm solution (independent KKT solve).
            let mut a_q0 = DVector::zeros(DIMS.nv());
            red.resolve(&ctx, &a_e, &DVector::zeros(9), &mut a_q0).unwrap();
            let w = weight_matrix(&config, &terms);
            let reference = kkt_min_norm(&w, j, &(a_e - terms.jdot_nu));
            prop_assert!((&a_q0 - &reference).norm() < 1e-8 * (1.0 + reference.norm()));
        }
    }
}

#[test]
fn near_singular_task_is_damped_and_reported() {
    let mut terms = synthetic_terms(&seeded(4));
    let prediction = {
        let mut p = Prediction::new(DIMS);
        p.update(&terms, &Vector6::zeros()).unwrap();
        p
    };
    // Make the angular rows nearly dependent on the linear ones and weight the base heavily.
    let j0 = terms.jacobian.clone();
    for c in 0..9 {
        terms.jacobian[(5, c)] = j0[(0, c)] + 1e-7 * j0[(5, c)];
    }
    let settings = RedundancySettings {
        weighting: WeightingConfig::Identity.into(),
        ..Default::default()
    };
    let mut red = Redundancy::new(&settings, DIMS).unwrap();
    let ctx = WeightingContext {
        terms: &terms,
        prediction: &prediction,
    };
    let mut a_q = DVector::zeros(9);
    let a_e = Vector6::new(1.0, 0.0, 0.0, 0.0, 0.0, -1.0);
    let report = red
        .resolve(&ctx, &a_e, &DVector::zeros(9), &mut a_q)
        .unwrap();
    assert!(report.damped);
    assert!(report.damping > 0.0);
    assert!(a_q.iter().all(|v| v.is_finite()));
    assert!(
        a_q.norm() < 1e3,
        "damped solution stays bounded: {}",
        a_q.norm()
    );
}

fn all_formulations() -> [FormulationConfig; 4] {
    FormulationConfig::builtins(&TiltGuardSettings::default())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    /// Without saturation every formulation returns `G^-1 (M a_q + c + g - J' w_h)`.
    #[test]
    fn unsaturated_formulations_return_feedback_linearization(
        seed in proptest::collection::vec(-1.0f64..1.0, 97),
        a_e in proptest::array::uniform6(-2.0f64..2.0),
        w_h in proptest::array::uniform6(-5.0f64..5.0),
    ) {
        let terms = synthetic_terms(&seed);
        let w_h = Vector6::from(w_h);
        let a_e = Vector6::from(a_e);
        let mut prediction = Prediction::new(DIMS);
        prediction.update(&terms, &w_h).unwrap();
        let ctx = WeightingContext { terms: &terms, prediction: &prediction };
        let mut red = Redundancy::new(&RedundancySettings::default(), DIMS).unwrap();
        let mut a_q = DVector::zeros(9);
        red.resolve(&ctx, &a_e, &DVector::zeros(9), &mut a_q).unwrap();
        let u_fl = feedback_linearizing_input(&terms, &a_q, &w_h);
        let limits = limits(-1e6, 1e6);
        let q = Configuration {
            p_b: Vector3::zeros(),
            quat_b: UnitQuaternion::identity(),
            q_a: DVector::zeros(3),
        };
        let nu = DVector::zeros(9);
        let input = FormulationInput {
            q: &q, nu: &nu, terms: &terms, prediction: &prediction,
            a_q: &a_q, a_e: &a_e, limits: &limits,
        };
        for config in all_formulations() {
            let mut f = BuiltinFormulation::new(&config, DIMS, &limits).unwrap();
            let mut solvers = [Unconstrained, Unconstrained];
            let mut out = InnerSolution::new(DIMS.n_u());
            f.solve(&input, &mut solvers, &mut out).unwrap();
            let err = (&out.u - &u_fl).norm() / (1.0 + u_fl.norm());
            let name = <BuiltinFormulation as Formulation<Unconstrained>>::name(&f);
            prop_assert!(err < 1e-7, "{}: relative error {}", name, err);
        }
    }
}

#[test]
fn semidefinite_inputs_need_regularization() {
    let dims = Dims { n_a: 3, n_p: 8 };
    let limits = Limits {
        input_lower: DVector::from_element(dims.n_u(), -1.0),
        input_upper: DVector::from_element(dims.n_u(), 1.0),
        joint_lower: DVector::from_element(3, -1.0),
        joint_upper: DVector::from_element(3, 1.0),
        joint_velocity: DVector::from_element(3, 5.0),
    };
    let err = BuiltinFormulation::new(&FormulationConfig::default(), dims, &limits).unwrap_err();
    assert!(
        matches!(err, aphri_control::ConfigError::Invalid { ref path, .. } if path == "formulation.regularization")
    );
}
