//! STL mesh bytes (ASCII or binary): read, and an accepted mesh validated and synthesized as cube.ron's object.
#![no_main]
use graspbench::scenario::MeshFormat;
use libfuzzer_sys::fuzz_target;

mod common;
mod mesh_common;

fuzz_target!(|data: &[u8]| {
    mesh_common::check_mesh(data, MeshFormat::Stl, "stl");
});
