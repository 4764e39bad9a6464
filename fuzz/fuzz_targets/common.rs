//! Shared by the fuzz targets: the shipped inputs and the invariant every target checks.
#![allow(dead_code)]

use graspbench::harness::{RunOptions, run_scenario};
use graspbench::scenario::Scenario;
use std::path::{Path, PathBuf};

/// The shipped scenarios, (name, text), compiled in.
pub const SCENARIOS: [(&str, &str); 5] = [
    ("cube", include_str!("../../scenarios/cube.ron")),
    ("hexprism", include_str!("../../scenarios/hexprism.ron")),
    ("pegs", include_str!("../../scenarios/pegs.ron")),
    (
        "tetrahedron",
        include_str!("../../scenarios/tetrahedron.ron"),
    ),
    (
        "triangle_ring",
        include_str!("../../scenarios/triangle_ring.ron"),
    ),
];

/// The shipped hand files, compiled in.
pub const URDF: &str = include_str!("../../assets/hand/graspbench_hand.urdf");
/// The shipped tendon routing, compiled in.
pub const TENDONS: &str = include_str!("../../assets/hand/graspbench_hand.tendons.ron");

/// The repository root (asset paths in scenarios resolve against it).
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// A rejected input's error must say something.
pub fn check_message(what: &str, e: &dyn std::fmt::Display) {
    let msg = e.to_string();
    assert!(
        !msg.trim().is_empty(),
        "{what}: an error with an empty message"
    );
}

/// The scenario invariant: `from_str` gives Ok or an Err with a message, never a panic; an
/// accepted scenario runs synthesis (quick, no simulation) to a report or an Err, never a panic.
/// Returns whether the scenario was accepted.
pub fn check_scenario(src: &str, path: &Path) -> bool {
    match Scenario::from_str(src, path) {
        Err(e) => {
            check_message("Scenario::from_str", &e);
            false
        }
        Ok(scn) => {
            let opts = RunOptions {
                quick: true,
                no_sim: true,
                seed: 0,
                region_samples: 0,
            };
            if let Err(e) = run_scenario(&scn, &opts, &mut ()) {
                check_message("run_scenario", &e);
            }
            true
        }
    }
}
