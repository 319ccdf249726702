//! mjgrasp: a deterministic MuJoCo evaluator for 6-DoF parallel-jaw grasps.
//!
//! The modules follow the data: [`inputs`] (ACRONYM files, grasp sets, meshes) → [`geometry`]
//! (poses, decomposition and its cache) → [`scene`] (MJCF) → [`sim`] (protocol stages) →
//! [`metrics`] → [`report`] (records, summaries, timings, label agreement). [`batch`] runs an
//! evaluation and [`prepare`] fills the hull cache, both on one [`pipeline`] of workers;
//! [`demo`] makes the bundled objects.

pub mod atomic;
pub mod batch;
pub mod demo;
pub mod engine;
pub mod export;
pub mod folder_lock;
pub mod geometry;
pub mod inputs;
pub mod layout;
pub mod merge;
pub mod metrics;
pub mod notice;
pub mod object;
pub mod outcome;
pub mod panic;
pub mod pipeline;
pub mod prepare;
pub mod progress;
pub mod protocol;
pub mod replay;
pub mod report;
pub mod scene;
pub mod shard;
pub mod sim;
pub mod spec;

/// mjgrasp's version, recorded in every report.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");
/// The MuJoCo version mujoco-rs binds, as a literal for `concat!`.
macro_rules! mujoco_version {
    () => {
        "3.17.0"
    };
}

/// The MuJoCo version mujoco-rs binds, recorded in every report.
pub const MUJOCO_VERSION: &str = mujoco_version!();
/// The rapier version the `rapier` engine links (`rapier3d-f64`, pinned in Cargo.toml).
pub const RAPIER_VERSION: &str = "0.36.1";
/// What `mjgrasp --version` prints after the program's name.
pub const VERSION_LINE: &str = concat!(env!("CARGO_PKG_VERSION"), " (MuJoCo ", mujoco_version!(), ")");
