//! Where the fingers slip to (thesis §4.2.2, Eq. 4.4, Fig. 4.3–4.4, Cor. 4.2): the stick cone of
//! a finger about its bias position ([`SlipModel::stick_cone`],
//! [`SlipModel::planar_stick_cone`]), where it cuts the face ([`SlipModel::stick_region`]), and
//! the scale of the compressions that keeps every slipping finger inside its region of the face
//! ([`SlipModel::compression_scale`]).

use super::{ContactSprings, FingerKind, SlipError, SlipModel, maximize_on_circle};
use nalgebra::{Matrix2, Matrix3, Point3, SymmetricEigen, Unit, Vector2, Vector3};
use serde::{Deserialize, Serialize};

/// A region of the face around a contact, to keep a slipping finger in (Cor. 4.2).
#[allow(non_snake_case)]
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum FaceRegion {
    /// The disk of this radius (m) about the contact point (planar fingers: the segment of this
    /// half-length along the edge).
    Disk {
        /// Radius, m (> 0).
        radius: f64,
    },
    /// A convex polygon on the face plane containing the contact point, vertices in O in
    /// either order (planar fingers: the polygon's extent along the edge is used).
    Polygon {
        /// Vertices in O, m.
        vertices_O: Vec<Point3<f64>>,
    },
}

/// Where a slipping finger sticks again on its face (Fig. 4.3–4.4).
#[allow(non_snake_case)]
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum StickRegion {
    /// The stick cone cuts the face in an ellipse `{c + a ω₁ + b ω₂ : ω₁² + ω₂² ≤ 1}`.
    Ellipse {
        /// Centre, in O, m.
        center_O: Point3<f64>,
        /// The two (conjugate) semi-axis vectors in the face plane, in O, m.
        axes_O: [Vector3<f64>; 2],
    },
    /// The stick set on the face is unbounded (the cone is too wide for the face).
    Unbounded,
}

impl StickRegion {
    /// Support `max_{y ∈ region} g·(y − p)` for a direction `g` in the face plane.
    fn support(&self, p: &Point3<f64>, g: &Vector3<f64>) -> f64 {
        match self {
            StickRegion::Ellipse { center_O, axes_O } => {
                g.dot(&(center_O - p)) + g.dot(&axes_O[0]).hypot(g.dot(&axes_O[1]))
            }
            StickRegion::Unbounded => f64::INFINITY,
        }
    }
}

/// One finger's answer to Cor. 4.2.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FingerCompression {
    /// Index of the contact.
    pub contact: usize,
    /// Largest compression scale keeping the finger's stick region inside its face region
    /// (`None`: unbounded stick region, no scale does).
    pub max_scale: Option<f64>,
    /// Farthest the finger can slide from the contact point at scale 1 (the farthest point of
    /// its stick region), m; distances scale linearly with the compression scale.
    pub slide_distance: f64,
}

/// Result of [`SlipModel::compression_scale`] (Cor. 4.2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CompressionScale {
    /// The largest scale on every compression `σ₀` (stiffnesses kept) for which every finger that
    /// was given a region sticks inside it after slipping; `None` if some finger's stick region
    /// is unbounded.
    pub scale: Option<f64>,
    /// The finger that sets it.
    pub critical_contact: Option<usize>,
    /// Per finger given a region.
    pub fingers: Vec<FingerCompression>,
}

/// The stick cone of a sticking finger in 3D (Fig. 4.3, Eq. 4.4): the tip positions `y` for
/// which the force `K_F (p_b − y)` on the object lies in the friction cone at the contact.
#[allow(non_snake_case)]
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StickCone {
    /// Apex: the bias position `p_b`, in O, m.
    pub apex_O: Point3<f64>,
    /// Outward normal of the face, in O.
    pub normal_O: Unit<Vector3<f64>>,
    /// Finger stiffness `K_F`, in O, N/m.
    pub stiffness_O: Matrix3<f64>,
    /// Coulomb coefficient.
    pub mu: f64,
    /// When `K_F n ∥ n`: the half-angles of the (elliptic) cone along its two principal tangent
    /// directions, `tan ψ*_j = μ k_n / k_tj` (Fig. 4.3: the cone of angle `2ψ*`), with those
    /// directions; `None` otherwise.
    pub half_angles: Option<[(f64, Vector3<f64>); 2]>,
}

impl StickCone {
    /// Whether the finger sticks with its tip at `y` (in O): `w = K_F (y − p_b)` has
    /// `‖w − (w·n) n‖ ≤ μ w·n`.
    pub fn contains(&self, y: &Point3<f64>) -> bool {
        let w = self.stiffness_O * (y - self.apex_O);
        let n = self.normal_O.into_inner();
        let wn = w.dot(&n);
        wn >= 0.0 && (w - n * wn).norm() <= self.mu * wn
    }
}

/// The stick cone of a planar sticking finger (Fig. 4.3): a planar wedge with apex at the bias
/// position.
#[allow(non_snake_case)]
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlanarStickCone {
    /// Apex (bias position), in O (z = 0), m.
    pub apex_O: Point3<f64>,
    /// The two edge directions (unit, in the xy-plane), `K⁻¹(n ∓ μ t)` normalized,
    /// `t = ẑ × n`, `K` the in-plane 2×2 finger stiffness.
    pub edges_O: [Vector3<f64>; 2],
    /// Half the angle between the edges, rad (`atan(μ k_n / k_t)` for springs along n and t).
    pub half_angle: f64,
    /// In-plane stiffness `[[nᵀKn, nᵀKt], [tᵀKn, tᵀKt]]` on `(n, t)` coordinates, N/m.
    pub stiffness_nt: Matrix2<f64>,
    /// Outward normal (in-plane), in O.
    pub normal_O: Vector3<f64>,
    /// Coulomb coefficient.
    pub mu: f64,
}

impl PlanarStickCone {
    /// Whether the finger sticks with its tip at `y` (in O, z ignored).
    pub fn contains(&self, y: &Point3<f64>) -> bool {
        let n = self.normal_O;
        let t = Vector3::z().cross(&n);
        let v = y - self.apex_O;
        let w = self.stiffness_nt * Vector2::new(v.dot(&n), v.dot(&t));
        w.x >= 0.0 && w.y.abs() <= self.mu * w.x
    }
}

impl SlipModel {
    /// Where a sticking finger that slips sticks again on its (undisplaced) face, at compression
    /// scale 1 (Fig. 4.3–4.4): the face cuts the stick cone `{y : K_F (y − p_b) ∈ C_μ}` in a
    /// conic. In tangent coordinates `ξ` (`y = p + T ξ`), with `A = TᵀK_F T`, `b = TᵀK_F n` and
    /// `z = A ξ − T ᵀF₀`, the stick condition reads `‖z‖ ≤ α + γ·z`, `α = μ (f_n₀ + bᵀA⁻¹TᵀF₀)`,
    /// `γ = μ A⁻¹ b`: an ellipse with a focus at `z = 0`, eccentricity `‖γ‖`, semi-axes
    /// `α/(1 − ‖γ‖²)` along `γ` and `α/√(1 − ‖γ‖²)` (unbounded if `‖γ‖ ≥ 1`). For springs along
    /// `(n, t₁, t₂)` it is the ellipse of semi-axes `μ k_n σ_n / k_tj` about the foot of the bias
    /// position. Planar fingers use a decoupled out-of-plane stiffness; only their in-plane
    /// extent is meaningful. O(1).
    pub fn stick_region(&self, contact: usize) -> Result<StickRegion, SlipError> {
        let i = self.finger_index(contact)?;
        let f = &self.fingers[i];
        if f.kind != FingerKind::Stick {
            return Err(SlipError::NotSticking { contact });
        }
        let k = f.completed_stiffness();
        check_spd(contact, &k)?;
        let n = f.n_O.into_inner();
        let (t1, t2) = f.tangents();
        let tm = nalgebra::Matrix3x2::from_columns(&[t1, t2]);
        let a = tm.transpose() * k * tm;
        let b = tm.transpose() * k * n;
        let f0t = tm.transpose() * f.force_O;
        let a_inv = a.try_inverse().ok_or(SlipError::SingularFingerStiffness {
            contact,
            min_eigenvalue: 0.0,
        })?;
        let beta = a_inv * b;
        let alpha = f.mu * (f.normal_force() + beta.dot(&f0t));
        let gamma = beta * f.mu;
        let e = gamma.norm();
        if alpha <= 0.0 || e >= 1.0 {
            return Ok(StickRegion::Unbounded);
        }
        let one = 1.0 - e * e;
        let (z0, ez) = if e > 0.0 {
            let g = gamma / e;
            let major = alpha / one;
            let minor = alpha / one.sqrt();
            let gg = g * g.transpose();
            (
                g * (e * major),
                gg * major + (Matrix2::identity() - gg) * minor,
            )
        } else {
            (Vector2::zeros(), Matrix2::identity() * alpha)
        };
        let xi0 = a_inv * (z0 + f0t);
        let m = a_inv * ez;
        Ok(StickRegion::Ellipse {
            center_O: f.p_O + tm * xi0,
            axes_O: [tm * m.column(0), tm * m.column(1)],
        })
    }

    /// Cor. 4.2: the largest scale of every compression `σ₀` (stiffnesses kept; the bias
    /// positions move along `K_F⁻¹F₀`, "constrained by the equilibrium grasp condition, and so can
    /// only be scaled") for which each finger given a region sticks inside it after slipping.
    /// The stick region scales about the contact point by the compression scale (it is
    /// homogeneous in `(ξ, σ₀)`), so per region half-plane `g·ξ ≤ d`: `s ≤ d / h(g)`, `h` the
    /// support of the unit-scale stick region ([`SlipModel::stick_region`]); a disk needs the
    /// farthest point of the region (a 1-D maximization of the support over directions).
    /// Assumes, as the thesis does, object displacements small against the compressions. O(n).
    /// `regions[i]` is for the `i`-th finger of [`SlipModel::fingers`]; `None` skips it.
    pub fn compression_scale(
        &self,
        regions: &[Option<FaceRegion>],
    ) -> Result<CompressionScale, SlipError> {
        if regions.len() != self.fingers.len() {
            return Err(SlipError::DimensionMismatch {
                what: "regions",
                expected: self.fingers.len(),
                got: regions.len(),
            });
        }
        let mut out = CompressionScale {
            scale: Some(f64::INFINITY),
            critical_contact: None,
            fingers: Vec::new(),
        };
        for (f, region) in self.fingers.iter().zip(regions) {
            let Some(region) = region else { continue };
            let sr = self.stick_region(f.contact)?;
            let (t1, t2) = f.tangents();
            // Support of the stick region in an in-face direction at angle φ from t₁.
            let support = |g: &Vector3<f64>| sr.support(&f.p_O, g);
            let farthest = if f.planar {
                support(&t1).max(support(&-t1))
            } else {
                maximize_on_circle(|p| support(&(t1 * p.cos() + t2 * p.sin()))).1
            };
            let half_planes = face_half_planes(f, region, &t1, &t2)?;
            let mut s_max = f64::INFINITY;
            match region {
                FaceRegion::Disk { radius } => {
                    s_max = radius / farthest;
                }
                FaceRegion::Polygon { .. } => {
                    for (g, d) in &half_planes {
                        let h = support(g);
                        if h > 0.0 {
                            s_max = s_max.min(d / h);
                        }
                    }
                }
            }
            let bounded = matches!(sr, StickRegion::Ellipse { .. });
            let fc = FingerCompression {
                contact: f.contact,
                max_scale: bounded.then_some(s_max),
                slide_distance: farthest,
            };
            match (out.scale, fc.max_scale) {
                (Some(s), Some(m)) if m < s => {
                    out.scale = Some(m);
                    out.critical_contact = Some(f.contact);
                }
                (_, None) => {
                    out.scale = None;
                    out.critical_contact = Some(f.contact);
                }
                _ => {}
            }
            out.fingers.push(fc);
        }
        if out.scale == Some(f64::INFINITY) {
            out.scale = None;
        }
        Ok(out)
    }

    /// The 3D stick cone of a sticking finger (Fig. 4.3, Eq. 4.4: `f = K (p₀ − p)`): apex at the
    /// bias position `p_b = p + K_F⁻¹ F₀`, `{y : K_F (y − p_b) ∈ C_μ}` (the image of the friction
    /// cone under `K_F⁻¹`). Errors if `K_F` is singular (e.g. a planar finger with two springs:
    /// use [`SlipModel::planar_stick_cone`]).
    pub fn stick_cone(&self, contact: usize) -> Result<StickCone, SlipError> {
        let i = self.finger_index(contact)?;
        let f = &self.fingers[i];
        if f.kind != FingerKind::Stick {
            return Err(SlipError::NotSticking { contact });
        }
        check_spd(contact, &f.stiffness_O)?;
        let apex = f
            .bias_position()
            .ok_or(SlipError::SingularFingerStiffness {
                contact,
                min_eigenvalue: 0.0,
            })?;
        let n = f.n_O.into_inner();
        let k = f.stiffness_O;
        let kn = k * n;
        let c = n.dot(&kn);
        let half_angles = ((kn - n * c).norm() <= 1e-12 * k.norm()).then(|| {
            let (t1, t2) = crate::contact::tangent_basis(&n);
            let tm = nalgebra::Matrix3x2::from_columns(&[t1, t2]);
            let a = tm.transpose() * k * tm;
            let eig = SymmetricEigen::new(a);
            let dir = |j: usize| tm * eig.eigenvectors.column(j);
            [
                ((f.mu * c / eig.eigenvalues[0]).atan(), dir(0)),
                ((f.mu * c / eig.eigenvalues[1]).atan(), dir(1)),
            ]
        });
        Ok(StickCone {
            apex_O: apex,
            normal_O: f.n_O,
            stiffness_O: k,
            mu: f.mu,
            half_angles,
        })
    }

    /// The planar stick cone (Fig. 4.3): apex at the bias position, edges `K⁻¹(n ∓ μ t)` of the
    /// in-plane stiffness `K` on `(n, t)`, `t = ẑ × n`; for springs along `n` and `t` the cone
    /// has angle `2ψ*`, `tan ψ* = μ k_n / k_t`.
    pub fn planar_stick_cone(&self, contact: usize) -> Result<PlanarStickCone, SlipError> {
        let i = self.finger_index(contact)?;
        let f = &self.fingers[i];
        if f.kind != FingerKind::Stick {
            return Err(SlipError::NotSticking { contact });
        }
        if !f.in_plane() {
            return Err(SlipError::NotPlanar { contact });
        }
        let n = f.n_O.into_inner();
        let t = Vector3::z().cross(&n);
        let k = f.stiffness_O;
        let knt = Matrix2::new(
            n.dot(&(k * n)),
            n.dot(&(k * t)),
            t.dot(&(k * n)),
            t.dot(&(k * t)),
        );
        let inv = knt
            .try_inverse()
            .filter(|_| knt.determinant() > 0.0 && knt[(0, 0)] > 0.0)
            .ok_or(SlipError::SingularFingerStiffness {
                contact,
                min_eigenvalue: SymmetricEigen::new(knt).eigenvalues.min(),
            })?;
        let f0 = Vector2::new(f.force_O.dot(&n), f.force_O.dot(&t));
        let off = inv * f0;
        let apex = f.p_O + n * off.x + t * off.y;
        let edge = |sign: f64| {
            let v = inv * Vector2::new(1.0, sign * f.mu);
            (n * v.x + t * v.y).normalize()
        };
        let edges = [edge(-1.0), edge(1.0)];
        Ok(PlanarStickCone {
            apex_O: apex,
            edges_O: edges,
            half_angle: 0.5 * edges[0].dot(&edges[1]).clamp(-1.0, 1.0).acos(),
            stiffness_nt: knt,
            normal_O: n,
            mu: f.mu,
        })
    }
}

fn check_spd(contact: usize, k: &Matrix3<f64>) -> Result<(), SlipError> {
    let ev = SymmetricEigen::new(*k).eigenvalues;
    let (lo, hi) = (ev.min(), ev.max());
    if lo.is_nan() || lo <= 1e-12 * hi {
        return Err(SlipError::SingularFingerStiffness {
            contact,
            min_eigenvalue: lo,
        });
    }
    Ok(())
}

/// Half-planes `g·ξ ≤ d` (g a unit in-face direction in O, `ξ = y − p`) of a face region.
fn face_half_planes(
    f: &ContactSprings,
    region: &FaceRegion,
    t1: &Vector3<f64>,
    t2: &Vector3<f64>,
) -> Result<Vec<(Vector3<f64>, f64)>, SlipError> {
    let bad = |reason: String| SlipError::InvalidRegion {
        contact: f.contact,
        reason,
    };
    match region {
        FaceRegion::Disk { radius } => {
            if !(radius.is_finite() && *radius > 0.0) {
                return Err(bad(format!("radius {radius} m must be finite and > 0")));
            }
            Ok(Vec::new())
        }
        FaceRegion::Polygon { vertices_O } => {
            let n = f.n_O.into_inner();
            let scale = 1.0 + f.p_O.coords.norm();
            for (k, v) in vertices_O.iter().enumerate() {
                if !v.coords.iter().all(|c| c.is_finite()) {
                    return Err(SlipError::NonFinite {
                        field: "vertices_O",
                    });
                }
                let off = n.dot(&(v - f.p_O));
                if off.abs() > 1e-9 * scale {
                    return Err(bad(format!("vertex {k} is {off:e} m off the face plane")));
                }
            }
            // Planar fingers: the polygon's extent along the edge.
            if f.planar {
                let (lo, hi) =
                    vertices_O
                        .iter()
                        .fold((f64::INFINITY, f64::NEG_INFINITY), |b, v| {
                            let x = t1.dot(&(v - f.p_O));
                            (b.0.min(x), b.1.max(x))
                        });
                if !(lo < 0.0 && hi > 0.0) {
                    return Err(bad("the contact point is not inside the region".into()));
                }
                return Ok(vec![(*t1, hi), (-t1, -lo)]);
            }
            let m = vertices_O.len();
            if m < 3 {
                return Err(bad(format!("a polygon needs ≥ 3 vertices, got {m}")));
            }
            let to2 = |v: &Point3<f64>| Vector2::new(t1.dot(&(v - f.p_O)), t2.dot(&(v - f.p_O)));
            let pts: Vec<Vector2<f64>> = vertices_O.iter().map(to2).collect();
            let area: f64 = (0..m)
                .map(|k| crate::screw::cross2(&pts[k], &pts[(k + 1) % m]))
                .sum();
            if area.abs() <= 0.0 {
                return Err(bad("degenerate polygon".into()));
            }
            let orient = area.signum();
            let mut out = Vec::with_capacity(m);
            for k in 0..m {
                let (a, b) = (pts[k], pts[(k + 1) % m]);
                let e = b - a;
                let len = e.norm();
                if len == 0.0 {
                    return Err(bad(format!("vertices {k} and {} coincide", (k + 1) % m)));
                }
                // Outward normal of a CCW polygon is (e_y, −e_x).
                let g2 = Vector2::new(e.y, -e.x) * (orient / len);
                let d = g2.dot(&a);
                if d <= 0.0 {
                    return Err(bad(format!(
                        "the contact point is not strictly inside (edge {k}, distance {d:e} m)"
                    )));
                }
                // Convexity: every vertex on the inner side of every edge.
                if pts.iter().any(|p| g2.dot(p) > d + 1e-12 * scale) {
                    return Err(bad(format!("polygon is not convex at edge {k}")));
                }
                out.push((t1 * g2.x + t2 * g2.y, d));
            }
            Ok(out)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::{ContactModel, PointContact};
    use crate::slip::fixtures::{force, planar_finger};
    use crate::stiffness::{ContactStiffness, SpringSet};
    use nalgebra::Rotation3;
    use proptest::prelude::*;

    #[test]
    fn planar_stick_cone_half_angle_and_membership() {
        let (sn, st, mu, kn, kt) = (2e-3, 0.3e-3, 0.5, 900.0, 300.0);
        let p = Vector2::new(0.02, 0.0);
        let (c, s) = planar_finger(p, Vector2::x(), (kn, kt), (sn, st), mu);
        let m = SlipModel::new(&c, &s, Point3::origin()).unwrap();
        let cone = m.planar_stick_cone(0).unwrap();
        let want = (mu * kn / kt).atan();
        assert!(
            (cone.half_angle - want).abs() < 1e-12,
            "ψ* = {} vs atan(μ k_n/k_t) = {want}",
            cone.half_angle
        );
        // Apex: the tip position with both springs relaxed, p − σ_n n − σ_t t.
        let apex = Point3::new(p.x - sn, p.y - st, 0.0);
        assert!((cone.apex_O - apex).norm() < 1e-15, "{:?}", cone.apex_O);
        // Membership = the force of Eq. 4.4 in the friction cone, on a grid of tips.
        for i in -20..=20 {
            for j in -20..=20 {
                let y = apex + Vector3::new(i as f64 * 2e-4, j as f64 * 2e-4, 0.0);
                let v = y - apex;
                let f_n = kn * v.x; // −F·n with F = K (p_b − y)
                let f_t = kt * v.y;
                if (f_t.abs() - mu * f_n).abs() < 1e-9 || f_n.abs() < 1e-9 {
                    continue; // on the boundary: rounding decides
                }
                let direct = f_n >= 0.0 && f_t.abs() <= mu * f_n;
                assert_eq!(cone.contains(&y), direct, "tip {y:?}");
            }
        }
        // A 2-spring finger has no 3D stick cone.
        assert!(matches!(
            m.stick_cone(0),
            Err(SlipError::SingularFingerStiffness { .. })
        ));
    }

    #[test]
    fn stick_region_aligned_closed_form_and_disk_scale() {
        // Springs along (n, t1, t2) with k_n, k_t: the stick region on the face is the disk of
        // radius μ k_n σ_n / k_t about the foot of the bias position, p − (σ_t1 t1 + σ_t2 t2).
        let hard = ContactModel::HardFinger { mu: 0.4 };
        let c = [PointContact::new(Point3::new(0.0, 0.0, 0.02), Vector3::z(), hard).unwrap()];
        let (t1, t2) = c[0].tangents();
        let fvec = -Vector3::z() * 2.0 + t1 * 0.3 - t2 * 0.2;
        let ks = ContactStiffness {
            normal: 1000.0,
            tangential: [400.0, 400.0],
            torsional: 0.0,
            frame: None,
        };
        let springs = SpringSet::from_contacts(&c, &[force(fvec, &c[0].p)], &[ks]).unwrap();
        let m = SlipModel::new(&c, &springs, Point3::origin()).unwrap();
        let (sn, s1, s2) = (2.0 / 1000.0, -0.3 / 400.0, 0.2 / 400.0);
        let center = c[0].p - (t1 * s1 + t2 * s2);
        let rho = 0.4 * 1000.0 * sn / 400.0;
        let StickRegion::Ellipse { center_O, axes_O } = m.stick_region(0).unwrap() else {
            panic!("bounded")
        };
        assert!(
            (center_O - center).norm() < 1e-15,
            "{center_O:?} vs {center:?}"
        );
        let semi = nalgebra::Matrix3x2::from_columns(&axes_O)
            .svd(false, false)
            .singular_values;
        assert!(
            (semi[0] - rho).abs() < 1e-15 && (semi[1] - rho).abs() < 1e-15,
            "{semi:?} vs {rho}"
        );
        let cone = m.stick_cone(0).unwrap();
        let [(h1, _), (h2, _)] = cone.half_angles.unwrap();
        let want = (0.4f64 * 1000.0 / 400.0).atan();
        assert!(
            (h1 - want).abs() < 1e-12 && (h2 - want).abs() < 1e-12,
            "{h1} {h2} vs {want}"
        );
        // Disk of radius r: s = r / (|centre − p| + ρ).
        let r = 3e-3;
        let res = m
            .compression_scale(&[Some(FaceRegion::Disk { radius: r })])
            .unwrap();
        let want = r / ((center - c[0].p).norm() + rho);
        let got = res.scale.unwrap();
        assert!((got - want).abs() < 1e-9 * want, "{got} vs {want}");
    }

    fn rot(a: f64, b: f64, c: f64) -> Matrix3<f64> {
        *Rotation3::from_euler_angles(a, b, c).matrix()
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

        /// The face section of the stick cone (the closed-form ellipse) agrees with a direct
        /// test of the force on a grid of tip positions, for anisotropic springs in a rotated
        /// frame.
        #[test]
        fn stick_region_matches_cone_membership(
            a in -0.4..0.4f64, b in -0.4..0.4f64, g in -3.0..3.0f64,
            kn in 300.0..2000.0f64, k1 in 200.0..2000.0f64, k2 in 200.0..2000.0f64,
            ft1 in -0.3..0.3f64, ft2 in -0.3..0.3f64, mu in 0.3..1.0f64,
        ) {
            let hard = ContactModel::HardFinger { mu };
            let c = [PointContact::new(Point3::new(0.01, 0.0, 0.02), Vector3::z(), hard).unwrap()];
            let (t1, t2) = c[0].tangents();
            let fvec = -Vector3::z() * 1.0 + t1 * ft1 * mu + t2 * ft2 * mu;
            let ks = ContactStiffness { normal: kn, tangential: [k1, k2], torsional: 0.0, frame: Some(rot(a, b, g)) };
            let springs = SpringSet::from_contacts(&c, &[force(fvec, &c[0].p)], &[ks]).unwrap();
            let m = SlipModel::new(&c, &springs, Point3::origin()).unwrap();
            let cone = m.stick_cone(0).unwrap();
            let region = m.stick_region(0).unwrap();
            let StickRegion::Ellipse { center_O, axes_O } = region else { return Ok(()) };
            let mm = nalgebra::Matrix2::new(axes_O[0].dot(&t1), axes_O[1].dot(&t1), axes_O[0].dot(&t2), axes_O[1].dot(&t2));
            let inv = mm.try_inverse().unwrap();
            let ext = axes_O[0].norm().max(axes_O[1].norm()) + (center_O - c[0].p).norm();
            for i in -12..=12 {
                for j in -12..=12 {
                    let y = c[0].p + (t1 * i as f64 + t2 * j as f64) * (ext / 10.0);
                    let w = inv * Vector2::new((y - center_O).dot(&t1), (y - center_O).dot(&t2));
                    let in_ellipse = w.norm();
                    if (in_ellipse - 1.0).abs() < 1e-6 { continue; }
                    prop_assert_eq!(in_ellipse < 1.0, cone.contains(&y), "tip {:?}, |ω| = {}", y, in_ellipse);
                }
            }
        }
    }

    #[test]
    fn compression_scale_polygon_touches_the_boundary() {
        let hard = ContactModel::HardFinger { mu: 0.5 };
        let c = [PointContact::new(Point3::new(0.0, 0.0, 0.02), Vector3::z(), hard).unwrap()];
        let (t1, t2) = c[0].tangents();
        let fvec = -Vector3::z() * 2.0 + t1 * 0.4;
        let ks = ContactStiffness {
            normal: 1000.0,
            tangential: [300.0, 600.0],
            torsional: 0.0,
            frame: Some(rot(0.1, -0.2, 0.7)),
        };
        let springs = SpringSet::from_contacts(&c, &[force(fvec, &c[0].p)], &[ks]).unwrap();
        let m = SlipModel::new(&c, &springs, Point3::origin()).unwrap();
        let poly: Vec<Point3<f64>> = [(-4.0, -3.0), (5.0, -2.0), (6.0, 4.0), (-3.0, 5.0)]
            .iter()
            .map(|(u, v)| c[0].p + (t1 * *u + t2 * *v) * 1e-3)
            .collect();
        let res = m
            .compression_scale(&[Some(FaceRegion::Polygon {
                vertices_O: poly.clone(),
            })])
            .unwrap();
        let s = res.scale.unwrap();
        // Brute force: at scale s the boundary of the scaled stick region stays in the polygon
        // and touches it; at 1.01 s it leaves.
        let StickRegion::Ellipse { center_O, axes_O } = m.stick_region(0).unwrap() else {
            panic!()
        };
        let inside = |y: &Point3<f64>| {
            let to2 = |v: &Point3<f64>| Vector2::new(t1.dot(&(v - c[0].p)), t2.dot(&(v - c[0].p)));
            let p = to2(y);
            (0..4).all(|k| {
                let (a, b) = (to2(&poly[k]), to2(&poly[(k + 1) % 4]));
                crate::screw::cross2(&(b - a), &(p - a)) >= -1e-15
            })
        };
        let boundary = |sc: f64| {
            (0..2000).map(move |k| {
                let ph = k as f64 * std::f64::consts::TAU / 2000.0;
                c[0].p + ((center_O - c[0].p) + axes_O[0] * ph.cos() + axes_O[1] * ph.sin()) * sc
            })
        };
        assert!(
            boundary(s * (1.0 - 1e-9)).all(|y| inside(&y)),
            "region leaves the polygon at {s}"
        );
        assert!(
            !boundary(s * 1.01).all(|y| inside(&y)),
            "region stays inside at 1.01·{s}"
        );
        // Scaling the compressions scales the stick region: compare with a model at scale s.
        let mut s2 = springs.clone();
        for l in &mut s2.linear {
            l.compression *= s;
        }
        let m2 = SlipModel::new(&c, &s2, Point3::origin()).unwrap();
        let StickRegion::Ellipse { center_O: c2, .. } = m2.stick_region(0).unwrap() else {
            panic!()
        };
        assert!(((c2 - c[0].p) - (center_O - c[0].p) * s).norm() < 1e-15);
    }
}
