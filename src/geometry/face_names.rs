//! Face names a person can read for hulls without construction names (`Points`, `Mesh`).
//!
//! A face is named after the nearest of the 26 directions `{-1, 0, 1}³ \ {0}` (normalized) to
//! its outward normal: `+x`, `-z`, `+x-y`, `-x+y+z`, … (the nonzero components in x, y, z
//! order, each with its sign). Inside one direction the faces are ranked: the largest face gets
//! the bare direction name, the next `+x-y.2`, then `+x-y.3`, and so on. A face whose normal is
//! exactly a coordinate axis (to 1e-9) ranks first in its direction, so it is always `+x` … `-z`.
//! Areas and centroids are compared after rounding to 1e-9 of the hull's largest face area and
//! of its size, so ties between congruent faces go by centroid (x, then y, then z, smallest
//! first), never by the hull's triangle order: renumbering or reordering the input points
//! gives the same names.

use super::Polyhedron;
use nalgebra::Vector3;

/// A face normal this close (Euclidean) to a coordinate axis is that axis.
const AXIS_TOL: f64 = 1e-9;

/// Relative rounding of areas and centroid coordinates before they are compared.
const KEY_REL: f64 = 1e-9;

/// A face's sort key: direction index, not an exact axis, negated rounded area, rounded
/// centroid.
type FaceKey = (usize, bool, i64, [i64; 3]);

/// The 26 directions, in the order that breaks an exact tie between two of them (axes first,
/// then two-axis, then three-axis combinations), with their names.
fn directions() -> Vec<(Vector3<f64>, String)> {
    let mut out = Vec::with_capacity(26);
    for count in 1..=3 {
        for code in 0..27i32 {
            let c = [code % 3, (code / 3) % 3, code / 9].map(|k: i32| k - 1);
            if c.iter().filter(|&&k| k != 0).count() != count {
                continue;
            }
            let mut name = String::new();
            for (k, axis) in c.iter().zip(["x", "y", "z"]) {
                match k {
                    1 => name.push_str(&format!("+{axis}")),
                    -1 => name.push_str(&format!("-{axis}")),
                    _ => {}
                }
            }
            let v = Vector3::new(f64::from(c[0]), f64::from(c[1]), f64::from(c[2]));
            out.push((v.normalize(), name));
        }
    }
    out
}

/// One readable name per face of `poly`, in face order (module docs): the nearest of the 26
/// directions to the face's normal, then `.2`, `.3`, … by decreasing area inside a direction.
///
/// O(F log F) in the face count F.
///
/// # Examples
/// ```
/// use graspbench::geometry::{Polyhedron, readable_face_names};
/// use nalgebra::Vector3;
/// let cube: Vec<Vector3<f64>> = (0..8)
///     .map(|k| Vector3::new((k & 1) as f64, ((k >> 1) & 1) as f64, (k >> 2) as f64))
///     .collect();
/// let names = readable_face_names(&Polyhedron::from_points(&cube).unwrap());
/// let mut sorted = names.clone();
/// sorted.sort();
/// assert_eq!(sorted, ["+x", "+y", "+z", "-x", "-y", "-z"]);
/// ```
pub fn readable_face_names(poly: &Polyhedron) -> Vec<String> {
    let dirs = directions();
    let faces = poly.faces();
    let max_area = faces.iter().map(|f| f.area()).fold(0.0, f64::max);
    let size = poly.size().max(f64::MIN_POSITIVE);
    let q = |x: f64, unit: f64| (x / (KEY_REL * unit)).round() as i64;
    // (direction, exact axis first, larger area first, centroid), face index.
    let mut keyed: Vec<(FaceKey, usize)> = faces
        .iter()
        .enumerate()
        .map(|(i, f)| {
            let n = f.normal();
            let (d, _) =
                dirs.iter()
                    .enumerate()
                    .fold((0, f64::NEG_INFINITY), |(bi, bd), (k, (v, _))| {
                        let dot = n.dot(v);
                        if dot > bd { (k, dot) } else { (bi, bd) }
                    });
            let exact = d < 6 && (n - dirs[d].0).norm() < AXIS_TOL;
            let c = f.centroid();
            let key = (
                d,
                !exact,
                -q(f.area(), max_area),
                [q(c.x, size), q(c.y, size), q(c.z, size)],
            );
            (key, i)
        })
        .collect();
    keyed.sort();
    let mut names = vec![String::new(); faces.len()];
    let mut rank = 0;
    for (k, (key, i)) in keyed.iter().enumerate() {
        rank = if k > 0 && keyed[k - 1].0.0 == key.0 {
            rank + 1
        } else {
            1
        };
        let base = &dirs[key.0].1;
        names[*i] = if rank == 1 {
            base.clone()
        } else {
            format!("{base}.{rank}")
        };
    }
    names
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::primitives;
    use nalgebra::{Rotation3, Vector3};

    fn names_by_centroid(poly: &Polyhedron) -> Vec<(String, [i64; 3])> {
        let mut v: Vec<(String, [i64; 3])> = readable_face_names(poly)
            .into_iter()
            .zip(poly.faces())
            .map(|(n, f)| (n, f.centroid().map(|c| (c * 1e9).round() as i64).into()))
            .collect();
        v.sort();
        v
    }

    /// The 26 names are distinct and each direction is named as documented.
    #[test]
    fn the_26_directions_have_the_documented_names() {
        let d = directions();
        assert_eq!(d.len(), 26);
        let mut names: Vec<&str> = d.iter().map(|(_, n)| n.as_str()).collect();
        let mut axes = names[..6].to_vec();
        axes.sort_unstable();
        assert_eq!(axes, ["+x", "+y", "+z", "-x", "-y", "-z"]);
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), 26);
        for (v, n) in &d {
            let parsed: Vector3<f64> = ["x", "y", "z"]
                .map(|a| {
                    if n.contains(&format!("+{a}")) {
                        1.0
                    } else if n.contains(&format!("-{a}")) {
                        -1.0
                    } else {
                        0.0
                    }
                })
                .into();
            assert!((parsed.normalize() - v).norm() < 1e-15, "{n}: {v:?}");
        }
    }

    /// A hexagonal prism: the caps are `±z`, the sides are named by their nearest direction,
    /// and two sides in one direction are ranked by area.
    #[test]
    fn prism_sides_are_named_by_direction_and_area() {
        let p = primitives::regular_prism(6, 0.02, 0.04).expect("prism");
        let pts: Vec<Vector3<f64>> = p.vertices().to_vec();
        let hull = Polyhedron::from_points(&pts).expect("hull");
        let mut names = readable_face_names(&hull);
        names.sort();
        // Side normals at 30° + k·60°: ±y exactly, and four sides nearest ±x±y.
        assert_eq!(
            names,
            ["+x+y", "+x-y", "+y", "+z", "-x+y", "-x-y", "-y", "-z"]
        );
        // A box whose +x side is split into a large and a small face by a bevel.
        let bevel = [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(0.04, 0.0, 0.0),
            Vector3::new(0.0, 0.03, 0.0),
            Vector3::new(0.04, 0.03, 0.0),
            Vector3::new(0.0, 0.0, 0.02),
            Vector3::new(0.035, 0.0, 0.02),
            Vector3::new(0.0, 0.03, 0.02),
            Vector3::new(0.035, 0.03, 0.02),
            Vector3::new(0.04, 0.0, 0.005),
            Vector3::new(0.04, 0.03, 0.005),
        ];
        let hull = Polyhedron::from_points(&bevel).expect("hull");
        let names = readable_face_names(&hull);
        // The bevel's normal (3, 0, 1)/√10, 18° from +x, is nearest +x, and larger than the
        // exact +x face, which still ranks first.
        let bevel_face = hull
            .faces()
            .iter()
            .position(|f| f.normal().x > 0.5 && f.normal().z > 0.1)
            .expect("bevel");
        assert_eq!(names[bevel_face], "+x.2");
        let x_face = hull
            .faces()
            .iter()
            .position(|f| (f.normal() - Vector3::x()).norm() < 1e-12)
            .expect("+x");
        assert_eq!(names[x_face], "+x");
    }

    /// Reordering the input points (hence the hull's triangles and faces) keeps every face's
    /// name, on a symmetric hull with many congruent faces in one direction.
    #[test]
    fn names_do_not_depend_on_the_point_order() {
        let p = primitives::regular_prism(40, 0.02, 0.04).expect("prism");
        let rot = Rotation3::from_euler_angles(0.0, 0.0, 0.013);
        let mut pts: Vec<Vector3<f64>> = p.vertices().iter().map(|v| rot * v).collect();
        let first = names_by_centroid(&Polyhedron::from_points(&pts).expect("hull"));
        let mut s = 7u64;
        for _ in 0..5 {
            for i in (1..pts.len()).rev() {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                pts.swap(i, (s % (i as u64 + 1)) as usize);
            }
            let again = names_by_centroid(&Polyhedron::from_points(&pts).expect("hull"));
            assert_eq!(first, again);
        }
        let names: Vec<&str> = first.iter().map(|(n, _)| n.as_str()).collect();
        assert!(names.contains(&"+x.5"), "{names:?}");
    }
}
