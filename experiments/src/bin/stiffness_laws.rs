//! `stiffness_laws`: drag the EE out of the region and let go, for every
//! stiffness law x anchor x region (settings: `experiments/stiffness_laws.toml`).

fn main() -> std::process::ExitCode {
    aphri_experiments::study_binary(env!("CARGO_BIN_NAME"))
}
