//! `aphri qp replay FILE --solver NAME`: solves a recorded QP sequence (JSON
//! lines, see `aphri_qp::read_sequence`) in order, warm-started as in a
//! control loop, and prints one JSON object with the timing and accuracy.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use aphri::model::place::located;
use aphri::qp::{RecordError, SolverRegistry, SolverSettings, read_sequence, replay_repeated};

/// Arguments of `aphri qp`.
#[derive(Debug, clap::Args)]
pub struct QpArgs {
    /// What to do.
    #[command(subcommand)]
    pub command: QpCommand,
}

/// Subcommands of `aphri qp`.
#[derive(Debug, clap::Subcommand)]
pub enum QpCommand {
    /// Solve a recorded sequence in order and print timing and accuracy as JSON.
    Replay(ReplayArgs),
}

/// Arguments of `aphri qp replay`.
#[derive(Debug, clap::Args)]
pub struct ReplayArgs {
    /// Recorded QP sequence (JSON lines).
    pub file: PathBuf,
    /// Solver, by its registered name: active-set, clarabel, osqp or psfl.
    #[arg(long, default_value = "active-set", value_parser = registered_solver)]
    pub solver: String,
    /// Solver settings: the path of a JSON file in the `SolverSettings`
    /// format, e.g. holding `{"active-set": {"max_iterations": 100}}`;
    /// defaults otherwise.
    #[arg(long, value_name = "FILE")]
    pub settings: Option<PathBuf>,
    /// Passes over the sequence, the warm start carried across; the
    /// statistics are over every solve of every pass. As many passes again,
    /// each timed as a whole, give `best_pass_ns_per_solve`.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    pub passes: u32,
}

/// Accepts a name registered in [`SolverRegistry::with_builtins`]; the
/// error lists the registered names.
fn registered_solver(name: &str) -> Result<String, String> {
    let registry = SolverRegistry::with_builtins();
    match registry.contains(name) {
        true => Ok(name.to_owned()),
        false => Err(format!(
            "unknown solver {name:?} (registered: {})",
            registry.names().collect::<Vec<_>>().join(", ")
        )),
    }
}

/// Runs the subcommand: exit code 0 on success, 1 on bad input or failure.
pub fn run(args: QpArgs) -> ExitCode {
    match args.command {
        QpCommand::Replay(args) => match replay_file(&args) {
            Ok(json) => {
                println!("{json}");
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("aphri qp replay: {e}");
                ExitCode::FAILURE
            }
        },
    }
}

/// A recorded sequence's error as `file:line: key: what`.
fn record_error(file: &Path, e: RecordError) -> String {
    let file = file.display().to_string();
    match e {
        RecordError::Io { .. } | RecordError::Empty { .. } => e.to_string(),
        RecordError::Json { line, reason } => located(
            &file,
            Some(line),
            "",
            &format!("not a JSON object: {reason}"),
        ),
        RecordError::MissingKey { line, key } => {
            located(&file, Some(line), key, "required, but missing")
        }
        RecordError::BadValue { line, key, reason } => located(&file, Some(line), key, &reason),
        RecordError::Problem { line, source } => {
            located(&file, Some(line), "", &source.to_string())
        }
    }
}

/// The solver settings file's error as `file:line: what`.
fn settings_error(file: &Path, e: &serde_json::Error) -> String {
    let message = e.to_string();
    let what = match message.rfind(" at line ") {
        Some(i) => format!("{} (column {})", &message[..i], e.column()),
        None => message,
    };
    let line = (e.line() > 0).then_some(e.line());
    located(&file.display().to_string(), line, "", &what)
}

fn replay_file(args: &ReplayArgs) -> Result<String, String> {
    let settings = match &args.settings {
        None => SolverSettings::default(),
        Some(path) => {
            let text =
                std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
            serde_json::from_str(&text).map_err(|e| settings_error(path, &e))?
        }
    };
    let seq = read_sequence(&args.file).map_err(|e| record_error(&args.file, e))?;
    let registry = SolverRegistry::with_builtins();
    let mut solver = registry
        .build(&args.solver, &settings)
        .map_err(|e| e.to_string())?;
    let passes = usize::try_from(args.passes).map_err(|e| e.to_string())?;
    let report = replay_repeated(&seq, &mut solver, passes).map_err(|e| e.to_string())?;
    serde_json::to_string(&report).map_err(|e| e.to_string())
}
