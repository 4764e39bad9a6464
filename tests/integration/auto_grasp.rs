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
    region_samples: 0,
};

/// A scenario with `shape`, friction `mu`, an `Auto` grasp, no object pose, the stiffness
/// protocol and no stability protocol.
fn auto_scenario(shape: &str, mu: f64, points: &str) -> String {
    with_stability(shape, mu, points, "None")
}

/// [`auto_scenario`] with a stability protocol (`Some((…))`, or `None`).
fn with_stability(shape: &str, mu: f64, points: &str, stability: &str) -> String {
    format!(
        r#"(
    name: "auto",
    object: (shape: {shape}, mass: 0.05),
    contact: (model: HardFinger, mu: {mu}),
    grasps: [(label: "auto", points: {points}, internal_force: 3.0,
              springs: PerContact(k_normal: 1000.0, k_tangent: 1000.0))],
    protocols: (
        stiffness: Some((translation: [2e-5], rotation: [4e-4], ramp_s: 0.05, settle_s: 0.1, average_s: 0.05)),
        stability: {stability},
    ),
)"#
    )
}

fn run(src: &str) -> Report {
    let scn =
        Scenario::from_str(src, Path::new("scenarios/auto.ron")).unwrap_or_else(|e| panic!("{e}"));
    run_scenario(&scn, &QUICK, &mut ()).unwrap_or_else(|e| panic!("{e}"))
}

/// Every primitive: found, force closure, executed, held, and the measured K̃ within the
/// scenario's tolerance of the full model (the stiffness protocol's pass criterion). The
/// release protocol is not part of this test: whether a grasp returns from a given release
/// amplitude within the observation window depends on the grasp's softest mode, not on the
/// search (the shipped mesh scenarios run it).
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
        let report = run(&auto_scenario(shape, 1.0, "Auto"));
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

/// A regular tetrahedron with μ = 0.8: every triple's regions exist (μ > tan 35.26°), but the
/// squeeze alone needs 88% of a cone: rejected for want of a friction reserve, with the reason.
#[test]
fn auto_without_friction_reserve_is_no_grasp() {
    let report = run(&auto_scenario("Tetrahedron(edge: 0.06)", 0.8, "Auto"));
    let s = &report.searches[0];
    assert_eq!(s.verdict, "no_grasp");
    assert_eq!(s.candidates.len(), 4, "all four face triples tried");
    for c in &s.candidates {
        let why = c.reason.as_deref().unwrap_or_default();
        assert!(why.contains("of a friction cone"), "{why}");
    }
    assert!(!report.pass);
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

/// Thesis §1.3: any placement inside the independent regions is a force-closure grasp. Six
/// placements across the regions of the chosen candidate (rims and interiors), each executed:
/// all force closure, all return after release, all measured within tolerance. On a cube and on
/// a mesh (the shipped duck).
#[test]
fn region_samples_all_hold() {
    let opts = RunOptions {
        region_samples: 6,
        ..QUICK
    };
    let cube = with_stability(
        "Cube(side: 0.04)",
        0.8,
        "Auto",
        "Some((translation: 2e-4, rotation: 2e-3, observe_s: 0.3, doublings: 0))",
    );
    let cube = Scenario::from_str(&cube, Path::new("scenarios/auto.ron")).expect("cube");
    let duck = Scenario::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/duck.ron"))
        .expect("duck");
    for scn in [cube, duck] {
        let report = run_scenario(&scn, &opts, &mut ()).unwrap_or_else(|e| panic!("{e}"));
        let samples = &report.searches[0].region_samples;
        assert_eq!(samples.len(), 6, "{}", scn.name);
        assert!(
            samples.iter().any(|r| r.rho.iter().all(|&x| x == 1.0)),
            "rims sampled"
        );
        for r in samples {
            assert_eq!(r.force_closure, "force_closure", "{}: {r:?}", scn.name);
            assert_eq!(r.returned, Some(true), "{}: {r:?}", scn.name);
            assert!(r.pass, "{}: {r:?}: {:#?}", scn.name, report.failures);
        }
        assert!(report.pass, "{}: {:#?}", scn.name, report.failures);
        assert_eq!(report.grasps.len(), 7, "the candidate and its samples");
    }
}
