//! Errors of the geometry module.

use thiserror::Error;

/// Invalid or degenerate geometric input.
///
/// Every variant names the offending field or index so a caller can point at the bad datum.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum GeometryError {
    /// A coordinate or parameter is NaN or infinite.
    #[error("non-finite value in `{field}` at index {index}")]
    NonFinite {
        /// Name of the input field.
        field: &'static str,
        /// Index of the offending point/value within the field.
        index: usize,
    },
    /// Fewer points than the construction needs.
    #[error("`{field}` has {count} points, at least {required} are required")]
    TooFewPoints {
        /// Name of the input field.
        field: &'static str,
        /// Number of points given.
        count: usize,
        /// Minimum number required.
        required: usize,
    },
    /// All points lie (within tolerance) in a common plane, on a line, or coincide: no solid.
    #[error("`{field}` spans only {dimension} dimension(s) (extent {extent:e} m); a solid needs 3")]
    Degenerate {
        /// Name of the input field.
        field: &'static str,
        /// Affine dimension spanned by the points (0 = all coincide, 1 = collinear, 2 = coplanar).
        dimension: usize,
        /// Largest extent of the points along the missing direction, m.
        extent: f64,
    },
    /// A polygon edge has (near-)zero length: two consecutive vertices coincide.
    #[error("`{field}`: edge {index} has length {length:e} m (duplicate vertex)")]
    DegenerateEdge {
        /// Name of the input field.
        field: &'static str,
        /// Edge index (from vertex `index` to vertex `index + 1`).
        index: usize,
        /// Edge length, m.
        length: f64,
    },
    /// A polygon is clockwise or has zero signed area; polygons must be counter-clockwise.
    #[error("`{field}` is not counter-clockwise (signed area {signed_area:e} m²)")]
    NotCounterClockwise {
        /// Name of the input field.
        field: &'static str,
        /// Signed (shoelace) area, m²; ≤ 0 here.
        signed_area: f64,
    },
    /// Two non-adjacent polygon edges intersect.
    #[error("`{field}` self-intersects: edges {first} and {second} cross")]
    SelfIntersecting {
        /// Name of the input field.
        field: &'static str,
        /// First edge index.
        first: usize,
        /// Second edge index.
        second: usize,
    },
    /// A hole is not strictly inside the outer boundary, or touches/overlaps another hole.
    #[error("hole {hole} is not strictly inside the outer polygon and disjoint from other holes")]
    InvalidHole {
        /// Index of the offending hole.
        hole: usize,
    },
    /// A scalar parameter is out of its valid range (must be finite and positive unless noted).
    #[error("parameter `{name}` = {value} is invalid: {requirement}")]
    InvalidParameter {
        /// Parameter name.
        name: &'static str,
        /// Value given.
        value: f64,
        /// What the parameter must satisfy.
        requirement: &'static str,
    },
    /// An integer parameter is below its minimum.
    #[error("parameter `{name}` = {value} is invalid: must be at least {min}")]
    InvalidCount {
        /// Parameter name.
        name: &'static str,
        /// Value given.
        value: usize,
        /// Minimum allowed.
        min: usize,
    },
    /// A face refers to a vertex index that does not exist or repeats a vertex.
    #[error("face {face}: vertex index {index} is out of range or repeated")]
    BadFaceIndex {
        /// Face index.
        face: usize,
        /// Offending vertex index.
        index: usize,
    },
    /// A face's vertices do not lie in one plane.
    #[error("face {face} is not planar: vertex {vertex} is {deviation:e} m off its plane")]
    NonPlanarFace {
        /// Face index.
        face: usize,
        /// Offending vertex index.
        vertex: usize,
        /// Distance from the face plane, m.
        deviation: f64,
    },
    /// A face is not a strictly convex polygon (seen from outside, CCW).
    #[error("face {face} is not convex at vertex {vertex}")]
    NonConvexFace {
        /// Face index.
        face: usize,
        /// Offending vertex index.
        vertex: usize,
    },
    /// A face has (near-)zero area.
    #[error("face {face} has area {area:e} m²")]
    DegenerateFace {
        /// Face index.
        face: usize,
        /// Face area, m².
        area: f64,
    },
    /// The faces do not form a closed 2-manifold: an edge is not shared by exactly two faces
    /// with opposite orientations.
    #[error("edge ({a}, {b}) of face {face} is not matched by exactly one opposite edge")]
    NotClosed {
        /// Face index.
        face: usize,
        /// Edge start vertex.
        a: usize,
        /// Edge end vertex.
        b: usize,
    },
    /// The solid is not convex, or a face normal points inward: a vertex lies outside a face plane.
    #[error("vertex {vertex} lies {distance:e} m outside the plane of face {face}")]
    NotConvex {
        /// Face index.
        face: usize,
        /// Vertex index.
        vertex: usize,
        /// Signed distance outside the plane, m.
        distance: f64,
    },
    /// A face name was given twice, or the number of names does not match the faces.
    #[error("face names: {reason}")]
    BadFaceNames {
        /// What is wrong.
        reason: String,
    },
    /// Eroding a hull by a rounding radius leaves no solid: the radius is not positive and
    /// finite, or not well below the hull's inradius ([`super::eroded_hull_vertices`]).
    #[error(
        "eroding the hull by {radius:e} m leaves no solid (the radius must be positive and well \
         below the hull's inradius)"
    )]
    ErodedAway {
        /// The erosion (rounding) radius, m.
        radius: f64,
    },
    /// The convex-hull computation (parry) failed.
    #[error("convex hull failed: {reason}")]
    HullFailed {
        /// parry's error, as text.
        reason: String,
    },
}
