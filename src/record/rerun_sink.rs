//! Rerun sink: a `.rrd` file with the 3D scene, time series and the report, plus a blueprint.
//!
//! Everything per step (poses, contacts, force arrows, spring lines, time series) is buffered
//! as columns and sent with `send_columns` at each phase boundary and at the end: one chunk per
//! entity and phase instead of one serialized row per entity and step.

use std::collections::BTreeMap;
use std::path::Path;

/// The Rerun SDK under the names the `rerun` crate gives it (its `sdk` module: `re_sdk`, and the
/// archetypes, components and datatypes of `re_sdk_types`), so the code reads as Rerun's docs
/// do. Depending on `re_sdk` directly leaves out what the `rerun` crate always pulls in for its
/// other features (the redap gRPC client and its TLS stack): file recording needs none of it.
mod rerun {
    pub use re_sdk::log::TimeColumn;
    pub use re_sdk::*;
    pub use re_sdk_types::archetypes::*;
    pub use re_sdk_types::components::{self, Color};
    pub use re_sdk_types::datatypes::{Quaternion, Rgba32};
}

use nalgebra::Isometry3;
use rerun::blueprint::{
    Blueprint, Horizontal, Spatial2DView, Spatial3DView, Tabs, TextDocumentView, TextLogView,
    TimePanel, TimeSeriesView, Vertical,
};
use rerun::{EntityPath, EntityPathPart, RecordingStream, RecordingStreamBuilder, TimeColumn};

use super::draw::{self, Ellipsoid, f32x3, p32, q32};
use super::mcap_sink::{
    FIXTURE_COLOR, contact_marker_diameter, ellipsoid_color, force_arrow, palette, rel_err,
};
use super::{
    FixtureMesh, InsertionFrame, Layout, PhaseKind, Primitive, RecordConfig, RecordError, Scene,
    Stamp, StepFrame,
};

const STEP: &str = "step";
const SIM_TIME: &str = "sim_time";
/// The insertion trials' force against depth, a chart in a 2D view (x in mm, y scaled).
const INSERTION_CHART: &str = "insertion_chart";
/// The insertion's forces (`plots/insertion`), drawn red, green, blue: across the hole, the
/// moment, along it.
const INSERTION_FORCES: [&str; 3] = [
    "lateral force (N)",
    "moment about the tip (N·m)",
    "insertion force (N)",
];
/// The insertion's depth, tilt and slip, with the other scalars (`plots/scalars`).
const INSERTION_SCALARS: [&str; 3] = [
    "insertion depth (m)",
    "peg tilt (rad)",
    "fingertip slip on the peg (m)",
];

fn rr_err<E: std::error::Error + Send + Sync + 'static>(
    op: &'static str,
) -> impl FnOnce(E) -> RecordError {
    move |e| RecordError::Rerun {
        op,
        source: Box::new(e),
    }
}

fn entity(parts: &[&str]) -> EntityPath {
    EntityPath::new(parts.iter().map(|p| EntityPathPart::new(*p)).collect())
}

fn child(parent: &EntityPath, part: &str) -> EntityPath {
    parent.join(&EntityPath::new(vec![EntityPathPart::new(part)]))
}

/// Times of a buffered column.
#[derive(Default)]
struct Times {
    steps: Vec<i64>,
    secs: Vec<f64>,
}

impl Times {
    fn push(&mut self, at: Stamp) {
        // Steps beyond i64::MAX cannot occur in a simulation; saturate rather than wrap.
        self.steps.push(i64::try_from(at.step).unwrap_or(i64::MAX));
        self.secs.push(at.sim_time);
    }

    fn take_columns(&mut self) -> [TimeColumn; 2] {
        [
            TimeColumn::new_sequence(STEP, std::mem::take(&mut self.steps)),
            TimeColumn::new_duration_secs(SIM_TIME, std::mem::take(&mut self.secs)),
        ]
    }
}

/// A buffered pose column (`Transform3D` per row).
struct PoseColumn {
    entity: EntityPath,
    times: Times,
    translations: Vec<[f32; 3]>,
    quaternions: Vec<[f32; 4]>,
}

impl PoseColumn {
    fn new(entity: EntityPath) -> Self {
        Self {
            entity,
            times: Times::default(),
            translations: Vec::new(),
            quaternions: Vec::new(),
        }
    }

    fn push(&mut self, at: Stamp, x: &Isometry3<f64>) {
        self.times.push(at);
        self.translations.push(f32x3(&x.translation.vector));
        self.quaternions.push(q32(&x.rotation));
    }

    fn send(&mut self, rec: &RecordingStream) -> Result<(), RecordError> {
        if self.translations.is_empty() {
            return Ok(());
        }
        let t = std::mem::take(&mut self.translations);
        let q = std::mem::take(&mut self.quaternions);
        let cols = rerun::Transform3D::update_fields()
            .with_many_translation(t)
            .with_many_quaternion(q.into_iter().map(rerun::Quaternion::from_xyzw))
            .columns_of_unit_batches()
            .map_err(rr_err("serialize poses"))?;
        rec.send_columns(self.entity.clone(), self.times.take_columns(), cols)
            .map_err(rr_err("send poses"))
    }
}

/// A buffered scalar series.
struct Series {
    entity: EntityPath,
    times: Times,
    values: Vec<f64>,
}

impl Series {
    fn new(entity: EntityPath) -> Self {
        Self {
            entity,
            times: Times::default(),
            values: Vec::new(),
        }
    }

    fn push(&mut self, at: Stamp, v: f64) {
        self.times.push(at);
        self.values.push(v);
    }

    fn send(&mut self, rec: &RecordingStream) -> Result<(), RecordError> {
        if self.values.is_empty() {
            return Ok(());
        }
        let cols = rerun::Scalars::new(std::mem::take(&mut self.values))
            .columns_of_unit_batches()
            .map_err(rr_err("serialize series"))?;
        rec.send_columns(self.entity.clone(), self.times.take_columns(), cols)
            .map_err(rr_err("send series"))
    }
}

/// Buffered per-step contacts (points, force arrows) and spring lines, sent as partitioned
/// columns: row i holds `counts[i]` contacts and `spring_counts[i]` springs.
#[derive(Default)]
struct ContactColumns {
    times: Times,
    counts: Vec<usize>,
    points: Vec<[f32; 3]>,
    vectors: Vec<[f32; 3]>,
    origins: Vec<[f32; 3]>,
    colors: Vec<rerun::Color>,
    labels: Vec<String>,
    spring_counts: Vec<usize>,
    strips: Vec<[[f32; 3]; 2]>,
}

impl ContactColumns {
    fn send(
        &mut self,
        rec: &RecordingStream,
        contacts: &EntityPath,
        forces: &EntityPath,
        springs: &EntityPath,
    ) -> Result<(), RecordError> {
        if self.counts.is_empty() {
            return Ok(());
        }
        let times = |t: &Times| {
            [
                TimeColumn::new_sequence(STEP, t.steps.iter().copied()),
                TimeColumn::new_duration_secs(SIM_TIME, t.secs.iter().copied()),
            ]
        };
        let counts = std::mem::take(&mut self.counts);
        let colors = std::mem::take(&mut self.colors);
        let mut points = rerun::Points3D::update_fields()
            .with_positions(std::mem::take(&mut self.points))
            .with_colors(colors.iter().copied());
        if !self.labels.is_empty() {
            points = points.with_labels(std::mem::take(&mut self.labels));
        }
        let cols = points
            .columns(counts.iter().copied())
            .map_err(rr_err("serialize contacts"))?;
        rec.send_columns(contacts.clone(), times(&self.times), cols)
            .map_err(rr_err("send contacts"))?;
        // The arrows end behind the fingertips, on the forces' lines ([`force_arrow`]).
        let cols = rerun::Arrows3D::update_fields()
            .with_vectors(std::mem::take(&mut self.vectors))
            .with_origins(std::mem::take(&mut self.origins))
            .with_colors(colors)
            .columns(counts.iter().copied())
            .map_err(rr_err("serialize forces"))?;
        rec.send_columns(forces.clone(), times(&self.times), cols)
            .map_err(rr_err("send forces"))?;
        let spring_counts = std::mem::take(&mut self.spring_counts);
        let cols = rerun::LineStrips3D::update_fields()
            .with_strips(std::mem::take(&mut self.strips))
            .columns(spring_counts.iter().copied())
            .map_err(rr_err("serialize springs"))?;
        rec.send_columns(springs.clone(), self.times.take_columns(), cols)
            .map_err(rr_err("send springs"))
    }
}

pub(crate) struct RerunSink {
    rec: RecordingStream,
    object: PoseColumn,
    links: Vec<PoseColumn>,
    /// Fixed series, by index: see the `S_*` offsets.
    series: Vec<Series>,
    joints0: usize,
    tendons0: usize,
    wrench0: usize,
    /// Per finger: slip and friction-use series index.
    finger0: usize,
    phase_series: usize,
    /// Series created on first use (scalars), by entity path string.
    named: BTreeMap<String, Series>,
    /// The scene's fixtures, their entities and buffered poses.
    fixtures: Vec<(FixtureMesh, PoseColumn)>,
    /// Per insertion trial, in order: its label and (depth mm, force N) samples.
    against_depth: Vec<(String, Vec<(f64, f64)>)>,
    /// How many of them the chart shows.
    charted: usize,
    /// Eigenvalue comparisons so far: label → (predicted, measured).
    eigen: BTreeMap<String, (Vec<f64>, Vec<f64>)>,
    eigen_doc: EntityPath,
    contacts: EntityPath,
    forces: EntityPath,
    springs: EntityPath,
    phase_log: EntityPath,
    fingers: Vec<String>,
    /// Whether contacts carry the finger's name: only when there is no fingertip sphere to
    /// carry it (two labels at one place overlap into one garbled word).
    label_contacts: bool,
    phase_count: usize,
    /// The latest stamp logged (phase start or step).
    last: Option<Stamp>,
    /// Whether a step's poses have been logged.
    posed: bool,
    force_scale: f64,
    /// Radius of the fingertip spheres, m (0: none drawn).
    fingertip_radius: f64,
    contact_radius: f32,
    contact_columns: ContactColumns,
}

/// Deterministic recording id of a scenario: the same name and seed give the same id.
pub(crate) fn recording_id(name: &str, seed: u64) -> String {
    format!("graspbench-{name}-seed{seed}")
}

/// The kind of a view in the saved layout.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum ViewKind {
    /// The 3D scene.
    Spatial3D,
    /// A 2D view (the insertion's chart).
    Spatial2D,
    /// A time-series plot.
    TimeSeries,
    /// One text document (Rerun shows only one per view).
    TextDocument,
    /// A text log.
    TextLog,
}

/// Where a view goes in the layout: the 3D scene on the left, two plot tab strips and the text
/// tabs on the right.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Slot {
    /// Left column.
    Scene,
    /// Top right tabs: the object's motion (restoring wrench, displacement, phase).
    Motion,
    /// Middle right tabs: the hand (joints, tendons, slip, friction use).
    Hand,
    /// Bottom right tabs: the report.
    Text,
    /// One tab of the hand's strip, side by side: the insertion trials.
    Insertion,
}

/// One view of the saved layout: the single list [`blueprint`] builds from and the tests
/// check against what is logged.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct ViewSpec {
    pub(crate) kind: ViewKind,
    pub(crate) slot: Slot,
    pub(crate) name: &'static str,
    pub(crate) origin: &'static str,
    /// Entity path query expressions (`$origin` is the origin).
    pub(crate) contents: Vec<&'static str>,
}

/// The views of the saved layout, in layout order; with `insertion`, the insertion trials'
/// forces against time beside the chart of the force against depth.
pub(crate) fn blueprint_views(insertion: bool) -> Vec<ViewSpec> {
    use Slot::{Hand, Insertion, Motion, Scene, Text};
    use ViewKind::{Spatial2D, Spatial3D, TextDocument, TextLog, TimeSeries};
    let view = |kind, slot, name, origin| ViewSpec {
        kind,
        slot,
        name,
        origin,
        contents: vec!["$origin/**"],
    };
    let mut views = vec![
        view(Spatial3D, Scene, "scene", "/world"),
        view(TimeSeries, Motion, "force", "/plots/wrench/force"),
        view(TimeSeries, Motion, "moment", "/plots/wrench/moment"),
        view(TimeSeries, Motion, "displacement", "/plots/scalars"),
        view(TimeSeries, Motion, "phase", "/plots/phase"),
        view(TimeSeries, Hand, "joints", "/plots/joints"),
        view(TimeSeries, Hand, "tendons", "/plots/tendons"),
        view(TimeSeries, Hand, "slip", "/plots/slip"),
        view(TimeSeries, Hand, "friction", "/plots/friction_use"),
        view(TextDocument, Text, "report", "/report/summary"),
        view(TextDocument, Text, "eigenvalues", "/report/eigenvalues"),
        view(TextDocument, Text, "report JSON", "/report/json"),
        view(TextLog, Text, "phases", "/log"),
    ];
    if insertion {
        // One more tab of the hand's strip (it has room for a fifth short name; the motion's
        // does not): the forces against time beside the force against depth.
        views.insert(9, view(TimeSeries, Insertion, "forces", "/plots/insertion"));
        views.insert(
            10,
            view(Spatial2D, Insertion, "force vs depth", "/insertion_chart"),
        );
    }
    views
}

/// The saved layout: the scene on the left; on the right, three tab strips of at most four
/// short names each, so that every tab is in sight: the object's motion (restoring force first),
/// the hand, and the report (the verdict first).
fn blueprint(insertion: bool) -> Blueprint {
    let (mut scene, mut motion, mut hand, mut text, mut trials) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for v in blueprint_views(insertion) {
        let c = v.contents.iter().copied();
        let view: rerun::blueprint::ContainerLike = match v.kind {
            ViewKind::Spatial3D => Spatial3DView::new(v.name)
                .with_origin(v.origin)
                .with_contents(c)
                .into(),
            ViewKind::Spatial2D => Spatial2DView::new(v.name)
                .with_origin(v.origin)
                .with_contents(c)
                .into(),
            ViewKind::TimeSeries => TimeSeriesView::new(v.name)
                .with_origin(v.origin)
                .with_contents(c)
                .into(),
            ViewKind::TextDocument => TextDocumentView::new(v.name)
                .with_origin(v.origin)
                .with_contents(c)
                .into(),
            ViewKind::TextLog => TextLogView::new(v.name)
                .with_origin(v.origin)
                .with_contents(c)
                .into(),
        };
        match v.slot {
            Slot::Scene => scene.push(view),
            Slot::Motion => motion.push(view),
            Slot::Hand => hand.push(view),
            Slot::Text => text.push(view),
            Slot::Insertion => trials.push(view),
        }
    }
    if !trials.is_empty() {
        hand.push(Horizontal::new(trials).with_name("insertion").into());
    }
    let left = if scene.len() == 1 {
        scene.remove(0)
    } else {
        Vertical::new(scene).into()
    };
    Blueprint::new(
        Horizontal::new([
            left,
            Vertical::new([
                Tabs::new(motion).into(),
                Tabs::new(hand).into(),
                Tabs::new(text).into(),
            ])
            .with_row_shares([0.35, 0.25, 0.4])
            .into(),
        ])
        .with_column_shares([0.55, 0.45]),
    )
    // Seconds of simulated time read better than step indices (the `step` timeline is one
    // click away).
    .with_time_panel(TimePanel::new().with_timeline(SIM_TIME))
}

impl RerunSink {
    pub(crate) fn create(
        path: &Path,
        config: &RecordConfig,
        scene: &Scene,
    ) -> Result<Self, RecordError> {
        let rec = RecordingStreamBuilder::new("graspbench")
            .recording_id(recording_id(&config.name, config.seed))
            // An explicit recording id turns the recording properties off; without them the
            // viewer names the recording `<unknown>` and the start time is not fixed.
            .send_properties(true)
            .recording_name(config.name.clone())
            .recording_started(rerun::components::Timestamp::from(0_i64))
            .with_blueprint(blueprint(scene.insertion))
            .save(path)
            .map_err(rr_err("create file"))?;
        rec.set_log_time_enabled(false);
        rec.set_log_tick_enabled(false);

        let world = entity(&["world"]);
        let hand = child(&world, "hand");
        let links: Vec<PoseColumn> = scene
            .links
            .iter()
            .map(|l| PoseColumn::new(child(&hand, &l.name)))
            .collect();
        let mut series = Vec::new();
        let joints0 = series.len();
        for j in &scene.joints {
            series.push(Series::new(entity(&["plots", "joints", j])));
        }
        let tendons0 = series.len();
        for t in &scene.tendons {
            series.push(Series::new(entity(&["plots", "tendons", t])));
        }
        let wrench0 = series.len();
        for (kind, axis) in ["force", "moment"]
            .iter()
            .flat_map(|k| ["x", "y", "z"].map(|a| (*k, a)))
        {
            series.push(Series::new(entity(&["plots", "wrench", kind, axis])));
        }
        let finger0 = series.len();
        for f in &scene.fingers {
            series.push(Series::new(entity(&["plots", "slip", &f.name])));
            series.push(Series::new(entity(&["plots", "friction_use", &f.name])));
        }
        let phase_series = series.len();
        series.push(Series::new(entity(&["plots", "phase"])));

        let sink = Self {
            object: PoseColumn::new(child(&world, "object")),
            links,
            series,
            joints0,
            tendons0,
            wrench0,
            finger0,
            phase_series,
            named: BTreeMap::new(),
            fixtures: scene
                .fixtures
                .iter()
                .map(|f| {
                    let e = entity(&["world", "fixtures", &f.name]);
                    (f.clone(), PoseColumn::new(e))
                })
                .collect(),
            against_depth: Vec::new(),
            charted: 0,
            eigen: BTreeMap::new(),
            eigen_doc: entity(&["report", "eigenvalues"]),
            contacts: child(&world, "contacts"),
            forces: entity(&["world", "contacts", "forces"]),
            springs: child(&world, "springs"),
            phase_log: entity(&["log", "phases"]),
            fingers: scene.fingers.iter().map(|f| f.name.clone()).collect(),
            label_contacts: scene.fingertip_radius <= 0.0,
            phase_count: 0,
            last: None,
            posed: false,
            force_scale: config.force_scale,
            fingertip_radius: scene.fingertip_radius,
            contact_radius: (0.5 * contact_marker_diameter(scene)) as f32,
            contact_columns: ContactColumns::default(),
            rec,
        };
        sink.log_static_scene(scene)?;
        sink.log_series_styles(scene)?;
        let err = rr_err::<rerun::RecordingStreamError>;
        // Until the report replaces them, the report tabs say why they are empty.
        for (doc, what) in [("summary", "report"), ("json", "report JSON")] {
            sink.rec
                .log_static(
                    entity(&["report", doc]),
                    &rerun::TextDocument::from_markdown(format!(
                        "No {what}: the run has not finished (or failed; see the phase log)."
                    )),
                )
                .map_err(err("log report placeholder"))?;
        }
        sink.rec
            .log_static(
                sink.eigen_doc.clone(),
                &rerun::TextDocument::from_markdown(eigen_table(&sink.eigen)),
            )
            .map_err(err("log eigenvalues"))?;
        sink.rec
            .log_static(
                sink.contacts.clone(),
                &rerun::Points3D::update_fields().with_radii([sink.contact_radius]),
            )
            .map_err(err("log contact radius"))?;
        sink.rec
            .log_static(
                sink.forces.clone(),
                &rerun::Arrows3D::update_fields().with_radii([0.25 * sink.contact_radius]),
            )
            .map_err(err("log arrow radius"))?;
        sink.rec
            .log_static(
                sink.springs.clone(),
                &rerun::LineStrips3D::update_fields().with_radii([0.3 * sink.contact_radius]),
            )
            .map_err(err("log spring radius"))?;
        Ok(sink)
    }

    /// Names and colours of the fixed series: x, y, z red, green, blue; a finger's series in
    /// the finger's colour in the 3D scene.
    fn log_series_styles(&self, scene: &Scene) -> Result<(), RecordError> {
        let style = |e: &EntityPath, name: String, c: [u8; 4]| {
            self.rec
                .log_static(
                    e.clone(),
                    &rerun::SeriesLines::new()
                        .with_names([name])
                        .with_colors([color(c)]),
                )
                .map_err(rr_err("log series style"))
        };
        let xyz = [[220, 50, 50, 255], [50, 170, 50, 255], [50, 90, 220, 255]];
        for (k, (what, unit)) in [("f", "N"), ("m", "N·m")].into_iter().enumerate() {
            for (a, axis) in ["x", "y", "z"].into_iter().enumerate() {
                let e = &self.series[self.wrench0 + 3 * k + a].entity;
                style(e, format!("{what}_{axis} ({unit})"), xyz[a])?;
            }
        }
        if scene.insertion {
            for (name, c) in INSERTION_FORCES.iter().zip(xyz) {
                style(
                    &entity(&["plots", "insertion", name]),
                    (*name).to_owned(),
                    c,
                )?;
            }
        }
        for (i, f) in scene.fingers.iter().enumerate() {
            let slip = &self.series[self.finger0 + 2 * i].entity;
            style(slip, format!("{} slip (m)", f.name), palette(i))?;
            let used = &self.series[self.finger0 + 2 * i + 1].entity;
            style(used, format!("{} |f_t| / (μ f_n)", f.name), palette(i))?;
        }
        Ok(())
    }

    fn log_static_scene(&self, scene: &Scene) -> Result<(), RecordError> {
        let rec = &self.rec;
        let err = rr_err::<rerun::RecordingStreamError>;
        rec.log_static("world", &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())
            .map_err(err("log view coordinates"))?;
        let object = &self.object.entity;
        let size = draw::object_size(&scene.object);
        let thin = (0.002 * size) as f32;

        if !scene.object.triangles.is_empty() {
            let (pos, nrm) = draw::flat_soup(&scene.object.vertices_O, &scene.object.triangles);
            rec.log_static(
                child(object, "mesh"),
                &rerun::Mesh3D::new(pos)
                    .with_vertex_normals(nrm)
                    .with_albedo_factor(rerun::Rgba32::from_unmultiplied_rgba(170, 170, 180, 200)),
            )
            .map_err(err("log object mesh"))?;
        }

        self.log_static_overlays(scene, size, thin)?;
        self.log_static_links(scene)
    }

    /// The regions, friction cones and springs on the object (static), drawn at the object's
    /// `size` (m) with lines `thin` (m) wide.
    fn log_static_overlays(&self, scene: &Scene, size: f64, thin: f32) -> Result<(), RecordError> {
        let rec = &self.rec;
        let err = rr_err::<rerun::RecordingStreamError>;
        let object = &self.object.entity;
        if !scene.regions.is_empty() {
            let (mut pos, mut tris, mut cols) = (Vec::new(), Vec::new(), Vec::new());
            let mut outlines = Vec::new();
            for (i, r) in scene.regions.iter().enumerate() {
                let (pts, fan) = draw::region_fan(r, 4.0 * f64::from(thin));
                let base = pos.len() as u32;
                let [cr, cg, cb, _] = palette(i);
                for p in &pts {
                    pos.push(p32(p));
                    cols.push(rerun::Color::from_unmultiplied_rgba(cr, cg, cb, 150));
                }
                tris.extend(fan.iter().map(|t| t.map(|k| k + base)));
                let mut outline: Vec<[f32; 3]> = pts.iter().map(p32).collect();
                outline.push(p32(&pts[0]));
                outlines.push(outline);
            }
            let regions = child(object, "regions");
            rec.log_static(
                regions.clone(),
                &rerun::Mesh3D::new(pos)
                    .with_triangle_indices(tris)
                    .with_vertex_colors(cols),
            )
            .map_err(err("log regions"))?;
            rec.log_static(
                child(&regions, "outline"),
                &rerun::LineStrips3D::new(outlines)
                    .with_radii([thin])
                    .with_colors((0..scene.regions.len()).map(|i| color(palette(i))))
                    .with_labels(scene.regions.iter().map(|r| r.label.clone())),
            )
            .map_err(err("log region outlines"))?;
        }

        if !scene.cones.is_empty() {
            let (mut strips, mut cols) = (Vec::new(), Vec::new());
            for (i, c) in scene.cones.iter().enumerate() {
                for [a, b] in draw::cone_segments(c, 0.25 * size) {
                    strips.push([p32(&a), p32(&b)]);
                    cols.push(color(palette(i)));
                }
            }
            rec.log_static(
                child(object, "cones"),
                &rerun::LineStrips3D::new(strips)
                    .with_radii([0.5 * thin])
                    .with_colors(cols),
            )
            .map_err(err("log cones"))?;
        }

        if !scene.springs.is_empty() {
            let strips = scene.springs.iter().map(|s| {
                let end = s.tip_O + s.direction_O.into_inner() * (0.25 * size);
                [p32(&s.tip_O), p32(&end)]
            });
            rec.log_static(
                child(object, "springs"),
                &rerun::LineStrips3D::new(strips)
                    .with_radii([thin])
                    .with_colors((0..scene.springs.len()).map(|i| color(palette(i))))
                    .with_labels(scene.springs.iter().map(|s| {
                        format!(
                            "{}: k = {} N/m, σ0 = {} m",
                            s.label, s.stiffness, s.compression
                        )
                    })),
            )
            .map_err(err("log springs"))?;
        }
        Ok(())
    }

    /// Every link's shapes and fingertip spheres, posed in their link frames (static).
    fn log_static_links(&self, scene: &Scene) -> Result<(), RecordError> {
        let rec = &self.rec;
        let err = rr_err::<rerun::RecordingStreamError>;
        let link_color = rerun::Color::from_unmultiplied_rgba(120, 130, 150, 230);
        for (li, (link, col)) in scene.links.iter().zip(&self.links).enumerate() {
            for (si, s) in link.shapes.iter().enumerate() {
                let e = child(&col.entity, &format!("shape{si}"));
                rec.log_static(
                    e.clone(),
                    &rerun::Transform3D::from_translation_rotation(
                        f32x3(&s.X_LS.translation.vector),
                        rerun::Quaternion::from_xyzw(q32(&s.X_LS.rotation)),
                    ),
                )
                .map_err(err("log shape pose"))?;
                let solid = rerun::components::FillMode::Solid;
                let r = match s.primitive {
                    Primitive::Box { half_extents } => rec.log_static(
                        e,
                        &rerun::Boxes3D::from_half_sizes([f32x3(&half_extents)])
                            .with_colors([link_color])
                            .with_fill_mode(solid),
                    ),
                    Primitive::Sphere { radius } => rec.log_static(
                        e,
                        &rerun::Ellipsoids3D::from_radii([radius as f32])
                            .with_colors([link_color])
                            .with_fill_mode(solid),
                    ),
                    Primitive::Capsule {
                        half_length,
                        radius,
                    } => rec.log_static(
                        e,
                        // Rerun's capsule runs from z = 0 to z = length: centre it.
                        &rerun::Capsules3D::from_lengths_and_radii(
                            [(2.0 * half_length) as f32],
                            [radius as f32],
                        )
                        .with_translations([[0.0, 0.0, -half_length as f32]])
                        .with_colors([link_color]),
                    ),
                    Primitive::Cylinder {
                        half_length,
                        radius,
                    } => rec.log_static(
                        e,
                        &rerun::Cylinders3D::from_lengths_and_radii(
                            [(2.0 * half_length) as f32],
                            [radius as f32],
                        )
                        .with_colors([link_color])
                        .with_fill_mode(solid),
                    ),
                };
                r.map_err(err("log link shape"))?;
            }
            for (fi, f) in scene.fingers.iter().enumerate() {
                if f.tip_link == li && scene.fingertip_radius > 0.0 {
                    let e = child(&col.entity, &format!("tip{fi}"));
                    rec.log_static(
                        e.clone(),
                        &rerun::Transform3D::from_translation(p32(&f.p_LT)),
                    )
                    .map_err(err("log fingertip pose"))?;
                    rec.log_static(
                        e,
                        &rerun::Ellipsoids3D::from_radii([scene.fingertip_radius as f32])
                            .with_colors([color(palette(fi))])
                            .with_fill_mode(rerun::components::FillMode::Solid)
                            .with_labels([f.name.clone()]),
                    )
                    .map_err(err("log fingertip"))?;
                }
            }
        }
        Ok(())
    }

    fn set_time(&self, at: Stamp) {
        self.rec
            .set_time_sequence(STEP, i64::try_from(at.step).unwrap_or(i64::MAX));
        self.rec.set_duration_secs(SIM_TIME, at.sim_time);
    }

    /// Sends every buffered column.
    fn send_buffered(&mut self) -> Result<(), RecordError> {
        self.object.send(&self.rec)?;
        for c in &mut self.links {
            c.send(&self.rec)?;
        }
        for s in self.series.iter_mut().chain(self.named.values_mut()) {
            s.send(&self.rec)?;
        }
        for (_, c) in &mut self.fixtures {
            c.send(&self.rec)?;
        }
        self.contact_columns
            .send(&self.rec, &self.contacts, &self.forces, &self.springs)
    }

    pub(crate) fn phase(
        &mut self,
        at: Stamp,
        name: &str,
        kind: PhaseKind,
    ) -> Result<(), RecordError> {
        self.send_buffered()?;
        // Hand the previous phase to the file writer without waiting for it: an unwinding
        // panic still finalizes the file (the stream flushes on drop).
        self.rec.flush_async().map_err(rr_err("flush"))?;
        let index = self.phase_count;
        self.phase_count += 1;
        // The plot joins its points with lines: hold the previous phase's index until the step
        // before this one, so that a transition is a step and not a ramp.
        if let (Some(before), Some(prev)) = (self.step_before(at), index.checked_sub(1)) {
            self.series[self.phase_series].push(before, prev as f64);
        }
        self.series[self.phase_series].push(at, index as f64);
        self.last = Some(at);
        self.set_time(at);
        self.rec
            .log(
                self.phase_log.clone(),
                &rerun::TextLog::new(format!(
                    "phase {index} `{name}` ({}) from step {}",
                    kind.as_str(),
                    at.step
                ))
                // A protocol phase is no warning: the kind is in the message.
                .with_level("INFO"),
            )
            .map_err(rr_err("log phase"))
    }

    /// The stamp of the step before `at`, its time interpolated from the last stamp seen;
    /// `None` at step 0 or if the last stamp is not earlier.
    fn step_before(&self, at: Stamp) -> Option<Stamp> {
        let last = self.last.filter(|l| l.step < at.step)?;
        let dt = (at.sim_time - last.sim_time) / (at.step - last.step) as f64;
        Some(Stamp::new(
            at.step - 1,
            (at.sim_time - dt).max(last.sim_time),
        ))
    }

    pub(crate) fn step(&mut self, layout: &Layout, f: &StepFrame<'_>) -> Result<(), RecordError> {
        let at = f.stamp;
        self.last = Some(at);
        // A harness samples a step after simulating it (step 1 first), so the first logged
        // step is the decimation's: pose the bodies from step 0 on, not at the origin.
        if !self.posed && at.step > 0 {
            let start = Stamp::new(0, 0.0);
            self.object.push(start, &f.X_WO);
            for (c, x) in self.links.iter_mut().zip(f.X_WL) {
                c.push(start, x);
            }
        }
        self.posed = true;
        self.object.push(at, &f.X_WO);
        for (c, x) in self.links.iter_mut().zip(f.X_WL) {
            c.push(at, x);
        }
        for (i, &v) in f.joint_angles.iter().enumerate() {
            self.series[self.joints0 + i].push(at, v);
        }
        for (i, &v) in f.tendon_tensions.iter().enumerate() {
            self.series[self.tendons0 + i].push(at, v);
        }
        if let Some(w) = &f.restoring {
            for (i, v) in w.force.iter().chain(w.moment.iter()).enumerate() {
                self.series[self.wrench0 + i].push(at, *v);
            }
        }
        debug_assert_eq!(layout.fingers.len(), self.fingers.len());

        let cc = &mut self.contact_columns;
        cc.times.push(at);
        cc.counts.push(f.contacts.len());
        for c in f.contacts {
            let (origin, v) = force_arrow(&c.p_WC, &c.f_W, self.force_scale, self.fingertip_radius);
            cc.points.push(p32(&c.p_WC));
            cc.vectors.push(f32x3(&v));
            cc.origins.push(p32(&origin));
            cc.colors.push(color(palette(c.finger)));
            if self.label_contacts {
                cc.labels.push(self.fingers[c.finger].clone());
            }
            self.series[self.finger0 + 2 * c.finger].push(at, c.slip);
            if let Some(u) = c.friction_use() {
                self.series[self.finger0 + 2 * c.finger + 1].push(at, u);
            }
        }
        cc.spring_counts.push(f.springs.len());
        cc.strips.extend(f.springs.iter().map(|s| {
            [
                p32(&s.tip_W),
                p32(&(s.tip_W + s.direction_W.into_inner() * s.length)),
            ]
        }));
        Ok(())
    }

    fn named_series(&mut self, parts: &[&str]) -> &mut Series {
        let key = parts.join("\u{1f}");
        self.named
            .entry(key)
            .or_insert_with(|| Series::new(entity(parts)))
    }

    pub(crate) fn scalar(&mut self, at: Stamp, name: &str, value: f64) {
        self.named_series(&["plots", "scalars", name])
            .push(at, value);
    }

    /// Fixture `index` posed at `X_WX` (its mesh logged when it appears) or hidden (`None`:
    /// cleared, and the insertion force series broken there).
    #[allow(non_snake_case)]
    pub(crate) fn fixture_pose(
        &mut self,
        at: Stamp,
        index: usize,
        X_WX: Option<&Isometry3<f64>>,
        was_shown: bool,
    ) -> Result<(), RecordError> {
        let err = rr_err::<rerun::RecordingStreamError>;
        let (mesh, column) = &mut self.fixtures[index];
        match X_WX {
            Some(x) => {
                column.push(at, x);
                if !was_shown {
                    let (pos, nrm) = draw::flat_soup(&mesh.vertices_X, &mesh.triangles);
                    let [r, g, b, a] = FIXTURE_COLOR;
                    let path = child(&column.entity, "mesh");
                    self.set_time(at);
                    self.rec
                        .log(
                            path,
                            &rerun::Mesh3D::new(pos)
                                .with_vertex_normals(nrm)
                                .with_albedo_factor(rerun::Rgba32::from_unmultiplied_rgba(
                                    r, g, b, a,
                                )),
                        )
                        .map_err(err("log fixture mesh"))?;
                }
                Ok(())
            }
            None => {
                let path = column.entity.clone();
                // The buffered poses and forces first: the clear comes after them.
                self.send_buffered()?;
                self.set_time(at);
                self.rec
                    .log(path, &rerun::Clear::recursive())
                    .map_err(err("clear fixture"))?;
                self.rec
                    .log(entity(&["plots", "insertion"]), &rerun::Clear::recursive())
                    .map_err(err("break insertion series"))?;
                for name in INSERTION_SCALARS {
                    self.rec
                        .log(entity(&["plots", "scalars", name]), &rerun::Clear::flat())
                        .map_err(err("break insertion series"))?;
                }
                self.draw_chart(at)
            }
        }
    }

    /// One insertion sample: the forces against time (`plots/insertion`), the depth, tilt
    /// and slip with the scalars, and the insertion force against depth per trial.
    pub(crate) fn insertion(&mut self, at: Stamp, f: &InsertionFrame<'_>) {
        for (name, v) in INSERTION_FORCES
            .iter()
            .zip([f.lateral_force, f.moment, f.insertion_force])
        {
            self.named_series(&["plots", "insertion", name]).push(at, v);
        }
        for (name, v) in INSERTION_SCALARS
            .iter()
            .zip([Some(f.depth), Some(f.tilt), f.slip])
        {
            if let Some(v) = v {
                self.scalar(at, name, v);
            }
        }
        if self.against_depth.last().is_none_or(|(t, _)| t != f.trial) {
            self.against_depth.push((f.trial.to_owned(), Vec::new()));
        }
        if let Some((_, c)) = self.against_depth.last_mut() {
            c.push((f.depth * 1e3, f.insertion_force));
        }
    }

    /// The force-against-depth chart of every trial so far, at `at` (when a trial ends; the
    /// axes fit them all, so every curve is drawn again).
    fn draw_chart(&mut self, at: Stamp) -> Result<(), RecordError> {
        if self.charted == self.against_depth.len() {
            return Ok(());
        }
        self.charted = self.against_depth.len();
        let err = rr_err::<rerun::RecordingStreamError>;
        let curves: Vec<&[(f64, f64)]> = self
            .against_depth
            .iter()
            .map(|(_, c)| c.as_slice())
            .collect();
        let c = draw::chart(&curves, " mm deep", " N against");
        self.set_time(at);
        let root = entity(&[INSERTION_CHART]);
        let grey = rerun::Color::from_rgb(160, 160, 160);
        self.rec
            .log(
                child(&root, "axes"),
                &rerun::LineStrips2D::new(c.axes.iter().chain(&c.ticks).cloned())
                    .with_colors([grey]),
            )
            .map_err(err("log chart axes"))?;
        let (pos, text): (Vec<[f32; 2]>, Vec<String>) = c.labels.into_iter().unzip();
        self.rec
            .log(
                child(&root, "labels"),
                &rerun::Points2D::new(pos)
                    .with_radii([0.0])
                    .with_labels(text)
                    .with_show_labels(true),
            )
            .map_err(err("log chart labels"))?;
        for (i, ((trial, _), strip)) in self.against_depth.iter().zip(c.curves).enumerate() {
            self.rec
                .log(
                    child(&child(&root, "trials"), trial),
                    // The trial's name is its entity's (hover): a label on every curve
                    // would bury them.
                    &rerun::LineStrips2D::new([strip]).with_colors([color(palette(i))]),
                )
                .map_err(err("log chart curve"))?;
        }
        Ok(())
    }

    /// Keeps the comparison under `label` and re-logs the eigenvalue table with every label
    /// so far: twelve numbers at one instant are a table, not a time series.
    pub(crate) fn eigenvalues(
        &mut self,
        label: &str,
        predicted: &[f64],
        measured: &[f64],
    ) -> Result<(), RecordError> {
        self.eigen
            .insert(label.to_owned(), (predicted.to_vec(), measured.to_vec()));
        self.rec
            .log_static(
                self.eigen_doc.clone(),
                &rerun::TextDocument::from_markdown(eigen_table(&self.eigen)),
            )
            .map_err(rr_err("log eigenvalues"))
    }

    pub(crate) fn ellipsoid(
        &mut self,
        at: Stamp,
        label: &str,
        e: &Ellipsoid,
    ) -> Result<(), RecordError> {
        self.set_time(at);
        let path = entity(&["world", "object", "stiffness", label]);
        self.rec
            .log(
                path,
                &rerun::Ellipsoids3D::from_centers_and_half_sizes(
                    [p32(&e.center_O)],
                    [f32x3(&e.half_sizes)],
                )
                .with_quaternions([rerun::Quaternion::from_xyzw(q32(&e.rotation))])
                .with_colors([color(ellipsoid_color(e))])
                .with_labels([format!(
                    "{label}: λ_t = [{:.4e}, {:.4e}, {:.4e}] N/m",
                    e.eigenvalues[0], e.eigenvalues[1], e.eigenvalues[2]
                )]),
            )
            .map_err(rr_err("log stiffness ellipsoid"))
    }

    pub(crate) fn report(&mut self, markdown: &str, json: &str) -> Result<(), RecordError> {
        self.rec
            .log_static(
                entity(&["report", "summary"]),
                &rerun::TextDocument::from_markdown(markdown.to_owned()),
            )
            .map_err(rr_err("log report"))?;
        self.rec
            .log_static(
                entity(&["report", "json"]),
                &rerun::TextDocument::from_markdown(format!("```json\n{json}\n```")),
            )
            .map_err(rr_err("log report json"))
    }

    pub(crate) fn finish(mut self) -> Result<(), RecordError> {
        // The last phase lasts until the last step.
        if let (Some(last), Some(index)) = (self.last, self.phase_count.checked_sub(1)) {
            self.series[self.phase_series].push(last, index as f64);
        }
        // A trial still on at the end (its hole shown) is charted there.
        if let Some(last) = self.last {
            self.draw_chart(last)?;
        }
        self.send_buffered()?;
        self.rec.flush_blocking().map_err(rr_err("flush"))?;
        Ok(())
    }
}

/// The eigenvalue comparisons as markdown tables, one per label.
fn eigen_table(eigen: &BTreeMap<String, (Vec<f64>, Vec<f64>)>) -> String {
    use std::fmt::Write as _;
    if eigen.is_empty() {
        return "No eigenvalues measured (yet).".into();
    }
    let mut s = String::from("# Eigenvalues: predicted vs measured\n");
    for (label, (p, m)) in eigen {
        let _ = write!(
            s,
            "\n## {label}\n\n| i | predicted | measured | rel. error |\n|---:|---:|---:|---:|\n"
        );
        for (i, (p, m)) in p.iter().zip(m).enumerate() {
            let err = rel_err(*p, *m).map_or("—".into(), |e| format!("{:.2} %", 100.0 * e));
            let _ = writeln!(s, "| {i} | {p:.4e} | {m:.4e} | {err} |");
        }
    }
    s
}

fn color([r, g, b, a]: [u8; 4]) -> rerun::Color {
    rerun::Color::from_unmultiplied_rgba(r, g, b, a)
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeSet;

    use super::super::Recorder;
    use super::super::tests::{config, insertion_scene, out_dir, run, run_insertion, scene};
    use super::*;
    use rerun::EntityPathFilter;
    use rerun::external::re_log_encoding::DecoderApp;
    use rerun::external::re_log_types::{EntityPathSubs, StoreKind};
    use rerun::log::{Chunk, LogMsg};

    /// The chunks of the recording store of an `.rrd` file (not the layout's), read back with
    /// Rerun's own decoder.
    fn chunks(path: &Path) -> Vec<Chunk> {
        let file = std::io::BufReader::new(std::fs::File::open(path).expect("rrd exists"));
        let mut out = Vec::new();
        for msg in DecoderApp::decode_lazy(file) {
            let LogMsg::ArrowMsg(store, arrow) = msg.expect("decodes") else {
                continue;
            };
            if store.kind() == StoreKind::Recording {
                out.push(Chunk::from_arrow_msg(&arrow).expect("chunk"));
            }
        }
        out
    }

    /// Every entity of the recording, with the short names of the archetypes logged on it.
    fn logged_entities(path: &Path) -> BTreeMap<EntityPath, BTreeSet<&'static str>> {
        let mut out: BTreeMap<EntityPath, BTreeSet<&'static str>> = BTreeMap::new();
        for chunk in chunks(path) {
            let archetypes = out.entry(chunk.entity_path().clone()).or_default();
            archetypes.extend(
                chunk
                    .component_descriptors()
                    .filter_map(|d| d.archetype.map(|a| a.short_name())),
            );
        }
        out
    }

    /// The `step` times of every row logged on `entity`, sorted.
    fn steps_of(path: &Path, entity: &EntityPath) -> Vec<i64> {
        let mut steps: Vec<i64> = chunks(path)
            .iter()
            .filter(|c| c.entity_path() == entity)
            .flat_map(|c| {
                c.timelines()
                    .get(&STEP.into())
                    .map(|t| t.times_raw().to_vec())
                    .unwrap_or_default()
            })
            .collect();
        steps.sort_unstable();
        steps
    }

    /// The phase index holds its value until the step before the next phase and until the last
    /// step (phases at 0, 103, 207; last logged step 290), so the plot draws steps.
    #[test]
    fn the_phase_plot_holds_each_index_until_the_next_phase() {
        let dir = out_dir("phase_steps");
        let mut rec = Recorder::new(config(&dir), &scene()).expect("recorder");
        run(&mut rec, None).expect("run");
        let rrd = rec.finish().expect("finish").rrd.expect("rrd on");
        assert_eq!(
            steps_of(&rrd, &entity(&["plots", "phase"])),
            [0, 102, 103, 206, 207, 290]
        );
    }

    /// A harness's first sample is step 1: the first logged poses are also logged at step 0.
    #[test]
    fn bodies_are_posed_from_step_0() {
        let dir = out_dir("step0");
        let mut rec = Recorder::new(config(&dir), &scene()).expect("recorder");
        rec.phase(Stamp::new(0, 0.0), "approach", PhaseKind::Setup)
            .expect("phase");
        let links = [Isometry3::translation(0.0, 0.0, 0.1); 3];
        for step in 1..=25 {
            let at = Stamp::new(step, step as f64 * 1e-3);
            rec.step(&StepFrame {
                X_WL: &links,
                joint_angles: &[0.0; 3],
                tendon_tensions: &[0.0; 2],
                ..StepFrame::new(at, Isometry3::translation(0.0, 0.0, 0.05))
            })
            .expect("step");
        }
        let rrd = rec.finish().expect("finish").rrd.expect("rrd on");
        for e in [
            entity(&["world", "object"]),
            entity(&["world", "hand", "palm"]),
        ] {
            assert_eq!(steps_of(&rrd, &e), [0, 10, 20], "{e}");
        }
    }

    /// Each finger's name is drawn once: on its fingertip sphere if it has one, on its
    /// contacts otherwise.
    #[test]
    fn each_finger_is_labelled_once() {
        for (name, tip_radius, tip_labels, contact_labels) in [
            ("labels_tips", 0.008, true, false),
            ("labels_contacts", 0.0, false, true),
        ] {
            let dir = out_dir(name);
            let scene = Scene {
                fingertip_radius: tip_radius,
                ..scene()
            };
            let mut rec = Recorder::new(config(&dir), &scene).expect("recorder");
            run(&mut rec, None).expect("run");
            let rrd = rec.finish().expect("finish").rrd.expect("rrd on");
            let labelled: BTreeSet<String> = chunks(&rrd)
                .iter()
                .filter(|c| {
                    c.component_descriptors()
                        .any(|d| d.component.ends_with(":labels"))
                })
                .map(|c| c.entity_path().to_string())
                .collect();
            let tips = labelled.iter().any(|e| e.contains("/tip"));
            assert_eq!(tips, tip_labels, "{name}: {labelled:?}");
            let contacts = labelled.contains("/world/contacts");
            assert_eq!(contacts, contact_labels, "{name}: {labelled:?}");
        }
    }

    /// The recording properties (name, start time) are in the file.
    #[test]
    fn the_recording_carries_its_name() {
        let dir = out_dir("named");
        let mut rec = Recorder::new(config(&dir), &scene()).expect("recorder");
        run(&mut rec, None).expect("run");
        let rrd = rec.finish().expect("finish").rrd.expect("rrd on");
        let logged = logged_entities(&rrd);
        let props = logged.get(&EntityPath::properties());
        assert!(
            props.is_some_and(|a| a.contains("RecordingInfo")),
            "{:?}",
            logged.keys().collect::<Vec<_>>()
        );
    }

    #[test]
    fn eigenvalues_are_a_table_with_relative_errors() {
        let mut eigen = BTreeMap::new();
        assert!(eigen_table(&eigen).starts_with("No eigenvalues"));
        eigen.insert("K~".to_owned(), (vec![0.0, 2000.0], vec![1e-3, 1990.0]));
        let t = eigen_table(&eigen);
        assert!(t.contains("## K~"), "{t}");
        assert!(t.contains("| 0 | 0.0000e0 | 1.0000e-3 | — |"), "{t}");
        assert!(t.contains("| 1 | 2.0000e3 | 1.9900e3 | 0.50 % |"), "{t}");
    }

    /// The archetype a view of this kind needs to show anything.
    fn shows(kind: ViewKind) -> Option<&'static str> {
        match kind {
            ViewKind::Spatial3D => None,
            ViewKind::Spatial2D => Some("LineStrips2D"),
            ViewKind::TimeSeries => Some("Scalars"),
            ViewKind::TextDocument => Some("TextDocument"),
            ViewKind::TextLog => Some("TextLog"),
        }
    }

    /// The layout's views, resolved as the viewer does (`$origin` substituted), against the
    /// entities of a synthetic run: every view shows at least one entity of the archetype it
    /// draws, a text-document view exactly one document, and every logged time series is in
    /// some plot.
    #[test]
    fn every_view_of_the_layout_shows_logged_data() {
        let dir = out_dir("blueprint");
        let mut rec = Recorder::new(config(&dir), &scene()).expect("recorder");
        run(&mut rec, None).expect("run");
        let files = rec.finish().expect("finish");
        let logged = logged_entities(&files.rrd.expect("rrd on"));
        assert!(logged.len() > 10, "{logged:?}");
        assert_views_show_logged_data(&blueprint_views(false), &logged);
    }

    /// With insertion trials the layout has their tab, and it shows them: the forces against
    /// time and, per trial, the force against depth; the hole's mesh is under its frame.
    #[test]
    fn the_insertion_tab_shows_the_trials() {
        let dir = out_dir("blueprint_insertion");
        let mut rec = Recorder::new(config(&dir), &insertion_scene()).expect("recorder");
        run_insertion(&mut rec).expect("run");
        let files = rec.finish().expect("finish");
        let path = files.rrd.expect("rrd on");
        let logged = logged_entities(&path);
        let views = blueprint_views(true);
        assert!(views.iter().any(|v| v.slot == Slot::Insertion));
        assert!(
            !blueprint_views(false)
                .iter()
                .any(|v| v.slot == Slot::Insertion)
        );
        assert_views_show_logged_data(&views, &logged);
        for e in [
            "/world/fixtures/hole/mesh",
            "/insertion_chart/trials/tip e=0mm",
            "/insertion_chart/axes",
            "/insertion_chart/labels",
            "/plots/insertion/insertion force (N)",
            "/plots/scalars/insertion depth (m)",
        ] {
            assert!(
                logged.contains_key(&EntityPath::from(e)),
                "{e}: {:?}",
                logged.keys()
            );
        }
        // The trial's curve is drawn when it ends (the hole hidden at step 341).
        let curve = EntityPath::from("/insertion_chart/trials/tip e=0mm");
        assert_eq!(steps_of(&path, &curve), [341]);
    }

    /// Every view shows at least one entity of the archetype it draws, a text-document view
    /// exactly one document, and every logged time series is in some plot.
    fn assert_views_show_logged_data(
        views: &[ViewSpec],
        logged: &BTreeMap<EntityPath, BTreeSet<&'static str>>,
    ) {
        let filters: Vec<_> = views
            .iter()
            .map(|v| {
                EntityPathFilter::from_query_expressions(v.contents.iter().copied())
                    .resolve_forgiving(&EntityPathSubs::new_with_origin(&EntityPath::from(
                        v.origin,
                    )))
            })
            .collect();
        for (v, filter) in views.iter().zip(&filters) {
            let shown: Vec<&EntityPath> = logged
                .iter()
                .filter(|(e, a)| filter.matches(e) && shows(v.kind).is_none_or(|k| a.contains(k)))
                .map(|(e, _)| e)
                .collect();
            assert!(
                !shown.is_empty(),
                "view `{}` ({:?}, origin {}) shows nothing of {:?}",
                v.name,
                v.kind,
                v.origin,
                logged.keys().collect::<Vec<_>>()
            );
            if v.kind == ViewKind::TextDocument {
                assert_eq!(shown.len(), 1, "view `{}` gets {shown:?}", v.name);
            }
        }
        for (e, a) in logged {
            if a.contains("Scalars") {
                assert!(
                    views
                        .iter()
                        .zip(&filters)
                        .any(|(v, f)| v.kind == ViewKind::TimeSeries && f.matches(e)),
                    "series {e} is in no plot"
                );
            }
        }
    }
}
