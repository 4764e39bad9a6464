//! Twists and wrenches in Plücker coordinates (thesis §2.2).
//!
//! # Conventions (fixed for the whole crate)
//! - A [`Wrench`] is `W = (f, m)`: the force and the moment about the reference point
//!   (thesis Eq. 2.3). A force `f` acting along a line through `r` has `W = (f, r × f)`.
//! - A [`Twist`] is `t = (δ, d)`: the (infinitesimal) rotation vector and the displacement of
//!   the reference point (thesis Eq. 2.2). A rotation `δ` about an axis through `r` has
//!   `t = (δ, r × δ)`; note that the displacement of the origin is `δ × (0 − r) = r × δ`.
//! - Virtual work (Def. 2.1, Eq. 2.4): `W·t = f·d + m·δ`.
//! - Stiffness acts on the *spatial transpose* `x = tˢ = (d, δ)` of the twist; the restoring
//!   wrench is `W = −K·x` (thesis Eq. 3.36; `docs/architecture.md`, Conventions).
//! - Planar versions (Eq. 2.11–2.12): `t = (δ_z, d_x, d_y)`, `W = (f_x, f_y, m_z)`.
//!
//! All quantities are in SI: N, N·m, rad, m. The frame a vector is expressed in is the
//! caller's; the doc of each function says which point is the reference.

use nalgebra::{Isometry3, Point3, Vector2, Vector3, Vector6};
use serde::{Deserialize, Serialize};

/// Sign of the virtual work of a wrench against a twist (thesis Def. 2.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Reciprocity {
    /// Zero virtual work (within tolerance): the twist is a degree of freedom of the wrench.
    Reciprocal,
    /// Strictly positive virtual work: the motion breaks the contact (half-freedom).
    Repelling,
    /// Strictly negative virtual work: the motion is opposed by the wrench.
    Contrary,
}

impl Reciprocity {
    /// Classifies a virtual work value; `|work| ≤ tol` is reciprocal.
    pub fn classify(work: f64, tol: f64) -> Self {
        if work > tol {
            Reciprocity::Repelling
        } else if work < -tol {
            Reciprocity::Contrary
        } else {
            Reciprocity::Reciprocal
        }
    }
}

/// A line vector in Plücker coordinates (thesis Eq. 2.1): direction `s` (magnitude included)
/// and its moment `r × s` about the origin, for any point `r` on the line of action.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LineVector {
    /// Upper Plücker vector: direction times magnitude.
    pub direction: Vector3<f64>,
    /// Lower Plücker vector: moment of the vector about the origin, `r × direction`.
    pub moment: Vector3<f64>,
}

impl LineVector {
    /// The line vector of magnitude-and-direction `s` along the line through `r` (Eq. 2.1).
    pub fn through(r: &Point3<f64>, s: &Vector3<f64>) -> Self {
        Self {
            direction: *s,
            moment: r.coords.cross(s),
        }
    }

    /// The point of the line of action closest to the origin, `s × (r × s) / |s|²`;
    /// `None` for a zero direction (a free vector has no line).
    pub fn closest_point_to_origin(&self) -> Option<Point3<f64>> {
        let n2 = self.direction.norm_squared();
        (n2 > 0.0).then(|| Point3::from(self.direction.cross(&self.moment) / n2))
    }

    /// Plücker condition `direction · moment = 0`, which every line vector satisfies.
    pub fn plucker_residual(&self) -> f64 {
        self.direction.dot(&self.moment)
    }
}

/// A spatial twist `t = (δ, d)` (thesis Eq. 2.2): rotation vector δ (rad) and displacement d (m)
/// of the reference point.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Twist {
    /// Rotation vector δ, rad (direction = axis, norm = angle).
    pub rotation: Vector3<f64>,
    /// Displacement d of the reference point, m.
    pub translation: Vector3<f64>,
}

/// A spatial wrench `W = (f, m)` (thesis Eq. 2.3): force f (N) and moment m (N·m) about the
/// reference point.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Wrench {
    /// Force f, N.
    pub force: Vector3<f64>,
    /// Moment m about the reference point, N·m.
    pub moment: Vector3<f64>,
}

impl Twist {
    /// The zero twist.
    pub fn zero() -> Self {
        Self::default()
    }

    /// Builds a twist from its parts (δ, d).
    pub fn new(rotation: Vector3<f64>, translation: Vector3<f64>) -> Self {
        Self {
            rotation,
            translation,
        }
    }

    /// A pure translation `d` (a free vector, Eq. 2.1 with zero upper part).
    pub fn translation(d: Vector3<f64>) -> Self {
        Self::new(Vector3::zeros(), d)
    }

    /// A rotation `δ` (rad, axis direction × angle) about the axis through `r`:
    /// `t = (δ, r × δ)` (Eq. 2.2).
    pub fn rotation_about(r: &Point3<f64>, delta: Vector3<f64>) -> Self {
        Self::new(delta, r.coords.cross(&delta))
    }

    /// The 6-vector `(δ, d)`.
    pub fn to_vector(&self) -> Vector6<f64> {
        stack(&self.rotation, &self.translation)
    }

    /// From the 6-vector `(δ, d)`.
    pub fn from_vector(v: &Vector6<f64>) -> Self {
        Self::new(v.fixed_rows::<3>(0).into(), v.fixed_rows::<3>(3).into())
    }

    /// The spatial transpose `tˢ = (d, δ)` (§2.2.2): the displacement vector stiffness acts on.
    pub fn spatial_transpose(&self) -> Vector6<f64> {
        stack(&self.translation, &self.rotation)
    }

    /// The twist whose spatial transpose is `x = (d, δ)`.
    pub fn from_displacement(x: &Vector6<f64>) -> Self {
        Self::new(x.fixed_rows::<3>(3).into(), x.fixed_rows::<3>(0).into())
    }

    /// Displacement of the material point at `p` (reference point is the origin): `d + δ × p`.
    pub fn velocity_at(&self, p: &Point3<f64>) -> Vector3<f64> {
        self.translation + self.rotation.cross(&p.coords)
    }

    /// The same motion with reference point moved from the origin to `q`:
    /// `d_q = d + δ × q`.
    pub fn about(&self, q: &Point3<f64>) -> Self {
        Self::new(self.rotation, self.velocity_at(q))
    }

    /// The same motion expressed in another frame: `X` maps coordinates of the current frame
    /// into the new one (rotates both parts and moves the reference point to the new origin).
    pub fn transformed(&self, x: &Isometry3<f64>) -> Self {
        let r = x.rotation;
        let delta = r * self.rotation;
        // Reference point was the old origin, now at x.translation in the new frame.
        let d_old_origin = r * self.translation;
        let t = x.translation.vector;
        // d at the new origin = d_at_old_origin + δ × (new_origin − old_origin) = d − δ × t.
        Self::new(delta, d_old_origin - delta.cross(&t))
    }

    /// Euclidean norm of the 6-vector (only meaningful with consistent length scaling).
    pub fn norm(&self) -> f64 {
        self.to_vector().norm()
    }

    /// Whether all components are finite.
    pub fn is_finite(&self) -> bool {
        self.to_vector().iter().all(|v| v.is_finite())
    }
}

impl Wrench {
    /// The zero wrench.
    pub fn zero() -> Self {
        Self::default()
    }

    /// Builds a wrench from its parts (f, m).
    pub fn new(force: Vector3<f64>, moment: Vector3<f64>) -> Self {
        Self { force, moment }
    }

    /// The wrench of a force `f` acting at (any point on its line through) `r`:
    /// `W = (f, r × f)` (Eq. 2.3).
    pub fn from_force_at(f: Vector3<f64>, r: &Point3<f64>) -> Self {
        Self::new(f, r.coords.cross(&f))
    }

    /// A pure moment (free vector).
    pub fn pure_moment(m: Vector3<f64>) -> Self {
        Self::new(Vector3::zeros(), m)
    }

    /// The 6-vector `(f, m)`.
    pub fn to_vector(&self) -> Vector6<f64> {
        stack(&self.force, &self.moment)
    }

    /// From the 6-vector `(f, m)`.
    pub fn from_vector(v: &Vector6<f64>) -> Self {
        Self::new(v.fixed_rows::<3>(0).into(), v.fixed_rows::<3>(3).into())
    }

    /// Virtual work against an infinitesimal twist (Def. 2.1, Eq. 2.4): `f·d + m·δ`.
    /// Both must share the reference point and frame.
    pub fn virtual_work(&self, t: &Twist) -> f64 {
        self.force.dot(&t.translation) + self.moment.dot(&t.rotation)
    }

    /// Reciprocal / repelling / contrary (Def. 2.2) with tolerance `tol` on the work, J.
    pub fn reciprocity(&self, t: &Twist, tol: f64) -> Reciprocity {
        Reciprocity::classify(self.virtual_work(t), tol)
    }

    /// The same wrench with the moment taken about `q` instead of the origin:
    /// `m_q = m − q × f`.
    pub fn about(&self, q: &Point3<f64>) -> Self {
        Self::new(self.force, self.moment - q.coords.cross(&self.force))
    }

    /// The same wrench expressed in another frame: `X` maps coordinates of the current frame into
    /// the new one (the reference point moves from the old origin to the new origin).
    pub fn transformed(&self, x: &Isometry3<f64>) -> Self {
        let f = x.rotation * self.force;
        let m_old_origin = x.rotation * self.moment;
        let t = x.translation.vector;
        // moment about the new origin = m_old + (old_origin − new_origin) × f = m + t × f.
        Self::new(f, m_old_origin + t.cross(&f))
    }

    /// The line vector of the force part, when the wrench is a pure force (`f·m = 0`, `f ≠ 0`).
    pub fn as_line(&self) -> LineVector {
        LineVector {
            direction: self.force,
            moment: self.moment,
        }
    }

    /// Whether all components are finite.
    pub fn is_finite(&self) -> bool {
        self.to_vector().iter().all(|v| v.is_finite())
    }
}

impl std::ops::Add for Wrench {
    type Output = Wrench;
    fn add(self, o: Wrench) -> Wrench {
        Wrench::new(self.force + o.force, self.moment + o.moment)
    }
}

impl std::ops::Sub for Wrench {
    type Output = Wrench;
    fn sub(self, o: Wrench) -> Wrench {
        Wrench::new(self.force - o.force, self.moment - o.moment)
    }
}

impl std::ops::Mul<f64> for Wrench {
    type Output = Wrench;
    fn mul(self, s: f64) -> Wrench {
        Wrench::new(self.force * s, self.moment * s)
    }
}

impl std::ops::Neg for Wrench {
    type Output = Wrench;
    fn neg(self) -> Wrench {
        Wrench::new(-self.force, -self.moment)
    }
}

impl std::iter::Sum for Wrench {
    fn sum<I: Iterator<Item = Wrench>>(iter: I) -> Wrench {
        iter.fold(Wrench::zero(), |a, b| a + b)
    }
}

impl std::ops::Add for Twist {
    type Output = Twist;
    fn add(self, o: Twist) -> Twist {
        Twist::new(self.rotation + o.rotation, self.translation + o.translation)
    }
}

impl std::ops::Mul<f64> for Twist {
    type Output = Twist;
    fn mul(self, s: f64) -> Twist {
        Twist::new(self.rotation * s, self.translation * s)
    }
}

impl std::ops::Neg for Twist {
    type Output = Twist;
    fn neg(self) -> Twist {
        Twist::new(-self.rotation, -self.translation)
    }
}

/// A planar twist `t = (δ_z, d_x, d_y)` (thesis Eq. 2.11).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Twist2 {
    /// Rotation about z, rad (counter-clockwise positive).
    pub rotation: f64,
    /// Displacement of the reference point in the plane, m.
    pub translation: Vector2<f64>,
}

/// A planar wrench `W = (f_x, f_y, m_z)` (thesis Eq. 2.12).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Wrench2 {
    /// Force in the plane, N.
    pub force: Vector2<f64>,
    /// Moment about z through the reference point, N·m.
    pub moment: f64,
}

/// The planar cross product `a × b = a_x b_y − a_y b_x` (z component of the 3D cross product).
pub fn cross2(a: &Vector2<f64>, b: &Vector2<f64>) -> f64 {
    a.x * b.y - a.y * b.x
}

impl Twist2 {
    /// Builds a planar twist (δ_z, d).
    pub fn new(rotation: f64, translation: Vector2<f64>) -> Self {
        Self {
            rotation,
            translation,
        }
    }

    /// A rotation δ (rad, CCW) about the point `r`: the origin moves by `δ ẑ × (0 − r)`.
    pub fn rotation_about(r: &Vector2<f64>, delta: f64) -> Self {
        Self::new(delta, Vector2::new(delta * r.y, -delta * r.x))
    }

    /// Displacement of the material point at `p`: `d + δ ẑ × p`.
    pub fn velocity_at(&self, p: &Vector2<f64>) -> Vector2<f64> {
        self.translation + Vector2::new(-self.rotation * p.y, self.rotation * p.x)
    }

    /// The centre of rotation, `None` for a pure translation.
    pub fn center(&self) -> Option<Vector2<f64>> {
        (self.rotation != 0.0).then(|| {
            Vector2::new(
                -self.translation.y / self.rotation,
                self.translation.x / self.rotation,
            )
        })
    }

    /// The 3-vector `(δ_z, d_x, d_y)`.
    pub fn to_vector(&self) -> nalgebra::Vector3<f64> {
        nalgebra::Vector3::new(self.rotation, self.translation.x, self.translation.y)
    }

    /// The spatial transpose `(d_x, d_y, δ_z)`, the displacement stiffness acts on.
    pub fn spatial_transpose(&self) -> nalgebra::Vector3<f64> {
        nalgebra::Vector3::new(self.translation.x, self.translation.y, self.rotation)
    }

    /// The 3D twist of this planar motion (rotation about z).
    pub fn to_3d(&self) -> Twist {
        Twist::new(
            Vector3::new(0.0, 0.0, self.rotation),
            Vector3::new(self.translation.x, self.translation.y, 0.0),
        )
    }
}

impl Wrench2 {
    /// Builds a planar wrench (f, m_z).
    pub fn new(force: Vector2<f64>, moment: f64) -> Self {
        Self { force, moment }
    }

    /// The wrench of a force `f` acting at `r`: `(f, r × f)` (Eq. 2.12).
    pub fn from_force_at(f: Vector2<f64>, r: &Vector2<f64>) -> Self {
        Self::new(f, cross2(r, &f))
    }

    /// The 3-vector `(f_x, f_y, m_z)`.
    pub fn to_vector(&self) -> nalgebra::Vector3<f64> {
        nalgebra::Vector3::new(self.force.x, self.force.y, self.moment)
    }

    /// From the 3-vector `(f_x, f_y, m_z)`.
    pub fn from_vector(v: &nalgebra::Vector3<f64>) -> Self {
        Self::new(Vector2::new(v.x, v.y), v.z)
    }

    /// Virtual work against a planar twist (Def. 2.1): `f·d + m δ`.
    pub fn virtual_work(&self, t: &Twist2) -> f64 {
        self.force.dot(&t.translation) + self.moment * t.rotation
    }

    /// Reciprocal / repelling / contrary (Def. 2.2).
    pub fn reciprocity(&self, t: &Twist2, tol: f64) -> Reciprocity {
        Reciprocity::classify(self.virtual_work(t), tol)
    }

    /// The same wrench with the moment about `q`: `m_q = m − q × f`.
    pub fn about(&self, q: &Vector2<f64>) -> Self {
        Self::new(self.force, self.moment - cross2(q, &self.force))
    }

    /// The 3D wrench of this planar wrench.
    pub fn to_3d(&self) -> Wrench {
        Wrench::new(
            Vector3::new(self.force.x, self.force.y, 0.0),
            Vector3::new(0.0, 0.0, self.moment),
        )
    }
}

fn stack(a: &Vector3<f64>, b: &Vector3<f64>) -> Vector6<f64> {
    Vector6::new(a.x, a.y, a.z, b.x, b.y, b.z)
}

/// The skew-symmetric matrix `[v]×` with `[v]× u = v × u`.
pub fn skew(v: &Vector3<f64>) -> nalgebra::Matrix3<f64> {
    nalgebra::Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};
    use proptest::prelude::*;

    fn v3() -> impl Strategy<Value = Vector3<f64>> {
        (-1.0..1.0f64, -1.0..1.0f64, -1.0..1.0f64).prop_map(|(a, b, c)| Vector3::new(a, b, c))
    }

    proptest! {
        #[test]
        fn virtual_work_is_invariant_under_reference_change(f in v3(), r in v3(), d in v3(), q in v3(), delta in v3()) {
            let w = Wrench::from_force_at(f, &Point3::from(r));
            let t = Twist::new(delta, d);
            let q = Point3::from(q);
            let a = w.virtual_work(&t);
            let b = w.about(&q).virtual_work(&t.about(&q));
            prop_assert!((a - b).abs() < 1e-12, "work {a} vs {b} after moving the reference");
        }

        #[test]
        fn virtual_work_is_invariant_under_frame_change(f in v3(), m in v3(), d in v3(), delta in v3(), axis in v3(), p in v3()) {
            let x = Isometry3::from_parts(Translation3::from(p), UnitQuaternion::new(axis * 2.0));
            let w = Wrench::new(f, m);
            let t = Twist::new(delta, d);
            let a = w.virtual_work(&t);
            let b = w.transformed(&x).virtual_work(&t.transformed(&x));
            prop_assert!((a - b).abs() < 1e-12, "work {a} vs {b} after a rigid change of frame");
        }

        #[test]
        fn transformed_wrench_matches_force_at_transformed_point(f in v3(), r in v3(), axis in v3(), p in v3()) {
            let x = Isometry3::from_parts(Translation3::from(p), UnitQuaternion::new(axis));
            let r = Point3::from(r);
            let a = Wrench::from_force_at(f, &r).transformed(&x);
            let b = Wrench::from_force_at(x.rotation * f, &(x * r));
            prop_assert!((a.to_vector() - b.to_vector()).norm() < 1e-12);
        }

        #[test]
        fn transformed_twist_moves_points_consistently(d in v3(), delta in v3(), axis in v3(), p in v3(), q in v3()) {
            let x = Isometry3::from_parts(Translation3::from(p), UnitQuaternion::new(axis));
            let t = Twist::new(delta, d);
            let q = Point3::from(q);
            let v_old = x.rotation * t.velocity_at(&q);
            let v_new = t.transformed(&x).velocity_at(&(x * q));
            prop_assert!((v_old - v_new).norm() < 1e-12);
        }

        #[test]
        fn planar_versions_match_3d(fx in -1.0..1.0f64, fy in -1.0..1.0f64, rx in -1.0..1.0f64, ry in -1.0..1.0f64,
                                    dx in -1.0..1.0f64, dy in -1.0..1.0f64, dz in -1.0..1.0f64) {
            let w = Wrench2::from_force_at(Vector2::new(fx, fy), &Vector2::new(rx, ry));
            let t = Twist2::new(dz, Vector2::new(dx, dy));
            prop_assert!((w.virtual_work(&t) - w.to_3d().virtual_work(&t.to_3d())).abs() < 1e-12);
            let w3 = Wrench::from_force_at(Vector3::new(fx, fy, 0.0), &Point3::new(rx, ry, 0.0));
            prop_assert!((w.to_3d().to_vector() - w3.to_vector()).norm() < 1e-12);
            let p = Vector2::new(ry, rx);
            let v3 = t.to_3d().velocity_at(&Point3::new(p.x, p.y, 0.0));
            prop_assert!((t.velocity_at(&p) - v3.xy()).norm() < 1e-12);
        }
    }

    #[test]
    fn rotation_about_a_point_leaves_it_fixed() {
        let r = Point3::new(0.3, -0.2, 0.5);
        let t = Twist::rotation_about(&r, Vector3::new(0.1, 0.4, -0.2));
        assert!(t.velocity_at(&r).norm() < 1e-15);
        let r2 = Vector2::new(0.3, -0.7);
        let t2 = Twist2::rotation_about(&r2, 0.4);
        assert!(t2.velocity_at(&r2).norm() < 1e-15);
        let c = t2.center().expect("rotation has a centre");
        assert!((c - r2).norm() < 1e-15, "centre {c:?} vs {r2:?}");
    }

    #[test]
    fn line_vectors_satisfy_plucker_condition() {
        let l = LineVector::through(&Point3::new(1.0, 2.0, 3.0), &Vector3::new(0.0, 0.0, 2.0));
        assert_eq!(l.plucker_residual(), 0.0);
        let c = l.closest_point_to_origin().expect("non-zero direction");
        assert!((c - Point3::new(1.0, 2.0, 0.0)).norm() < 1e-15, "{c:?}");
    }

    #[test]
    fn reciprocity_signs_follow_def_2_2() {
        // Box on a frictionless floor (Fig. 2.2): the floor pushes up at the origin.
        let w = Wrench::from_force_at(Vector3::z(), &Point3::origin());
        assert_eq!(
            w.reciprocity(&Twist::translation(Vector3::z()), 1e-12),
            Reciprocity::Repelling
        );
        assert_eq!(
            w.reciprocity(&Twist::translation(-Vector3::z()), 1e-12),
            Reciprocity::Contrary
        );
        assert_eq!(
            w.reciprocity(
                &Twist::rotation_about(&Point3::origin(), Vector3::z()),
                1e-12
            ),
            Reciprocity::Reciprocal
        );
    }

    #[test]
    fn spatial_transpose_roundtrips() {
        let t = Twist::new(Vector3::new(1.0, 2.0, 3.0), Vector3::new(4.0, 5.0, 6.0));
        let x = t.spatial_transpose();
        assert_eq!(x, Vector6::new(4.0, 5.0, 6.0, 1.0, 2.0, 3.0));
        assert_eq!(Twist::from_displacement(&x), t);
        assert_eq!(Twist::from_vector(&t.to_vector()), t);
        let w = Wrench::new(Vector3::new(1.0, 0.0, 0.0), Vector3::new(0.0, 1.0, 0.0));
        assert_eq!(w.to_vector().dot(&x), w.virtual_work(&t));
        assert_eq!(
            skew(&t.rotation) * t.translation,
            t.rotation.cross(&t.translation)
        );
    }
}
