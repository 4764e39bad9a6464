//! Compliance centre, compliance polygon/polyhedron and grasp classes (thesis §3.2.2,
//! Eq. 3.9–3.13, Cor. 3.3, Fig. 3.4–3.6; §3.3.3, Eq. 3.38–3.39, Fig. 3.11).

use super::StiffnessError;
use super::matrix::{PlanarStiffness, change_reference};
use super::spring::SpringSet;
use crate::equilibrium::{Conic, Outcome};
use crate::screw::{cross2, skew};
use nalgebra::{DMatrix, DVector, Matrix2, Matrix3, Matrix6, Point3, Vector2, Vector3};
use serde::{Deserialize, Serialize};

/// Planar compliance centre (Eq. 3.9): the point about which `K` is block-diagonal.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ComplianceCenter2d {
    /// The centre, m.
    pub center: Vector2<f64>,
    /// Translational block `K_t` (Eq. 3.10), N/m.
    pub translational: Matrix2<f64>,
    /// Angular stiffness about the centre `k_θ` (Eq. 3.11), N·m/rad.
    pub angular: f64,
}

/// Exact planar compliance centre of `K` (Eq. 3.9, 3.13): solves `K_t (o_y, −o_x)ᵀ = −c` for the
/// coupling column `c`. `None` when `K_t` is singular (no unique centre). Exact at equilibrium
/// (the reference change is a congruence there).
pub fn compliance_center_2d(k: &PlanarStiffness) -> Option<ComplianceCenter2d> {
    let kt = k.k.fixed_view::<2, 2>(0, 0).into_owned();
    let c = Vector2::new(k.k[(0, 2)], k.k[(1, 2)]);
    let w = -kt.try_inverse()? * c;
    // o relative to the reference.
    let o = Vector2::new(-w.y, w.x);
    let a = Matrix3::new(1.0, 0.0, o.y, 0.0, 1.0, -o.x, 0.0, 0.0, 1.0);
    let ko = a.transpose() * k.k * a;
    Some(ComplianceCenter2d {
        center: k.reference + o,
        translational: kt,
        angular: ko[(2, 2)],
    })
}

/// Spatial least-squares compliance centre (Eq. 3.38).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ComplianceCenter3d {
    /// The point minimizing `‖K_c‖_F` about it, in O, m.
    pub center: Point3<f64>,
    /// `‖K_c‖_F` about the centre, N.
    pub residual: f64,
    /// `residual / ‖K_c‖_F` about the input reference (0: an exact centre).
    pub relative_residual: f64,
}

/// Least-squares compliance centre of a 6×6 `K` about `reference` (Eq. 3.38): minimizes
/// `‖K_t [r]× + K_c‖_F` over `r` (9 equations, 3 unknowns). `None` if `K_t` is singular.
pub fn compliance_center_3d(
    k: &Matrix6<f64>,
    reference: &Point3<f64>,
) -> Option<ComplianceCenter3d> {
    let kt = k.fixed_view::<3, 3>(0, 0).into_owned();
    let kc = k.fixed_view::<3, 3>(0, 3).into_owned();
    let mut a = DMatrix::zeros(9, 3);
    for i in 0..3 {
        let m = kt * skew(&Vector3::ith(i, 1.0));
        for (r, v) in m.iter().enumerate() {
            a[(r, i)] = *v;
        }
    }
    let b = DVector::from_iterator(9, kc.iter().map(|v| -v));
    let svd = a
        .clone()
        .try_svd(true, true, f64::EPSILON, super::synthesis::SVD_MAX_ITER)?;
    let smax = svd.singular_values.max();
    if smax.is_nan() || smax <= 0.0 || svd.singular_values.min() < 1e-12 * smax {
        return None;
    }
    let r = svd.solve(&b, 1e-14 * smax).ok()?;
    let r = Vector3::new(r[0], r[1], r[2]);
    let center = reference + r;
    let ko = change_reference(k, reference, &center);
    let residual = ko.fixed_view::<3, 3>(0, 3).norm();
    let base = kc.norm();
    Some(ComplianceCenter3d {
        center,
        residual,
        relative_residual: if base > 0.0 { residual / base } else { 0.0 },
    })
}

/// Where a (measured) spatial `K` is best decoupled, and how decoupled it is.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Decoupling {
    /// The point `C` minimizing `‖K_t^{-½}·K_c(C)‖_F` (Eq. 3.38 in the metric of the
    /// translational stiffness: unit-free, and `K_c(C) = 0` when `K` has an exact compliance
    /// centre), in O, m.
    pub center: Point3<f64>,
    /// [`normalized_coupling`] there (`None` if `K_r(C)` is not positive definite).
    pub coupling: Option<f64>,
}

/// `M^{-½}` of the symmetric part of a 3×3 `M`; `None` unless it is positive definite.
pub(crate) fn inv_sqrt_spd3(m: &Matrix3<f64>) -> Option<Matrix3<f64>> {
    let e = nalgebra::SymmetricEigen::new((m + m.transpose()) * 0.5);
    if e.eigenvalues.min().partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
        return None;
    }
    let d = e.eigenvalues.map(|l| 1.0 / l.sqrt());
    Some(e.eigenvectors * Matrix3::from_diagonal(&d) * e.eigenvectors.transpose())
}

/// The normalized coupling of `K` (about `reference`) at `at`:
/// `‖K_t^{-½}·K_c·K_r^{-½}‖₂` of `sym K` moved to `at` ([`change_reference`]).
/// Dimensionless and frame-free: 0 when the translations and rotations about `at` are decoupled
/// (a compliance centre, thesis §3.3.3), below 1 exactly when `K` is positive definite (the
/// Schur complement `K_r − K_cᵀK_t⁻¹K_c ≻ 0`). `None` unless both diagonal blocks there are
/// positive definite.
pub fn normalized_coupling(
    k: &Matrix6<f64>,
    reference: &Point3<f64>,
    at: &Point3<f64>,
) -> Option<f64> {
    let ko = change_reference(&((k + k.transpose()) * 0.5), reference, at);
    let wt = inv_sqrt_spd3(&ko.fixed_view::<3, 3>(0, 0).into_owned())?;
    let wr = inv_sqrt_spd3(&ko.fixed_view::<3, 3>(3, 3).into_owned())?;
    let c = wt * ko.fixed_view::<3, 3>(0, 3) * wr;
    c.try_svd(false, false, f64::EPSILON, super::synthesis::SVD_MAX_ITER)
        .map(|s| s.singular_values.max())
}

/// The best-decoupled point of `K` (about `reference`): [`Decoupling`]. Linear least squares,
/// since `K_c` moved to `reference + r` is `K_c + K_t·[r]×`. `None` if `K_t` is not positive
/// definite.
pub fn decoupling_center(k: &Matrix6<f64>, reference: &Point3<f64>) -> Option<Decoupling> {
    let ks = (k + k.transpose()) * 0.5;
    let kt = ks.fixed_view::<3, 3>(0, 0).into_owned();
    let kc = ks.fixed_view::<3, 3>(0, 3).into_owned();
    let w = inv_sqrt_spd3(&kt)?;
    // min_r ‖W·K_c + W·K_t·[r]×‖_F: 9 equations in r.
    let mut a = DMatrix::zeros(9, 3);
    for i in 0..3 {
        let m = w * kt * skew(&Vector3::ith(i, 1.0));
        for (row, v) in m.iter().enumerate() {
            a[(row, i)] = *v;
        }
    }
    let b = DVector::from_iterator(9, (w * kc).iter().map(|v| -v));
    let svd = a.try_svd(true, true, f64::EPSILON, super::synthesis::SVD_MAX_ITER)?;
    let smax = svd.singular_values.max();
    let r = svd.solve(&b, 1e-14 * smax).ok()?;
    let center = reference + Vector3::new(r[0], r[1], r[2]);
    Some(Decoupling {
        center,
        coupling: normalized_coupling(k, reference, &center),
    })
}

/// Whether a point is in the compliance polygon/polyhedron (Eq. 3.13, 3.39).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum PolyhedronMembership {
    /// Non-negative stiffnesses (normalized to `Σ k = 1`, linear springs in order) make `K_c`
    /// vanish about the point; `strict` when they can all be strictly positive (the LP's
    /// `max min k` is positive).
    Inside {
        /// The stiffnesses found (maximizing the smallest one).
        stiffness: Vec<f64>,
        /// Whether all are strictly positive.
        strict: bool,
    },
    /// No non-negative stiffnesses do.
    Outside,
}

/// Membership of `o` in the compliance polyhedron of the linear springs' lines of action
/// (Eq. 3.39, Fig. 3.11): an LP in the stiffnesses, `Σ kⱼ k̂ⱼ ((pⱼ − o) × k̂ⱼ)ᵀ = 0`,
/// `kⱼ ≥ t`, `Σ kⱼ = 1`, maximize `t`. Angular springs do not couple and are ignored. In 2D
/// (all springs planar) the same LP decides membership in the compliance polygon (Eq. 3.13).
pub fn compliance_polyhedron_contains(
    springs: &SpringSet,
    o: &Point3<f64>,
) -> Result<PolyhedronMembership, StiffnessError> {
    springs.validate()?;
    let n = springs.linear.len();
    if n == 0 {
        return Ok(PolyhedronMembership::Outside);
    }
    // Variables k₀…k_{n−1}, t.
    let mut c = Conic::new(n + 1);
    let mut rows: Vec<(Vec<(usize, f64)>, f64)> = vec![(Vec::new(), 0.0); 9];
    for (j, s) in springs.linear.iter().enumerate() {
        let k = s.k_hat.into_inner();
        let m = (s.p - o).cross(&k);
        let dyad = k * m.transpose();
        for (r, v) in dyad.iter().enumerate() {
            if *v != 0.0 {
                rows[r].0.push((j, *v));
            }
        }
    }
    // Scale rows to unit size so the tolerance is geometric.
    let scale = springs
        .linear
        .iter()
        .map(|s| (s.p - o).norm())
        .fold(0.0, f64::max)
        .max(1e-12);
    for r in &mut rows {
        for e in &mut r.0 {
            e.1 /= scale;
        }
    }
    rows.retain(|r| !r.0.is_empty());
    // Stage 1, always feasible and bounded (so it never rests on the solver's infeasibility
    // detection, which can stall): the least coupling `s = max_r |row_r(k)|` over the simplex.
    // `o` is in the (closed) polyhedron iff `s* = 0`.
    let mut c1 = Conic::new(n + 1);
    c1.eq(vec![((0..n).map(|j| (j, 1.0)).collect(), 1.0)]);
    for (r, _) in &rows {
        let mut plus = r.clone();
        plus.push((n, -1.0));
        let minus: Vec<(usize, f64)> = r
            .iter()
            .map(|&(j, v)| (j, -v))
            .chain(std::iter::once((n, -1.0)))
            .collect();
        c1.le(vec![(plus, 0.0), (minus, 0.0)]);
    }
    for j in 0..n {
        c1.le(vec![(vec![(j, -1.0)], 0.0)]);
    }
    c1.linear(n, 1.0);
    let k1 = match c1.solve()? {
        Outcome::Solved { x, .. } => {
            if x[n] > POLYHEDRON_TOL {
                return Ok(PolyhedronMembership::Outside);
            }
            x[..n].iter().map(|v| v.max(0.0)).collect::<Vec<f64>>()
        }
        // The simplex is never empty: a solver that says so has failed.
        Outcome::Infeasible { .. } => {
            return Err(StiffnessError::Solver {
                status: "the always-feasible coupling LP was reported infeasible".into(),
            });
        }
    };
    // Stage 2: the most balanced stiffnesses with zero coupling, `max t`, `kⱼ ≥ t`.
    rows.push(((0..n).map(|j| (j, 1.0)).collect(), 1.0));
    c.eq(rows);
    for j in 0..n {
        c.le(vec![(vec![(n, 1.0), (j, -1.0)], 0.0)]);
    }
    c.le(vec![(vec![(n, 1.0)], 1.0)]);
    c.linear(n, -1.0);
    match c.solve() {
        Ok(Outcome::Solved { x, .. }) => {
            let t = x[n];
            let k: Vec<f64> = x[..n].iter().map(|v| v.max(0.0)).collect();
            Ok(PolyhedronMembership::Inside {
                stiffness: k,
                strict: t > 1e-7 / n as f64,
            })
        }
        // On the boundary (stage 1 found coupling within tolerance, the exact equality is
        // numerically out of reach): inside, not strictly.
        Ok(Outcome::Infeasible { .. }) | Err(_) => Ok(PolyhedronMembership::Inside {
            stiffness: k1,
            strict: false,
        }),
    }
}

/// Coupling (in units of the largest tip distance, per unit total stiffness) below which the
/// stage-1 LP of [`compliance_polyhedron_contains`] counts a point as in the polyhedron.
const POLYHEDRON_TOL: f64 = 1e-7;

/// Outcome of the closed-form planar membership test.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum PlanarRatios {
    /// Strictly positive stiffnesses (normalized to `Σ k = 1`) with `Σ kᵢ μᵢ k̂ᵢ = 0`.
    Inside(Vec<f64>),
    /// No strictly positive stiffnesses exist, with a margin that no rounding explains.
    Outside,
    /// Within rounding of the boundary of `Q_G` (or too ill-conditioned to tell): ask the LP.
    Undecided,
}

/// Closed form of the planar compliance-centre condition (Eq. 3.13, Cor. 3.3): stiffnesses
/// `k > 0` with `Σ kᵢ vᵢ = 0`, `vᵢ = μᵢ k̂ᵢ` (`μᵢ = (pᵢ − o) × k̂ᵢ`, the moment of line `i`
/// about `o`).
///
/// Any `k > 0` can be scaled to `min k ≥ 1`, so strictly positive solutions exist iff
/// `k = 1 + λ` with `λ ≥ 0` and `Σ λᵢ vᵢ = d := −Σ vᵢ`, i.e. iff `d` lies in the cone of the
/// generators `vᵢ`. In the plane that cone is decided by the two generators angularly adjacent
/// to `d` on either side: `d` is inside iff they are less than π apart (or one is parallel to
/// `d`), and then `d` is their non-negative combination by Cramer's rule — the combination of
/// least added moment `Σ λᵢ |vᵢ|` (the ray `d` meets the hull of the unit generators on the
/// edge between them). So the construction returns uniform stiffnesses corrected on at most two
/// springs. O(n), no solver.
///
/// Tolerances mirror [`compliance_polyhedron_contains`]: moments are measured in units of the
/// largest tip distance `R = max |pᵢ − o|`; strict means `min k / Σ k > 1e-7 / n`, the LP's
/// threshold; angles within 1e-9 rad of the decision boundary are [`PlanarRatios::Undecided`].
/// The springs must be planar (checked by the callers).
pub(crate) fn planar_center_ratios(
    springs: &[super::spring::LinearSpring],
    o: &Vector2<f64>,
) -> PlanarRatios {
    /// Angle (rad) within which a generator counts as parallel to `d`, or a gap as π.
    const ANGLE_TOL: f64 = 1e-9;
    /// Generators shorter than this (in units of R) are lines through `o`: no moment.
    const GEN_TOL: f64 = 1e-12;
    let n = springs.len();
    if n == 0 {
        return PlanarRatios::Outside;
    }
    let tip = |s: &super::spring::LinearSpring| Vector2::new(s.p.x, s.p.y) - o;
    let r = springs.iter().map(|s| tip(s).norm()).fold(0.0, f64::max);
    let uniform = || PlanarRatios::Inside(vec![1.0 / n as f64; n]);
    if r == 0.0 {
        return uniform();
    }
    let mut v = [Vector2::zeros(); 16];
    let mut v_heap = Vec::new();
    let v: &mut [Vector2<f64>] = if n <= v.len() {
        &mut v[..n]
    } else {
        v_heap.resize(n, Vector2::zeros());
        &mut v_heap
    };
    for (vi, s) in v.iter_mut().zip(springs) {
        let k = Vector2::new(s.k_hat.x, s.k_hat.y);
        *vi = k * (cross2(&tip(s), &k) / r);
    }
    let d = -v.iter().sum::<Vector2<f64>>();
    let mut k = vec![1.0; n];
    if d != Vector2::zeros() {
        // Nearest generator counter-clockwise of d (angle in [0, π]) and clockwise (−π, 0).
        let mut ccw: Option<(usize, f64)> = None;
        let mut cw: Option<(usize, f64)> = None;
        for (i, vi) in v.iter().enumerate() {
            if vi.norm() <= GEN_TOL {
                continue;
            }
            let a = cross2(&d, vi).atan2(d.dot(vi));
            if a >= 0.0 {
                if ccw.is_none_or(|(_, b)| a < b) {
                    ccw = Some((i, a));
                }
            } else if cw.is_none_or(|(_, b)| a > b) {
                cw = Some((i, a));
            }
        }
        let nearest = [ccw, cw]
            .into_iter()
            .flatten()
            .min_by(|x, y| x.1.abs().total_cmp(&y.1.abs()));
        match (ccw, cw, nearest) {
            (_, _, None) => return PlanarRatios::Outside, // d ≠ 0 but no generator
            (_, _, Some((i, a))) if a.abs() <= ANGLE_TOL => {
                // d along one generator.
                k[i] += d.dot(&v[i]) / v[i].norm_squared();
            }
            (Some((ia, aa)), Some((ib, ab)), _) if aa - ab < std::f64::consts::PI - ANGLE_TOL => {
                // d = λa va + λb vb, both ≥ 0 (va ccw of d, vb cw, less than π apart).
                let det = cross2(&v[ia], &v[ib]);
                k[ia] += cross2(&d, &v[ib]) / det;
                k[ib] += cross2(&v[ia], &d) / det;
            }
            (Some((_, aa)), Some((_, ab)), _) if aa - ab > std::f64::consts::PI + ANGLE_TOL => {
                return PlanarRatios::Outside;
            }
            (Some(_), Some(_), _) => return PlanarRatios::Undecided,
            // All generators on one side of d, none within ANGLE_TOL of it: d is outside
            // their cone unless one is antiparallel to d... which still leaves d outside.
            (_, _, Some(_)) => return PlanarRatios::Outside,
        }
    }
    let sum: f64 = k.iter().sum();
    // Exactness and strictness checks (rounding in an ill-conditioned Cramer solve).
    let resid = v
        .iter()
        .zip(&k)
        .map(|(vi, ki)| vi * *ki)
        .sum::<Vector2<f64>>()
        .norm();
    let size: f64 = v.iter().zip(&k).map(|(vi, ki)| vi.norm() * ki).sum();
    if !(sum.is_finite() && resid <= 1e-12 * size.max(1e-300) && 1.0 / sum > 1e-7 / n as f64) {
        return PlanarRatios::Undecided;
    }
    k.iter_mut().for_each(|ki| *ki /= sum);
    PlanarRatios::Inside(k)
}

/// Membership of `o` in the compliance polygon `Q_G` of planar linear springs (Cor. 3.3,
/// Eq. 3.13), in closed form ([`PolyhedronMembership::Inside`] with `strict: true` and
/// stiffnesses summing to 1: uniform stiffnesses corrected on at most two springs — the
/// construction is described in the crate source, `planar_center_ratios`), or
/// [`PolyhedronMembership::Outside`] when `−Σ vᵢ` is outside the cone of the moment vectors by
/// more than 1e-9 rad (then no two generators are antiparallel around it, so not even
/// non-negative stiffnesses with zeros balance). Within rounding of the polygon's boundary the
/// answer is the LP's ([`compliance_polyhedron_contains`]). Angular springs do not couple and
/// are ignored. O(n).
pub fn compliance_polygon_contains(
    springs: &SpringSet,
    o: &Vector2<f64>,
) -> Result<PolyhedronMembership, StiffnessError> {
    springs.validate()?;
    for (i, s) in springs.linear.iter().enumerate() {
        if s.p.z != 0.0 || s.k_hat.z != 0.0 {
            return Err(StiffnessError::NotPlanar { index: i });
        }
    }
    if !(o.x.is_finite() && o.y.is_finite()) {
        return Err(StiffnessError::NonFinite {
            what: "centre",
            index: 0,
        });
    }
    match planar_center_ratios(&springs.linear, o) {
        PlanarRatios::Inside(stiffness) => Ok(PolyhedronMembership::Inside {
            stiffness,
            strict: true,
        }),
        // Outside by a margin: no antiparallel pair of generators brackets d, so not even
        // non-negative stiffnesses with some zeros balance (the LP's non-strict Inside).
        PlanarRatios::Outside => Ok(PolyhedronMembership::Outside),
        PlanarRatios::Undecided => {
            compliance_polyhedron_contains(springs, &Point3::new(o.x, o.y, 0.0))
        }
    }
}

/// The compliance polygon `Q_G` of a planar spring set (Cor. 3.3, Fig. 3.4), clipped to a box.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CompliancePolygon {
    /// Convex cells of the arrangement of the lines of action inside which positive
    /// stiffnesses put the compliance centre (counter-clockwise vertices, m). Their union is
    /// `Q_G` ∩ box.
    pub cells: Vec<Vec<Vector2<f64>>>,
    /// Total area of the cells, m².
    pub area: f64,
}

fn clip(poly: &[Vector2<f64>], n: &Vector2<f64>, c: f64) -> Vec<Vector2<f64>> {
    // Keep n·x ≤ c.
    let mut out = Vec::with_capacity(poly.len() + 1);
    for i in 0..poly.len() {
        let a = poly[i];
        let b = poly[(i + 1) % poly.len()];
        let (da, db) = (n.dot(&a) - c, n.dot(&b) - c);
        if da <= 0.0 {
            out.push(a);
        }
        if (da < 0.0 && db > 0.0) || (da > 0.0 && db < 0.0) {
            out.push(a + (b - a) * (da / (da - db)));
        }
    }
    out
}

fn area(poly: &[Vector2<f64>]) -> f64 {
    (0..poly.len())
        .map(|i| cross2(&poly[i], &poly[(i + 1) % poly.len()]))
        .sum::<f64>()
        * 0.5
}

/// Planar compliance polygon (Cor. 3.3): cells of the arrangement of the springs' lines of
/// action (inside the box `[lo, hi]`) where the moments' signs allow positive stiffnesses with
/// `Σ kᵢ μᵢ k̂ᵢ = 0` (Eq. 3.13), each cell decided at its centroid in closed form (see
/// [`compliance_polygon_contains`]; the LP of [`compliance_polyhedron_contains`] only within
/// rounding of the boundary). `O(2ⁿ n)` clipping for n ≤ 14 springs.
pub fn compliance_polygon(
    springs: &SpringSet,
    lo: Vector2<f64>,
    hi: Vector2<f64>,
) -> Result<CompliancePolygon, StiffnessError> {
    springs.validate()?;
    for (i, s) in springs.linear.iter().enumerate() {
        if s.p.z != 0.0 || s.k_hat.z != 0.0 {
            return Err(StiffnessError::NotPlanar { index: i });
        }
    }
    let n = springs.linear.len();
    if n > 14 {
        return Err(StiffnessError::InvalidOption {
            field: "springs (≤ 14 for the polygon)",
            value: n as f64,
        });
    }
    if !(hi.x > lo.x && hi.y > lo.y) {
        return Err(StiffnessError::InvalidOption {
            field: "box",
            value: (hi - lo).min(),
        });
    }
    let bx = vec![lo, Vector2::new(hi.x, lo.y), hi, Vector2::new(lo.x, hi.y)];
    let min_area = 1e-12 * (hi - lo).x * (hi - lo).y;
    let mut cells = Vec::new();
    for mask in 0u32..(1u32 << n) {
        let mut poly = bx.clone();
        for (j, s) in springs.linear.iter().enumerate() {
            // μⱼ(o) = (pⱼ − o) × k̂ⱼ = pⱼ × k̂ⱼ − o × k̂ⱼ; o × k̂ = o·(k_y, −k_x).
            let k = Vector2::new(s.k_hat.x, s.k_hat.y);
            let nrm = Vector2::new(k.y, -k.x);
            let mu0 = cross2(&Vector2::new(s.p.x, s.p.y), &k);
            // bit set: μ ≥ 0 ⇔ nrm·o ≤ μ0; else nrm·o ≥ μ0.
            poly = if mask & (1 << j) != 0 {
                clip(&poly, &nrm, mu0)
            } else {
                clip(&poly, &(-nrm), -mu0)
            };
            if poly.len() < 3 {
                break;
            }
        }
        if poly.len() < 3 || area(&poly) <= min_area {
            continue;
        }
        let cen = poly.iter().sum::<Vector2<f64>>() / poly.len() as f64;
        let inside = match planar_center_ratios(&springs.linear, &cen) {
            PlanarRatios::Inside(_) => true,
            PlanarRatios::Outside => false,
            PlanarRatios::Undecided => matches!(
                compliance_polyhedron_contains(springs, &Point3::new(cen.x, cen.y, 0.0))?,
                PolyhedronMembership::Inside { strict: true, .. }
            ),
        };
        if inside {
            cells.push(poly);
        }
    }
    let area = cells.iter().map(|c| area(c)).sum();
    Ok(CompliancePolygon { cells, area })
}

/// Outside-in / inside-out / mixed (§3.2.2, Fig. 3.6), from the contact planes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum GraspClass {
    /// The interior (object-side) half-spaces `{x : n·(x − p) ≤ 0}` of the contacts intersect.
    OutsideIn,
    /// The exterior half-spaces `{x : n·(x − p) ≥ 0}` intersect.
    InsideOut,
    /// Neither intersects.
    Mixed,
    /// Both intersect: the normals lie in an open half-space (no equilibrium without friction).
    Unconstrained,
}

/// Whether `{x : sᵢ nᵢ·(x − pᵢ) ≤ 0}` has non-empty interior: LP `max t`, `sᵢ nᵢ·x + t ≤ sᵢ nᵢ·pᵢ`, `t ≤ 1`.
fn halfspaces_intersect<const D: usize>(
    planes: &[([f64; D], [f64; D])],
    sign: f64,
) -> Result<bool, StiffnessError> {
    let mut c = Conic::new(D + 1);
    let scale = planes
        .iter()
        .map(|(p, _)| p.iter().map(|v| v * v).sum::<f64>().sqrt())
        .fold(1e-9, f64::max);
    for (p, n) in planes {
        let mut row: Vec<(usize, f64)> = (0..D).map(|i| (i, sign * n[i])).collect();
        row.push((D, scale));
        let rhs: f64 = (0..D).map(|i| sign * n[i] * p[i]).sum();
        c.le(vec![(row, rhs)]);
    }
    c.le(vec![(vec![(D, 1.0)], 1.0)]);
    c.linear(D, -1.0);
    match c.solve()? {
        Outcome::Solved { x, .. } => Ok(x[D] > 1e-7),
        Outcome::Infeasible { .. } => Ok(false),
    }
}

fn classify<const D: usize>(planes: &[([f64; D], [f64; D])]) -> Result<GraspClass, StiffnessError> {
    let inner = halfspaces_intersect(planes, 1.0)?;
    let outer = halfspaces_intersect(planes, -1.0)?;
    Ok(match (inner, outer) {
        (true, false) => GraspClass::OutsideIn,
        (false, true) => GraspClass::InsideOut,
        (false, false) => GraspClass::Mixed,
        (true, true) => GraspClass::Unconstrained,
    })
}

/// Planar grasp class of contact points `p` with outward normals `n` (§3.2.2).
pub fn classify_planar(
    contacts: &[(Vector2<f64>, Vector2<f64>)],
) -> Result<GraspClass, StiffnessError> {
    if contacts.is_empty() {
        return Err(StiffnessError::NoSprings);
    }
    let planes: Vec<([f64; 2], [f64; 2])> = contacts
        .iter()
        .map(|(p, n)| ([p.x, p.y], [n.x, n.y]))
        .collect();
    classify(&planes)
}

/// Spatial grasp class of point contacts (§3.3.2 "outside-in grasp on a convex object").
pub fn classify_spatial(
    contacts: &[crate::contact::PointContact],
) -> Result<GraspClass, StiffnessError> {
    if contacts.is_empty() {
        return Err(StiffnessError::NoSprings);
    }
    let planes: Vec<([f64; 3], [f64; 3])> = contacts
        .iter()
        .map(|c| ([c.p.x, c.p.y, c.p.z], [c.n.x, c.n.y, c.n.z]))
        .collect();
    classify(&planes)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stiffness::spring::{LinearSpring, TipMotion};
    use proptest::prelude::*;

    fn planar_set(springs: &[(Vector2<f64>, Vector2<f64>, f64)]) -> SpringSet {
        SpringSet {
            linear: springs
                .iter()
                .map(|(p, k, s)| {
                    LinearSpring::planar(*p, k.normalize(), *s, 0.0, TipMotion::Stick).unwrap()
                })
                .collect(),
            angular: vec![],
        }
    }

    /// A random SPD 3×3 from a seed vector.
    fn spd(v: &[f64], scale: f64) -> Matrix3<f64> {
        let a = Matrix3::from_column_slice(&v[..9]);
        a * a.transpose() * scale + Matrix3::identity() * (0.1 * scale)
    }

    proptest! {
        /// A `K` with an exact compliance centre `C` (block diagonal there), seen from another
        /// point: the centre is found and the coupling there is zero; anywhere else it is not.
        #[test]
        fn decoupling_center_finds_an_exact_centre(
            v in proptest::collection::vec(-1.0..1.0f64, 18),
            c in proptest::collection::vec(-0.1..0.1f64, 3),
            q in proptest::collection::vec(-0.1..0.1f64, 3),
        ) {
            let mut k = Matrix6::zeros();
            k.fixed_view_mut::<3, 3>(0, 0).copy_from(&spd(&v[..9], 500.0));
            k.fixed_view_mut::<3, 3>(3, 3).copy_from(&spd(&v[9..], 0.5));
            let center = Point3::new(c[0], c[1], c[2]);
            let reference = Point3::new(q[0], q[1], q[2]);
            let kq = change_reference(&k, &center, &reference);
            let d = decoupling_center(&kq, &reference).expect("K_t PD");
            prop_assert!((d.center - center).norm() < 1e-7, "{:?} vs {center:?}", d.center);
            prop_assert!(d.coupling.expect("PD blocks") < 1e-7, "coupling {:?}", d.coupling);
            let away = center + Vector3::new(0.01, -0.02, 0.015);
            prop_assert!(normalized_coupling(&kq, &reference, &away).expect("PD") > 1e-4);
        }

        /// The normalized coupling is below 1 exactly when `K` is positive definite.
        #[test]
        fn normalized_coupling_below_one_iff_positive_definite(
            v in proptest::collection::vec(-1.0..1.0f64, 36),
        ) {
            let a = Matrix6::from_column_slice(&v);
            let k = a * a.transpose() - Matrix6::identity() * 0.3;
            let o = Point3::origin();
            let blocks_pd = nalgebra::SymmetricEigen::new(k.fixed_view::<3, 3>(0, 0).into_owned())
                .eigenvalues.min() > 0.0
                && nalgebra::SymmetricEigen::new(k.fixed_view::<3, 3>(3, 3).into_owned())
                    .eigenvalues.min() > 0.0;
            prop_assume!(blocks_pd);
            let c = normalized_coupling(&k, &o, &o).expect("PD blocks");
            let pd = nalgebra::SymmetricEigen::new(k).eigenvalues.min() > 0.0;
            prop_assume!((c - 1.0).abs() > 1e-9);
            prop_assert_eq!(c < 1.0, pd, "coupling {} pd {}", c, pd);
        }
    }

    #[test]
    fn planar_center_decouples() {
        let set = planar_set(&[
            (Vector2::new(0.03, 0.01), Vector2::new(1.0, 0.2), 900.0),
            (Vector2::new(-0.02, 0.02), Vector2::new(-0.3, 1.0), 400.0),
            (Vector2::new(0.0, -0.03), Vector2::new(0.5, -1.0), 700.0),
        ]);
        let k = set.stiffness(&Point3::origin()).unwrap().planar();
        let c = compliance_center_2d(&k).expect("K_t invertible");
        let kc = set
            .stiffness(&Point3::new(c.center.x, c.center.y, 0.0))
            .unwrap()
            .planar();
        assert!(
            kc.k[(0, 2)].abs() < 1e-9 && kc.k[(1, 2)].abs() < 1e-9,
            "coupling about centre: {}",
            kc.k
        );
        assert!(
            (kc.k[(2, 2)] - c.angular).abs() < 1e-9,
            "k_θ {} vs {}",
            kc.k[(2, 2)],
            c.angular
        );
        // Eq. 3.11: k_θ = Σ kᵢ μᵢ² about the centre (no preload here).
        let s: f64 = set
            .linear
            .iter()
            .map(|s| {
                let mu = cross2(
                    &Vector2::new(s.p.x - c.center.x, s.p.y - c.center.y),
                    &Vector2::new(s.k_hat.x, s.k_hat.y),
                );
                s.stiffness * mu * mu
            })
            .sum();
        assert!(
            (s - c.angular).abs() < 1e-9,
            "Σ k μ² = {s}, centre k_θ = {}",
            c.angular
        );
    }

    #[test]
    fn spatial_center_is_exact_for_a_decoupled_grasp() {
        // Three orthogonal spring pairs through c: centre exactly c.
        let c0 = Point3::new(0.01, -0.02, 0.03);
        let mut lin = Vec::new();
        for ax in [Vector3::x(), Vector3::y(), Vector3::z()] {
            for s in [1.0, -1.0] {
                let p = c0 + ax * 0.04 * s;
                lin.push(LinearSpring::new(p, ax * s, 500.0, 0.0, TipMotion::Stick).unwrap());
                let t = Vector3::new(ax.y, ax.z, ax.x);
                lin.push(LinearSpring::new(p, t, 300.0, 0.0, TipMotion::Stick).unwrap());
            }
        }
        let set = SpringSet {
            linear: lin,
            angular: vec![],
        };
        let k = set.stiffness(&Point3::origin()).unwrap();
        let c = compliance_center_3d(&k.k, &Point3::origin()).unwrap();
        assert!((c.center - c0).norm() < 1e-9, "centre {:?}", c.center);
        assert!(c.residual < 1e-9, "{}", c.residual);
        assert!(matches!(
            compliance_polyhedron_contains(&set, &c0).unwrap(),
            PolyhedronMembership::Inside { strict: true, .. }
        ));
    }

    #[test]
    fn two_hard_fingers_polyhedron_contains_the_segment() {
        // Fig. 3.11: the segment P₁P₂ is always in the compliance polyhedron; points far off
        // the contact plane to the side are not.
        let mut lin = Vec::new();
        for s in [1.0, -1.0] {
            let p = Point3::new(0.0, s * 0.03, 0.0);
            for ax in [Vector3::y() * s, Vector3::x(), Vector3::z()] {
                lin.push(LinearSpring::new(p, ax, 1.0, 0.0, TipMotion::Stick).unwrap());
            }
        }
        let set = SpringSet {
            linear: lin,
            angular: vec![],
        };
        for y in [-0.02, 0.0, 0.01] {
            let m = compliance_polyhedron_contains(&set, &Point3::new(0.0, y, 0.0)).unwrap();
            assert!(
                matches!(m, PolyhedronMembership::Inside { .. }),
                "y = {y}: {m:?}"
            );
        }
        for y in [-0.02, 0.0, 0.01] {
            let m = compliance_polyhedron_contains(&set, &Point3::new(0.0, y, 0.0)).unwrap();
            assert!(
                matches!(m, PolyhedronMembership::Inside { strict: true, .. }),
                "y = {y}: {m:?}"
            );
        }
        // Below the contacts only the two vertical springs can balance (boundary, not strict).
        let m = compliance_polyhedron_contains(&set, &Point3::new(0.0, 0.0, -0.1)).unwrap();
        assert!(
            matches!(m, PolyhedronMembership::Inside { strict: false, .. }),
            "point below the contacts: {m:?}"
        );
        // Off to the side, in the plane of the contacts, outside.
        let m = compliance_polyhedron_contains(&set, &Point3::new(0.0, 0.1, 0.0)).unwrap();
        assert!(
            !matches!(m, PolyhedronMembership::Inside { strict: true, .. }),
            "beyond P₁: {m:?}"
        );
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(16))]
        /// Cor. 3.3: a planar force-closure grasp (four frictionless contacts on the four sides
        /// of a box, randomly placed) has a non-empty compliance polygon, and the LP agrees with
        /// an explicit construction at a random cell: its stiffnesses really zero the coupling.
        #[test]
        fn force_closure_has_nonempty_polygon(a in 0.01..0.05f64, b in 0.01..0.05f64,
                                              s in proptest::collection::vec(-0.9..0.9f64, 4)) {
            let set = planar_set(&[
                (Vector2::new(a, s[0] * b), Vector2::x(), 1.0),
                (Vector2::new(-a, s[1] * b), -Vector2::x(), 1.0),
                (Vector2::new(s[2] * a, b), Vector2::y(), 1.0),
                (Vector2::new(s[3] * a, -b), -Vector2::y(), 1.0),
            ]);
            let poly = compliance_polygon(&set, Vector2::new(-0.2, -0.2), Vector2::new(0.2, 0.2)).unwrap();
            prop_assert!(poly.area > 0.0, "empty compliance polygon");
            let c = &poly.cells[0];
            let cen = c.iter().sum::<Vector2<f64>>() / c.len() as f64;
            let PolyhedronMembership::Inside { stiffness, .. } =
                compliance_polyhedron_contains(&set, &Point3::new(cen.x, cen.y, 0.0)).unwrap()
            else { panic!("centroid must be inside") };
            let mut s2 = set.clone();
            for (sp, k) in s2.linear.iter_mut().zip(&stiffness) { sp.stiffness = k.max(1e-12); }
            let k = s2.stiffness(&Point3::new(cen.x, cen.y, 0.0)).unwrap().planar();
            prop_assert!(k.k[(0, 2)].abs() < 1e-6 && k.k[(1, 2)].abs() < 1e-6, "coupling {}", k.k);
        }
    }

    /// Planar coupling `(K_xθ, K_yθ)` about `o` of the springs with stiffnesses `k`, relative
    /// to `Σ kᵢ |μᵢ|` (0 ⇔ `o` is the compliance centre, Eq. 3.13).
    fn planar_coupling(set: &SpringSet, k: &[f64], o: &Vector2<f64>) -> f64 {
        let mut s2 = set.clone();
        for (sp, ki) in s2.linear.iter_mut().zip(k) {
            sp.stiffness = *ki;
        }
        let kk = s2.stiffness(&Point3::new(o.x, o.y, 0.0)).unwrap().planar();
        let scale: f64 = s2
            .linear
            .iter()
            .map(|sp| {
                let t = Vector2::new(sp.p.x - o.x, sp.p.y - o.y);
                sp.stiffness * cross2(&t, &Vector2::new(sp.k_hat.x, sp.k_hat.y)).abs()
            })
            .sum();
        Vector2::new(kk.k[(0, 2)], kk.k[(1, 2)]).norm() / scale.max(1e-300)
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(96))]
        /// The closed form of Eq. 3.13 against the LP of Eq. 3.39 on random planar lines and
        /// centres: inside ⇒ its stiffnesses are positive, sum to 1 and zero the coupling, and
        /// the LP (accurate to ~1e-6) finds a max-min at least as large; outside ⇒ the LP finds no strictly positive
        /// stiffnesses (margins ×100 the LP's threshold, for the solver's accuracy).
        #[test]
        fn closed_form_polygon_membership_agrees_with_lp(
            lines in proptest::collection::vec((-0.05..0.05f64, -0.05..0.05f64, 0.0..std::f64::consts::TAU), 2..8),
            ox in -0.06..0.06f64, oy in -0.06..0.06f64) {
            let sp: Vec<_> = lines.iter().map(|&(x, y, a)| (Vector2::new(x, y), Vector2::new(a.cos(), a.sin()), 1.0)).collect();
            let set = planar_set(&sp);
            let o = Vector2::new(ox, oy);
            let n = sp.len() as f64;
            let lp = compliance_polyhedron_contains(&set, &Point3::new(ox, oy, 0.0));
            let closed = planar_center_ratios(&set.linear, &o);
            // The LP never rests on infeasibility detection (stage 1 is always feasible), so it
            // always answers.
            prop_assert!(lp.is_ok(), "LP failed: {:?}", lp);
            let lp = lp.unwrap();
            let lp_t = match &lp {
                PolyhedronMembership::Inside { stiffness, .. } => stiffness.iter().copied().fold(f64::INFINITY, f64::min),
                PolyhedronMembership::Outside => -1.0,
            };
            match closed {
                PlanarRatios::Inside(k) => {
                    let (kmin, sum) = (k.iter().copied().fold(f64::INFINITY, f64::min), k.iter().sum::<f64>());
                    prop_assert!(kmin > 0.0 && (sum - 1.0).abs() < 1e-12, "k = {k:?}");
                    let c = planar_coupling(&set, &k, &o);
                    prop_assert!(c < 1e-10, "relative coupling {c:e} with k = {k:?}");
                    prop_assert!(lp_t >= kmin * (1.0 - 1e-4) || kmin < 1e-5 / n,
                                 "LP max-min {lp_t:e} below the closed form's {kmin:e}: {lp:?}");
                }
                PlanarRatios::Outside => {
                    prop_assert!(lp_t < 1e-5 / n, "closed form says outside, LP finds min k = {lp_t:e}: {lp:?}");
                }
                PlanarRatios::Undecided => {}
            }
        }
    }

    #[test]
    fn closed_form_handles_collinear_moments_and_lines_through_the_centre() {
        // ±x springs through o (no moment), ±y springs at x = 0.01 and x = −0.005: both moment
        // vectors along ŷ with opposite signs, so k₄ = 2 k₃ (Eq. 3.13); k₁, k₂ free (uniform).
        let set = planar_set(&[
            (Vector2::new(0.02, 0.0), Vector2::x(), 1.0),
            (Vector2::new(-0.02, 0.0), -Vector2::x(), 1.0),
            (Vector2::new(0.01, 0.02), Vector2::y(), 1.0),
            (Vector2::new(-0.005, -0.02), -Vector2::y(), 1.0),
        ]);
        let o = Vector2::zeros();
        let PlanarRatios::Inside(k) = planar_center_ratios(&set.linear, &o) else {
            panic!("inside expected")
        };
        let expect = [0.2, 0.2, 0.2, 0.4];
        for (a, b) in k.iter().zip(expect) {
            assert!((a - b).abs() < 1e-12, "k = {k:?}, expected {expect:?}");
        }
        // Same signs: no positive combination (outside, the LP agrees).
        let set2 = planar_set(&[
            (Vector2::new(0.02, 0.0), Vector2::x(), 1.0),
            (Vector2::new(-0.02, 0.0), -Vector2::x(), 1.0),
            (Vector2::new(0.01, 0.02), Vector2::y(), 1.0),
            (Vector2::new(0.005, -0.02), -Vector2::y(), 1.0),
        ]);
        assert_eq!(
            planar_center_ratios(&set2.linear, &o),
            PlanarRatios::Outside
        );
        assert!(!matches!(
            compliance_polygon_contains(&set2, &o).unwrap(),
            PolyhedronMembership::Inside { strict: true, .. }
        ));
        // All lines through o: any stiffnesses, uniform.
        let set3 = planar_set(&[
            (Vector2::new(0.02, 0.0), Vector2::x(), 1.0),
            (Vector2::new(0.0, 0.02), Vector2::y(), 1.0),
        ]);
        assert_eq!(
            compliance_polygon_contains(&set3, &o).unwrap(),
            PolyhedronMembership::Inside {
                stiffness: vec![0.5, 0.5],
                strict: true
            }
        );
        // Non-planar input is an error, not an answer.
        let mut set4 = set.clone();
        set4.linear[0].p.z = 0.01;
        assert_eq!(
            compliance_polygon_contains(&set4, &o),
            Err(StiffnessError::NotPlanar { index: 0 })
        );
    }

    #[test]
    fn grasp_classes_of_fig_3_6() {
        let tri = |s: f64| -> Vec<(Vector2<f64>, Vector2<f64>)> {
            (0..3)
                .map(|i| {
                    let a = std::f64::consts::TAU * i as f64 / 3.0;
                    let u = Vector2::new(a.cos(), a.sin());
                    (u * 0.02, u * s)
                })
                .collect()
        };
        assert_eq!(classify_planar(&tri(1.0)).unwrap(), GraspClass::OutsideIn);
        assert_eq!(classify_planar(&tri(-1.0)).unwrap(), GraspClass::InsideOut);
        // Mixed: an outer pair on x = ±2 and an inner pair on y = ±1 of a frame-shaped object
        // whose inner normals point into the hole.
        let mixed = vec![
            (Vector2::new(2.0, 0.0), Vector2::x()),
            (Vector2::new(-2.0, 0.0), -Vector2::x()),
            (Vector2::new(0.0, 1.0), -Vector2::y()),
            (Vector2::new(0.0, -1.0), Vector2::y()),
        ];
        assert_eq!(classify_planar(&mixed).unwrap(), GraspClass::Mixed);
        let same_side = vec![
            (Vector2::new(0.0, 0.0), Vector2::x()),
            (Vector2::new(0.0, 1.0), Vector2::x()),
        ];
        assert_eq!(
            classify_planar(&same_side).unwrap(),
            GraspClass::Unconstrained
        );
        use crate::contact::{ContactModel, PointContact};
        let cube: Vec<_> = [Vector3::x(), -Vector3::x(), Vector3::y(), -Vector3::z()]
            .iter()
            .map(|n| {
                PointContact::new(Point3::from(n * 0.02), *n, ContactModel::Frictionless).unwrap()
            })
            .collect();
        assert_eq!(classify_spatial(&cube).unwrap(), GraspClass::OutsideIn);
    }
}
