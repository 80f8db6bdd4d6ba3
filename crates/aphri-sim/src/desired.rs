//! The desired EE trajectory a run hands to the controller.

use aphri_control::TrajectorySample;

/// A desired EE trajectory: the sample at time `t` (s from the start of the
/// run), pose, twist and acceleration consistent with each other. Must not
/// allocate.
pub trait DesiredTrajectory {
    /// Writes the sample at `t` into `out`.
    fn sample(&self, t: f64, out: &mut TrajectorySample);
}

/// Holds one pose for ever (the default trajectory of a scenario without
/// waypoints: the EE pose of the initial state).
#[derive(Debug, Clone, PartialEq)]
pub struct Hold(pub TrajectorySample);

impl DesiredTrajectory for Hold {
    fn sample(&self, _t: f64, out: &mut TrajectorySample) {
        out.clone_from(&self.0);
    }
}
