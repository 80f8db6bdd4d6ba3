//! `mismatch`: the Monte Carlo over perturbed plants, Table I's limit per
//! sample and scheme (settings: `experiments/mismatch.toml`).

fn main() -> std::process::ExitCode {
    aphri_experiments::study_binary(env!("CARGO_BIN_NAME"))
}
