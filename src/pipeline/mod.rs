//! One pool for all the work of a run. Objects are prepared (read, decomposed, compiled) ahead of
//! time and concurrently with other objects' items (grasp trials); items of several objects are
//! in flight at once, with no barrier between objects; results reach the [`Sink`] in input order,
//! so what is written does not depend on the number of workers or on timing.
//!
//! The policy — what a free worker does next — is [`schedule::Schedule`]; [`model`] replays it
//! on a run's measured timings to predict other worker counts. Workers are plain scoped threads
//! that share that policy under one lock (work stealing cannot express "prepare ahead, within a
//! window"); the calling thread writes.

pub mod model;
pub mod schedule;

use std::collections::{BTreeMap, HashMap};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::mpsc::{Sender, channel};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};

use anyhow::{Result, anyhow};

use schedule::{Limits, Schedule, Task};

/// The work of a run: objects, each with items.
pub trait Job: Sync {
    /// What an object's items share (its compiled model); dropped once they are done.
    type Shared: Send + Sync;
    /// What the sink receives when the object is complete.
    type Info: Send;
    /// A worker's own state for one object (its `MjData`), made when it first runs an item of it.
    type Worker;
    type Output: Send;

    fn prepare(&self, object: usize) -> Result<Prepared<Self::Shared, Self::Info>>;
    fn worker(&self, shared: &Self::Shared) -> Self::Worker;
    fn run(&self, shared: &Self::Shared, worker: &mut Self::Worker, item: usize) -> Self::Output;
}

pub struct Prepared<S, I> {
    pub shared: S,
    pub info: I,
    pub items: usize,
}

/// Receives an object's outputs in item order, then the object; objects in input order.
pub trait Sink<J: Job> {
    fn item(&mut self, object: usize, item: usize, output: J::Output) -> Result<()>;
    /// `Err`: the preparation failed, or item k panicked (after the outputs of items 0..k).
    fn object(&mut self, object: usize, result: Result<J::Info>) -> Result<()>;
    /// An object is prepared with `items` items (in any order; a failed preparation has none): for
    /// progress, whose total is known once every object has been prepared or has failed.
    fn object_prepared(&mut self, _items: usize) {}
    /// An item finished (in any order): for progress.
    fn item_finished(&mut self) {}
    /// Called at least every [`POLL`] while the run goes on, and once when all is delivered (so
    /// progress ends at its total); an error stops it (after the items in flight) and is returned.
    fn poll(&mut self) -> Result<()> {
        Ok(())
    }
}

/// How often the writing thread polls its sink while waiting for results.
pub const POLL: std::time::Duration = std::time::Duration::from_millis(100);

enum Message<I, O> {
    Prepared { object: usize, info: I, items: usize },
    PrepareFailed { object: usize, error: anyhow::Error },
    Item { object: usize, item: usize, output: O },
    ItemFailed { object: usize, item: usize, error: anyhow::Error },
}

struct State<S> {
    schedule: Schedule,
    /// Prepared objects with items still to finish: what they share, and how many are left.
    live: HashMap<usize, (Arc<S>, usize)>,
}

struct Pool<S> {
    state: Mutex<State<S>>,
    changed: Condvar,
}

impl<S> Pool<S> {
    fn lock(&self) -> MutexGuard<'_, State<S>> {
        // A worker panicking while holding the lock is caught before; poisoning means a bug here.
        self.state.lock().expect("pipeline state lock")
    }
}

/// Runs `job` over `objects` objects on `workers` threads; `sink` receives everything in order.
/// An error of the sink stops the handing out of work and is returned once the workers are done.
pub fn run<J: Job>(job: &J, objects: usize, workers: usize, sink: &mut impl Sink<J>) -> Result<()> {
    let workers = workers.max(1);
    let pool =
        Pool { state: Mutex::new(State { schedule: Schedule::new(objects, Limits::for_workers(workers)), live: HashMap::new() }), changed: Condvar::new() };
    let (tx, rx) = channel();
    std::thread::scope(|scope| {
        for k in 0..workers {
            let (tx, pool) = (tx.clone(), &pool);
            std::thread::Builder::new().name(format!("mjgrasp-worker-{k}")).spawn_scoped(scope, move || work(job, pool, tx)).expect("spawn a worker thread");
        }
        drop(tx);
        let mut order = InOrder::default();
        let mut outcome = Ok(());
        let mut polled = std::time::Instant::now();
        loop {
            let message = match rx.recv_timeout(POLL) {
                Ok(message) => Some(message),
                Err(std::sync::mpsc::RecvTimeoutError::Timeout) => None,
                Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => break,
            };
            if outcome.is_err() {
                continue; // drain until the workers are gone
            }
            if let Some(message) = message {
                match &message {
                    Message::Prepared { items, .. } => sink.object_prepared(*items),
                    Message::Item { .. } | Message::ItemFailed { .. } => sink.item_finished(),
                    Message::PrepareFailed { .. } => sink.object_prepared(0),
                }
                order.receive(message);
                outcome = order.deliver(sink, &pool);
            }
            if outcome.is_ok() && polled.elapsed() >= POLL {
                polled = std::time::Instant::now();
                outcome = sink.poll();
            }
            if outcome.is_err() {
                pool.lock().schedule.stop();
                pool.changed.notify_all();
            }
        }
        outcome?;
        if order.next_object != objects {
            return Err(anyhow!("internal: the pipeline ended after {} of {objects} objects", order.next_object));
        }
        sink.poll()
    })
}

fn work<J: Job>(job: &J, pool: &Pool<J::Shared>, tx: Sender<Message<J::Info, J::Output>>) {
    let mut current: Option<(usize, J::Worker)> = None;
    loop {
        let (task, shared) = {
            let mut state = pool.lock();
            loop {
                match state.schedule.next_task() {
                    Task::Wait => state = pool.changed.wait(state).expect("pipeline state lock"),
                    task @ Task::Run { object, .. } => break (task, Some(Arc::clone(&state.live[&object].0))),
                    task => break (task, None),
                }
            }
        };
        match task {
            Task::Finished => return,
            Task::Wait => unreachable!("waited above"),
            Task::Prepare(object) => {
                let result = catch_unwind(AssertUnwindSafe(|| job.prepare(object))).unwrap_or_else(|p| Err(panic_error(&p)));
                let mut state = pool.lock();
                match result {
                    Ok(prepared) => {
                        // Sent before any of its items can be handed out, so the writer knows the count first.
                        let _ = tx.send(Message::Prepared { object, info: prepared.info, items: prepared.items });
                        if prepared.items > 0 {
                            state.live.insert(object, (Arc::new(prepared.shared), prepared.items));
                        }
                        state.schedule.prepared(object, prepared.items);
                    }
                    Err(error) => {
                        let _ = tx.send(Message::PrepareFailed { object, error });
                        state.schedule.prepare_failed();
                    }
                }
                pool.changed.notify_all();
            }
            Task::Run { object, item } => {
                let shared = shared.expect("a run task carries its object");
                let result = catch_unwind(AssertUnwindSafe(|| {
                    if current.as_ref().is_none_or(|(o, _)| *o != object) {
                        current = None; // the last object's state goes before the next one's is made
                        current = Some((object, job.worker(&shared)));
                    }
                    let worker = &mut current.as_mut().expect("set above").1;
                    job.run(&shared, worker, item)
                }));
                drop(shared);
                let mut state = pool.lock();
                match result {
                    Ok(output) => {
                        let _ = tx.send(Message::Item { object, item, output });
                        if let Some((_, left)) = state.live.get_mut(&object) {
                            *left -= 1;
                            if *left == 0 {
                                state.live.remove(&object);
                            }
                        }
                    }
                    Err(panic) => {
                        current = None;
                        let _ = tx.send(Message::ItemFailed { object, item, error: panic_error(&panic) });
                        state.schedule.abandon(object);
                        state.live.remove(&object);
                        pool.changed.notify_all();
                    }
                }
            }
        }
    }
}

/// What the writer knows of one object not yet delivered.
struct Pending<I, O> {
    /// `None` until the preparation ends; then the info and item count, or the error.
    prepared: Option<Result<(I, usize)>>,
    outputs: BTreeMap<usize, O>,
    next_item: usize,
    /// The first item that panicked, and why.
    failed: Option<(usize, anyhow::Error)>,
}

impl<I, O> Default for Pending<I, O> {
    fn default() -> Self {
        Pending { prepared: None, outputs: BTreeMap::new(), next_item: 0, failed: None }
    }
}

/// Puts the workers' messages back into input order.
struct InOrder<I, O> {
    next_object: usize,
    pending: HashMap<usize, Pending<I, O>>,
}

impl<I, O> Default for InOrder<I, O> {
    fn default() -> Self {
        InOrder { next_object: 0, pending: HashMap::new() }
    }
}

impl<I, O> InOrder<I, O> {
    fn receive(&mut self, message: Message<I, O>) {
        match message {
            Message::Prepared { object, info, items } => self.pending.entry(object).or_default().prepared = Some(Ok((info, items))),
            Message::PrepareFailed { object, error } => self.pending.entry(object).or_default().prepared = Some(Err(error)),
            Message::Item { object, item, output } => {
                self.pending.entry(object).or_default().outputs.insert(item, output);
            }
            Message::ItemFailed { object, item, error } => {
                let p = self.pending.entry(object).or_default();
                if p.failed.as_ref().is_none_or(|(k, _)| item < *k) {
                    p.failed = Some((item, error));
                }
            }
        }
    }

    /// Hands the sink everything that is next in order.
    fn deliver<J, S>(&mut self, sink: &mut impl Sink<J>, pool: &Pool<S>) -> Result<()>
    where
        J: Job<Info = I, Output = O>,
    {
        while let Some(p) = self.pending.get_mut(&self.next_object) {
            let object = self.next_object;
            let stop_at = p.failed.as_ref().map_or(usize::MAX, |(k, _)| *k);
            while p.next_item < stop_at {
                let Some(output) = p.outputs.remove(&p.next_item) else { break };
                sink.item(object, p.next_item, output)?;
                p.next_item += 1;
            }
            // Complete: its preparation failed, or every item is delivered.
            let complete = match &p.prepared {
                None => break,
                Some(Err(_)) => true,
                Some(Ok((_, items))) => p.next_item == *items,
            };
            if !complete && p.next_item != stop_at {
                break;
            }
            let p = self.pending.remove(&object).expect("present");
            let result = if complete { p.prepared.expect("present").map(|(info, _)| info) } else { Err(p.failed.expect("failed").1) };
            sink.object(object, result)?;
            self.next_object += 1;
            pool.lock().schedule.written(object);
            pool.changed.notify_all();
        }
        Ok(())
    }
}

fn panic_error(panic: &Box<dyn std::any::Any + Send>) -> anyhow::Error {
    anyhow!("internal error: {}", crate::panic::message(panic))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};

    /// Object i has i + 1 items, later ones finishing first; object `bad` fails to prepare and
    /// item 2 of object `panics` panics. Counts the compiled models alive.
    struct Numbers {
        bad: usize,
        panics: usize,
        live: Arc<AtomicUsize>,
        live_peak: AtomicUsize,
    }

    struct Model {
        object: usize,
        live: Arc<AtomicUsize>,
    }

    impl Drop for Model {
        fn drop(&mut self) {
            self.live.fetch_sub(1, Ordering::SeqCst);
        }
    }

    impl Job for Numbers {
        type Shared = Model;
        type Info = usize;
        type Worker = ();
        type Output = usize;

        fn prepare(&self, object: usize) -> Result<Prepared<Model, usize>> {
            if object == self.bad {
                anyhow::bail!("object {object} is bad");
            }
            let now = self.live.fetch_add(1, Ordering::SeqCst) + 1;
            self.live_peak.fetch_max(now, Ordering::SeqCst);
            Ok(Prepared { shared: Model { object, live: Arc::clone(&self.live) }, info: object * 10, items: object + 1 })
        }

        fn worker(&self, _: &Model) {}

        fn run(&self, model: &Model, _: &mut (), item: usize) -> usize {
            std::thread::sleep(std::time::Duration::from_micros(300 * (6 - item.min(6)) as u64));
            if model.object == self.panics && item == 2 {
                panic!("item 2 of object {} broke", model.object);
            }
            item
        }
    }

    #[derive(Default)]
    struct Log(Vec<String>);

    impl Sink<Numbers> for Log {
        fn item(&mut self, object: usize, item: usize, output: usize) -> Result<()> {
            assert_eq!(output, item);
            self.0.push(format!("{object}.{item}"));
            Ok(())
        }

        fn object(&mut self, object: usize, result: Result<usize>) -> Result<()> {
            self.0.push(match result {
                Ok(info) => format!("{object}:{info}"),
                Err(e) => format!("{object}:{e}"),
            });
            Ok(())
        }
    }

    fn numbers(bad: usize, panics: usize) -> Numbers {
        Numbers { bad, panics, live: Arc::new(AtomicUsize::new(0)), live_peak: AtomicUsize::new(0) }
    }

    fn log(job: &Numbers, objects: usize, workers: usize) -> Vec<String> {
        let mut sink = Log::default();
        run(job, objects, workers, &mut sink).unwrap();
        sink.0
    }

    #[test]
    fn the_last_poll_sees_every_item_finished() {
        struct Counts(usize, Option<usize>);
        impl Sink<Numbers> for Counts {
            fn item(&mut self, _: usize, _: usize, _: usize) -> Result<()> {
                Ok(())
            }
            fn object(&mut self, _: usize, _: Result<usize>) -> Result<()> {
                Ok(())
            }
            fn item_finished(&mut self) {
                self.0 += 1;
            }
            fn poll(&mut self) -> Result<()> {
                self.1 = Some(self.0);
                Ok(())
            }
        }
        // Finishes well within one POLL, so only the closing poll can see the items.
        let mut sink = Counts(0, None);
        run(&numbers(usize::MAX, usize::MAX), 3, 2, &mut sink).unwrap();
        assert_eq!(sink.1, Some(1 + 2 + 3));
    }

    #[test]
    fn results_come_in_input_order_whatever_the_worker_count() {
        let one = log(&numbers(3, usize::MAX), 12, 1);
        assert_eq!(&one[..6], ["0.0", "0:0", "1.0", "1.1", "1:10", "2.0"]);
        assert!(one.contains(&"3:object 3 is bad".to_string()));
        assert_eq!(one.len(), (0..12).filter(|&i| i != 3).map(|i| i + 2).sum::<usize>() + 1);
        for workers in [2, 3, 8] {
            let job = numbers(3, usize::MAX);
            assert_eq!(log(&job, 12, workers), one, "{workers} workers");
            assert_eq!(job.live.load(Ordering::SeqCst), 0, "every compiled model is dropped");
            let peak = job.live_peak.load(Ordering::SeqCst);
            assert!(peak <= 2 * workers, "{peak} compiled models alive at once on {workers} workers");
        }
    }

    #[test]
    fn a_panicking_item_fails_its_object_after_the_items_before_it() {
        for workers in [1, 4] {
            let got = log(&numbers(usize::MAX, 5), 7, workers);
            let five: Vec<&String> = got.iter().filter(|l| l.starts_with("5")).collect();
            assert_eq!(five, ["5.0", "5.1", "5:internal error: item 2 of object 5 broke"], "{workers} workers");
            assert_eq!(got.last().unwrap(), "6:60", "the run goes on after the object");
        }
    }

    #[test]
    fn a_sink_error_stops_the_run_and_is_returned() {
        struct Refuses;
        impl Sink<Numbers> for Refuses {
            fn item(&mut self, object: usize, _: usize, _: usize) -> Result<()> {
                if object == 2 { anyhow::bail!("disk full") } else { Ok(()) }
            }
            fn object(&mut self, _: usize, _: Result<usize>) -> Result<()> {
                Ok(())
            }
        }
        let job = numbers(usize::MAX, usize::MAX);
        let error = run(&job, 50, 2, &mut Refuses).unwrap_err();
        assert_eq!(error.to_string(), "disk full");
        assert!(job.live_peak.load(Ordering::SeqCst) < 50, "work went on after the error");
    }
}
