//! Input files other than the scenario (graspbench issue 13, part B): meshes and the hand's
//! URDF and tendon files get the scenario's treatment.
//!
//! - A noisy mesh — a cube given as each corner repeated 40 times with 1e-13 m jitter, as
//!   scanned or exported meshes are — was rejected (`merged face 0 is not a disk`); its
//!   near-duplicate vertices are now welded before the hull, giving the clean cube's faces.
//! - A bad URDF value (a NaN joint origin) was not caught at load and surfaced as "the mass
//!   matrix at the touch posture is not positive definite"; it is now an input error naming
//!   the URDF's path, line, the joint and the value.
//! - A mesh path that is a directory said "no such file".

use graspbench::harness::{RunOptions, run_scenario, setup::build_object};
use graspbench::scenario::Scenario;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gb_input_files_{}_{tag}", std::process::id()));
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

fn cube_src() -> String {
    std::fs::read_to_string(root().join("scenarios/cube.ron")).expect("cube.ron")
}

/// cube.ron with its object replaced by a mesh.
fn with_mesh(path: &Path, scale: f64) -> Scenario {
    let src = cube_src().replace(
        "shape: Cube(side: 0.04),",
        &format!(
            "shape: Mesh(path: {:?}, scale: {scale:?}),",
            path.display().to_string()
        ),
    );
    Scenario::from_str(&src, &root().join("scenarios/cube_mesh.ron")).expect("mesh scenario")
}

#[test]
fn a_noisy_mesh_gives_the_clean_cubes_named_faces() {
    // 8 corners of a 4 cm cube × 40 copies, each off by a deterministic pseudo-random jitter
    // of up to 1e-13 m per axis (a 64-bit LCG, Knuth's MMIX constants).
    let mut state: u64 = 0x2545_f491_4f6c_dd1d;
    let mut jitter = || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0) * 1e-13
    };
    let mut obj = String::from("# noisy cube: 8 corners x 40 copies, 1e-13 m jitter\n");
    for copy in 0..40 {
        for i in 0..8 {
            let c = |bit: usize| if i & bit == 0 { -0.02 } else { 0.02 };
            let _ = copy;
            obj.push_str(&format!(
                "v {:.17e} {:.17e} {:.17e}\n",
                c(1) + jitter(),
                c(2) + jitter(),
                c(4) + jitter()
            ));
        }
    }
    let dir = temp_dir("noisy");
    let noisy_path = dir.join("noisy_cube.obj");
    std::fs::write(&noisy_path, obj).expect("write obj");
    let noisy = build_object(&with_mesh(&noisy_path, 1.0).shape)
        .unwrap_or_else(|e| panic!("the noisy cube must load: {e}"));
    let clean_path = root().join("tests/fixtures/meshes/cube40mm.obj");
    let clean = build_object(&with_mesh(&clean_path, 0.001).shape).expect("clean cube");
    std::fs::remove_dir_all(&dir).ok();
    let faces = |o: &graspbench::harness::setup::Object| {
        let mut f: Vec<(String, [f64; 3])> = o
            .poly
            .faces()
            .iter()
            .map(|f| {
                let n = f.normal();
                (f.name().unwrap_or("?").to_string(), [n.x, n.y, n.z])
            })
            .collect();
        f.sort_by(|a, b| a.0.cmp(&b.0));
        f
    };
    let (a, b) = (faces(&noisy), faces(&clean));
    assert_eq!(noisy.poly.vertices().len(), 8, "welded corners");
    assert_eq!(
        a.iter().map(|f| &f.0).collect::<Vec<_>>(),
        b.iter().map(|f| &f.0).collect::<Vec<_>>(),
        "face names"
    );
    for ((name, n), (_, m)) in a.iter().zip(&b) {
        let d = (0..3).map(|k| (n[k] - m[k]).abs()).fold(0.0, f64::max);
        assert!(d < 1e-9, "face {name}: normal {n:?} vs clean {m:?} ({d:e})");
    }
    let dv = (noisy.poly.volume() - clean.poly.volume()).abs() / clean.poly.volume();
    assert!(dv < 1e-9, "volume differs by {dv:e} (relative)");
}

#[test]
fn a_nan_joint_origin_is_an_input_error_naming_file_line_joint_and_value() {
    let urdf =
        std::fs::read_to_string(root().join("assets/hand/graspbench_hand.urdf")).expect("urdf");
    let from = r#"<origin xyz="0 0 0.015" rpy="0 0 0"/>"#;
    let k = urdf.find(from).expect("finger0_flex1 origin in the URDF");
    let line = urdf[..k].matches('\n').count() + 1;
    let dir = temp_dir("nan_origin");
    let bad = dir.join("nan.urdf");
    std::fs::write(
        &bad,
        urdf.replacen(from, r#"<origin xyz="0 0 NaN" rpy="0 0 0"/>"#, 1),
    )
    .expect("write urdf");
    let src = cube_src().replace(
        "    contact:",
        &format!(
            "    hand: (urdf: {:?}, tendons: \"assets/hand/graspbench_hand.tendons.ron\"),\n    contact:",
            bad.display().to_string()
        ),
    );
    let scn = Scenario::from_str(&src, &root().join("scenarios/cube.ron")).expect("valid scenario");
    let opts = RunOptions {
        quick: true,
        no_sim: true,
        seed: 0,
        region_samples: 0,
    };
    let e = run_scenario(&scn, &opts, &mut ()).expect_err("a NaN origin must be rejected");
    std::fs::remove_dir_all(&dir).ok();
    let msg = graspbench::cli::error_chain(&e);
    for want in [
        format!("{}:{line}:", bad.display()),
        "joint `finger0_flex1`".into(),
        "<origin>".into(),
        "xyz = [0, 0, NaN]".into(),
        "finite".into(),
    ] {
        assert!(msg.contains(&want), "expected `{want}` in: {msg}");
    }
    assert!(!msg.contains("positive definite"), "{msg}");
}

#[test]
fn a_mesh_path_that_is_a_directory_says_so() {
    let src = cube_src().replace(
        "shape: Cube(side: 0.04),",
        r#"shape: Mesh(path: "../tests/fixtures/meshes"),"#,
    );
    let msg = Scenario::from_str(&src, &root().join("scenarios/cube_mesh.ron"))
        .expect_err("a directory is not a mesh")
        .to_string();
    assert!(
        msg.contains("cube_mesh.ron:")
            && msg.contains("object.shape.path")
            && msg.contains("is a directory"),
        "{msg}"
    );
    assert!(!msg.contains("no such file"), "{msg}");
}
