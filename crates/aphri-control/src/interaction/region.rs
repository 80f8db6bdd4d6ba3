//! Interaction regions (Section III-B.2): signed distance of a point to the
//! region boundary (negative inside), nearest boundary point, outward normal.
//!
//! Built-ins: [`Sphere`], [`Cuboid`] (axis-aligned or rotated box), vertical
//! [`Cylinder`] of finite height and [`Ellipsoid`] (exact nearest point). All
//! are convex, so outside the region the nearest point and the normal are
//! continuous. A user's own shape implements [`Region`] and is handed to the
//! supervisor as a `Box<dyn Region + Send + Sync>`.

use nalgebra::{Rotation3, Vector3};
use serde::{Deserialize, Serialize};

use crate::config_error::{ConfigError, check_each, check_finite, check_positive};
use crate::so3;

/// Where a point is with respect to a region's boundary.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Projection {
    /// Euclidean distance to the boundary, negative inside, m.
    pub signed_distance: f64,
    /// A nearest point of the boundary (world frame).
    pub nearest: Vector3<f64>,
    /// Unit outward normal of the boundary at `nearest`; where the distance is
    /// differentiable it is its gradient, and
    /// `point = nearest + signed_distance * normal`.
    pub normal: Vector3<f64>,
}

/// A closed region of space around the human co-worker.
///
/// Contract for implementors: `signed_distance` is the true Euclidean
/// distance to the boundary (negative inside), `nearest` lies on the
/// boundary, `normal` is a unit outward normal there with
/// `point = nearest + signed_distance * normal`, and where several boundary
/// points are nearest (the centre, medial points) one is chosen
/// deterministically. `project` must not allocate.
///
/// ```
/// use aphri_control::interaction::region::{Projection, Region};
/// use nalgebra::Vector3;
///
/// /// The half-space below the plane z = h.
/// struct Ceiling { h: f64 }
///
/// impl Region for Ceiling {
///     fn project(&self, p: &Vector3<f64>) -> Projection {
///         Projection {
///             signed_distance: p.z - self.h,
///             nearest: Vector3::new(p.x, p.y, self.h),
///             normal: Vector3::z(),
///         }
///     }
/// }
///
/// let ceiling = Ceiling { h: 2.0 };
/// assert_eq!(ceiling.signed_distance(&Vector3::new(1.0, 0.0, 2.5)), 0.5);
/// assert!(ceiling.contains(&Vector3::zeros()));
/// ```
pub trait Region {
    /// Signed distance, nearest boundary point and outward normal of `point`.
    fn project(&self, point: &Vector3<f64>) -> Projection;

    /// Signed distance to the boundary, negative inside.
    fn signed_distance(&self, point: &Vector3<f64>) -> f64 {
        self.project(point).signed_distance
    }

    /// True when `point` is inside or on the boundary.
    fn contains(&self, point: &Vector3<f64>) -> bool {
        self.signed_distance(point) <= 0.0
    }
}

/// A ball.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sphere {
    center: Vector3<f64>,
    radius: f64,
}

impl Sphere {
    /// A sphere; the radius must be positive (key path `region.radius`).
    pub fn new(center: Vector3<f64>, radius: f64) -> Result<Self, ConfigError> {
        Self::new_at(center, radius, "region")
    }

    fn new_at(center: Vector3<f64>, radius: f64, path: &str) -> Result<Self, ConfigError> {
        check_vector(&format!("{path}.center"), &center)?;
        check_positive(&format!("{path}.radius"), radius)?;
        Ok(Self { center, radius })
    }

    /// Centre, m.
    pub fn center(&self) -> &Vector3<f64> {
        &self.center
    }

    /// Radius, m.
    pub fn radius(&self) -> f64 {
        self.radius
    }
}

impl Region for Sphere {
    /// At the centre every boundary point is nearest: `+z` is chosen.
    fn project(&self, point: &Vector3<f64>) -> Projection {
        let r = point - self.center;
        let n = r.norm();
        let normal = if n > 0.0 { r / n } else { Vector3::z() };
        Projection {
            signed_distance: n - self.radius,
            nearest: self.center + normal * self.radius,
            normal,
        }
    }
}

/// A box with half extents `h` along its own axes, rotated by `rotation`
/// (box to world) about its centre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cuboid {
    center: Vector3<f64>,
    half_extents: Vector3<f64>,
    rotation: Rotation3<f64>,
}

impl Cuboid {
    /// A rotated box; half extents must be positive (`region.half_extents[i]`).
    pub fn new(
        center: Vector3<f64>,
        half_extents: Vector3<f64>,
        rotation: Rotation3<f64>,
    ) -> Result<Self, ConfigError> {
        Self::new_at(center, half_extents, rotation, "region")
    }

    /// An axis-aligned box.
    pub fn axis_aligned(
        center: Vector3<f64>,
        half_extents: Vector3<f64>,
    ) -> Result<Self, ConfigError> {
        Self::new(center, half_extents, Rotation3::identity())
    }

    fn new_at(
        center: Vector3<f64>,
        half_extents: Vector3<f64>,
        rotation: Rotation3<f64>,
        path: &str,
    ) -> Result<Self, ConfigError> {
        check_vector(&format!("{path}.center"), &center)?;
        check_each(
            &format!("{path}.half_extents"),
            half_extents.as_slice(),
            check_positive,
        )?;
        check_rotation(&format!("{path}.rotation"), &rotation)?;
        Ok(Self {
            center,
            half_extents,
            rotation,
        })
    }

    /// Centre, m.
    pub fn center(&self) -> &Vector3<f64> {
        &self.center
    }

    /// Half extents along the box axes, m.
    pub fn half_extents(&self) -> &Vector3<f64> {
        &self.half_extents
    }

    /// Box-to-world rotation.
    pub fn rotation(&self) -> &Rotation3<f64> {
        &self.rotation
    }
}

impl Region for Cuboid {
    /// Inside, the nearest face wins (ties: lowest axis, then the `+` face);
    /// outside, the nearest point is the clamped point, and the normal at an
    /// edge or corner is the direction from it to the point.
    fn project(&self, point: &Vector3<f64>) -> Projection {
        let q = self
            .rotation
            .inverse_transform_vector(&(point - self.center));
        let h = &self.half_extents;
        let clamped = Vector3::new(
            q.x.clamp(-h.x, h.x),
            q.y.clamp(-h.y, h.y),
            q.z.clamp(-h.z, h.z),
        );
        let diff = q - clamped;
        let d = diff.norm();
        let (signed_distance, nearest, normal) = if d > 0.0 {
            (d, clamped, diff / d)
        } else {
            let gaps = Vector3::new(h.x - q.x.abs(), h.y - q.y.abs(), h.z - q.z.abs());
            let i = gaps.imin();
            let sign = if q[i] >= 0.0 { 1.0 } else { -1.0 };
            let mut nearest = q;
            nearest[i] = sign * h[i];
            let mut normal = Vector3::zeros();
            normal[i] = sign;
            (-gaps[i], nearest, normal)
        };
        Projection {
            signed_distance,
            nearest: self.center + self.rotation * nearest,
            normal: self.rotation * normal,
        }
    }
}

/// A vertical (world z) circular cylinder of finite height, `center` at
/// mid-height.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cylinder {
    center: Vector3<f64>,
    radius: f64,
    half_height: f64,
}

impl Cylinder {
    /// A cylinder of the given radius and full height, both positive.
    pub fn new(center: Vector3<f64>, radius: f64, height: f64) -> Result<Self, ConfigError> {
        Self::new_at(center, radius, height, "region")
    }

    fn new_at(
        center: Vector3<f64>,
        radius: f64,
        height: f64,
        path: &str,
    ) -> Result<Self, ConfigError> {
        check_vector(&format!("{path}.center"), &center)?;
        check_positive(&format!("{path}.radius"), radius)?;
        check_positive(&format!("{path}.height"), height)?;
        Ok(Self {
            center,
            radius,
            half_height: 0.5 * height,
        })
    }

    /// Centre (mid-height on the axis), m.
    pub fn center(&self) -> &Vector3<f64> {
        &self.center
    }

    /// Radius, m.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// Full height, m.
    pub fn height(&self) -> f64 {
        2.0 * self.half_height
    }
}

impl Region for Cylinder {
    /// On the axis the radial direction is taken as world `+x`. Inside, a tie
    /// between the side and a cap goes to the side; at mid-height a tie
    /// between the caps goes to the top.
    fn project(&self, point: &Vector3<f64>) -> Projection {
        let rel = point - self.center;
        let rho = rel.x.hypot(rel.y);
        let radial = if rho > 0.0 {
            Vector3::new(rel.x / rho, rel.y / rho, 0.0)
        } else {
            Vector3::x()
        };
        let sz = if rel.z >= 0.0 { 1.0 } else { -1.0 };
        let dr = rho - self.radius;
        let dz = rel.z.abs() - self.half_height;
        let (signed_distance, nearest, normal) = if dr > 0.0 || dz > 0.0 {
            let (a, b) = (dr.max(0.0), dz.max(0.0));
            let d = a.hypot(b);
            let nearest = radial * rho.min(self.radius)
                + Vector3::z() * rel.z.clamp(-self.half_height, self.half_height);
            (d, nearest, (radial * a + Vector3::z() * (sz * b)) / d)
        } else if dr >= dz {
            (dr, radial * self.radius + Vector3::z() * rel.z, radial)
        } else {
            (
                dz,
                radial * rho + Vector3::z() * (sz * self.half_height),
                Vector3::z() * sz,
            )
        };
        Projection {
            signed_distance,
            nearest: self.center + nearest,
            normal,
        }
    }
}

/// An ellipsoid with semi-axes `a` along its own axes, rotated by `rotation`
/// (ellipsoid to world) about its centre.
///
/// The nearest point is exact: the Lagrange condition reduces to one
/// monotone, convex scalar equation (D. Eberly, "Distance from a point to an
/// ellipse, an ellipsoid, or a hyperellipsoid"), solved by Newton's method
/// safeguarded by bisection inside a bracket that always holds the root, to
/// full double precision. The signed distance is the Euclidean distance to
/// that point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ellipsoid {
    center: Vector3<f64>,
    semi_axes: Vector3<f64>,
    rotation: Rotation3<f64>,
    /// Axis indices sorted by decreasing semi-axis.
    order: [usize; 3],
}

impl Ellipsoid {
    /// An ellipsoid; semi-axes must be positive (`region.semi_axes[i]`).
    pub fn new(
        center: Vector3<f64>,
        semi_axes: Vector3<f64>,
        rotation: Rotation3<f64>,
    ) -> Result<Self, ConfigError> {
        Self::new_at(center, semi_axes, rotation, "region")
    }

    fn new_at(
        center: Vector3<f64>,
        semi_axes: Vector3<f64>,
        rotation: Rotation3<f64>,
        path: &str,
    ) -> Result<Self, ConfigError> {
        check_vector(&format!("{path}.center"), &center)?;
        check_each(
            &format!("{path}.semi_axes"),
            semi_axes.as_slice(),
            check_positive,
        )?;
        check_rotation(&format!("{path}.rotation"), &rotation)?;
        let mut order = [0, 1, 2];
        // Stable sort: equal axes keep their index order.
        order.sort_by(|&i, &j| semi_axes[j].total_cmp(&semi_axes[i]));
        Ok(Self {
            center,
            semi_axes,
            rotation,
            order,
        })
    }

    /// Centre, m.
    pub fn center(&self) -> &Vector3<f64> {
        &self.center
    }

    /// Semi-axes along the ellipsoid axes, m.
    pub fn semi_axes(&self) -> &Vector3<f64> {
        &self.semi_axes
    }

    /// Ellipsoid-to-world rotation.
    pub fn rotation(&self) -> &Rotation3<f64> {
        &self.rotation
    }
}

impl Region for Ellipsoid {
    /// The normal is the normalized gradient of the implicit function at the
    /// nearest point. At the centre the nearest points are the ends of the
    /// smallest axis (the `+` one is chosen).
    fn project(&self, point: &Vector3<f64>) -> Projection {
        let q = self
            .rotation
            .inverse_transform_vector(&(point - self.center));
        let [o0, o1, o2] = self.order;
        let e = [self.semi_axes[o0], self.semi_axes[o1], self.semi_axes[o2]];
        let y = [q[o0].abs(), q[o1].abs(), q[o2].abs()];
        let x = nearest_in_octant3(e, y);
        let mut nearest = Vector3::zeros();
        for (k, &axis) in self.order.iter().enumerate() {
            nearest[axis] = if q[axis] >= 0.0 { x[k] } else { -x[k] };
        }
        let a = &self.semi_axes;
        let level = (q.x / a.x).powi(2) + (q.y / a.y).powi(2) + (q.z / a.z).powi(2);
        let distance = (q - nearest).norm();
        let gradient = Vector3::new(
            nearest.x / (a.x * a.x),
            nearest.y / (a.y * a.y),
            nearest.z / (a.z * a.z),
        );
        let normal = gradient.normalize();
        Projection {
            signed_distance: if level < 1.0 { -distance } else { distance },
            nearest: self.center + self.rotation * nearest,
            normal: self.rotation * normal,
        }
    }
}

/// Most iterations of the safeguarded root finder (it needs far fewer: Newton
/// on a concave, nearly linear function, see [`solve_multiplier`]).
const ROOT_MAX_ITER: usize = 200;

/// Root `u > 0` of `S(u) = sum_i (n_i / (u + delta_i))^2 = 1`, given a bracket
/// with `S(lo) >= 1 >= S(hi)`.
///
/// `u = t / e_min^2 + 1`, with `t` the Lagrange multiplier of the nearest-point
/// problem; solving for `u` rather than `t` keeps full relative precision when
/// the root is close to `t = -e_min^2` (points near the principal plane).
///
/// Newton runs on `g(u) = S(u)^(-1/2) = 1`: `g` is the power mean of exponent
/// -2 of the affine functions `(u + delta_i) / |n_i|`, hence concave,
/// increasing and nearly linear, so Newton from `lo` (where `g <= 1`) climbs
/// monotonically to the root in a few steps. Any step that would leave the
/// bracket (rounding, overflow) is replaced by a bisection.
fn solve_multiplier<const N: usize>(n: &[f64; N], delta: &[f64; N], lo: f64, hi: f64) -> f64 {
    let eval = |u: f64| {
        let mut s = 0.0;
        let mut ds = 0.0; // -S'(u) / 2
        for i in 0..N {
            let ratio = n[i] / (u + delta[i]);
            s += ratio * ratio;
            ds += ratio * ratio / (u + delta[i]);
        }
        let g = 1.0 / s.sqrt();
        (g - 1.0, g * g * g * ds)
    };
    let bisect = |lo: f64, hi: f64| {
        if hi > 4.0 * lo {
            // Geometric mean, without underflow of lo * hi.
            lo.sqrt() * hi.sqrt()
        } else {
            0.5 * (lo + hi)
        }
    };
    let (mut lo, mut hi) = (lo, hi);
    let mut u = lo;
    for _ in 0..ROOT_MAX_ITER {
        let (h, dh) = eval(u);
        if h == 0.0 {
            return u;
        }
        if h < 0.0 {
            lo = u;
        } else if h > 0.0 {
            hi = u;
        }
        let newton = u - h / dh;
        let next = if newton > lo && newton < hi {
            newton
        } else {
            bisect(lo, hi)
        };
        if (next - u).abs() <= 2.0 * f64::EPSILON * next || next <= lo || next >= hi {
            return next;
        }
        u = next;
    }
    u
}

/// Nearest point of the ellipse `(x0/e0)^2 + (x1/e1)^2 = 1` to `y`, for
/// `e0 >= e1 > 0` and `y >= 0` (first quadrant).
fn nearest_in_quadrant2(e: [f64; 2], y: [f64; 2]) -> [f64; 2] {
    let [e0, e1] = e;
    let [y0, y1] = y;
    if y1 > 0.0 {
        if y0 > 0.0 {
            let z = [y0 / e0, y1 / e1];
            let g = z[0] * z[0] + z[1] * z[1] - 1.0;
            if g == 0.0 {
                return y;
            }
            let e1s = e1 * e1;
            let r0 = e0 * e0 / e1s;
            let delta0 = (e0 - e1) * (e0 + e1) / e1s;
            let n = [r0 * z[0], z[1]];
            let hi = if g < 0.0 { 1.0 } else { n[0].hypot(n[1]) };
            let u = solve_multiplier(&n, &[delta0, 0.0], z[1], hi);
            [r0 * y0 / (u + delta0), y1 / u]
        } else {
            [0.0, e1]
        }
    } else {
        let numer = e0 * y0;
        let denom = (e0 - e1) * (e0 + e1);
        if numer < denom {
            let xe = numer / denom;
            [e0 * xe, e1 * (1.0 - xe * xe).max(0.0).sqrt()]
        } else {
            [e0, 0.0]
        }
    }
}

/// Nearest point of the ellipsoid with semi-axes `e0 >= e1 >= e2 > 0` to
/// `y >= 0` (first octant), following Eberly's case analysis.
fn nearest_in_octant3(e: [f64; 3], y: [f64; 3]) -> [f64; 3] {
    let [e0, e1, e2] = e;
    let [y0, y1, y2] = y;
    if y2 > 0.0 {
        if y1 > 0.0 {
            if y0 > 0.0 {
                let z = [y0 / e0, y1 / e1, y2 / e2];
                let g = z[0] * z[0] + z[1] * z[1] + z[2] * z[2] - 1.0;
                if g == 0.0 {
                    return y;
                }
                let e2s = e2 * e2;
                let r = [e0 * e0 / e2s, e1 * e1 / e2s];
                let delta = [
                    (e0 - e2) * (e0 + e2) / e2s,
                    (e1 - e2) * (e1 + e2) / e2s,
                    0.0,
                ];
                let n = [r[0] * z[0], r[1] * z[1], z[2]];
                let hi = if g < 0.0 {
                    1.0
                } else {
                    (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt()
                };
                let u = solve_multiplier(&n, &delta, z[2], hi);
                [
                    r[0] * y0 / (u + delta[0]),
                    r[1] * y1 / (u + delta[1]),
                    y2 / u,
                ]
            } else {
                let [a, b] = nearest_in_quadrant2([e1, e2], [y1, y2]);
                [0.0, a, b]
            }
        } else if y0 > 0.0 {
            let [a, b] = nearest_in_quadrant2([e0, e2], [y0, y2]);
            [a, 0.0, b]
        } else {
            [0.0, 0.0, e2]
        }
    } else {
        // In the plane of the two largest axes: inside a sub-ellipse the nearest
        // point leaves the plane (multiplier t = -e2^2); elsewhere it stays in it.
        let d0 = (e0 - e2) * (e0 + e2);
        let d1 = (e1 - e2) * (e1 + e2);
        let n0 = e0 * y0;
        let n1 = e1 * y1;
        if n0 < d0 && n1 < d1 {
            let a = n0 / d0;
            let b = n1 / d1;
            let discr = 1.0 - a * a - b * b;
            if discr > 0.0 {
                return [e0 * a, e1 * b, e2 * discr.sqrt()];
            }
        }
        let [a, b] = nearest_in_quadrant2([e0, e1], [y0, y1]);
        [a, b, 0.0]
    }
}

/// A region in configuration, tagged by `kind`:
///
/// ```toml
/// [supervisor.region]
/// kind = "sphere"            # "sphere" | "box" | "cylinder" | "ellipsoid"
/// center = [0.0, 0.0, 1.5]
/// radius = 1.0
/// # box:       half_extents = [hx, hy, hz], rotation = [rx, ry, rz] (optional)
/// # cylinder:  radius, height (vertical axis, center at mid-height)
/// # ellipsoid: semi_axes = [a, b, c], rotation = [rx, ry, rz] (optional)
/// ```
///
/// `rotation` is a rotation vector (axis times angle, rad), region to world;
/// `[0, 0, yaw]` turns the shape about the vertical.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum RegionConfig {
    /// A [`Sphere`].
    Sphere {
        /// Centre, m.
        center: [f64; 3],
        /// Radius, m.
        radius: f64,
    },
    /// A [`Cuboid`].
    #[serde(rename = "box", alias = "cuboid")]
    Cuboid {
        /// Centre, m.
        center: [f64; 3],
        /// Half extents along the box axes, m.
        half_extents: [f64; 3],
        /// Rotation vector, box to world, rad.
        #[serde(default)]
        rotation: [f64; 3],
    },
    /// A vertical [`Cylinder`].
    Cylinder {
        /// Centre at mid-height, m.
        center: [f64; 3],
        /// Radius, m.
        radius: f64,
        /// Full height, m.
        height: f64,
    },
    /// An [`Ellipsoid`].
    Ellipsoid {
        /// Centre, m.
        center: [f64; 3],
        /// Semi-axes along the ellipsoid axes, m.
        semi_axes: [f64; 3],
        /// Rotation vector, ellipsoid to world, rad.
        #[serde(default)]
        rotation: [f64; 3],
    },
}

impl Default for RegionConfig {
    /// A sphere of radius 1 m at the origin.
    fn default() -> Self {
        Self::Sphere {
            center: [0.0; 3],
            radius: 1.0,
        }
    }
}

impl RegionConfig {
    /// Validates and builds the region; key paths rooted at `path` (e.g.
    /// `supervisor.region`).
    pub fn build_at(&self, path: &str) -> Result<Box<dyn Region + Send + Sync>, ConfigError> {
        Ok(match self {
            Self::Sphere { center, radius } => {
                Box::new(Sphere::new_at(Vector3::from(*center), *radius, path)?)
            }
            Self::Cuboid {
                center,
                half_extents,
                rotation,
            } => Box::new(Cuboid::new_at(
                Vector3::from(*center),
                Vector3::from(*half_extents),
                rotation_from_config(&format!("{path}.rotation"), rotation)?,
                path,
            )?),
            Self::Cylinder {
                center,
                radius,
                height,
            } => Box::new(Cylinder::new_at(
                Vector3::from(*center),
                *radius,
                *height,
                path,
            )?),
            Self::Ellipsoid {
                center,
                semi_axes,
                rotation,
            } => Box::new(Ellipsoid::new_at(
                Vector3::from(*center),
                Vector3::from(*semi_axes),
                rotation_from_config(&format!("{path}.rotation"), rotation)?,
                path,
            )?),
        })
    }

    /// Validates with key paths rooted at `path`.
    pub fn validate_at(&self, path: &str) -> Result<(), ConfigError> {
        self.build_at(path).map(|_| ())
    }
}

fn rotation_from_config(path: &str, v: &[f64; 3]) -> Result<Rotation3<f64>, ConfigError> {
    check_each(path, v, check_finite)?;
    Ok(so3::exp(&Vector3::from(*v)))
}

fn check_vector(path: &str, v: &Vector3<f64>) -> Result<(), ConfigError> {
    check_each(path, v.as_slice(), check_finite)
}

fn check_rotation(path: &str, r: &Rotation3<f64>) -> Result<(), ConfigError> {
    let m = r.matrix();
    if m.iter().all(|v| v.is_finite())
        && so3::orthonormality_error(r) < 1e-9
        && m.determinant() > 0.0
    {
        Ok(())
    } else {
        Err(ConfigError::Invalid {
            path: path.to_owned(),
            reason: "not a finite orthonormal rotation".to_owned(),
        })
    }
}
