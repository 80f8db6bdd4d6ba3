//! `prioritized`: the base rows of `qdd` first (what keeps the platform
//! flyable), then the EE task in what is left, holding the first stage's
//! base accelerations.

use aphri_qp::{InputSolver, Status};

use super::fallback::{Fallback, FallbackInput, FallbackReason, succeeded};
use super::qp_builder::QpBuilder;
use super::rows::RowSource;
use super::{FormulationInput, InnerSolution};
use crate::error::ControlError;
use crate::linalg::copy_into;

/// `prioritized`: base rows first, then the EE task in what is left.
#[derive(Debug, Clone)]
pub struct Prioritized {
    pub(super) stage1_weights: [f64; 6],
    pub(super) mu1: f64,
    pub(super) mu2: f64,
    pub(super) hold_tolerance: f64,
    /// Stage 1: base rows (tilt-guard rows only).
    pub(super) first: QpBuilder,
    /// Stage 2: the EE task, with the hold rows and the tilt-guard rows.
    pub(super) second: QpBuilder,
}

impl Prioritized {
    pub(super) fn solve<S: InputSolver>(
        &mut self,
        input: &FormulationInput<'_>,
        solvers: &mut [S],
        out: &mut InnerSolution,
    ) -> Result<(), ControlError> {
        let pred = input.prediction;
        let (solver1, solver2) = solvers.split_at_mut(1);

        // Stage 1: sum_i w_i/2 ((B u + h - a_q)_i)^2 over the base rows, + mu_1 joint-space.
        let c = &mut self.first;
        c.clear_objective();
        copy_into(&mut c.e, &pred.b);
        copy_into(&mut c.r, &pred.h);
        c.r -= input.a_q;
        for i in 0..6 {
            let w = self.stage1_weights[i].sqrt();
            c.e.row_mut(i).scale_mut(w);
            c.r[i] *= w;
        }
        c.add_least_squares(6, 1.0)?;
        c.add_joint_space(input, self.mu1)?;
        c.add_regularization();
        let joints = c.write_rows(RowSource::JointLimits, input, 0);
        let guard = c.write_rows(RowSource::TiltGuard, input, joints);
        let (status1, dropped1) = c.solve_stage(&mut solver1[0], joints + guard, guard)?;
        out.stats.stage_status = [status1, Status::Unsolved];
        out.stats.iterations = c.solution.iterations;
        out.stats.guard_rows = guard;
        out.stats.guard_dropped = dropped1;
        out.stats.status = status1;
        c.finish(out);
        if !succeeded(status1) {
            // The controller's fallback takes over.
            return Ok(());
        }
        let u1 = &c.solution.u;

        // Stage 2: task space, holding (B u)_i within the band around (B u_1)_i.
        let c2 = &mut self.second;
        c2.clear_objective();
        c2.add_task_space(input)?;
        c2.add_joint_space(input, self.mu2)?;
        c2.add_regularization();
        let mut m = 0;
        for i in 0..6 {
            if self.stage1_weights[i] > 0.0 {
                let target: f64 = pred
                    .b
                    .row(i)
                    .iter()
                    .zip(u1.iter())
                    .map(|(b, u)| b * u)
                    .sum();
                c2.rows.row_mut(m).copy_from(&pred.b.row(i));
                c2.rows_lower[m] = target - self.hold_tolerance;
                c2.rows_upper[m] = target + self.hold_tolerance;
                m += 1;
            }
        }
        m += c2.write_rows(RowSource::JointLimits, input, m);
        let guard2 = if dropped1 {
            0
        } else {
            c2.write_rows(RowSource::TiltGuard, input, m)
        };
        // Stage 2 should not fail (u_1 is feasible); if it does, with a
        // status or an error, out keeps stage 1's input, which stage 1 solved.
        let reason = match c2.solve_stage(&mut solver2[0], m + guard2, guard2) {
            Ok((status2, dropped2)) => {
                out.stats.stage_status[1] = status2;
                out.stats.iterations += c2.solution.iterations;
                out.stats.guard_dropped |= dropped2;
                if succeeded(status2) {
                    out.stats.status = status2;
                    c2.finish(out);
                    return Ok(());
                }
                FallbackReason::Status {
                    stage: 1,
                    status: status2,
                }
            }
            Err(e) => {
                out.error = Some(e);
                FallbackReason::Error { stage: 1 }
            }
        };
        out.stats.fallback = Some(Fallback {
            input: FallbackInput::FirstStage,
            reason,
        });
        Ok(())
    }
}
