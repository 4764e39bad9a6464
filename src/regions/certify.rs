//! Test-only certification: an independent force-closure checker (a Clarabel LP on the contact
//! generators, Thm. 2.5 / Goldman–Tucker), written without the region code, and sampling of
//! region products.
//!
//! A grasp with generator wrenches `wᵢ` (columns of `W`) is force-closure iff `rank W` equals the
//! wrench-space dimension and a strictly positive combination vanishes (Thm. 2.5). The margin
//! used here is `max s` s.t. `W λ = 0`, `Σλ = 1`, `λᵢ ≥ s`: positive iff force-closure (given
//! full rank). Moments are divided by a length scale so the columns are commensurate.

use clarabel::solver::SupportedConeT::{NonnegativeConeT, SecondOrderConeT, ZeroConeT};
use nalgebra::{DMatrix, Vector2, Vector3};

use super::conic::minimize;
use super::two_friction::EdgeRegion;
use crate::contact::{ContactModel, PlanarContact, PlanarModel, PointContact};

/// Positive-combination margin of wrench columns (each of dimension `d`), or −1 if rank-deficient.
fn margin_of(columns: &[Vec<f64>]) -> f64 {
    let d = columns[0].len();
    let m = columns.len();
    let w = DMatrix::from_fn(d, m, |i, j| columns[j][i]);
    if w.rank(1e-9 * w.norm()) < d {
        return -1.0;
    }
    // Variables (λ₁..λ_m, s); minimize −s.
    let mut rows = Vec::new();
    let mut b = Vec::new();
    for i in 0..d {
        let mut r: Vec<f64> = columns.iter().map(|c| c[i]).collect();
        r.push(0.0);
        rows.push(r);
        b.push(0.0);
    }
    let mut r = vec![1.0; m];
    r.push(0.0);
    rows.push(r);
    b.push(1.0);
    for j in 0..m {
        // s − λⱼ ≤ 0
        let mut r = vec![0.0; m + 1];
        r[j] = -1.0;
        r[m] = 1.0;
        rows.push(r);
        b.push(0.0);
    }
    let mut q = vec![0.0; m + 1];
    q[m] = -1.0;
    let cones = [ZeroConeT(d + 1), NonnegativeConeT(m)];
    match minimize(&q, &rows, &b, &cones) {
        Ok(Some(x)) => x[m],
        _ => -1.0,
    }
}

/// Closure margin of a planar grasp (points, outward normals) with the given model.
pub(crate) fn planar_closure_margin(
    contacts: &[(Vector2<f64>, Vector2<f64>)],
    model: PlanarModel,
) -> f64 {
    let c0 = contacts[0].0;
    let scale = contacts
        .iter()
        .map(|(p, _)| (p - c0).norm())
        .fold(1e-9, f64::max);
    let mut cols = Vec::new();
    for (p, n) in contacts {
        let c = PlanarContact::point(p - c0, *n, model).expect("valid contact");
        for w in c.generators() {
            cols.push(vec![w.force.x, w.force.y, w.moment / scale]);
        }
    }
    margin_of(&cols)
}

/// Exact closure margin of a spatial grasp (a Clarabel SOCP on the exact friction cones):
/// `max s` s.t. `Σ Gᵢ cᵢ = 0`, `Σ f_n = 1`, `f_n ≥ s`, `‖f_t‖ ≤ μ f_n − s`, `|τ_n| ≤ μ_t f_n − s`.
/// Positive iff force-closure (given that the contact wrench matrices span R⁶), −1 if they do
/// not span.
pub(crate) fn spatial_closure_margin(contacts: &[PointContact]) -> f64 {
    let c0 = contacts[0].p.coords;
    let scale = contacts
        .iter()
        .map(|c| (c.p.coords - c0).norm())
        .fold(1e-9, f64::max);
    let mats: Vec<DMatrix<f64>> = contacts
        .iter()
        .map(|c| {
            let shifted = PointContact::new((c.p.coords - c0).into(), c.n.into_inner(), c.model)
                .expect("valid contact");
            let mut g = shifted.wrench_matrix();
            for i in 3..6 {
                for j in 0..g.ncols() {
                    g[(i, j)] /= scale;
                }
            }
            g
        })
        .collect();
    let n: usize = mats.iter().map(|g| g.ncols()).sum::<usize>() + 1;
    let all = DMatrix::from_fn(6, n - 1, |i, j| {
        let mut j = j;
        for g in &mats {
            if j < g.ncols() {
                return g[(i, j)];
            }
            j -= g.ncols();
        }
        unreachable!()
    });
    if all.rank(1e-9 * all.norm()) < 6 {
        return -1.0;
    }
    let s_col = n - 1;
    let (mut zero, mut nonneg, mut socs) = (Vec::new(), Vec::new(), Vec::new());
    let mut bz = Vec::new();
    for i in 0..6 {
        let mut r: Vec<f64> = (0..n - 1).map(|j| all[(i, j)]).collect();
        r.push(0.0);
        zero.push(r);
        bz.push(0.0);
    }
    let mut sum = vec![0.0; n];
    let mut off = 0;
    for (c, g) in contacts.iter().zip(&mats) {
        sum[off] = 1.0;
        // f_n − s ≥ 0  (b − A x ≥ 0 with A = −e_fn + e_s)
        let mut r = vec![0.0; n];
        r[off] = -1.0;
        r[s_col] = 1.0;
        nonneg.push(r);
        let (mu, mu_t) = (c.model.mu(), c.model.mu_t());
        if g.ncols() == 4 {
            for sign in [1.0, -1.0] {
                let mut r = vec![0.0; n];
                r[off] = -mu_t;
                r[off + 3] = sign;
                r[s_col] = 1.0;
                nonneg.push(r);
            }
        }
        if g.ncols() >= 3 {
            let mut r0 = vec![0.0; n];
            r0[off] = -mu;
            r0[s_col] = 1.0;
            let mut r1 = vec![0.0; n];
            r1[off + 1] = -1.0;
            let mut r2 = vec![0.0; n];
            r2[off + 2] = -1.0;
            socs.push([r0, r1, r2]);
        }
        off += g.ncols();
    }
    zero.push(sum);
    bz.push(1.0);
    let n_zero = zero.len();
    let n_nonneg = nonneg.len();
    let mut rows = zero;
    let mut b = bz;
    rows.extend(nonneg);
    b.extend(std::iter::repeat_n(0.0, n_nonneg));
    let n_soc = socs.len();
    for blk in socs {
        rows.extend(blk);
        b.extend([0.0; 3]);
    }
    let mut cones = vec![ZeroConeT(n_zero), NonnegativeConeT(n_nonneg)];
    cones.extend(std::iter::repeat_n(SecondOrderConeT(3), n_soc));
    let mut q = vec![0.0; n];
    q[s_col] = -1.0;
    match minimize(&q, &rows, &b, &cones) {
        Ok(Some(x)) => x[s_col],
        _ => -1.0,
    }
}

/// Outcome of sampling a region product.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Certificate {
    pub samples: usize,
    pub all_closure: bool,
    pub min_margin: f64,
    pub failures: usize,
}

/// splitmix64 in [0, 1).
pub(crate) struct Rng(u64);
impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }
    pub fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Samples `samples` grasps from the product of planar edge regions (all end-point
/// combinations first, then uniform) and checks each with [`planar_closure_margin`].
pub(crate) fn certify_planar(
    regions: &[EdgeRegion],
    model: PlanarModel,
    samples: usize,
) -> Certificate {
    let k = regions.len();
    let mut rng = Rng::new(0x5EED);
    let mut min_margin = f64::INFINITY;
    let mut failures = 0;
    for i in 0..samples {
        let contacts: Vec<_> = regions
            .iter()
            .enumerate()
            .map(|(j, r)| {
                let lambda = if i < (1 << k) {
                    ((i >> j) & 1) as f64
                } else {
                    rng.next()
                };
                (r.point_at(lambda), r.edge.normal)
            })
            .collect();
        let m = planar_closure_margin(&contacts, model);
        min_margin = min_margin.min(m);
        if m <= 0.0 {
            failures += 1;
        }
    }
    Certificate {
        samples,
        all_closure: failures == 0,
        min_margin,
        failures,
    }
}

/// Samples grasps from the product of disks (center, face normal, in-plane axes u, v, radius).
pub(crate) fn certify_disks(
    disks: &[super::soft_fingers::DiskRegion],
    model: ContactModel,
    samples: usize,
) -> Certificate {
    let mut rng = Rng::new(0xD15C);
    let mut min_margin = f64::INFINITY;
    let mut failures = 0;
    for i in 0..samples {
        let contacts: Vec<_> = disks
            .iter()
            .enumerate()
            .map(|(j, d)| {
                // First samples: rim points at 8 angles per disk combination, then uniform.
                let (rho, th) = if i < 512 {
                    (
                        1.0,
                        std::f64::consts::TAU * (((i >> (3 * j)) & 7) as f64) / 8.0,
                    )
                } else {
                    (rng.next().sqrt(), std::f64::consts::TAU * rng.next())
                };
                PointContact::new(d.point_at(rho, th).into(), d.normal, model)
                    .expect("valid contact")
            })
            .collect();
        let m = spatial_closure_margin(&contacts);
        min_margin = min_margin.min(m);
        if m <= 0.0 {
            failures += 1;
        }
    }
    Certificate {
        samples,
        all_closure: failures == 0,
        min_margin,
        failures,
    }
}

/// Clarabel solution of the two-edge independent-region program in an independent
/// parametrization: sub-segments `[lo₁, hi₁]`, `[lo₂, hi₂]`, maximize `z ≤ hi − lo` with all
/// four end-point differences in `C₁ ∩ −C₂`. Returns the optimal minimum length (0 if none).
pub(crate) fn planar_lp_optimum(
    e1: &crate::geometry::Edge2,
    e2: &crate::geometry::Edge2,
    mu: f64,
) -> f64 {
    planar_lp_sense(e1, e2, mu, 1.0).max(planar_lp_sense(e1, e2, mu, -1.0))
}

/// One sense of [`planar_lp_optimum`]: `sign = 1` squeeze (cones about `−n₁`, `n₂`),
/// `−1` spread (about `n₁`, `−n₂`).
fn planar_lp_sense(
    e1: &crate::geometry::Edge2,
    e2: &crate::geometry::Edge2,
    mu: f64,
    sign: f64,
) -> f64 {
    let phi = mu.atan();
    let rot = |v: Vector2<f64>, a: f64| {
        Vector2::new(a.cos() * v.x - a.sin() * v.y, a.sin() * v.x + a.cos() * v.y)
    };
    // Inward normals of the four cone edges (each cone as two half-planes).
    let mut normals = Vec::new();
    for axis in [-e1.normal * sign, e2.normal * sign] {
        let lo = rot(axis, -phi);
        let hi = rot(axis, phi);
        normals.push(Vector2::new(-lo.y, lo.x));
        normals.push(Vector2::new(hi.y, -hi.x));
    }
    // Variables x = (lo1, hi1, lo2, hi2, z); minimize −z.
    let mut rows = Vec::new();
    let mut b = Vec::new();
    let d = e2.p_OA - e1.p_OA;
    for n in &normals {
        for (i1, i2) in [(0, 2), (0, 3), (1, 2), (1, 3)] {
            // n·(A2 + τ2 u2 − A1 − τ1 u1) ≥ 0  ⇔  n·τ1 u1 − n·τ2 u2 ≤ n·d
            let mut r = vec![0.0; 5];
            r[i1] = n.dot(&e1.tangent);
            r[i2] = -n.dot(&e2.tangent);
            rows.push(r);
            b.push(n.dot(&d));
        }
    }
    for (lo, hi, len) in [(0, 1, e1.length), (2, 3, e2.length)] {
        let mut r = vec![0.0; 5];
        r[lo] = -1.0;
        rows.push(r);
        b.push(0.0);
        let mut r = vec![0.0; 5];
        r[hi] = 1.0;
        rows.push(r);
        b.push(len);
        let mut r = vec![0.0; 5];
        r[lo] = 1.0;
        r[hi] = -1.0;
        r[4] = 1.0;
        rows.push(r);
        b.push(0.0);
    }
    let cones = [NonnegativeConeT(rows.len())];
    let q = [0.0, 0.0, 0.0, 0.0, -1.0];
    match minimize(&q, &rows, &b, &cones) {
        Ok(Some(x)) => x[4].max(0.0),
        _ => 0.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Point3;

    fn pc(p: [f64; 3], n: [f64; 3], model: ContactModel) -> PointContact {
        PointContact::new(Point3::from(p), Vector3::from(n), model).unwrap()
    }

    #[test]
    fn checker_separates_closure_from_non_closure() {
        let soft = ContactModel::SoftFinger {
            mu: 0.5,
            mu_t: 0.001,
        };
        let hard = ContactModel::HardFinger { mu: 0.5 };
        // Opposite cube faces, soft: closure. Hard: not (free rotation about the axis).
        let opp = |m| {
            [
                pc([0.02, 0.0, 0.0], [1.0, 0.0, 0.0], m),
                pc([-0.02, 0.0, 0.0], [-1.0, 0.0, 0.0], m),
            ]
        };
        assert!(spatial_closure_margin(&opp(soft)) > 1e-6);
        assert!(spatial_closure_margin(&opp(hard)) <= 1e-9);
        // Offset so the segment leaves the friction cones (tan = 0.75 > 0.5): not closure.
        let off = [
            pc([0.02, 0.015, 0.0], [1.0, 0.0, 0.0], soft),
            pc([-0.02, -0.015, 0.0], [-1.0, 0.0, 0.0], soft),
        ];
        assert!(spatial_closure_margin(&off) <= 1e-9);
        // Three hard fingers ±x and +y face centers, μ = 0.5: closure (the lead's cube grasp).
        let three = [
            pc([0.02, 0.0, 0.0], [1.0, 0.0, 0.0], hard),
            pc([-0.02, 0.0, 0.0], [-1.0, 0.0, 0.0], hard),
            pc([0.0, 0.02, 0.0], [0.0, 1.0, 0.0], hard),
        ];
        assert!(spatial_closure_margin(&three) > 1e-6);
        // Planar: two frictional contacts facing each other vs. offset beyond the cone.
        let f = PlanarModel::Friction { mu: 0.3 };
        let v = Vector2::new;
        assert!(
            planar_closure_margin(
                &[(v(0.0, 0.0), v(0.0, -1.0)), (v(0.0, 1.0), v(0.0, 1.0))],
                f
            ) > 1e-6
        );
        assert!(
            planar_closure_margin(
                &[(v(0.0, 0.0), v(0.0, -1.0)), (v(0.5, 1.0), v(0.0, 1.0))],
                f
            ) <= 1e-9
        );
    }
}
