//! Ferrari–Canny ε (L1 and L∞) by vertex enumeration of the *polar* of the grasp wrench space, for
//! grasps with at most three internal-force dimensions: three hard fingers (the hand's case),
//! two hard fingers with up to three frictionless contacts, seven to nine frictionless
//! contacts, … Everything else goes to the hull of [`super::hull`].
//!
//! # Method
//! `W₁ = conv({0} ∪ {w_q})` has the origin in its interior iff its polar
//! `P* = {v ∈ R⁶ : w_q·v ≤ 1 ∀q}` is bounded, and then each facet `{w : v·w = 1}` of `W₁` is a
//! vertex `v` of `P*`, at distance `1/|v|` from the origin:
//!
//! ```text
//!   ε = 1 / max { |v| : v a vertex of P* }.
//! ```
//!
//! Contact `i`'s generators are `w = Eᵢ g` with `Eᵢ` a 6×rᵢ wrench basis, so its constraints
//! see only `yᵢ = Eᵢᵀ v`:
//! - hard finger (μ > 0): `rᵢ = 3`, `g = f_k` the pyramid edges (unit normal force),
//!   `Eᵢ = [I; [pᵢ]× / L]`;
//! - frictionless (or μ = 0): `rᵢ = 1`, `g = 1`, `Eᵢ` the unit-normal-force wrench.
//!
//! Every generator has unit normal force, so `Qᵢ = {y : g_k·y ≤ 1}` is a pointed cone with apex
//! `aᵢ` (`−nᵢ`, resp. `1`) and extreme rays `dᵢₖ` (`±f_k × f_{k+1}` towards `nᵢ` — the pyramid's
//! polar — resp. `−1`): `Qᵢ = aᵢ + cone{dᵢₖ}`. Stacking `y = Eᵀv` (`E = [E₁ … Eₙ]`,
//! `6 × Σrᵢ`, rank 6, `M = EEᵀ`): `y ∈ range Eᵀ ⟺ N y = 0`, `N` an orthonormal basis of the
//! `p = Σrᵢ − 6` internal forces (`null E`, from a Householder QR of `Eᵀ`). Hence
//!
//! ```text
//!   P* = { M⁻¹E(a + Dλ) : λ ∈ Λ },   Λ = { λ ≥ 0 : Cλ = b },   C = N D (p × R),  b = −N a,
//! ```
//!
//! a linear image of `Λ`. Each vertex of `P*` is the image of a vertex of `Λ` (the preimage of
//! an exposed point is a face, and `Λ` is pointed), i.e. of a basic feasible solution, and every
//! BFS maps into `P*`; so `1/ε` is the largest `|v|` over the `C(R, p)` bases (`p × p` Cramer
//! solves; `R = Σ mᵢ` rays). `Dλ = 0, λ ≥ 0 ⇒ λ = 0` (each `Qᵢ` is pointed), so `P*` is
//! unbounded — not force closure, `ε = 0` — iff `Λ` is, iff some feasible basis `B` has a
//! non-basic column with `B⁻¹c_q ≤ 0` (the simplex method's unboundedness certificate, which
//! exists whenever `Λ` is unbounded: Bland's rule terminates with one).
//!
//! L∞ (`W∞ = ⊕ᵢ conv({0} ∪ {wᵢₖ})`) is the same enumeration with one normal-force budget
//! `sⱼ` per contact (`Polar::linf`).
//!
//! Cost for three hard fingers, `m = 8`: one 9×6 QR, one 6×6 Cholesky and 2,024 3×3 solves
//! (L1); for L∞ the same triples with three right-hand sides plus 852 3×3 solves for the bases
//! with several budgets.

use super::quality::Norm;
use crate::combinatorics::{for_each_subset, n_choose_k};
use crate::contact::{ContactModel, PointContact};
use nalgebra::{DMatrix, Matrix4, Vector3, Vector4, Vector6};

/// Largest number of bases enumerated before the caller falls back to the hull. A 3×3 basis
/// costs ≈ 7 ns, and the enumeration beats the hull at every `m` measured (three hard fingers:
/// 84 µs vs 0.51 ms at m = 8, 0.29 ms vs 3.1 ms at m = 16, for one run each on a busy
/// machine); the cap (≈ 70 ms) only bounds the work.
pub(crate) const MAX_BASES: usize = 10_000_000;

/// Relative feasibility tolerance on a basic solution.
const FEAS_TOL: f64 = 1e-9;
/// Relative singularity tolerance of a basis (`|det| / Π|column|` for the 3×3 Cramer solves,
/// the inverse condition number of the column-normalized basis for the others).
const SING_TOL: f64 = 1e-12;
/// Relative tolerance of the unboundedness certificate `B⁻¹c_q ≤ 0`.
const RAY_TOL: f64 = 1e-12;

/// A column of a basis system: its internal-force coordinates (first `p` entries) and its
/// image in the polar. For a ray `d`: `c = N d`, `u = M⁻¹E d`; for contact `j`'s apex:
/// `c = bⱼ = −Nⱼ aⱼ`, `u = M⁻¹Eⱼ aⱼ`.
#[derive(Clone, Copy)]
struct Col {
    c: [f64; 3],
    u: Vector6<f64>,
}

/// The polar of one grasp, ready for enumeration.
struct Polar {
    /// Internal-force dimensions, 1..=3.
    p: usize,
    rays: Vec<Col>,
    apexes: Vec<Col>,
    /// `b = Σ bⱼ` and `u₀ = Σ uⱼ`: the stacked apex.
    apex: Col,
}

/// The largest `|v|²` over the vertices of the polar of the `norm` grasp wrench space, or
/// `None` when it is unbounded (the grasp is not force closure). `sets[i]` are contact `i`'s
/// scaled generators `(f, p × f / L)` in the order of [`PointContact::linearized`] (cyclic
/// around the cone). `Err(())` when the method does not apply (soft fingers, `p > 3`, more
/// than [`MAX_BASES`] bases): use the hull.
pub(crate) fn max_polar_norm_sq(
    contacts: &[PointContact],
    sets: &[Vec<[f64; 6]>],
    length: f64,
    norm: Norm,
) -> Result<Option<f64>, ()> {
    let Some(polar) = Polar::new(contacts, sets, length)? else {
        return Ok(None);
    };
    let (n, r, p) = (polar.apexes.len(), polar.rays.len(), polar.p);
    let bases = match norm {
        Norm::L1 => n_choose_k(r, p),
        Norm::LInf => (1..=n.min(p + 1))
            .map(|s| n_choose_k(n, s).saturating_mul(n_choose_k(r, p + 1 - s)))
            .fold(0usize, usize::saturating_add),
    };
    if bases > MAX_BASES {
        return Err(());
    }
    Ok(match norm {
        Norm::L1 => polar.l1(),
        Norm::LInf => polar.linf(),
    })
}

impl Polar {
    /// `Ok(None)`: certainly not force closure (no internal force, or rank < 6).
    fn new(
        contacts: &[PointContact],
        sets: &[Vec<[f64; 6]>],
        length: f64,
    ) -> Result<Option<Polar>, ()> {
        debug_assert_eq!(contacts.len(), sets.len());
        // The wrench basis columns of every contact, its apex (in its own coordinates) and
        // its rays (first column of its block, block width, ray in block coordinates).
        let mut cols: Vec<Vector6<f64>> = Vec::with_capacity(9);
        let mut blocks: Vec<(usize, usize, Vector3<f64>)> = Vec::with_capacity(contacts.len());
        let mut rays: Vec<(usize, usize, Vector3<f64>)> = Vec::with_capacity(24);
        for (c, set) in contacts.iter().zip(sets) {
            let first = cols.len();
            let hard = match c.model {
                ContactModel::Frictionless => false,
                ContactModel::HardFinger { mu } => mu > 0.0,
                ContactModel::SoftFinger { mu, mu_t } => {
                    if mu_t > 0.0 {
                        return Err(());
                    }
                    mu > 0.0
                }
            };
            if hard {
                let n = c.n.into_inner();
                let p = c.p.coords / length;
                // E_i = [I; [p]×/L]: column j is the scaled wrench of the unit force e_j at p.
                for j in 0..3 {
                    let e = Vector3::ith(j, 1.0);
                    let m = p.cross(&e);
                    cols.push(Vector6::new(e.x, e.y, e.z, m.x, m.y, m.z));
                }
                blocks.push((first, 3, -n));
                let f: Vec<Vector3<f64>> =
                    set.iter().map(|w| Vector3::new(w[0], w[1], w[2])).collect();
                if f.len() < 3 {
                    return Err(());
                }
                for k in 0..f.len() {
                    let d = f[k].cross(&f[(k + 1) % f.len()]);
                    let norm = d.norm();
                    if norm == 0.0 || !norm.is_finite() {
                        return Err(());
                    }
                    let d = if d.dot(&n) < 0.0 { -d / norm } else { d / norm };
                    rays.push((first, 3, d));
                }
            } else {
                let w = set.first().ok_or(())?;
                cols.push(Vector6::from_row_slice(w));
                blocks.push((first, 1, Vector3::x()));
                rays.push((first, 1, -Vector3::x()));
            }
        }
        let sr = cols.len();
        // Σrᵢ ≤ 6: no internal force (p = 0). Every Qᵢ has a recession ray, so P* is
        // unbounded whether Eᵀ is injective or not: not force closure.
        if sr <= 6 {
            return Ok(None);
        }
        if sr > 9 {
            return Err(());
        }
        let p = sr - 6;
        let e = DMatrix::from_fn(6, sr, |r, c| cols[c][r]);
        let gram = nalgebra::Matrix6::from_fn(|r, c| (0..sr).map(|k| e[(r, k)] * e[(c, k)]).sum());
        // Rank < 6: the generators span a proper subspace, no interior.
        let Some(chol) = gram.cholesky() else {
            return Ok(None);
        };
        // N: the last p rows of Qᵀ in Eᵀ = QR (orthonormal, orthogonal to range Eᵀ).
        let qr = e.transpose().qr();
        let mut qt = DMatrix::<f64>::identity(sr, sr);
        qr.q_tr_mul(&mut qt);
        let image = |&(first, width, d): &(usize, usize, Vector3<f64>)| -> Col {
            let mut c = [0.0; 3];
            for (r, cr) in c.iter_mut().enumerate().take(p) {
                *cr = (0..width).map(|j| qt[(6 + r, first + j)] * d[j]).sum();
            }
            let ed: Vector6<f64> = (0..width).map(|j| cols[first + j] * d[j]).sum();
            Col {
                c,
                u: chol.solve(&ed),
            }
        };
        let apexes: Vec<Col> = blocks
            .iter()
            .map(|blk| {
                let a = image(blk);
                Col {
                    c: a.c.map(|x| -x),
                    u: a.u,
                }
            })
            .collect();
        let apex = apexes.iter().fold(
            Col {
                c: [0.0; 3],
                u: Vector6::zeros(),
            },
            |s, a| Col {
                c: std::array::from_fn(|k| s.c[k] + a.c[k]),
                u: s.u + a.u,
            },
        );
        Ok(Some(Polar {
            p,
            rays: rays.iter().map(image).collect(),
            apexes,
            apex,
        }))
    }

    /// Boundedness certificate that skips the per-basis ray checks: `Cᵀu > 0` for some `u`,
    /// i.e. an internal force `−Nᵀu` with every contact force strictly inside its pyramid
    /// (Thm 2.5). The natural candidate `u = b` is the projection of unit normal pushes at
    /// every contact onto the internal forces.
    fn certified_bounded(&self) -> bool {
        let b = &self.apex.c;
        self.rays.iter().all(|r| dot3(&r.c, b) > 0.0)
    }

    /// Largest `|v|²` over the BFS of `{λ ≥ 0 : Cλ = b}`, `None` if unbounded (module docs).
    fn l1(&self) -> Option<f64> {
        let check = !self.certified_bounded();
        if self.p == 3 {
            triples(&self.rays, std::slice::from_ref(&self.apex), check)
        } else {
            let cols: Vec<([f64; 4], Vector6<f64>)> = self
                .rays
                .iter()
                .map(|r| ([r.c[0], r.c[1], r.c[2], 0.0], r.u))
                .collect();
            let rhs = [self.apex.c[0], self.apex.c[1], self.apex.c[2], 0.0];
            let mut best = 0.0f64;
            let mut unbounded = false;
            for_each_subset(cols.len(), self.p, |basis| {
                if unbounded {
                    return;
                }
                let Some((v, inv)) = basic_solution(&cols, basis, self.p, &rhs, &self.apex.u)
                else {
                    return;
                };
                best = best.max(v);
                if check && has_ray(&cols, basis, self.p, &inv) {
                    unbounded = true;
                }
            });
            (!unbounded).then_some(best)
        }
    }

    /// L∞: `P∞* = {v : Σⱼ max(0, maxₖ wⱼₖ·v) ≤ 1}`. With `sⱼ` the normal-force budget of
    /// contact `j`, `yⱼ = sⱼ aⱼ + Σₖ λⱼₖ dⱼₖ` (the cone over `Qⱼ`), so
    /// `P∞* = {Σⱼ sⱼuⱼ + Σ_q λ_q u_q : s, λ ≥ 0, Σ_q λ_q c_q = Σⱼ sⱼ bⱼ, Σⱼ sⱼ ≤ 1}`; its
    /// vertices (on `Σ sⱼ = 1`) are images of the bases of the `p + 1` equations with
    /// `Σ sⱼ = 1`, at least one `sⱼ` basic. Bounded iff the L1 polar is (the same grasp is
    /// force closure). The bases with one `sⱼ = 1` are L1 systems with right-hand side `bⱼ`.
    fn linf(&self) -> Option<f64> {
        if !self.certified_bounded() {
            self.l1()?;
        }
        let p = self.p;
        let (n, r) = (self.apexes.len(), self.rays.len());
        if p == 3 {
            return Some(self.linf3());
        }
        let mut best = 0.0f64;
        // Columns in R^{p+1}: contact j's budget (−bⱼ, 1), then the rays (c_q, 0).
        let mut cols: Vec<([f64; 4], Vector6<f64>)> = Vec::with_capacity(n + r);
        for a in &self.apexes {
            let mut col = [0.0; 4];
            for (x, c) in col.iter_mut().zip(&a.c).take(p) {
                *x = -c;
            }
            col[p] = 1.0;
            cols.push((col, a.u));
        }
        for q in &self.rays {
            cols.push(([q.c[0], q.c[1], q.c[2], 0.0], q.u));
        }
        let mut rhs = [0.0; 4];
        rhs[p] = 1.0;
        let dim = p + 1;
        let mut basis = [0usize; 4];
        for s in 1..=n.min(dim) {
            for_each_subset(n, s, |sb| {
                for_each_subset(r, dim - s, |rb| {
                    basis[..s].copy_from_slice(sb);
                    for (slot, &q) in basis[s..dim].iter_mut().zip(rb) {
                        *slot = n + q;
                    }
                    if let Some((v, _)) =
                        basic_solution(&cols, &basis[..dim], dim, &rhs, &Vector6::zeros())
                    {
                        best = best.max(v);
                    }
                })
            });
        }
        Some(best)
    }

    /// [`Polar::linf`] for `p = 3` (bounded), every basis as a 3×3 system: with the budgets
    /// `S` basic and `l` the last of them, `sₗ = 1 − Σ_{j∈S∖l} sⱼ` turns the `p + 1` equations
    /// into `Σ_q λ_q c_q + Σ_{j∈S∖l} sⱼ (bₗ − bⱼ) = bₗ`, feasible for `λ, sⱼ ≥ 0`,
    /// `Σ sⱼ ≤ 1`, with `v = uₗ + Σ sⱼ (uⱼ − uₗ) + Σ λ_q u_q`. One budget is the L1 system
    /// with right-hand side `bₗ` (shared pair products, [`triples`]).
    fn linf3(&self) -> f64 {
        let n = self.apexes.len();
        let r = self.rays.len();
        let mut best = triples(&self.rays, &self.apexes, false).unwrap_or(0.0);
        let mut cols = [Col {
            c: [0.0; 3],
            u: Vector6::zeros(),
        }; 3];
        for s in 2..=n.min(4) {
            for_each_subset(n, s, |sb| {
                let l = &self.apexes[sb[s - 1]];
                for (k, &j) in sb[..s - 1].iter().enumerate() {
                    let a = &self.apexes[j];
                    cols[k] = Col {
                        c: std::array::from_fn(|i| l.c[i] - a.c[i]),
                        u: a.u - l.u,
                    };
                }
                for_each_subset(r, 4 - s, |rb| {
                    for (k, &q) in rb.iter().enumerate() {
                        cols[s - 1 + k] = self.rays[q];
                    }
                    let Some(t) = cramer3(&cols, &l.c) else {
                        return;
                    };
                    let tmax = t.iter().fold(1.0f64, |m, x| m.max(x.abs()));
                    let budgets: f64 = t[..s - 1].iter().sum();
                    if t.iter().any(|&x| x < -FEAS_TOL * tmax) || budgets > 1.0 + FEAS_TOL * tmax {
                        return;
                    }
                    let mut v = l.u;
                    for (k, col) in cols.iter().enumerate() {
                        v += col.u * t[k].max(0.0);
                    }
                    best = best.max(v.norm_squared());
                });
            });
        }
        best
    }
}

/// Cramer solve of `Σⱼ tⱼ cols[j].c = rhs` (3×3); `None` if (relatively) singular.
fn cramer3(cols: &[Col; 3], rhs: &[f64; 3]) -> Option<[f64; 3]> {
    let [a, b, c] = [&cols[0].c, &cols[1].c, &cols[2].c];
    let bc = cross3(b, c);
    let det = dot3(a, &bc);
    let scale = dot3(a, a).sqrt() * dot3(b, b).sqrt() * dot3(c, c).sqrt();
    if det.is_nan() || det.abs() <= SING_TOL * scale {
        return None;
    }
    let inv = 1.0 / det;
    Some([
        dot3(rhs, &bc) * inv,
        dot3(a, &cross3(rhs, c)) * inv,
        dot3(a, &cross3(b, rhs)) * inv,
    ])
}

fn dot3(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross3(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// The basic solution `Σⱼ tⱼ colⱼ = rhs` of the columns `basis` in the first `dim ≤ 4`
/// coordinates (padded 4×4 closed-form inverse of the column-normalized basis): `|offset +
/// Σ tⱼ uⱼ|²` and `B⁻¹`, or `None` when the basis is (relatively) singular — condition number
/// of the normalized basis above `1/SING_TOL` — or infeasible (some `tⱼ < 0`).
fn basic_solution(
    cols: &[([f64; 4], Vector6<f64>)],
    basis: &[usize],
    dim: usize,
    rhs: &[f64; 4],
    offset: &Vector6<f64>,
) -> Option<(f64, Matrix4<f64>)> {
    let mut a = Matrix4::identity();
    let mut norms = [1.0; 4];
    for (j, &q) in basis.iter().enumerate() {
        let nj = cols[q].0[..dim].iter().map(|x| x * x).sum::<f64>().sqrt();
        if nj.is_nan() || nj <= 0.0 {
            return None;
        }
        norms[j] = nj;
        for r in 0..dim {
            a[(r, j)] = cols[q].0[r] / nj;
        }
    }
    let inv_n = a.try_inverse()?;
    let cond = a.norm() * inv_n.norm();
    if cond.is_nan() || cond * SING_TOL > 1.0 {
        return None;
    }
    // B = A diag(norms) ⇒ B⁻¹ = diag(1/norms) A⁻¹.
    let inv = Matrix4::from_fn(|r, c| inv_n[(r, c)] / norms[r]);
    let t = inv * Vector4::from(*rhs);
    let tmax = t.iter().take(dim).fold(1.0f64, |m, x| m.max(x.abs()));
    if t.iter().take(dim).any(|&x| x < -FEAS_TOL * tmax) {
        return None;
    }
    let mut v = *offset;
    for (j, &q) in basis.iter().enumerate() {
        v += cols[q].1 * t[j].max(0.0);
    }
    Some((v.norm_squared(), inv))
}

/// The unboundedness certificate at a feasible basis: a non-basic column with `B⁻¹c_q ≤ 0`.
fn has_ray(
    cols: &[([f64; 4], Vector6<f64>)],
    basis: &[usize],
    dim: usize,
    inv: &Matrix4<f64>,
) -> bool {
    cols.iter().enumerate().any(|(q, col)| {
        if basis.contains(&q) {
            return false;
        }
        let z = inv * Vector4::from(col.0);
        let zmax = z.iter().take(dim).fold(0.0f64, |m, x| m.max(x.abs()));
        z.iter().take(dim).all(|&x| x <= RAY_TOL * zmax)
    })
}

/// The `p = 3` enumeration over ray triples, with the pair cross products shared by every
/// third column and every right-hand side: for the basis `(cᵢ, cⱼ, c_k)` and right-hand side
/// `b`, `det = c_k·(cᵢ × cⱼ)`, `t_k = b·(cᵢ × cⱼ)/det`, `tᵢ = c_k·(b × cⱼ)/det`,
/// `tⱼ = −c_k·(b × cᵢ)/det` (Cramer), and `v = u_b + Σ t u`. Returns the largest `|v|²` over
/// the feasible bases of every right-hand side; `check_rays` (one right-hand side): `None`
/// when some feasible basis carries the unboundedness certificate.
fn triples(rs: &[Col], rhs: &[Col], check_rays: bool) -> Option<f64> {
    debug_assert!(!check_rays || rhs.len() == 1);
    let n = rs.len();
    let norms: Vec<f64> = rs.iter().map(|r| dot3(&r.c, &r.c).sqrt()).collect();
    // β[h][q] = b_h × c_q.
    let beta: Vec<Vec<[f64; 3]>> = rhs
        .iter()
        .map(|b| rs.iter().map(|r| cross3(&b.c, &r.c)).collect())
        .collect();
    let mut bx = vec![0.0; rhs.len()];
    let mut best = 0.0f64;
    for i in 0..n {
        for j in i + 1..n {
            let x = cross3(&rs[i].c, &rs[j].c);
            for (h, b) in rhs.iter().enumerate() {
                bx[h] = dot3(&b.c, &x);
            }
            let nij = norms[i] * norms[j];
            for k in j + 1..n {
                let ck = &rs[k].c;
                let det = dot3(ck, &x);
                if det.is_nan() || det.abs() <= SING_TOL * nij * norms[k] {
                    continue;
                }
                let inv = 1.0 / det;
                for (h, b) in rhs.iter().enumerate() {
                    let t = [
                        dot3(ck, &beta[h][j]) * inv,
                        -dot3(ck, &beta[h][i]) * inv,
                        bx[h] * inv,
                    ];
                    let tmax = t.iter().fold(1.0f64, |m, x| m.max(x.abs()));
                    if t.iter().any(|&x| x < -FEAS_TOL * tmax) {
                        continue;
                    }
                    let v = b.u
                        + rs[i].u * t[0].max(0.0)
                        + rs[j].u * t[1].max(0.0)
                        + rs[k].u * t[2].max(0.0);
                    best = best.max(v.norm_squared());
                    if check_rays {
                        // Rows of B⁻¹: (cⱼ × c_k, c_k × cᵢ, cᵢ × cⱼ) / det.
                        let rows = [cross3(&rs[j].c, ck), cross3(ck, &rs[i].c), x];
                        for (q, r) in rs.iter().enumerate() {
                            if q == i || q == j || q == k {
                                continue;
                            }
                            let z = rows.map(|row| dot3(&row, &r.c) * inv);
                            let zmax = z.iter().fold(0.0f64, |m, x| m.max(x.abs()));
                            if z.iter().all(|&x| x <= RAY_TOL * zmax) {
                                return None;
                            }
                        }
                    }
                }
            }
        }
    }
    Some(best)
}
