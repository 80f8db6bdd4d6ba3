//! `envelope`: the stability limit against the push direction (settings:
//! `experiments/envelope.toml`).

fn main() -> std::process::ExitCode {
    aphri_experiments::study_binary(env!("CARGO_BIN_NAME"))
}
