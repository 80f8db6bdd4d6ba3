//! Model of a floating-base aerial manipulator: URDF + TOML manifest import,
//! configuration manifold, and rigid-body dynamics (FK, Jacobians, CRBA, RNEA, ABA)
//! behind the [`Dynamics`] trait.
//!
//! Conventions (see the book, chapter "Conventions"): configuration
//! `q = (p_b, R_b, q_A)` with `R_b` a unit quaternion; velocity
//! `nu = (v_b in the world frame, omega_b in the body frame, dq_A)`;
//! gravity `-9.81 m/s^2` along `z_W`; twists and wrenches are ordered
//! (linear, angular).

mod dynamics;
mod error;
mod state;

pub use dynamics::{Dims, Dynamics, Limits, Terms};
pub use error::ModelError;
pub use state::{Configuration, State};
