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
///
/// Phases: joggle the points ([`joggled`]), pick a greedy initial simplex ([`greedy_simplex`]),
/// insert the other points farthest first ([`Hull::insert`]), certify the result and read off
/// the smallest facet offset ([`Hull::certified_min_offset`]).
pub(crate) fn min_facet_distance<const D: usize>(points: &[[f64; D]], joggle: f64) -> Option<f64> {
    const { assert!(D >= 2 && D <= 6, "ridge keys pack D − 2 ≤ 4 vertex ids") };
    let extent = points
        .iter()
        .flat_map(|p| p.iter())
        .fold(0.0f64, |m, x| m.max(x.abs()));
    if points.len() <= D || extent == 0.0 {
        return Some(0.0);
    }
    let jog = joggle * extent;
    let pts = joggled(points, jog);
    let Some(chosen) = greedy_simplex(&pts, 1e-7 * extent) else {
        return Some(0.0);
    };
    let mut centre = [0.0; D];
    for &i in &chosen {
        for k in 0..D {
            centre[k] += pts[i][k] / (D + 1) as f64;
        }
    }
    let points = Points {
        pts: &pts,
        centre,
        plane_tol: 1e-14 * extent,
    };
    let mut hull = Hull::simplex(points, &chosen)?;
    // Remaining points, farthest from the centre first (extreme points early prune the rest).
    let mut order: Vec<usize> = (0..pts.len()).filter(|i| !chosen.contains(i)).collect();
    let dist2 = |i: usize| -> f64 { (0..D).map(|k| (pts[i][k] - centre[k]).powi(2)).sum() };
    order.sort_by(|&a, &b| dist2(b).total_cmp(&dist2(a)));
    let vis_tol = 1e-13 * extent;
    for (r, &pi) in order.iter().enumerate() {
        hull.insert(pi, (D + 1 + r) as u32, vis_tol)?;
    }
    // Tolerance: the joggle itself (the accuracy the result claims anyway); round-off in thin
    // simplices is ≈ 1e-16/joggle relative, far below, while a broken hull is off by far more.
    let sequence: Vec<usize> = chosen.iter().chain(&order).copied().collect();
    hull.certified_min_offset(&sequence, jog)
}

/// The points, every coordinate moved by `jog · [−1, 1]` (a fixed xorshift sequence, so the
/// result is deterministic).
fn joggled<const D: usize>(points: &[[f64; D]], jog: f64) -> Vec<[f64; D]> {
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    points
        .iter()
        .map(|p| std::array::from_fn(|i| p[i] + jog * rng.next()))
        .collect()
}

/// The `D + 1` vertices of a greedy initial simplex: the point of largest first coordinate,
/// then repeatedly the point farthest from the affine hull of those chosen so far. `None` when
/// that distance drops to `dim_tol`: the points are not full-dimensional.
fn greedy_simplex<const D: usize>(pts: &[[f64; D]], dim_tol: f64) -> Option<Vec<usize>> {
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
            return None;
        }
        let (d, i, v) = best;
        basis.push(std::array::from_fn(|k| v[k] / d));
        chosen.push(i);
    }
    Some(chosen)
}

/// The (joggled) points and what orienting a facet outward needs.
#[derive(Clone, Copy)]
struct Points<'p, const D: usize> {
    pts: &'p [[f64; D]],
    /// The centroid of the initial simplex: inside the hull at every stage.
    centre: [f64; D],
    /// Pivot tolerance of [`hyperplane`].
    plane_tol: f64,
}

impl<const D: usize> Points<'_, D> {
    /// Outward hyperplane through `D` points by elimination (initial simplex and fallback).
    fn plane(&self, verts: &[u32; D]) -> Option<([f64; D], f64)> {
        let (mut n, mut off) = hyperplane(self.pts, verts, self.plane_tol)?;
        if dot(&n, &self.centre) > off {
            for x in &mut n {
                *x = -*x;
            }
            off = -off;
        }
        Some((n, off))
    }
}

/// A ridge through the new point: (its other D − 2 ≤ 4 vertices, sorted and packed into a
/// u128; facet; slot).
type RidgeKey = (u128, u32, usize);

/// Marks a table slot whose ridge has found both of its facets.
const MATCHED: u32 = NONE - 1;

/// The hull under construction, with the scratch buffers of one insertion.
struct Hull<'p, const D: usize> {
    points: Points<'p, D>,
    /// Every facet ever made (dead ones stay, so ids are stable).
    facets: Vec<Facet<D>>,
    /// The ids of the live facets.
    alive: Vec<u32>,
    /// Facets the current point sees.
    visible: Vec<u32>,
    /// Facets made for the current point.
    fresh: Vec<u32>,
    /// The ridges through the current point, one per new facet and ridge.
    keys: Vec<RidgeKey>,
    /// Open-addressing table matching the ridges' two facets.
    table: Vec<RidgeKey>,
}

impl<'p, const D: usize> Hull<'p, D> {
    /// The initial simplex on the points `chosen` (`D + 1` of them).
    fn simplex(points: Points<'p, D>, chosen: &[usize]) -> Option<Self> {
        // Room for the ≈ 50 facets per point of a grasp's 6-D hull without reallocation.
        let mut facets: Vec<Facet<D>> = Vec::with_capacity(64 * points.pts.len());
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
            let (normal, offset) = points.plane(&verts)?;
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
        Some(Self {
            points,
            facets,
            alive: (0..=D as u32).collect(),
            visible: Vec::new(),
            fresh: Vec::new(),
            keys: Vec::new(),
            table: Vec::new(),
        })
    }

    /// Inserts point `pi` (the `born`-th of the insertion sequence): removes the facets it
    /// sees (beyond `vis_tol`) and cones the horizon to it. `None` when round-off broke the
    /// facet complex.
    fn insert(&mut self, pi: usize, born: u32, vis_tol: f64) -> Option<()> {
        let pts = self.points.pts;
        let p = &pts[pi];
        let mark = pi as u32;
        self.visible.clear();
        for &id in &self.alive {
            let f = &mut self.facets[id as usize];
            if dot(&f.normal, p) - f.offset > vis_tol {
                f.mark = mark;
                self.visible.push(id);
            }
        }
        if self.visible.is_empty() {
            return Some(());
        }
        self.fresh.clear();
        self.keys.clear();
        self.cone_horizon(p, mark, born)?;
        for &fv in &self.visible {
            self.facets[fv as usize].alive = false;
        }
        let facets = &self.facets;
        self.alive.retain(|&id| facets[id as usize].alive);
        self.alive.extend_from_slice(&self.fresh);
        self.glue_ridges()
    }

    /// Cones every horizon ridge (between a visible facet and an invisible one, marked `mark`
    /// or not) to `p`: one new facet each, linked to the invisible facet, its other ridges
    /// recorded in `keys`.
    fn cone_horizon(&mut self, p: &[f64; D], mark: u32, born: u32) -> Option<()> {
        let Self {
            points,
            facets,
            visible,
            fresh,
            keys,
            ..
        } = self;
        for &fv in visible.iter() {
            let f = facets[fv as usize];
            let hf = dot(&f.normal, p) - f.offset;
            for k in 0..D {
                let g = f.nbr[k] as usize;
                if facets[g].mark == mark {
                    continue; // interior ridge of the visible region
                }
                // Horizon ridge (f without verts[k]): the new facet is its cone to p.
                let mut verts = f.verts;
                verts[k] = mark;
                let (normal, offset) = match cone_plane(&f, hf, &facets[g], p) {
                    Some(plane) => plane,
                    // f and g nearly coplanar: the combination is ill-conditioned.
                    None => points.plane(&verts)?,
                };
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
                push_ridge_keys(keys, &verts, k, id);
            }
        }
        Some(())
    }

    /// Links the new facets to each other across the ridges through the new point. Each ridge
    /// is shared by exactly two new facets; anything else (`None`) means the visible region was
    /// not a topological ball (round-off broke a visibility decision). Pairs are matched in an
    /// open-addressing table (keys are distinct vertex sets).
    fn glue_ridges(&mut self) -> Option<()> {
        let Self {
            facets,
            keys,
            table,
            ..
        } = self;
        let size = (2 * keys.len()).next_power_of_two();
        let bits = size.trailing_zeros();
        table.clear();
        table.resize(size, (0, NONE, 0));
        for &(key, id, slot) in keys.iter() {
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
        Some(())
    }

    /// Certifies the result and returns the smallest facet offset: a closed facet complex
    /// (every ridge shared with a live neighbour that points back), every facet through its own
    /// vertices, every (joggled) point beneath every facet, each within `check_tol`; `sequence`
    /// is the insertion order. A violation (`None`) means round-off in a near-degenerate simplex
    /// broke a visibility decision; the caller then retries with a larger joggle.
    fn certified_min_offset(&self, sequence: &[usize], check_tol: f64) -> Option<f64> {
        let (facets, pts) = (&self.facets, self.points.pts);
        let mut best = f64::INFINITY;
        for &id in &self.alive {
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
}

/// The hyperplane of the cone of the ridge shared by `f` (seen from `p` at height `hf > 0`)
/// and `g` to `p`. It contains the ridge, so its normal lies in span(n_f, n_g), and
/// `h_f n_g − h_g n_f` (h = signed height of p, h_f > 0 ≥ h_g up to the visibility tolerance) is
/// the combination through p: a positive combination, free of cancellation. `None` when f and
/// g are nearly coplanar (the combination's norm below 1e-3·h_f).
fn cone_plane<const D: usize>(
    f: &Facet<D>,
    hf: f64,
    g: &Facet<D>,
    p: &[f64; D],
) -> Option<([f64; D], f64)> {
    let hg = dot(&g.normal, p) - g.offset;
    let mut normal: [f64; D] = std::array::from_fn(|c| hf * g.normal[c] - hg * f.normal[c]);
    let mut offset = hf * g.offset - hg * f.offset;
    let norm = dot(&normal, &normal).sqrt();
    if norm > 1e-3 * hf {
        for x in &mut normal {
            *x /= norm;
        }
        offset /= norm;
        Some((normal, offset))
    } else {
        None
    }
}

/// Records the ridges of new facet `id` (vertices `verts`, the new point in slot `k`) that
/// pass through the new point: the one opposite each other slot `j`.
fn push_ridge_keys<const D: usize>(keys: &mut Vec<RidgeKey>, verts: &[u32; D], k: usize, id: u32) {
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

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Brute force: every `D`-subset's hyperplane that supports all points is a facet.
    pub(crate) fn brute_force<const D: usize>(pts: &[[f64; D]]) -> f64 {
        let n = pts.len();
        let mut best = f64::INFINITY;
        crate::combinatorics::for_each_subset(n, D, |idx| {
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
        });
        best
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

        /// In 6-D a facet through six nearly affinely dependent points turns by up to about
        /// δ/σ_min of their spread under a joggle δ, so the joggled hull's distance may differ
        /// from the exact one by far more than δ: 88 δ was seen (the stored regression case),
        /// hence 1000 δ here (1e-5 at the first joggle), still far below any verdict's scale.
        #[test]
        fn hull_matches_brute_force_6d(p in pts::<6>(11)) {
            let (a, jog) = with_retry(&p);
            let b = brute_force(&p);
            prop_assert!((a - b).abs() < 1e3 * jog, "hull {a} vs brute force {b} (joggle {jog:e})");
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
