//! Mesh files (OBJ, STL) read from bytes into the vertices of a `Mesh` shape. The scenario
//! validator reads the file and calls [`read_mesh_vertices`]; the fuzz targets (`fuzz/`) call
//! it on arbitrary bytes.

use std::io::Cursor;

/// A mesh file format read for `Mesh` shapes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MeshFormat {
    /// Wavefront OBJ (text): every `v x y z [w]` line.
    Obj,
    /// STL, ASCII or binary: every distinct triangle corner.
    Stl,
}

impl MeshFormat {
    /// The format of a file extension (without the dot, any case), `None` if neither.
    pub fn from_extension(ext: &str) -> Option<Self> {
        match ext.to_ascii_lowercase().as_str() {
            "obj" => Some(Self::Obj),
            "stl" => Some(Self::Stl),
            _ => None,
        }
    }
}

/// A mesh vertex as read, unscaled (the file's units).
#[derive(Debug, Clone, PartialEq)]
pub struct MeshVertex {
    /// Coordinates as written in the file.
    pub xyz: [f64; 3],
    /// Where it was read, for messages: "OBJ line 7", "STL vertex 3".
    pub origin: String,
}

/// A mesh file that cannot be read. The messages do not name the file: the caller prefixes it.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MeshError {
    /// An OBJ `v` line that is not 3, 4 or 6 numbers.
    #[error("{origin}: a vertex is `v x y z [w]` with numbers, got {line:?}")]
    ObjVertex {
        /// "OBJ line N" (1-based).
        origin: String,
        /// The line, comment removed and trimmed.
        line: String,
    },
    /// stl_io could not read the bytes as ASCII or binary STL.
    #[error("not a readable STL: {source}")]
    Stl {
        /// What stl_io said.
        source: std::io::Error,
    },
    /// A vertex with a NaN or infinite coordinate.
    #[error("{origin}: vertex {xyz:?} is not finite")]
    NotFinite {
        /// Where the vertex was read.
        origin: String,
        /// Its coordinates.
        xyz: [f64; 3],
    },
}

/// Reads the vertices of a mesh file's bytes, in file order, each finite.
///
/// OBJ: every `v x y z [w]` line (w, a curve weight, is ignored; `v x y z r g b` vertex
/// colours too), whether or not a face uses it; `#` starts a comment; invalid UTF-8 is
/// replaced. STL: every distinct triangle corner, in order of first use. Time and memory are
/// linear in the input's length.
///
/// # Errors
/// [`MeshError`]: a malformed OBJ vertex line (naming its line), an unreadable STL, or a
/// vertex that is not finite (the first one).
pub fn read_mesh_vertices(bytes: &[u8], format: MeshFormat) -> Result<Vec<MeshVertex>, MeshError> {
    let raw = match format {
        MeshFormat::Obj => obj_vertices(bytes)?,
        MeshFormat::Stl => {
            let mesh = stl_io::read_stl(&mut Cursor::new(bytes))
                .map_err(|source| MeshError::Stl { source })?;
            mesh.vertices
                .iter()
                .enumerate()
                .map(|(i, v)| MeshVertex {
                    xyz: v.0.map(f64::from),
                    origin: format!("STL vertex {i}"),
                })
                .collect()
        }
    };
    if let Some(v) = raw.iter().find(|v| !v.xyz.iter().all(|c| c.is_finite())) {
        return Err(MeshError::NotFinite {
            origin: v.origin.clone(),
            xyz: v.xyz,
        });
    }
    Ok(raw)
}

/// The `v` lines of an OBJ file (not yet checked for finiteness).
fn obj_vertices(bytes: &[u8]) -> Result<Vec<MeshVertex>, MeshError> {
    let text = String::from_utf8_lossy(bytes);
    let mut out = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("");
        let mut tok = line.split_whitespace();
        if tok.next() != Some("v") {
            continue;
        }
        let nums: Result<Vec<f64>, _> = tok.map(str::parse::<f64>).collect();
        let origin = format!("OBJ line {}", k + 1);
        match nums {
            Ok(n) if matches!(n.len(), 3 | 4 | 6) => out.push(MeshVertex {
                xyz: [n[0], n[1], n[2]],
                origin,
            }),
            _ => {
                return Err(MeshError::ObjVertex {
                    origin,
                    line: line.trim().to_string(),
                });
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn obj_and_stl_bytes_read_like_the_fixture_files() {
        let obj = std::fs::read("tests/fixtures/meshes/cube40mm.obj").unwrap();
        let stl = std::fs::read("tests/fixtures/meshes/cube40mm.stl").unwrap();
        let o = read_mesh_vertices(&obj, MeshFormat::Obj).unwrap();
        let s = read_mesh_vertices(&stl, MeshFormat::Stl).unwrap();
        assert_eq!(o.len(), 8, "{o:?}");
        assert_eq!(s.len(), 8, "{s:?}");
        assert_eq!(o[0].origin, "OBJ line 2", "{o:?}");
    }

    #[test]
    fn bad_bytes_are_errors_that_say_where() {
        let e = read_mesh_vertices(b"v 1 2\n", MeshFormat::Obj).unwrap_err();
        assert_eq!(
            e.to_string(),
            "OBJ line 1: a vertex is `v x y z [w]` with numbers, got \"v 1 2\""
        );
        let e = read_mesh_vertices(b"\n\nv 1 inf 3\n", MeshFormat::Obj).unwrap_err();
        assert_eq!(
            e.to_string(),
            "OBJ line 3: vertex [1.0, inf, 3.0] is not finite"
        );
        let e = read_mesh_vertices(b"solid", MeshFormat::Stl).unwrap_err();
        assert!(e.to_string().starts_with("not a readable STL: "), "{e}");
        assert_eq!(MeshFormat::from_extension("STL"), Some(MeshFormat::Stl));
        assert_eq!(MeshFormat::from_extension("ply"), None);
    }
}
