//! Static clearance between the hand's finger links and the object, without a world: whether a
//! planned posture would put a link inside the object (the simulator would then push the object
//! with that link instead of the fingertip).

use super::SimError;
use super::convert::{p, pose};
use super::spec::{ArticulationSpec, ObjectSpec, Primitive};
use nalgebra::Isometry3;
use parry3d_f64::query;
use parry3d_f64::shape::{Ball, Capsule, ConvexPolyhedron, Cuboid, Cylinder, Shape};
use rapier3d_f64::math::{Pose, Rotation, Vector};

/// The signed distance of one link shape to the object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkClearance {
    /// Link index in the articulation.
    pub link: usize,
    /// Shape index within the link.
    pub shape: usize,
    /// Signed distance to the object, m: negative is the penetration depth.
    pub distance: f64,
}

/// Which shapes [`link_clearances`] measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ClearanceShapes {
    /// Every finger-link shape except the fingertip spheres (they are meant to touch).
    FingerLinks,
    /// Only the fingertip spheres.
    Fingertips,
}

/// Signed distances from the selected finger shapes (links at poses `X_WL`, one per link of
/// `spec`, palm excluded) to the object at `X_WO`, up to `horizon` m: shapes farther than that
/// are left out. The object is its convex hull or its convex pieces, as in [`super::Sim`]
/// (without the rounding radius).
pub fn link_clearances(
    spec: &ArticulationSpec,
    X_WL: &[Isometry3<f64>],
    object: &ObjectSpec,
    X_WO: &Isometry3<f64>,
    which: ClearanceShapes,
    horizon: f64,
) -> Result<Vec<LinkClearance>, SimError> {
    crate::check::check_len("X_WL", spec.links.len(), X_WL.len())?;
    let pieces: Vec<Vec<Vector>> = if object.pieces_O.is_empty() {
        vec![object.vertices_O.iter().map(p).collect()]
    } else {
        object
            .pieces_O
            .iter()
            .map(|piece| piece.iter().map(p).collect())
            .collect()
    };
    let hulls = pieces
        .iter()
        .enumerate()
        .map(|(i, pts)| {
            ConvexPolyhedron::from_convex_hull(pts).ok_or_else(|| SimError::InvalidObject {
                field: format!("pieces_O[{i}]"),
                value: pts.len() as f64,
                reason: "the convex hull of this piece is degenerate",
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let X_O = pose(X_WO);
    let mut out = Vec::new();
    for (l, ls) in spec.links.iter().enumerate() {
        if ls.finger.is_none() {
            continue;
        }
        for (k, s) in ls.shapes.iter().enumerate() {
            let is_tip = ls.is_fingertip && matches!(s.shape, Primitive::Sphere { .. });
            match which {
                ClearanceShapes::FingerLinks if is_tip => continue,
                ClearanceShapes::Fingertips if !is_tip => continue,
                _ => {}
            }
            let X_S = pose(&(X_WL[l] * s.X_LS));
            let (shape, X_S): (Box<dyn Shape>, Pose) = match s.shape {
                Primitive::Sphere { radius } => (Box::new(Ball::new(radius)), X_S),
                Primitive::Box { half_extents: h } => {
                    (Box::new(Cuboid::new(Vector::new(h.x, h.y, h.z))), X_S)
                }
                Primitive::Capsule {
                    half_length,
                    radius,
                } => (Box::new(Capsule::new_z(half_length, radius)), X_S),
                // Parry's cylinder axis is y; rotate +90° about x to put it on S's z.
                Primitive::Cylinder {
                    half_length,
                    radius,
                } => (
                    Box::new(Cylinder::new(half_length, radius)),
                    X_S * Pose::from_rotation(Rotation::from_rotation_x(
                        std::f64::consts::FRAC_PI_2,
                    )),
                ),
            };
            let mut best = f64::INFINITY;
            for h in &hulls {
                if let Ok(Some(c)) = query::contact(&X_S, shape.as_ref(), &X_O, h, horizon) {
                    best = best.min(c.dist);
                }
            }
            if best.is_finite() {
                out.push(LinkClearance {
                    link: l,
                    shape: k,
                    distance: best,
                });
            }
        }
    }
    Ok(out)
}
