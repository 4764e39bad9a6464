#![allow(non_snake_case)]
//! Scenarios: a RON file (`scenarios/*.ron`) parsed into [`file::ScenarioFile`], then validated
//! into a typed [`Scenario`] (STYLE.md: raw config → checked config).
//!
//! Every error names the file, the line and column, and the field:
//! `scenarios/cube.ron:12:9: contact.mu: must be finite and ≥ 0, got -0.5`.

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
    /// Protocols.
    pub protocols: ProtocolsFile,
    /// Pass criteria.
    pub pass: PassFile,
    /// Outputs.
    pub outputs: OutputsFile,
}

/// Number of fingers of the hand; every grasp names one point per finger.
pub const FINGERS: usize = 3;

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
        let raw: ScenarioFile = ron::from_str(src).map_err(|e| ScenarioError::Parse {
            path: path.into(),
            line: e.span.start.line,
            col: e.span.start.col,
            message: e.code.to_string(),
        })?;
        Validator { src, path }.validate(raw)
    }
}

struct Validator<'a> {
    src: &'a str,
    path: &'a Path,
}

impl Validator<'_> {
    fn err(&self, field: &str, message: impl Into<String>) -> ScenarioError {
        let (line, col) = locate(self.src, field).unwrap_or((0, 0));
        ScenarioError::Invalid {
            path: self.path.into(),
            line,
            col,
            field: field.into(),
            message: message.into(),
        }
    }

    fn positive(&self, field: &str, v: f64) -> Result<f64, ScenarioError> {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(self.err(field, format!("must be finite and > 0, got {v}")))
        }
    }

    fn non_negative(&self, field: &str, v: f64) -> Result<f64, ScenarioError> {
        if v.is_finite() && v >= 0.0 {
            Ok(v)
        } else {
            Err(self.err(field, format!("must be finite and ≥ 0, got {v}")))
        }
    }

    fn finite3(&self, field: &str, v: (f64, f64, f64)) -> Result<Vector3<f64>, ScenarioError> {
        if [v.0, v.1, v.2].iter().all(|x| x.is_finite()) {
            Ok(Vector3::new(v.0, v.1, v.2))
        } else {
            Err(self.err(field, format!("must be finite, got {v:?}")))
        }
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

    /// Loads a mesh shape's vertices (scaled) into a `Points` shape; other shapes pass.
    fn load_mesh(&self, s: ShapeFile) -> Result<ShapeFile, ScenarioError> {
        let ShapeFile::Mesh { path, scale } = s else {
            return Ok(s);
        };
        let field = "object.shape.path";
        if !(scale.is_finite() && scale > 0.0) {
            return Err(self.err(
                "object.shape.scale",
                format!("must be finite and > 0, got {scale}"),
            ));
        }
        let p = PathBuf::from(&path);
        let file = if p.is_absolute() {
            p
        } else {
            let beside = self
                .path
                .parent()
                .map(|d| d.join(&p))
                .filter(|q| q.is_file());
            beside.unwrap_or_else(|| self.resolve_asset(&path))
        };
        if !file.is_file() {
            return Err(self.err(field, format!("no such file {}", file.display())));
        }
        let ext = file
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        let points: Vec<(f64, f64, f64)> = match ext.as_deref() {
            Some("obj") => {
                let (models, _) = tobj::load_obj(&file, &tobj::LoadOptions::default())
                    .map_err(|e| self.err(field, format!("{}: {e}", file.display())))?;
                models
                    .iter()
                    .flat_map(|m| m.mesh.positions.chunks_exact(3))
                    .map(|v| (v[0] * scale, v[1] * scale, v[2] * scale))
                    .collect()
            }
            Some("stl") => {
                let mut r = std::fs::File::open(&file)
                    .map_err(|e| self.err(field, format!("{}: {e}", file.display())))?;
                let mesh = stl_io::read_stl(&mut r).map_err(|e| {
                    self.err(
                        field,
                        format!("{}: not a readable STL: {e}", file.display()),
                    )
                })?;
                mesh.vertices
                    .iter()
                    .map(|v| {
                        (
                            f64::from(v.0[0]) * scale,
                            f64::from(v.0[1]) * scale,
                            f64::from(v.0[2]) * scale,
                        )
                    })
                    .collect()
            }
            _ => {
                return Err(self.err(
                    field,
                    format!(
                        "{}: not a mesh format read here (use .obj or .stl)",
                        file.display()
                    ),
                ));
            }
        };
        if points.len() < 4 {
            return Err(self.err(
                field,
                format!("{}: {} vertices, need ≥ 4", file.display(), points.len()),
            ));
        }
        if let Some((i, _)) = points
            .iter()
            .enumerate()
            .find(|(_, p)| !(p.0.is_finite() && p.1.is_finite() && p.2.is_finite()))
        {
            return Err(self.err(
                field,
                format!("{}: vertex {i} is not finite", file.display()),
            ));
        }
        Ok(ShapeFile::Points { points })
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
        let shape = self.load_mesh(f.object.shape.clone())?;
        self.shape(&shape)?;
        let mass = self.positive("object.mass", f.object.mass)?;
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
        let mut grasps = Vec::new();
        for (i, g) in f.grasps.iter().enumerate() {
            let gp = format!("grasps[{i}]");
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
                    return Err(self.err(&format!("{gp}.points[{j}].uv"), "must be finite"));
                }
                if let Some(a) = p.at_O {
                    self.finite3(&format!("{gp}.points[{j}].at_O"), a)?;
                }
            }
            self.positive(&format!("{gp}.internal_force"), g.internal_force)?;
            self.non_negative(&format!("{gp}.approach_backoff"), g.approach_backoff)?;
            match &g.springs {
                SpringsFile::PerContact {
                    k_normal,
                    k_tangent,
                    k_torsion,
                } => {
                    self.positive(&format!("{gp}.springs.k_normal"), *k_normal)?;
                    match (
                        k_torsion,
                        matches!(contact, ContactModel::SoftFinger { .. }),
                    ) {
                        (Some(k), true) => {
                            self.positive(&format!("{gp}.springs.k_torsion"), *k)?;
                        }
                        (None, true) => {
                            return Err(self.err(
                                &format!("{gp}.springs"),
                                "soft fingers need a torsional stiffness: add k_torsion (N·m/rad)",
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
                    if matches!(contact, ContactModel::Frictionless) {
                        if *k_tangent != 0.0 {
                            return Err(self.err(
                                &format!("{gp}.springs.k_tangent"),
                                "frictionless contacts have no tangential springs: set 0 or omit",
                            ));
                        }
                    } else {
                        self.positive(&format!("{gp}.springs.k_tangent"), *k_tangent)?;
                    }
                }
                SpringsFile::ComplianceCenter {
                    center_O,
                    k_translation,
                    k_rotation,
                } => {
                    self.finite3(&format!("{gp}.springs.center_O"), *center_O)?;
                    self.positive(&format!("{gp}.springs.k_translation"), *k_translation)?;
                    self.positive(&format!("{gp}.springs.k_rotation"), *k_rotation)?;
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
        self.finite3("sim.gravity", s.gravity)?;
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
        if let Some(st) = &f.protocols.stiffness {
            if st.translation.is_empty() || st.rotation.is_empty() {
                return Err(self.err(
                    "protocols.stiffness",
                    "give at least one translation and one rotation amplitude",
                ));
            }
            for (k, a) in st.translation.iter().enumerate() {
                self.positive(&format!("protocols.stiffness.translation[{k}]"), *a)?;
            }
            for (k, a) in st.rotation.iter().enumerate() {
                self.positive(&format!("protocols.stiffness.rotation[{k}]"), *a)?;
            }
            self.positive("protocols.stiffness.ramp_s", st.ramp_s)?;
            self.non_negative("protocols.stiffness.settle_s", st.settle_s)?;
            self.positive("protocols.stiffness.average_s", st.average_s)?;
            if let Some(r) = st.reference_O {
                self.finite3("protocols.stiffness.reference_O", r)?;
            }
        }
        if let Some(st) = &f.protocols.stability {
            self.positive("protocols.stability.translation", st.translation)?;
            self.positive("protocols.stability.rotation", st.rotation)?;
            self.positive("protocols.stability.observe_s", st.observe_s)?;
            if let Some(a) = st.axes.iter().find(|a| **a >= 6) {
                return Err(self.err(
                    "protocols.stability.axes",
                    format!("axis {a} is not in 0..6"),
                ));
            }
            if st.doublings > 10 {
                return Err(self.err(
                    "protocols.stability.doublings",
                    format!("must be at most 10, got {}", st.doublings),
                ));
            }
        }
        if let Some(sl) = &f.protocols.slip {
            let d = self.finite3("protocols.slip.direction_O", sl.direction_O)?;
            if d.norm() == 0.0 {
                return Err(self.err("protocols.slip.direction_O", "must be non-zero"));
            }
            self.positive("protocols.slip.rate_n_per_s", sl.rate_n_per_s)?;
            self.positive("protocols.slip.max_force", sl.max_force)?;
        }
        if let Some(d) = &f.protocols.disturbance {
            let v = self.finite3("protocols.disturbance.direction_O", d.direction_O)?;
            if v.norm() == 0.0 {
                return Err(self.err("protocols.disturbance.direction_O", "must be non-zero"));
            }
            self.non_negative("protocols.disturbance.impulse_n_s", d.impulse_n_s)?;
            self.non_negative("protocols.disturbance.sustained_n", d.sustained_n)?;
            self.positive("protocols.disturbance.observe_s", d.observe_s)?;
            self.non_negative(
                "protocols.disturbance.angular_impulse_n_m_s",
                d.angular_impulse_n_m_s,
            )?;
            self.non_negative("protocols.disturbance.sustained_n_m", d.sustained_n_m)?;
            match d.moment_axis_O {
                Some(a) => {
                    let v = self.finite3("protocols.disturbance.moment_axis_O", a)?;
                    if v.norm() == 0.0 {
                        return Err(
                            self.err("protocols.disturbance.moment_axis_O", "must be non-zero")
                        );
                    }
                }
                None if d.angular_impulse_n_m_s > 0.0 || d.sustained_n_m > 0.0 => {
                    return Err(self.err(
                        "protocols.disturbance.moment_axis_O",
                        "is needed for an angular impulse or a sustained moment",
                    ));
                }
                None => {}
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
            protocols: f.protocols,
            pass: f.pass,
            outputs: f.outputs,
        })
    }

    fn shape(&self, s: &ShapeFile) -> Result<(), ScenarioError> {
        let f = "object.shape";
        match s {
            ShapeFile::Box { size } => {
                self.positive(&format!("{f}.size"), size.0.min(size.1).min(size.2))?;
            }
            ShapeFile::Cube { side } => {
                self.positive(&format!("{f}.side"), *side)?;
            }
            ShapeFile::SquarePeg { side, length } => {
                self.positive(&format!("{f}.side"), *side)?;
                self.positive(&format!("{f}.length"), *length)?;
            }
            ShapeFile::Prism {
                sides,
                circumradius,
                height,
            } => {
                if *sides < 3 {
                    return Err(self.err(
                        &format!("{f}.sides"),
                        format!("need ≥ 3 sides, got {sides}"),
                    ));
                }
                self.positive(&format!("{f}.circumradius"), *circumradius)?;
                self.positive(&format!("{f}.height"), *height)?;
            }
            ShapeFile::Tetrahedron { edge } => {
                self.positive(&format!("{f}.edge"), *edge)?;
            }
            ShapeFile::TriangularPrism { edge, height } => {
                self.positive(&format!("{f}.edge"), *edge)?;
                self.positive(&format!("{f}.height"), *height)?;
            }
            ShapeFile::TriangularRing {
                outer_edge,
                inner_edge,
                height,
            } => {
                self.positive(&format!("{f}.outer_edge"), *outer_edge)?;
                self.positive(&format!("{f}.inner_edge"), *inner_edge)?;
                self.positive(&format!("{f}.height"), *height)?;
                if inner_edge >= outer_edge {
                    return Err(self.err(
                        &format!("{f}.inner_edge"),
                        "the hole must be smaller than the triangle",
                    ));
                }
            }
            ShapeFile::Mesh { .. } => {
                return Err(self.err("object.shape", "a mesh must be loaded before it is checked"));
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
            }
        }
        Ok(())
    }
}

/// Finds the 1-based (line, column) of a dotted field path in RON source, by looking for each
/// `key:` in turn after the previous one (indices `[i]` select the i-th following `(`-group of
/// the list, approximately: they are skipped, so the position is that of the first key after
/// the list key). Returns `None` when the field is not written in the file.
pub fn locate(src: &str, field: &str) -> Option<(usize, usize)> {
    let mut pos = 0usize;
    for seg in field.split('.') {
        let (key, idx) = match seg.find('[') {
            Some(b) => (&seg[..b], seg[b + 1..seg.len() - 1].parse::<usize>().ok()),
            None => (seg, None),
        };
        let mut found = None;
        let mut from = pos;
        while let Some(off) = src[from..].find(key) {
            let at = from + off;
            let before_ok = at == 0
                || !src[..at]
                    .chars()
                    .next_back()
                    .is_some_and(|c| c.is_ascii_alphanumeric() || c == '_');
            let rest = src[at + key.len()..].trim_start();
            if before_ok && rest.starts_with(':') {
                found = Some(at);
                break;
            }
            from = at + key.len();
        }
        pos = found?;
        if let Some(i) = idx {
            // Skip to the i-th top-level element of the list that follows.
            let open = pos + src[pos..].find('[')?;
            let mut depth = 0i32;
            let mut count = 0usize;
            let mut elem_start = open + 1;
            for (k, ch) in src[open..].char_indices() {
                match ch {
                    '[' | '(' | '{' => {
                        depth += 1;
                        if depth == 2 && count == i && ch == '(' {
                            elem_start = open + k;
                            break;
                        }
                    }
                    ']' | ')' | '}' => depth -= 1,
                    ',' if depth == 1 => {
                        count += 1;
                        elem_start = open + k + 1;
                    }
                    _ => {}
                }
                if depth == 0 {
                    break;
                }
            }
            pos = elem_start;
        }
    }
    let line = src[..pos].matches('\n').count() + 1;
    let col = src[..pos]
        .rsplit('\n')
        .next()
        .map_or(0, |l| l.chars().count())
        + 1;
    Some((line, col))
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

    #[test]
    fn malformed_ron_is_a_parse_error_with_position() {
        let e = Scenario::from_str("(name: \"x\", object: (", Path::new("bad.ron")).unwrap_err();
        assert!(matches!(e, ScenarioError::Parse { line: 1, .. }), "{e}");
    }
}
