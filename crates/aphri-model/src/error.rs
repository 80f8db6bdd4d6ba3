//! Errors of model loading and of dynamics calls.

use thiserror::Error;

use crate::place::located;

/// Everything that can go wrong when loading a model or calling its dynamics.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ModelError {
    /// A vector or matrix handed to the model has the wrong size.
    #[error("{what}: expected length {expected}, got {got}")]
    Dimension {
        /// Which argument.
        what: &'static str,
        /// The length the model needs.
        expected: usize,
        /// The length it was given.
        got: usize,
    },
    /// A state contains NaN or an infinite number.
    #[error("{what} is not finite")]
    NotFinite {
        /// Which argument.
        what: &'static str,
    },
    /// A quaternion handed to the model is not of unit norm.
    #[error("{what}: quaternion norm {norm} is not 1")]
    NotUnitQuaternion {
        /// Which argument.
        what: &'static str,
        /// Its norm.
        norm: f64,
    },
    /// A file could not be read.
    #[error("cannot read {path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// The operating system's reason.
        message: String,
    },
    /// The URDF is not well-formed XML or not a URDF document.
    #[error("{}", located(path, *line, "", message))]
    UrdfSyntax {
        /// The file (or `<string>`).
        path: String,
        /// 1-based line, when known.
        line: Option<usize>,
        /// What the parser said.
        message: String,
    },
    /// An error of the URDF's contents, with the file and the line of the
    /// `<link>` or `<joint>` it names (when it names one).
    #[error("{}", located(path, *line, "", &error.to_string()))]
    Urdf {
        /// The URDF file.
        path: String,
        /// 1-based line of the element, when known.
        line: Option<usize>,
        /// What is wrong (a variant that names the link or joint).
        error: Box<ModelError>,
    },
    /// The manifest is not valid TOML, misses a key or has a bad value.
    #[error("{}", located(path, *line, key, message))]
    Manifest {
        /// The manifest file.
        path: String,
        /// Key path, e.g. `rotors.thrust_coefficient`; empty for a syntax error.
        key: String,
        /// Line of the offending value, when known.
        line: Option<usize>,
        /// What is wrong.
        message: String,
    },
    /// The file given as a manifest is XML (a URDF, most likely), not TOML.
    #[error("{}", located(path, None, "", &format!("this is {kind}, not a TOML model manifest (the manifest names the URDF in its `urdf` key)")))]
    NotToml {
        /// The file.
        path: String,
        /// What it is (`a URDF (XML)`, `XML`).
        kind: &'static str,
    },
    /// A link that must carry mass has no `<inertial>` element.
    #[error(
        "link `{link}` has no <inertial> (every link that is not a fixed frame link must carry mass)"
    )]
    MissingInertial {
        /// The link.
        link: String,
    },
    /// An `<inertial>` lacks `<mass>` or `<inertia>`, or one of their attributes.
    #[error("link `{link}`: <inertial> lacks {what}")]
    IncompleteInertial {
        /// The link.
        link: String,
        /// What is missing, e.g. `<mass value>`.
        what: String,
    },
    /// A link declares a zero or negative mass.
    #[error("link `{link}`: mass {mass} is not positive")]
    NonPositiveMass {
        /// The link.
        link: String,
        /// The mass.
        mass: f64,
    },
    /// A rotational inertia is not positive definite or violates the triangle inequality.
    #[error("link `{link}`: invalid inertia: {reason}")]
    InvalidInertia {
        /// The link.
        link: String,
        /// Eigenvalues and which condition fails.
        reason: String,
    },
    /// A number in the URDF is NaN or infinite.
    #[error("{element}: {attribute} is not finite")]
    NonFiniteValue {
        /// The link or joint, e.g. `joint "arm_joint_1"`.
        element: String,
        /// The attribute, e.g. `origin xyz`.
        attribute: String,
    },
    /// A joint type the model does not support (floating, planar, spherical).
    #[error(
        "joint `{joint}`: unsupported type `{kind}` (use revolute, continuous, prismatic or fixed)"
    )]
    UnsupportedJoint {
        /// The joint.
        joint: String,
        /// Its type.
        kind: String,
    },
    /// A revolute or prismatic joint has no `<limit>` or the limit lacks an attribute.
    #[error("joint `{joint}`: missing {what}")]
    MissingLimit {
        /// The joint.
        joint: String,
        /// What is missing, e.g. `<limit>` or `<limit effort>`.
        what: String,
    },
    /// A joint limit is inconsistent (lower > upper, negative effort or velocity).
    #[error("joint `{joint}`: invalid limit: {message}")]
    InvalidLimit {
        /// The joint.
        joint: String,
        /// What is wrong.
        message: String,
    },
    /// A placement's rotation is not a proper rotation matrix.
    #[error(
        "{element}: rotation is not orthonormal with determinant +1 (|R'R - I| = {error:e}, det = {det})"
    )]
    NotARotation {
        /// The joint or frame.
        element: String,
        /// Largest entry of `R'R - I`.
        error: f64,
        /// `det R`.
        det: f64,
    },
    /// The home configuration puts a joint outside its limits.
    #[error(
        "home configuration: joint `{joint}` at {value} is outside its limits [{lower}, {upper}]"
    )]
    HomeOutsideLimits {
        /// The joint.
        joint: String,
        /// The home value.
        value: f64,
        /// Lower limit.
        lower: f64,
        /// Upper limit.
        upper: f64,
    },
    /// A joint axis is zero.
    #[error("joint `{joint}`: axis has zero length")]
    InvalidAxis {
        /// The joint.
        joint: String,
    },
    /// Two links, two joints or two frames share a name.
    #[error("duplicate {kind} name `{name}`")]
    DuplicateName {
        /// `link`, `joint` or `frame`.
        kind: &'static str,
        /// The name.
        name: String,
    },
    /// A joint names a link that does not exist.
    #[error("joint `{joint}` refers to unknown link `{link}`")]
    UnknownLink {
        /// The joint.
        joint: String,
        /// The missing link.
        link: String,
    },
    /// The links do not form a tree (a link with two parents, or a cycle).
    #[error("kinematic graph is not a tree: {message}")]
    NotATree {
        /// What is wrong.
        message: String,
    },
    /// The graph has several roots (disconnected parts) or none.
    #[error("kinematic graph must have exactly one root, found {roots:?}")]
    RootCount {
        /// The root links found.
        roots: Vec<String>,
    },
    /// The manifest names a base, end-effector or rotor link the URDF does not have.
    #[error("{role} link `{link}` is not in the URDF")]
    MissingLink {
        /// `base`, `end-effector` or `rotor`.
        role: &'static str,
        /// The link.
        link: String,
    },
    /// The base link is not the root of the URDF tree.
    #[error("base link `{base}` is not the root of the tree (root is `{root}`)")]
    BaseNotRoot {
        /// The manifest's base link.
        base: String,
        /// The URDF's root link.
        root: String,
    },
    /// A rotor link is not rigidly attached (by fixed joints) to the base.
    #[error("rotor link `{link}` is not rigidly attached to the base")]
    RotorNotOnBase {
        /// The rotor link.
        link: String,
    },
    /// Fewer than six rotors: the base cannot be fully actuated.
    #[error("{count} rotors: a fully actuated base needs at least 6")]
    TooFewRotors {
        /// Rotors found.
        count: usize,
    },
    /// The rotor geometry gives a rank-deficient allocation `G_w` (eq. 4).
    #[error("allocation matrix G_w has rank {rank} < 6: the rotor geometry is not fully actuated")]
    RankDeficientAllocation {
        /// Numerical rank.
        rank: usize,
    },
    /// A body index or frame index out of range in the model builder.
    #[error("{what}: index {index} out of range")]
    BadIndex {
        /// What the index refers to.
        what: &'static str,
        /// The index.
        index: usize,
    },
}
