//! Fixtures: kinematic bodies of convex pieces that the object touches and the hand does not
//! (the hole of a peg insertion, thesis Fig. 3.7). A fixture is driven along a pose path like
//! the held object ([`Sim::set_fixture_target_pose`]); its contacts with the object are
//! reported apart from the hand's ([`Sim::fixture_contacts`]): they are the task's forces, not
//! the grasp's.

use super::convert::{p, pose, to_na, to_na_point};
use super::world::{FIXTURE_USER_DATA, G_FIXTURE, G_OBJECT, groups};
use super::{Sim, SimError};
use crate::screw::Wrench;
use nalgebra::{Isometry3, Point3, Unit, Vector3};
use rapier3d_f64::geometry::NEW_CONTACT_BIT;
use rapier3d_f64::math::{Pose, Vector};
use rapier3d_f64::prelude::{
    CoefficientCombineRule, ColliderBuilder, RigidBodyBuilder, RigidBodyHandle, SharedShape,
};
use rapier3d_f64::utils::OrthonormalBasis;

/// A fixture: convex pieces (each the hull of its points, in the fixture frame F) at `X_WF`.
#[derive(Debug, Clone, PartialEq)]
pub struct FixtureSpec {
    /// Convex pieces, each at least 4 non-coplanar points, in F, m.
    pub pieces_F: Vec<Vec<Point3<f64>>>,
    /// Initial pose, F in W.
    pub X_WF: Isometry3<f64>,
}

/// One contact between the object and a fixture over the last step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FixtureContact {
    /// The contact point on the object's surface, in W, m.
    pub p_W: Point3<f64>,
    /// The fixture's surface normal there, pointing at the object, in W.
    pub n_W: Unit<Vector3<f64>>,
    /// The force the fixture exerts on the object (impulse / dt), in W, N.
    pub force_on_object_W: Vector3<f64>,
}

#[derive(Debug, Clone)]
pub(crate) struct FixtureRt {
    pub(crate) body: RigidBodyHandle,
    pub(crate) target: Pose,
}

impl Sim {
    /// Adds a kinematic fixture touching the object only (not the hand); returns its index.
    /// The object's collider is widened to collide with fixtures.
    pub fn add_fixture(&mut self, spec: &FixtureSpec) -> Result<usize, SimError> {
        super::world::check_pose_pub("X_WF", &spec.X_WF)?;
        if spec.pieces_F.is_empty() {
            return Err(SimError::InvalidInput {
                what: "fixture.pieces_F".into(),
                value: 0.0,
                reason: "needs at least one convex piece",
            });
        }
        let mut shapes = Vec::with_capacity(spec.pieces_F.len());
        for (i, piece) in spec.pieces_F.iter().enumerate() {
            if piece.iter().any(|q| !q.coords.iter().all(|x| x.is_finite())) {
                return Err(SimError::InvalidInput {
                    what: format!("fixture.pieces_F[{i}]"),
                    value: f64::NAN,
                    reason: "points must be finite",
                });
            }
            let pts: Vec<Vector> = piece.iter().map(p).collect();
            let shape = SharedShape::convex_hull(&pts).ok_or_else(|| SimError::InvalidObject {
                field: format!("fixture.pieces_F[{i}]"),
                value: piece.len() as f64,
                reason: "the convex hull of this piece is degenerate",
            })?;
            shapes.push((Pose::IDENTITY, shape));
        }
        let id = self.fixtures.len();
        let body = self.world.insert_body(
            RigidBodyBuilder::kinematic_position_based()
                .pose(pose(&spec.X_WF))
                .can_sleep(false),
        );
        self.world.insert_collider(
            ColliderBuilder::compound(shapes)
                .friction(self.cfg.friction)
                .friction_combine_rule(CoefficientCombineRule::Max)
                .restitution(0.0)
                .collision_groups(groups(G_FIXTURE, G_OBJECT))
                .user_data(FIXTURE_USER_DATA - id as u128),
            Some(body),
        );
        let obj = &mut self.world.colliders[self.object_collider];
        let g = obj.collision_groups();
        obj.set_collision_groups(groups(g.memberships, g.filter | G_FIXTURE));
        self.fixtures.push(FixtureRt {
            body,
            target: pose(&spec.X_WF),
        });
        Ok(id)
    }

    fn fixture(&self, id: usize) -> Result<&FixtureRt, SimError> {
        self.fixtures.get(id).ok_or_else(|| SimError::InvalidInput {
            what: "fixture".into(),
            value: id as f64,
            reason: "no such fixture",
        })
    }

    /// The pose fixture `id` reaches at the end of the next step (and holds after). A jump is
    /// an impact: ramp it.
    pub fn set_fixture_target_pose(&mut self, id: usize, X_WF: &Isometry3<f64>) -> Result<(), SimError> {
        super::world::check_pose_pub("X_WF", X_WF)?;
        self.fixture(id)?;
        self.fixtures[id].target = pose(X_WF);
        Ok(())
    }

    /// Fixture `id`'s pose, F in W.
    pub fn fixture_pose(&self, id: usize) -> Result<Isometry3<f64>, SimError> {
        let body = self.fixture(id)?.body;
        Ok(super::convert::iso(self.world.bodies[body].position()))
    }

    /// Moves every fixture to its target over the coming step (called by [`Sim::step`]).
    pub(crate) fn drive_fixtures(&mut self) {
        for f in &self.fixtures {
            self.world.bodies[f.body].set_next_kinematic_position(f.target);
        }
    }

    /// The contacts between the object and fixture `id` over the last step.
    pub fn fixture_contacts(&self, id: usize) -> Result<Vec<FixtureContact>, SimError> {
        self.fixture(id)?;
        let tag = FIXTURE_USER_DATA - id as u128;
        let inv_dt = 1.0 / self.cfg.dt;
        let colliders = &self.world.colliders;
        let mut out = Vec::new();
        for pair in self.world.contact_pairs_with(self.object_collider) {
            let object_is_1 = pair.collider1 == self.object_collider;
            let other = if object_is_1 { pair.collider2 } else { pair.collider1 };
            let (Some(co_obj), Some(co_other)) =
                (colliders.get(self.object_collider), colliders.get(other))
            else {
                continue;
            };
            if co_other.user_data != tag {
                continue;
            }
            let X_W_obj = co_obj.position();
            for m in pair.solver_manifolds() {
                let normal = m.data.normal;
                let dir1 = -normal;
                let t1 = dir1.orthonormal_vector();
                let t2 = dir1.cross(t1);
                for sc in &m.data.solver_contacts {
                    let cid = (sc.contact_id[0] & !NEW_CONTACT_BIT) as usize;
                    let Some(pt) = m.points.get(cid) else {
                        continue;
                    };
                    let d = &pt.data;
                    if d.impulse == 0.0 && d.tangent_impulse[0] == 0.0 && d.tangent_impulse[1] == 0.0 {
                        continue;
                    }
                    // The impulse on collider 1 (Rapier's manifold normal points from 1 to 2).
                    let impulse1 = dir1 * d.impulse + t1 * d.tangent_impulse[0] + t2 * d.tangent_impulse[1];
                    let (f, n, local_p) = if object_is_1 {
                        (impulse1 * inv_dt, normal, pt.local_p1)
                    } else {
                        (-impulse1 * inv_dt, -normal, pt.local_p2)
                    };
                    out.push(FixtureContact {
                        p_W: to_na_point(X_W_obj * local_p),
                        // The object's outward normal, negated: the fixture's, at the object.
                        n_W: Unit::new_normalize(-to_na(n)),
                        force_on_object_W: to_na(f),
                    });
                }
            }
        }
        Ok(out)
    }

    /// The total wrench fixture `id` exerts on the object over the last step, moment about the
    /// world point `about_W`, in W.
    pub fn fixture_wrench(&self, id: usize, about_W: &Point3<f64>) -> Result<Wrench, SimError> {
        Ok(self
            .fixture_contacts(id)?
            .iter()
            .map(|c| Wrench::from_force_at(c.force_on_object_W, &Point3::from(c.p_W - about_W)))
            .sum())
    }
}
