//! Strict URDF import: a raw-XML pass for what `urdf-rs` would silently
//! default (missing `<inertial>`, `<mass>`, `<limit>` and their attributes,
//! unknown joint types), then `urdf-rs` for the numbers, then checks of the
//! graph, the numbers and the inertias, and the merge of fixed joints.
//!
//! Rules (see the book, "What the loader rejects"):
//! - the base link and every link on a revolute, continuous or prismatic
//!   joint must carry an `<inertial>` with `<mass value>` > 0 and a full
//!   `<inertia>` (positive definite, triangle inequality);
//! - a link on a fixed joint may omit `<inertial>` (a pure frame such as the
//!   end effector or a rotor); if it has one, the same checks apply;
//! - revolute and prismatic joints need `<limit lower upper effort velocity>`;
//!   continuous joints need `<limit effort velocity>` and have no position limits;
//! - floating, planar and spherical joints are rejected;
//! - visual and collision elements (and their mesh paths) are ignored.

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{Matrix3, Rotation3, Vector3};

use crate::builder::{JointSpec, ModelBuilder};
use crate::error::ModelError;
use crate::manifest::Manifest;
use crate::model::{JointKind, Model, check_inertia};
use crate::spatial::{Inertia, Transform};

/// What the raw XML says about one joint.
#[derive(Debug, Clone)]
struct RawJoint {
    name: String,
    kind: String,
    parent: String,
    child: String,
}

fn syntax(path: &str, line: Option<usize>, message: impl Into<String>) -> ModelError {
    ModelError::UrdfSyntax {
        path: path.to_owned(),
        line,
        message: message.into(),
    }
}

/// The lines of the `<link>` and `<joint>` start tags: (tag, name, line).
#[derive(Default)]
struct Lines(Vec<(String, Option<String>, usize)>);

impl Lines {
    /// The line of the `<tag name="name">` (the last one of that name).
    fn of(&self, tag: &str, name: Option<&str>) -> Option<usize> {
        self.0
            .iter()
            .rev()
            .find(|(t, n, _)| t == tag && n.as_deref() == name)
            .map(|(_, _, l)| *l)
    }

    /// The line of the link or joint that `error` names.
    fn of_error(&self, error: &ModelError) -> Option<usize> {
        use ModelError as E;
        let named = |element: &str| {
            let (tag, name) = element.split_once(' ')?;
            self.of(tag, Some(name.trim_matches('`')))
        };
        match error {
            E::MissingInertial { link }
            | E::IncompleteInertial { link, .. }
            | E::NonPositiveMass { link, .. }
            | E::InvalidInertia { link, .. }
            | E::RotorNotOnBase { link } => self.of("link", Some(link)),
            E::UnsupportedJoint { joint, .. }
            | E::MissingLimit { joint, .. }
            | E::InvalidLimit { joint, .. }
            | E::InvalidAxis { joint }
            | E::UnknownLink { joint, .. } => self.of("joint", Some(joint)),
            E::DuplicateName { kind, name } => {
                self.of(if *kind == "joint" { "joint" } else { "link" }, Some(name))
            }
            E::NonFiniteValue { element, .. } | E::NotARotation { element, .. } => named(element),
            _ => None,
        }
    }
}

/// Parses the XML of a URDF, noting the line of every `<link>` and `<joint>`.
fn read_xml(text: &str, path: &str) -> Result<(xml::Element, Lines), ModelError> {
    let mut parser = xml::Parser::new();
    let mut builder = xml::ElementBuilder::new();
    let mut lines = Lines::default();
    let mut line = 0;
    for chunk in text.split_inclusive('\n') {
        line += 1;
        parser.feed_str(chunk);
        for event in parser.by_ref() {
            if let Ok(xml::Event::ElementStart(tag)) = &event
                && (tag.name == "link" || tag.name == "joint")
            {
                let name = tag.attributes.get(&("name".to_owned(), None)).cloned();
                lines.0.push((tag.name.clone(), name, line));
            }
            match builder.handle_event(event) {
                None => {}
                Some(Ok(root)) => return Ok((root, lines)),
                Some(Err(xml::BuilderError::Parser(e))) => {
                    return Err(syntax(
                        path,
                        Some(e.line as usize),
                        format!("not well-formed XML: {}", e.msg),
                    ));
                }
                Some(Err(e)) => {
                    return Err(syntax(
                        path,
                        Some(line),
                        format!("not well-formed XML: {e}"),
                    ));
                }
            }
        }
    }
    Err(syntax(
        path,
        None,
        "not well-formed XML: no complete root element",
    ))
}

/// What the raw pass found: link names in order, whether each link has an
/// `<inertial>`, and the joints.
struct RawRobot {
    links: Vec<String>,
    has_inertial: HashMap<String, bool>,
    joints: Vec<RawJoint>,
}

/// The raw pass: names, joint types, parent/child, presence of elements.
fn raw_pass(root: &xml::Element, lines: &Lines, path: &str) -> Result<RawRobot, ModelError> {
    if root.name != "robot" {
        return Err(syntax(
            path,
            None,
            format!("root element is <{}>, not <robot>", root.name),
        ));
    }
    let mut links = Vec::new();
    let mut has_inertial = HashMap::new();
    for link in root.get_children("link", None) {
        let name = link
            .get_attribute("name", None)
            .ok_or_else(|| syntax(path, lines.of("link", None), "a <link> has no name"))?
            .to_owned();
        if has_inertial.contains_key(&name) {
            return Err(ModelError::DuplicateName { kind: "link", name });
        }
        let inertial = link.get_child("inertial", None);
        if let Some(inertial) = inertial {
            match inertial.get_child("mass", None) {
                Some(m) if m.get_attribute("value", None).is_some() => {}
                _ => {
                    return Err(ModelError::IncompleteInertial {
                        link: name,
                        what: "<mass value>".into(),
                    });
                }
            }
            let inertia = inertial.get_child("inertia", None).ok_or_else(|| {
                ModelError::IncompleteInertial {
                    link: name.clone(),
                    what: "<inertia>".into(),
                }
            })?;
            for a in ["ixx", "ixy", "ixz", "iyy", "iyz", "izz"] {
                if inertia.get_attribute(a, None).is_none() {
                    return Err(ModelError::IncompleteInertial {
                        link: name,
                        what: format!("<inertia {a}>"),
                    });
                }
            }
        }
        has_inertial.insert(name.clone(), inertial.is_some());
        links.push(name);
    }
    let mut joints: Vec<RawJoint> = Vec::new();
    for joint in root.get_children("joint", None) {
        let name = joint
            .get_attribute("name", None)
            .ok_or_else(|| syntax(path, lines.of("joint", None), "a <joint> has no name"))?
            .to_owned();
        if joints.iter().any(|j| j.name == name) {
            return Err(ModelError::DuplicateName {
                kind: "joint",
                name,
            });
        }
        let kind = joint
            .get_attribute("type", None)
            .ok_or_else(|| {
                syntax(
                    path,
                    lines.of("joint", Some(&name)),
                    format!("joint `{name}` has no type"),
                )
            })?
            .to_owned();
        match kind.as_str() {
            "revolute" | "continuous" | "prismatic" | "fixed" => {}
            _ => return Err(ModelError::UnsupportedJoint { joint: name, kind }),
        }
        let link_of = |tag: &str| -> Result<String, ModelError> {
            joint
                .get_child(tag, None)
                .and_then(|e| e.get_attribute("link", None))
                .map(str::to_owned)
                .ok_or_else(|| {
                    syntax(
                        path,
                        lines.of("joint", Some(&name)),
                        format!("joint `{name}` has no <{tag} link>"),
                    )
                })
        };
        let parent = link_of("parent")?;
        let child = link_of("child")?;
        let limit = joint.get_child("limit", None).map(|l| {
            ["lower", "upper", "effort", "velocity"]
                .into_iter()
                .filter(|a| l.get_attribute(a, None).is_some())
                .map(str::to_owned)
                .collect::<Vec<_>>()
        });
        let required: &[&str] = match kind.as_str() {
            "revolute" | "prismatic" => &["lower", "upper", "effort", "velocity"],
            "continuous" => &["effort", "velocity"],
            _ => &[],
        };
        if !required.is_empty() {
            let Some(present) = &limit else {
                return Err(ModelError::MissingLimit {
                    joint: name,
                    what: "<limit>".into(),
                });
            };
            for a in required {
                if !present.iter().any(|p| p == a) {
                    return Err(ModelError::MissingLimit {
                        joint: name,
                        what: format!("<limit {a}>"),
                    });
                }
            }
        }
        joints.push(RawJoint {
            name,
            kind,
            parent,
            child,
        });
    }
    Ok(RawRobot {
        links,
        has_inertial,
        joints,
    })
}

fn pose(p: &urdf_rs::Pose) -> Transform {
    let [r, pi, y] = p.rpy.0;
    Transform::new(
        Rotation3::from_euler_angles(r, pi, y).into_inner(),
        Vector3::new(p.xyz.0[0], p.xyz.0[1], p.xyz.0[2]),
    )
}

fn check_finite(element: &str, attribute: &str, values: &[f64]) -> Result<(), ModelError> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(ModelError::NonFiniteValue {
            element: element.to_owned(),
            attribute: attribute.to_owned(),
        })
    }
}

/// The inertia of a link in its own frame, checked.
fn link_inertia(link: &urdf_rs::Link) -> Result<Inertia, ModelError> {
    let el = format!("link `{}`", link.name);
    let i = &link.inertial;
    check_finite(&el, "inertial origin xyz", &i.origin.xyz.0)?;
    check_finite(&el, "inertial origin rpy", &i.origin.rpy.0)?;
    check_finite(&el, "mass", &[i.mass.value])?;
    let t = &i.inertia;
    check_finite(&el, "inertia", &[t.ixx, t.ixy, t.ixz, t.iyy, t.iyz, t.izz])?;
    let local = Matrix3::new(
        t.ixx, t.ixy, t.ixz, t.ixy, t.iyy, t.iyz, t.ixz, t.iyz, t.izz,
    );
    check_inertia(&link.name, i.mass.value, &local)?;
    let o = pose(&i.origin);
    let ic = o.rot * local * o.rot.transpose();
    Ok(Inertia::from_com(i.mass.value, o.trans, ic))
}

impl Model {
    /// Loads the manifest at `path` and the URDF it names.
    pub fn from_manifest(path: impl AsRef<Path>) -> Result<Model, ModelError> {
        let manifest = Manifest::from_file(path.as_ref())?;
        let text = std::fs::read_to_string(&manifest.urdf).map_err(|e| ModelError::Io {
            path: manifest.urdf.display().to_string(),
            message: e.to_string(),
        })?;
        Self::from_urdf_str(&text, &manifest)
    }

    /// Builds a model from URDF text and a parsed manifest (the manifest's
    /// `urdf` path is recorded but not read). Every error names the URDF
    /// file, and the line of the link or joint it is about when it names
    /// one; an error of the manifest's `arm.home` names the manifest.
    pub fn from_urdf_str(text: &str, manifest: &Manifest) -> Result<Model, ModelError> {
        let path = manifest.urdf.display().to_string();
        let (root, lines) = read_xml(text, &path)?;
        Self::from_urdf_xml(text, &root, &lines, manifest).map_err(|e| match e {
            ModelError::UrdfSyntax { .. } | ModelError::Manifest { .. } => e,
            ModelError::HomeOutsideLimits { .. } => ModelError::Manifest {
                path: manifest.path.display().to_string(),
                key: "arm.home".into(),
                line: manifest.home_line,
                message: e.to_string(),
            },
            other => ModelError::Urdf {
                path: path.clone(),
                line: lines.of_error(&other),
                error: Box::new(other),
            },
        })
    }

    fn from_urdf_xml(
        text: &str,
        root: &xml::Element,
        lines: &Lines,
        manifest: &Manifest,
    ) -> Result<Model, ModelError> {
        let path = manifest.urdf.display().to_string();
        let RawRobot {
            links,
            has_inertial,
            joints: raw_joints,
        } = raw_pass(root, lines, &path)?;
        // Graph: every joint names known links, every link has at most one parent.
        let mut parent_joint: HashMap<&str, usize> = HashMap::new();
        for (k, j) in raw_joints.iter().enumerate() {
            for l in [&j.parent, &j.child] {
                if !has_inertial.contains_key(l) {
                    return Err(ModelError::UnknownLink {
                        joint: j.name.clone(),
                        link: l.clone(),
                    });
                }
            }
            if j.parent == j.child {
                return Err(ModelError::NotATree {
                    message: format!("joint `{}` connects link `{}` to itself", j.name, j.child),
                });
            }
            if let Some(&other) = parent_joint.get(j.child.as_str()) {
                return Err(ModelError::NotATree {
                    message: format!(
                        "link `{}` is the child of both `{}` and `{}`",
                        j.child, raw_joints[other].name, j.name
                    ),
                });
            }
            parent_joint.insert(&j.child, k);
        }
        let roots: Vec<String> = links
            .iter()
            .filter(|l| !parent_joint.contains_key(l.as_str()))
            .cloned()
            .collect();
        if roots.len() != 1 {
            return Err(ModelError::RootCount { roots });
        }
        let root = &roots[0];
        for (role, l) in [
            ("base", &manifest.base_link),
            ("end-effector", &manifest.ee_link),
        ] {
            if !has_inertial.contains_key(l) {
                return Err(ModelError::MissingLink {
                    role,
                    link: l.clone(),
                });
            }
        }
        for l in &manifest.rotor_links {
            if !has_inertial.contains_key(l) {
                return Err(ModelError::MissingLink {
                    role: "rotor",
                    link: l.clone(),
                });
            }
        }
        if &manifest.base_link != root {
            return Err(ModelError::BaseNotRoot {
                base: manifest.base_link.clone(),
                root: root.clone(),
            });
        }
        // Mass rules before reading numbers (urdf-rs would fill zeros).
        if !has_inertial[root.as_str()] {
            return Err(ModelError::MissingInertial { link: root.clone() });
        }
        for j in &raw_joints {
            if j.kind != "fixed" && !has_inertial[j.child.as_str()] {
                return Err(ModelError::MissingInertial {
                    link: j.child.clone(),
                });
            }
        }
        let robot =
            urdf_rs::read_from_string(text).map_err(|e| syntax(&path, None, e.to_string()))?;
        let link_by_name: HashMap<&str, &urdf_rs::Link> =
            robot.links.iter().map(|l| (l.name.as_str(), l)).collect();
        let joint_by_name: HashMap<&str, &urdf_rs::Joint> =
            robot.joints.iter().map(|j| (j.name.as_str(), j)).collect();
        let base = link_by_name
            .get(root.as_str())
            .ok_or_else(|| syntax(&path, None, format!("link `{root}` not parsed")))?;
        let mut builder = ModelBuilder::new(&robot.name, root, link_inertia(base)?);
        builder.urdf_path(manifest.urdf.clone());
        // Depth-first from the root, children in declaration order, so that
        // parents precede children.
        let mut children: HashMap<&str, Vec<usize>> = HashMap::new();
        for (k, j) in raw_joints.iter().enumerate() {
            children.entry(j.parent.as_str()).or_default().push(k);
        }
        // (link, body, placement of the link frame in the body frame)
        let mut stack: Vec<(String, usize, Transform)> =
            vec![(root.clone(), 0, Transform::identity())];
        let mut visited = 1usize;
        while let Some((link, body, placement)) = stack.pop() {
            let Some(kids) = children.get(link.as_str()) else {
                continue;
            };
            // Bodies of one link's child joints are created in declaration
            // order; the stack then visits the first child's subtree first.
            let mut next = Vec::with_capacity(kids.len());
            for &k in kids {
                let raw = &raw_joints[k];
                let joint = joint_by_name.get(raw.name.as_str()).ok_or_else(|| {
                    syntax(&path, None, format!("joint `{}` not parsed", raw.name))
                })?;
                let child = link_by_name.get(raw.child.as_str()).ok_or_else(|| {
                    syntax(&path, None, format!("link `{}` not parsed", raw.child))
                })?;
                let el = format!("joint `{}`", raw.name);
                check_finite(&el, "origin xyz", &joint.origin.xyz.0)?;
                check_finite(&el, "origin rpy", &joint.origin.rpy.0)?;
                let origin = placement.compose(&pose(&joint.origin));
                visited += 1;
                if raw.kind == "fixed" {
                    if has_inertial[raw.child.as_str()] {
                        let inertia = origin.act_inertia(&link_inertia(child)?);
                        builder.merge_inertia(body, &inertia)?;
                    }
                    builder.add_frame(&raw.child, body, origin)?;
                    next.push((raw.child.clone(), body, origin));
                } else {
                    check_finite(&el, "axis", &joint.axis.xyz.0)?;
                    let lim = &joint.limit;
                    let limited = raw.kind != "continuous";
                    if limited {
                        check_finite(&el, "limit lower/upper", &[lim.lower, lim.upper])?;
                    }
                    check_finite(&el, "limit effort/velocity", &[lim.effort, lim.velocity])?;
                    let (lower, upper) = if limited {
                        (lim.lower, lim.upper)
                    } else {
                        (f64::NEG_INFINITY, f64::INFINITY)
                    };
                    let spec = JointSpec {
                        name: raw.name.clone(),
                        link: raw.child.clone(),
                        parent: body,
                        kind: if raw.kind == "prismatic" {
                            JointKind::Prismatic
                        } else {
                            JointKind::Revolute
                        },
                        placement: origin,
                        axis: Vector3::new(
                            joint.axis.xyz.0[0],
                            joint.axis.xyz.0[1],
                            joint.axis.xyz.0[2],
                        ),
                        inertia: link_inertia(child)?,
                        lower,
                        upper,
                        effort: lim.effort,
                        velocity: lim.velocity,
                    };
                    let new_body = builder.add_joint(spec)?;
                    next.push((raw.child.clone(), new_body, Transform::identity()));
                }
            }
            stack.extend(next.into_iter().rev());
        }
        if visited != links.len() {
            return Err(ModelError::NotATree {
                message: format!(
                    "{} of {} links are not reachable from the root `{root}` (a cycle)",
                    links.len() - visited,
                    links.len()
                ),
            });
        }
        for (l, spin) in manifest.rotor_links.iter().zip(&manifest.spins) {
            builder.add_rotor(l, *spin)?;
        }
        builder.end_effector(&manifest.ee_link);
        builder.rotor_params(manifest.rotor_params);
        if let Some(home) = &manifest.home {
            if home.len() != builder.body_count() - 1 {
                return Err(ModelError::Manifest {
                    path: manifest.path.display().to_string(),
                    key: "arm.home".into(),
                    line: manifest.home_line,
                    message: format!(
                        "{} entries for {} joints",
                        home.len(),
                        builder.body_count() - 1
                    ),
                });
            }
            builder.home(nalgebra::DVector::from_column_slice(home));
        }
        builder.build()
    }
}
