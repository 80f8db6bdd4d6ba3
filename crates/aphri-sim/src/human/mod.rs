//! Human input: the wrench a person applies at the end effector.
//!
//! [`HumanInput`] is the trait; [`HumanSettings`] the scenario section that
//! builds one of the built-in models ([`Human`]).

use nalgebra::{Matrix3, Vector3, Vector6};

/// The end effector's state, world frame, as the human model sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EeState {
    /// Position, m.
    pub position: Vector3<f64>,
    /// Orientation, EE to world.
    pub rotation: Matrix3<f64>,
    /// Linear velocity, m/s.
    pub linear_velocity: Vector3<f64>,
    /// Angular velocity, rad/s.
    pub angular_velocity: Vector3<f64>,
}

/// A model of the person: the wrench `(force, torque)` applied at the EE,
/// world frame, at time `t` (s from the start of the run). Implementations
/// must not allocate in [`HumanInput::wrench`].
pub trait HumanInput {
    /// The wrench at time `t` with the EE in state `ee`.
    fn wrench(&mut self, t: f64, ee: &EeState) -> Vector6<f64>;
}
