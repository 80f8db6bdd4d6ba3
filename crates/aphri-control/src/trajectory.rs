//! Samples of end-effector trajectories: what a planner hands to the admittance
//! filter, and what the filter hands to the outer loop.

use nalgebra::{Rotation3, Vector3};

/// One sample of an EE trajectory: pose, twist and acceleration.
///
/// Every vector is expressed in the world frame; the angular velocity and
/// acceleration are those of the EE frame with respect to the world, in world
/// coordinates (the frame of the rows of `J`, see the chapter "Conventions").
#[derive(Debug, Clone, PartialEq)]
pub struct TrajectorySample {
    /// EE position, m.
    pub position: Vector3<f64>,
    /// EE orientation, EE to world.
    pub rotation: Rotation3<f64>,
    /// Linear velocity, m/s.
    pub linear_velocity: Vector3<f64>,
    /// Angular velocity, rad/s.
    pub angular_velocity: Vector3<f64>,
    /// Linear acceleration, m/s^2.
    pub linear_acceleration: Vector3<f64>,
    /// Angular acceleration, rad/s^2.
    pub angular_acceleration: Vector3<f64>,
}

impl TrajectorySample {
    /// A sample at rest at the given pose.
    pub fn at_rest(position: Vector3<f64>, rotation: Rotation3<f64>) -> Self {
        Self {
            position,
            rotation,
            linear_velocity: Vector3::zeros(),
            angular_velocity: Vector3::zeros(),
            linear_acceleration: Vector3::zeros(),
            angular_acceleration: Vector3::zeros(),
        }
    }

    /// True when every number of the sample is finite.
    pub fn is_finite(&self) -> bool {
        self.position.iter().all(|v| v.is_finite())
            && self.rotation.matrix().iter().all(|v| v.is_finite())
            && self.linear_velocity.iter().all(|v| v.is_finite())
            && self.angular_velocity.iter().all(|v| v.is_finite())
            && self.linear_acceleration.iter().all(|v| v.is_finite())
            && self.angular_acceleration.iter().all(|v| v.is_finite())
    }
}
