//! `joint-space`, `weighted-joint-space` and `task-space`: one QP per step.

use aphri_qp::{InputSolver, Status};
use nalgebra::DVector;

use super::qp_builder::QpBuilder;
use super::rows::RowSource;
use super::{FormulationInput, InnerSolution};
use crate::error::ControlError;
use crate::linalg::copy_into;

/// Which single-stage objective a [`SingleStage`] formulation builds.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum SingleObjective {
    Joint,
    Weighted(DVector<f64>),
    Task { mu: f64 },
}

/// `joint-space`, `weighted-joint-space` or `task-space`: one QP per step.
#[derive(Debug, Clone)]
pub struct SingleStage {
    pub(super) objective: SingleObjective,
    pub(super) builder: QpBuilder,
}

impl SingleStage {
    pub(super) fn name(&self) -> &'static str {
        match self.objective {
            SingleObjective::Joint => "joint-space",
            SingleObjective::Weighted(_) => "weighted-joint-space",
            SingleObjective::Task { .. } => "task-space",
        }
    }

    pub(super) fn solve<S: InputSolver>(
        &mut self,
        input: &FormulationInput<'_>,
        solver: &mut S,
        out: &mut InnerSolution,
    ) -> Result<(), ControlError> {
        let c = &mut self.builder;
        c.clear_objective();
        match &self.objective {
            SingleObjective::Joint => c.add_joint_space(input, 1.0)?,
            SingleObjective::Weighted(w) => {
                copy_into(&mut c.e, &input.prediction.b);
                copy_into(&mut c.r, &input.prediction.h);
                c.r -= input.a_q;
                for (i, wi) in w.iter().enumerate() {
                    c.e.row_mut(i).scale_mut(*wi);
                    c.r[i] *= wi;
                }
                let nv = input.a_q.len();
                c.add_least_squares(nv, 1.0)?;
            }
            SingleObjective::Task { mu } => {
                c.add_task_space(input)?;
                c.add_joint_space(input, *mu)?;
            }
        }
        c.add_regularization();
        // Joint-limit rows first, the tilt guard's last (it is dropped if it
        // makes the stage infeasible).
        let joints = c.write_rows(RowSource::JointLimits, input, 0);
        let guard = c.write_rows(RowSource::TiltGuard, input, joints);
        let (status, dropped) = c.solve_stage(solver, joints + guard, guard)?;
        out.stats.status = status;
        out.stats.stage_status = [status, Status::Unsolved];
        out.stats.iterations = c.solution.iterations;
        out.stats.guard_rows = guard;
        out.stats.guard_dropped = dropped;
        c.finish(out);
        Ok(())
    }
}
