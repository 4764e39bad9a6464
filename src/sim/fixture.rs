//! Fixtures: kinematic bodies of convex pieces that the object touches and the hand does not
//! (the hole of a peg insertion, thesis Fig. 3.7). A fixture is driven along a pose path like
//! the held object ([`Sim::set_fixture_target_pose`]); its contacts with the object are
//! reported apart from the hand's ([`Sim::fixture_contacts`]): they are the task's forces, not
//! the grasp's.

use super::convert::pose;
use super::world::{FIXTURE_USER_DATA, G_FIXTURE, G_OBJECT, groups};
use super::{Sim, SimError};
use crate::screw::Wrench;
use nalgebra::{Isometry3, Point3, Unit, Vector3};
use rapier3d_f64::math::{Pose, Vector};
use rapier3d_f64::prelude::{
    CoefficientCombineRule, ColliderBuilder, RigidBodyBuilder, RigidBodyHandle, SharedShape,
};

/// A fixture: convex pieces (each the hull of its points, in the fixture frame F) at `X_WF`.
#[derive(Debug, Clone, PartialEq)]
pub struct FixtureSpec {
    /// Convex pieces, each at least 4 non-coplanar points, in F, m.
    pub pieces_F: Vec<Vec<Point3<f64>>>,
    /// Initial pose, F in W.
    pub X_WF: Isometry3<f64>,
    /// The Coulomb coefficient between the object and the fixture (≥ 0). The object's
    /// collider carries the grasp's μ with the `Max` rule; the fixture's takes precedence with
    /// the geometric mean, its own coefficient chosen so that the pair has this one (0 when
    /// the grasp is frictionless: the mean of anything with 0).
    pub friction: f64,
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
    /// Signed distance at the step's collision detection (negative = penetration), m.
    pub separation: f64,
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
            if piece
                .iter()
                .any(|q| !q.coords.iter().all(|x| x.is_finite()))
            {
                return Err(SimError::InvalidInput {
                    what: format!("fixture.pieces_F[{i}]"),
                    value: f64::NAN,
                    reason: "points must be finite",
                });
            }
            // Rounded like the object (eroded, then the border radius added back): sharp
            // parallel edges otherwise meet in parry's "conformal" edge–edge manifolds with a
            // separation measured along the wrong axis (docs/simulation-fidelity.md).
            let r = self.cfg.round_radius;
            let pts: Vec<Vector> =
                super::hull::eroded_vertices(piece, r).map_err(|_| SimError::InvalidObject {
                    field: format!("fixture.pieces_F[{i}]"),
                    value: piece.len() as f64,
                    reason: "the piece is degenerate, or thinner than twice sim.round_radius",
                })?;
            let shape = if r > 0.0 {
                SharedShape::round_convex_hull(&pts, r)
            } else {
                SharedShape::convex_hull(&pts)
            };
            let shape = shape.ok_or_else(|| SimError::InvalidObject {
                field: format!("fixture.pieces_F[{i}]"),
                value: piece.len() as f64,
                reason: "the convex hull of this piece is degenerate",
            })?;
            shapes.push((Pose::IDENTITY, shape));
        }
        if !(spec.friction.is_finite() && spec.friction >= 0.0) {
            return Err(SimError::InvalidInput {
                what: "fixture.friction".into(),
                value: spec.friction,
                reason: "must be finite and ≥ 0",
            });
        }
        // √(μ_object · c) = friction.
        let c = if self.cfg.friction > 0.0 {
            spec.friction * spec.friction / self.cfg.friction
        } else {
            0.0
        };
        let id = self.fixtures.len();
        let body = self.world.insert_body(
            RigidBodyBuilder::kinematic_position_based()
                .pose(pose(&spec.X_WF))
                .can_sleep(false),
        );
        self.world.insert_collider(
            ColliderBuilder::compound(shapes)
                .friction(c)
                .friction_combine_rule(CoefficientCombineRule::GeometricMean)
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
    pub fn set_fixture_target_pose(
        &mut self,
        id: usize,
        X_WF: &Isometry3<f64>,
    ) -> Result<(), SimError> {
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
        Ok(self
            .object_contact_points()
            .into_iter()
            .filter(|(t, _)| *t == tag)
            .flat_map(|(_, points)| points)
            .map(|c| FixtureContact {
                p_W: c.p_W,
                // The object's outward normal, negated: the fixture's, at the object.
                n_W: -c.n_W,
                force_on_object_W: c.force_on_object_W,
                separation: c.separation,
            })
            .collect())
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::fixtures::palm;
    use crate::sim::{ArticulationSpec, ObjectSpec, SimConfig};

    /// A plate 10 × 10 × 1 cm in F, top face at z = 0.
    fn plate() -> Vec<Vec<Point3<f64>>> {
        let mut pts = Vec::new();
        for k in 0..8 {
            let s = |bit: usize, a: f64, b: f64| if k & bit == 0 { a } else { b };
            pts.push(Point3::new(
                s(1, -0.05, 0.05),
                s(2, -0.05, 0.05),
                s(4, -0.01, 0.0),
            ));
        }
        vec![pts]
    }

    /// A box resting on a fixture plate: the fixture's contacts carry its weight (Σ f = m·g up,
    /// to 1e-9), the hand reports none of them, and raising the plate lifts the box with it;
    /// bad input names the field.
    #[test]
    fn a_fixture_carries_the_object_and_moves_it() {
        let (m, g) = (0.2, 9.81);
        let hand = ArticulationSpec {
            links: vec![palm(Vec::new())],
            joints: vec![],
        };
        let cube = ObjectSpec::cuboid(
            Vector3::repeat(0.02),
            m,
            Isometry3::translation(0.0, 0.0, 0.0202),
        );
        let cfg = SimConfig {
            friction: 0.5,
            ..SimConfig::default()
        };
        let mut sim = Sim::new(cfg, &hand, Isometry3::translation(0.0, 0.0, 1.0), &cube).unwrap();
        let spec = FixtureSpec {
            pieces_F: plate(),
            X_WF: Isometry3::identity(),
            friction: 0.3,
        };
        let id = sim.add_fixture(&spec).unwrap();
        for _ in 0..500 {
            sim.step().unwrap();
        }
        assert!(
            sim.contacts().is_empty(),
            "the fixture is not a hand contact"
        );
        let com = sim.object_pose() * cube.com_O;
        let w = sim.fixture_wrench(id, &com).unwrap();
        assert!(
            (w.force - Vector3::new(0.0, 0.0, m * g)).norm() < 1e-9 * m * g,
            "{}",
            w.force
        );
        let cs = sim.fixture_contacts(id).unwrap();
        assert!(
            cs.len() >= 4 && cs.iter().all(|c| c.n_W.z > 1.0 - 1e-9),
            "{cs:?}"
        );
        // Raise the plate by 1 cm over 0.5 s: the box rides up with it.
        let z0 = sim.object_pose().translation.z;
        for k in 1..=500 {
            let X = Isometry3::translation(0.0, 0.0, 0.01 * k as f64 / 500.0);
            sim.set_fixture_target_pose(id, &X).unwrap();
            sim.step().unwrap();
        }
        for _ in 0..200 {
            sim.step().unwrap();
        }
        let dz = sim.object_pose().translation.z - z0;
        assert!((dz - 0.01).abs() < 1e-5, "the box rose {dz} m");
        assert!((sim.fixture_pose(id).unwrap().translation.z - 0.01).abs() < 1e-12);
        // Bad input.
        assert!(sim.fixture_contacts(3).is_err());
        let flat = FixtureSpec {
            pieces_F: vec![vec![Point3::origin(); 4]],
            X_WF: Isometry3::identity(),
            friction: 0.3,
        };
        assert!(
            sim.add_fixture(&flat)
                .unwrap_err()
                .to_string()
                .contains("pieces_F[0]")
        );
        let none = FixtureSpec {
            pieces_F: Vec::new(),
            X_WF: Isometry3::identity(),
            friction: 0.3,
        };
        assert!(sim.add_fixture(&none).is_err());
    }
}
