//! Minimum enclosing sphere — the thesis' object "size" is its diameter (used to normalize
//! stiffness, `docs/architecture.md`, Normalization).

use nalgebra::{Matrix3, Vector3};

/// A sphere: center (m, object frame) and radius (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sphere {
    /// Center, m.
    pub center: Vector3<f64>,
    /// Radius, m.
    pub radius: f64,
}

impl Sphere {
    fn contains(&self, p: &Vector3<f64>) -> bool {
        // Relative slack so that co-spherical points (all 8 box corners) are accepted despite
        // rounding; it inflates the radius test by 1e-10 of the radius, far below any tolerance
        // that matters downstream.
        (p - self.center).norm() <= self.radius * (1.0 + 1e-10) + f64::MIN_POSITIVE
    }
}

/// The exact minimum enclosing sphere of `points` (Welzl 1991, in the iterative
/// "move-through" form of de Berg et al. §4.7 extended to 3D: four nested loops, each fixing one
/// more boundary point).
///
/// Expected time O(n) after a deterministic pseudo-random shuffle (fixed seed, so results are
/// reproducible). The minimum enclosing sphere is unique, hence the result is invariant under
/// rigid motions up to rounding. Returns a zero sphere at the origin for an empty slice.
/// Degenerate boundary sets (collinear triples, coplanar quadruples) fall back to the smallest
/// enclosing sphere of their subsets, which is what the exact algorithm requires there.
///
/// ## Reference
/// E. Welzl, *Smallest enclosing disks (balls and ellipsoids)*, LNCS 555, 1991.
pub fn min_enclosing_sphere(points: &[Vector3<f64>]) -> Sphere {
    let mut p: Vec<Vector3<f64>> = points.to_vec();
    // Deterministic Fisher–Yates shuffle (splitmix64).
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    for i in (1..p.len()).rev() {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        let j = (z % (i as u64 + 1)) as usize;
        p.swap(i, j);
    }
    let Some(&first) = p.first() else {
        return Sphere {
            center: Vector3::zeros(),
            radius: 0.0,
        };
    };
    let mut ball = Sphere {
        center: first,
        radius: 0.0,
    };
    for i in 1..p.len() {
        if !ball.contains(&p[i]) {
            ball = with_one(&p[..i], p[i]);
        }
    }
    ball
}

fn with_one(p: &[Vector3<f64>], q: Vector3<f64>) -> Sphere {
    let mut ball = Sphere {
        center: q,
        radius: 0.0,
    };
    for j in 0..p.len() {
        if !ball.contains(&p[j]) {
            ball = with_two(&p[..j], q, p[j]);
        }
    }
    ball
}

fn with_two(p: &[Vector3<f64>], q1: Vector3<f64>, q2: Vector3<f64>) -> Sphere {
    let mut ball = diametral(q1, q2);
    for k in 0..p.len() {
        if !ball.contains(&p[k]) {
            ball = with_three(&p[..k], q1, q2, p[k]);
        }
    }
    ball
}

fn with_three(p: &[Vector3<f64>], q1: Vector3<f64>, q2: Vector3<f64>, q3: Vector3<f64>) -> Sphere {
    let mut ball = circle(q1, q2, q3);
    for &q4 in p {
        if !ball.contains(&q4) {
            ball = sphere4(q1, q2, q3, q4);
        }
    }
    ball
}

fn diametral(a: Vector3<f64>, b: Vector3<f64>) -> Sphere {
    Sphere {
        center: 0.5 * (a + b),
        radius: 0.5 * (a - b).norm(),
    }
}

/// Smallest sphere with `q1, q2, q3` on its boundary: their circumcircle, or — if they are
/// (near-)collinear — the diametral sphere of the farthest pair.
fn circle(q1: Vector3<f64>, q2: Vector3<f64>, q3: Vector3<f64>) -> Sphere {
    let a = q2 - q1;
    let b = q3 - q1;
    let axb = a.cross(&b);
    let d = axb.norm_squared();
    let scale = a.norm_squared().max(b.norm_squared());
    if d <= 1e-24 * scale * scale {
        return [diametral(q1, q2), diametral(q1, q3), diametral(q2, q3)]
            .into_iter()
            .fold(
                diametral(q1, q2),
                |m, s| if s.radius > m.radius { s } else { m },
            );
    }
    let c = (a.norm_squared() * b - b.norm_squared() * a).cross(&axb) / (2.0 * d);
    Sphere {
        center: q1 + c,
        radius: c.norm(),
    }
}

/// Circumsphere of four points, or — if they are (near-)coplanar — the smallest of the
/// boundary circles of their triples that encloses all four.
fn sphere4(q1: Vector3<f64>, q2: Vector3<f64>, q3: Vector3<f64>, q4: Vector3<f64>) -> Sphere {
    let a = q2 - q1;
    let b = q3 - q1;
    let c = q4 - q1;
    let m = Matrix3::from_rows(&[a.transpose(), b.transpose(), c.transpose()]);
    let det = m.determinant();
    let scale = a.norm().max(b.norm()).max(c.norm());
    if det.abs() > 1e-12 * scale * scale * scale
        && let Some(inv) = m.try_inverse()
    {
        let rhs = 0.5 * Vector3::new(a.norm_squared(), b.norm_squared(), c.norm_squared());
        let x = inv * rhs;
        return Sphere {
            center: q1 + x,
            radius: x.norm(),
        };
    }
    let all = [q1, q2, q3, q4];
    let mut best: Option<Sphere> = None;
    for skip in 0..4 {
        let t: Vec<_> = (0..4).filter(|&i| i != skip).map(|i| all[i]).collect();
        let s = circle(t[0], t[1], t[2]);
        if all.iter().all(|p| s.contains(p)) && best.is_none_or(|b| s.radius < b.radius) {
            best = Some(s);
        }
    }
    best.unwrap_or_else(|| circle(q1, q2, q3))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Brute force: the smallest over all spheres determined by 2, 3 or 4 points that contain
    /// every point.
    fn brute(p: &[Vector3<f64>]) -> f64 {
        let n = p.len();
        let mut best = f64::INFINITY;
        let ok = |s: &Sphere| {
            p.iter()
                .all(|q| (q - s.center).norm() <= s.radius * (1.0 + 1e-9))
        };
        for i in 0..n {
            for j in i + 1..n {
                let s = diametral(p[i], p[j]);
                if ok(&s) {
                    best = best.min(s.radius);
                }
                for k in j + 1..n {
                    let s = circle(p[i], p[j], p[k]);
                    if ok(&s) {
                        best = best.min(s.radius);
                    }
                    for l in k + 1..n {
                        let s = sphere4(p[i], p[j], p[k], p[l]);
                        if ok(&s) {
                            best = best.min(s.radius);
                        }
                    }
                }
            }
        }
        best
    }

    #[test]
    fn box_corners() {
        let mut p = vec![];
        for i in 0..8 {
            p.push(Vector3::new(
                if i & 1 == 0 { -1.0 } else { 1.0 },
                if i & 2 == 0 { -2.0 } else { 2.0 },
                if i & 4 == 0 { -3.0 } else { 3.0 },
            ));
        }
        let s = min_enclosing_sphere(&p);
        assert!(
            (s.radius - 14f64.sqrt()).abs() < 1e-12,
            "radius {}",
            s.radius
        );
        assert!(s.center.norm() < 1e-12);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]
        #[test]
        fn matches_brute_force(pts in prop::collection::vec((-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0), 1..11)) {
            let p: Vec<_> = pts.iter().map(|&(x, y, z)| Vector3::new(x, y, z)).collect();
            let s = min_enclosing_sphere(&p);
            for q in &p {
                prop_assert!((q - s.center).norm() <= s.radius * (1.0 + 1e-9) + 1e-15);
            }
            if p.len() >= 2 {
                let b = brute(&p);
                prop_assert!((s.radius - b).abs() <= 1e-9 * b.max(1e-12), "welzl {} brute {}", s.radius, b);
            }
        }
    }
}
