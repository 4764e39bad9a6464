//! A small incremental (beneath–beyond) convex hull in `D ≤ 6` dimensions, used only to get
//! the facet distances of the Ferrari–Canny wrench polytopes.
//!
//! Method: the points are *joggled* (every coordinate moved by at most [`JOGGLE`] times the
//! point set's extent, deterministically, as qhull's `QJ` option does), which puts them in
//! general position with probability one, so every facet is a simplex. Starting from a
//! maximal-volume-greedy `D`-simplex, each further point removes the facets it sees and cones
//! the horizon ridges (ridges between a visible and an invisible facet) to itself. Facets keep
//! their neighbours across each ridge, so the horizon is read off the adjacency; the new
//! facet's hyperplane is the combination of the two old facets' hyperplanes that passes through
//! the new point (`O(D)`, no elimination), and new facets are glued to each other through a
//! small hash table of the ridges they share.
//!
//! Cost: `O(N·F·D)` for `N` points and `F` facets (F = O(N^⌊D/2⌋) at worst).
//! The joggle perturbs facet distances by at most ≈ `joggle·extent·√D`. The result is
//! certified (closed adjacency, every facet through its vertices, every point beneath every
//! facet — checked at insertion for the points inserted after the facet, at the end for the
//! others); on failure the caller retries with a 10× larger joggle, as qhull does.

/// Initial relative joggle applied to every coordinate (multiplied by 10 on each retry).
pub(crate) const JOGGLE: f64 = 1e-8;

/// A simplicial facet: its vertices, the facet across the ridge opposite each vertex, its
/// outward unit normal and offset (`normal·x = offset` on the facet).
#[derive(Clone, Copy)]
struct Facet<const D: usize> {
    verts: [u32; D],
    nbr: [u32; D],
    normal: [f64; D],
    offset: f64,
    /// Index of the last point that saw this facet.
    mark: u32,
    /// How many points of the insertion sequence came before this facet (only those need to
    /// be checked against it at the end: later ones were, when they were inserted).
    born: u32,
    alive: bool,
}

/// No facet / no vertex.
const NONE: u32 = u32::MAX;

fn dot<const D: usize>(a: &[f64; D], b: &[f64; D]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Unit normal of the hyperplane through `D` points (rows), by Gaussian elimination with full
/// pivoting on the `(D−1)×D` difference matrix. `None` if the points are affinely dependent.
fn hyperplane<const D: usize>(
    pts: &[[f64; D]],
    verts: &[u32; D],
    tol: f64,
) -> Option<([f64; D], f64)> {
    let p0 = pts[verts[0] as usize];
    let mut a = [[0.0; D]; D];
    for r in 1..D {
        let p = pts[verts[r] as usize];
        for c in 0..D {
            a[r - 1][c] = p[c] - p0[c];
        }
    }
    let rows = D - 1;
    let mut perm: [usize; D] = std::array::from_fn(|i| i);
    for i in 0..rows {
        // Full pivot over rows i.. and (permuted) columns i..
        let (mut br, mut bc, mut bv) = (i, i, 0.0);
        for (r, row) in a.iter().enumerate().take(rows).skip(i) {
            for c in i..D {
                let v = row[perm[c]].abs();
                if v > bv {
                    (br, bc, bv) = (r, c, v);
                }
            }
        }
        if bv <= tol {
            return None;
        }
        a.swap(i, br);
        perm.swap(i, bc);
        let pivot_row = a[i];
        let piv = pivot_row[perm[i]];
        for (r, row) in a.iter_mut().enumerate().take(rows) {
            if r != i {
                let f = row[perm[i]] / piv;
                if f != 0.0 {
                    for (x, p) in row.iter_mut().zip(&pivot_row) {
                        *x -= f * p;
                    }
                }
            }
        }
    }
    // Reduced form: pivot columns perm[0..rows], free column perm[D−1].
    let free = perm[D - 1];
    let mut n = [0.0; D];
    n[free] = 1.0;
    for i in 0..rows {
        n[perm[i]] = -a[i][free] / a[i][perm[i]];
    }
    let norm = dot(&n, &n).sqrt();
    for x in &mut n {
        *x /= norm;
    }
    Some((n, dot(&n, &p0)))
}

/// Deterministic xorshift in [−1, 1].
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

/// The smallest signed distance from the origin to a facet hyperplane of `conv(points)`
/// (positive when the origin is strictly inside), or `0.0` when the hull is not
/// full-dimensional (no ball fits). `None` only if the joggled construction fails numerically
/// (the caller retries with a larger joggle).
pub(crate) fn min_facet_distance<const D: usize>(points: &[[f64; D]], joggle: f64) -> Option<f64> {
    const { assert!(D >= 2 && D <= 6, "ridge keys pack D − 2 ≤ 4 vertex ids") };
    let extent = points
        .iter()
        .flat_map(|p| p.iter())
        .fold(0.0f64, |m, x| m.max(x.abs()));
    if points.len() <= D || extent == 0.0 {
        return Some(0.0);
    }
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    let jog = joggle * extent;
    let pts: Vec<[f64; D]> = points
        .iter()
        .map(|p| std::array::from_fn(|i| p[i] + jog * rng.next()))
        .collect();
    let dim_tol = 1e-7 * extent;
    // Greedy simplex: farthest point from the affine hull of those chosen so far.
    let mut chosen: Vec<usize> = Vec::with_capacity(D + 1);
    let start = (0..pts.len())
        .max_by(|&a, &b| pts[a][0].total_cmp(&pts[b][0]))
        .unwrap_or(0);
    chosen.push(start);
    let mut basis: Vec<[f64; D]> = Vec::with_capacity(D);
    let origin = pts[start];
    for _ in 0..D {
        let mut best = (0.0, usize::MAX, [0.0; D]);
        for (i, p) in pts.iter().enumerate() {
            let mut v: [f64; D] = std::array::from_fn(|k| p[k] - origin[k]);
            for b in &basis {
                let c = dot(&v, b);
                for k in 0..D {
                    v[k] -= c * b[k];
                }
            }
            let d = dot(&v, &v).sqrt();
            if d > best.0 {
                best = (d, i, v);
            }
        }
        if best.0 <= dim_tol {
            return Some(0.0);
        }
        let (d, i, v) = best;
        basis.push(std::array::from_fn(|k| v[k] / d));
        chosen.push(i);
    }
    let mut centre = [0.0; D];
    for &i in &chosen {
        for k in 0..D {
            centre[k] += pts[i][k] / (D + 1) as f64;
        }
    }
    let plane_tol = 1e-14 * extent;
    // Outward hyperplane through `D` points by elimination (initial simplex and fallback).
    let plane = |verts: &[u32; D]| -> Option<([f64; D], f64)> {
        let (mut n, mut off) = hyperplane(&pts, verts, plane_tol)?;
        if dot(&n, &centre) > off {
            for x in &mut n {
                *x = -*x;
            }
            off = -off;
        }
        Some((n, off))
    };
    // Room for the ≈ 50 facets per point of a grasp's 6-D hull without reallocation.
    let mut facets: Vec<Facet<D>> = Vec::with_capacity(64 * pts.len());
    let mut fresh: Vec<u32> = Vec::new();
    // Facet `a` of the initial simplex omits `chosen[a]`; its ridge opposite `chosen[b]` is
    // shared with facet `b`.
    for a in 0..=D {
        let mut verts = [0u32; D];
        let mut nbr = [NONE; D];
        let mut k = 0;
        for (b, &c) in chosen.iter().enumerate() {
            if b != a {
                verts[k] = c as u32;
                nbr[k] = b as u32;
                k += 1;
            }
        }
        let (normal, offset) = plane(&verts)?;
        facets.push(Facet {
            verts,
            nbr,
            normal,
            offset,
            mark: NONE,
            born: (D + 1) as u32,
            alive: true,
        });
    }
    // Remaining points, farthest from the centre first (extreme points early prune the rest).
    let mut order: Vec<usize> = (0..pts.len()).filter(|i| !chosen.contains(i)).collect();
    let dist2 = |i: usize| -> f64 { (0..D).map(|k| (pts[i][k] - centre[k]).powi(2)).sum() };
    order.sort_by(|&a, &b| dist2(b).total_cmp(&dist2(a)));
    let vis_tol = 1e-13 * extent;
    let mut visible: Vec<u32> = Vec::new();

    // Ridges through the new point: (its other D − 2 ≤ 4 vertices, sorted and packed into a
    // u128; facet; slot).
    let mut keys: Vec<(u128, u32, usize)> = Vec::new();
    let mut table: Vec<(u128, u32, usize)> = Vec::new();
    const MATCHED: u32 = NONE - 1;
    let mut alive: Vec<u32> = (0..=D as u32).collect();
    for (r, &pi) in order.iter().enumerate() {
        let p = &pts[pi];
        let mark = pi as u32;
        let born = (D + 1 + r) as u32;
        visible.clear();
        for &id in &alive {
            let f = &mut facets[id as usize];
            if dot(&f.normal, p) - f.offset > vis_tol {
                f.mark = mark;
                visible.push(id);
            }
        }
        if visible.is_empty() {
            continue;
        }
        fresh.clear();
        keys.clear();
        for &fv in &visible {
            let f = facets[fv as usize];
            let hf = dot(&f.normal, p) - f.offset;
            for k in 0..D {
                let g = f.nbr[k] as usize;
                if facets[g].mark == mark {
                    continue; // interior ridge of the visible region
                }
                // Horizon ridge (f without verts[k]): the new facet is its cone to p. Its
                // hyperplane contains the ridge, so its normal lies in span(n_f, n_g), and
                // `h_f n_g − h_g n_f` (h = signed height of p, h_f > 0 ≥ h_g up to vis_tol) is
                // the combination through p: a positive combination, free of cancellation.
                let gf = &facets[g];
                let hg = dot(&gf.normal, p) - gf.offset;
                let mut normal: [f64; D] =
                    std::array::from_fn(|c| hf * gf.normal[c] - hg * f.normal[c]);
                let mut offset = hf * gf.offset - hg * f.offset;
                let mut verts = f.verts;
                verts[k] = mark;
                let norm = dot(&normal, &normal).sqrt();
                if norm > 1e-3 * hf {
                    for x in &mut normal {
                        *x /= norm;
                    }
                    offset /= norm;
                } else {
                    // f and g nearly coplanar: the combination is ill-conditioned.
                    (normal, offset) = plane(&verts)?;
                }
                let id = facets.len() as u32;
                let slot = facets[g].nbr.iter().position(|&x| x == fv)?;
                facets[g].nbr[slot] = id;
                let mut nbr = [NONE; D];
                nbr[k] = g as u32;
                let facet = Facet {
                    verts,
                    nbr,
                    normal,
                    offset,
                    mark: NONE,
                    born,
                    alive: true,
                };
                facets.push(facet);
                fresh.push(id);
                for j in (0..D).filter(|&j| j != k) {
                    let mut key = [0u32; D];
                    let mut m = 0;
                    for (t, &v) in verts.iter().enumerate() {
                        if t != j && t != k {
                            // Insertion into the sorted prefix (at most 4 entries).
                            let mut q = m;
                            while q > 0 && key[q - 1] > v {
                                key[q] = key[q - 1];
                                q -= 1;
                            }
                            key[q] = v;
                            m += 1;
                        }
                    }
                    let packed = key[..m]
                        .iter()
                        .fold(0u128, |acc, &v| (acc << 32) | u128::from(v));
                    keys.push((packed, id, j));
                }
            }
        }
        for &fv in &visible {
            facets[fv as usize].alive = false;
        }
        alive.retain(|&id| facets[id as usize].alive);
        alive.extend_from_slice(&fresh);

        // Each ridge through p is shared by exactly two new facets; anything else means the
        // visible region was not a topological ball (round-off broke a visibility decision).
        // Pairs are matched in an open-addressing table (keys are distinct vertex sets).
        let size = (2 * keys.len()).next_power_of_two();
        let bits = size.trailing_zeros();
        table.clear();
        table.resize(size, (0, NONE, 0));
        for &(key, id, slot) in &keys {
            // Fibonacci hashing of the packed ids.
            let mut h = (((key ^ (key >> 64)) as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
                >> (64 - bits)) as usize;
            loop {
                let e = &mut table[h];
                if e.1 == NONE {
                    *e = (key, id, slot);
                    break;
                }
                if e.0 == key {
                    if e.1 == MATCHED {
                        return None; // a third facet on this ridge
                    }
                    let (other, oslot) = (e.1, e.2);
                    e.1 = MATCHED;
                    facets[id as usize].nbr[slot] = other;
                    facets[other as usize].nbr[oslot] = id;
                    break;
                }
                h = (h + 1) & (size - 1);
            }
        }
        if table.iter().any(|e| e.1 != NONE && e.1 != MATCHED) {
            return None; // a ridge of only one new facet
        }
    }

    // Certify the result: a closed facet complex (every ridge shared with a live neighbour that
    // points back), every facet through its own vertices, every (joggled) point beneath every
    // facet. A violation means round-off in a near-degenerate simplex broke a visibility
    // decision; the caller then retries with a larger joggle.
    // Tolerance: the joggle itself (the accuracy the result claims anyway); round-off in thin
    // simplices is ≈ 1e-16/joggle relative, far below, while a broken hull is off by far more.
    let check_tol = jog;
    let mut best = f64::INFINITY;
    let sequence: Vec<usize> = chosen.iter().chain(&order).copied().collect();
    for &id in &alive {
        let f = &facets[id as usize];
        for &g in &f.nbr {
            let g = facets.get(g as usize)?;
            if !g.alive || !g.nbr.contains(&id) {
                return None;
            }
        }
        if f.verts
            .iter()
            .any(|&v| (dot(&f.normal, &pts[v as usize]) - f.offset).abs() > check_tol)
        {
            return None;
        }
        if sequence[..f.born as usize]
            .iter()
            .any(|&i| dot(&f.normal, &pts[i]) - f.offset > check_tol)
        {
            return None;
        }
        best = best.min(f.offset);
    }
    Some(best)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Brute force: every `D`-subset's hyperplane that supports all points is a facet.
    pub(crate) fn brute_force<const D: usize>(pts: &[[f64; D]]) -> f64 {
        let n = pts.len();
        let mut best = f64::INFINITY;
        let mut idx: Vec<usize> = (0..D).collect();
        loop {
            let verts: [u32; D] = std::array::from_fn(|i| idx[i] as u32);
            if let Some((nrm, off)) = hyperplane(pts, &verts, 1e-12) {
                let side: Vec<f64> = pts.iter().map(|p| dot(&nrm, p) - off).collect();
                let (lo, hi) = side
                    .iter()
                    .fold((0.0f64, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
                if hi <= 1e-10 {
                    best = best.min(off);
                } else if lo >= -1e-10 {
                    best = best.min(-off);
                }
            }
            // Next combination.
            let mut i = D;
            loop {
                if i == 0 {
                    return best;
                }
                i -= 1;
                if idx[i] < n - D + i {
                    idx[i] += 1;
                    for j in i + 1..D {
                        idx[j] = idx[j - 1] + 1;
                    }
                    break;
                }
            }
        }
    }

    /// The hull distance with the same retry policy as `quality`, and the joggle that worked.
    pub(crate) fn with_retry<const D: usize>(p: &[[f64; D]]) -> (f64, f64) {
        for k in 0..4 {
            let jog = JOGGLE * 10f64.powi(k);
            if let Some(d) = min_facet_distance(p, jog) {
                return (d, jog);
            }
        }
        panic!("hull failed at every joggle for {p:?}");
    }

    fn pts<const D: usize>(n: usize) -> impl Strategy<Value = Vec<[f64; D]>> {
        proptest::collection::vec(proptest::array::uniform::<_, D>(-1.0..1.0f64), n)
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn hull_matches_brute_force_3d(p in pts::<3>(12)) {
            let (a, jog) = with_retry(&p);
            let b = brute_force(&p);
            prop_assert!((a - b).abs() < 10.0 * jog, "hull {a} vs brute force {b} (joggle {jog:e})");
        }

        #[test]
        fn hull_matches_brute_force_6d(p in pts::<6>(11)) {
            let (a, jog) = with_retry(&p);
            let b = brute_force(&p);
            prop_assert!((a - b).abs() < 10.0 * jog, "hull {a} vs brute force {b} (joggle {jog:e})");
        }
    }

    #[test]
    fn cube_and_cross_polytope_closed_forms() {
        // The cube [−1, 1]³ (8 vertices): distance 1 to every facet.
        let mut cube = Vec::new();
        for i in 0..8 {
            cube.push([0, 1, 2].map(|k| if i >> k & 1 == 1 { 1.0 } else { -1.0 }));
        }
        let (d, _) = with_retry(&cube);
        assert!((d - 1.0).abs() < 1e-7, "cube facet distance {d}");
        // The 6D cross-polytope ±e_k: facets at 1/√6.
        let mut cross = Vec::new();
        for k in 0..6 {
            for s in [-1.0, 1.0] {
                let mut p = [0.0; 6];
                p[k] = s;
                cross.push(p);
            }
        }
        let (d, _) = with_retry(&cross);
        assert!((d - 6f64.sqrt().recip()).abs() < 1e-7, "cross-polytope {d}");
        // A flat set has no interior.
        let flat: Vec<[f64; 3]> = cube.iter().map(|p| [p[0], p[1], 0.0]).collect();
        assert_eq!(min_facet_distance(&flat, JOGGLE), Some(0.0));
    }
}
