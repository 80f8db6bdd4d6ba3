//! The TOML manifest beside a URDF: what URDF cannot hold (which links are
//! the base, the end effector and the rotors; rotor and motor parameters).
//!
//! ```toml
//! urdf = "hexarotor_arm.urdf"        # relative to the manifest
//! base_link = "base_link"
//! ee_link = "ee_link"
//!
//! [arm]
//! home = [0.0, -0.785, -0.785]       # optional, rad (length n_a)
//!
//! [rotors]
//! links = ["rotor_1", "rotor_2", "rotor_3", "rotor_4", "rotor_5", "rotor_6"]
//! spin = ["ccw", "cw", "ccw", "cw", "ccw", "cw"]
//! thrust_coefficient = 1.3e-3        # N/(rev/s)^2
//! drag_to_thrust = 0.018             # m
//! speed_min = 16.0                   # rev/s
//! speed_max = 110.0                  # rev/s
//! time_constant_up = 0.0125          # s
//! time_constant_down = 0.025         # s
//! ```

use std::path::{Path, PathBuf};

use serde::Deserialize;
use toml::Spanned;

use crate::error::ModelError;
use crate::model::{RotorParams, Spin};
use crate::place::{line_of, parse_toml, xml_kind};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawManifest {
    urdf: Spanned<String>,
    base_link: Spanned<String>,
    ee_link: Spanned<String>,
    #[serde(default)]
    arm: Option<RawArm>,
    rotors: RawRotors,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawArm {
    home: Option<Spanned<Vec<f64>>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRotors {
    links: Spanned<Vec<String>>,
    spin: Spanned<Vec<String>>,
    thrust_coefficient: Spanned<f64>,
    drag_to_thrust: Spanned<f64>,
    speed_min: Spanned<f64>,
    speed_max: Spanned<f64>,
    time_constant_up: Spanned<f64>,
    time_constant_down: Spanned<f64>,
}

/// A parsed and checked manifest.
#[derive(Debug, Clone, PartialEq)]
pub struct Manifest {
    /// The manifest file.
    pub path: PathBuf,
    /// The URDF file, resolved relative to the manifest's directory.
    pub urdf: PathBuf,
    /// Base link name.
    pub base_link: String,
    /// End-effector link name.
    pub ee_link: String,
    /// Rotor links in input order.
    pub rotor_links: Vec<String>,
    /// Spin directions, one per rotor.
    pub spins: Vec<Spin>,
    /// Rotor parameters.
    pub rotor_params: RotorParams,
    /// Optional home joint configuration.
    pub home: Option<Vec<f64>>,
    /// 1-based line of `arm.home` (for error messages).
    pub(crate) home_line: Option<usize>,
}

impl Manifest {
    /// Reads and checks a manifest file.
    pub fn from_file(path: &Path) -> Result<Self, ModelError> {
        let text = std::fs::read_to_string(path).map_err(|e| ModelError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Self::parse(&text, path)
    }

    /// Parses and checks manifest text; `path` locates the URDF and names the file in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Self, ModelError> {
        let path_s = path.display().to_string();
        let err = |key: &str, line: Option<usize>, message: String| ModelError::Manifest {
            path: path_s.clone(),
            key: key.to_owned(),
            line,
            message,
        };
        let raw: RawManifest =
            parse_toml(text, "model manifest").map_err(|e| match xml_kind(text) {
                Some(kind) => ModelError::NotToml {
                    path: path_s.clone(),
                    kind,
                },
                None => err(&e.key, e.line, e.what),
            })?;
        let line = |span: std::ops::Range<usize>| Some(line_of(text, span.start));
        let nonempty = |key: &str, v: &Spanned<String>| -> Result<String, ModelError> {
            if v.get_ref().trim().is_empty() {
                Err(err(key, line(v.span()), "must not be empty".into()))
            } else {
                Ok(v.get_ref().clone())
            }
        };
        let urdf_name = nonempty("urdf", &raw.urdf)?;
        let base_link = nonempty("base_link", &raw.base_link)?;
        let ee_link = nonempty("ee_link", &raw.ee_link)?;
        let r = &raw.rotors;
        let links = r.links.get_ref().clone();
        let mut spins = Vec::with_capacity(links.len());
        for s in r.spin.get_ref() {
            spins.push(match s.as_str() {
                "ccw" => Spin::Ccw,
                "cw" => Spin::Cw,
                other => {
                    return Err(err(
                        "rotors.spin",
                        line(r.spin.span()),
                        format!("spin `{other}` must be \"ccw\" or \"cw\""),
                    ));
                }
            });
        }
        if spins.len() != links.len() {
            return Err(err(
                "rotors.spin",
                line(r.spin.span()),
                format!(
                    "{} spin directions for {} rotor links",
                    spins.len(),
                    links.len()
                ),
            ));
        }
        let params = RotorParams {
            thrust_coefficient: *r.thrust_coefficient.get_ref(),
            drag_to_thrust: *r.drag_to_thrust.get_ref(),
            speed_min: *r.speed_min.get_ref(),
            speed_max: *r.speed_max.get_ref(),
            time_constant_up: *r.time_constant_up.get_ref(),
            time_constant_down: *r.time_constant_down.get_ref(),
        };
        if let Err((key, message)) = params.validate() {
            let span = match key {
                "rotors.thrust_coefficient" => r.thrust_coefficient.span(),
                "rotors.drag_to_thrust" => r.drag_to_thrust.span(),
                "rotors.speed_min" => r.speed_min.span(),
                "rotors.speed_max" => r.speed_max.span(),
                "rotors.time_constant_up" => r.time_constant_up.span(),
                _ => r.time_constant_down.span(),
            };
            return Err(err(key, line(span), message));
        }
        let (home, home_line) = match raw.arm.and_then(|a| a.home) {
            Some(h) => {
                let l = line(h.span());
                if h.get_ref().iter().any(|x| !x.is_finite()) {
                    return Err(err("arm.home", l, "entries must be finite".into()));
                }
                (Some(h.into_inner()), l)
            }
            None => (None, None),
        };
        let dir = path.parent().unwrap_or(Path::new(""));
        Ok(Self {
            path: path.to_path_buf(),
            urdf: dir.join(urdf_name),
            base_link,
            ee_link,
            rotor_links: links,
            spins,
            rotor_params: params,
            home,
            home_line,
        })
    }
}
