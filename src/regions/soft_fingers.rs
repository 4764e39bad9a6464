//! Two soft-finger contacts on two faces of a polyhedron (thesis §2.4.2: Lemma 2.4, Thm. 2.4,
//! Fig. 2.15).

use clarabel::solver::SupportedConeT::{NonnegativeConeT, SecondOrderConeT};
use nalgebra::{Matrix3, Vector2, Vector3};

use super::conic::minimize;
use super::lp::maximize_last;
use super::{NoRegionReason, Outcome, RegionsError, friction_half_angle};
use crate::geometry::{Face, Polygon, Polyhedron};

/// A disk-shaped independent region on a planar face.
#[allow(non_snake_case)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DiskRegion {
    /// Face index.
    pub face: usize,
    /// Disk center, m, object frame.
    pub p_OC: Vector3<f64>,
    /// Disk center in the face frame ([`crate::geometry::FaceFrame`]), m.
    pub center_2d: Vector2<f64>,
    /// Radius, m.
    pub radius: f64,
    /// Outward unit normal of the face.
    pub normal: Vector3<f64>,
    /// In-plane unit axes of the face frame.
    pub axes: [Vector3<f64>; 2],
    /// Radius of the largest disk inscribed in the face, m (for relative sizes).
    pub face_inradius: f64,
}

impl DiskRegion {
    /// Radius relative to the face's inscribed disk.
    pub fn relative_radius(&self) -> f64 {
        self.radius / self.face_inradius
    }

    /// Point at polar coordinates `(ρ, θ)` of the disk, `ρ ∈ [0, 1]` a fraction of the radius.
    pub fn point_at(&self, rho: f64, theta: f64) -> Vector3<f64> {
        self.p_OC + self.radius * rho * (theta.cos() * self.axes[0] + theta.sin() * self.axes[1])
    }

    pub(crate) fn new(face_index: usize, face: &Face, c: Vector2<f64>, radius: f64) -> Self {
        let f = face.frame();
        Self {
            face: face_index,
            p_OC: f.to_3d(&c),
            center_2d: c,
            radius,
            normal: face.normal(),
            axes: [f.u, f.v],
            face_inradius: chebyshev_center(face.polygon()).1,
        }
    }
}

/// The largest inscribed disk of a convex polygon: center and radius (Chebyshev center, a
/// 3-variable LP solved exactly by boundary-case enumeration).
pub(crate) fn chebyshev_center(p: &Polygon) -> (Vector2<f64>, f64) {
    let mut g = Vec::with_capacity(p.len() + 1);
    let mut h = Vec::with_capacity(p.len() + 1);
    for e in p.edges() {
        g.push([e.normal.x, e.normal.y, 1.0]);
        h.push(e.normal.dot(&e.p_OA));
    }
    g.push([0.0, 0.0, -1.0]);
    h.push(0.0);
    match maximize_last(&g, &h, 1e-12 * p.scale()) {
        Some(x) => (Vector2::new(x[0], x[1]), x[2]),
        None => (p.centroid(), 0.0),
    }
}

/// The largest circular cone inside the counter-overlapping range `C₁ ∩ −C₂` of two friction
/// cones of half-angle `atan μ` on faces with outward normals `n1`, `n2` (thesis §2.4.2, the
/// "maximum cone inside C₁ ∩ −C₂"): axis the bisector of `−n₁` and `n₂`, half-angle
/// `atan μ − ψ/2` with `ψ = ∠(−n₁, n₂)`. `None` if the cones do not counter-overlap
/// (Lemma 2.4: ψ ≥ 2 atan μ) or `n₁ = n₂`.
pub fn counter_overlap_cone(
    n1: &Vector3<f64>,
    n2: &Vector3<f64>,
    mu: f64,
) -> Option<(Vector3<f64>, f64)> {
    let (u1, u2) = (-n1.normalize(), n2.normalize());
    let psi = u1.angle(&u2);
    let half = mu.atan() - 0.5 * psi;
    let axis = u1 + u2;
    (half > 0.0 && axis.norm() > 1e-12).then(|| (axis.normalize(), half))
}

/// Independent regions for two soft fingers (Thm. 2.4, Fig. 2.15).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SoftFingerRegions {
    /// The two faces.
    pub faces: [usize; 2],
    /// Coulomb friction coefficient.
    pub mu: f64,
    /// Angular margin kept inside each friction cone, rad.
    pub margin: f64,
    /// The largest circular cone inside the counter-overlapping range (axis, half-angle in rad),
    /// without the margin; see [`counter_overlap_cone`].
    pub cone: (Vector3<f64>, f64),
    /// Vertex of the two-sided cone: the midpoint of the disk centers, m.
    pub vertex: Vector3<f64>,
    /// The two disks.
    pub regions: [DiskRegion; 2],
    /// Common radius (the optimum of the disk program), m.
    pub min_radius: f64,
}

impl SoftFingerRegions {
    /// The grasp points (disk centers, §1.3).
    pub fn grasp_points(&self) -> [Vector3<f64>; 2] {
        [self.regions[0].p_OC, self.regions[1].p_OC]
    }
}

/// Independent disk regions of largest common radius for two soft fingers on faces
/// `faces[0]`, `faces[1]` of `poly` (thesis Thm. 2.4: force-closure iff the segment `P₁P₂`
/// points strictly into both friction cones).
///
/// Unlike the thesis' approximation by bounding disks and the maximal cone inside `C₁ ∩ −C₂`,
/// the disks here are inscribed in the actual polygonal faces, and the cone condition is exact:
/// every difference `P₂ − P₁` of points of disks `D(c₁, r)`, `D(c₂, r)` lies in the cone of
/// axis `w` and half-angle `θ` if `cos θ ‖(I − wwᵀ) d‖ + (κ₁ + κ₂) r ≤ sin θ (w·d)`,
/// `d = c₂ − c₁`, with the exact per-disk coefficients `κᵢ ≤ 1` of the sublinear cone gauge
/// (exact for faces perpendicular to `w`). Imposing it for both cones (`w = −n₁`, `w = n₂`,
/// `θ = atan μ − margin`; or `n₁`, `−n₂` for fingers spreading apart, which Thm. 2.4's "P₁P₂ or
/// P₂P₁" also allows and which needs faces in front of each other, as in a hole) with the face
/// inclusion constraints gives a 5-variable second-order cone program, solved with Clarabel.
///
/// Verdicts: `n₁ = n₂` → [`NoRegionReason::ParallelNormals`]; ψ ≥ 2θ →
/// [`NoRegionReason::FrictionTooSmall`] (Lemma 2.4); infeasible or zero radius →
/// [`NoRegionReason::NoIndependentRegions`].
pub fn soft_finger_regions(
    poly: &Polyhedron,
    faces: [usize; 2],
    mu: f64,
    margin: f64,
) -> Result<Outcome<SoftFingerRegions>, RegionsError> {
    let theta = friction_half_angle(mu, margin)?;
    let face = |i: usize| {
        poly.face(i).ok_or(RegionsError::BadIndex {
            field: "faces",
            index: i,
            count: poly.faces().len(),
        })
    };
    let (f1, f2) = (face(faces[0])?, face(faces[1])?);
    let (n1, n2) = (f1.normal(), f2.normal());
    let psi = (-n1).angle(&n2);
    if std::f64::consts::PI - psi < 1e-9 {
        return Ok(Outcome::NoRegions(NoRegionReason::ParallelNormals {
            first: faces[0],
            second: faces[1],
        }));
    }
    if psi >= 2.0 * theta {
        let needed = 0.5 * psi + margin;
        return Ok(Outcome::NoRegions(NoRegionReason::FrictionTooSmall {
            first: faces[0],
            second: faces[1],
            required_mu: if needed < std::f64::consts::FRAC_PI_2 {
                needed.tan()
            } else {
                f64::INFINITY
            },
            mu,
        }));
    }
    let Some((centers, r)) = pair_disks(f1, f2, theta, poly.size())? else {
        return Ok(Outcome::NoRegions(NoRegionReason::NoIndependentRegions));
    };
    let regions = [
        DiskRegion::new(faces[0], f1, centers[0], r),
        DiskRegion::new(faces[1], f2, centers[1], r),
    ];
    let cone = counter_overlap_cone(&n1, &n2, mu).unwrap_or((((-n1) + n2).normalize(), 0.0));
    Ok(Outcome::Regions(SoftFingerRegions {
        faces,
        mu,
        margin,
        cone,
        vertex: 0.5 * (regions[0].p_OC + regions[1].p_OC),
        regions,
        min_radius: r,
    }))
}

/// Coefficient `κ` of a disk in the cone condition: `max_e (cos θ ‖(I − wwᵀ)e‖ − sin θ w·e)` over
/// unit vectors `e` in the disk's plane (normal `m`). With `α = ∠(w, ±m)`: `cos(θ − α)` if
/// `α < θ`, else 1 (a ball's value). Exact, from maximizing the concave `cos θ √(1−t²) − sin θ t`
/// over `t = w·e ∈ [−sin α, sin α]`.
fn kappa(w: &Vector3<f64>, m: &Vector3<f64>, theta: f64) -> f64 {
    let alpha = w.dot(m).abs().min(1.0).acos();
    if alpha < theta {
        (theta - alpha).cos()
    } else {
        1.0
    }
}

/// The cone axes `(w₁, w₂)` of the two senses of Thm. 2.4 for faces with normals `n1`, `n2`:
/// squeeze (`P₂ − P₁` in the cones about `−n₁` and `n₂`) and spread (about `n₁` and `−n₂`,
/// fingers pushing apart, as inside a hole).
fn senses(n1: &Vector3<f64>, n2: &Vector3<f64>) -> [[Vector3<f64>; 2]; 2] {
    [[-n1, *n2], [*n1, -n2]]
}

/// Solution of the pair disk program: centers (face coordinates, m) and common radius (m), or
/// `None`.
pub(crate) type PairDisks = Option<([Vector2<f64>; 2], f64)>;

/// The disk program of [`soft_finger_regions`]: centers (face coordinates) and common radius,
/// `None` if infeasible or of zero radius, for the better of the two senses.
///
/// The condition on `D(c₁, r)`, `D(c₂, r)` for a cone `K = {x : cos θ ‖(I − wwᵀ)x‖ ≤ sin θ w·x}`:
/// `f(x) = cos θ ‖(I − wwᵀ)x‖ − sin θ w·x` is sublinear, so over `d + r e₂ − r e₁` it is at most
/// `f(d) + r (κ₁ + κ₂)` ([`kappa`], exact for each disk): the SOC constraint
/// `cos θ ‖(I − wwᵀ) d‖ + (κ₁ + κ₂) r ≤ sin θ w·d`, exact when the faces are perpendicular to `w`.
pub(crate) fn pair_disks(
    f1: &Face,
    f2: &Face,
    theta: f64,
    size: f64,
) -> Result<PairDisks, RegionsError> {
    let mut best: PairDisks = None;
    for (sense, axes) in senses(&f1.normal(), &f2.normal()).iter().enumerate() {
        if sense == 1 {
            // Spreading needs each face partly in front of the other's plane (never on a convex
            // polyhedron); skip the solve otherwise.
            let ahead = |a: &Face, b: &Face| {
                b.polygon()
                    .vertices()
                    .iter()
                    .any(|q| a.signed_distance(&b.frame().to_3d(q)) > 1e-9 * size)
            };
            if !(ahead(f1, f2) && ahead(f2, f1)) {
                continue;
            }
        }
        if let Some(x) = pair_disks_sense(f1, f2, axes, theta, size)?
            && best.is_none_or(|b| x.1 > b.1)
        {
            best = Some(x);
        }
    }
    Ok(best)
}

fn pair_disks_sense(
    f1: &Face,
    f2: &Face,
    axes: &[Vector3<f64>; 2],
    theta: f64,
    size: f64,
) -> Result<PairDisks, RegionsError> {
    let (fr1, fr2) = (f1.frame(), f2.frame());
    // x = (c1x, c1y, c2x, c2y, r); d = d0 + D x.
    let d0 = fr2.origin - fr1.origin;
    let dcol = [-fr1.u, -fr1.v, fr2.u, fr2.v, Vector3::zeros()];
    let mut rows: Vec<Vec<f64>> = Vec::new();
    let mut b: Vec<f64> = Vec::new();
    for (k, f) in [f1, f2].iter().enumerate() {
        for e in f.polygon().edges() {
            let mut row = vec![0.0; 5];
            row[2 * k] = e.normal.x;
            row[2 * k + 1] = e.normal.y;
            row[4] = 1.0;
            rows.push(row);
            b.push(e.normal.dot(&e.p_OA));
        }
    }
    rows.push(vec![0.0, 0.0, 0.0, 0.0, -1.0]);
    b.push(0.0);
    let n_lin = rows.len();
    let (s, c) = theta.sin_cos();
    for w in axes {
        let k = kappa(w, &f1.normal(), theta) + kappa(w, &f2.normal(), theta);
        let p = Matrix3::identity() - w * w.transpose();
        // s0 = (sinθ w·d − κ r)/cosθ  = b0 − A0 x
        let mut row = vec![0.0; 5];
        for (j, col) in dcol.iter().enumerate() {
            row[j] = -s * w.dot(col) / c;
        }
        row[4] += k / c;
        rows.push(row);
        b.push(s * w.dot(&d0) / c);
        let pd0 = p * d0;
        for i in 0..3 {
            let pr = p.row(i);
            rows.push(dcol.iter().map(|col| -(pr * col)[0]).collect());
            b.push(pd0[i]);
        }
    }
    let cones = [
        NonnegativeConeT(n_lin),
        SecondOrderConeT(4),
        SecondOrderConeT(4),
    ];
    // Scale the objective to the object so the solver's tolerances are relative.
    let q = [0.0, 0.0, 0.0, 0.0, -1.0 / size.max(f64::MIN_POSITIVE)];
    let Some(x) = minimize(&q, &rows, &b, &cones)? else {
        return Ok(None);
    };
    // Interior-point solutions sit within ~1e-8 of the boundary: shrink the radius by a
    // relative 1e-7 so the returned disks satisfy every constraint strictly.
    let r = x[4] * (1.0 - 1e-7) - 1e-12 * size;
    if r <= 1e-9 * size {
        return Ok(None);
    }
    Ok(Some((
        [Vector2::new(x[0], x[1]), Vector2::new(x[2], x[3])],
        r,
    )))
}

/// Whether disks of radius `r` at `p1` (face normal `n1`) and `p2` (face normal `n2`) satisfy
/// the two-sided-cone condition of [`pair_disks`] with cone half-angle `theta`, in either sense.
pub(crate) fn disks_counter_overlap(
    p1: &Vector3<f64>,
    n1: &Vector3<f64>,
    p2: &Vector3<f64>,
    n2: &Vector3<f64>,
    r: f64,
    theta: f64,
) -> bool {
    let d = p2 - p1;
    senses(n1, n2).iter().any(|axes| {
        axes.iter().all(|w| {
            let along = w.dot(&d);
            let perp = (d - w * along).norm();
            let k = kappa(w, n1, theta) + kappa(w, n2, theta);
            theta.cos() * perp + k * r < theta.sin() * along
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::ContactModel;
    use crate::geometry::primitives::{cuboid, regular_prism, regular_tetrahedron};
    use crate::regions::certify::certify_disks;

    #[test]
    fn box_opposite_faces_fig_2_15b() {
        // μ = 0.8 as in Fig. 2.15b: opposite faces of a box get large central disks.
        let b = cuboid(0.06, 0.04, 0.03).unwrap();
        let f = [b.face_by_name("+x").unwrap(), b.face_by_name("-x").unwrap()];
        let out = soft_finger_regions(&b, f, 0.8, 0.02).unwrap();
        let r = out.regions().unwrap_or_else(|| panic!("{out:?}"));
        // Parallel faces: the disks are only limited by the faces (inradius 0.015).
        assert!(
            (r.min_radius - 0.015).abs() < 1e-6,
            "radius {}",
            r.min_radius
        );
        assert!((r.regions[0].p_OC - Vector3::new(0.03, 0.0, 0.0)).norm() < 1e-6);
        let model = ContactModel::SoftFinger {
            mu: 0.8,
            mu_t: 0.001,
        };
        let cert = certify_disks(&r.regions, model, 10_000);
        assert!(cert.all_closure, "{cert:?}");
    }

    #[test]
    fn inclined_faces_are_certified() {
        // Fig. 2.15b-like: non-parallel faces of a hexagonal prism and a tetrahedron-adjacent
        // pair, μ = 0.8.
        let p = regular_prism(6, 0.04, 0.05).unwrap();
        let model = ContactModel::SoftFinger {
            mu: 0.8,
            mu_t: 0.001,
        };
        let mut certified = 0;
        for (a, b) in [("side0", "side3"), ("side0", "side2"), ("side1", "side3")] {
            let f = [p.face_by_name(a).unwrap(), p.face_by_name(b).unwrap()];
            let out = soft_finger_regions(&p, f, 0.8, 0.02).unwrap();
            let Outcome::Regions(r) = out else {
                panic!("{a}/{b}: {out:?}")
            };
            assert!(r.min_radius > 0.0 && r.regions[0].relative_radius() <= 1.0 + 1e-9);
            let cert = certify_disks(&r.regions, model, 10_000);
            assert!(cert.all_closure, "{a}/{b}: {cert:?}");
            eprintln!(
                "CERT soft {a}/{b}: {} samples, min margin {:.3e}, radii {:.3}/{:.3} of face inradius",
                cert.samples,
                cert.min_margin,
                r.regions[0].relative_radius(),
                r.regions[1].relative_radius()
            );
            // The certificate can fail: triple-size disks (same centers) are not independent.
            let big = r.regions.map(|mut d| {
                d.radius *= 3.0;
                d
            });
            let cert = certify_disks(&big, model, 2_000);
            assert!(
                !cert.all_closure,
                "{a}/{b}: enlarged disks passed: {cert:?}"
            );
            certified += 1;
        }
        assert_eq!(certified, 3);
        // Tetrahedron faces: ψ = angle between −n₁ and n₂ = 180° − 109.47° = 70.5°: need
        // μ > tan(35.26°) = 0.707.
        let t = regular_tetrahedron(0.1).unwrap();
        let out = soft_finger_regions(&t, [0, 1], 0.6, 0.0).unwrap();
        match out {
            Outcome::NoRegions(NoRegionReason::FrictionTooSmall { required_mu, .. }) => {
                assert!((required_mu - 0.5f64.sqrt()).abs() < 1e-9, "{required_mu}")
            }
            o => panic!("{o:?}"),
        }
        let out = soft_finger_regions(&t, [0, 1], 0.9, 0.02).unwrap();
        let r = out.regions().expect("μ = 0.9 > 0.707");
        let model = ContactModel::SoftFinger {
            mu: 0.9,
            mu_t: 0.001,
        };
        let cert = certify_disks(&r.regions, model, 10_000);
        assert!(cert.all_closure, "{cert:?}");
    }

    #[test]
    fn disk_program_matches_its_certificate_condition() {
        // The returned disks satisfy the ball-in-cone condition they were built from, and a
        // 2% larger radius at the same centers violates a constraint (optimality witness).
        let p = regular_prism(5, 0.04, 0.05).unwrap();
        let f = [
            p.face_by_name("side0").unwrap(),
            p.face_by_name("side2").unwrap(),
        ];
        let theta = 0.8f64.atan() - 0.02;
        let r = soft_finger_regions(&p, f, 0.8, 0.02).unwrap();
        let r = r.regions().unwrap();
        let [d1, d2] = r.regions;
        assert!(disks_counter_overlap(
            &d1.p_OC,
            &d1.normal,
            &d2.p_OC,
            &d2.normal,
            r.min_radius,
            theta
        ));
        let bigger = 1.02 * r.min_radius;
        let fits = |d: &DiskRegion| {
            let face = p.face(d.face).unwrap();
            face.polygon()
                .edges()
                .all(|e| e.normal.dot(&(d.center_2d - e.p_OA)) + bigger <= 0.0)
        };
        assert!(
            !(fits(&d1)
                && fits(&d2)
                && disks_counter_overlap(
                    &d1.p_OC, &d1.normal, &d2.p_OC, &d2.normal, bigger, theta
                )),
            "radius {} is not maximal at these centers",
            r.min_radius
        );
    }

    #[test]
    fn degenerate_face_pairs_give_reasons() {
        let b = cuboid(0.04, 0.04, 0.04).unwrap();
        let out = soft_finger_regions(&b, [0, 0], 0.8, 0.0).unwrap();
        assert!(
            matches!(
                out,
                Outcome::NoRegions(NoRegionReason::ParallelNormals { .. })
            ),
            "{out:?}"
        );
        let out = soft_finger_regions(&b, [0, 2], 0.8, 0.0).unwrap();
        assert!(
            matches!(
                out,
                Outcome::NoRegions(NoRegionReason::FrictionTooSmall { .. })
            ),
            "{out:?}"
        );
        assert!(matches!(
            soft_finger_regions(&b, [0, 9], 0.8, 0.0),
            Err(RegionsError::BadIndex { index: 9, .. })
        ));
        assert!(counter_overlap_cone(&Vector3::x(), &-Vector3::x(), 0.5).is_some());
        assert!(counter_overlap_cone(&Vector3::x(), &Vector3::y(), 0.5).is_none());
    }
}
