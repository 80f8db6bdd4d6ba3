//! [`Data`]: the reusable workspace of the algorithms (allocated once per model).

use nalgebra::{Matrix3, Vector3};

use crate::joint_placement::JointPlacement;
use crate::model::Model;
use crate::spatial::{ArticulatedInertia, Force, Inertia, Motion, Transform};

/// Per-body and per-frame workspace. Create once with [`Data::new`]; every
/// algorithm overwrites what it uses, so no call allocates.
///
/// Body quantities are in body coordinates (Featherstone style); world
/// placements are `body -> world`.
#[derive(Debug, Clone)]
pub struct Data {
    /// Placement of each body in its parent body at the current `q`.
    pub(crate) local: Vec<JointPlacement>,
    /// Placement of each body in the world.
    pub(crate) world: Vec<Transform>,
    /// Placement of each frame in the world (after [`crate::forward_kinematics`]).
    pub(crate) frames: Vec<Transform>,
    /// Body twists (body coordinates).
    pub(crate) v: Vec<Motion>,
    /// World-frame (origin velocity, angular velocity) of each body: the
    /// workspace of the placement route to `Jdot nu`.
    pub(crate) v_world: Vec<Motion>,
    /// Body spatial accelerations (body coordinates).
    pub(crate) a: Vec<Motion>,
    /// Body forces (RNEA) or articulated bias forces (ABA).
    pub(crate) f: Vec<Force>,
    /// Gravity forces (RNEA).
    pub(crate) fg: Vec<Force>,
    /// `-g` expressed in each body frame.
    pub(crate) up: Vec<Vector3<f64>>,
    /// World-frame joint axes.
    pub(crate) axes: Vec<Vector3<f64>>,
    /// Composite rigid-body inertias (CRBA).
    pub(crate) ic: Vec<Inertia>,
    /// Articulated-body inertias (ABA).
    pub(crate) ia: Vec<ArticulatedInertia>,
    /// `U = I^A S` (ABA).
    pub(crate) u: Vec<Force>,
    /// `1 / (S^T U)` (ABA).
    pub(crate) d_inv: Vec<f64>,
    /// `tau - S^T p^A` (ABA).
    pub(crate) uu: Vec<f64>,
    /// Velocity-product accelerations `v x S dq` (ABA).
    pub(crate) c: Vec<Motion>,
    /// Base rotation of the last call.
    pub(crate) rot_b: Matrix3<f64>,
}

impl Data {
    /// Workspace for `model`.
    pub fn new(model: &Model) -> Self {
        let nb = model.bodies().len();
        let nf = model.frames().len();
        Self {
            local: vec![JointPlacement::default(); nb],
            world: vec![Transform::identity(); nb],
            frames: vec![Transform::identity(); nf],
            v: vec![Motion::zero(); nb],
            v_world: vec![Motion::zero(); nb],
            a: vec![Motion::zero(); nb],
            f: vec![Force::zero(); nb],
            fg: vec![Force::zero(); nb],
            up: vec![Vector3::zeros(); nb],
            axes: vec![Vector3::zeros(); nb],
            ic: vec![Inertia::zero(); nb],
            ia: vec![ArticulatedInertia::default(); nb],
            u: vec![Force::zero(); nb],
            d_inv: vec![0.0; nb],
            uu: vec![0.0; nb],
            c: vec![Motion::zero(); nb],
            rot_b: Matrix3::identity(),
        }
    }

    /// World placement of body `i` (valid after any algorithm that runs FK).
    pub fn body_placement(&self, i: usize) -> &Transform {
        &self.world[i]
    }

    /// World placement of frame `i` (valid after [`crate::forward_kinematics`]).
    pub fn frame_placement(&self, i: usize) -> &Transform {
        &self.frames[i]
    }

    /// Twist of body `i` in its own coordinates (valid after RNEA, ABA or
    /// the velocity pass of [`Dynamics::terms`](crate::Dynamics::terms)).
    pub fn body_velocity(&self, i: usize) -> &Motion {
        &self.v[i]
    }
}
