//! The constant [`Model`]: bodies in topological order, frames, rotors and limits.

use std::path::{Path, PathBuf};

use nalgebra::{DMatrix, DVector, SymmetricEigen, Vector3};

use crate::spatial::{Inertia, Transform};
use crate::{Dims, Limits, ModelError};

/// Gravity acceleration along `-z_W`, m/s^2.
pub const GRAVITY: f64 = 9.81;

/// Kind of a moving joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Rotation about the joint axis (URDF `revolute`, or `continuous` without position limits).
    Revolute,
    /// Translation along the joint axis (URDF `prismatic`).
    Prismatic,
}

/// A rigid body of the tree. Body 0 is the floating base; every other body
/// is the child of one revolute or prismatic joint with one DoF. Links on
/// fixed joints are merged into the body they hang from.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    /// Name of the URDF link that defines the body frame.
    pub link: String,
    /// Name of the joint that moves the body (the base's is `"floating_base"`).
    pub joint: String,
    /// Parent body index, smaller than the body's own (see
    /// [`Body::parent`]); the base's is never read by the algorithms, which
    /// start at body 1.
    pub(crate) parent_index: usize,
    /// Joint kind (meaningless for the base).
    pub kind: JointKind,
    /// Unit joint axis in the body frame.
    pub axis: Vector3<f64>,
    /// Placement of the body frame in the parent body frame at zero joint position.
    pub placement: Transform,
    /// Spatial inertia in the body frame, merged fixed links included.
    pub inertia: Inertia,
    /// Lower position limit (rad or m); `-inf` when unlimited.
    pub lower: f64,
    /// Upper position limit; `+inf` when unlimited.
    pub upper: f64,
    /// Effort bound (N m or N): the input bound is `[-effort, effort]`.
    pub effort: f64,
    /// Velocity bound (rad/s or m/s), informative.
    pub velocity: f64,
    /// Whether `placement.rot` is exactly the identity (skips a product in FK).
    pub(crate) placement_rot_identity: bool,
    /// For a revolute joint about `±e_k` of an unrotated joint frame: `(k, ±1)`
    /// (the fast path of [`crate::joint_placement::JointPlacement`]).
    pub(crate) plane_axis: Option<(usize, f64)>,
}

/// What stands in `parent_index` for the base, which has no parent.
pub(crate) const NO_PARENT: usize = usize::MAX;

impl Body {
    /// Parent body index, smaller than the body's own; `None` for the base.
    pub fn parent(&self) -> Option<usize> {
        (self.parent_index != NO_PARENT).then_some(self.parent_index)
    }
}

/// A named frame rigidly attached to a body (every URDF link is one).
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Frame (link) name.
    pub name: String,
    /// Body the frame is attached to.
    pub body: usize,
    /// Placement of the frame in the body frame.
    pub placement: Transform,
    /// Whether `placement` is exactly the identity (the body's own frame).
    pub(crate) identity: bool,
}

/// Spin direction of a propeller about its thrust axis `z_i`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Spin {
    /// Counter-clockwise seen from the tip of `z_i` (angular velocity along `+z_i`).
    Ccw,
    /// Clockwise seen from the tip of `z_i` (angular velocity along `-z_i`).
    Cw,
}

impl Spin {
    /// `+1` for [`Spin::Ccw`], `-1` for [`Spin::Cw`].
    pub fn sign(self) -> f64 {
        match self {
            Spin::Ccw => 1.0,
            Spin::Cw => -1.0,
        }
    }
}

/// A rotor rigidly attached to the base.
#[derive(Debug, Clone, PartialEq)]
pub struct Rotor {
    /// Name of the rotor link.
    pub link: String,
    /// Index of the rotor frame.
    pub frame: usize,
    /// Rotor centre in the base frame, m.
    pub position: Vector3<f64>,
    /// Unit thrust direction `z_i` in the base frame.
    pub axis: Vector3<f64>,
    /// Spin direction.
    pub spin: Spin,
}

/// Propeller and motor parameters shared by all rotors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RotorParams {
    /// Thrust coefficient `c_f`: thrust `f = c_f w^2`, N/(rev/s)^2.
    pub thrust_coefficient: f64,
    /// Drag-to-thrust ratio `c_d`: reaction torque `c_d f` about the rotor axis, m.
    pub drag_to_thrust: f64,
    /// Minimum rotor speed, rev/s.
    pub speed_min: f64,
    /// Maximum rotor speed, rev/s.
    pub speed_max: f64,
    /// Motor time constant when speeding up, s.
    pub time_constant_up: f64,
    /// Motor time constant when slowing down, s.
    pub time_constant_down: f64,
}

impl RotorParams {
    /// Minimum thrust `c_f w_min^2`, N.
    pub fn thrust_min(&self) -> f64 {
        self.thrust_coefficient * self.speed_min * self.speed_min
    }

    /// Maximum thrust `c_f w_max^2`, N.
    pub fn thrust_max(&self) -> f64 {
        self.thrust_coefficient * self.speed_max * self.speed_max
    }
}

/// A floating-base aerial manipulator: constant after construction.
///
/// Build it from a manifest with [`Model::from_manifest`] or programmatically
/// with [`crate::ModelBuilder`]. Bodies are in topological order (parent index
/// smaller than child index); joint `k` of `q_A` moves body `k + 1`.
#[derive(Debug, Clone)]
pub struct Model {
    pub(crate) name: String,
    pub(crate) bodies: Vec<Body>,
    pub(crate) frames: Vec<Frame>,
    pub(crate) rotors: Vec<Rotor>,
    pub(crate) ee_frame: usize,
    pub(crate) rotor_params: RotorParams,
    pub(crate) limits: Limits,
    pub(crate) allocation: DMatrix<f64>,
    pub(crate) home: DVector<f64>,
    pub(crate) urdf_path: Option<PathBuf>,
    pub(crate) total_mass: f64,
}

impl Model {
    /// Robot name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Sizes.
    pub fn dims(&self) -> Dims {
        Dims {
            n_a: self.bodies.len() - 1,
            n_p: self.rotors.len(),
        }
    }

    /// Velocity dimension `6 + n_a`.
    pub fn nv(&self) -> usize {
        self.bodies.len() + 5
    }

    /// Number of joint DoFs.
    pub fn n_a(&self) -> usize {
        self.bodies.len() - 1
    }

    /// Number of rotors.
    pub fn n_p(&self) -> usize {
        self.rotors.len()
    }

    /// Bodies in topological order (body 0 is the base).
    pub fn bodies(&self) -> &[Body] {
        &self.bodies
    }

    /// All frames (one per URDF link, plus those added programmatically).
    pub fn frames(&self) -> &[Frame] {
        &self.frames
    }

    /// Index of the frame called `name`.
    pub fn frame_id(&self, name: &str) -> Option<usize> {
        self.frames.iter().position(|f| f.name == name)
    }

    /// Rotors in input order `u = (f_1..f_np, tau_A)`.
    pub fn rotors(&self) -> &[Rotor] {
        &self.rotors
    }

    /// Rotor parameters.
    pub fn rotor_params(&self) -> &RotorParams {
        &self.rotor_params
    }

    /// Name of the base link.
    pub fn base_link(&self) -> &str {
        &self.bodies[0].link
    }

    /// Index of the end-effector frame.
    pub fn ee_frame(&self) -> usize {
        self.ee_frame
    }

    /// Name of the end-effector link.
    pub fn ee_link(&self) -> &str {
        &self.frames[self.ee_frame].name
    }

    /// Joint names in `q_A` order.
    pub fn joint_names(&self) -> impl Iterator<Item = &str> {
        self.bodies[1..].iter().map(|b| b.joint.as_str())
    }

    /// Input bounds (rotor thrusts then joint efforts) and joint position limits.
    pub fn limits(&self) -> &Limits {
        &self.limits
    }

    /// The constant allocation matrix `G_w` of eq. (4), `6 x n_p`: column `i`
    /// is the wrench on the base, in base coordinates and about the base
    /// origin, of a unit thrust of rotor `i`.
    pub fn allocation(&self) -> &DMatrix<f64> {
        &self.allocation
    }

    /// Home joint configuration (length `n_a`).
    pub fn home(&self) -> &DVector<f64> {
        &self.home
    }

    /// The URDF file the model was loaded from, if any.
    pub fn urdf_path(&self) -> Option<&Path> {
        self.urdf_path.as_deref()
    }

    /// Total mass, kg.
    pub fn total_mass(&self) -> f64 {
        self.total_mass
    }

    /// Replaces the spatial inertia of body `body` (body frame, about its
    /// origin), e.g. to build a perturbed plant from a nominal model. The
    /// inertia is checked as the loader checks a link's (positive mass,
    /// rotational inertia about the centre of mass positive definite and
    /// within the triangle inequality); the total mass follows.
    pub fn set_body_inertia(
        &mut self,
        body: usize,
        inertia: crate::spatial::Inertia,
    ) -> Result<(), crate::ModelError> {
        let n = self.bodies.len();
        let b = self
            .bodies
            .get_mut(body)
            .ok_or(crate::ModelError::Dimension {
                what: "body index",
                expected: n,
                got: body,
            })?;
        let com = inertia.com();
        let cc = com * com.transpose() - nalgebra::Matrix3::identity() * com.norm_squared();
        let ic = inertia.rot + cc * inertia.mass;
        if inertia.h.iter().any(|x| !x.is_finite()) {
            return Err(crate::ModelError::NonFiniteValue {
                element: format!("link `{}`", b.link),
                attribute: "first moment of mass".into(),
            });
        }
        check_inertia(&b.link, inertia.mass, &ic)?;
        b.inertia = inertia;
        self.total_mass = self.bodies.iter().map(|b| b.inertia.mass).sum();
        Ok(())
    }

    /// Gravity acceleration in the world frame, `(0, 0, -9.81)` m/s^2.
    pub fn gravity(&self) -> Vector3<f64> {
        Vector3::new(0.0, 0.0, -GRAVITY)
    }
}

/// Relative tolerance for the triangle inequality and positive definiteness.
const INERTIA_TOL: f64 = 1e-9;

/// Checks that a rotational inertia about the centre of mass is symmetric
/// positive definite and satisfies the triangle inequality.
pub(crate) fn check_inertia(
    link: &str,
    mass: f64,
    inertia_com: &nalgebra::Matrix3<f64>,
) -> Result<(), ModelError> {
    if !mass.is_finite() || mass <= 0.0 {
        return Err(ModelError::NonPositiveMass {
            link: link.to_owned(),
            mass,
        });
    }
    if inertia_com.iter().any(|x| !x.is_finite()) {
        return Err(ModelError::NonFiniteValue {
            element: format!("link `{link}`"),
            attribute: "inertia".into(),
        });
    }
    let sym = (inertia_com + inertia_com.transpose()) * 0.5;
    let eig = SymmetricEigen::new(sym).eigenvalues;
    let mut e = [eig[0], eig[1], eig[2]];
    e.sort_by(f64::total_cmp);
    let scale = e[2].abs().max(f64::MIN_POSITIVE);
    if e[0] <= INERTIA_TOL * scale {
        return Err(ModelError::InvalidInertia {
            link: link.to_owned(),
            reason: format!(
                "principal moments {:.3e}, {:.3e}, {:.3e} are not all positive",
                e[0], e[1], e[2]
            ),
        });
    }
    if e[0] + e[1] < e[2] * (1.0 - INERTIA_TOL) {
        return Err(ModelError::InvalidInertia {
            link: link.to_owned(),
            reason: format!(
                "principal moments {:.3e} + {:.3e} < {:.3e} violate the triangle inequality",
                e[0], e[1], e[2]
            ),
        });
    }
    Ok(())
}
