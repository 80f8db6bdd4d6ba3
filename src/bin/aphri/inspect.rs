//! `aphri inspect MODEL.toml [--describe]`: evaluate the dynamics of a model
//! at states read as JSON lines on stdin, or describe what the loader understood.
//!
//! Input, one state per line:
//! `{"p_b":[3], "quat_b":[w,x,y,z], "q_a":[n_a], "v_b":[3], "omega_b":[3], "dq_a":[n_a]}`.
//! Output, exactly one JSON object per input line, in input order: for a
//! good line `M`, `c`, `g`, `J`, `Jdot_nu`, `G` (matrices as arrays of rows)
//! and `ee` (`p`, `R` as rows); for a bad one (blank, not UTF-8, longer than
//! [`MAX_LINE_BYTES`](crate::lines::MAX_LINE_BYTES), bad JSON, unknown or missing field, wrong length,
//! non-finite number, quaternion not of unit norm within 1e-6)
//! `{"error": "line N: what", "line": N}`, also written to stderr. The
//! remaining lines are still processed and the exit code is then 2. A model
//! that cannot be loaded gives exit code 1.

use std::io::{BufRead, Write};
use std::path::{Component, Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;

use aphri::model::{
    Configuration, Dynamics, Model, QUATERNION_TOLERANCE, RigidBodyDynamics, Terms,
};
use nalgebra::{DMatrix, DVector, Quaternion, UnitQuaternion, Vector3};
use serde_json::{Value, json};

use crate::fields;
use crate::lines::{LineReader, error_answer};

/// Arguments of `aphri inspect`.
#[derive(Debug, clap::Args)]
pub struct InspectArgs {
    /// Model manifest (TOML).
    pub model: PathBuf,
    /// Print what the loader understood (one JSON object) instead of reading states.
    #[arg(long)]
    pub describe: bool,
}

/// The fields of a state (an input line here, the `state` of `aphri
/// control --stdio`).
const STATE_FIELDS: [&str; 6] = ["p_b", "quat_b", "q_a", "v_b", "omega_b", "dq_a"];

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

/// Answers every line; returns how many lines were bad.
fn evaluate_lines(
    model: Model,
    input: impl BufRead,
    out: &mut impl Write,
) -> std::io::Result<usize> {
    let n_a = model.n_a();
    let mut dynamics = RigidBodyDynamics::new(Arc::new(model));
    let mut terms = Terms::new(dynamics.dims());
    let mut reader = LineReader::new(input);
    let mut bad = 0;
    while let Some((number, line)) = reader.next_line()? {
        let answer = line
            .map_err(|e| e.to_string())
            .and_then(|text| {
                let (q, nu) = state_from(&fields::parse(text)?, "", n_a)?;
                dynamics
                    .terms(&q, &nu, &mut terms)
                    .map_err(|e| e.to_string())
            })
            .map(|()| terms_json(&terms))
            .unwrap_or_else(|message| {
                bad += 1;
                eprintln!("aphri inspect: line {number}: {message}");
                error_answer(number, &message)
            });
        writeln!(out, "{answer}")?;
        out.flush()?;
    }
    Ok(bad)
}

/// The configuration and velocity of the state object `value` (at `path`
/// in its line, "" for the whole line), checked: fields, lengths,
/// finiteness, unit quaternion within [`QUATERNION_TOLERANCE`].
pub fn state_from(
    value: &Value,
    path: &str,
    n_a: usize,
) -> Result<(Configuration, DVector<f64>), String> {
    let s = fields::object(value, path, &STATE_FIELDS)?;
    let vector = |name: &str, n: usize| fields::numbers(s, path, name, n);
    let p_b = vector("p_b", 3)?;
    let quat_b = vector("quat_b", 4)?;
    let q_a = vector("q_a", n_a)?;
    let v_b = vector("v_b", 3)?;
    let omega_b = vector("omega_b", 3)?;
    let dq_a = vector("dq_a", n_a)?;
    let quat = Quaternion::new(quat_b[0], quat_b[1], quat_b[2], quat_b[3]);
    let norm = quat.norm();
    if (norm - 1.0).abs() > QUATERNION_TOLERANCE {
        return Err(format!(
            "`{}` has norm {norm}, expected 1 (order w, x, y, z)",
            fields::join(path, "quat_b")
        ));
    }
    let q = Configuration {
        p_b: Vector3::from_column_slice(&p_b),
        quat_b: UnitQuaternion::new_normalize(quat),
        q_a: DVector::from_vec(q_a),
    };
    let nu = DVector::from_iterator(6 + n_a, v_b.into_iter().chain(omega_b).chain(dq_a));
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
