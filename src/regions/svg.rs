//! SVG figures of independent regions in the style of the thesis figures (Fig. 1.1, 2.10–2.12,
//! 2.15, 2.17): the object outline, bold independent regions, friction cones, the two-sided
//! cone, and (frictionless) the parallelograms `Π₁₂`, `Π₃₄`. 3D results are drawn in an
//! orthographic projection with hidden edges dashed. Plain strings; no dependencies.

use std::fmt::Write;

use nalgebra::{Vector2, Vector3};

use super::four_frictionless::FourFingerRegions;
use super::soft_fingers::DiskRegion;
use super::two_friction::TwoFingerRegions;
use crate::geometry::Polyhedron;

const REGION: &str = "#c0392b";
const CONE: &str = "#2471a3";
const TWO_SIDED: &str = "#7d3c98";

/// A figure under construction, in object coordinates (m, y up).
#[derive(Debug, Clone, Default)]
pub struct Figure {
    items: Vec<Item>,
    lo: Vector2<f64>,
    hi: Vector2<f64>,
}

#[derive(Debug, Clone)]
enum Item {
    Path {
        pts: Vec<Vector2<f64>>,
        closed: bool,
        stroke: String,
        width: f64,
        fill: String,
        dash: bool,
    },
    Dot {
        p: Vector2<f64>,
        r: f64,
        fill: String,
    },
    Text {
        p: Vector2<f64>,
        text: String,
    },
}

impl Figure {
    /// An empty figure.
    pub fn new() -> Self {
        Self {
            items: Vec::new(),
            lo: Vector2::repeat(f64::INFINITY),
            hi: Vector2::repeat(f64::NEG_INFINITY),
        }
    }

    fn grow(&mut self, p: &Vector2<f64>) {
        self.lo = self.lo.inf(p);
        self.hi = self.hi.sup(p);
    }

    /// A polyline or closed polygon; `width` in pixels, `fill` an SVG color or `"none"`.
    pub fn path(
        &mut self,
        pts: &[Vector2<f64>],
        closed: bool,
        stroke: &str,
        width: f64,
        fill: &str,
        dash: bool,
    ) -> &mut Self {
        pts.iter().for_each(|p| self.grow(p));
        self.items.push(Item::Path {
            pts: pts.to_vec(),
            closed,
            stroke: stroke.into(),
            width,
            fill: fill.into(),
            dash,
        });
        self
    }

    /// A dot of radius `r` pixels.
    pub fn dot(&mut self, p: Vector2<f64>, r: f64, fill: &str) -> &mut Self {
        self.grow(&p);
        self.items.push(Item::Dot {
            p,
            r,
            fill: fill.into(),
        });
        self
    }

    /// A text label.
    pub fn text(&mut self, p: Vector2<f64>, text: &str) -> &mut Self {
        self.items.push(Item::Text {
            p,
            text: text.replace('&', "&amp;").replace('<', "&lt;"),
        });
        self
    }

    /// A friction cone drawn as a filled wedge of length `len` (m) at `apex`, spanning unit
    /// directions `d0`, `d1`.
    pub fn wedge(
        &mut self,
        apex: Vector2<f64>,
        d0: Vector2<f64>,
        d1: Vector2<f64>,
        len: f64,
        color: &str,
    ) -> &mut Self {
        let pts = [apex, apex + d0 * len, apex + d1 * len];
        self.path(&pts, true, color, 1.0, &format!("{color}33"), false)
    }

    /// Renders to an SVG document `width` pixels wide, with a 5 % margin.
    pub fn to_svg(&self, width: f64) -> String {
        let ext = (self.hi - self.lo).map(|v| v.max(1e-9));
        let pad = 0.05 * ext.x.max(ext.y);
        let (lo, ext) = (
            self.lo - Vector2::repeat(pad),
            ext + Vector2::repeat(2.0 * pad),
        );
        let s = width / ext.x;
        let height = ext.y * s;
        let map = |p: &Vector2<f64>| ((p.x - lo.x) * s, height - (p.y - lo.y) * s);
        let mut out = String::new();
        let _ = writeln!(
            out,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width:.0}" height="{height:.0}" viewBox="0 0 {width:.1} {height:.1}">"#
        );
        let _ = writeln!(out, r#"<rect width="100%" height="100%" fill="white"/>"#);
        for item in &self.items {
            match item {
                Item::Path {
                    pts,
                    closed,
                    stroke,
                    width,
                    fill,
                    dash,
                } => {
                    let mut d = String::new();
                    for (i, p) in pts.iter().enumerate() {
                        let (x, y) = map(p);
                        let _ = write!(d, "{}{x:.2},{y:.2} ", if i == 0 { 'M' } else { 'L' });
                    }
                    if *closed {
                        d.push('Z');
                    }
                    let dash = if *dash {
                        r#" stroke-dasharray="6,4""#
                    } else {
                        ""
                    };
                    let _ = writeln!(
                        out,
                        r#"<path d="{d}" stroke="{stroke}" stroke-width="{width}" fill="{fill}" stroke-linejoin="round" stroke-linecap="round"{dash}/>"#
                    );
                }
                Item::Dot { p, r, fill } => {
                    let (x, y) = map(p);
                    let _ = writeln!(
                        out,
                        r#"<circle cx="{x:.2}" cy="{y:.2}" r="{r}" fill="{fill}"/>"#
                    );
                }
                Item::Text { p, text } => {
                    let (x, y) = map(p);
                    let _ = writeln!(
                        out,
                        r#"<text x="{x:.2}" y="{y:.2}" font-family="sans-serif" font-size="13">{text}</text>"#
                    );
                }
            }
        }
        out.push_str("</svg>\n");
        out
    }
}

fn rot(v: Vector2<f64>, a: f64) -> Vector2<f64> {
    Vector2::new(a.cos() * v.x - a.sin() * v.y, a.sin() * v.x + a.cos() * v.y)
}

fn outline(fig: &mut Figure, loops: &[&[Vector2<f64>]]) {
    for l in loops {
        fig.path(l, true, "black", 1.5, "#f4f4f4", false);
    }
}

/// Thesis Fig. 2.10: two contacts with friction — object, bold regions, friction cones at the
/// grasp points, the trade-off region (green) and the two-sided cone from its vertex `I*`. `loops`: the object's boundary
/// loops (outer boundary and holes).
pub fn two_finger_figure(loops: &[&[Vector2<f64>]], r: &TwoFingerRegions, title: &str) -> String {
    let mut fig = Figure::new();
    outline(&mut fig, loops);
    let size = loops
        .iter()
        .flat_map(|l| l.iter())
        .map(|p| (p - r.vertex).norm())
        .fold(0.0, f64::max)
        * 0.7;
    // Two-sided cone.
    let (c0, c1) = (r.cone.first_edge(), r.cone.second_edge());
    for s in [1.0, -1.0] {
        fig.path(
            &[r.vertex, r.vertex + s * c0 * size, r.vertex + s * c1 * size],
            true,
            TWO_SIDED,
            0.8,
            "#7d3c9822",
            true,
        );
    }
    let tradeoff = r.tradeoff_region(size);
    if tradeoff.len() >= 3 {
        fig.path(&tradeoff, true, "#1e8449", 0.8, "#1e844922", false);
    }
    fig.dot(r.vertex, 3.0, TWO_SIDED);
    let phi = r.grasps.mu.atan();
    for reg in &r.regions {
        let [a, b] = reg.endpoints();
        fig.path(&[a, b], false, REGION, 5.0, "none", false);
        let g = reg.midpoint();
        let axis = -reg.edge.normal;
        fig.wedge(g, rot(axis, -phi), rot(axis, phi), 0.25 * size, CONE);
        fig.dot(g, 3.5, "black");
    }
    fig.text(fig.lo, title);
    fig.to_svg(600.0)
}

/// Thesis Fig. 2.11: four frictionless contacts — object, parallelograms `Π₁₂`, `Π₃₄` (dashed),
/// the sub-parallelograms `Π'₁₂`, `Π'₃₄` (filled), bold regions, lines of force, and the
/// two-sided cone.
pub fn four_finger_figure(loops: &[&[Vector2<f64>]], r: &FourFingerRegions, title: &str) -> String {
    let mut fig = Figure::new();
    outline(&mut fig, loops);
    let size = loops
        .iter()
        .flat_map(|l| l.iter())
        .map(|p| (p - r.vertex).norm())
        .fold(0.0, f64::max)
        * 0.7;
    for para in &r.grasps.parallelograms {
        fig.path(para, true, "#555555", 0.8, "none", true);
    }
    for sub in &r.sub_parallelograms {
        fig.path(sub, true, CONE, 1.0, "#2471a355", false);
    }
    let (c0, c1) = (r.cone.first_edge(), r.cone.second_edge());
    for s in [1.0, -1.0] {
        fig.path(
            &[r.vertex, r.vertex + s * c0 * size, r.vertex + s * c1 * size],
            true,
            TWO_SIDED,
            0.8,
            "#7d3c9822",
            true,
        );
    }
    fig.dot(r.vertex, 3.0, TWO_SIDED);
    let s_mid: [f64; 4] = std::array::from_fn(|i| 0.5 * (r.regions[i].s[0] + r.regions[i].s[1]));
    let [p12, p34] = r.grasps.pair_points(&s_mid);
    let pairing = [r.grasps.pairing.first, r.grasps.pairing.second];
    for (reg_i, reg) in r.regions.iter().enumerate() {
        let [a, b] = reg.endpoints();
        fig.path(&[a, b], false, REGION, 5.0, "none", false);
        let g = reg.midpoint();
        let meet = if pairing[0].contains(&reg_i) {
            p12
        } else {
            p34
        };
        fig.path(&[g, meet], false, "#444444", 0.7, "none", true);
        fig.dot(g, 3.5, "black");
    }
    fig.dot(p12, 2.5, CONE).dot(p34, 2.5, CONE);
    fig.text(fig.lo, title);
    fig.to_svg(600.0)
}

/// Thesis Fig. 2.15/2.17 in 3D: an orthographic view along `view` (from the viewer into the
/// scene) of the polyhedron (hidden edges dashed), the disk regions, the friction-cone axes at
/// the grasp points, and the segments joining the grasp points.
pub fn spatial_figure(
    poly: &Polyhedron,
    regions: &[DiskRegion],
    view: &Vector3<f64>,
    mu: f64,
    title: &str,
) -> String {
    let w = view.normalize();
    let up = if w.z.abs() < 0.9 {
        Vector3::z()
    } else {
        Vector3::y()
    };
    let ex = up.cross(&w).normalize();
    let ey = w.cross(&ex);
    let proj = |p: &Vector3<f64>| Vector2::new(p.dot(&ex), p.dot(&ey));
    let mut fig = Figure::new();
    let visible: Vec<bool> = poly
        .faces()
        .iter()
        .map(|f| f.normal().dot(&w) < 0.0)
        .collect();
    for (fi, f) in poly.faces().iter().enumerate() {
        if visible[fi] {
            let pts: Vec<_> = f
                .vertices()
                .iter()
                .map(|&v| proj(&poly.vertices()[v]))
                .collect();
            fig.path(&pts, true, "none", 0.0, "#eeeeee", false);
        }
    }
    for e in poly.edges() {
        let seen = visible[e.faces[0]] || visible[e.faces[1]];
        let (a, b) = (
            poly.vertices()[e.vertices[0]],
            poly.vertices()[e.vertices[1]],
        );
        fig.path(
            &[proj(&a), proj(&b)],
            false,
            "black",
            if seen { 1.5 } else { 0.7 },
            "none",
            !seen,
        );
    }
    let size = poly.size();
    for d in regions {
        let circle: Vec<_> = (0..48)
            .map(|k| proj(&d.point_at(1.0, std::f64::consts::TAU * k as f64 / 48.0)))
            .collect();
        let seen = d.normal.dot(&w) < 0.0;
        fig.path(
            &circle,
            true,
            REGION,
            if seen { 2.5 } else { 1.0 },
            "#c0392b44",
            !seen,
        );
        // Friction cone: axis −n, drawn as two generators in the view plane.
        let g = d.p_OC;
        let axis = -d.normal;
        let side = axis.cross(&w);
        let side = if side.norm() > 1e-9 {
            side.normalize()
        } else {
            ex
        };
        let phi = mu.atan();
        let len = 0.2 * size;
        for s in [1.0, -1.0] {
            let generator = (axis * phi.cos() + side * (s * phi.sin())) * len;
            fig.path(
                &[proj(&g), proj(&(g + generator))],
                false,
                CONE,
                1.0,
                "none",
                false,
            );
        }
        fig.dot(proj(&g), 3.0, "black");
    }
    for (i, a) in regions.iter().enumerate() {
        for b in &regions[i + 1..] {
            fig.path(
                &[proj(&a.p_OC), proj(&b.p_OC)],
                false,
                TWO_SIDED,
                0.8,
                "none",
                true,
            );
        }
    }
    fig.text(fig.lo, title);
    fig.to_svg(600.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Polygon;
    use crate::geometry::primitives::{cuboid, regular_polygon, triangular_prism, triangular_ring};
    use crate::regions::{
        Outcome, four_finger_regions, hard_finger_regions, soft_finger_regions, two_finger_regions,
    };

    fn check(svg: &str) {
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
        assert!(
            !svg.contains("NaN") && !svg.contains("inf"),
            "non-finite coordinates"
        );
        assert!(svg.matches("<path").count() >= 3);
    }

    /// Writes the example figures to `docs/figures/` when `GRASPBENCH_WRITE_FIGURES=1`;
    /// always checks they render.
    #[test]
    fn example_figures() {
        let mut figs: Vec<(&str, String)> = Vec::new();
        let v = Vector2::new;
        // Fig. 2.10 / 1.1: two contacts with friction.
        let quad = Polygon::new(vec![
            v(0.0, 0.0),
            v(0.12, 0.01),
            v(0.10, 0.08),
            v(0.02, 0.06),
        ])
        .unwrap();
        let Outcome::Regions(r) =
            two_finger_regions(&quad.edge(0).unwrap(), &quad.edge(2).unwrap(), 0.3, 0.0).unwrap()
        else {
            panic!()
        };
        figs.push((
            "fig_2_10_two_contacts_friction.svg",
            two_finger_figure(
                &[quad.vertices()],
                &r,
                "two contacts with friction, mu = 0.3",
            ),
        ));
        // Fig. 2.11: four frictionless contacts on a pentagon.
        let pent = regular_polygon(5, 0.05, 0.2).unwrap();
        let e: Vec<_> = pent.edges().collect();
        let Outcome::Regions(r4) = four_finger_regions(&[e[0], e[1], e[2], e[3]], 0.0).unwrap()
        else {
            panic!()
        };
        figs.push((
            "fig_2_11_four_frictionless.svg",
            four_finger_figure(&[pent.vertices()], &r4, "four frictionless contacts"),
        ));
        // Fig. 3.6's ring: an inside-out friction grasp on the hole.
        let ring = triangular_ring(0.1, 0.05).unwrap();
        let be = ring.boundary_edges();
        let Outcome::Regions(rr) = two_finger_regions(&be[3], &be[4], 1.0, 0.0).unwrap() else {
            panic!()
        };
        figs.push((
            "fig_3_6_ring_inside_out.svg",
            two_finger_figure(
                &[ring.outer().vertices(), ring.holes()[0].vertices()],
                &rr,
                "inside-out grasp in the ring's hole, mu = 1",
            ),
        ));
        // Fig. 2.15b: soft fingers, μ = 0.8, on a hexagonal prism.
        let hex = crate::geometry::primitives::regular_prism(6, 0.04, 0.05).unwrap();
        let Outcome::Regions(rs) = soft_finger_regions(&hex, [0, 2], 0.8, 0.0).unwrap() else {
            panic!()
        };
        figs.push((
            "fig_2_15b_soft_fingers.svg",
            spatial_figure(
                &hex,
                &rs.regions,
                &Vector3::new(-0.3, -1.0, -0.6),
                0.8,
                "two soft fingers, mu = 0.8",
            ),
        ));
        // Fig. 2.17: three hard fingers on a cube and a triangular prism.
        let cube = cuboid(0.04, 0.04, 0.04).unwrap();
        let f = ["+x", "-x", "+y"].map(|n| cube.face_by_name(n).unwrap());
        let Outcome::Regions(rh) = hard_finger_regions(&cube, f, 0.5, 0.0).unwrap() else {
            panic!()
        };
        figs.push((
            "fig_2_17_hard_fingers_cube.svg",
            spatial_figure(
                &cube,
                &rh.regions,
                &Vector3::new(-0.5, -0.8, -0.6),
                0.5,
                &format!("three hard fingers, mu = 0.5, class {}", rh.class),
            ),
        ));
        let tri = triangular_prism(0.06, 0.04).unwrap();
        let Outcome::Regions(rt) = hard_finger_regions(&tri, [0, 1, 2], 1.0, 0.0).unwrap() else {
            panic!()
        };
        figs.push((
            "fig_2_17_hard_fingers_prism.svg",
            spatial_figure(
                &tri,
                &rt.regions,
                &Vector3::new(-0.2, -0.3, -1.0),
                1.0,
                &format!("three hard fingers, mu = 1, class {}", rt.class),
            ),
        ));
        for (_, svg) in &figs {
            check(svg);
        }
        if std::env::var("GRASPBENCH_WRITE_FIGURES").as_deref() == Ok("1") {
            let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/figures");
            std::fs::create_dir_all(&dir).unwrap();
            for (name, svg) in &figs {
                std::fs::write(dir.join(name), svg).unwrap();
            }
        }
    }
}
