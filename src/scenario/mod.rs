#![allow(non_snake_case)]
//! Scenarios: a RON file (`scenarios/*.ron`) parsed into [`file::ScenarioFile`], then validated
//! into a typed [`Scenario`] (STYLE.md: raw config → checked config).
//!
//! Every error names the file, the line and column, and the field:
//! `scenarios/cube.ron:12:9: contact.mu: must be finite and ≥ 0, got -0.5`. A field the file
//! does not write (it took its default) is reported, as missing, where its closest enclosing
//! field is written; a RON type error names the field whose value is at the error position
//! (`object.mass: expected a float`). Magnitudes are bounded (the `MAX_*`/`*_RANGE_*`
//! constants) so that absurd but finite inputs are errors here rather than NaNs, hangs or
//! solver failures later.

pub mod file;

use crate::contact::ContactModel;
use file::*;
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use std::path::{Path, PathBuf};

pub use file::{ShapeFile as Shape, SignExpectation};

/// A scenario error: where (file, line, column, field) and what.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("{path}: cannot read scenario: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// RON syntax or schema error (unknown field, wrong type, …).
    #[error("{path}:{line}:{col}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        col: usize,
        /// What serde/ron said.
        message: String,
    },
    /// A value that parses but is invalid.
    #[error("{path}:{line}:{col}: {field}: {message}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// 1-based line (0 when the field is absent from the file and a default was invalid).
        line: usize,
        /// 1-based column.
        col: usize,
        /// Dotted field path, e.g. `grasps[0].springs.k_normal`.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// No scenario of that name.
    #[error("no scenario `{name}` (looked for {tried:?})")]
    NotFound {
        /// The name asked for.
        name: String,
        /// The paths tried.
        tried: Vec<PathBuf>,
    },
}

/// A validated grasp.
#[derive(Debug, Clone)]
pub struct Grasp {
    /// Label for reports.
    pub label: String,
    /// One grasp point per finger: face name and its (u, v) offset from the face centroid, m.
    pub points: Vec<(String, [f64; 2])>,
    /// Per point, a point in O to project onto the face instead of `uv`, m.
    pub points_O: Vec<Option<Point3<f64>>>,
    /// Total normal squeeze force, N.
    pub internal_force: f64,
    /// Spring synthesis choice.
    pub springs: SpringsFile,
    /// Approach back-off, m.
    pub approach_backoff: f64,
    /// Expected sign of the measured `K[rz][rz]`.
    pub expect_rz_stiffness: SignExpectation,
}

/// A validated scenario.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// Name.
    pub name: String,
    /// Description.
    pub description: String,
    /// The file it came from.
    pub path: PathBuf,
    /// Object shape (validated numbers; geometry is built by the pipeline).
    pub shape: ShapeFile,
    /// Pose of O in the palm frame H.
    pub X_HO: Isometry3<f64>,
    /// Object mass, kg.
    pub mass: f64,
    /// Planar-constrained object.
    pub planar: bool,
    /// Measure in the fixture (no release).
    pub hold_in_fixture: bool,
    /// Contact model.
    pub contact: ContactModel,
    /// URDF path (resolved).
    pub urdf: PathBuf,
    /// Tendon routing path (resolved).
    pub tendons: PathBuf,
    /// Pose of the palm frame H in the world.
    pub X_WH: Isometry3<f64>,
    /// Grasps to run.
    pub grasps: Vec<Grasp>,
    /// Controller settings.
    pub control: ControlFile,
    /// Physics settings.
    pub sim: SimFile,
    /// Protocols (validated; the slip and disturbance directions and the moment axis are unit
    /// vectors).
    pub protocols: ProtocolsFile,
    /// Pass criteria.
    pub pass: PassFile,
    /// Outputs.
    pub outputs: OutputsFile,
}

/// Number of fingers of the hand; every grasp names one point per finger.
pub const FINGERS: usize = 3;

/// Most sides of a `Prism`: the simulator rounds the object's convex collider by eroding its
/// face planes, at most [`crate::sim::MAX_ERODED_PLANES`] of them, and an n-prism has n + 2
/// faces. The same plane limit applies to the hull of a `Points`/`Mesh` object.
pub const MAX_PRISM_SIDES: usize = crate::sim::MAX_ERODED_PLANES - 2;
/// Range of every length of an object (primitive parameters, extents of a point set or mesh), m.
pub const OBJECT_SIZE_RANGE_M: (f64, f64) = (1e-3, 10.0);
/// Range of the object mass, kg.
pub const MASS_RANGE_KG: (f64, f64) = (1e-6, 1e4);
/// Largest spring stiffness (normal, tangential, compliance-centre translation), N/m.
pub const MAX_STIFFNESS_N_PER_M: f64 = 1e7;
/// Largest torsional or rotational stiffness, N·m/rad.
pub const MAX_TORSION_N_M_PER_RAD: f64 = 1e3;
/// Largest force (internal grasp force, sustained disturbance, slip ramp maximum), N.
pub const MAX_FORCE_N: f64 = 1e4;
/// Largest moment (sustained disturbance moment), N·m.
pub const MAX_MOMENT_N_M: f64 = 1e3;
/// Largest linear impulse, N·s.
pub const MAX_IMPULSE_N_S: f64 = 1e2;
/// Largest angular impulse, N·m·s.
pub const MAX_ANGULAR_IMPULSE_N_M_S: f64 = 10.0;
/// Largest slip ramp rate, N/s.
pub const MAX_RAMP_RATE_N_PER_S: f64 = 1e4;
/// Largest gravity magnitude, m/s².
pub const MAX_GRAVITY_M_PER_S2: f64 = 1e3;
/// Largest duration of a protocol phase (ramp, settle, average, observe), s.
pub const MAX_DURATION_S: f64 = 100.0;
/// A compliance centre or stiffness reference point must lie within this many object sizes of
/// the object's centre (the synthesis of a centre at 1e300 m does not end).
pub const MAX_CENTER_DISTANCE_SIZES: f64 = 1e3;
/// Smallest translation amplitude of the stiffness and stability protocols, m: the simulator's
/// contact creep (about 1e-8 m over a protocol) makes smaller displacements measure noise.
pub const MIN_TRANSLATION_AMPLITUDE_M: f64 = 1e-6;
/// Smallest rotation amplitude of the stiffness and stability protocols, rad (the creep over
/// the fingertip lever arms).
pub const MIN_ROTATION_AMPLITUDE_RAD: f64 = 1e-5;
/// Largest translation amplitude of the stiffness and stability protocols, in object sizes
/// (the harness counts a move of a tenth of the size as a dropped object).
pub const MAX_TRANSLATION_AMPLITUDE_SIZES: f64 = 0.1;
/// Largest rotation amplitude of the stiffness and stability protocols, rad.
pub const MAX_ROTATION_AMPLITUDE_RAD: f64 = 0.5;
/// Longest grasp label (labels name output files).
pub const MAX_LABEL_LEN: usize = 64;

impl Scenario {
    /// Resolves a bare name (`pegs`, `pegs.ron`) against `scenarios/` (relative to the current
    /// directory, then to the crate root), or takes an existing path as is.
    pub fn resolve(name: &str) -> Result<PathBuf, ScenarioError> {
        let p = PathBuf::from(name);
        if p.is_file() {
            return Ok(p);
        }
        let file = if name.ends_with(".ron") {
            name.to_string()
        } else {
            format!("{name}.ron")
        };
        let tried = vec![
            PathBuf::from("scenarios").join(&file),
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("scenarios")
                .join(&file),
        ];
        tried
            .iter()
            .find(|p| p.is_file())
            .cloned()
            .ok_or_else(|| ScenarioError::NotFound {
                name: name.into(),
                tried,
            })
    }

    /// Reads and validates a scenario file.
    pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
        let src = std::fs::read_to_string(path).map_err(|source| ScenarioError::Io {
            path: path.into(),
            source,
        })?;
        Self::from_str(&src, path)
    }

    /// Parses and validates scenario source text; `path` is used in messages and to resolve
    /// relative asset paths.
    pub fn from_str(src: &str, path: &Path) -> Result<Scenario, ScenarioError> {
        let raw: ScenarioFile = ron::from_str(src).map_err(|e| parse_error(src, path, &e))?;
        Validator {
            path,
            outline: outline(src, None).fields,
        }
        .validate(raw)
    }
}

/// A RON parse error, with the dotted path of the field whose value is at the error position
/// (`object.mass: expected a float`) and, for a missing required field, the position of the
/// struct that lacks it.
fn parse_error(src: &str, path: &Path, e: &ron::error::SpannedError) -> ScenarioError {
    let at = byte_at(src, e.span.start.line, e.span.start.col);
    let o = outline(src, Some(at));
    let here = o.path_at_stop.unwrap_or_default();
    let group = o.group_at_stop.unwrap_or_default();
    let join = |a: &str, b: &str| {
        if a.is_empty() {
            b.to_string()
        } else {
            format!("{a}.{b}")
        }
    };
    use ron::error::Error as E;
    let (field, message) = match &e.code {
        E::MissingStructField { field, .. } => (
            join(&group, field),
            "is required but missing from the file".to_string(),
        ),
        E::ExpectedFloat => (here, "expected a float (e.g. `0.5`)".into()),
        E::ExpectedInteger => (here, "expected an integer".into()),
        E::ExpectedBoolean => (here, "expected a boolean (`true` or `false`)".into()),
        E::ExpectedString | E::ExpectedStringEnd => {
            (here, "expected a string in double quotes".into())
        }
        E::ExpectedOption => (
            here,
            "expected an option: write `Some(value)` or `None`".into(),
        ),
        E::ExpectedArray => (here, "expected a list `[…]`".into()),
        other => (here, other.to_string()),
    };
    // A missing field is reported where its struct is written.
    let (line, col) = match &e.code {
        E::MissingStructField { .. } => locate_nearest(src, &field)
            .map_or((e.span.start.line, e.span.start.col), |l| (l.line, l.col)),
        _ => (e.span.start.line, e.span.start.col),
    };
    ScenarioError::Parse {
        path: path.into(),
        line,
        col,
        message: if field.is_empty() {
            message
        } else {
            format!("{field}: {message}")
        },
    }
}

/// The validated shape plus the numbers later checks need.
struct CheckedShape {
    shape: ShapeFile,
    /// Centre of a sphere containing the object, in O, m.
    centre: Vector3<f64>,
    /// Diameter of that sphere (bounding-box diagonal), m.
    size: f64,
}

struct Validator<'a> {
    path: &'a Path,
    /// Every field path written in the file with its byte offset ([`outline`]).
    outline: Vec<(String, usize, (usize, usize))>,
}

impl Validator<'_> {
    /// Whether `field` is written in the file.
    fn written(&self, field: &str) -> bool {
        self.outline.iter().any(|(f, ..)| f == field)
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

    fn non_negative(&self, field: &str, v: f64) -> Result<f64, ScenarioError> {
        if v.is_finite() && v >= 0.0 {
            Ok(v)
        } else {
            Err(self.err(
                field,
                format!("must be finite and ≥ 0, {}", self.got(field, v)),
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
        Err(self.err(
            field,
            format!(
                "must be finite and in {range} {unit}{why}, {}",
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
                    "must be finite and in [0, {}] {unit}, {}",
                    num(hi),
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
    /// directions (their plain norms overflow to ∞ and underflow to 0).
    fn direction(&self, field: &str, v: (f64, f64, f64)) -> Result<Vector3<f64>, ScenarioError> {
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
        Ok(u / u.norm())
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

    fn pose(&self, field: &str, p: &PoseFile) -> Result<Isometry3<f64>, ScenarioError> {
        let t = self.finite3(&format!("{field}.position"), p.position)?;
        let r =
            self.finite3(&format!("{field}.rpy_deg"), p.rpy_deg)? * (std::f64::consts::PI / 180.0);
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

    /// Loads a mesh file's vertices, scaled by `scale`, as the points of a `Points` shape.
    ///
    /// OBJ: every `v x y z [w]` line (w, a curve weight, is ignored; `v x y z r g b` vertex
    /// colours too), whether or not a face uses it — the object is the hull of the vertices.
    /// STL: every triangle corner.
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
                .filter(|q| q.is_file());
            beside.unwrap_or_else(|| self.resolve_asset(path))
        };
        if !file.is_file() {
            return Err(self.err(field, format!("no such file {}", file.display())));
        }
        let shown = file.display();
        let ext = file
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        // (vertex as read, where: "OBJ line 7" / "STL vertex 3")
        let raw: Vec<([f64; 3], String)> = match ext.as_deref() {
            Some("obj") => {
                let bytes =
                    std::fs::read(&file).map_err(|e| self.err(field, format!("{shown}: {e}")))?;
                let text = String::from_utf8_lossy(&bytes);
                let mut out = Vec::new();
                for (k, line) in text.lines().enumerate() {
                    let line = line.split('#').next().unwrap_or("");
                    let mut tok = line.split_whitespace();
                    if tok.next() != Some("v") {
                        continue;
                    }
                    let nums: Result<Vec<f64>, _> = tok.map(str::parse::<f64>).collect();
                    let where_ = format!("OBJ line {}", k + 1);
                    match nums {
                        Ok(n) if matches!(n.len(), 3 | 4 | 6) => {
                            out.push(([n[0], n[1], n[2]], where_));
                        }
                        _ => {
                            return Err(self.err(
                                field,
                                format!(
                                    "{shown}: {where_}: a vertex is `v x y z [w]` with numbers, \
                                     got {:?}",
                                    line.trim()
                                ),
                            ));
                        }
                    }
                }
                out
            }
            Some("stl") => {
                let mut r = std::fs::File::open(&file)
                    .map_err(|e| self.err(field, format!("{shown}: {e}")))?;
                let mesh = stl_io::read_stl(&mut r)
                    .map_err(|e| self.err(field, format!("{shown}: not a readable STL: {e}")))?;
                mesh.vertices
                    .iter()
                    .enumerate()
                    .map(|(i, v)| (v.0.map(f64::from), format!("STL vertex {i}")))
                    .collect()
            }
            _ => {
                return Err(self.err(
                    field,
                    format!("{shown}: not a mesh format read here (use .obj or .stl)"),
                ));
            }
        };
        if let Some((v, w)) = raw.iter().find(|(v, _)| !v.iter().all(|c| c.is_finite())) {
            return Err(self.err(field, format!("{shown}: {w}: vertex {v:?} is not finite")));
        }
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
        let primitive = |shape: ShapeFile, half: Vector3<f64>| CheckedShape {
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
                primitive(s.clone(), Vector3::new(size.0, size.1, size.2) / 2.0)
            }
            ShapeFile::Cube { side } => {
                let a = self.length(&format!("{f}.side"), *side)? / 2.0;
                primitive(s.clone(), Vector3::new(a, a, a))
            }
            ShapeFile::SquarePeg { side, length } => {
                let a = self.length(&format!("{f}.side"), *side)? / 2.0;
                let l = self.length(&format!("{f}.length"), *length)? / 2.0;
                primitive(s.clone(), Vector3::new(a, a, l))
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
                            "must be in 3..={MAX_PRISM_SIDES}, got {sides}: the simulator rounds \
                             the object's convex collider by eroding its face planes, at most \
                             {} of them (sim::MAX_ERODED_PLANES), and an n-prism has n + 2 faces",
                            crate::sim::MAX_ERODED_PLANES
                        ),
                    ));
                }
                let r = self.length(&format!("{f}.circumradius"), *circumradius)?;
                let h = self.length(&format!("{f}.height"), *height)?;
                primitive(s.clone(), Vector3::new(r, 0.0, h / 2.0))
            }
            ShapeFile::Tetrahedron { edge } => {
                let e = self.length(&format!("{f}.edge"), *edge)?;
                // Circumradius e·√(3/8).
                primitive(s.clone(), Vector3::new(e * (3.0f64 / 8.0).sqrt(), 0.0, 0.0))
            }
            ShapeFile::TriangularPrism { edge, height } => {
                let e = self.length(&format!("{f}.edge"), *edge)?;
                let h = self.length(&format!("{f}.height"), *height)?;
                primitive(s.clone(), Vector3::new(e / 3f64.sqrt(), 0.0, h / 2.0))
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
                primitive(s.clone(), Vector3::new(e / 3f64.sqrt(), 0.0, h / 2.0))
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
        let limit = crate::sim::MAX_ERODED_PLANES;
        if planes > limit {
            return Err(self.err(
                "object.shape",
                format!(
                    "the convex hull has {planes} face planes, more than the {limit} the \
                     simulator can erode to round its collider (sim::MAX_ERODED_PLANES): \
                     simplify the hull"
                ),
            ));
        }
        Ok(CheckedShape {
            shape: ShapeFile::Points {
                points: points.to_vec(),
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
                format!("must be non-empty [A-Za-z0-9_-], got {:?}", f.name),
            ));
        }
        let obj = self.shape(&f.object.shape)?;
        let shape = obj.shape.clone();
        let mass = self.within("object.mass", f.object.mass, MASS_RANGE_KG, "kg", "")?;
        let X_HO = self.pose("object.pose", &f.object.pose)?;
        let contact = match f.contact.model {
            ContactModelName::Frictionless => ContactModel::Frictionless,
            ContactModelName::HardFinger => ContactModel::HardFinger {
                mu: self.non_negative("contact.mu", f.contact.mu)?,
            },
            ContactModelName::SoftFinger => ContactModel::SoftFinger {
                mu: self.non_negative("contact.mu", f.contact.mu)?,
                mu_t: self.non_negative("contact.mu_t", f.contact.mu_t)?,
            },
        };
        let urdf = self.resolve_asset(&f.hand.urdf);
        if !urdf.is_file() {
            return Err(self.err("hand.urdf", format!("no such file {}", urdf.display())));
        }
        let tendons = self.resolve_asset(&f.hand.tendons);
        if !tendons.is_file() {
            return Err(self.err(
                "hand.tendons",
                format!("no such file {}", tendons.display()),
            ));
        }
        let X_WH = self.pose("hand.pose", &f.hand.pose)?;
        if f.grasps.is_empty() {
            return Err(self.err("grasps", "at least one grasp is required"));
        }
        let stiffness = (0.0, MAX_STIFFNESS_N_PER_M);
        let torsion = (0.0, MAX_TORSION_N_M_PER_RAD);
        let mut grasps = Vec::new();
        let mut labels: Vec<String> = Vec::new();
        for (i, g) in f.grasps.iter().enumerate() {
            let gp = format!("grasps[{i}]");
            self.label(i, &g.label, &labels)?;
            labels.push(g.label.clone());
            if g.points.len() != FINGERS {
                return Err(self.err(
                    &format!("{gp}.points"),
                    format!(
                        "the hand has {FINGERS} fingers: give {FINGERS} grasp points, got {}",
                        g.points.len()
                    ),
                ));
            }
            for (j, p) in g.points.iter().enumerate() {
                if !(p.uv.0.is_finite() && p.uv.1.is_finite()) {
                    return Err(self.err(
                        &format!("{gp}.points[{j}].uv"),
                        format!("must be finite, got {:?}", p.uv),
                    ));
                }
                if let Some(a) = p.at_O {
                    self.finite3(&format!("{gp}.points[{j}].at_O"), a)?;
                }
            }
            self.within(
                &format!("{gp}.internal_force"),
                g.internal_force,
                (0.0, MAX_FORCE_N),
                "N",
                "",
            )?;
            self.non_negative(&format!("{gp}.approach_backoff"), g.approach_backoff)?;
            match &g.springs {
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
                }
                SpringsFile::ComplianceCenter {
                    center_O,
                    k_translation,
                    k_rotation,
                } => {
                    self.near_object(&format!("{gp}.springs.center_O"), *center_O, &obj)?;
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
                }
            }
            grasps.push(Grasp {
                label: g.label.clone(),
                points: g
                    .points
                    .iter()
                    .map(|p| (p.face.clone(), [p.uv.0, p.uv.1]))
                    .collect(),
                points_O: g
                    .points
                    .iter()
                    .map(|p| p.at_O.map(|a| Point3::new(a.0, a.1, a.2)))
                    .collect(),
                internal_force: g.internal_force,
                springs: g.springs.clone(),
                approach_backoff: g.approach_backoff,
                expect_rz_stiffness: g.expect_rz_stiffness,
            });
        }
        let c = &f.control;
        if !(c.servo_rate_hz.is_finite() && (50.0..=1000.0).contains(&c.servo_rate_hz)) {
            return Err(self.err(
                "control.servo_rate_hz",
                format!("must be in [50, 1000] Hz, got {}", c.servo_rate_hz),
            ));
        }
        self.positive("control.stiffness_scale", c.stiffness_scale)?;
        self.non_negative("control.damping_ratio", c.damping_ratio)?;
        let s = &f.sim;
        if !(s.dt.is_finite() && s.dt > 0.0 && s.dt <= 1e-3) {
            return Err(self.err("sim.dt", format!("must be in (0, 1e-3] s, got {}", s.dt)));
        }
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
        self.positive("sim.contact_hz", s.contact_hz)?;
        let mut protocols = f.protocols.clone();
        let duration = (0.0, MAX_DURATION_S);
        let translation = (
            MIN_TRANSLATION_AMPLITUDE_M,
            MAX_TRANSLATION_AMPLITUDE_SIZES * obj.size,
        );
        let rotation = (MIN_ROTATION_AMPLITUDE_RAD, MAX_ROTATION_AMPLITUDE_RAD);
        let t_why = format!(
            "below {MIN_TRANSLATION_AMPLITUDE_M:e} m the simulator's contact creep, ~1e-8 m, is \
             measured instead of the grasp; above {MAX_TRANSLATION_AMPLITUDE_SIZES} object sizes \
             the object counts as dropped"
        );
        let r_why = format!(
            "below {MIN_ROTATION_AMPLITUDE_RAD:e} rad the simulator's contact creep is measured \
             instead of the grasp"
        );
        if let Some(st) = &f.protocols.stiffness {
            if st.translation.is_empty() || st.rotation.is_empty() {
                return Err(self.err(
                    "protocols.stiffness",
                    "give at least one translation and one rotation amplitude",
                ));
            }
            for (k, a) in st.translation.iter().enumerate() {
                let field = format!("protocols.stiffness.translation[{k}]");
                self.within(&field, *a, translation, "m", &t_why)?;
            }
            for (k, a) in st.rotation.iter().enumerate() {
                let field = format!("protocols.stiffness.rotation[{k}]");
                self.within(&field, *a, rotation, "rad", &r_why)?;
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
                self.near_object("protocols.stiffness.reference_O", r, &obj)?;
            }
        }
        if let Some(st) = &f.protocols.stability {
            let p = "protocols.stability";
            self.within(
                &format!("{p}.translation"),
                st.translation,
                translation,
                "m",
                &t_why,
            )?;
            self.within(
                &format!("{p}.rotation"),
                st.rotation,
                rotation,
                "rad",
                &r_why,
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
                if let Some(j) = st.axes[..k].iter().position(|b| b == a) {
                    return Err(self.err(
                        &field,
                        format!("axis {a} is listed twice (also at {p}.axes[{j}])"),
                    ));
                }
            }
            if st.doublings > 10 {
                return Err(self.err(
                    &format!("{p}.doublings"),
                    format!("must be at most 10, got {}", st.doublings),
                ));
            }
        }
        let held = |protocol: &str| {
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
        if let Some(sl) = &f.protocols.slip {
            let p = "protocols.slip";
            if f.object.hold_in_fixture {
                return Err(held(p));
            }
            let d = self.direction(&format!("{p}.direction_O"), sl.direction_O)?;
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
            if let Some(s) = &mut protocols.slip {
                s.direction_O = (d.x, d.y, d.z);
            }
        }
        if let Some(d) = &f.protocols.disturbance {
            let p = "protocols.disturbance";
            if f.object.hold_in_fixture {
                return Err(held(p));
            }
            let v = self.direction(&format!("{p}.direction_O"), d.direction_O)?;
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
            let axis = match d.moment_axis_O {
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
            if let Some(s) = &mut protocols.disturbance {
                s.direction_O = (v.x, v.y, v.z);
                s.moment_axis_O = axis.map(|a| (a.x, a.y, a.z));
            }
        }
        self.positive("pass.eigen_rel_tol", f.pass.eigen_rel_tol)?;
        self.positive("pass.slip_onset_rel_tol", f.pass.slip_onset_rel_tol)?;
        if f.outputs.decimation == 0 {
            return Err(self.err("outputs.decimation", "must be ≥ 1"));
        }
        Ok(Scenario {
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
            control: f.control,
            sim: f.sim,
            protocols,
            pass: f.pass,
            outputs: f.outputs,
        })
    }
}

/// A number for messages: plain for ordinary magnitudes, 4 significant digits in scientific
/// notation otherwise (`1e300`, not 301 digits).
fn num(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 || !v.is_finite() || (1e-4..1e4).contains(&a) {
        let r: f64 = format!("{v:.4e}").parse().unwrap_or(v);
        format!("{r}")
    } else {
        let r: f64 = format!("{v:.3e}").parse().unwrap_or(v);
        format!("{r:e}")
    }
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

/// The number of distinct face planes of the hull of `vertices`, by the simulator's own count
/// ([`crate::sim::hull_face_planes`], limit [`crate::sim::MAX_ERODED_PLANES`]). 0 when the hull
/// fails (the geometry check reports that).
fn hull_face_planes(vertices: &[Vector3<f64>]) -> usize {
    let pts: Vec<nalgebra::Point3<f64>> = vertices
        .iter()
        .map(|v| nalgebra::Point3::from(*v))
        .collect();
    crate::sim::hull_face_planes(&pts).unwrap_or(0)
}

/// The result of [`outline`].
struct Outline {
    /// Every field written in the file: dotted path (`grasps[1].springs.k_normal`; list
    /// elements as `protocols.stiffness.translation[0]`), byte offset, 1-based (line, column).
    fields: Vec<(String, usize, (usize, usize))>,
    /// The dotted path of the value being written at the stop offset, if one was given.
    path_at_stop: Option<String>,
    /// The dotted path of the innermost group (struct, list element) open at the stop offset.
    group_at_stop: Option<String>,
}

/// One nesting level of the RON source.
struct Frame {
    open: u8,
    /// The key whose value is being written at this level (`(` groups).
    key: Option<String>,
    /// Element index (`[` lists).
    index: usize,
    /// Whether the current list element has started.
    started: bool,
}

fn frame_path(stack: &[Frame]) -> String {
    let mut s = String::new();
    for f in stack {
        if f.open == b'[' {
            s.push_str(&format!("[{}]", f.index));
        } else if let Some(k) = &f.key {
            if !s.is_empty() {
                s.push('.');
            }
            s.push_str(k);
        }
    }
    s
}

/// A lexical outline of RON source: the dotted path and position of every written field, and
/// optionally the path of the value at byte `stop`. Strings, raw strings, chars and (nested)
/// comments are skipped; unnamed groups (`Some(…)`, `PerContact(…)`, tuples) add no segment,
/// so paths read as the validator names fields. Linear in the source length.
fn outline(src: &str, stop: Option<usize>) -> Outline {
    let b = src.as_bytes();
    let n = b.len();
    let mut fields = Vec::new();
    let mut stack: Vec<Frame> = Vec::new();
    let (mut line, mut line_start) = (1usize, 0usize);
    let mut i = 0usize;
    // Skips from `i` over whitespace and comments, counting lines; returns the new offset.
    let skip_ws = |mut i: usize, line: &mut usize, line_start: &mut usize| -> usize {
        while i < n {
            match b[i] {
                b'\n' => {
                    *line += 1;
                    *line_start = i + 1;
                    i += 1;
                }
                c if c.is_ascii_whitespace() => i += 1,
                b'/' if i + 1 < n && b[i + 1] == b'/' => {
                    while i < n && b[i] != b'\n' {
                        i += 1;
                    }
                }
                b'/' if i + 1 < n && b[i + 1] == b'*' => {
                    let mut depth = 0usize;
                    while i < n {
                        if b[i] == b'/' && i + 1 < n && b[i + 1] == b'*' {
                            depth += 1;
                            i += 2;
                        } else if b[i] == b'*' && i + 1 < n && b[i + 1] == b'/' {
                            depth -= 1;
                            i += 2;
                            if depth == 0 {
                                break;
                            }
                        } else {
                            if b[i] == b'\n' {
                                *line += 1;
                                *line_start = i + 1;
                            }
                            i += 1;
                        }
                    }
                }
                _ => break,
            }
        }
        i
    };
    let col_of = |at: usize, line_start: usize| src[line_start..at].chars().count() + 1;
    loop {
        i = skip_ws(i, &mut line, &mut line_start);
        if i >= n || stop.is_some_and(|s| i >= s) {
            break;
        }
        // A list element starts at its first token.
        if !matches!(b[i], b',' | b')' | b']' | b'}')
            && let Some(top) = stack.last_mut()
            && top.open == b'['
            && !top.started
        {
            top.started = true;
            fields.push((frame_path(&stack), i, (line, col_of(i, line_start))));
        }
        match b[i] {
            b'(' | b'[' | b'{' => {
                stack.push(Frame {
                    open: b[i],
                    key: None,
                    index: 0,
                    started: false,
                });
                i += 1;
            }
            b')' | b']' | b'}' => {
                stack.pop();
                i += 1;
            }
            b',' => {
                if let Some(top) = stack.last_mut() {
                    if top.open == b'[' {
                        top.index += 1;
                        top.started = false;
                    } else {
                        top.key = None;
                    }
                }
                i += 1;
            }
            b'"' => {
                i += 1;
                while i < n && b[i] != b'"' {
                    if b[i] == b'\\' {
                        i += 1;
                    } else if b[i] == b'\n' {
                        line += 1;
                        line_start = i + 1;
                    }
                    i += 1;
                }
                i += 1;
            }
            b'\'' => {
                i += 1;
                while i < n && b[i] != b'\'' {
                    if b[i] == b'\\' {
                        i += 1;
                    }
                    i += 1;
                }
                i += 1;
            }
            b'r' if i + 1 < n && matches!(b[i + 1], b'"' | b'#') => {
                // Raw string r#"…"# (or a raw identifier r#name, skipped as a token).
                let mut j = i + 1;
                while j < n && b[j] == b'#' {
                    j += 1;
                }
                let hashes = j - i - 1;
                if j < n && b[j] == b'"' {
                    let close: String = std::iter::once('"')
                        .chain(std::iter::repeat_n('#', hashes))
                        .collect();
                    let end = src[j + 1..]
                        .find(&close)
                        .map_or(n, |k| j + 1 + k + close.len());
                    for (k, c) in b[i..end].iter().enumerate() {
                        if *c == b'\n' {
                            line += 1;
                            line_start = i + k + 1;
                        }
                    }
                    i = end;
                } else {
                    i = j;
                }
            }
            c if c.is_ascii_alphabetic() || c == b'_' => {
                let start = i;
                while i < n && (b[i].is_ascii_alphanumeric() || b[i] == b'_') {
                    i += 1;
                }
                let (mut l2, mut s2) = (line, line_start);
                let j = skip_ws(i, &mut l2, &mut s2);
                if j < n && b[j] == b':' {
                    let col = col_of(start, line_start);
                    if let Some(top) = stack.last_mut() {
                        top.key = Some(src[start..i].to_string());
                    }
                    fields.push((frame_path(&stack), start, (line, col)));
                }
            }
            _ => i += 1,
        }
    }
    let path_at_stop = stop.map(|_| frame_path(&stack));
    if let Some(top) = stack.last_mut() {
        top.key = None;
    }
    let group_at_stop = stop.map(|_| frame_path(&stack));
    Outline {
        fields,
        path_at_stop,
        group_at_stop,
    }
}

/// Byte offset of a 1-based (line, column in characters) position, clamped to the source.
fn byte_at(src: &str, line: usize, col: usize) -> usize {
    let mut start = 0usize;
    for _ in 1..line {
        match src[start..].find('\n') {
            Some(k) => start += k + 1,
            None => return src.len(),
        }
    }
    src[start..]
        .char_indices()
        .nth(col.saturating_sub(1))
        .map_or(src.len(), |(k, _)| start + k)
}

/// The parent of a dotted field path (`a.b[2]` → `a.b`, `a.b` → `a`), if any.
fn parent(field: &str) -> Option<&str> {
    if field.ends_with(']') {
        return field.rfind('[').map(|k| &field[..k]);
    }
    field.rfind(['.', '[']).map(|k| &field[..k])
}

/// The written field nearest to `field`: itself, else its closest written ancestor.
fn nearest<'a>(
    outline: &'a [(String, usize, (usize, usize))],
    field: &str,
) -> Option<(&'a str, (usize, usize))> {
    let mut f = Some(field);
    while let Some(name) = f {
        if let Some((p, _, lc)) = outline.iter().find(|(p, ..)| p == name) {
            return Some((p.as_str(), *lc));
        }
        f = parent(name);
    }
    None
}

/// Where a field, or failing that its closest enclosing field, is written ([`locate_nearest`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FieldLocation {
    /// 1-based line.
    pub line: usize,
    /// 1-based column (characters).
    pub col: usize,
    /// The field found there: the one asked for, or an ancestor when it is not in the file.
    pub field: String,
}

/// Finds the 1-based (line, column) of a dotted field path in RON source
/// (`grasps[1].springs.k_normal`, `protocols.stiffness.translation[0]`: the key, or the list
/// element). Returns `None` when the field is not written in the file.
pub fn locate(src: &str, field: &str) -> Option<(usize, usize)> {
    outline(src, None)
        .fields
        .into_iter()
        .find(|(p, ..)| p == field)
        .map(|(_, _, lc)| lc)
}

/// Like [`locate`], but a field that is not written in the file (it took its default) is
/// reported at its closest enclosing field that is: `grasps[0].springs.k_tangent` absent →
/// where `grasps[0].springs` is written.
pub fn locate_nearest(src: &str, field: &str) -> Option<FieldLocation> {
    let o = outline(src, None);
    nearest(&o.fields, field).map(|(f, (line, col))| FieldLocation {
        line,
        col,
        field: f.to_string(),
    })
}

/// The object's position in H as a point.
pub fn origin(x: &Isometry3<f64>) -> Point3<f64> {
    Point3::from(x.translation.vector)
}

#[cfg(test)]
mod tests {
    use super::*;

    const MINIMAL: &str = r#"(
    name: "t",
    object: (shape: Cube(side: 0.04), mass: 0.1),
    contact: (model: HardFinger, mu: 0.8),
    grasps: [(
        points: [(face: "+x"), (face: "-x"), (face: "+y")],
        internal_force: 1.0,
        springs: PerContact(k_normal: 1000.0, k_tangent: 1000.0),
    )],
)"#;

    #[test]
    fn minimal_scenario_validates() {
        let s = Scenario::from_str(MINIMAL, Path::new("t.ron")).expect("valid");
        assert_eq!(s.grasps[0].points.len(), 3);
        assert_eq!(s.contact, ContactModel::HardFinger { mu: 0.8 });
    }

    #[test]
    fn unknown_field_names_line_and_column() {
        let src = MINIMAL.replace("mu: 0.8", "frction: 0.8");
        let e = Scenario::from_str(&src, Path::new("t.ron")).unwrap_err();
        let msg = e.to_string();
        assert!(msg.starts_with("t.ron:4:"), "{msg}");
        assert!(msg.contains("frction"), "{msg}");
    }

    #[test]
    fn negative_mu_names_the_field_and_line() {
        let src = MINIMAL.replace("mu: 0.8", "mu: -0.5");
        let e = Scenario::from_str(&src, Path::new("t.ron")).unwrap_err();
        let msg = e.to_string();
        assert!(msg.starts_with("t.ron:4:"), "{msg}");
        assert!(msg.contains("contact.mu"), "{msg}");
        let src = MINIMAL.replace("k_normal: 1000.0", "k_normal: NaN");
        let msg = Scenario::from_str(&src, Path::new("t.ron"))
            .unwrap_err()
            .to_string();
        assert!(
            msg.contains("grasps[0].springs.k_normal") && msg.starts_with("t.ron:8:"),
            "{msg}"
        );
    }

    #[test]
    fn wrong_finger_count_is_rejected() {
        let src = MINIMAL.replace(r#", (face: "+y")"#, "");
        let msg = Scenario::from_str(&src, Path::new("t.ron"))
            .unwrap_err()
            .to_string();
        assert!(
            msg.contains("grasps[0].points") && msg.contains("3 fingers"),
            "{msg}"
        );
    }

    /// Validates `src` (as `t.ron`) and returns the error message.
    fn err_of(src: &str) -> String {
        match Scenario::from_str(src, Path::new("t.ron")) {
            Ok(_) => panic!("expected an error for:\n{src}"),
            Err(e) => e.to_string(),
        }
    }

    /// Asserts the message names `field` at a real position (`t.ron:L:C:` with L ≥ 1) and
    /// contains every `part`.
    fn assert_names(msg: &str, field: &str, parts: &[&str]) {
        let rest = msg
            .strip_prefix("t.ron:")
            .unwrap_or_else(|| panic!("{msg}"));
        let line: usize = rest
            .split(':')
            .next()
            .and_then(|l| l.parse().ok())
            .unwrap_or(0);
        assert!(line >= 1, "no line in: {msg}");
        assert!(
            msg.contains(&format!(": {field}: ")),
            "field {field} not named in: {msg}"
        );
        for p in parts {
            assert!(msg.contains(p), "{p:?} not in: {msg}");
        }
    }

    /// The line (1-based) of the first occurrence of `needle` in `src`.
    fn line_of(src: &str, needle: &str) -> usize {
        src[..src
            .find(needle)
            .unwrap_or_else(|| panic!("{needle} not in source"))]
            .matches('\n')
            .count()
            + 1
    }

    fn with(replace: &str, by: &str) -> String {
        assert!(MINIMAL.contains(replace), "{replace} not in MINIMAL");
        MINIMAL.replace(replace, by)
    }

    const GRASP: &str = r#"points: [(face: "+x"), (face: "-x"), (face: "+y")],"#;

    #[test]
    fn labels_that_are_not_plain_file_name_parts_are_rejected() {
        for bad in [
            "../../x",
            "a/b",
            r"a\\b",
            "",
            "a..b",
            "tab\there",
            "µ",
            "new\nline",
        ] {
            let src = with(GRASP, &format!("label: \"{bad}\", {GRASP}"));
            let msg = err_of(&src);
            assert_names(&msg, "grasps[0].label", &["label names output files"]);
            assert!(
                msg.starts_with(&format!("t.ron:{}:", line_of(&src, "label:"))),
                "{msg}"
            );
        }
        for good in ["outside-in", "v1.2 grasp_A"] {
            let src = with(GRASP, &format!("label: \"{good}\", {GRASP}"));
            let s = Scenario::from_str(&src, Path::new("t.ron")).unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(s.grasps[0].label, good);
        }
    }

    #[test]
    fn duplicate_labels_are_rejected_even_when_defaulted() {
        let g = r#"(points: [(face: "+x"), (face: "-x"), (face: "+y")], internal_force: 1.0,
        springs: PerContact(k_normal: 1000.0, k_tangent: 1000.0))"#;
        let two = |a: &str, b: &str| {
            let (ga, gb) = (
                g.replacen('(', &format!("({a}"), 1),
                g.replacen('(', &format!("({b}"), 1),
            );
            format!(
                "(name: \"t\", object: (shape: Cube(side: 0.04), mass: 0.1),\n contact: (model: \
                 HardFinger, mu: 0.8),\n grasps: [{ga},\n {gb}])"
            )
        };
        let src = two(r#"label: "A", "#, r#"label: "a", "#);
        assert_names(&err_of(&src), "grasps[1].label", &["grasps[0]", "\"a\""]);
        let src = two("", "");
        let msg = err_of(&src);
        assert_names(&msg, "grasps[1].label", &["missing", "\"grasp\""]);
        // Reported at the second grasp, the nearest written enclosing field.
        let at = src.rfind("(points").expect("grasp");
        let line = src[..at].matches('\n').count() + 1;
        assert!(msg.starts_with(&format!("t.ron:{line}:")), "{msg}");
        Scenario::from_str(
            &two(r#"label: "a", "#, r#"label: "b", "#),
            Path::new("t.ron"),
        )
        .unwrap_or_else(|e| panic!("{e}"));
    }

    #[test]
    fn prism_sides_are_bounded_by_the_simulators_plane_limit() {
        let sides = |n: &str| {
            with(
                "Cube(side: 0.04)",
                &format!("Prism(sides: {n}, circumradius: 0.02, height: 0.04)"),
            )
        };
        for n in ["2", "127", "2000000"] {
            assert_names(
                &err_of(&sides(n)),
                "object.shape.sides",
                &[
                    &format!("got {n}"),
                    &format!("3..={MAX_PRISM_SIDES}"),
                    "n + 2 faces",
                ],
            );
        }
        assert_eq!(MAX_PRISM_SIDES + 2, crate::sim::MAX_ERODED_PLANES);
        let ok = with(
            GRASP,
            r#"points: [(face: "side0"), (face: "side42"), (face: "side84")],"#,
        );
        let ok = ok.replace(
            "Cube(side: 0.04)",
            &format!("Prism(sides: {MAX_PRISM_SIDES}, circumradius: 0.02, height: 0.04)"),
        );
        Scenario::from_str(&ok, Path::new("t.ron")).unwrap_or_else(|e| panic!("{e}"));
    }

    /// The plane count mirrors the simulator's; on exact prisms it equals the geometry's
    /// merged face count (an independent construction), n + 2.
    #[test]
    fn hull_plane_count_matches_the_prism_face_count() {
        for n in [3, 6, 40, 126, 200] {
            let p = crate::geometry::primitives::regular_prism(n, 0.02, 0.04).expect("prism");
            let planes = hull_face_planes(p.vertices());
            assert_eq!(planes, n + 2, "n = {n}: {planes} planes");
            assert_eq!(p.faces().len(), n + 2);
        }
    }

    #[test]
    fn a_point_hull_with_too_many_face_planes_is_rejected_with_the_count() {
        let points = |n: usize| {
            let mut s = String::new();
            for k in 0..n {
                let t = std::f64::consts::TAU * k as f64 / n as f64;
                for z in [-0.02, 0.02] {
                    s.push_str(&format!("({}, {}, {z}), ", 0.02 * t.cos(), 0.02 * t.sin()));
                }
            }
            with("Cube(side: 0.04)", &format!("Points(points: [{s}])"))
        };
        let msg = err_of(&points(150));
        assert_names(&msg, "object.shape", &["152 face planes", "128"]);
        let ok = points(100).replace(GRASP, r#"points: [(face: "face0", at_O: Some((0.02, 0.0, 0.0))), (face: "face1"), (face: "face2")],"#);
        Scenario::from_str(&ok, Path::new("t.ron")).unwrap_or_else(|e| panic!("{e}"));
    }

    #[test]
    fn every_shape_parameter_must_be_a_finite_positive_length() {
        let cases = [
            ("Box(size: (NaN, 0.04, 0.04))", "object.shape.size", "NaN"),
            (
                "Box(size: (0.04, inf, 0.04))",
                "object.shape.size",
                "component 1",
            ),
            (
                "Box(size: (0.04, 0.04, -1.0))",
                "object.shape.size",
                "component 2",
            ),
            ("Cube(side: 1e300)", "object.shape.side", "1e300"),
            ("Cube(side: 1e-300)", "object.shape.side", "1e-300"),
            (
                "SquarePeg(side: 0.04, length: NaN)",
                "object.shape.length",
                "NaN",
            ),
            (
                "Prism(sides: 6, circumradius: 0.0, height: 0.04)",
                "object.shape.circumradius",
                "got 0",
            ),
            (
                "Prism(sides: 6, circumradius: 0.02, height: 20.0)",
                "object.shape.height",
                "20",
            ),
            ("Tetrahedron(edge: -inf)", "object.shape.edge", "-inf"),
            (
                "TriangularPrism(edge: 0.05, height: NaN)",
                "object.shape.height",
                "NaN",
            ),
            (
                "TriangularRing(outer_edge: 0.1, inner_edge: NaN, height: 0.04)",
                "object.shape.inner_edge",
                "NaN",
            ),
            (
                "TriangularRing(outer_edge: 0.1, inner_edge: 0.2, height: 0.04)",
                "object.shape.inner_edge",
                "smaller",
            ),
            (
                r#"Mesh(path: "tests/fixtures/meshes/cube40mm.obj", scale: NaN)"#,
                "object.shape.scale",
                "NaN",
            ),
        ];
        for (shape, field, part) in cases {
            let src = with("Cube(side: 0.04)", shape);
            assert_names(&err_of(&src), field, &[part]);
        }
    }

    #[test]
    fn a_mesh_scale_that_overflows_or_leaves_the_size_range_names_the_scale() {
        let mesh = |scale: &str| {
            with(
                "Cube(side: 0.04)",
                &format!(r#"Mesh(path: "tests/fixtures/meshes/cube40mm.obj", scale: {scale})"#),
            )
        };
        // 20 × 1e307 overflows.
        assert_names(
            &err_of(&mesh("1e307")),
            "object.shape.scale",
            &["overflows", "OBJ line 2"],
        );
        assert_names(
            &err_of(&mesh("1e300")),
            "object.shape.scale",
            &["bounding box", "millimetres"],
        );
        assert_names(
            &err_of(&mesh("1e-300")),
            "object.shape.scale",
            &["bounding box"],
        );
        let s = Scenario::from_str(&mesh("0.001"), Path::new("t.ron"))
            .unwrap_or_else(|e| panic!("{e}"));
        assert!(matches!(&s.shape, ShapeFile::Points { points } if points.len() == 8));
    }

    #[test]
    fn obj_meshes_use_every_vertex_line_and_report_the_obj_line() {
        let mesh = |file: &str| {
            with(
                "Cube(side: 0.04)",
                &format!(r#"Mesh(path: "tests/fixtures/meshes/{file}", scale: 0.001)"#),
            )
        };
        let s = Scenario::from_str(&mesh("cube40mm_vertices_only.obj"), Path::new("t.ron"))
            .unwrap_or_else(|e| panic!("{e}"));
        let ShapeFile::Points { points } = &s.shape else {
            panic!("a mesh becomes points")
        };
        assert_eq!(points.len(), 8);
        assert!(
            points.iter().all(|p| [p.0, p.1, p.2]
                .iter()
                .all(|c| (c.abs() - 0.02).abs() < 1e-15)),
            "{points:?}"
        );
        assert_names(
            &err_of(&mesh("nan_on_line_3.obj")),
            "object.shape.path",
            &["OBJ line 3", "not finite"],
        );
    }

    #[test]
    fn directions_are_checked_with_a_scaled_norm_and_stored_as_unit_vectors() {
        let slip = |d: &str| {
            with(
                "contact: (model: HardFinger, mu: 0.8),",
                &format!(
                    "contact: (model: HardFinger, mu: 0.8),\n    protocols: (stiffness: None, slip: Some((direction_O: {d}, rate_n_per_s: 5.0, max_force: 3.0))),"
                ),
            )
        };
        let unit = |d: &str| {
            let s = Scenario::from_str(&slip(d), Path::new("t.ron"))
                .unwrap_or_else(|e| panic!("{d}: {e}"));
            s.protocols.slip.expect("slip").direction_O
        };
        let r = 1.0 / 3f64.sqrt();
        let u = unit("(1e300, 1e300, 1e300)");
        assert!(
            (u.0 - r).abs() < 1e-15 && (u.1 - r).abs() < 1e-15 && (u.2 - r).abs() < 1e-15,
            "{u:?}"
        );
        assert_eq!(unit("(0.0, 0.0, 5e-324)"), (0.0, 0.0, 1.0));
        assert_eq!(unit("(0.0, -2.0, 0.0)"), (0.0, -1.0, 0.0));
        for bad in ["(0.0, 0.0, 0.0)", "(NaN, 0.0, 1.0)", "(inf, 0.0, 0.0)"] {
            assert_names(&err_of(&slip(bad)), "protocols.slip.direction_O", &[]);
        }
        let dist = |axis: &str| {
            with(
                "contact: (model: HardFinger, mu: 0.8),",
                &format!(
                    "contact: (model: HardFinger, mu: 0.8),\n    protocols: (stiffness: None, disturbance: Some((direction_O: (1e300, 0.0, 0.0), impulse_n_s: 1e-3, sustained_n: 0.1, moment_axis_O: Some({axis}), sustained_n_m: 1e-3, observe_s: 0.1))),"
                ),
            )
        };
        let s = Scenario::from_str(&dist("(0.0, 0.0, 5e-324)"), Path::new("t.ron"))
            .unwrap_or_else(|e| panic!("{e}"));
        let d = s.protocols.disturbance.expect("disturbance");
        assert_eq!(
            (d.direction_O, d.moment_axis_O),
            ((1.0, 0.0, 0.0), Some((0.0, 0.0, 1.0)))
        );
        assert_names(
            &err_of(&dist("(0.0, 0.0, 0.0)")),
            "protocols.disturbance.moment_axis_O",
            &["non-zero"],
        );
    }

    #[test]
    fn stability_axes_must_be_distinct_and_in_range() {
        let axes = |a: &str| {
            with(
                "contact: (model: HardFinger, mu: 0.8),",
                &format!(
                    "contact: (model: HardFinger, mu: 0.8),\n    protocols: (stability: Some((translation: 2e-4, rotation: 4e-3, observe_s: 0.3, axes: {a}))),"
                ),
            )
        };
        assert_names(
            &err_of(&axes("[0, 6]")),
            "protocols.stability.axes[1]",
            &["axis 6"],
        );
        assert_names(
            &err_of(&axes("[5, 2, 5]")),
            "protocols.stability.axes[2]",
            &["twice", "axes[0]"],
        );
        Scenario::from_str(&axes("[0, 5]"), Path::new("t.ron")).unwrap_or_else(|e| panic!("{e}"));
    }

    #[test]
    fn protocol_amplitudes_below_the_noise_floor_are_rejected() {
        let st = |t: &str, r: &str| {
            with(
                "contact: (model: HardFinger, mu: 0.8),",
                &format!(
                    "contact: (model: HardFinger, mu: 0.8),\n    protocols: (stiffness: Some((translation: [2e-5, {t}], rotation: [4e-4, {r}], ramp_s: 0.05, settle_s: 0.1, average_s: 0.05)), stability: Some((translation: {t}, rotation: {r}, observe_s: 0.3))),"
                ),
            )
        };
        assert_names(
            &err_of(&st("1e-7", "4e-4")),
            "protocols.stiffness.translation[1]",
            &["creep", "1e-7"],
        );
        assert_names(
            &err_of(&st("2e-5", "1e-6")),
            "protocols.stiffness.rotation[1]",
            &["creep"],
        );
        assert_names(
            &err_of(&st("1.0", "4e-4")),
            "protocols.stiffness.translation[1]",
            &["object sizes"],
        );
        let stab = st("2e-5", "4e-4")
            .replace("translation: 2e-5, rotation", "translation: 5e-7, rotation");
        assert_names(
            &err_of(&stab),
            "protocols.stability.translation",
            &["creep"],
        );
        Scenario::from_str(&st("1e-6", "1e-5"), Path::new("t.ron"))
            .unwrap_or_else(|e| panic!("{e}"));
    }

    #[test]
    fn holding_in_the_fixture_contradicts_the_releasing_protocols() {
        let held = |p: &str| {
            with(
                "mass: 0.1)",
                &format!("mass: 0.1, hold_in_fixture: true),\n    protocols: ({p}),"),
            )
            .replace("),,", "),")
        };
        let slip = "slip: Some((direction_O: (0.0, 0.0, 1.0), rate_n_per_s: 5.0, max_force: 3.0))";
        let dist = "disturbance: Some((direction_O: (1.0, 0.0, 0.0), impulse_n_s: 2e-3, sustained_n: 0.3, observe_s: 0.3))";
        assert_names(
            &err_of(&held(slip)),
            "protocols.slip",
            &["object.hold_in_fixture"],
        );
        assert_names(
            &err_of(&held(dist)),
            "protocols.disturbance",
            &["object.hold_in_fixture"],
        );
        let stiff = "stiffness: Some((translation: [2e-5], rotation: [4e-4], ramp_s: 0.05, settle_s: 0.1, average_s: 0.05))";
        Scenario::from_str(&held(stiff), Path::new("t.ron")).unwrap_or_else(|e| panic!("{e}"));
    }

    #[test]
    fn control_fields_default_one_by_one() {
        let src = with(
            "contact: (model: HardFinger, mu: 0.8),",
            "contact: (model: HardFinger, mu: 0.8),\n    control: (servo_rate_hz: 500.0),",
        );
        let s = Scenario::from_str(&src, Path::new("t.ron")).unwrap_or_else(|e| panic!("{e}"));
        let d = ControlFile::default();
        assert_eq!(s.control.servo_rate_hz, 500.0);
        assert_eq!(
            (
                s.control.stiffness_scale,
                s.control.damping_ratio,
                s.control.geometric_correction
            ),
            (d.stiffness_scale, d.damping_ratio, d.geometric_correction)
        );
    }

    #[test]
    fn an_absent_field_is_reported_missing_at_its_nearest_written_parent() {
        // k_tangent is absent in grasp 0 but written in grasp 1: the position must be grasp 0's
        // `springs`, not grasp 1's `k_tangent`.
        let src = r#"(
    name: "t",
    object: (shape: Cube(side: 0.04), mass: 0.1),
    contact: (model: HardFinger, mu: 0.8),
    grasps: [
        (label: "a", points: [(face: "+x"), (face: "-x"), (face: "+y")], internal_force: 1.0,
            springs: PerContact(k_normal: 1000.0)),
        (label: "b", points: [(face: "+x"), (face: "-x"), (face: "+y")], internal_force: 1.0,
            springs: PerContact(k_normal: 1000.0, k_tangent: 1000.0)),
    ],
)"#;
        let msg = err_of(src);
        assert_names(&msg, "grasps[0].springs.k_tangent", &["missing"]);
        assert!(msg.starts_with("t.ron:7:13:"), "{msg}");
        assert!(!msg.contains("got 0"), "{msg}");
        let src = with(
            "contact: (model: HardFinger, mu: 0.8),",
            "contact: (model: HardFinger, mu: 0.8),\n    protocols: (disturbance: Some((direction_O: (0.0, 0.0, 1.0), impulse_n_s: 2e-3, sustained_n: 0.3, sustained_n_m: 1.5e-3, observe_s: 0.3))),",
        );
        let msg = err_of(&src);
        assert_names(&msg, "protocols.disturbance.moment_axis_O", &["missing"]);
        assert!(
            msg.starts_with(&format!("t.ron:{}:", line_of(&src, "disturbance:"))),
            "{msg}"
        );
    }

    #[test]
    fn ron_type_errors_name_the_field() {
        let cases = [
            (
                "mass: 0.1",
                r#"mass: "0.1""#,
                "object.mass",
                "expected a float",
            ),
            (
                "mass: 0.1",
                "mass: 0.1, planar: 1",
                "object.planar",
                "expected a boolean",
            ),
            (
                r#"(face: "+y")"#,
                "(face: 3)",
                "grasps[0].points[2].face",
                "expected a string",
            ),
            (
                "k_tangent: 1000.0)",
                "k_tangent: 1000.0, k_torsion: 0.05)",
                "grasps[0].springs.k_torsion",
                "Some(",
            ),
            (
                "internal_force: 1.0,",
                "internal_force: true,",
                "grasps[0].internal_force",
                "expected a float",
            ),
        ];
        for (from, to, field, part) in cases {
            let src = with(from, to);
            let msg = err_of(&src);
            assert_names(&msg, field, &[part]);
            let line = line_of(&src, to.split(':').next().unwrap_or(to));
            assert!(msg.starts_with(&format!("t.ron:{line}:")), "{msg}");
        }
        // A missing required field: named in full, at the struct that lacks it.
        let msg = err_of(&with("mass: 0.1", "planar: false"));
        assert_names(&msg, "object.mass", &["required"]);
        assert!(msg.starts_with("t.ron:3:"), "{msg}");
    }

    #[test]
    fn absurd_magnitudes_are_rejected_at_validation() {
        let cases = [
            (
                "k_normal: 1000.0",
                "k_normal: 1e300",
                "grasps[0].springs.k_normal",
                "1e7",
            ),
            (
                "k_tangent: 1000.0",
                "k_tangent: 1e8",
                "grasps[0].springs.k_tangent",
                "1e7",
            ),
            (
                "internal_force: 1.0",
                "internal_force: 1e5",
                "grasps[0].internal_force",
                "1e4",
            ),
            ("mass: 0.1", "mass: 1e300", "object.mass", "1e300"),
            ("mass: 0.1", "mass: 1e-7", "object.mass", "1e-6"),
            (
                "contact: (model: HardFinger, mu: 0.8),",
                "contact: (model: HardFinger, mu: 0.8),\n    sim: (gravity: (0.0, 0.0, -1e300)),",
                "sim.gravity",
                "1e3",
            ),
            (
                "springs: PerContact(k_normal: 1000.0, k_tangent: 1000.0)",
                "springs: ComplianceCenter(center_O: (0.0, 0.0, 1e300), k_translation: 300.0, k_rotation: 0.3)",
                "grasps[0].springs.center_O",
                "object sizes",
            ),
            (
                "springs: PerContact(k_normal: 1000.0, k_tangent: 1000.0)",
                "springs: ComplianceCenter(center_O: (0.0, 0.0, 0.02), k_translation: 300.0, k_rotation: 1e4)",
                "grasps[0].springs.k_rotation",
                "N·m/rad",
            ),
            (
                "contact: (model: HardFinger, mu: 0.8),",
                "contact: (model: HardFinger, mu: 0.8),\n    protocols: (stiffness: Some((translation: [2e-5], rotation: [4e-4], ramp_s: 0.05, settle_s: 0.1, average_s: 0.05, reference_O: Some((1e300, 0.0, 0.0))))),",
                "protocols.stiffness.reference_O",
                "object sizes",
            ),
        ];
        for (from, to, field, part) in cases {
            assert_names(&err_of(&with(from, to)), field, &[part]);
        }
        // Soft fingers: the torsional spring is bounded too.
        let soft = with(
            "model: HardFinger, mu: 0.8",
            "model: SoftFinger, mu: 0.8, mu_t: 0.005",
        )
        .replace(
            "k_tangent: 1000.0)",
            "k_tangent: 1000.0, k_torsion: Some(1e4))",
        );
        assert_names(&err_of(&soft), "grasps[0].springs.k_torsion", &["1000]"]);
    }

    /// The (u, v) table in `file::GraspPointFile`'s docs, checked against the face frames the
    /// geometry builds.
    #[test]
    fn documented_face_axes_match_the_geometry() {
        use crate::geometry::primitives;
        let check =
            |p: &crate::geometry::Polyhedron, name: &str, u: Vector3<f64>, v: Vector3<f64>| {
                let f = p
                    .face(p.face_by_name(name).expect(name))
                    .expect(name)
                    .frame();
                let (u, v) = (u.normalize(), v.normalize());
                assert!(
                    (f.u - u).norm() < 1e-12 && (f.v - v).norm() < 1e-12,
                    "{name}: u {:?} v {:?}, documented {u:?} {v:?}",
                    f.u,
                    f.v
                );
            };
        let (x, y, z) = (Vector3::x(), Vector3::y(), Vector3::z());
        let cube = primitives::cuboid(0.04, 0.05, 0.06).expect("box");
        for (name, u, v) in [
            ("+x", y, z),
            ("-x", z, y),
            ("+y", z, x),
            ("-y", x, z),
            ("+z", x, y),
            ("-z", y, x),
        ] {
            check(&cube, name, u, v);
        }
        let tet = primitives::regular_tetrahedron(0.06).expect("tetrahedron");
        let t = |a: f64, b: f64, c: f64| Vector3::new(a, b, c);
        check(&tet, "face0", t(-1., 0., 1.), t(-1., 2., -1.));
        check(&tet, "face1", t(-1., 0., -1.), t(-1., -2., 1.));
        check(&tet, "face2", t(-1., -1., 0.), t(1., -1., -2.));
        check(&tet, "face3", t(0., -1., -1.), t(-2., 1., -1.));
        let n = 7;
        let prism = primitives::regular_prism(n, 0.03, 0.04).expect("prism");
        let vertex = |k: usize| {
            let a = std::f64::consts::TAU * k as f64 / n as f64;
            Vector3::new(a.cos(), a.sin(), 0.0)
        };
        for i in 0..n {
            check(&prism, &format!("side{i}"), vertex(i + 1) - vertex(i), z);
        }
        let u = vertex(1) - vertex(0);
        check(&prism, "top", u, z.cross(&u));
        let u = vertex(n - 2) - vertex(n - 1);
        check(&prism, "bottom", u, (-z).cross(&u));
    }

    #[test]
    fn the_outline_skips_strings_and_comments_and_scopes_list_elements() {
        let src = "(\n  // k: not a key\n  name: \"a: b\", /* c: (d */ grasps: [(x: 1), (x: 2, y: [3, 4])],\n)";
        assert_eq!(locate(src, "name"), Some((3, 3)));
        assert_eq!(locate(src, "c"), None);
        assert_eq!(locate(src, "grasps[1].x"), Some((3, 47)));
        assert_eq!(locate(src, "grasps[1].y[1]"), Some((3, 60)));
        let near = locate_nearest(src, "grasps[0].y").expect("parent");
        assert_eq!(
            (near.line, near.col, near.field.as_str()),
            (3, 38, "grasps[0]")
        );
    }

    #[test]
    fn malformed_ron_is_a_parse_error_with_position() {
        let e = Scenario::from_str("(name: \"x\", object: (", Path::new("bad.ron")).unwrap_err();
        assert!(matches!(e, ScenarioError::Parse { line: 1, .. }), "{e}");
    }
}
