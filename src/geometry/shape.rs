//! [`Primitive`]: the convex collision primitives of the hand's links, shared by the hand
//! model (parsed from URDF), the simulator's articulation spec and the recorder's scene.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// A collision primitive in its own frame S, centred at S's origin; all dimensions in m.
///
/// Axis convention of URDF: capsules and cylinders lie along S's z axis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Primitive {
    /// A box.
    Box {
        /// Half extents along x, y, z of S, m.
        half_extents: Vector3<f64>,
    },
    /// A cylinder along z.
    Cylinder {
        /// Radius, m.
        radius: f64,
        /// Half of the length along z, m.
        half_length: f64,
    },
    /// A capsule along z: the segment from −`half_length` to +`half_length` on z swept by a
    /// ball of `radius` (a cylinder of `half_length` plus two hemispheres).
    Capsule {
        /// Radius, m.
        radius: f64,
        /// Half of the length of the axis segment (half the distance between the cap
        /// centres), m.
        half_length: f64,
    },
    /// A sphere (ball).
    Sphere {
        /// Radius, m.
        radius: f64,
    },
}
