//! MCAP sink: JSON messages with JSON-schema channels, Foxglove's well-known schemas for the
//! 3D scene and plain `graspbench.*` schemas for the plot channels. zstd chunks, one chunk
//! closed at every phase boundary; log time = publish time = simulation time in ns.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use mcap::records::MessageHeader;
use mcap::{Compression, WriteOptions, Writer};
use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};
use serde::Serialize;
use serde::ser::{SerializeMap, SerializeSeq, Serializer};
use serde_json::json;

use super::draw::{self, Ellipsoid};
use super::{
    FixtureMesh, InsertionFrame, Layout, PhaseKind, Primitive, RecordConfig, RecordError, Scene,
    Stamp, StepFrame,
};

/// Root frame of every transform.
pub(crate) const WORLD_FRAME: &str = "world";
/// Frame of the object (child of `world` on `/tf`).
pub(crate) const OBJECT_FRAME: &str = "object";

const FRAME_TRANSFORM: &str =
    include_str!("../../tests/recordings/schemas/foxglove.FrameTransform.json");
const POSE_IN_FRAME: &str =
    include_str!("../../tests/recordings/schemas/foxglove.PoseInFrame.json");
const SCENE_UPDATE: &str = include_str!("../../tests/recordings/schemas/foxglove.SceneUpdate.json");
const LOG: &str = include_str!("../../tests/recordings/schemas/foxglove.Log.json");

fn mcap_err(op: &'static str) -> impl FnOnce(mcap::McapError) -> RecordError {
    move |source| RecordError::Mcap { op, source }
}

// ---- Foxglove message types (field names and nesting as in @foxglove/schemas 2.1.0) -------

#[derive(Serialize, Clone, Copy)]
struct Time {
    sec: u32,
    nsec: u32,
}

impl Time {
    const ZERO: Self = Self { sec: 0, nsec: 0 };

    fn from_ns(ns: u64) -> Self {
        // `check_stamp` bounds sim_time below 1.8e10 s, so `sec` fits in u32.
        Self {
            sec: (ns / 1_000_000_000) as u32,
            nsec: (ns % 1_000_000_000) as u32,
        }
    }
}

/// Simulation time in integer nanoseconds (the MCAP log time).
fn stamp_ns(at: Stamp) -> u64 {
    (at.sim_time * 1e9).round() as u64
}

#[derive(Serialize, Clone, Copy)]
struct V3 {
    x: f64,
    y: f64,
    z: f64,
}

impl From<&Vector3<f64>> for V3 {
    fn from(v: &Vector3<f64>) -> Self {
        Self {
            x: v.x,
            y: v.y,
            z: v.z,
        }
    }
}

impl From<&Point3<f64>> for V3 {
    fn from(p: &Point3<f64>) -> Self {
        (&p.coords).into()
    }
}

#[derive(Serialize, Clone, Copy)]
struct Quat {
    x: f64,
    y: f64,
    z: f64,
    w: f64,
}

impl From<&UnitQuaternion<f64>> for Quat {
    fn from(q: &UnitQuaternion<f64>) -> Self {
        let c = q.coords;
        Self {
            x: c.x,
            y: c.y,
            z: c.z,
            w: c.w,
        }
    }
}

#[derive(Serialize, Clone, Copy)]
struct Pose {
    position: V3,
    orientation: Quat,
}

impl Pose {
    const IDENTITY: Self = Self {
        position: V3 {
            x: 0.0,
            y: 0.0,
            z: 0.0,
        },
        orientation: Quat {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        },
    };
}

impl From<&Isometry3<f64>> for Pose {
    fn from(x: &Isometry3<f64>) -> Self {
        Self {
            position: (&x.translation.vector).into(),
            orientation: (&x.rotation).into(),
        }
    }
}

#[derive(Serialize, Clone, Copy)]
struct Color {
    r: f64,
    g: f64,
    b: f64,
    a: f64,
}

impl Color {
    fn rgba([r, g, b, a]: [u8; 4]) -> Self {
        let f = |c: u8| f64::from(c) / 255.0;
        Self {
            r: f(r),
            g: f(g),
            b: f(b),
            a: f(a),
        }
    }
}

#[derive(Serialize)]
struct FrameTransform<'a> {
    timestamp: Time,
    parent_frame_id: &'a str,
    child_frame_id: &'a str,
    translation: V3,
    rotation: Quat,
}

#[derive(Serialize)]
struct PoseInFrame<'a> {
    timestamp: Time,
    frame_id: &'a str,
    pose: Pose,
}

#[derive(Serialize)]
struct Log<'a> {
    timestamp: Time,
    level: u8,
    message: &'a str,
    name: &'a str,
    file: &'a str,
    line: u32,
}

#[derive(Serialize)]
struct SceneUpdate {
    deletions: Vec<Deletion>,
    entities: Vec<SceneEntity>,
}

/// `foxglove.SceneEntityDeletion`: type 0 removes the entity with `id`.
#[derive(Serialize)]
struct Deletion {
    timestamp: Time,
    #[serde(rename = "type")]
    kind: u8,
    id: String,
}

/// An always-empty JSON array (the Foxglove schemas require every array field).
#[derive(Clone, Copy, Default)]
struct Empty;

impl Serialize for Empty {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_seq(Some(0))?.end()
    }
}

#[derive(Serialize)]
struct SceneEntity {
    timestamp: Time,
    frame_id: String,
    id: String,
    lifetime: Time,
    frame_locked: bool,
    metadata: Vec<KeyValue>,
    arrows: Vec<Arrow>,
    cubes: Vec<Cube>,
    spheres: Vec<Sphere>,
    cylinders: Vec<Cylinder>,
    lines: Vec<Line>,
    triangles: Vec<Triangles>,
    texts: Vec<Text>,
    models: Empty,
}

impl SceneEntity {
    fn new(timestamp: Time, frame_id: &str, id: String) -> Self {
        Self {
            timestamp,
            frame_id: frame_id.into(),
            id,
            lifetime: Time::ZERO,
            frame_locked: true,
            metadata: Vec::new(),
            arrows: Vec::new(),
            cubes: Vec::new(),
            spheres: Vec::new(),
            cylinders: Vec::new(),
            lines: Vec::new(),
            triangles: Vec::new(),
            texts: Vec::new(),
            models: Empty,
        }
    }
}

#[derive(Serialize)]
struct KeyValue {
    key: String,
    value: String,
}

#[derive(Serialize)]
struct Arrow {
    pose: Pose,
    shaft_length: f64,
    shaft_diameter: f64,
    head_length: f64,
    head_diameter: f64,
    color: Color,
}

#[derive(Serialize)]
struct Cube {
    pose: Pose,
    size: V3,
    color: Color,
}

#[derive(Serialize)]
struct Sphere {
    pose: Pose,
    size: V3,
    color: Color,
}

#[derive(Serialize)]
struct Cylinder {
    pose: Pose,
    size: V3,
    bottom_scale: f64,
    top_scale: f64,
    color: Color,
}

#[derive(Serialize)]
struct Line {
    #[serde(rename = "type")]
    kind: u8,
    pose: Pose,
    thickness: f64,
    scale_invariant: bool,
    points: Vec<V3>,
    color: Color,
    colors: Empty,
    indices: Empty,
}

/// `foxglove.LineType`.
const LINE_LOOP: u8 = 1;
const LINE_LIST: u8 = 2;

impl Line {
    fn new(kind: u8, points: Vec<V3>, thickness: f64, color: Color) -> Self {
        Self {
            kind,
            pose: Pose::IDENTITY,
            thickness,
            scale_invariant: false,
            points,
            color,
            colors: Empty,
            indices: Empty,
        }
    }
}

#[derive(Serialize)]
struct Triangles {
    pose: Pose,
    points: Vec<V3>,
    color: Color,
    colors: Empty,
    indices: Vec<u32>,
}

#[derive(Serialize)]
struct Text {
    pose: Pose,
    billboard: bool,
    font_size: f64,
    scale_invariant: bool,
    color: Color,
    text: String,
}

impl Text {
    fn at(p: &Point3<f64>, text: String) -> Self {
        Self {
            pose: Pose {
                position: p.into(),
                ..Pose::IDENTITY
            },
            billboard: true,
            font_size: 12.0,
            scale_invariant: true,
            color: Color::rgba([255, 255, 255, 255]),
            text,
        }
    }
}

// ---- graspbench plot messages ---------------------------------------------------------------

/// `{name: value, …}` in the scene's declared order.
struct NamedValues<'a> {
    names: &'a [String],
    values: &'a [f64],
}

impl Serialize for NamedValues<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(Some(self.names.len()))?;
        for (n, v) in self.names.iter().zip(self.values) {
            m.serialize_entry(n, v)?;
        }
        m.end()
    }
}

#[derive(Serialize)]
struct Sampled<'a, T> {
    timestamp: Time,
    step: u64,
    sim_time: f64,
    #[serde(flatten)]
    body: &'a T,
}

impl<'a, T> Sampled<'a, T> {
    fn new(timestamp: Time, at: Stamp, body: &'a T) -> Self {
        Self {
            timestamp,
            step: at.step,
            sim_time: at.sim_time,
            body,
        }
    }
}

#[derive(Serialize)]
struct WrenchMsg {
    force: V3,
    moment: V3,
}

#[derive(Serialize)]
struct JointsMsg<'a> {
    angle: NamedValues<'a>,
}

#[derive(Serialize)]
struct TendonsMsg<'a> {
    tension: NamedValues<'a>,
}

#[derive(Serialize)]
struct ContactMsg<'a> {
    finger: &'a str,
    point: V3,
    normal: V3,
    force: V3,
    normal_force: f64,
    tangential_force: f64,
    mu: f64,
    slip: f64,
    friction_use: Option<f64>,
}

#[derive(Serialize)]
struct ContactsMsg<'a> {
    contacts: Vec<ContactMsg<'a>>,
}

#[derive(Serialize)]
struct ScalarMsg {
    value: f64,
}

#[derive(Serialize)]
struct PhaseMsg<'a> {
    index: usize,
    name: &'a str,
    kind: &'a str,
}

#[derive(Serialize)]
struct EigenMsg<'a> {
    label: &'a str,
    predicted: &'a [f64],
    measured: &'a [f64],
    rel_err: Vec<Option<f64>>,
}

#[derive(Serialize)]
struct InsertionMsg<'a> {
    trial: &'a str,
    depth: f64,
    insertion_force: f64,
    lateral_force: f64,
    moment: f64,
    tilt: f64,
    slip: Option<f64>,
}

#[derive(Serialize)]
struct ReportMsg<'a> {
    timestamp: Time,
    markdown: &'a str,
    report: &'a serde_json::Value,
}

fn time_schema() -> serde_json::Value {
    json!({"type": "object", "required": ["sec", "nsec"], "properties": {
        "sec": {"type": "integer", "minimum": 0},
        "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999}}})
}

fn vec3_schema() -> serde_json::Value {
    json!({"type": "object", "required": ["x", "y", "z"], "properties": {
        "x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}}})
}

/// JSON schema of a plot channel: timestamp, step, sim_time plus `props` (all required).
fn sampled_schema(title: &str, props: serde_json::Value) -> serde_json::Value {
    let mut properties = serde_json::Map::new();
    properties.insert("timestamp".into(), time_schema());
    properties.insert("step".into(), json!({"type": "integer", "minimum": 0}));
    properties.insert("sim_time".into(), json!({"type": "number", "minimum": 0}));
    let mut required: Vec<String> = vec!["timestamp".into(), "step".into(), "sim_time".into()];
    if let serde_json::Value::Object(p) = props {
        for (k, v) in p {
            required.push(k.clone());
            properties.insert(k, v);
        }
    }
    json!({"title": title, "type": "object", "properties": properties, "required": required,
           "additionalProperties": false})
}

fn named_numbers_schema() -> serde_json::Value {
    json!({"type": "object", "additionalProperties": {"type": "number"}})
}

// ---- the sink ---------------------------------------------------------------------------

#[derive(Clone, Copy)]
struct Chan(u16);

struct Channels {
    tf: Chan,
    object_pose: Chan,
    scene_static: Chan,
    scene_contacts: Chan,
    scene_stiffness: Chan,
    log: Chan,
    phase: Chan,
    wrench: Chan,
    joints: Chan,
    tendons: Chan,
    contacts: Chan,
    eigenvalues: Chan,
    report: Chan,
    scalar_schema: u16,
}

/// Palette for fingers (and regions, cones, springs by index); fixed so files are reproducible.
const PALETTE: [[u8; 4]; 6] = [
    [230, 85, 60, 255],
    [60, 160, 230, 255],
    [90, 200, 90, 255],
    [230, 190, 50, 255],
    [180, 100, 220, 255],
    [60, 200, 190, 255],
];

/// Fixtures (the hole block) in both sinks: a dull blue-grey, translucent to show the peg.
pub(crate) const FIXTURE_COLOR: [u8; 4] = [120, 130, 150, 140];

pub(crate) fn palette(i: usize) -> [u8; 4] {
    PALETTE[i % PALETTE.len()]
}

pub(crate) struct McapSink {
    writer: Writer<BufWriter<File>>,
    path: PathBuf,
    counts_path: PathBuf,
    ch: Channels,
    scalar_channels: BTreeMap<String, Chan>,
    /// `/scene/fixtures` and `/insertion`, added on first use (a run without fixtures or
    /// insertion trials has neither).
    fixture_channel: Option<Chan>,
    insertion_channel: Option<Chan>,
    /// The scene's fixtures.
    fixtures: Vec<FixtureMesh>,
    /// Next sequence number and message count, per channel id.
    seq: BTreeMap<u16, u32>,
    topics: BTreeMap<u16, String>,
    phases: Vec<String>,
    buf: Vec<u8>,
    /// Latest log time written, ns.
    max_time: u64,
    force_scale: f64,
    /// Radius of the fingertip spheres, m (0: none drawn).
    fingertip_radius: f64,
    contact_diameter: f64,
}

/// Registers the schemas and channels of every fixed topic (in this order, which fixes their
/// ids), with the topic name of each channel id.
fn add_channels(
    writer: &mut Writer<BufWriter<File>>,
) -> Result<(Channels, BTreeMap<u16, String>), RecordError> {
    let mut topics = BTreeMap::new();
    let mut add = |w: &mut Writer<_>, schema: u16, topic: &str| -> Result<Chan, RecordError> {
        let id = w
            .add_channel(schema, topic, "json", &BTreeMap::new())
            .map_err(mcap_err("add_channel"))?;
        topics.insert(id, topic.to_owned());
        Ok(Chan(id))
    };
    let schema = |w: &mut Writer<_>, name: &str, data: &[u8]| {
        w.add_schema(name, "jsonschema", data)
            .map_err(mcap_err("add_schema"))
    };
    let to_bytes = |v: serde_json::Value| v.to_string().into_bytes();

    let s_tf = schema(
        writer,
        "foxglove.FrameTransform",
        FRAME_TRANSFORM.as_bytes(),
    )?;
    let s_pose = schema(writer, "foxglove.PoseInFrame", POSE_IN_FRAME.as_bytes())?;
    let s_scene = schema(writer, "foxglove.SceneUpdate", SCENE_UPDATE.as_bytes())?;
    let s_log = schema(writer, "foxglove.Log", LOG.as_bytes())?;
    let s_phase = schema(
        writer,
        "graspbench.Phase",
        &to_bytes(sampled_schema(
            "graspbench.Phase",
            json!({"index": {"type": "integer", "minimum": 0}, "name": {"type": "string"},
                   "kind": {"enum": ["setup", "protocol"]}}),
        )),
    )?;
    let s_wrench = schema(
        writer,
        "graspbench.Wrench",
        &to_bytes(sampled_schema(
            "graspbench.Wrench",
            json!({"force": vec3_schema(), "moment": vec3_schema()}),
        )),
    )?;
    let s_joints = schema(
        writer,
        "graspbench.JointAngles",
        &to_bytes(sampled_schema(
            "graspbench.JointAngles",
            json!({"angle": named_numbers_schema()}),
        )),
    )?;
    let s_tendons = schema(
        writer,
        "graspbench.TendonTensions",
        &to_bytes(sampled_schema(
            "graspbench.TendonTensions",
            json!({"tension": named_numbers_schema()}),
        )),
    )?;
    let contact = json!({"type": "object", "additionalProperties": false,
        "required": ["finger", "point", "normal", "force", "normal_force", "tangential_force",
                     "mu", "slip", "friction_use"],
        "properties": {"finger": {"type": "string"}, "point": vec3_schema(),
            "normal": vec3_schema(), "force": vec3_schema(),
            "normal_force": {"type": "number"}, "tangential_force": {"type": "number", "minimum": 0},
            "mu": {"type": "number", "minimum": 0}, "slip": {"type": "number"},
            "friction_use": {"type": ["number", "null"], "minimum": 0}}});
    let s_contacts = schema(
        writer,
        "graspbench.Contacts",
        &to_bytes(sampled_schema(
            "graspbench.Contacts",
            json!({"contacts": {"type": "array", "items": contact}}),
        )),
    )?;
    let numbers = json!({"type": "array", "items": {"type": "number"}});
    let s_eigen = schema(
        writer,
        "graspbench.Eigenvalues",
        &to_bytes(sampled_schema(
            "graspbench.Eigenvalues",
            json!({"label": {"type": "string"}, "predicted": numbers, "measured": numbers,
                   "rel_err": {"type": "array", "items": {"type": ["number", "null"]}}}),
        )),
    )?;
    let s_scalar = schema(
        writer,
        "graspbench.Scalar",
        &to_bytes(sampled_schema(
            "graspbench.Scalar",
            json!({"value": {"type": "number"}}),
        )),
    )?;
    let s_report = schema(
        writer,
        "graspbench.Report",
        &to_bytes(json!({"title": "graspbench.Report", "type": "object",
            "required": ["timestamp", "markdown", "report"], "additionalProperties": false,
            "properties": {"timestamp": time_schema(), "markdown": {"type": "string"},
                           "report": {}}})),
    )?;

    let ch = Channels {
        tf: add(writer, s_tf, "/tf")?,
        object_pose: add(writer, s_pose, "/object/pose")?,
        scene_static: add(writer, s_scene, "/scene/static")?,
        scene_contacts: add(writer, s_scene, "/scene/contacts")?,
        scene_stiffness: add(writer, s_scene, "/scene/stiffness")?,
        log: add(writer, s_log, "/log")?,
        phase: add(writer, s_phase, "/phase")?,
        wrench: add(writer, s_wrench, "/wrench")?,
        joints: add(writer, s_joints, "/joints")?,
        tendons: add(writer, s_tendons, "/tendons")?,
        contacts: add(writer, s_contacts, "/contacts")?,
        eigenvalues: add(writer, s_eigen, "/eigenvalues")?,
        report: add(writer, s_report, "/report")?,
        scalar_schema: s_scalar,
    };
    Ok((ch, topics))
}

impl McapSink {
    pub(crate) fn create(
        path: &Path,
        counts_path: &Path,
        config: &RecordConfig,
        scene: &Scene,
    ) -> Result<Self, RecordError> {
        let file = File::create(path).map_err(|source| RecordError::Io {
            path: path.into(),
            source,
        })?;
        let mut writer = WriteOptions::new()
            .compression(Some(Compression::Zstd))
            // Compress in the caller's thread: no worker pool to spin up on a small machine,
            // and the bytes cannot depend on the machine's core count.
            .compression_threads(0)
            .profile("")
            .create(BufWriter::new(file))
            .map_err(mcap_err("create"))?;
        let (ch, topics) = add_channels(&mut writer)?;
        let seq = topics.keys().map(|&k| (k, 0)).collect();
        let mut sink = Self {
            writer,
            path: path.into(),
            counts_path: counts_path.into(),
            ch,
            scalar_channels: BTreeMap::new(),
            fixture_channel: None,
            insertion_channel: None,
            fixtures: scene.fixtures.clone(),
            seq,
            topics,
            phases: Vec::new(),
            buf: Vec::with_capacity(4096),
            max_time: 0,
            force_scale: config.force_scale,
            fingertip_radius: scene.fingertip_radius,
            contact_diameter: contact_marker_diameter(scene),
        };
        let update = static_scene(scene);
        let chan = sink.ch.scene_static;
        sink.write(chan, 0, &update)?;
        Ok(sink)
    }

    fn write(&mut self, ch: Chan, log_time: u64, msg: &impl Serialize) -> Result<(), RecordError> {
        self.buf.clear();
        serde_json::to_writer(&mut self.buf, msg)
            .map_err(|source| RecordError::Encode { source })?;
        let seq = self.seq.entry(ch.0).or_insert(0);
        let header = MessageHeader {
            channel_id: ch.0,
            sequence: *seq,
            log_time,
            publish_time: log_time,
        };
        *seq += 1;
        self.max_time = self.max_time.max(log_time);
        self.writer
            .write_to_known_channel(&header, &self.buf)
            .map_err(mcap_err("write"))
    }

    pub(crate) fn phase(
        &mut self,
        at: Stamp,
        name: &str,
        kind: PhaseKind,
    ) -> Result<(), RecordError> {
        // Close the chunk of the previous phase first: it is then complete on disk.
        self.writer.flush().map_err(mcap_err("flush"))?;
        let t = stamp_ns(at);
        let index = self.phases.len();
        self.phases.push(name.to_owned());
        let msg = Sampled {
            timestamp: Time::from_ns(t),
            step: at.step,
            sim_time: at.sim_time,
            body: &PhaseMsg {
                index,
                name,
                kind: kind.as_str(),
            },
        };
        self.write(self.ch.phase, t, &msg)?;
        let text = format!(
            "phase {index} `{name}` ({}) from step {}",
            kind.as_str(),
            at.step
        );
        let log = Log {
            timestamp: Time::from_ns(t),
            level: 2,
            message: &text,
            name: "graspbench",
            file: "",
            line: 0,
        };
        self.write(self.ch.log, t, &log)
    }

    pub(crate) fn step(&mut self, layout: &Layout, f: &StepFrame<'_>) -> Result<(), RecordError> {
        let t = stamp_ns(f.stamp);
        let ts = Time::from_ns(t);
        self.write_tf(ts, t, OBJECT_FRAME, &f.X_WO)?;
        for (name, x) in layout.links.iter().zip(f.X_WL) {
            self.write_tf(ts, t, name, x)?;
        }
        let pose = PoseInFrame {
            timestamp: ts,
            frame_id: WORLD_FRAME,
            pose: (&f.X_WO).into(),
        };
        self.write(self.ch.object_pose, t, &pose)?;

        // Contacts, force arrows and springs, in W.
        let mut contacts = SceneEntity::new(ts, WORLD_FRAME, "contacts".into());
        contacts.frame_locked = false;
        let mut msgs = Vec::with_capacity(f.contacts.len());
        for c in f.contacts {
            let color = Color::rgba(palette(c.finger));
            contacts.spheres.push(Sphere {
                pose: Pose {
                    position: (&c.p_WC).into(),
                    ..Pose::IDENTITY
                },
                size: V3 {
                    x: self.contact_diameter,
                    y: self.contact_diameter,
                    z: self.contact_diameter,
                },
                color,
            });
            let (origin, v) = force_arrow(&c.p_WC, &c.f_W, self.force_scale, self.fingertip_radius);
            let len = v.norm();
            if len > 0.0 {
                contacts.arrows.push(Arrow {
                    pose: Pose {
                        position: (&origin).into(),
                        orientation: (&draw::rotation_x_to(&v)).into(),
                    },
                    shaft_length: 0.8 * len,
                    shaft_diameter: 0.25 * self.contact_diameter,
                    head_length: 0.2 * len,
                    head_diameter: 0.6 * self.contact_diameter,
                    color,
                });
            }
            msgs.push(ContactMsg {
                finger: &layout.fingers[c.finger],
                point: (&c.p_WC).into(),
                normal: (&c.n_W.into_inner()).into(),
                force: (&c.f_W).into(),
                normal_force: c.normal_force(),
                tangential_force: c.tangential_force(),
                mu: c.mu,
                slip: c.slip,
                friction_use: c.friction_use(),
            });
        }
        let mut springs = SceneEntity::new(ts, WORLD_FRAME, "springs".into());
        springs.frame_locked = false;
        if !f.springs.is_empty() {
            let pts = f
                .springs
                .iter()
                .flat_map(|s| {
                    [
                        (&s.tip_W).into(),
                        (&(s.tip_W + s.direction_W.into_inner() * s.length)).into(),
                    ]
                })
                .collect();
            springs.lines.push(Line::new(
                LINE_LIST,
                pts,
                0.3 * self.contact_diameter,
                Color::rgba([240, 240, 240, 255]),
            ));
        }
        let update = SceneUpdate {
            deletions: Vec::new(),
            entities: vec![contacts, springs],
        };
        self.write(self.ch.scene_contacts, t, &update)?;
        self.write(
            self.ch.contacts,
            t,
            &Sampled::new(ts, f.stamp, &ContactsMsg { contacts: msgs }),
        )?;

        if !layout.joints.is_empty() {
            let m = JointsMsg {
                angle: NamedValues {
                    names: &layout.joints,
                    values: f.joint_angles,
                },
            };
            self.write(self.ch.joints, t, &Sampled::new(ts, f.stamp, &m))?;
        }
        if !layout.tendons.is_empty() {
            let m = TendonsMsg {
                tension: NamedValues {
                    names: &layout.tendons,
                    values: f.tendon_tensions,
                },
            };
            self.write(self.ch.tendons, t, &Sampled::new(ts, f.stamp, &m))?;
        }
        if let Some(w) = &f.restoring {
            let m = WrenchMsg {
                force: (&w.force).into(),
                moment: (&w.moment).into(),
            };
            self.write(self.ch.wrench, t, &Sampled::new(ts, f.stamp, &m))?;
        }
        Ok(())
    }

    fn write_tf(
        &mut self,
        ts: Time,
        t: u64,
        child: &str,
        x: &Isometry3<f64>,
    ) -> Result<(), RecordError> {
        let msg = FrameTransform {
            timestamp: ts,
            parent_frame_id: WORLD_FRAME,
            child_frame_id: child,
            translation: (&x.translation.vector).into(),
            rotation: (&x.rotation).into(),
        };
        self.write(self.ch.tf, t, &msg)
    }

    pub(crate) fn scalar(&mut self, at: Stamp, name: &str, value: f64) -> Result<(), RecordError> {
        let ch = match self.scalar_channels.get(name) {
            Some(&c) => c,
            None => {
                let topic = format!("/scalar/{name}");
                let id = self
                    .writer
                    .add_channel(self.ch.scalar_schema, &topic, "json", &BTreeMap::new())
                    .map_err(mcap_err("add_channel"))?;
                self.topics.insert(id, topic);
                self.scalar_channels.insert(name.to_owned(), Chan(id));
                Chan(id)
            }
        };
        let t = stamp_ns(at);
        let msg = Sampled {
            timestamp: Time::from_ns(t),
            step: at.step,
            sim_time: at.sim_time,
            body: &ScalarMsg { value },
        };
        self.write(ch, t, &msg)
    }

    pub(crate) fn eigenvalues(
        &mut self,
        at: Stamp,
        label: &str,
        predicted: &[f64],
        measured: &[f64],
    ) -> Result<(), RecordError> {
        let t = stamp_ns(at);
        let msg = Sampled {
            timestamp: Time::from_ns(t),
            step: at.step,
            sim_time: at.sim_time,
            body: &EigenMsg {
                label,
                predicted,
                measured,
                rel_err: predicted
                    .iter()
                    .zip(measured)
                    .map(|(p, m)| rel_err(*p, *m))
                    .collect(),
            },
        };
        self.write(self.ch.eigenvalues, t, &msg)
    }

    pub(crate) fn ellipsoid(
        &mut self,
        at: Stamp,
        label: &str,
        e: &Ellipsoid,
    ) -> Result<(), RecordError> {
        let t = stamp_ns(at);
        let ts = Time::from_ns(t);
        let mut ent = SceneEntity::new(ts, OBJECT_FRAME, format!("stiffness/{label}"));
        ent.spheres.push(Sphere {
            pose: Pose {
                position: (&e.center_O).into(),
                orientation: (&e.rotation).into(),
            },
            size: (&(e.half_sizes * 2.0)).into(),
            color: Color::rgba(ellipsoid_color(e)),
        });
        ent.metadata = e
            .eigenvalues
            .iter()
            .enumerate()
            .map(|(i, l)| KeyValue {
                key: format!("lambda_t{i}_N_per_m"),
                value: format!("{l}"),
            })
            .collect();
        ent.texts.push(Text::at(&e.center_O, label.to_owned()));
        let update = SceneUpdate {
            deletions: Vec::new(),
            entities: vec![ent],
        };
        self.write(self.ch.scene_stiffness, t, &update)
    }

    pub(crate) fn report(
        &mut self,
        markdown: &str,
        report: &serde_json::Value,
    ) -> Result<(), RecordError> {
        // The report is stamped with the last time seen, so it sits at the end of the run.
        let t = self.last_time();
        let msg = ReportMsg {
            timestamp: Time::from_ns(t),
            markdown,
            report,
        };
        self.write(self.ch.report, t, &msg)
    }

    /// A channel added after the fixed ones, with its own schema when it has one.
    fn lazy_channel(&mut self, topic: &str, schema: (&str, Vec<u8>)) -> Result<Chan, RecordError> {
        let id = self
            .writer
            .add_schema(schema.0, "jsonschema", &schema.1)
            .map_err(mcap_err("add_schema"))?;
        let ch = self
            .writer
            .add_channel(id, topic, "json", &BTreeMap::new())
            .map_err(mcap_err("add_channel"))?;
        self.topics.insert(ch, topic.to_owned());
        Ok(Chan(ch))
    }

    /// Fixture `index` shown at `X_WX` (its frame on `/tf`; when it was hidden, its mesh on
    /// `/scene/fixtures`) or hidden (`None`: its entity deleted).
    #[allow(non_snake_case)]
    pub(crate) fn fixture_pose(
        &mut self,
        at: Stamp,
        index: usize,
        X_WX: Option<&Isometry3<f64>>,
        was_shown: bool,
    ) -> Result<(), RecordError> {
        let t = stamp_ns(at);
        let ts = Time::from_ns(t);
        let ch = match self.fixture_channel {
            Some(c) => c,
            None => {
                let c = self.lazy_channel(
                    "/scene/fixtures",
                    ("foxglove.SceneUpdate", SCENE_UPDATE.as_bytes().to_vec()),
                )?;
                self.fixture_channel = Some(c);
                c
            }
        };
        match X_WX {
            Some(x) => {
                let name = self.fixtures[index].name.clone();
                self.write_tf(ts, t, &name, x)?;
                if !was_shown {
                    let mesh = &self.fixtures[index];
                    let mut e = SceneEntity::new(ts, &name, name.clone());
                    e.triangles.push(Triangles {
                        pose: Pose::IDENTITY,
                        points: mesh.vertices_X.iter().map(V3::from).collect(),
                        color: Color::rgba(FIXTURE_COLOR),
                        colors: Empty,
                        indices: mesh.triangles.iter().flatten().copied().collect(),
                    });
                    let update = SceneUpdate {
                        deletions: Vec::new(),
                        entities: vec![e],
                    };
                    self.write(ch, t, &update)?;
                }
                Ok(())
            }
            None => {
                let update = SceneUpdate {
                    deletions: vec![Deletion {
                        timestamp: ts,
                        kind: 0,
                        id: self.fixtures[index].name.clone(),
                    }],
                    entities: Vec::new(),
                };
                self.write(ch, t, &update)
            }
        }
    }

    /// One insertion sample on `/insertion` (`graspbench.Insertion`).
    pub(crate) fn insertion(
        &mut self,
        at: Stamp,
        f: &InsertionFrame<'_>,
    ) -> Result<(), RecordError> {
        let ch = match self.insertion_channel {
            Some(c) => c,
            None => {
                let number = json!({"type": "number"});
                let schema = sampled_schema(
                    "graspbench.Insertion",
                    json!({"trial": {"type": "string"}, "depth": number,
                           "insertion_force": number, "lateral_force": number,
                           "moment": number, "tilt": number,
                           "slip": {"type": ["number", "null"]}}),
                );
                let c = self.lazy_channel(
                    "/insertion",
                    ("graspbench.Insertion", schema.to_string().into_bytes()),
                )?;
                self.insertion_channel = Some(c);
                c
            }
        };
        let t = stamp_ns(at);
        let msg = InsertionMsg {
            trial: f.trial,
            depth: f.depth,
            insertion_force: f.insertion_force,
            lateral_force: f.lateral_force,
            moment: f.moment,
            tilt: f.tilt,
            slip: f.slip,
        };
        self.write(ch, t, &Sampled::new(Time::from_ns(t), at, &msg))
    }

    fn last_time(&self) -> u64 {
        self.max_time
    }

    pub(crate) fn finish(mut self) -> Result<(), RecordError> {
        self.writer.finish().map_err(mcap_err("finish"))?;
        let channels: BTreeMap<&str, u32> = self
            .topics
            .iter()
            .map(|(id, topic)| (topic.as_str(), self.seq.get(id).copied().unwrap_or(0)))
            .collect();
        let total: u64 = channels.values().map(|&n| u64::from(n)).sum();
        let file_name = self
            .path
            .file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let counts = json!({
            "mcap": file_name,
            "message_count": total,
            "channels": channels,
            "phases": self.phases,
        });
        let text = serde_json::to_string_pretty(&counts)
            .map_err(|source| RecordError::Encode { source })?
            + "\n";
        std::fs::write(&self.counts_path, text).map_err(|source| RecordError::Io {
            path: self.counts_path.clone(),
            source,
        })
    }
}

pub(crate) fn rel_err(p: f64, m: f64) -> Option<f64> {
    if p != 0.0 {
        Some((m - p).abs() / p.abs())
    } else if m == 0.0 {
        Some(0.0)
    } else {
        None
    }
}

pub(crate) fn ellipsoid_color(e: &Ellipsoid) -> [u8; 4] {
    if e.unstable() {
        [230, 40, 40, 110]
    } else {
        [250, 200, 60, 90]
    }
}

/// Diameter of a contact marker: 60% of the fingertip, or 2% of the object if there is none.
/// Where a contact force is drawn: `(origin, vector)` in W of the arrow for the force `f_W` (N)
/// the finger exerts at `p_WC`, `scale` m/N long. The arrow lies on the force's line of action
/// and ends a fingertip diameter behind the contact, at the back of the tip sphere, which would
/// otherwise hide most of it: the finger pushing on the object through its tip.
#[allow(non_snake_case)]
pub(crate) fn force_arrow(
    p_WC: &Point3<f64>,
    f_W: &Vector3<f64>,
    scale: f64,
    fingertip_radius: f64,
) -> (Point3<f64>, Vector3<f64>) {
    let v = f_W * scale;
    let back = f_W
        .try_normalize(0.0)
        .map_or(Vector3::zeros(), |u| u * (2.0 * fingertip_radius));
    (p_WC - back - v, v)
}

pub(crate) fn contact_marker_diameter(scene: &Scene) -> f64 {
    if scene.fingertip_radius > 0.0 {
        1.2 * scene.fingertip_radius
    } else {
        0.02 * draw::object_size(&scene.object)
    }
}

fn static_scene(scene: &Scene) -> SceneUpdate {
    let ts = Time::ZERO;
    let size = draw::object_size(&scene.object);
    let thin = 0.004 * size;
    let mut entities = Vec::new();

    let mut object = SceneEntity::new(ts, OBJECT_FRAME, "object".into());
    object.triangles.push(Triangles {
        pose: Pose::IDENTITY,
        points: scene.object.vertices_O.iter().map(V3::from).collect(),
        color: Color::rgba([170, 170, 180, 200]),
        colors: Empty,
        indices: scene.object.triangles.iter().flatten().copied().collect(),
    });
    if !scene.object.name.is_empty() {
        object
            .texts
            .push(Text::at(&Point3::origin(), scene.object.name.clone()));
    }
    entities.push(object);

    let mut regions = SceneEntity::new(ts, OBJECT_FRAME, "regions".into());
    for (i, r) in scene.regions.iter().enumerate() {
        let [cr, cg, cb, _] = palette(i);
        let (pts, tris) = draw::region_fan(r, 2.0 * thin);
        regions.triangles.push(Triangles {
            pose: Pose::IDENTITY,
            points: pts.iter().map(V3::from).collect(),
            color: Color::rgba([cr, cg, cb, 130]),
            colors: Empty,
            indices: tris.into_iter().flatten().collect(),
        });
        regions.lines.push(Line::new(
            LINE_LOOP,
            pts.iter().map(V3::from).collect(),
            thin,
            Color::rgba(palette(i)),
        ));
        regions.texts.push(Text::at(&pts[0], r.label.clone()));
    }
    entities.push(regions);

    let mut cones = SceneEntity::new(ts, OBJECT_FRAME, "cones".into());
    for (i, c) in scene.cones.iter().enumerate() {
        let pts = draw::cone_segments(c, 0.25 * size)
            .iter()
            .flat_map(|[a, b]| [V3::from(a), V3::from(b)])
            .collect();
        cones.lines.push(Line::new(
            LINE_LIST,
            pts,
            0.5 * thin,
            Color::rgba(palette(i)),
        ));
        cones.texts.push(Text::at(&c.apex_O, c.label.clone()));
    }
    entities.push(cones);

    let mut springs = SceneEntity::new(ts, OBJECT_FRAME, "springs".into());
    for (i, s) in scene.springs.iter().enumerate() {
        let end = s.tip_O + s.direction_O.into_inner() * (0.25 * size);
        springs.lines.push(Line::new(
            LINE_LIST,
            vec![(&s.tip_O).into(), (&end).into()],
            thin,
            Color::rgba(palette(i)),
        ));
        springs.texts.push(Text::at(
            &end,
            format!(
                "{}: k = {} N/m, σ0 = {} m",
                s.label, s.stiffness, s.compression
            ),
        ));
    }
    entities.push(springs);

    for (li, link) in scene.links.iter().enumerate() {
        let mut ent = SceneEntity::new(ts, &link.name, format!("link/{}", link.name));
        let color = Color::rgba([120, 130, 150, 230]);
        for s in &link.shapes {
            let pose = Pose::from(&s.X_LS);
            match s.primitive {
                Primitive::Box { half_extents } => ent.cubes.push(Cube {
                    pose,
                    size: (&(half_extents * 2.0)).into(),
                    color,
                }),
                Primitive::Sphere { radius } => ent.spheres.push(Sphere {
                    pose,
                    size: (&Vector3::repeat(2.0 * radius)).into(),
                    color,
                }),
                Primitive::Cylinder {
                    half_length,
                    radius,
                } => ent
                    .cylinders
                    .push(cylinder(pose, half_length, radius, color)),
                Primitive::Capsule {
                    half_length,
                    radius,
                } => {
                    ent.cylinders
                        .push(cylinder(pose, half_length, radius, color));
                    for sign in [-1.0, 1.0] {
                        let x = s.X_LS * nalgebra::Translation3::new(0.0, 0.0, sign * half_length);
                        ent.spheres.push(Sphere {
                            pose: (&x).into(),
                            size: (&Vector3::repeat(2.0 * radius)).into(),
                            color,
                        });
                    }
                }
            }
        }
        for (fi, f) in scene.fingers.iter().enumerate() {
            if f.tip_link == li && scene.fingertip_radius > 0.0 {
                ent.spheres.push(Sphere {
                    pose: Pose {
                        position: (&f.p_LT).into(),
                        ..Pose::IDENTITY
                    },
                    size: (&Vector3::repeat(2.0 * scene.fingertip_radius)).into(),
                    color: Color::rgba(palette(fi)),
                });
            }
        }
        entities.push(ent);
    }
    SceneUpdate {
        deletions: Vec::new(),
        entities,
    }
}

fn cylinder(pose: Pose, half_length: f64, radius: f64, color: Color) -> Cylinder {
    Cylinder {
        pose,
        size: V3 {
            x: 2.0 * radius,
            y: 2.0 * radius,
            z: 2.0 * half_length,
        },
        bottom_scale: 1.0,
        top_scale: 1.0,
        color,
    }
}
