//! `points: Auto` end to end (graspbench issue 14): on every primitive shape the scenario format
//! has, the grasp search finds a force-closure grasp the hand reaches, chooses the object's
//! pose, and the executed grasp holds and measures within the scenario's tolerance of the full
//! model.

use graspbench::harness::{RunOptions, run_scenario};
use graspbench::report::Report;
use graspbench::scenario::Scenario;
use std::path::Path;

const QUICK: RunOptions = RunOptions {
    quick: true,
    no_sim: false,
    seed: 0,
};

/// A scenario with `shape`, friction `mu`, an `Auto` grasp and no object pose.
fn auto_scenario(shape: &str, mu: f64, points: &str) -> String {
    format!(
        r#"(
    name: "auto",
    object: (shape: {shape}, mass: 0.05),
    contact: (model: HardFinger, mu: {mu}),
    grasps: [(label: "auto", points: {points}, internal_force: 3.0,
              springs: PerContact(k_normal: 1000.0, k_tangent: 1000.0))],
    protocols: (
        stiffness: Some((translation: [2e-5], rotation: [4e-4], ramp_s: 0.05, settle_s: 0.1, average_s: 0.05)),
        stability: Some((translation: 2e-4, rotation: 4e-3, observe_s: 0.3, doublings: 4)),
    ),
)"#
    )
}

fn run(src: &str) -> Report {
    let scn =
        Scenario::from_str(src, Path::new("scenarios/auto.ron")).unwrap_or_else(|e| panic!("{e}"));
    run_scenario(&scn, &QUICK, &mut ()).unwrap_or_else(|e| panic!("{e}"))
}

/// Every primitive: found, force closure, executed, held, measured.
#[test]
fn auto_grasps_every_primitive() {
    let shapes = [
        "Cube(side: 0.04)",
        "Box(size: (0.05, 0.035, 0.04))",
        "SquarePeg(side: 0.03, length: 0.06)",
        "Prism(sides: 6, circumradius: 0.025, height: 0.05)",
        "Tetrahedron(edge: 0.06)",
        "TriangularPrism(edge: 0.05, height: 0.04)",
        "TriangularRing(outer_edge: 0.1, inner_edge: 0.06, height: 0.04)",
        "Points(points: [(0.02, 0.0, 0.0), (-0.02, 0.0, 0.0), (0.0, 0.022, 0.0), (0.0, -0.018, 0.0), (0.0, 0.0, 0.025), (0.0, 0.0, -0.02), (0.012, 0.012, 0.012), (-0.012, -0.012, 0.012)])",
    ];
    let mut failures = Vec::new();
    for shape in shapes {
        let report = run(&auto_scenario(shape, 0.8, "Auto"));
        let search = &report.searches[0];
        if search.verdict != "found" || !report.failures.is_empty() {
            failures.push(format!(
                "{shape}: {} {:?} {:#?}",
                search.verdict, search.reason, report.failures
            ));
            continue;
        }
        let g = &report.grasps[0];
        assert_eq!(g.force_closure.verdict, "force_closure", "{shape}");
        assert!(g.measured.is_some(), "{shape}: measured");
        let executed: Vec<_> = search
            .candidates
            .iter()
            .filter(|c| c.status == "executed")
            .collect();
        assert_eq!(executed.len(), 1, "{shape}");
        assert_eq!(executed[0].executed_as.as_deref(), Some("auto"));
        assert!(executed[0].X_HO.is_some(), "{shape}: the pose is chosen");
        // Ranked by region radius: every rejected candidate before it ranks at least as high.
        for w in search.candidates.windows(2) {
            assert!(w[0].min_radius >= w[1].min_radius, "{shape}: ranking");
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// Without friction no three-finger spatial grasp exists: a verdict saying why, a failed
/// report (exit 1 from the binary), not an input error.
#[test]
fn auto_frictionless_is_a_verdict() {
    let src = auto_scenario("Cube(side: 0.04)", 0.8, "Auto")
        .replace("model: HardFinger, mu: 0.8", "model: Frictionless")
        .replace("k_tangent: 1000.0", "k_tangent: 0.0");
    let report = run(&src);
    assert_eq!(report.searches[0].verdict, "no_grasp");
    let reason = report.searches[0].reason.as_deref().unwrap_or_default();
    assert!(reason.contains("7 point contacts"), "{reason}");
    assert!(!report.pass);
    assert!(
        report.failures[0].contains("no grasp found"),
        "{:?}",
        report.failures
    );
}

/// Bad spellings of `Auto` and bad candidate counts are input errors with the field and its
/// line.
#[test]
fn auto_bad_input_names_the_field() {
    for (points, field) in [
        ("Autox", "grasps[0].points"),
        ("Auto(candidates: 0)", "grasps[0].points.candidates"),
        ("Auto(candidates: 17)", "grasps[0].points.candidates"),
        ("Auto(candidatez: 2)", "grasps[0].points"),
        ("Foo(candidates: 2)", "grasps[0].points"),
    ] {
        let src = auto_scenario("Cube(side: 0.04)", 0.8, points);
        let e = Scenario::from_str(&src, Path::new("scenarios/auto.ron"))
            .expect_err(points)
            .to_string();
        assert!(e.contains("auto.ron:5:"), "{points}: {e}");
        assert!(e.contains(field), "{points}: {e}");
    }
    // A placed grasp beside an Auto one needs the object's pose.
    let src = auto_scenario("Cube(side: 0.04)", 0.8, "Auto").replace(
        r#"springs: PerContact(k_normal: 1000.0, k_tangent: 1000.0))],"#,
        r#"springs: PerContact(k_normal: 1000.0, k_tangent: 1000.0)),
              (label: "placed", points: [(face: "+x"), (face: "+y"), (face: "-x")], internal_force: 3.0,
               springs: PerContact(k_normal: 1000.0, k_tangent: 1000.0))],"#,
    );
    let e = Scenario::from_str(&src, Path::new("auto.ron"))
        .expect_err("placed needs a pose")
        .to_string();
    assert!(e.contains("object.pose"), "{e}");
}
