//! Stiffness matrices of a spring set: `Ks = S·diag(k)·Sᵀ` (Eq. 3.8, 3.30), the
//! position-dependent `Kp` (2D Eq. 3.12, A.30–A.31; 3D Eq. 3.31–3.35), the curvature term `Kc`
//! (Eq. 4.5–4.6), reference and frame changes, the length-normalized `K̃` and its
//! eigen-decomposition as equivalent springs (eigen-screws, §3.3.3).

use super::StiffnessError;
use super::spring::{ArcShape, SpringSet, TipMotion};
use crate::screw::{Twist, skew};
use nalgebra::{DMatrix, Matrix3, Matrix6, Point3, Rotation3, SymmetricEigen, Unit, Vector3};
use serde::{Deserialize, Serialize};

/// Relative threshold below which an eigenvalue of `K̃` is reported as zero (`docs/architecture.md`, Normalization).
pub const ZERO_EIGENVALUE_REL: f64 = 1e-6;

/// The stiffness of a grasp about a reference point, acting on `x = (d, δ)` with `W = −K x`.
#[allow(non_snake_case)]
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GraspStiffness {
    /// Reference point (the point whose displacement is `d`, about which moments are taken), in O.
    pub reference_O: Point3<f64>,
    /// `Ks = S diag(k) Sᵀ` (Eq. 3.30).
    pub ks: Matrix6<f64>,
    /// Position-dependent term of the tips on flat faces, `∓ Σ fᵢ[(rᵢ·k̂ᵢ) I − sym(rᵢ k̂ᵢᵀ)]`
    /// in the rotational block (− stick, + slide; Eq. 3.31–3.35, A.31), `rᵢ = pᵢ − q`.
    pub kp: Matrix6<f64>,
    /// Curvature term of the tips sliding on arcs (Eq. 4.6; replaces `Kp` for those springs).
    pub kc: Matrix6<f64>,
    /// `K = Ks + Kp + Kc`.
    pub k: Matrix6<f64>,
}

/// Stability of the grasp from the eigenvalues of `K̃` (Thm. 3.2: stable iff positive definite).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Stability {
    /// All eigenvalues strictly positive.
    Stable,
    /// No negative eigenvalue but some are zero (unresisted motions).
    Marginal {
        /// Number of zero eigenvalues.
        zero_modes: usize,
    },
    /// Some eigenvalue is negative.
    Unstable {
        /// Number of negative eigenvalues.
        negative_modes: usize,
    },
}

/// One equivalent spring of the grasp (an eigenvector of `K̃`, §3.3.3 "six independent
/// springs"), read as a screw.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EigenScrew {
    /// Eigenvalue of `K̃`, N/m (zeroed by [`ZERO_EIGENVALUE_REL`]).
    pub stiffness: f64,
    /// The displacement of the eigenvector, de-normalized: `x = T v` (`d` in m, `δ` in rad)
    /// for the unit eigenvector `v` of `K̃`, as a twist about the reference point.
    pub displacement: Twist,
    /// Pitch `δ·d/|δ|²`, m/rad; `None` for a pure translation.
    pub pitch: Option<f64>,
    /// Point of the screw axis closest to the reference point, in O; `None` for a pure
    /// translation.
    pub axis_point: Option<Point3<f64>>,
    /// Unit direction of the axis (of `δ`, or of `d` for a pure translation).
    pub axis: Unit<Vector3<f64>>,
}

/// Eigen-decomposition of the length-normalized stiffness `K̃ = T K T`,
/// `T = diag(1,1,1,1/L,1/L,1/L)` (`docs/architecture.md`, Normalization).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StiffnessEigen {
    /// Object size `L` used for the normalization, m.
    pub size: f64,
    /// `K̃`, N/m.
    pub normalized: Matrix6<f64>,
    /// Eigenvalues ascending, N/m; `|λ| < 1e-6 λ_max` reported as 0.
    pub values: [f64; 6],
    /// Equivalent springs, in the order of `values`.
    pub screws: Vec<EigenScrew>,
    /// Stable iff positive definite.
    pub stability: Stability,
}

/// Rotational-block term `(r·k̂) I − sym(r k̂ᵀ)`.
pub(super) fn position_term(r: &Vector3<f64>, k: &Vector3<f64>) -> Matrix3<f64> {
    let o = r * k.transpose();
    Matrix3::identity() * r.dot(k) - (o + o.transpose()) * 0.5
}

fn set_rot_block(m: &mut Matrix6<f64>, b: &Matrix3<f64>) {
    let mut v = m.fixed_view_mut::<3, 3>(3, 3);
    v += b;
}

impl SpringSet {
    /// The 6×n configuration matrix `S` about `q` (Eq. 3.28, 3.30): columns are the spatial
    /// vectors of the linear springs `(k̂, (p − q) × k̂)` then of the angular springs `(0, k̂)`.
    pub fn configuration_matrix(&self, q: &Point3<f64>) -> DMatrix<f64> {
        let mut s = DMatrix::zeros(6, self.len());
        for (j, l) in self.linear.iter().enumerate() {
            s.column_mut(j).copy_from(&l.spatial_vector(q));
        }
        let nl = self.linear.len();
        for (j, a) in self.angular.iter().enumerate() {
            s.column_mut(nl + j).copy_from(&a.spatial_vector());
        }
        s
    }

    /// `K = Ks + Kp + Kc` about the reference point `q` (Eq. 3.29–3.35, 4.6).
    ///
    /// Equal to the Hessian of the exact potential ([`SpringSet::exact_potential`]) at zero
    /// displacement for sticking tips and angular springs, always; for sliding tips on flat faces
    /// when the sliding springs' forces balance (`Σ fᵢ k̂ᵢ = 0` over them — otherwise the exact
    /// Hessian has extra `[Σ f k̂]×` cross terms that the thesis' formula omits); for arcs always.
    /// O(n).
    pub fn stiffness(&self, q: &Point3<f64>) -> Result<GraspStiffness, StiffnessError> {
        self.validate()?;
        if !q.coords.iter().all(|v| v.is_finite()) {
            return Err(StiffnessError::NonFinite {
                what: "reference point",
                index: 0,
            });
        }
        let mut ks = Matrix6::zeros();
        let mut kp = Matrix6::zeros();
        let mut kc = Matrix6::zeros();
        for l in &self.linear {
            let s = l.spatial_vector(q);
            ks += s * s.transpose() * l.stiffness;
            let f = l.preload();
            let k = l.k_hat.into_inner();
            match l.motion {
                TipMotion::Stick => set_rot_block(&mut kp, &(-position_term(&(l.p - q), &k) * f)),
                TipMotion::Slide => set_rot_block(&mut kp, &(position_term(&(l.p - q), &k) * f)),
                TipMotion::Arc { radius, shape } => {
                    let c = l.arc_center().map(|c| c - q).unwrap_or_default();
                    set_rot_block(&mut kc, &(-position_term(&c, &k) * f));
                    // ± (f/r) Pᵀ (I − k̂k̂ᵀ) P with P = [I, −[c]×] (displacement of the centre).
                    let mut p = nalgebra::Matrix3x6::zeros();
                    p.fixed_view_mut::<3, 3>(0, 0)
                        .copy_from(&Matrix3::identity());
                    p.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-skew(&c)));
                    let proj = Matrix3::identity() - k * k.transpose();
                    let sign = match shape {
                        ArcShape::Concave => 1.0,
                        ArcShape::Convex => -1.0,
                    };
                    kc += p.transpose() * proj * p * (sign * f / radius);
                }
            }
        }
        for a in &self.angular {
            let s = a.spatial_vector();
            ks += s * s.transpose() * a.stiffness;
        }
        Ok(GraspStiffness {
            reference_O: *q,
            ks,
            kp,
            kc,
            k: ks + kp + kc,
        })
    }
}

/// `K` about a new reference point: `K_to = Aᵀ K_from A` with `x_from = A x_to`,
/// `A = [[I, [r]×], [0, I]]`, `r = to − from` (the displacement of `from` is
/// `d_to + δ × (from − to)`). Exact for the Hessian when the net wrench is zero (at
/// equilibrium); otherwise the Hessian also changes by a gradient term.
pub fn change_reference(k: &Matrix6<f64>, from: &Point3<f64>, to: &Point3<f64>) -> Matrix6<f64> {
    let r = to - from;
    let mut a = Matrix6::identity();
    a.fixed_view_mut::<3, 3>(0, 3).copy_from(&skew(&r));
    a.transpose() * k * a
}

/// `K` expressed in another frame: `rot` maps coordinates of the current frame to the new one
/// (same reference point): `K' = B K Bᵀ`, `B = diag(R, R)`.
pub fn change_frame(k: &Matrix6<f64>, rot: &Rotation3<f64>) -> Matrix6<f64> {
    let mut b = Matrix6::zeros();
    b.fixed_view_mut::<3, 3>(0, 0).copy_from(rot.matrix());
    b.fixed_view_mut::<3, 3>(3, 3).copy_from(rot.matrix());
    b * k * b.transpose()
}

/// `K̃ = T K T`, `T = diag(1,1,1,1/L,1/L,1/L)`: all entries in N/m (`docs/architecture.md`, Normalization).
pub fn normalize(k: &Matrix6<f64>, size: f64) -> Result<Matrix6<f64>, StiffnessError> {
    if !(size.is_finite() && size > 0.0) {
        return Err(StiffnessError::InvalidSize { size });
    }
    let mut t = Matrix6::identity();
    for i in 3..6 {
        t[(i, i)] = 1.0 / size;
    }
    Ok(t * k * t)
}

/// Eigenvalues of the length-normalized symmetric part `K̃ = T·sym(K)·T` (`docs/architecture.md`,
/// [`normalize`]) restricted to the coordinates `axes` (all six for a spatial grasp,
/// `[0, 1, 5]` = `(d_x, d_y, δ_z)` for a planar one, as [`planar_block`]), ascending, with
/// `|λ| < ZERO_EIGENVALUE_REL·max|λ|` reported as exactly 0 ([`ZERO_EIGENVALUE_REL`]). The
/// rule by which predicted and measured stiffnesses are compared (the harness's pass/fail).
/// `K` is symmetrized before the normalization, so a measured, slightly asymmetric `K` is
/// compared by its symmetric part; for an exactly symmetric `K` and all six axes the values are
/// those of [`eigen`]. O(n³) in `n = axes.len()`.
///
/// # Panics
/// If an entry of `axes` is not below 6.
pub fn normalized_eigenvalues(
    k: &Matrix6<f64>,
    size: f64,
    axes: &[usize],
) -> Result<Vec<f64>, StiffnessError> {
    let kn = normalize(&((k + k.transpose()) * 0.5), size)?;
    let sub = DMatrix::from_fn(axes.len(), axes.len(), |r, c| kn[(axes[r], axes[c])]);
    Ok(sorted_eigen(&sub).0)
}

/// Symmetric eigen-decomposition with ascending eigenvalues (columns of the returned matrix
/// are the unit eigenvectors); `|λ| < ZERO_EIGENVALUE_REL·max|λ|` is set to exactly 0
/// (`docs/architecture.md`, Normalization).
pub(crate) fn sorted_eigen(m: &DMatrix<f64>) -> (Vec<f64>, DMatrix<f64>) {
    let sym = (m + m.transpose()) * 0.5;
    let n = sym.nrows();
    let e = SymmetricEigen::new(sym);
    let mut idx: Vec<usize> = (0..n).collect();
    idx.sort_by(|&a, &b| e.eigenvalues[a].total_cmp(&e.eigenvalues[b]));
    let lmax = e.eigenvalues.iter().fold(0.0f64, |a, &b| a.max(b.abs()));
    let mut vals = Vec::with_capacity(n);
    let mut vecs = DMatrix::zeros(n, n);
    for (j, &i) in idx.iter().enumerate() {
        let l = e.eigenvalues[i];
        vals.push(if l.abs() < ZERO_EIGENVALUE_REL * lmax {
            0.0
        } else {
            l
        });
        vecs.set_column(j, &e.eigenvectors.column(i));
    }
    (vals, vecs)
}

pub(crate) fn stability_of(values: &[f64]) -> Stability {
    let neg = values.iter().filter(|&&v| v < 0.0).count();
    let zero = values.iter().filter(|&&v| v == 0.0).count();
    if neg > 0 {
        Stability::Unstable {
            negative_modes: neg,
        }
    } else if zero > 0 {
        Stability::Marginal { zero_modes: zero }
    } else {
        Stability::Stable
    }
}

/// Eigen-decomposition of `K̃` for a 6×6 stiffness about `reference`, object size `size`.
pub fn eigen(
    k: &Matrix6<f64>,
    reference: &Point3<f64>,
    size: f64,
) -> Result<StiffnessEigen, StiffnessError> {
    let kn = normalize(k, size)?;
    if !kn.iter().all(|v| v.is_finite()) {
        return Err(StiffnessError::NonFinite {
            what: "stiffness matrix",
            index: 0,
        });
    }
    let (vals, vecs) = sorted_eigen(&DMatrix::from_column_slice(6, 6, kn.as_slice()));
    let values: [f64; 6] = std::array::from_fn(|i| vals[i]);
    let screws = (0..6)
        .map(|j| {
            let v = vecs.column(j);
            let d = Vector3::new(v[0], v[1], v[2]);
            let delta = Vector3::new(v[3], v[4], v[5]) / size;
            let displacement = Twist::new(delta, d);
            let dn2 = delta.norm_squared();
            // A rotation part below 1e-9 of the (normalized) vector counts as a translation.
            if dn2 * size * size > 1e-18 {
                let axis_point = reference + delta.cross(&d) / dn2;
                EigenScrew {
                    stiffness: values[j],
                    displacement,
                    pitch: Some(delta.dot(&d) / dn2),
                    axis_point: Some(axis_point),
                    axis: Unit::new_normalize(delta),
                }
            } else {
                EigenScrew {
                    stiffness: values[j],
                    displacement,
                    pitch: None,
                    axis_point: None,
                    axis: Unit::new_normalize(d),
                }
            }
        })
        .collect();
    Ok(StiffnessEigen {
        size,
        normalized: kn,
        values,
        screws,
        stability: stability_of(&values),
    })
}

impl GraspStiffness {
    /// `K̃ = T K T` (`docs/architecture.md`, Normalization).
    pub fn normalized(&self, size: f64) -> Result<Matrix6<f64>, StiffnessError> {
        normalize(&self.k, size)
    }

    /// Eigen-decomposition of `K̃` as equivalent springs, and stability (Thm. 3.2).
    pub fn eigen(&self, size: f64) -> Result<StiffnessEigen, StiffnessError> {
        eigen(&self.k, &self.reference_O, size)
    }

    /// The same stiffness about another reference point (every term by [`change_reference`];
    /// exact at equilibrium).
    pub fn about(&self, to: &Point3<f64>) -> Self {
        let f = |m: &Matrix6<f64>| change_reference(m, &self.reference_O, to);
        Self {
            reference_O: *to,
            ks: f(&self.ks),
            kp: f(&self.kp),
            kc: f(&self.kc),
            k: f(&self.k),
        }
    }

    /// Expressed in another frame (`rot` maps current coordinates to new ones; the reference
    /// point is mapped too).
    pub fn rotated(&self, rot: &Rotation3<f64>) -> Self {
        let f = |m: &Matrix6<f64>| change_frame(m, rot);
        Self {
            reference_O: rot * self.reference_O,
            ks: f(&self.ks),
            kp: f(&self.kp),
            kc: f(&self.kc),
            k: f(&self.k),
        }
    }

    /// The planar 3×3 stiffness on `(d_x, d_y, δ_z)` (Eq. 3.8; rows/cols 0, 1, 5).
    pub fn planar(&self) -> PlanarStiffness {
        PlanarStiffness {
            reference: nalgebra::Vector2::new(self.reference_O.x, self.reference_O.y),
            ks: planar_block(&self.ks),
            kp: planar_block(&self.kp),
            kc: planar_block(&self.kc),
            k: planar_block(&self.k),
        }
    }
}

/// Rows/columns `(d_x, d_y, δ_z)` of a 6×6 stiffness.
pub fn planar_block(m: &Matrix6<f64>) -> Matrix3<f64> {
    const I: [usize; 3] = [0, 1, 5];
    Matrix3::from_fn(|r, c| m[(I[r], I[c])])
}

/// Planar grasp stiffness on `x = (d_x, d_y, δ_z)` (Eq. 3.6–3.8, 3.12, 4.6).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlanarStiffness {
    /// Reference point, m.
    pub reference: nalgebra::Vector2<f64>,
    /// `Ks` (Eq. 3.8).
    pub ks: Matrix3<f64>,
    /// `Kp = ∓ Σ f (p·k̂)` in the δ_z slot (Eq. 3.12, A.31).
    pub kp: Matrix3<f64>,
    /// `Kc` (Eq. 4.6).
    pub kc: Matrix3<f64>,
    /// `K`.
    pub k: Matrix3<f64>,
}

/// Eigen-decomposition of a planar `K̃ = T K T`, `T = diag(1, 1, 1/L)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlanarEigen {
    /// Eigenvalues ascending, N/m (zero rule applied).
    pub values: [f64; 3],
    /// Unit eigenvectors of `K̃` as columns.
    pub vectors: Matrix3<f64>,
    /// Stable iff positive definite.
    pub stability: Stability,
}

impl PlanarStiffness {
    /// Eigenvalues of `K̃` and stability.
    pub fn eigen(&self, size: f64) -> Result<PlanarEigen, StiffnessError> {
        if !(size.is_finite() && size > 0.0) {
            return Err(StiffnessError::InvalidSize { size });
        }
        let t = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 1.0 / size));
        let kt = t * self.k * t;
        let (vals, vecs) = sorted_eigen(&DMatrix::from_column_slice(3, 3, kt.as_slice()));
        let values: [f64; 3] = std::array::from_fn(|i| vals[i]);
        let vectors = Matrix3::from_fn(|r, c| vecs[(r, c)]);
        Ok(PlanarEigen {
            values,
            vectors,
            stability: stability_of(&values),
        })
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::stiffness::spring::{AngularSpring, LinearSpring};
    use nalgebra::{Matrix6, Vector2, Vector6};
    use proptest::prelude::*;

    /// Object size used to normalize comparisons (rotational entries / L²).
    const L: f64 = 0.1;

    /// Central-difference Hessian of the exact potential about `q`, with one Richardson step
    /// (error O(h⁴)). `x = (d, δ)`; steps `h` (m) and `h / L` (rad).
    pub(crate) fn fd_hessian(set: &SpringSet, q: &Point3<f64>, h: f64) -> Matrix6<f64> {
        let u = |x: &Vector6<f64>| {
            set.exact_potential(q, &Twist::from_displacement(x))
                .expect("small displacement keeps the tips on their geometry")
        };
        let step = |h: f64| {
            let hs: [f64; 6] = [h, h, h, h / L, h / L, h / L];
            let mut m = Matrix6::zeros();
            for i in 0..6 {
                for j in i..6 {
                    let e = |si: f64, sj: f64| {
                        let mut x = Vector6::zeros();
                        x[i] += si * hs[i];
                        x[j] += sj * hs[j];
                        u(&x)
                    };
                    let v = (e(1.0, 1.0) - e(1.0, -1.0) - e(-1.0, 1.0) + e(-1.0, -1.0))
                        / (4.0 * hs[i] * hs[j]);
                    m[(i, j)] = v;
                    m[(j, i)] = v;
                }
            }
            m
        };
        (step(h / 2.0) * 4.0 - step(h)) / 3.0
    }

    /// max |T(A − B)T| / max |T B T|.
    pub(crate) fn rel_err(a: &Matrix6<f64>, b: &Matrix6<f64>) -> f64 {
        let na = normalize(&(a - b), L).unwrap();
        let nb = normalize(b, L).unwrap();
        na.amax() / nb.amax()
    }

    fn unit(v: (f64, f64, f64)) -> Vector3<f64> {
        let v = Vector3::new(v.0, v.1, v.2);
        if v.norm() < 1e-3 {
            Vector3::z()
        } else {
            v.normalize()
        }
    }

    fn v3() -> impl Strategy<Value = (f64, f64, f64)> {
        (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64)
    }

    prop_compose! {
        fn stick_spring()(p in v3(), k in v3(), stiff in 100.0..2000.0f64, sigma in -0.03..0.03f64)
            -> LinearSpring {
            LinearSpring::new(Point3::new(p.0, p.1, p.2) * 0.05, unit(k), stiff, sigma, TipMotion::Stick).unwrap()
        }
    }

    prop_compose! {
        fn arc_spring()(p in v3(), k in v3(), stiff in 100.0..2000.0f64, sigma in 0.0..0.03f64,
                        r in 0.01..0.3f64, concave in any::<bool>()) -> LinearSpring {
            let shape = if concave { ArcShape::Concave } else { ArcShape::Convex };
            LinearSpring::new(Point3::new(p.0, p.1, p.2) * 0.05, unit(k), stiff, sigma,
                              TipMotion::Arc { radius: r, shape }).unwrap()
        }
    }

    prop_compose! {
        /// Frictionless normal springs whose forces balance (Σ f k̂ = 0), as at equilibrium.
        fn balanced_slide()(ps in proptest::collection::vec(v3(), 3..6),
                            ks in proptest::collection::vec(v3(), 2..5),
                            fs in proptest::collection::vec(0.5..20.0f64, 2..5),
                            stiff in proptest::collection::vec(100.0..2000.0f64, 3..6)) -> Vec<LinearSpring> {
            let m = ks.len().min(fs.len()).min(ps.len() - 1).min(stiff.len() - 1);
            let mut sum = Vector3::zeros();
            let mut out = Vec::new();
            for i in 0..m {
                let k = unit(ks[i]);
                sum += k * fs[i];
                out.push(LinearSpring::new(Point3::new(ps[i].0, ps[i].1, ps[i].2) * 0.05, k, stiff[i],
                                           fs[i] / stiff[i], TipMotion::Slide).unwrap());
            }
            if sum.norm() > 1e-6 {
                let f = sum.norm();
                let p = ps[m];
                out.push(LinearSpring::new(Point3::new(p.0, p.1, p.2) * 0.05, -sum / f, stiff[m],
                                           f / stiff[m], TipMotion::Slide).unwrap());
            }
            out
        }
    }

    prop_compose! {
        fn angular_spring()(k in v3(), stiff in 0.05..2.0f64, sigma in -0.2..0.2f64) -> AngularSpring {
            AngularSpring::new(Point3::origin(), unit(k), stiff, sigma).unwrap()
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]

        /// Sticking tips (and angular springs): the closed form K = Ks − Kp equals the Hessian
        /// of the exact potential for any preload, equilibrium or not.
        #[test]
        fn stick_matches_exact_hessian(lin in proptest::collection::vec(stick_spring(), 1..7),
                                       ang in proptest::collection::vec(angular_spring(), 0..3),
                                       q in v3()) {
            let set = SpringSet { linear: lin, angular: ang };
            let q = Point3::new(q.0, q.1, q.2) * 0.03;
            let k = set.stiffness(&q).unwrap();
            let h = fd_hessian(&set, &q, 1e-4);
            let e = rel_err(&h, &k.k);
            prop_assert!(e < 1e-6, "stick: rel err {e:e}\nK = {}\nH = {}", k.k, h);
        }

        /// Frictionless tips sliding on flat faces: K = Ks + Kp equals the exact Hessian when
        /// the sliding forces balance.
        #[test]
        fn slide_matches_exact_hessian(lin in balanced_slide(), q in v3()) {
            let set = SpringSet { linear: lin, angular: vec![] };
            let q = Point3::new(q.0, q.1, q.2) * 0.03;
            let k = set.stiffness(&q).unwrap();
            let h = fd_hessian(&set, &q, 1e-4);
            let e = rel_err(&h, &k.k);
            prop_assert!(e < 1e-6, "slide: rel err {e:e}\nK = {}\nH = {}", k.k, h);
        }

        /// Tips sliding on convex/concave arcs: K = Ks + Kc equals the exact Hessian.
        #[test]
        fn arc_matches_exact_hessian(lin in proptest::collection::vec(arc_spring(), 1..5),
                                     st in proptest::collection::vec(stick_spring(), 0..3), q in v3()) {
            let mut lin = lin;
            lin.extend(st);
            let set = SpringSet { linear: lin, angular: vec![] };
            let q = Point3::new(q.0, q.1, q.2) * 0.03;
            let k = set.stiffness(&q).unwrap();
            let h = fd_hessian(&set, &q, 2e-5);
            let e = rel_err(&h, &k.k);
            prop_assert!(e < 1e-6, "arc: rel err {e:e}\nK = {}\nH = {}", k.k, h);
        }

        /// Planar stick and slide against the thesis' own closed-form compressions (Eq. 3.1 and
        /// A.28), coded independently of the 3D geometry.
        #[test]
        fn planar_matches_thesis_compressions(pts in proptest::collection::vec((v3(), 0.5..10.0f64, 100.0..2000.0f64), 3..6),
                                              stick in any::<bool>()) {
            // Balanced planar forces: last spring closes the force polygon.
            let mut lin = Vec::new();
            let mut sum = Vector2::zeros();
            for (i, &(v, f, k)) in pts.iter().enumerate() {
                let p = Vector2::new(v.0, v.1) * 0.05;
                let a = v.2 * std::f64::consts::PI;
                let mut dir = Vector2::new(a.cos(), a.sin());
                let mut f = f;
                if i + 1 == pts.len() {
                    if sum.norm() < 1e-6 { break; }
                    dir = -sum.normalize();
                    f = sum.norm();
                }
                sum += dir * f;
                let motion = if stick { TipMotion::Stick } else { TipMotion::Slide };
                lin.push(LinearSpring::planar(p, dir, k, f / k, motion).unwrap());
            }
            let set = SpringSet { linear: lin.clone(), angular: vec![] };
            let kp = set.stiffness(&Point3::origin()).unwrap().planar();
            let u = |x: f64, y: f64, th: f64| -> f64 {
                lin.iter().map(|s| {
                    let (c, sn) = (s.k_hat.x, s.k_hat.y);
                    let alpha = sn.atan2(c);
                    let (px, py) = (s.p.x, s.p.y);
                    let sigma = if stick {
                        // Eq. A.28.
                        s.compression + ((th.cos() - 1.0) * px - th.sin() * py + x) * c
                            + (th.sin() * px + (th.cos() - 1.0) * py + y) * sn
                    } else {
                        // Eq. 3.1: d = p·k, μ = p × k.
                        let d = px * c + py * sn;
                        let mu = px * sn - py * c;
                        s.compression + (d * (1.0 - th.cos()) + mu * th.sin()
                            + x * (alpha + th).cos() + y * (alpha + th).sin()) / th.cos()
                    };
                    0.5 * s.stiffness * sigma * sigma
                }).sum()
            };
            let hs = [1e-5, 1e-5, 1e-4];
            let mut h = Matrix3::zeros();
            for i in 0..3 {
                for j in 0..3 {
                    let e = |si: f64, sj: f64| {
                        let mut x = [0.0; 3];
                        x[i] += si * hs[i];
                        x[j] += sj * hs[j];
                        u(x[0], x[1], x[2])
                    };
                    h[(i, j)] = (e(1.0, 1.0) - e(1.0, -1.0) - e(-1.0, 1.0) + e(-1.0, -1.0)) / (4.0 * hs[i] * hs[j]);
                }
            }
            let t = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 1.0 / L));
            let e = (t * (h - kp.k) * t).amax() / (t * kp.k * t).amax();
            prop_assert!(e < 1e-5, "planar {}: rel err {e:e}\nK = {}\nH = {}", if stick {"stick"} else {"slide"}, kp.k, h);
        }

        /// At equilibrium the reference change is a congruence: K about q₂ computed directly
        /// equals Aᵀ K(q₁) A; and frame changes commute with building K from rotated springs.
        #[test]
        fn reference_and_frame_changes(lin in balanced_slide(), q1 in v3(), q2 in v3(), axis in v3()) {
            // Sticking copies of balanced springs with moment balance added by an angular spring.
            let mut set = SpringSet { linear: lin, angular: vec![] };
            for s in &mut set.linear { s.motion = TipMotion::Stick; }
            let m = set.wrench().moment;
            if m.norm() > 1e-9 {
                // An angular spring cancelling the net moment: −k σ₀ k̂ = −m.
                set.angular.push(AngularSpring::new(Point3::origin(), m.normalize(), 1.0, m.norm()).unwrap());
            }
            prop_assert!(set.wrench().to_vector().norm() < 1e-9);
            let q1 = Point3::new(q1.0, q1.1, q1.2) * 0.03;
            let q2 = Point3::new(q2.0, q2.1, q2.2) * 0.03;
            let k1 = set.stiffness(&q1).unwrap();
            let k2 = set.stiffness(&q2).unwrap();
            let e = rel_err(&k1.about(&q2).k, &k2.k);
            prop_assert!(e < 1e-9, "reference change: {e:e}");
            let rot = Rotation3::new(Vector3::new(axis.0, axis.1, axis.2) * 2.0);
            let mut rs = set.clone();
            for s in &mut rs.linear { s.p = rot * s.p; s.k_hat = Unit::new_normalize(rot * s.k_hat.into_inner()); }
            for s in &mut rs.angular { s.axis = Unit::new_normalize(rot * s.axis.into_inner()); }
            let kr = rs.stiffness(&(rot * q1)).unwrap();
            let e = rel_err(&k1.rotated(&rot).k, &kr.k);
            prop_assert!(e < 1e-9, "frame change: {e:e}");
        }
    }

    fn two_fingers(d: f64, k: f64, sigma: f64, soft: Option<f64>) -> SpringSet {
        // P₁ = (0, d, 0), P₂ = (0, −d, 0) on the faces y = ±d (thesis Fig. 3.10, Eq. 3.33).
        let mut lin = Vec::new();
        let mut ang = Vec::new();
        for s in [1.0, -1.0] {
            let p = Point3::new(0.0, s * d, 0.0);
            let n = Vector3::y() * s;
            lin.push(LinearSpring::new(p, n, k, sigma, TipMotion::Stick).unwrap());
            lin.push(LinearSpring::new(p, Vector3::x(), k, 0.0, TipMotion::Stick).unwrap());
            lin.push(LinearSpring::new(p, Vector3::z(), k, 0.0, TipMotion::Stick).unwrap());
            if let Some(kt) = soft {
                ang.push(AngularSpring::new(p, n, kt, 0.0).unwrap());
            }
        }
        SpringSet {
            linear: lin,
            angular: ang,
        }
    }

    #[test]
    fn two_hard_fingers_on_parallel_faces() {
        let (d, k, sigma) = (0.03, 1000.0, 0.005);
        let set = two_fingers(d, k, sigma, None);
        let g = set.stiffness(&Point3::origin()).unwrap();
        // Eq. 3.33: Ks = diag(2k, 2k, 2k, 2k d², 0, 2k d²).
        let expect = Matrix6::from_diagonal(&Vector6::new(
            2.0 * k,
            2.0 * k,
            2.0 * k,
            2.0 * k * d * d,
            0.0,
            2.0 * k * d * d,
        ));
        assert!((g.ks - expect).amax() < 1e-9, "Ks = {}", g.ks);
        let e = eigen(&g.ks, &Point3::origin(), L).unwrap();
        assert_eq!(
            e.values.iter().filter(|v| **v == 0.0).count(),
            1,
            "rank 5: {:?}",
            e.values
        );
        let z = e.screws[0];
        assert!(
            z.axis.y.abs() > 1.0 - 1e-9 && z.pitch.unwrap().abs() < 1e-12,
            "zero mode is the rotation about P₁P₂: {z:?}"
        );
        // Eq. 3.34: Kps = 2 f d diag(1, 0, 1), subtracted (sticking fingers).
        let f = k * sigma;
        let kps = -g.kp.fixed_view::<3, 3>(3, 3).into_owned();
        let expect = Matrix3::from_diagonal(&Vector3::new(1.0, 0.0, 1.0)) * (2.0 * f * d);
        assert!((kps - expect).amax() < 1e-12, "Kps = {kps}");
        // PD lost when σ exceeds the half-distance d (rotations ⊥ P₁P₂: 2k d² − 2 k σ d).
        for (s, stable) in [(0.9 * d, true), (1.1 * d, false)] {
            let g = two_fingers(d, k, s, Some(0.5))
                .stiffness(&Point3::origin())
                .unwrap();
            let e = g.eigen(L).unwrap();
            assert_eq!(
                matches!(e.stability, Stability::Stable),
                stable,
                "σ = {s}: {:?}",
                e.values
            );
        }
        // Soft fingers: Ks PD.
        let g = two_fingers(d, k, sigma, Some(0.5))
            .stiffness(&Point3::origin())
            .unwrap();
        let e = eigen(&g.ks, &Point3::origin(), L).unwrap();
        assert_eq!(e.stability, Stability::Stable, "{:?}", e.values);
        assert!(
            (e.values[0] - 1.0 / (L * L)).abs() < 1e-9,
            "the angular springs alone resist the P₁P₂ rotation: {:?}",
            e.values
        );
    }

    /// Thesis Fig. 3.6: three frictionless points at the edge midpoints of a triangular ring:
    /// pushing on the outer edges (outside-in) is rotationally stable, pushing on the inner
    /// edges from the hole (inside-out) is not.
    #[test]
    fn triangular_ring_outside_in_vs_inside_out() {
        let rho = 0.02;
        let (k, f) = (1000.0, 2.0);
        let mk = |outward: f64| {
            let lin = (0..3)
                .map(|i| {
                    let a = std::f64::consts::TAU * i as f64 / 3.0;
                    let u = Vector2::new(a.cos(), a.sin());
                    LinearSpring::planar(u * rho, u * outward, k, f / k, TipMotion::Slide).unwrap()
                })
                .collect();
            SpringSet {
                linear: lin,
                angular: vec![],
            }
        };
        let out = mk(1.0).stiffness(&Point3::origin()).unwrap().planar();
        let ins = mk(-1.0).stiffness(&Point3::origin()).unwrap().planar();
        assert!(
            (out.k[(2, 2)] - 3.0 * f * rho).abs() < 1e-12,
            "outside-in k_θ = {}",
            out.k[(2, 2)]
        );
        assert!(
            (ins.k[(2, 2)] + 3.0 * f * rho).abs() < 1e-12,
            "inside-out k_θ = {}",
            ins.k[(2, 2)]
        );
        assert_eq!(out.eigen(L).unwrap().stability, Stability::Stable);
        assert!(matches!(
            ins.eigen(L).unwrap().stability,
            Stability::Unstable { negative_modes: 1 }
        ));
    }

    fn half_circles(r: f64, big_r: f64, k: f64, f: f64) -> SpringSet {
        // Eq. 4.8 / Fig. 4.8: concave arcs of radius r centred at (±R, 0); tips at (±(R − r), 0).
        let lin = [1.0, -1.0]
            .iter()
            .map(|&s| {
                LinearSpring::planar(
                    Vector2::new(s * (big_r - r), 0.0),
                    Vector2::new(s, 0.0),
                    k,
                    f / k,
                    TipMotion::Arc {
                        radius: r,
                        shape: ArcShape::Concave,
                    },
                )
                .unwrap()
            })
            .collect();
        SpringSet {
            linear: lin,
            angular: vec![],
        }
    }

    #[test]
    fn concave_half_circles_eq_4_8() {
        let (r, big_r, k, f) = (0.03, 0.05, 800.0, 3.0);
        let g = half_circles(r, big_r, k, f)
            .stiffness(&Point3::origin())
            .unwrap()
            .planar();
        let ks = Matrix3::from_diagonal(&Vector3::new(2.0 * k, 0.0, 0.0));
        let kc = Matrix3::from_diagonal(&Vector3::new(
            0.0,
            2.0 * f / r,
            -2.0 * f * big_r + 2.0 * f * big_r * big_r / r,
        ));
        assert!((g.ks - ks).amax() < 1e-9, "Ks = {}", g.ks);
        assert!((g.kc - kc).amax() < 1e-9, "Kc = {} expected {}", g.kc, kc);
        // Eq. 4.11: k_θ = (R/r) Σ f (p·k̂).
        let kth = big_r / r * 2.0 * f * (big_r - r);
        assert!(
            (g.k[(2, 2)] - kth).abs() < 1e-9,
            "k_θ {} vs (R/r)Σ f p·k {}",
            g.k[(2, 2)],
            kth
        );
    }

    /// §4.4.2 limits, at a fixed contact point p (centre C = p ∓ r k̂): as r → ∞ both convex
    /// and concave arcs tend to the frictionless flat-face term (+f p·k̂, with the translational
    /// terms vanishing like 1/r). As r → 0 at a fixed centre C, the average of the convex and
    /// concave terms is exactly the sticking term −f C·k̂ (the thesis' "point contact with
    /// friction is the limiting case of an arc with zero radius").
    #[test]
    fn arc_limits_r_to_infinity_and_zero() {
        let p = Vector2::new(0.04, 0.01);
        let kh = Vector2::new(1.0, 0.0);
        let (k, f) = (500.0, 2.0);
        let spring = |motion| SpringSet {
            linear: vec![LinearSpring::planar(p, kh, k, f / k, motion).unwrap()],
            angular: vec![],
        };
        let slide = spring(TipMotion::Slide)
            .stiffness(&Point3::origin())
            .unwrap()
            .planar();
        let stick = spring(TipMotion::Stick)
            .stiffness(&Point3::origin())
            .unwrap()
            .planar();
        for shape in [ArcShape::Convex, ArcShape::Concave] {
            let mut last = f64::INFINITY;
            for r in [1e1, 1e2, 1e3, 1e4] {
                let a = spring(TipMotion::Arc { radius: r, shape })
                    .stiffness(&Point3::origin())
                    .unwrap()
                    .planar();
                let (akp, skp) = (a.kc, slide.kp);
                // The flat-face Hessian also carries the cross term f t (cancelled at equilibrium);
                // compare the full term including it: f·[0 0 t; 0 0 ·; t · p·k].
                let t = Vector2::new(-kh.y, kh.x) * f;
                let mut flat = skp;
                flat[(0, 2)] += t.x;
                flat[(2, 0)] += t.x;
                flat[(1, 2)] += t.y;
                flat[(2, 1)] += t.y;
                let err = (akp - flat).amax();
                assert!(
                    err < last,
                    "{shape:?} r = {r}: error {err} did not decrease"
                );
                assert!(
                    err < 1.1 * f * 0.05 * 0.05 / r + 1e-12 + 2.0 * f / r,
                    "{shape:?} r = {r}: |Kc − Kp_slide| = {err}"
                );
                last = err;
            }
        }
        // r → 0 at fixed centre: average equals the sticking term of a tip at C.
        let c = p;
        for r in [1e-2, 1e-4] {
            let cv = SpringSet {
                linear: vec![
                    LinearSpring::planar(
                        c + kh * r,
                        kh,
                        k,
                        f / k,
                        TipMotion::Arc {
                            radius: r,
                            shape: ArcShape::Convex,
                        },
                    )
                    .unwrap(),
                ],
                angular: vec![],
            };
            let cc = SpringSet {
                linear: vec![
                    LinearSpring::planar(
                        c - kh * r,
                        kh,
                        k,
                        f / k,
                        TipMotion::Arc {
                            radius: r,
                            shape: ArcShape::Concave,
                        },
                    )
                    .unwrap(),
                ],
                angular: vec![],
            };
            let avg = (cv.stiffness(&Point3::origin()).unwrap().planar().kc
                + cc.stiffness(&Point3::origin()).unwrap().planar().kc)
                * 0.5;
            assert!(
                (avg - stick.kp).amax() < 1e-9,
                "r = {r}: avg {avg} vs stick {}",
                stick.kp
            );
            // And each alone blows up like 1/r (very stable concave, very unstable convex corner).
            let kcc = cc.stiffness(&Point3::origin()).unwrap().planar().kc;
            assert!(
                kcc[(1, 1)] > 0.99 * f / r,
                "concave corner lateral stiffness {}",
                kcc[(1, 1)]
            );
        }
    }

    #[test]
    fn eigen_screws_read_back_axes() {
        // A single translational spring along x plus rotational springs: screw of a pure
        // translation has no axis, rotations have their axes through the reference.
        let mut lin = Vec::new();
        for ax in [Vector3::x(), Vector3::y(), Vector3::z()] {
            lin.push(
                LinearSpring::new(Point3::origin(), ax, 1000.0, 0.0, TipMotion::Stick).unwrap(),
            );
        }
        let ang = [Vector3::x(), Vector3::y(), Vector3::z()]
            .iter()
            .map(|a| AngularSpring::new(Point3::origin(), *a, 0.5, 0.0).unwrap())
            .collect();
        let set = SpringSet {
            linear: lin,
            angular: ang,
        };
        let q = Point3::new(0.01, 0.02, 0.0);
        let g = set.stiffness(&q).unwrap();
        // The compliance centre is the origin: about it, three pure translations and three
        // pure rotations whose axes pass through the origin.
        let e = g.about(&Point3::origin()).eigen(L).unwrap();
        let rotations = e.screws.iter().filter(|s| s.axis_point.is_some()).count();
        assert_eq!(rotations, 3, "{:?}", e.screws);
        for s in &e.screws {
            if let Some(a) = s.axis_point {
                assert!(a.coords.norm() < 1e-9, "axis point {a:?}");
                assert!(s.pitch.unwrap().abs() < 1e-9);
            }
        }
        // About q the screws are coupled; each must still be an eigenvector: T K x = λ T⁻¹ x.
        let e = g.eigen(L).unwrap();
        let t = Matrix6::from_diagonal(&Vector6::new(1.0, 1.0, 1.0, 1.0 / L, 1.0 / L, 1.0 / L));
        let ti = Matrix6::from_diagonal(&Vector6::new(1.0, 1.0, 1.0, L, L, L));
        for s in &e.screws {
            let x = s.displacement.spatial_transpose();
            let r = t * g.k * x - ti * x * s.stiffness;
            assert!(
                r.norm() < 1e-9 * s.stiffness.max(1.0),
                "residual {r} for {s:?}"
            );
            if let (Some(a), Some(h)) = (s.axis_point, s.pitch) {
                // Twist about q = rotation about the axis through `a` plus pitch·δ.
                let d = (a - q).cross(&s.displacement.rotation) + s.displacement.rotation * h;
                assert!(
                    (d - s.displacement.translation).norm() < 1e-9,
                    "screw {s:?}"
                );
            }
        }
        assert!(e.values.iter().all(|v| *v > 0.0), "{:?}", e.values);
    }

    #[test]
    fn bad_input_is_an_error() {
        assert!(matches!(
            LinearSpring::new(Point3::origin(), Vector3::x(), 0.0, 0.0, TipMotion::Stick),
            Err(StiffnessError::InvalidStiffness { .. })
        ));
        assert!(matches!(
            LinearSpring::new(
                Point3::origin(),
                Vector3::x() * 2.0,
                1.0,
                0.0,
                TipMotion::Stick
            ),
            Err(StiffnessError::NonUnitDirection { .. })
        ));
        assert!(matches!(
            LinearSpring::new(
                Point3::origin(),
                Vector3::x(),
                1.0,
                f64::NAN,
                TipMotion::Stick
            ),
            Err(StiffnessError::NonFinite { .. })
        ));
        assert!(matches!(
            LinearSpring::new(
                Point3::origin(),
                Vector3::x(),
                1.0,
                0.0,
                TipMotion::Arc {
                    radius: 0.0,
                    shape: ArcShape::Convex
                }
            ),
            Err(StiffnessError::InvalidRadius { .. })
        ));
        assert_eq!(
            SpringSet::default().stiffness(&Point3::origin()),
            Err(StiffnessError::NoSprings)
        );
        assert!(matches!(
            normalize(&Matrix6::identity(), 0.0),
            Err(StiffnessError::InvalidSize { .. })
        ));
    }

    /// The harness's comparison rule as it was before it moved here (kept verbatim as the
    /// oracle of bit-identity): `T·sym(K)·T`, sub-block, eigenvalues, sort, zero rule.
    fn harness_rule_before(k: &Matrix6<f64>, size: f64, axes: &[usize]) -> Vec<f64> {
        let mut t = Matrix6::identity();
        for i in 3..6 {
            t[(i, i)] = 1.0 / size;
        }
        let kn = t * (k + k.transpose()) * 0.5 * t;
        let sub = DMatrix::from_fn(axes.len(), axes.len(), |r, c| kn[(axes[r], axes[c])]);
        let e = SymmetricEigen::new(sub);
        let mut v: Vec<f64> = e.eigenvalues.iter().copied().collect();
        v.sort_by(f64::total_cmp);
        let lmax = v.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        v.iter()
            .map(|&x| if x.abs() < 1e-6 * lmax { 0.0 } else { x })
            .collect()
    }

    const PLANAR: [usize; 3] = [0, 1, 5];
    const SPATIAL: [usize; 6] = [0, 1, 2, 3, 4, 5];

    #[test]
    fn normalized_eigenvalues_zero_small_values_and_ascend() {
        // Diagonal K̃ (size 1): 1000 N/m, just below and just above the zero threshold.
        let lmax = 1000.0;
        let below = 0.99 * ZERO_EIGENVALUE_REL * lmax;
        let above = 1.01 * ZERO_EIGENVALUE_REL * lmax;
        let k = Matrix6::from_diagonal(&Vector6::new(lmax, -below, above, 5.0, 300.0, -2.0));
        let v = normalized_eigenvalues(&k, 1.0, &SPATIAL).unwrap();
        assert_eq!(v, [-2.0, 0.0, above, 5.0, 300.0, lmax]);
        // Size L scales the rotational block by 1/L²; λ_max is now 1200, so `above` (relative
        // to 1000) falls under the threshold too.
        let v = normalized_eigenvalues(&k, 0.5, &SPATIAL).unwrap();
        assert_eq!(v, [-8.0, 0.0, 0.0, 20.0, lmax, 1200.0]);
        assert!(matches!(
            normalized_eigenvalues(&k, 0.0, &SPATIAL),
            Err(StiffnessError::InvalidSize { .. })
        ));
    }

    #[test]
    fn normalized_eigenvalues_of_a_sub_block() {
        // Planar axes (d_x, d_y, δ_z): the coupling K[(0, 5)] enters, the z and tilt rows do not.
        let mut k = Matrix6::from_diagonal(&Vector6::new(400.0, 100.0, 9.0e4, 7.0, 7.0, 4.0));
        k[(0, 5)] = 30.0;
        k[(5, 0)] = 10.0; // asymmetric: compared by its symmetric part, 20
        let v = normalized_eigenvalues(&k, 0.1, &PLANAR).unwrap();
        // [[400, 200], [200, 400]] (the δ_z row over L = 0.1) and 100.
        let want = [100.0, 200.0, 600.0];
        assert_eq!(v.len(), 3);
        for (a, b) in v.iter().zip(&want) {
            assert!((a - b).abs() < 1e-9 * b, "{v:?} vs {want:?}");
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        /// The one comparison rule gives the harness's numbers bit for bit (asymmetric K, any
        /// size, spatial and planar axes), and for a symmetric K the values of `eigen` and
        /// `PlanarStiffness::eigen`.
        #[test]
        fn normalized_eigenvalues_match_the_harness_and_eigen_bitwise(
            entries in proptest::collection::vec(-1.0e3..1.0e3f64, 36),
            size in 0.01..0.5f64,
            rank_drop in any::<bool>()) {
            let mut k = Matrix6::from_column_slice(&entries);
            if rank_drop {
                // A near-zero mode to exercise the zero rule.
                k.set_column(2, &(k.column(1) * 1e-9));
            }
            for axes in [&SPATIAL[..], &PLANAR[..]] {
                let new = normalized_eigenvalues(&k, size, axes).unwrap();
                let old = harness_rule_before(&k, size, axes);
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                prop_assert_eq!(bits(&new), bits(&old), "{:?} vs {:?}", new, old);
            }
            let sym = (k + k.transpose()) * 0.5;
            let spatial = normalized_eigenvalues(&sym, size, &SPATIAL).unwrap();
            let e = eigen(&sym, &Point3::origin(), size).unwrap();
            prop_assert_eq!(&spatial[..], &e.values[..]);
            let planar = normalized_eigenvalues(&sym, size, &PLANAR).unwrap();
            let g = GraspStiffness { reference_O: Point3::origin(), ks: sym, kp: Matrix6::zeros(),
                                     kc: Matrix6::zeros(), k: sym };
            let pe = g.planar().eigen(size).unwrap();
            prop_assert_eq!(&planar[..], &pe.values[..]);
        }
    }
}
