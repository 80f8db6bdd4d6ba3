//! The command lines of `table1` and `reproduce`.

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::Parser;

use crate::campaign::{Campaign, Options, run_campaign};
use crate::error::ExperimentError;
use crate::figures::{self, Figure};
use crate::output::{write, write_table1};
use crate::report::{RunInfo, report};
use crate::settings::Table1Settings;

/// The default settings file, relative to the working directory (the workspace root).
pub const DEFAULT_CONFIG: &str = "experiments/table1.toml";

/// `table1`: the Table I campaign.
#[derive(Debug, Parser)]
#[command(
    name = "table1",
    about = "The paper's Table I: max e_E'e_E per scheme and push amplitude, and each scheme's limit"
)]
pub struct Table1Args {
    /// The settings.
    #[arg(long, default_value = DEFAULT_CONFIG)]
    pub config: PathBuf,
    /// Where the tables go.
    #[arg(long, default_value = "out/table1")]
    pub out: PathBuf,
    /// The shortened campaign of the settings' `[quick]`.
    #[arg(long)]
    pub quick: bool,
}

/// `reproduce`: every experiment and the report.
#[derive(Debug, Parser)]
#[command(
    name = "reproduce",
    about = "Runs every experiment (today: table1) and writes DIR/REPORT.md"
)]
pub struct ReproduceArgs {
    /// The Table I settings.
    #[arg(long, default_value = DEFAULT_CONFIG)]
    pub table1: PathBuf,
    /// Where the report and each experiment's folder go.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// The shortened campaigns.
    #[arg(long)]
    pub quick: bool,
}

/// Runs table1 with `settings` from `config` into `out`, calls the figure
/// hooks; the campaign and the figures (paths relative to `out`).
pub fn table1(
    config: &Path,
    out: &Path,
    quick: bool,
) -> Result<(Campaign, Table1Settings, Vec<Figure>), ExperimentError> {
    let text = std::fs::read_to_string(config).map_err(|e| ExperimentError::io(config, e))?;
    let settings = Table1Settings::from_str(&text, config)?;
    let campaign = run_campaign(
        &settings,
        config,
        Options {
            quick,
            progress: true,
        },
    )?;
    write_table1(&campaign, out, &text, settings.output.runs)?;
    let figures = figures::draw(&figures::hooks(), &campaign, out)?;
    Ok((campaign, settings, figures))
}

/// The `table1` binary.
pub fn table1_main(args: Table1Args) -> Result<(), ExperimentError> {
    let (campaign, _, _) = table1(&args.config, &args.out, args.quick)?;
    for note in &campaign.results.notes {
        eprintln!("note: {note}");
    }
    eprintln!(
        "table1: {} runs in {:.1} s on {} threads, into {}",
        campaign.results.runs(),
        campaign.wall_time_s,
        campaign.threads,
        args.out.display()
    );
    Ok(())
}

/// The `reproduce` binary.
pub fn reproduce_main(args: ReproduceArgs) -> Result<(), ExperimentError> {
    let started = Instant::now();
    let dir = args.out.join("table1");
    let (campaign, settings, figures) = table1(&args.table1, &dir, args.quick)?;
    let figures: Vec<Figure> = figures
        .into_iter()
        .map(|f| Figure {
            path: Path::new("table1").join(f.path),
            caption: f.caption,
        })
        .collect();
    let info = RunInfo {
        wall_time_s: started.elapsed().as_secs_f64(),
        threads: campaign.threads,
        command: std::iter::once("reproduce".to_owned())
            .chain(std::env::args().skip(1))
            .collect::<Vec<_>>()
            .join(" "),
    };
    let path = args.out.join("REPORT.md");
    write(&path, &report(&campaign, &settings.report, &figures, &info))?;
    eprintln!(
        "reproduce: {} runs in {:.1} s on {} threads; {}",
        campaign.results.runs(),
        info.wall_time_s,
        info.threads,
        path.display()
    );
    Ok(())
}
