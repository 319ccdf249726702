//! `cargo bench --bench engines`: MuJoCo and rapier side by side on the same trials — the ACRONYM
//! sample mug's grasps (all 2000; the demo mug's when the dev set is absent; `MJGRASP_BENCH_GRASPS`
//! takes fewer) under `acronym` and `lift`: grasps per CPU-second, µs per engine step, steps per
//! grasp, the speed ratio, and how often the two engines' verdicts agree.

mod common;

use std::time::Instant;

use mjgrasp::engine::EngineKind;
use mjgrasp::geometry::cache::{HullCache, default_cache_dir};
use mjgrasp::geometry::decomposition::{Decomposer, DecompositionParams, Isolation};
use mjgrasp::inputs::acronym::read_acronym;
use mjgrasp::object::PreparedObject;
use mjgrasp::protocol::Protocol;
use mjgrasp::report::timings::process_cpu_seconds;
use mjgrasp::scene::gripper::Gripper;
use mjgrasp::sim::trial::run_trial;
use rayon::prelude::*;

struct Measured {
    cpu: f64,
    wall: f64,
    steps: u64,
    verdicts: Vec<bool>,
}

fn run(object: &PreparedObject, protocol: &Protocol, engine: EngineKind, grasps: usize) -> Measured {
    let world = object.world(protocol, &Gripper::default(), engine).expect("scene builds");
    let grasps = &object.source.grasps[..grasps.min(object.source.grasps.len())];
    let (cpu, wall) = (process_cpu_seconds(), Instant::now());
    let outcomes: Vec<(u64, bool)> = grasps
        .par_iter()
        .enumerate()
        .map_init(|| world.instance(), |e, (i, g)| run_trial(e.as_mut(), protocol, g, i as u64, u64::MAX))
        .map(|o| (o.steps, o.success))
        .collect();
    let steps = outcomes.iter().map(|o| o.0).sum::<u64>() * u64::from(protocol.physics.substeps);
    Measured { cpu: process_cpu_seconds() - cpu, wall: wall.elapsed().as_secs_f64(), steps, verdicts: outcomes.iter().map(|o| o.1).collect() }
}

fn main() {
    let grasps: usize = std::env::var("MJGRASP_BENCH_GRASPS").ok().and_then(|v| v.parse().ok()).unwrap_or(2000);
    let (h5, root) = common::sample_mug("mjgrasp-bench-engines-demo", grasps);
    let source = read_acronym(&h5, &root).expect("mug h5");
    let decomposer = Decomposer::new(DecompositionParams::default(), Isolation::InProcess, HullCache::new(default_cache_dir()), 1);
    let object = PreparedObject::load(source, &decomposer).expect("mug");
    let n = grasps.min(object.source.grasps.len());
    println!("object {} ({} parts), {n} grasps, {} threads", object.source.name, object.hulls.hulls.len(), rayon::current_num_threads());
    println!("{:<8} {:<7} {:>14} {:>11} {:>12} {:>8} {:>10}", "protocol", "engine", "grasps/CPU-s", "µs/step", "steps/grasp", "success", "wall s");
    for name in ["acronym", "lift"] {
        let protocol = Protocol::preset(name).unwrap();
        let [mujoco, rapier] = [EngineKind::Mujoco, EngineKind::Rapier].map(|engine| {
            let m = run(&object, &protocol, engine, n);
            let success = m.verdicts.iter().filter(|v| **v).count() as f64 / n as f64;
            println!(
                "{:<8} {:<7} {:>14.1} {:>11.1} {:>12.0} {:>7.1}% {:>10.1}",
                name,
                engine.name(),
                n as f64 / m.cpu,
                1e6 * m.cpu / m.steps as f64,
                m.steps as f64 / n as f64,
                100.0 * success,
                m.wall
            );
            m
        });
        let agree = mujoco.verdicts.iter().zip(&rapier.verdicts).filter(|(a, b)| a == b).count();
        println!(
            "{:<8} rapier/MuJoCo CPU per grasp {:.2}×, per step {:.2}×; verdicts agree on {agree} of {n} ({:.3})",
            name,
            rapier.cpu / mujoco.cpu,
            (rapier.cpu / rapier.steps as f64) / (mujoco.cpu / mujoco.steps as f64),
            agree as f64 / n as f64
        );
    }
}
