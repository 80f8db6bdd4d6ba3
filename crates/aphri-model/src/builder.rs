//! [`ModelBuilder`]: programmatic construction of a [`Model`] (used by the
//! URDF loader, by tests and for random models).

use std::path::PathBuf;

use nalgebra::{DMatrix, DVector, Vector3};

use crate::Limits;
use crate::error::ModelError;
use crate::model::{Body, Frame, JointKind, Model, Rotor, RotorParams, Spin, check_inertia};
use crate::spatial::{Inertia, Transform};

/// One moving joint and the body it carries.
#[derive(Debug, Clone, PartialEq)]
pub struct JointSpec {
    /// Joint name.
    pub name: String,
    /// Name of the link (and frame) of the child body.
    pub link: String,
    /// Parent body index (0 is the base).
    pub parent: usize,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Placement of the child body frame in the parent body frame at zero position.
    pub placement: Transform,
    /// Joint axis in the child body frame (normalised by the builder).
    pub axis: Vector3<f64>,
    /// Spatial inertia of the child body in its own frame.
    pub inertia: Inertia,
    /// Lower position limit (`-inf` allowed).
    pub lower: f64,
    /// Upper position limit (`+inf` allowed).
    pub upper: f64,
    /// Effort bound, `>= 0`.
    pub effort: f64,
    /// Velocity bound, `>= 0`.
    pub velocity: f64,
}

/// Builds a [`Model`] body by body; [`ModelBuilder::build`] validates it.
#[derive(Debug, Clone)]
pub struct ModelBuilder {
    name: String,
    bodies: Vec<Body>,
    frames: Vec<Frame>,
    rotors: Vec<(String, Spin)>,
    ee: Option<String>,
    params: RotorParams,
    home: Option<DVector<f64>>,
    urdf_path: Option<PathBuf>,
}

fn finite_transform(t: &Transform) -> bool {
    t.rot.iter().chain(t.trans.iter()).all(|x| x.is_finite())
}

/// How far a rotation may be from orthonormal: URDF `rpy` values give
/// rotations exact to rounding; a hand-written matrix must be as good.
const ROTATION_TOL: f64 = 1e-9;

/// Checks that `t.rot` is a proper rotation (finite, orthonormal to
/// [`ROTATION_TOL`], determinant +1); `element` names it in the error.
fn check_placement(t: &Transform, element: impl Fn() -> String) -> Result<(), ModelError> {
    if !finite_transform(t) {
        return Err(ModelError::NonFiniteValue {
            element: element(),
            attribute: "origin".into(),
        });
    }
    let error = (t.rot.transpose() * t.rot - nalgebra::Matrix3::identity()).amax();
    let det = t.rot.determinant();
    if error > ROTATION_TOL || (det - 1.0).abs() > ROTATION_TOL {
        return Err(ModelError::NotARotation {
            element: element(),
            error,
            det,
        });
    }
    Ok(())
}

impl RotorParams {
    /// Checks the parameters; on failure names the manifest key and the problem.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        let pos = |key: &'static str, v: f64| -> Result<(), (&'static str, String)> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err((key, format!("must be a positive finite number, got {v}")))
            }
        };
        pos("rotors.thrust_coefficient", self.thrust_coefficient)?;
        pos("rotors.speed_max", self.speed_max)?;
        pos("rotors.time_constant_up", self.time_constant_up)?;
        pos("rotors.time_constant_down", self.time_constant_down)?;
        if !(self.drag_to_thrust.is_finite() && self.drag_to_thrust >= 0.0) {
            return Err((
                "rotors.drag_to_thrust",
                format!("must be a finite number >= 0, got {}", self.drag_to_thrust),
            ));
        }
        if !(self.speed_min.is_finite() && self.speed_min >= 0.0) {
            return Err((
                "rotors.speed_min",
                format!("must be a finite number >= 0, got {}", self.speed_min),
            ));
        }
        if self.speed_min >= self.speed_max {
            return Err((
                "rotors.speed_min",
                format!(
                    "speed_min {} must be smaller than speed_max {}",
                    self.speed_min, self.speed_max
                ),
            ));
        }
        Ok(())
    }
}

impl Default for RotorParams {
    /// The parameters of the bundled hexarotor (see the book's parameter table).
    fn default() -> Self {
        Self {
            thrust_coefficient: 1.3e-3,
            drag_to_thrust: 0.018,
            speed_min: 16.0,
            speed_max: 110.0,
            time_constant_up: 1.0 / 80.0,
            time_constant_down: 1.0 / 40.0,
        }
    }
}

impl ModelBuilder {
    /// Starts a model whose floating base is the link `base_link` with
    /// spatial inertia `base_inertia` (in the base frame, origin at the base
    /// centre of mass per the paper's convention, though any origin works).
    pub fn new(name: &str, base_link: &str, base_inertia: Inertia) -> Self {
        Self {
            name: name.to_owned(),
            bodies: vec![Body {
                link: base_link.to_owned(),
                joint: "floating_base".to_owned(),
                parent_index: crate::model::NO_PARENT,
                kind: JointKind::Revolute,
                axis: Vector3::z(),
                placement: Transform::identity(),
                inertia: base_inertia,
                lower: f64::NEG_INFINITY,
                upper: f64::INFINITY,
                effort: 0.0,
                velocity: 0.0,
                placement_rot_identity: true,
                plane_axis: None,
            }],
            frames: vec![Frame {
                name: base_link.to_owned(),
                body: 0,
                placement: Transform::identity(),
                identity: true,
            }],
            rotors: Vec::new(),
            ee: None,
            params: RotorParams::default(),
            home: None,
            urdf_path: None,
        }
    }

    /// Number of bodies so far.
    pub fn body_count(&self) -> usize {
        self.bodies.len()
    }

    fn check_name(&self, name: &str) -> Result<(), ModelError> {
        if self.frames.iter().any(|f| f.name == name) {
            return Err(ModelError::DuplicateName {
                kind: "frame",
                name: name.to_owned(),
            });
        }
        Ok(())
    }

    /// Adds a moving joint and its child body; returns the new body index.
    pub fn add_joint(&mut self, spec: JointSpec) -> Result<usize, ModelError> {
        if spec.parent >= self.bodies.len() {
            return Err(ModelError::BadIndex {
                what: "parent body",
                index: spec.parent,
            });
        }
        self.check_name(&spec.link)?;
        if self.bodies.iter().any(|b| b.joint == spec.name) {
            return Err(ModelError::DuplicateName {
                kind: "joint",
                name: spec.name,
            });
        }
        let element = || format!("joint `{}`", spec.name);
        check_placement(&spec.placement, element)?;
        if spec.axis.iter().any(|x| !x.is_finite()) {
            return Err(ModelError::NonFiniteValue {
                element: element(),
                attribute: "axis".into(),
            });
        }
        let n = spec.axis.norm();
        if n < 1e-12 {
            return Err(ModelError::InvalidAxis { joint: spec.name });
        }
        if spec.lower.is_nan() || spec.upper.is_nan() {
            return Err(ModelError::NonFiniteValue {
                element: element(),
                attribute: "limit lower/upper".into(),
            });
        }
        if spec.lower > spec.upper {
            return Err(ModelError::InvalidLimit {
                joint: spec.name,
                message: format!("lower {} > upper {}", spec.lower, spec.upper),
            });
        }
        if !(spec.effort.is_finite() && spec.effort >= 0.0) {
            return Err(ModelError::InvalidLimit {
                joint: spec.name,
                message: format!("effort {} must be finite and >= 0", spec.effort),
            });
        }
        if spec.velocity.is_nan() || spec.velocity < 0.0 {
            return Err(ModelError::InvalidLimit {
                joint: spec.name,
                message: format!("velocity {} must be >= 0", spec.velocity),
            });
        }
        let index = self.bodies.len();
        let axis = spec.axis / n;
        let placement_rot_identity = spec.placement.rot == nalgebra::Matrix3::identity();
        let plane_axis = if spec.kind == JointKind::Revolute && placement_rot_identity {
            (0..3).find_map(|k| {
                let others_zero = (0..3).all(|m| m == k || axis[m] == 0.0);
                (others_zero && axis[k].abs() == 1.0).then_some((k, axis[k]))
            })
        } else {
            None
        };
        self.frames.push(Frame {
            name: spec.link.clone(),
            body: index,
            placement: Transform::identity(),
            identity: true,
        });
        self.bodies.push(Body {
            link: spec.link,
            joint: spec.name,
            parent_index: spec.parent,
            kind: spec.kind,
            axis,
            placement: spec.placement,
            inertia: spec.inertia,
            lower: spec.lower,
            upper: spec.upper,
            effort: spec.effort,
            velocity: spec.velocity,
            placement_rot_identity,
            plane_axis,
        });
        Ok(index)
    }

    /// Adds the inertia of a rigidly attached link (already expressed in the body frame).
    pub fn merge_inertia(&mut self, body: usize, inertia: &Inertia) -> Result<(), ModelError> {
        let b = self.bodies.get_mut(body).ok_or(ModelError::BadIndex {
            what: "body",
            index: body,
        })?;
        b.inertia = b.inertia.add(inertia);
        Ok(())
    }

    /// Adds a named frame rigidly attached to `body`; returns its index.
    pub fn add_frame(
        &mut self,
        name: &str,
        body: usize,
        placement: Transform,
    ) -> Result<usize, ModelError> {
        if body >= self.bodies.len() {
            return Err(ModelError::BadIndex {
                what: "body",
                index: body,
            });
        }
        self.check_name(name)?;
        check_placement(&placement, || format!("frame `{name}`"))?;
        self.frames.push(Frame {
            name: name.to_owned(),
            body,
            placement,
            identity: placement == Transform::identity(),
        });
        Ok(self.frames.len() - 1)
    }

    /// Declares the frame `frame` (which must sit on the base) a rotor; its
    /// z axis is the thrust direction. Rotors are numbered in call order.
    pub fn add_rotor(&mut self, frame: &str, spin: Spin) -> Result<(), ModelError> {
        if self.rotors.iter().any(|(n, _)| n == frame) {
            return Err(ModelError::DuplicateName {
                kind: "rotor",
                name: frame.to_owned(),
            });
        }
        self.rotors.push((frame.to_owned(), spin));
        Ok(())
    }

    /// Declares the end-effector frame.
    pub fn end_effector(&mut self, frame: &str) {
        self.ee = Some(frame.to_owned());
    }

    /// Sets the rotor parameters (default: [`RotorParams::default`]).
    pub fn rotor_params(&mut self, params: RotorParams) {
        self.params = params;
    }

    /// Sets the home joint configuration (default: zero, clamped into the limits).
    pub fn home(&mut self, q_a: DVector<f64>) {
        self.home = Some(q_a);
    }

    /// Records the URDF path the model comes from.
    pub fn urdf_path(&mut self, path: PathBuf) {
        self.urdf_path = Some(path);
    }

    /// Validates and builds the model.
    pub fn build(self) -> Result<Model, ModelError> {
        for b in &self.bodies {
            let i = &b.inertia;
            let com = i.com();
            let cc = com * com.transpose() - nalgebra::Matrix3::identity() * com.norm_squared();
            let ic = i.rot + cc * i.mass;
            check_inertia(&b.link, i.mass, &ic)?;
        }
        if let Err((key, message)) = self.params.validate() {
            return Err(ModelError::Manifest {
                path: "<model builder>".into(),
                key: key.into(),
                line: None,
                message,
            });
        }
        let ee_name = self.ee.clone().ok_or(ModelError::MissingLink {
            role: "end-effector",
            link: String::new(),
        })?;
        let ee_frame =
            self.frames
                .iter()
                .position(|f| f.name == ee_name)
                .ok_or(ModelError::MissingLink {
                    role: "end-effector",
                    link: ee_name,
                })?;
        let mut rotors = Vec::with_capacity(self.rotors.len());
        for (name, spin) in &self.rotors {
            let frame = self.frames.iter().position(|f| &f.name == name).ok_or(
                ModelError::MissingLink {
                    role: "rotor",
                    link: name.clone(),
                },
            )?;
            let f = &self.frames[frame];
            if f.body != 0 {
                return Err(ModelError::RotorNotOnBase { link: name.clone() });
            }
            rotors.push(Rotor {
                link: name.clone(),
                frame,
                position: f.placement.trans,
                // A unit vector (the rotation was checked), normalized
                // again so that rounding cannot scale the thrust.
                axis: f.placement.rot.column(2).normalize(),
                spin: *spin,
            });
        }
        if rotors.len() < 6 {
            return Err(ModelError::TooFewRotors {
                count: rotors.len(),
            });
        }
        let allocation = allocation_matrix(&rotors, self.params.drag_to_thrust);
        let sv = allocation.clone().svd(false, false).singular_values;
        let smax = sv.max();
        let rank = sv.iter().filter(|&&s| s > 1e-9 * smax.max(1.0)).count();
        if rank < 6 {
            return Err(ModelError::RankDeficientAllocation { rank });
        }
        let n_a = self.bodies.len() - 1;
        let n_p = rotors.len();
        let joints = &self.bodies[1..];
        let mut input_lower = DVector::zeros(n_p + n_a);
        let mut input_upper = DVector::zeros(n_p + n_a);
        for i in 0..n_p {
            input_lower[i] = self.params.thrust_min();
            input_upper[i] = self.params.thrust_max();
        }
        for (k, b) in joints.iter().enumerate() {
            input_lower[n_p + k] = -b.effort;
            input_upper[n_p + k] = b.effort;
        }
        let limits = Limits {
            input_lower,
            input_upper,
            joint_lower: DVector::from_iterator(n_a, joints.iter().map(|b| b.lower)),
            joint_upper: DVector::from_iterator(n_a, joints.iter().map(|b| b.upper)),
            joint_velocity: DVector::from_iterator(
                n_a,
                joints.iter().map(|b| {
                    if b.velocity > 0.0 {
                        b.velocity
                    } else {
                        f64::INFINITY
                    }
                }),
            ),
        };
        let home = match self.home {
            Some(h) => {
                if h.len() != n_a {
                    return Err(ModelError::Dimension {
                        what: "home configuration",
                        expected: n_a,
                        got: h.len(),
                    });
                }
                for (b, &value) in joints.iter().zip(h.iter()) {
                    if !(b.lower <= value && value <= b.upper) {
                        return Err(ModelError::HomeOutsideLimits {
                            joint: b.joint.clone(),
                            value,
                            lower: b.lower,
                            upper: b.upper,
                        });
                    }
                }
                h
            }
            None => {
                DVector::from_iterator(n_a, joints.iter().map(|b| 0.0_f64.clamp(b.lower, b.upper)))
            }
        };
        let total_mass = self.bodies.iter().map(|b| b.inertia.mass).sum();
        Ok(Model {
            name: self.name,
            bodies: self.bodies,
            frames: self.frames,
            rotors,
            ee_frame,
            rotor_params: self.params,
            limits,
            allocation,
            home,
            urdf_path: self.urdf_path,
            total_mass,
        })
    }
}

/// `G_w` of eq. (4): column `i` is `(z_i, r_i x z_i - s_i c_d z_i)` with `z_i`
/// the thrust axis, `r_i` the rotor position (base frame) and `s_i = +1`
/// for a counter-clockwise propeller (its drag reaction torque on the body
/// is along `-z_i`).
pub(crate) fn allocation_matrix(rotors: &[Rotor], drag_to_thrust: f64) -> DMatrix<f64> {
    let mut g = DMatrix::zeros(6, rotors.len());
    for (i, r) in rotors.iter().enumerate() {
        let torque = r.position.cross(&r.axis) - r.axis * (r.spin.sign() * drag_to_thrust);
        for k in 0..3 {
            g[(k, i)] = r.axis[k];
            g[(3 + k, i)] = torque[k];
        }
    }
    g
}
