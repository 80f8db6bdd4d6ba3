//! `aphri control --stdio SCENARIO.toml`: the controller alone, for an
//! outside simulator that plays the plant (the co-simulation bridge).
//!
//! It takes the scenario's model, controller settings, desired trajectory
//! and control rate; the plant, the human and the noise are the client's.
//! Each input line is one JSON object
//! `{"t": s, "state": {"p_b":[3], "quat_b":[w,x,y,z], "q_a":[n_a], "v_b":[3],
//! "omega_b":[3], "dq_a":[n_a]}, "w_h": [fx, fy, fz, tx, ty, tz]}` (the state
//! in the `aphri inspect` format, the measured human wrench at the EE, world
//! frame); each line, good or bad, gets exactly one line back:
//! `{"t", "u": [thrusts then joint torques], "status", "fallback",
//! "iterations", "shortcut", "sq_error", "ee_position", "reference_position",
//! "solve_time_ns"}`, or `{"error": "line N: what", "line": N}` for a line
//! that is blank, not UTF-8, longer than [`MAX_LINE_BYTES`](crate::lines::MAX_LINE_BYTES), malformed, or
//! refused by the controller; the controller then keeps its state.
//!
//! The controller steps by the scenario's control period `1 / rates.control`
//! (as `aphri simulate` does); `t` picks the desired trajectory's sample and
//! must advance by exactly that period from the last answered request (to
//! within [`PERIOD_TOLERANCE`] of a period); the first request's `t` is
//! free. End of input ends the program (exit code 0). The protocol is the
//! book's chapter "Co-simulation bridge".

use std::io::{BufRead, Write};
use std::path::PathBuf;
use std::process::ExitCode;

use aphri::control::TrajectorySample;
use aphri::model::State;
use aphri::sim::{DesiredTrajectory, Scenario, SimError};
use nalgebra::{Rotation3, Vector3, Vector6};
use serde_json::json;

use crate::fields;
use crate::inspect::state_from;
use crate::lines::{LineReader, error_answer};

/// Arguments of `aphri control`.
#[derive(Debug, clap::Args)]
pub struct ControlArgs {
    /// Read requests from stdin and answer on stdout, one JSON object per line.
    #[arg(long, required = true)]
    pub stdio: bool,
    /// The scenario (its model, controller, trajectory and rates are used).
    pub scenario: PathBuf,
}

/// How far, as a fraction of the control period, `t` may be from one period
/// after the last answered request (rounding of the client's clock).
pub const PERIOD_TOLERANCE: f64 = 1e-6;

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
    let mut clock = Clock {
        period: 1.0 / scenario.spec.rates.control,
        last: None,
    };
    let n_a = model.n_a();
    let mut sample = TrajectorySample::at_rest(Vector3::zeros(), Rotation3::identity());
    let io = |e: std::io::Error| SimError::Io {
        path: "<stdio>".into(),
        reason: e.to_string(),
    };
    let mut reader = LineReader::new(input);
    while let Some((number, line)) = reader.next_line().map_err(io)? {
        let answer = line.map_err(|e| e.to_string()).and_then(|text| {
            let (t, state, w_h) = parse(text, n_a)?;
            clock.check(t)?;
            desired.sample(t, &mut sample);
            let r = controller
                .step(&state, &w_h, &sample, clock.period)
                .map_err(|e| e.to_string())?;
            clock.last = Some(t);
            Ok(json!({
                "t": t,
                "u": r.u.as_slice(),
                "status": r.inner.status.as_str(),
                "fallback": r.inner.fallback.map(|f| f.reason.to_string()),
                "fallback_input": r.inner.fallback.map(|f| f.input.to_string()),
                "faults": faults(&r.faults),
                "iterations": r.inner.iterations,
                "shortcut": r.inner.shortcut,
                "sq_error": r.pose_error.norm_squared(),
                "ee_position": r.ee_position.as_slice(),
                "reference_position": r.reference.position.as_slice(),
                "solve_time_ns": r.solve_time_ns,
            }))
        });
        let v = answer.unwrap_or_else(|e| error_answer(number, &e));
        writeln!(out, "{v}").map_err(io)?;
        out.flush().map_err(io)?;
    }
    Ok(())
}

/// The control period and the `t` of the last answered request.
struct Clock {
    period: f64,
    last: Option<f64>,
}

impl Clock {
    /// `t` is one period after the last answered request (any `t` first).
    fn check(&self, t: f64) -> Result<(), String> {
        let Some(last) = self.last else {
            return Ok(());
        };
        let expected = last + self.period;
        // The period's tolerance, and the rounding of t itself in long runs.
        let tolerance = PERIOD_TOLERANCE * self.period + 4.0 * f64::EPSILON * expected.abs();
        if (t - expected).abs() <= tolerance {
            return Ok(());
        }
        Err(format!(
            "`t` is {t} s, expected {expected} s: one control period (1/rates.control = {} s) \
             after the last answered request (t = {last} s)",
            self.period
        ))
    }
}

fn parse(line: &str, n_a: usize) -> Result<(f64, State, Vector6<f64>), String> {
    let value = fields::parse(line)?;
    let request = fields::object(&value, "", &["t", "state", "w_h"])?;
    let t = fields::number(request, "", "t")?;
    let (q, nu) = state_from(&request["state"], "state", n_a)?;
    let w_h = fields::numbers(request, "", "w_h", 6)?;
    Ok((t, State { q, nu }, Vector6::from_column_slice(&w_h)))
}

/// The failures the step absorbed (see `StepFaults`), each part's error as
/// text; an empty object at a step that went as designed.
fn faults(f: &aphri::control::StepFaults) -> serde_json::Value {
    f.parts()
        .map(|(name, e)| (name.to_owned(), e.to_string().into()))
        .collect::<serde_json::Map<_, _>>()
        .into()
}
