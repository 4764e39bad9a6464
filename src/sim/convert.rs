//! nalgebra ↔ Rapier (glam) conversions. Nothing of glam leaves this module's callers.

use nalgebra::{Isometry3, Matrix3, Point3, Quaternion, Translation3, UnitQuaternion, Vector3};
use rapier3d_f64::math::{Matrix, Pose, Rotation, Vector};

#[inline]
pub(crate) fn v(x: &Vector3<f64>) -> Vector {
    Vector::new(x.x, x.y, x.z)
}

#[inline]
pub(crate) fn p(x: &Point3<f64>) -> Vector {
    Vector::new(x.x, x.y, x.z)
}

#[inline]
pub(crate) fn to_na(x: Vector) -> Vector3<f64> {
    Vector3::new(x.x, x.y, x.z)
}

#[inline]
pub(crate) fn to_na_point(x: Vector) -> Point3<f64> {
    Point3::new(x.x, x.y, x.z)
}

#[inline]
pub(crate) fn rot(q: &UnitQuaternion<f64>) -> Rotation {
    let c = q.quaternion().coords; // (i, j, k, w)
    Rotation::from_xyzw(c.x, c.y, c.z, c.w)
}

#[inline]
pub(crate) fn rot_to_na(q: Rotation) -> UnitQuaternion<f64> {
    // Renormalize: glam quaternions drift by rounding only, nalgebra's `Unit` asserts nothing.
    UnitQuaternion::from_quaternion(Quaternion::new(q.w, q.x, q.y, q.z))
}

#[inline]
pub(crate) fn pose(x: &Isometry3<f64>) -> Pose {
    Pose::from_parts(v(&x.translation.vector), rot(&x.rotation))
}

#[inline]
pub(crate) fn iso(x: &Pose) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::from(to_na(x.translation)),
        rot_to_na(x.rotation),
    )
}

#[inline]
pub(crate) fn mat(m: &Matrix3<f64>) -> Matrix {
    Matrix::from_cols(
        Vector::new(m[(0, 0)], m[(1, 0)], m[(2, 0)]),
        Vector::new(m[(0, 1)], m[(1, 1)], m[(2, 1)]),
        Vector::new(m[(0, 2)], m[(1, 2)], m[(2, 2)]),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips() {
        let x = Isometry3::new(Vector3::new(0.1, -0.2, 0.3), Vector3::new(0.4, 0.5, -0.6));
        let y = iso(&pose(&x));
        assert!((x.to_homogeneous() - y.to_homogeneous()).amax() < 1e-15);
        // Same action on a point.
        let q = Point3::new(0.7, 0.8, -0.9);
        let a = x * q;
        let b = to_na_point(pose(&x) * p(&q));
        assert!((a - b).norm() < 1e-15, "{a} vs {b}");
        let m = Matrix3::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0);
        let w = mat(&m) * v(&Vector3::new(1.0, -1.0, 2.0));
        assert!((to_na(w) - m * Vector3::new(1.0, -1.0, 2.0)).norm() < 1e-14);
    }
}
