//! Grasping with slip (thesis Ch. 4, §4.1–4.2): when the fingers of a spring grasp slip, how far
//! the object may be displaced or loaded before they do, and how to scale the springs so that
//! they do not (Cor. 4.1) or so that a slipping finger sticks again inside its independent
//! region (Cor. 4.2).
//!
//! # Model
//! A [`SlipModel`] lumps the virtual springs of each contact ([`SpringSet::from_contacts`](crate::stiffness::SpringSet::from_contacts)) into a
//! [`ContactSprings`]. A *sticking* finger (hard or soft finger, [`TipMotion::Stick`](crate::stiffness::TipMotion::Stick) springs) has the
//! 3×3 stiffness `K_F = Σ k k̂ k̂ᵀ` of its linear springs and the equilibrium force
//! `F₀ = −Σ k σ₀ k̂` on the object. The springs' lines of action are fixed in space and the tip is
//! glued to the material point `p` of the object, so after the finite displacement
//! `p ↦ p' = q + R(p − q) + d` (the convention of
//! [`SpringSet::exact_potential`](crate::stiffness::SpringSet::exact_potential)) every spring's
//! compression is `σ = σ₀ + k̂·(p' − p)` (Eq. 4.1) and the contact force is **exactly**
//!
//! `F = F₀ − K_F (p' − p)` (Eq. 4.1, 4.4),
//!
//! while the friction cone turns with the object: its axis is the displaced normal `R n`. The
//! normal force is `f_n = −F·(R n)`, the tangential force `f_t = F + f_n R n`, and the finger
//! sticks while `‖f_t‖ ≤ μ f_n` (soft fingers also `|τ_n| ≤ μ_t f_n`, see [`crate::contact`]).
//! The friction angle `ψ = atan(‖f_t‖/f_n)` generalizes Eq. 4.2 (`tan ψ = k_t σ_t / (k_n σ_n)`).
//! A *sliding* finger (frictionless, [`TipMotion::Slide`](crate::stiffness::TipMotion::Slide)/
//! [`TipMotion::Arc`](crate::stiffness::TipMotion::Arc)) never sticks; it
//! only loses contact when its compression vanishes.
//!
//! The *linearized* model keeps the first-order terms in `x = (d, δ)`: in the object frame,
//! `F̃(x) = F₀ − K_F (d + δ × r) − δ × F₀` (`r = p − q`; the last term is the turning of the
//! cone), which is what a quasi-static load `x = K⁻¹ W` (Cor. 4.1) is paired with. For pure
//! translations both models coincide exactly.
//!
//! # What is computed, and where
//! - [`model`]: [`SlipModel::new`] lumps the springs per contact and computes the grasp
//!   stiffness about the reference point.
//! - [`contact`]: the lumped springs of one contact ([`ContactSprings`]) and
//!   [`SlipModel::contact_state`]: force, friction angle, normal/tangential force of a contact
//!   after a finite displacement (§4.2.1, Eq. 4.1–4.3), 2D and 3D; its first-order version
//!   [`SlipModel::contact_state_linear`].
//! - [`onset`]: [`SlipModel::slip_along`], [`SlipModel::slip_axes`]: the largest displacement
//!   along a direction / the six axes before a finger slips or loses contact, and which one
//!   (Eq. 4.3, Fig. 4.2); [`SlipModel::contact_loss_along`]: the displacement at which a finger
//!   loses contact; [`SlipModel::displacement_under`], [`SlipModel::wrench_onset`]: the
//!   quasi-static response `x = K⁻¹ W` and the load at which the first finger slips.
//! - [`scaling`]: [`SlipModel::stiffness_scale`]: the stiffness scale for a disturbance bound
//!   (Cor. 4.1), and which scale that is.
//! - [`stick`]: [`SlipModel::stick_cone`] / [`SlipModel::planar_stick_cone`]: the fingertip
//!   positions for which a finger sticks (§4.2.2, Fig. 4.3, Eq. 4.4);
//!   [`SlipModel::stick_region`], [`SlipModel::compression_scale`]: where a slipping finger
//!   sticks again on its face, and the compression scale that keeps it inside a region
//!   (Fig. 4.4, Cor. 4.2).

pub mod contact;
pub mod model;
pub mod onset;
pub mod scaling;
pub mod stick;

#[cfg(test)]
mod fixtures;

pub use contact::{ContactSprings, ContactState, ContactStatus, FingerKind, Torsion};
pub use model::SlipModel;
pub use onset::{AxisLimit, EventKind, FingerEvent, Kinematics, Limit};
pub use scaling::{StiffnessScale, WrenchBound};
pub use stick::{
    CompressionScale, FaceRegion, FingerCompression, PlanarStickCone, StickCone, StickRegion,
};

use crate::screw::Twist;
use crate::stiffness::StiffnessError;
use nalgebra::Vector6;

/// Samples over the tangent circle before refining a worst-case direction.
const CIRCLE_SAMPLES: usize = 720;

/// Errors of the slip analysis (bad input or a grasp the analysis does not apply to).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SlipError {
    /// The spring set is malformed.
    #[error("springs: {0}")]
    Stiffness(#[from] StiffnessError),
    /// A spring names a contact that does not exist.
    #[error("spring {spring} names contact {contact}, but there are {count} contacts")]
    UnknownContact {
        /// Index of the linear (or angular) spring.
        spring: usize,
        /// The contact it names.
        contact: usize,
        /// Number of contacts given.
        count: usize,
    },
    /// A spring's tip is not at its contact point.
    #[error("spring {spring}: tip is {distance:e} m from contact {contact}")]
    TipOffContact {
        /// Index of the linear spring.
        spring: usize,
        /// Its contact.
        contact: usize,
        /// Distance between the tip and the contact point, m.
        distance: f64,
    },
    /// A contact mixes sticking and sliding springs.
    #[error("contact {contact} mixes sticking and sliding springs")]
    MixedMotion {
        /// Index of the contact.
        contact: usize,
    },
    /// Sticking springs on a frictionless contact.
    #[error("contact {contact} is frictionless but its springs stick")]
    StickOnFrictionless {
        /// Index of the contact.
        contact: usize,
    },
    /// An angular spring on a contact that is not a soft finger.
    #[error("contact {contact} has an angular spring but is not a soft finger")]
    TorsionWithoutSoftFinger {
        /// Index of the contact.
        contact: usize,
    },
    /// No contact carries a spring.
    #[error("no spring is attached to a contact")]
    NoFingers,
    /// The index does not name a finger of the model.
    #[error("contact {contact} has no springs (not a finger of the model)")]
    NotAFinger {
        /// Index of the contact.
        contact: usize,
    },
    /// The query needs a sticking finger.
    #[error("contact {contact} slides without friction; it has no stick cone")]
    NotSticking {
        /// Index of the contact.
        contact: usize,
    },
    /// A finger's stiffness `K_F` is singular where the query needs it invertible.
    #[error(
        "contact {contact}: finger stiffness is singular (min eigenvalue {min_eigenvalue:e} N/m)"
    )]
    SingularFingerStiffness {
        /// Index of the contact.
        contact: usize,
        /// Smallest eigenvalue of `K_F`.
        min_eigenvalue: f64,
    },
    /// A planar query on a finger that is not in the xy-plane.
    #[error("contact {contact} is not planar (point, normal and springs must lie in z = 0)")]
    NotPlanar {
        /// Index of the contact.
        contact: usize,
    },
    /// The grasp stiffness is not positive definite: there is no quasi-static response.
    #[error(
        "grasp stiffness is not positive definite (min eigenvalue of K̃ {min_eigenvalue:e} N/m, max {max_eigenvalue:e})"
    )]
    NotStable {
        /// Smallest eigenvalue of the normalized `K̃`.
        min_eigenvalue: f64,
        /// Largest eigenvalue of `K̃`.
        max_eigenvalue: f64,
    },
    /// A numeric input is NaN or infinite.
    #[error("`{field}` is not finite")]
    NonFinite {
        /// Which input.
        field: &'static str,
    },
    /// A numeric input is out of range.
    #[error("`{field}` = {value} is out of range ({expected})")]
    OutOfRange {
        /// Which input.
        field: &'static str,
        /// The value.
        value: f64,
        /// What was expected.
        expected: &'static str,
    },
    /// A direction is zero.
    #[error("`{field}` is zero")]
    ZeroDirection {
        /// Which input.
        field: &'static str,
    },
    /// Lengths of parallel inputs differ.
    #[error("`{what}` has {got} entries, expected {expected}")]
    DimensionMismatch {
        /// Which input.
        what: &'static str,
        /// Expected count.
        expected: usize,
        /// Actual count.
        got: usize,
    },
    /// A region is malformed.
    #[error("region of contact {contact}: {reason}")]
    InvalidRegion {
        /// Index of the contact.
        contact: usize,
        /// What is wrong.
        reason: String,
    },
}

/// `x = (d, δ)` of a twist.
fn displacement_vector(t: &Twist) -> Vector6<f64> {
    t.spatial_transpose()
}

fn check_twist(field: &'static str, t: &Twist) -> Result<(), SlipError> {
    if t.is_finite() {
        Ok(())
    } else {
        Err(SlipError::NonFinite { field })
    }
}

/// Maximizes a continuous 2π-periodic function: 720 samples, then golden section on the best
/// sample's bracket. Returns `(φ, value)`.
fn maximize_on_circle(g: impl Fn(f64) -> f64) -> (f64, f64) {
    let step = 2.0 * std::f64::consts::PI / CIRCLE_SAMPLES as f64;
    let (mut best_phi, mut best) = (0.0, f64::NEG_INFINITY);
    for k in 0..CIRCLE_SAMPLES {
        let p = k as f64 * step;
        let v = g(p);
        if v > best {
            best = v;
            best_phi = p;
        }
    }
    if !best.is_finite() {
        return (best_phi, best);
    }
    let (p, v) =
        crate::numeric::golden_section_min(|x| -g(x), best_phi - step, best_phi + step, 60);
    let v = -v;
    if v > best { (p, v) } else { (best_phi, best) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::{ContactModel, PointContact};
    use crate::slip::fixtures::planar_finger;
    use nalgebra::{Point3, Vector2, Vector3};

    #[test]
    fn errors_name_the_offending_input() {
        let (c, s) = planar_finger(
            Vector2::new(0.02, 0.0),
            Vector2::x(),
            (500.0, 500.0),
            (1e-3, 0.0),
            0.5,
        );
        assert!(matches!(
            SlipModel::new(&c, &s, Point3::new(f64::NAN, 0.0, 0.0)),
            Err(SlipError::NonFinite {
                field: "reference_O"
            })
        ));
        assert!(matches!(
            SlipModel::new(&[], &s, Point3::origin()),
            Err(SlipError::UnknownContact {
                spring: 0,
                contact: 0,
                count: 0
            })
        ));
        let fl = [PointContact::new(c[0].p, Vector3::x(), ContactModel::Frictionless).unwrap()];
        assert!(matches!(
            SlipModel::new(&fl, &s, Point3::origin()),
            Err(SlipError::StickOnFrictionless { contact: 0 })
        ));
        let mut off = s.clone();
        off.linear[1].p.y += 1e-3;
        assert!(matches!(
            SlipModel::new(&c, &off, Point3::origin()),
            Err(SlipError::TipOffContact {
                spring: 1,
                contact: 0,
                ..
            })
        ));
        let m = SlipModel::new(&c, &s, Point3::origin()).unwrap();
        assert!(matches!(
            m.slip_along(&Twist::zero(), 1.0, Kinematics::Exact),
            Err(SlipError::ZeroDirection { .. })
        ));
        assert!(matches!(
            m.slip_along(
                &Twist::new(Vector3::z(), Vector3::zeros()),
                f64::NAN,
                Kinematics::Exact
            ),
            Err(SlipError::OutOfRange {
                field: "max_scale",
                ..
            })
        ));
        assert!(matches!(
            m.contact_state(3, &Twist::zero()),
            Err(SlipError::NotAFinger { contact: 3 })
        ));
        assert!(matches!(
            m.stiffness_scale(&WrenchBound::Ball {
                force: -1.0,
                moment: 0.0
            }),
            Err(SlipError::OutOfRange { field: "bound", .. })
        ));
        assert!(matches!(
            m.compression_scale(&[]),
            Err(SlipError::DimensionMismatch {
                what: "regions",
                expected: 1,
                got: 0
            })
        ));
        // Already slipping: an answer (limit 0), not an error.
        let (c2, s2) = planar_finger(
            Vector2::new(0.02, 0.0),
            Vector2::x(),
            (500.0, 500.0),
            (1e-3, 0.9e-3),
            0.5,
        );
        let m2 = SlipModel::new(&c2, &s2, Point3::origin()).unwrap();
        let l = m2
            .slip_along(&Twist::translation(Vector3::y()), 1.0, Kinematics::Exact)
            .unwrap();
        assert_eq!(l.first.unwrap().scale, 0.0);
    }
}
