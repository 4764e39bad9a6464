#![allow(non_snake_case)]
//! The grasp search of an `Auto` grasp: from an object to placed fingers.
//!
//! 1. **Regions** (thesis §2.4): [`crate::regions::synthesize_spatial`] builds independent disk
//!    regions on every face tuple of the object's hull (three hard fingers, §2.4.3; two soft
//!    fingers plus a redundant one, Thm. 2.4) and ranks them by the smallest region radius.
//! 2. **Quality.** Candidates keep that order: the region radius is the thesis' own measure of a
//!    grasp's robustness, the largest error of finger placement that keeps force closure
//!    (§1.3), and it is what a hand with finite accuracy needs. The exact-cone margin and the
//!    Ferrari–Canny ε of the grasp at the region centres are reported beside it: they measure
//!    the one grasp at the centres, not the set.
//! 3. **The hand.** Each candidate is tried with every assignment of regions to fingers (in
//!    order of how well the contact normals face the fingers) and, when the scenario gives no
//!    `object.pose`, with object poses chosen for that assignment (`choose_poses`). A
//!    candidate is feasible when [`super::setup::plan_grasp`] plans it — inverse kinematics
//!    within the joint limits at the touch and approach postures, finger links clear of the
//!    object on the approach, an equilibrium inside the friction cones with the object's
//!    weight, using at most [`MAX_FRICTION_USE`] of any cone — the tendons can deliver every finger's holding torque (`tendon_check`), the
//!    object clears the palm, and, for a non-convex object, its regions lie on material.
//! 4. The best `candidates` feasible ones are executed like placed grasps; the rest of the
//!    search is reported (`report::SearchReport`).

use super::RunError;
use super::setup::{Object, PlannedGrasp, plan_grasp};
use crate::contact::{ContactModel, PointContact};
use crate::geometry::Polyhedron;
use crate::hand::{HandModel, TensionDistributor};
use crate::regions::{SpatialGrasp, SpatialModel, synthesize_spatial_top};
use crate::report::{CandidateReport, SearchReport};
use crate::scenario::{AutoGrasp, GraspPoint, GraspPoints, Scenario};
use nalgebra::{Isometry3, Matrix3, Point3, Translation3, UnitQuaternion, Vector3};
use rayon::prelude::*;

/// Angular margin of the regions, rad: every contact force of the regions' grasps stays this
/// far inside its friction cone (thesis §2.4's margin θ − ε), so that a grasp at a region's rim
/// still closes in the simulator's discretized contact.
pub const REGION_MARGIN_RAD: f64 = 0.05;

/// Most ranked region sets tried against the hand before the search gives up.
pub const MAX_TRIED: usize = 40;

/// Largest friction use `|f_t|/(μ f_n)` of a candidate's planned equilibrium (with the
/// object's weight): the rest of each cone is the reserve that lets the object be perturbed,
/// and fingers land anywhere in their regions, without sliding. A grasp that needs most of its
/// friction just to stand is force closure (thesis §2.4) but slides at the first push.
pub const MAX_FRICTION_USE: f64 = 0.75;

/// Rim points per region whose reach the pose search checks, evenly spaced.
pub const RIM_CHECKS: u32 = 8;

/// Where the rim checks are, as a fraction of the region radius: a little beyond the rim, so
/// that the points between two checks (and the rim itself) are inside the checked reach.
pub const RIM_CHECK_RHO: f64 = 1.1;

/// Clearance between the object and the palm's top, m.
pub const PALM_CLEARANCE_M: f64 = 5e-3;

/// One candidate: a region set of the synthesis and what the hand made of it.
#[derive(Debug, Clone)]
pub struct Candidate {
    /// The synthesis' grasp (faces, regions, ranking radius).
    pub grasp: SpatialGrasp,
    /// Exact-cone margin and ε of the grasp at the region centres.
    pub closure: crate::report::ClosureReport,
    /// The plan when feasible: finger `i` takes region `order[i]`, object at `X_HO`.
    pub plan: Option<Feasible>,
    /// Why the candidate was rejected (the best assignment's reason).
    pub rejected: Option<String>,
}

/// A feasible candidate's plan.
#[derive(Debug, Clone)]
pub struct Feasible {
    /// Finger `i` takes region `order[i]`.
    pub order: [usize; 3],
    /// Pose of O in H.
    pub X_HO: Isometry3<f64>,
    /// The smallest joint-limit margin of the touch postures, relative to the joint ranges.
    pub joint_margin: f64,
    /// The scenario with this grasp placed (points, pose).
    pub scenario: Scenario,
    /// The planned grasp.
    pub planned: PlannedGrasp,
}

/// The outcome of a search.
#[derive(Debug, Clone)]
pub struct Search {
    /// Candidates tried, in ranking order.
    pub candidates: Vec<Candidate>,
    /// The report (statuses filled in by the caller as candidates are executed).
    pub report: SearchReport,
}

impl Search {
    /// The feasible candidates to execute, best first, at most `k`.
    pub fn to_execute(&self, k: usize) -> Vec<usize> {
        (0..self.candidates.len())
            .filter(|&c| self.candidates[c].plan.is_some())
            .take(k)
            .collect()
    }
}

/// Runs the search for the `Auto` grasp `gi` of `scn`.
///
/// # Errors
/// Numerical failures of the region synthesis. "No grasp" is an answer, not an error: the
/// report's verdict says why.
pub fn search(
    scn: &Scenario,
    gi: usize,
    object: &Object,
    hand: &HandModel,
    auto: AutoGrasp,
) -> Result<Search, RunError> {
    let t0 = std::time::Instant::now();
    let label = scn.grasps[gi].label.clone();
    let mut report = SearchReport {
        grasp: label,
        quality: "region_radius".into(),
        model: scn.contact.name().into(),
        margin_rad: REGION_MARGIN_RAD,
        choose_pose: auto.choose_pose,
        tuples: 0,
        with_regions: 0,
        pruned_by_bound: 0,
        counts: String::new(),
        candidates: Vec::new(),
        verdict: "no_grasp".into(),
        reason: None,
        search_s: 0.0,
        region_samples: Vec::new(),
    };
    let model = match scn.contact {
        ContactModel::HardFinger { mu } if mu > 0.0 => SpatialModel::HardFingers { mu },
        ContactModel::SoftFinger { mu, .. } if mu > 0.0 => SpatialModel::SoftFingers { mu },
        _ => {
            report.reason = Some(format!(
                "{} contacts cannot hold a solid with {} fingers: without friction spatial force \
                 closure needs 7 point contacts (thesis §2.4.4, Fig. 2.19); give the contacts \
                 friction (HardFinger with μ > 0)",
                scn.contact.name(),
                hand.fingers.len()
            ));
            report.search_s = t0.elapsed().as_secs_f64();
            return Ok(Search {
                candidates: Vec::new(),
                report,
            });
        }
    };
    let synthesis = synthesize_spatial_top(
        &object.poly,
        model,
        hand.fingers.len(),
        REGION_MARGIN_RAD,
        MAX_TRIED,
    )
    .map_err(|e| RunError::Input {
        field: format!("grasps[{gi}].points"),
        message: format!("the region synthesis failed: {e}"),
    })?;
    report.tuples = synthesis.counts.tuples;
    report.with_regions = synthesis.counts.with_regions;
    report.pruned_by_bound = synthesis.counts.pruned_by_bound;
    report.counts = synthesis.counts.to_string();
    let pieces = material_pieces(object);
    let mut candidates = Vec::new();
    let mut feasible = 0;
    for grasp in synthesis.ranked.iter().take(MAX_TRIED) {
        let c = try_candidate(scn, gi, object, &pieces, hand, auto, grasp)?;
        feasible += usize::from(c.plan.is_some());
        report
            .candidates
            .push(candidate_report(object, &c, report.candidates.len()));
        candidates.push(c);
        if feasible >= auto.candidates {
            break;
        }
    }
    if feasible > 0 {
        report.verdict = "found".into();
    } else {
        report.reason = Some(if synthesis.ranked.is_empty() {
            format!(
                "no face tuple of the {} has independent regions with μ = {} and a margin of \
                 {REGION_MARGIN_RAD} rad: {}",
                object.name,
                scn.contact.mu(),
                synthesis.counts
            )
        } else {
            format!(
                "none of the best {} region sets can be reached by the hand (see the candidates' \
                 reasons)",
                candidates.len()
            )
        });
    }
    report.search_s = t0.elapsed().as_secs_f64();
    Ok(Search { candidates, report })
}

/// Tries one region set: every finger assignment (best-facing first), every pose choice.
fn try_candidate(
    scn: &Scenario,
    gi: usize,
    object: &Object,
    pieces: &[Polyhedron],
    hand: &HandModel,
    auto: AutoGrasp,
    grasp: &SpatialGrasp,
) -> Result<Candidate, RunError> {
    let normals: Vec<Vector3<f64>> = grasp
        .faces
        .iter()
        .map(|&f| object.poly.faces()[f].normal())
        .collect();
    let contacts: Vec<PointContact> = grasp
        .grasp_points
        .iter()
        .zip(&normals)
        .map(|(p, n)| PointContact::new(Point3::from(*p), *n, scn.contact))
        .collect::<Result<_, _>>()
        .map_err(|e| RunError::Input {
            field: "contact".into(),
            message: e.to_string(),
        })?;
    let closure = super::synthesis::closure_report(&contacts, object.size)?;
    let mut candidate = Candidate {
        grasp: grasp.clone(),
        closure,
        plan: None,
        rejected: None,
    };
    if let Some(why) = off_material(object, pieces, grasp) {
        candidate.rejected = Some(why);
        return Ok(candidate);
    }
    if let Some(why) = squeeze_friction(scn, gi, &contacts) {
        candidate.rejected = Some(why);
        return Ok(candidate);
    }
    let mut reasons: Vec<String> = Vec::new();
    for order in assignments(hand, &normals) {
        let poses = if auto.choose_pose {
            choose_poses(hand, object, grasp, order, scn.grasps[gi].approach_backoff)
        } else {
            vec![scn.X_HO]
        };
        if poses.is_empty() {
            reasons.push(format!(
                "order {order:?}: no object pose puts every fingertip within reach"
            ));
        }
        for X_HO in poses {
            match place(scn, gi, object, hand, grasp, order, X_HO) {
                Ok(f) => {
                    candidate.plan = Some(f);
                    return Ok(candidate);
                }
                Err(why) => reasons.push(format!("order {order:?}: {why}")),
            }
        }
    }
    candidate.rejected = Some(
        reasons
            .first()
            .cloned()
            .unwrap_or_else(|| "no finger assignment".into()),
    );
    Ok(candidate)
}

/// The squeeze alone (no weight, every finger pressing at least half its share as in
/// planning) must use at most [`MAX_FRICTION_USE`] of the cones, before any pose is searched:
/// a grasp that fails this needs its friction against itself. With the weight it is checked
/// again once the pose is known ([`place`]).
fn squeeze_friction(scn: &Scenario, gi: usize, contacts: &[PointContact]) -> Option<String> {
    use crate::equilibrium::{EquilibriumOptions, EquilibriumVerdict, InternalForce, solve};
    let f = scn.grasps[gi].internal_force;
    let opts = EquilibriumOptions {
        internal: InternalForce::TotalNormal(f),
        min_normal: f / (2.0 * contacts.len() as f64),
        ..Default::default()
    };
    match solve(contacts, &opts) {
        Ok(EquilibriumVerdict::Feasible(forces)) if forces.worst_ratio <= MAX_FRICTION_USE => None,
        Ok(EquilibriumVerdict::Feasible(forces)) => Some(format!(
            "its squeeze alone uses {:.0}% of a friction cone (at most {:.0}%: the reserve \
             keeps the fingers from sliding when the object is perturbed)",
            forces.worst_ratio * 100.0,
            MAX_FRICTION_USE * 100.0
        )),
        Ok(EquilibriumVerdict::Infeasible(_)) => {
            Some("the squeeze has no equilibrium inside the friction cones".into())
        }
        Err(e) => Some(format!("the squeeze's equilibrium failed: {e}")),
    }
}

/// Plans the candidate with finger `i` on region `order[i]` and the object at `X_HO`: the
/// scenario with the points placed, the plan, its tendon and palm checks.
fn place(
    scn: &Scenario,
    gi: usize,
    object: &Object,
    hand: &HandModel,
    grasp: &SpatialGrasp,
    order: [usize; 3],
    X_HO: Isometry3<f64>,
) -> Result<Feasible, String> {
    if let Some(why) = palm_overlap(hand, object, &X_HO) {
        return Err(why);
    }
    let mut placed = scn.clone();
    placed.X_HO = X_HO;
    placed.grasps[gi].points = GraspPoints::Placed(
        order
            .iter()
            .map(|&r| {
                let f = grasp.faces[r];
                GraspPoint {
                    face: face_name(object, f),
                    uv: [0.0, 0.0],
                    at_O: Some(Point3::from(grasp.grasp_points[r])),
                }
            })
            .collect(),
    );
    let planned = plan_grasp(&placed, gi, object, hand).map_err(|e| e.to_string())?;
    if planned.forces.worst_ratio > MAX_FRICTION_USE {
        return Err(format!(
            "its equilibrium uses {:.0}% of a friction cone (at most {:.0}%: the reserve \
             keeps the fingers from sliding when the object is perturbed)",
            planned.forces.worst_ratio * 100.0,
            MAX_FRICTION_USE * 100.0
        ));
    }
    tendon_check(&placed, hand, &planned)?;
    let joint_margin = planned
        .fingers
        .iter()
        .map(|pf| relative_margin(hand, pf.index, &pf.theta_touch))
        .fold(f64::INFINITY, f64::min);
    Ok(Feasible {
        order,
        X_HO,
        joint_margin,
        scenario: placed,
        planned,
    })
}

/// The smallest joint-limit margin of finger `i` at `theta`, relative to each joint's range.
fn relative_margin(hand: &HandModel, i: usize, theta: &Vector3<f64>) -> f64 {
    let f = &hand.fingers[i];
    let m = f.limit_margins(theta);
    (0..3)
        .map(|k| m[k] / (f.upper[k] - f.lower[k]))
        .fold(f64::INFINITY, f64::min)
}

/// The tendons must deliver each finger's holding torque at the touch posture: the joint
/// torque of its planned contact force plus gravity compensation, distributed over the
/// tendons within their tension limits (the controller's own distribution).
fn tendon_check(scn: &Scenario, hand: &HandModel, planned: &PlannedGrasp) -> Result<(), String> {
    let mut dist = TensionDistributor::new(&hand.tendons).map_err(|e| e.to_string())?;
    let g_H = scn.X_WH.rotation.inverse() * scn.sim.gravity;
    for pf in &planned.fingers {
        let finger = &hand.fingers[pf.index];
        let J = finger.jacobian_point(&pf.theta_touch, &pf.p_D);
        let F_H = scn.X_HO.rotation * pf.F_O;
        let tau = J.transpose() * F_H + finger.gravity_torque(&pf.theta_touch, &g_H);
        let t_pre = nalgebra::Vector4::repeat(hand.tendons.t_min);
        let out = dist.distribute(&tau, &t_pre).map_err(|e| e.to_string())?;
        if out.is_saturated() {
            return Err(format!(
                "finger {}: the tendons cannot deliver its holding torque {:?} N·m within \
                 [{}, {}] N",
                pf.index,
                [tau.x, tau.y, tau.z].map(|v| (v * 1e4).round() / 1e4),
                hand.tendons.t_min,
                hand.tendons.t_max
            ));
        }
    }
    Ok(())
}

/// The height of the palm's top in H: the highest point of the palm link's collision shapes.
fn palm_top(hand: &HandModel) -> f64 {
    use crate::geometry::Primitive;
    hand.links[0]
        .collisions
        .iter()
        .map(|c| {
            let up = c.pose.rotation.inverse() * Vector3::z();
            let reach = match c.shape {
                Primitive::Box { half_extents } => half_extents.dot(&up.abs()),
                Primitive::Cylinder {
                    radius,
                    half_length,
                } => half_length * up.z.abs() + radius * (1.0 - up.z * up.z).max(0.0).sqrt(),
                Primitive::Capsule {
                    radius,
                    half_length,
                } => half_length * up.z.abs() + radius,
                Primitive::Sphere { radius } => radius,
            };
            c.pose.translation.vector.z + reach
        })
        .fold(f64::NEG_INFINITY, f64::max)
        .max(0.0)
}

/// Why the object at `X_HO` would overlap the palm (`None` when it clears it by
/// [`PALM_CLEARANCE_M`]).
fn palm_overlap(hand: &HandModel, object: &Object, X_HO: &Isometry3<f64>) -> Option<String> {
    let top = palm_top(hand);
    let low = object
        .poly
        .vertices()
        .iter()
        .map(|v| (X_HO * Point3::from(*v)).z)
        .fold(f64::INFINITY, f64::min);
    (low < top + PALM_CLEARANCE_M).then(|| {
        format!(
            "the object's lowest point would be {:.1} mm above the palm (at least {:.0} mm)",
            (low - top) * 1e3,
            PALM_CLEARANCE_M * 1e3
        )
    })
}

/// The convex pieces of a non-convex object as polyhedra (empty for a convex one).
fn material_pieces(object: &Object) -> Vec<Polyhedron> {
    object
        .pieces
        .iter()
        .filter_map(|p| {
            let pts: Vec<Vector3<f64>> = p.iter().map(|q| q.coords).collect();
            Polyhedron::from_points(&pts).ok()
        })
        .collect()
}

/// The name of hull face `f` (`face{f}` for an unnamed one).
fn face_name(object: &Object, f: usize) -> String {
    object.poly.faces()[f]
        .name()
        .map_or_else(|| format!("face{f}"), str::to_string)
}

/// For a non-convex object (convex pieces, `pieces`), a region whose disk leaves the material (a hull
/// face over a cavity): its centre and rim must lie on a piece.
fn off_material(object: &Object, pieces: &[Polyhedron], grasp: &SpatialGrasp) -> Option<String> {
    if object.pieces.is_empty() {
        return None;
    }
    let inset = 1e-6 * object.size;
    for d in &grasp.regions {
        for k in 0..=8 {
            let (rho, th) = if k == 0 {
                (0.0, 0.0)
            } else {
                (1.0, f64::from(k) * std::f64::consts::TAU / 8.0)
            };
            let n = object.poly.faces()[d.face].normal();
            let q = d.point_at(rho, th) - n * inset;
            if !pieces.iter().any(|p| p.contains(&q)) {
                return Some(format!(
                    "its region on hull face {} lies partly over a cavity (not on the material)",
                    d.face
                ));
            }
        }
    }
    None
}

/// The assignments of three regions to the fingers, best-facing first: finger `i` takes region
/// `order[i]`; ranked by how well the contact normals can be turned to face the fingers' bases
/// (the Wahba residual of [`facing_rotation`]).
fn assignments(hand: &HandModel, normals: &[Vector3<f64>]) -> Vec<[usize; 3]> {
    let mut all = Vec::new();
    for a in 0..3 {
        for b in 0..3 {
            for c in 0..3 {
                if a != b && b != c && a != c {
                    all.push([a, b, c]);
                }
            }
        }
    }
    let dirs = finger_directions(hand);
    let mut scored: Vec<(f64, [usize; 3])> = all
        .into_iter()
        .map(|o| {
            let n: [Vector3<f64>; 3] = o.map(|r| normals[r]);
            let R = facing_rotation(&n, &dirs, &[Vector3::zeros(); 3]);
            let cost: f64 = (0..3).map(|i| (R * n[i] - dirs[i]).norm_squared()).sum();
            (cost, o)
        })
        .collect();
    scored.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    scored.into_iter().map(|(_, o)| o).collect()
}

/// Each finger's horizontal direction from the palm axis to its base, in H.
fn finger_directions(hand: &HandModel) -> [Vector3<f64>; 3] {
    std::array::from_fn(|i| {
        let b = hand.fingers[i].origins[0].translation.vector;
        Vector3::new(b.x, b.y, 0.0)
            .try_normalize(1e-12)
            .unwrap_or_else(Vector3::x)
    })
}

/// The rotation `R` (O → H) that best turns each outward contact normal `n[i]` toward finger
/// `i`'s base direction `d[i]` and each contact's offset from the contacts' centroid `p[i]`
/// the same way (Wahba's problem, solved by SVD: Kabsch).
fn facing_rotation(
    n: &[Vector3<f64>; 3],
    d: &[Vector3<f64>; 3],
    p: &[Vector3<f64>; 3],
) -> UnitQuaternion<f64> {
    let mut B = Matrix3::zeros();
    for i in 0..3 {
        B += d[i] * n[i].transpose();
        B += d[i] * p[i].transpose();
    }
    let svd = B.svd(true, true);
    let (Some(u), Some(v_t)) = (svd.u, svd.v_t) else {
        return UnitQuaternion::identity();
    };
    let s = (u * v_t).determinant().signum();
    let R = u * Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, s)) * v_t;
    if !R.iter().all(|x| x.is_finite()) {
        return UnitQuaternion::identity();
    }
    // Orthogonal by construction (U, V orthogonal, det +1): no iterative re-orthogonalization
    // (nalgebra's `from_matrix` iterates without bound on an unlucky input).
    UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(R))
}

/// Object poses for the assignment `order` (finger `i` on region `order[i]` of `grasp`), best
/// first (at most 3): the facing rotation turned about the palm axis and the contacts' centroid
/// moved along it over a grid around the hand's nominal grasp centre, scored by the
/// fingertips' reach of the region centres ([`reach_score`]); the three best are refined by a
/// compass search on the reach of the centres and of [`RIM_CHECKS`] points of every region at
/// [`RIM_CHECK_RHO`] of its radius, so that
/// the hand reaches every placement the regions allow (§1.3), not only their centres. Poses
/// from which some rim point is out of reach are dropped.
fn choose_poses(
    hand: &HandModel,
    object: &Object,
    grasp: &SpatialGrasp,
    order: [usize; 3],
    backoff: f64,
) -> Vec<Isometry3<f64>> {
    let p: [Vector3<f64>; 3] = order.map(|r| grasp.grasp_points[r]);
    let n: [Vector3<f64>; 3] = order.map(|r| object.poly.faces()[grasp.faces[r]].normal());
    let centroid = (p[0] + p[1] + p[2]) / 3.0;
    let offsets = p.map(|q| q - centroid);
    let dirs = finger_directions(hand);
    let R0 = facing_rotation(&n, &dirs, &offsets);
    let centre = hand.nominal_grasp_centre;
    let pose = |x: &[f64; 4]| {
        let R = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), x[0]) * R0;
        let at = Vector3::new(centre.x + x[1], centre.y + x[2], centre.z + x[3]);
        Isometry3::from_parts(Translation3::from(at - R * centroid), R)
    };
    let centres: [Vec<Vector3<f64>>; 3] = std::array::from_fn(|i| vec![p[i]]);
    let rims: [Vec<Vector3<f64>>; 3] = std::array::from_fn(|i| {
        let d = &grasp.regions[order[i]];
        std::iter::once(p[i])
            .chain((0..RIM_CHECKS).map(|k| {
                d.point_at(
                    RIM_CHECK_RHO,
                    f64::from(k) * std::f64::consts::TAU / f64::from(RIM_CHECKS),
                )
            }))
            .collect()
    });
    let coarse = |x: &[f64; 4]| reach_score(hand, object, &pose(x), &centres, &n, backoff);
    let fine = |x: &[f64; 4]| reach_score(hand, object, &pose(x), &rims, &n, backoff);
    // The grid's points, and the refinements of its three best, are independent: they are
    // scored on all cores (rayon), in their order, so the poses do not depend on the threads.
    let points: Vec<[f64; 4]> = (-6..=6)
        .flat_map(|yaw_step| {
            (-4..=4).map(move |dz_step| {
                [
                    f64::from(yaw_step) * 10f64.to_radians(),
                    0.0,
                    0.0,
                    f64::from(dz_step) * 7.5e-3,
                ]
            })
        })
        .collect();
    let mut grid: Vec<(f64, [f64; 4])> = points.par_iter().map(|x| (coarse(x), *x)).collect();
    grid.sort_by(|a, b| b.0.total_cmp(&a.0));
    let starts: Vec<[f64; 4]> = grid
        .iter()
        .take(3)
        .take_while(|(s, _)| *s >= 0.0)
        .map(|(_, x)| *x)
        .collect();
    let mut out: Vec<(f64, [f64; 4])> = starts
        .par_iter()
        .map(|x| refine(&fine, *x, fine(x)))
        .filter(|refined| refined.0 >= 0.0)
        .collect();
    out.sort_by(|a, b| b.0.total_cmp(&a.0));
    out.into_iter().map(|(_, x)| pose(&x)).collect()
}

/// Compass search from `x` (score `s`): steps of 5° and 5 mm halved four times.
fn refine(
    score: &(dyn Fn(&[f64; 4]) -> f64 + Sync),
    mut x: [f64; 4],
    mut s: f64,
) -> (f64, [f64; 4]) {
    let mut step = [5f64.to_radians(), 5e-3, 5e-3, 5e-3];
    for _ in 0..4 {
        let mut improved = true;
        let mut rounds = 0;
        while improved && rounds < 8 {
            improved = false;
            rounds += 1;
            for k in 0..4 {
                for sign in [-1.0, 1.0] {
                    let mut y = x;
                    y[k] += sign * step[k];
                    let t = score(&y);
                    if t > s {
                        (x, s, improved) = (y, t, true);
                    }
                }
            }
        }
        step = step.map(|v| v / 2.0);
    }
    (s, x)
}

/// How comfortably the fingers reach their contact points `p[i]` (all on the face of normal
/// `n[i]`) with the object at `X_HO`: the smallest relative joint-limit margin of the tangent
/// postures, touching and backed off by `backoff` along the normal (≥ 0 when all are
/// reachable), or a
/// negative number (minus one minus the fingertip residuals in metres, minus the palm
/// penetration) when a fingertip cannot be placed or the object meets the palm.
fn reach_score(
    hand: &HandModel,
    object: &Object,
    X_HO: &Isometry3<f64>,
    p: &[Vec<Vector3<f64>>; 3],
    n: &[Vector3<f64>; 3],
    backoff: f64,
) -> f64 {
    if palm_overlap(hand, object, X_HO).is_some() {
        return -2.0;
    }
    let mut worst = f64::INFINITY;
    let mut miss = 0.0;
    for i in 0..3 {
        let n_H = X_HO.rotation * n[i];
        for (q, b) in p[i].iter().flat_map(|q| [(q, 0.0), (q, backoff)]) {
            let p_H = (X_HO * Point3::from(*q)).coords;
            match hand.fingers[i].reachability(&p_H, &n_H, b) {
                Ok(r) if r.reachable => worst = worst.min(relative_margin(hand, i, &r.theta)),
                Ok(r) => miss += r.residual_m.max(1e-6),
                Err(_) => miss += 1.0,
            }
        }
    }
    if miss > 0.0 { -1.0 - miss } else { worst }
}

/// The report line of candidate `c` (its index `rank` in the tried list).
fn candidate_report(object: &Object, c: &Candidate, rank: usize) -> CandidateReport {
    let g = &c.grasp;
    CandidateReport {
        rank: rank + 1,
        faces: g.faces.iter().map(|&f| face_name(object, f)).collect(),
        points_O: g.grasp_points.iter().map(|p| [p.x, p.y, p.z]).collect(),
        class: g.class.map(usize::from),
        region_radii: g.regions.iter().map(|d| d.radius).collect(),
        min_radius: g.min_radius,
        margin: c.closure.margin,
        epsilon: c.closure.epsilon,
        finger_regions: c.plan.as_ref().map(|f| f.order.to_vec()),
        X_HO: c
            .plan
            .as_ref()
            .map(|f| crate::report::PoseReport::from(&f.X_HO)),
        joint_margin: c.plan.as_ref().map(|f| f.joint_margin),
        friction_use: c.plan.as_ref().map(|f| f.planned.forces.worst_ratio),
        status: if c.plan.is_some() {
            "feasible".into()
        } else {
            "rejected".into()
        },
        reason: c.rejected.clone(),
        executed_as: None,
    }
}

/// A placement sampled inside a candidate's regions.
#[derive(Debug, Clone)]
pub struct RegionSample {
    /// The placed points, in finger order.
    pub points: GraspPoints,
    /// Each finger's distance from its region's centre over the region radius.
    pub rho: Vec<f64>,
}

/// `n` placements across the regions of `grasp` with the fingers of `plan` (grasp `gi`): samples alternate
/// between the rims (ρ = 1, where the regions' guarantee is tightest) and the interiors
/// (ρ = √((k + ½)/n), area-uniform), at angles `2π·frac(k·φ + i/3)` for finger `i` (φ the golden
/// ratio's fraction: the fingers' angles are decorrelated and cover the circle).
pub fn region_samples(
    grasp: &SpatialGrasp,
    plan: &Feasible,
    gi: usize,
    n: usize,
) -> Vec<RegionSample> {
    const PHI: f64 = 0.618_033_988_749_894_8;
    let faces = plan.scenario.grasps[gi].points.placed();
    (0..n)
        .map(|k| {
            let rho = if k % 2 == 0 {
                1.0
            } else {
                ((k as f64 + 0.5) / n as f64).sqrt()
            };
            let mut rhos = Vec::new();
            let points = plan
                .order
                .iter()
                .enumerate()
                .map(|(i, &r)| {
                    let theta = std::f64::consts::TAU * (k as f64 * PHI + i as f64 / 3.0).fract();
                    rhos.push(rho);
                    GraspPoint {
                        face: faces[i].face.clone(),
                        uv: [0.0, 0.0],
                        at_O: Some(Point3::from(grasp.regions[r].point_at(rho, theta))),
                    }
                })
                .collect();
            RegionSample {
                points: GraspPoints::Placed(points),
                rho: rhos,
            }
        })
        .collect()
}

/// The report line of an executed region sample.
pub fn sample_report(
    label: &str,
    rho: &[f64],
    placed: &Scenario,
    gi: usize,
    g: &crate::report::GraspReport,
) -> crate::report::RegionSampleReport {
    crate::report::RegionSampleReport {
        label: label.to_string(),
        points_O: placed.grasps[gi]
            .points
            .placed()
            .iter()
            .filter_map(|p| p.at_O.map(|a| [a.x, a.y, a.z]))
            .collect(),
        rho: rho.to_vec(),
        force_closure: g.force_closure.verdict.clone(),
        returned: g
            .stability
            .as_ref()
            .map(|st| st.axes.iter().all(|a| a.returned)),
        lambda_min_measured: g
            .measured
            .as_ref()
            .and_then(|m| m.eigenvalues.first().copied()),
        pass: g.failures.is_empty(),
    }
}
