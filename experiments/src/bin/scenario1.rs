//! `scenario1`: the paper's scenario 1 (Sec. IV-B, Figs. 4-8) per scheme
//! (settings: `experiments/scenario1.toml`).

fn main() -> std::process::ExitCode {
    aphri_experiments::study_binary(env!("CARGO_BIN_NAME"))
}
