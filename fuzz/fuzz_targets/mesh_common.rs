//! The mesh targets' invariant: bytes read as a mesh give vertices, all finite, or an Err with a
//! message; an accepted mesh (written to a temporary file) as the object of cube.ron is then
//! validated and, if accepted, synthesized, without a panic.
use graspbench::scenario::{MeshFormat, read_mesh_vertices};

use crate::common;

pub fn check_mesh(data: &[u8], format: MeshFormat, ext: &str) {
    match read_mesh_vertices(data, format) {
        Err(e) => common::check_message("read_mesh_vertices", &e),
        Ok(v) => {
            for x in &v {
                assert!(x.xyz.iter().all(|c| c.is_finite()), "{x:?} accepted");
                assert!(!x.origin.is_empty());
            }
            if v.len() < 4 || v.len() > 4096 {
                return;
            }
            let file =
                std::env::temp_dir().join(format!("graspbench_fuzz_{}.{ext}", std::process::id()));
            std::fs::write(&file, data).expect("write the temporary mesh");
            let src = common::SCENARIOS[0].1.replace(
                "shape: Cube(side: 0.04),",
                &format!(
                    "shape: Mesh(path: {:?}, scale: 0.001),",
                    file.display().to_string()
                ),
            );
            common::check_scenario(&src, &common::root().join("scenarios/cube_mesh.ron"));
        }
    }
}
