//! The slip model (thesis Ch. 4): the springs of a grasp lumped per contact ([`ContactSprings`],
//! [`super::contact`]) and the grasp stiffness `K = Ks + Kp + Kc` about a reference point
//! (Eq. 3.29–3.35, 4.6), with its compliance `K⁻¹` when `K̃` is positive definite (Thm. 3.2).

use super::{ContactSprings, FingerKind, SlipError, Torsion};
use crate::contact::{ContactModel, PointContact};
use crate::stiffness::{GraspStiffness, SpringSet, TipMotion, ZERO_EIGENVALUE_REL};
use nalgebra::{Matrix3, Matrix6, Point3, SymmetricEigen, Vector3};

/// Relative tolerance for a spring tip to count as at its contact point (of `1 + |p|`, m).
const TIP_TOL: f64 = 1e-9;

/// A grasp prepared for slip analysis: fingers lumped from a spring set, the grasp stiffness
/// about a reference point.
#[allow(non_snake_case)]
#[derive(Debug, Clone, PartialEq)]
pub struct SlipModel {
    pub(super) fingers: Vec<ContactSprings>,
    pub(super) springs: SpringSet,
    pub(super) stiffness: GraspStiffness,
}

impl SlipModel {
    /// Lumps the springs of each contact into a finger (springs with `contact: None` count in
    /// `K` but are no finger), and computes `K = Ks + Kp + Kc` about `reference_O`. O(n).
    ///
    /// ```
    /// use graspbench::contact::{ContactModel, PointContact};
    /// use graspbench::equilibrium::ContactForce;
    /// use graspbench::screw::{Twist, Wrench};
    /// use graspbench::slip::SlipModel;
    /// use graspbench::stiffness::{ContactStiffness, SpringSet};
    /// use nalgebra::{Point3, Vector3};
    /// // Two hard fingers squeezing a block with 1 N along x.
    /// let hard = ContactModel::HardFinger { mu: 0.5 };
    /// let contacts = [
    ///     PointContact::new(Point3::new(0.02, 0.0, 0.0), Vector3::x(), hard).unwrap(),
    ///     PointContact::new(Point3::new(-0.02, 0.0, 0.0), -Vector3::x(), hard).unwrap(),
    /// ];
    /// let f = |v: Vector3<f64>, p: Point3<f64>| ContactForce {
    ///     local: [1.0, 0.0, 0.0, 0.0], force_O: v, torsion_O: Vector3::zeros(),
    ///     wrench_O: Wrench::from_force_at(v, &p), ratio: 0.0 };
    /// let forces = [f(-Vector3::x(), contacts[0].p), f(Vector3::x(), contacts[1].p)];
    /// let springs = SpringSet::from_contacts(&contacts, &forces,
    ///     &[ContactStiffness::isotropic(1000.0, 0.0); 2]).unwrap();
    /// let model = SlipModel::new(&contacts, &springs, Point3::origin()).unwrap();
    /// // Sliding the block along y: each finger slips at tan ψ = y/σ_n = μ (Eq. 4.3), y = 0.5 mm.
    /// let lim = model.slip_along(&Twist::translation(Vector3::y()), 1.0,
    ///     graspbench::slip::Kinematics::Exact).unwrap();
    /// assert!((lim.first.unwrap().scale - 0.5e-3).abs() < 1e-12);
    /// ```
    #[allow(non_snake_case)]
    pub fn new(
        contacts: &[PointContact],
        springs: &SpringSet,
        reference_O: Point3<f64>,
    ) -> Result<Self, SlipError> {
        springs.validate()?;
        if !reference_O.coords.iter().all(|v| v.is_finite()) {
            return Err(SlipError::NonFinite {
                field: "reference_O",
            });
        }
        let stiffness = springs.stiffness(&reference_O)?;
        let count = contacts.len();
        let mut fingers: Vec<Option<ContactSprings>> = vec![None; count];
        for (j, s) in springs.linear.iter().enumerate() {
            let Some(i) = s.contact else { continue };
            let c = contacts.get(i).ok_or(SlipError::UnknownContact {
                spring: j,
                contact: i,
                count,
            })?;
            let distance = (s.p - c.p).norm();
            if distance > TIP_TOL * (1.0 + c.p.coords.norm()) {
                return Err(SlipError::TipOffContact {
                    spring: j,
                    contact: i,
                    distance,
                });
            }
            let kind = match s.motion {
                TipMotion::Stick => FingerKind::Stick,
                TipMotion::Slide | TipMotion::Arc { .. } => FingerKind::Slide,
            };
            if kind == FingerKind::Stick && matches!(c.model, ContactModel::Frictionless) {
                return Err(SlipError::StickOnFrictionless { contact: i });
            }
            let f = fingers[i].get_or_insert_with(|| ContactSprings {
                contact: i,
                p_O: c.p,
                n_O: c.n,
                mu: c.model.mu(),
                mu_t: c.model.mu_t(),
                kind,
                stiffness_O: Matrix3::zeros(),
                force_O: Vector3::zeros(),
                torsion: None,
                planar: c.p.z == 0.0 && c.n.z == 0.0,
                springs: Vec::new(),
            });
            if f.kind != kind {
                return Err(SlipError::MixedMotion { contact: i });
            }
            let k = s.k_hat.into_inner();
            f.stiffness_O += k * k.transpose() * s.stiffness;
            f.force_O += s.force();
            f.planar &= k.z == 0.0;
            f.springs.push(j);
        }
        let nl = springs.linear.len();
        for (j, a) in springs.angular.iter().enumerate() {
            let Some(i) = a.contact else { continue };
            let c = contacts.get(i).ok_or(SlipError::UnknownContact {
                spring: nl + j,
                contact: i,
                count,
            })?;
            let Some(f) = fingers[i].as_mut() else {
                return Err(SlipError::TorsionWithoutSoftFinger { contact: i });
            };
            if !matches!(c.model, ContactModel::SoftFinger { .. }) || f.kind != FingerKind::Stick {
                return Err(SlipError::TorsionWithoutSoftFinger { contact: i });
            }
            // Axis must be the normal for τ_n to be the torsion the soft-finger cone bounds.
            if (a.axis.into_inner() - c.n.into_inner()).norm() > 1e-9 {
                return Err(SlipError::TorsionWithoutSoftFinger { contact: i });
            }
            f.torsion = Some(Torsion {
                stiffness: a.stiffness,
                compression: a.compression,
            });
        }
        let fingers: Vec<ContactSprings> = fingers.into_iter().flatten().collect();
        if fingers.is_empty() {
            return Err(SlipError::NoFingers);
        }
        Ok(Self {
            fingers,
            springs: springs.clone(),
            stiffness,
        })
    }

    /// The fingers, in increasing contact index.
    pub fn fingers(&self) -> &[ContactSprings] {
        &self.fingers
    }

    /// The grasp stiffness about the reference point (Eq. 3.29–3.35, 4.6).
    pub fn stiffness(&self) -> &GraspStiffness {
        &self.stiffness
    }

    /// The reference point in O.
    #[allow(non_snake_case)]
    pub fn reference_O(&self) -> Point3<f64> {
        self.stiffness.reference_O
    }

    pub(super) fn finger_index(&self, contact: usize) -> Result<usize, SlipError> {
        self.fingers
            .iter()
            .position(|f| f.contact == contact)
            .ok_or(SlipError::NotAFinger { contact })
    }

    /// `K⁻¹`, after checking that `K̃` is positive definite (Thm. 3.2).
    pub(super) fn compliance(&self) -> Result<Matrix6<f64>, SlipError> {
        let q = self.reference_O();
        let size = 2.0
            * self
                .fingers
                .iter()
                .map(|f| (f.p_O - q).norm())
                .fold(0.0, f64::max)
                .max(f64::MIN_POSITIVE);
        let kt = self.stiffness.normalized(size)?;
        let sym = (kt + kt.transpose()) * 0.5;
        let ev = SymmetricEigen::new(sym).eigenvalues;
        let (lo, hi) = (ev.min(), ev.max());
        if lo.is_nan() || lo <= ZERO_EIGENVALUE_REL * hi.abs() {
            return Err(SlipError::NotStable {
                min_eigenvalue: lo,
                max_eigenvalue: hi,
            });
        }
        let k = self.stiffness.k;
        k.try_inverse().ok_or(SlipError::NotStable {
            min_eigenvalue: lo,
            max_eigenvalue: hi,
        })
    }
}
