//! Top-K spatial grasp synthesis by branch and bound (thesis §2.4.2–2.4.3, Complexity 2.1): the
//! first `keep` grasps of [`synthesize_spatial`]'s ranking, without trying every tuple.
//!
//! [`synthesize_spatial`] tries all `C(F, 2)` face pairs or `C(F, 3)` triples, which takes minutes
//! at the 100–300 faces of a mesh hull. Here tuples are visited best bound first and the search
//! stops when no remaining tuple can beat the `keep`-th grasp found. Every bound is an upper bound
//! of the exact ranking key, so the pruning is sound: the result is bit for bit the exhaustive
//! ranking's head (ties broken the same way, by the tuple's face indices).
//!
//! [`synthesize_spatial`]: super::synthesize_spatial

use std::cmp::Ordering;
use std::collections::{BinaryHeap, HashSet};
use std::fmt;

use nalgebra::Vector2;

use super::hard_fingers::{hard_finger_regions_with, pair_can_counter_overlap, pair_for};
use super::soft_fingers::{PairDisks, soft_finger_regions};
use super::synthesis::{
    SpatialGrasp, SpatialModel, complete_grasp, inscribed_disks, spatial_setup,
};
use super::{NoRegionReason, Outcome, RegionsError};
use crate::geometry::Polyhedron;

/// Relative slack of the inradius bounds. The pair program's radius is at most the smaller
/// inradius of its two faces (its disks lie in the faces), and the third disk of a triple at
/// most its face's inradius; Clarabel's solution and the boundary-case enumeration of the
/// inradius ([`super::soft_fingers`]) are accurate to ~1e-8 relative, so 1e-6 covers both.
const BOUND_REL: f64 = 1e-6;
/// Absolute slack of the inradius bounds, m. Clarabel's primal residual is bounded by
/// `1e-8 (1 + ‖b‖)` in the units of `b` (here m), an absolute error: a pair radius was seen
/// 8.5e-10 m above the inradius of a 0.44 mm face (the regression case of this module's
/// proptest). 1 µm is 100 times Clarabel's tolerance on objects up to 1 m and ~0.05% of the
/// faces of a 200-face hull of 5 cm, so it costs the pruning next to nothing. Scaled by
/// `1 + size / (1 m)` for larger objects.
const BOUND_ABS_M: f64 = 1e-6;

/// What became of every tuple of a top-K search, counted (the exhaustive search lists them).
///
/// Every tuple is counted exactly once: `tuples = with_regions + rejected() + pruned_by_bound`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
#[non_exhaustive]
pub struct SearchCounts {
    /// Tuples of the object: `C(F, 2)` face pairs (soft fingers) or `C(F, 3)` triples (hard).
    pub tuples: u64,
    /// Pair programs ([`super::soft_finger_regions`]' disk program) solved.
    pub pair_solves: u64,
    /// Tuples whose regions were constructed (with regions, or rejected as
    /// `no_independent_regions`).
    pub evaluated: u64,
    /// Evaluated tuples with regions (ranked, or found and outranked).
    pub with_regions: u64,
    /// Never evaluated: their bound could not reach the `keep`-th grasp.
    pub pruned_by_bound: u64,
    /// Soft pairs with equal normals ([`NoRegionReason::ParallelNormals`]), without a solve.
    pub parallel_normals: u64,
    /// Rejected by Lemma 2.4 without a solve: soft pairs whose cones cannot counter-overlap
    /// ([`NoRegionReason::FrictionTooSmall`]); hard triples none of whose three pairs can
    /// ([`NoRegionReason::NoCounterOverlappingPair`]).
    pub lemma_2_4: u64,
    /// Hard triples without a counter-overlapping pair that Lemma 2.4 alone does not reject:
    /// every pair fails it or has no pair disks (a shared pair solve said so); the triple
    /// itself is not constructed ([`NoRegionReason::NoCounterOverlappingPair`]).
    pub no_pair_disks: u64,
    /// Evaluated tuples without regions of positive size
    /// ([`NoRegionReason::NoIndependentRegions`]).
    pub no_independent_regions: u64,
}

impl SearchCounts {
    /// Tuples rejected with a reason (every count but `with_regions` and `pruned_by_bound`).
    pub fn rejected(&self) -> u64 {
        self.parallel_normals + self.lemma_2_4 + self.no_pair_disks + self.no_independent_regions
    }

    fn reject(&mut self, reason: &NoRegionReason) {
        match reason {
            NoRegionReason::ParallelNormals { .. } => self.parallel_normals += 1,
            NoRegionReason::FrictionTooSmall { .. } => self.lemma_2_4 += 1,
            NoRegionReason::NoCounterOverlappingPair => self.no_pair_disks += 1,
            // `NoCounterOverlap` is planar (Alg. 2.1) and does not occur here.
            NoRegionReason::NoIndependentRegions | NoRegionReason::NoCounterOverlap => {
                self.no_independent_regions += 1
            }
        }
    }
}

impl fmt::Display for SearchCounts {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} tuples: {} evaluated ({} with regions, {} without independent regions), {} \
             pruned by the bound, {} rejected by Lemma 2.4, {} without counter-overlapping \
             pair disks, {} with parallel normals; {} pair programs solved",
            self.tuples,
            self.evaluated,
            self.with_regions,
            self.no_independent_regions,
            self.pruned_by_bound,
            self.lemma_2_4,
            self.no_pair_disks,
            self.parallel_normals,
            self.pair_solves
        )
    }
}

/// Result of [`synthesize_spatial_top`].
#[derive(Debug, Clone, PartialEq)]
pub struct SpatialTopSynthesis {
    /// The best `keep` grasps (fewer if fewer tuples have regions), best first: the first
    /// `keep` of [`super::SpatialSynthesis::ranked`].
    pub ranked: Vec<SpatialGrasp>,
    /// What became of the other tuples.
    pub counts: SearchCounts,
}

impl SpatialTopSynthesis {
    /// The optimal grasp, if any.
    pub fn best(&self) -> Option<&SpatialGrasp> {
        self.ranked.first()
    }
}

/// The best `keep` grasps of [`super::synthesize_spatial`] (same arguments, same errors), found
/// by branch and bound; equal, bit for bit and in order, to the first `keep` of its `ranked`.
///
/// Bounds (all upper bounds of a tuple's smallest radius, redundant fingers only lower it):
/// - a pair's radius ≤ the smaller inradius of its faces, before its program is solved;
/// - soft pairs: Lemma 2.4 rejects without a solve, then pairs are solved in decreasing bound;
/// - hard triples: the construction ([`super::hard_finger_regions`]) takes the best of its
///   counter-overlapping pairs, and each pair's part is at most the pair radius and the third
///   face's inradius. Pairs are solved and expanded in decreasing (bound of the) pair radius;
///   expanding a pair computes its part for every third face still above the `keep`-th
///   radius (no solve), and only triples whose part reaches it are constructed in full
///   (solving their other two pairs, shared). The search stops when the next pair's bound
///   is below the `keep`-th radius. Triples none of whose pairs counter-overlap are counted,
///   never visited.
///
/// Cost: `O(F²)` angle tests, then a solve per visited pair and `O(F)` per expanded pair;
/// `O(F³)` only in the worst case (`keep` = `usize::MAX`, or every bound tied).
pub fn synthesize_spatial_top(
    poly: &Polyhedron,
    model: SpatialModel,
    fingers: usize,
    margin: f64,
    keep: usize,
) -> Result<SpatialTopSynthesis, RegionsError> {
    let (mu, c, theta) = spatial_setup(model, fingers, margin)?;
    let nf = poly.faces().len() as u64;
    let mut s = Search {
        poly,
        mu,
        margin,
        theta,
        redundant: fingers - c,
        inscribed: inscribed_disks(poly),
        top: TopK {
            keep,
            best: Vec::new(),
        },
        counts: SearchCounts::default(),
    };
    match model {
        SpatialModel::SoftFingers { .. } => {
            s.counts.tuples = nf * nf.saturating_sub(1) / 2;
            s.soft()?;
        }
        SpatialModel::HardFingers { .. } => {
            s.counts.tuples = nf * nf.saturating_sub(1) * nf.saturating_sub(2) / 6;
            s.hard()?;
        }
    }
    Ok(SpatialTopSynthesis {
        ranked: s.top.best.into_iter().map(|(_, g)| g).collect(),
        counts: s.counts,
    })
}

/// Upper bound of the pair program's radius for faces `a`, `b` (see [`BOUND_REL`]), m.
pub(super) fn pair_radius_bound(
    inscribed: &[(Vector2<f64>, f64)],
    a: usize,
    b: usize,
    size: f64,
) -> f64 {
    face_radius_bound(inscribed, a, size).min(face_radius_bound(inscribed, b, size))
}

/// Upper bound of any disk's radius on face `f`, m.
fn face_radius_bound(inscribed: &[(Vector2<f64>, f64)], f: usize, size: f64) -> f64 {
    inscribed[f].1 * (1.0 + BOUND_REL) + BOUND_ABS_M * (1.0 + size)
}

/// The best `keep` grasps so far, in the exhaustive ranking's order: radius descending, then
/// the minimal tuple's faces ascending (the order in which the exhaustive search meets them).
struct TopK {
    keep: usize,
    best: Vec<(Vec<usize>, SpatialGrasp)>,
}

impl TopK {
    /// Tuples whose bound is below this cannot enter (−∞ until `keep` grasps are found).
    fn threshold(&self) -> f64 {
        match self.best.last() {
            _ if self.keep == 0 => f64::INFINITY,
            Some((_, g)) if self.best.len() >= self.keep => g.min_radius,
            _ => f64::NEG_INFINITY,
        }
    }

    fn offer(&mut self, tuple: Vec<usize>, grasp: SpatialGrasp) {
        let pos =
            self.best
                .partition_point(|(t, g)| match g.min_radius.total_cmp(&grasp.min_radius) {
                    Ordering::Greater => true,
                    Ordering::Less => false,
                    Ordering::Equal => *t < tuple,
                });
        if pos < self.keep {
            self.best.insert(pos, (tuple, grasp));
            self.best.truncate(self.keep);
        }
    }
}

/// A face pair in the queue: `key` bounds its radius (`solved`: its exact pair radius).
#[derive(Debug, Clone, Copy)]
struct Entry {
    key: f64,
    a: usize,
    b: usize,
    solved: bool,
}

impl PartialEq for Entry {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for Entry {}
impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Entry {
    /// Largest key first; among equal keys the smaller pair, solved before unsolved.
    fn cmp(&self, other: &Self) -> Ordering {
        self.key
            .total_cmp(&other.key)
            .then_with(|| (other.a, other.b).cmp(&(self.a, self.b)))
            .then_with(|| self.solved.cmp(&other.solved))
    }
}

/// What is known of a face pair (hard fingers).
#[derive(Debug, Clone, Copy, PartialEq)]
enum PairState {
    /// Fails Lemma 2.4 (or equal normals): no pair disks, no solve.
    Lemma,
    /// Not solved yet.
    Unsolved,
    /// Solved.
    Solved(PairDisks),
}

struct Search<'a> {
    poly: &'a Polyhedron,
    mu: f64,
    margin: f64,
    theta: f64,
    redundant: usize,
    inscribed: Vec<(Vector2<f64>, f64)>,
    top: TopK,
    counts: SearchCounts,
}

impl Search<'_> {
    /// Soft fingers: pairs in decreasing inradius bound, each solved once.
    fn soft(&mut self) -> Result<(), RegionsError> {
        let faces = self.poly.faces();
        let size = self.poly.size();
        let mut heap = BinaryHeap::new();
        for a in 0..faces.len() {
            for b in a + 1..faces.len() {
                let (fa, fb) = (&faces[a], &faces[b]);
                if pair_can_counter_overlap(fa, fb, self.theta) {
                    let key = pair_radius_bound(&self.inscribed, a, b, size);
                    heap.push(Entry {
                        key,
                        a,
                        b,
                        solved: false,
                    });
                } else if std::f64::consts::PI - (-fa.normal()).angle(&fb.normal()) < 1e-9 {
                    // The order of soft_finger_regions' verdicts: parallel normals first.
                    self.counts.parallel_normals += 1;
                } else {
                    self.counts.lemma_2_4 += 1;
                }
            }
        }
        while let Some(e) = heap.pop() {
            if e.key < self.top.threshold() {
                break;
            }
            self.counts.pair_solves += 1;
            self.counts.evaluated += 1;
            match soft_finger_regions(self.poly, [e.a, e.b], self.mu, self.margin)? {
                Outcome::Regions(r) => {
                    debug_assert!(
                        r.min_radius <= e.key,
                        "pair bound {} < {}",
                        e.key,
                        r.min_radius
                    );
                    self.counts.with_regions += 1;
                    let g = complete_grasp(
                        self.poly,
                        &self.inscribed,
                        self.redundant,
                        vec![e.a, e.b],
                        r.regions.to_vec(),
                        None,
                    );
                    self.top.offer(vec![e.a, e.b], g);
                }
                Outcome::NoRegions(reason) => self.counts.reject(&reason),
            }
        }
        self.counts.pruned_by_bound = self.counts.tuples
            - self.counts.evaluated
            - self.counts.parallel_normals
            - self.counts.lemma_2_4;
        Ok(())
    }

    /// Hard fingers: pairs solved and expanded in decreasing (bound of the) pair radius.
    fn hard(&mut self) -> Result<(), RegionsError> {
        let faces = self.poly.faces();
        let n = faces.len();
        let size = self.poly.size();
        let mut state = vec![PairState::Lemma; n * n];
        let mut heap = BinaryHeap::new();
        for a in 0..n {
            for b in a + 1..n {
                if pair_can_counter_overlap(&faces[a], &faces[b], self.theta) {
                    state[a * n + b] = PairState::Unsolved;
                    heap.push(Entry {
                        key: pair_radius_bound(&self.inscribed, a, b, size),
                        a,
                        b,
                        solved: false,
                    });
                }
            }
        }
        let mut evaluated: HashSet<[usize; 3]> = HashSet::new();
        while let Some(e) = heap.pop() {
            if e.key < self.top.threshold() {
                break;
            }
            let v = match state[e.a * n + e.b] {
                PairState::Solved(v) => v,
                _ => {
                    self.counts.pair_solves += 1;
                    let v = pair_for(self.poly, e.a, e.b, self.theta)?;
                    state[e.a * n + e.b] = PairState::Solved(v);
                    v
                }
            };
            let Some(disks) = v else { continue };
            if !e.solved {
                debug_assert!(disks.1 <= e.key, "pair bound {} < {}", e.key, disks.1);
                heap.push(Entry {
                    key: disks.1,
                    solved: true,
                    ..e
                });
                continue;
            }
            self.expand(e.a, e.b, disks, &mut state, &mut evaluated)?;
        }
        self.count_unvisited(&state, evaluated.len() as u64);
        Ok(())
    }

    /// Every third face for the solved pair `(a, b)`: the pair's part of the triple (no solve);
    /// the triple in full if that part reaches the `keep`-th radius.
    fn expand(
        &mut self,
        a: usize,
        b: usize,
        disks: ([Vector2<f64>; 2], f64),
        state: &mut [PairState],
        evaluated: &mut HashSet<[usize; 3]>,
    ) -> Result<(), RegionsError> {
        let n = self.poly.faces().len();
        let size = self.poly.size();
        for k in (0..n).filter(|&k| k != a && k != b) {
            let threshold = self.top.threshold();
            if disks.1.min(face_radius_bound(&self.inscribed, k, size)) < threshold {
                continue;
            }
            let mut t = [a, b, k];
            t.sort_unstable();
            if evaluated.contains(&t) {
                continue;
            }
            let mut only = |i: usize, j: usize| Ok(((i, j) == (a, b)).then_some(disks));
            let part =
                match hard_finger_regions_with(self.poly, t, self.mu, self.margin, &mut only)? {
                    Outcome::Regions(r) => r.min_radius,
                    Outcome::NoRegions(_) => f64::NEG_INFINITY,
                };
            if part < threshold {
                continue;
            }
            evaluated.insert(t);
            self.evaluate(t, state)?;
        }
        Ok(())
    }

    /// The triple `t` in full, its pairs' programs shared through `state`.
    fn evaluate(&mut self, t: [usize; 3], state: &mut [PairState]) -> Result<(), RegionsError> {
        let n = self.poly.faces().len();
        let (poly, theta) = (self.poly, self.theta);
        let solves = &mut self.counts.pair_solves;
        let mut shared = |i: usize, j: usize| match state[i * n + j] {
            PairState::Lemma => Ok(None),
            PairState::Solved(v) => Ok(v),
            PairState::Unsolved => {
                *solves += 1;
                let v = pair_for(poly, i, j, theta)?;
                state[i * n + j] = PairState::Solved(v);
                Ok(v)
            }
        };
        let out = hard_finger_regions_with(poly, t, self.mu, self.margin, &mut shared)?;
        self.counts.evaluated += 1;
        match out {
            Outcome::Regions(r) => {
                self.counts.with_regions += 1;
                let g = complete_grasp(
                    poly,
                    &self.inscribed,
                    self.redundant,
                    t.to_vec(),
                    r.regions.to_vec(),
                    Some(r.class),
                );
                self.top.offer(t.to_vec(), g);
            }
            Outcome::NoRegions(reason) => self.counts.reject(&reason),
        }
        Ok(())
    }

    /// Counts the triples never visited: none of whose pairs passes Lemma 2.4, none of whose
    /// pairs has disks (known from shared solves), and the rest, pruned by the bound. Triangles
    /// of the pair graphs, counted with bit sets in `O(F³/64)`.
    fn count_unvisited(&mut self, state: &[PairState], evaluated: u64) {
        let n = self.poly.faces().len();
        let lemma = triangles(n, |a, b| state[a * n + b] == PairState::Lemma);
        let dead = triangles(n, |a, b| {
            matches!(state[a * n + b], PairState::Lemma | PairState::Solved(None))
        });
        // Evaluated triples were expanded from a pair with disks: never dead.
        debug_assert_eq!(self.counts.evaluated, evaluated);
        self.counts.lemma_2_4 += lemma;
        self.counts.no_pair_disks += dead - lemma;
        self.counts.pruned_by_bound = self.counts.tuples - evaluated - dead;
    }
}

/// Number of triangles `a < b < c` of the graph on `0..n` whose edges `(a, b)` (`a < b`) satisfy
/// `edge`.
fn triangles(n: usize, edge: impl Fn(usize, usize) -> bool) -> u64 {
    let words = n.div_ceil(64);
    let mut adj = vec![vec![0u64; words]; n];
    for a in 0..n {
        for b in a + 1..n {
            if edge(a, b) {
                adj[a][b / 64] |= 1 << (b % 64);
                adj[b][a / 64] |= 1 << (a % 64);
            }
        }
    }
    let mut count = 0u64;
    for a in 0..n {
        for b in a + 1..n {
            if adj[a][b / 64] >> (b % 64) & 1 == 0 {
                continue;
            }
            // Third vertices c > b adjacent to both.
            let (ra, rb) = (&adj[a][b / 64..], &adj[b][b / 64..]);
            for (w, (x, y)) in ra.iter().zip(rb).enumerate() {
                let mut m = x & y;
                if w == 0 {
                    m &= (!0u64 << (b % 64)) << 1;
                }
                count += u64::from(m.count_ones());
            }
        }
    }
    count
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::ContactModel;
    use crate::geometry::primitives::{cuboid, regular_prism};
    use crate::regions::certify::{Rng, certify_disks};
    use crate::regions::{SpatialSynthesis, TupleVerdict, synthesize_spatial};
    use nalgebra::Vector3;
    use proptest::prelude::*;

    /// The hull of `n` random points on an ellipsoid with semi-axes `axes`, m.
    fn ellipsoid_hull(rng: &mut Rng, n: usize, axes: Vector3<f64>) -> Polyhedron {
        let pts: Vec<_> = (0..n)
            .map(|_| {
                let d = Vector3::new(rng.next() - 0.5, rng.next() - 0.5, rng.next() - 0.5);
                d.normalize().component_mul(&axes)
            })
            .collect();
        Polyhedron::from_points(&pts).unwrap()
    }

    /// The exhaustive verdicts tallied like [`SearchCounts`] (nothing pruned).
    fn tally(s: &SpatialSynthesis) -> SearchCounts {
        let mut c = SearchCounts {
            with_regions: s.ranked.len() as u64,
            ..SearchCounts::default()
        };
        for TupleVerdict { reason, .. } in &s.rejected {
            c.reject(reason);
        }
        c
    }

    /// `top` is the head of `exhaustive` bit for bit, and its counts add up.
    fn check_head(
        top: &SpatialTopSynthesis,
        exhaustive: &SpatialSynthesis,
        keep: usize,
    ) -> Result<(), TestCaseError> {
        let head = &exhaustive.ranked[..keep.min(exhaustive.ranked.len())];
        prop_assert_eq!(top.ranked.len(), head.len(), "{}", top.counts);
        for (i, (t, e)) in top.ranked.iter().zip(head).enumerate() {
            prop_assert!(
                t == e,
                "rank {}: top-K {:?} r = {:e}, exhaustive {:?} r = {:e}",
                i,
                t.faces,
                t.min_radius,
                e.faces,
                e.min_radius
            );
        }
        let c = top.counts;
        let total = exhaustive.ranked.len() + exhaustive.rejected.len();
        prop_assert_eq!(c.tuples, total as u64);
        prop_assert_eq!(
            c.with_regions + c.rejected() + c.pruned_by_bound,
            c.tuples,
            "{}",
            c
        );
        prop_assert!(c.with_regions <= exhaustive.ranked.len() as u64);
        Ok(())
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(12))]
        /// On random convex polyhedra (8–40 faces), the pruned search returns exactly the first
        /// K of the exhaustive ranking (faces, regions, radii bit for bit, tie order), for soft
        /// pairs and hard triples, with and without a redundant finger; with K = ∞ it is the
        /// whole ranking and its counts are the exhaustive verdicts. The returned regions are
        /// certified, and every pair radius is below its inradius bound (the soundness of the
        /// pruning rests on it).
        #[test]
        fn top_k_is_the_head_of_the_exhaustive_ranking(
            seed in 0u64..1_000_000,
            mu in 0.3f64..1.2,
            n in 6usize..23,
            keep in 1usize..25,
        ) {
            let mut rng = Rng::new(seed);
            let axes = Vector3::new(0.03 + 0.03 * rng.next(), 0.03 + 0.03 * rng.next(), 0.02 + 0.03 * rng.next());
            let poly = ellipsoid_hull(&mut rng, n, axes);
            let nf = poly.faces().len();
            prop_assume!((8..=40).contains(&nf));
            let margin = 0.02;
            for (model, fingers, c) in [
                (SpatialModel::SoftFingers { mu }, 2, 2),
                (SpatialModel::SoftFingers { mu }, 3, 2),
                (SpatialModel::HardFingers { mu }, 3, 3),
                (SpatialModel::HardFingers { mu }, 4, 3),
            ] {
                let exhaustive = synthesize_spatial(&poly, model, fingers, margin).unwrap();
                let top = synthesize_spatial_top(&poly, model, fingers, margin, keep).unwrap();
                check_head(&top, &exhaustive, keep)?;
                let all = synthesize_spatial_top(&poly, model, fingers, margin, usize::MAX).unwrap();
                check_head(&all, &exhaustive, usize::MAX)?;
                let want = tally(&exhaustive);
                prop_assert_eq!(all.counts.pruned_by_bound, 0);
                prop_assert_eq!(
                    (all.counts.parallel_normals, all.counts.lemma_2_4 + all.counts.no_pair_disks, all.counts.no_independent_regions),
                    (want.parallel_normals, want.lemma_2_4 + want.no_pair_disks, want.no_independent_regions),
                    "{:?}: {}", model, all.counts
                );
                if fingers == 2 {
                    let inscribed = inscribed_disks(&poly);
                    for g in &exhaustive.ranked {
                        let bound = pair_radius_bound(&inscribed, g.faces[0], g.faces[1], poly.size());
                        prop_assert!(g.min_radius <= bound, "pair {:?}: {:e} > {:e}", g.faces, g.min_radius, bound);
                    }
                }
                let contact = match model {
                    SpatialModel::SoftFingers { mu } => ContactModel::SoftFinger { mu, mu_t: 1e-3 },
                    SpatialModel::HardFingers { mu } => ContactModel::HardFinger { mu },
                };
                for g in top.ranked.iter().take(2) {
                    prop_assert_eq!(g.regions.len(), fingers);
                    let cert = certify_disks(&g.regions[..c], contact, 300);
                    prop_assert!(cert.all_closure, "{:?} {:?}: {:?}", model, g.faces, cert);
                }
            }
        }
    }

    #[test]
    fn ties_on_symmetric_solids_keep_the_exhaustive_order() {
        // Symmetric solids, with redundant fingers: many grasps share a radius bit for bit (a
        // redundant finger's whole-face disk limits them), so K cuts through ties; the tuple
        // order (face indices ascending) decides, as in the exhaustive ranking.
        let solids = [
            cuboid(0.04, 0.04, 0.04).unwrap(),
            cuboid(0.06, 0.04, 0.03).unwrap(),
            regular_prism(6, 0.04, 0.05).unwrap(),
        ];
        let mut tied = 0;
        for poly in &solids {
            for (model, c) in [
                (SpatialModel::SoftFingers { mu: 0.8 }, 2),
                (SpatialModel::HardFingers { mu: 0.8 }, 3),
                (SpatialModel::HardFingers { mu: 0.4 }, 3),
            ] {
                for fingers in c..c + 3 {
                    let exhaustive = synthesize_spatial(poly, model, fingers, 0.02).unwrap();
                    let radii: Vec<f64> = exhaustive.ranked.iter().map(|g| g.min_radius).collect();
                    tied += radii.windows(2).filter(|w| w[0] == w[1]).count();
                    for keep in 0..=exhaustive.ranked.len() + 1 {
                        let top = synthesize_spatial_top(poly, model, fingers, 0.02, keep).unwrap();
                        check_head(&top, &exhaustive, keep).unwrap();
                    }
                }
            }
        }
        assert!(tied > 20, "only {tied} ties to test");
    }

    #[test]
    fn the_bound_prunes_on_a_large_hull() {
        // 60 faces, hard fingers: the top 16 of 34 220 triples are found after constructing a
        // small fraction of them, and the exhaustive search agrees.
        let mut rng = Rng::new(7);
        let poly = ellipsoid_hull(&mut rng, 32, Vector3::new(0.05, 0.04, 0.03));
        let nf = poly.faces().len();
        assert_eq!(nf, 60);
        let model = SpatialModel::HardFingers { mu: 0.8 };
        let top = synthesize_spatial_top(&poly, model, 3, 0.02, 16).unwrap();
        let c = top.counts;
        assert!(c.evaluated * 20 < c.tuples, "{c}");
        assert!(c.pruned_by_bound > 0 && c.lemma_2_4 > 0, "{c}");
        let exhaustive = synthesize_spatial(&poly, model, 3, 0.02).unwrap();
        check_head(&top, &exhaustive, 16).unwrap();
        assert!(c.to_string().contains("pruned by the bound"), "{c}");
    }

    #[test]
    fn keep_zero_and_bad_input() {
        let b = cuboid(0.04, 0.04, 0.04).unwrap();
        let top =
            synthesize_spatial_top(&b, SpatialModel::HardFingers { mu: 0.5 }, 3, 0.02, 0).unwrap();
        assert!(top.best().is_none());
        assert_eq!(top.counts.evaluated, 0, "{}", top.counts);
        assert_eq!(top.counts.pair_solves, 0, "{}", top.counts);
        assert!(matches!(
            synthesize_spatial_top(&b, SpatialModel::HardFingers { mu: 0.5 }, 2, 0.0, 4),
            Err(RegionsError::TooFewFingers { minimum: 3, .. })
        ));
        assert!(matches!(
            synthesize_spatial_top(&b, SpatialModel::SoftFingers { mu: -1.0 }, 2, 0.0, 4),
            Err(RegionsError::InvalidFriction { .. })
        ));
    }

    #[test]
    fn triangle_count_matches_brute_force() {
        // Across word boundaries (n > 64).
        let n = 70;
        let edge = |a: usize, b: usize| !(a * 7 + b * 13).is_multiple_of(5);
        let mut brute = 0;
        for a in 0..n {
            for b in a + 1..n {
                for c in b + 1..n {
                    if edge(a, b) && edge(a, c) && edge(b, c) {
                        brute += 1;
                    }
                }
            }
        }
        assert_eq!(triangles(n, edge), brute);
    }
}
