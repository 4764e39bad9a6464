//! Object geometry: planar polygons (with holes) and convex polyhedra, with the mass
//! properties, face frames and the circumscribed-sphere "size" the rest of the pipeline needs.
//!
//! - [`Polygon`], [`PolygonWithHoles`]: planar objects of thesis §2.3 (Fig. 1.1, 2.10–2.12) and
//!   the triangular ring of Fig. 3.6. Edges carry outward unit normals (pointing away from the
//!   material, i.e. at the finger).
//! - [`Polyhedron`]: convex 3D objects of thesis §2.4 (Fig. 2.15, 2.17), built from points via
//!   parry's quickhull with coplanar triangles merged into planar convex faces, or from an explicit
//!   face list ([`Polyhedron::from_faces`], used by the [`primitives`]).
//! - [`hull_planes()`]: the distinct face planes of a point set's hull, bounded by
//!   [`MAX_ERODED_PLANES`] for the simulator's rounded collider; [`eroded_hull_vertices()`]:
//!   the hull eroded by the rounding radius, by polar duality in O(F log F).
//! - [`readable_face_names()`]: face names for hulls of points and meshes (`+x`, `+x-y.2`).
//! - [`primitives`]: validated constructors (box, regular prism, tetrahedron, peg, ring) with
//!   stable, named faces ([`Polyhedron::face_by_name`]).
//! - [`Primitive`]: the collision primitives (box, cylinder, capsule, sphere) of the hand's
//!   links, one type for the hand model, the simulator and the recorder.
//!
//! Vectors are `nalgebra` `Vector2<f64>` / `Vector3<f64>`, in meters, expressed in the object
//! frame O unless a name says otherwise (`p_OV`: position of vertex V from O's origin).

mod erosion;
mod error;
mod face_names;
mod hull_planes;
mod polygon;
mod polyhedron;
pub mod primitives;
mod shape;
mod sphere;

pub use erosion::eroded_hull_vertices;
pub use error::GeometryError;
pub use face_names::readable_face_names;
pub use hull_planes::{MAX_ERODED_PLANES, hull_planes};
pub use polygon::{Edge2, Polygon, PolygonWithHoles};
pub use polyhedron::{
    AREA_TOL, Face, FaceFrame, MERGE_TOL, MassProperties, PLANARITY_TOL, Polyhedron,
    PolyhedronEdge, TriangleMesh, WELD_TOL,
};
pub use shape::Primitive;
pub use sphere::{Sphere, min_enclosing_sphere};
