//! Geometry: SE(3) poses, mesh mass properties, convex decomposition and its cache.

pub mod cache;
pub mod decomposition;
pub mod mass;
pub mod mesh;
pub mod placement;
pub mod pose;
pub mod surface_error;
pub mod winding;
