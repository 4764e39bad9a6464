use super::*;

fn write_sweep(name: &str, body: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "graspbench-sweep-unit-{}-{name}",
        std::process::id()
    ));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(format!("{name}.ron"));
    std::fs::write(&p, body).unwrap();
    p
}

fn load(name: &str, body: &str) -> Result<Sweep, SweepError> {
    Sweep::load(&write_sweep(name, body))
}

#[test]
fn a_grid_runs_the_first_axis_slowest() {
    let s = load(
        "grid",
        r#"(name: "grid", base: "cube", axes: [
            (path: "contact.mu", values: List([0.5, 0.8])),
            (path: "grasps[0].internal_force", values: Linspace(from: 1.0, to: 3.0, n: 3)),
        ])"#,
    )
    .unwrap();
    assert_eq!(s.count(), 6);
    let labels: Vec<String> = (0..6)
        .map(|i| {
            let p = s.point(i);
            format!("{}/{}", p.values[0].label, p.values[1].label)
        })
        .collect();
    assert_eq!(
        labels,
        ["0.5/1", "0.5/2", "0.5/3", "0.8/1", "0.8/2", "0.8/3"]
    );
    let geo = load(
        "geo",
        r#"(name: "geo", base: "cube", axes: [
            (path: "control.stiffness_scale", values: Geomspace(from: 0.25, to: 4.0, n: 5)),
        ])"#,
    )
    .unwrap();
    let labels: Vec<String> = (0..5)
        .map(|i| geo.point(i).values[0].label.clone())
        .collect();
    assert_eq!(labels, ["0.25", "0.5", "1", "2", "4"]);
    // The values reach the scenario.
    let scn = s.scenario(&s.point(5)).unwrap();
    assert_eq!(scn.grasps[0].internal_force, 3.0);
    match scn.contact {
        crate::contact::ContactModel::HardFinger { mu } => assert_eq!(mu, 0.8),
        other => panic!("{other:?}"),
    }
    s.validate_points().unwrap();
}

#[test]
fn the_base_scenario_round_trips_unchanged() {
    // A sweep point with the base's own values is the base scenario, field for field.
    for name in ["cube", "pegs", "triangle_ring", "duck"] {
        let base = Scenario::load(&Scenario::resolve(name).unwrap()).unwrap();
        let src = std::fs::read_to_string(&base.path).unwrap();
        let tree = Scenario::file_tree(&src, &base.path).unwrap();
        let again = Scenario::from_tree(&tree, &base.path).unwrap();
        assert_eq!(format!("{base:?}"), format!("{again:?}"), "{name}");
    }
}

#[test]
fn random_points_are_deterministic_and_in_range() {
    let body = r#"(name: "rnd", base: "cube", seed: 7, sampling: Random(samples: 50), axes: [
        (path: "contact.mu", values: Uniform(from: 0.3, to: 0.9)),
        (path: "grasps[0].internal_force", values: LogUniform(from: 0.5, to: 4.0)),
        (path: "control.servo_rate_hz", values: List([500, 1000])),
    ])"#;
    let a = load("rnd", body).unwrap();
    let b = load("rnd", body).unwrap();
    for i in (0..50).rev() {
        let (p, q) = (a.point(i), b.point(i));
        assert_eq!(p, q);
        let mu = p.values[0].number.unwrap();
        let f = p.values[1].number.unwrap();
        assert!(
            (0.3..=0.9).contains(&mu) && (0.5..=4.0).contains(&f),
            "{p:?}"
        );
        assert_eq!(p.seed, 7 + i);
    }
    assert_ne!(a.point(0).values, a.point(1).values);
    // Another seed, other draws.
    let c = load("rnd2", &body.replace("seed: 7", "seed: 8")).unwrap();
    assert_ne!(a.point(0).values, c.point(0).values);
}

#[test]
fn bad_sweeps_name_the_field() {
    let cases = [
        (
            r#"(name: "x", base: "cube", axes: [(path: "contct.mu", values: List([1.0]))])"#,
            "axes[0].path",
            "contct",
        ),
        (
            r#"(name: "x", base: "cube", axes: [(path: "contact.mu", values: Uniform(from: 0.1, to: 0.2))])"#,
            "axes[0].values",
            "Random",
        ),
        (
            r#"(name: "x", base: "cube", axes: [(path: "contact.mu", values: Linspace(from: 0.1, to: 0.2, n: 0))])"#,
            "axes[0].values",
            "`n`",
        ),
        (
            r#"(name: "x", base: "cube", axes: [(path: "contact.mu", values: Geomspace(from: -1.0, to: 2.0, n: 3))])"#,
            "axes[0].values",
            "one sign",
        ),
        (
            r#"(name: "x", base: "cube", axes: [])"#,
            "axes",
            "at least one",
        ),
        (
            r#"(name: "x", base: "cube", axes: [(path: "contact.mu", values: List([1.0])), (path: "contact.mu", values: List([2.0]))])"#,
            "axes[1].path",
            "already",
        ),
        (
            r#"(name: "x", base: "no_such_scenario", axes: [(path: "contact.mu", values: List([1.0]))])"#,
            "base",
            "no_such_scenario",
        ),
        (
            r#"(name: "../x", base: "cube", axes: [(path: "contact.mu", values: List([1.0]))])"#,
            "name",
            "folder",
        ),
        (
            r#"(name: "x", base: "cube", axes: [(path: "object.shape", values: Meshes(folder: "nowhere"))])"#,
            "axes[0].values",
            "nowhere",
        ),
    ];
    for (i, (body, field, says)) in cases.iter().enumerate() {
        match load(&format!("bad{i}"), body) {
            Err(SweepError::Invalid {
                field: f, message, ..
            }) => {
                assert_eq!(f, *field, "{body}: {message}");
                assert!(message.contains(says), "{body}: {message}");
            }
            other => panic!("{body}: {other:?}"),
        }
    }
    assert!(matches!(
        load(
            "badparse",
            r#"(name: "x", base: "cube", axes: [(pth: "a", values: List([1]))])"#
        ),
        Err(SweepError::Parse { line: 1, .. })
    ));
}

#[test]
fn an_invalid_point_names_its_axis_and_value() {
    let s = load(
        "badpoint",
        r#"(name: "badpoint", base: "cube", axes: [
            (path: "control.servo_rate_hz", values: List([1000, 20])),
            (path: "contact.mu", values: List([0.5, "high"])),
        ])"#,
    )
    .unwrap();
    let e = s.validate_points().unwrap_err();
    let msg = e.to_string();
    assert!(
        matches!(e, SweepError::Point { index: 1, .. })
            && msg.contains("contact.mu = high")
            && msg.contains("contact.mu"),
        "{msg}"
    );
    let e = s.scenario(&s.point(2)).unwrap_err().to_string();
    assert!(
        e.contains("control.servo_rate_hz = 20") && e.contains("servo_rate_hz"),
        "{e}"
    );
}

#[test]
fn a_mesh_folder_is_an_axis_of_shapes() {
    let folder = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/meshes");
    let body = format!(
        r#"(name: "meshes", base: "duck", axes: [(path: "object.shape", values: Meshes(folder: "{}", scale: 0.001))])"#,
        folder.display()
    );
    let s = load("meshes", &body).unwrap();
    let labels: Vec<String> = (0..s.count())
        .map(|i| s.point(i).values[0].label.clone())
        .collect();
    assert!(
        labels.len() >= 3 && labels.windows(2).all(|w| w[0] < w[1]),
        "{labels:?}"
    );
    for i in 0..s.count() {
        let scn = s.scenario(&s.point(i)).unwrap();
        assert!(
            matches!(scn.shape, crate::scenario::Shape::Points { .. }),
            "{:?}",
            labels[i as usize]
        );
    }
}
