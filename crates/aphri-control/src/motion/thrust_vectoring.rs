//! Thrust vectoring: a null-space objective that tilts the base so that the
//! rotors can oppose a push the level base cannot.
//!
//! A level hexarotor can push sideways only as far as its tilted rotors
//! allow (6.4 N along `+x_W` for the bundled model); beyond that the thrust
//! must be tilted, that is the base must pitch (or roll) against the push.
//! Pitch lies in the null space of the EE task (the arm's joints 2 and 3 turn
//! about `y`), so a null-space objective can ask for it while the arm holds
//! the EE.
//!
//! The target, quasi-statically: the base must supply the generalized force
//! `g - J' w_h` (the base rows: a world-frame force `f` and a body-frame
//! torque, `n` in world axes). At a candidate attitude `R_c` the rotors
//! must give `u_c = G_w^-1 (R_c' f, R_c' n)`; its *margin* is the smallest
//! distance of a thrust to its bounds. The candidates tilt the base's `z`
//! axis toward `f` by `theta_j = j theta_max / (N - 1)` (at the current yaw);
//! the target is the least tilt whose margin reaches `min_margin` (the
//! largest margin if none does), approached at most at `max_rate`. The objective is
//! `H = k/2 ((phi - phi*)^2 + (theta - theta*)^2) + k_psi/2 (psi - psi_0)^2`
//! on the ZYX Euler angles, with the yaw held at its first value: left free,
//! the base yaws under the held EE until the arm's first joint meets its stop.

use aphri_model::{Dims, Terms};
use nalgebra::{DVector, LU, Matrix3, Matrix6, Rotation3, U6, Vector3, Vector6};

use crate::motion::objective::{Objective, ObjectiveContext};
use crate::so3::{roll_pitch, roll_pitch_rate_rows};

/// Settings of [`ThrustVectoring`] (`kind = "thrust-vectoring"`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThrustVectoringSettings {
    /// `k` on roll and pitch.
    pub gain: f64,
    /// `k_psi` on yaw.
    pub yaw_gain: f64,
    /// Largest target tilt, rad.
    pub max_tilt: f64,
    /// Largest rate of the target, rad/s.
    pub max_rate: f64,
    /// Number of candidate tilts `N` (at least 2).
    pub candidates: usize,
    /// Margin that is enough, N: the least tilt that keeps every thrust this
    /// far inside its bounds is the target (so a push the level base can
    /// take leaves it level); when no candidate has it, the one with the
    /// largest margin.
    pub min_margin: f64,
}

/// The thrust-vectoring objective (stateful: its rate-limited target and the
/// held yaw are updated once per step by [`Objective::update`]).
#[derive(Debug, Clone)]
pub struct ThrustVectoring {
    settings: ThrustVectoringSettings,
    n_p: usize,
    /// LU of the constant allocation `G_w` (eq. 4, body frame); read from
    /// the dynamics terms at the first update.
    allocation: Option<LU<f64, U6, U6>>,
    /// Roll and pitch targets, rad.
    target: [f64; 2],
    /// The held yaw; `None` until the first update.
    yaw: Option<f64>,
    /// Margin of the chosen candidate at the last update, N.
    margin: f64,
}

/// ZYX yaw of a rotation.
fn yaw_of(r: &Matrix3<f64>) -> f64 {
    r[(1, 0)].atan2(r[(0, 0)])
}

/// `a - b` wrapped into `(-pi, pi]`.
fn angle_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(std::f64::consts::TAU);
    if d > std::f64::consts::PI {
        d - std::f64::consts::TAU
    } else {
        d
    }
}

impl ThrustVectoring {
    /// The objective for a model of `dims` (its rotors are the first `n_p` inputs).
    pub fn new(settings: ThrustVectoringSettings, dims: Dims) -> Self {
        Self {
            settings,
            n_p: dims.n_p,
            allocation: None,
            target: [0.0; 2],
            yaw: None,
            margin: f64::NAN,
        }
    }

    /// The current roll and pitch targets, rad.
    pub fn target(&self) -> [f64; 2] {
        self.target
    }

    /// The margin of the chosen attitude at the last update, N (NaN before
    /// the first, or when the rotor allocation is not square).
    pub fn margin(&self) -> f64 {
        self.margin
    }

    /// The quasi-static best attitude: `(roll, pitch, margin)`.
    fn best_attitude(
        &self,
        ctx: &ObjectiveContext<'_>,
        lu: &LU<f64, U6, U6>,
        yaw: f64,
    ) -> Option<(f64, f64, f64)> {
        let t = ctx.terms;
        let r = ctx.q.quat_b.to_rotation_matrix().into_inner();
        // Base rows of g - J' w_h: world force, body torque.
        let mut need = Vector6::zeros();
        for i in 0..6 {
            let jw: f64 = (0..6).map(|k| t.jacobian[(k, i)] * ctx.w_h[k]).sum();
            need[i] = t.gravity[i] - jw;
        }
        let f = Vector3::new(need[0], need[1], need[2]);
        let n_world = r * Vector3::new(need[3], need[4], need[5]);
        let (lower, upper) = (&ctx.limits.input_lower, &ctx.limits.input_upper);
        // Tilt direction: z_b toward f, in the yawed frame.
        let horizontal = Vector3::new(f.x, f.y, 0.0);
        let norm_h = horizontal.norm();
        let dir = if norm_h > 1e-9 {
            horizontal / norm_h
        } else {
            Vector3::x()
        };
        let yaw_rot = Rotation3::from_axis_angle(&Vector3::z_axis(), yaw);
        let mut best: Option<(f64, f64, f64)> = None;
        let n = self.settings.candidates.max(2);
        for j in 0..n {
            let theta = self.settings.max_tilt * j as f64 / (n - 1) as f64;
            let z = dir * theta.sin() + Vector3::z() * theta.cos();
            let zy = yaw_rot.inverse() * z;
            let roll = (-zy.y).clamp(-1.0, 1.0).asin();
            let pitch = zy.x.atan2(zy.z);
            let rc = yaw_rot
                * Rotation3::from_euler_angles(0.0, pitch, 0.0)
                * Rotation3::from_euler_angles(roll, 0.0, 0.0);
            let rhs = {
                let fb = rc.inverse() * f;
                let nb = rc.inverse() * n_world;
                Vector6::new(fb.x, fb.y, fb.z, nb.x, nb.y, nb.z)
            };
            let u = lu.solve(&rhs)?;
            let margin = (0..6)
                .map(|i| (u[i] - lower[i]).min(upper[i] - u[i]))
                .fold(f64::INFINITY, f64::min);
            if margin >= self.settings.min_margin {
                // The least tilt with enough margin.
                return Some((roll, pitch, margin));
            }
            if best.is_none_or(|b| margin > b.2 + 1e-12) {
                best = Some((roll, pitch, margin));
            }
        }
        best
    }
}

/// `G_w` (body) from the base block of `G = [R G_wf; G_wt]` at the rotation `r`.
fn body_allocation(t: &Terms, r: &Matrix3<f64>) -> Matrix6<f64> {
    let mut gw = Matrix6::zeros();
    for c in 0..6 {
        let col_f = r.tr_mul(&Vector3::new(
            t.input_map[(0, c)],
            t.input_map[(1, c)],
            t.input_map[(2, c)],
        ));
        for k in 0..3 {
            gw[(k, c)] = col_f[k];
            gw[(3 + k, c)] = t.input_map[(3 + k, c)];
        }
    }
    gw
}

impl Objective for ThrustVectoring {
    fn name(&self) -> &str {
        "thrust-vectoring"
    }

    fn update(&mut self, ctx: &ObjectiveContext<'_>) {
        let r = ctx.q.quat_b.to_rotation_matrix().into_inner();
        let yaw = *self.yaw.get_or_insert_with(|| yaw_of(&r));
        if self.n_p != 6 {
            return;
        }
        if self.allocation.is_none() {
            self.allocation = Some(body_allocation(ctx.terms, &r).lu());
        }
        let Some(lu) = &self.allocation else {
            return;
        };
        let Some((roll, pitch, margin)) = self.best_attitude(ctx, lu, yaw) else {
            return;
        };
        self.margin = margin;
        // Rate limit on the target's change (a vector in (roll, pitch)).
        let d = [roll - self.target[0], pitch - self.target[1]];
        let len = (d[0] * d[0] + d[1] * d[1]).sqrt();
        let step = self.settings.max_rate * ctx.dt;
        let s = if len > step && len > 0.0 {
            step / len
        } else {
            1.0
        };
        self.target[0] += d[0] * s;
        self.target[1] += d[1] * s;
    }

    fn value(&self, ctx: &ObjectiveContext<'_>) -> f64 {
        let r = ctx.q.quat_b.to_rotation_matrix().into_inner();
        let (roll, pitch) = roll_pitch(&r);
        let er = roll - self.target[0];
        let ep = pitch - self.target[1];
        let ey = self.yaw.map_or(0.0, |y0| angle_diff(yaw_of(&r), y0));
        0.5 * self.settings.gain * (er * er + ep * ep) + 0.5 * self.settings.yaw_gain * ey * ey
    }

    /// With the Euler rates linear in `omega_b` (`phi' = a.w`, `theta' = b.w`,
    /// `psi' = c.w`), the gradient in the base's angular coordinates is
    /// `k (e_phi a + e_theta b) + k_psi e_psi c`.
    fn add_gradient(&self, ctx: &ObjectiveContext<'_>, scale: f64, grad: &mut DVector<f64>) -> f64 {
        let r = ctx.q.quat_b.to_rotation_matrix().into_inner();
        let (roll, pitch) = roll_pitch(&r);
        let (a, b) = roll_pitch_rate_rows(roll, pitch);
        let (sr, cr) = roll.sin_cos();
        let cp = pitch.cos().max(1e-6);
        let c = Vector3::new(0.0, sr / cp, cr / cp);
        let er = roll - self.target[0];
        let ep = pitch - self.target[1];
        let ey = self.yaw.map_or(0.0, |y0| angle_diff(yaw_of(&r), y0));
        let k = self.settings.gain;
        let g = (a * (k * er) + b * (k * ep) + c * (self.settings.yaw_gain * ey)) * scale;
        for i in 0..3 {
            grad[3 + i] += g[i];
        }
        0.5 * k * (er * er + ep * ep) + 0.5 * self.settings.yaw_gain * ey * ey
    }
}
