//! Linear and angular virtual springs (thesis §3.3.1, Lemmas 3.1–3.2, Fig. 3.9) and the contact
//! models as spring sets (§3.3: frictionless = one normal spring, hard finger = normal + two
//! tangential, soft finger = hard + an angular spring about the normal).
//!
//! # The exact potential
//! Every spring stores `½ k σ²`, where the compression `σ` under a *finite* displacement of the
//! object is defined exactly as follows. The displacement is the rigid motion that rotates the
//! object by `R = exp([δ]×)` (Rodrigues) about the reference point `q` and then translates it by
//! `d`: a material point `p` goes to `p' = q + R (p − q) + d`.
//! - [`TipMotion::Stick`] (friction, Appendix A.3, Eq. 3.17–3.19): the tip is glued to the
//!   object, the spring's base and direction `k̂` are fixed in space:
//!   `σ = σ₀ + k̂·(p' − p)`.
//! - [`TipMotion::Slide`] (frictionless, Eq. 3.1): the tip slides on the displaced face, whose
//!   normal is `k̂` at equilibrium; it stays on the fixed line of action `p + s k̂`:
//!   `σ = σ₀ + s` with `s = (R k̂)·(p' − p) / ((R k̂)·k̂)`.
//! - [`TipMotion::Arc`] (frictionless on a circular arc / sphere, Eq. 4.5): the tip stays on the
//!   fixed line of action and on the displaced circle of radius `r` about the displaced centre
//!   `C'`; `C = p − r k̂` (convex) or `C = p + r k̂` (concave), `e = C' − C`:
//!   `σ = σ₀ + k̂·e ± (r − √(r² − |e⊥|²))` (+ concave, − convex), `e⊥ = e − (k̂·e) k̂`.
//! - [`AngularSpring`] (Eq. 3.23): `σ = σ₀ + ψ` with `ψ` the twist angle of `R` about the fixed
//!   axis `k̂` (swing–twist decomposition, `ψ = 2 atan2(q_v·k̂, q_w)` of the unit quaternion);
//!   `ψ = k̂·δ + O(|δ|³)`.
//!
//! The force of a linear spring on the object at equilibrium is `−k σ₀ k̂` at `p` (Eq. 3.20,
//! `docs/architecture.md`, Conventions); an angular spring exerts the moment `−k σ₀ k̂` (Eq. 3.24).

use super::StiffnessError;
use crate::contact::{ContactModel, PointContact, UNIT_NORMAL_TOL};
use crate::equilibrium::ContactForce;
use crate::screw::Twist;
use nalgebra::{Matrix3, Point3, Rotation3, Unit, UnitQuaternion, Vector3, Vector6};
use serde::{Deserialize, Serialize};

/// Convex or concave circular arc (§4.4, Fig. 4.6–4.7).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ArcShape {
    /// The object bulges toward the finger: centre of curvature inside the object,
    /// `C = p − r k̂`.
    Convex,
    /// The finger sits in a hollow: centre of curvature outside the object, `C = p + r k̂`.
    Concave,
}

/// How a linear spring's tip moves relative to the object (decides the sign of `Kp`,
/// Eq. 3.31, A.31, and the curvature term `Kc`, Eq. 4.6).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum TipMotion {
    /// The tip sticks to the object (contact with friction): `Kp` term with sign −.
    Stick,
    /// The tip slides without friction on a flat face with normal `k̂`: `Kp` term with sign +.
    Slide,
    /// The tip slides without friction on a circular arc (3D: a sphere) of radius `r` whose
    /// normal at the tip is `k̂`: curvature term `Kc` (Eq. 4.5–4.6).
    Arc {
        /// Radius of curvature, m (> 0).
        radius: f64,
        /// Convex or concave.
        shape: ArcShape,
    },
}

/// What a linear spring models, fixed where it is built (§3.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum SpringRole {
    /// Along the contact normal: the spring of a frictionless contact, or the first of a hard or
    /// soft finger's three springs in its contact frame `(n, t₁, t₂)` (§3.3).
    Normal,
    /// Along a tangent `t₁` or `t₂` of a hard or soft finger's contact frame (§3.3).
    Tangent,
    /// One of a hard or soft finger's three perpendicular springs in a frame chosen freely
    /// (active stiffness, §3.2.3 and Fig. 3.7; the desired-stiffness fit, §3.3.3):
    /// [`ContactStiffness::frame`] is set.
    Oriented,
    /// A spring given by its tip and direction ([`LinearSpring::new`], [`LinearSpring::planar`];
    /// the lines of action of Algorithm 3.1), not derived from a contact model.
    Free,
}

impl SpringRole {
    /// Lower-case name as written in reports: `normal`, `tangent`, `oriented`, `free`.
    pub fn name(self) -> &'static str {
        match self {
            SpringRole::Normal => "normal",
            SpringRole::Tangent => "tangent",
            SpringRole::Oriented => "oriented",
            SpringRole::Free => "free",
        }
    }
}

/// A linear virtual spring (Lemma 3.1, Eq. 3.21).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LinearSpring {
    /// Tip position in O, m.
    pub p: Point3<f64>,
    /// Unit direction k̂ in O (a normal spring has the outward normal).
    pub k_hat: Unit<Vector3<f64>>,
    /// Stiffness k, N/m (> 0).
    pub stiffness: f64,
    /// Compression σ₀ at equilibrium, m (the force on the object is `−k σ₀ k̂`; tangential
    /// springs may have either sign).
    pub compression: f64,
    /// How the tip moves.
    pub motion: TipMotion,
    /// What the spring models (set by the constructor).
    pub role: SpringRole,
    /// Index of the contact this spring models; `None` for a spring built from its tip and
    /// direction alone ([`SpringRole::Free`], unless the caller assigns a contact).
    pub contact: Option<usize>,
}

/// An angular virtual spring (Lemma 3.2, Eq. 3.25).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AngularSpring {
    /// Unit axis k̂ in O.
    pub axis: Unit<Vector3<f64>>,
    /// Point the axis goes through (the contact point), m; it does not enter `K`.
    pub p: Point3<f64>,
    /// Angular stiffness, N·m/rad (> 0).
    pub stiffness: f64,
    /// Angular compression at equilibrium, rad (the moment on the object is `−k σ₀ k̂`).
    pub compression: f64,
    /// Index of the contact this spring models, if any.
    pub contact: Option<usize>,
}

impl LinearSpring {
    /// A validated spring.
    pub fn new(
        p: Point3<f64>,
        k_hat: Vector3<f64>,
        stiffness: f64,
        compression: f64,
        motion: TipMotion,
    ) -> Result<Self, StiffnessError> {
        let s = Self {
            p,
            k_hat: Unit::new_unchecked(k_hat),
            stiffness,
            compression,
            motion,
            role: SpringRole::Free,
            contact: None,
        };
        s.validate(0)?;
        Ok(Self {
            k_hat: Unit::new_normalize(k_hat),
            ..s
        })
    }

    /// A planar spring (z = 0) with tip `p` and direction `k_hat` in the xy-plane.
    pub fn planar(
        p: nalgebra::Vector2<f64>,
        k_hat: nalgebra::Vector2<f64>,
        stiffness: f64,
        compression: f64,
        motion: TipMotion,
    ) -> Result<Self, StiffnessError> {
        Self::new(
            Point3::new(p.x, p.y, 0.0),
            Vector3::new(k_hat.x, k_hat.y, 0.0),
            stiffness,
            compression,
            motion,
        )
    }

    pub(crate) fn validate(&self, index: usize) -> Result<(), StiffnessError> {
        let finite = self.p.coords.iter().all(|v| v.is_finite())
            && self.k_hat.iter().all(|v| v.is_finite())
            && self.compression.is_finite();
        if !finite {
            return Err(StiffnessError::NonFinite {
                what: "linear spring",
                index,
            });
        }
        let n = self.k_hat.norm();
        if (n - 1.0).abs() > UNIT_NORMAL_TOL {
            return Err(StiffnessError::NonUnitDirection { index, norm: n });
        }
        if !(self.stiffness.is_finite() && self.stiffness > 0.0) {
            return Err(StiffnessError::InvalidStiffness {
                index,
                stiffness: self.stiffness,
            });
        }
        if let TipMotion::Arc { radius, .. } = self.motion
            && !(radius.is_finite() && radius > 0.0)
        {
            return Err(StiffnessError::InvalidRadius { index, radius });
        }
        Ok(())
    }

    /// Force on the object at equilibrium, `−k σ₀ k̂` (Eq. 3.20), N.
    pub fn force(&self) -> Vector3<f64> {
        -self.k_hat.into_inner() * (self.stiffness * self.compression)
    }

    /// Preload `f = k σ₀`, N.
    pub fn preload(&self) -> f64 {
        self.stiffness * self.compression
    }

    /// Spatial vector `(k̂, (p − q) × k̂)` about the reference point `q` (Eq. 3.21).
    pub fn spatial_vector(&self, q: &Point3<f64>) -> Vector6<f64> {
        let k = self.k_hat.into_inner();
        let m = (self.p - q).cross(&k);
        Vector6::new(k.x, k.y, k.z, m.x, m.y, m.z)
    }

    /// The centre of curvature, for an arc.
    pub fn arc_center(&self) -> Option<Point3<f64>> {
        match self.motion {
            TipMotion::Arc { radius, shape } => Some(match shape {
                ArcShape::Convex => self.p - self.k_hat.into_inner() * radius,
                ArcShape::Concave => self.p + self.k_hat.into_inner() * radius,
            }),
            _ => None,
        }
    }

    /// Exact compression under the finite displacement `p ↦ q + R(p − q) + d` (module docs).
    /// `None` when the displaced geometry no longer meets the line of action.
    pub fn exact_compression(
        &self,
        q: &Point3<f64>,
        r: &Rotation3<f64>,
        d: &Vector3<f64>,
    ) -> Option<f64> {
        let k = self.k_hat.into_inner();
        let moved = |x: &Point3<f64>| q + r * (x - q) + d;
        let s = match self.motion {
            TipMotion::Stick => k.dot(&(moved(&self.p) - self.p)),
            TipMotion::Slide => {
                let n = r * k;
                let den = n.dot(&k);
                if den <= 0.0 {
                    return None;
                }
                n.dot(&(moved(&self.p) - self.p)) / den
            }
            TipMotion::Arc { radius, shape } => {
                let c = self.arc_center()?;
                let e = moved(&c) - c;
                let ek = k.dot(&e);
                let perp2 = (e - k * ek).norm_squared();
                if perp2 > radius * radius {
                    return None;
                }
                let root = (radius * radius - perp2).sqrt();
                match shape {
                    ArcShape::Convex => ek + root - radius,
                    ArcShape::Concave => ek - root + radius,
                }
            }
        };
        Some(self.compression + s)
    }
}

impl AngularSpring {
    /// A validated angular spring.
    pub fn new(
        p: Point3<f64>,
        axis: Vector3<f64>,
        stiffness: f64,
        compression: f64,
    ) -> Result<Self, StiffnessError> {
        let s = Self {
            axis: Unit::new_unchecked(axis),
            p,
            stiffness,
            compression,
            contact: None,
        };
        s.validate(0)?;
        Ok(Self {
            axis: Unit::new_normalize(axis),
            ..s
        })
    }

    pub(crate) fn validate(&self, index: usize) -> Result<(), StiffnessError> {
        let finite = self.p.coords.iter().all(|v| v.is_finite())
            && self.axis.iter().all(|v| v.is_finite())
            && self.compression.is_finite();
        if !finite {
            return Err(StiffnessError::NonFinite {
                what: "angular spring",
                index,
            });
        }
        let n = self.axis.norm();
        if (n - 1.0).abs() > UNIT_NORMAL_TOL {
            return Err(StiffnessError::NonUnitDirection { index, norm: n });
        }
        if !(self.stiffness.is_finite() && self.stiffness > 0.0) {
            return Err(StiffnessError::InvalidStiffness {
                index,
                stiffness: self.stiffness,
            });
        }
        Ok(())
    }

    /// Free spatial vector `(0, k̂)` (Eq. 3.25).
    pub fn spatial_vector(&self) -> Vector6<f64> {
        let k = self.axis.into_inner();
        Vector6::new(0.0, 0.0, 0.0, k.x, k.y, k.z)
    }

    /// Preload torque `k σ₀`, N·m.
    pub fn preload(&self) -> f64 {
        self.stiffness * self.compression
    }

    /// Moment on the object at equilibrium, `−k σ₀ k̂` (Eq. 3.24), N·m.
    pub fn moment(&self) -> Vector3<f64> {
        -self.axis.into_inner() * (self.stiffness * self.compression)
    }

    /// Exact compression under the rotation `R`: `σ₀ + ψ`, `ψ` the twist of `R` about k̂.
    pub fn exact_compression(&self, r: &Rotation3<f64>) -> f64 {
        let q = UnitQuaternion::from_rotation_matrix(r);
        let k = self.axis.into_inner();
        let qv = Vector3::new(q.i, q.j, q.k);
        self.compression + 2.0 * qv.dot(&k).atan2(q.w)
    }
}

/// Stiffness of the springs modelling one contact (§3.3).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ContactStiffness {
    /// Stiffness of the first spring (the normal spring unless `frame` says otherwise), N/m.
    pub normal: f64,
    /// Stiffness of the two other linear springs (hard and soft fingers), N/m.
    pub tangential: [f64; 2],
    /// Stiffness of the angular spring about the normal (soft fingers), N·m/rad.
    pub torsional: f64,
    /// Directions of the three linear springs of a hard/soft finger as the columns of an
    /// orthonormal matrix in O; `None` for `(n, t₁, t₂)` of the contact frame. Active stiffness
    /// can orient the springs freely (§3.2.3 "Active stiffness", Fig. 3.7).
    pub frame: Option<Matrix3<f64>>,
}

impl ContactStiffness {
    /// Equal normal and tangential stiffness `k`, torsional `k_t`, springs along the contact frame.
    pub fn isotropic(k: f64, k_t: f64) -> Self {
        Self {
            normal: k,
            tangential: [k, k],
            torsional: k_t,
            frame: None,
        }
    }
}

/// The set of linear and angular springs of a grasp.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct SpringSet {
    /// Linear springs.
    pub linear: Vec<LinearSpring>,
    /// Angular springs.
    pub angular: Vec<AngularSpring>,
}

impl SpringSet {
    /// Validates every spring.
    pub fn validate(&self) -> Result<(), StiffnessError> {
        if self.linear.is_empty() && self.angular.is_empty() {
            return Err(StiffnessError::NoSprings);
        }
        for (i, s) in self.linear.iter().enumerate() {
            s.validate(i)?;
        }
        for (i, s) in self.angular.iter().enumerate() {
            s.validate(self.linear.len() + i)?;
        }
        Ok(())
    }

    /// Number of springs (linear then angular; the column order of `S`).
    pub fn len(&self) -> usize {
        self.linear.len() + self.angular.len()
    }

    /// Whether there are no springs.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// All stiffnesses in column order of `S`.
    pub fn stiffnesses(&self) -> Vec<f64> {
        self.linear
            .iter()
            .map(|s| s.stiffness)
            .chain(self.angular.iter().map(|s| s.stiffness))
            .collect()
    }

    /// Replaces the stiffnesses (column order of `S`) keeping every spring's force: `σ₀` is
    /// rescaled to `f/k` (Algorithm 3.1 step 3–4).
    pub fn set_stiffnesses_keep_forces(&mut self, k: &[f64]) -> Result<(), StiffnessError> {
        if k.len() != self.len() {
            return Err(StiffnessError::DimensionMismatch {
                what: "stiffnesses",
                expected: self.len(),
                got: k.len(),
            });
        }
        for (i, &ki) in k.iter().enumerate() {
            if !(ki.is_finite() && ki > 0.0) {
                return Err(StiffnessError::InvalidStiffness {
                    index: i,
                    stiffness: ki,
                });
            }
        }
        let nl = self.linear.len();
        for (s, &ki) in self.linear.iter_mut().zip(k) {
            let f = s.preload();
            s.stiffness = ki;
            s.compression = f / ki;
        }
        for (s, &ki) in self.angular.iter_mut().zip(&k[nl..]) {
            let f = s.preload();
            s.stiffness = ki;
            s.compression = f / ki;
        }
        Ok(())
    }

    /// Net wrench of the springs on the object at equilibrium, about the origin of O
    /// (Eq. 3.28: `−∇U = −Σ k σ₀ k̂ᵢ`).
    pub fn wrench(&self) -> crate::screw::Wrench {
        let mut w = crate::screw::Wrench::zero();
        for s in &self.linear {
            w = w + crate::screw::Wrench::from_force_at(s.force(), &s.p);
        }
        for s in &self.angular {
            w = w + crate::screw::Wrench::pure_moment(s.moment());
        }
        w
    }

    /// The springs of the contacts (§3.3): frictionless → one normal spring ([`TipMotion::Slide`]);
    /// hard finger → three springs ([`TipMotion::Stick`]); soft finger → three springs and an
    /// angular spring about the normal. Each spring carries its component of the contact's
    /// equilibrium force (`σ₀ = −(F·k̂)/k`, so normal springs have `σ₀ = f_n/k`), and the angular
    /// spring the torsion (`σ₀ = −τ_n/k_t`).
    pub fn from_contacts(
        contacts: &[PointContact],
        forces: &[ContactForce],
        stiffness: &[ContactStiffness],
    ) -> Result<Self, StiffnessError> {
        if forces.len() != contacts.len() {
            return Err(StiffnessError::DimensionMismatch {
                what: "forces",
                expected: contacts.len(),
                got: forces.len(),
            });
        }
        if stiffness.len() != contacts.len() {
            return Err(StiffnessError::DimensionMismatch {
                what: "stiffness",
                expected: contacts.len(),
                got: stiffness.len(),
            });
        }
        let mut set = SpringSet::default();
        for (i, ((c, f), ks)) in contacts.iter().zip(forces).zip(stiffness).enumerate() {
            let n = c.n.into_inner();
            let force = f.force_O;
            let mut push =
                |k_hat: Vector3<f64>, k: f64, motion, role| -> Result<(), StiffnessError> {
                    if !(k.is_finite() && k > 0.0) {
                        return Err(StiffnessError::InvalidStiffness {
                            index: set.linear.len(),
                            stiffness: k,
                        });
                    }
                    set.linear.push(LinearSpring {
                        p: c.p,
                        k_hat: Unit::new_normalize(k_hat),
                        stiffness: k,
                        compression: -force.dot(&k_hat) / k,
                        motion,
                        role,
                        contact: Some(i),
                    });
                    Ok(())
                };
            match c.model {
                ContactModel::Frictionless => {
                    let ft = force - n * force.dot(&n);
                    if ft.norm() > 1e-9 * (1.0 + force.norm()) {
                        return Err(StiffnessError::TangentialOnFrictionless { index: i });
                    }
                    push(n, ks.normal, TipMotion::Slide, SpringRole::Normal)?;
                }
                ContactModel::HardFinger { .. } | ContactModel::SoftFinger { .. } => {
                    let (frame, roles) = match ks.frame {
                        Some(m) => {
                            let err = (m.transpose() * m - Matrix3::identity()).norm();
                            if err.is_nan() || err >= 1e-9 {
                                return Err(StiffnessError::NonOrthonormalFrame {
                                    index: i,
                                    error: err,
                                });
                            }
                            (m, [SpringRole::Oriented; 3])
                        }
                        None => {
                            let (t1, t2) = c.tangents();
                            (
                                Matrix3::from_columns(&[n, t1, t2]),
                                [SpringRole::Normal, SpringRole::Tangent, SpringRole::Tangent],
                            )
                        }
                    };
                    let k = [ks.normal, ks.tangential[0], ks.tangential[1]];
                    for (j, kj) in k.iter().enumerate() {
                        push(
                            frame.column(j).into_owned(),
                            *kj,
                            TipMotion::Stick,
                            roles[j],
                        )?;
                    }
                    if let ContactModel::SoftFinger { .. } = c.model {
                        let kt = ks.torsional;
                        if !(kt.is_finite() && kt > 0.0) {
                            return Err(StiffnessError::InvalidStiffness {
                                index: set.linear.len() + set.angular.len(),
                                stiffness: kt,
                            });
                        }
                        set.angular.push(AngularSpring {
                            axis: c.n,
                            p: c.p,
                            stiffness: kt,
                            compression: -f.torsion_O.dot(&n) / kt,
                            contact: Some(i),
                        });
                    }
                }
            }
        }
        Ok(set)
    }

    /// Exact potential `Σ ½ k σ²` under the finite displacement `t` about `q` (module docs):
    /// rotation `exp([δ]×)` about `q`, then translation `d`. `None` if a sliding tip left its
    /// geometry.
    pub fn exact_potential(&self, q: &Point3<f64>, t: &Twist) -> Option<f64> {
        let r = Rotation3::new(t.rotation);
        let mut u = 0.0;
        for s in &self.linear {
            let sigma = s.exact_compression(q, &r, &t.translation)?;
            u += 0.5 * s.stiffness * sigma * sigma;
        }
        for s in &self.angular {
            let sigma = s.exact_compression(&r);
            u += 0.5 * s.stiffness * sigma * sigma;
        }
        Some(u)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn contact(model: ContactModel) -> PointContact {
        PointContact::new(Point3::new(0.02, 0.0, 0.0), Vector3::x(), model).unwrap()
    }

    /// A contact force pushing on the object along −n with a tangential part where allowed.
    fn force(c: &PointContact, tangential: f64) -> ContactForce {
        let (t1, _) = c.tangents();
        let f = -c.n.into_inner() * 2.0 + t1 * tangential;
        ContactForce {
            local: [2.0, tangential, 0.0, 0.0],
            force_O: f,
            torsion_O: Vector3::zeros(),
            wrench_O: crate::screw::Wrench::from_force_at(f, &c.p),
            ratio: 0.0,
        }
    }

    #[test]
    fn springs_from_tip_and_direction_are_free_without_contact() {
        let s = LinearSpring::new(
            Point3::origin(),
            Vector3::z(),
            100.0,
            0.01,
            TipMotion::Stick,
        )
        .unwrap();
        assert_eq!((s.role, s.contact), (SpringRole::Free, None));
        let s = LinearSpring::planar(
            nalgebra::Vector2::new(0.01, 0.0),
            nalgebra::Vector2::x(),
            100.0,
            0.01,
            TipMotion::Slide,
        )
        .unwrap();
        assert_eq!((s.role, s.contact), (SpringRole::Free, None));
    }

    #[test]
    fn frictionless_contact_is_one_normal_spring() {
        let c = contact(ContactModel::Frictionless);
        let set = SpringSet::from_contacts(
            &[c],
            &[force(&c, 0.0)],
            &[ContactStiffness::isotropic(500.0, 0.0)],
        )
        .unwrap();
        let roles: Vec<_> = set.linear.iter().map(|s| (s.role, s.contact)).collect();
        assert_eq!(roles, [(SpringRole::Normal, Some(0))]);
        assert_eq!(set.linear[0].k_hat.into_inner(), c.n.into_inner());
    }

    #[test]
    fn fingers_in_the_contact_frame_are_normal_and_tangent() {
        let hard = contact(ContactModel::HardFinger { mu: 0.8 });
        let soft = contact(ContactModel::SoftFinger {
            mu: 0.8,
            mu_t: 0.01,
        });
        let cs = [hard, soft];
        let set = SpringSet::from_contacts(
            &cs,
            &[force(&hard, 0.3), force(&soft, 0.3)],
            &[ContactStiffness::isotropic(500.0, 0.05); 2],
        )
        .unwrap();
        let roles: Vec<_> = set.linear.iter().map(|s| (s.role, s.contact)).collect();
        let (n, t) = (SpringRole::Normal, SpringRole::Tangent);
        assert_eq!(
            roles,
            [0, 0, 0, 1, 1, 1]
                .map(Some)
                .iter()
                .zip([n, t, t, n, t, t])
                .map(|(c, r)| (r, *c))
                .collect::<Vec<_>>()
        );
        for s in &set.linear {
            let along = s.k_hat.dot(&cs[s.contact.unwrap()].n);
            match s.role {
                SpringRole::Normal => assert_eq!(along, 1.0, "{s:?}"),
                _ => assert!(along.abs() < 1e-15, "{s:?}"),
            }
        }
        assert_eq!(set.angular.len(), 1);
        assert_eq!(set.angular[0].contact, Some(1));
    }

    #[test]
    fn fingers_in_a_chosen_frame_are_oriented() {
        // A frame whose first axis is the normal is still a chosen frame: `Oriented`, not a
        // guess from the geometry.
        let c = contact(ContactModel::HardFinger { mu: 0.8 });
        let a: f64 = 0.3;
        let frame = Matrix3::new(
            1.0,
            0.0,
            0.0, //
            0.0,
            a.cos(),
            -a.sin(), //
            0.0,
            a.sin(),
            a.cos(),
        );
        let ks = ContactStiffness {
            frame: Some(frame),
            ..ContactStiffness::isotropic(500.0, 0.0)
        };
        let set = SpringSet::from_contacts(&[c], &[force(&c, 0.3)], &[ks]).unwrap();
        let roles: Vec<_> = set.linear.iter().map(|s| (s.role, s.contact)).collect();
        assert_eq!(roles, [(SpringRole::Oriented, Some(0)); 3]);
        // A frictionless contact ignores the frame: one normal spring.
        let c = contact(ContactModel::Frictionless);
        let set = SpringSet::from_contacts(&[c], &[force(&c, 0.0)], &[ks]).unwrap();
        assert_eq!(set.linear[0].role, SpringRole::Normal);
    }

    #[test]
    fn role_names_are_the_report_kinds() {
        let names = [
            SpringRole::Normal,
            SpringRole::Tangent,
            SpringRole::Oriented,
            SpringRole::Free,
        ]
        .map(SpringRole::name);
        assert_eq!(names, ["normal", "tangent", "oriented", "free"]);
    }
}
