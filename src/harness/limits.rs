#![allow(non_snake_case)]
//! How far a grasp can be displaced and still return: the thesis' large displacements
//! (§4.3.1, Fig. 4.5, Cor. 4.3). Without friction a force-closure grasp is stable for arbitrary
//! translations "as long as the fingertips are still inside their respective grasping edges",
//! and only for small rotations: a rotation turns the contact normals, and past some angle the
//! springs stop restoring it.
//!
//! [`predicted_limit`] scans a displacement `x = u·e_axis` (about the reference point Q, O
//! axes, as a release displaces the object) from 0 up and returns the first `u` at which
//! - a sliding (frictionless) fingertip, held on its spring's line of action (fixed in the
//!   palm), leaves its face polygon (Fig. 4.5: the points of contact move along the lines of
//!   action); or
//! - a finger's contact force would have to pull (the model's contacts are bilateral, the
//!   fingertips' are not: its spring's compression is spent and it lets go); or
//! - the full model's generalized force along the axis stops restoring (`w_axis·u ≥ 0`), or
//!   the model has no equilibrium there (a finger cannot follow its face).
//!
//! The first failing sample is refined by bisection.

use super::model::FullModel;
use super::setup::{Object, PlannedGrasp};
use nalgebra::Vector6;

/// Samples of the scan from 0 to the largest amplitude.
const SAMPLES: usize = 200;
/// Bisections of the first failing sample.
const REFINE: usize = 30;

/// A predicted release limit.
#[derive(Debug, Clone, PartialEq)]
pub struct PredictedLimit {
    /// The amplitude, m or rad.
    pub amplitude: f64,
    /// What ends it.
    pub reason: String,
}

/// The release limit along `axis` (0..6) up to `u_max` (`None`: none below it). `sliding`:
/// frictionless fingers, whose contacts slide along their faces (sticking contacts move with
/// the object, so only the model's force limits them).
pub fn predicted_limit(
    full: &FullModel,
    object: &Object,
    plan: &PlannedGrasp,
    sliding: bool,
    axis: usize,
    u_max: f64,
) -> Option<PredictedLimit> {
    assert!(axis < 6, "axis {axis}");
    let fails = |u: f64| failure(full, object, plan, sliding, axis, u);
    let mut prev = 0.0;
    for k in 1..=SAMPLES {
        let u = u_max * k as f64 / SAMPLES as f64;
        if let Some(mut reason) = fails(u) {
            let (mut lo, mut hi) = (prev, u);
            for _ in 0..REFINE {
                let mid = 0.5 * (lo + hi);
                match fails(mid) {
                    Some(r) => {
                        hi = mid;
                        reason = r;
                    }
                    None => lo = mid,
                }
            }
            return Some(PredictedLimit {
                amplitude: 0.5 * (lo + hi),
                reason,
            });
        }
        prev = u;
    }
    None
}

/// Why the grasp does not restore a displacement `u` along `axis`, if it does not.
fn failure(
    full: &FullModel,
    object: &Object,
    plan: &PlannedGrasp,
    sliding: bool,
    axis: usize,
    u: f64,
) -> Option<String> {
    let mut x = Vector6::zeros();
    x[axis] = u;
    if sliding {
        // The fingers' statics move a frictionless contact along its face (the hand's
        // fingertips are not held on fixed lines of action): where the full model puts it.
        let Ok(points) = full.contact_points_O(&x) else {
            return Some(
                "the full model has no equilibrium: a finger cannot follow its face".into(),
            );
        };
        for (pf, p_O) in plan.fingers.iter().zip(&points) {
            if !on_face(object, pf, p_O) {
                return Some(format!(
                    "finger {}'s contact leaves face `{}`",
                    pf.index, pf.face.0
                ));
            }
        }
    }
    match full.wrench(&x) {
        Err(_) => Some("the full model has no equilibrium: a finger cannot follow its face".into()),
        Ok(w) if w.to_vector()[axis] * u >= 0.0 => Some(format!(
            "the full model's {} no longer restores",
            if axis < 3 { "force" } else { "moment" }
        )),
        Ok(_) => None,
    }
}

/// Whether the point `p_O` (on finger `pf`'s face plane, in O) lies in the face polygon.
fn on_face(object: &Object, pf: &super::setup::PlannedFinger, p_O: &nalgebra::Point3<f64>) -> bool {
    let Some((face, _)) = object.face(&pf.face.0) else {
        return true;
    };
    let uv = face.frame().to_2d(&p_O.coords);
    face.polygon().contains(&uv)
}
