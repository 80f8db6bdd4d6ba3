//! `weightings`: each pseudoinverse weighting crossed with each QP formulation (settings:
//! `experiments/weightings.toml`).

fn main() -> std::process::ExitCode {
    aphri_experiments::study_binary(env!("CARGO_BIN_NAME"))
}
