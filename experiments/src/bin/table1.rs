//! `table1`: the paper's Table I campaign (settings: `experiments/table1.toml`).

fn main() -> std::process::ExitCode {
    aphri_experiments::study_binary(env!("CARGO_BIN_NAME"))
}
