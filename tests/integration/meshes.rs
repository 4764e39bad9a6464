//! The shipped meshes (`assets/meshes/`) are usable objects: each loads through a scenario's
//! `Mesh(path: …)`, its hull has more face planes than the old 128-plane erosion limit, and the
//! simulator builds its rounded collider and steps with it.

use graspbench::geometry::{Polyhedron, eroded_hull_vertices, hull_planes, readable_face_names};
use graspbench::scenario::{Scenario, Shape};
use graspbench::sim::{ArticulationSpec, LinkSpec, ObjectSpec, Sim, SimConfig};
use nalgebra::{Isometry3, Matrix3, Point3, Vector3};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Every `.obj` under `assets/meshes/`, sorted.
fn shipped_meshes() -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(root().join("assets/meshes"))
        .expect("assets/meshes")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "obj"))
        .collect();
    files.sort();
    files
}

/// `scenarios/cube.ron` with its cube replaced by `mesh` (millimetres), grasp points given by
/// readable face names.
fn mesh_scenario(mesh: &Path) -> Scenario {
    let src = std::fs::read_to_string(root().join("scenarios/cube.ron")).expect("cube.ron");
    let rel = format!(
        "../assets/meshes/{}",
        mesh.file_name().expect("name").display()
    );
    let text = src.replace(
        "shape: Cube(side: 0.04),",
        &format!(r#"shape: Mesh(path: "{rel}", scale: 0.001),"#),
    );
    assert_ne!(text, src, "cube.ron changed: update this test");
    Scenario::from_str(&text, &root().join("scenarios/mesh.ron"))
        .unwrap_or_else(|e| panic!("{}: {e}", mesh.display()))
}

fn palm_only() -> ArticulationSpec {
    let palm = LinkSpec {
        name: "palm".into(),
        mass: 0.5,
        com_L: Point3::origin(),
        inertia_L: Matrix3::from_diagonal_element(1e-3),
        shapes: vec![],
        finger: None,
        is_fingertip: false,
    };
    ArticulationSpec {
        links: vec![palm],
        joints: vec![],
    }
}

#[test]
fn every_shipped_mesh_loads_and_gets_a_rounded_collider() {
    let meshes = shipped_meshes();
    assert!(meshes.len() >= 3, "{meshes:?}");
    let cfg = SimConfig::default();
    for mesh in &meshes {
        let what = mesh.display();
        let scn = mesh_scenario(mesh);
        let Shape::Points { points } = &scn.shape else {
            panic!("{what}: a mesh validates into Points");
        };
        let pts: Vec<Vector3<f64>> = points.iter().map(|p| p.coords).collect();
        let poly = Polyhedron::from_points(&pts).unwrap_or_else(|e| panic!("{what}: {e}"));
        let extent = poly
            .vertices()
            .iter()
            .fold(Vector3::repeat(f64::NEG_INFINITY), |a, v| a.sup(v))
            - poly
                .vertices()
                .iter()
                .fold(Vector3::repeat(f64::INFINITY), |a, v| a.inf(v));
        assert!(
            extent.max() <= 0.07 && extent.min() >= 0.02,
            "{what}: extents {extent:?} m, not hand-sized"
        );
        let planes = hull_planes(poly.vertices()).expect("planes").len();
        assert!(
            (129..=300).contains(&planes),
            "{what}: {planes} face planes, want 129–300"
        );
        let eroded =
            eroded_hull_vertices(poly.vertices(), cfg.round_radius).expect("erodes for rounding");
        assert!(
            eroded.len() >= planes / 2,
            "{what}: {} eroded vertices",
            eroded.len()
        );
        // Names: one per face, distinct, the six axis names among them where a face has one.
        let names = readable_face_names(&poly);
        let mut distinct = names.clone();
        distinct.sort();
        distinct.dedup();
        assert_eq!(
            distinct.len(),
            names.len(),
            "{what}: repeated names {names:?}"
        );
        eprintln!("{what}: {planes} planes; first faces: {:?}", &names[..10]);
        // The simulator builds the rounded collider and steps.
        let mp = poly.mass_properties();
        let density = 500.0;
        let object = ObjectSpec {
            vertices_O: poly.vertices().iter().map(|v| Point3::from(*v)).collect(),
            X_WO: Isometry3::translation(0.0, 0.0, 0.2),
            mass: mp.mass(density),
            com_O: Point3::from(mp.centroid),
            inertia_O: mp.inertia(density),
            pieces_O: vec![],
        };
        let mut sim = Sim::new(cfg.clone(), &palm_only(), Isometry3::identity(), &object)
            .unwrap_or_else(|e| panic!("{what}: {e}"));
        sim.step().unwrap_or_else(|e| panic!("{what}: {e}"));
    }
}
