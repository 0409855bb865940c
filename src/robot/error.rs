//! Errors of the robot module: loading a model and evaluating its kinematics.

use std::path::PathBuf;

/// Why a robot model could not be loaded or built.
///
/// Every variant names the source it came from (`file`: the URDF path, or a label
/// such as `<embedded panda.urdf>` for text that was not read from disk) and the
/// element at fault.
#[derive(Debug, thiserror::Error)]
pub enum RobotError {
    /// The URDF file could not be read.
    #[error("{file}: cannot read URDF: {source}")]
    Io {
        /// The file that was being read.
        file: PathBuf,
        /// The operating-system error.
        source: std::io::Error,
    },
    /// The text is not well-formed XML, or does not have URDF's shape.
    #[error("{file}: malformed URDF: {message}")]
    Malformed {
        /// Source label.
        file: String,
        /// What the XML reader reported.
        message: String,
    },
    /// A `<joint>` has a type this loader does not handle (floating, planar, or unknown).
    #[error(
        "{file}: joint `{joint}` has unsupported type `{kind}` \
         (supported: revolute, continuous, prismatic, fixed)"
    )]
    UnsupportedJointType {
        /// Source label.
        file: String,
        /// The joint's name.
        joint: String,
        /// The `type` attribute as written.
        kind: String,
    },
    /// A joint names a parent or child link that is not defined.
    #[error("{file}: joint `{joint}` names {role} link `{link}`, which is not defined")]
    MissingLink {
        /// Source label.
        file: String,
        /// The joint's name.
        joint: String,
        /// `"parent"` or `"child"`.
        role: &'static str,
        /// The undefined link name.
        link: String,
    },
    /// Two links or two joints share a name.
    #[error("{file}: {element} name `{name}` is defined more than once")]
    DuplicateName {
        /// Source label.
        file: String,
        /// `"link"` or `"joint"`.
        element: &'static str,
        /// The repeated name.
        name: String,
    },
    /// A link is the child of more than one joint, so the links do not form a tree.
    #[error("{file}: link `{link}` is the child of both joint `{first}` and joint `{second}`")]
    MultipleParents {
        /// Source label.
        file: String,
        /// The link with two parents.
        link: String,
        /// The first joint naming it as child.
        first: String,
        /// The second joint naming it as child.
        second: String,
    },
    /// The joints form a cycle.
    #[error("{file}: the joints form a kinematic cycle through link `{link}`")]
    Cycle {
        /// Source label.
        file: String,
        /// A link on the cycle.
        link: String,
    },
    /// More than one link has no parent joint.
    #[error("{file}: the model has several root links ({roots}); a URDF needs exactly one")]
    MultipleRoots {
        /// Source label.
        file: String,
        /// The parentless links, comma-separated.
        roots: String,
    },
    /// The model has no links at all.
    #[error("{file}: the robot has no links")]
    Empty {
        /// Source label.
        file: String,
    },
    /// A joint's data is inconsistent (zero axis, lower limit above upper, bad mimic, non-finite value).
    #[error("{file}: joint `{joint}`: {message}")]
    InvalidJoint {
        /// Source label.
        file: String,
        /// The joint's name.
        joint: String,
        /// What is wrong.
        message: String,
    },
    /// A mesh file referenced by a link does not exist.
    #[error(
        "{file}: link `{link}`: mesh `{uri}` not found (looked in: {tried}); \
         add a package root or load with MeshPolicy::FallbackToPrimitive"
    )]
    MeshNotFound {
        /// Source label.
        file: String,
        /// The link whose geometry names the mesh.
        link: String,
        /// The filename as written in the URDF.
        uri: String,
        /// The candidate paths that were tried, comma-separated.
        tried: String,
    },
    /// A mesh file exists but could not be read or is not a valid OBJ/STL.
    #[error("{file}: link `{link}`: cannot use mesh {path}: {message}")]
    MeshUnreadable {
        /// Source label.
        file: String,
        /// The link whose geometry names the mesh.
        link: String,
        /// The resolved mesh path.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// A link's geometry has invalid dimensions.
    #[error("{file}: link `{link}`: {message}")]
    InvalidGeometry {
        /// Source label.
        file: String,
        /// The link at fault.
        link: String,
        /// What is wrong.
        message: String,
    },
}

/// Why a kinematic query could not be answered.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum KinematicsError {
    /// The configuration has the wrong number of values.
    #[error("expected {expected} joint values, got {got}")]
    WrongDof {
        /// The number the model or chain needs.
        expected: usize,
        /// The number supplied.
        got: usize,
    },
    /// A joint value is NaN or infinite.
    #[error("joint value {index} is not finite")]
    NonFinite {
        /// Position in the configuration.
        index: usize,
    },
    /// No link has this name.
    #[error("unknown link `{0}`")]
    UnknownLink(String),
    /// A chain was requested from a link that is not an ancestor of the tip.
    #[error("link `{base}` is not an ancestor of link `{tip}`")]
    NotAncestor {
        /// The requested base link.
        base: String,
        /// The requested tip link.
        tip: String,
    },
    /// A joint trajectory breaks one of its invariants.
    #[error("invalid trajectory: {0}")]
    InvalidTrajectory(String),
}
