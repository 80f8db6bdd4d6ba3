//! Configuration and state of a floating-base system.

use nalgebra::{DVector, UnitQuaternion, Vector3};

/// Configuration `q = (p_b, R_b, q_A)` of eq. (1)-(3).
///
/// `p_b` is the position of the base origin (its centre of mass) in the world
/// frame, `quat_b` the base attitude `R_b` (body to world), `q_a` the joint
/// positions of the arm (or of any tree under the base) in model order.
#[derive(Debug, Clone, PartialEq)]
pub struct Configuration {
    /// Base position in the world frame, m.
    pub p_b: Vector3<f64>,
    /// Base attitude, body to world.
    pub quat_b: UnitQuaternion<f64>,
    /// Joint positions, rad or m, in model order.
    pub q_a: DVector<f64>,
}

/// Configuration and velocity `nu = (v_b, omega_b, dq_A)`.
///
/// `v_b` is the base velocity in the world frame, `omega_b` the base angular
/// velocity in the body frame, `dq_A` the joint rates (the convention of the
/// paper and of MuJoCo's free joint).
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    /// Configuration.
    pub q: Configuration,
    /// Velocity, length `nv = 6 + n_a`.
    pub nu: DVector<f64>,
}
