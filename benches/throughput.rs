//! `cargo bench`: grasps per second on the ACRONYM sample mug (or the demo mug when the dev set
//! is absent) for every protocol, on 1 and 2 threads, with steps per grasp and µs per mj_step.

mod common;

use std::time::Instant;

use mjgrasp::engine::EngineKind;
use mjgrasp::geometry::cache::{HullCache, default_cache_dir};
use mjgrasp::geometry::decomposition::{Decomposer, DecompositionParams, Isolation};
use mjgrasp::inputs::acronym::read_acronym;
use mjgrasp::object::PreparedObject;
use mjgrasp::protocol::{PRESETS, Protocol};
use mjgrasp::scene::gripper::Gripper;
use mjgrasp::sim::trial::run_trial;
use rayon::prelude::*;

const GRASPS: usize = 200;

/// (seconds, total steps, seconds spent in grasp analytics) for the first `GRASPS` grasps on
/// `threads` threads.
fn run(object: &PreparedObject, protocol: &Protocol, threads: usize) -> (f64, u64, f64) {
    let world = object.world(protocol, &Gripper::default(), EngineKind::Mujoco).expect("scene compiles");
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    let grasps = &object.source.grasps[..GRASPS.min(object.source.grasps.len())];
    let start = Instant::now();
    let (steps, analytics) = pool.install(|| {
        grasps
            .par_iter()
            .enumerate()
            .map_init(
                || world.instance(),
                |engine, (i, g)| {
                    let outcome = run_trial(engine.as_mut(), protocol, g, i as u64, u64::MAX);
                    (outcome.steps, outcome.analytics_seconds)
                },
            )
            .reduce(|| (0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1))
    });
    (start.elapsed().as_secs_f64(), steps, analytics)
}

fn main() {
    let (h5, root) = common::sample_mug("mjgrasp-bench-demo", GRASPS);
    let source = read_acronym(&h5, &root).expect("mug h5");
    let decomposer = Decomposer::new(DecompositionParams::default(), Isolation::InProcess, HullCache::new(default_cache_dir()), 1);
    let object = PreparedObject::load(source, &decomposer).expect("mug");
    println!("object {} ({} hulls), {} grasps per measurement", object.source.name, object.hulls.hulls.len(), GRASPS);
    println!("{:<9} {:>12} {:>12} {:>8} {:>11} {:>11}", "protocol", "grasps/s 1t", "grasps/s 2t", "speed-up", "steps/grasp", "µs/mj_step");
    let mut analytics_share = Vec::new();
    for name in PRESETS {
        let protocol = Protocol::preset(name).unwrap();
        let (t1, steps, analytics) = run(&object, &protocol, 1);
        let (t2, _, _) = run(&object, &protocol, 2);
        analytics_share.push((name, t1, analytics));
        let n = GRASPS as f64;
        println!("{:<9} {:>12.1} {:>12.1} {:>8.2} {:>11.0} {:>11.1}", name, n / t1, n / t2, t1 / t2, steps as f64 / n, 1e6 * t1 / steps as f64);
    }
    // The analytics' share of each grasp's time on one thread, timed inside the trials.
    println!("\n{:<9} {:>16} {:>18} {:>16}", "protocol", "ms/grasp sim", "ms/grasp analytics", "analytics share");
    for (name, total, analytics) in analytics_share.into_iter().filter(|(_, _, a)| *a > 0.0) {
        let n = GRASPS as f64;
        let sim = total - analytics;
        println!("{:<9} {:>16.2} {:>18.2} {:>15.1}%", name, 1e3 * sim / n, 1e3 * analytics / n, 100.0 * analytics / sim);
    }
}
