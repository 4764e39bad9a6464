//! Contact forces on the object, read exactly from Rapier's solver impulses.
//!
//! For every solver contact of every manifold between the object and a hand link
//! (`notes/RAPIER.md`): the impulse on collider 1's body is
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

impl Sim {
    /// The contacts between the hand and the object over the last step (empty before the
    /// first step). Exact: the sum of their forces is the contact force Rapier applied
    /// (module docs; checked against `m·g` for a resting box).
    pub fn contacts(&self) -> Vec<SimContact> {
        let mut out = Vec::new();
        let inv_dt = 1.0 / self.cfg.dt;
        let colliders = &self.world.colliders;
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
            if co_other.user_data == OBJECT_USER_DATA {
                continue;
            }
            let link = co_other.user_data as usize;
            let X_W_obj = co_obj.position();
            let link_body = self.links[link].body;
            let link_com = self.link_world_inertia(link).1;
            let obj_com = self.object_world_inertia().1;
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
                    let f = to_na(f);
                    let n = Unit::new_normalize(to_na(n));
                    let p_W = to_na_point(X_W_obj * local_p);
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
                        separation: pt.dist,
                    });
                }
            }
        }
        out
    }

    /// The total contact wrench the hand exerts on the object over the last step, moment about
    /// the world point `about_W`, in W: `Σ (f, (p − a) × f)` (thesis Eq. 2.3).
    pub fn object_contact_wrench(&self, about_W: &Point3<f64>) -> Wrench {
        self.contacts()
            .iter()
            .map(|c| Wrench::from_force_at(c.force_on_object_W, &Point3::from(c.p_W - about_W)))
            .sum()
    }

    /// The predicted normal stiffness of a contact, N/m: `k = m_eff·(2πf)²` with the solver's
    /// effective mass of the contact constraint from the link and the object alone
    /// (`1/m_eff = Σ 1/m_b + (r_b × n)ᵀ I_b⁻¹ (r_b × n)` over the dynamic ones, see
    /// [`super::config`]) and `f` = `contact_softness` (no body of the hand scene is fixed).
    /// Infinite if both sides are kinematic.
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
        if self.link_is_dynamic(c.link) {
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
}
