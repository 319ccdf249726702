//! `mjgrasp export-scene`: one object's trials as files another engine rebuilds them from —
//! `scene.json` (schema `mjgrasp.scene/1`: the engine-neutral world, the protocol, rapier's
//! settings for it, each grasp's start pose, seed and verdict), the object's mesh and its convex
//! parts as OBJ, and each trial's commands as a CSV time series. The in-tool rapier engine is
//! built from the same [`NeutralScene`] ([`ExportedScene::rapier_world`]), which keeps the export
//! honest: a test rebuilds the trials from the file and gets `--engine rapier`'s verdicts.

use std::fmt::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};

use crate::batch::{grasp_seed, select};
use crate::engine::rapier::{RapierSettings, RapierWorld};
use crate::engine::recording::Recording;
use crate::engine::{Command, EngineInfo, EngineKind, ObjectWorld};
use crate::geometry::decomposition::Decomposer;
use crate::geometry::mesh::TriMesh;
use crate::geometry::pose::pose_from_mj;
use crate::inputs::dataset::object_stem;
use crate::inputs::manifest::GraspSets;
use crate::inputs::object::read_object;
use crate::object::PreparedObject;
use crate::protocol::Protocol;
use crate::protocol::physics::FingerDrive;
use crate::scene::gripper::Gripper;
use crate::scene::neutral::{LocalPose, NeutralScene, ShapeKind};
use crate::sim::trial::run_trial;

pub const SCENE_SCHEMA: &str = "mjgrasp.scene/1";
pub const SCENE_FILE: &str = "scene.json";

/// The columns of a commands CSV: the step, its time, the hand's target pose in the world frame
/// (position, quaternion w x y z), each finger's command and the force on the object's COM.
pub const COMMAND_COLUMNS: [&str; 14] =
    ["step", "time", "hand_x", "hand_y", "hand_z", "hand_qw", "hand_qx", "hand_qy", "hand_qz", "finger_0", "finger_1", "object_fx", "object_fy", "object_fz"];

/// `scene.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ExportedScene {
    pub schema: String,
    pub mjgrasp_version: String,
    pub object: String,
    /// The whole protocol the trials run (stages, physics, success rule).
    pub protocol: Protocol,
    pub gripper: String,
    /// The world: every body's shapes, masses and inertias, the finger joints, friction, the
    /// TCP and the timestep. World frame: the object's frame at the start; gravity is not in the
    /// world but a force on the object's COM from the protocol's `gravity_on` stage (see the
    /// commands' `object_f*`).
    pub world: NeutralScene,
    /// What a finger command is: a force (N, positive opens) for the `motor` drive, a target
    /// opening (m) for `force_limited_position`.
    pub finger_command: String,
    /// rapier's settings for this protocol, as `--engine rapier` uses them (docs/engines.md).
    pub rapier: RapierSettings,
    /// `object.obj` (the mesh) and `object_parts.obj` (its convex parts as collided, closed
    /// hulls in one mesh), both in the object's frame.
    pub files: ExportFiles,
    /// The engine whose trials issued the commands: stages that end on the state (a close that
    /// ends when the fingers settle, an attraction) end where that engine's did.
    pub commands_from: EngineInfo,
    pub command_columns: Vec<String>,
    pub grasps: Vec<ExportedGrasp>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ExportFiles {
    pub object_mesh: String,
    pub object_parts: String,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ExportedGrasp {
    pub grasp_index: usize,
    /// The trial's seed (its perturbations and random rotations draw from it).
    pub seed: u64,
    /// The hand's pose at the start, world frame.
    pub hand_start: LocalPose,
    /// This trial's commands, one row per step (`commands/<object>-<grasp>.csv`).
    pub commands: String,
    pub steps: u64,
    pub success: bool,
    pub failed_stage: Option<String>,
}

/// One object's trials to export.
pub struct ExportRequest<'a> {
    pub object: &'a Path,
    pub dataset: &'a Path,
    pub grasps: Option<&'a GraspSets>,
    /// A seeded subset, as `eval --sample`.
    pub sample: Option<usize>,
    pub seed: u64,
    pub density: f64,
    pub step_budget: u64,
    /// The engine whose trials give the commands.
    pub engine: EngineKind,
}

/// Writes the export into `out`; returns the scene file's path and the number of grasps.
pub fn export_neutral_scene(request: &ExportRequest, protocol: &Protocol, gripper: &Gripper, out: &Path, decomposer: &Decomposer) -> Result<(PathBuf, usize)> {
    let loaded = read_object(request.object, request.dataset, request.density, request.grasps, gripper.fingertip_depth())?;
    let stem = object_stem(request.object);
    let poses = loaded.source.grasps.clone();
    if poses.is_empty() {
        bail!("{}: no grasps to export", request.object.display());
    }
    let object = PreparedObject::load(loaded.source, decomposer)?;
    let world = object.world(protocol, gripper, EngineKind::Mujoco)?;
    let ObjectWorld::Mujoco(mujoco) = &world else { unreachable!("a MuJoCo world was asked for") };
    let neutral = crate::engine::mujoco::neutral::neutral_scene(mujoco).with_context(|| format!("gripper {}", gripper.name()))?;
    let trials = if request.engine == EngineKind::Mujoco { world } else { object.world(protocol, gripper, request.engine)? };
    let commands_dir = out.join("commands");
    std::fs::create_dir_all(&commands_dir).with_context(|| format!("{}: cannot create", commands_dir.display()))?;
    object.mesh.write_obj(&out.join("object.obj"))?;
    parts_mesh(&neutral)?.write_obj(&out.join("object_parts.obj"))?;
    let mut engine = trials.instance();
    let mut grasps = Vec::new();
    for index in select(poses.len(), request.sample, request.seed) {
        let seed = grasp_seed(request.seed, &stem, index);
        let mut recording = Recording::new(engine.as_mut());
        let outcome = run_trial(&mut recording, protocol, &poses[index], seed, request.step_budget);
        let file = format!("commands/{stem}-{index}.csv");
        let path = out.join(&file);
        std::fs::write(&path, commands_csv(&recording.steps, protocol.physics.timestep)).with_context(|| format!("{}: cannot write", path.display()))?;
        grasps.push(ExportedGrasp {
            grasp_index: index,
            seed,
            hand_start: LocalPose::of(&poses[index]),
            commands: file,
            steps: outcome.steps,
            success: outcome.success,
            failed_stage: outcome.failure.map(|f| protocol.failure_name(f.at)),
        });
    }
    let finger_command = match protocol.physics.finger_drive {
        FingerDrive::Motor => "force along the finger's slide axis, N (positive opens), clamped to ±physics.max_finger_force",
        FingerDrive::ForceLimitedPosition { .. } => {
            "target opening of the finger's slide joint, m, reached by a position servo whose force is clamped to the grip force"
        }
    };
    let scene = ExportedScene {
        schema: SCENE_SCHEMA.into(),
        mjgrasp_version: crate::VERSION.into(),
        object: stem,
        protocol: protocol.clone(),
        gripper: gripper.name().to_string(),
        world: neutral,
        finger_command: finger_command.into(),
        rapier: RapierSettings::for_protocol(protocol),
        files: ExportFiles { object_mesh: "object.obj".into(), object_parts: "object_parts.obj".into() },
        commands_from: request.engine.info(),
        command_columns: COMMAND_COLUMNS.iter().map(|c| c.to_string()).collect(),
        grasps,
    };
    let path = out.join(SCENE_FILE);
    crate::atomic::write_atomic(&path, &serde_json::to_vec_pretty(&scene)?)?;
    Ok((path, scene.grasps.len()))
}

impl ExportedScene {
    pub fn read(path: &Path) -> Result<ExportedScene> {
        let text = std::fs::read_to_string(path).with_context(|| format!("{}: cannot read", path.display()))?;
        let scene: ExportedScene = serde_json::from_str(&text).with_context(|| format!("{}: not an mjgrasp scene export", path.display()))?;
        if scene.schema != SCENE_SCHEMA {
            bail!("{}: schema {} (this mjgrasp reads {SCENE_SCHEMA})", path.display(), scene.schema);
        }
        Ok(scene)
    }

    /// The rapier world of these trials, built from the file alone.
    pub fn rapier_world(&self) -> Result<RapierWorld> {
        RapierWorld::new(self.world.clone(), &self.protocol)
    }
}

/// A trial's commands, one row per step; numbers as Rust prints them (they read back exactly).
fn commands_csv(steps: &[Command], dt: f64) -> String {
    let mut text = COMMAND_COLUMNS.join(",") + "\n";
    for (i, c) in steps.iter().enumerate() {
        let (t, q) = (c.hand_target.translation.vector, c.hand_target.rotation);
        let f = c.object_force;
        let _ = writeln!(
            text,
            "{i},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            i as f64 * dt,
            t.x,
            t.y,
            t.z,
            q.w,
            q.i,
            q.j,
            q.k,
            c.fingers[0],
            c.fingers[1],
            f.x,
            f.y,
            f.z
        );
    }
    text
}

/// Reads a commands CSV back (the columns [`COMMAND_COLUMNS`] names).
pub fn read_commands(path: &Path) -> Result<Vec<Command>> {
    let text = std::fs::read_to_string(path).with_context(|| format!("{}: cannot read", path.display()))?;
    let mut commands = Vec::new();
    for (i, line) in text.lines().enumerate().skip(1) {
        let v: Vec<f64> =
            line.split(',').map(str::parse).collect::<Result<_, _>>().with_context(|| format!("{}: line {}: not numbers", path.display(), i + 1))?;
        if v.len() != 14 {
            bail!("{}: line {}: {} columns, not 14", path.display(), i + 1, v.len());
        }
        commands.push(Command {
            hand_target: pose_from_mj(&[v[2], v[3], v[4]], &[v[5], v[6], v[7], v[8]]),
            fingers: [v[9], v[10]],
            object_force: nalgebra::Vector3::new(v[11], v[12], v[13]),
        });
    }
    Ok(commands)
}

/// The object's convex parts in its frame, as one mesh.
fn parts_mesh(scene: &NeutralScene) -> Result<TriMesh> {
    let mut mesh = TriMesh { vertices: Vec::new(), triangles: Vec::new() };
    for shape in &scene.object.shapes {
        let ShapeKind::ConvexHull { points } = &shape.kind else { continue };
        let pose = shape.pose.pose();
        let input: Vec<parry3d_f64::math::Vector> = points.iter().map(|p| parry3d_f64::math::Vector::new(p[0], p[1], p[2])).collect();
        let (vertices, triangles) = parry3d_f64::transformation::convex_hull(&input);
        let base = mesh.vertices.len() as u32;
        mesh.vertices.extend(vertices.iter().map(|v| -> [f64; 3] { (pose * nalgebra::Point3::new(v.x, v.y, v.z)).coords.into() }));
        mesh.triangles.extend(triangles.iter().map(|t| t.map(|i| i + base)));
    }
    if mesh.triangles.is_empty() {
        bail!("the object has no convex parts to write");
    }
    Ok(mesh)
}
