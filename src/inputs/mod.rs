//! Inputs: ACRONYM object files, meshes and generated grasp sets.

pub mod acronym;
pub mod conventions;
pub mod dataset;
pub mod fingerprint;
pub mod grasp_file;
pub mod manifest;
pub mod mesh;
pub mod object;
pub mod source;
