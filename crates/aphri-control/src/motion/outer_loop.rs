//! Outer-loop Cartesian controller: PD plus feedforward on the EE pose (eqs. 11-13).
//!
//! Every angular quantity is expressed in the world frame, the frame of the
//! angular rows of `J` (see the chapter "Conventions"). Eq. (13) as printed
//! gives the orientation error in the EE frame; it is rotated to the world
//! frame here: `e_R = R_e (1/2 (R_e' R_r - R_r' R_e))^vee`.

use nalgebra::{Matrix3, Rotation3, Vector3, Vector6};
use serde::{Deserialize, Serialize};

use crate::TrajectorySample;
use crate::config_error::{ConfigError, check_each, check_non_negative, check_positive};
use crate::so3;

/// Gains of eqs. (11)-(12), diagonal, in the world frame.
///
/// Each axis of the position error obeys `e'' + kd e' + kp e = 0` in closed
/// loop when nothing saturates; the orientation error does for small errors.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OuterLoopSettings {
    /// `K_P2` of eq. (11), 1/s^2. Default 36 on each axis.
    pub kp_position: [f64; 3],
    /// `K_P1` of eq. (11), 1/s. Default 12 on each axis (critical damping with 36).
    pub kd_position: [f64; 3],
    /// `K_omega2` of eq. (12), 1/s^2. Default 36.
    pub kp_orientation: [f64; 3],
    /// `K_omega1` of eq. (12), 1/s. Default 12.
    pub kd_orientation: [f64; 3],
    /// Optional bound on the norm of the position error fed to eq. (11), m:
    /// far from the reference the PD term asks for a bounded acceleration.
    /// Not in the paper; default none (eq. 11 as printed).
    pub max_position_error: Option<f64>,
    /// Optional bound on the norm of `e_R` fed to eq. (12). Default none.
    pub max_orientation_error: Option<f64>,
}

impl Default for OuterLoopSettings {
    fn default() -> Self {
        Self {
            kp_position: [36.0; 3],
            kd_position: [12.0; 3],
            kp_orientation: [36.0; 3],
            kd_orientation: [12.0; 3],
            max_position_error: None,
            max_orientation_error: None,
        }
    }
}

impl OuterLoopSettings {
    /// Checks that every gain is finite and non-negative; `path` prefixes the key paths.
    pub fn validate(&self, path: &str) -> Result<(), ConfigError> {
        check_each(
            &format!("{path}.kp_position"),
            &self.kp_position,
            check_non_negative,
        )?;
        check_each(
            &format!("{path}.kd_position"),
            &self.kd_position,
            check_non_negative,
        )?;
        check_each(
            &format!("{path}.kp_orientation"),
            &self.kp_orientation,
            check_non_negative,
        )?;
        check_each(
            &format!("{path}.kd_orientation"),
            &self.kd_orientation,
            check_non_negative,
        )?;
        if let Some(v) = self.max_position_error {
            check_positive(&format!("{path}.max_position_error"), v)?;
        }
        if let Some(v) = self.max_orientation_error {
            check_positive(&format!("{path}.max_orientation_error"), v)?;
        }
        Ok(())
    }
}

/// The measured EE motion the outer loop feeds back.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EeMeasurement<'a> {
    /// EE position, world frame.
    pub position: &'a Vector3<f64>,
    /// EE orientation, EE to world.
    pub rotation: &'a Matrix3<f64>,
    /// EE twist `J nu` (linear, angular), world frame.
    pub twist: &'a Vector6<f64>,
}

/// Tracking errors and the commanded EE acceleration of one step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct OuterLoopOutput {
    /// Commanded EE acceleration `a_e = (a_e1, a_e2)` of eqs. (11)-(12), world frame.
    pub a_e: Vector6<f64>,
    /// Pose error `(p_r - p_e, e_R)`, world frame (e_R of eq. 13 rotated to world).
    pub pose_error: Vector6<f64>,
    /// Twist error `(v_r - v_e, omega_r - omega_e)`, world frame.
    pub twist_error: Vector6<f64>,
}

/// The PD + feedforward law of eqs. (11)-(13).
#[derive(Debug, Clone, PartialEq)]
pub struct OuterLoop {
    kp_position: Vector3<f64>,
    kd_position: Vector3<f64>,
    kp_orientation: Vector3<f64>,
    kd_orientation: Vector3<f64>,
    max_position_error: f64,
    max_orientation_error: f64,
}

/// `v` scaled down to norm `max` if longer.
fn clamp_norm(v: Vector3<f64>, max: f64) -> Vector3<f64> {
    let n = v.norm();
    if n > max { v * (max / n) } else { v }
}

impl OuterLoop {
    /// Builds the law from validated settings.
    pub fn new(settings: &OuterLoopSettings) -> Result<Self, ConfigError> {
        settings.validate("outer_loop")?;
        Ok(Self {
            kp_position: settings.kp_position.into(),
            kd_position: settings.kd_position.into(),
            kp_orientation: settings.kp_orientation.into(),
            kd_orientation: settings.kd_orientation.into(),
            max_position_error: settings.max_position_error.unwrap_or(f64::INFINITY),
            max_orientation_error: settings.max_orientation_error.unwrap_or(f64::INFINITY),
        })
    }

    /// Evaluates eqs. (11)-(13) for the reference `r` and the measurement `e`.
    pub fn evaluate(&self, r: &TrajectorySample, e: &EeMeasurement<'_>) -> OuterLoopOutput {
        let position_error = r.position - e.position;
        let velocity_error = r.linear_velocity - e.twist.fixed_rows::<3>(0);
        let rotation_error = orientation_error(e.rotation, r.rotation.matrix());
        let angular_error = r.angular_velocity - e.twist.fixed_rows::<3>(3);

        let a_e1 = r.linear_acceleration
            + self.kd_position.component_mul(&velocity_error)
            + self
                .kp_position
                .component_mul(&clamp_norm(position_error, self.max_position_error));
        let a_e2 = r.angular_acceleration
            + self.kd_orientation.component_mul(&angular_error)
            + self
                .kp_orientation
                .component_mul(&clamp_norm(rotation_error, self.max_orientation_error));

        let mut out = OuterLoopOutput::default();
        out.a_e.fixed_rows_mut::<3>(0).copy_from(&a_e1);
        out.a_e.fixed_rows_mut::<3>(3).copy_from(&a_e2);
        out.pose_error
            .fixed_rows_mut::<3>(0)
            .copy_from(&position_error);
        out.pose_error
            .fixed_rows_mut::<3>(3)
            .copy_from(&rotation_error);
        out.twist_error
            .fixed_rows_mut::<3>(0)
            .copy_from(&velocity_error);
        out.twist_error
            .fixed_rows_mut::<3>(3)
            .copy_from(&angular_error);
        out
    }
}

/// Orientation error of eq. (13) in the world frame.
///
/// With `R_r = R_e exp([d]x)`, the EE-frame error of eq. (13) is
/// `sin(|d|) d/|d|`; rotated by `R_e` it points from the measured to the
/// reference orientation in world coordinates, so `K e_R` drives `R_e` toward `R_r`.
pub fn orientation_error(r_e: &Matrix3<f64>, r_r: &Matrix3<f64>) -> Vector3<f64> {
    let rel = r_e.transpose() * r_r;
    r_e * so3::vee_skew(&rel)
}

/// The rotation `R_r R_e'` as a rotation vector (log map), world frame: the
/// exact counterpart of [`orientation_error`] for large errors, used in tests
/// and diagnostics.
pub fn orientation_error_log(r_e: &Matrix3<f64>, r_r: &Matrix3<f64>) -> Vector3<f64> {
    so3::log(&Rotation3::from_matrix_unchecked(r_r * r_e.transpose()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rot(v: [f64; 3]) -> Matrix3<f64> {
        *Rotation3::from_scaled_axis(Vector3::from(v)).matrix()
    }

    #[test]
    fn small_orientation_error_equals_rotation_vector() {
        let r_e = rot([0.3, -0.2, 1.1]);
        let d = Vector3::new(1e-4, -2e-4, 3e-4);
        // Reference rotated by d in the world frame.
        let r_r = rot(d.into()) * r_e;
        let e = orientation_error(&r_e, &r_r);
        assert!((e - d).norm() < 1e-10, "{e} vs {d}");
    }

    #[test]
    fn large_orientation_error_is_sine_of_angle_along_axis() {
        let r_e = rot([0.1, 0.5, -0.4]);
        let axis = Vector3::new(1.0, 2.0, -0.5).normalize();
        let angle = 2.0_f64;
        let r_r = rot((axis * angle).into()) * r_e;
        let e = orientation_error(&r_e, &r_r);
        assert!((e - axis * angle.sin()).norm() < 1e-12);
        let log = orientation_error_log(&r_e, &r_r);
        assert!((log - axis * angle).norm() < 1e-12);
    }

    #[test]
    fn pd_law_matches_eqs_11_and_12() {
        let settings = OuterLoopSettings {
            kp_position: [1.0, 2.0, 3.0],
            kd_position: [4.0, 5.0, 6.0],
            kp_orientation: [7.0, 8.0, 9.0],
            kd_orientation: [10.0, 11.0, 12.0],
            ..Default::default()
        };
        let law = OuterLoop::new(&settings).unwrap();
        let mut r = TrajectorySample::at_rest(Vector3::new(1.0, 1.0, 1.0), Rotation3::identity());
        r.linear_velocity = Vector3::new(0.1, 0.2, 0.3);
        r.linear_acceleration = Vector3::new(-1.0, 0.0, 1.0);
        r.angular_acceleration = Vector3::new(0.5, 0.5, 0.5);
        let p = Vector3::new(0.0, 1.0, 2.0);
        let rm = Matrix3::identity();
        let twist = Vector6::new(0.0, 0.0, 0.0, 0.1, 0.0, 0.0);
        let out = law.evaluate(
            &r,
            &EeMeasurement {
                position: &p,
                rotation: &rm,
                twist: &twist,
            },
        );
        let expect_lin = Vector3::new(-1.0 + 0.4 + 1.0, 1.0, 1.0 + 1.8 - 3.0);
        let expect_ang = Vector3::new(0.5 - 1.0, 0.5, 0.5);
        assert!((out.a_e.fixed_rows::<3>(0) - expect_lin).norm() < 1e-14);
        assert!((out.a_e.fixed_rows::<3>(3) - expect_ang).norm() < 1e-14);
    }

    #[test]
    fn error_bounds_cap_the_proportional_terms_only() {
        let settings = OuterLoopSettings {
            max_position_error: Some(0.1),
            max_orientation_error: Some(0.2),
            ..Default::default()
        };
        let law = OuterLoop::new(&settings).unwrap();
        let r = TrajectorySample::at_rest(
            Vector3::new(3.0, 4.0, 0.0),
            Rotation3::from_scaled_axis(Vector3::new(0.0, 0.0, 1.0)),
        );
        let p = Vector3::zeros();
        let rm = Matrix3::identity();
        let twist = Vector6::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        let out = law.evaluate(
            &r,
            &EeMeasurement {
                position: &p,
                rotation: &rm,
                twist: &twist,
            },
        );
        // Reported errors are the true ones ...
        assert!((out.pose_error.fixed_rows::<3>(0) - Vector3::new(3.0, 4.0, 0.0)).norm() < 1e-14);
        // ... the command uses |e_p| <= 0.1 along e_p and the full velocity error.
        let expect = Vector3::new(0.06, 0.08, 0.0) * 36.0 + Vector3::new(-12.0, 0.0, 0.0);
        assert!((out.a_e.fixed_rows::<3>(0) - expect).norm() < 1e-12);
        assert!((out.a_e.fixed_rows::<3>(3) - Vector3::new(0.0, 0.0, 0.2 * 36.0)).norm() < 1e-12);
    }

    #[test]
    fn negative_gain_is_rejected_with_its_path() {
        let settings = OuterLoopSettings {
            kd_orientation: [1.0, -1.0, 1.0],
            ..Default::default()
        };
        let err = OuterLoop::new(&settings).unwrap_err();
        assert_eq!(
            err,
            ConfigError::Negative {
                path: "outer_loop.kd_orientation[1]".into(),
                value: -1.0
            }
        );
    }
}
