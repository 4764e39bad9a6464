//! Synthesis choices of a scenario beyond per-contact springs: the force-closure report, the
//! compliance center, and springs synthesized for a desired stiffness decoupled about a
//! compliance center (thesis §3.3.3, Eq. 3.37; Fig. 3.7, the peg whose compliance center is at
//! the mouth of the hole).

use super::RunError;
use crate::closure::{self, ClosureVerdict, quality::Norm};
use crate::contact::PointContact;
use crate::equilibrium::EquilibriumForces;
use crate::report::ClosureReport;
use crate::scenario::ComplianceCenterSpec;
use crate::stiffness::{ContactStiffness, DesiredStiffness, SpringLayout, desired_stiffness};
use nalgebra::{Matrix3, Matrix6, Point3};

/// Edges of the friction pyramids for Ferrari–Canny ε (inscribed; see `closure::quality`).
pub const EPSILON_PYRAMID_EDGES: usize = 8;

/// The force-closure verdict of the contacts with the exact cones (SOCP), its margin, and the
/// Ferrari–Canny ε (L1, torques over the object size L) for comparison with GraspIt!/Dex-Net.
/// The verdict is `force_closure` or `not_closure`; a closure test that fails numerically is
/// [`RunError::Closure`]. An ε that cannot be computed is reported as none.
pub fn closure_report(contacts: &[PointContact], size: f64) -> Result<ClosureReport, RunError> {
    let verdict = closure::spatial::exact(contacts).map_err(RunError::Closure)?;
    let epsilon =
        closure::quality::ferrari_canny(contacts, EPSILON_PYRAMID_EDGES, size, Norm::L1).ok();
    Ok(match verdict {
        ClosureVerdict::ForceClosure { margin } => ClosureReport {
            verdict: "force_closure".into(),
            margin: Some(margin),
            epsilon,
        },
        ClosureVerdict::NotClosure { .. } => ClosureReport {
            verdict: "not_closure".into(),
            margin: None,
            epsilon,
        },
    })
}

/// The least-squares compliance center of K about `q` (thesis Eq. 3.38).
pub fn compliance_center(k: &Matrix6<f64>, q: &Point3<f64>) -> Option<Point3<f64>> {
    crate::stiffness::compliance_center_3d(k, q).map(|c| c.center)
}

/// The desired `K` of a compliance-centre grasp about its centre: `diag(k_t·I, k_r·I)` times
/// `stiffness_scale` (N/m, N·m/rad).
pub fn desired_matrix(spec: &ComplianceCenterSpec, stiffness_scale: f64) -> Matrix6<f64> {
    let mut k = Matrix6::zeros();
    k.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&(Matrix3::identity() * (spec.k_translation * stiffness_scale)));
    k.fixed_view_mut::<3, 3>(3, 3)
        .copy_from(&(Matrix3::identity() * (spec.k_rotation * stiffness_scale)));
    k
}

/// Springs giving the grasp a stiffness decoupled about `center`: translational `k_t·I` and
/// rotational `k_r·I` there, fitted by the desired-stiffness QP with freely oriented springs
/// (active stiffness, Fig. 3.7) and the compliance center imposed exactly; `Kp` of the contact
/// forces is part of the fit. Each contact's three perpendicular springs become one
/// [`ContactStiffness`] with its own frame. `spec`: grasp `gi`'s desired stiffness, scaled by
/// `stiffness_scale` (the controller's).
#[allow(clippy::too_many_arguments)]
pub fn compliance_center_springs(
    spec: &ComplianceCenterSpec,
    stiffness_scale: f64,
    gi: usize,
    contacts: &[PointContact],
    forces: &EquilibriumForces,
    center: &Point3<f64>,
    size: f64,
    joints: Option<&[crate::stiffness::JointLimits]>,
) -> Result<(Vec<ContactStiffness>, crate::report::DesiredFitReport), RunError> {
    let ComplianceCenterSpec { k_translation, .. } = *spec;
    let s = stiffness_scale;
    let k = desired_matrix(spec, s);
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
    // Regroup the fitted springs by contact: K_F,i = Σ k k̂ k̂ᵀ.
    let scalar: Vec<Matrix3<f64>> = (0..contacts.len())
        .map(|i| {
            r.springs
                .linear
                .iter()
                .filter(|sp| sp.contact == Some(i))
                .map(|sp| sp.k_hat.into_inner() * sp.k_hat.transpose() * sp.stiffness)
                .sum()
        })
        .collect();
    // The same fit over every positive semidefinite fingertip stiffness; the better one is used.
    let psd = psd_fingertips(contacts, forces, &desired, &scalar, joints).map_err(|e| {
        RunError::Input {
            field: format!("grasps[{gi}].springs"),
            message: format!("the fingertip-stiffness fit for the compliance center failed: {e}"),
        }
    })?;
    // The scalar springs may ask more of a finger than its tendons hold (they do not know the
    // hand): the PSD fit within the tendons is then used whenever it is feasible; otherwise the
    // closer of the scalar fit and the PSD fit without the tendon bound.
    let scalar_ratio = tendon_ratio(joints, &scalar);
    let psd_free = match (&psd, joints) {
        (None, Some(_)) => {
            psd_fingertips(contacts, forces, &desired, &scalar, None).map_err(|e| {
                RunError::Input {
                    field: format!("grasps[{gi}].springs"),
                    message: format!(
                        "the fingertip-stiffness fit for the compliance center failed: {e}"
                    ),
                }
            })?
        }
        _ => None,
    };
    let within_tendons = psd.is_some() && joints.is_some();
    let psd_residual = psd
        .as_ref()
        .or(psd_free.as_ref())
        .map(|p| p.weighted_residual);
    let (kfs, weighted_residual, fit_kind) = match psd.or(psd_free) {
        Some(p)
            if (within_tendons && scalar_ratio.is_some_and(|r| r > 1.0))
                || r.stability_scale != 1.0
                || p.weighted_residual < r.weighted_residual * (1.0 - 1e-6) =>
        {
            (p.S, p.weighted_residual, "psd")
        }
        _ => (scalar, r.weighted_residual, "scalar"),
    };
    let used_ratio = tendon_ratio(joints, &kfs);
    // Each contact's stiffness in its eigen-frame.
    let mut out = Vec::with_capacity(contacts.len());
    for (contact, kf) in contacts.iter().zip(kfs) {
        if matches!(contact.model, crate::contact::ContactModel::Frictionless) {
            // One spring along the normal (`SpringSet::from_contacts` ignores any frame): its
            // stiffness is nᵀ K_F n, not whichever eigenvalue of the rank-one K_F comes first.
            let n = contact.n.into_inner();
            out.push(ContactStiffness {
                normal: (n.transpose() * kf * n)[0].max(desired.k_min),
                tangential: [desired.k_min; 2],
                torsional: 0.0,
                frame: None,
            });
            continue;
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
        weighted_residual,
        fit: fit_kind.into(),
        tendon_ratio: used_ratio,
        psd_within_tendons: within_tendons,
        scalar_weighted_residual: r.weighted_residual,
        psd_weighted_residual: psd_residual,
        unreachable_residual: r.unreachable_residual,
        rank: r.rank,
        stability_constrained: r.stability_constrained,
        stability_scale: r.stability_scale,
        max_spring_n_per_m: out
            .iter()
            .flat_map(|c| [c.normal, c.tangential[0], c.tangential[1]])
            .fold(0.0, f64::max),
    };
    Ok((out, fit))
}

/// The largest tendon-bound ratio over the fingers (`hand::tendon_bound`: > 1 asks a finger for
/// more joint stiffness than its tendons hold passively, thesis §3.4.2) of the fingertip
/// stiffnesses `kfs` (O axes); `None` without the fingers' postures.
fn tendon_ratio(
    joints: Option<&[crate::stiffness::JointLimits]>,
    kfs: &[Matrix3<f64>],
) -> Option<f64> {
    let js = joints?;
    js.iter().zip(kfs).try_fold(0.0f64, |acc, (j, s)| {
        let up = j.upper?;
        let k = j.J.transpose() * s * j.J + j.offset;
        Some(acc.max(crate::hand::tendon_bound(&k, &up).ok()?.ratio))
    })
}

/// The desired-stiffness fit of `desired` (exact compliance centre, `K̃ ⪰ μ·K̃_des`, every
/// fingertip `S_i ⪰ k_min·I`, and, given `joints`, each finger's joint stiffness within its
/// tendons' passive stiffness) over positive semidefinite fingertip stiffnesses in Nguyen's
/// model (`stiffness::psd_fit`, thesis Eq. 3.30–3.37), started from the scalar springs' `K_F`.
/// `Ok(None)` when it finds the constraints infeasible.
fn psd_fingertips(
    contacts: &[PointContact],
    forces: &EquilibriumForces,
    desired: &DesiredStiffness,
    start: &[Matrix3<f64>],
    joints: Option<&[crate::stiffness::JointLimits]>,
) -> Result<Option<crate::stiffness::PsdFit>, crate::stiffness::StiffnessError> {
    use crate::stiffness::psd_fit::{compliance_center_rows, relative_weight};
    use crate::stiffness::{PsdFinger, PsdFitProblem, PsdFitVerdict, nguyen_map, psd_fit};
    let (k0, bases) = nguyen_map(contacts, &forces.contacts, &desired.reference)?;
    let p = PsdFitProblem {
        k0,
        target: desired.k,
        weight: relative_weight(&desired.k),
        fingers: bases
            .into_iter()
            .zip(start)
            .enumerate()
            .map(|(i, (basis, s0))| PsdFinger {
                basis,
                s_min: desired.k_min,
                joint: joints.and_then(|js| js.get(i).cloned()),
                start: *s0,
            })
            .collect(),
        stability: Some(crate::stiffness::DESIRED_STABILITY_MARGIN),
        equalities: compliance_center_rows(),
    };
    Ok(match psd_fit(&p)? {
        PsdFitVerdict::Fitted(f) => Some(f),
        PsdFitVerdict::Infeasible { .. } => None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::ContactModel;
    use crate::equilibrium::{self, EquilibriumOptions, InternalForce};
    use crate::scenario::Scenario;
    use nalgebra::Vector3;

    /// Three frictionless fingers at the centres of alternate sides of a hexagonal prism, the
    /// compliance centre on the axis (every line of action passes through it): the springs of
    /// translational stiffness k·I in the plane are, in closed form, Σ kᵢ nᵢnᵢᵀ = k·I with the
    /// normals 120° apart, so kᵢ = 2k/3 each, and the exact centre costs nothing. The contact
    /// geometry carries round-off (p × n ≈ 1e-18 m), as the harness's faces do.
    #[test]
    fn frictionless_hexagon_springs_are_two_thirds_k_each() {
        let a = 0.025 * 3f64.sqrt() / 2.0;
        let contacts: Vec<PointContact> = [-30.0f64, 90.0, 210.0]
            .iter()
            .map(|deg| {
                let t = deg.to_radians();
                let n = Vector3::new(t.cos(), t.sin(), 0.0);
                PointContact::new(Point3::from(n * a), n, ContactModel::Frictionless)
                    .expect("valid contact")
            })
            .collect();
        let forces = equilibrium::solve(
            &contacts,
            &EquilibriumOptions {
                internal: InternalForce::TotalNormal(3.0),
                min_normal: 0.5,
                ..Default::default()
            },
        )
        .expect("solves")
        .forces()
        .cloned()
        .expect("equilibrium exists");
        let k_t = 1000.0;
        let mut k = Matrix6::zeros();
        k.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(Matrix3::identity() * k_t));
        k.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(Matrix3::identity() * 0.5));
        for exact_center in [false, true] {
            let d = DesiredStiffness {
                k,
                reference: Point3::origin(),
                size: 0.0707,
                k_min: 1e-3 * k_t,
                include_kp: true,
                exact_center,
                layout: SpringLayout::Oriented,
            };
            let r = desired_stiffness(&contacts, &forces.contacts, &d).expect("fit");
            let ks: Vec<f64> = r.springs.linear.iter().map(|s| s.stiffness).collect();
            assert_eq!(
                ks.len(),
                3,
                "one normal spring per frictionless contact: {ks:?}"
            );
            for s in &ks {
                assert!(
                    (s - 2.0 * k_t / 3.0).abs() < 1e-6 * k_t,
                    "exact centre {exact_center}: springs {ks:?}, expected {} each",
                    2.0 * k_t / 3.0
                );
            }
            assert!(
                (r.weighted_residual - r.unreachable_residual).abs() < 1e-6,
                "exact centre {exact_center}: residual {} above the unreachable floor {}",
                r.weighted_residual,
                r.unreachable_residual
            );
        }
    }

    /// The same grasp through the harness: each frictionless finger gets its fitted normal
    /// spring (2k/3), never one of the zero eigenvalues of its rank-one Cartesian stiffness
    /// clamped to `k_min`, and the planned finger's normal stiffness is that spring.
    #[test]
    fn frictionless_compliance_center_plan_keeps_the_fitted_normal_springs() {
        let src = r#"(
            name: "cc_frictionless",
            object: (
                shape: Prism(sides: 6, circumradius: 0.025, height: 0.05),
                pose: (position: (0.0, 0.0, 0.09)),
                mass: 0.1,
            ),
            contact: (model: Frictionless),
            grasps: [(
                label: "g",
                points: [(face: "side5"), (face: "side1"), (face: "side3")],
                internal_force: 3.0,
                springs: ComplianceCenter(center_O: (0.0, 0.0, 0.0), k_translation: 1000.0, k_rotation: 0.5),
            )],
        )"#;
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/inline.ron");
        let scn = Scenario::from_str(src, &path).expect("scenario parses");
        let object = super::super::setup::build_object(&scn.shape).expect("object");
        let hand = crate::hand::HandModel::load(&scn.urdf, &scn.tendons).expect("hand");
        let plan = super::super::setup::plan_grasp(&scn, 0, &object, &hand).expect("plan");
        let expect = 2.0 * 1000.0 / 3.0;
        let ks: Vec<f64> = plan.springs.linear.iter().map(|s| s.stiffness).collect();
        assert!(
            ks.len() == 3 && ks.iter().all(|k| (k - expect).abs() < 1e-6 * expect),
            "planned springs {ks:?}, expected three of {expect}"
        );
        for f in &plan.fingers {
            let n = f.contact.n.into_inner();
            let kn = (n.transpose() * f.K_F_O * n)[0];
            assert!(
                (kn - expect).abs() < 1e-6 * expect,
                "finger {}: normal stiffness {kn}, expected {expect}",
                f.index
            );
        }
    }
}

#[cfg(test)]
mod tendon_tests {
    use crate::hand::HandModel;
    use crate::harness::setup;
    use crate::scenario::Scenario;

    /// `pegs` asks its fingers for more joint stiffness than the tendons hold passively (the
    /// compliance centre 6 cm below the fingers needs stiff axial springs), and no fit within
    /// the tendons exists, so the report says so and gives the unbounded fit; softer springs
    /// ask less of the tendons.
    #[test]
    fn the_tendons_bound_the_fingertip_fit() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/pegs.ron");
        let mut scn = Scenario::load(&path).unwrap();
        let object = setup::build_object(&scn.shape).unwrap();
        let hand = HandModel::load(&scn.urdf, &scn.tendons).unwrap();
        let fit = setup::plan_grasp(&scn, 0, &object, &hand)
            .unwrap()
            .desired_fit
            .unwrap();
        let ratio = fit.tendon_ratio.expect("postures reached");
        assert!(ratio > 1.0, "pegs: tendon ratio {ratio}");
        assert!(
            !fit.psd_within_tendons && fit.psd_weighted_residual.is_some(),
            "{fit:?}"
        );
        scn.control.stiffness_scale = 0.25;
        let soft = setup::plan_grasp(&scn, 0, &object, &hand)
            .unwrap()
            .desired_fit
            .unwrap();
        assert!(soft.tendon_ratio.unwrap() < ratio, "{soft:?}");
    }
}
