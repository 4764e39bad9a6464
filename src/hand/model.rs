//! The hand model: links, joints and fingers loaded from URDF, tendons from RON.
//!
//! The model is what the simulator builds its bodies from: per link its name, parent joint,
//! mass, centre of mass, inertia and collision primitives (poses in the link frame); per joint
//! its origin in the parent link frame, axis, limits; per finger its joint and link indices, the
//! fingertip sphere and the kinematics ([`Finger`]). Link frames follow URDF: the child link
//! frame of a joint *is* the joint frame, rotated by the joint angle about the axis.
//!
//! Accepted URDFs: one root link (the palm, whose frame is H), exactly three fingers, each a
//! chain of three revolute joints with `<limit>`s, the last link (distal) carrying exactly one
//! sphere collision (the fingertip). Collision geometry must be primitives; meshes are rejected
//! (visual elements are ignored). `package://` paths are never resolved. Every number is
//! checked at load: finite, lengths within [`MAX_LENGTH_M`], masses in [`MASS_RANGE_KG`],
//! principal moments in [`PRINCIPAL_MOMENT_RANGE_KG_M2`], joint limits within ±2π rad with
//! effort and velocity limits in (0, [`super::MAX_EFFORT_NM`]] and (0,
//! [`super::MAX_VELOCITY_RAD_S`]].

use std::path::Path;

use nalgebra::{Isometry3, Matrix3, Translation3, Unit, UnitQuaternion, Vector3};

use super::HandError;
use super::files;
use super::kinematics::FingerKinematics;
use super::tendons::TendonRouting;
use crate::check::{num, nums, shorten};
use crate::geometry::Primitive;

/// The graspbench hand's URDF (`assets/hand/graspbench_hand.urdf`), embedded at compile time.
pub const GRASPBENCH_HAND_URDF: &str = include_str!("../../assets/hand/graspbench_hand.urdf");
/// The graspbench hand's tendon routing (`assets/hand/graspbench_hand.tendons.ron`).
pub const GRASPBENCH_HAND_TENDONS: &str =
    include_str!("../../assets/hand/graspbench_hand.tendons.ron");

/// Nominal grasp centre of the graspbench hand in H (m): objects 3–8 cm in size centred here
/// can be grasped on three sides (checked by the kinematics tests). It follows the rule of
/// [`HandModel::nominal_grasp_centre`] (straight-tip height − 2 cm on the palm axis).
pub const GRASPBENCH_NOMINAL_GRASP_CENTRE_H: [f64; 3] = [0.0, 0.0, 0.09];

/// Largest length accepted from a URDF, m: every component of an `<origin xyz>` and every
/// collision dimension (a hand is centimetres; the bound keeps the kinematics far from overflow).
pub const MAX_LENGTH_M: f64 = 10.0;
/// Range of a link mass accepted from a URDF, kg.
pub const MASS_RANGE_KG: (f64, f64) = (1e-6, 1e3);
/// Range of a link's principal moments of inertia accepted from a URDF, kg·m² (the upper bound
/// applies to every entry of the tensor as written).
pub const PRINCIPAL_MOMENT_RANGE_KG_M2: (f64, f64) = (1e-12, 1e3);

/// One collision primitive attached to a link.
#[derive(Debug, Clone, PartialEq)]
pub struct CollisionShape {
    /// The URDF collision name, if any.
    pub name: Option<String>,
    /// Pose of the primitive in the link frame, `X_L_S`.
    pub pose: Isometry3<f64>,
    /// The primitive.
    pub shape: Primitive,
}

/// A rigid link.
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    /// URDF name.
    pub name: String,
    /// Index (into [`HandModel::joints`]) of the joint whose child this link is; `None` for
    /// the palm.
    pub parent_joint: Option<usize>,
    /// Mass, kg.
    pub mass: f64,
    /// Centre of mass in the link frame, m.
    pub com: Vector3<f64>,
    /// Inertia tensor about the centre of mass, expressed in the link frame, kg·m².
    pub inertia: Matrix3<f64>,
    /// Collision primitives.
    pub collisions: Vec<CollisionShape>,
}

/// A revolute joint.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// URDF name.
    pub name: String,
    /// Parent link index.
    pub parent_link: usize,
    /// Child link index.
    pub child_link: usize,
    /// Joint frame in the parent link frame at θ = 0, `X_P_J`.
    pub origin: Isometry3<f64>,
    /// Unit rotation axis in the joint (= child link) frame.
    pub axis: Unit<Vector3<f64>>,
    /// Lower limit, rad.
    pub lower: f64,
    /// Upper limit, rad.
    pub upper: f64,
    /// Effort limit, N·m.
    pub effort: f64,
    /// Velocity limit, rad/s.
    pub velocity: f64,
    /// The finger this joint belongs to and its index in that finger (0 = abduction).
    pub finger: (usize, usize),
}

/// One finger: three revolute joints, three links, a fingertip sphere on the distal link.
///
/// A finger owns a copy of everything its kinematics and gravity compensation need, so its
/// methods (in [`super::kinematics`]) need no access to the whole model.
#[derive(Debug, Clone, PartialEq)]
pub struct Finger {
    /// Finger index (0, 1, 2; fingers are ordered by the name of their base joint).
    pub index: usize,
    /// Joint indices into [`HandModel::joints`], base → tip.
    pub joints: [usize; 3],
    /// Link indices into [`HandModel::links`], base → tip; `links[2]` is the distal link D.
    pub links: [usize; 3],
    /// Joint names, base → tip.
    pub joint_names: [String; 3],
    /// Joint origins: `origins[0]` = X_H_J0 (in the palm frame), `origins[k]` = X_L(k−1)_Jk.
    pub origins: [Isometry3<f64>; 3],
    /// Unit joint axes in their joint frames.
    pub axes: [Unit<Vector3<f64>>; 3],
    /// Lower joint limits, rad.
    pub lower: Vector3<f64>,
    /// Upper joint limits, rad.
    pub upper: Vector3<f64>,
    /// Link masses, kg.
    pub masses: [f64; 3],
    /// Link centres of mass in their link frames, m.
    pub coms: [Vector3<f64>; 3],
    /// Link inertia tensors about their centres of mass, in their link frames, kg·m².
    pub inertias: [Matrix3<f64>; 3],
    /// Fingertip sphere radius, m.
    pub tip_radius: f64,
    /// Fingertip sphere centre in the distal link frame D, m.
    pub p_D_tip: Vector3<f64>,
}

impl Finger {
    /// The index (into [`HandModel::links`]) of the distal link D, which carries the
    /// fingertip sphere: `links[2]`.
    pub fn distal_link(&self) -> usize {
        self.links[2]
    }
}

/// The whole hand: links, joints, fingers and tendon routing.
#[derive(Debug, Clone, PartialEq)]
pub struct HandModel {
    /// URDF robot name.
    pub name: String,
    /// All links; index 0 is the palm (its frame is H).
    pub links: Vec<Link>,
    /// All joints.
    pub joints: Vec<Joint>,
    /// The three fingers.
    pub fingers: Vec<Finger>,
    /// Tendon routing, shared by the (identical) fingers.
    pub tendons: TendonRouting,
    /// Nominal grasp centre in H, m: on the palm axis, 2 cm below the mean height of the
    /// straight (θ = 0) fingertip centres — where objects are expected (0.09 m up for the
    /// graspbench hand, [`GRASPBENCH_NOMINAL_GRASP_CENTRE_H`]).
    pub nominal_grasp_centre: Vector3<f64>,
}

fn pose_to_isometry(p: &urdf_rs::Pose) -> Isometry3<f64> {
    let [x, y, z] = p.xyz.0;
    let [r, pi, ya] = p.rpy.0;
    // URDF rpy: fixed-axis roll (x), pitch (y), yaw (z): R = Rz(yaw)·Ry(pitch)·Rx(roll),
    // which is nalgebra's `from_euler_angles(roll, pitch, yaw)`.
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(r, pi, ya),
    )
}

fn isometry_to_pose(x: &Isometry3<f64>) -> urdf_rs::Pose {
    let (r, p, y) = x.rotation.euler_angles();
    let t = x.translation.vector;
    urdf_rs::Pose {
        xyz: urdf_rs::Vec3([t.x, t.y, t.z]),
        rpy: urdf_rs::Vec3([r, p, y]),
    }
}

/// Check a URDF `<origin>`: finite, translation within [`MAX_LENGTH_M`] per axis.
fn check_origin(
    p: &urdf_rs::Pose,
    element: &'static str,
    name: &str,
    within: Option<(&'static str, usize)>,
) -> Result<(), HandError> {
    let bad = |reason: String| HandError::InvalidOrigin {
        element,
        name: name.to_string(),
        within,
        reason,
    };
    if !p
        .xyz
        .0
        .iter()
        .all(|v| v.is_finite() && v.abs() <= MAX_LENGTH_M)
    {
        return Err(bad(format!(
            "xyz = {} m: each must be finite with |·| ≤ {MAX_LENGTH_M} m",
            nums(&p.xyz.0)
        )));
    }
    if !p.rpy.0.iter().all(|v| v.is_finite()) {
        return Err(bad(format!(
            "rpy = {} rad: each must be finite",
            nums(&p.rpy.0)
        )));
    }
    Ok(())
}

/// The inertial of a link: mass in [`MASS_RANGE_KG`], inertia finite with principal moments in
/// [`PRINCIPAL_MOMENT_RANGE_KG_M2`] obeying the triangle inequality. Returns (mass, COM in the
/// link frame, inertia about the COM in the link frame).
fn inertial_from_urdf(l: &urdf_rs::Link) -> Result<(f64, Vector3<f64>, Matrix3<f64>), HandError> {
    let bad = |tag: &'static str, reason: String| HandError::InvalidInertial {
        link: l.name.clone(),
        tag,
        reason,
    };
    let m = l.inertial.mass.value;
    let (m_lo, m_hi) = MASS_RANGE_KG;
    if !(m.is_finite() && (m_lo..=m_hi).contains(&m)) {
        return Err(bad(
            "mass",
            format!("value = {} kg: must be in [{m_lo:e}, {m_hi:e}] kg", num(m)),
        ));
    }
    check_origin(&l.inertial.origin, "link", &l.name, Some(("inertial", 0)))?;
    let i = &l.inertial.inertia;
    let I_C = Matrix3::new(
        i.ixx, i.ixy, i.ixz, //
        i.ixy, i.iyy, i.iyz, //
        i.ixz, i.iyz, i.izz,
    );
    let (i_lo, i_hi) = PRINCIPAL_MOMENT_RANGE_KG_M2;
    if !I_C.iter().all(|v| v.is_finite() && v.abs() <= i_hi) {
        return Err(bad(
            "inertia",
            format!(
                "ixx, ixy, ixz, iyy, iyz, izz = {} kg·m²: each must be finite with |·| ≤ {i_hi:e}",
                nums(&[i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz])
            ),
        ));
    }
    let X_L_C = pose_to_isometry(&l.inertial.origin);
    let R = X_L_C.rotation.to_rotation_matrix();
    let inertia = R.matrix() * I_C * R.matrix().transpose();
    let eig = inertia.symmetric_eigen().eigenvalues;
    let (a, b, c) = (eig[0], eig[1], eig[2]);
    // Physical inertia: positive principal moments obeying the triangle inequality
    // (each ≤ the sum of the other two); a relative slack of 1e-9 absorbs rounding.
    let tol = 1e-9 * (a + b + c).abs();
    if a < i_lo || b < i_lo || c < i_lo || a > b + c + tol || b > a + c + tol || c > a + b + tol {
        return Err(bad(
            "inertia",
            format!(
                "principal moments {a:.3e}, {b:.3e}, {c:.3e} kg·m² are not those of a body: \
                 each must be ≥ {i_lo:e} kg·m² and ≤ the sum of the other two"
            ),
        ));
    }
    Ok((m, X_L_C.translation.vector, inertia))
}

/// The collision primitives of a link, with positive finite dimensions ≤ [`MAX_LENGTH_M`].
fn collisions_from_urdf(l: &urdf_rs::Link) -> Result<Vec<CollisionShape>, HandError> {
    let mut collisions = Vec::with_capacity(l.collision.len());
    for (index, c) in l.collision.iter().enumerate() {
        let bad = |reason: String| HandError::InvalidCollision {
            link: l.name.clone(),
            index,
            reason,
        };
        let pos = |v: f64| v.is_finite() && v > 0.0 && v <= MAX_LENGTH_M;
        let range = format!("must be finite, in (0, {MAX_LENGTH_M}] m");
        let shape = match &c.geometry {
            urdf_rs::Geometry::Box { size } => {
                if !size.0.iter().all(|&s| pos(s)) {
                    return Err(bad(format!("<box> size = {} m: {range}", nums(&size.0))));
                }
                Primitive::Box {
                    half_extents: Vector3::from(size.0) * 0.5,
                }
            }
            urdf_rs::Geometry::Cylinder { radius, length } => {
                if !pos(*radius) || !pos(*length) {
                    return Err(bad(format!(
                        "<cylinder> radius = {}, length = {} m: {range}",
                        num(*radius),
                        num(*length)
                    )));
                }
                Primitive::Cylinder {
                    radius: *radius,
                    half_length: 0.5 * length,
                }
            }
            urdf_rs::Geometry::Capsule { radius, length } => {
                if !(pos(*radius) && (*length == 0.0 || pos(*length))) {
                    return Err(bad(format!(
                        "<capsule> radius = {}, length = {} m: {range} (length may be 0)",
                        num(*radius),
                        num(*length)
                    )));
                }
                Primitive::Capsule {
                    radius: *radius,
                    half_length: 0.5 * length,
                }
            }
            urdf_rs::Geometry::Sphere { radius } => {
                if !pos(*radius) {
                    return Err(bad(format!(
                        "<sphere> radius = {} m: {range}",
                        num(*radius)
                    )));
                }
                Primitive::Sphere { radius: *radius }
            }
            urdf_rs::Geometry::Mesh { filename, .. } => {
                return Err(bad(format!(
                    "mesh `{}`: collision geometry must be a primitive",
                    shorten(filename)
                )));
            }
        };
        check_origin(&c.origin, "link", &l.name, Some(("collision", index)))?;
        collisions.push(CollisionShape {
            name: c.name.clone(),
            pose: pose_to_isometry(&c.origin),
            shape,
        });
    }
    Ok(collisions)
}

fn link_from_urdf(l: &urdf_rs::Link) -> Result<Link, HandError> {
    let (mass, com, inertia) = inertial_from_urdf(l)?;
    Ok(Link {
        name: l.name.clone(),
        parent_joint: None,
        mass,
        com,
        inertia,
        collisions: collisions_from_urdf(l)?,
    })
}

impl HandModel {
    /// Load a hand from a URDF file and a tendon-routing RON file.
    ///
    /// # Errors
    /// I/O errors ([`HandError::Io`]); every other error — not UTF-8, parse errors, and every
    /// structural or physical check of [`HandModel::from_strings`] — comes as
    /// [`HandError::InFile`], naming the file and, where it can be found, the line and column
    /// of the offending element (URDF: the joint's or link's tag, or the tag inside it; tendon
    /// RON: the field).
    pub fn load(urdf: impl AsRef<Path>, tendons: impl AsRef<Path>) -> Result<Self, HandError> {
        let (urdf, tendons) = (urdf.as_ref(), tendons.as_ref());
        let urdf_text = files::read_text(urdf)?;
        let tendon_text = files::read_text(tendons)?;
        let in_urdf = |e| files::locate_urdf_error(e, urdf, &urdf_text);
        let robot = urdf_rs::read_from_string(&urdf_text)
            .map_err(|source| in_urdf(HandError::Urdf { source }))?;
        let routing = TendonRouting::from_ron(&tendon_text)
            .map_err(|e| files::locate_tendon_error(e, tendons, &tendon_text))?;
        Self::from_urdf_robot(&robot, routing).map_err(in_urdf)
    }

    /// The graspbench hand (`assets/hand/`), from the copies embedded at compile time.
    ///
    /// ```
    /// let hand = graspbench::hand::HandModel::graspbench_hand().unwrap();
    /// assert_eq!(hand.fingers.len(), 3);
    /// let tip = hand.finger(0).unwrap().forward(&nalgebra::Vector3::zeros()).tip_centre;
    /// assert!(tip.z > 0.05); // a straight finger points up, out of the palm
    /// ```
    ///
    /// # Errors
    /// Only if the embedded assets are broken (a test guards against that).
    pub fn graspbench_hand() -> Result<Self, HandError> {
        Self::from_strings(GRASPBENCH_HAND_URDF, GRASPBENCH_HAND_TENDONS)
    }

    /// Build a hand from URDF text and tendon-routing RON text.
    ///
    /// # Errors
    /// - [`HandError::Urdf`] / [`HandError::Ron`]: parse errors;
    /// - [`HandError::UnsupportedJoint`], [`HandError::InvalidJointLimit`],
    ///   [`HandError::InvalidAxis`], [`HandError::InvalidInertial`],
    ///   [`HandError::InvalidCollision`]: bad elements, naming the joint or link;
    /// - [`HandError::Structure`]: not a palm with three 3-joint fingers ending in a sphere, or
    ///   positive flexion does not curl a finger towards the palm axis;
    /// - tendon errors of [`TendonRouting::from_ron`].
    pub fn from_strings(urdf: &str, tendons: &str) -> Result<Self, HandError> {
        let robot = urdf_rs::read_from_string(urdf).map_err(|source| HandError::Urdf { source })?;
        let tendons = TendonRouting::from_ron(tendons)?;
        Self::from_urdf_robot(&robot, tendons)
    }

    /// Build a hand from a parsed urdf-rs robot and a validated tendon routing.
    ///
    /// # Errors
    /// As [`HandModel::from_strings`] after parsing.
    pub fn from_urdf_robot(
        robot: &urdf_rs::Robot,
        tendons: TendonRouting,
    ) -> Result<Self, HandError> {
        let mut links = links_palm_first(robot)?;
        let mut joints = joints_from_urdf(robot, &mut links)?;
        let fingers = fingers_from_chains(&links, &mut joints)?;
        if links.len() != 1 + 9 {
            return Err(structure(format!(
                "expected a palm and nine finger links, found {} links",
                links.len()
            )));
        }
        let mut hand = Self {
            name: robot.name.clone(),
            links,
            joints,
            fingers,
            tendons,
            nominal_grasp_centre: Vector3::zeros(),
        };
        hand.nominal_grasp_centre = hand.estimate_grasp_centre();
        Ok(hand)
    }

    /// The rule of [`HandModel::nominal_grasp_centre`].
    fn estimate_grasp_centre(&self) -> Vector3<f64> {
        let h = self
            .fingers
            .iter()
            .map(|f| f.forward(&Vector3::zeros()).tip_centre.z)
            .sum::<f64>()
            / 3.0;
        Vector3::new(0.0, 0.0, h - 0.02)
    }

    /// Finger `i` (0, 1, 2).
    ///
    /// # Errors
    /// [`HandError::InvalidInput`] if `i` ≥ 3.
    pub fn finger(&self, i: usize) -> Result<&Finger, HandError> {
        self.fingers.get(i).ok_or_else(|| HandError::InvalidInput {
            field: "finger",
            reason: format!("index {i}, the hand has {} fingers", self.fingers.len()),
        })
    }

    /// Pose in H of every link (indexed like [`HandModel::links`]; the palm is the identity)
    /// for the joint angles of the three fingers.
    pub fn link_poses(&self, theta: &[Vector3<f64>; 3]) -> Vec<Isometry3<f64>> {
        let mut poses = vec![Isometry3::identity(); self.links.len()];
        for (f, th) in self.fingers.iter().zip(theta) {
            let k = f.forward(th);
            for (&l, x) in f.links.iter().zip(k.X_H_L.iter()) {
                poses[l] = *x;
            }
        }
        poses
    }

    /// Pose in H of every link at θ = 0.
    pub fn rest_link_poses(&self) -> Vec<Isometry3<f64>> {
        self.link_poses(&[Vector3::zeros(); 3])
    }

    /// Write the model back as a urdf-rs robot (collisions only, no visuals; inertials at the
    /// COM with the full tensor in the link frame). Reading it back gives an equal model.
    pub fn to_urdf_robot(&self) -> urdf_rs::Robot {
        let links = self
            .links
            .iter()
            .map(|l| {
                let i = &l.inertia;
                urdf_rs::Link {
                    name: l.name.clone(),
                    inertial: urdf_rs::Inertial {
                        origin: urdf_rs::Pose {
                            xyz: urdf_rs::Vec3([l.com.x, l.com.y, l.com.z]),
                            rpy: urdf_rs::Vec3([0.0; 3]),
                        },
                        mass: urdf_rs::Mass { value: l.mass },
                        inertia: urdf_rs::Inertia {
                            ixx: i[(0, 0)],
                            ixy: i[(0, 1)],
                            ixz: i[(0, 2)],
                            iyy: i[(1, 1)],
                            iyz: i[(1, 2)],
                            izz: i[(2, 2)],
                        },
                    },
                    visual: Vec::new(),
                    collision: l
                        .collisions
                        .iter()
                        .map(|c| urdf_rs::Collision {
                            name: c.name.clone(),
                            origin: isometry_to_pose(&c.pose),
                            geometry: match c.shape {
                                Primitive::Box { half_extents: h } => urdf_rs::Geometry::Box {
                                    size: urdf_rs::Vec3([2.0 * h.x, 2.0 * h.y, 2.0 * h.z]),
                                },
                                Primitive::Cylinder {
                                    radius,
                                    half_length,
                                } => urdf_rs::Geometry::Cylinder {
                                    radius,
                                    length: 2.0 * half_length,
                                },
                                Primitive::Capsule {
                                    radius,
                                    half_length,
                                } => urdf_rs::Geometry::Capsule {
                                    radius,
                                    length: 2.0 * half_length,
                                },
                                Primitive::Sphere { radius } => {
                                    urdf_rs::Geometry::Sphere { radius }
                                }
                            },
                        })
                        .collect(),
                }
            })
            .collect();
        let joints = self
            .joints
            .iter()
            .map(|j| urdf_rs::Joint {
                name: j.name.clone(),
                joint_type: urdf_rs::JointType::Revolute,
                origin: isometry_to_pose(&j.origin),
                parent: urdf_rs::LinkName {
                    link: self.links[j.parent_link].name.clone(),
                },
                child: urdf_rs::LinkName {
                    link: self.links[j.child_link].name.clone(),
                },
                axis: urdf_rs::Axis {
                    xyz: urdf_rs::Vec3([j.axis.x, j.axis.y, j.axis.z]),
                },
                limit: urdf_rs::JointLimit {
                    lower: j.lower,
                    upper: j.upper,
                    effort: j.effort,
                    velocity: j.velocity,
                    ..Default::default()
                },
                calibration: None,
                dynamics: None,
                mimic: None,
                safety_controller: None,
            })
            .collect();
        urdf_rs::Robot {
            name: self.name.clone(),
            version: None,
            links,
            joints,
            materials: Vec::new(),
        }
    }
}

fn structure(reason: String) -> HandError {
    HandError::Structure { reason }
}

/// The URDF's links, with the palm (the unique root) first.
fn links_palm_first(robot: &urdf_rs::Robot) -> Result<Vec<Link>, HandError> {
    // A misspelt link name would otherwise surface as a second root (or a missing finger).
    for j in &robot.joints {
        for (role, name) in [("parent", &j.parent.link), ("child", &j.child.link)] {
            if !robot.links.iter().any(|l| &l.name == name) {
                return Err(HandError::UnknownLink {
                    joint: j.name.clone(),
                    role,
                    link: name.clone(),
                });
            }
        }
    }
    let is_child = |name: &str| robot.joints.iter().any(|j| j.child.link == name);
    let roots: Vec<usize> = (0..robot.links.len())
        .filter(|&i| !is_child(&robot.links[i].name))
        .collect();
    if roots.len() != 1 {
        return Err(structure(format!(
            "expected exactly one root link (the palm), found {}",
            roots.len()
        )));
    }
    let mut order: Vec<usize> = vec![roots[0]];
    order.extend((0..robot.links.len()).filter(|&i| i != roots[0]));
    let mut links = Vec::with_capacity(order.len());
    for &i in &order {
        links.push(link_from_urdf(&robot.links[i])?);
    }
    Ok(links)
}

/// The URDF's joints (revolute, with limits and a unit axis), in URDF order; sets every child
/// link's `parent_joint`. The fingers are assigned later (`finger` is `(usize::MAX, usize::MAX)`).
fn joints_from_urdf(robot: &urdf_rs::Robot, links: &mut [Link]) -> Result<Vec<Joint>, HandError> {
    let names: Vec<String> = links.iter().map(|l| l.name.clone()).collect();
    let link_index = |j: &urdf_rs::Joint, role: &'static str, name: &str| {
        names
            .iter()
            .position(|l| l == name)
            .ok_or_else(|| HandError::UnknownLink {
                joint: j.name.clone(),
                role,
                link: name.to_string(),
            })
    };
    let mut joints = Vec::with_capacity(robot.joints.len());
    for j in &robot.joints {
        if j.joint_type != urdf_rs::JointType::Revolute {
            return Err(HandError::UnsupportedJoint {
                joint: j.name.clone(),
                kind: format!("{:?}", j.joint_type).to_lowercase(),
            });
        }
        let l = &j.limit;
        let turn = std::f64::consts::TAU;
        // urdf-rs fills a missing <limit> with lower = upper = effort = velocity = 0.
        if !(l.lower.is_finite()
            && l.upper.is_finite()
            && -turn <= l.lower
            && l.lower < l.upper
            && l.upper <= turn
            && l.effort.is_finite()
            && l.effort > 0.0
            && l.effort <= super::MAX_EFFORT_NM
            && l.velocity.is_finite()
            && l.velocity > 0.0
            && l.velocity <= super::MAX_VELOCITY_RAD_S)
        {
            return Err(HandError::InvalidJointLimit {
                joint: j.name.clone(),
                lower: l.lower,
                upper: l.upper,
                effort: l.effort,
                velocity: l.velocity,
            });
        }
        let a = Vector3::from(j.axis.xyz.0);
        let axis = Unit::try_new(a, 1e-9)
            .filter(|_| a.iter().all(|v| v.is_finite()) && a.norm().is_finite())
            .ok_or_else(|| HandError::InvalidAxis {
                joint: j.name.clone(),
                axis: j.axis.xyz.0,
            })?;
        check_origin(&j.origin, "joint", &j.name, None)?;
        let parent_link = link_index(j, "parent", &j.parent.link)?;
        let child_link = link_index(j, "child", &j.child.link)?;
        if links[child_link].parent_joint.is_some() {
            return Err(structure(format!(
                "link `{}` is the child of two joints",
                links[child_link].name
            )));
        }
        links[child_link].parent_joint = Some(joints.len());
        joints.push(Joint {
            name: j.name.clone(),
            parent_link,
            child_link,
            origin: pose_to_isometry(&j.origin),
            axis,
            lower: l.lower,
            upper: l.upper,
            effort: l.effort,
            velocity: l.velocity,
            finger: (usize::MAX, usize::MAX),
        });
    }
    Ok(joints)
}

/// The fingers: three chains of three joints from the palm, ordered by the name of their base
/// joint, each ending in a distal link with exactly one sphere (the fingertip). Sets every
/// joint's `finger`.
fn fingers_from_chains(links: &[Link], joints: &mut [Joint]) -> Result<Vec<Finger>, HandError> {
    let mut bases: Vec<usize> = (0..joints.len())
        .filter(|&j| joints[j].parent_link == 0)
        .collect();
    bases.sort_by(|&a, &b| joints[a].name.cmp(&joints[b].name));
    if bases.len() != 3 {
        return Err(structure(format!(
            "expected three fingers on the palm, found {}",
            bases.len()
        )));
    }
    let mut fingers = Vec::with_capacity(3);
    for (fi, &base) in bases.iter().enumerate() {
        let chain = finger_chain(fi, base, links, joints)?;
        let distal = joints[chain[2]].child_link;
        let spheres: Vec<&CollisionShape> = links[distal]
            .collisions
            .iter()
            .filter(|c| matches!(c.shape, Primitive::Sphere { .. }))
            .collect();
        let [tip] = spheres.as_slice() else {
            return Err(structure(format!(
                "finger {fi}: distal link `{}` must carry exactly one sphere collision (the fingertip), has {}",
                links[distal].name,
                spheres.len()
            )));
        };
        let Primitive::Sphere { radius } = tip.shape else {
            unreachable!("filtered on spheres above");
        };
        for (k, &j) in chain.iter().enumerate() {
            joints[j].finger = (fi, k);
        }
        let finger = Finger {
            index: fi,
            joints: chain,
            links: chain.map(|j| joints[j].child_link),
            joint_names: chain.map(|j| joints[j].name.clone()),
            origins: chain.map(|j| joints[j].origin),
            axes: chain.map(|j| joints[j].axis),
            lower: Vector3::from(chain.map(|j| joints[j].lower)),
            upper: Vector3::from(chain.map(|j| joints[j].upper)),
            masses: chain.map(|j| links[joints[j].child_link].mass),
            coms: chain.map(|j| links[joints[j].child_link].com),
            inertias: chain.map(|j| links[joints[j].child_link].inertia),
            tip_radius: radius,
            p_D_tip: tip.pose.translation.vector,
        };
        check_curls_inward(&finger)?;
        fingers.push(finger);
    }
    Ok(fingers)
}

/// The three joints of finger `fi`, from its `base` joint on the palm: each link of the chain
/// has exactly one child joint, the distal link none.
fn finger_chain(
    fi: usize,
    base: usize,
    links: &[Link],
    joints: &[Joint],
) -> Result<[usize; 3], HandError> {
    let mut chain = [base; 3];
    for k in 1..3 {
        let parent = joints[chain[k - 1]].child_link;
        let next: Vec<usize> = (0..joints.len())
            .filter(|&j| joints[j].parent_link == parent)
            .collect();
        if next.len() != 1 {
            return Err(structure(format!(
                "finger {fi}: link `{}` has {} child joints, expected 1",
                links[parent].name,
                next.len()
            )));
        }
        chain[k] = next[0];
    }
    let distal = joints[chain[2]].child_link;
    if joints.iter().any(|j| j.parent_link == distal) {
        return Err(structure(format!(
            "finger {fi}: distal link `{}` has child joints; a finger has three joints",
            links[distal].name
        )));
    }
    Ok(chain)
}

/// Check that positive flexion curls the finger inward: at θ = 0, a small positive rotation of
/// each flexion joint moves the fingertip towards the palm axis (the z axis of H).
fn check_curls_inward(f: &Finger) -> Result<(), HandError> {
    let k0 = f.forward(&Vector3::zeros());
    let J = FingerKinematics::jacobian_point_h(&k0, &k0.tip_centre);
    let radial = Vector3::new(k0.tip_centre.x, k0.tip_centre.y, 0.0);
    let r = radial.norm();
    if r < 1e-6 {
        return Err(HandError::Structure {
            reason: format!(
                "finger {}: straight fingertip lies on the palm axis",
                f.index
            ),
        });
    }
    for k in 1..3 {
        let dr = J.column(k).dot(&radial) / r;
        if dr >= 0.0 {
            return Err(HandError::Structure {
                reason: format!(
                    "finger {}: positive rotation of joint `{}` moves the straight fingertip away from the palm axis ({dr:.3e} m/rad); flexion axes must curl the finger inward",
                    f.index, f.joint_names[k]
                ),
            });
        }
    }
    Ok(())
}

/// A rotation of `angle` about a unit `axis` (helper shared by the kinematics).
#[inline]
pub(crate) fn axis_rotation(axis: &Unit<Vector3<f64>>, angle: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(axis, angle)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn hand() -> HandModel {
        HandModel::graspbench_hand().expect("embedded hand loads")
    }

    #[test]
    fn graspbench_hand_loads_with_documented_structure() {
        let h = hand();
        assert_relative_eq!(
            h.nominal_grasp_centre,
            Vector3::from(GRASPBENCH_NOMINAL_GRASP_CENTRE_H),
            epsilon = 1e-12
        );
        let from_files = HandModel::load(
            concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/assets/hand/graspbench_hand.urdf"
            ),
            concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/assets/hand/graspbench_hand.tendons.ron"
            ),
        )
        .expect("loads from files");
        assert_eq!(from_files, h);
        assert!(matches!(
            HandModel::load("/nonexistent.urdf", "/nonexistent.ron"),
            Err(HandError::Io { .. })
        ));
        assert_eq!(h.links[0].name, "palm");
        assert_eq!(h.fingers.len(), 3);
        for (i, f) in h.fingers.iter().enumerate() {
            assert_eq!(f.index, i);
            assert_eq!(
                f.joint_names,
                ["abd", "flex1", "flex2"].map(|s| format!("finger{i}_{s}"))
            );
            assert_relative_eq!(f.tip_radius, 0.008);
            // base on the 3.5 cm mounting circle at −30° + 120° i
            let b = f.origins[0].translation.vector;
            let phi = (-30.0f64 + 120.0 * i as f64).to_radians();
            assert_relative_eq!(b.x, 0.035 * phi.cos(), epsilon = 1e-12);
            assert_relative_eq!(b.y, 0.035 * phi.sin(), epsilon = 1e-12);
            let m: f64 = f.masses.iter().sum();
            assert_relative_eq!(m, 0.09, epsilon = 1e-12);
            // distal inertia not tiny: every principal moment ≥ 2e-6 kg m²
            let d = &h.links[f.links[2]];
            let e = d.inertia.symmetric_eigen().eigenvalues;
            assert!(e.min() >= 2e-6, "distal principal moments {e:?}");
        }
    }

    #[test]
    fn urdf_round_trips_through_urdf_rs() {
        let h = hand();
        let text = urdf_rs::write_to_string(&h.to_urdf_robot()).expect("serialises");
        let h2 = HandModel::from_strings(&text, GRASPBENCH_HAND_TENDONS).expect("reloads");
        assert_relative_eq!(
            h.nominal_grasp_centre,
            h2.nominal_grasp_centre,
            epsilon = 1e-15
        );
        // Poses go through rpy; compare with a tolerance, then everything else exactly.
        assert_eq!(h.links.len(), h2.links.len());
        for (a, b) in h.joints.iter().zip(&h2.joints) {
            assert_eq!(a.name, b.name);
            assert_relative_eq!(a.origin, b.origin, epsilon = 1e-14);
            assert_relative_eq!(a.axis.into_inner(), b.axis.into_inner(), epsilon = 1e-15);
            assert_eq!(
                (a.lower, a.upper, a.effort, a.velocity, a.finger),
                (b.lower, b.upper, b.effort, b.velocity, b.finger)
            );
        }
        for (a, b) in h.links.iter().zip(&h2.links) {
            assert_eq!(
                (&a.name, a.parent_joint, a.mass),
                (&b.name, b.parent_joint, b.mass)
            );
            assert_relative_eq!(a.com, b.com, epsilon = 1e-15);
            assert_relative_eq!(a.inertia, b.inertia, epsilon = 1e-18);
            assert_eq!(a.collisions.len(), b.collisions.len());
            for (c, d) in a.collisions.iter().zip(&b.collisions) {
                assert_eq!((&c.name, c.shape), (&d.name, d.shape));
                assert_relative_eq!(c.pose, d.pose, epsilon = 1e-15);
            }
        }
        for (a, b) in h.fingers.iter().zip(&h2.fingers) {
            assert_eq!(a.joints, b.joints);
            assert_eq!(a.links, b.links);
            let th = Vector3::new(0.2, 0.5, 0.9);
            assert_relative_eq!(
                a.forward(&th).tip_centre,
                b.forward(&th).tip_centre,
                epsilon = 1e-14
            );
        }
        // The file as parsed by urdf-rs, written back by urdf-rs, reloads to the same model.
        let raw = urdf_rs::read_from_string(GRASPBENCH_HAND_URDF).expect("parses");
        let raw_text = urdf_rs::write_to_string(&raw).expect("serialises");
        let h4 = HandModel::from_strings(&raw_text, GRASPBENCH_HAND_TENDONS).expect("reloads");
        assert_eq!(h, h4, "urdf-rs write_to_string → reload changed the model");
        // And a second round trip of our own writer is bit-exact.
        let text2 = urdf_rs::write_to_string(&h2.to_urdf_robot()).expect("serialises");
        let h3 = HandModel::from_strings(&text2, GRASPBENCH_HAND_TENDONS).expect("reloads");
        assert_eq!(h2.joints, h3.joints);
        assert_eq!(h2.links, h3.links);
    }

    fn replace(s: &str, from: &str, to: &str) -> String {
        assert!(s.contains(from), "fixture text `{from}` not in URDF");
        s.replacen(from, to, 1)
    }

    #[test]
    fn missing_limit_is_rejected_naming_the_joint() {
        let bad = replace(
            GRASPBENCH_HAND_URDF,
            r#"<limit lower="-1" upper="1.6" effort="1.5" velocity="6"/>"#,
            "",
        );
        match HandModel::from_strings(&bad, GRASPBENCH_HAND_TENDONS) {
            Err(HandError::InvalidJointLimit { joint, .. }) => assert_eq!(joint, "finger0_flex1"),
            other => panic!("expected InvalidJointLimit, got {other:?}"),
        }
    }

    #[test]
    fn bad_elements_are_rejected() {
        let fixed = replace(
            GRASPBENCH_HAND_URDF,
            r#"<joint name="finger1_flex2" type="revolute">"#,
            r#"<joint name="finger1_flex2" type="fixed">"#,
        );
        assert!(matches!(
            HandModel::from_strings(&fixed, GRASPBENCH_HAND_TENDONS),
            Err(HandError::UnsupportedJoint { joint, .. }) if joint == "finger1_flex2"
        ));
        let neg_mass = replace(
            GRASPBENCH_HAND_URDF,
            r#"<mass value="0.03"/>"#,
            r#"<mass value="-0.03"/>"#,
        );
        assert!(matches!(
            HandModel::from_strings(&neg_mass, GRASPBENCH_HAND_TENDONS),
            Err(HandError::InvalidInertial { link, .. }) if link == "finger0_distal"
        ));
        let no_tip = replace(
            GRASPBENCH_HAND_URDF,
            r#"<geometry><sphere radius="0.008"/></geometry>"#,
            r#"<geometry><box size="0.01 0.01 0.01"/></geometry>"#,
        );
        assert!(matches!(
            HandModel::from_strings(&no_tip, GRASPBENCH_HAND_TENDONS),
            Err(HandError::Structure { .. })
        ));
        // Flipping a flexion axis makes positive flexion curl outward.
        let flipped =
            GRASPBENCH_HAND_URDF.replacen(r#"<axis xyz="0 1 0"/>"#, r#"<axis xyz="0 -1 0"/>"#, 1);
        assert!(matches!(
            HandModel::from_strings(&flipped, GRASPBENCH_HAND_TENDONS),
            Err(HandError::Structure { reason }) if reason.contains("finger0_flex1")
        ));
        let zero_axis =
            GRASPBENCH_HAND_URDF.replacen(r#"<axis xyz="1 0 0"/>"#, r#"<axis xyz="0 0 0"/>"#, 1);
        assert!(matches!(
            HandModel::from_strings(&zero_axis, GRASPBENCH_HAND_TENDONS),
            Err(HandError::InvalidAxis { joint, .. }) if joint == "finger0_abd"
        ));
    }

    #[test]
    fn link_poses_match_finger_fk_and_rest_pose_is_upright() {
        let h = hand();
        let poses = h.rest_link_poses();
        assert_eq!(poses[0], Isometry3::identity());
        for f in &h.fingers {
            let d = poses[f.links[2]];
            // straight finger: distal z axis along H z, tip at 1 + 1.5 + 5 + 3.5 cm
            assert_relative_eq!(d * Vector3::z(), Vector3::z(), epsilon = 1e-12);
            let tip = d * nalgebra::Point3::from(f.p_D_tip);
            assert_relative_eq!(tip.z, 0.01 + 0.015 + 0.05 + 0.035, epsilon = 1e-12);
        }
    }
}
