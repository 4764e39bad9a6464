//! Contact models and their wrench convexes (thesis §2.3.1, Fig. 2.4; §2.4.1, Fig. 2.13–2.14).
//!
//! # Frames and signs
//! A contact is given in the object frame O by its point `p` and the **outward** unit normal `n`
//! of the object there (the contact frame C has `z = n`, pointing at the finger). A finger can
//! only push: the normal force on the object is `−f_n·n` with `f_n ≥ 0`.
//!
//! Local force coordinates of a point contact are `c = (f_n, f_t1, f_t2[, τ_n])`: the force on the
//! object is `F = −f_n·n + f_t1·t₁ + f_t2·t₂` at `p`, plus for a soft finger a torsional moment
//! `τ_n·n`. The exact cones are
//! - frictionless: `f_t = 0`, `f_n ≥ 0`;
//! - hard finger (point contact with friction): `‖(f_t1, f_t2)‖ ≤ μ·f_n`;
//! - soft finger: hard finger plus `|τ_n| ≤ μ_t·f_n` (μ_t in metres: the torsional friction
//!   coefficient times the contact patch radius).
//!
//! Edge and face contacts are convex sums of point contacts at their vertices (thesis §2.3.1 c–d,
//! Fig. 2.14: "any force distribution along the segment of contact is equivalent to a unique force
//! at some point inside the segment").
//!
//! # Linearization
//! [`PointContact::linearized`] approximates the friction cone by an `m`-edge pyramid. With
//! [`Linearization::Inscribed`] the pyramid's edges lie on the exact cone (so it is a subset:
//! a closure verdict with inscribed cones is conservative); with [`Linearization::Circumscribed`]
//! the faces are tangent to the cone (edges at `μ / cos(π/m)`, a superset).

use crate::screw::{Wrench, Wrench2, cross2};
use nalgebra::{DMatrix, Point3, Unit, Vector2, Vector3};
use serde::{Deserialize, Serialize};

/// Tolerance on `|‖n‖ − 1|` for a normal to count as unit.
pub const UNIT_NORMAL_TOL: f64 = 1e-9;

/// Errors for malformed contact descriptions.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ContactError {
    /// A friction coefficient is negative or not finite.
    #[error("invalid friction coefficient `{field}` = {value} (must be finite and ≥ 0)")]
    InvalidFriction {
        /// Which coefficient (`mu`, `mu_t`).
        field: &'static str,
        /// The offending value.
        value: f64,
    },
    /// A normal is not of unit length.
    #[error("normal `{field}` has length {norm} (must be unit to within {UNIT_NORMAL_TOL:e})")]
    NonUnitNormal {
        /// Which normal.
        field: &'static str,
        /// Its length.
        norm: f64,
    },
    /// A coordinate is NaN or infinite.
    #[error("`{field}` is not finite")]
    NonFinite {
        /// Which field.
        field: &'static str,
    },
    /// An edge or face contact with coincident vertices or too few of them.
    #[error("degenerate {what}: {reason}")]
    Degenerate {
        /// Which kind of contact.
        what: &'static str,
        /// Why it is degenerate.
        reason: String,
    },
    /// A face or edge contact point is not in the contact plane.
    #[error("vertex {index} of the {what} is {distance:e} m off the contact plane")]
    OffPlane {
        /// Which kind of contact.
        what: &'static str,
        /// Index of the vertex.
        index: usize,
        /// Its distance from the plane through the first vertex.
        distance: f64,
    },
    /// A cone linearization needs at least 3 edges.
    #[error("a friction-cone linearization needs at least 3 edges, got {m}")]
    TooFewEdges {
        /// Requested number of edges.
        m: usize,
    },
}

fn check_mu(field: &'static str, value: f64) -> Result<(), ContactError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(ContactError::InvalidFriction { field, value })
    }
}

fn check_finite(field: &'static str, xs: &[f64]) -> Result<(), ContactError> {
    if xs.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(ContactError::NonFinite { field })
    }
}

fn check_unit(field: &'static str, norm: f64) -> Result<(), ContactError> {
    if !norm.is_finite() {
        return Err(ContactError::NonFinite { field });
    }
    if (norm - 1.0).abs() > UNIT_NORMAL_TOL {
        return Err(ContactError::NonUnitNormal { field, norm });
    }
    Ok(())
}

/// How a friction cone is replaced by a pyramid.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Linearization {
    /// Pyramid edges on the cone: a subset of the exact cone (conservative for closure).
    Inscribed,
    /// Pyramid faces tangent to the cone: a superset of the exact cone.
    Circumscribed,
}

// ---------------------------------------------------------------------------------------------
// 3D
// ---------------------------------------------------------------------------------------------

/// A spatial contact model (thesis §2.4.1, Fig. 2.13).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum ContactModel {
    /// Frictionless point contact: a pure normal force.
    Frictionless,
    /// Point contact with Coulomb friction μ.
    HardFinger {
        /// Coulomb friction coefficient μ (dimensionless, ≥ 0).
        mu: f64,
    },
    /// Hard finger plus a torsional moment about the normal, `|τ_n| ≤ μ_t·f_n`.
    SoftFinger {
        /// Coulomb friction coefficient μ (dimensionless, ≥ 0).
        mu: f64,
        /// Torsional friction coefficient μ_t, m (≥ 0).
        mu_t: f64,
    },
}

impl ContactModel {
    /// Validates the coefficients.
    pub fn validate(&self) -> Result<(), ContactError> {
        match *self {
            ContactModel::Frictionless => Ok(()),
            ContactModel::HardFinger { mu } => check_mu("mu", mu),
            ContactModel::SoftFinger { mu, mu_t } => {
                check_mu("mu", mu)?;
                check_mu("mu_t", mu_t)
            }
        }
    }

    /// The Coulomb coefficient (0 for frictionless).
    pub fn mu(&self) -> f64 {
        match *self {
            ContactModel::Frictionless => 0.0,
            ContactModel::HardFinger { mu } | ContactModel::SoftFinger { mu, .. } => mu,
        }
    }

    /// The torsional coefficient, m (0 unless soft finger).
    pub fn mu_t(&self) -> f64 {
        match *self {
            ContactModel::SoftFinger { mu_t, .. } => mu_t,
            _ => 0.0,
        }
    }

    /// Number of local force coordinates: 1 (frictionless), 3 (hard), 4 (soft).
    pub fn dof(&self) -> usize {
        match self {
            ContactModel::Frictionless => 1,
            ContactModel::HardFinger { .. } => 3,
            ContactModel::SoftFinger { .. } => 4,
        }
    }

    /// A short name: `frictionless`, `hard`, `soft`.
    pub fn name(&self) -> &'static str {
        match self {
            ContactModel::Frictionless => "frictionless",
            ContactModel::HardFinger { .. } => "hard",
            ContactModel::SoftFinger { .. } => "soft",
        }
    }
}

/// The deterministic orthonormal tangent basis `(t₁, t₂)` of a unit normal, with
/// `t₁ × t₂ = n`.
pub fn tangent_basis(n: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    // Cross with the coordinate axis least aligned with n.
    let a = n.abs();
    let e = if a.x <= a.y && a.x <= a.z {
        Vector3::x()
    } else if a.y <= a.z {
        Vector3::y()
    } else {
        Vector3::z()
    };
    let t1 = e.cross(n).normalize();
    let t2 = n.cross(&t1);
    (t1, t2)
}

/// A point contact on the object (thesis §2.4.1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PointContact {
    /// Contact point in O, m.
    pub p: Point3<f64>,
    /// Outward unit normal of the object at `p`, in O.
    pub n: Unit<Vector3<f64>>,
    /// Contact model and coefficients.
    pub model: ContactModel,
}

impl PointContact {
    /// A validated point contact.
    ///
    /// ```
    /// use graspbench::contact::{ContactModel, PointContact};
    /// use nalgebra::{Point3, Vector3};
    /// let c = PointContact::new(Point3::new(0.02, 0.0, 0.0), Vector3::x(),
    ///                           ContactModel::HardFinger { mu: 0.5 }).unwrap();
    /// assert_eq!(c.model.dof(), 3);
    /// assert!(PointContact::new(Point3::origin(), Vector3::x(),
    ///                           ContactModel::HardFinger { mu: -0.1 }).is_err());
    /// ```
    pub fn new(p: Point3<f64>, n: Vector3<f64>, model: ContactModel) -> Result<Self, ContactError> {
        check_finite("p", p.coords.as_slice())?;
        check_unit("n", n.norm())?;
        model.validate()?;
        Ok(Self {
            p,
            n: Unit::new_normalize(n),
            model,
        })
    }

    /// Tangent basis `(t₁, t₂)` of the contact frame (see [`tangent_basis`]).
    pub fn tangents(&self) -> (Vector3<f64>, Vector3<f64>) {
        tangent_basis(&self.n)
    }

    /// The 6×dof matrix mapping local force coordinates `(f_n, f_t1, f_t2[, τ_n])` to the wrench
    /// on the object about the origin of O (Eq. 2.3).
    pub fn wrench_matrix(&self) -> DMatrix<f64> {
        let (t1, t2) = self.tangents();
        let n = self.n.into_inner();
        let dirs = [-n, t1, t2];
        let k = self.model.dof();
        let mut g = DMatrix::zeros(6, k);
        for (j, d) in dirs.iter().take(k.min(3)).enumerate() {
            let w = Wrench::from_force_at(*d, &self.p).to_vector();
            g.column_mut(j).copy_from(&w);
        }
        if k == 4 {
            let w = Wrench::pure_moment(n).to_vector();
            g.column_mut(3).copy_from(&w);
        }
        g
    }

    /// The wrench on the object (about the origin of O) of local force coordinates `c`.
    pub fn wrench(&self, c: &[f64]) -> Wrench {
        let g = self.wrench_matrix();
        let mut w = nalgebra::Vector6::zeros();
        for (j, cj) in c.iter().enumerate().take(g.ncols()) {
            w += g.column(j) * *cj;
        }
        Wrench::from_vector(&w)
    }

    /// Whether local coordinates `c` are inside the exact cone, with slack `tol` (N).
    pub fn in_cone(&self, c: &[f64], tol: f64) -> bool {
        let fn_ = c[0];
        if fn_ < -tol {
            return false;
        }
        match self.model {
            ContactModel::Frictionless => true,
            ContactModel::HardFinger { mu } => c[1].hypot(c[2]) <= mu * fn_ + tol,
            ContactModel::SoftFinger { mu, mu_t } => {
                c[1].hypot(c[2]) <= mu * fn_ + tol && c[3].abs() <= mu_t * fn_ + tol
            }
        }
    }

    /// Generating wrenches (about the origin of O) of the `m`-edge linearized wrench convex.
    /// Each generator has unit normal force component. Frictionless: one generator; hard finger:
    /// `m`; soft finger: `2m` (each pyramid edge combined with `±μ_t` torsion — the product of the
    /// pyramid and the torsion interval is generated by the products of their vertices).
    pub fn linearized(&self, m: usize, kind: Linearization) -> Result<Vec<Wrench>, ContactError> {
        let n = self.n.into_inner();
        let mu = self.model.mu();
        if matches!(self.model, ContactModel::Frictionless) {
            return Ok(vec![Wrench::from_force_at(-n, &self.p)]);
        }
        if m < 3 {
            return Err(ContactError::TooFewEdges { m });
        }
        let scale = match kind {
            Linearization::Inscribed => 1.0,
            Linearization::Circumscribed => 1.0 / (std::f64::consts::PI / m as f64).cos(),
        };
        let (t1, t2) = self.tangents();
        let mut out = Vec::with_capacity(2 * m);
        for k in 0..m {
            let th = 2.0 * std::f64::consts::PI * k as f64 / m as f64;
            let f = -n + (t1 * th.cos() + t2 * th.sin()) * (mu * scale);
            let w = Wrench::from_force_at(f, &self.p);
            match self.model {
                ContactModel::SoftFinger { mu_t, .. } => {
                    out.push(w + Wrench::pure_moment(n * mu_t));
                    out.push(w + Wrench::pure_moment(-n * mu_t));
                }
                _ => out.push(w),
            }
        }
        Ok(out)
    }
}

/// A contact between a finger and the object: a point, or a convex sum over an edge or a face
/// (thesis §2.4.1, Fig. 2.14).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Contact {
    /// A point contact.
    Point(PointContact),
    /// A straight edge of contact: equivalent to point contacts at its two ends.
    Edge {
        /// The two end points, in O.
        ends: [PointContact; 2],
    },
    /// A planar face of contact: equivalent to point contacts at the vertices of its convex hull.
    Face {
        /// The vertex contacts, in O.
        vertices: Vec<PointContact>,
    },
}

impl Contact {
    /// An edge contact from `a` to `b` with outward normal `n` (perpendicular to the edge).
    pub fn edge(
        a: Point3<f64>,
        b: Point3<f64>,
        n: Vector3<f64>,
        model: ContactModel,
    ) -> Result<Self, ContactError> {
        let ca = PointContact::new(a, n, model)?;
        let cb = PointContact::new(b, n, model)?;
        let len = (b - a).norm();
        if len <= f64::EPSILON * (1.0 + a.coords.norm()) {
            return Err(ContactError::Degenerate {
                what: "edge contact",
                reason: "coincident end points".into(),
            });
        }
        let off = n.dot(&(b - a));
        if off.abs() > 1e-9 * len.max(1.0) {
            return Err(ContactError::OffPlane {
                what: "edge contact",
                index: 1,
                distance: off.abs(),
            });
        }
        Ok(Contact::Edge { ends: [ca, cb] })
    }

    /// A face contact over the convex polygon `vertices` with outward normal `n`.
    pub fn face(
        vertices: &[Point3<f64>],
        n: Vector3<f64>,
        model: ContactModel,
    ) -> Result<Self, ContactError> {
        if vertices.len() < 3 {
            return Err(ContactError::Degenerate {
                what: "face contact",
                reason: format!("{} vertices (need ≥ 3)", vertices.len()),
            });
        }
        let cs = vertices
            .iter()
            .map(|v| PointContact::new(*v, n, model))
            .collect::<Result<Vec<_>, _>>()?;
        let v0 = vertices[0];
        let scale = vertices.iter().map(|v| (v - v0).norm()).fold(0.0, f64::max);
        if scale <= 0.0 {
            return Err(ContactError::Degenerate {
                what: "face contact",
                reason: "all vertices coincide".into(),
            });
        }
        for (i, v) in vertices.iter().enumerate() {
            let d = n.dot(&(v - v0));
            if d.abs() > 1e-9 * scale.max(1.0) {
                return Err(ContactError::OffPlane {
                    what: "face contact",
                    index: i,
                    distance: d.abs(),
                });
            }
        }
        Ok(Contact::Face { vertices: cs })
    }

    /// The equivalent point contacts (one, the two ends, or the face vertices).
    pub fn points(&self) -> &[PointContact] {
        match self {
            Contact::Point(c) => std::slice::from_ref(c),
            Contact::Edge { ends } => ends,
            Contact::Face { vertices } => vertices,
        }
    }
}

// ---------------------------------------------------------------------------------------------
// 2D
// ---------------------------------------------------------------------------------------------

/// A planar contact model (thesis §2.3.1, Fig. 2.4 a–b).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum PlanarModel {
    /// Frictionless point: a pure normal force.
    Frictionless,
    /// Point with Coulomb friction μ.
    Friction {
        /// Coulomb friction coefficient μ (≥ 0).
        mu: f64,
    },
}

impl PlanarModel {
    /// Validates μ.
    pub fn validate(&self) -> Result<(), ContactError> {
        match *self {
            PlanarModel::Frictionless => Ok(()),
            PlanarModel::Friction { mu } => check_mu("mu", mu),
        }
    }

    /// The Coulomb coefficient (0 for frictionless).
    pub fn mu(&self) -> f64 {
        match *self {
            PlanarModel::Frictionless => 0.0,
            PlanarModel::Friction { mu } => mu,
        }
    }
}

/// The force directions (unit vectors, on the object) spanning a planar contact's friction cone
/// about the outward normal `n`: `[−n]` frictionless, or the two cone edges `−n ± μ·t` normalized,
/// ordered clockwise-then-counter-clockwise (`t = ẑ × n`).
fn planar_cone_edges(n: &Vector2<f64>, model: PlanarModel) -> Vec<Vector2<f64>> {
    let t = Vector2::new(-n.y, n.x);
    match model {
        PlanarModel::Frictionless => vec![-n],
        PlanarModel::Friction { mu } => {
            vec![(-n - t * mu).normalize(), (-n + t * mu).normalize()]
        }
    }
}

/// A planar contact (thesis §2.3.1, Fig. 2.4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum PlanarContact {
    /// Fig. 2.4 a–b: a point contact without or with friction.
    Point {
        /// Contact point, m.
        p: Vector2<f64>,
        /// Outward unit normal of the object.
        n: Unit<Vector2<f64>>,
        /// Model.
        model: PlanarModel,
    },
    /// Fig. 2.4 c–d: an edge contact, the convex sum of point contacts at both ends.
    Edge {
        /// End points, m.
        ends: [Vector2<f64>; 2],
        /// Outward unit normal of the object.
        n: Unit<Vector2<f64>>,
        /// Model.
        model: PlanarModel,
    },
    /// Fig. 2.4 e: a soft finger pressing on the outside of a corner: the convex sum of the edge
    /// contacts with friction on both sides, i.e. a point contact at the vertex with the wider
    /// cone spanning both edges' friction cones.
    SoftVertex {
        /// The vertex, m.
        p: Vector2<f64>,
        /// Outward unit normals of the two edges meeting at the vertex.
        normals: [Unit<Vector2<f64>>; 2],
        /// Coulomb friction coefficient μ (≥ 0).
        mu: f64,
    },
}

impl PlanarContact {
    /// A validated point contact.
    pub fn point(
        p: Vector2<f64>,
        n: Vector2<f64>,
        model: PlanarModel,
    ) -> Result<Self, ContactError> {
        check_finite("p", p.as_slice())?;
        check_unit("n", n.norm())?;
        model.validate()?;
        Ok(PlanarContact::Point {
            p,
            n: Unit::new_normalize(n),
            model,
        })
    }

    /// A validated edge contact from `a` to `b`; `n` must be perpendicular to the edge.
    pub fn edge(
        a: Vector2<f64>,
        b: Vector2<f64>,
        n: Vector2<f64>,
        model: PlanarModel,
    ) -> Result<Self, ContactError> {
        check_finite("a", a.as_slice())?;
        check_finite("b", b.as_slice())?;
        check_unit("n", n.norm())?;
        model.validate()?;
        let len = (b - a).norm();
        if len <= f64::EPSILON * (1.0 + a.norm()) {
            return Err(ContactError::Degenerate {
                what: "edge contact",
                reason: "coincident end points".into(),
            });
        }
        if n.dot(&(b - a)).abs() > 1e-9 * len.max(1.0) {
            return Err(ContactError::OffPlane {
                what: "edge contact",
                index: 1,
                distance: n.dot(&(b - a)).abs(),
            });
        }
        Ok(PlanarContact::Edge {
            ends: [a, b],
            n: Unit::new_normalize(n),
            model,
        })
    }

    /// A validated soft-finger contact at a convex vertex whose adjacent edges have outward
    /// normals `n1`, `n2`.
    pub fn soft_vertex(
        p: Vector2<f64>,
        n1: Vector2<f64>,
        n2: Vector2<f64>,
        mu: f64,
    ) -> Result<Self, ContactError> {
        check_finite("p", p.as_slice())?;
        check_unit("n1", n1.norm())?;
        check_unit("n2", n2.norm())?;
        check_mu("mu", mu)?;
        if cross2(&n1, &n2).abs() < 1e-12 && n1.dot(&n2) < 0.0 {
            return Err(ContactError::Degenerate {
                what: "soft vertex contact",
                reason: "the two edge normals are opposite".into(),
            });
        }
        Ok(PlanarContact::SoftVertex {
            p,
            normals: [Unit::new_normalize(n1), Unit::new_normalize(n2)],
            mu,
        })
    }

    /// Generating wrenches (unit-force generators, moments about the origin) of the contact's
    /// wrench convex (Fig. 2.4, second column).
    pub fn generators(&self) -> Vec<Wrench2> {
        match self {
            PlanarContact::Point { p, n, model } => planar_cone_edges(n, *model)
                .into_iter()
                .map(|f| Wrench2::from_force_at(f, p))
                .collect(),
            PlanarContact::Edge { ends, n, model } => ends
                .iter()
                .flat_map(|p| {
                    planar_cone_edges(n, *model)
                        .into_iter()
                        .map(move |f| Wrench2::from_force_at(f, p))
                })
                .collect(),
            PlanarContact::SoftVertex { p, normals, mu } => normals
                .iter()
                .flat_map(|n| planar_cone_edges(n, PlanarModel::Friction { mu: *mu }))
                .map(|f| Wrench2::from_force_at(f, p))
                .collect(),
        }
    }

    /// The contact points the generators act at (one or two).
    pub fn points(&self) -> Vec<Vector2<f64>> {
        match self {
            PlanarContact::Point { p, .. } | PlanarContact::SoftVertex { p, .. } => vec![*p],
            PlanarContact::Edge { ends, .. } => ends.to_vec(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn bad_input_is_rejected_with_the_field_named() {
        let p = Point3::origin();
        let e = PointContact::new(p, Vector3::x(), ContactModel::HardFinger { mu: -0.2 });
        assert!(matches!(
            e,
            Err(ContactError::InvalidFriction { field: "mu", .. })
        ));
        let e = PointContact::new(
            p,
            Vector3::x(),
            ContactModel::SoftFinger {
                mu: 0.2,
                mu_t: f64::NAN,
            },
        );
        assert!(matches!(
            e,
            Err(ContactError::InvalidFriction { field: "mu_t", .. })
        ));
        let e = PointContact::new(p, Vector3::new(1.0, 1.0, 0.0), ContactModel::Frictionless);
        assert!(matches!(
            e,
            Err(ContactError::NonUnitNormal { field: "n", .. })
        ));
        let e = PointContact::new(
            Point3::new(f64::NAN, 0.0, 0.0),
            Vector3::x(),
            ContactModel::Frictionless,
        );
        assert!(matches!(e, Err(ContactError::NonFinite { field: "p" })));
        let e = PlanarContact::point(
            Vector2::zeros(),
            Vector2::new(0.0, 2.0),
            PlanarModel::Frictionless,
        );
        assert!(e.is_err());
        let c = PointContact::new(p, Vector3::z(), ContactModel::HardFinger { mu: 0.3 }).unwrap();
        assert!(matches!(
            c.linearized(2, Linearization::Inscribed),
            Err(ContactError::TooFewEdges { m: 2 })
        ));
    }

    #[test]
    fn tangent_basis_is_right_handed_orthonormal() {
        for n in [
            Vector3::x(),
            -Vector3::y(),
            Vector3::z(),
            Vector3::new(0.3, -0.4, 0.5).normalize(),
        ] {
            let (t1, t2) = tangent_basis(&n);
            assert_relative_eq!(t1.norm(), 1.0, epsilon = 1e-15);
            assert_relative_eq!(t2.norm(), 1.0, epsilon = 1e-15);
            assert!(t1.dot(&n).abs() < 1e-15 && t2.dot(&n).abs() < 1e-15);
            assert_relative_eq!(t1.cross(&t2), n, epsilon = 1e-15);
        }
    }

    #[test]
    fn linearized_generators_lie_on_or_outside_the_exact_cone() {
        let mu = 0.4;
        let c = PointContact::new(
            Point3::new(0.1, 0.2, 0.3),
            Vector3::new(0.0, 0.6, 0.8),
            ContactModel::HardFinger { mu },
        )
        .unwrap();
        let n = c.n.into_inner();
        for (kind, ratio) in [
            (Linearization::Inscribed, 1.0),
            (
                Linearization::Circumscribed,
                1.0 / (std::f64::consts::PI / 6.0).cos(),
            ),
        ] {
            let gens = c.linearized(6, kind).unwrap();
            assert_eq!(gens.len(), 6);
            for w in gens {
                let fnorm = -w.force.dot(&n);
                let ft = (w.force + n * fnorm).norm();
                assert_relative_eq!(fnorm, 1.0, epsilon = 1e-12);
                assert_relative_eq!(ft, mu * ratio, epsilon = 1e-12);
                // Pure force through p: moment = p × f.
                assert_relative_eq!(w.moment, c.p.coords.cross(&w.force), epsilon = 1e-15);
            }
        }
    }

    #[test]
    fn wrench_matrix_matches_definition() {
        let c = PointContact::new(
            Point3::new(0.1, -0.2, 0.3),
            Vector3::y(),
            ContactModel::SoftFinger {
                mu: 0.5,
                mu_t: 0.01,
            },
        )
        .unwrap();
        let w = c.wrench(&[2.0, 0.3, -0.1, 0.004]);
        let (t1, t2) = c.tangents();
        let f = -Vector3::y() * 2.0 + t1 * 0.3 - t2 * 0.1;
        assert_relative_eq!(w.force, f, epsilon = 1e-15);
        assert_relative_eq!(
            w.moment,
            c.p.coords.cross(&f) + Vector3::y() * 0.004,
            epsilon = 1e-15
        );
        assert!(c.in_cone(&[2.0, 0.3, -0.1, 0.004], 0.0));
        assert!(!c.in_cone(&[2.0, 0.3, -0.1, 0.03], 0.0));
        assert!(!c.in_cone(&[2.0, 1.0, 0.1, 0.0], 0.0));
    }

    #[test]
    fn planar_contacts_generate_fig_2_4_convexes() {
        let fr = PlanarContact::point(
            Vector2::new(0.0, 1.0),
            Vector2::y(),
            PlanarModel::Frictionless,
        )
        .unwrap();
        let g = fr.generators();
        assert_eq!(g.len(), 1);
        assert_relative_eq!(g[0].force, -Vector2::y());
        let mu = 0.5;
        let f = PlanarContact::point(
            Vector2::new(0.0, 1.0),
            Vector2::y(),
            PlanarModel::Friction { mu },
        )
        .unwrap();
        let g = f.generators();
        assert_eq!(g.len(), 2);
        for w in &g {
            // Half-angle atan(μ) from −n.
            assert_relative_eq!((-w.force.y).acos(), mu.atan(), epsilon = 1e-12);
        }
        let e = PlanarContact::edge(
            Vector2::new(-1.0, 1.0),
            Vector2::new(1.0, 1.0),
            Vector2::y(),
            PlanarModel::Friction { mu },
        )
        .unwrap();
        assert_eq!(e.generators().len(), 4);
        let v =
            PlanarContact::soft_vertex(Vector2::zeros(), Vector2::x(), Vector2::y(), 0.1).unwrap();
        assert_eq!(v.generators().len(), 4);
        assert!(
            PlanarContact::edge(
                Vector2::zeros(),
                Vector2::new(1.0, 0.1),
                Vector2::y(),
                PlanarModel::Frictionless
            )
            .is_err()
        );
    }

    #[test]
    fn face_contact_checks_planarity() {
        let v = [
            Point3::new(0.0, 0.0, 0.0),
            Point3::new(1.0, 0.0, 0.0),
            Point3::new(0.0, 1.0, 0.0),
        ];
        let f = Contact::face(&v, Vector3::z(), ContactModel::Frictionless).unwrap();
        assert_eq!(f.points().len(), 3);
        let bad = [v[0], v[1], Point3::new(0.0, 1.0, 0.1)];
        assert!(matches!(
            Contact::face(&bad, Vector3::z(), ContactModel::Frictionless),
            Err(ContactError::OffPlane { index: 2, .. })
        ));
    }
}
