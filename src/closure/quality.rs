//! Grasp quality: the exact-cone margin of [`spatial::exact`](super::spatial::exact) and the
//! Ferrari–Canny ε \[Ferrari & Canny 1992\].
//!
//! # Ferrari–Canny ε, as implemented
//! Each contact `i` is replaced by the generators `w_ij` of its `m`-edge **inscribed** pyramid
//! ([`PointContact::linearized`]), each with **unit normal force**, moments about the origin of
//! O divided by the length `L` (pass the object size): `w = (f, m/L)`, all entries in N. Then
//!
//! - **L1** (total normal force ≤ 1): `W₁ = conv({0} ∪ ⋃ᵢ {w_ij})`;
//! - **L∞** (every normal force ≤ 1): `W∞ = ⊕ᵢ conv({0} ∪ {w_ij})` (Minkowski sum);
//!
//! and `ε` is the radius of the largest ball about the origin inside `W`: the smallest
//! distance from the origin to a facet hyperplane, `0` when the grasp is not force closure.
//! Including `0` in each set is what the bounds "≤ 1" mean; for a force-closure grasp it does
//! not change `W₁` (the origin is already interior), and it makes `W∞ ⊇ W₁`. GraspIt! and Dex-Net
//! compute the L1 value with unit normal forces and torques about the centre of mass divided by
//! a length: put O's origin at the centre of mass to compare.
//!
//! Method: an exact convex hull ([`hull`](super::hull), beneath–beyond with a 1e-9 relative
//! joggle), then the minimum facet distance. Cost: `O(N·F·6)` for `N = Σmᵢ + 1` points (L1)
//! or `Πᵢ(mᵢ + 1)` points (L∞) and `F` facets. ε is not frame-invariant in general: it depends on
//! the torque reference point (O's origin) and on `L`, by definition.

use super::hull::{JOGGLE, min_facet_distance};
use super::spatial::{self, check_length};
use super::{ClosureError, ClosureVerdict};
use crate::contact::{ContactError, Linearization, PlanarContact, PointContact};
use serde::{Deserialize, Serialize};

/// Which force bound defines the grasp wrench space (Ferrari & Canny 1992).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Norm {
    /// Sum of normal forces ≤ 1: convex hull of the union of the contact wrench sets.
    L1,
    /// Every normal force ≤ 1: Minkowski sum of the contact wrench sets.
    LInf,
}

/// Largest number of points the L∞ Minkowski sum may have before [`ClosureError::TooLarge`].
pub const MAX_HULL_POINTS: usize = 20_000;

/// The exact-cone margin `s*` of the grasp ([module docs of `closure`](super)), `0` when it is
/// not force closure. Dimensionless, frame- and reference-point-invariant.
pub fn exact_margin(contacts: &[PointContact]) -> Result<f64, ClosureError> {
    Ok(spatial::exact(contacts)?.margin().unwrap_or(0.0))
}

fn hull_epsilon<const D: usize>(points: &[[f64; D]]) -> Result<f64, ClosureError> {
    // Retry with a larger joggle in the (unlikely) event of a numerical failure.
    for k in 0..4 {
        if let Some(d) = min_facet_distance(points, JOGGLE * 100f64.powi(k)) {
            return Ok(d.max(0.0));
        }
    }
    Err(ClosureError::Solver {
        status: clarabel::solver::SolverStatus::NumericalError,
    })
}

fn sets_to_points<const D: usize>(
    sets: &[Vec<[f64; D]>],
    norm: Norm,
) -> Result<Vec<[f64; D]>, ClosureError> {
    match norm {
        Norm::L1 => {
            let mut pts = vec![[0.0; D]];
            for s in sets {
                pts.extend_from_slice(s);
            }
            Ok(pts)
        }
        Norm::LInf => {
            let count = sets
                .iter()
                .try_fold(1usize, |a, s| a.checked_mul(s.len() + 1))
                .unwrap_or(usize::MAX);
            if count > MAX_HULL_POINTS {
                return Err(ClosureError::TooLarge {
                    points: count,
                    limit: MAX_HULL_POINTS,
                });
            }
            let mut pts = vec![[0.0; D]];
            for s in sets {
                let mut next = Vec::with_capacity(pts.len() * (s.len() + 1));
                for p in &pts {
                    next.push(*p);
                    for w in s {
                        next.push(std::array::from_fn(|k| p[k] + w[k]));
                    }
                }
                pts = next;
            }
            Ok(pts)
        }
    }
}

/// Ferrari–Canny ε of a spatial grasp (module docs for the exact definition): contacts in O,
/// torques about O's origin divided by `length` (m), `m`-edge inscribed pyramids.
///
/// ```
/// use graspbench::closure::quality::{ferrari_canny, Norm};
/// use graspbench::contact::{ContactModel, PointContact};
/// use nalgebra::{Point3, Vector3};
/// let contacts: Vec<_> = (0..3).map(|k| {
///     let a = 2.0 * std::f64::consts::PI * k as f64 / 3.0;
///     let n = Vector3::new(a.cos(), a.sin(), 0.0);
///     PointContact::new(Point3::from(n * 0.05), n, ContactModel::HardFinger { mu: 0.5 }).unwrap()
/// }).collect();
/// let e1 = ferrari_canny(&contacts, 8, 0.1, Norm::L1).unwrap();
/// let einf = ferrari_canny(&contacts, 8, 0.1, Norm::LInf).unwrap();
/// assert!(e1 > 0.0 && einf >= e1);
/// ```
pub fn ferrari_canny(
    contacts: &[PointContact],
    m: usize,
    length: f64,
    norm: Norm,
) -> Result<f64, ClosureError> {
    spatial::validate(contacts)?;
    check_length(length)?;
    let mut sets = Vec::with_capacity(contacts.len());
    for (index, c) in contacts.iter().enumerate() {
        let ws = c
            .linearized(m, Linearization::Inscribed)
            .map_err(|source| match source {
                ContactError::TooFewEdges { m } => ClosureError::InvalidArgument {
                    field: "m",
                    value: m as f64,
                    reason: "a friction-cone linearization needs at least 3 edges",
                },
                source => ClosureError::InvalidContact { index, source },
            })?;
        sets.push(
            ws.iter()
                .map(|w| {
                    let v = w.to_vector();
                    std::array::from_fn(|k| if k < 3 { v[k] } else { v[k] / length })
                })
                .collect::<Vec<[f64; 6]>>(),
        );
    }
    hull_epsilon(&sets_to_points(&sets, norm)?)
}

/// Ferrari–Canny ε of a planar grasp: the same construction in the 3-D planar wrench space
/// `(f_x, f_y, m_z/L)`, with the generators of [`PlanarContact::generators`] (unit forces —
/// for a frictionless contact that is the unit normal force), moments about the origin.
pub fn ferrari_canny_planar(
    contacts: &[PlanarContact],
    length: f64,
    norm: Norm,
) -> Result<f64, ClosureError> {
    // Validation through the LP's checks (cheap): reuse the planar validator via `lp`.
    if contacts.is_empty() {
        return Err(ClosureError::EmptyContacts);
    }
    check_length(length)?;
    super::planar::validate(contacts)?;
    let sets: Vec<Vec<[f64; 3]>> = contacts
        .iter()
        .map(|c| {
            c.generators()
                .iter()
                .map(|w| [w.force.x, w.force.y, w.moment / length])
                .collect()
        })
        .collect();
    hull_epsilon(&sets_to_points(&sets, norm)?)
}

/// The verdict of the exact test and ε (L1) in one call, for reports.
pub fn summary(
    contacts: &[PointContact],
    m: usize,
    length: f64,
) -> Result<(ClosureVerdict, f64), ClosureError> {
    Ok((
        spatial::exact(contacts)?,
        ferrari_canny(contacts, m, length, Norm::L1)?,
    ))
}
