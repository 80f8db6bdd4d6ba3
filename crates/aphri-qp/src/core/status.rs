//! How a solve ended: [`Status`].

/// How a solve ended. Outcomes are statuses, not errors.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Status {
    /// Not solved yet.
    #[default]
    Unsolved,
    /// KKT conditions hold to the solver's tolerance.
    Optimal,
    /// The unconstrained minimizer clipped to the box (PSFL) where some bound
    /// binds: feasible for the box but not the QP optimum.
    Clipped,
    /// The iteration cap was hit; `u` is the last iterate.
    IterationLimit,
    /// The constraints admit no point.
    Infeasible,
    /// The solver broke down numerically (singular factor, NaN).
    NumericalFailure,
}

impl Status {
    /// The status's name as the command line and the studies print it
    /// (`optimal`, `iteration-limit`, ...).
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Unsolved => "unsolved",
            Status::Optimal => "optimal",
            Status::Clipped => "clipped",
            Status::IterationLimit => "iteration-limit",
            Status::Infeasible => "infeasible",
            Status::NumericalFailure => "numerical-failure",
        }
    }
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}
