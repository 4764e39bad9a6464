//! Validation of what the [`Recorder`](super::Recorder) is given: the [`Scene`] once, then
//! every [`StepFrame`] against the scene's [`Layout`]. Errors name the field and the index;
//! nothing is logged from a call that fails.

use nalgebra::{Isometry3, Point3, Unit, Vector3};

use super::{Primitive, RecordError, Scene, Stamp, StepFrame, draw, mcap_sink};
use crate::check::check_len;

/// Validated names and sizes of the scene, used to check every step.
#[derive(Debug, Clone, Default)]
pub(super) struct Layout {
    pub(super) links: Vec<String>,
    pub(super) fingers: Vec<String>,
    pub(super) joints: Vec<String>,
    pub(super) tendons: Vec<String>,
    pub(super) fixtures: Vec<String>,
}

pub(super) fn check_finite(field: &'static str, index: usize, v: f64) -> Result<(), RecordError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(RecordError::NonFinite { field, index })
    }
}

pub(super) fn check_all_finite(field: &'static str, vs: &[f64]) -> Result<(), RecordError> {
    vs.iter()
        .enumerate()
        .try_for_each(|(i, &v)| check_finite(field, i, v))
}

fn check_point(field: &'static str, index: usize, p: &Point3<f64>) -> Result<(), RecordError> {
    p.iter().try_for_each(|&v| check_finite(field, index, v))
}

fn check_vector(field: &'static str, index: usize, v: &Vector3<f64>) -> Result<(), RecordError> {
    v.iter().try_for_each(|&x| check_finite(field, index, x))
}

/// A unit vector may drift from norm 1 by rounding; 1e-6 is far above f64 rounding of a
/// normalized vector and far below any visible error.
const UNIT_TOL: f64 = 1e-6;

fn check_unit(
    field: &'static str,
    index: usize,
    v: &Unit<Vector3<f64>>,
) -> Result<(), RecordError> {
    let norm = v.norm();
    if (norm - 1.0).abs() <= UNIT_TOL {
        Ok(())
    } else {
        Err(RecordError::NotUnit { field, index, norm })
    }
}

pub(super) fn check_pose(
    field: &'static str,
    index: usize,
    x: &Isometry3<f64>,
) -> Result<(), RecordError> {
    check_vector(field, index, &x.translation.vector)?;
    let q = x.rotation.quaternion();
    q.coords
        .iter()
        .try_for_each(|&v| check_finite(field, index, v))?;
    let norm = q.norm();
    if (norm - 1.0).abs() > UNIT_TOL {
        return Err(RecordError::NotUnit { field, index, norm });
    }
    Ok(())
}

pub(super) fn check_stamp(at: Stamp) -> Result<(), RecordError> {
    if at.sim_time.is_finite() && at.sim_time >= 0.0 && at.sim_time < 1.8e10 {
        Ok(())
    } else {
        Err(RecordError::NonFinite {
            field: "stamp.sim_time",
            index: 0,
        })
    }
}

pub(super) fn check_series_name(field: &'static str, name: &str) -> Result<(), RecordError> {
    if name.is_empty() || name.contains(['/', '\\']) || name.chars().any(char::is_control) {
        Err(RecordError::InvalidName {
            field,
            name: name.into(),
            reason: "must be non-empty, without '/', '\\' or control characters",
        })
    } else {
        Ok(())
    }
}

fn check_unique(field: &'static str, names: &[String]) -> Result<(), RecordError> {
    let mut seen = std::collections::BTreeSet::new();
    for n in names {
        check_series_name(field, n)?;
        if !seen.insert(n.as_str()) {
            return Err(RecordError::InvalidName {
                field,
                name: n.clone(),
                reason: "duplicate",
            });
        }
    }
    Ok(())
}

fn positive(field: &'static str, index: usize, v: f64) -> Result<(), RecordError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(RecordError::InvalidGeometry {
            field,
            index,
            reason: "size must be finite and > 0",
        })
    }
}

pub(super) fn validate_scene(scene: &Scene) -> Result<Layout, RecordError> {
    let mesh = &scene.object;
    for (i, p) in mesh.vertices_O.iter().enumerate() {
        check_point("object.vertices_O", i, p)?;
    }
    let nv = mesh.vertices_O.len();
    for (i, t) in mesh.triangles.iter().enumerate() {
        if let Some(&v) = t.iter().find(|&&v| v as usize >= nv) {
            return Err(RecordError::IndexOutOfRange {
                field: "object.triangles",
                index: i,
                value: v as usize,
                len: nv,
            });
        }
    }
    let links: Vec<String> = scene.links.iter().map(|l| l.name.clone()).collect();
    check_unique("links", &links)?;
    for n in &links {
        if n == mcap_sink::WORLD_FRAME || n == mcap_sink::OBJECT_FRAME {
            return Err(RecordError::InvalidName {
                field: "links",
                name: n.clone(),
                reason: "reserved frame name",
            });
        }
    }
    for (i, link) in scene.links.iter().enumerate() {
        for s in &link.shapes {
            check_pose("links.shapes.X_LS", i, &s.X_LS)?;
            match s.primitive {
                Primitive::Box { half_extents } => half_extents
                    .iter()
                    .try_for_each(|&h| positive("links.shapes.half_extents", i, h))?,
                Primitive::Sphere { radius } => positive("links.shapes.radius", i, radius)?,
                Primitive::Capsule {
                    half_length,
                    radius,
                }
                | Primitive::Cylinder {
                    half_length,
                    radius,
                } => {
                    positive("links.shapes.radius", i, radius)?;
                    positive("links.shapes.half_length", i, half_length)?;
                }
            }
        }
    }
    let fingers: Vec<String> = scene.fingers.iter().map(|f| f.name.clone()).collect();
    check_unique("fingers", &fingers)?;
    for (i, f) in scene.fingers.iter().enumerate() {
        if f.tip_link >= links.len() {
            return Err(RecordError::IndexOutOfRange {
                field: "fingers.tip_link",
                index: i,
                value: f.tip_link,
                len: links.len(),
            });
        }
        check_point("fingers.p_LT", i, &f.p_LT)?;
    }
    if !(scene.fingertip_radius.is_finite() && scene.fingertip_radius >= 0.0) {
        return Err(RecordError::InvalidGeometry {
            field: "fingertip_radius",
            index: 0,
            reason: "must be finite and >= 0",
        });
    }
    check_unique("joints", &scene.joints)?;
    check_unique("tendons", &scene.tendons)?;
    for (i, r) in scene.regions.iter().enumerate() {
        if r.vertices_O.len() < 3 {
            return Err(RecordError::InvalidGeometry {
                field: "regions",
                index: i,
                reason: "a polygon needs at least 3 vertices",
            });
        }
        for p in &r.vertices_O {
            check_point("regions.vertices_O", i, p)?;
        }
        if draw::polygon_normal(&r.vertices_O).is_none() {
            return Err(RecordError::InvalidGeometry {
                field: "regions",
                index: i,
                reason: "polygon has zero area",
            });
        }
    }
    for (i, c) in scene.cones.iter().enumerate() {
        check_point("cones.apex_O", i, &c.apex_O)?;
        check_vector("cones.axis_O", i, &c.axis_O)?;
        check_unit("cones.axis_O", i, &c.axis_O)?;
        if !(c.half_angle >= 0.0 && c.half_angle < std::f64::consts::FRAC_PI_2) {
            return Err(RecordError::InvalidFriction {
                field: "cones.half_angle",
                index: i,
                mu: c.half_angle.tan(),
            });
        }
    }
    for (i, s) in scene.springs.iter().enumerate() {
        check_point("springs.tip_O", i, &s.tip_O)?;
        check_vector("springs.direction_O", i, &s.direction_O)?;
        check_unit("springs.direction_O", i, &s.direction_O)?;
        for (field, v) in [
            ("springs.stiffness", s.stiffness),
            ("springs.compression", s.compression),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(RecordError::InvalidGeometry {
                    field,
                    index: i,
                    reason: "must be finite and >= 0",
                });
            }
        }
    }
    let fixtures = validate_fixtures(scene, &links)?;
    Ok(Layout {
        links,
        fingers,
        joints: scene.joints.clone(),
        tendons: scene.tendons.clone(),
        fixtures,
    })
}

/// The fixtures' names (unique, not a frame already taken) and meshes (finite, indices in range).
fn validate_fixtures(scene: &Scene, links: &[String]) -> Result<Vec<String>, RecordError> {
    let names: Vec<String> = scene.fixtures.iter().map(|f| f.name.clone()).collect();
    check_unique("fixtures", &names)?;
    for n in &names {
        if n == mcap_sink::WORLD_FRAME || n == mcap_sink::OBJECT_FRAME || links.contains(n) {
            return Err(RecordError::InvalidName {
                field: "fixtures",
                name: n.clone(),
                reason: "a frame of that name exists",
            });
        }
    }
    for (i, f) in scene.fixtures.iter().enumerate() {
        for p in &f.vertices_X {
            check_point("fixtures.vertices_X", i, p)?;
        }
        let nv = f.vertices_X.len();
        if let Some(&v) = f.triangles.iter().flatten().find(|&&v| v as usize >= nv) {
            return Err(RecordError::IndexOutOfRange {
                field: "fixtures.triangles",
                index: i,
                value: v as usize,
                len: nv,
            });
        }
    }
    Ok(names)
}

pub(super) fn validate_frame(layout: &Layout, f: &StepFrame<'_>) -> Result<(), RecordError> {
    check_stamp(f.stamp)?;
    check_pose("X_WO", 0, &f.X_WO)?;
    check_len("X_WL", layout.links.len(), f.X_WL.len())?;
    for (i, x) in f.X_WL.iter().enumerate() {
        check_pose("X_WL", i, x)?;
    }
    check_len("joint_angles", layout.joints.len(), f.joint_angles.len())?;
    check_all_finite("joint_angles", f.joint_angles)?;
    check_len(
        "tendon_tensions",
        layout.tendons.len(),
        f.tendon_tensions.len(),
    )?;
    check_all_finite("tendon_tensions", f.tendon_tensions)?;
    for (i, c) in f.contacts.iter().enumerate() {
        if c.finger >= layout.fingers.len() {
            return Err(RecordError::IndexOutOfRange {
                field: "contacts.finger",
                index: i,
                value: c.finger,
                len: layout.fingers.len(),
            });
        }
        check_point("contacts.p_WC", i, &c.p_WC)?;
        check_vector("contacts.n_W", i, &c.n_W)?;
        check_unit("contacts.n_W", i, &c.n_W)?;
        check_vector("contacts.f_W", i, &c.f_W)?;
        if !(c.mu.is_finite() && c.mu >= 0.0) {
            return Err(RecordError::InvalidFriction {
                field: "contacts.mu",
                index: i,
                mu: c.mu,
            });
        }
        check_finite("contacts.slip", i, c.slip)?;
    }
    if let Some(w) = &f.restoring {
        check_vector("restoring.force", 0, &w.force)?;
        check_vector("restoring.moment", 0, &w.moment)?;
    }
    for (i, s) in f.springs.iter().enumerate() {
        check_point("springs.tip_W", i, &s.tip_W)?;
        check_vector("springs.direction_W", i, &s.direction_W)?;
        check_unit("springs.direction_W", i, &s.direction_W)?;
        if !(s.length.is_finite() && s.length >= 0.0) {
            return Err(RecordError::InvalidGeometry {
                field: "springs.length",
                index: i,
                reason: "must be finite and >= 0",
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::super::tests::{out_dir, read_mcap, scene};
    use super::super::*;

    #[test]
    fn bad_input_is_rejected_by_field_and_logs_nothing() {
        let dir = out_dir("bad_input");
        let cfg = RecordConfig {
            decimation: 1,
            ..RecordConfig::new(&*dir, "bad")
        };
        let sc = scene();
        let mut rec = Recorder::new(cfg, &sc).expect("recorder");
        let at = Stamp::new(0, 0.0);
        let links = [Isometry3::identity(); 3];
        let joints = [0.0; 3];
        let tendons = [0.0; 2];
        let good = StepFrame {
            X_WL: &links,
            joint_angles: &joints,
            tendon_tensions: &tendons,
            ..StepFrame::new(at, Isometry3::identity())
        };
        let contact = ContactSample {
            finger: 0,
            p_WC: Point3::origin(),
            n_W: Unit::new_normalize(Vector3::x()),
            f_W: -Vector3::x(),
            mu: 0.5,
            slip: 0.0,
        };
        let nan_pose = Isometry3::translation(f64::NAN, 0.0, 0.0);
        let r = rec.step(&StepFrame {
            X_WO: nan_pose,
            ..good
        });
        assert!(
            matches!(
                r,
                Err(RecordError::NonFinite {
                    field: "X_WO",
                    index: 0
                })
            ),
            "{r:?}"
        );
        let r = rec.step(&StepFrame {
            X_WL: &links[..2],
            ..good
        });
        assert!(
            matches!(
                r,
                Err(RecordError::LengthMismatch {
                    field: "X_WL",
                    expected: 3,
                    got: 2
                })
            ),
            "{r:?}"
        );
        let bad_finger = [ContactSample {
            finger: 2,
            ..contact
        }];
        let r = rec.step(&StepFrame {
            contacts: &bad_finger,
            ..good
        });
        assert!(
            matches!(
                r,
                Err(RecordError::IndexOutOfRange {
                    field: "contacts.finger",
                    value: 2,
                    len: 2,
                    ..
                })
            ),
            "{r:?}"
        );
        let bad_mu = [
            contact,
            ContactSample {
                mu: -0.1,
                ..contact
            },
        ];
        let r = rec.step(&StepFrame {
            contacts: &bad_mu,
            ..good
        });
        assert!(
            matches!(r, Err(RecordError::InvalidFriction { index: 1, .. })),
            "{r:?}"
        );
        let bad_normal = [ContactSample {
            n_W: Unit::new_unchecked(Vector3::new(2.0, 0.0, 0.0)),
            ..contact
        }];
        let r = rec.step(&StepFrame {
            contacts: &bad_normal,
            ..good
        });
        assert!(
            matches!(
                r,
                Err(RecordError::NotUnit {
                    field: "contacts.n_W",
                    ..
                })
            ),
            "{r:?}"
        );
        let r = rec.scalar(at, "a/b", 1.0);
        assert!(
            matches!(
                r,
                Err(RecordError::InvalidName {
                    field: "scalar",
                    ..
                })
            ),
            "{r:?}"
        );
        let r = rec.eigenvalues(at, "K", &[1.0, 2.0], &[1.0]);
        assert!(
            matches!(
                r,
                Err(RecordError::LengthMismatch {
                    field: "measured",
                    ..
                })
            ),
            "{r:?}"
        );
        let r = rec.report("x", "{not json");
        assert!(matches!(r, Err(RecordError::ReportJson { .. })), "{r:?}");
        let r = rec.stiffness_ellipsoid(at, "zero", &Matrix6::zeros(), Point3::origin(), 0.01);
        assert!(
            matches!(r, Err(RecordError::InvalidGeometry { field: "K", .. })),
            "{r:?}"
        );
        let r = rec.phase(Stamp::new(0, f64::NAN), "p", PhaseKind::Setup);
        assert!(
            matches!(
                r,
                Err(RecordError::NonFinite {
                    field: "stamp.sim_time",
                    ..
                })
            ),
            "{r:?}"
        );
        assert!(rec.step(&good).expect("good frame"));
        let files = rec.finish().expect("finish");
        let (counts, _) = read_mcap(files.mcap.as_ref().expect("mcap"));
        assert_eq!(
            counts.values().sum::<u64>(),
            1 + 4 + 1 + 1 + 1 + 1 + 1,
            "only the good step: {counts:?}"
        );

        // Scene and config errors.
        let mut dup = scene();
        dup.links[2].name = "palm".into();
        let r = Recorder::new(RecordConfig::new(&*dir, "dup"), &dup);
        assert!(
            matches!(
                r,
                Err(RecordError::InvalidName {
                    field: "links",
                    reason: "duplicate",
                    ..
                })
            ),
            "{r:?}"
        );
        let mut reserved = scene();
        reserved.links[0].name = "world".into();
        let r = Recorder::new(RecordConfig::new(&*dir, "res"), &reserved);
        assert!(
            matches!(r, Err(RecordError::InvalidName { field: "links", .. })),
            "{r:?}"
        );
        let mut tri = scene();
        tri.object.triangles.push([0, 1, 8]);
        let r = Recorder::new(RecordConfig::new(&*dir, "tri"), &tri);
        assert!(
            matches!(
                r,
                Err(RecordError::IndexOutOfRange {
                    field: "object.triangles",
                    value: 8,
                    len: 8,
                    ..
                })
            ),
            "{r:?}"
        );
        let mut flat = scene();
        flat.regions[0].vertices_O.truncate(2);
        let r = Recorder::new(RecordConfig::new(&*dir, "flat"), &flat);
        assert!(
            matches!(
                r,
                Err(RecordError::InvalidGeometry {
                    field: "regions",
                    index: 0,
                    ..
                })
            ),
            "{r:?}"
        );
        let r = Recorder::new(
            RecordConfig {
                decimation: 0,
                ..RecordConfig::new(&*dir, "d0")
            },
            &sc,
        );
        assert!(
            matches!(
                r,
                Err(RecordError::InvalidConfig {
                    field: "decimation",
                    ..
                })
            ),
            "{r:?}"
        );
        let r = Recorder::new(RecordConfig::new(&*dir, "../escape"), &sc);
        assert!(
            matches!(r, Err(RecordError::InvalidName { field: "name", .. })),
            "{r:?}"
        );
        assert!(
            !dir.join("dup.mcap").exists(),
            "a rejected scene creates no file"
        );
    }
}
