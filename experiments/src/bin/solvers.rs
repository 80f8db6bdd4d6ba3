//! `solvers`: one closed loop recorded with the active set, replayed
//! through every solver, and every solver's own closed loop (settings:
//! `experiments/solvers.toml`).

fn main() -> std::process::ExitCode {
    aphri_experiments::study_binary(env!("CARGO_BIN_NAME"))
}
