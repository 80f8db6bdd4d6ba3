//! `aphri inspect MODEL.toml [--describe]`: evaluate the dynamics of a model
//! at states read as JSON lines on stdin, or describe what the loader understood.
//!
//! Input, one state per line (blank lines are skipped):
//! `{"p_b":[3], "quat_b":[w,x,y,z], "q_a":[n_a], "v_b":[3], "omega_b":[3], "dq_a":[n_a]}`.
//! Output, one JSON object per good input line, in input order:
//! `M`, `c`, `g`, `J`, `Jdot_nu`, `G` (matrices as arrays of rows) and
//! `ee` (`p`, `R` as rows). A bad line (bad JSON, unknown or missing field,
//! wrong length, non-finite number, quaternion not of unit norm within 1e-6)
//! is reported on stderr with its line number and skipped; the remaining
//! lines are still processed and the exit code is then 2. A model that cannot
//! be loaded gives exit code 1.

use std::io::{BufRead, Write};
use std::path::{Component, Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;

use aphri::model::{
    Configuration, Dynamics, Model, QUATERNION_TOLERANCE, RigidBodyDynamics, Terms,
};
use nalgebra::{DMatrix, DVector, Quaternion, UnitQuaternion, Vector3};
use serde::Deserialize;
use serde_json::{Value, json};

/// Arguments of `aphri inspect`.
#[derive(Debug, clap::Args)]
pub struct InspectArgs {
    /// Model manifest (TOML).
    pub model: PathBuf,
    /// Print what the loader understood (one JSON object) instead of reading states.
    #[arg(long)]
    pub describe: bool,
}

/// One input line (also the `state` of `aphri control --stdio`).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StateLine {
    pub p_b: Vec<f64>,
    pub quat_b: Vec<f64>,
    pub q_a: Vec<f64>,
    pub v_b: Vec<f64>,
    pub omega_b: Vec<f64>,
    pub dq_a: Vec<f64>,
}

/// Runs the subcommand.
pub fn run(args: InspectArgs) -> ExitCode {
    let model = match Model::from_manifest(&args.model) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("aphri inspect: {e}");
            return ExitCode::from(1);
        }
    };
    if args.describe {
        return describe(&model);
    }
    let stdin = std::io::stdin();
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    match evaluate_lines(model, stdin.lock(), &mut out) {
        Ok(0) => ExitCode::SUCCESS,
        Ok(_) => ExitCode::from(2),
        Err(e) => {
            eprintln!("aphri inspect: {e}");
            ExitCode::from(2)
        }
    }
}

fn describe(model: &Model) -> ExitCode {
    let urdf = model
        .urdf_path()
        .map(|p| relative_to_cwd(p).display().to_string())
        .unwrap_or_default();
    let v = json!({
        "urdf": urdf,
        "base_link": model.base_link(),
        "ee_link": model.ee_link(),
        "joints": model.joint_names().collect::<Vec<_>>(),
        "rotors": model.rotors().iter().map(|r| r.link.as_str()).collect::<Vec<_>>(),
        "nv": model.nv(),
        "n_p": model.n_p(),
        "total_mass": model.total_mass(),
    });
    println!("{v}");
    ExitCode::SUCCESS
}

/// `path` relative to the working directory (`..` where needed); unchanged if
/// either cannot be resolved.
fn relative_to_cwd(path: &Path) -> PathBuf {
    let (Ok(abs), Ok(cwd)) = (
        std::fs::canonicalize(path),
        std::env::current_dir().and_then(std::fs::canonicalize),
    ) else {
        return path.to_path_buf();
    };
    let a: Vec<Component> = abs.components().collect();
    let b: Vec<Component> = cwd.components().collect();
    let common = a.iter().zip(&b).take_while(|(x, y)| x == y).count();
    let mut rel = PathBuf::new();
    for _ in common..b.len() {
        rel.push("..");
    }
    for c in &a[common..] {
        rel.push(c.as_os_str());
    }
    rel
}

/// Evaluates every line; returns how many lines were bad.
fn evaluate_lines(
    model: Model,
    input: impl BufRead,
    out: &mut impl Write,
) -> std::io::Result<usize> {
    let n_a = model.n_a();
    let mut dynamics = RigidBodyDynamics::new(Arc::new(model));
    let mut terms = Terms::new(dynamics.dims());
    let mut bad = 0;
    for (k, line) in input.lines().enumerate() {
        let number = k + 1;
        let line = line?;
        if line.trim().is_empty() {
            continue;
        }
        match parse_state(&line, n_a).and_then(|(q, nu)| {
            dynamics
                .terms(&q, &nu, &mut terms)
                .map_err(|e| e.to_string())
        }) {
            Ok(()) => {
                writeln!(out, "{}", terms_json(&terms))?;
                out.flush()?;
            }
            Err(message) => {
                bad += 1;
                eprintln!("aphri inspect: line {number}: {message}");
            }
        }
    }
    Ok(bad)
}

fn parse_state(line: &str, n_a: usize) -> Result<(Configuration, DVector<f64>), String> {
    let s: StateLine = serde_json::from_str(line).map_err(|e| format!("bad JSON: {e}"))?;
    state_from(s, n_a)
}

/// The configuration and velocity of a [`StateLine`], checked: lengths,
/// finiteness, unit quaternion within [`QUATERNION_TOLERANCE`].
pub fn state_from(s: StateLine, n_a: usize) -> Result<(Configuration, DVector<f64>), String> {
    let len = |name: &str, v: &[f64], n: usize| -> Result<(), String> {
        if v.len() != n {
            return Err(format!("`{name}` has length {}, expected {n}", v.len()));
        }
        if v.iter().any(|x| !x.is_finite()) {
            return Err(format!("`{name}` is not finite"));
        }
        Ok(())
    };
    len("p_b", &s.p_b, 3)?;
    len("quat_b", &s.quat_b, 4)?;
    len("q_a", &s.q_a, n_a)?;
    len("v_b", &s.v_b, 3)?;
    len("omega_b", &s.omega_b, 3)?;
    len("dq_a", &s.dq_a, n_a)?;
    let quat = Quaternion::new(s.quat_b[0], s.quat_b[1], s.quat_b[2], s.quat_b[3]);
    let norm = quat.norm();
    if (norm - 1.0).abs() > QUATERNION_TOLERANCE {
        return Err(format!(
            "`quat_b` has norm {norm}, expected 1 (order w, x, y, z)"
        ));
    }
    let q = Configuration {
        p_b: Vector3::from_column_slice(&s.p_b),
        quat_b: UnitQuaternion::new_normalize(quat),
        q_a: DVector::from_vec(s.q_a),
    };
    let nu = DVector::from_iterator(
        6 + n_a,
        s.v_b.iter().chain(&s.omega_b).chain(&s.dq_a).copied(),
    );
    Ok((q, nu))
}

fn rows(m: &DMatrix<f64>) -> Value {
    Value::from(
        (0..m.nrows())
            .map(|r| m.row(r).iter().copied().collect::<Vec<f64>>())
            .collect::<Vec<_>>(),
    )
}

fn terms_json(t: &Terms) -> Value {
    let r = &t.ee_rotation;
    json!({
        "M": rows(&t.mass),
        "c": t.coriolis.as_slice(),
        "g": t.gravity.as_slice(),
        "J": rows(&t.jacobian),
        "Jdot_nu": t.jdot_nu.as_slice(),
        "G": rows(&t.input_map),
        "ee": {
            "p": t.ee_position.as_slice(),
            "R": (0..3).map(|i| [r[(i, 0)], r[(i, 1)], r[(i, 2)]]).collect::<Vec<_>>(),
        },
    })
}
