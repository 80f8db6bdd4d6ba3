//! Zero heap allocation in `Supervisor::evaluate` and `Admittance::step` after
//! construction, counted by `aphri_testkit::CountingAllocator`.
#![allow(clippy::unwrap_used, missing_docs)]

use aphri_testkit::{CountingAllocator, allocations_in};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;
use aphri_control::TrajectorySample;
use aphri_control::interaction::admittance::{Admittance, AdmittanceSettings};
use aphri_control::interaction::supervisor::{Supervisor, SupervisorSettings};
use nalgebra::{Rotation3, Vector3, Vector6};

#[test]
fn supervisor_and_admittance_steps_do_not_allocate() {
    let settings: Vec<SupervisorSettings> = [
        "anchor = \"desired\"\n[region]\nkind = \"sphere\"\ncenter = [0, 0, 1.5]\nradius = 1.0",
        "anchor = \"boundary\"\n[region]\nkind = \"ellipsoid\"\ncenter = [0, 0, 1.5]\nsemi_axes = [1.2, 0.8, 0.5]\nrotation = [0.1, 0.2, 0.3]\n[stiffness]\nkind = \"exponential\"",
        "anchor = \"blend\"\n[region]\nkind = \"box\"\ncenter = [0, 0, 1.5]\nhalf_extents = [1, 0.5, 0.5]\n[stiffness]\nkind = \"smoothstep\"",
        "[region]\nkind = \"cylinder\"\ncenter = [0, 0, 1.5]\nradius = 0.7\nheight = 1.0\n[stiffness]\nkind = \"constant\"",
    ]
    .iter()
    .map(|t| toml::from_str(t).unwrap())
    .collect();
    for s in &settings {
        let supervisor = Supervisor::new(s).unwrap();
        let mut filter = Admittance::new(&AdmittanceSettings::default()).unwrap();
        let desired = TrajectorySample::at_rest(Vector3::new(0.0, 0.0, 1.5), Rotation3::identity());
        filter.reset(&desired);
        let wrench = Vector6::new(8.0, -3.0, 2.0, 0.2, -0.1, 0.3);

        let count = allocations_in(|| {
            for i in 0..2000 {
                let w = if i < 1000 { wrench } else { Vector6::zeros() };
                let r = filter.reference();
                let out = supervisor
                    .evaluate(&r.position, &r.linear_velocity, &desired.position)
                    .unwrap();
                filter.step(&desired, &w, &out.spring, 1e-2).unwrap();
            }
            // Refused steps do not allocate either.
            let out = supervisor
                .evaluate(&desired.position, &Vector3::zeros(), &desired.position)
                .unwrap();
            assert!(filter.step(&desired, &wrench, &out.spring, -1.0).is_err());
        });
        assert_eq!(count, 0, "allocations with {s:?}");
    }
}
