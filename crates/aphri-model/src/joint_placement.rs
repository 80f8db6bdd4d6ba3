//! [`JointPlacement`]: the placement of a body in its parent at the current
//! joint position, with a fast path for the common revolute joint about a
//! coordinate axis of an unrotated joint frame (a rotation in one
//! coordinate plane costs a third of a general 3x3 product).

use nalgebra::{Matrix3, Vector3};

use crate::spatial::{
    ArticulatedInertia, Force, Inertia, Motion, Transform, rotate_symmetric, shift_articulated,
    shift_inertia,
};

/// Rotation by an angle about coordinate axis `k`: it mixes coordinates
/// `i = k+1` and `j = k+2` (mod 3) as `[[c, -s], [s, c]]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PlaneRotation {
    k: usize,
    c: f64,
    s: f64,
}

/// Dispatches on the axis to a body with compile-time indices `I`, `J`
/// (so the compiler emits straight-line code without bounds checks).
macro_rules! by_axis {
    ($self:ident, $f:ident ( $($arg:expr),* )) => {
        match $self.k {
            0 => $f::<1, 2>($self.c, $self.s, $($arg),*),
            1 => $f::<2, 0>($self.c, $self.s, $($arg),*),
            _ => $f::<0, 1>($self.c, $self.s, $($arg),*),
        }
    };
}

#[inline(always)]
fn mul_ij<const I: usize, const J: usize>(c: f64, s: f64, v: &Vector3<f64>) -> Vector3<f64> {
    let (a, b) = (v[I], v[J]);
    let mut o = *v;
    o[I] = c * a - s * b;
    o[J] = s * a + c * b;
    o
}

#[inline(always)]
fn tr_mul_ij<const I: usize, const J: usize>(c: f64, s: f64, v: &Vector3<f64>) -> Vector3<f64> {
    mul_ij::<I, J>(c, -s, v)
}

/// `R m R^T`.
#[inline(always)]
fn conj_ij<const I: usize, const J: usize>(c: f64, s: f64, m: &Matrix3<f64>) -> Matrix3<f64> {
    let mut n = *m;
    for col in 0..3 {
        let (a, b) = (m[(I, col)], m[(J, col)]);
        n[(I, col)] = c * a - s * b;
        n[(J, col)] = s * a + c * b;
    }
    let mut o = n;
    for row in 0..3 {
        let (a, b) = (n[(row, I)], n[(row, J)]);
        o[(row, I)] = c * a - s * b;
        o[(row, J)] = s * a + c * b;
    }
    o
}

/// `w R`.
#[inline(always)]
fn right_of_ij<const I: usize, const J: usize>(c: f64, s: f64, w: &Matrix3<f64>) -> Matrix3<f64> {
    let mut o = *w;
    for row in 0..3 {
        let (a, b) = (w[(row, I)], w[(row, J)]);
        o[(row, I)] = c * a + s * b;
        o[(row, J)] = c * b - s * a;
    }
    o
}

impl PlaneRotation {
    /// Rotation by `angle` about coordinate axis `k` (0, 1, 2).
    #[inline]
    pub(crate) fn new(k: usize, angle: f64) -> Self {
        let (s, c) = angle.sin_cos();
        Self { k, c, s }
    }

    /// `R v`.
    #[inline]
    fn mul(&self, v: &Vector3<f64>) -> Vector3<f64> {
        by_axis!(self, mul_ij(v))
    }

    /// `R^T v`.
    #[inline]
    fn tr_mul(&self, v: &Vector3<f64>) -> Vector3<f64> {
        by_axis!(self, tr_mul_ij(v))
    }

    /// `R m R^T`.
    #[inline]
    fn conj(&self, m: &Matrix3<f64>) -> Matrix3<f64> {
        by_axis!(self, conj_ij(m))
    }

    /// `w R`.
    #[inline]
    fn right_of(&self, w: &Matrix3<f64>) -> Matrix3<f64> {
        by_axis!(self, right_of_ij(w))
    }

    /// As a matrix.
    #[cfg(test)]
    pub(crate) fn matrix(&self) -> Matrix3<f64> {
        self.right_of(&Matrix3::identity())
    }
}

/// Rotation part of a [`JointPlacement`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Rotation {
    /// Any rotation.
    General(Matrix3<f64>),
    /// A rotation about a coordinate axis.
    Plane(PlaneRotation),
}

/// Placement of a body in its parent body (`x_parent = R x_body + p`), with
/// the same spatial operations as [`Transform`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct JointPlacement {
    pub(crate) rot: Rotation,
    pub(crate) trans: Vector3<f64>,
}

impl Default for JointPlacement {
    fn default() -> Self {
        Self {
            rot: Rotation::General(Matrix3::identity()),
            trans: Vector3::zeros(),
        }
    }
}

impl JointPlacement {
    #[inline]
    fn r_mul(&self, v: &Vector3<f64>) -> Vector3<f64> {
        match &self.rot {
            Rotation::General(r) => r * v,
            Rotation::Plane(p) => p.mul(v),
        }
    }

    /// `R^T v`.
    #[inline]
    pub(crate) fn r_tr_mul(&self, v: &Vector3<f64>) -> Vector3<f64> {
        match &self.rot {
            Rotation::General(r) => r.tr_mul(v),
            Rotation::Plane(p) => p.tr_mul(v),
        }
    }

    #[inline]
    fn r_conj(&self, m: &Matrix3<f64>) -> Matrix3<f64> {
        match &self.rot {
            Rotation::General(r) => r * m * r.transpose(),
            Rotation::Plane(p) => p.conj(m),
        }
    }

    /// `R m R^T` for a symmetric `m`.
    #[inline]
    fn r_conj_sym(&self, m: &Matrix3<f64>) -> Matrix3<f64> {
        match &self.rot {
            Rotation::General(r) => rotate_symmetric(r, m),
            Rotation::Plane(p) => p.conj(m),
        }
    }

    /// The placement of the body in the world given its parent's.
    #[inline]
    pub(crate) fn placed_under(&self, parent: &Transform) -> Transform {
        let rot = match &self.rot {
            Rotation::General(r) => parent.rot * r,
            Rotation::Plane(p) => p.right_of(&parent.rot),
        };
        Transform {
            rot,
            trans: parent.rot * self.trans + parent.trans,
        }
    }

    /// As a general placement.
    #[cfg(test)]
    pub(crate) fn as_transform(&self) -> Transform {
        let rot = match &self.rot {
            Rotation::General(r) => *r,
            Rotation::Plane(p) => p.matrix(),
        };
        Transform::new(rot, self.trans)
    }

    /// Motion in parent coordinates to body coordinates.
    #[inline]
    pub(crate) fn inv_act_motion(&self, m: &Motion) -> Motion {
        Motion {
            lin: self.r_tr_mul(&(m.lin - self.trans.cross(&m.ang))),
            ang: self.r_tr_mul(&m.ang),
        }
    }

    /// Force in body coordinates to parent coordinates.
    #[inline]
    pub(crate) fn act_force(&self, f: &Force) -> Force {
        let lin = self.r_mul(&f.lin);
        Force {
            lin,
            ang: self.r_mul(&f.ang) + self.trans.cross(&lin),
        }
    }

    /// Rigid inertia in body coordinates to parent coordinates.
    #[inline]
    pub(crate) fn act_inertia(&self, i: &Inertia) -> Inertia {
        shift_inertia(
            i.mass,
            &self.r_mul(&i.h),
            &self.r_conj_sym(&i.rot),
            &self.trans,
        )
    }

    /// Articulated inertia in body coordinates to parent coordinates.
    #[inline]
    pub(crate) fn act_articulated(&self, ai: &ArticulatedInertia) -> ArticulatedInertia {
        shift_articulated(
            &self.r_conj_sym(&ai.a),
            &self.r_conj(&ai.b),
            &self.r_conj_sym(&ai.d),
            &self.trans,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spatial::axis_angle;

    fn inertia() -> Inertia {
        Inertia::from_com(
            0.7,
            Vector3::new(0.1, -0.05, 0.2),
            Matrix3::new(0.02, 0.001, 0.003, 0.001, 0.03, -0.002, 0.003, -0.002, 0.04),
        )
    }

    #[test]
    fn plane_rotation_matches_general_path() {
        let p = Vector3::new(0.1, -0.3, 0.25);
        for k in 0..3 {
            let angle = 0.83;
            let fast = JointPlacement {
                rot: Rotation::Plane(PlaneRotation::new(k, angle)),
                trans: p,
            };
            let r = axis_angle(&Vector3::ith(k, 1.0), angle);
            assert!((fast.as_transform().rot - r).norm() < 1e-15);
            let slow = JointPlacement {
                rot: Rotation::General(r),
                trans: p,
            };
            let t = Transform::new(r, p);
            let m = Motion::new(Vector3::new(1.0, -2.0, 0.5), Vector3::new(0.3, 0.2, -0.9));
            let f = Force::new(Vector3::new(-1.0, 0.4, 2.0), Vector3::new(0.1, -0.6, 0.2));
            assert!(
                (fast.inv_act_motion(&m).to_vector() - t.inv_act_motion(&m).to_vector()).norm()
                    < 1e-14
            );
            assert!((fast.act_force(&f).to_vector() - t.act_force(&f).to_vector()).norm() < 1e-14);
            assert!(
                (fast.act_inertia(&inertia()).to_matrix() - t.act_inertia(&inertia()).to_matrix())
                    .norm()
                    < 1e-14
            );
            let ai = inertia().to_articulated();
            assert!(
                (fast.act_articulated(&ai).to_matrix() - t.act_articulated(&ai).to_matrix()).norm()
                    < 1e-14
            );
            assert!(
                (slow.act_articulated(&ai).to_matrix() - t.act_articulated(&ai).to_matrix()).norm()
                    < 1e-14
            );
            let parent = Transform::new(
                axis_angle(&Vector3::new(0.6, 0.0, 0.8), 1.1),
                Vector3::new(1.0, 2.0, 3.0),
            );
            let world = fast.placed_under(&parent);
            let expected = parent.compose(&t);
            assert!(
                (world.rot - expected.rot).norm() < 1e-14
                    && (world.trans - expected.trans).norm() < 1e-14
            );
        }
    }
}
