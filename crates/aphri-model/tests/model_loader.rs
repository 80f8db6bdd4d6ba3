//! The loader accepts valid URDF + manifest pairs and rejects each bad input
//! with the right `ModelError` variant (never a panic).
#![allow(clippy::unwrap_used, missing_docs)]

mod model_common;

use std::path::Path;

use aphri_model::{Manifest, Model, ModelError};

/// A small valid robot: base, six tilted rotors, a revolute and a
/// prismatic joint, a massive fixed payload, an EE frame, a mesh with a
/// `package://` path that does not exist.
const URDF: &str = r#"<?xml version="1.0"?>
<robot name="test_bot">
  <link name="base">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.03"/>
    </inertial>
    <visual><geometry><mesh filename="package://no_such_package/meshes/base.stl"/></geometry></visual>
  </link>
  ROTORS
  <joint name="j1" type="revolute">
    <parent link="base"/>
    <child link="l1"/>
    <origin xyz="0 0 -0.1" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" effort="5" velocity="6"/>
  </joint>
  <link name="l1">
    <inertial>
      <origin xyz="0 0 -0.1" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.0002"/>
    </inertial>
  </link>
  <joint name="j2" type="prismatic">
    <parent link="l1"/>
    <child link="l2"/>
    <origin xyz="0 0 -0.2" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.1" upper="0.1" effort="20" velocity="1"/>
  </joint>
  <link name="l2">
    <inertial>
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.0001"/>
    </inertial>
  </link>
  <joint name="payload_joint" type="fixed">
    <parent link="l2"/>
    <child link="payload"/>
    <origin xyz="0 0 -0.1" rpy="0 0 0"/>
  </joint>
  <link name="payload">
    <inertial>
      <mass value="0.1"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/>
    </inertial>
  </link>
  <joint name="ee_joint" type="fixed">
    <parent link="l2"/>
    <child link="ee"/>
    <origin xyz="0 0 -0.12" rpy="0 0 0"/>
  </joint>
  <link name="ee"/>
</robot>
"#;

const MANIFEST: &str = r#"urdf = "test_bot.urdf"
base_link = "base"
ee_link = "ee"

[rotors]
links = ["r1", "r2", "r3", "r4", "r5", "r6"]
spin = ["ccw", "cw", "ccw", "cw", "ccw", "cw"]
thrust_coefficient = 1.3e-3
drag_to_thrust = 0.018
speed_min = 16.0
speed_max = 110.0
time_constant_up = 0.0125
time_constant_down = 0.025
"#;

fn rotors(tilt: f64) -> String {
    (0..6)
        .map(|i| {
            let psi = i as f64 * std::f64::consts::FRAC_PI_3;
            let t = if i % 2 == 0 { tilt } else { -tilt };
            format!(
                r#"<link name="r{k}"/>
  <joint name="r{k}_joint" type="fixed">
    <parent link="base"/>
    <child link="r{k}"/>
    <origin xyz="{x} {y} 0" rpy="{t} 0 {psi}"/>
  </joint>
  "#,
                k = i + 1,
                x = 0.3 * psi.cos(),
                y = 0.3 * psi.sin(),
            )
        })
        .collect()
}

fn urdf() -> String {
    URDF.replace("ROTORS", &rotors(0.35))
}

/// Loads `urdf` with `manifest`; an error of the URDF's contents must name
/// the URDF file, and the error it wraps is returned.
fn load(urdf: &str, manifest: &str) -> Result<Model, ModelError> {
    load_located(urdf, manifest).map_err(|e| match e {
        ModelError::Urdf { path, error, .. } => {
            assert_eq!(path, "dir/test_bot.urdf", "{error}");
            *error
        }
        other => other,
    })
}

/// Loads `urdf` with `manifest`, its errors as they are.
fn load_located(urdf: &str, manifest: &str) -> Result<Model, ModelError> {
    let m = Manifest::parse(manifest, Path::new("dir/test_bot.toml"))?;
    Model::from_urdf_str(urdf, &m)
}

/// The 1-based line of the first `needle` in `text`.
fn line_in(text: &str, needle: &str) -> usize {
    let at = text.find(needle).expect("test bug: needle not in the text");
    text[..at].matches('\n').count() + 1
}

fn load_urdf(urdf: &str) -> Result<Model, ModelError> {
    load(urdf, MANIFEST)
}

fn edit(from: &str, to: &str) -> String {
    let u = urdf();
    assert!(u.contains(from), "test bug: `{from}` not in the URDF");
    u.replacen(from, to, 1)
}

fn edit_manifest(from: &str, to: &str) -> String {
    assert!(
        MANIFEST.contains(from),
        "test bug: `{from}` not in the manifest"
    );
    MANIFEST.replacen(from, to, 1)
}

#[test]
fn valid_robot_loads_with_merged_fixed_links() {
    let m = load_urdf(&urdf()).unwrap();
    assert_eq!(m.dims().n_a, 2);
    assert_eq!(m.dims().n_p, 6);
    assert_eq!(m.joint_names().collect::<Vec<_>>(), ["j1", "j2"]);
    assert!(
        (m.total_mass() - 2.8).abs() < 1e-12,
        "payload merged: {}",
        m.total_mass()
    );
    assert_eq!(m.ee_link(), "ee");
    assert_eq!(m.urdf_path().unwrap(), Path::new("dir/test_bot.urdf"));
    // Every link is a frame; fixed links sit on their parent's body.
    let payload = m.frame_id("payload").unwrap();
    assert_eq!(m.frames()[payload].body, 2);
    let lim = m.limits();
    assert!((lim.input_upper[0] - 1.3e-3 * 110.0 * 110.0).abs() < 1e-12);
    assert!((lim.input_lower[0] - 1.3e-3 * 16.0 * 16.0).abs() < 1e-12);
    assert_eq!((lim.input_lower[6], lim.input_upper[6]), (-5.0, 5.0));
    assert_eq!((lim.input_lower[7], lim.input_upper[7]), (-20.0, 20.0));
    assert_eq!((lim.joint_lower[1], lim.joint_upper[1]), (-0.1, 0.1));
}

#[test]
fn bundled_model_is_the_paper_platform() {
    let m = model_common::bundled();
    assert_eq!((m.dims().n_a, m.dims().n_p, m.nv()), (3, 6, 9));
    assert_eq!(
        m.joint_names().collect::<Vec<_>>(),
        ["arm_joint_1", "arm_joint_2", "arm_joint_3"]
    );
    assert!((m.total_mass() - 3.54).abs() < 1e-12);
    // Rotors: 0.39 m from the centre, thrust axes tilted by 20 degrees, alternating.
    for (i, r) in m.rotors().iter().enumerate() {
        assert!((r.position.norm() - 0.39).abs() < 1e-6);
        assert!((r.axis.z - 20f64.to_radians().cos()).abs() < 1e-6);
        // Roll by +20 deg about the radial arm for odd-numbered rotors
        // (index 0, 2, 4) tips the thrust towards -tangential.
        let tangential = r.position.normalize().cross(&r.axis).z;
        let expected = if i % 2 == 0 { -1.0 } else { 1.0 } * 20f64.to_radians().sin();
        assert!(
            (tangential - expected).abs() < 1e-6,
            "rotor {i}: {tangential}"
        );
    }
}

#[test]
fn continuous_joint_is_an_unlimited_revolute() {
    let u = edit(
        r#"<joint name="j1" type="revolute">"#,
        r#"<joint name="j1" type="continuous">"#,
    )
    .replacen(r#"lower="-1.5" upper="1.5" "#, "", 1);
    let m = load_urdf(&u).unwrap();
    assert_eq!(m.limits().joint_lower[0], f64::NEG_INFINITY);
    assert_eq!(m.limits().input_upper[6], 5.0);
}

#[test]
fn missing_inertial_on_moving_link() {
    let u = edit(
        r#"<link name="l1">
    <inertial>
      <origin xyz="0 0 -0.1" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.0002"/>
    </inertial>
  </link>"#,
        r#"<link name="l1"/>"#,
    );
    assert_eq!(
        load_urdf(&u).unwrap_err(),
        ModelError::MissingInertial { link: "l1".into() }
    );
}

#[test]
fn missing_inertial_on_base() {
    let u = edit(
        r#"<mass value="2.0"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.03"/>"#,
        "",
    )
    .replacen(
        "<inertial>\n      <origin xyz=\"0 0 0\" rpy=\"0 0 0\"/>\n      \n    </inertial>",
        "",
        1,
    );
    assert_eq!(
        load_urdf(&u).unwrap_err(),
        ModelError::MissingInertial {
            link: "base".into()
        }
    );
}

#[test]
fn missing_mass_element() {
    let u = edit(r#"<mass value="0.4"/>"#, "");
    assert_eq!(
        load_urdf(&u).unwrap_err(),
        ModelError::IncompleteInertial {
            link: "l1".into(),
            what: "<mass value>".into()
        }
    );
}

#[test]
fn missing_inertia_attribute() {
    let u = edit(
        r#"ixx="0.002" ixy="0" ixz="0" iyy="0.002""#,
        r#"ixx="0.002" ixy="0" ixz="0""#,
    );
    assert_eq!(
        load_urdf(&u).unwrap_err(),
        ModelError::IncompleteInertial {
            link: "l1".into(),
            what: "<inertia iyy>".into()
        }
    );
}

#[test]
fn zero_and_negative_mass() {
    let u = edit(r#"<mass value="0.4"/>"#, r#"<mass value="0"/>"#);
    assert_eq!(
        load_urdf(&u).unwrap_err(),
        ModelError::NonPositiveMass {
            link: "l1".into(),
            mass: 0.0
        }
    );
    // A massive fixed link must have positive mass too.
    let u = edit(r#"<mass value="0.1"/>"#, r#"<mass value="-0.1"/>"#);
    assert_eq!(
        load_urdf(&u).unwrap_err(),
        ModelError::NonPositiveMass {
            link: "payload".into(),
            mass: -0.1
        }
    );
}

#[test]
fn non_positive_definite_inertia() {
    let u = edit(
        r#"ixx="0.002" ixy="0" ixz="0" iyy="0.002""#,
        r#"ixx="-0.002" ixy="0" ixz="0" iyy="0.002""#,
    );
    assert!(
        matches!(load_urdf(&u).unwrap_err(), ModelError::InvalidInertia { link, .. } if link == "l1")
    );
    let u = edit(
        r#"ixx="0.002" ixy="0" ixz="0""#,
        r#"ixx="0.002" ixy="0.01" ixz="0""#,
    );
    assert!(
        matches!(load_urdf(&u).unwrap_err(), ModelError::InvalidInertia { link, .. } if link == "l1")
    );
}

#[test]
fn triangle_inequality_violation() {
    let u = edit(
        r#"ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.0001""#,
        r#"ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.0030""#,
    );
    let e = load_urdf(&u).unwrap_err();
    assert!(
        matches!(&e, ModelError::InvalidInertia { link, reason } if link == "l2" && reason.contains("triangle")),
        "{e}"
    );
}

#[test]
fn nan_and_infinite_numbers() {
    let u = edit(
        r#"<origin xyz="0 0 -0.2" rpy="0 0 0"/>"#,
        r#"<origin xyz="0 NaN -0.2" rpy="0 0 0"/>"#,
    );
    assert_eq!(
        load_urdf(&u).unwrap_err(),
        ModelError::NonFiniteValue {
            element: "joint `j2`".into(),
            attribute: "origin xyz".into()
        }
    );
    let u = edit(r#"<mass value="0.3"/>"#, r#"<mass value="inf"/>"#);
    assert_eq!(
        load_urdf(&u).unwrap_err(),
        ModelError::NonFiniteValue {
            element: "link `l2`".into(),
            attribute: "mass".into()
        }
    );
    let u = edit(r#"effort="5""#, r#"effort="inf""#);
    assert!(matches!(
        load_urdf(&u).unwrap_err(),
        ModelError::NonFiniteValue { .. }
    ));
    let u = edit(r#"<axis xyz="0 1 0"/>"#, r#"<axis xyz="0 nan 0"/>"#);
    assert!(
        matches!(load_urdf(&u).unwrap_err(), ModelError::NonFiniteValue { attribute, .. } if attribute == "axis")
    );
}

#[test]
fn unsupported_joint_types() {
    for kind in ["floating", "planar", "spherical", "ball"] {
        let u = edit(
            r#"<joint name="j2" type="prismatic">"#,
            &format!(r#"<joint name="j2" type="{kind}">"#),
        );
        assert_eq!(
            load_urdf(&u).unwrap_err(),
            ModelError::UnsupportedJoint {
                joint: "j2".into(),
                kind: kind.into()
            }
        );
    }
}

#[test]
fn missing_limits() {
    let u = edit(
        r#"<limit lower="-1.5" upper="1.5" effort="5" velocity="6"/>"#,
        "",
    );
    assert_eq!(
        load_urdf(&u).unwrap_err(),
        ModelError::MissingLimit {
            joint: "j1".into(),
            what: "<limit>".into()
        }
    );
    let u = edit(r#"effort="5" "#, "");
    assert_eq!(
        load_urdf(&u).unwrap_err(),
        ModelError::MissingLimit {
            joint: "j1".into(),
            what: "<limit effort>".into()
        }
    );
    let u = edit(r#"lower="-0.1" "#, "");
    assert_eq!(
        load_urdf(&u).unwrap_err(),
        ModelError::MissingLimit {
            joint: "j2".into(),
            what: "<limit lower>".into()
        }
    );
}

#[test]
fn lower_above_upper() {
    let u = edit(r#"lower="-1.5" upper="1.5""#, r#"lower="1.5" upper="-1.5""#);
    assert!(
        matches!(load_urdf(&u).unwrap_err(), ModelError::InvalidLimit { joint, .. } if joint == "j1")
    );
}

#[test]
fn zero_axis() {
    let u = edit(r#"<axis xyz="0 1 0"/>"#, r#"<axis xyz="0 0 0"/>"#);
    assert_eq!(
        load_urdf(&u).unwrap_err(),
        ModelError::InvalidAxis { joint: "j1".into() }
    );
}

#[test]
fn graph_not_a_tree() {
    // A link with two parents.
    let u = edit(
        r#"<link name="ee"/>"#,
        r#"<link name="ee"/>
  <joint name="second_parent" type="fixed"><parent link="base"/><child link="l2"/></joint>"#,
    );
    assert!(matches!(
        load_urdf(&u).unwrap_err(),
        ModelError::NotATree { .. }
    ));
    // A cycle detached from the root.
    let u = edit(
        r#"<link name="ee"/>"#,
        r#"<link name="ee"/>
  <link name="a"/><link name="b"/>
  <joint name="ab" type="fixed"><parent link="a"/><child link="b"/></joint>
  <joint name="ba" type="fixed"><parent link="b"/><child link="a"/></joint>"#,
    );
    assert!(matches!(
        load_urdf(&u).unwrap_err(),
        ModelError::NotATree { .. }
    ));
    // A joint onto its own parent.
    let u = edit(
        r#"<link name="ee"/>"#,
        r#"<link name="ee"/>
  <joint name="self" type="fixed"><parent link="ee"/><child link="ee"/></joint>"#,
    );
    assert!(matches!(
        load_urdf(&u).unwrap_err(),
        ModelError::NotATree { .. }
    ));
}

#[test]
fn several_roots() {
    let u = edit(
        r#"<link name="ee"/>"#,
        r#"<link name="ee"/><link name="orphan"/>"#,
    );
    assert_eq!(
        load_urdf(&u).unwrap_err(),
        ModelError::RootCount {
            roots: vec!["base".into(), "orphan".into()]
        }
    );
}

#[test]
fn joint_to_unknown_link() {
    let u = edit(r#"<child link="ee"/>"#, r#"<child link="nowhere"/>"#);
    assert_eq!(
        load_urdf(&u).unwrap_err(),
        ModelError::UnknownLink {
            joint: "ee_joint".into(),
            link: "nowhere".into()
        }
    );
}

#[test]
fn duplicate_names() {
    let u = edit(
        r#"<link name="ee"/>"#,
        r#"<link name="ee"/><link name="ee"/>"#,
    );
    assert_eq!(
        load_urdf(&u).unwrap_err(),
        ModelError::DuplicateName {
            kind: "link",
            name: "ee".into()
        }
    );
    let u = edit(
        r#"<joint name="j2" type="prismatic">"#,
        r#"<joint name="j1" type="prismatic">"#,
    );
    assert_eq!(
        load_urdf(&u).unwrap_err(),
        ModelError::DuplicateName {
            kind: "joint",
            name: "j1".into()
        }
    );
    let m = edit_manifest(r#""r6"]"#, r#""r1"]"#);
    assert_eq!(
        load(&urdf(), &m).unwrap_err(),
        ModelError::DuplicateName {
            kind: "rotor",
            name: "r1".into()
        }
    );
}

#[test]
fn missing_base_ee_or_rotor_link() {
    let m = edit_manifest(r#"base_link = "base""#, r#"base_link = "chassis""#);
    assert_eq!(
        load(&urdf(), &m).unwrap_err(),
        ModelError::MissingLink {
            role: "base",
            link: "chassis".into()
        }
    );
    let m = edit_manifest(r#"ee_link = "ee""#, r#"ee_link = "gripper""#);
    assert_eq!(
        load(&urdf(), &m).unwrap_err(),
        ModelError::MissingLink {
            role: "end-effector",
            link: "gripper".into()
        }
    );
    let m = edit_manifest(r#""r6"]"#, r#""r7"]"#);
    assert_eq!(
        load(&urdf(), &m).unwrap_err(),
        ModelError::MissingLink {
            role: "rotor",
            link: "r7".into()
        }
    );
}

#[test]
fn base_must_be_the_root() {
    let m = edit_manifest(r#"base_link = "base""#, r#"base_link = "l1""#);
    assert_eq!(
        load(&urdf(), &m).unwrap_err(),
        ModelError::BaseNotRoot {
            base: "l1".into(),
            root: "base".into()
        }
    );
}

#[test]
fn rotor_must_sit_on_the_base() {
    let m = edit_manifest(r#""r6"]"#, r#""payload"]"#);
    assert_eq!(
        load(&urdf(), &m).unwrap_err(),
        ModelError::RotorNotOnBase {
            link: "payload".into()
        }
    );
}

#[test]
fn rank_deficient_allocation() {
    // Untilted coplanar rotors cannot produce lateral forces.
    let u = URDF.replace("ROTORS", &rotors(0.0));
    assert_eq!(
        load_urdf(&u).unwrap_err(),
        ModelError::RankDeficientAllocation { rank: 4 }
    );
}

#[test]
fn fewer_than_six_rotors() {
    let m = edit_manifest(r#", "r6"]"#, "]").replacen(r#", "cw"]"#, "]", 1);
    assert_eq!(
        load(&urdf(), &m).unwrap_err(),
        ModelError::TooFewRotors { count: 5 }
    );
}

fn manifest_error(text: &str) -> (String, Option<usize>, String) {
    match Manifest::parse(text, Path::new("m.toml")).unwrap_err() {
        ModelError::Manifest {
            key, line, message, ..
        } => (key, line, message),
        e => panic!("not a manifest error: {e}"),
    }
}

#[test]
fn bad_manifest_values_name_key_and_line() {
    let (key, line, _) = manifest_error(&edit_manifest(
        "thrust_coefficient = 1.3e-3",
        "thrust_coefficient = -1.0",
    ));
    assert_eq!((key.as_str(), line), ("rotors.thrust_coefficient", Some(8)));
    let (key, line, _) = manifest_error(&edit_manifest("speed_min = 16.0", "speed_min = 200.0"));
    assert_eq!((key.as_str(), line), ("rotors.speed_min", Some(10)));
    let (key, _, _) = manifest_error(&edit_manifest(
        "drag_to_thrust = 0.018",
        "drag_to_thrust = nan",
    ));
    assert_eq!(key, "rotors.drag_to_thrust");
    let (key, _, _) = manifest_error(&edit_manifest(
        "time_constant_down = 0.025",
        "time_constant_down = 0.0",
    ));
    assert_eq!(key, "rotors.time_constant_down");
    let (key, line, _) = manifest_error(&edit_manifest(r#""ccw", "cw"]"#, r#""ccw", "up"]"#));
    assert_eq!((key.as_str(), line), ("rotors.spin", Some(7)));
    let (key, _, msg) = manifest_error(&edit_manifest(r#", "cw"]"#, "]"));
    assert_eq!(key, "rotors.spin", "{msg}");
    // Missing and unknown keys: the TOML layer names them, with the line.
    let (key, line, msg) = manifest_error(&edit_manifest(r#"urdf = "test_bot.urdf""#, ""));
    assert_eq!((key.as_str(), line), ("urdf", None), "{msg}");
    let (key, line, msg) = manifest_error(&edit_manifest(
        "speed_max = 110.0",
        "speed_max = 110.0\nspeed_mx = 1.0",
    ));
    assert_eq!((key.as_str(), line), ("rotors.speed_mx", Some(12)), "{msg}");
    // A syntax error has a line but no key.
    let (key, line, _) = manifest_error(&edit_manifest("speed_max = 110.0", "speed_max = = 110.0"));
    assert_eq!((key.as_str(), line), ("", Some(11)));
    // Wrong home length is reported against the URDF's joint count.
    let m = format!("{MANIFEST}\n[arm]\nhome = [0.0]\n");
    let e = load(&urdf(), &m).unwrap_err();
    assert!(
        matches!(&e, ModelError::Manifest { key, line: Some(16), .. } if key == "arm.home"),
        "{e}"
    );
}

#[test]
fn manifest_errors_read_file_line_key_what() {
    let text = edit_manifest("speed_min = 16.0", "speed_min = 200.0");
    let e = Manifest::parse(&text, Path::new("m.toml")).unwrap_err();
    assert_eq!(
        e.to_string(),
        "m.toml:10: rotors.speed_min: speed_min 200 must be smaller than speed_max 110"
    );
    let e =
        Manifest::parse(&edit_manifest(r#"ee_link = "ee""#, ""), Path::new("m.toml")).unwrap_err();
    assert_eq!(e.to_string(), "m.toml: ee_link: required, but missing");
    let text = edit_manifest("speed_max = 110.0", "speed_max = = 110.0");
    let e = Manifest::parse(&text, Path::new("m.toml")).unwrap_err();
    assert!(e.to_string().starts_with("m.toml:11: "), "{e}");
    // A home outside the joint limits is the manifest's `arm.home`.
    let m = format!("{MANIFEST}\n[arm]\nhome = [3.0, 0.0]\n");
    let e = load_located(&urdf(), &m).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("dir/test_bot.toml:16: arm.home: home configuration: joint `j1` at 3"),
        "{e}"
    );
}

#[test]
fn a_urdf_given_as_the_manifest_is_named_as_such() {
    let e = Manifest::parse(&urdf(), Path::new("robot.urdf")).unwrap_err();
    assert_eq!(
        e,
        ModelError::NotToml {
            path: "robot.urdf".into(),
            kind: "a URDF (XML)"
        }
    );
    assert_eq!(
        e.to_string(),
        "robot.urdf: this is a URDF (XML), not a TOML model manifest (the manifest names the URDF in its `urdf` key)"
    );
}

#[test]
fn urdf_errors_name_the_file_and_the_line_of_the_element() {
    let u = edit(
        r#"<joint name="j2" type="prismatic">"#,
        r#"<joint name="j2" type="floating">"#,
    );
    let line = line_in(&u, r#"<joint name="j2""#);
    let e = load_located(&u, MANIFEST).unwrap_err();
    assert!(
        matches!(&e, ModelError::Urdf { path, line: Some(l), .. } if path == "dir/test_bot.urdf" && *l == line),
        "{e:?}"
    );
    assert_eq!(
        e.to_string(),
        format!(
            "dir/test_bot.urdf:{line}: joint `j2`: unsupported type `floating` (use revolute, continuous, prismatic or fixed)"
        )
    );
    let u = edit(r#"<mass value="0.4"/>"#, r#"<mass value="-0.4"/>"#);
    let line = line_in(&u, r#"<link name="l1">"#);
    assert_eq!(
        load_located(&u, MANIFEST).unwrap_err().to_string(),
        format!("dir/test_bot.urdf:{line}: link `l1`: mass -0.4 is not positive")
    );
    // An error that names no element still names the file.
    let u = URDF.replace("ROTORS", &rotors(0.0));
    assert_eq!(
        load_located(&u, MANIFEST).unwrap_err().to_string(),
        "dir/test_bot.urdf: allocation matrix G_w has rank 4 < 6: the rotor geometry is not fully actuated"
    );
    // XML errors: the parser's line.
    let e = load_located("<robot>\n<link name=\"base\">\n</robot>\n", MANIFEST).unwrap_err();
    assert!(
        matches!(&e, ModelError::UrdfSyntax { path, line: Some(3), .. } if path == "dir/test_bot.urdf"),
        "{e:?}"
    );
    assert!(
        e.to_string()
            .starts_with("dir/test_bot.urdf:3: not well-formed XML"),
        "{e}"
    );
}

#[test]
fn not_well_formed_xml_and_missing_files() {
    assert!(matches!(
        load_urdf("<robot><link name=\"base\"></robot>").unwrap_err(),
        ModelError::UrdfSyntax { path, line: Some(1), .. } if path == "dir/test_bot.urdf"
    ));
    assert!(matches!(
        load_urdf("<model/>").unwrap_err(),
        ModelError::UrdfSyntax { path, line: None, .. } if path == "dir/test_bot.urdf"
    ));
    assert!(matches!(
        Model::from_manifest("/nonexistent/x.toml").unwrap_err(),
        ModelError::Io { .. }
    ));
    let dir = std::env::temp_dir().join(format!("aphri_loader_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let manifest = dir.join("m.toml");
    std::fs::write(&manifest, MANIFEST).unwrap();
    let e = Model::from_manifest(&manifest).unwrap_err();
    assert!(
        matches!(&e, ModelError::Io { path, .. } if path.ends_with("test_bot.urdf")),
        "{e}"
    );
    std::fs::write(dir.join("test_bot.urdf"), urdf()).unwrap();
    assert!(Model::from_manifest(&manifest).is_ok());
    std::fs::remove_dir_all(&dir).unwrap();
}

mod no_panic {
    use super::*;
    use proptest::prelude::*;

    /// Snaps a byte offset down to a char boundary.
    fn boundary(s: &str, mut i: usize) -> usize {
        i = i.min(s.len());
        while !s.is_char_boundary(i) {
            i -= 1;
        }
        i
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

        /// Damaged inputs (a span cut out and a token pasted in) give an
        /// error or a model, never a panic.
        #[test]
        fn damaged_inputs_never_panic(
            at in 0usize..6000,
            len in 0usize..40,
            token in prop::sample::select(vec![
                "", "nan", "-1", "0", "inf", "1e400", "\"", "<", "/>", "<joint name=\"x\" type=\"fixed\">",
                "<link name=\"base\"/>", "<inertial/>", "type=\"floating\"", "ü",
            ]),
            in_manifest in any::<bool>(),
        ) {
            let (mut u, mut m) = (urdf(), MANIFEST.to_owned());
            let target = if in_manifest { &mut m } else { &mut u };
            let a = boundary(target, at % (target.len() + 1));
            let b = boundary(target, a + len);
            target.replace_range(a..b, token);
            let _ = load(&u, &m);
        }
    }
}
