//! Errors of the `sim` module.

/// What went wrong building or stepping a [`Sim`](super::Sim).
///
/// Every variant names the offending link, joint or field so a caller converting a URDF model
/// can point at the line that is wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// The articulation has no links (a palm, `links[0]`, is required).
    #[error("the articulation has no links (links[0] must be the palm)")]
    NoLinks,
    /// A link's field is NaN, infinite, or out of its physical range.
    #[error("link {link} (`{name}`): invalid `{field}` = {value} ({reason})")]
    InvalidLink {
        /// Index of the link in `ArticulationSpec::links`.
        link: usize,
        /// Its name.
        name: String,
        /// The offending field (`mass`, `com_L`, `inertia_L`, `shapes[2].radius`, ...).
        field: String,
        /// The offending value (for a matrix or vector: the worst entry or eigenvalue).
        value: f64,
        /// What the value must satisfy.
        reason: &'static str,
    },
    /// A joint's field is NaN, infinite, or out of its range.
    #[error("joint {joint} (`{name}`): invalid `{field}` = {value} ({reason})")]
    InvalidJoint {
        /// Index of the joint in `ArticulationSpec::joints`.
        joint: usize,
        /// Its name.
        name: String,
        /// The offending field (`parent`, `child`, `X_PJ`, `axis_J`, `lower`, `upper`, `damping`).
        field: &'static str,
        /// The offending value.
        value: f64,
        /// What the value must satisfy.
        reason: &'static str,
    },
    /// The joints do not form a tree rooted at the palm (`links[0]`).
    #[error("the joints do not form a tree rooted at links[0]: {reason}")]
    NotATree {
        /// What is wrong (which link has no or several parents, or is unreachable).
        reason: String,
    },
    /// A field of the object is invalid.
    #[error("object: invalid `{field}` = {value} ({reason})")]
    InvalidObject {
        /// The offending field (`vertices_O[3]`, `mass`, `inertia_O`, `X_WO`, ...).
        field: String,
        /// The offending value.
        value: f64,
        /// What the value must satisfy.
        reason: &'static str,
    },
    /// A configuration field is invalid.
    #[error("config: invalid `{field}` = {value} ({reason})")]
    InvalidConfig {
        /// The offending field of `SimConfig`.
        field: &'static str,
        /// The offending value.
        value: f64,
        /// What the value must satisfy.
        reason: &'static str,
    },
    /// An input slice has the wrong length.
    #[error("`{what}` has {got} entries, expected {expected}")]
    WrongLength {
        /// Which argument.
        what: &'static str,
        /// Its length.
        got: usize,
        /// The expected length.
        expected: usize,
    },
    /// An input value (pose, torque, wrench, gain) is NaN or infinite, or out of range.
    #[error("invalid input `{what}` = {value} ({reason})")]
    InvalidInput {
        /// Which argument (`torques[4]`, `X_WO`, `kp`, ...).
        what: String,
        /// The offending value.
        value: f64,
        /// What the value must satisfy.
        reason: &'static str,
    },
    /// The simulation blew up: a body's pose or velocity is not finite or exceeds the
    /// configured bounds (`SimConfig::max_linear_speed`, `max_angular_speed`).
    #[error("simulation diverged at step {step}: body `{body}` ({reason})")]
    Diverged {
        /// The step (counted from 1) after which the state was found bad.
        step: u64,
        /// The body's name (a link name or `object`).
        body: String,
        /// What was found (`non-finite pose`, `speed 312 m/s`).
        reason: String,
    },
}

impl From<crate::check::LengthMismatch> for SimError {
    fn from(e: crate::check::LengthMismatch) -> Self {
        SimError::WrongLength {
            what: e.what,
            got: e.got,
            expected: e.expected,
        }
    }
}
