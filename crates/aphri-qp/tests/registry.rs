//! Solvers by name: the built-ins register themselves, a user's solver
//! registers the same way, and settings keep a section per user solver.
#![allow(clippy::unwrap_used, missing_docs)]

use aphri_qp::{
    ActiveSetSettings, InputSolver, Psfl, QpError, Solver, SolverKind, SolverRegistry,
    SolverSettings,
};

#[test]
fn built_ins_register_under_their_configuration_names() {
    let registry = SolverRegistry::with_builtins();
    let mut expected = SolverKind::ALL.map(SolverKind::name).to_vec();
    expected.sort_unstable();
    assert_eq!(registry.names().collect::<Vec<_>>(), expected);
    assert_eq!(SolverRegistry::new().names().count(), 0);
    for kind in SolverKind::ALL {
        let built = registry.build(kind.name(), &SolverSettings::default());
        let direct = Solver::new(kind, &SolverSettings::default());
        match (built, direct) {
            (Ok(b), Ok(d)) => {
                assert_eq!(b.kind(), Some(kind));
                assert_eq!(d.kind(), Some(kind));
                assert_eq!(b.name(), kind.name());
            }
            (Err(b), Err(d)) => {
                assert!(!kind.available());
                assert_eq!(b, d);
                assert!(matches!(b, QpError::Unavailable { solver: "osqp", .. }));
                assert_eq!(
                    b.to_string(),
                    "solver osqp is unavailable: built without the cargo feature `osqp` \
                     (cargo build --features osqp)"
                );
            }
            (b, d) => panic!("{kind}: registry {b:?}, Solver::new {d:?}"),
        }
    }
    // The built-in's own validation runs through the registry.
    let mut bad = SolverSettings::default();
    bad.active_set.primal_tol = -1.0;
    assert!(matches!(
        registry.build("active-set", &bad),
        Err(QpError::Setting {
            solver: "active-set",
            ..
        })
    ));
}

/// The list of built-ins gives each its section of the settings, under its
/// name, in every build.
#[test]
fn every_built_in_has_its_settings_section_under_its_name() {
    let value = serde_json::to_value(SolverSettings::default()).unwrap();
    let mut sections: Vec<&str> = value
        .as_object()
        .unwrap()
        .keys()
        .map(String::as_str)
        .collect();
    sections.sort_unstable();
    let mut names = SolverKind::ALL.map(SolverKind::name).to_vec();
    names.sort_unstable();
    assert_eq!(sections, names);
    let read: SolverSettings =
        serde_json::from_str(r#"{"osqp": {"max_iter": 3}, "psfl": {}}"#).unwrap();
    assert_eq!(read.osqp.max_iter, 3);
}

#[test]
fn user_solvers_register_and_read_their_own_section() {
    let mut registry = SolverRegistry::with_builtins();
    registry
        .register("scaled-psfl", |settings: &SolverSettings| {
            #[derive(Default, serde::Deserialize)]
            #[serde(deny_unknown_fields)]
            struct Own {
                refuse: bool,
            }
            let own: Own = settings.section_as("scaled-psfl")?;
            if own.refuse {
                return Err(QpError::Backend {
                    solver: "scaled-psfl",
                    reason: "refused".into(),
                });
            }
            Ok(Solver::custom(Box::new(Psfl::default())))
        })
        .unwrap();
    assert!(registry.contains("scaled-psfl"));
    let s = registry
        .build("scaled-psfl", &SolverSettings::default())
        .unwrap();
    assert_eq!(s.kind(), None);

    let settings: SolverSettings = toml::from_str(
        "[active-set]\nmax_iterations = 7\n[scaled-psfl]\nrefuse = true\n[stray]\nx = 1",
    )
    .unwrap();
    assert_eq!(settings.active_set.max_iterations, 7);
    assert_eq!(
        settings.active_set.primal_tol,
        ActiveSetSettings::default().primal_tol
    );
    assert!(settings.section("scaled-psfl").is_some());
    assert!(matches!(
        registry.build("scaled-psfl", &settings),
        Err(QpError::Backend { .. })
    ));
    assert_eq!(registry.unknown_section(&settings), Some("stray"));
    let bad: SolverSettings = toml::from_str("[scaled-psfl]\nrefuse = 3").unwrap();
    let e = registry.build("scaled-psfl", &bad).unwrap_err();
    assert!(
        matches!(&e, QpError::Section { section, .. } if section == "scaled-psfl"),
        "{e}"
    );
    // Built-in sections stay strict.
    assert!(toml::from_str::<SolverSettings>("[active-set]\nmax_iter = 7").is_err());

    // Names are unique; unknown names list the registered ones.
    assert!(matches!(
        registry.register("psfl", |_: &SolverSettings| unreachable!()),
        Err(QpError::SolverName { .. })
    ));
    assert!(matches!(
        registry.register("", |_: &SolverSettings| unreachable!()),
        Err(QpError::SolverName { .. })
    ));
    let e = registry
        .build("gurobi", &SolverSettings::default())
        .unwrap_err();
    let message = e.to_string();
    assert!(
        message.contains("gurobi") && message.contains("scaled-psfl"),
        "{message}"
    );
}
