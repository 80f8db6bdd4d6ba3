//! `aphri simulate SCENARIO.toml --out DIR [--force]`: runs a scenario and
//! writes `DIR/log.csv` (one row per recorded control step, columns
//! `name[unit]`, streamed as the run goes), `DIR/summary.json` (the
//! run's figures: the same bytes for the same scenario), `DIR/timing.json`
//! (the measured wall times, which differ from run to run),
//! `DIR/scenario.toml` (the scenario with its defaults written out) and the
//! default figures in `DIR/plots/` ([`plots::FILES`], from the rows kept in
//! memory: bounded, whatever the duration). An unstable run is a result
//! (exit code 0, `"status": "unstable"` with its reason); a scenario that
//! cannot be run or whose files cannot be written gives exit code 1.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use aphri::plot::PlotError;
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

/// Why `aphri simulate` failed.
#[derive(Debug, thiserror::Error)]
enum SimulateError {
    /// The scenario could not be read, built or written out.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// A figure could not be made or written.
    #[error("{}: {source}", path.display())]
    Plot {
        /// The figure's file.
        path: PathBuf,
        /// What went wrong.
        source: PlotError,
    },
    /// A column a figure needs is not in the recording.
    #[error("{}: the recording has no column `{column}`", path.display())]
    MissingColumn {
        /// The figure's file.
        path: PathBuf,
        /// The column, with its unit.
        column: String,
    },
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> SimError + '_ {
    move |e| SimError::Io {
        path: path.to_path_buf(),
        reason: e.to_string(),
    }
}

/// The files `aphri simulate` writes into `DIR` besides `plots/`.
const FILES: [&str; 4] = ["log.csv", "summary.json", "timing.json", "scenario.toml"];

fn prepare_out(dir: &Path, force: bool) -> Result<(), SimError> {
    if dir.exists() {
        let non_empty = std::fs::read_dir(dir).map_err(io(dir))?.next().is_some();
        if non_empty && !force {
            return Err(SimError::Io {
                path: dir.to_path_buf(),
                reason: "the output directory is not empty (use --force to write into it)".into(),
            });
        }
        remove_owned(dir)?;
    } else {
        std::fs::create_dir_all(dir).map_err(io(dir))?;
    }
    Ok(())
}

/// Removes what an earlier run wrote into `dir` (its files, its figures,
/// `plots/` once empty), so that nothing of it outlives a run that writes
/// less; any other file stays.
fn remove_owned(dir: &Path) -> Result<(), SimError> {
    let remove = |path: &Path| match std::fs::remove_file(path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(io(path)(e)),
        _ => Ok(()),
    };
    for file in FILES {
        remove(&dir.join(file))?;
    }
    let plots = dir.join("plots");
    if plots.is_dir() {
        for file in plots::FILES {
            remove(&plots.join(file))?;
        }
        if std::fs::read_dir(&plots)
            .map_err(io(&plots))?
            .next()
            .is_none()
        {
            std::fs::remove_dir(&plots).map_err(io(&plots))?;
        }
    }
    Ok(())
}

fn simulate(args: &SimulateArgs) -> Result<(), SimulateError> {
    let begin = std::time::Instant::now();
    let scenario = Scenario::from_file(&args.scenario)?;
    let mut sim = scenario.build()?;
    prepare_out(&args.out, args.force)?;
    sim.log_to_file(&args.out.join("log.csv"))?;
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
            if let Some(e) = sim.log_error() {
                bar.finish_and_clear();
                return Err(e.into());
            }
        }
    };
    sim.finish_log()?;
    bar.finish_and_clear();
    let mut stats = sim.stats().clone();
    stats.set_wall_time(start.elapsed().as_secs_f64());
    let summary = stats.summary(&result);

    let path = args.out.join("summary.json");
    let json = serde_json::to_string_pretty(&summary).map_err(|e| SimError::Io {
        path: path.clone(),
        reason: e.to_string(),
    })?;
    std::fs::write(&path, json + "\n").map_err(io(&path))?;
    let path = args.out.join("timing.json");
    let json = serde_json::to_string_pretty(&summary.timing).map_err(|e| SimError::Io {
        path: path.clone(),
        reason: e.to_string(),
    })?;
    std::fs::write(&path, json + "\n").map_err(io(&path))?;
    let path = args.out.join("scenario.toml");
    std::fs::write(&path, scenario.resolved_toml()?).map_err(io(&path))?;
    let bounds = plots::Bounds::of(sim.controller());
    plots::write(
        &args.out.join("plots"),
        sim.recording(),
        &bounds,
        &plots::phases(&scenario),
    )?;
    let end_to_end = summary.duration_s / begin.elapsed().as_secs_f64();
    println!(
        "{}: {} after {:.3} s{}; max e'e {:.3e}, peak tilt {:.2} deg; {:.0}x real time \
         simulating (the log included), {:.0}x end to end (the figures included)",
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
        summary.timing.realtime_factor,
        end_to_end,
    );
    Ok(())
}

/// The default figures of a run, from its recording.
mod plots {
    use std::path::{Path, PathBuf};

    use aphri::control::Controller;
    use aphri::model::RigidBodyDynamics;
    use aphri::plot::{Axis, Figure, Panel, Phase, Series, TimeSeries};
    use aphri::qp::InputSolver;
    use aphri::sim::{HumanSettings, Recording, Scenario};
    use nalgebra::{Quaternion, UnitQuaternion};

    use super::{SimulateError, io};

    /// The files written into `DIR/plots/`.
    pub const FILES: [&str; 6] = [
        "ee_position.svg",
        "orientation_error.svg",
        "thrusts.svg",
        "rotor_speeds.svg",
        "base_attitude.svg",
        "human_wrench.svg",
    ];

    /// The bounds drawn as dashed lines.
    pub struct Bounds {
        /// Rotors.
        n_p: usize,
        /// The controller's thrust bounds, per rotor, N.
        thrust_lower: Vec<f64>,
        thrust_upper: Vec<f64>,
        /// The model's rotor speed limits, rev/s.
        speed_min: f64,
        speed_max: f64,
    }

    impl Bounds {
        /// The thrust bounds the controller respects and the rotor speed
        /// limits of its model.
        pub fn of<S: InputSolver>(controller: &Controller<RigidBodyDynamics, S>) -> Self {
            let model = controller.dynamics().model();
            let n_p = model.n_p();
            let limits = controller.limits();
            let params = model.rotor_params();
            Self {
                n_p,
                thrust_lower: limits.input_lower.iter().take(n_p).copied().collect(),
                thrust_upper: limits.input_upper.iter().take(n_p).copied().collect(),
                speed_min: params.speed_min,
                speed_max: params.speed_max,
            }
        }
    }

    /// The phases of a phased human input, for shading (none for any other).
    pub fn phases(scenario: &Scenario) -> Vec<Phase> {
        match &scenario.spec.human {
            HumanSettings::Phased(p) => p
                .phases
                .iter()
                .map(|ph| Phase::new(ph.name.clone(), ph.start, ph.end))
                .collect(),
            _ => Vec::new(),
        }
    }

    /// Reads the recording's columns for the figure at `path`.
    struct Columns<'a> {
        rec: &'a Recording,
        path: PathBuf,
        t: Vec<f64>,
    }

    impl Columns<'_> {
        fn get(&self, column: &str) -> Result<Vec<f64>, SimulateError> {
            self.rec
                .column(column)
                .map(Iterator::collect)
                .ok_or_else(|| SimulateError::MissingColumn {
                    path: self.path.clone(),
                    column: column.to_owned(),
                })
        }

        /// The series `name` of column `column` against time.
        fn series(&self, name: &str, column: &str) -> Result<Series, SimulateError> {
            Ok(Series::new(name, self.t.clone(), self.get(column)?))
        }
    }

    /// One limit line per distinct value, labelled `what`, or `what (rotor k)`
    /// when the rotors differ.
    fn limits(mut panel: Panel, what: &str, values: &[f64]) -> Panel {
        let same = values.windows(2).all(|w| w[0] == w[1]);
        for (k, &v) in values.iter().enumerate() {
            if same && k > 0 {
                break;
            }
            let label = if same {
                what.to_owned()
            } else {
                format!("{what} (rotor {})", k + 1)
            };
            panel = panel.limit(label, v);
        }
        panel
    }

    /// Writes the figures of [`FILES`] into `dir` (created); nothing when
    /// nothing was recorded.
    pub fn write(
        dir: &Path,
        rec: &Recording,
        bounds: &Bounds,
        phases: &[Phase],
    ) -> Result<(), SimulateError> {
        if rec.is_empty() {
            return Ok(());
        }
        std::fs::create_dir_all(dir).map_err(io(dir))?;
        let mut cols = Columns {
            rec,
            path: dir.to_path_buf(),
            t: Vec::new(),
        };
        cols.t = cols.get("t[s]")?;
        let rotors = 1..=bounds.n_p;
        let figures = [
            ee_position(&cols),
            orientation_error(&cols),
            thrusts(&cols, bounds, rotors.clone()),
            rotor_speeds(&cols, bounds, rotors),
            base_attitude(&cols),
            human_wrench(&cols),
        ];
        for (file, figure) in FILES.iter().zip(figures) {
            let path = dir.join(file);
            let mut figure = figure.map_err(|e| match e {
                SimulateError::MissingColumn { column, .. } => SimulateError::MissingColumn {
                    path: path.clone(),
                    column,
                },
                e => e,
            })?;
            figure.phases = phases.to_vec();
            figure
                .write(&path)
                .map_err(|source| SimulateError::Plot { path, source })?;
        }
        Ok(())
    }

    fn ee_position(c: &Columns) -> Result<TimeSeries, SimulateError> {
        let mut fig = TimeSeries::new("EE position: desired, reference, actual");
        for a in ["x", "y", "z"] {
            let unit = "[m]";
            fig = fig.panel(
                Panel::new(Axis::new(format!("EE {a}"), "m"))
                    .series(c.series("desired", &format!("desired_{a}{unit}"))?)
                    .series(c.series("reference", &format!("reference_{a}{unit}"))?)
                    .series(c.series("actual", &format!("ee_{a}{unit}"))?),
            );
        }
        Ok(fig)
    }

    fn orientation_error(c: &Columns) -> Result<TimeSeries, SimulateError> {
        let mut panel = Panel::new(Axis::new("orientation error e_r", "rad"));
        for a in ["x", "y", "z"] {
            panel = panel.series(c.series(&format!("e_r{a}"), &format!("e_r{a}[rad]"))?);
        }
        Ok(TimeSeries::new("EE orientation error, reference against actual").panel(panel))
    }

    fn thrusts(
        c: &Columns,
        b: &Bounds,
        rotors: std::ops::RangeInclusive<usize>,
    ) -> Result<TimeSeries, SimulateError> {
        let mut commanded = Panel::new(Axis::new("commanded thrust", "N"));
        let mut applied = Panel::new(Axis::new("applied thrust", "N"));
        for k in rotors {
            let name = format!("rotor {k}");
            commanded = commanded.series(c.series(&name, &format!("u_{k}[N]"))?);
            applied = applied.series(c.series(&name, &format!("applied_{k}[N]"))?);
        }
        let bound = |p: Panel| {
            let p = limits(p, "thrust min", &b.thrust_lower);
            limits(p, "thrust max", &b.thrust_upper)
        };
        Ok(TimeSeries::new("Rotor thrusts and the controller's bounds")
            .panel(bound(commanded))
            .panel(bound(applied)))
    }

    fn rotor_speeds(
        c: &Columns,
        b: &Bounds,
        rotors: std::ops::RangeInclusive<usize>,
    ) -> Result<TimeSeries, SimulateError> {
        let mut panel = Panel::new(Axis::new("rotor speed", "rev/s"));
        for k in rotors {
            panel = panel.series(c.series(&format!("rotor {k}"), &format!("w_{k}[rev/s]"))?);
        }
        let panel = panel
            .limit("speed min", b.speed_min)
            .limit("speed max", b.speed_max);
        Ok(TimeSeries::new("Rotor speeds and their limits").panel(panel))
    }

    fn base_attitude(c: &Columns) -> Result<TimeSeries, SimulateError> {
        let [w, x, y, z] = ["w", "x", "y", "z"].map(|a| c.get(&format!("quat_b_{a}[1]")));
        let (w, x, y, z) = (w?, x?, y?, z?);
        let (roll, pitch): (Vec<f64>, Vec<f64>) = w
            .iter()
            .zip(&x)
            .zip(&y)
            .zip(&z)
            .map(|(((&w, &x), &y), &z)| {
                // R = Rz(yaw) Ry(pitch) Rx(roll), the scenario's convention.
                let (r, p, _) =
                    UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)).euler_angles();
                (r.to_degrees(), p.to_degrees())
            })
            .unzip();
        let panel = Panel::new(Axis::new("base attitude", "deg"))
            .series(Series::new("roll", c.t.clone(), roll))
            .series(Series::new("pitch", c.t.clone(), pitch));
        Ok(TimeSeries::new("Base roll and pitch").panel(panel))
    }

    fn human_wrench(c: &Columns) -> Result<TimeSeries, SimulateError> {
        let mut panel = Panel::new(Axis::new("human force (world frame)", "N"));
        for a in ["x", "y", "z"] {
            panel = panel.series(c.series(&format!("f_{a}"), &format!("w_h_f{a}[N]"))?);
        }
        Ok(TimeSeries::new("Human force at the EE").panel(panel))
    }
}
