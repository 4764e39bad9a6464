//! Geometry shared by both sinks: what to draw for cones, regions, springs and stiffness
//! ellipsoids. Pure functions of plain data, so both files show the same shapes.

use nalgebra::{
    Matrix3, Matrix6, Point3, Rotation3, SymmetricEigen, Unit, UnitQuaternion, Vector3,
};

use super::{ConeSpec, ObjectMesh, Region};

/// Number of segments of a drawn cone rim; 24 keeps a 30° cone visibly round.
pub(crate) const CONE_SEGMENTS: usize = 24;
/// Generator lines drawn from the apex to the rim.
pub(crate) const CONE_GENERATORS: usize = 8;

/// Unit normal of a planar polygon by Newell's method (robust to collinear vertices), taken
/// about the first vertex for accuracy far from the origin; `None` when twice the area is
/// below 1e-12 of the squared extent (rounding of f64 coordinates is ~1e-16 of it).
pub(crate) fn polygon_normal(vertices: &[Point3<f64>]) -> Option<Unit<Vector3<f64>>> {
    let p0 = vertices.first()?;
    let mut n = Vector3::zeros();
    let mut extent2: f64 = 0.0;
    for (i, a) in vertices.iter().enumerate() {
        let b = &vertices[(i + 1) % vertices.len()];
        n += (a - p0).cross(&(b - p0));
        extent2 = extent2.max((a - p0).norm_squared());
    }
    if n.norm() <= 1e-12 * extent2 || extent2 == 0.0 {
        return None;
    }
    Some(Unit::new_normalize(n))
}

/// Size of the object for drawing: diagonal of its bounding box, m (1 cm if it has no vertices,
/// so an empty scene still draws visible cones and springs).
pub(crate) fn object_size(mesh: &ObjectMesh) -> f64 {
    let mut it = mesh.vertices_O.iter();
    let Some(first) = it.next() else {
        return 0.01;
    };
    let (mut lo, mut hi) = (first.coords, first.coords);
    for p in it {
        lo = lo.inf(&p.coords);
        hi = hi.sup(&p.coords);
    }
    let d = (hi - lo).norm();
    if d > 0.0 { d } else { 0.01 }
}

/// Flat-shaded triangle soup of a mesh: three vertices and three copies of the face normal per
/// triangle, so shared vertices do not smooth the edges of a polyhedron.
pub(crate) fn flat_soup(
    vertices: &[Point3<f64>],
    triangles: &[[u32; 3]],
) -> (Vec<[f32; 3]>, Vec<[f32; 3]>) {
    let mut pos = Vec::with_capacity(3 * triangles.len());
    let mut nrm = Vec::with_capacity(3 * triangles.len());
    for t in triangles {
        let [a, b, c] = t.map(|i| vertices[i as usize]);
        let n = Unit::try_new((b - a).cross(&(c - a)), 1e-300).map_or([0.0; 3], |n| f32x3(&n));
        for p in [a, b, c] {
            pos.push(f32x3(&p.coords));
            nrm.push(n);
        }
    }
    (pos, nrm)
}

/// A region polygon lifted by `offset` along its normal (so it is drawn above the face), and
/// its fan triangulation (valid for the convex polygons that independent regions are).
pub(crate) fn region_fan(region: &Region, offset: f64) -> (Vec<Point3<f64>>, Vec<[u32; 3]>) {
    let n = polygon_normal(&region.vertices_O).map_or(Vector3::zeros(), |n| n.into_inner());
    let pts: Vec<Point3<f64>> = region.vertices_O.iter().map(|p| p + n * offset).collect();
    let tris = (1..pts.len() as u32 - 1).map(|i| [0, i, i + 1]).collect();
    (pts, tris)
}

/// Line segments drawing a friction cone of height `height`: the rim as `CONE_SEGMENTS`
/// segments and `CONE_GENERATORS` lines from the apex (thesis §2.3.1: half-angle atan μ).
pub(crate) fn cone_segments(cone: &ConeSpec, height: f64) -> Vec<[Point3<f64>; 2]> {
    let axis = cone.axis_O.into_inner();
    let (u, v) = orthonormal_pair(&cone.axis_O);
    let r = height * cone.half_angle.tan();
    let centre = cone.apex_O + axis * height;
    let rim = |k: usize| {
        let a = std::f64::consts::TAU * k as f64 / CONE_SEGMENTS as f64;
        centre + (u * a.cos() + v * a.sin()) * r
    };
    let mut out = Vec::with_capacity(CONE_SEGMENTS + CONE_GENERATORS);
    for k in 0..CONE_SEGMENTS {
        out.push([rim(k), rim(k + 1)]);
    }
    for g in 0..CONE_GENERATORS {
        out.push([cone.apex_O, rim(g * CONE_SEGMENTS / CONE_GENERATORS)]);
    }
    out
}

/// Two unit vectors completing `n` to a right-handed orthonormal basis (u, v, n).
pub(crate) fn orthonormal_pair(n: &Unit<Vector3<f64>>) -> (Vector3<f64>, Vector3<f64>) {
    let pick = if n.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let u = n.cross(&pick).normalize();
    let v = n.cross(&u);
    (u, v)
}

/// The rotation taking +x to `dir` (Foxglove arrows point along their local +x).
pub(crate) fn rotation_x_to(dir: &Vector3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::rotation_between(&Vector3::x(), dir).unwrap_or_else(|| {
        // `dir` is (anti)parallel to x or zero: a half turn about z maps +x to −x.
        if dir.x < 0.0 {
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI)
        } else {
            UnitQuaternion::identity()
        }
    })
}

/// A stiffness ellipsoid, in O.
#[allow(non_snake_case)]
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Ellipsoid {
    /// Centre in O, m.
    pub center_O: Point3<f64>,
    /// Half-lengths along the principal axes, m.
    pub half_sizes: Vector3<f64>,
    /// Orientation whose columns are the principal axes (right-handed).
    pub rotation: UnitQuaternion<f64>,
    /// Eigenvalues of sym(K_t), N/m, in the order of `half_sizes`.
    pub eigenvalues: Vector3<f64>,
}

impl Ellipsoid {
    /// Ellipsoid of the translational block K_t (thesis Eq. 3.36) of `K`: principal axes the
    /// eigenvectors of sym(K_t) = (K_t + K_tᵀ)/2, half-lengths |λᵢ|/max|λ|·scale; `None` if
    /// K_t = 0. Cost: one 3×3 symmetric eigen-decomposition.
    #[allow(non_snake_case)]
    pub fn from_translational_block(
        K: &Matrix6<f64>,
        center_O: Point3<f64>,
        scale: f64,
    ) -> Option<Self> {
        let kt: Matrix3<f64> = K.fixed_view::<3, 3>(0, 0).into_owned();
        let sym = (kt + kt.transpose()) * 0.5;
        let eig = SymmetricEigen::new(sym);
        let max = eig.eigenvalues.amax();
        if max <= 0.0 || !max.is_finite() {
            return None;
        }
        let mut axes = eig.eigenvectors;
        if axes.determinant() < 0.0 {
            axes.column_mut(2).neg_mut();
        }
        let rotation =
            UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(axes));
        Some(Self {
            center_O,
            half_sizes: eig.eigenvalues.map(|l| l.abs() / max * scale),
            rotation,
            eigenvalues: eig.eigenvalues,
        })
    }

    /// Whether some translation is unresisted or destabilized (an eigenvalue < 0).
    pub fn unstable(&self) -> bool {
        self.eigenvalues.iter().any(|&l| l < 0.0)
    }
}

/// A chart of curves `(x, y)` drawn in a 2D view (Rerun has no x–y plot): axes from the
/// origin (or the curves' least x and y), ticks at round steps with their labels, and the
/// curves mapped into a box of [`CHART_WIDTH`] × [`CHART_HEIGHT`] drawing units, y up (the 2D
/// view's y points down). The box does not depend on the data, so a view fitted to the first
/// chart still fits a later one.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Chart {
    /// The two axes, as strips.
    pub(crate) axes: Vec<Vec<[f32; 2]>>,
    /// Tick marks, as two-point strips.
    pub(crate) ticks: Vec<Vec<[f32; 2]>>,
    /// Labels (tick values and axis titles) and where they go.
    pub(crate) labels: Vec<([f32; 2], String)>,
    /// The curves, in the order given.
    pub(crate) curves: Vec<Vec<[f32; 2]>>,
}

/// The chart's box, in drawing units.
pub(crate) const CHART_WIDTH: f64 = 100.0;
/// See [`CHART_WIDTH`].
pub(crate) const CHART_HEIGHT: f64 = 60.0;

/// A round step (1, 2 or 5 × 10ᵏ) giving about `n` intervals over `span` (> 0).
pub(crate) fn nice_step(span: f64, n: f64) -> f64 {
    let raw = span / n;
    let k = 10f64.powf(raw.log10().floor());
    let m = raw / k;
    k * if m <= 1.0 {
        1.0
    } else if m <= 2.0 {
        2.0
    } else if m <= 5.0 {
        5.0
    } else {
        10.0
    }
}

/// The chart of `curves` (finite points): tick labels are the values, the last of each axis
/// followed by its unit (`x_unit`, `y_unit`), so that no title needs room beyond the axes.
pub(crate) fn chart(curves: &[&[(f64, f64)]], x_unit: &str, y_unit: &str) -> Chart {
    let pts = || curves.iter().flat_map(|c| c.iter());
    // The ranges end on a tick; an empty or flat range is 0 to 1.
    let range = |v0: f64, v1: f64| {
        let v1 = if v1 - v0 > 1e-12 * v0.abs().max(1.0) {
            v1
        } else {
            v0 + 1.0
        };
        let d = nice_step(v1 - v0, 5.0);
        ((v0 / d).floor() * d, (v1 / d).ceil() * d)
    };
    let (x0, x1) = range(
        pts().map(|p| p.0).fold(0.0f64, f64::min),
        pts().map(|p| p.0).fold(0.0f64, f64::max),
    );
    let (y0, y1) = range(
        pts().map(|p| p.1).fold(0.0f64, f64::min),
        pts().map(|p| p.1).fold(0.0f64, f64::max),
    );
    let (wx, wy) = (x1 - x0, y1 - y0);
    let at = |x: f64, y: f64| {
        [
            ((x - x0) / wx * CHART_WIDTH) as f32,
            (-(y - y0) / wy * CHART_HEIGHT) as f32,
        ]
    };
    let (dx, dy) = (nice_step(wx, 5.0), nice_step(wy, 5.0));
    let tick = 0.015 * CHART_WIDTH;
    let mut c = Chart {
        axes: vec![vec![at(x0, y0), at(x1, y0)], vec![at(x0, y0), at(x0, y1)]],
        ticks: Vec::new(),
        labels: Vec::new(),
        curves: curves
            .iter()
            .map(|c| c.iter().map(|&(x, y)| at(x, y)).collect())
            .collect(),
    };
    let digits = |step: f64| (-step.log10().floor()).max(0.0) as usize;
    // The ticks of one axis: values from v0 to v1 by d (−0 printed as 0).
    let ticks = |v0: f64, v1: f64, d: f64| {
        let n = ((v1 - v0) / d + 1e-9).floor() as usize;
        (0..=n).map(move |i| (v0 / d).ceil() * d + i as f64 * d + 0.0)
    };
    let xs: Vec<f64> = ticks(x0, x1, dx).collect();
    for (i, &x) in xs.iter().enumerate() {
        let p = at(x, y0);
        c.ticks.push(vec![p, [p[0], p[1] + tick as f32]]);
        let unit = if i + 1 == xs.len() { x_unit } else { "" };
        c.labels.push((
            [p[0], p[1] + 3.0 * tick as f32],
            format!("{:.*}{unit}", digits(dx), x),
        ));
    }
    let ys: Vec<f64> = ticks(y0, y1, dy).collect();
    for (i, &y) in ys.iter().enumerate() {
        let p = at(x0, y);
        c.ticks.push(vec![p, [p[0] - tick as f32, p[1]]]);
        let unit = if i + 1 == ys.len() { y_unit } else { "" };
        c.labels.push((
            [p[0] - 4.0 * tick as f32, p[1]],
            format!("{:.*}{unit}", digits(dy), y),
        ));
    }
    c
}

pub(crate) fn f32x3(v: &Vector3<f64>) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

pub(crate) fn p32(p: &Point3<f64>) -> [f32; 3] {
    f32x3(&p.coords)
}

/// Quaternion as `[x, y, z, w]` in f32 (Rerun's order).
pub(crate) fn q32(q: &UnitQuaternion<f64>) -> [f32; 4] {
    let c = q.coords;
    [c.x as f32, c.y as f32, c.z as f32, c.w as f32]
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn newell_normal_of_a_tilted_square_is_its_plane_normal() {
        // A unit square in the plane x + y + z = 1 (independent: the cross product of two edges).
        let n_true = Vector3::new(1.0, 1.0, 1.0).normalize();
        let (u, v) = orthonormal_pair(&Unit::new_normalize(n_true));
        let o = Point3::new(1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0);
        let sq = vec![o, o + u, o + u + v, o + v];
        let n = polygon_normal(&sq).expect("square has area");
        let n_edges = (sq[1] - sq[0]).cross(&(sq[2] - sq[1])).normalize();
        assert_relative_eq!(n.into_inner(), n_edges, epsilon = 1e-12);
        assert_relative_eq!(n.into_inner(), n_true, epsilon = 1e-12);
        assert!(
            polygon_normal(&[o, o + u, o + u * 2.0]).is_none(),
            "collinear points have no normal"
        );
    }

    #[test]
    fn cone_rim_points_lie_at_the_half_angle() {
        let cone = ConeSpec {
            label: "c".into(),
            apex_O: Point3::new(0.1, -0.2, 0.3),
            axis_O: Unit::new_normalize(Vector3::new(0.3, -1.0, 2.0)),
            half_angle: 0.4,
        };
        let segs = cone_segments(&cone, 0.05);
        assert_eq!(segs.len(), CONE_SEGMENTS + CONE_GENERATORS);
        for [a, b] in &segs {
            for p in [a, b] {
                let d = p - cone.apex_O;
                if d.norm() < 1e-12 {
                    continue;
                }
                let angle = d.angle(&cone.axis_O);
                assert_relative_eq!(angle, 0.4, epsilon = 1e-12);
                assert_relative_eq!(d.dot(&cone.axis_O), 0.05, epsilon = 1e-12);
            }
        }
    }

    #[test]
    fn rotation_x_to_maps_x_onto_the_direction() {
        for d in [
            Vector3::new(0.2, -0.7, 0.1),
            Vector3::x(),
            -Vector3::x(),
            Vector3::new(-1.0, 1e-20, 0.0),
            -Vector3::z(),
        ] {
            let q = rotation_x_to(&d);
            assert_relative_eq!(q * Vector3::x(), d.normalize(), epsilon = 1e-12);
        }
    }

    #[test]
    fn ellipsoid_axes_reproduce_the_translational_block() {
        // K_t = R diag(λ) Rᵀ built from a known rotation; the ellipsoid must recover R and λ.
        let r = Rotation3::from_euler_angles(0.3, -0.5, 1.1);
        let lam = Vector3::new(100.0, 400.0, 250.0);
        let kt = r.matrix() * Matrix3::from_diagonal(&lam) * r.matrix().transpose();
        let mut k = Matrix6::zeros();
        k.fixed_view_mut::<3, 3>(0, 0).copy_from(&kt);
        k[(3, 3)] = 7.0; // rotational block is ignored
        k[(0, 4)] = 3.0; // coupling too
        let e = Ellipsoid::from_translational_block(&k, Point3::origin(), 0.02).expect("nonzero");
        // Rebuild K_t from the drawn axes: R_e diag(λ_e) R_eᵀ.
        let re = e.rotation.to_rotation_matrix();
        let rebuilt =
            re.matrix() * Matrix3::from_diagonal(&e.eigenvalues) * re.matrix().transpose();
        assert_relative_eq!(rebuilt, kt, epsilon = 1e-9);
        assert_relative_eq!(e.half_sizes.max(), 0.02, epsilon = 1e-15);
        let mut hs: Vec<f64> = e.half_sizes.iter().copied().collect();
        hs.sort_by(f64::total_cmp);
        assert_relative_eq!(hs[0], 0.02 * 100.0 / 400.0, epsilon = 1e-12);
        assert!(!e.unstable());
        assert!(
            Ellipsoid::from_translational_block(&Matrix6::zeros(), Point3::origin(), 1.0).is_none()
        );
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]
        /// For any symmetric K_t (eigenvalues of either sign), the drawn axes and eigenvalues
        /// rebuild K_t, the axes form a proper rotation, and the longest half-axis is `scale`.
        #[test]
        fn ellipsoid_rebuilds_any_symmetric_block(
            e in proptest::array::uniform3(-3.0..3.0_f64),
            l in proptest::array::uniform3(-1e3..1e4_f64),
            off in proptest::array::uniform3(-50.0..50.0_f64),
        ) {
            let r = Rotation3::from_euler_angles(e[0], e[1], e[2]);
            let kt = r.matrix() * Matrix3::from_diagonal(&Vector3::from(l)) * r.matrix().transpose();
            let mut k = Matrix6::zeros();
            k.fixed_view_mut::<3, 3>(0, 0).copy_from(&kt);
            // An antisymmetric part must be ignored (only sym(K_t) defines the ellipsoid).
            k[(0, 1)] += off[0];
            k[(1, 0)] -= off[0];
            k[(3, 5)] = off[1];
            let Some(el) = Ellipsoid::from_translational_block(&k, Point3::origin(), 0.05) else {
                return Err(proptest::test_runner::TestCaseError::fail("nonzero block"));
            };
            let re = el.rotation.to_rotation_matrix();
            let rebuilt = re.matrix() * Matrix3::from_diagonal(&el.eigenvalues) * re.matrix().transpose();
            let err = (rebuilt - kt).amax();
            proptest::prop_assert!(err <= 1e-9 * kt.amax().max(1.0), "rebuild error {err}");
            proptest::prop_assert!((re.matrix().determinant() - 1.0).abs() < 1e-9);
            proptest::prop_assert!((el.half_sizes.max() - 0.05).abs() < 1e-12);
            proptest::prop_assert_eq!(el.unstable(), l.iter().any(|&x| x < 0.0));
        }
    }

    #[test]
    fn region_fan_covers_the_polygon_area() {
        let r = Region {
            label: "r".into(),
            vertices_O: vec![
                Point3::new(0.0, 0.0, 0.0),
                Point3::new(2.0, 0.0, 0.0),
                Point3::new(2.0, 1.0, 0.0),
                Point3::new(0.5, 1.5, 0.0),
                Point3::new(0.0, 1.0, 0.0),
            ],
        };
        let (pts, tris) = region_fan(&r, 0.01);
        let area: f64 = tris
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| pts[i as usize]);
                0.5 * (b - a).cross(&(c - a)).norm()
            })
            .sum();
        // Shoelace formula on the original polygon.
        let v = &r.vertices_O;
        let shoelace: f64 = 0.5
            * (0..v.len())
                .map(|i| v[i].x * v[(i + 1) % v.len()].y - v[(i + 1) % v.len()].x * v[i].y)
                .sum::<f64>()
                .abs();
        assert_relative_eq!(area, shoelace, epsilon = 1e-12);
        assert!(
            pts.iter().all(|p| (p.z - 0.01).abs() < 1e-15),
            "lifted along +z"
        );
    }

    /// The chart's ticks sit where the curves put their values: a point at x = 5, y = 1.5
    /// is drawn at the x of the tick labelled `5` and the y of the tick labelled `1.5`
    /// (y up: the 2D view's y points down); round steps of 1, 2 or 5.
    #[test]
    fn the_chart_puts_values_at_their_ticks() {
        let curve = [(-2.0, 0.0), (5.0, 1.5), (10.0, 2.3)];
        let c = chart(&[&curve], " mm", " N");
        let label = |s: &str| c.labels.iter().find(|(_, l)| l == s).map(|(p, _)| *p);
        let p = c.curves[0][1];
        let x4 = label("5").expect("a tick at 5 mm");
        let y15 = label("1.5").expect("a tick at 1.5 N");
        assert!(
            label("0").is_some() && label("-0").is_none(),
            "{:?}",
            c.labels
        );
        assert!((p[0] - x4[0]).abs() < 1e-5, "{p:?} {x4:?}");
        assert!((p[1] - y15[1]).abs() < 1e-5, "{p:?} {y15:?}");
        assert!(c.curves[0][2][1] < c.curves[0][0][1], "y up");
        // The box is the same whatever the data's scale, its ranges ending on ticks.
        for k in [1.0, 1e3] {
            let scaled: Vec<(f64, f64)> = curve.iter().map(|&(x, y)| (k * x, k * y)).collect();
            let c = chart(&[&scaled], "", "");
            let xs = c.curves[0].iter().map(|p| f64::from(p[0]));
            let ys = c.curves[0].iter().map(|p| f64::from(p[1]));
            // x from −2 (a tick: −5, 0, 5, 10) to 10, y to 2.3 (ticks to 2.5).
            assert!((xs.clone().fold(f64::MAX, f64::min) - 0.2 * CHART_WIDTH).abs() < 1e-4);
            assert!((xs.fold(0.0, f64::max) - CHART_WIDTH).abs() < 1e-4);
            assert!((ys.fold(0.0, f64::min) + 2.3 / 2.5 * CHART_HEIGHT).abs() < 1e-4);
        }
        // Flat curves (a peg that never touched) get a 0–1 range, not a division by zero.
        let flat = chart(&[&[(0.0, 0.0), (10.0, 0.0)]], "", "");
        assert!(flat.curves[0].iter().all(|p| p[1] == 0.0));
        assert!(
            flat.labels.iter().any(|(_, l)| l == "1.0"),
            "{:?}",
            flat.labels
        );
        assert_eq!(nice_step(12.0, 5.0), 5.0);
        assert_eq!(nice_step(2.3, 5.0), 0.5);
        assert_eq!(nice_step(0.9, 5.0), 0.2);
        // The last ticks carry the units: 10 mm, 2.5 N.
        assert!(
            label("10 mm").is_some() && label("2.5 N").is_some(),
            "{:?}",
            c.labels
        );
    }
}
