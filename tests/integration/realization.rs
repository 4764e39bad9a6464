//! The stiffness you ask for (issue 15): Nguyen's model in its own regime, and the hand-aware
//! realization end to end.

use super::scenarios::{QUICK, root};
use graspbench::harness::run_scenario;
use graspbench::scenario::Scenario;
use std::path::{Path, PathBuf};

/// The shipped hand with 0.5 mm fingertip spheres (collision only), written to a temporary
/// directory; returns its path.
fn point_tip_hand() -> PathBuf {
    let urdf = std::fs::read_to_string(root().join("assets/hand/graspbench_hand.urdf")).unwrap();
    // Only the tip collisions: `<collision name="fingerN_tip">` … `<sphere radius="0.008"/>`.
    let mut out = String::new();
    let mut in_tip = false;
    for line in urdf.lines() {
        if line.contains("<collision") {
            in_tip = line.contains("_tip\"");
        }
        let l = if in_tip && line.contains("<sphere radius=\"0.008\"/>") {
            line.replace("0.008", "0.0005")
        } else {
            line.to_string()
        };
        if line.contains("</collision>") {
            in_tip = false;
        }
        out.push_str(&l);
        out.push('\n');
    }
    assert_eq!(
        out.matches("radius=\"0.0005\"").count(),
        3,
        "three tips resized"
    );
    let dir = std::env::temp_dir().join(format!("graspbench-point-tip-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("point_tip_hand.urdf");
    std::fs::write(&path, out).unwrap();
    path
}

/// A shipped scenario on the point-tip hand with the thesis mapping (Eq. 3.14 with the
/// Cutkosky–Kao term), only the stiffness protocol, finger links not colliding (a 0.5 mm tip
/// sphere leaves the distal cylinder's rim closer to the face).
fn point_tip_variant(name: &str, urdf: &Path) -> Scenario {
    let src =
        std::fs::read_to_string(root().join("scenarios").join(format!("{name}.ron"))).unwrap();
    let tendons = root().join("assets/hand/graspbench_hand.tendons.ron");
    let hand = format!(
        "    hand: (urdf: {:?}, tendons: {:?}),\n    control: (realization: Nguyen),\n    sim: (finger_links_collide: false),\n    grasps:",
        urdf.display().to_string(),
        tendons.display().to_string()
    );
    let mut src = src.replacen("    grasps:", &hand, 1);
    // Keep the stiffness protocol alone.
    let p = src.find("    protocols: (").expect("protocols");
    let stiff_start = src[p..].find("stiffness:").expect("stiffness") + p;
    let stiff_end = src[stiff_start..].find("\n").unwrap() + stiff_start;
    let stiffness = src[stiff_start..stiff_end].to_string();
    let end = src[p..].find("\n    ),").expect("protocols end") + p + "\n    ),".len();
    src.replace_range(
        p..end,
        &format!("    protocols: (\n        {stiffness}\n    ),"),
    );
    Scenario::from_str(&src, Path::new(&format!("{name}-point-tip.ron")))
        .unwrap_or_else(|e| panic!("{e}\n{src}"))
}

/// Nguyen's model in its own regime (issue 15 item 4): with near-point fingertips (0.5 mm) and
/// the finger's kinematic term compensated, the simulator measures the springs' Ks − Kp
/// (sticking) within 1% on every eigenvalue: what separates the shipped hand from the thesis
/// is its 8 mm tips rolling, not the theory or the simulator.
#[test]
fn near_point_tips_measure_nguyens_k() {
    let urdf = point_tip_hand();
    for name in ["cube", "hexprism"] {
        let scn = point_tip_variant(name, &urdf);
        let report = run_scenario(&scn, &QUICK, &mut ()).unwrap_or_else(|e| panic!("{name}: {e}"));
        for g in &report.grasps {
            let c = g
                .comparison
                .as_ref()
                .unwrap_or_else(|| panic!("{name}: {:?}", report.failures));
            let worst = c.thesis_rel_err.iter().fold(0.0f64, |a, b| a.max(*b));
            eprintln!(
                "{name}/{}: measured vs Nguyen's Ks − Kp: max {:.3}% ({:?}); vs full model {:.3}%",
                g.label,
                worst * 100.0,
                c.thesis_rel_err,
                c.max_rel_err * 100.0
            );
            assert!(
                worst <= 0.01,
                "{name}/{}: {:.3}% > 1%",
                g.label,
                worst * 100.0
            );
        }
    }
}
