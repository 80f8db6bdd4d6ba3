//! Spatial (6D) algebra in body coordinates, ordered (linear, angular).
//!
//! A [`Motion`] is a twist `(v, omega)` where `v` is the velocity of the
//! frame origin; a [`Force`] is a wrench `(f, n)` with `n` the moment about
//! the frame origin. A [`Transform`] is the placement of a child frame in a
//! parent frame. [`Inertia`] is a rigid-body spatial inertia and
//! [`ArticulatedInertia`] a general symmetric 6x6 inertia stored in 3x3
//! blocks (Featherstone, *Rigid Body Dynamics Algorithms*, ch. 2).

use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

/// The skew-symmetric matrix `[a]x` with `[a]x b = a x b`.
#[inline]
pub fn skew(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

/// Rotation by `angle` about the unit `axis` (Rodrigues' formula,
/// `c I + s [a]x + (1 - c) a a^T`, written out entry by entry).
#[inline]
pub fn axis_angle(axis: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    let t = 1.0 - c;
    let (x, y, z) = (axis.x, axis.y, axis.z);
    let (tx, ty, tz) = (t * x, t * y, t * z);
    let (sx, sy, sz) = (s * x, s * y, s * z);
    Matrix3::new(
        tx * x + c,
        tx * y - sz,
        tx * z + sy,
        tx * y + sz,
        ty * y + c,
        ty * z - sx,
        tx * z - sy,
        ty * z + sx,
        tz * z + c,
    )
}

/// A spatial motion vector (twist or spatial acceleration).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Motion {
    /// Linear part: velocity of the frame origin.
    pub lin: Vector3<f64>,
    /// Angular part.
    pub ang: Vector3<f64>,
}

/// A spatial force vector (wrench about the frame origin).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Force {
    /// Force.
    pub lin: Vector3<f64>,
    /// Moment about the frame origin.
    pub ang: Vector3<f64>,
}

impl Motion {
    /// The zero motion.
    pub fn zero() -> Self {
        Self::default()
    }

    /// Builds a motion from its parts.
    pub fn new(lin: Vector3<f64>, ang: Vector3<f64>) -> Self {
        Self { lin, ang }
    }

    /// The motion cross product `self x m` (acting on motions).
    #[inline]
    pub fn cross_motion(&self, m: &Motion) -> Motion {
        Motion {
            lin: self.ang.cross(&m.lin) + self.lin.cross(&m.ang),
            ang: self.ang.cross(&m.ang),
        }
    }

    /// The force cross product `self x* f` (acting on forces).
    #[inline]
    pub fn cross_force(&self, f: &Force) -> Force {
        Force {
            lin: self.ang.cross(&f.lin),
            ang: self.ang.cross(&f.ang) + self.lin.cross(&f.lin),
        }
    }

    /// Pairing `<f, m>` (power).
    #[inline]
    pub fn dot(&self, f: &Force) -> f64 {
        self.lin.dot(&f.lin) + self.ang.dot(&f.ang)
    }

    /// As a 6-vector (linear, angular).
    pub fn to_vector(&self) -> Vector6<f64> {
        Vector6::new(
            self.lin.x, self.lin.y, self.lin.z, self.ang.x, self.ang.y, self.ang.z,
        )
    }
}

impl std::ops::Add for Motion {
    type Output = Motion;
    #[inline]
    fn add(self, o: Motion) -> Motion {
        Motion {
            lin: self.lin + o.lin,
            ang: self.ang + o.ang,
        }
    }
}

impl Force {
    /// The zero force.
    pub fn zero() -> Self {
        Self::default()
    }

    /// Builds a force from its parts.
    pub fn new(lin: Vector3<f64>, ang: Vector3<f64>) -> Self {
        Self { lin, ang }
    }

    /// As a 6-vector (force, moment).
    pub fn to_vector(&self) -> Vector6<f64> {
        Vector6::new(
            self.lin.x, self.lin.y, self.lin.z, self.ang.x, self.ang.y, self.ang.z,
        )
    }
}

impl std::ops::Add for Force {
    type Output = Force;
    #[inline]
    fn add(self, o: Force) -> Force {
        Force {
            lin: self.lin + o.lin,
            ang: self.ang + o.ang,
        }
    }
}

impl std::ops::Sub for Force {
    type Output = Force;
    #[inline]
    fn sub(self, o: Force) -> Force {
        Force {
            lin: self.lin - o.lin,
            ang: self.ang - o.ang,
        }
    }
}

impl std::ops::AddAssign for Force {
    #[inline]
    fn add_assign(&mut self, o: Force) {
        self.lin += o.lin;
        self.ang += o.ang;
    }
}

/// Placement of a child frame in a parent frame: `x_parent = rot * x_child + trans`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transform {
    /// Rotation, child to parent.
    pub rot: Matrix3<f64>,
    /// Origin of the child frame in parent coordinates.
    pub trans: Vector3<f64>,
}

impl Default for Transform {
    fn default() -> Self {
        Self::identity()
    }
}

impl Transform {
    /// The identity placement.
    pub fn identity() -> Self {
        Self {
            rot: Matrix3::identity(),
            trans: Vector3::zeros(),
        }
    }

    /// Builds a placement from rotation and translation.
    pub fn new(rot: Matrix3<f64>, trans: Vector3<f64>) -> Self {
        Self { rot, trans }
    }

    /// Composition `self * other` (placement of `other`'s child in `self`'s parent).
    #[inline]
    pub fn compose(&self, other: &Transform) -> Transform {
        Transform {
            rot: self.rot * other.rot,
            trans: self.rot * other.trans + self.trans,
        }
    }

    /// The inverse placement.
    pub fn inverse(&self) -> Transform {
        let rt = self.rot.transpose();
        Transform {
            rot: rt,
            trans: -(rt * self.trans),
        }
    }

    /// Maps a point from child to parent coordinates.
    #[inline]
    pub fn act_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rot * p + self.trans
    }

    /// Motion in child coordinates to parent coordinates.
    #[inline]
    pub fn act_motion(&self, m: &Motion) -> Motion {
        let ang = self.rot * m.ang;
        Motion {
            lin: self.rot * m.lin + self.trans.cross(&ang),
            ang,
        }
    }

    /// Motion in parent coordinates to child coordinates.
    #[inline]
    pub fn inv_act_motion(&self, m: &Motion) -> Motion {
        Motion {
            lin: self.rot.tr_mul(&(m.lin - self.trans.cross(&m.ang))),
            ang: self.rot.tr_mul(&m.ang),
        }
    }

    /// Force in child coordinates to parent coordinates.
    #[inline]
    pub fn act_force(&self, f: &Force) -> Force {
        let lin = self.rot * f.lin;
        Force {
            lin,
            ang: self.rot * f.ang + self.trans.cross(&lin),
        }
    }

    /// Force in parent coordinates to child coordinates.
    #[inline]
    pub fn inv_act_force(&self, f: &Force) -> Force {
        Force {
            lin: self.rot.tr_mul(&f.lin),
            ang: self.rot.tr_mul(&(f.ang - self.trans.cross(&f.lin))),
        }
    }

    /// A rigid inertia in child coordinates expressed in parent coordinates.
    #[inline]
    pub fn act_inertia(&self, i: &Inertia) -> Inertia {
        shift_inertia(
            i.mass,
            &(self.rot * i.h),
            &rotate_symmetric(&self.rot, &i.rot),
            &self.trans,
        )
    }

    /// An articulated inertia in child coordinates expressed in parent coordinates
    /// (`X* I X^-1`): rotate the blocks, then shift the reference point by
    /// `p` with `B' = B - A [p]x` and `D' = D + [p]x B - B^T [p]x - [p]x A [p]x`,
    /// using the symmetry of `A` and `D` and the sparsity of `[p]x`.
    #[inline]
    pub fn act_articulated(&self, ai: &ArticulatedInertia) -> ArticulatedInertia {
        let r = &self.rot;
        shift_articulated(
            &rotate_symmetric(r, &ai.a),
            &(r * ai.b * r.transpose()),
            &rotate_symmetric(r, &ai.d),
            &self.trans,
        )
    }
}

/// A rigid inertia already rotated into the parent axes (`rh = R h`,
/// `rir = R I_o R^T`) moved to the parent origin, `p` being the child origin:
/// `I_o' = rir - ([Rh]x[p]x + [p]x[Rh]x) - m [p]x[p]x`, `h' = Rh + m p`.
#[inline]
pub(crate) fn shift_inertia(
    mass: f64,
    rh: &Vector3<f64>,
    rir: &Matrix3<f64>,
    p: &Vector3<f64>,
) -> Inertia {
    // [a]x[b]x + [b]x[a]x = a b^T + b a^T - 2 (a.b) I
    let cross_sym =
        rh * p.transpose() + p * rh.transpose() - Matrix3::identity() * (2.0 * rh.dot(p));
    let pp = p * p.transpose() - Matrix3::identity() * p.norm_squared();
    Inertia {
        mass,
        h: rh + p * mass,
        rot: rir - cross_sym - pp * mass,
    }
}

/// An articulated inertia with blocks already rotated into the parent axes,
/// moved to the parent origin: `B' = B - A [p]x`,
/// `D' = D + [p]x B - B^T [p]x - [p]x A [p]x` (symmetry of `A`, `D` and the
/// sparsity of `[p]x` used).
#[inline]
pub(crate) fn shift_articulated(
    a: &Matrix3<f64>,
    b: &Matrix3<f64>,
    d: &Matrix3<f64>,
    p: &Vector3<f64>,
) -> ArticulatedInertia {
    let ap = mul_skew_right(a, p);
    let pb = mul_skew_left(p, b);
    let pap = mul_skew_left(p, &ap);
    let mut d2 = Matrix3::zeros();
    for i in 0..3 {
        for j in i..3 {
            let v = d[(i, j)] + pb[(i, j)] + pb[(j, i)] - pap[(i, j)];
            d2[(i, j)] = v;
            d2[(j, i)] = v;
        }
    }
    ArticulatedInertia {
        a: *a,
        b: b - ap,
        d: d2,
    }
}

/// `r s r^T` for a symmetric `s` (upper triangle computed, then mirrored).
#[inline]
pub(crate) fn rotate_symmetric(r: &Matrix3<f64>, s: &Matrix3<f64>) -> Matrix3<f64> {
    let m = r * s;
    let mut out = Matrix3::zeros();
    for i in 0..3 {
        for j in i..3 {
            let v = m[(i, 0)] * r[(j, 0)] + m[(i, 1)] * r[(j, 1)] + m[(i, 2)] * r[(j, 2)];
            out[(i, j)] = v;
            out[(j, i)] = v;
        }
    }
    out
}

/// `m [p]x`: column `j` of `[p]x` is `p x e_j`, so each column of the
/// product combines two columns of `m`.
#[inline]
fn mul_skew_right(m: &Matrix3<f64>, p: &Vector3<f64>) -> Matrix3<f64> {
    let (c0, c1, c2) = (m.column(0), m.column(1), m.column(2));
    Matrix3::from_columns(&[
        c1 * p.z - c2 * p.y,
        c2 * p.x - c0 * p.z,
        c0 * p.y - c1 * p.x,
    ])
}

/// `[p]x m`: column `j` is `p x m_j`.
#[inline]
fn mul_skew_left(p: &Vector3<f64>, m: &Matrix3<f64>) -> Matrix3<f64> {
    let c0: Vector3<f64> = m.column(0).into();
    let c1: Vector3<f64> = m.column(1).into();
    let c2: Vector3<f64> = m.column(2).into();
    Matrix3::from_columns(&[p.cross(&c0), p.cross(&c1), p.cross(&c2)])
}

/// Rigid-body spatial inertia about a frame origin: mass `m`, first moment
/// `h = m c` (c the centre of mass) and rotational inertia `rot` about the origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertia {
    /// Mass, kg.
    pub mass: f64,
    /// First moment `m c`, kg m.
    pub h: Vector3<f64>,
    /// Rotational inertia about the frame origin, kg m^2.
    pub rot: Matrix3<f64>,
}

impl Default for Inertia {
    fn default() -> Self {
        Self::zero()
    }
}

impl Inertia {
    /// The inertia of nothing.
    pub fn zero() -> Self {
        Self {
            mass: 0.0,
            h: Vector3::zeros(),
            rot: Matrix3::zeros(),
        }
    }

    /// From mass, centre of mass and rotational inertia about the centre of mass.
    pub fn from_com(mass: f64, com: Vector3<f64>, inertia_com: Matrix3<f64>) -> Self {
        let cc = com * com.transpose() - Matrix3::identity() * com.norm_squared();
        Self {
            mass,
            h: com * mass,
            rot: inertia_com - cc * mass,
        }
    }

    /// Centre of mass (origin if massless).
    pub fn com(&self) -> Vector3<f64> {
        if self.mass > 0.0 {
            self.h / self.mass
        } else {
            Vector3::zeros()
        }
    }

    /// `I v`: the momentum of a body moving with twist `v`.
    #[inline]
    pub fn mul_motion(&self, v: &Motion) -> Force {
        Force {
            lin: v.lin * self.mass - self.h.cross(&v.ang),
            ang: self.rot * v.ang + self.h.cross(&v.lin),
        }
    }

    /// Sum of two inertias in the same frame.
    #[inline]
    pub fn add(&self, o: &Inertia) -> Inertia {
        Inertia {
            mass: self.mass + o.mass,
            h: self.h + o.h,
            rot: self.rot + o.rot,
        }
    }

    /// As an articulated (general 6x6) inertia.
    #[inline]
    pub fn to_articulated(&self) -> ArticulatedInertia {
        ArticulatedInertia {
            a: Matrix3::identity() * self.mass,
            b: -skew(&self.h),
            d: self.rot,
        }
    }

    /// As a 6x6 matrix (linear, angular).
    pub fn to_matrix(&self) -> Matrix6<f64> {
        self.to_articulated().to_matrix()
    }
}

/// Symmetric 6x6 inertia `[[a, b], [b^T, d]]` acting as `f = a v + b w`,
/// `n = b^T v + d w` on a motion `(v, w)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArticulatedInertia {
    /// Linear-linear block (symmetric).
    pub a: Matrix3<f64>,
    /// Linear-angular block.
    pub b: Matrix3<f64>,
    /// Angular-angular block (symmetric).
    pub d: Matrix3<f64>,
}

impl Default for ArticulatedInertia {
    fn default() -> Self {
        Self {
            a: Matrix3::zeros(),
            b: Matrix3::zeros(),
            d: Matrix3::zeros(),
        }
    }
}

impl ArticulatedInertia {
    /// `I m`.
    #[inline]
    pub fn mul_motion(&self, m: &Motion) -> Force {
        Force {
            lin: self.a * m.lin + self.b * m.ang,
            ang: self.b.tr_mul(&m.lin) + self.d * m.ang,
        }
    }

    /// `self - u u^T / d` for a force-like column `u`.
    #[inline]
    pub fn sub_rank_one(&mut self, u: &Force, inv_d: f64) {
        let ul = u.lin * inv_d;
        self.a -= ul * u.lin.transpose();
        self.b -= ul * u.ang.transpose();
        self.d -= u.ang * (u.ang.transpose() * inv_d);
    }

    /// `self += o`.
    #[inline]
    pub fn add_assign(&mut self, o: &ArticulatedInertia) {
        self.a += o.a;
        self.b += o.b;
        self.d += o.d;
    }

    /// As a 6x6 matrix.
    pub fn to_matrix(&self) -> Matrix6<f64> {
        let mut m = Matrix6::zeros();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.a);
        m.fixed_view_mut::<3, 3>(0, 3).copy_from(&self.b);
        m.fixed_view_mut::<3, 3>(3, 0)
            .copy_from(&self.b.transpose());
        m.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.d);
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample_transform() -> Transform {
        let axis = Vector3::new(0.3, -0.5, 0.8).normalize();
        Transform::new(axis_angle(&axis, 0.7), Vector3::new(0.1, -0.2, 0.3))
    }

    fn sample_inertia() -> Inertia {
        Inertia::from_com(
            1.3,
            Vector3::new(0.05, 0.02, -0.1),
            Matrix3::new(0.02, 0.001, 0.0, 0.001, 0.03, 0.002, 0.0, 0.002, 0.04),
        )
    }

    fn motion_matrix(x: &Transform) -> Matrix6<f64> {
        // Parent-to-child motion transform as a matrix.
        let mut m = Matrix6::zeros();
        for k in 0..6 {
            let mut e = Vector6::zeros();
            e[k] = 1.0;
            let v = Motion::new(e.fixed_rows::<3>(0).into(), e.fixed_rows::<3>(3).into());
            m.set_column(k, &x.inv_act_motion(&v).to_vector());
        }
        m
    }

    #[test]
    fn inertia_transform_matches_matrix_form() {
        let x = sample_transform();
        let i = sample_inertia();
        let xm = motion_matrix(&x); // parent -> child motions
        let expected = xm.transpose() * i.to_matrix() * xm;
        let got = x.act_inertia(&i).to_matrix();
        assert!((expected - got).norm() < 1e-12);
        let got_art = x.act_articulated(&i.to_articulated()).to_matrix();
        assert!((expected - got_art).norm() < 1e-12);
    }

    #[test]
    fn transforms_preserve_power() {
        let x = sample_transform();
        let m = Motion::new(Vector3::new(1.0, 2.0, 3.0), Vector3::new(-0.5, 0.4, 0.1));
        let f = Force::new(Vector3::new(0.3, -1.0, 2.0), Vector3::new(0.2, 0.1, -0.7));
        let p_child = m.dot(&f);
        let p_parent = x.act_motion(&m).dot(&x.act_force(&f));
        assert!((p_child - p_parent).abs() < 1e-12);
        let back = x.inv_act_motion(&x.act_motion(&m));
        assert!((back.to_vector() - m.to_vector()).norm() < 1e-12);
        let backf = x.inv_act_force(&x.act_force(&f));
        assert!((backf.to_vector() - f.to_vector()).norm() < 1e-12);
    }

    #[test]
    fn inertia_product_matches_matrix() {
        let i = sample_inertia();
        let m = Motion::new(Vector3::new(1.0, 2.0, 3.0), Vector3::new(-0.5, 0.4, 0.1));
        let a = i.mul_motion(&m).to_vector();
        let b = i.to_matrix() * m.to_vector();
        assert!((a - b).norm() < 1e-12);
        let c = i.to_articulated().mul_motion(&m).to_vector();
        assert!((a - c).norm() < 1e-12);
    }
}
