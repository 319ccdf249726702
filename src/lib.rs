//! mjgrasp: a deterministic MuJoCo evaluator for 6-DoF parallel-jaw grasps.
//!
//! The modules follow the data: [`inputs`] (ACRONYM files, grasp sets, meshes) → [`geometry`]
//! (poses, decomposition) → [`scene`] (MJCF) → [`sim`] (protocol stages) → [`batch`] (parallel
//! runs) → [`report`] (records, summaries, label agreement). [`demo`] makes the bundled objects.

pub mod atomic;
pub mod batch;
pub mod demo;
pub mod geometry;
pub mod inputs;
pub mod merge;
pub mod metrics;
pub mod object;
pub mod progress;
pub mod report;
pub mod scene;
pub mod sim;

/// mjgrasp's version, recorded in every report.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
/// The MuJoCo version mujoco-rs binds, recorded in every report.
pub const MUJOCO_VERSION: &str = "3.17.0";
