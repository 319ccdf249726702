//! The schedule model: a run's measured times (`timings.jsonl`) replayed on N simulated workers,
//! under the pipeline's own policy ([`Schedule`]) and under the per-object schedule of mjgrasp
//! ≤ 0.1 (one object at a time: prepare it on one thread, then its grasps in parallel in batches
//! of 256, a barrier after each batch), to size a cluster job before submitting it.
//!
//! The writer is taken as instantaneous and the workers as independent (no memory-bandwidth
//! contention), so the prediction is a lower bound on wall time for the measured task times.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use crate::pipeline::schedule::{Limits, Schedule, Task};
use crate::report::timings::ObjectTimes;

/// Batch size of the per-object schedule (mjgrasp ≤ 0.1 wrote and waited after each).
const OLD_BATCH: usize = 256;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prediction {
    pub wall_seconds: f64,
    /// Sum of all task times (what the workers are busy for).
    pub busy_seconds: f64,
    /// busy ÷ (wall × workers).
    pub utilisation: f64,
}

impl Prediction {
    fn new(wall: f64, busy: f64, workers: usize) -> Self {
        Prediction { wall_seconds: wall, busy_seconds: busy, utilisation: if wall > 0.0 { busy / (wall * workers as f64) } else { 1.0 } }
    }
}

/// `count` objects like `measured`: its objects repeated in order.
pub fn repeat(measured: &[ObjectTimes], count: usize) -> Vec<ObjectTimes> {
    measured.iter().cycle().take(count).cloned().collect()
}

fn busy(objects: &[ObjectTimes]) -> f64 {
    objects.iter().map(|o| o.prepare_seconds + o.grasp_seconds.iter().sum::<f64>()).sum()
}

/// A time in the event queue (total order on seconds).
#[derive(Debug, Clone, Copy, PartialEq)]
struct At(f64);

impl Eq for At {}

impl PartialOrd for At {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for At {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&other.0)
    }
}

/// Replays the pipeline's policy on `workers` workers.
pub fn pipeline(objects: &[ObjectTimes], workers: usize) -> Prediction {
    let workers = workers.max(1);
    let mut schedule = Schedule::new(objects.len(), Limits::for_workers(workers));
    // (finish time, sequence number for a stable order, finished task)
    let mut running: BinaryHeap<Reverse<(At, usize, Finish)>> = BinaryHeap::new();
    let mut left: Vec<usize> = objects.iter().map(|o| o.grasp_seconds.len()).collect();
    let mut complete = vec![false; objects.len()];
    let (mut idle, mut now, mut sequence, mut next_to_write) = (workers, 0.0, 0, 0);
    loop {
        while idle > 0 {
            let (seconds, finish) = match schedule.next_task() {
                Task::Prepare(o) => (objects[o].prepare_seconds, Finish::Prepared(o)),
                Task::Run { object, item } => (objects[object].grasp_seconds[item], Finish::Item(object)),
                Task::Wait | Task::Finished => break,
            };
            idle -= 1;
            sequence += 1;
            running.push(Reverse((At(now + seconds), sequence, finish)));
        }
        let Some(Reverse((At(at), _, finish))) = running.pop() else { break };
        now = at;
        idle += 1;
        match finish {
            Finish::Prepared(o) => {
                schedule.prepared(o, left[o]);
                complete[o] = left[o] == 0;
            }
            Finish::Item(o) => {
                left[o] -= 1;
                complete[o] = left[o] == 0;
            }
        }
        while next_to_write < objects.len() && complete[next_to_write] {
            schedule.written(next_to_write);
            next_to_write += 1;
        }
    }
    Prediction::new(now, busy(objects), workers)
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Finish {
    Prepared(usize),
    Item(usize),
}

/// Replays the per-object schedule on `workers` workers: greedy list scheduling of each batch.
pub fn per_object(objects: &[ObjectTimes], workers: usize) -> Prediction {
    let workers = workers.max(1);
    let mut now = 0.0;
    for object in objects {
        now += object.prepare_seconds;
        for batch in object.grasp_seconds.chunks(OLD_BATCH) {
            let mut free: BinaryHeap<Reverse<At>> = (0..workers).map(|_| Reverse(At(now))).collect();
            for &seconds in batch {
                let Reverse(At(at)) = free.pop().expect("workers ≥ 1");
                free.push(Reverse(At(at + seconds)));
            }
            now = free.into_iter().map(|Reverse(At(t))| t).fold(now, f64::max);
        }
    }
    Prediction::new(now, busy(objects), workers)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn object(prepare: f64, grasps: usize, each: f64) -> ObjectTimes {
        ObjectTimes { object: String::new(), prepare_seconds: prepare, grasp_seconds: vec![each; grasps] }
    }

    #[test]
    fn one_worker_is_busy_all_the_time_under_either_schedule() {
        let objects = vec![object(2.0, 10, 0.1), object(1.0, 5, 0.2)];
        for p in [pipeline(&objects, 1), per_object(&objects, 1)] {
            assert!((p.wall_seconds - 5.0).abs() < 1e-9, "{p:?}");
            assert!((p.utilisation - 1.0).abs() < 1e-9);
        }
    }

    #[test]
    fn the_pipeline_overlaps_preparation_with_other_objects_trials() {
        // Four objects, 4 s to prepare, 40 trials of 0.1 s each: 32 s of work.
        let objects: Vec<ObjectTimes> = (0..4).map(|_| object(4.0, 40, 0.1)).collect();
        let old = per_object(&objects, 2);
        assert!((old.wall_seconds - 24.0).abs() < 1e-9, "prepare 4 s alone, then 2 s on two workers: {old:?}");
        let new = pipeline(&objects, 2);
        // Both workers prepare the first two objects at once, then trials and the next
        // preparations overlap: 16 s is the bound.
        assert!(new.wall_seconds < 17.0 && new.utilisation > 0.94, "{new:?}");
    }
}
