//! Model of a floating-base aerial manipulator: URDF + TOML manifest import,
//! configuration manifold, and rigid-body dynamics (FK, Jacobians, CRBA, RNEA, ABA)
//! behind the [`Dynamics`] trait.
//!
//! Conventions (see the book, chapter "Conventions"): configuration
//! `q = (p_b, R_b, q_A)` with `R_b` a unit quaternion; velocity
//! `nu = (v_b in the world frame, omega_b in the body frame, dq_A)`;
//! gravity `-9.81 m/s^2` along `z_W`; twists and wrenches are ordered
//! (linear, angular).
//!
//! The algorithms are free functions on a constant [`Model`] and a
//! reusable [`Data`] workspace; none allocates after [`Data::new`].
//! [`RigidBodyDynamics`] bundles both behind [`Dynamics`].

mod aba;
mod actuation;
mod builder;
mod crba;
mod data;
mod dynamics;
mod error;
mod joint_placement;
mod kinematics;
mod manifest;
mod model;
pub mod place;
mod rigid_body;
mod rnea;
pub mod spatial;
mod state;
mod urdf;

pub use aba::{FrameWrench, aba, aba_with_wrench};
pub use actuation::input_map;
pub use builder::{JointSpec, ModelBuilder};
pub use crba::crba;
pub use data::Data;
pub use dynamics::{Dims, Dynamics, InputSolve, Limits, Terms};
pub use error::ModelError;
pub use kinematics::{
    ee_pose, forward_kinematics, frame_velocity, jacobian, kinetic_energy, momentum,
};

/// Independent routes to quantities that [`Dynamics::terms`] computes
/// another way, for tests and benches that check one algorithm against
/// another (cargo feature `oracles`; not part of the API).
#[cfg(feature = "oracles")]
pub mod oracles {
    pub use crate::kinematics::jacobian_and_bias;
}
pub use manifest::Manifest;
pub use model::{Body, Frame, GRAVITY, JointKind, Model, Rotor, RotorParams, Spin};
pub use rigid_body::RigidBodyDynamics;
pub use rnea::{bias, rnea};
pub use state::{Configuration, QUATERNION_TOLERANCE, State, check_vector};
