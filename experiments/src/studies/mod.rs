//! The studies, one folder each, and [`STUDIES`], the one list that
//! registers them. Each implements [`crate::Study`]; its binary
//! (`src/bin/<name>.rs`, one line) and `reproduce` find it in the list.

use crate::framework::registry::Registered;

pub mod envelope;
pub mod mismatch;
pub mod scenario1;
pub mod solvers;
pub mod stiffness_laws;
pub mod table1;
pub mod weightings;

/// Every study, in the order `reproduce` runs them and the report shows
/// their sections. Adding a study is one line here (and its `pub mod`).
pub const STUDIES: &[Registered] = &[
    Registered::of::<table1::Table1Study>(),
    Registered::of::<scenario1::Scenario1>(),
    Registered::of::<weightings::Weightings>(),
    Registered::of::<envelope::Envelope>(),
    Registered::of::<stiffness_laws::StiffnessLaws>(),
    Registered::of::<solvers::Solvers>(),
    Registered::of::<mismatch::MismatchStudy>(),
];

#[cfg(test)]
mod tests {
    use super::STUDIES;

    #[test]
    fn the_studies_run_in_the_reports_order() {
        let names: Vec<&str> = STUDIES.iter().map(|s| s.name).collect();
        assert_eq!(
            names,
            [
                "table1",
                "scenario1",
                "weightings",
                "envelope",
                "stiffness_laws",
                "solvers",
                "mismatch"
            ]
        );
    }

    /// A registered study has its binary (`src/bin/<name>.rs`) and its
    /// settings (`<name>.toml`); every binary but `reproduce` is registered.
    #[test]
    fn every_study_has_a_binary_and_settings_and_every_binary_a_study() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let mut binaries: Vec<String> = std::fs::read_dir(dir.join("src/bin"))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "rs"))
            .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
            .filter(|name| name != "reproduce")
            .collect();
        binaries.sort();
        let mut names: Vec<String> = STUDIES.iter().map(|s| s.name.to_owned()).collect();
        names.sort();
        assert_eq!(binaries, names);
        for s in STUDIES {
            let settings = dir.join(format!("{}.toml", s.name));
            assert!(settings.is_file(), "{}", settings.display());
        }
    }
}
