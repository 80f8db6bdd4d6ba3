//! The built-in solvers, one module each, and the list that makes them
//! built-ins: one entry per solver gives its configuration name, its module
//! and its settings, and [`builtin_solvers!`](builtin) makes from the list
//! [`SolverKind`], [`SolverSettings`] and the [`Solver`] enum (static
//! dispatch on the hot path). Adding a solver is its module here and its
//! entry below (the book: "Extending aphri", "Adding a built-in solver").

#[macro_use]
mod builtin;

builtin_solvers! {
    /// The project's own dual active-set method. Held inline: no
    /// indirection on the hot path.
    "active-set" => active_set::ActiveSet(ActiveSetSettings),
    /// The Clarabel interior-point solver.
    "clarabel" => clarabel::Clarabel(ClarabelSettings), boxed,
    /// The OSQP ADMM solver.
    #[cfg(feature = "osqp")]
    "osqp" => osqp::Osqp(OsqpSettings), boxed,
    /// Post-saturated feedback linearization: the unconstrained optimum,
    /// clipped to the box.
    "psfl" => psfl::Psfl(PsflSettings),
}
