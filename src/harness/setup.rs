//! Synthesis side of a run: object geometry, contacts, equilibrium forces, springs, and the
//! hand's postures and joint-space stiffness that realize them (thesis Eq. 3.14 with the
//! Cutkosky–Kao correction). No simulator here.

use super::{InfeasibleGrasp, RunError};
use crate::contact::{ContactModel, PointContact};
use crate::equilibrium::{self, EquilibriumForces, EquilibriumOptions, InternalForce};
use crate::geometry::{Polyhedron, primitives};
use crate::hand::{Finger, HandModel};
use crate::scenario::{Grasp, Realization, Scenario, Shape, SpringSynthesis};
use crate::screw::Wrench;
use crate::stiffness::{ContactStiffness, SpringSet};
use nalgebra::{Matrix3, Matrix6, Point3, Vector3};

/// The object as built from the scenario.
#[derive(Debug, Clone)]
pub struct Object {
    /// Shape name for reports.
    pub name: String,
    /// Convex geometry in O (for a non-convex object, its convex hull: rendering, size).
    pub poly: Polyhedron,
    /// Size L (circumscribed-sphere diameter), m.
    pub size: f64,
    /// Grasp faces of cavities (the ring's hole), whose material normal is the opposite of the
    /// face's own: `(name, face)`.
    pub cavity_faces: Vec<(String, crate::geometry::Face)>,
    /// Convex pieces whose union is the object (empty: `poly` itself), in O.
    pub pieces: Vec<Vec<Point3<f64>>>,
    /// Volume, m³.
    pub volume: f64,
    /// Centre of mass, in O.
    pub com: Point3<f64>,
    /// Inertia per unit density about the centre of mass, m⁵.
    pub unit_inertia: Matrix3<f64>,
}

impl Object {
    fn convex(name: &str, poly: Polyhedron) -> Self {
        let mp = poly.mass_properties();
        Self {
            name: name.into(),
            size: poly.size(),
            cavity_faces: Vec::new(),
            pieces: Vec::new(),
            volume: mp.volume,
            com: Point3::from(mp.centroid),
            unit_inertia: mp.unit_inertia,
            poly,
        }
    }

    /// A named grasp face and whether its material normal is the opposite of the face's own
    /// (cavity faces). The ring's outer faces are also reachable as `outer{i}`.
    pub fn face(&self, name: &str) -> Option<(&crate::geometry::Face, bool)> {
        if let Some(i) = self.poly.face_by_name(name) {
            return self.poly.face(i).map(|f| (f, false));
        }
        if let Some(rest) = name.strip_prefix("outer") {
            return self
                .poly
                .face_by_name(&format!("side{rest}"))
                .and_then(|i| self.poly.face(i))
                .map(|f| (f, false));
        }
        self.cavity_faces
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, f)| (f, true))
    }

    /// All grasp face names.
    pub fn face_names(&self) -> Vec<String> {
        self.poly
            .faces()
            .iter()
            .filter_map(|f| f.name().map(str::to_string))
            .chain(self.cavity_faces.iter().map(|(n, _)| n.clone()))
            .collect()
    }
}

/// Names the faces of a hull built from points by their outward normals' nearest direction and
/// area ([`crate::geometry::readable_face_names`]: `+x` … `-z` for a face whose normal is a
/// coordinate axis, `+x-y`, `+x-y.2`, `-x+y+z` … for the others), independent of hull order.
fn named_faces(poly: Polyhedron) -> Result<Polyhedron, RunError> {
    let names = crate::geometry::readable_face_names(&poly);
    let loops = poly.faces().iter().map(|f| f.vertices().to_vec()).collect();
    Polyhedron::from_faces(poly.vertices().to_vec(), loops, Some(names)).map_err(RunError::Geometry)
}

/// The triangular ring of Fig. 3.6: three convex trapezoidal prisms, its outer prism as the
/// hull (faces `side{i}` = `outer{i}`), and its hole's faces `inner{i}` (parallel to outer i).
fn ring(outer: f64, inner: f64, height: f64) -> Result<Object, RunError> {
    let g = RunError::Geometry;
    let shape = primitives::triangular_ring(outer, inner).map_err(g)?;
    let hull = primitives::triangular_ring_prism(outer, height).map_err(g)?;
    let hole_prism = primitives::prism(&shape.holes()[0], height).map_err(g)?;
    let edges = shape.boundary_edges();
    let h = height / 2.0;
    let mut pieces = Vec::new();
    for i in 0..3 {
        let (o, n) = (&edges[i], &edges[3 + i]);
        let mut pts = Vec::new();
        for q in [o.p_OA, o.p_OB, n.p_OA, n.p_OB] {
            pts.push(Point3::new(q.x, q.y, -h));
            pts.push(Point3::new(q.x, q.y, h));
        }
        pieces.push(pts);
    }
    let mo = hull.mass_properties();
    let mi = hole_prism.mass_properties();
    // Hole face k lies over hole edge k; name it after the parallel outer face.
    let mut cavity_faces = Vec::new();
    for f in hole_prism.faces() {
        let Some(name) = f.name() else { continue };
        if !name.starts_with("side") {
            continue;
        }
        let n = f.normal();
        let outer_i = (0..3)
            .max_by(|&a, &b| {
                let na = hull
                    .face(hull.face_by_name(&format!("side{a}")).unwrap_or(0))
                    .map_or(0.0, |x| x.normal().dot(&n));
                let nb = hull
                    .face(hull.face_by_name(&format!("side{b}")).unwrap_or(0))
                    .map_or(0.0, |x| x.normal().dot(&n));
                na.total_cmp(&nb)
            })
            .unwrap_or(0);
        cavity_faces.push((format!("inner{outer_i}"), f.clone()));
    }
    Ok(Object {
        name: "triangular_ring".into(),
        size: hull.size(),
        cavity_faces,
        pieces,
        volume: mo.volume - mi.volume,
        com: Point3::origin(),
        unit_inertia: mo.unit_inertia - mi.unit_inertia,
        poly: hull,
    })
}

/// Builds the object's polyhedron.
pub fn build_object(shape: &Shape) -> Result<Object, RunError> {
    let g = RunError::Geometry;
    if let Shape::TriangularRing {
        outer_edge,
        inner_edge,
        height,
    } = shape
    {
        return ring(*outer_edge, *inner_edge, *height);
    }
    let (name, poly) = match shape {
        Shape::Box { size } => (
            "box",
            primitives::cuboid(size.x, size.y, size.z).map_err(g)?,
        ),
        Shape::Cube { side } => ("cube", primitives::cuboid(*side, *side, *side).map_err(g)?),
        Shape::SquarePeg { side, length } => (
            "square_peg",
            primitives::square_peg(*side, *length).map_err(g)?,
        ),
        Shape::Prism {
            sides,
            circumradius,
            height,
        } => (
            "prism",
            primitives::regular_prism(*sides, *circumradius, *height).map_err(g)?,
        ),
        Shape::Tetrahedron { edge } => (
            "tetrahedron",
            primitives::regular_tetrahedron(*edge).map_err(g)?,
        ),
        Shape::TriangularPrism { edge, height } => (
            "triangular_prism",
            primitives::triangular_prism(*edge, *height).map_err(g)?,
        ),
        Shape::TriangularRing { .. } => unreachable!("handled above"),
        Shape::Points { points } => {
            let pts: Vec<Vector3<f64>> = points.iter().map(|p| p.coords).collect();
            (
                "points",
                named_faces(Polyhedron::from_points(&pts).map_err(g)?)?,
            )
        }
    };
    Ok(Object::convex(name, poly))
}

/// One planned finger placement.
#[derive(Debug, Clone)]
pub struct PlannedFinger {
    /// Finger index.
    pub index: usize,
    /// Face name and index.
    pub face: (String, usize),
    /// The contact in O.
    pub contact: PointContact,
    /// Cartesian stiffness of the fingertip material point at the contact, in O axes, N/m.
    pub K_F_O: Matrix3<f64>,
    /// Planned contact force on the object, in O, N.
    pub F_O: Vector3<f64>,
    /// Posture touching the face at the grasp point (sphere tangent), rad.
    pub theta_touch: Vector3<f64>,
    /// Approach posture, backed off along the normal, rad.
    pub theta_approach: Vector3<f64>,
    /// The contact point in the distal link frame D, m.
    pub p_D: Vector3<f64>,
    /// Joint stiffness, N·m/rad.
    pub K_theta: Matrix3<f64>,
    /// Joint set-point, rad.
    pub theta_d: Vector3<f64>,
    /// Joint damping, N·m·s/rad: the modal (double-diagonalization) damping of
    /// [`super::damping::modal_damping`] for `K_theta` and the finger's mass matrix at `theta_touch` loaded at
    /// the contact point by its share `m/n` of the object's mass.
    pub damping: Matrix3<f64>,
    /// The finger's joint-space mass matrix at `theta_touch`, kg·m² (for the damper's
    /// discrete-time filter, see `run::Execution`).
    pub mass: Matrix3<f64>,
    /// A soft contact's torsional stiffness about the normal, N·m/rad: its angular springs'
    /// (thesis §2.4.4), realized by the contact patch (`sim::TorsionSpring`); 0 for a hard
    /// finger.
    pub k_torsion: f64,
}

impl PlannedFinger {
    /// This finger in the full model at its planned equilibrium (the touch posture, its law and
    /// torsional pad), with the series contact stiffness `k_contact` (N/m; `f64::INFINITY`
    /// rigid) and sticking (friction) or sliding.
    pub fn model_finger(
        &self,
        hand: &HandModel,
        k_contact: f64,
        sticking: bool,
    ) -> super::model::ModelFinger {
        super::model::ModelFinger {
            finger: hand.fingers[self.index].clone(),
            theta0: self.theta_touch,
            K_theta: self.K_theta,
            theta_d: self.theta_d,
            n_O: self.contact.n.into_inner(),
            k_contact,
            sticking,
            k_torsion: self.k_torsion,
        }
    }
}

/// A finger the grasp does not use (thesis §3.3.2: two fingers), held by its stiffness law at
/// a posture clear of the object (`park_finger`).
#[derive(Debug, Clone)]
pub struct ParkedFinger {
    /// Finger index.
    pub index: usize,
    /// The parked posture, rad.
    pub theta: Vector3<f64>,
    /// Joint stiffness holding it there, N·m/rad: `(2π·PARK_FREQUENCY_HZ)²·M(θ)`.
    pub K_theta: Matrix3<f64>,
    /// Modal joint damping for `K_theta` and `mass`, N·m·s/rad.
    pub damping: Matrix3<f64>,
    /// The finger's joint-space mass matrix at `theta`, kg·m².
    pub mass: Matrix3<f64>,
    /// The parked finger's least distance to the object at the planned pose, m.
    pub clearance_m: f64,
}

/// The natural frequency of a parked finger's stiffness law, Hz: well below any servo rate
/// (ω·T ≤ 0.63 at 50 Hz), well above anything that disturbs a finger in free space.
pub const PARK_FREQUENCY_HZ: f64 = 5.0;

/// The least clearance between a parked finger and the object, as a fraction of the object's
/// size (with [`PARK_CLEARANCE_MIN_M`] as a floor): the stability releases move the object by
/// at most a tenth of its size.
pub const PARK_CLEARANCE_SIZES: f64 = 0.25;

/// The floor of a parked finger's clearance, m.
pub const PARK_CLEARANCE_MIN_M: f64 = 5e-3;

/// A planned grasp.
#[derive(Debug, Clone)]
pub struct PlannedGrasp {
    /// Label.
    pub label: String,
    /// Contacts in finger order.
    pub contacts: Vec<PointContact>,
    /// Equilibrium forces.
    pub forces: EquilibriumForces,
    /// The virtual springs (thesis model).
    pub springs: SpringSet,
    /// Per grasping finger, in contact order (`index` is the hand's finger).
    pub fingers: Vec<PlannedFinger>,
    /// The hand's other fingers, parked clear of the object.
    pub parked: Vec<ParkedFinger>,
    /// Reference point for K, in O.
    pub reference_O: Point3<f64>,
    /// The desired-stiffness fit behind the springs, when they were synthesized.
    pub desired_fit: Option<crate::report::DesiredFitReport>,
    /// The stiffness the user asked for, about `reference_O` in O axes: the springs' `K`
    /// (Nguyen's model) for `PerContact`, the desired `K` for `ComplianceCenter`.
    pub target_K: Matrix6<f64>,
    /// What the hand-aware realization did, or (`control.realization: Nguyen`) how far the
    /// thesis mapping is from the target; `Err(why)` when the full model at the plan could not
    /// be built or linearized (a singular finger): the thesis mapping is then used as planned.
    pub realization: Result<super::realization::Realized, String>,
}

impl PlannedGrasp {
    /// The grasping finger that is the hand's finger `index`, if it grasps.
    pub fn grasping(&self, index: usize) -> Option<&PlannedFinger> {
        self.fingers.iter().find(|pf| pf.index == index)
    }

    /// The hand's finger `index`'s `(approach, touch)` postures: a parked finger's posture
    /// for both. `None` for a finger that is in neither list.
    pub fn postures(&self, index: usize) -> Option<(Vector3<f64>, Vector3<f64>)> {
        if let Some(pf) = self.grasping(index) {
            return Some((pf.theta_approach, pf.theta_touch));
        }
        let p = self.parked.iter().find(|p| p.index == index)?;
        Some((p.theta, p.theta))
    }

    /// The stiffness law of the hand's finger `index`: a grasping finger's planned law, or a
    /// parked finger's hold at its posture. `None` for a finger that is in neither list.
    pub fn law(&self, index: usize) -> Option<crate::hand::FingerLaw> {
        if let Some(pf) = self.grasping(index) {
            return Some(crate::hand::FingerLaw {
                K_theta: pf.K_theta,
                theta_touch: pf.theta_touch,
                theta_d: pf.theta_d,
                damping: pf.damping,
                mass: pf.mass,
            });
        }
        let p = self.parked.iter().find(|p| p.index == index)?;
        Some(crate::hand::FingerLaw {
            K_theta: p.K_theta,
            theta_touch: p.theta,
            theta_d: p.theta,
            damping: p.damping,
            mass: p.mass,
        })
    }
}

/// Relative tangential stiffness given to a frictionless finger so that its controller holds
/// it in place along the face (it transmits nothing to the object: the contact is frictionless).
pub const FRICTIONLESS_TANGENT_FRACTION: f64 = 0.3;

/// Plans one grasp: contacts, forces, springs, postures, joint stiffness.
pub fn plan_grasp(
    scn: &Scenario,
    gi: usize,
    object: &Object,
    hand: &HandModel,
) -> Result<PlannedGrasp, RunError> {
    let grasp: &Grasp = &scn.grasps[gi];
    let (contacts, faces) = place_contacts(scn, gi, object)?;
    let forces = equilibrium_forces(scn, grasp, object, &contacts)?;
    let (springs, reference_O, desired_fit) =
        plan_springs(scn, gi, object, hand, &contacts, &forces)?;
    let target_K = match &grasp.springs {
        SpringSynthesis::ComplianceCenter(cc) => crate::stiffness::change_reference(
            &super::synthesis::desired_matrix(cc, scn.control.stiffness_scale),
            &cc.center_O,
            &reference_O,
        ),
        SpringSynthesis::PerContact { .. } => springs.stiffness(&reference_O)?.k,
    };
    // Hand postures and joint stiffness.
    let mut fingers = Vec::new();
    for (i, c) in contacts.iter().enumerate() {
        fingers.push(plan_finger(
            scn, gi, hand, &contacts, &faces, &forces, &springs, i, c,
        )?);
    }
    if scn.sim.finger_links_collide {
        check_finger_clearance(scn, gi, object, hand, &fingers)?;
    }
    check_torsion(scn, gi, object, &fingers)?;
    let parked = (0..hand.fingers.len())
        .filter(|i| !grasp.fingers.contains(i))
        .map(|i| park_finger(scn, gi, object, hand, &fingers, i))
        .collect::<Result<Vec<_>, _>>()?;
    let target = super::realization::Target {
        K: &target_K,
        reference_O,
        size: object.size,
        axes: if scn.planar {
            &crate::harness::PLANAR_AXES
        } else {
            &crate::harness::SPATIAL_AXES
        },
        center_O: match &grasp.springs {
            SpringSynthesis::ComplianceCenter(cc) => Some(cc.center_O),
            SpringSynthesis::PerContact { .. } => None,
        },
    };
    let realization = realize(scn, hand, &mut fingers, &target).map_err(|e| e.to_string());
    Ok(PlannedGrasp {
        label: grasp.label.clone(),
        contacts,
        forces,
        springs,
        fingers,
        parked,
        reference_O,
        desired_fit,
        target_K,
        realization,
    })
}

/// The hand-aware realization of `target_K` (`super::realization`): the full model of the hand
/// at the planned equilibrium (rigid contacts: the simulator's contact compliance is not known
/// before it runs, and is ≥ 1000× the springs), compensated when `control.realization` says
/// so. When the compensation is applied, each finger's joint stiffness, set point (the same
/// planned force) and damping are replaced.
fn realize(
    scn: &Scenario,
    hand: &HandModel,
    fingers: &mut [PlannedFinger],
    target: &super::realization::Target<'_>,
) -> Result<super::realization::Realized, RunError> {
    use super::model::FullModel;
    use super::realization::{RealizationStatus, compensate};
    let sticking = !matches!(scn.contact, ContactModel::Frictionless);
    let model_fingers = fingers
        .iter()
        .map(|pf| pf.model_finger(hand, f64::INFINITY, sticking))
        .collect();
    let model = FullModel::new(model_fingers, scn.X_HO, target.reference_O)?;
    let J: Vec<Matrix3<f64>> = fingers
        .iter()
        .map(|pf| hand.fingers[pf.index].jacobian_point(&pf.theta_touch, &pf.p_D))
        .collect();
    let start: Vec<Matrix3<f64>> = fingers.iter().map(|pf| pf.K_theta).collect();
    let apply = scn.control.realization == Realization::Compensated;
    let passive = hand.tendons.passive_stiffness_all();
    let realized = compensate(&model, &start, &J, target, &passive, apply)
        .ok_or(RunError::SingularJointStiffness { finger: 0 })?;
    if realized.status == RealizationStatus::ThesisMapping {
        return Ok(realized);
    }
    let n = fingers.len() as f64;
    for (i, pf) in fingers.iter_mut().enumerate() {
        let K_theta = realized.K_theta[i];
        let F_H = scn.X_HO.rotation * pf.F_O;
        pf.K_theta = K_theta;
        pf.theta_d = pf.theta_touch
            + K_theta
                .try_inverse()
                .ok_or(RunError::SingularJointStiffness { finger: pf.index })?
                * (J[i].transpose() * F_H);
        let loaded = pf.mass + J[i].transpose() * J[i] * (scn.mass / n);
        pf.damping = super::damping::modal_damping(&loaded, &K_theta, scn.control.damping_ratio)
            .ok_or(RunError::MassMatrixNotPositiveDefinite { finger: pf.index })?;
    }
    Ok(realized)
}

/// Each contact's `(face name, point index)`.
type ContactFaces = Vec<(String, usize)>;

/// The contacts of grasp `gi` on its named faces, in finger order, with each one's
/// `(face name, point index)`. Errors name the point's field.
fn place_contacts(
    scn: &Scenario,
    gi: usize,
    object: &Object,
) -> Result<(Vec<PointContact>, ContactFaces), RunError> {
    let grasp: &Grasp = &scn.grasps[gi];
    let field = |j: usize, f: &str| format!("grasps[{gi}].points[{j}].{f}");
    // Contacts on named faces.
    let mut contacts = Vec::new();
    let mut faces = Vec::new();
    let crate::scenario::GraspPoints::Placed(points) = &grasp.points else {
        return Err(RunError::Input {
            field: format!("grasps[{gi}].points"),
            message: "an `Auto` grasp is planned after the grasp search resolves its points".into(),
        });
    };
    for (j, point) in points.iter().enumerate() {
        let (face, uv) = (&point.face, point.uv);
        let (f, flipped) = object.face(face).ok_or_else(|| RunError::Input {
            field: field(j, "face"),
            message: format!(
                "no face `{}` on the {}; faces: {}",
                crate::check::shorten(face),
                object.name,
                object.face_names().join(", ")
            ),
        })?;
        let q = match point.at_O {
            Some(a) => f.frame().to_2d(&a.coords),
            None => nalgebra::Vector2::new(uv[0], uv[1]),
        };
        let margin = f.polygon().boundary_distance(&q);
        if !f.polygon().contains(&q) {
            return Err(match point.at_O {
                Some(a) => RunError::Input {
                    field: field(j, "at_O"),
                    message: format!(
                        "point {:?} (projected on the face's plane: uv {:?}) is outside face `{face}` (by {:.2e} m)",
                        [a.x, a.y, a.z],
                        [q.x, q.y],
                        margin.abs()
                    ),
                },
                None => RunError::Input {
                    field: field(j, "uv"),
                    message: format!(
                        "point {uv:?} is outside face `{face}` (by {:.2e} m)",
                        margin.abs()
                    ),
                },
            });
        }
        let p = f.frame().to_3d(&q);
        let n = if flipped { -f.normal() } else { f.normal() };
        let c =
            PointContact::new(Point3::from(p), n, scn.contact).map_err(|e| RunError::Input {
                field: "contact".into(),
                message: e.to_string(),
            })?;
        contacts.push(c);
        faces.push((face.clone(), j));
    }
    Ok((contacts, faces))
}

/// Equilibrium contact forces of the grasp with its internal force and the object's weight
/// (thesis §2.4): `Err(RunError::Infeasible)` with the Farkas certificate when the cones
/// cannot balance the weight.
fn equilibrium_forces(
    scn: &Scenario,
    grasp: &Grasp,
    object: &Object,
    contacts: &[PointContact],
) -> Result<EquilibriumForces, RunError> {
    // Equilibrium forces with the internal force; gravity on the object if any.
    let g_W = scn.sim.gravity;
    let X_WO = scn.X_WH * scn.X_HO;
    let com = object.com;
    let weight_O = Wrench::from_force_at(X_WO.rotation.inverse() * (g_W * scn.mass), &com);
    let opts = EquilibriumOptions {
        internal: InternalForce::TotalNormal(grasp.internal_force),
        external: weight_O,
        // Every finger presses: at least half its share of the squeeze (otherwise the
        // min–max friction optimum may leave a finger unloaded, and it would lose contact).
        min_normal: grasp.internal_force / (2.0 * contacts.len() as f64),
        ..Default::default()
    };
    let verdict = equilibrium::solve(contacts, &opts).map_err(RunError::Equilibrium)?;
    let forces = match verdict {
        equilibrium::EquilibriumVerdict::Infeasible(certificate) => {
            return Err(RunError::Infeasible(InfeasibleGrasp::NoEquilibrium {
                label: grasp.label.clone(),
                internal_force: grasp.internal_force,
                certificate,
            }));
        }
        equilibrium::EquilibriumVerdict::Feasible(forces) => forces,
    };
    if forces.worst_ratio > 1.0 + 1e-9 {
        return Err(RunError::Infeasible(InfeasibleGrasp::OutsideFrictionCone {
            label: grasp.label.clone(),
            worst_ratio: forces.worst_ratio,
        }));
    }
    Ok(forces)
}

/// The grasp's virtual springs (thesis §3.3), the reference point of K in O, and the
/// desired-stiffness fit behind the springs when they were synthesized.
fn plan_springs(
    scn: &Scenario,
    gi: usize,
    object: &Object,
    hand: &HandModel,
    contacts: &[PointContact],
    forces: &EquilibriumForces,
) -> Result<
    (
        SpringSet,
        Point3<f64>,
        Option<crate::report::DesiredFitReport>,
    ),
    RunError,
> {
    let grasp: &Grasp = &scn.grasps[gi];
    let com = object.com;
    // Springs.
    let reference_O = match scn.protocols.stiffness.as_ref().and_then(|s| s.reference_O) {
        Some(r) => r,
        None => match &grasp.springs {
            SpringSynthesis::ComplianceCenter(cc) => cc.center_O,
            _ => com,
        },
    };
    let mut desired_fit = None;
    let stiff: Vec<ContactStiffness> = match &grasp.springs {
        SpringSynthesis::PerContact {
            k_normal,
            k_tangent,
            k_torsion,
        } => contacts
            .iter()
            .map(|_| ContactStiffness {
                normal: *k_normal * scn.control.stiffness_scale,
                tangential: [*k_tangent * scn.control.stiffness_scale; 2],
                torsional: k_torsion.unwrap_or(0.0) * scn.control.stiffness_scale,
                frame: None,
            })
            .collect(),
        SpringSynthesis::ComplianceCenter(cc) => {
            let (stiff, fit) = super::synthesis::compliance_center_springs(
                cc,
                scn.control.stiffness_scale,
                gi,
                contacts,
                forces,
                &reference_O,
                object.size,
                tendon_limits(scn, gi, hand, contacts, forces).as_deref(),
            )?;
            desired_fit = Some(fit);
            stiff
        }
    };
    let springs = SpringSet::from_contacts(contacts, &forces.contacts, &stiff)?;
    Ok((springs, reference_O, desired_fit))
}

/// Each finger's joint stiffness as a function of its fingertip stiffness `S` (in O axes) at
/// its touch posture, `K_θ = (R_HOᵀJ)ᵀ·S·(R_HOᵀJ) − ∂(Jᵀf)/∂θ` (Eq. 3.14 with the Cutkosky–Kao
/// term when `control.geometric_correction`), bounded above by the tendons' passive stiffness
/// (thesis §3.4.2). `None` when a finger does not reach its contact (planning then says so).
fn tendon_limits(
    scn: &Scenario,
    gi: usize,
    hand: &HandModel,
    contacts: &[PointContact],
    forces: &EquilibriumForces,
) -> Option<Vec<crate::stiffness::JointLimits>> {
    let R_HO = scn.X_HO.rotation.to_rotation_matrix();
    let passive = hand.tendons.passive_stiffness_all();
    contacts
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let finger = hand.fingers.get(*scn.grasps[gi].fingers.get(i)?)?;
            let p_H = (scn.X_HO * c.p).coords;
            let n_H = R_HO * c.n.into_inner();
            let touch = finger.ik_tangent(&p_H, &n_H, 0.0).ok()?;
            let J = finger.jacobian_point(&touch.theta, &touch.p_D_contact);
            let F_H = R_HO * forces.contacts[i].force_O;
            let H = if scn.control.geometric_correction {
                finger.jt_f_derivative(&touch.theta, &touch.p_D_contact, &F_H)
            } else {
                Matrix3::zeros()
            };
            Some(crate::stiffness::JointLimits {
                J: R_HO.matrix().transpose() * J,
                offset: -(H + H.transpose()) * 0.5,
                lower: None,
                upper: Some(passive),
            })
        })
        .collect()
}

/// Finger `i`'s plan for contact `c`: the Cartesian stiffness of its springs, the touch and
/// approach postures (inverse kinematics), the joint stiffness `Jᵀ K_F J − H` (thesis Eq. 3.14
/// with the Cutkosky–Kao correction `H`), the set-point that produces the planned force, and
/// the modal damping.
#[allow(clippy::too_many_arguments)]
fn plan_finger(
    scn: &Scenario,
    gi: usize,
    hand: &HandModel,
    contacts: &[PointContact],
    faces: &[(String, usize)],
    forces: &EquilibriumForces,
    springs: &SpringSet,
    i: usize,
    c: &PointContact,
) -> Result<PlannedFinger, RunError> {
    let grasp: &Grasp = &scn.grasps[gi];
    let R_HO = scn.X_HO.rotation;
    let fi = grasp.fingers[i];
    let finger: &Finger = hand.finger(fi).map_err(|e| RunError::Input {
        field: format!("grasps[{gi}].fingers"),
        message: format!(
            "{} points for a hand with {} fingers (one point per finger, in finger order): {e}",
            contacts.len(),
            hand.fingers.len()
        ),
    })?;
    let mut K_F_O = Matrix3::zeros();
    for s in springs.linear.iter().filter(|s| s.contact == Some(i)) {
        K_F_O += s.k_hat.into_inner() * s.k_hat.transpose() * s.stiffness;
    }
    if matches!(c.model, ContactModel::Frictionless) {
        let n = c.n.into_inner();
        let kn = (n.transpose() * K_F_O * n)[0];
        K_F_O += (Matrix3::identity() - n * n.transpose()) * (FRICTIONLESS_TANGENT_FRACTION * kn);
    }
    let F_O = forces.contacts[i].force_O;
    let p_H = (scn.X_HO * c.p).coords;
    let n_H = R_HO * c.n.into_inner();
    let touch = finger
        .ik_tangent(&p_H, &n_H, 0.0)
        .map_err(|e| RunError::Input {
            field: format!("grasps[{gi}].points[{i}]"),
            message: format!(
                "finger {fi} cannot touch the object at {:?} on face `{}` (in H: {:?}): {e}; move the object (object.pose) or the point, or change the finger order",
                [c.p.x, c.p.y, c.p.z],
                faces[i].0,
                [p_H.x, p_H.y, p_H.z]
            ),
        })?;
    let approach = finger
        .ik_tangent(&p_H, &n_H, grasp.approach_backoff)
        .map_err(|e| RunError::Input {
            field: format!("grasps[{gi}].approach_backoff"),
            message: format!(
                "finger {fi} reaches its contact on face `{}` but not the approach posture {} m back along the normal: {e}",
                faces[i].0, grasp.approach_backoff
            ),
        })?;
    let J = finger.jacobian_point(&touch.theta, &touch.p_D_contact);
    let F_H = R_HO * F_O;
    let K_F_H = R_HO.to_rotation_matrix() * K_F_O * R_HO.to_rotation_matrix().transpose();
    let H = if scn.control.geometric_correction {
        finger.jt_f_derivative(&touch.theta, &touch.p_D_contact, &F_H)
    } else {
        Matrix3::zeros()
    };
    let K_theta = J.transpose() * K_F_H * J - H;
    let K_theta = (K_theta + K_theta.transpose()) * 0.5;
    let theta_d = touch.theta
        + K_theta
            .try_inverse()
            .ok_or(RunError::SingularJointStiffness { finger: fi })?
            * (J.transpose() * F_H);
    // Damping: modal for the finger carrying its share of the object's mass at the contact,
    // so the grasped object's modes are damped too.
    let mass = finger.mass_matrix(&touch.theta);
    let loaded = mass + J.transpose() * J * (scn.mass / contacts.len() as f64);
    let damping = super::damping::modal_damping(&loaded, &K_theta, scn.control.damping_ratio)
        .ok_or(RunError::MassMatrixNotPositiveDefinite { finger: fi })?;
    Ok(PlannedFinger {
        index: fi,
        face: faces[i].clone(),
        contact: *c,
        K_F_O,
        F_O,
        theta_touch: touch.theta,
        theta_approach: approach.theta,
        p_D: touch.p_D_contact,
        K_theta,
        theta_d,
        damping,
        mass,
        k_torsion: springs
            .angular
            .iter()
            .filter(|s| s.contact == Some(i))
            .map(|s| s.stiffness)
            .sum(),
    })
}

/// Penetration of a finger link into the object beyond which a planned motion is rejected, m.
pub const LINK_PENETRATION_TOL: f64 = 1e-4;

/// Checks that no finger link other than the fingertip sphere enters the object on the way from
/// the approach posture to the touch posture (joint-space straight line, 9 samples): otherwise
/// the link, not the fingertip, would push the object. The error names the finger, its face,
/// the link and the depth, and suggests a finger order that is clear, when one exists.
fn check_finger_clearance(
    scn: &Scenario,
    gi: usize,
    object: &Object,
    hand: &HandModel,
    fingers: &[PlannedFinger],
) -> Result<(), RunError> {
    let worst = worst_penetration(scn, object, hand, fingers)?;
    let Some((finger, link, depth, s)) = worst else {
        return Ok(());
    };
    let pf = &fingers[finger];
    let mut message = format!(
        "finger {} at face `{}`: its link `{}` would be {:.1} mm inside the object {} (only the fingertip may touch)",
        pf.index,
        pf.face.0,
        hand.links[link].name,
        depth * 1e3,
        if s >= 1.0 {
            "at the touch posture".to_string()
        } else {
            format!("{:.0}% of the way from the approach posture", s * 100.0)
        }
    );
    // Suggest an order of the same points that is clear, if one is.
    let points = scn.grasps[gi].points.placed();
    let n = points.len();
    if n <= 4 {
        let mut order: Vec<usize> = (0..n).collect();
        let mut found = None;
        permutations(&mut order, 0, &mut |perm| {
            if found.is_some() || perm.iter().enumerate().all(|(i, j)| i == *j) {
                return;
            }
            let mut alt = scn.clone();
            alt.grasps[gi].points = crate::scenario::GraspPoints::Placed(
                perm.iter().map(|&j| points[j].clone()).collect(),
            );
            let mut alt_scn = alt;
            alt_scn.sim.finger_links_collide = false;
            if let Ok(plan) = plan_grasp(&alt_scn, gi, object, hand)
                && let Ok(None) = worst_penetration(&alt_scn, object, hand, &plan.fingers)
            {
                found = Some(perm.to_vec());
            }
        });
        if let Some(perm) = found {
            let faces: Vec<String> = perm
                .iter()
                .map(|&j| format!("`{}`", fingers[j].face.0))
                .collect();
            message.push_str(&format!(
                "; the faces in the finger order [{}] are clear",
                faces.join(", ")
            ));
        }
    }
    Err(RunError::Input {
        field: format!("grasps[{gi}].points[{finger}]"),
        message,
    })
}

/// The deepest finger-link penetration along the approach of each finger:
/// `(finger, link, depth, fraction of the path)`, or `None` when every link stays clear.
fn worst_penetration(
    scn: &Scenario,
    object: &Object,
    hand: &HandModel,
    fingers: &[PlannedFinger],
) -> Result<Option<(usize, usize, f64, f64)>, RunError> {
    let spec = super::run::articulation(hand, &vec![0.0; hand.joints.len()]);
    let X_WO = scn.X_WH * scn.X_HO;
    let ospec = super::run::object_spec(object, scn.mass, X_WO);
    let mut worst: Option<(usize, usize, f64, f64)> = None;
    const SAMPLES: usize = 8;
    for i in 0..=SAMPLES {
        let s = i as f64 / SAMPLES as f64;
        let mut theta = [Vector3::zeros(); 3];
        for pf in fingers {
            theta[pf.index] = pf.theta_approach + (pf.theta_touch - pf.theta_approach) * s;
        }
        let X_WL: Vec<_> = hand
            .link_poses(&theta)
            .into_iter()
            .map(|x| scn.X_WH * x)
            .collect();
        let cl = crate::sim::link_clearances(
            &spec,
            &X_WL,
            &ospec,
            &X_WO,
            crate::sim::ClearanceShapes::FingerLinks,
            0.0,
        )
        .map_err(RunError::Sim)?;
        for c in cl {
            let depth = -c.distance;
            if depth <= LINK_PENETRATION_TOL {
                continue;
            }
            let Some(finger) = fingers
                .iter()
                .position(|pf| hand.fingers[pf.index].links.contains(&c.link))
            else {
                continue;
            };
            if worst.is_none_or(|w| depth > w.2) {
                worst = Some((finger, c.link, depth, s));
            }
        }
    }
    Ok(worst)
}

/// Checks that every soft contact's pad (`sim::TorsionSpring`, explicit) integrates its
/// torsional stiffness at the physics step for the object's inertia about the contact normal
/// (`TorsionSpring::max_stiffness`); the error names the springs' field and the bound.
fn check_torsion(
    scn: &Scenario,
    gi: usize,
    object: &Object,
    fingers: &[PlannedFinger],
) -> Result<(), RunError> {
    let I_com = object.unit_inertia * (scn.mass / object.volume);
    for (i, pf) in fingers
        .iter()
        .enumerate()
        .filter(|(_, pf)| pf.k_torsion > 0.0)
    {
        let n = pf.contact.n.into_inner();
        let I_n = n.dot(&(I_com * n));
        let max = crate::sim::TorsionSpring::max_stiffness(I_n, scn.sim.dt);
        if pf.k_torsion > max {
            return Err(RunError::Input {
                field: format!("grasps[{gi}].springs"),
                message: format!(
                    "contact {i}: a torsional stiffness of {:.3e} N·m/rad is more than the soft finger's pad can integrate at sim.dt = {:e} s for the object's inertia about the normal ({I_n:.3e} kg·m²): at most {max:.3e}; lower k_torsion or sim.dt",
                    pf.k_torsion, scn.sim.dt
                ),
            });
        }
    }
    Ok(())
}

/// Parks the hand's finger `index`, which grasp `gi` does not use: of the postures on a
/// 5×5×5 grid of its joint box (0.1 rad inside the limits), the one farthest from the object
/// with the grasping fingers at their touch postures (every shape of the finger, fingertip
/// included), held by a stiffness law of [`PARK_FREQUENCY_HZ`] with modal damping. An error
/// names the finger and the best clearance when no posture is [`PARK_CLEARANCE_SIZES`] of the
/// object's size clear.
fn park_finger(
    scn: &Scenario,
    gi: usize,
    object: &Object,
    hand: &HandModel,
    grasping: &[PlannedFinger],
    index: usize,
) -> Result<ParkedFinger, RunError> {
    const GRID: usize = 5;
    const INSET_RAD: f64 = 0.1;
    let finger = &hand.fingers[index];
    let spec = super::run::articulation(hand, &vec![0.0; hand.joints.len()]);
    let X_WO = scn.X_WH * scn.X_HO;
    let ospec = super::run::object_spec(object, scn.mass, X_WO);
    let need = (PARK_CLEARANCE_SIZES * object.size).max(PARK_CLEARANCE_MIN_M);
    let horizon = 4.0 * need;
    let mut theta = [Vector3::zeros(); 3];
    for pf in grasping {
        theta[pf.index] = pf.theta_touch;
    }
    let (lo, hi) = (
        finger.lower.add_scalar(INSET_RAD),
        finger.upper.add_scalar(-INSET_RAD),
    );
    let at = |k: usize, s: usize| {
        if hi[k] <= lo[k] {
            0.5 * (finger.lower[k] + finger.upper[k])
        } else {
            lo[k] + (hi[k] - lo[k]) * s as f64 / (GRID - 1) as f64
        }
    };
    let mut best: Option<(f64, Vector3<f64>)> = None;
    for s in 0..GRID * GRID * GRID {
        let th = Vector3::new(
            at(0, s / (GRID * GRID)),
            at(1, (s / GRID) % GRID),
            at(2, s % GRID),
        );
        theta[index] = th;
        let X_WL: Vec<_> = hand
            .link_poses(&theta)
            .into_iter()
            .map(|x| scn.X_WH * x)
            .collect();
        let mut clearance = horizon;
        for which in [
            crate::sim::ClearanceShapes::FingerLinks,
            crate::sim::ClearanceShapes::Fingertips,
        ] {
            let cl = crate::sim::link_clearances(&spec, &X_WL, &ospec, &X_WO, which, horizon)
                .map_err(RunError::Sim)?;
            for c in cl.iter().filter(|c| finger.links.contains(&c.link)) {
                clearance = clearance.min(c.distance);
            }
        }
        // The most clearance; ties (everything beyond the horizon) go to the posture nearest
        // the middle of the joint box.
        let mid = (finger.lower + finger.upper) * 0.5;
        let better = best.is_none_or(|(c, b)| {
            clearance > c + 1e-12 || (clearance > c - 1e-12 && (th - mid).norm() < (b - mid).norm())
        });
        if better {
            best = Some((clearance, th));
        }
    }
    let (clearance_m, theta) = best.expect("the grid is not empty");
    if clearance_m < need {
        return Err(RunError::Input {
            field: format!("grasps[{gi}].fingers"),
            message: format!(
                "finger {index} is not used by the grasp and cannot be parked clear of the object: its best posture is {:.1} mm from it (needs {:.1} mm); use it, or move the object (object.pose)",
                clearance_m * 1e3,
                need * 1e3
            ),
        });
    }
    let mass = finger.mass_matrix(&theta);
    let w = 2.0 * std::f64::consts::PI * PARK_FREQUENCY_HZ;
    let K_theta = mass * (w * w);
    let damping = super::damping::modal_damping(&mass, &K_theta, scn.control.damping_ratio)
        .ok_or(RunError::MassMatrixNotPositiveDefinite { finger: index })?;
    Ok(ParkedFinger {
        index,
        theta,
        K_theta,
        damping,
        mass,
        clearance_m,
    })
}

/// Calls `f` on every permutation of `v[k..]` (Heap-style by swapping), `v[..k]` fixed.
fn permutations(v: &mut Vec<usize>, k: usize, f: &mut dyn FnMut(&[usize])) {
    if k == v.len() {
        f(v);
        return;
    }
    for i in k..v.len() {
        v.swap(k, i);
        permutations(v, k + 1, f);
        v.swap(k, i);
    }
}
