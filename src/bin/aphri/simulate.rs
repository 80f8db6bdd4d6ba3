//! `aphri simulate SCENARIO.toml --out DIR [--force]`: runs a scenario and
//! writes `DIR/log.csv` (one row per recorded control step, columns
//! `name[unit]`), `DIR/summary.json` and `DIR/scenario.toml` (the scenario
//! with every default written out). An unstable run is a result (exit code
//! 0, `"status": "unstable"` with its reason); a scenario that cannot be run
//! gives exit code 1.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use aphri::sim::{Scenario, SimError};
use indicatif::{ProgressBar, ProgressStyle};

/// Arguments of `aphri simulate`.
#[derive(Debug, clap::Args)]
pub struct SimulateArgs {
    /// The scenario file (TOML).
    pub scenario: PathBuf,
    /// Output directory (created; must be empty unless `--force`).
    #[arg(long, default_value = "out/simulate")]
    pub out: PathBuf,
    /// Write into a non-empty output directory, replacing its files.
    #[arg(long)]
    pub force: bool,
}

/// Runs the subcommand.
pub fn run(args: SimulateArgs) -> ExitCode {
    match simulate(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("aphri simulate: {e}");
            ExitCode::from(1)
        }
    }
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> SimError + '_ {
    move |e| SimError::Io {
        path: path.to_path_buf(),
        reason: e.to_string(),
    }
}

fn prepare_out(dir: &Path, force: bool) -> Result<(), SimError> {
    if dir.exists() {
        let non_empty = std::fs::read_dir(dir).map_err(io(dir))?.next().is_some();
        if non_empty && !force {
            return Err(SimError::Io {
                path: dir.to_path_buf(),
                reason: "the output directory is not empty (use --force to write into it)".into(),
            });
        }
    } else {
        std::fs::create_dir_all(dir).map_err(io(dir))?;
    }
    Ok(())
}

fn simulate(args: &SimulateArgs) -> Result<(), SimError> {
    let scenario = Scenario::from_file(&args.scenario)?;
    let mut sim = scenario.build()?;
    prepare_out(&args.out, args.force)?;
    let steps = sim.settings().control_steps() as u64;
    // indicatif draws only on a terminal: nothing on a pipe.
    let bar = ProgressBar::new(steps);
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} steps, {elapsed} ({eta} left)")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let start = std::time::Instant::now();
    let result = loop {
        if let Some(r) = sim.step() {
            break r;
        }
        if sim.stats().steps() % 100 == 0 {
            bar.set_position(sim.stats().steps() as u64);
        }
    };
    bar.finish_and_clear();
    let mut stats = sim.stats().clone();
    stats.set_wall_time(start.elapsed().as_secs_f64());
    let summary = stats.summary(&result);

    let log = args.out.join("log.csv");
    sim.recording().write_csv_file(&log)?;
    let path = args.out.join("summary.json");
    let json = serde_json::to_string_pretty(&summary).map_err(|e| SimError::Io {
        path: path.clone(),
        reason: e.to_string(),
    })?;
    std::fs::write(&path, json + "\n").map_err(io(&path))?;
    let path = args.out.join("scenario.toml");
    std::fs::write(&path, scenario.resolved_toml()?).map_err(io(&path))?;
    println!(
        "{}: {} after {:.3} s{}; max e'e {:.3e}, peak tilt {:.2} deg, {:.0}x real time",
        args.scenario.display(),
        serde_json::to_value(summary.status)
            .ok()
            .and_then(|v| v.as_str().map(str::to_owned))
            .unwrap_or_default(),
        summary.duration_s,
        if summary.reason.is_empty() {
            String::new()
        } else {
            format!(" ({})", summary.reason)
        },
        summary.max_sq_error,
        summary.peak_tilt_deg,
        summary.realtime_factor,
    );
    Ok(())
}
