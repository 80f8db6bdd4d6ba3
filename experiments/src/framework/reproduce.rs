//! The command lines of `table1` and `reproduce`.

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::Parser;

use crate::framework::cli::{StudyArgs, print_outcome, study_main};
use crate::framework::error::ExperimentError;
use crate::framework::report::{RunInfo, StudyReport, report};
use crate::framework::study::{Study, run_study};
use crate::shared::files::write;
use crate::studies::envelope::Envelope;
use crate::studies::mismatch::MismatchStudy;
use crate::studies::scenario1::Scenario1;
use crate::studies::solvers::Solvers;
use crate::studies::stiffness_laws::StiffnessLaws;
use crate::studies::table1::Table1Study;
use crate::studies::weightings::Weightings;

/// `reproduce`: every study and the report.
#[derive(Debug, Parser)]
#[command(
    name = "reproduce",
    about = "Runs every study at its default size and writes DIR/REPORT.md"
)]
pub struct ReproduceArgs {
    /// The folder of the studies' settings (`<study>.toml` each).
    #[arg(long, default_value = "experiments")]
    pub configs: PathBuf,
    /// Where the report and each study's folder go.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// The shortened studies.
    #[arg(long)]
    pub quick: bool,
    /// Also copy the figures and the tables into the book's source folder
    /// (`book/src/generated/`, or the folder given) as `<study>_<file>`,
    /// with the commit they come from: the results chapters include them.
    #[arg(long, num_args = 0..=1, default_missing_value = "book/src/generated")]
    pub book: Option<PathBuf>,
}

/// The `table1` binary: the Table I campaign, whole, one slice, or a merge.
pub fn table1_main(args: &StudyArgs) -> Result<(), ExperimentError> {
    let outcome = study_main("table1", args, Table1Study::load)?;
    print_outcome("table1", &outcome, &args.out_or_default("table1"));
    Ok(())
}

/// Runs `study` whole into `out_root/<name>` and times it.
pub fn run_timed<S: Study>(study: &S, out_root: &Path) -> Result<StudyReport, ExperimentError> {
    let started = Instant::now();
    let units = study.units().len();
    let section = run_study(study, &out_root.join(study.name()), true)?;
    let wall_time_s = started.elapsed().as_secs_f64();
    eprintln!("{}: {units} units in {wall_time_s:.1} s", study.name());
    Ok(StudyReport {
        folder: study.name().to_owned(),
        section,
        wall_time_s,
        units,
    })
}

/// The `reproduce` binary.
pub fn reproduce_main(args: ReproduceArgs) -> Result<(), ExperimentError> {
    let started = Instant::now();
    let config = |name: &str| args.configs.join(format!("{name}.toml"));
    let (quick, out) = (args.quick, &args.out);
    let studies = vec![
        run_timed(&Table1Study::load(&config("table1"), quick)?, out)?,
        run_timed(&Scenario1::load(&config("scenario1"), quick)?, out)?,
        run_timed(&Weightings::load(&config("weightings"), quick)?, out)?,
        run_timed(&Envelope::load(&config("envelope"), quick)?, out)?,
        run_timed(&StiffnessLaws::load(&config("stiffness_laws"), quick)?, out)?,
        run_timed(&Solvers::load(&config("solvers"), quick)?, out)?,
        run_timed(&MismatchStudy::load(&config("mismatch"), quick)?, out)?,
    ];
    let info = RunInfo {
        wall_time_s: started.elapsed().as_secs_f64(),
        threads: rayon::current_num_threads(),
        command: std::iter::once("reproduce".to_owned())
            .chain(std::env::args().skip(1))
            .collect::<Vec<_>>()
            .join(" "),
    };
    let path = args.out.join("REPORT.md");
    write(&path, &report(&studies, &info, args.quick, &args.out))?;
    if let Some(book) = &args.book {
        copy_into_book(&studies, &args.out, book, &info)?;
    }
    eprintln!(
        "reproduce: {} studies in {:.1} s on {} threads; {}",
        studies.len(),
        info.wall_time_s,
        info.threads,
        path.display()
    );
    Ok(())
}

/// The largest CSV `--book` copies, bytes.
pub const BOOK_CSV_MAX_BYTES: u64 = 64 * 1024;

/// The book's name of a study's output `name`: `a/b.svg` becomes
/// `<study>_a_b.svg` (one flat folder, no collisions), without doubling a
/// prefix the file already has (`envelope_horizontal.svg` stays).
pub fn book_name(study: &str, name: &Path) -> String {
    let flat = name
        .components()
        .map(|c| c.as_os_str().to_string_lossy())
        .collect::<Vec<_>>()
        .join("_");
    if flat.starts_with(&format!("{study}_")) {
        flat
    } else {
        format!("{study}_{flat}")
    }
}

/// Copies each study's figures and its markdown and CSV tables into
/// `book` as `<study>_<file>`, and a provenance line per study.
fn copy_into_book(
    studies: &[StudyReport],
    out: &Path,
    book: &Path,
    info: &RunInfo,
) -> Result<(), ExperimentError> {
    std::fs::create_dir_all(book).map_err(|e| ExperimentError::io(book, e))?;
    let commit = std::process::Command::new("git")
        .args(["rev-parse", "--short", "HEAD"])
        .output()
        .ok()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_owned())
        .unwrap_or_default();
    for s in studies {
        // The markdown tables and the CSVs small enough for a book (per-run
        // traces stay in the output folder).
        let tables = s.section.files.iter().filter(|f| {
            let ext = f.extension().and_then(|e| e.to_str()).unwrap_or("");
            ext == "md"
                || ext == "csv"
                    && std::fs::metadata(out.join(&s.folder).join(f))
                        .is_ok_and(|m| m.len() <= BOOK_CSV_MAX_BYTES)
        });
        for name in s.section.figures.iter().map(|f| &f.path).chain(tables) {
            let from = out.join(&s.folder).join(name);
            let to = book.join(book_name(&s.folder, name));
            std::fs::copy(&from, &to).map_err(|e| ExperimentError::io(&to, e))?;
        }
        write(
            &book.join(format!("{}_provenance.md", s.folder)),
            &format!(
                "Generated by `{}` at commit `{commit}`: {} units in {:.1} s on {} threads.\n",
                info.command, s.units, s.wall_time_s, info.threads
            ),
        )?;
    }
    Ok(())
}
