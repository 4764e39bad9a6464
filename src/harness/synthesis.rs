//! Synthesis choices of a scenario beyond per-contact springs: the force-closure report, the
//! compliance center, and springs synthesized for a desired stiffness decoupled about a
//! compliance center (thesis §3.3.3, Eq. 3.37; Fig. 3.7, the peg whose compliance center is at
//! the mouth of the hole).

use super::RunError;
use crate::closure::{self, ClosureVerdict, quality::Norm};
use crate::contact::PointContact;
use crate::equilibrium::EquilibriumForces;
use crate::report::ClosureReport;
use crate::scenario::Scenario;
use crate::scenario::file::SpringsFile;
use crate::stiffness::{ContactStiffness, DesiredStiffness, SpringLayout, desired_stiffness};
use nalgebra::{Matrix3, Matrix6, Point3};

/// Edges of the friction pyramids for Ferrari–Canny ε (inscribed; see `closure::quality`).
pub const EPSILON_PYRAMID_EDGES: usize = 8;

/// The force-closure verdict of the contacts with the exact cones (SOCP), its margin, and the
/// Ferrari–Canny ε (L1, torques over the object size L) for comparison with GraspIt!/Dex-Net.
pub fn closure_report(contacts: &[PointContact], size: f64) -> ClosureReport {
    let verdict = closure::spatial::exact(contacts);
    let epsilon =
        closure::quality::ferrari_canny(contacts, EPSILON_PYRAMID_EDGES, size, Norm::L1).ok();
    match verdict {
        Ok(ClosureVerdict::ForceClosure { margin }) => ClosureReport {
            verdict: "force_closure".into(),
            margin: Some(margin),
            epsilon,
        },
        Ok(ClosureVerdict::NotClosure { .. }) => ClosureReport {
            verdict: "not_closure".into(),
            margin: None,
            epsilon,
        },
        Err(e) => ClosureReport {
            verdict: format!("error: {e}"),
            margin: None,
            epsilon: None,
        },
    }
}

/// The least-squares compliance center of K about `q` (thesis Eq. 3.38).
pub fn compliance_center(k: &Matrix6<f64>, q: &Point3<f64>) -> Option<Point3<f64>> {
    crate::stiffness::compliance_center_3d(k, q).map(|c| c.center)
}

/// Springs giving the grasp a stiffness decoupled about `center`: translational `k_t·I` and
/// rotational `k_r·I` there, fitted by the desired-stiffness QP with freely oriented springs
/// (active stiffness, Fig. 3.7) and the compliance center imposed exactly; `Kp` of the contact
/// forces is part of the fit. Each contact's three perpendicular springs become one
/// [`ContactStiffness`] with its own frame.
pub fn compliance_center_springs(
    scn: &Scenario,
    gi: usize,
    contacts: &[PointContact],
    forces: &EquilibriumForces,
    center: &Point3<f64>,
    size: f64,
) -> Result<(Vec<ContactStiffness>, crate::report::DesiredFitReport), RunError> {
    let SpringsFile::ComplianceCenter {
        k_translation,
        k_rotation,
        ..
    } = scn.grasps[gi].springs
    else {
        unreachable!("called for ComplianceCenter springs only")
    };
    let s = scn.control.stiffness_scale;
    let mut k = Matrix6::zeros();
    k.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&(Matrix3::identity() * (k_translation * s)));
    k.fixed_view_mut::<3, 3>(3, 3)
        .copy_from(&(Matrix3::identity() * (k_rotation * s)));
    let desired = DesiredStiffness {
        k,
        reference: *center,
        size,
        k_min: 1e-3 * k_translation * s,
        include_kp: true,
        exact_center: true,
        layout: SpringLayout::Oriented,
    };
    let r =
        desired_stiffness(contacts, &forces.contacts, &desired).map_err(|e| RunError::Input {
            field: format!("grasps[{gi}].springs"),
            message: format!("no springs put the compliance center at {center:?}: {e}"),
        })?;
    // Regroup the fitted springs by contact: K_F,i = Σ k k̂ k̂ᵀ, then its eigen-frame.
    let mut out = Vec::with_capacity(contacts.len());
    for i in 0..contacts.len() {
        let mut kf = Matrix3::zeros();
        for sp in r.springs.linear.iter().filter(|sp| sp.contact == Some(i)) {
            kf += sp.k_hat.into_inner() * sp.k_hat.transpose() * sp.stiffness;
        }
        let e = nalgebra::SymmetricEigen::new(kf);
        let v = e.eigenvectors;
        let frame = Matrix3::from_columns(&[
            v.column(0).into_owned(),
            v.column(1).into_owned(),
            v.column(0).cross(&v.column(1)),
        ]);
        let kk = e.eigenvalues.map(|x| x.max(desired.k_min));
        out.push(ContactStiffness {
            normal: kk[0],
            tangential: [kk[1], kk[2]],
            torsional: 0.0,
            frame: Some(frame),
        });
    }
    let fit = crate::report::DesiredFitReport {
        weighted_residual: r.weighted_residual,
        unreachable_residual: r.unreachable_residual,
        rank: r.rank,
        stability_constrained: r.stability_constrained,
        stability_scale: r.stability_scale,
        max_spring_n_per_m: r
            .springs
            .linear
            .iter()
            .map(|s| s.stiffness)
            .fold(0.0, f64::max),
    };
    Ok((out, fit))
}
