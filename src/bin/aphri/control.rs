//! `aphri control --stdio SCENARIO.toml`: the controller alone, for an
//! outside simulator that plays the plant (the co-simulation bridge).
//!
//! It takes the scenario's model, controller settings, desired trajectory
//! and control rate; the plant, the human and the noise are the client's.
//! Each input line is one JSON object
//! `{"t": s, "state": {"p_b":[3], "quat_b":[w,x,y,z], "q_a":[n_a], "v_b":[3],
//! "omega_b":[3], "dq_a":[n_a]}, "w_h": [fx, fy, fz, tx, ty, tz]}` (the state
//! in the `aphri inspect` format, the measured human wrench at the EE, world
//! frame); each gets one line back:
//! `{"t", "u": [thrusts then joint torques], "status", "fallback",
//! "iterations", "shortcut", "sq_error", "ee_position", "reference_position",
//! "solve_time_ns"}`. A malformed line, or one the controller refuses, gets
//! `{"error": "line N: ..."}` and the controller keeps its state; blank
//! lines are skipped; end of input ends the program (exit code 0).

use std::io::{BufRead, Write};
use std::path::PathBuf;
use std::process::ExitCode;

use aphri::control::TrajectorySample;
use aphri::model::State;
use aphri::sim::{DesiredTrajectory, Scenario, SimError};
use nalgebra::{Rotation3, Vector3, Vector6};
use serde::Deserialize;
use serde_json::json;

use crate::inspect::{StateLine, state_from};

/// Arguments of `aphri control`.
#[derive(Debug, clap::Args)]
pub struct ControlArgs {
    /// Read requests from stdin and answer on stdout, one JSON object per line.
    #[arg(long, required = true)]
    pub stdio: bool,
    /// The scenario (its model, controller, trajectory and rates are used).
    pub scenario: PathBuf,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Request {
    t: f64,
    state: StateLine,
    w_h: Vec<f64>,
}

/// Runs the subcommand.
pub fn run(args: ControlArgs) -> ExitCode {
    let stdin = std::io::stdin();
    let stdout = std::io::stdout();
    match serve(&args, stdin.lock(), &mut stdout.lock()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("aphri control: {e}");
            ExitCode::from(1)
        }
    }
}

fn serve(args: &ControlArgs, input: impl BufRead, out: &mut impl Write) -> Result<(), SimError> {
    let scenario = Scenario::from_file(&args.scenario)?;
    let model = scenario.load_model()?;
    let initial = scenario.initial_state(&model)?;
    let mut controller = scenario.controller(&model)?;
    let desired = scenario.desired(&model, &initial)?;
    let dt = 1.0 / scenario.spec.rates.control;
    let n_a = model.n_a();
    let mut sample = TrajectorySample::at_rest(Vector3::zeros(), Rotation3::identity());
    let io = |e: std::io::Error| SimError::Io {
        path: "<stdio>".into(),
        reason: e.to_string(),
    };
    for (k, line) in input.lines().enumerate() {
        let line = line.map_err(io)?;
        if line.trim().is_empty() {
            continue;
        }
        let answer = parse(&line, n_a).and_then(|(t, state, w_h)| {
            desired.sample(t, &mut sample);
            let r = controller
                .step(&state, &w_h, &sample, dt)
                .map_err(|e| e.to_string())?;
            Ok(json!({
                "t": t,
                "u": r.u.as_slice(),
                "status": status_name(r.inner.status),
                "fallback": r.inner.fallback.map(|f| format!("{:?}", f.reason)),
                "iterations": r.inner.iterations,
                "shortcut": r.inner.shortcut,
                "sq_error": r.pose_error.norm_squared(),
                "ee_position": r.ee_position.as_slice(),
                "reference_position": r.reference.position.as_slice(),
                "solve_time_ns": r.solve_time_ns,
            }))
        });
        let v = answer.unwrap_or_else(|e| json!({ "error": format!("line {}: {e}", k + 1) }));
        writeln!(out, "{v}").map_err(io)?;
        out.flush().map_err(io)?;
    }
    Ok(())
}

fn parse(line: &str, n_a: usize) -> Result<(f64, State, Vector6<f64>), String> {
    let r: Request = serde_json::from_str(line).map_err(|e| format!("bad JSON: {e}"))?;
    if !r.t.is_finite() {
        return Err("`t` is not finite".into());
    }
    if r.w_h.len() != 6 || r.w_h.iter().any(|v| !v.is_finite()) {
        return Err(format!(
            "`w_h` must be 6 finite numbers (force, torque), got {:?}",
            r.w_h
        ));
    }
    let (q, nu) = state_from(r.state, n_a).map_err(|e| format!("state: {e}"))?;
    Ok((r.t, State { q, nu }, Vector6::from_column_slice(&r.w_h)))
}

fn status_name(s: aphri::qp::Status) -> &'static str {
    use aphri::qp::Status::*;
    match s {
        Unsolved => "unsolved",
        Optimal => "optimal",
        Clipped => "clipped",
        IterationLimit => "iteration-limit",
        Infeasible => "infeasible",
        NumericalFailure => "numerical-failure",
    }
}
