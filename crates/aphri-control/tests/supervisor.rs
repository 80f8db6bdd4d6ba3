//! Stiffness laws and the interaction-region supervisor: continuity at the
//! boundary, monotonicity outside, slopes against finite differences, anchor
//! modes and their (dis)continuities, the injected-power report, plug-in
//! types, configuration errors, and the supervisor closed on the admittance.
#![allow(clippy::unwrap_used)]

use aphri_control::interaction::admittance::{Admittance, AdmittanceSettings};
use aphri_control::interaction::region::{Projection, Region, Sphere};
use aphri_control::interaction::stiffness::{
    ConstantLaw, ExponentialLaw, PaperLaw, SmoothstepLaw, StiffnessConfig, StiffnessLaw,
    StiffnessValue,
};
use aphri_control::interaction::supervisor::{
    AnchorMode, Supervisor, SupervisorError, SupervisorOutput, SupervisorSettings,
};
use aphri_control::{ConfigError, TrajectorySample};
use nalgebra::{Rotation3, Vector3, Vector6};
use proptest::prelude::*;

fn law_strategy() -> impl Strategy<Value = StiffnessConfig> {
    let k = 0.0f64..50.0;
    prop_oneof![
        (k.clone(), 0.0f64..1000.0, prop::option::of(0.0f64..500.0)).prop_map(
            |(k_in, gain, cap)| {
                StiffnessConfig::Paper(PaperLaw {
                    k_in,
                    gain,
                    k_max: cap.map(|c| k_in + c),
                })
            }
        ),
        k.clone()
            .prop_map(|k| StiffnessConfig::Constant(ConstantLaw { k })),
        (k.clone(), 0.0f64..500.0, 0.01f64..2.0).prop_map(|(k_in, extra, width)| {
            StiffnessConfig::Smoothstep(SmoothstepLaw {
                k_in,
                k_out: k_in + extra,
                width,
            })
        }),
        (
            k,
            0.0f64..20.0,
            0.02f64..1.0,
            prop::option::of(0.0f64..500.0)
        )
            .prop_map(|(k_in, scale, length, cap)| {
                StiffnessConfig::Exponential(ExponentialLaw {
                    k_in,
                    scale,
                    length,
                    k_max: cap.map(|c| k_in + c),
                })
            }),
    ]
}

fn cap_of(config: &StiffnessConfig) -> Option<f64> {
    match config {
        StiffnessConfig::Paper(l) => l.k_max,
        StiffnessConfig::Exponential(l) => l.k_max,
        _ => None,
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn laws_are_continuous_at_the_boundary_and_monotone_outside(config in law_strategy()) {
        let law = config.build_at("supervisor.stiffness").unwrap();
        let at = |d: f64| law.evaluate(d).stiffness;
        let k0 = at(0.0);
        // Continuity at d = 0 (the largest slope here is below 1e4 N/m^2).
        prop_assert!((at(-1e-9) - k0).abs() < 1e-5 && (at(1e-9) - k0).abs() < 1e-5);
        // Constant inside, non-negative and non-decreasing outside.
        for i in 0..=400 {
            let d = -3.0 + 3.0 * f64::from(i) / 400.0;
            prop_assert_eq!(at(d), k0);
        }
        let mut last = k0;
        for i in 1..=2000 {
            let d = 5.0 * f64::from(i) / 2000.0;
            let k = at(d);
            prop_assert!(k.is_finite() && k >= 0.0 && k >= last, "K({}) = {} after {}", d, k, last);
            last = k;
        }
    }

    #[test]
    fn slopes_match_finite_differences(config in law_strategy(), d in -2.0f64..3.0) {
        let law = config.build_at("supervisor.stiffness").unwrap();
        let h = 1e-6;
        // Away from the kinks: the boundary and the cap.
        prop_assume!(d.abs() > 10.0 * h);
        let (lo, hi) = (law.evaluate(d - h).stiffness, law.evaluate(d + h).stiffness);
        if let Some(cap) = cap_of(&config) {
            prop_assume!((lo < cap) == (hi < cap));
        }
        let fd = (hi - lo) / (2.0 * h);
        let slope = law.evaluate(d).slope;
        prop_assert!((fd - slope).abs() <= 1e-5 * (1.0 + slope.abs()), "d {}: fd {} vs {}", d, fd, slope);
    }
}

#[test]
fn paper_law_is_quadratic_outside() {
    let law = PaperLaw {
        k_in: 2.0,
        gain: 100.0,
        k_max: Some(27.0),
    };
    assert_eq!(
        law.evaluate(-0.4),
        StiffnessValue {
            stiffness: 2.0,
            slope: 0.0
        }
    );
    assert_eq!(
        law.evaluate(0.0),
        StiffnessValue {
            stiffness: 2.0,
            slope: 0.0
        }
    );
    let v = law.evaluate(0.3);
    assert!((v.stiffness - 11.0).abs() < 1e-12 && (v.slope - 60.0).abs() < 1e-12);
    assert_eq!(
        law.evaluate(1.0),
        StiffnessValue {
            stiffness: 27.0,
            slope: 0.0
        }
    );
}

#[test]
fn laws_read_from_toml_with_defaults() {
    let read = |t: &str| toml::from_str::<StiffnessConfig>(t).unwrap();
    assert_eq!(
        read("kind = \"paper\""),
        StiffnessConfig::Paper(PaperLaw::default())
    );
    assert_eq!(
        read("kind = \"paper\"\nk_in = 0.5\ngain = 80\nk_max = 300"),
        StiffnessConfig::Paper(PaperLaw {
            k_in: 0.5,
            gain: 80.0,
            k_max: Some(300.0)
        })
    );
    assert_eq!(
        read("kind = \"constant\"\nk = 7"),
        StiffnessConfig::Constant(ConstantLaw { k: 7.0 })
    );
    assert_eq!(
        read("kind = \"smoothstep\"\nwidth = 0.5"),
        StiffnessConfig::Smoothstep(SmoothstepLaw {
            width: 0.5,
            ..SmoothstepLaw::default()
        })
    );
    assert_eq!(
        read("kind = \"exponential\""),
        StiffnessConfig::Exponential(ExponentialLaw::default())
    );
    assert!(toml::from_str::<StiffnessConfig>("kind = \"paper\"\nkin = 1.0").is_err());
    assert!(toml::from_str::<StiffnessConfig>("kind = \"cubic\"").is_err());
    for config in [
        StiffnessConfig::default(),
        read("kind = \"smoothstep\""),
        read("kind = \"exponential\""),
        read("kind = \"constant\""),
    ] {
        config.validate_at("s").unwrap();
        let text = toml::to_string(&config).unwrap();
        assert_eq!(toml::from_str::<StiffnessConfig>(&text).unwrap(), config);
    }
}

#[test]
fn bad_laws_return_the_right_config_error() {
    let err = |t: &str| {
        toml::from_str::<StiffnessConfig>(t)
            .unwrap()
            .validate_at("supervisor.stiffness")
            .unwrap_err()
    };
    assert_eq!(
        err("kind = \"paper\"\nk_in = -1"),
        ConfigError::Negative {
            path: "supervisor.stiffness.k_in".into(),
            value: -1.0
        }
    );
    assert!(matches!(err("kind = \"paper\"\ngain = nan"),
        ConfigError::NotFinite { path, .. } if path == "supervisor.stiffness.gain"));
    assert!(matches!(err("kind = \"paper\"\nk_in = 5\nk_max = 4"),
        ConfigError::Invalid { path, .. } if path == "supervisor.stiffness.k_max"));
    assert_eq!(
        err("kind = \"constant\"\nk = -3"),
        ConfigError::Negative {
            path: "supervisor.stiffness.k".into(),
            value: -3.0
        }
    );
    assert_eq!(
        err("kind = \"smoothstep\"\nwidth = 0"),
        ConfigError::NotPositive {
            path: "supervisor.stiffness.width".into(),
            value: 0.0
        }
    );
    assert!(matches!(err("kind = \"smoothstep\"\nk_in = 10\nk_out = 5"),
        ConfigError::Invalid { path, .. } if path == "supervisor.stiffness.k_out"));
    assert_eq!(
        err("kind = \"exponential\"\nlength = -0.1"),
        ConfigError::NotPositive {
            path: "supervisor.stiffness.length".into(),
            value: -0.1
        }
    );
    assert!(matches!(err("kind = \"exponential\"\nk_max = inf"),
        ConfigError::NotFinite { path, .. } if path == "supervisor.stiffness.k_max"));
}

const SETTINGS: &str = r#"
anchor = "boundary"

[region]
kind = "sphere"
center = [0.0, 0.0, 1.5]
radius = 1.0

[stiffness]
kind = "paper"
k_in = 2.0
gain = 200.0
"#;

fn supervisor(anchor: AnchorMode) -> Supervisor {
    let mut s: SupervisorSettings = toml::from_str(SETTINGS).unwrap();
    s.anchor = anchor;
    Supervisor::new(&s).unwrap()
}

fn force(out: &SupervisorOutput, p: &Vector3<f64>) -> Vector3<f64> {
    -(out.spring.stiffness * (p - out.spring.anchor))
}

#[test]
fn supervisor_settings_read_from_toml_and_report_key_paths() {
    let s: SupervisorSettings = toml::from_str(SETTINGS).unwrap();
    assert_eq!(s.anchor, AnchorMode::Boundary);
    s.validate().unwrap();
    let d: SupervisorSettings = toml::from_str("").unwrap();
    assert_eq!(d, SupervisorSettings::default());
    assert_eq!(d.anchor, AnchorMode::Desired);
    let text = toml::to_string(&s).unwrap();
    assert_eq!(toml::from_str::<SupervisorSettings>(&text).unwrap(), s);
    for mode in ["desired", "boundary", "blend"] {
        let t = format!("anchor = \"{mode}\"");
        assert!(toml::from_str::<SupervisorSettings>(&t).is_ok());
    }
    assert!(toml::from_str::<SupervisorSettings>("anchor = \"edge\"").is_err());
    assert!(toml::from_str::<SupervisorSettings>("ancor = \"desired\"").is_err());

    let mut bad = s.clone();
    bad.stiffness = StiffnessConfig::Paper(PaperLaw {
        k_in: -1.0,
        ..PaperLaw::default()
    })
    .into();
    assert_eq!(
        Supervisor::new(&bad).unwrap_err(),
        ConfigError::Negative {
            path: "supervisor.stiffness.k_in".into(),
            value: -1.0
        }
    );
    let mut bad = s;
    bad.region = toml::from_str("kind = \"sphere\"\ncenter = [0, 0, 0]\nradius = -1").unwrap();
    assert_eq!(
        Supervisor::new_at(&bad, "controller.supervisor").unwrap_err(),
        ConfigError::NotPositive {
            path: "controller.supervisor.region.radius".into(),
            value: -1.0
        }
    );
}

#[test]
fn anchor_modes_place_the_spring_as_documented() {
    let desired = Vector3::new(0.2, -0.1, 1.4);
    let v = Vector3::zeros();
    let inside = Vector3::new(0.5, 0.0, 1.5);
    let outside = Vector3::new(0.0, 1.4, 1.5);
    let edge = Vector3::new(0.0, 1.0, 1.5);

    let s = supervisor(AnchorMode::Desired);
    for p in [inside, outside] {
        let out = s.evaluate(&p, &v, &desired).unwrap();
        assert_eq!(out.spring.anchor, desired);
        assert_eq!(
            out.spring.stiffness,
            nalgebra::Matrix3::identity() * out.stiffness
        );
    }
    let out = s.evaluate(&outside, &v, &desired).unwrap();
    assert!((out.signed_distance - 0.4).abs() < 1e-12);
    assert!((out.stiffness - (2.0 + 200.0 * 0.16)).abs() < 1e-10);

    let s = supervisor(AnchorMode::Boundary);
    assert_eq!(
        s.evaluate(&inside, &v, &desired).unwrap().spring.anchor,
        desired
    );
    let out = s.evaluate(&outside, &v, &desired).unwrap();
    assert!((out.spring.anchor - edge).norm() < 1e-12);
    // The restoring force points back to the edge, along -n.
    let f = force(&out, &outside);
    assert!((f.normalize() + out.normal).norm() < 1e-12);
    assert!((f.norm() - out.stiffness * 0.4).abs() < 1e-10);

    let s = supervisor(AnchorMode::Blend);
    assert_eq!(
        s.evaluate(&inside, &v, &desired).unwrap().spring.anchor,
        desired
    );
    let out = s.evaluate(&outside, &v, &desired).unwrap();
    // k_in to the desired position plus (K - k_in) to the edge.
    let expected = -(outside - desired) * 2.0 - (outside - edge) * (out.stiffness - 2.0);
    assert!((force(&out, &outside) - expected).norm() < 1e-10);
}

/// Largest jump of `f` between consecutive samples of the segment a -> b.
fn largest_jump(
    f: &dyn Fn(&Vector3<f64>) -> Vector3<f64>,
    a: &Vector3<f64>,
    b: &Vector3<f64>,
    n: usize,
) -> f64 {
    let mut worst: f64 = 0.0;
    let mut last = f(a);
    for i in 1..=n {
        let p = a + (b - a) * (i as f64 / n as f64);
        let now = f(&p);
        worst = worst.max((now - last).norm());
        last = now;
    }
    worst
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(60))]

    /// A continuous function's largest jump halves when the sampling step
    /// halves; a discontinuity's does not.
    #[test]
    fn spring_force_and_stiffness_are_continuous_across_the_boundary(
        a in prop::array::uniform3(-3.0f64..3.0),
        b in prop::array::uniform3(-3.0f64..3.0),
        desired in prop::array::uniform3(-0.5f64..0.5),
    ) {
        let (a, b) = (Vector3::from(a) + Vector3::new(0.0, 0.0, 1.5), Vector3::from(b) + Vector3::new(0.0, 0.0, 1.5));
        let desired = Vector3::from(desired) + Vector3::new(0.0, 0.0, 1.5);
        let v = Vector3::zeros();
        for mode in [AnchorMode::Desired, AnchorMode::Blend] {
            let s = supervisor(mode);
            let f = |p: &Vector3<f64>| force(&s.evaluate(p, &v, &desired).unwrap(), p);
            let k = |p: &Vector3<f64>| Vector3::repeat(s.evaluate(p, &v, &desired).unwrap().stiffness);
            let anchor = |p: &Vector3<f64>| s.evaluate(p, &v, &desired).unwrap().spring.anchor;
            for g in [&f as &dyn Fn(&Vector3<f64>) -> Vector3<f64>, &k, &anchor] {
                let coarse = largest_jump(g, &a, &b, 2000);
                let fine = largest_jump(g, &a, &b, 4000);
                prop_assert!(fine <= 0.6 * coarse + 1e-12, "{:?}: {} then {}", mode, coarse, fine);
            }
        }
    }

    #[test]
    fn boundary_anchor_is_continuous_outside_and_jumps_by_k_in_at_the_edge(
        dir in prop::array::uniform3(-1.0f64..1.0),
        desired in prop::array::uniform3(-0.5f64..0.5),
    ) {
        let dir = Vector3::from(dir);
        prop_assume!(dir.norm() > 0.1);
        let n = dir.normalize();
        let c = Vector3::new(0.0, 0.0, 1.5);
        let desired = Vector3::from(desired) + c;
        let v = Vector3::zeros();
        let s = supervisor(AnchorMode::Boundary);
        // Outside, along a tangent arc: continuous.
        let t = n.cross(&Vector3::new(0.3, 0.5, 0.7)).normalize();
        let (p0, p1) = (c + n * 1.3, c + (n + t * 0.5).normalize() * 1.3);
        let anchor = |p: &Vector3<f64>| s.evaluate(p, &v, &desired).unwrap().spring.anchor;
        let coarse = largest_jump(&anchor, &p0, &p1, 2000);
        let fine = largest_jump(&anchor, &p0, &p1, 4000);
        prop_assert!(fine <= 0.6 * coarse + 1e-12);
        // Across the edge the force jumps by K(0) (q - p_d), no more.
        let q = c + n;
        let eps = 1e-9;
        let (pin, pout) = (q - n * eps, q + n * eps);
        let f_in = force(&s.evaluate(&pin, &v, &desired).unwrap(), &pin);
        let f_out = force(&s.evaluate(&pout, &v, &desired).unwrap(), &pout);
        let jump = f_out - f_in;
        prop_assert!((jump - (q - desired) * 2.0).norm() < 1e-6, "{:?}", jump);
    }

    #[test]
    fn stiffness_rate_and_power_match_finite_differences(
        p in prop::array::uniform3(-3.0f64..3.0),
        vel in prop::array::uniform3(-1.0f64..1.0),
        desired in prop::array::uniform3(-0.5f64..0.5),
    ) {
        let c = Vector3::new(0.0, 0.0, 1.5);
        let (p, vel, desired) = (Vector3::from(p) + c, Vector3::from(vel), Vector3::from(desired) + c);
        let h = 1e-6;
        for mode in [AnchorMode::Desired, AnchorMode::Boundary, AnchorMode::Blend] {
            let s = supervisor(mode);
            let out = s.evaluate(&p, &vel, &desired).unwrap();
            prop_assume!(out.signed_distance.abs() > 1e-4);
            let at = |t: f64| s.evaluate(&(p + vel * t), &vel, &desired).unwrap();
            let rate = (at(h).stiffness - at(-h).stiffness) / (2.0 * h);
            prop_assert!((rate - out.stiffness_rate).abs() < 1e-5 * (1.0 + rate.abs()));
            // Injected power: 1/2 dK/dt |e|^2, e the stretch of the varying spring.
            let e2 = match mode {
                AnchorMode::Desired => (p - desired).norm_squared(),
                _ if out.signed_distance > 0.0 => out.signed_distance.powi(2),
                _ => (p - desired).norm_squared(),
            };
            prop_assert!((out.injected_power - 0.5 * out.stiffness_rate * e2).abs() < 1e-12 * (1.0 + out.injected_power.abs()));
        }
    }
}

/// Work of the spring force around a closed loop (trapezoidal rule).
fn circulation(
    s: &Supervisor,
    desired: &Vector3<f64>,
    loop_at: &dyn Fn(f64) -> Vector3<f64>,
) -> f64 {
    let n = 20_000;
    let v = Vector3::zeros();
    let mut work = 0.0;
    for i in 0..n {
        let (a, b) = (
            loop_at(i as f64 / n as f64),
            loop_at((i + 1) as f64 / n as f64),
        );
        let fa = force(&s.evaluate(&a, &v, desired).unwrap(), &a);
        let fb = force(&s.evaluate(&b, &v, desired).unwrap(), &b);
        work += 0.5 * (fa + fb).dot(&(b - a));
    }
    work
}

#[test]
fn boundary_and_blend_springs_are_conservative_the_desired_one_is_not() {
    // A loop through the region and well outside it, desired position off-centre.
    let c = Vector3::new(0.0, 0.0, 1.5);
    let desired = c + Vector3::new(0.4, 0.2, 0.0);
    let tau = std::f64::consts::TAU;
    let crossing =
        |s: f64| c + Vector3::new(0.3 + 1.2 * (tau * s).cos(), 0.9 * (tau * s).sin(), 0.2);
    let outside =
        |s: f64| c + Vector3::new(2.0 + 0.5 * (tau * s).cos(), 0.5 * (tau * s).sin(), 0.0);
    let blend = circulation(&supervisor(AnchorMode::Blend), &desired, &crossing);
    assert!(blend.abs() < 1e-6, "blend {blend}");
    let boundary = circulation(&supervisor(AnchorMode::Boundary), &desired, &outside);
    assert!(boundary.abs() < 1e-6, "boundary {boundary}");
    // With the anchor at the desired position, K(d(p)) (p - p_d) has a curl:
    // stiffness variation pumps energy around this loop.
    let pumped = circulation(&supervisor(AnchorMode::Desired), &desired, &outside);
    assert!(pumped.abs() > 1e-2, "desired {pumped}");
}

/// A user's own region and law, plugged in as trait objects.
struct Floor {
    height: f64,
}

impl Region for Floor {
    /// The half-space above z = height is "inside".
    fn project(&self, p: &Vector3<f64>) -> Projection {
        Projection {
            signed_distance: self.height - p.z,
            nearest: Vector3::new(p.x, p.y, self.height),
            normal: -Vector3::z(),
        }
    }
}

struct Linear;

impl StiffnessLaw for Linear {
    fn evaluate(&self, d: f64) -> StiffnessValue {
        StiffnessValue {
            stiffness: 1.0 + 10.0 * d.max(0.0),
            slope: if d > 0.0 { 10.0 } else { 0.0 },
        }
    }
}

struct Broken;

impl Region for Broken {
    fn project(&self, _p: &Vector3<f64>) -> Projection {
        Projection {
            signed_distance: f64::NAN,
            nearest: Vector3::zeros(),
            normal: Vector3::z(),
        }
    }
}

struct Negative;

impl StiffnessLaw for Negative {
    fn evaluate(&self, _d: f64) -> StiffnessValue {
        StiffnessValue {
            stiffness: -1.0,
            slope: 0.0,
        }
    }
}

#[test]
fn user_types_plug_in_and_bad_outputs_are_refused() {
    fn send_sync<T: Send + Sync>(_: &T) {}
    let s = Supervisor::from_parts(
        Box::new(Floor { height: 0.5 }),
        Box::new(Linear),
        AnchorMode::Boundary,
    );
    send_sync(&s);
    let out = s
        .evaluate(
            &Vector3::new(1.0, 2.0, 0.3),
            &Vector3::new(0.0, 0.0, -0.1),
            &Vector3::new(0.0, 0.0, 1.0),
        )
        .unwrap();
    assert!((out.signed_distance - 0.2).abs() < 1e-15);
    assert!((out.stiffness - 3.0).abs() < 1e-15);
    assert!((out.stiffness_rate - 1.0).abs() < 1e-15); // 10 * (n . v) = 10 * 0.1
    assert_eq!(out.spring.anchor, Vector3::new(1.0, 2.0, 0.5));

    let zero = Vector3::zeros();
    let sphere = || Box::new(Sphere::new(zero, 1.0).unwrap());
    let s = Supervisor::from_parts(sphere(), Box::new(Linear), AnchorMode::Desired);
    assert_eq!(
        s.evaluate(&Vector3::new(f64::NAN, 0.0, 0.0), &zero, &zero),
        Err(SupervisorError::Input)
    );
    assert_eq!(
        s.evaluate(&zero, &Vector3::repeat(f64::INFINITY), &zero),
        Err(SupervisorError::Input)
    );
    let s = Supervisor::from_parts(Box::new(Broken), Box::new(Linear), AnchorMode::Desired);
    assert_eq!(
        s.evaluate(&zero, &zero, &zero),
        Err(SupervisorError::Region)
    );
    let s = Supervisor::from_parts(sphere(), Box::new(Negative), AnchorMode::Desired);
    assert_eq!(
        s.evaluate(&zero, &zero, &zero),
        Err(SupervisorError::Stiffness)
    );
}

/// Positive root of (k_in + gain d^2) d = f.
fn edge_equilibrium(k_in: f64, gain: f64, f: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, f / k_in.max(1e-12));
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if (k_in + gain * mid * mid) * mid > f {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The controller's composition of the two parts: the supervisor evaluates the
/// filter's current reference, then the filter steps with its spring.
fn run(
    s: &Supervisor,
    filter: &mut Admittance,
    desired: &TrajectorySample,
    wrench: &Vector6<f64>,
    steps: usize,
) -> SupervisorOutput {
    let mut last = None;
    for _ in 0..steps {
        let r = filter.reference();
        let out = s
            .evaluate(&r.position, &r.linear_velocity, &desired.position)
            .unwrap();
        filter.step(desired, wrench, &out.spring, 0.01).unwrap();
        last = Some(out);
    }
    last.unwrap()
}

#[test]
fn closed_on_the_admittance_a_push_out_settles_where_the_spring_balances_it() {
    let c = Vector3::new(0.0, 0.0, 1.5);
    let desired = TrajectorySample::at_rest(c, Rotation3::identity());
    let push = Vector6::new(6.0, 0.0, 0.0, 0.0, 0.0, 0.0);

    // Boundary anchor: outside, (k_in + a d^2) d = F, along the push.
    let s = supervisor(AnchorMode::Boundary);
    let mut filter = Admittance::new(&AdmittanceSettings::default()).unwrap();
    filter.reset(&desired);
    let out = run(&s, &mut filter, &desired, &push, 6000);
    let d = edge_equilibrium(2.0, 200.0, 6.0);
    let p = filter.reference().position;
    assert!(
        (p - (c + Vector3::new(1.0 + d, 0.0, 0.0))).norm() < 1e-6,
        "{p:?} vs d = {d}"
    );
    assert!((out.signed_distance - d).abs() < 1e-6);
    // Released, it comes back to the edge and stays there (the spring's
    // anchor is the edge itself while outside): within reach of the human.
    let out = run(&s, &mut filter, &desired, &Vector6::zeros(), 3000);
    assert!(
        out.signed_distance > -1e-9 && out.signed_distance < 1e-3,
        "{}",
        out.signed_distance
    );
    let later = run(&s, &mut filter, &desired, &Vector6::zeros(), 3000);
    assert!(later.signed_distance < out.signed_distance);

    // Blend: k_in (p - p_d) + (K - k_in) d n = F; released, back to p_d.
    let s = supervisor(AnchorMode::Blend);
    filter.reset(&desired);
    let out = run(&s, &mut filter, &desired, &push, 6000);
    let x = filter.reference().position.x;
    let d = x - 1.0;
    assert!(d > 0.0 && (out.signed_distance - d).abs() < 1e-9);
    assert!((2.0 * x + (out.stiffness - 2.0) * d - 6.0).abs() < 1e-6);
    run(&s, &mut filter, &desired, &Vector6::zeros(), 6000);
    assert!((filter.reference().position - c).norm() < 1e-3);

    // Desired anchor: K(d) |p - p_d| = F with d = |p - p_d| - 1.
    let s = supervisor(AnchorMode::Desired);
    filter.reset(&desired);
    let out = run(&s, &mut filter, &desired, &push, 6000);
    let x = filter.reference().position.x;
    assert!((out.stiffness * x - 6.0).abs() < 1e-6);
    assert!(x > 1.0 && out.signed_distance > 0.0);
    assert!((out.stiffness - (2.0 + 200.0 * (x - 1.0).powi(2))).abs() < 1e-9);
}
