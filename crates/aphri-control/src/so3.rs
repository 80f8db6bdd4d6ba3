//! SO(3) helpers: hat and vee, the exponential and logarithm maps, and
//! re-orthonormalization of a drifting rotation matrix, and the ZYX roll and
//! pitch of a rotation with the rows of their rates.
//!
//! The logarithm is written here rather than taken from nalgebra because
//! `Rotation3::scaled_axis` takes the axis from the skew part alone and returns
//! zero for a rotation by pi; the admittance filter needs a rotation error that
//! stays well defined up to pi.

use nalgebra::{Matrix3, Rotation3, Vector3};

/// Below this squared angle the exponential map uses its Taylor series.
const EXP_SERIES_THETA2: f64 = 1e-8;

/// The skew-symmetric matrix `[v]x`, with `[v]x w = v x w`.
pub fn hat(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// The vector of the skew-symmetric part of `m`: `vee((m - m') / 2)`.
///
/// For a rotation by `theta` about the unit axis `u` this is `sin(theta) u`,
/// the error vector of eq. (18) up to its sign.
pub fn vee_skew(m: &Matrix3<f64>) -> Vector3<f64> {
    Vector3::new(
        m[(2, 1)] - m[(1, 2)],
        m[(0, 2)] - m[(2, 0)],
        m[(1, 0)] - m[(0, 1)],
    ) * 0.5
}

/// The exponential map: the rotation by `|phi|` about `phi / |phi|` (Rodrigues).
///
/// `exp(0)` is exactly the identity.
pub fn exp(phi: &Vector3<f64>) -> Rotation3<f64> {
    let theta2 = phi.norm_squared();
    // R = I + a [phi]x + b [phi]x^2, a = sin(t)/t, b = (1 - cos t)/t^2.
    let (a, b) = if theta2 < EXP_SERIES_THETA2 {
        // The next terms, t^4/120 and t^4/720, are below 1e-18.
        (1.0 - theta2 / 6.0, 0.5 - theta2 / 24.0)
    } else {
        // sin t = 2 s c and 1 - cos t = 2 s^2, with (s, c) of t/2.
        let theta = theta2.sqrt();
        let (s, c) = (0.5 * theta).sin_cos();
        (2.0 * s * c / theta, 2.0 * s * s / theta2)
    };
    let k = hat(phi);
    Rotation3::from_matrix_unchecked(Matrix3::identity() + k * a + k * k * b)
}

/// The logarithm map: the rotation vector `theta u` with `theta` in `[0, pi]`.
///
/// The angle comes from `atan2(|sin|, cos)`, accurate over the whole range.
/// Up to pi/2 the axis is the normalized skew part; beyond, it is read from the
/// symmetric part `(R + R')/2 - cos(theta) I = (1 - cos(theta)) u u'`, which
/// stays well conditioned at pi where the skew part vanishes. At exactly pi
/// both `u` and `-u` are valid; the one with the largest entry positive is
/// returned.
pub fn log(r: &Rotation3<f64>) -> Vector3<f64> {
    let m = r.matrix();
    let skew = vee_skew(m); // sin(theta) u
    let s = skew.norm();
    let c = 0.5 * (m.trace() - 1.0);
    let theta = s.atan2(c);
    if c >= 0.0 {
        // theta <= pi/2: theta / sin(theta) -> 1 + theta^2/6 near zero.
        let factor = if s < 1e-8 {
            1.0 + s * s / 6.0
        } else {
            theta / s
        };
        return skew * factor;
    }
    let one_minus_c = 1.0 - c; // in (1, 2]
    let sym = (m + m.transpose()) * 0.5;
    let diag = Vector3::new(
        (sym[(0, 0)] - c) / one_minus_c,
        (sym[(1, 1)] - c) / one_minus_c,
        (sym[(2, 2)] - c) / one_minus_c,
    );
    let i = diag.imax();
    let ui = diag[i].max(0.0).sqrt();
    let mut u = Vector3::zeros();
    for j in 0..3 {
        u[j] = if j == i {
            ui
        } else {
            sym[(i, j)] / (one_minus_c * ui)
        };
    }
    let norm = u.norm();
    if norm > 0.0 {
        u /= norm;
    }
    if u.dot(&skew) < 0.0 {
        u = -u;
    }
    u * theta
}

/// The inverse of the left Jacobian of SO(3) at `phi`:
/// `log(exp(d) exp(phi)) = phi + J_l^-1(phi) d + O(|d|^2)`.
///
/// `J_l^-1 = I - [phi]x / 2 + c [phi]x^2`, `c = (1 - (t/2) cot(t/2)) / t^2`,
/// `t = |phi|`; written with `cot(t/2)` it stays finite up to `t = pi`
/// (`c = 1/pi^2` there).
pub fn left_jacobian_inverse(phi: &Vector3<f64>) -> Matrix3<f64> {
    let c = jacobian_coefficient(phi.norm_squared());
    let k = hat(phi);
    Matrix3::identity() - k * 0.5 + k * k * c
}

/// `J_l^-T(phi) y = y + phi x y / 2 + c phi x (phi x y)`, without forming the
/// matrix.
pub fn left_jacobian_inverse_transpose_mul(phi: &Vector3<f64>, y: &Vector3<f64>) -> Vector3<f64> {
    let c = jacobian_coefficient(phi.norm_squared());
    let py = phi.cross(y);
    y + py * 0.5 + phi.cross(&py) * c
}

/// `c(t) = (1 - (t/2) cot(t/2)) / t^2`, series `1/12 + t^2/720` near zero.
fn jacobian_coefficient(theta2: f64) -> f64 {
    if theta2 < 1e-6 {
        1.0 / 12.0 + theta2 / 720.0
    } else {
        let theta = theta2.sqrt();
        let (s, c) = (0.5 * theta).sin_cos();
        (1.0 - 0.5 * theta * c / s) / theta2
    }
}

/// Pulls a nearly orthonormal matrix back onto SO(3): one step of the
/// polar-decomposition iteration, `R (3 I - R'R) / 2`, which squares the
/// orthonormality error. An exactly orthonormal input (the identity included)
/// is returned unchanged.
pub fn orthonormalize(r: &Rotation3<f64>) -> Rotation3<f64> {
    let m = r.matrix();
    let gram = m.transpose() * m;
    Rotation3::from_matrix_unchecked(m * (Matrix3::identity() * 3.0 - gram) * 0.5)
}

/// Largest entry of `|R'R - I|`: how far a matrix is from orthonormal.
pub fn orthonormality_error(r: &Rotation3<f64>) -> f64 {
    let m = r.matrix();
    (m.transpose() * m - Matrix3::identity()).amax()
}

/// Roll and pitch (ZYX Euler angles, `R_b = Rz(psi) Ry(theta) Rx(phi)`) of the base.
pub fn roll_pitch(r: &Matrix3<f64>) -> (f64, f64) {
    let roll = r[(2, 1)].atan2(r[(2, 2)]);
    let pitch = (-r[(2, 0)]).clamp(-1.0, 1.0).asin();
    (roll, pitch)
}

/// Rows of the map from body angular velocity to the ZYX Euler rates:
/// `phi_dot = a . omega_b`, `theta_dot = b . omega_b` (the first two rows of `E^-1`).
///
/// Singular at `|theta| = pi/2`; `cos(theta)` is kept away from zero there.
pub fn roll_pitch_rate_rows(roll: f64, pitch: f64) -> (Vector3<f64>, Vector3<f64>) {
    let (sr, cr) = roll.sin_cos();
    let cp = pitch.cos().max(1e-6);
    let tp = pitch.sin() / cp;
    (
        Vector3::new(1.0, sr * tp, cr * tp),
        Vector3::new(0.0, cr, -sr),
    )
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn exp_log_round_trip_over_the_range() {
        let axis = Vector3::new(0.3, -0.5, 0.8).normalize();
        for k in 0..=1000 {
            let theta = std::f64::consts::PI * f64::from(k) / 1000.0;
            let phi = axis * theta;
            let back = log(&exp(&phi));
            if k < 1000 {
                assert!((back - phi).norm() < 1e-12, "theta {theta}: {back:?}");
            } else {
                // At pi the axis sign is a choice.
                assert!((back - phi).norm() < 1e-7 || (back + phi).norm() < 1e-7);
            }
        }
    }

    #[test]
    fn log_is_exact_at_pi_where_nalgebra_returns_zero() {
        let r = Rotation3::from_matrix_unchecked(Matrix3::new(
            -1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 1.0,
        ));
        let v = log(&r);
        assert!((v.norm() - std::f64::consts::PI).abs() < 1e-15);
        assert!((v.normalize() - Vector3::z()).norm() < 1e-15);
    }

    #[test]
    fn exp_of_zero_is_the_identity_exactly() {
        assert_eq!(exp(&Vector3::zeros()), Rotation3::identity());
        assert_eq!(log(&Rotation3::identity()), Vector3::zeros());
        assert_eq!(
            orthonormalize(&Rotation3::identity()),
            Rotation3::identity()
        );
    }

    #[test]
    fn exp_matches_nalgebra() {
        for phi in [
            Vector3::new(1e-6, 2e-6, -3e-6),
            Vector3::new(0.1, 0.2, 0.3),
            Vector3::new(-2.0, 1.0, 0.5),
        ] {
            let a = exp(&phi);
            let b = Rotation3::from_scaled_axis(phi);
            assert!((a.matrix() - b.matrix()).amax() < 1e-15);
        }
    }

    #[test]
    fn left_jacobian_inverse_matches_finite_differences() {
        for phi in [
            Vector3::new(1e-5, -2e-5, 1e-5),
            Vector3::new(0.3, -0.5, 0.2),
            Vector3::new(1.5, 1.0, -1.2),
            Vector3::new(0.0, 3.0, 0.1),
        ] {
            let j = left_jacobian_inverse(&phi);
            let r = exp(&phi);
            let h = 1e-6;
            for i in 0..3 {
                let mut d = Vector3::zeros();
                d[i] = h;
                let fd = (log(&(exp(&d) * r)) - log(&(exp(&-d) * r))) / (2.0 * h);
                assert!(
                    (fd - j.column(i)).norm() < 1e-7,
                    "{phi:?} column {i}: {fd:?}"
                );
            }
            let y = Vector3::new(0.7, -0.1, 0.4);
            let direct = left_jacobian_inverse_transpose_mul(&phi, &y);
            assert!((direct - j.transpose() * y).norm() < 1e-15);
        }
    }

    #[test]
    fn orthonormalize_squares_the_error() {
        let r = exp(&Vector3::new(0.4, -0.2, 1.1));
        let bent = Rotation3::from_matrix_unchecked(
            r.matrix()
                * (Matrix3::identity() * 1.0
                    + Matrix3::new(1e-6, 2e-6, 0.0, 0.0, -1e-6, 0.0, 3e-6, 0.0, 0.0)),
        );
        assert!(orthonormality_error(&bent) > 1e-7);
        // Error ~2e-6 before, ~3 (2e-6)^2 after.
        assert!(orthonormality_error(&orthonormalize(&bent)) < 1e-10);
    }
}
