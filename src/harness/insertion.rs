#![allow(non_snake_case)]
//! Peg-in-hole insertion with the grasp's compliance (thesis Fig. 3.7, §3.3.3, §3.5: "stably
//! grasp the peg, put the compliance center at the mouth of the hole, and push the peg into the
//! hole" — the Remote Center Compliance of Whitney 1982, by active stiffness).
//!
//! The hole is a kinematic fixture (`sim::FixtureSpec`) the peg touches and the hand does not:
//! a square hole of side `hole_side` and depth `depth` through a block, its mouth chamfered
//! (`chamfer_width` across, at `chamfer_angle_deg` from the hole's axis). Its frame F has its
//! origin at the mouth's centre and z out of the hole. A trial places the mouth `gap` beyond
//! the peg's tip along the insertion direction, offset by the lateral error `e` (along F's x)
//! and tilted by the angular error `θ` (about F's y, through the mouth), then moves the hole
//! at `speed` against the peg along the nominal insertion direction (the hand stays put: a
//! fixed multibody root cannot be driven at a velocity in Rapier 0.36, README) until
//! - the tip reaches `target_depth` below the mouth: **inserted**;
//! - the force resisting the insertion exceeds `max_force`: **jammed** (the hole is then
//!   stopped: a jam is a result), with the number of walls the peg touches (two-point contact
//!   is where Whitney's jamming and wedging happen);
//! - a fingertip slid on the peg by more than [`SLIP_LIMIT_M`], or let go: **slipped**;
//! - the hole travelled twice the distance to the target depth without getting there:
//!   **stuck**.
//!
//! Every step records the depth, the insertion force, the lateral force, the moment about
//! the tip, the peg's tilt against the hole's axis and the fingers' largest slip on the peg
//! (decimated to [`SAMPLE_EVERY`] steps in the report).

use super::RunError;
use super::run::{Execution, Observer};
use crate::scenario::InsertionProtocol;
use crate::screw::Wrench;
use crate::sim::FixtureSpec;
use nalgebra::{Isometry3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};

/// A fingertip sliding on the peg by more than this (m) ends the trial: slipped.
pub const SLIP_LIMIT_M: f64 = 1e-3;

/// Every how many physics steps a trial's sample is kept in the report.
pub const SAMPLE_EVERY: u64 = 10;

/// The hole's name for the observer (the recordings' frame and entity).
pub const HOLE: &str = "hole";

/// A trial's errors: the hole's lateral offset along F's x (m) and tilt about F's y (rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InsertionErrors {
    /// Lateral error, m.
    pub lateral: f64,
    /// Angular error, rad.
    pub angular: f64,
}

/// How a trial ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InsertionOutcome {
    /// The tip reached the target depth.
    Inserted,
    /// The insertion force passed the limit.
    Jammed,
    /// A fingertip slid on the peg past [`SLIP_LIMIT_M`], or let go.
    Slipped,
    /// The hole travelled twice the distance to the target without getting there.
    Stuck,
}

impl InsertionOutcome {
    /// The report's name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Inserted => "inserted",
            Self::Jammed => "jammed",
            Self::Slipped => "slipped",
            Self::Stuck => "stuck",
        }
    }
}

/// One sample of a trial.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InsertionSample {
    /// Time since the trial started, s.
    pub t: f64,
    /// The tip's depth below the mouth along the hole's axis, m (negative: above it).
    pub depth: f64,
    /// The hole's force on the peg against the insertion, N.
    pub insertion_force: f64,
    /// Its magnitude across the hole's axis, N.
    pub lateral_force: f64,
    /// The magnitude of its moment about the tip, N·m.
    pub moment: f64,
    /// The angle between the peg's axis and the hole's, rad.
    pub tilt: f64,
    /// The largest migration of a fingertip's contact point on the peg since the start, m
    /// (sliding and rolling both move it).
    pub slip: f64,
    /// The largest net sliding of a fingertip on the peg since the start, m: the vector
    /// integral of the contact's tangential velocity (rolling does not slide).
    pub sliding: f64,
    /// How many of the hole's faces the peg touches.
    pub faces_touched: usize,
    /// Whether it touches two opposite walls (Whitney's two-point contact).
    pub two_point: bool,
}

/// A finished trial.
#[derive(Debug, Clone, PartialEq)]
#[allow(non_snake_case)]
pub struct InsertionTrial {
    /// The errors it started from.
    pub errors: InsertionErrors,
    /// How it ended.
    pub outcome: InsertionOutcome,
    /// Why, in words.
    pub reason: String,
    /// Its duration, s.
    pub time_s: f64,
    /// The largest insertion force, N.
    pub peak_force: f64,
    /// The largest lateral force, N.
    pub peak_lateral_force: f64,
    /// The depth reached, m.
    pub depth: f64,
    /// Samples every [`SAMPLE_EVERY`] steps and the last.
    pub samples: Vec<InsertionSample>,
    /// The depth at which the peg first touched two opposite walls, m (every step checked).
    pub two_point_depth: Option<f64>,
    /// The peg's pose at the start, in W.
    pub X_WO0: Isometry3<f64>,
    /// The hole's pose at the start, in W.
    pub X_WF0: Isometry3<f64>,
}

/// Whitney's quasi-static chamfer crossing (Whitney 1982, "Quasi-static assembly of compliantly
/// supported rigid parts", §3) for a trial without angular error: the peg, supported with the
/// lateral compliance `c_lat` at its tip (m/N, for a force at the tip with the peg free to
/// turn: the translational block of `K⁻¹` about the tip, along the error), meets the chamfer
/// where its side reaches it and is pushed across as the hole rises.
/// - The side at `half_width` from the axis meets the chamfer at the depth
///   `d₀ = (h + w − e − half_width)/tan α` (h the hole's half-side, w the chamfer's width, e the
///   lateral error, α the chamfer's angle from the axis); with `e ≤ c = h − half_width` it
///   never touches.
/// - At depth `d ∈ [d₀, w/tan α]` the tip is displaced `δ = (d − d₀)·tan α`, so the lateral force
///   is `F_x = δ/c_lat`, and the chamfer's normal force with sliding friction μ gives
///   `F_z = F_x·(tan α + μ)/(1 − μ·tan α)`.
/// - Beyond the chamfer (`e > c + w`) the peg lands on the block's top: a jam.
///
/// The prediction is for rigid support. A grasp whose fingers slide on the peg (the
/// report's `slip_m`) yields instead.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChamferCrossing {
    /// The depth at which the peg first touches the chamfer, m (`None`: it does not).
    pub contact_depth: Option<f64>,
    /// The lateral force at the end of the chamfer, N.
    pub lateral_force: f64,
    /// The force against the insertion at the end of the chamfer, N.
    pub insertion_force: f64,
    /// The peg lands on the block's top (the error is beyond the chamfer).
    pub lands_on_top: bool,
}

/// The lateral compliance at the tip `tip_O` along the unit `u` (m/N), from `K` about `from`
/// (both in O): a force at the tip with the peg free to turn displaces the tip by
/// `uᵀ·C_tt·u` per newton, `C_tt` the translational block of `K⁻¹` about the tip. `None`
/// when `K` is singular or not positive along `u`.
pub fn lateral_compliance(
    K: &nalgebra::Matrix6<f64>,
    from: &Point3<f64>,
    tip_O: &Point3<f64>,
    u: &Vector3<f64>,
) -> Option<f64> {
    let C = compliance_about(K, from, tip_O)?;
    let c = (u.transpose() * C.fixed_view::<3, 3>(0, 0) * u)[0];
    (c.is_finite() && c > 0.0).then_some(c)
}

/// The compliance about `to` of the stiffness `K` about `from` (both in O): the inverse of
/// `K`'s symmetric part moved to `to`; `None` when it is singular.
pub fn compliance_about(
    K: &nalgebra::Matrix6<f64>,
    from: &Point3<f64>,
    to: &Point3<f64>,
) -> Option<nalgebra::Matrix6<f64>> {
    let K = crate::stiffness::change_reference(K, from, to);
    ((K + K.transpose()) * 0.5).try_inverse()
}

/// The peg's motion under a unit wall force at its side facing `side`·x (F's axes), `z` above
/// the tip: the normal −side·x and the sliding friction μ against the insertion, at
/// (side·b, 0, z), through the compliance `C_F` about the tip (translation, then rotation).
#[allow(non_snake_case)]
fn wall_response(
    C_F: &nalgebra::Matrix6<f64>,
    mu: f64,
    b: f64,
    side: f64,
    z: f64,
) -> nalgebra::Vector6<f64> {
    let f = Vector3::new(-side, 0.0, mu);
    let m = Vector3::new(side * b, 0.0, z).cross(&f);
    C_F * nalgebra::Vector6::new(f.x, f.y, f.z, m.x, m.y, m.z)
}

/// [`ChamferCrossing`] for `setup`, a peg of `half_width` along the error, the lateral
/// compliance `c_lat` (m/N) at its tip, and the lateral error `e` (m, either sign).
pub fn chamfer_crossing(
    setup: &InsertionProtocol,
    half_width: f64,
    c_lat: f64,
    e: f64,
) -> ChamferCrossing {
    let (h, w) = (0.5 * setup.hole_side, setup.chamfer_width);
    let e = e.abs();
    let clearance = h - half_width;
    let none = ChamferCrossing {
        contact_depth: None,
        lateral_force: 0.0,
        insertion_force: 0.0,
        lands_on_top: false,
    };
    if e <= clearance {
        return none;
    }
    if e > clearance + w || w == 0.0 {
        return ChamferCrossing {
            lands_on_top: true,
            ..none
        };
    }
    let tan = setup.chamfer_angle.tan();
    let d0 = (h + w - e - half_width) / tan;
    let delta = e - clearance;
    let lateral = delta / c_lat;
    let ratio = (tan + setup.mu) / (1.0 - setup.mu * tan);
    ChamferCrossing {
        contact_depth: Some(d0),
        lateral_force: lateral,
        insertion_force: lateral * ratio,
        lands_on_top: false,
    }
}

/// Where the peg touches a wall in Whitney's one-point contact.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OnePoint {
    /// The tip's edge on a wall.
    Tip,
    /// A wall's edge (below the chamfer) on the peg's side.
    Edge,
}

/// Whitney's two-point contact (Whitney 1982, §4) predicted for a trial: the depth at which
/// the peg, pinned against one wall below the chamfer, meets the opposite one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TwoPointContact {
    /// The tip's depth below the mouth then, m.
    pub depth: f64,
    /// The peg's tilt against the hole's axis then, rad.
    pub tilt: f64,
    /// The first contact's normal force then, N.
    pub wall_force: f64,
    /// The first contact.
    pub pinned: OnePoint,
    /// The wall it is on: +1 at F's +x, −1 at −x.
    pub side: f64,
    /// Whitney's wedging condition: two-point contact within μ·D below the wall's edge (D
    /// the hole's side), where the two contacts' friction cones can hold the peg.
    pub wedging: bool,
}

/// Whitney's one-point contact followed to two-point contact, quasi-statically, in the hole's
/// frame F at the start of the trial (the peg's tip at `tip_F`, its axis and the insertion
/// direction `a_F` into the hole, its side `half_width` = b from the axis along F's x; `C_F`
/// the grasp's compliance about the tip in F's axes, `K⁻¹` of the stiffness about the tip).
///
/// The hole travels along `a_F`; free, the tip is at `x(l)` across at depth `l` and the peg
/// leans by φ₀ (its top towards −x). Below the chamfer (depth `d_c`) the peg can touch a wall
/// (at ±h) with the tip's edge or a wall's edge with its side, `z = l − d_c` above the tip:
/// the point at height z of the side facing ±x is at `x − z·tan φ ± b`. The deepest overlap
/// is the one-point contact: the wall's normal force N and friction μN against the insertion,
/// at that point, displace it back by the overlap through `C_F` and turn the peg (x and φ
/// change with the same wrench). Two-point contact is where the corrected peg overlaps the
/// opposite wall at the other height (tip ↔ edge): Whitney's `l₂` (cD/θ when the peg does not
/// turn). Quasi-static and elastic: the state at a depth depends only on the contacts there.
/// `None` when it does not happen within the hole's depth (or the compliance is not positive
/// against a wall).
#[allow(non_snake_case)]
pub fn two_point_contact(
    setup: &InsertionProtocol,
    half_width: f64,
    tip_F: &Point3<f64>,
    a_F: &nalgebra::Unit<Vector3<f64>>,
    C_F: &nalgebra::Matrix6<f64>,
) -> Option<TwoPointContact> {
    let h = 0.5 * setup.hole_side;
    let b = half_width;
    let dz = setup.chamfer_depth();
    let a = a_F.into_inner();
    let into = -Vector3::z();
    if a.dot(&into) <= 0.1 {
        return None;
    }
    // Free lean: the axis' top (−a) towards −x.
    let phi0 = (a.x).atan2(-a.z);
    // Overlap of the peg's side facing `side`·x at height z with the wall there.
    let overlap = |side: f64, z: f64, x: f64, phi: f64| side * (x - z * phi.tan()) + b - h;
    let step = 2e-5;
    let mut s = 0.0;
    loop {
        let tip = tip_F + a * s;
        s += step;
        let l = tip.coords.dot(&into);
        if l > setup.depth {
            return None;
        }
        if l < dz {
            continue;
        }
        let ze = l - dz;
        // The one-point contact: a point of the side that overlaps and, once the wall has
        // pushed it back, leaves the side's other point (tip or edge) clear.
        let mut pinned = None;
        for (side, z) in [(1.0, 0.0), (1.0, ze), (-1.0, 0.0), (-1.0, ze)] {
            let o = overlap(side, z, tip.x, phi0);
            if o <= 0.0 {
                continue;
            }
            let d = wall_response(C_F, setup.mu, b, side, z);
            // A turn θ about y moves the point at height z by θ·z along x.
            let push = -side * (d[0] + d[4] * z);
            if push <= 0.0 {
                return None;
            }
            let N = o / push;
            let (x, phi) = (tip.x + N * d[0], phi0 - N * d[4]);
            let z_other = if z == 0.0 { ze } else { 0.0 };
            if overlap(side, z_other, x, phi) <= 1e-12 {
                pinned = Some((side, z, N, x, phi));
                break;
            }
        }
        let Some((side, z, N, x, phi)) = pinned else {
            continue;
        };
        let other = if z == 0.0 { ze } else { 0.0 };
        if overlap(-side, other, x, phi) >= 0.0 {
            return Some(TwoPointContact {
                depth: l,
                tilt: phi.abs(),
                wall_force: N,
                pinned: if z == 0.0 {
                    OnePoint::Tip
                } else {
                    OnePoint::Edge
                },
                side,
                wedging: ze < setup.mu * setup.hole_side,
            });
        }
    }
}

/// The forces of Whitney's two-point phase at a depth (Whitney 1982, §4): the two contact
/// normal forces and the force against the insertion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TwoPointForces {
    /// The first contact's normal force, N.
    pub first: f64,
    /// The opposite contact's, N.
    pub second: f64,
    /// Their friction against the insertion, μ·(first + second), N.
    pub insertion_force: f64,
}

/// Whitney's two-point phase at depth `l` after `contact` (the same inputs as
/// [`two_point_contact`]): the two contacts (the first where it was, the opposite at the other
/// height) fix the peg across and in tilt, `tan φ = 2s·c/(z₂ − z₁)` and `x = s·c + z₁·tan φ`
/// (s the first wall's side, c the clearance); the grasp's deformation from the free pose is
/// the two contacts' wrenches (normal and sliding friction) through `C_F`, which gives their
/// normal forces; the insertion is resisted by their friction. `None` where one of them would
/// pull (the peg is not in two-point contact there) or `l` is above the wall's edge.
#[allow(non_snake_case)]
pub fn two_point_forces(
    setup: &InsertionProtocol,
    half_width: f64,
    tip_F: &Point3<f64>,
    a_F: &nalgebra::Unit<Vector3<f64>>,
    C_F: &nalgebra::Matrix6<f64>,
    contact: &TwoPointContact,
    l: f64,
) -> Option<TwoPointForces> {
    let (b, c) = (half_width, 0.5 * setup.hole_side - half_width);
    let dz = setup.chamfer_depth();
    let a = a_F.into_inner();
    let ze = l - dz;
    let along = a.dot(&-Vector3::z());
    if ze <= 0.0 || along <= 0.1 {
        return None;
    }
    // The free pose at that depth.
    let tip = tip_F + a * ((l + tip_F.z) / along);
    let phi0 = (a.x).atan2(-a.z);
    let s1 = contact.side;
    let (z1, z2) = match contact.pinned {
        OnePoint::Tip => (0.0, ze),
        OnePoint::Edge => (ze, 0.0),
    };
    let t = 2.0 * s1 * c / (z2 - z1);
    let x = s1 * c + z1 * t;
    let (dx, dphi) = (x - tip.x, t.atan() - phi0);
    let d1 = wall_response(C_F, setup.mu, b, s1, z1);
    let d2 = wall_response(C_F, setup.mu, b, -s1, z2);
    // Tip across: Σ Nᵢ·dᵢ[0]; tilt (top towards −x): −Σ Nᵢ·dᵢ[4].
    let A = nalgebra::Matrix2::new(d1[0], d2[0], -d1[4], -d2[4]);
    let n = A.try_inverse()? * nalgebra::Vector2::new(dx, dphi);
    (n[0] >= 0.0 && n[1] >= 0.0).then(|| TwoPointForces {
        first: n[0],
        second: n[1],
        insertion_force: setup.mu * (n[0] + n[1]),
    })
}

/// The hole block's convex pieces in F (z out of the hole, the mouth at z = 0): four walls,
/// each with its chamfer cut from the mouth's edge, and a floor at `depth`. The walls are
/// 1 cm thick beyond the chamfer.
pub fn hole_pieces(setup: &InsertionProtocol) -> Vec<Vec<Point3<f64>>> {
    let h = 0.5 * setup.hole_side;
    let w = setup.chamfer_width;
    let dz = setup.chamfer_depth();
    let a = h + w + 0.01;
    let d = setup.depth;
    // The +x wall's cross-section in (x, z), extruded over y ∈ [−a, a]; the others by turning
    // it about z.
    let section = [(h, -d), (a, -d), (a, 0.0), (h + w, 0.0), (h, -dz)];
    let mut pieces = Vec::new();
    for k in 0..4 {
        let R =
            Rotation3::from_axis_angle(&Vector3::z_axis(), k as f64 * std::f64::consts::FRAC_PI_2);
        let mut pts = Vec::new();
        for &(x, z) in &section {
            for y in [-a, a] {
                pts.push(R * Point3::new(x, y, z));
            }
        }
        pieces.push(pts);
    }
    let mut floor = Vec::new();
    for x in [-a, a] {
        for y in [-a, a] {
            for z in [-d - 0.01, -d] {
                floor.push(Point3::new(x, y, z));
            }
        }
    }
    pieces.push(floor);
    pieces
}

/// The hole block's surface in F (the pieces of [`hole_pieces`], unrounded): vertices and
/// outward triangles, for the recordings.
pub fn hole_mesh(setup: &InsertionProtocol) -> (Vec<Point3<f64>>, Vec<[u32; 3]>) {
    let (mut vertices, mut triangles) = (Vec::new(), Vec::new());
    for piece in hole_pieces(setup) {
        let pts: Vec<Vector3<f64>> = piece.iter().map(|p| p.coords).collect();
        let Ok(hull) = crate::geometry::Polyhedron::from_points(&pts) else {
            continue;
        };
        let m = hull.triangle_mesh();
        let base = vertices.len() as u32;
        vertices.extend(m.vertices.iter().map(|v| Point3::from(*v)));
        triangles.extend(m.triangles.iter().map(|t| t.map(|i| i + base)));
    }
    (vertices, triangles)
}

/// A trial's label: its errors, `e=2.0mm θ=1.0°`.
pub fn trial_label(e: InsertionErrors) -> String {
    format!(
        "e={:.1}mm θ={:.1}°",
        e.lateral * 1e3,
        e.angular.to_degrees()
    )
}

/// The hole's pose for a trial: the mouth `gap` beyond the tip along the insertion direction
/// `a_W`, its sides parallel to the peg's (F's x along the peg's `x_W` across the axis: a
/// square hole turned about its axis against the peg is narrower than its side), offset by
/// the lateral error along F's x and tilted by the angular error about F's y.
fn hole_pose(
    tip_W: &Point3<f64>,
    a_W: &Vector3<f64>,
    x_W: &Vector3<f64>,
    setup: &InsertionProtocol,
    e: InsertionErrors,
) -> Isometry3<f64> {
    let z = -a_W;
    let across = x_W - z * x_W.dot(&z);
    let x = if across.norm() > 1e-9 {
        across.normalize()
    } else {
        crate::contact::tangent_basis(&z).0
    };
    let y = z.cross(&x);
    let R = Rotation3::from_basis_unchecked(&[x, y, z])
        * Rotation3::from_axis_angle(&Vector3::y_axis(), e.angular);
    let mouth = tip_W + a_W * setup.gap + x * e.lateral;
    Isometry3::from_parts(
        Translation3::from(mouth.coords),
        UnitQuaternion::from_rotation_matrix(&R),
    )
}

/// Runs one trial on the settled grasp of `ex` (object released, held by the fingers), as
/// the phase `insertion <label>`; the observer sees the hole after every step and the trial's
/// samples under `label`. The hole stays where the trial ended it (the execution is done
/// with: the next trial grasps afresh).
pub fn run_trial(
    ex: &mut Execution<'_>,
    setup: &InsertionProtocol,
    errors: InsertionErrors,
    label: &str,
    obs: &mut dyn Observer,
) -> Result<InsertionTrial, RunError> {
    let X_WO0 = ex.sim.object_pose();
    let tip_W0 = X_WO0 * setup.tip_O;
    let a_W = X_WO0.rotation * setup.axis_O.into_inner();
    // The peg's first axis across the insertion direction lines the hole's sides up with it.
    let X_WF0 = hole_pose(
        &tip_W0,
        &a_W,
        &(X_WO0.rotation * setup.across_O()),
        setup,
        errors,
    );
    let id = ex
        .sim
        .add_fixture(&FixtureSpec {
            pieces_F: hole_pieces(setup),
            X_WF: X_WF0,
            friction: setup.mu,
        })
        .map_err(RunError::Sim)?;
    // The settled grasp holds the peg kinematically between protocols: let it go.
    ex.sim.set_object_kinematic(false);
    ex.phase(obs, &format!("insertion {label}"));
    let dt = ex.sim.config().dt;
    let travel_max = 2.0 * (setup.gap + setup.target_depth);
    let points0 = ex.contact_points_O();
    let tips: Vec<usize> = ex
        .plan
        .fingers
        .iter()
        .map(|pf| ex.hand.fingers[pf.index].distal_link())
        .collect();
    let mut slid_O = vec![Vector3::zeros(); tips.len()];
    let t0 = ex.sim.time();
    let mut samples = Vec::new();
    let mut two_point_depth = None;
    let (mut peak, mut peak_lat) = (0.0f64, 0.0f64);
    let mut k: u64 = 0;
    loop {
        let t = ex.sim.time() - t0;
        let travel = setup.speed * (t + dt);
        let X_WF = Translation3::from(-a_W * travel) * X_WF0;
        ex.sim
            .set_fixture_target_pose(id, &X_WF)
            .map_err(RunError::Sim)?;
        ex.step(obs)?;
        k += 1;
        ex.accumulate_slip(&tips, &mut slid_O, 0.0);
        let sliding = slid_O.iter().map(|v| v.norm()).fold(0.0, f64::max);
        let s = sample(ex, id, setup, &points0, sliding, t + dt)?;
        let (step, time) = (ex.sim.steps(), ex.sim.time());
        obs.fixture(HOLE, step, time, Some(&X_WF));
        peak = peak.max(s.insertion_force);
        peak_lat = peak_lat.max(s.lateral_force);
        if s.two_point && two_point_depth.is_none() {
            two_point_depth = Some(s.depth);
        }
        let depth = s.depth;
        let end = if s.depth >= setup.target_depth {
            Some((
                InsertionOutcome::Inserted,
                format!("reached {:.2} mm", s.depth * 1e3),
            ))
        } else if s.insertion_force > setup.max_force {
            Some((
                InsertionOutcome::Jammed,
                format!(
                    "{:.2} N against the insertion (limit {:.2} N) at {:.2} mm, touching {} face(s) of the hole",
                    s.insertion_force,
                    setup.max_force,
                    s.depth * 1e3,
                    s.faces_touched
                ),
            ))
        } else if s.slip.is_nan() || s.slip > SLIP_LIMIT_M {
            Some((
                InsertionOutcome::Slipped,
                if s.slip.is_nan() {
                    "a finger let go of the peg".to_string()
                } else {
                    format!("a fingertip slid {:.2} mm on the peg", s.slip * 1e3)
                },
            ))
        } else if travel > travel_max {
            Some((
                InsertionOutcome::Stuck,
                format!(
                    "the hole travelled {:.1} mm; the tip is at {:.2} mm",
                    travel * 1e3,
                    s.depth * 1e3
                ),
            ))
        } else {
            None
        };
        obs.insertion(label, (step, time), &s, end.is_some());
        if k.is_multiple_of(SAMPLE_EVERY) || end.is_some() {
            samples.push(s);
        }
        if let Some((outcome, reason)) = end {
            // Leave the hole where it is: a jam is a result, not a motion to continue.
            let X = ex.sim.fixture_pose(id).map_err(RunError::Sim)?;
            ex.sim
                .set_fixture_target_pose(id, &X)
                .map_err(RunError::Sim)?;
            return Ok(InsertionTrial {
                errors,
                outcome,
                reason,
                time_s: t + dt,
                peak_force: peak,
                peak_lateral_force: peak_lat,
                depth,
                samples,
                two_point_depth,
                X_WO0,
                X_WF0,
            });
        }
    }
}

/// The trial's state after a step.
fn sample(
    ex: &Execution<'_>,
    id: usize,
    setup: &InsertionProtocol,
    points0: &[Option<Point3<f64>>],
    sliding: f64,
    t: f64,
) -> Result<InsertionSample, RunError> {
    let X_WO = ex.sim.object_pose();
    let X_WF = ex.sim.fixture_pose(id).map_err(RunError::Sim)?;
    let tip_W = X_WO * setup.tip_O;
    let into = X_WF.rotation * -Vector3::z();
    let depth = (tip_W - Point3::from(X_WF.translation.vector)).dot(&into);
    let contacts = ex.sim.fixture_contacts(id).map_err(RunError::Sim)?;
    let w: Wrench = contacts
        .iter()
        .map(|c| Wrench::from_force_at(c.force_on_object_W, &Point3::from(c.p_W - tip_W)))
        .sum();
    let axial = w.force.dot(&into);
    let lateral = (w.force - into * axial).norm();
    // Faces touched: distinct normals (in F: ±x, ±y walls, their chamfers, the floor); two
    // of them opposite (two walls facing each other, within 20°: a wall's edge on the tilted
    // peg's face has the face's normal) is two-point contact.
    let mut normals: Vec<Vector3<f64>> = Vec::new();
    for c in &contacts {
        let n = c.n_W.into_inner();
        if !normals.iter().any(|m| m.dot(&n) > 0.999) {
            normals.push(n);
        }
    }
    let two_point = normals.iter().enumerate().any(|(i, n)| {
        normals[i + 1..]
            .iter()
            .any(|m| m.dot(n) < -(20f64.to_radians().cos()))
    });
    let peg_axis = X_WO.rotation * setup.axis_O.into_inner();
    let tilt = peg_axis.dot(&into).clamp(-1.0, 1.0).acos();
    let now = ex.contact_points_O();
    let mut slip = 0.0f64;
    for (a, b) in points0.iter().zip(&now) {
        match (a, b) {
            (Some(a), Some(b)) => slip = slip.max((b - a).norm()),
            (Some(_), None) => slip = f64::NAN,
            _ => {}
        }
    }
    Ok(InsertionSample {
        t,
        depth,
        insertion_force: -axial,
        lateral_force: lateral,
        moment: w.moment.norm(),
        tilt,
        slip,
        sliding,
        faces_touched: normals.len(),
        two_point,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn setup() -> InsertionProtocol {
        InsertionProtocol {
            tip_O: Point3::new(0.0, 0.0, 0.04),
            axis_O: Vector3::z_axis(),
            hole_side: 0.041,
            depth: 0.03,
            chamfer_width: 0.003,
            chamfer_angle: std::f64::consts::FRAC_PI_4,
            target_depth: 0.01,
            speed: 0.02,
            gap: 0.002,
            max_force: 5.0,
            mu: 0.2,
            lateral_errors: vec![0.0],
            angular_errors: vec![0.0],
        }
    }

    /// The block leaves exactly the hole open: points inside the hole (below the chamfer) and
    /// in the chamfer's opening are in no piece; points in the walls, the chamfer's material
    /// and the floor are in one.
    #[test]
    fn the_hole_is_open_where_it_should_be() {
        let s = setup();
        let pieces = hole_pieces(&s);
        let inside = |q: Point3<f64>| {
            pieces.iter().any(|p| {
                let pts: Vec<Vector3<f64>> = p.iter().map(|q| q.coords).collect();
                let hull = crate::geometry::Polyhedron::from_points(&pts).expect("a convex piece");
                hull.contains(&q.coords)
            })
        };
        let h = 0.5 * s.hole_side;
        // Open: the hole's axis, near the walls below the chamfer, the chamfer's mouth.
        for q in [
            Point3::new(0.0, 0.0, -0.01),
            Point3::new(h - 1e-4, 0.0, -0.02),
            Point3::new(h + 0.0029, 0.0, -1e-5),
            Point3::new(h + 0.001, h + 0.001, -0.001),
        ] {
            assert!(!inside(q), "{q} should be open");
        }
        // Material: inside the wall, the chamfer's solid part, the floor.
        for q in [
            Point3::new(h + 1e-4, 0.0, -0.02),
            Point3::new(h + 0.001, 0.0, -0.0025),
            Point3::new(0.0, 0.0, -0.0305),
            Point3::new(0.0, -h - 0.005, -0.001),
        ] {
            assert!(inside(q), "{q} should be solid");
        }
    }

    /// The chamfer crossing by hand: a 40 mm peg in a 41 mm hole (c = 0.5 mm) with a 4 mm × 45°
    /// chamfer and μ = 0.2, supported at 500 N/m: from 2 mm it touches at 2.5 mm deep, is pushed
    /// 1.5 mm across (0.75 N) and the chamfer resists with 0.75·1.2/0.8 = 1.125 N; within the
    /// clearance nothing; beyond the chamfer on the top. Without friction at 30° from the axis
    /// `F_z = F_x·tan 30°`.
    #[test]
    fn the_chamfer_crossing_is_whitneys() {
        let mut s = setup();
        s.hole_side = 0.041;
        s.chamfer_width = 0.004;
        let c = 1.0 / 500.0;
        let x = chamfer_crossing(&s, 0.02, c, 0.002);
        assert!((x.contact_depth.unwrap() - 0.0025).abs() < 1e-12);
        assert!(
            (x.lateral_force - 0.75).abs() < 1e-12 && (x.insertion_force - 1.125).abs() < 1e-12
        );
        assert_eq!(chamfer_crossing(&s, 0.02, c, -0.0004).contact_depth, None);
        assert!(chamfer_crossing(&s, 0.02, c, 0.0046).lands_on_top);
        s.mu = 0.0;
        s.chamfer_angle = 30f64.to_radians();
        let x = chamfer_crossing(&s, 0.02, c, 0.002);
        assert!((x.insertion_force / x.lateral_force - 30f64.to_radians().tan()).abs() < 1e-12);
        // d₀ = (h + w − e − half)/tan α, here 2.5 mm / tan 30°.
        assert!((x.contact_depth.unwrap() - 0.0025 / 30f64.to_radians().tan()).abs() < 1e-12);
    }

    /// A peg held by a lateral spring k at a point L above the tip and an angular spring k_r
    /// there: at the tip a lateral force sees `1/k + L²/k_r` (the peg turns about the spring's
    /// point); with the springs at the tip, `1/k`; the reference `K` is given about does not
    /// matter.
    #[test]
    fn the_lateral_compliance_at_the_tip() {
        let (k, kr, L) = (300.0, 0.3, 0.06);
        let K = nalgebra::Matrix6::from_diagonal(&nalgebra::Vector6::new(k, k, 5000.0, kr, kr, kr));
        let above = Point3::new(0.0, 0.0, -L);
        let tip = Point3::origin();
        let c = lateral_compliance(&K, &above, &tip, &Vector3::x()).unwrap();
        assert!((c - (1.0 / k + L * L / kr)).abs() < 1e-12 * c, "{c}");
        let at_tip = lateral_compliance(&K, &tip, &tip, &Vector3::x()).unwrap();
        assert!((at_tip - 1.0 / k).abs() < 1e-15);
        let elsewhere = Point3::new(0.1, -0.2, 0.3);
        let moved = crate::stiffness::change_reference(&K, &tip, &elsewhere);
        let again = lateral_compliance(&moved, &elsewhere, &tip, &Vector3::x()).unwrap();
        assert!((again - at_tip).abs() < 1e-12 * at_tip);
        assert!(
            lateral_compliance(&nalgebra::Matrix6::zeros(), &tip, &tip, &Vector3::x()).is_none()
        );
    }

    /// The hole's pose: its mouth `gap` beyond the tip along the insertion direction, offset
    /// along its x by the lateral error, its axis tilted by the angular error.
    #[test]
    fn the_hole_is_placed_from_the_errors() {
        let s = setup();
        let tip = Point3::new(0.1, 0.0, 0.15);
        let a = -Vector3::z();
        let e = InsertionErrors {
            lateral: 1e-3,
            angular: 0.02,
        };
        let X = hole_pose(&tip, &a, &Vector3::new(1.0, 0.2, 0.3), &s, e);
        let x = X.rotation * Vector3::x();
        let mouth = Point3::from(X.translation.vector);
        let offset = (mouth - tip) - a * s.gap;
        assert!(
            (offset.norm() - 1e-3).abs() < 1e-15 && offset.dot(&a).abs() < 1e-15,
            "{offset}"
        );
        // The tilt is about F's y, which is perpendicular to the offset: x leans by θ.
        assert!((offset.normalize().dot(&x) - 0.02f64.cos()).abs() < 1e-12);
        // The sides are parallel to the peg's x, projected across the axis.
        assert!(
            (offset.normalize() - Vector3::new(1.0, 0.2, 0.0).normalize()).norm() < 1e-12,
            "{offset}"
        );
        let axis = X.rotation * Vector3::z();
        assert!((axis.dot(&-a).acos() - 0.02).abs() < 1e-12);
    }

    /// Two-point contact, rigid in rotation: the peg keeps its tilt θ, its tip drifts into a
    /// wall and slides down it, and meets the opposite wall's edge at
    /// `l₂ = d_c + 2(h − b)/tan θ` (the geometry alone: Whitney's l₂ = cD/θ).
    #[test]
    fn two_point_contact_of_a_peg_that_does_not_turn() {
        let mut s = setup();
        s.depth = 0.06;
        let th = 3f64.to_radians();
        // Compliant across (1/500 m/N), rigid in rotation.
        let mut C = nalgebra::Matrix6::zeros();
        for i in 0..3 {
            C[(i, i)] = 1.0 / 500.0;
        }
        let a = nalgebra::Unit::new_normalize(Vector3::new(th.sin(), 0.0, -th.cos()));
        let tip = Point3::new(0.0, 0.0, 0.002);
        let x = two_point_contact(&s, 0.02, &tip, &a, &C).expect("two-point contact");
        let l2 = s.chamfer_depth() + 2.0 * (0.5 * s.hole_side - 0.02) / th.tan();
        assert!((x.depth - l2).abs() < 5e-5, "{} vs {l2}", x.depth);
        assert!((x.tilt - th).abs() < 1e-12);
        assert!(!x.wedging);
        assert_eq!(x.pinned, OnePoint::Tip);
        // Started 0.8 mm the other way, the −x wall's edge meets the peg's side first and
        // holds it; the tip reaches the +x wall at the same l₂ (the peg does not turn, and
        // the edge's overlap, −x₀ − d_c·tan θ − c, stays what it was).
        let start = Point3::new(-0.0008, 0.0, 0.002);
        let y = two_point_contact(&s, 0.02, &start, &a, &C).expect("two-point contact");
        assert_eq!(y.pinned, OnePoint::Edge);
        assert!((y.depth - l2).abs() < 5e-5, "{} vs {l2}", y.depth);
        // Straight in, nothing touches.
        let down = -Vector3::z_axis();
        assert_eq!(two_point_contact(&s, 0.02, &tip, &down, &C), None);
    }

    /// Two-point contact of a peg supported at L from its tip (springs k, k_r there), pushed
    /// sideways by a lateral error beyond the clearance. By an independent path (the wall's
    /// wrench moved to the support, `K⁻¹` there, the tip's motion from the support's): the
    /// wall force N displaces the tip by the overlap and turns the peg by φ = N·δθ₁.
    /// - Supported above the tip (inside the peg, the usual grasp): the peg leans onto the
    ///   wall it is pushed from (φ < 0), and never meets the opposite one.
    /// - Supported below it (a remote centre beyond the tip): it leans away, and meets the
    ///   opposite wall's edge at `l₂ = d_c + 2c/tan φ`.
    #[test]
    fn two_point_contact_of_a_peg_supported_away_from_its_tip() {
        let mut s = setup();
        s.depth = 0.2;
        let (k, kr, b, e) = (300.0, 0.3, 0.02, 0.0015);
        let c = 0.5 * s.hole_side - b;
        let tip = Point3::origin();
        let start = Point3::new(e, 0.0, 0.002);
        let down = -Vector3::z_axis();
        for L in [0.06, -0.06] {
            let K =
                nalgebra::Matrix6::from_diagonal(&nalgebra::Vector6::new(k, k, 5000.0, kr, kr, kr));
            let support = Point3::new(0.0, 0.0, L);
            let K_tip = crate::stiffness::change_reference(&K, &support, &tip);
            let C = K_tip.try_inverse().expect("invertible");
            let x = two_point_contact(&s, b, &start, &down, &C);
            // Independently: the unit wall wrench at the tip's +x edge, moved to the support.
            let f = Vector3::new(-1.0, 0.0, s.mu);
            let r = tip - support;
            let m = Vector3::new(b, 0.0, 0.0).cross(&f) + r.cross(&f);
            let w = nalgebra::Vector6::new(f.x, f.y, f.z, m.x, m.y, m.z);
            let d = K.try_inverse().expect("invertible") * w;
            let turn = Vector3::new(d[3], d[4], d[5]);
            let tip_move = Vector3::new(d[0], d[1], d[2]) + turn.cross(&r);
            let N = (e - c) / -tip_move.x;
            // Leaning away from the +x wall: the axis' top towards −x, a turn about −y.
            let phi = -(N * turn.y);
            if L > 0.0 {
                assert!(phi < 0.0, "supported above, it leans onto the wall: {phi}");
                assert_eq!(x, None);
            } else {
                let x = x.expect("two-point contact");
                let l2 = s.chamfer_depth() + 2.0 * c / phi.tan();
                assert!(phi > 0.0, "{phi}");
                assert!(
                    (x.wall_force - N).abs() < 1e-9 * N,
                    "{} vs {N}",
                    x.wall_force
                );
                assert!((x.depth - l2).abs() < 5e-5, "{} vs {l2}", x.depth);
                assert!((x.tilt - phi).abs() < 1e-9, "{} vs {phi}", x.tilt);
            }
        }
    }

    /// The two-point phase without friction and with a compliance decoupled at the tip
    /// (`c_x` across, `c_r` in rotation): by hand, the tip's wall force only moves the tip
    /// (its line passes through it), the edge's force at height z₂ also turns the peg by
    /// `N₂·z₂·c_r`, so `N₂ = −Δφ/(s·z₂·c_r)` and `N₁ = N₂ − Δx/(s·c_x)`, Δx and Δφ what the two
    /// walls impose on the free pose (`tan φ = 2s·c/z₂`, `x = s·c`). No friction: no force
    /// against the insertion.
    #[test]
    fn two_point_forces_by_hand() {
        let mut s = setup();
        s.mu = 0.0;
        s.depth = 0.06;
        let (cx, cr, b) = (1.0 / 400.0, 1.0 / 0.5, 0.02);
        let mut C = nalgebra::Matrix6::zeros();
        for i in 0..3 {
            C[(i, i)] = cx;
            C[(i + 3, i + 3)] = cr;
        }
        let th = 3f64.to_radians();
        let a = nalgebra::Unit::new_normalize(Vector3::new(th.sin(), 0.0, -th.cos()));
        let tip = Point3::new(0.0, 0.0, 0.002);
        let contact = TwoPointContact {
            depth: 0.02,
            tilt: th,
            wall_force: 0.0,
            pinned: OnePoint::Tip,
            side: 1.0,
            wedging: false,
        };
        let l = 0.03;
        let f = two_point_forces(&s, b, &tip, &a, &C, &contact, l).expect("in two-point contact");
        let c = 0.5 * s.hole_side - b;
        let z2 = l - s.chamfer_depth();
        let along = th.cos();
        let x_free = tip.x + th.sin() * (l + tip.z) / along;
        let (dx, dphi) = (c - x_free, (2.0 * c / z2).atan() - th);
        let n2 = -dphi / (z2 * cr);
        let n1 = n2 - dx / cx;
        assert!(
            (f.second - n2).abs() < 1e-9 * n2.abs().max(1.0),
            "{f:?} vs {n2}"
        );
        assert!(
            (f.first - n1).abs() < 1e-9 * n1.abs().max(1.0),
            "{f:?} vs {n1}"
        );
        assert_eq!(f.insertion_force, 0.0);
        // Above the wall's edge there is no two-point phase.
        assert_eq!(two_point_forces(&s, b, &tip, &a, &C, &contact, 0.002), None);
    }
}
