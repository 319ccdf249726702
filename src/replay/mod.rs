//! `mjgrasp replay RUN OBJECT GRASP`: one recorded trial simulated again with its run's settings
//! (`run.json`: protocol, gripper, seed, geometry, grasp file), its verdict checked against the
//! record, and its trajectory — object, hand and finger poses at a fixed rate through every
//! stage, with the stage boundaries and contacts — written as an animated glTF binary ([`glb`]).

pub mod compare_page;
pub mod glb;
pub mod page;

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow, bail};
use serde_json::json;

use crate::batch::grasp_seed;
use crate::batch::resume::RunSettings;
use crate::engine::mujoco::drawn::DrawnBody;
use crate::geometry::cache::HullCache;
use crate::geometry::decomposition::{Decomposer, Isolation};
use crate::geometry::mesh::TriMesh;
use crate::geometry::pose::Pose;
use crate::inputs::dataset::object_stem;
use crate::inputs::object::read_object;
use crate::object::PreparedObject;
use crate::protocol::{Protocol, Running};
use crate::report::jsonl::for_each_record;
use crate::report::record::GraspRecord;
use crate::report::{RESULTS_FILE, SETTINGS_FILE};
use crate::scene::gripper::Gripper;
use crate::sim::trial::{Frame, TrialOutcome, run_trial_traced};
use glb::Part;

/// One trial to replay.
pub struct ReplayRequest<'a> {
    /// The run's output folder (its `run.json` and `grasps.jsonl`).
    pub run: &'a Path,
    /// The object file the run evaluated.
    pub object: &'a Path,
    /// Resolves an ACRONYM file's mesh (default: the h5's grandparent folder).
    pub dataset: Option<&'a Path>,
    /// The grasp's row in its input (the record's `grasp_index`).
    pub grasp: usize,
    /// The `.glb` to write.
    pub out: &'a Path,
    /// Frames per second of the trajectory.
    pub fps: f64,
    pub cache: Option<PathBuf>,
}

/// A replay that reproduced its record.
pub struct Replayed {
    pub record: GraspRecord,
    pub outcome: TrialOutcome,
    pub frames: usize,
    pub seconds: f64,
}

/// Simulates the trial again and writes its `.glb`; an outcome other than the record's is an error.
pub fn replay(request: &ReplayRequest, worker: &Isolation) -> Result<Replayed> {
    let settings = RunSettings::read(&request.run.join(SETTINGS_FILE))?;
    let stem = object_stem(request.object);
    let record = find_record(&request.run.join(RESULTS_FILE), &stem, request.grasp)?;
    let gripper = Gripper::from_info(&settings.gripper)?;
    let sets = settings.grasp_sets()?;
    let dataset = crate::spec::resolve_objects(request.dataset.map(Path::to_path_buf), vec![request.object.to_path_buf()])?.0;
    let loaded = read_object(request.object, &dataset, settings.density, sets.as_ref(), gripper.fingertip_depth())?;
    let pose = *loaded.source.grasps.get(request.grasp).with_context(|| format!("{}: no grasp {}", request.object.display(), request.grasp))?;
    let cache = HullCache::new(request.cache.clone().or_else(crate::geometry::cache::default_cache_dir));
    let decomposer = Decomposer::new(settings.decomposition.clone(), worker.clone(), cache, crate::spec::threads(None)?);
    let object = PreparedObject::load(loaded.source, &decomposer)?;
    // Re-simulated in the run's own engine.
    let world = object.world(&settings.protocol, &gripper, settings.engine)?;
    let mut engine = world.instance();
    let open_width = engine.layout().open_width;
    let every = (1.0 / (request.fps * settings.protocol.physics.control_dt())).round().max(1.0) as u64;
    let seed = grasp_seed(settings.seed, &stem, request.grasp);
    let (outcome, frames) = run_trial_traced(engine.as_mut(), &settings.protocol, &pose, seed, settings.step_budget, every);
    let protocol = &settings.protocol;
    let replayed_stage = outcome.failure.as_ref().map(|f| protocol.failure_name(f.at));
    let same_end = match (&outcome.failure, &record.failed_stage) {
        (None, None) => true,
        (Some(failure), Some(name)) => protocol.names_failure(name, failure.at),
        _ => false,
    };
    if outcome.success != record.success || !same_end {
        bail!(
            "{stem} grasp {}: the replay ended {} but the record says {}: the run's inputs or mjgrasp changed since",
            request.grasp,
            verdict(outcome.success, &replayed_stage),
            verdict(record.success, &record.failed_stage)
        );
    }
    let parts = match world.drawn_hand_bodies() {
        bodies if bodies.is_empty() => parts(&object.mesh, &gripper, open_width, &frames),
        bodies => mechanism_parts(&object.mesh, bodies, &frames),
    };
    let times: Vec<f64> = frames.iter().map(|f| f.time).collect();
    let extras = json!({ "mjgrasp": {
        "object": stem,
        "grasp_index": request.grasp,
        "protocol": record.protocol,
        "protocol_version": record.protocol_version,
        "engine": record.engine,
        "success": record.success,
        "failed_stage": record.failed_stage,
        "reason": record.reason,
        "fps": request.fps,
        "stages": stage_spans(protocol, &frames),
        "contacts": frames.iter().map(|f| f.contacts).collect::<Vec<_>>(),
    }});
    glb::write_glb(request.out, &parts, &times, extras)?;
    Ok(Replayed { seconds: times.last().copied().unwrap_or(0.0), frames: frames.len(), record, outcome })
}

/// `held`, or `failed at <stage>`.
pub fn verdict(success: bool, stage: &Option<String>) -> String {
    if success { "held".into() } else { format!("failed at {}", stage.as_deref().unwrap_or("?")) }
}

/// The record of `grasp` of `object`; when there is none, the error lists what the run has
/// (a `--sample` run holds only some grasps of each object).
fn find_record(path: &Path, object: &str, grasp: usize) -> Result<GraspRecord> {
    let (mut found, mut grasps, mut objects) = (None, BTreeSet::new(), BTreeSet::new());
    for_each_record(path, |r, _| {
        if r.object == object {
            grasps.insert(r.grasp_index);
            if r.grasp_index == grasp {
                found = Some(r);
                return Ok(());
            }
        } else {
            objects.insert(r.object);
        }
        Ok(())
    })?;
    found.ok_or_else(|| {
        let has = match grasps.is_empty() {
            false => format!("this run has grasps {} of that object", listed(&grasps)),
            true if objects.is_empty() => "this run has no records".to_string(),
            true => format!("this run has no record of that object; it has {}", listed(&objects)),
        };
        anyhow!("{}: no record of grasp {grasp} of object {object}: {has}", path.display())
    })
}

/// The first values, then how many there are in all.
fn listed<T: std::fmt::Display>(values: &BTreeSet<T>) -> String {
    const SHOWN: usize = 12;
    let first: Vec<String> = values.iter().take(SHOWN).map(ToString::to_string).collect();
    match values.len() > SHOWN {
        true => format!("{}, … ({} in all)", first.join(", "), values.len()),
        false => first.join(", "),
    }
}

/// Each stage with the times it began and ended.
fn stage_spans(protocol: &Protocol, frames: &[Frame]) -> Vec<serde_json::Value> {
    let mut spans: Vec<(Running, f64, f64)> = Vec::new();
    for f in frames {
        match spans.last_mut() {
            Some((running, _, end)) if *running == f.running => *end = f.time,
            _ => spans.push((f.running, f.time, f.time)),
        }
    }
    spans.into_iter().map(|(running, start, end)| json!({ "stage": protocol.running_name(running), "start": start, "end": end })).collect()
}

/// A box of the open hand: centre and half size in the hand frame.
type HandBox = ([f64; 3], [f64; 3]);

/// The object part, posed by its frame in each frame.
fn object_part(object_mesh: &TriMesh, frames: &[Frame]) -> Part {
    Part {
        name: "object".into(),
        mesh: object_mesh.clone(),
        colour: [0.90, 0.55, 0.20, 1.0],
        parent: None,
        poses: frames.iter().map(|f| gltf_pose(&f.object)).collect(),
    }
}

fn gltf_pose(p: &Pose) -> ([f32; 3], [f32; 4]) {
    let (t, q) = (p.translation.vector, p.rotation.coords);
    ([t.x as f32, t.y as f32, t.z as f32], [q.x as f32, q.y as f32, q.z as f32, q.w as f32])
}

/// The object and an MJCF gripper's bodies, each posed as the simulation moved it: the first
/// body with a surface carries the hand's pose, the others move relative to it.
fn mechanism_parts(object_mesh: &TriMesh, bodies: Vec<DrawnBody>, frames: &[Frame]) -> Vec<Part> {
    let drawn: Vec<(usize, DrawnBody)> = bodies.into_iter().enumerate().filter(|(_, b)| !b.mesh.triangles.is_empty()).collect();
    let Some(&(anchor, _)) = drawn.first() else { return vec![object_part(object_mesh, frames)] };
    let mut parts = vec![object_part(object_mesh, frames)];
    for (k, body) in drawn {
        let (parent, poses) = match k == anchor {
            true => (None, frames.iter().map(|f| gltf_pose(&(f.hand * f.bodies[k]))).collect()),
            false => (Some(1), frames.iter().map(|f| gltf_pose(&(f.bodies[anchor].inverse() * f.bodies[k]))).collect()),
        };
        parts.push(Part { name: body.name, mesh: body.mesh, colour: [0.35, 0.35, 0.38, 1.0], parent, poses });
    }
    parts
}

/// The object, the palm and the two fingers (children of the palm, sliding along their axes).
fn parts(object_mesh: &TriMesh, gripper: &Gripper, open_width: f64, frames: &[Frame]) -> Vec<Part> {
    let boxes = gripper.open_hand_boxes();
    let side = |keep: &dyn Fn(&HandBox) -> bool| TriMesh::boxes(boxes.iter().filter(|b| keep(b)));
    // The left finger's joint opens along +x, the right one's along −x (the shared MJCF shape).
    let finger = |i: usize, sign: f64| -> Vec<([f32; 3], [f32; 4])> {
        frames.iter().map(|f| ([(sign * (f.fingers[i] - open_width)) as f32, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0])).collect()
    };
    vec![
        object_part(object_mesh, frames),
        Part {
            name: "hand".into(),
            mesh: side(&|(c, h)| c[0] - h[0] <= 0.0 && 0.0 <= c[0] + h[0]),
            colour: [0.75, 0.75, 0.78, 1.0],
            parent: None,
            poses: frames.iter().map(|f| gltf_pose(&f.hand)).collect(),
        },
        Part { name: "finger_left".into(), mesh: side(&|(c, h)| c[0] - h[0] > 0.0), colour: [0.25, 0.25, 0.28, 1.0], parent: Some(1), poses: finger(0, 1.0) },
        Part { name: "finger_right".into(), mesh: side(&|(c, h)| c[0] + h[0] < 0.0), colour: [0.25, 0.25, 0.28, 1.0], parent: Some(1), poses: finger(1, -1.0) },
    ]
}
