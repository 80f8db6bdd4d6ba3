//! The verdict's final-window errors against what the recording says.

use std::path::Path;

use aphri_experiments::studies::table1::run::{final_errors, orientation_error};
use aphri_sim::{Plant, Scenario};
use nalgebra::{Matrix3, Rotation3, Vector3};

#[test]
fn the_position_error_from_the_recorded_state_matches_the_recorded_ee_columns() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/pulses.toml");
    let mut scenario = Scenario::from_file(&path).unwrap();
    scenario.spec.duration = 2.5;
    // The admittance yields to the push: the EE leaves the desired pose
    // (with the Table I set-up it tracks it exactly).
    scenario.spec.controller.admittance.wrench_input = true;
    let mut sim = scenario.build().unwrap();
    sim.run();
    let rec = sim.recording();
    let model = scenario.load_model().unwrap();
    let initial = scenario.initial_state(&model).unwrap();
    let desired = scenario.desired(&model, &initial).unwrap();
    let mut plant = Plant::new(&model, &scenario.spec.plant).unwrap();
    let from = 1.5;
    let (p, r) = final_errors(rec, from, &mut plant, &desired).unwrap();
    // The same from the ee_* and desired_* position columns.
    let col = |n: &str| rec.column(n).unwrap().collect::<Vec<f64>>();
    let t = col("t[s]");
    let (ex, ey, ez) = (col("ee_x[m]"), col("ee_y[m]"), col("ee_z[m]"));
    let (dx, dy, dz) = (
        col("desired_x[m]"),
        col("desired_y[m]"),
        col("desired_z[m]"),
    );
    let mut expected = 0.0_f64;
    for i in 0..t.len() {
        if t[i] >= from - 1e-9 {
            let e = Vector3::new(ex[i] - dx[i], ey[i] - dy[i], ez[i] - dz[i]).norm();
            expected = expected.max(e);
        }
    }
    // A pulse is on over the window: the error is not trivially zero.
    assert!(expected > 1e-6, "{expected}");
    assert!(
        (p - expected).abs() <= 1e-12 * (1.0 + expected),
        "{p} vs {expected}"
    );
    assert!(r.is_finite() && r >= 0.0);
}

#[test]
fn the_orientation_error_is_the_angle_between_the_rotations() {
    let axis = nalgebra::Unit::new_normalize(Vector3::new(1.0, -2.0, 0.5));
    let r_d = Rotation3::from_axis_angle(&axis, 0.7);
    let r = r_d * Rotation3::from_axis_angle(&axis, 0.3);
    assert!((orientation_error(r_d.matrix(), r.matrix()) - 0.3).abs() < 1e-12);
    // Near the identity, with rounding above 1 on the trace: zero, not NaN or pi.
    let mut m = Matrix3::identity();
    m[(0, 0)] += 1e-15;
    m[(2, 2)] += 1e-15;
    m[(0, 2)] += 1e-16;
    let e = orientation_error(&Matrix3::identity(), &m);
    assert!(e < 1e-7, "{e}");
}
