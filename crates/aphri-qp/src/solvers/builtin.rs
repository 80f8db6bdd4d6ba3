//! The built-in solvers as one enum: [`builtin_solvers!`] makes
//! [`SolverKind`] (their names), [`SolverSettings`] (a section each) and
//! [`Solver`] (static dispatch over them, plus a boxed user solver) from the
//! list in [`crate::solvers`]; below it, the methods that do not depend on
//! the list.

use std::fmt;
use std::str::FromStr;

use serde::de::DeserializeOwned;

use super::{Solver, SolverKind, SolverSettings};
use crate::{InputSolver, QpError};

/// Makes the built-in solvers from their list, one entry each:
///
/// ```text
/// /// Doc comment of the solver.
/// #[cfg(feature = "feature")]        (optional: compiled only with this cargo feature)
/// "name" => module::Type(TypeSettings),          (held inline in `Solver`)
/// "name" => module::Type(TypeSettings), boxed,   (held in a `Box`)
/// ```
///
/// An entry declares `mod module;` (the file `solvers/module.rs`) and
/// re-exports `Type` and `TypeSettings`. The module defines `Type`, which
/// implements [`InputSolver`] and has `Type::new(TypeSettings)` (not yet set
/// up), and `TypeSettings` (serde, `Default`, `Clone`, `Debug`, `PartialEq`),
/// whose `validate(&self) -> Result<(), QpError>` checks the values. From the
/// list come `SolverKind::Type` (configuration name `name`),
/// `SolverSettings::module` (the section `[name]`), `Solver::Type` and their
/// match arms. A feature-gated solver keeps its kind and settings in every
/// build (configurations parse alike); without the feature, building it is
/// [`QpError::Unavailable`].
macro_rules! builtin_solvers {
    ($(
        $(#[doc = $doc:literal])*
        $(#[cfg(feature = $feature:literal)])?
        $name:literal => $module:ident :: $Solver:ident ($Settings:ident) $(, $boxed:ident)?
    ),* $(,)?) => {
        $(
            mod $module;
            pub use $module::$Settings;
            $(#[cfg(feature = $feature)])?
            pub use $module::$Solver;
        )*

        /// The built-in solvers, by their configuration names.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
        pub enum SolverKind {
            $(
                #[doc = concat!("`", $name, "`:")]
                $(#[doc = $doc])*
                $(#[doc = concat!("(Cargo feature `", $feature, "`.)")])?
                #[serde(rename = $name)]
                $Solver,
            )*
        }

        impl SolverKind {
            /// Every kind, in a fixed order.
            pub const ALL: [SolverKind; [$($name),*].len()] = [$(SolverKind::$Solver),*];

            /// The configuration name.
            pub fn name(self) -> &'static str {
                match self {
                    $(SolverKind::$Solver => $name,)*
                }
            }

            /// Whether this build can construct the solver (a feature-gated
            /// one needs its cargo feature).
            pub fn available(self) -> bool {
                match self {
                    $(SolverKind::$Solver => true $(&& cfg!(feature = $feature))?,)*
                }
            }
        }

        /// Settings of every built-in solver, as read from configuration;
        /// each section and field is optional and defaults as documented on
        /// its type.
        ///
        /// A section named after any other solver (a user's, see
        /// [`SolverRegistry`](crate::SolverRegistry)) is kept as TOML in
        /// [`SolverSettings::custom`] for that solver's builder to read;
        /// whoever builds from a registry checks that each such section
        /// names a registered solver
        /// ([`SolverRegistry::unknown_section`](crate::SolverRegistry::unknown_section)).
        #[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
        #[serde(default)]
        pub struct SolverSettings {
            $(
                #[doc = concat!(
                    "Settings of `", $name, "`",
                    $(" (accepted even without the cargo feature `", $feature, "`)",)?
                    "."
                )]
                #[serde(rename = $name)]
                pub $module: $Settings,
            )*
            /// Sections of users' solvers, by solver name.
            #[serde(flatten)]
            pub custom: std::collections::BTreeMap<String, toml::Value>,
        }

        impl SolverSettings {
            /// Validates every built-in section.
            pub fn validate(&self) -> Result<(), $crate::QpError> {
                $(self.$module.validate()?;)*
                Ok(())
            }
        }

        /// A solver chosen at run time. Built-in solvers are dispatched
        /// statically; [`Solver::Custom`] holds a user's own [`InputSolver`](crate::InputSolver).
        // A solver held inline is one not worth an indirection on the hot path.
        #[allow(clippy::large_enum_variant)]
        pub enum Solver {
            $(
                $(#[doc = $doc])*
                $(#[cfg(feature = $feature)])?
                $Solver(builtin_solvers!(@held $Solver $($boxed)?)),
            )*
            /// A user's solver.
            Custom(Box<dyn $crate::InputSolver + Send>),
        }

        impl Solver {
            /// The solver `kind` with its section of `settings` (validated),
            /// not yet set up; the builder of each kind in
            /// [`SolverRegistry::with_builtins`](crate::SolverRegistry::with_builtins).
            /// A feature-gated solver without its cargo feature is
            /// [`QpError::Unavailable`](crate::QpError::Unavailable).
            pub fn new(kind: SolverKind, settings: &SolverSettings) -> Result<Self, $crate::QpError> {
                match kind {
                    $(
                        $(#[cfg(feature = $feature)])?
                        SolverKind::$Solver => {
                            settings.$module.validate()?;
                            Ok(Solver::$Solver($Solver::new(settings.$module.clone()).into()))
                        }
                        $(
                            #[cfg(not(feature = $feature))]
                            SolverKind::$Solver => {
                                settings.$module.validate()?;
                                Err($crate::QpError::Unavailable {
                                    solver: $name,
                                    reason: concat!(
                                        "built without the cargo feature `", $feature,
                                        "` (cargo build --features ", $feature, ")"
                                    ),
                                })
                            }
                        )?
                    )*
                }
            }

            /// The built-in kind, or `None` for a custom solver.
            pub fn kind(&self) -> Option<SolverKind> {
                match self {
                    $(
                        $(#[cfg(feature = $feature)])?
                        Solver::$Solver(_) => Some(SolverKind::$Solver),
                    )*
                    Solver::Custom(_) => None,
                }
            }
        }

        impl $crate::InputSolver for Solver {
            fn name(&self) -> &str {
                builtin_solvers!(@dispatch self, s => s.name(), $($Solver $($feature)?),*)
            }

            fn setup(&mut self, n: usize, row_capacity: usize) -> Result<(), $crate::QpError> {
                builtin_solvers!(
                    @dispatch self, s => s.setup(n, row_capacity), $($Solver $($feature)?),*
                )
            }

            #[inline]
            fn solve(
                &mut self,
                qp: &$crate::InputQp,
                solution: &mut $crate::Solution,
            ) -> Result<(), $crate::QpError> {
                builtin_solvers!(
                    @dispatch self, s => s.solve(qp, solution), $($Solver $($feature)?),*
                )
            }

            fn reset(&mut self) {
                builtin_solvers!(@dispatch self, s => s.reset(), $($Solver $($feature)?),*)
            }
        }
    };

    // How `Solver` holds a built-in: inline, or boxed.
    (@held $Solver:ident) => { $Solver };
    (@held $Solver:ident boxed) => { Box<$Solver> };

    // `$call` on the solver `$s` that `$self` holds, whichever it is.
    (@dispatch $self:ident, $s:ident => $call:expr, $($Solver:ident $($feature:literal)?),*) => {
        match $self {
            $(
                $(#[cfg(feature = $feature)])?
                Solver::$Solver($s) => $call,
            )*
            Solver::Custom($s) => $call,
        }
    };
}

impl fmt::Display for SolverKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.pad(self.name())
    }
}

/// The configuration name, for name-based selection
/// ([`SolverRegistry`](crate::SolverRegistry), a controller's `solver.kind`).
impl From<SolverKind> for String {
    fn from(kind: SolverKind) -> Self {
        kind.name().to_owned()
    }
}

impl FromStr for SolverKind {
    type Err = QpError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        SolverKind::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| QpError::UnknownSolver {
                name: s.to_string(),
                registered: SolverKind::ALL.map(SolverKind::name).join(", "),
            })
    }
}

impl SolverSettings {
    /// The user's section `name` (`[solver.settings.<name>]`), if given.
    pub fn section(&self, name: &str) -> Option<&toml::Value> {
        self.custom.get(name)
    }

    /// The user's section `name` read as `T`, or `T::default()` when absent;
    /// a section that does not match `T` is [`QpError::Section`].
    pub fn section_as<T: DeserializeOwned + Default>(&self, name: &str) -> Result<T, QpError> {
        match self.custom.get(name) {
            None => Ok(T::default()),
            Some(value) => value.clone().try_into().map_err(|e| QpError::Section {
                section: name.to_owned(),
                reason: e.to_string(),
            }),
        }
    }
}

impl fmt::Debug for Solver {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Solver({})", self.name())
    }
}

impl Solver {
    /// [`Solver::new`] followed by [`InputSolver::setup`].
    pub fn with_setup(
        kind: SolverKind,
        settings: &SolverSettings,
        n: usize,
        row_capacity: usize,
    ) -> Result<Self, QpError> {
        let mut s = Self::new(kind, settings)?;
        s.setup(n, row_capacity)?;
        Ok(s)
    }

    /// Wraps a user's solver.
    pub fn custom(solver: Box<dyn InputSolver + Send>) -> Self {
        Solver::Custom(solver)
    }
}
