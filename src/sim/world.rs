//! [`Sim`]: the Rapier world of the hand and the object, and its joint-space interface.

use super::SimError;
use super::config::{JointModel, SimConfig};
use super::convert::{iso, mat, p, pose, to_na, v};
use super::hull::eroded_vertices;
use super::spec::{ArticulationSpec, LinkSpec, ObjectSpec, Primitive, isometry_is_finite};
use crate::check::check_len;
use crate::screw::{Twist, Wrench};
use nalgebra::{Isometry3, Point3, Vector3};
use rapier3d_f64::dynamics::{FrictionModel, SpringCoefficients};
use rapier3d_f64::math::{Pose, Rotation, Vector};
use rapier3d_f64::prelude::{
    CoefficientCombineRule, ColliderBuilder, ColliderHandle, GenericJointBuilder, Group,
    ImpulseJointHandle, InteractionGroups, InteractionTestMode, JointAxesMask, JointAxis,
    MassProperties, MotorModel, MultibodyJointHandle, PhysicsWorld, RigidBodyBuilder,
    RigidBodyHandle, RigidBodyType,
};

/// Collision group of the palm's colliders.
const G_PALM: Group = Group::GROUP_1;
/// Collision group of non-fingertip finger links.
const G_FINGER: Group = Group::GROUP_2;
/// Collision group of fingertip links.
const G_TIP: Group = Group::GROUP_3;
/// Collision group of the object.
pub(crate) const G_OBJECT: Group = Group::GROUP_4;
/// Collision group of the fixtures (`super::fixture`): they touch the object only.
pub(crate) const G_FIXTURE: Group = Group::GROUP_5;

/// A planar object's normal may be this far (1 − cos of the angle) from a world axis
/// (`Sim::set_object_planar`).
pub const PLANE_ALIGNMENT_TOL: f64 = 1e-9;

/// The world axis (0, 1, 2 for x, y, z) that `n_W` lies along, within
/// [`PLANE_ALIGNMENT_TOL`]; `None` if it lies along none (or is zero or not finite).
pub fn world_axis(n_W: &Vector3<f64>) -> Option<usize> {
    let norm = n_W.norm();
    let k = (0..3).max_by(|&a, &b| n_W[a].abs().total_cmp(&n_W[b].abs()))?;
    (norm.is_finite() && norm > 0.0 && 1.0 - n_W[k].abs() / norm <= PLANE_ALIGNMENT_TOL)
        .then_some(k)
}

/// A multibody joint's limit is armed within this angle of it (plus four steps of travel at
/// the joint's rate; `Sim::arm_limits`), rad.
const LIMIT_ARM_RAD: f64 = 0.02;

/// `user_data` of the object's collider (hand colliders store their link index).
pub(crate) const OBJECT_USER_DATA: u128 = u128::MAX;
/// `user_data` of fixture 0's collider; fixture `i` has `FIXTURE_USER_DATA − i`.
pub(crate) const FIXTURE_USER_DATA: u128 = u128::MAX - 1;
/// Hand colliders' `user_data` (link indices) are below this.
pub(crate) const LINK_USER_DATA_END: u128 = u128::MAX / 2;

#[derive(Debug, Clone)]
pub(crate) struct LinkRt {
    pub(crate) name: String,
    pub(crate) body: RigidBodyHandle,
    pub(crate) mass: f64,
    pub(crate) com_L: Point3<f64>,
    pub(crate) inertia_L: nalgebra::Matrix3<f64>,
}

/// The Rapier joint behind a spec joint ([`JointModel`]).
#[derive(Debug, Clone, Copy)]
pub(crate) enum JointHandle {
    Impulse(ImpulseJointHandle),
    Multibody(MultibodyJointHandle),
}

#[derive(Debug, Clone)]
pub(crate) struct JointRt {
    pub(crate) handle: JointHandle,
    pub(crate) parent: usize,
    pub(crate) child: usize,
    /// X_PJ as a Rapier pose.
    pub(crate) X_PJ: Pose,
    /// Joint axis in the parent link frame P.
    pub(crate) axis_P: Vector,
    pub(crate) axis_J: Vector,
    pub(crate) lower: f64,
    pub(crate) upper: f64,
    pub(crate) damping: f64,
}

/// A running simulation of one hand and one object (module docs of [`crate::sim`]).
///
/// # Example
/// ```
/// use graspbench::sim::{ArticulationSpec, LinkSpec, ObjectSpec, Sim, SimConfig};
/// use nalgebra::{Isometry3, Matrix3, Point3, Vector3};
/// let palm = LinkSpec {
///     name: "palm".into(),
///     mass: 0.5,
///     com_L: Point3::origin(),
///     inertia_L: Matrix3::from_diagonal_element(1e-3),
///     shapes: vec![],
///     finger: None,
///     is_fingertip: false,
/// };
/// let hand = ArticulationSpec { links: vec![palm], joints: vec![] };
/// let cube = ObjectSpec::cuboid(Vector3::repeat(0.02), 0.1, Isometry3::translation(0.0, 0.0, 0.1));
/// let mut sim = Sim::new(SimConfig::default(), &hand, Isometry3::identity(), &cube)?;
/// sim.step()?;
/// assert!(sim.object_pose().translation.vector.z < 0.1); // it falls
/// # Ok::<(), graspbench::sim::SimError>(())
/// ```
pub struct Sim {
    pub(crate) cfg: SimConfig,
    pub(crate) world: PhysicsWorld,
    pub(crate) links: Vec<LinkRt>,
    pub(crate) joints: Vec<JointRt>,
    /// Link indices, parents first.
    order: Vec<usize>,
    /// For every link, the joint whose child it is.
    parent_joint: Vec<Option<usize>>,
    palm_target: Pose,
    /// With [`JointModel::Multibody`]: the fixed, collider-less bodies at the palm's pose that
    /// root one multibody per finger (see `insert_joints`).
    mounts: Vec<RigidBodyHandle>,
    pub(crate) object_body: RigidBodyHandle,
    pub(crate) object_collider: ColliderHandle,
    pub(crate) object: ObjectSpec,
    object_target: Pose,
    torques: Vec<f64>,
    /// Per link: its soft contact's pad (`super::torsion`), if it has one.
    pub(crate) torsion: Vec<Option<super::torsion::TorsionState>>,
    /// Kinematic fixtures the object touches (`super::fixture`).
    pub(crate) fixtures: Vec<super::fixture::FixtureRt>,
    steps: u64,
}

/// A copy of the simulation that continues bit-identically to the original (test
/// `sim::world::tests::a_copy_continues_bit_identically`): every set Rapier keeps between steps
/// is cloned (bodies, colliders, joints, the broad phase's tree, the narrow phase's manifolds
/// with their warm-start impulses, the islands); the pipelines are new, since between two
/// steps they hold only workspace (the broad phase's deferred tree optimization is joined, and
/// the moved colliders' AABBs fed to it, within the step that made them).
impl Clone for Sim {
    fn clone(&self) -> Self {
        let w = &self.world;
        let world = PhysicsWorld {
            gravity: w.gravity,
            integration_parameters: w.integration_parameters,
            physics_pipeline: rapier3d_f64::prelude::PhysicsPipeline::new(),
            collision_pipeline: rapier3d_f64::prelude::CollisionPipeline::new(),
            islands: w.islands.clone(),
            broad_phase: w.broad_phase.clone(),
            narrow_phase: w.narrow_phase.clone(),
            bodies: w.bodies.clone(),
            colliders: w.colliders.clone(),
            impulse_joints: w.impulse_joints.clone(),
            multibody_joints: w.multibody_joints.clone(),
            soft_bodies: w.soft_bodies.clone(),
            ccd_solver: w.ccd_solver.clone(),
        };
        Self {
            cfg: self.cfg.clone(),
            world,
            links: self.links.clone(),
            joints: self.joints.clone(),
            order: self.order.clone(),
            parent_joint: self.parent_joint.clone(),
            palm_target: self.palm_target,
            mounts: self.mounts.clone(),
            object_body: self.object_body,
            object_collider: self.object_collider,
            object: self.object.clone(),
            object_target: self.object_target,
            torques: self.torques.clone(),
            torsion: self.torsion.clone(),
            fixtures: self.fixtures.clone(),
            steps: self.steps,
        }
    }
}

fn check_finite(what: &str, xs: &[f64]) -> Result<(), SimError> {
    match xs.iter().enumerate().find(|(_, x)| !x.is_finite()) {
        None => Ok(()),
        Some((i, x)) => Err(SimError::InvalidInput {
            what: format!("{what}[{i}]"),
            value: *x,
            reason: "must be finite",
        }),
    }
}

/// [`check_pose`] for the sibling modules.
pub(crate) fn check_pose_pub(what: &str, x: &Isometry3<f64>) -> Result<(), SimError> {
    check_pose(what, x)
}

fn check_pose(what: &str, x: &Isometry3<f64>) -> Result<(), SimError> {
    if isometry_is_finite(x) {
        Ok(())
    } else {
        Err(SimError::InvalidInput {
            what: what.into(),
            value: f64::NAN,
            reason: "must be finite",
        })
    }
}

pub(crate) fn groups(member: Group, filter: Group) -> InteractionGroups {
    InteractionGroups::new(member, filter, InteractionTestMode::And)
}

/// An empty Rapier world with the integration parameters of `cfg`.
fn new_world(cfg: &SimConfig) -> PhysicsWorld {
    let mut world = PhysicsWorld::new();
    world.gravity = v(&cfg.gravity_W);
    let ip = &mut world.integration_parameters;
    ip.dt = cfg.dt;
    ip.num_solver_iterations = cfg.substeps;
    ip.num_internal_pgs_iterations = cfg.pgs_iterations;
    ip.num_internal_stabilization_iterations = cfg.stabilization_iterations;
    ip.friction_model = FrictionModel::Coulomb;
    ip.warmstart_joints = true;
    ip.friction_in_bias_pass = cfg.friction_in_bias_pass;
    ip.contact_recycling = false;
    ip.length_unit = cfg.length_unit;
    ip.normalized_prediction_distance = cfg.prediction_distance / cfg.length_unit;
    ip.contact_softness = SpringCoefficients::new(
        cfg.contact_softness.natural_frequency,
        cfg.contact_softness.damping_ratio,
    );
    ip.static_contact_softness = SpringCoefficients::new(
        cfg.static_contact_softness.natural_frequency,
        cfg.static_contact_softness.damping_ratio,
    );
    world
}

/// Joint frames. The Rapier joint frame's x axis is the joint axis: frame1 = X_PJ·R_a in the
/// parent, frame2 = R_a in the child (the child frame is J rotated by θ).
fn joint_frames(spec: &ArticulationSpec) -> Vec<(Pose, Pose)> {
    spec.joints
        .iter()
        .map(|j| {
            let r_a = Rotation::from_rotation_arc(Vector::X, v(j.axis_J.as_ref()));
            (
                pose(&j.X_PJ) * Pose::from_rotation(r_a),
                Pose::from_rotation(r_a),
            )
        })
        .collect()
}

/// Initial link poses in W: forward kinematics at θ = clamp(0, lower, upper), the palm at
/// `X_WH`.
fn initial_link_poses(
    spec: &ArticulationSpec,
    order: &[usize],
    parent_joint: &[Option<usize>],
    X_WH: &Isometry3<f64>,
) -> Vec<Pose> {
    let mut X_WL = vec![pose(X_WH); spec.links.len()];
    for &l in order.iter().skip(1) {
        if let Some(j) = parent_joint[l] {
            let js = &spec.joints[j];
            let theta = 0.0_f64.clamp(js.lower, js.upper);
            X_WL[l] = X_WL[js.parent]
                * pose(&js.X_PJ)
                * Pose::from_rotation(Rotation::from_axis_angle(v(js.axis_J.as_ref()), theta));
        }
    }
    X_WL
}

/// Inserts one body per link at `X_WL` (the palm fixed, or kinematic with impulse joints; the
/// others dynamic), with the spec's mass properties and massless colliders.
fn insert_links(
    world: &mut PhysicsWorld,
    cfg: &SimConfig,
    spec: &ArticulationSpec,
    X_WL: &[Pose],
) -> Vec<LinkRt> {
    let mut links = Vec::with_capacity(spec.links.len());
    for (i, ls) in spec.links.iter().enumerate() {
        let builder = if i == 0 {
            match cfg.joints {
                JointModel::Multibody => RigidBodyBuilder::fixed(),
                JointModel::Impulse => RigidBodyBuilder::kinematic_position_based(),
            }
        } else {
            RigidBodyBuilder::dynamic()
        };
        let mprops = MassProperties::with_inertia_matrix(p(&ls.com_L), ls.mass, mat(&ls.inertia_L));
        let body = world.insert_body(
            builder
                .pose(X_WL[i])
                .additional_mass_properties(mprops)
                .can_sleep(false),
        );
        insert_link_colliders(world, cfg, i, ls, body);
        links.push(LinkRt {
            name: ls.name.clone(),
            body,
            mass: ls.mass,
            com_L: ls.com_L,
            inertia_L: ls.inertia_L,
        });
    }
    links
}

/// The colliders of link `i` on `body`, in the collision groups of the palm, the finger links
/// or the fingertips, storing `i` as their `user_data`.
fn insert_link_colliders(
    world: &mut PhysicsWorld,
    cfg: &SimConfig,
    i: usize,
    ls: &LinkSpec,
    body: RigidBodyHandle,
) {
    let (member, enabled) = if i == 0 {
        (G_PALM, cfg.collide.palm)
    } else if ls.is_fingertip {
        (G_TIP, true)
    } else {
        (G_FINGER, cfg.collide.finger_links)
    };
    for s in &ls.shapes {
        // On a fingertip link only the sphere is the fingertip; its other shapes (the
        // distal phalanx) are finger-link shapes and follow `collide.finger_links`.
        let (member, enabled) = if ls.is_fingertip && !matches!(s.shape, Primitive::Sphere { .. }) {
            (G_FINGER, cfg.collide.finger_links)
        } else {
            (member, enabled)
        };
        let filter = if enabled { G_OBJECT } else { Group::NONE };
        let (b, extra) = match s.shape {
            Primitive::Sphere { radius } => (ColliderBuilder::ball(radius), None),
            Primitive::Box { half_extents: h } => (ColliderBuilder::cuboid(h.x, h.y, h.z), None),
            Primitive::Capsule {
                half_length,
                radius,
            } => (ColliderBuilder::capsule_z(half_length, radius), None),
            // Rapier's cylinder axis is y; rotate +90° about x to put it on S's z.
            Primitive::Cylinder {
                half_length,
                radius,
            } => (
                ColliderBuilder::cylinder(half_length, radius),
                Some(Rotation::from_rotation_x(std::f64::consts::FRAC_PI_2)),
            ),
        };
        let X_LS = pose(&s.X_LS) * Pose::from_rotation(extra.unwrap_or(Rotation::IDENTITY));
        let c = b
            .position(X_LS)
            .density(0.0)
            .friction(cfg.friction)
            .friction_combine_rule(CoefficientCombineRule::Max)
            .restitution(0.0)
            .collision_groups(groups(member, filter))
            .user_data(i as u128);
        world.insert_collider(c, Some(body));
    }
}

/// Inserts the joints (multibody or impulse, [`JointModel`]) between the link bodies, and
/// returns the palm mounts of the multibodies with the joints' runtime data.
///
/// One multibody per finger: each joint on the palm gets its own fixed mount body at the
/// palm's pose as the root. A single multibody rooted at the palm would couple every finger
/// into one articulated mass matrix (9 DoF for three fingers: its assembly and factorization
/// per substep, and every contact row 9 wide, took ~40% of a step).
fn insert_joints(
    world: &mut PhysicsWorld,
    cfg: &SimConfig,
    spec: &ArticulationSpec,
    links: &[LinkRt],
    joint_frames: &[(Pose, Pose)],
    X_WL: &[Pose],
) -> Result<(Vec<RigidBodyHandle>, Vec<JointRt>), SimError> {
    let mut mounts = Vec::new();
    let mut joints = Vec::with_capacity(spec.joints.len());
    for (j, js) in spec.joints.iter().enumerate() {
        let (f1, f2) = joint_frames[j];
        let mut b = GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES)
            .local_frame1(f1)
            .local_frame2(f2)
            .limits(JointAxis::AngX, [js.lower, js.upper])
            .contacts_enabled(false);
        b = b.motor_model(JointAxis::AngX, MotorModel::ForceBased);
        let (mut pb, cb) = (links[js.parent].body, links[js.child].body);
        if cfg.joints == JointModel::Multibody && js.parent == 0 {
            pb = world.insert_body(RigidBodyBuilder::fixed().pose(X_WL[0]));
            mounts.push(pb);
        }
        let handle = match cfg.joints {
            JointModel::Multibody => {
                let h = world
                    .insert_multibody_joint(pb, cb, b.build())
                    .ok_or_else(|| SimError::NotATree {
                        reason: format!(
                            "Rapier rejected joint {j} (`{}`) as a multibody joint",
                            js.name
                        ),
                    })?;
                // Rapier's implicit per-DoF damping (in the augmented mass M + h·D)
                // replaces its hidden default of 0.1 N·m·s/rad.
                if let Some((mb, id)) = world.multibody_joints.get_mut(h)
                    && let Some(dof) = mb.link(id).map(|l| l.assembly_id())
                {
                    mb.damping_mut()[dof] = js.damping;
                }
                JointHandle::Multibody(h)
            }
            JointModel::Impulse => {
                if js.damping > 0.0 {
                    // A motor with zero gains is a rigid velocity lock in Rapier: only add
                    // it when there is damping to apply.
                    b = b.motor_velocity(JointAxis::AngX, 0.0, js.damping);
                }
                JointHandle::Impulse(world.insert_impulse_joint(pb, cb, b.build()))
            }
        };
        let axis_J = v(js.axis_J.as_ref());
        joints.push(JointRt {
            handle,
            parent: js.parent,
            child: js.child,
            X_PJ: pose(&js.X_PJ),
            axis_P: pose(&js.X_PJ).rotation * axis_J,
            axis_J,
            lower: js.lower,
            upper: js.upper,
            damping: js.damping,
        });
    }
    Ok((mounts, joints))
}

/// The object's collider shape: the compound of its convex pieces, or the hull of
/// `vertices_O` eroded and rounded by `cfg.round_radius` (plain when the radius is 0).
fn object_shape(cfg: &SimConfig, object: &ObjectSpec) -> Result<ColliderBuilder, SimError> {
    let verts = eroded_vertices(&object.vertices_O, cfg.round_radius)?;
    let shape = if !object.pieces_O.is_empty() {
        let mut shapes = Vec::with_capacity(object.pieces_O.len());
        for (i, piece) in object.pieces_O.iter().enumerate() {
            let pts: Vec<Vector> = piece.iter().map(p).collect();
            let shape = rapier3d_f64::prelude::SharedShape::convex_hull(&pts).ok_or_else(|| {
                SimError::InvalidObject {
                    field: format!("pieces_O[{i}]"),
                    value: piece.len() as f64,
                    reason: "the convex hull of this piece is degenerate",
                }
            })?;
            shapes.push((Pose::IDENTITY, shape));
        }
        Some(ColliderBuilder::compound(shapes))
    } else if cfg.round_radius > 0.0 {
        ColliderBuilder::round_convex_hull(&verts, cfg.round_radius)
    } else {
        ColliderBuilder::convex_hull(&verts)
    };
    shape.ok_or_else(|| SimError::InvalidObject {
        field: "vertices_O".into(),
        value: object.vertices_O.len() as f64,
        reason: "the convex hull is degenerate",
    })
}

/// Inserts the object: a dynamic body at `object.X_WO` with the spec's mass properties and
/// its massless collider, colliding with the fingertips and, as `cfg.collide` says, with the
/// finger links and the palm.
fn insert_object(
    world: &mut PhysicsWorld,
    cfg: &SimConfig,
    object: &ObjectSpec,
) -> Result<(RigidBodyHandle, ColliderHandle), SimError> {
    let hull = object_shape(cfg, object)?;
    let object_filter = G_TIP
        | if cfg.collide.finger_links {
            G_FINGER
        } else {
            Group::NONE
        }
        | if cfg.collide.palm {
            G_PALM
        } else {
            Group::NONE
        };
    let object_body = world.insert_body(
        RigidBodyBuilder::dynamic()
            .pose(pose(&object.X_WO))
            .additional_mass_properties(MassProperties::with_inertia_matrix(
                p(&object.com_O),
                object.mass,
                mat(&object.inertia_O),
            ))
            .can_sleep(false),
    );
    let object_collider = world.insert_collider(
        hull.density(0.0)
            .friction(cfg.friction)
            .friction_combine_rule(CoefficientCombineRule::Max)
            .restitution(0.0)
            .collision_groups(groups(G_OBJECT, object_filter))
            .user_data(OBJECT_USER_DATA),
        Some(object_body),
    );
    Ok((object_body, object_collider))
}

impl Sim {
    /// Builds the world: the palm at `X_WH` (fixed, or kinematic with impulse joints), the fingers at joint angle 0 (clamped into
    /// their limits), and the object at `object.X_WO`.
    ///
    /// Validates the configuration, the articulation and the object (`SimError` names the
    /// offending field), and builds the object's collider as the hull of `vertices_O` eroded
    /// and rounded by `cfg.round_radius` (faces stay where they are, see `SimConfig`).
    pub fn new(
        cfg: SimConfig,
        spec: &ArticulationSpec,
        X_WH: Isometry3<f64>,
        object: &ObjectSpec,
    ) -> Result<Sim, SimError> {
        cfg.validate()?;
        spec.validate()?;
        object.validate()?;
        check_pose("X_WH", &X_WH)?;
        let parent_joint = spec.parent_joints()?;
        let order = spec.topological_order(&parent_joint);

        let mut world = new_world(&cfg);
        let joint_frames = joint_frames(spec);
        let X_WL = initial_link_poses(spec, &order, &parent_joint, &X_WH);
        let links = insert_links(&mut world, &cfg, spec, &X_WL);
        let (mounts, joints) = insert_joints(&mut world, &cfg, spec, &links, &joint_frames, &X_WL)?;
        let (object_body, object_collider) = insert_object(&mut world, &cfg, object)?;

        let n_joints = joints.len();
        Ok(Sim {
            palm_target: pose(&X_WH),
            mounts,
            object_target: pose(&object.X_WO),
            cfg,
            world,
            links,
            joints,
            order,
            parent_joint,
            object_body,
            object_collider,
            object: object.clone(),
            torques: vec![0.0; n_joints],
            torsion: vec![None; spec.links.len()],
            fixtures: Vec::new(),
            steps: 0,
        })
    }

    /// The configuration this simulation was built with.
    pub fn config(&self) -> &SimConfig {
        &self.cfg
    }

    /// Number of joints (the length of every joint-space vector).
    pub fn num_joints(&self) -> usize {
        self.joints.len()
    }

    /// Simulated time, s (`steps · dt`).
    pub fn time(&self) -> f64 {
        self.steps as f64 * self.cfg.dt
    }

    /// Number of steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    fn body_pose(&self, h: RigidBodyHandle) -> Pose {
        self.world.bodies[h].position().to_owned()
    }

    /// World axis of joint j, from its parent's current pose.
    fn axis_W(&self, j: usize) -> Vector {
        let jr = &self.joints[j];
        self.world.bodies[self.links[jr.parent].body].rotation() * jr.axis_P
    }

    // ----------------------------------------------------------------------------------------
    // Joint space
    // ----------------------------------------------------------------------------------------

    /// Teleports the fingers to the joint configuration `q` (rad, spec joint order) with zero
    /// velocity, by forward kinematics from the palm's current pose: `X_WC = X_WP·X_PJ·Rot(a, θ)`.
    /// For initialization: teleporting into contact is an impact.
    pub fn set_joint_positions(&mut self, q: &[f64]) -> Result<(), SimError> {
        check_len("q", self.joints.len(), q.len())?;
        check_finite("q", q)?;
        for (j, (jr, &theta)) in self.joints.iter().zip(q).enumerate() {
            if theta < jr.lower || theta > jr.upper {
                return Err(SimError::InvalidInput {
                    what: format!("q[{j}]"),
                    value: theta,
                    reason: "outside the joint limits",
                });
            }
        }
        let mut X_WL = vec![self.body_pose(self.links[0].body); self.links.len()];
        for &l in self.order.iter().skip(1) {
            if let Some(j) = self.parent_joint[l] {
                let jr = &self.joints[j];
                X_WL[l] = X_WL[jr.parent]
                    * jr.X_PJ
                    * Pose::from_rotation(Rotation::from_axis_angle(jr.axis_J, q[j]));
            }
        }
        if self.cfg.joints == JointModel::Multibody {
            // The generalized coordinates are the truth: displace them by q − q_now, zero the
            // generalized velocities, then forward kinematics writes the link poses.
            let now = self.joint_positions();
            for (j, jr) in self.joints.iter().enumerate() {
                let JointHandle::Multibody(h) = jr.handle else {
                    continue;
                };
                if let Some((mb, id)) = self.world.multibody_joints.get_mut(h)
                    && let Some(dof) = mb.link(id).map(|l| l.assembly_id())
                {
                    let mut disp = vec![0.0; mb.ndofs()];
                    disp[dof] = q[j] - now[j];
                    mb.apply_displacements(&disp);
                }
            }
            self.sync_multibodies(true);
        }
        for (l, link) in self.links.iter().enumerate().skip(1) {
            let rb = &mut self.world.bodies[link.body];
            rb.set_position(X_WL[l], true);
            rb.set_linvel(Vector::ZERO, true);
            rb.set_angvel(Vector::ZERO, true);
        }
        Ok(())
    }

    /// Forward kinematics of every multibody from its root's (the palm's) current pose,
    /// written to the link bodies; with `zero_velocity` the generalized velocities are zeroed.
    fn sync_multibodies(&mut self, zero_velocity: bool) {
        let mut done = Vec::new();
        for jr in &self.joints {
            let JointHandle::Multibody(h) = jr.handle else {
                continue;
            };
            let Some(link) = self
                .world
                .multibody_joints
                .rigid_body_link(self.links[jr.child].body)
            else {
                continue;
            };
            let index = link.multibody;
            if done.contains(&index) {
                continue;
            }
            done.push(index);
            if let Some((mb, _)) = self.world.multibody_joints.get_mut(h) {
                if zero_velocity {
                    mb.generalized_velocity_mut().fill(0.0);
                }
                mb.forward_kinematics(&self.world.bodies, true);
                mb.update_rigid_bodies(&mut self.world.bodies, false);
            }
        }
    }

    /// Joint angles, rad, in spec joint order (Rapier's revolute angle between the joint frames).
    pub fn joint_positions(&self) -> Vec<f64> {
        self.joints
            .iter()
            .map(|jr| match jr.handle {
                JointHandle::Multibody(h) => self
                    .world
                    .multibody_joints
                    .get(h)
                    .and_then(|(mb, id)| mb.link(id))
                    // The free angular coordinate about the joint frame's x (the axis).
                    .map_or(f64::NAN, |l| l.joint.coords()[3]),
                JointHandle::Impulse(h) => {
                    let joint = self.world.impulse_joints.get(h);
                    let r1 = self.world.bodies[self.links[jr.parent].body].rotation();
                    let r2 = self.world.bodies[self.links[jr.child].body].rotation();
                    joint
                        .and_then(|j| j.data.as_revolute())
                        .map_or(f64::NAN, |rev| rev.angle(r1, r2))
                }
            })
            .collect()
    }

    /// Joint rates, rad/s, in spec joint order: `(ω_child − ω_parent)·a_W`.
    pub fn joint_velocities(&self) -> Vec<f64> {
        (0..self.joints.len())
            .map(|j| {
                let jr = &self.joints[j];
                if let JointHandle::Multibody(h) = jr.handle {
                    return self
                        .world
                        .multibody_joints
                        .get(h)
                        .and_then(|(mb, id)| mb.link(id).map(|l| mb.joint_velocity(l)[0]))
                        .unwrap_or(f64::NAN);
                }
                let w1 = self.world.bodies[self.links[jr.parent].body].angvel();
                let w2 = self.world.bodies[self.links[jr.child].body].angvel();
                (w2 - w1).dot(self.axis_W(j))
            })
            .collect()
    }

    /// Joint torques τ (N·m, spec joint order) applied during the **next step only**: `+τ·a` on
    /// the child, `−τ·a` on the parent, `a` the joint axis in the world. Call it every step.
    pub fn set_joint_torques(&mut self, tau: &[f64]) -> Result<(), SimError> {
        check_len("tau", self.joints.len(), tau.len())?;
        check_finite("tau", tau)?;
        self.torques.copy_from_slice(tau);
        Ok(())
    }

    /// Switches every joint's implicit motor to a position servo (persistent until
    /// [`Sim::clear_joint_position_targets`]): torque `kp·(θ* − θ) − (kd + damping)·θ̇`, solved
    /// implicitly by Rapier (`MotorModel::ForceBased`: `kp` in N·m/rad, `kd` in N·m·s/rad), so
    /// it is stable at any gain. For the approach phase.
    pub fn set_joint_position_targets(
        &mut self,
        targets: &[f64],
        kp: f64,
        kd: f64,
    ) -> Result<(), SimError> {
        check_len("targets", self.joints.len(), targets.len())?;
        check_finite("targets", targets)?;
        for (what, g) in [("kp", kp), ("kd", kd)] {
            if !(g.is_finite() && g >= 0.0) {
                return Err(SimError::InvalidInput {
                    what: what.into(),
                    value: g,
                    reason: "gain must be finite and ≥ 0",
                });
            }
        }
        for (jr, &t) in self.joints.iter().zip(targets) {
            match jr.handle {
                JointHandle::Multibody(h) => {
                    // The joint damping stays in the per-DoF damping; the motor adds kp, kd.
                    let link = self
                        .world
                        .multibody_joints
                        .get_mut(h)
                        .and_then(|(mb, id)| mb.link_mut(id));
                    if let Some(l) = link {
                        if kp == 0.0 && kd == 0.0 {
                            l.joint.data.motor_axes.remove(JointAxesMask::ANG_X);
                        } else {
                            l.joint.data.set_motor_position(JointAxis::AngX, t, kp, kd);
                        }
                    }
                }
                JointHandle::Impulse(h) => {
                    if let Some(j) = self.world.impulse_joints.get_mut(h, true) {
                        if kp == 0.0 && kd + jr.damping == 0.0 {
                            j.data.motor_axes.remove(JointAxesMask::ANG_X);
                        } else {
                            j.data
                                .set_motor_position(JointAxis::AngX, t, kp, kd + jr.damping);
                        }
                    }
                }
            }
        }
        Ok(())
    }

    /// Back to torque mode: every joint motor is the pure implicit damper again.
    pub fn clear_joint_position_targets(&mut self) {
        for jr in &self.joints {
            let h = match jr.handle {
                JointHandle::Multibody(h) => {
                    let link = self
                        .world
                        .multibody_joints
                        .get_mut(h)
                        .and_then(|(mb, id)| mb.link_mut(id));
                    if let Some(l) = link {
                        l.joint.data.motor_axes.remove(JointAxesMask::ANG_X);
                    }
                    continue;
                }
                JointHandle::Impulse(h) => h,
            };
            if let Some(j) = self.world.impulse_joints.get_mut(h, true) {
                if jr.damping > 0.0 {
                    j.data.set_motor_velocity(JointAxis::AngX, 0.0, jr.damping);
                } else {
                    // Zero gains would be a rigid lock (see `Sim::new`).
                    j.data.motor_axes.remove(JointAxesMask::ANG_X);
                }
            }
        }
    }

    // ----------------------------------------------------------------------------------------
    // Stepping
    // ----------------------------------------------------------------------------------------

    /// Advances by one step `dt`: applies the joint torques and the object wrench set since the
    /// last step, moves kinematic bodies to their targets, solves, then clears the one-step
    /// inputs. Fails with [`SimError::Diverged`] if any body's state is non-finite or faster
    /// than the configured bounds.
    pub fn step(&mut self) -> Result<(), SimError> {
        let palm = self.links[0].body;
        match self.cfg.joints {
            JointModel::Impulse => {
                self.world.bodies[palm].set_next_kinematic_position(self.palm_target);
            }
            JointModel::Multibody => {
                // A fixed palm (see `JointModel::Multibody`): pose updates carry the fingers.
                if *self.world.bodies[palm].position() != self.palm_target {
                    self.world.bodies[palm].set_position(self.palm_target, true);
                    for &m in &self.mounts {
                        self.world.bodies[m].set_position(self.palm_target, true);
                    }
                    self.sync_multibodies(false);
                }
            }
        }
        let target = self.object_target;
        let obj = &mut self.world.bodies[self.object_body];
        if obj.is_kinematic() {
            obj.set_next_kinematic_position(target);
        }
        self.drive_fixtures();
        self.arm_limits();
        for j in 0..self.joints.len() {
            let tau = self.torques[j];
            if tau == 0.0 {
                continue;
            }
            let t = self.axis_W(j) * tau;
            let (pb, cb) = (
                self.links[self.joints[j].parent].body,
                self.links[self.joints[j].child].body,
            );
            self.world.bodies[cb].add_torque(t, true);
            self.world.bodies[pb].add_torque(-t, true);
        }
        self.apply_torsion();
        self.world.step();
        for (_, rb) in self.world.bodies.iter_mut() {
            rb.reset_forces(false);
            rb.reset_torques(false);
        }
        self.torques.fill(0.0);
        self.steps += 1;
        self.check_divergence()
    }

    /// Arms a multibody joint's limit only when the joint is near it: within
    /// [`LIMIT_ARM_RAD`] plus four steps of travel at its current rate. Rapier sets a limited
    /// joint's limit constraint up at every substep, with impulse bounds that are zero unless
    /// the joint is past the limit, and iterates it with the contacts; away from its limits it
    /// is inert and only costs solver work. A joint cannot cross the margin within one step
    /// unless an impact multiplies its rate by four, so the limit holds as before
    /// (`tests::limits_are_respected`) and nothing else changes.
    fn arm_limits(&mut self) {
        let dt = self.cfg.dt;
        for jr in &self.joints {
            let JointHandle::Multibody(h) = jr.handle else {
                continue;
            };
            let Some((mb, id)) = self.world.multibody_joints.get_mut(h) else {
                continue;
            };
            let Some((q, dof)) = mb.link(id).map(|l| (l.joint.coords()[3], l.assembly_id())) else {
                continue;
            };
            let rate = mb
                .generalized_velocity()
                .get(dof)
                .map_or(f64::INFINITY, |w| w.abs());
            let margin = LIMIT_ARM_RAD + 4.0 * rate * dt;
            // A non-finite state arms it (the divergence check reports the state).
            let near = !(q - jr.lower > margin && jr.upper - q > margin);
            if let Some(link) = mb.link_mut(id) {
                let axes = &mut link.joint.data.limit_axes;
                if near != axes.contains(JointAxesMask::ANG_X) {
                    axes.set(JointAxesMask::ANG_X, near);
                }
            }
        }
    }

    /// Gives link `link`'s contacts with the object a soft finger's pad (`None`: a hard
    /// finger again), relaxed (module `sim::torsion`, private: [`TorsionSpring`](super::TorsionSpring)).
    pub fn set_torsion(
        &mut self,
        link: usize,
        spring: Option<super::torsion::TorsionSpring>,
    ) -> Result<(), SimError> {
        if link >= self.links.len() {
            return Err(SimError::InvalidInput {
                what: "torsion link".into(),
                value: link as f64,
                reason: "no such link",
            });
        }
        if let Some(s) = &spring {
            s.validate()?;
        }
        self.torsion[link] = spring.map(super::torsion::TorsionState::new);
        Ok(())
    }

    /// What link `link`'s pad did at the last step (`None` without a pad).
    pub fn torsion(&self, link: usize) -> Option<super::torsion::TorsionReading> {
        let st = self.torsion.get(link)?.as_ref()?;
        Some(super::torsion::TorsionReading {
            moment: st.moment,
            normal_W: st.normal_W,
            limit: st.limit,
            twist: st.phi,
            sliding: st.sliding,
        })
    }

    /// The pads' moments for the coming step, from the last step's contacts and velocities
    /// ([`super::torsion`]): `m·n` on the object, `−m·n` on the link.
    fn apply_torsion(&mut self) {
        if self.torsion.iter().all(Option::is_none) {
            return;
        }
        let contacts = self.object_contact_points();
        let dt = self.cfg.dt;
        let w_obj = to_na(self.world.bodies[self.object_body].angvel());
        for l in 0..self.torsion.len() {
            let body = self.links[l].body;
            let Some(st) = self.torsion[l].as_mut() else {
                continue;
            };
            let (mut f_n, mut n) = (0.0, Vector3::zeros());
            // The link's contacts (its collider's `user_data` is its index) that push.
            let mine = contacts.iter().filter(|(tag, _)| *tag == l as u128);
            for c in mine.flat_map(|(_, points)| points) {
                let push = -c.force_on_object_W.dot(&c.n_W);
                if push > 0.0 {
                    f_n += push;
                    n += c.n_W.into_inner() * push;
                }
            }
            if f_n <= 0.0 || n.norm() == 0.0 {
                st.release();
                continue;
            }
            let n = n.normalize();
            let w_rel = (w_obj - to_na(self.world.bodies[body].angvel())).dot(&n);
            let m = st.advance(n, f_n, w_rel, dt);
            if m != 0.0 {
                self.world.bodies[self.object_body].add_torque(v(&(n * m)), true);
                self.world.bodies[body].add_torque(v(&(-n * m)), true);
            }
        }
    }

    fn check_divergence(&self) -> Result<(), SimError> {
        let bodies = self
            .links
            .iter()
            .map(|l| (l.name.as_str(), l.body))
            .chain(std::iter::once(("object", self.object_body)));
        for (name, h) in bodies {
            let rb = &self.world.bodies[h];
            let x = rb.position();
            let reason = if !(x.translation.is_finite() && x.rotation.is_finite()) {
                Some("non-finite pose".to_string())
            } else {
                let (lv, av) = (rb.linvel().length(), rb.angvel().length());
                if lv.is_nan() || lv > self.cfg.max_linear_speed {
                    Some(format!("speed {lv} m/s"))
                } else if av.is_nan() || av > self.cfg.max_angular_speed {
                    Some(format!("angular speed {av} rad/s"))
                } else {
                    None
                }
            };
            if let Some(reason) = reason {
                return Err(SimError::Diverged {
                    step: self.steps,
                    body: name.to_string(),
                    reason,
                });
            }
        }
        Ok(())
    }

    // ----------------------------------------------------------------------------------------
    // Palm and links
    // ----------------------------------------------------------------------------------------

    /// Moves the palm to `X_WH` at the next step (it stays there afterwards). With
    /// [`JointModel::Multibody`] the palm is fixed and the hand is moved by a pose update (the
    /// joint angles are kept; no velocity is imparted); with impulse joints it is kinematic
    /// and moves over the step. A jump is an impact: ramp the pose.
    pub fn set_palm_pose(&mut self, X_WH: &Isometry3<f64>) -> Result<(), SimError> {
        check_pose("X_WH", X_WH)?;
        self.palm_target = pose(X_WH);
        Ok(())
    }

    /// `X_WL` for every link, in spec link order (the link frame, not the centre of mass).
    pub fn link_poses(&self) -> Vec<Isometry3<f64>> {
        self.links
            .iter()
            .map(|l| iso(self.world.bodies[l.body].position()))
            .collect()
    }

    // ----------------------------------------------------------------------------------------
    // Object
    // ----------------------------------------------------------------------------------------

    /// The object's pose `X_WO`.
    pub fn object_pose(&self) -> Isometry3<f64> {
        iso(self.world.bodies[self.object_body].position())
    }

    /// The object's velocity twist in W about O's origin: `rotation` = ω (rad/s),
    /// `translation` = velocity of O's origin (m/s).
    pub fn object_velocity(&self) -> Twist {
        let x = self.object_pose();
        let o = Point3::from(x.translation.vector);
        Twist::new(
            to_na(self.world.bodies[self.object_body].angvel()),
            self.velocity_of(self.object_body, &(x * self.object.com_O), &o),
        )
    }

    /// Whether the object is currently kinematic.
    pub fn object_is_kinematic(&self) -> bool {
        self.world.bodies[self.object_body].is_kinematic()
    }

    /// Switches the object between dynamic and kinematic (position-based) without moving it.
    /// Going kinematic, its target becomes its current pose; going dynamic, its velocity is
    /// zeroed.
    pub fn set_object_kinematic(&mut self, kinematic: bool) {
        let current = self.body_pose(self.object_body);
        let rb = &mut self.world.bodies[self.object_body];
        if kinematic {
            rb.set_body_type(RigidBodyType::KinematicPositionBased, true);
            rb.set_linvel(Vector::ZERO, true);
            rb.set_angvel(Vector::ZERO, true);
            self.object_target = current;
        } else {
            rb.set_body_type(RigidBodyType::Dynamic, true);
            rb.set_linvel(Vector::ZERO, true);
            rb.set_angvel(Vector::ZERO, true);
        }
    }

    /// Constrains the object to move in the plane normal to `normal_O` (a planar object,
    /// thesis Ch. 2–3, on a frictionless table): no translation along the normal, no rotation
    /// about the two axes in the plane; nothing while it is kinematic. Rapier locks world axes,
    /// so at the current pose the normal must lie along a world axis, within
    /// [`PLANE_ALIGNMENT_TOL`]. The object's inertia about its centre must have no products
    /// coupling the normal with the plane (an extruded shape's has none), or the locked
    /// dynamics are not the planar ones.
    pub fn set_object_planar(&mut self, normal_O: &Vector3<f64>) -> Result<(), SimError> {
        let n = self.object_pose().rotation * normal_O;
        let Some(k) = world_axis(&n) else {
            return Err(SimError::InvalidInput {
                what: "planar object's normal in W".into(),
                value: n.amax(),
                reason: "must lie along a world axis (Rapier locks world axes)",
            });
        };
        use rapier3d_f64::prelude::LockedAxes;
        let translation = [
            LockedAxes::TRANSLATION_LOCKED_X,
            LockedAxes::TRANSLATION_LOCKED_Y,
            LockedAxes::TRANSLATION_LOCKED_Z,
        ];
        let rotation = [
            LockedAxes::ROTATION_LOCKED_X,
            LockedAxes::ROTATION_LOCKED_Y,
            LockedAxes::ROTATION_LOCKED_Z,
        ];
        let mut locked = translation[k];
        for (a, r) in rotation.into_iter().enumerate() {
            if a != k {
                locked |= r;
            }
        }
        self.world.bodies[self.object_body].set_locked_axes(locked, true);
        Ok(())
    }

    /// The pose the kinematic object reaches at the end of the next step (and holds after).
    /// Ignored while the object is dynamic. A jump is an impact: ramp it.
    pub fn set_object_target_pose(&mut self, X_WO: &Isometry3<f64>) -> Result<(), SimError> {
        check_pose("X_WO", X_WO)?;
        self.object_target = pose(X_WO);
        Ok(())
    }

    /// Adds an external wrench on the object for the next step only; `wrench.moment` is about
    /// the world point `about_W`, both in W. No effect while the object is kinematic.
    pub fn apply_object_wrench(
        &mut self,
        wrench: &Wrench,
        about_W: &Point3<f64>,
    ) -> Result<(), SimError> {
        check_finite("wrench.force", wrench.force.as_slice())?;
        check_finite("wrench.moment", wrench.moment.as_slice())?;
        check_finite("about_W", about_W.coords.as_slice())?;
        // Rapier's world centre of mass is only refreshed during a step: use the spec's.
        let com = self.object_pose() * self.object.com_O;
        // The same wrench about the centre of mass: m_c = m_a + (a − c) × f.
        let m_com = wrench.moment + (about_W - com).cross(&wrench.force);
        let rb = &mut self.world.bodies[self.object_body];
        rb.add_force(v(&wrench.force), true);
        rb.add_torque(v(&m_com), true);
        Ok(())
    }

    /// The object's mass properties as given (mass kg, centre of mass in O, inertia in O).
    pub fn object_spec(&self) -> &ObjectSpec {
        &self.object
    }

    /// World centre of mass and world rotational inertia of link `l` (for effective masses).
    pub(crate) fn link_world_inertia(
        &self,
        l: usize,
    ) -> (f64, Point3<f64>, nalgebra::Matrix3<f64>) {
        let link = &self.links[l];
        let x = iso(self.world.bodies[link.body].position());
        let r = x.rotation.to_rotation_matrix();
        (
            link.mass,
            x * link.com_L,
            r.matrix() * link.inertia_L * r.matrix().transpose(),
        )
    }

    pub(crate) fn object_world_inertia(&self) -> (f64, Point3<f64>, nalgebra::Matrix3<f64>) {
        let x = self.object_pose();
        let r = x.rotation.to_rotation_matrix();
        (
            self.object.mass,
            x * self.object.com_O,
            r.matrix() * self.object.inertia_O * r.matrix().transpose(),
        )
    }

    pub(crate) fn link_is_dynamic(&self, l: usize) -> bool {
        self.world.bodies[self.links[l].body].is_dynamic()
    }

    /// Velocity of the material point at `p_W` of body `h` whose centre of mass is at `com_W`:
    /// `v_c + ω × (p − c)` (Rapier's `linvel` is the centre-of-mass velocity).
    pub(crate) fn velocity_of(
        &self,
        h: RigidBodyHandle,
        com_W: &Point3<f64>,
        p_W: &Point3<f64>,
    ) -> Vector3<f64> {
        let rb = &self.world.bodies[h];
        to_na(rb.linvel()) + to_na(rb.angvel()).cross(&(p_W - com_W))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::fixtures::{palm, three_finger_hand};
    use crate::sim::spec::{JointSpec, LinkSpec, ShapeSpec};
    use nalgebra::{Matrix3, Translation3, UnitQuaternion};

    fn no_gravity() -> SimConfig {
        SimConfig {
            gravity_W: Vector3::zeros(),
            ..SimConfig::default()
        }
    }

    /// A cube far from the hand (never touched).
    fn far_cube() -> ObjectSpec {
        ObjectSpec::cuboid(
            Vector3::repeat(0.02),
            0.1,
            Isometry3::translation(1.0, 1.0, 1.0),
        )
    }

    /// Palm + one link on a z hinge at the palm origin; COM at `(d, 0, 0)`, inertia `i_com`
    /// about the COM (z axis), mass `m`.
    fn single_link(
        m: f64,
        d: f64,
        i_com: f64,
        lower: f64,
        upper: f64,
        damping: f64,
    ) -> ArticulationSpec {
        ArticulationSpec {
            links: vec![
                palm(vec![]),
                LinkSpec {
                    name: "link".into(),
                    mass: m,
                    com_L: Point3::new(d, 0.0, 0.0),
                    inertia_L: Matrix3::from_diagonal(&Vector3::new(i_com, i_com, i_com)),
                    shapes: vec![],
                    finger: Some(0),
                    is_fingertip: false,
                },
            ],
            joints: vec![JointSpec {
                name: "hinge".into(),
                parent: 0,
                child: 1,
                X_PJ: Isometry3::new(
                    Vector3::new(0.01, -0.02, 0.03),
                    Vector3::new(0.3, -0.2, 0.1),
                ),
                axis_J: Vector3::z_axis(),
                lower,
                upper,
                damping,
            }],
        }
    }

    /// θ̈ = τ/I about the joint (I = I_com + m·d²), both signs: the velocity after n steps is
    /// α·n·dt and the angle follows the semi-implicit Euler sum α·dt²·n(n+1)/2, to 1%.
    #[test]
    fn joint_torque_gives_angular_acceleration() {
        let (m, d, i_com) = (0.01, 0.02, 2e-5);
        let i_joint = i_com + m * d * d;
        for tau in [1e-3, -2e-3] {
            let spec = single_link(m, d, i_com, -3.0, 3.0, 0.0);
            let mut sim =
                Sim::new(no_gravity(), &spec, Isometry3::identity(), &far_cube()).unwrap();
            let n = 100;
            for _ in 0..n {
                sim.set_joint_torques(&[tau]).unwrap();
                sim.step().unwrap();
            }
            let alpha = tau / i_joint;
            let dt = sim.config().dt;
            let w = sim.joint_velocities()[0];
            let q = sim.joint_positions()[0];
            let w_ref = alpha * n as f64 * dt;
            let q_ref = alpha * dt * dt * (n * (n + 1)) as f64 / 2.0;
            assert!(
                (w - w_ref).abs() < 0.01 * w_ref.abs(),
                "τ {tau}: θ̇ {w} vs τt/I {w_ref}"
            );
            assert!(
                (q - q_ref).abs() < 0.01 * q_ref.abs(),
                "τ {tau}: θ {q} vs {q_ref}"
            );
        }
    }

    /// Torques are one-step inputs: without a new call the link coasts at constant speed.
    #[test]
    fn joint_torques_do_not_accumulate() {
        let spec = single_link(0.01, 0.0, 2e-5, -3.0, 3.0, 0.0);
        let mut sim = Sim::new(no_gravity(), &spec, Isometry3::identity(), &far_cube()).unwrap();
        sim.set_joint_torques(&[1e-3]).unwrap();
        sim.step().unwrap();
        let w1 = sim.joint_velocities()[0];
        for _ in 0..10 {
            sim.step().unwrap();
        }
        let w2 = sim.joint_velocities()[0];
        assert!(
            (w1 - 0.05).abs() < 1e-6,
            "one-step θ̇ {w1} vs τ dt / I = 0.05"
        );
        assert!((w2 - w1).abs() < 1e-9 * w1, "coasting θ̇ {w2} vs {w1}");
    }

    /// The angle readout equals the teleported configuration, and link poses equal the
    /// forward kinematics X_WC = X_WP·X_PJ·Rot(a, θ) computed here with nalgebra.
    #[test]
    fn teleport_and_readout_agree_with_forward_kinematics() {
        let spec = three_finger_hand(0.05);
        let X_WH = Isometry3::new(Vector3::new(0.1, 0.2, -0.05), Vector3::new(0.2, 0.1, -0.4));
        let mut sim = Sim::new(no_gravity(), &spec, X_WH, &far_cube()).unwrap();
        let q: Vec<f64> = (0..9).map(|j| -1.2 + 0.29 * j as f64).collect();
        sim.set_joint_positions(&q).unwrap();
        let got = sim.joint_positions();
        for (j, (a, b)) in got.iter().zip(&q).enumerate() {
            assert!((a - b).abs() < 1e-12, "joint {j}: read {a} vs set {b}");
        }
        let mut X_WL = vec![X_WH; spec.links.len()];
        // The fixture lists every parent before its children.
        for (j, js) in spec.joints.iter().enumerate() {
            X_WL[js.child] =
                X_WL[js.parent] * js.X_PJ * UnitQuaternion::from_axis_angle(&js.axis_J, q[j]);
        }
        for (l, (a, b)) in sim.link_poses().iter().zip(&X_WL).enumerate() {
            let e = (a.to_homogeneous() - b.to_homogeneous()).amax();
            assert!(e < 1e-12, "link {l}: pose error {e}");
        }
        // Out-of-limit and wrong-length inputs are errors.
        let mut bad = q.clone();
        bad[4] = 2.0;
        assert!(matches!(
            sim.set_joint_positions(&bad),
            Err(SimError::InvalidInput { ref what, .. }) if what == "q[4]"
        ));
        assert!(matches!(
            sim.set_joint_positions(&q[..3]),
            Err(SimError::WrongLength {
                got: 3,
                expected: 9,
                ..
            })
        ));
        // At rest without torques or gravity the configuration holds.
        for _ in 0..20 {
            sim.step().unwrap();
        }
        for (j, (a, b)) in sim.joint_positions().iter().zip(&q).enumerate() {
            assert!((a - b).abs() < 1e-9, "joint {j} drifted: {a} vs {b}");
        }
    }

    /// A large torque drives the joint to its limit and not (materially) past it, with both
    /// joint models.
    #[test]
    fn limits_are_respected() {
        // Measured overshoot: ≈15% of one step's travel with impulse joints at 4 substeps (≈30%
        // at 2), ≈30% with the multibody at the default 2 substeps.
        for (joints, substeps, bound) in [
            (JointModel::Impulse, 4, 0.25),
            (JointModel::Multibody, 2, 0.4),
        ] {
            limits_case(joints, substeps, bound);
        }
    }

    fn limits_case(joints: JointModel, substeps: usize, bound: f64) {
        let spec = single_link(0.01, 0.02, 2e-6, -0.3, 0.5, 1e-4);
        let cfg = SimConfig {
            joints,
            substeps,
            ..no_gravity()
        };
        let mut sim = Sim::new(cfg, &spec, Isometry3::identity(), &far_cube()).unwrap();
        for (tau, limit) in [(0.005, 0.5), (-0.005, -0.3)] {
            let mut extreme: f64 = 0.0;
            let mut w_max: f64 = 0.0;
            for _ in 0..400 {
                sim.set_joint_torques(&[tau]).unwrap();
                sim.step().unwrap();
                let q = sim.joint_positions()[0];
                extreme = if tau > 0.0 {
                    extreme.max(q)
                } else {
                    extreme.min(q)
                };
                w_max = w_max.max(sim.joint_velocities()[0].abs());
            }
            let q = sim.joint_positions()[0];
            assert!(
                (q - limit).abs() < 2e-3,
                "τ {tau}: rests at {q}, limit {limit}"
            );
            // The limit is not speculative: an impact overshoots by a fraction of one step's
            // travel.
            let travel = w_max * sim.config().dt;
            assert!(
                (extreme - limit) * tau.signum() < bound * travel,
                "{joints:?} τ {tau}: overshoot to {extreme}, limit {limit}, step travel {travel}"
            );
        }
    }

    /// High-gain PD on a very light link (ω·dt = √(kp/I)·dt ≈ 3.2, above the explicit bound 2):
    /// the implicit position servo converges; the same law applied as explicit torques does not.
    #[test]
    fn implicit_position_servo_is_stable_where_explicit_pd_is_not() {
        let (i, kp, kd) = (1e-7, 1.0, 1e-4);
        let spec = single_link(1e-3, 0.0, i, -1.5, 1.5, 0.0);
        let target = 0.3;
        let dt = SimConfig::default().dt;
        assert!(
            (kp / i).sqrt() * dt > 2.0,
            "test must be above the explicit bound"
        );

        let mut sim = Sim::new(no_gravity(), &spec, Isometry3::identity(), &far_cube()).unwrap();
        sim.set_joint_position_targets(&[target], kp, kd).unwrap();
        let mut max_abs: f64 = 0.0;
        for _ in 0..200 {
            sim.step().unwrap();
            max_abs = max_abs.max(sim.joint_positions()[0].abs());
        }
        let q = sim.joint_positions()[0];
        assert!(
            (q - target).abs() < 1e-6,
            "implicit servo ends at {q}, target {target}"
        );
        assert!(
            max_abs < 1.5 * target,
            "implicit servo overshoots to {max_abs}"
        );

        let mut sim = Sim::new(no_gravity(), &spec, Isometry3::identity(), &far_cube()).unwrap();
        let mut worst: f64 = 0.0;
        for _ in 0..200 {
            let (q, w) = (sim.joint_positions()[0], sim.joint_velocities()[0]);
            sim.set_joint_torques(&[kp * (target - q) - kd * w])
                .unwrap();
            if sim.step().is_err() {
                worst = f64::INFINITY;
                break;
            }
            worst = (sim.joint_positions()[0] - target).abs();
        }
        assert!(
            worst > 0.05,
            "explicit PD unexpectedly converged (final error {worst})"
        );
    }

    /// Position-servo gains are in N·m/rad: a constant torque τ offsets the equilibrium by τ/kp.
    #[test]
    fn position_servo_gain_is_force_based() {
        let spec = single_link(0.01, 0.02, 2e-6, -1.5, 1.5, 1e-3);
        let mut sim = Sim::new(no_gravity(), &spec, Isometry3::identity(), &far_cube()).unwrap();
        let (kp, tau) = (0.5, 0.01);
        sim.set_joint_position_targets(&[0.0], kp, 1e-3).unwrap();
        for _ in 0..1000 {
            sim.set_joint_torques(&[tau]).unwrap();
            sim.step().unwrap();
        }
        let q = sim.joint_positions()[0];
        assert!(
            (q - tau / kp).abs() < 0.01 * tau / kp,
            "offset {q} vs τ/kp {}",
            tau / kp
        );
        // Back to torque mode: the servo no longer pulls.
        sim.clear_joint_position_targets();
        for _ in 0..100 {
            sim.set_joint_torques(&[tau]).unwrap();
            sim.step().unwrap();
        }
        assert!(
            sim.joint_positions()[0] > 2.0 * tau / kp,
            "servo still active"
        );
    }

    /// Joint damping with c·dt/I = 10 (explicit bound 2): the speed decays monotonically,
    /// without sign flips, at the implicit-Euler rate.
    #[test]
    fn joint_damping_is_implicit() {
        let (i, c) = (1e-7, 1e-3);
        let spec = single_link(1e-3, 0.0, i, -3.0, 3.0, c);
        let mut sim = Sim::new(no_gravity(), &spec, Isometry3::identity(), &far_cube()).unwrap();
        sim.set_joint_torques(&[1e-5]).unwrap();
        sim.step().unwrap();
        let w0 = sim.joint_velocities()[0];
        assert!(w0 > 0.0);
        let mut prev = w0;
        for _ in 0..20 {
            sim.step().unwrap();
            let w = sim.joint_velocities()[0];
            if prev < 1e-12 * w0 {
                break; // rounding level
            }
            assert!(w >= 0.0 && w < prev, "damped speed went from {prev} to {w}");
            prev = w;
        }
        assert!(prev < 1e-6 * w0, "speed {prev} did not decay from {w0}");
    }

    /// Torque transmission through loaded fingers (issue #5): the three-finger hand closes with
    /// constant joint torques on a held (kinematic) cube and comes to rest; then, for every
    /// joint, the moment of the contact forces on the links distal to it about its axis equals
    /// its torque — the static equilibrium of the distal subchain, `τ_j = Σ ((p − o_j) × f)·a_j`
    /// (no gravity), independent of how the contact forces are split. At the default
    /// (multibody, 2 × 4) every joint transmits its torque to 1e-4 and the fingers are at rest;
    /// impulse joints at 4 substeps × 1 sweep leak ≥ 0.1% at some joint and creep (measured:
    /// default 4e-6 and 3e-12 rad/s; impulse 4 × 1 2.8e-2 and 6e-2 rad/s).
    #[test]
    fn loaded_fingers_transmit_their_joint_torques() {
        let run = |cfg: SimConfig| {
            let spec = three_finger_hand(0.045);
            let cube = ObjectSpec::cuboid(
                Vector3::repeat(0.02),
                0.1,
                Isometry3::translation(0.0, 0.0, 0.0255),
            );
            let mut sim = Sim::new(cfg, &spec, Isometry3::identity(), &cube).unwrap();
            sim.set_object_kinematic(true);
            let tau = [0.02, 0.01, 0.005].repeat(3);
            for _ in 0..1500 {
                sim.set_joint_torques(&tau).unwrap();
                sim.step().unwrap();
            }
            let cs = sim.contacts();
            assert!(cs.len() >= 3, "the fingers must touch the cube");
            let poses = sim.link_poses();
            let mut worst: f64 = 0.0;
            for (j, js) in spec.joints.iter().enumerate() {
                let X_WJ = poses[js.parent] * js.X_PJ;
                let o = Point3::from(X_WJ.translation.vector);
                let a = X_WJ.rotation * js.axis_J.into_inner();
                // The fixture's fingers are chains: the links distal to joint j are the child
                // and its descendants, down to the tip.
                let finger = spec.links[js.child].finger;
                let distal = |l: usize| l >= js.child && spec.links[l].finger == finger;
                let m: f64 = cs
                    .iter()
                    .filter(|c| distal(c.link))
                    .map(|c| (c.p_W - o).cross(&c.force_on_object_W).dot(&a))
                    .sum();
                worst = worst.max(((m - tau[j]) / tau[j]).abs());
            }
            let speed = sim
                .joint_velocities()
                .iter()
                .fold(0.0_f64, |s, w| s.max(w.abs()));
            (worst, speed)
        };
        let default = run(no_gravity());
        assert!(
            default.0 < 1e-4 && default.1 < 1e-6,
            "default: torque residual {:e}, joint speed {:e} rad/s",
            default.0,
            default.1
        );
        let impulse = run(SimConfig {
            joints: JointModel::Impulse,
            substeps: 4,
            pgs_iterations: 1,
            ..no_gravity()
        });
        assert!(
            impulse.0 > 1e-3,
            "impulse 4×1 was measured to leak: torque residual {:e}, joint speed {:e} rad/s",
            impulse.0,
            impulse.1
        );
    }

    /// Two identical runs of the hand closing on a falling cube give bit-identical states.
    #[test]
    fn stepping_is_deterministic() {
        let run = || {
            let spec = three_finger_hand(0.045);
            let cube = ObjectSpec::cuboid(
                Vector3::repeat(0.02),
                0.1,
                Isometry3::translation(0.0, 0.0, 0.03),
            );
            let mut sim =
                Sim::new(SimConfig::default(), &spec, Isometry3::identity(), &cube).unwrap();
            let tau = [0.02, 0.01, 0.005].repeat(3);
            for _ in 0..1000 {
                sim.set_joint_torques(&tau).unwrap();
                sim.step().unwrap();
            }
            let mut poses = sim.link_poses();
            poses.push(sim.object_pose());
            (poses, sim.contacts().len())
        };
        let (a, na) = run();
        let (b, nb) = run();
        assert!(na > 0, "the scene must be in contact");
        assert_eq!(na, nb);
        for (k, (x, y)) in a.iter().zip(&b).enumerate() {
            assert_eq!(x.to_homogeneous(), y.to_homogeneous(), "body {k} differs");
        }
    }

    /// A copy taken in contact continues bit-identically to the original, and leaves it
    /// untouched.
    #[test]
    fn a_copy_continues_bit_identically() {
        let spec = three_finger_hand(0.045);
        let cube = ObjectSpec::cuboid(
            Vector3::repeat(0.02),
            0.1,
            Isometry3::translation(0.0, 0.0, 0.03),
        );
        let mut sim = Sim::new(SimConfig::default(), &spec, Isometry3::identity(), &cube).unwrap();
        let tau = [0.02, 0.01, 0.005].repeat(3);
        let run = |sim: &mut Sim, steps: usize| {
            for _ in 0..steps {
                sim.set_joint_torques(&tau).unwrap();
                sim.step().unwrap();
            }
        };
        run(&mut sim, 600);
        assert!(
            !sim.contacts().is_empty(),
            "the copy must be taken in contact"
        );
        let mut copy = sim.clone();
        assert_eq!(copy.steps(), sim.steps());
        run(&mut sim, 400);
        run(&mut copy, 400);
        let state = |s: &Sim| {
            let mut poses = s.link_poses();
            poses.push(s.object_pose());
            let v = s.object_velocity();
            (poses, v.translation, v.rotation, s.contacts())
        };
        let (a, va, wa, ca) = state(&sim);
        let (b, vb, wb, cb) = state(&copy);
        for (k, (x, y)) in a.iter().zip(&b).enumerate() {
            assert_eq!(x.to_homogeneous(), y.to_homogeneous(), "body {k} differs");
        }
        assert_eq!((va, wa), (vb, wb));
        assert_eq!(ca, cb);
        assert_eq!(sim.joint_positions(), copy.joint_positions());
    }

    /// A planar object pushed out of its plane (a wrench with every component) moves only in
    /// it; a plane whose normal is not along a world axis is refused.
    #[test]
    fn a_planar_object_stays_in_its_plane() {
        let spec = ArticulationSpec {
            links: vec![palm(vec![])],
            joints: vec![],
        };
        // O's z along world −y: the plane is world x–z.
        let X0 = Isometry3::from_parts(
            Translation3::new(0.0, 0.0, 0.1),
            UnitQuaternion::from_euler_angles(std::f64::consts::FRAC_PI_2, 0.3, 0.0),
        );
        let cube = ObjectSpec::cuboid(Vector3::repeat(0.02), 0.1, X0);
        let mut sim = Sim::new(no_gravity(), &spec, Isometry3::identity(), &cube).unwrap();
        sim.set_object_planar(&Vector3::z()).unwrap();
        let push = Wrench::new(Vector3::new(0.1, 0.2, 0.3), Vector3::new(1e-3, 2e-3, 3e-3));
        for _ in 0..100 {
            let c = sim.object_pose() * Point3::new(0.005, 0.0, 0.0);
            sim.apply_object_wrench(&push, &c).unwrap();
            sim.step().unwrap();
        }
        let X = sim.object_pose();
        let moved = X.translation.vector - X0.translation.vector;
        assert!(
            moved.x > 1e-3 && moved.z > 1e-3,
            "it moves in the plane: {moved:?}"
        );
        assert_eq!(moved.y, 0.0, "not along the normal");
        let turn = (X0.rotation.inverse() * X.rotation).scaled_axis();
        assert!(turn.z.abs() > 1e-2, "it turns about the normal: {turn:?}");
        let normal_W = X.rotation * Vector3::z();
        assert!(
            (normal_W + Vector3::y()).norm() < 1e-12,
            "the normal stays: {normal_W:?}"
        );
        let tilted = Isometry3::from_parts(
            Translation3::new(0.0, 0.0, 0.1),
            UnitQuaternion::from_euler_angles(0.3, 0.0, 0.0),
        );
        let cube = ObjectSpec::cuboid(Vector3::repeat(0.02), 0.1, tilted);
        let mut sim = Sim::new(no_gravity(), &spec, Isometry3::identity(), &cube).unwrap();
        assert!(matches!(
            sim.set_object_planar(&Vector3::z()),
            Err(SimError::InvalidInput { .. })
        ));
    }

    /// Kinematic object: follows its target exactly; switching back to dynamic keeps the pose
    /// and zeroes the velocity.
    #[test]
    fn object_kinematic_path() {
        let spec = ArticulationSpec {
            links: vec![palm(vec![])],
            joints: vec![],
        };
        let X0 = Isometry3::translation(0.0, 0.0, 0.1);
        let cube = ObjectSpec::cuboid(Vector3::repeat(0.02), 0.1, X0);
        let mut sim = Sim::new(SimConfig::default(), &spec, Isometry3::identity(), &cube).unwrap();
        sim.set_object_kinematic(true);
        assert!(sim.object_is_kinematic());
        for k in 1..=100 {
            let s = k as f64 / 100.0;
            let X = Isometry3::from_parts(
                Translation3::new(2e-5 * s, 0.0, 0.1),
                UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 4e-4 * s),
            );
            sim.set_object_target_pose(&X).unwrap();
            sim.step().unwrap();
            let e = (sim.object_pose().to_homogeneous() - X.to_homogeneous()).amax();
            assert!(e < 1e-15, "step {k}: kinematic pose error {e}");
        }
        // Held (gravity acts on nothing kinematic).
        let held = sim.object_pose();
        sim.step().unwrap();
        assert_eq!(sim.object_pose(), held);
        sim.set_object_kinematic(false);
        let v = sim.object_velocity();
        assert_eq!((v.rotation.norm(), v.translation.norm()), (0.0, 0.0));
        assert_eq!(sim.object_pose(), held);
        sim.step().unwrap();
        let vz = sim.object_velocity().translation.z;
        assert!((vz + 9.81e-3).abs() < 1e-9, "falls again: v_z {vz}");
    }

    /// An external wrench about an arbitrary point changes the momentum by W·dt:
    /// Δv = f·dt/m, Δω = I_W⁻¹·(m_a + (a − c) × f)·dt.
    #[test]
    fn object_wrench_changes_momentum() {
        let spec = ArticulationSpec {
            links: vec![palm(vec![])],
            joints: vec![],
        };
        let X_WO = Isometry3::new(Vector3::new(0.0, 0.0, 0.5), Vector3::new(0.3, 0.2, 0.1));
        let mut cube = ObjectSpec::cuboid(Vector3::new(0.02, 0.03, 0.04), 0.2, X_WO);
        cube.com_O = Point3::new(0.001, -0.002, 0.003);
        let mut sim = Sim::new(no_gravity(), &spec, Isometry3::identity(), &cube).unwrap();
        let a = Point3::new(0.01, 0.02, 0.49);
        let w = Wrench::new(Vector3::new(0.3, -0.2, 1.0), Vector3::new(1e-3, 0.0, -2e-3));
        sim.apply_object_wrench(&w, &a).unwrap();
        sim.step().unwrap();
        let dt = sim.config().dt;
        let c = X_WO * cube.com_O;
        let r = X_WO.rotation.to_rotation_matrix();
        let i_w = r.matrix() * cube.inertia_O * r.matrix().transpose();
        let dw = i_w.try_inverse().unwrap() * (w.moment + (a - c).cross(&w.force)) * dt;
        let v = sim.object_velocity();
        // 1e-4: Rapier integrates the gyroscopic term ω × Iω while ω grows within the step.
        assert!(
            (v.rotation - dw).norm() < 1e-4 * dw.norm(),
            "Δω {} vs {}",
            v.rotation,
            dw
        );
        // Velocity of O's origin = v_com + ω × (o − c).
        let X1 = sim.object_pose();
        let dv = w.force * dt / cube.mass
            + v.rotation
                .cross(&(X1.translation.vector - (X1 * cube.com_O).coords));
        assert!(
            (v.translation - dv).norm() < 1e-4 * dv.norm(),
            "Δv {} vs {}",
            v.translation,
            dv
        );
        // One step only.
        sim.step().unwrap();
        let v2 = sim.object_velocity();
        assert!(
            (v2.rotation - v.rotation).norm() < 1e-3 * dw.norm(),
            "ω changed without wrench"
        );
    }

    /// A speed above the configured bound is reported, naming the body.
    #[test]
    fn divergence_is_detected() {
        let spec = ArticulationSpec {
            links: vec![palm(vec![])],
            joints: vec![],
        };
        let cfg = SimConfig {
            max_linear_speed: 0.015,
            ..SimConfig::default()
        };
        let cube = ObjectSpec::cuboid(
            Vector3::repeat(0.02),
            0.1,
            Isometry3::translation(0.0, 0.0, 1.0),
        );
        let mut sim = Sim::new(cfg, &spec, Isometry3::identity(), &cube).unwrap();
        sim.step().unwrap(); // 9.8 mm/s
        match sim.step() {
            Err(SimError::Diverged { step, body, .. }) => {
                assert_eq!((step, body.as_str()), (2, "object"))
            }
            other => panic!("expected Diverged, got {other:?}"),
        }
    }

    /// Hand links never collide with one another: two overlapping fingertip spheres stay put.
    #[test]
    fn links_do_not_collide_with_each_other() {
        let tip = |name: &str| LinkSpec {
            name: name.into(),
            mass: 0.01,
            com_L: Point3::origin(),
            inertia_L: Matrix3::from_diagonal_element(1e-6),
            shapes: vec![ShapeSpec {
                X_LS: Isometry3::translation(0.03, 0.0, 0.0),
                shape: Primitive::Sphere { radius: 0.01 },
            }],
            finger: Some(0),
            is_fingertip: true,
        };
        let joint = |child: usize| JointSpec {
            name: format!("j{child}"),
            parent: 0,
            child,
            X_PJ: Isometry3::identity(),
            axis_J: Vector3::z_axis(),
            lower: -1.0,
            upper: 1.0,
            damping: 0.0,
        };
        let spec = ArticulationSpec {
            links: vec![palm(vec![]), tip("a"), tip("b")],
            joints: vec![joint(1), joint(2)],
        };
        let mut sim = Sim::new(no_gravity(), &spec, Isometry3::identity(), &far_cube()).unwrap();
        for _ in 0..50 {
            sim.step().unwrap();
        }
        assert_eq!(sim.joint_velocities(), vec![0.0, 0.0]);
        assert!(sim.contacts().is_empty());
    }

    /// Moving the kinematic palm along a ramp carries the fingers, held by their position
    /// servos (no gravity): every link ends at its pose relative to the palm to 1 µm.
    #[test]
    fn palm_motion_carries_the_fingers() {
        let spec = three_finger_hand(0.05);
        let mut sim = Sim::new(no_gravity(), &spec, Isometry3::identity(), &far_cube()).unwrap();
        let q: Vec<f64> = (0..9).map(|j| 0.1 * (j % 3) as f64).collect();
        sim.set_joint_positions(&q).unwrap();
        sim.set_joint_position_targets(&q, 1.0, 0.01).unwrap();
        let before = sim.link_poses();
        let n = 200;
        let end = Isometry3::new(
            Vector3::new(1e-3, -2e-3, 5e-4),
            Vector3::new(0.0, 0.0, 0.01),
        );
        for k in 1..=n {
            let s = k as f64 / n as f64;
            let X = Isometry3::new(end.translation.vector * s, end.rotation.scaled_axis() * s);
            sim.set_palm_pose(&X).unwrap();
            sim.step().unwrap();
        }
        for _ in 0..200 {
            sim.step().unwrap();
        }
        let after = sim.link_poses();
        let palm = after[0];
        assert!(
            (palm.to_homogeneous() - end.to_homogeneous()).amax() < 1e-12,
            "palm {palm}"
        );
        for l in 1..after.len() {
            let rel_before = before[l];
            let rel_after = palm.inverse() * after[l];
            let e = (rel_before.translation.vector - rel_after.translation.vector).norm();
            assert!(e < 1e-6, "link {l} moved {e} m relative to the palm");
        }
        for (j, (a, b)) in sim.joint_positions().iter().zip(&q).enumerate() {
            assert!((a - b).abs() < 1e-6, "joint {j}: {a} vs {b}");
        }
    }
}
