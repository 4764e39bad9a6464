//! Contact forces on the object, read exactly from Rapier's solver impulses.
//!
//! For every solver contact of every manifold between the object and a hand link
//! (`docs/simulation-fidelity.md`, Rapier 0.36.1 pitfalls): the impulse on collider 1's body is
//! `Λ = −n·λ + t₁·λ_t1 + t₂·λ_t2`, with `n` the manifold normal (outward from collider 1),
//! `(t₁, t₂)` the solver's deterministic tangent basis of `−n`, and the impulses the totals of
//! the step. The force is `Λ/dt` (the full step, not the substep). Speculative contacts (zero
//! impulse) are dropped.

#![allow(non_snake_case)]

use super::Sim;
use super::convert::{to_na, to_na_point};
use super::world::OBJECT_USER_DATA;
use crate::screw::Wrench;
use nalgebra::{Point3, Unit, Vector3};
use rapier3d_f64::geometry::NEW_CONTACT_BIT;
use rapier3d_f64::utils::OrthonormalBasis;
use serde::{Deserialize, Serialize};

/// One solver contact between a hand link and the object, over the last step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SimContact {
    /// Index of the touching link (spec order).
    pub link: usize,
    /// The contact point on the object's surface, in W, m.
    pub p_W: Point3<f64>,
    /// Outward unit normal of the object at the contact, in W (thesis frame Cᵢ's z).
    pub n_W: Unit<Vector3<f64>>,
    /// Force the link exerts on the object over the step (impulse / dt), in W, N.
    pub force_on_object_W: Vector3<f64>,
    /// Normal force `−f·n` (≥ 0: fingers only push), N.
    pub normal_force: f64,
    /// Magnitude of the tangential force (≤ μ·normal force), N.
    pub tangential_force: f64,
    /// Velocity of the link's material point at `p_W` relative to the object's material
    /// point there, projected on the tangent plane, in W, m/s (zero when sticking).
    pub sliding_velocity_W: Vector3<f64>,
    /// Signed distance at the step's collision detection (negative = penetration), m.
    pub separation: f64,
}

/// One solver contact of the object ([`Sim::object_contact_points`]).
#[derive(Debug, Clone, Copy)]
pub(crate) struct ObjectContactPoint {
    /// On the object's surface, in W, m.
    pub p_W: Point3<f64>,
    /// The object's outward normal, in W.
    pub n_W: Unit<Vector3<f64>>,
    /// The force on the object, in W, N.
    pub force_on_object_W: Vector3<f64>,
    /// Signed distance at the step's collision detection, m.
    pub separation: f64,
}

impl Sim {
    /// The contacts between the hand and the object over the last step (empty before the
    /// first step). Exact: the sum of their forces is the contact force Rapier applied
    /// (module docs; checked against `m·g` for a resting box).
    pub fn contacts(&self) -> Vec<SimContact> {
        let mut out = Vec::new();
        for (tag, points) in self.object_contact_points() {
            if tag == OBJECT_USER_DATA || tag >= super::world::LINK_USER_DATA_END {
                continue; // the object itself, or a fixture (`Sim::fixture_contacts`)
            }
            let link = tag as usize;
            let link_body = self.links[link].body;
            let link_com = self.link_world_inertia(link).1;
            let obj_com = self.object_world_inertia().1;
            for c in points {
                let (p_W, n, f) = (c.p_W, c.n_W, c.force_on_object_W);
                let f_n = -f.dot(&n);
                let f_t = f + n.as_ref() * f_n;
                let v_rel = self.velocity_of(link_body, &link_com, &p_W)
                    - self.velocity_of(self.object_body, &obj_com, &p_W);
                let v_t = v_rel - n.as_ref() * v_rel.dot(&n);
                out.push(SimContact {
                    link,
                    p_W,
                    n_W: n,
                    force_on_object_W: f,
                    normal_force: f_n,
                    tangential_force: f_t.norm(),
                    sliding_velocity_W: v_t,
                    separation: c.separation,
                });
            }
        }
        out
    }

    /// Every force-carrying solver contact of the object over the last step, per contact pair
    /// with the other collider's `user_data` (a hand link's index, or a fixture's tag): the
    /// point on the object's surface, the object's outward normal and the force on the
    /// object (impulse / dt), in W. Speculative contacts (no impulse) are left out.
    pub(crate) fn object_contact_points(&self) -> Vec<(u128, Vec<ObjectContactPoint>)> {
        let inv_dt = 1.0 / self.cfg.dt;
        let colliders = &self.world.colliders;
        let mut out = Vec::new();
        for pair in self.world.contact_pairs_with(self.object_collider) {
            let object_is_1 = pair.collider1 == self.object_collider;
            let other = if object_is_1 {
                pair.collider2
            } else {
                pair.collider1
            };
            let (Some(co_obj), Some(co_other)) =
                (colliders.get(self.object_collider), colliders.get(other))
            else {
                continue;
            };
            let X_W_obj = co_obj.position();
            let mut points = Vec::new();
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
                    let (lam, tx, ty) = (
                        pt.data.impulse,
                        pt.data.tangent_impulse[0],
                        pt.data.tangent_impulse[1],
                    );
                    if lam == 0.0 && tx == 0.0 && ty == 0.0 {
                        continue; // speculative
                    }
                    let impulse1 = dir1 * lam + t1 * tx + t2 * ty;
                    let (f, n, local_p) = if object_is_1 {
                        (impulse1 * inv_dt, normal, pt.local_p1)
                    } else {
                        (-impulse1 * inv_dt, -normal, pt.local_p2)
                    };
                    points.push(ObjectContactPoint {
                        p_W: to_na_point(X_W_obj * local_p),
                        n_W: Unit::new_normalize(to_na(n)),
                        force_on_object_W: to_na(f),
                        separation: pt.dist,
                    });
                }
            }
            out.push((co_other.user_data, points));
        }
        out
    }

    /// The total contact wrench the hand exerts on the object over the last step, moment about
    /// the world point `about_W`, in W: `Σ (f, (p − a) × f)` (thesis Eq. 2.3).
    pub fn object_contact_wrench(&self, about_W: &Point3<f64>) -> Wrench {
        let pads: Wrench = self
            .torsion
            .iter()
            .flatten()
            .map(|st| Wrench::new(Vector3::zeros(), st.normal_W * st.moment))
            .sum();
        self.contacts()
            .iter()
            .map(|c| Wrench::from_force_at(c.force_on_object_W, &Point3::from(c.p_W - about_W)))
            .sum::<Wrench>()
            + pads
    }

    /// The predicted normal stiffness of a contact, N/m: `k = m_eff·(2πf)²` with the solver's
    /// effective mass of the contact constraint and `f` = `contact_softness` (the object is
    /// never fixed; see [`super::config`]). `1/m_eff` sums over the dynamic sides: the object
    /// as a free body, `1/m + (r × n)ᵀ I⁻¹ (r × n)`; an impulse-joint link likewise from the
    /// link alone; a multibody link through the whole articulation, `j·M̃⁻¹·jᵀ` with `j` the
    /// generalized Jacobian of the contact point's normal velocity and `M̃` Rapier's augmented
    /// mass matrix (mass + h·damping, h the substep). Infinite if both sides are kinematic. Exact to 1e-6 with friction in the relax pass
    /// only; with [`SimConfig::friction_in_bias_pass`](super::SimConfig::friction_in_bias_pass)
    /// (the default) the measured F/d is 0.07–0.8% stiffer (module tests).
    pub fn contact_normal_stiffness(&self, c: &SimContact) -> f64 {
        let n = c.n_W.into_inner();
        let term = |(m, com, inertia): (f64, Point3<f64>, nalgebra::Matrix3<f64>)| -> f64 {
            let rn = (c.p_W - com).cross(&n);
            let iinv = inertia
                .try_inverse()
                .unwrap_or_else(nalgebra::Matrix3::zeros);
            1.0 / m + rn.dot(&(iinv * rn))
        };
        let mut inv_m = 0.0;
        if let Some(w) = self.multibody_inverse_effective_mass(c.link, &c.p_W, &n) {
            inv_m += w;
        } else if self.link_is_dynamic(c.link) {
            inv_m += term(self.link_world_inertia(c.link));
        }
        if !self.object_is_kinematic() {
            inv_m += term(self.object_world_inertia());
        }
        if inv_m == 0.0 {
            return f64::INFINITY;
        }
        self.cfg.contact_softness.stiffness(1.0 / inv_m)
    }

    /// `j·M̃⁻¹·jᵀ` for the normal `n_W` at `p_W` on link `l` if it is a multibody link (see
    /// [`Sim::contact_normal_stiffness`]): `j = nᵀ·J_v + (r × n)ᵀ·J_ω`, `r = p − c`, from
    /// Rapier's body Jacobian `[J_v; J_ω]` of the link's centre of mass.
    fn multibody_inverse_effective_mass(
        &self,
        l: usize,
        p_W: &Point3<f64>,
        n_W: &Vector3<f64>,
    ) -> Option<f64> {
        let body = self.links[l].body;
        let link = self.world.multibody_joints.rigid_body_link(body)?;
        let mb = self.world.multibody_joints.get_multibody(link.multibody)?;
        if link.id == 0 {
            return None; // the root: the palm, fixed
        }
        let jac = mb.body_jacobian(link.id);
        let rn = (p_W - self.link_world_inertia(l).1).cross(n_W);
        let row = nalgebra::DVector::from_fn(mb.ndofs(), |k, _| {
            (0..3)
                .map(|i| n_W[i] * jac[(i, k)] + rn[i] * jac[(3 + i, k)])
                .sum::<f64>()
        });
        let x = mb.inv_augmented_mass().solve(&row)?;
        Some(row.dot(&x))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::fixtures::palm;
    use crate::sim::{
        ArticulationSpec, ContactSoftness, JointModel, JointSpec, LinkSpec, ObjectSpec, Primitive,
        ShapeSpec, SimConfig,
    };
    use nalgebra::{Isometry3, Matrix3, Vector3};

    /// The default configuration with friction solved in the relax pass only: the setting under
    /// which a statically indeterminate hold loads friction only as far as the relax pass needs
    /// it (the exact splits and stiffnesses below hold to 1e-6–1e-4 there).
    fn relax_only() -> SimConfig {
        SimConfig {
            friction_in_bias_pass: false,
            ..SimConfig::default()
        }
    }

    /// Ground: the palm as a 40 × 40 × 2 cm plate, top face at z = 0.01.
    fn ground() -> ArticulationSpec {
        ArticulationSpec {
            links: vec![palm(vec![ShapeSpec {
                X_LS: Isometry3::identity(),
                shape: Primitive::Box {
                    half_extents: Vector3::new(0.2, 0.2, 0.01),
                },
            }])],
            joints: vec![],
        }
    }

    /// A box resting on the ground: Σ f_n = m·g to 1e-9, the net force is m·g up, the net
    /// moment about the centre of mass vanishes, and the points lie on the box's bottom face
    /// with the box's outward normal −z. Friction in the relax pass only
    /// ([`relax_only`]; the default's bias-pass friction: `friction_in_bias_pass_trade_off`).
    #[test]
    fn resting_box_contact_forces_balance_gravity() {
        let (m, g) = (0.2, 9.81);
        let X_WO = Isometry3::new(Vector3::new(0.01, -0.02, 0.03), Vector3::z() * 0.4);
        let cube = ObjectSpec::cuboid(Vector3::new(0.02, 0.03, 0.02), m, X_WO);
        let mut sim = Sim::new(relax_only(), &ground(), Isometry3::identity(), &cube).unwrap();
        for _ in 0..500 {
            sim.step().unwrap();
        }
        let cs = sim.contacts();
        assert!(cs.len() >= 4, "{} contacts", cs.len());
        let fn_sum: f64 = cs.iter().map(|c| c.normal_force).sum();
        assert!(
            (fn_sum - m * g).abs() <= 1e-9 * m * g,
            "Σ f_n {fn_sum} vs m·g {} (rel {:e})",
            m * g,
            (fn_sum - m * g) / (m * g)
        );
        let com = sim.object_pose() * cube.com_O;
        let w = sim.object_contact_wrench(&com);
        let expected = Vector3::new(0.0, 0.0, m * g);
        assert!(
            (w.force - expected).norm() <= 1e-9 * m * g,
            "net force {}",
            w.force
        );
        // The reported points are on the object's surface, the solver's anchors halfway into
        // the µm penetration: a lever-arm difference of nanometres.
        assert!(
            w.moment.norm() <= 1e-6 * m * g * 0.03,
            "net moment about COM {}",
            w.moment
        );
        for c in &cs {
            assert_eq!(c.link, 0);
            assert!(c.n_W.z < -1.0 + 1e-9, "normal {}", c.n_W.into_inner());
            assert!(
                (c.p_W.z - 0.01).abs() < 1e-5,
                "point {} not on the bottom face",
                c.p_W
            );
            assert!(
                c.normal_force >= 0.0 && c.tangential_force <= 1e-9 * m * g,
                "f_n {} f_t {:e}",
                c.normal_force,
                c.tangential_force
            );
            assert!(
                c.sliding_velocity_W.norm() < 1e-6,
                "resting box slides {}",
                c.sliding_velocity_W
            );
        }
    }

    /// A box pulled sideways on the ground with friction μ slides, with |f_t| = μ·f_n at each
    /// contact and the friction force opposite the sliding velocity.
    #[test]
    fn sliding_box_has_coulomb_friction() {
        let (m, mu) = (0.2, 0.3);
        let cube = ObjectSpec::cuboid(
            Vector3::repeat(0.02),
            m,
            Isometry3::translation(0.0, 0.0, 0.03),
        );
        let cfg = SimConfig {
            friction: mu,
            ..SimConfig::default()
        };
        let mut sim = Sim::new(cfg, &ground(), Isometry3::identity(), &cube).unwrap();
        for _ in 0..200 {
            sim.step().unwrap();
        }
        for _ in 0..200 {
            let com = sim.object_pose() * cube.com_O;
            sim.apply_object_wrench(
                &Wrench::new(Vector3::new(1.0, 0.0, 0.0), Vector3::zeros()),
                &com,
            )
            .unwrap();
            sim.step().unwrap();
        }
        let cs = sim.contacts();
        assert!(!cs.is_empty());
        for c in &cs {
            let ratio = c.tangential_force / c.normal_force;
            assert!((ratio - mu).abs() < 1e-6, "|f_t|/f_n {ratio} vs μ {mu}");
            let f_t = c.force_on_object_W + c.n_W.as_ref() * c.normal_force;
            // The ground's friction on the box opposes the box's motion: the finger-side
            // (ground) point moves at −v relative to the box.
            assert!(
                c.sliding_velocity_W.x < -1e-3,
                "sliding {}",
                c.sliding_velocity_W
            );
            assert!(
                f_t.x < 0.0,
                "friction on the box {f_t} must oppose +x motion"
            );
        }
    }

    /// Palm + one link hinged about the world z axis at the origin with a fingertip sphere
    /// (radius 8 mm) at (0.05, 0, 0); the cube's −y face touches the sphere at θ = 0.
    fn pusher() -> (ArticulationSpec, ObjectSpec) {
        let (m, len) = (0.01, 0.05);
        let i_rod = m * len * len / 12.0;
        let link = LinkSpec {
            name: "tip".into(),
            mass: m,
            com_L: Point3::new(len / 2.0, 0.0, 0.0),
            inertia_L: Matrix3::from_diagonal(&Vector3::new(1e-8, i_rod, i_rod)),
            shapes: vec![ShapeSpec {
                X_LS: Isometry3::translation(len, 0.0, 0.0),
                shape: Primitive::Sphere { radius: 0.008 },
            }],
            finger: Some(0),
            is_fingertip: true,
        };
        let spec = ArticulationSpec {
            links: vec![palm(vec![]), link],
            joints: vec![JointSpec {
                name: "hinge".into(),
                parent: 0,
                child: 1,
                X_PJ: Isometry3::identity(),
                axis_J: Vector3::z_axis(),
                lower: -1.0,
                upper: 1.0,
                damping: 1e-4,
            }],
        };
        let cube = ObjectSpec::cuboid(
            Vector3::repeat(0.02),
            0.1,
            Isometry3::translation(len, 0.008 + 0.02, 0.0),
        );
        (spec, cube)
    }

    fn pressed(cfg: SimConfig, tau: f64) -> (Sim, Vec<SimContact>) {
        let (spec, cube) = pusher();
        let mut sim = Sim::new(cfg, &spec, Isometry3::identity(), &cube).unwrap();
        sim.set_object_kinematic(true);
        for _ in 0..400 {
            sim.set_joint_torques(&[tau]).unwrap();
            sim.step().unwrap();
        }
        let cs = sim.contacts();
        (sim, cs)
    }

    /// Kinematic hold: the contact force on the held object balances the joint torque through
    /// the lever arm — its moment about the joint axis is τ (exact equilibrium, 1e-6), and its
    /// normal component is τ/ℓ (ℓ = 5 cm) to 1%. Friction in the relax pass only ([`relax_only`]).
    ///
    /// Both joint models. With impulse joints (4 substeps × 4 sweeps) friction stays below
    /// 10% of f_n. With the multibody the friction component along the hinge axis is
    /// statically indeterminate — the link cannot move along it, so the contact's friction row
    /// there has zero effective mass on the link side and the solver leaves it anywhere in the
    /// cone (measured at the edge, |f_t| ≈ μ·f_n): only the in-plane component is asserted.
    #[test]
    fn kinematic_hold_balances_joint_torque() {
        for joints in [JointModel::Multibody, JointModel::Impulse] {
            let cfg = SimConfig {
                gravity_W: Vector3::zeros(),
                joints,
                substeps: if joints == JointModel::Impulse { 4 } else { 2 },
                ..relax_only()
            };
            kinematic_hold_case(cfg);
        }
    }

    fn kinematic_hold_case(cfg: SimConfig) {
        for tau in [0.01, 0.05] {
            let (sim, cs) = pressed(cfg.clone(), tau);
            assert_eq!(cs.len(), 1, "one sphere contact expected");
            let w = sim.object_contact_wrench(&Point3::origin());
            assert!(
                (w.moment.z - tau).abs() < 1e-6 * tau,
                "moment about the axis {} vs τ {tau}",
                w.moment.z
            );
            let f_n = cs[0].normal_force;
            // Friction carries a (statically indeterminate) share with lever 8 mm: ±1%.
            assert!(
                (f_n - tau / 0.05).abs() < 1e-2 * tau / 0.05,
                "f_n {f_n} vs τ/ℓ {}",
                tau / 0.05
            );
            // The hinge axis is z; the in-plane friction is the force's x component.
            let f = cs[0].force_on_object_W;
            let in_plane = if cfg.joints == JointModel::Impulse {
                cs[0].tangential_force
            } else {
                f.x.abs()
            };
            assert!(
                in_plane < 0.1 * f_n && cs[0].tangential_force <= cfg.friction * f_n * (1.0 + 1e-9),
                "{:?}: spurious friction {in_plane} (|f_t| {}, force {f})",
                cfg.joints,
                cs[0].tangential_force
            );
            assert!(
                cs[0].n_W.y < -1.0 + 1e-6,
                "object normal {}",
                cs[0].n_W.into_inner()
            );
            let w = sim.joint_velocities()[0];
            assert!(w.abs() < 1e-5, "not at rest: θ̇ {w}");
        }
    }

    /// Contact normal stiffness: the fingertip sphere pressed on the held cube with two known
    /// forces. The incremental stiffness ΔF/Δd from the geometric penetration d (sphere centre
    /// vs face) matches k = m_eff·(2πf)² (`contact_normal_stiffness`) to 0.5%, and F/d from
    /// Rapier's own contact distance matches it to 1e-4, at two frequencies; the kinematic
    /// object uses `contact_softness` (the static softness is set very different to prove it
    /// is not used). (Parry's distance for a ball on the rounded hull is ≈5 nm shallower than
    /// the geometric one at sub-µm depths; hence the increment.) Friction in the relax pass only
    /// ([`relax_only`]): bias-pass friction couples into the normal impulse (0.07–0.8% off,
    /// `friction_in_bias_pass_trade_off`). Both joint models: the multibody link's m_eff comes
    /// through its articulation (m/3 for this hinged rod), the impulse-joint link's is free (m/4).
    #[test]
    fn contact_stiffness_matches_prediction() {
        for joints in [JointModel::Multibody, JointModel::Impulse] {
            contact_stiffness_case(joints);
        }
    }

    fn contact_stiffness_case(joints: JointModel) {
        for f_hz in [
            SimConfig::default().contact_softness.natural_frequency,
            500.0,
        ] {
            let cfg = SimConfig {
                joints,
                substeps: if joints == JointModel::Impulse { 4 } else { 2 },
                gravity_W: Vector3::zeros(),
                contact_softness: ContactSoftness {
                    natural_frequency: f_hz,
                    damping_ratio: 1.0,
                },
                static_contact_softness: ContactSoftness {
                    natural_frequency: 37.0,
                    damping_ratio: 3.0,
                },
                ..relax_only()
            };
            let mut samples = Vec::new();
            for tau in [0.01, 0.05] {
                let (sim, cs) = pressed(cfg.clone(), tau);
                let c = cs[0];
                let centre = sim.link_poses()[1] * Point3::new(0.05, 0.0, 0.0);
                let face_y = 0.008;
                let depth = centre.y + 0.008 - face_y;
                let k_pred = sim.contact_normal_stiffness(&c);
                let k_sep = -c.normal_force / c.separation;
                assert!(
                    (k_sep - k_pred).abs() < 1e-4 * k_pred,
                    "{joints:?} f {f_hz} Hz, F {:.3} N: F/Rapier distance {k_sep:.5e} N/m, predicted {k_pred:.5e}",
                    c.normal_force
                );
                samples.push((c.normal_force, depth, k_pred));
            }
            let (f0, d0, k0) = samples[0];
            let (f1, d1, k1) = samples[1];
            assert!(
                (k0 - k1).abs() < 1e-6 * k0,
                "prediction depends on the force: {k0} vs {k1}"
            );
            let k_meas = (f1 - f0) / (d1 - d0);
            assert!(
                (k_meas - k0).abs() < 5e-3 * k0,
                "{joints:?} f {f_hz} Hz: measured ΔF/Δd {k_meas:.5e} N/m, predicted {k0:.5e} ({:+.3}%)",
                100.0 * (k_meas - k0) / k0
            );
        }
    }

    /// End to end: the hand closes with constant torques on a cube resting on the palm (the
    /// fingers keep sliding over it: this is a dynamic check). Over every step the contact
    /// forces plus gravity equal the cube's rate of momentum, `m·Δv_c/dt = Σ f + m·g`, to 1e-9;
    /// all forces lie in the friction cone.
    #[test]
    fn contact_forces_account_for_the_object_momentum() {
        let (m, g) = (0.1, 9.81);
        let cfg = SimConfig::default();
        let spec = crate::sim::fixtures::three_finger_hand(0.045);
        let cube = ObjectSpec::cuboid(
            Vector3::repeat(0.02),
            m,
            Isometry3::translation(0.0, 0.0, 0.0255),
        );
        let mut sim = Sim::new(cfg.clone(), &spec, Isometry3::identity(), &cube).unwrap();
        let tau = [0.02, 0.01, 0.005].repeat(3);
        let v_com = |sim: &Sim| {
            let x = sim.object_pose();
            let t = sim.object_velocity();
            t.translation + t.rotation.cross(&(x.rotation * cube.com_O.coords))
        };
        let mut checked = 0;
        for k in 0..1500 {
            let v0 = v_com(&sim);
            sim.set_joint_torques(&tau).unwrap();
            sim.step().unwrap();
            if k % 50 != 49 {
                continue;
            }
            let cs = sim.contacts();
            let fingers = cs
                .iter()
                .filter(|c| spec.links[c.link].finger.is_some())
                .count();
            if fingers == 0 {
                continue;
            }
            checked += 1;
            for c in &cs {
                assert!(
                    c.tangential_force <= cfg.friction * c.normal_force * (1.0 + 1e-9) + 1e-12,
                    "outside the cone: f_t {} f_n {}",
                    c.tangential_force,
                    c.normal_force
                );
            }
            let f = sim.object_contact_wrench(&Point3::origin()).force;
            let rate = (v_com(&sim) - v0) * m / cfg.dt;
            let residual = rate - (f + cfg.gravity_W * m);
            assert!(
                residual.norm() < 1e-9 * m * g,
                "step {k}: m·Δv/dt {rate} vs Σf + m·g {} (residual {:e} N)",
                f + cfg.gravity_W * m,
                residual.norm()
            );
        }
        assert!(
            checked > 10,
            "fingers touched the cube at only {checked} checks"
        );
    }

    /// What the default `friction_in_bias_pass = true` buys and costs, measured against the
    /// relax-only setting (`SimConfig::friction_in_bias_pass`).
    ///
    /// Buys: a box on the ground under a steady sideways push of μ·m·g/2 (well inside the cone)
    /// creeps 0.35 µm in 1 s with relax-only friction, 4 nm with bias-pass friction (asserted:
    /// more than 0.1 µm vs less than 20 nm). Costs: in the kinematic hold of
    /// `kinematic_hold_balances_joint_torque` with impulse joints (4 × 4) friction reacts to the
    /// penetration correction (a normal approach of the hinged tip slides its contact point
    /// tangentially) and ends at the cone's edge, |f_t| ≥ 0.95·μ·f_n, with f_n 14% below τ/ℓ —
    /// yet the readout stays exact:
    /// the moment about the axis is τ to 1e-5, the link is at rest, and the resting box still
    /// has Σ f_n = m·g and a zero net force to 1e-9.
    #[test]
    fn friction_in_bias_pass_trade_off() {
        let (m, g, mu) = (0.2, 9.81, 0.5);
        let creep = |bias: bool| {
            let cube = ObjectSpec::cuboid(
                Vector3::repeat(0.02),
                m,
                Isometry3::translation(0.0, 0.0, 0.03),
            );
            let cfg = SimConfig {
                friction: mu,
                friction_in_bias_pass: bias,
                ..SimConfig::default()
            };
            let mut sim = Sim::new(cfg, &ground(), Isometry3::identity(), &cube).unwrap();
            for _ in 0..200 {
                sim.step().unwrap();
            }
            let x0 = sim.object_pose().translation.vector;
            let push = Wrench::new(Vector3::new(0.5 * mu * m * g, 0.0, 0.0), Vector3::zeros());
            for _ in 0..1000 {
                let com = sim.object_pose() * cube.com_O;
                sim.apply_object_wrench(&push, &com).unwrap();
                sim.step().unwrap();
            }
            (sim.object_pose().translation.vector - x0).norm()
        };
        let (creep_relax, creep_bias) = (creep(false), creep(true));
        assert!(
            creep_relax > 1e-7 && creep_bias < 2e-8,
            "creep over 1 s: relax-only {creep_relax:e} m, bias-pass {creep_bias:e} m"
        );

        let cfg = SimConfig {
            gravity_W: Vector3::zeros(),
            joints: JointModel::Impulse,
            substeps: 4,
            ..SimConfig::default()
        };
        assert!(
            cfg.friction_in_bias_pass,
            "the default is bias-pass friction"
        );
        for tau in [0.01, 0.05] {
            let (sim, cs) = pressed(cfg.clone(), tau);
            assert_eq!(cs.len(), 1, "one sphere contact expected");
            let w = sim.object_contact_wrench(&Point3::origin());
            assert!(
                (w.moment.z - tau).abs() < 1e-5 * tau,
                "moment about the axis {} vs τ {tau}",
                w.moment.z
            );
            let (f_n, f_t) = (cs[0].normal_force, cs[0].tangential_force);
            assert!(
                f_t >= 0.95 * cfg.friction * f_n && f_t <= cfg.friction * f_n * (1.0 + 1e-9),
                "τ {tau}: f_t {f_t} vs μ·f_n {}",
                cfg.friction * f_n
            );
            assert!(
                f_n < 0.9 * tau / 0.05,
                "τ {tau}: f_n {f_n} vs τ/ℓ {}",
                tau / 0.05
            );
            let w = sim.joint_velocities()[0];
            assert!(w.abs() < 1e-5, "not at rest: θ̇ {w}");
        }

        let X_WO = Isometry3::new(Vector3::new(0.01, -0.02, 0.03), Vector3::z() * 0.4);
        let cube = ObjectSpec::cuboid(Vector3::new(0.02, 0.03, 0.02), m, X_WO);
        let mut sim = Sim::new(
            SimConfig::default(),
            &ground(),
            Isometry3::identity(),
            &cube,
        )
        .unwrap();
        for _ in 0..500 {
            sim.step().unwrap();
        }
        let cs = sim.contacts();
        let fn_sum: f64 = cs.iter().map(|c| c.normal_force).sum();
        let w = sim.object_contact_wrench(&(sim.object_pose() * cube.com_O));
        assert!(
            (fn_sum - m * g).abs() <= 1e-9 * m * g
                && (w.force - Vector3::new(0.0, 0.0, m * g)).norm() <= 1e-9 * m * g,
            "Σ f_n {fn_sum}, net force {} vs m·g {}",
            w.force,
            m * g
        );
    }
}
