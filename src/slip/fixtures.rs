//! Grasps shared by the slip tests.

use crate::contact::{ContactModel, PointContact};
use crate::equilibrium::ContactForce;
use crate::screw::Wrench;
use crate::stiffness::{ContactStiffness, LinearSpring, SpringSet, TipMotion};
use nalgebra::{Point3, Vector2, Vector3};

/// One planar finger (Fig. 4.1): a normal spring `k_n` along `n` and a tangential spring
/// `k_t` along `t = ẑ × n`, compressions `σ_n`, `σ_t`, tip at `p`.
pub(super) fn planar_finger(
    p: Vector2<f64>,
    n: Vector2<f64>,
    k: (f64, f64),
    sigma: (f64, f64),
    mu: f64,
) -> (Vec<PointContact>, SpringSet) {
    let n = n.normalize();
    let t = Vector2::new(-n.y, n.x);
    let c = PointContact::new(
        Point3::new(p.x, p.y, 0.0),
        Vector3::new(n.x, n.y, 0.0),
        ContactModel::HardFinger { mu },
    )
    .unwrap();
    let mut a = LinearSpring::planar(p, n, k.0, sigma.0, TipMotion::Stick).unwrap();
    let mut b = LinearSpring::planar(p, t, k.1, sigma.1, TipMotion::Stick).unwrap();
    a.contact = Some(0);
    b.contact = Some(0);
    (
        vec![c],
        SpringSet {
            linear: vec![a, b],
            angular: vec![],
        },
    )
}

pub(super) fn force(v: Vector3<f64>, p: &Point3<f64>) -> ContactForce {
    ContactForce {
        local: [0.0; 4],
        force_O: v,
        torsion_O: Vector3::zeros(),
        wrench_O: Wrench::from_force_at(v, p),
        ratio: 0.0,
    }
}

/// Four hard fingers at the centres of the ±x, ±y faces of a cube of half-size `a`,
/// squeezing with `f` each; springs `k` along the contact frames.
pub(super) fn cube4(k: f64, f: f64, mu: f64, a: f64) -> (Vec<PointContact>, SpringSet) {
    let hard = ContactModel::HardFinger { mu };
    let ns = [Vector3::x(), -Vector3::x(), Vector3::y(), -Vector3::y()];
    let contacts: Vec<PointContact> = ns
        .iter()
        .map(|n| PointContact::new(Point3::from(n * a), *n, hard).unwrap())
        .collect();
    let forces: Vec<ContactForce> = contacts
        .iter()
        .map(|c| force(-c.n.into_inner() * f, &c.p))
        .collect();
    let springs = SpringSet::from_contacts(
        &contacts,
        &forces,
        &[ContactStiffness::isotropic(k, 0.0); 4],
    )
    .unwrap();
    (contacts, springs)
}
