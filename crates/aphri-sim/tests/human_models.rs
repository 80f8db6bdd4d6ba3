//! The pulse train, phased script, hand and sum models: pulse timing and
//! the impulse of each pulse (`amplitude (width - edge)`, the integral of
//! the raised-cosine ramps), continuity with edges, phase selection and
//! local time against a linear scan, the hand's law, force limit and
//! window, and sums against their parts.
#![allow(clippy::unwrap_used)]

use std::f64::consts::PI;
use std::path::Path;

use aphri_sim::{
    BuildContext, EeState, Hand, HandSettings, Human, HumanInput, HumanSettings, PhaseSettings,
    Phased, PhasedSettings, PulseTrain, PulseTrainSettings, Sum, SumSettings, Waypoint,
    WaypointSettings,
};
use nalgebra::{Matrix3, Vector3, Vector6};
use proptest::prelude::*;

fn ctx() -> BuildContext<'static> {
    BuildContext {
        base_dir: Path::new("."),
        ee_start: Vector3::new(0.0, 0.0, 1.0),
    }
}

fn ee(position: Vector3<f64>, velocity: Vector3<f64>) -> EeState {
    EeState {
        position,
        rotation: Matrix3::identity(),
        linear_velocity: velocity,
        angular_velocity: Vector3::zeros(),
    }
}

fn still() -> EeState {
    ee(Vector3::new(0.0, 0.0, 1.0), Vector3::zeros())
}

/// The paper's Table I campaign: five 1 s pulses along x_W.
fn table_one(amplitude: f64, edge: f64) -> PulseTrainSettings {
    PulseTrainSettings {
        amplitude,
        direction: [3.0, 0.0, 0.0],
        start: 2.0,
        width: 1.0,
        gap: 4.0,
        count: 5,
        edge,
    }
}

fn force(w: &Vector6<f64>) -> Vector3<f64> {
    Vector3::new(w[0], w[1], w[2])
}

fn torque(w: &Vector6<f64>) -> Vector3<f64> {
    Vector3::new(w[3], w[4], w[5])
}

/// Midpoint-rule integral of the profile over `[a, b]` in `n` steps.
fn integral(p: &PulseTrain, a: f64, b: f64, n: usize) -> f64 {
    let dt = (b - a) / n as f64;
    (0..n)
        .map(|i| p.profile(a + (i as f64 + 0.5) * dt))
        .sum::<f64>()
        * dt
}

#[test]
fn sharp_pulses_are_on_exactly_from_onset_to_onset_plus_width() {
    let mut p = PulseTrain::new(&table_one(20.0, 0.0)).unwrap();
    let on = Vector6::new(20.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    assert_eq!(p.wrench(0.0, &still()), Vector6::zeros());
    for k in 0..5 {
        let t = p.onset(k);
        assert_eq!(t, 2.0 + 5.0 * k as f64);
        assert_eq!(p.wrench(t, &still()), on, "pulse {k} starts at its onset");
        assert_eq!(p.wrench(t + 0.5, &still()), on);
        assert_eq!(p.wrench(t + 1.0 - 1e-9, &still()), on);
        assert_eq!(
            p.wrench(t + 1.0, &still()),
            Vector6::zeros(),
            "and ends at onset + width"
        );
        assert_eq!(p.wrench(t - 1e-9, &still()), Vector6::zeros());
    }
    // No sixth pulse.
    assert_eq!(p.wrench(27.0, &still()), Vector6::zeros());
    assert_eq!(p.wrench(27.5, &still()), Vector6::zeros());
    assert_eq!(p.wrench(1e6, &still()), Vector6::zeros());
    assert!(p.wrench(f64::NAN, &still()).iter().all(|v| v.is_nan()));
}

#[test]
fn smooth_edges_ramp_by_raised_cosines() {
    let p = PulseTrain::new(&table_one(10.0, 0.2)).unwrap();
    let t0 = p.onset(1);
    assert_eq!(p.profile(t0), 0.0);
    assert!(
        (p.profile(t0 + 0.1) - 0.5).abs() < 1e-12,
        "half way up the ramp"
    );
    assert_eq!(p.profile(t0 + 0.2), 1.0);
    assert_eq!(p.profile(t0 + 0.5), 1.0);
    assert!((p.profile(t0 + 0.9) - 0.5).abs() < 1e-12, "half way down");
    assert!(p.profile(t0 + 1.0 - 1e-9) < 1e-15);
    // Continuity: no jump larger than the ramp's steepest slope allows.
    let max_slope = PI / (2.0 * 0.2);
    let dt = 1e-4;
    let mut previous = p.profile(0.0);
    for i in 1..300_000 {
        let value = p.profile(i as f64 * dt);
        assert!((0.0..=1.0).contains(&value));
        assert!(
            (value - previous).abs() <= max_slope * dt * (1.0 + 1e-9),
            "jump at {}",
            i as f64 * dt
        );
        previous = value;
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Each pulse's impulse is amplitude (width - edge), along the unit
    /// direction; the torque is zero.
    #[test]
    fn impulse_per_pulse(
        amplitude in -30.0..30.0f64,
        direction in [-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64],
        start in 0.0..3.0f64,
        width in 0.05..2.0f64,
        gap in 0.0..2.0f64,
        count in 1usize..5,
        edge_fraction in prop_oneof![Just(0.0), Just(0.5), 0.0..0.5f64],
        t in 0.0..20.0f64,
    ) {
        prop_assume!(Vector3::from(direction).norm() > 1e-3);
        let edge = edge_fraction * width;
        let s = PulseTrainSettings { amplitude, direction, start, width, gap, count, edge };
        let mut p = PulseTrain::new(&s).unwrap();
        for k in 0..count {
            let t0 = p.onset(k);
            let impulse = integral(&p, t0, t0 + width, 20_000);
            // The midpoint rule's error on a jump is at most one step.
            prop_assert!((impulse - (width - edge)).abs() < 2.0 * width / 20_000.0,
                "pulse {k}: {impulse} vs {}", width - edge);
            if gap > 0.0 {
                prop_assert!(integral(&p, t0 + width, t0 + width + gap, 100) == 0.0);
            }
        }
        let unit = Vector3::from(direction).normalize();
        let w = p.wrench(t, &still());
        prop_assert!((force(&w) - unit * amplitude * p.profile(t)).norm() < 1e-12);
        prop_assert_eq!(torque(&w), Vector3::zeros());
    }
}

fn pulse_phase(name: &str, start: f64, end: f64, pulse_start: f64) -> PhaseSettings {
    PhaseSettings {
        name: name.into(),
        start,
        end,
        input: HumanSettings::PulseTrain(PulseTrainSettings {
            amplitude: 1.0 + start,
            direction: [0.0, 1.0, 0.0],
            start: pulse_start,
            width: 0.5,
            gap: 0.25,
            count: 3,
            edge: 0.1,
        }),
    }
}

fn script() -> PhasedSettings {
    PhasedSettings {
        phases: vec![
            pulse_phase("navigation", 1.0, 3.0, 0.0),
            pulse_phase("interaction", 3.0, 6.0, 0.5),
            pulse_phase("collision", 8.0, 9.5, 0.2),
        ],
    }
}

#[test]
fn phased_selects_the_active_phase_on_its_local_clock() {
    let settings = script();
    let mut phased = Phased::new(&settings, &ctx()).unwrap();
    let mut parts: Vec<Human> = settings
        .phases
        .iter()
        .map(|p| p.input.build(&ctx()).unwrap())
        .collect();
    assert_eq!(phased.active(0.5), None);
    assert_eq!(phased.active(1.0), Some(0));
    assert_eq!(
        phased.active(3.0),
        Some(1),
        "a phase's end is the next one's start"
    );
    assert_eq!(phased.active(6.0), None);
    assert_eq!(phased.active(9.5), None);
    // Against a linear scan of the settings, at every millisecond.
    let mut pushed = 0;
    for i in 0..11_000 {
        let t = f64::from(i) * 1e-3;
        let expected = settings
            .phases
            .iter()
            .position(|p| p.start <= t && t < p.end)
            .map_or(Vector6::zeros(), |j| {
                parts[j].wrench(t - settings.phases[j].start, &still())
            });
        let w = phased.wrench(t, &still());
        assert_eq!(w, expected, "t = {t}");
        pushed += usize::from(w != Vector6::zeros());
    }
    assert!(pushed > 1000, "the script did push ({pushed} ms)");
    // Local time: the interaction phase's first pulse starts 0.5 s into it.
    assert_eq!(phased.wrench(3.49, &still()), Vector6::zeros());
    assert!(phased.wrench(3.75, &still())[1] == 4.0);
}

#[test]
fn phased_rejects_overlap_and_disorder() {
    let mut s = script();
    s.phases.swap(0, 2);
    assert!(Phased::new(&s, &ctx()).is_err());
    let mut s = script();
    s.phases[1].start = 2.5;
    assert!(Phased::new(&s, &ctx()).is_err());
}

fn hand_settings(stiffness: f64, damping: f64, max_force: f64) -> HandSettings {
    HandSettings {
        stiffness,
        damping,
        max_force,
        grab: 1.0,
        release: 4.0,
        target: WaypointSettings {
            waypoints: vec![
                Waypoint {
                    t: 1.0,
                    position: [0.0, 0.0, 0.0],
                    rpy: None,
                },
                Waypoint {
                    t: 3.0,
                    position: [0.4, 0.2, 0.0],
                    rpy: Some([1.0, 0.0, 0.0]),
                },
            ],
            relative: true,
        },
    }
}

#[test]
fn hand_is_a_spring_damper_toward_the_hand_inside_its_window() {
    let mut hand = Hand::new(&hand_settings(100.0, 10.0, 1e3), &ctx()).unwrap();
    // The hand's path: relative to the EE start, at rest at its waypoints.
    assert_eq!(
        hand.hand(1.0),
        (Vector3::new(0.0, 0.0, 1.0), Vector3::zeros())
    );
    assert_eq!(
        hand.hand(3.0),
        (Vector3::new(0.4, 0.2, 1.0), Vector3::zeros())
    );
    let (p2, v2) = hand.hand(2.0);
    assert!((p2 - Vector3::new(0.2, 0.1, 1.0)).norm() < 1e-15);
    assert!(v2.norm() > 0.0);
    let state = ee(Vector3::new(0.1, -0.1, 0.9), Vector3::new(0.05, 0.0, -0.02));
    let w = hand.wrench(2.0, &state);
    let expected = (p2 - state.position) * 100.0 + (v2 - state.linear_velocity) * 10.0;
    assert!((force(&w) - expected).norm() < 1e-12);
    assert_eq!(torque(&w), Vector3::zeros());
    // Zero before the grab and from the release on.
    assert_eq!(hand.wrench(1.0 - 1e-9, &state), Vector6::zeros());
    assert_ne!(hand.wrench(1.0, &state), Vector6::zeros());
    assert_ne!(hand.wrench(4.0 - 1e-9, &state), Vector6::zeros());
    assert_eq!(hand.wrench(4.0, &state), Vector6::zeros());
    assert_eq!(hand.wrench(100.0, &state), Vector6::zeros());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// The limited force has norm min(|F|, max_force) and F's direction.
    #[test]
    fn hand_force_is_limited_along_the_spring_damper_force(
        stiffness in 0.0..2000.0f64,
        damping in 0.0..200.0f64,
        max_force in 0.1..50.0f64,
        p in [-2.0..2.0f64, -2.0..2.0f64, -1.0..3.0f64],
        v in [-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64],
        t in 1.0..4.0f64,
    ) {
        let mut hand = Hand::new(&hand_settings(stiffness, damping, max_force), &ctx()).unwrap();
        let state = ee(Vector3::from(p), Vector3::from(v));
        let (ph, vh) = hand.hand(t);
        let raw = (ph - state.position) * stiffness + (vh - state.linear_velocity) * damping;
        let f = force(&hand.wrench(t, &state));
        prop_assert!((f.norm() - raw.norm().min(max_force)).abs() < 1e-9 * (1.0 + raw.norm()));
        prop_assert!(f.cross(&raw).norm() <= 1e-9 * (1.0 + raw.norm()) * (1.0 + f.norm()));
        prop_assert!(f.dot(&raw) >= 0.0);
    }

    /// A sum's wrench is the sum of its terms' wrenches.
    #[test]
    fn sum_equals_the_sum_of_its_parts(t in -1.0..12.0f64, p in [-1.0..1.0f64, -1.0..1.0f64, 0.0..2.0f64]) {
        let terms = vec![
            HumanSettings::PulseTrain(table_one(7.0, 0.3)),
            HumanSettings::Hand(hand_settings(50.0, 5.0, 8.0)),
            HumanSettings::Phased(script()),
            HumanSettings::default(),
        ];
        let mut sum = Sum::new(&SumSettings { terms: terms.clone() }, &ctx()).unwrap();
        assert_eq!(sum.terms().len(), 4);
        let state = ee(Vector3::from(p), Vector3::zeros());
        let expected = terms
            .iter()
            .map(|s| s.build(&ctx()).unwrap().wrench(t, &state))
            .fold(Vector6::zeros(), |a, b| a + b);
        prop_assert!((sum.wrench(t, &state) - expected).norm() < 1e-12);
    }
}

#[test]
fn human_none_is_zero() {
    let mut none = HumanSettings::default().build(&ctx()).unwrap();
    assert_eq!(none, Human::None);
    assert_eq!(none.wrench(1.0, &still()), Vector6::zeros());
}
