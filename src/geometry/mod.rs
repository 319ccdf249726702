//! Geometry: SE(3) poses, mesh mass properties and convex decomposition.

pub mod decomposition;
pub mod mass;
pub mod pose;
