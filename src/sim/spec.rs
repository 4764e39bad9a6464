//! Plain descriptions of what [`Sim`](super::Sim) simulates: the articulated hand and the object.
//!
//! These types know nothing of Rapier; the hand model converts its URDF into an
//! [`ArticulationSpec`], the scenario builds the [`ObjectSpec`].
//!
//! # Frames
//! Every link has a frame L (the URDF link frame). A joint has a frame J fixed in its parent
//! link P, given by `X_PJ`; its child link frame C is J rotated by the joint angle θ about the
//! joint axis (URDF semantics):
//!
//! ```text
//! X_PC(θ) = X_PJ · Rot(axis_J, θ)
//! ```

#![allow(non_snake_case)]

use super::SimError;
pub use crate::geometry::Primitive;
use nalgebra::{Isometry3, Matrix3, Point3, Unit, Vector3};
use serde::{Deserialize, Serialize};

/// Relative tolerance on the asymmetry of an inertia matrix, `|I − Iᵀ|_max ≤ tol·|I|_max`.
pub const INERTIA_SYMMETRY_TOL: f64 = 1e-9;

/// A tree of rigid links connected by revolute joints; `links[0]` is the root (the palm).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArticulationSpec {
    /// The links; `links[0]` is the palm (the root).
    pub links: Vec<LinkSpec>,
    /// The revolute joints, one per non-root link. Their order is the joint order of every
    /// joint-space vector of [`Sim`](super::Sim) (positions, velocities, torques).
    pub joints: Vec<JointSpec>,
}

/// A rigid link: mass properties and collision shapes, in its link frame L.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LinkSpec {
    /// Name (for errors and logs).
    pub name: String,
    /// Mass, kg (> 0).
    pub mass: f64,
    /// Centre of mass in L, m.
    pub com_L: Point3<f64>,
    /// Rotational inertia about the centre of mass, expressed in L, kg·m² (symmetric positive
    /// definite).
    pub inertia_L: Matrix3<f64>,
    /// Collision shapes, rigidly attached to L. They carry no mass (mass comes from the fields
    /// above).
    pub shapes: Vec<ShapeSpec>,
    /// `Some(i)` for the links of finger i, `None` for the palm.
    pub finger: Option<usize>,
    /// Whether this is a distal link carrying a fingertip.
    pub is_fingertip: bool,
}

/// A collision primitive placed in its link's frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShapeSpec {
    /// Pose of the shape frame S in the link frame L.
    pub X_LS: Isometry3<f64>,
    /// The primitive, centred at S's origin.
    pub shape: Primitive,
}

/// A revolute joint between a parent and a child link, with limits and viscous damping.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointSpec {
    /// Name (for errors and logs).
    pub name: String,
    /// Index of the parent link.
    pub parent: usize,
    /// Index of the child link (≥ 1; each non-root link is the child of exactly one joint).
    pub child: usize,
    /// Pose of the joint frame J in the parent link frame P.
    pub X_PJ: Isometry3<f64>,
    /// Rotation axis in J (unit).
    pub axis_J: Unit<Vector3<f64>>,
    /// Lower angle limit, rad (> −π).
    pub lower: f64,
    /// Upper angle limit, rad (< π, ≥ `lower`).
    pub upper: f64,
    /// Viscous damping, N·m·s/rad (≥ 0), applied implicitly by the solver.
    pub damping: f64,
}

/// The grasped object: a convex polyhedron with explicit mass properties.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObjectSpec {
    /// Points whose convex hull is the object, in the object frame O, m (≥ 4, not coplanar).
    pub vertices_O: Vec<Point3<f64>>,
    /// Initial pose of O in the world.
    pub X_WO: Isometry3<f64>,
    /// Mass, kg (> 0).
    pub mass: f64,
    /// Centre of mass in O, m.
    pub com_O: Point3<f64>,
    /// Rotational inertia about the centre of mass, in O, kg·m² (symmetric positive definite).
    pub inertia_O: Matrix3<f64>,
    /// A non-convex object as the union of convex pieces (each given by its hull points in O);
    /// empty for the convex hull of `vertices_O`. Pieces are not rounded.
    pub pieces_O: Vec<Vec<Point3<f64>>>,
}

/// Why an inertia matrix is rejected, with the offending number.
pub(crate) fn check_inertia(inertia: &Matrix3<f64>) -> Result<(), (f64, &'static str)> {
    if let Some(bad) = inertia.iter().find(|x| !x.is_finite()) {
        return Err((*bad, "must be finite"));
    }
    let scale = inertia.amax();
    let asym = (inertia - inertia.transpose()).amax();
    if asym > INERTIA_SYMMETRY_TOL * scale {
        return Err((asym, "must be symmetric"));
    }
    let sym = (inertia + inertia.transpose()) * 0.5;
    let min_eig = sym.symmetric_eigenvalues().min();
    if min_eig.is_nan() || min_eig <= 0.0 {
        return Err((
            min_eig,
            "must be positive definite (smallest eigenvalue shown)",
        ));
    }
    Ok(())
}

pub(crate) fn isometry_is_finite(x: &Isometry3<f64>) -> bool {
    x.translation.vector.iter().all(|v| v.is_finite())
        && x.rotation.coords.iter().all(|v| v.is_finite())
}

impl LinkSpec {
    fn validate(&self, link: usize) -> Result<(), SimError> {
        let err = |field: String, value: f64, reason: &'static str| SimError::InvalidLink {
            link,
            name: self.name.clone(),
            field,
            value,
            reason,
        };
        if !(self.mass.is_finite() && self.mass > 0.0) {
            return Err(err("mass".into(), self.mass, "must be finite and > 0 kg"));
        }
        if let Some(bad) = self.com_L.iter().find(|x| !x.is_finite()) {
            return Err(err("com_L".into(), *bad, "must be finite"));
        }
        check_inertia(&self.inertia_L).map_err(|(v, r)| err("inertia_L".into(), v, r))?;
        for (k, s) in self.shapes.iter().enumerate() {
            if !isometry_is_finite(&s.X_LS) {
                return Err(err(format!("shapes[{k}].X_LS"), f64::NAN, "must be finite"));
            }
            let dims: &[(&str, f64)] = match &s.shape {
                Primitive::Sphere { radius } => &[("radius", *radius)],
                Primitive::Box { half_extents } => &[
                    ("half_extents.x", half_extents.x),
                    ("half_extents.y", half_extents.y),
                    ("half_extents.z", half_extents.z),
                ],
                // The error names this dimension `half_height` (its name before the shared
                // `geometry::Primitive`): messages stay as they were.
                Primitive::Capsule {
                    half_length,
                    radius,
                }
                | Primitive::Cylinder {
                    half_length,
                    radius,
                } => &[("half_height", *half_length), ("radius", *radius)],
            };
            for (name, v) in dims {
                let ok = v.is_finite() && (*v > 0.0 || (*name == "half_height" && *v == 0.0));
                if !ok {
                    return Err(err(
                        format!("shapes[{k}].{name}"),
                        *v,
                        "must be finite and > 0 m",
                    ));
                }
            }
        }
        Ok(())
    }
}

impl JointSpec {
    fn validate(&self, joint: usize, num_links: usize) -> Result<(), SimError> {
        let err = |field: &'static str, value: f64, reason: &'static str| SimError::InvalidJoint {
            joint,
            name: self.name.clone(),
            field,
            value,
            reason,
        };
        if self.parent >= num_links {
            return Err(err("parent", self.parent as f64, "not a link index"));
        }
        if self.child >= num_links {
            return Err(err("child", self.child as f64, "not a link index"));
        }
        if self.child == 0 {
            return Err(err("child", 0.0, "links[0] is the root and has no parent"));
        }
        if self.child == self.parent {
            return Err(err("child", self.child as f64, "equals the parent"));
        }
        if !isometry_is_finite(&self.X_PJ) {
            return Err(err("X_PJ", f64::NAN, "must be finite"));
        }
        let a = self.axis_J.as_ref();
        if !a.iter().all(|x| x.is_finite()) || (a.norm() - 1.0).abs() > 1e-9 {
            return Err(err("axis_J", a.norm(), "must be a finite unit vector"));
        }
        let pi = std::f64::consts::PI;
        if !(self.lower.is_finite() && self.lower > -pi) {
            return Err(err("lower", self.lower, "must be finite and > −π rad"));
        }
        if !(self.upper.is_finite() && self.upper < pi) {
            return Err(err("upper", self.upper, "must be finite and < π rad"));
        }
        if self.upper < self.lower {
            return Err(err("upper", self.upper, "must be ≥ lower"));
        }
        if !(self.damping.is_finite() && self.damping >= 0.0) {
            return Err(err(
                "damping",
                self.damping,
                "must be finite and ≥ 0 N·m·s/rad",
            ));
        }
        Ok(())
    }
}

impl ArticulationSpec {
    /// Checks the spec: finite numbers, positive masses, positive-definite inertias, positive
    /// shape dimensions, joint limits inside (−π, π), and that the joints form a tree rooted
    /// at `links[0]` in which every other link has exactly one parent joint.
    pub fn validate(&self) -> Result<(), SimError> {
        if self.links.is_empty() {
            return Err(SimError::NoLinks);
        }
        for (i, l) in self.links.iter().enumerate() {
            l.validate(i)?;
        }
        for (j, joint) in self.joints.iter().enumerate() {
            joint.validate(j, self.links.len())?;
        }
        self.parent_joints().map(|_| ())
    }

    /// For every link, the joint whose child it is (`None` for the root), checked to form a
    /// tree rooted at `links[0]`. Assumes indices were range-checked.
    pub(crate) fn parent_joints(&self) -> Result<Vec<Option<usize>>, SimError> {
        let n = self.links.len();
        let mut parent_joint: Vec<Option<usize>> = vec![None; n];
        for (j, joint) in self.joints.iter().enumerate() {
            if let Some(other) = parent_joint[joint.child] {
                return Err(SimError::NotATree {
                    reason: format!(
                        "link {} (`{}`) is the child of joints {other} and {j}",
                        joint.child, self.links[joint.child].name
                    ),
                });
            }
            parent_joint[joint.child] = Some(j);
        }
        for (i, pj) in parent_joint.iter().enumerate().skip(1) {
            if pj.is_none() {
                return Err(SimError::NotATree {
                    reason: format!("link {i} (`{}`) has no parent joint", self.links[i].name),
                });
            }
        }
        // Every link must reach the root by following parents (no cycles).
        for start in 1..n {
            let mut at = start;
            let mut hops = 0;
            while let Some(j) = parent_joint[at] {
                at = self.joints[j].parent;
                hops += 1;
                if hops > n {
                    return Err(SimError::NotATree {
                        reason: format!(
                            "link {start} (`{}`) is on a cycle",
                            self.links[start].name
                        ),
                    });
                }
            }
        }
        Ok(parent_joint)
    }

    /// Link indices in an order where every parent comes before its children (root first).
    pub(crate) fn topological_order(&self, parent_joint: &[Option<usize>]) -> Vec<usize> {
        let n = self.links.len();
        let mut depth = vec![0usize; n];
        for (i, d) in depth.iter_mut().enumerate() {
            let mut at = i;
            while let Some(j) = parent_joint[at] {
                at = self.joints[j].parent;
                *d += 1;
            }
        }
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by_key(|&i| (depth[i], i));
        order
    }
}

impl ObjectSpec {
    /// Checks finiteness, mass, inertia and that there are at least 4 vertices (the hull's
    /// non-degeneracy is checked when it is built).
    pub fn validate(&self) -> Result<(), SimError> {
        let err = |field: String, value: f64, reason: &'static str| SimError::InvalidObject {
            field,
            value,
            reason,
        };
        if self.vertices_O.len() < 4 {
            return Err(err(
                "vertices_O".into(),
                self.vertices_O.len() as f64,
                "needs at least 4 points",
            ));
        }
        for (k, p) in self.vertices_O.iter().enumerate() {
            if let Some(bad) = p.iter().find(|x| !x.is_finite()) {
                return Err(err(format!("vertices_O[{k}]"), *bad, "must be finite"));
            }
        }
        if !isometry_is_finite(&self.X_WO) {
            return Err(err("X_WO".into(), f64::NAN, "must be finite"));
        }
        if !(self.mass.is_finite() && self.mass > 0.0) {
            return Err(err("mass".into(), self.mass, "must be finite and > 0 kg"));
        }
        if let Some(bad) = self.com_O.iter().find(|x| !x.is_finite()) {
            return Err(err("com_O".into(), *bad, "must be finite"));
        }
        check_inertia(&self.inertia_O).map_err(|(v, r)| err("inertia_O".into(), v, r))
    }

    /// A homogeneous box of the given half extents centred at O (a test and example object).
    pub fn cuboid(half_extents: Vector3<f64>, mass: f64, X_WO: Isometry3<f64>) -> Self {
        let h = half_extents;
        let vertices_O = (0..8)
            .map(|k| {
                let s = |bit: usize| if k & bit == 0 { -1.0 } else { 1.0 };
                Point3::new(s(1) * h.x, s(2) * h.y, s(4) * h.z)
            })
            .collect();
        let (a, b, c) = (2.0 * h.x, 2.0 * h.y, 2.0 * h.z);
        let inertia_O = Matrix3::from_diagonal(&Vector3::new(
            mass * (b * b + c * c) / 12.0,
            mass * (a * a + c * c) / 12.0,
            mass * (a * a + b * b) / 12.0,
        ));
        Self {
            vertices_O,
            X_WO,
            mass,
            com_O: Point3::origin(),
            inertia_O,
            pieces_O: Vec::new(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn link(name: &str) -> LinkSpec {
        LinkSpec {
            name: name.into(),
            mass: 0.02,
            com_L: Point3::new(0.01, 0.0, 0.0),
            inertia_L: Matrix3::from_diagonal_element(1e-6),
            shapes: vec![ShapeSpec {
                X_LS: Isometry3::identity(),
                shape: Primitive::Sphere { radius: 0.008 },
            }],
            finger: Some(0),
            is_fingertip: false,
        }
    }

    fn joint(parent: usize, child: usize) -> JointSpec {
        JointSpec {
            name: format!("j{child}"),
            parent,
            child,
            X_PJ: Isometry3::translation(0.03, 0.0, 0.0),
            axis_J: Vector3::z_axis(),
            lower: -1.0,
            upper: 1.0,
            damping: 0.01,
        }
    }

    fn chain() -> ArticulationSpec {
        ArticulationSpec {
            links: vec![link("palm"), link("a"), link("b")],
            joints: vec![joint(0, 1), joint(1, 2)],
        }
    }

    #[test]
    fn valid_chain_passes() {
        chain().validate().expect("valid chain");
    }

    #[test]
    fn bad_mass_names_link_and_field() {
        let mut s = chain();
        s.links[2].mass = -1.0;
        match s.validate() {
            Err(SimError::InvalidLink {
                link, field, value, ..
            }) => {
                assert_eq!((link, field.as_str(), value), (2, "mass", -1.0));
            }
            other => panic!("expected InvalidLink, got {other:?}"),
        }
        s.links[2].mass = f64::NAN;
        assert!(matches!(
            s.validate(),
            Err(SimError::InvalidLink { link: 2, .. })
        ));
    }

    #[test]
    fn indefinite_or_asymmetric_inertia_rejected() {
        let mut s = chain();
        s.links[1].inertia_L = Matrix3::from_diagonal(&Vector3::new(1e-6, 1e-6, -1e-7));
        match s.validate() {
            Err(SimError::InvalidLink {
                link, field, value, ..
            }) => {
                assert_eq!((link, field.as_str()), (1, "inertia_L"));
                assert!((value + 1e-7).abs() < 1e-15, "smallest eigenvalue {value}");
            }
            other => panic!("expected InvalidLink, got {other:?}"),
        }
        s.links[1].inertia_L = Matrix3::from_diagonal_element(1e-6);
        s.links[1].inertia_L[(0, 1)] = 1e-7;
        assert!(matches!(
            s.validate(),
            Err(SimError::InvalidLink { link: 1, ref field, .. }) if field == "inertia_L"
        ));
    }

    #[test]
    fn bad_shape_rejected() {
        let mut s = chain();
        s.links[1].shapes[0].shape = Primitive::Capsule {
            half_length: 0.01,
            radius: 0.0,
        };
        assert!(matches!(
            s.validate(),
            Err(SimError::InvalidLink { link: 1, ref field, .. }) if field == "shapes[0].radius"
        ));
    }

    #[test]
    fn joint_errors_name_the_field() {
        type Mutation = Box<dyn Fn(&mut JointSpec)>;
        let cases: Vec<(Mutation, &str)> = vec![
            (Box::new(|j| j.parent = 7), "parent"),
            (Box::new(|j| j.child = 9), "child"),
            (Box::new(|j| j.child = 0), "child"),
            (Box::new(|j| j.lower = -4.0), "lower"),
            (Box::new(|j| j.upper = f64::INFINITY), "upper"),
            (Box::new(|j| j.upper = -1.5), "upper"),
            (Box::new(|j| j.damping = -0.1), "damping"),
            (Box::new(|j| j.X_PJ.translation.vector.x = f64::NAN), "X_PJ"),
            (
                Box::new(|j| j.axis_J = Unit::new_unchecked(Vector3::new(1.0, 1.0, 0.0))),
                "axis_J",
            ),
        ];
        for (mutate, expected) in cases {
            let mut s = chain();
            mutate(&mut s.joints[1]);
            match s.validate() {
                Err(SimError::InvalidJoint { joint, field, .. }) => {
                    assert_eq!((joint, field), (1, expected));
                }
                other => panic!("expected InvalidJoint({expected}), got {other:?}"),
            }
        }
    }

    #[test]
    fn non_tree_rejected() {
        // Two parents for link 2.
        let mut s = chain();
        s.joints[0].child = 2;
        assert!(matches!(s.validate(), Err(SimError::NotATree { .. })));
        // A cycle 1 → 2 → 1 detached from the root.
        let mut s = chain();
        s.joints[0] = joint(2, 1);
        assert!(matches!(s.validate(), Err(SimError::NotATree { .. })));
        // Empty.
        let s = ArticulationSpec {
            links: vec![],
            joints: vec![],
        };
        assert_eq!(s.validate(), Err(SimError::NoLinks));
    }

    #[test]
    fn topological_order_puts_parents_first() {
        let mut s = chain();
        // Reverse link order: palm, b (child of a), a (child of palm).
        s.joints = vec![joint(2, 1), joint(0, 2)];
        let pj = s.parent_joints().expect("tree");
        assert_eq!(s.topological_order(&pj), vec![0, 2, 1]);
    }

    #[test]
    fn object_validation() {
        let good = ObjectSpec::cuboid(Vector3::repeat(0.02), 0.1, Isometry3::identity());
        good.validate().expect("valid cube");
        let mut o = good.clone();
        o.vertices_O.truncate(3);
        assert!(matches!(o.validate(), Err(SimError::InvalidObject { .. })));
        let mut o = good.clone();
        o.mass = 0.0;
        assert!(
            matches!(o.validate(), Err(SimError::InvalidObject { ref field, .. }) if field == "mass")
        );
        let mut o = good;
        o.vertices_O[5].y = f64::NAN;
        assert!(matches!(
            o.validate(),
            Err(SimError::InvalidObject { ref field, .. }) if field == "vertices_O[5]"
        ));
    }
}
