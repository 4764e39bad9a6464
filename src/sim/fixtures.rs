//! Scenes shared by the module's tests.

use super::spec::{ArticulationSpec, JointSpec, LinkSpec, Primitive, ShapeSpec};
use nalgebra::{Isometry3, Matrix3, Point3, Translation3, UnitQuaternion, Vector3};

/// A massive kinematic palm with the given shapes.
pub(crate) fn palm(shapes: Vec<ShapeSpec>) -> LinkSpec {
    LinkSpec {
        name: "palm".into(),
        mass: 0.5,
        com_L: Point3::origin(),
        inertia_L: Matrix3::from_diagonal_element(1e-3),
        shapes,
        finger: None,
        is_fingertip: false,
    }
}

/// A slender rod link of length `len` along its z, with an optional tip sphere at `z = len`.
pub(crate) fn rod(name: &str, finger: usize, mass: f64, len: f64, tip: Option<f64>) -> LinkSpec {
    let r = 0.006_f64;
    let it = mass * (len * len / 12.0 + r * r / 4.0);
    let mut shapes = vec![ShapeSpec {
        X_LS: Isometry3::translation(0.0, 0.0, len / 2.0),
        shape: Primitive::Capsule {
            half_length: len / 2.0,
            radius: 0.004,
        },
    }];
    if let Some(radius) = tip {
        shapes = vec![ShapeSpec {
            X_LS: Isometry3::translation(0.0, 0.0, len),
            shape: Primitive::Sphere { radius },
        }];
    }
    LinkSpec {
        name: name.into(),
        mass,
        com_L: Point3::new(0.0, 0.0, len / 2.0),
        inertia_L: Matrix3::from_diagonal(&Vector3::new(it, it, mass * r * r / 2.0)),
        shapes,
        finger: Some(finger),
        is_fingertip: tip.is_some(),
    }
}

/// A revolute joint about J's +y (positive angles tilt the link's z towards J's x, i.e. curl
/// a finger whose J x points at the object), limits ±1.5 rad.
pub(crate) fn hinge(name: &str, parent: usize, child: usize, X_PJ: Isometry3<f64>) -> JointSpec {
    JointSpec {
        name: name.into(),
        parent,
        child,
        X_PJ,
        axis_J: Vector3::y_axis(),
        lower: -1.5,
        upper: 1.5,
        damping: 1e-3,
    }
}

/// Palm plate (half extents 7 × 7 × 0.5 cm at the origin, top face at z = 5 mm) and three
/// fingers of three links at 120°, bases on a circle of radius `r_base` at z = 5 mm, link
/// lengths 4/3/2.5 cm, 20/15/10 g, 8 mm tip spheres.
pub(crate) fn three_finger_hand(r_base: f64) -> ArticulationSpec {
    let mut links = vec![palm(vec![ShapeSpec {
        X_LS: Isometry3::identity(),
        shape: Primitive::Box {
            half_extents: Vector3::new(0.07, 0.07, 0.005),
        },
    }])];
    let mut joints = Vec::new();
    let lens = [0.04, 0.03, 0.025];
    let masses = [0.02, 0.015, 0.01];
    for f in 0..3 {
        // J's x points from the finger base towards the palm centre.
        let phi = f as f64 * 2.0 * std::f64::consts::PI / 3.0;
        let base = Isometry3::from_parts(
            Translation3::new(r_base * phi.cos(), r_base * phi.sin(), 0.005),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), phi + std::f64::consts::PI),
        );
        for k in 0..3 {
            let idx = links.len();
            let tip = (k == 2).then_some(0.008);
            links.push(rod(&format!("f{f}l{k}"), f, masses[k], lens[k], tip));
            let (parent, X_PJ) = if k == 0 {
                (0, base)
            } else {
                (idx - 1, Isometry3::translation(0.0, 0.0, lens[k - 1]))
            };
            joints.push(hinge(&format!("f{f}j{k}"), parent, idx, X_PJ));
        }
    }
    ArticulationSpec { links, joints }
}
