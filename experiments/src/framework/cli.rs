//! The command line every study binary shares: settings, output folder,
//! `--quick`, `--shard K/N` and the `merge` subcommand.

use std::path::{Path, PathBuf};

use clap::{Parser, Subcommand};

use crate::framework::error::ExperimentError;
use crate::framework::section::Section;
use crate::framework::shard::{Shard, merge, run_shard};
use crate::framework::study::{Study, run_study};

/// The arguments of a study binary (`envelope`, `scenario1`, ...).
#[derive(Debug, Parser)]
pub struct StudyArgs {
    /// The settings (default `experiments/<study>.toml`, from the workspace root).
    #[arg(long, global = true)]
    pub config: Option<PathBuf>,
    /// Where the outputs go (default `out/<study>`).
    #[arg(long, global = true)]
    pub out: Option<PathBuf>,
    /// The shortened study of the settings' `[quick]`.
    #[arg(long, global = true)]
    pub quick: bool,
    /// Run only the K-th of N deterministic slices of the units and write
    /// the partial result `<study>.shard-K-of-N.json` into the output folder.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<Shard>,
    /// What to do instead of running.
    #[command(subcommand)]
    pub command: Option<StudyCommand>,
}

/// A study binary's subcommands.
#[derive(Debug, Subcommand)]
pub enum StudyCommand {
    /// Combine the partial results of `--shard K/N` runs (all N, each once,
    /// made with the same settings and `--quick`) into the outputs of an
    /// unsharded run.
    Merge {
        /// The partial files.
        #[arg(required = true)]
        files: Vec<PathBuf>,
    },
}

impl StudyArgs {
    /// The settings file of study `name`.
    pub fn config_or_default(&self, name: &str) -> PathBuf {
        self.config
            .clone()
            .unwrap_or_else(|| PathBuf::from(format!("experiments/{name}.toml")))
    }

    /// The output folder of study `name`.
    pub fn out_or_default(&self, name: &str) -> PathBuf {
        self.out
            .clone()
            .unwrap_or_else(|| Path::new("out").join(name))
    }
}

/// What a study binary did.
#[derive(Debug)]
pub enum Outcome {
    /// Every unit ran; the outputs are written.
    Complete(Section),
    /// One slice ran; its partial result is at this path.
    Partial(PathBuf),
}

/// Runs study `S`'s binary: loads it ([`Study::load`] of the settings,
/// `--quick`), then runs it whole, runs one slice, or merges slices.
pub fn study_main<S: Study>(args: &StudyArgs) -> Result<Outcome, ExperimentError> {
    let config = args.config_or_default(S::NAME);
    let out = args.out_or_default(S::NAME);
    let study = S::load(&config, args.quick)?;
    match (&args.command, args.shard) {
        (Some(StudyCommand::Merge { files }), None) => {
            Ok(Outcome::Complete(merge(&study, files, &out)?))
        }
        (Some(StudyCommand::Merge { .. }), Some(_)) => Err(ExperimentError::Shard {
            file: out,
            reason: "`merge` takes the partial files, not `--shard`".into(),
        }),
        (None, Some(shard)) => Ok(Outcome::Partial(run_shard(&study, shard, &out, true)?)),
        (None, None) => Ok(Outcome::Complete(run_study(&study, &out, true)?)),
    }
}

/// Prints what [`study_main`] did on stderr.
pub fn print_outcome(name: &str, outcome: &Outcome, out: &Path) {
    match outcome {
        Outcome::Complete(section) => eprintln!(
            "{name}: {} figures, {} tables into {}",
            section.figures.len(),
            section.files.len(),
            out.display()
        ),
        Outcome::Partial(path) => eprintln!("{name}: partial result {}", path.display()),
    }
}
