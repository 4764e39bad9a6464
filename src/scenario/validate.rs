#![allow(non_snake_case)]
//! Validation: a parsed [`super::file::ScenarioFile`] checked, field by field in file order, into
//! a typed [`Scenario`]. The first invalid field is the error, with its position in the file.

use super::file::*;
use super::locate::nearest;
use super::mesh::{MeshFormat, read_mesh_vertices};
use super::model::*;
use super::{
    DT_RANGE_S, FINGERS, MASS_RANGE_KG, MAX_ANGLE_DEG, MAX_ANGULAR_IMPULSE_N_M_S,
    MAX_AUTO_CANDIDATES, MAX_CENTER_DISTANCE_SIZES, MAX_CONTACT_HZ_DT, MAX_DAMPING_RATIO,
    MAX_DURATION_S, MAX_FORCE_N, MAX_GRAVITY_M_PER_S2, MAX_IMPULSE_N_S, MAX_INSERTION_TRIALS,
    MAX_LABEL_LEN, MAX_MOMENT_N_M, MAX_MU, MAX_OBSERVE_S, MAX_POSITION_M, MAX_PRISM_SIDES,
    MAX_RAMP_RATE_N_PER_S, MAX_REL_TOL, MAX_ROTATION_AMPLITUDE_RAD, MAX_RUN_STEPS,
    MAX_SERVO_BISECTIONS, MAX_SOLVER_ITERATIONS, MAX_STIFFNESS_N_PER_M, MAX_TORSION_N_M_PER_RAD,
    MAX_TRANSLATION_AMPLITUDE_SIZES, MIN_CONTACT_HZ, MIN_FINGERS, MIN_FORCE_N,
    MIN_ROTATION_AMPLITUDE_RAD, MIN_STIFFNESS_N_PER_M, MIN_TORSION_N_M_PER_RAD,
    MIN_TRANSLATION_AMPLITUDE_M, OBJECT_SIZE_RANGE_M, STIFFNESS_SCALE_RANGE, ScenarioError,
};
use crate::contact::ContactModel;
use crate::geometry::MAX_ERODED_PLANES;
use nalgebra::{Isometry3, Point3, Translation3, Unit, UnitQuaternion, Vector3};
use std::path::{Path, PathBuf};

/// The axes a planar object is perturbed and compared along: x, y, rz.
const PLANAR_AXES: [usize; 3] = [0, 1, 5];

/// The validated shape plus the numbers later checks need.
struct CheckedShape {
    shape: Shape,
    /// Centre of a sphere containing the object, in O, m.
    centre: Vector3<f64>,
    /// Diameter of that sphere (bounding-box diagonal), m.
    size: f64,
}

/// Validates a parsed scenario file; `path` names it in messages and resolves relative asset
/// paths, `src` (its text) locates the fields.
pub(super) fn validate(f: ScenarioFile, path: &Path, src: &str) -> Result<Scenario, ScenarioError> {
    Validator {
        path,
        src,
        outline: super::locate::outline(src, None).fields,
    }
    .validate(f)
}

/// The default stiffness protocol: the file layer's default (what a scenario without
/// `protocols` runs), typed.
pub(super) fn default_stiffness_protocol() -> StiffnessProtocol {
    stiffness_protocol(&StiffnessProtocolFile::default())
}

/// A stiffness protocol as written (checked by [`Validator::stiffness_protocol`]).
fn stiffness_protocol(st: &StiffnessProtocolFile) -> StiffnessProtocol {
    StiffnessProtocol {
        translation: st.translation.clone(),
        rotation: st.rotation.clone(),
        ramp_s: st.ramp_s,
        settle_s: st.settle_s,
        average_s: st.average_s,
        reference_O: st.reference_O.map(|r| Point3::new(r.0, r.1, r.2)),
    }
}

struct Validator<'a> {
    path: &'a Path,
    /// The file's text.
    src: &'a str,
    /// Every field path written in the file with its byte offset
    /// ([`super::locate::outline`]).
    outline: Vec<(String, usize, (usize, usize))>,
}

impl Validator<'_> {
    /// Whether `field` is written in the file.
    fn written(&self, field: &str) -> bool {
        self.outline.iter().any(|(f, ..)| f == field)
    }

    /// The identifier written as `field`'s value (`Auto` in `points: Auto(…)`), if the field is
    /// written and its value starts with one.
    fn spelled(&self, field: &str) -> Option<&str> {
        let (_, at, _) = self.outline.iter().find(|(f, ..)| f == field)?;
        let rest = self.src.get(*at..)?;
        let rest = rest[rest.find(':')? + 1..].trim_start();
        let end = rest
            .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
            .unwrap_or(rest.len());
        Some(&rest[..end])
    }

    fn err(&self, field: &str, message: impl Into<String>) -> ScenarioError {
        let (line, col) = nearest(&self.outline, field).map_or((0, 0), |(_, lc)| lc);
        ScenarioError::Invalid {
            path: self.path.into(),
            line,
            col,
            field: field.into(),
            message: message.into(),
        }
    }

    /// "got v", or "missing" when the field is not in the file (its default was invalid).
    fn got(&self, field: &str, v: f64) -> String {
        if self.written(field) {
            format!("got {}", num(v))
        } else {
            format!(
                "missing from the file (the default, {}, does not do)",
                num(v)
            )
        }
    }

    fn positive(&self, field: &str, v: f64) -> Result<f64, ScenarioError> {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(self.err(
                field,
                format!("must be finite and > 0, {}", self.got(field, v)),
            ))
        }
    }

    /// `v` finite and in `[lo, hi]` (`lo = 0` excluded when `open_low`), with the unit and a
    /// reason in the message.
    fn within(
        &self,
        field: &str,
        v: f64,
        (lo, hi): (f64, f64),
        unit: &str,
        why: &str,
    ) -> Result<f64, ScenarioError> {
        let open_low = lo == 0.0;
        let ok = v.is_finite() && (if open_low { v > lo } else { v >= lo }) && v <= hi;
        if ok {
            return Ok(v);
        }
        let range = if open_low {
            format!("(0, {}]", num(hi))
        } else {
            format!("[{}, {}]", num(lo), num(hi))
        };
        let why = if why.is_empty() {
            String::new()
        } else {
            format!(" ({why})")
        };
        let unit = if unit.is_empty() {
            String::new()
        } else {
            format!(" {unit}")
        };
        Err(self.err(
            field,
            format!(
                "must be finite and in {range}{unit}{why}, {}",
                self.got(field, v)
            ),
        ))
    }

    /// `v` finite and in `[0, hi]`.
    fn at_most(&self, field: &str, v: f64, hi: f64, unit: &str) -> Result<f64, ScenarioError> {
        if v.is_finite() && (0.0..=hi).contains(&v) {
            Ok(v)
        } else {
            Err(self.err(
                field,
                format!(
                    "must be finite and in [0, {}]{}, {}",
                    num(hi),
                    if unit.is_empty() {
                        String::new()
                    } else {
                        format!(" {unit}")
                    },
                    self.got(field, v)
                ),
            ))
        }
    }

    fn finite3(&self, field: &str, v: (f64, f64, f64)) -> Result<Vector3<f64>, ScenarioError> {
        if [v.0, v.1, v.2].iter().all(|x| x.is_finite()) {
            Ok(Vector3::new(v.0, v.1, v.2))
        } else {
            Err(self.err(field, format!("must be finite, got {v:?}")))
        }
    }

    /// A direction: finite and non-zero; returned as a unit vector. The norm is taken after
    /// scaling by the largest |component|, so `(1e300, 1e300, 1e300)` and `(0, 0, 5e-324)` are
    /// directions (their plain norms overflow to ∞ and underflow to 0). The unit vector is
    /// normalized once more, as the pipeline did with the stored direction before directions
    /// were typed: the reports' numbers depend on that last rounding.
    fn direction(
        &self,
        field: &str,
        v: (f64, f64, f64),
    ) -> Result<Unit<Vector3<f64>>, ScenarioError> {
        let v = self.finite3(field, v)?;
        let m = v.amax();
        if m == 0.0 {
            return Err(self.err(
                field,
                format!(
                    "must be non-zero (it is a direction), got {:?}",
                    (v.x, v.y, v.z)
                ),
            ));
        }
        let u = v / m;
        Ok(Unit::new_normalize(u / u.norm()))
    }

    /// A point in O within [`MAX_CENTER_DISTANCE_SIZES`] object sizes of the object's centre.
    fn near_object(
        &self,
        field: &str,
        v: (f64, f64, f64),
        obj: &CheckedShape,
    ) -> Result<Vector3<f64>, ScenarioError> {
        let p = self.finite3(field, v)?;
        let d = robust_norm(&(p - obj.centre));
        let limit = MAX_CENTER_DISTANCE_SIZES * obj.size;
        if d > limit {
            return Err(self.err(
                field,
                format!(
                    "{v:?} is {} m from the object's centre: must be within \
                     {MAX_CENTER_DISTANCE_SIZES:e} object sizes ({} m)",
                    num(d),
                    num(limit)
                ),
            ));
        }
        Ok(p)
    }

    /// Each component of `v` finite and in [−hi, hi].
    fn bounded3(
        &self,
        field: &str,
        v: (f64, f64, f64),
        hi: f64,
        unit: &str,
        why: &str,
    ) -> Result<Vector3<f64>, ScenarioError> {
        let w = self.finite3(field, v)?;
        if let Some(k) = (0..3).find(|&k| w[k].abs() > hi) {
            return Err(self.err(
                field,
                format!(
                    "component {k} must be in [{}, {}] {unit} ({why}), got {}",
                    num(-hi),
                    num(hi),
                    num(w[k])
                ),
            ));
        }
        Ok(w)
    }

    fn pose(&self, field: &str, p: &PoseFile) -> Result<Isometry3<f64>, ScenarioError> {
        let t = self.bounded3(
            &format!("{field}.position"),
            p.position,
            MAX_POSITION_M,
            "m",
            "the simulator's absolute contact tolerances are lost far from the origin",
        )?;
        let r = self.bounded3(
            &format!("{field}.rpy_deg"),
            p.rpy_deg,
            MAX_ANGLE_DEG,
            "degrees",
            "larger angles are the same rotations with fewer correct digits",
        )? * (std::f64::consts::PI / 180.0);
        Ok(Isometry3::from_parts(
            Translation3::from(t),
            UnitQuaternion::from_euler_angles(r.x, r.y, r.z),
        ))
    }

    fn resolve_asset(&self, s: &str) -> PathBuf {
        let p = PathBuf::from(s);
        if p.is_absolute() || p.exists() {
            return p;
        }
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join(&p);
        if root.exists() { root } else { p }
    }

    /// Loads a mesh file's vertices ([`read_mesh_vertices`]), scaled by `scale`, as the points
    /// of a `Points` shape: the object is the hull of the vertices, whether or not a face uses
    /// them.
    fn load_mesh(&self, path: &str, scale: f64) -> Result<Vec<(f64, f64, f64)>, ScenarioError> {
        let field = "object.shape.path";
        let scale_field = "object.shape.scale";
        self.positive(scale_field, scale)?;
        let p = PathBuf::from(path);
        let file = if p.is_absolute() {
            p
        } else {
            let beside = self
                .path
                .parent()
                .map(|d| d.join(&p))
                .filter(|q| q.exists());
            beside.unwrap_or_else(|| self.resolve_asset(path))
        };
        if !file.is_file() {
            return Err(self.err(field, not_a_file(&file)));
        }
        let shown = file.display();
        let format = file
            .extension()
            .and_then(|e| e.to_str())
            .and_then(MeshFormat::from_extension)
            .ok_or_else(|| {
                self.err(
                    field,
                    format!("{shown}: not a mesh format read here (use .obj or .stl)"),
                )
            })?;
        let bytes = std::fs::read(&file).map_err(|e| self.err(field, format!("{shown}: {e}")))?;
        // (vertex as read, where: "OBJ line 7" / "STL vertex 3")
        let raw: Vec<([f64; 3], String)> = read_mesh_vertices(&bytes, format)
            .map_err(|e| self.err(field, format!("{shown}: {e}")))?
            .into_iter()
            .map(|v| (v.xyz, v.origin))
            .collect();
        if let Some((v, w)) = raw
            .iter()
            .find(|(v, _)| !v.iter().all(|c| (c * scale).is_finite()))
        {
            return Err(self.err(
                scale_field,
                format!("scale {scale:e} overflows {w} of {shown} ({v:?}): use the factor from the file's units to metres"),
            ));
        }
        if raw.len() < 4 {
            return Err(self.err(field, format!("{shown}: {} vertices, need ≥ 4", raw.len())));
        }
        Ok(raw
            .iter()
            .map(|(v, _)| (v[0] * scale, v[1] * scale, v[2] * scale))
            .collect())
    }

    /// A length of the object, in [`OBJECT_SIZE_RANGE_M`].
    fn length(&self, field: &str, v: f64) -> Result<f64, ScenarioError> {
        self.within(field, v, OBJECT_SIZE_RANGE_M, "m", "object lengths")
    }

    /// Validates the object's shape (loading a mesh into points) and returns its extent.
    fn shape(&self, s: &ShapeFile) -> Result<CheckedShape, ScenarioError> {
        let f = "object.shape";
        let primitive = |shape: Shape, half: Vector3<f64>| CheckedShape {
            shape,
            centre: Vector3::zeros(),
            size: 2.0 * half.norm(),
        };
        let s = match s {
            ShapeFile::Box { size } => {
                for (k, (axis, v)) in ["x", "y", "z"]
                    .iter()
                    .zip([size.0, size.1, size.2])
                    .enumerate()
                {
                    self.within(
                        &format!("{f}.size"),
                        v,
                        OBJECT_SIZE_RANGE_M,
                        "m",
                        &format!("component {k}, the side along {axis}"),
                    )?;
                }
                let size = Vector3::new(size.0, size.1, size.2);
                primitive(Shape::Box { size }, size / 2.0)
            }
            ShapeFile::Cube { side } => {
                let a = self.length(&format!("{f}.side"), *side)? / 2.0;
                primitive(Shape::Cube { side: *side }, Vector3::new(a, a, a))
            }
            ShapeFile::SquarePeg { side, length } => {
                let a = self.length(&format!("{f}.side"), *side)? / 2.0;
                let l = self.length(&format!("{f}.length"), *length)? / 2.0;
                let shape = Shape::SquarePeg {
                    side: *side,
                    length: *length,
                };
                primitive(shape, Vector3::new(a, a, l))
            }
            ShapeFile::Prism {
                sides,
                circumradius,
                height,
            } => {
                if !(3..=MAX_PRISM_SIDES).contains(sides) {
                    return Err(self.err(
                        &format!("{f}.sides"),
                        format!(
                            "must be in 3..={MAX_PRISM_SIDES}, got {sides}: a hull may have at \
                             most {MAX_ERODED_PLANES} face planes (geometry::MAX_ERODED_PLANES, \
                             building the simulator's rounded collider is quadratic in parts), \
                             and an n-prism has n + 2 faces"
                        ),
                    ));
                }
                let r = self.length(&format!("{f}.circumradius"), *circumradius)?;
                let h = self.length(&format!("{f}.height"), *height)?;
                let shape = Shape::Prism {
                    sides: *sides,
                    circumradius: *circumradius,
                    height: *height,
                };
                primitive(shape, Vector3::new(r, 0.0, h / 2.0))
            }
            ShapeFile::Tetrahedron { edge } => {
                let e = self.length(&format!("{f}.edge"), *edge)?;
                // Circumradius e·√(3/8).
                let shape = Shape::Tetrahedron { edge: *edge };
                primitive(shape, Vector3::new(e * (3.0f64 / 8.0).sqrt(), 0.0, 0.0))
            }
            ShapeFile::TriangularPrism { edge, height } => {
                let e = self.length(&format!("{f}.edge"), *edge)?;
                let h = self.length(&format!("{f}.height"), *height)?;
                let shape = Shape::TriangularPrism {
                    edge: *edge,
                    height: *height,
                };
                primitive(shape, Vector3::new(e / 3f64.sqrt(), 0.0, h / 2.0))
            }
            ShapeFile::TriangularRing {
                outer_edge,
                inner_edge,
                height,
            } => {
                let e = self.length(&format!("{f}.outer_edge"), *outer_edge)?;
                self.length(&format!("{f}.inner_edge"), *inner_edge)?;
                let h = self.length(&format!("{f}.height"), *height)?;
                if inner_edge >= outer_edge {
                    return Err(self.err(
                        &format!("{f}.inner_edge"),
                        format!(
                            "the hole must be smaller than the triangle: {inner_edge} ≥ \
                             outer_edge {outer_edge}"
                        ),
                    ));
                }
                let shape = Shape::TriangularRing {
                    outer_edge: *outer_edge,
                    inner_edge: *inner_edge,
                    height: *height,
                };
                primitive(shape, Vector3::new(e / 3f64.sqrt(), 0.0, h / 2.0))
            }
            ShapeFile::Mesh { path, scale } => {
                let points = self.load_mesh(path, *scale)?;
                self.points(&points, "object.shape.path", Some("object.shape.scale"))?
            }
            ShapeFile::Points { points } => {
                if points.len() < 4 {
                    return Err(self.err(
                        &format!("{f}.points"),
                        format!("need ≥ 4 points, got {}", points.len()),
                    ));
                }
                for (i, p) in points.iter().enumerate() {
                    self.finite3(&format!("{f}.points[{i}]"), *p)?;
                }
                self.points(points, &format!("{f}.points"), None)?
            }
        };
        Ok(s)
    }

    /// Checks a point set's extent (errors at `scale_field` for a mesh: the scale is the
    /// likely culprit), its hull, and the hull's face-plane count against the simulator's limit.
    fn points(
        &self,
        points: &[(f64, f64, f64)],
        field: &str,
        scale_field: Option<&str>,
    ) -> Result<CheckedShape, ScenarioError> {
        let pts: Vec<Vector3<f64>> = points.iter().map(|p| Vector3::new(p.0, p.1, p.2)).collect();
        let lo = pts
            .iter()
            .fold(Vector3::repeat(f64::INFINITY), |a, p| a.inf(p));
        let hi = pts
            .iter()
            .fold(Vector3::repeat(f64::NEG_INFINITY), |a, p| a.sup(p));
        let ext = hi - lo;
        let (min, max) = OBJECT_SIZE_RANGE_M;
        if ext.max() > max || ext.min() < min {
            let hint = if scale_field.is_some() {
                " (check the scale: 0.001 for a file in millimetres)"
            } else {
                ""
            };
            return Err(self.err(
                scale_field.unwrap_or(field),
                format!(
                    "the object's bounding box is {:.3e} × {:.3e} × {:.3e} m: every extent must \
                     be in [{min:e}, {max:e}] m{hint}",
                    ext.x, ext.y, ext.z
                ),
            ));
        }
        let poly = crate::geometry::Polyhedron::from_points(&pts)
            .map_err(|e| self.err(field, format!("not a solid: {e}")))?;
        let planes = hull_face_planes(poly.vertices());
        let limit = MAX_ERODED_PLANES;
        if planes > limit {
            return Err(self.err(
                "object.shape",
                format!(
                    "the convex hull has {planes} face planes, more than the {limit} a scenario \
                     may have (geometry::MAX_ERODED_PLANES: building the simulator's rounded \
                     collider is quadratic in parts): decimate the mesh or the point set"
                ),
            ));
        }
        Ok(CheckedShape {
            shape: Shape::Points {
                points: pts.iter().map(|p| Point3::from(*p)).collect(),
            },
            centre: (lo + hi) / 2.0,
            size: ext.norm(),
        })
    }

    fn label(&self, i: usize, label: &str, earlier: &[String]) -> Result<(), ScenarioError> {
        let field = format!("grasps[{i}].label");
        let allowed = |c: char| c.is_ascii_alphanumeric() || matches!(c, ' ' | '_' | '-' | '.');
        let bad = if label.is_empty() {
            Some("must not be empty".to_string())
        } else if label.chars().count() > MAX_LABEL_LEN {
            Some(format!("must be at most {MAX_LABEL_LEN} characters"))
        } else if let Some(c) = label.chars().find(|c| !allowed(*c)) {
            Some(format!("character {c:?} is not allowed"))
        } else if label.contains("..") {
            Some("must not contain `..`".to_string())
        } else {
            None
        };
        if let Some(why) = bad {
            let label = crate::check::shorten(label);
            return Err(self.err(
                &field,
                format!(
                    "{label:?}: {why}: a label names output files, so it is ASCII letters, \
                     digits, space, `_`, `-` and `.` (no `..`)"
                ),
            ));
        }
        if let Some(j) = earlier.iter().position(|e| e.eq_ignore_ascii_case(label)) {
            let how = if self.written(&field) {
                format!("{label:?} is already the label of grasps[{j}]")
            } else {
                format!("missing: grasps[{j}] and grasps[{i}] would both be labelled {label:?}")
            };
            return Err(self.err(
                &field,
                format!(
                    "{how} (case-insensitively): labels name output files, give each grasp its own"
                ),
            ));
        }
        Ok(())
    }

    fn validate(&self, f: ScenarioFile) -> Result<Scenario, ScenarioError> {
        if f.name.is_empty()
            || !f
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        {
            return Err(self.err(
                "name",
                format!(
                    "must be non-empty [A-Za-z0-9_-], got {:?}",
                    crate::check::shorten(&f.name)
                ),
            ));
        }
        let obj = self.shape(&f.object.shape)?;
        let shape = obj.shape.clone();
        let mass = self.within("object.mass", f.object.mass, MASS_RANGE_KG, "kg", "")?;
        let X_HO = match &f.object.pose {
            Some(p) => self.pose("object.pose", p)?,
            None => Isometry3::identity(),
        };
        let contact = self.contact(&f.contact, &obj)?;
        let (urdf, tendons, X_WH) = self.hand(&f.hand)?;
        if f.object.planar {
            let n_W = (X_WH * X_HO).rotation * nalgebra::Vector3::z();
            if crate::sim::world_axis(&n_W).is_none() {
                return Err(self.err(
                    "object.planar",
                    format!(
                        "the object's plane must be normal to a world axis (its z axis is \
                         ({:.4}, {:.4}, {:.4}) in the world with these poses): the simulator \
                         keeps a planar object in its plane by locking world axes",
                        n_W.x, n_W.y, n_W.z
                    ),
                ));
            }
        }
        let mut grasps = self.grasps(&f.grasps, contact, &obj)?;
        self.auto_grasps(&mut grasps, &f.object)?;
        let control = self.control(&f.control)?;
        let sim = self.sim(&f.sim, &control)?;
        let protocols = self.protocols(&f.protocols, &f.object, &obj, sim.dt)?;
        let pass = self.pass(&f.pass)?;
        let outputs = self.outputs(&f.outputs)?;
        self.scaled_springs(&grasps, &control)?;
        self.expectations(&grasps, &protocols)?;
        let scn = Scenario {
            name: f.name,
            description: f.description,
            path: self.path.into(),
            shape,
            X_HO,
            mass,
            planar: f.object.planar,
            hold_in_fixture: f.object.hold_in_fixture,
            contact,
            urdf,
            tendons,
            X_WH,
            grasps,
            control,
            sim,
            protocols,
            pass,
            outputs,
        };
        self.run_length(&scn)?;
        Ok(scn)
    }

    /// The springs after [`Control::stiffness_scale`] within the spring ranges (the error names
    /// the scale and the spring).
    fn scaled_springs(&self, grasps: &[Grasp], control: &Control) -> Result<(), ScenarioError> {
        let scale = control.stiffness_scale;
        let stiffness = (MIN_STIFFNESS_N_PER_M, MAX_STIFFNESS_N_PER_M, "N/m");
        let torsion = (MIN_TORSION_N_M_PER_RAD, MAX_TORSION_N_M_PER_RAD, "N·m/rad");
        for (i, g) in grasps.iter().enumerate() {
            let springs: Vec<(&str, f64, (f64, f64, &str))> = match &g.springs {
                SpringSynthesis::PerContact {
                    k_normal,
                    k_tangent,
                    k_torsion,
                } => {
                    let mut v = vec![("k_normal", *k_normal, stiffness)];
                    if *k_tangent > 0.0 {
                        v.push(("k_tangent", *k_tangent, stiffness));
                    }
                    if let Some(k) = k_torsion {
                        v.push(("k_torsion", *k, torsion));
                    }
                    v
                }
                SpringSynthesis::ComplianceCenter(c) => vec![
                    ("k_translation", c.k_translation, stiffness),
                    ("k_rotation", c.k_rotation, torsion),
                ],
            };
            for (name, k, (lo, hi, unit)) in springs {
                let scaled = k * scale;
                if !(lo..=hi).contains(&scaled) {
                    return Err(self.err(
                        "control.stiffness_scale",
                        format!(
                            "{} scales grasps[{i}].springs.{name} ({} {unit}) to {} {unit}, \
                             outside the springs' range [{}, {}] {unit}",
                            num(scale),
                            num(k),
                            num(scaled),
                            num(lo),
                            num(hi)
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// An expected sign of the measured stiffness needs the stiffness protocol that measures
    /// it.
    fn expectations(&self, grasps: &[Grasp], protocols: &Protocols) -> Result<(), ScenarioError> {
        if protocols.stiffness.is_some() {
            return Ok(());
        }
        match grasps
            .iter()
            .position(|g| g.expect_rz_stiffness != SignExpectation::Any)
        {
            Some(i) => Err(self.err(
                &format!("grasps[{i}].expect_rz_stiffness"),
                format!(
                    "{:?} needs the measured K[rz][rz], but `protocols.stiffness` is None: the \
                     stiffness protocol measures it; give protocols.stiffness or drop the \
                     expectation",
                    grasps[i].expect_rz_stiffness
                ),
            )),
            None => Ok(()),
        }
    }

    /// The run's length: the bound on its simulated time ([`Scenario::simulated_seconds`]) in
    /// steps of `sim.dt`, at most [`MAX_RUN_STEPS`], and times the solver's substeps and
    /// iterations, at most [`MAX_SOLVER_ITERATIONS`].
    fn run_length(&self, scn: &Scenario) -> Result<(), ScenarioError> {
        let t = scn.simulated_seconds();
        let steps = t / scn.sim.dt;
        let iterations = steps * (scn.sim.substeps * scn.sim.pgs_iterations) as f64;
        let field = "sim.dt";
        if steps.is_finite() && steps <= MAX_RUN_STEPS && iterations <= MAX_SOLVER_ITERATIONS {
            return Ok(());
        }
        let what = if steps.is_finite() && steps <= MAX_RUN_STEPS {
            format!(
                ", and × sim.substeps {} × sim.pgs_iterations {} = {} solver iterations, more \
                 than the cap of {MAX_SOLVER_ITERATIONS:e}",
                scn.sim.substeps,
                scn.sim.pgs_iterations,
                num(iterations)
            )
        } else {
            format!(", more than the cap of {MAX_RUN_STEPS:e} steps")
        };
        Err(self.err(
            field,
            format!(
                "the protocols simulate up to {} s per grasp, which at dt = {} s is {} \
                 steps{what}: raise dt, or shorten the protocols (durations, amplitudes, axes, \
                 doublings)",
                num(t),
                num(scn.sim.dt),
                num(steps)
            ),
        ))
    }

    /// The contact model, with its friction coefficients checked: μ in [0, [`MAX_MU`]], the
    /// torsional coefficient μ_t (a length) in [0, the object's size].
    fn contact(&self, c: &ContactFile, obj: &CheckedShape) -> Result<ContactModel, ScenarioError> {
        let mu = || {
            self.at_most("contact.mu", c.mu, MAX_MU, "").map_err(|e| {
                self.why(
                    e,
                    "a wider friction cone holds no more and ruins the solvers' conditioning",
                )
            })
        };
        Ok(match c.model {
            ContactModelName::Frictionless => ContactModel::Frictionless,
            ContactModelName::HardFinger => ContactModel::HardFinger { mu: mu()? },
            ContactModelName::SoftFinger => ContactModel::SoftFinger {
                mu: mu()?,
                mu_t: self
                    .at_most("contact.mu_t", c.mu_t, obj.size, "m")
                    .map_err(|e| {
                        self.why(
                            e,
                            "the object's size: μ_t is the lever arm of the torsional friction, \
                             at most the contact patch's radius",
                        )
                    })?,
            },
        })
    }

    /// `e` with ` (why)` appended to its message.
    fn why(&self, e: ScenarioError, why: &str) -> ScenarioError {
        match e {
            ScenarioError::Invalid {
                path,
                line,
                col,
                field,
                message,
            } => ScenarioError::Invalid {
                path,
                line,
                col,
                field,
                message: format!("{message} ({why})"),
            },
            e => e,
        }
    }

    /// The hand's files (resolved, existing) and the palm pose `X_WH`.
    fn hand(&self, h: &HandFile) -> Result<(PathBuf, PathBuf, Isometry3<f64>), ScenarioError> {
        let urdf = self.resolve_asset(&h.urdf);
        if !urdf.is_file() {
            return Err(self.err("hand.urdf", not_a_file(&urdf)));
        }
        let tendons = self.resolve_asset(&h.tendons);
        if !tendons.is_file() {
            return Err(self.err("hand.tendons", not_a_file(&tendons)));
        }
        let X_WH = self.pose("hand.pose", &h.pose)?;
        Ok((urdf, tendons, X_WH))
    }

    /// The grasps, in order: labels distinct, one finite point per finger, forces and springs
    /// bounded.
    fn grasps(
        &self,
        gs: &[GraspFile],
        contact: ContactModel,
        obj: &CheckedShape,
    ) -> Result<Vec<Grasp>, ScenarioError> {
        if gs.is_empty() {
            return Err(self.err("grasps", "at least one grasp is required"));
        }
        let mut grasps = Vec::new();
        let mut labels: Vec<String> = Vec::new();
        for (i, g) in gs.iter().enumerate() {
            let gp = format!("grasps[{i}]");
            self.label(i, &g.label, &labels)?;
            labels.push(g.label.clone());
            let points = self.grasp_choice(&gp, &g.points, obj)?;
            let fingers = self.grasp_fingers(
                &gp,
                &points,
                (!g.fingers.is_empty()).then_some(&g.fingers[..]),
            )?;
            self.within(
                &format!("{gp}.internal_force"),
                g.internal_force,
                (MIN_FORCE_N, MAX_FORCE_N),
                "N",
                "",
            )?;
            self.at_most(
                &format!("{gp}.approach_backoff"),
                g.approach_backoff,
                obj.size,
                "m",
            )
            .map_err(|e| {
                self.why(
                    e,
                    "at most the object's size: the fingers start that far from the faces",
                )
            })?;
            let springs = self.springs(&gp, &g.springs, contact, obj)?;
            grasps.push(Grasp {
                label: g.label.clone(),
                points,
                fingers,
                internal_force: g.internal_force,
                springs,
                approach_backoff: g.approach_backoff,
                expect_rz_stiffness: g.expect_rz_stiffness,
            });
        }
        Ok(grasps)
    }

    /// The hand's finger for each of a grasp's points (`gp`: the grasp's field path): as
    /// `fingers` lists them (distinct, on the hand, one per point), or `0, 1, …` for three
    /// points and for `Auto`.
    fn grasp_fingers(
        &self,
        gp: &str,
        points: &GraspPoints,
        fingers: Option<&[usize]>,
    ) -> Result<Vec<usize>, ScenarioError> {
        let field = format!("{gp}.fingers");
        let n = match points {
            GraspPoints::Placed(p) => p.len(),
            GraspPoints::Auto(_) => {
                if fingers.is_some() {
                    return Err(self.err(
                        &field,
                        "an `Auto` grasp uses all the fingers and chooses their order: remove `fingers`",
                    ));
                }
                return Ok((0..FINGERS).collect());
            }
        };
        let Some(fingers) = fingers else {
            if n == FINGERS {
                return Ok((0..FINGERS).collect());
            }
            return Err(self.err(
                &field,
                format!(
                    "{n} points for a hand with {FINGERS} fingers: say which fingers take them, in point order (e.g. `fingers: [0, 2]`)"
                ),
            ));
        };
        if fingers.len() != n {
            return Err(self.err(
                &field,
                format!(
                    "{} fingers for {n} points: give one finger per point",
                    fingers.len()
                ),
            ));
        }
        for (k, &f) in fingers.iter().enumerate() {
            if f >= FINGERS {
                return Err(self.err(
                    &format!("{field}[{k}]"),
                    format!("finger {f}: the hand's fingers are 0 to {}", FINGERS - 1),
                ));
            }
            if fingers[..k].contains(&f) {
                return Err(self.err(
                    &format!("{field}[{k}]"),
                    format!("finger {f} is listed twice: one point per finger"),
                ));
            }
        }
        Ok(fingers.to_vec())
    }

    /// A grasp's points (`gp`: the grasp's field path): placed, one per finger
    /// ([`Self::grasp_points`]), or `Auto` (spelled so, 1 to [`MAX_AUTO_CANDIDATES`]
    /// candidates; whether it chooses the pose is settled by [`Self::auto_grasps`]).
    fn grasp_choice(
        &self,
        gp: &str,
        points: &PointsFile,
        obj: &CheckedShape,
    ) -> Result<GraspPoints, ScenarioError> {
        let field = format!("{gp}.points");
        match points {
            PointsFile::Placed(points) => {
                if !(MIN_FINGERS..=FINGERS).contains(&points.len()) {
                    return Err(self.err(
                        &field,
                        format!(
                            "the hand has {FINGERS} fingers: give {MIN_FINGERS} to {FINGERS} grasp points, got {}",
                            points.len()
                        ),
                    ));
                }
                self.grasp_points(gp, points, obj)?;
                Ok(GraspPoints::Placed(
                    points
                        .iter()
                        .map(|p| GraspPoint {
                            face: p.face.clone(),
                            uv: [p.uv.0, p.uv.1],
                            at_O: p.at_O.map(|a| Point3::new(a.0, a.1, a.2)),
                        })
                        .collect(),
                ))
            }
            PointsFile::Auto(a) => {
                let word = self.spelled(&field).unwrap_or_default();
                if word != "Auto" {
                    return Err(self.err(
                        &field,
                        format!(
                            "expected a list of grasp points `[(face: \"+x\"), …]`, `Auto` or \
                             `Auto(candidates: K)`, got `{}`",
                            crate::check::shorten(word)
                        ),
                    ));
                }
                let range = 1..=MAX_AUTO_CANDIDATES as u64;
                if !range.contains(&a.candidates) {
                    return Err(self.err(
                        &format!("{field}.candidates"),
                        format!(
                            "must be 1 to {MAX_AUTO_CANDIDATES} (the best feasible candidates \
                             executed), got {}",
                            a.candidates
                        ),
                    ));
                }
                Ok(GraspPoints::Auto(AutoGrasp {
                    candidates: a.candidates as usize,
                    choose_pose: false,
                }))
            }
        }
    }

    /// `Auto` grasps against the object: they choose the object's pose when `object.pose` is
    /// absent, which then every grasp must let them do (a placed grasp needs a pose); a planar
    /// object's grasps are placed (the search is spatial, §2.4).
    fn auto_grasps(&self, grasps: &mut [Grasp], object: &ObjectFile) -> Result<(), ScenarioError> {
        let auto: Vec<usize> = (0..grasps.len())
            .filter(|&i| matches!(grasps[i].points, GraspPoints::Auto(_)))
            .collect();
        let Some(&first) = auto.first() else {
            return Ok(());
        };
        if object.planar {
            return Err(self.err(
                &format!("grasps[{first}].points"),
                "a planar object's grasp points are placed: the grasp search is spatial \
                 (thesis §2.4), give the points",
            ));
        }
        if object.pose.is_some() {
            return Ok(());
        }
        if let Some(i) = (0..grasps.len()).find(|i| !auto.contains(i)) {
            return Err(self.err(
                "object.pose",
                format!(
                    "missing: grasps[{i}] places its points, so the object needs a pose in the \
                     palm (only `Auto` grasps choose one; grasps[{first}] is `Auto`)"
                ),
            ));
        }
        for g in grasps.iter_mut() {
            if let GraspPoints::Auto(a) = &mut g.points {
                a.choose_pose = true;
            }
        }
        Ok(())
    }

    /// A grasp's points (`gp`: the grasp's field path): `uv` within the object's size of the
    /// face centroid, `at_O` within the object's size of its centre, and no two fingers at the
    /// same point (the same face with the same `uv`, or the same `at_O`).
    fn grasp_points(
        &self,
        gp: &str,
        points: &[GraspPointFile],
        obj: &CheckedShape,
    ) -> Result<(), ScenarioError> {
        let why = "the object's size: a grasp point is on the object";
        for (j, p) in points.iter().enumerate() {
            let uv = format!("{gp}.points[{j}].uv");
            self.bounded3(&uv, (p.uv.0, p.uv.1, 0.0), obj.size, "m", why)?;
            if let Some(a) = p.at_O {
                let field = format!("{gp}.points[{j}].at_O");
                let q = self.finite3(&field, a)?;
                let d = robust_norm(&(q - obj.centre));
                if d > obj.size {
                    return Err(self.err(
                        &field,
                        format!(
                            "{a:?} is {} m from the object's centre: must be within the object's \
                             size ({} m): a grasp point is on the object",
                            num(d),
                            num(obj.size)
                        ),
                    ));
                }
            }
            let same = |q: &GraspPointFile| {
                q.face == p.face
                    && match (q.at_O, p.at_O) {
                        (Some(a), Some(b)) => a == b,
                        (None, None) => q.uv == p.uv,
                        _ => false,
                    }
            };
            if let Some(i) = points[..j].iter().position(same) {
                let what = if p.at_O.is_some() { "at_O" } else { "uv" };
                return Err(self.err(
                    &format!("{gp}.points[{j}]"),
                    format!(
                        "fingers {i} and {j} are planned at the same point ({gp}.points[{i}] and \
                         {gp}.points[{j}]: face {:?}, the same {what}): two fingertips cannot touch \
                         one point; move one of them",
                        p.face
                    ),
                ));
            }
        }
        Ok(())
    }

    /// A grasp's springs (`gp`: the grasp's field path), checked against the contact model.
    fn springs(
        &self,
        gp: &str,
        s: &SpringsFile,
        contact: ContactModel,
        obj: &CheckedShape,
    ) -> Result<SpringSynthesis, ScenarioError> {
        let stiffness = (MIN_STIFFNESS_N_PER_M, MAX_STIFFNESS_N_PER_M);
        let torsion = (MIN_TORSION_N_M_PER_RAD, MAX_TORSION_N_M_PER_RAD);
        match s {
            SpringsFile::PerContact {
                k_normal,
                k_tangent,
                k_torsion,
            } => {
                self.within(
                    &format!("{gp}.springs.k_normal"),
                    *k_normal,
                    stiffness,
                    "N/m",
                    "",
                )?;
                match (
                    k_torsion,
                    matches!(contact, ContactModel::SoftFinger { .. }),
                ) {
                    (Some(k), true) => {
                        self.within(
                            &format!("{gp}.springs.k_torsion"),
                            *k,
                            torsion,
                            "N·m/rad",
                            "",
                        )?;
                    }
                    (None, true) => {
                        return Err(self.err(
                            &format!("{gp}.springs.k_torsion"),
                            "missing: soft fingers need a torsional stiffness: add \
                             k_torsion: Some(…) (N·m/rad)",
                        ));
                    }
                    (Some(_), false) => {
                        return Err(self.err(
                            &format!("{gp}.springs.k_torsion"),
                            "only soft fingers have a torsional spring: omit it",
                        ));
                    }
                    (None, false) => {}
                }
                let kt = format!("{gp}.springs.k_tangent");
                if matches!(contact, ContactModel::Frictionless) {
                    if *k_tangent != 0.0 {
                        return Err(self.err(
                            &kt,
                            "frictionless contacts have no tangential springs: set 0 or omit",
                        ));
                    }
                } else if !self.written(&kt) {
                    return Err(self.err(
                        &kt,
                        "missing: contacts with friction need a tangential stiffness \
                         (N/m, finite and > 0)",
                    ));
                } else {
                    self.within(&kt, *k_tangent, stiffness, "N/m", "")?;
                }
                Ok(SpringSynthesis::PerContact {
                    k_normal: *k_normal,
                    k_tangent: *k_tangent,
                    k_torsion: *k_torsion,
                })
            }
            SpringsFile::ComplianceCenter {
                center_O,
                k_translation,
                k_rotation,
            } => {
                let c = self.near_object(&format!("{gp}.springs.center_O"), *center_O, obj)?;
                self.within(
                    &format!("{gp}.springs.k_translation"),
                    *k_translation,
                    stiffness,
                    "N/m",
                    "",
                )?;
                self.within(
                    &format!("{gp}.springs.k_rotation"),
                    *k_rotation,
                    torsion,
                    "N·m/rad",
                    "",
                )?;
                Ok(SpringSynthesis::ComplianceCenter(ComplianceCenterSpec {
                    center_O: Point3::from(c),
                    k_translation: *k_translation,
                    k_rotation: *k_rotation,
                }))
            }
        }
    }

    /// The controller settings (the servo rate against the physics rate is checked with
    /// [`Self::sim`]).
    fn control(&self, c: &ControlFile) -> Result<Control, ScenarioError> {
        if !(c.servo_rate_hz.is_finite() && (50.0..=1000.0).contains(&c.servo_rate_hz)) {
            return Err(self.err(
                "control.servo_rate_hz",
                format!("must be in [50, 1000] Hz, got {}", c.servo_rate_hz),
            ));
        }
        self.within(
            "control.stiffness_scale",
            c.stiffness_scale,
            STIFFNESS_SCALE_RANGE,
            "",
            "",
        )?;
        self.at_most(
            "control.damping_ratio",
            c.damping_ratio,
            MAX_DAMPING_RATIO,
            "",
        )
        .map_err(|e| {
            self.why(
                e,
                "a finger damped beyond it moves slower than any protocol phase, and a huge ratio \
                 overflows the damping",
            )
        })?;
        Ok(Control {
            servo_rate_hz: c.servo_rate_hz,
            stiffness_scale: c.stiffness_scale,
            damping_ratio: c.damping_ratio,
            geometric_correction: c.geometric_correction,
            realization: c.realization,
        })
    }

    /// The physics settings; the servo rate `c` may not exceed the physics rate.
    fn sim(&self, s: &SimFile, c: &Control) -> Result<SimSettings, ScenarioError> {
        self.within(
            "sim.dt",
            s.dt,
            DT_RANGE_S,
            "s",
            "coarser steps under-resolve the servo and the contacts; finer ones make any \
             protocol too many steps",
        )?;
        if c.servo_rate_hz * s.dt > 1.0 + 1e-9 {
            return Err(self.err(
                "control.servo_rate_hz",
                format!(
                    "servo rate {} Hz exceeds the physics rate {} Hz",
                    c.servo_rate_hz,
                    1.0 / s.dt
                ),
            ));
        }
        let g = self.finite3("sim.gravity", s.gravity)?;
        if robust_norm(&g) > MAX_GRAVITY_M_PER_S2 {
            return Err(self.err(
                "sim.gravity",
                format!(
                    "|g| must be at most {MAX_GRAVITY_M_PER_S2:e} m/s², got {:?}",
                    s.gravity
                ),
            ));
        }
        if s.substeps == 0 || s.substeps > 64 {
            return Err(self.err(
                "sim.substeps",
                format!("must be in 1..=64, got {}", s.substeps),
            ));
        }
        if s.pgs_iterations == 0 || s.pgs_iterations > 256 {
            return Err(self.err(
                "sim.pgs_iterations",
                format!("must be in 1..=256, got {}", s.pgs_iterations),
            ));
        }
        self.within(
            "sim.contact_hz",
            s.contact_hz,
            (MIN_CONTACT_HZ, MAX_CONTACT_HZ_DT / s.dt),
            "Hz",
            &format!(
                "at most {MAX_CONTACT_HZ_DT:e} × the step rate 1/dt = {} Hz: Rapier's contact is \
                 already rigid there, and its softness coefficients overflow further up; below \
                 {MIN_CONTACT_HZ} Hz a contact takes seconds to correct a penetration",
                num(1.0 / s.dt)
            ),
        )?;
        Ok(SimSettings {
            dt: s.dt,
            gravity: g,
            substeps: s.substeps,
            pgs_iterations: s.pgs_iterations,
            contact_hz: s.contact_hz,
            finger_links_collide: s.finger_links_collide,
        })
    }

    /// The protocols, in file order. `object.hold_in_fixture` (the object stays in its
    /// fixture) contradicts the releasing protocols (slip, disturbance); `object.planar` limits
    /// the stability axes to the planar ones; every phase lasts at least one step `dt`.
    fn protocols(
        &self,
        p: &ProtocolsFile,
        object: &ObjectFile,
        obj: &CheckedShape,
        dt: f64,
    ) -> Result<Protocols, ScenarioError> {
        let held = object.hold_in_fixture;
        let amplitudes = Amplitudes::new(obj);
        let stiffness = match &p.stiffness {
            Some(st) => Some(self.stiffness_protocol(st, &amplitudes, obj, dt)?),
            None => None,
        };
        let stability = match &p.stability {
            Some(st) => Some(self.stability_protocol(st, &amplitudes, object.planar, dt)?),
            None => None,
        };
        let contradicts = |protocol: &str| {
            self.err(
                protocol,
                format!(
                    "contradicts `object.hold_in_fixture: true`: holding keeps the object in its \
                     fixture instead of letting the grasp settle, and this protocol releases it \
                     from that unsettled pose, so its response mixes the settling with the \
                     protocol's: drop `{protocol}` or `object.hold_in_fixture`"
                ),
            )
        };
        let slip = match &p.slip {
            Some(_) if held => return Err(contradicts("protocols.slip")),
            Some(sl) => Some(self.slip_protocol(sl)?),
            None => None,
        };
        let disturbance = match &p.disturbance {
            Some(_) if held => return Err(contradicts("protocols.disturbance")),
            Some(d) => Some(self.disturbance_protocol(d, dt)?),
            None => None,
        };
        let servo = match &p.servo {
            Some(_) if held => return Err(contradicts("protocols.servo")),
            Some(sv) => {
                let f = "protocols.servo";
                self.within(
                    &format!("{f}.observe_s"),
                    sv.observe_s,
                    (dt, MAX_OBSERVE_S),
                    "s",
                    "",
                )?;
                if sv.bisections > MAX_SERVO_BISECTIONS {
                    return Err(self.err(
                        &format!("{f}.bisections"),
                        format!(
                            "must be at most {MAX_SERVO_BISECTIONS}, got {}",
                            sv.bisections
                        ),
                    ));
                }
                Some(ServoProtocol {
                    observe_s: sv.observe_s,
                    bisections: sv.bisections,
                })
            }
            None => None,
        };
        let insertion = match &p.insertion {
            Some(_) if held => return Err(contradicts("protocols.insertion")),
            Some(i) => Some(self.insertion_protocol(i, obj)?),
            None => None,
        };
        Ok(Protocols {
            stiffness,
            stability,
            slip,
            disturbance,
            servo,
            insertion,
        })
    }

    /// The insertion protocol: lengths against the object's size, the grid's size capped.
    fn insertion_protocol(
        &self,
        i: &InsertionProtocolFile,
        obj: &CheckedShape,
    ) -> Result<InsertionProtocol, ScenarioError> {
        let f = |k: &str| format!("protocols.insertion.{k}");
        let size = obj.size;
        let tip_O = self.near_object(&f("tip_O"), i.tip_O, obj)?;
        let axis_O = self.direction(&f("axis_O"), i.axis_O)?;
        let hole_side = self.within(
            &f("hole_side"),
            i.hole_side,
            (0.0, size),
            "m",
            "the object's size",
        )?;
        let depth = self.within(&f("depth"), i.depth, (0.0, size), "m", "the object's size")?;
        let chamfer_width = self.at_most(&f("chamfer_width"), i.chamfer_width, size / 4.0, "m")?;
        let chamfer = self.within(
            &f("chamfer_angle_deg"),
            i.chamfer_angle_deg,
            (5.0, 85.0),
            "°",
            "",
        )?;
        let target_depth = self.within(
            &f("target_depth"),
            i.target_depth,
            (0.0, depth),
            "m",
            "at most the hole's depth",
        )?;
        let speed = self.within(&f("speed"), i.speed, (1e-4, 0.5), "m/s", "")?;
        let gap = self.at_most(&f("gap"), i.gap, size / 4.0, "m")?;
        let max_force = self.within(
            &f("max_force"),
            i.max_force,
            (MIN_FORCE_N, MAX_FORCE_N),
            "N",
            "",
        )?;
        let mu = self.at_most(&f("mu"), i.mu, MAX_MU, "")?;
        for (name, list, hi, unit) in [
            ("lateral_errors", &i.lateral_errors, size / 4.0, "m"),
            ("angular_errors_deg", &i.angular_errors_deg, 30.0, "°"),
        ] {
            if list.is_empty() {
                return Err(self.err(&f(name), "give at least one error (0 for none)"));
            }
            for (k, &e) in list.iter().enumerate() {
                self.within(&format!("{}[{k}]", f(name)), e, (-hi, hi), unit, "")?;
            }
        }
        let n = i.lateral_errors.len() * i.angular_errors_deg.len();
        if n > MAX_INSERTION_TRIALS {
            return Err(self.err(
                &f("lateral_errors"),
                format!("{n} trials (lateral × angular errors): at most {MAX_INSERTION_TRIALS}"),
            ));
        }
        Ok(InsertionProtocol {
            tip_O: Point3::from(tip_O),
            axis_O,
            hole_side,
            depth,
            chamfer_width,
            chamfer_angle: chamfer.to_radians(),
            target_depth,
            speed,
            gap,
            max_force,
            mu,
            lateral_errors: i.lateral_errors.clone(),
            angular_errors: i
                .angular_errors_deg
                .iter()
                .map(|d| d.to_radians())
                .collect(),
        })
    }

    fn stiffness_protocol(
        &self,
        st: &StiffnessProtocolFile,
        amp: &Amplitudes,
        obj: &CheckedShape,
        dt: f64,
    ) -> Result<StiffnessProtocol, ScenarioError> {
        let duration = (dt, MAX_DURATION_S);
        if st.translation.is_empty() || st.rotation.is_empty() {
            return Err(self.err(
                "protocols.stiffness",
                "give at least one translation and one rotation amplitude",
            ));
        }
        if st.translation.len() != st.rotation.len() {
            return Err(self.err(
                "protocols.stiffness.rotation",
                format!(
                    "{} rotation amplitudes for {} in protocols.stiffness.translation: the \
                     protocol measures them in (translation, rotation) pairs, so give as many of \
                     each",
                    st.rotation.len(),
                    st.translation.len()
                ),
            ));
        }
        for (k, v) in st.translation.iter().enumerate() {
            let field = format!("protocols.stiffness.translation[{k}]");
            self.within(&field, *v, amp.translation, "m", &amp.t_why)?;
        }
        for (k, v) in st.rotation.iter().enumerate() {
            let field = format!("protocols.stiffness.rotation[{k}]");
            self.within(&field, *v, amp.rotation, "rad", &amp.r_why)?;
        }
        self.within("protocols.stiffness.ramp_s", st.ramp_s, duration, "s", "")?;
        self.at_most(
            "protocols.stiffness.settle_s",
            st.settle_s,
            MAX_DURATION_S,
            "s",
        )?;
        self.within(
            "protocols.stiffness.average_s",
            st.average_s,
            duration,
            "s",
            "",
        )?;
        if let Some(r) = st.reference_O {
            self.near_object("protocols.stiffness.reference_O", r, obj)?;
        }
        Ok(stiffness_protocol(st))
    }

    fn stability_protocol(
        &self,
        st: &StabilityProtocolFile,
        amp: &Amplitudes,
        planar: bool,
        dt: f64,
    ) -> Result<StabilityProtocol, ScenarioError> {
        let p = "protocols.stability";
        let duration = (dt, MAX_DURATION_S);
        self.within(
            &format!("{p}.translation"),
            st.translation,
            amp.translation,
            "m",
            &amp.t_why,
        )?;
        self.within(
            &format!("{p}.rotation"),
            st.rotation,
            amp.rotation,
            "rad",
            &amp.r_why,
        )?;
        self.within(&format!("{p}.observe_s"), st.observe_s, duration, "s", "")?;
        for (k, a) in st.axes.iter().enumerate() {
            let field = format!("{p}.axes[{k}]");
            if *a >= 6 {
                return Err(self.err(
                    &field,
                    format!("axis {a} is not in 0..6 (x, y, z, rx, ry, rz)"),
                ));
            }
            if planar && !PLANAR_AXES.contains(a) {
                return Err(self.err(
                    &field,
                    format!(
                        "axis {a} is not one of a planar object's axes {PLANAR_AXES:?} (x, y, rz): \
                         `object.planar: true` measures only those; drop the axis or \
                         object.planar"
                    ),
                ));
            }
            if let Some(j) = st.axes[..k].iter().position(|b| b == a) {
                return Err(self.err(
                    &field,
                    format!("axis {a} is listed twice (also at {p}.axes[{j}])"),
                ));
            }
        }
        for (f, v) in [("doublings", st.doublings), ("bisections", st.bisections)] {
            if v > 10 {
                return Err(self.err(&format!("{p}.{f}"), format!("must be at most 10, got {v}")));
            }
        }
        Ok(StabilityProtocol {
            translation: st.translation,
            rotation: st.rotation,
            observe_s: st.observe_s,
            axes: st.axes.clone(),
            doublings: st.doublings,
            bisections: st.bisections,
        })
    }

    fn slip_protocol(&self, sl: &SlipProtocolFile) -> Result<SlipProtocol, ScenarioError> {
        let p = "protocols.slip";
        let direction_O = self.direction(&format!("{p}.direction_O"), sl.direction_O)?;
        self.within(
            &format!("{p}.rate_n_per_s"),
            sl.rate_n_per_s,
            (0.0, MAX_RAMP_RATE_N_PER_S),
            "N/s",
            "",
        )?;
        self.within(
            &format!("{p}.max_force"),
            sl.max_force,
            (0.0, MAX_FORCE_N),
            "N",
            "",
        )?;
        let ramp = sl.max_force / sl.rate_n_per_s;
        if ramp > MAX_DURATION_S {
            return Err(self.err(
                &format!("{p}.rate_n_per_s"),
                format!(
                    "ramping to {p}.max_force {} N at {} N/s takes {} s, more than the longest \
                     protocol phase, {MAX_DURATION_S} s: raise the rate or lower max_force",
                    num(sl.max_force),
                    num(sl.rate_n_per_s),
                    num(ramp)
                ),
            ));
        }
        Ok(SlipProtocol {
            direction_O,
            rate_n_per_s: sl.rate_n_per_s,
            max_force: sl.max_force,
        })
    }

    fn disturbance_protocol(
        &self,
        d: &DisturbanceProtocolFile,
        dt: f64,
    ) -> Result<DisturbanceProtocol, ScenarioError> {
        let p = "protocols.disturbance";
        let duration = (dt, MAX_DURATION_S);
        let direction_O = self.direction(&format!("{p}.direction_O"), d.direction_O)?;
        let bounded = |field: &str, v: f64, hi: f64, unit: &str| {
            self.at_most(&format!("{p}.{field}"), v, hi, unit)
        };
        bounded("impulse_n_s", d.impulse_n_s, MAX_IMPULSE_N_S, "N·s")?;
        bounded("sustained_n", d.sustained_n, MAX_FORCE_N, "N")?;
        self.within(&format!("{p}.observe_s"), d.observe_s, duration, "s", "")?;
        bounded(
            "angular_impulse_n_m_s",
            d.angular_impulse_n_m_s,
            MAX_ANGULAR_IMPULSE_N_M_S,
            "N·m·s",
        )?;
        bounded("sustained_n_m", d.sustained_n_m, MAX_MOMENT_N_M, "N·m")?;
        let moment_axis_O = match d.moment_axis_O {
            Some(a) => Some(self.direction(&format!("{p}.moment_axis_O"), a)?),
            None if d.angular_impulse_n_m_s > 0.0 || d.sustained_n_m > 0.0 => {
                return Err(self.err(
                    &format!("{p}.moment_axis_O"),
                    "missing: an angular impulse or a sustained moment needs an axis \
                     (moment_axis_O: Some((x, y, z)))",
                ));
            }
            None => None,
        };
        if [
            d.impulse_n_s,
            d.sustained_n,
            d.angular_impulse_n_m_s,
            d.sustained_n_m,
        ]
        .iter()
        .all(|m| *m == 0.0)
        {
            return Err(self.err(
                p,
                "every magnitude (impulse_n_s, sustained_n, angular_impulse_n_m_s, \
                 sustained_n_m) is 0, so the protocol would disturb nothing: give one or drop \
                 protocols.disturbance",
            ));
        }
        Ok(DisturbanceProtocol {
            direction_O,
            impulse_n_s: d.impulse_n_s,
            sustained_n: d.sustained_n,
            moment_axis_O,
            angular_impulse_n_m_s: d.angular_impulse_n_m_s,
            sustained_n_m: d.sustained_n_m,
            observe_s: d.observe_s,
        })
    }

    fn pass(&self, p: &PassFile) -> Result<PassCriteria, ScenarioError> {
        let why = "a relative tolerance of 1 already passes a measured 0";
        for (field, v) in [
            ("pass.eigen_rel_tol", p.eigen_rel_tol),
            ("pass.slip_onset_rel_tol", p.slip_onset_rel_tol),
            ("pass.growth_rate_rel_tol", p.growth_rate_rel_tol),
            ("pass.servo_limit_rel_tol", p.servo_limit_rel_tol),
            ("pass.release_limit_rel_tol", p.release_limit_rel_tol),
        ] {
            self.within(field, v, (0.0, MAX_REL_TOL), "", why)?;
        }
        Ok(PassCriteria {
            eigen_rel_tol: p.eigen_rel_tol,
            slip_onset_rel_tol: p.slip_onset_rel_tol,
            growth_rate_rel_tol: p.growth_rate_rel_tol,
            servo_limit_rel_tol: p.servo_limit_rel_tol,
            release_limit_rel_tol: p.release_limit_rel_tol,
        })
    }

    fn outputs(&self, o: &OutputsFile) -> Result<Outputs, ScenarioError> {
        if o.decimation == 0 {
            return Err(self.err("outputs.decimation", "must be ≥ 1"));
        }
        Ok(Outputs {
            record: o.record,
            svg: o.svg,
            decimation: o.decimation,
        })
    }
}

/// The amplitude bounds of the stiffness and stability protocols, with the reasons the
/// messages give.
struct Amplitudes {
    /// Translation amplitude range, m.
    translation: (f64, f64),
    /// Rotation amplitude range, rad.
    rotation: (f64, f64),
    /// Why the translation range is what it is.
    t_why: String,
    /// Why the rotation range is what it is.
    r_why: String,
}

impl Amplitudes {
    fn new(obj: &CheckedShape) -> Self {
        Self {
            translation: (
                MIN_TRANSLATION_AMPLITUDE_M,
                MAX_TRANSLATION_AMPLITUDE_SIZES * obj.size,
            ),
            rotation: (MIN_ROTATION_AMPLITUDE_RAD, MAX_ROTATION_AMPLITUDE_RAD),
            t_why: format!(
                "below {MIN_TRANSLATION_AMPLITUDE_M:e} m the simulator's contact creep, ~1e-8 m, \
                 is measured instead of the grasp; above {MAX_TRANSLATION_AMPLITUDE_SIZES} object \
                 sizes the fingers leave the object's faces"
            ),
            r_why: format!(
                "below {MIN_ROTATION_AMPLITUDE_RAD:e} rad the simulator's contact creep is \
                 measured instead of the grasp"
            ),
        }
    }
}

/// A number for messages: plain for ordinary magnitudes, 4 significant digits in scientific
/// notation otherwise (`1e300`, not 301 digits).
/// Why `path` (not a regular file) cannot be read as one: it is a directory, something else,
/// or the operating system's reason it cannot be looked at ("no such file", "permission denied").
fn not_a_file(path: &std::path::Path) -> String {
    let shown = crate::check::shorten(&path.display().to_string());
    match std::fs::metadata(path) {
        Ok(m) if m.is_dir() => format!("{shown} is a directory, not a file"),
        Ok(_) => format!("{shown} is not a regular file"),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => format!("no such file {shown}"),
        Err(e) => format!("{shown}: {e}"),
    }
}

/// A value in a scenario error: five significant digits in the plain range
/// ([`crate::check::num_with`]).
fn num(v: f64) -> String {
    crate::check::num_with(v, 5)
}

/// |v| without overflow or underflow: scaled by the largest |component| first.
fn robust_norm(v: &Vector3<f64>) -> f64 {
    let m = v.amax();
    if m == 0.0 || !m.is_finite() {
        m
    } else {
        m * (v / m).norm()
    }
}

/// The number of distinct face planes of the hull of `vertices`, the planes the simulator
/// erodes ([`crate::geometry::hull_planes`], limit [`MAX_ERODED_PLANES`]). 0 when the hull fails
/// (the geometry check reports that).
fn hull_face_planes(vertices: &[Vector3<f64>]) -> usize {
    crate::geometry::hull_planes(vertices).map_or(0, |p| p.len())
}
