//! The error type of the robot model.

use thiserror::Error;

/// Everything that can go wrong when loading a robot model or querying it.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum RobotError {
    /// The URDF file could not be read or parsed.
    #[error("cannot read the URDF {source_name}: {message}")]
    Urdf {
        /// The file path, or `<string>`.
        source_name: String,
        /// urdf-rs's message.
        message: String,
    },
    /// The URDF has no links.
    #[error("the URDF has no links")]
    NoLinks,
    /// Two links or two joints share a name.
    #[error("duplicate {what} name {name:?} in the URDF")]
    DuplicateName {
        /// "link" or "joint".
        what: &'static str,
        /// The repeated name.
        name: String,
    },
    /// The link tree does not have exactly one root.
    #[error("the URDF link tree must have exactly one root, found {roots:?}")]
    BadRoot {
        /// The links without a parent joint.
        roots: Vec<String>,
    },
    /// A link is the child of more than one joint.
    #[error("link {link:?} is the child of more than one joint")]
    MultipleParents {
        /// The link.
        link: String,
    },
    /// The joints form a cycle (some links are not reachable from the root).
    #[error("the URDF joints form a cycle or leave links unreachable: {links:?}")]
    NotATree {
        /// The links not reachable from the root.
        links: Vec<String>,
    },
    /// A joint of a kind this model does not support (floating, planar, spherical).
    #[error("joint {joint:?} has the unsupported type {kind}")]
    UnsupportedJoint {
        /// The joint.
        joint: String,
        /// The URDF type.
        kind: String,
    },
    /// A joint axis of zero length or with non-finite values.
    #[error("joint {joint:?} has an invalid axis {axis:?}")]
    BadAxis {
        /// The joint.
        joint: String,
        /// The axis as written.
        axis: [f64; 3],
    },
    /// A non-finite number or inconsistent limits in the URDF.
    #[error("joint {joint:?}: {message}")]
    BadJoint {
        /// The joint.
        joint: String,
        /// What is wrong.
        message: String,
    },
    /// A mimic joint refers to a joint that is not a movable, non-mimic joint.
    #[error("mimic joint {joint:?} follows {target:?}, which is not a movable non-mimic joint")]
    BadMimic {
        /// The mimic joint.
        joint: String,
        /// The joint it names.
        target: String,
    },
    /// A collision primitive with invalid dimensions.
    #[error("link {link:?}: invalid collision geometry: {message}")]
    BadGeometry {
        /// The link.
        link: String,
        /// What is wrong.
        message: String,
    },
    /// No link of that name.
    #[error("unknown link {0:?}")]
    UnknownLink(String),
    /// No movable joint of that name.
    #[error("unknown joint {0:?} (not a movable, non-mimic joint of the model)")]
    UnknownJoint(String),
    /// A joint vector of the wrong length.
    #[error("{what}: expected {expected} values, got {got}")]
    WrongLength {
        /// What the vector is.
        what: String,
        /// The expected length.
        expected: usize,
        /// The length given.
        got: usize,
    },
    /// A NaN or infinite input value.
    #[error("{0} is not finite")]
    NonFinite(String),
    /// A quaternion far from unit length.
    #[error("{what}: quaternion norm {norm} is not 1")]
    NonUnitQuaternion {
        /// What the quaternion is.
        what: String,
        /// Its norm.
        norm: f64,
    },
    /// A collision query the geometry library does not support.
    #[error("collision query unsupported between {a} and {b}")]
    UnsupportedQuery {
        /// The first shape.
        a: String,
        /// The second shape.
        b: String,
    },
    /// Invalid options of an algorithm.
    #[error("invalid option: {0}")]
    BadOption(String),
}
