//! `cargo bench --bench pipeline`: the batch pipeline on the ACRONYM dev set (../shared/acronym
//! or $MJGRASP_ACRONYM; about 8 minutes on 2 cores with the default plane cuts, an hour with
//! `-- --decomposition auto`, whose CoACD runs are the cold run's cost). Prints, for the 11 dev objects ×
//! 100 grasps of `acronym` on 2 threads with an empty and a warm hull cache: wall time, CPU time
//! and utilisation, the cold/warm CPU ratio and the decomposition's share of the cold run's CPU; whether the records are byte-identical across 1 and 2 threads, cold and warm;
//! the schedule model for 64 workers (pipeline and the old per-object schedule); `prepare`'s wall
//! time against the sum of its per-object times; and the peak memory of runs on one mug, two mugs
//! and 24 objects, cold and warm (resident memory of the process and its children, sampled).
//! Arguments after `--` go to every `eval` and `prepare`, e.g. `-- --decomposition vhacd`.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use mjgrasp::geometry::mass::MassProperties;
use mjgrasp::geometry::pose::Pose;
use mjgrasp::inputs::acronym::{AcronymFileContents, read_acronym, write_acronym_h5};
use mjgrasp::inputs::dataset::dataset_objects;
use mjgrasp::pipeline::model::{per_object, pipeline};
use mjgrasp::report::summary::RunSummary;
use mjgrasp::report::timings::read_timings;

const BIN: &str = env!("CARGO_BIN_EXE_mjgrasp");

fn dev_set() -> Option<PathBuf> {
    let root = std::env::var_os("MJGRASP_ACRONYM").map(PathBuf::from).unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/acronym"));
    root.join("grasps").is_dir().then_some(root)
}

/// Peak resident memory of a process and all its descendants, sampled every 10 ms, KiB.
fn run_measured(args: &[&str]) -> (f64, u64) {
    let started = Instant::now();
    let mut child = Command::new(BIN).args(args).stdout(Stdio::null()).stderr(Stdio::inherit()).spawn().expect("mjgrasp runs");
    let mut peak = 0;
    while child.try_wait().expect("wait").is_none() {
        peak = peak.max(tree_rss(child.id()));
        std::thread::sleep(Duration::from_millis(10));
    }
    assert!(child.wait().unwrap().success(), "mjgrasp {args:?} failed");
    (started.elapsed().as_secs_f64(), peak)
}

fn tree_rss(pid: u32) -> u64 {
    let own = std::fs::read_to_string(format!("/proc/{pid}/status"))
        .ok()
        .and_then(|s| s.lines().find(|l| l.starts_with("VmRSS:")).and_then(|l| l.split_whitespace().nth(1)?.parse().ok()))
        .unwrap_or(0);
    let children: Vec<u32> = std::fs::read_dir(format!("/proc/{pid}/task"))
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|task| std::fs::read_to_string(task.path().join("children")).ok())
        .flat_map(|text| text.split_whitespace().filter_map(|p| p.parse().ok()).collect::<Vec<u32>>())
        .collect();
    own + children.into_iter().map(tree_rss).sum::<u64>()
}

/// Flags for every `eval` and `prepare`: the bench's own arguments (cargo passes `--bench` too).
fn extra_flags() -> Vec<String> {
    std::env::args().skip(1).filter(|a| a != "--bench").collect()
}

fn eval(dataset: &Path, cache: &Path, out: &Path, threads: &str, objects: &[&Path]) -> (f64, u64) {
    let _ = std::fs::remove_dir_all(out);
    let extra = extra_flags();
    let mut args = vec![
        "eval",
        "--dataset",
        dataset.to_str().unwrap(),
        "--protocol",
        "acronym",
        "--sample",
        "100",
        "--threads",
        threads,
        "--cache",
        cache.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ];
    args.extend(extra.iter().map(String::as_str));
    args.extend(objects.iter().map(|p| p.to_str().unwrap()));
    run_measured(&args)
}

fn summary(out: &Path) -> RunSummary {
    serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap()
}

fn timing_line(label: &str, out: &Path) {
    let t = summary(out).timing.expect("timing");
    println!("{label:<22} wall {:>6.1} s   CPU {:>6.1} s   utilisation {:.3}", t.wall_seconds, t.cpu_seconds, t.utilisation);
}

/// What a cold run pays beyond a warm one: the cold/warm CPU ratio, and the decomposition's
/// share of the cold run's CPU time (its workers' decomposition seconds; a decomposition runs on
/// one core).
fn cold_cost(cold: &Path, warm: &Path) {
    let (c, w) = (summary(cold).timing.expect("timing"), summary(warm).timing.expect("timing"));
    let decomposing: f64 = std::fs::read_to_string(cold.join("timings.jsonl"))
        .unwrap()
        .lines()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .filter_map(|row| row["decomposition_seconds"].as_f64())
        .sum();
    println!(
        "cold/warm CPU ratio {:.2}   decomposition {:.1} s, {:.1} % of the cold run's CPU",
        c.cpu_seconds / w.cpu_seconds,
        decomposing,
        100.0 * decomposing / c.cpu_seconds
    );
}

/// Copy `n` of a dev object at 95 % of its size under another name: another mesh to decompose.
fn rescaled_copy(h5: &Path, dev: &Path, root: &Path, n: usize) {
    const F: f64 = 0.95;
    let source = read_acronym(h5, dev).unwrap();
    let mp = source.mass.complete().unwrap();
    let mass = MassProperties { mass: mp.mass * F.powi(3), com: mp.com.map(|c| c * F), inertia: mp.inertia * F.powi(5) };
    let grasps: Vec<Pose> = source.grasps.iter().map(|g| Pose::from_parts((g.translation.vector * F).into(), g.rotation)).collect();
    let mesh = source.mesh_path.strip_prefix(dev).unwrap().to_str().unwrap().to_string();
    let name = format!("{}Copy{n}_{}_{}.h5", source.class, source.name.split('_').nth(1).unwrap(), source.scale * F);
    let contents = AcronymFileContents {
        mesh_file: &mesh,
        scale: source.scale * F,
        mass_properties: &mass,
        volume: mass.mass / 150.0,
        density: 150.0,
        friction: source.friction,
        grasps: &grasps,
        labels: source.labels.as_deref(),
    };
    write_acronym_h5(&root.join("grasps").join(name), &contents).unwrap();
}

fn main() {
    let Some(dev) = dev_set() else {
        println!("pipeline bench skipped: no ACRONYM dev set (../shared/acronym or $MJGRASP_ACRONYM)");
        return;
    };
    let work = tempfile::tempdir().unwrap();
    let w = work.path();
    println!("pipeline bench: the 11 dev objects × 100 grasps, acronym, 2 threads, flags {:?}", extra_flags());
    let cache = w.join("cache");
    let runs: Vec<(&str, &str, PathBuf)> = vec![("cold, 2 threads", "2", w.join("cold2")), ("warm, 2 threads", "2", w.join("warm2"))];
    for (label, threads, out) in &runs {
        eval(&dev, &cache, out, threads, &[]);
        timing_line(label, out);
    }
    cold_cost(&runs[0].2, &runs[1].2);
    let (cold1, warm1) = (w.join("cold1"), w.join("warm1"));
    eval(&dev, &w.join("cache1"), &cold1, "1", &[]);
    eval(&dev, &w.join("cache1"), &warm1, "1", &[]);
    let reference = std::fs::read(runs[0].2.join("grasps.jsonl")).unwrap();
    let identical = [&runs[1].2, &cold1, &warm1].iter().all(|d| std::fs::read(d.join("grasps.jsonl")).unwrap() == reference);
    println!("records byte-identical, 1 and 2 threads, cold and warm: {identical}");

    println!("\nschedule model, 64 workers (from each run's timings.jsonl)");
    for (label, _, out) in &runs {
        let objects = read_timings(&out.join("timings.jsonl")).unwrap();
        let (new, old) = (pipeline(&objects, 64), per_object(&objects, 64));
        println!(
            "{label:<22} pipeline wall {:>5.1} s utilisation {:.3}   per-object wall {:>5.1} s utilisation {:.3}",
            new.wall_seconds, new.utilisation, old.wall_seconds, old.utilisation
        );
    }

    let prep = Command::new(BIN)
        .args(["prepare", "--dataset", dev.to_str().unwrap(), "--threads", "2", "--cache", w.join("cache-prepare").to_str().unwrap()])
        .args(extra_flags())
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&prep.stdout);
    println!("\nprepare, 11 dev objects, 2 threads: {}", text.lines().last().unwrap_or("(no output)"));

    // 24 objects: the 11 dev objects and 13 copies at 95 % size, meshes shared through a link.
    let many = w.join("many");
    std::fs::create_dir_all(many.join("grasps")).unwrap();
    std::os::unix::fs::symlink(dev.join("meshes"), many.join("meshes")).unwrap();
    let dev_objects = dataset_objects(&dev).unwrap();
    for h5 in &dev_objects {
        std::fs::copy(h5, many.join("grasps").join(h5.file_name().unwrap())).unwrap();
    }
    for (n, h5) in dev_objects.iter().cycle().take(13).enumerate() {
        rescaled_copy(h5, &dev, &many, n);
    }
    let mug = many.join("grasps/Mug_10f6e09036350e92b3f21f1137c3c347_0.0002682457830986903.h5");
    let other_mug =
        dev_objects.iter().find(|p| p.file_name().unwrap().to_str().unwrap().starts_with("Mug_") && !p.ends_with(mug.file_name().unwrap())).unwrap();
    let other_mug = many.join(other_mug.strip_prefix(&dev).unwrap());
    println!("\npeak memory (resident, process and children), acronym, 100 grasps per object, 2 threads");
    // Flat means bounded by the workers, not by the objects: two mugs decomposed at once are
    // the most the 24 objects should ever need. Each cold run starts from an empty cache.
    let mut peaks = Vec::new();
    for (label, objects) in [("1 mug", vec![mug.as_path()]), ("2 mugs", vec![mug.as_path(), other_mug.as_path()]), ("24 objects", vec![])] {
        let name = label.replace(' ', "-");
        let (out, cache) = (w.join(&name), w.join(format!("cache-{name}")));
        let cold = eval(&many, &cache, &out, "2", &objects).1;
        let warm = eval(&many, &cache, &out, "2", &objects).1;
        peaks.push((label, cold, warm));
    }
    let mib = |kib: u64| kib as f64 / 1024.0;
    let (_, two_cold, two_warm) = peaks[1];
    for (label, cold, warm) in peaks {
        println!(
            "{label:<11} cold {:>4.0} MiB ({:.2}× 2 mugs)   warm {:>4.0} MiB ({:.2}× 2 mugs)",
            mib(cold),
            cold as f64 / two_cold as f64,
            mib(warm),
            warm as f64 / two_warm as f64
        );
    }
}
