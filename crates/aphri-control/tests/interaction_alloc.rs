//! Zero heap allocation in `Supervisor::evaluate` and `Admittance::step` after
//! construction, counted by a global allocator (allocations of this thread
//! only, so the test harness cannot interfere).
#![allow(unsafe_code, clippy::unwrap_used)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use aphri_control::TrajectorySample;
use aphri_control::admittance::{Admittance, AdmittanceSettings};
use aphri_control::supervisor::{Supervisor, SupervisorSettings};
use nalgebra::{Rotation3, Vector3, Vector6};

struct Counting;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static COUNT: Cell<usize> = const { Cell::new(0) };
}

// SAFETY: every call is forwarded unchanged to the system allocator; the
// thread-local cells are const-initialized and never allocate.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.with(Cell::get) {
            COUNT.with(|c| c.set(c.get() + 1));
        }
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if COUNTING.with(Cell::get) {
            COUNT.with(|c| c.set(c.get() + 1));
        }
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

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

        COUNT.with(|c| c.set(0));
        COUNTING.with(|c| c.set(true));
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
        COUNTING.with(|c| c.set(false));
        assert_eq!(COUNT.with(Cell::get), 0, "allocations with {s:?}");
    }
}
