//! Simulator of an aerial manipulator guided and pushed by a person.
//!
//! The plant integrates forward dynamics by the articulated-body algorithm
//! (never the controller's CRBA/RNEA path) on the configuration manifold,
//! with its own actuator model; a [`HumanInput`] pushes the end effector; a
//! [`DesiredTrajectory`] feeds the controller. A scenario file describes a
//! run completely.

pub mod desired;
pub mod error;
pub mod histogram;
pub mod human;
pub mod integrator;
pub mod joint_stops;
pub mod mismatch;
pub mod noise;
pub mod outcome;
pub mod plant;
pub mod record;
pub mod rotors;
pub mod scenario;
pub mod simulation;
pub mod summary;
pub mod waypoints;

pub use desired::{DesiredTrajectory, Hold};
pub use error::SimError;
pub use human::{
    BuildContext, EeState, Hand, HandSettings, Human, HumanInput, HumanSettings, NoneSettings,
    PhaseSettings, PhaseSpan, Phased, PhasedSettings, PulseTrain, PulseTrainSettings, Replay,
    ReplaySettings, Sum, SumSettings,
};
pub use integrator::{Integrator, IntegratorChoice, IntegratorKind, Rk4, SemiImplicitEuler};
pub use outcome::{RunResult, RunStatus, StopReason};
pub use plant::{Plant, PlantSettings, PlantState};
pub use record::{CsvLog, RecordSettings, Recording};
pub use scenario::{Desired, Scenario, ScenarioSpec};
pub use simulation::{RunSettings, Simulation, StopSettings};
pub use summary::{Stats, Summary, Timing};
pub use waypoints::{Waypoint, WaypointSettings, Waypoints};
