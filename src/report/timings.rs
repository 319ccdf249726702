//! Where a run's time went, kept apart from its results so that `grasps.jsonl` stays
//! byte-identical between runs: `timings.jsonl` (one row per object prepared and per grasp
//! simulated, appended as the run goes) and the `timing` block of `summary.json` (wall time, CPU
//! time, utilisation). `mjgrasp schedule` replays the rows to size other worker counts.

use std::collections::HashMap;
use std::fs::File;
use std::io::{BufRead, BufReader};
use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};

use crate::engine::EngineInfo;
use crate::report::jsonl::RecordWriter;

pub const TIMINGS_FILE: &str = "timings.jsonl";

/// One line of `timings.jsonl`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum TimingRow {
    Object(ObjectTiming),
    Grasp(GraspTiming),
}

/// How long an object took to get ready, by step, s.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObjectTiming {
    pub object: String,
    /// The object file, its grasps and its mesh, with mass properties.
    pub read_seconds: f64,
    /// The convex decomposition, or reading it from the cache.
    pub decomposition_seconds: f64,
    pub decomposition_cached: bool,
    /// Scene generation and MuJoCo's compiler (and, for rapier, building its shapes).
    pub compile_seconds: f64,
    /// Grasps this run simulated for it.
    pub grasps: usize,
    /// The engine its grasps ran on (absent before 0.12: MuJoCo).
    #[serde(default = "crate::report::record::legacy_engine")]
    pub engine: EngineInfo,
}

impl ObjectTiming {
    pub fn prepare_seconds(&self) -> f64 {
        self.read_seconds + self.decomposition_seconds + self.compile_seconds
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GraspTiming {
    pub object: String,
    pub grasp_index: usize,
    /// Wall time of the trial on its worker.
    pub seconds: f64,
    pub steps: u64,
}

/// The `timing` block of a summary: the process that wrote it (for a merged run, its shards').
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RunTiming {
    pub wall_seconds: f64,
    /// User + system time of the process and of its finished children (the decompositions).
    pub cpu_seconds: f64,
    pub threads: usize,
    /// cpu_seconds ÷ (wall_seconds × threads).
    pub utilisation: f64,
}

impl RunTiming {
    /// Shards run side by side: CPU and threads summed, the longest wall time, utilisation over
    /// each shard's own wall time × threads.
    pub fn combined(shards: &[RunTiming]) -> Option<RunTiming> {
        if shards.is_empty() {
            return None;
        }
        let cpu: f64 = shards.iter().map(|t| t.cpu_seconds).sum();
        let capacity: f64 = shards.iter().map(|t| t.wall_seconds * t.threads as f64).sum();
        Some(RunTiming {
            wall_seconds: shards.iter().map(|t| t.wall_seconds).fold(0.0, f64::max),
            cpu_seconds: cpu,
            threads: shards.iter().map(|t| t.threads).sum(),
            utilisation: if capacity > 0.0 { cpu / capacity } else { 0.0 },
        })
    }
}

/// Wall and CPU clocks from the start of a run.
pub struct RunClock {
    started: Instant,
    cpu_at_start: f64,
}

impl RunClock {
    pub fn start() -> Self {
        RunClock { started: Instant::now(), cpu_at_start: process_cpu_seconds() }
    }

    pub fn timing(&self, threads: usize) -> RunTiming {
        let wall = self.started.elapsed().as_secs_f64();
        let cpu = process_cpu_seconds() - self.cpu_at_start;
        RunTiming { wall_seconds: wall, cpu_seconds: cpu, threads, utilisation: cpu / (wall * threads.max(1) as f64).max(1e-9) }
    }
}

/// User + system CPU time of this process (all threads) and of the children it has waited for
/// (decompositions run in child processes), s.
pub fn process_cpu_seconds() -> f64 {
    let used = |who: libc::c_int| {
        // SAFETY: getrusage fills the struct it is given and reads nothing else.
        let usage = unsafe {
            let mut usage = std::mem::zeroed::<libc::rusage>();
            libc::getrusage(who, &mut usage);
            usage
        };
        let seconds = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
        seconds(usage.ru_utime) + seconds(usage.ru_stime)
    };
    used(libc::RUSAGE_SELF) + used(libc::RUSAGE_CHILDREN)
}

/// Appends rows to `timings.jsonl`, as the records are appended; a torn last line of a killed
/// run is cut off first.
pub struct TimingsWriter {
    lines: RecordWriter,
}

impl TimingsWriter {
    pub fn open(path: &Path) -> Result<Self> {
        Ok(TimingsWriter { lines: RecordWriter::resume(path, complete_lines_length(path)?)? })
    }

    pub fn write(&mut self, row: &TimingRow) -> Result<()> {
        self.lines.write_line(&serde_json::to_string(row)?)
    }

    pub fn flush(&mut self) -> Result<()> {
        self.lines.flush()
    }
}

/// Bytes of `path` up to and including its last newline (0 when absent).
fn complete_lines_length(path: &Path) -> Result<u64> {
    match std::fs::read(path) {
        Ok(bytes) => Ok(bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i as u64 + 1)),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(0),
        Err(e) => Err(e).with_context(|| format!("{}: cannot read", path.display())),
    }
}

/// An object's measured times: preparing it, and each of its grasps in input order.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectTimes {
    pub object: String,
    pub prepare_seconds: f64,
    pub grasp_seconds: Vec<f64>,
}

/// The rows of a run's `timings.jsonl` as one uninterrupted run: objects in the order they were
/// first written; where a resumed run measured something twice, the last measurement.
pub fn read_timings(path: &Path) -> Result<Vec<ObjectTimes>> {
    let file = File::open(path).with_context(|| format!("{}: cannot open (a run of mjgrasp ≥ 0.2 writes it)", path.display()))?;
    let mut order: Vec<String> = Vec::new();
    let mut prepare: HashMap<String, f64> = HashMap::new();
    let mut grasps: HashMap<String, std::collections::BTreeMap<usize, f64>> = HashMap::new();
    for (number, line) in BufReader::new(file).lines().enumerate() {
        let line = line.with_context(|| format!("{}: cannot read", path.display()))?;
        let row: TimingRow = serde_json::from_str(&line).with_context(|| format!("{}: line {} is not a timing row", path.display(), number + 1))?;
        let object = match &row {
            TimingRow::Object(o) => &o.object,
            TimingRow::Grasp(g) => &g.object,
        };
        if !prepare.contains_key(object) && !grasps.contains_key(object) {
            order.push(object.clone());
        }
        match row {
            TimingRow::Object(o) => {
                prepare.insert(o.object.clone(), o.prepare_seconds());
            }
            TimingRow::Grasp(g) => {
                grasps.entry(g.object).or_default().insert(g.grasp_index, g.seconds);
            }
        }
    }
    Ok(order
        .into_iter()
        .map(|object| ObjectTimes {
            prepare_seconds: prepare.get(&object).copied().unwrap_or(0.0),
            grasp_seconds: grasps.remove(&object).map(|g| g.into_values().collect()).unwrap_or_default(),
            object,
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_torn_line_is_cut_and_repeated_measurements_keep_the_last() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join(TIMINGS_FILE);
        let grasp = |index, seconds| TimingRow::Grasp(GraspTiming { object: "a".into(), grasp_index: index, seconds, steps: 10 });
        let mut w = TimingsWriter::open(&path).unwrap();
        w.write(&grasp(0, 1.0)).unwrap();
        w.flush().unwrap();
        drop(w);
        let mut bytes = std::fs::read(&path).unwrap();
        bytes.extend_from_slice(b"{\"kind\":\"gra");
        std::fs::write(&path, bytes).unwrap();
        let mut w = TimingsWriter::open(&path).unwrap();
        for row in [grasp(1, 2.0), grasp(0, 3.0)] {
            w.write(&row).unwrap();
        }
        let object = ObjectTiming {
            object: "a".into(),
            read_seconds: 0.5,
            decomposition_seconds: 4.0,
            decomposition_cached: false,
            compile_seconds: 0.5,
            grasps: 2,
            engine: crate::engine::EngineKind::Mujoco.info(),
        };
        w.write(&TimingRow::Object(object)).unwrap();
        w.flush().unwrap();
        let times = read_timings(&path).unwrap();
        assert_eq!(times, [ObjectTimes { object: "a".into(), prepare_seconds: 5.0, grasp_seconds: vec![3.0, 2.0] }]);
    }

    #[test]
    fn cpu_time_advances_with_work() {
        // Work until 20 ms of CPU show, however loaded the machine (a busy machine gives this
        // thread less of the wall time); a clock that does not advance fails after 20 s.
        let before = process_cpu_seconds();
        let mut x = 0u64;
        let started = Instant::now();
        while process_cpu_seconds() - before < 0.02 && started.elapsed().as_secs() < 20 {
            for _ in 0..100_000 {
                x = x.wrapping_mul(6364136223846793005).wrapping_add(1);
            }
        }
        std::hint::black_box(x);
        assert!(process_cpu_seconds() - before >= 0.02, "20 s of work showed no CPU time");
    }
}
